//! Benchmark of the reduction of the default Enterprise wheel frame (release build, one core):
//! assembly of the free frame, Guyan, and Craig-Bampton with 20 and 40 fixed-interface modes,
//! plus the full-model checks the `reduce` command runs.
//!
//! Run: `cargo bench --bench reduce`. It also writes the default model to
//! `$TMPDIR/enterprise-wheel-bench.toml` so the whole command can be timed:
//! `time target/release/enterprise-modal reduce $TMPDIR/enterprise-wheel-bench.toml --out /tmp/r`.

use std::time::{Duration, Instant};

use enterprise_modal::fe::enterprise::{EnterpriseConfig, generate};
use enterprise_modal::fe::model_file::model_to_toml;
use enterprise_modal::reduce::check::{CheckOptions, frequency_study, static_check};
use enterprise_modal::reduce::{Frame, FrameOptions, Method};

/// CPU time of this process (user + system), s, from /proc (Linux); `None` elsewhere. On a
/// shared machine the wall time includes waiting for a core; the CPU time does not.
fn cpu_time_s() -> Option<f64> {
    let stat = std::fs::read_to_string("/proc/self/stat").ok()?;
    // Fields after the parenthesised command name; utime and stime are fields 14 and 15.
    let rest = stat.rsplit_once(')')?.1;
    let fields: Vec<&str> = rest.split_whitespace().collect();
    let ticks: f64 = fields.get(11)?.parse::<f64>().ok()? + fields.get(12)?.parse::<f64>().ok()?;
    Some(ticks / 100.0)
}

fn time<T>(label: &str, runs: usize, mut f: impl FnMut() -> T) -> T {
    let mut times: Vec<Duration> = Vec::with_capacity(runs);
    let mut cpu: Vec<f64> = Vec::with_capacity(runs);
    let mut last = None;
    for _ in 0..runs {
        let c = cpu_time_s();
        let t = Instant::now();
        last = Some(f());
        times.push(t.elapsed());
        if let (Some(a), Some(b)) = (c, cpu_time_s()) {
            cpu.push(b - a);
        }
    }
    times.sort();
    cpu.sort_by(f64::total_cmp);
    println!(
        "{label:<46} wall min {:>7.1} ms  median {:>7.1} ms  | cpu min {:>6.0} ms  ({runs} runs)",
        1e3 * times[0].as_secs_f64(),
        1e3 * times[runs / 2].as_secs_f64(),
        1e3 * cpu.first().copied().unwrap_or(f64::NAN)
    );
    last.expect("at least one run")
}

fn main() -> enterprise_modal::Result<()> {
    faer::set_global_parallelism(faer::Par::Seq);
    let runs: usize = std::env::var("RUNS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(5);
    let model = generate(&EnterpriseConfig::default())?;
    let path = std::env::temp_dir().join("enterprise-wheel-bench.toml");
    std::fs::write(&path, model_to_toml(&model))
        .map_err(|e| enterprise_modal::Error::io(&path, e))?;
    println!("default Enterprise model written to {}", path.display());

    let frame = time("prepare free frame (assemble, boundary)", runs, || {
        Frame::prepare(&model, &FrameOptions::default())
    })?;
    println!(
        "free frame: {} equations, boundary {} DOF, interior {}",
        frame.system.equation_count(),
        frame.boundary.dof_count(),
        frame.system.equation_count() - frame.boundary.dof_count()
    );
    // Steps of Craig-Bampton 20, one by one.
    {
        use enterprise_modal::reduce::craig_bampton::{CraigBamptonOptions, fixed_interface_modes};
        use enterprise_modal::reduce::guyan::constraint_modes;
        use enterprise_modal::reduce::partition::Partition;
        let k = time("  assemble K, M", runs, || {
            (frame.system.stiffness(), frame.system.mass())
        });
        let (k, m) = k;
        let p = Partition::new(k.nrows(), &frame.boundary.equations)?;
        let (kii, kib, mii) = time("  extract K_ii, K_ib, M_ii", runs, || {
            (
                p.interior_block(k.as_ref()),
                p.coupling_block(k.as_ref()),
                p.interior_block(m.as_ref()),
            )
        });
        let (kii, kib, mii) = (kii?, kib?, mii?);
        time("  constraint modes (factor K_ii, 132 solves)", runs, || {
            constraint_modes(&kii, &kib)
        })?;
        time("  20 fixed-interface modes (Lanczos)", runs, || {
            fixed_interface_modes(&kii, &mii, 20, &CraigBamptonOptions::new(20))
        })?;
    }
    time("Guyan", runs, || frame.reduce(Method::Guyan))?;
    time("Craig-Bampton, 20 modes", runs, || {
        frame.reduce(Method::CraigBampton { modes: 20 })
    })?;
    time("prepare + Craig-Bampton 20 (from the model)", runs, || {
        Frame::prepare(&model, &FrameOptions::default())
            .and_then(|f| f.reduce(Method::CraigBampton { modes: 20 }))
    })?;
    let cb40 = time("Craig-Bampton, 40 modes", runs, || {
        frame.reduce(Method::CraigBampton { modes: 40 })
    })?;
    let fixed = model
        .node_set("remote_points")
        .map(|s| s.nodes.clone())
        .unwrap_or_default();
    time("frequency study (free + hub-fixed, 20 modes)", 1, || {
        frequency_study(
            &frame,
            &cb40,
            &CheckOptions {
                compare_modes: 20,
                study_modes: vec![0, 5, 10, 20, 40],
                fixed_nodes: fixed.clone(),
            },
        )
    })?;
    let cb20 = cb40.truncated(20)?;
    time("static check (2 load cases)", 1, || {
        static_check(&frame, &cb20, &fixed)
    })?;
    Ok(())
}
