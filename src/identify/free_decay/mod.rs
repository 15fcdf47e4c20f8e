//! Step 8, last: the free decays after impulsive events (a person jumping on a boom, a hammer
//! blow without a force channel) fitted directly, to refine the reported frequencies and
//! damping ratios.
//!
//! SSI-cov works on the record's correlation functions. When the record holds a few strong
//! free decays in weak ambient response, most of its information about the poles sits in
//! those decays, and a covariance fit extracts only part of it: on the randomised suite of
//! [`crate::synth::random`] the Cramér-Rao bound of the frequencies, with each jump's
//! amplitude and timing unknown, is 0.01-0.24 % where SSI-cov's errors are 0.2-0.45 % RMS.
//!
//! The refinement:
//!
//! 1. **Signals.** The analysed responses band-passed (Butterworth, zero phase) around the
//!    reported modes, `[f_min / margin, f_max * margin]`, and decimated to about four samples
//!    per period of the upper edge.
//! 2. **Events** ([`detect_events`]). The energy of all channels, smoothed over
//!    [`FreeDecayOptions::smoothing_s`]; an event is a maximum at least
//!    [`FreeDecayOptions::min_peak_ratio`] times the median energy and
//!    [`FreeDecayOptions::min_rise`] times the least energy of the
//!    [`FreeDecayOptions::lookback_s`] before it (a decay's tail never rises like that), at
//!    least [`FreeDecayOptions::min_separation_s`] from a stronger one.
//! 3. **Windows** ([`decay_windows`]). From [`FreeDecayOptions::start_after_peak_s`] after
//!    each event's peak (the forcing is over) for [`FreeDecayOptions::window_s`], and not into
//!    the lookback of the next event.
//! 4. **Fit** ([`fit_free_decays`]). In each window every channel is a sum of damped
//!    sinusoids `exp(-zeta w t) (a cos(w_d t) + b sin(w_d t))`, one per mode in the band, with
//!    the poles common to all windows and channels and the amplitudes free per window and
//!    channel (each event starts its own decay; no assumption about the impulse). The
//!    amplitudes are eliminated by linear least squares (variable projection, Golub &
//!    Pereyra 1973, with Kaufman's Jacobian) and the poles found by Levenberg-Marquardt from
//!    the reported values. A mode whose decay the windows do not hold (mostly a spurious
//!    SSI pole) is driven to a bound of the fit and keeps it from converging; such modes are
//!    taken out of the model and the others fitted again (`fit_supported_decays`).
//! 5. **Uncertainty** ([`sandwich_covariance`]). The windows' residuals are not white: the
//!    ambient response under the decay is narrow-band around the modes, and inside a window
//!    the free amplitudes absorb much of it, so the residuals understate it (measured: the
//!    white-noise covariance covered the true error within one standard deviation for 8 % of
//!    the suite's modes, a sandwich on the windows' own residuals for 40 %). The noise
//!    covariance function is therefore estimated from the record *outside* the windows and
//!    the forced intervals, after subtracting each window's fitted decay extrapolated up to
//!    the next event, and the covariance of the poles is the sandwich
//!    `H^-1 (sum_t sum_l J(t)^T C(l) J(t + l)) H^-1`, `H = J^T J`, with a Bartlett taper over
//!    lags up to [`FreeDecayOptions::noise_lag_s`] (evaluated by FFT).
//! 6. **Partners** ([`super::decay_partner`]). Before adoption, each lone pair mode (a
//!    standing mode with `n >= 1` nodal diameters and no other mode of that diameter near
//!    it) gets a search for its partner in the decays; a partner found is added to the model
//!    and reported as a mode (`decay_partner`).
//! 7. **Adoption** (`refine_with_free_decays`). A mode's free-decay frequency and damping
//!    become the reported ones when the fit converged, the mode has at least
//!    [`FreeDecayOptions::min_cycles`] periods in a window, the fitted decays explain at least
//!    [`FreeDecayOptions::min_explained`] of the windows' energy, its frequency lies within
//!    [`FreeDecayOptions::max_shift_std`] standard deviations of the previously reported
//!    value, and both standard deviations could be estimated. The previous estimates stay
//!    beside it (`ssi`, `fdd`); the free-decay estimate is listed for every fitted mode,
//!    with the reason when it is not adopted.
//!
//! The code follows the steps: `events` (1-3), `fit` (4), `noise` (5), `partner_stage` (6);
//! this module holds the options, the results and the adoption (7).

use serde::Serialize;

use super::decay_partner::DecayPartnerOptions;
use super::fdd_stage::ModalStageInput;
use super::flags::ModeFlag;
use super::result::{Estimator, IdentifiedMode};

mod events;
mod fit;
mod noise;
mod partner_stage;
#[cfg(test)]
pub(crate) mod test_signals;

pub use events::{decay_windows, detect_events, smoothed_energy};
pub(crate) use fit::{
    DampedSinusoid, FREQUENCY_REACH, SupportedFit, damping_at_bound, design,
    fit_free_decays_unless, fit_supported_decays, pole_at_bound,
};
pub use fit::{DecayFit, fit_free_decays};
pub use noise::{masked_cross_covariance, sandwich_covariance};

use events::DecayRecord;
use noise::decay_noise;
use partner_stage::{ModelModes, PartnerSearches, search_lone_partners};

/// Settings of the free-decay refinement (module docs).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FreeDecayOptions {
    /// Band-pass edges: the lowest reported mode divided by it, the highest multiplied.
    pub band_margin: f64,
    /// Smoothing of the energy for event detection, s.
    pub smoothing_s: f64,
    /// Least ratio of an event's smoothed energy to the record's median.
    pub min_peak_ratio: f64,
    /// Least ratio of an event's smoothed energy to the least of the `lookback_s` before it.
    pub min_rise: f64,
    /// How far before an event's peak its rise is judged, s; also the forced interval before
    /// the peak that neither a window nor the noise estimate uses.
    pub lookback_s: f64,
    /// Least distance between two events, s.
    pub min_separation_s: f64,
    /// Start of a window after its event's peak, s.
    pub start_after_peak_s: f64,
    /// Length of a window, s (measured on the suite: 8, 15, 25 and 40 s give the same
    /// accuracy; shorter windows leave more of the record for the noise estimate).
    pub window_s: f64,
    /// Least periods of a mode in a window for its estimate to be adopted.
    pub min_cycles: f64,
    /// Most modes in the model (more: no refinement).
    pub max_modes: usize,
    /// Longest lag of the noise covariance, s: the window's length by default (longer lags
    /// do not enter, the Jacobian is zero outside the window; shorter ones miss part of a
    /// narrow-band noise: with lags of two thirds of the window the sandwich reported 0.79
    /// of the scatter in the narrow-band unit test).
    pub noise_lag_s: f64,
    /// Least length of record left for the noise estimate, s.
    pub min_noise_s: f64,
    /// Largest move from the previously reported frequency, in its standard deviations.
    pub max_shift_std: f64,
    /// Least fraction of the windows' energy the fitted decays must explain: below it the
    /// windows are not clean free decays (measured: 0.92-1.0 on the randomised suite's
    /// records, 0.9994 on the shipped one, 0.60 on a third-party record of a person walking and
    /// jumping on a slab, whose events follow each other within seconds).
    pub min_explained: f64,
    /// Most Levenberg-Marquardt iterations.
    pub max_iterations: usize,
    /// The search for the partners of lone pair modes in the decays
    /// ([`super::decay_partner`]); `None` skips it.
    pub partner: Option<DecayPartnerOptions>,
}

impl Default for FreeDecayOptions {
    fn default() -> Self {
        Self {
            band_margin: 1.6,
            smoothing_s: 0.5,
            min_peak_ratio: 5.0,
            min_rise: 10.0,
            lookback_s: 3.0,
            min_separation_s: 4.0,
            start_after_peak_s: 0.3,
            window_s: 6.0,
            min_cycles: 5.0,
            max_modes: 12,
            noise_lag_s: 6.0,
            min_noise_s: 10.0,
            max_shift_std: 3.0,
            min_explained: 0.9,
            max_iterations: 60,
            partner: Some(DecayPartnerOptions::default()),
        }
    }
}

/// The free-decay estimate of one mode.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FreeDecayEstimate {
    /// Undamped natural frequency, Hz.
    pub frequency_hz: f64,
    /// Its standard deviation, Hz (`null`: the noise could not be estimated).
    pub frequency_std_hz: Option<f64>,
    /// Damping ratio.
    pub damping_ratio: f64,
    /// Its standard deviation.
    pub damping_std: Option<f64>,
    /// Whether these are the mode's reported numbers.
    pub adopted: bool,
    /// Why not, when they are not.
    pub reason: Option<String>,
}

/// What the refinement did with a record (`analysis.free_decay` in `modes.json`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FreeDecaySummary {
    /// Band-pass edges, Hz.
    pub band_hz: (f64, f64),
    /// Sample rate of the fitted signals, Hz.
    pub sample_rate_hz: f64,
    /// Times of the events' energy peaks, s from the first sample.
    pub events_s: Vec<f64>,
    /// The fitted windows, s from the first sample.
    pub windows_s: Vec<(f64, f64)>,
    /// Length of record the noise covariance was estimated from, s.
    pub noise_s: f64,
    /// Modes in the model.
    pub modes_in_model: usize,
    /// Levenberg-Marquardt iterations.
    pub iterations: usize,
    /// Whether the fit converged.
    pub converged: bool,
    /// Modes whose reported numbers are now the free-decay ones.
    pub adopted: usize,
    /// Fraction of the windows' energy the fitted decays explain (`1 - residual / total`).
    pub explained: f64,
    /// The searches for partners of lone pair modes ([`super::decay_partner`]).
    pub partner_tests: Vec<PartnerTest>,
}
/// One partner search of [`super::decay_partner`], as `analysis.free_decay.partner_tests`
/// lists it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PartnerTest {
    /// The lone mode's frequency, Hz.
    pub lone_mode_hz: f64,
    /// The scanned range, Hz.
    pub range_hz: (f64, f64),
    /// The candidate's fitted frequency, Hz (`null`: the scan or the fit found none).
    pub candidate_hz: Option<f64>,
    /// Its fitted damping ratio.
    pub candidate_damping: Option<f64>,
    /// The Wald statistic of its amplitudes.
    pub statistic: Option<f64>,
    /// Its degrees of freedom.
    pub dof: Option<usize>,
    /// Probability of a statistic this large somewhere in the range without a partner.
    pub false_alarm: Option<f64>,
    /// Whether the candidate is reported (`decay_partner`).
    pub kept: bool,
    /// Why not, when it is not.
    pub reason: Option<String>,
}

/// Whether a reported mode is refined: a standing structural mode (not a harmonic, not a
/// travelling pattern).
fn refinable(m: &IdentifiedMode) -> bool {
    !m.has(ModeFlag::Harmonic) && !m.has(ModeFlag::ComplexShape) && m.damping_ratio.is_some()
}

/// Runs the refinement on the analysed responses of `input` and updates `modes`, adding the
/// partners found in the decays (module docs). `None` when no event is found or there is
/// nothing to refine.
pub(crate) fn refine_with_free_decays(
    modes: &mut Vec<IdentifiedMode>,
    input: &ModalStageInput<'_>,
    options: &FreeDecayOptions,
    warnings: &mut Vec<String>,
) -> Option<FreeDecaySummary> {
    let fs = input.fs;
    let band = input.stage.band;
    let targets: Vec<usize> = (0..modes.len())
        .filter(|&i| {
            let f = modes[i].frequency_hz;
            refinable(&modes[i])
                && f >= band.0
                && f <= band.1
                && f * options.window_s >= options.min_cycles
        })
        .collect();
    let lowest = targets
        .iter()
        .map(|&i| modes[i].frequency_hz)
        .reduce(f64::min)?;
    let highest = targets
        .iter()
        .map(|&i| modes[i].frequency_hz)
        .reduce(f64::max)?;
    let edges = (
        lowest / options.band_margin,
        (highest * options.band_margin).min(0.45 * fs),
    );
    if edges.1 <= edges.0 {
        return None;
    }
    // Every mode inside the band is in the model, refined or not: a mode left out would
    // be fitted by the others' sinusoids.
    let in_model: Vec<usize> = (0..modes.len())
        .filter(|&i| {
            let f = modes[i].frequency_hz;
            f >= edges.0 && f <= edges.1
        })
        .collect();
    if in_model.len() > options.max_modes {
        warnings.push(format!(
            "free-decay refinement skipped: {} modes in {:.3}-{:.3} Hz (at most {})",
            in_model.len(),
            edges.0,
            edges.1,
            options.max_modes
        ));
        return None;
    }
    let record = DecayRecord::prepare(input.chans, fs, edges, options)?;
    let fsd = record.fs;
    let s = record.y.len();
    let init: Vec<(f64, f64)> = in_model
        .iter()
        .map(|&i| {
            let m = &modes[i];
            let zeta = m
                .damping_ratio
                .filter(|z| *z > 0.0 && *z < 0.3)
                .unwrap_or(0.01);
            (m.frequency_hz, zeta)
        })
        .collect();
    let SupportedFit {
        mut fit,
        kept,
        removed: unsupported,
    } = fit_supported_decays(&record.blocks, fsd, &init, options.max_iterations)?;
    let pruned: Vec<(usize, FreeDecayEstimate)> = unsupported
        .into_iter()
        .map(|(slot, (f, zeta))| {
            let estimate = FreeDecayEstimate {
                frequency_hz: f,
                frequency_std_hz: None,
                damping_ratio: zeta,
                damping_std: None,
                adopted: false,
                reason: Some(format!(
                    "its decay is not in the windows: the fit drove it to a bound ({f:.4} Hz, \
                     damping {zeta:.4}) and it was taken out of the model"
                )),
            };
            (in_model[slot], estimate)
        })
        .collect();
    let in_model: Vec<usize> = kept.iter().map(|&slot| in_model[slot]).collect();
    let total: f64 = record.blocks.iter().map(|b| b.norm_squared()).sum();
    let explained_by = |fit: &DecayFit| {
        if total > 0.0 {
            1.0 - fit.cost / total
        } else {
            0.0
        }
    };
    let (mut noise, mut noise_s) = decay_noise(&record, &fit, options);

    // Partners of lone pair modes, searched in the decays (module docs of decay_partner).
    let mut partner_tests = Vec::new();
    // (lone mode's index in `modes`, the partner's slot in the fit)
    let mut partners: Vec<(usize, usize)> = Vec::new();
    if let (Some(search), Some(noise_now)) = (options.partner.as_ref(), noise.as_ref())
        && fit.converged
        && explained_by(&fit) >= options.min_explained
    {
        let model = ModelModes {
            modes,
            in_model: &in_model,
            targets: &targets,
        };
        PartnerSearches {
            tests: partner_tests,
            partners,
        } = search_lone_partners(search, &record, &mut fit, &model, noise_now, input, options);
        if !partners.is_empty() {
            (noise, noise_s) = decay_noise(&record, &fit, options);
        }
    }
    let explained = explained_by(&fit);
    let covariance = noise
        .as_ref()
        .and_then(|noise| sandwich_covariance(&fit.jacobians, noise, s));
    let p = fit.frequency_hz.len();
    let std = |idx: usize| {
        covariance
            .as_ref()
            .map(|v| v[(idx, idx)])
            .filter(|v| v.is_finite() && *v > 0.0)
            .map(f64::sqrt)
    };
    for &(lone, _) in &partners {
        modes[lone]
            .flags
            .retain(|g| *g != ModeFlag::UnresolvedPartner);
    }

    let quality = FitQuality {
        explained,
        converged: fit.converged,
        noise_s,
    };
    // The fit's estimate of the mode in `slot`, not (yet) adopted.
    let estimate_of = |slot: usize| FreeDecayEstimate {
        frequency_hz: fit.frequency_hz[slot],
        frequency_std_hz: std(slot),
        damping_ratio: fit.damping_ratio[slot],
        damping_std: std(p + slot),
        adopted: false,
        reason: None,
    };
    let mut adopted = 0;
    for (slot, &i) in in_model.iter().enumerate() {
        let mut estimate = estimate_of(slot);
        estimate.reason = adoption_reason(
            &modes[i],
            targets.contains(&i),
            &estimate,
            &quality,
            options,
        );
        estimate.adopted = estimate.reason.is_none();
        let m = &mut modes[i];
        if estimate.adopted {
            m.frequency_hz = estimate.frequency_hz;
            m.frequency_std_hz = estimate.frequency_std_hz;
            m.frequency_estimator = Estimator::FreeDecay;
            m.damping_ratio = Some(estimate.damping_ratio);
            m.damping_std = estimate.damping_std;
            m.damping_estimator = Some(Estimator::FreeDecay);
            adopted += 1;
        }
        m.free_decay = Some(estimate);
    }
    for (i, estimate) in pruned {
        modes[i].free_decay = Some(estimate);
    }
    for &(lone, slot) in &partners {
        let host = modes[lone].frequency_hz;
        let estimate = FreeDecayEstimate {
            adopted: true,
            ..estimate_of(slot)
        };
        let mode = super::decay_partner::partner_mode(&fit, slot, estimate, input);
        warnings.push(format!(
            "a partner of the mode at {host:.4} Hz, which no other mode of its nodal diameter \
             accompanies, found in the free decays at {:.4} Hz; reported (decay_partner)",
            mode.frequency_hz
        ));
        modes.push(mode);
        adopted += 1;
    }
    if !partners.is_empty() {
        modes.sort_by(|a, b| a.frequency_hz.total_cmp(&b.frequency_hz));
        for m in modes.iter_mut() {
            m.flags.retain(|g| *g != ModeFlag::ClosePair);
        }
        super::merge::flag_close_pairs(modes, input.stage.spectra.resolution_hz());
    }
    let t0 = 1.0 / fsd;
    Some(FreeDecaySummary {
        band_hz: record.edges,
        sample_rate_hz: fsd,
        events_s: record.events.iter().map(|&e| e as f64 * t0).collect(),
        windows_s: record
            .windows
            .iter()
            .map(|&(a, b)| (a as f64 * t0, b as f64 * t0))
            .collect(),
        noise_s,
        modes_in_model: p,
        iterations: fit.iterations,
        converged: fit.converged,
        adopted,
        explained,
        partner_tests,
    })
}

/// What the adoption rules (module docs, step 7) need to know of the fit as a whole.
struct FitQuality {
    /// Fraction of the windows' energy the fitted decays explain.
    explained: f64,
    /// Whether the fit converged.
    converged: bool,
    /// Seconds of record the noise covariance was estimated from.
    noise_s: f64,
}

/// Why the free-decay `estimate` of `m` is not adopted (module docs, step 7); `None` when it
/// is. `target`: whether `m` is a mode the refinement may refine (else it is only in the
/// model, so that the others' sinusoids do not fit its decay).
fn adoption_reason(
    m: &IdentifiedMode,
    target: bool,
    estimate: &FreeDecayEstimate,
    fit: &FitQuality,
    options: &FreeDecayOptions,
) -> Option<String> {
    let allowed = options.max_shift_std * m.frequency_std_hz.unwrap_or(0.01 * m.frequency_hz);
    if !target {
        Some(if refinable(m) {
            format!(
                "fewer than {} periods in a {} s window",
                options.min_cycles, options.window_s
            )
        } else {
            "not a standing structural mode (harmonic or travelling pattern)".to_string()
        })
    } else if m.has(ModeFlag::UnresolvedPartner) {
        Some(
            "its pair partner is not reported (unresolved_partner): a decay of the partner \
             would be missing from the fitted model, beside this mode"
                .to_string(),
        )
    } else if fit.explained < options.min_explained {
        Some(format!(
            "the fitted decays explain {:.0} % of the windows' energy (at least {:.0} % \
             needed): not clean free decays",
            100.0 * fit.explained,
            100.0 * options.min_explained
        ))
    } else if !fit.converged {
        Some(format!(
            "the fit did not converge in {} iterations",
            options.max_iterations
        ))
    } else if estimate.frequency_std_hz.is_none() || estimate.damping_std.is_none() {
        Some(format!(
            "no standard deviation: {:.1} s of record outside the decays for the \
             noise estimate (at least {} s needed)",
            fit.noise_s, options.min_noise_s
        ))
    } else if (estimate.frequency_hz - m.frequency_hz).abs() > allowed {
        Some(format!(
            "{:.4} Hz is more than {} standard deviations from the previous estimate \
             {:.4} Hz",
            estimate.frequency_hz, options.max_shift_std, m.frequency_hz
        ))
    } else if damping_at_bound(estimate.damping_ratio) {
        Some(format!(
            "damping {:.4} at the bound of the fit",
            estimate.damping_ratio
        ))
    } else {
        None
    }
}
