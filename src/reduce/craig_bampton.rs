//! Craig-Bampton reduction (Craig & Bampton, AIAA J. 6(7), 1968; Craig & Kurdila,
//! *Fundamentals of Structural Dynamics*, 2nd ed., ch. 18).
//!
//! Guyan's constraint modes `Psi = -K_ii^{-1} K_ib` (see [`super::guyan()`]) are enriched with
//! the lowest `m` *fixed-interface* modes of the interior, `K_ii phi = lambda M_ii phi` with
//! the boundary held:
//!
//! ```text
//! u = T [u_b; q],   T = [ I  0 ; Psi  Phi ],
//! K_r = T^T K T = [ K_G  0 ; 0  Lambda ],   M_r = T^T M T = [ M_G  M_bm ; M_mb  I ].
//! ```
//!
//! `Phi` is mass-normalised, so the modal block of `M_r` is the identity and that of `K_r` is
//! `Lambda = diag(omega_k^2)`; the stiffness coupling vanishes because the constraint modes
//! are in static equilibrium (`Phi^T (K_ii Psi + K_ib) = 0`). The boundary DOFs stay physical,
//! so supports and joints can be attached to them after the reduction.
//!
//! As a Rayleigh-Ritz method every reduced eigenvalue bounds the exact one of the same index
//! from above, the bounds improve monotonically as modes are added (the Ritz spaces are
//! nested), and with all `n_i` interior modes the reduction is exact. With `m = 0` it is the
//! Guyan reduction.
//!
//! The fixed-interface modes come from [`crate::eigen::shift_invert_lanczos`] on the sparse
//! `(K_ii, M_ii)`, with its Sturm-sequence check that no mode was skipped, or from the dense
//! solver for small interiors.
//!
//! # Which fixed-interface modes
//! The classical choice is the lowest `m`. In a frame made of many slender members the lowest
//! fixed-interface modes are often *local* member modes (in the Enterprise frame: the flat-bar
//! diagonals of the 20 booms, 14.5-19.8 Hz, forty of them) that hardly couple to the boundary,
//! while the interior motion that corrects the global modes (the boom girders bending between
//! hub and tip, 29.6 Hz, fixed-interface modes 122-124) is much higher. Adding the lowest modes
//! then improves nothing but local modes. [`CraigBamptonOptions::with_candidates`] instead
//! computes the lowest `candidates` modes and keeps the `m` with the largest *effective
//! interface mass*
//!
//! ```text
//! e_k = c_k^T M_G^{-1} c_k,   c_k = M_bi phi_k + Psi^T M_ii phi_k,
//! ```
//!
//! the dimensionless fraction (0 to 1) of the mode's unit modal mass that moves with the
//! boundary (`c_k` is the boundary-modal block of `M_r`, `M_G` the Guyan mass). Any subset of
//! fixed-interface modes still gives a Ritz reduction with `K_bm = 0`, so the upper-bound
//! property holds; the kept modes are ordered by decreasing `e_k`, so truncations are nested
//! (Kammer & Triller, *Selection of component modes for Craig-Bampton substructure
//! representations*, J. Vib. Acoust. 118, 1996, rank modes by the same interface coupling).

use faer::sparse::SparseColMat;

use crate::eigen::{ModeSet, SparseMatrix, dense_eigen, shift_invert_lanczos};
use crate::error::{Error, Result};

use super::guyan::constraint_modes;
use super::partition::Partition;
use super::projection::{Condensation, project};
use super::{Method, Reduction};

/// Interiors up to this many DOFs use the dense eigen solver with [`FixedInterfaceSolver::Auto`].
pub const DENSE_INTERIOR_LIMIT: usize = 400;

/// Which eigen solver computes the fixed-interface modes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum FixedInterfaceSolver {
    /// Dense for interiors up to [`DENSE_INTERIOR_LIMIT`] DOFs or when more than a third of
    /// the interior modes are asked for, shift-invert Lanczos otherwise.
    #[default]
    Auto,
    /// Always the sparse shift-invert Lanczos solver.
    Sparse,
    /// Always the dense solver (small interiors only).
    Dense,
}

/// Options of [`craig_bampton`].
#[derive(Debug, Clone, PartialEq)]
pub struct CraigBamptonOptions {
    modes: usize,
    candidates: Option<usize>,
    solver: FixedInterfaceSolver,
    tolerance: f64,
}

impl CraigBamptonOptions {
    /// `modes` fixed-interface modes (0 gives the Guyan reduction).
    pub fn new(modes: usize) -> Self {
        Self {
            modes,
            candidates: None,
            solver: FixedInterfaceSolver::Auto,
            tolerance: crate::eigen::lanczos::DEFAULT_TOLERANCE,
        }
    }

    /// The eigen solver for the fixed-interface modes.
    pub fn with_solver(mut self, solver: FixedInterfaceSolver) -> Self {
        self.solver = solver;
        self
    }

    /// Lanczos convergence tolerance, in `[1e-15, 1e-2]`.
    pub fn with_tolerance(mut self, tolerance: f64) -> Result<Self> {
        self.tolerance = crate::eigen::lanczos::check_tolerance(tolerance)?;
        Ok(self)
    }

    /// Chooses the modes among the lowest `candidates` (`>= modes`) by effective interface
    /// mass instead of taking the lowest `modes`.
    pub fn with_candidates(mut self, candidates: usize) -> Result<Self> {
        if candidates < self.modes {
            return Err(Error::parameter(
                "candidates",
                format!(
                    "must be at least the {} modes kept, got {candidates}",
                    self.modes
                ),
            ));
        }
        self.candidates = Some(candidates);
        Ok(self)
    }

    /// Options for `method` (Guyan: no modes).
    pub fn for_method(method: Method) -> Result<Self> {
        match method {
            Method::Guyan => Ok(Self::new(0)),
            Method::CraigBampton { modes } => Ok(Self::new(modes)),
            Method::CraigBamptonCoupled { modes, candidates } => {
                Self::new(modes).with_candidates(candidates)
            }
            Method::Ritz { .. } => Err(Error::parameter(
                "method",
                "load-dependent Ritz vectors come from `reduce::load_dependent_ritz`, not from \
                 Craig-Bampton options",
            )),
        }
    }

    /// Number of fixed-interface modes.
    pub fn modes(&self) -> usize {
        self.modes
    }
}

/// The lowest `count` modes of `(K_ii, M_ii)`, mass-normalised, with notes (a degenerate pair
/// cut by `count`).
pub fn fixed_interface_modes(
    kii: &SparseColMat<usize, f64>,
    mii: &SparseColMat<usize, f64>,
    count: usize,
    options: &CraigBamptonOptions,
) -> Result<(ModeSet, Vec<String>)> {
    let ni = kii.nrows();
    if count > ni {
        return Err(Error::parameter(
            "modes",
            format!("must be at most the {ni} interior DOFs, got {count}"),
        ));
    }
    let dense = match options.solver {
        FixedInterfaceSolver::Dense => true,
        FixedInterfaceSolver::Sparse => false,
        FixedInterfaceSolver::Auto => ni <= DENSE_INTERIOR_LIMIT || 3 * count > ni,
    };
    let mut notes = Vec::new();
    let modes = if dense {
        let all = dense_eigen(kii.as_ref(), mii.as_ref())?;
        if all.len() < count {
            return Err(Error::parameter(
                "modes",
                format!(
                    "the interior has only {} modes with mass (its mass matrix is singular), \
                     got {count}",
                    all.len()
                ),
            ));
        }
        if count < all.len() && close(all.eigenvalues[count - 1], all.eigenvalues[count]) {
            notes.push(cut_cluster_note(count));
        }
        take(all, count)
    } else {
        let lanczos = super::lanczos_options(count, Some(options.tolerance))?;
        let modes = shift_invert_lanczos(kii.as_ref(), mii.as_ref(), &lanczos)?;
        if let Some(sturm) = modes.sturm {
            if !sturm.passed() {
                return Err(Error::analysis(format!(
                    "fixed-interface modes: the Sturm check counts {} eigenvalues below {:.6e} \
                     rad^2/s^2 but the Lanczos solver returned {}: a mode was missed",
                    sturm.counted(),
                    sturm.upper_shift,
                    sturm.returned + sturm.known_beyond
                )));
            }
            if sturm.known_beyond > 0 {
                notes.push(cut_cluster_note(count));
            }
        }
        if modes.len() != count {
            return Err(Error::analysis(format!(
                "fixed-interface modes: asked for {count}, the solver returned {}",
                modes.len()
            )));
        }
        modes
    };
    Ok((modes, notes))
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-6 * a.abs().max(b.abs())
}

fn cut_cluster_note(count: usize) -> String {
    format!(
        "fixed-interface mode {count} belongs to a degenerate group that continues beyond the \
         {count} modes kept: the reduced model does not keep the structure's symmetry exactly \
         (use one mode more or fewer)"
    )
}

fn take(mut modes: ModeSet, count: usize) -> ModeSet {
    modes.eigenvalues.truncate(count);
    modes.residuals.truncate(count);
    modes.vectors = modes.vectors.subcols(0, count).to_owned();
    modes
}

/// Craig-Bampton reduction of `(stiffness, mass)` (symmetric, both triangles stored) onto the
/// equations `boundary` plus `options.modes()` fixed-interface modes. The rows of the reduced
/// matrices are the boundary DOFs in the order given, then the modal DOFs in ascending
/// frequency (lowest-mode selection) or in decreasing interface coupling (with
/// [`CraigBamptonOptions::with_candidates`]).
pub fn craig_bampton(
    stiffness: SparseMatrix<'_>,
    mass: SparseMatrix<'_>,
    boundary: &[usize],
    options: &CraigBamptonOptions,
) -> Result<Reduction> {
    let partition = Partition::new(stiffness.nrows(), boundary)?;
    let kii = partition.interior_block(stiffness)?;
    let kib = partition.coupling_block(stiffness)?;
    let constraint = constraint_modes(&kii, &kib)?;
    let base = Condensation {
        stiffness,
        mass,
        partition: &partition,
        constraint: &constraint,
    };
    if options.modes == 0 {
        return base.guyan();
    }
    let mii = partition.interior_block(mass)?;
    let Some(candidates) = options.candidates else {
        let (modes, notes) = fixed_interface_modes(&kii, &mii, options.modes, options)?;
        return project(
            &base,
            Some((&modes).into()),
            Method::CraigBampton {
                modes: options.modes,
            },
            notes,
        );
    };
    let (pool, mut notes) = fixed_interface_modes(&kii, &mii, candidates, options)?;
    let all = project(
        &base,
        Some((&pool).into()),
        Method::CraigBampton { modes: candidates },
        Vec::new(),
    )?;
    let coupling = interface_coupling(&all)?;
    let mut order: Vec<usize> = (0..candidates).collect();
    order.sort_by(|&a, &b| coupling[b].total_cmp(&coupling[a]).then(a.cmp(&b)));
    order.truncate(options.modes);
    notes.push(format!(
        "fixed-interface modes chosen by effective interface mass from the lowest {candidates} \
         ({:.2}-{:.2} Hz); modal rows in decreasing coupling",
        hz(pool.eigenvalues[0]),
        hz(pool.eigenvalues[candidates - 1]),
    ));
    let mut reduction = all.select_modes(
        &order,
        Method::CraigBamptonCoupled {
            modes: options.modes,
            candidates,
        },
    );
    reduction.diagnostics.notes = notes;
    Ok(reduction)
}

fn hz(lambda: f64) -> f64 {
    lambda.max(0.0).sqrt() / (2.0 * std::f64::consts::PI)
}

/// Effective interface mass `e_k = c_k^T M_G^{-1} c_k` of every modal DOF of `reduction`
/// (dimensionless, in `[0, 1)` for mass-normalised modes; see the module documentation).
pub fn interface_coupling(reduction: &Reduction) -> Result<Vec<f64>> {
    use faer::linalg::solvers::Solve;
    let nb = reduction.boundary_dofs();
    let nm = reduction.modal_dofs();
    let guyan_mass = reduction.mass.submatrix(0, 0, nb, nb).to_owned();
    let llt = guyan_mass.llt(faer::Side::Lower).map_err(|e| {
        Error::analysis(format!(
            "the Guyan mass matrix is not positive definite ({e:?}): some boundary DOF has no \
             mass"
        ))
    })?;
    let c = reduction.mass.submatrix(0, nb, nb, nm).to_owned();
    let x = llt.solve(&c);
    Ok((0..nm)
        .map(|k| (0..nb).map(|i| c[(i, k)] * x[(i, k)]).sum())
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    use crate::reduce::test_chains::free_free_chain as chain;

    #[test]
    fn modal_blocks_are_lambda_and_identity_and_uncoupled_in_stiffness() {
        let (k, m) = chain(30);
        let r = craig_bampton(
            k.as_ref(),
            m.as_ref(),
            &[0, 29],
            &CraigBamptonOptions::new(5),
        )
        .unwrap();
        assert_eq!(r.method, Method::CraigBampton { modes: 5 });
        assert_eq!(r.dim(), 7);
        let scale = r.stiffness[(0, 0)].abs();
        for a in 0..5 {
            for b in 0..5 {
                let kab = r.stiffness[(2 + a, 2 + b)];
                let mab = r.mass[(2 + a, 2 + b)];
                if a == b {
                    assert!((kab - r.fixed_interface_eigenvalues[a]).abs() < 1e-12);
                    assert!((mab - 1.0).abs() < 1e-12);
                } else {
                    assert!(kab.abs() < 1e-12 && mab.abs() < 1e-12);
                }
            }
            for bnd in 0..2 {
                assert!(r.stiffness[(bnd, 2 + a)].abs() < 1e-12 * scale.max(1.0));
            }
        }
    }

    #[test]
    fn sparse_and_dense_fixed_interface_modes_agree() {
        let (k, m) = chain(60);
        let options = CraigBamptonOptions::new(6);
        let dense = craig_bampton(
            k.as_ref(),
            m.as_ref(),
            &[0, 59],
            &options.clone().with_solver(FixedInterfaceSolver::Dense),
        )
        .unwrap();
        let sparse = craig_bampton(
            k.as_ref(),
            m.as_ref(),
            &[0, 59],
            &options.with_solver(FixedInterfaceSolver::Sparse),
        )
        .unwrap();
        for (a, b) in dense
            .fixed_interface_eigenvalues
            .iter()
            .zip(&sparse.fixed_interface_eigenvalues)
        {
            assert!((a - b).abs() < 1e-10 * a, "{a} vs {b}");
        }
    }

    #[test]
    fn coupling_selection_keeps_the_most_coupled_modes_in_decreasing_order() {
        let (k, m) = chain(40);
        let boundary = [0, 39];
        let all = craig_bampton(
            k.as_ref(),
            m.as_ref(),
            &boundary,
            &CraigBamptonOptions::new(12),
        )
        .unwrap();
        let coupling = interface_coupling(&all).unwrap();
        assert!(
            coupling.iter().all(|e| (0.0..1.0).contains(e)),
            "{coupling:?}"
        );
        let options = CraigBamptonOptions::new(4).with_candidates(12).unwrap();
        let picked = craig_bampton(k.as_ref(), m.as_ref(), &boundary, &options).unwrap();
        assert_eq!(
            picked.method,
            Method::CraigBamptonCoupled {
                modes: 4,
                candidates: 12
            }
        );
        let mine = interface_coupling(&picked).unwrap();
        assert!(mine.windows(2).all(|w| w[0] >= w[1]), "{mine:?}");
        let mut sorted = coupling.clone();
        sorted.sort_by(|a, b| b.total_cmp(a));
        for (a, b) in mine.iter().zip(&sorted) {
            assert!((a - b).abs() < 1e-12, "{a} vs {b}");
        }
        // Each kept mode is one of the candidates, with its eigenvalue.
        for l in &picked.fixed_interface_eigenvalues {
            assert!(
                all.fixed_interface_eigenvalues
                    .iter()
                    .any(|x| (x - l).abs() < 1e-9 * l)
            );
        }
        assert!(
            picked
                .diagnostics
                .notes
                .iter()
                .any(|n| n.contains("interface mass"))
        );
        assert!(CraigBamptonOptions::new(5).with_candidates(4).is_err());
    }

    #[test]
    fn too_many_modes_is_a_parameter_error() {
        let (k, m) = chain(5);
        let e = craig_bampton(k.as_ref(), m.as_ref(), &[0], &CraigBamptonOptions::new(5))
            .unwrap_err()
            .to_string();
        assert!(e.contains("modes") && e.contains("4 interior"), "{e}");
        assert!(CraigBamptonOptions::new(1).with_tolerance(0.5).is_err());
    }
}
