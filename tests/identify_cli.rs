//! `enterprise-modal identify` end to end: every bad input gives exit code 2 and a message
//! naming what is wrong.

use std::process::{Command, Output};

fn identify(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_enterprise-modal"))
        .arg("identify")
        .args(args)
        .output()
        .expect("the binary runs")
}

fn assert_bad_input(out: &Output, needles: &[&str]) {
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "stderr: {stderr}");
    for n in needles {
        assert!(stderr.contains(n), "`{n}` not in: {stderr}");
    }
}

#[test]
fn help_names_units() {
    let out = identify(&["--help"]);
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    for flag in ["--band", "--sensors", "--force", "--segment-s", "Hz"] {
        assert!(text.contains(flag), "{flag} missing from help");
    }
}

#[test]
fn bad_flags_exit_2_naming_the_flag() {
    let csv = "run.csv";
    assert_bad_input(
        &identify(&[csv, "--band", "5:1"]),
        &["--band", "upper edge"],
    );
    assert_bad_input(&identify(&[csv, "--band", "abc"]), &["--band", "LO:HI"]);
    assert_bad_input(&identify(&[csv, "--overlap", "2"]), &["--overlap", "0.95"]);
    assert_bad_input(
        &identify(&[csv, "--window", "kaiser"]),
        &["--window", "kaiser"],
    );
    assert_bad_input(&identify(&[csv, "--detrend", "cubic"]), &["--detrend"]);
    assert_bad_input(&identify(&[csv, "--excitation", "wind"]), &["--excitation"]);
    assert_bad_input(&identify(&[csv, "--modes", "0"]), &["--modes"]);
    assert_bad_input(&identify(&[csv, "--freqs", "1.6,-2"]), &["--freqs"]);
    assert_bad_input(
        &identify(&[csv, "--modes", "3", "--freqs", "1.6,2.2"]),
        &["--modes", "--freqs"],
    );
    assert_bad_input(&identify(&[csv, "--units", "furlongs"]), &["--units"]);
    assert_bad_input(&identify(&[csv, "--segment-s", "0"]), &["--segment-s"]);
    assert_bad_input(&identify(&[]), &["FILE"]);
}

#[test]
fn missing_and_malformed_sensor_layouts_exit_2_naming_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let missing = dir.path().join("nowhere.toml");
    assert_bad_input(
        &identify(&["run.csv", "--sensors", missing.to_str().unwrap()]),
        &["nowhere.toml"],
    );
    let bad = dir.path().join("bad.toml");
    std::fs::write(
        &bad,
        "[[sensor]]\nchannel = \"s1\"\nboom_angle_deg = 0\ndirection = \"sideways\"\n",
    )
    .unwrap();
    assert_bad_input(
        &identify(&["run.csv", "--sensors", bad.to_str().unwrap()]),
        &["bad.toml", "line"],
    );
}

fn write(dir: &std::path::Path, name: &str, text: &str) -> String {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p.to_str().unwrap().to_string()
}

#[test]
fn shipped_synthetic_jump_gives_the_four_modes_and_nodal_diameters() {
    let root = env!("CARGO_MANIFEST_DIR");
    let csv = format!("{root}/measurements/enterprise-synthetic-jump.csv");
    let sensors = format!("{root}/measurements/enterprise-sensors.toml");
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("jump");
    let o = identify(&[
        &csv,
        "--sensors",
        &sensors,
        "--band",
        "1:10",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(
        stdout.contains("f FDD Hz") && stdout.contains("modes.json"),
        "{stdout}"
    );
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("modes.json")).unwrap()).unwrap();
    let modes = json["modes"].as_array().unwrap();
    let truth = [(1.59968, 1), (2.19975, 1), (3.9998, 2), (4.34969, 2)];
    assert_eq!(modes.len(), 4, "{json}");
    for (m, (f, n)) in modes.iter().zip(truth) {
        let got = m["frequency_hz"].as_f64().unwrap();
        assert!((got / f - 1.0).abs() < 0.005, "{got} vs {f}");
        assert_eq!(m["nodal_diameter"].as_u64(), Some(n), "{m}");
        let ssi = m["ssi"]["frequency_hz"].as_f64().unwrap();
        assert!((ssi / f - 1.0).abs() < 0.005, "SSI {ssi} vs {f}");
    }
    for name in [
        "spectra.csv",
        "spectra.svg",
        "stabilisation.svg",
        "mode_shapes.svg",
    ] {
        assert!(out.join(name).exists(), "{name}");
    }
}

#[test]
fn malformed_csvs_exit_2_naming_file_line_and_column() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let out = d.join("out");
    let out = out.to_str().unwrap();
    let good_rows: String = (0..400)
        .map(|k| {
            format!(
                "{},{},{}\n",
                k as f64 / 100.0,
                (k as f64 * 0.3).sin(),
                (k as f64 * 0.2).cos()
            )
        })
        .collect();
    // A non-numeric cell on data line 3 (file line 4).
    let mut bad = String::from("time,s1,s2\n");
    for (i, row) in good_rows.lines().enumerate() {
        if i == 2 {
            bad.push_str("0.02,abc,1.0\n");
        } else {
            bad.push_str(row);
            bad.push('\n');
        }
    }
    let p = write(d, "text.csv", &bad);
    assert_bad_input(
        &identify(&[&p, "--out", out]),
        &["text.csv", "line 4", "abc"],
    );
    // A ragged row.
    let ragged = format!("time,s1,s2\n{}0.5,1.0\n", &good_rows);
    let p = write(d, "ragged.csv", &ragged);
    assert_bad_input(&identify(&[&p, "--out", out]), &["ragged.csv", "line"]);
    // A single channel: identify needs two.
    let one: String = std::iter::once("time,s1\n".to_string())
        .chain((0..400).map(|k| format!("{},{}\n", k as f64 / 100.0, (k as f64 * 0.3).sin())))
        .collect();
    let p = write(d, "one.csv", &one);
    assert_bad_input(&identify(&[&p, "--out", out]), &["one.csv", "2"]);
    // A flat channel.
    let flat: String = std::iter::once("time,s1,s2\n".to_string())
        .chain((0..400).map(|k| format!("{},{},1.0\n", k as f64 / 100.0, (k as f64 * 0.3).sin())))
        .collect();
    let p = write(d, "flat.csv", &flat);
    assert_bad_input(&identify(&[&p, "--out", out]), &["flat.csv", "s2"]);
    // Unknown reference and force channels name what there is.
    let p = write(d, "good.csv", &format!("time,s1,s2\n{good_rows}"));
    assert_bad_input(
        &identify(&[&p, "--reference", "s9", "--out", out]),
        &["--reference", "s9", "s1"],
    );
    assert_bad_input(
        &identify(&[&p, "--force", "hammer", "--out", out]),
        &["--force", "hammer"],
    );
    // A band above Nyquist (50 Hz here) and a segment longer than the record.
    assert_bad_input(
        &identify(&[&p, "--band", "60:70", "--out", out]),
        &["--band", "Nyquist"],
    );
    assert_bad_input(
        &identify(&[&p, "--segment-s", "100", "--out", out]),
        &["--segment-s"],
    );
    // A missing file.
    let missing = d.join("absent.csv");
    assert_bad_input(
        &identify(&[missing.to_str().unwrap(), "--out", out]),
        &["absent.csv"],
    );
    assert!(!d.join("out").join("modes.json").exists());
}

/// SYNTHETIC record of the randomised suite (seed 208: a saddle pair at 3.645 / 3.845 Hz that
/// the four sensors 90 deg apart see with one shape, SSI-cov misses the weaker one) through
/// the command line: the partner search in the free decays reports it as a mode flagged
/// `decay_partner`, with the shape of its amplitudes, and `--no-decay-partner` skips it.
#[test]
fn the_partner_found_in_the_free_decays_reaches_modes_json_and_the_flag_skips_it() {
    use enterprise_modal::synth::csv::recording_to_csv;
    use enterprise_modal::synth::random::{RandomTestRanges, random_enterprise_test};
    let root = env!("CARGO_MANIFEST_DIR");
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    let test = random_enterprise_test(208, &RandomTestRanges::default()).unwrap();
    let csv = write(
        dir,
        "seed208.csv",
        &recording_to_csv(&test.generate().unwrap()),
    );
    let sensors = format!("{root}/measurements/enterprise-sensors.toml");
    let weak = test.expected_modes()[3].frequency_hz;
    let run = |out: &str, extra: &[&str]| -> serde_json::Value {
        let out = dir.join(out);
        let mut args = vec![
            csv.as_str(),
            "--sensors",
            &sensors,
            "--out",
            out.to_str().unwrap(),
        ];
        args.extend_from_slice(extra);
        let o = identify(&args);
        assert_eq!(
            o.status.code(),
            Some(0),
            "{}",
            String::from_utf8_lossy(&o.stderr)
        );
        serde_json::from_str(&std::fs::read_to_string(out.join("modes.json")).unwrap()).unwrap()
    };
    let near = |j: &serde_json::Value| -> Vec<serde_json::Value> {
        j["modes"]
            .as_array()
            .unwrap()
            .iter()
            .filter(|m| (m["frequency_hz"].as_f64().unwrap() / weak - 1.0).abs() < 0.005)
            .cloned()
            .collect()
    };
    let with = run("with", &[]);
    let found = near(&with);
    assert_eq!(found.len(), 1, "{:#?}", with["modes"]);
    let flags: Vec<&str> = found[0]["flags"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| f.as_str().unwrap())
        .collect();
    assert!(flags.contains(&"decay_partner"), "{flags:?}");
    assert_eq!(found[0]["estimator"]["shape"], "free_decay_amplitudes");
    assert_eq!(found[0]["estimator"]["frequency"], "free_decay");
    assert_eq!(found[0]["nodal_diameter"], 2);
    let tests = with["analysis"]["free_decay"]["partner_tests"]
        .as_array()
        .unwrap();
    assert!(tests.iter().any(|t| t["kept"] == true), "{tests:?}");

    let without = run("without", &["--no-decay-partner"]);
    assert!(near(&without).is_empty(), "{:#?}", without["modes"]);
}
