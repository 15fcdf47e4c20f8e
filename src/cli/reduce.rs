//! `enterprise-modal reduce`: Guyan / Craig-Bampton reduction of a model onto its boundary
//! nodes, the reduction-error report and the export for the ride simulator.

use std::collections::BTreeMap;
use std::path::PathBuf;
use std::time::Instant;

use enterprise_modal::fe::model_file::read_model;
use enterprise_modal::fe::{Model, NodeId};
use enterprise_modal::reduce::boundary::resolve_names;
use enterprise_modal::reduce::check::{CheckOptions, frequency_study, static_check};
use enterprise_modal::reduce::{Frame, FrameOptions, Method, ReducedModel};
use enterprise_modal::report::reduce::{
    REPORT_FORMAT, ReductionReport, frequency_table, max_error, write_reduced_model,
    write_reduction_report,
};
use enterprise_modal::{Error, Result};

use super::Context;

/// Reduction method.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum MethodArg {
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
    #[arg(long, value_enum, default_value = "craig-bampton")]
    pub method: MethodArg,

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

    /// Boundary nodes held fixed in the hub-fixed check [default: remote_points].
    #[arg(long, value_delimiter = ',')]
    pub fixed: Vec<String>,

    /// Elastic modes compared with the full model in each case.
    #[arg(long, default_value_t = 20)]
    pub compare_modes: usize,

    /// Fixed-interface mode counts of the convergence study, comma separated (0 = Guyan).
    #[arg(long, value_delimiter = ',', default_value = "0,5,10,20,40")]
    pub study_modes: Vec<usize>,

    /// Skip the comparison with the full model (export only).
    #[arg(long)]
    pub no_check: bool,

    /// Output directory of the reduced model (matrices and reduced.json).
    #[arg(long)]
    pub out: PathBuf,

    /// Directory of the reduction-error report [default: the --out directory].
    #[arg(long)]
    pub report_dir: Option<PathBuf>,
}

fn method(args: &Args) -> Result<Method> {
    match (args.method, args.modes) {
        (MethodArg::Guyan, Some(m)) if m > 0 => Err(Error::parameter(
            "--modes",
            format!("applies to --method craig-bampton only (got {m} with guyan)"),
        )),
        (MethodArg::Guyan, _)
            if args.mode_selection != SelectionArg::Lowest || args.candidates.is_some() =>
        {
            Err(Error::parameter(
                "--mode-selection",
                "--mode-selection coupling and --candidates apply to --method craig-bampton only",
            ))
        }
        (MethodArg::Guyan, _) => Ok(Method::Guyan),
        (MethodArg::CraigBampton, m) => {
            let modes = m.unwrap_or(20);
            match args.mode_selection {
                SelectionArg::Lowest => {
                    if let Some(c) = args.candidates {
                        return Err(Error::parameter(
                            "--candidates",
                            format!("applies to --mode-selection coupling only (got {c})"),
                        ));
                    }
                    Ok(Method::CraigBampton { modes }.with_modes(modes))
                }
                SelectionArg::Coupling => {
                    let candidates = args.candidates.unwrap_or(10 * modes);
                    if candidates < modes {
                        return Err(Error::parameter(
                            "--candidates",
                            format!("must be at least --modes {modes}, got {candidates}"),
                        ));
                    }
                    Ok(Method::CraigBamptonCoupled { modes, candidates }.with_modes(modes))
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
    let mut timings = BTreeMap::new();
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
    timings.insert("read_and_assemble".to_string(), t0.elapsed().as_secs_f64());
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

    // One reduction with as many modes as the study needs; the others are truncations.
    let study_max = if args.no_check {
        0
    } else {
        args.study_modes.iter().copied().max().unwrap_or(0)
    };
    let modes_needed = study_max.max(method.modal_dofs());
    let pool_method = match method {
        Method::CraigBamptonCoupled { candidates, .. } => {
            if modes_needed > candidates {
                return Err(Error::parameter(
                    "--study-modes",
                    format!(
                        "asks for {modes_needed} modes, more than the --candidates {candidates}"
                    ),
                ));
            }
            Method::CraigBamptonCoupled {
                modes: modes_needed,
                candidates,
            }
        }
        _ => Method::CraigBampton {
            modes: modes_needed,
        }
        .with_modes(modes_needed),
    };
    let t = Instant::now();
    let full_reduction = frame.reduce(pool_method)?;
    timings.insert(
        format!("reduce_{}_modes", modes_needed),
        t.elapsed().as_secs_f64(),
    );
    let reduction = full_reduction.truncated(method.modal_dofs())?;
    let t = Instant::now();
    let reduced = ReducedModel::new(
        &frame,
        &reduction,
        args.damping_ratio,
        Some(args.model.display().to_string()),
    )?;
    let written = write_reduced_model(&args.out, &reduced)?;
    timings.insert("export".to_string(), t.elapsed().as_secs_f64());
    let rb = reduced.rigid_body_properties();
    ctx.say(format!(
        "{}: {} DOF ({} boundary + {} modal); mass {:.1} kg, centre of mass ({:.3}, {:.3}, {:.3}) m",
        method.label(),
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
    for p in &written {
        ctx.say(format!("wrote {}", p.display()));
    }
    if args.no_check {
        return Ok(());
    }

    let fixed = fixed_nodes(args, &model)?;
    let mut study = args.study_modes.clone();
    if !study.contains(&method.modal_dofs()) {
        study.push(method.modal_dofs());
    }
    study.sort_unstable();
    study.dedup();
    let t = Instant::now();
    let cases = frequency_study(
        &frame,
        &full_reduction,
        &CheckOptions {
            compare_modes: args.compare_modes,
            study_modes: study,
            fixed_nodes: fixed.clone(),
        },
    )?;
    timings.insert("frequency_check".to_string(), t.elapsed().as_secs_f64());
    let t = Instant::now();
    let statics = if fixed.is_empty() {
        Vec::new()
    } else {
        static_check(&frame, &reduction, &fixed)?
    };
    timings.insert("static_check".to_string(), t.elapsed().as_secs_f64());
    timings.insert("total".to_string(), t0.elapsed().as_secs_f64());
    for case in &cases {
        ctx.say("");
        ctx.say(frequency_table(case).trim_end());
        let summary: Vec<String> = case
            .reduced
            .iter()
            .map(|r| {
                format!(
                    "{}: {:.2}%",
                    r.method.label(),
                    100.0 * max_error(r, 10.min(args.compare_modes))
                )
            })
            .collect();
        ctx.say(format!(
            "largest error over the first {} elastic modes: {}",
            10.min(args.compare_modes),
            summary.join(", ")
        ));
    }
    for s in &statics {
        ctx.say(format!(
            "static ({}): mean deflection along gravity {:.3} mm, max |u| {:.3} mm, \
             full - reduced max {:.2e} m (relative {:.1e})",
            s.description,
            1e3 * s.mean_deflection_along_gravity_m,
            1e3 * s.max_displacement_m,
            s.max_difference_m,
            s.relative_difference
        ));
    }
    let report = ReductionReport {
        format: REPORT_FORMAT.into(),
        model_file: args.model.display().to_string(),
        exported_method: method,
        boundary_dof_count: frame.boundary.dof_count(),
        boundary_node_count: frame.boundary.nodes.len(),
        full_equations: frame.system.equation_count(),
        excluded_groups: frame.excluded_groups.clone(),
        frequency_cases: cases,
        static_cases: statics,
        timings_s: timings,
        notes: reduced.notes.clone(),
    };
    let dir = args.report_dir.clone().unwrap_or_else(|| args.out.clone());
    for p in write_reduction_report(&dir, &report)? {
        ctx.say(format!("wrote {}", p.display()));
    }
    Ok(())
}
