//! `enterprise-modal simulate`: the ride sequence through the analytical, rigid multibody and
//! flexible multibody models (paper sections 3, 4, 6 and 7). The command turns its flags into a
//! [`RideRequest`], calls [`simulate_ride`] and writes the outcome
//! ([`write_ride_report`]) and a summary.

use std::path::PathBuf;
use std::time::Instant;

use enterprise_modal::report::reduce::read_reduced_model;
use enterprise_modal::report::ride::write_ride_report;
use enterprise_modal::sim::extremes::WindowExtremes;
use enterprise_modal::sim::gondola::GondolaBody;
use enterprise_modal::sim::run::ModelRun;
use enterprise_modal::sim::{
    AdaptiveMethod, EquationForm, FrameRequest, IntegratorChoice, ModelKind, RideOutcome,
    RideParameters, RideRequest, RideSequence, simulate_ride,
};
use enterprise_modal::{Error, Result};

use super::Context;
use super::flags::Flags;

/// How the swing acceleration of the analytical model is computed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Equation {
    /// The closed-form corrected eq. (7) of the errata (the default).
    ClosedForm,
    /// Derived from the kinematic chain by d'Alembert's principle (same result, slower).
    Kinematic,
}

/// Which embedded Runge-Kutta pair integrates the ride.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum IntegratorArg {
    /// The model's own choice: DOP853 for every model today (fewest evaluations at the
    /// default tolerance).
    Auto,
    /// Dormand-Prince 5(4) with its 4th-order dense output, for every model.
    #[value(name = "dopri5")]
    DormandPrince54,
    /// DOP853 (order 8, 7th-order dense output), for every model.
    Dop853,
}

/// Which model of the paper.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum ModelArg {
    /// Point-mass gondolas on a rigid frame (corrected eq. 7).
    Analytical,
    /// Rigid gondolas with rotary inertia on their two hinge points, rigid frame.
    Rigid,
    /// Rigid gondolas on the flexible frame of the --frame reduced model.
    Flexible,
}

impl From<ModelArg> for ModelKind {
    fn from(m: ModelArg) -> Self {
        match m {
            ModelArg::Analytical => ModelKind::Analytical,
            ModelArg::Rigid => ModelKind::Rigid,
            ModelArg::Flexible => ModelKind::Flexible,
        }
    }
}

/// Arguments of `simulate`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Ride sequence: `paper` (as printed; psi ends at -0.03 rad), `consistent` (lowering at
    /// -/+0.0146667 rad/s^2, psi returns to 0) or a sequence TOML file.
    #[arg(
        long,
        default_value = "paper",
        value_name = "paper|consistent|FILE.toml"
    )]
    pub sequence: String,

    /// The model: `analytical` (point masses, eq. 7), `rigid` (rigid gondolas on two hinge
    /// points) or `flexible` (rigid gondolas on the --frame reduced model) [default: flexible
    /// with --frame, else analytical].
    #[arg(long, value_enum)]
    pub model: Option<ModelArg>,

    /// Run every model (analytical, rigid and, with --frame, flexible) on the same sequence and
    /// write their overlays and compare.csv.
    #[arg(long, conflicts_with = "model")]
    pub compare: bool,

    /// Ride parameter TOML file (default: the built-in models/ride/enterprise.toml).
    #[arg(long, value_name = "FILE")]
    pub params: Option<PathBuf>,

    /// Gondola TOML file of the multibody models (default: the built-in
    /// models/ride/gondola.toml).
    #[arg(long, value_name = "FILE")]
    pub gondola: Option<PathBuf>,

    /// Passenger point on the gondola axis for every model: distance from the hinge line in m
    /// (default: the parameter file's passenger_from_hinge_m for the analytical model, the
    /// gondola file's passenger_m for the multibody ones).
    #[arg(allow_negative_numbers = true, long, value_name = "M")]
    pub passenger_m: Option<f64>,

    /// Viscous hinge damping ratio zeta (c = 2 zeta m L^2 omega_0), overriding the file.
    #[arg(allow_negative_numbers = true, long, value_name = "ZETA")]
    pub hinge_damping_ratio: Option<f64>,

    /// Viscous hinge damping in N m s/deg (the paper's Simscape joints: 5), overriding the
    /// file; the same damper for every model.
    #[arg(
        allow_negative_numbers = true,
        long,
        value_name = "C",
        conflicts_with = "hinge_damping_ratio"
    )]
    pub hinge_damping_n_m_s_per_deg: Option<f64>,

    /// Output sample rate of ride.csv, frame.csv and the plots, Hz.
    #[arg(
        allow_negative_numbers = true,
        long,
        default_value_t = 20.0,
        value_name = "HZ"
    )]
    pub output_rate_hz: f64,

    /// Relative and absolute error tolerance of the adaptive integrator (DOP853 unless
    /// `--integrator` says otherwise; rad, rad/s; m, m/s for the frame's modal coordinates).
    #[arg(
        allow_negative_numbers = true,
        long,
        default_value_t = 1e-8,
        value_name = "TOL"
    )]
    pub tolerance: f64,

    /// The adaptive pair: `auto` (the model's own), `dopri5` or `dop853` for every model.
    /// At the same tolerance DOP853 takes fewer evaluations; on the flexible ride
    /// Dormand-Prince 5(4) is the more accurate per tolerance (docs/performance.md).
    #[arg(
        long,
        value_enum,
        default_value_t = IntegratorArg::Auto,
        conflicts_with = "fixed_step_s"
    )]
    pub integrator: IntegratorArg,

    /// Use fixed-step RK4 with this step in s instead of the adaptive integrator.
    #[arg(allow_negative_numbers = true, long, value_name = "S")]
    pub fixed_step_s: Option<f64>,

    /// How the analytical model's swing acceleration is computed (g-forces always come from
    /// the kinematic chain).
    #[arg(long, value_enum, default_value_t = Equation::ClosedForm)]
    pub equation: Equation,

    /// Reduced frame model (`reduced.json` written by `reduce`, or its directory): the
    /// flexible model's frame, and the quasi-static frame deflection of the others (frame.csv,
    /// fig16-frame-deflection.svg, `frame` in ride.json).
    #[arg(long, value_name = "REDUCED.json")]
    pub frame: Option<PathBuf>,

    /// Supports of the --frame file that hold the frame during the ride, by name, comma
    /// separated (a spring support of group G is named `G_<node>`). The default leaves out
    /// test conditions such as the parked wheel's `arm_rest`.
    #[arg(
        long,
        value_name = "NAMES",
        value_delimiter = ',',
        default_value = "bearing"
    )]
    pub frame_supports: Vec<String>,

    /// Modes of the supported frame up to this frequency are the flexible model's
    /// coordinates; the rest of its response is a static correction.
    #[arg(
        allow_negative_numbers = true,
        long,
        default_value_t = 15.0,
        value_name = "HZ"
    )]
    pub frame_cutoff_hz: f64,

    /// Modal damping ratio of the flexible frame's modes (the paper: 0.1).
    #[arg(
        allow_negative_numbers = true,
        long,
        default_value_t = 0.1,
        value_name = "ZETA"
    )]
    pub frame_damping_ratio: f64,

    /// Output directory.
    #[arg(long, default_value = "reports/ride", value_name = "DIR")]
    pub out: PathBuf,
}

/// The ride parameters and the gondola of the flags.
fn parameters(args: &Args) -> Result<(RideParameters, GondolaBody, String)> {
    let mut params = match &args.params {
        Some(p) => RideParameters::read(p)?,
        None => RideParameters::default(),
    };
    let (mut gondola, source) = match &args.gondola {
        Some(p) => (GondolaBody::read(p)?, p.display().to_string()),
        None => (
            GondolaBody::default(),
            "built-in (models/ride/gondola.toml)".to_string(),
        ),
    };
    if let Some(s) = args.passenger_m {
        if !(s.is_finite() && (0.0..=10.0).contains(&s)) {
            return Err(Error::parameter(
                "--passenger-m",
                format!("the passenger point must be 0 to 10 m from the hinge, got {s}"),
            ));
        }
        params.passenger_from_hinge_m = s;
        gondola.passenger_m = [0.0, 0.0, -s];
    }
    if let Some(z) = args.hinge_damping_ratio {
        params.hinge_damping_ratio = z;
        params
            .validate()
            .map_err(|e| e.context(format!("--hinge-damping-ratio {z}")))?;
    }
    if let Some(c) = args.hinge_damping_n_m_s_per_deg {
        // One damper for every model: as a ratio of the ride parameters' point mass.
        let per_rad = c.to_degrees();
        params.hinge_damping_ratio =
            per_rad / (2.0 * params.m_kg * params.l_m * params.l_m * params.omega_0_rad_s());
        params
            .validate()
            .map_err(|e| e.context(format!("--hinge-damping-n-m-s-per-deg {c}")))?;
    }
    params.validate()?;
    Ok((params, gondola, source))
}

/// The request of the flags (reads the sequence, parameter, gondola and frame files).
fn request(args: &Args) -> Result<(RideRequest, String)> {
    let sequence = RideSequence::resolve(&args.sequence)?;
    let (params, gondola, gondola_source) = parameters(args)?;
    let models: Vec<ModelKind> = match (args.compare, args.model, &args.frame) {
        (true, _, Some(_)) => vec![ModelKind::Flexible, ModelKind::Rigid, ModelKind::Analytical],
        (true, _, None) => vec![ModelKind::Rigid, ModelKind::Analytical],
        (false, Some(m), _) => vec![m.into()],
        (false, None, Some(_)) => vec![ModelKind::Flexible],
        (false, None, None) => vec![ModelKind::Analytical],
    };
    let frame = match &args.frame {
        Some(path) => Some(FrameRequest {
            reduced: read_reduced_model(path)?,
            file: path.display().to_string(),
            supports: args.frame_supports.clone(),
            cutoff_hz: args.frame_cutoff_hz,
            damping_ratio: args.frame_damping_ratio,
        }),
        None => None,
    };
    let tolerance = args.tolerance;
    let integrator = match (args.fixed_step_s, args.integrator) {
        (Some(step_s), _) => IntegratorChoice::FixedStep { step_s },
        (None, IntegratorArg::Auto) => IntegratorChoice::Adaptive { tolerance },
        (None, IntegratorArg::DormandPrince54) => IntegratorChoice::AdaptiveWith {
            method: AdaptiveMethod::DormandPrince54,
            tolerance,
        },
        (None, IntegratorArg::Dop853) => IntegratorChoice::AdaptiveWith {
            method: AdaptiveMethod::Dop853,
            tolerance,
        },
    };
    let request = RideRequest {
        sequence,
        params,
        gondola,
        models,
        equation: match args.equation {
            Equation::Kinematic => EquationForm::Kinematic,
            Equation::ClosedForm => EquationForm::ClosedForm,
        },
        integrator,
        output_rate_hz: args.output_rate_hz,
        frame,
    };
    Ok((request, gondola_source))
}

/// Runs `simulate`.
pub fn run(args: &Args, ctx: Context) -> Result<()> {
    let start = Instant::now();
    let (request, gondola_source) = request(args)?;
    let outcome = simulate_ride(&request)?;
    let written = write_ride_report(&args.out, &outcome, &gondola_source)?;
    summarise(&outcome, &ctx);
    let samples = outcome.runs[0].samples.time_s.len();
    ctx.say(format!(
        "wrote {} files to {} ({samples} samples at {} Hz) in {:.1} ms",
        written.len(),
        args.out.display(),
        outcome.output_rate_hz,
        start.elapsed().as_secs_f64() * 1e3
    ));
    Ok(())
}

fn window_line(label: &str, w: &WindowExtremes) -> String {
    format!(
        "  {label} [{:.0}, {:.0}] s: theta {:.2} to {:.2} deg, Gx {:.3} to {:.3}, Gy {:.3} to \
         {:.3}, Gz {:.3} to {:.3}",
        w.start_s,
        w.end_s,
        w.theta_deg.min.value,
        w.theta_deg.max.value,
        w.gx.min.value,
        w.gx.max.value,
        w.gy.min.value,
        w.gy.max.value,
        w.gz.min.value,
        w.gz.max.value
    )
}

fn run_lines(run: &ModelRun, ctx: &Context) {
    let s = &run.solver;
    ctx.say(format!("model: {}", run.name));
    ctx.say(format!(
        "  solver: {}{}; {} segments, {} steps ({} rejected), {} evaluations, {:.1} ms",
        s.method,
        match (s.rtol, s.fixed_step_s) {
            (Some(t), _) => format!(", tolerance {t:e}"),
            (_, Some(h)) => format!(", step {h} s"),
            _ => String::new(),
        },
        s.segments,
        s.stats.accepted_steps,
        s.stats.rejected_steps,
        s.stats.rhs_evaluations,
        s.solve_time_s * 1e3
    ));
    ctx.say(window_line("whole ride", &run.ride_extremes));
    if let Some(u) = &run.upright_extremes {
        ctx.say(window_line("upright   ", u));
    }
    if let Some(m) = &run.frame_metrics {
        let mut line = format!(
            "  frame at {}: static {:.3} mm along the axis (mean of all points {:.3} mm)",
            m.point, m.static_axial_mm, m.static_mean_axial_mm
        );
        if let Some(w) = &m.upright {
            line.push_str(&format!(
                "; upright: mean {:.3} mm, once per revolution {:.3} mm, dynamic up to {:.3} mm \
                 (RMS {:.3} mm)",
                w.mean_axial_mm,
                w.once_per_revolution_amplitude_mm,
                w.dynamic_max_mm,
                w.dynamic_rms_mm
            ));
        }
        ctx.say(line);
    }
}

fn summarise(outcome: &RideOutcome, ctx: &Context) {
    let sequence = &outcome.sequence;
    let (peak, _) = sequence.peak_lift();
    let end = sequence.final_drive();
    ctx.say(format!(
        "ride sequence `{}` ({}): {}; peak lift {:.2} deg, final lift {:.4} rad{}",
        sequence.name(),
        sequence.source(),
        sequence.spec().description,
        peak.to_degrees(),
        if end.psi.abs() < 1e-9 { 0.0 } else { end.psi },
        if end.psi.abs() > 1e-9 {
            " (does not return to 0)"
        } else {
            ""
        }
    ));
    let p = &outcome.params;
    ctx.say(format!(
        "{} gondolas, R = {:.4} m, L = {} m, D = {} m, H = {} m (D, H not published), m = {} kg, \
         hinge damping {:.4} N m s/deg (ratio {:.4})",
        p.gondola_count,
        p.r_m,
        p.l_m,
        p.d_m,
        p.h_m,
        p.m_kg,
        p.hinge_damping_n_m_s_per_rad().to_radians(),
        p.hinge_damping_ratio
    ));
    if let Some(f) = &outcome.frame {
        ctx.say(format!(
            "frame: {} ({}, {} supported DOF){}",
            f.reduced_model,
            f.reduction,
            f.supported_dofs,
            f.modal.as_ref().map_or(String::new(), |m| format!(
                "; flexible: {} modes up to {} Hz ({:.2} to {:.2} Hz) + static correction, \
                 damping {}",
                m.kept_frequencies_hz.len(),
                m.cutoff_hz,
                m.kept_frequencies_hz.first().copied().unwrap_or(f64::NAN),
                m.kept_frequencies_hz.last().copied().unwrap_or(f64::NAN),
                m.damping_ratio
            ))
        ));
    }
    for run in &outcome.runs {
        run_lines(run, ctx);
    }
    for d in &outcome.differences {
        ctx.say(format!(
            "{} - {}: largest difference theta {:.3} deg (t = {:.2} s, gondola {}), Gx {:.4}, \
             Gy {:.4}, Gz {:.4}{}",
            d.a.name(),
            d.b.name(),
            d.theta_deg.value,
            d.theta_deg.t_s,
            d.theta_deg.index,
            d.g_force[0].value,
            d.g_force[1].value,
            d.g_force[2].value,
            d.frame_axial_mm
                .map_or(String::new(), |f| format!(", frame uz {:.3} mm", f.value))
        ));
    }
    let notes = outcome
        .notes
        .iter()
        .chain(outcome.frame.iter().flat_map(|f| f.notes.iter()));
    for n in notes {
        ctx.say(format!("note: {}", Flags::SIMULATE.spell_in(n)));
    }
}
