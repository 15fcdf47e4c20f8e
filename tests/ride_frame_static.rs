//! The quasi-static frame deflection of a spinning, lifted wheel against a full-model FE static
//! solve under the same loads: gravity in any direction, the centripetal field of the spin and
//! the gondolas' hinge forces.
//!
//! This is the test that settles issue 9's disagreement: representing the centripetal field
//! `omega x (omega x x)` by its values at the boundary translations times `M_r` (what
//! `simulate --frame` did) is off by millimetres in the upright phase; the consistent load
//! `T^T M X(S)` of the full model (`reduce::inertia`) reproduces the full solve to round-off.

use enterprise_modal::eigen::static_solve;
use enterprise_modal::fe::enterprise::{EnterpriseConfig, generate};
use enterprise_modal::fe::{AssemblyOptions, Model, RigidBodyMotion, System};
use enterprise_modal::reduce::{Frame, FrameOptions, Method, ReducedModel};
use enterprise_modal::sim::dopri5::Dopri5;
use enterprise_modal::sim::frame_deflection::{FrameDeflection, QuasiStaticFrame};
use enterprise_modal::sim::frame_interface::FrameLoads;
use enterprise_modal::sim::ride::simulate;
use enterprise_modal::sim::supported_frame::SupportedFrame;
use enterprise_modal::sim::{EquationForm, PointMassGondolas, RideParameters, RideSequence};
use nalgebra::{Matrix3, Vector3};

fn reduced(model: &Model, method: Method) -> ReducedModel {
    let frame = Frame::prepare(model, &FrameOptions::default()).unwrap();
    let reduction = frame.reduce(method).unwrap();
    ReducedModel::new(&frame, &reduction, None, None).unwrap()
}

fn quasi_static(red: &ReducedModel) -> FrameDeflection {
    let frame =
        SupportedFrame::new(red, &red.supports, &RideParameters::default(), "test").unwrap();
    FrameDeflection::new(&frame, "test")
}

/// The loads of the consistent ride at `t_s` (upright: constant lift, constant spin), from the
/// analytical model's hinge forces.
fn ride_loads(frame: &FrameDeflection, t_s: f64) -> FrameLoads {
    let params = RideParameters::default();
    let seq = RideSequence::builtin("consistent").unwrap();
    let model = QuasiStaticFrame::new(
        PointMassGondolas::new(&params, EquationForm::ClosedForm).unwrap(),
        frame.clone(),
        &params,
    );
    let sol = simulate(&model, &seq, &Dopri5::new(1e-9, 1e-9).unwrap()).unwrap();
    let mut state = vec![0.0; 40];
    sol.trajectory.state_at(t_s, &mut state);
    model.loads(&seq.drive(t_s), &state)
}

/// Interface displacements (m, model axes) of the full model under `loads`: the loads are
/// assembled on the free frame (bearing and gondola masses left out), `-M a` for the
/// acceleration field of the frame (the hub and the remote points move with it too) plus the
/// hinge forces at the tips, and mapped onto the equations of the model held by its bearing
/// (`f_held = C^T f_free` with the held model's DOF rows `u_free = C u_held`).
fn full_solve(model: &Model, frame: &FrameDeflection, loads: &FrameLoads) -> Vec<[f64; 3]> {
    let free = System::build(model, &AssemblyOptions::excluding(&["bearing", "gondolas"])).unwrap();
    let n = free.equation_count();
    let dofs = free.dofs();
    let xyz = free.coordinates_m();
    let w = loads.angular_velocity_rad_s;
    let s: Matrix3<f64> = w * w.transpose() - Matrix3::identity() * w.norm_squared();
    // Acceleration field minus gravity on the equations: a0 - g + alpha x x + S x (rotations:
    // alpha, and nothing for the centripetal part).
    let a0 = loads.origin_acceleration_minus_g_m_s2;
    let alpha = loads.angular_acceleration_rad_s2;
    let rot = if alpha.norm() > 0.0 {
        free.rigid_body_vector(RigidBodyMotion::Rotation {
            axis: alpha.normalize().into(),
            point_m: [0.0; 3],
        })
    } else {
        vec![0.0; n]
    };
    let field: Vec<f64> = (0..n)
        .map(|eq| {
            let (node, c) = dofs.dof_of_equation(eq);
            let i = c.index();
            let rigid = rot[eq] * alpha.norm();
            if c.is_rotation() {
                rigid
            } else {
                let x = Vector3::from(xyz[node]);
                a0[i] + rigid + (s * x)[i]
            }
        })
        .collect();
    let inertia = enterprise_modal::fe::assembly::sym_matvec(&free.mass(), &field);
    let mut f: Vec<f64> = inertia.iter().map(|v| -v).collect();
    let points = frame.points();
    for (p, point) in points.iter().enumerate() {
        let index = free.node_index(point.node).unwrap();
        for c in 0..3 {
            let comp = |i: usize| enterprise_modal::fe::Component::ALL[i];
            f[dofs.equation(index, comp(c)).unwrap()] += loads.tip_forces_n[p][c];
            f[dofs.equation(index, comp(c + 3)).unwrap()] += loads.tip_moments_n_m[p][c];
        }
    }
    let held = System::build(model, &AssemblyOptions::excluding(&["gondolas"])).unwrap();
    let mut f_held = vec![0.0; held.equation_count()];
    for (eq, fe) in f.iter().enumerate() {
        let (node, c) = dofs.dof_of_equation(eq);
        let index = held.node_index(free.node_ids()[node]).unwrap();
        for &(e, coefficient) in held.dofs().row(index, c) {
            f_held[e] += coefficient * fe;
        }
    }
    let u = held.expand(&static_solve(held.stiffness(), &f_held).unwrap());
    points
        .iter()
        .map(|p| {
            let d = u[held.node_index(p.node).unwrap()];
            [d[0], d[1], d[2]]
        })
        .collect()
}

/// The old representation: the centripetal field by its values at the boundary translations
/// times `M_r`, solved on the supported reduced model; returns the interface displacements of
/// that part alone (m).
fn boundary_value_centripetal(
    red: &ReducedModel,
    frame: &FrameDeflection,
    w: Vector3<f64>,
) -> Vec<[f64; 3]> {
    use faer::linalg::solvers::Solve;
    let s: Matrix3<f64> = w * w.transpose() - Matrix3::identity() * w.norm_squared();
    let dim = red.dim();
    let mut x = vec![0.0; dim];
    for (row, d) in red.boundary_dofs.iter().enumerate() {
        if d.component.is_rotation() {
            continue;
        }
        let node = red.nodes.iter().find(|b| b.id == d.node).unwrap();
        x[row] = (s * Vector3::from(node.xyz_m))[d.component.index()];
    }
    let f = faer::Mat::from_fn(dim, 1, |r, _| {
        -(0..dim).map(|q| red.mass[(r, q)] * x[q]).sum::<f64>()
    });
    let supported = red.with_supports(&red.supports).unwrap();
    let us = supported
        .stiffness
        .llt(faer::Side::Lower)
        .unwrap()
        .solve(supported.map.transpose() * &f);
    let ur = &supported.map * &us;
    frame
        .points()
        .iter()
        .map(|p| {
            let mut u = [0.0; 3];
            for (row, d) in red.boundary_dofs.iter().enumerate() {
                if d.node == p.node && !d.component.is_rotation() {
                    u[d.component.index()] = ur[(row, 0)];
                }
            }
            u
        })
        .collect()
}

fn largest_difference(a: &[[f64; 3]], b: &[[f64; 3]]) -> f64 {
    a.iter()
        .zip(b)
        .flat_map(|(x, y)| (0..3).map(move |c| (x[c] - y[c]).abs()))
        .fold(0.0, f64::max)
}

fn mean_axial_mm(u: &[[f64; 3]]) -> f64 {
    1e3 * u.iter().map(|v| v[2]).sum::<f64>() / u.len() as f64
}

/// One wheel, one reduction: the quasi-static deflection at t = 80 s of the consistent ride
/// (arm at 75.6 deg, spin 1.55 rad/s) against the full solve. Returns (largest difference of
/// the consistent load, of the boundary-value load), m.
fn check(model: &Model, method: Method) -> (f64, f64) {
    let red = reduced(model, method);
    let frame = quasi_static(&red);
    let loads = ride_loads(&frame, 80.0);
    assert!(loads.angular_acceleration_rad_s2.norm() < 1e-12);
    assert!((loads.angular_velocity_rad_s.norm() - 1.55).abs() < 1e-9);
    let reference = full_solve(model, &frame, &loads);
    let ours = frame.deflection(&loads);
    let consistent = largest_difference(&ours, &reference);
    // The old load: replace the consistent centripetal part by the boundary-value one.
    let no_spin = FrameLoads {
        angular_velocity_rad_s: Vector3::zeros(),
        ..loads.clone()
    };
    let without = frame.deflection(&no_spin);
    let spin_only: Vec<[f64; 3]> = ours
        .iter()
        .zip(&without)
        .map(|(a, b)| [a[0] - b[0], a[1] - b[1], a[2] - b[2]])
        .collect();
    let old_part = boundary_value_centripetal(&red, &frame, loads.angular_velocity_rad_s);
    let old: Vec<[f64; 3]> = without
        .iter()
        .zip(&old_part)
        .map(|(a, b)| [a[0] + b[0], a[1] + b[1], a[2] + b[2]])
        .collect();
    let boundary = largest_difference(&old, &reference);
    println!(
        "{method:?}: mean uz full {:.4} mm, consistent {:.4} mm (largest difference {consistent:.2e} m), \
         boundary values {:.4} mm (largest difference {:.3} mm); the spin alone {:.4} mm",
        mean_axial_mm(&reference),
        mean_axial_mm(&ours),
        mean_axial_mm(&old),
        boundary * 1e3,
        mean_axial_mm(&spin_only)
    );
    (consistent, boundary)
}

#[test]
fn spinning_lifted_frame_matches_the_full_fe_static_solve() {
    let model = generate(&EnterpriseConfig {
        mesh: 1,
        ..EnterpriseConfig::default()
    })
    .unwrap();
    for method in [Method::Guyan, Method::CraigBampton { modes: 6 }] {
        let (consistent, boundary) = check(&model, method);
        assert!(consistent < 1e-9, "{consistent:e}");
        // The boundary-value representation is off by far more than round-off.
        assert!(boundary > 1e3 * consistent.max(1e-12), "{boundary:e}");
    }
}

#[test]
fn spinning_frame_on_main_beam_springs_matches_the_full_solve() {
    let mut model = generate(&EnterpriseConfig {
        mesh: 1,
        ..EnterpriseConfig::default()
    })
    .unwrap();
    model
        .set_parameter("main_beam_torsion_n_m_per_rad", 5.0e6)
        .unwrap();
    model
        .set_parameter("main_beam_bending_n_m_per_rad", 1.5e7)
        .unwrap();
    let (consistent, _) = check(&model, Method::Guyan);
    assert!(consistent < 1e-9, "{consistent:e}");
}

#[test]
#[ignore = "heavy: run with --release -- --ignored"]
fn default_wheel_spinning_and_lifted_matches_the_full_solve() {
    let model = generate(&EnterpriseConfig::default()).unwrap();
    let (consistent, boundary) = check(&model, Method::CraigBampton { modes: 20 });
    assert!(consistent < 1e-9, "{consistent:e}");
    // Issue 9: the two representations differ by millimetres on the shipped wheel.
    assert!(boundary > 1e-3, "{boundary:e}");
}
