//! Step 4 of the refinement: damped sinusoids with poles common to all windows and channels
//! fitted by variable projection and Levenberg-Marquardt, and the removal of model modes
//! whose decay the windows do not hold (module docs of [`super`]).

use nalgebra::{DMatrix, DVector};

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
    /// The fitted poles `(frequency Hz, damping ratio)`, in slot order.
    pub fn poles(&self) -> Vec<(f64, f64)> {
        self.frequency_hz
            .iter()
            .copied()
            .zip(self.damping_ratio.iter().copied())
            .collect()
    }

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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::identify::free_decay::test_signals::{decay, narrow_band_noise, two_decay_windows};
    use crate::synth::prng::Xoshiro256PlusPlus;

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
}
