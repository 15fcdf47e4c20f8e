//! The block Lanczos iteration on `Op = (K - sigma M)^{-1} M` with `M`-inner products: block
//! recurrence with two-pass reorthogonalisation, Ritz extraction, thick restarts, locking of
//! dominant converged pairs, deflated passes, purification and the final Rayleigh-Ritz step
//! (see the parent module for the method and references).

use faer::linalg::matmul::matmul;
use faer::{Accum, Mat, MatRef, Par, Side};

use crate::error::{Error, Result};

use super::super::dense::dense_eigen_matrices;
use super::super::pencil::{backward_error, sym_matmul};
use super::super::{ModeSet, normalise_signs};
use super::{Prelocked, Run, SolveStats, Workspace};

/// How a Lanczos run ended (errors aside).
pub(super) enum Outcome {
    /// The wanted pairs converged.
    Converged(RitzResult),
    /// The Krylov space became invariant before `count` pairs were found: either fewer
    /// eigenvalues exist above the shift, or the shift sits so close to an eigenvalue that
    /// every other direction drowned in rounding.
    Exhausted {
        /// Pairs with eigenvalues above the shift in the invariant space.
        found: usize,
        /// Dimension of the invariant space.
        basis: usize,
    },
}

/// The Lanczos result before the final Rayleigh-Ritz step.
pub(super) struct RitzResult {
    /// Purified Ritz vectors of the wanted pairs (n x count).
    pub(super) vectors: Mat<f64>,
    /// `M` times the vectors (from `P = M Q`, no extra products).
    pub(super) mass_vectors: Mat<f64>,
    /// Converged eigenvalues `sigma + 1/theta` of pairs found but not wanted (for the Sturm
    /// check's `known_beyond`).
    pub(super) extra_eigenvalues: Vec<f64>,
}

impl Run<'_> {
    pub(super) fn block_lanczos(
        &mut self,
        shift: f64,
        count: usize,
        prelocked: Option<&Prelocked>,
    ) -> Result<Outcome> {
        let mut work = std::mem::take(self.work);
        let result = self.block_lanczos_in(&mut work, shift, count, prelocked);
        *self.work = work;
        result
    }

    fn block_lanczos_in(
        &mut self,
        work: &mut Workspace,
        shift: f64,
        count: usize,
        prelocked: Option<&Prelocked>,
    ) -> Result<Outcome> {
        let n = self.factor.dim();
        let b = self.options.block_size.min(n);
        let default_basis = (2 * count + 2 * b).max(8 * b);
        let requested = self.options.basis_size.unwrap_or(default_basis);
        let pre = prelocked.map_or(0, |p| p.theta.len());
        let m_max = (requested + pre).min(n);
        if m_max < n && m_max < count + 3 * b {
            return Err(Error::parameter(
                "basis size",
                format!(
                    "must be at least count + 3 * block size = {} (or the dimension {n}), got \
                     {requested}",
                    count + 3 * b
                ),
            ));
        }
        let tol = self.options.tolerance;
        let lock_tol = tol.min(LOCK_TOLERANCE);
        let cap = m_max + b;
        // Basis Q (M-orthonormal) and P = M Q. Columns 0..nl are locked Ritz vectors,
        // nl..m the active basis whose Rayleigh quotient is T[nl..m, nl..m]; the current block
        // is c..m and the next block (once computed) m..m + width.
        work.ensure(n, cap);
        let Workspace { q, p } = work;
        let (q, p): (&mut Mat<f64>, &mut Mat<f64>) = (q, p);
        let mut t = Mat::<f64>::zeros(cap, cap);
        let mut locked_theta: Vec<f64> = Vec::new();
        let mut lock_events = 0;
        // A different random stream for a deflated second pass.
        let mut rng = SplitMix64::new(self.options.seed ^ (pre as u64).wrapping_mul(0x9e37_79b9));
        if let Some(pl) = prelocked {
            q.as_mut().subcols_mut(0, pre).copy_from(&pl.vectors);
            p.as_mut().subcols_mut(0, pre).copy_from(&pl.mass_vectors);
            locked_theta.extend_from_slice(&pl.theta);
        }
        let mut nl = pre;

        // Start block: Op applied to random vectors, so it lies in the range of Op (no
        // components in the null space of a singular M), orthogonal to locked vectors.
        let start = Mat::from_fn(n, b, |_, _| rng.uniform());
        let mut w = self.apply(start.as_ref(), None)?;
        for _pass in 0..2 {
            project_out(&mut w, q.as_ref().subcols(0, nl), p.as_ref().subcols(0, nl));
        }
        let (width, _r) = self.orthonormalize_block(w, q, p, nl, &vec![0.0; b], &mut rng)?;
        if width == 0 {
            return Err(Error::analysis(
                "no start vector survives the mass matrix and the deflation (M = 0?)",
            ));
        }
        let mut c = nl;
        let mut m = nl + width;
        // Start of the previous block, for the local orthogonalisation pass.
        let mut prev = nl;
        let mut steps = 0;
        loop {
            steps += 1;
            self.stats.block_steps += 1;
            if steps > self.options.max_iterations {
                return Err(Error::analysis(format!(
                    "shift-invert Lanczos did not converge {count} modes within {} block steps \
                     (max iterations); raise it or the basis size",
                    self.options.max_iterations
                )));
            }
            self.stats.basis_size = self.stats.basis_size.max(m);
            let w_block = m - c;
            let mut w = self.apply(
                q.as_ref().subcols(c, w_block),
                Some(p.as_ref().subcols(c, w_block)),
            )?;
            // Local pass against the previous and current blocks (the three-term recurrence;
            // after a restart `prev` is the first active column and the pass covers the kept
            // Ritz vectors, which the new block couples to), then a full pass against the
            // whole basis including the locked vectors.
            let h1 = project_out(
                &mut w,
                q.as_ref().subcols(prev, m - prev),
                p.as_ref().subcols(prev, m - prev),
            );
            let h2 = project_out(&mut w, q.as_ref().subcols(0, m), p.as_ref().subcols(0, m));
            let coefficient = |i: usize, j: usize| {
                let local = if i >= prev { h1[(i - prev, j)] } else { 0.0 };
                h2[(i, j)] + local
            };
            // Diagonal block of T (symmetrised).
            for j in 0..w_block {
                for i in 0..w_block {
                    t[(c + i, c + j)] = coefficient(c + i, j);
                }
            }
            for j in 0..w_block {
                for i in 0..j {
                    let avg = 0.5 * (t[(c + i, c + j)] + t[(c + j, c + i)]);
                    t[(c + i, c + j)] = avg;
                    t[(c + j, c + i)] = avg;
                }
            }
            // Squared M-norms of the components removed so far (for the collapse test).
            let removed_sq: Vec<f64> = (0..w_block)
                .map(|j| (0..m).map(|i| coefficient(i, j).powi(2)).sum())
                .collect();
            // Next block Q[:, m..m + width] and the coupling R (width x w_block).
            let (width, r) = self.orthonormalize_block(w, q, p, m, &removed_sq, &mut rng)?;
            for j in 0..w_block {
                for i in 0..width {
                    t[(m + i, c + j)] = r[(i, j)];
                    t[(c + j, m + i)] = r[(i, j)];
                }
            }
            let exhausted = width == 0;

            // Ritz pairs of the active part T[nl..m, nl..m].
            let a = m - nl;
            let tm = t.as_ref().submatrix(nl, nl, a, a).to_owned();
            let evd = tm
                .self_adjoint_eigen(Side::Lower)
                .map_err(|e| Error::analysis(format!("Ritz eigen solve failed: {e:?}")))?;
            let s = evd.U();
            let theta: Vec<f64> = (0..a).map(|i| evd.S()[i]).collect();
            // Residual norms ||R S[c..m, i]||.
            let coupling_of = |i: usize| -> Vec<f64> {
                (0..width)
                    .map(|row| {
                        (0..w_block)
                            .map(|j| r[(row, j)] * s[(c - nl + j, i)])
                            .sum::<f64>()
                    })
                    .collect()
            };
            let resid: Vec<f64> = (0..a)
                .map(|i| {
                    if exhausted {
                        0.0
                    } else {
                        coupling_of(i).iter().map(|v| v * v).sum::<f64>().sqrt()
                    }
                })
                .collect();
            let converged = |i: usize| resid[i] <= tol * theta[i].abs();
            // Candidates: locked pairs and active Ritz pairs with positive theta (eigenvalues
            // above the shift), largest theta first.
            let mut order: Vec<Candidate> = locked_theta
                .iter()
                .enumerate()
                .map(|(i, &th)| Candidate::Locked(i, th))
                .chain(
                    (0..a)
                        .filter(|&i| theta[i] > 0.0)
                        .map(|i| Candidate::Active(i, theta[i])),
                )
                .collect();
            order.sort_by(|x, y| y.theta().total_cmp(&x.theta()));
            let is_converged = |cand: &Candidate| match *cand {
                Candidate::Locked(..) => true,
                Candidate::Active(i, _) => converged(i),
            };
            // In a deflated pass the locked modes alone may fill the wanted set before the
            // new Krylov space has grown; require its largest Ritz value to have converged
            // too (Lanczos finds the extreme eigenvalue of the deflated operator first, so
            // if it lies below the wanted ones nothing was missed).
            let deflated_ready = pre == 0
                || exhausted
                || (0..a)
                    .filter(|&i| theta[i] > 0.0)
                    .max_by(|&x, &y| theta[x].total_cmp(&theta[y]))
                    .is_none_or(converged);
            let done =
                deflated_ready && order.len() >= count && order[..count].iter().all(is_converged);
            if done {
                let wanted = &order[..count];
                let extra: Vec<f64> = order[count..]
                    .iter()
                    .filter(|cand| is_converged(cand))
                    .map(|cand| shift + 1.0 / cand.theta())
                    .collect();
                // Active: Y = Q S_w, purified X = Y + Q_next (R S_last) / theta; locked:
                // the stored vectors.
                // Coefficients of all wanted vectors in [Q_act, Q_next]: locked vectors are
                // copied. M X follows from P = M Q with the same coefficients.
                let active: Vec<(usize, usize, f64)> = wanted
                    .iter()
                    .enumerate()
                    .filter_map(|(j, cand)| match *cand {
                        Candidate::Active(i, th) => Some((j, i, th)),
                        Candidate::Locked(..) => None,
                    })
                    .collect();
                let ka = active.len();
                let sw = Mat::from_fn(a, ka, |row, col| s[(row, active[col].1)]);
                let cw = Mat::from_fn(width, ka, |row, col| {
                    let (_, i, th) = active[col];
                    coupling_of(i)[row] / th
                });
                let combine = |basis: &Mat<f64>| -> Mat<f64> {
                    let mut y = Mat::<f64>::zeros(n, ka);
                    matmul(
                        y.as_mut(),
                        Accum::Replace,
                        basis.as_ref().subcols(nl, a),
                        sw.as_ref(),
                        1.0,
                        Par::Seq,
                    );
                    if !exhausted {
                        matmul(
                            y.as_mut(),
                            Accum::Add,
                            basis.as_ref().subcols(m, width),
                            cw.as_ref(),
                            1.0,
                            Par::Seq,
                        );
                    }
                    y
                };
                let (ya, pa) = (combine(q), combine(p));
                if ka == count {
                    // Only active pairs (the usual case): already in the wanted order.
                    return Ok(Outcome::Converged(RitzResult {
                        vectors: ya,
                        mass_vectors: pa,
                        extra_eigenvalues: extra,
                    }));
                }
                let mut x = Mat::<f64>::zeros(n, count);
                let mut mx = Mat::<f64>::zeros(n, count);
                for (col, &(j, _, _)) in active.iter().enumerate() {
                    x.col_as_slice_mut(j).copy_from_slice(ya.col_as_slice(col));
                    mx.col_as_slice_mut(j).copy_from_slice(pa.col_as_slice(col));
                }
                for (j, cand) in wanted.iter().enumerate() {
                    if let Candidate::Locked(i, _) = *cand {
                        x.col_as_slice_mut(j).copy_from_slice(q.col_as_slice(i));
                        mx.col_as_slice_mut(j).copy_from_slice(p.col_as_slice(i));
                    }
                }
                return Ok(Outcome::Converged(RitzResult {
                    vectors: x,
                    mass_vectors: mx,
                    extra_eigenvalues: extra,
                }));
            }
            if exhausted {
                return Ok(Outcome::Exhausted {
                    found: order.len(),
                    basis: m,
                });
            }

            // Dominant locking: pairs whose theta exceeds the count-th wanted one by a
            // large factor (rigid-body modes just above a shift close to zero) make the
            // small eigenproblem of T graded, and its absolute rounding error eps * max theta
            // would limit the accuracy of the wanted small-theta vectors. Once all such pairs
            // are converged to `lock_tol`, lock them and restart the active iteration from
            // the remaining wanted Ritz vectors, so that the new T no longer contains them.
            let theta_ref = order
                .get(count.min(order.len()).saturating_sub(1))
                .map_or(0.0, Candidate::theta);
            let dominant: Vec<usize> = (0..a)
                .filter(|&i| theta_ref > 0.0 && theta[i] > DOMINANCE * theta_ref)
                .collect();
            let dominant_ready = !dominant.is_empty()
                && dominant
                    .iter()
                    .all(|&i| resid[i] <= lock_tol * theta[i].abs())
                && lock_events < MAX_LOCK_EVENTS
                && nl + dominant.len() + b <= m_max;
            if dominant_ready {
                lock_events += 1;
                // Locked vectors: Y_d = Q_act S_d.
                let sd = Mat::from_fn(a, dominant.len(), |row, j| s[(row, dominant[j])]);
                let mut yd = Mat::<f64>::zeros(n, dominant.len());
                let mut pd = Mat::<f64>::zeros(n, dominant.len());
                let q_act = q.as_ref().subcols(nl, a);
                let p_act = p.as_ref().subcols(nl, a);
                matmul(
                    yd.as_mut(),
                    Accum::Replace,
                    q_act,
                    sd.as_ref(),
                    1.0,
                    Par::Seq,
                );
                matmul(
                    pd.as_mut(),
                    Accum::Replace,
                    p_act,
                    sd.as_ref(),
                    1.0,
                    Par::Seq,
                );
                // New start block: sums of the remaining wanted Ritz vectors (grouped
                // round-robin into b columns) keep every wanted direction in the new
                // Krylov space.
                let rest: Vec<usize> = order
                    .iter()
                    .filter_map(|cand| match *cand {
                        Candidate::Active(i, _) if !dominant.contains(&i) => Some(i),
                        _ => None,
                    })
                    .take(count.max(b))
                    .collect();
                let groups = b.min(rest.len()).max(1);
                let sr = Mat::from_fn(a, groups, |row, g| {
                    rest.iter()
                        .enumerate()
                        .filter(|(k, _)| k % groups == g)
                        .map(|(_, &i)| s[(row, i)])
                        .sum::<f64>()
                });
                let mut start = Mat::<f64>::zeros(n, groups);
                matmul(
                    start.as_mut(),
                    Accum::Replace,
                    q_act,
                    sr.as_ref(),
                    1.0,
                    Par::Seq,
                );
                let d = dominant.len();
                q.as_mut().subcols_mut(nl, d).copy_from(&yd);
                p.as_mut().subcols_mut(nl, d).copy_from(&pd);
                for &i in &dominant {
                    locked_theta.push(theta[i]);
                }
                nl += d;
                for _pass in 0..2 {
                    project_out(
                        &mut start,
                        q.as_ref().subcols(0, nl),
                        p.as_ref().subcols(0, nl),
                    );
                }
                let (width, _) =
                    self.orthonormalize_block(start, q, p, nl, &vec![0.0; groups], &mut rng)?;
                if width == 0 {
                    return Err(Error::analysis(
                        "restart after locking found no new direction",
                    ));
                }
                t.fill(0.0);
                prev = nl;
                c = nl;
                m = nl + width;
                continue;
            }

            if m + width > m_max {
                // Thick restart: keep the locked vectors, the best active Ritz vectors and
                // the coupling of the new block to them.
                self.stats.restarts += 1;
                let room = m_max.saturating_sub(nl + 2 * b).max(1);
                let active_keep = ((a + count) / 2).max(count + b).min(room).min(a).max(1);
                // The largest theta first (the wanted ones).
                let mut order_all: Vec<usize> = (0..a).collect();
                order_all.sort_by(|&x, &y| theta[y].total_cmp(&theta[x]));
                let kept = &order_all[..active_keep];
                let sk = Mat::from_fn(a, active_keep, |row, j| s[(row, kept[j])]);
                let mut y = Mat::<f64>::zeros(n, active_keep);
                let mut py = Mat::<f64>::zeros(n, active_keep);
                let q_act = q.as_ref().subcols(nl, a);
                let p_act = p.as_ref().subcols(nl, a);
                matmul(
                    y.as_mut(),
                    Accum::Replace,
                    q_act,
                    sk.as_ref(),
                    1.0,
                    Par::Seq,
                );
                matmul(
                    py.as_mut(),
                    Accum::Replace,
                    p_act,
                    sk.as_ref(),
                    1.0,
                    Par::Seq,
                );
                let next_q = q.as_ref().subcols(m, width).to_owned();
                let next_p = p.as_ref().subcols(m, width).to_owned();
                q.as_mut().subcols_mut(nl, active_keep).copy_from(&y);
                p.as_mut().subcols_mut(nl, active_keep).copy_from(&py);
                let c_new = nl + active_keep;
                q.as_mut().subcols_mut(c_new, width).copy_from(&next_q);
                p.as_mut().subcols_mut(c_new, width).copy_from(&next_p);
                t.fill(0.0);
                for (j, &i) in kept.iter().enumerate() {
                    t[(nl + j, nl + j)] = theta[i];
                    let coupling = coupling_of(i);
                    for (row, &v) in coupling.iter().enumerate() {
                        t[(c_new + row, nl + j)] = v;
                        t[(nl + j, c_new + row)] = v;
                    }
                }
                prev = nl;
                c = c_new;
                m = c_new + width;
            } else {
                prev = c;
                c = m;
                m += width;
            }
        }
    }

    /// M-orthonormalises the columns of `w` against each other (the caller has already
    /// projected out `Q[:, 0..start]`), stores them in `Q[:, start..]` and `P = M Q`, and
    /// returns the number kept and the coefficient matrix `R` (kept x ncols(w)) with
    /// `W = Q_new R` up to dropped directions. `removed_sq[j]` is the squared M-norm of what
    /// the caller removed from column `j` (for the relative collapse test).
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
        q: &mut Mat<f64>,
        p: &mut Mat<f64>,
        start: usize,
        removed_sq: &[f64],
        rng: &mut SplitMix64,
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
                    let c = dot(p.col_as_slice(start + k), w.col_as_slice(jcol));
                    *coeff += c;
                    axpy(w.col_as_slice_mut(jcol), -c, q.col_as_slice(start + k));
                    axpy(mw.col_as_slice_mut(jcol), -c, p.col_as_slice(start + k));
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
                    q,
                    p,
                    start + kept,
                    w.col_as_slice(jcol),
                    mw.col_as_slice(jcol),
                    norm,
                );
                r[(kept, jcol)] = norm;
                kept += 1;
                continue;
            }
            // Replacement: Op * random, orthogonalised against the basis and the new columns.
            let random = Mat::from_fn(n, 1, |_, _| rng.uniform());
            let mut v = self.apply(random.as_ref(), None)?;
            let total = start + kept;
            let mut mv = Mat::<f64>::zeros(n, 1);
            self.mass_product(mv.as_mut(), v.as_ref());
            let v0 = dot(v.col_as_slice(0), mv.col_as_slice(0)).max(0.0).sqrt();
            for _pass in 0..2 {
                project_out(
                    &mut v,
                    q.as_ref().subcols(0, total),
                    p.as_ref().subcols(0, total),
                );
            }
            self.mass_product(mv.as_mut(), v.as_ref());
            let vn = dot(v.col_as_slice(0), mv.col_as_slice(0)).max(0.0).sqrt();
            if vn > COLLAPSE * v0 && vn > 0.0 {
                store_normalised(
                    q,
                    p,
                    start + kept,
                    v.col_as_slice(0),
                    mv.col_as_slice(0),
                    vn,
                );
                // The dropped column contributes nothing: R[kept, jcol] stays 0.
                kept += 1;
            }
        }
        let r = r.as_ref().subrows(0, kept).to_owned();
        Ok((kept, r))
    }

    /// Rayleigh-Ritz of `(K, M)` on the columns of `x` (with `mx = M x`); returns the mode set with
    /// Rayleigh-quotient eigenvalues, M-orthonormal vectors and backward errors.
    pub(super) fn rayleigh_ritz(&mut self, x: Mat<f64>, mx: Mat<f64>) -> Result<ModeSet> {
        let n = x.nrows();
        let k = x.ncols();
        let mut kx = Mat::<f64>::zeros(n, k);
        sym_matmul(kx.as_mut(), self.stiffness, x.as_ref(), 1.0, false);
        let mut kr = Mat::<f64>::zeros(k, k);
        let mut mr = Mat::<f64>::zeros(k, k);
        matmul(
            kr.as_mut(),
            Accum::Replace,
            x.transpose(),
            kx.as_ref(),
            1.0,
            Par::Seq,
        );
        matmul(
            mr.as_mut(),
            Accum::Replace,
            x.transpose(),
            mx.as_ref(),
            1.0,
            Par::Seq,
        );
        let small = dense_eigen_matrices(kr.as_ref(), mr.as_ref())
            .map_err(|e| Error::analysis(format!("final Rayleigh-Ritz step failed: {e}")))?;
        if small.len() != k {
            return Err(Error::analysis(
                "final Rayleigh-Ritz step: the Ritz vectors are linearly dependent in the M norm",
            ));
        }
        let z = &small.vectors;
        let mut vectors = Mat::<f64>::zeros(n, k);
        matmul(
            vectors.as_mut(),
            Accum::Replace,
            x.as_ref(),
            z.as_ref(),
            1.0,
            Par::Seq,
        );
        let mut kv = Mat::<f64>::zeros(n, k);
        let mut mv = Mat::<f64>::zeros(n, k);
        matmul(
            kv.as_mut(),
            Accum::Replace,
            kx.as_ref(),
            z.as_ref(),
            1.0,
            Par::Seq,
        );
        matmul(
            mv.as_mut(),
            Accum::Replace,
            mx.as_ref(),
            z.as_ref(),
            1.0,
            Par::Seq,
        );
        let eigenvalues = small.eigenvalues.clone();
        let residuals: Vec<f64> = (0..k)
            .map(|j| {
                backward_error(
                    kv.col_as_slice(j),
                    mv.col_as_slice(j),
                    vectors.col_as_slice(j),
                    eigenvalues[j],
                    self.norm_k,
                    self.norm_m,
                )
            })
            .collect();
        normalise_signs(&mut vectors);
        Ok(ModeSet {
            eigenvalues,
            vectors,
            residuals,
            sturm: None,
            shift: None,
            notes: Vec::new(),
            stats: SolveStats::default(),
        })
    }
}

/// A Ritz pair known to the iteration: locked (index into the locked vectors) or active
/// (index into the eigenpairs of the active T), with its theta.
#[derive(Debug, Clone, Copy)]
enum Candidate {
    Locked(usize, f64),
    Active(usize, f64),
}

impl Candidate {
    fn theta(&self) -> f64 {
        match *self {
            Self::Locked(_, t) | Self::Active(_, t) => t,
        }
    }
}

/// Ratio of theta above the count-th wanted one beyond which converged pairs are locked out
/// of the active iteration (see "dominant locking" in `block_lanczos`).
const DOMINANCE: f64 = 100.0;

/// Relative residual a pair must reach before it is locked.
const LOCK_TOLERANCE: f64 = 1e-13;

/// At most this many locking restarts per solve.
const MAX_LOCK_EVENTS: usize = 3;

/// Squared-norm ratio below which `M w` is recomputed after the Gram-Schmidt sweeps rather
/// than updated (the update loses `eps / sqrt(ratio)` relative accuracy: 1e-14 here).
const RECOMPUTE_RATIO: f64 = 1e-4;

/// Relative norm below which an orthogonalised column counts as collapsed.
const COLLAPSE: f64 = 1e-10;

/// Removes from `w` its M-components along `q` (with `p = M q`): `h = p^T w`, `w -= q h`.
/// Returns `h`.
fn project_out(w: &mut Mat<f64>, q: MatRef<'_, f64>, p: MatRef<'_, f64>) -> Mat<f64> {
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
fn store_normalised(
    q: &mut Mat<f64>,
    p: &mut Mat<f64>,
    col: usize,
    x: &[f64],
    mx: &[f64],
    norm: f64,
) {
    let inv = 1.0 / norm;
    for (dst, &v) in q.col_as_slice_mut(col).iter_mut().zip(x) {
        *dst = v * inv;
    }
    for (dst, &v) in p.col_as_slice_mut(col).iter_mut().zip(mx) {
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
struct SplitMix64(u64);

impl SplitMix64 {
    fn new(seed: u64) -> Self {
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
    fn uniform(&mut self) -> f64 {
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
