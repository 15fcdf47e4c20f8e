//! Splitting CSV bytes into records and fields, counting lines exactly.
//!
//! Why not the `csv` crate: its record positions drift after blank lines and count CRLF line
//! ends one line late (`"a\r\n1\r\n\r\n2"` reports `2` on line 2), and every error message of
//! this module names a line "as a text editor counts". The format handled here is RFC 4180
//! plus what real exports do:
//! - any single-byte delimiter (the dialect sniffer picks it);
//! - `\n`, `\r\n` and a lone `\r` all end a line;
//! - a field that starts with `"` is quoted: it may contain delimiters and `""` for a literal
//!   quote; bytes after the closing quote are kept (lenient, like most readers). A quoted field
//!   may NOT span lines: in a recording no value or channel name holds a line end, and a stray
//!   quote (a header `time,a,"b`) would otherwise swallow every row up to the next quote
//!   without a word. A quote still open at the end of its line is an error naming the line and
//!   column where it opened ([`TokenError::UnclosedQuote`]);
//! - empty lines are skipped (but still counted);
//! - a UTF-8 byte-order mark at the very start is dropped.
//!
//! The reader is buffered and streaming: memory is one buffer (256 KiB, grown only for a
//! single record longer than that) plus the current record's fields.

use std::io::{self, Read};

/// Initial size of the read buffer in bytes.
const BUFFER_BYTES: usize = 256 * 1024;

/// The UTF-8 byte-order mark.
const UTF8_BOM: &[u8] = b"\xEF\xBB\xBF";

/// What can go wrong while splitting records.
#[derive(Debug)]
pub(crate) enum TokenError {
    /// Reading the input failed.
    Io(io::Error),
    /// A quoted field opened at this 1-based line and column (in characters) is not closed
    /// on its line.
    UnclosedQuote { line: usize, column: usize },
}

impl From<io::Error> for TokenError {
    fn from(e: io::Error) -> Self {
        Self::Io(e)
    }
}

/// Outcome of scanning the buffered bytes for one record.
enum Scan {
    /// A record ends `consumed` bytes after the buffer start and spans `newlines` line ends.
    Complete {
        consumed: usize,
        newlines: usize,
        blank: bool,
    },
    /// The buffer ends inside the record: read more input first.
    NeedMore,
    /// No input left.
    End,
    /// A quote opened at byte `at` of the record is still open at the line end.
    UnclosedQuote { at: usize },
}

/// A streaming CSV tokenizer over any [`Read`].
pub(crate) struct Tokenizer<R> {
    reader: R,
    buf: Vec<u8>,
    start: usize,
    end: usize,
    eof: bool,
    started: bool,
    line: usize,
    delimiter: u8,
    /// `special[b]`: byte `b` is the delimiter, a quote or a line end.
    special: [bool; 256],
    /// Field spans: into `buf` from `record_base` (fast path), or into `unquoted`.
    spans: Vec<(usize, usize)>,
    record_base: usize,
    copied: bool,
    unquoted: Vec<u8>,
}

impl<R: Read> Tokenizer<R> {
    /// A tokenizer reading from `reader`, splitting fields at `delimiter`.
    pub(crate) fn new(reader: R, delimiter: u8) -> Self {
        let mut t = Self {
            reader,
            buf: vec![0; BUFFER_BYTES],
            start: 0,
            end: 0,
            eof: false,
            started: false,
            line: 1,
            delimiter,
            special: [false; 256],
            spans: Vec::with_capacity(32),
            record_base: 0,
            copied: false,
            unquoted: Vec::new(),
        };
        t.set_delimiter(delimiter);
        t
    }

    /// Changes the delimiter (before the first record is read).
    pub(crate) fn set_delimiter(&mut self, delimiter: u8) {
        self.delimiter = delimiter;
        self.special = [false; 256];
        for b in [delimiter, b'"', b'\n', b'\r'] {
            self.special[b as usize] = true;
        }
    }

    /// The first `max_bytes` bytes of the input (fewer at the end of the input), without
    /// consuming them, and whether that is the whole input. Used for dialect sniffing.
    pub(crate) fn peek(&mut self, max_bytes: usize) -> io::Result<(&[u8], bool)> {
        while self.end - self.start < max_bytes && !self.eof {
            self.fill()?;
        }
        let stop = self.end.min(self.start + max_bytes);
        let complete = self.eof && stop == self.end;
        Ok((&self.buf[self.start..stop], complete))
    }

    /// Reads the next non-blank record. Returns its first line (1-based), or `None` at the
    /// end of the input. Its fields are then available through [`Tokenizer::field`].
    pub(crate) fn next_record(&mut self) -> Result<Option<usize>, TokenError> {
        loop {
            let scan = match self.scan_plain() {
                Some(scan) => scan,
                None => self.scan_quoted(),
            };
            match scan {
                Scan::Complete {
                    consumed,
                    newlines,
                    blank,
                } => {
                    let record_line = self.line;
                    self.record_base = self.start;
                    self.start += consumed;
                    self.line += newlines;
                    if blank {
                        continue;
                    }
                    return Ok(Some(record_line));
                }
                Scan::NeedMore => self.fill()?,
                Scan::End => return Ok(None),
                Scan::UnclosedQuote { at } => {
                    let record = &self.buf[self.start..self.start + at];
                    let column = 1 + record.iter().filter(|&&b| (b & 0xC0) != 0x80).count();
                    return Err(TokenError::UnclosedQuote {
                        line: self.line,
                        column,
                    });
                }
            }
        }
    }

    /// Number of fields in the current record.
    pub(crate) fn len(&self) -> usize {
        self.spans.len()
    }

    /// Field `i` of the current record (quotes removed, `""` unescaped).
    #[inline]
    pub(crate) fn field(&self, i: usize) -> &[u8] {
        let (from, to) = self.spans[i];
        if self.copied {
            &self.unquoted[from..to]
        } else {
            &self.buf[self.record_base + from..self.record_base + to]
        }
    }

    /// Reads more input into the buffer, compacting or growing it as needed.
    fn fill(&mut self) -> io::Result<()> {
        if self.eof {
            return Ok(());
        }
        if self.start > 0 {
            self.buf.copy_within(self.start..self.end, 0);
            self.end -= self.start;
            self.start = 0;
        }
        if self.end == self.buf.len() {
            let new_len = self.buf.len() * 2;
            self.buf.resize(new_len, 0);
        }
        loop {
            match self.reader.read(&mut self.buf[self.end..]) {
                Ok(0) => {
                    self.eof = true;
                    break;
                }
                Ok(n) => {
                    self.end += n;
                    break;
                }
                Err(e) if e.kind() == io::ErrorKind::Interrupted => continue,
                Err(e) => return Err(e),
            }
        }
        if !self.started && (self.end >= UTF8_BOM.len() || self.eof) {
            self.started = true;
            if self.buf[..self.end].starts_with(UTF8_BOM) {
                self.start = UTF8_BOM.len();
            }
        }
        Ok(())
    }

    /// Scans a record without quotes, recording field spans into the buffer. `None` if the
    /// record holds a quote (then [`Tokenizer::scan_quoted`] takes over).
    fn scan_plain(&mut self) -> Option<Scan> {
        if !self.started && !self.eof {
            // The byte-order-mark check needs the first bytes.
            return Some(Scan::NeedMore);
        }
        let at_eof = self.eof;
        let data = &self.buf[self.start..self.end];
        self.spans.clear();
        self.copied = false;
        if data.is_empty() {
            return Some(if at_eof { Scan::End } else { Scan::NeedMore });
        }
        let mut field_start = 0;
        let mut i = 0;
        loop {
            while i < data.len() && !self.special[data[i] as usize] {
                i += 1;
            }
            if i == data.len() {
                if !at_eof {
                    return Some(Scan::NeedMore);
                }
                self.spans.push((field_start, i));
                return Some(Scan::Complete {
                    consumed: i,
                    newlines: 0,
                    blank: false,
                });
            }
            let b = data[i];
            if b == self.delimiter {
                self.spans.push((field_start, i));
                i += 1;
                field_start = i;
            } else if b == b'"' {
                return None;
            } else {
                let consumed = if b == b'\r' {
                    if i + 1 == data.len() && !at_eof {
                        return Some(Scan::NeedMore);
                    }
                    if data.get(i + 1) == Some(&b'\n') {
                        i + 2
                    } else {
                        i + 1
                    }
                } else {
                    i + 1
                };
                self.spans.push((field_start, i));
                return Some(Scan::Complete {
                    consumed,
                    newlines: 1,
                    blank: i == 0,
                });
            }
        }
    }

    /// Scans a record that holds quotes, unescaping its fields into `unquoted`.
    fn scan_quoted(&mut self) -> Scan {
        let at_eof = self.eof;
        let data = &self.buf[self.start..self.end];
        let fields = &mut self.unquoted;
        let spans = &mut self.spans;
        fields.clear();
        spans.clear();
        self.copied = true;
        let d = self.delimiter;
        let mut i = 0;
        let mut field_start = 0;
        let mut at_field_start = true;
        let mut in_quotes = false;
        let mut quote_at = 0;
        loop {
            if i >= data.len() {
                if !at_eof {
                    return Scan::NeedMore;
                }
                if in_quotes {
                    return Scan::UnclosedQuote { at: quote_at };
                }
                spans.push((field_start, fields.len()));
                return Scan::Complete {
                    consumed: i,
                    newlines: 0,
                    blank: false,
                };
            }
            let b = data[i];
            if in_quotes {
                match b {
                    b'"' => {
                        if i + 1 >= data.len() && !at_eof {
                            return Scan::NeedMore;
                        }
                        if data.get(i + 1) == Some(&b'"') {
                            fields.push(b'"');
                            i += 2;
                        } else {
                            in_quotes = false;
                            i += 1;
                        }
                    }
                    b'\n' | b'\r' => return Scan::UnclosedQuote { at: quote_at },
                    _ => {
                        fields.push(b);
                        i += 1;
                    }
                }
                continue;
            }
            if b == d {
                spans.push((field_start, fields.len()));
                field_start = fields.len();
                at_field_start = true;
                i += 1;
            } else if b == b'\n' || b == b'\r' {
                let consumed = if b == b'\r' {
                    if i + 1 >= data.len() && !at_eof {
                        return Scan::NeedMore;
                    }
                    if data.get(i + 1) == Some(&b'\n') {
                        i + 2
                    } else {
                        i + 1
                    }
                } else {
                    i + 1
                };
                spans.push((field_start, fields.len()));
                return Scan::Complete {
                    consumed,
                    newlines: 1,
                    blank: false,
                };
            } else if b == b'"' && at_field_start {
                in_quotes = true;
                quote_at = i;
                at_field_start = false;
                i += 1;
            } else {
                fields.push(b);
                at_field_start = false;
                i += 1;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// All records of `text` as (line, fields).
    fn records(text: &[u8], delimiter: u8) -> Vec<(usize, Vec<String>)> {
        let mut t = Tokenizer::new(text, delimiter);
        let mut out = Vec::new();
        while let Some(line) = t.next_record().unwrap() {
            let fields = (0..t.len())
                .map(|i| String::from_utf8_lossy(t.field(i)).into_owned())
                .collect();
            out.push((line, fields));
        }
        out
    }

    fn row(line: usize, fields: &[&str]) -> (usize, Vec<String>) {
        (line, fields.iter().map(|s| s.to_string()).collect())
    }

    #[test]
    fn counts_lines_across_blank_lines() {
        let r = records(b"a,b\n1,2\n\n\n3,4\n5,6", b',');
        assert_eq!(
            r,
            vec![
                row(1, &["a", "b"]),
                row(2, &["1", "2"]),
                row(5, &["3", "4"]),
                row(6, &["5", "6"])
            ]
        );
    }

    #[test]
    fn crlf_and_lone_cr_end_lines() {
        let r = records(b"a;b\r\n1;2\r\n\r\n3;4\r\n", b';');
        assert_eq!(
            r,
            vec![
                row(1, &["a", "b"]),
                row(2, &["1", "2"]),
                row(4, &["3", "4"])
            ]
        );
        let r = records(b"a\rb\r\rc", b',');
        assert_eq!(r, vec![row(1, &["a"]), row(2, &["b"]), row(4, &["c"])]);
    }

    #[test]
    fn quoted_fields_hold_delimiters_and_quotes() {
        let r = records(b"\"a,1\",\"say \"\"hi\"\"\"\n\"two\",x\n3,4\n", b',');
        assert_eq!(
            r,
            vec![
                row(1, &["a,1", "say \"hi\""]),
                row(2, &["two", "x"]),
                row(3, &["3", "4"])
            ]
        );
    }

    /// The error of the first record that fails, as (line, column).
    fn unclosed(text: &[u8]) -> (usize, usize) {
        let mut t = Tokenizer::new(text, b',');
        loop {
            match t.next_record() {
                Ok(Some(_)) => continue,
                Ok(None) => panic!("no error in {:?}", String::from_utf8_lossy(text)),
                Err(TokenError::UnclosedQuote { line, column }) => return (line, column),
                Err(TokenError::Io(e)) => panic!("{e}"),
            }
        }
    }

    #[test]
    fn a_quote_open_at_the_line_end_is_an_error_where_it_opened() {
        // The header `time,a,"b` with a stray quote 3000 rows later used to swallow every row
        // in between into one channel name.
        let mut text = b"time,a,\"b\n".to_vec();
        for k in 0..3000 {
            text.extend_from_slice(format!("{k},1,2\n").as_bytes());
        }
        text.extend_from_slice(b"3000,1,2\"\n3001,1,2\n");
        assert_eq!(unclosed(&text), (1, 8));
        // A quoted field spanning lines, with CRLF, after a BOM and a blank line.
        assert_eq!(unclosed(b"\xEF\xBB\xBFt,x\r\n\r\n0,\"1\r\n2\"\r\n"), (3, 3));
        // Still open at the end of the input; columns count characters, not bytes.
        assert_eq!(unclosed("t,x²\n0,1\n1,\"2".as_bytes()), (3, 3));
        assert_eq!(unclosed("x²,\"y".as_bytes()), (1, 4));
    }

    #[test]
    fn trailing_delimiter_gives_an_empty_last_field() {
        let r = records(b"t,x\n0.0,1.5,\n", b',');
        assert_eq!(r, vec![row(1, &["t", "x"]), row(2, &["0.0", "1.5", ""])]);
    }

    #[test]
    fn bom_is_dropped_and_line_one_stays_line_one() {
        let r = records(b"\xEF\xBB\xBFtime,s1\n0,1\n", b',');
        assert_eq!(r, vec![row(1, &["time", "s1"]), row(2, &["0", "1"])]);
    }

    #[test]
    fn records_longer_than_the_buffer_and_split_reads_work() {
        // A reader that hands out one byte at a time exercises every buffer boundary.
        struct Trickle<'a>(&'a [u8]);
        impl Read for Trickle<'_> {
            fn read(&mut self, out: &mut [u8]) -> io::Result<usize> {
                if self.0.is_empty() || out.is_empty() {
                    return Ok(0);
                }
                out[0] = self.0[0];
                self.0 = &self.0[1..];
                Ok(1)
            }
        }
        let text = b"\xEF\xBB\xBFa,\"q\"\"x\"\r\n1,2\r\n\r\n3,4\r";
        let mut t = Tokenizer::new(Trickle(text), b',');
        let mut got = Vec::new();
        while let Some(line) = t.next_record().unwrap() {
            got.push((line, t.len(), t.field(t.len() - 1).to_vec()));
        }
        assert_eq!(
            got,
            vec![
                (1, 2, b"q\"x".to_vec()),
                (2, 2, b"2".to_vec()),
                (4, 2, b"4".to_vec())
            ]
        );

        let long = format!("h\n{}\n", "9".repeat(3 * BUFFER_BYTES));
        let r = records(long.as_bytes(), b',');
        assert_eq!(r.len(), 2);
        assert_eq!(r[1].1[0].len(), 3 * BUFFER_BYTES);
    }

    #[test]
    fn peek_does_not_consume() {
        let mut t = Tokenizer::new(&b"a,b\n1,2\n"[..], b',');
        let (head, complete) = t.peek(4).unwrap();
        assert_eq!(head, b"a,b\n");
        assert!(!complete);
        let (all, complete) = t.peek(1000).unwrap();
        assert_eq!(all.len(), 8);
        assert!(complete);
        assert_eq!(t.next_record().unwrap(), Some(1));
        assert_eq!(t.field(1), b"b");
    }
}
