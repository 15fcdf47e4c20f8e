//! The reduced model as the ride simulator uses it: matrices, the physical meaning of every
//! row, the supports to attach and where it came from.

use faer::Mat;
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::fe::Component;

use super::boundary::{BoundaryDof, BoundaryNode};
use super::damping::{ModalDamping, modal_damping};
use super::frame::{ExcludedMass, Frame};
use super::inertia::{FrameInertia, frame_inertia};
use super::supports::{ReducedMatrices, Support, SupportedModel, attach};
use super::{Method, Reduction};

/// Where a reduced model came from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SourceInfo {
    /// Model name.
    pub model_name: String,
    /// Model file as given by the user, if read from a file.
    pub model_file: Option<String>,
    /// Equations of the full (free) structure.
    pub full_equations: usize,
    /// Groups left out of the reduction.
    pub excluded_groups: Vec<String>,
    /// Parameter values of the source model (`inf` written as `null`).
    pub parameters: Vec<ParameterValue>,
}

/// A named parameter value.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ParameterValue {
    /// Name.
    pub name: String,
    /// Value (SI; `None` for `inf`, rigid).
    pub value: Option<f64>,
    /// Unit, if the model gives one.
    pub unit: Option<String>,
}

/// A reduced model: `K`, `M` (and optionally `C`) on the boundary DOFs followed by the modal
/// DOFs.
#[derive(Debug, Clone, PartialEq)]
pub struct ReducedModel {
    /// Reduction method.
    pub method: Method,
    /// Boundary nodes.
    pub nodes: Vec<BoundaryNode>,
    /// Boundary DOFs: the first `boundary_dofs.len()` rows of the matrices.
    pub boundary_dofs: Vec<BoundaryDof>,
    /// Fixed-interface mode frequencies (Hz) of the modal DOFs, one per modal row.
    pub fixed_interface_frequencies_hz: Vec<f64>,
    /// Stiffness.
    pub stiffness: Mat<f64>,
    /// Mass.
    pub mass: Mat<f64>,
    /// Modal damping, if requested.
    pub damping: Option<ModalDamping>,
    /// Gravity of the source model, m/s^2.
    pub gravity_m_s2: [f64; 3],
    /// Supports of the source model left out of the reduction, on boundary nodes (the
    /// simulator attaches them; see [`super::supports`]).
    pub supports: Vec<Support>,
    /// Point masses left out (the gondolas).
    pub excluded_masses: Vec<ExcludedMass>,
    /// Source model.
    pub source: SourceInfo,
    /// Notes from the reduction.
    pub notes: Vec<String>,
    /// Inertia invariants for loads and motions that depend on position inside the frame
    /// (centripetal loads, Coriolis and centrifugal terms of the elastic motion; see
    /// [`super::inertia`]). `None` for a file written before they were exported.
    pub inertia: Option<FrameInertia>,
}

/// Rigid-body mass properties of a reduced model.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RigidBodyProperties {
    /// Total mass, kg.
    pub mass_kg: f64,
    /// Centre of mass, m.
    pub centre_of_mass_m: [f64; 3],
}

impl ReducedModel {
    /// Assembles the reduced model of `frame` from `reduction`, with a modal damping matrix
    /// for `damping_ratio` if given.
    pub fn new(
        frame: &Frame,
        reduction: &Reduction,
        damping_ratio: Option<f64>,
        model_file: Option<String>,
    ) -> Result<Self> {
        if reduction.boundary_equations != frame.boundary.equations {
            return Err(Error::analysis(
                "internal: the reduction was made for another boundary",
            ));
        }
        let damping = damping_ratio
            .map(|z| modal_damping(&reduction.stiffness, &reduction.mass, z))
            .transpose()?;
        let mut notes = reduction.diagnostics.notes.clone();
        if !frame.boundary.skipped.is_empty() {
            notes.push(format!(
                "{} component(s) of boundary nodes are not DOFs of the frame (fixed or unused) \
                 and have no rows",
                frame.boundary.skipped.len()
            ));
        }
        Ok(Self {
            method: reduction.method,
            nodes: frame.boundary.nodes.clone(),
            boundary_dofs: frame.boundary.dofs.clone(),
            fixed_interface_frequencies_hz: reduction.fixed_interface_frequencies_hz(),
            stiffness: reduction.stiffness.clone(),
            mass: reduction.mass.clone(),
            damping,
            gravity_m_s2: frame.model.gravity_m_s2,
            supports: frame.supports.clone(),
            excluded_masses: frame.excluded_masses.clone(),
            source: SourceInfo {
                model_name: frame.model.name.clone(),
                model_file,
                full_equations: frame.system.equation_count(),
                excluded_groups: frame.excluded_groups.clone(),
                parameters: frame
                    .model
                    .parameters
                    .iter()
                    .map(|p| ParameterValue {
                        name: p.name.clone(),
                        value: p.value.is_finite().then_some(p.value),
                        unit: p.unit.clone(),
                    })
                    .collect(),
            },
            notes,
            inertia: Some(frame_inertia(
                &frame.system,
                reduction.transformation.as_ref(),
            )?),
        })
    }

    /// Size of the matrices.
    pub fn dim(&self) -> usize {
        self.stiffness.nrows()
    }

    /// Number of modal DOFs.
    pub fn modal_dofs(&self) -> usize {
        self.dim() - self.boundary_dofs.len()
    }

    /// The reduced coordinates of a rigid translation along `direction` (unit length): the
    /// boundary translations in that direction, rotations and modal coordinates zero. (The
    /// constraint modes reproduce rigid-body motion exactly, so this is the rigid motion of
    /// the whole structure.)
    pub fn rigid_translation(&self, direction: [f64; 3]) -> Vec<f64> {
        let mut x = vec![0.0; self.dim()];
        for (row, d) in self.boundary_dofs.iter().enumerate() {
            if !d.component.is_rotation() {
                x[row] = direction[d.component.index()];
            }
        }
        x
    }

    /// Gravity load in reduced coordinates for the acceleration `g_m_s2`: `M_r r g`. Equal to
    /// `T^T M r g` of the full structure because `T` contains the rigid-body motions.
    pub fn gravity_load(&self, g_m_s2: [f64; 3]) -> Vec<f64> {
        let norm = (g_m_s2[0].powi(2) + g_m_s2[1].powi(2) + g_m_s2[2].powi(2)).sqrt();
        if norm == 0.0 {
            return vec![0.0; self.dim()];
        }
        let r = self.rigid_translation([g_m_s2[0] / norm, g_m_s2[1] / norm, g_m_s2[2] / norm]);
        (0..self.dim())
            .map(|i| {
                norm * (0..self.dim())
                    .map(|j| self.mass[(i, j)] * r[j])
                    .sum::<f64>()
            })
            .collect()
    }

    /// Total mass and centre of mass from the reduced mass matrix.
    pub fn rigid_body_properties(&self) -> RigidBodyProperties {
        let quad = |a: &[f64], b: &[f64]| -> f64 {
            (0..self.dim())
                .map(|i| {
                    a[i] * (0..self.dim())
                        .map(|j| self.mass[(i, j)] * b[j])
                        .sum::<f64>()
                })
                .sum()
        };
        let ry = self.rigid_translation([0.0, 1.0, 0.0]);
        let rz = self.rigid_translation([0.0, 0.0, 1.0]);
        let mass_kg = quad(&rz, &rz);
        // First moments: r_rot^T M r_trans with the rotation about an axis through the
        // origin, e.g. rotation about z moves a point at (x, y) by (-y, x).
        let rot_z = self.rigid_rotation([0.0, 0.0, 1.0]);
        let rot_x = self.rigid_rotation([1.0, 0.0, 0.0]);
        // rot_z . ry = sum m x ; rot_x . rz = sum m y ; -(rot_x . ry) = sum m z.
        let mx = quad(&rot_z, &ry);
        let my = quad(&rot_x, &rz);
        let mz = -quad(&rot_x, &ry);
        RigidBodyProperties {
            mass_kg,
            centre_of_mass_m: if mass_kg > 0.0 {
                [mx / mass_kg, my / mass_kg, mz / mass_kg]
            } else {
                [f64::NAN; 3]
            },
        }
    }

    /// Reduced coordinates of a unit rigid rotation about `axis` through the origin.
    pub fn rigid_rotation(&self, axis: [f64; 3]) -> Vec<f64> {
        let mut x = vec![0.0; self.dim()];
        for (row, d) in self.boundary_dofs.iter().enumerate() {
            let Some(node) = self.nodes.iter().find(|n| n.id == d.node) else {
                continue;
            };
            let p = node.xyz_m;
            let v = [
                axis[1] * p[2] - axis[2] * p[1],
                axis[2] * p[0] - axis[0] * p[2],
                axis[0] * p[1] - axis[1] * p[0],
            ];
            x[row] = match d.component {
                Component::Ux => v[0],
                Component::Uy => v[1],
                Component::Uz => v[2],
                c => axis[c.index() - 3],
            };
        }
        x
    }

    /// Attaches supports to the boundary (see [`super::supports`]).
    pub fn with_supports(&self, supports: &[Support]) -> Result<SupportedModel> {
        let matrices = ReducedMatrices {
            nodes: &self.nodes,
            dofs: &self.boundary_dofs,
            modal_dofs: self.modal_dofs(),
            stiffness: &self.stiffness,
            mass: &self.mass,
            damping: self.damping.as_ref().map(|d| &d.matrix),
        };
        attach(&matrices, supports)
    }

    /// The boundary nodes fully fixed.
    pub fn with_fixed_nodes(&self, nodes: &[crate::fe::NodeId]) -> Result<SupportedModel> {
        let supports: Vec<Support> = nodes.iter().map(|&n| Support::fixed_node(n)).collect();
        self.with_supports(&supports)
    }
}
