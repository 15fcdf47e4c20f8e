//! Regression tests for the hardening issue: each reproducer becomes a test asserting the exit
//! status and the message (the binary is run as a user would).

mod update_common;

use std::path::Path;
use std::process::{Command, Output};

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_enterprise-modal"))
}

fn run(args: &[&str], dir: &Path) -> Output {
    bin().args(args).current_dir(dir).output().unwrap()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn repo(p: &str) -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join(p)
        .display()
        .to_string()
}

/// A clean SYNTHETIC 2-channel recording (128 Hz, 1.6 and 2.2 Hz decaying sines plus a
/// deterministic noise-like sequence), `rows` rows, with `edit(row, line)` applied to each line.
fn recording(rows: usize, edit: impl Fn(usize, String) -> String) -> String {
    let mut z = 0.3_f64;
    let mut s = String::from("time,s1,s2\n");
    for k in 0..rows {
        let t = k as f64 / 128.0;
        z = 3.99 * z * (1.0 - z);
        let a = (-0.1 * t).exp() * (2.0 * std::f64::consts::PI * 1.6 * t).sin();
        let b = (-0.1 * t).exp() * (2.0 * std::f64::consts::PI * 2.2 * t).cos();
        let line = format!(
            "{t},{:.6},{:.6}",
            a + 0.01 * (z - 0.5),
            b - 0.01 * (z - 0.5)
        );
        s.push_str(&edit(k, line));
        s.push('\n');
    }
    s
}

#[test]
fn a_stray_quote_is_an_error_where_it_opened_not_swallowed_rows() {
    let dir = tempfile::tempdir().unwrap();
    let text = recording(4000, |k, l| if k == 2998 { format!("{l}\"") } else { l }).replacen(
        "time,s1,s2",
        "time,s1,\"s2",
        1,
    );
    std::fs::write(dir.path().join("rec.csv"), text).unwrap();
    let o = run(
        &["--quiet", "identify", "rec.csv", "--out", "out"],
        dir.path(),
    );
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(
        e.contains("rec.csv, line 1, column 9: this quote is not closed on its line"),
        "{e}"
    );
    assert!(
        !dir.path().join("out").exists(),
        "nothing may be created for bad input"
    );
}

#[test]
fn a_header_with_a_control_character_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let text = recording(600, |_, l| l).replacen("time,s1,s2", "time,s1,\"s\t2\"", 1);
    std::fs::write(dir.path().join("rec.csv"), text).unwrap();
    let o = run(&["--quiet", "identify", "rec.csv"], dir.path());
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("line 1, column 3: the column name holds a control character (U+0009)"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn overload_values_are_refused_with_their_line_or_masked() {
    let dir = tempfile::tempdir().unwrap();
    let text = recording(3000, |k, l| {
        if k == 1500 {
            l.rsplit_once(',')
                .map(|(a, _)| format!("{a},1.7e308"))
                .unwrap()
        } else {
            l
        }
    });
    std::fs::write(dir.path().join("rec.csv"), text).unwrap();
    let o = run(
        &["--quiet", "identify", "rec.csv", "--out", "a"],
        dir.path(),
    );
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(
        e.contains("rec.csv, line 1502, column 3 (s2): sample 1.7e308")
            && e.contains("beyond the limit +-1e6")
            && e.contains("--spikes mask"),
        "{e}"
    );
    // Masked: the analysis runs and the warning names the line.
    let o = run(
        &[
            "--quiet", "identify", "rec.csv", "--spikes", "mask", "--out", "b",
        ],
        dir.path(),
    );
    let e = stderr(&o);
    assert!(
        e.contains("channel `s2`: 1 sample masked") && e.contains("line 1502"),
        "{e}"
    );
    let modes = std::fs::read_to_string(dir.path().join("b/modes.json")).unwrap();
    assert!(
        modes.contains("line 1502"),
        "the warning belongs in modes.json too"
    );
    // A configured limit below the data refuses it.
    let o = run(
        &["--quiet", "identify", "rec.csv", "--max-abs", "0.5"],
        dir.path(),
    );
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("beyond the limit +-5e-1"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn an_isolated_spike_is_named_by_its_line() {
    let dir = tempfile::tempdir().unwrap();
    let text = recording(3000, |k, l| {
        if k == 2000 {
            let (t, rest) = l.split_once(',').unwrap();
            let (_, b) = rest.split_once(',').unwrap();
            format!("{t},1e154,{b}")
        } else {
            l
        }
    });
    std::fs::write(dir.path().join("rec.csv"), &text).unwrap();
    let o = run(
        &["--quiet", "identify", "rec.csv", "--out", "a"],
        dir.path(),
    );
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("line 2002, column 2 (s1): sample 1e154"),
        "{}",
        stderr(&o)
    );
    // A spike within the physical range is found by the spike test.
    let text = text.replace(",1e154,", ",250,");
    std::fs::write(dir.path().join("rec.csv"), &text).unwrap();
    let o = run(
        &["--quiet", "identify", "rec.csv", "--out", "a"],
        dir.path(),
    );
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("line 2002, column 2 (s1): sample 2.5e2, an isolated spike"),
        "{}",
        stderr(&o)
    );
    // Streaming reports the same line.
    let o = run(
        &["--quiet", "identify", "rec.csv", "--stream", "--out", "a"],
        dir.path(),
    );
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("line 2002, column 2 (s1)"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn a_header_of_100000_columns_is_read() {
    // Used to take 70 s (a search for duplicates per column); now linear. No timing asserted
    // here (timings belong in benchmarks), but a quadratic parser would make this test crawl.
    let dir = tempfile::tempdir().unwrap();
    let n = 100_000;
    let mut text = String::from("time");
    for c in 0..n {
        text.push_str(&format!(",c{c}"));
    }
    text.push('\n');
    for r in 0..3 {
        text.push_str(&format!("{r}"));
        for c in 0..n {
            text.push_str(if (r + c) % 2 == 0 { ",1" } else { ",2" });
        }
        text.push('\n');
    }
    let path = dir.path().join("wide.csv");
    std::fs::write(&path, text).unwrap();
    let rec = enterprise_modal::ingest::read_recording(
        &path,
        &enterprise_modal::ingest::IngestOptions::default(),
    )
    .unwrap();
    assert_eq!(rec.channels.len(), n);
    assert_eq!(rec.len(), 3);
}

#[test]
fn outputs_that_are_inputs_are_refused_before_any_work() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::write(d.join("spectra.csv"), recording(600, |_, l| l)).unwrap();
    let o = run(&["identify", "spectra.csv", "--out", "."], d);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("the output `spectra.csv` is the input `spectra.csv`")
            && stderr(&o).contains("overwrite its own input"),
        "{}",
        stderr(&o)
    );
    assert!(o.stdout.is_empty(), "refused before the analysis");
    // A hard link under the output's name is the same file.
    std::fs::create_dir(d.join("out")).unwrap();
    std::fs::hard_link(d.join("spectra.csv"), d.join("out/modes.json")).unwrap();
    let o = run(&["identify", "spectra.csv", "--out", "out"], d);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("under another name or link"),
        "{}",
        stderr(&o)
    );
    let before = std::fs::read(d.join("spectra.csv")).unwrap();
    assert_eq!(before, std::fs::read(d.join("out/modes.json")).unwrap());

    // modes modes.json --out .
    std::fs::copy(repo("models/enterprise-wheel.toml"), d.join("modes.json")).unwrap();
    let o = run(&["modes", "modes.json", "--out", "."], d);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("`modes.json` is the input"),
        "{}",
        stderr(&o)
    );

    // synth --config run.synth.json --out run.csv: the sidecar would overwrite the config.
    let o = run(&["--quiet", "synth", "--out", "run.csv"], d);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let o = run(
        &["synth", "--config", "run.synth.json", "--out", "run.csv"],
        d,
    );
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("--params-out") && stderr(&o).contains("run.synth.json"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn an_update_job_whose_model_is_its_own_output_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let model = enterprise_modal::fe::enterprise::generate(&update_common::small_config()).unwrap();
    std::fs::create_dir(d.join("step1")).unwrap();
    std::fs::write(
        d.join("step1/updated-model.toml"),
        enterprise_modal::fe::model_file::model_to_toml(&model),
    )
    .unwrap();
    let job = update_common::small_job(
        "[[targets.modes]]\nfrequency_hz = 1.0\n",
        &[1.0e7, 1.0e8, 1.1],
        "",
    )
    .replace(
        &format!("generator = {}", update_common::SMALL_GENERATOR),
        "file = \"step1/updated-model.toml\"",
    );
    std::fs::write(d.join("job.toml"), job).unwrap();
    let o = run(&["update", "job.toml", "--out", "step1"], d);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("the output `step1/updated-model.toml` is the input"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn an_update_that_pairs_no_target_fails_with_exit_one() {
    let dir = tempfile::tempdir().unwrap();
    let job = update_common::small_job(
        "[[targets.modes]]\nfrequency_hz = 900.0\nnodal_diameter = 1\n",
        &[1.0e7, 1.0e8, 1.1],
        "",
    );
    std::fs::write(dir.path().join("job.toml"), job).unwrap();
    let o = run(&["--quiet", "update", "job.toml", "--out", "u"], dir.path());
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("no target is paired with a model mode at the start values")
            && stderr(&o).contains("900.0000 Hz (n = 1)"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn referenced_files_must_be_regular_and_utf8() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let job = update_common::small_job(
        "[[targets.modes]]\nfrequency_hz = 1.0\n",
        &[1.0e7, 1.0e8, 1.1],
        "",
    );
    let zero = job.replace(
        &format!("generator = {}", update_common::SMALL_GENERATOR),
        "file = \"/dev/zero\"",
    );
    std::fs::write(d.join("job.toml"), zero).unwrap();
    let o = run(&["update", "job.toml", "--out", "u"], d);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("/dev/zero: is a device, FIFO or socket, not a regular file"),
        "{}",
        stderr(&o)
    );
    let mut bad = job.into_bytes();
    let at = bad.iter().position(|&b| b == b'\n').unwrap();
    bad.splice(at + 1..at + 1, b"# caf\xE9\n".iter().copied());
    std::fs::write(d.join("job.toml"), bad).unwrap();
    let o = run(&["update", "job.toml", "--out", "u"], d);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("job.toml, line 2, column 6: invalid UTF-8 (byte 0xE9)"),
        "{}",
        stderr(&o)
    );
    let o = run(&["identify", "/dev/zero"], d);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("not a regular file"), "{}", stderr(&o));
}

#[test]
fn an_out_that_is_a_file_is_refused_before_the_analysis() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::write(d.join("taken"), b"x").unwrap();
    let o = run(
        &[
            "identify",
            &repo("measurements/enterprise-synthetic-jump.csv"),
            "--out",
            "taken",
        ],
        d,
    );
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("invalid parameter `--out`: `taken` exists and is not a directory"),
        "{}",
        stderr(&o)
    );
    assert!(o.stdout.is_empty(), "refused before the analysis");
}

#[test]
fn a_write_failure_part_way_exits_one_and_the_manifest_says_failed() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    // A directory where a result file goes: the rename fails after the analysis.
    std::fs::create_dir_all(d.join("out/spectra.csv")).unwrap();
    let o = run(
        &[
            "--quiet",
            "identify",
            &repo("measurements/enterprise-synthetic-jump.csv"),
            "--out",
            "out",
        ],
        d,
    );
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("cannot write out/spectra.csv"),
        "{}",
        stderr(&o)
    );
    let manifest = std::fs::read_to_string(d.join("out/run.json")).unwrap();
    assert!(manifest.contains("\"status\": \"failed\""), "{manifest}");
    assert!(
        !manifest.contains("\"path\": \"spectra.csv\""),
        "{manifest}"
    );
}

#[test]
fn a_second_run_into_a_busy_directory_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    std::fs::create_dir(&out).unwrap();
    let held = std::fs::File::open(&out).unwrap();
    held.lock().unwrap();
    let o = run(
        &[
            "--quiet",
            "identify",
            &repo("measurements/enterprise-synthetic-jump.csv"),
            "--out",
            "out",
        ],
        dir.path(),
    );
    assert_eq!(o.status.code(), Some(1));
    assert!(
        stderr(&o).contains("another enterprise-modal run is writing into out"),
        "{}",
        stderr(&o)
    );
    drop(held);
    let o = run(
        &[
            "--quiet",
            "identify",
            &repo("measurements/enterprise-synthetic-jump.csv"),
            "--out",
            "out",
        ],
        dir.path(),
    );
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
}

#[test]
fn the_manifest_lists_inputs_and_files_with_their_hashes() {
    let dir = tempfile::tempdir().unwrap();
    let o = run(
        &[
            "--quiet",
            "identify",
            &repo("measurements/enterprise-synthetic-jump.csv"),
            "--out",
            "out",
        ],
        dir.path(),
    );
    assert_eq!(o.status.code(), Some(0));
    let text = std::fs::read_to_string(dir.path().join("out/run.json")).unwrap();
    let m: serde_json::Value = serde_json::from_str(&text).unwrap();
    assert_eq!(m["format"], "enterprise-modal/run/v1");
    assert_eq!(m["status"], "complete");
    assert_eq!(m["command"][2], "identify");
    let input = &m["inputs"][0];
    let csv = std::fs::read(repo("measurements/enterprise-synthetic-jump.csv")).unwrap();
    assert_eq!(input["bytes"], csv.len());
    assert_eq!(input["sha256"].as_str().unwrap().len(), 64);
    let files = m["files"].as_array().unwrap();
    let mut names: Vec<&str> = files.iter().map(|f| f["path"].as_str().unwrap()).collect();
    names.sort();
    let mut on_disk: Vec<String> = std::fs::read_dir(dir.path().join("out"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n != "run.json")
        .collect();
    on_disk.sort();
    assert_eq!(
        names, on_disk,
        "the manifest lists exactly the files written"
    );
    for f in files {
        let bytes =
            std::fs::read(dir.path().join("out").join(f["path"].as_str().unwrap())).unwrap();
        assert_eq!(f["bytes"], bytes.len());
    }
}
