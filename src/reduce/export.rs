//! The `enterprise-modal/reduced/v1` JSON sidecar of an exported reduced model: what every row
//! of the MatrixMarket matrices means, in which units, and where the model came from.
//!
//! This module only converts between [`ReducedModel`] and [`Sidecar`] (pure data); the files
//! are written and read by `crate::report::reduce` (the format is documented in
//! `models/REDUCED.md`).

use faer::Mat;
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::fe::{Component, NodeId};

use super::Method;
use super::boundary::{BoundaryDof, BoundaryNode};
use super::damping::ModalDamping;
use super::frame::ExcludedMass;
use super::inertia::{FIELD_ENTRY_NAMES, FrameInertia};
use super::reduced_model::{ReducedModel, RigidBodyProperties, SourceInfo};
use super::supports::Support;

/// Schema string of the sidecar.
pub const REDUCED_FORMAT: &str = "enterprise-modal/reduced/v1";

/// File names of the matrices, relative to the sidecar's directory.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MatrixFiles {
    /// Stiffness matrix file (MatrixMarket, coordinate real symmetric).
    pub stiffness: String,
    /// Mass matrix file.
    pub mass: String,
    /// Damping matrix file, if exported.
    pub damping: Option<String>,
}

impl Default for MatrixFiles {
    fn default() -> Self {
        Self {
            stiffness: "stiffness.mtx".into(),
            mass: "mass.mtx".into(),
            damping: None,
        }
    }
}

/// Units of the matrices and coordinates (text, for people and other tools).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Units {
    /// Boundary coordinates.
    pub boundary_coordinates: String,
    /// Modal coordinates.
    pub modal_coordinates: String,
    /// Stiffness entries.
    pub stiffness: String,
    /// Mass entries.
    pub mass: String,
    /// Damping entries.
    pub damping: String,
}

impl Default for Units {
    fn default() -> Self {
        Self {
            boundary_coordinates: "m (ux, uy, uz), rad (rx, ry, rz); global axes of the source model".into(),
            modal_coordinates: "amplitude of a mass-normalised fixed-interface mode (Phi^T M_ii Phi = I), kg^0.5 m".into(),
            stiffness: "N/m (translation-translation), N/rad (translation-rotation), N m/rad (rotation-rotation); modal-modal block diag(omega^2) in 1/s^2, boundary-modal block zero".into(),
            mass: "kg (translation-translation), kg m (translation-rotation), kg m^2 (rotation-rotation); modal-modal block identity, boundary-modal block kg^0.5 (translation) or kg^0.5 m (rotation)".into(),
            damping: "N s/m, N s/rad, N m s/rad (as the stiffness, times s)".into(),
        }
    }
}

/// One row of the reduced matrices.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum DofEntry {
    /// A physical DOF of a boundary node.
    Boundary {
        /// 0-based row (the MatrixMarket file is 1-based: row + 1).
        row: usize,
        /// Node id.
        node: NodeId,
        /// Component.
        component: Component,
    },
    /// A fixed-interface mode.
    Modal {
        /// 0-based row.
        row: usize,
        /// Mode number, 1-based, ascending frequency.
        mode: usize,
        /// Its fixed-interface natural frequency, Hz.
        frequency_hz: f64,
    },
}

/// Damping description.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DampingInfo {
    /// Modal damping ratio of every elastic mode of the reduced (free) model.
    pub modal_ratio: f64,
    /// Rigid-body modes left undamped.
    pub rigid_body_modes: usize,
}

/// The sidecar document.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Sidecar {
    /// [`REDUCED_FORMAT`].
    pub format: String,
    /// One-paragraph description.
    pub description: String,
    /// `guyan` or `craig-bampton`.
    pub method: String,
    /// Fixed-interface modes kept.
    pub fixed_interface_modes: usize,
    /// How they were chosen: `none` (Guyan), `lowest`, or `interface_coupling` (largest
    /// effective interface mass among the lowest `fixed_interface_candidates`; the modal rows
    /// are then in decreasing coupling, not in ascending frequency).
    pub fixed_interface_selection: String,
    /// Candidate pool of the `interface_coupling` selection.
    pub fixed_interface_candidates: Option<usize>,
    /// Method `ritz`: the fixed-interface modes of a band included in the modal rows (the
    /// rest are load-dependent Ritz vectors, see `models/REDUCED.md`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub band_modes: Option<usize>,
    /// Matrix size.
    pub dimension: usize,
    /// Boundary DOFs (the first rows).
    pub boundary_dof_count: usize,
    /// Modal DOFs (the last rows).
    pub modal_dof_count: usize,
    /// Matrix files.
    pub matrices: MatrixFiles,
    /// Units.
    pub units: Units,
    /// Boundary nodes with coordinates, m.
    pub boundary_nodes: Vec<BoundaryNode>,
    /// Every row, in order.
    pub dofs: Vec<DofEntry>,
    /// Fixed-interface natural frequencies, Hz.
    pub fixed_interface_frequencies_hz: Vec<f64>,
    /// Damping, if a damping matrix is exported.
    pub damping: Option<DampingInfo>,
    /// Mass and centre of mass from the reduced mass matrix.
    pub rigid_body: RigidBodyProperties,
    /// Gravity of the source model, m/s^2.
    pub gravity_m_s2: [f64; 3],
    /// Supports of the source model left out of the reduction, to attach in the simulator.
    pub supports: Vec<Support>,
    /// Point masses left out of the reduction (the gondolas), kg.
    pub excluded_point_masses: Vec<ExcludedMass>,
    /// Source model.
    pub source: SourceInfo,
    /// Notes.
    pub notes: Vec<String>,
    /// Inertia invariants (see `crate::reduce::inertia`); absent in files written before they
    /// were exported.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub inertia: Option<InertiaInfo>,
}

/// The `inertia` entry of the sidecar: the vectors inline, the six `J_cd` matrices in
/// MatrixMarket files.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InertiaInfo {
    /// What the entries are.
    pub description: String,
    /// Order of the six entries of a symmetric 3 x 3 matrix: `["xx", "yy", "zz", "xy", "xz",
    /// "yz"]`.
    pub entries: Vec<String>,
    /// `T^T M X(E_e)` per entry, `dimension` values each, kg m.
    pub linear_field_loads: Vec<Vec<f64>>,
    /// Files of `J_cd` per entry (MatrixMarket `coordinate real general`), relative to the
    /// sidecar.
    pub translational_mass_files: Vec<String>,
    /// Sum of the nodal translational masses, kg.
    pub lumped_mass_kg: f64,
}

impl InertiaInfo {
    /// The default file name of `J_cd` for entry `e` (`inertia_xy.mtx`).
    pub fn default_file(e: usize) -> String {
        format!("inertia_{}.mtx", FIELD_ENTRY_NAMES[e])
    }

    /// The invariants from this entry and the six matrices read from
    /// [`Self::translational_mass_files`], checked against a model of dimension `dim`.
    pub fn to_inertia(
        &self,
        matrices: Vec<Mat<f64>>,
        dim: usize,
        context: &str,
    ) -> Result<FrameInertia> {
        let bad = |what: String| Error::parameter(context, what);
        if self.entries != FIELD_ENTRY_NAMES {
            return Err(bad(format!(
                "inertia.entries must be {FIELD_ENTRY_NAMES:?}, got {:?}",
                self.entries
            )));
        }
        let loads: [Vec<f64>; 6] =
            self.linear_field_loads
                .clone()
                .try_into()
                .map_err(|v: Vec<Vec<f64>>| {
                    bad(format!(
                        "inertia.linear_field_loads has {} vectors, expected 6",
                        v.len()
                    ))
                })?;
        let mats: [Mat<f64>; 6] = matrices.try_into().map_err(|v: Vec<Mat<f64>>| {
            bad(format!(
                "inertia: {} translational mass matrices, expected 6",
                v.len()
            ))
        })?;
        let inertia = FrameInertia {
            linear_field_loads: loads,
            translational_mass: mats,
            lumped_mass_kg: self.lumped_mass_kg,
        };
        inertia.check(dim, context)?;
        Ok(inertia)
    }
}

impl ReducedModel {
    /// The sidecar for this model with matrix files `files` (its `damping` entry is set from
    /// the model).
    pub fn to_sidecar(&self, files: &MatrixFiles) -> Sidecar {
        let nb = self.boundary_dofs.len();
        let mut dofs: Vec<DofEntry> = self
            .boundary_dofs
            .iter()
            .enumerate()
            .map(|(row, d)| DofEntry::Boundary {
                row,
                node: d.node,
                component: d.component,
            })
            .collect();
        dofs.extend(
            self.fixed_interface_frequencies_hz
                .iter()
                .enumerate()
                .map(|(k, &f)| DofEntry::Modal {
                    row: nb + k,
                    mode: k + 1,
                    frequency_hz: f,
                }),
        );
        let mut matrices = files.clone();
        if self.damping.is_none() {
            matrices.damping = None;
        } else if matrices.damping.is_none() {
            matrices.damping = Some("damping.mtx".into());
        }
        Sidecar {
            format: REDUCED_FORMAT.into(),
            description: format!(
                "{} reduced model of `{}`: {} boundary DOFs on {} nodes, then {} modal DOFs. \
                 Free-floating (the supports listed under `supports` are to be attached to the \
                 boundary DOFs).",
                self.method.label(),
                self.source.model_name,
                nb,
                self.nodes.len(),
                self.modal_dofs()
            ),
            method: self.method.name().into(),
            fixed_interface_modes: self.modal_dofs(),
            fixed_interface_selection: self.method.selection().into(),
            fixed_interface_candidates: match self.method {
                Method::CraigBamptonCoupled { candidates, .. } => Some(candidates),
                _ => None,
            },
            band_modes: match self.method {
                Method::Ritz { band_modes, .. } => Some(band_modes),
                _ => None,
            },
            dimension: self.dim(),
            boundary_dof_count: nb,
            modal_dof_count: self.modal_dofs(),
            matrices,
            units: Units::default(),
            boundary_nodes: self.nodes.clone(),
            dofs,
            fixed_interface_frequencies_hz: self.fixed_interface_frequencies_hz.clone(),
            damping: self.damping.as_ref().map(|d| DampingInfo {
                modal_ratio: d.ratio,
                rigid_body_modes: d.rigid_body_modes,
            }),
            rigid_body: self.rigid_body_properties(),
            gravity_m_s2: self.gravity_m_s2,
            supports: self.supports.clone(),
            excluded_point_masses: self.excluded_masses.clone(),
            source: self.source.clone(),
            notes: self.notes.clone(),
            inertia: self.inertia.as_ref().map(|i| InertiaInfo {
                description: "consistent loads of the linear acceleration fields E x and the \
                              nodal translational mass seen through T (models/REDUCED.md, \
                              `inertia`)"
                    .into(),
                entries: FIELD_ENTRY_NAMES.iter().map(|s| s.to_string()).collect(),
                linear_field_loads: i.linear_field_loads.to_vec(),
                translational_mass_files: (0..6).map(InertiaInfo::default_file).collect(),
                lumped_mass_kg: i.lumped_mass_kg,
            }),
        }
    }

    /// Rebuilds a reduced model from a sidecar and its matrices, checking that they agree.
    /// `context` names the sidecar in error messages. The inertia invariants are not set
    /// (their matrices live in separate files): see [`InertiaInfo::to_inertia`].
    pub fn from_sidecar(
        sidecar: Sidecar,
        stiffness: Mat<f64>,
        mass: Mat<f64>,
        damping: Option<Mat<f64>>,
        context: &str,
    ) -> Result<Self> {
        let bad = |what: String| Error::parameter(context, what);
        sidecar.check_counts(context)?;
        let method = sidecar.method(context)?;
        let boundary_dofs = sidecar.boundary_dofs(context)?;
        let n = sidecar.dimension;
        for (name, a) in [("stiffness", Some(&stiffness)), ("mass", Some(&mass))]
            .into_iter()
            .chain(std::iter::once(("damping", damping.as_ref())))
        {
            let Some(a) = a else { continue };
            if a.nrows() != n || a.ncols() != n {
                return Err(bad(format!(
                    "the {name} matrix is {} x {}, dimension is {n}",
                    a.nrows(),
                    a.ncols()
                )));
            }
        }
        if sidecar.damping.is_some() != damping.is_some() {
            return Err(bad(
                "the damping entry and the damping matrix must be given together".into(),
            ));
        }
        let damping = match (sidecar.damping, damping) {
            (Some(info), Some(matrix)) => Some(ModalDamping {
                ratio: info.modal_ratio,
                rigid_body_modes: info.rigid_body_modes,
                matrix,
            }),
            _ => None,
        };
        Ok(Self {
            method,
            nodes: sidecar.boundary_nodes,
            boundary_dofs,
            fixed_interface_frequencies_hz: sidecar.fixed_interface_frequencies_hz,
            stiffness,
            mass,
            damping,
            gravity_m_s2: sidecar.gravity_m_s2,
            supports: sidecar.supports,
            excluded_masses: sidecar.excluded_point_masses,
            source: sidecar.source,
            notes: sidecar.notes,
            inertia: None,
        })
    }
}

impl Sidecar {
    /// Fails unless the DOF counts of the sidecar agree with each other (`context` names
    /// the sidecar).
    fn check_counts(&self, context: &str) -> Result<()> {
        let bad = |what: String| Error::parameter(context, what);
        if self.format != REDUCED_FORMAT {
            return Err(bad(format!(
                "unsupported format `{}`: expected \"{REDUCED_FORMAT}\"",
                self.format
            )));
        }
        let n = self.dimension;
        if self.boundary_dof_count + self.modal_dof_count != n {
            return Err(bad(format!(
                "boundary_dof_count {} + modal_dof_count {} != dimension {n}",
                self.boundary_dof_count, self.modal_dof_count
            )));
        }
        if self.dofs.len() != n {
            return Err(bad(format!(
                "lists {} dofs, dimension is {n}",
                self.dofs.len()
            )));
        }
        if self.fixed_interface_frequencies_hz.len() != self.modal_dof_count
            || self.fixed_interface_modes != self.modal_dof_count
        {
            return Err(bad(format!(
                "modal_dof_count {} disagrees with fixed_interface_modes {} / {} frequencies",
                self.modal_dof_count,
                self.fixed_interface_modes,
                self.fixed_interface_frequencies_hz.len()
            )));
        }
        if let (Some(b), true) = (self.band_modes, self.method != "ritz") {
            return Err(bad(format!(
                "band_modes ({b}) is only valid with method `ritz`, not `{}`",
                self.method
            )));
        }
        Ok(())
    }

    /// The reduction method the sidecar's method, selection and counts describe.
    fn method(&self, context: &str) -> Result<Method> {
        let bad = |what: String| Error::parameter(context, what);
        Ok(
            match (
                self.method.as_str(),
                self.fixed_interface_selection.as_str(),
                self.modal_dof_count,
                self.fixed_interface_candidates,
            ) {
                ("ritz", "load_dependent", m, None) if m >= self.band_modes.unwrap_or(0) => {
                    let band_modes = self.band_modes.unwrap_or(0);
                    Method::Ritz {
                        vectors: m - band_modes,
                        band_modes,
                    }
                }
                ("guyan", "none", 0, None) => Method::Guyan,
                ("craig-bampton", "lowest", m, None) if m > 0 => Method::CraigBampton { modes: m },
                ("craig-bampton", "interface_coupling", m, Some(c)) if m > 0 && c >= m => {
                    Method::CraigBamptonCoupled {
                        modes: m,
                        candidates: c,
                    }
                }
                (method, selection, m, c) => {
                    return Err(bad(format!(
                        "method `{method}` with selection `{selection}`, {m} modal DOFs and \
                     candidates {c:?}: expected guyan / none / 0 modes, craig-bampton / lowest, \
                     craig-bampton / interface_coupling with candidates >= modes, or ritz / \
                     load_dependent"
                    )));
                }
            },
        )
    }

    /// The boundary DOFs of the sidecar's DOF list, checked to come first and in order.
    fn boundary_dofs(&self, context: &str) -> Result<Vec<BoundaryDof>> {
        let bad = |what: String| Error::parameter(context, what);
        let mut boundary_dofs = Vec::with_capacity(self.boundary_dof_count);
        for (i, d) in self.dofs.iter().enumerate() {
            match *d {
                DofEntry::Boundary {
                    row,
                    node,
                    component,
                } if row == i && i < self.boundary_dof_count => {
                    if !self.boundary_nodes.iter().any(|b| b.id == node) {
                        return Err(bad(format!(
                            "dofs[{i}] refers to node {node}, which is not in boundary_nodes"
                        )));
                    }
                    boundary_dofs.push(BoundaryDof { node, component });
                }
                DofEntry::Modal { row, mode, .. }
                    if row == i
                        && i >= self.boundary_dof_count
                        && mode == i - self.boundary_dof_count + 1 => {}
                _ => {
                    return Err(bad(format!(
                        "dofs[{i}] is out of order: boundary rows come first, then modal rows \
                         with mode = 1, 2, ...; every row equal to its position"
                    )));
                }
            }
        }
        Ok(boundary_dofs)
    }
}
