//! Step 8, within the free-decay fit: the partner of a lone pair mode searched in the free
//! decays themselves.
//!
//! The modes of a cyclic wheel with `n >= 1` nodal diameters come in pairs of orientations
//! ([`super::partners`]); a mistuned wheel splits each pair in frequency. A reported
//! standing mode with `n >= 1` and no other mode of that nodal diameter within
//! [`DecayPartnerOptions::window_rel`] is a *lone* pair member: its partner either shares
//! its frequency (an unsplit pair, which one pole with free amplitudes per channel fits) or
//! was missed. On the randomised suite of [`crate::synth::random`] the misses are weak
//! partners: of an `n = 2` pair that four sensors 90 deg apart see with one sensor shape
//! (SSI-cov does not separate them, FDD sees a shoulder), or the strongly damped weaker mode
//! of an `n = 1` pair.
//!
//! The test, for each lone mode:
//!
//! 1. **Windows.** The test's windows start [`DecayPartnerOptions::start_after_peak_s`]
//!    after each event's peak (0.6 s, the refinement's 0.3 s): a jump's landing follows its
//!    push-off by about half a second, and a decay that a second impulse disturbs is not a
//!    sum of damped sinusoids; a pole beside the lone mode then fits the difference. The
//!    refinement's model is fitted to these windows first. Measured on records made without
//!    the partner (seeds 901-964 and 1001-1064 with one mode of a pair removed): from 0.3 s
//!    a candidate 5.5 % from every mode had a false-alarm probability of 1e-22, from 0.6 s
//!    none of 365 searches was kept.
//! 2. **Scan** ([`scan_for_partner`]). One more damped sinusoid in the model, on a grid of
//!    frequencies within `window_rel` of the lone mode (a quarter of the window's resolution
//!    `1 / window_s` apart, at least [`DecayPartnerOptions::min_separation_cells`] of that
//!    resolution from every pole of the model) and of damping ratios ([`SCAN_DAMPING`]); the
//!    [`SCAN_STARTS`] local minima of the projected residual along the grid start
//!    Levenberg-Marquardt fits of all poles, and the least residual of those that pass
//!    wins. A fit passes when it converged, its new pole ended inside the fit's bounds
//!    (not pressed against one), outside every other pole's half-power band and at least the
//!    least separation from it, with a damping ratio inside `(1e-4, 0.3)`, and the poles that
//!    were there moved less than their half-power half-bandwidths (else the candidate took
//!    another mode's place).
//! 3. **Wald test** ([`amplitude_statistic`]). The candidate's amplitudes, free per window
//!    and channel, are zero without a partner. Their covariance under the record's noise
//!    (the ambient response and the sensor noise, estimated outside the windows as for the
//!    sandwich of [`super::free_decay`]) gives the statistic `T = sum_w a_w^T V_w^-1 a_w`,
//!    chi-square with `2 x channels x windows` degrees of freedom when there is no partner
//!    and the candidate's pole is fixed (tested: mean 8 over 300 draws of narrow-band
//!    noise). The scan chooses the pole, so the single-pole probability is multiplied by
//!    the number of resolution cells the new pole could reach (Bonferroni); the partner is
//!    kept when that product is at most [`DecayPartnerOptions::false_alarm`].
//! 4. **Shape.** A partner has its lone mode's nodal diameter: the shape of the candidate's
//!    amplitudes (the dominant vector over the windows) must be a standing mode of that
//!    diameter. On a randomised record (seed 424) a candidate 23 % below a lone n = 1 mode
//!    passed the test at 6e-5 and failed this check.
//! 5. **Report.** The enlarged model is fitted again to the refinement's windows. A kept
//!    partner is a mode (`decay_partner`): frequency, damping and their standard deviations
//!    from that fit's sandwich covariance, shape from its amplitudes
//!    (`shape_source = free_decay_amplitudes`). The lone mode is then no longer
//!    `unresolved_partner`, and its own free-decay estimate comes from the fit that includes
//!    its partner. Every search is listed in `analysis.free_decay.partner_tests`.

use nalgebra::{DMatrix, DVector};
use realfft::num_complex::Complex64;
use serde::Serialize;

use super::fdd_stage::ModalStageInput;
use super::flags::ModeFlag;
use super::free_decay::{
    DampedSinusoid, DecayFit, FREQUENCY_REACH, FreeDecayEstimate, design, fit_free_decays_unless,
    pole_at_bound,
};
use super::hermitian::hermitian_eigen;
use super::mac::mpc;
use super::nodal::classify_nodal_diameter;
use super::options::COMPLEX_SHAPE_MPC;
use super::result::{Estimator, IdentifiedMode, ShapeComponent, ShapeSource};

/// Damping ratios of the scan's grid (the fit then moves them freely).
pub const SCAN_DAMPING: [f64; 2] = [0.01, 0.025];

/// Local minima of the scan that start a fit of the enlarged model.
pub const SCAN_STARTS: usize = 3;

/// Settings of the partner search in the free decays (module docs).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DecayPartnerOptions {
    /// A mode is lone when no other mode of its nodal diameter lies within this fraction of
    /// its frequency, which is also the scanned range either side (the measured Enterprise's
    /// `n = 1` pair is 37 % apart).
    pub window_rel: f64,
    /// Least distance of the candidate from every pole of the model, in resolution cells
    /// of a window (`1 / window_s`); the candidate must also lie outside every pole's
    /// half-power band (`|f - f_j| >= zeta f + zeta_j f_j`: two poles of one shape whose bands
    /// overlap are one resonance that beats).
    pub min_separation_cells: f64,
    /// Probability of reporting a partner that is not there, per lone mode.
    pub false_alarm: f64,
    /// Start of the test's windows after each event's peak, s (later than the
    /// refinement's: module docs).
    pub start_after_peak_s: f64,
}

impl Default for DecayPartnerOptions {
    fn default() -> Self {
        Self {
            window_rel: 0.4,
            min_separation_cells: 1.0,
            false_alarm: 0.01,
            start_after_peak_s: 0.6,
        }
    }
}

/// `P(X > x)` for `X` chi-square with an even number `dof` of degrees of freedom:
/// `exp(-x / 2) sum_{j < dof / 2} (x / 2)^j / j!` (summed in logarithms, so that large `x`
/// does not overflow). `None` for an odd or zero `dof`.
pub fn chi_square_survival_even(dof: usize, x: f64) -> Option<f64> {
    if dof == 0 || dof % 2 == 1 {
        return None;
    }
    if x <= 0.0 {
        return Some(1.0);
    }
    let half = 0.5 * x;
    let mut log_term = -half;
    let mut log_sum = log_term;
    for j in 1..dof / 2 {
        log_term += half.ln() - (j as f64).ln();
        let (hi, lo) = if log_term > log_sum {
            (log_term, log_sum)
        } else {
            (log_sum, log_term)
        };
        log_sum = hi + (lo - hi).exp().ln_1p();
    }
    Some(log_sum.exp().min(1.0))
}

/// One window projected off the damped sinusoids of fixed poles, so that the residual with
/// one more sinusoid costs two columns' work instead of a new decomposition (the scan
/// evaluates a hundred candidates or more).
struct BaseProjection {
    /// Orthonormal basis of the fixed poles' design columns, `samples x rank`.
    basis: DMatrix<f64>,
    /// The window's residual off that basis, `samples x channels`.
    residual: DMatrix<f64>,
    fs: f64,
}

impl BaseProjection {
    fn new(y: &DMatrix<f64>, fs: f64, poles: &[(f64, f64)]) -> Self {
        let modes: Vec<DampedSinusoid> = poles
            .iter()
            .map(|&(f, z)| DampedSinusoid::new(f, z))
            .collect();
        let svd = design(y.nrows(), fs, &modes).svd(true, false);
        let tol = svd.singular_values.max() * 1e-10;
        let kept: Vec<usize> = (0..svd.singular_values.len())
            .filter(|&i| svd.singular_values[i] > tol)
            .collect();
        let basis = svd
            .u
            .map_or_else(|| DMatrix::zeros(y.nrows(), 0), |u| u.select_columns(&kept));
        let residual = y - &basis * (basis.transpose() * y);
        Self {
            basis,
            residual,
            fs,
        }
    }

    /// The projected residual of the window with the sinusoid `(f, zeta)` added to the poles:
    /// the residual less its projection on that sinusoid's columns made orthogonal to the
    /// basis (Gram-Schmidt, twice for accuracy).
    fn cost_with(&self, f: f64, zeta: f64) -> f64 {
        let m = self.residual.nrows();
        let mut c = design(m, self.fs, &[DampedSinusoid::new(f, zeta)]);
        let scales: Vec<f64> = c.column_iter().map(|col| col.norm()).collect();
        for _ in 0..2 {
            c -= &self.basis * (self.basis.transpose() * &c);
        }
        let total = self.residual.norm_squared();
        let mut q: Vec<DVector<f64>> = Vec::with_capacity(2);
        for (j, scale) in scales.into_iter().enumerate() {
            let mut v = c.column(j).into_owned();
            for qi in &q {
                v -= qi * qi.dot(&v);
            }
            let norm = v.norm();
            // A column that the basis (or the other column) already spans adds nothing.
            if norm > 1e-8 * scale.max(f64::MIN_POSITIVE) {
                q.push(v / norm);
            }
        }
        let explained: f64 = q
            .iter()
            .map(|qi| (qi.transpose() * &self.residual).norm_squared())
            .sum();
        (total - explained).max(0.0)
    }
}

/// The grid points `(frequency Hz, damping ratio)` in `range` Hz, at least `gap_hz` from
/// every pole of `poles`, whose damped sinusoid added to `poles` leaves a projected residual
/// that is a local minimum along the frequency grid (the least over the damping ratios at
/// each frequency), `step_hz` apart; at most `starts` of them, the least residual first
/// (module docs, step 1). Empty when no grid point is allowed.
pub fn scan_for_partner(
    windows: &[DMatrix<f64>],
    fs: f64,
    poles: &[(f64, f64)],
    range: (f64, f64),
    gap_hz: f64,
    step_hz: f64,
    starts: usize,
) -> Vec<(f64, f64)> {
    if step_hz.is_nan() || step_hz <= 0.0 || range.1 <= range.0 {
        return Vec::new();
    }
    let points = ((range.1 - range.0) / step_hz).floor() as usize;
    let projections: Vec<BaseProjection> = windows
        .iter()
        .map(|y| BaseProjection::new(y, fs, poles))
        .collect();
    // Per grid frequency: the least cost over the damping ratios (None where excluded).
    let grid: Vec<Option<(f64, (f64, f64))>> = (0..=points)
        .map(|i| {
            let f = range.0 + i as f64 * step_hz;
            if poles.iter().any(|p| (p.0 - f).abs() < gap_hz) {
                return None;
            }
            SCAN_DAMPING
                .iter()
                .map(|&zeta| {
                    let cost: f64 = projections.iter().map(|b| b.cost_with(f, zeta)).sum();
                    (cost, (f, zeta))
                })
                .min_by(|a, b| a.0.total_cmp(&b.0))
        })
        .collect();
    let cost = |i: usize| grid.get(i).copied().flatten().map(|g| g.0);
    let mut minima: Vec<(f64, (f64, f64))> = (0..grid.len())
        .filter_map(|i| {
            let here = grid[i]?;
            let below = |j: Option<usize>| j.and_then(cost).is_none_or(|c| here.0 <= c);
            (below(i.checked_sub(1)) && below(Some(i + 1))).then_some(here)
        })
        .collect();
    minima.sort_by(|a, b| a.0.total_cmp(&b.0));
    minima.into_iter().take(starts).map(|m| m.1).collect()
}

/// The Wald statistic of the amplitudes of pole `slot` of `fit` over `windows` (module docs,
/// step 2): `sum_w a_w^T V_w^-1 a_w`, `a_w` its `2 x channels` amplitudes in window `w` and
/// `V_w` their covariance under the noise `noise` (cross-covariance functions as
/// [`super::free_decay::masked_cross_covariance`] gives them, Bartlett-tapered as in the
/// sandwich). Degrees of freedom: `2 x channels x windows`. `None` when a covariance is
/// singular.
pub fn amplitude_statistic(
    windows: &[DMatrix<f64>],
    fs: f64,
    fit: &DecayFit,
    slot: usize,
    noise: &[Vec<f64>],
) -> Option<f64> {
    let s = windows.first()?.ncols();
    let lags = noise.len().checked_sub(1)?;
    let modes = fit.sinusoids();
    let mut total = 0.0;
    for y in windows {
        let m = y.nrows();
        let a = design(m, fs, &modes);
        let svd = a.svd(true, true);
        let tol = svd.singular_values.max() * 1e-10;
        let pinv = svd.pseudo_inverse(tol).ok()?;
        // The rows of the pseudo-inverse that give the candidate's two amplitudes.
        let p = pinv.rows(2 * slot, 2).into_owned();
        let amplitudes = &p * y;
        // X_rq(l) = sum_t p_r(t) p_q(t + l).
        let top = lags.min(m.saturating_sub(1));
        let mut x = vec![[[0.0; 2]; 2]; top + 1];
        for (l, xl) in x.iter_mut().enumerate() {
            for (r, row) in xl.iter_mut().enumerate() {
                for (q, v) in row.iter_mut().enumerate() {
                    *v = (0..m - l).map(|t| p[(r, t)] * p[(q, t + l)]).sum();
                }
            }
        }
        // V[(r, a), (q, b)] = sum_l w_l (C_ab(l) X_rq(l) + [l > 0] C_ba(l) X_qr(l)).
        let dim = 2 * s;
        let mut v = DMatrix::<f64>::zeros(dim, dim);
        for r in 0..2 {
            for q in 0..2 {
                for ca in 0..s {
                    for cb in 0..s {
                        let mut acc = 0.0;
                        for (l, xl) in x.iter().enumerate() {
                            let w = 1.0 - l as f64 / (lags + 1) as f64;
                            acc += w * noise[l][ca * s + cb] * xl[r][q];
                            if l > 0 {
                                acc += w * noise[l][cb * s + ca] * xl[q][r];
                            }
                        }
                        v[(r * s + ca, q * s + cb)] = acc;
                    }
                }
            }
        }
        let av = DVector::from_fn(dim, |i, _| amplitudes[(i / s, i % s)]);
        let chol = v.cholesky()?;
        total += av.dot(&chol.solve(&av));
    }
    total.is_finite().then_some(total)
}

/// What the search found for one lone mode.
#[derive(Debug, Clone)]
pub struct PartnerFound {
    /// The enlarged fit, the partner's pole last.
    pub fit: DecayFit,
    /// The Wald statistic.
    pub statistic: f64,
    /// Its degrees of freedom.
    pub dof: usize,
    /// Resolution cells scanned (the Bonferroni factor).
    pub cells: f64,
    /// `cells x P(chi-square(dof) > statistic)`, at most 1.
    pub false_alarm: f64,
}

/// Where [`search_partner`] looks for a partner.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SearchSpace {
    /// The scanned frequencies, Hz.
    pub range_hz: (f64, f64),
    /// Least distance of the candidate from every pole, Hz.
    pub gap_hz: f64,
    /// Length of the windows, s (their resolution sets the scan's step and the cells of
    /// the Bonferroni factor).
    pub window_s: f64,
}

/// Searches a partner beside the poles of `fit` in `space` (module docs, steps 2-3): the
/// scan, the enlarged fits from its best local minima, the Wald statistic of the best one
/// that passes. `None` when the scan finds no allowed point or no enlarged fit passes;
/// otherwise the candidate with its false-alarm probability (the caller decides).
pub fn search_partner(
    windows: &[DMatrix<f64>],
    fs: f64,
    fit: &DecayFit,
    space: &SearchSpace,
    noise: &[Vec<f64>],
    max_iterations: usize,
) -> Option<PartnerFound> {
    let poles = fit.poles();
    let SearchSpace {
        range_hz: range,
        gap_hz,
        window_s,
    } = *space;
    let step = 1.0 / (4.0 * window_s);
    let k = poles.len();
    // The fit keeps each frequency within 10 % of its start.
    let reach = (
        (1.0 - FREQUENCY_REACH) * range.0,
        (1.0 + FREQUENCY_REACH) * range.1,
    );
    // The enlarged fit from each start, the least residual of those that pass.
    let enlarged = scan_for_partner(windows, fs, &poles, range, gap_hz, step, SCAN_STARTS)
        .into_iter()
        .filter_map(|start| {
            let mut init = poles.clone();
            init.push(start);
            // The candidate at a bound of the fit (damping, or its frequency's 10 %) fails
            // the checks below whatever follows.
            let hopeless = |f: &[f64], z: &[f64]| pole_at_bound(f[k], z[k], start.0);
            let e = fit_free_decays_unless(windows, fs, &init, max_iterations, hopeless)?;
            let (f, zeta) = (e.frequency_hz[k], e.damping_ratio[k]);
            let apart = e.frequency_hz[..k]
                .iter()
                .zip(&e.damping_ratio[..k])
                .all(|(p, z)| (p - f).abs() >= gap_hz.max(zeta * f + z * p));
            // The poles already in the model stay within their half-power half-bandwidths
            // (else the candidate took another mode's place and that mode moved on).
            let in_place = poles
                .iter()
                .zip(&e.frequency_hz[..k])
                .all(|(&(p0, z0), p1)| (p1 - p0).abs() <= z0 * p0);
            // Inside the fit's bounds, not stopped by one (a pole pressed against its bound
            // is fitting something the model cannot place).
            let inside = !pole_at_bound(f, zeta, start.0) && f >= reach.0 && f <= reach.1;
            (e.converged && apart && in_place && inside).then_some(e)
        })
        .min_by(|a, b| a.cost.total_cmp(&b.cost))?;
    let statistic = amplitude_statistic(windows, fs, &enlarged, k, noise)?;
    let dof = 2 * windows.first()?.ncols() * windows.len();
    let cells = ((reach.1 - reach.0) * window_s).max(1.0);
    let single = chi_square_survival_even(dof, statistic)?;
    Some(PartnerFound {
        fit: enlarged,
        statistic,
        dof,
        cells,
        false_alarm: (cells * single).min(1.0),
    })
}

/// The shape of pole `slot` of `fit`: the dominant vector of its complex amplitudes
/// `a - i b` (of `a cos + b sin`) over the windows, relative to channel `reference`.
pub fn partner_shape(fit: &DecayFit, slot: usize, reference: usize) -> Vec<Complex64> {
    let s = fit.amplitudes.first().map_or(0, DMatrix::ncols);
    let mut gram = vec![Complex64::new(0.0, 0.0); s * s];
    for a in &fit.amplitudes {
        let z: Vec<Complex64> = (0..s)
            .map(|c| Complex64::new(a[(2 * slot, c)], -a[(2 * slot + 1, c)]))
            .collect();
        for i in 0..s {
            for j in 0..s {
                gram[i * s + j] += z[i] * z[j].conj();
            }
        }
    }
    let shape = hermitian_eigen(&gram, s).vector(0);
    let big = shape.iter().map(|z| z.norm()).fold(0.0, f64::max);
    match shape.get(reference) {
        Some(r) if r.norm() > 1e-9 * big => shape.iter().map(|z| z / r).collect(),
        _ => shape,
    }
}

/// The nodal diameter of the shape of pole `slot` of `fit`, when it is a standing mode (MPC
/// at least the complex-shape bound) and fits one; a partner must have its lone mode's.
pub(crate) fn partner_diameter(
    fit: &DecayFit,
    slot: usize,
    input: &ModalStageInput<'_>,
) -> Option<usize> {
    let shape = partner_shape(fit, slot, input.reference);
    let normalised: Vec<Complex64> = match input.stage.scales.as_deref() {
        Some(k) => shape.iter().zip(k).map(|(z, k)| z / k).collect(),
        None => shape.clone(),
    };
    if mpc(&normalised) < COMPLEX_SHAPE_MPC {
        return None;
    }
    input
        .layout
        .and_then(|l| classify_nodal_diameter(input.names, &shape, l, &input.options.nodal))
        .and_then(|c| c.nodal_diameter)
}

/// The reported mode of the partner in pole `slot` of `fit` (module docs, step 3).
pub(crate) fn partner_mode(
    fit: &DecayFit,
    slot: usize,
    estimate: FreeDecayEstimate,
    input: &ModalStageInput<'_>,
) -> IdentifiedMode {
    let r = input.reference;
    let shape = partner_shape(fit, slot, r);
    let nodal = input
        .layout
        .and_then(|l| classify_nodal_diameter(input.names, &shape, l, &input.options.nodal));
    // MPC of the shape of normalised channels when the scales differ.
    let mpc_value = match input.stage.scales.as_deref() {
        Some(k) => mpc(&shape.iter().zip(k).map(|(z, k)| z / k).collect::<Vec<_>>()),
        None => mpc(&shape),
    };
    let mut flags = vec![ModeFlag::DecayPartner];
    if input.names.len() > 1 && mpc_value < COMPLEX_SHAPE_MPC {
        flags.push(ModeFlag::ComplexShape);
    }
    IdentifiedMode {
        frequency_hz: estimate.frequency_hz,
        frequency_std_hz: estimate.frequency_std_hz,
        frequency_estimator: Estimator::FreeDecay,
        damping_ratio: Some(estimate.damping_ratio),
        damping_std: estimate.damping_std,
        damping_estimator: Some(Estimator::FreeDecay),
        shape: ShapeComponent::from_complex(input.names, &shape, r),
        shape_complex: shape,
        shape_source: ShapeSource::FreeDecayAmplitudes,
        mpc: mpc_value,
        nodal,
        fdd: None,
        ssi: None,
        frf: super::fdd_stage::frf_at(input, estimate.frequency_hz),
        free_decay: Some(estimate),
        kurtosis: None,
        envelope_decay: None,
        pre_onset_level: None,
        flags,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::identify::free_decay::test_signals as free_decay_tests;
    use crate::identify::free_decay::{
        fit_free_decays, masked_cross_covariance, sandwich_covariance,
    };
    use crate::synth::prng::Xoshiro256PlusPlus;

    const FS: f64 = 19.2;
    const WINDOW: usize = 115; // 6 s at 19.2 Hz

    fn decay(m: usize, modes: &[(f64, f64, f64, f64)]) -> Vec<f64> {
        free_decay_tests::decay(m, FS, modes)
    }

    /// Noise as narrow-band as the ambient response of a mode at 4.1 Hz, RMS `sigma`,
    /// independent per channel.
    fn narrow_band(rng: &mut Xoshiro256PlusPlus, n: usize, sigma: f64) -> Vec<f64> {
        free_decay_tests::narrow_band_noise(rng, n, FS, (4.1, 0.02), sigma)
    }

    /// Two windows (two events) of two channels: a mode at 3.9 Hz with the sensor shape
    /// (1, -0.6), and when `partner` a weaker one at 4.3 Hz with the *same* shape (the
    /// partner four sensors 90 deg apart cannot tell by shape), plus narrow-band noise; with
    /// the noise covariance estimated from a separate stretch, as outside a record's windows.
    fn record(rng: &mut Xoshiro256PlusPlus, partner: bool) -> (Vec<DMatrix<f64>>, Vec<Vec<f64>>) {
        let shape = [1.0, -0.6];
        let sigma = 0.03;
        let windows = [(1.0, 0.3), (-0.7, 0.5)]
            .iter()
            .map(|&(g, h)| {
                let chans: Vec<Vec<f64>> = shape
                    .iter()
                    .map(|&p| {
                        let weak = if partner { 0.25 } else { 0.0 };
                        let clean = decay(
                            WINDOW,
                            &[
                                (3.9, 0.012, g * p, h * p),
                                (4.3, 0.015, weak * h * p, weak * g * p),
                            ],
                        );
                        let noise = narrow_band(rng, WINDOW, sigma);
                        clean.iter().zip(&noise).map(|(a, b)| a + b).collect()
                    })
                    .collect();
                DMatrix::from_fn(WINDOW, 2, |t, c| chans[c][t])
            })
            .collect();
        let stretch: Vec<Vec<f64>> = (0..2).map(|_| narrow_band(rng, 3000, sigma)).collect();
        let noise = masked_cross_covariance(&stretch, &[true; 3000], WINDOW);
        (windows, noise)
    }

    #[test]
    fn chi_square_survival_matches_tabulated_values() {
        // Two degrees of freedom: exp(-x / 2).
        assert!((chi_square_survival_even(2, 3.0).unwrap() - (-1.5f64).exp()).abs() < 1e-15);
        // Tables: the 0.05 and 0.001 points of 4, 8 and 24 degrees of freedom.
        for (dof, x, p) in [
            (4, 9.487729, 0.05),
            (8, 15.507313, 0.05),
            (8, 26.124481, 0.001),
            (24, 36.415029, 0.05),
            (24, 51.178601, 0.001),
        ] {
            let got = chi_square_survival_even(dof, x).unwrap();
            assert!((got / p - 1.0).abs() < 1e-5, "dof {dof}: {got} vs {p}");
        }
        assert!(chi_square_survival_even(3, 1.0).is_none());
        assert!(chi_square_survival_even(24, 5000.0).unwrap() < 1e-300);
    }

    /// The direct computation the scan's update replaces: the sum of squared residuals of
    /// `windows` (each `samples x channels` at `fs`) projected off the damped sinusoids of
    /// `poles` `(frequency Hz, damping ratio)`, their amplitudes free per window and channel.
    fn projected_cost(windows: &[DMatrix<f64>], fs: f64, poles: &[(f64, f64)]) -> f64 {
        let modes: Vec<DampedSinusoid> = poles
            .iter()
            .map(|&(f, z)| DampedSinusoid::new(f, z))
            .collect();
        windows
            .iter()
            .map(|y| {
                let a = design(y.nrows(), fs, &modes);
                let svd = a.svd(true, false);
                let tol = svd.singular_values.max() * 1e-10;
                let Some(u) = svd.u.as_ref() else {
                    return y.norm_squared();
                };
                let kept: Vec<usize> = (0..svd.singular_values.len())
                    .filter(|&i| svd.singular_values[i] > tol)
                    .collect();
                let ur = u.select_columns(&kept);
                (y - &ur * (ur.transpose() * y)).norm_squared()
            })
            .sum()
    }

    #[test]
    fn the_scan_s_projection_update_is_the_direct_projection() {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(24);
        let (windows, _) = record(&mut rng, true);
        let poles = [(3.9, 0.012), (2.1, 0.02)];
        for y in &windows {
            let base = BaseProjection::new(y, FS, &poles);
            for (f, zeta) in [(4.3, 0.015), (3.2, 0.01), (5.0, 0.025), (4.0, 0.012)] {
                let direct = projected_cost(
                    std::slice::from_ref(y),
                    FS,
                    &[poles[0], poles[1], (f, zeta)],
                );
                let fast = base.cost_with(f, zeta);
                assert!(
                    (fast - direct).abs() <= 1e-9 * y.norm_squared(),
                    "{f}: {fast} vs {direct}"
                );
            }
        }
    }

    #[test]
    fn without_a_partner_the_wald_statistic_has_the_chi_square_mean() {
        // The candidate's pole fixed at 4.5 Hz (no search): the statistic of its amplitudes
        // is chi-square with 2 x 2 channels x 2 windows = 8 degrees of freedom, mean 8. The
        // mean over 300 draws is known to about 3 %.
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(21);
        let runs = 300;
        let (mut total, mut white_total) = (0.0, 0.0);
        for _ in 0..runs {
            let (windows, noise) = record(&mut rng, false);
            let fit =
                fit_free_decays(&windows, FS, &[(3.9, 0.012), (4.5, 0.015)], 0).expect("a fit");
            total += amplitude_statistic(&windows, FS, &fit, 1, &noise).expect("a statistic");
            // The same with the noise taken as white (its lag-0 covariance only).
            let white = vec![noise[0].clone()];
            white_total += amplitude_statistic(&windows, FS, &fit, 1, &white).expect("white");
        }
        let mean = total / runs as f64;
        assert!((mean / 8.0 - 1.0).abs() < 0.12, "mean {mean}");
        // Narrow-band noise near the candidate: a white-noise covariance is far off.
        let white_mean = white_total / runs as f64;
        assert!(white_mean > 1.5 * mean, "white {white_mean} vs {mean}");
    }

    /// The search of [`search_partner`] on one record, from a fit of the lone mode alone,
    /// with the standard deviations of the enlarged fit's frequencies (sandwich).
    fn search(rng: &mut Xoshiro256PlusPlus, partner: bool) -> Option<(PartnerFound, Vec<f64>)> {
        let (windows, noise) = record(rng, partner);
        let fit = fit_free_decays(&windows, FS, &[(3.9, 0.012)], 60).expect("a fit");
        let range = (3.9 / 1.4, (3.9 * 1.4f64).min(0.45 * FS));
        let space = SearchSpace {
            range_hz: range,
            gap_hz: 1.0 / 6.0,
            window_s: 6.0,
        };
        let found = search_partner(&windows, FS, &fit, &space, &noise, 60)?;
        let v = sandwich_covariance(&found.fit.jacobians, &noise, 2)?;
        let std = (0..found.fit.frequency_hz.len())
            .map(|i| v[(i, i)].sqrt())
            .collect();
        Some((found, std))
    }

    #[test]
    fn a_partner_with_the_same_sensor_shape_is_found_at_its_frequency() {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(22);
        for _ in 0..5 {
            let (found, std) = search(&mut rng, true).expect("a candidate");
            let f = &found.fit.frequency_hz;
            assert!(found.false_alarm < 1e-6, "{}", found.false_alarm);
            // Both within 3.5 standard deviations of the truth (and 1 %).
            for (k, truth) in [3.9, 4.3].into_iter().enumerate() {
                let error = f[k] - truth;
                assert!(error.abs() < 3.5 * std[k], "{k}: {f:?} +- {std:?}");
                assert!(error.abs() < 0.01 * truth, "{k}: {f:?}");
            }
            let zeta = found.fit.damping_ratio[1];
            assert!((zeta / 0.015 - 1.0).abs() < 0.5, "{zeta}");
        }
    }

    #[test]
    fn noise_alone_rarely_passes_the_test() {
        // 60 records without a partner, searched over 2.8-5.5 Hz: the test's level is 1 %
        // per lone mode, so at most a few false alarms (0.6 expected).
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(23);
        let alarms = (0..60)
            .filter(|_| search(&mut rng, false).is_some_and(|(p, _)| p.false_alarm <= 0.01))
            .count();
        assert!(alarms <= 2, "{alarms} false alarms in 60");
    }
}
