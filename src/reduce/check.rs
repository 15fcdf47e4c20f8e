//! Reduction error against the full model.
//!
//! - **Frequencies**: the natural frequencies of the reduced model against those of the full
//!   model, index by index, for the free frame (six rigid-body modes, then the elastic ones),
//!   the hub-fixed frame (chosen boundary nodes, by default the remote points, fixed in both
//!   models) and, when the model's own supports are elastic (an updated main beam), the frame
//!   as supported in the model. Index pairing is the right comparison for a Ritz reduction:
//!   by the Poincare separation theorem every reduced eigenvalue bounds the full one of the
//!   same index from above (Craig & Kurdila, 2nd ed., sec. 17.5), and adding
//!   fixed-interface modes can only lower the bounds.
//! - **Static gravity deflection** of the hub-fixed frame at the boundary nodes, with the
//!   consistently reduced load `T^T f` (frame self-weight, and self-weight plus the weight
//!   of the excluded point masses, the gondolas). Static condensation is exact for statics,
//!   and the Craig-Bampton modal coordinates decouple from the boundary in `K_r`, so both
//!   agree with the full model to solver precision.
//!
//! The full model's load is the free frame's gravity load restricted to the hub-fixed
//! equations, exactly the load the reduced model sees. (`System::gravity_load` on a
//! supported system omits the mass coupling `M_fs r_s` to the fixed DOFs, a slightly
//! smaller load near the supports; using it here would mix two load definitions.)

use faer::linalg::solvers::Solve;
use faer::{Mat, Side};
use serde::Serialize;

use crate::eigen::{ModeSet, dense_eigen_matrices, shift_invert_lanczos};
use crate::error::{Error, Result};
use crate::fe::{AssemblyOptions, Component, NodeId, System};

use super::frame::Frame;
use super::reduced_model::ReducedModel;
use super::supports::{Stiffness, Support, SupportedModel};
use super::{Method, Reduction};

/// Frequencies below this count as rigid-body modes, Hz (elastic modes of the structures this
/// tool handles are far above it; rounding noise of a rigid-body mode is far below).
pub const RIGID_BODY_HZ: f64 = 0.01;

/// Options of the reduction checks ([`frequency_study`], [`reference()`]).
#[derive(Debug, Clone, PartialEq)]
pub struct CheckOptions {
    /// Elastic modes compared in every case.
    pub compare_modes: usize,
    /// Fixed-interface mode counts of the convergence study (0 = Guyan).
    pub study_modes: Vec<usize>,
    /// Boundary nodes held in the hub-fixed case.
    pub fixed_nodes: Vec<NodeId>,
}

/// Frequencies of one reduced model in one case.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ReducedFrequencies {
    /// Method.
    pub method: Method,
    /// DOFs of the reduced model in this case.
    pub dofs: usize,
    /// Rigid-body modes found (below [`RIGID_BODY_HZ`]).
    pub rigid_body_modes: usize,
    /// Frequencies, Hz: the rigid-body modes, then the first `compare_modes` elastic ones (or
    /// fewer if the reduced model has fewer).
    pub frequencies_hz: Vec<f64>,
    /// Relative error of each elastic frequency against the full model of the same index,
    /// `(f_r - f) / f`.
    pub elastic_relative_errors: Vec<f64>,
    /// The reduced model's own highest natural frequency in this case, Hz (what a
    /// simulator's time integrator must resolve or damp).
    pub highest_frequency_hz: f64,
}

/// One support case of the frequency comparison.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FrequencyCase {
    /// `free`, `hub_fixed` or `as_modelled`.
    pub name: String,
    /// What is held.
    pub description: String,
    /// Full-model DOFs in this case.
    pub full_dofs: usize,
    /// Rigid-body modes of the full model.
    pub full_rigid_body_modes: usize,
    /// Full-model frequencies, Hz (rigid-body modes first).
    pub full_hz: Vec<f64>,
    /// Largest backward error of the full-model modes.
    pub full_max_residual: f64,
    /// One entry per reduced model of the study.
    pub reduced: Vec<ReducedFrequencies>,
}

/// Boundary-node displacement of a static case.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StaticNode {
    /// Node id.
    pub node: NodeId,
    /// Node name.
    pub name: Option<String>,
    /// Full model translations, m.
    pub full_m: [f64; 3],
    /// Reduced model translations, m.
    pub reduced_m: [f64; 3],
}

/// One static load case.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StaticCase {
    /// Short name.
    pub name: String,
    /// What is loaded and held.
    pub description: String,
    /// Method of the reduced model.
    pub method: Method,
    /// Translations at every boundary node that is not held.
    pub nodes: Vec<StaticNode>,
    /// Largest translation of the full model at those nodes, m.
    pub max_displacement_m: f64,
    /// Mean vertical (along gravity) displacement at those nodes, m (positive along gravity).
    pub mean_deflection_along_gravity_m: f64,
    /// Largest difference full - reduced over the nodes and components, m.
    pub max_difference_m: f64,
    /// `max_difference_m / max_displacement_m`.
    pub relative_difference: f64,
}

/// Natural frequencies of a pencil, computed densely.
fn dense_frequencies(k: &Mat<f64>, m: &Mat<f64>) -> Result<Vec<f64>> {
    Ok(dense_eigen_matrices(k.as_ref(), m.as_ref())?.frequencies_hz())
}

fn split_rigid(f: &[f64]) -> usize {
    f.iter().take_while(|x| x.abs() < RIGID_BODY_HZ).count()
}

fn full_modes(system: &System, count: usize) -> Result<ModeSet> {
    let k = system.stiffness();
    let m = system.mass();
    let count = count.min(system.equation_count());
    shift_invert_lanczos(
        k.as_ref(),
        m.as_ref(),
        &super::lanczos_options(count, None)?,
    )
}

fn reduced_entry(
    method: Method,
    k: &Mat<f64>,
    m: &Mat<f64>,
    compare: usize,
    full_elastic: &[f64],
) -> Result<ReducedFrequencies> {
    let f = dense_frequencies(k, m)?;
    let rigid = split_rigid(&f);
    let take = (rigid + compare).min(f.len());
    let frequencies_hz = f[..take].to_vec();
    let elastic_relative_errors = frequencies_hz[rigid..]
        .iter()
        .zip(full_elastic)
        .map(|(r, full)| (r - full) / full)
        .collect();
    Ok(ReducedFrequencies {
        method,
        dofs: k.nrows(),
        rigid_body_modes: rigid,
        frequencies_hz,
        elastic_relative_errors,
        highest_frequency_hz: f.last().copied().unwrap_or(0.0),
    })
}

/// Frequency comparison of `reduction` (with at least `max(study_modes)` fixed-interface
/// modes) and its truncations against the full model, for the free, hub-fixed and (if the
/// model's supports are elastic) as-modelled frame.
pub fn frequency_study(
    frame: &Frame,
    reduction: &Reduction,
    options: &CheckOptions,
) -> Result<Vec<FrequencyCase>> {
    if options.compare_modes == 0 {
        return Err(Error::parameter("compare_modes", "must be at least 1"));
    }
    let mut counts = options.study_modes.clone();
    counts.sort_unstable();
    counts.dedup();
    if let Some(&max) = counts.last()
        && max > reduction.modal_dofs()
    {
        return Err(Error::parameter(
            "study_modes",
            format!(
                "asks for {max} fixed-interface modes, the reduction has {}",
                reduction.modal_dofs()
            ),
        ));
    }
    let reductions: Vec<Reduction> = counts
        .iter()
        .map(|&m| reduction.truncated(m))
        .collect::<Result<_>>()?;
    frequency_comparison(frame, &reductions, options)
}

/// Frequency comparison of several reductions of `frame` (any methods; `study_modes` of the
/// options is not used) against the full model, for the free, hub-fixed and (if the model's
/// supports are elastic) as-modelled frame.
pub fn frequency_comparison(
    frame: &Frame,
    reductions: &[Reduction],
    options: &CheckOptions,
) -> Result<Vec<FrequencyCase>> {
    compare(frame, &reference(frame, options)?, reductions)
}

/// Which structure a reference case is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum CaseKind {
    Free,
    HubFixed,
    AsModelled,
}

/// The full model's modes of one support case.
#[derive(Debug, Clone)]
pub struct ReferenceCase {
    kind: CaseKind,
    /// `free`, `hub_fixed` or `as_modelled`.
    pub name: String,
    /// What is held.
    pub description: String,
    /// Full-model DOFs.
    pub full_dofs: usize,
    /// The full model's lowest modes (rigid-body modes first).
    pub modes: ModeSet,
}

/// The full-model modes every reduction is compared with (computed once, see [`reference()`]).
#[derive(Debug, Clone)]
pub struct Reference {
    /// The cases.
    pub cases: Vec<ReferenceCase>,
    compare_modes: usize,
    fixed_nodes: Vec<NodeId>,
}

impl Reference {
    /// The highest elastic frequency compared over all cases, Hz.
    pub fn highest_compared_hz(&self) -> f64 {
        self.cases
            .iter()
            .flat_map(|c| c.modes.frequencies_hz())
            .fold(0.0_f64, f64::max)
    }
}

/// The full model's modes of the free, hub-fixed (if `fixed_nodes`) and, if the model's
/// supports are elastic, as-modelled frame.
pub fn reference(frame: &Frame, options: &CheckOptions) -> Result<Reference> {
    if options.compare_modes == 0 {
        return Err(Error::parameter("compare_modes", "must be at least 1"));
    }
    let mut cases = Vec::new();
    cases.push(ReferenceCase {
        kind: CaseKind::Free,
        name: "free".into(),
        description: if frame.excluded_groups.is_empty() {
            "free-floating structure".to_string()
        } else {
            format!(
                "free-floating structure, groups left out: {}",
                frame.excluded_groups.join(", ")
            )
        },
        full_dofs: frame.system.equation_count(),
        modes: full_modes(&frame.system, 6 + options.compare_modes)?,
    });
    if !options.fixed_nodes.is_empty() {
        let fixed_model = frame.fixed_model(&options.fixed_nodes);
        let system = System::build(
            &fixed_model,
            &AssemblyOptions::excluding(&frame.excluded_groups),
        )?;
        cases.push(ReferenceCase {
            kind: CaseKind::HubFixed,
            name: "hub_fixed".into(),
            description: format!("nodes {} fixed", node_names(frame, &options.fixed_nodes)),
            full_dofs: system.equation_count(),
            modes: full_modes(&system, options.compare_modes)?,
        });
    }
    if supports_are_elastic(&frame.supports) {
        let support_groups = support_groups(frame);
        let mass_groups: Vec<String> = frame
            .excluded_groups
            .iter()
            .filter(|g| !support_groups.contains(g))
            .cloned()
            .collect();
        let system = System::build(&frame.model, &AssemblyOptions::excluding(&mass_groups))?;
        let full = full_modes(&system, 6 + options.compare_modes)?;
        let rigid = split_rigid(&full.frequencies_hz());
        cases.push(ReferenceCase {
            kind: CaseKind::AsModelled,
            name: "as_modelled".into(),
            description: format!(
                "frame on the model's own supports (groups {}) attached to the reduced model",
                support_groups.join(", ")
            ),
            full_dofs: system.equation_count(),
            modes: trim(full, rigid + options.compare_modes),
        });
    }
    Ok(Reference {
        cases,
        compare_modes: options.compare_modes,
        fixed_nodes: options.fixed_nodes.clone(),
    })
}

/// Compares `reductions` of `frame` with the full model's modes `reference`.
pub fn compare(
    frame: &Frame,
    reference: &Reference,
    reductions: &[Reduction],
) -> Result<Vec<FrequencyCase>> {
    let reduced: Vec<ReducedModel> = reductions
        .iter()
        .map(|r| ReducedModel::new(frame, r, None, None))
        .collect::<Result<_>>()?;
    let fixed = &reference.fixed_nodes;
    reference
        .cases
        .iter()
        .map(|c| {
            case(
                &c.name,
                c.description.clone(),
                c.full_dofs,
                &c.modes,
                reference.compare_modes,
                &reduced,
                |r| match c.kind {
                    CaseKind::Free => Ok((r.stiffness.clone(), r.mass.clone())),
                    CaseKind::HubFixed => {
                        let s = r.with_fixed_nodes(fixed)?;
                        Ok((s.stiffness, s.mass))
                    }
                    CaseKind::AsModelled => {
                        let s = r.with_supports(&frame.supports)?;
                        Ok((s.stiffness, s.mass))
                    }
                },
            )
        })
        .collect()
}

/// The errors of one method, summarised over the cases.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MethodSummary {
    /// Method.
    pub method: Method,
    /// Modal DOFs on top of the boundary.
    pub modal_dofs: usize,
    /// Per case (`free`, `hub_fixed`, ...): the largest |relative error| over the first 10
    /// elastic modes, over the first 20, and the reduced model's highest frequency (Hz).
    pub cases: Vec<CaseSummary>,
}

/// One case of a [`MethodSummary`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CaseSummary {
    /// Case name.
    pub case: String,
    /// Largest |relative error| of the first 10 elastic modes (fewer if fewer compared).
    pub max_error_first_10: f64,
    /// Largest |relative error| of the first 20 elastic modes (fewer if fewer compared).
    pub max_error_first_20: f64,
    /// Highest natural frequency of the reduced model, Hz.
    pub highest_frequency_hz: f64,
}

/// Largest |relative error| over the first `count` elastic modes.
pub fn max_error(r: &ReducedFrequencies, count: usize) -> f64 {
    r.elastic_relative_errors
        .iter()
        .take(count)
        .fold(0.0_f64, |a, e| a.max(e.abs()))
}

/// One [`MethodSummary`] per reduced model of the cases (same order as in each case).
pub fn summarise(cases: &[FrequencyCase]) -> Vec<MethodSummary> {
    let Some(first) = cases.first() else {
        return Vec::new();
    };
    (0..first.reduced.len())
        .map(|i| MethodSummary {
            method: first.reduced[i].method,
            modal_dofs: first.reduced[i].method.modal_dofs(),
            cases: cases
                .iter()
                .map(|c| CaseSummary {
                    case: c.name.clone(),
                    max_error_first_10: max_error(&c.reduced[i], 10),
                    max_error_first_20: max_error(&c.reduced[i], 20),
                    highest_frequency_hz: c.reduced[i].highest_frequency_hz,
                })
                .collect(),
        })
        .collect()
}

fn trim(mut modes: ModeSet, count: usize) -> ModeSet {
    let count = count.min(modes.len());
    modes.eigenvalues.truncate(count);
    modes.residuals.truncate(count);
    modes
}

fn case(
    name: &str,
    description: String,
    full_dofs: usize,
    full: &ModeSet,
    compare: usize,
    reduced: &[ReducedModel],
    matrices: impl Fn(&ReducedModel) -> Result<(Mat<f64>, Mat<f64>)>,
) -> Result<FrequencyCase> {
    let full_hz = full.frequencies_hz();
    let rigid = split_rigid(&full_hz);
    let full_elastic: Vec<f64> = full_hz[rigid..].iter().copied().take(compare).collect();
    let mut out = Vec::new();
    for r in reduced {
        let (k, m) = matrices(r)?;
        out.push(reduced_entry(r.method, &k, &m, compare, &full_elastic)?);
    }
    Ok(FrequencyCase {
        name: name.into(),
        description,
        full_dofs,
        full_rigid_body_modes: rigid,
        full_hz: full_hz[..(rigid + full_elastic.len())].to_vec(),
        full_max_residual: full.max_residual(),
        reduced: out,
    })
}

fn supports_are_elastic(supports: &[Support]) -> bool {
    supports.iter().any(|s| match s {
        Support::Fixed { .. } => false,
        Support::RigidCoupling { springs, .. } => {
            // Elastic if some component is not rigid (a finite spring or no spring at all).
            crate::fe::Component::ALL.iter().any(|c| {
                !springs
                    .iter()
                    .any(|sp| sp.component == *c && sp.stiffness == Stiffness::RIGID)
            })
        }
    })
}

/// Excluded groups that hold supports, springs or remote points.
fn support_groups(frame: &Frame) -> Vec<String> {
    let m = &frame.model;
    frame
        .excluded_groups
        .iter()
        .filter(|g| {
            let is = |x: &Option<String>| x.as_deref() == Some(g.as_str());
            m.springs.iter().any(|s| is(&s.group))
                || m.supports.iter().any(|s| is(&s.group))
                || m.remote_points.iter().any(|r| is(&r.group))
        })
        .cloned()
        .collect()
}

fn node_names(frame: &Frame, ids: &[NodeId]) -> String {
    ids.iter()
        .map(|id| {
            frame
                .boundary
                .node(*id)
                .and_then(|n| n.name.clone())
                .unwrap_or_else(|| id.to_string())
        })
        .collect::<Vec<_>>()
        .join(", ")
}

/// Static gravity deflection of the frame with `fixed_nodes` held, full against reduced
/// (`reduction` of `frame`), for the self-weight and, if the frame has excluded point
/// masses, the self-weight plus their weight.
pub fn static_check(
    frame: &Frame,
    reduction: &Reduction,
    fixed_nodes: &[NodeId],
) -> Result<Vec<StaticCase>> {
    if fixed_nodes.is_empty() {
        return Err(Error::parameter(
            "fixed nodes",
            "the static check needs at least one held node",
        ));
    }
    let fixed_model = frame.fixed_model(fixed_nodes);
    let system = System::build(
        &fixed_model,
        &AssemblyOptions::excluding(&frame.excluded_groups),
    )?;
    let reduced = ReducedModel::new(frame, reduction, None, None)?;
    let supported = reduced.with_fixed_nodes(fixed_nodes)?;
    let mut loads = vec![(
        "gravity",
        "free-frame gravity load M g restricted to the unheld DOFs (includes the inertia \
         coupling to the held nodes)"
            .to_string(),
        frame.gravity_load(false)?,
    )];
    if !frame.excluded_masses.is_empty() {
        loads.push((
            "gravity_with_left_out_masses",
            format!(
                "free-frame gravity load M g restricted to the unheld DOFs plus the weight of \
                 the {} left-out point masses ({:.1} kg, groups {})",
                frame.excluded_masses.len(),
                frame.excluded_mass_kg(),
                mass_groups(frame).join(", ")
            ),
            frame.gravity_load(true)?,
        ));
    }
    let k = system.stiffness();
    let mut solver = crate::eigen::StaticSolver::new(k.as_ref())?;
    let names = node_names(frame, fixed_nodes);
    let held = HeldFrame {
        frame,
        system: &system,
        fixed_nodes,
        method: reduction.method,
    };
    let mut out = Vec::new();
    for (name, what, free_load) in loads {
        let load = restrict(&frame.system, &system, &free_load)?;
        let u_full = system.expand(&solver.solve(&load)?);
        let q = solve_supported(&supported, &reduction.reduce_load(&free_load)?)?;
        let x = supported.to_reduced(&q);
        out.push(compare_static(
            &held,
            name,
            format!("{what}, nodes {names} fixed"),
            &u_full,
            &x,
        ));
    }
    Ok(out)
}

fn mass_groups(frame: &Frame) -> Vec<String> {
    let mut groups: Vec<String> = frame
        .excluded_masses
        .iter()
        .filter_map(|m| m.group.clone())
        .collect();
    groups.sort();
    groups.dedup();
    groups
}

/// Restricts a load on `free`'s equations to `supported`'s (matched by node and component).
fn restrict(free: &System, supported: &System, load: &[f64]) -> Result<Vec<f64>> {
    let mut out = vec![0.0; supported.equation_count()];
    for (eq, v) in out.iter_mut().enumerate() {
        let (node, c) = supported.dofs().dof_of_equation(eq);
        let src = free.dofs().equation(node, c).ok_or_else(|| {
            Error::analysis(format!(
                "internal: DOF {} of node index {node} is an equation of the supported frame \
                 but not of the free one",
                c.name()
            ))
        })?;
        *v = load[src];
    }
    Ok(out)
}

fn solve_supported(s: &SupportedModel, reduced_load: &[f64]) -> Result<Vec<f64>> {
    let f = s.reduce_load(reduced_load);
    let llt = s.stiffness.llt(Side::Lower).map_err(|e| {
        Error::analysis(format!(
            "the supported reduced stiffness is not positive definite ({e:?}): the held nodes \
             do not prevent every rigid-body motion"
        ))
    })?;
    let b = Mat::from_fn(f.len(), 1, |i, _| f[i]);
    let x = llt.solve(&b);
    Ok(x.col_as_slice(0).to_vec())
}

/// The frame of a static check with its held nodes: the full system assembled with them
/// held, and the reduction method compared.
struct HeldFrame<'a> {
    frame: &'a Frame,
    system: &'a System,
    fixed_nodes: &'a [NodeId],
    method: Method,
}

/// The static case `name`: the full solution `u_full` (per node of the held system) against
/// the `reduced` boundary displacements, at the unheld boundary nodes.
fn compare_static(
    held: &HeldFrame<'_>,
    name: &str,
    description: String,
    u_full: &[[f64; 6]],
    reduced: &[f64],
) -> StaticCase {
    let &HeldFrame {
        frame,
        system,
        fixed_nodes,
        method,
    } = held;
    let g = frame.model.gravity_m_s2;
    let gn = (g[0] * g[0] + g[1] * g[1] + g[2] * g[2])
        .sqrt()
        .max(f64::MIN_POSITIVE);
    let mut nodes = Vec::new();
    for node in frame
        .boundary
        .nodes
        .iter()
        .filter(|n| !fixed_nodes.contains(&n.id))
    {
        let Some(index) = system.node_index(node.id) else {
            continue;
        };
        let full = u_full[index];
        let mut red = [0.0; 3];
        for (c, r) in red.iter_mut().enumerate() {
            if let Some(p) = frame.boundary.position(node.id, Component::ALL[c]) {
                *r = reduced[p];
            }
        }
        nodes.push(StaticNode {
            node: node.id,
            name: node.name.clone(),
            full_m: [full[0], full[1], full[2]],
            reduced_m: red,
        });
    }
    let max_displacement_m = nodes
        .iter()
        .flat_map(|n| n.full_m)
        .fold(0.0_f64, |a, v| a.max(v.abs()));
    let max_difference_m = nodes
        .iter()
        .flat_map(|n| (0..3).map(move |c| (n.full_m[c] - n.reduced_m[c]).abs()))
        .fold(0.0_f64, f64::max);
    let mean_deflection_along_gravity_m = if nodes.is_empty() {
        0.0
    } else {
        nodes
            .iter()
            .map(|n| (0..3).map(|c| n.full_m[c] * g[c] / gn).sum::<f64>())
            .sum::<f64>()
            / nodes.len() as f64
    };
    StaticCase {
        name: name.into(),
        description,
        method,
        nodes,
        max_displacement_m,
        mean_deflection_along_gravity_m,
        max_difference_m,
        relative_difference: if max_displacement_m > 0.0 {
            max_difference_m / max_displacement_m
        } else {
            0.0
        },
    }
}
