//! Writing result files: atomically, so that nothing is ever left half-written, and never
//! over an input.
//!
//! Every file goes to a temporary sibling first (same directory, so the rename cannot cross
//! file systems) and is renamed over the target only when it is complete. The temporary file
//! is created exclusively (`create_new`: it fails on any existing name, a planted symbolic
//! link included, so nothing outside the output directory can be written through it) under
//! an unpredictable name, `.<name>.<16 random hex digits>.em-tmp`, and removed on any error.
//!
//! With a command run open ([`RunOutputs`], which the CLI opens around every command) the
//! writes are also recorded, the target is checked not to be one of the run's inputs, and
//! the run manifest `run.json` is written last (see [`RunOutputs`]).

use std::fs::File;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::SystemTime;

use serde::Serialize;
use sha2::{Digest, Sha256};

use crate::error::{Error, Result};
use crate::files::session::{self, FileId, Protected};

/// File name of the run manifest in an output directory.
pub const MANIFEST_FILE: &str = "run.json";

/// Schema of the run manifest.
pub const MANIFEST_FORMAT: &str = "enterprise-modal/run/v1";

/// Suffix of the temporary files (also how a later run recognises them as its own).
const TEMP_SUFFIX: &str = ".em-tmp";

/// Writes `bytes` to `path` atomically (temporary file in the same directory, then rename).
///
/// A reader sees either the old file or the complete new one, never a partial write: the
/// rename is atomic on POSIX file systems. The data is not forced to disk (`fsync`): that costs
/// about 10 ms per file, more than a whole `identify` run, and protects only against a power
/// failure, after which a report is simply regenerated. A failure is an [`Error::Write`]
/// (exit status 1), and the temporary file is removed.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    write_file(path, bytes, true)
}

fn write_file(path: &Path, bytes: &[u8], record: bool) -> Result<()> {
    let dir = parent_dir(path);
    let file_name = path
        .file_name()
        .ok_or_else(|| {
            Error::parameter("output path", format!("`{}` names no file", path.display()))
        })?
        .to_string_lossy()
        .into_owned();
    if record {
        session::check_output(path)?;
    }
    let (tmp, mut file) = create_temp(&dir, &file_name).map_err(|e| Error::write(path, e))?;
    let result = file
        .write_all(bytes)
        .and_then(|()| file.flush())
        .and_then(|()| {
            drop(file);
            std::fs::rename(&tmp, path)
        });
    if let Err(source) = result {
        let _ = std::fs::remove_file(&tmp);
        return Err(Error::write(path, source));
    }
    if record {
        session::note_output(path, bytes.len() as u64, sha256_hex(bytes));
    }
    Ok(())
}

/// The directory `path` is in (`.` for a bare file name).
fn parent_dir(path: &Path) -> PathBuf {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    }
}

/// 64 unpredictable bits: std's per-process random hash keys mixed with the time, the process
/// and a counter (no dependency on a random-number crate; not for cryptography, only so that
/// a name cannot be guessed and planted in advance).
fn random_u64() -> u64 {
    use std::hash::{BuildHasher, Hasher};
    use std::sync::atomic::{AtomicU64, Ordering};
    static COUNTER: AtomicU64 = AtomicU64::new(0);
    let mut h = std::collections::hash_map::RandomState::new().build_hasher();
    h.write_u64(COUNTER.fetch_add(1, Ordering::Relaxed));
    h.write_u32(std::process::id());
    if let Ok(t) = SystemTime::now().duration_since(SystemTime::UNIX_EPOCH) {
        h.write_u128(t.as_nanos());
    }
    h.finish()
}

/// Creates a new temporary file for `file_name` in `dir`, exclusively (never opening an
/// existing file or following a link), retrying on the (unlikely) clash of names.
fn create_temp(dir: &Path, file_name: &str) -> std::io::Result<(PathBuf, File)> {
    let mut last = None;
    for _ in 0..8 {
        let tmp = dir.join(format!(".{file_name}.{:016x}{TEMP_SUFFIX}", random_u64()));
        match std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&tmp)
        {
            Ok(f) => return Ok((tmp, f)),
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => last = Some(e),
            Err(e) => return Err(e),
        }
    }
    Err(last.unwrap_or_else(|| std::io::Error::other("no temporary file name left")))
}

/// Whether `name` is a temporary file of [`write_atomic`].
fn is_temp_name(name: &str) -> bool {
    let Some(stem) = name.strip_suffix(TEMP_SUFFIX) else {
        return false;
    };
    let bytes = stem.as_bytes();
    name.starts_with('.')
        && bytes.len() > 18
        && bytes[bytes.len() - 17] == b'.'
        && bytes[bytes.len() - 16..].iter().all(u8::is_ascii_hexdigit)
}

/// SHA-256 of `bytes`, lower-case hex.
pub fn sha256_hex(bytes: &[u8]) -> String {
    hex(&Sha256::digest(bytes))
}

fn hex(digest: &[u8]) -> String {
    use std::fmt::Write as _;
    digest.iter().fold(String::with_capacity(64), |mut s, b| {
        let _ = write!(s, "{b:02x}");
        s
    })
}

/// SHA-256 of the file at `path`, read in blocks.
fn sha256_file(path: &Path) -> std::io::Result<String> {
    use std::io::Read;
    let mut file = File::open(path)?;
    let mut hasher = Sha256::new();
    let mut buf = vec![0u8; 64 << 10];
    loop {
        let n = file.read(&mut buf)?;
        if n == 0 {
            break;
        }
        hasher.update(&buf[..n]);
    }
    Ok(hex(&hasher.finalize()))
}

/// Serialises `value` as pretty JSON (with a trailing newline) and writes it atomically.
pub fn write_json<T: Serialize>(path: &Path, value: &T) -> Result<()> {
    let mut text = serde_json::to_string_pretty(value)
        .map_err(|e| Error::analysis(format!("cannot serialise {}: {e}", path.display())))?;
    text.push('\n');
    write_atomic(path, text.as_bytes())
}

/// Creates the output directory `dir` (and its parents) if it does not exist.
pub fn ensure_dir(dir: &Path) -> Result<()> {
    std::fs::create_dir_all(dir).map_err(|e| Error::write(dir, e))
}

/// Where a command writes: a directory of result files, or one named file.
#[derive(Debug, Clone)]
pub enum OutputTarget {
    /// A directory (created if absent) into which the command writes files whose names match
    /// `names` (`*` matches any run of characters: `mode_*.svg`).
    Dir {
        /// The directory.
        path: PathBuf,
        /// The option that names it (`out`), for messages; the CLI spells it as its flag.
        option: &'static str,
        /// Names of the files the command may write there.
        names: &'static [&'static str],
    },
    /// One file (its directory is created if absent).
    File {
        /// The file.
        path: PathBuf,
        /// The option that names it.
        option: &'static str,
    },
}

impl OutputTarget {
    fn dir(&self) -> PathBuf {
        match self {
            Self::Dir { path, .. } => path.clone(),
            Self::File { path, .. } => parent_dir(path),
        }
    }

    fn option(&self) -> &'static str {
        match self {
            Self::Dir { option, .. } | Self::File { option, .. } => option,
        }
    }
}

/// Whether `name` matches `pattern` (at most one `*`, matching any run of characters).
fn matches_pattern(pattern: &str, name: &str) -> bool {
    match pattern.split_once('*') {
        None => pattern == name,
        Some((head, tail)) => {
            name.len() >= head.len() + tail.len() && name.starts_with(head) && name.ends_with(tail)
        }
    }
}

/// The output files of one command run, from before it starts to its manifest.
///
/// [`RunOutputs::begin`], before any work:
/// - checks every target: an output directory that exists as a file, or a place that cannot
///   be written, is refused now rather than after the analysis;
/// - refuses a run whose inputs include a file it would write (compared by identity, so a
///   hard or symbolic link to an input counts), and keeps protecting them for inputs read
///   later (the model a job names);
/// - creates the directories, locks each (a second run into the same directory is refused
///   while the first is writing, so two runs never mix their files) and deletes temporary
///   files that an interrupted earlier run left there.
///
/// The previous manifest is deleted right before the first new file is written; the new one
/// is written last by [`RunOutputs::finish`], naming the command, every input with its size
/// and SHA-256, and every file written with its size and SHA-256. So a directory either has
/// the manifest of the complete set it holds, or no manifest (an interrupted run, or files of
/// runs mixed); a manifest never describes files that are not there.
#[derive(Debug)]
pub struct RunOutputs {
    command: Vec<String>,
    manifests: Vec<PathBuf>,
    locks: Vec<File>,
    created: Vec<PathBuf>,
    started: SystemTime,
}

impl RunOutputs {
    /// Prepares the outputs of the command `command` (its arguments, program first) writing
    /// to `targets`, whose inputs named up front are `inputs`; opens the file session.
    pub fn begin(
        command: Vec<String>,
        targets: &[OutputTarget],
        inputs: &[PathBuf],
    ) -> Result<Self> {
        for t in targets {
            check_target(t)?;
        }
        let mut protected = Vec::new();
        let mut manifests = Vec::new();
        for t in targets {
            let (dir_manifest, candidates) = candidates(t);
            if let Some(m) = dir_manifest {
                manifests.push(m);
            }
            protected.extend(candidates.into_iter().filter_map(|path| {
                FileId::of(&path).map(|id| Protected {
                    path,
                    option: Some(t.option().to_string()),
                    id,
                })
            }));
        }
        if manifests.is_empty()
            && let Some(OutputTarget::File { path, .. }) = targets.first()
        {
            let m = file_manifest(path);
            if let Some(id) = FileId::of(&m) {
                protected.push(Protected {
                    path: m.clone(),
                    option: Some(targets[0].option().to_string()),
                    id,
                });
            }
            manifests.push(m);
        }
        session::begin(protected, manifests.clone());
        let mut run = Self {
            command,
            manifests,
            locks: Vec::new(),
            created: Vec::new(),
            started: SystemTime::now(),
        };
        if let Err(e) = run.prepare(targets, inputs) {
            run.abandon();
            return Err(e);
        }
        Ok(run)
    }

    fn prepare(&mut self, targets: &[OutputTarget], inputs: &[PathBuf]) -> Result<()> {
        for input in inputs {
            session::declare_input(input)?;
        }
        let mut dirs: Vec<PathBuf> = Vec::new();
        for t in targets {
            let dir = t.dir();
            if !dirs.contains(&dir) {
                dirs.push(dir);
            }
        }
        for dir in &dirs {
            if !dir.exists() {
                std::fs::create_dir_all(dir).map_err(|e| Error::write(dir, e))?;
                self.created.push(dir.clone());
            }
            self.locks.push(lock_dir(dir)?);
            remove_stale_temps(dir);
        }
        Ok(())
    }

    /// Writes the manifest (after every result file) and closes the session. Returns the
    /// manifest paths.
    pub fn finish(mut self) -> Result<Vec<PathBuf>> {
        let record = session::end().unwrap_or_default();
        let result = self.write_manifests(&record, None);
        self.locks.clear();
        result.map(|()| self.manifests.clone())
    }

    /// Closes the session after `error`. A run that wrote files still gets a manifest, marked
    /// failed with the error (it describes exactly the files written, which are whole); one
    /// that wrote nothing leaves the directory as it was and removes the directories it
    /// created.
    pub fn fail(mut self, error: &Error) {
        let record = session::end().unwrap_or_default();
        if record.outputs.is_empty() {
            self.remove_created();
        } else {
            let _ = self.write_manifests(&record, Some(error));
        }
        self.locks.clear();
    }

    fn abandon(&mut self) {
        let _ = session::end();
        self.locks.clear();
        self.remove_created();
    }

    fn remove_created(&mut self) {
        for dir in self.created.drain(..).rev() {
            // Only if still empty: never removes anything but the empty directory.
            let _ = std::fs::remove_dir(&dir);
        }
    }

    fn write_manifests(&self, record: &session::Record, error: Option<&Error>) -> Result<()> {
        for manifest in &self.manifests {
            let doc = manifest_document(&self.command, self.started, record, manifest, error);
            let mut text = serde_json::to_string_pretty(&doc)
                .map_err(|e| Error::analysis(format!("cannot serialise the run manifest: {e}")))?;
            text.push('\n');
            write_file(manifest, text.as_bytes(), false)?;
        }
        Ok(())
    }
}

impl Drop for RunOutputs {
    fn drop(&mut self) {
        // A run dropped without finish/fail (a panic): close the session.
        if !self.locks.is_empty() {
            let _ = session::end();
        }
    }
}

/// The manifest next to a single output file: `<file name>.run.json`.
fn file_manifest(path: &Path) -> PathBuf {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    parent_dir(path).join(format!("{name}.run.json"))
}

/// The manifest path of a directory target, and the existing files the target would write.
fn candidates(target: &OutputTarget) -> (Option<PathBuf>, Vec<PathBuf>) {
    match target {
        OutputTarget::File { path, .. } => (None, vec![path.clone()]),
        OutputTarget::Dir { path, names, .. } => {
            let manifest = join_clean(path, MANIFEST_FILE);
            let mut files = vec![manifest.clone()];
            if let Ok(entries) = std::fs::read_dir(path) {
                for entry in entries.flatten() {
                    let name = entry.file_name().to_string_lossy().into_owned();
                    if names.iter().any(|p| matches_pattern(p, &name)) {
                        files.push(join_clean(path, &name));
                    }
                }
            }
            (Some(manifest), files)
        }
    }
}

/// `dir/name`, without a leading `./` for the current directory.
fn join_clean(dir: &Path, name: &str) -> PathBuf {
    if dir == Path::new(".") || dir.as_os_str().is_empty() {
        PathBuf::from(name)
    } else {
        dir.join(name)
    }
}

/// Refuses a target that cannot be written, before any work.
fn check_target(target: &OutputTarget) -> Result<()> {
    let option = target.option();
    match target {
        OutputTarget::Dir { path, .. } => {
            if path.exists() && !path.is_dir() {
                return Err(Error::parameter(
                    option,
                    format!(
                        "`{}` exists and is not a directory: name a directory (it is created if \
                         absent)",
                        path.display()
                    ),
                ));
            }
        }
        OutputTarget::File { path, .. } => {
            if path.is_dir() {
                return Err(Error::parameter(
                    option,
                    format!("`{}` is a directory: name a file", path.display()),
                ));
            }
            if path.file_name().is_none() {
                return Err(Error::parameter(
                    option,
                    format!("`{}` names no file", path.display()),
                ));
            }
        }
    }
    // The nearest existing ancestor must be a directory this process can create files in.
    let dir = target.dir();
    let mut existing = dir.as_path();
    while !existing.exists() {
        match existing.parent() {
            Some(p) if !p.as_os_str().is_empty() => existing = p,
            _ => {
                existing = Path::new(".");
                break;
            }
        }
    }
    if !existing.is_dir() {
        return Err(Error::parameter(
            option,
            format!(
                "cannot create `{}`: `{}` is not a directory",
                dir.display(),
                existing.display()
            ),
        ));
    }
    match create_temp(existing, "write-test") {
        Ok((tmp, f)) => {
            drop(f);
            let _ = std::fs::remove_file(tmp);
            Ok(())
        }
        Err(e) => Err(Error::parameter(
            option,
            format!(
                "cannot write into `{}` ({e}): choose another output location",
                existing.display()
            ),
        )),
    }
}

/// Takes an exclusive advisory lock on the directory `dir` (held until the handle is dropped;
/// released by the system when the process ends, however it ends).
fn lock_dir(dir: &Path) -> Result<File> {
    let handle = File::open(dir).map_err(|e| Error::write(dir, e))?;
    match handle.try_lock() {
        Ok(()) => Ok(handle),
        Err(std::fs::TryLockError::WouldBlock) => Err(Error::analysis(format!(
            "another enterprise-modal run is writing into {}: wait for it to finish, or choose \
             another output directory",
            dir.display()
        ))),
        // A file system without locks: go on unlocked.
        Err(std::fs::TryLockError::Error(_)) => Ok(handle),
    }
}

/// Deletes temporary files of [`write_atomic`] left in `dir` by an interrupted run (under the
/// directory's lock, so none belongs to a run still writing).
fn remove_stale_temps(dir: &Path) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for entry in entries.flatten() {
        let name = entry.file_name();
        if is_temp_name(&name.to_string_lossy()) && entry.file_type().is_ok_and(|t| t.is_file()) {
            let _ = std::fs::remove_file(entry.path());
        }
    }
}

#[derive(Serialize)]
struct ManifestFile {
    path: String,
    bytes: u64,
    sha256: String,
}

#[derive(Serialize)]
struct ManifestInput {
    path: String,
    absolute_path: Option<String>,
    bytes: u64,
    sha256: Option<String>,
    #[serde(skip_serializing_if = "std::ops::Not::not")]
    changed_during_run: bool,
}

#[derive(Serialize)]
struct Manifest {
    format: &'static str,
    status: &'static str,
    #[serde(skip_serializing_if = "Option::is_none")]
    error: Option<String>,
    command: Vec<String>,
    version: &'static str,
    working_directory: Option<String>,
    started_unix_s: f64,
    finished_unix_s: f64,
    inputs: Vec<ManifestInput>,
    /// Relative to the manifest's directory when inside it.
    files: Vec<ManifestFile>,
}

fn unix_s(t: SystemTime) -> f64 {
    t.duration_since(SystemTime::UNIX_EPOCH)
        .map_or(0.0, |d| d.as_secs_f64())
}

fn manifest_document(
    command: &[String],
    started: SystemTime,
    record: &session::Record,
    manifest: &Path,
    error: Option<&Error>,
) -> Manifest {
    let base = parent_dir(manifest);
    let inputs = record
        .inputs
        .iter()
        .map(|r| {
            let now = std::fs::metadata(&r.path).ok();
            let changed = now
                .as_ref()
                .is_none_or(|m| m.len() != r.bytes || m.modified().ok() != r.modified);
            ManifestInput {
                path: r.path.display().to_string(),
                absolute_path: std::fs::canonicalize(&r.path)
                    .ok()
                    .map(|p| p.display().to_string()),
                bytes: r.bytes,
                sha256: sha256_file(&r.path).ok(),
                changed_during_run: changed,
            }
        })
        .collect();
    let files = record
        .outputs
        .iter()
        .map(|o| ManifestFile {
            path: o
                .path
                .strip_prefix(&base)
                .unwrap_or(&o.path)
                .display()
                .to_string(),
            bytes: o.bytes,
            sha256: o.sha256.clone(),
        })
        .collect();
    Manifest {
        format: MANIFEST_FORMAT,
        status: if error.is_some() {
            "failed"
        } else {
            "complete"
        },
        error: error.map(ToString::to_string),
        command: command.to_vec(),
        version: env!("CARGO_PKG_VERSION"),
        working_directory: std::env::current_dir()
            .ok()
            .map(|p| p.display().to_string()),
        started_unix_s: unix_s(started),
        finished_unix_s: unix_s(SystemTime::now()),
        inputs,
        files,
    }
}

/// A simple CSV table builder: a header row and rows of numbers, written atomically.
///
/// Numbers are written with enough digits to round-trip (`{:e}`-free shortest form from
/// Rust's `Display`), so files can be compared and re-read without loss.
#[derive(Debug, Clone, Default)]
pub struct CsvTable {
    header: Vec<String>,
    rows: Vec<Vec<f64>>,
}

impl CsvTable {
    /// A table with the given column names (units belong in the names, e.g. `frequency_hz`).
    pub fn new<S: Into<String>>(header: impl IntoIterator<Item = S>) -> Self {
        Self {
            header: header.into_iter().map(Into::into).collect(),
            rows: Vec::new(),
        }
    }

    /// Appends a row; it must have as many values as the header has columns.
    pub fn push_row(&mut self, row: Vec<f64>) -> Result<()> {
        if row.len() != self.header.len() {
            return Err(Error::analysis(format!(
                "CSV row has {} values, the header has {} columns",
                row.len(),
                self.header.len()
            )));
        }
        self.rows.push(row);
        Ok(())
    }

    /// The table as CSV text.
    pub fn to_csv_string(&self) -> String {
        let mut out = String::with_capacity(16 * self.header.len() * (self.rows.len() + 1));
        out.push_str(&self.header.join(","));
        out.push('\n');
        let mut digits = ryu::Buffer::new();
        for row in &self.rows {
            for (i, v) in row.iter().enumerate() {
                if i > 0 {
                    out.push(',');
                }
                push_shortest(&mut out, *v, &mut digits);
            }
            out.push('\n');
        }
        out
    }

    /// Writes the table atomically to `path`.
    pub fn write(&self, path: &Path) -> Result<()> {
        write_atomic(path, self.to_csv_string().as_bytes())
    }
}

/// Appends `v` exactly as `Display` (`{v}`) writes it: the shortest digits that read back
/// to the same `f64` (the nearest such string), in positional notation. The digits come from
/// Ryū (Adams 2018), which finds the same shortest nearest string as the standard library's
/// Grisu/Dragon path at about a third of the cost; only their layout is redone here
/// (`tests::shortest_matches_display` compares the two on a million values).
fn push_shortest(out: &mut String, v: f64, digits: &mut ryu::Buffer) {
    if !v.is_finite() || may_tie(v) {
        use std::fmt::Write as _;
        let _ = write!(out, "{v}");
        return;
    }
    let text = digits.format_finite(v).as_bytes();
    let (negative, text) = match text.split_first() {
        Some((b'-', rest)) => (true, rest),
        _ => (false, text),
    };
    // Ryū writes `d.ddd`, `0.000ddd`, `ddd0.0` or `d.ddde-N` / `deN`.
    let (mantissa, exponent) = crate::ingest::cell::split_exponent(text);
    let mut d = [0u8; 32];
    let mut n = 0;
    let mut point = None;
    for &c in mantissa {
        if c == b'.' {
            point = Some(n);
        } else if n < d.len() {
            d[n] = c;
            n += 1;
        }
    }
    // The decimal point sits after `point` digits of `d[start..end]`.
    let mut point = point.unwrap_or(n) as i32 + exponent;
    let mut start = 0;
    while start < n && d[start] == b'0' {
        start += 1;
        point -= 1;
    }
    let mut end = n;
    while end > start && d[end - 1] == b'0' {
        end -= 1;
    }
    if negative {
        out.push('-');
    }
    let sig = &d[start..end];
    let push = |out: &mut String, bytes: &[u8]| {
        out.extend(bytes.iter().map(|&b| b as char));
    };
    let len = sig.len() as i32;
    if sig.is_empty() {
        out.push('0');
    } else if point <= 0 {
        out.push_str("0.");
        out.extend(std::iter::repeat_n('0', (-point) as usize));
        push(out, sig);
    } else if point >= len {
        push(out, sig);
        out.extend(std::iter::repeat_n('0', (point - len) as usize));
    } else {
        let (int, frac) = sig.split_at(point as usize);
        push(out, int);
        out.push('.');
        push(out, frac);
    }
}

/// Whether two shortest strings could be equally near `v`. Ryū then takes the one with the
/// even last digit and `Display` the larger one (`740450336139716.25` prints as `...716.2`
/// and `...716.3`). A tie needs `v`'s exact decimal expansion to end in `5` one digit after
/// the shortest string's last digit, so to have at most 18 significant digits: `v = m / 2^k`
/// (`m` odd) has the exact significand `m 5^k`, which has more than 18 digits unless `k` is
/// small. Integers below `2^53` print exactly (no shorter string reads back), larger ones are
/// left to `Display`. Results of measurements never come close; this is about correctness.
fn may_tie(v: f64) -> bool {
    let bits = v.to_bits();
    let biased = ((bits >> 52) & 0x7ff) as i32;
    let fraction = bits & ((1u64 << 52) - 1);
    let (mut m, mut e) = if biased == 0 {
        (fraction, -1074)
    } else {
        (fraction | (1u64 << 52), biased - 1075)
    };
    if m == 0 {
        return false;
    }
    let tz = m.trailing_zeros();
    m >>= tz;
    e += tz as i32;
    if e >= 0 {
        // An integer: exact below 2^53 (m odd and m 2^e < 2^53).
        return 64 - m.leading_zeros() + e as u32 > 53;
    }
    let k = (-e) as u32;
    // 5^27 > 10^18: the significand m 5^k has more than 18 digits.
    k <= 27 && u128::from(m) * 5u128.pow(k) < 1_000_000_000_000_000_000
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shortest_matches_display() {
        let mut rng = crate::synth::prng::Xoshiro256PlusPlus::seed_from_u64(20261218);
        let mut digits = ryu::Buffer::new();
        let special = [
            0.0,
            -0.0,
            1.0,
            -1.0,
            0.1,
            0.3,
            1e-7,
            1.5e-300,
            5e-324,
            f64::MIN_POSITIVE,
            f64::MAX,
            f64::MIN,
            1e15,
            1e16,
            1e17,
            123456789012345680.0,
            9007199254740993.0,
            2.5e21,
            // Ties between two shortest strings (Display takes the larger).
            -2_961_801_344_558_865.0 / 4.0,
            2_961_801_344_558_867.0 / 4.0,
            0.125,
            2.5,
            1e23,
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
        ];
        let mut checked = 0;
        let mut check = |v: f64| {
            let mut s = String::new();
            push_shortest(&mut s, v, &mut digits);
            assert_eq!(s, format!("{v}"), "bits {:#x}", v.to_bits());
            checked += 1;
        };
        special.iter().for_each(|&v| check(v));
        for k in 0..1_000_000u32 {
            let bits = rng.next_u64();
            let v = match k % 4 {
                // Any bit pattern: every exponent, subnormals, NaNs.
                0 => f64::from_bits(bits),
                // Values of the size results have (1e-12 .. 1e6), all digit counts.
                1 => (bits >> 11) as f64 / (1u64 << 53) as f64 * 10f64.powi((k % 19) as i32 - 12),
                // Short decimals (few significant digits) and short binary fractions
                // (the ties).
                2 if k % 8 == 2 => (bits >> 20) as f64 / f64::from(1u32 << (k % 17)),
                2 => (bits % 100_000) as f64 / 10f64.powi((k % 9) as i32),
                _ => -f64::from_bits(bits >> 2),
            };
            check(v);
        }
        assert!(checked > 1_000_000);
    }

    #[test]
    fn atomic_write_replaces_content_and_leaves_no_temporary() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("out.json");
        write_atomic(&path, b"first").unwrap();
        write_atomic(&path, b"second").unwrap();
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "second");
        let names: Vec<_> = std::fs::read_dir(dir.path())
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(names.len(), 1, "temporary file left behind: {names:?}");
    }

    #[test]
    fn write_into_missing_directory_is_a_write_error_naming_the_path() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("missing").join("out.json");
        let err = write_atomic(&path, b"x").unwrap_err();
        assert!(err.to_string().contains("out.json"), "{err}");
        assert_eq!(err.exit_code(), 1);
    }

    #[cfg(unix)]
    #[test]
    fn a_planted_link_at_a_temporary_name_is_never_followed() {
        // Temporary names are unpredictable, and even a guessed one is created exclusively:
        // an existing name (a symbolic link to a file outside) makes the creation fail
        // instead of writing through the link.
        let dir = tempfile::tempdir().unwrap();
        let victim = dir.path().join("victim.txt");
        std::fs::write(&victim, b"keep").unwrap();
        let planted = dir.path().join(".out.json.0000000000000000.em-tmp");
        std::os::unix::fs::symlink(&victim, &planted).unwrap();
        let names: Vec<String> = (0..64)
            .map(|_| create_temp(dir.path(), "out.json").unwrap())
            .map(|(p, _)| p.file_name().unwrap().to_string_lossy().into_owned())
            .collect();
        let distinct: std::collections::HashSet<_> = names.iter().collect();
        assert_eq!(distinct.len(), names.len(), "temporary names repeat");
        assert!(names.iter().all(|n| is_temp_name(n)), "{names:?}");
        assert_eq!(std::fs::read(&victim).unwrap(), b"keep");
        write_atomic(&dir.path().join("out.json"), b"new").unwrap();
        assert_eq!(std::fs::read(&victim).unwrap(), b"keep");
    }

    #[test]
    fn temporary_names_are_recognised_and_nothing_else() {
        assert!(is_temp_name(".modes.json.0123456789abcdef.em-tmp"));
        assert!(!is_temp_name("modes.json"));
        assert!(!is_temp_name(".modes.json.tmp-1234"));
        assert!(!is_temp_name(".x.0123456789abcdeg.em-tmp"));
        assert!(!is_temp_name("a.0123456789abcdef.em-tmp"));
    }

    #[test]
    fn patterns_match_one_star() {
        assert!(matches_pattern("*.svg", "mode_01.svg"));
        assert!(matches_pattern("mode_*.svg", "mode_01.svg"));
        assert!(matches_pattern("modes.json", "modes.json"));
        assert!(!matches_pattern("mode_*.svg", "static.svg"));
        assert!(!matches_pattern("*.svg", "svg"));
    }

    #[test]
    fn a_file_where_a_directory_is_wanted_is_refused_up_front() {
        let dir = tempfile::tempdir().unwrap();
        let file = dir.path().join("taken");
        std::fs::write(&file, b"x").unwrap();
        let target = OutputTarget::Dir {
            path: file.clone(),
            option: "out",
            names: &["*.json"],
        };
        let e = check_target(&target).unwrap_err();
        assert_eq!(e.exit_code(), 2);
        assert!(e.to_string().contains("not a directory"), "{e}");
        let target = OutputTarget::Dir {
            path: file.join("sub"),
            option: "out",
            names: &["*.json"],
        };
        assert!(check_target(&target).is_err());
        let target = OutputTarget::Dir {
            path: dir.path().join("new").join("deeper"),
            option: "out",
            names: &["*.json"],
        };
        check_target(&target).unwrap();
        assert!(
            !dir.path().join("new").exists(),
            "the check must not create anything"
        );
    }

    #[test]
    fn sha256_of_known_vectors() {
        assert_eq!(
            sha256_hex(b"abc"),
            "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad"
        );
        assert_eq!(
            sha256_hex(b""),
            "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855"
        );
    }

    #[test]
    fn csv_table_checks_row_length() {
        let mut t = CsvTable::new(["a_hz", "b"]);
        t.push_row(vec![1.0, 2.5]).unwrap();
        assert!(t.push_row(vec![1.0]).is_err());
        assert_eq!(t.to_csv_string(), "a_hz,b\n1,2.5\n");
    }
}
