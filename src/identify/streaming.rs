//! Identification of records too large to hold in memory, in two passes over the file with
//! memory bounded independently of the record's duration.
//!
//! * Pass 0 counts the file's lines (a byte scan) to fix the default Welch segment length,
//!   which depends on the record length (see [`WelchOptions::default_segment_len`]).
//! * Pass 1 streams the CSV ([`CsvStream`]) block by block through the causal
//!   preprocessing ([`CausalFilter`] high-pass, [`CausalDecimator`]) into the Welch
//!   accumulator ([`WelchAccumulator`]: one segment per channel plus the upper triangle of
//!   the spectral matrix) and an [`EnergyProfile`] (at most 4096 bins). After it FDD picks
//!   the peaks exactly as in memory, and the profile says whether the record is a free decay
//!   and where its strongest event is.
//! * Pass 2 streams the file again through the same preprocessing, then through the SSI
//!   decimator, into a [`LagCorrelationAccumulator`] (the last `2 i - 1` rows only, `i` the
//!   block rows) and into the *shape buffer*: a copy of the analysed signals for the
//!   phase-based shapes, eFDD of a free decay and the time plots. The buffer holds at most
//!   [`BUFFER_SAMPLES`] channel-samples. If the whole analysed record fits, it is kept at
//!   the analysed rate (then shapes and damping are computed exactly as in memory);
//!   otherwise at the SSI rate (about 6 times the highest pick), and if that still does not
//!   fit, the window of the cap's length starting one eighth of it before the strongest
//!   event (the loudest bin of the energy profile). The report's `streaming.buffer` says
//!   which, and a warning says when the cap applied.
//!
//! Differences from the in-memory analysis (all documented in the report):
//! the high-pass and decimation filters run twice forward instead of forward and backward
//! (the same magnitude `|H|^2`, plus a phase lag common to all channels); the global detrend is replaced by
//! Welch's per-segment mean removal and by mean removal of the correlations from running
//! sums (`--detrend linear` is applied to the buffer only); the shape buffer may be a
//! window of the record. On the shipped 60 s example the FDD and SSI frequencies agree with
//! the in-memory run to better than 0.05 % (test `streaming_matches_in_memory`).

use std::io::Read;
use std::path::{Path, PathBuf};

use serde::Serialize;

use crate::error::{Error, Result};
use crate::ingest::IngestOptions;
use crate::ingest::sensors::SensorLayout;
use crate::ingest::stream::{CsvStream, SampleBlock};
use crate::signal::{
    CausalDecimator, CausalFilter, LagCorrelationAccumulator, SpectralMatrix, WelchAccumulator,
};

use super::energy_profile::EnergyProfile;
use super::pipeline::{
    AnalysedSignals, ChannelPlan, Excitation, IdentifyOptions, IdentifyResult, check_ssi_length,
    correlation_estimator, finish_ssi, modal_stage, plan_channels, preprocess_design,
    spectral_stage, ssi_from_correlations, ssi_plan, welch_options_for,
};
use super::ssi_cov::SsiOptions;

/// Files at least this large (bytes) are analysed streaming unless asked otherwise:
/// 64 MiB of CSV is about 6 million values, 50 MB as `f64` in memory plus copies.
pub const STREAM_THRESHOLD_BYTES: u64 = 64 << 20;

/// Most channel-samples the shape buffer holds (4 MiB of `f64`).
pub const BUFFER_SAMPLES: usize = 1 << 19;

/// Rows read from the CSV per block.
pub const BLOCK_ROWS: usize = 8192;

/// What the shape buffer holds.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BufferReport {
    /// The cap in channel-samples ([`BUFFER_SAMPLES`]).
    pub cap_channel_samples: usize,
    /// The cap in seconds at the buffer's sample rate.
    pub cap_s: f64,
    /// Channels held (responses, and the force if any).
    pub channels: usize,
    /// Samples per channel held.
    pub samples_per_channel: usize,
    /// Sample rate of the buffer, Hz.
    pub sample_rate_hz: f64,
    /// Decimation from the analysed rate.
    pub decimation: usize,
    /// Start of the buffer relative to the record's first sample, s.
    pub start_s: f64,
    /// Duration held, s.
    pub duration_s: f64,
    /// Whether the buffer holds the whole record.
    pub whole_record: bool,
    /// Time of the strongest event found in pass 1, s from the record's start.
    pub strongest_event_s: f64,
}

/// How a streamed identification ran (the `streaming` object of `modes.json`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StreamingReport {
    /// Passes over the file (besides the line count).
    pub passes: usize,
    /// Rows per block read.
    pub block_rows: usize,
    /// Rows estimated from the line count (for the default segment length).
    pub rows_estimated: usize,
    /// Rows read.
    pub rows: usize,
    /// The shape buffer.
    pub buffer: BufferReport,
    /// Bytes held by the Welch accumulator while streaming.
    pub welch_buffer_bytes: usize,
    /// Bytes held by the correlation accumulator while streaming.
    pub correlation_buffer_bytes: usize,
    /// Decimation factor of the SSI stream (from the analysed rate).
    pub ssi_decimation: usize,
    /// How the results may differ from an in-memory analysis.
    pub differences: Vec<String>,
}

/// Whether a file should be analysed streaming: `forced`, or at least
/// [`STREAM_THRESHOLD_BYTES`] large.
pub fn should_stream(path: &Path, forced: bool) -> bool {
    forced
        || std::fs::metadata(path)
            .map(|m| m.len() >= STREAM_THRESHOLD_BYTES)
            .unwrap_or(false)
}

/// Counts the lines of a file (a byte scan, no parsing).
pub fn count_lines(path: &Path) -> Result<usize> {
    let mut file = std::fs::File::open(path).map_err(|e| Error::io(path, e))?;
    let mut buf = vec![0u8; 1 << 20];
    let (mut lines, mut last) = (0usize, b'\n');
    loop {
        let got = file.read(&mut buf).map_err(|e| Error::io(path, e))?;
        if got == 0 {
            break;
        }
        lines += buf[..got].iter().filter(|&&b| b == b'\n').count();
        last = buf[got - 1];
    }
    Ok(lines + usize::from(last != b'\n'))
}

/// Streams the CSV file at `path` (see the module docs).
pub fn identify_file_streaming(
    path: &Path,
    ingest: &IngestOptions,
    layout: Option<&SensorLayout>,
    options: &IdentifyOptions,
) -> Result<IdentifyResult> {
    let rows = count_lines(path)?.saturating_sub(1);
    identify_stream(|| CsvStream::open(path, ingest), rows, layout, options)
}

/// The causal preprocessing of the selected channels (force first, then responses).
struct Preprocessor {
    select: Vec<usize>,
    highpass: Option<CausalFilter>,
    decimator: CausalDecimator,
    work: Vec<Vec<f64>>,
}

impl Preprocessor {
    fn new(select: Vec<usize>, options: &IdentifyOptions, fs0: f64) -> Result<Self> {
        let (highpass, factor) = preprocess_design(&options.preprocess, fs0)?;
        let l = select.len();
        Ok(Self {
            highpass: highpass.map(|h| CausalFilter::twice(h, l)),
            decimator: CausalDecimator::new(factor, fs0, l)
                .map_err(|e| Error::parameter("--decimate", e.to_string()))?,
            work: vec![Vec::with_capacity(BLOCK_ROWS); l],
            select,
        })
    }

    /// Copies the selected channels of `block` and preprocesses them into `self.work`.
    fn process(&mut self, block: &SampleBlock) {
        for (w, &c) in self.work.iter_mut().zip(&self.select) {
            w.clear();
            w.extend_from_slice(&block.channels[c]);
        }
        if let Some(h) = &mut self.highpass {
            for (ch, w) in self.work.iter_mut().enumerate() {
                h.process(ch, w);
            }
        }
        self.decimator.process(&mut self.work);
    }
}

/// The Welch matrix at the sample rate measured over the whole record (the accumulator ran
/// at the first block's estimate): frequencies scale with the rate, densities inversely.
fn rescale_rate(mut g: SpectralMatrix, fs: f64) -> SpectralMatrix {
    let ratio = g.sample_rate_hz / fs;
    if ratio != 1.0 {
        let n = g.options.segment_len as f64;
        for (k, f) in g.frequencies_hz.iter_mut().enumerate() {
            *f = k as f64 * fs / n;
        }
        g.values.iter_mut().for_each(|v| *v *= ratio);
        g.sample_rate_hz = fs;
    }
    g
}

/// Streams a record opened (twice) by `open`; `rows_estimate` fixes the default Welch
/// segment length. See the module docs for what is held in memory.
pub fn identify_stream<R: Read, F: FnMut() -> Result<CsvStream<R>>>(
    mut open: F,
    rows_estimate: usize,
    layout: Option<&SensorLayout>,
    options: &IdentifyOptions,
) -> Result<IdentifyResult> {
    // Pass 1: Welch and the energy profile.
    let mut stream = open()?;
    let source: PathBuf = stream.source().to_path_buf();
    let all_names = stream.channel_names();
    let all_units: Vec<_> = stream.channels().iter().map(|c| c.unit.clone()).collect();
    let mut warnings = Vec::new();
    let ChannelPlan {
        force_index,
        outputs,
        names,
        reference,
    } = plan_channels(&all_names, &all_units, layout, options, &mut warnings)?;
    let select: Vec<usize> = force_index.iter().copied().chain(outputs.clone()).collect();
    let has_force = force_index.is_some();
    let first = usize::from(has_force);
    let fs0_first = stream.sample_rate_hz();
    let mut pre = Preprocessor::new(select.clone(), options, fs0_first)?;
    let factor = pre.decimator.factor();
    let fs_first = fs0_first / factor as f64;
    let welch = welch_options_for(options, fs_first, rows_estimate.max(1) / factor, &source)?;
    let mut acc = WelchAccumulator::new(select.len(), fs_first, welch)?;
    let welch_buffer_bytes = acc.buffer_bytes();
    let mut profile = EnergyProfile::new(outputs.len());
    let mut block = SampleBlock::default();
    while stream.read_block(BLOCK_ROWS, &mut block)? > 0 {
        pre.process(&block);
        let refs: Vec<&[f64]> = pre.work.iter().map(|c| c.as_slice()).collect();
        acc.push(&refs)?;
        profile.push(&refs[first..]);
    }
    let summary = stream.finish()?;
    warnings.splice(0..0, summary.warnings.iter().cloned());
    let rows = summary.samples;
    if rows == 0 {
        return Err(Error::input(
            crate::error::Location::file(&source),
            "the recording has no samples",
        ));
    }
    let fs0 = summary.sample_rate_hz;
    let fs = fs0 / factor as f64;
    let n = profile.samples();
    if acc.segments() == 0 {
        return Err(Error::input(
            crate::error::Location::file(&source),
            format!("the record ({n} samples after preprocessing) is too short for spectra"),
        ));
    }
    let full = rescale_rate(acc.finish()?, fs);
    let stage = spectral_stage(full, has_force, fs, n, options, &mut warnings)?;
    let excitation = match options.excitation {
        Excitation::Auto if profile.is_free_decay() => Excitation::Impulse,
        Excitation::Auto => Excitation::Ambient,
        e => e,
    };
    let strongest = profile.strongest_sample();
    drop(profile);

    // The SSI stream and the buffer.
    let default_ssi = SsiOptions::default();
    let ssi_options = options.ssi.as_ref().unwrap_or(&default_ssi);
    let plan = ssi_plan(fs, stage.band, &stage.peaks, outputs.len(), ssi_options);
    let l_buf = select.len();
    let cap = BUFFER_SAMPLES / l_buf;
    let buffer_factor = if n <= cap { 1 } else { plan.factor };
    let buffer_len_full = n.div_ceil(buffer_factor);
    let (buf_start, buf_len) = if buffer_len_full <= cap {
        (0, buffer_len_full)
    } else {
        let start = (strongest / buffer_factor)
            .saturating_sub(cap / 8)
            .min(buffer_len_full - cap);
        (start, cap)
    };
    let whole = buf_start == 0 && buf_len == buffer_len_full;
    let fs_buf = fs / buffer_factor as f64;
    if !whole {
        warnings.push(format!(
            "streaming: mode shapes{} and the time plots use {:.1} s of the record \
             ({:.1}-{:.1} s, around the strongest event at {:.1} s, at {fs_buf} Hz): the \
             shape buffer is capped at {BUFFER_SAMPLES} channel-samples",
            if excitation == Excitation::Impulse {
                ", damping"
            } else {
                ""
            },
            buf_len as f64 / fs_buf,
            buf_start as f64 / fs_buf,
            (buf_start + buf_len) as f64 / fs_buf,
            strongest as f64 / fs,
        ));
    }

    // Pass 2: correlations and the buffer.
    let mut stream = open()?;
    let mut pre = Preprocessor::new(select, options, fs0_first)?;
    let mut ssi_decimator = CausalDecimator::new(plan.factor, fs, l_buf)?;
    let mut lags = options
        .ssi
        .as_ref()
        .map(|_| {
            LagCorrelationAccumulator::new(
                outputs.len(),
                plan.max_lag(),
                correlation_estimator(excitation),
                true,
            )
        })
        .transpose()?;
    let correlation_buffer_bytes =
        lags.as_ref().map_or(0, |a| a.buffer_bytes()) + 8 * plan.max_lag() * outputs.len();
    let mut buffer: Vec<Vec<f64>> = vec![Vec::with_capacity(buf_len); l_buf];
    let (mut at_analysed, mut at_decimated) = (0usize, 0usize);
    let keep = |buffer: &mut Vec<Vec<f64>>, data: &[Vec<f64>], at: usize| {
        let len = data.first().map_or(0, |c| c.len());
        let lo = buf_start.max(at).min(at + len);
        let hi = (buf_start + buf_len).min(at + len).max(lo);
        for (b, c) in buffer.iter_mut().zip(data) {
            b.extend_from_slice(&c[lo - at..hi - at]);
        }
    };
    while stream.read_block(BLOCK_ROWS, &mut block)? > 0 {
        pre.process(&block);
        if buffer_factor == 1 {
            keep(&mut buffer, &pre.work, at_analysed);
        }
        at_analysed += pre.work[0].len();
        if lags.is_none() && buffer_factor == 1 {
            continue;
        }
        ssi_decimator.process(&mut pre.work);
        if buffer_factor > 1 {
            keep(&mut buffer, &pre.work, at_decimated);
        }
        at_decimated += pre.work[0].len();
        if let Some(acc) = &mut lags {
            let refs: Vec<&[f64]> = pre.work[first..].iter().map(|c| c.as_slice()).collect();
            acc.push(&refs)?;
        }
    }
    stream.finish()?;

    // Shapes and damping from the buffer (detrended like the in-memory record).
    for b in &mut buffer {
        options.preprocess.detrend.apply(b);
    }
    let force_samples = has_force.then(|| buffer.remove(0));
    let chans: Vec<&[f64]> = buffer.iter().map(|c| c.as_slice()).collect();
    let mut modes = modal_stage(
        &stage,
        &chans,
        fs_buf,
        excitation,
        &names,
        reference,
        layout,
        options,
        &mut warnings,
    )?;
    let ssi_result = lags.map(|acc| {
        check_ssi_length(acc.rows(), &plan)?;
        let r = acc.finish()?;
        ssi_from_correlations(&r, &plan, ssi_options)
    });
    let (ssi, ssi_unmatched) =
        finish_ssi(ssi_result, &mut modes, &options.agreement, &mut warnings);

    let mut differences = vec![
        "Welch removes each segment's mean instead of the record's trend".to_string(),
        "SSI correlations: the record's mean removed from running sums; anti-alias filter run \
         twice forward (same magnitude as zero-phase)"
            .to_string(),
    ];
    if options.preprocess.highpass_hz.is_some() || factor > 1 {
        differences.push(
            "high-pass / decimation filters run twice forward: the zero-phase magnitude |H|^2, \
             plus a phase lag common to all channels"
                .to_string(),
        );
    }
    if !whole {
        differences.push("mode shapes from a window of the record (see buffer)".to_string());
    }
    if buffer_factor > 1 {
        differences.push(format!(
            "mode shapes from the signals decimated by {buffer_factor} (anti-alias filter run twice forward)"
        ));
    }
    let duration_s = rows as f64 / fs0;
    let buffer_report = BufferReport {
        cap_channel_samples: BUFFER_SAMPLES,
        cap_s: cap as f64 / fs_buf,
        channels: l_buf,
        samples_per_channel: chans[0].len(),
        sample_rate_hz: fs_buf,
        decimation: buffer_factor,
        start_s: buf_start as f64 / fs_buf,
        duration_s: chans[0].len() as f64 / fs_buf,
        whole_record: whole,
        strongest_event_s: strongest as f64 / fs,
    };
    let units = outputs.iter().map(|&i| all_units[i].clone()).collect();
    Ok(IdentifyResult {
        source,
        recording_sample_rate_hz: fs0,
        duration_s,
        channels: all_names,
        reference: names[reference].clone(),
        force: options.force.clone(),
        signals: AnalysedSignals {
            sample_rate_hz: fs_buf,
            start_time_s: summary.start_time_s + buf_start as f64 / fs_buf,
            units,
            names,
            samples: buffer,
            force: force_samples,
        },
        band_hz: stage.band,
        spectra: stage.spectra,
        singular_values: stage.sv,
        floor_log10: stage.floor_log10,
        modes,
        ssi,
        ssi_unmatched,
        frf: stage.frf,
        warnings,
        excitation,
        options: options.clone(),
        streaming: Some(StreamingReport {
            passes: 2,
            block_rows: BLOCK_ROWS,
            rows_estimated: rows_estimate,
            rows,
            buffer: buffer_report,
            welch_buffer_bytes,
            correlation_buffer_bytes,
            ssi_decimation: plan.factor,
            differences,
        }),
    })
}
