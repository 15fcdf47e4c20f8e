//! Ordinary differential equations: the system trait, the integrator trait, and the dense
//! trajectory (continuous output) that integrators fill.
//!
//! Each accepted step stores the five vectors of Hairer's continuous extension of
//! Dormand-Prince 5(4) (Hairer, Norsett & Wanner, *Solving Ordinary Differential Equations I*,
//! 2nd ed., sec. II.6, routine `CONTD5`):
//!
//! ```text
//! y(t0 + s h) = r1 + s (r2 + (1 - s) (r3 + s (r4 + (1 - s) r5))),   s in [0, 1],
//! ```
//!
//! with r1 = y0, r2 = y1 - y0, r3 = h f0 - r2, r4 = r2 - h f1 - r3. With r5 = 0 this is the
//! cubic Hermite interpolant through (y0, f0) and (y1, f1), which the fixed-step RK4 uses. One
//! storage format thus serves both methods.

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

/// Continuous output: a sequence of steps, each with its interpolation coefficients.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Trajectory {
    dim: usize,
    t0: Vec<f64>,
    h: Vec<f64>,
    /// Five coefficient vectors of length `dim` per step.
    coeffs: Vec<f64>,
    /// Most steps it may hold (`None`: no limit).
    max_steps: Option<usize>,
}

/// Bytes a stored step of a system of dimension `dim` takes.
pub fn step_bytes(dim: usize) -> usize {
    8 * (5 * dim + 2)
}

impl Trajectory {
    /// An empty trajectory of a system of dimension `dim`.
    pub fn new(dim: usize) -> Self {
        Self {
            dim,
            ..Self::default()
        }
    }

    /// Limits the trajectory to `bytes` of memory: an integrator that needs more steps stops
    /// with an error instead of growing without bound.
    pub fn with_memory_limit(mut self, bytes: usize) -> Self {
        self.max_steps = Some((bytes / step_bytes(self.dim)).max(1));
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
                (max * step_bytes(self.dim)) >> 20
            ))),
            _ => Ok(()),
        }
    }

    /// Reserves room for `steps` more steps (avoids re-allocating and copying a large
    /// trajectory as it grows).
    pub fn reserve_steps(&mut self, steps: usize) {
        self.t0.reserve(steps);
        self.h.reserve(steps);
        self.coeffs.reserve(5 * self.dim * steps);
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

    /// Appends a step from `t0` of size `h`: coefficient vectors r1..r5 (see module docs).
    pub fn push_step(&mut self, t0: f64, h: f64, r: [&[f64]; 5]) {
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
        self.coeffs.resize(base + 5 * n, 0.0);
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
        let c = &self.coeffs[5 * n * i..5 * n * (i + 1)];
        for (k, o) in out.iter_mut().enumerate().take(n) {
            *o = c[k]
                + s * (c[n + k] + s1 * (c[2 * n + k] + s * (c[3 * n + k] + s1 * c[4 * n + k])));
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
