//! The reduction of the full-size Enterprise wheel frame (heavy: release only).
//! Run: `cargo test --release --test reduce_enterprise -- --ignored --nocapture`.

use enterprise_modal::fe::enterprise::{EnterpriseConfig, generate};
use enterprise_modal::reduce::check::{CheckOptions, frequency_study, static_check};
use enterprise_modal::reduce::{Frame, FrameOptions, Method, ReducedModel};
use enterprise_modal::report::reduce::frequency_table;

#[test]
#[ignore = "heavy: run with --release -- --ignored"]
fn enterprise_reduction_bounds_converge_and_statics_match() {
    let model = generate(&EnterpriseConfig::default()).unwrap();
    let frame = Frame::prepare(&model, &FrameOptions::default()).unwrap();
    assert_eq!(frame.boundary.nodes.len(), 22);
    assert_eq!(frame.boundary.dof_count(), 132);
    let fixed = model.node_set("remote_points").unwrap().nodes.clone();
    let study = [0, 5, 10, 20, 40];
    let reduction = frame.reduce(Method::CraigBampton { modes: 40 }).unwrap();
    assert!(reduction.diagnostics.constraint_residual < 1e-12);
    assert!(reduction.diagnostics.fixed_interface_residual < 1e-10);
    let cases = frequency_study(
        &frame,
        &reduction,
        &CheckOptions {
            compare_modes: 20,
            study_modes: study.to_vec(),
            fixed_nodes: fixed.clone(),
        },
    )
    .unwrap();
    assert_eq!(
        cases.len(),
        2,
        "free and hub-fixed (the default bearing is rigid)"
    );
    assert_eq!(cases[0].full_rigid_body_modes, 6);
    assert_eq!(cases[1].full_rigid_body_modes, 0);
    for case in &cases {
        println!("{}", frequency_table(case));
        for r in &case.reduced {
            assert_eq!(
                r.rigid_body_modes, case.full_rigid_body_modes,
                "{}",
                case.name
            );
            assert_eq!(r.elastic_relative_errors.len(), 20);
            // Rayleigh-Ritz: every reduced frequency bounds the full one from above.
            for (e, err) in r.elastic_relative_errors.iter().enumerate() {
                assert!(
                    *err > -1e-8,
                    "{} {:?} mode {}: {err}",
                    case.name,
                    r.method,
                    e + 1
                );
            }
        }
        // Nested Ritz spaces: errors never grow as modes are added.
        for pair in case.reduced.windows(2) {
            for e in 0..20 {
                let (a, b) = (
                    pair[0].elastic_relative_errors[e],
                    pair[1].elastic_relative_errors[e],
                );
                assert!(
                    b <= a + 1e-8,
                    "{}: mode {} error rose {a} -> {b}",
                    case.name,
                    e + 1
                );
            }
        }
    }
    for method in [Method::Guyan, Method::CraigBampton { modes: 20 }] {
        let r = reduction.truncated(method.modal_dofs()).unwrap();
        for s in static_check(&frame, &r, &fixed).unwrap() {
            println!(
                "{:?} {}: mean deflection {:.4} mm, max {:.4} mm, relative difference {:.2e}",
                method,
                s.name,
                1e3 * s.mean_deflection_along_gravity_m,
                1e3 * s.max_displacement_m,
                s.relative_difference
            );
            assert!(s.relative_difference < 1e-9, "{method:?} {}", s.name);
        }
    }
    let reduced =
        ReducedModel::new(&frame, &reduction.truncated(20).unwrap(), Some(0.02), None).unwrap();
    let rb = reduced.rigid_body_properties();
    let mass = frame.system.structural_mass_kg();
    assert!((rb.mass_kg - mass).abs() < 1e-9 * mass);
    assert_eq!(reduced.damping.as_ref().unwrap().rigid_body_modes, 6);
    println!(
        "frame mass {:.1} kg, centre of mass z {:.4} m",
        rb.mass_kg, rb.centre_of_mass_m[2]
    );
}

/// The acceptance criteria for the default reduction (load-dependent Ritz) of the
/// shipped wheel, against the full model's modes (shift-invert Lanczos with Sturm check).
#[test]
#[ignore = "heavy: run with --release -- --ignored"]
fn enterprise_default_ritz_reduction_meets_the_accuracy_targets() {
    use enterprise_modal::reduce::RitzOptions;
    use enterprise_modal::reduce::check::{frequency_comparison, max_error};
    use enterprise_modal::reduce::request::accurate_ritz_options;
    let model = generate(&EnterpriseConfig::default()).unwrap();
    let frame = Frame::prepare(&model, &FrameOptions::default()).unwrap();
    let fixed = model.node_set("remote_points").unwrap().nodes.clone();
    let (default, summary) = frame.reduce_ritz(&RitzOptions::default(), &fixed).unwrap();
    let (accurate, _) = frame
        .reduce_ritz(&accurate_ritz_options((0.0, 19.6)), &fixed)
        .unwrap();
    assert!(default.modal_dofs() <= 30, "{summary:?}");
    let cases = frequency_comparison(
        &frame,
        &[default.clone(), accurate.clone()],
        &CheckOptions {
            compare_modes: 20,
            study_modes: Vec::new(),
            fixed_nodes: fixed.clone(),
        },
    )
    .unwrap();
    for case in &cases {
        println!("{}", frequency_table(case));
    }
    let (free, hub) = (&cases[0], &cases[1]);
    assert_eq!(
        (free.name.as_str(), hub.name.as_str()),
        ("free", "hub_fixed")
    );
    assert_eq!(free.reduced[0].rigid_body_modes, 6);
    assert_eq!(free.reduced[1].rigid_body_modes, 6);
    let hub10 = max_error(&hub.reduced[0], 10);
    let free10 = max_error(&free.reduced[0], 10);
    println!(
        "default: {} vectors, hub-fixed 1-10 {:.4} %, free 1-10 {:.4} %, estimate {:.4} %",
        default.modal_dofs(),
        100.0 * hub10,
        100.0 * free10,
        100.0 * summary.estimated_error
    );
    assert!(hub10 < 1e-3, "hub-fixed first 10: {hub10}");
    assert!(free10 < 1e-2, "free first 10: {free10}");
    // The stated estimate tracks the true error of the watched modes (here within 15 %).
    let watched = hub10.max(free10);
    assert!(
        summary.estimated_error > 0.5 * watched && summary.estimated_error < 2.0 * watched,
        "estimate {} vs true {watched}",
        summary.estimated_error
    );
    let hub20 = max_error(&hub.reduced[1], 20);
    let free20 = max_error(&free.reduced[1], 20);
    println!(
        "accurate: {} modal DOFs, hub-fixed 1-20 {:.4} %, free 1-20 {:.4} %",
        accurate.modal_dofs(),
        100.0 * hub20,
        100.0 * free20
    );
    assert!(
        hub20 < 3e-3 && free20 < 3e-3,
        "first 20: hub {hub20}, free {free20}"
    );
    // Rayleigh-Ritz upper bounds.
    for case in &cases {
        for r in &case.reduced {
            assert!(r.elastic_relative_errors.iter().all(|e| *e > -1e-8));
        }
    }
    for s in static_check(&frame, &default, &fixed).unwrap() {
        assert!(
            s.relative_difference < 1e-9,
            "{}: {}",
            s.name,
            s.relative_difference
        );
    }
}
