//! Integration tests of `enterprise-modal synth` and the shipped synthetic examples in
//! `measurements/`: the files are exactly what the documented commands regenerate, the CLI is
//! deterministic, bad parameters exit with 2 naming the parameter, and the physics survives
//! the trip through the CSV text (free-decay frequency and damping, phase pattern, noise RMS).
//!
//! The CSV files are read here with the `csv` crate, not with `ingest`, so that these tests
//! check the generator on its own.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use enterprise_modal::ingest::sensors::{SensorDirection, SensorLayout};
use enterprise_modal::synth::ImpulseTest;
use enterprise_modal::synth::csv::recording_to_csv;

const DEFAULT_CSV: &str = "enterprise-synthetic-jump.csv";
const DEFAULT_SIDECAR: &str = "enterprise-synthetic-jump.synth.json";
const DEFAULT_SENSORS: &str = "enterprise-sensors.toml";
const DEFAULT_COMMAND: &str = "synth --out measurements/enterprise-synthetic-jump.csv \
                               --sensors-out measurements/enterprise-sensors.toml";
const HARD_CONFIG: &str = "enterprise-synthetic-hard.synth.toml";
const HARD_CSV: &str = "enterprise-synthetic-hard.csv";
const HARD_SIDECAR: &str = "enterprise-synthetic-hard.synth.json";
const HARD_SENSORS: &str = "enterprise-sensors-hard.toml";
const HARD_COMMAND: &str = "synth --config measurements/enterprise-synthetic-hard.synth.toml \
                            --out measurements/enterprise-synthetic-hard.csv \
                            --sensors-out measurements/enterprise-sensors-hard.toml";

fn measurements() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("measurements")
}

fn read(path: &Path) -> String {
    std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

fn synth(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_enterprise-modal"))
        .arg("synth")
        .args(args)
        .output()
        .expect("run enterprise-modal")
}

/// Header and columns of a CSV file, parsed with the csv crate.
fn parse_csv(path: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let mut reader = csv::Reader::from_path(path).unwrap();
    let header: Vec<String> = reader.headers().unwrap().iter().map(String::from).collect();
    let mut columns = vec![Vec::new(); header.len()];
    for record in reader.records() {
        let record = record.unwrap();
        assert_eq!(record.len(), header.len());
        for (c, field) in record.iter().enumerate() {
            columns[c].push(field.parse::<f64>().unwrap());
        }
    }
    (header, columns)
}

/// Asserts two CSV texts are identical, reporting the first differing line.
fn assert_same_text(shipped: &str, regenerated: &str, what: &str) {
    if shipped == regenerated {
        return;
    }
    let (n_a, n_b) = (shipped.lines().count(), regenerated.lines().count());
    for (i, (a, b)) in shipped.lines().zip(regenerated.lines()).enumerate() {
        assert_eq!(a, b, "{what}: line {} differs", i + 1);
    }
    panic!("{what}: {n_a} lines shipped, {n_b} regenerated");
}

/// Damped frequency (Hz) and damping ratio of a sampled free decay by Prony's method (the
/// exact two-term recurrence of a damped sinusoid, fitted by least squares).
fn prony(x: &[f64], dt: f64) -> (f64, f64) {
    let (mut a11, mut a12, mut a22, mut b1, mut b2) = (0.0, 0.0, 0.0, 0.0, 0.0);
    for k in 1..x.len() - 1 {
        let (u, w, y) = (x[k], x[k - 1], x[k + 1]);
        a11 += u * u;
        a12 += u * w;
        a22 += w * w;
        b1 += u * y;
        b2 += w * y;
    }
    let det = a11 * a22 - a12 * a12;
    let c1 = (b1 * a22 - b2 * a12) / det;
    let c2 = (a11 * b2 - a12 * b1) / det;
    let r = (-c2).sqrt();
    let omega_d = (c1 / (2.0 * r)).acos() / dt;
    let sigma = -r.ln() / dt;
    let omega = (omega_d * omega_d + sigma * sigma).sqrt();
    (omega_d / std::f64::consts::TAU, sigma / omega)
}

#[test]
fn shipped_default_example_is_what_the_documented_command_regenerates() {
    let dir = measurements();
    let test = ImpulseTest::enterprise();
    let csv = recording_to_csv(&test.generate().unwrap());
    assert_same_text(&read(&dir.join(DEFAULT_CSV)), &csv, DEFAULT_CSV);

    let sidecar_text = read(&dir.join(DEFAULT_SIDECAR));
    let from_sidecar =
        ImpulseTest::from_sidecar_json_str(&sidecar_text, &dir.join(DEFAULT_SIDECAR)).unwrap();
    assert_eq!(from_sidecar, test);
    let sidecar: serde_json::Value = serde_json::from_str(&sidecar_text).unwrap();
    assert_eq!(sidecar["synthetic"], true);
    assert_eq!(
        sidecar["command"],
        format!("enterprise-modal {DEFAULT_COMMAND}")
    );
    assert_eq!(
        serde_json::to_value(test.expected_modes()).unwrap(),
        sidecar["expected_modes"]
    );

    assert_eq!(
        read(&dir.join(DEFAULT_SENSORS)),
        test.sensor_layout_toml().unwrap()
    );
    let layout = SensorLayout::read(&dir.join(DEFAULT_SENSORS)).unwrap();
    assert_eq!(layout, test.sensor_layout());

    // The README documents the command that made the files.
    let readme = read(&dir.join("README.md"));
    assert!(
        readme.contains(DEFAULT_COMMAND),
        "measurements/README.md lacks `{DEFAULT_COMMAND}`"
    );
    assert!(readme.to_lowercase().contains("synthetic"));
}

#[test]
fn shipped_hard_example_is_what_its_configuration_regenerates() {
    let dir = measurements();
    let test = ImpulseTest::read_config(&dir.join(HARD_CONFIG)).unwrap();
    let csv = recording_to_csv(&test.generate().unwrap());
    assert_same_text(&read(&dir.join(HARD_CSV)), &csv, HARD_CSV);

    let sidecar_text = read(&dir.join(HARD_SIDECAR));
    let from_sidecar =
        ImpulseTest::from_sidecar_json_str(&sidecar_text, &dir.join(HARD_SIDECAR)).unwrap();
    assert_eq!(from_sidecar, test);
    let sidecar: serde_json::Value = serde_json::from_str(&sidecar_text).unwrap();
    assert_eq!(
        sidecar["command"],
        format!("enterprise-modal {HARD_COMMAND}")
    );

    assert_eq!(
        read(&dir.join(HARD_SENSORS)),
        test.sensor_layout_toml().unwrap()
    );
    let layout = SensorLayout::read(&dir.join(HARD_SENSORS)).unwrap();
    assert_eq!(layout.sensor_for("s3").map(|s| s.polarity), Some(-1));
    assert_eq!(test.sample_rate_hz(), 100.0);
    assert_eq!(test.jumps().len(), 2);

    let readme = read(&dir.join("README.md"));
    assert!(
        readme.contains(HARD_COMMAND),
        "measurements/README.md lacks `{HARD_COMMAND}`"
    );
}

#[test]
fn shipped_files_are_small_and_labelled() {
    let dir = measurements();
    for (csv, rows, fs) in [(DEFAULT_CSV, 7680, 128.0), (HARD_CSV, 6000, 100.0)] {
        let path = dir.join(csv);
        let size = std::fs::metadata(&path).unwrap().len();
        assert!(size < 600_000, "{csv} is {size} bytes");
        let (header, columns) = parse_csv(&path);
        assert_eq!(
            header,
            [
                "time (s)",
                "s1 (m/s2)",
                "s2 (m/s2)",
                "s3 (m/s2)",
                "s4 (m/s2)"
            ]
        );
        assert_eq!(columns[0].len(), rows);
        for (i, t) in columns[0].iter().enumerate() {
            assert!((t - i as f64 / fs).abs() < 1e-12, "{csv}: time at row {i}");
        }
    }
}

#[test]
fn same_seed_gives_identical_files_and_another_seed_other_noise() {
    let dir = tempfile::tempdir().unwrap();
    let path = |name: &str| dir.path().join(name).display().to_string();
    let common = ["--duration-s", "10"];
    for (name, seed) in [("a.csv", "7"), ("b.csv", "7"), ("c.csv", "8")] {
        let out = synth(&[&common[..], &["--out", &path(name), "--seed", seed]].concat());
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
    let bytes = |name: &str| std::fs::read(dir.path().join(name)).unwrap();
    assert_eq!(bytes("a.csv"), bytes("b.csv"));
    assert_ne!(bytes("a.csv"), bytes("c.csv"));
    let (_, a) = parse_csv(&dir.path().join("a.csv"));
    let (_, c) = parse_csv(&dir.path().join("c.csv"));
    assert_eq!(a[0], c[0]);
    for ch in 1..5 {
        let differing = a[ch].iter().zip(&c[ch]).filter(|(x, y)| x != y).count();
        assert!(differing > a[ch].len() * 9 / 10, "channel {ch}");
    }
    // The sidecars differ in seed only (and what follows from it).
    let sidecar = |name: &str| -> serde_json::Value {
        serde_json::from_str(&read(&dir.path().join(name))).unwrap()
    };
    assert_eq!(sidecar("a.synth.json")["parameters"]["seed"], 7);
    assert_eq!(sidecar("c.synth.json")["parameters"]["seed"], 8);
}

#[test]
fn sidecar_and_printed_configuration_regenerate_the_same_file() {
    let dir = tempfile::tempdir().unwrap();
    let p = |name: &str| dir.path().join(name).display().to_string();
    let out = synth(&[
        "--out",
        &p("a.csv"),
        "--duration-s",
        "12",
        "--modes",
        "1.6:0.02:1:45,4.35:0.012:2:75:3000",
        "--jumps",
        "288@2,126@7",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let out = synth(&["--config", &p("a.synth.json"), "--out", &p("b.csv")]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let bytes = |name: &str| std::fs::read(dir.path().join(name)).unwrap();
    assert_eq!(bytes("a.csv"), bytes("b.csv"));

    let printed = synth(&["--config", &p("a.synth.json"), "--print-config"]);
    assert!(printed.status.success());
    std::fs::write(dir.path().join("c.toml"), &printed.stdout).unwrap();
    let out = synth(&["--config", &p("c.toml"), "--out", &p("c.csv")]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(bytes("a.csv"), bytes("c.csv"));
    assert!(!dir.path().join("c.synth.toml").exists());
}

#[test]
fn bad_parameters_exit_with_2_and_name_the_parameter() {
    let dir = tempfile::tempdir().unwrap();
    let out_csv = dir.path().join("x.csv").display().to_string();
    std::fs::write(dir.path().join("bad.toml"), "seed = 1\nnoise = 0.1\n").unwrap();
    let bad_toml = dir.path().join("bad.toml").display().to_string();
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (vec!["--sample-rate-hz", "8"], "sample_rate_hz"),
        (vec!["--sample-rate-hz", "-1"], "sample_rate_hz"),
        (vec!["--noise-rms-m-s2", "-0.1"], "noise_rms_m_s2"),
        (vec!["--duration-s", "0"], "duration_s"),
        (vec!["--modes", "1.6:0.02:1"], "--modes"),
        (vec!["--modes", "1.6:1.5:1:0"], "damping_ratio"),
        (vec!["--jumps", "288@100"], "time_s"),
        (vec!["--jump-force", "cmj:0:0.25"], "body_mass_kg"),
        (vec!["--swing-amplitude-m-s2", "-1"], "amplitude_m_s2"),
        (
            vec!["--config", "/nonexistent/c.toml"],
            "/nonexistent/c.toml",
        ),
        (vec!["--config", &bad_toml], "line 2"),
        (
            vec!["--sensors", "/nonexistent/s.toml"],
            "/nonexistent/s.toml",
        ),
    ];
    for (args, needle) in cases {
        let out = synth(&[&args[..], &["--out", &out_csv]].concat());
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {stderr}");
        assert!(
            stderr.contains(needle),
            "{args:?}: `{needle}` not in {stderr}"
        );
        assert!(!dir.path().join("x.csv").exists(), "{args:?} wrote output");
    }
    // Missing --out is a usage error.
    let out = synth(&[]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--out"));
}

#[test]
fn free_decay_in_the_written_csv_has_the_modal_frequency_and_damping() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("one.csv");
    for (spec, freq, zeta) in [
        ("2.2:0.015:1:135", 2.2, 0.015),
        ("4.35:0.012:2:75", 4.35, 0.012),
    ] {
        let out = synth(&[
            "--out",
            &path.display().to_string(),
            "--modes",
            spec,
            "--noise-rms-m-s2",
            "0",
            "--swing-amplitude-m-s2",
            "0",
        ]);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let (_, columns) = parse_csv(&path);
        // Free decay from t = 7.5 s (the jump at 5 s lasts 1.2 s) for 15 s, channel s1.
        let fs = 128.0;
        let x = &columns[1][(7.5 * fs) as usize..(22.5 * fs) as usize];
        let (fd, z) = prony(x, 1.0 / fs);
        let fd_exact = freq * (1.0_f64 - zeta * zeta).sqrt();
        // The only error is the rounding to 7 significant digits (at most 5e-7 relative per
        // value); measured: 1e-8 in frequency, 2e-8 in damping.
        assert!(
            (fd - fd_exact).abs() < 2e-7 * freq,
            "{spec}: damped frequency {fd} vs {fd_exact}"
        );
        assert!((z - zeta).abs() < 2e-7, "{spec}: damping {z} vs {zeta}");
        // Logarithmic decrement over one period, from the same fit.
        let delta = std::f64::consts::TAU * z / (1.0 - z * z).sqrt();
        let delta_exact = std::f64::consts::TAU * zeta / (1.0 - zeta * zeta).sqrt();
        assert!(
            (delta - delta_exact).abs() < 2e-6,
            "{spec}: log decrement {delta}"
        );
    }
}

#[test]
fn written_channels_follow_the_cos_n_theta_pattern_of_each_mode() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("one.csv");
    let angles = [0.0, 90.0, 180.0, 270.0];
    for mode in ImpulseTest::enterprise().modes() {
        let spec = format!(
            "{}:{}:{}:{}",
            mode.frequency_hz, mode.damping_ratio, mode.nodal_diameter, mode.orientation_deg
        );
        let out = synth(&[
            "--out",
            &path.display().to_string(),
            "--modes",
            &spec,
            "--noise-rms-m-s2",
            "0",
            "--swing-amplitude-m-s2",
            "0",
        ]);
        assert!(out.status.success());
        let (_, columns) = parse_csv(&path);
        let shape = |a: f64| mode.shape(a, SensorDirection::Normal);
        let reference = 1 + angles
            .iter()
            .enumerate()
            .max_by(|a, b| shape(*a.1).abs().total_cmp(&shape(*b.1).abs()))
            .map(|(i, _)| i)
            .unwrap_or(0);
        let ref_angle = angles[reference - 1];
        let peak_row = (0..columns[reference].len())
            .max_by(|&i, &j| {
                columns[reference][i]
                    .abs()
                    .total_cmp(&columns[reference][j].abs())
            })
            .unwrap();
        let ref_value = columns[reference][peak_row];
        for (c, &angle) in angles.iter().enumerate() {
            let ratio = columns[c + 1][peak_row] / ref_value;
            let expected = (f64::from(mode.nodal_diameter) * (angle - mode.orientation_deg))
                .to_radians()
                .cos()
                / (f64::from(mode.nodal_diameter) * (ref_angle - mode.orientation_deg))
                    .to_radians()
                    .cos();
            assert!(
                (ratio - expected).abs() < 2e-6,
                "{spec}, sensor at {angle} deg: {ratio} vs {expected}"
            );
        }
    }
}

#[test]
fn noise_in_the_written_csv_has_the_requested_rms() {
    let dir = tempfile::tempdir().unwrap();
    let config = dir.path().join("noise.toml");
    std::fs::write(
        &config,
        "mode = []\njump = []\nduration_s = 120.0\n[gondola_swing]\namplitude_m_s2 = 0.0\n",
    )
    .unwrap();
    let path = dir.path().join("noise.csv");
    let out = synth(&[
        "--config",
        &config.display().to_string(),
        "--out",
        &path.display().to_string(),
        "--noise-rms-m-s2",
        "0.05",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let (_, columns) = parse_csv(&path);
    for ch in &columns[1..] {
        let n = ch.len() as f64;
        let rms = (ch.iter().map(|v| v * v).sum::<f64>() / n).sqrt();
        // Relative standard error of a Gaussian sample RMS: 1 / sqrt(2 N) = 1.8e-3 here.
        assert!(
            (rms / 0.05 - 1.0).abs() < 4.0 / (2.0 * n).sqrt(),
            "rms {rms}"
        );
    }
}
