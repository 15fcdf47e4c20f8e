//! The crate's error type.
//!
//! Every error carries enough context for one readable line to the user (file, line, column or
//! parameter, and what was expected). The CLI maps [`Error::exit_code`] to the process exit
//! status: 2 for bad input or usage, 1 for a run that started but could not finish (the
//! analysis failed, or its results could not be written).
//!
//! [`location`] turns byte offsets into the line and column every message names.

pub mod location;

use std::path::{Path, PathBuf};

/// Result alias used throughout the crate.
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// Where in an input file something went wrong. Fields that do not apply are `None`.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Location {
    /// The file, as the user named it.
    pub file: Option<PathBuf>,
    /// 1-based line number.
    pub line: Option<usize>,
    /// 1-based column number, or a column name.
    pub column: Option<String>,
}

impl Location {
    /// A location naming a file only.
    pub fn file(path: impl AsRef<Path>) -> Self {
        Self {
            file: Some(path.as_ref().to_path_buf()),
            ..Self::default()
        }
    }

    /// Adds a 1-based line number.
    pub fn line(mut self, line: usize) -> Self {
        self.line = Some(line);
        self
    }

    /// Adds a column (number or name).
    pub fn column(mut self, column: impl ToString) -> Self {
        self.column = Some(column.to_string());
        self
    }
}

impl std::fmt::Display for Location {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let mut parts = Vec::new();
        if let Some(file) = &self.file {
            parts.push(file.display().to_string());
        }
        if let Some(line) = self.line {
            parts.push(format!("line {line}"));
        }
        if let Some(column) = &self.column {
            parts.push(format!("column {column}"));
        }
        write!(f, "{}", parts.join(", "))
    }
}

/// All errors the library reports.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// Input data that cannot be used: a malformed file, an invalid value.
    #[error("{location}: {message}")]
    InvalidInput { location: Location, message: String },

    /// A parameter (CLI flag, job-file key, function argument) outside its allowed range.
    #[error("invalid parameter `{name}`: {message}")]
    InvalidParameter { name: String, message: String },

    /// Reading an input file failed (missing, unreadable, not a regular file).
    #[error("{}: {source}", path.display())]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },

    /// Writing a result file failed part-way (disk full, permissions changed, ...): not bad
    /// input, so exit status 1.
    #[error("cannot write {}: {source}", path.display())]
    Write {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },

    /// The analysis ran on valid input but could not produce a result (no convergence,
    /// singular matrix, no modes found, ...).
    #[error("analysis failed: {0}")]
    Analysis(String),
}

impl Error {
    /// An [`Error::InvalidInput`] at `location`.
    pub fn input(location: Location, message: impl Into<String>) -> Self {
        Self::InvalidInput {
            location,
            message: message.into(),
        }
    }

    /// An [`Error::InvalidParameter`] for the parameter `name`.
    pub fn parameter(name: impl Into<String>, message: impl Into<String>) -> Self {
        Self::InvalidParameter {
            name: name.into(),
            message: message.into(),
        }
    }

    /// An [`Error::Io`] for `path`.
    pub fn io(path: impl AsRef<Path>, source: std::io::Error) -> Self {
        Self::Io {
            path: path.as_ref().to_path_buf(),
            source,
        }
    }

    /// An [`Error::Write`] for `path`.
    pub fn write(path: impl AsRef<Path>, source: std::io::Error) -> Self {
        Self::Write {
            path: path.as_ref().to_path_buf(),
            source,
        }
    }

    /// An [`Error::Analysis`].
    pub fn analysis(message: impl Into<String>) -> Self {
        Self::Analysis(message.into())
    }

    /// Process exit code for this error: 2 for bad input or usage (including an input file
    /// that cannot be read), 1 for a run that started but could not finish: a failed
    /// analysis or a result file that could not be written.
    pub fn exit_code(&self) -> i32 {
        match self {
            Self::InvalidInput { .. } | Self::InvalidParameter { .. } | Self::Io { .. } => 2,
            Self::Write { .. } | Self::Analysis(_) => 1,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn location_names_file_line_and_column() {
        let e = Error::input(
            Location::file("run.csv").line(12).column("s2"),
            "expected a number, found `abc`",
        );
        assert_eq!(
            e.to_string(),
            "run.csv, line 12, column s2: expected a number, found `abc`"
        );
        assert_eq!(e.exit_code(), 2);
    }

    #[test]
    fn analysis_failure_exits_with_one() {
        assert_eq!(Error::analysis("no peaks").exit_code(), 1);
    }

    #[test]
    fn a_failed_write_is_not_bad_input() {
        let e = Error::write(
            "out/modes.json",
            std::io::Error::new(std::io::ErrorKind::StorageFull, "No space left on device"),
        );
        assert_eq!(e.exit_code(), 1);
        assert_eq!(
            e.to_string(),
            "cannot write out/modes.json: No space left on device"
        );
        assert!(std::error::Error::source(&e).is_some());
    }
}
