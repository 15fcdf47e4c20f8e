//! Every command's `index.html`: it shows exactly the figures the run wrote, links only files
//! that exist, its key table has a row per result, and the manifest lists it.

use std::path::Path;
use std::process::Command;

fn run(args: &[&str]) {
    let out = Command::new(env!("CARGO_BIN_EXE_enterprise-modal"))
        .args(args)
        .arg("--quiet")
        .output()
        .expect("the binary runs");
    assert!(
        out.status.success(),
        "{args:?} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// The `href`/`src` targets of a page.
fn links(html: &str) -> Vec<String> {
    let mut found = Vec::new();
    for attr in ["href=\"", "src=\""] {
        for piece in html.split(attr).skip(1) {
            if let Some(end) = piece.find('"') {
                found.push(piece[..end].replace("&amp;", "&"));
            }
        }
    }
    found
}

fn manifest_outputs(dir: &Path) -> Vec<String> {
    let text = std::fs::read_to_string(dir.join("run.json")).expect("run.json");
    let doc: serde_json::Value = serde_json::from_str(&text).expect("run.json is JSON");
    doc["files"]
        .as_array()
        .expect("files")
        .iter()
        .filter_map(|o| o["path"].as_str())
        .map(|p| {
            Path::new(p)
                .file_name()
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or_default()
        })
        .collect()
}

fn check_page(dir: &Path) -> String {
    let html = std::fs::read_to_string(dir.join("index.html")).expect("index.html written");
    assert!(html.starts_with("<!DOCTYPE html>"));
    assert!(!html.contains("key tables not available"), "{html}");
    let written = manifest_outputs(dir);
    assert!(written.iter().any(|n| n == "index.html"), "{written:?}");
    for link in links(&html) {
        assert!(
            dir.join(&link).is_file(),
            "index.html links `{link}`, not there"
        );
    }
    for svg in written.iter().filter(|n| n.ends_with(".svg")) {
        assert!(
            html.contains(&format!("src=\"{svg}\"")),
            "figure {svg} is not shown"
        );
    }
    for file in written.iter().filter(|n| *n != "index.html") {
        assert!(
            html.contains(&format!("href=\"{file}\"")),
            "{file} not linked"
        );
    }
    html
}

#[test]
fn identify_page_shows_every_figure_and_one_row_per_mode() {
    let tmp = tempfile::tempdir().expect("temp dir");
    let out = tmp.path().join("id");
    // A figure left by an earlier run must not appear as this run's.
    std::fs::create_dir_all(&out).expect("mkdir");
    std::fs::write(out.join("stale.svg"), "<svg/>").expect("stale file");
    let root = env!("CARGO_MANIFEST_DIR");
    run(&[
        "identify",
        &format!("{root}/measurements/enterprise-synthetic-jump.csv"),
        "--sensors",
        &format!("{root}/measurements/enterprise-sensors.toml"),
        "--out",
        out.to_str().expect("utf-8 path"),
    ]);
    let html = check_page(&out);
    assert!(!html.contains("stale.svg"));
    let modes: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("modes.json")).expect("modes.json"))
            .expect("JSON");
    let n = modes["modes"].as_array().expect("modes").len();
    let table = html
        .split("<caption>Identified modes")
        .nth(1)
        .and_then(|t| t.split("</table>").next())
        .expect("the modes table");
    // Header row plus one row per mode.
    assert_eq!(table.matches("<tr>").count(), n + 1);
    // The reported frequency of the first n = 1 mode, as modes.json has it (5 digits).
    let f = modes["modes"][1]["frequency_hz"]
        .as_f64()
        .expect("frequency");
    assert!(table.contains(&format!("<td>{f:.4}</td>")), "{table}");
}

#[test]
fn equilibrium_page_has_a_row_per_lift() {
    let tmp = tempfile::tempdir().expect("temp dir");
    let out = tmp.path().join("eq");
    run(&[
        "equilibrium",
        "--lift",
        "0,45,76",
        "--spin-steps",
        "36",
        "--out",
        out.to_str().expect("utf-8 path"),
    ]);
    let html = check_page(&out);
    let table = html
        .split("<caption>Equilibrium")
        .nth(1)
        .and_then(|t| t.split("</table>").next())
        .expect("the equilibrium table");
    assert_eq!(table.matches("<tr>").count(), 4);
    // At zero lift the swing angle is 63.5 deg at every spin angle (the paper's value).
    assert!(table.contains("<td>63.50 .. 63.50</td>"), "{table}");
}
