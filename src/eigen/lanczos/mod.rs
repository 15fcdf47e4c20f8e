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
//! SIAM J. Matrix Anal. Appl. 22, 2000): pairs converged to a strict tolerance are *locked*
//! (kept as fixed basis vectors the new blocks are orthogonalised against, no longer part of
//! `T`), the best other Ritz vectors are kept together with the coupling of the next block
//! to them, and the iteration continues. Dominant pairs (rigid-body modes just above a shift
//! near zero) are locked as soon as they converge, so that `T` is not graded.
//!
//! A tight cluster of nearly equal eigenvalues far from the shift (the Enterprise frame's 20
//! identical boom members: 20 eigenvalues within 2e-5 of each other) converges only once the
//! Krylov space resolves eigenvalues that close, far beyond any sensible basis. A run whose
//! convergence frontier stalls therefore ends early, and the next run is shifted just below
//! the frontier's Ritz value, with every pair found so far deflated (spectrum slicing, as in
//! Grimes, Lewis & Simon): there the cluster's thetas are large and well separated, and a few
//! block steps converge it (`driver.rs`). The Sturm counts of the shifts keep the result
//! honest.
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
//!   the iteration. Missed modes (an eigenvalue of multiplicity above the block size) start a
//!   deflated run from fresh random vectors with a block as wide as the number missed; a
//!   remaining mismatch is reported in [`SturmCheck`].
//! - Band mode counts the modes in `[f_lo, f_hi]` by two Sturm checks first.
//!
//! # Reuse
//! [`ShiftInvertSolver`] keeps the symbolic analysis (ordering and structure of the factor);
//! each [`ShiftInvertSolver::solve`] refactorises numerically only, as the model-update loop
//! needs.

mod driver;
mod krylov;
mod options;
mod rayleigh_ritz;
mod run;

pub use options::{LanczosOptions, Target, check_tolerance};

use faer::Mat;
use faer::MatRef;
use faer::sparse::{SymbolicSparseColMat, SymbolicSparseColMatRef};

use crate::error::{Error, Result};

use super::factor::{FactorInfo, SymmetricFactor, union_pattern};
use super::pencil::{
    AsSparse, CompactSymmetric, SparseMatrix, SymmetryChecker, check_pencil, norm_inf, sym_matmul,
};
use super::{ModeSet, SturmCheck};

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
    /// Lanczos runs (the first, runs at moved shifts after a stall, deflated runs after a
    /// failed Sturm count).
    pub runs: usize,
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
    pub fn for_pencil(stiffness: impl AsSparse, mass: impl AsSparse) -> Result<Self> {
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
        stiffness: impl AsSparse,
        mass: impl AsSparse,
        options: &LanczosOptions,
    ) -> Result<ModeSet> {
        let (stiffness, mass) = (stiffness.as_sparse(), mass.as_sparse());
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
        let mass_compact = CompactSymmetric::from_symmetric(mass);
        let mut run = Run::new(self, (stiffness, mass), mass_compact, options);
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
        stiffness: impl AsSparse,
        mass: impl AsSparse,
        lower_shift: f64,
        eigenvalues: &[f64],
        options: &LanczosOptions,
    ) -> Result<SturmCheck> {
        let (stiffness, mass) = (stiffness.as_sparse(), mass.as_sparse());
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
        let mut run = Run::new(self, (stiffness, mass), None, options);
        let (lower, info) = run.factorize_moving(lower_shift, -1.0)?;
        run.sturm_above(lower, info.inertia.negative, eigenvalues, &[])
    }
}

/// Computes the modes requested by `options` (plans, factorises and iterates; see
/// [`ShiftInvertSolver`] to reuse the plan).
pub fn shift_invert_lanczos(
    stiffness: impl AsSparse,
    mass: impl AsSparse,
    options: &LanczosOptions,
) -> Result<ModeSet> {
    let (stiffness, mass) = (stiffness.as_sparse(), mass.as_sparse());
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
    /// Random start vectors (reseeded by every run).
    rng: krylov::SplitMix64,
}

/// Pivot ratio above which a shifted matrix counts as singular (the shift is on an
/// eigenvalue). Stricter than the static-solve limit: a shift close to an eigenvalue is
/// harmless for shift-invert, only one exactly on it is not.
const SINGULAR_SHIFT_RATIO: f64 = 1e14;

/// Relative solve residual of an indefinite factorisation above which a note warns.
const INDEFINITE_SOLVE_TOLERANCE: f64 = 1e-8;

impl<'a> Run<'a> {
    /// A run on the solver's factor and workspace for the pencil `(stiffness, mass)`.
    fn new(
        solver: &'a mut ShiftInvertSolver,
        (stiffness, mass): (SparseMatrix<'a>, SparseMatrix<'a>),
        mass_compact: Option<CompactSymmetric>,
        options: &'a LanczosOptions,
    ) -> Self {
        Run {
            factor: &mut solver.factor,
            work: &mut solver.work,
            mass_compact,
            stiffness,
            mass,
            options,
            notes: Vec::new(),
            stats: SolveStats::default(),
            norm_k: norm_inf(stiffness),
            norm_m: norm_inf(mass),
            rng: krylov::SplitMix64::new(options.seed),
        }
    }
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
        match self.options.target {
            Target::Lowest { count } => self.lowest(count),
            Target::Band { low_hz, high_hz } => self.band(low_hz, high_hz),
        }
    }

    /// Refactorises at exactly `shift` (known to be nonsingular: it was used before).
    fn factorize_at(&mut self, shift: f64) -> Result<()> {
        self.factor
            .factorize(self.stiffness, Some(self.mass), shift)?;
        self.stats.factorizations += 1;
        Ok(())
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

    /// For an indefinite `K - sigma M` (eigenvalues below the shift) the LDL^T without
    /// pivoting can lose accuracy through element growth; measure the relative residual of
    /// one solve and say so if it is poor (the final residuals then show the effect).
    fn check_indefinite_solve(&mut self, shift: f64, info: &FactorInfo) -> Result<()> {
        if info.inertia.negative == 0 {
            return Ok(());
        }
        let n = self.factor.dim();
        let b = Mat::from_fn(n, 1, |i, _| 1.0 + ((i * 7919) % 13) as f64 / 13.0);
        let mut x = b.clone();
        self.factor.solve_in_place(x.as_mut())?;
        self.stats.solves += 1;
        let residual = self.factor.solve_residual(
            self.stiffness,
            Some(self.mass),
            shift,
            x.as_ref(),
            b.as_ref(),
        );
        if residual.is_nan() || residual > INDEFINITE_SOLVE_TOLERANCE {
            self.notes.push(format!(
                "the LDL^T factorisation of the indefinite K - sigma M at sigma = {shift:e} \
                 rad^2/s^2 solves with a relative residual of {residual:.1e} (element growth \
                 without pivoting); the modes may be inaccurate: check their residuals or move \
                 the shift"
            ));
        }
        Ok(())
    }

    /// `||K|| / ||M||`, an upper estimate of the eigenvalue magnitudes.
    fn spectral_scale(&self) -> f64 {
        if self.norm_m > 0.0 {
            self.norm_k / self.norm_m
        } else {
            1.0
        }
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
}

/// Offset of the band search's Lanczos shift below the band, relative to the band width in
/// rad^2/s^2.
const BAND_SHIFT_OFFSET: f64 = 1e-3;

/// Relative step by which the shift moves after an early exhaustion.
const EXHAUSTION_SHIFT_STEP: f64 = 1e-5;

#[cfg(test)]
mod tests {
    use super::*;
    use faer::sparse::{SparseColMat, Triplet};

    fn diagonal(values: &[f64]) -> SparseColMat<usize, f64> {
        let t: Vec<_> = values
            .iter()
            .enumerate()
            .map(|(i, &v)| Triplet::new(i, i, v))
            .collect();
        SparseColMat::try_new_from_triplets(values.len(), values.len(), &t).unwrap()
    }

    #[test]
    fn tiny_problem_exhausts_the_krylov_space_exactly() {
        let k = diagonal(&[5.0, 1.0, 4.0, 2.0, 3.0]);
        let m = diagonal(&[1.0; 5]);
        let modes =
            shift_invert_lanczos(k.as_ref(), m.as_ref(), &LanczosOptions::lowest(5).unwrap())
                .unwrap();
        for (j, l) in modes.eigenvalues.iter().enumerate() {
            assert!((l - (j + 1) as f64).abs() < 1e-12, "{l}");
        }
        assert!(modes.sturm.unwrap().passed());
        let e = shift_invert_lanczos(k.as_ref(), m.as_ref(), &LanczosOptions::lowest(6).unwrap())
            .unwrap_err();
        assert!(e.to_string().contains("count"), "{e}");
    }

    #[test]
    fn shift_on_an_eigenvalue_is_moved_and_noted() {
        // K - 2 M has an exactly zero pivot.
        let k = diagonal(&[1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0]);
        let m = diagonal(&[1.0; 8]);
        let options = LanczosOptions::lowest(3).unwrap().with_shift(2.0).unwrap();
        let modes = shift_invert_lanczos(k.as_ref(), m.as_ref(), &options).unwrap();
        assert!(
            modes.notes.iter().any(|n| n.contains("moved")),
            "{:?}",
            modes.notes
        );
        // Moved down: the eigenvalue at the old shift is the first one above the new shift.
        assert!(modes.shift.unwrap() < 2.0);
        for (l, e) in modes.eigenvalues.iter().zip([2.0, 3.0, 4.0]) {
            assert!((l - e).abs() < 1e-12, "{l}");
        }
    }

    #[test]
    fn massless_dofs_match_the_condensed_chain() {
        // 2p + 1 nodes, springs k between neighbours and to ground at both ends, mass m on
        // odd nodes only: equivalent to a fixed-fixed chain of p masses with springs k / 2,
        // lambda_j = 2 k / m sin^2(j pi / (2 (p + 1))).
        let (p, k, mass) = (40, 3.0e4, 1.5);
        let n = 2 * p + 1;
        let mut tk = Vec::new();
        for i in 0..n - 1 {
            tk.push(Triplet::new(i, i, k));
            tk.push(Triplet::new(i + 1, i + 1, k));
            tk.push(Triplet::new(i, i + 1, -k));
            tk.push(Triplet::new(i + 1, i, -k));
        }
        tk.push(Triplet::new(0, 0, k));
        tk.push(Triplet::new(n - 1, n - 1, k));
        let kk = SparseColMat::try_new_from_triplets(n, n, &tk).unwrap();
        let masses: Vec<f64> = (0..n)
            .map(|i| if i % 2 == 1 { mass } else { 0.0 })
            .collect();
        let mm = diagonal(&masses);
        let modes = shift_invert_lanczos(
            kk.as_ref(),
            mm.as_ref(),
            &LanczosOptions::lowest(8).unwrap(),
        )
        .unwrap();
        for (j, l) in modes.eigenvalues.iter().enumerate() {
            let s = ((j + 1) as f64 * std::f64::consts::PI / (2.0 * (p as f64 + 1.0))).sin();
            let exact = 2.0 * k / mass * s * s;
            assert!(
                (l - exact).abs() < 1e-10 * exact,
                "mode {j}: {l} vs {exact}"
            );
        }
        assert!(modes.max_residual() < 1e-10);
        assert!(modes.sturm.unwrap().passed());
        // Mass-normalised although M is singular.
        let phi = modes.vectors.col_as_slice(0);
        let gm: f64 = phi.iter().zip(&masses).map(|(x, w)| w * x * x).sum();
        assert!((gm - 1.0).abs() < 1e-12);
        let dense = crate::eigen::dense_eigen(kk.as_ref(), mm.as_ref()).unwrap();
        assert_eq!(dense.len(), p);
        assert!((dense.eigenvalues[0] - modes.eigenvalues[0]).abs() < 1e-10 * modes.eigenvalues[0]);
    }

    #[test]
    fn entries_outside_the_planned_pattern_are_refused() {
        let k = diagonal(&[1.0, 2.0, 3.0]);
        let m = diagonal(&[1.0; 3]);
        let mut solver = ShiftInvertSolver::for_pencil(k.as_ref(), m.as_ref()).unwrap();
        let t = [
            Triplet::new(0, 0, 2.0),
            Triplet::new(1, 0, -1.0),
            Triplet::new(0, 1, -1.0),
            Triplet::new(1, 1, 2.0),
            Triplet::new(2, 2, 1.0),
        ];
        let k2 = SparseColMat::try_new_from_triplets(3, 3, &t).unwrap();
        let e = solver
            .solve(k2.as_ref(), m.as_ref(), &LanczosOptions::lowest(2).unwrap())
            .unwrap_err();
        assert!(
            e.to_string().contains("stiffness") && e.to_string().contains("pattern"),
            "{e}"
        );
        let k4 = diagonal(&[1.0; 4]);
        assert!(
            solver
                .solve(k4.as_ref(), m.as_ref(), &LanczosOptions::lowest(2).unwrap())
                .is_err()
        );
    }

    #[test]
    fn asymmetric_input_is_refused() {
        let t = [
            Triplet::new(0, 0, 2.0),
            Triplet::new(1, 0, -1.0),
            Triplet::new(1, 1, 2.0),
        ];
        let k = SparseColMat::<usize, f64>::try_new_from_triplets(2, 2, &t).unwrap();
        let m = diagonal(&[1.0; 2]);
        let e = shift_invert_lanczos(k.as_ref(), m.as_ref(), &LanczosOptions::lowest(1).unwrap())
            .unwrap_err();
        assert!(
            e.to_string().contains("stiffness") && e.to_string().contains("symmetric"),
            "{e}"
        );
    }
}
