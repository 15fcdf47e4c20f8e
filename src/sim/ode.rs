//! Ordinary differential equations: the system trait, the integrator trait, and the dense
//! trajectory (continuous output) that integrators fill.
//!
//! Each accepted step stores the coefficient vectors of Hairer's continuous extensions
//! (Hairer, Norsett & Wanner, *Solving Ordinary Differential Equations I*, 2nd ed., sec. II.6,
//! routines `CONTD5` of Dormand-Prince 5(4) and `CONTD8` of DOP853), one nested form for all:
//!
//! ```text
//! y(t0 + s h) = r1 + s (r2 + (1 - s) (r3 + s (r4 + (1 - s) (r5 + s (r6 + (1 - s) (r7 + s r8)))))),
//! ```
//!
//! `s in [0, 1]`, with r1 = y0, r2 = y1 - y0, r3 = h f0 - r2, r4 = r2 - h f1 - r3: five terms
//! (r1..r5) for Dormand-Prince 5(4), eight for DOP853's 7th-order extension. With r5 = 0 this
//! is the cubic Hermite interpolant through (y0, f0) and (y1, f1), which the fixed-step RK4
//! uses. A trajectory holds one number of terms, [`Integrator::dense_output_terms`].

use crate::error::{Error, Result};

/// A first-order system y' = f(t, y).
pub trait OdeSystem {
    /// Length of the state vector.
    fn dim(&self) -> usize;
    /// Writes f(t, y) into `dydt`.
    fn rhs(&self, t: f64, y: &[f64], dydt: &mut [f64]);
}

/// Counters of one integration.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize)]
pub struct IntegrationStats {
    /// Accepted steps.
    pub accepted_steps: usize,
    /// Rejected steps (error too large).
    pub rejected_steps: usize,
    /// Evaluations of the right-hand side.
    pub rhs_evaluations: usize,
}

impl std::ops::AddAssign for IntegrationStats {
    fn add_assign(&mut self, o: Self) {
        self.accepted_steps += o.accepted_steps;
        self.rejected_steps += o.rejected_steps;
        self.rhs_evaluations += o.rhs_evaluations;
    }
}

/// A one-step method that integrates a system over an interval on which it is smooth.
pub trait Integrator {
    /// Short name for reports.
    fn name(&self) -> String;
    /// Coefficient vectors per step of its dense output (see the module docs): the
    /// trajectory it fills must be made with this many ([`Trajectory::with_terms`]).
    fn dense_output_terms(&self) -> usize {
        DEFAULT_TERMS
    }
    /// Integrates `system` from `(t0, y0)` to `t1 > t0`, appending every step to
    /// `trajectory`, and returns the state at `t1`. The right-hand side must be smooth on
    /// `[t0, t1]`: callers restart at discontinuities.
    fn integrate(&self, run: IntegrationRun<'_>) -> Result<Vec<f64>>;
}

/// One call of [`Integrator::integrate`]: the system, its interval `[t0, t1]` and start state,
/// and where the steps and their counts go.
pub struct IntegrationRun<'a> {
    /// The system.
    pub system: &'a dyn OdeSystem,
    /// Start time, s.
    pub t0: f64,
    /// End time, s (after `t0`).
    pub t1: f64,
    /// State at `t0`.
    pub y0: &'a [f64],
    /// Every step is appended here.
    pub trajectory: &'a mut Trajectory,
    /// Step and evaluation counts, added to.
    pub stats: &'a mut IntegrationStats,
}

/// Terms of a trajectory made by [`Trajectory::new`]: Dormand-Prince 5(4)'s and RK4's.
pub const DEFAULT_TERMS: usize = 5;
/// Most terms a step may have (DOP853's).
pub const MAX_TERMS: usize = 8;

/// Continuous output: a sequence of steps, each with its interpolation coefficients.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Trajectory {
    dim: usize,
    /// Coefficient vectors per step.
    terms: usize,
    t0: Vec<f64>,
    h: Vec<f64>,
    /// `terms` coefficient vectors of length `dim` per step.
    coeffs: Vec<f64>,
    /// Most steps it may hold (`None`: no limit).
    max_steps: Option<usize>,
}

/// Bytes a stored step of a system of dimension `dim` with `terms` coefficient vectors takes.
pub fn step_bytes(dim: usize, terms: usize) -> usize {
    8 * (terms * dim + 2)
}

impl Trajectory {
    /// An empty trajectory of a system of dimension `dim`, five terms per step.
    pub fn new(dim: usize) -> Self {
        Self::with_terms(dim, DEFAULT_TERMS)
    }

    /// An empty trajectory of a system of dimension `dim` with `terms` coefficient vectors
    /// per step (clamped to 4..=[`MAX_TERMS`]).
    pub fn with_terms(dim: usize, terms: usize) -> Self {
        Self {
            dim,
            terms: terms.clamp(4, MAX_TERMS),
            ..Self::default()
        }
    }

    /// Coefficient vectors per step.
    pub fn terms(&self) -> usize {
        self.terms
    }

    /// Limits the trajectory to `bytes` of memory: an integrator that needs more steps stops
    /// with an error instead of growing without bound.
    pub fn with_memory_limit(mut self, bytes: usize) -> Self {
        self.max_steps = Some((bytes / step_bytes(self.dim, self.terms)).max(1));
        self
    }

    /// Most steps it may hold.
    pub fn step_limit(&self) -> Option<usize> {
        self.max_steps
    }

    /// An error if the trajectory is full (integrators call this before every step).
    pub fn check_room(&self, t: f64) -> Result<()> {
        match self.max_steps {
            Some(max) if self.t0.len() >= max => Err(Error::analysis(format!(
                "the integration needs more than {max} steps (stopped at t = {t:.4} s, {} MiB of \
                 dense output): the equations are too stiff for the explicit integrator or the \
                 tolerance too tight; check the damping, the sequence's accelerations and \
                 `integrator.tolerance`",
                (max * step_bytes(self.dim, self.terms)) >> 20
            ))),
            _ => Ok(()),
        }
    }

    /// Reserves room for `steps` more steps (avoids re-allocating and copying a large
    /// trajectory as it grows).
    pub fn reserve_steps(&mut self, steps: usize) {
        self.t0.reserve(steps);
        self.h.reserve(steps);
        self.coeffs.reserve(self.terms * self.dim * steps);
    }

    /// Steps that fit without re-allocating.
    pub fn capacity_steps(&self) -> usize {
        self.t0.capacity()
    }

    /// State dimension.
    pub fn dim(&self) -> usize {
        self.dim
    }

    /// Number of stored steps.
    pub fn steps(&self) -> usize {
        self.t0.len()
    }

    /// Start time of every step, s.
    pub fn step_starts(&self) -> &[f64] {
        &self.t0
    }

    /// Start time of the first step and end time of the last, if any.
    pub fn span(&self) -> Option<(f64, f64)> {
        let n = self.t0.len();
        (n > 0).then(|| (self.t0[0], self.t0[n - 1] + self.h[n - 1]))
    }

    /// Appends a step from `t0` of size `h`: coefficient vectors r1, r2, ... (see module docs),
    /// as many as the trajectory's terms.
    pub fn push_step(&mut self, t0: f64, h: f64, r: &[&[f64]]) {
        assert_eq!(r.len(), self.terms, "dense output terms of the step");
        self.t0.push(t0);
        self.h.push(h);
        for v in r {
            debug_assert_eq!(v.len(), self.dim);
            self.coeffs.extend_from_slice(v);
        }
    }

    /// Appends a cubic Hermite step through `(y0, f0)` at `t0` and `(y1, f1)` at `t0 + h`.
    pub fn push_hermite(
        &mut self,
        t0: f64,
        h: f64,
        y0: &[f64],
        f0: &[f64],
        y1: &[f64],
        f1: &[f64],
    ) {
        let n = self.dim;
        self.t0.push(t0);
        self.h.push(h);
        let base = self.coeffs.len();
        self.coeffs.resize(base + self.terms * n, 0.0);
        let c = &mut self.coeffs[base..];
        for i in 0..n {
            let r2 = y1[i] - y0[i];
            let r3 = h * f0[i] - r2;
            c[i] = y0[i];
            c[n + i] = r2;
            c[2 * n + i] = r3;
            c[3 * n + i] = r2 - h * f1[i] - r3;
        }
    }

    /// Index of the step containing `t` (clamped to the first and last step).
    pub fn step_at(&self, t: f64) -> usize {
        let n = self.t0.len();
        self.t0.partition_point(|&s| s <= t).clamp(1, n.max(1)) - 1
    }

    /// Writes the interpolated state at `t` into `out`. Panics if the trajectory is empty.
    pub fn state_at(&self, t: f64, out: &mut [f64]) {
        let i = self.step_at(t);
        self.state_in_step(i, t, out);
    }

    /// Writes the state at `t` interpolated with step `i`'s coefficients into `out`.
    pub fn state_in_step(&self, i: usize, t: f64, out: &mut [f64]) {
        let n = self.dim;
        let s = (t - self.t0[i]) / self.h[i];
        let s1 = 1.0 - s;
        let size = self.terms * n;
        let c = &self.coeffs[size * i..size * (i + 1)];
        if self.terms == DEFAULT_TERMS {
            // The same operations as the loop below, unrolled (the common case).
            for (k, o) in out.iter_mut().enumerate().take(n) {
                *o = c[k]
                    + s * (c[n + k] + s1 * (c[2 * n + k] + s * (c[3 * n + k] + s1 * c[4 * n + k])));
            }
            return;
        }
        // Inside out: the factor in front of the bracket that starts with r_(j+1) is s for
        // odd j and 1 - s for even j (1-based).
        for (k, o) in out.iter_mut().enumerate().take(n) {
            let mut acc = c[(self.terms - 1) * n + k];
            for j in (1..self.terms).rev() {
                let factor = if j % 2 == 1 { s } else { s1 };
                acc = c[(j - 1) * n + k] + factor * acc;
            }
            *o = acc;
        }
    }
}

/// Checks the arguments every [`Integrator::integrate`] receives: state, trajectory and system
/// of one dimension (returned) and a non-empty interval `t0 < t1`.
pub fn check_interval(run: &IntegrationRun<'_>) -> Result<usize> {
    let (t0, t1, y0, traj) = (run.t0, run.t1, run.y0, &run.trajectory);
    let n = run.system.dim();
    if y0.len() != n || traj.dim() != n {
        return Err(Error::analysis(format!(
            "state has {} values, trajectory {}, the system {n}",
            y0.len(),
            traj.dim()
        )));
    }
    if t0.is_nan() || t1.is_nan() || t1 <= t0 {
        return Err(Error::analysis(format!(
            "integration interval [{t0}, {t1}] is empty"
        )));
    }
    Ok(n)
}
