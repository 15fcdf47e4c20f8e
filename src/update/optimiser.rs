//! Choosing and running an optimiser through argmin's [`Executor`].
//!
//! - `levenberg-marquardt` ([`super::levenberg_marquardt`]): least squares on the residual
//!   vector with the analytic Jacobian; one eigen solve per accepted step. The default.
//! - `lbfgs`: argmin's L-BFGS (Nocedal, Math. Comp. 35, 1980) with the More-Thuente line
//!   search on the scalar objective, gradient `2 J^T r` from the analytic sensitivities.
//! - `nelder-mead`: argmin's derivative-free simplex method (Nelder & Mead, Comput. J. 7,
//!   1965), started from the start point and one step of `simplex_step` along each unbounded
//!   variable. Slow (tens of eigen solves per parameter) but needs no derivatives, so it is
//!   the cross-check for the gradient-based methods.
//!
//! All of them work on the unbounded variables of [`super::parametrisation`], so bounds hold
//! whatever the method does.

use argmin::core::observers::ObserverMode;
use argmin::core::{Executor, State, TerminationReason};
use argmin::solver::linesearch::MoreThuenteLineSearch;
use argmin::solver::neldermead::NelderMead;
use argmin::solver::quasinewton::LBFGS;
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};

use super::levenberg_marquardt::LevenbergMarquardt;
use super::objective::UpdateObjective;
use super::problem::{ArgminProblem, ProgressObserver};

/// The optimisation method.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Method {
    /// Levenberg-Marquardt (least squares, analytic Jacobian).
    #[serde(rename = "levenberg-marquardt")]
    LevenbergMarquardt,
    /// L-BFGS with More-Thuente line search (analytic gradient).
    #[serde(rename = "lbfgs")]
    Lbfgs,
    /// Nelder-Mead simplex (derivative-free).
    #[serde(rename = "nelder-mead")]
    NelderMead,
}

impl Method {
    /// The job-file spelling.
    pub fn name(self) -> &'static str {
        match self {
            Self::LevenbergMarquardt => "levenberg-marquardt",
            Self::Lbfgs => "lbfgs",
            Self::NelderMead => "nelder-mead",
        }
    }
}

/// Optimiser settings (the `[optimiser]` table of a job file).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct OptimiserOptions {
    /// Method.
    pub method: Method,
    /// Maximum iterations.
    pub max_iterations: u64,
    /// Levenberg-Marquardt: relative cost decrease; L-BFGS: absolute cost change;
    /// Nelder-Mead: standard deviation of the simplex costs relative to the start cost.
    pub cost_tolerance: f64,
    /// Levenberg-Marquardt: relative step in the unbounded variables.
    pub step_tolerance: f64,
    /// Levenberg-Marquardt and L-BFGS: gradient norm.
    pub gradient_tolerance: f64,
    /// Stop when the cost falls to this value (0: never).
    pub target_cost: f64,
    /// Levenberg-Marquardt: initial damping.
    pub initial_damping: f64,
    /// Levenberg-Marquardt: largest step component in the unbounded variables.
    pub max_step: f64,
    /// Nelder-Mead: initial simplex step in the unbounded variables.
    pub simplex_step: f64,
    /// L-BFGS: number of correction pairs kept.
    pub lbfgs_memory: usize,
}

impl Default for OptimiserOptions {
    fn default() -> Self {
        Self {
            method: Method::LevenbergMarquardt,
            max_iterations: 50,
            cost_tolerance: 1e-10,
            step_tolerance: 1e-8,
            gradient_tolerance: 1e-12,
            target_cost: 0.0,
            initial_damping: 1e-3,
            max_step: 2.0,
            simplex_step: 0.5,
            lbfgs_memory: 7,
        }
    }
}

impl OptimiserOptions {
    /// Checks the ranges; errors name `optimiser.<field>`.
    pub fn validate(&self) -> Result<()> {
        if !(1..=100_000).contains(&self.max_iterations) {
            return Err(Error::parameter(
                "optimiser.max_iterations",
                format!("must be in 1..=100000, got {}", self.max_iterations),
            ));
        }
        if !(self.simplex_step.is_finite() && self.simplex_step > 0.0 && self.simplex_step <= 10.0)
        {
            return Err(Error::parameter(
                "optimiser.simplex_step",
                format!("must be in (0, 10], got {}", self.simplex_step),
            ));
        }
        if !(1..=50).contains(&self.lbfgs_memory) {
            return Err(Error::parameter(
                "optimiser.lbfgs_memory",
                format!("must be in 1..=50, got {}", self.lbfgs_memory),
            ));
        }
        self.levenberg_marquardt()?;
        Ok(())
    }

    fn levenberg_marquardt(&self) -> Result<LevenbergMarquardt> {
        LevenbergMarquardt::new()
            .with_initial_damping(self.initial_damping)?
            .with_cost_tolerance(self.cost_tolerance)?
            .with_step_tolerance(self.step_tolerance)?
            .with_gradient_tolerance(self.gradient_tolerance)?
            .with_target_cost(self.target_cost)?
            .with_max_step(self.max_step)
    }
}

/// The outcome of one optimiser run.
#[derive(Debug, Clone, PartialEq)]
pub struct RunOutcome {
    /// Best unbounded variables.
    pub u: Vec<f64>,
    /// Best cost.
    pub cost: f64,
    /// Iterations done.
    pub iterations: u64,
    /// Termination reason (argmin's text).
    pub reason: String,
    /// Whether the run stopped on a tolerance or the target cost (not on the iteration limit
    /// or a failure to progress).
    pub converged: bool,
}

fn from_argmin(e: argmin::core::Error) -> Error {
    match e.downcast::<Error>() {
        Ok(ours) => ours,
        Err(other) => Error::analysis(format!("optimiser: {other}")),
    }
}

fn outcome<I>(state: &I) -> Result<RunOutcome>
where
    I: State<Param = Vec<f64>, Float = f64>,
{
    let u = state
        .get_best_param()
        .or_else(|| state.get_param())
        .cloned()
        .ok_or_else(|| Error::analysis("the optimiser returned no parameters"))?;
    let reason = state.get_termination_reason();
    let converged = matches!(
        reason,
        Some(TerminationReason::SolverConverged | TerminationReason::TargetCostReached)
    );
    Ok(RunOutcome {
        u,
        cost: state.get_best_cost(),
        iterations: state.get_iter(),
        reason: reason.map_or_else(|| "not terminated".to_string(), |r| r.text().to_string()),
        converged,
    })
}

/// Runs the configured optimiser from `u0`, reporting every iteration to `observer`.
pub fn run_optimiser(
    objective: &UpdateObjective,
    u0: Vec<f64>,
    options: &OptimiserOptions,
    observer: ProgressObserver,
) -> Result<RunOutcome> {
    options.validate()?;
    let problem = ArgminProblem { objective };
    let max_iters = options.max_iterations;
    match options.method {
        Method::LevenbergMarquardt => {
            let solver = options.levenberg_marquardt()?;
            let res = Executor::new(problem, solver)
                .configure(|s| s.param(u0).max_iters(max_iters))
                .add_observer(observer, ObserverMode::Always)
                .run()
                .map_err(from_argmin)?;
            outcome(&res.state)
        }
        Method::Lbfgs => {
            let solver = LBFGS::new(MoreThuenteLineSearch::new(), options.lbfgs_memory)
                .with_tolerance_grad(options.gradient_tolerance)
                .map_err(from_argmin)?
                .with_tolerance_cost(options.cost_tolerance)
                .map_err(from_argmin)?;
            let res = Executor::new(problem, solver)
                .configure(|s| {
                    s.param(u0)
                        .max_iters(max_iters)
                        .target_cost(options.target_cost)
                })
                .add_observer(observer, ObserverMode::Always)
                .run()
                .map_err(from_argmin)?;
            outcome(&res.state)
        }
        Method::NelderMead => {
            let start_cost = objective.evaluate(&u0)?.cost;
            let mut simplex = vec![u0.clone()];
            for i in 0..u0.len() {
                let mut v = u0.clone();
                v[i] += options.simplex_step;
                simplex.push(v);
            }
            let solver = NelderMead::new(simplex)
                .with_sd_tolerance(options.cost_tolerance * start_cost.max(f64::MIN_POSITIVE))
                .map_err(from_argmin)?;
            let res = Executor::new(problem, solver)
                .configure(|s| s.max_iters(max_iters).target_cost(options.target_cost))
                .add_observer(observer, ObserverMode::Always)
                .run()
                .map_err(from_argmin)?;
            outcome(&res.state)
        }
    }
}
