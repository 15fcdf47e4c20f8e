//! FE benchmarks (release): the default 16,698-DOF Enterprise wheel.
//!
//! `cargo bench --bench fe` prints, for each step, the best and median wall time of several
//! repetitions on one core (faer is set to sequential), and the mean CPU time per run: generating the model, writing and
//! parsing the model file, numbering + pattern + parameter groups (`System::build`), filling K
//! and M, refilling K after a parameter change (the update loop), the 20 lowest modes
//! (shift-invert Lanczos with the Sturm check), post-processing, the static gravity solve and
//! writing the report with and without SVG views. The whole `modes --count 20` process and its
//! peak memory are measured separately with `/usr/bin/time -v` (see models/README.md).

use std::time::Instant;

use enterprise_modal::eigen::modal_analysis::{ModesRequest, ModesTarget, modal_analysis};
use enterprise_modal::eigen::{self, LanczosOptions};
use enterprise_modal::fe::enterprise::{EnterpriseConfig, generate, names};
use enterprise_modal::fe::model_file::{model_to_toml, parse_model};
use enterprise_modal::fe::{AssemblyOptions, System};
use enterprise_modal::report::fe::{ReportOptions, write_modes_report};

/// CPU time of this process (user + system), s, from /proc/self/stat on Linux (clock ticks
/// of 10 ms, the usual USER_HZ = 100); `None` elsewhere. On a shared machine the CPU time is
/// the fairer figure: wall time includes waiting for other processes.
fn cpu_time_s() -> Option<f64> {
    let stat = std::fs::read_to_string("/proc/self/stat").ok()?;
    let after = stat.rsplit_once(')')?.1;
    let fields: Vec<&str> = after.split_whitespace().collect();
    let utime: f64 = fields.get(11)?.parse().ok()?;
    let stime: f64 = fields.get(12)?.parse().ok()?;
    Some((utime + stime) / 100.0)
}

fn time<T>(label: &str, reps: usize, mut f: impl FnMut() -> T) -> T {
    let mut times = Vec::with_capacity(reps);
    let mut out = None;
    let cpu0 = cpu_time_s();
    for _ in 0..reps {
        let t = Instant::now();
        out = Some(f());
        times.push(t.elapsed().as_secs_f64());
    }
    let cpu = match (cpu0, cpu_time_s()) {
        (Some(a), Some(b)) => format!("cpu {:8.1} ms/run", (b - a) / reps as f64 * 1e3),
        _ => String::new(),
    };
    times.sort_by(f64::total_cmp);
    println!(
        "{label:<44} wall best {:8.1} ms  median {:8.1} ms  {cpu}  ({reps} runs)",
        times[0] * 1e3,
        times[reps / 2] * 1e3
    );
    out.expect("at least one repetition")
}

fn main() {
    faer::set_global_parallelism(faer::Par::Seq);
    let reps = std::env::var("FE_BENCH_REPS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(5);
    let model = time("generate the default wheel (in memory)", reps, || {
        generate(&EnterpriseConfig::default()).expect("generate")
    });
    let text = time("write the model file text", reps, || model_to_toml(&model));
    println!("  model file: {} bytes", text.len());
    let path = std::path::Path::new("enterprise-wheel.toml");
    time("parse + validate the model file", reps, || {
        parse_model(&text, path).expect("parse")
    });
    let mut system = time("System::build (numbering, pattern, groups)", reps, || {
        System::build(&model, &AssemblyOptions::default()).expect("build")
    });
    let s = system.stats();
    println!(
        "  {} nodes, {} nominal DOF, {} equations, {} nonzeros",
        s.nodes, s.nominal_dofs, s.equations, s.nonzeros
    );
    let (k, m) = time("fill K and M", reps, || (system.stiffness(), system.mass()));
    let mut values = vec![0.0; s.nonzeros];
    time("refill K after a parameter change", reps, || {
        system
            .set_parameter(names::BOOM_STIFFNESS, 1.01)
            .expect("parameter");
        system.fill_stiffness(&mut values);
    });
    let options = LanczosOptions::lowest(20).expect("options");
    let modes = time("20 lowest modes (shift-invert Lanczos)", reps, || {
        eigen::shift_invert_lanczos(k.as_ref(), m.as_ref(), &options).expect("modes")
    });
    println!(
        "  f1..f6 = {:?} Hz",
        &modes.frequencies_hz()[..6]
            .iter()
            .map(|f| (f * 1e4).round() / 1e4)
            .collect::<Vec<_>>()
    );
    let load = system.gravity_load(model.gravity_m_s2);
    time("static gravity solve", reps, || {
        eigen::static_solve(k.as_ref(), &load).expect("static")
    });
    let request = ModesRequest {
        target: ModesTarget::Lowest(20),
        static_gravity: true,
        ..ModesRequest::default()
    };
    let analysis = time("modal_analysis (build + 20 modes + static)", reps, || {
        modal_analysis(&model, &request).expect("analysis")
    });
    let dir = std::env::temp_dir().join(format!("fe-bench-{}", std::process::id()));
    time("write modes.json + modes.csv", reps, || {
        write_modes_report(
            &dir,
            &analysis,
            None,
            ReportOptions {
                plots: false,
                export_matrices: false,
            },
        )
        .expect("report")
    });
    time("write report with 21 SVG views", reps.min(3), || {
        write_modes_report(
            &dir,
            &analysis,
            None,
            ReportOptions {
                plots: true,
                export_matrices: false,
            },
        )
        .expect("report")
    });
    let _ = std::fs::remove_dir_all(&dir);
}
