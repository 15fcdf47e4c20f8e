//! A model update without any file: synthetic "measured" modes are computed from a small
//! Enterprise-like wheel (8 booms, 2 panels, coarse mesh) with known main-beam spring
//! stiffnesses (torsion 2.0e7, bending 6.0e7 N m/rad), then an update job written in memory
//! starts from wrong values (5.0e6, 2.0e8) and Levenberg-Marquardt recovers them from four
//! target frequencies and their shapes at five sensors. The targets are SYNTHETIC (exact model
//! output, no noise), so the recovered values should match to many digits.
//!
//! Run: `cargo run --release --example update_in_memory`

use std::path::Path;

use enterprise_modal::fe::enterprise::{EnterpriseConfig, generate, names};
use enterprise_modal::fe::{AssemblyOptions, System};
use enterprise_modal::update::evaluate::{ModeOptions, ModelEvaluator};
use enterprise_modal::update::sensors::{SensorAxis, SensorSpec, resolve_sensors};
use enterprise_modal::update::{parse_job, run_job};

const GENERATOR: &str = "{ booms = 8, panels = 2, lower_rings = [1, 2], upper_rings = [2], \
     lower_bracing_panels = [0], upper_bracing_panels = [1], mesh = 1 }";
const SENSOR_BOOM_ANGLES_DEG: [f64; 5] = [0.0, 45.0, 90.0, 180.0, 270.0];
const TRUE_VALUES: [f64; 2] = [2.0e7, 6.0e7];
const START_VALUES: [f64; 2] = [5.0e6, 2.0e8];

fn main() -> enterprise_modal::Result<()> {
    let tuned = [names::MAIN_BEAM_TORSION, names::MAIN_BEAM_BENDING].map(String::from);

    // The "measurement": the wheel's modes at the true values, seen by five normal sensors.
    let mut model = generate(&EnterpriseConfig::small())?;
    for (name, value) in tuned.iter().zip(TRUE_VALUES) {
        model.set_parameter(name, value)?;
    }
    let specs: Vec<SensorSpec> = SENSOR_BOOM_ANGLES_DEG
        .iter()
        .enumerate()
        .map(|(i, &angle)| SensorSpec {
            channel: format!("s{}", i + 1),
            node: None,
            boom_angle_deg: Some(angle),
            direction: SensorAxis::Named("normal".into()),
            polarity: 1,
        })
        .collect();
    let sensors = resolve_sensors(&model, &specs)?;
    let system = System::build(&model, &AssemblyOptions::default())?;
    let options = ModeOptions {
        count: 12,
        shift_hz: 0.3,
        sturm_check: true,
    };
    let mut evaluator = ModelEvaluator::new(&model, system, &tuned, &sensors, &options)?;
    let truth = evaluator.evaluate(&TRUE_VALUES)?;

    // The job: the first two bending modes of nodal diameters 1 and 2 as targets.
    let mut text = format!(
        "format = \"enterprise-modal/update-job/v1\"\nname = \"in-memory\"\n\n\
         [model]\ngenerator = {GENERATOR}\n\n"
    );
    for spec in &specs {
        let angle = spec.boom_angle_deg.unwrap_or_default();
        text += &format!(
            "[[sensors]]\nchannel = \"{}\"\nboom_angle_deg = {angle:?}\n\n",
            spec.channel
        );
    }
    text += "[targets]\n";
    for nd in [1, 2] {
        let bending = (0..truth.frequencies_hz.len())
            .filter(|&j| {
                truth.nodal_diameters[j] == Some(nd) && truth.labels[j].starts_with("bending")
            })
            .take(2);
        for j in bending {
            let shape: Vec<String> = truth.sensor_shapes[j]
                .iter()
                .enumerate()
                .map(|(i, v)| format!("s{} = {v:?}", i + 1))
                .collect();
            text += &format!(
                "[[targets.modes]]\nfrequency_hz = {:?}\nnodal_diameter = {nd}\nshape = {{ {} }}\n\n",
                truth.frequencies_hz[j],
                shape.join(", ")
            );
        }
    }
    for (name, start) in tuned.iter().zip(START_VALUES) {
        text += &format!(
            "[[parameters]]\nname = \"{name}\"\nstart = {start:?}\nmin = 1e5\nmax = 1e10\nscaling = \"log\"\n\n"
        );
    }
    text += "[weights]\nmac = 0.01\n\n[optimiser]\nmethod = \"levenberg-marquardt\"\n\
             max_iterations = 60\n\n[pairing]\nmodes = 12\nshift_hz = 0.3\n";

    let job = parse_job(&text, Path::new("in-memory job"))?;
    let outcome = run_job(&job, Box::new(|_| {}))?;
    println!(
        "objective {:.3e} -> {:.3e} in {} iterations ({} eigen solves)",
        outcome.initial_cost,
        outcome.final_cost,
        outcome.runs[outcome.best_run].iterations,
        outcome.evaluations
    );
    println!("parameter, start, recovered, true, relative error");
    for (p, truth) in outcome.parameters.iter().zip(TRUE_VALUES) {
        println!(
            "{} {:.4e} {:.6e} {truth:.4e} {:.2e}",
            p.name,
            p.initial,
            p.final_value,
            (p.final_value - truth) / truth
        );
    }
    Ok(())
}
