//! The flexible multibody ride (`simulate --model flexible`) checked against what it must
//! reproduce: the Jacobi integral of the undamped gondolas and frame with the arm horizontal
//! and constant spin, the rigid model when the frame is made very stiff, and convergence with
//! the integrator's tolerance and with the modal cutoff.
//!
//! The reduced models come from the coarse wheel (`mesh: 1`, Craig-Bampton with 4 modes) so
//! that the tests stay short; the rides are short synthetic sequences (spin-up and the start
//! of the lift) that exercise every inertia term.

mod support;

use support::theta_difference;

use enterprise_modal::fe::enterprise::{EnterpriseConfig, generate};
use enterprise_modal::reduce::supports::{Stiffness, Support};
use enterprise_modal::reduce::{Frame, FrameOptions, Method, ReducedModel};
use enterprise_modal::sim::dopri5::Dopri5;
use enterprise_modal::sim::flexible::FlexibleRide;
use enterprise_modal::sim::frame_interface::select_supports;
use enterprise_modal::sim::frame_modes::{ModalFrame, ModalOptions};
use enterprise_modal::sim::gondola::GondolaBody;
use enterprise_modal::sim::ride::{sample_times, simulate};
use enterprise_modal::sim::sequence::{AccelerationStep, AxisSpec, SequenceSpec};
use enterprise_modal::sim::supported_frame::SupportedFrame;
use enterprise_modal::sim::{
    AdaptiveMethod, Drive, EquationForm, FrameRequest, GondolaOutput, HingeLoads, IntegratorChoice,
    ModelKind, RideModel, RideOutcome, RideParameters, RideRequest, RideSequence, simulate_ride,
};

const FILE: &str = "coarse.json";

fn coarse_reduced() -> ReducedModel {
    let model = generate(&EnterpriseConfig {
        mesh: 1,
        ..EnterpriseConfig::default()
    })
    .unwrap();
    let frame = Frame::prepare(&model, &FrameOptions::default()).unwrap();
    let reduction = frame.reduce(Method::CraigBampton { modes: 4 }).unwrap();
    ReducedModel::new(&frame, &reduction, None, None).unwrap()
}

/// `red` with its stiffness and its support springs multiplied by `factor`.
fn stiffened(red: &ReducedModel, factor: f64) -> ReducedModel {
    let mut out = red.clone();
    out.stiffness = faer::Mat::from_fn(red.stiffness.nrows(), red.stiffness.ncols(), |i, j| {
        red.stiffness[(i, j)] * factor
    });
    for support in &mut out.supports {
        if let Support::RigidCoupling { springs, .. } = support {
            for s in springs {
                if let Stiffness::Elastic(k) = s.stiffness {
                    s.stiffness = Stiffness::Elastic(k * factor);
                }
            }
        }
    }
    out
}

fn axis(rate: f64, steps: Vec<AccelerationStep>) -> AxisSpec {
    AxisSpec {
        initial_angle_rad: 0.0,
        initial_rate_rad_s: rate,
        steps: Some(steps),
        table: None,
    }
}

fn step(start_s: f64, end_s: f64, acceleration_rad_s2: f64) -> AccelerationStep {
    AccelerationStep {
        start_s,
        end_s,
        acceleration_rad_s2,
    }
}

/// Arm horizontal (psi = 0), spin at the constant rate `omega` from phi = 0.
fn constant_spin(duration_s: f64, omega: f64) -> RideSequence {
    let spec = SequenceSpec {
        name: "constant-spin".into(),
        description: "arm horizontal, constant spin (test)".into(),
        duration_s,
        spin: axis(omega, vec![]),
        lift: axis(0.0, vec![]),
    };
    RideSequence::from_spec(spec, "test").unwrap()
}

/// Synthetic short ride: spin-up to 1.55 rad/s in 5 s, then the lift starts (0.02 rad/s^2 for
/// 2 s) and goes on at 0.04 rad/s to 20 s (psi = 0.58 rad at the end).
fn short_ride() -> RideSequence {
    let spec = SequenceSpec {
        name: "short".into(),
        description: "spin-up 0.31 rad/s^2 for 5 s, lift 0.02 rad/s^2 for 2 s (test)".into(),
        duration_s: 20.0,
        spin: axis(0.0, vec![step(0.0, 5.0, 0.31)]),
        lift: axis(0.0, vec![step(5.0, 7.0, 0.02)]),
    };
    RideSequence::from_spec(spec, "test").unwrap()
}

/// The ride parameters with the frame's hinge radius (as `simulate_ride` does).
fn params_for(red: &ReducedModel, hinge_damping_ratio: f64) -> RideParameters {
    let supports = select_supports(&red.supports, &["bearing".into()], FILE).unwrap();
    let p = RideParameters {
        hinge_damping_ratio,
        ..RideParameters::default()
    };
    let frame = SupportedFrame::new(red, &supports, &p, FILE).unwrap();
    RideParameters {
        r_m: frame.interface.hinge_geometry(FILE).hinge_radius_m(),
        ..p
    }
}

fn flexible_model(
    red: &ReducedModel,
    params: &RideParameters,
    options: ModalOptions,
) -> FlexibleRide {
    let supports = select_supports(&red.supports, &["bearing".into()], FILE).unwrap();
    let frame = SupportedFrame::new(red, &supports, params, FILE).unwrap();
    let modal = ModalFrame::new(red, &frame, &options, FILE).unwrap();
    FlexibleRide::new(params, &GondolaBody::default(), modal, FILE.into()).unwrap()
}

fn ride(
    red: &ReducedModel,
    models: Vec<ModelKind>,
    sequence: RideSequence,
    tolerance: f64,
    cutoff_hz: f64,
) -> RideOutcome {
    let integrator = IntegratorChoice::Adaptive { tolerance };
    ride_with(red, models, sequence, integrator, cutoff_hz)
}

fn ride_with(
    red: &ReducedModel,
    models: Vec<ModelKind>,
    sequence: RideSequence,
    integrator: IntegratorChoice,
    cutoff_hz: f64,
) -> RideOutcome {
    simulate_ride(&RideRequest {
        sequence,
        params: RideParameters::default(),
        gondola: GondolaBody::default(),
        models,
        equation: EquationForm::ClosedForm,
        integrator,
        output_rate_hz: 20.0,
        frame: Some(FrameRequest {
            reduced: red.clone(),
            file: FILE.into(),
            supports: vec!["bearing".into()],
            cutoff_hz,
            damping_ratio: 0.1,
        }),
    })
    .unwrap()
}

/// Largest difference of the interface deflection over every point and sample, m.
fn frame_difference(a: &RideOutcome, b: &RideOutcome) -> f64 {
    let fa = a.runs[0].samples.frame.as_ref().unwrap();
    let fb = b.runs[0].samples.frame.as_ref().unwrap();
    fa.displacement_m
        .iter()
        .zip(&fb.displacement_m)
        .flat_map(|(x, y)| x.iter().zip(y))
        .flat_map(|(u, v)| (0..3).map(move |c| (u[c] - v[c]).abs()))
        .fold(0.0, f64::max)
}

/// Largest dynamic part (deflection minus its quasi-static part) over the ride, m.
fn dynamic_part(a: &RideOutcome) -> f64 {
    let f = a.runs[0].samples.frame.as_ref().unwrap();
    f.displacement_m
        .iter()
        .zip(&f.quasi_static_m)
        .flat_map(|(x, y)| x.iter().zip(y))
        .flat_map(|(u, v)| (0..3).map(move |c| (u[c] - v[c]).abs()))
        .fold(0.0, f64::max)
}

// ---------------------------------------------------------------- Jacobi integral

/// The flexible model started off its equilibrium: every gondola swung and moving, the frame's
/// modes moving (a test-only wrapper around the model).
struct Perturbed(FlexibleRide);

impl RideModel for Perturbed {
    fn name(&self) -> String {
        self.0.name()
    }
    fn gondola_count(&self) -> usize {
        self.0.gondola_count()
    }
    fn state_len(&self) -> usize {
        self.0.state_len()
    }
    fn initial_state(&self, drive: &Drive) -> enterprise_modal::Result<Vec<f64>> {
        let mut y = self.0.initial_state(drive)?;
        let n = 2 * self.0.gondola_count();
        let m = self.0.frame().modes();
        for k in 0..self.0.gondola_count() {
            y[2 * k] += if k % 2 == 0 { 0.4 } else { -0.2 };
            y[2 * k + 1] += 0.3;
        }
        for (i, v) in y[n + m..].iter_mut().enumerate() {
            *v += 2e-3 / (1.0 + i as f64);
        }
        Ok(y)
    }
    fn derivative(&self, drive: &Drive, state: &[f64], out: &mut [f64]) {
        self.0.derivative(drive, state, out)
    }
    fn outputs(&self, drive: &Drive, state: &[f64], out: &mut [GondolaOutput]) {
        self.0.outputs(drive, state, out)
    }
    fn kind(&self) -> ModelKind {
        self.0.kind()
    }
    fn hinge_loads(&self, drive: &Drive, state: &[f64], out: &mut [HingeLoads]) {
        self.0.hinge_loads(drive, state, out)
    }
    fn fastest_rate_rad_s(&self, spin_rate_rad_s: f64) -> f64 {
        self.0.fastest_rate_rad_s(spin_rate_rad_s)
    }
}

#[test]
fn undamped_flexible_ride_conserves_the_jacobi_integral_in_the_rotating_frame() {
    // With the arm horizontal and constant spin, gravity is constant in the wheel frame W and
    // W turns uniformly: the Jacobi integral (kinetic energy relative to W plus the potentials
    // of gravity, the centrifugal field and the frame's strain) of the gondolas and the frame
    // together is conserved when nothing is damped. The frame's elastic motion and the swing
    // exchange energy through the hinge forces, so a wrong coupling (added mass, load map,
    // tilt of the hinge axis, Coriolis terms) shows up as a drift.
    let red = coarse_reduced();
    let params = params_for(&red, 0.0);
    let options = ModalOptions {
        cutoff_hz: 15.0,
        damping_ratio: 0.0,
    };
    let model = Perturbed(flexible_model(&red, &params, options));
    let m = model.0.frame().modes();
    assert!(m >= 3, "the test needs a few modes, got {m}");
    let seq = constant_spin(20.0, params.omega_rad_s);
    let body = GondolaBody::default();
    let scale = 20.0 * body.mass_kg * params.g_m_s2 * params.l_m;
    let times = sample_times(20.0, 20.0, 10_000).unwrap();
    let mut drift = Vec::new();
    for tol in [1e-7, 1e-10] {
        let sol = simulate(&model, &seq, &Dopri5::new(tol, tol).unwrap()).unwrap();
        let mut y = vec![0.0; model.state_len()];
        let energy = |t: f64, y: &mut [f64]| {
            sol.trajectory.state_at(t, y);
            model.0.jacobi_energy(&seq.drive(t), y)
        };
        let e0 = energy(0.0, &mut y);
        let (mut worst, mut frame_swing) = (0.0f64, 0.0f64);
        let n = 2 * model.gondola_count();
        for &t in &times {
            let e = energy(t, &mut y);
            worst = worst.max((e - e0).abs() / scale);
            // The frame's modal kinetic energy changes: energy really flows.
            let kinetic: f64 = y[n + m..].iter().map(|v| v * v).sum();
            frame_swing = frame_swing.max(kinetic);
        }
        println!(
            "flexible Jacobi integral, tol {tol:e}: {m} modes, E0 = {e0:.6e} J, max drift over \
             20 s = {worst:.2e} of 20 m g L ({scale:.3e} J), max sum qdot^2 {frame_swing:.2e}"
        );
        drift.push(worst);
    }
    assert!(drift[0] < 1e-4, "{drift:?}");
    assert!(drift[1] < 1e-7, "{drift:?}");
    assert!(drift[1] < drift[0] / 100.0, "{drift:?}");
}

// ---------------------------------------------------------------- very stiff frame

#[test]
fn very_stiff_frame_reproduces_the_rigid_model() {
    // The flexible model differs from the rigid one by the elastic motion of the tips, which
    // is inversely proportional to the frame's stiffness. Stiffen the frame (and its bearing
    // springs) by 100 and 2000, keeping the same five modes (cutoff scaled with the
    // frequencies). The g-forces are not compared: a step of the prescribed acceleration
    // rings the frame with an acceleration amplitude that does not depend on its stiffness.
    let red = coarse_reduced();
    let base_cutoff_hz = 10.3;
    let mut rows = Vec::new();
    for factor in [1.0, 100.0, 2000.0] {
        let stiff = stiffened(&red, factor);
        let out = ride(
            &stiff,
            vec![ModelKind::Flexible, ModelKind::Rigid],
            short_ride(),
            1e-9,
            base_cutoff_hz * f64::sqrt(factor),
        );
        let kept = out.frame.as_ref().unwrap().modal.as_ref().unwrap();
        let d = &out.differences[0];
        assert_eq!((d.a, d.b), (ModelKind::Rigid, ModelKind::Flexible));
        println!(
            "stiffness x {factor:e}: {} modes kept ({:.2?} Hz), largest swing-angle difference \
             rigid - flexible {:.3e} deg",
            kept.kept_frequencies_hz.len(),
            kept.kept_frequencies_hz,
            d.theta_deg.value,
        );
        rows.push((kept.kept_frequencies_hz.len(), d.theta_deg.value, factor));
    }
    assert!(
        rows[0].0 == 5 && rows.iter().all(|r| r.0 == rows[0].0),
        "{rows:?}"
    );
    // The flexible frame really changes the swing; then the difference falls with the
    // compliance (as 1/factor, to within a factor 3).
    assert!(rows[0].1 > 0.1, "{rows:?}");
    for w in rows.windows(2) {
        let ratio = w[1].2 / w[0].2;
        assert!(w[1].1 < 3.0 * w[0].1 / ratio, "{rows:?}");
    }
    assert!(rows[2].1 < 1e-3, "{rows:?}");
}

// ---------------------------------------------------------------- convergence

#[test]
fn flexible_ride_converges_with_the_tolerance() {
    let red = coarse_reduced();
    let run = |tol: f64| ride(&red, vec![ModelKind::Flexible], short_ride(), tol, 15.0);
    let (r6, r8, r10) = (run(1e-6), run(1e-8), run(1e-10));
    let (t6, t8) = (theta_difference(&r6, &r10), theta_difference(&r8, &r10));
    let (f6, f8) = (frame_difference(&r6, &r10), frame_difference(&r8, &r10));
    println!(
        "flexible, against tol 1e-10: theta {t6:.2e} / {t8:.2e} rad, frame {f6:.2e} / {f8:.2e} \
         m at tol 1e-6 / 1e-8 (dynamic part of the deflection up to {:.2e} m)",
        dynamic_part(&r10)
    );
    assert!(t6 < 1e-3 && f6 < 1e-5, "{t6:e} {f6:e}");
    assert!(
        t8 < t6 / 20.0 && f8 < f6 / 20.0,
        "{t6:e} {t8:e} {f6:e} {f8:e}"
    );
}

#[test]
fn dop853_and_dormand_prince_agree_on_the_flexible_ride() {
    // The flexible ride's default pair (DOP853, order 8) against Dormand-Prince 5(4), an
    // independent method and implementation: at a tight tolerance both converge to the same
    // ride, and at the default tolerance DOP853's differs from it at the tolerance's level.
    let red = coarse_reduced();
    let run = |method: AdaptiveMethod, tolerance: f64| {
        let integrator = IntegratorChoice::AdaptiveWith { method, tolerance };
        ride_with(
            &red,
            vec![ModelKind::Flexible],
            short_ride(),
            integrator,
            15.0,
        )
    };
    let reference = run(AdaptiveMethod::DormandPrince54, 1e-11);
    let tight = run(AdaptiveMethod::Dop853, 1e-11);
    let default = ride(&red, vec![ModelKind::Flexible], short_ride(), 1e-8, 15.0);
    let dopri5 = run(AdaptiveMethod::DormandPrince54, 1e-8);
    let method = |o: &RideOutcome| o.runs[0].solver.method.clone();
    assert!(
        method(&default).starts_with("dop853"),
        "{}",
        method(&default)
    );
    assert!(method(&reference).starts_with("dormand-prince-5(4)"));
    let evaluations = |o: &RideOutcome| o.runs[0].solver.stats.rhs_evaluations;
    let rows = [
        ("DOP853 1e-11", &tight),
        ("DOP853 1e-8", &default),
        ("DOPRI5 1e-8", &dopri5),
    ]
    .map(|(name, o)| {
        let (t, f) = (
            theta_difference(o, &reference),
            frame_difference(o, &reference),
        );
        println!(
            "{name}: {} evaluations, against Dormand-Prince 5(4) at 1e-11 ({} evaluations): \
                 theta {t:.2e} rad, frame {f:.2e} m",
            evaluations(o),
            evaluations(&reference)
        );
        (t, f)
    });
    // Measured: 2.4e-11 rad and 5.3e-11 m at 1e-11; 1.1e-8 rad and 1.5e-8 m at 1e-8
    // (Dormand-Prince 5(4) at 1e-8: 4.7e-9 rad, 4.0e-8 m).
    assert!(rows[0].0 < 1e-9 && rows[0].1 < 3e-10, "{rows:?}");
    assert!(rows[1].0 < 1e-7 && rows[1].1 < 1e-7, "{rows:?}");
    assert!(evaluations(&default) < evaluations(&dopri5));
}

/// Largest frame and swing differences of the flexible ride at each of `cutoffs` from the ride
/// at `reference_hz`, with the reference's dynamic part of the deflection.
fn cutoff_study(
    red: &ReducedModel,
    sequence: &RideSequence,
    cutoffs: &[f64],
    reference_hz: f64,
) -> (Vec<(usize, f64, f64)>, f64) {
    let run = |cutoff: f64| {
        ride(
            red,
            vec![ModelKind::Flexible],
            sequence.clone(),
            1e-9,
            cutoff,
        )
    };
    let reference = run(reference_hz);
    let modes = |o: &RideOutcome| {
        let info = o.frame.as_ref().unwrap().modal.as_ref().unwrap();
        info.kept_frequencies_hz.len()
    };
    println!(
        "reference: {} modes up to {reference_hz} Hz",
        modes(&reference)
    );
    let rows = cutoffs
        .iter()
        .map(|&cutoff| {
            let out = run(cutoff);
            let row = (
                modes(&out),
                frame_difference(&out, &reference),
                theta_difference(&out, &reference),
            );
            println!(
                "{} modes (cutoff {cutoff} Hz): frame {:.3e} m, theta {:.3e} rad",
                row.0, row.1, row.2
            );
            row
        })
        .collect();
    (rows, dynamic_part(&reference))
}

#[test]
fn flexible_ride_converges_with_the_modal_cutoff() {
    // With the static correction, the quasi-static deflection is exact at any cutoff; what the
    // cutoff leaves out is the dynamic response of the higher modes, which falls as more modes
    // are kept.
    let red = coarse_reduced();
    let (rows, dynamic) = cutoff_study(&red, &short_ride(), &[7.5, 15.3, 30.0], 60.0);
    println!("dynamic part of the reference deflection {dynamic:.3e} m");
    assert!(
        dynamic > 1e-4,
        "the ride must excite the frame: {dynamic:e} m"
    );
    for w in rows.windows(2) {
        assert!(w[1].1 < w[0].1 && w[1].2 < w[0].2, "{rows:?}");
    }
    // Measured: 3.6 mm with 1 or 10 modes (the spin-up step at t = 0 rings the in-plane modes
    // of 16-30 Hz), 0.029 mm with 22, against a dynamic part of 2.2 mm.
    assert!(rows[2].1 < 0.02 * dynamic, "{rows:?} {dynamic:e}");
    assert!(rows[2].1 < rows[1].1 / 30.0, "{rows:?}");
}

#[test]
#[ignore = "heavy: run with --release -- --ignored"]
fn default_wheel_flexible_ride_converges_with_the_modal_cutoff() {
    // The shipped default: Craig-Bampton with 20 modes, the consistent 180 s sequence.
    let model = generate(&EnterpriseConfig::default()).unwrap();
    let frame = Frame::prepare(&model, &FrameOptions::default()).unwrap();
    let reduction = frame.reduce(Method::CraigBampton { modes: 20 }).unwrap();
    let red = ReducedModel::new(&frame, &reduction, None, None).unwrap();
    let seq = RideSequence::builtin("consistent").unwrap();
    let (rows, dynamic) = cutoff_study(&red, &seq, &[8.0, 15.0, 30.0], 60.0);
    println!("dynamic part of the reference deflection {dynamic:.3e} m");
    for w in rows.windows(2) {
        assert!(w[1].1 < w[0].1 && w[1].2 < w[0].2, "{rows:?}");
    }
    // Measured (tolerance 1e-9, undamped hinges): 2.6 mm / 0.29 rad with 1 mode, 0.74 mm /
    // 5e-3 rad with the default 10 (15 Hz; the undamped swing carries the difference into the
    // hinge loads), 8e-9 m / 8e-9 rad with 41 (30 Hz), against a dynamic part of 0.43 mm.
    assert!(rows[2].1 < 1e-4 * dynamic, "{rows:?} {dynamic:e}");
    assert!(rows[2].1 < 1e-3 * rows[1].1, "{rows:?}");
}

#[test]
#[ignore = "heavy: run with --release -- --ignored"]
fn default_wheel_size_of_the_elastic_coupling_terms() {
    // The model leaves out parts of the Coriolis, Euler and centrifugal terms of the elastic
    // motion (the members' rotary inertia, their share on the static correction). Their whole
    // size, measured: the default wheel's ride with and without them.
    let model = generate(&EnterpriseConfig::default()).unwrap();
    let frame = Frame::prepare(&model, &FrameOptions::default()).unwrap();
    let reduction = frame.reduce(Method::CraigBampton { modes: 20 }).unwrap();
    let red = ReducedModel::new(&frame, &reduction, None, None).unwrap();
    let params = RideParameters {
        hinge_damping_ratio: 0.238,
        ..params_for(&red, 0.0)
    };
    let options = ModalOptions {
        cutoff_hz: 15.0,
        damping_ratio: 0.1,
    };
    let seq = RideSequence::builtin("consistent").unwrap();
    let times = sample_times(180.0, 20.0, 10_000).unwrap();
    let run = |m: &FlexibleRide| {
        let sol = simulate(m, &seq, &Dopri5::new(1e-9, 1e-9).unwrap()).unwrap();
        let (mut u, mut theta) = (Vec::new(), Vec::new());
        let mut y = vec![0.0; m.state_len()];
        for &t in &times {
            sol.trajectory.state_at(t, &mut y);
            let f = m.frame_output(&seq.drive(t), &y).unwrap();
            u.push(f.displacement_m);
            theta.push((0..20).map(|k| y[2 * k]).collect::<Vec<f64>>());
        }
        (u, theta)
    };
    let full = flexible_model(&red, &params, options);
    let supports = select_supports(&red.supports, &["bearing".into()], FILE).unwrap();
    let supported = SupportedFrame::new(&red, &supports, &params, FILE).unwrap();
    let bare = ModalFrame::new(&red, &supported, &options, FILE)
        .unwrap()
        .without_elastic_coupling();
    let bare = FlexibleRide::new(&params, &GondolaBody::default(), bare, FILE.into()).unwrap();
    let (u1, t1) = run(&full);
    let (u0, t0) = run(&bare);
    let du = u1
        .iter()
        .zip(&u0)
        .flat_map(|(a, b)| a.iter().zip(b))
        .flat_map(|(a, b)| (0..3).map(move |c| (a[c] - b[c]).abs()))
        .fold(0.0, f64::max);
    let dt = t1
        .iter()
        .zip(&t0)
        .flat_map(|(a, b)| a.iter().zip(b).map(|(x, y)| (x - y).abs()))
        .fold(0.0, f64::max);
    let umax = u1
        .iter()
        .flatten()
        .flatten()
        .fold(0.0f64, |a, v| a.max(v.abs()));
    println!(
        "elastic coupling terms (Coriolis, Euler, centrifugal softening), default wheel, \
         consistent sequence, hinge damping 0.238: deflection changes by up to {:.4} mm of \
         {:.3} mm, swing by {:.2e} deg",
        du * 1e3,
        umax * 1e3,
        dt.to_degrees()
    );
    // They are of order (Omega / omega_1)^2 = 2e-3 of the elastic forces: small, not zero.
    assert!(du > 0.0 && du < 0.01 * umax, "{du:e} {umax:e}");
}
