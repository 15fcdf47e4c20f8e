//! Spring-mass chains for the unit tests of the reductions (test builds only).

use faer::sparse::{SparseColMat, Triplet};

/// A chain of `n` masses joined by unit springs: stiffness and mass matrices. `mass(j)` is
/// the mass of DOF `j`. With `wall_before_first` DOF 0 is also tied to a wall by a unit
/// spring (fixed-free chain), otherwise both ends are free.
pub(crate) fn spring_chain(
    n: usize,
    wall_before_first: bool,
    mass: impl Fn(usize) -> f64,
) -> (SparseColMat<usize, f64>, SparseColMat<usize, f64>) {
    let mut k = Vec::new();
    let mut m = Vec::new();
    for i in 0..n {
        let left = if i > 0 || wall_before_first { 1.0 } else { 0.0 };
        let right = if i + 1 < n { 1.0 } else { 0.0 };
        k.push(Triplet::new(i, i, left + right));
        m.push(Triplet::new(i, i, mass(i)));
        if i + 1 < n {
            k.push(Triplet::new(i, i + 1, -1.0));
            k.push(Triplet::new(i + 1, i, -1.0));
        }
    }
    (
        SparseColMat::try_new_from_triplets(n, n, &k).unwrap(),
        SparseColMat::try_new_from_triplets(n, n, &m).unwrap(),
    )
}

/// A free-free chain of `n` masses (mass 1 + 0.1 j) joined by unit springs.
pub(crate) fn free_free_chain(n: usize) -> (SparseColMat<usize, f64>, SparseColMat<usize, f64>) {
    spring_chain(n, false, |j| 1.0 + 0.1 * j as f64)
}
