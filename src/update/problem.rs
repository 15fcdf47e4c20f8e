//! The thin adapter between the update objective and argmin: argmin's problem traits on top
//! of [`UpdateObjective`], and an observer that turns argmin's iteration states into
//! [`Progress`] reports.
//!
//! argmin's traits take `&self`; the objective caches evaluations behind interior mutability
//! so that `cost` followed by `gradient` (L-BFGS) or `apply` followed by `jacobian`
//! (Levenberg-Marquardt) at the same point costs one eigen solve. Library errors travel
//! through argmin as `anyhow` errors and are recovered intact by the driver.

use std::cell::{Cell, RefCell};
use std::rc::Rc;

use argmin::core::observers::Observe;
use argmin::core::{CostFunction, Error as ArgminError, Gradient, Jacobian, KV, Operator, State};

use super::objective::UpdateObjective;
use super::parametrisation::Parametrisation;

/// argmin's view of an [`UpdateObjective`] (variables: the unbounded `u`).
#[derive(Debug, Clone, Copy)]
pub struct ArgminProblem<'a> {
    /// The objective.
    pub objective: &'a UpdateObjective,
}

/// Whether an error at a trial point should make the point infeasible (the model ran but the
/// eigen analysis failed there) rather than stop the run (bad input, a bug).
fn infeasible(e: &crate::error::Error) -> bool {
    e.failure().is_some()
}

impl CostFunction for ArgminProblem<'_> {
    type Param = Vec<f64>;
    type Output = f64;

    /// `+inf` at a point the model cannot be evaluated at (the optimisers step back).
    fn cost(&self, u: &Vec<f64>) -> Result<f64, ArgminError> {
        match self.objective.evaluate(u) {
            Ok(e) => Ok(e.cost),
            Err(e) if infeasible(&e) => Ok(f64::INFINITY),
            Err(e) => Err(e.into()),
        }
    }
}

impl Gradient for ArgminProblem<'_> {
    type Param = Vec<f64>;
    type Gradient = Vec<f64>;

    fn gradient(&self, u: &Vec<f64>) -> Result<Vec<f64>, ArgminError> {
        Ok(self.objective.gradient(u)?)
    }
}

impl Operator for ArgminProblem<'_> {
    type Param = Vec<f64>;
    type Output = Vec<f64>;

    /// Residuals of `+inf` at a point the model cannot be evaluated at.
    fn apply(&self, u: &Vec<f64>) -> Result<Vec<f64>, ArgminError> {
        match self.objective.evaluate(u) {
            Ok(e) => Ok(e.residuals.clone()),
            Err(e) if infeasible(&e) => {
                Ok(vec![f64::INFINITY; self.objective.residual_layout().len()])
            }
            Err(e) => Err(e.into()),
        }
    }
}

impl Jacobian for ArgminProblem<'_> {
    type Param = Vec<f64>;
    type Jacobian = Vec<Vec<f64>>;

    fn jacobian(&self, u: &Vec<f64>) -> Result<Vec<Vec<f64>>, ArgminError> {
        Ok(self.objective.jacobian(u)?)
    }
}

/// What the driver reports while a job runs.
#[derive(Debug, Clone, PartialEq)]
pub enum Progress {
    /// The job is read and about to run ([`crate::update::update`] sends it first).
    Job {
        /// Job name.
        name: String,
        /// Tuned parameters.
        parameters: usize,
        /// Targets.
        targets: usize,
        /// Mapped sensors.
        sensors: usize,
        /// Optimiser (job-file spelling).
        method: &'static str,
        /// Runs: the job's start values and its further starting points.
        runs: usize,
        /// Notes from reading the job (unmapped channels, complex shapes).
        notes: Vec<String>,
    },
    /// A run from a starting point begins.
    Start {
        /// Run index (0 = the job's own start values).
        run: usize,
        /// Number of runs.
        runs: usize,
        /// Physical start values.
        parameters: Vec<f64>,
        /// Parameter names.
        names: Vec<String>,
    },
    /// An optimiser iteration finished.
    Iteration {
        /// Run index.
        run: usize,
        /// Iteration number (0 = the start).
        iteration: u64,
        /// Objective.
        cost: f64,
        /// Best objective so far.
        best_cost: f64,
        /// Current physical parameter values.
        parameters: Vec<f64>,
        /// Eigen solves so far in this run.
        evaluations: usize,
    },
    /// A run ended.
    Finished {
        /// Run index.
        run: usize,
        /// Termination reason.
        reason: String,
        /// Final objective.
        cost: f64,
    },
}

/// One row of the iteration history.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct IterationRecord {
    /// Iteration (0 = start).
    pub iteration: u64,
    /// Objective at the current point.
    pub cost: f64,
    /// Best objective so far.
    pub best_cost: f64,
    /// Physical parameter values.
    pub parameters: Vec<f64>,
    /// Eigen solves so far.
    pub evaluations: usize,
}

/// Shared between the driver and the observer: the history of the current run and the
/// progress sink.
pub struct RunLog {
    /// History of the current run.
    pub history: Vec<IterationRecord>,
    /// Run index.
    pub run: usize,
    sink: Box<dyn FnMut(&Progress)>,
}

impl RunLog {
    /// A log that forwards progress to `sink`.
    pub fn new(sink: Box<dyn FnMut(&Progress)>) -> Self {
        Self {
            history: Vec::new(),
            run: 0,
            sink,
        }
    }

    /// Reports `p`.
    pub fn report(&mut self, p: &Progress) {
        (self.sink)(p);
    }
}

/// The argmin observer: records every iteration and forwards it. (argmin wants observers
/// `'static`, hence shared handles rather than a borrow of the objective.)
pub struct ProgressObserver {
    /// The shared log.
    pub log: Rc<RefCell<RunLog>>,
    /// To turn `u` into physical values.
    pub parametrisation: Parametrisation,
    /// The objective's eigen-solve counter ([`UpdateObjective::evaluation_counter`]).
    pub counter: Rc<Cell<usize>>,
    /// Eigen solves before this run started.
    pub evaluations_before: usize,
}

impl ProgressObserver {
    /// `completed`: iterations finished (argmin increments its counter after calling the
    /// observers, so after iteration k the state still says k - 1).
    fn record<I>(&mut self, state: &I, completed: u64)
    where
        I: State<Param = Vec<f64>, Float = f64>,
    {
        let Some(u) = state.get_param() else { return };
        let parameters = self.parametrisation.to_physical(u);
        let record = IterationRecord {
            iteration: completed,
            cost: state.get_cost(),
            best_cost: state.get_best_cost(),
            parameters,
            evaluations: self.counter.get() - self.evaluations_before,
        };
        let mut log = self.log.borrow_mut();
        let progress = Progress::Iteration {
            run: log.run,
            iteration: record.iteration,
            cost: record.cost,
            best_cost: record.best_cost,
            parameters: record.parameters.clone(),
            evaluations: record.evaluations,
        };
        log.history.push(record);
        log.report(&progress);
    }
}

impl<I> Observe<I> for ProgressObserver
where
    I: State<Param = Vec<f64>, Float = f64>,
{
    fn observe_init(&mut self, _name: &str, state: &I, _kv: &KV) -> Result<(), ArgminError> {
        self.record(state, 0);
        Ok(())
    }

    fn observe_iter(&mut self, state: &I, _kv: &KV) -> Result<(), ArgminError> {
        self.record(state, state.get_iter() + 1);
        Ok(())
    }
}
