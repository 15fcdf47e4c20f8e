//! Identification of a record held in memory, without any file: a SYNTHETIC ambient response
//! of two modes (1.5 Hz with 2 % damping, 4.2 Hz with 1.5 %; shapes [1, 0.6, -0.4] and
//! [0.5, -1, 0.8] at three sensors), each mode an exact discretisation of a damped oscillator
//! driven by white noise (a fixed-seed generator), 50 Hz sampling, 600 s, plus 1 % sensor
//! noise. The record is made as CSV text, read by the same reader the files go through, and
//! identified with the default options (FDD, EFDD, SSI-cov).
//!
//! Run: `cargo run --release --example identify_in_memory`

use std::f64::consts::PI;
use std::fmt::Write;
use std::path::Path;

use enterprise_modal::identify::{IdentifyOptions, identify};
use enterprise_modal::ingest::{IngestOptions, parse_recording};

const SAMPLE_RATE_HZ: f64 = 50.0;
const DURATION_S: f64 = 600.0;
/// (frequency in Hz, damping ratio, shape at the three sensors)
const MODES: [(f64, f64, [f64; 3]); 2] = [
    (1.5, 0.02, [1.0, 0.6, -0.4]),
    (4.2, 0.015, [0.5, -1.0, 0.8]),
];

/// A fixed-seed standard normal generator (xorshift64* and Box-Muller): reproducible
/// without a random-number crate.
struct Gaussian(u64);

impl Gaussian {
    fn uniform(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        ((self.0.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }

    fn next(&mut self) -> f64 {
        let (u, v) = (self.uniform(), self.uniform());
        (-2.0 * u.ln()).sqrt() * (2.0 * PI * v).cos()
    }
}

/// The synthetic record as CSV text: `time,s1,s2,s3` in s and m/s^2.
fn synthetic_csv() -> String {
    let dt = 1.0 / SAMPLE_RATE_HZ;
    let n = (DURATION_S * SAMPLE_RATE_HZ) as usize;
    let mut noise = Gaussian(0x5eed);
    // Modal responses: x[k] = a1 x[k-1] - a2 x[k-2] + w[k], the poles of each oscillator.
    let mut modal = vec![vec![0.0; n]; MODES.len()];
    for (x, &(f, zeta, _)) in modal.iter_mut().zip(&MODES) {
        let w = 2.0 * PI * f;
        let decay = (-zeta * w * dt).exp();
        let a1 = 2.0 * decay * (w * (1.0 - zeta * zeta).sqrt() * dt).cos();
        let a2 = decay * decay;
        for k in 2..n {
            x[k] = a1 * x[k - 1] - a2 * x[k - 2] + noise.next();
        }
    }
    let rms = |x: &[f64]| (x.iter().map(|v| v * v).sum::<f64>() / x.len() as f64).sqrt();
    let scale: Vec<f64> = modal.iter().map(|x| 1.0 / rms(x)).collect();
    let mut text = String::from("time,s1,s2,s3\n");
    for k in 0..n {
        let _ = write!(text, "{:.4}", k as f64 * dt);
        for s in 0..3 {
            let signal: f64 = MODES
                .iter()
                .zip(&modal)
                .zip(&scale)
                .map(|((mode, x), c)| mode.2[s] * x[k] * c)
                .sum();
            let _ = write!(text, ",{:.6e}", signal + 0.01 * noise.next());
        }
        text.push('\n');
    }
    text
}

fn main() -> enterprise_modal::Result<()> {
    let text = synthetic_csv();
    let recording = parse_recording(&text, Path::new("synthetic.csv"), &IngestOptions::default())?;
    let result = identify(&recording, None, &IdentifyOptions::new())?;
    println!(
        "{} samples at {} Hz; modes found (synthetic truth: 1.5 Hz / 2 %, 4.2 Hz / 1.5 %):",
        recording.len(),
        recording.sample_rate_hz
    );
    println!("frequency (Hz), damping (%), shape amplitudes relative to s1");
    for mode in &result.modes {
        let shape: Vec<String> = mode
            .shape
            .iter()
            .map(|c| {
                format!(
                    "{}: {:.2} at {:.0} deg",
                    c.channel, c.amplitude, c.phase_deg
                )
            })
            .collect();
        println!(
            "{:>8.4} {:>8} {}",
            mode.frequency_hz,
            mode.damping_ratio
                .map_or("-".to_string(), |z| format!("{:.2}", 100.0 * z)),
            shape.join(", ")
        );
    }
    for w in &result.warnings {
        println!("warning: {w}");
    }
    Ok(())
}
