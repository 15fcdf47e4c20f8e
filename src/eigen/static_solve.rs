//! Static solution `K u = f` (gravity, point loads) on the planned sparse LDL^T factorisation.
//!
//! A singular stiffness (a mechanism, or a structure without enough supports) is detected by
//! the pivot ratio of the factorisation (see [`super::factor`]) and reported as an
//! [`Error::analysis`] that says the matrix is singular and names the degree of freedom where
//! it showed up. A factor object is kept so that several load cases, or a sequence of
//! stiffness matrices with the same pattern, reuse the symbolic analysis.

use faer::{Mat, MatRef};

use crate::error::{Error, Result};

use super::factor::{FactorInfo, SymmetricFactor};
use super::pencil::{SparseMatrix, check_symmetric};

/// A factorised stiffness matrix for repeated static solves.
#[derive(Debug)]
pub struct StaticSolver {
    factor: SymmetricFactor,
    info: FactorInfo,
}

impl StaticSolver {
    /// Plans (AMD ordering, symbolic analysis) and factorises `stiffness`, symmetric with both
    /// triangles stored. Fails with [`Error::analysis`] if it is singular.
    pub fn new(stiffness: SparseMatrix<'_>) -> Result<Self> {
        check_symmetric("stiffness", stiffness)?;
        let mut factor = SymmetricFactor::new(stiffness.symbolic(), 8)?;
        let info = factor.factorize(stiffness, None, 0.0)?;
        check_nonsingular(&info)?;
        Ok(Self { factor, info })
    }

    /// Refactorises numerically with new values on the same sparsity pattern (or a subset).
    pub fn refactorize(&mut self, stiffness: SparseMatrix<'_>) -> Result<()> {
        check_symmetric("stiffness", stiffness)?;
        let info = self.factor.factorize(stiffness, None, 0.0)?;
        check_nonsingular(&info)?;
        self.info = info;
        Ok(())
    }

    /// Pivot summary of the factorisation: the inertia (negative pivots mean `K` is not
    /// positive definite) and the worst pivot ratio (large values warn of a near-mechanism).
    pub fn info(&self) -> FactorInfo {
        self.info
    }

    /// Displacements `u` with `K u = loads`.
    pub fn solve(&mut self, loads: &[f64]) -> Result<Vec<f64>> {
        let n = self.factor.dim();
        if loads.len() != n {
            return Err(Error::parameter(
                "loads",
                format!("has {} entries, the stiffness has {n} rows", loads.len()),
            ));
        }
        if let Some(i) = loads.iter().position(|v| !v.is_finite()) {
            return Err(Error::parameter(
                "loads",
                format!("entry {i} is not finite ({})", loads[i]),
            ));
        }
        let mut x = Mat::from_fn(n, 1, |i, _| loads[i]);
        self.factor.solve_in_place(x.as_mut())?;
        Ok(x.col_as_slice(0).to_vec())
    }

    /// Solves for several load cases at once (one per column of `loads`).
    pub fn solve_many(&mut self, loads: MatRef<'_, f64>) -> Result<Mat<f64>> {
        let n = self.factor.dim();
        if loads.nrows() != n {
            return Err(Error::parameter(
                "loads",
                format!("has {} rows, the stiffness has {n}", loads.nrows()),
            ));
        }
        let mut x = loads.to_owned();
        self.factor.solve_in_place(x.as_mut())?;
        Ok(x)
    }
}

fn check_nonsingular(info: &FactorInfo) -> Result<()> {
    if info.is_singular() {
        return Err(Error::analysis(format!(
            "the stiffness matrix is singular (pivot ratio {:.1e} at degree of freedom {}): \
             the structure is a mechanism or is not supported against every rigid-body motion",
            info.max_pivot_ratio, info.worst_dof
        )));
    }
    Ok(())
}

/// Solves `K u = loads` once (plans, factorises and solves; see [`StaticSolver`]).
pub fn static_solve(stiffness: SparseMatrix<'_>, loads: &[f64]) -> Result<Vec<f64>> {
    StaticSolver::new(stiffness)?.solve(loads)
}

#[cfg(test)]
mod tests {
    use super::*;
    use faer::sparse::{SparseColMat, Triplet};

    /// Chain of `n` unit springs; `grounded` adds a spring from node 0 to ground.
    fn chain(n: usize, grounded: bool) -> SparseColMat<usize, f64> {
        let mut t = Vec::new();
        for i in 0..n - 1 {
            t.push(Triplet::new(i, i, 1.0));
            t.push(Triplet::new(i + 1, i + 1, 1.0));
            t.push(Triplet::new(i, i + 1, -1.0));
            t.push(Triplet::new(i + 1, i, -1.0));
        }
        if grounded {
            t.push(Triplet::new(0, 0, 1.0));
        }
        SparseColMat::try_new_from_triplets(n, n, &t).unwrap()
    }

    #[test]
    fn cantilever_chain_tip_load() {
        // Tip load 1 on a grounded chain of n unit springs: u_i = i + 1.
        let n = 50;
        let k = chain(n, true);
        let mut f = vec![0.0; n];
        f[n - 1] = 1.0;
        let u = static_solve(k.as_ref(), &f).unwrap();
        for (i, ui) in u.iter().enumerate() {
            assert!(
                (ui - (i + 1) as f64).abs() < 1e-10 * n as f64,
                "u[{i}] = {ui}"
            );
        }
    }

    #[test]
    fn free_chain_is_singular() {
        let k = chain(30, false);
        let e = static_solve(k.as_ref(), &[1.0; 30]).unwrap_err();
        let msg = e.to_string();
        assert!(msg.contains("singular"), "{msg}");
        assert!(msg.contains("mechanism"), "{msg}");
        assert_eq!(e.exit_code(), 1);
    }

    #[test]
    fn wrong_load_length_is_a_parameter_error() {
        let k = chain(5, true);
        let e = static_solve(k.as_ref(), &[1.0; 4]).unwrap_err();
        assert_eq!(e.exit_code(), 2);
        assert!(e.to_string().contains("loads"));
    }

    #[test]
    fn refactorize_reuses_the_pattern() {
        let n = 10;
        let mut solver = StaticSolver::new(chain(n, true).as_ref()).unwrap();
        let mut f = vec![0.0; n];
        f[n - 1] = 1.0;
        let u1 = solver.solve(&f).unwrap();
        // Doubling every spring halves the displacement.
        let k2 = chain(n, true);
        let vals: Vec<f64> = k2.val().iter().map(|v| 2.0 * v).collect();
        let k2 = SparseColMat::new(k2.symbolic().to_owned().unwrap(), vals);
        solver.refactorize(k2.as_ref()).unwrap();
        let u2 = solver.solve(&f).unwrap();
        for (a, b) in u1.iter().zip(&u2) {
            assert!((a - 2.0 * b).abs() < 1e-12 * a.abs());
        }
        assert_eq!(solver.info().inertia.negative, 0);
    }
}
