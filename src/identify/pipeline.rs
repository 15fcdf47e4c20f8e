//! The whole identification of a record held in memory, from a [`Recording`] and options to
//! an [`IdentifyResult`]. [`super::streaming`] runs the same stages on a streamed file; both
//! build their result with `assemble`.
//!
//! Steps (each documented in its own module):
//!
//! 0. Checks of the values ([`super::checks`]): unanalysable samples are errors; outliers,
//!    offsets and drift, duplicated channels and scale disparity are reported.
//! 1. Preprocess every channel: detrend (mean or line), optional zero-phase high-pass,
//!    optional anti-aliased decimation.
//! 2. Welch spectral matrix (segment from the record, [`super::spectral`]); with a force,
//!    the hammer test: hits, FRFs averaged over them, modes from the FRF ([`super::hammer`]).
//! 3. FDD singular values, peaks.
//! 4. Per peak: eFDD damping and frequency, phase-based shape, nodal diameter
//!    ([`super::fdd_stage`]).
//! 5. At the same time, on a second thread, SSI-cov with stable clusters and their
//!    uncertainty ([`super::ssi_stage`]).
//! 6. One reported estimate per mode, SSI-only modes, close pairs, harmonics
//!    ([`super::merge`]).

use std::path::PathBuf;

use crate::error::{Error, Result};
use crate::ingest::sensors::SensorLayout;
use crate::ingest::{Recording, Unit};
use crate::signal::{FilterBand, SosFilter, WelchOptions, butterworth, decimate, welch_csd};

use super::checks::{
    InputReport, SCALE_DISPARITY, channel_rms, check_sample_rate, check_values, find_offset_drift,
    find_outlier, spectral_duplicates,
};
use super::fdd_stage::{ModalStageInput, fdd_modes};
use super::free_decay::refine_with_free_decays;
use super::hammer::{HammerAnalysis, HammerInput, hammer_analysis};
use super::merge::{Merged, merge};
use super::options::{Excitation, IdentifyOptions, PreprocessOptions};
use super::partners::{flag_unresolved_partners, second_look};
use super::result::{AnalysedSignals, IdentifyResult};
use super::spectral::{
    SpectralStage, lowest_of_interest, segment_rule_text, spectral_stage, welch_options_for,
};
use super::ssi_cov::SsiResult;
use super::ssi_stage::{SsiPlan, run_ssi, ssi_plan};
use super::streaming::StreamingReport;

/// Whether a record looks like a free decay: the mean square of its last quarter (all
/// channels together) is below 5 % of that of its strongest eighth. Stationary random
/// response gives a ratio near 1; an impulse test that decays within the record, near 0.
pub fn is_free_decay(channels: &[&[f64]]) -> bool {
    let n = channels.first().map_or(0, |c| c.len());
    if n < 16 {
        return false;
    }
    let block = |a: usize, b: usize| -> f64 {
        channels
            .iter()
            .map(|c| c[a..b].iter().map(|v| v * v).sum::<f64>())
            .sum::<f64>()
            / (b - a) as f64
    };
    let strongest = (0..8)
        .map(|i| block(i * n / 8, (i + 1) * n / 8))
        .fold(0.0, f64::max);
    strongest > 0.0 && block(3 * n / 4, n) < 0.05 * strongest
}

/// Which channels are responses, which is the force and which the reference.
#[derive(Debug, Clone)]
pub(crate) struct ChannelPlan {
    pub(crate) force_index: Option<usize>,
    pub(crate) outputs: Vec<usize>,
    pub(crate) names: Vec<String>,
    pub(crate) reference: usize,
}

/// Checks `--force`, `--reference`, the layout and the units against the channels of the
/// record. Response channels that measure different quantities (or some with a unit and some
/// without) are refused: their relative amplitudes and phases would mix quantities (an
/// acceleration leads a velocity by 90 deg and is omega times larger).
pub(crate) fn plan_channels(
    channel_names: &[String],
    channel_units: &[Unit],
    layout: Option<&SensorLayout>,
    options: &IdentifyOptions,
    warnings: &mut Vec<String>,
) -> Result<ChannelPlan> {
    let index_of = |name: &str| channel_names.iter().position(|n| n == name);
    let force_index = match &options.force {
        Some(name) => Some(index_of(name).ok_or_else(|| {
            Error::parameter(
                "force",
                format!(
                    "no channel `{name}`; channels are: {}",
                    channel_names.join(", ")
                ),
            )
        })?),
        None => None,
    };
    let outputs: Vec<usize> = (0..channel_names.len())
        .filter(|i| Some(*i) != force_index)
        .collect();
    if outputs.is_empty() {
        return Err(Error::parameter(
            "force",
            "the force channel is the only channel; need at least one response",
        ));
    }
    let names: Vec<String> = outputs.iter().map(|&i| channel_names[i].clone()).collect();
    let reference = match &options.reference {
        Some(r) => names.iter().position(|n| n == r).ok_or_else(|| {
            Error::parameter(
                "reference",
                format!(
                    "no response channel `{r}`; response channels are: {}",
                    names.join(", ")
                ),
            )
        })?,
        None => 0,
    };
    if let Some(layout) = layout {
        for s in &layout.sensors {
            if index_of(&s.channel).is_none() {
                warnings.push(format!(
                    "the sensor layout lists channel `{}`, which the recording does not have",
                    s.channel
                ));
            }
        }
        for n in &names {
            if layout.sensor_for(n).is_none() {
                warnings.push(format!("channel `{n}` has no sensor in the layout"));
            }
        }
    }
    check_quantities(&outputs, channel_names, channel_units)?;
    Ok(ChannelPlan {
        force_index,
        outputs,
        names,
        reference,
    })
}

/// Refuses response channels of different quantities (see [`plan_channels`]).
fn check_quantities(outputs: &[usize], names: &[String], units: &[Unit]) -> Result<()> {
    let mut seen: Vec<(String, Vec<String>)> = Vec::new();
    for &i in outputs {
        let u = match &units[i] {
            Unit::Unknown => "no unit".to_string(),
            other => other.symbol().to_string(),
        };
        match seen.iter_mut().find(|(s, _)| *s == u) {
            Some((_, chans)) => chans.push(names[i].clone()),
            None => seen.push((u, vec![names[i].clone()])),
        }
    }
    if seen.len() > 1 {
        let groups: Vec<String> = seen
            .iter()
            .map(|(u, c)| format!("{u}: {}", c.join(", ")))
            .collect();
        return Err(Error::parameter(
            "channel_units",
            format!(
                "the response channels measure different quantities or units ({}); identify \
                 does not mix them. Give every channel's unit (`channel_units = NAME=m/s2,NAME=m/s,...` or `unit` in the sensors file): velocities and \
                 displacements are then converted to acceleration",
                groups.join("; ")
            ),
        ));
    }
    Ok(())
}

/// The high-pass filter and decimation factor asked for, validated.
pub(crate) fn preprocess_design(
    pre: &PreprocessOptions,
    sample_rate_hz: f64,
) -> Result<(Option<SosFilter>, usize)> {
    let highpass = match pre.highpass_hz {
        Some(f) => Some(
            butterworth(4, FilterBand::HighPass { cutoff_hz: f }, sample_rate_hz)
                .map_err(|e| Error::parameter("preprocess.highpass_hz", e.to_string()))?,
        ),
        None => None,
    };
    let factor = pre.decimate.unwrap_or(1);
    if factor == 0 {
        return Err(Error::parameter(
            "preprocess.decimate",
            "the factor must be at least 1",
        ));
    }
    Ok((highpass, factor))
}

/// The scales the SVD, SSI and MPC divide by when the channels' RMS differ by more than
/// [`SCALE_DISPARITY`] (see [`super::checks`]).
pub(crate) fn disparity_scales(rms: &[f64]) -> (f64, Option<Vec<f64>>) {
    let (lo, hi) = rms
        .iter()
        .fold((f64::INFINITY, 0.0_f64), |(a, b), v| (a.min(*v), b.max(*v)));
    let ratio = if lo > 0.0 { hi / lo } else { f64::INFINITY };
    let scales = (lo > 0.0 && ratio > SCALE_DISPARITY).then(|| rms.to_vec());
    (if lo > 0.0 { ratio } else { 0.0 }, scales)
}

/// The parts [`assemble`] builds a result from.
pub(crate) struct ResultParts {
    pub(crate) source: PathBuf,
    pub(crate) recording_sample_rate_hz: f64,
    pub(crate) duration_s: f64,
    pub(crate) channels: Vec<String>,
    pub(crate) plan: ChannelPlan,
    pub(crate) signals: AnalysedSignals,
    pub(crate) input: InputReport,
    pub(crate) segment_rule: String,
    pub(crate) stage: SpectralStage,
    pub(crate) merged: Merged,
    pub(crate) ssi: Option<SsiResult>,
    pub(crate) warnings: Vec<String>,
    pub(crate) excitation: Excitation,
    pub(crate) options: IdentifyOptions,
    pub(crate) streaming: Option<StreamingReport>,
    pub(crate) hammer: Option<HammerAnalysis>,
}

/// The one place an [`IdentifyResult`] is built.
pub(crate) fn assemble(p: ResultParts) -> IdentifyResult {
    IdentifyResult {
        source: p.source,
        recording_sample_rate_hz: p.recording_sample_rate_hz,
        duration_s: p.duration_s,
        channels: p.channels,
        reference: p.plan.names[p.plan.reference].clone(),
        force: p.options.force.clone(),
        signals: p.signals,
        input: p.input,
        band_hz: p.stage.band,
        segment_rule: p.segment_rule,
        spectra: p.stage.spectra,
        singular_values: p.stage.sv,
        floor_log10: p.stage.floor_log10,
        modes: p.merged.modes,
        ssi: p.ssi,
        ssi_unmatched: p.merged.unmatched,
        fdd_candidates: p.merged.fdd_candidates,
        free_decay: p.merged.free_decay,
        hammer: p.hammer,
        warnings: p.warnings,
        excitation: p.excitation,
        options: p.options,
        streaming: p.streaming,
    }
}

/// Runs the per-peak stage and SSI-cov side by side and merges them. `ssi` runs on a second
/// thread (it needs only the band, the peaks and the signals), about halving the wall time
/// of a whole `identify` on a two-core machine.
/// `rerun` runs SSI-cov again with other block rows, for the second look of
/// [`super::partners::second_look`]; `None` where it cannot (the streamed record's Hankel
/// estimate holds only the first run's lags). `whole_record`: `input.chans` is the whole
/// analysed record, so the free-decay refinement can run ([`super::free_decay`]; not on a
/// streamed record's buffer).
pub(crate) fn modal_and_ssi<F, R>(
    input: &ModalStageInput<'_>,
    ssi: Option<F>,
    rerun: Option<R>,
    whole_record: bool,
    warnings: &mut Vec<String>,
) -> Result<(Merged, Option<SsiResult>)>
where
    F: FnOnce() -> Result<SsiResult> + Send,
    R: FnOnce(usize) -> Result<SsiResult>,
{
    let (fdd, ssi_result) = std::thread::scope(|scope| {
        let handle = ssi.map(|run| scope.spawn(run));
        let fdd = fdd_modes(input, warnings);
        let ssi_result = handle.map(|h| h.join().unwrap_or_else(|e| std::panic::resume_unwind(e)));
        (fdd, ssi_result)
    });
    let fdd = fdd?;
    let ssi = match ssi_result {
        Some(Ok(r)) => Some(r),
        Some(Err(e)) => {
            warnings.push(format!("SSI-cov did not run: {e}"));
            None
        }
        None => None,
    };
    let mut merged = merge(fdd, ssi.as_ref(), input, warnings)?;
    if let (Some(rerun), Some(first)) = (rerun, ssi.as_ref()) {
        second_look(&mut merged, first, rerun, input, warnings)?;
    }
    flag_unresolved_partners(&mut merged.modes, warnings);
    if let (true, Some(options), None) = (
        whole_record,
        input.options.free_decay.as_ref(),
        input.hammer,
    ) {
        merged.free_decay = refine_with_free_decays(&mut merged.modes, input, options, warnings);
    }
    Ok((merged, ssi))
}

/// What [`spectral_stage_with_rule`] works on besides the options.
struct SpectralInput<'a> {
    /// The analysed channels, the force first if there is one.
    all: &'a [&'a [f64]],
    has_force: bool,
    /// Samples per analysed channel.
    samples: usize,
    sample_rate_hz: f64,
    scales: Option<Vec<f64>>,
    source: &'a std::path::Path,
}

/// Steps 2-3 on the Welch matrix of the responses (force first, if any) with the default
/// segment chosen in two passes (module docs of [`super::spectral`]); returns the stage with
/// the rule applied. When the second pass keeps the first pass's segment, the first pass's
/// stage is the result (the same inputs give the same stage): computed once, not twice.
fn spectral_stage_with_rule(
    input: SpectralInput<'_>,
    options: &IdentifyOptions,
    warnings: &mut Vec<String>,
) -> Result<(SpectralStage, String)> {
    let SpectralInput {
        all,
        has_force,
        samples: n,
        sample_rate_hz: fs,
        scales,
        source,
    } = input;
    let given = lowest_of_interest(options);
    let first = welch_options_for(options, fs, n, given, source)?;
    let mut full = welch_csd(all, fs, &first)?;
    let mut lowest = given;
    if options.welch.segment_s.is_none() && given.is_none() {
        // A first pass with 16 s segments finds the lowest peak.
        let mut first_warnings = Vec::new();
        let stage = spectral_stage(
            full.clone(),
            has_force,
            n,
            scales.clone(),
            options,
            &mut first_warnings,
        )?;
        lowest = stage.peaks.first().map(|p| p.frequency_hz);
        let second: WelchOptions = welch_options_for(options, fs, n, lowest, source)?;
        if second.segment_len == first.segment_len {
            let rule = segment_rule_text(options, &full.options, fs, lowest);
            warnings.extend(first_warnings);
            return Ok((stage, rule));
        }
        full = welch_csd(all, fs, &second)?;
    }
    let rule = segment_rule_text(options, &full.options, fs, lowest);
    let stage = spectral_stage(full, has_force, n, scales, options, warnings)?;
    Ok((stage, rule))
}

/// The analysed channels and the force of step 1, with the input checks made on the raw
/// records (outliers, offsets and drift need them before detrending).
struct Preprocessed {
    samples: Vec<Vec<f64>>,
    force_samples: Option<Vec<f64>>,
    sample_rate_hz: f64,
    input: InputReport,
}

/// Step 1: the raw checks, then each analysed channel and the force detrended, high-passed
/// and decimated as `pre` says.
fn preprocess_channels(
    raw: &[&[f64]],
    names: &[String],
    plan: &ChannelPlan,
    fs0: f64,
    pre: &PreprocessOptions,
) -> Result<Preprocessed> {
    let mut input = InputReport::default();
    for &i in &plan.outputs {
        let (name, x) = (&names[i], raw[i]);
        input.outliers.extend(find_outlier(name, x, fs0));
        input.offsets.extend(find_offset_drift(name, x, fs0));
    }
    let (highpass, factor) = preprocess_design(pre, fs0)?;
    let prepare = |x: &[f64]| -> Result<Vec<f64>> {
        let mut y = x.to_vec();
        pre.detrend.apply(&mut y);
        if let Some(h) = &highpass {
            y = h.filtfilt(&y);
        }
        decimate(&y, factor, fs0)
            .map_err(|e| Error::parameter("preprocess.decimate", e.to_string()))
    };
    let samples: Vec<Vec<f64>> = plan
        .outputs
        .iter()
        .map(|&i| prepare(raw[i]))
        .collect::<Result<_>>()?;
    let force_samples = plan.force_index.map(|i| prepare(raw[i])).transpose()?;
    Ok(Preprocessed {
        samples,
        force_samples,
        sample_rate_hz: fs0 / factor as f64,
        input,
    })
}

/// A recording's channels as `identify` reads them.
struct CheckedChannels<'a> {
    names: Vec<String>,
    samples: Vec<&'a [f64]>,
    units: Vec<Unit>,
}

/// The recording's channel names, samples and units, after the checks of its sample rate
/// and values.
fn checked_channels(recording: &Recording) -> Result<CheckedChannels<'_>> {
    let source = &recording.source;
    if recording.channels.is_empty() || recording.is_empty() {
        return Err(Error::input(
            crate::error::Location::file(source),
            "the recording has no samples",
        ));
    }
    let fs0 = recording.sample_rate_hz;
    check_sample_rate(fs0, source)?;
    let all_names = recording.channel_names();
    let raw: Vec<&[f64]> = recording
        .channels
        .iter()
        .map(|c| c.samples.as_slice())
        .collect();
    check_values(&all_names, &raw, fs0, source)?;
    let all_units: Vec<Unit> = recording.channels.iter().map(|c| c.unit.clone()).collect();
    Ok(CheckedChannels {
        names: all_names,
        samples: raw,
        units: all_units,
    })
}

/// Runs the whole identification on a recording held in memory (see
/// [`super::streaming::identify_stream`] for records too large for that).
pub fn identify(
    recording: &Recording,
    layout: Option<&SensorLayout>,
    options: &IdentifyOptions,
) -> Result<IdentifyResult> {
    let mut warnings = recording.warnings.clone();
    let source = &recording.source;
    let fs0 = recording.sample_rate_hz;
    let CheckedChannels {
        names: all_names,
        samples: raw,
        units: all_units,
    } = checked_channels(recording)?;
    let plan = plan_channels(&all_names, &all_units, layout, options, &mut warnings)?;

    // 1. Preprocessing (after the raw checks, which need the offsets).
    let pre = &options.preprocess;
    let Preprocessed {
        samples,
        force_samples,
        sample_rate_hz: fs,
        mut input,
    } = preprocess_channels(&raw, &all_names, &plan, fs0, pre)?;
    let n = samples[0].len();
    let chans: Vec<&[f64]> = samples.iter().map(|c| c.as_slice()).collect();
    input.channel_rms = channel_rms(&chans);
    let scales = input.set_scale_disparity();

    // 2.-3. Welch, FDD, peaks.
    let mut all = chans.clone();
    if let Some(f) = &force_samples {
        all.insert(0, f.as_slice());
    }
    let (stage, segment_rule) = spectral_stage_with_rule(
        SpectralInput {
            all: &all,
            has_force: force_samples.is_some(),
            samples: n,
            sample_rate_hz: fs,
            scales,
            source,
        },
        options,
        &mut warnings,
    )?;
    input.duplicate_channels = spectral_duplicates(&plan.names, &stage.spectra);
    warnings.extend(super::checks::warnings(
        &input,
        pre.detrend == crate::signal::Detrend::Linear || pre.highpass_hz.is_some(),
    ));
    let excitation = options.excitation.resolve(is_free_decay(&chans));
    let hammer = force_samples
        .as_deref()
        .map(|force| {
            let input = HammerInput {
                force,
                responses: &chans,
                names: &plan.names,
                unit: &all_units[plan.outputs[0]],
                fs,
                band: stage.band,
            };
            hammer_analysis(&input, options, &mut warnings)
        })
        .transpose()?;

    // 4.-6. Per mode and SSI-cov side by side, then one estimate per mode.
    let modal_input = ModalStageInput {
        stage: &stage,
        chans: &chans,
        fs,
        excitation,
        names: &plan.names,
        reference: plan.reference,
        layout,
        options,
        hammer: hammer.as_ref(),
    };
    let plan_of_ssi = options.ssi.as_ref().map(|ssi_options| {
        let plan: SsiPlan = ssi_plan(fs, stage.band, &stage.peaks, chans.len(), ssi_options);
        (plan, ssi_options)
    });
    let ssi_run = plan_of_ssi.as_ref().map(|(plan, ssi_options)| {
        let chans = &chans;
        move || run_ssi(chans, fs, plan, ssi_options)
    });
    let rerun = plan_of_ssi.as_ref().map(|(plan, ssi_options)| {
        let chans = &chans;
        move |block_rows: usize| {
            let longer = SsiPlan {
                block_rows,
                ..plan.clone()
            };
            run_ssi(chans, fs, &longer, ssi_options)
        }
    });
    let (merged, ssi) = modal_and_ssi(&modal_input, ssi_run, rerun, true, &mut warnings)?;

    Ok(assemble(ResultParts {
        source: source.clone(),
        recording_sample_rate_hz: fs0,
        duration_s: recording.duration_s(),
        channels: all_names,
        signals: AnalysedSignals {
            sample_rate_hz: fs,
            start_time_s: recording.start_time_s,
            units: plan.outputs.iter().map(|&i| all_units[i].clone()).collect(),
            names: plan.names.clone(),
            samples,
            force: force_samples,
        },
        plan,
        input,
        segment_rule,
        stage,
        merged,
        ssi,
        warnings,
        excitation,
        options: options.clone(),
        streaming: None,
        hammer,
    }))
}
