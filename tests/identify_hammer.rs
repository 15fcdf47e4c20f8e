//! Hammer tests through `identify` with a force channel, on SYNTHETIC records of the 2-DOF
//! chain of `synth::hammer_chain`, whose FRF is known in closed form: masses 1 kg, springs
//! k1 = k2 = 4e4 N/m (ground - mass 1 - mass 2), modal damping `zeta` in both modes (natural
//! frequencies 19.67 and 51.50 Hz); half-sine force pulses of 2 ms (100-140 N) on mass 1, the
//! displacement of mass 1 (m) as the response, computed exactly between samples with the
//! force held over each sample, plus Gaussian noise of 1 % of the response's RMS (and 0.01 N
//! on the force).

use std::f64::consts::PI;
use std::path::PathBuf;
use std::process::Command;

use enterprise_modal::identify::{FrfKind, IdentifyOptions, IdentifyResult, identify};
use enterprise_modal::ingest::{Channel, Recording, TimingReport, Unit};
use enterprise_modal::signal::hammer::HammerOptions;
use enterprise_modal::synth::hammer_chain::{
    chain_modes, chain_receptance, chain_response, half_sine_pulses,
};
use realfft::num_complex::Complex64;

const FS: f64 = 1024.0;

/// Deterministic standard normal samples (xorshift64* and Box-Muller).
fn gaussian(n: usize, seed: u64) -> Vec<f64> {
    let mut s = seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1;
    let mut uniform = move || {
        s ^= s >> 12;
        s ^= s << 25;
        s ^= s >> 27;
        ((s.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    };
    (0..n)
        .map(|_| (-2.0 * uniform().ln()).sqrt() * (2.0 * PI * uniform()).cos())
        .collect()
}

/// `hits` pulses every `spacing_s` from 0.5 s; the record ends `tail_s` after the last one.
fn record(hits: usize, spacing_s: f64, tail_s: f64, zeta: f64) -> Recording {
    let n = ((0.5 + (hits - 1) as f64 * spacing_s + tail_s) * FS) as usize;
    let starts: Vec<f64> = (0..hits).map(|h| 0.5 + h as f64 * spacing_s).collect();
    let peaks: Vec<f64> = (0..hits).map(|h| 100.0 + 20.0 * h as f64).collect();
    let force = half_sine_pulses(n, FS, &starts, &peaks, 0.002);
    let x = chain_response(&force, FS, zeta);
    let rms = (x.iter().map(|v| v * v).sum::<f64>() / n as f64).sqrt();
    let e = gaussian(2 * n, 7);
    let x: Vec<f64> = x.iter().zip(&e).map(|(v, e)| v + 0.01 * rms * e).collect();
    let force: Vec<f64> = force
        .iter()
        .zip(&e[n..])
        .map(|(f, e)| f + 0.01 * e)
        .collect();
    Recording {
        source: PathBuf::from("synthetic-hammer.csv"),
        sample_rate_hz: FS,
        start_time_s: 0.0,
        channels: vec![
            Channel {
                name: "hammer".into(),
                unit: Unit::Newton,
                samples: force,
            },
            Channel {
                name: "x1".into(),
                unit: Unit::Other("m".into()),
                samples: x,
            },
        ],
        timing: TimingReport::uniform(FS),
        warnings: Vec::new(),
    }
}

fn run(rec: &Recording, hammer: HammerOptions) -> IdentifyResult {
    let options = IdentifyOptions {
        force: Some("hammer".into()),
        hammer,
        ..IdentifyOptions::default()
    };
    identify(rec, None, &options).expect("identify runs")
}

/// Three hits 4 s apart: the block is their spacing, H1 follows the closed-form receptance,
/// the FRF modes have the chain's frequencies and damping and the coherence is near 1 at
/// both resonances.
#[test]
fn three_hits_give_the_closed_form_frf_modes_and_coherence() {
    let zeta = 0.02;
    let rec = record(3, 4.0, 4.0, zeta);
    let r = run(&rec, HammerOptions::default());
    let h = r.hammer.as_ref().expect("a hammer analysis");
    assert_eq!(h.hits.hits.len(), 3);
    assert_eq!(h.hits.block_len, 4096, "{}", h.block_rule);
    assert_eq!(h.kind, FrfKind::Receptance);
    for (hit, want) in h.hit_reports.iter().zip([0.5, 4.5, 8.5]) {
        assert!((hit.time_s - want).abs() < 2.0 / FS, "{hit:?}");
    }
    let coherence = h.frf.coherence.as_ref().expect("coherence with 3 hits");
    let df = h.frf.frequencies_hz[1];
    assert_eq!(h.modes.len(), 2, "{:?}", h.modes);
    for (m, (fnat, _)) in h.modes.iter().zip(chain_modes()) {
        // Stated tolerances: frequency 0.3 %, damping 10 % (the SDOF fit sees the other
        // mode's residual).
        assert!(
            (m.frequency_hz / fnat - 1.0).abs() < 0.003,
            "{m:?} vs {fnat}"
        );
        assert!((m.damping_ratio / zeta - 1.0).abs() < 0.1, "{m:?}");
        let k = (fnat / df).round() as usize;
        for line in [k - 1, k, k + 1] {
            let f = h.frf.frequencies_hz[line];
            // The force held over each sample lags half a sample.
            let got = h.frf.h1[0][line] * Complex64::from_polar(1.0, PI * f / FS);
            let want = chain_receptance(f, zeta);
            assert!(
                (got - want).norm() / want.norm() < 0.03,
                "H1 at {f} Hz: {got} vs {want}"
            );
            assert!(
                coherence[0][line] >= 0.9,
                "coherence {} at {f}",
                coherence[0][line]
            );
        }
        assert!(m.frf[0].coherence.is_some_and(|c| c >= 0.9));
    }
    // The per-mode FRF values of the reported modes carry the coherence too.
    assert!(r.modes.iter().all(|m| m.frf[0].coherence.is_some()));
}

/// One hit: the block runs to the record's end, and the coherence is not reported.
#[test]
fn one_hit_has_no_coherence_and_says_why() {
    let rec = record(1, 4.0, 4.0, 0.02);
    let r = run(&rec, HammerOptions::default());
    let h = r.hammer.as_ref().expect("a hammer analysis");
    assert_eq!(h.hits.hits.len(), 1);
    assert_eq!(h.hits.block_len, rec.len() - h.hits.hits[0].start);
    assert!(h.frf.coherence.is_none());
    let note = h.coherence_note.as_deref().expect("a reason");
    assert!(
        note.contains("at least 2 hits") && note.contains("1 hit"),
        "{note}"
    );
    assert!(
        h.modes
            .iter()
            .all(|m| m.frf.iter().all(|f| f.coherence.is_none()))
    );
    assert!(r.modes.iter().all(|m| m.frf[0].coherence.is_none()));
    // The FRF modes are still there.
    assert_eq!(h.modes.len(), 2, "{:?}", h.modes);
    for (m, (fnat, _)) in h.modes.iter().zip(chain_modes()) {
        assert!((m.frequency_hz / fnat - 1.0).abs() < 0.003, "{m:?}");
    }
}

/// A lightly damped chain (zeta 0.4 %) in 2 s blocks rings past the block's end; an
/// exponential window of 0.5 s makes the block decay and adds 1 / (tau omega) to the
/// damping, which the correction takes back off.
#[test]
fn exponential_window_damping_is_corrected_in_the_pipeline() {
    let zeta = 0.004;
    let rec = record(3, 2.0, 2.0, zeta);
    let tau = 0.5;
    let r = run(
        &rec,
        HammerOptions {
            exponential_tau_s: Some(tau),
            ..HammerOptions::default()
        },
    );
    let h = r.hammer.as_ref().expect("a hammer analysis");
    assert_eq!((h.hits.hits.len(), h.hits.block_len), (3, 2048));
    let (f1, _) = chain_modes()[0];
    let m = &h.modes[0];
    assert!(m.exponential_window_corrected);
    let added = 1.0 / (tau * 2.0 * PI * f1);
    assert!(
        (m.measured_damping_ratio - (zeta + added)).abs() < 0.1 * added,
        "{m:?}"
    );
    // Stated tolerance: 25 % of the true damping, a quarter of what the window added.
    assert!((m.damping_ratio / zeta - 1.0).abs() < 0.25, "{m:?}");
    assert!((m.frequency_hz / f1 - 1.0).abs() < 0.003, "{m:?}");
}

fn cli(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_enterprise-modal"))
        .arg("identify")
        .args(args)
        .output()
        .expect("the binary runs")
}

fn write_csv(rec: &Recording, path: &std::path::Path) {
    let mut text = String::from("time_s,hammer [N],x1 [m]\n");
    for k in 0..rec.len() {
        text.push_str(&format!(
            "{},{},{}\n",
            k as f64 / FS,
            rec.channels[0].samples[k],
            rec.channels[1].samples[k]
        ));
    }
    std::fs::write(path, text).expect("write the CSV");
}

/// The command on a small CSV: frf.csv with units in its header, the `hammer` section of
/// modes.json; bad input exits 2 naming what is wrong.
#[test]
fn cli_writes_the_hammer_outputs_and_refuses_bad_input() {
    let dir = std::env::temp_dir().join(format!("em-hammer-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let csv = dir.join("hammer.csv");
    write_csv(&record(3, 2.0, 2.0, 0.02), &csv);
    let out = dir.join("out");
    let (csv_s, out_s) = (csv.to_str().unwrap(), out.to_str().unwrap());
    let run = cli(&[csv_s, "--force", "hammer", "--out", out_s]);
    let stdout = String::from_utf8_lossy(&run.stdout);
    assert!(
        run.status.success(),
        "{stdout}\n{}",
        String::from_utf8_lossy(&run.stderr)
    );
    assert!(stdout.contains("hammer: 3 hit(s)"), "{stdout}");
    let frf = std::fs::read_to_string(out.join("frf.csv")).expect("frf.csv");
    let header = frf.lines().next().unwrap_or_default();
    assert_eq!(
        header,
        "frequency_hz,h1_mag_x1_(m/N),h1_phase_deg_x1,h2_mag_x1_(m/N),coherence_x1"
    );
    let doc: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("modes.json")).expect("json"))
            .expect("valid JSON");
    let h = &doc["hammer"];
    assert_eq!(h["hits_averaged"], 3);
    assert_eq!(h["coherence_defined"], true);
    assert_eq!(h["block_samples"], 2048);
    assert!(
        h["hits"][0]["peak_force_n"]
            .as_f64()
            .is_some_and(|p| (p - 100.0).abs() < 1.0)
    );
    assert_eq!(h["modes"].as_array().map(Vec::len), Some(2));
    assert!(std::fs::read_to_string(out.join("frf.svg")).is_ok_and(|s| s.contains("<svg")));

    // One hit: no coherence column, the reason in modes.json.
    let one = dir.join("one.csv");
    write_csv(&record(1, 2.0, 2.0, 0.02), &one);
    let out1 = dir.join("out1");
    let run = cli(&[
        one.to_str().unwrap(),
        "--force",
        "hammer",
        "--out",
        out1.to_str().unwrap(),
    ]);
    assert!(run.status.success());
    let frf = std::fs::read_to_string(out1.join("frf.csv")).expect("frf.csv");
    assert!(!frf.lines().next().unwrap_or_default().contains("coherence"));
    let doc: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out1.join("modes.json")).expect("json"))
            .expect("valid JSON");
    assert_eq!(doc["hammer"]["coherence_defined"], false);
    assert!(
        doc["hammer"]["coherence_note"]
            .as_str()
            .is_some_and(|n| n.contains("at least 2 hits"))
    );
    assert!(doc["hammer"]["modes"][0]["frf"][0]["coherence"].is_null());

    // A force channel that is not there.
    let bad = cli(&[csv_s, "--force", "hamer", "--out", out_s]);
    let err = String::from_utf8_lossy(&bad.stderr);
    assert_eq!(bad.status.code(), Some(2), "{err}");
    assert!(
        err.contains("--force") && err.contains("hamer") && err.contains("hammer"),
        "{err}"
    );
    // A force channel with noise only: no hit.
    let flat = dir.join("flat.csv");
    let mut text = String::from("time_s,hammer [N],x1 [m]\n");
    let (f, x) = (gaussian(4096, 3), gaussian(4096, 4));
    for k in 0..4096 {
        text.push_str(&format!(
            "{},{},{}\n",
            k as f64 / FS,
            0.5 + 0.01 * f[k],
            x[k]
        ));
    }
    std::fs::write(&flat, text).expect("write");
    let bad = cli(&[flat.to_str().unwrap(), "--force", "hammer", "--out", out_s]);
    let err = String::from_utf8_lossy(&bad.stderr);
    assert_eq!(bad.status.code(), Some(2), "{err}");
    assert!(err.contains("--force") && err.contains("no hit"), "{err}");
    // A block longer than what follows the last hit.
    let bad = cli(&[
        csv_s,
        "--force",
        "hammer",
        "--block-s",
        "10",
        "--out",
        out_s,
    ]);
    let err = String::from_utf8_lossy(&bad.stderr);
    assert_eq!(bad.status.code(), Some(2), "{err}");
    assert!(err.contains("--block-s"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}
