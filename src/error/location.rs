//! Source locations: a byte offset into a text turned into the line and column an editor
//! shows. The one implementation every TOML, JSON and CSV reader uses, so that they all count
//! the same way (lines 1-based, split at `\n`, `\r\n` or a lone `\r`; columns 1-based, in
//! characters, not bytes).

use std::path::Path;

use super::Location;

/// 1-based line and column of byte `offset` in `text`. An offset past the end is clamped to
/// the end; an offset inside a multi-byte character counts as that character.
pub fn line_column(text: &[u8], offset: usize) -> (usize, usize) {
    let offset = offset.min(text.len());
    let before = &text[..offset];
    let mut line = 1;
    let mut line_start = 0;
    let mut i = 0;
    while i < before.len() {
        match before[i] {
            b'\n' => {
                line += 1;
                line_start = i + 1;
            }
            // `\r\n` is one line end (counted at its `\n`); a lone `\r` is one too.
            b'\r' if text.get(i + 1) != Some(&b'\n') => {
                line += 1;
                line_start = i + 1;
            }
            _ => {}
        }
        i += 1;
    }
    // Characters, not bytes: count the bytes that start a UTF-8 character (invalid bytes
    // count as one character each).
    let column = 1 + before[line_start..]
        .iter()
        .filter(|&&b| (b & 0xC0) != 0x80)
        .count();
    (line, column)
}

/// The start of every line of a text, for many line look-ups in one large text (a model file
/// with thousands of items): counts lines exactly as [`line_column`] does.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct LineIndex {
    /// Byte offset of the first byte of each line; `starts[0] == 0`.
    starts: Vec<usize>,
    /// Length of the text in bytes (offsets past it are clamped).
    len: usize,
}

impl LineIndex {
    /// Indexes the lines of `text`.
    pub fn new(text: &[u8]) -> Self {
        let mut starts = vec![0];
        for (i, &b) in text.iter().enumerate() {
            let ends_line = b == b'\n' || (b == b'\r' && text.get(i + 1) != Some(&b'\n'));
            if ends_line {
                starts.push(i + 1);
            }
        }
        Self {
            starts,
            len: text.len(),
        }
    }

    /// 1-based line of byte `offset` (the same as `line_column(text, offset).0`).
    pub fn line(&self, offset: usize) -> usize {
        let offset = offset.min(self.len);
        // The number of line starts at or before `offset`; a line end at the very end of the
        // text starts no line that an offset can reach beyond the clamp.
        self.starts.partition_point(|&s| s <= offset)
    }
}

impl Location {
    /// The location of byte `offset` of `text`, read from `file`: file, line and column.
    pub fn in_text(file: impl AsRef<Path>, text: &[u8], offset: usize) -> Self {
        let (line, column) = line_column(text, offset);
        Location::file(file).line(line).column(column)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn first_byte_is_line_one_column_one() {
        assert_eq!(line_column(b"abc", 0), (1, 1));
        assert_eq!(line_column(b"", 0), (1, 1));
    }

    #[test]
    fn an_error_in_column_one_is_on_its_own_line() {
        // The bug of two former copies: `text[..offset].lines().count()` gave line 2 here.
        let text = b"a = 1\nb = 2\nc = x\n";
        assert_eq!(line_column(text, 12), (3, 1));
        assert_eq!(line_column(text, 16), (3, 5));
    }

    #[test]
    fn crlf_and_lone_cr_each_end_one_line() {
        let text = b"a\r\nb\rc\r\n\r\nd";
        assert_eq!(line_column(text, 3), (2, 1)); // b
        assert_eq!(line_column(text, 5), (3, 1)); // c
        assert_eq!(line_column(text, 10), (5, 1)); // d
        // The `\n` of a `\r\n` is still on the line it ends.
        assert_eq!(line_column(text, 2), (1, 3));
    }

    #[test]
    fn columns_count_characters() {
        let text = "x = \"m/s²\" oops".as_bytes();
        let offset = text.len() - 4;
        assert_eq!(line_column(text, offset), (1, 12));
    }

    #[test]
    fn offsets_past_the_end_are_clamped() {
        assert_eq!(line_column(b"ab\ncd", 99), (2, 3));
    }

    #[test]
    fn the_line_index_counts_lines_as_line_column_does() {
        for text in [
            &b"a = 1\nb = 2\nc = x\n"[..],
            b"a\r\nb\rc\r\n\r\nd",
            b"",
            b"\n\n",
            b"\r",
            "x = \"m/s\u{b2}\"\ny".as_bytes(),
        ] {
            let index = LineIndex::new(text);
            for offset in 0..=text.len() + 2 {
                assert_eq!(
                    index.line(offset),
                    line_column(text, offset).0,
                    "{text:?} at {offset}"
                );
            }
        }
    }

    #[test]
    fn location_in_text_names_file_line_and_column() {
        let loc = Location::in_text("job.toml", b"[a]\nx = ?\n", 8);
        assert_eq!(loc.to_string(), "job.toml, line 2, column 5");
    }
}
