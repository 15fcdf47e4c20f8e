//! Sparse symmetric LDL^T factorisation of `K - sigma M` with inertia, planned once and
//! refactorised many times.
//!
//! The factorisation follows faer's symbolic / numeric split
//! ([`faer::sparse::linalg::cholesky`]): [`SymmetricFactor::new`] takes the sparsity pattern of
//! `K ∪ M`, computes the approximate-minimum-degree ordering (Amestoy, Davis & Duff 1996) and
//! the symbolic structure of the factor (simplicial or supernodal, chosen by faer from the
//! estimated flop count) once; [`SymmetricFactor::factorize`] then assembles `K - sigma M` on
//! that pattern and computes the numeric factor only. The model-update loop refactorises
//! hundreds of times with the same pattern, so only the numeric part is repeated.
//!
//! The factorisation is a root-free LDL^T without pivoting (faer's supernodal `LDL^T`). For a
//! symmetric matrix `A = L D L^T` with `L` nonsingular, Sylvester's law of inertia says that `A`
//! and `D` have the same numbers of negative, zero and positive eigenvalues. For `A = K - sigma
//! M` with `M` positive (semi-)definite this gives the Sturm count: the number of negative pivots
//! equals the number of eigenvalues of `K x = lambda M x` below `sigma` (Bathe, *Finite Element
//! Procedures*, 2nd ed., section 11.4.3; Grimes, Lewis & Simon, SIAM J. Matrix Anal. Appl. 15,
//! 1994). Massless degrees of freedom do not disturb the count: their block of `K` is positive
//! definite and only adds positive pivots.
//!
//! A pivot that is tiny compared with the diagonal entry it came from (pivot ratio
//! `|a_ii / d_i|` above [`SINGULAR_PIVOT_RATIO`]) means that `A` is singular to working
//! precision: for a static solve the structure is a mechanism, for a shift the shift sits on an
//! eigenvalue. Unpivoted LDL^T can in principle grow large entries for an indefinite matrix;
//! callers that need an accurate solve check the residual of a solve (the Lanczos driver
//! does, see [`SymmetricFactor::solve_residual`]).

use faer::dyn_stack::{MemBuffer, MemStack, StackReq};
use faer::linalg::cholesky::ldlt::factor::LdltRegularization;
use faer::reborrow::ReborrowMut;
use faer::sparse::linalg::cholesky::{
    CholeskySymbolicParams, LdltRef, SymbolicCholesky, SymbolicCholeskyRaw, SymmetricOrdering,
    factorize_symbolic_cholesky, simplicial, supernodal,
};
use faer::sparse::{SymbolicSparseColMat, SymbolicSparseColMatRef};
use faer::{Conj, Mat, MatMut, MatRef, Par, Side};

use crate::error::{Error, Result};

use super::pencil::{AsSparse, SparseMatrix, check_same_size, check_square, sym_matmul};

/// Pivot ratio `|a_ii / d_i|` above which the matrix counts as singular to working precision.
///
/// About `1 / (4500 eps)`. MSC Nastran warns of a possible mechanism at a ratio of `1e7`
/// (`MAXRATIO`); we only refuse at a ratio where at most about three significant digits of the
/// solution could survive, and report the largest ratio so callers can warn earlier.
pub const SINGULAR_PIVOT_RATIO: f64 = 1e12;

/// Inertia of a factorised symmetric matrix: how many pivots of `D` are negative, zero and
/// positive.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Inertia {
    /// Number of negative pivots (for `K - sigma M`: eigenvalues below `sigma`).
    pub negative: usize,
    /// Number of exactly zero or non-finite pivots.
    pub zero: usize,
    /// Number of positive pivots.
    pub positive: usize,
}

/// Summary of one numeric factorisation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FactorInfo {
    /// The shift `sigma` of `K - sigma M` (0 for a factorisation of `K` alone), in the units of
    /// the eigenvalues (rad^2/s^2 for a structural pencil).
    pub shift: f64,
    /// Signs of the pivots.
    pub inertia: Inertia,
    /// Largest pivot ratio `|a_ii / d_i|` (`f64::INFINITY` for a zero pivot).
    pub max_pivot_ratio: f64,
    /// Original (unpermuted) index of the degree of freedom with the largest pivot ratio.
    pub worst_dof: usize,
}

impl FactorInfo {
    /// Whether the factorised matrix is singular to working precision (a pivot ratio above
    /// [`SINGULAR_PIVOT_RATIO`]).
    pub fn is_singular(&self) -> bool {
        self.inertia.zero > 0
            || self.max_pivot_ratio.is_nan()
            || self.max_pivot_ratio > SINGULAR_PIVOT_RATIO
    }
}

/// A reusable sparse LDL^T factorisation of `K - sigma M` for one fixed sparsity pattern.
///
/// Build it once with [`SymmetricFactor::new`] from the pattern of `K ∪ M` (both triangles or
/// only the lower one: only the lower triangle is used), then call
/// [`SymmetricFactor::factorize`] for each new set of values or shift and
/// [`SymmetricFactor::solve_in_place`] to solve with the current factor.
pub struct SymmetricFactor {
    n: usize,
    /// Lower triangle (row >= column) of the pattern, column by column.
    lower: SymbolicSparseColMat<usize>,
    symbolic: SymbolicCholesky<usize>,
    /// Values of the assembled `K - sigma M` on `lower`.
    values: Vec<f64>,
    /// Numeric factor values (layout owned by faer's symbolic structure).
    factor: Vec<f64>,
    /// Diagonal of the assembled matrix in original order (for pivot ratios).
    diagonal: Vec<f64>,
    /// Scratch: position of each row in the current column of `lower`, and a column stamp.
    position: Vec<usize>,
    stamp: Vec<usize>,
    mem: MemBuffer,
    max_rhs: usize,
    info: Option<FactorInfo>,
}

impl std::fmt::Debug for SymmetricFactor {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SymmetricFactor")
            .field("n", &self.n)
            .field("factor_len", &self.factor.len())
            .field("supernodal", &self.is_supernodal())
            .field("info", &self.info)
            .finish_non_exhaustive()
    }
}

impl SymmetricFactor {
    /// Symbolic analysis (AMD ordering, elimination tree, supernodes) of `pattern`, a square
    /// sparsity pattern that contains every entry of the matrices that will be factorised.
    ///
    /// `max_rhs` is the largest number of right-hand sides solved at once (scratch memory is
    /// sized for it; larger blocks are solved in chunks).
    pub fn new(pattern: SymbolicSparseColMatRef<'_, usize>, max_rhs: usize) -> Result<Self> {
        let n = pattern.nrows();
        if pattern.ncols() != n {
            return Err(Error::parameter(
                "pattern",
                format!(
                    "must be square, got {} x {}",
                    pattern.nrows(),
                    pattern.ncols()
                ),
            ));
        }
        if n == 0 {
            return Err(Error::parameter("pattern", "must have at least one row"));
        }
        let lower = lower_pattern_with_diagonal(pattern)?;
        let symbolic = factorize_symbolic_cholesky(
            lower.as_ref(),
            Side::Lower,
            SymmetricOrdering::Amd,
            CholeskySymbolicParams::default(),
        )
        .map_err(|e| Error::analysis(format!("symbolic factorisation failed: {e:?}")))?;
        let max_rhs = max_rhs.max(1);
        let req = StackReq::any_of(&[
            symbolic.factorize_numeric_ldlt_scratch::<f64>(Par::Seq, Default::default()),
            symbolic.solve_in_place_scratch::<f64>(max_rhs, Par::Seq),
        ]);
        let mem = MemBuffer::try_new(req)
            .map_err(|_| Error::analysis("out of memory for the factorisation workspace"))?;
        let nnz = lower.row_idx().len();
        let len_val = symbolic.len_val();
        Ok(Self {
            n,
            lower,
            symbolic,
            values: vec![0.0; nnz],
            factor: crate::fe::memory::try_zeros(len_val, "the LDL^T factor of K - sigma M")?,
            diagonal: vec![0.0; n],
            position: vec![0; n],
            stamp: vec![usize::MAX; n],
            mem,
            max_rhs,
            info: None,
        })
    }

    /// Dimension of the factorised matrix.
    pub fn dim(&self) -> usize {
        self.n
    }

    /// Number of stored entries of the factor `L` (a measure of the factorisation's cost).
    pub fn factor_len(&self) -> usize {
        self.symbolic.len_val()
    }

    /// Whether faer chose the supernodal (blocked) factorisation for this pattern.
    pub fn is_supernodal(&self) -> bool {
        matches!(self.symbolic.raw(), SymbolicCholeskyRaw::Supernodal(_))
    }

    /// The summary of the current numeric factorisation, if any.
    pub fn info(&self) -> Option<FactorInfo> {
        self.info
    }

    /// Assembles `stiffness - shift * mass` (or `stiffness` alone when `mass` is `None`) on the
    /// planned pattern and factorises it numerically.
    ///
    /// Returns the pivot summary; a singular matrix is *not* an error here (the caller decides:
    /// a static solve refuses, a shift-invert solve moves the shift). Fails if an entry of the
    /// matrices lies outside the planned pattern, dimensions differ or a value is not finite.
    pub fn factorize(
        &mut self,
        stiffness: SparseMatrix<'_>,
        mass: Option<SparseMatrix<'_>>,
        shift: f64,
    ) -> Result<FactorInfo> {
        self.info = None;
        if !shift.is_finite() {
            return Err(Error::parameter("shift", "must be finite"));
        }
        self.assemble(stiffness, mass, shift)?;
        let a = faer::sparse::SparseColMatRef::new(self.lower.as_ref(), &self.values);
        let stack = MemStack::new(&mut self.mem);
        let result = self.symbolic.factorize_numeric_ldlt(
            &mut self.factor,
            a,
            Side::Lower,
            LdltRegularization::default(),
            Par::Seq,
            stack,
            Default::default(),
        );
        let info = match result {
            Ok(_) => self.pivot_summary(shift),
            Err(faer::linalg::cholesky::ldlt::factor::LdltError::ZeroPivot { index }) => {
                // faer 0.24 reports the pivot 1-based from the simplicial and 0-based from
                // the supernodal factorisation.
                let index = match self.symbolic.raw() {
                    SymbolicCholeskyRaw::Simplicial(_) => index.saturating_sub(1),
                    SymbolicCholeskyRaw::Supernodal(_) => index,
                };
                let worst_dof = match self.symbolic.perm() {
                    Some(p) => p.arrays().0[index.min(self.n - 1)],
                    None => index,
                };
                FactorInfo {
                    shift,
                    inertia: Inertia {
                        negative: 0,
                        zero: 1,
                        positive: 0,
                    },
                    max_pivot_ratio: f64::INFINITY,
                    worst_dof,
                }
            }
        };
        self.info = Some(info);
        Ok(info)
    }

    /// Solves `A X = B` in place with the current factor (`B` is overwritten by `X`).
    ///
    /// Fails if nothing has been factorised yet or the factorisation was singular.
    pub fn solve_in_place(&mut self, mut rhs: MatMut<'_, f64>) -> Result<()> {
        match self.info {
            None => return Err(Error::analysis("solve called before a factorisation")),
            Some(info) if info.inertia.zero > 0 => {
                return Err(Error::analysis(
                    "solve with a factorisation that has a zero pivot",
                ));
            }
            Some(_) => {}
        }
        if rhs.nrows() != self.n {
            return Err(Error::parameter(
                "right-hand side",
                format!("has {} rows, the matrix has {}", rhs.nrows(), self.n),
            ));
        }
        let ldlt = LdltRef::new(&self.symbolic, &self.factor);
        let ncols = rhs.ncols();
        let mut start = 0;
        while start < ncols {
            let width = self.max_rhs.min(ncols - start);
            let stack = MemStack::new(&mut self.mem);
            ldlt.solve_in_place_with_conj(
                Conj::No,
                rhs.rb_mut().subcols_mut(start, width),
                Par::Seq,
                stack,
            );
            start += width;
        }
        Ok(())
    }

    /// Relative residual `||A x - b||_inf / (||A||_inf ||x||_inf + ||b||_inf)` of a solve,
    /// maximised over the columns, with `A = stiffness - shift * mass` as last factorised.
    pub fn solve_residual(
        &self,
        stiffness: SparseMatrix<'_>,
        mass: Option<SparseMatrix<'_>>,
        shift: f64,
        x: MatRef<'_, f64>,
        b: MatRef<'_, f64>,
    ) -> f64 {
        let mut ax = Mat::<f64>::zeros(x.nrows(), x.ncols());
        sym_matmul(ax.as_mut(), stiffness, x, 1.0, false);
        if let Some(m) = mass {
            sym_matmul(ax.as_mut(), m, x, -shift, true);
        }
        let norm_a = super::pencil::norm_inf(stiffness)
            + mass.map_or(0.0, |m| shift.abs() * super::pencil::norm_inf(m));
        let mut worst: f64 = 0.0;
        for j in 0..x.ncols() {
            let mut r: f64 = 0.0;
            let mut xn: f64 = 0.0;
            let mut bn: f64 = 0.0;
            for i in 0..x.nrows() {
                r = r.max((ax[(i, j)] - b[(i, j)]).abs());
                xn = xn.max(x[(i, j)].abs());
                bn = bn.max(b[(i, j)].abs());
            }
            let denom = norm_a * xn + bn;
            if denom > 0.0 {
                worst = worst.max(r / denom);
            }
        }
        worst
    }

    /// Scatters `K - shift M` into `self.values` on the lower pattern.
    fn assemble(
        &mut self,
        stiffness: SparseMatrix<'_>,
        mass: Option<SparseMatrix<'_>>,
        shift: f64,
    ) -> Result<()> {
        check_square("stiffness", stiffness)?;
        if stiffness.nrows() != self.n {
            return Err(Error::parameter(
                "stiffness",
                format!(
                    "is {} x {}, the solver was planned for {} x {}",
                    stiffness.nrows(),
                    stiffness.ncols(),
                    self.n,
                    self.n
                ),
            ));
        }
        if let Some(m) = mass {
            check_square("mass", m)?;
            if m.nrows() != self.n {
                return Err(Error::parameter(
                    "mass",
                    format!(
                        "is {} x {}, the stiffness is {} x {}",
                        m.nrows(),
                        m.ncols(),
                        self.n,
                        self.n
                    ),
                ));
            }
        }
        self.values.fill(0.0);
        self.diagonal.fill(0.0);
        self.stamp.fill(usize::MAX);
        let col_ptr = self.lower.col_ptr();
        let row_idx = self.lower.row_idx();
        for j in 0..self.n {
            for (p, &i) in row_idx
                .iter()
                .enumerate()
                .take(col_ptr[j + 1])
                .skip(col_ptr[j])
            {
                self.position[i] = p;
                self.stamp[i] = j;
            }
            for (name, matrix, factor) in
                [("stiffness", Some(stiffness), 1.0), ("mass", mass, -shift)]
            {
                let Some(matrix) = matrix else { continue };
                let range = matrix.col_range(j);
                let rows = &matrix.row_idx()[range.clone()];
                let vals = &matrix.val()[range];
                for (&i, &v) in rows.iter().zip(vals) {
                    if !v.is_finite() {
                        return Err(Error::parameter(
                            name,
                            format!("entry ({i}, {j}) is not finite ({v})"),
                        ));
                    }
                    if i < j {
                        continue;
                    }
                    if self.stamp[i] != j {
                        return Err(Error::parameter(
                            name,
                            format!(
                                "entry ({i}, {j}) lies outside the sparsity pattern the solver \
                                 was planned for"
                            ),
                        ));
                    }
                    self.values[self.position[i]] += factor * v;
                    if i == j {
                        self.diagonal[j] += factor * v;
                    }
                }
            }
        }
        Ok(())
    }

    /// Inertia and worst pivot ratio of the current factor.
    fn pivot_summary(&self, shift: f64) -> FactorInfo {
        let fwd: Vec<usize> = match self.symbolic.perm() {
            Some(p) => p.arrays().0.to_vec(),
            None => (0..self.n).collect(),
        };
        let mut inertia = Inertia {
            negative: 0,
            zero: 0,
            positive: 0,
        };
        let mut max_ratio: f64 = 0.0;
        let mut worst_dof = 0;
        // The scale below which a diagonal entry counts as zero when forming ratios: an exactly
        // zero diagonal (e.g. a massless, stiffness-free DOF) with a tiny pivot is singular too.
        let diag_scale = self.diagonal.iter().fold(0.0_f64, |a, d| a.max(d.abs()));
        let mut visit = |permuted: usize, d: f64| {
            if d.is_nan() || d == 0.0 {
                inertia.zero += 1;
            } else if d < 0.0 {
                inertia.negative += 1;
            } else {
                inertia.positive += 1;
            }
            let original = fwd[permuted];
            let a = self.diagonal[original].abs().max(f64::EPSILON * diag_scale);
            let ratio = if d == 0.0 || !d.is_finite() {
                f64::INFINITY
            } else {
                a / d.abs()
            };
            if ratio.is_nan() || ratio > max_ratio {
                max_ratio = ratio;
                worst_dof = original;
            }
        };
        match self.symbolic.raw() {
            SymbolicCholeskyRaw::Simplicial(s) => {
                let l = simplicial::SimplicialLdltRef::new(s, &self.factor);
                let pattern = s.factor();
                let values = l.values();
                for j in 0..self.n {
                    let range = pattern.col_range(j);
                    let rows = &pattern.row_idx()[range.clone()];
                    let d = rows
                        .iter()
                        .position(|&i| i == j)
                        .map_or(f64::NAN, |k| values[range.start + k]);
                    visit(j, d);
                }
            }
            SymbolicCholeskyRaw::Supernodal(s) => {
                let l = supernodal::SupernodalLdltRef::new(s, &self.factor);
                for k in 0..s.n_supernodes() {
                    let node = l.supernode(k);
                    let start = node.start();
                    let val = node.val();
                    for c in 0..val.ncols() {
                        visit(start + c, val[(c, c)]);
                    }
                }
            }
        }
        FactorInfo {
            shift,
            inertia,
            max_pivot_ratio: max_ratio,
            worst_dof,
        }
    }
}

/// The lower triangle of `pattern` plus the full diagonal (an LDL^T needs every diagonal
/// entry), with sorted row indices.
fn lower_pattern_with_diagonal(
    pattern: SymbolicSparseColMatRef<'_, usize>,
) -> Result<SymbolicSparseColMat<usize>> {
    let n = pattern.ncols();
    let mut col_ptr = Vec::with_capacity(n + 1);
    let mut row_idx = Vec::with_capacity(pattern.row_idx().len() / 2 + n);
    col_ptr.push(0);
    let mut column = Vec::new();
    for j in 0..n {
        column.clear();
        column.push(j);
        column.extend(
            pattern.row_idx()[pattern.col_range(j)]
                .iter()
                .copied()
                .filter(|&i| i > j),
        );
        column.sort_unstable();
        column.dedup();
        if let Some(&last) = column.last()
            && last >= pattern.nrows()
        {
            return Err(Error::parameter(
                "pattern",
                format!("row index {last} out of range"),
            ));
        }
        row_idx.extend_from_slice(&column);
        col_ptr.push(row_idx.len());
    }
    Ok(SymbolicSparseColMat::new_checked(
        n, n, col_ptr, None, row_idx,
    ))
}

/// The union of the sparsity patterns of two square matrices of equal size (the pattern a
/// [`SymmetricFactor`] for `K - sigma M` must be planned on).
pub fn union_pattern(
    stiffness: impl AsSparse,
    mass: impl AsSparse,
) -> Result<SymbolicSparseColMat<usize>> {
    let (stiffness, mass) = (stiffness.as_sparse(), mass.as_sparse());
    check_square("stiffness", stiffness)?;
    check_square("mass", mass)?;
    check_same_size(stiffness, mass)?;
    let n = stiffness.ncols();
    let mut col_ptr = Vec::with_capacity(n + 1);
    let mut row_idx = Vec::with_capacity(stiffness.row_idx().len() + mass.row_idx().len());
    col_ptr.push(0);
    let mut column = Vec::new();
    for j in 0..n {
        column.clear();
        column.extend_from_slice(&stiffness.row_idx()[stiffness.col_range(j)]);
        column.extend_from_slice(&mass.row_idx()[mass.col_range(j)]);
        column.sort_unstable();
        column.dedup();
        row_idx.extend_from_slice(&column);
        col_ptr.push(row_idx.len());
    }
    Ok(SymbolicSparseColMat::new_checked(
        n, n, col_ptr, None, row_idx,
    ))
}

#[cfg(test)]
mod tests {
    use super::*;
    use faer::sparse::{SparseColMat, Triplet};

    /// Tridiagonal `tridiag(-1, 2, -1)` of size n (eigenvalues 2 - 2 cos(j pi / (n + 1))).
    fn laplacian(n: usize) -> SparseColMat<usize, f64> {
        let mut t = Vec::new();
        for i in 0..n {
            t.push(Triplet::new(i, i, 2.0));
            if i + 1 < n {
                t.push(Triplet::new(i + 1, i, -1.0));
                t.push(Triplet::new(i, i + 1, -1.0));
            }
        }
        SparseColMat::try_new_from_triplets(n, n, &t).unwrap()
    }

    fn identity(n: usize) -> SparseColMat<usize, f64> {
        let t: Vec<_> = (0..n).map(|i| Triplet::new(i, i, 1.0)).collect();
        SparseColMat::try_new_from_triplets(n, n, &t).unwrap()
    }

    #[test]
    fn inertia_counts_the_eigenvalues_below_the_shift() {
        let n = 50;
        let (k, m) = (laplacian(n), identity(n));
        let pattern = union_pattern(&k, &m).unwrap();
        let mut factor = SymmetricFactor::new(pattern.as_ref(), 4).unwrap();
        // (1.0 would be exactly the 17th eigenvalue: see the singular test.)
        for shift in [-0.5, 0.3, 1.1, 2.5, 3.9, 4.5] {
            let info = factor
                .factorize(k.as_ref(), Some(m.as_ref()), shift)
                .unwrap();
            let exact = (1..=n)
                .filter(|&j| {
                    2.0 - 2.0 * (j as f64 * std::f64::consts::PI / (n as f64 + 1.0)).cos() < shift
                })
                .count();
            assert_eq!(info.inertia.negative, exact, "shift {shift}");
            assert_eq!(info.inertia.negative + info.inertia.positive, n);
            assert!(!info.is_singular());
            // An accurate solve also for the indefinite shifts.
            let b = Mat::from_fn(n, 2, |i, j| (i + j) as f64);
            let mut x = b.clone();
            factor.solve_in_place(x.as_mut()).unwrap();
            let r =
                factor.solve_residual(k.as_ref(), Some(m.as_ref()), shift, x.as_ref(), b.as_ref());
            assert!(r < 1e-13, "shift {shift}: residual {r:e}");
        }
    }

    #[test]
    fn supernodal_inertia_of_a_grid_laplacian() {
        // 7-point Laplacian on a 14^3 grid: eigenvalues mu_i + mu_j + mu_k with
        // mu_i = 2 - 2 cos(i pi / 15); enough fill for the supernodal factorisation.
        let g = 14;
        let n = g * g * g;
        let index = |x: usize, y: usize, z: usize| (z * g + y) * g + x;
        let mut t = Vec::new();
        for z in 0..g {
            for y in 0..g {
                for x in 0..g {
                    let i = index(x, y, z);
                    t.push(Triplet::new(i, i, 6.0));
                    let mut link = |j: usize| {
                        t.push(Triplet::new(i, j, -1.0));
                        t.push(Triplet::new(j, i, -1.0));
                    };
                    if x + 1 < g {
                        link(index(x + 1, y, z));
                    }
                    if y + 1 < g {
                        link(index(x, y + 1, z));
                    }
                    if z + 1 < g {
                        link(index(x, y, z + 1));
                    }
                }
            }
        }
        let k = SparseColMat::<usize, f64>::try_new_from_triplets(n, n, &t).unwrap();
        let m = identity(n);
        let mu: Vec<f64> = (1..=g)
            .map(|i| 2.0 - 2.0 * (i as f64 * std::f64::consts::PI / (g as f64 + 1.0)).cos())
            .collect();
        let mut factor = SymmetricFactor::new(union_pattern(&k, &m).unwrap().as_ref(), 4).unwrap();
        assert!(factor.is_supernodal());
        for shift in [0.3, 1.01, 3.3, 6.1, 11.7] {
            let info = factor
                .factorize(k.as_ref(), Some(m.as_ref()), shift)
                .unwrap();
            let mut exact = 0;
            for a in &mu {
                for b in &mu {
                    exact += mu.iter().filter(|&&c| a + b + c < shift).count();
                }
            }
            assert_eq!(info.inertia.negative, exact, "shift {shift}");
            assert!(!info.is_singular());
        }
    }

    #[test]
    fn a_shift_on_an_eigenvalue_is_singular() {
        // diag(1, 2, 3) - 2 I has an exact zero pivot.
        let t: Vec<_> = (0..3).map(|i| Triplet::new(i, i, (i + 1) as f64)).collect();
        let k = SparseColMat::<usize, f64>::try_new_from_triplets(3, 3, &t).unwrap();
        let m = identity(3);
        let mut factor = SymmetricFactor::new(union_pattern(&k, &m).unwrap().as_ref(), 1).unwrap();
        let info = factor.factorize(k.as_ref(), Some(m.as_ref()), 2.0).unwrap();
        assert!(info.is_singular());
        assert_eq!(info.worst_dof, 1);
        assert!(
            factor.solve_in_place(Mat::zeros(3, 1).as_mut()).is_err() || info.inertia.zero == 0
        );
    }

    #[test]
    fn misuse_is_reported() {
        let k = laplacian(4);
        let mut factor = SymmetricFactor::new(k.symbolic(), 1).unwrap();
        // Solve before factorising.
        assert!(factor.solve_in_place(Mat::zeros(4, 1).as_mut()).is_err());
        // Wrong dimension, non-finite shift, non-finite entry.
        assert!(factor.factorize(laplacian(5).as_ref(), None, 0.0).is_err());
        assert!(factor.factorize(k.as_ref(), None, f64::NAN).is_err());
        let vals: Vec<f64> = k
            .val()
            .iter()
            .map(|v| if *v == 2.0 { f64::INFINITY } else { *v })
            .collect();
        let bad = SparseColMat::new(k.symbolic().to_owned().unwrap(), vals);
        let e = factor.factorize(bad.as_ref(), None, 0.0).unwrap_err();
        assert!(e.to_string().contains("not finite"), "{e}");
        factor.factorize(k.as_ref(), None, 0.0).unwrap();
        assert!(factor.solve_in_place(Mat::zeros(3, 1).as_mut()).is_err());
    }
}
