//! Natural modes of a finite-element model, end to end: assemble ([`crate::fe`]), solve
//! ([`crate::eigen`]), post-process ([`crate::fe::modal`]) and write `modes.json`
//! (schema `enterprise-modal/modes/v1`), `modes.csv`, SVG views of the undeformed and
//! deformed frame per mode and of the static gravity deflection, and optionally K and M in
//! MatrixMarket format with a DOF map.
//!
//! The computation is [`crate::eigen::modal_analysis`] (data in, data out, re-exported here);
//! [`write_modes_report`] the writing. The `modes` command only parses its flags and calls
//! them.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use plotters::prelude::*;
use serde::Serialize;

use crate::eigen::modal_analysis::node_indices;
use crate::error::Result;
use crate::fe::modal::{Classification, EFFECTIVE_MASS_DIRECTIONS, RingGeometry};
use crate::fe::model_file::model_to_toml;
use crate::fe::{ElementType, Model, NodeId, System};
use crate::report::matrix_market::{Symmetry, write_sparse};
use crate::report::output::{ensure_dir, write_atomic, write_json};
use crate::report::plot::{LABEL_FONT_PX, TICK_FONT_PX, TITLE_FONT_PX, draw_error, palette};

/// The schema string of `modes.json`.
pub const MODES_SCHEMA: &str = "enterprise-modal/modes/v1";

/// Writes a model file atomically (the text of [`model_to_toml`]).
pub fn write_model(path: &Path, model: &Model) -> Result<()> {
    write_atomic(path, model_to_toml(model).as_bytes())
}

pub use crate::eigen::modal_analysis::{
    ModesAnalysis, ModesRequest, ModesTarget, Timings, classify_modes, modal_analysis,
};

/// The modal analysis under its former name (see [`modal_analysis`]).
pub fn analyse_modes(model: &Model, request: &ModesRequest) -> Result<ModesAnalysis> {
    modal_analysis(model, request)
}

/// Displacement of one node in a report.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct NodeValue {
    /// Node id.
    pub node: NodeId,
    /// Node name, if any.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
    /// Angle about the symmetry axis, deg (ring nodes only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub angle_deg: Option<f64>,
    /// `ux uy uz` (m, or m/kg^0.5 for mass-normalised shapes) and `rx ry rz` (rad, or
    /// rad/kg^0.5).
    pub values: [f64; 6],
}

/// Effective masses of one mode by direction.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct EffectiveMass {
    /// Along x, kg.
    pub x_kg: f64,
    /// Along y, kg.
    pub y_kg: f64,
    /// Along z, kg.
    pub z_kg: f64,
    /// About x through the reference point, kg m^2.
    pub rx_kg_m2: f64,
    /// About y, kg m^2.
    pub ry_kg_m2: f64,
    /// About z, kg m^2.
    pub rz_kg_m2: f64,
}

impl From<[f64; 6]> for EffectiveMass {
    fn from(v: [f64; 6]) -> Self {
        Self {
            x_kg: v[0],
            y_kg: v[1],
            z_kg: v[2],
            rx_kg_m2: v[3],
            ry_kg_m2: v[4],
            rz_kg_m2: v[5],
        }
    }
}

/// One mode in `modes.json`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ModeReport {
    /// 1-based mode number.
    pub mode: usize,
    /// Natural frequency, Hz.
    pub frequency_hz: f64,
    /// Eigenvalue omega^2, rad^2/s^2.
    pub eigenvalue_rad2_s2: f64,
    /// `phi^T M phi` (1 for the mass-normalised shapes), kg.
    pub generalised_mass_kg: f64,
    /// Participation factors `phi^T M r` for unit translations x, y, z and rotations rx, ry, rz.
    pub participation_factors: [f64; 6],
    /// Effective masses.
    pub effective_mass: EffectiveMass,
    /// Classification (nodal diameters, torsion, umbrella).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub classification: Option<Classification>,
    /// Backward error `||K phi - lambda M phi|| / ((||K|| + |lambda| ||M||) ||phi||)`.
    pub residual: f64,
    /// Shape at the ring (interface) nodes.
    pub interface_points: Vec<NodeValue>,
    /// Shape at every named node.
    pub named_nodes: Vec<NodeValue>,
}

/// The Sturm check in `modes.json`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SturmReport {
    /// Lower shift, rad^2/s^2.
    pub lower_shift_rad2_s2: f64,
    /// Upper shift, rad^2/s^2.
    pub upper_shift_rad2_s2: f64,
    /// Eigenvalues between the shifts by the factorisation's inertia.
    pub counted: usize,
    /// Modes returned.
    pub returned: usize,
    /// Further converged eigenvalues of a cut cluster.
    pub known_beyond: usize,
    /// No mode was missed.
    pub passed: bool,
}

/// Model summary in `modes.json`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ModelSummary {
    /// Model name.
    pub name: String,
    /// The model file, if read from one.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub path: Option<String>,
    /// Counts (nodes, nominal DOF, equations, elements, ...).
    pub counts: crate::fe::SystemStats,
    /// Mass of beams and bars, kg.
    pub structural_mass_kg: f64,
    /// Total translational mass seen by the supports' complement (x direction), kg.
    pub free_mass_x_kg: f64,
    /// Groups left out.
    pub excluded_groups: Vec<String>,
    /// Parameter values used (`inf` is written as null).
    pub parameters: Vec<(String, Option<f64>)>,
    /// Reference point of rotational effective masses, m.
    pub reference_point_m: [f64; 3],
}

/// The static gravity case in `modes.json`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StaticReport {
    /// Gravity vector, m/s^2.
    pub gravity_m_s2: [f64; 3],
    /// Displacements of the ring (interface) nodes, m / rad.
    pub interface_points: Vec<NodeValue>,
    /// Displacements of named nodes, m / rad.
    pub named_nodes: Vec<NodeValue>,
    /// Mean displacement of the ring nodes along the gravity direction, m.
    pub interface_mean_along_gravity_m: Option<f64>,
    /// Largest translation anywhere, m, and its node.
    pub max_translation_m: f64,
    /// Node of the largest translation.
    pub max_translation_node: NodeId,
}

/// The whole of `modes.json`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ModesReport {
    /// Always [`MODES_SCHEMA`].
    pub schema: &'static str,
    /// Model summary.
    pub model: ModelSummary,
    /// Solver description.
    pub solver: SolverReport,
    /// How shapes are normalised.
    pub shape_normalisation: &'static str,
    /// Modes.
    pub modes: Vec<ModeReport>,
    /// Sum of effective masses over the returned modes.
    pub effective_mass_sum: EffectiveMass,
    /// Static gravity case, if computed.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub static_gravity: Option<StaticReport>,
}

/// Work counters of the eigen solver.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct SolverWork {
    /// Numeric factorisations (main shift, moved shifts, Sturm check).
    pub factorizations: usize,
    /// Lanczos block steps.
    pub block_steps: usize,
    /// Thick restarts.
    pub restarts: usize,
    /// Solves with the factor, per right-hand-side vector.
    pub solves: usize,
    /// Largest basis size.
    pub basis_size: usize,
    /// Lanczos runs: the first, runs at moved shifts after a stalled cluster, deflated runs
    /// after a failed Sturm count.
    pub lanczos_runs: usize,
}

/// Solver section of `modes.json`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SolverReport {
    /// Method.
    pub method: &'static str,
    /// Shift used, rad^2/s^2.
    pub shift_rad2_s2: Option<f64>,
    /// Largest residual.
    pub max_residual: f64,
    /// Sturm check.
    pub sturm: Option<SturmReport>,
    /// Work counters: numeric factorisations, block steps, thick restarts, solves (per
    /// vector) and the largest basis size.
    pub work: SolverWork,
    /// Solver notes.
    pub notes: Vec<String>,
    /// Assembly warnings.
    pub warnings: Vec<String>,
}

fn finite_or_none(x: f64) -> Option<f64> {
    x.is_finite().then_some(x)
}

impl ModesAnalysis {
    fn ring(&self) -> Option<(Vec<NodeId>, Vec<f64>)> {
        let sym = self.model.cyclic_symmetry.as_ref()?;
        let set = self.model.node_set(&sym.node_set)?;
        let idx = node_indices(&self.system, &set.nodes).ok()?;
        let positions: Vec<[f64; 3]> = idx
            .iter()
            .map(|&i| self.system.coordinates_m()[i])
            .collect();
        let ring = RingGeometry::new(sym, &positions).ok()?;
        Some((
            set.nodes.clone(),
            ring.angles_rad.iter().map(|a| a.to_degrees()).collect(),
        ))
    }

    fn values_at(&self, ids: &[NodeId], angles: Option<&[f64]>, q: &[f64]) -> Vec<NodeValue> {
        let names: std::collections::HashMap<NodeId, &str> = self
            .model
            .nodes
            .iter()
            .filter_map(|n| n.name.as_deref().map(|s| (n.id, s)))
            .collect();
        ids.iter()
            .enumerate()
            .filter_map(|(k, &id)| {
                let i = self.system.node_index(id)?;
                Some(NodeValue {
                    node: id,
                    name: names.get(&id).map(|s| s.to_string()),
                    angle_deg: angles.map(|a| a[k]),
                    values: self.system.dofs().node_values(i, q),
                })
            })
            .collect()
    }

    fn named_ids(&self) -> Vec<NodeId> {
        self.model
            .nodes
            .iter()
            .filter(|n| n.name.is_some())
            .map(|n| n.id)
            .collect()
    }

    /// The static gravity part of the report, if computed.
    pub fn static_report(&self) -> Option<StaticReport> {
        let ring = self.ring();
        let named = self.named_ids();
        self.static_displacement.as_ref().map(|u| {
            let g = self.model.gravity_m_s2;
            let gn = (g[0] * g[0] + g[1] * g[1] + g[2] * g[2]).sqrt();
            let interface = ring
                .as_ref()
                .map(|(ids, angles)| self.values_at(ids, Some(angles), u))
                .unwrap_or_default();
            let mean = (!interface.is_empty() && gn > 0.0).then(|| {
                interface
                    .iter()
                    .map(|v| (v.values[0] * g[0] + v.values[1] * g[1] + v.values[2] * g[2]) / gn)
                    .sum::<f64>()
                    / interface.len() as f64
            });
            let all = self.system.expand(u);
            let (imax, vmax) = all
                .iter()
                .enumerate()
                .map(|(i, d)| (i, (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt()))
                .fold((0, 0.0), |a, b| if b.1 > a.1 { b } else { a });
            StaticReport {
                gravity_m_s2: g,
                interface_points: interface,
                named_nodes: self.values_at(&named, None, u),
                interface_mean_along_gravity_m: mean,
                max_translation_m: vmax,
                max_translation_node: self.system.node_ids()[imax],
            }
        })
    }

    /// The `modes.json` content.
    pub fn report(&self, model_path: Option<&Path>) -> ModesReport {
        let ring = self.ring();
        let named = self.named_ids();
        let mut sum = [0.0; 6];
        let modes = (0..self.modes.len())
            .map(|j| {
                let q = self.modes.vectors.col_as_slice(j);
                let m = &self.masses[j];
                for (s, e) in sum.iter_mut().zip(m.effective_mass) {
                    *s += e;
                }
                ModeReport {
                    mode: j + 1,
                    frequency_hz: self.modes.frequencies_hz()[j],
                    eigenvalue_rad2_s2: self.modes.eigenvalues[j],
                    generalised_mass_kg: m.generalised_mass,
                    participation_factors: m.participation,
                    effective_mass: m.effective_mass.into(),
                    classification: self.classifications.as_ref().map(|c| c[j].clone()),
                    residual: self.modes.residuals[j],
                    interface_points: ring
                        .as_ref()
                        .map(|(ids, angles)| self.values_at(ids, Some(angles), q))
                        .unwrap_or_default(),
                    named_nodes: self.values_at(&named, None, q),
                }
            })
            .collect();
        let free_mass_x_kg = {
            let r = self
                .system
                .rigid_body_vector(crate::fe::RigidBodyMotion::Translation([1.0, 0.0, 0.0]));
            let mr = crate::fe::assembly::sym_matvec(&self.system.mass(), &r);
            r.iter().zip(&mr).map(|(a, b)| a * b).sum()
        };
        let static_gravity = self.static_report();
        ModesReport {
            schema: MODES_SCHEMA,
            model: ModelSummary {
                name: self.model.name.clone(),
                path: model_path.map(|p| p.display().to_string()),
                counts: self.system.stats(),
                structural_mass_kg: self.system.structural_mass_kg(),
                free_mass_x_kg,
                excluded_groups: self.excluded_groups.clone(),
                parameters: self
                    .system
                    .parameters()
                    .iter()
                    .map(|p| (p.name.clone(), finite_or_none(p.value)))
                    .collect(),
                reference_point_m: self.reference_point_m,
            },
            solver: SolverReport {
                method: "shift-invert block Lanczos on a sparse LDL^T factorisation (crate::eigen)",
                shift_rad2_s2: self.modes.shift,
                max_residual: self.modes.max_residual(),
                sturm: self.modes.sturm.map(|s| SturmReport {
                    lower_shift_rad2_s2: s.lower_shift,
                    upper_shift_rad2_s2: s.upper_shift,
                    counted: s.counted(),
                    returned: s.returned,
                    known_beyond: s.known_beyond,
                    passed: s.passed(),
                }),
                work: SolverWork {
                    factorizations: self.modes.stats.factorizations,
                    block_steps: self.modes.stats.block_steps,
                    restarts: self.modes.stats.restarts,
                    solves: self.modes.stats.solves,
                    basis_size: self.modes.stats.basis_size,
                    lanczos_runs: self.modes.stats.runs,
                },
                notes: self.modes.notes.clone(),
                warnings: self.warnings(),
            },
            shape_normalisation: "mass: phi^T M phi = 1; translations in m/kg^0.5, rotations in rad/kg^0.5",
            modes,
            effective_mass_sum: sum.into(),
            static_gravity,
        }
    }

    /// The CSV table: one row per mode.
    pub fn csv(&self) -> String {
        let mut out = String::from(
            "mode,frequency_hz,eigenvalue_rad2_s2,kind,nodal_diameters,purity,generalised_mass_kg",
        );
        for d in EFFECTIVE_MASS_DIRECTIONS {
            let unit = if d.starts_with('r') { "kg_m2" } else { "kg" };
            let _ = write!(out, ",effective_mass_{d}_{unit}");
        }
        out.push_str(",residual\n");
        let f = self.modes.frequencies_hz();
        for j in 0..self.modes.len() {
            let (kind, n, purity) = match &self.classifications {
                Some(c) => (
                    c[j].label.clone(),
                    c[j].nodal_diameters.to_string(),
                    format!("{}", c[j].purity),
                ),
                None => (String::new(), String::new(), String::new()),
            };
            let _ = write!(
                out,
                "{},{},{},{},{},{},{}",
                j + 1,
                f[j],
                self.modes.eigenvalues[j],
                kind,
                n,
                purity,
                self.masses[j].generalised_mass
            );
            for e in self.masses[j].effective_mass {
                let _ = write!(out, ",{e}");
            }
            let _ = writeln!(out, ",{}", self.modes.residuals[j]);
        }
        out
    }
}

/// What [`write_modes_report`] writes besides `modes.json` and `modes.csv`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ReportOptions {
    /// SVG views of each mode and of the static deflection.
    pub plots: bool,
    /// K and M in MatrixMarket format with a DOF map.
    pub export_matrices: bool,
}

/// Writes the report files into `dir` (created if needed); returns their paths.
pub fn write_modes_report(
    dir: &Path,
    analysis: &ModesAnalysis,
    model_path: Option<&Path>,
    options: ReportOptions,
) -> Result<Vec<PathBuf>> {
    ensure_dir(dir)?;
    let mut written = Vec::new();
    let report = analysis.report(model_path);
    let p = dir.join("modes.json");
    write_json(&p, &report)?;
    written.push(p);
    let p = dir.join("modes.csv");
    write_atomic(&p, analysis.csv().as_bytes())?;
    written.push(p);
    // Universal File (datasets 15, 82, 55): the mesh and the mode shapes for test engineers'
    // tools (pyuff, ME'scope, Simcenter).
    written.push(crate::report::uff::write_fe_modes_uff(
        dir,
        &analysis.model,
        &analysis.system,
        &analysis.modes,
    )?);
    if options.plots {
        let frame = FrameGeometry::new(&analysis.model, &analysis.excluded_groups);
        let f = analysis.modes.frequencies_hz();
        for j in 0..analysis.modes.len() {
            let q = analysis.modes.vectors.col_as_slice(j);
            let label = analysis
                .classifications
                .as_ref()
                .map(|c| format!(", {}", c[j].label))
                .unwrap_or_default();
            let title = format!("Mode {}: {:.4} Hz{label}", j + 1, f[j]);
            let svg = frame.svg(&analysis.system.expand(q), &title)?;
            let p = dir.join(format!("mode_{:02}.svg", j + 1));
            write_atomic(&p, svg.as_bytes())?;
            written.push(p);
        }
        if let Some(u) = &analysis.static_displacement {
            let mean = report
                .static_gravity
                .as_ref()
                .and_then(|s| s.interface_mean_along_gravity_m)
                .map(|m| format!(", interface points {:.2} mm along g", m * 1e3))
                .unwrap_or_default();
            let title = format!("Static gravity deflection{mean}");
            let svg = frame.svg(&analysis.system.expand(u), &title)?;
            let p = dir.join("static.svg");
            write_atomic(&p, svg.as_bytes())?;
            written.push(p);
        }
    }
    if options.export_matrices {
        let comment = |what: &str| {
            format!(
                "enterprise-modal {what} of model `{}`: SI units (N/m, N m/rad, kg, kg m^2); equation numbers as in dof_map.csv",
                analysis.model.name
            )
        };
        let p = dir.join("stiffness.mtx");
        write_sparse(
            &p,
            analysis.system.stiffness().as_ref(),
            Symmetry::Symmetric,
            &comment("stiffness matrix K"),
        )?;
        written.push(p);
        let p = dir.join("mass.mtx");
        write_sparse(
            &p,
            analysis.system.mass().as_ref(),
            Symmetry::Symmetric,
            &comment("mass matrix M"),
        )?;
        written.push(p);
        let p = dir.join("dof_map.csv");
        write_atomic(
            &p,
            dof_map_csv(&analysis.model, &analysis.system).as_bytes(),
        )?;
        written.push(p);
    }
    Ok(written)
}

/// The DOF map: one row per equation (1-based, as in the MatrixMarket files).
pub fn dof_map_csv(model: &Model, system: &System) -> String {
    let names: std::collections::HashMap<NodeId, &str> = model
        .nodes
        .iter()
        .filter_map(|n| n.name.as_deref().map(|s| (n.id, s)))
        .collect();
    let mut out = String::from("equation,node,component,x_m,y_m,z_m,node_name\n");
    for eq in 0..system.equation_count() {
        let (n, c) = system.dofs().dof_of_equation(eq);
        let id = system.node_ids()[n];
        let x = system.coordinates_m()[n];
        let _ = writeln!(
            out,
            "{},{},{},{},{},{},{}",
            eq + 1,
            id,
            c.name(),
            x[0],
            x[1],
            x[2],
            names.get(&id).copied().unwrap_or("")
        );
    }
    out
}

/// The frame as polylines (chains of elements), for drawing.
#[derive(Debug, Clone)]
pub struct FrameGeometry {
    /// Node coordinates (node-index order), m.
    coordinates: Vec<[f64; 3]>,
    /// Beam trails as node indices.
    beams: Vec<Vec<usize>>,
    /// Bar trails as node indices.
    bars: Vec<Vec<usize>>,
    /// Ring (interface) nodes to mark.
    marks: Vec<usize>,
}

impl FrameGeometry {
    /// Joins the (non-excluded) elements of `model` into polylines: greedy trails that pass
    /// through junctions (far fewer SVG paths than one per element or per member).
    pub fn new(model: &Model, excluded: &[String]) -> Self {
        let index = model.node_index_map();
        let skip = |g: &Option<String>| g.as_ref().is_some_and(|g| excluded.iter().any(|x| x == g));
        let mut beam_edges = Vec::new();
        let mut bar_edges = Vec::new();
        for e in model.elements.iter().filter(|e| !skip(&e.group)) {
            let edge = (index[&e.nodes[0]], index[&e.nodes[1]]);
            match e.kind {
                ElementType::Beam => beam_edges.push(edge),
                ElementType::Bar => bar_edges.push(edge),
            }
        }
        let n = model.nodes.len();
        let marks = model
            .cyclic_symmetry
            .as_ref()
            .and_then(|c| model.node_set(&c.node_set))
            .map(|s| {
                s.nodes
                    .iter()
                    .filter_map(|id| index.get(id).copied())
                    .collect()
            })
            .unwrap_or_default();
        Self {
            coordinates: model.nodes.iter().map(|n| n.xyz_m).collect(),
            beams: trails(n, &beam_edges),
            bars: trails(n, &bar_edges),
            marks,
        }
    }

    /// Plan (x-y) and side (x-z) views of the undeformed frame (grey) and the frame deformed
    /// by `displacement` (6 values per node), scaled so the largest translation is 8 % of the
    /// frame's size.
    pub fn svg(&self, displacement: &[[f64; 6]], title: &str) -> Result<String> {
        let max_u = displacement
            .iter()
            .map(|d| (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt())
            .fold(0.0, f64::max);
        let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
        for x in &self.coordinates {
            for c in 0..3 {
                lo[c] = lo[c].min(x[c]);
                hi[c] = hi[c].max(x[c]);
            }
        }
        let size = (0..3).map(|c| hi[c] - lo[c]).fold(0.0, f64::max).max(1e-9);
        let scale = if max_u > 0.0 {
            0.08 * size / max_u
        } else {
            0.0
        };
        let deformed: Vec<[f64; 3]> = self
            .coordinates
            .iter()
            .zip(displacement)
            .map(|(x, d)| {
                [
                    x[0] + scale * d[0],
                    x[1] + scale * d[1],
                    x[2] + scale * d[2],
                ]
            })
            .collect();
        let pad = 0.1 * size;
        let mut svg = String::new();
        {
            let root = SVGBackend::with_string(&mut svg, (1300, 670)).into_drawing_area();
            root.fill(&WHITE).map_err(draw_error)?;
            let root = root
                .titled(
                    &format!("{title} (deformation x {scale:.3e})"),
                    ("sans-serif", TITLE_FONT_PX),
                )
                .map_err(draw_error)?;
            let (charts, legend) = root.split_vertically(600);
            legend
                .draw(&Text::new(
                    "grey: undeformed; blue: beams; red: hinged bars; dots: interface points, coloured by the displacement normal to the view (red +, blue -, size ~ magnitude) when it matters",
                    (70, 8),
                    ("sans-serif", TICK_FONT_PX),
                ))
                .map_err(draw_error)?;
            let (left, right) = charts.split_horizontally(620);
            // Plan view, equal scales.
            let cx = 0.5 * (lo[0] + hi[0]);
            let cy = 0.5 * (lo[1] + hi[1]);
            let half = 0.5 * (hi[0] - lo[0]).max(hi[1] - lo[1]) + pad;
            let plan = View {
                caption: "plan view",
                labels: ("x (m)", "y (m)"),
                x_range: (cx - half, cx + half),
                y_range: (cy - half, cy + half),
                axes: (0, 1),
            };
            self.draw_view(&left, &plan, &deformed, displacement)?;
            // Side view: the z range is widened to show the deflection.
            let zlo = deformed.iter().map(|x| x[2]).fold(lo[2], f64::min);
            let zhi = deformed.iter().map(|x| x[2]).fold(hi[2], f64::max);
            let zpad = 0.15 * (zhi - zlo).max(0.05 * size);
            let side = View {
                caption: "side view",
                labels: ("x (m)", "z (m)"),
                x_range: (lo[0] - pad, hi[0] + pad),
                y_range: (zlo - zpad, zhi + zpad),
                axes: (0, 2),
            };
            self.draw_view(&right, &side, &deformed, displacement)?;
            root.present().map_err(draw_error)?;
        }
        Ok(svg)
    }

    /// Draws the frame (undeformed and `deformed`) projected onto `view`'s two axes.
    fn draw_view(
        &self,
        area: &DrawingArea<SVGBackend<'_>, plotters::coord::Shift>,
        view: &View<'_>,
        deformed: &[[f64; 3]],
        displacement: &[[f64; 6]],
    ) -> Result<()> {
        let View {
            caption,
            labels,
            x_range: xr,
            y_range: yr,
            axes,
        } = *view;
        let mut chart = ChartBuilder::on(area)
            .caption(caption, ("sans-serif", LABEL_FONT_PX))
            .margin(10)
            .x_label_area_size(40)
            .y_label_area_size(55)
            .build_cartesian_2d(xr.0..xr.1, yr.0..yr.1)
            .map_err(draw_error)?;
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc(labels.0)
            .y_desc(labels.1)
            .label_style(("sans-serif", TICK_FONT_PX))
            .axis_desc_style(("sans-serif", LABEL_FONT_PX))
            .draw()
            .map_err(draw_error)?;
        let (a, b) = axes;
        let grey = ShapeStyle::from(&RGBColor(200, 200, 200)).stroke_width(1);
        let beam = ShapeStyle::from(&palette(0)).stroke_width(1);
        let bar = ShapeStyle::from(&palette(1)).stroke_width(1);
        for (pts, styles) in [
            (&self.coordinates[..], (grey, grey)),
            (deformed, (beam, bar)),
        ] {
            for (lines, style) in [(&self.beams, styles.0), (&self.bars, styles.1)] {
                chart
                    .draw_series(lines.iter().map(|trail| {
                        PathElement::new(
                            trail
                                .iter()
                                .map(|&i| (pts[i][a], pts[i][b]))
                                .collect::<Vec<_>>(),
                            style,
                        )
                    }))
                    .map_err(draw_error)?;
            }
        }
        // The view hides the displacement normal to it (an out-of-plane mode looks undeformed
        // in plan), so the interface points show it: red along +normal, blue along -normal,
        // the dot's area growing with the share of the largest normal displacement.
        let normal = 3 - a - b;
        let max_normal = self
            .marks
            .iter()
            .map(|&i| displacement[i][normal].abs())
            .fold(0.0, f64::max);
        let max_u = displacement
            .iter()
            .map(|d| (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt())
            .fold(0.0, f64::max);
        let shows_normal = max_u > 0.0 && max_normal > 0.05 * max_u;
        chart
            .draw_series(self.marks.iter().map(|&i| {
                let (radius, colour) = if shows_normal {
                    let share = displacement[i][normal] / max_normal;
                    let colour = if share >= 0.0 { RED_UP } else { BLUE_DOWN };
                    ((2.0 + 5.0 * share.abs().sqrt()).round() as i32, colour)
                } else {
                    (3, palette(3))
                };
                Circle::new((deformed[i][a], deformed[i][b]), radius, colour.filled())
            }))
            .map_err(draw_error)?;
        Ok(())
    }
}

/// One projection of the frame: a caption, axis labels, the ranges in m and the two
/// coordinate axes (0 = x, 1 = y, 2 = z) it shows.
struct View<'a> {
    caption: &'a str,
    labels: (&'a str, &'a str),
    x_range: (f64, f64),
    y_range: (f64, f64),
    axes: (usize, usize),
}

/// Colour of an interface point moving along +normal to a view.
const RED_UP: RGBColor = RGBColor(214, 39, 40);
/// Colour of an interface point moving along -normal to a view.
const BLUE_DOWN: RGBColor = RGBColor(31, 119, 180);

/// Decomposes the graph of `edges` on `n` nodes into trails (walks that use each edge once),
/// starting from odd-degree nodes so that their number stays near the minimum.
fn trails(n: usize, edges: &[(usize, usize)]) -> Vec<Vec<usize>> {
    let mut adjacency: Vec<Vec<(usize, usize)>> = vec![Vec::new(); n];
    for (k, &(a, b)) in edges.iter().enumerate() {
        adjacency[a].push((b, k));
        adjacency[b].push((a, k));
    }
    let mut used = vec![false; edges.len()];
    let mut cursor = vec![0usize; n];
    let mut out = Vec::new();
    let odd_first = (0..n)
        .filter(|&i| !adjacency[i].len().is_multiple_of(2))
        .chain((0..n).filter(|&i| adjacency[i].len().is_multiple_of(2)));
    for start in odd_first.collect::<Vec<_>>() {
        loop {
            let mut trail = vec![start];
            let mut cur = start;
            loop {
                let adj = &adjacency[cur];
                while cursor[cur] < adj.len() && used[adj[cursor[cur]].1] {
                    cursor[cur] += 1;
                }
                if cursor[cur] == adj.len() {
                    break;
                }
                let (next, k) = adj[cursor[cur]];
                used[k] = true;
                trail.push(next);
                cur = next;
            }
            if trail.len() < 2 {
                break;
            }
            out.push(trail);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fe::enterprise::{EnterpriseConfig, generate};

    fn small() -> Model {
        generate(&EnterpriseConfig {
            mesh: 1,
            booms: 8,
            panels: 2,
            lower_rings: vec![1, 2],
            upper_rings: vec![2],
            lower_bracing_panels: vec![0],
            upper_bracing_panels: vec![1],
            ..EnterpriseConfig::default()
        })
        .unwrap()
    }

    #[test]
    fn modes_report_of_a_small_wheel() {
        let model = small();
        let request = ModesRequest {
            // 6 modes: the 6th is half of a degenerate pair, which the Sturm check must accept.
            target: ModesTarget::Lowest(6),
            static_gravity: true,
            ..ModesRequest::default()
        };
        let a = analyse_modes(&model, &request).unwrap();
        let report = a.report(None);
        assert_eq!(report.schema, MODES_SCHEMA);
        assert_eq!(report.modes.len(), 6);
        assert!(
            report.solver.sturm.as_ref().is_some_and(|s| s.passed),
            "{:?} {:?}",
            report.solver.sturm,
            a.modes.frequencies_hz()
        );
        let m1 = &report.modes[0];
        assert_eq!(m1.interface_points.len(), 8);
        assert!((m1.generalised_mass_kg - 1.0).abs() < 1e-8);
        assert!(
            report
                .static_gravity
                .as_ref()
                .unwrap()
                .interface_mean_along_gravity_m
                .unwrap()
                > 0.0
        );
        // Files.
        let dir = tempfile::tempdir().unwrap();
        let files = write_modes_report(
            dir.path(),
            &a,
            None,
            ReportOptions {
                plots: true,
                export_matrices: true,
            },
        )
        .unwrap();
        // modes.json, modes.csv, modes.uff, 6 mode views, static view, K, M and the DOF map.
        assert_eq!(files.len(), 3 + 6 + 1 + 3);
        let svg = std::fs::read_to_string(dir.path().join("mode_01.svg")).unwrap();
        assert!(svg.contains("plan view") && svg.contains("Mode 1"));
        let csv = std::fs::read_to_string(dir.path().join("modes.csv")).unwrap();
        assert_eq!(csv.lines().count(), 7);
        let map = std::fs::read_to_string(dir.path().join("dof_map.csv")).unwrap();
        assert_eq!(map.lines().count(), a.system.equation_count() + 1);
    }

    #[test]
    fn trails_cover_every_edge_once() {
        // A square with a diagonal and a pendant edge.
        let edges = [(0, 1), (1, 2), (2, 3), (3, 0), (0, 2), (2, 4)];
        let t = trails(5, &edges);
        let mut seen: Vec<(usize, usize)> = t
            .iter()
            .flat_map(|w| w.windows(2).map(|p| (p[0].min(p[1]), p[0].max(p[1]))))
            .collect();
        seen.sort_unstable();
        let mut expected: Vec<(usize, usize)> =
            edges.iter().map(|&(a, b)| (a.min(b), a.max(b))).collect();
        expected.sort_unstable();
        assert_eq!(seen, expected);
        // Two odd-degree nodes (0 with degree 3, 4 with degree 1): a single trail.
        assert_eq!(t.len(), 1);
    }

    #[test]
    fn bad_requests_are_errors() {
        let model = small();
        let e = analyse_modes(
            &model,
            &ModesRequest {
                parameters: vec![("nope".into(), 1.0)],
                ..ModesRequest::default()
            },
        )
        .unwrap_err();
        assert!(e.to_string().contains("nope"), "{e}");
        let e = analyse_modes(
            &model,
            &ModesRequest {
                exclude_groups: vec!["bearing".into()],
                static_gravity: true,
                target: ModesTarget::Lowest(8),
                ..ModesRequest::default()
            },
        )
        .unwrap_err();
        assert!(e.to_string().contains("static"), "{e}");
    }
}
