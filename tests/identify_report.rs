//! The identify reports: modes.json keeps the documented schema, spectra.csv its columns, and
//! every SVG is written (library level; the CLI tests are in identify_cli.rs).

mod identify_common;

use enterprise_modal::identify::{IdentifyOptions, identify};
use enterprise_modal::report::identify::write_identify_report;
use identify_common::enterprise_like::SynthTest;

#[test]
fn writes_modes_json_with_the_v1_schema_and_all_figures() {
    let test = SynthTest::default();
    let mut o = IdentifyOptions::new();
    o.band_hz = Some((1.0, 10.0));
    let res = identify(&test.recording(), Some(&test.layout()), &o).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("new").join("run");
    let written = write_identify_report(&res, Some(&test.layout()), &out).unwrap();
    for name in [
        "modes.json",
        "modes.csv",
        "modes.uff",
        "estimates.svg",
        "spectra.csv",
        "time_signals.svg",
        "spectra.svg",
        "stabilisation.svg",
        "modes_bandpassed.svg",
        "mode_shapes.svg",
    ] {
        assert!(written.iter().any(|p| p.ends_with(name)), "{name} missing");
    }
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("modes.json")).unwrap()).unwrap();
    assert_eq!(json["schema"], "enterprise-modal/identify/v1");
    let input = &json["input"];
    assert_eq!(input["file"], "synthetic-enterprise.csv");
    assert_eq!(input["sample_rate_hz"], 128.0);
    assert_eq!(input["duration_s"], 60.0);
    assert_eq!(
        input["channels"],
        serde_json::json!(["s1", "s2", "s3", "s4"])
    );
    assert_eq!(input["reference"], "s1");
    let modes = json["modes"].as_array().unwrap();
    assert_eq!(modes.len(), 4);
    let mut last = 0.0;
    for m in modes {
        let f = m["frequency_hz"].as_f64().unwrap();
        assert!(f > last, "modes sorted by frequency");
        last = f;
        assert!(m["damping_ratio"].as_f64().unwrap() > 0.0);
        // The reported numbers are the free-decay fit's (an impulse test), with standard
        // deviations, and say so; SSI's are beside them.
        assert_eq!(m["method"], "free_decay");
        assert_eq!(m["estimator"]["frequency"], "free_decay");
        assert_eq!(m["estimator"]["damping"], "free_decay");
        assert_eq!(m["estimator"]["shape"], "phase_bandpass");
        assert_eq!(m["estimator"]["std"], "free_decay_sandwich");
        assert_eq!(m["frequency_hz"], m["free_decay"]["frequency_hz"]);
        assert_eq!(m["free_decay"]["adopted"], true);
        assert!(m["free_decay"]["reason"].is_null());
        assert!(m["frequency_std_hz"].as_f64().unwrap() > 0.0);
        assert!(m["damping_std"].as_f64().unwrap() > 0.0);
        assert!(m["fdd"]["frequency_hz"].as_f64().is_some());
        assert!(m["mpc"].as_f64().unwrap() <= 1.0);
        assert!(m["nodal_diameter"].as_u64().is_some());
        let shape = m["shape"].as_array().unwrap();
        assert_eq!(shape.len(), 4);
        assert_eq!(shape[0]["channel"], "s1");
        assert!((shape[0]["amplitude"].as_f64().unwrap() - 1.0).abs() < 1e-12);
        assert!(shape[0]["phase_deg"].as_f64().unwrap().abs() < 1e-9);
        assert!(m["ssi"]["frequency_hz"].as_f64().is_some());
        assert!(m["ssi"]["damping_ratio"].as_f64().is_some());
    }
    assert!(json["warnings"].is_array());
    // What the free-decay refinement did: one event, its window, the noise stretch.
    let fd = &json["analysis"]["free_decay"];
    assert_eq!(fd["events_s"].as_array().map(Vec::len), Some(1));
    assert_eq!(fd["windows_s"].as_array().map(Vec::len), Some(1));
    assert_eq!(fd["adopted"], 4);
    assert_eq!(fd["converged"], true);
    assert!(fd["noise_s"].as_f64().unwrap() > 10.0);
    let csv = std::fs::read_to_string(out.join("spectra.csv")).unwrap();
    let header = csv.lines().next().unwrap();
    assert!(
        header.starts_with("frequency_hz,psd_s1_(m/s2)^2/Hz,"),
        "{header}"
    );
    assert!(header.ends_with("sv4_(m/s2)^2/Hz"), "{header}");
    assert_eq!(csv.lines().count(), 1 + res.spectra.lines());
    let shapes = std::fs::read_to_string(out.join("mode_shapes.svg")).unwrap();
    assert!(
        shapes.contains("saddle") && shapes.contains("half up"),
        "wheel plot titles"
    );
    let bp = std::fs::read_to_string(out.join("modes_bandpassed.svg")).unwrap();
    assert!(bp.contains("time (s)"));
    // modes.csv: one row per mode, the same numbers.
    let table = std::fs::read_to_string(out.join("modes.csv")).unwrap();
    let rows: Vec<&str> = table.lines().collect();
    assert_eq!(rows.len(), 1 + modes.len());
    assert!(rows[0].starts_with("mode,frequency_hz,frequency_std_hz,damping_ratio,damping_std,"));
    for (row, m) in rows[1..].iter().zip(modes) {
        let cells: Vec<&str> = row.split(',').collect();
        assert_eq!(cells.len(), rows[0].split(',').count());
        let f: f64 = cells[1].parse().unwrap();
        assert_eq!(f, m["frequency_hz"].as_f64().unwrap());
        assert_eq!(cells[5], "free_decay");
    }
    // The singular values are named SV1.., never like the sensors s1..
    let spectra = std::fs::read_to_string(out.join("spectra.svg")).unwrap();
    assert!(spectra.contains("SV1 (singular value)"));
}
