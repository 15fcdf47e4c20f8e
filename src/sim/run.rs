//! One call that runs a ride: [`simulate_ride`] takes a [`RideRequest`] (the sequence, the
//! parameters, the gondola, which models, the integrator, the output rate and optionally the
//! reduced frame) and returns a [`RideOutcome`] (per model the sampled ride, its extremes, the
//! frame's deflection and figures; the equilibrium curve; the differences between the models).
//! Reading the input files and writing the reports are the caller's (the CLI's) business.
//!
//! Inputs are checked at the door against their stated ranges: the sequence and the parameters
//! by their own constructors, here the output rate, the tolerance, and a fixed step against the
//! fastest motion the model must resolve. The integration's dense output is capped
//! ([`super::ride::MAX_TRAJECTORY_BYTES`]): a ride too stiff for the explicit integrator stops
//! with an error instead of growing without bound.

use std::time::Instant;

use serde::Serialize;

use super::compare::{ModelDifference, difference};
use super::dop853::Dop853;
use super::dopri5::Dopri5;
use super::equilibrium::EquilibriumState;
use super::extremes::{WindowExtremes, window_extremes};
use super::flexible::FlexibleRide;
use super::frame_deflection::{FrameDeflection, QuasiStaticFrame};
use super::frame_interface::{InterfacePoint, select_supports};
use super::frame_metrics::{FrameMetrics, frame_metrics};
use super::frame_modes::{ModalFrame, ModalOptions};
use super::gondola::GondolaBody;
use super::model::{ModelKind, RideModel};
use super::ode::{IntegrationStats, Integrator};
use super::params::RideParameters;
use super::point_mass::{EquationForm, PointMassGondolas};
use super::ride::{RideSamples, RideSolution, equilibrium_along_ride, sample_times, simulate};
use super::rigid::{HingeGeometry, RigidGondolas};
use super::rk4::Rk4;
use super::sequence::RideSequence;
use super::supported_frame::SupportedFrame;
use crate::error::{Error, OptionHint, Result};
use crate::reduce::ReducedModel;

/// Largest number of output samples (a guard against a mistyped rate).
pub const MAX_SAMPLES: usize = 2_000_000;
/// Tightest and loosest tolerance of the adaptive integrator.
pub const TOLERANCE_RANGE: (f64, f64) = (1e-12, 1e-3);
/// A fixed RK4 step must satisfy `h omega_max <= MAX_STEP_PHASE` for the fastest rate
/// `omega_max` the model must resolve (RK4's error per step is of order `(h omega)^5 / 120`;
/// at 0.5 it is about 3e-4 of the amplitude, and RK4 is unstable beyond 2.8).
pub const MAX_STEP_PHASE: f64 = 0.5;
/// Default interface point of the single-point frame figures (the first, `interface_01`).
pub const REPORTED_POINT: usize = 0;

/// An adaptive embedded Runge-Kutta pair.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AdaptiveMethod {
    /// Dormand-Prince 5(4) ([`Dopri5`]).
    DormandPrince54,
    /// DOP853, order 8 with a 7th-order dense output ([`Dop853`]).
    Dop853,
}

impl AdaptiveMethod {
    /// The method [`IntegratorChoice::Adaptive`] uses for a model of kind `kind`: DOP853 for
    /// every model. On the paper's ride at the default tolerance 1e-8, against Dormand-Prince
    /// 5(4) at 1e-11: the analytical model in 17,603 evaluations instead of 35,976, with a
    /// sixth of the error (swing angle 1.5e-5 against 9.9e-5 deg, swing rate 4.7e-5 against
    /// 3.1e-4 deg/s); the rigid model in 17,723 instead of 36,534, with a tenth of the swing
    /// angle's error (1.0e-5 against 9.8e-5 deg); the flexible model in 47,475 instead of
    /// 60,978 (there at a larger error per tolerance: its steps no longer resolve the highest
    /// frame mode's free motion; see docs/performance.md). Kept a function of the model so that
    /// a model for which another pair is better can have it.
    pub fn for_model(kind: ModelKind) -> Self {
        match kind {
            ModelKind::Flexible | ModelKind::Rigid | ModelKind::Analytical => Self::Dop853,
        }
    }
}

/// How the ride is integrated.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum IntegratorChoice {
    /// Adaptive, with this relative and absolute tolerance, by the model's method
    /// ([`AdaptiveMethod::for_model`]).
    Adaptive {
        /// Tolerance (rad, rad/s, m, m/s).
        tolerance: f64,
    },
    /// Adaptive by `method` with this relative and absolute tolerance.
    AdaptiveWith {
        /// The pair.
        method: AdaptiveMethod,
        /// Tolerance (rad, rad/s, m, m/s).
        tolerance: f64,
    },
    /// Fixed-step RK4.
    FixedStep {
        /// Step, s.
        step_s: f64,
    },
}

/// The reduced frame of a ride.
#[derive(Debug, Clone)]
pub struct FrameRequest {
    /// The reduced model.
    pub reduced: ReducedModel,
    /// Its file, as given (for messages and reports).
    pub file: String,
    /// Names of the supports that hold the frame in the ride.
    pub supports: Vec<String>,
    /// Supported modes up to this frequency are coordinates of the flexible model, Hz.
    pub cutoff_hz: f64,
    /// Modal damping ratio of the flexible model.
    pub damping_ratio: f64,
}

/// Everything a ride needs.
#[derive(Debug, Clone)]
pub struct RideRequest {
    /// The ride sequence.
    pub sequence: RideSequence,
    /// Ride parameters (validated again here).
    pub params: RideParameters,
    /// The rigid gondola of the multibody models.
    pub gondola: GondolaBody,
    /// The models to run, in order (the first is the primary one).
    pub models: Vec<ModelKind>,
    /// How the analytical model computes its swing acceleration.
    pub equation: EquationForm,
    /// The integrator.
    pub integrator: IntegratorChoice,
    /// Output sample rate, Hz.
    pub output_rate_hz: f64,
    /// The reduced frame, if any.
    pub frame: Option<FrameRequest>,
}

/// How a ride was integrated, for the report.
#[derive(Debug, Clone, Serialize)]
pub struct SolverInfo {
    /// Integrator name.
    pub method: String,
    /// Relative tolerance (adaptive method).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub rtol: Option<f64>,
    /// Absolute tolerance (adaptive method).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub atol: Option<f64>,
    /// Requested fixed step, s (fixed-step method).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub fixed_step_s: Option<f64>,
    /// Integration segments (restarts at the sequence's knots).
    pub segments: usize,
    /// Step and evaluation counts.
    #[serde(flatten)]
    pub stats: IntegrationStats,
    /// The fastest rate of the model's own motion (rad/s) that the steps resolve.
    pub fastest_rate_rad_s: f64,
    /// Wall time of the integration, s.
    pub solve_time_s: f64,
}

/// The flexible model's frame coordinates, for the report.
#[derive(Debug, Clone, Serialize)]
pub struct ModalInfo {
    /// Cutoff, Hz.
    pub cutoff_hz: f64,
    /// Frequencies of the supported frame's modes kept as coordinates, Hz.
    pub kept_frequencies_hz: Vec<f64>,
    /// The lowest frequencies of the supported frame (up to 40), Hz.
    pub supported_frequencies_hz: Vec<f64>,
    /// Modal damping ratio.
    pub damping_ratio: f64,
    /// What the rest of the frame's response is.
    pub static_correction: &'static str,
    /// What the inertia coupling keeps and leaves out.
    pub inertia_coupling: &'static str,
}

/// The frame of a ride, for the report.
#[derive(Debug, Clone, Serialize)]
pub struct FrameInfo {
    /// The reduced model's file.
    pub reduced_model: String,
    /// Its reduction method.
    pub reduction: String,
    /// Supports that hold it.
    pub supports: Vec<String>,
    /// DOFs on the supports.
    pub supported_dofs: usize,
    /// Interface point labels, in angle order.
    pub points: Vec<String>,
    /// Tips A (spherical joint) and B (telescopic joint) of each simulator gondola.
    pub hangs_from: Vec<[String; 2]>,
    /// Angle of the model axes' x from the wheel frame's x about the wheel axis, deg.
    pub model_axes_angle_deg: f64,
    /// Radius of the hinge lines, m (the ride's R for every model of this run).
    pub hinge_radius_m: f64,
    /// The flexible model's coordinates, if it ran.
    pub modal: Option<ModalInfo>,
    /// Things to know.
    pub notes: Vec<String>,
}

/// One model's ride.
#[derive(Debug, Clone)]
pub struct ModelRun {
    /// Which model.
    pub kind: ModelKind,
    /// Its description.
    pub name: String,
    /// How it was integrated.
    pub solver: SolverInfo,
    /// The sampled ride (with the frame's deflection when the ride has a frame).
    pub samples: RideSamples,
    /// Extremes over the ride.
    pub ride_extremes: WindowExtremes,
    /// Extremes over the upright phase.
    pub upright_extremes: Option<WindowExtremes>,
    /// The frame's figures, when the ride has a frame.
    pub frame_metrics: Option<FrameMetrics>,
}

/// Everything a ride gives.
#[derive(Debug, Clone)]
pub struct RideOutcome {
    /// The sequence run.
    pub sequence: RideSequence,
    /// The parameters used (with the frame's hinge radius as `R_m` when a frame is given).
    pub params: RideParameters,
    /// The rigid gondola of the multibody models.
    pub gondola: GondolaBody,
    /// Output rate, Hz.
    pub output_rate_hz: f64,
    /// One run per model, in the order asked.
    pub runs: Vec<ModelRun>,
    /// Times of `equilibrium`, s.
    pub equilibrium_times: Vec<f64>,
    /// Instantaneous equilibrium of gondola 0 (eq. 9, 11, 13).
    pub equilibrium: Vec<Option<EquilibriumState>>,
    /// The frame, if any.
    pub frame: Option<FrameInfo>,
    /// Differences between the models (every pair, later model first).
    pub differences: Vec<ModelDifference>,
    /// Things to know.
    pub notes: Vec<String>,
}

/// Runs the ride of `request` (see the module docs).
pub fn simulate_ride(request: &RideRequest) -> Result<RideOutcome> {
    check_request(request)?;
    let mut params = request.params.clone();
    let mut notes = Vec::new();
    let frame = request
        .frame
        .as_ref()
        .map(|f| prepare_frame(f, &mut params, &mut notes))
        .transpose()?;
    let times = sample_times(
        request.sequence.duration_s(),
        request.output_rate_hz,
        MAX_SAMPLES,
    )?;
    let mut runs = Vec::with_capacity(request.models.len());
    let mut modal = None;
    for &kind in &request.models {
        let built = build_model(kind, request, &params, frame.as_ref())?;
        if let Some(info) = built.modal {
            modal = Some(info);
        }
        let points = frame
            .as_ref()
            .map(|f| f.frame.interface.points())
            .unwrap_or(&[]);
        runs.push(run_model(built.model.as_ref(), request, &times, points)?);
    }
    let stride = times.len().div_ceil(1000).max(1);
    let equilibrium_times: Vec<f64> = times.iter().copied().step_by(stride).collect();
    let equilibrium = equilibrium_along_ride(&params, &request.sequence, 0, &equilibrium_times);
    let mut differences = Vec::new();
    for i in 0..runs.len() {
        for j in 0..i {
            differences.push(difference(
                (runs[i].kind, &runs[i].samples),
                (runs[j].kind, &runs[j].samples),
            ));
        }
    }
    let frame = frame.map(|f| FrameInfo {
        modal,
        notes: [f.notes.clone(), f.frame.notes.clone()].concat(),
        ..f.info
    });
    Ok(RideOutcome {
        sequence: request.sequence.clone(),
        params,
        gondola: request.gondola.clone(),
        output_rate_hz: request.output_rate_hz,
        runs,
        equilibrium_times,
        equilibrium,
        frame,
        differences,
        notes,
    })
}

fn check_request(request: &RideRequest) -> Result<()> {
    request.params.validate()?;
    request.gondola.validate()?;
    if request.models.is_empty() {
        return Err(Error::parameter("models", "no model to run"));
    }
    if request.models.contains(&ModelKind::Flexible) && request.frame.is_none() {
        return Err(needs_frame());
    }
    let rate = request.output_rate_hz;
    if !(rate.is_finite() && rate > 0.0) {
        return Err(Error::parameter(
            "output_rate_hz",
            format!("must be a positive rate in Hz, got {rate}"),
        ));
    }
    let samples = request.sequence.duration_s() * rate;
    if samples + 2.0 > MAX_SAMPLES as f64 {
        return Err(Error::parameter(
            "output_rate_hz",
            format!(
                "{rate} Hz over the {} s of the sequence `{}` gives {samples:.0} samples, more \
                 than the limit of {MAX_SAMPLES}",
                request.sequence.duration_s(),
                request.sequence.name()
            ),
        ));
    }
    match request.integrator {
        IntegratorChoice::Adaptive { tolerance }
        | IntegratorChoice::AdaptiveWith { tolerance, .. } => {
            let (lo, hi) = TOLERANCE_RANGE;
            if !(tolerance.is_finite() && (lo..=hi).contains(&tolerance)) {
                return Err(Error::parameter(
                    "integrator.tolerance",
                    format!("must be in [{lo:e}, {hi:e}], got {tolerance}"),
                ));
            }
        }
        IntegratorChoice::FixedStep { step_s } => {
            if !(step_s.is_finite() && step_s > 0.0) {
                return Err(Error::parameter(
                    "integrator.step_s",
                    format!("must be a positive time in s, got {step_s}"),
                ));
            }
        }
    }
    Ok(())
}

/// The flexible model without a frame to run on.
fn needs_frame() -> Error {
    Error::parameter("models", "the flexible model needs the reduced frame").with_hints(vec![
        OptionHint::set(
            "frame",
            "DIR/reduced.json",
            "gives it (written by `reduce`)",
        ),
    ])
}

/// The frame prepared for the models, with what the report says about it.
struct PreparedFrame {
    frame: SupportedFrame,
    reduced: ReducedModel,
    file: String,
    cutoff_hz: f64,
    damping_ratio: f64,
    info: FrameInfo,
    notes: Vec<String>,
}

fn prepare_frame(
    f: &FrameRequest,
    params: &mut RideParameters,
    notes: &mut Vec<String>,
) -> Result<PreparedFrame> {
    let supports = select_supports(&f.reduced.supports, &f.supports, &f.file)?;
    let frame = SupportedFrame::new(&f.reduced, &supports, params, &f.file)?;
    let radius = frame.interface.hinge_geometry(&f.file).hinge_radius_m();
    if (radius - params.r_m).abs() > 1e-9 * params.r_m {
        notes.push(format!(
            "the gondolas hang from the frame's interface points: every model of this run uses \
             the frame's hinge-line radius R = {radius:.4} m (the ride parameters give {} m)",
            params.r_m
        ));
        params.r_m = radius;
    }
    let interface = &frame.interface;
    let points: Vec<String> = interface.points().iter().map(|p| p.label.clone()).collect();
    let x = interface.wheel_to_model().column(0);
    let info = FrameInfo {
        reduced_model: f.file.clone(),
        reduction: f.reduced.method.label(),
        supports: f.supports.clone(),
        supported_dofs: frame.dofs(),
        hangs_from: (0..interface.gondola_count())
            .map(|k| interface.hangs_from(k).map(|p| points[p].clone()))
            .collect(),
        points,
        model_axes_angle_deg: x.y.atan2(x.x).to_degrees(),
        hinge_radius_m: radius,
        modal: None,
        notes: vec![format!(
            "frame held by the supports {} of {}",
            f.supports.join(", "),
            f.file
        )],
    };
    Ok(PreparedFrame {
        frame,
        reduced: f.reduced.clone(),
        file: f.file.clone(),
        cutoff_hz: f.cutoff_hz,
        damping_ratio: f.damping_ratio,
        info,
        notes: Vec::new(),
    })
}

/// A model ready to integrate.
struct BuiltModel {
    model: Box<dyn RideModel + Sync>,
    modal: Option<ModalInfo>,
}

fn build_model(
    kind: ModelKind,
    request: &RideRequest,
    params: &RideParameters,
    frame: Option<&PreparedFrame>,
) -> Result<BuiltModel> {
    let geometry = match frame {
        Some(f) => f.frame.interface.hinge_geometry(&f.file),
        None => HingeGeometry::from_params(params),
    };
    let quasi_static =
        |f: &PreparedFrame| FrameDeflection::new(&f.frame, &f.reduced.method.label());
    let model: Box<dyn RideModel + Sync> = match (kind, frame) {
        (ModelKind::Analytical, None) => {
            Box::new(PointMassGondolas::new(params, request.equation)?)
        }
        (ModelKind::Analytical, Some(f)) => Box::new(QuasiStaticFrame::new(
            PointMassGondolas::new(params, request.equation)?,
            quasi_static(f),
            params,
        )),
        (ModelKind::Rigid, None) => {
            Box::new(RigidGondolas::new(params, &request.gondola, &geometry)?)
        }
        (ModelKind::Rigid, Some(f)) => Box::new(QuasiStaticFrame::new(
            RigidGondolas::new(params, &request.gondola, &geometry)?,
            quasi_static(f),
            params,
        )),
        (ModelKind::Flexible, None) => return Err(needs_frame()),
        (ModelKind::Flexible, Some(f)) => {
            let modal = ModalFrame::new(
                &f.reduced,
                &f.frame,
                &ModalOptions {
                    cutoff_hz: f.cutoff_hz,
                    damping_ratio: f.damping_ratio,
                },
                &f.file,
            )?;
            let info = ModalInfo {
                cutoff_hz: f.cutoff_hz,
                kept_frequencies_hz: modal.frequencies_hz(),
                supported_frequencies_hz: modal
                    .all_frequencies_hz()
                    .iter()
                    .take(40)
                    .copied()
                    .collect(),
                damping_ratio: f.damping_ratio,
                static_correction: "mode-acceleration method: the static response of the \
                                    modes above the cutoff to the loads of each instant is \
                                    added to the deflection (exact quasi-static deflection)",
                inertia_coupling: "rigid-body translation and angular acceleration of the frame \
                                   exact through M_r; centripetal load by the full model's \
                                   consistent loads; Coriolis, centrifugal softening and Euler \
                                   terms of the elastic motion from the nodal translational \
                                   mass (rotary inertia of the members left out) on the modes \
                                   kept; the static correction's share of them left out",
            };
            let description = format!("{} ({})", f.file, f.reduced.method.label());
            let model = FlexibleRide::new(params, &request.gondola, modal, description)?;
            return Ok(BuiltModel {
                model: Box::new(model),
                modal: Some(info),
            });
        }
    };
    Ok(BuiltModel { model, modal: None })
}

/// The integrator for `model`: the adaptive one, or RK4 with its step checked against the
/// fastest motion of the model.
fn integrator_for(
    model: &dyn RideModel,
    request: &RideRequest,
) -> Result<(Box<dyn Integrator>, SolverInfo)> {
    let (_, peak_spin) = request.sequence.spin().max_rate();
    let fastest = model.fastest_rate_rad_s(peak_spin.abs().max(request.params.omega_rad_s));
    let base = SolverInfo {
        method: String::new(),
        rtol: None,
        atol: None,
        fixed_step_s: None,
        segments: 0,
        stats: IntegrationStats::default(),
        fastest_rate_rad_s: fastest,
        solve_time_s: 0.0,
    };
    let adaptive = |method: AdaptiveMethod, tolerance: f64| -> Result<_> {
        let pair: Box<dyn Integrator> = match method {
            AdaptiveMethod::DormandPrince54 => Box::new(Dopri5::new(tolerance, tolerance)?),
            AdaptiveMethod::Dop853 => Box::new(Dop853::new(tolerance, tolerance)?),
        };
        let info = SolverInfo {
            method: pair.name(),
            rtol: Some(tolerance),
            atol: Some(tolerance),
            ..base.clone()
        };
        Ok((pair, info))
    };
    Ok(match request.integrator {
        IntegratorChoice::Adaptive { tolerance } => {
            adaptive(AdaptiveMethod::for_model(model.kind()), tolerance)?
        }
        IntegratorChoice::AdaptiveWith { method, tolerance } => adaptive(method, tolerance)?,
        IntegratorChoice::FixedStep { step_s } => {
            if step_s * fastest > MAX_STEP_PHASE {
                return Err(Error::parameter(
                    "integrator.step_s",
                    format!(
                        "a step of {step_s} s is too coarse for the {}: its fastest motion is \
                         {fastest:.3} rad/s ({:.3} Hz), and RK4 needs h omega <= \
                         {MAX_STEP_PHASE}, i.e. a step of at most {:.4} s",
                        model.kind().name(),
                        fastest / std::f64::consts::TAU,
                        MAX_STEP_PHASE / fastest
                    ),
                ));
            }
            let rk4 = Rk4::new(step_s)?;
            let info = SolverInfo {
                method: rk4.name(),
                fixed_step_s: Some(step_s),
                ..base
            };
            (Box::new(rk4), info)
        }
    })
}

fn run_model(
    model: &(dyn RideModel + Sync),
    request: &RideRequest,
    times: &[f64],
    points: &[InterfacePoint],
) -> Result<ModelRun> {
    let (integrator, solver) = integrator_for(model, request)?;
    let start = Instant::now();
    let sequence = &request.sequence;
    let solution: RideSolution = simulate(model, sequence, integrator.as_ref())?;
    let solve_time_s = start.elapsed().as_secs_f64();
    // Sampling is independent per time: use the machine's second core.
    let samples = solution.sample_parallel(model, sequence, times, 2);
    let ride_extremes = window_extremes(
        model,
        sequence,
        &solution,
        &samples,
        0.0,
        sequence.duration_s(),
    );
    let upright = sequence.upright_interval();
    let upright_extremes =
        upright.map(|(a, b)| window_extremes(model, sequence, &solution, &samples, a, b));
    let frame_metrics = samples
        .frame
        .as_ref()
        .and_then(|series| frame_metrics(series, &samples.drive, points, REPORTED_POINT, upright));
    Ok(ModelRun {
        kind: model.kind(),
        name: model.name(),
        solver: SolverInfo {
            segments: solution.segments,
            stats: solution.stats,
            solve_time_s,
            ..solver
        },
        samples,
        ride_extremes,
        upright_extremes,
        frame_metrics,
    })
}
