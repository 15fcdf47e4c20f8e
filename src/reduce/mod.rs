//! Model order reduction onto boundary nodes: Guyan static condensation and Craig-Bampton,
//! the reduction-error checks, supports in reduced coordinates, modal damping and the export
//! data of the reduced model.
//!
//! The path from an FE model to a reduced model for the ride simulator:
//!
//! 1. [`frame::Frame::prepare`] builds the *unsupported* structure: the model's support
//!    groups (the Enterprise `bearing`: the rigid coupling of the two remote points to the
//!    main beam and its springs) and the gondola masses are left out, so the frame floats
//!    freely and has six rigid-body modes; the boundary ([`boundary::Boundary`], by default
//!    the 20 gondola interface points and the 2 remote points: 132 DOF) is selected;
//! 2. [`guyan::guyan`] or [`craig_bampton::craig_bampton`] compute the transformation
//!    `T = [I 0; Psi Phi]` and the reduced `K_r = T^T K T`, `M_r = T^T M T`
//!    ([`Reduction`]);
//! 3. [`reduced_model::ReducedModel`] attaches the boundary description, the source model
//!    and optionally a modal damping matrix ([`damping`]); [`export`] turns it into the
//!    `enterprise-modal/reduced/v1` sidecar (the files are written by
//!    `crate::report::reduce`);
//! 4. supports and joints act on boundary DOFs only, so they are added *after* the
//!    reduction ([`supports`]): fixing the remote points gives the hub-fixed frame, a rigid
//!    coupling of the remote points to a bearing point with springs gives the main-beam
//!    model. Because `T` (constraint modes with the whole boundary held, fixed-interface modes
//!    with the boundary held) does not depend on what is attached to the boundary, reducing
//!    the free frame and attaching supports afterwards gives exactly the reduction of the
//!    supported frame;
//! 5. [`check`] measures the reduction error against the full model: natural frequencies of
//!    the free and the hub-fixed frame for Guyan and Craig-Bampton with several mode counts,
//!    and the static gravity deflection at the interface points.

pub mod boundary;
pub mod check;
pub mod craig_bampton;
pub mod damping;
pub mod export;
pub mod file;
pub mod frame;
pub mod guyan;
pub mod inertia;
pub mod partition;
mod projection;
pub mod reduced_model;
pub mod request;
pub mod ritz;
pub mod supports;
#[cfg(test)]
mod test_chains;

pub use boundary::{Boundary, BoundaryDof, BoundaryNode, DEFAULT_BOUNDARY};
pub use craig_bampton::{
    CraigBamptonOptions, FixedInterfaceSolver, craig_bampton, interface_coupling,
};
pub use frame::{Frame, FrameOptions};
pub use guyan::guyan;
pub use reduced_model::ReducedModel;
pub use ritz::{RitzOptions, RitzSummary, load_dependent_ritz};
pub use supports::{Support, SupportedModel};

use faer::Mat;
use faer::linalg::matmul::matmul;
use faer::{Accum, Par};
use serde::{Deserialize, Serialize};

use crate::eigen::LanczosOptions;
use crate::error::{Error, Result};

/// Lanczos options for the `count` lowest modes (the solver's default basis: it moves its
/// shift to the tight clusters of local boom modes of the Enterprise frame by itself).
pub(crate) fn lanczos_options(count: usize, tolerance: Option<f64>) -> Result<LanczosOptions> {
    let options = LanczosOptions::lowest(count)?;
    match tolerance {
        Some(t) => options.with_tolerance(t),
        None => Ok(options),
    }
}

/// The reduction method.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(tag = "method", rename_all = "kebab-case")]
pub enum Method {
    /// Static condensation only (the paper's choice).
    Guyan,
    /// Craig-Bampton with the `modes` lowest fixed-interface modes.
    CraigBampton {
        /// Number of fixed-interface modes.
        modes: usize,
    },
    /// Craig-Bampton with the `modes` fixed-interface modes, out of the lowest `candidates`,
    /// that couple most strongly to the boundary (largest effective interface mass, see
    /// [`craig_bampton`](mod@craig_bampton)).
    CraigBamptonCoupled {
        /// Number of fixed-interface modes kept.
        modes: usize,
        /// Number of lowest fixed-interface modes they are chosen from.
        candidates: usize,
    },
    /// Load-dependent Ritz vectors (block Krylov from the inertia loads of the lowest Guyan
    /// modes, see [`ritz`]), after the fixed-interface modes of a band if asked for.
    Ritz {
        /// Ritz vectors.
        vectors: usize,
        /// Fixed-interface modes of the band (0 without a band).
        band_modes: usize,
    },
}

impl Method {
    /// Number of modal DOFs.
    pub fn modal_dofs(self) -> usize {
        match self {
            Self::Guyan => 0,
            Self::CraigBampton { modes } | Self::CraigBamptonCoupled { modes, .. } => modes,
            Self::Ritz {
                vectors,
                band_modes,
            } => vectors + band_modes,
        }
    }

    /// `guyan`, `craig-bampton` or `ritz`.
    pub fn name(self) -> &'static str {
        match self {
            Self::Guyan => "guyan",
            Self::CraigBampton { .. } | Self::CraigBamptonCoupled { .. } => "craig-bampton",
            Self::Ritz { .. } => "ritz",
        }
    }

    /// How the interior vectors were chosen: `none`, `lowest`, `interface_coupling` or
    /// `load_dependent`.
    pub fn selection(self) -> &'static str {
        match self {
            Self::Guyan => "none",
            Self::CraigBampton { .. } => "lowest",
            Self::CraigBamptonCoupled { .. } => "interface_coupling",
            Self::Ritz { .. } => "load_dependent",
        }
    }

    /// The same method with `modes` fixed-interface modes (0 gives Guyan; a Ritz method
    /// becomes Craig-Bampton with the lowest modes).
    pub fn with_modes(self, modes: usize) -> Self {
        match (self, modes) {
            (_, 0) => Self::Guyan,
            (Self::CraigBamptonCoupled { candidates, .. }, m) => Self::CraigBamptonCoupled {
                modes: m,
                candidates,
            },
            (_, m) => Self::CraigBampton { modes: m },
        }
    }

    /// Human label: `Guyan`, `Craig-Bampton (20 modes)` or `Craig-Bampton (20 of 200 modes
    /// by interface coupling)`.
    pub fn label(self) -> String {
        match self {
            Self::Guyan => "Guyan".into(),
            Self::CraigBampton { modes } => format!("Craig-Bampton ({modes} modes)"),
            Self::CraigBamptonCoupled { modes, candidates } => {
                format!("Craig-Bampton ({modes} of {candidates} modes by interface coupling)")
            }
            Self::Ritz {
                vectors,
                band_modes: 0,
            } => format!("Load-dependent Ritz ({vectors} vectors)"),
            Self::Ritz {
                vectors,
                band_modes,
            } => format!("Load-dependent Ritz ({vectors} vectors + {band_modes} band modes)"),
        }
    }
}

/// How accurately a reduction was computed.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Diagnostics {
    /// Relative residual of the constraint-mode solve (see
    /// [`guyan::ConstraintModes::residual`]).
    pub constraint_residual: f64,
    /// Largest pivot ratio of the factorisation of `K_ii`.
    pub interior_pivot_ratio: f64,
    /// Largest backward error of the fixed-interface modes (0 without modes).
    pub fixed_interface_residual: f64,
    /// Things the user should know.
    pub notes: Vec<String>,
}

/// A reduced model in matrix form: `u = T [u_b; q]`.
#[derive(Debug, Clone)]
pub struct Reduction {
    /// The method.
    pub method: Method,
    /// Equation numbers (in the source system) of the boundary DOFs, in reduced row order.
    pub boundary_equations: Vec<usize>,
    /// `T`, `n x (n_b + m)`, rows in the source system's equation order: the first `n_b`
    /// columns are the constraint modes, the last `m` the mass-normalised fixed-interface
    /// modes.
    pub transformation: Mat<f64>,
    /// `K_r = T^T K T`, symmetric.
    pub stiffness: Mat<f64>,
    /// `M_r = T^T M T`, symmetric.
    pub mass: Mat<f64>,
    /// Eigenvalues `omega^2` (rad^2/s^2) of the fixed-interface modes kept, ascending.
    pub fixed_interface_eigenvalues: Vec<f64>,
    /// Accuracy of the computation.
    pub diagnostics: Diagnostics,
}

impl Reduction {
    /// Size of the reduced model, `n_b + m`.
    pub fn dim(&self) -> usize {
        self.stiffness.nrows()
    }

    /// Number of boundary DOFs.
    pub fn boundary_dofs(&self) -> usize {
        self.boundary_equations.len()
    }

    /// Number of modal DOFs.
    pub fn modal_dofs(&self) -> usize {
        self.dim() - self.boundary_dofs()
    }

    /// Natural frequencies of the fixed-interface modes kept, Hz.
    pub fn fixed_interface_frequencies_hz(&self) -> Vec<f64> {
        self.fixed_interface_eigenvalues
            .iter()
            .map(|&l| l.signum() * l.abs().sqrt() / (2.0 * std::f64::consts::PI))
            .collect()
    }

    /// The same reduction with only the first `modes` fixed-interface modes (the leading
    /// principal blocks of `K_r`, `M_r` and the first columns of `T`: exactly the
    /// Craig-Bampton reduction with those modes; `0` gives Guyan). The modal columns are in
    /// priority order (ascending frequency, or descending interface coupling), so the
    /// truncations are nested.
    pub fn truncated(&self, modes: usize) -> Result<Self> {
        if let Method::Ritz { .. } = self.method {
            if modes == self.modal_dofs() {
                return Ok(self.clone());
            }
            return Err(Error::parameter(
                "modes",
                "a load-dependent Ritz reduction cannot be truncated (its modal rows are \
                 rotated Ritz vectors); compute it with fewer vectors instead",
            ));
        }
        if modes > self.modal_dofs() {
            return Err(Error::parameter(
                "modes",
                format!(
                    "the reduction has {} fixed-interface modes, cannot keep {modes}",
                    self.modal_dofs()
                ),
            ));
        }
        let keep: Vec<usize> = (0..modes).collect();
        Ok(self.select_modes(&keep, self.method.with_modes(modes)))
    }

    /// The reduction with the modal columns `keep` (indices among the modal DOFs, in the
    /// order given).
    pub(crate) fn select_modes(&self, keep: &[usize], method: Method) -> Self {
        let nb = self.boundary_dofs();
        let columns: Vec<usize> = (0..nb).chain(keep.iter().map(|k| nb + k)).collect();
        let r = columns.len();
        let n = self.transformation.nrows();
        Self {
            method,
            boundary_equations: self.boundary_equations.clone(),
            transformation: Mat::from_fn(n, r, |i, j| self.transformation[(i, columns[j])]),
            stiffness: Mat::from_fn(r, r, |i, j| self.stiffness[(columns[i], columns[j])]),
            mass: Mat::from_fn(r, r, |i, j| self.mass[(columns[i], columns[j])]),
            fixed_interface_eigenvalues: keep
                .iter()
                .map(|&k| self.fixed_interface_eigenvalues[k])
                .collect(),
            diagnostics: self.diagnostics.clone(),
        }
    }

    /// The consistently reduced load `T^T f` for a load `f` on the source system's equations.
    pub fn reduce_load(&self, load: &[f64]) -> Result<Vec<f64>> {
        let n = self.transformation.nrows();
        if load.len() != n {
            return Err(Error::parameter(
                "load",
                format!("has {} entries, the system has {n} equations", load.len()),
            ));
        }
        let f = faer::MatRef::from_column_major_slice(load, n, 1);
        let mut out = Mat::<f64>::zeros(self.dim(), 1);
        matmul(
            out.as_mut(),
            Accum::Replace,
            self.transformation.transpose(),
            f,
            1.0,
            Par::Seq,
        );
        Ok(out.col_as_slice(0).to_vec())
    }

    /// The source system's equation vector `T x` for reduced coordinates `x`.
    pub fn expand(&self, reduced: &[f64]) -> Result<Vec<f64>> {
        if reduced.len() != self.dim() {
            return Err(Error::parameter(
                "reduced vector",
                format!(
                    "has {} entries, the reduced model has {}",
                    reduced.len(),
                    self.dim()
                ),
            ));
        }
        let x = faer::MatRef::from_column_major_slice(reduced, reduced.len(), 1);
        let mut out = Mat::<f64>::zeros(self.transformation.nrows(), 1);
        matmul(
            out.as_mut(),
            Accum::Replace,
            self.transformation.as_ref(),
            x,
            1.0,
            Par::Seq,
        );
        Ok(out.col_as_slice(0).to_vec())
    }
}
