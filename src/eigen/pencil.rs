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
            let aij = work[i];
            let tol = SYMMETRY_TOLERANCE * aij.abs().max(v.abs()) + 1e-14 * max_abs;
            if (aij - v).abs() > tol {
                return Err(asymmetry(name, i, j, aij, v));
            }
            work[i] = 0.0;
        }
        for &i in &touched {
            if work[i] != 0.0 {
                // a_ij stored but a_ji missing (only possible for a non-zero a_ij).
                let tol = 1e-14 * max_abs;
                if work[i].abs() > tol {
                    return Err(asymmetry(name, i, j, work[i], 0.0));
                }
            }
            work[i] = 0.0;
            seen[i] = false;
        }
        touched.clear();
    }
    Ok(())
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
pub fn sym_matmul(
    mut dst: MatMut<'_, f64>,
    a: SparseMatrix<'_>,
    x: MatRef<'_, f64>,
    alpha: f64,
    accumulate: bool,
) {
    let n = a.ncols();
    debug_assert_eq!(dst.nrows(), n);
    debug_assert_eq!(x.nrows(), n);
    let col_ptr = a.col_ptr();
    let col_nnz = a.col_nnz();
    let row_idx = a.row_idx();
    let val = a.val();
    for c in 0..x.ncols() {
        let xc = x.col(c);
        let mut dc = dst.rb_mut().col_mut(c);
        for j in 0..n {
            let start = col_ptr[j];
            let end = match col_nnz {
                Some(nnz) => start + nnz[j],
                None => col_ptr[j + 1],
            };
            let mut s = 0.0;
            for p in start..end {
                s += val[p] * xc[row_idx[p]];
            }
            if accumulate {
                dc[j] += alpha * s;
            } else {
                dc[j] = alpha * s;
            }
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
    fn backward_error_is_zero_for_an_exact_pair() {
        // K = diag(2, 8), M = diag(1, 2): lambda = 4 with phi = e2.
        let e = backward_error(&[0.0, 8.0], &[0.0, 2.0], &[0.0, 1.0], 4.0, 8.0, 2.0);
        assert_eq!(e, 0.0);
        let e = backward_error(&[0.0, 8.0], &[0.0, 2.0], &[0.0, 1.0], 3.0, 8.0, 2.0);
        assert!((e - 2.0 / (8.0 + 3.0 * 2.0)).abs() < 1e-15);
    }
}
