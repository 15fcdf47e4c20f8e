//! Release benchmark of model updating: `cargo bench --bench update`.
//!
//! - the shipped job `models/update-main-beam.toml` end to end, as `enterprise-modal update`
//!   runs it: read the job, generate and assemble the wheel, plan the solver, run
//!   Levenberg-Marquardt from each of the three starting points, analyse identifiability and
//!   write the report (updated model, update.json, five SVGs) to a temporary directory;
//! - the same from the job's own start only;
//! - one model evaluation (refill K and M, numeric LDL^T, block Lanczos for 10 modes, sensor
//!   observation and classification), with and without the Sturm check, and the analytic
//!   Jacobian at that point.
//!
//! Single-threaded (faer runs sequentially in the eigen solver). Prints the median of the
//! repetitions; the machine may be shared, so treat the figures as preliminary.

use std::path::Path;
use std::time::Instant;

use enterprise_modal::fe::{AssemblyOptions, System};
use enterprise_modal::report::update::write_update_report;
use enterprise_modal::update::evaluate::{ModeOptions, ModelEvaluator};
use enterprise_modal::update::objective::UpdateObjective;
use enterprise_modal::update::parametrisation::Parametrisation;
use enterprise_modal::update::{read_job, run_job};

const JOB: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/models/update-main-beam.toml");

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn end_to_end(single_start: bool) -> (f64, usize, u64) {
    let dir = std::env::temp_dir().join(format!("update-bench-{}", std::process::id()));
    let t0 = Instant::now();
    let mut job = read_job(Path::new(JOB)).expect("job");
    if single_start {
        job.starts.clear();
    }
    let out = run_job(&job, Box::new(|_| {})).expect("update");
    write_update_report(&out, &dir).expect("report");
    let s = t0.elapsed().as_secs_f64();
    let _ = std::fs::remove_dir_all(&dir);
    let iterations = out.runs.iter().map(|r| r.iterations).sum();
    (s, out.evaluations, iterations)
}

fn main() {
    let reps = 3;
    let mut times = Vec::new();
    let mut solves = 0;
    let mut iterations = 0;
    for _ in 0..reps {
        let (t, n, it) = end_to_end(false);
        times.push(t);
        solves = n;
        iterations = it;
    }
    println!(
        "shipped job, 3 starts, end to end: median {:.2} s (min {:.2}, max {:.2}) over {reps} runs; {solves} eigen solves, {iterations} iterations",
        median(times.clone()),
        times.iter().copied().fold(f64::INFINITY, f64::min),
        times.iter().copied().fold(0.0, f64::max),
    );
    let mut times = Vec::new();
    for _ in 0..reps {
        let (t, n, it) = end_to_end(true);
        times.push(t);
        solves = n;
        iterations = it;
    }
    println!(
        "shipped job, own start only, end to end: median {:.2} s; {solves} eigen solves, {iterations} iterations",
        median(times)
    );

    // One evaluation.
    let job = read_job(Path::new(JOB)).expect("job");
    let names: Vec<String> = job.parameters.iter().map(|p| p.name.clone()).collect();
    let start: Vec<f64> = job.parameters.iter().map(|p| p.start).collect();
    let t0 = Instant::now();
    let system = System::build(&job.model, &AssemblyOptions::default()).expect("system");
    let build = t0.elapsed().as_secs_f64();
    let equations = system.equation_count();
    let nnz = system.stats().nonzeros;
    for sturm in [true, false] {
        let system = System::build(&job.model, &AssemblyOptions::default()).expect("system");
        let t0 = Instant::now();
        let mut ev = ModelEvaluator::new(
            &job.model,
            system,
            &names,
            &job.sensors,
            &ModeOptions {
                sturm_check: sturm,
                ..job.modes.clone()
            },
        )
        .expect("evaluator");
        let plan = t0.elapsed().as_secs_f64();
        let mut times = Vec::new();
        let mut stats = None;
        for k in 0..7 {
            // Slightly different values each time, as in an update.
            let p: Vec<f64> = start.iter().map(|v| v * (1.0 + 0.01 * k as f64)).collect();
            let t0 = Instant::now();
            let s = ev.evaluate(&p).expect("evaluate");
            times.push(t0.elapsed().as_secs_f64() * 1e3);
            stats = Some(s.modes.stats);
        }
        println!(
            "one evaluation ({equations} equations, {nnz} nonzeros, {} modes, Sturm check {}): median {:.1} ms; plan {:.0} ms, assembly {:.0} ms; {:?}",
            job.modes.count,
            if sturm { "on" } else { "off" },
            median(times),
            plan * 1e3,
            build * 1e3,
            stats.expect("stats")
        );
        if sturm {
            let objective = UpdateObjective::new(
                ev,
                Parametrisation::new(job.parameters.clone()).expect("parameters"),
                job.targets.clone(),
                job.pairing.clone(),
            )
            .expect("objective");
            let u = objective
                .parametrisation()
                .to_unbounded(&start)
                .expect("inside bounds");
            objective.evaluate(&u).expect("evaluate");
            let mut times = Vec::new();
            for _ in 0..7 {
                let t0 = Instant::now();
                let j = objective.jacobian(&u).expect("jacobian");
                times.push(t0.elapsed().as_secs_f64() * 1e3);
                std::hint::black_box(j);
            }
            println!(
                "analytic Jacobian ({} residuals x {} parameters, MAC terms with modal eigenvector derivatives): median {:.1} ms",
                objective.residual_layout().len(),
                names.len(),
                median(times)
            );
        }
    }
}
