//! The Ritz projection `K_r = T^T K T`, `M_r = T^T M T` with the dense `n x (n_b + m)`
//! transformation `T = [I 0; Psi Phi]` and the sparse `K`, `M`: `K T` is a sparse-times-dense
//! product (cost `nnz(K) (n_b + m)`), `T^T (K T)` a dense product of thin matrices; no
//! `n x n` dense matrix is ever formed. The results are symmetrised (`(A + A^T) / 2`) to
//! remove rounding asymmetry.

use faer::linalg::matmul::matmul;
use faer::{Accum, Mat, MatRef, Par};

use crate::eigen::pencil::sym_matmul;
use crate::eigen::{ModeSet, SparseMatrix};
use crate::error::{Error, Result};

use super::guyan::ConstraintModes;
use super::partition::Partition;
use super::{Diagnostics, Method, Reduction};

/// Interior vectors (zero on the boundary) of a reduction: `n_i x m`, mass-normalised and
/// `K_ii`-orthogonal, with their eigenvalues (fixed-interface modes) or Ritz values.
#[derive(Debug, Clone, Copy)]
pub(crate) struct InteriorBasis<'a> {
    pub vectors: &'a Mat<f64>,
    pub eigenvalues: &'a [f64],
    /// Largest backward error of the eigenvectors among them (0 for Ritz vectors only).
    pub residual: f64,
}

impl<'a> From<&'a ModeSet> for InteriorBasis<'a> {
    fn from(modes: &'a ModeSet) -> Self {
        Self {
            vectors: &modes.vectors,
            eigenvalues: &modes.eigenvalues,
            residual: modes.max_residual(),
        }
    }
}

/// A pencil partitioned into boundary and interior with its constraint modes: what every
/// reduction projects.
#[derive(Clone, Copy)]
pub(crate) struct Condensation<'a> {
    pub stiffness: SparseMatrix<'a>,
    pub mass: SparseMatrix<'a>,
    pub partition: &'a Partition,
    pub constraint: &'a ConstraintModes,
}

impl Condensation<'_> {
    /// The Guyan reduction: the projection onto the constraint modes alone.
    pub(crate) fn guyan(&self) -> Result<Reduction> {
        project(self, None, Method::Guyan, Vec::new())
    }
}

/// Builds `T` from the constraint modes and (optionally) interior vectors, and projects
/// the stiffness and mass of `base` onto it.
pub(crate) fn project(
    base: &Condensation<'_>,
    fixed_interface: Option<InteriorBasis<'_>>,
    method: Method,
    notes: Vec<String>,
) -> Result<Reduction> {
    let Condensation {
        stiffness,
        mass,
        partition,
        constraint,
    } = *base;
    let n = partition.len();
    if stiffness.nrows() != n || mass.nrows() != n {
        return Err(Error::parameter(
            "mass",
            format!(
                "stiffness is {0} x {0} and mass {1} x {1}, the partition has {n} equations",
                stiffness.nrows(),
                mass.nrows()
            ),
        ));
    }
    let nb = partition.boundary().len();
    let nm = fixed_interface.map_or(0, |b| b.vectors.ncols());
    let r = nb + nm;
    let mut t = Mat::<f64>::zeros(n, r);
    for (kb, &eq) in partition.boundary().iter().enumerate() {
        t[(eq, kb)] = 1.0;
        let psi = constraint.shapes.col_as_slice(kb);
        let col = t.col_as_slice_mut(kb);
        for (ki, &eqi) in partition.interior().iter().enumerate() {
            col[eqi] = psi[ki];
        }
    }
    if let Some(modes) = fixed_interface {
        for k in 0..nm {
            let phi = modes.vectors.col_as_slice(k);
            let col = t.col_as_slice_mut(nb + k);
            for (ki, &eqi) in partition.interior().iter().enumerate() {
                col[eqi] = phi[ki];
            }
        }
    }
    let stiffness_r = congruence(stiffness, t.as_ref());
    let mass_r = congruence(mass, t.as_ref());
    let (fixed_interface_eigenvalues, fixed_interface_residual) = match fixed_interface {
        Some(b) => (b.eigenvalues.to_vec(), b.residual),
        None => (Vec::new(), 0.0),
    };
    Ok(Reduction {
        method,
        boundary_equations: partition.boundary().to_vec(),
        transformation: t,
        stiffness: stiffness_r,
        mass: mass_r,
        fixed_interface_eigenvalues,
        diagnostics: Diagnostics {
            constraint_residual: constraint.residual,
            interior_pivot_ratio: constraint.factor.max_pivot_ratio,
            fixed_interface_residual,
            notes,
        },
    })
}

/// `T^T A T` for a symmetric sparse `A` (both triangles stored), symmetrised.
pub(crate) fn congruence(a: SparseMatrix<'_>, t: MatRef<'_, f64>) -> Mat<f64> {
    let mut at = Mat::<f64>::zeros(t.nrows(), t.ncols());
    sym_matmul(at.as_mut(), a, t, 1.0, false);
    let mut out = Mat::<f64>::zeros(t.ncols(), t.ncols());
    matmul(
        out.as_mut(),
        Accum::Replace,
        t.transpose(),
        at.as_ref(),
        1.0,
        Par::Seq,
    );
    symmetrise(&mut out);
    out
}

/// Replaces `a` by `(a + a^T) / 2`.
pub(crate) fn symmetrise(a: &mut Mat<f64>) {
    let n = a.nrows();
    for j in 0..n {
        for i in (j + 1)..n {
            let v = 0.5 * (a[(i, j)] + a[(j, i)]);
            a[(i, j)] = v;
            a[(j, i)] = v;
        }
    }
}
