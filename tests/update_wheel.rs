//! Heavy update tests on the full Enterprise wheel (16,442 equations). Run in release:
//! `cargo test --release --test update_wheel -- --ignored`.
//!
//! - the shipped job `models/update-main-beam.toml` from each of its three starting points;
//! - parameter recovery on the wheel (targets made from known parameters, with shapes at the
//!   paper's four sensors);
//! - eigenvalue sensitivities of the wheel's paired modes against central differences.

mod update_common;

use std::path::Path;

use enterprise_modal::fe::enterprise::{EnterpriseConfig, generate};
use enterprise_modal::fe::{AssemblyOptions, System};
use enterprise_modal::update::evaluate::{ModeOptions, ModelEvaluator};
use enterprise_modal::update::sensitivity::{frequency_derivative, mode_sensitivities};
use enterprise_modal::update::sensors::{SensorSpec, resolve_sensors};
use enterprise_modal::update::{parse_job, read_job, run_job};
use update_common::tuned;

const JOB: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/models/update-main-beam.toml");

#[test]
#[ignore = "heavy: run with --release -- --ignored"]
fn shipped_job_converges_from_every_start() {
    let job = read_job(Path::new(JOB)).unwrap();
    assert_eq!(
        job.starts.len(),
        2,
        "the shipped job has three starting points"
    );
    let out = run_job(&job, Box::new(|_| {})).unwrap();
    assert_eq!(out.runs.len(), 3);
    let best = &out.runs[out.best_run].final_values;
    for (i, run) in out.runs.iter().enumerate() {
        assert!(run.converged, "run {i}: {}", run.reason);
        // Same solution from every start (not the mirror one with the springs exchanged).
        for (a, b) in run.final_values.iter().zip(best) {
            assert!(
                (a / b - 1.0).abs() < 1e-4,
                "run {i}: {:?} vs {best:?}",
                run.final_values
            );
        }
        // The n = 1 pair within 1 % (it is matched exactly).
        for (t, f) in [(0, 1.6), (1, 2.2)] {
            let got = run.final_frequencies_hz[t].unwrap();
            assert!((got / f - 1.0).abs() < 1e-3, "run {i} target {t}: {got} Hz");
        }
    }
    // The softer rocking (1.6 Hz) is about the arm's axis x, as the expected shapes say (not
    // the mirror solution); the rest under boom 0 stiffens only the rocking about y.
    assert!(
        out.targets[0].after.mac.unwrap() > 0.99,
        "{:?}",
        out.targets[0]
    );
    assert!(
        out.targets[1].after.mac.unwrap() > 0.9,
        "{:?}",
        out.targets[1]
    );
    // The saddle pair: the arm rest splits it; both within 3 % of 4.0 / 4.35 Hz.
    let f3 = out.targets[2].after.frequency_hz.unwrap();
    let f4 = out.targets[3].after.frequency_hz.unwrap();
    for (f, t) in [(f3, 4.0), (f4, 4.35)] {
        assert!((f / t - 1.0).abs() < 0.03, "{f3} {f4}");
    }
    assert!(f4 / f3 - 1.0 > 0.03, "{f3} {f4}");
    assert_ne!(out.targets[2].after.mode, out.targets[3].after.mode);
    assert!(
        out.degenerate_pairings.is_empty(),
        "{:?}",
        out.degenerate_pairings
    );
    assert!(out.warnings.is_empty(), "{:?}", out.warnings);
    assert!(out.identifiability_final.is_identifiable());
    for (i, run) in out.runs.iter().enumerate() {
        println!(
            "run {i}: start {:?} -> {:?}, J {:.4e}, {} iterations, {} solves, {:.2} s, f {:?}",
            run.start,
            run.final_values,
            run.final_cost,
            run.iterations,
            run.evaluations,
            run.wall_time_s,
            run.final_frequencies_hz
        );
    }
    println!(
        "singular values {:?}, condition {:.3}",
        out.identifiability_final.singular_values, out.identifiability_final.condition_number
    );
    println!("total {:.2} s, {} solves", out.wall_time_s, out.evaluations);
}

/// The evidence for the rest: the same job on the hub-only support (the generator's default,
/// cyclically symmetric) keeps the saddle pair degenerate. No tuned parameter splits it (split
/// sensitivity zero) and the report says the split is not reachable.
#[test]
#[ignore = "heavy: run with --release -- --ignored"]
fn hub_only_support_cannot_split_the_saddle_pair() {
    let text = std::fs::read_to_string(JOB).unwrap();
    let line = text
        .lines()
        .find(|l| l.starts_with("generator = "))
        .unwrap();
    let text = text.replace(line, "generator = {}");
    let mut job = parse_job(&text, Path::new(JOB)).unwrap();
    job.starts.clear();
    // Start near the hub-only optimum (found from three starts before the rest existed).
    for (p, v) in job.parameters.iter_mut().zip([1.72e7, 3.86e7, 0.83]) {
        p.start = v;
    }
    let out = run_job(&job, Box::new(|_| {})).unwrap();
    assert!(out.runs[0].converged, "{}", out.runs[0].reason);
    for (t, f) in [(0, 1.6), (1, 2.2)] {
        let got = out.targets[t].after.frequency_hz.unwrap();
        assert!((got / f - 1.0).abs() < 1e-3, "target {t}: {got} Hz");
    }
    let f3 = out.targets[2].after.frequency_hz.unwrap();
    let f4 = out.targets[3].after.frequency_hz.unwrap();
    assert!((f3 / f4 - 1.0).abs() < 1e-6, "{f3} {f4}");
    assert!(f3 > 4.0 && f3 < 4.35, "{f3}");
    // Best possible without a split: both errors about 4 %, outside the 3 %.
    assert!((f3 / 4.0 - 1.0).abs() > 0.03 && (f4 / 4.35 - 1.0).abs() > 0.03);
    let d = &out.degenerate_pairings;
    assert_eq!(d.len(), 1, "{d:?}");
    assert_eq!(d[0].targets, vec![2, 3]);
    assert!(!d[0].splittable);
    assert!(
        d[0].split_sensitivity.iter().all(|s| s.abs() < 1e-6),
        "{:?}",
        d[0].split_sensitivity
    );
    assert!(
        out.warnings.iter().any(|w| w.contains("not reachable")),
        "{:?}",
        out.warnings
    );
    println!(
        "hub only: {:?} -> f {:?}, split sensitivity {:?}, {:.2} s",
        out.runs[0].final_values,
        out.runs[0].final_frequencies_hz,
        d[0].split_sensitivity,
        out.wall_time_s
    );
}

fn sensor_specs() -> Vec<SensorSpec> {
    update_common::normal_sensors(&[0.0, 90.0, 180.0, 270.0])
}

fn wheel_evaluator(p: &[f64], count: usize) -> ModelEvaluator {
    let mut model = generate(&EnterpriseConfig::default()).unwrap();
    for (n, v) in tuned().iter().zip(p) {
        model.set_parameter(n, *v).unwrap();
    }
    let sensors = resolve_sensors(&model, &sensor_specs()).unwrap();
    let system = System::build(&model, &AssemblyOptions::default()).unwrap();
    ModelEvaluator::new(
        &model,
        system,
        &tuned(),
        &sensors,
        &ModeOptions {
            count,
            shift_hz: 0.0,
            sturm_check: true,
        },
    )
    .unwrap()
}

#[test]
#[ignore = "heavy: run with --release -- --ignored"]
fn wheel_parameters_are_recovered() {
    let truth = [2.2e7, 4.1e7, 0.87];
    let s = wheel_evaluator(&truth, 10).evaluate(&truth).unwrap();
    // Targets: the n = 1 pair and the n = 2 pair, frequencies and shapes at the 4 sensors.
    let mut text = String::from(
        "format = \"enterprise-modal/update-job/v1\"\nname = \"wheel-recovery\"\n[model]\ngenerator = {}\n",
    );
    for (i, a) in [0.0, 90.0, 180.0, 270.0].iter().enumerate() {
        text.push_str(&format!(
            "[[sensors]]\nchannel = \"s{}\"\nboom_angle_deg = {a:?}\n",
            i + 1
        ));
    }
    text.push_str("[targets]\n");
    let picks: Vec<usize> = (0..s.frequencies_hz.len())
        .filter(|&j| s.labels[j] == "bending n=1" || s.labels[j] == "bending n=2")
        .take(4)
        .collect();
    assert_eq!(picks.len(), 4, "{:?}", s.labels);
    for &j in &picks {
        let shape: Vec<String> = s.sensor_shapes[j]
            .iter()
            .enumerate()
            .map(|(i, v)| format!("s{} = {v:?}", i + 1))
            .collect();
        text.push_str(&format!(
            "[[targets.modes]]\nfrequency_hz = {:?}\nnodal_diameter = {}\nshape = {{ {} }}\n",
            s.frequencies_hz[j],
            s.nodal_diameters[j].unwrap(),
            shape.join(", ")
        ));
    }
    for (n, (start, (lo, hi))) in
        tuned().iter().zip(
            [3.0e7, 6.0e7, 1.0]
                .iter()
                .zip([(1e6, 1e10), (1e6, 1e10), (0.5, 1.5)]),
        )
    {
        text.push_str(&format!(
            "[[parameters]]\nname = \"{n}\"\nstart = {start:?}\nmin = {lo:?}\nmax = {hi:?}\n"
        ));
    }
    text.push_str("[pairing]\nmodes = 10\nmax_frequency_error = 2.0\n[optimiser]\ncost_tolerance = 1e-14\n[[starts]]\nmain_beam_torsion_n_m_per_rad = 1.0e9\nmain_beam_bending_n_m_per_rad = 3.0e9\nboom_stiffness_scale = 1.3\n");
    let job = parse_job(&text, Path::new("wheel-recovery.toml")).unwrap();
    let out = run_job(&job, Box::new(|_| {})).unwrap();
    for run in &out.runs {
        for (k, v) in run.final_values.iter().enumerate() {
            assert!(
                (v / truth[k] - 1.0).abs() < 1e-5,
                "start {:?}: {} = {v}, true {}",
                run.start,
                tuned()[k],
                truth[k]
            );
        }
        println!(
            "start {:?}: {} iterations, {} solves, {:.2} s, J {:.3e}",
            run.start, run.iterations, run.evaluations, run.wall_time_s, run.final_cost
        );
    }
    for t in &out.targets {
        assert!(t.after.relative_error.unwrap().abs() < 1e-6, "{t:?}");
        assert!(t.after.mac.unwrap() > 1.0 - 1e-8, "{t:?}");
    }
}

#[test]
#[ignore = "heavy: run with --release -- --ignored"]
fn wheel_eigenvalue_sensitivities_match_finite_differences() {
    let p0 = [2.2e7, 4.1e7, 0.87];
    let mut ev = wheel_evaluator(&p0, 10);
    let s = ev.evaluate(&p0).unwrap();
    // The split n = 1 pair and one mode of the torsion; the n = 2 pair is degenerate (its
    // individual derivatives are not defined), see the cluster sensitivities instead.
    let modes: Vec<usize> = (0..s.frequencies_hz.len())
        .filter(|&j| s.labels[j] == "bending n=1" || s.labels[j] == "torsion")
        .collect();
    assert_eq!(modes.len(), 3, "{:?}", s.labels);
    for &j in &modes {
        let sens = mode_sensitivities(
            s.modes.vectors.as_ref(),
            &s.modes.eigenvalues,
            &s.sensor_shapes,
            j,
            &[j],
            ev.derivatives(),
            false,
        );
        for k in 0..3 {
            let h = 1e-5 * p0[k];
            let mut pp = p0;
            let mut pm = p0;
            pp[k] += h;
            pm[k] -= h;
            let fp = ev.evaluate(&pp).unwrap().frequencies_hz[j];
            let fm = ev.evaluate(&pm).unwrap().frequencies_hz[j];
            let fd = (fp - fm) / (2.0 * h);
            let an = frequency_derivative(sens[k].eigenvalue, s.frequencies_hz[j]);
            println!(
                "mode {j} ({}) param {k}: analytic {an:.6e} fd {fd:.6e}",
                s.labels[j]
            );
            // Relative 1e-5, or 1e-6 of f per unit relative change of the parameter for a
            // derivative that is (exactly) zero.
            let tol = 1e-5 * an.abs() + 1e-6 * s.frequencies_hz[j] / p0[k];
            assert!(
                (fd - an).abs() <= tol,
                "mode {j} param {k}: analytic {an} fd {fd}"
            );
        }
    }
}
