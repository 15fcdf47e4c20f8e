//! Dialect sniffing: which delimiter a CSV uses and whether its numbers have decimal commas.
//!
//! The first [`SNIFF_BYTES`] bytes are split with each candidate delimiter (tab, semicolon,
//! comma, quote-aware, with the same tokenizer that reads the file). A candidate fits when
//! every record in the sample has the same number of fields, at least two, after dropping one
//! empty trailing field (the "trailing delimiter on every row" some loggers write). Tab and
//! semicolon win over comma when several fit, because a semicolon or tab file with decimal
//! commas (`1,25;3,5`) also splits consistently at its commas only by accident, never the
//! other way round. Decimal commas are assumed when the delimiter is not a comma and a data
//! field looks like `-1,25` or `3,5e-2`. An Excel `sep=;` first line sets the delimiter
//! explicitly and is skipped.

/// Number of leading bytes examined.
pub const SNIFF_BYTES: usize = 64 * 1024;

/// At most this many records of the sample are examined.
const SNIFF_RECORDS: usize = 64;

/// Delimiters tried, in order of preference.
const CANDIDATES: [u8; 3] = [b'\t', b';', b','];

/// How a CSV file is written.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Dialect {
    /// Field delimiter (`,`, `;` or tab).
    pub delimiter: u8,
    /// Whether numbers use a decimal comma (`1,25`).
    pub decimal_comma: bool,
    /// Whether the first line is an Excel `sep=X` line, to be skipped.
    pub separator_line: bool,
}

impl Default for Dialect {
    fn default() -> Self {
        Self {
            delimiter: b',',
            decimal_comma: false,
            separator_line: false,
        }
    }
}

impl Dialect {
    /// A human-readable name of the delimiter, for messages.
    pub fn delimiter_name(&self) -> &'static str {
        match self.delimiter {
            b',' => "comma",
            b';' => "semicolon",
            b'\t' => "tab",
            _ => "other",
        }
    }
}

/// Guesses the dialect from the first bytes of a file (`complete`: the sample is the whole
/// file, so its last record is not cut off).
pub fn sniff(sample: &[u8], complete: bool) -> Dialect {
    let sample = sample.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(sample);
    if let Some(delimiter) = separator_line(sample) {
        let rest = sample
            .iter()
            .position(|&b| b == b'\n')
            .map_or(&[][..], |p| &sample[p + 1..]);
        let records = split_records(rest, delimiter, complete);
        return Dialect {
            delimiter,
            decimal_comma: delimiter != b',' && has_decimal_commas(&records),
            separator_line: true,
        };
    }
    let mut fallback: Option<(usize, u8)> = None;
    for &delimiter in &CANDIDATES {
        let records = split_records(sample, delimiter, complete);
        let counts: Vec<usize> = records.iter().map(|r| effective_width(r)).collect();
        let Some(&first) = counts.first() else {
            continue;
        };
        if first >= 2 && counts.iter().all(|&c| c == first) {
            return Dialect {
                delimiter,
                decimal_comma: delimiter != b',' && has_decimal_commas(&records),
                separator_line: false,
            };
        }
        // No exact fit: remember the delimiter that splits the most records into as many
        // fields as the header, so the parser can then name the ragged line.
        let agreeing = counts.iter().filter(|&&c| c == first && c >= 2).count();
        if agreeing > fallback.map_or(0, |f| f.0) {
            fallback = Some((agreeing, delimiter));
        }
    }
    let delimiter = fallback.map_or(b',', |f| f.1);
    let records = split_records(sample, delimiter, complete);
    Dialect {
        delimiter,
        decimal_comma: delimiter != b',' && has_decimal_commas(&records),
        separator_line: false,
    }
}

/// The delimiter named by an Excel `sep=X` first line.
fn separator_line(sample: &[u8]) -> Option<u8> {
    let line_end = sample
        .iter()
        .position(|&b| b == b'\n' || b == b'\r')
        .unwrap_or(sample.len());
    let line = sample[..line_end].trim_ascii();
    match line.strip_prefix(b"sep=") {
        Some([d]) => Some(*d),
        Some(b"\\t") => Some(b'\t'),
        _ => None,
    }
}

/// The sample's records, each as a list of fields; the last is dropped unless `complete`.
fn split_records(sample: &[u8], delimiter: u8, complete: bool) -> Vec<Vec<Vec<u8>>> {
    let mut tokenizer = super::tokenizer::Tokenizer::new(sample, delimiter);
    let mut records = Vec::new();
    while let Ok(Some(_)) = tokenizer.next_record() {
        let fields = (0..tokenizer.len())
            .map(|i| tokenizer.field(i).to_vec())
            .collect();
        records.push(fields);
        if records.len() > SNIFF_RECORDS {
            break;
        }
    }
    if !complete || records.len() > SNIFF_RECORDS {
        records.pop();
    }
    records
}

/// Number of fields, not counting one empty trailing field.
fn effective_width(record: &[Vec<u8>]) -> usize {
    match record.last() {
        Some(last) if record.len() > 1 && last.trim_ascii().is_empty() => record.len() - 1,
        _ => record.len(),
    }
}

/// Whether a data record (not the header) holds a number written with a decimal comma.
fn has_decimal_commas(records: &[Vec<Vec<u8>>]) -> bool {
    records
        .iter()
        .skip(1)
        .flatten()
        .any(|f| looks_like_decimal_comma(f.trim_ascii()))
}

/// `-1,25`, `3,5e-2`, `,5`: digits with exactly one comma and no point.
fn looks_like_decimal_comma(field: &[u8]) -> bool {
    let body = field
        .strip_prefix(b"-")
        .or_else(|| field.strip_prefix(b"+"))
        .unwrap_or(field);
    let mantissa_end = body
        .iter()
        .position(|&b| b == b'e' || b == b'E')
        .unwrap_or(body.len());
    let mantissa = &body[..mantissa_end];
    let commas = mantissa.iter().filter(|&&b| b == b',').count();
    commas == 1 && mantissa.len() > 1 && mantissa.iter().all(|&b| b == b',' || b.is_ascii_digit())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn d(text: &str) -> Dialect {
        sniff(text.as_bytes(), true)
    }

    #[test]
    fn detects_comma_semicolon_and_tab() {
        assert_eq!(d("time,s1,s2\n0,1.5,2\n0.1,1,2\n").delimiter, b',');
        assert_eq!(d("time;s1;s2\n0;1.5;2\n0.1;1;2\n").delimiter, b';');
        assert_eq!(d("time\ts1\ts2\n0\t1.5\t2\n0.1\t1\t2\n").delimiter, b'\t');
        assert!(!d("time;s1\n0;1.5\n").decimal_comma);
    }

    #[test]
    fn semicolon_with_decimal_commas() {
        let dialect = d("Zeit (s);Beschl. (m/s2)\n0,000;1,25\n0,010;-3,5e-2\n");
        assert_eq!(dialect.delimiter, b';');
        assert!(dialect.decimal_comma);
        assert_eq!(dialect.delimiter_name(), "semicolon");
    }

    #[test]
    fn trailing_delimiter_on_data_rows_only_still_fits() {
        // As in the CESSIPy smartphone file: header without, rows with a trailing comma.
        let dialect = d("Time (s),X (m/s2),Y (m/s2)\n0.0,0.01,0.02,\n0.002,0.01,0.03,\n");
        assert_eq!(dialect.delimiter, b',');
        assert!(!dialect.decimal_comma);
    }

    #[test]
    fn quoted_header_with_commas_inside() {
        let dialect = d("\"time, s\",\"a (m/s2)\"\n0,1\n1,2\n");
        assert_eq!(dialect.delimiter, b',');
    }

    #[test]
    fn excel_sep_line_wins() {
        let dialect = d("sep=;\r\nt;a\r\n0;1,5\r\n");
        assert_eq!(dialect.delimiter, b';');
        assert!(dialect.separator_line);
        assert!(dialect.decimal_comma);
    }

    #[test]
    fn truncated_sample_ignores_the_cut_last_record() {
        let dialect = sniff(b"t;a;b\n0;1;2\n1;2", false);
        assert_eq!(dialect.delimiter, b';');
    }

    #[test]
    fn ragged_file_falls_back_to_the_best_candidate() {
        let dialect = d("t;a;b\n0;1;2\n1;2\n2;3;4\n");
        assert_eq!(dialect.delimiter, b';');
    }
}
