//! `enterprise-modal reduce`: load-dependent Ritz / Guyan / Craig-Bampton reduction of a model
//! onto its boundary nodes, the reduction-error report and the export for the ride simulator.

use std::path::PathBuf;
use std::time::Instant;

use enterprise_modal::fe::model_file::read_model;
use enterprise_modal::fe::{Model, NodeId};
use enterprise_modal::reduce::boundary::resolve_names;
use enterprise_modal::reduce::request::{
    MethodRequest, ReduceRequest, StudyOutcome, StudyRequest, reduce_frame,
};
use enterprise_modal::reduce::{Frame, FrameOptions, Method, ReducedModel, RitzOptions};
use enterprise_modal::report::reduce::{
    ReductionReport, frequency_table, summary_table, write_reduced_model, write_reduction_report,
};
use enterprise_modal::{Error, Result};

use super::Context;

/// Reduction method.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum MethodArg {
    /// Load-dependent Ritz vectors: static responses of the interior to the inertia of the
    /// lowest Guyan modes (free and hub-fixed), block Krylov (see models/REDUCED.md).
    Ritz,
    /// Static condensation only (no internal modes; the paper's choice).
    Guyan,
    /// Craig-Bampton: static condensation plus fixed-interface modes.
    CraigBampton,
}

/// Fixed-interface mode selection.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum SelectionArg {
    /// The lowest-frequency modes (classical Craig-Bampton).
    Lowest,
    /// The modes with the largest effective interface mass among the candidates.
    Coupling,
}

/// Arguments of `reduce`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Model file (`enterprise-modal/model/v1` TOML).
    pub model: PathBuf,

    /// Reduction method.
    #[arg(long, value_enum, default_value = "ritz")]
    pub method: MethodArg,

    /// Ritz: elastic Guyan modes per case (free and hub-fixed frame) whose inertia loads start
    /// the vectors; also the modes the error estimate watches.
    #[arg(long, default_value_t = enterprise_modal::reduce::ritz::DEFAULT_GUYAN_MODES)]
    pub guyan_modes: usize,

    /// Ritz: number of Krylov blocks [default: as many as the error estimate needs to reach
    /// --target-error, at most 4].
    #[arg(long)]
    pub krylov_blocks: Option<usize>,

    /// Ritz: keep exactly N Ritz vectors (blocks are added until there are N).
    #[arg(long)]
    pub vectors: Option<usize>,

    /// Ritz: target of the estimated relative frequency error of the watched modes (a
    /// fraction: 1e-3 = 0.1 %).
    #[arg(long, default_value_t = enterprise_modal::reduce::ritz::DEFAULT_TARGET_ERROR)]
    pub target_error: f64,

    /// Ritz: also keep every fixed-interface mode in this band, LO:HI in Hz (local member
    /// modes the Ritz vectors do not reach, for example 0:19.6 on the shipped wheel).
    #[arg(long, value_name = "LO:HI")]
    pub interior_band: Option<String>,

    /// Fixed-interface modes kept (Craig-Bampton only) [default: 20].
    #[arg(long)]
    pub modes: Option<usize>,

    /// Which fixed-interface modes to keep: the lowest, or those with the largest effective
    /// interface mass among the lowest --candidates (better when the lowest interior modes are
    /// local member modes).
    #[arg(long, value_enum, default_value = "lowest")]
    pub mode_selection: SelectionArg,

    /// Candidate pool of --mode-selection coupling: the lowest N fixed-interface modes
    /// [default: 10 x modes].
    #[arg(long)]
    pub candidates: Option<usize>,

    /// Boundary nodes: node-set names, node names, remote-point names or node ids, comma
    /// separated [default: interface,remote_points].
    #[arg(long, value_delimiter = ',')]
    pub boundary: Vec<String>,

    /// Model groups left out of the reduction (supports and masses the simulator models
    /// itself), comma separated [default: bearing,gondolas,arm_rest, those the model has]. Give
    /// `--exclude-groups bearing` to keep the gondola masses lumped in the frame.
    #[arg(long, value_delimiter = ',')]
    pub exclude_groups: Option<Vec<String>>,

    /// Modal damping ratio (fraction of critical, in [0, 1)) of every elastic mode of the
    /// reduced model; writes damping.mtx.
    #[arg(long)]
    pub damping_ratio: Option<f64>,

    /// Boundary nodes held fixed in the hub-fixed case (check, and the supported frame whose
    /// Guyan modes start the Ritz vectors) [default: remote_points].
    #[arg(long, value_delimiter = ',')]
    pub fixed: Vec<String>,

    /// Elastic modes compared with the full model in each case.
    #[arg(long, default_value_t = 20)]
    pub compare_modes: usize,

    /// Craig-Bampton (lowest modes) counts of the error study, comma separated (0 = Guyan);
    /// the study also has the default Ritz basis and an accurate Ritz variant.
    #[arg(long, value_delimiter = ',', default_value = "0,5,10,20,40")]
    pub study_modes: Vec<usize>,

    /// Fixed-interface band LO:HI (Hz) of the study's accurate Ritz variant [default: 0 Hz to
    /// 1 % above the highest full-model frequency compared].
    #[arg(long, value_name = "LO:HI")]
    pub study_band: Option<String>,

    /// Skip the comparison with the full model (export only).
    #[arg(long)]
    pub no_check: bool,

    /// Output directory of the reduced model (matrices, reduced.json, reduced.dmig).
    #[arg(long, default_value = "reports/reduced")]
    pub out: PathBuf,

    /// Directory of the reduction-error report [default: the --out directory].
    #[arg(long)]
    pub report_dir: Option<PathBuf>,
}

fn band(flag: &str, text: &str) -> Result<(f64, f64)> {
    let bad = || {
        Error::parameter(
            flag,
            format!("expected LO:HI in Hz with 0 <= LO < HI, got `{text}`"),
        )
    };
    let (lo, hi) = text.split_once(':').ok_or_else(bad)?;
    let lo: f64 = lo.trim().parse().map_err(|_| bad())?;
    let hi: f64 = hi.trim().parse().map_err(|_| bad())?;
    if !(lo.is_finite() && hi.is_finite() && lo >= 0.0 && hi > lo) {
        return Err(bad());
    }
    Ok((lo, hi))
}

fn ritz_options(args: &Args) -> Result<RitzOptions> {
    Ok(RitzOptions {
        guyan_modes: args.guyan_modes,
        held: Vec::new(),
        blocks: args.krylov_blocks,
        vectors: args.vectors,
        target_error: args.target_error,
        band_hz: args
            .interior_band
            .as_deref()
            .map(|b| band("--interior-band", b))
            .transpose()?,
    })
}

fn method(args: &Args) -> Result<MethodRequest> {
    let ritz_flags = args.krylov_blocks.is_some()
        || args.vectors.is_some()
        || args.interior_band.is_some()
        || args.guyan_modes != enterprise_modal::reduce::ritz::DEFAULT_GUYAN_MODES
        || args.target_error != enterprise_modal::reduce::ritz::DEFAULT_TARGET_ERROR;
    if args.method != MethodArg::Ritz && ritz_flags {
        return Err(Error::parameter(
            "--method",
            "--guyan-modes, --krylov-blocks, --vectors, --target-error and --interior-band \
             apply to --method ritz only",
        ));
    }
    if args.method != MethodArg::CraigBampton
        && (args.modes.is_some()
            || args.mode_selection != SelectionArg::Lowest
            || args.candidates.is_some())
    {
        return Err(Error::parameter(
            "--modes",
            "--modes, --mode-selection and --candidates apply to --method craig-bampton only",
        ));
    }
    match args.method {
        MethodArg::Ritz => Ok(MethodRequest::Ritz(ritz_options(args)?)),
        MethodArg::Guyan => Ok(MethodRequest::Classical(Method::Guyan)),
        MethodArg::CraigBampton => {
            let modes = args.modes.unwrap_or(20);
            match args.mode_selection {
                SelectionArg::Lowest => {
                    if let Some(c) = args.candidates {
                        return Err(Error::parameter(
                            "--candidates",
                            format!("applies to --mode-selection coupling only (got {c})"),
                        ));
                    }
                    Ok(MethodRequest::Classical(
                        Method::CraigBampton { modes }.with_modes(modes),
                    ))
                }
                SelectionArg::Coupling => {
                    let candidates = args.candidates.unwrap_or(10 * modes);
                    if candidates < modes {
                        return Err(Error::parameter(
                            "--candidates",
                            format!("must be at least --modes {modes}, got {candidates}"),
                        ));
                    }
                    Ok(MethodRequest::Classical(
                        Method::CraigBamptonCoupled { modes, candidates }.with_modes(modes),
                    ))
                }
            }
        }
    }
}

fn fixed_nodes(args: &Args, model: &Model) -> Result<Vec<NodeId>> {
    if !args.fixed.is_empty() {
        return resolve_names(model, &args.fixed)
            .map_err(|e| Error::parameter("--fixed", e.to_string()));
    }
    Ok(model
        .node_set("remote_points")
        .map(|s| s.nodes.clone())
        .unwrap_or_default())
}

/// Runs `reduce`.
pub fn run(args: &Args, ctx: Context) -> Result<()> {
    let method = method(args)?;
    if let Some(z) = args.damping_ratio
        && !(z.is_finite() && (0.0..1.0).contains(&z))
    {
        return Err(Error::parameter(
            "--damping-ratio",
            format!("must be in [0, 1) (fraction of critical), got {z}"),
        ));
    }
    let t0 = Instant::now();
    let (model, source) = read_model(&args.model)?;
    let frame = Frame::prepare(
        &model,
        &FrameOptions {
            boundary: args.boundary.clone(),
            exclude_groups: args.exclude_groups.clone(),
        },
    )
    .map_err(|e| source.locate(e))?;
    let read_s = t0.elapsed().as_secs_f64();
    ctx.say(format!(
        "{}: {} equations (free, groups left out: {}), boundary {} nodes / {} DOF",
        args.model.display(),
        frame.system.equation_count(),
        if frame.excluded_groups.is_empty() {
            "none".to_string()
        } else {
            frame.excluded_groups.join(", ")
        },
        frame.boundary.nodes.len(),
        frame.boundary.dof_count()
    ));
    let request = request(args, &model, method)?;
    let mut progress = |line: &str| ctx.say(line);
    let outcome = reduce_frame(&frame, &request, &mut progress)?;
    let t = Instant::now();
    let written = write_reduced_model(&args.out, &outcome.reduced)?;
    let export_s = t.elapsed().as_secs_f64();
    print_reduced(&ctx, &outcome.reduced, &written);
    let Some(study) = &outcome.study else {
        return Ok(());
    };
    print_study(&ctx, study);
    let mut timings = outcome.timings_s.clone();
    timings.insert("read_and_assemble".to_string(), read_s);
    timings.insert("export".to_string(), export_s);
    timings.insert("total".to_string(), t0.elapsed().as_secs_f64());
    let model_file = args.model.display().to_string();
    let report = ReductionReport::new(&model_file, &frame, &outcome, study, timings);
    let dir = args.report_dir.clone().unwrap_or_else(|| args.out.clone());
    for p in write_reduction_report(&dir, &report)? {
        ctx.say(format!("wrote {}", p.display()));
    }
    Ok(())
}

/// The reduction of `model` the flags ask for, with the reduction `method`.
fn request(args: &Args, model: &Model, method: MethodRequest) -> Result<ReduceRequest> {
    let request = ReduceRequest {
        method,
        damping_ratio: args.damping_ratio,
        model_file: Some(args.model.display().to_string()),
        held_nodes: fixed_nodes(args, model)?,
        study: (!args.no_check)
            .then(|| -> Result<StudyRequest> {
                Ok(StudyRequest {
                    compare_modes: args.compare_modes,
                    study_modes: args.study_modes.clone(),
                    band_hz: args
                        .study_band
                        .as_deref()
                        .map(|b| band("--study-band", b))
                        .transpose()?,
                })
            })
            .transpose()?,
    };
    if args.compare_modes == 0 {
        return Err(Error::parameter("--compare-modes", "must be at least 1"));
    }
    Ok(request)
}

/// The terminal lines of the exported model: size, mass, damping, notes, files `written`.
fn print_reduced(ctx: &Context, reduced: &ReducedModel, written: &[PathBuf]) {
    let rb = reduced.rigid_body_properties();
    ctx.say(format!(
        "{}: {} DOF ({} boundary + {} modal); mass {:.1} kg, centre of mass ({:.3}, {:.3}, {:.3}) m",
        reduced.method.label(),
        reduced.dim(),
        reduced.boundary_dofs.len(),
        reduced.modal_dofs(),
        rb.mass_kg,
        rb.centre_of_mass_m[0],
        rb.centre_of_mass_m[1],
        rb.centre_of_mass_m[2]
    ));
    if let Some(d) = &reduced.damping {
        ctx.say(format!(
            "modal damping {} on every elastic mode, {} rigid-body mode(s) undamped",
            d.ratio, d.rigid_body_modes
        ));
    }
    for note in &reduced.notes {
        ctx.say(format!("note: {note}"));
    }
    for p in written {
        ctx.say(format!("wrote {}", p.display()));
    }
}

/// The terminal lines of the error study: frequency tables, summary, static checks.
fn print_study(ctx: &Context, study: &StudyOutcome) {
    for case in &study.cases {
        ctx.say("");
        ctx.say(frequency_table(case).trim_end());
    }
    ctx.say("");
    ctx.say(summary_table(&study.summary).trim_end());
    for s in &study.statics {
        ctx.say(format!(
            "static check ({}): mean deflection along gravity {:.3} mm, max |u| {:.3} mm, \
             full - reduced max {:.2e} m (relative {:.1e})",
            s.description,
            1e3 * s.mean_deflection_along_gravity_m,
            1e3 * s.max_displacement_m,
            s.max_difference_m,
            s.relative_difference
        ));
    }
}
