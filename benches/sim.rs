//! Ride-simulator benchmarks (release): `cargo bench --bench sim`.
//!
//! Times each phase of `simulate` for the 180 s ride with 20 gondolas and each model
//! (analytical, rigid multibody, flexible multibody on the default wheel reduced by
//! Craig-Bampton with 20 modes, as `reduce` writes it): right-hand side evaluations,
//! integration, sampling, the whole `simulate_ride` call, reading the reduced model and
//! writing the report. Figures are the median wall time and the least CPU time of repeated
//! runs; the machine may be shared, so treat them as preliminary. The whole-process figures of
//! the README come from timing the command itself.

use std::hint::black_box;
use std::time::{Duration, Instant};

use enterprise_modal::fe::enterprise::{EnterpriseConfig, generate};
use enterprise_modal::reduce::{Frame, FrameOptions, Method, ReducedModel};
use enterprise_modal::report::reduce::{read_reduced_model, write_reduced_model};
use enterprise_modal::report::ride::{ride_csv, write_ride_report};
use enterprise_modal::sim::dop853::Dop853;
use enterprise_modal::sim::dopri5::Dopri5;
use enterprise_modal::sim::equilibrium::equilibrium_sweep;
use enterprise_modal::sim::flexible::FlexibleRide;
use enterprise_modal::sim::frame_modes::{ModalFrame, ModalOptions};
use enterprise_modal::sim::gondola::GondolaBody;
use enterprise_modal::sim::ode::Integrator;
use enterprise_modal::sim::ride::{sample_times, simulate};
use enterprise_modal::sim::rigid::{HingeGeometry, RigidGondolas};
use enterprise_modal::sim::supported_frame::SupportedFrame;
use enterprise_modal::sim::{
    EquationForm, FrameRequest, IntegratorChoice, ModelKind, PointMassGondolas, RideModel,
    RideParameters, RideRequest, RideSequence, simulate_ride,
};

/// CPU time of this thread in ns (`clock_gettime(CLOCK_THREAD_CPUTIME_ID)`, Linux), so that
/// figures stay meaningful on a loaded machine; `None` elsewhere. (`/proc/thread-self/schedstat`
/// is only updated at scheduler ticks, too coarse for millisecond phases.)
#[cfg(target_os = "linux")]
fn thread_cpu_ns() -> Option<u64> {
    #[repr(C)]
    struct Timespec {
        tv_sec: i64,
        tv_nsec: i64,
    }
    unsafe extern "C" {
        fn clock_gettime(clock: i32, ts: *mut Timespec) -> i32;
    }
    const CLOCK_THREAD_CPUTIME_ID: i32 = 3;
    let mut ts = Timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: clock_gettime writes one timespec into the valid pointer we pass; libc is linked
    // by std on Linux, and `Timespec` matches `struct timespec` on 64-bit Linux.
    let rc = unsafe { clock_gettime(CLOCK_THREAD_CPUTIME_ID, &mut ts) };
    (rc == 0).then(|| ts.tv_sec as u64 * 1_000_000_000 + ts.tv_nsec as u64)
}

#[cfg(not(target_os = "linux"))]
fn thread_cpu_ns() -> Option<u64> {
    None
}

/// Median wall time and least CPU time of `reps` runs.
struct Timing {
    wall: Duration,
    cpu: Option<Duration>,
}

impl std::fmt::Display for Timing {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{:8.2} ms wall", ms(self.wall))?;
        if let Some(c) = self.cpu {
            write!(f, " {:8.2} ms cpu", ms(c))?;
        }
        Ok(())
    }
}

fn measure<T>(reps: usize, mut f: impl FnMut() -> T) -> Timing {
    let mut wall = Vec::with_capacity(reps);
    let mut cpu = Vec::with_capacity(reps);
    for _ in 0..reps {
        let c0 = thread_cpu_ns();
        let t = Instant::now();
        black_box(f());
        wall.push(t.elapsed());
        if let (Some(a), Some(b)) = (c0, thread_cpu_ns()) {
            cpu.push(Duration::from_nanos(b - a));
        }
    }
    wall.sort();
    cpu.sort();
    // Median wall time; the smallest CPU time (the run least disturbed by other processes).
    Timing {
        wall: wall[reps / 2],
        cpu: (cpu.len() == reps).then(|| cpu[0]),
    }
}

fn ms(d: Duration) -> f64 {
    d.as_secs_f64() * 1e3
}

/// Time per gondola of one right-hand side evaluation of `model`.
fn rhs(name: &str, model: &dyn RideModel, sequence: &RideSequence) {
    let drive = sequence.drive(70.3);
    let y = model.initial_state(&sequence.drive(0.0)).expect("state");
    let mut dy = vec![0.0; y.len()];
    let n = 5_000;
    let t = measure(7, || {
        for _ in 0..n {
            model.derivative(black_box(&drive), black_box(&y), &mut dy);
        }
        dy[1]
    });
    let per = |d: Duration| d.as_secs_f64() * 1e9 / n as f64 / 20.0;
    println!(
        "rhs {name:<24}: {:8.1} ns wall, {:8.1} ns cpu per gondola",
        per(t.wall),
        t.cpu.map_or(f64::NAN, per)
    );
}

fn request(models: Vec<ModelKind>, frame: Option<FrameRequest>) -> RideRequest {
    RideRequest {
        sequence: RideSequence::builtin("consistent").expect("built-in sequence"),
        params: RideParameters::default(),
        gondola: GondolaBody::default(),
        models,
        equation: EquationForm::ClosedForm,
        integrator: IntegratorChoice::Adaptive { tolerance: 1e-8 },
        output_rate_hz: 20.0,
        frame,
    }
}

fn main() {
    let params = RideParameters::default();
    let sequence = RideSequence::builtin("consistent").expect("built-in sequence");
    let kin = PointMassGondolas::new(&params, EquationForm::Kinematic).expect("model");
    let closed = PointMassGondolas::new(&params, EquationForm::ClosedForm).expect("model");
    let rigid = RigidGondolas::new(
        &params,
        &GondolaBody::default(),
        &HingeGeometry::from_params(&params),
    )
    .expect("rigid");

    // The default wheel reduced (Craig-Bampton, 20 modes) as `reduce` writes it.
    let wheel = generate(&EnterpriseConfig::default()).expect("wheel");
    let frame = Frame::prepare(&wheel, &FrameOptions::default()).expect("frame");
    let reduction = frame
        .reduce(Method::CraigBampton { modes: 20 })
        .expect("reduce");
    let reduced = ReducedModel::new(&frame, &reduction, None, None).expect("reduced");
    let red_dir = tempfile::tempdir().expect("tempdir");
    write_reduced_model(red_dir.path(), &reduced).expect("write reduced");
    let t = measure(5, || read_reduced_model(red_dir.path()).expect("read"));
    println!("read reduced.json + matrices ({} DOF): {t}", reduced.dim());
    let supported =
        || SupportedFrame::new(&reduced, &reduced.supports, &params, "bench").expect("supported");
    let t = measure(5, supported);
    println!("frame on its supports, checks, static influence: {t}");
    let options = ModalOptions {
        cutoff_hz: 15.0,
        damping_ratio: 0.1,
    };
    let sf = supported();
    let t = measure(5, || {
        ModalFrame::new(&reduced, &sf, &options, "bench").expect("modal")
    });
    println!("modal frame (eigen, projections, residual): {t}");
    let modal = ModalFrame::new(&reduced, &sf, &options, "bench").expect("modal");
    println!("  {} modes up to 15 Hz", modal.modes());
    let flexible =
        FlexibleRide::new(&params, &GondolaBody::default(), modal, "bench".into()).expect("flex");

    rhs("analytical kinematic", &kin, &sequence);
    rhs("analytical closed-form", &closed, &sequence);
    rhs("rigid", &rigid, &sequence);
    rhs("flexible (per gondola)", &flexible, &sequence);

    // Both pairs on every model: `simulate` uses Dormand-Prince 5(4) for the analytical
    // model and DOP853 for the rigid and flexible ones (`AdaptiveMethod::for_model`).
    let dopri5 = Dopri5::new(1e-8, 1e-8).expect("tolerance");
    let dop853 = Dop853::new(1e-8, 1e-8).expect("tolerance");
    let pairs: [(&str, &dyn Integrator); 2] = [("dopri5", &dopri5), ("dop853", &dop853)];
    let times = sample_times(180.0, 20.0, 1_000_000).expect("times");
    for (name, m) in [
        ("analytical", &closed as &(dyn RideModel + Sync)),
        ("rigid", &rigid),
        ("flexible", &flexible),
    ] {
        let reps = if name == "flexible" { 3 } else { 5 };
        for (pair, integrator) in pairs {
            let mut stats = (0, 0);
            let t = measure(reps, || {
                let s = simulate(m, &sequence, integrator).expect("ride");
                stats = (s.stats.accepted_steps, s.stats.rhs_evaluations);
                s
            });
            println!(
                "integrate {name:<10} {pair:<6} tol 1e-8 ({} steps, {} evaluations): {t}",
                stats.0, stats.1
            );
            let sol = simulate(m, &sequence, integrator).expect("ride");
            let t = measure(reps, || sol.sample(m, &sequence, &times));
            println!("  sample 20 Hz, one thread ({} samples): {t}", times.len());
        }
    }

    let frame_request = || FrameRequest {
        reduced: reduced.clone(),
        file: "bench".into(),
        supports: vec!["bearing".into()],
        cutoff_hz: 15.0,
        damping_ratio: 0.1,
    };
    let cases: [(&str, RideRequest); 3] = [
        ("analytical", request(vec![ModelKind::Analytical], None)),
        ("rigid", request(vec![ModelKind::Rigid], None)),
        (
            "flexible",
            request(vec![ModelKind::Flexible], Some(frame_request())),
        ),
    ];
    let dir = tempfile::tempdir().expect("tempdir");
    for (name, req) in &cases {
        let reps = if *name == "flexible" { 3 } else { 5 };
        let t = measure(reps, || simulate_ride(req).expect("ride"));
        println!("simulate_ride {name:<10}: {t}");
        let outcome = simulate_ride(req).expect("ride");
        let t = measure(reps, || ride_csv(&outcome.runs[0].samples));
        println!("  ride.csv formatting: {t}");
        let t = measure(reps, || {
            write_ride_report(dir.path(), &outcome, "bench").expect("report")
        });
        println!("  write the report (csv on a second thread, json, svg, frame files): {t}");
    }

    let lifts: Vec<f64> = [0.0f64, 30.0, 60.0, 76.0, 90.0]
        .iter()
        .map(|d| d.to_radians())
        .collect();
    let t = measure(5, || {
        equilibrium_sweep(&params, &lifts, 360).expect("sweep")
    });
    println!("equilibrium sweep (5 lifts x 361 spin angles): {t}");
}
