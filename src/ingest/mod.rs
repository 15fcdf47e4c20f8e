//! Ingest: reading accelerometer recordings (CSV) and sensor layouts (TOML).
//!
//! Real files are messy: comma, semicolon or tab delimiters, a trailing delimiter on every row,
//! CRLF line ends, a UTF-8 BOM, quoted fields, decimal commas, units in the header. This module
//! turns them into a validated [`Recording`] with samples in SI units, or an error that names
//! the file, line and column and says what was expected.
//!
//! Two entry points share one parser:
//! - [`read_recording`] loads a whole file (the usual case: 60 s x 4 channels at 128 Hz);
//! - [`CsvStream`] yields blocks of rows so that long records (an hour of 16 channels at
//!   1024 Hz) can be processed with bounded memory.

pub mod sensors;

use std::path::{Path, PathBuf};

use serde::Serialize;

use crate::error::{Error, Result};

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

/// Options that control how a CSV recording is read and validated.
#[derive(Debug, Clone)]
pub struct IngestOptions {
    /// Sample rate in Hz for files without a time column (`--sample-rate`).
    pub sample_rate_hz: Option<f64>,
    /// Overrides the unit of every acceleration channel (`--units g|m/s2`).
    pub units_override: Option<Unit>,
    /// Resample irregular time stamps onto a uniform grid instead of rejecting them.
    pub resample: bool,
    /// Largest allowed deviation of a time step from the median step, relative to the median
    /// step, before the sampling counts as irregular.
    pub jitter_tolerance: f64,
    /// The sample rate the user expects in Hz; a different rate gives a warning.
    pub expected_sample_rate_hz: Option<f64>,
}

impl Default for IngestOptions {
    fn default() -> Self {
        Self {
            sample_rate_hz: None,
            units_override: None,
            resample: false,
            jitter_tolerance: 0.25,
            expected_sample_rate_hz: None,
        }
    }
}

/// How regular the time stamps were.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TimingReport {
    /// Median time step in s (or 1 / the given sample rate).
    pub median_step_s: f64,
    /// Root-mean-square deviation of the time steps from the median step, in s.
    pub jitter_rms_s: f64,
    /// Largest absolute deviation of a time step from the median step, in s.
    pub jitter_max_s: f64,
    /// Whether the samples were resampled onto a uniform grid.
    pub resampled: bool,
    /// Whether the time axis came from a time column (`false`: from `--sample-rate`).
    pub from_time_column: bool,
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
    let _ = (path, options);
    Err(Error::analysis("CSV ingest is not implemented yet"))
}
