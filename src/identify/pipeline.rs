//! The whole identification, from a [`Recording`] and options to an [`IdentifyResult`].
//!
//! Steps (each documented in its own module):
//!
//! 1. Preprocess every channel: detrend (mean or line), optional zero-phase high-pass,
//!    optional anti-aliased decimation.
//! 2. Welch spectral matrix of the response channels (plus the force channel, if any, for
//!    H1 / H2 / coherence).
//! 3. FDD: singular values line by line; peaks picked by the documented rule inside the band,
//!    guided by `--modes` or `--freqs`.
//! 4. Enhanced FDD per peak: damping and refined frequency; half power as fallback.
//! 5. Phase-based mode shapes relative to the reference channel (the paper's method), MPC,
//!    MAC against the FDD singular vector; nodal diameters with a sensor layout.
//! 6. SSI-cov on the same signals decimated to about five times the highest pick (a small
//!    Toeplitz matrix, same poles), stabilisation diagram and clusters; each FDD mode is
//!    paired with the nearest SSI cluster and disagreement beyond the tolerances is flagged.

use std::path::{Path, PathBuf};

use realfft::num_complex::Complex64;
use serde::Serialize;

use crate::error::{Error, Result};
use crate::ingest::sensors::SensorLayout;
use crate::ingest::{Recording, Unit};
use crate::signal::{
    CorrelationEstimator, Detrend, FilterBand, FrfEstimate, SosFilter, SpectralMatrix,
    WelchOptions, Window, butterworth, correlation_functions, decimate, decimate_many,
    frf_estimates, welch_csd,
};

use super::efdd::{DampingEstimate, DampingMethod, EfddOptions, efdd_damping};
use super::fdd::{SingularValueSpectrum, singular_value_spectrum};
use super::mac::mac;
use super::nodal::{NodalClassification, NodalOptions, classify_nodal_diameter};
use super::peaks::{ModeGuide, Peak, PeakRule, pick_peaks};
use super::phase_shapes::{PhaseRelation, PhaseShape, phase_shape, shape_band};
use super::ssi_cov::{SsiMode, SsiOptions, SsiResult, ssi_cov};

/// Modal phase collinearity below which a shape is flagged `complex_shape` (not a standing
/// mode). Measured standing modes of the shipped examples have MPC >= 0.98; the gondola swing
/// in the synthetic record has 0.01.
pub const COMPLEX_SHAPE_MPC: f64 = 0.5;

/// Below this MPC of the band-passed shape, and at or above it for the FDD singular vector, a
/// mode that the band-passed shape cannot classify is classified by the FDD vector.
pub const FDD_FALLBACK_PHASE_MPC: f64 = 0.9;
/// Preprocessing applied to every channel before analysis.
#[derive(Debug, Clone, PartialEq, Default, Serialize)]
pub struct PreprocessOptions {
    /// Mean or linear detrend.
    pub detrend: Detrend,
    /// Zero-phase order-4 Butterworth high-pass at this frequency in Hz.
    pub highpass_hz: Option<f64>,
    /// Anti-aliased decimation factor.
    pub decimate: Option<usize>,
}

/// Welch settings in physical units.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct WelchSettings {
    /// Segment length in s; `None` uses [`WelchOptions::default_segment_len`].
    pub segment_s: Option<f64>,
    /// Overlap fraction of consecutive segments.
    pub overlap: f64,
    /// Data window.
    pub window: Window,
}

impl Default for WelchSettings {
    fn default() -> Self {
        Self {
            segment_s: None,
            overlap: 0.5,
            window: Window::Hann,
        }
    }
}

/// What kind of test the record is; it decides how damping is estimated.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Excitation {
    /// Decide from the record (see [`is_free_decay`]).
    #[default]
    Auto,
    /// A free decay after an impulse (a jump, a hammer hit): eFDD uses the whole-record
    /// spectrum, SSI the biased correlation estimate.
    Impulse,
    /// Stationary random response: eFDD uses the Welch spectrum with its lag window divided
    /// out, SSI the unbiased correlation estimate.
    Ambient,
}

impl std::str::FromStr for Excitation {
    type Err = String;

    fn from_str(s: &str) -> std::result::Result<Self, Self::Err> {
        match s.to_ascii_lowercase().as_str() {
            "auto" => Ok(Self::Auto),
            "impulse" | "impact" | "free-decay" => Ok(Self::Impulse),
            "ambient" | "random" => Ok(Self::Ambient),
            other => Err(format!(
                "unknown excitation `{other}`; expected auto, impulse or ambient"
            )),
        }
    }
}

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

/// When FDD and SSI count as disagreeing.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Agreement {
    /// Largest relative frequency difference.
    pub frequency_rel: f64,
    /// Largest relative damping difference.
    pub damping_rel: f64,
    /// Largest relative frequency distance for pairing an SSI cluster with an FDD mode.
    pub pairing_rel: f64,
}

impl Default for Agreement {
    fn default() -> Self {
        Self {
            frequency_rel: 0.01,
            damping_rel: 0.5,
            pairing_rel: 0.05,
        }
    }
}

/// Everything that controls an identification.
#[derive(Debug, Clone, PartialEq, Default, Serialize)]
pub struct IdentifyOptions {
    /// Reference channel for shapes (default: the first response channel).
    pub reference: Option<String>,
    /// Measured force channel, if any.
    pub force: Option<String>,
    /// Impulse or ambient test.
    pub excitation: Excitation,
    /// Preprocessing.
    pub preprocess: PreprocessOptions,
    /// Frequency band of interest in Hz; default from 2 lines above DC to 0.8 x Nyquist.
    pub band_hz: Option<(f64, f64)>,
    /// Welch settings.
    pub welch: WelchSettings,
    /// Peak picking guidance.
    pub guide: ModeGuide,
    /// Peak picking thresholds.
    pub peak_rule: PeakRule,
    /// Enhanced FDD options.
    pub efdd: EfddOptions,
    /// SSI-cov options; `None` skips SSI.
    pub ssi: Option<SsiOptions>,
    /// Nodal-diameter options.
    pub nodal: NodalOptions,
    /// FDD / SSI agreement tolerances.
    pub agreement: Agreement,
}

impl IdentifyOptions {
    /// Default options with SSI enabled.
    pub fn new() -> Self {
        Self {
            ssi: Some(SsiOptions::default()),
            ..Self::default()
        }
    }
}

/// One channel's component of a mode shape, relative to the reference channel.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ShapeComponent {
    /// Channel name.
    pub channel: String,
    /// Amplitude relative to the reference (reference = 1).
    pub amplitude: f64,
    /// Phase relative to the reference in degrees, `(-180, 180]`.
    pub phase_deg: f64,
    /// In phase / anti-phase.
    pub relation: PhaseRelation,
}

/// SSI's view of an FDD mode.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SsiComparison {
    /// SSI frequency in Hz.
    pub frequency_hz: f64,
    /// SSI damping ratio.
    pub damping_ratio: f64,
    /// Spread of the cluster's frequencies in Hz.
    pub frequency_std_hz: f64,
    /// Spread of the cluster's damping ratios.
    pub damping_std: f64,
    /// Stable poles in the cluster.
    pub poles: usize,
    /// MAC of the SSI shape with the phase-based shape.
    pub mac: f64,
    /// `(f_ssi - f_fdd) / f_fdd`.
    pub frequency_difference_rel: f64,
    /// `(zeta_ssi - zeta_fdd) / zeta_fdd`, if FDD has a damping.
    pub damping_difference_rel: Option<f64>,
    /// Whether both differences are within the tolerances.
    pub agrees: bool,
}

/// FRF values of one response at a mode (with a measured force).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FrfAtMode {
    /// Response channel.
    pub channel: String,
    /// |H1| at the peak line (response unit per force unit).
    pub h1_magnitude: f64,
    /// Phase of H1 in degrees.
    pub h1_phase_deg: f64,
    /// |H2| at the peak line.
    pub h2_magnitude: f64,
    /// Coherence at the peak line.
    pub coherence: f64,
}

/// One identified mode.
#[derive(Debug, Clone, PartialEq)]
pub struct IdentifiedMode {
    /// Natural frequency in Hz (eFDD, or the refined peak).
    pub frequency_hz: f64,
    /// Damping ratio (eFDD or half power), if estimated.
    pub damping_ratio: Option<f64>,
    /// The FDD peak.
    pub peak: Peak,
    /// The damping estimate.
    pub damping: DampingEstimate,
    /// Phase-based shape (band-pass, relative to the reference).
    pub phase: PhaseShape,
    /// `phase.shape` as amplitude / phase per channel.
    pub shape: Vec<ShapeComponent>,
    /// FDD first singular vector at the peak, scaled so the reference component is 1.
    pub fdd_shape: Vec<Complex64>,
    /// MAC between the FDD vector and the phase-based shape.
    pub mac_fdd_phase: f64,
    /// Nodal diameter, with a sensor layout.
    pub nodal: Option<NodalClassification>,
    /// SSI's estimate of the same mode.
    pub ssi: Option<SsiComparison>,
    /// FRF values with a measured force.
    pub frf: Vec<FrfAtMode>,
    /// Remarks specific to this mode (`ssi_frequency_disagrees`, `half_power_damping`, ...).
    pub flags: Vec<String>,
}

/// The analysed (preprocessed) signals.
#[derive(Debug, Clone, PartialEq)]
pub struct AnalysedSignals {
    /// Sample rate after decimation, Hz.
    pub sample_rate_hz: f64,
    /// Time of the first sample, s.
    pub start_time_s: f64,
    /// Response channel names.
    pub names: Vec<String>,
    /// Their units.
    pub units: Vec<Unit>,
    /// Response samples.
    pub samples: Vec<Vec<f64>>,
    /// The force channel, if any.
    pub force: Option<Vec<f64>>,
}

/// Everything an identification produced.
#[derive(Debug, Clone)]
pub struct IdentifyResult {
    /// The input file.
    pub source: PathBuf,
    /// Sample rate of the recording, Hz.
    pub recording_sample_rate_hz: f64,
    /// Duration of the recording, s.
    pub duration_s: f64,
    /// All channel names of the recording.
    pub channels: Vec<String>,
    /// The reference channel.
    pub reference: String,
    /// The force channel, if any.
    pub force: Option<String>,
    /// Preprocessed response (and force) signals.
    pub signals: AnalysedSignals,
    /// Band of interest in Hz.
    pub band_hz: (f64, f64),
    /// Welch spectral matrix of the responses.
    pub spectra: SpectralMatrix,
    /// FDD singular values.
    pub singular_values: SingularValueSpectrum,
    /// Running-median floor of `log10 s1` used by the peak rule.
    pub floor_log10: Vec<f64>,
    /// Identified modes, sorted by frequency.
    pub modes: Vec<IdentifiedMode>,
    /// SSI-cov result, if run.
    pub ssi: Option<SsiResult>,
    /// SSI modes that no FDD mode claimed.
    pub ssi_unmatched: Vec<SsiMode>,
    /// H1 / H2 / coherence with a measured force.
    pub frf: Option<FrfEstimate>,
    /// Warnings from ingest and from the analysis.
    pub warnings: Vec<String>,
    /// The excitation the analysis assumed (never `Auto`).
    pub excitation: Excitation,
    /// The options used.
    pub options: IdentifyOptions,
    /// How a streamed record was analysed (`None`: the record was held in memory).
    pub streaming: Option<super::streaming::StreamingReport>,
}

/// Which channels are responses, which is the force and which the reference.
#[derive(Debug, Clone)]
pub(crate) struct ChannelPlan {
    pub(crate) force_index: Option<usize>,
    pub(crate) outputs: Vec<usize>,
    pub(crate) names: Vec<String>,
    pub(crate) reference: usize,
}

/// Checks `--force`, `--reference` and the layout against the channels of the record.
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
                "--force",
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
            "--force",
            "the force channel is the only channel; need at least one response",
        ));
    }
    let names: Vec<String> = outputs.iter().map(|&i| channel_names[i].clone()).collect();
    let reference = match &options.reference {
        Some(r) => names.iter().position(|n| n == r).ok_or_else(|| {
            Error::parameter(
                "--reference",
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

    let mut units: Vec<String> = outputs
        .iter()
        .map(|&i| channel_units[i].symbol().to_string())
        .collect();
    units.sort();
    units.dedup();
    if units.len() > 1 {
        warnings.push(format!(
            "response channels have different units ({}): relative amplitudes and phases mix \
             quantities (an acceleration leads a velocity by 90 deg and is omega times larger)",
            units.join(", ")
        ));
    }

    Ok(ChannelPlan {
        force_index,
        outputs,
        names,
        reference,
    })
}

/// The high-pass filter and decimation factor asked for, validated.
pub(crate) fn preprocess_design(
    pre: &PreprocessOptions,
    sample_rate_hz: f64,
) -> Result<(Option<SosFilter>, usize)> {
    let highpass = match pre.highpass_hz {
        Some(f) => Some(
            butterworth(4, FilterBand::HighPass { cutoff_hz: f }, sample_rate_hz)
                .map_err(|e| Error::parameter("--highpass-hz", e.to_string()))?,
        ),
        None => None,
    };
    let factor = pre.decimate.unwrap_or(1);
    if factor == 0 {
        return Err(Error::parameter(
            "--decimate",
            "the factor must be at least 1",
        ));
    }
    Ok((highpass, factor))
}

/// Welch options for `n` analysed samples at `fs` Hz (segment length from `--segment-s`
/// or the default).
pub(crate) fn welch_options_for(
    options: &IdentifyOptions,
    fs: f64,
    n: usize,
    source: &Path,
) -> Result<WelchOptions> {
    let segment_len = match options.welch.segment_s {
        Some(s) => {
            let len = (s * fs).round();
            if !(s.is_finite() && len >= 8.0) {
                return Err(Error::parameter(
                    "--segment-s",
                    format!("must give at least 8 samples at {fs} Hz, got {s} s"),
                ));
            }
            if len as usize > n {
                return Err(Error::parameter(
                    "--segment-s",
                    format!(
                        "{s} s is longer than the analysed record ({:.3} s)",
                        n as f64 / fs
                    ),
                ));
            }
            len as usize
        }
        None => WelchOptions::default_segment_len(n, fs),
    };
    if segment_len < 8 || segment_len > n {
        return Err(Error::input(
            crate::error::Location::file(source),
            format!("the record ({n} samples after preprocessing) is too short for spectra"),
        ));
    }
    let welch = WelchOptions {
        segment_len,
        overlap: options.welch.overlap,
        window: options.welch.window,
        remove_segment_mean: true,
    };
    if !(0.0..=0.95).contains(&welch.overlap) {
        return Err(Error::parameter(
            "--overlap",
            format!(
                "must be a fraction between 0 and 0.95, got {}",
                welch.overlap
            ),
        ));
    }
    Ok(welch)
}

/// Steps 2-3 from the Welch matrix: FRFs, band, FDD singular values and peaks.
pub(crate) struct SpectralStage {
    pub(crate) spectra: SpectralMatrix,
    pub(crate) frf: Option<FrfEstimate>,
    pub(crate) band: (f64, f64),
    pub(crate) lo_line: usize,
    pub(crate) hi_line: usize,
    pub(crate) sv: SingularValueSpectrum,
    pub(crate) floor_log10: Vec<f64>,
    pub(crate) peaks: Vec<Peak>,
}

/// FRFs (with a force, channel 0 of `full`), band, FDD and peak picking on the Welch matrix
/// of `n` samples at `fs` Hz.
pub(crate) fn spectral_stage(
    full: SpectralMatrix,
    has_force: bool,
    fs: f64,
    n: usize,
    options: &IdentifyOptions,
    warnings: &mut Vec<String>,
) -> Result<SpectralStage> {
    let (spectra, frf) = if has_force {
        let responses: Vec<usize> = (1..full.channels).collect();
        let frf = frf_estimates(&full, 0, &responses)?;
        (submatrix(&full, &responses), Some(frf))
    } else {
        (full, None)
    };
    let df = spectra.resolution_hz();

    let nyquist = fs / 2.0;
    let band = match options.band_hz {
        Some((lo, hi)) => {
            if !(lo.is_finite() && hi.is_finite() && lo >= 0.0 && hi > lo) {
                return Err(Error::parameter(
                    "--band",
                    format!("expected LO:HI in Hz with 0 <= LO < HI, got {lo}:{hi}"),
                ));
            }
            if lo >= nyquist {
                return Err(Error::parameter(
                    "--band",
                    format!(
                        "the band {lo}:{hi} Hz lies above the Nyquist frequency {nyquist} Hz \
                         of the analysed signals"
                    ),
                ));
            }
            if hi > nyquist {
                warnings.push(format!(
                    "the band's upper edge {hi} Hz is above the Nyquist frequency; using {nyquist} Hz"
                ));
            }
            (lo, hi.min(nyquist))
        }
        None => (2.0 * df, 0.8 * nyquist),
    };
    let lo_line = ((band.0 / df).ceil() as usize).max(1);
    let hi_line = ((band.1 / df).floor() as usize).min(spectra.lines() - 2);
    if hi_line < lo_line + 4 {
        return Err(Error::parameter(
            "--band",
            format!(
                "the band {}:{} Hz holds fewer than 5 spectral lines of {df:.4} Hz; widen it or \
                 use longer segments (--segment-s)",
                band.0, band.1
            ),
        ));
    }
    let sv = singular_value_spectrum(&spectra);
    let picking = pick_peaks(&sv, lo_line, hi_line, &options.guide, &options.peak_rule);
    warnings.extend(picking.warnings.iter().cloned());
    let peaks = picking.peaks.clone();
    if peaks.is_empty() {
        warnings.push(format!(
            "no spectral peak in {:.3}-{:.3} Hz passes the peak rule",
            band.0, band.1
        ));
    }
    for w in peaks.windows(2) {
        if w[1].line - w[0].line < 3 {
            warnings.push(format!(
                "peaks at {:.3} and {:.3} Hz are less than 3 lines apart: use longer segments \
                 (--segment-s) to resolve them",
                w[0].frequency_hz, w[1].frequency_hz
            ));
        }
    }
    let duration = n as f64 / fs;
    if let Some(p) = peaks.first()
        && duration * p.frequency_hz < 20.0
    {
        warnings.push(format!(
            "the record holds only {:.1} periods of the lowest mode ({:.3} Hz); estimates \
             will be uncertain",
            duration * p.frequency_hz,
            p.frequency_hz
        ));
    }

    Ok(SpectralStage {
        spectra,
        frf,
        band,
        lo_line,
        hi_line,
        sv,
        floor_log10: picking.floor_log10,
        peaks,
    })
}

/// Steps 4-5 per picked peak: damping (eFDD), frequency, phase-based shape, nodal diameter.
/// `chans` are the analysed responses (the whole record, or the streaming buffer).
#[allow(clippy::too_many_arguments)]
pub(crate) fn modal_stage(
    stage: &SpectralStage,
    chans: &[&[f64]],
    fs: f64,
    excitation: Excitation,
    names: &[String],
    reference: usize,
    layout: Option<&SensorLayout>,
    options: &IdentifyOptions,
    warnings: &mut Vec<String>,
) -> Result<Vec<IdentifiedMode>> {
    let SpectralStage {
        sv,
        peaks,
        frf,
        lo_line,
        hi_line,
        spectra,
        ..
    } = stage;
    let (lo_line, hi_line) = (*lo_line, *hi_line);
    let df = spectra.resolution_hz();
    let segment_len = spectra.options.segment_len;
    let welch = &spectra.options;
    // For a free decay the damping comes from the whole-record spectrum (see efdd).
    let decay_spectrum =
        (excitation == Excitation::Impulse).then(|| super::fdd::rank_one_spectrum(chans, fs));
    let s1 = sv.singular_value(0);
    let valley = |a: usize, b: usize| -> usize {
        (a..=b)
            .min_by(|&x, &y| s1[x].total_cmp(&s1[y]))
            .unwrap_or(a)
    };
    let mut modes = Vec::with_capacity(peaks.len());
    for (idx, peak) in peaks.iter().enumerate() {
        let lo = if idx > 0 {
            valley(peaks[idx - 1].line, peak.line)
        } else {
            lo_line
        };
        let hi = if idx + 1 < peaks.len() {
            valley(peak.line, peaks[idx + 1].line)
        } else {
            hi_line
        };
        // For a free decay the fine whole-record spectrum also locates the peak better than
        // the Welch lines: its spacing is fs / (2 n) or less.
        let mut fine_peak_hz = None;
        let damping = match &decay_spectrum {
            Some((fine, nfft)) => {
                // Map the peak and its limits onto the fine grid of the whole record.
                let fine_df = fine.frequencies_hz[1];
                let to_fine = |f: f64| ((f / fine_df).round() as usize).min(fine.lines() - 2);
                let (flo, fhi) = (to_fine(lo as f64 * df), to_fine(hi as f64 * df));
                let centre = to_fine(peak.frequency_hz);
                let fs1 = fine.singular_value(0);
                let reach = ((df / fine_df).ceil() as usize).max(1);
                let fine_line = (centre.saturating_sub(reach).max(flo)..=(centre + reach).min(fhi))
                    .max_by(|&a, &b| fs1[a].total_cmp(&fs1[b]))
                    .unwrap_or(centre);
                fine_peak_hz = Some(refine_peak(&fs1, fine_line, fine_df));
                efdd_damping(
                    fine,
                    fine_line,
                    peak.frequency_hz,
                    (flo, fhi),
                    *nfft,
                    None,
                    &options.efdd,
                )
            }
            None => efdd_damping(
                sv,
                peak.line,
                peak.frequency_hz,
                (lo, hi),
                segment_len,
                Some(welch.window),
                &options.efdd,
            ),
        };
        let mut flags = Vec::new();
        // Frequency. Ambient: the eFDD zero-crossing frequency, not limited by the Welch line
        // spacing (the lag window scales the correlation function but moves no crossing).
        // Free decay: the median of three estimates that fail in different ways: the peak
        // of the whole-record spectrum (shifted by the force spectrum's slope and, with
        // several hits, by their interference fringes), and the eFDD crossings of the
        // whole-record and of the Welch bell (pulled by a close neighbour's tail inside a
        // bell truncated at the valley). On the shipped examples the median is within
        // 0.3 % of the truth where the worst single estimate is 0.6 % off.
        let mut frequency = peak.frequency_hz;
        if let Some(f) = fine_peak_hz {
            let welch_bell = efdd_damping(
                sv,
                peak.line,
                peak.frequency_hz,
                (lo, hi),
                segment_len,
                Some(welch.window),
                &options.efdd,
            );
            let mut estimates = vec![f];
            for e in [&damping, &welch_bell] {
                if e.method == DampingMethod::Efdd && (e.frequency_hz - f).abs() <= 2.0 * df {
                    estimates.push(e.frequency_hz);
                }
            }
            estimates.sort_by(f64::total_cmp);
            frequency = if estimates.len() == 2 {
                0.5 * (estimates[0] + estimates[1])
            } else {
                estimates[estimates.len() / 2]
            };
        } else if damping.method == DampingMethod::Efdd {
            if (damping.frequency_hz - peak.frequency_hz).abs() <= 2.0 * df {
                frequency = damping.frequency_hz;
            } else {
                flags.push("efdd_frequency_off_peak".to_string());
            }
        }
        if damping.method == DampingMethod::HalfPower {
            flags.push("half_power_damping".to_string());
        }
        if !peak.passes_rule {
            flags.push("weak_peak".to_string());
        }
        let others: Vec<f64> = peaks
            .iter()
            .filter(|p| p.line != peak.line)
            .map(|p| p.frequency_hz)
            .collect();
        let shape_band_hz = shape_band(frequency, damping.damping_ratio, &others, df);
        let phase = phase_shape(chans, fs, reference, shape_band_hz, frequency)?;
        let max_amp = phase.shape.iter().map(|z| z.norm()).fold(0.0, f64::max);
        if max_amp > 5.0 {
            flags.push("reference_near_node".to_string());
            warnings.push(format!(
                "mode at {frequency:.3} Hz: the reference channel `{}` moves {:.0} times less \
                 than the largest channel; relative amplitudes are uncertain (choose another \
                 --reference)",
                names[reference], max_amp
            ));
        }
        // A standing (normal) mode has every channel in or against phase (MPC near 1); a
        // shape far from that is a travelling pattern (on the Enterprise the gondolas' swing,
        // which passes around the wheel with the spin phase) or two modes in one band.
        if names.len() > 1 && phase.mpc < COMPLEX_SHAPE_MPC {
            flags.push("complex_shape".to_string());
            warnings.push(format!(
                "mode at {frequency:.3} Hz: MPC {:.2}, the channels are neither in phase nor in \
                 anti-phase (a travelling pattern such as the gondolas' swing, or close modes); \
                 not a standing mode shape",
                phase.mpc
            ));
        }
        let shape: Vec<ShapeComponent> = names
            .iter()
            .zip(&phase.shape)
            .map(|(c, z)| {
                let phase_deg = if z.norm() > 0.0 {
                    z.arg().to_degrees()
                } else {
                    0.0
                };
                ShapeComponent {
                    channel: c.clone(),
                    amplitude: z.norm(),
                    phase_deg,
                    relation: PhaseRelation::from_phase_deg(phase_deg),
                }
            })
            .collect();
        let u = sv.first_vector(peak.line);
        let fdd_shape: Vec<Complex64> = if u[reference].norm() > 1e-9 {
            u.iter().map(|z| z / u[reference]).collect()
        } else {
            u.to_vec()
        };
        let mac_fdd_phase = mac(&fdd_shape, &phase.shape);
        let mut nodal =
            layout.and_then(|l| classify_nodal_diameter(names, &phase.shape, l, &options.nodal));
        // The band-passed shape of a weakly excited mode next to a strong one carries the
        // neighbour's resonance tail (see `phase_shapes`); the FDD singular vector at the peak
        // separates the two by orthogonality. When the phase-based shape fits no nodal
        // diameter because it is not real (MPC low) while the FDD vector is, classify that.
        let fdd_mpc = super::mac::mpc(&fdd_shape);
        if let (Some(l), Some(n)) = (layout, &nodal)
            && n.nodal_diameter.is_none()
            && phase.mpc < FDD_FALLBACK_PHASE_MPC
            && fdd_mpc >= FDD_FALLBACK_PHASE_MPC
            && let Some(mut from_fdd) =
                classify_nodal_diameter(names, &fdd_shape, l, &options.nodal)
            && from_fdd.nodal_diameter.is_some()
        {
            from_fdd.note = Some(format!(
                "from the FDD singular vector (MPC {fdd_mpc:.2}): the band-passed shape (MPC \
                 {:.2}) fits no nodal diameter, it is mixed with a neighbouring mode{}",
                phase.mpc,
                from_fdd
                    .note
                    .as_ref()
                    .map_or(String::new(), |n| format!("; {n}"))
            ));
            flags.push("nodal_from_fdd_shape".to_string());
            nodal = Some(from_fdd);
        }
        let frf_at = frf
            .as_ref()
            .map(|f| {
                names
                    .iter()
                    .enumerate()
                    .map(|(r, c)| FrfAtMode {
                        channel: c.clone(),
                        h1_magnitude: f.h1[r][peak.line].norm(),
                        h1_phase_deg: f.h1[r][peak.line].arg().to_degrees(),
                        h2_magnitude: f.h2[r][peak.line].norm(),
                        coherence: f.coherence[r][peak.line],
                    })
                    .collect()
            })
            .unwrap_or_default();
        modes.push(IdentifiedMode {
            frequency_hz: frequency,
            damping_ratio: damping.damping_ratio,
            peak: peak.clone(),
            damping,
            phase,
            shape,
            fdd_shape,
            mac_fdd_phase,
            nodal,
            ssi: None,
            frf: frf_at,
            flags,
        });
    }

    Ok(modes)
}

/// Runs the whole identification on a recording held in memory (see
/// [`super::streaming::identify_stream`] for records too large for that).
pub fn identify(
    recording: &Recording,
    layout: Option<&SensorLayout>,
    options: &IdentifyOptions,
) -> Result<IdentifyResult> {
    let mut warnings = recording.warnings.clone();
    if recording.channels.is_empty() || recording.is_empty() {
        return Err(Error::input(
            crate::error::Location::file(&recording.source),
            "the recording has no samples",
        ));
    }
    let all_units: Vec<Unit> = recording.channels.iter().map(|c| c.unit.clone()).collect();
    let ChannelPlan {
        force_index,
        outputs,
        names,
        reference,
    } = plan_channels(
        &recording.channel_names(),
        &all_units,
        layout,
        options,
        &mut warnings,
    )?;

    // 1. Preprocessing.
    let fs0 = recording.sample_rate_hz;
    let pre = &options.preprocess;
    let (highpass, factor) = preprocess_design(pre, fs0)?;
    let prepare = |x: &[f64]| -> Result<Vec<f64>> {
        let mut y = x.to_vec();
        pre.detrend.apply(&mut y);
        if let Some(h) = &highpass {
            y = h.filtfilt(&y);
        }
        decimate(&y, factor, fs0).map_err(|e| Error::parameter("--decimate", e.to_string()))
    };
    let samples: Vec<Vec<f64>> = outputs
        .iter()
        .map(|&i| prepare(&recording.channels[i].samples))
        .collect::<Result<_>>()?;
    let force_samples = force_index
        .map(|i| prepare(&recording.channels[i].samples))
        .transpose()?;
    let fs = fs0 / factor as f64;
    let n = samples[0].len();

    // 2.-3. Welch, FDD, peaks.
    let welch = welch_options_for(options, fs, n, &recording.source)?;
    let mut all: Vec<&[f64]> = samples.iter().map(|c| c.as_slice()).collect();
    if let Some(f) = &force_samples {
        all.insert(0, f.as_slice());
    }
    let full = welch_csd(&all, fs, &welch)?;
    let stage = spectral_stage(full, force_samples.is_some(), fs, n, options, &mut warnings)?;

    // The analysed channels and the kind of test.
    let chans: Vec<&[f64]> = samples.iter().map(|c| c.as_slice()).collect();
    let excitation = match options.excitation {
        Excitation::Auto if is_free_decay(&chans) => Excitation::Impulse,
        Excitation::Auto => Excitation::Ambient,
        e => e,
    };
    // 4.-6. Per mode (damping, shapes, nodal diameters) and SSI-cov (which needs only the band, the peaks and the
    // excitation) are independent: SSI runs on a second thread, about halving the wall time
    // of a whole `identify` on a two-core machine.
    let ssi_plan_options = options.ssi.as_ref().map(|ssi_options| {
        (
            ssi_plan(fs, stage.band, &stage.peaks, chans.len(), ssi_options),
            ssi_options,
        )
    });
    let (modes, ssi_result) = std::thread::scope(|scope| {
        let chans = &chans;
        let ssi = ssi_plan_options.map(|(plan, ssi_options)| {
            scope.spawn(move || {
                run_ssi(
                    chans,
                    fs,
                    &plan,
                    ssi_options,
                    correlation_estimator(excitation),
                )
            })
        });
        let modes = modal_stage(
            &stage,
            chans,
            fs,
            excitation,
            &names,
            reference,
            layout,
            options,
            &mut warnings,
        );
        let ssi_result = ssi.map(|h| h.join().unwrap_or_else(|e| std::panic::resume_unwind(e)));
        (modes, ssi_result)
    });
    let mut modes = modes?;
    let (ssi, ssi_unmatched) =
        finish_ssi(ssi_result, &mut modes, &options.agreement, &mut warnings);

    Ok(IdentifyResult {
        source: recording.source.clone(),
        recording_sample_rate_hz: fs0,
        duration_s: recording.duration_s(),
        channels: recording.channel_names(),
        reference: names[reference].clone(),
        force: options.force.clone(),
        signals: AnalysedSignals {
            sample_rate_hz: fs,
            start_time_s: recording.start_time_s,
            units: outputs
                .iter()
                .map(|&i| recording.channels[i].unit.clone())
                .collect(),
            names,
            samples,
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
        streaming: None,
    })
}

/// The correlation estimator SSI uses for this kind of test (see [`CorrelationEstimator`]).
pub(crate) fn correlation_estimator(excitation: Excitation) -> CorrelationEstimator {
    if excitation == Excitation::Impulse {
        CorrelationEstimator::Biased
    } else {
        CorrelationEstimator::Unbiased
    }
}

/// Pairs SSI's modes with FDD's, or records why SSI did not run.
pub(crate) fn finish_ssi(
    result: Option<Result<SsiResult>>,
    modes: &mut [IdentifiedMode],
    agreement: &Agreement,
    warnings: &mut Vec<String>,
) -> (Option<SsiResult>, Vec<SsiMode>) {
    match result {
        Some(Ok(res)) => {
            let unmatched = pair_ssi(modes, &res, agreement, warnings);
            (Some(res), unmatched)
        }
        Some(Err(e)) => {
            warnings.push(format!("SSI-cov did not run: {e}"));
            (None, Vec::new())
        }
        None => (None, Vec::new()),
    }
}

/// Parabolic interpolation of `log10 s` around its local maximum at `k`.
fn refine_peak(s: &[f64], k: usize, df: f64) -> f64 {
    if k == 0 || k + 1 >= s.len() || s[k - 1] <= 0.0 || s[k + 1] <= 0.0 || s[k] <= 0.0 {
        return k as f64 * df;
    }
    let (a, b, c) = (s[k - 1].log10(), s[k].log10(), s[k + 1].log10());
    let den = a - 2.0 * b + c;
    if den >= 0.0 {
        return k as f64 * df;
    }
    (k as f64 + (0.5 * (a - c) / den).clamp(-0.5, 0.5)) * df
}

/// The spectral matrix restricted to `channels`.
fn submatrix(g: &SpectralMatrix, channels: &[usize]) -> SpectralMatrix {
    let m = channels.len();
    let mut values = Vec::with_capacity(g.lines() * m * m);
    for k in 0..g.lines() {
        for &i in channels {
            for &j in channels {
                values.push(g.get(k, i, j));
            }
        }
    }
    SpectralMatrix {
        frequencies_hz: g.frequencies_hz.clone(),
        channels: m,
        values,
        segments: g.segments,
        sample_rate_hz: g.sample_rate_hz,
        options: g.options.clone(),
    }
}

/// How SSI-cov runs: the responses decimated to about 5x the highest frequency of interest,
/// the block rows and the model orders.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct SsiPlan {
    /// Decimation factor from the analysed rate.
    pub(crate) factor: usize,
    /// Sample rate SSI works at, Hz.
    pub(crate) sample_rate_hz: f64,
    pub(crate) block_rows: usize,
    pub(crate) max_order: usize,
    pub(crate) band: (f64, f64),
}

impl SsiPlan {
    /// Largest correlation lag SSI needs.
    pub(crate) fn max_lag(&self) -> usize {
        2 * self.block_rows - 1
    }
}

/// The SSI plan for `l` responses at `fs` Hz with these picks.
pub(crate) fn ssi_plan(
    fs: f64,
    band: (f64, f64),
    peaks: &[Peak],
    l: usize,
    options: &SsiOptions,
) -> SsiPlan {
    let top = peaks
        .iter()
        .map(|p| p.frequency_hz)
        .fold(f64::NEG_INFINITY, f64::max);
    let top = if top.is_finite() { 1.25 * top } else { band.1 };
    let q = ((fs / (5.0 * top)).floor() as usize).max(1);
    let fs_ssi = fs / q as f64;
    let f_low = peaks
        .iter()
        .map(|p| p.frequency_hz)
        .fold(f64::INFINITY, f64::min);
    // Lowest frequency of interest: the band's lower edge or 0.8 x the lowest pick.
    let f_low = if f_low.is_finite() {
        0.8 * f_low
    } else {
        f64::INFINITY
    };
    let f_low = if band.0 > 0.0 {
        f_low.min(band.0)
    } else {
        f_low
    };
    let f_low = if f_low.is_finite() {
        f_low
    } else {
        fs_ssi / 100.0
    };
    let max_order = options
        .max_order
        .unwrap_or_else(|| (8 * peaks.len().max(1)).clamp(40, 80));
    // Block rows: lags covering two periods of the lowest frequency, enough rows for the
    // model order, and a Toeplitz matrix of at most 240 rows (its SVD is the main cost).
    let block_rows = options.block_rows.unwrap_or_else(|| {
        let by_period = (2.0 * fs_ssi / f_low).ceil() as usize;
        let by_order = max_order.div_ceil(l) + 1;
        by_period.clamp(by_order.max(4), (240 / l).max(by_order).max(4))
    });
    SsiPlan {
        factor: q,
        sample_rate_hz: fs_ssi,
        block_rows,
        max_order,
        band: (band.0, band.1.min(0.8 * fs_ssi / 2.0)),
    }
}

/// SSI-cov on responses held in memory, decimated (zero-phase) as the plan says.
fn run_ssi(
    chans: &[&[f64]],
    fs: f64,
    plan: &SsiPlan,
    options: &SsiOptions,
    estimator: CorrelationEstimator,
) -> Result<SsiResult> {
    let decimated = decimate_many(chans, plan.factor, fs)?;
    check_ssi_length(decimated[0].len(), plan)?;
    let refs: Vec<&[f64]> = decimated.iter().map(|c| c.as_slice()).collect();
    let r = correlation_functions(&refs, plan.max_lag(), estimator)?;
    ssi_from_correlations(&r, plan, options)
}

/// SSI-cov from correlations at the plan's rate.
pub(crate) fn ssi_from_correlations(
    r: &crate::signal::CorrelationMatrix,
    plan: &SsiPlan,
    options: &SsiOptions,
) -> Result<SsiResult> {
    ssi_cov(
        r,
        plan.sample_rate_hz,
        plan.block_rows,
        plan.max_order,
        plan.band,
        options,
    )
}

/// Whether `n` decimated samples are enough for the plan's block rows.
pub(crate) fn check_ssi_length(n: usize, plan: &SsiPlan) -> Result<()> {
    if n <= 2 * plan.block_rows {
        return Err(Error::analysis(format!(
            "the record ({n} samples at {} Hz) is too short for {} block rows",
            plan.sample_rate_hz, plan.block_rows
        )));
    }
    Ok(())
}

/// Pairs each FDD mode with the nearest unclaimed SSI mode; returns the unclaimed ones.
fn pair_ssi(
    modes: &mut [IdentifiedMode],
    ssi: &SsiResult,
    tol: &Agreement,
    warnings: &mut Vec<String>,
) -> Vec<SsiMode> {
    let mut claimed = vec![false; ssi.modes.len()];
    // Closest pairs first, so that two FDD modes do not fight over one cluster.
    let mut pairs: Vec<(f64, usize, usize)> = Vec::new();
    for (mi, m) in modes.iter().enumerate() {
        for (si, s) in ssi.modes.iter().enumerate() {
            let d = (s.frequency_hz - m.frequency_hz).abs() / m.frequency_hz;
            if d <= tol.pairing_rel {
                pairs.push((d, mi, si));
            }
        }
    }
    pairs.sort_by(|a, b| a.0.total_cmp(&b.0));
    for (_, mi, si) in pairs {
        if claimed[si] || modes[mi].ssi.is_some() {
            continue;
        }
        claimed[si] = true;
        let s = &ssi.modes[si];
        let m = &mut modes[mi];
        let df = (s.frequency_hz - m.frequency_hz) / m.frequency_hz;
        let dz = m
            .damping_ratio
            .filter(|z| *z > 0.0)
            .map(|z| (s.damping_ratio - z) / z);
        let f_ok = df.abs() <= tol.frequency_rel;
        let z_ok = dz.is_none_or(|d| d.abs() <= tol.damping_rel);
        if !f_ok {
            m.flags.push("ssi_frequency_disagrees".to_string());
            warnings.push(format!(
                "mode at {:.3} Hz: SSI gives {:.3} Hz ({:+.1} %)",
                m.frequency_hz,
                s.frequency_hz,
                100.0 * df
            ));
        }
        if !z_ok {
            m.flags.push("ssi_damping_disagrees".to_string());
            warnings.push(format!(
                "mode at {:.3} Hz: damping {:.4} (FDD) vs {:.4} (SSI)",
                m.frequency_hz,
                m.damping_ratio.unwrap_or(f64::NAN),
                s.damping_ratio
            ));
        }
        m.ssi = Some(SsiComparison {
            frequency_hz: s.frequency_hz,
            damping_ratio: s.damping_ratio,
            frequency_std_hz: s.frequency_std_hz,
            damping_std: s.damping_std,
            poles: s.poles,
            mac: mac(&s.shape, &m.phase.shape),
            frequency_difference_rel: df,
            damping_difference_rel: dz,
            agrees: f_ok && z_ok,
        });
    }
    for m in modes.iter_mut() {
        if m.ssi.is_none() {
            m.flags.push("no_ssi_match".to_string());
            warnings.push(format!(
                "mode at {:.3} Hz: SSI-cov has no stable mode within {:.0} %",
                m.frequency_hz,
                100.0 * tol.pairing_rel
            ));
        }
    }
    let unmatched: Vec<SsiMode> = ssi
        .modes
        .iter()
        .zip(&claimed)
        .filter(|(_, c)| !**c)
        .map(|(s, _)| s.clone())
        .collect();
    for s in &unmatched {
        warnings.push(format!(
            "SSI-cov finds a stable mode at {:.3} Hz (damping {:.4}) that FDD did not pick",
            s.frequency_hz, s.damping_ratio
        ));
    }
    unmatched
}
