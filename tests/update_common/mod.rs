//! Shared fixtures of the update tests: a small Enterprise-like wheel (8 booms, 2 panels,
//! coarse mesh) with the generator's parameters, and job-file text builders.
#![allow(dead_code)]

use enterprise_modal::fe::enterprise::{EnterpriseConfig, generate, names};
use enterprise_modal::fe::{AssemblyOptions, Model, System};
use enterprise_modal::update::evaluate::{ModalState, ModeOptions, ModelEvaluator};
use enterprise_modal::update::sensors::{SensorAxis, SensorSpec, resolve_sensors};

#[path = "../support/mod.rs"]
pub mod support;

/// The generator table of the small wheel, as TOML inline-table text.
pub const SMALL_GENERATOR: &str = support::SMALL_WHEEL_GENERATOR;

/// The small wheel's generator configuration.
pub fn small_config() -> EnterpriseConfig {
    support::small_wheel_config()
}

/// Sensor boom angles of the small-model tests (an irregular layout that sees n = 1 and
/// n = 2 in every orientation).
pub const SENSOR_ANGLES: [f64; 5] = [0.0, 45.0, 90.0, 180.0, 270.0];

/// The tuned parameters of the small-model tests.
pub fn tuned() -> Vec<String> {
    vec![
        names::MAIN_BEAM_TORSION.to_string(),
        names::MAIN_BEAM_BENDING.to_string(),
        names::BOOM_STIFFNESS.to_string(),
    ]
}

/// Sensors `s1`, `s2`, ... normal to the wheel on the booms at `angles_deg`.
pub fn normal_sensors(angles_deg: &[f64]) -> Vec<SensorSpec> {
    angles_deg
        .iter()
        .enumerate()
        .map(|(i, a)| SensorSpec {
            channel: format!("s{}", i + 1),
            node: None,
            boom_angle_deg: Some(*a),
            direction: SensorAxis::Named("normal".into()),
            polarity: 1,
        })
        .collect()
}

/// The modes of the small wheel at parameter values `p` (for `tuned()`).
pub fn small_modes(p: &[f64], count: usize) -> (Model, ModalState) {
    let mut model = generate(&small_config()).unwrap();
    for (n, v) in tuned().iter().zip(p) {
        model.set_parameter(n, *v).unwrap();
    }
    let specs = normal_sensors(&SENSOR_ANGLES);
    let sensors = resolve_sensors(&model, &specs).unwrap();
    let system = System::build(&model, &AssemblyOptions::default()).unwrap();
    let mut ev = ModelEvaluator::new(
        &model,
        system,
        &tuned(),
        &sensors,
        &ModeOptions {
            count,
            shift_hz: 0.3,
            sturm_check: true,
        },
    )
    .unwrap();
    let s = ev.evaluate(p).unwrap();
    (model, s)
}

/// `[[sensors]]` entries for `SENSOR_ANGLES`.
pub fn sensors_toml() -> String {
    SENSOR_ANGLES
        .iter()
        .enumerate()
        .map(|(i, a)| {
            format!(
                "[[sensors]]\nchannel = \"s{}\"\nboom_angle_deg = {a:?}\n",
                i + 1
            )
        })
        .collect::<Vec<_>>()
        .join("\n")
}

/// `[[targets.modes]]` entries for the given modes of a modal state, with shapes.
pub fn targets_toml(s: &ModalState, modes: &[usize], with_shapes: bool) -> String {
    let mut out = String::new();
    for &j in modes {
        out.push_str(&format!(
            "[[targets.modes]]\nfrequency_hz = {:?}\n",
            s.frequencies_hz[j]
        ));
        if let Some(n) = s.nodal_diameters[j] {
            out.push_str(&format!("nodal_diameter = {n}\n"));
        }
        if with_shapes {
            let parts: Vec<String> = s.sensor_shapes[j]
                .iter()
                .enumerate()
                .map(|(i, v)| format!("s{} = {v:?}", i + 1))
                .collect();
            out.push_str(&format!("shape = {{ {} }}\n", parts.join(", ")));
        }
        out.push('\n');
    }
    out
}

/// A complete job on the small wheel.
pub fn small_job(targets: &str, start: &[f64], extra: &str) -> String {
    let names = tuned();
    let mut params = String::new();
    let bounds = [(1e5, 1e10, "log"), (1e5, 1e10, "log"), (0.3, 3.0, "log")];
    for (k, n) in names.iter().enumerate() {
        params.push_str(&format!(
            "[[parameters]]\nname = \"{n}\"\nstart = {:?}\nmin = {:?}\nmax = {:?}\nscaling = \"{}\"\n\n",
            start[k], bounds[k].0, bounds[k].1, bounds[k].2
        ));
    }
    format!(
        "format = \"enterprise-modal/update-job/v1\"\nname = \"small\"\n\n[model]\ngenerator = {SMALL_GENERATOR}\n\n{}\n[targets]\n{targets}\n{params}{extra}",
        sensors_toml()
    )
}

/// Indices of the first `n` modes with nodal diameter `nd` (bending, visible).
pub fn bending_modes(s: &ModalState, nd: usize, n: usize) -> Vec<usize> {
    (0..s.frequencies_hz.len())
        .filter(|&j| s.nodal_diameters[j] == Some(nd) && s.labels[j].starts_with("bending"))
        .take(n)
        .collect()
}
