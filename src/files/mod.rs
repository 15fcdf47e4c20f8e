//! Input files: read within bounds, and recorded for the run manifest.
//!
//! Every file a command reads (a recording, a model, a job and the files it names) goes
//! through here, so that
//! - only regular files are read: a device (`/dev/zero`), a FIFO or a directory named as an
//!   input is refused before it is opened for reading, instead of reading until memory runs
//!   out or blocking forever;
//! - a file larger than its kind's limit is refused with its size and the limit
//!   ([`TEXT_LIMIT_BYTES`] for configuration files, [`MODEL_LIMIT_BYTES`] for models and
//!   results read back), and the limit also holds for a file that grows while it is read;
//! - text that is not UTF-8 is an error naming the line and column of the first bad byte;
//! - the [`session`] knows what was read, for the run manifest and to refuse an output that
//!   would overwrite an input.
//!
//! The module comes before every pipeline module and uses only [`crate::error`].

pub mod session;

use std::fs::File;
use std::io::Read;
use std::path::Path;

use crate::error::{Error, Location, Result};

/// Largest configuration file read (job, sensor layout, ride, synth and generator TOML):
/// 16 MiB, about a thousand times the shipped ones.
pub const TEXT_LIMIT_BYTES: u64 = 16 << 20;

/// Largest model or result file read back (model TOML, `modes.json`, `reduced.json`):
/// 256 MiB. The largest model `generate` writes (mesh 40) is about 6 MB.
pub const MODEL_LIMIT_BYTES: u64 = 256 << 20;

/// Opens `path` for reading if it is a regular file (symbolic links are followed to one) and
/// records it in the [`session`]. The size is not limited: for recordings read as a stream.
pub fn open_input(path: &Path) -> Result<File> {
    let meta = std::fs::metadata(path).map_err(|e| Error::io(path, e))?;
    check_regular(path, &meta)?;
    // Checked again on the open file: the name could have been replaced in between.
    let file = File::open(path).map_err(|e| Error::io(path, e))?;
    let meta = file.metadata().map_err(|e| Error::io(path, e))?;
    check_regular(path, &meta)?;
    session::note_input(path, &meta)?;
    Ok(file)
}

/// Reads the whole regular file `path`, at most `limit` bytes (see [`open_input`]).
pub fn read_input(path: &Path, limit: u64) -> Result<Vec<u8>> {
    let file = open_input(path)?;
    let len = file.metadata().map_err(|e| Error::io(path, e))?.len();
    if len > limit {
        return Err(too_large(path, len, limit));
    }
    let mut bytes = Vec::with_capacity(len as usize);
    file.take(limit + 1)
        .read_to_end(&mut bytes)
        .map_err(|e| Error::io(path, e))?;
    if bytes.len() as u64 > limit {
        return Err(too_large(path, bytes.len() as u64, limit));
    }
    Ok(bytes)
}

/// Reads the regular file `path` (at most `limit` bytes) as UTF-8 text; invalid UTF-8 is an
/// error naming the line and column of the first bad byte.
pub fn read_text(path: &Path, limit: u64) -> Result<String> {
    let bytes = read_input(path, limit)?;
    String::from_utf8(bytes).map_err(|e| {
        let offset = e.utf8_error().valid_up_to();
        let bytes = e.into_bytes();
        Error::input(
            Location::in_text(path, &bytes, offset),
            format!(
                "invalid UTF-8 (byte 0x{:02X}): the file must be UTF-8 text",
                bytes[offset]
            ),
        )
    })
}

fn check_regular(path: &Path, meta: &std::fs::Metadata) -> Result<()> {
    if meta.is_file() {
        return Ok(());
    }
    let kind = if meta.is_dir() {
        "a directory"
    } else {
        "a device, FIFO or socket"
    };
    Err(Error::input(
        Location::file(path),
        format!("is {kind}, not a regular file: name a file to read"),
    ))
}

fn too_large(path: &Path, len: u64, limit: u64) -> Error {
    Error::input(
        Location::file(path),
        format!(
            "the file is {} MiB, more than the {} MiB this kind of input may have: is it the \
             right file?",
            len.div_ceil(1 << 20),
            limit >> 20
        ),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_device_is_refused_before_it_is_read() {
        let e = read_text(Path::new("/dev/zero"), TEXT_LIMIT_BYTES).unwrap_err();
        assert_eq!(e.exit_code(), 2);
        assert!(e.to_string().contains("not a regular file"), "{e}");
        let dir = tempfile::tempdir().unwrap();
        let e = read_text(dir.path(), TEXT_LIMIT_BYTES).unwrap_err();
        assert!(e.to_string().contains("is a directory"), "{e}");
    }

    #[test]
    fn a_file_over_the_limit_is_refused_with_its_size() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("big.toml");
        std::fs::write(&path, vec![b'#'; 3 << 20]).unwrap();
        let e = read_text(&path, 2 << 20).unwrap_err().to_string();
        assert!(e.contains("3 MiB") && e.contains("2 MiB"), "{e}");
        assert_eq!(read_text(&path, 4 << 20).unwrap().len(), 3 << 20);
    }

    #[test]
    fn invalid_utf8_names_its_line_and_column() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("job.toml");
        std::fs::write(&path, b"name = \"a\"\nunit = \"m/s\xB2\"\n").unwrap();
        let e = read_text(&path, TEXT_LIMIT_BYTES).unwrap_err().to_string();
        assert!(
            e.contains("line 2, column 12") && e.contains("0xB2") && e.contains("UTF-8"),
            "{e}"
        );
    }

    #[test]
    fn a_missing_file_is_an_io_error_naming_it() {
        let e = read_text(Path::new("no/such/file.toml"), TEXT_LIMIT_BYTES).unwrap_err();
        assert!(matches!(e, Error::Io { .. }) && e.to_string().contains("file.toml"));
    }
}
