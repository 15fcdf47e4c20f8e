//! Verification of the eigen module against closed-form spectra, the dense solver and
//! deliberately broken results.
//!
//! All matrices here are synthetic: spring-mass chains, tensor-product finite-element grids
//! and random sparse pencils, with the parameters stated in each helper.

use std::f64::consts::PI;

use enterprise_modal::eigen::{
    LanczosOptions, ModeSet, ShiftInvertSolver, StaticSolver, dense_eigen, shift_invert_lanczos,
    static_solve,
};
use enterprise_modal::report::matrix_market::{self, Symmetry};
use faer::Mat;
use faer::sparse::{SparseColMat, Triplet};

type Sparse = SparseColMat<usize, f64>;

fn sparse(n: usize, t: &[Triplet<usize, usize, f64>]) -> Sparse {
    SparseColMat::try_new_from_triplets(n, n, t).unwrap()
}

fn identity(n: usize, value: f64) -> Sparse {
    let t: Vec<_> = (0..n).map(|i| Triplet::new(i, i, value)).collect();
    sparse(n, &t)
}

/// Chain of `n` masses `m` joined by springs `k`; `fixed` adds springs to ground at both ends.
fn chain(n: usize, k: f64, m: f64, fixed: bool) -> (Sparse, Sparse) {
    let mut t = Vec::new();
    for i in 0..n - 1 {
        t.push(Triplet::new(i, i, k));
        t.push(Triplet::new(i + 1, i + 1, k));
        t.push(Triplet::new(i, i + 1, -k));
        t.push(Triplet::new(i + 1, i, -k));
    }
    if fixed {
        t.push(Triplet::new(0, 0, k));
        t.push(Triplet::new(n - 1, n - 1, k));
    }
    (sparse(n, &t), identity(n, m))
}

/// 1D linear finite elements (length h, unit EA and mass per length) on `n` interior nodes
/// with both ends fixed: dense stiffness and consistent mass.
fn linear_elements(n: usize, h: f64) -> (Mat<f64>, Mat<f64>) {
    let k = Mat::from_fn(n, n, |i, j| match i.abs_diff(j) {
        0 => 2.0 / h,
        1 => -1.0 / h,
        _ => 0.0,
    });
    let m = Mat::from_fn(n, n, |i, j| match i.abs_diff(j) {
        0 => 4.0 * h / 6.0,
        1 => h / 6.0,
        _ => 0.0,
    });
    (k, m)
}

/// Closed-form eigenvalues of [`linear_elements`]: `6/h^2 (1 - cos t) / (2 + cos t)`,
/// `t = j pi / (n + 1)`.
fn linear_element_eigenvalues(n: usize, h: f64) -> Vec<f64> {
    (1..=n)
        .map(|j| {
            let t = j as f64 * PI / (n as f64 + 1.0);
            6.0 / (h * h) * (1.0 - t.cos()) / (2.0 + t.cos())
        })
        .collect()
}

/// Kronecker product of two dense matrices as sparse triplets (dropping zeros).
fn kron(a: &Mat<f64>, b: &Mat<f64>, scale: f64, out: &mut Vec<Triplet<usize, usize, f64>>) {
    let nb = b.nrows();
    for ja in 0..a.ncols() {
        for ia in 0..a.nrows() {
            if a[(ia, ja)] == 0.0 {
                continue;
            }
            for jb in 0..b.ncols() {
                for ib in 0..nb {
                    let v = a[(ia, ja)] * b[(ib, jb)] * scale;
                    if v != 0.0 {
                        out.push(Triplet::new(ia * nb + ib, ja * nb + jb, v));
                    }
                }
            }
        }
    }
}

/// Bilinear (Q1) finite elements of the scalar wave equation on an `nx x ny` grid of interior
/// nodes, spacing `hx`, `hy`, fixed boundary: `K = Kx (x) My + Mx (x) Ky`, `M = Mx (x) My`.
/// Its eigenvalues are `lambda_i + mu_j` of the 1D problems (tensor-product eigenvectors).
fn q1_grid(nx: usize, ny: usize, hx: f64, hy: f64) -> (Sparse, Sparse, Vec<f64>) {
    let (kx, mx) = linear_elements(nx, hx);
    let (ky, my) = linear_elements(ny, hy);
    let mut tk = Vec::new();
    kron(&kx, &my, 1.0, &mut tk);
    kron(&mx, &ky, 1.0, &mut tk);
    let mut tm = Vec::new();
    kron(&mx, &my, 1.0, &mut tm);
    let n = nx * ny;
    let lx = linear_element_eigenvalues(nx, hx);
    let ly = linear_element_eigenvalues(ny, hy);
    let mut exact: Vec<f64> = lx
        .iter()
        .flat_map(|a| ly.iter().map(move |b| a + b))
        .collect();
    exact.sort_by(f64::total_cmp);
    (sparse(n, &tk), sparse(n, &tm), exact)
}

/// Free planar truss: a `cols x rows` grid of nodes (spacing 1 m) with two DOF each, bars
/// along every edge and both diagonals of every cell (EA = 1e6 N), lumped mass 2 kg per
/// node. Free-free it has exactly three rigid-body modes (two translations, one rotation).
fn planar_truss(cols: usize, rows: usize) -> (Sparse, Sparse) {
    let node = |c: usize, r: usize| r * cols + c;
    let mut bars = Vec::new();
    for r in 0..rows {
        for c in 0..cols {
            if c + 1 < cols {
                bars.push((node(c, r), node(c + 1, r)));
            }
            if r + 1 < rows {
                bars.push((node(c, r), node(c, r + 1)));
            }
            if c + 1 < cols && r + 1 < rows {
                bars.push((node(c, r), node(c + 1, r + 1)));
                bars.push((node(c + 1, r), node(c, r + 1)));
            }
        }
    }
    let xy = |i: usize| ((i % cols) as f64, (i / cols) as f64);
    let mut t = Vec::new();
    for (a, b) in bars {
        let (xa, ya) = xy(a);
        let (xb, yb) = xy(b);
        let l = ((xb - xa).powi(2) + (yb - ya).powi(2)).sqrt();
        let (cx, cy) = ((xb - xa) / l, (yb - ya) / l);
        let k = 1e6 / l;
        let dir = [cx, cy];
        let dofs = [2 * a, 2 * a + 1, 2 * b, 2 * b + 1];
        for (p, &dp) in dofs.iter().enumerate() {
            for (q, &dq) in dofs.iter().enumerate() {
                let sign = if (p < 2) == (q < 2) { 1.0 } else { -1.0 };
                t.push(Triplet::new(dp, dq, sign * k * dir[p % 2] * dir[q % 2]));
            }
        }
    }
    let n = 2 * cols * rows;
    (sparse(n, &t), identity(n, 2.0))
}

/// Random sparse symmetric positive definite pencil (synthetic; seed given): `K` a random
/// sparse symmetric matrix made diagonally dominant, `M` diagonal plus weak random coupling.
fn random_pencil(n: usize, seed: u64) -> (Sparse, Sparse) {
    let mut state = seed;
    let mut next = move || {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((state >> 11) as f64) / ((1u64 << 53) as f64)
    };
    let mut tk = Vec::new();
    let mut tm = Vec::new();
    let mut rowsum_k = vec![0.0; n];
    let mut rowsum_m = vec![0.0; n];
    for i in 0..n {
        for _ in 0..3 {
            let j = (next() * n as f64) as usize % n;
            if j == i {
                continue;
            }
            let v = next() * 2.0 - 1.0;
            tk.push(Triplet::new(i, j, v));
            tk.push(Triplet::new(j, i, v));
            rowsum_k[i] += v.abs();
            rowsum_k[j] += v.abs();
            let w = 0.1 * (next() - 0.5);
            tm.push(Triplet::new(i, j, w));
            tm.push(Triplet::new(j, i, w));
            rowsum_m[i] += w.abs();
            rowsum_m[j] += w.abs();
        }
    }
    for i in 0..n {
        tk.push(Triplet::new(i, i, rowsum_k[i] + 0.01 + next()));
        tm.push(Triplet::new(i, i, rowsum_m[i] + 0.5 + next()));
    }
    (sparse(n, &tk), sparse(n, &tm))
}

fn relative_error(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(1e-300)
}

/// Max |Phi^T M Phi - I|.
fn m_orthonormality_error(modes: &ModeSet, mass: &Sparse) -> f64 {
    let mp = mass.as_ref() * modes.vectors.as_ref();
    let g = modes.vectors.transpose() * &mp;
    let mut worst: f64 = 0.0;
    for j in 0..g.ncols() {
        for i in 0..g.nrows() {
            let target = if i == j { 1.0 } else { 0.0 };
            worst = worst.max((g[(i, j)] - target).abs());
        }
    }
    worst
}

#[test]
fn fixed_chain_matches_closed_form() {
    // lambda_j = 4 k / m sin^2(j pi / (2 (n + 1))), k = 1e4 N/m, m = 2 kg, n = 300.
    let (n, k, m) = (300, 1e4, 2.0);
    let (kk, mm) = chain(n, k, m, true);
    // Owned matrices by reference work as well as `as_ref()` views.
    let modes = shift_invert_lanczos(&kk, &mm, &LanczosOptions::lowest(12).unwrap()).unwrap();
    assert_eq!(modes.len(), 12);
    for (j, &l) in modes.eigenvalues.iter().enumerate() {
        let s = ((j + 1) as f64 * PI / (2.0 * (n as f64 + 1.0))).sin();
        let exact = 4.0 * k / m * s * s;
        assert!(relative_error(l, exact) < 1e-10, "mode {j}: {l} vs {exact}");
    }
    assert!(modes.max_residual() < 1e-12, "{:?}", modes.residuals);
    assert!(m_orthonormality_error(&modes, &mm) < 1e-12);
    let sturm = modes.sturm.unwrap();
    assert!(sturm.passed(), "{sturm:?}");
    assert_eq!(sturm.counted(), 12);
    let f = modes.frequencies_hz();
    assert!(relative_error(f[0], modes.eigenvalues[0].sqrt() / (2.0 * PI)) < 1e-15);
}

#[test]
fn free_chain_has_one_zero_mode() {
    // Free-free: lambda_j = 4 k / m sin^2(j pi / (2 n)), j = 0 .. n-1.
    let (n, k, m) = (200, 1e3, 0.5);
    let (kk, mm) = chain(n, k, m, false);
    let modes = shift_invert_lanczos(
        kk.as_ref(),
        mm.as_ref(),
        &LanczosOptions::lowest(6).unwrap(),
    )
    .unwrap();
    let scale = 4.0 * k / m;
    let zero = modes
        .eigenvalues
        .iter()
        .filter(|l| l.abs() < 1e-9 * scale)
        .count();
    assert_eq!(zero, 1, "{:?}", modes.eigenvalues);
    for (j, &l) in modes.eigenvalues.iter().enumerate().skip(1) {
        let s = (j as f64 * PI / (2.0 * n as f64)).sin();
        assert!(relative_error(l, scale * s * s) < 1e-10, "mode {j}");
    }
    assert!(modes.max_residual() < 1e-12);
    assert!(modes.sturm.unwrap().passed());
}

#[test]
fn free_planar_truss_has_exactly_three_rigid_body_modes() {
    let (k, m) = planar_truss(12, 5);
    let modes =
        shift_invert_lanczos(k.as_ref(), m.as_ref(), &LanczosOptions::lowest(8).unwrap()).unwrap();
    let first_flexible = modes.eigenvalues[3];
    assert!(first_flexible > 1.0, "{:?}", modes.eigenvalues);
    let zero = modes
        .eigenvalues
        .iter()
        .filter(|l| l.abs() < 1e-8 * first_flexible)
        .count();
    assert_eq!(zero, 3, "{:?}", modes.eigenvalues);
    // Backward error within the tolerance (1e-10 by default).
    assert!(modes.max_residual() < 1e-10, "{:?}", modes.residuals);
    assert!(m_orthonormality_error(&modes, &m) < 1e-12);
    // The dense solver agrees on every returned eigenvalue.
    let dense = dense_eigen(k.as_ref(), m.as_ref()).unwrap();
    for j in 3..8 {
        assert!(relative_error(modes.eigenvalues[j], dense.eigenvalues[j]) < 1e-10);
    }
    assert!(modes.sturm.unwrap().passed());
}

#[test]
fn square_q1_grid_finds_every_copy_of_repeated_eigenvalues() {
    // 30 x 30 interior nodes, h = 0.1 m: lambda_ij = lambda_i + lambda_j, exact pairs.
    let (k, m, exact) = q1_grid(30, 30, 0.1, 0.1);
    let count = 20;
    let modes = shift_invert_lanczos(
        k.as_ref(),
        m.as_ref(),
        &LanczosOptions::lowest(count).unwrap(),
    )
    .unwrap();
    assert_eq!(modes.len(), count);
    for (j, (&l, &e)) in modes.eigenvalues.iter().zip(&exact).enumerate() {
        assert!(relative_error(l, e) < 1e-10, "mode {j}: {l} vs {e}");
    }
    // The closed form has pairs among the lowest 20: (1,2)/(2,1), (1,3)/(3,1), ...
    let pairs = (1..count)
        .filter(|&j| relative_error(exact[j], exact[j - 1]) < 1e-12)
        .count();
    assert!(pairs >= 6, "expected several exact pairs, got {pairs}");
    assert!(m_orthonormality_error(&modes, &m) < 1e-12);
    assert!(modes.sturm.unwrap().passed());
}

#[test]
fn sparse_and_dense_agree_on_random_pencils() {
    for seed in 1..=4u64 {
        let (k, m) = random_pencil(400, seed);
        let dense = dense_eigen(k.as_ref(), m.as_ref()).unwrap();
        let options = LanczosOptions::lowest(15).unwrap().with_shift(0.0).unwrap();
        let sparse = shift_invert_lanczos(k.as_ref(), m.as_ref(), &options).unwrap();
        for j in 0..15 {
            assert!(
                relative_error(sparse.eigenvalues[j], dense.eigenvalues[j]) < 1e-10,
                "seed {seed} mode {j}"
            );
            // Same vector up to sign (eigenvalues of a random pencil are simple).
            let a = sparse.vectors.col_as_slice(j);
            let b = dense.vectors.col_as_slice(j);
            let mb: Vec<f64> = (m.as_ref() * faer::MatRef::from_column_major_slice(b, b.len(), 1))
                .col_as_slice(0)
                .to_vec();
            let c: f64 = a.iter().zip(&mb).map(|(x, y)| x * y).sum();
            assert!((c.abs() - 1.0).abs() < 1e-8, "seed {seed} mode {j}: {c}");
        }
        assert!(dense.max_residual() < 1e-13);
        assert!(sparse.max_residual() < 1e-10);
    }
}

#[test]
fn band_mode_returns_exactly_the_modes_in_the_band() {
    let (k, m, exact) = q1_grid(25, 20, 0.1, 0.12);
    let f: Vec<f64> = exact.iter().map(|l| l.sqrt() / (2.0 * PI)).collect();
    // A band from between modes 4 and 5 to between modes 17 and 18.
    let lo = 0.5 * (f[4] + f[5]);
    let hi = 0.5 * (f[17] + f[18]);
    let modes = shift_invert_lanczos(
        k.as_ref(),
        m.as_ref(),
        &LanczosOptions::band(lo, hi).unwrap(),
    )
    .unwrap();
    assert_eq!(modes.len(), 13);
    for (j, &l) in modes.eigenvalues.iter().enumerate() {
        assert!(relative_error(l, exact[j + 5]) < 1e-10);
    }
    let sturm = modes.sturm.unwrap();
    assert!(sturm.passed());
    assert_eq!(sturm.counted(), 13);
    // The indefinite factorisation solved accurately (no warning note).
    assert!(modes.notes.is_empty(), "{:?}", modes.notes);
    // An empty band is not an error.
    let gap_lo = f[0] * 0.2;
    let gap_hi = f[0] * 0.3;
    let none = shift_invert_lanczos(
        k.as_ref(),
        m.as_ref(),
        &LanczosOptions::band(gap_lo, gap_hi).unwrap(),
    )
    .unwrap();
    assert!(none.is_empty());
}

#[test]
fn sturm_check_detects_a_deliberately_truncated_result() {
    let (k, m, exact) = q1_grid(20, 20, 0.1, 0.1);
    let options = LanczosOptions::lowest(10).unwrap();
    let mut solver = ShiftInvertSolver::for_pencil(k.as_ref(), m.as_ref()).unwrap();
    let modes = solver.solve(k.as_ref(), m.as_ref(), &options).unwrap();
    assert!(modes.sturm.unwrap().passed());
    let lower = modes.shift.unwrap();
    let full = solver
        .sturm_check(k.as_ref(), m.as_ref(), lower, &modes.eigenvalues, &options)
        .unwrap();
    assert!(full.passed(), "{full:?}");
    // Drop mode 4 (a simple eigenvalue in the middle): one missed.
    let mut truncated = modes.eigenvalues.clone();
    truncated.remove(3);
    let check = solver
        .sturm_check(k.as_ref(), m.as_ref(), lower, &truncated, &options)
        .unwrap();
    assert!(!check.passed(), "{check:?}");
    assert_eq!(check.missed(), 1);
    assert_eq!(check.counted(), 10);
    // Drop one copy of the repeated pair (exact[1] = exact[2]): also missed.
    assert!(relative_error(exact[1], exact[2]) < 1e-12);
    let mut one_copy = modes.eigenvalues.clone();
    one_copy.remove(2);
    let check = solver
        .sturm_check(k.as_ref(), m.as_ref(), lower, &one_copy, &options)
        .unwrap();
    assert_eq!(check.missed(), 1);
}

#[test]
fn static_solve_refuses_a_singular_stiffness() {
    let (k, _) = planar_truss(6, 3);
    let loads = vec![1.0; k.nrows()];
    let e = static_solve(k.as_ref(), &loads).unwrap_err();
    assert!(e.to_string().contains("singular"), "{e}");
    assert_eq!(e.exit_code(), 1);
}

#[test]
fn static_solve_of_a_fixed_chain() {
    // Uniform load q on a fixed-fixed chain: u_i = q / (2k) (i+1)(n-i).
    let (n, k) = (101, 50.0);
    let (kk, _) = chain(n, k, 1.0, true);
    let mut solver = StaticSolver::new(kk.as_ref()).unwrap();
    let u = solver.solve(&vec![3.0; n]).unwrap();
    for (i, ui) in u.iter().enumerate() {
        let exact = 3.0 / (2.0 * k) * ((i + 1) * (n - i)) as f64;
        assert!(relative_error(*ui, exact) < 1e-12, "u[{i}]");
    }
}

#[test]
fn reusable_solver_refactorises_with_new_values() {
    let (k, m) = chain(100, 1.0, 1.0, true);
    let mut solver = ShiftInvertSolver::for_pencil(k.as_ref(), m.as_ref()).unwrap();
    let options = LanczosOptions::lowest(5).unwrap();
    let a = solver.solve(k.as_ref(), m.as_ref(), &options).unwrap();
    // Four times the stiffness: four times the eigenvalues.
    let vals: Vec<f64> = k.val().iter().map(|v| 4.0 * v).collect();
    let k4 = SparseColMat::new(k.symbolic().to_owned().unwrap(), vals);
    let b = solver.solve(k4.as_ref(), m.as_ref(), &options).unwrap();
    for j in 0..5 {
        assert!(relative_error(b.eigenvalues[j], 4.0 * a.eigenvalues[j]) < 1e-10);
    }
}

#[test]
fn matrix_market_round_trip_of_a_stiffness() {
    let (k, _, _) = q1_grid(6, 5, 0.1, 0.2);
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("k.mtx");
    matrix_market::write_sparse(&path, k.as_ref(), Symmetry::Symmetric, "Q1 grid stiffness")
        .unwrap();
    let back = matrix_market::read(&path).unwrap().into_sparse().unwrap();
    assert_eq!(back.to_dense(), k.to_dense());
}

/// Trilinear (Q1) elements on an `n^3` grid of interior nodes, spacing h, fixed boundary:
/// `K = Kx My Mz + Mx Ky Mz + Mx My Kz`, `M = Mx My Mz` (Kronecker products); eigenvalues
/// `lambda_i + lambda_j + lambda_k` with multiplicities up to 6 (distinct i, j, k).
fn q1_cube(n: usize, h: f64) -> (Sparse, Sparse, Vec<f64>) {
    let (k1, m1) = linear_elements(n, h);
    let kron3 =
        |a: &Mat<f64>, b: &Mat<f64>, c: &Mat<f64>, out: &mut Vec<Triplet<usize, usize, f64>>| {
            let mut ab = Vec::new();
            kron(a, b, 1.0, &mut ab);
            let ab = sparse(n * n, &ab).to_dense();
            kron(&ab, c, 1.0, out);
        };
    let mut tk = Vec::new();
    kron3(&k1, &m1, &m1, &mut tk);
    kron3(&m1, &k1, &m1, &mut tk);
    kron3(&m1, &m1, &k1, &mut tk);
    let mut tm = Vec::new();
    kron3(&m1, &m1, &m1, &mut tm);
    let l = linear_element_eigenvalues(n, h);
    let mut exact = Vec::new();
    for a in &l {
        for b in &l {
            for c in &l {
                exact.push(a + b + c);
            }
        }
    }
    exact.sort_by(f64::total_cmp);
    let n3 = n * n * n;
    (sparse(n3, &tk), sparse(n3, &tm), exact)
}

#[test]
fn cube_grid_finds_six_fold_eigenvalues_with_block_size_four() {
    // 10^3 interior nodes, h = 0.1 m. The lowest 20 are 1 + 3 + 3 + 3 + 1 + 6 + 3 copies of
    // (1,1,1), (1,1,2), (1,2,2), (1,1,3), (2,2,2), (1,2,3), (2,2,3): a six-fold eigenvalue,
    // more copies than the block size.
    let (k, m, exact) = q1_cube(10, 0.1);
    let modes =
        shift_invert_lanczos(k.as_ref(), m.as_ref(), &LanczosOptions::lowest(20).unwrap()).unwrap();
    let six = (1..20)
        .filter(|&j| relative_error(exact[j], exact[j - 1]) < 1e-12)
        .count();
    assert!(six >= 13, "{six}");
    for (j, (&l, &e)) in modes.eigenvalues.iter().zip(&exact).enumerate() {
        assert!(relative_error(l, e) < 1e-10, "mode {j}: {l} vs {e}");
    }
    let sturm = modes.sturm.unwrap();
    assert!(sturm.passed(), "{sturm:?}");
    assert!(m_orthonormality_error(&modes, &m) < 1e-12);
}

#[test]
fn single_vector_lanczos_recovers_missed_copies_by_deflation() {
    // Block size 1 cannot see more than one copy of a repeated eigenvalue except through
    // rounding; the Sturm check notices the missing copies and deflated passes find them.
    let (k, m, exact) = q1_cube(10, 0.1);
    let options = LanczosOptions::lowest(20)
        .unwrap()
        .with_block_size(1)
        .unwrap();
    let modes = shift_invert_lanczos(k.as_ref(), m.as_ref(), &options).unwrap();
    for (j, (&l, &e)) in modes.eigenvalues.iter().zip(&exact).enumerate() {
        assert!(relative_error(l, e) < 1e-10, "mode {j}: {l} vs {e}");
    }
    assert!(modes.sturm.unwrap().passed());
    assert!(m_orthonormality_error(&modes, &m) < 1e-12);
}

#[test]
fn a_count_that_splits_a_degenerate_pair_still_passes_the_sturm_check() {
    // exact[1] = exact[2] on the square grid: asking for 2 modes cuts the pair.
    let (k, m, exact) = q1_grid(20, 20, 0.1, 0.1);
    assert!(relative_error(exact[1], exact[2]) < 1e-12);
    let modes =
        shift_invert_lanczos(k.as_ref(), m.as_ref(), &LanczosOptions::lowest(2).unwrap()).unwrap();
    let sturm = modes.sturm.unwrap();
    assert_eq!(sturm.counted(), 3, "{sturm:?}");
    assert_eq!(sturm.known_beyond, 1, "{sturm:?}");
    assert!(sturm.passed());
    let unchecked = LanczosOptions::lowest(2).unwrap().with_sturm_check(false);
    let modes = shift_invert_lanczos(k.as_ref(), m.as_ref(), &unchecked).unwrap();
    assert!(modes.sturm.is_none());
}

#[test]
fn band_from_zero_includes_the_rigid_body_mode() {
    let (n, k, m) = (60, 1e3, 0.5);
    let (kk, mm) = chain(n, k, m, false);
    let f = |j: usize| {
        let s = (j as f64 * PI / (2.0 * n as f64)).sin();
        (4.0 * k / m).sqrt() * s / (2.0 * PI)
    };
    let modes = shift_invert_lanczos(
        kk.as_ref(),
        mm.as_ref(),
        &LanczosOptions::band(0.0, 0.5 * (f(3) + f(4))).unwrap(),
    )
    .unwrap();
    assert_eq!(modes.len(), 4);
    assert!(modes.eigenvalues[0].abs() < 1e-9 * modes.eigenvalues[1]);
    for (j, fj) in modes.frequencies_hz().iter().enumerate().skip(1) {
        assert!(relative_error(*fj, f(j)) < 1e-10);
    }
    assert!(modes.sturm.unwrap().passed());
}

#[test]
fn band_edges_exactly_on_eigenvalues_give_a_consistent_answer() {
    // Edges on a repeated pair and on a simple eigenvalue of the square grid: whichever side
    // the inertia puts them, the returned modes match the count.
    let (k, m, exact) = q1_grid(20, 20, 0.1, 0.1);
    let f: Vec<f64> = exact.iter().map(|l| l.sqrt() / (2.0 * PI)).collect();
    assert!(relative_error(exact[1], exact[2]) < 1e-12);
    for (lo, hi) in [(f[1], f[9]), (f[0], f[3]), (f[3], f[12])] {
        let modes = shift_invert_lanczos(
            k.as_ref(),
            m.as_ref(),
            &LanczosOptions::band(lo, hi).unwrap(),
        )
        .unwrap();
        let sturm = modes.sturm.unwrap();
        assert!(sturm.passed(), "[{lo}, {hi}]: {sturm:?}");
        assert!(!modes.is_empty());
        for &l in &modes.eigenvalues {
            let fl = l.sqrt() / (2.0 * PI);
            assert!(
                fl >= lo * (1.0 - 1e-9) && fl <= hi * (1.0 + 1e-9),
                "{fl} outside [{lo}, {hi}]"
            );
        }
        // Every returned value is one of the closed-form eigenvalues.
        for &l in &modes.eigenvalues {
            assert!(exact.iter().any(|&e| relative_error(l, e) < 1e-10), "{l}");
        }
    }
}

/// A ring of `ring` unit masses (springs `1e6` N/m between neighbours, `1e3` N/m to ground)
/// carrying `absorbers` equally spaced identical light oscillators (1e-4 kg on 0.3 N/m):
/// synthetic, with a tight cluster of `absorbers` nearly equal eigenvalues near 3000
/// rad^2/s^2 (relative spread about 5e-5) between the ring's own modes, like the local boom
/// modes of the Enterprise frame.
fn ring_with_absorbers(ring: usize, absorbers: usize) -> (Sparse, Sparse) {
    let (kr, kg, ka, ma) = (1e6, 1e3, 0.3, 1e-4);
    let n = ring + absorbers;
    let mut t = Vec::new();
    let mut spring = |i: usize, j: usize, k: f64| {
        t.push(Triplet::new(i, i, k));
        t.push(Triplet::new(j, j, k));
        t.push(Triplet::new(i, j, -k));
        t.push(Triplet::new(j, i, -k));
    };
    for i in 0..ring {
        spring(i, (i + 1) % ring, kr);
    }
    for a in 0..absorbers {
        spring(a * ring / absorbers, ring + a, ka);
    }
    for i in 0..ring {
        t.push(Triplet::new(i, i, kg));
    }
    let mass: Vec<_> = (0..n)
        .map(|i| Triplet::new(i, i, if i < ring { 1.0 } else { ma }))
        .collect();
    (sparse(n, &t), sparse(n, &mass))
}

#[test]
fn a_tight_cluster_far_from_the_shift_is_found_without_restarting_from_scratch() {
    let (k, m) = ring_with_absorbers(800, 20);
    let dense = dense_eigen(k.as_ref(), m.as_ref()).unwrap();
    let count = 40;
    // The cluster: 20 eigenvalues among the lowest 40 within 1e-4 of each other.
    let tight = (1..count)
        .filter(|&j| relative_error(dense.eigenvalues[j], dense.eigenvalues[j - 1]) < 1e-4)
        .count();
    assert!(tight >= 19, "{tight}");
    let modes = shift_invert_lanczos(
        k.as_ref(),
        m.as_ref(),
        &LanczosOptions::lowest(count).unwrap(),
    )
    .unwrap();
    for j in 0..count {
        assert!(
            relative_error(modes.eigenvalues[j], dense.eigenvalues[j]) < 1e-10,
            "mode {j}: {} vs {}",
            modes.eigenvalues[j],
            dense.eigenvalues[j]
        );
    }
    assert!(modes.sturm.unwrap().passed());
    assert!(m_orthonormality_error(&modes, &m) < 1e-12);
    assert!(modes.max_residual() < 1e-12, "{}", modes.max_residual());
    let stats = modes.stats;
    assert!(
        stats.runs >= 2,
        "the cluster should move the shift: {stats:?}"
    );
    assert!(stats.block_steps <= 60, "{stats:?}");
    println!("{stats:?}");
}
