//! Guyan static condensation (Guyan, AIAA J. 3(2), 1965; Irons 1965).
//!
//! The equations are split into boundary DOFs `b` (kept) and interior DOFs `i` (condensed).
//! With no inertia on the interior, `K_ii u_i + K_ib u_b = 0`, so the interior follows the
//! boundary through the *constraint modes*
//!
//! ```text
//! u = T_G u_b,   T_G = [ I ; Psi ],   Psi = -K_ii^{-1} K_ib,
//! ```
//!
//! one static shape per boundary DOF (unit displacement there, zero on the other boundary
//! DOFs, interior in equilibrium). The reduced matrices are `K_G = T_G^T K T_G =
//! K_bb + K_bi Psi` (the exact static stiffness of the structure seen at the boundary) and
//! `M_G = T_G^T M T_G`. Statics with boundary loads are reproduced exactly, and with
//! interior loads too when the load is reduced consistently (`f_G = T_G^T f`). Dynamics are
//! only approximated: interior inertia is carried by static shapes, which overestimates every
//! frequency (Rayleigh-Ritz) and can misplace modes dominated by interior motion badly; that
//! is what [`super::craig_bampton()`] corrects.
//!
//! `K_ii` is factorised once (sparse LDL^T with AMD ordering from [`crate::eigen`]) and the
//! `n_b` constraint modes come from one multi-right-hand-side solve. `K_ii` is nonsingular
//! whenever the structure with its boundary fixed is not a mechanism.

use faer::Mat;
use faer::sparse::SparseColMat;

use crate::eigen::pencil::{norm_inf, sym_matmul};
use crate::eigen::{FactorInfo, SparseMatrix, StaticSolver};
use crate::error::{Error, Result};

use super::Reduction;
use super::partition::Partition;
use super::projection::Condensation;

/// The constraint modes `Psi = -K_ii^{-1} K_ib` and how accurately they were computed.
#[derive(Debug, Clone)]
pub struct ConstraintModes {
    /// `Psi`, `n_i x n_b`: column `j` is the interior displacement for a unit displacement of
    /// boundary DOF `j` with the other boundary DOFs fixed.
    pub shapes: Mat<f64>,
    /// Relative residual `||K_ii Psi + K_ib||_inf / (||K_ii||_inf ||Psi||_inf + ||K_ib||_inf)`
    /// (largest over the columns); of order `1e-15` for a well-conditioned `K_ii`.
    pub residual: f64,
    /// Pivot summary of the factorisation of `K_ii` (a large pivot ratio warns of a
    /// near-mechanism of the interior).
    pub factor: FactorInfo,
}

/// Computes the constraint modes from `K_ii` (sparse, both triangles) and `K_ib` (dense).
pub fn constraint_modes(kii: &SparseColMat<usize, f64>, kib: &Mat<f64>) -> Result<ConstraintModes> {
    Ok(constraint_modes_and_solver(kii, kib)?.0)
}

/// [`constraint_modes`] and the factorisation of `K_ii` (for further interior solves).
pub fn constraint_modes_and_solver(
    kii: &SparseColMat<usize, f64>,
    kib: &Mat<f64>,
) -> Result<(ConstraintModes, StaticSolver)> {
    let mut solver = StaticSolver::new(kii.as_ref()).map_err(|e| {
        Error::analysis(format!(
            "cannot condense the interior: its stiffness K_ii (boundary fixed) is singular, so \
             the structure with the boundary held is a mechanism; add boundary nodes or \
             supports ({e})"
        ))
    })?;
    let mut shapes = solver.solve_many(kib.as_ref())?;
    for j in 0..shapes.ncols() {
        for v in shapes.col_as_slice_mut(j) {
            *v = -*v;
        }
    }
    let residual = solve_residual(kii.as_ref(), &shapes, kib);
    let factor = solver.info();
    Ok((
        ConstraintModes {
            shapes,
            residual,
            factor,
        },
        solver,
    ))
}

fn solve_residual(kii: SparseMatrix<'_>, psi: &Mat<f64>, kib: &Mat<f64>) -> f64 {
    let mut r = kib.clone();
    sym_matmul(r.as_mut(), kii, psi.as_ref(), 1.0, true);
    let norm_k = norm_inf(kii);
    let mut worst: f64 = 0.0;
    for j in 0..r.ncols() {
        let max = |s: &[f64]| s.iter().fold(0.0_f64, |a, v| a.max(v.abs()));
        let denom = norm_k * max(psi.col_as_slice(j)) + max(kib.col_as_slice(j));
        if denom > 0.0 {
            worst = worst.max(max(r.col_as_slice(j)) / denom);
        }
    }
    worst
}

/// Guyan reduction of `(stiffness, mass)` (symmetric, both triangles stored) onto the
/// equations `boundary` (the rows of the reduced matrices, in that order).
pub fn guyan(
    stiffness: SparseMatrix<'_>,
    mass: SparseMatrix<'_>,
    boundary: &[usize],
) -> Result<Reduction> {
    let partition = Partition::new(stiffness.nrows(), boundary)?;
    let kii = partition.interior_block(stiffness)?;
    let kib = partition.coupling_block(stiffness)?;
    let modes = constraint_modes(&kii, &kib)?;
    Condensation {
        stiffness,
        mass,
        partition: &partition,
        constraint: &modes,
    }
    .guyan()
}

#[cfg(test)]
mod tests {
    use super::*;
    use faer::sparse::Triplet;

    /// A fixed-free chain of `n` unit springs and unit masses (DOF 0 next to the wall).
    fn chain(n: usize) -> (SparseColMat<usize, f64>, SparseColMat<usize, f64>) {
        crate::reduce::test_chains::spring_chain(n, true, |_| 1.0)
    }

    #[test]
    fn chain_condensed_to_its_tip_has_the_series_stiffness() {
        // n unit springs in series: tip stiffness 1/n. Interior of the constraint mode: the
        // linear ramp u_j = (j + 1)/n.
        let n = 7;
        let (k, m) = chain(n);
        let r = guyan(k.as_ref(), m.as_ref(), &[n - 1]).unwrap();
        assert!((r.stiffness[(0, 0)] - 1.0 / n as f64).abs() < 1e-14);
        // Consistent mass of the ramp: sum ((j+1)/n)^2.
        let expected: f64 = (1..=n).map(|j| (j as f64 / n as f64).powi(2)).sum();
        assert!((r.mass[(0, 0)] - expected).abs() < 1e-13);
        for j in 0..n {
            assert!((r.transformation[(j, 0)] - (j + 1) as f64 / n as f64).abs() < 1e-14);
        }
        assert!(r.diagnostics.constraint_residual < 1e-14);
    }

    #[test]
    fn mechanism_interior_is_an_analysis_error() {
        // Free-free chain: with only the middle DOF as boundary the two ends still connect
        // to it, but a free chain with boundary at one end and a disconnected interior DOF is
        // a mechanism.
        let k = SparseColMat::try_new_from_triplets(
            3,
            3,
            &[
                Triplet::new(0, 0, 1.0),
                Triplet::new(0, 1, -1.0),
                Triplet::new(1, 0, -1.0),
                Triplet::new(1, 1, 1.0),
                Triplet::new(2, 2, 0.0),
            ],
        )
        .unwrap();
        let m = SparseColMat::try_new_from_triplets(
            3,
            3,
            &[
                Triplet::new(0, 0, 1.0),
                Triplet::new(1, 1, 1.0),
                Triplet::new(2, 2, 1.0),
            ],
        )
        .unwrap();
        let e = guyan(k.as_ref(), m.as_ref(), &[0]).unwrap_err();
        assert!(e.to_string().contains("mechanism"), "{e}");
    }
}
