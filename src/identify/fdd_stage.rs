//! Steps 4-5 per FDD peak: damping and frequency by enhanced FDD, the phase-based shape,
//! MPC, nodal diameter and the shape flags. The result is one `FddMode` per peak; SSI is
//! paired with them afterwards ([`super::merge`]).

use realfft::num_complex::Complex64;

use crate::error::Result;
use crate::ingest::sensors::SensorLayout;

use super::efdd::{DampingEstimate, DampingMethod, efdd_damping};
use super::fdd::rank_one_spectrum;
use super::flags::ModeFlag;
use super::hammer::HammerAnalysis;
use super::mac::{mac, mpc};
use super::nodal::{NodalClassification, classify_nodal_diameter};
use super::options::{COMPLEX_SHAPE_MPC, Excitation, FDD_FALLBACK_PHASE_MPC, IdentifyOptions};
use super::peaks::Peak;
use super::phase_shapes::{PhaseShape, phase_shape, shape_band};
use super::result::{Estimator, FddEstimate, FrfAtMode, IdentifiedMode};
use super::spectral::{SpectralStage, refine_peak};

/// What the per-peak stage works on.
pub(crate) struct ModalStageInput<'a> {
    /// The spectral stage (peaks, singular values, FRFs).
    pub(crate) stage: &'a SpectralStage,
    /// The analysed responses (the whole record, or the streaming buffer).
    pub(crate) chans: &'a [&'a [f64]],
    /// Their sample rate, Hz.
    pub(crate) fs: f64,
    /// The kind of test.
    pub(crate) excitation: Excitation,
    /// Response channel names.
    pub(crate) names: &'a [String],
    /// Index of the reference channel.
    pub(crate) reference: usize,
    /// Sensor layout, for nodal diameters.
    pub(crate) layout: Option<&'a SensorLayout>,
    /// The options.
    pub(crate) options: &'a IdentifyOptions,
    /// The hammer test, with a measured force.
    pub(crate) hammer: Option<&'a HammerAnalysis>,
}

/// One FDD mode before SSI is paired with it.
#[derive(Debug, Clone)]
pub(crate) struct FddMode {
    pub(crate) estimate: FddEstimate,
    pub(crate) nodal: Option<NodalClassification>,
    pub(crate) frf: Vec<FrfAtMode>,
    pub(crate) flags: Vec<ModeFlag>,
}

impl FddMode {
    /// The FDD mode behind a reported mode, for pairing with another SSI run: its estimate
    /// without the band-passed excerpt (the one large part, channels x seconds of samples,
    /// which only the mode's own report uses); `None` for a mode FDD did not pick.
    pub(crate) fn for_pairing(mode: &IdentifiedMode) -> Option<FddMode> {
        let e = mode.fdd.as_ref()?;
        let p = &e.phase;
        let estimate = FddEstimate {
            frequency_hz: e.frequency_hz,
            frequency_estimator: e.frequency_estimator,
            damping_ratio: e.damping_ratio,
            peak: e.peak.clone(),
            damping: e.damping.clone(),
            phase: PhaseShape {
                band_hz: p.band_hz,
                shape: p.shape.clone(),
                mpc: p.mpc,
                excerpt_start_s: p.excerpt_start_s,
                excerpt: Vec::new(),
                kurtosis: p.kurtosis,
                envelope_decay: p.envelope_decay,
                pre_onset_level: p.pre_onset_level,
            },
            fdd_shape: e.fdd_shape.clone(),
            mac_fdd_phase: e.mac_fdd_phase,
        };
        Some(FddMode {
            estimate,
            nodal: mode.nodal.clone(),
            frf: mode.frf.clone(),
            flags: Vec::new(),
        })
    }
}

/// Channels divided by the stage's scales (when the SVD was normalised), for the shapes.
pub(crate) fn normalised_channels(
    chans: &[&[f64]],
    scales: Option<&[f64]>,
) -> Option<Vec<Vec<f64>>> {
    scales.map(|s| {
        chans
            .iter()
            .zip(s)
            .map(|(c, k)| c.iter().map(|v| v / k).collect())
            .collect()
    })
}

/// A phase-based shape computed on normalised channels, expressed in physical units again
/// (the MPC stays that of the normalised shape).
pub(crate) fn physical_phase_shape(
    mut p: PhaseShape,
    scales: Option<&[f64]>,
    reference: usize,
) -> PhaseShape {
    if let Some(s) = scales {
        let r = s[reference];
        for (z, k) in p.shape.iter_mut().zip(s) {
            *z *= k / r;
        }
        for (e, k) in p.excerpt.iter_mut().zip(s) {
            e.iter_mut().for_each(|v| *v *= k);
        }
    }
    p
}

/// Runs the per-peak stage; warnings for the flags go to `warnings`.
pub(crate) fn fdd_modes(
    input: &ModalStageInput<'_>,
    warnings: &mut Vec<String>,
) -> Result<Vec<FddMode>> {
    let stage = input.stage;
    let scales = stage.scales.as_deref();
    let normalised = normalised_channels(input.chans, scales);
    let shape_chans: Vec<&[f64]> = match &normalised {
        Some(n) => n.iter().map(|c| c.as_slice()).collect(),
        None => input.chans.to_vec(),
    };
    // For a free decay the damping comes from the whole-record spectrum (see efdd).
    let decay_spectrum = (input.excitation == Excitation::Impulse)
        .then(|| rank_one_spectrum(&shape_chans, input.fs));
    let mut modes = Vec::with_capacity(stage.peaks.len());
    for (idx, peak) in stage.peaks.iter().enumerate() {
        let limits = peak_limits(stage, idx);
        let (frequency_hz, frequency_estimator, damping, mut flags) =
            frequency_and_damping(stage, peak, limits, decay_spectrum.as_ref(), input.options);
        let others: Vec<f64> = stage
            .peaks
            .iter()
            .filter(|p| p.line != peak.line)
            .map(|p| p.frequency_hz)
            .collect();
        let band = shape_band(
            frequency_hz,
            damping.damping_ratio,
            &others,
            stage.sv.frequencies_hz[1],
        );
        let phase = physical_phase_shape(
            phase_shape(&shape_chans, input.fs, input.reference, band, frequency_hz)?,
            scales,
            input.reference,
        );
        shape_flags(input, frequency_hz, &phase, &mut flags, warnings);
        let u = stage.sv.first_vector(peak.line);
        let u_phys: Vec<Complex64> = match scales {
            Some(s) => u.iter().zip(s).map(|(z, k)| z * k).collect(),
            None => u.to_vec(),
        };
        let r = input.reference;
        let fdd_shape: Vec<Complex64> =
            if u_phys[r].norm() > 1e-9 * u_phys.iter().map(|z| z.norm()).fold(0.0, f64::max) {
                u_phys.iter().map(|z| z / u_phys[r]).collect()
            } else {
                u_phys
            };
        let nodal = nodal_with_fallback(input, &phase, &fdd_shape, u, &mut flags);
        let frf = frf_at(input, frequency_hz);
        modes.push(FddMode {
            estimate: FddEstimate {
                frequency_hz,
                frequency_estimator,
                damping_ratio: damping.damping_ratio,
                peak: peak.clone(),
                damping,
                mac_fdd_phase: mac(&fdd_shape, &phase.shape),
                phase,
                fdd_shape,
            },
            nodal,
            frf,
            flags,
        });
    }
    Ok(modes)
}

/// The valleys towards the neighbouring picks (or the band edges) that bound a peak's bell.
fn peak_limits(stage: &SpectralStage, idx: usize) -> (usize, usize) {
    let s1 = stage.sv.singular_value(0);
    let valley = |a: usize, b: usize| -> usize {
        (a..=b)
            .min_by(|&x, &y| s1[x].total_cmp(&s1[y]))
            .unwrap_or(a)
    };
    let peaks = &stage.peaks;
    let lo = if idx > 0 {
        valley(peaks[idx - 1].line, peaks[idx].line)
    } else {
        stage.lo_line
    };
    let hi = if idx + 1 < peaks.len() {
        valley(peaks[idx].line, peaks[idx + 1].line)
    } else {
        stage.hi_line
    };
    (lo, hi)
}

/// Frequency, its estimator, the damping estimate and the flags these raise.
///
/// Ambient: the eFDD zero-crossing frequency, not limited by the Welch line spacing (the lag
/// window scales the correlation function but moves no crossing). Free decay: the median of
/// three estimates that fail in different ways: the peak of the whole-record spectrum
/// (shifted by the force spectrum's slope and, with several hits, by their interference
/// fringes), and the eFDD crossings of the whole-record and of the Welch bell (pulled by a
/// close neighbour's tail inside a bell truncated at the valley).
fn frequency_and_damping(
    stage: &SpectralStage,
    peak: &Peak,
    (lo, hi): (usize, usize),
    decay_spectrum: Option<&(super::fdd::SingularValueSpectrum, usize)>,
    options: &IdentifyOptions,
) -> (f64, Estimator, DampingEstimate, Vec<ModeFlag>) {
    let sv = &stage.sv;
    let df = stage.spectra.resolution_hz();
    let welch = &stage.spectra.options;
    let welch_bell = || {
        efdd_damping(
            sv,
            peak.line,
            peak.frequency_hz,
            (lo, hi),
            welch.segment_len,
            Some(welch.window),
            &options.efdd,
        )
    };
    let mut flags = Vec::new();
    let (frequency, estimator, damping) = match decay_spectrum {
        Some((fine, nfft)) => {
            let fine_df = fine.frequencies_hz[1];
            let to_fine = |f: f64| ((f / fine_df).round() as usize).min(fine.lines() - 2);
            let (flo, fhi) = (to_fine(lo as f64 * df), to_fine(hi as f64 * df));
            let centre = to_fine(peak.frequency_hz);
            let fs1 = fine.singular_value(0);
            let reach = ((df / fine_df).ceil() as usize).max(1);
            let fine_line = (centre.saturating_sub(reach).max(flo)..=(centre + reach).min(fhi))
                .max_by(|&a, &b| fs1[a].total_cmp(&fs1[b]))
                .unwrap_or(centre);
            let f_peak = refine_peak(&fs1, fine_line, fine_df);
            let damping = efdd_damping(
                fine,
                fine_line,
                peak.frequency_hz,
                (flo, fhi),
                *nfft,
                None,
                &options.efdd,
            );
            let bell = welch_bell();
            let mut estimates = vec![f_peak];
            for e in [&damping, &bell] {
                if e.method == DampingMethod::Efdd && (e.frequency_hz - f_peak).abs() <= 2.0 * df {
                    estimates.push(e.frequency_hz);
                }
            }
            estimates.sort_by(f64::total_cmp);
            let f = if estimates.len() == 2 {
                0.5 * (estimates[0] + estimates[1])
            } else {
                estimates[estimates.len() / 2]
            };
            let est = if estimates.len() > 1 {
                Estimator::Efdd
            } else {
                Estimator::FddPeak
            };
            (f, est, damping)
        }
        None => {
            let damping = welch_bell();
            if damping.method == DampingMethod::Efdd {
                if (damping.frequency_hz - peak.frequency_hz).abs() <= 2.0 * df {
                    (damping.frequency_hz, Estimator::Efdd, damping)
                } else {
                    flags.push(ModeFlag::EfddFrequencyOffPeak);
                    (peak.frequency_hz, Estimator::FddPeak, damping)
                }
            } else {
                (peak.frequency_hz, Estimator::FddPeak, damping)
            }
        }
    };
    if damping.method == DampingMethod::HalfPower {
        flags.push(ModeFlag::HalfPowerDamping);
    }
    if !peak.passes_rule {
        flags.push(ModeFlag::WeakPeak);
    }
    (frequency, estimator, damping, flags)
}

/// `reference_near_node` and `complex_shape`, with their warnings.
fn shape_flags(
    input: &ModalStageInput<'_>,
    frequency: f64,
    phase: &PhaseShape,
    flags: &mut Vec<ModeFlag>,
    warnings: &mut Vec<String>,
) {
    let max_amp = phase.shape.iter().map(|z| z.norm()).fold(0.0, f64::max);
    let scaled = input.stage.scales.is_some();
    if max_amp > 5.0 && !scaled {
        flags.push(ModeFlag::ReferenceNearNode);
        warnings.push(format!(
            "mode at {frequency:.3} Hz: the reference channel `{}` moves {:.0} times less \
             than the largest channel; relative amplitudes are uncertain (choose another \
             `reference`)",
            input.names[input.reference], max_amp
        ));
    }
    // A standing (normal) mode has every channel in or against phase (MPC near 1); a
    // shape far from that is a travelling pattern (on the Enterprise the gondolas' swing,
    // which passes around the wheel with the spin phase) or two modes in one band.
    if input.names.len() > 1 && phase.mpc < COMPLEX_SHAPE_MPC {
        flags.push(ModeFlag::ComplexShape);
        warnings.push(format!(
            "mode at {frequency:.3} Hz: MPC {:.2}, the channels are neither in phase nor in \
             anti-phase (a travelling pattern such as the gondolas' swing, or close modes); \
             not a standing mode shape",
            phase.mpc
        ));
    }
}

/// The nodal diameter of the phase-based shape, or of the FDD singular vector when the
/// band-passed shape is mixed with a neighbour (see [`FDD_FALLBACK_PHASE_MPC`]).
/// `u_normalised` is the singular vector as the SVD gave it (normalised channels).
fn nodal_with_fallback(
    input: &ModalStageInput<'_>,
    phase: &PhaseShape,
    fdd_shape: &[Complex64],
    u_normalised: &[Complex64],
    flags: &mut Vec<ModeFlag>,
) -> Option<NodalClassification> {
    let layout = input.layout?;
    let names = input.names;
    let options = &input.options.nodal;
    let mut nodal = classify_nodal_diameter(names, &phase.shape, layout, options);
    // The band-passed shape of a weakly excited mode next to a strong one carries the
    // neighbour's resonance tail (see `phase_shapes`); the FDD singular vector at the peak
    // separates the two by orthogonality.
    let fdd_mpc = mpc(u_normalised);
    if let Some(n) = &nodal
        && n.nodal_diameter.is_none()
        && phase.mpc < FDD_FALLBACK_PHASE_MPC
        && fdd_mpc >= FDD_FALLBACK_PHASE_MPC
        && let Some(mut from_fdd) = classify_nodal_diameter(names, fdd_shape, layout, options)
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
        flags.push(ModeFlag::NodalFromFddShape);
        nodal = Some(from_fdd);
    }
    nodal
}

/// FRF values at the line nearest `frequency_hz` (with a measured force).
pub(crate) fn frf_at(input: &ModalStageInput<'_>, frequency_hz: f64) -> Vec<FrfAtMode> {
    input
        .hammer
        .map(|h| h.at(input.names, frequency_hz))
        .unwrap_or_default()
}
