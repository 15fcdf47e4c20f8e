//! Identification of records too large to hold in memory, in two passes over the file with
//! memory bounded independently of the record's duration.
//!
//! * Pass 0 counts the file's lines (a byte scan) to fix the default Welch segment length,
//!   which depends on the record length (see [`super::spectral::default_segment_len`]).
//! * Pass 1 streams the CSV ([`CsvStream`]) block by block through the causal
//!   preprocessing ([`CausalFilter`] high-pass, [`CausalDecimator`]) into the Welch
//!   accumulator ([`WelchAccumulator`]: one segment per channel plus the upper triangle of
//!   the spectral matrix) and an [`EnergyProfile`] (at most 4096 bins). After it FDD picks
//!   the peaks exactly as in memory, and the profile says whether the record is a free decay
//!   and where its strongest event is.
//! * Pass 2 streams the file again through the same preprocessing, then through the SSI
//!   decimator, into a [`HankelAccumulator`] (lag products by block, the first `3 i` and the
//!   last `2 i - 1` rows only, `i` the block rows) and into the *shape buffer*: a copy of the analysed signals for the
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
//! Welch's per-segment mean removal and by the removal of pass 1's channel means from the
//! SSI Hankel matrix (`--detrend linear` is applied to the buffer only); the default Welch
//! segment is the 16 s first pass unless `--band` gives the lowest frequency of interest;
//! outliers (which need medians) are looked for in the shape buffer only; the shape buffer
//! may be a window of the record. On the shipped 60 s example the FDD and SSI frequencies
//! agree with the in-memory run to better than 0.05 % (test `streaming_matches_in_memory`).

use std::io::Read;
use std::path::{Path, PathBuf};

use serde::Serialize;

use crate::error::{Error, Result};
use crate::ingest::IngestOptions;
use crate::ingest::sensors::SensorLayout;
use crate::ingest::stream::{CsvStream, SampleBlock};
use crate::signal::{
    CausalDecimator, CausalFilter, HankelAccumulator, SpectralMatrix, WelchAccumulator,
};

use super::checks::{InputReport, OffsetDrift, check_sample_rate, check_values};
use super::energy_profile::EnergyProfile;
use super::fdd_stage::ModalStageInput;
use super::hammer::{HammerInput, hammer_analysis};
use super::options::{Excitation, IdentifyOptions};
use super::pipeline::{
    ChannelPlan, ResultParts, assemble, modal_and_ssi, plan_channels, preprocess_design,
};
use super::result::{AnalysedSignals, IdentifyResult};
use super::spectral::{lowest_of_interest, segment_rule_text, spectral_stage, welch_options_for};
use super::ssi_cov::{SsiOptions, ssi_cov};
use super::ssi_stage::{SsiPlan, check_ssi_length, ssi_plan};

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
    // Regular files only: a device such as /dev/zero has no end to count to.
    let mut file = crate::files::open_input(path)?;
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
                .map_err(|e| Error::parameter("preprocess.decimate", e.to_string()))?,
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

/// What pass 1 leaves: the plan, the Welch matrix, the energy profile and running sums.
struct PassOne {
    source: PathBuf,
    all_names: Vec<String>,
    all_units: Vec<crate::ingest::Unit>,
    plan: ChannelPlan,
    select: Vec<usize>,
    fs0_first: f64,
    factor: usize,
    rows_estimate: usize,
    welch_buffer_bytes: usize,
    full: SpectralMatrix,
    rows: usize,
    fs0: f64,
    start_time_s: f64,
    /// Analysed samples per channel.
    n: usize,
    free_decay: bool,
    strongest: usize,
    /// Per response: mean and RMS (about the mean) of the analysed signal.
    means: Vec<f64>,
    rms: Vec<f64>,
    offsets: Vec<OffsetDrift>,
    warnings: Vec<String>,
}

/// Pass 1: checks, Welch matrix, energy profile, channel means and drift sums.
fn pass_one<R: Read, F: FnMut() -> Result<CsvStream<R>>>(
    open: &mut F,
    rows_estimate: usize,
    layout: Option<&SensorLayout>,
    options: &IdentifyOptions,
) -> Result<PassOne> {
    let mut stream = open()?;
    let source: PathBuf = stream.source().to_path_buf();
    let all_names = stream.channel_names();
    let all_units: Vec<_> = stream.channels().iter().map(|c| c.unit.clone()).collect();
    let mut warnings = Vec::new();
    let plan = plan_channels(&all_names, &all_units, layout, options, &mut warnings)?;
    let select: Vec<usize> = plan
        .force_index
        .iter()
        .copied()
        .chain(plan.outputs.clone())
        .collect();
    let first = usize::from(plan.force_index.is_some());
    let fs0_first = stream.sample_rate_hz();
    check_sample_rate(fs0_first, &source)?;
    let mut pre = Preprocessor::new(select.clone(), options, fs0_first)?;
    let factor = pre.decimator.factor();
    let fs_first = fs0_first / factor as f64;
    let welch = welch_options_for(
        options,
        fs_first,
        rows_estimate.max(1) / factor,
        lowest_of_interest(options),
        &source,
    )?;
    let mut acc = WelchAccumulator::new(select.len(), fs_first, welch)?;
    let welch_buffer_bytes = acc.buffer_bytes();
    let l = plan.outputs.len();
    let mut profile = EnergyProfile::new(l);
    let mut drift = vec![super::checks::DriftSums::default(); l];
    let (mut sum, mut sum_sq) = (vec![0.0; l], vec![0.0; l]);
    let mut block = SampleBlock::default();
    let mut at = 0;
    while stream.read_block(BLOCK_ROWS, &mut block)? > 0 {
        let raw: Vec<&[f64]> = block.channels.iter().map(|c| c.as_slice()).collect();
        check_values_block(&all_names, &raw, at, fs0_first, &source)?;
        for (d, &i) in drift.iter_mut().zip(&plan.outputs) {
            d.push(&block.channels[i]);
        }
        at += raw.first().map_or(0, |c| c.len());
        pre.process(&block);
        let refs: Vec<&[f64]> = pre.work.iter().map(|c| c.as_slice()).collect();
        acc.push(&refs)?;
        profile.push(&refs[first..]);
        for (c, x) in refs[first..].iter().enumerate() {
            sum[c] += x.iter().sum::<f64>();
            sum_sq[c] += x.iter().map(|v| v * v).sum::<f64>();
        }
    }
    let summary = stream.finish()?;
    warnings.splice(0..0, summary.warnings.iter().cloned());
    let rows = summary.samples;
    let n = profile.samples();
    if rows == 0 {
        return Err(Error::input(
            crate::error::Location::file(&source),
            "the recording has no samples",
        ));
    }
    if acc.segments() == 0 {
        return Err(Error::input(
            crate::error::Location::file(&source),
            format!("the record ({n} samples after preprocessing) is too short for spectra"),
        ));
    }
    let fs0 = summary.sample_rate_hz;
    check_sample_rate(fs0, &source)?;
    let fs = fs0 / factor as f64;
    let means: Vec<f64> = sum.iter().map(|s| s / n.max(1) as f64).collect();
    let rms: Vec<f64> = sum_sq
        .iter()
        .zip(&means)
        .map(|(s, m)| (s / n.max(1) as f64 - m * m).max(0.0).sqrt())
        .collect();
    let offsets = drift
        .iter()
        .zip(&plan.names)
        .filter_map(|(d, name)| d.finish(name, fs0))
        .collect();
    Ok(PassOne {
        full: rescale_rate(acc.finish()?, fs),
        source,
        all_names,
        all_units,
        plan,
        select,
        fs0_first,
        factor,
        rows_estimate,
        welch_buffer_bytes,
        rows,
        fs0,
        start_time_s: summary.start_time_s,
        n,
        free_decay: profile.is_free_decay(),
        strongest: profile.strongest_sample(),
        means,
        rms,
        offsets,
        warnings,
    })
}

/// [`check_values`] on a block starting at sample `first` of the record.
fn check_values_block(
    names: &[String],
    raw: &[&[f64]],
    first: usize,
    fs: f64,
    source: &Path,
) -> Result<()> {
    if first == 0 {
        check_values(names, raw, fs, source)
    } else {
        super::checks::check_values_from(names, raw, first, fs, source)
    }
}

/// Where the shape buffer sits in the analysed record.
struct BufferPlan {
    factor: usize,
    start: usize,
    len: usize,
    whole: bool,
    fs: f64,
    cap: usize,
}

/// The shape buffer for `n` analysed samples of `channels` at `fs` (module docs).
fn buffer_plan(
    n: usize,
    channels: usize,
    ssi_factor: usize,
    strongest: usize,
    fs: f64,
) -> BufferPlan {
    let cap = BUFFER_SAMPLES / channels;
    let factor = if n <= cap { 1 } else { ssi_factor };
    let len_full = n.div_ceil(factor);
    let (start, len) = if len_full <= cap {
        (0, len_full)
    } else {
        let start = (strongest / factor)
            .saturating_sub(cap / 8)
            .min(len_full - cap);
        (start, cap)
    };
    BufferPlan {
        factor,
        start,
        len,
        whole: start == 0 && len == len_full,
        fs: fs / factor as f64,
        cap,
    }
}

/// Pass 2: the shape buffer and, with SSI, the Hankel estimate at the SSI rate.
fn pass_two<R: Read, F: FnMut() -> Result<CsvStream<R>>>(
    open: &mut F,
    p1: &PassOne,
    options: &IdentifyOptions,
    plan: &SsiPlan,
    buffer: &BufferPlan,
    ssi_scales: Option<&[f64]>,
) -> Result<(Vec<Vec<f64>>, Option<crate::signal::HankelEstimate>, usize)> {
    let fs = p1.fs0 / p1.factor as f64;
    let first = usize::from(p1.plan.force_index.is_some());
    let l_buf = p1.select.len();
    let l = p1.plan.outputs.len();
    let mut stream = open()?;
    let mut pre = Preprocessor::new(p1.select.clone(), options, p1.fs0_first)?;
    let mut ssi_decimator = CausalDecimator::new(plan.factor, fs, l_buf)?;
    let default_ssi = SsiOptions::default();
    let ssi_options = options.ssi.as_ref().unwrap_or(&default_ssi);
    let scale = |c: usize| ssi_scales.map_or(1.0, |s| s[c]);
    let mut hankel = options
        .ssi
        .as_ref()
        .map(|_| {
            let rows = p1.n / plan.factor;
            let means = (0..l).map(|c| p1.means[c] / scale(c)).collect();
            HankelAccumulator::new(l, plan.block_rows, plan.block_len(rows, ssi_options), means)
        })
        .transpose()?;
    let mut kept: Vec<Vec<f64>> = vec![Vec::with_capacity(buffer.len); l_buf];
    let (mut at_analysed, mut at_decimated) = (0usize, 0usize);
    let keep = |kept: &mut Vec<Vec<f64>>, data: &[Vec<f64>], at: usize| {
        let len = data.first().map_or(0, |c| c.len());
        let lo = buffer.start.max(at).min(at + len);
        let hi = (buffer.start + buffer.len).min(at + len).max(lo);
        for (b, c) in kept.iter_mut().zip(data) {
            b.extend_from_slice(&c[lo - at..hi - at]);
        }
    };
    let mut block = SampleBlock::default();
    while stream.read_block(BLOCK_ROWS, &mut block)? > 0 {
        pre.process(&block);
        if buffer.factor == 1 {
            keep(&mut kept, &pre.work, at_analysed);
        }
        at_analysed += pre.work[0].len();
        if hankel.is_none() && buffer.factor == 1 {
            continue;
        }
        ssi_decimator.process(&mut pre.work);
        if buffer.factor > 1 {
            keep(&mut kept, &pre.work, at_decimated);
        }
        at_decimated += pre.work[0].len();
        if let Some(acc) = &mut hankel {
            if ssi_scales.is_some() {
                for (c, w) in pre.work[first..].iter_mut().enumerate() {
                    let k = scale(c);
                    w.iter_mut().for_each(|v| *v /= k);
                }
            }
            let refs: Vec<&[f64]> = pre.work[first..].iter().map(|c| c.as_slice()).collect();
            acc.push(&refs)?;
        }
    }
    stream.finish()?;
    let bytes = hankel.as_ref().map_or(0, |a| a.buffer_bytes());
    let estimate = hankel
        .map(|acc| {
            check_ssi_length(acc.rows(), plan)?;
            acc.finish()
        })
        .transpose();
    // An SSI failure is reported, not fatal: the FDD results stand.
    let estimate: Option<crate::signal::HankelEstimate> = estimate.unwrap_or_default();
    Ok((kept, estimate, bytes))
}

/// Streams a record opened (twice) by `open`; `rows_estimate` fixes the default Welch
/// segment length. See the module docs for what is held in memory.
pub fn identify_stream<R: Read, F: FnMut() -> Result<CsvStream<R>>>(
    mut open: F,
    rows_estimate: usize,
    layout: Option<&SensorLayout>,
    options: &IdentifyOptions,
) -> Result<IdentifyResult> {
    let p1 = pass_one(&mut open, rows_estimate, layout, options)?;
    let mut warnings = p1.warnings.clone();
    let fs = p1.fs0 / p1.factor as f64;
    let has_force = p1.plan.force_index.is_some();
    let (mut input, scales, segment_rule, stage) = pass_one_spectra(&p1, options, &mut warnings)?;
    let excitation = options.excitation.resolve(p1.free_decay);
    let default_ssi = SsiOptions::default();
    let ssi_options = options.ssi.as_ref().unwrap_or(&default_ssi);
    let plan = ssi_plan(
        fs,
        stage.band,
        &stage.peaks,
        p1.plan.outputs.len(),
        ssi_options,
    );
    let buffer = buffer_plan(p1.n, p1.select.len(), plan.factor, p1.strongest, fs);
    warnings.extend(partial_buffer_warning(
        &buffer,
        excitation,
        p1.strongest as f64 / fs,
    ));
    let (mut kept, estimate, hankel_bytes) =
        pass_two(&mut open, &p1, options, &plan, &buffer, scales.as_deref())?;
    let force_samples = detrend_buffer(
        &mut kept,
        has_force,
        &p1.plan.names,
        &buffer,
        options,
        &mut input,
    );
    warnings.extend(super::checks::warnings(
        &input,
        options.preprocess.detrend == crate::signal::Detrend::Linear
            || options.preprocess.highpass_hz.is_some(),
    ));
    let chans: Vec<&[f64]> = kept.iter().map(|c| c.as_slice()).collect();
    let hammer = buffer_hammer(
        force_samples.as_deref(),
        &chans,
        &p1,
        &buffer,
        stage.band,
        options,
        &mut warnings,
    )?;
    let modal_input = ModalStageInput {
        stage: &stage,
        chans: &chans,
        fs: buffer.fs,
        excitation,
        names: &p1.plan.names,
        reference: p1.plan.reference,
        layout,
        options,
        hammer: hammer.as_ref(),
    };
    let ssi_run = match (&options.ssi, estimate) {
        (Some(o), Some(est)) => {
            let (plan, scales) = (&plan, scales.clone());
            Some(move || {
                ssi_cov(
                    &est,
                    plan.sample_rate_hz,
                    plan.max_order,
                    plan.band,
                    scales.as_deref().unwrap_or(&[]),
                    o,
                )
            })
        }
        (Some(_), None) => {
            warnings.push(
                "SSI-cov did not run: the record is too short for its block rows".to_string(),
            );
            None
        }
        _ => None,
    };
    // The streamed Hankel estimate holds only this run's lags: no second look for partners;
    // the buffer is not the whole record: no free-decay refinement.
    let no_rerun: Option<fn(usize) -> Result<super::ssi_cov::SsiResult>> = None;
    let (merged, ssi) = modal_and_ssi(&modal_input, ssi_run, no_rerun, false, &mut warnings)?;
    let report = streaming_report(&p1, options, &plan, &buffer, chans[0].len(), hankel_bytes);
    let units = p1.plan.outputs.iter().map(|&i| p1.all_units[i].clone());
    Ok(assemble(ResultParts {
        source: p1.source.clone(),
        recording_sample_rate_hz: p1.fs0,
        duration_s: p1.rows as f64 / p1.fs0,
        channels: p1.all_names.clone(),
        signals: AnalysedSignals {
            sample_rate_hz: buffer.fs,
            start_time_s: p1.start_time_s + buffer.start as f64 / buffer.fs,
            units: units.collect(),
            names: p1.plan.names.clone(),
            samples: kept,
            force: force_samples,
        },
        plan: p1.plan,
        input,
        segment_rule,
        stage,
        merged,
        ssi,
        warnings,
        excitation,
        options: options.clone(),
        streaming: Some(report),
        hammer,
    }))
}

/// The input report, channel scales, segment rule and spectral stage of the first pass.
fn pass_one_spectra(
    p1: &PassOne,
    options: &IdentifyOptions,
    warnings: &mut Vec<String>,
) -> Result<(
    InputReport,
    Option<Vec<f64>>,
    String,
    super::spectral::SpectralStage,
)> {
    let fs = p1.fs0 / p1.factor as f64;
    let mut input = InputReport {
        channel_rms: p1.rms.clone(),
        offsets: p1.offsets.clone(),
        ..InputReport::default()
    };
    let scales = input.set_scale_disparity();
    let segment_rule =
        segment_rule_text(options, &p1.full.options, fs, lowest_of_interest(options));
    let stage = spectral_stage(
        p1.full.clone(),
        p1.plan.force_index.is_some(),
        p1.n,
        scales.clone(),
        options,
        warnings,
    )?;
    input.duplicate_channels = super::checks::spectral_duplicates(&p1.plan.names, &stage.spectra);
    Ok((input, scales, segment_rule, stage))
}

/// The hammer analysis of the buffer's force (`None` without a force channel), with a
/// warning when the buffer holds only part of the record (and so of its hits).
fn buffer_hammer(
    force: Option<&[f64]>,
    chans: &[&[f64]],
    p1: &PassOne,
    buffer: &BufferPlan,
    band: (f64, f64),
    options: &IdentifyOptions,
    warnings: &mut Vec<String>,
) -> Result<Option<super::hammer::HammerAnalysis>> {
    let Some(force) = force else {
        return Ok(None);
    };
    if !buffer.whole {
        warnings.push(format!(
            "hammer: the FRFs use the hits in the shape buffer only ({:.1} s from \
             {:.1} s); analyse the record in memory (`stream = in_memory`) for all of them",
            buffer.len as f64 / buffer.fs,
            buffer.start as f64 / buffer.fs
        ));
    }
    let input = HammerInput {
        force,
        responses: chans,
        names: &p1.plan.names,
        unit: &p1.all_units[p1.plan.outputs[0]],
        fs: buffer.fs,
        band,
    };
    hammer_analysis(&input, options, warnings).map(Some)
}

/// The buffer's channels detrended like the in-memory record (the shapes and damping come
/// from them), the force taken out of them, and their outliers noted in `input`; returns
/// the force.
fn detrend_buffer(
    kept: &mut Vec<Vec<f64>>,
    has_force: bool,
    names: &[String],
    buffer: &BufferPlan,
    options: &IdentifyOptions,
    input: &mut InputReport,
) -> Option<Vec<f64>> {
    for b in kept.iter_mut() {
        options.preprocess.detrend.apply(b);
    }
    let force = has_force.then(|| kept.remove(0));
    for (name, x) in names.iter().zip(kept.iter()) {
        input
            .outliers
            .extend(super::checks::find_outlier(name, x, buffer.fs));
    }
    force
}

/// The warning that the shapes (and, for an impulse, the damping) come from part of the
/// record only; `None` when the buffer holds it whole.
fn partial_buffer_warning(
    buffer: &BufferPlan,
    excitation: Excitation,
    strongest_s: f64,
) -> Option<String> {
    (!buffer.whole).then(|| {
        format!(
            "streaming: mode shapes{} and the time plots use {:.1} s of the record \
             ({:.1}-{:.1} s, around the strongest event at {:.1} s, at {} Hz): the \
             shape buffer is capped at {BUFFER_SAMPLES} channel-samples",
            if excitation == Excitation::Impulse {
                ", damping"
            } else {
                ""
            },
            buffer.len as f64 / buffer.fs,
            buffer.start as f64 / buffer.fs,
            (buffer.start + buffer.len) as f64 / buffer.fs,
            strongest_s,
            buffer.fs,
        )
    })
}

/// The `streaming` section of the report; `held` samples per channel are in the buffer.
fn streaming_report(
    p1: &PassOne,
    options: &IdentifyOptions,
    plan: &SsiPlan,
    buffer: &BufferPlan,
    held: usize,
    hankel_bytes: usize,
) -> StreamingReport {
    let strongest_event_s = p1.strongest as f64 * p1.factor as f64 / p1.fs0;
    let mut differences = vec![
        "Welch removes each segment's mean instead of the record's trend".to_string(),
        "SSI Hankel matrix: pass 1's channel means removed; anti-alias filter run twice \
         forward (same magnitude as zero-phase)"
            .to_string(),
    ];
    if options.preprocess.highpass_hz.is_some() || p1.factor > 1 {
        differences.push(
            "high-pass / decimation filters run twice forward: the zero-phase magnitude |H|^2, \
             plus a phase lag common to all channels"
                .to_string(),
        );
    }
    if options.welch.segment_s.is_none() && lowest_of_interest(options).is_none() {
        differences.push(
            "default Welch segment from the 16 s first pass (no second pass over the file); \
             give `band_hz` or `welch.segment_s` for long segments"
                .to_string(),
        );
    }
    if !buffer.whole {
        differences.push("mode shapes from a window of the record (see buffer)".to_string());
    }
    if buffer.factor > 1 {
        differences.push(format!(
            "mode shapes from the signals decimated by {} (anti-alias filter run twice forward)",
            buffer.factor
        ));
    }
    StreamingReport {
        passes: 2,
        block_rows: BLOCK_ROWS,
        rows_estimated: p1.rows_estimate,
        rows: p1.rows,
        buffer: BufferReport {
            cap_channel_samples: BUFFER_SAMPLES,
            cap_s: buffer.cap as f64 / buffer.fs,
            channels: p1.select.len(),
            samples_per_channel: held,
            sample_rate_hz: buffer.fs,
            decimation: buffer.factor,
            start_s: buffer.start as f64 / buffer.fs,
            duration_s: held as f64 / buffer.fs,
            whole_record: buffer.whole,
            strongest_event_s,
        },
        welch_buffer_bytes: p1.welch_buffer_bytes,
        correlation_buffer_bytes: hankel_bytes,
        ssi_decimation: plan.factor,
        differences,
    }
}
