//! The one library call behind the `identify` command: an [`IdentifyRequest`] (the file, the
//! sensor layout, how to read it, the analysis options) in, an [`IdentifyOutcome`] (the
//! result and the layout it used) out. Reading the recording (CSV, streamed CSV or Universal
//! File dataset 58), the per-channel units and the conversion of velocities to acceleration
//! happen here, so the CLI only maps flags and writes files.

use std::path::PathBuf;

use crate::error::{Error, Result};
use crate::ingest::sensors::SensorLayout;
use crate::ingest::uff::{looks_like_uff, read_uff_recording};
use crate::ingest::units::{UnitsSource, apply_channel_units};
use crate::ingest::{IngestOptions, Recording, Unit, read_recording};
use crate::signal::differentiate;

use super::options::IdentifyOptions;
use super::pipeline::identify;
use super::result::IdentifyResult;
use super::streaming::{identify_file_streaming, should_stream};

/// Whether a CSV record is streamed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum StreamMode {
    /// Streamed when the file is [`super::streaming::STREAM_THRESHOLD_BYTES`] or larger.
    #[default]
    Auto,
    /// Always streamed (`--stream`).
    Always,
    /// Never streamed (`--no-stream`).
    Never,
}

/// How the recording was read.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum InputFormat {
    /// A CSV file held in memory.
    Csv,
    /// A CSV file streamed in two passes.
    CsvStreamed,
    /// A Universal File (dataset 58 time records).
    UniversalFile,
}

/// Everything `identify` needs.
#[derive(Debug, Clone)]
pub struct IdentifyRequest {
    /// The recording: CSV, or Universal File (`.uff`, `.unv`, or a first line `-1`).
    pub file: PathBuf,
    /// Sensor layout (TOML), if any.
    pub sensors: Option<PathBuf>,
    /// How to read and validate the file.
    pub ingest: IngestOptions,
    /// Per-channel units `(channel, unit)` (`--channel-units`); the layout's `unit` entries
    /// are added to them.
    pub channel_units: Vec<(String, String)>,
    /// Streaming of CSV files.
    pub stream: StreamMode,
    /// The analysis.
    pub options: IdentifyOptions,
}

/// What `identify` produced.
#[derive(Debug, Clone)]
pub struct IdentifyOutcome {
    /// The identification.
    pub result: IdentifyResult,
    /// The sensor layout used.
    pub layout: Option<SensorLayout>,
    /// How the file was read.
    pub format: InputFormat,
}

/// Runs `identify` as the request says.
pub fn run_identify(request: &IdentifyRequest) -> Result<IdentifyOutcome> {
    request.ingest.validate()?;
    let layout = request
        .sensors
        .as_deref()
        .map(SensorLayout::read)
        .transpose()?;
    let units = merged_units(&request.channel_units, layout.as_ref())?;
    let uff = looks_like_uff(&request.file);
    let streamed = !uff
        && match request.stream {
            StreamMode::Always => true,
            StreamMode::Never => false,
            StreamMode::Auto => should_stream(&request.file, false),
        };
    if streamed {
        if !units.is_empty() {
            return Err(Error::parameter(
                "channel_units",
                "per-channel units are applied to records held in memory; use `stream = in_memory` \
                 (or give the units in the CSV header)",
            ));
        }
        let result = identify_file_streaming(
            &request.file,
            &request.ingest,
            layout.as_ref(),
            &request.options,
        )?;
        return Ok(IdentifyOutcome {
            result,
            layout,
            format: InputFormat::CsvStreamed,
        });
    }
    let mut recording = if uff {
        read_uff_recording(&request.file, &request.ingest)?
    } else {
        read_recording(&request.file, &request.ingest)?
    };
    let source = if request.channel_units.is_empty() {
        UnitsSource::SensorLayout
    } else {
        UnitsSource::Option
    };
    let mut notes = apply_channel_units(&mut recording, &units, source)?;
    notes.extend(to_one_quantity(
        &mut recording,
        request.options.force.as_deref(),
    ));
    let mut result = identify(&recording, layout.as_ref(), &request.options)?;
    result.input.conversions = notes;
    Ok(IdentifyOutcome {
        result,
        layout,
        format: if uff {
            InputFormat::UniversalFile
        } else {
            InputFormat::Csv
        },
    })
}

/// `--channel-units` plus the layout's `unit` entries; the same channel with two different
/// units is an error.
fn merged_units(
    given: &[(String, String)],
    layout: Option<&SensorLayout>,
) -> Result<Vec<(String, String)>> {
    let mut out = given.to_vec();
    for s in layout.map_or(&[][..], |l| l.sensors.as_slice()) {
        let Some(u) = &s.unit else { continue };
        match out.iter().find(|(n, _)| *n == s.channel) {
            Some((_, v)) if v != u => {
                return Err(Error::parameter(
                    "channel_units",
                    format!(
                        "channel `{}`: `channel_units` says {v}, the sensor layout says {u}",
                        s.channel
                    ),
                ));
            }
            Some(_) => {}
            None => out.push((s.channel.clone(), u.clone())),
        }
    }
    Ok(out)
}

/// When the response channels (all but `force`) mix velocity and acceleration, the
/// velocities are differentiated to acceleration ([`differentiate()`]); returns a note per
/// channel converted.
pub fn to_one_quantity(recording: &mut Recording, force: Option<&str>) -> Vec<String> {
    let responses = |c: &&mut crate::ingest::Channel| Some(c.name.as_str()) != force;
    let has = |u: Unit, r: &Recording| {
        r.channels
            .iter()
            .any(|c| Some(c.name.as_str()) != force && c.unit == u)
    };
    if !(has(Unit::MetersPerSecond, recording) && has(Unit::MetersPerSecond2, recording)) {
        return Vec::new();
    }
    let fs = recording.sample_rate_hz;
    let mut notes = Vec::new();
    for c in recording.channels.iter_mut().filter(responses) {
        if c.unit == Unit::MetersPerSecond {
            c.samples = differentiate(&c.samples, fs);
            c.unit = Unit::MetersPerSecond2;
            notes.push(format!(
                "channel `{}`: velocity (m/s) differentiated to acceleration (m/s^2) in the \
                 frequency domain, so that all responses are accelerations",
                c.name
            ));
        }
    }
    notes
}
