//! Ingest: reading accelerometer recordings (CSV) and sensor layouts (TOML).
//!
//! Real files are messy: comma, semicolon or tab delimiters, a trailing delimiter on every row,
//! CRLF line ends, a UTF-8 BOM, quoted fields, decimal commas, units in the header. This module
//! turns them into a validated [`Recording`] with samples in SI units, or an error that names
//! the file, line and column and says what was expected.
//!
//! Two entry points share one parser ([`CsvStream`]):
//! - [`read_recording`] (and [`parse_recording`] for text, [`read_recording_from`] for any
//!   [`Read`]) loads a whole file (the usual case: 60 s x 4 channels at 128 Hz);
//! - [`CsvStream`] yields blocks of rows so that long records (an hour of 16 channels at
//!   1024 Hz) can be processed with bounded memory.
//!
//! The pipeline, one file per step:
//! 1. `tokenizer` (private): bytes to records and fields, counting lines as an editor does;
//! 2. [`dialect`]: delimiter and decimal-comma sniffing;
//! 3. [`header`] and [`units`]: time column, channel names and units;
//! 4. [`cell`]: numbers, and what is wrong with a cell that is none;
//! 5. [`timing`]: nominal step, jitter, irregular steps (default tolerance 1 %, justified
//!    there); [`resample`]: linear interpolation onto a uniform grid with `resample`;
//! 6. [`outliers`]: non-finite, out-of-range samples and isolated spikes, refused or masked
//!    (`max_abs`, `spikes`: refuse or mask);
//! 7. [`checks`]: flat channels, clipping, short records, unexpected sample rate.
//!
//! # File format
//! A header row, then one row per sample. The time column (`time`, `t`, `Time (s)`,
//! `time_s`, `timestamp`, `time (ms)`, `t_ms`, ...) is optional if the sample rate is given.
//! Units in brackets or parentheses (`ax (m/s^2)`, `s1 [g]`, `F (N)`) or as a suffix
//! (`acc_m_s2`, `s1_g`) are converted to SI; `units_override` (g or m/s2) sets the unit of all
//! acceleration channels (those with an acceleration unit or none).

pub mod cell;
pub mod checks;
pub mod dialect;
pub mod header;
pub mod outliers;
pub mod resample;
pub mod sensors;
pub mod stream;
pub mod timing;
mod tokenizer;
pub mod uff;
pub mod units;

use std::io::Read;
use std::path::{Path, PathBuf};

use serde::Serialize;

use crate::error::{Error, Result};

pub use dialect::Dialect;
pub use outliers::SpikePolicy;
pub use stream::{ChannelInfo, CsvStream, FIRST_BLOCK_ROWS, SampleBlock, StreamSummary};

/// Standard gravity in m/s^2, used to convert channels recorded in g.
pub const STANDARD_GRAVITY_M_S2: f64 = 9.80665;

/// The physical unit of a channel's stored samples (after conversion to SI).
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Unit {
    /// Acceleration in m/s^2 (channels given in g are converted to this).
    MetersPerSecond2,
    /// Velocity in m/s.
    MetersPerSecond,
    /// Force in N.
    Newton,
    /// A unit this tool does not convert; the header's text is kept.
    Other(String),
    /// No unit given in the header or on the command line.
    Unknown,
}

impl Unit {
    /// The input unit g for [`IngestOptions::units_override`]: represented as
    /// `Unit::Other("g")` because samples are never stored in g; channels given in g are
    /// multiplied by [`STANDARD_GRAVITY_M_S2`] and stored as [`Unit::MetersPerSecond2`].
    pub fn g() -> Self {
        Unit::Other("g".to_string())
    }

    /// Parses a `units_override` value: `g` or `m/s2` (also `m/s^2`, `m/s²`).
    pub fn parse_override(text: &str) -> Result<Self> {
        let to_si = match units::parse_unit(text) {
            units::ParsedUnit::Channel {
                unit: Unit::MetersPerSecond2,
                to_si,
            } => to_si,
            _ => f64::NAN,
        };
        if to_si == 1.0 {
            Ok(Unit::MetersPerSecond2)
        } else if to_si == STANDARD_GRAVITY_M_S2 {
            Ok(Unit::g())
        } else {
            Err(Error::parameter(
                "units_override",
                format!("expected g or m/s2, got `{text}`"),
            ))
        }
    }

    /// The unit's symbol (`m/s^2`, `m/s`, `N`, the header text, or `?` when unknown).
    pub fn symbol(&self) -> &str {
        match self {
            Unit::MetersPerSecond2 => "m/s^2",
            Unit::MetersPerSecond => "m/s",
            Unit::Newton => "N",
            Unit::Other(text) => text,
            Unit::Unknown => "?",
        }
    }
}

impl std::fmt::Display for Unit {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.symbol())
    }
}

/// Options that control how a CSV recording is read and validated. Errors, warnings and
/// advice name them by these field names (`sample_rate_hz`, `spikes = mask`).
#[derive(Debug, Clone)]
pub struct IngestOptions {
    /// Sample rate in Hz for files without a time column. If the file has a
    /// time column anyway, the given rate wins and the column is only reported on.
    pub sample_rate_hz: Option<f64>,
    /// Overrides the unit of every acceleration channel (g or m/s2): one whose header
    /// gives an acceleration unit or none. `Some(Unit::MetersPerSecond2)` for m/s^2,
    /// `Some(Unit::g())` for g; see [`Unit::parse_override`].
    pub units_override: Option<Unit>,
    /// Resample onto a uniform grid at the nominal rate by linear interpolation instead of
    /// rejecting irregular time stamps. When set, every file with a time
    /// column is resampled (the decision cannot wait for the end of a stream).
    pub resample: bool,
    /// Largest allowed deviation of a time step from the nominal step, relative to the
    /// nominal step, before the sampling counts as irregular; in (0, 0.5). Default 0.01; see
    /// [`timing`] for why, and for the allowance made for rounded time stamps.
    pub jitter_tolerance: f64,
    /// The sample rate the user expects in Hz; a rate more than 1 % off gives a warning.
    pub expected_sample_rate_hz: Option<f64>,
    /// Fewer channels than this are an error (identify's multi-channel methods set 2).
    pub min_channels: usize,
    /// The lowest frequency of interest in Hz; a record shorter than 10 of its periods gives
    /// a warning.
    pub lowest_frequency_hz: Option<f64>,
    /// Largest plausible |sample| in each channel's SI unit, replacing the
    /// physical range of [`outliers::physical_limit`]; samples beyond are outliers.
    pub max_abs: Option<f64>,
    /// What to do with out-of-range samples and isolated spikes.
    pub spikes: SpikePolicy,
}

impl Default for IngestOptions {
    fn default() -> Self {
        Self {
            sample_rate_hz: None,
            units_override: None,
            resample: false,
            jitter_tolerance: 0.01,
            expected_sample_rate_hz: None,
            min_channels: 1,
            lowest_frequency_hz: None,
            max_abs: None,
            spikes: SpikePolicy::Refuse,
        }
    }
}

impl IngestOptions {
    /// Checks every option's range; the error names the option (its CLI flag where it has
    /// one).
    pub fn validate(&self) -> Result<()> {
        let positive = |name: &str, value: Option<f64>| match value {
            Some(v) if !(v.is_finite() && v > 0.0) => Err(Error::parameter(
                name,
                format!("must be a positive number of Hz, got {v}"),
            )),
            _ => Ok(()),
        };
        positive("sample_rate_hz", self.sample_rate_hz)?;
        positive("expected_sample_rate_hz", self.expected_sample_rate_hz)?;
        positive("lowest_frequency_hz", self.lowest_frequency_hz)?;
        if let Some(v) = self.max_abs
            && !(v.is_finite() && v > 0.0)
        {
            return Err(Error::parameter(
                "max_abs",
                format!("must be a positive number (in the channels' SI unit), got {v}"),
            ));
        }
        let tol = self.jitter_tolerance;
        if !(tol.is_finite() && tol > 0.0 && tol < 0.5) {
            return Err(Error::parameter(
                "jitter_tolerance",
                format!("must be in (0, 0.5) (a fraction of the time step), got {tol}"),
            ));
        }
        if self.min_channels == 0 {
            return Err(Error::parameter(
                "min_channels",
                "must be at least 1, got 0",
            ));
        }
        match &self.units_override {
            None | Some(Unit::MetersPerSecond2) => Ok(()),
            Some(Unit::Other(t)) if t.trim().eq_ignore_ascii_case("g") => Ok(()),
            Some(other) => Err(Error::parameter(
                "units_override",
                format!("expected g or m/s2, got `{other}`"),
            )),
        }
    }
}

/// How regular the time stamps were. Deviations are measured from the nominal step
/// ([`timing`]): the median step of the first block of rows, refined by a trimmed mean.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TimingReport {
    /// Median time step in s of the first block of rows (or 1 / the given sample rate).
    pub median_step_s: f64,
    /// Root-mean-square deviation of the time steps from the nominal step, in s.
    pub jitter_rms_s: f64,
    /// Largest absolute deviation of a time step from the nominal step, in s.
    pub jitter_max_s: f64,
    /// Whether the samples were resampled onto a uniform grid.
    pub resampled: bool,
    /// Whether the time axis came from a time column (`false`: from `sample_rate_hz`).
    pub from_time_column: bool,
    /// The nominal step in s that steps are checked against (and the resampling grid step).
    pub nominal_step_s: f64,
    /// Mean time step over the whole record in s (time span / number of steps).
    pub mean_step_s: f64,
    /// Shortest time step in s.
    pub min_step_s: f64,
    /// Longest time step in s.
    pub max_step_s: f64,
    /// Line (1-based) where the step with the largest deviation ends.
    pub worst_step_line: Option<usize>,
    /// Number of steps beyond the tolerance (non-zero only when resampled).
    pub irregular_steps: usize,
    /// The relative tolerance the steps were checked against.
    pub jitter_tolerance: f64,
}

impl TimingReport {
    /// The report for a perfectly uniform axis at `sample_rate_hz` (no time column used).
    pub fn uniform(sample_rate_hz: f64) -> Self {
        let step = 1.0 / sample_rate_hz;
        Self {
            median_step_s: step,
            jitter_rms_s: 0.0,
            jitter_max_s: 0.0,
            resampled: false,
            from_time_column: false,
            nominal_step_s: step,
            mean_step_s: step,
            min_step_s: step,
            max_step_s: step,
            worst_step_line: None,
            irregular_steps: 0,
            jitter_tolerance: 0.0,
        }
    }

    /// Largest step deviation relative to the nominal step (`jitter_max_s / nominal_step_s`).
    pub fn relative_jitter_max(&self) -> f64 {
        self.jitter_max_s / self.nominal_step_s
    }
}

/// One measured channel.
#[derive(Debug, Clone, PartialEq)]
pub struct Channel {
    /// Name from the header (units stripped), e.g. `s1`.
    pub name: String,
    /// Unit of [`Channel::samples`].
    pub unit: Unit,
    /// Uniformly sampled values in `unit`.
    pub samples: Vec<f64>,
}

/// A validated, uniformly sampled multi-channel recording.
#[derive(Debug, Clone, PartialEq)]
pub struct Recording {
    /// Where the data came from (used in messages and reports).
    pub source: PathBuf,
    /// Sample rate in Hz.
    pub sample_rate_hz: f64,
    /// Time of the first sample in s.
    pub start_time_s: f64,
    /// The channels, all of the same length.
    pub channels: Vec<Channel>,
    /// Regularity of the time stamps.
    pub timing: TimingReport,
    /// Non-fatal findings (clipping, short record, unexpected sample rate, ...).
    pub warnings: Vec<String>,
}

impl Recording {
    /// Number of samples per channel.
    pub fn len(&self) -> usize {
        self.channels.first().map_or(0, |c| c.samples.len())
    }

    /// Whether the recording holds no samples.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Duration in s (number of samples / sample rate).
    pub fn duration_s(&self) -> f64 {
        self.len() as f64 / self.sample_rate_hz
    }

    /// Channel names in order.
    pub fn channel_names(&self) -> Vec<String> {
        self.channels.iter().map(|c| c.name.clone()).collect()
    }

    /// Index of the channel called `name`, or an error listing the channels there are.
    pub fn channel_index(&self, name: &str) -> Result<usize> {
        self.channels
            .iter()
            .position(|c| c.name == name)
            .ok_or_else(|| {
                Error::parameter(
                    "channel",
                    format!(
                        "no channel `{name}` in {}; channels are: {}",
                        self.source.display(),
                        self.channel_names().join(", ")
                    ),
                )
            })
    }
}

/// Reads and validates a whole CSV recording.
pub fn read_recording(path: &Path, options: &IngestOptions) -> Result<Recording> {
    collect(CsvStream::open(path, options)?)
}

/// Reads and validates a whole CSV recording from any reader; `source` names it in messages.
pub fn read_recording_from<R: Read>(
    reader: R,
    source: &Path,
    options: &IngestOptions,
) -> Result<Recording> {
    collect(CsvStream::from_reader(reader, source, options)?)
}

/// Parses and validates CSV text; `source` names it in messages.
pub fn parse_recording(text: &str, source: &Path, options: &IngestOptions) -> Result<Recording> {
    read_recording_from(text.as_bytes(), source, options)
}

/// Reads a stream to the end into a [`Recording`].
fn collect<R: Read>(mut stream: CsvStream<R>) -> Result<Recording> {
    let mut samples: Vec<Vec<f64>> = vec![Vec::new(); stream.channels().len()];
    while stream.append_samples(1 << 16, &mut samples)? > 0 {}
    let channels = stream
        .channels()
        .iter()
        .zip(samples)
        .map(|(info, samples)| Channel {
            name: info.name.clone(),
            unit: info.unit.clone(),
            samples,
        })
        .collect();
    let source = stream.source().to_path_buf();
    let summary = stream.finish()?;
    Ok(Recording {
        source,
        sample_rate_hz: summary.sample_rate_hz,
        start_time_s: summary.start_time_s,
        channels,
        timing: summary.timing,
        warnings: summary.warnings,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn units_flag_parses_g_and_m_s2_only() {
        assert_eq!(Unit::parse_override("g").unwrap(), Unit::g());
        assert_eq!(Unit::parse_override("G").unwrap(), Unit::g());
        for text in ["m/s2", "m/s^2", "m/s²"] {
            assert_eq!(Unit::parse_override(text).unwrap(), Unit::MetersPerSecond2);
        }
        let err = Unit::parse_override("N").unwrap_err().to_string();
        assert!(
            err.contains("`units_override`") && err.contains("expected g or m/s2"),
            "{err}"
        );
        assert_eq!(Unit::MetersPerSecond2.to_string(), "m/s^2");
        assert_eq!(Unit::Other("V".into()).to_string(), "V");
    }

    #[test]
    fn options_are_validated_with_the_parameter_named() {
        assert!(IngestOptions::default().validate().is_ok());
        let bad = |o: IngestOptions| o.validate().unwrap_err().to_string();
        let e = bad(IngestOptions {
            sample_rate_hz: Some(-1.0),
            ..IngestOptions::default()
        });
        assert!(e.contains("`sample_rate_hz`") && e.contains("-1"), "{e}");
        let e = bad(IngestOptions {
            jitter_tolerance: 0.5,
            ..IngestOptions::default()
        });
        assert!(
            e.contains("jitter_tolerance") && e.contains("(0, 0.5)"),
            "{e}"
        );
        let e = bad(IngestOptions {
            min_channels: 0,
            ..IngestOptions::default()
        });
        assert!(e.contains("min_channels"), "{e}");
        let e = bad(IngestOptions {
            lowest_frequency_hz: Some(f64::NAN),
            ..IngestOptions::default()
        });
        assert!(e.contains("lowest_frequency_hz"), "{e}");
        let e = bad(IngestOptions {
            units_override: Some(Unit::Newton),
            ..IngestOptions::default()
        });
        assert!(e.contains("`units_override`"), "{e}");
        // Invalid options are reported before the file is read.
        let e = parse_recording(
            "t,a\n0,1\n",
            Path::new("x.csv"),
            &IngestOptions {
                expected_sample_rate_hz: Some(0.0),
                ..IngestOptions::default()
            },
        )
        .unwrap_err();
        assert_eq!(e.exit_code(), 2);
        assert!(e.to_string().contains("expected_sample_rate_hz"), "{e}");
    }

    #[test]
    fn recording_helpers() {
        let r = parse_recording(
            "t,s1,s2\n0,1,2\n0.5,2,1\n1,0,0\n",
            Path::new("x.csv"),
            &IngestOptions::default(),
        )
        .unwrap();
        assert_eq!(r.len(), 3);
        assert!(!r.is_empty());
        assert!((r.duration_s() - 1.5).abs() < 1e-12);
        assert_eq!(r.channel_index("s2").unwrap(), 1);
        let e = r.channel_index("s9").unwrap_err().to_string();
        assert!(e.contains("channels are: s1, s2"), "{e}");
        let t = TimingReport::uniform(200.0);
        assert_eq!((t.median_step_s, t.relative_jitter_max()), (0.005, 0.0));
    }

    #[test]
    fn missing_file_is_an_io_error_naming_it() {
        let e = read_recording(Path::new("/nonexistent/run.csv"), &IngestOptions::default())
            .unwrap_err();
        assert!(matches!(e, Error::Io { .. }));
        assert!(e.to_string().contains("/nonexistent/run.csv"), "{e}");
    }
}
