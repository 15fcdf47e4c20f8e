//! Update on a small Enterprise-like wheel (8 booms, coarse mesh, the generator's main-beam
//! and stiffness parameters): parameter recovery with every optimiser, bounds, mode swapping
//! during the update, identifiability, job-file errors. Fast enough for debug builds.

mod update_common;

use std::path::Path;

use enterprise_modal::update::{parse_job, run_job};
use update_common::*;

const TRUE: [f64; 3] = [2.0e7, 6.0e7, 0.85];

fn recover(method: &str, start: [f64; 3], tol: f64, max_iterations: u64) {
    let (_, truth) = small_modes(&TRUE, 12);
    let mut modes = bending_modes(&truth, 1, 2);
    modes.extend(bending_modes(&truth, 2, 2));
    assert_eq!(modes.len(), 4, "{:?}", truth.labels);
    let targets = targets_toml(&truth, &modes, true);
    let text = small_job(
        &targets,
        &start,
        &format!(
            "[weights]\nmac = 0.01\n\n[optimiser]\nmethod = \"{method}\"\nmax_iterations = {max_iterations}\ncost_tolerance = 1e-14\n\n[pairing]\nmodes = 12\nshift_hz = 0.3\n"
        ),
    );
    let job = parse_job(&text, Path::new("small.toml")).unwrap();
    let out = run_job(&job, Box::new(|_| {})).unwrap();
    for (k, p) in out.parameters.iter().enumerate() {
        let rel = (p.final_value - TRUE[k]).abs() / TRUE[k];
        assert!(
            rel < tol,
            "{method}: {} recovered {} (true {}), relative error {rel:.2e}",
            p.name,
            p.final_value,
            TRUE[k]
        );
        assert!(p.final_value >= p.min && p.final_value <= p.max);
        assert!(p.determined, "{} undetermined", p.name);
    }
    for t in &out.targets {
        let e = t.after.relative_error.unwrap();
        assert!(e.abs() < 1e-6, "{method}: {} error {e:.2e}", t.label);
        assert!(
            t.after.mac.unwrap() > 1.0 - 1e-8,
            "{method}: MAC {:?}",
            t.after.mac
        );
    }
    assert!(out.identifiability_final.is_identifiable());
    assert!(out.identifiability_final.condition_number.is_finite());
    // The history starts at the start values and its best cost never increases.
    let h = &out.runs[0].history;
    for (a, b) in h[0].parameters.iter().zip(start) {
        assert!((a / b - 1.0).abs() < 1e-12, "{a} vs {b}");
    }
    assert!(h.windows(2).all(|w| w[1].best_cost <= w[0].best_cost));
}

#[test]
fn levenberg_marquardt_recovers_the_parameters() {
    recover("levenberg-marquardt", [5.0e6, 2.0e8, 1.2], 1e-6, 60);
}

#[test]
fn lbfgs_recovers_the_parameters() {
    recover("lbfgs", [1.2e7, 9.0e7, 0.95], 1e-4, 200);
}

#[test]
fn nelder_mead_recovers_the_parameters() {
    recover("nelder-mead", [1.5e7, 8.0e7, 0.9], 1e-3, 400);
}

#[test]
fn modes_that_swap_order_during_the_update_stay_paired() {
    // At the start the torsion spring is the stiffer one, so the rocking mode about x is the
    // upper mode of the n = 1 pair; in the truth it is the lower one. The two modes must swap
    // order (passing through a degenerate pair) on the way. Pairing by frequency order would
    // converge to the mirror solution (torsion and bending exchanged); pairing by MAC must
    // recover the true values.
    let (_, truth) = small_modes(&TRUE, 12);
    let n1 = bending_modes(&truth, 1, 2);
    let start = [9.0e7, 1.5e7, TRUE[2]];
    let (_, at_start) = small_modes(&start, 12);
    let s1 = bending_modes(&at_start, 1, 2);
    // Lower true mode (rocking about x) has the shape of the *upper* start mode.
    let mac = |a: &[f64], b: &[f64]| {
        let ab: f64 = a.iter().zip(b).map(|(x, y)| x * y).sum();
        let aa: f64 = a.iter().map(|x| x * x).sum();
        let bb: f64 = b.iter().map(|x| x * x).sum();
        ab * ab / (aa * bb)
    };
    assert!(mac(&truth.sensor_shapes[n1[0]], &at_start.sensor_shapes[s1[1]]) > 0.99);
    assert!(mac(&truth.sensor_shapes[n1[0]], &at_start.sensor_shapes[s1[0]]) < 0.1);
    let targets = targets_toml(&truth, &n1, true);
    let text = small_job(
        &targets,
        &start,
        "[weights]\nmac = 0.1\n\n[optimiser]\nmax_iterations = 80\ncost_tolerance = 1e-14\n\n[pairing]\nmodes = 12\nshift_hz = 0.3\n",
    )
    .replace(
        "[[parameters]]\nname = \"boom_stiffness_scale\"\nstart = 0.85\nmin = 0.3\nmax = 3.0\nscaling = \"log\"\n",
        "",
    )
    .replace("[model]\n", "[model]\nset = { boom_stiffness_scale = 0.85 }\n");
    let job = parse_job(&text, Path::new("swap.toml")).unwrap();
    assert_eq!(
        job.parameters.len(),
        2,
        "only the main-beam springs are tuned"
    );
    let out = run_job(&job, Box::new(|_| {})).unwrap();
    // Before: target 1 (lower) pairs with the upper start mode, by shape.
    assert_eq!(out.targets[0].before.mode, Some(s1[1]));
    assert_eq!(out.targets[1].before.mode, Some(s1[0]));
    for t in &out.targets {
        assert!(
            t.after.relative_error.unwrap().abs() < 1e-6,
            "{} {:?}",
            t.label,
            t.after
        );
        assert!(t.after.mac.unwrap() > 0.999999, "{:?}", t.after);
    }
    for (k, p) in out.parameters.iter().enumerate() {
        assert!((p.final_value / TRUE[k] - 1.0).abs() < 1e-5, "{p:?}");
    }
}

#[test]
fn bounds_hold_when_the_target_lies_beyond_them() {
    // The true torsion stiffness 2e7 lies below the lower bound 5e7: the update must stop at
    // (not beyond) the bound and say so.
    let (_, truth) = small_modes(&TRUE, 12);
    let n1 = bending_modes(&truth, 1, 2);
    let targets = targets_toml(&truth, &n1, true);
    let text = small_job(
        &targets,
        &[1.0e8, TRUE[1], TRUE[2]],
        "[pairing]\nmodes = 12\nshift_hz = 0.3\n",
    )
    .replace(
        "start = 100000000.0\nmin = 100000.0",
        "start = 100000000.0\nmin = 50000000.0",
    );
    let job = parse_job(&text, Path::new("bounds.toml")).unwrap();
    assert_eq!(job.parameters[0].min, 5.0e7);
    let out = run_job(&job, Box::new(|_| {})).unwrap();
    let p = &out.parameters[0];
    assert!(p.final_value >= 5.0e7, "{}", p.final_value);
    assert!(p.final_value < 5.0e7 * 1.02, "{}", p.final_value);
    assert!(p.at_bound);
    assert!(
        out.warnings.iter().any(|w| w.contains("ended at a bound")),
        "{:?}",
        out.warnings
    );
    for run in &out.runs {
        for h in &run.history {
            assert!(h.parameters[0] >= 5.0e7 && h.parameters[0] <= 1e10);
        }
    }
}

#[test]
fn an_insensitive_parameter_is_named() {
    // Targets: the n = 2 pair only. The main-beam springs do not act on saddle modes, so the
    // targets cannot determine them; the report must say so instead of letting them drift.
    let (_, truth) = small_modes(&TRUE, 12);
    let n2 = bending_modes(&truth, 2, 2);
    let targets = targets_toml(&truth, &n2, true);
    let text = small_job(
        &targets,
        &[3.0e7, 5.0e7, 1.0],
        "[pairing]\nmodes = 12\nshift_hz = 0.3\n",
    );
    let job = parse_job(&text, Path::new("insensitive.toml")).unwrap();
    let out = run_job(&job, Box::new(|_| {})).unwrap();
    let id = &out.identifiability_final;
    assert!(
        id.insensitive
            .contains(&"main_beam_torsion_n_m_per_rad".to_string()),
        "{id:?}"
    );
    assert!(
        id.insensitive
            .contains(&"main_beam_bending_n_m_per_rad".to_string()),
        "{id:?}"
    );
    assert!(!id.insensitive.contains(&"boom_stiffness_scale".to_string()));
    // They did not drift from their start values.
    assert!((out.parameters[0].final_value / 3.0e7 - 1.0).abs() < 1e-12);
    assert!((out.parameters[1].final_value / 5.0e7 - 1.0).abs() < 1e-12);
    assert!((out.parameters[2].final_value / TRUE[2] - 1.0).abs() < 1e-5);
    assert!(
        out.warnings
            .iter()
            .any(|w| w.contains("main_beam_torsion_n_m_per_rad") && w.contains("not determined"))
    );
    // The pair is degenerate in the model; no tuned parameter can split it.
    let d = &out.degenerate_pairings;
    assert_eq!(d.len(), 1, "{d:?}");
    assert!(!d[0].splittable);
    assert!(d[0].mean_sensitivity[2].abs() > 0.1);
}

#[test]
fn job_file_errors_name_the_key_and_line() {
    let (_, truth) = small_modes(&TRUE, 8);
    let targets = targets_toml(&truth, &bending_modes(&truth, 1, 2), false);
    let good = small_job(&targets, &[2e7, 6e7, 0.85], "");
    assert!(parse_job(&good, Path::new("j.toml")).is_ok());
    let cases: Vec<(String, &str)> = vec![
        (
            good.replace(
                "name = \"main_beam_bending_n_m_per_rad\"",
                "name = \"main_beam_bendin\"",
            ),
            "parameters[1].name",
        ),
        (
            good.replace("start = 0.85", "start = 5.0"),
            "parameters[2].start",
        ),
        (good.replace("update-job/v1", "update-job/v9"), "format"),
        (
            good.replace(
                "boom_angle_deg = 90.0",
                "boom_angle_deg = 91.0\ndirection = \"sideways\"",
            ),
            "sensors[2].direction",
        ),
        (
            good.replace("[model]\n", "[model]\nfile = \"x.toml\"\n"),
            "model",
        ),
        (
            good.replace("mesh = 1 }", "mesh = 1, colour = 3 }"),
            "colour",
        ),
        (good + "\n[optimiser]\nmethod = \"simplex\"\n", "simplex"),
        (
            small_job(&targets, &[2e7, 6e7, 0.85], "[pairing]\nmin_mac = 3.0\n"),
            "pairing.min_mac",
        ),
        (
            small_job(
                &targets,
                &[2e7, 6e7, 0.85],
                "[[starts]]\nboom_stiffness_scale = 9.0\n",
            ),
            "starts[0].boom_stiffness_scale",
        ),
        (
            small_job(
                &targets,
                &[2e7, 6e7, 0.85],
                "[[starts]]\ngondola_mass_kg = 9.0\n",
            ),
            "starts[0].gondola_mass_kg",
        ),
        (
            small_job(
                &targets.replace("frequency_hz = ", "frequency_hz = -"),
                &[2e7, 6e7, 0.85],
                "",
            ),
            "targets.modes[0].frequency_hz",
        ),
    ];
    for (text, key) in cases {
        let e = parse_job(&text, Path::new("j.toml"))
            .unwrap_err()
            .to_string();
        assert!(e.contains(key), "expected `{key}` in: {e}");
        assert!(e.contains("j.toml"), "{e}");
        assert!(e.contains("line "), "{e}");
    }
}
