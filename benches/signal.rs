//! Welch spectral-matrix throughput, streaming block by block (release: `cargo bench --bench
//! signal`). Target: at least 50 million samples per second on one core.

use std::time::Instant;

use enterprise_modal::signal::{WelchAccumulator, WelchOptions};

fn signal(n: usize, seed: u64) -> Vec<f64> {
    let mut s = seed | 1;
    (0..n)
        .map(|_| {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            (s >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        })
        .collect()
}

/// CPU time of this thread in s (Linux `schedstat`), to see through a loaded machine.
fn cpu_s() -> f64 {
    std::fs::read_to_string("/proc/thread-self/schedstat")
        .ok()
        .and_then(|t| t.split_whitespace().next()?.parse::<f64>().ok())
        .map_or(f64::NAN, |ns| ns * 1e-9)
}

fn run(channels: usize, seconds: f64, fs: f64, segment: usize, block: usize) {
    let n = (seconds * fs) as usize;
    let data: Vec<Vec<f64>> = (0..channels).map(|c| signal(n, c as u64 + 1)).collect();
    let (mut best, mut best_cpu) = (f64::INFINITY, f64::INFINITY);
    for _ in 0..5 {
        let c0 = cpu_s();
        let t0 = Instant::now();
        let mut acc = WelchAccumulator::new(channels, fs, WelchOptions::new(segment)).unwrap();
        let mut start = 0;
        while start < n {
            let end = (start + block).min(n);
            let refs: Vec<&[f64]> = data.iter().map(|c| &c[start..end]).collect();
            acc.push(&refs).unwrap();
            start = end;
        }
        let g = acc.finish().unwrap();
        std::hint::black_box(&g);
        best = best.min(t0.elapsed().as_secs_f64());
        best_cpu = best_cpu.min(cpu_s() - c0);
    }
    let samples = (n * channels) as f64;
    println!(
        "welch streaming: {channels:>2} channels x {seconds} s at {fs} Hz, segment {segment}, \
         50 % overlap, blocks of {block}: {:.1} ms wall, {:.0} million samples/s \
         ({:.0} M/s per CPU second)",
        best * 1e3,
        samples / best / 1e6,
        samples / best_cpu / 1e6
    );
}

fn main() {
    run(4, 60.0, 128.0, 2048, 4096);
    run(4, 600.0, 1024.0, 2048, 4096);
    run(16, 600.0, 1024.0, 2048, 4096);
    run(16, 600.0, 1024.0, 8192, 4096);
}
