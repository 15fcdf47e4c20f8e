//! Modal damping matrix of a reduced model.
//!
//! With the mass-normalised modes `Phi` of the reduced pencil (`Phi^T M Phi = I`,
//! `Phi^T K Phi = diag(omega_k^2)`), the damping matrix that gives every elastic mode the
//! damping ratio `zeta` and leaves the rigid-body modes undamped is
//!
//! ```text
//! C = (M Phi_e) diag(2 zeta omega_k) (M Phi_e)^T
//! ```
//!
//! summed over the elastic modes `e` only (Craig & Kurdila, *Fundamentals of Structural
//! Dynamics*, 2nd ed., sec. 10.6): then `Phi^T C Phi = diag(2 zeta omega_k)` with zeros for
//! the rigid-body modes, so free rigid motion (the spinning wheel) is not damped. `C` is
//! symmetric positive semi-definite and dense.
//!
//! Rigid-body modes are the eigenvalues with `|lambda| <= RIGID_BODY_TOLERANCE * lambda_max`.
//! The modes are those of the reduced model as exported (the free frame); once supports are
//! attached the supported modes are no longer exactly diagonal in `C`, which is the usual
//! approximation of modal damping in a multibody code.

use faer::linalg::matmul::matmul;
use faer::{Accum, Mat, Par};

use crate::eigen::dense_eigen_matrices;
use crate::error::{Error, Result};

use super::projection::symmetrise;

/// Relative eigenvalue size below which a mode counts as a rigid-body mode.
pub const RIGID_BODY_TOLERANCE: f64 = 1e-9;

/// A modal damping matrix and how it was built.
#[derive(Debug, Clone, PartialEq)]
pub struct ModalDamping {
    /// Damping ratio of every elastic mode (fraction of critical).
    pub ratio: f64,
    /// Number of modes treated as rigid-body modes (left undamped).
    pub rigid_body_modes: usize,
    /// The damping matrix, N s/m (and N s/rad, N m s/rad), same rows as `K` and `M`.
    pub matrix: Mat<f64>,
}

/// Builds the modal damping matrix for the reduced pencil `(stiffness, mass)` (dense,
/// symmetric, `mass` positive definite) and damping ratio `ratio` in `[0, 1)`.
pub fn modal_damping(stiffness: &Mat<f64>, mass: &Mat<f64>, ratio: f64) -> Result<ModalDamping> {
    if !(ratio.is_finite() && (0.0..1.0).contains(&ratio)) {
        return Err(Error::parameter(
            "damping ratio",
            format!("must be in [0, 1) (fraction of critical), got {ratio}"),
        ));
    }
    let modes = dense_eigen_matrices(stiffness.as_ref(), mass.as_ref())?;
    if modes.len() != stiffness.nrows() {
        return Err(Error::analysis(
            "modal damping needs a positive definite reduced mass matrix",
        ));
    }
    let lambda_max = modes
        .eigenvalues
        .iter()
        .fold(0.0_f64, |a, l| a.max(l.abs()));
    let n = stiffness.nrows();
    let rigid = modes
        .eigenvalues
        .iter()
        .filter(|l| l.abs() <= RIGID_BODY_TOLERANCE * lambda_max)
        .count();
    // M Phi_e scaled by sqrt(2 zeta omega) on each side.
    let mut mphi = Mat::<f64>::zeros(n, n);
    matmul(
        mphi.as_mut(),
        Accum::Replace,
        mass.as_ref(),
        modes.vectors.as_ref(),
        1.0,
        Par::Seq,
    );
    let mut scaled = Mat::<f64>::zeros(n, n - rigid);
    for (k, col) in (rigid..n).enumerate() {
        let lambda = modes.eigenvalues[col];
        if lambda < 0.0 {
            return Err(Error::analysis(format!(
                "the reduced model has a negative eigenvalue {lambda:.3e} rad^2/s^2 above the \
                 rigid-body tolerance: it is not positive semi-definite"
            )));
        }
        let w = (2.0 * ratio * lambda.sqrt()).sqrt();
        let src = mphi.col_as_slice(col);
        for (d, s) in scaled.col_as_slice_mut(k).iter_mut().zip(src) {
            *d = w * s;
        }
    }
    let mut matrix = Mat::<f64>::zeros(n, n);
    matmul(
        matrix.as_mut(),
        Accum::Replace,
        scaled.as_ref(),
        scaled.transpose(),
        1.0,
        Par::Seq,
    );
    symmetrise(&mut matrix);
    Ok(ModalDamping {
        ratio,
        rigid_body_modes: rigid,
        matrix,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Free-free 3-mass chain: one rigid-body mode.
    fn pencil() -> (Mat<f64>, Mat<f64>) {
        let k = Mat::from_fn(3, 3, |i, j| match (i, j) {
            (0, 0) | (2, 2) => 100.0,
            (1, 1) => 200.0,
            (0, 1) | (1, 0) | (1, 2) | (2, 1) => -100.0,
            _ => 0.0,
        });
        let m = Mat::from_fn(3, 3, |i, j| if i == j { 1.0 + i as f64 } else { 0.0 });
        (k, m)
    }

    #[test]
    fn elastic_modes_get_the_ratio_and_the_rigid_mode_none() {
        let (k, m) = pencil();
        let d = modal_damping(&k, &m, 0.05).unwrap();
        assert_eq!(d.rigid_body_modes, 1);
        let modes = dense_eigen_matrices(k.as_ref(), m.as_ref()).unwrap();
        let phi = &modes.vectors;
        let modal = phi.transpose() * &d.matrix * phi;
        for a in 0..3 {
            for b in 0..3 {
                let expected = if a == b && a >= 1 {
                    2.0 * 0.05 * modes.eigenvalues[a].sqrt()
                } else {
                    0.0
                };
                assert!(
                    (modal[(a, b)] - expected).abs() < 1e-12,
                    "{a} {b} {}",
                    modal[(a, b)]
                );
            }
        }
    }

    #[test]
    fn ratio_outside_range_is_rejected() {
        let (k, m) = pencil();
        for bad in [-0.1, 1.0, f64::NAN] {
            let e = modal_damping(&k, &m, bad).unwrap_err().to_string();
            assert!(e.contains("damping ratio"), "{e}");
        }
    }
}
