//! Levenberg-Marquardt for nonlinear least squares, as an argmin [`Solver`].
//!
//! argmin 0.11 has Gauss-Newton but no Levenberg-Marquardt, and its Gauss-Newton needs a
//! matrix inverse that the `Vec<f64>` backend does not provide; this solver fills the gap on
//! argmin's own framework (problem traits [`Operator`] + [`Jacobian`], [`IterState`],
//! observers, termination), so the update job drives every optimiser the same way.
//!
//! Each iteration solves the damped normal equations with Marquardt's diagonal scaling
//! (Marquardt, J. SIAM 11, 1963; Moré, "The Levenberg-Marquardt algorithm: implementation and
//! theory", Lecture Notes in Math. 630, 1978):
//!
//! ```text
//! (J^T J + mu D) delta = -J^T r,     D = diag(max(diag(J^T J), d_min))
//! ```
//!
//! and accepts the step if the cost `||r||^2` decreases. The damping follows Nielsen's rule
//! (Nielsen, IMM-REP-1999-05; Madsen, Nielsen & Tingleff, "Methods for non-linear least
//! squares problems", 2004, sec. 3.2): with the gain ratio `rho` = actual / predicted
//! reduction, `mu *= max(1/3, 1 - (2 rho - 1)^3)` after a success, `mu *= nu, nu *= 2` after a
//! failure. A small `mu` gives Gauss-Newton steps (fast near the solution of a zero-residual
//! problem), a large one short scaled gradient steps. The floor `d_min` keeps a parameter the
//! residuals do not depend on from producing a singular system; its step is then zero, which
//! is the honest answer for an unidentifiable parameter.
//!
//! Steps longer than `max_step` (largest component) are shortened to it, a crude trust
//! region that keeps the first steps from a flat start (where the Jacobian is tiny and the
//! Gauss-Newton step huge) inside the region where the linearisation means something.
//!
//! Stops when the relative cost decrease (actual, or predicted by the linearised model with
//! little damping), the step or the gradient falls below its tolerance, when the cost reaches
//! `target_cost`, or when `max_trials` damping increases in a row give no decrease.

use argmin::core::{
    Error as ArgminError, IterState, Jacobian, KV, Operator, Problem, Solver, TerminationReason,
    TerminationStatus,
};
use nalgebra::{DMatrix, DVector};

use crate::error::{Error, Result};

type LmState = IterState<Vec<f64>, Vec<f64>, Vec<Vec<f64>>, (), Vec<f64>, f64>;

/// The Levenberg-Marquardt solver. Build with [`LevenbergMarquardt::new`] and the validating
/// `with_*` methods.
#[derive(Debug, Clone)]
pub struct LevenbergMarquardt {
    initial_mu: f64,
    mu: f64,
    nu: f64,
    cost_tolerance: f64,
    step_tolerance: f64,
    gradient_tolerance: f64,
    target_cost: f64,
    max_trials: usize,
    max_step: f64,
    stop: Option<TerminationReason>,
    last_step_norm: f64,
}

impl Default for LevenbergMarquardt {
    fn default() -> Self {
        Self::new()
    }
}

const D_MIN: f64 = 1e-12;

impl LevenbergMarquardt {
    /// Defaults: initial damping 1e-3, tolerances 1e-10 (relative cost decrease), 1e-8
    /// (step), 1e-12 (gradient), 10 damping increases per iteration.
    pub fn new() -> Self {
        Self {
            initial_mu: 1e-3,
            mu: 1e-3,
            nu: 2.0,
            cost_tolerance: 1e-10,
            step_tolerance: 1e-8,
            gradient_tolerance: 1e-12,
            target_cost: 0.0,
            max_trials: 10,
            max_step: 2.0,
            stop: None,
            last_step_norm: f64::INFINITY,
        }
    }

    /// Initial damping `mu` relative to the scaled diagonal, in `(0, 1e6]`.
    pub fn with_initial_damping(mut self, mu: f64) -> Result<Self> {
        self.initial_mu = Error::require(
            "optimiser.initial_damping",
            mu,
            mu > 0.0 && mu <= 1e6,
            "in (0, 1e6]",
        )?;
        self.mu = mu;
        Ok(self)
    }

    /// Stop when `(J_prev - J) / J_prev` of an accepted step is below this, in `[0, 1)`.
    pub fn with_cost_tolerance(mut self, tol: f64) -> Result<Self> {
        self.cost_tolerance = Error::require(
            "optimiser.cost_tolerance",
            tol,
            (0.0..1.0).contains(&tol),
            "in [0, 1)",
        )?;
        Ok(self)
    }

    /// Stop when `||delta|| <= tol (||x|| + tol)`, `tol >= 0`.
    pub fn with_step_tolerance(mut self, tol: f64) -> Result<Self> {
        self.step_tolerance = finite_non_negative("optimiser.step_tolerance", tol)?;
        Ok(self)
    }

    /// Stop when `||J^T r||_inf` is below this, `>= 0`.
    pub fn with_gradient_tolerance(mut self, tol: f64) -> Result<Self> {
        self.gradient_tolerance = finite_non_negative("optimiser.gradient_tolerance", tol)?;
        Ok(self)
    }

    /// Stop when the cost falls to this value (`>= 0`; 0: never).
    pub fn with_target_cost(mut self, cost: f64) -> Result<Self> {
        self.target_cost = finite_non_negative("optimiser.target_cost", cost)?;
        Ok(self)
    }

    /// Largest step component `max |delta_i|` (in the problem's variables), `> 0`; longer
    /// steps are shortened to it. With the logistic variables of the update a step of 2
    /// moves a parameter by at most half of its (log) range; it keeps a Gauss-Newton step from
    /// a flat region (a nearly rigid spring, where frequencies hardly depend on it) from
    /// jumping across the whole range.
    pub fn with_max_step(mut self, step: f64) -> Result<Self> {
        self.max_step = Error::require(
            "optimiser.max_step",
            step,
            step.is_finite() && step > 0.0,
            "finite and > 0",
        )?;
        Ok(self)
    }

    /// Damping increases allowed in one iteration before giving up, in `1..=50`.
    pub fn with_max_trials(mut self, trials: usize) -> Result<Self> {
        self.max_trials = Error::require(
            "optimiser.max_trials",
            trials,
            (1..=50).contains(&trials),
            "in 1..=50",
        )?;
        Ok(self)
    }
}

/// `value` if it is finite and `>= 0`, else an error naming the option `name`.
fn finite_non_negative(name: &str, value: f64) -> Result<f64> {
    Error::require(
        name,
        value,
        value.is_finite() && value >= 0.0,
        "finite and >= 0",
    )
}

/// The state after an iteration: the point `(x, r, cost)` it stands at, and the gradient and
/// Jacobian evaluated at the start of the iteration.
fn next_state(
    state: LmState,
    (x, r, cost): (Vec<f64>, Vec<f64>, f64),
    grad: Vec<f64>,
    jac: Vec<Vec<f64>>,
) -> LmState {
    state
        .param(x)
        .residuals(r)
        .cost(cost)
        .gradient(grad)
        .jacobian(jac)
}

fn cost_of(r: &[f64]) -> f64 {
    r.iter().map(|x| x * x).sum()
}

impl<O> Solver<O, LmState> for LevenbergMarquardt
where
    O: Operator<Param = Vec<f64>, Output = Vec<f64>>
        + Jacobian<Param = Vec<f64>, Jacobian = Vec<Vec<f64>>>,
{
    fn name(&self) -> &str {
        "Levenberg-Marquardt"
    }

    fn init(
        &mut self,
        problem: &mut Problem<O>,
        mut state: LmState,
    ) -> std::result::Result<(LmState, Option<KV>), ArgminError> {
        let x = state.take_param().ok_or_else(|| {
            ArgminError::msg("Levenberg-Marquardt needs an initial parameter vector")
        })?;
        let r = problem.apply(&x)?;
        let cost = cost_of(&r);
        self.mu = self.initial_mu;
        self.nu = 2.0;
        self.stop = None;
        Ok((state.param(x).residuals(r).cost(cost), None))
    }

    fn next_iter(
        &mut self,
        problem: &mut Problem<O>,
        mut state: LmState,
    ) -> std::result::Result<(LmState, Option<KV>), ArgminError> {
        let x = state
            .take_param()
            .ok_or_else(|| ArgminError::msg("Levenberg-Marquardt: no parameter in the state"))?;
        let r = state
            .take_residuals()
            .ok_or_else(|| ArgminError::msg("Levenberg-Marquardt: no residuals in the state"))?;
        let cost = state.get_cost();
        let jac = problem.jacobian(&x)?;
        let n = x.len();
        let m = r.len();
        let j = DMatrix::from_fn(m, n, |i, k| jac[i][k]);
        let rv = DVector::from_column_slice(&r);
        let a = j.transpose() * &j;
        let g = j.transpose() * &rv;
        let grad: Vec<f64> = g.iter().map(|v| 2.0 * v).collect();
        if g.amax() <= self.gradient_tolerance {
            self.stop = Some(TerminationReason::SolverConverged);
            return Ok((
                next_state(state, (x, r, cost), grad, jac),
                Some(argmin::kv!("mu" => self.mu; "trials" => 0_u64;)),
            ));
        }
        let d: Vec<f64> = (0..n).map(|k| a[(k, k)].max(D_MIN)).collect();
        let mut trials = 0_u64;
        loop {
            trials += 1;
            let mut lhs = a.clone();
            for k in 0..n {
                lhs[(k, k)] += self.mu * d[k];
            }
            let Some(chol) = lhs.cholesky() else {
                self.mu *= self.nu;
                self.nu *= 2.0;
                if trials as usize >= self.max_trials {
                    self.stop = Some(TerminationReason::SolverExit(
                        "damped normal equations not positive definite".into(),
                    ));
                    break;
                }
                continue;
            };
            let mut delta = chol.solve(&(-&g));
            let longest = delta.amax();
            if longest > self.max_step {
                delta *= self.max_step / longest;
            }
            // Predicted decrease of ||r + J delta||^2 (= -2 delta^T g - delta^T A delta).
            let predicted = -(2.0 * delta.dot(&g) + (&a * &delta).dot(&delta));
            // Even the linearised model promises no relative decrease worth a solve: converged
            // (MINPACK's `ftol` test on the predicted reduction, without the extra
            // evaluation). Only with little damping, where the step is nearly Gauss-Newton.
            if predicted <= self.cost_tolerance * cost && self.mu <= 1.0 {
                self.stop = Some(TerminationReason::SolverConverged);
                break;
            }
            let x_new: Vec<f64> = x.iter().zip(delta.iter()).map(|(a, b)| a + b).collect();
            let r_new = problem.apply(&x_new)?;
            let cost_new = cost_of(&r_new);
            let actual = cost - cost_new;
            if cost_new.is_finite() && actual > 0.0 {
                let rho = if predicted > 0.0 {
                    actual / predicted
                } else {
                    1.0
                };
                self.mu *= (1.0 - (2.0 * rho - 1.0).powi(3)).max(1.0 / 3.0);
                self.mu = self.mu.max(1e-15);
                self.nu = 2.0;
                let step_norm = delta.norm();
                let x_norm = x_new.iter().map(|v| v * v).sum::<f64>().sqrt();
                self.last_step_norm = step_norm;
                if actual <= self.cost_tolerance * cost
                    || step_norm <= self.step_tolerance * (x_norm + self.step_tolerance)
                    || cost_new <= self.target_cost
                {
                    self.stop = Some(if cost_new <= self.target_cost {
                        TerminationReason::TargetCostReached
                    } else {
                        TerminationReason::SolverConverged
                    });
                }
                return Ok((
                    next_state(state, (x_new, r_new, cost_new), grad, jac),
                    Some(argmin::kv!("mu" => self.mu; "trials" => trials; "rho" => rho;)),
                ));
            }
            self.mu *= self.nu;
            self.nu *= 2.0;
            if trials as usize >= self.max_trials || !self.mu.is_finite() {
                self.stop = Some(TerminationReason::SolverExit(format!(
                    "no decrease after {trials} damping increases (local minimum or noisy objective)"
                )));
                break;
            }
        }
        Ok((
            next_state(state, (x, r, cost), grad, jac),
            Some(argmin::kv!("mu" => self.mu; "trials" => trials;)),
        ))
    }

    fn terminate(&mut self, _state: &LmState) -> TerminationStatus {
        match &self.stop {
            Some(reason) => TerminationStatus::Terminated(reason.clone()),
            None => TerminationStatus::NotTerminated,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use argmin::core::{Executor, State};

    /// Rosenbrock as least squares: r = (10 (y - x^2), 1 - x).
    struct Rosenbrock;

    impl Operator for Rosenbrock {
        type Param = Vec<f64>;
        type Output = Vec<f64>;
        fn apply(&self, p: &Vec<f64>) -> std::result::Result<Vec<f64>, ArgminError> {
            Ok(vec![10.0 * (p[1] - p[0] * p[0]), 1.0 - p[0]])
        }
    }

    impl Jacobian for Rosenbrock {
        type Param = Vec<f64>;
        type Jacobian = Vec<Vec<f64>>;
        fn jacobian(&self, p: &Vec<f64>) -> std::result::Result<Vec<Vec<f64>>, ArgminError> {
            Ok(vec![vec![-20.0 * p[0], 10.0], vec![-1.0, 0.0]])
        }
    }

    #[test]
    fn solves_rosenbrock_from_the_classic_start() {
        let res = Executor::new(Rosenbrock, LevenbergMarquardt::new())
            .configure(|s| s.param(vec![-1.2, 1.0]).max_iters(200))
            .run()
            .unwrap();
        let p = res.state.get_best_param().unwrap();
        assert!(
            (p[0] - 1.0).abs() < 1e-6 && (p[1] - 1.0).abs() < 1e-6,
            "{p:?}"
        );
        assert!(res.state.get_iter() < 100, "{}", res.state.get_iter());
        assert!(matches!(
            res.state.get_termination_reason(),
            Some(TerminationReason::SolverConverged | TerminationReason::TargetCostReached)
        ));
    }

    /// A residual that ignores its second parameter: the step for it must stay zero.
    struct Insensitive;

    impl Operator for Insensitive {
        type Param = Vec<f64>;
        type Output = Vec<f64>;
        fn apply(&self, p: &Vec<f64>) -> std::result::Result<Vec<f64>, ArgminError> {
            Ok(vec![p[0] - 3.0, 2.0 * (p[0] - 3.0)])
        }
    }

    impl Jacobian for Insensitive {
        type Param = Vec<f64>;
        type Jacobian = Vec<Vec<f64>>;
        fn jacobian(&self, _: &Vec<f64>) -> std::result::Result<Vec<Vec<f64>>, ArgminError> {
            Ok(vec![vec![1.0, 0.0], vec![2.0, 0.0]])
        }
    }

    #[test]
    fn insensitive_parameter_does_not_drift() {
        let res = Executor::new(Insensitive, LevenbergMarquardt::new())
            .configure(|s| s.param(vec![0.0, 0.7]).max_iters(50))
            .run()
            .unwrap();
        let p = res.state.get_best_param().unwrap();
        assert!((p[0] - 3.0).abs() < 1e-8);
        assert_eq!(p[1], 0.7);
    }

    #[test]
    fn builders_validate() {
        assert!(LevenbergMarquardt::new().with_initial_damping(0.0).is_err());
        assert!(LevenbergMarquardt::new().with_cost_tolerance(1.0).is_err());
        assert!(LevenbergMarquardt::new().with_step_tolerance(-1.0).is_err());
        assert!(
            LevenbergMarquardt::new()
                .with_gradient_tolerance(f64::NAN)
                .is_err()
        );
        assert!(LevenbergMarquardt::new().with_max_trials(0).is_err());
        assert!(LevenbergMarquardt::new().with_target_cost(-1.0).is_err());
        assert!(LevenbergMarquardt::new().with_max_step(0.0).is_err());
        let e = LevenbergMarquardt::new()
            .with_max_trials(99)
            .unwrap_err()
            .to_string();
        assert!(e.contains("optimiser.max_trials"), "{e}");
    }
}
