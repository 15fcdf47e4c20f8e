//! The solve strategy on top of single Lanczos runs: the lowest modes above a shift and the
//! modes of a band, found by one run or a short sequence of runs at moved shifts, each
//! deflating the pairs found before (spectrum slicing, after Grimes, Lewis & Simon 1994),
//! verified by Sturm counts.
//!
//! A run at the user's shift converges the eigenvalues nearest to it quickly. A tight cluster
//! of nearly equal eigenvalues far from the shift (the Enterprise frame's 20 identical boom
//! members give 20 eigenvalues within 2e-5 of each other) converges only after the Krylov space
//! resolves eigenvalues that close, which takes far more steps than the basis allows; the run
//! then stalls. The driver moves the shift just below the Ritz value at the convergence
//! frontier: there the cluster's thetas `1 / (lambda - sigma)` are large and well separated
//! and a few block steps converge all of it. A Sturm count that finds fewer eigenvalues than
//! counted triggers a deflated run from fresh random vectors with a block size from the number
//! missed (an eigenvalue of multiplicity above the block size).

use faer::{Mat, MatRef};

use crate::error::{Error, Result};

use super::run::{Hint, RunResult, RunSpec, RunStatus, Side};
use super::{EXHAUSTION_SHIFT_STEP, ModeSet, Run, SturmCheck};

/// Most shifts tried after the first (a stalled run hands over to the next shift).
const MAX_SLICES: usize = 8;

/// Deflated runs after a failed count.
const MAX_RESCUES: usize = 2;

/// Largest block size of a deflated rescue run.
const MAX_RESCUE_BLOCK: usize = 16;

/// Relative distance of a moved shift below the Ritz value it aims at (the Ritz value of a
/// stalled pair lies among the cluster's eigenvalues; the gap only keeps the shift off an
/// eigenvalue it might have converged to).
const SLICE_GAP: f64 = 1e-6;

/// Eigenpairs found by the runs of one solve (M-orthonormal to working precision: every run
/// deflates the pairs before it).
pub(super) struct Found {
    vectors: Mat<f64>,
    mass_vectors: Mat<f64>,
    eigenvalues: Vec<f64>,
}

impl Found {
    fn new(n: usize) -> Self {
        Self {
            vectors: Mat::zeros(n, 0),
            mass_vectors: Mat::zeros(n, 0),
            eigenvalues: Vec::new(),
        }
    }

    fn push(&mut self, run: &RunResult) {
        let append = |a: &Mat<f64>, b: &Mat<f64>| {
            let k = a.ncols();
            Mat::from_fn(a.nrows(), k + b.ncols(), |i, j| {
                if j < k { a[(i, j)] } else { b[(i, j - k)] }
            })
        };
        self.vectors = append(&self.vectors, &run.vectors);
        self.mass_vectors = append(&self.mass_vectors, &run.mass_vectors);
        self.eigenvalues.extend_from_slice(&run.eigenvalues);
    }

    fn deflation(&self) -> (MatRef<'_, f64>, MatRef<'_, f64>) {
        (self.vectors.as_ref(), self.mass_vectors.as_ref())
    }

    /// Found eigenvalues at or above `lower`.
    fn count_from(&self, lower: f64) -> usize {
        self.eigenvalues.iter().filter(|&&l| l >= lower).count()
    }

    /// Found eigenvalues in `[lower, upper)`.
    fn count_in(&self, lower: f64, upper: f64) -> usize {
        self.eigenvalues
            .iter()
            .filter(|&&l| l >= lower && l < upper)
            .count()
    }

    /// Indices of the found eigenvalues at or above `lower`, ascending.
    fn ascending_from(&self, lower: f64) -> Vec<usize> {
        let mut idx: Vec<usize> = (0..self.eigenvalues.len())
            .filter(|&j| self.eigenvalues[j] >= lower)
            .collect();
        idx.sort_by(|&a, &b| self.eigenvalues[a].total_cmp(&self.eigenvalues[b]));
        idx
    }

    /// The vectors and mass vectors of `indices`.
    fn select(&self, indices: &[usize]) -> (Mat<f64>, Mat<f64>) {
        let n = self.vectors.nrows();
        let pick = |a: &Mat<f64>| Mat::from_fn(n, indices.len(), |i, j| a[(i, indices[j])]);
        (pick(&self.vectors), pick(&self.mass_vectors))
    }
}

/// What a solve must collect: `count_for(below_shift)` eigenvalues above the shift, and for a
/// band the upper shift and its count (`None`: verify by a Sturm check above the highest).
struct Goal<F: Fn(usize) -> usize> {
    count_for: F,
    upper: Option<(f64, usize)>,
}

/// The pairs collected for a goal.
struct Collected {
    found: Found,
    /// The lowest shift (all runs' pairs lie above it).
    shift: f64,
    /// Eigenvalues below `shift`.
    below: usize,
    /// Eigenvalues wanted above `shift`.
    count: usize,
    /// The final Sturm check (lowest-mode goals with the check on).
    check: Option<SturmCheck>,
}

/// The verdict on the pairs collected so far.
enum Verdict {
    Complete(Option<SturmCheck>),
    Missed(usize, Option<SturmCheck>),
}

impl Run<'_> {
    /// The `count` lowest modes above the options' shift.
    pub(super) fn lowest(&mut self, count: usize) -> Result<ModeSet> {
        let n = self.factor.dim();
        if count > n {
            return Err(Error::parameter(
                "count",
                format!("must be at most the number of degrees of freedom ({n}), got {count}"),
            ));
        }
        let goal = Goal {
            count_for: |_| count,
            upper: None,
        };
        let c = self.collect_modes(self.options.shift, &goal)?;
        let idx = c.found.ascending_from(c.shift);
        let (x, mx) = c.found.select(&idx[..c.count]);
        let mut set = self.rayleigh_ritz(x, mx)?;
        set.shift = Some(c.shift);
        set.sturm = c.check;
        Ok(self.finish(set))
    }

    /// Every mode in the closed band `[low_hz, high_hz]`.
    ///
    /// The band is counted by the inertia at `lambda_lo` and `lambda_hi`. An eigenvalue
    /// within rounding of an edge may fall on either side (an edge shift that is exactly
    /// singular moves outwards, keeping such an eigenvalue inside); the count and the
    /// returned modes always agree. The Lanczos shift sits a little below the band rather than
    /// on its edge, which a user may well put exactly on an eigenvalue; the modes between it
    /// and the band are found too and dropped by rank, so band membership follows the inertia
    /// counts.
    pub(super) fn band(&mut self, low_hz: f64, high_hz: f64) -> Result<ModeSet> {
        let n = self.factor.dim();
        let to_lambda = |f: f64| (2.0 * std::f64::consts::PI * f).powi(2);
        let (upper, upper_info) = self.factorize_moving(to_lambda(high_hz), 1.0)?;
        let (lower, lower_info) = if low_hz == 0.0 {
            // Rigid-body modes sit at zero up to rounding: count from a negative shift.
            self.factorize_moving(self.options.shift.min(super::DEFAULT_SHIFT), -1.0)?
        } else {
            self.factorize_moving(to_lambda(low_hz), -1.0)?
        };
        let (below_lower, below_upper) = (lower_info.inertia.negative, upper_info.inertia.negative);
        let count = below_upper.saturating_sub(below_lower);
        let sturm = |returned: usize| SturmCheck {
            lower_shift: lower,
            below_lower_shift: below_lower,
            upper_shift: upper,
            below_upper_shift: below_upper,
            returned,
            known_beyond: 0,
        };
        if count == 0 {
            let set = ModeSet {
                eigenvalues: Vec::new(),
                vectors: Mat::zeros(n, 0),
                residuals: Vec::new(),
                sturm: Some(sturm(0)),
                shift: Some(lower),
                notes: Vec::new(),
                stats: super::SolveStats::default(),
            };
            return Ok(self.finish(set));
        }
        let request = if low_hz == 0.0 {
            lower
        } else {
            lower - super::BAND_SHIFT_OFFSET * (upper - lower)
        };
        let goal = Goal {
            count_for: |below_shift: usize| below_upper.saturating_sub(below_shift),
            upper: Some((upper, below_upper)),
        };
        let c = self.collect_modes(request, &goal)?;
        // Keep the band by rank; a mode above the band would mean one inside was missed:
        // keep the result honest and let the count report the miss.
        let skip = below_lower.saturating_sub(c.below);
        let keep: Vec<usize> = c
            .found
            .ascending_from(c.shift)
            .into_iter()
            .take(c.count)
            .skip(skip)
            .filter(|&j| c.found.eigenvalues[j] <= upper * (1.0 + 1e-12) + f64::MIN_POSITIVE)
            .collect();
        let (x, mx) = c.found.select(&keep);
        let mut set = self.rayleigh_ritz(x, mx)?;
        set.shift = Some(c.shift);
        set.sturm = Some(sturm(set.len()));
        Ok(self.finish(set))
    }

    /// Runs Lanczos at the requested shift and, while the goal is not met, at moved shifts
    /// (after a stall) or again with deflation (after a failed count).
    fn collect_modes<F: Fn(usize) -> usize>(
        &mut self,
        requested: f64,
        goal: &Goal<F>,
    ) -> Result<Collected> {
        let mut found = Found::new(self.factor.dim());
        let (shift, below, count, first) = self.first_run(requested, goal)?;
        found.push(&first);
        let mut last = (first.status, first.hint, first.seeds);
        let (mut slices, mut rescues) = (0, 0);
        // A rescue run's note waits for the verdict on its result.
        let mut rescued: Option<(usize, Option<SturmCheck>)> = None;
        loop {
            if found.count_from(shift) >= count {
                let verdict = self.verify(&found, shift, below, count, goal)?;
                if let Some((missed, check)) = rescued.take() {
                    let recovered = matches!(verdict, Verdict::Complete(_));
                    let block = self.options.block_size;
                    self.notes
                        .push(rescue_note(missed, check, block, recovered));
                }
                match verdict {
                    Verdict::Missed(missed, check) if rescues < MAX_RESCUES => {
                        rescues += 1;
                        let run = self.rescue_run(&found, shift, missed, rescues)?;
                        found.push(&run);
                        last = (run.status, run.hint, run.seeds);
                        rescued = Some((missed, check));
                        continue;
                    }
                    Verdict::Complete(check) | Verdict::Missed(_, check) => {
                        return Ok(Collected {
                            found,
                            shift,
                            below,
                            count,
                            check,
                        });
                    }
                }
            }
            if let RunStatus::Exhausted { basis } = last.0 {
                return Err(Error::analysis(format!(
                    "only {} eigenvalues exist above the shift {shift:e} rad^2/s^2 (the Krylov \
                     space is exhausted at dimension {basis}), {count} were requested",
                    found.count_from(shift)
                )));
            }
            slices += 1;
            if slices > MAX_SLICES {
                return Err(Error::analysis(format!(
                    "shift-invert Lanczos did not converge {count} modes with {MAX_SLICES} moved \
                     shifts ({} found)",
                    found.count_from(shift)
                )));
            }
            let hint = last.1.ok_or_else(|| {
                Error::analysis("internal: a stalled Lanczos run returned no frontier")
            })?;
            let run = self.slice_run(&found, (shift, below), count, (hint, &last.2), slices)?;
            found.push(&run);
            last = (run.status, run.hint, run.seeds);
        }
    }

    /// The first run, at the requested shift (moved if singular), retried once with a
    /// slightly lower shift if the Krylov space is exhausted early: a shift within rounding of
    /// an eigenvalue makes that one eigenvector swamp every start vector. Returns the shift,
    /// the eigenvalues below it, the count wanted and the run.
    fn first_run<F: Fn(usize) -> usize>(
        &mut self,
        requested: f64,
        goal: &Goal<F>,
    ) -> Result<(f64, usize, usize, RunResult)> {
        let n = self.factor.dim();
        let (mut shift, mut info) = self.factorize_moving(requested, -1.0)?;
        self.check_indefinite_solve(shift, &info)?;
        let empty = Mat::<f64>::zeros(n, 0);
        let mut retried = false;
        loop {
            let count = (goal.count_for)(info.inertia.negative);
            let block = self.options.block_size.min(n);
            let spec = RunSpec {
                shift,
                want: count,
                side: Side::Above,
                block,
                basis: self.first_basis(count, block)?,
                salt: 0,
            };
            let run = self.lanczos_run(&spec, empty.as_ref(), empty.as_ref(), empty.as_ref())?;
            match run.status {
                RunStatus::Exhausted { basis } if run.eigenvalues.len() < count && !retried => {
                    retried = true;
                    let step =
                        EXHAUSTION_SHIFT_STEP * shift.abs().max(1e-9 * self.spectral_scale());
                    let moved = shift - step;
                    self.notes.push(format!(
                        "the Krylov space was exhausted at dimension {basis} with the shift \
                         {shift:e} rad^2/s^2 (within rounding of an eigenvalue?); retried with \
                         {moved:e}"
                    ));
                    (shift, info) = self.factorize_moving(moved, -1.0)?;
                    self.check_indefinite_solve(shift, &info)?;
                }
                _ => return Ok((shift, info.inertia.negative, count, run)),
            }
        }
    }

    /// The basis size of the first run: the user's (checked) or `max(2 count + 2 b, 8 b)`.
    fn first_basis(&self, count: usize, block: usize) -> Result<usize> {
        let n = self.factor.dim();
        match self.options.basis_size {
            Some(requested) => {
                if requested.min(n) < n && requested < count + 3 * block {
                    return Err(Error::parameter(
                        "basis size",
                        format!(
                            "must be at least count + 3 * block size = {} (or the dimension \
                             {n}), got {requested}",
                            count + 3 * block
                        ),
                    ));
                }
                Ok(requested)
            }
            None => Ok(default_basis(count, block)),
        }
    }

    /// The basis of a later run: the user's if large enough, else the default.
    fn later_basis(&self, want: usize, block: usize) -> usize {
        match self.options.basis_size {
            Some(b) if b >= want + 3 * block => b,
            _ => default_basis(want, block),
        }
    }

    /// Whether the pairs found meet the goal (a Sturm check above the lowest `count`, or the
    /// band's count).
    fn verify<F: Fn(usize) -> usize>(
        &mut self,
        found: &Found,
        shift: f64,
        below: usize,
        count: usize,
        goal: &Goal<F>,
    ) -> Result<Verdict> {
        if let Some((upper, below_upper)) = goal.upper {
            let expected = below_upper.saturating_sub(below);
            let inside = found.count_in(shift, upper * (1.0 + 1e-12) + f64::MIN_POSITIVE);
            return Ok(if inside >= expected {
                Verdict::Complete(None)
            } else {
                Verdict::Missed(expected - inside, None)
            });
        }
        if !self.options.sturm_check {
            return Ok(Verdict::Complete(None));
        }
        let idx = found.ascending_from(shift);
        let lowest: Vec<f64> = idx[..count].iter().map(|&j| found.eigenvalues[j]).collect();
        let extra: Vec<f64> = idx[count..].iter().map(|&j| found.eigenvalues[j]).collect();
        let check = self.sturm_above(shift, below, &lowest, &extra)?;
        Ok(if check.passed() {
            Verdict::Complete(Some(check))
        } else {
            Verdict::Missed(check.missed(), Some(check))
        })
    }

    /// A deflated run at the first shift for `missed` eigenvalues, from fresh random vectors,
    /// with a block of at least `missed` vectors (an eigenvalue of multiplicity above the block
    /// size leaves copies only a block that wide finds in one pass).
    fn rescue_run(
        &mut self,
        found: &Found,
        shift: f64,
        missed: usize,
        attempt: usize,
    ) -> Result<RunResult> {
        self.factorize_at(shift)?;
        let block = self.options.block_size.max(missed).min(MAX_RESCUE_BLOCK);
        let spec = RunSpec {
            shift,
            want: missed,
            side: Side::Above,
            block,
            basis: self.later_basis(missed, block),
            salt: 0x5e5c_0000 + attempt as u64,
        };
        let (d, md) = found.deflation();
        let none = Mat::<f64>::zeros(d.nrows(), 0);
        self.lanczos_run(&spec, d, md, none.as_ref())
    }

    /// A run at a shift moved just below the stalled frontier's Ritz value `hint` (never below
    /// the first shift `lowest.0`, above which `lowest.1` eigenvalues are not counted),
    /// deflating what was found and starting from the frontier's Ritz vectors `seeds`; it
    /// wants the remaining count and any eigenvalue the new shift's inertia shows below it
    /// that is not yet found.
    fn slice_run(
        &mut self,
        found: &Found,
        (lowest, below): (f64, usize),
        count: usize,
        (hint, seeds): (Hint, &Mat<f64>),
        slice: usize,
    ) -> Result<RunResult> {
        let target = hint.eigenvalue - SLICE_GAP * hint.eigenvalue.abs();
        let need = count.saturating_sub(found.count_from(lowest)).max(1);
        let block = self.options.block_size.min(self.factor.dim());
        let (shift, side, want) = if target.is_nan() || target <= lowest {
            self.factorize_at(lowest)?;
            (lowest, Side::Above, need)
        } else {
            let (shift, info) = self.factorize_moving(target, -1.0)?;
            self.check_indefinite_solve(shift, &info)?;
            let counted = info.inertia.negative.saturating_sub(below);
            let missing = counted.saturating_sub(found.count_in(lowest, shift));
            (shift, Side::Around { lowest }, need.max(missing))
        };
        let spec = RunSpec {
            shift,
            want,
            side,
            block,
            basis: self.later_basis(want, block),
            salt: slice as u64,
        };
        let (d, md) = found.deflation();
        self.lanczos_run(&spec, d, md, seeds.as_ref())
    }
}

fn default_basis(count: usize, block: usize) -> usize {
    (2 * count + 2 * block).max(8 * block)
}

fn rescue_note(missed: usize, check: Option<SturmCheck>, block: usize, recovered: bool) -> String {
    let below = check.map_or(String::new(), |c| {
        format!(" below {:.6e} rad^2/s^2", c.upper_shift)
    });
    format!(
        "the Sturm check found {missed} missed mode(s){below} (an eigenvalue of multiplicity \
         above the block size {block}?); a deflated Lanczos pass {}",
        if recovered {
            "recovered them"
        } else {
            "did not recover all"
        }
    )
}
