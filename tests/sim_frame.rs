//! Quasi-static frame deflection along the ride (`simulate --frame`): checks against an
//! independent full FE static solve, linearity, cyclic symmetry, and the CLI.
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
use enterprise_modal::sim::dopri5::Dopri5;
use enterprise_modal::sim::frame_deflection::{FrameDeflection, FrameSeries};
use enterprise_modal::sim::ride::{RideSamples, sample_times, simulate};
use enterprise_modal::sim::sequence::{AxisSpec, SequenceSpec};
use enterprise_modal::sim::{EquationForm, PointMassGondolas, RideParameters, RideSequence};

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

fn ride(params: &RideParameters, seq: &RideSequence, rate_hz: f64) -> RideSamples {
    let model = PointMassGondolas::new(params, EquationForm::ClosedForm).unwrap();
    let sol = simulate(&model, seq, &Dopri5::new(1e-11, 1e-11).unwrap()).unwrap();
    let times = sample_times(seq.duration_s(), rate_hz, 100_000).unwrap();
    sol.sample(&model, seq, &times)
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

#[test]
fn at_rest_the_deflection_is_the_full_models_static_gravity_deflection() {
    let model = coarse_model();
    let reference = full_static_deflection(&model);
    let params = RideParameters::default();
    assert_eq!(params.m_kg, EnterpriseConfig::default().gondola_mass_kg);
    for method in [Method::Guyan, Method::CraigBampton { modes: 4 }] {
        let red = reduced(&model, method);
        let frame = FrameDeflection::new(&red, 20, "coarse").unwrap();
        // Interface points are sorted by angle: point p is tip p = interface_{p+1}.
        for (p, point) in frame.points().iter().enumerate() {
            assert_eq!(point.label, format!("interface_{:02}", p + 1));
        }
        let samples = ride(&params, &constant_spin(2.0, 0.0), 2.0);
        let series = frame.along_ride(&params, &samples).unwrap();
        let mut worst = 0.0f64;
        for u in &series.displacement_m {
            for (up, r) in u.iter().zip(&reference) {
                for c in 0..3 {
                    worst = worst.max((up[c] - r[c]).abs());
                }
            }
        }
        let mean_full = -reference.iter().map(|r| r[2]).sum::<f64>() / 20.0;
        let mean_ride = -series.displacement_m[0].iter().map(|u| u[2]).sum::<f64>() / 20.0;
        println!(
            "{method:?}: mean deflection along gravity: ride {:.6} mm, full FE {:.6} mm, \
             largest difference {worst:.2e} m",
            mean_ride * 1e3,
            mean_full * 1e3
        );
        assert!(mean_full > 5e-3, "implausible reference {mean_full}");
        assert!(worst < 1e-9 * mean_full.max(1.0), "{worst:e}");
    }
}

#[test]
fn hinge_part_doubles_with_the_gondola_mass_and_loads_superpose() {
    let model = coarse_model();
    let frame = FrameDeflection::new(&reduced(&model, Method::Guyan), 20, "coarse").unwrap();
    let seq = RideSequence::builtin("consistent").unwrap();
    let p1 = RideParameters::default();
    let p2 = RideParameters {
        m_kg: 2.0 * p1.m_kg,
        ..p1.clone()
    };
    // A second of the upright phase (large swing and lift) at 5 Hz.
    let samples = ride(&p1, &seq, 5.0);
    let samples2 = ride(&p2, &seq, 5.0);
    let chain = enterprise_modal::sim::kinematics::EnterpriseChain::new(&p1);
    let mut checked = 0;
    for i in (0..samples.time_s.len()).step_by(37) {
        let l1 = frame.loads_at(&chain, &p1, &samples, i);
        let l2 = frame.loads_at(&chain, &p2, &samples2, i);
        let no_gondolas = enterprise_modal::sim::frame_deflection::FrameLoads {
            hinge_forces_n: vec![Default::default(); 20],
            ..l1.clone()
        };
        let u0 = frame.deflection(&no_gondolas).unwrap();
        let u1 = frame.deflection(&l1).unwrap();
        let u2 = frame.deflection(&l2).unwrap();
        let scale = u1.iter().flatten().fold(0.0f64, |a, v| a.max(v.abs()));
        for p in 0..20 {
            for c in 0..3 {
                let (h1, h2) = (u1[p][c] - u0[p][c], u2[p][c] - u0[p][c]);
                assert!(
                    (h2 - 2.0 * h1).abs() < 1e-9 * scale,
                    "t {} p {p}",
                    samples.time_s[i]
                );
            }
        }
        // Superposition: the hinge-only and the frame-only deflections add up.
        let hinge_only = enterprise_modal::sim::frame_deflection::FrameLoads {
            origin_acceleration_minus_g_m_s2: Default::default(),
            angular_velocity_rad_s: Default::default(),
            angular_acceleration_rad_s2: Default::default(),
            ..l1.clone()
        };
        let uh = frame.deflection(&hinge_only).unwrap();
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
    assert!(checked > 10);
}

#[test]
fn constant_spin_gives_a_steady_cyclically_symmetric_deflection() {
    let model = coarse_model();
    let frame = FrameDeflection::new(&reduced(&model, Method::Guyan), 20, "coarse").unwrap();
    let params = RideParameters::default();
    let samples = ride(&params, &constant_spin(8.0, params.omega_rad_s), 4.0);
    let series = frame.along_ride(&params, &samples).unwrap();
    let scale = max_abs(&series);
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
    let rest = frame
        .along_ride(&params, &ride(&params, &constant_spin(1.0, 0.0), 1.0))
        .unwrap();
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
        .args(["--quiet", "simulate", "--sequence", "consistent", "--frame"])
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
    assert!(out.join("frame-deflection.svg").exists());
    let j = read_json(&out.join("ride.json"));
    let f = &j["frame"];
    let max = f["max_deflection"]["value_mm"].as_f64().unwrap();
    assert!(max > 1.0 && max < 100.0, "{max}");
    assert!(
        f["max_deflection"]["point"]
            .as_str()
            .unwrap()
            .starts_with("interface_")
    );
    assert_eq!(f["hangs_from"][1][0], "interface_20");
    assert_eq!(f["hangs_from"][1][1], "interface_01");
    assert_eq!(f["reduction"], "Guyan");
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
fn default_wheel_at_rest_matches_the_full_static_deflection() {
    let model = generate(&EnterpriseConfig::default()).unwrap();
    let reference = full_static_deflection(&model);
    let params = RideParameters::default();
    let frame = FrameDeflection::new(
        &reduced(&model, Method::CraigBampton { modes: 20 }),
        20,
        "default",
    )
    .unwrap();
    let series = frame
        .along_ride(&params, &ride(&params, &constant_spin(1.0, 0.0), 1.0))
        .unwrap();
    let mean_full = -reference.iter().map(|r| r[2]).sum::<f64>() / 20.0;
    let mean_ride = -series.displacement_m[0].iter().map(|u| u[2]).sum::<f64>() / 20.0;
    println!(
        "default wheel: mean deflection along gravity ride {:.4} mm, full {:.4} mm",
        mean_ride * 1e3,
        mean_full * 1e3
    );
    assert!((mean_ride - mean_full).abs() < 1e-9 * mean_full);
    // And the reduce command's own static check (another implementation of the full solve).
    let frame_model = Frame::prepare(&model, &FrameOptions::default()).unwrap();
    let red = frame_model.reduce(Method::Guyan).unwrap();
    let fixed = model.node_set("remote_points").unwrap().nodes.clone();
    let check = enterprise_modal::reduce::check::static_check(&frame_model, &red, &fixed).unwrap();
    let with_gondolas = check
        .iter()
        .find(|c| c.name == "gravity_with_left_out_masses")
        .unwrap();
    println!(
        "reduce's static check: {:.4} mm",
        with_gondolas.mean_deflection_along_gravity_m * 1e3
    );
    assert!((with_gondolas.mean_deflection_along_gravity_m - mean_ride).abs() < 1e-9 * mean_full);
}
