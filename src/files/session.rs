//! The record of one command run: which files it may not overwrite, which it read and which
//! it wrote.
//!
//! The CLI opens a session before a command starts ([`begin`]) with the output files that
//! already exist where the command will write; every input read through [`crate::files`]
//! (and every input the CLI names up front, [`declare_input`]) is compared with them by
//! identity (device and inode: the same file under another name, through a symbolic link or
//! a hard link, counts as the same), so a command is refused before it starts work when it
//! would overwrite one of its own inputs. [`crate::report::output`] asks [`check_output`]
//! before it replaces a file, records what it wrote with [`note_output`], and the CLI takes
//! the record with [`end`] to write the run manifest.
//!
//! Without a session (library use, tests) nothing is recorded and nothing is refused. There
//! is one session per process at a time; the CLI runs commands one after another.

use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::time::SystemTime;

use crate::error::{Error, Result};

/// The identity of a file: the same for every name (hard link, symbolic link, `./x`) of it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FileId(Identity);

#[cfg(unix)]
type Identity = (u64, u64);
#[cfg(not(unix))]
type Identity = PathBuf;

impl FileId {
    /// The identity of the existing file `path` (symbolic links followed), if it exists.
    pub fn of(path: &Path) -> Option<Self> {
        #[cfg(unix)]
        {
            use std::os::unix::fs::MetadataExt;
            let m = std::fs::metadata(path).ok()?;
            Some(Self((m.dev(), m.ino())))
        }
        #[cfg(not(unix))]
        {
            std::fs::canonicalize(path).ok().map(Self)
        }
    }

    #[cfg(unix)]
    fn from_metadata(_path: &Path, meta: &std::fs::Metadata) -> Option<Self> {
        use std::os::unix::fs::MetadataExt;
        Some(Self((meta.dev(), meta.ino())))
    }

    #[cfg(not(unix))]
    fn from_metadata(path: &Path, _meta: &std::fs::Metadata) -> Option<Self> {
        Self::of(path)
    }
}

/// An existing file the run would write: it must not be one of the run's inputs.
#[derive(Debug, Clone)]
pub struct Protected {
    /// The output file, as the command would name it.
    pub path: PathBuf,
    /// The option that chose it (`out`), for the message; `None` for a file the command
    /// chose itself.
    pub option: Option<String>,
    /// Its identity.
    pub id: FileId,
}

/// An input file the run read.
#[derive(Debug, Clone)]
pub struct InputRecord {
    /// The path as given (as the user or the job file named it, resolved against the job).
    pub path: PathBuf,
    /// Its identity when it was opened.
    pub id: Option<FileId>,
    /// Size in bytes when it was opened.
    pub bytes: u64,
    /// Modification time when it was opened (to tell whether it changed during the run).
    pub modified: Option<SystemTime>,
}

/// A file the run wrote (renamed into place, complete).
#[derive(Debug, Clone)]
pub struct OutputRecord {
    /// The path written.
    pub path: PathBuf,
    /// Size in bytes.
    pub bytes: u64,
    /// SHA-256 of the content, lower-case hex.
    pub sha256: String,
}

/// What a finished session recorded.
#[derive(Debug, Clone, Default)]
pub struct Record {
    /// Inputs read, in the order first read, each once.
    pub inputs: Vec<InputRecord>,
    /// Files written, in order, each once (the last write of a path counts).
    pub outputs: Vec<OutputRecord>,
}

#[derive(Debug, Default)]
struct State {
    protected: Vec<Protected>,
    record: Record,
    /// Files to delete just before the first output is written (the previous run manifest:
    /// from then on the directory no longer holds that complete set).
    remove_before_first_write: Vec<PathBuf>,
}

static STATE: Mutex<Option<State>> = Mutex::new(None);

fn with_state<T>(f: impl FnOnce(&mut State) -> T) -> Option<T> {
    let mut guard = STATE
        .lock()
        .unwrap_or_else(|poisoned| poisoned.into_inner());
    guard.as_mut().map(f)
}

/// Starts a session protecting the existing output files `protected`; `remove_before_first_write`
/// are deleted right before the first output file is written. Replaces any earlier session.
pub fn begin(protected: Vec<Protected>, remove_before_first_write: Vec<PathBuf>) {
    let mut guard = STATE
        .lock()
        .unwrap_or_else(|poisoned| poisoned.into_inner());
    *guard = Some(State {
        protected,
        record: Record::default(),
        remove_before_first_write,
    });
}

/// Ends the session and returns what it recorded (`None` if none was open).
pub fn end() -> Option<Record> {
    let mut guard = STATE
        .lock()
        .unwrap_or_else(|poisoned| poisoned.into_inner());
    guard.take().map(|s| s.record)
}

/// The files written so far in the open session, in order (empty without a session).
pub fn outputs() -> Vec<OutputRecord> {
    with_state(|s| s.record.outputs.clone()).unwrap_or_default()
}

/// Whether a session is open.
pub fn active() -> bool {
    with_state(|_| ()).is_some()
}

fn conflict(input: &Path, out: &Protected) -> Error {
    Error::parameter(
        out.option.as_deref().unwrap_or("output"),
        format!(
            "the output `{}` is the input `{}` (the same file{}): the run would overwrite its \
             own input; choose another output {}",
            out.path.display(),
            input.display(),
            if std::fs::canonicalize(&out.path).ok() == std::fs::canonicalize(input).ok() {
                String::new()
            } else {
                " under another name or link".to_string()
            },
            if out.option.is_some() {
                "directory or file"
            } else {
                "location"
            }
        ),
    )
}

/// Checks an input named up front (on the command line) against the protected outputs, and
/// that it is a regular file; records it. A path that does not exist is left to the command
/// to report.
pub fn declare_input(path: &Path) -> Result<()> {
    let Ok(meta) = std::fs::metadata(path) else {
        return Ok(());
    };
    if !meta.is_file() {
        return Err(Error::input(
            crate::error::Location::file(path),
            if meta.is_dir() {
                "is a directory, not a regular file: name a file to read"
            } else {
                "is a device, FIFO or socket, not a regular file: name a file to read"
            },
        ));
    }
    note_input(path, &meta)
}

/// Records the input `path` (opened, with metadata `meta`); an error if it is one of the
/// protected outputs.
pub(crate) fn note_input(path: &Path, meta: &std::fs::Metadata) -> Result<()> {
    let id = FileId::from_metadata(path, meta);
    with_state(|s| {
        if let Some(out) = s.protected.iter().find(|p| id.as_ref() == Some(&p.id)) {
            return Err(conflict(path, out));
        }
        let known = s
            .record
            .inputs
            .iter()
            .any(|r| r.path == path || (id.is_some() && r.id == id));
        if !known {
            s.record.inputs.push(InputRecord {
                path: path.to_path_buf(),
                id,
                bytes: meta.len(),
                modified: meta.modified().ok(),
            });
        }
        Ok(())
    })
    .unwrap_or(Ok(()))
}

/// Refuses to replace `path` if it is (a name of) an input of the run. Called right before
/// an output file is renamed into place; also deletes the previous manifest before the first
/// output is written.
pub fn check_output(path: &Path) -> Result<()> {
    let id = FileId::of(path);
    with_state(|s| {
        if let Some(id) = &id
            && let Some(input) = s.record.inputs.iter().find(|r| r.id.as_ref() == Some(id))
        {
            return Err(conflict(
                &input.path,
                &Protected {
                    path: path.to_path_buf(),
                    option: None,
                    id: id.clone(),
                },
            ));
        }
        for stale in s.remove_before_first_write.drain(..) {
            match std::fs::remove_file(&stale) {
                Ok(()) => {}
                Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
                Err(e) => return Err(Error::write(&stale, e)),
            }
        }
        Ok(())
    })
    .unwrap_or(Ok(()))
}

/// Records a file written (complete and in place).
pub fn note_output(path: &Path, bytes: u64, sha256: String) {
    with_state(|s| {
        s.record.outputs.retain(|o| o.path != path);
        s.record.outputs.push(OutputRecord {
            path: path.to_path_buf(),
            bytes,
            sha256,
        });
    });
}
