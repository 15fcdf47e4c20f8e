//! Ride-simulator benchmarks (release): `cargo bench --bench sim`.
//!
//! Times each phase of `simulate` for the paper's 180 s ride with 20 gondolas: right-hand side
//! evaluations (kinematic and closed-form), integration at several tolerances, sampling at the
//! output rate, extremes, the equilibrium series, CSV formatting and the whole report. Figures
//! are the median of repeated runs; the machine may be shared, so treat them as preliminary.

use std::hint::black_box;
use std::time::{Duration, Instant};

use enterprise_modal::fe::enterprise::{EnterpriseConfig, generate};
use enterprise_modal::reduce::{Frame, FrameOptions, Method, ReducedModel};
use enterprise_modal::report::reduce::{read_reduced_model, write_reduced_model};
use enterprise_modal::report::ride::{
    RideReport, SolverInfo, ride_csv, write_ride_csv, write_ride_report, write_ride_summary,
};
use enterprise_modal::report::ride_frame::write_frame_files;
use enterprise_modal::sim::dopri5::Dopri5;
use enterprise_modal::sim::equilibrium::equilibrium_sweep;
use enterprise_modal::sim::extremes::window_extremes;
use enterprise_modal::sim::frame_deflection::FrameDeflection;
use enterprise_modal::sim::ode::Integrator;
use enterprise_modal::sim::ride::{equilibrium_along_ride, sample_times, simulate};
use enterprise_modal::sim::rk4::Rk4;
use enterprise_modal::sim::{
    EquationForm, PointMassGondolas, RideModel, RideParameters, RideSequence,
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

fn main() {
    let params = RideParameters::default();
    let sequence = RideSequence::builtin("paper").expect("built-in sequence");
    let kin = PointMassGondolas::new(&params, EquationForm::Kinematic).expect("model");
    let closed = PointMassGondolas::new(&params, EquationForm::ClosedForm).expect("model");

    // Right-hand side: one call covers all 20 gondolas.
    let y: Vec<f64> = (0..40).map(|i| 0.5 + 0.01 * i as f64).collect();
    let mut dy = vec![0.0; 40];
    let drive = sequence.drive(70.3);
    for (name, m) in [("kinematic", &kin), ("closed-form", &closed)] {
        let n = 20_000;
        let t = measure(7, || {
            for _ in 0..n {
                m.derivative(black_box(&drive), black_box(&y), &mut dy);
            }
            dy[1]
        });
        let per = |d: Duration| d.as_secs_f64() * 1e9 / n as f64 / 20.0;
        println!(
            "rhs {name:<12}: {:6.1} ns wall, {:6.1} ns cpu per gondola",
            per(t.wall),
            t.cpu.map_or(f64::NAN, per)
        );
    }

    for (name, m) in [("kinematic", &kin), ("closed-form", &closed)] {
        for tol in [1e-6, 1e-7, 1e-8] {
            let dp = Dopri5::new(tol, tol).expect("tolerance");
            let mut steps = 0;
            let t = measure(5, || {
                let s = simulate(m, &sequence, &dp).expect("ride");
                steps = s.stats.accepted_steps;
                s
            });
            println!("integrate {name:<12} tol {tol:e} ({steps} steps): {t}");
        }
    }
    let rk4 = Rk4::new(0.01).expect("step");
    let t = measure(3, || simulate(&kin, &sequence, &rk4).expect("ride"));
    println!("integrate kinematic RK4 h = 0.01 s: {t}");

    let tol = 1e-8;
    let dp = Dopri5::new(tol, tol).expect("tolerance");
    let sol = simulate(&kin, &sequence, &dp).expect("ride");
    let times = sample_times(180.0, 20.0, 1_000_000).expect("times");
    let t = measure(5, || sol.sample(&kin, &sequence, &times));
    println!("sample 20 Hz ({} samples x 20 gondolas): {t}", times.len());
    let samples = sol.sample(&kin, &sequence, &times);
    let t = measure(5, || {
        (
            window_extremes(&kin, &sequence, &sol, &samples, 0.0, 180.0),
            window_extremes(&kin, &sequence, &sol, &samples, 60.0, 108.0),
        )
    });
    println!("extremes (ride + upright): {t}");
    let t = measure(5, || equilibrium_along_ride(&params, &sequence, 0, &times));
    println!("equilibrium along the ride ({} samples): {t}", times.len());
    let t = measure(5, || ride_csv(&samples));
    let bytes = ride_csv(&samples).len();
    println!("ride.csv formatting ({:.2} MB): {t}", bytes as f64 / 1e6);

    let values: Vec<f64> = (0..370_000)
        .map(|i| ((i as f64) * 0.7377).sin() * 97.3)
        .collect();
    let mut buf = Vec::with_capacity(8 << 20);
    let t = measure(5, || {
        buf.clear();
        for &v in &values {
            enterprise_modal::report::ride::push_fixed(&mut buf, v, 6);
            buf.push(b',');
        }
        buf.len()
    });
    println!("push_fixed x 370k: {t}");
    let t = measure(5, || {
        buf.clear();
        for &v in &values {
            use std::io::Write as _;
            let _ = write!(buf, "{v},");
        }
        buf.len()
    });
    println!("write! {{}} x 370k: {t}");

    let eq = equilibrium_along_ride(&params, &sequence, 0, &times);
    let dir = tempfile::tempdir().expect("tempdir");
    let report = RideReport {
        sequence: &sequence,
        params: &params,
        model: kin.name(),
        solver: SolverInfo {
            method: dp.name(),
            rtol: Some(tol),
            atol: Some(tol),
            fixed_step_s: None,
            segments: sol.segments,
            stats: sol.stats,
        },
        output_rate_hz: 20.0,
        samples: &samples,
        ride_extremes: window_extremes(&kin, &sequence, &sol, &samples, 0.0, 180.0),
        upright_extremes: Some(window_extremes(
            &kin, &sequence, &sol, &samples, 60.0, 108.0,
        )),
        equilibrium_times: &times,
        equilibrium: &eq,
        frame: None,
    };
    let t = measure(5, || {
        write_ride_report(dir.path(), &report).expect("report")
    });
    println!("write ride report (csv + json + 3 svg, incl. fsync): {t}");
    let t = measure(5, || write_ride_csv(dir.path(), &samples).expect("csv"));
    println!("  of which ride.csv (format + write + fsync): {t}");
    let t = measure(5, || {
        write_ride_summary(dir.path(), &report).expect("summary")
    });
    println!("  of which ride.json + 3 svg: {t}");

    let eqm = enterprise_modal::sim::EquilibriumModel::new(&params, params.omega_rad_s);
    let n = 10_000;
    let t = measure(5, || {
        let mut acc = 0.0;
        for i in 0..n {
            let x = i as f64 * 1e-4;
            acc += eqm
                .theta_eq(black_box(1.2 * x), black_box(6.0 * x))
                .expect("root");
        }
        acc
    });
    println!(
        "theta_eq (root isolation): {:.2} us wall, {:.2} us cpu per call",
        t.wall.as_secs_f64() * 1e6 / n as f64,
        t.cpu.map_or(f64::NAN, |c| c.as_secs_f64() * 1e6 / n as f64)
    );

    // The `simulate` pipeline as the CLI runs it (sampling on two threads, ride.csv on a
    // second thread while the main thread does the rest), into a temporary directory. The
    // critical path is the sum of each stage's slowest thread: on an idle two-core machine the
    // wall time is about that plus process start-up and the fsync of ride.csv.
    let mut paths = Vec::new();
    for _ in 0..5 {
        let cpu = || thread_cpu_ns().unwrap_or(0);
        let wall = Instant::now();
        let c0 = cpu();
        let seq = RideSequence::builtin("paper").expect("built-in sequence");
        let model = PointMassGondolas::new(&params, EquationForm::ClosedForm).expect("model");
        let sol =
            simulate(&model, &seq, &Dopri5::new(1e-8, 1e-8).expect("tolerance")).expect("ride");
        let c_integrate = cpu() - c0;
        let times = sample_times(180.0, 20.0, 1_000_000).expect("times");
        let chunk = times.len().div_ceil(2);
        let (parts, sample_cpu): (Vec<_>, Vec<u64>) = std::thread::scope(|scope| {
            let handles: Vec<_> = times
                .chunks(chunk)
                .map(|part| {
                    let (model, seq, sol) = (&model, &seq, &sol);
                    scope.spawn(move || {
                        let c = cpu();
                        let s = sol.sample(model, seq, part);
                        (s, cpu() - c)
                    })
                })
                .collect();
            handles
                .into_iter()
                .map(|h| h.join().expect("thread"))
                .unzip()
        });
        let samples = enterprise_modal::sim::ride::RideSamples::concat(parts);
        let c_sample = sample_cpu.into_iter().max().unwrap_or(0);
        let (c_csv, c_rest) = std::thread::scope(|scope| {
            let csv = scope.spawn(|| {
                let c = cpu();
                write_ride_csv(dir.path(), &samples).expect("csv");
                cpu() - c
            });
            let c = cpu();
            let ride = window_extremes(&model, &seq, &sol, &samples, 0.0, 180.0);
            let upright = window_extremes(&model, &seq, &sol, &samples, 60.0, 108.0);
            let eq_times: Vec<f64> = times.iter().copied().step_by(4).collect();
            let eq = equilibrium_along_ride(&params, &seq, 0, &eq_times);
            let report = RideReport {
                sequence: &seq,
                params: &params,
                model: model.name(),
                solver: SolverInfo {
                    method: "dormand-prince-5(4)".into(),
                    rtol: Some(1e-8),
                    atol: Some(1e-8),
                    fixed_step_s: None,
                    segments: sol.segments,
                    stats: sol.stats,
                },
                output_rate_hz: 20.0,
                samples: &samples,
                ride_extremes: ride,
                upright_extremes: Some(upright),
                equilibrium_times: &eq_times,
                equilibrium: &eq,
                frame: None,
            };
            write_ride_summary(dir.path(), &report).expect("summary");
            (csv.join().expect("thread"), cpu() - c)
        });
        let ms_of = |ns: u64| ns as f64 / 1e6;
        paths.push((
            ms_of(c_integrate) + ms_of(c_sample) + ms_of(c_csv.max(c_rest)),
            ms_of(c_integrate),
            ms_of(c_sample),
            ms_of(c_csv),
            ms_of(c_rest),
            ms(wall.elapsed()),
        ));
    }
    paths.sort_by(|a, b| a.0.total_cmp(&b.0));
    let p = paths[0];
    println!(
        "simulate pipeline, least critical path of 5: {:.1} ms cpu = integrate {:.1} + sample {:.1} \
         (2 threads, slowest) + max(ride.csv {:.1}, extremes + equilibrium + json + svg {:.1}); \
         wall {:.1} ms on this machine",
        p.0, p.1, p.2, p.3, p.4, p.5
    );

    let lifts: Vec<f64> = [0.0f64, 30.0, 60.0, 76.0, 90.0]
        .iter()
        .map(|d| d.to_radians())
        .collect();
    let t = measure(5, || {
        equilibrium_sweep(&params, &lifts, 360).expect("sweep")
    });
    println!("equilibrium sweep (5 lifts x 361 spin angles): {t}");

    // simulate --frame: the default wheel reduced (Craig-Bampton, 20 modes) as `reduce` writes
    // it, then read, factored and solved at every output sample of the paper's ride.
    let model = generate(&EnterpriseConfig::default()).expect("wheel");
    let frame = Frame::prepare(&model, &FrameOptions::default()).expect("frame");
    let reduction = frame
        .reduce(Method::CraigBampton { modes: 20 })
        .expect("reduce");
    let reduced = ReducedModel::new(&frame, &reduction, None, None).expect("reduced");
    let red_dir = tempfile::tempdir().expect("tempdir");
    write_reduced_model(red_dir.path(), &reduced).expect("write reduced");
    let t = measure(5, || read_reduced_model(red_dir.path()).expect("read"));
    println!(
        "frame: read reduced.json + matrices ({} DOF): {t}",
        reduced.dim()
    );
    let t = measure(5, || {
        FrameDeflection::new(&reduced, 20, "bench").expect("frame model")
    });
    println!("frame: supports, Cholesky, 72 influence solves: {t}");
    let fd = FrameDeflection::new(&reduced, 20, "bench").expect("frame model");
    let t = measure(5, || fd.along_ride(&params, &samples).expect("along ride"));
    println!(
        "frame: loads + deflection at {} samples: {t}",
        samples.time_s.len()
    );
    let series = fd.along_ride(&params, &samples).expect("along ride");
    let out = tempfile::tempdir().expect("tempdir");
    let t = measure(5, || {
        write_frame_files(out.path(), &fd, &series, "paper").expect("frame files")
    });
    println!("frame: frame.csv + frame-deflection.svg: {t}");
    let t = measure(5, || {
        let r = read_reduced_model(red_dir.path()).expect("read");
        let fd = FrameDeflection::new(&r, 20, "bench").expect("frame model");
        let s = fd.along_ride(&params, &samples).expect("along ride");
        write_frame_files(out.path(), &fd, &s, "paper").expect("frame files")
    });
    println!("frame: added by --frame in total (serial): {t}");
}
