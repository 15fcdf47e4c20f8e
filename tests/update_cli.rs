//! `enterprise-modal update` end to end on the small wheel: a model file and an identify-style
//! `modes.json` written to a temporary directory, the job run through the binary, the outputs
//! read back (the updated model with the `modes`-readable model reader).

mod update_common;

use std::process::Command;

use enterprise_modal::fe::enterprise::generate;
use enterprise_modal::fe::model_file::{model_to_toml, read_model};
use update_common::*;

const TRUE: [f64; 3] = [2.5e7, 5.0e7, 0.9];

fn identify_json(
    state: &enterprise_modal::update::evaluate::ModalState,
    modes: &[usize],
) -> String {
    // An identify result: amplitudes relative to s1 (the reference), phases 0 / 180 deg.
    let entries: Vec<String> = modes
        .iter()
        .map(|&j| {
            let shape = &state.sensor_shapes[j];
            let reference = shape
                .iter()
                .copied()
                .fold(0.0_f64, |a, b| if b.abs() > a.abs() { b } else { a });
            let comps: Vec<String> = shape
                .iter()
                .enumerate()
                .map(|(i, v)| {
                    let r = v / reference;
                    format!(
                        "{{ \"channel\": \"s{}\", \"amplitude\": {:?}, \"phase_deg\": {:?} }}",
                        i + 1,
                        r.abs(),
                        if r < 0.0 { 180.0 } else { 0.0 }
                    )
                })
                .collect();
            format!(
                "{{ \"frequency_hz\": {:?}, \"damping_ratio\": 0.01, \"nodal_diameter\": {}, \"shape\": [{}] }}",
                state.frequencies_hz[j],
                state.nodal_diameters[j].map_or("null".to_string(), |n| n.to_string()),
                comps.join(", ")
            )
        })
        .collect();
    format!(
        "{{ \"schema\": \"enterprise-modal/identify/v1\", \"modes\": [{}] }}",
        entries.join(",\n")
    )
}

#[test]
fn update_command_writes_a_model_that_reads_back() {
    let dir = tempfile::tempdir().unwrap();
    let (_, truth) = small_modes(&TRUE, 12);
    let mut modes = bending_modes(&truth, 1, 2);
    modes.extend(bending_modes(&truth, 2, 2));
    // The identify result lives elsewhere: `--modes-json` replaces the job's `modes_json`
    // (which names a file that does not exist, so the override must be what is read).
    std::fs::create_dir(dir.path().join("id")).unwrap();
    let modes_json = dir.path().join("id").join("modes.json");
    std::fs::write(&modes_json, identify_json(&truth, &modes)).unwrap();
    let model = generate(&small_config()).unwrap();
    std::fs::write(dir.path().join("small-wheel.toml"), model_to_toml(&model)).unwrap();
    let job = small_job("modes_json = \"not-there/modes.json\"\n", &[1.0e7, 1.0e8, 1.1], "[pairing]\nmodes = 12\nshift_hz = 0.3\n\n[[starts]]\nmain_beam_torsion_n_m_per_rad = 4.0e7\n")
        .replace(
            &format!("generator = {SMALL_GENERATOR}"),
            "file = \"small-wheel.toml\"",
        );
    let job_path = dir.path().join("job.toml");
    std::fs::write(&job_path, &job).unwrap();
    let out = dir.path().join("out");
    let run = Command::new(env!("CARGO_BIN_EXE_enterprise-modal"))
        .args([
            "update",
            job_path.to_str().unwrap(),
            "--modes-json",
            modes_json.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&run.stdout);
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert!(run.status.success(), "stdout:\n{stdout}\nstderr:\n{stderr}");
    assert!(stdout.contains("iter"), "progress missing:\n{stdout}");
    assert!(stdout.contains("main_beam_torsion_n_m_per_rad"), "{stdout}");
    for f in [
        "updated-model.toml",
        "update.json",
        "convergence.svg",
        "parameters.svg",
        "mac-before.svg",
        "mac-after.svg",
        "frequencies.svg",
    ] {
        let p = out.join(f);
        assert!(p.exists(), "{f} missing");
        if f.ends_with(".svg") {
            let s = std::fs::read_to_string(&p).unwrap();
            assert!(s.starts_with("<svg") && s.contains("<text"), "{f}");
        }
    }
    // The updated model reads back with the model reader and carries the recovered values.
    let (updated, _) = read_model(&out.join("updated-model.toml")).unwrap();
    for (k, n) in tuned().iter().enumerate() {
        let v = updated.parameter(n).unwrap().value;
        assert!(
            (v / TRUE[k] - 1.0).abs() < 1e-5,
            "{n} = {v}, true {}",
            TRUE[k]
        );
    }
    // update.json: schema, parameters, targets before/after, history, identifiability, runs.
    let doc: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("update.json")).unwrap()).unwrap();
    assert_eq!(doc["schema"], "enterprise-modal/update/v1");
    assert_eq!(doc["parameters"].as_array().unwrap().len(), 3);
    assert!(doc["parameters"][0]["final"].as_f64().unwrap() > 0.0);
    let targets = doc["targets"].as_array().unwrap();
    assert_eq!(targets.len(), 4);
    for t in targets {
        assert!(t["before"]["model_frequency_hz"].as_f64().is_some());
        assert!(t["after"]["relative_error"].as_f64().unwrap().abs() < 1e-5);
        assert!(t["after"]["mac"].as_f64().unwrap() > 0.999);
    }
    assert!(doc["objective"]["history"].as_array().unwrap().len() > 1);
    assert_eq!(doc["runs"].as_array().unwrap().len(), 2);
    assert_eq!(doc["status"]["converged"], true);
    assert!(
        doc["identifiability"]["final"]["singular_values"]
            .as_array()
            .unwrap()
            .len()
            == 3
    );
    assert!(
        doc["identifiability"]["final"]["condition_number"]
            .as_f64()
            .unwrap()
            >= 1.0
    );

    // --quiet prints nothing on stdout.
    let quiet = Command::new(env!("CARGO_BIN_EXE_enterprise-modal"))
        .args([
            "--quiet",
            "update",
            job_path.to_str().unwrap(),
            "--out",
            dir.path().join("out2").to_str().unwrap(),
            "--single-start",
            "--method",
            "lbfgs",
            "--modes-json",
            modes_json.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert!(
        quiet.status.success(),
        "{}",
        String::from_utf8_lossy(&quiet.stderr)
    );
    assert!(
        quiet.stdout.is_empty(),
        "{}",
        String::from_utf8_lossy(&quiet.stdout)
    );
    // Without the override the job's own path is read, relative to the job file.
    let missing = Command::new(env!("CARGO_BIN_EXE_enterprise-modal"))
        .args(["update", job_path.to_str().unwrap(), "--out"])
        .arg(dir.path().join("out3"))
        .output()
        .unwrap();
    assert_eq!(missing.status.code(), Some(2));
    let err = String::from_utf8_lossy(&missing.stderr);
    assert!(
        err.contains(&dir.path().join("not-there").display().to_string()),
        "{err}"
    );
}

#[test]
fn bad_job_exits_with_two_and_names_the_key() {
    let dir = tempfile::tempdir().unwrap();
    let job = small_job(
        "[[targets.modes]]\nfrequency_hz = 2.0\n",
        &[1.0e7, 1.0e8, 5.0],
        "",
    );
    let job_path = dir.path().join("bad.toml");
    std::fs::write(&job_path, job).unwrap();
    let run = Command::new(env!("CARGO_BIN_EXE_enterprise-modal"))
        .args([
            "update",
            job_path.to_str().unwrap(),
            "--out",
            dir.path().join("o").to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert_eq!(run.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert!(stderr.contains("parameters[2].start"), "{stderr}");
    assert!(!dir.path().join("o").exists(), "no output for a bad job");
    // An unknown --start name.
    let good = small_job(
        "[[targets.modes]]\nfrequency_hz = 2.0\n",
        &[1.0e7, 1.0e8, 1.0],
        "",
    );
    std::fs::write(&job_path, good).unwrap();
    let run = Command::new(env!("CARGO_BIN_EXE_enterprise-modal"))
        .args(["update", job_path.to_str().unwrap(), "--start", "nothing=3"])
        .output()
        .unwrap();
    assert_eq!(run.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&run.stderr);
    // The library's `start`, spelled as the flag; said once.
    assert!(
        stderr.starts_with(
            "error: invalid parameter `--start`: `nothing` is not tuned by the job; it tunes: "
        ),
        "{stderr}"
    );
    assert_eq!(stderr.matches("invalid parameter").count(), 1, "{stderr}");
}
