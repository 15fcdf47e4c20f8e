//! The frame in the ride (`simulate --frame`): the quasi-static deflection of the rigid-frame
//! models and the flexible model's deflection at the start of the ride against an independent
//! full FE static solve, linearity, cyclic symmetry, and the CLI.
//!
//! The reduced models here come from the coarse wheel (`mesh: 1`) to keep debug runs short;
//! the default wheel is in the `#[ignore]` test at the end.

use std::path::Path;
use std::process::Command;

use enterprise_modal::eigen::static_solve;
use enterprise_modal::fe::enterprise::{EnterpriseConfig, generate};
use enterprise_modal::fe::{AssemblyOptions, Model, Support as FeSupport, System};
use enterprise_modal::reduce::{Frame, FrameOptions, Method, ReducedModel};
use enterprise_modal::report::reduce::write_reduced_model;
use enterprise_modal::sim::frame_deflection::{FrameDeflection, FrameSeries, QuasiStaticFrame};
use enterprise_modal::sim::frame_interface::FrameLoads;
use enterprise_modal::sim::gondola::GondolaBody;
use enterprise_modal::sim::sequence::{AxisSpec, SequenceSpec};
use enterprise_modal::sim::supported_frame::SupportedFrame;
use enterprise_modal::sim::{
    EquationForm, FrameRequest, IntegratorChoice, ModelKind, PointMassGondolas, RideOutcome,
    RideParameters, RideRequest, RideSequence, simulate_ride,
};

fn coarse_model() -> Model {
    generate(&EnterpriseConfig {
        mesh: 1,
        ..EnterpriseConfig::default()
    })
    .unwrap()
}

fn reduced(model: &Model, method: Method) -> ReducedModel {
    let frame = Frame::prepare(model, &FrameOptions::default()).unwrap();
    let reduction = frame.reduce(method).unwrap();
    ReducedModel::new(&frame, &reduction, None, None).unwrap()
}

/// Arm horizontal (psi = 0), spin at the constant rate `omega` from phi = 0.
fn constant_spin(duration_s: f64, omega: f64) -> RideSequence {
    let axis = |rate: f64| AxisSpec {
        initial_angle_rad: 0.0,
        initial_rate_rad_s: rate,
        steps: Some(vec![]),
        table: None,
    };
    let spec = SequenceSpec {
        name: "constant-spin".into(),
        description: "arm horizontal, constant spin (test)".into(),
        duration_s,
        spin: axis(omega),
        lift: axis(0.0),
    };
    RideSequence::from_spec(spec, "test").unwrap()
}

fn ride(
    red: &ReducedModel,
    models: Vec<ModelKind>,
    sequence: RideSequence,
    params: &RideParameters,
    rate_hz: f64,
) -> RideOutcome {
    simulate_ride(&RideRequest {
        sequence,
        params: params.clone(),
        gondola: GondolaBody::default(),
        models,
        equation: EquationForm::ClosedForm,
        integrator: IntegratorChoice::Adaptive { tolerance: 1e-10 },
        output_rate_hz: rate_hz,
        frame: Some(FrameRequest {
            reduced: red.clone(),
            file: "coarse.json".into(),
            supports: vec!["bearing".into()],
            cutoff_hz: 15.0,
            damping_ratio: 0.1,
        }),
    })
    .unwrap()
}

/// Static gravity deflection (m) of the interface nodes of `model` (gondola masses on, hub
/// fixed at the two remote points), by a full FE static solve: the load is the free frame's
/// gravity load `M r g` (with the gondola point masses) restricted to the hub-fixed
/// equations, i.e. the consistent load including the mass coupling to the held hub.
fn full_static_deflection(model: &Model) -> Vec<[f64; 3]> {
    let free = System::build(model, &AssemblyOptions::excluding(&["bearing"])).unwrap();
    let mut held = model.clone();
    for &node in &model.node_set("remote_points").unwrap().nodes {
        held.supports.push(FeSupport {
            node,
            dofs: vec!["all".into()],
            group: None,
        });
    }
    let system = System::build(&held, &AssemblyOptions::excluding(&["bearing"])).unwrap();
    let free_load = free.gravity_load(model.gravity_m_s2);
    let load: Vec<f64> = (0..system.equation_count())
        .map(|eq| {
            let (node, c) = system.dofs().dof_of_equation(eq);
            free_load[free.dofs().equation(node, c).unwrap()]
        })
        .collect();
    let u = system.expand(&static_solve(system.stiffness(), &load).unwrap());
    model
        .node_set("interface")
        .unwrap()
        .nodes
        .iter()
        .map(|&id| {
            let d = u[system.node_index(id).unwrap()];
            [d[0], d[1], d[2]]
        })
        .collect()
}

fn max_abs(series: &FrameSeries) -> f64 {
    series
        .displacement_m
        .iter()
        .flatten()
        .flatten()
        .fold(0.0f64, |a, v| a.max(v.abs()))
}

fn largest_difference(series: &FrameSeries, i: usize, reference: &[[f64; 3]]) -> f64 {
    series.displacement_m[i]
        .iter()
        .zip(reference)
        .flat_map(|(u, r)| (0..3).map(move |c| (u[c] - r[c]).abs()))
        .fold(0.0, f64::max)
}

#[test]
fn at_rest_every_model_starts_from_the_full_models_static_deflection() {
    let model = coarse_model();
    let reference = full_static_deflection(&model);
    let params = RideParameters::default();
    assert_eq!(params.m_kg, EnterpriseConfig::default().gondola_mass_kg);
    let mean_full = -reference.iter().map(|r| r[2]).sum::<f64>() / 20.0;
    assert!(mean_full > 5e-3, "implausible reference {mean_full}");
    for method in [Method::Guyan, Method::CraigBampton { modes: 4 }] {
        let red = reduced(&model, method);
        let all = vec![ModelKind::Flexible, ModelKind::Rigid, ModelKind::Analytical];
        let out = ride(&red, all, constant_spin(2.0, 0.0), &params, 2.0);
        let info = out.frame.as_ref().unwrap();
        // Interface points are sorted by angle: point p is tip p = interface_{p+1}.
        for (p, label) in info.points.iter().enumerate() {
            assert_eq!(label, &format!("interface_{:02}", p + 1));
        }
        for run in &out.runs {
            let series = run.samples.frame.as_ref().unwrap();
            // At rest the gondolas hang still: every sample is the static deflection (the
            // flexible frame starts in its static equilibrium and stays there).
            let worst = (0..series.time_s.len())
                .map(|i| largest_difference(series, i, &reference))
                .fold(0.0, f64::max);
            let mean = -series.displacement_m[0].iter().map(|u| u[2]).sum::<f64>() / 20.0;
            println!(
                "{method:?} {:?}: mean deflection along gravity {:.6} mm, full FE {:.6} mm, \
                 largest difference {worst:.2e} m",
                run.kind,
                mean * 1e3,
                mean_full * 1e3
            );
            // The flexible model's tips carry the gondolas where the sagged frame puts them,
            // which changes the hinge forces by second-order amounts.
            let tolerance = if run.kind == ModelKind::Flexible {
                1e-7
            } else {
                1e-12
            };
            assert!(
                worst < tolerance * mean_full.max(1.0),
                "{:?}: {worst:e}",
                run.kind
            );
        }
    }
}

#[test]
fn hinge_part_doubles_with_the_gondola_mass_and_loads_superpose() {
    let model = coarse_model();
    let red = reduced(&model, Method::Guyan);
    let p1 = RideParameters::default();
    let frame = FrameDeflection::new(
        &SupportedFrame::new(&red, &red.supports, &p1, "coarse").unwrap(),
        "Guyan",
    );
    let seq = RideSequence::builtin("consistent").unwrap();
    let p2 = RideParameters {
        m_kg: 2.0 * p1.m_kg,
        ..p1.clone()
    };
    let wrap = |p: &RideParameters| {
        QuasiStaticFrame::new(
            PointMassGondolas::new(p, EquationForm::ClosedForm).unwrap(),
            frame.clone(),
            p,
        )
    };
    let (m1, m2) = (wrap(&p1), wrap(&p2));
    let state: Vec<f64> = (0..40)
        .map(|i| if i % 2 == 0 { 1.2 } else { 0.3 })
        .collect();
    let mut checked = 0;
    for t in [30.0, 61.0, 80.0, 100.0, 140.0] {
        let d = seq.drive(t);
        let (l1, l2) = (m1.loads(&d, &state), m2.loads(&d, &state));
        let no_gondolas = FrameLoads {
            tip_forces_n: vec![Default::default(); 20],
            ..l1.clone()
        };
        let u0 = frame.deflection(&no_gondolas);
        let u1 = frame.deflection(&l1);
        let u2 = frame.deflection(&l2);
        let scale = u1.iter().flatten().fold(0.0f64, |a, v| a.max(v.abs()));
        for p in 0..20 {
            for c in 0..3 {
                let (h1, h2) = (u1[p][c] - u0[p][c], u2[p][c] - u0[p][c]);
                assert!((h2 - 2.0 * h1).abs() < 1e-9 * scale, "t {t} p {p}");
            }
        }
        // Superposition: the hinge-only and the frame-only deflections add up.
        let hinge_only = FrameLoads {
            origin_acceleration_minus_g_m_s2: Default::default(),
            angular_velocity_rad_s: Default::default(),
            angular_acceleration_rad_s2: Default::default(),
            ..l1.clone()
        };
        let uh = frame.deflection(&hinge_only);
        for p in 0..20 {
            for c in 0..3 {
                assert!((uh[p][c] + u0[p][c] - u1[p][c]).abs() < 1e-12 * scale.max(1e-3));
            }
        }
        // The gondolas make most of the load (3880 kg of gondolas against a 3899 kg frame
        // mostly near the hub): the hinge part is not negligible.
        let hinge = uh.iter().flatten().fold(0.0f64, |a, v| a.max(v.abs()));
        assert!(hinge > 0.3 * scale, "{hinge} {scale}");
        checked += 1;
    }
    assert_eq!(checked, 5);
}

#[test]
fn constant_spin_gives_a_steady_cyclically_symmetric_deflection() {
    let model = coarse_model();
    let red = reduced(&model, Method::Guyan);
    let params = RideParameters::default();
    let spin = |omega: f64, t: f64| {
        ride(
            &red,
            vec![ModelKind::Rigid],
            constant_spin(t, omega),
            &params,
            4.0,
        )
    };
    let out = spin(params.omega_rad_s, 8.0);
    let series = out.runs[0].samples.frame.as_ref().unwrap();
    let scale = max_abs(series);
    let first = &series.displacement_m[0];
    let (mut in_time, mut around) = (0.0f64, 0.0f64);
    for u in &series.displacement_m {
        for p in 0..20 {
            in_time = in_time.max(
                (0..3)
                    .map(|c| (u[p][c] - first[p][c]).abs())
                    .fold(0.0, f64::max),
            );
            let (axial, mag) = (series.axial_m(0, p), series.magnitude_m(0, p));
            around = around
                .max((axial - series.axial_m(0, 0)).abs())
                .max((mag - series.magnitude_m(0, 0)).abs());
        }
    }
    println!(
        "constant spin {} rad/s: uz {:.6} mm, |u| {:.6} mm at every point; change in time \
         {in_time:.1e} m, spread around the wheel {around:.1e} m",
        params.omega_rad_s,
        series.axial_m(0, 0) * 1e3,
        series.magnitude_m(0, 0) * 1e3
    );
    assert!(scale > 1e-3);
    assert!(in_time < 1e-8 * scale, "{in_time:e}");
    assert!(around < 1e-9 * scale, "{around:e}");
    // Spinning swings the gondolas out: the frame deflects differently from at rest.
    let rest = spin(0.0, 1.0);
    let rest = rest.runs[0].samples.frame.as_ref().unwrap();
    assert!((rest.magnitude_m(0, 0) - series.magnitude_m(0, 0)).abs() > 1e-4);
}

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_enterprise-modal"))
}

fn read_json(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

#[test]
fn cli_simulate_with_frame_writes_deflections_and_refuses_bad_files() {
    let dir = tempfile::tempdir().unwrap();
    let red = dir.path().join("reduced");
    write_reduced_model(&red, &reduced(&coarse_model(), Method::Guyan)).unwrap();
    let out = dir.path().join("ride");
    let o = bin()
        .args([
            "--quiet",
            "simulate",
            "--model",
            "rigid",
            "--sequence",
            "consistent",
            "--frame",
        ])
        .arg(red.join("reduced.json"))
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let csv = std::fs::read_to_string(out.join("frame.csv")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(header.len(), 41);
    assert_eq!(
        header[..3],
        ["t_s", "uz_interface_01_mm", "u_interface_01_mm"]
    );
    assert_eq!(lines.count(), 3601);
    for f in [
        "frame-deflection.svg",
        "fig16-frame-deflection.svg",
        "frame-spectrum.svg",
    ] {
        assert!(out.join(f).exists(), "{f}");
    }
    let j = read_json(&out.join("ride.json"));
    assert_eq!(j["model"], "rigid");
    let f = &j["frame"];
    assert_eq!(f["hangs_from"][1][0], "interface_20");
    assert_eq!(f["hangs_from"][1][1], "interface_01");
    assert_eq!(f["reduction"], "Guyan");
    let m = &j["models"][0]["frame"];
    let max = m["extremes"]["max_deflection"]["value_mm"]
        .as_f64()
        .unwrap();
    assert!(max > 1.0 && max < 100.0, "{max}");
    assert!(
        (m["static_mean_axial_mm"].as_f64().unwrap() + 11.0).abs() < 2.0,
        "{m}"
    );
    // Without --frame there is no frame object and no frame files.
    let plain = dir.path().join("plain");
    let o = bin()
        .args(["--quiet", "simulate", "--out"])
        .arg(&plain)
        .output()
        .unwrap();
    assert!(o.status.success());
    assert!(read_json(&plain.join("ride.json")).get("frame").is_none());
    assert!(!plain.join("frame.csv").exists());

    // Missing file, broken sidecar, missing matrix: exit 2 naming the file.
    let missing = dir.path().join("nowhere/reduced.json");
    let broken = dir.path().join("broken.json");
    std::fs::write(&broken, "{\"format\": 3").unwrap();
    std::fs::remove_file(red.join("mass.mtx")).unwrap();
    for (file, name) in [
        (missing.clone(), "reduced.json"),
        (broken.clone(), "broken.json"),
        (red.join("reduced.json"), "mass.mtx"),
    ] {
        let o = bin()
            .args(["simulate", "--frame"])
            .arg(&file)
            .arg("--out")
            .arg(dir.path().join("bad"))
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{err}");
        assert!(err.contains(name), "{err}");
    }
}

#[test]
#[ignore = "heavy: run with --release -- --ignored"]
fn default_wheel_starts_from_the_full_static_deflection() {
    let model = generate(&EnterpriseConfig::default()).unwrap();
    let reference = full_static_deflection(&model);
    let params = RideParameters::default();
    let red = reduced(&model, Method::CraigBampton { modes: 20 });
    let out = ride(
        &red,
        vec![ModelKind::Flexible, ModelKind::Analytical],
        constant_spin(1.0, 0.0),
        &params,
        1.0,
    );
    let mean_full = -reference.iter().map(|r| r[2]).sum::<f64>() / 20.0;
    for run in &out.runs {
        let series = run.samples.frame.as_ref().unwrap();
        let mean_ride = -series.displacement_m[0].iter().map(|u| u[2]).sum::<f64>() / 20.0;
        println!(
            "default wheel, {:?}: mean deflection along gravity at t = 0 {:.4} mm, full {:.4} mm",
            run.kind,
            mean_ride * 1e3,
            mean_full * 1e3
        );
        assert!((mean_ride - mean_full).abs() < 1e-7 * mean_full);
        assert_eq!(format!("{:.2}", mean_ride * 1e3), "11.18");
    }
    // And the reduce command's own static check (another implementation of the full solve).
    let frame_model = Frame::prepare(&model, &FrameOptions::default()).unwrap();
    let guyan = frame_model.reduce(Method::Guyan).unwrap();
    let fixed = model.node_set("remote_points").unwrap().nodes.clone();
    let check =
        enterprise_modal::reduce::check::static_check(&frame_model, &guyan, &fixed).unwrap();
    let with_gondolas = check
        .iter()
        .find(|c| c.name == "gravity_with_left_out_masses")
        .unwrap();
    println!(
        "reduce's static check: {:.4} mm",
        with_gondolas.mean_deflection_along_gravity_m * 1e3
    );
    assert!((with_gondolas.mean_deflection_along_gravity_m - mean_full).abs() < 1e-9 * mean_full);
}
