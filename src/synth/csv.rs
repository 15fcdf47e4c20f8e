//! CSV text of a recording: a header `time (s),s1 (m/s2),...` and one row per sample, numbers
//! in plain decimal notation with [`SIGNIFICANT_DIGITS`] significant digits (far below the
//! noise, and a quarter of the size of round-trip formatting).
//!
//! Formatting goes through Rust's correctly rounded `{:e}` formatting and string manipulation
//! only, so the text is the same on every platform for the same numbers.

use std::fmt::Write as _;

use crate::ingest::{Recording, Unit};

/// Significant digits of the sample values.
pub const SIGNIFICANT_DIGITS: usize = 7;

/// `value` rounded to `digits` significant digits (1..=17), in plain decimal notation without
/// trailing zeros: `0.01234567`, `-1.5`, `1234567`, `0`.
pub fn format_significant(value: f64, digits: usize) -> String {
    let digits = digits.clamp(1, 17);
    if value == 0.0 || !value.is_finite() {
        // -0 prints as 0; non-finite values never reach a data file (validated upstream).
        return if value.is_finite() {
            "0".into()
        } else {
            format!("{value}")
        };
    }
    let sci = format!("{:.*e}", digits - 1, value);
    let (mantissa, exponent) = sci.split_once('e').unwrap_or((&sci, "0"));
    let exponent: i32 = exponent.parse().unwrap_or(0);
    let negative = mantissa.starts_with('-');
    let digit_str: String = mantissa.chars().filter(char::is_ascii_digit).collect();
    let mut out = String::with_capacity(digits + 8);
    if negative {
        out.push('-');
    }
    let n = digit_str.len() as i32;
    if exponent < 0 {
        out.push_str("0.");
        for _ in 0..(-exponent - 1) {
            out.push('0');
        }
        out.push_str(&digit_str);
    } else if exponent + 1 >= n {
        out.push_str(&digit_str);
        for _ in 0..(exponent + 1 - n) {
            out.push('0');
        }
    } else {
        let split = (exponent + 1) as usize;
        out.push_str(&digit_str[..split]);
        out.push('.');
        out.push_str(&digit_str[split..]);
    }
    if out.contains('.') {
        while out.ends_with('0') {
            out.pop();
        }
        if out.ends_with('.') {
            out.pop();
        }
    }
    out
}

/// The unit as written in brackets in a CSV header (`m/s2`, `m/s`, `N`).
pub fn unit_label(unit: &Unit) -> String {
    match unit {
        Unit::MetersPerSecond2 => "m/s2".into(),
        Unit::MetersPerSecond => "m/s".into(),
        Unit::Newton => "N".into(),
        Unit::Other(s) => s.clone(),
        Unit::Unknown => String::new(),
    }
}

/// The recording as CSV text: `time (s)` first (shortest exact decimal of
/// `start + i / sample_rate`), then one column per channel named `name (unit)`.
pub fn recording_to_csv(recording: &Recording) -> String {
    let n = recording.len();
    let mut out = String::with_capacity((n + 1) * (12 + 11 * recording.channels.len()));
    out.push_str("time (s)");
    for c in &recording.channels {
        let unit = unit_label(&c.unit);
        if unit.is_empty() {
            let _ = write!(out, ",{}", c.name);
        } else {
            let _ = write!(out, ",{} ({unit})", c.name);
        }
    }
    out.push('\n');
    for i in 0..n {
        let t = recording.start_time_s + i as f64 / recording.sample_rate_hz;
        let _ = write!(out, "{t}");
        for c in &recording.channels {
            out.push(',');
            // A `Recording`'s channels have equal lengths; a shorter one leaves empty cells
            // rather than panicking.
            if let Some(&v) = c.samples.get(i) {
                out.push_str(&format_significant(v, SIGNIFICANT_DIGITS));
            }
        }
        out.push('\n');
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn significant_digits_in_plain_decimal() {
        let cases = [
            (0.0, "0"),
            (-0.0, "0"),
            (1.0, "1"),
            (-1.5, "-1.5"),
            (0.012345678, "0.01234568"),
            (123.456789, "123.4568"),
            (1234567.4, "1234567"),
            (98765432.0, "98765430"),
            (-0.000123456789, "-0.0001234568"),
            (9.9999999, "10"),
            (0.1, "0.1"),
            (1e-9, "0.000000001"),
        ];
        for (v, expected) in cases {
            assert_eq!(format_significant(v, 7), expected, "{v}");
        }
        // Round trip to 7 digits.
        for v in [0.123456789, -2.468013579, 4.35e-5, 1.0 / 3.0] {
            let back: f64 = format_significant(v, 7).parse().unwrap();
            assert!((back - v).abs() <= 5e-7 * v.abs(), "{v} -> {back}");
        }
    }

    #[test]
    fn csv_has_a_time_column_and_units_in_the_header() {
        let rec = crate::synth::ImpulseTest::enterprise()
            .with_duration_s(0.5)
            .unwrap()
            .with_jumps(vec![])
            .unwrap()
            .generate()
            .unwrap();
        let text = recording_to_csv(&rec);
        let mut lines = text.lines();
        assert_eq!(
            lines.next(),
            Some("time (s),s1 (m/s2),s2 (m/s2),s3 (m/s2),s4 (m/s2)")
        );
        let first: Vec<&str> = lines.next().unwrap().split(',').collect();
        assert_eq!(first.len(), 5);
        assert_eq!(first[0], "0");
        assert_eq!(lines.next().unwrap().split(',').next(), Some("0.0078125"));
        assert_eq!(text.lines().count(), 1 + 64);
        assert!(text.ends_with('\n'));
    }
}
