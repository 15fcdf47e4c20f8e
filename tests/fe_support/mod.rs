//! Test-only eigen solvers, independent of `enterprise_modal::eigen`, used to verify the FE
//! matrices against published answers and to cross-check the sparse solver:
//! - `dense_modes`: Cholesky of M, standard symmetric eigenproblem of L^-1 K L^-T (nalgebra);
//! - `subspace_modes`: Bathe's subspace iteration on a sparse Cholesky of K (faer), for the
//!   supported full-size wheel.
#![allow(dead_code)]

use enterprise_modal::fe::assembly::{sym_matvec, to_dense};
use enterprise_modal::fe::{AssemblyOptions, Model, System};
use faer::Side;
use faer::linalg::solvers::Solve;
use faer::sparse::SparseColMat;
use nalgebra::{DMatrix, SymmetricEigen};

/// Eigenvalues (omega^2, ascending) and M-normalised vectors (columns).
pub struct Modes {
    pub eigenvalues: Vec<f64>,
    pub vectors: DMatrix<f64>,
}

impl Modes {
    pub fn frequencies_hz(&self) -> Vec<f64> {
        self.eigenvalues
            .iter()
            .map(|&l| l.max(0.0).sqrt() / (2.0 * std::f64::consts::PI))
            .collect()
    }
}

pub fn system(model: &Model) -> System {
    System::build(model, &AssemblyOptions::default()).expect("model assembles")
}

/// All modes of a small system by a dense solve.
pub fn dense_modes(system: &System) -> Modes {
    let k = to_dense(&system.stiffness());
    let m = to_dense(&system.mass());
    dense_pencil(&k, &m)
}

pub fn dense_pencil(k: &DMatrix<f64>, m: &DMatrix<f64>) -> Modes {
    let chol = m.clone().cholesky().expect("mass matrix positive definite");
    let l = chol.l();
    let linv = l.clone().try_inverse().expect("Cholesky factor invertible");
    let a = &linv * k * linv.transpose();
    let a = (&a + a.transpose()) * 0.5;
    let eig = SymmetricEigen::new(a);
    let mut order: Vec<usize> = (0..eig.eigenvalues.len()).collect();
    order.sort_by(|&i, &j| eig.eigenvalues[i].total_cmp(&eig.eigenvalues[j]));
    let eigenvalues = order.iter().map(|&i| eig.eigenvalues[i]).collect();
    let y = DMatrix::from_fn(k.nrows(), order.len(), |r, c| {
        eig.eigenvectors[(r, order[c])]
    });
    let vectors = linv.transpose() * y;
    Modes {
        eigenvalues,
        vectors,
    }
}

fn mat_mul_sparse(a: &SparseColMat<usize, f64>, x: &DMatrix<f64>) -> DMatrix<f64> {
    let mut y = DMatrix::zeros(x.nrows(), x.ncols());
    for j in 0..x.ncols() {
        let col: Vec<f64> = x.column(j).iter().copied().collect();
        let r = sym_matvec(a, &col);
        for i in 0..x.nrows() {
            y[(i, j)] = r[i];
        }
    }
    y
}

/// Lowest `count` modes of a supported (K positive definite) system by subspace iteration
/// (Bathe, Finite Element Procedures, sec. 11.6) with `q = max(2 count, count + 8)` vectors.
pub fn subspace_modes(system: &System, count: usize, tol: f64) -> Modes {
    let k = system.stiffness();
    let m = system.mass();
    let n = system.equation_count();
    let q = (2 * count).max(count + 8).min(n);
    let llt = k
        .as_ref()
        .sp_cholesky(Side::Lower)
        .expect("stiffness positive definite (supported structure)");
    // Deterministic start: unit vectors on the largest diagonal M/K ratios plus a ramp.
    let mut x = DMatrix::zeros(n, q);
    let (ksym, kval) = k.parts();
    let (msym, mval) = m.parts();
    let diag = |sym: faer::sparse::SymbolicSparseColMatRef<'_, usize>, val: &[f64], j: usize| {
        (sym.col_ptr()[j]..sym.col_ptr()[j + 1])
            .find(|&p| sym.row_idx()[p] == j)
            .map_or(0.0, |p| val[p])
    };
    let mut ratio: Vec<(f64, usize)> = (0..n)
        .map(|j| (diag(msym, mval, j) / diag(ksym, kval, j).max(1e-300), j))
        .collect();
    ratio.sort_by(|a, b| b.0.total_cmp(&a.0));
    for j in 0..n {
        x[(j, 0)] = diag(msym, mval, j);
    }
    for c in 1..q {
        x[(ratio[(c * 7) % n.min(50 * q)].1, c)] = 1.0;
        for j in 0..n {
            x[(j, c)] += 1e-3 * (((j * (c + 3)) % 17) as f64 - 8.0);
        }
    }
    let mut previous = vec![f64::INFINITY; count];
    let mut modes = None;
    for _iteration in 0..300 {
        let y = mat_mul_sparse(&m, &x);
        let rhs = faer::Mat::<f64>::from_fn(n, q, |i, j| y[(i, j)]);
        let sol = llt.solve(&rhs);
        let xb = DMatrix::from_fn(n, q, |i, j| sol[(i, j)]);
        let kr = xb.transpose() * &y;
        let mr = xb.transpose() * mat_mul_sparse(&m, &xb);
        let kr = (&kr + kr.transpose()) * 0.5;
        let mr = (&mr + mr.transpose()) * 0.5;
        let small = dense_pencil(&kr, &mr);
        x = &xb * &small.vectors;
        let lam = &small.eigenvalues[..count];
        let converged = lam
            .iter()
            .zip(&previous)
            .all(|(l, p)| ((l - p) / l).abs() < tol);
        previous = lam.to_vec();
        modes = Some(small.eigenvalues);
        if converged {
            break;
        }
    }
    let eigenvalues = modes.expect("at least one iteration");
    Modes {
        eigenvalues: eigenvalues[..count].to_vec(),
        vectors: x.columns(0, count).into_owned(),
    }
}

/// Relative error.
pub fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

/// Static solve `K u = f` with a sparse Cholesky (supported structures).
pub fn static_solve(system: &System, f: &[f64]) -> Vec<f64> {
    let k = system.stiffness();
    let llt = k
        .as_ref()
        .sp_cholesky(Side::Lower)
        .expect("stiffness positive definite");
    let rhs = faer::Mat::<f64>::from_fn(f.len(), 1, |i, _| f[i]);
    let u = llt.solve(&rhs);
    (0..f.len()).map(|i| u[(i, 0)]).collect()
}
