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
