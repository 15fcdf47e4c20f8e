//! `enterprise-modal simulate`: the ride sequence through the analytical gondola model, with
//! passenger g-forces, written as `ride.csv`, `ride.json` and figures 4, 14 and 15; with
//! `--frame`, the quasi-static frame deflection from a reduced model (`frame.csv`,
//! `frame-deflection.svg`).

use std::path::PathBuf;
use std::time::Instant;

use enterprise_modal::report::reduce::read_reduced_model;
use enterprise_modal::report::ride::{RideReport, SolverInfo, write_ride_csv, write_ride_summary};
use enterprise_modal::report::ride_frame::{FrameSummary, write_frame_files};
use enterprise_modal::sim::dopri5::Dopri5;
use enterprise_modal::sim::extremes::window_extremes;
use enterprise_modal::sim::frame_deflection::{FrameDeflection, select_supports};
use enterprise_modal::sim::ode::Integrator;
use enterprise_modal::sim::ride::{equilibrium_along_ride, sample_times, simulate};
use enterprise_modal::sim::rk4::Rk4;
use enterprise_modal::sim::{
    EquationForm, PointMassGondolas, RideModel, RideParameters, RideSequence,
};
use enterprise_modal::{Error, Result};

use super::Context;

/// Largest number of output samples (a guard against a mistyped rate).
const MAX_SAMPLES: usize = 2_000_000;

/// How the swing acceleration is computed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Equation {
    /// The closed-form corrected eq. (7) of the errata (the default).
    ClosedForm,
    /// Derived from the kinematic chain by d'Alembert's principle (same result, slower).
    Kinematic,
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

    /// Ride parameter TOML file (default: the built-in models/ride/enterprise.toml).
    #[arg(long, value_name = "FILE")]
    pub params: Option<PathBuf>,

    /// Passenger point on the gondola axis: distance from the hinge line in m (default: the
    /// parameter file's passenger_from_hinge_m; L = centre of mass).
    #[arg(allow_negative_numbers = true, long, value_name = "M")]
    pub passenger_m: Option<f64>,

    /// Viscous hinge damping ratio zeta (c = 2 zeta m L^2 omega_0), overriding the file.
    #[arg(allow_negative_numbers = true, long, value_name = "ZETA")]
    pub hinge_damping_ratio: Option<f64>,

    /// Output sample rate of ride.csv and the plots, Hz.
    #[arg(
        allow_negative_numbers = true,
        long,
        default_value_t = 20.0,
        value_name = "HZ"
    )]
    pub output_rate_hz: f64,

    /// Relative and absolute error tolerance of the adaptive Dormand-Prince 5(4) integrator
    /// (rad, rad/s).
    #[arg(
        allow_negative_numbers = true,
        long,
        default_value_t = 1e-8,
        value_name = "TOL"
    )]
    pub tolerance: f64,

    /// Use fixed-step RK4 with this step in s instead of the adaptive integrator.
    #[arg(allow_negative_numbers = true, long, value_name = "S")]
    pub fixed_step_s: Option<f64>,

    /// How the swing acceleration is computed (g-forces always come from the kinematic chain).
    #[arg(long, value_enum, default_value_t = Equation::ClosedForm)]
    pub equation: Equation,

    /// Reduced frame model (`reduced.json` written by `reduce`, or its directory): adds the
    /// quasi-static frame deflection at the gondola interface points, in mm (`frame.csv`,
    /// `frame-deflection.svg`, `frame` in ride.json).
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

    /// Output directory.
    #[arg(long, default_value = "reports/ride", value_name = "DIR")]
    pub out: PathBuf,
}

/// The reduced frame model of `--frame`, ready for the deflection solve.
struct FrameInput {
    file: String,
    reduction: String,
    model: FrameDeflection,
    notes: Vec<String>,
}

fn read_frame(
    path: &std::path::Path,
    support_names: &[String],
    params: &RideParameters,
) -> Result<FrameInput> {
    let reduced = read_reduced_model(path)?;
    let file = path.display().to_string();
    let supports = select_supports(&reduced.supports, support_names, &file)?;
    let model = FrameDeflection::on_supports(&reduced, &supports, params.gondola_count, &file)?;
    let mut notes = vec![format!(
        "frame held by the supports {} of {file}",
        support_names.join(", ")
    )];
    let gondola_kg: f64 = reduced
        .excluded_masses
        .iter()
        .filter(|m| m.group.as_deref() == Some("gondolas"))
        .map(|m| m.mass_kg)
        .sum();
    let ride_kg = params.m_kg * params.gondola_count as f64;
    if gondola_kg > 0.0 && (gondola_kg - ride_kg).abs() > 1e-9 * ride_kg {
        notes.push(format!(
            "the reduced model's source lumps {gondola_kg:.3} kg of gondolas, the ride \
             parameters {ride_kg:.3} kg; the hinge forces use the ride parameters"
        ));
    }
    let g = reduced.gravity_m_s2;
    let g_model = (g[0] * g[0] + g[1] * g[1] + g[2] * g[2]).sqrt();
    if (g_model - params.g_m_s2).abs() > 1e-9 * params.g_m_s2 {
        notes.push(format!(
            "the reduced model's source uses g = {g_model} m/s^2, the ride {} m/s^2; the \
             loads use the ride's",
            params.g_m_s2
        ));
    }
    Ok(FrameInput {
        file,
        reduction: reduced.method.label(),
        model,
        notes,
    })
}

/// Runs `simulate`.
pub fn run(args: &Args, ctx: Context) -> Result<()> {
    let start = Instant::now();
    let sequence = RideSequence::resolve(&args.sequence)?;
    let mut params = match &args.params {
        Some(p) => RideParameters::read(p)?,
        None => RideParameters::default(),
    };
    if let Some(s) = args.passenger_m {
        if !(s.is_finite() && s >= 0.0) {
            return Err(Error::parameter(
                "--passenger-m",
                format!("the passenger point must be a distance >= 0 m from the hinge, got {s}"),
            ));
        }
        params.passenger_from_hinge_m = s;
    }
    if let Some(z) = args.hinge_damping_ratio {
        if !(z.is_finite() && z >= 0.0) {
            return Err(Error::parameter(
                "--hinge-damping-ratio",
                format!("the damping ratio must be >= 0, got {z}"),
            ));
        }
        params.hinge_damping_ratio = z;
    }
    params.validate()?;
    let form = match args.equation {
        Equation::Kinematic => EquationForm::Kinematic,
        Equation::ClosedForm => EquationForm::ClosedForm,
    };
    let model = PointMassGondolas::new(&params, form)?;
    // Read the frame model before integrating, so that a bad file fails fast.
    let frame = args
        .frame
        .as_deref()
        .map(|p| read_frame(p, &args.frame_supports, &params))
        .transpose()?;
    let times = sample_times(sequence.duration_s(), args.output_rate_hz, MAX_SAMPLES)
        .map_err(|_| rate_error(args.output_rate_hz))?;

    let (integrator, solver_base): (Box<dyn Integrator>, SolverInfo) = match args.fixed_step_s {
        Some(h) => {
            let rk4 = Rk4::new(h).map_err(|e| Error::parameter("--fixed-step-s", e.to_string()))?;
            let info = SolverInfo {
                method: rk4.name(),
                rtol: None,
                atol: None,
                fixed_step_s: Some(h),
                segments: 0,
                stats: Default::default(),
            };
            (Box::new(rk4), info)
        }
        None => {
            let tol = args.tolerance;
            let dp = Dopri5::new(tol, tol)
                .map_err(|e| Error::parameter("--tolerance", e.to_string()))?;
            let info = SolverInfo {
                method: dp.name(),
                rtol: Some(tol),
                atol: Some(tol),
                fixed_step_s: None,
                segments: 0,
                stats: Default::default(),
            };
            (Box::new(dp), info)
        }
    };

    let solution = simulate(&model, &sequence, integrator.as_ref())?;
    let solve_time = start.elapsed();
    // Sampling is independent per time: use the machine's second core.
    let samples = solution.sample_parallel(&model, &sequence, &times, 2);
    let frame_result = match &frame {
        Some(f) => {
            let series = f.model.along_ride(&params, &samples)?;
            let summary = FrameSummary::new(
                &f.model,
                f.reduction.clone(),
                f.file.clone(),
                &series,
                f.notes.clone(),
            );
            Some((series, summary))
        }
        None => None,
    };

    // ride.csv is most of the output: format and write it on a second thread while the
    // extremes, the equilibrium curve, ride.json and the figures are computed here.
    let (csv_result, summary) = std::thread::scope(|scope| {
        let csv = scope.spawn(|| write_ride_csv(&args.out, &samples));
        let summary = (|| {
            let ride_extremes = window_extremes(
                &model,
                &sequence,
                &solution,
                &samples,
                0.0,
                sequence.duration_s(),
            );
            let upright_extremes = sequence
                .upright_interval()
                .map(|(a, b)| window_extremes(&model, &sequence, &solution, &samples, a, b));
            // The equilibrium curve is smooth: about a thousand points are plenty for the figures.
            let stride = times.len().div_ceil(1000).max(1);
            let equilibrium_times: Vec<f64> = times.iter().copied().step_by(stride).collect();
            let equilibrium = equilibrium_along_ride(&params, &sequence, 0, &equilibrium_times);
            let solver = SolverInfo {
                segments: solution.segments,
                stats: solution.stats,
                ..solver_base.clone()
            };
            let report = RideReport {
                sequence: &sequence,
                params: &params,
                model: model.name(),
                solver: solver.clone(),
                output_rate_hz: args.output_rate_hz,
                samples: &samples,
                ride_extremes,
                upright_extremes,
                equilibrium_times: &equilibrium_times,
                equilibrium: &equilibrium,
                frame: frame_result.as_ref().map(|(_, s)| s),
            };
            let mut written = write_ride_summary(&args.out, &report)?;
            if let (Some(f), Some((series, _))) = (&frame, &frame_result) {
                written.extend(write_frame_files(
                    &args.out,
                    &f.model,
                    series,
                    sequence.name(),
                )?);
            }
            Ok::<_, Error>((written, ride_extremes, upright_extremes, solver))
        })();
        let csv = csv
            .join()
            .unwrap_or_else(|_| Err(Error::analysis("writing ride.csv failed (thread panicked)")));
        (csv, summary)
    });
    let csv_path = csv_result?;
    let (mut written, ride_extremes, upright_extremes, solver) = summary?;
    written.insert(0, csv_path);

    // Human summary.
    let (peak, _) = sequence.peak_lift();
    let end = sequence.final_drive();
    ctx.say(format!(
        "ride sequence `{}` ({})",
        sequence.name(),
        sequence.source()
    ));
    ctx.say(format!(
        "  {}; peak lift {:.2} deg, final lift {:.4} rad{}",
        sequence.spec().description,
        peak.to_degrees(),
        if end.psi.abs() < 1e-9 { 0.0 } else { end.psi },
        if end.psi.abs() > 1e-9 {
            " (does not return to 0)"
        } else {
            ""
        }
    ));
    ctx.say(format!("model: {}", model.name()));
    ctx.say(format!(
        "  {} gondolas, R = {} m, L = {} m, D = {} m, H = {} m (D, H not published), m = {} kg, \
         hinge damping ratio {}, passenger {} m from the hinge{}",
        params.gondola_count,
        params.r_m,
        params.l_m,
        params.d_m,
        params.h_m,
        params.m_kg,
        params.hinge_damping_ratio,
        params.passenger_from_hinge_m,
        if params.passenger_at_centre_of_mass() {
            " (centre of mass)"
        } else {
            ""
        }
    ));
    ctx.say(format!(
        "solver: {}{}; {} segments, {} steps ({} rejected), {} evaluations, {:.1} ms",
        solver.method,
        match (solver.rtol, solver.fixed_step_s) {
            (Some(t), _) => format!(", tolerance {t:e}"),
            (_, Some(h)) => format!(", step {h} s"),
            _ => String::new(),
        },
        solver.segments,
        solver.stats.accepted_steps,
        solver.stats.rejected_steps,
        solver.stats.rhs_evaluations,
        solve_time.as_secs_f64() * 1e3
    ));
    let line = |label: &str, w: &enterprise_modal::sim::extremes::WindowExtremes| {
        format!(
            "{label} [{:.0}, {:.0}] s: theta {:.2} to {:.2} deg, Gx {:.3} to {:.3}, Gy {:.3} to {:.3}, Gz {:.3} to {:.3}",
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
    };
    ctx.say(line("whole ride", &ride_extremes));
    if let Some(u) = &upright_extremes {
        ctx.say(line("upright   ", u));
    }
    if let (Some(f), Some((_, s))) = (&frame, &frame_result) {
        ctx.say(format!(
            "frame: {} ({}, {} supported DOF)",
            f.file,
            f.reduction,
            f.model.supported_dofs()
        ));
        if let (Some(m), Some(lo), Some(hi)) = (&s.max_deflection, &s.min_axial, &s.max_axial) {
            ctx.say(format!(
                "  max deflection {:.3} mm at {} (t = {:.2} s); along the axis {:.3} mm ({}, \
                 t = {:.2} s) to {:.3} mm ({}, t = {:.2} s)",
                m.value_mm,
                m.point,
                m.time_s,
                lo.value_mm,
                lo.point,
                lo.time_s,
                hi.value_mm,
                hi.point,
                hi.time_s
            ));
        }
        for n in &s.notes {
            ctx.say(format!("  note: {n}"));
        }
    }
    ctx.say(format!(
        "wrote {} files to {} ({} samples at {} Hz) in {:.1} ms",
        written.len(),
        args.out.display(),
        times.len(),
        args.output_rate_hz,
        start.elapsed().as_secs_f64() * 1e3
    ));
    Ok(())
}

fn rate_error(rate: f64) -> Error {
    Error::parameter(
        "--output-rate-hz",
        format!("must be a positive rate in Hz giving at most {MAX_SAMPLES} samples, got {rate}"),
    )
}
