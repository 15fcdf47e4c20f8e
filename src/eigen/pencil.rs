//! Checks and kernels for the symmetric matrix pencil `(K, M)`: shape and symmetry
//! validation, symmetric sparse-times-dense products, norms and the backward error of an
//! eigenpair.
//!
//! The FE assembly stores both triangles of the symmetric matrices. Because `A = A^T`, the
//! product `A x` equals `A^T x`, which for compressed-column storage is a gather (one dot
//! product per column) rather than a scatter: that is how [`sym_matmul`] computes it.

use faer::reborrow::ReborrowMut;
use faer::sparse::SparseColMatRef;
use faer::{Mat, MatMut, MatRef};

use crate::error::{Error, Result};

/// A borrowed sparse matrix in the layout the FE assembly produces.
pub type SparseMatrix<'a> = SparseColMatRef<'a, usize, f64>;

/// Anything that can be viewed as a [`SparseMatrix`]: a `SparseColMat<usize, f64>` (by
/// reference) or a `SparseColMatRef`, so that both `solve(&k, &m, ..)` and
/// `solve(k.as_ref(), m.as_ref(), ..)` work.
pub trait AsSparse {
    /// The borrowed view.
    fn as_sparse(&self) -> SparseMatrix<'_>;
}

impl AsSparse for faer::sparse::SparseColMat<usize, f64> {
    fn as_sparse(&self) -> SparseMatrix<'_> {
        self.as_ref()
    }
}

impl AsSparse for SparseColMatRef<'_, usize, f64> {
    fn as_sparse(&self) -> SparseMatrix<'_> {
        *self
    }
}

impl<T: AsSparse + ?Sized> AsSparse for &T {
    fn as_sparse(&self) -> SparseMatrix<'_> {
        (**self).as_sparse()
    }
}

/// Relative tolerance of the symmetry check: `|a_ij - a_ji| <= SYMMETRY_TOLERANCE *
/// max(|a_ij|, |a_ji|) + 1e-14 max|a|`. Assembly of `T^T k T` element matrices is symmetric
/// to a few ulps; a matrix with only one triangle stored fails by the entry's full size.
pub const SYMMETRY_TOLERANCE: f64 = 1e-10;

/// Fails unless `a` is square.
pub fn check_square(name: &str, a: SparseMatrix<'_>) -> Result<()> {
    if a.nrows() != a.ncols() {
        return Err(Error::parameter(
            name,
            format!("must be square, got {} x {}", a.nrows(), a.ncols()),
        ));
    }
    if a.nrows() == 0 {
        return Err(Error::parameter(name, "must have at least one row"));
    }
    Ok(())
}

/// Fails unless `a` is square, finite and symmetric with both triangles stored (to the
/// relative tolerance [`SYMMETRY_TOLERANCE`]). The message names the first offending entry.
pub fn check_symmetric(name: &str, a: SparseMatrix<'_>) -> Result<()> {
    check_square(name, a)?;
    let n = a.ncols();
    if a.val().iter().any(|v| !v.is_finite()) {
        return Err(Error::parameter(name, "has a non-finite entry"));
    }
    let max_abs = a.val().iter().fold(0.0_f64, |m, v| m.max(v.abs()));
    let rows = |j: usize| &a.row_idx()[a.col_range(j)];
    let vals = |j: usize| &a.val()[a.col_range(j)];
    let compare = |i: usize, j: usize, aij: f64, aji: f64| -> Result<()> {
        let tol = SYMMETRY_TOLERANCE * aij.abs().max(aji.abs()) + 1e-14 * max_abs;
        if (aij - aji).abs() > tol {
            return Err(asymmetry(name, i, j, aij, aji));
        }
        Ok(())
    };
    // Fast path (the usual layout): sorted row indices, so each partner is a binary search
    // away and nothing is allocated.
    if (0..n).all(|j| rows(j).windows(2).all(|w| w[0] < w[1])) {
        for j in 0..n {
            for (&i, &aij) in rows(j).iter().zip(vals(j)) {
                if i == j {
                    continue;
                }
                let aji = rows(i).binary_search(&j).map_or(0.0, |k| vals(i)[k]);
                compare(i, j, aij, aji)?;
            }
        }
        return Ok(());
    }
    let csr = a
        .to_row_major()
        .map_err(|e| Error::analysis(format!("cannot transpose {name}: {e:?}")))?;
    let rows = csr.as_ref();
    let mut work = vec![0.0_f64; n];
    let mut touched: Vec<usize> = Vec::new();
    let mut seen = vec![false; n];
    for j in 0..n {
        // Column j of A: work[i] = a_ij.
        let range = a.col_range(j);
        for (&i, &v) in a.row_idx()[range.clone()].iter().zip(&a.val()[range]) {
            work[i] += v;
            if !seen[i] {
                seen[i] = true;
                touched.push(i);
            }
        }
        // Row j of A: v = a_ji.
        let range = rows.row_range(j);
        for (&i, &v) in rows.col_idx()[range.clone()].iter().zip(&rows.val()[range]) {
            compare(i, j, work[i], v)?;
            work[i] = 0.0;
        }
        for &i in &touched {
            if work[i] != 0.0 {
                // a_ij stored but a_ji missing.
                compare(i, j, work[i], 0.0)?;
            }
            work[i] = 0.0;
            seen[i] = false;
        }
        touched.clear();
    }
    Ok(())
}

/// A symmetry check that remembers the pattern it last saw: for a matrix with the same
/// (sorted, compact) pattern it only compares each value with its transposed partner, found
/// once. The model-update loop checks matrices with an unchanged pattern hundreds of times.
#[derive(Debug, Clone, Default)]
pub struct SymmetryChecker {
    col_ptr: Vec<usize>,
    row_idx: Vec<usize>,
    /// Storage positions of (i, j) and (j, i) for every stored pair with i > j.
    pairs: Vec<(usize, usize)>,
    /// Positions of off-diagonal entries whose transposed partner is not stored.
    lonely: Vec<usize>,
}

impl SymmetryChecker {
    /// Same contract as [`check_symmetric`].
    pub fn check(&mut self, name: &str, a: SparseMatrix<'_>) -> Result<()> {
        check_square(name, a)?;
        let compact = a.col_nnz().is_none();
        let same = compact
            && a.col_ptr() == self.col_ptr.as_slice()
            && a.row_idx() == self.row_idx.as_slice();
        if !same {
            let sorted = compact
                && (0..a.ncols())
                    .all(|j| a.row_idx()[a.col_range(j)].windows(2).all(|w| w[0] < w[1]));
            if !sorted {
                self.col_ptr.clear();
                self.row_idx.clear();
                self.pairs.clear();
                self.lonely.clear();
                return check_symmetric(name, a);
            }
            let rows = |j: usize| &a.row_idx()[a.col_range(j)];
            // Each symmetric pair is compared once, from its lower entry; entries without a
            // stored partner (in either triangle) are listed separately.
            let mut pairs = Vec::with_capacity(a.row_idx().len() / 2);
            let mut lonely = Vec::new();
            for j in 0..a.ncols() {
                for (k, &i) in rows(j).iter().enumerate() {
                    let p = a.col_range(j).start + k;
                    if i == j {
                        continue;
                    }
                    match rows(i).binary_search(&j) {
                        Ok(kk) if i > j => pairs.push((p, a.col_range(i).start + kk)),
                        Ok(_) => {}
                        Err(_) => lonely.push(p),
                    }
                }
            }
            self.col_ptr = a.col_ptr().to_vec();
            self.row_idx = a.row_idx().to_vec();
            self.pairs = pairs;
            self.lonely = lonely;
        }
        let val = a.val();
        if val.iter().any(|v| !v.is_finite()) {
            return Err(Error::parameter(name, "has a non-finite entry"));
        }
        let max_abs = val.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
        let column_of = |p: usize| self.col_ptr.partition_point(|&start| start <= p) - 1;
        for &(p, q) in &self.pairs {
            let (aij, aji) = (val[p], val[q]);
            let tol = SYMMETRY_TOLERANCE * aij.abs().max(aji.abs()) + 1e-14 * max_abs;
            if (aij - aji).abs() > tol {
                return Err(asymmetry(name, self.row_idx[p], column_of(p), aij, aji));
            }
        }
        for &p in &self.lonely {
            if val[p].abs() > 1e-14 * max_abs {
                return Err(asymmetry(name, self.row_idx[p], column_of(p), val[p], 0.0));
            }
        }
        Ok(())
    }
}

fn asymmetry(name: &str, i: usize, j: usize, aij: f64, aji: f64) -> Error {
    Error::parameter(
        name,
        format!(
            "is not symmetric: entry ({i}, {j}) = {aij:e} but ({j}, {i}) = {aji:e} (both \
             triangles of the symmetric matrix must be stored)"
        ),
    )
}

/// Fails unless `stiffness` and `mass` are symmetric, finite and of the same size.
pub fn check_pencil(stiffness: SparseMatrix<'_>, mass: SparseMatrix<'_>) -> Result<()> {
    check_symmetric("stiffness", stiffness)?;
    check_symmetric("mass", mass)?;
    check_same_size(stiffness, mass)
}

/// Fails unless the square `stiffness` and `mass` have the same size.
pub fn check_same_size(stiffness: SparseMatrix<'_>, mass: SparseMatrix<'_>) -> Result<()> {
    if stiffness.nrows() != mass.nrows() {
        return Err(Error::parameter(
            "mass",
            format!(
                "is {} x {}, the stiffness is {} x {}",
                mass.nrows(),
                mass.ncols(),
                stiffness.nrows(),
                stiffness.ncols()
            ),
        ));
    }
    Ok(())
}

/// `dst = alpha A x` (or `dst += alpha A x` when `accumulate`) for a symmetric `A` stored with
/// both triangles.
///
/// Columns of `x` are processed four at a time, so each entry of `A` is loaded once per
/// group (the product is memory bound).
pub fn sym_matmul(
    mut dst: MatMut<'_, f64>,
    a: SparseMatrix<'_>,
    x: MatRef<'_, f64>,
    alpha: f64,
    accumulate: bool,
) {
    let n = a.ncols();
    assert_eq!(dst.nrows(), n, "sym_matmul: destination rows");
    assert_eq!(x.nrows(), n, "sym_matmul: operand rows");
    assert_eq!(dst.ncols(), x.ncols(), "sym_matmul: column counts");
    let col_ptr = a.col_ptr();
    let col_nnz = a.col_nnz();
    let row_idx = a.row_idx();
    let val = a.val();
    let range = |j: usize| {
        let start = col_ptr[j];
        let end = match col_nnz {
            Some(nnz) => start + nnz[j],
            None => col_ptr[j + 1],
        };
        start..end
    };
    if x.ncols() == 1 {
        // A single vector: a plain gather, no interleaving.
        let owned;
        let xs: &[f64] = match x.col(0).try_as_col_major() {
            Some(col) => col.as_slice(),
            None => {
                owned = (0..n).map(|i| x[(i, 0)]).collect::<Vec<f64>>();
                &owned
            }
        };
        let mut d = dst.rb_mut().col_mut(0);
        for j in 0..n {
            let mut s = 0.0;
            for p in range(j) {
                s += val[p] * xs[row_idx[p]];
            }
            if accumulate {
                d[j] += alpha * s;
            } else {
                d[j] = alpha * s;
            }
        }
        return;
    }
    const W: usize = 4;
    // The operand columns are interleaved (row i of the group at xi[W i..W i + W]) so that
    // each gathered row is one cache line.
    let mut xi = vec![0.0_f64; W * n];
    let mut out = vec![0.0_f64; W * n];
    let mut c0 = 0;
    while c0 < x.ncols() {
        let width = (x.ncols() - c0).min(W);
        if width < W {
            xi.fill(0.0);
        }
        for c in 0..width {
            let col = x.col(c0 + c);
            for i in 0..n {
                xi[W * i + c] = col[i];
            }
        }
        for j in 0..n {
            let mut s = [0.0_f64; W];
            for p in range(j) {
                let i = W * row_idx[p];
                let v = val[p];
                let xr = &xi[i..i + W];
                for c in 0..W {
                    s[c] += v * xr[c];
                }
            }
            out[W * j..W * j + W].copy_from_slice(&s);
        }
        for c in 0..width {
            let mut d = dst.rb_mut().col_mut(c0 + c);
            for j in 0..n {
                let v = alpha * out[W * j + c];
                if accumulate {
                    d[j] += v;
                } else {
                    d[j] = v;
                }
            }
        }
        c0 += width;
    }
}

/// A symmetric matrix stored compactly for repeated products: the strict lower triangle
/// with 32-bit row indices plus the diagonal. Products read about 40 % of the memory of the
/// full two-triangle storage, which matters because a sparse product is memory bound and
/// the Lanczos iteration multiplies by `M` once per basis vector.
#[derive(Debug, Clone)]
pub struct CompactSymmetric {
    n: usize,
    diagonal: Vec<f64>,
    col_ptr: Vec<u32>,
    row_idx: Vec<u32>,
    val: Vec<f64>,
}

impl CompactSymmetric {
    /// Builds the compact copy from a symmetric matrix with both triangles stored (only the
    /// lower triangle and the diagonal are read). `None` if the dimension or the number of
    /// entries does not fit 32-bit indices.
    pub fn from_symmetric(a: SparseMatrix<'_>) -> Option<Self> {
        let n = a.ncols();
        if n >= u32::MAX as usize || a.row_idx().len() >= u32::MAX as usize {
            return None;
        }
        let mut diagonal = vec![0.0; n];
        let mut col_ptr = Vec::with_capacity(n + 1);
        let mut row_idx = Vec::with_capacity(a.row_idx().len() / 2);
        let mut val = Vec::with_capacity(a.row_idx().len() / 2);
        col_ptr.push(0);
        for (j, dj) in diagonal.iter_mut().enumerate() {
            let range = a.col_range(j);
            for (&i, &v) in a.row_idx()[range.clone()].iter().zip(&a.val()[range]) {
                if i == j {
                    *dj += v;
                } else if i > j {
                    row_idx.push(i as u32);
                    val.push(v);
                }
            }
            col_ptr.push(row_idx.len() as u32);
        }
        Some(Self {
            n,
            diagonal,
            col_ptr,
            row_idx,
            val,
        })
    }

    /// `dst = alpha A x` (or `dst += alpha A x` when `accumulate`).
    pub fn matmul(
        &self,
        mut dst: MatMut<'_, f64>,
        x: MatRef<'_, f64>,
        alpha: f64,
        accumulate: bool,
    ) {
        let n = self.n;
        assert_eq!(dst.nrows(), n, "CompactSymmetric::matmul: destination rows");
        assert_eq!(x.nrows(), n, "CompactSymmetric::matmul: operand rows");
        assert_eq!(
            dst.ncols(),
            x.ncols(),
            "CompactSymmetric::matmul: column counts"
        );
        // Four columns at a time, interleaved so that a gathered or scattered row is one
        // 32-byte chunk (vectorised as a whole).
        let mut xi = vec![[0.0_f64; 4]; n];
        let mut yi = vec![[0.0_f64; 4]; n];
        let mut c0 = 0;
        while c0 < x.ncols() {
            let width = (x.ncols() - c0).min(4);
            for c in 0..width {
                let col = x.col(c0 + c);
                for (i, row) in xi.iter_mut().enumerate() {
                    row[c] = col[i];
                }
            }
            for row in xi.iter_mut() {
                row[width..].fill(0.0);
            }
            for j in 0..n {
                let xj = xi[j];
                let d = self.diagonal[j];
                let mut acc = [d * xj[0], d * xj[1], d * xj[2], d * xj[3]];
                let (start, end) = (self.col_ptr[j] as usize, self.col_ptr[j + 1] as usize);
                for (&i, &v) in self.row_idx[start..end].iter().zip(&self.val[start..end]) {
                    let i = i as usize;
                    let xr = xi[i];
                    let yr = &mut yi[i];
                    for c in 0..4 {
                        acc[c] += v * xr[c];
                        yr[c] += v * xj[c];
                    }
                }
                let yj = &mut yi[j];
                for c in 0..4 {
                    yj[c] += acc[c];
                }
            }
            for c in 0..width {
                let mut d = dst.rb_mut().col_mut(c0 + c);
                for (j, row) in yi.iter().enumerate() {
                    let v = alpha * row[c];
                    if accumulate {
                        d[j] += v;
                    } else {
                        d[j] = v;
                    }
                }
            }
            for row in yi.iter_mut() {
                *row = [0.0; 4];
            }
            c0 += width;
        }
    }
}

/// `A x` for a symmetric `A` (both triangles stored) and a vector `x`.
pub fn sym_matvec(a: SparseMatrix<'_>, x: &[f64]) -> Vec<f64> {
    let xm = MatRef::from_column_major_slice(x, x.len(), 1);
    let mut y = Mat::<f64>::zeros(x.len(), 1);
    sym_matmul(y.as_mut(), a, xm, 1.0, false);
    y.col_as_slice(0).to_vec()
}

/// The infinity norm (largest absolute row sum; equal to the 1-norm for a symmetric matrix).
pub fn norm_inf(a: SparseMatrix<'_>) -> f64 {
    let mut best: f64 = 0.0;
    for j in 0..a.ncols() {
        let s: f64 = a.val()[a.col_range(j)].iter().map(|v| v.abs()).sum();
        best = best.max(s);
    }
    best
}

/// Backward error of the eigenpair `(lambda, phi)` of `K phi = lambda M phi`:
///
/// `eta = ||K phi - lambda M phi||_2 / ((||K||_1 + |lambda| ||M||_1) ||phi||_2)`
///
/// (Higham & Higham 1998; Tisseur, Linear Algebra Appl. 309, 2000). Unlike `||r|| / ||K phi||`
/// it stays meaningful for rigid-body modes, where `K phi` is itself only rounding noise. An
/// eigenpair computed by a backward-stable method has `eta` of order `n eps`.
pub fn backward_error(
    k_phi: &[f64],
    m_phi: &[f64],
    phi: &[f64],
    lambda: f64,
    norm_k: f64,
    norm_m: f64,
) -> f64 {
    let r: f64 = k_phi
        .iter()
        .zip(m_phi)
        .map(|(k, m)| (k - lambda * m).powi(2))
        .sum::<f64>()
        .sqrt();
    let x: f64 = phi.iter().map(|v| v * v).sum::<f64>().sqrt();
    let denom = (norm_k + lambda.abs() * norm_m) * x;
    if denom > 0.0 { r / denom } else { r }
}

#[cfg(test)]
mod tests {
    use super::*;
    use faer::sparse::{SparseColMat, Triplet};

    fn matrix(n: usize, entries: &[(usize, usize, f64)]) -> SparseColMat<usize, f64> {
        let t: Vec<_> = entries
            .iter()
            .map(|&(i, j, v)| Triplet::new(i, j, v))
            .collect();
        SparseColMat::try_new_from_triplets(n, n, &t).unwrap()
    }

    #[test]
    fn symmetric_matrix_passes() {
        let a = matrix(3, &[(0, 0, 2.0), (1, 0, -1.0), (0, 1, -1.0), (2, 2, 1.0)]);
        check_symmetric("a", a.as_ref()).unwrap();
    }

    #[test]
    fn one_triangle_only_is_rejected_with_the_entry() {
        let a = matrix(3, &[(0, 0, 2.0), (1, 0, -1.0), (2, 2, 1.0)]);
        let e = check_symmetric("stiffness", a.as_ref()).unwrap_err();
        let msg = e.to_string();
        assert!(msg.contains("stiffness"), "{msg}");
        assert!(msg.contains("not symmetric"), "{msg}");
        assert!(msg.contains("both"), "{msg}");
    }

    #[test]
    fn unsorted_storage_is_checked_too() {
        use faer::sparse::SymbolicSparseColMat;
        // Column 0 lists rows (1, 0), column 1 lists rows (1, 0): unsorted.
        let sym =
            SymbolicSparseColMat::new_unsorted_checked(2, 2, vec![0, 2, 4], None, vec![1, 0, 1, 0]);
        let good = SparseColMat::new(sym.clone(), vec![-1.0, 2.0, 3.0, -1.0]);
        check_symmetric("a", good.as_ref()).unwrap();
        let bad = SparseColMat::new(sym, vec![-1.0, 2.0, 3.0, -1.5]);
        let e = check_symmetric("a", bad.as_ref()).unwrap_err();
        assert!(e.to_string().contains("not symmetric"), "{e}");
    }

    #[test]
    fn cached_checker_agrees_with_the_plain_check() {
        let mut checker = SymmetryChecker::default();
        let a = matrix(3, &[(0, 0, 2.0), (1, 0, -1.0), (0, 1, -1.0), (2, 2, 1.0)]);
        checker.check("a", a.as_ref()).unwrap();
        checker.check("a", a.as_ref()).unwrap();
        // Same pattern, asymmetric values: caught through the cached partners.
        let vals: Vec<f64> = a
            .val()
            .iter()
            .enumerate()
            .map(|(k, v)| if k == 1 { 5.0 } else { *v })
            .collect();
        let b = SparseColMat::new(a.symbolic().to_owned().unwrap(), vals);
        assert!(checker.check("b", b.as_ref()).is_err());
        // A different pattern with a missing partner.
        let c = matrix(3, &[(0, 0, 2.0), (1, 0, -1.0), (2, 2, 1.0)]);
        assert!(checker.check("c", c.as_ref()).is_err());
    }

    #[test]
    fn unequal_values_are_rejected() {
        let a = matrix(2, &[(0, 0, 2.0), (1, 0, -1.0), (0, 1, -1.1), (1, 1, 1.0)]);
        assert!(check_symmetric("a", a.as_ref()).is_err());
    }

    #[test]
    fn rounding_level_asymmetry_is_accepted() {
        let a = matrix(
            2,
            &[(0, 0, 2.0), (1, 0, -1.0), (0, 1, -1.0 - 1e-15), (1, 1, 1.0)],
        );
        check_symmetric("a", a.as_ref()).unwrap();
    }

    #[test]
    fn non_square_and_non_finite_are_rejected() {
        let t = [Triplet::new(0, 0, 1.0)];
        let a = SparseColMat::<usize, f64>::try_new_from_triplets(2, 3, &t).unwrap();
        assert!(check_square("a", a.as_ref()).is_err());
        let b = matrix(2, &[(0, 0, f64::NAN), (1, 1, 1.0)]);
        assert!(check_symmetric("b", b.as_ref()).is_err());
    }

    #[test]
    fn matvec_matches_dense_product() {
        let a = matrix(
            3,
            &[
                (0, 0, 4.0),
                (1, 0, 1.0),
                (0, 1, 1.0),
                (2, 1, -2.0),
                (1, 2, -2.0),
                (2, 2, 3.0),
            ],
        );
        let y = sym_matvec(a.as_ref(), &[1.0, 2.0, 3.0]);
        assert_eq!(y, vec![6.0, -5.0, 5.0]);
        assert_eq!(norm_inf(a.as_ref()), 5.0);
    }

    #[test]
    fn compact_product_matches_the_full_one() {
        let a = matrix(
            4,
            &[
                (0, 0, 4.0),
                (1, 0, 1.0),
                (0, 1, 1.0),
                (3, 0, 0.5),
                (0, 3, 0.5),
                (2, 1, -2.0),
                (1, 2, -2.0),
                (2, 2, 3.0),
                (3, 3, 1.5),
            ],
        );
        let x = Mat::from_fn(4, 6, |i, j| (i * 3 + j) as f64 - 4.0);
        let mut full = Mat::<f64>::zeros(4, 6);
        sym_matmul(full.as_mut(), a.as_ref(), x.as_ref(), 2.0, false);
        let compact = CompactSymmetric::from_symmetric(a.as_ref()).unwrap();
        let mut y = Mat::<f64>::from_fn(4, 6, |_, _| 1.0);
        compact.matmul(y.as_mut(), x.as_ref(), 2.0, true);
        for j in 0..6 {
            for i in 0..4 {
                assert_eq!(y[(i, j)], full[(i, j)] + 1.0);
            }
        }
    }

    #[test]
    fn backward_error_is_zero_for_an_exact_pair() {
        // K = diag(2, 8), M = diag(1, 2): lambda = 4 with phi = e2.
        let e = backward_error(&[0.0, 8.0], &[0.0, 2.0], &[0.0, 1.0], 4.0, 8.0, 2.0);
        assert_eq!(e, 0.0);
        let e = backward_error(&[0.0, 8.0], &[0.0, 2.0], &[0.0, 1.0], 3.0, 8.0, 2.0);
        assert!((e - 2.0 / (8.0 + 3.0 * 2.0)).abs() < 1e-15);
    }
}
