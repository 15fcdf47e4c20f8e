//! The library names an option by its field name (`output_rate_hz`, `frame.cutoff_hz`,
//! `modes`); the command line shows its flag (`--output-rate-hz`, `--frame-cutoff-hz`,
//! `--modes`) for the same error. Each case is checked at both levels, with the whole
//! message, so that a renamed option or a doubled message shows up.

mod support;

use std::path::Path;
use std::process::{Command, Output};

use enterprise_modal::error::ErrorKind;
use enterprise_modal::reduce::{Frame, FrameOptions, Method, ReducedModel};
use enterprise_modal::report::reduce::write_reduced_model;
use enterprise_modal::sim::gondola::GondolaBody;
use enterprise_modal::sim::{
    EquationForm, FrameRequest, IntegratorChoice, ModelKind, RideParameters, RideRequest,
    RideSequence, simulate_ride,
};
use enterprise_modal::synth::spec::{parse_force, parse_jumps, parse_modes};

fn bin(args: &[&str], dir: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_enterprise-modal"))
        .args(args)
        .current_dir(dir)
        .output()
        .expect("run enterprise-modal")
}

/// The error line the CLI printed (stderr without the `error: ` prefix), and its exit code.
fn cli_error(args: &[&str], dir: &Path) -> (Option<i32>, String) {
    let o = bin(args, dir);
    let stderr = String::from_utf8_lossy(&o.stderr).trim().to_string();
    let line = stderr
        .lines()
        .find_map(|l| l.strip_prefix("error: "))
        .unwrap_or(&stderr)
        .to_string();
    (o.status.code(), line)
}

/// The analytical model on the paper's sequence: the request every case spoils in one way.
fn analytical() -> RideRequest {
    RideRequest {
        sequence: RideSequence::resolve("consistent").unwrap(),
        params: RideParameters::default(),
        gondola: GondolaBody::default(),
        models: vec![ModelKind::Analytical],
        equation: EquationForm::ClosedForm,
        integrator: IntegratorChoice::Adaptive { tolerance: 1e-8 },
        output_rate_hz: 20.0,
        frame: None,
    }
}

fn ride_error(request: &RideRequest) -> enterprise_modal::Error {
    simulate_ride(request).expect_err("the request is invalid")
}

#[test]
fn simulate_names_request_fields_and_the_cli_names_their_flags() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    // (the spoilt request, the library's message, the flag, its value, the CLI's message)
    let cases = [
        (
            RideRequest {
                output_rate_hz: 0.0,
                ..analytical()
            },
            "invalid parameter `output_rate_hz`: must be a positive rate in Hz, got 0",
            ["--output-rate-hz", "0"],
            "invalid parameter `--output-rate-hz`: must be a positive rate in Hz, got 0",
        ),
        (
            RideRequest {
                integrator: IntegratorChoice::Adaptive { tolerance: 0.0 },
                ..analytical()
            },
            "invalid parameter `integrator.tolerance`: must be in [1e-12, 1e-3], got 0",
            ["--tolerance", "0"],
            "invalid parameter `--tolerance`: must be in [1e-12, 1e-3], got 0",
        ),
        (
            RideRequest {
                integrator: IntegratorChoice::FixedStep { step_s: -0.1 },
                ..analytical()
            },
            "invalid parameter `integrator.step_s`: must be a positive time in s, got -0.1",
            ["--fixed-step-s", "-0.1"],
            "invalid parameter `--fixed-step-s`: must be a positive time in s, got -0.1",
        ),
    ];
    for (request, library, [flag, value], shown) in cases {
        let e = ride_error(&request);
        assert_eq!(e.kind(), ErrorKind::InvalidParameter);
        assert_eq!(e.to_string(), library);
        assert_eq!(
            cli_error(&["simulate", flag, value, "--out", "o"], d),
            (Some(2), shown.to_string())
        );
    }

    // Advice names the option that remedies the error.
    let e = ride_error(&RideRequest {
        models: vec![ModelKind::Flexible],
        ..analytical()
    });
    assert_eq!(
        e.to_string(),
        "invalid parameter `models`: the flexible model needs the reduced frame \
         (`frame = DIR/reduced.json` gives it (written by `reduce`))"
    );
    assert_eq!(
        cli_error(&["simulate", "--model", "flexible", "--out", "o"], d),
        (
            Some(2),
            "invalid parameter `--model`: the flexible model needs the reduced frame \
             (`--frame DIR/reduced.json` gives it (written by `reduce`))"
                .into()
        )
    );
    assert!(!d.join("o/ride.json").exists(), "nothing may be written");
}

fn coarse_guyan() -> ReducedModel {
    let model = support::coarse_wheel();
    let frame = Frame::prepare(&model, &FrameOptions::default()).unwrap();
    let reduction = frame.reduce(Method::Guyan).unwrap();
    ReducedModel::new(&frame, &reduction, None, None).unwrap()
}

#[test]
fn the_frame_options_are_named_by_field_and_by_flag() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let reduced = coarse_guyan();
    write_reduced_model(&d.join("frame"), &reduced).unwrap();
    let flexible = |supports: &str, cutoff_hz: f64| RideRequest {
        models: vec![ModelKind::Flexible],
        frame: Some(FrameRequest {
            reduced: reduced.clone(),
            file: "frame/reduced.json".into(),
            supports: vec![supports.into()],
            cutoff_hz,
            damping_ratio: 0.1,
        }),
        ..analytical()
    };
    let cli = |extra: &[&str]| {
        let args = [
            &[
                "simulate",
                "--model",
                "flexible",
                "--frame",
                "frame/reduced.json",
            ][..],
            extra,
            &["--out", "o"],
        ]
        .concat();
        cli_error(&args, d)
    };

    let e = ride_error(&flexible("bearing", 1000.0));
    assert_eq!(
        e.to_string(),
        "invalid parameter `frame.cutoff_hz`: must be in [0, 500] Hz, got 1000"
    );
    assert_eq!(
        cli(&["--frame-cutoff-hz", "1000"]),
        (
            Some(2),
            "invalid parameter `--frame-cutoff-hz`: must be in [0, 500] Hz, got 1000".into()
        )
    );

    let e = ride_error(&flexible("anchor", 15.0));
    assert_eq!(e.kind(), ErrorKind::InvalidParameter);
    let library = e.to_string();
    assert!(
        library.starts_with(
            "invalid parameter `frame.supports`: frame/reduced.json lists no support named \
             `anchor`; it has: "
        ),
        "{library}"
    );
    let (code, shown) = cli(&["--frame-supports", "anchor"]);
    assert_eq!(code, Some(2));
    assert_eq!(
        shown,
        library.replace("`frame.supports`", "`--frame-supports`"),
        "the CLI says the same with the flag"
    );
}

#[test]
fn synth_specs_are_named_by_option_and_by_flag() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let synth = |flag: &str, spec: &str| cli_error(&["synth", flag, spec, "--out", "x.csv"], d);

    let form = "expected FREQ_HZ:DAMPING_RATIO:NODAL_DIAMETER:ORIENTATION_DEG[:MODAL_MASS_KG] \
                or FREQ_HZ:DAMPING_RATIO:t[:MODAL_MASS_KG] for torsion";
    let e = parse_modes("1.6:0.02:1:0,2.2:0.02:1").unwrap_err();
    assert_eq!(
        e.to_string(),
        format!("invalid parameter `modes`: entry 2, `2.2:0.02:1`: {form}")
    );
    assert_eq!(
        synth("--modes", "1.6:0.02:1:0,2.2:0.02:1"),
        (
            Some(2),
            format!("invalid parameter `--modes`: entry 2, `2.2:0.02:1`: {form}")
        )
    );

    // A value the mode refuses: the mode's own error, seen through the entry, said once.
    let e = parse_modes("1.6:1.5:1:0").unwrap_err();
    let library = e.to_string();
    assert!(
        library.starts_with(
            "`modes` entry 1, `1.6:1.5:1:0`: invalid parameter `mode.damping_ratio`: "
        ),
        "{library}"
    );
    assert_eq!(library.matches("invalid parameter").count(), 1, "{library}");
    assert_eq!(
        synth("--modes", "1.6:1.5:1:0"),
        (Some(2), library.replacen("`modes`", "`--modes`", 1))
    );

    let force = parse_force("cmj:75:0.25").unwrap();
    assert_eq!(
        parse_jumps("288", &force).unwrap_err().to_string(),
        "invalid parameter `jumps`: entry 1, `288`: expected BOOM_ANGLE_DEG@TIME_S, e.g. 288@5"
    );
    assert_eq!(
        synth("--jumps", "288").1,
        "invalid parameter `--jumps`: entry 1, `288`: expected BOOM_ANGLE_DEG@TIME_S, e.g. 288@5"
    );
    assert_eq!(
        parse_force("cmj:x:0.25").unwrap_err().to_string(),
        "invalid parameter `jump_force`: `cmj:x:0.25`: BODY_MASS_KG must be a number, found `x`"
    );
    assert_eq!(
        synth("--jump-force", "cmj:x:0.25").1,
        "invalid parameter `--jump-force`: `cmj:x:0.25`: BODY_MASS_KG must be a number, found `x`"
    );
    assert!(!d.join("x.csv").exists());
}

#[test]
fn identify_names_the_channel_units_flag() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::write(d.join("r.csv"), "t,s1\n0,1\n0.01,2\n").unwrap();
    let library = enterprise_modal::ingest::units::parse_channel_units("s1")
        .unwrap_err()
        .to_string();
    assert_eq!(
        library,
        "invalid parameter `channel_units`: `s1`: expected NAME=UNIT, e.g. s1=m/s2"
    );
    assert_eq!(
        cli_error(
            &["identify", "r.csv", "--channel-units", "s1", "--out", "o"],
            d
        ),
        (
            Some(2),
            "invalid parameter `--channel-units`: `s1`: expected NAME=UNIT, e.g. s1=m/s2".into()
        )
    );
}

/// A unit that contradicts the header: the library quotes its option, the CLI its flag, and
/// units from the sensor layout alone are reported against the layout, not the flag.
#[test]
fn identify_names_where_a_contradicting_unit_came_from() {
    use enterprise_modal::ingest::units::{UnitsSource, apply_channel_units};
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let mut csv = String::from("t,s1 (g),s2 (g)\n");
    for k in 0..2048 {
        let x = k as f64 * 0.3;
        csv.push_str(&format!("{},{},{}\n", k as f64 / 128.0, x.sin(), x.cos()));
    }
    std::fs::write(d.join("r.csv"), &csv).unwrap();
    let recording = enterprise_modal::ingest::parse_recording(
        &csv,
        Path::new("r.csv"),
        &enterprise_modal::ingest::IngestOptions::default(),
    )
    .unwrap();
    let units = [("s1".to_string(), "m/s".to_string())];
    let message = |source| {
        apply_channel_units(&mut recording.clone(), &units, source)
            .unwrap_err()
            .to_string()
    };
    assert_eq!(
        message(UnitsSource::Option),
        "invalid parameter `channel_units`: channel `s1`: the header gives m/s^2, \
         `channel_units` says m/s; give the unit in one place only"
    );
    assert_eq!(
        message(UnitsSource::SensorLayout),
        "invalid parameter `sensors.unit`: channel `s1`: the header gives m/s^2, the sensor \
         layout says m/s; give the unit in one place only"
    );
    assert_eq!(
        cli_error(
            &[
                "identify",
                "r.csv",
                "--channel-units",
                "s1=m/s",
                "--out",
                "o"
            ],
            d
        ),
        (
            Some(2),
            "invalid parameter `--channel-units`: channel `s1`: the header gives m/s^2, \
             `--channel-units` says m/s; give the unit in one place only"
                .into()
        )
    );
}
