//! What an identification produces: [`IdentifyResult`] with one [`IdentifiedMode`] per mode,
//! each carrying the reported (best) estimate, which estimator gave it, and the FDD and SSI
//! estimates beside it.

use std::path::PathBuf;

use realfft::num_complex::Complex64;
use serde::Serialize;

use crate::ingest::Unit;
use crate::signal::SpectralMatrix;

use super::checks::InputReport;
use super::efdd::DampingEstimate;
use super::fdd::SingularValueSpectrum;
use super::flags::ModeFlag;
use super::hammer::HammerAnalysis;
use super::nodal::NodalClassification;
use super::options::{Excitation, IdentifyOptions};
use super::peaks::Peak;
use super::phase_shapes::{PhaseRelation, PhaseShape};
use super::ssi_cov::{SsiMode, SsiResult};
use super::streaming::StreamingReport;

/// Which method produced a reported number.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Estimator {
    /// The median of a stable SSI-cov cluster.
    SsiCov,
    /// Enhanced FDD (the correlation function of the SDOF bell).
    Efdd,
    /// The refined FDD peak (parabolic interpolation of the first singular value).
    FddPeak,
    /// The half-power bandwidth of the first singular value.
    HalfPower,
    /// Damped sinusoids fitted to the free decays after impulsive events
    /// ([`super::free_decay`]).
    FreeDecay,
}

impl Estimator {
    /// The name written in reports.
    pub fn name(self) -> &'static str {
        match self {
            Estimator::SsiCov => "ssi_cov",
            Estimator::Efdd => "efdd",
            Estimator::FddPeak => "fdd_peak",
            Estimator::HalfPower => "half_power",
            Estimator::FreeDecay => "free_decay",
        }
    }
}

/// Which vector a reported shape is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ShapeSource {
    /// The phase-based shape of the band-passed signals (the paper's appendix C).
    PhaseBandpass,
    /// The SSI-cov mode vector `C psi` of the cluster's representative pole.
    SsiModeVector,
    /// The dominant vector of the mode's amplitudes in the free-decay fit
    /// ([`super::decay_partner`]).
    FreeDecayAmplitudes,
}

impl ShapeSource {
    /// The name written in reports.
    pub fn name(self) -> &'static str {
        match self {
            ShapeSource::PhaseBandpass => "phase_bandpass",
            ShapeSource::SsiModeVector => "ssi_mode_vector",
            ShapeSource::FreeDecayAmplitudes => "free_decay_amplitudes",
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

impl ShapeComponent {
    /// The components of a complex shape relative to its `reference` entry (a reference at
    /// a node leaves the shape as it is).
    pub fn from_complex(names: &[String], shape: &[Complex64], reference: usize) -> Vec<Self> {
        let r = shape
            .get(reference)
            .copied()
            .unwrap_or(Complex64::new(1.0, 0.0));
        let rel: Vec<Complex64> =
            if r.norm() > 1e-12 * shape.iter().map(|z| z.norm()).fold(0.0, f64::max) {
                shape.iter().map(|z| z / r).collect()
            } else {
                shape.to_vec()
            };
        names
            .iter()
            .zip(&rel)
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
            .collect()
    }
}

/// FRF values of one response at a mode (with a measured force).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FrfAtMode {
    /// Response channel.
    pub channel: String,
    /// |H1| at the mode's line (response unit per force unit).
    pub h1_magnitude: f64,
    /// Phase of H1 in degrees.
    pub h1_phase_deg: f64,
    /// |H2| at the line.
    pub h2_magnitude: f64,
    /// Coherence at the line; `null` with a single hit (see `hammer.coherence_note`).
    pub coherence: Option<f64>,
}

/// The FDD view of a mode: the picked peak, enhanced-FDD frequency and damping, the
/// phase-based shape and the singular vector.
#[derive(Debug, Clone, PartialEq)]
pub struct FddEstimate {
    /// Frequency in Hz (eFDD, or the refined peak).
    pub frequency_hz: f64,
    /// Which estimator gave `frequency_hz`.
    pub frequency_estimator: Estimator,
    /// Damping ratio (eFDD or half power), if estimated.
    pub damping_ratio: Option<f64>,
    /// The FDD peak.
    pub peak: Peak,
    /// The damping fit.
    pub damping: DampingEstimate,
    /// Phase-based shape (band-pass, relative to the reference).
    pub phase: PhaseShape,
    /// FDD first singular vector at the peak, scaled so the reference component is 1.
    pub fdd_shape: Vec<Complex64>,
    /// MAC between the FDD vector and the phase-based shape.
    pub mac_fdd_phase: f64,
}

/// An FDD peak that SSI-cov does not confirm and that fails the FDD-only rule
/// ([`super::options::FddOnlyRule`]): listed beside the modes (`fdd_candidates` in
/// `modes.json`), not reported as one.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FddCandidate {
    /// FDD (or enhanced-FDD) frequency, Hz.
    pub frequency_hz: f64,
    /// FDD damping ratio, if any.
    pub damping_ratio: Option<f64>,
    /// Height of the peak of the first singular value above its running-median floor,
    /// decades.
    pub height_decades: f64,
    /// Topographic prominence of the peak, decades.
    pub prominence_decades: f64,
    /// `log10(s1 / s2)` at the peak line (absent with one response channel): how much the
    /// first singular value dominates, i.e. how close the spectral matrix is to rank one.
    pub dominance_decades: Option<f64>,
    /// Least MAC of the first singular vector at the peak with those one line either side.
    pub neighbour_mac: f64,
    /// Why it is not reported.
    pub reason: String,
}

/// The SSI view of a mode and how it compares with FDD's.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SsiEstimate {
    /// The stable cluster (frequency, damping, standard deviations, shape).
    #[serde(flatten)]
    pub cluster: SsiMode,
    /// The SSI shape relative to the reference channel.
    pub shape: Vec<ShapeComponent>,
    /// MAC of the SSI shape with the phase-based shape (FDD modes only).
    pub mac_phase: Option<f64>,
    /// `(f_ssi - f_fdd) / f_fdd` (FDD modes only).
    pub frequency_difference_rel: Option<f64>,
    /// `(zeta_ssi - zeta_fdd) / zeta_fdd`, if FDD has a damping.
    pub damping_difference_rel: Option<f64>,
    /// Whether both differences are within the tolerances (FDD modes only).
    pub agrees: Option<bool>,
}

/// One identified mode: the reported numbers, where they come from, and the estimates
/// behind them.
#[derive(Debug, Clone, PartialEq)]
pub struct IdentifiedMode {
    /// Reported natural frequency, Hz.
    pub frequency_hz: f64,
    /// Its standard deviation, Hz.
    pub frequency_std_hz: Option<f64>,
    /// Which estimator gave the frequency.
    pub frequency_estimator: Estimator,
    /// Reported damping ratio, if any.
    pub damping_ratio: Option<f64>,
    /// Its standard deviation.
    pub damping_std: Option<f64>,
    /// Which estimator gave the damping.
    pub damping_estimator: Option<Estimator>,
    /// Reported shape relative to the reference channel.
    pub shape: Vec<ShapeComponent>,
    /// The reported shape as complex values relative to the reference.
    pub shape_complex: Vec<Complex64>,
    /// Which vector `shape` is.
    pub shape_source: ShapeSource,
    /// MPC of the reported shape (channels normalised by their RMS when their scales differ).
    pub mpc: f64,
    /// Nodal diameter, with a sensor layout.
    pub nodal: Option<NodalClassification>,
    /// The FDD estimate (absent for SSI-only modes).
    pub fdd: Option<FddEstimate>,
    /// The SSI estimate (absent for FDD modes SSI did not find).
    pub ssi: Option<SsiEstimate>,
    /// The free-decay estimate, when the record has events and the mode was in the fit.
    pub free_decay: Option<super::free_decay::FreeDecayEstimate>,
    /// FRF values with a measured force.
    pub frf: Vec<FrfAtMode>,
    /// Kurtosis of the band-passed modal signal (3 for random response, 1.5 for a sinusoid).
    pub kurtosis: Option<f64>,
    /// Envelope change of the band-passed modal signal, RMS of the first third of the
    /// analysed range over that of the last third (1 for a stationary signal, large for a
    /// free decay).
    pub envelope_decay: Option<f64>,
    /// Level of the band-passed modal signal before the strongest onset relative to after
    /// it (NaN or absent without ten periods before the onset).
    pub pre_onset_level: Option<f64>,
    /// Remarks.
    pub flags: Vec<ModeFlag>,
}

impl IdentifiedMode {
    /// Whether the mode carries `flag`.
    pub fn has(&self, flag: ModeFlag) -> bool {
        self.flags.contains(&flag)
    }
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
    /// What the checks of the input found.
    pub input: InputReport,
    /// Band of interest in Hz.
    pub band_hz: (f64, f64),
    /// How the Welch segment length was chosen.
    pub segment_rule: String,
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
    /// Stable SSI clusters that are not reported as modes (no FDD peak, and not clear enough
    /// for `ssi_only`).
    pub ssi_unmatched: Vec<SsiMode>,
    /// FDD peaks without SSI support that fail the FDD-only rule (not reported as modes).
    pub fdd_candidates: Vec<FddCandidate>,
    /// What the free-decay refinement did (`None`: it did not run or found no event).
    pub free_decay: Option<super::free_decay::FreeDecaySummary>,
    /// The hammer test with a measured force: hits, H1 / H2 / coherence, modes from the
    /// FRF.
    pub hammer: Option<HammerAnalysis>,
    /// Warnings from ingest and from the analysis.
    pub warnings: Vec<String>,
    /// The excitation the analysis assumed (never `Auto`).
    pub excitation: Excitation,
    /// The options used.
    pub options: IdentifyOptions,
    /// How a streamed record was analysed (`None`: the record was held in memory).
    pub streaming: Option<StreamingReport>,
}
