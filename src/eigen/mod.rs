//! Linear solvers for the FE model: sparse factorisation of `K - sigma M`, the shift-invert
//! block Lanczos eigen solver with a Sturm check, a dense solver for small models, and static
//! solves.
//!
//! All matrices are `faer::sparse::SparseColMat<usize, f64>`, square and symmetric with both
//! triangles stored, after the boundary conditions have been applied by elimination. The mass
//! matrix may be positive semi-definite (massless degrees of freedom); the stiffness may be
//! singular (a free-floating structure has six rigid-body modes), in which case the eigen
//! solvers still work (use a negative shift, the default) but a static solve refuses.
//!
//! - [`shift_invert_lanczos`] / [`ShiftInvertSolver`]: the lowest `N` modes above a shift, or
//!   all modes in a frequency band, with residuals and a Sturm-sequence check
//!   ([`lanczos`]);
//! - [`dense_eigen`]: every mode of a small model, for cross-checks ([`dense`]);
//! - [`static_solve()`] / [`StaticSolver`]: `K u = f` ([module](mod@static_solve));
//! - [`SymmetricFactor`]: the shared planned LDL^T factorisation with inertia ([`factor`]);
//! - [`modal_analysis()`]: the modal analysis of a model (assembly, solve, effective masses,
//!   classification, static gravity deflection) that `modes` reports
//!   ([module](mod@modal_analysis)), and its summary, the data of `modes.json`
//!   ([`modal_summary`]).
//!
//! Eigenvalues are `omega^2` in rad^2/s^2 when `K` is in N/m and `M` in kg (any consistent
//! unit system works; the frequency conversion assumes seconds).

pub mod dense;
pub mod factor;
pub mod lanczos;
pub mod matrix_market;
pub mod modal_analysis;
pub mod modal_summary;
pub mod pencil;
pub mod static_solve;

pub use dense::{dense_eigen, dense_eigen_matrices};
pub use factor::{FactorInfo, Inertia, SymmetricFactor, union_pattern};
pub use lanczos::{LanczosOptions, ShiftInvertSolver, SolveStats, Target, shift_invert_lanczos};
pub use modal_analysis::{ModesAnalysis, ModesRequest, ModesTarget, modal_analysis};
pub use pencil::{AsSparse, SparseMatrix};
pub use static_solve::{StaticSolver, static_solve};

use faer::Mat;

/// Eigenpairs of `K phi = lambda M phi`.
#[derive(Debug, Clone)]
pub struct ModeSet {
    /// Eigenvalues `lambda = omega^2` in rad^2/s^2, ascending.
    pub eigenvalues: Vec<f64>,
    /// Mode shapes as the columns of an `n x k` matrix, mass-normalised: `Phi^T M Phi = I`.
    /// The sign of each column is arbitrary (fixed here so that its largest entry is positive).
    pub vectors: Mat<f64>,
    /// Backward error of each pair, `||K phi - lambda M phi||_2 / ((||K||_1 + |lambda|
    /// ||M||_1) ||phi||_2)` (see [`pencil::backward_error`]); of order `1e-15` for a fully
    /// converged pair.
    pub residuals: Vec<f64>,
    /// The Sturm-sequence check of the sparse solver (none for the dense solver, which returns
    /// every mode).
    pub sturm: Option<SturmCheck>,
    /// The shift actually used (rad^2/s^2), if a shift-invert method was used.
    pub shift: Option<f64>,
    /// Things the caller should know (a perturbed shift, condensed massless DOFs, ...).
    pub notes: Vec<String>,
    /// Work counters of the solver (zero for the dense solver).
    pub stats: SolveStats,
}

impl ModeSet {
    /// The pairs of a direct solve: no Sturm check, no shift, no work counters.
    pub(crate) fn of_pairs(
        eigenvalues: Vec<f64>,
        vectors: Mat<f64>,
        residuals: Vec<f64>,
        notes: Vec<String>,
    ) -> Self {
        Self {
            eigenvalues,
            vectors,
            residuals,
            sturm: None,
            shift: None,
            notes,
            stats: SolveStats::default(),
        }
    }

    /// Number of modes.
    pub fn len(&self) -> usize {
        self.eigenvalues.len()
    }

    /// Whether there are no modes.
    pub fn is_empty(&self) -> bool {
        self.eigenvalues.is_empty()
    }

    /// Natural frequencies `sqrt(lambda) / (2 pi)` in Hz. A negative eigenvalue (an unstable
    /// mode, or a rigid-body mode whose eigenvalue is rounding noise below zero) gives
    /// `-sqrt(-lambda) / (2 pi)`, so that it is visible instead of silently clamped to zero.
    pub fn frequencies_hz(&self) -> Vec<f64> {
        self.eigenvalues
            .iter()
            .map(|&l| l.signum() * l.abs().sqrt() / (2.0 * std::f64::consts::PI))
            .collect()
    }

    /// Largest residual (backward error) over the modes (0 for an empty set).
    pub fn max_residual(&self) -> f64 {
        self.residuals.iter().fold(0.0, |a: f64, &r| a.max(r))
    }
}

/// Result of a Sturm-sequence check: the inertia of `LDL^T = K - sigma M` at two shifts
/// bracketing the returned modes counts the eigenvalues between them, independently of the
/// Lanczos iteration, and so detects missed modes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SturmCheck {
    /// Lower shift (rad^2/s^2): the Lanczos shift, below every returned eigenvalue.
    pub lower_shift: f64,
    /// Eigenvalues below `lower_shift` (negative pivots at the lower shift).
    pub below_lower_shift: usize,
    /// Upper shift (rad^2/s^2): slightly above the highest returned eigenvalue, or the band's
    /// upper limit.
    pub upper_shift: f64,
    /// Eigenvalues below `upper_shift` (negative pivots at the upper shift).
    pub below_upper_shift: usize,
    /// Modes returned.
    pub returned: usize,
    /// Further converged eigenvalues the solver found in `[highest returned, upper_shift)`
    /// but did not return (the rest of a degenerate cluster cut by the requested count).
    pub known_beyond: usize,
}

impl SturmCheck {
    /// Eigenvalues between the shifts according to the factorisation.
    pub fn counted(&self) -> usize {
        self.below_upper_shift
            .saturating_sub(self.below_lower_shift)
    }

    /// Eigenvalues between the shifts that the solver did not find (0 if it found them all).
    pub fn missed(&self) -> usize {
        self.counted()
            .saturating_sub(self.returned + self.known_beyond)
    }

    /// Whether the count matches: no mode below the highest returned one was missed.
    pub fn passed(&self) -> bool {
        self.counted() == self.returned + self.known_beyond
    }
}

/// Makes the largest-magnitude entry of each column positive (a deterministic sign
/// convention for mode shapes).
pub(crate) fn normalise_signs(vectors: &mut Mat<f64>) {
    for c in 0..vectors.ncols() {
        let col = vectors.col_as_slice(c);
        let mut best = 0.0_f64;
        for &v in col {
            if v.abs() > best.abs() {
                best = v;
            }
        }
        if best < 0.0 {
            for v in vectors.col_as_slice_mut(c) {
                *v = -*v;
            }
        }
    }
}
