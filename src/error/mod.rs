//! The crate's error type.
//!
//! Every error carries enough context for one readable line to the user (file, line, column or
//! parameter, and what was expected). The CLI maps [`Error::exit_code`] to the process exit
//! status: 2 for bad input or usage, 1 for a run that started but could not finish (the
//! analysis failed, or its results could not be written).
//!
//! Errors are typed so that a caller can act on them without reading the text:
//! [`Error::kind`] tells bad input from a failed analysis, and a failed analysis by its
//! [`Failure`] (a singular matrix, an iteration that did not converge, a result that misses
//! part of what was asked, ...). A cause is kept as the error's `source()`, never pasted into
//! a new string: [`Error::context`] says what was being done, [`Error::Parse`] keeps the
//! parser's error. The `Display` text is the whole message on one line, each thing said once;
//! `source()` is for programs that want the typed cause, not for printing it again.
//!
//! Options are named by their library names (`sample_rate_hz`, the field of the options
//! struct), never by a command-line flag: the CLI renames them ([`Error::rename_options`]).
//! Advice that names an option travels as an [`OptionHint`] for the same reason. A message
//! or warning that mentions an option quotes it in backticks, `` `option` `` or
//! `` `option = value` ``, so that a front end can spell it its own way
//! ([`spell_quoted_options`]).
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

/// What kind of failure an analysis met that ran on valid input.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum Failure {
    /// A matrix that had to be factorised or inverted is singular (a mechanism, a structure
    /// that is not supported against every rigid-body motion, a massless part).
    Singular,
    /// An iteration stopped at its limit before it met its tolerance.
    NotConverged,
    /// The result misses part of what was asked (modes the eigen solver skipped, ...).
    Incomplete,
    /// The input gives the method nothing to work with (no target pairs with a model mode,
    /// every starting point failed, ...).
    NoResult,
    /// The problem needs more memory than the process can have.
    OutOfMemory,
    /// The output location is in use by another run.
    Busy,
    /// Any other failure (an [`Error::Analysis`] without a kind).
    Other,
}

/// The kind of an [`Error`], seen through any [`Error::Context`] around it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ErrorKind {
    /// A malformed input file or an invalid value in it ([`Error::InvalidInput`],
    /// [`Error::Parse`]).
    InvalidInput,
    /// A parameter or option outside its allowed range.
    InvalidParameter,
    /// An input file that cannot be read.
    Io,
    /// A result file that cannot be written.
    Write,
    /// An analysis that ran on valid input and failed, and how.
    Analysis(Failure),
}

/// Advice that names a library option: setting `option` (to `value`, if given) does
/// `effect`. Shown as `` `sample_rate_hz = HZ` gives the sample rate instead ``; a front end
/// that spells options differently sets [`OptionHint::spelled`] through
/// [`Error::rename_options`] (a command-line front end shows its flag instead).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct OptionHint {
    /// The option's library name (the field of the options struct).
    pub option: String,
    /// The value the advice sets it to (`mask`, or a placeholder such as `HZ`); `None` for
    /// a switch that is simply turned on.
    pub value: Option<String>,
    /// What setting it does: a verb phrase (`replaces isolated spikes by the mean of their
    /// neighbours`).
    pub effect: String,
    /// The option as the front end spells it, option and value together (a flag and its
    /// value); `None`: the library spelling.
    pub spelled: Option<String>,
}

impl OptionHint {
    /// Advice to set (or, for a switch, turn on) `option`, which does `effect`.
    pub fn new(option: impl Into<String>, effect: impl Into<String>) -> Self {
        Self {
            option: option.into(),
            value: None,
            effect: effect.into(),
            spelled: None,
        }
    }

    /// Advice to set `option` to `value`, which does `effect`.
    pub fn set(
        option: impl Into<String>,
        value: impl Into<String>,
        effect: impl Into<String>,
    ) -> Self {
        Self {
            value: Some(value.into()),
            ..Self::new(option, effect)
        }
    }
}

impl std::fmt::Display for OptionHint {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match (&self.spelled, &self.value) {
            (Some(s), _) => write!(f, "`{s}` {}", self.effect),
            (None, Some(v)) => write!(f, "`{} = {v}` {}", self.option, self.effect),
            (None, None) => write!(f, "`{}` {}", self.option, self.effect),
        }
    }
}

/// How a front end spells a library option: `spell(option, value)` is the spelling of
/// `option` set to `value` (for a command line, `("spikes", Some("mask"))` gives the flag
/// followed by `mask`), or `None` for an option it does not rename.
pub type OptionSpelling<'a> = dyn Fn(&str, Option<&str>) -> Option<String> + 'a;

/// `text` with every option it quotes (`` `option` `` or `` `option = value` ``, see the
/// module docs) spelled as `spell` says (`` `units_override = g` `` -> the flag and `g`);
/// quoted text that `spell` does not know (a channel name, a value) stays as it is. For
/// warnings and notes, which are plain text; errors are renamed by [`Error::rename_options`].
pub fn spell_quoted_options(text: &str, spell: &OptionSpelling<'_>) -> String {
    let mut out = String::with_capacity(text.len());
    let mut rest = text;
    while let Some(open) = rest.find('`') {
        let Some(len) = rest[open + 1..].find('`') else {
            break;
        };
        let quoted = &rest[open + 1..open + 1 + len];
        let spelled = match quoted.split_once(" = ") {
            Some((option, value)) => spell(option.trim(), Some(value.trim())),
            None => spell(quoted, None),
        };
        out.push_str(&rest[..=open]);
        out.push_str(spelled.as_deref().unwrap_or(quoted));
        out.push('`');
        rest = &rest[open + len + 2..];
    }
    out.push_str(rest);
    out
}

fn hints_text(hints: &[OptionHint]) -> String {
    hints
        .iter()
        .map(ToString::to_string)
        .collect::<Vec<_>>()
        .join("; ")
}

/// All errors the library reports.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// Input data that cannot be used: a malformed file, an invalid value.
    #[error("{location}: {message}")]
    InvalidInput {
        /// Where in which file.
        location: Location,
        /// What is wrong and what was expected.
        message: String,
    },

    /// A parameter (option, job-file key, function argument) outside its allowed range.
    #[error("invalid parameter `{name}`: {message}")]
    InvalidParameter {
        /// The parameter as the caller named it (a flag, a job-file key).
        name: String,
        /// What is wrong and what was expected.
        message: String,
    },

    /// Reading an input file failed (missing, unreadable, not a regular file).
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The operating system's error.
        #[source]
        source: std::io::Error,
    },

    /// Writing a result file failed part-way (disk full, permissions changed, ...): not bad
    /// input, so exit status 1.
    #[error("cannot write {}: {source}", path.display())]
    Write {
        /// The file being written.
        path: PathBuf,
        /// The operating system's error.
        #[source]
        source: std::io::Error,
    },

    /// The analysis ran on valid input but could not produce a result, without a kind (see
    /// [`Error::Failed`] for the typed failures).
    #[error("analysis failed: {0}")]
    Analysis(String),

    /// The analysis ran on valid input and failed in the way `failure` says.
    #[error("analysis failed: {message}")]
    Failed {
        /// The kind of failure (singular matrix, no convergence, ...).
        failure: Failure,
        /// What failed, with the figures.
        message: String,
    },

    /// A file that does not parse as its format (TOML, JSON): where, the parser's message,
    /// and the parser's error kept as the source.
    #[error("{location}: {message}")]
    Parse {
        /// Where in which file.
        location: Location,
        /// The parser's message, in the project's words.
        message: String,
        /// The parser's own error.
        #[source]
        source: Box<dyn std::error::Error + Send + Sync>,
    },

    /// `source`, met while doing what `context` says (`reading the model the job names`).
    #[error("{context}: {source}")]
    Context {
        /// What was being done.
        context: String,
        /// The error met while doing it.
        #[source]
        source: Box<Error>,
    },

    /// `source`, and the options that would remedy it.
    #[error("{source} ({})", hints_text(hints))]
    Hinted {
        /// The error.
        #[source]
        source: Box<Error>,
        /// The options that would remedy it.
        hints: Vec<OptionHint>,
    },
}

impl Error {
    /// An [`Error::InvalidInput`] at `location`.
    pub fn input(location: Location, message: impl Into<String>) -> Self {
        Self::InvalidInput {
            location,
            message: message.into(),
        }
    }

    /// `Ok(value)` when `valid`, else an [`Error::InvalidParameter`] for `name` saying
    /// `must be {expected}, got {value}`: the one check of a builder's setter.
    pub fn require<T: std::fmt::Display>(
        name: &str,
        value: T,
        valid: bool,
        expected: &str,
    ) -> Result<T> {
        if valid {
            Ok(value)
        } else {
            Err(Self::parameter(
                name,
                format!("must be {expected}, got {value}"),
            ))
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

    /// An [`Error::Analysis`] (a failure without a kind).
    pub fn analysis(message: impl Into<String>) -> Self {
        Self::Analysis(message.into())
    }

    /// An [`Error::Failed`] of kind `failure`.
    pub fn failed(failure: Failure, message: impl Into<String>) -> Self {
        Self::Failed {
            failure,
            message: message.into(),
        }
    }

    /// A [`Failure::Singular`] matrix.
    pub fn singular(message: impl Into<String>) -> Self {
        Self::failed(Failure::Singular, message)
    }

    /// A [`Failure::NotConverged`] iteration.
    pub fn not_converged(message: impl Into<String>) -> Self {
        Self::failed(Failure::NotConverged, message)
    }

    /// An [`Error::Parse`] at `location`, keeping the parser's error `source`; the message is
    /// the parser's own (`Display` of `source`, trimmed) unless `message` is given.
    pub fn parse(
        location: Location,
        source: impl std::error::Error + Send + Sync + 'static,
        message: Option<String>,
    ) -> Self {
        let message = message.unwrap_or_else(|| source.to_string().trim().to_string());
        Self::Parse {
            location,
            message,
            source: Box::new(source),
        }
    }

    /// A TOML document `text` from `path` that does not parse: located at the start of the
    /// span the parser names, with the parser's message (without its quoted snippet: the
    /// location says where).
    pub fn toml(path: &Path, text: &str, source: toml::de::Error) -> Self {
        let location = match source.span() {
            Some(span) => Location::in_text(path, text.as_bytes(), span.start),
            None => Location::file(path),
        };
        let message = source.message().trim().to_string();
        Self::parse(location, source, Some(message))
    }

    /// This error, met while doing what `context` says.
    pub fn context(self, context: impl Into<String>) -> Self {
        Self::Context {
            context: context.into(),
            source: Box::new(self),
        }
    }

    /// This error with advice to set the options `hints` (shown after the message).
    pub fn with_hints(self, hints: Vec<OptionHint>) -> Self {
        Self::Hinted {
            source: Box::new(self),
            hints,
        }
    }

    /// The kind of error, seen through [`Error::Context`] and [`Error::Hinted`].
    pub fn kind(&self) -> ErrorKind {
        match self {
            Self::InvalidInput { .. } | Self::Parse { .. } => ErrorKind::InvalidInput,
            Self::InvalidParameter { .. } => ErrorKind::InvalidParameter,
            Self::Io { .. } => ErrorKind::Io,
            Self::Write { .. } => ErrorKind::Write,
            Self::Analysis(_) => ErrorKind::Analysis(Failure::Other),
            Self::Failed { failure, .. } => ErrorKind::Analysis(*failure),
            Self::Context { source, .. } | Self::Hinted { source, .. } => source.kind(),
        }
    }

    /// The failure, if this is a failed analysis (of any kind).
    pub fn failure(&self) -> Option<Failure> {
        match self.kind() {
            ErrorKind::Analysis(f) => Some(f),
            _ => None,
        }
    }

    /// The message of a failed analysis without the `analysis failed: ` its `Display` starts
    /// with (any context around it kept); the whole message for other errors.
    pub fn failure_detail(&self) -> String {
        match self {
            Self::Analysis(message) | Self::Failed { message, .. } => message.clone(),
            Self::Context { context, source } => format!("{context}: {}", source.failure_detail()),
            Self::Hinted { source, hints } => {
                format!("{} ({})", source.failure_detail(), hints_text(hints))
            }
            other => other.to_string(),
        }
    }

    /// Process exit code for this error: 2 for bad input or usage (including an input file
    /// that cannot be read), 1 for a run that started but could not finish: a failed
    /// analysis or a result file that could not be written.
    pub fn exit_code(&self) -> i32 {
        match self.kind() {
            ErrorKind::InvalidInput | ErrorKind::InvalidParameter | ErrorKind::Io => 2,
            ErrorKind::Write | ErrorKind::Analysis(_) => 1,
        }
    }

    /// The same error with every option it names spelled as `spell` says: the name of an
    /// [`Error::InvalidParameter`] (`sample_rate_hz`, or a dotted name such as `start.k_tip`,
    /// -> the front end's name for it), the options its messages quote
    /// ([`spell_quoted_options`]) and the options of its [`OptionHint`]s. Names `spell` does
    /// not know stay as they are; a parser's message is left alone.
    pub fn rename_options(self, spell: &OptionSpelling<'_>) -> Self {
        let text = |message: String| spell_quoted_options(&message, spell);
        match self {
            Self::InvalidParameter { name, message } => Self::InvalidParameter {
                name: spell(&name, None).unwrap_or(name),
                message: text(message),
            },
            Self::InvalidInput { location, message } => Self::InvalidInput {
                location,
                message: text(message),
            },
            Self::Analysis(message) => Self::Analysis(text(message)),
            Self::Failed { failure, message } => Self::Failed {
                failure,
                message: text(message),
            },
            Self::Hinted { source, hints } => Self::Hinted {
                source: Box::new(source.rename_options(spell)),
                hints: hints
                    .into_iter()
                    .map(|mut h| {
                        h.spelled = spell(&h.option, h.value.as_deref()).or(h.spelled);
                        h
                    })
                    .collect(),
            },
            Self::Context { context, source } => Self::Context {
                context: text(context),
                source: Box::new(source.rename_options(spell)),
            },
            other => other,
        }
    }
}

/// Adds context to the error of a result (see [`Error::context`]).
pub trait ResultExt<T> {
    /// The error, if any, met while doing what `context` returns.
    fn context_with<C: Into<String>>(self, context: impl FnOnce() -> C) -> Result<T>;
}

impl<T> ResultExt<T> for Result<T> {
    fn context_with<C: Into<String>>(self, context: impl FnOnce() -> C) -> Result<T> {
        self.map_err(|e| e.context(context()))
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

    #[test]
    fn a_caller_tells_a_singular_matrix_from_non_convergence() {
        let singular = Error::singular("the stiffness matrix is singular at DOF 7");
        let stalled = Error::not_converged("Lanczos stopped after 100 block steps");
        assert_eq!(singular.failure(), Some(Failure::Singular));
        assert_eq!(stalled.failure(), Some(Failure::NotConverged));
        assert_eq!(Error::analysis("x").failure(), Some(Failure::Other));
        assert_eq!(Error::parameter("x", "y").failure(), None);
        // Seen through context, with the same exit status and the cause kept as the source.
        let e = singular.context("static deflection");
        assert_eq!(e.kind(), ErrorKind::Analysis(Failure::Singular));
        assert_eq!(e.exit_code(), 1);
        assert_eq!(
            e.to_string(),
            "static deflection: analysis failed: the stiffness matrix is singular at DOF 7"
        );
        let source = std::error::Error::source(&e).unwrap();
        assert_eq!(
            source.to_string(),
            "analysis failed: the stiffness matrix is singular at DOF 7"
        );
    }

    #[test]
    fn a_parse_error_keeps_the_parser_error_and_says_its_message_once() {
        let text = "a = 1\nb = = 2\n";
        let source = toml::from_str::<toml::Table>(text).unwrap_err();
        let e = Error::toml(Path::new("j.toml"), text, source);
        assert_eq!(e.kind(), ErrorKind::InvalidInput);
        assert_eq!(e.exit_code(), 2);
        let shown = e.to_string();
        assert!(shown.starts_with("j.toml, line 2, column 5: "), "{shown}");
        // The parser's own rendering quotes the line; the message must not repeat it.
        assert_eq!(shown.matches("b = = 2").count(), 0, "{shown}");
        assert!(std::error::Error::source(&e).is_some());
    }

    /// A front end that spells options as short flags (`-r HZ`), `start.KEY` as `-S KEY`.
    fn short_flags(option: &str, value: Option<&str>) -> Option<String> {
        if let Some(key) = option.strip_prefix("start.") {
            return Some(format!("-S {key}"));
        }
        let flag = match option {
            "sample_rate_hz" => "-r",
            "spikes" => "-s",
            "resample" => "-R",
            _ => return None,
        };
        Some(match value {
            Some(v) if option != "resample" => format!("{flag} {v}"),
            _ => flag.to_string(),
        })
    }

    #[test]
    fn options_are_renamed_by_the_front_end_only() {
        let spell = short_flags;
        let e = Error::parameter("sample_rate_hz", "must be a positive number of Hz, got -1");
        assert_eq!(
            e.to_string(),
            "invalid parameter `sample_rate_hz`: must be a positive number of Hz, got -1"
        );
        assert_eq!(
            e.rename_options(&spell).to_string(),
            "invalid parameter `-r`: must be a positive number of Hz, got -1"
        );
        let e = Error::parameter("start.k_tip", "must be > 0");
        assert_eq!(
            e.rename_options(&spell).to_string(),
            "invalid parameter `-S k_tip`: must be > 0"
        );
        let e = Error::input(Location::file("r.csv").line(3), "sample 1e308 is too large")
            .with_hints(vec![
                OptionHint::set("spikes", "mask", "replaces isolated ones"),
                OptionHint::new("max_abs", "sets the limit"),
            ]);
        assert_eq!(
            e.to_string(),
            "r.csv, line 3: sample 1e308 is too large (`spikes = mask` replaces isolated ones; \
             `max_abs` sets the limit)"
        );
        assert_eq!(
            e.rename_options(&spell).to_string(),
            "r.csv, line 3: sample 1e308 is too large (`-s mask` replaces isolated ones; \
             `max_abs` sets the limit)"
        );
    }

    #[test]
    fn options_quoted_in_messages_are_renamed_and_nothing_else() {
        let spell = short_flags;
        // A warning: plain text.
        assert_eq!(
            spell_quoted_options(
                "channel `spikes2`: `resample = true` has no effect; `sample_rate_hz = 50` \
                 overrides the files' 100 Hz, `max_abs` is left",
                &spell
            ),
            "channel `spikes2`: `-R` has no effect; `-r 50` overrides the files' 100 Hz, \
             `max_abs` is left"
        );
        // Backticks pair from the left; an unpaired one is kept as text.
        assert_eq!(
            spell_quoted_options("odd ` `spikes` quote", &spell),
            "odd ` `spikes` quote"
        );
        assert_eq!(spell_quoted_options("`spikes`", &spell), "`-s`");
        // The messages of errors, through context, as well as their names.
        let e = Error::analysis("too stiff; check `sample_rate_hz`")
            .context("integrating with `spikes = mask`");
        assert_eq!(
            e.rename_options(&spell).to_string(),
            "integrating with `-s mask`: analysis failed: too stiff; check `-r`"
        );
        let e = Error::input(Location::file("f.json"), "no support `x` (`spikes`)");
        assert_eq!(
            e.rename_options(&spell).to_string(),
            "f.json: no support `x` (`-s`)"
        );
    }
}
