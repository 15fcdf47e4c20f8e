//! The model side of an update: parameter values in, natural modes at the sensors out.
//!
//! Plan once, evaluate many (the faer pattern, see `src/eigen`): the [`System`] is assembled
//! once with its sparsity pattern and one value array per parameter; the
//! [`ShiftInvertSolver`] keeps the symbolic factorisation (ordering and factor structure) of
//! that pattern. Each evaluation only
//!
//! 1. sets the parameter values and refills the value arrays of `K` and `M` in place
//!    (`K = K_0 + sum_i p_i K_i`, no re-assembly),
//! 2. refactorises `K - sigma M` numerically and runs the block Lanczos for the few modes
//!    the targets need (a shift just below the band keeps that number small),
//! 3. observes the modes at the sensors and classifies their nodal diameters.
//!
//! The derivative matrices `dK/dp_i = K_i`, `dM/dp_i = M_i` are constant (every parameter
//! enters linearly) and are built once for the sensitivities.

use faer::sparse::SparseColMat;

use crate::eigen::{LanczosOptions, ModeSet, ShiftInvertSolver};
use crate::error::{Error, Result};
use crate::fe::modal::{RingGeometry, classify, max_translation};
use crate::fe::{Model, NodeId, System};

use super::sensors::{Observation, ResolvedSensor};

/// The modes of one evaluation.
#[derive(Debug, Clone)]
pub struct ModalState {
    /// Physical parameter values of the evaluation (job order).
    pub parameters: Vec<f64>,
    /// The eigen solution (mass-normalised vectors).
    pub modes: ModeSet,
    /// Natural frequencies, Hz.
    pub frequencies_hz: Vec<f64>,
    /// Sensor values of each mode, `[mode][sensor]`.
    pub sensor_shapes: Vec<Vec<f64>>,
    /// Nodal diameters of each mode (cyclic models; `None` otherwise or for local modes).
    pub nodal_diameters: Vec<Option<usize>>,
    /// Short labels (`bending n=1`), empty for non-cyclic models.
    pub labels: Vec<String>,
    /// How well the sensors see each mode: RMS sensor value over the mode's largest nodal
    /// translation (about 0.7 for a mode that moves the sensors as much as anything, 0 for a
    /// mode the sensors cannot see).
    pub visibility: Vec<f64>,
}

/// Derivatives of the matrices with respect to one tuned parameter.
#[derive(Debug, Clone)]
pub struct MatrixDerivative {
    /// `dK/dp`, if the stiffness depends on the parameter.
    pub stiffness: Option<SparseColMat<usize, f64>>,
    /// `dM/dp`, if the mass depends on the parameter.
    pub mass: Option<SparseColMat<usize, f64>>,
}

/// Mode computation options of an evaluator.
#[derive(Debug, Clone, PartialEq)]
pub struct ModeOptions {
    /// Number of modes to compute.
    pub count: usize,
    /// Shift in Hz: the modes returned are the lowest above it (0 = just below zero).
    pub shift_hz: f64,
    /// Run the Sturm-sequence check on every evaluation (one extra factorisation).
    pub sturm_check: bool,
}

struct Ring {
    geometry: RingGeometry,
    nodes: Vec<usize>,
}

/// Evaluates the model's modes for parameter values, reusing the assembly and the symbolic
/// factorisation.
pub struct ModelEvaluator {
    system: System,
    names: Vec<String>,
    solver: ShiftInvertSolver,
    lanczos: LanczosOptions,
    observation: Observation,
    ring: Option<Ring>,
    stiffness: SparseColMat<usize, f64>,
    mass: SparseColMat<usize, f64>,
    derivatives: Vec<MatrixDerivative>,
    evaluations: usize,
}

impl std::fmt::Debug for ModelEvaluator {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ModelEvaluator")
            .field("parameters", &self.names)
            .field("equations", &self.system.equation_count())
            .field("evaluations", &self.evaluations)
            .finish()
    }
}

impl ModelEvaluator {
    /// Plans the evaluator: `system` must have been built from `model` with finite values
    /// for every parameter in `names` (a parameter that was `inf` at build time has its DOFs
    /// eliminated and cannot be tuned).
    pub fn new(
        model: &Model,
        system: System,
        names: &[String],
        sensors: &[ResolvedSensor],
        options: &ModeOptions,
    ) -> Result<Self> {
        for name in names {
            let Some(p) = system.parameters().iter().find(|p| &p.name == name) else {
                return Err(Error::parameter(
                    format!("parameters.{name}"),
                    format!(
                        "no such model parameter; the model has: {}",
                        system
                            .parameters()
                            .iter()
                            .map(|p| p.name.as_str())
                            .collect::<Vec<_>>()
                            .join(", ")
                    ),
                ));
            };
            if p.rigid {
                return Err(Error::parameter(
                    format!("parameters.{name}"),
                    "was inf (rigid) when the system was built; give it a finite start value",
                ));
            }
        }
        let n = system.equation_count();
        if options.count == 0 || options.count > n {
            return Err(Error::parameter(
                "pairing.modes",
                format!(
                    "must be in 1..={n} (the model's equations), got {}",
                    options.count
                ),
            ));
        }
        if !(options.shift_hz.is_finite() && options.shift_hz >= 0.0) {
            return Err(Error::parameter(
                "pairing.shift_hz",
                format!("must be finite and >= 0 Hz, got {}", options.shift_hz),
            ));
        }
        let shift = if options.shift_hz == 0.0 {
            crate::eigen::lanczos::DEFAULT_SHIFT
        } else {
            (2.0 * std::f64::consts::PI * options.shift_hz).powi(2)
        };
        let lanczos = LanczosOptions::lowest(options.count)?
            .with_shift(shift)?
            .with_sturm_check(options.sturm_check);
        let stiffness = system.stiffness();
        let mass = system.mass();
        let solver = ShiftInvertSolver::new(system.pattern().as_ref())?;
        let observation = Observation::new(&system, sensors)?;
        let ring = match &model.cyclic_symmetry {
            Some(sym) => {
                let set = model.node_set(&sym.node_set).ok_or_else(|| {
                    Error::parameter("cyclic_symmetry.node_set", "names no node set")
                })?;
                let nodes: Vec<usize> = set
                    .nodes
                    .iter()
                    .map(|&id: &NodeId| {
                        system.node_index(id).ok_or_else(|| {
                            Error::parameter(
                                "cyclic_symmetry.node_set",
                                format!("node {id} unknown"),
                            )
                        })
                    })
                    .collect::<Result<_>>()?;
                let positions: Vec<[f64; 3]> =
                    nodes.iter().map(|&i| system.coordinates_m()[i]).collect();
                Some(Ring {
                    geometry: RingGeometry::new(sym, &positions)?,
                    nodes,
                })
            }
            None => None,
        };
        let mut derivatives = Vec::with_capacity(names.len());
        for name in names {
            let p = system
                .parameters()
                .iter()
                .find(|p| &p.name == name)
                .map(|p| (p.in_stiffness, p.in_mass))
                .unwrap_or((false, false));
            derivatives.push(MatrixDerivative {
                stiffness: if p.0 {
                    Some(system.stiffness_derivative(name)?)
                } else {
                    None
                },
                mass: if p.1 {
                    Some(system.mass_derivative(name)?)
                } else {
                    None
                },
            });
        }
        Ok(Self {
            system,
            names: names.to_vec(),
            solver,
            lanczos,
            observation,
            ring,
            stiffness,
            mass,
            derivatives,
            evaluations: 0,
        })
    }

    /// The assembled system (current parameter values).
    pub fn system(&self) -> &System {
        &self.system
    }

    /// Tuned parameter names.
    pub fn names(&self) -> &[String] {
        &self.names
    }

    /// Derivative matrices, one per tuned parameter.
    pub fn derivatives(&self) -> &[MatrixDerivative] {
        &self.derivatives
    }

    /// The sensor observation.
    pub fn observation(&self) -> &Observation {
        &self.observation
    }

    /// Number of evaluations (eigen solves) so far.
    pub fn evaluations(&self) -> usize {
        self.evaluations
    }

    /// Computes the modes for physical parameter values `p` (job order).
    pub fn evaluate(&mut self, p: &[f64]) -> Result<ModalState> {
        if p.len() != self.names.len() {
            return Err(Error::parameter(
                "parameters",
                format!("expected {} values, got {}", self.names.len(), p.len()),
            ));
        }
        for (name, &v) in self.names.iter().zip(p) {
            self.system.set_parameter(name, v)?;
        }
        // Refill the values on the fixed pattern: no allocation, no re-assembly.
        {
            let k = self.stiffness.val_mut();
            self.system.fill_stiffness(k);
        }
        {
            let m = self.mass.val_mut();
            self.system.fill_mass(m);
        }
        let modes =
            self.solver
                .solve(self.stiffness.as_ref(), self.mass.as_ref(), &self.lanczos)?;
        self.evaluations += 1;
        if let Some(s) = &modes.sturm
            && !s.passed()
        {
            return Err(Error::analysis(format!(
                "the eigen solver missed {} mode(s) between {:.4} and {:.4} Hz (Sturm check) at parameters {:?}",
                s.missed(),
                s.lower_shift.max(0.0).sqrt() / std::f64::consts::TAU,
                s.upper_shift.max(0.0).sqrt() / std::f64::consts::TAU,
                p
            )));
        }
        let frequencies_hz = modes.frequencies_hz();
        let sensor_shapes: Vec<Vec<f64>> = (0..modes.len())
            .map(|j| self.observation.observe_column(modes.vectors.as_ref(), j))
            .collect();
        let max_translations: Vec<f64> = (0..modes.len())
            .map(|j| max_translation(&self.system, modes.vectors.col_as_slice(j)))
            .collect();
        let visibility: Vec<f64> = sensor_shapes
            .iter()
            .zip(&max_translations)
            .map(|(a, &m)| {
                let rms = (a.iter().map(|x| x * x).sum::<f64>() / a.len().max(1) as f64).sqrt();
                if m > 0.0 { rms / m } else { 0.0 }
            })
            .collect();
        let (nodal_diameters, labels) = match &self.ring {
            Some(ring) => {
                let mut nds = Vec::with_capacity(modes.len());
                let mut labels = Vec::with_capacity(modes.len());
                for (j, &max_t) in max_translations.iter().enumerate() {
                    let q = modes.vectors.col_as_slice(j);
                    let translations: Vec<[f64; 3]> = ring
                        .nodes
                        .iter()
                        .map(|&n| {
                            let u = self.system.dofs().node_values(n, q);
                            [u[0], u[1], u[2]]
                        })
                        .collect();
                    let c = classify(&ring.geometry, &translations, max_t);
                    nds.push(match c.kind {
                        crate::fe::modal::ModeKind::Local => None,
                        _ => Some(c.nodal_diameters),
                    });
                    labels.push(c.label);
                }
                (nds, labels)
            }
            None => (vec![None; modes.len()], vec![String::new(); modes.len()]),
        };
        Ok(ModalState {
            parameters: p.to_vec(),
            modes,
            frequencies_hz,
            sensor_shapes,
            nodal_diameters,
            labels,
            visibility,
        })
    }
}
