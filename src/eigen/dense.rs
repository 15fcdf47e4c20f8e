//! Dense solver for every mode of a small model, used to cross-check the sparse solver.
//!
//! For a positive definite mass matrix the generalized problem `K phi = lambda M phi` is
//! reduced to standard form with the Cholesky factor `M = L L^T`: `C = L^{-1} K L^{-T}`,
//! `C y = lambda y`, `phi = L^{-T} y` (Golub & Van Loan, *Matrix Computations*, 4th ed.,
//! section 8.7.2), and `C` is solved with faer's symmetric eigen solver. The vectors come out
//! mass-normalised because `y` is orthonormal.
//!
//! If `M` is singular (massless degrees of freedom) the pencil has `n - rank(M)` infinite
//! eigenvalues. Then `M = V diag(d) V^T` is diagonalised, directions with `d_i <=`
//! [`MASSLESS_TOLERANCE`]` * max d` are taken as massless, and they are condensed statically
//! (exact for the finite eigenvalues: a massless direction carries no inertia force, so
//! `K_00 c + K_0r a = 0`):
//! `K_red = K_rr - K_r0 K_00^{-1} K_0r`, `(d_r^{-1/2} K_red d_r^{-1/2}) y = lambda y`,
//! `phi = V_r a + V_0 c` with `a = d_r^{-1/2} y`, `c = -K_00^{-1} K_0r a`. Only the `rank(M)`
//! finite eigenvalues are returned, and a note says so. If `K` is singular on the massless
//! directions (a massless mechanism) the problem has no meaningful solution and the solver
//! refuses.

use faer::linalg::triangular_solve::{
    solve_lower_triangular_in_place, solve_upper_triangular_in_place,
};
use faer::{Mat, MatRef, Par, Side};

use crate::error::{Error, Result};

use super::pencil::{AsSparse, backward_error, check_pencil};
use super::{ModeSet, normalise_signs};

/// Largest dimension the dense solver accepts (its memory grows as `n^2`, time as `n^3`).
pub const DENSE_LIMIT: usize = 6000;

/// Relative size below which an eigenvalue of `M` counts as zero (a massless direction).
pub const MASSLESS_TOLERANCE: f64 = 1e-12;

/// Every finite eigenpair of the sparse symmetric pencil `(stiffness, mass)`, computed densely.
///
/// For models up to [`DENSE_LIMIT`] degrees of freedom. See the module documentation for
/// the treatment of a singular mass matrix.
pub fn dense_eigen(stiffness: impl AsSparse, mass: impl AsSparse) -> Result<ModeSet> {
    let (stiffness, mass) = (stiffness.as_sparse(), mass.as_sparse());
    check_pencil(stiffness, mass)?;
    check_size(stiffness.nrows())?;
    dense_eigen_matrices(stiffness.to_dense().as_ref(), mass.to_dense().as_ref())
}

fn check_size(n: usize) -> Result<()> {
    if n > DENSE_LIMIT {
        return Err(Error::parameter(
            "stiffness",
            format!(
                "has {n} rows; the dense eigen solver is for models up to {DENSE_LIMIT} degrees \
                 of freedom (use shift_invert_lanczos)"
            ),
        ));
    }
    Ok(())
}

/// Every finite eigenpair of the dense symmetric pencil `(stiffness, mass)`.
///
/// Only the lower triangles are read. See [`dense_eigen`].
pub fn dense_eigen_matrices(stiffness: MatRef<'_, f64>, mass: MatRef<'_, f64>) -> Result<ModeSet> {
    let n = stiffness.nrows();
    if stiffness.ncols() != n || mass.nrows() != n || mass.ncols() != n || n == 0 {
        return Err(Error::parameter(
            "mass",
            format!(
                "stiffness ({} x {}) and mass ({} x {}) must be square, non-empty and of equal size",
                stiffness.nrows(),
                stiffness.ncols(),
                mass.nrows(),
                mass.ncols()
            ),
        ));
    }
    check_size(n)?;
    let k = symmetrised(stiffness);
    let m = symmetrised(mass);
    for (name, a) in [("stiffness", &k), ("mass", &m)] {
        for j in 0..n {
            if a.col_as_slice(j).iter().any(|v| !v.is_finite()) {
                return Err(Error::parameter(name, "has a non-finite entry"));
            }
        }
    }
    let mut notes = Vec::new();
    let (eigenvalues, mut vectors) = match cholesky_if_definite(&m) {
        Some(l) => reduce_with_cholesky(&k, l.as_ref())?,
        None => {
            let (values, vectors, massless) = condense_massless(&k, &m)?;
            notes.push(format!(
                "the mass matrix is singular: {massless} massless direction(s) were condensed \
                 statically; their infinite eigenvalues are not returned"
            ));
            (values, vectors)
        }
    };
    normalise_signs(&mut vectors);
    let residuals = dense_residuals(&k, &m, &eigenvalues, vectors.as_ref());
    Ok(ModeSet::of_pairs(eigenvalues, vectors, residuals, notes))
}

/// `(A + A^T) / 2` built from the lower triangle of `a` (the upper is ignored).
fn symmetrised(a: MatRef<'_, f64>) -> Mat<f64> {
    let n = a.nrows();
    Mat::from_fn(n, n, |i, j| if i >= j { a[(i, j)] } else { a[(j, i)] })
}

/// The Cholesky factor of `m` if `m` is numerically positive definite (every pivot above
/// [`MASSLESS_TOLERANCE`] times the largest diagonal entry).
fn cholesky_if_definite(m: &Mat<f64>) -> Option<Mat<f64>> {
    let n = m.nrows();
    let max_diag = (0..n).fold(0.0_f64, |a, i| a.max(m[(i, i)].abs()));
    if max_diag <= 0.0 {
        return None;
    }
    let llt = m.llt(Side::Lower).ok()?;
    let l = llt.L().to_owned();
    let min_pivot = (0..n).fold(f64::INFINITY, |a, i| a.min(l[(i, i)] * l[(i, i)]));
    (min_pivot > MASSLESS_TOLERANCE * max_diag).then_some(l)
}

fn symmetric_eigen(c: &Mat<f64>) -> Result<(Vec<f64>, Mat<f64>)> {
    let evd = c
        .self_adjoint_eigen(Side::Lower)
        .map_err(|e| Error::analysis(format!("dense symmetric eigen solver failed: {e:?}")))?;
    let s = evd.S();
    let values: Vec<f64> = (0..c.nrows()).map(|i| s[i]).collect();
    Ok((values, evd.U().to_owned()))
}

fn reduce_with_cholesky(k: &Mat<f64>, l: MatRef<'_, f64>) -> Result<(Vec<f64>, Mat<f64>)> {
    let n = k.nrows();
    // X = L^{-1} K, then C = L^{-1} X^T = L^{-1} K L^{-T}.
    let mut x = k.clone();
    solve_lower_triangular_in_place(l, x.as_mut(), Par::Seq);
    let mut c = x.transpose().to_owned();
    solve_lower_triangular_in_place(l, c.as_mut(), Par::Seq);
    let c = Mat::from_fn(n, n, |i, j| 0.5 * (c[(i, j)] + c[(j, i)]));
    let (values, mut y) = symmetric_eigen(&c)?;
    solve_upper_triangular_in_place(l.transpose(), y.as_mut(), Par::Seq);
    Ok((values, y))
}

/// The singular-mass path: returns (eigenvalues, vectors, number of massless directions).
fn condense_massless(k: &Mat<f64>, m: &Mat<f64>) -> Result<(Vec<f64>, Mat<f64>, usize)> {
    let n = k.nrows();
    let (d, v) = symmetric_eigen(m)?;
    let max_d = d.iter().fold(0.0_f64, |a, x| a.max(x.abs()));
    if d.iter().any(|&x| x < -MASSLESS_TOLERANCE * max_d) {
        return Err(Error::parameter(
            "mass",
            "is not positive semi-definite (it has a negative eigenvalue)",
        ));
    }
    let range: Vec<usize> = (0..n)
        .filter(|&i| d[i] > MASSLESS_TOLERANCE * max_d)
        .collect();
    let null: Vec<usize> = (0..n)
        .filter(|&i| d[i] <= MASSLESS_TOLERANCE * max_d)
        .collect();
    let r = range.len();
    if r == 0 {
        return Err(Error::analysis(
            "the mass matrix is zero: the model has no finite natural frequencies",
        ));
    }
    let vr = Mat::from_fn(n, r, |i, j| v[(i, range[j])]);
    let v0 = Mat::from_fn(n, null.len(), |i, j| v[(i, null[j])]);
    let krr = vr.transpose() * k * &vr;
    let k0r = v0.transpose() * k * &vr;
    let k00 = v0.transpose() * k * &v0;
    let k00 = Mat::from_fn(null.len(), null.len(), |i, j| {
        0.5 * (k00[(i, j)] + k00[(j, i)])
    });
    let max_k00 = (0..null.len()).fold(0.0_f64, |a, i| a.max(k00[(i, i)].abs()));
    let llt = k00.llt(Side::Lower).map_err(|_| massless_mechanism())?;
    let l = llt.L();
    let min_pivot = (0..null.len()).fold(f64::INFINITY, |a, i| a.min(l[(i, i)] * l[(i, i)]));
    if min_pivot.is_nan() || min_pivot <= 1e-12 * max_k00 {
        return Err(massless_mechanism());
    }
    // G = K_00^{-1} K_0r
    let mut g = k0r.clone();
    solve_lower_triangular_in_place(l, g.as_mut(), Par::Seq);
    solve_upper_triangular_in_place(l.transpose(), g.as_mut(), Par::Seq);
    let kred = &krr - k0r.transpose() * &g;
    let scale: Vec<f64> = range.iter().map(|&i| 1.0 / d[i].sqrt()).collect();
    let c = Mat::from_fn(r, r, |i, j| {
        0.5 * (kred[(i, j)] + kred[(j, i)]) * scale[i] * scale[j]
    });
    let (values, y) = symmetric_eigen(&c)?;
    let a = Mat::from_fn(r, r, |i, j| y[(i, j)] * scale[i]);
    let phi = &vr * &a - &v0 * (&g * &a);
    Ok((values, phi, null.len()))
}

fn massless_mechanism() -> Error {
    Error::analysis(
        "the stiffness matrix is singular on the massless degrees of freedom (a massless \
         mechanism): add stiffness or mass to them",
    )
}

fn dense_norm_1(a: &Mat<f64>) -> f64 {
    (0..a.ncols())
        .map(|j| a.col_as_slice(j).iter().map(|v| v.abs()).sum::<f64>())
        .fold(0.0, f64::max)
}

fn dense_residuals(k: &Mat<f64>, m: &Mat<f64>, lambda: &[f64], phi: MatRef<'_, f64>) -> Vec<f64> {
    let kp = k * phi;
    let mp = m * phi;
    let nk = dense_norm_1(k);
    let nm = dense_norm_1(m);
    (0..phi.ncols())
        .map(|j| {
            let p: Vec<f64> = (0..phi.nrows()).map(|i| phi[(i, j)]).collect();
            backward_error(
                kp.col_as_slice(j),
                mp.col_as_slice(j),
                &p,
                lambda[j],
                nk,
                nm,
            )
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn two_dof_closed_form() {
        // K = [[2, -1], [-1, 2]] k, M = I: lambda = 1, 3.
        let k = Mat::from_fn(2, 2, |i, j| if i == j { 2.0 } else { -1.0 });
        let m = Mat::<f64>::identity(2, 2);
        let modes = dense_eigen_matrices(k.as_ref(), m.as_ref()).unwrap();
        assert!((modes.eigenvalues[0] - 1.0).abs() < 1e-14);
        assert!((modes.eigenvalues[1] - 3.0).abs() < 1e-14);
        assert!(modes.max_residual() < 1e-14);
        assert!(modes.notes.is_empty());
    }

    #[test]
    fn massless_dof_is_condensed() {
        // Two springs k in series, mass m at the tip, massless middle node: one finite
        // eigenvalue k_eff / m = (k / 2) / m.
        let k = Mat::from_fn(2, 2, |i, j| match (i, j) {
            (0, 0) => 2.0,
            (1, 1) => 1.0,
            _ => -1.0,
        });
        let m = Mat::from_fn(2, 2, |i, j| if i == 1 && j == 1 { 3.0 } else { 0.0 });
        let modes = dense_eigen_matrices(k.as_ref(), m.as_ref()).unwrap();
        assert_eq!(modes.len(), 1);
        assert!((modes.eigenvalues[0] - 0.5 / 3.0).abs() < 1e-14);
        // Mass-normalised: 3 phi_1^2 = 1; middle node moves half as much.
        let phi = modes.vectors.col_as_slice(0);
        assert!((3.0 * phi[1] * phi[1] - 1.0).abs() < 1e-13);
        assert!((phi[0] - 0.5 * phi[1]).abs() < 1e-13);
        assert_eq!(modes.notes.len(), 1);
    }

    #[test]
    fn massless_mechanism_is_refused() {
        let k = Mat::from_fn(2, 2, |i, j| if i == 1 && j == 1 { 1.0 } else { 0.0 });
        let m = Mat::from_fn(2, 2, |i, j| if i == 1 && j == 1 { 1.0 } else { 0.0 });
        let e = dense_eigen_matrices(k.as_ref(), m.as_ref()).unwrap_err();
        assert!(e.to_string().contains("massless mechanism"), "{e}");
    }

    #[test]
    fn size_mismatch_is_a_parameter_error() {
        let k = Mat::<f64>::identity(2, 2);
        let m = Mat::<f64>::identity(3, 3);
        let e = dense_eigen_matrices(k.as_ref(), m.as_ref()).unwrap_err();
        assert_eq!(e.exit_code(), 2);
    }
}
