//! Synthetic example data: Enterprise-like impulse tests generated from a known modal model,
//! so that the identification can be checked against the parameters that made the data.
//! `enterprise-modal synth`.

use std::path::{Path, PathBuf};

use enterprise_modal::ingest::sensors::SensorLayout;
use enterprise_modal::report::output::{ensure_dir, write_atomic};
use enterprise_modal::synth::csv::recording_to_csv;
use enterprise_modal::synth::sidecar::SidecarFiles;
use enterprise_modal::synth::{AmbientExcitation, GondolaSwing, ImpulseTest, Sidecar, spec};
use enterprise_modal::{Error, Result};

use super::Context;

/// Arguments of `synth`.
///
/// Starts from the Enterprise test (4 sensors at 0/90/180/270 deg, 128 Hz, 60 s, modes 1.6,
/// 2.2, 4.0 and 4.35 Hz, a 75 kg countermovement jump at 288 deg, t = 5 s), or from
/// `--config`, then applies the other flags. Writes the CSV, a `.synth.json` sidecar with every
/// parameter (the data are labelled synthetic) and optionally the sensor layout.
#[derive(Debug, clap::Args)]
#[command(
    after_help = "Examples:\n  enterprise-modal synth --out measurements/run.csv --sensors-out measurements/run-sensors.toml\n  enterprise-modal synth --out x.csv --modes \"1.6:0.02:1:45,2.2:0.015:1:135\" --jumps \"288@5,126@30\"\n  enterprise-modal synth --config measurements/enterprise-synthetic-jump.synth.json --out copy.csv\n  enterprise-modal synth --print-config > my-test.toml"
)]
pub struct Args {
    /// Output CSV: `time (s)` and one column per sensor in m/s^2.
    #[arg(
        long,
        value_name = "FILE.csv",
        required_unless_present = "print_config"
    )]
    pub out: Option<PathBuf>,

    /// Parameter sidecar JSON [default: the --out path with `.synth.json` for `.csv`].
    #[arg(long, value_name = "FILE.json")]
    pub params_out: Option<PathBuf>,

    /// Also write the sensor layout TOML (the `identify --sensors` format).
    #[arg(long, value_name = "FILE.toml")]
    pub sensors_out: Option<PathBuf>,

    /// Start from this configuration: a TOML file or an earlier run's `.synth.json`
    /// [default: the Enterprise test].
    #[arg(long, value_name = "FILE")]
    pub config: Option<PathBuf>,

    /// Use this sensor layout TOML instead of the configured sensors (no offsets or drift).
    #[arg(long, value_name = "FILE.toml")]
    pub sensors: Option<PathBuf>,

    /// Values that override the configuration (boxed: keeps the CLI's command enum small).
    #[command(flatten)]
    pub overrides: Box<Overrides>,

    /// Print the resolved configuration as TOML on stdout and write no files.
    #[arg(long)]
    pub print_config: bool,
}

/// Flags that override single parameters of the configuration.
#[derive(Debug, clap::Args)]
pub struct Overrides {
    /// Seed of the noise and gondola-swing phases (0 ..= 2^63-1) [default: 1].
    #[arg(long, value_name = "N")]
    pub seed: Option<u64>,

    /// Record length in seconds [default: 60].
    #[arg(long, value_name = "S", allow_negative_numbers = true)]
    pub duration_s: Option<f64>,

    /// Sample rate in Hz; every mode must lie below half of it [default: 128].
    #[arg(long, value_name = "HZ", allow_negative_numbers = true)]
    pub sample_rate_hz: Option<f64>,

    /// RMS of the white Gaussian measurement noise in m/s^2 [default: 0.02].
    #[arg(long, value_name = "M_S2", allow_negative_numbers = true)]
    pub noise_rms_m_s2: Option<f64>,

    /// Modes, comma-separated FREQ_HZ:DAMPING_RATIO:NODAL_DIAMETER:ORIENTATION_DEG[:MODAL_MASS_KG]
    /// (orientation = boom angle of the +1 antinode), or FREQ_HZ:DAMPING_RATIO:t[:MODAL_MASS_KG]
    /// for a torsion mode. Default modal mass 4000 kg.
    #[arg(long, value_name = "SPEC", allow_hyphen_values = true)]
    pub modes: Option<String>,

    /// Jumps, comma-separated BOOM_ANGLE_DEG@TIME_S (e.g. "288@5,126@30"), each with the force
    /// of the first configured jump (or --jump-force).
    #[arg(long, value_name = "SPEC", allow_hyphen_values = true)]
    pub jumps: Option<String>,

    /// Force of every jump: cmj:BODY_MASS_KG:JUMP_HEIGHT_M (countermovement jump) or
    /// half-sine:PEAK_FORCE_N:DURATION_S [default: cmj:75:0.25].
    #[arg(long, value_name = "SPEC")]
    pub jump_force: Option<String>,

    /// Amplitude of the 0.5 Hz gondola swing leaking into the sensors, m/s^2 (0: none)
    /// [default: 0.03].
    #[arg(long, value_name = "M_S2", allow_negative_numbers = true)]
    pub swing_amplitude_m_s2: Option<f64>,

    /// Ambient random loading besides the jumps: RMS of an independent white random vertical
    /// force at each of the 20 boom tips, N (0: none) [default: none].
    #[arg(long, value_name = "N", allow_negative_numbers = true)]
    pub ambient_force_rms_n: Option<f64>,
}

/// The test the arguments describe: the configuration (or the Enterprise default) with the
/// flags applied.
fn resolve(args: &Args) -> Result<ImpulseTest> {
    let o = &args.overrides;
    let mut test = match &args.config {
        Some(path) => ImpulseTest::read_config(path)?,
        None => ImpulseTest::enterprise(),
    };
    if let Some(path) = &args.sensors {
        test = test.with_sensor_layout(&SensorLayout::read(path)?)?;
    }
    if let Some(s) = &o.modes {
        test = test.with_modes(spec::parse_modes(s)?)?;
    }
    let force = match &o.jump_force {
        Some(s) => Some(spec::parse_force(s)?),
        None => None,
    };
    if let Some(s) = &o.jumps {
        let force = force.clone().unwrap_or_else(|| {
            test.jumps()
                .first()
                .map(|j| j.force.clone())
                .unwrap_or_default()
        });
        test = test.with_jumps(spec::parse_jumps(s, &force)?)?;
    } else if let Some(force) = force {
        let jumps = test
            .jumps()
            .iter()
            .cloned()
            .map(|mut j| {
                j.force = force.clone();
                j
            })
            .collect();
        test = test.with_jumps(jumps)?;
    }
    if let Some(v) = o.seed {
        test = test.with_seed(v)?;
    }
    if let Some(v) = o.duration_s {
        test = test.with_duration_s(v)?;
    }
    if let Some(v) = o.sample_rate_hz {
        test = test.with_sample_rate_hz(v)?;
    }
    if let Some(v) = o.noise_rms_m_s2 {
        test = test.with_noise_rms_m_s2(v)?;
    }
    if let Some(v) = o.swing_amplitude_m_s2 {
        let swing = GondolaSwing {
            amplitude_m_s2: v,
            ..test.gondola_swing().clone()
        };
        test = test.with_gondola_swing(swing)?;
    }
    if let Some(v) = o.ambient_force_rms_n {
        let ambient = match test.ambient() {
            Some(a) => AmbientExcitation {
                force_rms_n: v,
                ..a.clone()
            },
            None => AmbientExcitation::at_booms(v)?,
        };
        test = test.with_ambient((v > 0.0).then_some(ambient))?;
    }
    test.validate()?;
    Ok(test)
}

/// The command line without the program path, quoted for a POSIX shell.
fn command_line() -> String {
    let quote = |a: String| {
        let plain = !a.is_empty()
            && a.chars()
                .all(|c| c.is_ascii_alphanumeric() || "_./:@,=+-".contains(c));
        if plain {
            a
        } else {
            format!("'{}'", a.replace('\'', "'\\''"))
        }
    };
    let mut parts = vec!["enterprise-modal".to_string()];
    parts.extend(std::env::args().skip(1).map(quote));
    parts.join(" ")
}

fn ensure_parent(path: &Path) -> Result<()> {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => ensure_dir(p),
        _ => Ok(()),
    }
}

/// The parameter sidecar path: `--params-out`, or the `--out` path with `.synth.json`.
pub fn params_out(args: &Args, out: &Path) -> PathBuf {
    args.params_out
        .clone()
        .unwrap_or_else(|| out.with_extension("synth.json"))
}

/// Runs `synth`.
pub fn run(args: &Args, ctx: Context) -> Result<()> {
    let test = resolve(args)?;
    if args.print_config {
        use std::io::Write;
        let text = test.to_toml_string()?;
        // Ignore a closed pipe (`synth --print-config | head`) rather than panic.
        let _ = write!(std::io::stdout().lock(), "{CONFIG_HEADER}{text}");
        return Ok(());
    }
    let out = args
        .out
        .as_ref()
        .ok_or_else(|| Error::parameter("--out", "an output CSV path is required"))?;
    let params_out = params_out(args, out);
    for other in [Some(&params_out), args.sensors_out.as_ref()]
        .into_iter()
        .flatten()
    {
        if other == out {
            return Err(Error::parameter(
                "--out",
                format!("`{}` is also given for another output", out.display()),
            ));
        }
    }

    let recording = test.generate()?;
    let csv = recording_to_csv(&recording);
    let sidecar = Sidecar::new(
        &test,
        Some(command_line()),
        SidecarFiles {
            csv: out.display().to_string(),
            sensors: args.sensors_out.as_ref().map(|p| p.display().to_string()),
        },
    )?;

    // The label first: if a later write fails, no unlabelled data file is left behind.
    ensure_parent(&params_out)?;
    write_atomic(&params_out, sidecar.to_json_string()?.as_bytes())?;
    if let Some(path) = &args.sensors_out {
        ensure_parent(path)?;
        write_atomic(path, test.sensor_layout_toml()?.as_bytes())?;
    }
    ensure_parent(out)?;
    write_atomic(out, csv.as_bytes())?;

    ctx.say(format!(
        "SYNTHETIC impulse test written to {}: {} channels x {} samples at {} Hz ({} s)",
        out.display(),
        recording.channels.len(),
        recording.len(),
        test.sample_rate_hz(),
        test.duration_s()
    ));
    ctx.say(format!("  parameters (label): {}", params_out.display()));
    if let Some(path) = &args.sensors_out {
        ctx.say(format!("  sensor layout:      {}", path.display()));
    }
    ctx.say(format!(
        "  seed {}, noise {} m/s^2 RMS, gondola swing {:.4} Hz at {} m/s^2",
        test.seed(),
        test.noise_rms_m_s2(),
        test.gondola_swing().frequency_hz(),
        test.gondola_swing().amplitude_m_s2
    ));
    for (i, m) in test.modes().iter().enumerate() {
        ctx.say(format!("  mode {}: {}", i + 1, m.describe()));
    }
    for (i, j) in test.jumps().iter().enumerate() {
        ctx.say(format!(
            "  jump {}: boom {} deg at t = {} s, {}",
            i + 1,
            j.boom_angle_deg,
            j.time_s,
            describe_force(&j.force)
        ));
    }
    for (c, s) in recording.channels.iter().zip(test.sensors()) {
        let peak = c.samples.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
        ctx.say(format!(
            "  {}: boom {} deg, {:?}, polarity {:+}, peak |a| = {:.3} m/s^2",
            c.name, s.boom_angle_deg, s.direction, s.polarity, peak
        ));
    }
    Ok(())
}

fn describe_force(f: &enterprise_modal::synth::ForceShape) -> String {
    use enterprise_modal::synth::ForceShape;
    match f {
        ForceShape::CountermovementJump {
            body_mass_kg,
            jump_height_m,
            ..
        } => format!("countermovement jump, {body_mass_kg} kg, {jump_height_m} m high"),
        ForceShape::HalfSine {
            peak_force_n,
            duration_s,
        } => format!("half-sine {peak_force_n} N over {duration_s} s"),
        ForceShape::PiecewiseLinear { time_s, .. } => {
            format!("piecewise-linear force, {} knots", time_s.len())
        }
    }
}

const CONFIG_HEADER: &str = "# enterprise-modal synth configuration (every key optional; \
                             missing keys take the Enterprise defaults).\n\
                             # Use with: enterprise-modal synth --config FILE.toml --out FILE.csv\n\n";
