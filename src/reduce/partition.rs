//! Partition of the equations into boundary (`b`) and interior (`i`) sets and extraction of
//! the blocks `A_ii` (sparse) and `A_ib` (dense) of a symmetric sparse matrix.

use faer::Mat;
use faer::sparse::{SparseColMat, SymbolicSparseColMat};

use crate::eigen::SparseMatrix;
use crate::error::{Error, Result};

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Slot {
    Boundary(usize),
    Interior(usize),
}

/// Boundary and interior equations of a system of `n` equations.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Partition {
    boundary: Vec<usize>,
    interior: Vec<usize>,
    slot: Vec<Slot>,
}

impl Partition {
    /// The partition with boundary equations `boundary` (in that order; the interior keeps the
    /// equation order). Fails on an out-of-range or repeated equation, an empty boundary or an
    /// empty interior.
    pub fn new(n: usize, boundary: &[usize]) -> Result<Self> {
        if boundary.is_empty() {
            return Err(Error::parameter("boundary", "has no degree of freedom"));
        }
        let mut slot: Vec<Option<Slot>> = vec![None; n];
        for (k, &eq) in boundary.iter().enumerate() {
            if eq >= n {
                return Err(Error::parameter(
                    "boundary",
                    format!("equation {eq} is out of range (the system has {n})"),
                ));
            }
            if slot[eq].is_some() {
                return Err(Error::parameter(
                    "boundary",
                    format!("equation {eq} is listed twice"),
                ));
            }
            slot[eq] = Some(Slot::Boundary(k));
        }
        let mut interior = Vec::with_capacity(n - boundary.len());
        let slot: Vec<Slot> = slot
            .into_iter()
            .enumerate()
            .map(|(eq, s)| {
                s.unwrap_or_else(|| {
                    interior.push(eq);
                    Slot::Interior(interior.len() - 1)
                })
            })
            .collect();
        if interior.is_empty() {
            return Err(Error::parameter(
                "boundary",
                "contains every degree of freedom: there is nothing to reduce",
            ));
        }
        Ok(Self {
            boundary: boundary.to_vec(),
            interior,
            slot,
        })
    }

    /// Number of equations.
    pub fn len(&self) -> usize {
        self.slot.len()
    }

    /// Whether there are no equations (never true for a valid partition).
    pub fn is_empty(&self) -> bool {
        self.slot.is_empty()
    }

    /// Boundary equations, in boundary order.
    pub fn boundary(&self) -> &[usize] {
        &self.boundary
    }

    /// Interior equations, ascending.
    pub fn interior(&self) -> &[usize] {
        &self.interior
    }

    /// `A_ii`: the interior block of `a` as a sparse matrix (both triangles, as stored in `a`).
    pub fn interior_block(&self, a: SparseMatrix<'_>) -> Result<SparseColMat<usize, f64>> {
        self.check_dim(a)?;
        let ni = self.interior.len();
        let mut col_ptr = Vec::with_capacity(ni + 1);
        let mut row_idx = Vec::new();
        let mut values = Vec::new();
        col_ptr.push(0);
        for &eq in &self.interior {
            let rows = a.row_idx_of_col_raw(eq);
            let vals = a.val_of_col(eq);
            for (&r, &v) in rows.iter().zip(vals) {
                if let Slot::Interior(k) = self.slot[r] {
                    row_idx.push(k);
                    values.push(v);
                }
            }
            col_ptr.push(row_idx.len());
        }
        // Rows stay sorted: the interior renumbering is monotone.
        let symbolic = SymbolicSparseColMat::new_checked(ni, ni, col_ptr, None, row_idx);
        Ok(SparseColMat::new(symbolic, values))
    }

    /// `A_ib`: the interior-boundary coupling block of `a` as a dense `n_i x n_b` matrix.
    pub fn coupling_block(&self, a: SparseMatrix<'_>) -> Result<Mat<f64>> {
        self.check_dim(a)?;
        let mut out = Mat::<f64>::zeros(self.interior.len(), self.boundary.len());
        for (kb, &eq) in self.boundary.iter().enumerate() {
            let rows = a.row_idx_of_col_raw(eq);
            let vals = a.val_of_col(eq);
            for (&r, &v) in rows.iter().zip(vals) {
                if let Slot::Interior(k) = self.slot[r] {
                    out[(k, kb)] += v;
                }
            }
        }
        Ok(out)
    }

    fn check_dim(&self, a: SparseMatrix<'_>) -> Result<()> {
        if a.nrows() != self.len() || a.ncols() != self.len() {
            return Err(Error::parameter(
                "matrix",
                format!(
                    "is {} x {}, the partition has {} equations",
                    a.nrows(),
                    a.ncols(),
                    self.len()
                ),
            ));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use faer::sparse::Triplet;

    fn matrix() -> SparseColMat<usize, f64> {
        // Dense symmetric 4x4 with a(i, j) = 10 i + j + 1 for i >= j, one zero pair.
        let mut t = Vec::new();
        for i in 0..4 {
            for j in 0..4 {
                let (a, b) = if i >= j { (i, j) } else { (j, i) };
                if (a, b) == (3, 1) {
                    continue;
                }
                t.push(Triplet::new(i, j, (10 * a + b + 1) as f64));
            }
        }
        SparseColMat::try_new_from_triplets(4, 4, &t).unwrap()
    }

    #[test]
    fn blocks_match_the_dense_matrix() {
        let a = matrix();
        let d = a.to_dense();
        let p = Partition::new(4, &[2, 0]).unwrap();
        assert_eq!(p.interior(), &[1, 3]);
        let aii = p.interior_block(a.as_ref()).unwrap().to_dense();
        let aib = p.coupling_block(a.as_ref()).unwrap();
        for (ki, &i) in p.interior().iter().enumerate() {
            for (kj, &j) in p.interior().iter().enumerate() {
                assert_eq!(aii[(ki, kj)], d[(i, j)]);
            }
            for (kb, &b) in p.boundary().iter().enumerate() {
                assert_eq!(aib[(ki, kb)], d[(i, b)]);
            }
        }
    }

    #[test]
    fn bad_partitions_are_rejected() {
        assert!(Partition::new(4, &[]).is_err());
        assert!(
            Partition::new(4, &[4])
                .unwrap_err()
                .to_string()
                .contains("out of range")
        );
        assert!(
            Partition::new(4, &[1, 1])
                .unwrap_err()
                .to_string()
                .contains("twice")
        );
        assert!(
            Partition::new(2, &[0, 1])
                .unwrap_err()
                .to_string()
                .contains("nothing to reduce")
        );
        let p = Partition::new(3, &[0]).unwrap();
        assert!(p.interior_block(matrix().as_ref()).is_err());
    }
}
