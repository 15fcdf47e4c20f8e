//! Running an update job: assemble once, evaluate the start, run the optimiser from every
//! starting point, keep the best run, and collect everything a report needs (parameters,
//! frequencies and MACs before and after, histories, identifiability, what was not reached).
//!
//! Progress goes to a caller-supplied sink (the CLI prints it; tests collect it); the library
//! itself prints nothing.

use std::cell::RefCell;
use std::collections::BTreeMap;
use std::path::PathBuf;
use std::rc::Rc;
use std::time::Instant;

use serde::Serialize;

use crate::error::{Error, Failure, Result};
use crate::fe::{AssemblyOptions, Model, System};

use super::evaluate::ModelEvaluator;
use super::identifiability::{Identifiability, analyse};
use super::job::{ModelOrigin, UpdateJob};
use super::objective::{Evaluation, ResidualKind, UpdateObjective};
use super::optimiser::run_optimiser;
use super::parametrisation::{Parametrisation, Scaling};
use super::problem::{IterationRecord, Progress, ProgressObserver, RunLog};
use super::sensitivity::cluster_sensitivities;
use super::sensors::ResolvedSensor;

/// A tuned parameter before and after.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ParameterResult {
    /// Model parameter name.
    pub name: String,
    /// Unit (from the model).
    pub unit: Option<String>,
    /// Start value of the job.
    pub initial: f64,
    /// Updated value (best run).
    pub final_value: f64,
    /// Lower bound.
    pub min: f64,
    /// Upper bound.
    pub max: f64,
    /// Scaling.
    pub scaling: Scaling,
    /// `final / initial`.
    pub ratio: f64,
    /// Whether the final value lies within 1 % of the scaled range of a bound.
    pub at_bound: bool,
    /// Whether the targets determine it (final identifiability).
    pub determined: bool,
}

/// A target's model partner at one point.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PairedState {
    /// Model mode index (0-based, ascending frequency), if paired.
    pub mode: Option<usize>,
    /// Model frequency, Hz.
    pub frequency_hz: Option<f64>,
    /// `(f_model - f_target) / f_target`.
    pub relative_error: Option<f64>,
    /// Subspace MAC of the pair (None without a shape).
    pub mac: Option<f64>,
    /// Ordinary MAC against the mode alone.
    pub single_mac: Option<f64>,
    /// Model mode label (`bending n=1`).
    pub label: Option<String>,
    /// Size of the mode's degenerate cluster.
    pub cluster_size: usize,
}

/// One target before and after.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TargetResult {
    /// Label.
    pub label: String,
    /// Where it came from.
    pub source: String,
    /// Measured frequency, Hz.
    pub frequency_hz: f64,
    /// Measured nodal diameters.
    pub nodal_diameter: Option<usize>,
    /// Whether it had a shape.
    pub has_shape: bool,
    /// Frequency weight.
    pub frequency_weight: f64,
    /// MAC weight.
    pub mac_weight: f64,
    /// At the start values.
    pub before: PairedState,
    /// At the updated values.
    pub after: PairedState,
}

/// The model's modes at one point (for reports).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ModeSummary {
    /// Frequencies, Hz.
    pub frequencies_hz: Vec<f64>,
    /// Labels.
    pub labels: Vec<String>,
    /// Nodal diameters.
    pub nodal_diameters: Vec<Option<usize>>,
    /// Visibility at the sensors.
    pub visibility: Vec<f64>,
    /// Ordinary MAC `[target][mode]` (NaN where the target has no shape).
    pub mac_matrix: Vec<Vec<f64>>,
    /// Sturm check passed (or not run).
    pub sturm_ok: bool,
    /// Largest backward error of the eigenpairs.
    pub max_residual: f64,
}

/// One optimiser run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RunSummary {
    /// Start values.
    pub start: Vec<f64>,
    /// Best values.
    pub final_values: Vec<f64>,
    /// Start objective.
    pub initial_cost: f64,
    /// Best objective.
    pub final_cost: f64,
    /// Iterations.
    pub iterations: u64,
    /// Eigen solves.
    pub evaluations: usize,
    /// Termination reason.
    pub reason: String,
    /// Stopped on a tolerance.
    pub converged: bool,
    /// Wall time, s.
    pub wall_time_s: f64,
    /// Final model frequency paired with each target (None: unpaired).
    pub final_frequencies_hz: Vec<Option<f64>>,
    /// Iteration history.
    pub history: Vec<IterationRecord>,
}

/// Two targets paired with one degenerate model cluster, and whether any tuned parameter can
/// split it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DegeneratePairing {
    /// Target indices.
    pub targets: Vec<usize>,
    /// Their measured frequencies, Hz.
    pub target_frequencies_hz: Vec<f64>,
    /// The cluster's model modes.
    pub modes: Vec<usize>,
    /// The cluster's frequencies, Hz.
    pub model_frequencies_hz: Vec<f64>,
    /// Measured relative split `(f_max - f_min) / f_mean`.
    pub measured_split: f64,
    /// Model relative split.
    pub model_split: f64,
    /// Per tuned parameter: the fastest relative frequency split it can produce per unit
    /// scaled parameter (`d((f_max - f_min)/f) / dx`, basis independent).
    pub split_sensitivity: Vec<f64>,
    /// Per tuned parameter: how fast it moves the cluster's mean, `d ln f / dx`.
    pub mean_sensitivity: Vec<f64>,
    /// Whether some parameter can split the cluster (largest split sensitivity above 1e-6).
    pub splittable: bool,
}

/// What a job ran on, as its report names it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct JobSetup {
    /// The job file.
    pub file: PathBuf,
    /// The job's description.
    pub description: String,
    /// Where the model came from.
    pub origin: ModelOrigin,
    /// Model parameters fixed by the job (`model.set`).
    pub fixed_parameters: BTreeMap<String, f64>,
    /// The sensors, resolved on the model.
    pub sensors: Vec<ResolvedSensor>,
}

impl JobSetup {
    /// The setup of `job`.
    pub fn of(job: &UpdateJob) -> Self {
        Self {
            file: job.path.clone(),
            description: job.description.clone(),
            origin: job.origin.clone(),
            fixed_parameters: job.fixed.clone(),
            sensors: job.sensors.clone(),
        }
    }
}

/// Everything an update produced.
#[derive(Debug, Clone, Serialize)]
pub struct UpdateOutcome {
    /// Job name.
    pub job: String,
    /// Method.
    pub method: String,
    /// What the job ran on (its file, model, fixed values and sensors).
    pub setup: JobSetup,
    /// Parameters.
    pub parameters: Vec<ParameterResult>,
    /// Targets.
    pub targets: Vec<TargetResult>,
    /// Objective at the start values.
    pub initial_cost: f64,
    /// Objective of the best run.
    pub final_cost: f64,
    /// Index of the best run.
    pub best_run: usize,
    /// Every run (0: the job's start values).
    pub runs: Vec<RunSummary>,
    /// Model modes at the start values.
    pub modes_before: ModeSummary,
    /// Model modes at the updated values.
    pub modes_after: ModeSummary,
    /// Identifiability at the start values.
    pub identifiability_initial: Identifiability,
    /// Identifiability at the updated values.
    pub identifiability_final: Identifiability,
    /// Residual labels (rows of the sensitivity matrices).
    pub residual_labels: Vec<String>,
    /// Scaled sensitivity matrix at the updated values, `[residual][parameter]`.
    pub sensitivity_final: Vec<Vec<f64>>,
    /// Targets sharing a degenerate model cluster at the updated values.
    pub degenerate_pairings: Vec<DegeneratePairing>,
    /// Warnings (unpaired targets, undetermined parameters, bounds, unreachable splits).
    pub warnings: Vec<String>,
    /// Trial points the model could not be evaluated at.
    pub failed_evaluations: Vec<super::objective::FailedEvaluation>,
    /// Notes from reading the job.
    pub notes: Vec<String>,
    /// Model equations.
    pub equations: usize,
    /// Modes computed per evaluation.
    pub modes_per_evaluation: usize,
    /// Total eigen solves.
    pub evaluations: usize,
    /// Wall time of the whole update (assembly, all runs, final analysis), s.
    pub wall_time_s: f64,
    /// The updated model (complete, with the final parameter values).
    #[serde(skip)]
    pub updated_model: Model,
}

/// An update whose targets pair with no model mode has nothing to fit: an analysis failure
/// (exit status 1) that lists both sides, instead of a run that "converges" on nothing.
fn no_pair_check(job: &UpdateJob, e: &Evaluation, when: &str) -> Result<()> {
    if e.pairing.pairs.iter().any(Option::is_some) {
        return Ok(());
    }
    let targets: Vec<String> = job
        .targets
        .iter()
        .map(|t| match t.nodal_diameter {
            Some(n) => format!("{:.4} Hz (n = {n})", t.frequency_hz),
            None => format!("{:.4} Hz", t.frequency_hz),
        })
        .collect();
    let modes: Vec<String> = e
        .modal
        .frequencies_hz
        .iter()
        .zip(&e.modal.labels)
        .map(|(f, l)| {
            if l.is_empty() {
                format!("{f:.4}")
            } else {
                format!("{f:.4} ({l})")
            }
        })
        .collect();
    Err(Error::failed(
        Failure::NoResult,
        format!(
            "no target is paired with a model mode {when} (pairing needs a mode within {:.0} % of \
         the target frequency, with its nodal diameter): targets {}; model modes (Hz) {}. \
         Check the targets, the sensor mapping and `pairing.max_frequency_error`",
            100.0 * job.pairing.max_frequency_error,
            targets.join(", "),
            modes.join(", ")
        ),
    ))
}

fn paired_state(e: &Evaluation, t: usize) -> PairedState {
    match &e.pairing.pairs[t] {
        Some(p) => PairedState {
            mode: Some(p.mode),
            frequency_hz: Some(e.modal.frequencies_hz[p.mode]),
            relative_error: Some(p.frequency_error),
            mac: (!p.mac.is_nan()).then_some(p.mac),
            single_mac: (!p.single_mac.is_nan()).then_some(p.single_mac),
            label: Some(e.modal.labels[p.mode].clone()).filter(|l| !l.is_empty()),
            cluster_size: p.cluster.len(),
        },
        None => PairedState {
            mode: None,
            frequency_hz: None,
            relative_error: None,
            mac: None,
            single_mac: None,
            label: None,
            cluster_size: 0,
        },
    }
}

fn mode_summary(e: &Evaluation) -> ModeSummary {
    ModeSummary {
        frequencies_hz: e.modal.frequencies_hz.clone(),
        labels: e.modal.labels.clone(),
        nodal_diameters: e.modal.nodal_diameters.clone(),
        visibility: e.modal.visibility.clone(),
        mac_matrix: e.pairing.mac_matrix.clone(),
        sturm_ok: e.modal.modes.sturm.is_none_or(|s| s.passed()),
        max_residual: e.modal.modes.max_residual(),
    }
}

fn degenerate_pairings(objective: &UpdateObjective, e: &Evaluation) -> Vec<DegeneratePairing> {
    let mut out = Vec::new();
    for cluster in &e.pairing.clusters {
        if cluster.len() < 2 {
            continue;
        }
        let targets: Vec<usize> = (0..objective.targets().len())
            .filter(|&t| {
                e.pairing.pairs[t]
                    .as_ref()
                    .is_some_and(|p| cluster.contains(&p.mode))
            })
            .collect();
        if targets.len() < 2 {
            continue;
        }
        let tf: Vec<f64> = targets
            .iter()
            .map(|&t| objective.targets()[t].frequency_hz)
            .collect();
        let mf: Vec<f64> = cluster.iter().map(|&j| e.modal.frequencies_hz[j]).collect();
        let split = |v: &[f64]| {
            let max = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            let min = v.iter().copied().fold(f64::INFINITY, f64::min);
            (max - min) / (v.iter().sum::<f64>() / v.len() as f64)
        };
        let sens = objective.with_evaluator(|ev| {
            cluster_sensitivities(
                e.modal.modes.vectors.as_ref(),
                &e.modal.modes.eigenvalues,
                cluster,
                ev.derivatives(),
            )
        });
        let scale = objective.parametrisation().dphysical_dscaled(&e.parameters);
        let lambda = cluster
            .iter()
            .map(|&j| e.modal.modes.eigenvalues[j])
            .sum::<f64>()
            / cluster.len() as f64;
        // d ln f = d lambda / (2 lambda).
        let split_sensitivity: Vec<f64> = sens
            .iter()
            .zip(&scale)
            .map(|(s, d)| s.spread * d / (2.0 * lambda))
            .collect();
        let mean_sensitivity: Vec<f64> = sens
            .iter()
            .zip(&scale)
            .map(|(s, d)| s.mean * d / (2.0 * lambda))
            .collect();
        let largest = split_sensitivity
            .iter()
            .fold(0.0_f64, |a, b| a.max(b.abs()));
        out.push(DegeneratePairing {
            targets,
            measured_split: split(&tf),
            target_frequencies_hz: tf,
            modes: cluster.clone(),
            model_split: split(&mf),
            model_frequencies_hz: mf,
            split_sensitivity,
            mean_sensitivity,
            splittable: largest > 1e-6,
        });
    }
    out
}

fn residual_labels(objective: &UpdateObjective) -> Vec<String> {
    objective
        .residual_layout()
        .iter()
        .map(|r| {
            let t = &objective.targets()[r.target].label;
            match r.kind {
                ResidualKind::Frequency => format!("frequency {t}"),
                ResidualKind::Mac => format!("1 - MAC {t}"),
            }
        })
        .collect()
}

/// The update problem of a job, assembled once: the objective over the tuned parameters.
struct Prepared {
    objective: UpdateObjective,
    parametrisation: Parametrisation,
    names: Vec<String>,
    equations: usize,
}

/// Step 1: assembles the model once and sets up the evaluator and the objective.
fn prepare(job: &UpdateJob) -> Result<Prepared> {
    let system = System::build(&job.model, &AssemblyOptions::excluding(&job.exclude_groups))?;
    let equations = system.equation_count();
    let names: Vec<String> = job.parameters.iter().map(|p| p.name.clone()).collect();
    let evaluator = ModelEvaluator::new(&job.model, system, &names, &job.sensors, &job.modes)?;
    let parametrisation = Parametrisation::new(job.parameters.clone())?;
    let objective = UpdateObjective::new(
        evaluator,
        parametrisation.clone(),
        job.targets.clone(),
        job.pairing.clone(),
    )?;
    Ok(Prepared {
        objective,
        parametrisation,
        names,
        equations,
    })
}

/// The end of one optimiser run: its summary, and the point it reached with its cost (`None`
/// for a run that failed).
struct RunResult {
    summary: RunSummary,
    reached: Option<(Vec<f64>, f64)>,
}

/// Step 2: one optimiser run from the physical start values `start`.
fn run_from(
    job: &UpdateJob,
    problem: &Prepared,
    log: &Rc<RefCell<RunLog>>,
    run: usize,
    start: &[f64],
) -> Result<RunResult> {
    let objective = &problem.objective;
    let t0 = Instant::now();
    {
        let mut l = log.borrow_mut();
        l.run = run;
        l.history.clear();
        l.report(&Progress::Start {
            run,
            runs: 1 + job.starts.len(),
            parameters: start.to_vec(),
            names: problem.names.clone(),
        });
    }
    // Eigen solves of this run (the start of run 0 is already cached from the initial
    // evaluation).
    let evaluations_before = objective.evaluations();
    let u0 = problem.parametrisation.to_unbounded(start)?;
    let attempt = (|| -> Result<_> {
        let initial_cost = objective.evaluate(&u0)?.cost;
        let observer = ProgressObserver {
            log: Rc::clone(log),
            parametrisation: problem.parametrisation.clone(),
            counter: objective.evaluation_counter(),
            evaluations_before,
        };
        let outcome = run_optimiser(objective, u0.clone(), &job.optimiser, observer)?;
        let end = objective.evaluate(&outcome.u)?;
        Ok((initial_cost, outcome, end))
    })();
    let finish = |reason: &str, cost: f64| {
        let mut l = log.borrow_mut();
        l.report(&Progress::Finished {
            run,
            reason: reason.to_string(),
            cost,
        });
        std::mem::take(&mut l.history)
    };
    let (initial_cost, outcome, end) = match attempt {
        Ok(x) => x,
        // The eigen analysis failed at the start or the optimiser gave up on a failing
        // point: record the run as failed and go on with the other starts.
        Err(e) if e.failure().is_some() => {
            let reason = format!("failed: {}", e.failure_detail());
            let history = finish(&reason, f64::INFINITY);
            let summary = RunSummary {
                start: start.to_vec(),
                final_values: start.to_vec(),
                initial_cost: f64::INFINITY,
                final_cost: f64::INFINITY,
                iterations: history.last().map_or(0, |h| h.iteration),
                evaluations: objective.evaluations() - evaluations_before,
                reason,
                converged: false,
                wall_time_s: t0.elapsed().as_secs_f64(),
                final_frequencies_hz: vec![None; job.targets.len()],
                history,
            };
            return Ok(RunResult {
                summary,
                reached: None,
            });
        }
        Err(other) => return Err(other),
    };
    let final_frequencies_hz = (0..job.targets.len())
        .map(|t| {
            end.pairing.pairs[t]
                .as_ref()
                .map(|p| end.modal.frequencies_hz[p.mode])
        })
        .collect();
    let history = finish(&outcome.reason, end.cost);
    let summary = RunSummary {
        start: start.to_vec(),
        final_values: end.parameters.clone(),
        initial_cost,
        final_cost: end.cost,
        iterations: outcome.iterations,
        evaluations: objective.evaluations() - evaluations_before,
        reason: outcome.reason.clone(),
        converged: outcome.converged,
        wall_time_s: t0.elapsed().as_secs_f64(),
        final_frequencies_hz,
        history,
    };
    Ok(RunResult {
        summary,
        reached: Some((outcome.u, end.cost)),
    })
}

/// Step 3: every tuned parameter before and after.
fn parameter_results(
    job: &UpdateJob,
    problem: &Prepared,
    fin: &Evaluation,
    identifiability: &Identifiability,
) -> Vec<ParameterResult> {
    let undetermined = identifiability.undetermined();
    let at_bound = problem.parametrisation.at_bound(&fin.parameters, 0.01);
    job.parameters
        .iter()
        .enumerate()
        .map(|(k, p)| ParameterResult {
            name: p.name.clone(),
            unit: job.model.parameter(&p.name).and_then(|mp| mp.unit.clone()),
            initial: p.start,
            final_value: fin.parameters[k],
            min: p.min,
            max: p.max,
            scaling: p.scaling,
            ratio: fin.parameters[k] / p.start,
            at_bound: at_bound[k],
            determined: !undetermined.contains(&p.name),
        })
        .collect()
}

/// Step 3: every target with its model partner before and after.
fn target_results(job: &UpdateJob, initial: &Evaluation, fin: &Evaluation) -> Vec<TargetResult> {
    job.targets
        .iter()
        .enumerate()
        .map(|(t, target)| TargetResult {
            label: target.label.clone(),
            source: target.source.clone(),
            frequency_hz: target.frequency_hz,
            nodal_diameter: target.nodal_diameter,
            has_shape: target.has_shape(),
            frequency_weight: target.frequency_weight,
            mac_weight: target.mac_weight,
            before: paired_state(initial, t),
            after: paired_state(fin, t),
        })
        .collect()
}

/// Step 4: what the user should know about the result: unpaired targets, parameters the
/// targets do not determine or that ended at a bound, splits no parameter reaches.
fn result_warnings(
    job: &UpdateJob,
    fin: &Evaluation,
    identifiability: &Identifiability,
    parameters: &[ParameterResult],
    degenerate: &[DegeneratePairing],
) -> Vec<String> {
    let mut warnings = Vec::new();
    for t in fin.pairing.unpaired() {
        warnings.push(format!(
            "target {} ({}) has no model partner after the update (no visible mode within {:.0} % with matching nodal diameter)",
            t + 1,
            job.targets[t].label,
            100.0 * job.pairing.max_frequency_error
        ));
    }
    for name in &identifiability.insensitive {
        warnings.push(format!(
            "parameter `{name}` is not determined by the targets: they do not depend on it (its value stays where the optimiser left it)"
        ));
    }
    for w in &identifiability.weak_directions {
        if w.parameters.len() > 1 || !identifiability.insensitive.contains(&w.parameters[0]) {
            warnings.push(format!(
                "the targets cannot separate {} (singular value {:.2e} = {:.1e} of the largest)",
                w.parameters.join(" and "),
                w.singular_value,
                w.relative
            ));
        }
    }
    for p in parameters.iter().filter(|p| p.at_bound) {
        warnings.push(format!(
            "parameter `{}` ended at a bound ({} in [{}, {}])",
            p.name, p.final_value, p.min, p.max
        ));
    }
    for d in degenerate {
        if !d.splittable && d.measured_split > 1e-3 {
            warnings.push(unreachable_split_warning(d));
        }
    }
    warnings
}

fn unreachable_split_warning(d: &DegeneratePairing) -> String {
    let largest = d
        .split_sensitivity
        .iter()
        .fold(0.0_f64, |a, b| a.max(b.abs()));
    format!(
        "targets {} ({} Hz, measured split {:.1} %) share one degenerate model pair at {:.4} Hz: no tuned parameter splits it (largest split sensitivity {:.1e} per unit scaled parameter), so the split is not reachable with these parameters",
        d.targets
            .iter()
            .map(|t| (t + 1).to_string())
            .collect::<Vec<_>>()
            .join(" and "),
        d.target_frequencies_hz
            .iter()
            .map(|f| format!("{f}"))
            .collect::<Vec<_>>()
            .join(" / "),
        100.0 * d.measured_split,
        d.model_frequencies_hz[0],
        largest
    )
}

/// Step 4: what the user should know about the runs: rejected trial points, failed runs, a
/// best run that did not converge.
fn run_warnings(
    failures: &[super::objective::FailedEvaluation],
    runs: &[RunSummary],
    best_run: usize,
) -> Vec<String> {
    let mut warnings = Vec::new();
    if let Some(first) = failures.first() {
        warnings.push(format!(
            "{} trial point(s) could not be evaluated and were rejected by the optimiser (first: {})",
            failures.len(),
            first.message
        ));
    }
    for (i, r) in runs.iter().enumerate() {
        if r.reason.starts_with("failed") {
            warnings.push(format!("run {} {}", i + 1, r.reason));
        }
    }
    if !runs[best_run].converged {
        warnings.push(format!(
            "the best run did not converge: {}",
            runs[best_run].reason
        ));
    }
    warnings
}

/// Step 5: the job's model with the updated values, its description saying so.
fn updated_model(job: &UpdateJob, names: &[String], values: &[f64]) -> Result<Model> {
    let mut model = job.model.clone();
    for (name, v) in names.iter().zip(values) {
        model.set_parameter(name, *v)?;
    }
    model.description = format!(
        "{} Updated by the update job `{}` ({}): {}.",
        model.description,
        job.name,
        job.optimiser.method.name(),
        names
            .iter()
            .zip(values)
            .map(|(n, v)| format!("{n} = {v:.6e}"))
            .collect::<Vec<_>>()
            .join(", ")
    );
    Ok(model)
}

/// Runs `job`, sending progress to `sink`.
pub fn run_job(job: &UpdateJob, sink: Box<dyn FnMut(&Progress)>) -> Result<UpdateOutcome> {
    let clock = Instant::now();
    // 1. Assemble once; evaluate the start.
    let problem = prepare(job)?;
    let objective = &problem.objective;
    let start = problem.parametrisation.start();
    let initial = objective.evaluate_physical(&start)?;
    no_pair_check(job, &initial, "at the start values")?;
    let residual_labels = residual_labels(objective);
    let identifiability_initial = analyse(
        &objective.sensitivity_scaled(&initial),
        &problem.names,
        job.rcond,
    );

    // 2. A run from every starting point; the best one counts.
    let log = Rc::new(RefCell::new(RunLog::new(sink)));
    let mut runs = Vec::with_capacity(1 + job.starts.len());
    let mut best: Option<(usize, Vec<f64>, f64)> = None;
    for (run, s) in std::iter::once(&start).chain(&job.starts).enumerate() {
        let result = run_from(job, &problem, &log, run, s)?;
        runs.push(result.summary);
        if let Some((u, cost)) = result.reached
            && best.as_ref().is_none_or(|b| cost < b.2)
        {
            best = Some((run, u, cost));
        }
    }
    let (best_run, best_u, _) = best.ok_or_else(|| {
        Error::failed(
            Failure::NoResult,
            format!(
                "every run failed: {}",
                runs.iter()
                    .map(|r| r.reason.as_str())
                    .collect::<Vec<_>>()
                    .join("; ")
            ),
        )
    })?;

    // 3. The final analysis at the best point.
    let fin = objective.evaluate(&best_u)?;
    let sensitivity_final = objective.sensitivity_scaled(&fin);
    let identifiability_final = analyse(&sensitivity_final, &problem.names, job.rcond);
    let degenerate = degenerate_pairings(objective, &fin);
    let parameters = parameter_results(job, &problem, &fin, &identifiability_final);
    let targets = target_results(job, &initial, &fin);
    no_pair_check(job, &fin, "after the update")?;

    // 4. Warnings; 5. the updated model.
    let failures = objective.failures();
    let mut warnings = result_warnings(job, &fin, &identifiability_final, &parameters, &degenerate);
    warnings.extend(run_warnings(&failures, &runs, best_run));
    let updated_model = updated_model(job, &problem.names, &fin.parameters)?;

    Ok(UpdateOutcome {
        job: job.name.clone(),
        method: job.optimiser.method.name().to_string(),
        setup: JobSetup::of(job),
        parameters,
        targets,
        initial_cost: initial.cost,
        final_cost: fin.cost,
        best_run,
        runs,
        modes_before: mode_summary(&initial),
        modes_after: mode_summary(&fin),
        identifiability_initial,
        identifiability_final,
        residual_labels,
        sensitivity_final,
        degenerate_pairings: degenerate,
        warnings,
        failed_evaluations: failures,
        notes: job.notes.clone(),
        equations: problem.equations,
        modes_per_evaluation: job.modes.count,
        evaluations: objective.evaluations(),
        wall_time_s: clock.elapsed().as_secs_f64(),
        updated_model,
    })
}
