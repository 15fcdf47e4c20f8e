//! Shift-invert block Lanczos for the lowest modes of `K phi = lambda M phi`.
//!
//! # Method
//! With a shift `sigma` and the factorisation `K - sigma M = L D L^T`, the operator
//! `Op = (K - sigma M)^{-1} M` is self-adjoint in the `M` inner product and has the same
//! eigenvectors as the pencil, with eigenvalues `theta = 1 / (lambda - sigma)`. The
//! eigenvalues just above `sigma` become the largest `theta`, which Lanczos finds first
//! (Ericsson & Ruhe, Math. Comp. 35, 1980; Grimes, Lewis & Simon, SIAM J. Matrix Anal. Appl.
//! 15, 1994, the method of MSC Nastran and ANSYS).
//!
//! The iteration builds an `M`-orthonormal basis `Q` of the block Krylov space of `Op` from a
//! random start block (block size `b`, default 4). A block method finds degenerate eigenvalues
//! of multiplicity up to `b` together; the Enterprise wheel's 20-fold cyclic symmetry produces
//! exact pairs. Every new block is orthogonalised twice against the basis (classical
//! Gram-Schmidt with a local pass and a full pass, "twice is enough": Giraud, Langou &
//! Rozloznik 2005), so orthogonality is kept to working precision and no spurious copies
//! appear. The Rayleigh quotient `T = Q^T M Op Q` is then block tridiagonal (plus the arrow
//! of a restart) and its eigenpairs give Ritz pairs whose residual norms follow from the last
//! coupling block without extra operator applications.
//!
//! When the basis reaches its maximum size the iteration restarts thickly (Wu & Simon,
//! SIAM J. Matrix Anal. Appl. 22, 2000): the best Ritz vectors are kept, together with the
//! coupling of the next block to them, and the iteration continues.
//!
//! Converged vectors are purified (`x = Op y / theta` formed from the Lanczos relation at no
//! cost, Ericsson 1986), which removes components in the null space of a singular mass
//! matrix, and a final Rayleigh-Ritz step on `(K, M)` makes them `M`-orthonormal and gives
//! Rayleigh-quotient eigenvalues.
//!
//! # Checks
//! - A shift on (or within rounding of) an eigenvalue makes `K - sigma M` singular; the shift
//!   is then moved slightly and a note says so.
//! - A Sturm-sequence check (inertia of `K - sigma M` at a second shift just above the
//!   highest returned eigenvalue) counts the eigenvalues between the shifts independently of
//!   the iteration; a mismatch means a missed mode and is reported in [`SturmCheck`].
//! - Band mode counts the modes in `[f_lo, f_hi]` by two Sturm checks first.
//!
//! # Reuse
//! [`ShiftInvertSolver`] keeps the symbolic analysis (ordering and structure of the factor);
//! each [`ShiftInvertSolver::solve`] refactorises numerically only, as the model-update loop
//! needs.

use faer::linalg::matmul::matmul;
use faer::sparse::{SymbolicSparseColMat, SymbolicSparseColMatRef};
use faer::{Accum, Mat, MatRef, Par, Side};

use crate::error::{Error, Result};

use super::dense::dense_eigen_matrices;
use super::factor::{FactorInfo, SymmetricFactor, union_pattern};
use super::pencil::{
    CompactSymmetric, SparseMatrix, SymmetryChecker, backward_error, check_pencil, norm_inf,
    sym_matmul,
};
use super::{ModeSet, SturmCheck, normalise_signs};

/// Default shift (rad^2/s^2): slightly negative so that rigid-body modes (`lambda = 0`) lie
/// above it and `K - sigma M` is positive definite for a positive semi-definite `K`.
/// `-1 rad^2/s^2` corresponds to 0.16 Hz "below zero"; for a structure whose first flexible
/// mode is far below 1 Hz, give a shift closer to zero.
pub const DEFAULT_SHIFT: f64 = -1.0;

/// Default convergence tolerance on the relative residual of the shift-inverted problem.
pub const DEFAULT_TOLERANCE: f64 = 1e-10;

/// Default block size.
pub const DEFAULT_BLOCK_SIZE: usize = 4;

/// Default maximum number of block steps (operator applications to a block).
pub const DEFAULT_MAX_ITERATIONS: usize = 1000;

/// Default relative margin of the Sturm check above the highest returned eigenvalue.
pub const DEFAULT_STURM_TOLERANCE: f64 = 1e-6;

/// Which modes to compute.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Target {
    /// The `count` lowest eigenvalues above the shift.
    Lowest {
        /// Number of modes.
        count: usize,
    },
    /// Every mode with natural frequency in `[low_hz, high_hz]`; the number is found from the
    /// inertia at both ends. `low_hz = 0` includes rigid-body modes.
    Band {
        /// Lower frequency limit in Hz (>= 0).
        low_hz: f64,
        /// Upper frequency limit in Hz (> `low_hz`).
        high_hz: f64,
    },
}

/// Options of [`shift_invert_lanczos`]. Build with [`LanczosOptions::lowest`] or
/// [`LanczosOptions::band`] and the validating `with_*` methods.
#[derive(Debug, Clone, PartialEq)]
pub struct LanczosOptions {
    target: Target,
    shift: f64,
    tolerance: f64,
    block_size: usize,
    max_iterations: usize,
    basis_size: Option<usize>,
    sturm_check: bool,
    sturm_tolerance: f64,
    seed: u64,
}

impl Default for LanczosOptions {
    /// The 10 lowest modes above [`DEFAULT_SHIFT`].
    fn default() -> Self {
        Self {
            target: Target::Lowest { count: 10 },
            shift: DEFAULT_SHIFT,
            tolerance: DEFAULT_TOLERANCE,
            block_size: DEFAULT_BLOCK_SIZE,
            max_iterations: DEFAULT_MAX_ITERATIONS,
            basis_size: None,
            sturm_check: true,
            sturm_tolerance: DEFAULT_STURM_TOLERANCE,
            seed: 0x5eed_1a2c_705e_0001,
        }
    }
}

impl LanczosOptions {
    /// The `count` lowest modes above the shift (`count >= 1`).
    pub fn lowest(count: usize) -> Result<Self> {
        if count == 0 {
            return Err(Error::parameter("count", "must be at least 1"));
        }
        Ok(Self {
            target: Target::Lowest { count },
            ..Self::default()
        })
    }

    /// Every mode with frequency in `[low_hz, high_hz]` Hz (`0 <= low_hz < high_hz`, finite).
    pub fn band(low_hz: f64, high_hz: f64) -> Result<Self> {
        if !(low_hz.is_finite() && low_hz >= 0.0) {
            return Err(Error::parameter(
                "band low frequency",
                format!("must be finite and >= 0 Hz, got {low_hz}"),
            ));
        }
        if !(high_hz.is_finite() && high_hz > low_hz) {
            return Err(Error::parameter(
                "band high frequency",
                format!("must be finite and above the low frequency {low_hz} Hz, got {high_hz}"),
            ));
        }
        Ok(Self {
            target: Target::Band { low_hz, high_hz },
            ..Self::default()
        })
    }

    /// The shift `sigma` in rad^2/s^2 (finite). Lowest-mode searches return the eigenvalues
    /// just above it. Band searches choose their own shifts and ignore it.
    pub fn with_shift(mut self, shift: f64) -> Result<Self> {
        if !shift.is_finite() {
            return Err(Error::parameter(
                "shift",
                format!("must be finite (rad^2/s^2), got {shift}"),
            ));
        }
        self.shift = shift;
        Ok(self)
    }

    /// Convergence tolerance on `||Op y - theta y||_M / |theta|`, in `[1e-15, 1e-2]`.
    pub fn with_tolerance(mut self, tolerance: f64) -> Result<Self> {
        if !(1e-15..=1e-2).contains(&tolerance) {
            return Err(Error::parameter(
                "tolerance",
                format!("must be in [1e-15, 1e-2], got {tolerance}"),
            ));
        }
        self.tolerance = tolerance;
        Ok(self)
    }

    /// Block size in `1..=16` (at least the largest multiplicity expected; 4 by default).
    pub fn with_block_size(mut self, block_size: usize) -> Result<Self> {
        if !(1..=16).contains(&block_size) {
            return Err(Error::parameter(
                "block size",
                format!("must be in 1..=16, got {block_size}"),
            ));
        }
        self.block_size = block_size;
        Ok(self)
    }

    /// Maximum number of block steps, `>= 1`.
    pub fn with_max_iterations(mut self, max_iterations: usize) -> Result<Self> {
        if max_iterations == 0 {
            return Err(Error::parameter("max iterations", "must be at least 1"));
        }
        self.max_iterations = max_iterations;
        Ok(self)
    }

    /// Maximum basis size before a thick restart; at least `count + 3 * block size` (checked
    /// when solving). The default is `max(2 count + 2 b, 8 b)`, capped at the dimension.
    pub fn with_basis_size(mut self, basis_size: usize) -> Result<Self> {
        if basis_size < 2 {
            return Err(Error::parameter("basis size", "must be at least 2"));
        }
        self.basis_size = Some(basis_size);
        Ok(self)
    }

    /// Whether to run the Sturm-sequence check (one extra numeric factorisation; on by
    /// default).
    pub fn with_sturm_check(mut self, on: bool) -> Self {
        self.sturm_check = on;
        self
    }

    /// Relative margin of the Sturm check's upper shift above the highest returned
    /// eigenvalue, in `[1e-12, 1e-2]`: eigenvalues within this margin count as found only if
    /// the solver converged them.
    pub fn with_sturm_tolerance(mut self, tolerance: f64) -> Result<Self> {
        if !(1e-12..=1e-2).contains(&tolerance) {
            return Err(Error::parameter(
                "sturm tolerance",
                format!("must be in [1e-12, 1e-2], got {tolerance}"),
            ));
        }
        self.sturm_tolerance = tolerance;
        Ok(self)
    }

    /// Seed of the random start block (results agree to the tolerance for any seed).
    pub fn with_seed(mut self, seed: u64) -> Self {
        self.seed = seed;
        self
    }

    /// The target.
    pub fn target(&self) -> Target {
        self.target
    }

    /// The shift in rad^2/s^2.
    pub fn shift(&self) -> f64 {
        self.shift
    }

    /// The tolerance.
    pub fn tolerance(&self) -> f64 {
        self.tolerance
    }

    /// The block size.
    pub fn block_size(&self) -> usize {
        self.block_size
    }
}

/// Work counters of one solve.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct SolveStats {
    /// Numeric factorisations (the main shift, moved shifts and Sturm checks).
    pub factorizations: usize,
    /// Block steps of the Lanczos iteration.
    pub block_steps: usize,
    /// Thick restarts.
    pub restarts: usize,
    /// Solves with the factor, counted per right-hand-side vector.
    pub solves: usize,
    /// Largest basis size used.
    pub basis_size: usize,
}

/// A shift-invert Lanczos solver planned for one sparsity pattern.
///
/// ```no_run
/// # use enterprise_modal::eigen::{LanczosOptions, ShiftInvertSolver};
/// # fn f(k: &faer::sparse::SparseColMat<usize, f64>, m: &faer::sparse::SparseColMat<usize, f64>)
/// # -> enterprise_modal::Result<()> {
/// let mut solver = ShiftInvertSolver::for_pencil(k.as_ref(), m.as_ref())?; // symbolic, once
/// let options = LanczosOptions::lowest(20)?;
/// for _ in 0..100 {
///     // ... update the values of k and m (same pattern) ...
///     let modes = solver.solve(k.as_ref(), m.as_ref(), &options)?; // numeric only
/// #   let _ = modes;
/// }
/// # Ok(()) }
/// ```
#[derive(Debug)]
pub struct ShiftInvertSolver {
    factor: SymmetricFactor,
    stiffness_check: SymmetryChecker,
    mass_check: SymmetryChecker,
    work: Workspace,
}

/// The Lanczos basis `Q` and `P = M Q`, kept between solves (the update loop solves
/// hundreds of times; reallocating and zeroing several MB each time is measurable).
#[derive(Debug)]
struct Workspace {
    q: Mat<f64>,
    p: Mat<f64>,
}

impl Default for Workspace {
    fn default() -> Self {
        Self {
            q: Mat::zeros(0, 0),
            p: Mat::zeros(0, 0),
        }
    }
}

impl Workspace {
    fn ensure(&mut self, n: usize, cols: usize) {
        if self.q.nrows() != n || self.q.ncols() < cols {
            self.q = Mat::zeros(n, cols);
            self.p = Mat::zeros(n, cols);
        }
    }
}

/// Largest block solved at once (scratch memory is sized for it).
const MAX_SOLVE_WIDTH: usize = 16;

impl ShiftInvertSolver {
    /// Plans the solver for matrices whose entries all lie in `pattern` (the union of the
    /// patterns of `K` and `M`, see [`union_pattern`]).
    pub fn new(pattern: SymbolicSparseColMatRef<'_, usize>) -> Result<Self> {
        Ok(Self {
            factor: SymmetricFactor::new(pattern, MAX_SOLVE_WIDTH)?,
            stiffness_check: SymmetryChecker::default(),
            mass_check: SymmetryChecker::default(),
            work: Workspace::default(),
        })
    }

    /// Plans the solver for the pattern of `stiffness ∪ mass`.
    pub fn for_pencil(stiffness: SparseMatrix<'_>, mass: SparseMatrix<'_>) -> Result<Self> {
        let pattern: SymbolicSparseColMat<usize> = union_pattern(stiffness, mass)?;
        Self::new(pattern.as_ref())
    }

    /// Dimension of the planned matrices.
    pub fn dim(&self) -> usize {
        self.factor.dim()
    }

    /// Number of stored entries of the factor.
    pub fn factor_len(&self) -> usize {
        self.factor.factor_len()
    }

    /// Computes the modes requested by `options` (numeric factorisations only).
    pub fn solve(
        &mut self,
        stiffness: SparseMatrix<'_>,
        mass: SparseMatrix<'_>,
        options: &LanczosOptions,
    ) -> Result<ModeSet> {
        self.stiffness_check.check("stiffness", stiffness)?;
        self.mass_check.check("mass", mass)?;
        let n = self.factor.dim();
        if mass.nrows() != stiffness.nrows() {
            return Err(Error::parameter(
                "mass",
                format!(
                    "is {0} x {0}, the stiffness is {1} x {1}",
                    mass.nrows(),
                    stiffness.nrows()
                ),
            ));
        }
        if stiffness.nrows() != n {
            return Err(Error::parameter(
                "stiffness",
                format!(
                    "is {0} x {0}, the solver was planned for {n} x {n}",
                    stiffness.nrows()
                ),
            ));
        }
        let mut run = Run {
            factor: &mut self.factor,
            work: &mut self.work,
            mass_compact: CompactSymmetric::from_symmetric(mass),
            stiffness,
            mass,
            options,
            notes: Vec::new(),
            stats: SolveStats::default(),
            norm_k: norm_inf(stiffness),
            norm_m: norm_inf(mass),
        };
        run.execute()
    }
}

impl ShiftInvertSolver {
    /// Sturm-sequence check of a list of eigenvalues (rad^2/s^2) claimed to be *all* the
    /// eigenvalues of `(stiffness, mass)` between `lower_shift` and the highest of them:
    /// factorises `K - sigma M` at `lower_shift` and just above the highest (relative margin
    /// `sturm_tolerance` of `options`) and compares the counts. Use it to verify modes from
    /// another source (a file, another solver) against the model.
    pub fn sturm_check(
        &mut self,
        stiffness: SparseMatrix<'_>,
        mass: SparseMatrix<'_>,
        lower_shift: f64,
        eigenvalues: &[f64],
        options: &LanczosOptions,
    ) -> Result<SturmCheck> {
        check_pencil(stiffness, mass)?;
        if !lower_shift.is_finite() {
            return Err(Error::parameter("lower shift", "must be finite"));
        }
        if let Some(l) = eigenvalues.iter().find(|l| l.is_nan() || **l < lower_shift) {
            return Err(Error::parameter(
                "eigenvalues",
                format!("{l} lies below the lower shift {lower_shift}"),
            ));
        }
        let mut run = Run {
            factor: &mut self.factor,
            work: &mut self.work,
            mass_compact: None,
            stiffness,
            mass,
            options,
            notes: Vec::new(),
            stats: SolveStats::default(),
            norm_k: norm_inf(stiffness),
            norm_m: norm_inf(mass),
        };
        let (lower, info) = run.factorize_moving(lower_shift, -1.0)?;
        run.sturm_above(lower, info.inertia.negative, eigenvalues, &[])
    }
}

/// Computes the modes requested by `options` (plans, factorises and iterates; see
/// [`ShiftInvertSolver`] to reuse the plan).
pub fn shift_invert_lanczos(
    stiffness: SparseMatrix<'_>,
    mass: SparseMatrix<'_>,
    options: &LanczosOptions,
) -> Result<ModeSet> {
    ShiftInvertSolver::for_pencil(stiffness, mass)?.solve(stiffness, mass, options)
}

/// One solve: the borrowed matrices, the factor and what has been noted so far.
struct Run<'a> {
    factor: &'a mut SymmetricFactor,
    work: &'a mut Workspace,
    /// Compact copy of the mass matrix for the many products with it (None if it does not
    /// fit 32-bit indices; the full matrix is used then).
    mass_compact: Option<CompactSymmetric>,
    stiffness: SparseMatrix<'a>,
    mass: SparseMatrix<'a>,
    options: &'a LanczosOptions,
    notes: Vec<String>,
    stats: SolveStats,
    norm_k: f64,
    norm_m: f64,
}

/// Pivot ratio above which a shifted matrix counts as singular (the shift is on an
/// eigenvalue). Stricter than the static-solve limit: a shift close to an eigenvalue is
/// harmless for shift-invert, only one exactly on it is not.
const SINGULAR_SHIFT_RATIO: f64 = 1e14;

/// The Lanczos result before the final Rayleigh-Ritz step.
struct RitzResult {
    /// Purified Ritz vectors of the wanted pairs (n x count).
    vectors: Mat<f64>,
    /// `M` times the vectors (from `P = M Q`, no extra products).
    mass_vectors: Mat<f64>,
    /// Converged eigenvalues `sigma + 1/theta` of pairs found but not wanted (for the Sturm
    /// check's `known_beyond`).
    extra_eigenvalues: Vec<f64>,
}

impl Run<'_> {
    /// `dst = M x`.
    fn mass_product(&self, dst: faer::MatMut<'_, f64>, x: MatRef<'_, f64>) {
        match &self.mass_compact {
            Some(m) => m.matmul(dst, x, 1.0, false),
            None => sym_matmul(dst, self.mass, x, 1.0, false),
        }
    }

    fn execute(&mut self) -> Result<ModeSet> {
        let n = self.factor.dim();
        match self.options.target {
            Target::Lowest { count } => {
                if count > n {
                    return Err(Error::parameter(
                        "count",
                        format!(
                            "must be at most the number of degrees of freedom ({n}), got {count}"
                        ),
                    ));
                }
                let (shift, info) = self.factorize_moving(self.options.shift, -1.0)?;
                let below = info.inertia.negative;
                let mut modes = self.lowest_above(shift, count)?;
                if self.options.sturm_check {
                    let check =
                        self.sturm_above(shift, below, &modes.set.eigenvalues, &modes.extra)?;
                    modes.set.sturm = Some(check);
                }
                Ok(self.finish(modes.set))
            }
            Target::Band { low_hz, high_hz } => {
                let to_lambda = |f: f64| (2.0 * std::f64::consts::PI * f).powi(2);
                let (upper, upper_info) = self.factorize_moving(to_lambda(high_hz), 1.0)?;
                let lower_request = if low_hz == 0.0 {
                    self.options.shift.min(DEFAULT_SHIFT)
                } else {
                    to_lambda(low_hz)
                };
                let (lower, lower_info) = self.factorize_moving(lower_request, -1.0)?;
                let count = upper_info
                    .inertia
                    .negative
                    .saturating_sub(lower_info.inertia.negative);
                let mut set = if count == 0 {
                    ModeSet {
                        eigenvalues: Vec::new(),
                        vectors: Mat::zeros(n, 0),
                        residuals: Vec::new(),
                        sturm: None,
                        shift: Some(lower),
                        notes: Vec::new(),
                        stats: SolveStats::default(),
                    }
                } else {
                    let modes = self.lowest_above(lower, count)?;
                    let mut set = modes.set;
                    // A mode above the band means one inside it was missed; keep the result
                    // honest and let the Sturm check report the miss.
                    let keep: Vec<usize> = (0..set.len())
                        .filter(|&j| set.eigenvalues[j] < upper)
                        .collect();
                    if keep.len() < set.len() {
                        set = select(set, &keep);
                    }
                    set
                };
                set.sturm = Some(SturmCheck {
                    lower_shift: lower,
                    below_lower_shift: lower_info.inertia.negative,
                    upper_shift: upper,
                    below_upper_shift: upper_info.inertia.negative,
                    returned: set.len(),
                    known_beyond: 0,
                });
                Ok(self.finish(set))
            }
        }
    }

    /// Sturm check of `eigenvalues` (ascending, all above `lower`, where `below_lower`
    /// eigenvalues lie below `lower`): factorises just above the highest one and compares the
    /// count. `extra` are further converged eigenvalues known to the caller.
    fn sturm_above(
        &mut self,
        lower: f64,
        below_lower: usize,
        eigenvalues: &[f64],
        extra: &[f64],
    ) -> Result<SturmCheck> {
        let top = eigenvalues.iter().copied().fold(lower, f64::max);
        let margin = self.options.sturm_tolerance
            * (top - lower).abs().max(top.abs()).max(f64::MIN_POSITIVE);
        let (upper, upper_info) = self.factorize_moving(top + margin, 1.0)?;
        let known_beyond = extra.iter().filter(|&&l| l >= top && l < upper).count();
        Ok(SturmCheck {
            lower_shift: lower,
            below_lower_shift: below_lower,
            upper_shift: upper,
            below_upper_shift: upper_info.inertia.negative,
            returned: eigenvalues
                .iter()
                .filter(|&&l| l >= lower && l < upper)
                .count(),
            known_beyond,
        })
    }

    fn finish(&mut self, mut set: ModeSet) -> ModeSet {
        set.notes.append(&mut self.notes);
        set.stats = self.stats;
        set
    }

    /// Factorises `K - sigma M`, moving `sigma` in `direction` (+1 up, -1 down) while it is
    /// singular. Returns the shift used and the factorisation summary.
    fn factorize_moving(&mut self, requested: f64, direction: f64) -> Result<(f64, FactorInfo)> {
        let mut shift = requested;
        // The step: relative to the shift, or (for a zero shift) to a small fraction of the
        // spectrum's scale ||K|| / ||M||.
        let scale = if self.norm_m > 0.0 {
            self.norm_k / self.norm_m
        } else {
            1.0
        };
        let mut step = if requested != 0.0 {
            1e-7 * requested.abs()
        } else {
            1e-10 * scale
        };
        for _attempt in 0..8 {
            let info = self
                .factor
                .factorize(self.stiffness, Some(self.mass), shift)?;
            self.stats.factorizations += 1;
            let singular = info.inertia.zero > 0
                || info.max_pivot_ratio.is_nan()
                || info.max_pivot_ratio > SINGULAR_SHIFT_RATIO;
            if !singular {
                if shift != requested {
                    self.notes.push(format!(
                        "K - sigma M was singular at sigma = {requested:e} rad^2/s^2 (an \
                         eigenvalue lies there); the shift was moved to {shift:e}"
                    ));
                }
                return Ok((shift, info));
            }
            shift += direction * step;
            step *= 100.0;
        }
        Err(Error::analysis(format!(
            "K - sigma M stays singular for shifts near {requested:e} rad^2/s^2: the stiffness \
             and mass matrices share a null space (a massless mechanism)"
        )))
    }

    /// The `count` lowest eigenpairs above `shift`, with the factor of `K - shift M` current.
    fn lowest_above(&mut self, shift: f64, count: usize) -> Result<Found> {
        let ritz = self.block_lanczos(shift, count)?;
        let mut set = self.rayleigh_ritz(ritz.vectors, ritz.mass_vectors)?;
        set.shift = Some(shift);
        Ok(Found {
            set,
            extra: ritz.extra_eigenvalues,
        })
    }

    /// `W = Op X = (K - sigma M)^{-1} M X`.
    fn apply(&mut self, x: MatRef<'_, f64>, mx: Option<MatRef<'_, f64>>) -> Result<Mat<f64>> {
        let mut w = match mx {
            Some(mx) => mx.to_owned(),
            None => {
                let mut w = Mat::<f64>::zeros(x.nrows(), x.ncols());
                self.mass_product(w.as_mut(), x);
                w
            }
        };
        self.factor.solve_in_place(w.as_mut())?;
        self.stats.solves += x.ncols();
        Ok(w)
    }

    fn block_lanczos(&mut self, shift: f64, count: usize) -> Result<RitzResult> {
        let mut work = std::mem::take(self.work);
        let result = self.block_lanczos_in(&mut work, shift, count);
        *self.work = work;
        result
    }

    fn block_lanczos_in(
        &mut self,
        work: &mut Workspace,
        shift: f64,
        count: usize,
    ) -> Result<RitzResult> {
        let n = self.factor.dim();
        let b = self.options.block_size.min(n);
        let default_basis = (2 * count + 2 * b).max(8 * b);
        let requested = self.options.basis_size.unwrap_or(default_basis);
        let m_max = requested.min(n);
        if m_max < n && m_max < count + 3 * b {
            return Err(Error::parameter(
                "basis size",
                format!(
                    "must be at least count + 3 * block size = {} (or the dimension {n}), got \
                     {requested}",
                    count + 3 * b
                ),
            ));
        }
        let tol = self.options.tolerance;
        let lock_tol = tol.min(LOCK_TOLERANCE);
        let cap = m_max + b;
        // Basis Q (M-orthonormal) and P = M Q. Columns 0..nl are locked Ritz vectors,
        // nl..m the active basis whose Rayleigh quotient is T[nl..m, nl..m]; the current block
        // is c..m and the next block (once computed) m..m + width.
        work.ensure(n, cap);
        let Workspace { q, p } = work;
        let (q, p): (&mut Mat<f64>, &mut Mat<f64>) = (q, p);
        let mut t = Mat::<f64>::zeros(cap, cap);
        let mut locked_theta: Vec<f64> = Vec::new();
        let mut lock_events = 0;
        let mut rng = SplitMix64::new(self.options.seed);

        // Start block: Op applied to random vectors, so it lies in the range of Op (no
        // components in the null space of a singular M).
        let start = Mat::from_fn(n, b, |_, _| rng.uniform());
        let w = self.apply(start.as_ref(), None)?;
        let (width, _r) = self.orthonormalize_block(w, q, p, 0, &vec![0.0; b], &mut rng)?;
        if width == 0 {
            return Err(Error::analysis(
                "the mass matrix annihilates every start vector (M = 0?)",
            ));
        }
        let mut nl = 0;
        let mut c = 0;
        let mut m = width;
        // Start of the previous block, for the local orthogonalisation pass.
        let mut prev = 0;
        let mut steps = 0;
        loop {
            steps += 1;
            self.stats.block_steps += 1;
            if steps > self.options.max_iterations {
                return Err(Error::analysis(format!(
                    "shift-invert Lanczos did not converge {count} modes within {} block steps \
                     (max iterations); raise it or the basis size",
                    self.options.max_iterations
                )));
            }
            self.stats.basis_size = self.stats.basis_size.max(m);
            let w_block = m - c;
            let mut w = self.apply(
                q.as_ref().subcols(c, w_block),
                Some(p.as_ref().subcols(c, w_block)),
            )?;
            // Local pass against the previous and current blocks (the three-term recurrence;
            // after a restart `prev` is the first active column and the pass covers the kept
            // Ritz vectors, which the new block couples to), then a full pass against the
            // whole basis including the locked vectors.
            let h1 = project_out(
                &mut w,
                q.as_ref().subcols(prev, m - prev),
                p.as_ref().subcols(prev, m - prev),
            );
            let h2 = project_out(&mut w, q.as_ref().subcols(0, m), p.as_ref().subcols(0, m));
            let coefficient = |i: usize, j: usize| {
                let local = if i >= prev { h1[(i - prev, j)] } else { 0.0 };
                h2[(i, j)] + local
            };
            // Diagonal block of T (symmetrised).
            for j in 0..w_block {
                for i in 0..w_block {
                    t[(c + i, c + j)] = coefficient(c + i, j);
                }
            }
            for j in 0..w_block {
                for i in 0..j {
                    let avg = 0.5 * (t[(c + i, c + j)] + t[(c + j, c + i)]);
                    t[(c + i, c + j)] = avg;
                    t[(c + j, c + i)] = avg;
                }
            }
            // Squared M-norms of the components removed so far (for the collapse test).
            let removed_sq: Vec<f64> = (0..w_block)
                .map(|j| (0..m).map(|i| coefficient(i, j).powi(2)).sum())
                .collect();
            // Next block Q[:, m..m + width] and the coupling R (width x w_block).
            let (width, r) = self.orthonormalize_block(w, q, p, m, &removed_sq, &mut rng)?;
            for j in 0..w_block {
                for i in 0..width {
                    t[(m + i, c + j)] = r[(i, j)];
                    t[(c + j, m + i)] = r[(i, j)];
                }
            }
            let exhausted = width == 0;

            // Ritz pairs of the active part T[nl..m, nl..m].
            let a = m - nl;
            let tm = t.as_ref().submatrix(nl, nl, a, a).to_owned();
            let evd = tm
                .self_adjoint_eigen(Side::Lower)
                .map_err(|e| Error::analysis(format!("Ritz eigen solve failed: {e:?}")))?;
            let s = evd.U();
            let theta: Vec<f64> = (0..a).map(|i| evd.S()[i]).collect();
            // Residual norms ||R S[c..m, i]||.
            let coupling_of = |i: usize| -> Vec<f64> {
                (0..width)
                    .map(|row| {
                        (0..w_block)
                            .map(|j| r[(row, j)] * s[(c - nl + j, i)])
                            .sum::<f64>()
                    })
                    .collect()
            };
            let resid: Vec<f64> = (0..a)
                .map(|i| {
                    if exhausted {
                        0.0
                    } else {
                        coupling_of(i).iter().map(|v| v * v).sum::<f64>().sqrt()
                    }
                })
                .collect();
            let converged = |i: usize| resid[i] <= tol * theta[i].abs();
            // Candidates: locked pairs and active Ritz pairs with positive theta (eigenvalues
            // above the shift), largest theta first.
            let mut order: Vec<Candidate> = locked_theta
                .iter()
                .enumerate()
                .map(|(i, &th)| Candidate::Locked(i, th))
                .chain(
                    (0..a)
                        .filter(|&i| theta[i] > 0.0)
                        .map(|i| Candidate::Active(i, theta[i])),
                )
                .collect();
            order.sort_by(|x, y| y.theta().total_cmp(&x.theta()));
            let is_converged = |cand: &Candidate| match *cand {
                Candidate::Locked(..) => true,
                Candidate::Active(i, _) => converged(i),
            };
            let done = order.len() >= count && order[..count].iter().all(is_converged);
            if done {
                let wanted = &order[..count];
                let extra: Vec<f64> = order[count..]
                    .iter()
                    .filter(|cand| is_converged(cand))
                    .map(|cand| shift + 1.0 / cand.theta())
                    .collect();
                // Active: Y = Q S_w, purified X = Y + Q_next (R S_last) / theta; locked:
                // the stored vectors.
                // Coefficients of all wanted vectors in [Q_act, Q_next]: locked vectors are
                // copied. M X follows from P = M Q with the same coefficients.
                let active: Vec<(usize, usize, f64)> = wanted
                    .iter()
                    .enumerate()
                    .filter_map(|(j, cand)| match *cand {
                        Candidate::Active(i, th) => Some((j, i, th)),
                        Candidate::Locked(..) => None,
                    })
                    .collect();
                let ka = active.len();
                let sw = Mat::from_fn(a, ka, |row, col| s[(row, active[col].1)]);
                let cw = Mat::from_fn(width, ka, |row, col| {
                    let (_, i, th) = active[col];
                    coupling_of(i)[row] / th
                });
                let combine = |basis: &Mat<f64>| -> Mat<f64> {
                    let mut y = Mat::<f64>::zeros(n, ka);
                    matmul(
                        y.as_mut(),
                        Accum::Replace,
                        basis.as_ref().subcols(nl, a),
                        sw.as_ref(),
                        1.0,
                        Par::Seq,
                    );
                    if !exhausted {
                        matmul(
                            y.as_mut(),
                            Accum::Add,
                            basis.as_ref().subcols(m, width),
                            cw.as_ref(),
                            1.0,
                            Par::Seq,
                        );
                    }
                    y
                };
                let (ya, pa) = (combine(q), combine(p));
                if ka == count {
                    // Only active pairs (the usual case): already in the wanted order.
                    return Ok(RitzResult {
                        vectors: ya,
                        mass_vectors: pa,
                        extra_eigenvalues: extra,
                    });
                }
                let mut x = Mat::<f64>::zeros(n, count);
                let mut mx = Mat::<f64>::zeros(n, count);
                for (col, &(j, _, _)) in active.iter().enumerate() {
                    x.col_as_slice_mut(j).copy_from_slice(ya.col_as_slice(col));
                    mx.col_as_slice_mut(j).copy_from_slice(pa.col_as_slice(col));
                }
                for (j, cand) in wanted.iter().enumerate() {
                    if let Candidate::Locked(i, _) = *cand {
                        x.col_as_slice_mut(j).copy_from_slice(q.col_as_slice(i));
                        mx.col_as_slice_mut(j).copy_from_slice(p.col_as_slice(i));
                    }
                }
                return Ok(RitzResult {
                    vectors: x,
                    mass_vectors: mx,
                    extra_eigenvalues: extra,
                });
            }
            if exhausted {
                let found = order.len();
                return Err(Error::analysis(format!(
                    "only {found} eigenvalues exist above the shift {shift:e} rad^2/s^2 \
                     (the Krylov space is exhausted), {count} were requested"
                )));
            }

            // Dominant locking: pairs whose theta exceeds the count-th wanted one by a
            // large factor (rigid-body modes just above a shift close to zero) make the
            // small eigenproblem of T graded, and its absolute rounding error eps * max theta
            // would limit the accuracy of the wanted small-theta vectors. Once all such pairs
            // are converged to `lock_tol`, lock them and restart the active iteration from
            // the remaining wanted Ritz vectors, so that the new T no longer contains them.
            let theta_ref = order
                .get(count.min(order.len()).saturating_sub(1))
                .map_or(0.0, Candidate::theta);
            let dominant: Vec<usize> = (0..a)
                .filter(|&i| theta_ref > 0.0 && theta[i] > DOMINANCE * theta_ref)
                .collect();
            let dominant_ready = !dominant.is_empty()
                && dominant
                    .iter()
                    .all(|&i| resid[i] <= lock_tol * theta[i].abs())
                && lock_events < MAX_LOCK_EVENTS
                && nl + dominant.len() + b <= m_max;
            if dominant_ready {
                lock_events += 1;
                // Locked vectors: Y_d = Q_act S_d.
                let sd = Mat::from_fn(a, dominant.len(), |row, j| s[(row, dominant[j])]);
                let mut yd = Mat::<f64>::zeros(n, dominant.len());
                let mut pd = Mat::<f64>::zeros(n, dominant.len());
                let q_act = q.as_ref().subcols(nl, a);
                let p_act = p.as_ref().subcols(nl, a);
                matmul(
                    yd.as_mut(),
                    Accum::Replace,
                    q_act,
                    sd.as_ref(),
                    1.0,
                    Par::Seq,
                );
                matmul(
                    pd.as_mut(),
                    Accum::Replace,
                    p_act,
                    sd.as_ref(),
                    1.0,
                    Par::Seq,
                );
                // New start block: sums of the remaining wanted Ritz vectors (grouped
                // round-robin into b columns) keep every wanted direction in the new
                // Krylov space.
                let rest: Vec<usize> = order
                    .iter()
                    .filter_map(|cand| match *cand {
                        Candidate::Active(i, _) if !dominant.contains(&i) => Some(i),
                        _ => None,
                    })
                    .take(count.max(b))
                    .collect();
                let groups = b.min(rest.len()).max(1);
                let sr = Mat::from_fn(a, groups, |row, g| {
                    rest.iter()
                        .enumerate()
                        .filter(|(k, _)| k % groups == g)
                        .map(|(_, &i)| s[(row, i)])
                        .sum::<f64>()
                });
                let mut start = Mat::<f64>::zeros(n, groups);
                matmul(
                    start.as_mut(),
                    Accum::Replace,
                    q_act,
                    sr.as_ref(),
                    1.0,
                    Par::Seq,
                );
                let d = dominant.len();
                q.as_mut().subcols_mut(nl, d).copy_from(&yd);
                p.as_mut().subcols_mut(nl, d).copy_from(&pd);
                for &i in &dominant {
                    locked_theta.push(theta[i]);
                }
                nl += d;
                for _pass in 0..2 {
                    project_out(
                        &mut start,
                        q.as_ref().subcols(0, nl),
                        p.as_ref().subcols(0, nl),
                    );
                }
                let (width, _) =
                    self.orthonormalize_block(start, q, p, nl, &vec![0.0; groups], &mut rng)?;
                if width == 0 {
                    return Err(Error::analysis(
                        "restart after locking found no new direction",
                    ));
                }
                t.fill(0.0);
                prev = nl;
                c = nl;
                m = nl + width;
                continue;
            }

            if m + width > m_max {
                // Thick restart: keep the locked vectors, the best active Ritz vectors and
                // the coupling of the new block to them.
                self.stats.restarts += 1;
                let hi = m_max - 2 * b;
                let l_keep = ((m + count) / 2).max(count + b).min(hi).max(count.min(hi));
                let active_keep = l_keep.saturating_sub(nl).min(a).max(1);
                // The largest theta first (the wanted ones).
                let mut order_all: Vec<usize> = (0..a).collect();
                order_all.sort_by(|&x, &y| theta[y].total_cmp(&theta[x]));
                let kept = &order_all[..active_keep];
                let sk = Mat::from_fn(a, active_keep, |row, j| s[(row, kept[j])]);
                let mut y = Mat::<f64>::zeros(n, active_keep);
                let mut py = Mat::<f64>::zeros(n, active_keep);
                let q_act = q.as_ref().subcols(nl, a);
                let p_act = p.as_ref().subcols(nl, a);
                matmul(
                    y.as_mut(),
                    Accum::Replace,
                    q_act,
                    sk.as_ref(),
                    1.0,
                    Par::Seq,
                );
                matmul(
                    py.as_mut(),
                    Accum::Replace,
                    p_act,
                    sk.as_ref(),
                    1.0,
                    Par::Seq,
                );
                let next_q = q.as_ref().subcols(m, width).to_owned();
                let next_p = p.as_ref().subcols(m, width).to_owned();
                q.as_mut().subcols_mut(nl, active_keep).copy_from(&y);
                p.as_mut().subcols_mut(nl, active_keep).copy_from(&py);
                let c_new = nl + active_keep;
                q.as_mut().subcols_mut(c_new, width).copy_from(&next_q);
                p.as_mut().subcols_mut(c_new, width).copy_from(&next_p);
                t.fill(0.0);
                for (j, &i) in kept.iter().enumerate() {
                    t[(nl + j, nl + j)] = theta[i];
                    let coupling = coupling_of(i);
                    for (row, &v) in coupling.iter().enumerate() {
                        t[(c_new + row, nl + j)] = v;
                        t[(nl + j, c_new + row)] = v;
                    }
                }
                prev = nl;
                c = c_new;
                m = c_new + width;
            } else {
                prev = c;
                c = m;
                m += width;
            }
        }
    }

    /// M-orthonormalises the columns of `w` against each other (the caller has already
    /// projected out `Q[:, 0..start]`), stores them in `Q[:, start..]` and `P = M Q`, and
    /// returns the number kept and the coefficient matrix `R` (kept x ncols(w)) with
    /// `W = Q_new R` up to dropped directions. `removed_sq[j]` is the squared M-norm of what
    /// the caller removed from column `j` (for the relative collapse test).
    ///
    /// `M W` is computed once for the block and updated alongside `W` during the
    /// Gram-Schmidt sweeps (recomputed for a column that lost most of its norm, where the
    /// update would carry cancellation error).
    ///
    /// A column whose norm collapses (the Krylov space became invariant in that direction) is
    /// replaced by `Op` applied to a random vector, orthogonalised against everything; if
    /// that also collapses, the space is exhausted and the column is dropped.
    fn orthonormalize_block(
        &mut self,
        mut w: Mat<f64>,
        q: &mut Mat<f64>,
        p: &mut Mat<f64>,
        start: usize,
        removed_sq: &[f64],
        rng: &mut SplitMix64,
    ) -> Result<(usize, Mat<f64>)> {
        let n = w.nrows();
        let bw = w.ncols();
        let mut r = Mat::<f64>::zeros(bw, bw);
        let mut mw = Mat::<f64>::zeros(n, bw);
        self.mass_product(mw.as_mut(), w.as_ref());
        let mut kept = 0;
        for jcol in 0..bw {
            let start_sq = dot(w.col_as_slice(jcol), mw.col_as_slice(jcol)).max(0.0);
            let norm0 = (start_sq + removed_sq[jcol]).sqrt();
            let mut coeffs = vec![0.0; kept];
            for _pass in 0..2 {
                for (k, coeff) in coeffs.iter_mut().enumerate() {
                    let c = dot(p.col_as_slice(start + k), w.col_as_slice(jcol));
                    *coeff += c;
                    axpy(w.col_as_slice_mut(jcol), -c, q.col_as_slice(start + k));
                    axpy(mw.col_as_slice_mut(jcol), -c, p.col_as_slice(start + k));
                }
            }
            let mut norm_sq = dot(w.col_as_slice(jcol), mw.col_as_slice(jcol));
            if norm_sq.is_nan() || norm_sq <= RECOMPUTE_RATIO * start_sq {
                // Nearly all of the column was removed: the updated M w would carry the
                // cancellation error eps * sqrt(start / norm); recompute it.
                let col = w.as_ref().subcols(jcol, 1);
                self.mass_product(mw.as_mut().subcols_mut(jcol, 1), col);
                norm_sq = dot(w.col_as_slice(jcol), mw.col_as_slice(jcol));
            }
            let norm = norm_sq.max(0.0).sqrt();
            let collapsed = norm.is_nan() || norm <= COLLAPSE * norm0 || norm == 0.0;
            for (k, &coeff) in coeffs.iter().enumerate() {
                r[(k, jcol)] = coeff;
            }
            if !collapsed {
                store_normalised(
                    q,
                    p,
                    start + kept,
                    w.col_as_slice(jcol),
                    mw.col_as_slice(jcol),
                    norm,
                );
                r[(kept, jcol)] = norm;
                kept += 1;
                continue;
            }
            // Replacement: Op * random, orthogonalised against the basis and the new columns.
            let random = Mat::from_fn(n, 1, |_, _| rng.uniform());
            let mut v = self.apply(random.as_ref(), None)?;
            let total = start + kept;
            let mut mv = Mat::<f64>::zeros(n, 1);
            self.mass_product(mv.as_mut(), v.as_ref());
            let v0 = dot(v.col_as_slice(0), mv.col_as_slice(0)).max(0.0).sqrt();
            for _pass in 0..2 {
                project_out(
                    &mut v,
                    q.as_ref().subcols(0, total),
                    p.as_ref().subcols(0, total),
                );
            }
            self.mass_product(mv.as_mut(), v.as_ref());
            let vn = dot(v.col_as_slice(0), mv.col_as_slice(0)).max(0.0).sqrt();
            if vn > COLLAPSE * v0 && vn > 0.0 {
                store_normalised(
                    q,
                    p,
                    start + kept,
                    v.col_as_slice(0),
                    mv.col_as_slice(0),
                    vn,
                );
                // The dropped column contributes nothing: R[kept, jcol] stays 0.
                kept += 1;
            }
        }
        let r = r.as_ref().subrows(0, kept).to_owned();
        Ok((kept, r))
    }

    /// Rayleigh-Ritz of `(K, M)` on the columns of `x` (with `mx = M x`); returns the mode set with
    /// Rayleigh-quotient eigenvalues, M-orthonormal vectors and backward errors.
    fn rayleigh_ritz(&mut self, x: Mat<f64>, mx: Mat<f64>) -> Result<ModeSet> {
        let n = x.nrows();
        let k = x.ncols();
        let mut kx = Mat::<f64>::zeros(n, k);
        sym_matmul(kx.as_mut(), self.stiffness, x.as_ref(), 1.0, false);
        let mut kr = Mat::<f64>::zeros(k, k);
        let mut mr = Mat::<f64>::zeros(k, k);
        matmul(
            kr.as_mut(),
            Accum::Replace,
            x.transpose(),
            kx.as_ref(),
            1.0,
            Par::Seq,
        );
        matmul(
            mr.as_mut(),
            Accum::Replace,
            x.transpose(),
            mx.as_ref(),
            1.0,
            Par::Seq,
        );
        let small = dense_eigen_matrices(kr.as_ref(), mr.as_ref())
            .map_err(|e| Error::analysis(format!("final Rayleigh-Ritz step failed: {e}")))?;
        if small.len() != k {
            return Err(Error::analysis(
                "final Rayleigh-Ritz step: the Ritz vectors are linearly dependent in the M norm",
            ));
        }
        let z = &small.vectors;
        let mut vectors = Mat::<f64>::zeros(n, k);
        matmul(
            vectors.as_mut(),
            Accum::Replace,
            x.as_ref(),
            z.as_ref(),
            1.0,
            Par::Seq,
        );
        let mut kv = Mat::<f64>::zeros(n, k);
        let mut mv = Mat::<f64>::zeros(n, k);
        matmul(
            kv.as_mut(),
            Accum::Replace,
            kx.as_ref(),
            z.as_ref(),
            1.0,
            Par::Seq,
        );
        matmul(
            mv.as_mut(),
            Accum::Replace,
            mx.as_ref(),
            z.as_ref(),
            1.0,
            Par::Seq,
        );
        let eigenvalues = small.eigenvalues.clone();
        let residuals: Vec<f64> = (0..k)
            .map(|j| {
                backward_error(
                    kv.col_as_slice(j),
                    mv.col_as_slice(j),
                    vectors.col_as_slice(j),
                    eigenvalues[j],
                    self.norm_k,
                    self.norm_m,
                )
            })
            .collect();
        normalise_signs(&mut vectors);
        Ok(ModeSet {
            eigenvalues,
            vectors,
            residuals,
            sturm: None,
            shift: None,
            notes: Vec::new(),
            stats: SolveStats::default(),
        })
    }
}

/// A lowest-mode result and the converged eigenvalues beyond it.
struct Found {
    set: ModeSet,
    extra: Vec<f64>,
}

/// A Ritz pair known to the iteration: locked (index into the locked vectors) or active
/// (index into the eigenpairs of the active T), with its theta.
#[derive(Debug, Clone, Copy)]
enum Candidate {
    Locked(usize, f64),
    Active(usize, f64),
}

impl Candidate {
    fn theta(&self) -> f64 {
        match *self {
            Self::Locked(_, t) | Self::Active(_, t) => t,
        }
    }
}

/// Ratio of theta above the count-th wanted one beyond which converged pairs are locked out
/// of the active iteration (see "dominant locking" in `block_lanczos`).
const DOMINANCE: f64 = 100.0;

/// Relative residual a pair must reach before it is locked.
const LOCK_TOLERANCE: f64 = 1e-13;

/// At most this many locking restarts per solve.
const MAX_LOCK_EVENTS: usize = 3;

/// Squared-norm ratio below which `M w` is recomputed after the Gram-Schmidt sweeps rather
/// than updated (the update loses `eps / sqrt(ratio)` relative accuracy: 1e-14 here).
const RECOMPUTE_RATIO: f64 = 1e-4;

/// Relative norm below which an orthogonalised column counts as collapsed.
const COLLAPSE: f64 = 1e-10;

/// Removes from `w` its M-components along `q` (with `p = M q`): `h = p^T w`, `w -= q h`.
/// Returns `h`.
fn project_out(w: &mut Mat<f64>, q: MatRef<'_, f64>, p: MatRef<'_, f64>) -> Mat<f64> {
    let mut h = Mat::<f64>::zeros(q.ncols(), w.ncols());
    if q.ncols() == 0 {
        return h;
    }
    matmul(
        h.as_mut(),
        Accum::Replace,
        p.transpose(),
        w.as_ref(),
        1.0,
        Par::Seq,
    );
    matmul(w.as_mut(), Accum::Add, q, h.as_ref(), -1.0, Par::Seq);
    h
}

/// Stores `x / norm` in `Q[:, col]` and `mx / norm` in `P[:, col]`.
fn store_normalised(
    q: &mut Mat<f64>,
    p: &mut Mat<f64>,
    col: usize,
    x: &[f64],
    mx: &[f64],
    norm: f64,
) {
    let inv = 1.0 / norm;
    for (dst, &v) in q.col_as_slice_mut(col).iter_mut().zip(x) {
        *dst = v * inv;
    }
    for (dst, &v) in p.col_as_slice_mut(col).iter_mut().zip(mx) {
        *dst = v * inv;
    }
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

fn axpy(y: &mut [f64], alpha: f64, x: &[f64]) {
    for (yi, xi) in y.iter_mut().zip(x) {
        *yi += alpha * xi;
    }
}

/// The modes of `set` at the indices `keep`.
fn select(set: ModeSet, keep: &[usize]) -> ModeSet {
    let n = set.vectors.nrows();
    let vectors = Mat::from_fn(n, keep.len(), |i, j| set.vectors[(i, keep[j])]);
    ModeSet {
        eigenvalues: keep.iter().map(|&j| set.eigenvalues[j]).collect(),
        vectors,
        residuals: keep.iter().map(|&j| set.residuals[j]).collect(),
        ..set
    }
}

/// SplitMix64 (Steele, Lea & Flood 2014): a small, fast, deterministic generator for the
/// random start vectors (no statistical quality is needed, only reproducibility).
struct SplitMix64(u64);

impl SplitMix64 {
    fn new(seed: u64) -> Self {
        Self(seed)
    }

    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }

    /// Uniform in [-1, 1).
    fn uniform(&mut self) -> f64 {
        (self.next() >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    }
}
