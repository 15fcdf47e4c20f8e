//! The whole `identify` process on the Enterprise-sized case (60 s x 4 channels at 128 Hz,
//! SYNTHETIC impulse test with the four paper modes): preprocessing, Welch, FDD + eFDD,
//! phase-based shapes, nodal diameters, SSI-cov, and every report file (JSON, CSV, SVGs).
//! Release: `cargo bench --bench identify`. Target: under 50 ms wall time.

#[path = "../tests/identify_common/enterprise_like.rs"]
mod enterprise_like;

use std::time::Instant;

use enterprise_like::SynthTest;
use enterprise_modal::identify::{IdentifyOptions, SsiOptions, identify, ssi_cov};
use enterprise_modal::report::identify::write_identify_report;
use enterprise_modal::signal::{block_hankel, decimate_many};

/// CPU time of this thread in s (Linux `schedstat`), to see through a loaded machine.
fn cpu_s() -> f64 {
    std::fs::read_to_string("/proc/thread-self/schedstat")
        .ok()
        .and_then(|t| t.split_whitespace().next()?.parse::<f64>().ok())
        .map_or(f64::NAN, |ns| ns * 1e-9)
}

/// SSI-cov alone as `identify` runs it on this record: decimated by 4 to 32 Hz, 60 block rows
/// (a 240 x 240 Hankel matrix), orders 2..60, first-order uncertainty from 8 blocks.
fn bench_ssi(recording: &enterprise_modal::ingest::Recording) {
    let chans: Vec<&[f64]> = recording
        .channels
        .iter()
        .map(|c| c.samples.as_slice())
        .collect();
    let decimated = decimate_many(&chans, 4, recording.sample_rate_hz).unwrap();
    let refs: Vec<&[f64]> = decimated.iter().map(|c| c.as_slice()).collect();
    let fs = recording.sample_rate_hz / 4.0;
    let mut times = Vec::new();
    let mut cpu = Vec::new();
    for _ in 0..20 {
        let (c0, t0) = (cpu_s(), Instant::now());
        let est = block_hankel(&refs, 60, 8).unwrap();
        let res = ssi_cov(&est, fs, 60, (0.125, 12.8), &[], &SsiOptions::default()).unwrap();
        times.push(t0.elapsed().as_secs_f64());
        cpu.push(cpu_s() - c0);
        assert!(res.modes.len() >= 4);
    }
    times.sort_by(f64::total_cmp);
    cpu.sort_by(f64::total_cmp);
    println!(
        "SSI-cov (240 x 240 Hankel, orders 2..60, uncertainty): {:.1} ms wall, {:.1} ms CPU \
         (median of 20)",
        times[10] * 1e3,
        cpu[10] * 1e3
    );
}

fn main() {
    let test = SynthTest::default();
    let recording = test.recording();
    bench_ssi(&recording);
    let layout = test.layout();
    // Output on tmpfs where there is one: every report file is fsync'ed by write_atomic,
    // and on this machine's disk each fsync costs milliseconds that are not our code.
    let shm = std::path::Path::new("/dev/shm");
    let dir = if shm.is_dir() {
        tempfile::tempdir_in(shm).unwrap()
    } else {
        tempfile::tempdir().unwrap()
    };
    let disk = tempfile::tempdir().unwrap();
    let mut options = IdentifyOptions::new();
    options.band_hz = Some((1.0, 10.0));
    let (mut analysis, mut total, mut on_disk) = (Vec::new(), Vec::new(), Vec::new());
    let (mut cpu_analysis, mut cpu_total) = (Vec::new(), Vec::new());
    for _ in 0..20 {
        let c0 = cpu_s();
        let t0 = Instant::now();
        let result = identify(&recording, Some(&layout), &options).unwrap();
        let t1 = t0.elapsed();
        let c1 = cpu_s();
        write_identify_report(&result, Some(&layout), dir.path()).unwrap();
        analysis.push(t1.as_secs_f64());
        total.push(t0.elapsed().as_secs_f64());
        cpu_analysis.push(c1 - c0);
        cpu_total.push(cpu_s() - c0);
        assert_eq!(result.modes.len(), 4);
        let t2 = Instant::now();
        write_identify_report(&result, Some(&layout), disk.path()).unwrap();
        on_disk.push(t1.as_secs_f64() + t2.elapsed().as_secs_f64());
    }
    let median = |v: &mut Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v[v.len() / 2] * 1e3
    };
    println!(
        "identify 60 s x 4 ch @ 128 Hz (FDD + eFDD + SSI-cov + shapes): analysis {:.1} ms, \
         with all reports {:.1} ms (tmpfs), {:.1} ms (reports on disk, fsync) (median of 20)",
        median(&mut analysis),
        median(&mut total),
        median(&mut on_disk)
    );
    println!(
        "  CPU time of the same: analysis {:.1} ms, with all reports {:.1} ms (median; wall \
         time exceeds it when the machine is loaded)",
        median(&mut cpu_analysis),
        median(&mut cpu_total)
    );
}
