//! Ride simulator: the "done when" items, end to end through the public API and the CLI.

mod support;

use support::theta_difference;

use std::path::Path;
use std::process::Command;

use enterprise_modal::sim::closed_form;
use enterprise_modal::sim::dopri5::Dopri5;
use enterprise_modal::sim::equilibrium::EquilibriumModel;
use enterprise_modal::sim::extremes::window_extremes;
use enterprise_modal::sim::gondola::GondolaBody;
use enterprise_modal::sim::ride::{RideSolution, sample_times, simulate};
use enterprise_modal::sim::rk4::Rk4;
use enterprise_modal::sim::sequence::{AxisSpec, SequenceSpec};
use enterprise_modal::sim::{
    AdaptiveMethod, Drive, EquationForm, GondolaOutput, HingeLoads, IntegratorChoice, ModelKind,
    PointMassGondolas, RideModel, RideOutcome, RideParameters, RideRequest, RideSequence,
    simulate_ride,
};

fn hz(rad_s: f64) -> f64 {
    rad_s / std::f64::consts::TAU
}

fn paper() -> RideSequence {
    RideSequence::builtin("paper").unwrap()
}

fn run(model: &PointMassGondolas, seq: &RideSequence, tol: f64) -> RideSolution {
    simulate(model, seq, &Dopri5::new(tol, tol).unwrap()).unwrap()
}

/// Largest |theta_a - theta_b| (rad) over all gondolas at `times`.
fn max_theta_difference(a: &RideSolution, b: &RideSolution, times: &[f64]) -> f64 {
    let n = a.trajectory.dim();
    let (mut ya, mut yb) = (vec![0.0; n], vec![0.0; n]);
    let mut worst: f64 = 0.0;
    for &t in times {
        a.trajectory.state_at(t, &mut ya);
        b.trajectory.state_at(t, &mut yb);
        for k in (0..n).step_by(2) {
            worst = worst.max((ya[k] - yb[k]).abs());
        }
    }
    worst
}

// ---------------------------------------------------------------- steady-state numbers

#[test]
fn steady_state_numbers_of_the_paper() {
    let p = RideParameters::default();
    let m = EquilibriumModel::new(&p, p.omega_rad_s);
    // Arm horizontal: theta_eq = 63.5 deg (this fixes R/L = 7.345), omega_n = 0.740 Hz, Gz = 2.24.
    assert!((p.r_m / p.l_m - 7.345).abs() < 0.001);
    let s = m.state(0.0, 0.0).unwrap();
    assert_eq!(format!("{:.1}", s.theta_rad.to_degrees()), "63.5");
    assert_eq!(format!("{:.3}", hz(s.omega_n_rad_s)), "0.740");
    assert_eq!(format!("{:.2}", s.g_force[2]), "2.24");

    let sweep = |psi_deg: f64| {
        let (mut w, mut g) = ([f64::MAX, f64::MIN], [f64::MAX, f64::MIN]);
        let mut theta = [f64::MAX, f64::MIN];
        for i in 0..=3600 {
            let st = m
                .state(psi_deg.to_radians(), (i as f64 / 10.0).to_radians())
                .unwrap();
            let f = hz(st.omega_n_rad_s);
            w = [w[0].min(f), w[1].max(f)];
            g = [g[0].min(st.g_force[2]), g[1].max(st.g_force[2])];
            let th = st.theta_rad.to_degrees();
            theta = [theta[0].min(th), theta[1].max(th)];
        }
        (theta, w, g)
    };
    // psi = 90 deg: theta_eq = 90 deg for all phi, omega_n 0.508-0.871 Hz, Gz 1.03-3.03.
    let (theta, w, g) = sweep(90.0);
    assert!(
        (theta[0] - 90.0).abs() < 1e-9 && (theta[1] - 90.0).abs() < 1e-9,
        "{theta:?}"
    );
    assert_eq!(format!("{:.3}-{:.3}", w[0], w[1]), "0.508-0.871");
    assert_eq!(format!("{:.2}-{:.2}", g[0], g[1]), "1.03-3.03");
    // psi = 76 deg (the ride's peak): omega_n 0.517-0.867 Hz, Gz 1.08-3.01.
    let (_, w, g) = sweep(76.0);
    assert_eq!(format!("{:.3}-{:.3}", w[0], w[1]), "0.517-0.867");
    assert_eq!(format!("{:.2}-{:.2}", g[0], g[1]), "1.08-3.01");
}

#[test]
fn equilibrium_g_force_of_eq_13_equals_the_kinematic_g_force_at_rest_in_equilibrium() {
    let p = RideParameters::default();
    let eq = EquilibriumModel::new(&p, p.omega_rad_s);
    let model = PointMassGondolas::new(&p, EquationForm::Kinematic).unwrap();
    for (psi_deg, phi_deg) in [
        (0.0, 10.0),
        (30.0, 100.0),
        (60.0, 200.0),
        (76.0, 300.0),
        (90.0, 45.0),
    ] {
        let (psi, phi) = (f64::to_radians(psi_deg), f64::to_radians(phi_deg));
        let st = eq.state(psi, phi).unwrap();
        let drive = Drive {
            psi,
            phi,
            phi_dot: p.omega_rad_s,
            ..Drive::default()
        };
        let wheel = model.chain().wheel(&drive);
        let out = model.gondola_output(&drive, &wheel, 0, st.theta_rad, 0.0, p.l_m);
        // In equilibrium the swing acceleration vanishes and the g-forces are eq. (13).
        assert!(
            out.theta_ddot_rad_s2.abs() < 1e-12,
            "{}",
            out.theta_ddot_rad_s2
        );
        for c in 0..3 {
            assert!(
                (out.g_force[c] - st.g_force[c]).abs() < 1e-12,
                "{psi_deg} {phi_deg} {c}"
            );
        }
    }
}

// ---------------------------------------------------------------- sequence integrals

#[test]
fn sequence_integrals() {
    let printed = paper();
    let (peak, _) = printed.peak_lift();
    assert_eq!(format!("{:.1}", peak.to_degrees()), "75.6");
    assert!((printed.final_drive().psi + 0.03).abs() < 1e-12);
    let consistent = RideSequence::builtin("consistent").unwrap();
    assert!((consistent.peak_lift().0 - peak).abs() < 1e-15);
    assert!(consistent.final_drive().psi.abs() < 1e-14);
    for s in [&printed, &consistent] {
        assert_eq!(s.upright_interval(), Some((60.0, 108.0)));
        assert!(s.final_drive().phi_dot.abs() < 1e-12);
    }
}

// ---------------------------------------------------------------- Jacobi integral

/// Gondolas started off equilibrium (a test-only wrapper around the model: the seam at work).
struct Perturbed(PointMassGondolas, f64);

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
        for (k, v) in y.iter_mut().enumerate() {
            *v += if k % 2 == 0 { self.1 } else { 0.3 };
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

fn constant_spin(duration_s: f64, omega: f64) -> RideSequence {
    let spec = SequenceSpec {
        name: "constant-spin".into(),
        description: "arm horizontal, constant spin (test)".into(),
        duration_s,
        spin: AxisSpec {
            initial_angle_rad: 0.0,
            initial_rate_rad_s: omega,
            steps: Some(vec![]),
            table: None,
        },
        lift: AxisSpec {
            initial_angle_rad: 0.0,
            initial_rate_rad_s: 0.0,
            steps: Some(vec![]),
            table: None,
        },
    };
    RideSequence::from_spec(spec, "test").unwrap()
}

#[test]
fn jacobi_integral_is_conserved_with_the_arm_horizontal_and_constant_spin() {
    // In the frame spinning with the wheel, J = L^2 thd^2 / 2 - Omega^2 (R + L sin th)^2 / 2
    // - g L cos th is constant (per unit mass): Coriolis forces do no work.
    let p = RideParameters::default();
    let omega = p.omega_rad_s;
    let seq = constant_spin(100.0, omega);
    let model = Perturbed(
        PointMassGondolas::new(&p, EquationForm::Kinematic).unwrap(),
        0.5,
    );
    let jacobi = |th: f64, thd: f64| {
        0.5 * p.l_m * p.l_m * thd * thd
            - 0.5 * omega * omega * (p.r_m + p.l_m * th.sin()).powi(2)
            - p.g_m_s2 * p.l_m * th.cos()
    };
    let scale = p.g_m_s2 * p.l_m;
    let times = sample_times(100.0, 50.0, 10_000).unwrap();
    let mut drift = Vec::new();
    for tol in [1e-7, 1e-10] {
        let sol = simulate(&model, &seq, &Dopri5::new(tol, tol).unwrap()).unwrap();
        let mut y = vec![0.0; 40];
        sol.trajectory.state_at(0.0, &mut y);
        let j0: Vec<f64> = (0..20).map(|k| jacobi(y[2 * k], y[2 * k + 1])).collect();
        let mut worst: f64 = 0.0;
        for &t in &times {
            sol.trajectory.state_at(t, &mut y);
            for k in 0..20 {
                worst = worst.max((jacobi(y[2 * k], y[2 * k + 1]) - j0[k]).abs() / scale);
            }
        }
        println!("Jacobi integral, tol {tol:e}: max relative drift over 100 s = {worst:.2e}");
        drift.push(worst);
    }
    // The swing is large (0.5 rad off equilibrium, 0.3 rad/s): J really varies term by term.
    // Each of the ~10^3 steps may add up to about tol to the relative error of J, so the drift
    // must stay below 1000 tol, and fall in proportion to the tolerance.
    assert!(drift[0] < 1000.0 * 1e-7, "{drift:?}");
    assert!(drift[1] < 1000.0 * 1e-10, "{drift:?}");
    assert!(drift[1] < drift[0] / 300.0, "{drift:?}");
}

// ---------------------------------------------------------------- convergence and methods

#[test]
fn solution_converges_with_tolerance() {
    let p = RideParameters::default();
    let model = PointMassGondolas::new(&p, EquationForm::ClosedForm).unwrap();
    let seq = paper();
    let times = sample_times(180.0, 10.0, 10_000).unwrap();
    let s6 = run(&model, &seq, 1e-6);
    let s8 = run(&model, &seq, 1e-8);
    let s10 = run(&model, &seq, 1e-10);
    let d6 = max_theta_difference(&s6, &s10, &times);
    let d8 = max_theta_difference(&s8, &s10, &times);
    println!(
        "max |theta(tol) - theta(1e-10)| over the ride: tol 1e-6 {d6:.2e} rad, 1e-8 {d8:.2e} rad"
    );
    // Results at tol and tol/100 agree to about the tolerance times the ride's error growth,
    // and the difference shrinks by well over a decade per two decades of tolerance.
    assert!(d6 < 1e-3, "{d6:e}");
    assert!(d8 < 2e-5, "{d8:e}");
    assert!(d8 < d6 / 20.0, "{d6:e} {d8:e}");
}

#[test]
fn kinematic_and_closed_form_equations_give_the_same_ride() {
    let p = RideParameters {
        hinge_damping_ratio: 0.05,
        ..RideParameters::default()
    };
    let seq = paper();
    let kin = run(
        &PointMassGondolas::new(&p, EquationForm::Kinematic).unwrap(),
        &seq,
        1e-9,
    );
    let closed = run(
        &PointMassGondolas::new(&p, EquationForm::ClosedForm).unwrap(),
        &seq,
        1e-9,
    );
    let times = sample_times(180.0, 5.0, 10_000).unwrap();
    let d = max_theta_difference(&kin, &closed, &times);
    println!("kinematic vs closed-form ride: max |dtheta| = {d:.2e} rad");
    assert!(d < 1e-7, "{d:e}");
}

#[test]
fn adaptive_and_fixed_step_agree() {
    let p = RideParameters::default();
    let model = PointMassGondolas::new(&p, EquationForm::ClosedForm).unwrap();
    let seq = paper();
    let adaptive = run(&model, &seq, 1e-10);
    let fixed = simulate(&model, &seq, &Rk4::new(0.005).unwrap()).unwrap();
    let times = sample_times(180.0, 10.0, 10_000).unwrap();
    let d = max_theta_difference(&adaptive, &fixed, &times);
    println!("Dormand-Prince 1e-10 vs RK4 h = 5 ms: max |dtheta| = {d:.2e} rad");
    // RK4's global error ~ t omega (h omega)^4 / 120 ~ 1e-5 rad here.
    assert!(d < 2e-5, "{d:e}");
}

#[test]
fn integration_restarts_exactly_at_every_discontinuity() {
    let p = RideParameters::default();
    let model = PointMassGondolas::new(&p, EquationForm::Kinematic).unwrap();
    let seq = paper();
    for sol in [
        run(&model, &seq, 1e-6),
        simulate(&model, &seq, &Rk4::new(0.3).unwrap()).unwrap(),
    ] {
        let starts = sol.trajectory.step_starts();
        for &t in seq.boundaries().iter().take(seq.boundaries().len() - 1) {
            assert!(starts.contains(&t), "no step starts at {t} s");
        }
        assert_eq!(sol.trajectory.span(), Some((0.0, 180.0)));
    }
}

// ---------------------------------------------------------------- g-forces

#[test]
fn lateral_g_force_is_zero_at_the_centre_of_mass_and_not_off_it() {
    let seq = paper();
    let times = sample_times(180.0, 10.0, 10_000).unwrap();
    let gy_range = |s_m: f64, zeta: f64| {
        let p = RideParameters {
            passenger_from_hinge_m: s_m,
            hinge_damping_ratio: zeta,
            ..RideParameters::default()
        };
        let model = PointMassGondolas::new(&p, EquationForm::Kinematic).unwrap();
        let sol = run(&model, &seq, 1e-8);
        let samples = sol.sample(&model, &seq, &times);
        let w = window_extremes(&model, &seq, &sol, &samples, 0.0, 180.0);
        (w.gy.min.value, w.gy.max.value, sol, samples, p)
    };
    let (lo, hi, ..) = gy_range(0.994, 0.0);
    assert!(lo.abs() < 1e-12 && hi.abs() < 1e-12, "{lo} {hi}");
    let (lo, hi, ..) = gy_range(0.5, 0.0);
    println!("Gy at 0.5 m from the hinge, undamped: {lo:.3} to {hi:.3}");
    assert!(hi - lo > 0.05, "{lo} {hi}");
    // With hinge damping, Gy at the centre of mass is the damping torque: -c thd / (m L g).
    let (_, _, sol, samples, p) = gy_range(0.994, 0.1);
    let c = p.hinge_damping_n_m_s_per_rad();
    let g0 = &samples.gondolas[0];
    for i in (0..times.len()).step_by(37) {
        let expect = -c * g0.theta_dot_rad_s[i] / (p.m_kg * p.l_m * p.g_m_s2);
        assert!((g0.g_force[1][i] - expect).abs() < 1e-12);
    }
    drop(sol);
}

#[test]
fn dynamic_g_forces_at_the_centre_of_mass_match_the_errata_closed_forms_along_the_ride() {
    let p = RideParameters::default();
    let model = PointMassGondolas::new(&p, EquationForm::Kinematic).unwrap();
    let seq = paper();
    let sol = run(&model, &seq, 1e-8);
    let times = sample_times(180.0, 2.0, 10_000).unwrap();
    let samples = sol.sample(&model, &seq, &times);
    let mut worst: f64 = 0.0;
    for (i, d) in samples.drive.iter().enumerate() {
        for k in [0, 7, 13] {
            let g = &samples.gondolas[k];
            let dk = Drive {
                phi: d.phi + p.gondola_offset_rad(k),
                ..*d
            };
            let cf = closed_form::g_force_at_centre_of_mass(
                &p,
                &dk,
                g.theta_rad[i],
                g.theta_dot_rad_s[i],
                g.theta_ddot_rad_s2[i],
            );
            for (c, value) in cf.iter().enumerate() {
                worst = worst.max((value - g.g_force[c][i]).abs());
            }
        }
    }
    assert!(worst < 1e-12, "{worst:e}");
}

#[test]
fn swing_follows_the_equilibrium_during_the_slow_spin_up() {
    let p = RideParameters::default();
    let model = PointMassGondolas::new(&p, EquationForm::Kinematic).unwrap();
    let seq = paper();
    let sol = run(&model, &seq, 1e-8);
    let mut y = vec![0.0; 40];
    sol.trajectory.state_at(25.0, &mut y);
    for k in 0..20 {
        assert!(
            (y[2 * k].to_degrees() - 63.5).abs() < 1.0,
            "gondola {k}: {}",
            y[2 * k].to_degrees()
        );
    }
}

#[test]
fn parallel_sampling_equals_serial_sampling() {
    let p = RideParameters::default();
    let model = PointMassGondolas::new(&p, EquationForm::ClosedForm).unwrap();
    let seq = paper();
    let sol = run(&model, &seq, 1e-6);
    let times = sample_times(180.0, 3.0, 10_000).unwrap();
    let serial = sol.sample(&model, &seq, &times);
    for threads in [1, 2, 3, 7] {
        assert_eq!(
            sol.sample_parallel(&model, &seq, &times, threads),
            serial,
            "{threads} threads"
        );
    }
}

#[test]
fn extremes_do_not_depend_on_the_output_rate() {
    let p = RideParameters {
        passenger_from_hinge_m: 0.5,
        ..RideParameters::default()
    };
    let model = PointMassGondolas::new(&p, EquationForm::ClosedForm).unwrap();
    let seq = paper();
    let sol = run(&model, &seq, 1e-8);
    let w = |rate: f64, window: (f64, f64)| {
        let times = sample_times(180.0, rate, 100_000).unwrap();
        let samples = sol.sample(&model, &seq, &times);
        window_extremes(&model, &seq, &sol, &samples, window.0, window.1)
    };
    for window in [(0.0, 180.0), (60.0, 108.0)] {
        let (a, b) = (w(7.0, window), w(40.0, window));
        for (ra, rb) in [
            (a.theta_deg, b.theta_deg),
            (a.gx, b.gx),
            (a.gy, b.gy),
            (a.gz, b.gz),
        ] {
            for (x, y) in [(ra.max, rb.max), (ra.min, rb.min)] {
                assert!(
                    (x.value - y.value).abs() < 1e-6,
                    "{window:?}: {x:?} vs {y:?}"
                );
            }
        }
    }
}

// ---------------------------------------------------------------- CLI

/// The analytical ride of the paper's sequence through `simulate_ride` with `integrator`.
fn analytical_ride(integrator: IntegratorChoice) -> RideOutcome {
    let request = RideRequest {
        sequence: paper(),
        params: RideParameters::default(),
        gondola: GondolaBody::default(),
        models: vec![ModelKind::Analytical],
        equation: EquationForm::ClosedForm,
        integrator,
        output_rate_hz: 20.0,
        frame: None,
    };
    simulate_ride(&request).unwrap()
}

#[test]
fn analytical_ride_defaults_to_dop853_and_is_more_accurate_per_evaluation() {
    // The default pair of the analytical model (DOP853) at the default tolerance against
    // Dormand-Prince 5(4), an independent method and implementation, at 1e-11: it must be
    // closer to it than Dormand-Prince 5(4) at the same tolerance, in fewer evaluations.
    // Measured: swing angle 2.6e-7 against 1.7e-6 rad, 17,603 against 35,976 evaluations.
    let reference = analytical_ride(IntegratorChoice::AdaptiveWith {
        method: AdaptiveMethod::DormandPrince54,
        tolerance: 1e-11,
    });
    let default = analytical_ride(IntegratorChoice::Adaptive { tolerance: 1e-8 });
    let dopri5 = analytical_ride(IntegratorChoice::AdaptiveWith {
        method: AdaptiveMethod::DormandPrince54,
        tolerance: 1e-8,
    });
    let solver = |o: &RideOutcome| o.runs[0].solver.clone();
    assert!(
        solver(&default).method.starts_with("dop853"),
        "{:?}",
        solver(&default)
    );
    let (e853, e54) = (
        theta_difference(&default, &reference),
        theta_difference(&dopri5, &reference),
    );
    let (n853, n54) = (
        solver(&default).stats.rhs_evaluations,
        solver(&dopri5).stats.rhs_evaluations,
    );
    println!("theta error {e853:.2e} / {e54:.2e} rad in {n853} / {n54} evaluations");
    assert!(e853 < 0.5 * e54 && e853 < 1e-6, "{e853:e} {e54:e}");
    assert!(n853 < n54, "{n853} {n54}");
}

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_enterprise-modal"))
}

fn read_json(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

#[test]
fn cli_simulate_writes_the_report() {
    let dir = tempfile::tempdir().unwrap();
    let out = bin()
        .args([
            "simulate",
            "--sequence",
            "consistent",
            "--output-rate-hz",
            "5",
            "--passenger-m",
            "0.5",
            "--out",
        ])
        .arg(dir.path())
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        stdout.contains("consistent") && stdout.contains("Gz"),
        "{stdout}"
    );
    for f in [
        "ride.csv",
        "ride.json",
        "fig04-sequence.svg",
        "fig14-swing.svg",
        "fig15-g-forces.svg",
    ] {
        assert!(dir.path().join(f).is_file(), "{f} missing");
    }
    let csv = std::fs::read_to_string(dir.path().join("ride.csv")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(header.len(), 3 + 5 * 20);
    assert_eq!(
        &header[..8],
        &[
            "t_s",
            "psi_deg",
            "phi_deg",
            "theta_0_deg",
            "thetadot_0_deg_s",
            "gx_0",
            "gy_0",
            "gz_0"
        ]
    );
    assert_eq!(header[102], "gz_19");
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), 901);
    assert!(rows.iter().all(|r| r.len() == 103));
    assert_eq!(rows[900][0], 180.0);
    assert!(
        rows[900][1].abs() < 1e-6,
        "consistent sequence ends at psi = 0"
    );
    let j = read_json(&dir.path().join("ride.json"));
    assert_eq!(j["schema"], "enterprise-modal/ride/v2");
    assert_eq!(j["model"], "analytical");
    assert_eq!(j["models"].as_array().unwrap().len(), 1);
    assert_eq!(j["sequence"]["name"], "consistent");
    assert_eq!(j["sequence"]["returns_to_zero_lift"], true);
    for key in [
        "R_m",
        "L_m",
        "D_m",
        "H_m",
        "m_kg",
        "g_m_s2",
        "hinge_damping_ratio",
        "passenger_from_hinge_m",
    ] {
        assert!(j["parameters"][key].is_number(), "parameters.{key}");
    }
    assert_eq!(
        j["passenger_point"]["analytical_distance_from_hinge_m"],
        0.5
    );
    for window in ["ride", "upright"] {
        for q in ["theta_deg", "gx", "gy", "gz"] {
            let r = &j["extremes"][window][q];
            assert!(r["min"]["value"].as_f64().unwrap() <= r["max"]["value"].as_f64().unwrap());
        }
    }
    assert_eq!(j["extremes"]["upright"]["start_s"], 60.0);
    // Off the centre of mass the lateral g-force is not zero.
    assert!(
        j["extremes"]["ride"]["gy"]["max"]["value"]
            .as_f64()
            .unwrap()
            > 0.01
    );
}

/// `--integrator` picks the pair for every model: the rigid model (DOP853 on its own) runs
/// with Dormand-Prince 5(4) when asked, and both agree on the swing to far better than the
/// CSV's 1e-6 deg resolution allows them to differ by much.
#[test]
fn cli_integrator_flag_chooses_the_pair() {
    let ride = |integrator: &str| {
        let dir = tempfile::tempdir().unwrap();
        let out = bin()
            .args([
                "simulate",
                "--model",
                "rigid",
                "--sequence",
                "consistent",
                "--output-rate-hz",
                "2",
                "--integrator",
                integrator,
                "--out",
            ])
            .arg(dir.path())
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let j = read_json(&dir.path().join("ride.json"));
        let solver = j["models"][0]["solver"].clone();
        let csv = std::fs::read_to_string(dir.path().join("ride.csv")).unwrap();
        let theta0: Vec<f64> = csv
            .lines()
            .skip(1)
            .map(|l| l.split(',').nth(3).unwrap().parse().unwrap())
            .collect();
        (solver, theta0)
    };
    let (auto, theta_auto) = ride("auto");
    let (dopri, theta_dopri) = ride("dopri5");
    let (dop853, _) = ride("dop853");
    let method = |s: &serde_json::Value| s["method"].as_str().unwrap().to_string();
    assert!(method(&auto).starts_with("dop853"), "{auto}");
    assert!(method(&dop853).starts_with("dop853"), "{dop853}");
    assert!(method(&dopri).starts_with("dormand-prince-5"), "{dopri}");
    let evaluations = |s: &serde_json::Value| s["rhs_evaluations"].as_u64().unwrap();
    assert!(evaluations(&dopri) > evaluations(&auto), "{dopri} {auto}");
    assert_eq!(theta_auto.len(), theta_dopri.len());
    let largest = theta_auto
        .iter()
        .zip(&theta_dopri)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert!(largest < 1e-3, "swing differs by {largest} deg");
    let refused = bin()
        .args([
            "simulate",
            "--integrator",
            "dop853",
            "--fixed-step-s",
            "0.01",
        ])
        .args(["--out", "/nonexistent-never-written"])
        .output()
        .unwrap();
    assert_eq!(refused.status.code(), Some(2));
}

#[test]
fn cli_equilibrium_writes_its_report() {
    let dir = tempfile::tempdir().unwrap();
    let out = bin()
        .args([
            "equilibrium",
            "--lift",
            "0,30,60,76,90",
            "--spin-steps",
            "72",
            "--out",
        ])
        .arg(dir.path())
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(stdout.contains("0.740"), "{stdout}");
    for f in [
        "equilibrium.csv",
        "equilibrium.json",
        "fig05-theta-eq.svg",
        "fig06-natural-frequency.svg",
        "fig07-gz-eq.svg",
    ] {
        assert!(dir.path().join(f).is_file(), "{f} missing");
    }
    let csv = std::fs::read_to_string(dir.path().join("equilibrium.csv")).unwrap();
    assert!(csv.starts_with(
        "psi_deg,phi_deg,theta_eq_deg,omega_n_hz,omega_n_over_omega_0,gx_eq,gy_eq,gz_eq\n"
    ));
    assert_eq!(csv.lines().count(), 1 + 5 * 73);
    let j = read_json(&dir.path().join("equilibrium.json"));
    assert_eq!(j["schema"], "enterprise-modal/equilibrium/v1");
    let upright = &j["lifts"][4];
    assert_eq!(upright["psi_deg"], 90.0);
    assert!((upright["omega_n_hz"][0].as_f64().unwrap() - 0.508).abs() < 5e-4);
}

#[test]
fn cli_bad_input_exits_with_2_and_names_it() {
    let dir = tempfile::tempdir().unwrap();
    let out = bin()
        .args(["simulate", "--sequence", "no-such-sequence.toml", "--out"])
        .arg(dir.path())
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("no-such-sequence.toml"));

    let params = dir.path().join("bad.toml");
    let text =
        enterprise_modal::sim::params::DEFAULT_PARAMETERS_TOML.replace("L_m = 0.994", "L_m = -0.5");
    std::fs::write(&params, text).unwrap();
    for cmd in ["simulate", "equilibrium"] {
        let out = bin()
            .args([cmd, "--params"])
            .arg(&params)
            .arg("--out")
            .arg(dir.path())
            .output()
            .unwrap();
        assert_eq!(out.status.code(), Some(2), "{cmd}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(
            err.contains("bad.toml") && err.contains("L_m") && err.contains("line"),
            "{err}"
        );
    }

    let seq = dir.path().join("seq.toml");
    let text = enterprise_modal::sim::sequence::PAPER_SEQUENCE_TOML
        .replace("end_s = 27.0", "end_s = 20.0");
    std::fs::write(&seq, text).unwrap();
    let out = bin()
        .args(["simulate", "--sequence"])
        .arg(&seq)
        .arg("--out")
        .arg(dir.path())
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("end_s"));

    for (flag, value) in [
        ("--passenger-m", "-1"),
        ("--output-rate-hz", "0"),
        ("--fixed-step-s", "-0.1"),
        ("--tolerance", "0"),
    ] {
        let out = bin()
            .args(["simulate", flag, value, "--out"])
            .arg(dir.path())
            .output()
            .unwrap();
        assert_eq!(out.status.code(), Some(2), "{flag} {value}");
        assert!(
            String::from_utf8_lossy(&out.stderr).contains(flag),
            "{flag}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
    let out = bin()
        .args(["equilibrium", "--lift", "0,abc", "--out"])
        .arg(dir.path())
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    // Nothing was written for the failed runs.
    assert!(!dir.path().join("ride.csv").exists());
}
