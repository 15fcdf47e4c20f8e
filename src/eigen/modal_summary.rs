//! What a modal analysis found, as the data of `modes.json` (schema
//! `enterprise-modal/modes/v1`): per mode the frequency, masses, classification and the shape
//! at the ring and named nodes; the model and solver summary; the static gravity case.
//! [`ModesAnalysis::report`] computes it from a [`ModesAnalysis`]; `crate::report::fe` only
//! writes it.

use std::path::Path;

use serde::Serialize;

use super::modal_analysis::{ModesAnalysis, node_indices};
use crate::fe::NodeId;
use crate::fe::modal::{Classification, RingGeometry};

/// The schema string of `modes.json`.
pub const MODES_SCHEMA: &str = "enterprise-modal/modes/v1";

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
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::eigen::modal_analysis::tests::small_wheel;
    use crate::eigen::{ModesRequest, ModesTarget, modal_analysis};

    #[test]
    fn modes_report_of_a_small_wheel() {
        let model = small_wheel();
        let request = ModesRequest {
            // 6 modes: the 6th is half of a degenerate pair, which the Sturm check must accept.
            target: ModesTarget::Lowest(6),
            static_gravity: true,
            ..ModesRequest::default()
        };
        let a = modal_analysis(&model, &request).unwrap();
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
        let st = report.static_gravity.as_ref().unwrap();
        assert!(st.interface_mean_along_gravity_m.unwrap() > 0.0);
        assert_eq!(Some(st), a.static_report().as_ref());
        // The x mass seen by the free DOFs is positive and finite.
        let free_x = report.model.free_mass_x_kg;
        assert!(free_x > 0.0 && free_x.is_finite(), "{free_x}");
    }
}
