//! The update objective: weighted relative frequency residuals plus `1 - MAC` residuals of the
//! paired modes, as a function of the unbounded optimiser variables.
//!
//! ```text
//! r_f(t) = sqrt(w_f,t) (f_model - f_t) / f_t              every target t
//! r_m(t) = sqrt(w_m,t) (1 - MAC_t)                          targets with a shape and w_m > 0
//! J(u)   = sum r_f^2 + sum r_m^2
//! ```
//!
//! (the usual weighted least-squares form of sensitivity-based updating; Friswell &
//! Mottershead 1995, ch. 9). `MAC_t` is the subspace MAC of the target against its paired
//! mode's cluster ([`super::mac`]). The pairing is redone at every evaluation
//! ([`super::pairing`]). An unpaired target contributes the constant residuals
//! `sqrt(w_f) max_frequency_error` and `sqrt(w_m)`: the largest error an accepted pair could
//! have, so losing a pair never lowers the cost, and with zero derivative.
//!
//! The objective knows nothing about optimisers: it maps `u` to residuals, cost and analytic
//! derivatives, and caches the last evaluations (`&self` methods with interior mutability, as
//! argmin's problem traits require). The Jacobian reuses the eigenvectors of the evaluation at
//! the same point, so a Levenberg-Marquardt step costs one eigen solve.

use std::cell::{Cell, RefCell};
use std::rc::Rc;

use serde::Serialize;

use crate::error::{Error, Result};

use super::evaluate::{ModalState, ModelEvaluator};
use super::mac::subspace_fit;
use super::pairing::{ModelModes, Pairing, PairingOptions, known, masked, pair_modes};
use super::parametrisation::Parametrisation;
use super::sensitivity::{frequency_derivative, mode_sensitivities};
use super::targets::Target;

/// What one residual measures.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ResidualKind {
    /// Relative frequency error.
    Frequency,
    /// `1 - MAC`.
    Mac,
}

/// One entry of the residual vector.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ResidualInfo {
    /// Target index.
    pub target: usize,
    /// Kind.
    pub kind: ResidualKind,
    /// `sqrt(weight)`.
    pub sqrt_weight: f64,
}

/// The model, targets and pairing at one point.
#[derive(Debug, Clone)]
pub struct Evaluation {
    /// Unbounded optimiser variables.
    pub u: Vec<f64>,
    /// Physical parameter values.
    pub parameters: Vec<f64>,
    /// The modes.
    pub modal: ModalState,
    /// The pairing with the targets.
    pub pairing: Pairing,
    /// Weighted residuals (layout: [`UpdateObjective::residual_layout`]).
    pub residuals: Vec<f64>,
    /// Sum of squared residuals.
    pub cost: f64,
}

/// One evaluation in the log.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct EvaluationRecord {
    /// Physical parameter values.
    pub parameters: Vec<f64>,
    /// Cost.
    pub cost: f64,
}

/// The objective of an update job.
pub struct UpdateObjective {
    evaluator: RefCell<ModelEvaluator>,
    parametrisation: Parametrisation,
    targets: Vec<Target>,
    pairing: PairingOptions,
    layout: Vec<ResidualInfo>,
    cache: RefCell<Vec<Rc<Evaluation>>>,
    log: RefCell<Vec<EvaluationRecord>>,
    failures: RefCell<Vec<FailedEvaluation>>,
    counter: Rc<Cell<usize>>,
}

/// A trial point where the model could not be evaluated (the eigen solver failed, a Sturm
/// check found a missed mode). The optimisers treat such points as infinitely bad and step
/// back; the report lists them.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FailedEvaluation {
    /// Physical parameter values.
    pub parameters: Vec<f64>,
    /// What went wrong.
    pub message: String,
}

impl std::fmt::Debug for UpdateObjective {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("UpdateObjective")
            .field("parameters", &self.parametrisation.names())
            .field("targets", &self.targets.len())
            .finish()
    }
}

const CACHE_SIZE: usize = 3;

impl UpdateObjective {
    /// Combines an evaluator (planned for the parametrisation's names, in order) with the
    /// targets.
    pub fn new(
        evaluator: ModelEvaluator,
        parametrisation: Parametrisation,
        targets: Vec<Target>,
        pairing: PairingOptions,
    ) -> Result<Self> {
        pairing.validate()?;
        if targets.is_empty() {
            return Err(Error::parameter("targets", "the job has no targets"));
        }
        if evaluator.names() != parametrisation.names().as_slice() {
            return Err(Error::parameter(
                "parameters",
                "the evaluator and the parametrisation list different parameters",
            ));
        }
        let sensors = evaluator.observation().len();
        let mut layout = Vec::new();
        for (t, target) in targets.iter().enumerate() {
            let valid = |w: f64| w.is_finite() && w >= 0.0;
            if !(valid(target.frequency_weight) && valid(target.mac_weight)) {
                return Err(Error::parameter(
                    format!("targets[{t}].weight"),
                    "weights must be finite and >= 0",
                ));
            }
            if let Some(s) = &target.shape
                && s.len() != sensors
            {
                return Err(Error::parameter(
                    format!("targets[{t}].shape"),
                    format!("has {} entries, the job maps {sensors} sensors", s.len()),
                ));
            }
            layout.push(ResidualInfo {
                target: t,
                kind: ResidualKind::Frequency,
                sqrt_weight: target.frequency_weight.sqrt(),
            });
        }
        for (t, target) in targets.iter().enumerate() {
            if target.has_shape() && target.mac_weight > 0.0 {
                layout.push(ResidualInfo {
                    target: t,
                    kind: ResidualKind::Mac,
                    sqrt_weight: target.mac_weight.sqrt(),
                });
            }
        }
        Ok(Self {
            evaluator: RefCell::new(evaluator),
            parametrisation,
            targets,
            pairing,
            layout,
            cache: RefCell::new(Vec::new()),
            log: RefCell::new(Vec::new()),
            failures: RefCell::new(Vec::new()),
            counter: Rc::new(Cell::new(0)),
        })
    }

    /// The parametrisation.
    pub fn parametrisation(&self) -> &Parametrisation {
        &self.parametrisation
    }

    /// The targets.
    pub fn targets(&self) -> &[Target] {
        &self.targets
    }

    /// The pairing options.
    pub fn pairing_options(&self) -> &PairingOptions {
        &self.pairing
    }

    /// What each residual is.
    pub fn residual_layout(&self) -> &[ResidualInfo] {
        &self.layout
    }

    /// Eigen solves so far.
    pub fn evaluations(&self) -> usize {
        self.counter.get()
    }

    /// Trial points that could not be evaluated.
    pub fn failures(&self) -> Vec<FailedEvaluation> {
        self.failures.borrow().clone()
    }

    /// A shared handle on the eigen-solve counter (for observers).
    pub fn evaluation_counter(&self) -> Rc<Cell<usize>> {
        Rc::clone(&self.counter)
    }

    /// Every evaluation so far (parameters and cost).
    pub fn log(&self) -> Vec<EvaluationRecord> {
        self.log.borrow().clone()
    }

    /// Runs `f` with the evaluator (for reports: the system, the observation).
    pub fn with_evaluator<R>(&self, f: impl FnOnce(&ModelEvaluator) -> R) -> R {
        f(&self.evaluator.borrow())
    }

    /// Evaluates at unbounded variables `u` (cached).
    pub fn evaluate(&self, u: &[f64]) -> Result<Rc<Evaluation>> {
        if let Some(e) = self.cache.borrow().iter().find(|e| e.u == u) {
            return Ok(Rc::clone(e));
        }
        if u.iter().any(|x| !x.is_finite()) {
            return Err(Error::analysis(format!(
                "the optimiser produced non-finite variables {u:?}"
            )));
        }
        let p = self.parametrisation.to_physical(u);
        self.counter.set(self.counter.get() + 1);
        let modal = match self.evaluator.borrow_mut().evaluate(&p) {
            Ok(m) => m,
            Err(e) => {
                self.failures.borrow_mut().push(FailedEvaluation {
                    parameters: p,
                    message: e.to_string(),
                });
                return Err(e);
            }
        };
        let pairing = pair_modes(
            &self.targets,
            &ModelModes {
                frequencies_hz: &modal.frequencies_hz,
                sensor_shapes: &modal.sensor_shapes,
                nodal_diameters: &modal.nodal_diameters,
                visibility: &modal.visibility,
            },
            &self.pairing,
        )?;
        let residuals: Vec<f64> = self
            .layout
            .iter()
            .map(|r| match (&pairing.pairs[r.target], r.kind) {
                (Some(pair), ResidualKind::Frequency) => r.sqrt_weight * pair.frequency_error,
                (Some(pair), ResidualKind::Mac) => r.sqrt_weight * (1.0 - pair.mac),
                (None, ResidualKind::Frequency) => r.sqrt_weight * self.pairing.max_frequency_error,
                (None, ResidualKind::Mac) => r.sqrt_weight,
            })
            .collect();
        let cost = residuals.iter().map(|r| r * r).sum();
        let e = Rc::new(Evaluation {
            u: u.to_vec(),
            parameters: p.clone(),
            modal,
            pairing,
            residuals,
            cost,
        });
        self.log.borrow_mut().push(EvaluationRecord {
            parameters: p,
            cost,
        });
        let mut cache = self.cache.borrow_mut();
        cache.push(Rc::clone(&e));
        if cache.len() > CACHE_SIZE {
            cache.remove(0);
        }
        Ok(e)
    }

    /// Evaluates at physical values (strictly inside the bounds).
    pub fn evaluate_physical(&self, p: &[f64]) -> Result<Rc<Evaluation>> {
        let u = self.parametrisation.to_unbounded(p)?;
        self.evaluate(&u)
    }

    /// `d r / d p` (physical parameters), `[residual][parameter]`, analytic.
    pub fn jacobian_physical(&self, e: &Evaluation) -> Vec<Vec<f64>> {
        let n_p = self.parametrisation.len();
        let mut jac = vec![vec![0.0; n_p]; self.layout.len()];
        let evaluator = self.evaluator.borrow();
        let derivs = evaluator.derivatives();
        let modes = &e.modal;
        // Sensitivities of every mode that some paired target uses, with shapes where a MAC
        // residual needs them (the whole cluster).
        let mut needed: Vec<(usize, bool)> = Vec::new();
        for r in &self.layout {
            let Some(pair) = &e.pairing.pairs[r.target] else {
                continue;
            };
            match r.kind {
                ResidualKind::Frequency => needed.push((pair.mode, false)),
                ResidualKind::Mac => needed.extend(pair.cluster.iter().map(|&j| (j, true))),
            }
        }
        let mut sens: Vec<Option<Vec<super::sensitivity::ModeSensitivity>>> =
            vec![None; modes.frequencies_hz.len()];
        for &(j, shapes) in &needed {
            let have_shapes = sens[j]
                .as_ref()
                .is_some_and(|s| s.iter().all(|x| x.sensor_shape.is_some()));
            if sens[j].is_some() && (have_shapes || !shapes) {
                continue;
            }
            let cluster = e
                .pairing
                .clusters
                .iter()
                .find(|c| c.contains(&j))
                .cloned()
                .unwrap_or_else(|| vec![j]);
            sens[j] = Some(mode_sensitivities(
                modes.modes.vectors.as_ref(),
                &modes.modes.eigenvalues,
                &modes.sensor_shapes,
                j,
                &cluster,
                derivs,
                shapes,
            ));
        }
        for (row, r) in jac.iter_mut().zip(&self.layout) {
            let Some(pair) = &e.pairing.pairs[r.target] else {
                continue;
            };
            let target = &self.targets[r.target];
            match r.kind {
                ResidualKind::Frequency => {
                    let Some(s) = &sens[pair.mode] else { continue };
                    let f = modes.frequencies_hz[pair.mode];
                    for (k, x) in row.iter_mut().enumerate() {
                        *x = r.sqrt_weight * frequency_derivative(s[k].eigenvalue, f)
                            / target.frequency_hz;
                    }
                }
                ResidualKind::Mac => {
                    let Some(shape) = &target.shape else { continue };
                    let tv = known(shape);
                    let cols: Vec<Vec<f64>> = pair
                        .cluster
                        .iter()
                        .map(|&j| masked(shape, &modes.sensor_shapes[j]))
                        .collect();
                    let basis: Vec<&[f64]> = cols.iter().map(|c| c.as_slice()).collect();
                    let fit = subspace_fit(&tv, &basis);
                    for (k, x) in row.iter_mut().enumerate() {
                        let dcols: Vec<Vec<f64>> = pair
                            .cluster
                            .iter()
                            .map(|&j| {
                                let d = sens[j]
                                    .as_ref()
                                    .and_then(|s| s[k].sensor_shape.clone())
                                    .unwrap_or_else(|| vec![0.0; shape.len()]);
                                masked(shape, &d)
                            })
                            .collect();
                        let dbasis: Vec<&[f64]> = dcols.iter().map(|c| c.as_slice()).collect();
                        *x = -r.sqrt_weight * fit.derivative(&dbasis);
                    }
                }
            }
        }
        jac
    }

    /// `d r / d u` at `u`, `[residual][parameter]`.
    pub fn jacobian(&self, u: &[f64]) -> Result<Vec<Vec<f64>>> {
        let e = self.evaluate(u)?;
        let jp = self.jacobian_physical(&e);
        let dp = self.parametrisation.dphysical_du(u);
        Ok(jp
            .into_iter()
            .map(|row| row.iter().zip(&dp).map(|(a, b)| a * b).collect())
            .collect())
    }

    /// Gradient of the cost `J = sum r^2` with respect to `u`: `2 J_u^T r`.
    pub fn gradient(&self, u: &[f64]) -> Result<Vec<f64>> {
        let e = self.evaluate(u)?;
        let jac = self.jacobian(u)?;
        let mut g = vec![0.0; u.len()];
        for (row, r) in jac.iter().zip(&e.residuals) {
            for (gi, jij) in g.iter_mut().zip(row) {
                *gi += 2.0 * jij * r;
            }
        }
        Ok(g)
    }

    /// `d r / d x` in scaled variables (see [`super::parametrisation`]), for
    /// identifiability.
    pub fn sensitivity_scaled(&self, e: &Evaluation) -> Vec<Vec<f64>> {
        let jp = self.jacobian_physical(e);
        let dp = self.parametrisation.dphysical_dscaled(&e.parameters);
        jp.into_iter()
            .map(|row| row.iter().zip(&dp).map(|(a, b)| a * b).collect())
            .collect()
    }
}
