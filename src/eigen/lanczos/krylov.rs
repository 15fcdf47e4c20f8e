//! The block Krylov basis of one Lanczos run and its steps: the block recurrence with
//! two-pass reorthogonalisation, the Ritz pairs of the active part, locking of converged
//! pairs and the thick restart (see the parent module for the method and references).
//!
//! Column layout of `Q` (M-orthonormal) and `P = M Q`:
//!
//! ```text
//! [0, deflated)        vectors found by earlier runs (deflation only, never returned again)
//! [deflated, locked)   pairs converged and locked in this run (theta in `locked_theta`)
//! [locked, end)        the active basis; its Rayleigh quotient is T[locked..end, locked..end]
//!   [current, end)     the current block
//! [end, end + next)    the next block, once a step has computed it
//! ```

use faer::linalg::matmul::matmul;
use faer::{Accum, Mat, MatRef, Par, Side};

use crate::error::{Error, Result};

use super::Run;

/// Squared-norm ratio below which `M w` is recomputed after the Gram-Schmidt sweeps rather
/// than updated (the update loses `eps / sqrt(ratio)` relative accuracy: 1e-14 here).
const RECOMPUTE_RATIO: f64 = 1e-4;

/// Relative norm below which an orthogonalised column counts as collapsed.
const COLLAPSE: f64 = 1e-10;

/// The basis of one run.
pub(super) struct Krylov<'w> {
    pub(super) q: &'w mut Mat<f64>,
    pub(super) p: &'w mut Mat<f64>,
    /// Block tridiagonal (plus restart arrow) Rayleigh quotient, absolute column indices.
    t: Mat<f64>,
    pub(super) deflated: usize,
    pub(super) locked: usize,
    pub(super) locked_theta: Vec<f64>,
    /// Start of the previous block (local reorthogonalisation pass).
    prev: usize,
    pub(super) current: usize,
    pub(super) end: usize,
    /// Width of the next block (0: the Krylov space is exhausted).
    pub(super) next: usize,
    /// Coupling `R` of the next block to the current one (`next x (end - current)`).
    coupling: Mat<f64>,
}

/// Ritz pairs of the active part of the basis.
pub(super) struct RitzPairs {
    /// Ritz values of `Op`, ascending.
    pub(super) theta: Vec<f64>,
    /// Eigenvectors of the active `T` (columns).
    pub(super) s: Mat<f64>,
    /// `R S[current rows, :]`: the coupling of each Ritz vector to the next block
    /// (`next x active`); its column norms are the residual norms.
    pub(super) next_coupling: Mat<f64>,
    /// Residual norms `||Op y - theta y||_M`.
    pub(super) residual: Vec<f64>,
}

impl<'w> Krylov<'w> {
    /// An empty basis in `q`, `p` (capacity = their column count) with the M-orthonormal
    /// `deflation` vectors (and `mass_deflation = M deflation`) copied in front.
    pub(super) fn new(
        q: &'w mut Mat<f64>,
        p: &'w mut Mat<f64>,
        deflation: MatRef<'_, f64>,
        mass_deflation: MatRef<'_, f64>,
    ) -> Self {
        let nd = deflation.ncols();
        q.as_mut().subcols_mut(0, nd).copy_from(deflation);
        p.as_mut().subcols_mut(0, nd).copy_from(mass_deflation);
        let cap = q.ncols();
        Self {
            q,
            p,
            t: Mat::zeros(cap, cap),
            deflated: nd,
            locked: nd,
            locked_theta: Vec::new(),
            prev: nd,
            current: nd,
            end: nd,
            next: 0,
            coupling: Mat::zeros(0, 0),
        }
    }

    /// Size of the active basis.
    pub(super) fn active(&self) -> usize {
        self.end - self.locked
    }

    /// Advances to the next block after a step (the recurrence continues).
    pub(super) fn advance(&mut self) {
        self.prev = self.current;
        self.current = self.end;
        self.end += self.next;
    }

    /// The Ritz pairs of `T[locked..end, locked..end]`.
    pub(super) fn ritz(&self) -> Result<RitzPairs> {
        let a = self.active();
        let tm = self
            .t
            .as_ref()
            .submatrix(self.locked, self.locked, a, a)
            .to_owned();
        let evd = tm
            .self_adjoint_eigen(Side::Lower)
            .map_err(|e| Error::analysis(format!("Ritz eigen solve failed: {e:?}")))?;
        let s = evd.U().to_owned();
        let theta: Vec<f64> = (0..a).map(|i| evd.S()[i]).collect();
        let wb = self.end - self.current;
        let mut next_coupling = Mat::<f64>::zeros(self.next, a);
        if self.next > 0 {
            matmul(
                next_coupling.as_mut(),
                Accum::Replace,
                self.coupling.as_ref(),
                s.as_ref().subrows(self.current - self.locked, wb),
                1.0,
                Par::Seq,
            );
        }
        let residual = (0..a)
            .map(|i| {
                (0..self.next)
                    .map(|r| next_coupling[(r, i)].powi(2))
                    .sum::<f64>()
                    .sqrt()
            })
            .collect();
        Ok(RitzPairs {
            theta,
            s,
            next_coupling,
            residual,
        })
    }

    /// The active Ritz vectors `indices`, purified with the next block
    /// (`x = Q_act s + Q_next (R s) / theta`, which is `Op y / theta` from the Lanczos
    /// relation, Ericsson 1986), and `M x` from `P` with the same coefficients.
    pub(super) fn purified(&self, ritz: &RitzPairs, indices: &[usize]) -> (Mat<f64>, Mat<f64>) {
        let a = self.active();
        let k = indices.len();
        let sw = Mat::from_fn(a, k, |row, col| ritz.s[(row, indices[col])]);
        let cw = Mat::from_fn(self.next, k, |row, col| {
            let i = indices[col];
            ritz.next_coupling[(row, i)] / ritz.theta[i]
        });
        let combine = |basis: &Mat<f64>| -> Mat<f64> {
            let mut y = Mat::<f64>::zeros(basis.nrows(), k);
            matmul(
                y.as_mut(),
                Accum::Replace,
                basis.as_ref().subcols(self.locked, a),
                sw.as_ref(),
                1.0,
                Par::Seq,
            );
            if self.next > 0 {
                matmul(
                    y.as_mut(),
                    Accum::Add,
                    basis.as_ref().subcols(self.end, self.next),
                    cw.as_ref(),
                    1.0,
                    Par::Seq,
                );
            }
            y
        };
        (combine(self.q), combine(self.p))
    }

    /// The locked vectors `indices` (into `locked_theta`) and `M` times them.
    pub(super) fn locked_vectors(&self, indices: &[usize]) -> (Mat<f64>, Mat<f64>) {
        let n = self.q.nrows();
        let pick = |basis: &Mat<f64>| {
            Mat::from_fn(n, indices.len(), |r, c| {
                basis[(r, self.deflated + indices[c])]
            })
        };
        (pick(self.q), pick(self.p))
    }

    /// Locks the active Ritz vectors `lock` (converged) and restarts thickly with the active
    /// Ritz vectors `keep` and the next block (Wu & Simon 2000): `T` becomes
    /// `diag(theta_keep)` with the coupling of the kept vectors to the next block.
    pub(super) fn lock_and_restart(&mut self, ritz: &RitzPairs, lock: &[usize], keep: &[usize]) {
        let a = self.active();
        let combine = |basis: &Mat<f64>, indices: &[usize]| -> Mat<f64> {
            let s = Mat::from_fn(a, indices.len(), |row, j| ritz.s[(row, indices[j])]);
            let mut y = Mat::<f64>::zeros(basis.nrows(), indices.len());
            matmul(
                y.as_mut(),
                Accum::Replace,
                basis.as_ref().subcols(self.locked, a),
                s.as_ref(),
                1.0,
                Par::Seq,
            );
            y
        };
        let (ql, pl) = (combine(self.q, lock), combine(self.p, lock));
        let (qk, pk) = (combine(self.q, keep), combine(self.p, keep));
        let next_q = self.q.as_ref().subcols(self.end, self.next).to_owned();
        let next_p = self.p.as_ref().subcols(self.end, self.next).to_owned();
        let l0 = self.locked;
        self.q.as_mut().subcols_mut(l0, lock.len()).copy_from(&ql);
        self.p.as_mut().subcols_mut(l0, lock.len()).copy_from(&pl);
        self.locked_theta
            .extend(lock.iter().map(|&i| ritz.theta[i]));
        self.locked = l0 + lock.len();
        let k0 = self.locked;
        self.q.as_mut().subcols_mut(k0, keep.len()).copy_from(&qk);
        self.p.as_mut().subcols_mut(k0, keep.len()).copy_from(&pk);
        let c = k0 + keep.len();
        self.q.as_mut().subcols_mut(c, self.next).copy_from(&next_q);
        self.p.as_mut().subcols_mut(c, self.next).copy_from(&next_p);
        self.t.fill(0.0);
        for (j, &i) in keep.iter().enumerate() {
            self.t[(k0 + j, k0 + j)] = ritz.theta[i];
            for row in 0..self.next {
                let v = ritz.next_coupling[(row, i)];
                self.t[(c + row, k0 + j)] = v;
                self.t[(k0 + j, c + row)] = v;
            }
        }
        self.prev = k0;
        self.current = c;
        self.end = c + self.next;
        self.next = 0;
    }
}

impl Run<'_> {
    /// Fills the first block of `kr` with `Op` applied to the `seeds` (at most `width`) and
    /// random vectors for the rest of the `width` (so it lies in the range of `Op`: no
    /// components in the null space of a singular `M`), orthogonal to everything before it.
    pub(super) fn start_block(
        &mut self,
        kr: &mut Krylov<'_>,
        width: usize,
        seeds: MatRef<'_, f64>,
    ) -> Result<()> {
        let n = kr.q.nrows();
        let k = seeds.ncols().min(width);
        let start = Mat::from_fn(n, width, |i, j| {
            if j < k {
                seeds[(i, j)]
            } else {
                self.rng.uniform()
            }
        });
        let mut w = self.apply(start.as_ref(), None)?;
        for _pass in 0..2 {
            project_out(
                &mut w,
                kr.q.as_ref().subcols(0, kr.locked),
                kr.p.as_ref().subcols(0, kr.locked),
            );
        }
        let at = kr.locked;
        let (kept, _) = self.orthonormalize_block(w, kr, at, &vec![0.0; width])?;
        if kept == 0 {
            return Err(Error::analysis(
                "no start vector survives the mass matrix and the deflation (M = 0?)",
            ));
        }
        kr.prev = at;
        kr.current = at;
        kr.end = at + kept;
        Ok(())
    }

    /// One block step: `W = Op Q_current`, orthogonalised against the basis (a local pass
    /// against the previous and current blocks, the three-term recurrence, then a full pass
    /// against every column including the deflated and locked ones), the diagonal block of `T`
    /// and the next block with its coupling `R`.
    pub(super) fn block_step(&mut self, kr: &mut Krylov<'_>) -> Result<()> {
        let (c, m, prev) = (kr.current, kr.end, kr.prev);
        let wb = m - c;
        let mut w = self.apply(
            kr.q.as_ref().subcols(c, wb),
            Some(kr.p.as_ref().subcols(c, wb)),
        )?;
        let h1 = project_out(
            &mut w,
            kr.q.as_ref().subcols(prev, m - prev),
            kr.p.as_ref().subcols(prev, m - prev),
        );
        let h2 = project_out(
            &mut w,
            kr.q.as_ref().subcols(0, m),
            kr.p.as_ref().subcols(0, m),
        );
        let coefficient = |i: usize, j: usize| {
            let local = if i >= prev { h1[(i - prev, j)] } else { 0.0 };
            h2[(i, j)] + local
        };
        for j in 0..wb {
            for i in 0..wb {
                kr.t[(c + i, c + j)] = coefficient(c + i, j);
            }
        }
        for j in 0..wb {
            for i in 0..j {
                let avg = 0.5 * (kr.t[(c + i, c + j)] + kr.t[(c + j, c + i)]);
                kr.t[(c + i, c + j)] = avg;
                kr.t[(c + j, c + i)] = avg;
            }
        }
        // Squared M-norms of the components removed (for the relative collapse test).
        let removed_sq: Vec<f64> = (0..wb)
            .map(|j| (0..m).map(|i| coefficient(i, j).powi(2)).sum())
            .collect();
        let (width, r) = self.orthonormalize_block(w, kr, m, &removed_sq)?;
        for j in 0..wb {
            for i in 0..width {
                kr.t[(m + i, c + j)] = r[(i, j)];
                kr.t[(c + j, m + i)] = r[(i, j)];
            }
        }
        kr.next = width;
        kr.coupling = r;
        Ok(())
    }

    /// M-orthonormalises the columns of `w` against each other (the caller has already
    /// projected out `Q[:, 0..at]`), stores them in `Q[:, at..]` and `P = M Q`, and returns
    /// the number kept and the coefficient matrix `R` (kept x ncols(w)) with `W = Q_new R` up
    /// to dropped directions. `removed_sq[j]` is the squared M-norm of what the caller removed
    /// from column `j` (for the relative collapse test).
    ///
    /// `M W` is computed once for the block and updated alongside `W` during the
    /// Gram-Schmidt sweeps (recomputed for a column that lost most of its norm, where the
    /// update would carry cancellation error).
    ///
    /// A column whose norm collapses (the Krylov space became invariant in that direction) is
    /// replaced by `Op` applied to a random vector, orthogonalised against everything; if
    /// that also collapses, the space is exhausted and the column is dropped.
    fn orthonormalize_block(
        &mut self,
        mut w: Mat<f64>,
        kr: &mut Krylov<'_>,
        at: usize,
        removed_sq: &[f64],
    ) -> Result<(usize, Mat<f64>)> {
        let n = w.nrows();
        let bw = w.ncols();
        let mut r = Mat::<f64>::zeros(bw, bw);
        let mut mw = Mat::<f64>::zeros(n, bw);
        self.mass_product(mw.as_mut(), w.as_ref());
        let mut kept = 0;
        for jcol in 0..bw {
            let start_sq = dot(w.col_as_slice(jcol), mw.col_as_slice(jcol)).max(0.0);
            let norm0 = (start_sq + removed_sq[jcol]).sqrt();
            let mut coeffs = vec![0.0; kept];
            for _pass in 0..2 {
                for (k, coeff) in coeffs.iter_mut().enumerate() {
                    let c = dot(kr.p.col_as_slice(at + k), w.col_as_slice(jcol));
                    *coeff += c;
                    axpy(w.col_as_slice_mut(jcol), -c, kr.q.col_as_slice(at + k));
                    axpy(mw.col_as_slice_mut(jcol), -c, kr.p.col_as_slice(at + k));
                }
            }
            let mut norm_sq = dot(w.col_as_slice(jcol), mw.col_as_slice(jcol));
            if norm_sq.is_nan() || norm_sq <= RECOMPUTE_RATIO * start_sq {
                // Nearly all of the column was removed: the updated M w would carry the
                // cancellation error eps * sqrt(start / norm); recompute it.
                let col = w.as_ref().subcols(jcol, 1);
                self.mass_product(mw.as_mut().subcols_mut(jcol, 1), col);
                norm_sq = dot(w.col_as_slice(jcol), mw.col_as_slice(jcol));
            }
            let norm = norm_sq.max(0.0).sqrt();
            let collapsed = norm.is_nan() || norm <= COLLAPSE * norm0 || norm == 0.0;
            for (k, &coeff) in coeffs.iter().enumerate() {
                r[(k, jcol)] = coeff;
            }
            if !collapsed {
                store_normalised(
                    kr,
                    at + kept,
                    w.col_as_slice(jcol),
                    mw.col_as_slice(jcol),
                    norm,
                );
                r[(kept, jcol)] = norm;
                kept += 1;
            } else if self.replace_collapsed(kr, at + kept)? {
                // The dropped column contributes nothing: R[kept, jcol] stays 0.
                kept += 1;
            }
        }
        let r = r.as_ref().subrows(0, kept).to_owned();
        Ok((kept, r))
    }

    /// Stores `Op` times a random vector, orthogonalised against `Q[:, 0..col]`, in column
    /// `col`, if it does not collapse too (then the Krylov space is exhausted).
    fn replace_collapsed(&mut self, kr: &mut Krylov<'_>, col: usize) -> Result<bool> {
        let n = kr.q.nrows();
        let random = Mat::from_fn(n, 1, |_, _| self.rng.uniform());
        let mut v = self.apply(random.as_ref(), None)?;
        let mut mv = Mat::<f64>::zeros(n, 1);
        self.mass_product(mv.as_mut(), v.as_ref());
        let v0 = dot(v.col_as_slice(0), mv.col_as_slice(0)).max(0.0).sqrt();
        for _pass in 0..2 {
            project_out(
                &mut v,
                kr.q.as_ref().subcols(0, col),
                kr.p.as_ref().subcols(0, col),
            );
        }
        self.mass_product(mv.as_mut(), v.as_ref());
        let vn = dot(v.col_as_slice(0), mv.col_as_slice(0)).max(0.0).sqrt();
        if vn > COLLAPSE * v0 && vn > 0.0 {
            store_normalised(kr, col, v.col_as_slice(0), mv.col_as_slice(0), vn);
            return Ok(true);
        }
        Ok(false)
    }
}

/// Removes from `w` its M-components along `q` (with `p = M q`): `h = p^T w`, `w -= q h`.
/// Returns `h`.
pub(super) fn project_out(w: &mut Mat<f64>, q: MatRef<'_, f64>, p: MatRef<'_, f64>) -> Mat<f64> {
    let mut h = Mat::<f64>::zeros(q.ncols(), w.ncols());
    if q.ncols() == 0 {
        return h;
    }
    matmul(
        h.as_mut(),
        Accum::Replace,
        p.transpose(),
        w.as_ref(),
        1.0,
        Par::Seq,
    );
    matmul(w.as_mut(), Accum::Add, q, h.as_ref(), -1.0, Par::Seq);
    h
}

/// Stores `x / norm` in `Q[:, col]` and `mx / norm` in `P[:, col]`.
fn store_normalised(kr: &mut Krylov<'_>, col: usize, x: &[f64], mx: &[f64], norm: f64) {
    let inv = 1.0 / norm;
    for (dst, &v) in kr.q.col_as_slice_mut(col).iter_mut().zip(x) {
        *dst = v * inv;
    }
    for (dst, &v) in kr.p.col_as_slice_mut(col).iter_mut().zip(mx) {
        *dst = v * inv;
    }
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

fn axpy(y: &mut [f64], alpha: f64, x: &[f64]) {
    for (yi, xi) in y.iter_mut().zip(x) {
        *yi += alpha * xi;
    }
}

/// SplitMix64 (Steele, Lea & Flood 2014): a small, fast, deterministic generator for the
/// random start vectors (no statistical quality is needed, only reproducibility).
pub(super) struct SplitMix64(u64);

impl SplitMix64 {
    pub(super) fn new(seed: u64) -> Self {
        Self(seed)
    }

    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }

    /// Uniform in [-1, 1).
    pub(super) fn uniform(&mut self) -> f64 {
        (self.next() >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn random_generator_is_uniform_in_the_unit_interval() {
        let mut rng = SplitMix64::new(1);
        let v: Vec<f64> = (0..10_000).map(|_| rng.uniform()).collect();
        assert!(v.iter().all(|x| (-1.0..1.0).contains(x)));
        let mean = v.iter().sum::<f64>() / v.len() as f64;
        assert!(mean.abs() < 0.03, "{mean}");
    }
}
