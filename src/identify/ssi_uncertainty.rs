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
/// (sized for its highest order), so that each pole neither allocates nor zeroes them anew,
/// and the block transforms of the leading singular vectors, which every pole shares.
pub(crate) struct UncertaintyWork {
    /// `Z` (real | imaginary), `(size - n) x 2 n`.
    z: Mat<f64>,
    /// `W = U_perp Z`, `size x 2 n`.
    w: Mat<f64>,
    /// `H^T W`, `size x 2 n`.
    hw: Mat<f64>,
    /// The block-diagonal sums of `G`.
    sums: BlockCorrelation,
}

impl UncertaintyWork {
    /// Buffers for the poles of orders up to `max_order` of `subspace`.
    pub(crate) fn new(subspace: &Subspace, max_order: usize) -> Self {
        let size = subspace.size();
        let max_order = max_order.min(size);
        let m = || Mat::<f64>::zeros(size, 2 * max_order);
        Self {
            z: m(),
            w: m(),
            hw: m(),
            sums: BlockCorrelation::new(subspace, max_order),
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
    let (mu, gk) = block_diagonal_gradient(subspace, n, model, index, work)?;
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
    work: &mut UncertaintyWork,
) -> Option<(Complex64, Vec<Complex64>)> {
    let (mu, rank_two) = observability_gradient(subspace, n, model, index)?;
    subspace_gradient(subspace, n, &rank_two, work);
    let gk = work.sums.gradient(
        work.w.subcols(0, 2 * n),
        work.hw.subcols(0, 2 * n),
        &subspace.s[..n],
    );
    Some((mu, gk))
}

/// The block-diagonal sums of `G = (W S_n) V_n^T + U_n (H^T W)^T` (real and imaginary parts
/// together) by transforms along the block index, without forming `G`.
///
/// An entry of `left right^T` is `sum_c left[rr l + a, c] right[cc l + b, c]`; summed over a
/// block diagonal `rr - cc = d` it is, column by column, the correlation
/// `corr(x, y)[d] = sum_rr x[rr] y[rr - d]` of the block sequences `x = left[. l + a, c]`
/// and `y = right[. l + b, c]`. Correlations are bilinear, so the real and imaginary parts of
/// `W` travel together as one complex sequence, and `corr(x, y)[d] = corr(y, x)[-d]` puts
/// the complex factor of the second term first as well. With DFTs of a length `N >= 2 i - 1`
/// (no wrap-around), `corr(x, y)` for real `y` is the inverse DFT of `X conj(Y)`, and a
/// reversed index `-d` is the reversed frequency. Cost per pole: `2 n l` complex transforms
/// of length `N` and `2 n l^2 N` complex products, against the `4 n (l i)^2` real products
/// of forming both parts of `G`; the transforms of `U_n`, `V_n` are made once per run.
pub(crate) struct BlockCorrelation {
    i: usize,
    l: usize,
    len: usize,
    forward: std::sync::Arc<dyn rustfft::Fft<f64>>,
    inverse: std::sync::Arc<dyn rustfft::Fft<f64>>,
    scratch: Vec<Complex64>,
    /// The sequences being transformed, then the spectrum being inverted.
    buffer: Vec<Complex64>,
    /// Transforms of the columns of `U` and `V` up to the highest order,
    /// `[(column l + channel) N + bin]`.
    u_hat: SplitComplex,
    v_hat: SplitComplex,
    /// Transforms of the columns of `W S_n` and `H^T W` of one pole (same layout).
    w_hat: SplitComplex,
    hw_hat: SplitComplex,
    /// The two terms' spectra, `[(a l + b) N + bin]`.
    first: SplitComplex,
    second: SplitComplex,
}

/// Complex numbers as separate real and imaginary parts (products along them vectorise).
#[derive(Clone)]
struct SplitComplex {
    re: Vec<f64>,
    im: Vec<f64>,
}

impl SplitComplex {
    fn zeros(len: usize) -> Self {
        Self {
            re: vec![0.0; len],
            im: vec![0.0; len],
        }
    }

    fn fill_from(&mut self, values: &[Complex64]) {
        for ((re, im), v) in self.re.iter_mut().zip(&mut self.im).zip(values) {
            *re = v.re;
            *im = v.im;
        }
    }
}

/// `t += x conj(y)` along the bins (the products of `Complex64`, operation for operation).
fn add_conj_products(t: (&mut [f64], &mut [f64]), x: (&[f64], &[f64]), y: (&[f64], &[f64])) {
    let (tr, ti) = t;
    for ((((tr, ti), (xr, xi)), yr), yi) in tr
        .iter_mut()
        .zip(ti.iter_mut())
        .zip(x.0.iter().zip(x.1))
        .zip(y.0)
        .zip(y.1)
    {
        *tr += xr * yr + xi * yi;
        *ti += xi * yr - xr * yi;
    }
}

impl BlockCorrelation {
    /// Transforms for the poles of orders up to `max_order` of `subspace`.
    pub(crate) fn new(subspace: &Subspace, max_order: usize) -> Self {
        let l = subspace.channels.max(1);
        let i = subspace.size() / l;
        let len = (2 * i).max(2);
        let forward = crate::signal::fft_plans::complex_forward(len);
        let inverse = crate::signal::fft_plans::complex_inverse(len);
        let scratch_len = forward
            .get_inplace_scratch_len()
            .max(inverse.get_inplace_scratch_len());
        let zero = Complex64::new(0.0, 0.0);
        let columns = SplitComplex::zeros(max_order * l * len);
        let mut out = Self {
            i,
            l,
            len,
            forward,
            inverse,
            scratch: vec![zero; scratch_len],
            buffer: vec![zero; (max_order * l).max(l * l) * len],
            u_hat: columns.clone(),
            v_hat: columns.clone(),
            w_hat: columns.clone(),
            hw_hat: columns,
            first: SplitComplex::zeros(l * l * len),
            second: SplitComplex::zeros(l * l * len),
        };
        out.transform(max_order, |r, c| Complex64::new(subspace.u[(r, c)], 0.0));
        out.u_hat.fill_from(&out.buffer);
        out.transform(max_order, |r, c| Complex64::new(subspace.v[(r, c)], 0.0));
        out.v_hat.fill_from(&out.buffer);
        out
    }

    /// The block transforms of the `columns` columns `value(row, column)` into `buffer`.
    fn transform(&mut self, columns: usize, value: impl Fn(usize, usize) -> Complex64) {
        let (i, l, len) = (self.i, self.l, self.len);
        let dest = &mut self.buffer[..columns * l * len];
        for c in 0..columns {
            for a in 0..l {
                let seq = &mut dest[(c * l + a) * len..][..len];
                for (rr, slot) in seq[..i].iter_mut().enumerate() {
                    *slot = value(rr * l + a, c);
                }
                seq[i..].fill(Complex64::new(0.0, 0.0));
            }
        }
        self.forward.process_with_scratch(dest, &mut self.scratch);
    }

    /// `g[(k l + a) l + b] = sum_{rr - cc = k - i} G[rr l + a, cc l + b]` (lags `k = 1 ..=
    /// 2 i - 1`; lag 0 stays zero) for `W` and `H^T W` (`size x 2 n`, real | imaginary) and
    /// the leading singular values `s_n`.
    fn gradient(&mut self, w: MatRef<'_, f64>, hw: MatRef<'_, f64>, s: &[f64]) -> Vec<Complex64> {
        let (i, l, len) = (self.i, self.l, self.len);
        let n = s.len();
        self.transform(n, |r, c| {
            Complex64::new(w[(r, c)] * s[c], w[(r, n + c)] * s[c])
        });
        self.w_hat.fill_from(&self.buffer[..n * l * len]);
        self.transform(n, |r, c| Complex64::new(hw[(r, c)], hw[(r, n + c)]));
        self.hw_hat.fill_from(&self.buffer[..n * l * len]);
        for part in [&mut self.first, &mut self.second] {
            part.re.fill(0.0);
            part.im.fill(0.0);
        }
        for a in 0..l {
            for b in 0..l {
                let ab = (a * l + b) * len..(a * l + b + 1) * len;
                for c in 0..n {
                    let at = |ch: usize| (c * l + ch) * len..(c * l + ch + 1) * len;
                    // (W S_n)_a against V_b; (H^T W)_b against U_a, at reversed frequency.
                    add_conj_products(
                        (
                            &mut self.first.re[ab.clone()],
                            &mut self.first.im[ab.clone()],
                        ),
                        (&self.w_hat.re[at(a)], &self.w_hat.im[at(a)]),
                        (&self.v_hat.re[at(b)], &self.v_hat.im[at(b)]),
                    );
                    add_conj_products(
                        (
                            &mut self.second.re[ab.clone()],
                            &mut self.second.im[ab.clone()],
                        ),
                        (&self.hw_hat.re[at(b)], &self.hw_hat.im[at(b)]),
                        (&self.u_hat.re[at(a)], &self.u_hat.im[at(a)]),
                    );
                }
                let (fr, fi) = (&self.first.re[ab.clone()], &self.first.im[ab.clone()]);
                let (sr, si) = (&self.second.re[ab.clone()], &self.second.im[ab.clone()]);
                let spectrum = &mut self.buffer[ab];
                for (k, slot) in spectrum.iter_mut().enumerate() {
                    let rev = (len - k) % len;
                    *slot = Complex64::new(fr[k], fi[k]) + Complex64::new(sr[rev], si[rev]);
                }
            }
        }
        let spectra = &mut self.buffer[..l * l * len];
        self.inverse
            .process_with_scratch(spectra, &mut self.scratch);
        let scale = 1.0 / len as f64;
        let zero = Complex64::new(0.0, 0.0);
        let mut g = vec![zero; 2 * i * l * l];
        for a in 0..l {
            for b in 0..l {
                let t = &spectra[(a * l + b) * len..][..len];
                for k in 1..2 * i {
                    // d = k - i in -(i - 1) ..= i - 1, at index d mod N.
                    g[(k * l + a) * l + b] = t[(k + len - i) % len] * scale;
                }
            }
        }
        g
    }
}

/// `X = d mu / d O` of step 1, of rank two: `X = a1 cp^T + a2 phi^T` with
/// `a1 = [E phi; 0]`, `a2 = [-mu w; 0] + [0; w]` (complex, `size` rows) and `cp = c P`.
struct RankTwo {
    /// `[a1.re, a1.im, a2.re, a2.im]`, `size x 4`.
    a: Mat<f64>,
    cp: Vec<Complex64>,
    phi: Vec<Complex64>,
}

/// Step 1: `X = d mu / d O` as its rank-two factors, with `mu`.
fn observability_gradient(
    subspace: &Subspace,
    n: usize,
    model: &OrderModel,
    index: usize,
) -> Option<(Complex64, RankTwo)> {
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
    let mut a = Mat::<f64>::zeros(size, 4);
    for r in 0..rows {
        let up_term = -mu * w[r];
        a[(r, 0)] = ephi[r].re;
        a[(r, 1)] = ephi[r].im;
        a[(r, 2)] += up_term.re;
        a[(r, 3)] += up_term.im;
        a[(r + l, 2)] += w[r].re;
        a[(r + l, 3)] += w[r].im;
    }
    Some((mu, RankTwo { a, cp, phi }))
}

/// Steps 2-3 up to the factors of `G`: `Z` (from `U_perp^T X = (U_perp^T a1) cp^T +
/// (U_perp^T a2) phi^T`), `W = U_perp Z` into `work.w` and `H^T W` into `work.hw` (since
/// `H^T u_k = s_k v_k`, the right singular vectors beyond `n` are never needed).
fn subspace_gradient(subspace: &Subspace, n: usize, x: &RankTwo, work: &mut UncertaintyWork) {
    let size = subspace.size();
    let m = size - n;
    let s = &subspace.s;
    let u_perp = subspace.u.subcols(n, m);
    let ua = u_perp.transpose() * &x.a;
    let mut z = work.z.submatrix_mut(0, 0, m, 2 * n);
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
            let alpha = Complex64::new(ua[(kk, 0)], ua[(kk, 1)]);
            let beta = Complex64::new(ua[(kk, 2)], ua[(kk, 3)]);
            let y = alpha * x.cp[j] + beta * x.phi[j];
            z[(kk, j)] = y.re * f;
            z[(kk, j + n)] = y.im * f;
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

    /// The block-diagonal sums by transforms equal the sums of `G`'s two parts formed
    /// explicitly (random factors; odd and even block counts, orders below the highest).
    #[test]
    fn block_diagonal_sums_by_transforms_match_the_formed_products() {
        let mut rng = Xoshiro256PlusPlus::stream(5, 0);
        for (i, l, n, max_order) in [(7, 3, 5, 6), (12, 4, 9, 9), (2, 1, 1, 1), (31, 2, 16, 20)] {
            let size = i * l;
            let mut random =
                |rows, cols| Mat::<f64>::from_fn(rows, cols, |_, _| rng.standard_normal());
            let subspace = Subspace {
                u: random(size, size),
                v: random(size, max_order),
                s: (0..size).map(|k| 1.0 / (1.0 + k as f64)).collect(),
                channels: l,
                hankel: random(size, size),
            };
            let (w, hw) = (random(size, 2 * n), random(size, 2 * n));
            let mut sums = BlockCorrelation::new(&subspace, max_order);
            let g = sums.gradient(w.as_ref(), hw.as_ref(), &subspace.s[..n]);
            let mut direct = vec![Complex64::new(0.0, 0.0); 2 * i * l * l];
            for part in 0..2 {
                let ws = Mat::<f64>::from_fn(size, n, |r, c| w[(r, part * n + c)] * subspace.s[c]);
                let g_part = &ws * subspace.v.subcols(0, n).transpose()
                    + subspace.u.subcols(0, n) * hw.subcols(part * n, n).transpose();
                for cc in 0..i {
                    for b in 0..l {
                        for rr in 0..i {
                            for a in 0..l {
                                let v = g_part[(rr * l + a, cc * l + b)];
                                let slot = &mut direct[((i + rr - cc) * l + a) * l + b];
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
            let scale = direct.iter().fold(0.0_f64, |m, v| m.max(v.norm()));
            for (k, (u, v)) in g.iter().zip(&direct).enumerate() {
                assert!(
                    (u - v).norm() <= 1e-13 * scale,
                    "i {i} l {l} n {n} entry {k}: {u} against {v}"
                );
            }
        }
    }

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
            let mut work = UncertaintyWork::new(&subspace, 2);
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
