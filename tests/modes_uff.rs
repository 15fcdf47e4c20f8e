//! `modes` writes `modes.uff`: Universal File datasets 15 (nodes), 82 (trace lines) and one
//! dataset 55 per mode. Parsed here from the dataset layout (fixed-width records, each dataset
//! between `    -1` lines), not with the writer's code.

mod support;

use std::process::Command;

/// The `[mesh]` of a cantilever of three beams held at node 1.
const MESH: &str = r#"
[mesh]
nodes = [
  { id = 1, xyz_m = [0.0, 0.0, 0.0] },
  { id = 2, xyz_m = [0.5, 0.0, 0.0] },
  { id = 3, xyz_m = [1.0, 0.0, 0.0] },
  { id = 4, xyz_m = [1.5, 0.0, 0.0] },
]
elements = [
  { type = "beam", nodes = [1, 2], section = "tube", material = "steel", orientation = [0.0, 0.0, 1.0] },
  { type = "beam", nodes = [2, 3], section = "tube", material = "steel", orientation = [0.0, 0.0, 1.0] },
  { type = "beam", nodes = [3, 4], section = "tube", material = "steel", orientation = [0.0, 0.0, 1.0] },
]
supports = [ { node = 1, dofs = ["all"] } ]
"#;

/// The datasets of a UFF text: (number, lines between the number line and the closing `-1`).
fn datasets(text: &str) -> Vec<(u32, Vec<String>)> {
    let mut out = Vec::new();
    let mut lines = text.lines();
    while let Some(line) = lines.next() {
        if line.trim() != "-1" {
            continue;
        }
        let Some(number) = lines.next() else { break };
        let number: u32 = number.trim().parse().expect("dataset number");
        let body: Vec<String> = lines
            .by_ref()
            .take_while(|l| l.trim() != "-1")
            .map(str::to_string)
            .collect();
        out.push((number, body));
    }
    out
}

#[test]
fn modes_writes_nodes_trace_lines_and_one_dataset_55_per_mode() {
    let dir = tempfile::tempdir().unwrap();
    let model = format!("{}{MESH}", support::steel_tube_model_header("cantilever"));
    std::fs::write(dir.path().join("m.toml"), model).unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_enterprise-modal"))
        .args([
            "--quiet",
            "modes",
            "m.toml",
            "--count",
            "4",
            "--no-plots",
            "--out",
            "out",
        ])
        .current_dir(dir.path())
        .output()
        .unwrap();
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("out/modes.json")).unwrap())
            .unwrap();
    let frequencies: Vec<f64> = json["modes"]
        .as_array()
        .unwrap()
        .iter()
        .map(|m| m["frequency_hz"].as_f64().unwrap())
        .collect();
    assert_eq!(frequencies.len(), 4);

    let text = std::fs::read_to_string(dir.path().join("out/modes.uff")).unwrap();
    let sets = datasets(&text);
    // Dataset 15: one record per node (label, 3 system numbers, x y z).
    let nodes = &sets.iter().find(|(n, _)| *n == 15).expect("dataset 15").1;
    assert_eq!(nodes.len(), 4);
    let last: Vec<f64> = nodes[3]
        .split_whitespace()
        .skip(4)
        .map(|v| v.parse().unwrap())
        .collect();
    assert_eq!(last, vec![1.5, 0.0, 0.0]);
    assert!(sets.iter().any(|(n, _)| *n == 82), "no trace line");
    let shapes: Vec<&Vec<String>> = sets
        .iter()
        .filter(|(n, _)| *n == 55)
        .map(|(_, b)| b)
        .collect();
    assert_eq!(shapes.len(), frequencies.len());
    for (j, body) in shapes.iter().enumerate() {
        // Records 1-5 are id lines; 6: model type, analysis type 2 (normal mode), data
        // characteristic 3 (6 DOF), ...; 7: mode number; 8: frequency (Hz) first.
        let r6: Vec<i64> = body[5]
            .split_whitespace()
            .map(|v| v.parse().unwrap())
            .collect();
        assert_eq!((r6[1], r6[2], r6[5]), (2, 3, 6), "{}", body[5]);
        let r7: Vec<i64> = body[6]
            .split_whitespace()
            .map(|v| v.parse().unwrap())
            .collect();
        assert_eq!(r7[3], j as i64 + 1);
        let f: f64 = body[7][..13].trim().parse().unwrap();
        assert!(
            (f - frequencies[j]).abs() <= 1e-5 * frequencies[j],
            "mode {}: {f} vs {}",
            j + 1,
            frequencies[j]
        );
        // Every node: a label record, then its 6 values.
        assert_eq!(body.len(), 8 + 2 * 4, "mode {}", j + 1);
        // The clamped node does not move.
        let clamped: Vec<f64> = body[9]
            .split_whitespace()
            .map(|v| v.parse().unwrap())
            .collect();
        assert!(clamped.iter().all(|v| *v == 0.0), "{clamped:?}");
    }
}
