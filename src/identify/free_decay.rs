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

use nalgebra::{DMatrix, DVector};
use realfft::RealFftPlanner;
use realfft::num_complex::Complex64;
use serde::Serialize;

use crate::signal::{FilterBand, butterworth};

use super::decay_partner::{DecayPartnerOptions, PartnerFound, SearchSpace, search_partner};
use super::fdd_stage::ModalStageInput;
use super::flags::ModeFlag;
use super::partners::has_partner_within;
use super::result::{Estimator, IdentifiedMode};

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

/// Energy of all channels per sample, smoothed by a centred moving average of `width`
/// samples.
pub fn smoothed_energy(channels: &[Vec<f64>], width: usize) -> Vec<f64> {
    let n = channels.first().map_or(0, Vec::len);
    let mut e = vec![0.0; n];
    for c in channels {
        for (ei, v) in e.iter_mut().zip(c) {
            *ei += v * v;
        }
    }
    let width = width.clamp(1, n.max(1));
    let mut prefix = Vec::with_capacity(n + 1);
    prefix.push(0.0);
    for v in &e {
        let last = prefix.last().copied().unwrap_or(0.0);
        prefix.push(last + v);
    }
    let half = width / 2;
    (0..n)
        .map(|i| {
            let a = i.saturating_sub(half);
            let b = (i + width - half).min(n);
            (prefix[b] - prefix[a]) / (b - a) as f64
        })
        .collect()
}

/// The samples of the events in `energy` (sample rate `fs`), in time order (module docs,
/// step 2).
pub fn detect_events(energy: &[f64], fs: f64, options: &FreeDecayOptions) -> Vec<usize> {
    let n = energy.len();
    if n == 0 {
        return Vec::new();
    }
    let mut sorted: Vec<f64> = energy.to_vec();
    sorted.sort_by(f64::total_cmp);
    let median = sorted[n / 2];
    if median <= 0.0 {
        return Vec::new();
    }
    let lookback = (options.lookback_s * fs).round() as usize;
    let separation = options.min_separation_s * fs;
    let least_history = (0.5 * fs).round() as usize;
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&a, &b| energy[b].total_cmp(&energy[a]));
    let mut events: Vec<usize> = Vec::new();
    for i in order {
        if energy[i] < options.min_peak_ratio * median {
            break;
        }
        if events.iter().any(|&p| (p.abs_diff(i) as f64) < separation) {
            continue;
        }
        let lo = i.saturating_sub(lookback);
        if i - lo < least_history {
            continue;
        }
        let least = energy[lo..i].iter().copied().fold(f64::INFINITY, f64::min);
        if energy[i] >= options.min_rise * least {
            events.push(i);
        }
    }
    events.sort_unstable();
    events
}

/// The fitted window `[start, end)` of each event, in samples (module docs, step 3); events
/// whose window would be shorter than two seconds are left out.
pub fn decay_windows(
    events: &[usize],
    n: usize,
    fs: f64,
    options: &FreeDecayOptions,
) -> Vec<(usize, usize)> {
    let after = (options.start_after_peak_s * fs).round() as usize;
    let len = (options.window_s * fs).round() as usize;
    let lookback = (options.lookback_s * fs).round() as usize;
    let least = (2.0 * fs).round() as usize;
    events
        .iter()
        .enumerate()
        .filter_map(|(i, &p)| {
            let start = p + after;
            let next = events.get(i + 1).map_or(n, |&q| q.saturating_sub(lookback));
            let end = (start + len).min(next).min(n);
            (end > start && end - start >= least).then_some((start, end))
        })
        .collect()
}

/// A converged (or stopped) fit of damped sinusoids to the windows.
#[derive(Debug, Clone)]
pub struct DecayFit {
    /// Undamped natural frequencies, Hz.
    pub frequency_hz: Vec<f64>,
    /// Damping ratios.
    pub damping_ratio: Vec<f64>,
    /// Per window: the Jacobian of the projected residual, rows `(t, channel)` with the
    /// channel fastest, columns the frequencies then the damping ratios.
    pub jacobians: Vec<DMatrix<f64>>,
    /// Per window: the amplitudes, rows `(mode, cos | sin)`, columns the channels.
    pub amplitudes: Vec<DMatrix<f64>>,
    /// Sum of squared residuals.
    pub cost: f64,
    /// Iterations taken.
    pub iterations: usize,
    /// Whether the last step was below the tolerance (else the iteration limit stopped it).
    pub converged: bool,
}

impl DecayFit {
    /// The fitted poles as damped sinusoids (the design's columns).
    pub(crate) fn sinusoids(&self) -> Vec<DampedSinusoid> {
        self.frequency_hz
            .iter()
            .zip(&self.damping_ratio)
            .map(|(&f, &z)| DampedSinusoid::new(f, z))
            .collect()
    }
}

/// `exp(-sigma t) cos(w_d t)`, `exp(-sigma t) sin(w_d t)` and the rates of the mode
/// `(f, zeta)`: `sigma`, `w_d`, and their derivatives by `f` and by `zeta`.
pub(crate) struct DampedSinusoid {
    sigma: f64,
    wd: f64,
    /// `(d sigma / d f, d w_d / d f)`.
    by_f: (f64, f64),
    /// `(d sigma / d zeta, d w_d / d zeta)`.
    by_zeta: (f64, f64),
}

impl DampedSinusoid {
    pub(crate) fn new(f: f64, zeta: f64) -> Self {
        let w = std::f64::consts::TAU * f;
        let root = (1.0 - zeta * zeta).max(1e-12).sqrt();
        Self {
            sigma: zeta * w,
            wd: w * root,
            by_f: (std::f64::consts::TAU * zeta, std::f64::consts::TAU * root),
            by_zeta: (w, -w * zeta / root),
        }
    }
}

/// The design matrix of one window: `m` samples at `fs`, two columns per mode.
pub(crate) fn design(m: usize, fs: f64, modes: &[DampedSinusoid]) -> DMatrix<f64> {
    let mut a = DMatrix::zeros(m, 2 * modes.len());
    for (k, d) in modes.iter().enumerate() {
        // The recurrence of a rotation keeps the columns exact to rounding and avoids
        // 2 m transcendental calls per mode.
        let dt = 1.0 / fs;
        let (decay, (s, c)) = ((-d.sigma * dt).exp(), (d.wd * dt).sin_cos());
        let (mut re, mut im) = (1.0, 0.0);
        for i in 0..m {
            a[(i, 2 * k)] = re;
            a[(i, 2 * k + 1)] = im;
            let (nre, nim) = (decay * (re * c - im * s), decay * (re * s + im * c));
            re = nre;
            im = nim;
        }
    }
    a
}

/// One evaluation of the projected residual: its cost, and per window the Jacobian, the
/// amplitudes and the residual (flattened in the Jacobian's row order).
struct Evaluation {
    cost: f64,
    jacobians: Vec<DMatrix<f64>>,
    amplitudes: Vec<DMatrix<f64>>,
    residuals: Vec<DVector<f64>>,
}

fn evaluate(windows: &[DMatrix<f64>], fs: f64, f: &[f64], zeta: &[f64]) -> Option<Evaluation> {
    let k = f.len();
    let modes: Vec<DampedSinusoid> = f
        .iter()
        .zip(zeta)
        .map(|(&f, &z)| DampedSinusoid::new(f, z))
        .collect();
    let mut out = Evaluation {
        cost: 0.0,
        jacobians: Vec::new(),
        amplitudes: Vec::new(),
        residuals: Vec::new(),
    };
    for y in windows {
        let m = y.nrows();
        let s = y.ncols();
        let a = design(m, fs, &modes);
        let svd = a.clone().svd(true, true);
        let u = svd.u.as_ref()?;
        let smax = svd.singular_values.max();
        let tol = smax * 1e-10;
        let rank: Vec<usize> = (0..svd.singular_values.len())
            .filter(|&i| svd.singular_values[i] > tol)
            .collect();
        let ur = u.select_columns(&rank);
        let coef = svd.solve(y, tol).ok()?;
        let proj = &ur * (ur.transpose() * y);
        let r = y - proj;
        out.cost += r.norm_squared();
        let t: Vec<f64> = (0..m).map(|i| i as f64 / fs).collect();
        // dA/dtheta for each parameter's mode columns times their amplitudes, all parameters
        // side by side (columns `col * s + channel`), projected off the design's range in
        // one product.
        let mut dd = DMatrix::zeros(m, 2 * k * s);
        for (mode, d) in modes.iter().enumerate() {
            for (col, (ds, dwd)) in [(mode, d.by_f), (k + mode, d.by_zeta)] {
                for i in 0..m {
                    let (ti, cr, ci) = (t[i], a[(i, 2 * mode)], a[(i, 2 * mode + 1)]);
                    let dcos = -ti * (ds * cr + dwd * ci);
                    let dsin = ti * (dwd * cr - ds * ci);
                    for ch in 0..s {
                        dd[(i, col * s + ch)] =
                            dcos * coef[(2 * mode, ch)] + dsin * coef[(2 * mode + 1, ch)];
                    }
                }
            }
        }
        let perp = &dd - &ur * (ur.transpose() * &dd);
        let mut jac = DMatrix::zeros(m * s, 2 * k);
        for col in 0..2 * k {
            for i in 0..m {
                for ch in 0..s {
                    jac[(i * s + ch, col)] = -perp[(i, col * s + ch)];
                }
            }
        }
        out.jacobians.push(jac);
        out.amplitudes.push(coef);
        // Rows (t, channel) with the channel fastest, as the Jacobian's.
        out.residuals
            .push(DVector::from_iterator(m * s, r.transpose().iter().copied()));
    }
    Some(out)
}

/// Fits damped sinusoids with common poles to `windows` (each `samples x channels`, at
/// `fs`), starting from `init` `(frequency Hz, damping ratio)` (module docs, step 4). The
/// frequencies are kept within 10 % of their start, the damping ratios in `[1e-4, 0.3]`.
/// `None` when the least-squares problem cannot be solved at the start.
pub fn fit_free_decays(
    windows: &[DMatrix<f64>],
    fs: f64,
    init: &[(f64, f64)],
    max_iterations: usize,
) -> Option<DecayFit> {
    fit_free_decays_unless(windows, fs, init, max_iterations, |_, _| false)
}

/// [`fit_free_decays`], abandoned (`None`) as soon as an accepted step's frequencies and
/// damping ratios satisfy `hopeless` (a candidate pole that reached a bound cannot pass the
/// partner search's checks, and iterating it to the limit costs most of the search).
pub(crate) fn fit_free_decays_unless<H>(
    windows: &[DMatrix<f64>],
    fs: f64,
    init: &[(f64, f64)],
    max_iterations: usize,
    hopeless: H,
) -> Option<DecayFit>
where
    H: Fn(&[f64], &[f64]) -> bool,
{
    let k = init.len();
    if k == 0 || windows.is_empty() {
        return None;
    }
    let clamp = |x: &mut [f64]| {
        for (i, v) in x.iter_mut().enumerate() {
            *v = if i < k {
                v.clamp(
                    (1.0 - FREQUENCY_REACH) * init[i].0,
                    (1.0 + FREQUENCY_REACH) * init[i].0,
                )
            } else {
                v.clamp(DAMPING_BOUNDS.0, DAMPING_BOUNDS.1)
            };
        }
    };
    let mut x: Vec<f64> = init
        .iter()
        .map(|m| m.0)
        .chain(init.iter().map(|m| m.1))
        .collect();
    clamp(&mut x);
    let mut current = evaluate(windows, fs, &x[..k], &x[k..])?;
    let mut lambda = 1e-3;
    let mut converged = false;
    let mut iterations = 0;
    while iterations < max_iterations {
        iterations += 1;
        // Normal equations of the stacked windows.
        let p = 2 * k;
        let mut h = DMatrix::<f64>::zeros(p, p);
        let mut g = DVector::<f64>::zeros(p);
        for (j, r) in current.jacobians.iter().zip(&current.residuals) {
            h += j.transpose() * j;
            g += j.transpose() * r;
        }
        let mut accepted = false;
        for _ in 0..12 {
            let mut damped = h.clone();
            for i in 0..p {
                damped[(i, i)] += lambda * h[(i, i)].max(1e-300);
            }
            let Some(step) = damped.cholesky().map(|c| c.solve(&(-&g))) else {
                lambda *= 10.0;
                continue;
            };
            let mut trial: Vec<f64> = x.iter().zip(step.iter()).map(|(a, b)| a + b).collect();
            clamp(&mut trial);
            let Some(eval) = evaluate(windows, fs, &trial[..k], &trial[k..]) else {
                lambda *= 10.0;
                continue;
            };
            if eval.cost <= current.cost {
                let moved = trial
                    .iter()
                    .zip(&x)
                    .enumerate()
                    .map(|(i, (a, b))| {
                        let scale = if i < k { x[i] * 1e-9 } else { 1e-9 };
                        (a - b).abs() / scale
                    })
                    .fold(0.0, f64::max);
                let small_gain = current.cost - eval.cost <= 1e-12 * current.cost;
                if hopeless(&trial[..k], &trial[k..]) {
                    return None;
                }
                x = trial;
                current = eval;
                lambda = (lambda / 10.0).max(1e-12);
                accepted = true;
                if moved <= 1.0 || small_gain {
                    converged = true;
                }
                break;
            }
            lambda *= 10.0;
        }
        if !accepted {
            // No step lowers the cost: a minimum to the precision of the evaluation.
            converged = true;
        }
        if converged {
            break;
        }
    }
    Some(DecayFit {
        frequency_hz: x[..k].to_vec(),
        damping_ratio: x[k..].to_vec(),
        jacobians: current.jacobians,
        amplitudes: current.amplitudes,
        cost: current.cost,
        iterations,
        converged,
    })
}

/// Cross-covariance functions `C_ab(l) = mean_t x_a(t) x_b(t + l)` for `l = 0..=max_lag` of
/// the channels `x` over the samples where `mask` is true (each lag averaged over its pairs
/// of kept samples). Indexed `[l][a * channels + b]`.
pub fn masked_cross_covariance(x: &[Vec<f64>], mask: &[bool], max_lag: usize) -> Vec<Vec<f64>> {
    let s = x.len();
    let n = mask.len();
    let mut out = vec![vec![0.0; s * s]; max_lag + 1];
    if n == 0 || s == 0 {
        return out;
    }
    let size = (n + max_lag + 1).next_power_of_two();
    let mut planner = RealFftPlanner::<f64>::new();
    let r2c = planner.plan_fft_forward(size);
    let c2r = planner.plan_fft_inverse(size);
    let spectrum = |v: &mut Vec<f64>| -> Vec<Complex64> {
        let mut out = r2c.make_output_vec();
        // The lengths match the plan, so the transform cannot fail.
        let _ = r2c.process(v, &mut out);
        out
    };
    let kept: Vec<f64> = mask.iter().map(|&m| f64::from(u8::from(m))).collect();
    let mut padded_mask = kept.clone();
    padded_mask.resize(size, 0.0);
    let mask_spec = spectrum(&mut padded_mask);
    let specs: Vec<Vec<Complex64>> = x
        .iter()
        .map(|c| {
            let mut v: Vec<f64> = c.iter().zip(&kept).map(|(a, m)| a * m).collect();
            v.resize(size, 0.0);
            spectrum(&mut v)
        })
        .collect();
    let correlate = |a: &[Complex64], b: &[Complex64]| -> Vec<f64> {
        let mut prod: Vec<Complex64> = a.iter().zip(b).map(|(p, q)| p.conj() * q).collect();
        // A real inverse transform needs real end points; they are, up to rounding.
        if let Some(first) = prod.first_mut() {
            first.im = 0.0;
        }
        if let Some(last) = prod.last_mut() {
            last.im = 0.0;
        }
        let mut out = c2r.make_output_vec();
        let _ = c2r.process(&mut prod, &mut out);
        out
    };
    let counts = correlate(&mask_spec, &mask_spec);
    for a in 0..s {
        for b in 0..s {
            let c = correlate(&specs[a], &specs[b]);
            for (l, row) in out.iter_mut().enumerate() {
                let pairs = (counts[l] / size as f64).round();
                row[a * s + b] = if pairs >= 1.0 {
                    c[l] / size as f64 / pairs
                } else {
                    0.0
                };
            }
        }
    }
    out
}

/// The sandwich covariance of the fitted parameters (module docs, step 5): `jacobians` per
/// window as in [`DecayFit`], `noise` the cross-covariance functions of
/// [`masked_cross_covariance`] over `channels`, tapered by Bartlett weights over its lags.
/// `None` when `J^T J` is singular.
pub fn sandwich_covariance(
    jacobians: &[DMatrix<f64>],
    noise: &[Vec<f64>],
    channels: usize,
) -> Option<DMatrix<f64>> {
    let p = jacobians.first()?.ncols();
    let s = channels;
    let lags = noise.len().saturating_sub(1);
    let mut h = DMatrix::<f64>::zeros(p, p);
    let mut omega = DMatrix::<f64>::zeros(p, p);
    let mut planner = RealFftPlanner::<f64>::new();
    for j in jacobians {
        h += j.transpose() * j;
        let m = j.nrows() / s;
        let size = (m + lags + 1).next_power_of_two();
        let r2c = planner.plan_fft_forward(size);
        let bins = size / 2 + 1;
        // Spectra of the Jacobian columns per channel: jhat[(a * p + i)][k].
        let mut jhat: Vec<Vec<Complex64>> = Vec::with_capacity(s * p);
        for a in 0..s {
            for i in 0..p {
                let mut v: Vec<f64> = (0..m).map(|t| j[(t * s + a, i)]).collect();
                v.resize(size, 0.0);
                let mut out = r2c.make_output_vec();
                let _ = r2c.process(&mut v, &mut out);
                jhat.push(out);
            }
        }
        // Tapered noise covariance as a two-sided sequence per channel pair.
        let mut chat: Vec<Vec<Complex64>> = Vec::with_capacity(s * s);
        for a in 0..s {
            for b in 0..s {
                let mut v = vec![0.0; size];
                for (l, row) in noise.iter().enumerate() {
                    let w = 1.0 - l as f64 / (lags + 1) as f64;
                    if l == 0 {
                        v[0] = row[a * s + b];
                    } else {
                        v[l] = w * row[a * s + b];
                        v[size - l] = w * row[b * s + a];
                    }
                }
                let mut out = r2c.make_output_vec();
                let _ = r2c.process(&mut v, &mut out);
                chat.push(out);
            }
        }
        // Omega_ij = (1 / N) sum_k sum_ab jhat_ai(k) chat_ab(k) conj(jhat_bj(k)); the bins
        // above N / 2 are the conjugates of those below.
        let mut v = vec![Complex64::new(0.0, 0.0); s * p];
        for k in 0..bins {
            // `size` is a power of two: bin `size / 2` is real.
            let weight = if k == 0 || k == bins - 1 { 1.0 } else { 2.0 };
            for b in 0..s {
                for i in 0..p {
                    let mut acc = Complex64::new(0.0, 0.0);
                    for a in 0..s {
                        acc += jhat[a * p + i][k] * chat[a * s + b][k];
                    }
                    v[b * p + i] = acc;
                }
            }
            for i in 0..p {
                for jj in i..p {
                    let mut acc = 0.0;
                    for b in 0..s {
                        acc += (v[b * p + i] * jhat[b * p + jj][k].conj()).re;
                    }
                    omega[(i, jj)] += weight * acc / size as f64;
                }
            }
        }
    }
    for i in 0..p {
        for jj in 0..i {
            omega[(i, jj)] = omega[(jj, i)];
        }
    }
    let hinv = h.try_inverse()?;
    Some(&hinv * omega * &hinv)
}

/// Whether a reported mode is refined: a standing structural mode (not a harmonic, not a
/// travelling pattern).
fn refinable(m: &IdentifiedMode) -> bool {
    !m.has(ModeFlag::Harmonic) && !m.has(ModeFlag::ComplexShape) && m.damping_ratio.is_some()
}

/// The noise of the sandwich (module docs, step 5): the cross-covariance functions of the
/// record `y` outside the windows and the forced intervals, each window's fitted decay
/// extrapolated up to the next event's forced interval and subtracted, with the seconds of
/// record they come from. `None` when fewer than [`FreeDecayOptions::min_noise_s`] remain.
fn decay_noise(
    y: &[Vec<f64>],
    events: &[usize],
    windows: &[(usize, usize)],
    fit: &DecayFit,
    fsd: f64,
    options: &FreeDecayOptions,
) -> (Option<Vec<Vec<f64>>>, f64) {
    let n = y.first().map_or(0, Vec::len);
    let lookback = (options.lookback_s * fsd).round() as usize;
    let after = (options.start_after_peak_s * fsd).round() as usize;
    let mut remainder = y.to_vec();
    let mut mask = vec![true; n];
    let sinusoids = fit.sinusoids();
    for (w, &(a, b)) in windows.iter().enumerate() {
        // The window starts after its own event's peak: the first event after its start is
        // the next one.
        let next = events
            .iter()
            .find(|&&e| e > a)
            .map_or(n, |&e| e.saturating_sub(lookback))
            .max(b);
        let ext = design(next - a, fsd, &sinusoids) * &fit.amplitudes[w];
        for (c, rc) in remainder.iter_mut().enumerate() {
            for t in a..next {
                rc[t] -= ext[(t - a, c)];
            }
        }
        mask[a..b].iter_mut().for_each(|v| *v = false);
    }
    for &e in events {
        let lo = e.saturating_sub(lookback);
        let hi = (e + after).min(n);
        mask[lo..hi].iter_mut().for_each(|v| *v = false);
    }
    let noise_samples = mask.iter().filter(|&&v| v).count();
    let noise_s = noise_samples as f64 / fsd;
    let lags = (options.noise_lag_s * fsd).round() as usize;
    let noise = (noise_s >= options.min_noise_s && noise_samples > 2 * lags)
        .then(|| masked_cross_covariance(&remainder, &mask, lags));
    (noise, noise_s)
}

/// [`fit_free_decays`] of the model `init`, fitted again without the modes whose decay
/// the windows do not hold. Such a mode (mostly a spurious or barely excited SSI pole) has
/// its pole driven to a bound, and the fit then stops without converging, which would cost
/// every other mode its free-decay estimate (measured on the random suite: 8 of 576 records
/// lost all their free-decay estimates this way, their SSI-only modes up to 1.2 % off).
pub(crate) fn fit_supported_decays(
    windows: &[DMatrix<f64>],
    fs: f64,
    init: &[(f64, f64)],
    max_iterations: usize,
) -> Option<SupportedFit> {
    let mut kept: Vec<usize> = (0..init.len()).collect();
    let mut model = init.to_vec();
    let mut removed = Vec::new();
    let mut fit = fit_free_decays(windows, fs, &model, max_iterations)?;
    while !fit.converged {
        let pinned = poles_at_bounds(&fit, &model);
        if pinned.is_empty() || pinned.len() == model.len() {
            break;
        }
        let smaller: Vec<(f64, f64)> = (0..model.len())
            .filter(|i| !pinned.contains(i))
            .map(|i| model[i])
            .collect();
        let Some(next) = fit_free_decays(windows, fs, &smaller, max_iterations) else {
            break;
        };
        for &slot in pinned.iter().rev() {
            removed.push((
                kept.remove(slot),
                (fit.frequency_hz[slot], fit.damping_ratio[slot]),
            ));
        }
        (model, fit) = (smaller, next);
    }
    removed.sort_by_key(|r| r.0);
    Some(SupportedFit { fit, kept, removed })
}

/// The result of [`fit_supported_decays`].
pub(crate) struct SupportedFit {
    /// The fit of the modes kept.
    pub fit: DecayFit,
    /// The slots of the initial model it keeps, in order.
    pub kept: Vec<usize>,
    /// The slots taken out, with the pole `(Hz, damping ratio)` each had then.
    pub removed: Vec<(usize, (f64, f64))>,
}

/// Damping ratios [`fit_free_decays`] keeps its poles within.
pub(crate) const DAMPING_BOUNDS: (f64, f64) = (1e-4, 0.3);
/// How far (relative) [`fit_free_decays`] lets a frequency move from its start.
pub(crate) const FREQUENCY_REACH: f64 = 0.1;
/// Relative distance from a bound within which a pole counts as stopped by it.
const AT_BOUND: f64 = 1e-6;

/// Whether a damping ratio is at one of [`DAMPING_BOUNDS`].
pub(crate) fn damping_at_bound(zeta: f64) -> bool {
    zeta <= DAMPING_BOUNDS.0 * (1.0 + AT_BOUND) || zeta >= DAMPING_BOUNDS.1 * (1.0 - AT_BOUND)
}

/// Whether the pole `(f, zeta)` of a fit started at `f0` Hz ended on a bound of
/// [`fit_free_decays`] (a pole pressed against a bound is fitting something the model
/// cannot place).
pub(crate) fn pole_at_bound(f: f64, zeta: f64, f0: f64) -> bool {
    damping_at_bound(zeta)
        || f <= (1.0 - FREQUENCY_REACH) * f0 * (1.0 + AT_BOUND)
        || f >= (1.0 + FREQUENCY_REACH) * f0 * (1.0 - AT_BOUND)
}

/// The slots of `fit` whose pole ended on a bound ([`pole_at_bound`], from `init`).
fn poles_at_bounds(fit: &DecayFit, init: &[(f64, f64)]) -> Vec<usize> {
    (0..init.len())
        .filter(|&i| pole_at_bound(fit.frequency_hz[i], fit.damping_ratio[i], init[i].0))
        .collect()
}

/// The poles `(frequency Hz, damping ratio)` of a fit.
fn poles_of(fit: &DecayFit) -> Vec<(f64, f64)> {
    fit.frequency_hz
        .iter()
        .copied()
        .zip(fit.damping_ratio.iter().copied())
        .collect()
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

/// The lone pair modes among `in_model` (module docs of [`super::decay_partner`]): standing
/// modes with `n >= 1` nodal diameters, enough periods in a window, and no other standing
/// mode of that nodal diameter within `window_rel`.
fn lone_pair_modes(
    modes: &[IdentifiedMode],
    in_model: &[usize],
    targets: &[usize],
    window_rel: f64,
) -> Vec<usize> {
    let keys: Vec<(f64, Option<usize>)> = modes
        .iter()
        .map(|m| {
            let n = m.nodal.as_ref().and_then(|c| c.nodal_diameter);
            (m.frequency_hz, n.filter(|_| refinable(m)))
        })
        .collect();
    (0..in_model.len())
        .filter(|&slot| {
            let i = in_model[slot];
            keys[i].1.is_some_and(|n| n >= 1)
                && targets.contains(&i)
                && !has_partner_within(&keys, i, window_rel)
        })
        .collect()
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
    let filter = butterworth(
        4,
        FilterBand::BandPass {
            low_hz: edges.0,
            high_hz: edges.1,
        },
        fs,
    )
    .ok()?;
    let step = ((fs / (4.0 * edges.1)).floor() as usize).max(1);
    let fsd = fs / step as f64;
    let filtered = filter.filtfilt_many(input.chans);
    let y: Vec<Vec<f64>> = filtered
        .iter()
        .map(|c| c.iter().step_by(step).copied().collect())
        .collect();
    let n = y.first().map_or(0, Vec::len);
    let energy = smoothed_energy(&y, (options.smoothing_s * fsd).round() as usize);
    let events = detect_events(&energy, fsd, options);
    let windows = decay_windows(&events, n, fsd, options);
    if windows.is_empty() {
        return None;
    }
    let s = y.len();
    let blocks: Vec<DMatrix<f64>> = windows
        .iter()
        .map(|&(a, b)| DMatrix::from_fn(b - a, s, |t, c| y[c][a + t]))
        .collect();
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
    } = fit_supported_decays(&blocks, fsd, &init, options.max_iterations)?;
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
    let total: f64 = blocks.iter().map(|b| b.norm_squared()).sum();
    let explained_by = |fit: &DecayFit| {
        if total > 0.0 {
            1.0 - fit.cost / total
        } else {
            0.0
        }
    };
    let (mut noise, mut noise_s) = decay_noise(&y, &events, &windows, &fit, fsd, options);

    // Partners of lone pair modes, searched in the decays (module docs of decay_partner).
    let mut partner_tests = Vec::new();
    // (lone mode's index in `modes`, the partner's slot in the fit)
    let mut partners: Vec<(usize, usize)> = Vec::new();
    if let (Some(search), Some(noise_now)) = (options.partner.as_ref(), noise.as_ref())
        && fit.converged
        && explained_by(&fit) >= options.min_explained
    {
        let gap = search.min_separation_cells / options.window_s;
        // The test's windows start later (module docs of decay_partner): the same model
        // fitted to them first.
        let test_options = FreeDecayOptions {
            start_after_peak_s: search.start_after_peak_s,
            ..options.clone()
        };
        let test_blocks: Vec<DMatrix<f64>> = decay_windows(&events, n, fsd, &test_options)
            .iter()
            .map(|&(a, b)| DMatrix::from_fn(b - a, s, |t, c| y[c][a + t]))
            .collect();
        let mut test_fit = (test_blocks.len() == blocks.len())
            .then(|| fit_free_decays(&test_blocks, fsd, &poles_of(&fit), options.max_iterations))
            .flatten()
            .filter(|f| f.converged);
        for slot in lone_pair_modes(modes, &in_model, &targets, search.window_rel) {
            let Some(base) = test_fit.as_ref() else {
                break;
            };
            let f = modes[in_model[slot]].frequency_hz;
            let range = (
                (f / (1.0 + search.window_rel)).max(edges.0),
                (f * (1.0 + search.window_rel)).min(edges.1),
            );
            let space = SearchSpace {
                range_hz: range,
                gap_hz: gap,
                window_s: options.window_s,
            };
            let found: Option<PartnerFound> = search_partner(
                &test_blocks,
                fsd,
                base,
                &space,
                noise_now,
                options.max_iterations,
            );
            // A partner has its lone mode's nodal diameter.
            let diameter = modes[in_model[slot]]
                .nodal
                .as_ref()
                .and_then(|c| c.nodal_diameter);
            // The enlarged model fitted again to the refinement's windows, from the test's
            // poles; its new pole must stay clear of the others there too.
            let clear = |e: &DecayFit| {
                let last = e.frequency_hz.len() - 1;
                let (fp, zp) = (e.frequency_hz[last], e.damping_ratio[last]);
                e.converged
                    && !damping_at_bound(zp)
                    && e.frequency_hz[..last]
                        .iter()
                        .zip(&e.damping_ratio[..last])
                        .all(|(q, z)| (q - fp).abs() >= gap.max(zp * fp + z * q))
            };
            let verdict: Result<DecayFit, String> = match found.as_ref() {
                None => Err(
                    "no candidate: no fit from the scan's starts passed its checks \
                             (bounds, separation, the other poles in place)"
                        .to_string(),
                ),
                Some(p) if p.false_alarm > search.false_alarm => Err(format!(
                    "false-alarm probability {:.2e} above the level {}",
                    p.false_alarm, search.false_alarm
                )),
                Some(p) => {
                    match fit_free_decays(&blocks, fsd, &poles_of(&p.fit), options.max_iterations) {
                        Some(e) if clear(&e) => {
                            let last = e.frequency_hz.len() - 1;
                            let got = super::decay_partner::partner_diameter(&e, last, input);
                            if got == diameter {
                                Ok(e)
                            } else {
                                Err(format!(
                                    "its shape is not a standing mode of the lone mode's nodal \
                                     diameter ({})",
                                    got.map_or("none".to_string(), |n| format!("n = {n}"))
                                ))
                            }
                        }
                        _ => Err("the enlarged model fitted to the refinement's windows did \
                                  not converge or its new pole came too close to another"
                            .to_string()),
                    }
                }
            };
            let last = |v: &[f64]| v.last().copied();
            partner_tests.push(PartnerTest {
                lone_mode_hz: f,
                range_hz: range,
                candidate_hz: found.as_ref().and_then(|p| last(&p.fit.frequency_hz)),
                candidate_damping: found.as_ref().and_then(|p| last(&p.fit.damping_ratio)),
                statistic: found.as_ref().map(|p| p.statistic),
                dof: found.as_ref().map(|p| p.dof),
                false_alarm: found.as_ref().map(|p| p.false_alarm),
                kept: verdict.is_ok(),
                reason: verdict.as_ref().err().cloned(),
            });
            if let (Ok(full), Some(p)) = (verdict, found) {
                partners.push((in_model[slot], full.frequency_hz.len() - 1));
                fit = full;
                test_fit = Some(p.fit);
            }
        }
        if !partners.is_empty() {
            (noise, noise_s) = decay_noise(&y, &events, &windows, &fit, fsd, options);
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

    let mut adopted = 0;
    for (slot, &i) in in_model.iter().enumerate() {
        let m = &mut modes[i];
        let (f, zeta) = (fit.frequency_hz[slot], fit.damping_ratio[slot]);
        let (f_std, z_std) = (std(slot), std(p + slot));
        let allowed = options.max_shift_std * m.frequency_std_hz.unwrap_or(0.01 * m.frequency_hz);
        let reason = if !targets.contains(&i) {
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
        } else if explained < options.min_explained {
            Some(format!(
                "the fitted decays explain {:.0} % of the windows' energy (at least {:.0} % \
                 needed): not clean free decays",
                100.0 * explained,
                100.0 * options.min_explained
            ))
        } else if !fit.converged {
            Some(format!(
                "the fit did not converge in {} iterations",
                options.max_iterations
            ))
        } else if f_std.is_none() || z_std.is_none() {
            Some(format!(
                "no standard deviation: {noise_s:.1} s of record outside the decays for the \
                 noise estimate (at least {} s needed)",
                options.min_noise_s
            ))
        } else if (f - m.frequency_hz).abs() > allowed {
            Some(format!(
                "{:.4} Hz is more than {} standard deviations from the previous estimate \
                 {:.4} Hz",
                f, options.max_shift_std, m.frequency_hz
            ))
        } else if damping_at_bound(zeta) {
            Some(format!("damping {zeta:.4} at the bound of the fit"))
        } else {
            None
        };
        let take = reason.is_none();
        if take {
            m.frequency_hz = f;
            m.frequency_std_hz = f_std;
            m.frequency_estimator = Estimator::FreeDecay;
            m.damping_ratio = Some(zeta);
            m.damping_std = z_std;
            m.damping_estimator = Some(Estimator::FreeDecay);
            adopted += 1;
        }
        m.free_decay = Some(FreeDecayEstimate {
            frequency_hz: f,
            frequency_std_hz: f_std,
            damping_ratio: zeta,
            damping_std: z_std,
            adopted: take,
            reason,
        });
    }
    for (i, estimate) in pruned {
        modes[i].free_decay = Some(estimate);
    }
    for &(lone, slot) in &partners {
        let host = modes[lone].frequency_hz;
        let estimate = FreeDecayEstimate {
            frequency_hz: fit.frequency_hz[slot],
            frequency_std_hz: std(slot),
            damping_ratio: fit.damping_ratio[slot],
            damping_std: std(p + slot),
            adopted: true,
            reason: None,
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
        band_hz: edges,
        sample_rate_hz: fsd,
        events_s: events.iter().map(|&e| e as f64 * t0).collect(),
        windows_s: windows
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

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::synth::prng::Xoshiro256PlusPlus;

    /// White noise through a lightly damped oscillator at `f` Hz with damping `zeta` (the
    /// ambient response of a mode), `n` samples at `fs` after 2000 of warm-up, scaled to RMS
    /// `sigma`.
    pub(crate) fn narrow_band_noise(
        rng: &mut Xoshiro256PlusPlus,
        n: usize,
        fs: f64,
        (f, zeta): (f64, f64),
        sigma: f64,
    ) -> Vec<f64> {
        let (w, dt) = (std::f64::consts::TAU * f, 1.0 / fs);
        let r = (-zeta * w * dt).exp();
        let (a1, a2) = (2.0 * r * (w * dt).cos(), -r * r);
        let mut y = vec![0.0; n + 2000];
        for i in 2..y.len() {
            y[i] = a1 * y[i - 1] + a2 * y[i - 2] + rng.standard_normal();
        }
        let tail = &y[2000..];
        let rms = (tail.iter().map(|v| v * v).sum::<f64>() / n as f64).sqrt();
        tail.iter().map(|v| sigma * v / rms).collect()
    }

    /// `sum_k exp(-zeta w t) (a cos(w_d t) + b sin(w_d t))` at `m` samples of `fs`.
    pub(crate) fn decay(m: usize, fs: f64, modes: &[(f64, f64, f64, f64)]) -> Vec<f64> {
        (0..m)
            .map(|i| {
                let t = i as f64 / fs;
                modes
                    .iter()
                    .map(|&(f, z, a, b)| {
                        let w = std::f64::consts::TAU * f;
                        let wd = w * (1.0 - z * z).sqrt();
                        (-z * w * t).exp() * (a * (wd * t).cos() + b * (wd * t).sin())
                    })
                    .sum()
            })
            .collect()
    }

    /// Two windows (two events with other amplitudes) of 154 samples at `fs`, three
    /// channels, each the decays of the two poles `truth` plus `noise(samples)`.
    fn two_decay_windows(
        fs: f64,
        truth: [(f64, f64); 2],
        mut noise: impl FnMut(usize) -> Vec<f64>,
    ) -> Vec<DMatrix<f64>> {
        let m = 154;
        [(1.0, -0.4), (0.3, 0.8)]
            .iter()
            .map(|&(g1, g2)| {
                let chans: Vec<Vec<f64>> = [(1.0, 0.5), (-0.7, 1.0), (0.2, -0.9)]
                    .iter()
                    .map(|&(p1, p2)| {
                        let clean = decay(
                            m,
                            fs,
                            &[
                                (truth[0].0, truth[0].1, g1 * p1, 0.3 * g1 * p1),
                                (truth[1].0, truth[1].1, g2 * p2, -0.5 * g2 * p2),
                            ],
                        );
                        clean.iter().zip(noise(m)).map(|(a, b)| a + b).collect()
                    })
                    .collect();
                DMatrix::from_fn(m, 3, |t, c| chans[c][t])
            })
            .collect()
    }

    #[test]
    fn the_design_columns_are_the_damped_sinusoids() {
        let (fs, f, z) = (32.0, 2.2, 0.015);
        let a = design(200, fs, &[DampedSinusoid::new(f, z)]);
        let cos = decay(200, fs, &[(f, z, 1.0, 0.0)]);
        let sin = decay(200, fs, &[(f, z, 0.0, 1.0)]);
        for i in 0..200 {
            assert!((a[(i, 0)] - cos[i]).abs() < 1e-12);
            assert!((a[(i, 1)] - sin[i]).abs() < 1e-12);
        }
    }

    #[test]
    fn noise_free_decays_give_their_poles_to_rounding() {
        // Two modes, two windows (two events with other amplitudes), three channels; the
        // start is 1 % off in frequency and 30 % in damping.
        let fs = 25.6;
        let truth = [(1.6, 0.02), (2.2, 0.012)];
        let windows = two_decay_windows(fs, truth, |_| vec![0.0; 154]);
        let init = [(1.616, 0.026), (2.178, 0.0084)];
        let fit = fit_free_decays(&windows, fs, &init, 60).expect("a fit");
        assert!(fit.converged, "{} iterations", fit.iterations);
        for (k, (f, z)) in truth.iter().enumerate() {
            assert!(
                (fit.frequency_hz[k] / f - 1.0).abs() < 1e-9,
                "{:?}",
                fit.frequency_hz
            );
            assert!(
                (fit.damping_ratio[k] / z - 1.0).abs() < 1e-7,
                "{:?}",
                fit.damping_ratio
            );
        }
        assert!(fit.cost < 1e-20, "{}", fit.cost);
    }

    /// The standard deviations of the sandwich against the spread of the estimates over
    /// independent noise draws (an estimate of the estimator's own scatter, not a model of
    /// it): white noise, and noise as narrow-band as the ambient response under a decay.
    fn monte_carlo_against_reported(narrow_band: bool) -> (f64, f64) {
        let (fs, f, z, m) = (25.6, 2.0, 0.015, 154);
        let clean = decay(m, fs, &[(f, z, 1.0, 0.4)]);
        let sigma = 0.05;
        let runs = 200;
        // Lags over the whole window, as `noise_lag_s = window_s` does.
        let lags = m;
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(11);
        // Narrow band: white noise through a lightly damped oscillator at 2.1 Hz (the
        // ambient response of a neighbouring mode), scaled to the same RMS.
        let draw = |rng: &mut Xoshiro256PlusPlus, n: usize| -> Vec<f64> {
            if narrow_band {
                narrow_band_noise(rng, n, fs, (2.1, 0.01), sigma)
            } else {
                (0..n).map(|_| sigma * rng.standard_normal()).collect()
            }
        };
        let (mut estimates, mut reported) = (Vec::new(), Vec::new());
        for _ in 0..runs {
            let noise = draw(&mut rng, m);
            let y: Vec<f64> = clean.iter().zip(&noise).map(|(a, b)| a + b).collect();
            let window = DMatrix::from_fn(m, 1, |t, _| y[t]);
            let fit = fit_free_decays(&[window], fs, &[(2.01, 0.02)], 60).expect("a fit");
            // The noise covariance from a separate stretch of noise alone, as outside the
            // windows of a record.
            let stretch = draw(&mut rng, 2000);
            let noise_cov = masked_cross_covariance(&[stretch], &[true; 2000], lags);
            let v = sandwich_covariance(&fit.jacobians, &noise_cov, 1).expect("a covariance");
            estimates.push(fit.frequency_hz[0]);
            reported.push(v[(0, 0)].sqrt());
        }
        let mean = estimates.iter().sum::<f64>() / runs as f64;
        let spread =
            (estimates.iter().map(|e| (e - mean).powi(2)).sum::<f64>() / (runs - 1) as f64).sqrt();
        let typical = reported.iter().sum::<f64>() / runs as f64;
        (spread, typical)
    }

    #[test]
    fn a_model_mode_without_a_decay_is_taken_out_and_the_others_fitted() {
        // Two decays under narrow-band noise at 3.4 Hz (an ambient response without a
        // decay); the model also holds a pole at 2.35 Hz that the windows do not hold, as a
        // spurious SSI mode would. It is drawn towards the 2.2 Hz decay with its damping at
        // the bound, the fit of all three does not converge, and the one without it does,
        // with the two true poles.
        let fs = 25.6;
        let truth = [(1.6, 0.02), (2.2, 0.012)];
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(2);
        let windows = two_decay_windows(fs, truth, |n| {
            narrow_band_noise(&mut rng, n, fs, (3.4, 0.002), 0.05)
        });
        let init = [(1.61, 0.025), (2.19, 0.01), (2.35, 0.01)];
        let all = fit_free_decays(&windows, fs, &init, 60).expect("fit");
        let SupportedFit { fit, kept, removed } =
            fit_supported_decays(&windows, fs, &init, 60).expect("fit");
        assert!(!all.converged);
        assert!(fit.converged);
        assert_eq!(kept, vec![0, 1]);
        assert_eq!(removed.len(), 1);
        assert_eq!(removed[0].0, 2);
        assert!(removed[0].1.1 <= 1.0001e-4, "{removed:?}");
        for (i, &(f, z)) in truth.iter().enumerate() {
            assert!(
                (fit.frequency_hz[i] / f - 1.0).abs() < 2e-3,
                "{:?}",
                fit.frequency_hz
            );
            assert!(
                (fit.damping_ratio[i] / z - 1.0).abs() < 0.15,
                "{:?}",
                fit.damping_ratio
            );
        }
        // A model whose every pole is supported is the plain fit.
        let SupportedFit {
            fit: plain,
            kept,
            removed,
        } = fit_supported_decays(&windows, fs, &init[..2], 60).expect("fit");
        assert!(removed.is_empty() && kept == vec![0, 1]);
        assert_eq!(
            plain.frequency_hz,
            fit_free_decays(&windows, fs, &init[..2], 60)
                .expect("fit")
                .frequency_hz
        );
    }

    #[test]
    fn the_reported_standard_deviation_matches_the_scatter_in_white_noise() {
        let (spread, reported) = monte_carlo_against_reported(false);
        // 200 draws give the spread to about 5 %.
        assert!(
            (reported / spread - 1.0).abs() < 0.15,
            "reported {reported:.3e} Hz, scatter {spread:.3e} Hz"
        );
    }

    #[test]
    fn the_reported_standard_deviation_matches_the_scatter_in_narrow_band_noise() {
        let (spread, reported) = monte_carlo_against_reported(true);
        assert!(
            (reported / spread - 1.0).abs() < 0.2,
            "reported {reported:.3e} Hz, scatter {spread:.3e} Hz"
        );
        // A white-noise covariance would be far off here: the check has teeth.
        let (white_spread, _) = monte_carlo_against_reported(false);
        assert!(spread > 1.5 * white_spread, "{spread} vs {white_spread}");
    }

    #[test]
    fn masked_cross_covariance_is_the_direct_sum() {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(3);
        let n = 300;
        let x: Vec<Vec<f64>> = (0..2)
            .map(|_| (0..n).map(|_| rng.standard_normal()).collect())
            .collect();
        let mask: Vec<bool> = (0..n)
            .map(|i| !(100..160).contains(&i) && i % 7 != 0)
            .collect();
        let c = masked_cross_covariance(&x, &mask, 12);
        for l in 0..=12 {
            for a in 0..2 {
                for b in 0..2 {
                    let (mut sum, mut pairs) = (0.0, 0);
                    for t in 0..n - l {
                        if mask[t] && mask[t + l] {
                            sum += x[a][t] * x[b][t + l];
                            pairs += 1;
                        }
                    }
                    let want = sum / pairs as f64;
                    assert!((c[l][a * 2 + b] - want).abs() < 1e-12, "lag {l} {a}{b}");
                }
            }
        }
    }

    #[test]
    fn the_sandwich_by_fft_is_the_direct_sum_over_lags() {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(5);
        let (m, s, p, lags) = (40, 2, 3, 6);
        let j = DMatrix::from_fn(m * s, p, |_, _| rng.standard_normal());
        let mut noise: Vec<Vec<f64>> = (0..=lags)
            .map(|_| (0..s * s).map(|_| rng.standard_normal()).collect())
            .collect();
        // A covariance at lag 0 is symmetric.
        noise[0][1] = noise[0][2];
        let v = sandwich_covariance(std::slice::from_ref(&j), &noise, s).expect("a covariance");
        // Direct: sum over t and l of J(t)^T w_l C(l) J(t + l), both signs of l.
        let mut omega = DMatrix::<f64>::zeros(p, p);
        let c = |l: i64, a: usize, b: usize| -> f64 {
            let w = 1.0 - l.unsigned_abs() as f64 / (lags + 1) as f64;
            if l >= 0 {
                w * noise[l as usize][a * s + b]
            } else {
                w * noise[(-l) as usize][b * s + a]
            }
        };
        for t in 0..m as i64 {
            for l in -(lags as i64)..=lags as i64 {
                let u = t + l;
                if u < 0 || u >= m as i64 {
                    continue;
                }
                for a in 0..s {
                    for b in 0..s {
                        let w = c(l, a, b);
                        for i in 0..p {
                            for k in 0..p {
                                omega[(i, k)] +=
                                    j[(t as usize * s + a, i)] * w * j[(u as usize * s + b, k)];
                            }
                        }
                    }
                }
            }
        }
        let hinv = (j.transpose() * &j).try_inverse().expect("invertible");
        let want = &hinv * omega * &hinv;
        assert!((&v - &want).norm() < 1e-10 * want.norm(), "{v} vs {want}");
    }

    #[test]
    fn events_are_sharp_rises_and_not_decay_tails() {
        // Baseline energy 1, two events at 10 s and 30 s decaying with a 3 s time constant,
        // and a slow swell at 50 s that rises over 10 s.
        let fs = 20.0;
        let n = (70.0 * fs) as usize;
        let energy: Vec<f64> = (0..n)
            .map(|i| {
                let t = i as f64 / fs;
                let event = |t0: f64, peak: f64| {
                    if t >= t0 {
                        peak * (-(t - t0) / 3.0).exp()
                    } else {
                        0.0
                    }
                };
                let swell = 20.0 * (-(t - 50.0).powi(2) / 50.0).exp();
                1.0 + event(10.0, 400.0) + event(30.0, 60.0) + swell
            })
            .collect();
        let events = detect_events(&energy, fs, &FreeDecayOptions::default());
        let times: Vec<f64> = events.iter().map(|&e| e as f64 / fs).collect();
        assert_eq!(times, vec![10.0, 30.0]);
        let windows = decay_windows(&events, n, fs, &FreeDecayOptions::default());
        assert_eq!(windows, vec![(206, 326), (606, 726)]);
    }
}
