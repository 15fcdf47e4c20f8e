//! Regression tests for models that fall apart: a point mass on an unconnected node, a part
//! held by nothing, a mechanism; each named by node ids.

mod support;

use std::path::Path;
use std::process::Command;

fn model(mesh: &str) -> String {
    format!("{}\n[mesh]\n{mesh}", support::steel_tube_model_header("t"))
}

fn modes(text: &str) -> (std::process::Output, tempfile::TempDir) {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("m.toml"), text).unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_enterprise-modal"))
        .args([
            "--quiet",
            "modes",
            "m.toml",
            "--count",
            "8",
            "--no-plots",
            "--out",
            "out",
        ])
        .current_dir(dir.path())
        .output()
        .unwrap();
    (o, dir)
}

fn warnings(dir: &Path) -> String {
    let text = std::fs::read_to_string(dir.join("out/modes.json")).unwrap();
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    v["solver"]["warnings"].to_string()
}

#[test]
fn a_point_mass_on_an_unconnected_node_is_an_error_naming_it() {
    let text = model(
        r#"nodes = [
  { id = 1, xyz_m = [0.0, 0.0, 0.0] },
  { id = 2, xyz_m = [1.0, 0.0, 0.0] },
  { id = 7, xyz_m = [5.0, 0.0, 0.0] },
]
elements = [ { type = "beam", nodes = [1, 2], section = "tube", material = "steel", orientation = [0.0, 0.0, 1.0] } ]
supports = [ { node = 1, dofs = ["all"] } ]
point_masses = [ { node = 2, mass_kg = 10.0 }, { node = 7, mass_kg = 500.0 } ]
"#,
    );
    let (o, _dir) = modes(&text);
    assert_eq!(o.status.code(), Some(2));
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(
        e.contains("mesh.point_masses[1]")
            && e.contains("node 7 carries a point mass, but no element or spring connects it"),
        "{e}"
    );
}

#[test]
fn a_free_part_and_its_zero_modes_are_named() {
    let text = model(
        r#"nodes = [
  { id = 1, xyz_m = [0.0, 0.0, 0.0] },
  { id = 2, xyz_m = [1.0, 0.0, 0.0] },
  { id = 11, xyz_m = [0.0, 2.0, 0.0] },
  { id = 12, xyz_m = [1.0, 2.0, 0.0] },
]
elements = [
  { type = "beam", nodes = [1, 2], section = "tube", material = "steel", orientation = [0.0, 0.0, 1.0] },
  { type = "beam", nodes = [11, 12], section = "tube", material = "steel", orientation = [0.0, 0.0, 1.0] },
]
supports = [ { node = 1, dofs = ["all"] } ]
"#,
    );
    let (o, dir) = modes(&text);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let w = warnings(dir.path());
    assert!(
        w.contains("1 part of the model is connected neither to the rest nor to a support: nodes 11, 12 (2 nodes)"),
        "{w}"
    );
    assert!(
        w.contains("zero-frequency mode") && w.contains("mechanism"),
        "{w}"
    );
}

#[test]
fn a_mechanism_is_named_by_the_nodes_that_move() {
    // A cantilever with a bar hinged at its tip: the bar's far end can swing freely (a bar
    // carries no transverse load), a mechanism in a supported model.
    let text = model(
        r#"nodes = [
  { id = 1, xyz_m = [0.0, 0.0, 0.0] },
  { id = 2, xyz_m = [1.0, 0.0, 0.0] },
  { id = 3, xyz_m = [2.0, 0.0, 0.0] },
]
elements = [
  { type = "beam", nodes = [1, 2], section = "tube", material = "steel", orientation = [0.0, 0.0, 1.0] },
  { type = "bar", nodes = [2, 3], section = "tube", material = "steel" },
]
supports = [ { node = 1, dofs = ["all"] } ]
point_masses = [ { node = 3, mass_kg = 50.0 } ]
"#,
    );
    let (o, dir) = modes(&text);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let w = warnings(dir.path());
    assert!(
        w.contains("zero-frequency modes (below 0.001 Hz) in a supported model: a mechanism")
            && w.contains("at node 3"),
        "{w}"
    );
    // ... and printed (to stderr, even with --quiet), not only written.
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(
        stderr.contains("warning: ") && stderr.contains("a mechanism"),
        "{stderr}"
    );
}

#[test]
fn a_free_free_model_is_not_a_mechanism() {
    let text = model(
        r#"nodes = [
  { id = 1, xyz_m = [0.0, 0.0, 0.0] },
  { id = 2, xyz_m = [1.0, 0.0, 0.0] },
]
elements = [ { type = "beam", nodes = [1, 2], section = "tube", material = "steel", orientation = [0.0, 0.0, 1.0] } ]
"#,
    );
    let (o, dir) = modes(&text);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert_eq!(warnings(dir.path()), "[]");
}

#[cfg(target_os = "linux")]
#[test]
fn a_model_too_large_for_the_memory_says_how_much_it_needs() {
    // The top of the generator's range under a 4 GiB address-space limit: refused before the
    // model is built, with the memory it needs (it used to die in an allocation).
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(
        dir.path().join("huge.toml"),
        "booms = 200\npanels = 50\nmesh = 40\nlower_rings = [1, 50]\nupper_rings = [50]\n",
    )
    .unwrap();
    let o = Command::new("sh")
        .arg("-c")
        .arg(format!(
            "ulimit -v 4194304; exec {} generate --config huge.toml --out huge-model.toml",
            env!("CARGO_BIN_EXE_enterprise-modal")
        ))
        .current_dir(dir.path())
        .output()
        .unwrap();
    let e = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{e}");
    assert!(
        e.contains("the model (200 booms, 50 panels, mesh 40")
            && e.contains("GiB of memory, more than"),
        "{e}"
    );
    assert!(!dir.path().join("huge-model.toml").exists());
}
