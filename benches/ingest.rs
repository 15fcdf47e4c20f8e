//! Ingest throughput: rows/s and MB/s of the CSV parser on generated (synthetic) recordings.
//!
//! Run with `cargo bench --bench ingest`. The data are synthetic: each channel is
//! `0.3 sin(2 pi f t) + 0.01 sin(2 pi 37.1 t)` with `f = 1.6 + 0.45 k` Hz for channel `k`,
//! written with 7 decimals, time with 9 significant digits. Cases:
//! - the Enterprise case, 60 s x 4 channels at 128 Hz, read whole (`parse_recording`);
//! - 60 s x 16 channels at 1024 Hz, streamed from memory in blocks of 4096 rows;
//! - the same streamed from a temporary file, with the process's peak resident memory, to show
//!   that memory stays O(block). `INGEST_BENCH_FILE_S=3600` makes that file one hour long
//!   (about 1.2 GB; written to the system temporary directory and deleted afterwards).

use std::fmt::Write as _;
use std::io::Write as _;
use std::path::Path;
use std::time::Instant;

use enterprise_modal::ingest::{CsvStream, IngestOptions, SampleBlock, parse_recording};

/// Synthetic CSV text: `duration_s` at `rate_hz` with `channels` channels.
fn generate(duration_s: f64, rate_hz: f64, channels: usize, mut sink: impl FnMut(&str)) {
    let mut line = String::with_capacity(16 * (channels + 1));
    line.push_str("time_s");
    for k in 0..channels {
        let _ = write!(line, ",s{} (m/s2)", k + 1);
    }
    line.push('\n');
    sink(&line);
    let rows = (duration_s * rate_hz).round() as usize;
    for i in 0..rows {
        line.clear();
        let t = i as f64 / rate_hz;
        let _ = write!(line, "{t:.9}");
        for k in 0..channels {
            let f = 1.6 + 0.45 * k as f64;
            let x = 0.3 * (std::f64::consts::TAU * f * t).sin()
                + 0.01 * (std::f64::consts::TAU * 37.1 * t + k as f64).sin();
            let _ = write!(line, ",{x:.7}");
        }
        line.push('\n');
        sink(&line);
    }
}

fn text(duration_s: f64, rate_hz: f64, channels: usize) -> String {
    let mut out = String::new();
    generate(duration_s, rate_hz, channels, |s| out.push_str(s));
    out
}

/// CPU time of this thread in s (Linux `schedstat`), so that figures are comparable on a
/// loaded machine; `None` where unavailable.
fn cpu_time_s() -> Option<f64> {
    let text = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    let ns: f64 = text.split_whitespace().next()?.parse().ok()?;
    Some(ns * 1e-9)
}

/// Runs `f` `repeats` times; the best wall time and the mean CPU time in s (the CPU clock
/// advances only at scheduler ticks, so it is averaged over all runs).
fn best_of(repeats: usize, mut f: impl FnMut()) -> (f64, f64) {
    let mut wall = f64::INFINITY;
    let c0 = cpu_time_s();
    for _ in 0..repeats {
        let t0 = Instant::now();
        f();
        wall = wall.min(t0.elapsed().as_secs_f64());
    }
    let cpu = match (c0, cpu_time_s()) {
        (Some(c0), Some(c1)) => (c1 - c0) / repeats as f64,
        _ => f64::NAN,
    };
    (wall, cpu)
}

/// Peak resident set size of this process in MiB (Linux), if known.
fn peak_rss_mib() -> Option<f64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kib: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib / 1024.0)
}

fn stream_all<R: std::io::Read>(stream: &mut CsvStream<R>) -> usize {
    let mut block = SampleBlock::default();
    let mut rows = 0;
    loop {
        let n = stream
            .read_block(4096, &mut block)
            .expect("valid synthetic data");
        if n == 0 {
            return rows;
        }
        rows += n;
    }
}

fn main() {
    let options = IngestOptions::default();
    println!("ingest benchmark (synthetic data, see the file's doc comment); wall / CPU time");

    let small = text(60.0, 128.0, 4);
    let (wall, cpu) = best_of(20, || {
        let r = parse_recording(&small, Path::new("enterprise.csv"), &options).expect("valid");
        assert_eq!(r.len(), 7680);
    });
    println!(
        "enterprise case 60 s x 4 ch @ 128 Hz ({:.2} MB), read whole: {:.2} / {:.2} ms (best of 20 / mean)",
        small.len() as f64 / 1e6,
        wall * 1e3,
        cpu * 1e3
    );

    let file_s: f64 = std::env::var("INGEST_BENCH_FILE_S")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(300.0);
    let dir = tempfile::tempdir().expect("temporary directory");
    let path = dir.path().join("long.csv");
    {
        let file = std::fs::File::create(&path).expect("create temporary file");
        let mut w = std::io::BufWriter::new(file);
        generate(file_s, 1024.0, 16, |s| {
            w.write_all(s.as_bytes()).expect("write temporary file")
        });
        w.flush().expect("write temporary file");
    }
    let bytes = std::fs::metadata(&path).map(|m| m.len()).unwrap_or(0) as f64;
    let before = peak_rss_mib();
    let mut rows = 0;
    let mut rate_hz = f64::NAN;
    let (wall, cpu) = best_of(3, || {
        let mut stream = CsvStream::open(&path, &options).expect("valid");
        rows = stream_all(&mut stream);
        rate_hz = stream.finish().expect("valid").sample_rate_hz;
    });
    println!(
        "stream from file, {file_s} s x 16 ch @ 1024 Hz, {rows} rows ({:.0} MB), rate {rate_hz:.3} Hz: \
         {wall:.2} / {cpu:.2} s, {:.2} / {:.2} M rows/s, {:.0} / {:.0} MB/s (best of 3 / mean)",
        bytes / 1e6,
        rows as f64 / wall / 1e6,
        rows as f64 / cpu / 1e6,
        bytes / wall / 1e6,
        bytes / cpu / 1e6,
    );
    if let (Some(b), Some(a)) = (before, peak_rss_mib()) {
        println!("peak resident memory: {b:.1} MiB before streaming the file, {a:.1} MiB after");
    }

    let big = text(60.0, 1024.0, 16);
    let mut rows = 0;
    let (wall, cpu) = best_of(5, || {
        let mut stream =
            CsvStream::from_reader(big.as_bytes(), Path::new("big.csv"), &options).expect("valid");
        rows = stream_all(&mut stream);
    });
    let mb = big.len() as f64 / 1e6;
    println!(
        "stream from memory, 16 ch @ 1024 Hz, {rows} rows ({mb:.1} MB): {:.0} / {:.0} ms, \
         {:.2} / {:.2} M rows/s, {:.0} / {:.0} MB/s, {:.0} / {:.0} M samples/s (best of 5 / mean)",
        wall * 1e3,
        cpu * 1e3,
        rows as f64 / wall / 1e6,
        rows as f64 / cpu / 1e6,
        mb / wall,
        mb / cpu,
        (rows * 16) as f64 / wall / 1e6,
        (rows * 16) as f64 / cpu / 1e6,
    );
}
