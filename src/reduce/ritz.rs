//! Load-dependent Ritz reduction: Guyan's constraint modes enriched with interior vectors that
//! are the static responses of the interior (boundary held) to the inertia of the structure's
//! own low-frequency motion (Wilson, Yuan & Dickens, *Dynamic analysis by direct
//! superposition of Ritz vectors*, Earthq. Eng. Struct. Dyn. 10, 1982; Craig & Hale,
//! *Block-Krylov component synthesis method for structural model reduction*, J. Guid. Control
//! Dyn. 11(6), 1988).
//!
//! # The vectors
//! The lowest elastic modes `g` of the Guyan-reduced frame, free and supported (the held
//! boundary DOFs removed), describe how the boundary moves in the global modes. Their
//! interior inertia load is `f_i = [M T_G g]_i = (M_ib + M_ii Psi) g`, and the interior's
//! static response with the boundary held is the first block
//!
//! ```text
//! X_1 = K_ii^{-1} (M_ib + M_ii Psi) G,    X_{k+1} = K_ii^{-1} M_ii X_k,
//! ```
//!
//! the block-Krylov sequence of the fixed-interface pencil started from those loads. `G` holds
//! the lowest `guyan_modes` elastic modes of each case and every further mode of the last one's
//! cluster (within [`CLUSTER_TOLERANCE`] relative in frequency): the wheel is cyclically
//! symmetric, its Guyan modes come in degenerate pairs, and a cut inside a pair would make the
//! basis depend on which vectors of the pair the eigen solver returned (and so on the boundary
//! order). Every
//! block is `M_ii`-orthonormalised against the earlier vectors (modified Gram-Schmidt, twice)
//! and deflated (a vector whose `M_ii`-norm drops below `1e-8` of its norm before the
//! projection adds nothing new). Optionally the exact fixed-interface modes of a frequency band
//! come first (for local modes inside the band the Krylov vectors do not reach). Finally the
//! interior basis is rotated onto the Ritz vectors of `(X^T K_ii X, X^T M_ii X)`, so the reduced
//! matrices have the Craig-Bampton structure (`K_r = [K_G 0; 0 Lambda]`, `M_r = [M_G M_bm;
//! M_mb I]`, boundary DOFs physical); `Lambda` holds Ritz approximations of fixed-interface
//! eigenvalues.
//!
//! Like Craig-Bampton this is a Rayleigh-Ritz reduction: every reduced eigenvalue bounds the
//! exact one of the same index from above, and statics are exact (`K_bm = 0` because the
//! interior vectors vanish on the boundary and the constraint modes are in equilibrium).
//!
//! # How many blocks: the error estimate
//! After each block the reduced frame's lowest `guyan_modes` elastic modes `(lambda, v)` of
//! both cases (free and supported, whole clusters as for the start loads) are computed, with interior displacement
//! `u_i = Psi u_b + X q`. Their interior residual `r_i = K_ii X q - lambda [M T v]_i` (the
//! interior rows of `(K - lambda M) T v`; the boundary rows are in the Ritz space) gives the
//! first-order estimate of the relative frequency error
//!
//! ```text
//! eps = r_i^T K_ii^{-1} r_i / (2 lambda)      (v mass-normalised),
//! ```
//!
//! the energy of one inverse-iteration correction of the interior with the boundary held.
//! Blocks are added until the largest `eps` is below the target (default 0.1 %) or the block
//! limit is reached. On the shipped wheel the estimate is within 15 % of the true error of the
//! first ten elastic modes (measured against the full model's modes, see the tests). It is an
//! estimate, not a bound: it does not see modes the start loads do not excite at all (local
//! member modes without boundary coupling), which is what the band option is for.

use faer::linalg::matmul::matmul;
use faer::{Accum, Mat, MatRef, Par};

use crate::eigen::pencil::sym_matmul;
use crate::eigen::{LanczosOptions, SparseMatrix, StaticSolver, dense_eigen_matrices};
use crate::eigen::{ModeSet, shift_invert_lanczos};
use crate::error::{Error, Result};

use super::check::RIGID_BODY_HZ;
use super::guyan::constraint_modes_and_solver;
use super::partition::Partition;
use super::projection::{Condensation, InteriorBasis, congruence, project};
use super::{Method, Reduction};

/// Relative `M_ii`-norm below which a new vector counts as dependent on the earlier ones.
pub const DEFLATION_TOLERANCE: f64 = 1e-8;

/// Default target of the error estimate: 0.1 % on the frequencies.
pub const DEFAULT_TARGET_ERROR: f64 = 1e-3;

/// Default number of elastic Guyan modes per case whose inertia loads start the vectors.
pub const DEFAULT_GUYAN_MODES: usize = 10;

/// Relative frequency spread within which Guyan modes count as one cluster. The start vectors
/// and the modes the error estimate watches never end inside a cluster: after the lowest
/// `guyan_modes` elastic modes, every further mode within this relative distance of the last
/// one taken is taken too. A cyclically symmetric frame (the wheel) has degenerate pairs whose
/// computed frequencies differ only by rounding (below `1e-10` relative on the mini wheel of the
/// tests); which vectors of a pair the eigen solver returns depends on rounding (and on the
/// boundary order), while the pair's span does not, so taking whole clusters makes the Ritz
/// space independent of the boundary order. Distinct modes closer than this only add a vector.
pub const CLUSTER_TOLERANCE: f64 = 1e-6;

/// Most Krylov blocks the error estimate may ask for.
pub const MAX_BLOCKS: usize = 4;

/// Options of [`load_dependent_ritz`].
#[derive(Debug, Clone, PartialEq)]
pub struct RitzOptions {
    /// Elastic Guyan modes per case (free and supported) whose inertia loads start the
    /// vectors; also the modes the error estimate looks at. Extended, per case, to the end of
    /// a cluster (see [`CLUSTER_TOLERANCE`]).
    pub guyan_modes: usize,
    /// Positions (in the boundary order) of the boundary DOFs held in the supported case;
    /// empty: the free case only.
    pub held: Vec<usize>,
    /// Krylov blocks; `None`: as many as the error estimate needs (at most [`MAX_BLOCKS`]).
    pub blocks: Option<usize>,
    /// Keep only the first `vectors` Ritz vectors (in Krylov order, before the rotation);
    /// blocks are added until there are that many (or the Krylov space is exhausted). A count
    /// that ends inside a block depends on the order of the start loads, so unlike the block
    /// count it can depend on the boundary order.
    pub vectors: Option<usize>,
    /// Target of the error estimate (relative frequency error), when `blocks` is `None`.
    pub target_error: f64,
    /// Fixed-interface modes in this band (Hz) are added first.
    pub band_hz: Option<(f64, f64)>,
}

impl Default for RitzOptions {
    fn default() -> Self {
        Self {
            guyan_modes: DEFAULT_GUYAN_MODES,
            held: Vec::new(),
            blocks: None,
            vectors: None,
            target_error: DEFAULT_TARGET_ERROR,
            band_hz: None,
        }
    }
}

impl RitzOptions {
    fn check(&self, boundary_dofs: usize) -> Result<()> {
        if self.guyan_modes == 0 {
            return Err(Error::parameter("guyan modes", "must be at least 1"));
        }
        if let Some(b) = self.blocks
            && b == 0
        {
            return Err(Error::parameter("blocks", "must be at least 1"));
        }
        if let Some(v) = self.vectors
            && v == 0
        {
            return Err(Error::parameter("vectors", "must be at least 1"));
        }
        if !(self.target_error.is_finite() && self.target_error > 0.0) {
            return Err(Error::parameter(
                "target error",
                format!("must be positive, got {}", self.target_error),
            ));
        }
        if let Some(&p) = self.held.iter().find(|&&p| p >= boundary_dofs) {
            return Err(Error::parameter(
                "held",
                format!("boundary position {p} is out of range ({boundary_dofs} boundary DOFs)"),
            ));
        }
        Ok(())
    }
}

/// What the vector generation found (for the report).
#[derive(Debug, Clone, PartialEq, Default, serde::Serialize)]
pub struct RitzSummary {
    /// Krylov blocks generated.
    pub blocks: usize,
    /// Ritz vectors kept (without the band modes).
    pub vectors: usize,
    /// Fixed-interface modes of the band.
    pub band_modes: usize,
    /// Elastic Guyan modes whose inertia loads started the vectors, both cases together:
    /// `guyan_modes` per case, more where the cut would split a cluster of (nearly)
    /// degenerate modes (see [`CLUSTER_TOLERANCE`]).
    pub start_modes: usize,
    /// Largest estimated relative frequency error of the lowest `guyan_modes` elastic modes
    /// (free and supported, whole clusters) after the last block.
    pub estimated_error: f64,
}

/// The interior `n_i x m` inertia loads `(M_ib + M_ii Psi) G` of boundary motions `G`.
struct Interior<'a> {
    kii: SparseMatrix<'a>,
    mii: SparseMatrix<'a>,
    mib: &'a Mat<f64>,
    psi: &'a Mat<f64>,
}

impl Interior<'_> {
    fn inertia_load(&self, g: MatRef<'_, f64>) -> Mat<f64> {
        let mut psi_g = Mat::<f64>::zeros(self.psi.nrows(), g.ncols());
        matmul(psi_g.as_mut(), Accum::Replace, self.psi, g, 1.0, Par::Seq);
        let mut f = Mat::<f64>::zeros(self.psi.nrows(), g.ncols());
        sym_matmul(f.as_mut(), self.mii, psi_g.as_ref(), 1.0, false);
        matmul(f.as_mut(), Accum::Add, self.mib, g, 1.0, Par::Seq);
        f
    }
}

/// Load-dependent Ritz reduction of `(stiffness, mass)` (symmetric, both triangles) onto the
/// equations `boundary`; returns the reduction and a summary of the vector generation.
pub fn load_dependent_ritz(
    stiffness: SparseMatrix<'_>,
    mass: SparseMatrix<'_>,
    boundary: &[usize],
    options: &RitzOptions,
) -> Result<(Reduction, RitzSummary)> {
    options.check(boundary.len())?;
    let partition = Partition::new(stiffness.nrows(), boundary)?;
    let kii = partition.interior_block(stiffness)?;
    let kib = partition.coupling_block(stiffness)?;
    let mii = partition.interior_block(mass)?;
    let mib = partition.coupling_block(mass)?;
    let (constraint, mut solver) = constraint_modes_and_solver(&kii, &kib)?;
    let base = Condensation {
        stiffness,
        mass,
        partition: &partition,
        constraint: &constraint,
    };
    // Guyan matrices: the projection with no interior vectors.
    let guyan = base.guyan()?;
    let interior = Interior {
        kii: kii.as_ref(),
        mii: mii.as_ref(),
        mib: &mib,
        psi: &constraint.shapes,
    };
    let mut basis = MOrthonormal::new(interior.mii);
    let mut notes = Vec::new();
    let mut band_modes = 0;
    let mut band_residual = 0.0;
    if let Some((lo, hi)) = options.band_hz {
        let modes: ModeSet =
            shift_invert_lanczos(kii.as_ref(), mii.as_ref(), &LanczosOptions::band(lo, hi)?)?;
        band_modes = basis.extend(modes.vectors.as_ref());
        band_residual = modes.max_residual();
        notes.push(format!(
            "{} fixed-interface modes in the band {lo}-{hi} Hz added before the Ritz vectors",
            modes.len()
        ));
    }
    let start = guyan_start_vectors(&guyan, &options.held, options.guyan_modes)?;
    let start_modes = start.ncols();
    let mut block = solver.solve_many(interior.inertia_load(start.as_ref()).as_ref())?;
    let mut blocks = 0;
    let mut estimated_error = f64::INFINITY;
    // With a vector count, blocks are added until it is reached (a generous block limit
    // guards against a Krylov space that keeps deflating to a trickle).
    let wanted = |count: usize, blocks: usize| {
        options
            .vectors
            .is_some_and(|v| count - band_modes < v && blocks < 16 * MAX_BLOCKS)
    };
    loop {
        let first = basis.len();
        basis.extend(block.as_ref());
        blocks += 1;
        if basis.len() == first {
            notes.push(format!(
                "the Krylov space is exhausted after {} blocks",
                blocks - 1
            ));
            break;
        }
        if let Some(v) = options.vectors {
            basis.truncate(band_modes + v);
        }
        let x = basis.vectors();
        estimated_error = estimate_error(&interior, &mut solver, &guyan, &x, options)?;
        let more = match (options.blocks, options.vectors) {
            (_, Some(_)) => wanted(basis.len(), blocks),
            (Some(b), None) => blocks < b,
            (None, None) => estimated_error > options.target_error && blocks < MAX_BLOCKS,
        };
        if !more {
            break;
        }
        let new = basis.columns(first..basis.len());
        let mut load = Mat::<f64>::zeros(new.nrows(), new.ncols());
        sym_matmul(load.as_mut(), interior.mii, new.as_ref(), 1.0, false);
        block = solver.solve_many(load.as_ref())?;
    }
    let vectors = basis.len() - band_modes;
    notes.push(format!(
        "{vectors} load-dependent Ritz vectors from {blocks} Krylov block(s) started by the \
         inertia loads of {start_modes} elastic Guyan modes ({} per case, extended to whole \
         clusters); estimated largest frequency error of those modes {:.2e}",
        options.guyan_modes, estimated_error
    ));
    let (x, eigenvalues) = rotate_to_ritz_vectors(&interior, basis.vectors())?;
    let reduction = project(
        &base,
        Some(InteriorBasis {
            vectors: &x,
            eigenvalues: &eigenvalues,
            residual: band_residual,
        }),
        Method::Ritz {
            vectors,
            band_modes,
        },
        notes,
    )?;
    Ok((
        reduction,
        RitzSummary {
            blocks,
            vectors,
            band_modes,
            start_modes,
            estimated_error,
        },
    ))
}

/// Indices of the lowest `count` elastic modes (`|f| >= RIGID_BODY_HZ`) of the ascending
/// `frequencies_hz`, followed by every further mode within [`CLUSTER_TOLERANCE`] (relative) of
/// the last one taken, so a cluster of (nearly) degenerate modes is never split.
fn lowest_elastic_whole_clusters(frequencies_hz: &[f64], count: usize) -> Vec<usize> {
    let mut picked: Vec<usize> = Vec::new();
    for (k, &f) in frequencies_hz.iter().enumerate() {
        if f.abs() < RIGID_BODY_HZ {
            continue;
        }
        match picked.last() {
            Some(&last) if picked.len() >= count => {
                let previous = frequencies_hz[last];
                if (f - previous).abs() > CLUSTER_TOLERANCE * previous.abs() {
                    break;
                }
            }
            _ => {}
        }
        picked.push(k);
    }
    picked
}

/// The boundary shapes (`n_b x k`) of the lowest `count` elastic modes (whole clusters) of the
/// free Guyan frame and, if `held` is not empty, of the Guyan frame with `held` fixed.
fn guyan_start_vectors(guyan: &Reduction, held: &[usize], count: usize) -> Result<Mat<f64>> {
    let nb = guyan.boundary_dofs();
    let mut columns: Vec<Vec<f64>> = Vec::new();
    for case in guyan_cases(guyan, held) {
        let (modes, keep) = case_modes(&guyan.stiffness, &guyan.mass, nb, &case, 0)?;
        for k in lowest_elastic_whole_clusters(&modes.frequencies_hz(), count) {
            let mut g = vec![0.0; nb];
            for (r, &p) in keep.iter().enumerate() {
                g[p] = modes.vectors[(r, k)];
            }
            columns.push(g);
        }
    }
    Ok(Mat::from_fn(nb, columns.len(), |i, j| columns[j][i]))
}

/// Boundary positions kept in each case: all (free), and all but `held` (supported).
fn guyan_cases(guyan: &Reduction, held: &[usize]) -> Vec<Vec<usize>> {
    let nb = guyan.boundary_dofs();
    let mut cases = vec![(0..nb).collect::<Vec<_>>()];
    if !held.is_empty() {
        cases.push((0..nb).filter(|p| !held.contains(p)).collect());
    }
    cases
}

/// Modes of the reduced pencil `(stiffness, mass)` (`nb` boundary rows, then `modal` modal
/// rows) restricted to the boundary rows `keep_boundary` and every modal row. Returns the
/// modes and the kept rows.
fn case_modes(
    stiffness: &Mat<f64>,
    mass: &Mat<f64>,
    nb: usize,
    keep_boundary: &[usize],
    modal: usize,
) -> Result<(ModeSet, Vec<usize>)> {
    let keep: Vec<usize> = keep_boundary
        .iter()
        .copied()
        .chain(nb..nb + modal)
        .collect();
    let r = keep.len();
    let k = Mat::from_fn(r, r, |i, j| stiffness[(keep[i], keep[j])]);
    let m = Mat::from_fn(r, r, |i, j| mass[(keep[i], keep[j])]);
    Ok((dense_eigen_matrices(k.as_ref(), m.as_ref())?, keep))
}

/// The largest estimated relative frequency error (see the module documentation) of the
/// lowest `guyan_modes` elastic modes (whole clusters) of the reduction with interior vectors
/// `x`.
fn estimate_error(
    interior: &Interior<'_>,
    solver: &mut StaticSolver,
    guyan: &Reduction,
    x: &Mat<f64>,
    options: &RitzOptions,
) -> Result<f64> {
    let nb = guyan.boundary_dofs();
    let m = x.ncols();
    // The enriched reduced matrices: the Guyan blocks, K_bm = 0, K_mm = X^T K_ii X,
    // M_bm = ((M_ib + M_ii Psi)^T X), M_mm = X^T M_ii X.
    let kmm = congruence(interior.kii, x.as_ref());
    let mmm = congruence(interior.mii, x.as_ref());
    let coupling = interior.inertia_load(Mat::<f64>::identity(nb, nb).as_ref());
    let mut mbm = Mat::<f64>::zeros(nb, m);
    matmul(
        mbm.as_mut(),
        Accum::Replace,
        coupling.transpose(),
        x.as_ref(),
        1.0,
        Par::Seq,
    );
    let stiffness = Mat::from_fn(nb + m, nb + m, |i, j| match (i < nb, j < nb) {
        (true, true) => guyan.stiffness[(i, j)],
        (false, false) => kmm[(i - nb, j - nb)],
        _ => 0.0,
    });
    let mass = Mat::from_fn(nb + m, nb + m, |i, j| match (i < nb, j < nb) {
        (true, true) => guyan.mass[(i, j)],
        (false, false) => mmm[(i - nb, j - nb)],
        (true, false) => mbm[(i, j - nb)],
        (false, true) => mbm[(j, i - nb)],
    });
    let mut worst: f64 = 0.0;
    for case in guyan_cases(guyan, &options.held) {
        let (modes, keep) = case_modes(&stiffness, &mass, nb, &case, m)?;
        let picked = lowest_elastic_whole_clusters(&modes.frequencies_hz(), options.guyan_modes);
        let p = picked.len();
        let mut ub = Mat::<f64>::zeros(nb, p);
        let mut q = Mat::<f64>::zeros(m, p);
        for (c, &k) in picked.iter().enumerate() {
            for (r, &row) in keep.iter().enumerate() {
                if row < nb {
                    ub[(row, c)] = modes.vectors[(r, k)];
                } else {
                    q[(row - nb, c)] = modes.vectors[(r, k)];
                }
            }
        }
        // r_i = K_ii X q - lambda ((M_ib + M_ii Psi) u_b + M_ii X q).
        let mut xq = Mat::<f64>::zeros(x.nrows(), p);
        matmul(xq.as_mut(), Accum::Replace, x, q.as_ref(), 1.0, Par::Seq);
        let mut residual = Mat::<f64>::zeros(x.nrows(), p);
        sym_matmul(residual.as_mut(), interior.kii, xq.as_ref(), 1.0, false);
        let mut inertia = interior.inertia_load(ub.as_ref());
        sym_matmul(inertia.as_mut(), interior.mii, xq.as_ref(), 1.0, true);
        for (c, &k) in picked.iter().enumerate() {
            let lambda = modes.eigenvalues[k];
            for i in 0..x.nrows() {
                residual[(i, c)] -= lambda * inertia[(i, c)];
            }
        }
        let correction = solver.solve_many(residual.as_ref())?;
        for (c, &k) in picked.iter().enumerate() {
            let energy: f64 = (0..x.nrows())
                .map(|i| residual[(i, c)] * correction[(i, c)])
                .sum();
            worst = worst.max(energy.abs() / (2.0 * modes.eigenvalues[k]));
        }
    }
    Ok(worst)
}

/// Rotates the `M_ii`-orthonormal interior basis `x` onto the Ritz vectors of the interior
/// pencil; returns them (mass-normalised) and their Ritz values, ascending.
fn rotate_to_ritz_vectors(interior: &Interior<'_>, x: Mat<f64>) -> Result<(Mat<f64>, Vec<f64>)> {
    let kmm = congruence(interior.kii, x.as_ref());
    let mmm = congruence(interior.mii, x.as_ref());
    let small = dense_eigen_matrices(kmm.as_ref(), mmm.as_ref())?;
    let mut rotated = Mat::<f64>::zeros(x.nrows(), small.len());
    matmul(
        rotated.as_mut(),
        Accum::Replace,
        x.as_ref(),
        small.vectors.as_ref(),
        1.0,
        Par::Seq,
    );
    Ok((rotated, small.eigenvalues))
}

/// An `M`-orthonormal set of vectors, grown with deflation.
struct MOrthonormal<'a> {
    mass: SparseMatrix<'a>,
    vectors: Vec<Vec<f64>>,
    mass_vectors: Vec<Vec<f64>>,
}

impl<'a> MOrthonormal<'a> {
    fn new(mass: SparseMatrix<'a>) -> Self {
        Self {
            mass,
            vectors: Vec::new(),
            mass_vectors: Vec::new(),
        }
    }

    fn len(&self) -> usize {
        self.vectors.len()
    }

    fn m_times(&self, x: &[f64]) -> Vec<f64> {
        crate::eigen::pencil::sym_matvec(self.mass, x)
    }

    /// Adds the columns of `block` that are independent of the set; returns how many.
    fn extend(&mut self, block: MatRef<'_, f64>) -> usize {
        let before = self.len();
        for j in 0..block.ncols() {
            let mut x: Vec<f64> = (0..block.nrows()).map(|i| block[(i, j)]).collect();
            let norm0 = dot(&x, &self.m_times(&x)).max(0.0).sqrt();
            if norm0 == 0.0 || !norm0.is_finite() {
                continue;
            }
            for _ in 0..2 {
                for (q, mq) in self.vectors.iter().zip(&self.mass_vectors) {
                    let c = dot(mq, &x);
                    for (xi, qi) in x.iter_mut().zip(q) {
                        *xi -= c * qi;
                    }
                }
            }
            let mx = self.m_times(&x);
            let norm = dot(&x, &mx).max(0.0).sqrt();
            if norm <= DEFLATION_TOLERANCE * norm0 {
                continue;
            }
            self.vectors.push(x.iter().map(|v| v / norm).collect());
            self.mass_vectors
                .push(mx.iter().map(|v| v / norm).collect());
        }
        self.len() - before
    }

    fn truncate(&mut self, len: usize) {
        self.vectors.truncate(len);
        self.mass_vectors.truncate(len);
    }

    fn columns(&self, range: std::ops::Range<usize>) -> Mat<f64> {
        let n = self.vectors.first().map_or(0, Vec::len);
        let start = range.start;
        Mat::from_fn(n, range.len(), |i, j| self.vectors[start + j][i])
    }

    fn vectors(&self) -> Mat<f64> {
        self.columns(0..self.len())
    }
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    use crate::reduce::test_chains::free_free_chain as chain;

    #[test]
    fn ritz_blocks_have_craig_bampton_structure_and_bound_from_above() {
        let (k, m) = chain(60);
        let boundary = [0, 20, 40, 59];
        let options = RitzOptions {
            guyan_modes: 2,
            held: vec![0],
            blocks: Some(2),
            ..RitzOptions::default()
        };
        let (r, summary) =
            load_dependent_ritz(k.as_ref(), m.as_ref(), &boundary, &options).unwrap();
        assert_eq!(summary.blocks, 2);
        // Two start loads per case (free: 2 elastic, held: 2) -> at most 8 vectors.
        assert!(summary.vectors <= 8 && summary.vectors >= 4, "{summary:?}");
        let nb = 4;
        let nm = r.modal_dofs();
        for a in 0..nm {
            for b in 0..nm {
                let (kab, mab) = (r.stiffness[(nb + a, nb + b)], r.mass[(nb + a, nb + b)]);
                if a == b {
                    assert!((mab - 1.0).abs() < 1e-10);
                    assert!((kab - r.fixed_interface_eigenvalues[a]).abs() < 1e-10);
                } else {
                    assert!(kab.abs() < 1e-10 && mab.abs() < 1e-10);
                }
            }
            for bnd in 0..nb {
                assert!(r.stiffness[(bnd, nb + a)].abs() < 1e-10);
            }
        }
        // Upper bounds on the exact free frequencies, better than Guyan's.
        let exact = crate::eigen::dense_eigen(k.as_ref(), m.as_ref()).unwrap();
        let reduced = dense_eigen_matrices(r.stiffness.as_ref(), r.mass.as_ref()).unwrap();
        let g = super::super::guyan(k.as_ref(), m.as_ref(), &boundary).unwrap();
        let gm = dense_eigen_matrices(g.stiffness.as_ref(), g.mass.as_ref()).unwrap();
        for i in 1..4 {
            let (e, rr, gg) = (
                exact.eigenvalues[i],
                reduced.eigenvalues[i],
                gm.eigenvalues[i],
            );
            assert!(rr >= e * (1.0 - 1e-10), "mode {i}: {rr} < {e}");
            assert!(rr - e <= gg - e + 1e-12, "mode {i}: ritz {rr}, guyan {gg}");
        }
        assert!(summary.estimated_error.is_finite());
    }

    #[test]
    fn start_modes_never_split_a_cluster() {
        // Three rigid-body modes, then a pair, a single mode, a triple.
        let f = [
            1e-7,
            -2e-7,
            3e-7,
            1.0,
            1.0 * (1.0 + 1e-9),
            2.0,
            3.0,
            3.0 * (1.0 + 5e-7),
            3.0 * (1.0 + 9e-7),
            3.1,
        ];
        assert_eq!(lowest_elastic_whole_clusters(&f, 1), vec![3, 4]);
        assert_eq!(lowest_elastic_whole_clusters(&f, 2), vec![3, 4]);
        assert_eq!(lowest_elastic_whole_clusters(&f, 3), vec![3, 4, 5]);
        assert_eq!(lowest_elastic_whole_clusters(&f, 4), vec![3, 4, 5, 6, 7, 8]);
        assert_eq!(
            lowest_elastic_whole_clusters(&f, 7),
            vec![3, 4, 5, 6, 7, 8, 9]
        );
        assert_eq!(lowest_elastic_whole_clusters(&f, 20).len(), 7);
        // Modes 1e-5 apart are distinct.
        assert_eq!(
            lowest_elastic_whole_clusters(&[1.0, 1.0 + 1e-5], 1),
            vec![0]
        );
    }

    #[test]
    fn bad_options_are_parameter_errors() {
        let (k, m) = chain(10);
        for options in [
            RitzOptions {
                guyan_modes: 0,
                ..RitzOptions::default()
            },
            RitzOptions {
                held: vec![7],
                ..RitzOptions::default()
            },
            RitzOptions {
                vectors: Some(0),
                ..RitzOptions::default()
            },
        ] {
            assert!(load_dependent_ritz(k.as_ref(), m.as_ref(), &[0, 9], &options).is_err());
        }
    }
}
