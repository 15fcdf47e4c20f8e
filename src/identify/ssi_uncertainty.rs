//! First-order uncertainty of an SSI-cov pole: the covariance of the Hankel matrix, estimated
//! from the spread of its lag products over blocks of the record, propagated through the SVD,
//! the least-squares state matrix and its eigenvalue to the pole's frequency and damping.
//!
//! References: Pintelon, Guillaume & Schoukens 2007 (Mech. Syst. Signal Process. 21, the SVD
//! sensitivities), Reynders, Pintelon & De Roeck 2008 (same journal, 22, the chain to the
//! modal parameters) and Döhler & Mevel 2013 (same journal, 38, the block estimate of the
//! Hankel covariance and the evaluation through products with its square root). pyOMA2 1.2
//! implements the latter; this implementation is written from the equations below.
//!
//! Notation: `H = U S V^T` (square; all left singular vectors and values, the right ones up
//! to the highest order: the others enter only as `V_perp S_perp = H^T U_perp`), order `n`, `O = U_n S_n^{1/2}`,
//! `O_up`/`O_dn` its first/last `l (i - 1)` rows, `P = (O_up^T O_up)^{-1}`,
//! `A = P O_up^T O_dn`, `E = O_dn - O_up A`, `A phi = mu phi`, `c` the left eigenvector row
//! with `c phi = 1`.
//!
//! 1. Eigenvalue: `d mu = c dA phi` with
//!    `dA = P [dO_up^T E + O_up^T (dO_dn - dO_up A)]`, so `d mu = sum X .* dO` with
//!    `X_up = (E phi)(c P) - mu w phi^T`, `X_dn = w phi^T`, `w = O_up P c^T`.
//! 2. Observability: only the part of `dU_n` outside the span of `U_n` moves the eigenvalues
//!    (a change inside the span, and a change of `S_n`, is a similarity transform of `A`).
//!    For `k > n`: `u_k^T du_j = [s_j u_k^T dH v_j + s_k u_j^T dH v_k] / (s_j^2 - s_k^2)`,
//!    and `dO_j = s_j^{1/2} du_j`.
//! 3. Together `d mu = sum_ab G_ab dH_ab` with
//!    `G = U_perp (Z S_n) V_n^T + U_n (S_perp Z)^T V_perp^T = (W S_n) V_n^T + U_n (H^T W)^T`,
//!    `W = U_perp Z`,
//!    `Z_kj = s_j^{1/2} (u_k^T X_j) / (s_j^2 - s_k^2)`.
//! 4. The Hankel matrix is block Toeplitz in the lag products, `dH[rr, cc] = dR_(i + rr - cc)`,
//!    so `d mu = sum_k <g_k, dR_k>` with `g_k` the sum of `G`'s blocks on block diagonal `k`.
//!    For block `b` of the record, `dR_(k, b) = (R_(k, b) - mean_b R_(k, b)) / sqrt(nb (nb - 1))`
//!    (the covariance of the mean of `nb` block estimates), and
//!    `var(f) = sum_b (d f_b)^2`, `var(zeta) = sum_b (d zeta_b)^2` with
//!    `d lambda = fs d mu / mu`, `d f = Re(conj(lambda) d lambda) / (2 pi |lambda|)`,
//!    `d zeta = -Re(d lambda) / |lambda| + Re(lambda) Re(conj(lambda) d lambda) / |lambda|^3`.

use faer::linalg::matmul::matmul;
use faer::linalg::solvers::DenseSolveCore;
use faer::reborrow::{Reborrow, ReborrowMut};
use faer::{Accum, Mat, MatRef, Par};
use realfft::num_complex::Complex64;
use serde::Serialize;

use crate::signal::HankelEstimate;

use super::ssi_cov::{OrderModel, Subspace, continuous};
use super::state_eigen::RealEigen;

/// First-order standard deviations of one pole.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PoleUncertainty {
    /// Standard deviation of the natural frequency, Hz.
    pub frequency_std_hz: f64,
    /// Standard deviation of the damping ratio.
    pub damping_std: f64,
    /// Model order of the pole.
    pub order: usize,
    /// Blocks of the record the covariance was estimated from.
    pub blocks: usize,
}

/// Buffers of the gradient's dense products, allocated once for every pole of one SSI run
/// (sized for its highest order), so that each pole neither allocates nor zeroes them anew.
pub(crate) struct UncertaintyWork {
    /// `X` (real | imaginary), `size x 2 n`.
    x: Mat<f64>,
    /// `U_perp^T X`, then `Z` in place, `(size - n) x 2 n`.
    z: Mat<f64>,
    /// `W = U_perp Z`, `size x 2 n`.
    w: Mat<f64>,
    /// `H^T W`, `size x 2 n`.
    hw: Mat<f64>,
    /// Left and right factors of one part of `G = left right^T`, `size x 2 n` each.
    left: Mat<f64>,
    right: Mat<f64>,
    /// One part (real or imaginary) of `G`, `size x size`.
    g: Mat<f64>,
}

impl UncertaintyWork {
    /// Buffers for a Hankel matrix of `size` rows and orders up to `max_order`.
    pub(crate) fn new(size: usize, max_order: usize) -> Self {
        let cols = 2 * max_order.min(size);
        let m = || Mat::<f64>::zeros(size, cols);
        Self {
            x: m(),
            z: m(),
            w: m(),
            hw: m(),
            left: m(),
            right: m(),
            g: Mat::zeros(size, size),
        }
    }
}

/// The uncertainty of eigenvalue `index` of `model` (order `n`), or `None` if the blocks
/// are too few or a matrix is singular.
pub(crate) fn pole_uncertainty(
    subspace: &Subspace,
    n: usize,
    model: &OrderModel,
    index: usize,
    estimate: &HankelEstimate,
    fs: f64,
    work: &mut UncertaintyWork,
) -> Option<PoleUncertainty> {
    let nb = estimate.blocks.len();
    if nb < 2 {
        return None;
    }
    let i = estimate.hankel.block_rows;
    let (mu, gk) = block_diagonal_gradient(subspace, n, model, index, i, work)?;
    let l = subspace.channels;
    let per = 2 * i * l * l; // lags 0..=2i-1; only 1..=2i-1 appear in H
    let mut mean = vec![0.0; per];
    for blk in &estimate.blocks {
        for (m, v) in mean.iter_mut().zip(&blk.values[..per]) {
            *m += v / nb as f64;
        }
    }
    let scale = 1.0 / ((nb * (nb - 1)) as f64).sqrt();
    let (lambda, _, _) = continuous(mu, fs);
    let ln = lambda.norm();
    let (mut var_f, mut var_z) = (0.0, 0.0);
    for blk in &estimate.blocks {
        let mut dmu = Complex64::new(0.0, 0.0);
        for idx in l * l..per {
            let d = (blk.values[idx] - mean[idx]) * scale;
            if d != 0.0 {
                dmu += gk[idx] * d;
            }
        }
        let dl = dmu / mu * fs;
        let re_cl = (lambda.conj() * dl).re;
        let df = re_cl / (std::f64::consts::TAU * ln);
        let dz = -dl.re / ln + lambda.re * re_cl / (ln * ln * ln);
        var_f += df * df;
        var_z += dz * dz;
    }
    (var_f.is_finite() && var_z.is_finite()).then(|| PoleUncertainty {
        frequency_std_hz: var_f.sqrt(),
        damping_std: var_z.sqrt(),
        order: n,
        blocks: nb,
    })
}

/// `d mu / d H` (step 3) summed over the block diagonals (step 4), `g[(k l + a) l + b]` for
/// lags `k = i + rr - cc`, with `mu`.
fn block_diagonal_gradient(
    subspace: &Subspace,
    n: usize,
    model: &OrderModel,
    index: usize,
    i: usize,
    work: &mut UncertaintyWork,
) -> Option<(Complex64, Vec<Complex64>)> {
    let mu = observability_gradient(subspace, n, model, index, work)?;
    let (size, l) = (subspace.size(), subspace.channels);
    subspace_gradient(subspace, n, work);
    let s = &subspace.s;
    let mut gk = vec![Complex64::new(0.0, 0.0); 2 * i * l * l];
    // G = (W S_n) V_n^T + U_n (H^T W)^T = left right^T, left = [W S_n | U_n],
    // right = [V_n | H^T W]: one product per part, real then imaginary.
    for part in 0..2 {
        let mut left = work.left.subcols_mut(0, 2 * n);
        let mut right = work.right.subcols_mut(0, 2 * n);
        for c in 0..n {
            for r in 0..size {
                left[(r, c)] = work.w[(r, part * n + c)] * s[c];
                left[(r, n + c)] = subspace.u[(r, c)];
                right[(r, c)] = subspace.v[(r, c)];
                right[(r, n + c)] = work.hw[(r, part * n + c)];
            }
        }
        matmul(
            work.g.as_mut(),
            Accum::Replace,
            left.rb(),
            right.rb().transpose(),
            1.0,
            Par::Seq,
        );
        add_block_diagonals(work.g.as_ref(), i, l, part, &mut gk);
    }
    Some((mu, gk))
}

/// Adds the block-diagonal sums of `g` (real part 0 or imaginary part 1 of `G`) to `gk`.
fn add_block_diagonals(g: MatRef<'_, f64>, i: usize, l: usize, part: usize, gk: &mut [Complex64]) {
    for cc in 0..i {
        for b in 0..l {
            let col = g.col(cc * l + b);
            for rr in 0..i {
                let k = i + rr - cc;
                for a in 0..l {
                    let v = col[rr * l + a];
                    let slot = &mut gk[(k * l + a) * l + b];
                    if part == 0 {
                        slot.re += v;
                    } else {
                        slot.im += v;
                    }
                }
            }
        }
    }
}

/// Step 1: `X = d mu / d O` (real | imaginary) into `work.x`, with `mu`.
fn observability_gradient(
    subspace: &Subspace,
    n: usize,
    model: &OrderModel,
    index: usize,
    work: &mut UncertaintyWork,
) -> Option<Complex64> {
    let (size, l) = (subspace.size(), subspace.channels);
    let rows = size - l;
    // The same eigenvalues in the same order as `order_poles` found them; the left
    // eigenvector `c` (a row of the inverse eigenvector matrix) by inverse iteration on
    // `A^T` rather than by inverting every eigenvector, normalised so that `c phi = 1`.
    let eig = RealEigen::new(model.a.as_ref()).ok()?;
    let mu = *eig.values().get(index)?;
    let (phi, left) = eig.right_and_left_vectors(index).ok()?;
    let overlap: Complex64 = left.iter().zip(&phi).map(|(y, x)| y * x).sum();
    if overlap.norm() == 0.0 {
        return None;
    }
    let c: Vec<Complex64> = left.iter().map(|y| y / overlap).collect();
    let obs = subspace.observability(n);
    let up = obs.subrows(0, rows);
    let down = obs.subrows(l, rows);
    let gram = up.transpose() * up;
    let p = gram.partial_piv_lu().inverse();
    if !(0..n).all(|k| p[(k, k)].is_finite()) {
        return None;
    }
    let e = down - up * &model.a;
    // c P (row), w = O_up (c P)^T, E phi.
    let cp: Vec<Complex64> = (0..n)
        .map(|col| (0..n).map(|k| c[k] * p[(k, col)]).sum())
        .collect();
    let w: Vec<Complex64> = (0..rows)
        .map(|r| (0..n).map(|k| cp[k] * up[(r, k)]).sum())
        .collect();
    let ephi: Vec<Complex64> = (0..rows)
        .map(|r| (0..n).map(|k| phi[k] * e[(r, k)]).sum())
        .collect();
    let mut x = work.x.subcols_mut(0, 2 * n);
    x.fill(0.0);
    for j in 0..n {
        for r in 0..rows {
            let up_term = ephi[r] * cp[j] - mu * w[r] * phi[j];
            let dn_term = w[r] * phi[j];
            x[(r, j)] += up_term.re;
            x[(r, j + n)] += up_term.im;
            x[(r + l, j)] += dn_term.re;
            x[(r + l, j + n)] += dn_term.im;
        }
    }
    Some(mu)
}

/// Steps 2-3 up to the factors of `G`: `Z` (from `U_perp^T X`), `W = U_perp Z` into
/// `work.w` and `H^T W` into `work.hw` (since `H^T u_k = s_k v_k`, the right singular
/// vectors beyond `n` are never needed).
fn subspace_gradient(subspace: &Subspace, n: usize, work: &mut UncertaintyWork) {
    let size = subspace.size();
    let m = size - n;
    let s = &subspace.s;
    let u_perp = subspace.u.subcols(n, m);
    let mut z = work.z.submatrix_mut(0, 0, m, 2 * n);
    matmul(
        z.rb_mut(),
        Accum::Replace,
        u_perp.transpose(),
        work.x.subcols(0, 2 * n),
        1.0,
        Par::Seq,
    );
    for j in 0..n {
        let sj = s[j];
        for kk in 0..m {
            let sk = s[n + kk];
            let den = sj * sj - sk * sk;
            let f = if den.abs() <= 1e-14 * sj * sj {
                0.0
            } else {
                sj.max(0.0).sqrt() / den
            };
            z[(kk, j)] *= f;
            z[(kk, j + n)] *= f;
        }
    }
    let mut w = work.w.subcols_mut(0, 2 * n);
    matmul(w.rb_mut(), Accum::Replace, u_perp, z.rb(), 1.0, Par::Seq);
    matmul(
        work.hw.subcols_mut(0, 2 * n),
        Accum::Replace,
        subspace.hankel.transpose(),
        w.rb(),
        1.0,
        Par::Seq,
    );
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::identify::ssi_cov::{continuous, order_models};
    use crate::signal::block_hankel;
    use crate::synth::prng::Xoshiro256PlusPlus;

    /// Monte Carlo: over independent realisations of an ambient record of one mode (two
    /// outputs with noise), the spread of the order-2 SSI pole against its first-order
    /// standard deviation, estimated from each record alone.
    #[test]
    fn first_order_standard_deviations_match_monte_carlo_spread() {
        let (fs, n) = (20.0, 8000);
        let (f0, z0) = (2.0, 0.02);
        let w = std::f64::consts::TAU * f0;
        let (r, th) = ((-z0 * w / fs).exp(), w * (1.0 - z0 * z0).sqrt() / fs);
        let (a1, a2) = (2.0 * r * th.cos(), -r * r);
        let runs = 60;
        let (mut fs_, mut zs_, mut sf, mut sz) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
        for run in 0..runs {
            let mut rng = Xoshiro256PlusPlus::stream(77, run);
            let mut q = vec![0.0; n + 200];
            for t in 2..q.len() {
                q[t] = a1 * q[t - 1] + a2 * q[t - 2] + rng.standard_normal();
            }
            let y1: Vec<f64> = q[200..]
                .iter()
                .map(|v| v + 0.5 * rng.standard_normal())
                .collect();
            let y2: Vec<f64> = q[200..]
                .iter()
                .map(|v| -0.6 * v + 0.5 * rng.standard_normal())
                .collect();
            let est = block_hankel(&[&y1, &y2], 10, 16).unwrap();
            let h = &est.hankel;
            let size = h.size();
            let hm = Mat::<f64>::from_fn(size, size, |a, b| h.get(a, b));
            let subspace = Subspace::from_gram(hm, 2, 2).unwrap();
            let models = order_models(&subspace, 2);
            let (_, model) = &models[0];
            let eig = RealEigen::new(model.a.as_ref()).unwrap();
            let k = (0..2).find(|&k| eig.values()[k].im > 0.0).unwrap();
            let (_, f, z) = continuous(eig.values()[k], fs);
            let mut work = UncertaintyWork::new(subspace.size(), 2);
            let u = pole_uncertainty(&subspace, 2, model, k, &est, fs, &mut work).unwrap();
            fs_.push(f);
            zs_.push(z);
            sf.push(u.frequency_std_hz);
            sz.push(u.damping_std);
        }
        let sd = |v: &[f64]| {
            let m = v.iter().sum::<f64>() / v.len() as f64;
            (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (v.len() - 1) as f64).sqrt()
        };
        let rms = |v: &[f64]| (v.iter().map(|x| x * x).sum::<f64>() / v.len() as f64).sqrt();
        let (mc_f, mc_z) = (sd(&fs_), sd(&zs_));
        let (fo_f, fo_z) = (rms(&sf), rms(&sz));
        // 60 runs: the Monte Carlo standard deviation itself is known to about +-10 %, and
        // each first-order value rests on 16 blocks.
        assert!(
            (fo_f / mc_f - 1.0).abs() < 0.3,
            "frequency: first order {fo_f}, Monte Carlo {mc_f}"
        );
        assert!(
            (fo_z / mc_z - 1.0).abs() < 0.3,
            "damping: first order {fo_z}, Monte Carlo {mc_z}"
        );
    }
}
