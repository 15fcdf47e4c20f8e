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

use faer::Mat;
use faer::linalg::solvers::DenseSolveCore;
use realfft::num_complex::Complex64;
use serde::Serialize;

use crate::signal::HankelEstimate;

use super::ssi_cov::{OrderModel, Subspace, continuous};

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

/// The uncertainty of eigenvalue `index` of `model` (order `n`), or `None` if the blocks
/// are too few or a matrix is singular.
pub(crate) fn pole_uncertainty(
    subspace: &Subspace,
    n: usize,
    model: &OrderModel,
    index: usize,
    estimate: &HankelEstimate,
    fs: f64,
) -> Option<PoleUncertainty> {
    let nb = estimate.blocks.len();
    if nb < 2 {
        return None;
    }
    let gradient = eigenvalue_gradient(subspace, n, model, index)?;
    let (mu, g_re, g_im) = gradient;
    let l = subspace.channels;
    let i = estimate.hankel.block_rows;
    let lags = 2 * i; // lags 0..=2i-1; only 1..=2i-1 appear in H
    // Block diagonal sums g_k, k = i + rr - cc.
    let size = l * i;
    let mut gk = vec![Complex64::new(0.0, 0.0); lags * l * l];
    for rr in 0..i {
        for cc in 0..i {
            let k = i + rr - cc;
            for a in 0..l {
                for b in 0..l {
                    let (r, c) = (rr * l + a, cc * l + b);
                    gk[(k * l + a) * l + b] += Complex64::new(g_re[(r, c)], g_im[(r, c)]);
                }
            }
        }
    }
    let _ = size;
    let per = lags * l * l;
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

/// `d mu / d H` (step 3) as real and imaginary parts, with `mu`.
fn eigenvalue_gradient(
    subspace: &Subspace,
    n: usize,
    model: &OrderModel,
    index: usize,
) -> Option<(Complex64, Mat<f64>, Mat<f64>)> {
    let (size, l) = (subspace.size(), subspace.channels);
    let rows = size - l;
    let eig = model.a.eigen().ok()?;
    let mu = eig.S().column_vector()[index];
    let phi_mat = eig.U();
    let left = phi_mat.partial_piv_lu().inverse();
    let phi: Vec<Complex64> = (0..n).map(|r| phi_mat[(r, index)]).collect();
    let c: Vec<Complex64> = (0..n).map(|col| left[(index, col)]).collect();
    let obs = subspace.observability(n);
    let up = obs.subrows(0, rows).to_owned();
    let down = obs.subrows(l, rows).to_owned();
    let gram = up.transpose() * &up;
    let p = gram.partial_piv_lu().inverse();
    if !(0..n).all(|k| p[(k, k)].is_finite()) {
        return None;
    }
    let e = &down - &up * &model.a;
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
    let mut x_re = Mat::<f64>::zeros(size, n);
    let mut x_im = Mat::<f64>::zeros(size, n);
    for r in 0..rows {
        for j in 0..n {
            let up_term = ephi[r] * cp[j] - mu * w[r] * phi[j];
            let dn_term = w[r] * phi[j];
            x_re[(r, j)] += up_term.re;
            x_im[(r, j)] += up_term.im;
            x_re[(r + l, j)] += dn_term.re;
            x_im[(r + l, j)] += dn_term.im;
        }
    }
    let s = &subspace.s;
    let u_perp = subspace.u.subcols(n, size - n);
    let u_n = subspace.u.subcols(0, n);
    let v_n = subspace.v.subcols(0, n);
    // Real and imaginary parts side by side: one product each instead of two.
    let x = Mat::<f64>::from_fn(size, 2 * n, |r, c| {
        if c < n {
            x_re[(r, c)]
        } else {
            x_im[(r, c - n)]
        }
    });
    let y = u_perp.transpose() * &x;
    // Z (real | imaginary).
    let mut z = Mat::<f64>::zeros(size - n, 2 * n);
    for kk in 0..size - n {
        let sk = s[n + kk];
        for j in 0..n {
            let sj = s[j];
            let den = sj * sj - sk * sk;
            if den.abs() <= 1e-14 * sj * sj {
                continue;
            }
            let f = sj.max(0.0).sqrt() / den;
            z[(kk, j)] = y[(kk, j)] * f;
            z[(kk, j + n)] = y[(kk, j + n)] * f;
        }
    }
    // W = U_perp Z; then U_perp (Z S_n) = W S_n and V_perp (S_perp Z) = H^T W, since
    // H^T u_k = s_k v_k: the right singular vectors beyond n are never needed.
    let w = u_perp * &z;
    let r2 = subspace.hankel.transpose() * &w;
    let l1 = Mat::<f64>::from_fn(size, 2 * n, |r, c| w[(r, c)] * s[c % n]);
    let g_re = l1.subcols(0, n) * v_n.transpose() + u_n * r2.subcols(0, n).transpose();
    let g_im = l1.subcols(n, n) * v_n.transpose() + u_n * r2.subcols(n, n).transpose();
    Some((mu, g_re, g_im))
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
            let eig = model.a.eigen().unwrap();
            let k = (0..2)
                .find(|&k| eig.S().column_vector()[k].im > 0.0)
                .unwrap();
            let (_, f, z) = continuous(eig.S().column_vector()[k], fs);
            let u = pole_uncertainty(&subspace, 2, model, k, &est, fs).unwrap();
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
