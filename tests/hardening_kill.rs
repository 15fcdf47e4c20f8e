//! Kill test: a run killed at random moments leaves either the previous complete set (its
//! manifest matching every file it lists) or no manifest, never a manifest that lies; the next
//! successful run leaves no temporary files.

use std::path::Path;
use std::process::{Command, Stdio};
use std::time::Instant;

use sha2::{Digest, Sha256};

fn identify(out: &Path) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_enterprise-modal"));
    c.args(["--quiet", "identify"])
        .arg(
            Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("measurements/enterprise-synthetic-jump.csv"),
        )
        .arg("--out")
        .arg(out)
        .stdout(Stdio::null())
        .stderr(Stdio::null());
    c
}

fn hex(bytes: &[u8]) -> String {
    Sha256::digest(bytes)
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

/// `Ok(true)`: a manifest that matches the files; `Ok(false)`: no manifest; `Err`: a lie.
fn manifest_state(out: &Path) -> Result<bool, String> {
    let Ok(text) = std::fs::read_to_string(out.join("run.json")) else {
        return Ok(false);
    };
    let m: serde_json::Value =
        serde_json::from_str(&text).map_err(|e| format!("manifest not JSON ({e}): {text}"))?;
    if m["status"] != "complete" {
        return Err(format!("manifest of a killed run: {text}"));
    }
    for f in m["files"].as_array().ok_or("no files")? {
        let name = f["path"].as_str().ok_or("no path")?;
        let bytes = std::fs::read(out.join(name)).map_err(|e| format!("{name}: {e}"))?;
        if hex(&bytes) != f["sha256"].as_str().unwrap_or_default() {
            return Err(format!("{name} does not match the manifest"));
        }
    }
    Ok(true)
}

fn temporaries(out: &Path) -> Vec<String> {
    std::fs::read_dir(out)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".em-tmp"))
        .collect()
}

#[test]
fn killed_runs_never_leave_a_manifest_that_lies() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    assert!(identify(&out).status().unwrap().success());
    assert_eq!(manifest_state(&out), Ok(true));
    // The length of a warm run: the first one also pays for loading the binary from disk,
    // and kill points spread over a run that long once left all 30 kills after the files
    // were written (a CI failure, "no kill landed").
    let full = (0..3)
        .map(|_| {
            let start = Instant::now();
            assert!(identify(&out).status().unwrap().success());
            start.elapsed()
        })
        .min()
        .unwrap();

    // Kill points spread over the whole run (a fixed pseudo-random sequence, so a failure
    // can be replayed), with the process started fresh each time.
    let mut state = 0x2545_f491_4f6c_dd1d_u64;
    let (mut missing, mut complete) = (0, 0);
    for _ in 0..30 {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        let at = full.mul_f64((state % 1000) as f64 / 1000.0 * 1.2);
        let mut child = identify(&out).spawn().unwrap();
        std::thread::sleep(at);
        let _ = child.kill();
        let _ = child.wait();
        match manifest_state(&out) {
            Ok(true) => complete += 1,
            Ok(false) => missing += 1,
            Err(lie) => panic!("after a kill at {at:?}: {lie}"),
        }
    }
    eprintln!("30 kills: {complete} left a complete set, {missing} a set without manifest");
    assert!(missing > 0, "no kill landed while files were being written");

    assert!(identify(&out).status().unwrap().success());
    assert_eq!(manifest_state(&out), Ok(true));
    assert_eq!(
        temporaries(&out),
        Vec::<String>::new(),
        "stray temporary files"
    );
}
