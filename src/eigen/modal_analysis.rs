//! The modal analysis of a model file: assemble ([`crate::fe`]), solve ([`super::lanczos`]),
//! post-process ([`crate::fe::modal`]: generalised and effective masses, classification) and
//! optionally the static deflection under the model's gravity. [`modal_analysis`] is data in,
//! data out; [`super::modal_summary`] turns its result into the data of `modes.json`, and
//! `crate::report::fe` writes the files of the `modes` command.

use std::time::Instant;

use serde::Serialize;

use crate::error::{Error, Result};
use crate::fe::modal::{
    Classification, ModalMasses, RingGeometry, classify, mark_rigid_body, max_translation,
    modal_masses,
};
use crate::fe::{AssemblyOptions, Model, NodeId, System};

use super::{self as eigen, LanczosOptions, ModeSet};

/// Which modes to compute.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ModesTarget {
    /// The lowest `count` modes above the shift.
    Lowest(usize),
    /// All modes with frequencies in `[low_hz, high_hz]`.
    Band {
        /// Lower limit, Hz.
        low_hz: f64,
        /// Upper limit, Hz.
        high_hz: f64,
    },
}

/// What [`modal_analysis`] should do.
#[derive(Debug, Clone, PartialEq)]
pub struct ModesRequest {
    /// Modes to compute.
    pub target: ModesTarget,
    /// Shift in Hz for lowest-mode searches: `sigma = sign(f) (2 pi f)^2`; `None` is the
    /// solver's default (just below zero, so rigid-body modes are found).
    pub shift_hz: Option<f64>,
    /// Groups to leave out (`gondolas`, `bearing`).
    pub exclude_groups: Vec<String>,
    /// Parameter values to set before assembly.
    pub parameters: Vec<(String, f64)>,
    /// Also solve the static gravity load case of the model.
    pub static_gravity: bool,
    /// Lanczos block size (`None`: the solver's default).
    pub block_size: Option<usize>,
    /// Lanczos basis size before a restart (`None`: the solver's default).
    pub basis_size: Option<usize>,
}

impl Default for ModesRequest {
    fn default() -> Self {
        Self {
            target: ModesTarget::Lowest(20),
            shift_hz: None,
            exclude_groups: Vec::new(),
            parameters: Vec::new(),
            static_gravity: false,
            block_size: None,
            basis_size: None,
        }
    }
}

/// Wall-clock times of the steps, s.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct Timings {
    /// Numbering, pattern and parameter groups.
    pub assembly_s: f64,
    /// Factorisations and Lanczos iterations (including the Sturm check).
    pub eigen_s: f64,
    /// Effective masses and classification.
    pub post_processing_s: f64,
    /// Static gravity solve.
    pub static_s: f64,
}

/// The result of a modal analysis.
#[derive(Debug, Clone)]
pub struct ModesAnalysis {
    /// The model actually analysed (after parameter overrides).
    pub model: Model,
    /// The assembled system.
    pub system: System,
    /// Eigenpairs from the sparse solver.
    pub modes: ModeSet,
    /// Generalised and effective masses per mode.
    pub masses: Vec<ModalMasses>,
    /// Classification per mode (when the model declares cyclic symmetry).
    pub classifications: Option<Vec<Classification>>,
    /// Static gravity displacements (equation space), if requested.
    pub static_displacement: Option<Vec<f64>>,
    /// Reference point of the rotational effective masses, m.
    pub reference_point_m: [f64; 3],
    /// Step timings.
    pub timings: Timings,
    /// Groups excluded.
    pub excluded_groups: Vec<String>,
}

impl ModesAnalysis {
    /// The warnings of the analysis: the assembly's and, for a held model with
    /// zero-frequency modes, the mechanism (those of `modes.json` and the terminal).
    pub fn warnings(&self) -> Vec<String> {
        let mechanism =
            crate::fe::modal::mechanism_warning(&self.system, &self.modes.frequencies_hz(), &|j| {
                self.modes.vectors.col_as_slice(j).to_vec()
            });
        self.system
            .warnings()
            .iter()
            .cloned()
            .chain(mechanism)
            .collect()
    }
}

fn two_pi() -> f64 {
    2.0 * std::f64::consts::PI
}

/// Assembles `model`, computes the requested modes (and the static gravity deflection) and
/// post-processes them.
pub fn modal_analysis(model: &Model, request: &ModesRequest) -> Result<ModesAnalysis> {
    let mut model = model.clone();
    for (name, value) in &request.parameters {
        model.set_parameter(name, *value)?;
    }
    let t0 = Instant::now();
    let system = System::build(&model, &AssemblyOptions::excluding(&request.exclude_groups))?;
    if system.equation_count() == 0 {
        return Err(Error::analysis(
            "the model has no free degrees of freedom (everything is fixed or unused)",
        ));
    }
    let stiffness = system.stiffness();
    let mass = system.mass();
    let assembly_s = t0.elapsed().as_secs_f64();

    let t1 = Instant::now();
    let mut options = match request.target {
        ModesTarget::Lowest(count) => LanczosOptions::lowest(count)?,
        ModesTarget::Band { low_hz, high_hz } => LanczosOptions::band(low_hz, high_hz)?,
    };
    if let (Some(f), ModesTarget::Lowest(_)) = (request.shift_hz, request.target) {
        let sigma = f.signum() * (two_pi() * f).powi(2);
        options = options.with_shift(sigma)?;
    }
    if let Some(b) = request.block_size {
        options = options.with_block_size(b)?;
    }
    if let Some(b) = request.basis_size {
        options = options.with_basis_size(b)?;
    }
    let modes = eigen::shift_invert_lanczos(stiffness.as_ref(), mass.as_ref(), &options)?;
    let eigen_s = t1.elapsed().as_secs_f64();

    let t2 = Instant::now();
    let reference_point_m = model
        .cyclic_symmetry
        .as_ref()
        .map_or([0.0; 3], |c| c.axis_point_m);
    let masses = modal_masses(&system, modes.vectors.as_ref(), reference_point_m);
    let classifications = classify_modes(&model, &system, &modes)?;
    let post_processing_s = t2.elapsed().as_secs_f64();

    let t3 = Instant::now();
    let static_displacement = if request.static_gravity {
        let load = system.gravity_load(model.gravity_m_s2);
        Some(eigen::static_solve(stiffness.as_ref(), &load).map_err(|e| {
            Error::analysis(format!(
                "static gravity solve failed ({e}); a free-floating structure has no static solution: keep its supports"
            ))
        })?)
    } else {
        None
    };
    let static_s = t3.elapsed().as_secs_f64();
    Ok(ModesAnalysis {
        model,
        system,
        modes,
        masses,
        classifications,
        static_displacement,
        reference_point_m,
        timings: Timings {
            assembly_s,
            eigen_s,
            post_processing_s,
            static_s,
        },
        excluded_groups: request.exclude_groups.clone(),
    })
}

pub(crate) fn node_indices(system: &System, ids: &[NodeId]) -> Result<Vec<usize>> {
    let map: std::collections::HashMap<NodeId, usize> = system
        .node_ids()
        .iter()
        .enumerate()
        .map(|(i, &id)| (id, i))
        .collect();
    ids.iter()
        .map(|id| {
            map.get(id)
                .copied()
                .ok_or_else(|| Error::parameter("nodes", format!("node {id} is not in the model")))
        })
        .collect()
}

/// The classification (torsion, nodal diameter, umbrella, local; rigid body below 0.01 Hz)
/// of every mode of `modes` by the ring of the model's cyclic symmetry; `None` when the model
/// declares no cyclic symmetry.
pub fn classify_modes(
    model: &Model,
    system: &System,
    modes: &ModeSet,
) -> Result<Option<Vec<Classification>>> {
    let Some(sym) = &model.cyclic_symmetry else {
        return Ok(None);
    };
    let set = model
        .node_set(&sym.node_set)
        .ok_or_else(|| Error::parameter("cyclic_symmetry.node_set", "names no node set"))?;
    let idx = node_indices(system, &set.nodes)?;
    let positions: Vec<[f64; 3]> = idx.iter().map(|&i| system.coordinates_m()[i]).collect();
    let ring = RingGeometry::new(sym, &positions)?;
    let frequencies = modes.frequencies_hz();
    Ok(Some(
        (0..modes.len())
            .map(|j| {
                let q = modes.vectors.col_as_slice(j);
                let tr: Vec<[f64; 3]> = idx
                    .iter()
                    .map(|&i| {
                        let u = system.dofs().node_values(i, q);
                        [u[0], u[1], u[2]]
                    })
                    .collect();
                let mut c = classify(&ring, &tr, max_translation(system, q));
                mark_rigid_body(&mut c, frequencies[j]);
                c
            })
            .collect(),
    ))
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::fe::enterprise::{EnterpriseConfig, generate};

    /// A small Enterprise-like wheel: 8 booms, 2 panels, coarse mesh, cyclic symmetry.
    pub(crate) fn small_wheel() -> Model {
        generate(&EnterpriseConfig::small()).unwrap()
    }

    #[test]
    fn bad_requests_are_errors() {
        let model = small_wheel();
        let e = modal_analysis(
            &model,
            &ModesRequest {
                parameters: vec![("nope".into(), 1.0)],
                ..ModesRequest::default()
            },
        )
        .unwrap_err();
        assert!(e.to_string().contains("nope"), "{e}");
        let e = modal_analysis(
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
