//! The harmonic (forced-component) flag on synthetic records (in memory, two channels at
//! 128 Hz, shape (1, 0.5), white Gaussian noise of 2 % of the signal RMS added): a damped
//! free decay is a mode, a sinusoid of constant amplitude is a harmonic.

mod identify_common;

use std::f64::consts::PI;
use std::path::PathBuf;

use enterprise_modal::identify::{
    IdentifiedMode, IdentifyOptions, IdentifyResult, ModeFlag, ModeGuide, identify,
};
use enterprise_modal::ingest::{Channel, Recording, TimingReport, Unit};
use identify_common::enterprise_like::gaussian;

const FS: f64 = 128.0;

/// Two channels `(1, 0.5) x signal(t)` plus noise, `seconds` long.
fn record(seconds: f64, signal: impl Fn(f64) -> f64, seed: u64) -> Recording {
    let n = (seconds * FS) as usize;
    let clean: Vec<f64> = (0..n).map(|i| signal(i as f64 / FS)).collect();
    let rms = (clean.iter().map(|v| v * v).sum::<f64>() / n as f64).sqrt();
    let channels = [1.0, 0.5]
        .iter()
        .enumerate()
        .map(|(j, a)| Channel {
            name: format!("s{}", j + 1),
            unit: Unit::MetersPerSecond2,
            samples: clean
                .iter()
                .zip(gaussian(n, seed * 10 + j as u64))
                .map(|(c, e)| a * c + 0.02 * rms * e)
                .collect(),
        })
        .collect();
    Recording {
        source: PathBuf::from("synthetic-harmonic.csv"),
        sample_rate_hz: FS,
        start_time_s: 0.0,
        channels,
        timing: TimingReport::uniform(FS),
        warnings: Vec::new(),
    }
}

fn mode_near(res: &IdentifyResult, f: f64) -> &IdentifiedMode {
    res.modes
        .iter()
        .min_by(|a, b| {
            (a.frequency_hz - f)
                .abs()
                .total_cmp(&(b.frequency_hz - f).abs())
        })
        .filter(|m| (m.frequency_hz / f - 1.0).abs() < 0.01)
        .unwrap_or_else(|| panic!("no mode near {f} Hz in {:?}", res.modes))
}

fn run(rec: &Recording, freqs: Vec<f64>) -> IdentifyResult {
    let o = IdentifyOptions {
        guide: ModeGuide::Frequencies(freqs),
        ..IdentifyOptions::default()
    };
    identify(rec, None, &o).unwrap()
}

/// Free decay after one hit at t = 1 s of two modes, 5 Hz at 1 % and 11 Hz at 2 %
/// damping, 30 s; and a lightly damped one (20 Hz, 0.2 %, 10 s).
#[test]
fn a_damped_free_decay_is_not_flagged_harmonic() {
    let decay = |t: f64, f: f64, z: f64| {
        let w = 2.0 * PI * f;
        let s = t - 1.0;
        if s < 0.0 {
            0.0
        } else {
            (-z * w * s).exp() * (w * (1.0 - z * z).sqrt() * s).sin()
        }
    };
    let rec = record(30.0, |t| decay(t, 5.0, 0.01) + decay(t, 11.0, 0.02), 1);
    let res = run(&rec, vec![5.0, 11.0]);
    for f in [5.0, 11.0] {
        let m = mode_near(&res, f);
        assert!(!m.flags.contains(&ModeFlag::Harmonic), "{f} Hz: {m:?}");
    }
    let rec = record(10.0, |t| decay(t, 20.0, 0.002), 2);
    let res = run(&rec, vec![20.0]);
    let m = mode_near(&res, 20.0);
    assert!(!m.flags.contains(&ModeFlag::Harmonic), "{m:?}");
}

/// A 7 Hz sinusoid of constant amplitude, 30 s: flagged harmonic.
#[test]
fn a_sinusoid_in_noise_is_flagged_harmonic() {
    let rec = record(30.0, |t| (2.0 * PI * 7.0 * t).sin(), 3);
    let res = run(&rec, vec![7.0]);
    let m = mode_near(&res, 7.0);
    assert!(m.flags.contains(&ModeFlag::Harmonic), "{m:?}");
}
