//! What the embedded Runge-Kutta pairs ([`super::dopri5`], [`super::dop853`]) share: the
//! tolerances, Hairer's initial step guess (`HINIT`) and the step-size loop with its PI
//! controller (E. Hairer, S. P. Norsett, G. Wanner, *Solving Ordinary Differential Equations
//! I*, 2nd ed., Springer 1993, sec. II.4, and the published codes `DOPRI5` and `DOP853`).
//!
//! A pair supplies its stages, its error estimate and its dense output, on the vectors every
//! pair shares ([`StageVectors`]), through
//! [`EmbeddedPair`]; [`integrate_pair`] runs the steps. The local error is kept below
//! `atol + rtol max(|y0|, |y1|)` per component in the RMS norm, the higher-order solution is
//! propagated (local extrapolation), and the last step of an interval is shortened to end
//! exactly on `t1`: integrate piecewise between discontinuities and no step crosses one.

use super::ode::{IntegrationRun, IntegrationStats, OdeSystem, check_interval};
use crate::error::{Error, Result};

/// Tolerances and limits of an adaptive integration.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tolerances {
    /// Relative tolerance.
    pub rtol: f64,
    /// Absolute tolerance.
    pub atol: f64,
    /// Largest step, s.
    pub max_step_s: f64,
    /// Most steps per interval (a guard against endless runs).
    pub max_steps: usize,
}

impl Tolerances {
    /// Relative tolerance `rtol` in [1e-14, 0.1] and a positive absolute tolerance `atol`, no
    /// step limit, at most ten million steps per interval.
    pub fn new(rtol: f64, atol: f64) -> Result<Self> {
        if !(rtol.is_finite() && (1e-14..=1e-1).contains(&rtol)) {
            return Err(Error::parameter(
                "rtol",
                format!("relative tolerance must be in [1e-14, 0.1], got {rtol}"),
            ));
        }
        if !(atol.is_finite() && atol > 0.0) {
            return Err(Error::parameter(
                "atol",
                format!("absolute tolerance must be positive, got {atol}"),
            ));
        }
        Ok(Self {
            rtol,
            atol,
            max_step_s: f64::INFINITY,
            max_steps: 10_000_000,
        })
    }

    /// The same with steps of at most `max_step_s` seconds.
    pub fn with_max_step(mut self, max_step_s: f64) -> Result<Self> {
        if max_step_s.is_nan() || max_step_s <= 0.0 {
            return Err(Error::parameter(
                "max_step_s",
                format!("maximum step must be positive, got {max_step_s}"),
            ));
        }
        self.max_step_s = max_step_s;
        Ok(self)
    }

    /// The same with at most `max_steps` steps per interval (at least one).
    pub fn with_max_steps(mut self, max_steps: usize) -> Self {
        self.max_steps = max_steps.max(1);
        self
    }

    /// The error scale of a component that goes from `a` to `b`.
    pub fn scale(&self, a: f64, b: f64) -> f64 {
        self.atol + self.rtol * a.abs().max(b.abs())
    }
}

/// Hairer's step-size controller of a pair: `h_new = h / fac`, `fac = err^expo / err_old^beta /
/// safe` clamped to `[1 / max_growth, 1 / max_shrink]` (Lund stabilisation with `beta > 0`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Controller {
    /// Order used in the initial step guess (`h^order ~ tol`).
    pub order: i32,
    /// Exponent of the error, `1 / (q + 1) - 0.75 beta` (DOPRI5) or `1 / 8 - 0.2 beta` (DOP853).
    pub expo: f64,
    /// Exponent of the previous step's error.
    pub beta: f64,
    /// Safety factor.
    pub safe: f64,
    /// Smallest ratio of a step to the one before.
    pub max_shrink: f64,
    /// Largest ratio of a step to the one before.
    pub max_growth: f64,
}

/// The vectors one step of an embedded pair works on, the same layout for every pair: the
/// state `y`, the stage derivatives `k` (`k[0]` the derivative at `y`), the stage argument
/// `ys`, the new state `y1` and the dense output's coefficient vectors `r`. `K` is the pair's
/// number of stages (with those of its dense output), `R` its number of coefficient vectors
/// besides `y`.
pub struct StageVectors<const K: usize, const R: usize> {
    pub(super) y: Vec<f64>,
    pub(super) k: [Vec<f64>; K],
    pub(super) ys: Vec<f64>,
    pub(super) y1: Vec<f64>,
    pub(super) r: [Vec<f64>; R],
}

impl<const K: usize, const R: usize> StageVectors<K, R> {
    /// The vectors of a system of `y0.len()` states, starting at `y0`.
    pub(super) fn new(y0: &[f64]) -> Self {
        let zeros = || vec![0.0; y0.len()];
        Self {
            y: y0.to_vec(),
            k: std::array::from_fn(|_| zeros()),
            ys: zeros(),
            y1: zeros(),
            r: std::array::from_fn(|_| zeros()),
        }
    }

    /// Moves to the end of the accepted step: `y1` becomes the state and stage `end_slope`,
    /// which holds the derivative at `y1`, becomes `k[0]` (first same as last).
    pub(super) fn advance(&mut self, end_slope: usize) {
        std::mem::swap(&mut self.y, &mut self.y1);
        self.k.swap(0, end_slope);
    }
}

/// One embedded pair's step machinery on its [`StageVectors`], driven by [`integrate_pair`].
pub trait EmbeddedPair {
    /// Name in error messages.
    const NAME: &'static str;
    /// The pair's controller.
    const CONTROLLER: Controller;
    /// Evaluations of the right-hand side in [`Self::attempt`].
    const ATTEMPT_EVALUATIONS: usize;
    /// Evaluations of the right-hand side in [`Self::accept`].
    const ACCEPT_EVALUATIONS: usize;
    /// Computes the step of size `h` from `(t, state)` ending at `t_new`; returns its error
    /// norm (at most 1: acceptable) for `tol`.
    fn attempt(&mut self, sys: &dyn OdeSystem, t: f64, h: f64, t_new: f64, tol: &Tolerances)
    -> f64;
    /// Accepts the step just attempted: appends its dense output to `trajectory` and moves
    /// to its end (whose derivative it computes or already has).
    fn accept(
        &mut self,
        sys: &dyn OdeSystem,
        trajectory: &mut super::ode::Trajectory,
        t: f64,
        h: f64,
        t_new: f64,
    );
}

/// Hairer's initial step guess (`HINIT`): one explicit Euler step and a second-derivative
/// estimate so that `h^order max(|f'|, |f''|) ~ tol`. Uses one extra evaluation.
fn initial_step(
    tol: &Tolerances,
    order: i32,
    (sys, t0, span): (&dyn OdeSystem, f64, f64),
    (y0, f0): (&[f64], &[f64]),
    stats: &mut IntegrationStats,
) -> f64 {
    let n = y0.len();
    let (mut dnf, mut dny) = (0.0, 0.0);
    for i in 0..n {
        let sk = tol.scale(y0[i], y0[i]);
        dnf += (f0[i] / sk).powi(2);
        dny += (y0[i] / sk).powi(2);
    }
    let mut h = if dnf <= 1e-10 || dny <= 1e-10 {
        1e-6
    } else {
        0.01 * (dny / dnf).sqrt()
    };
    h = h.min(tol.max_step_s).min(span);
    let y1: Vec<f64> = (0..n).map(|i| y0[i] + h * f0[i]).collect();
    let mut f1 = vec![0.0; n];
    sys.rhs(t0 + h, &y1, &mut f1);
    stats.rhs_evaluations += 1;
    let mut der2 = 0.0;
    for i in 0..n {
        let sk = tol.scale(y0[i], y0[i]);
        der2 += ((f1[i] - f0[i]) / sk).powi(2);
    }
    let der2 = (der2 / n as f64).sqrt() / h;
    let der12 = der2.max((dnf / n as f64).sqrt());
    let h1 = if der12 <= 1e-15 {
        (h * 1e-3).max(1e-6)
    } else {
        (0.01 / der12).powf(1.0 / order as f64)
    };
    (100.0 * h).min(h1).min(tol.max_step_s).min(span)
}

/// Integrates `run` with the pair of `StageVectors<K, R>` under `tol`; returns the state at
/// `t1`.
pub fn integrate_pair<const K: usize, const R: usize>(
    tol: &Tolerances,
    run: IntegrationRun<'_>,
) -> Result<Vec<f64>>
where
    StageVectors<K, R>: EmbeddedPair,
{
    check_interval(&run)?;
    let mut pair = StageVectors::<K, R>::new(run.y0);
    let (sys, t0, t1) = (run.system, run.t0, run.t1);
    let (name, c) = (
        <StageVectors<K, R> as EmbeddedPair>::NAME,
        <StageVectors<K, R> as EmbeddedPair>::CONTROLLER,
    );
    sys.rhs(t0, &pair.y, &mut pair.k[0]);
    run.stats.rhs_evaluations += 1;
    let mut h = initial_step(
        tol,
        c.order,
        (sys, t0, t1 - t0),
        (&pair.y, &pair.k[0]),
        run.stats,
    );
    let (mut t, mut fac_old, mut rejected_last) = (t0, 1e-4f64, false);
    let span = t1 - t0;
    for steps in 1.. {
        if steps > tol.max_steps {
            return Err(Error::analysis(format!(
                "{name}: more than {} steps between t = {t0} s and {t1} s (stopped at {t} s)",
                tol.max_steps
            )));
        }
        // End exactly on t1 (Hairer: if x + 1.01 h > xend, h = xend - x).
        let last = t + 1.01 * h >= t1;
        if last {
            h = t1 - t;
        }
        if h < 1e-14 * span.max(t.abs()) {
            return Err(Error::analysis(format!(
                "{name}: step size underflow at t = {t} s (h = {h:e} s)"
            )));
        }
        let t_new = if last { t1 } else { t + h };
        let err = pair.attempt(sys, t, h, t_new, tol);
        run.stats.rhs_evaluations += StageVectors::<K, R>::ATTEMPT_EVALUATIONS;
        if !err.is_finite() {
            return Err(Error::analysis(format!(
                "{name}: the solution is not finite at t = {t} s"
            )));
        }
        let fac11 = err.powf(c.expo);
        if err > 1.0 {
            run.stats.rejected_steps += 1;
            rejected_last = true;
            h /= (fac11 / c.safe).min(1.0 / c.max_shrink);
            continue;
        }
        run.trajectory.check_room(t)?;
        pair.accept(sys, run.trajectory, t, h, t_new);
        run.stats.rhs_evaluations += StageVectors::<K, R>::ACCEPT_EVALUATIONS;
        run.stats.accepted_steps += 1;
        if last {
            break;
        }
        // The PI controller (Lund stabilisation).
        let fac =
            (fac11 / fac_old.powf(c.beta) / c.safe).clamp(1.0 / c.max_growth, 1.0 / c.max_shrink);
        let mut h_new = (h / fac).min(tol.max_step_s);
        fac_old = err.max(1e-4);
        t = t_new;
        if rejected_last {
            h_new = h_new.min(h);
        }
        rejected_last = false;
        h = h_new;
    }
    Ok(pair.y)
}
