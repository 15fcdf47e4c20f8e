//! Reading one numeric cell: trimming, decimal commas, and what went wrong if it is no number.
//!
//! Numbers are correctly rounded. The common case (at most 19 digits, a decimal exponent
//! within +-22 after scaling, mantissa below 2^53) takes Clinger's fast path: the digits as an
//! exact integer, multiplied or divided once by an exact power of ten, which IEEE arithmetic
//! rounds correctly (W. D. Clinger, "How to read floating point numbers accurately", PLDI
//! 1990). Everything else goes to the standard library's `f64::from_str` (Eisel-Lemire with
//! a big-number fallback). Skipping UTF-8 validation and the generic parser's set-up roughly
//! halves the cost per cell; a test checks the fast path bit for bit against `from_str`.

/// Why a cell holds no usable sample.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum CellProblem {
    /// The cell is empty.
    Missing,
    /// The cell holds text that is not a number (the trimmed text).
    NotANumber(String),
    /// The cell holds NaN or an infinity (the trimmed text).
    NotFinite(String),
}

impl CellProblem {
    /// A sentence for the user saying what was found and what was expected.
    pub fn message(&self, decimal_comma: bool) -> String {
        let expected = if decimal_comma {
            "a number such as `-1,25` or `3,5e-2` (decimal comma)"
        } else {
            "a number such as `-1.25` or `3.5e-2`"
        };
        match self {
            Self::Missing => format!(
                "missing value: the cell is empty, expected {expected}; every row needs a \
                 value in every column"
            ),
            Self::NotANumber(text) => format!("expected {expected}, found \"{text}\""),
            Self::NotFinite(text) => format!(
                "\"{text}\" is not a finite number; gaps and overloads (NaN, Inf) must be \
                 removed or filled before analysis"
            ),
        }
    }
}

/// Longest cell handled on the stack when replacing decimal commas.
const STACK_CELL: usize = 64;

/// Parses a numeric cell.
pub fn parse_number(cell: &[u8], decimal_comma: bool) -> Result<f64, CellProblem> {
    let cell = cell.trim_ascii();
    if cell.is_empty() {
        return Err(CellProblem::Missing);
    }
    if let Some(v) = parse_simple(cell, decimal_comma) {
        return Ok(v);
    }
    let value = if decimal_comma && cell.contains(&b',') {
        if cell.len() <= STACK_CELL {
            let mut buf = [0u8; STACK_CELL];
            let buf = &mut buf[..cell.len()];
            for (out, &b) in buf.iter_mut().zip(cell) {
                *out = if b == b',' { b'.' } else { b };
            }
            parse_ascii(buf)
        } else {
            let owned: Vec<u8> = cell
                .iter()
                .map(|&b| if b == b',' { b'.' } else { b })
                .collect();
            parse_ascii(&owned)
        }
    } else {
        parse_ascii(cell)
    };
    match value {
        Some(v) if v.is_finite() => Ok(v),
        Some(_) => Err(CellProblem::NotFinite(display_text(cell))),
        None => Err(CellProblem::NotANumber(display_text(cell))),
    }
}

/// Exact powers of ten representable in an f64.
const POW10: [f64; 23] = [
    1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10, 1e11, 1e12, 1e13, 1e14, 1e15, 1e16,
    1e17, 1e18, 1e19, 1e20, 1e21, 1e22,
];

/// Clinger's fast path for `[+-]digits[.digits][(e|E)[+-]digits]`; `None` when the number
/// is not of that form or not exactly computable this way (then `from_str` decides).
#[inline]
fn parse_simple(cell: &[u8], decimal_comma: bool) -> Option<f64> {
    let separator = if decimal_comma { b',' } else { b'.' };
    let (negative, mut i) = match cell.first()? {
        b'-' => (true, 1),
        b'+' => (false, 1),
        _ => (false, 0),
    };
    let mut mantissa: u64 = 0;
    let mut digits = 0u32;
    let mut fraction_digits = 0i32;
    while i < cell.len() && cell[i].is_ascii_digit() {
        mantissa = mantissa
            .wrapping_mul(10)
            .wrapping_add(u64::from(cell[i] - b'0'));
        digits += 1;
        i += 1;
    }
    if i < cell.len() && (cell[i] == separator || cell[i] == b'.') {
        i += 1;
        while i < cell.len() && cell[i].is_ascii_digit() {
            mantissa = mantissa
                .wrapping_mul(10)
                .wrapping_add(u64::from(cell[i] - b'0'));
            digits += 1;
            fraction_digits += 1;
            i += 1;
        }
    }
    // 19 decimal digits always fit in a u64; more may have wrapped.
    if digits == 0 || digits > 19 {
        return None;
    }
    let mut exponent = 0i32;
    if i < cell.len() && (cell[i] == b'e' || cell[i] == b'E') {
        i += 1;
        let exp_negative = match cell.get(i) {
            Some(b'-') => {
                i += 1;
                true
            }
            Some(b'+') => {
                i += 1;
                false
            }
            _ => false,
        };
        let exp_start = i;
        while i < cell.len() && cell[i].is_ascii_digit() && i - exp_start < 4 {
            exponent = exponent * 10 + i32::from(cell[i] - b'0');
            i += 1;
        }
        if i == exp_start {
            return None;
        }
        if exp_negative {
            exponent = -exponent;
        }
    }
    if i != cell.len() || mantissa > (1u64 << 53) {
        return None;
    }
    let scale = exponent - fraction_digits;
    let m = mantissa as f64;
    let value = match scale {
        0 => m,
        1..=22 => m * POW10[scale as usize],
        -22..=-1 => m / POW10[(-scale) as usize],
        _ => return None,
    };
    Some(if negative { -value } else { value })
}

fn parse_ascii(bytes: &[u8]) -> Option<f64> {
    std::str::from_utf8(bytes).ok()?.parse::<f64>().ok()
}

/// The cell text for a message: lossy UTF-8, cut after 40 characters.
fn display_text(cell: &[u8]) -> String {
    let text = String::from_utf8_lossy(cell);
    if text.chars().count() > 40 {
        let cut: String = text.chars().take(40).collect();
        format!("{cut}...")
    } else {
        text.into_owned()
    }
}

/// A number's text split at its exponent (`e` or `E`): the mantissa and the exponent's
/// value (0 when there is none or it does not parse).
pub(crate) fn split_exponent(text: &[u8]) -> (&[u8], i32) {
    match text.iter().position(|&b| b == b'e' || b == b'E') {
        Some(p) => {
            let exp = std::str::from_utf8(&text[p + 1..])
                .ok()
                .and_then(|s| s.parse::<i32>().ok())
                .unwrap_or(0);
            (&text[..p], exp)
        }
        None => (text, 0),
    }
}

/// The resolution of a number as printed: one unit in its last written digit
/// (`0.0023` gives 1e-4, `1.5e-3` gives 1e-4, `12` gives 1). Time stamps rounded when they
/// were written (`0.0009`, `0.0010` at 1024 Hz) jitter by up to this much, so the timing
/// checks allow for it.
pub fn print_resolution(cell: &[u8]) -> f64 {
    let (mantissa, exponent) = split_exponent(cell.trim_ascii());
    let decimals = mantissa
        .iter()
        .position(|&b| b == b'.' || b == b',')
        .map_or(0, |p| {
            mantissa[p + 1..]
                .iter()
                .filter(|b| b.is_ascii_digit())
                .count()
        });
    10f64.powi(exponent - decimals as i32)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_plain_signed_exponent_and_padded_numbers() {
        assert_eq!(parse_number(b"1.25", false), Ok(1.25));
        assert_eq!(parse_number(b" -3.5e-2 ", false), Ok(-0.035));
        assert_eq!(parse_number(b"+7", false), Ok(7.0));
        assert_eq!(parse_number(b".5", false), Ok(0.5));
        assert_eq!(parse_number(b"1E3", false), Ok(1000.0));
    }

    #[test]
    fn fast_path_agrees_with_the_standard_library_bit_for_bit() {
        // Deterministic pseudo-random numbers in many formats, plus edge cases.
        let mut state: u64 = 0x9E37_79B9_7F4A_7C15;
        let mut next = || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            state
        };
        let mut texts: Vec<String> = [
            "0",
            "-0",
            "0.0",
            "9007199254740992",
            "9007199254740993",
            "1e22",
            "1e23",
            "1e-22",
            "123456789012345678",
            "1234567890123456789",
            "12345678901234567890",
            "0.1",
            "1.",
            "-.5",
            "2e308",
            "1e-400",
            "4.9e-324",
            "1e+5",
            "3E-07",
        ]
        .iter()
        .map(|s| s.to_string())
        .collect();
        for _ in 0..20_000 {
            let r = next();
            let x = f64::from_bits(r % 0x7FE0_0000_0000_0000).abs()
                * if r & 1 == 0 { 1.0 } else { -1.0 };
            let digits = (r >> 8) as usize % 18;
            let scaled = (r >> 20) as f64 / (1u64 << 44) as f64 * 10f64.powi((r % 13) as i32 - 6);
            texts.push(format!("{x}"));
            texts.push(format!("{x:e}"));
            texts.push(format!("{scaled:.digits$}"));
            texts.push(format!("{:.digits$e}", scaled));
        }
        for text in &texts {
            let expected: f64 = text.parse().unwrap();
            if let Some(fast) = parse_simple(text.as_bytes(), false) {
                assert_eq!(fast.to_bits(), expected.to_bits(), "{text}");
            }
            assert_eq!(
                parse_number(text.as_bytes(), false).map(f64::to_bits),
                if expected.is_finite() {
                    Ok(expected.to_bits())
                } else {
                    Err(CellProblem::NotFinite(text.clone()))
                },
                "{text}"
            );
        }
        // The fast path covers the usual data-logger formats.
        for text in ["0.0123457", "-1.5e-3", "425.0797", "12"] {
            assert!(parse_simple(text.as_bytes(), false).is_some(), "{text}");
        }
        assert_eq!(parse_simple(b"1,5", true), Some(1.5));
        assert_eq!(parse_simple(b"1,5", false), None);
    }

    #[test]
    fn decimal_commas() {
        assert_eq!(parse_number(b"1,25", true), Ok(1.25));
        assert_eq!(parse_number(b"-3,5e-2", true), Ok(-0.035));
        // A point still works in a decimal-comma file.
        assert_eq!(parse_number(b"2.5", true), Ok(2.5));
        // Without decimal commas a comma is not part of a number.
        assert_eq!(
            parse_number(b"1,25", false),
            Err(CellProblem::NotANumber("1,25".into()))
        );
        let long = format!("0,{}", "1".repeat(80));
        assert!((parse_number(long.as_bytes(), true).unwrap() - 0.111_111).abs() < 1e-6);
    }

    #[test]
    fn problems_are_classified_and_quoted() {
        assert_eq!(parse_number(b"  ", false), Err(CellProblem::Missing));
        assert_eq!(
            parse_number(b"abc", false),
            Err(CellProblem::NotANumber("abc".into()))
        );
        for text in ["NaN", "nan", "inf", "-Infinity"] {
            assert_eq!(
                parse_number(text.as_bytes(), false),
                Err(CellProblem::NotFinite(text.into())),
                "{text}"
            );
        }
        let msg = CellProblem::NotANumber("abc".into()).message(false);
        assert!(
            msg.contains("\"abc\"") && msg.contains("expected a number"),
            "{msg}"
        );
        assert!(CellProblem::Missing.message(true).contains("decimal comma"));
        assert!(
            CellProblem::NotFinite("NaN".into())
                .message(false)
                .contains("NaN")
        );
    }

    #[test]
    fn print_resolution_counts_the_last_digit() {
        assert_eq!(print_resolution(b"0.0023"), 1e-4);
        assert_eq!(print_resolution(b"12"), 1.0);
        assert_eq!(print_resolution(b"0,125"), 1e-3);
        assert!((print_resolution(b"1.5e-3") - 1e-4).abs() < 1e-19);
        assert!((print_resolution(b"2E+2") - 100.0).abs() < 1e-12);
    }
}
