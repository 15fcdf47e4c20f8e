//! `simulate --frame` refuses a reduced model that does not fit the ride: exit code 2 and a
//! message that names the file and what is wrong. Each case is a real `reduced.json` (the
//! coarse wheel's Guyan reduction, written by `write_reduced_model`) spoilt in one way.

use std::path::{Path, PathBuf};
use std::process::Command;

use enterprise_modal::fe::enterprise::{EnterpriseConfig, generate};
use enterprise_modal::reduce::{Frame, FrameOptions, Method, ReducedModel};
use enterprise_modal::report::reduce::write_reduced_model;

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_enterprise-modal"))
}

fn coarse_guyan() -> ReducedModel {
    let model = generate(&EnterpriseConfig {
        mesh: 1,
        ..EnterpriseConfig::default()
    })
    .unwrap();
    let frame = Frame::prepare(&model, &FrameOptions::default()).unwrap();
    let reduction = frame.reduce(Method::Guyan).unwrap();
    ReducedModel::new(&frame, &reduction, None, None).unwrap()
}

/// Runs the flexible ride on `file` with `extra` arguments; returns (exit code, stderr).
fn ride(file: &Path, extra: &[&str], out: &Path) -> (Option<i32>, String) {
    let o = bin()
        .args(["simulate", "--model", "flexible", "--frame"])
        .arg(file)
        .args(extra)
        .arg("--out")
        .arg(out)
        .output()
        .unwrap();
    (
        o.status.code(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

#[test]
fn cli_refuses_reduced_models_that_do_not_fit_the_ride() {
    let dir = tempfile::tempdir().unwrap();
    let good = coarse_guyan();
    let write = |name: &str, red: &ReducedModel| -> PathBuf {
        let d = dir.path().join(name);
        write_reduced_model(&d, red).unwrap();
        d.join("reduced.json")
    };
    // Spoilt copies, each in a directory named after what is wrong with it.
    let mut indefinite = good.clone();
    indefinite.stiffness[(2, 2)] = -indefinite.stiffness[(2, 2)].abs();
    let mut millimetres = good.clone();
    for node in &mut millimetres.nodes {
        node.xyz_m = node.xyz_m.map(|x| 1e3 * x);
    }
    let mut mm_gravity = good.clone();
    mm_gravity.gravity_m_s2 = mm_gravity.gravity_m_s2.map(|g| 1e3 * g);
    let mut unsupported = good.clone();
    unsupported.supports.clear();
    let mut no_inertia = good.clone();
    no_inertia.inertia = None;

    let params_16 = dir.path().join("sixteen.toml");
    let text = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("models/ride/enterprise.toml"),
    )
    .unwrap();
    let replaced = text.replace("gondola_count = 20", "gondola_count = 16");
    assert_ne!(replaced, text, "the parameter file changed: fix the test");
    std::fs::write(&params_16, replaced).unwrap();
    let params_16 = params_16.display().to_string();

    let good_file = write("good", &good);
    // A stiffness file that stores one triangle but says `general`: not symmetric.
    let asymmetric = write("asymmetric", &good);
    let mtx = asymmetric.with_file_name("stiffness.mtx");
    let text = std::fs::read_to_string(&mtx).unwrap();
    let general = text.replacen("real symmetric", "real general", 1);
    assert_ne!(general, text);
    std::fs::write(&mtx, general).unwrap();
    let cases: Vec<(PathBuf, Vec<&str>, &str, &str)> = vec![
        (asymmetric, vec![], "asymmetric", "symmetric"),
        (
            write("indefinite", &indefinite),
            vec![],
            "indefinite",
            "indefinite",
        ),
        (
            write("millimetres", &millimetres),
            vec![],
            "millimetres",
            "units",
        ),
        (
            write("mm_gravity", &mm_gravity),
            vec![],
            "mm_gravity",
            "units",
        ),
        (
            write("unsupported", &unsupported),
            vec![],
            "unsupported",
            "no support named `bearing`",
        ),
        (
            write("no_inertia", &no_inertia),
            vec![],
            "no_inertia",
            "re-run",
        ),
        (
            good_file.clone(),
            vec!["--frame-supports", "anchor"],
            "good",
            "no support named `anchor`",
        ),
        (
            good_file.clone(),
            vec!["--params", &params_16],
            "good",
            "16",
        ),
    ];
    for (file, extra, name, what) in &cases {
        let out = dir.path().join(format!("out-{name}"));
        let (code, err) = ride(file, extra, &out);
        println!("{name} {extra:?}: exit {code:?}: {}", err.trim());
        assert_eq!(code, Some(2), "{name}: {err}");
        assert!(
            err.contains(name),
            "{name}: the message must name the file: {err}"
        );
        assert!(err.contains(what), "{name}: expected `{what}` in: {err}");
        assert!(!err.contains("panicked"), "{err}");
        assert!(
            !out.join("ride.json").exists(),
            "{name}: nothing may be written"
        );
    }
    // The unspoilt file rides.
    let out = dir.path().join("out-good");
    let (code, err) = ride(&good_file, &["--sequence", "consistent"], &out);
    assert_eq!(code, Some(0), "{err}");
    assert!(out.join("ride.json").exists());
}
