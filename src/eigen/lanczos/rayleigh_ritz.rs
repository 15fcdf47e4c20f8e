//! The final Rayleigh-Ritz step on `(K, M)`: M-orthonormal vectors, Rayleigh-quotient
//! eigenvalues and backward errors for the pairs a solve returns.

use faer::linalg::matmul::matmul;
use faer::{Accum, Mat, Par};

use crate::error::{Error, Result};

use super::super::dense::dense_eigen_matrices;
use super::super::pencil::{backward_error, sym_matmul};
use super::super::{ModeSet, normalise_signs};
use super::Run;

impl Run<'_> {
    /// Rayleigh-Ritz of `(K, M)` on the columns of `x` (with `mx = M x`); returns the mode set with
    /// Rayleigh-quotient eigenvalues, M-orthonormal vectors and backward errors.
    pub(super) fn rayleigh_ritz(&mut self, x: Mat<f64>, mx: Mat<f64>) -> Result<ModeSet> {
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
        Ok(ModeSet::of_pairs(
            eigenvalues,
            vectors,
            residuals,
            Vec::new(),
        ))
    }
}
