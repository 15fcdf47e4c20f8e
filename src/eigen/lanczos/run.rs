//! One Lanczos run at a fixed shift: block steps until the wanted Ritz pairs converge, with
//! locking of converged pairs, thick restarts, and an early exit when convergence stalls (a
//! tight cluster far from the shift), which hands the driver a place for a better shift.

use faer::{Mat, MatRef};

use crate::error::{Error, Result};

use super::krylov::{Krylov, RitzPairs, SplitMix64};
use super::{Run, Workspace};

/// Ratio of theta above the wanted ones beyond which converged pairs are locked at once
/// (rigid-body modes just above a shift close to zero): they make the small eigenproblem of
/// `T` graded, and its absolute rounding error `eps * max theta` would limit the accuracy of
/// the wanted small-theta vectors.
const DOMINANCE: f64 = 100.0;

/// Relative residual a pair must reach before it is locked (at most the convergence
/// tolerance). A locked vector is kept as it was, without the purification of the pairs
/// returned from the active basis, so it must be converged further than they are.
const LOCK_TOLERANCE: f64 = 1e-13;

/// At most this many immediate (dominant) locking events per run.
const MAX_DOMINANT_LOCKS: usize = 3;

/// Block steps without a new converged pair at the convergence frontier after which a run
/// may count as stalled.
const PATIENCE: usize = 4;

/// A run without frontier progress for [`PATIENCE`] steps counts as stalled when the frontier
/// pair's residual, at its rate over those steps, would need more than this many further
/// steps to converge. A new shift costs a factorisation (a few block steps here) and the next
/// run starts from the frontier's Ritz vectors, so moving is cheap when convergence is slow.
const STALL_HORIZON: f64 = 8.0;

/// Which Ritz pairs a run wants.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum Side {
    /// Eigenvalues above the shift (theta > 0), closest first.
    Above,
    /// Eigenvalues at or above `lowest` on either side of the shift: first those below the
    /// shift (every pair found before is deflated, so they are eigenvalues the earlier runs
    /// missed and lower than any above the shift), closest first, then those above it,
    /// closest first.
    Around {
        /// Lowest eigenvalue of interest, rad^2/s^2.
        lowest: f64,
    },
}

/// What one run computes.
#[derive(Debug, Clone, Copy)]
pub(super) struct RunSpec {
    /// The shift (the factor of `K - shift M` is current).
    pub(super) shift: f64,
    /// Number of new pairs wanted.
    pub(super) want: usize,
    /// Which pairs.
    pub(super) side: Side,
    /// Block size.
    pub(super) block: usize,
    /// Basis size (locked in this run plus active) before a thick restart.
    pub(super) basis: usize,
    /// Salt of the random start block (each run of a solve gets its own).
    pub(super) salt: u64,
}

/// How a run ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum RunStatus {
    /// The wanted pairs converged.
    Converged,
    /// Convergence stalled; the converged pairs so far are returned with a hint.
    Stalled,
    /// The Krylov space became invariant: every pair it holds is returned.
    Exhausted {
        /// Dimension of the invariant space (including deflated vectors).
        basis: usize,
    },
}

/// Where a stalled run got stuck: the Ritz value (rad^2/s^2) of the first unconverged pair
/// (the convergence frontier).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Hint {
    pub(super) eigenvalue: f64,
}

/// The converged pairs of a run, most wanted first.
pub(super) struct RunResult {
    pub(super) status: RunStatus,
    /// Vectors (M-orthonormal, orthogonal to the deflated ones).
    pub(super) vectors: Mat<f64>,
    /// `M` times the vectors.
    pub(super) mass_vectors: Mat<f64>,
    /// Eigenvalue estimates `shift + 1 / theta`, rad^2/s^2.
    pub(super) eigenvalues: Vec<f64>,
    /// The frontier of a stalled run.
    pub(super) hint: Option<Hint>,
    /// The unconverged Ritz vectors at the frontier of a stalled run (at most a block), to
    /// start the next run from: the Krylov space of this run is not wasted.
    pub(super) seeds: Mat<f64>,
}

/// A Ritz pair the run knows: locked in this run (index into the locked vectors) or active.
#[derive(Debug, Clone, Copy)]
enum Candidate {
    Locked(usize, f64),
    Active(usize, f64),
}

impl Candidate {
    fn theta(self) -> f64 {
        match self {
            Self::Locked(_, t) | Self::Active(_, t) => t,
        }
    }
}

/// Convergence progress for the stall test.
struct Progress {
    /// Step of the last frontier advance.
    last_step: usize,
    frontier: usize,
    /// Relative residual of the frontier pair at each step since the last advance.
    history: Vec<f64>,
}

impl Progress {
    /// Records step `step` with the frontier (number of leading converged candidates) and the
    /// frontier pair's relative residual; returns whether the run has stalled.
    fn stalled(&mut self, step: usize, frontier: usize, residual: f64, tolerance: f64) -> bool {
        if frontier > self.frontier {
            self.last_step = step;
            self.frontier = frontier;
            self.history.clear();
        }
        self.history.push(residual);
        if self.frontier == 0 || step - self.last_step < PATIENCE {
            return false;
        }
        let k = self.history.len();
        let (then, now) = (
            self.history[k - 1 - PATIENCE.min(k - 1)],
            self.history[k - 1],
        );
        let rate = (now / then).powf(1.0 / PATIENCE as f64);
        if rate.is_nan() || rate >= 1.0 {
            return true;
        }
        (now / tolerance).ln() / -rate.ln() > STALL_HORIZON
    }
}

impl Run<'_> {
    /// One run (see [`RunSpec`]) with the `deflation` vectors (M-orthonormal, `mass_deflation
    /// = M deflation`) projected out of the Krylov space, starting from `Op` applied to the
    /// `seeds` (at most a block of them) and random vectors for the rest of the block.
    pub(super) fn lanczos_run(
        &mut self,
        spec: &RunSpec,
        deflation: MatRef<'_, f64>,
        mass_deflation: MatRef<'_, f64>,
        seeds: MatRef<'_, f64>,
    ) -> Result<RunResult> {
        let mut work = std::mem::take(self.work);
        let result = self.lanczos_run_in(&mut work, spec, deflation, mass_deflation, seeds);
        *self.work = work;
        self.stats.runs += 1;
        result
    }

    fn lanczos_run_in(
        &mut self,
        work: &mut Workspace,
        spec: &RunSpec,
        deflation: MatRef<'_, f64>,
        mass_deflation: MatRef<'_, f64>,
        seeds: MatRef<'_, f64>,
    ) -> Result<RunResult> {
        let n = self.factor.dim();
        let nd = deflation.ncols();
        let b = spec.block.clamp(1, n.saturating_sub(nd).max(1));
        // The basis size counts the active vectors: locking frees room instead of using it up.
        let lock_room = spec.want + b;
        let limit =
            |kr: &Krylov<'_>| (nd + spec.basis + (kr.locked - kr.deflated).min(lock_room)).min(n);
        work.ensure(n, (nd + spec.basis + lock_room).min(n) + b);
        self.rng = SplitMix64::new(self.options.seed ^ spec.salt.wrapping_mul(0x9e37_79b9));
        let mut kr = Krylov::new(&mut work.q, &mut work.p, deflation, mass_deflation);
        self.start_block(&mut kr, b, seeds)?;
        let mut progress = Progress {
            last_step: 0,
            frontier: 0,
            history: Vec::new(),
        };
        let mut dominant_locks = 0;
        let mut step = 0;
        loop {
            step += 1;
            self.stats.block_steps += 1;
            if self.stats.block_steps > self.options.max_iterations {
                return Err(Error::analysis(format!(
                    "shift-invert Lanczos did not converge {} modes within {} block steps \
                     (max iterations); raise it or the basis size",
                    spec.want, self.options.max_iterations
                )));
            }
            self.stats.basis_size = self.stats.basis_size.max(kr.end - nd);
            self.block_step(&mut kr)?;
            let ritz = kr.ritz()?;
            let exhausted = kr.next == 0;
            let tol = self.options.tolerance;
            let converged = |c: &Candidate| match *c {
                Candidate::Locked(..) => true,
                Candidate::Active(i, th) => exhausted || ritz.residual[i] <= tol * th.abs(),
            };
            let candidates = candidates(&kr, &ritz, spec);
            let want = spec.want;
            if candidates.len() >= want && candidates[..want].iter().all(converged) {
                return Ok(self.collect(
                    &kr,
                    &ritz,
                    spec,
                    &candidates,
                    converged,
                    RunStatus::Converged,
                ));
            }
            if exhausted {
                let status = RunStatus::Exhausted { basis: kr.end };
                return Ok(self.collect(&kr, &ritz, spec, &candidates, converged, status));
            }
            let frontier = candidates
                .iter()
                .position(|c| !converged(c))
                .unwrap_or(candidates.len());
            let frontier_residual = match candidates.get(frontier) {
                Some(Candidate::Active(i, th)) => ritz.residual[*i] / th.abs(),
                _ => f64::INFINITY,
            };
            if progress.stalled(step, frontier, frontier_residual, tol) {
                let mut result =
                    self.collect(&kr, &ritz, spec, &candidates, converged, RunStatus::Stalled);
                let frontier_pairs: Vec<usize> = candidates[frontier..]
                    .iter()
                    .filter(|c| !converged(c))
                    .filter_map(|c| match *c {
                        Candidate::Active(i, _) => Some(i),
                        Candidate::Locked(..) => None,
                    })
                    .take(spec.block)
                    .collect();
                if let Some(&i) = frontier_pairs.first() {
                    result.hint = Some(Hint {
                        eigenvalue: spec.shift + 1.0 / ritz.theta[i],
                    });
                }
                result.seeds = kr.purified(&ritz, &frontier_pairs).0;
                return Ok(result);
            }
            let m_max = limit(&kr);
            if dominant_locks < MAX_DOMINANT_LOCKS
                && let Some(dominant) = dominant_pairs(&kr, &ritz, spec, &candidates, m_max)
            {
                dominant_locks += 1;
                let rest = keep_order(&ritz, spec, &candidates, &dominant);
                let room = m_max.saturating_sub(kr.locked + dominant.len() + kr.next);
                let keep: Vec<usize> = rest.into_iter().take(room).collect();
                kr.lock_and_restart(&ritz, &dominant, &keep);
                continue;
            }
            if kr.end + kr.next > m_max {
                self.stats.restarts += 1;
                self.restart(&mut kr, &ritz, spec, &candidates, m_max)?;
                continue;
            }
            kr.advance();
        }
    }

    /// Thick restart: locks the wanted pairs converged to the lock tolerance (among the first
    /// `want + block` candidates) and keeps the best other Ritz vectors.
    fn restart(
        &mut self,
        kr: &mut Krylov<'_>,
        ritz: &RitzPairs,
        spec: &RunSpec,
        candidates: &[Candidate],
        m_max: usize,
    ) -> Result<()> {
        let tol = self.options.tolerance.min(LOCK_TOLERANCE);
        let lock: Vec<usize> = candidates
            .iter()
            .take(spec.want + spec.block)
            .filter_map(|c| match *c {
                Candidate::Active(i, th) if ritz.residual[i] <= tol * th.abs() => Some(i),
                _ => None,
            })
            .collect();
        let done = candidates
            .iter()
            .take(spec.want)
            .filter(|c| matches!(c, Candidate::Locked(..)))
            .count()
            + lock.len();
        let want_left = spec.want.saturating_sub(done);
        // Locking frees as much room as it takes (see `lanczos_run_in`).
        let m_max = (m_max + lock.len())
            .min(kr.q.nrows())
            .min(kr.q.ncols() - spec.block);
        let room = m_max.saturating_sub(kr.locked + lock.len() + kr.next);
        if room == 0 {
            return Err(Error::analysis(format!(
                "the Lanczos basis of {} vectors is full of converged vectors; raise the basis \
                 size",
                m_max - kr.deflated
            )));
        }
        let rest = keep_order(ritz, spec, candidates, &lock);
        let keep_count = ((rest.len() + want_left) / 2)
            .max(want_left + spec.block)
            .min(room)
            .min(rest.len())
            .max(1);
        let keep: Vec<usize> = rest.into_iter().take(keep_count).collect();
        kr.lock_and_restart(ritz, &lock, &keep);
        Ok(())
    }

    /// The converged candidates (every one, not only the wanted), most wanted first.
    fn collect(
        &self,
        kr: &Krylov<'_>,
        ritz: &RitzPairs,
        spec: &RunSpec,
        candidates: &[Candidate],
        converged: impl Fn(&Candidate) -> bool,
        status: RunStatus,
    ) -> RunResult {
        let chosen: Vec<Candidate> = candidates
            .iter()
            .copied()
            .filter(|c| converged(c))
            .collect();
        let active: Vec<usize> = chosen
            .iter()
            .filter_map(|c| match *c {
                Candidate::Active(i, _) => Some(i),
                Candidate::Locked(..) => None,
            })
            .collect();
        let locked: Vec<usize> = chosen
            .iter()
            .filter_map(|c| match *c {
                Candidate::Locked(i, _) => Some(i),
                Candidate::Active(..) => None,
            })
            .collect();
        let (xa, pa) = kr.purified(ritz, &active);
        let (xl, pl) = kr.locked_vectors(&locked);
        let n = kr.q.nrows();
        let mut vectors = Mat::<f64>::zeros(n, chosen.len());
        let mut mass_vectors = Mat::<f64>::zeros(n, chosen.len());
        let (mut ia, mut il) = (0, 0);
        for (j, c) in chosen.iter().enumerate() {
            let (x, p, k) = match c {
                Candidate::Active(..) => (&xa, &pa, &mut ia),
                Candidate::Locked(..) => (&xl, &pl, &mut il),
            };
            vectors
                .col_as_slice_mut(j)
                .copy_from_slice(x.col_as_slice(*k));
            mass_vectors
                .col_as_slice_mut(j)
                .copy_from_slice(p.col_as_slice(*k));
            *k += 1;
        }
        RunResult {
            status,
            vectors,
            mass_vectors,
            eigenvalues: chosen
                .iter()
                .map(|c| spec.shift + 1.0 / c.theta())
                .collect(),
            hint: None,
            seeds: Mat::zeros(n, 0),
        }
    }
}

/// The preference key of a Ritz value: (tier, closeness), larger wanted first; `None` if it
/// is not on the wanted side.
fn key(spec: &RunSpec, theta: f64) -> Option<(u8, f64)> {
    match spec.side {
        Side::Above => (theta > 0.0).then_some((0, theta)),
        Side::Around { lowest } => {
            if theta > 0.0 {
                Some((0, theta))
            } else if theta < 0.0 && spec.shift + 1.0 / theta >= lowest {
                // Below the shift: ahead of every pair above it.
                Some((1, -theta))
            } else {
                None
            }
        }
    }
}

fn by_key(x: &(u8, f64), y: &(u8, f64)) -> std::cmp::Ordering {
    y.0.cmp(&x.0).then(y.1.total_cmp(&x.1))
}

/// Locked and active pairs on the wanted side, most wanted (closest to the shift) first.
fn candidates(kr: &Krylov<'_>, ritz: &RitzPairs, spec: &RunSpec) -> Vec<Candidate> {
    let mut out: Vec<((u8, f64), Candidate)> = kr
        .locked_theta
        .iter()
        .enumerate()
        .filter_map(|(i, &th)| key(spec, th).map(|k| (k, Candidate::Locked(i, th))))
        .chain(
            ritz.theta
                .iter()
                .enumerate()
                .filter_map(|(i, &th)| key(spec, th).map(|k| (k, Candidate::Active(i, th)))),
        )
        .collect();
    out.sort_by(|x, y| by_key(&x.0, &y.0));
    out.into_iter().map(|(_, c)| c).collect()
}

/// Active Ritz indices to keep at a restart, best first: the unlocked candidates in their
/// order, then the other active pairs by `|theta|`.
fn keep_order(
    ritz: &RitzPairs,
    spec: &RunSpec,
    candidates: &[Candidate],
    locking: &[usize],
) -> Vec<usize> {
    let mut order: Vec<usize> = candidates
        .iter()
        .filter_map(|c| match *c {
            Candidate::Active(i, _) if !locking.contains(&i) => Some(i),
            _ => None,
        })
        .collect();
    let mut others: Vec<usize> = (0..ritz.theta.len())
        .filter(|&i| key(spec, ritz.theta[i]).is_none())
        .collect();
    others.sort_by(|&x, &y| ritz.theta[y].abs().total_cmp(&ritz.theta[x].abs()));
    order.extend(others);
    order
}

/// Active pairs far more dominant than the wanted ones and converged to the strict lock
/// tolerance (see [`DOMINANCE`]), if there is room to lock them.
fn dominant_pairs(
    kr: &Krylov<'_>,
    ritz: &RitzPairs,
    spec: &RunSpec,
    candidates: &[Candidate],
    m_max: usize,
) -> Option<Vec<usize>> {
    let reference = candidates
        .get(spec.want.min(candidates.len()).checked_sub(1)?)
        .map(|c| c.theta().abs())?;
    if reference <= 0.0 {
        return None;
    }
    let dominant: Vec<usize> = (0..ritz.theta.len())
        .filter(|&i| ritz.theta[i].abs() > DOMINANCE * reference)
        .collect();
    let ready = !dominant.is_empty()
        && dominant
            .iter()
            .all(|&i| ritz.residual[i] <= LOCK_TOLERANCE * ritz.theta[i].abs())
        && kr.locked + dominant.len() + spec.block <= m_max;
    ready.then_some(dominant)
}
