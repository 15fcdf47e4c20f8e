//! Eigen-decomposition of small Hermitian matrices by cyclic complex Jacobi rotations.
//!
//! FDD needs the singular value decomposition of the `n x n` spectral matrix on every
//! frequency line; the matrix is Hermitian positive semi-definite, so its SVD is its
//! eigen-decomposition. For the few channels of a modal test (n <= 32) Jacobi sweeps with no
//! allocation beat a general dense solver's set-up cost by a wide margin and are accurate to
//! machine precision (Golub & Van Loan, *Matrix Computations*, 4th ed., sec. 8.5; the complex
//! rotation first turns `a_pq` real with a diagonal phase, then applies the real rotation).

use realfft::num_complex::Complex64;

/// Eigenvalues (descending) and unit eigenvectors of a Hermitian matrix.
#[derive(Debug, Clone, PartialEq)]
pub struct HermitianEigen {
    /// Eigenvalues in descending order.
    pub values: Vec<f64>,
    /// Eigenvectors as columns, row-major `n x n`: `vectors[i * n + c]` is component `i` of
    /// the eigenvector of `values[c]`.
    pub vectors: Vec<Complex64>,
    /// Matrix size.
    pub n: usize,
}

impl HermitianEigen {
    /// The eigenvector of the `c`-th largest eigenvalue.
    pub fn vector(&self, c: usize) -> Vec<Complex64> {
        (0..self.n).map(|i| self.vectors[i * self.n + c]).collect()
    }
}

/// Largest matrix size solved on the stack with the loops unrolled for the size.
pub const FIXED_MAX: usize = 8;

/// Eigen-decomposition of the Hermitian `n x n` matrix `a` (row-major; only its values are
/// read, the lower triangle is taken as the conjugate of the upper).
pub fn hermitian_eigen(a: &[Complex64], n: usize) -> HermitianEigen {
    macro_rules! fixed {
        ($($k:literal)*) => {
            match n {
                $($k => {
                    let e = FixedEigen::<$k>::of(a);
                    return HermitianEigen {
                        values: e.values.to_vec(),
                        vectors: e.vectors.iter().flatten().copied().collect(),
                        n,
                    };
                })*
                _ => {}
            }
        };
    }
    fixed!(1 2 3 4 5 6 7 8);
    hermitian_eigen_general(a, n)
}

/// [`hermitian_eigen`] for a size known at compile time, on the stack (no allocation): FDD
/// decomposes one small matrix per frequency line, thousands per record.
///
/// The arithmetic is that of the general solver operation for operation (the same sweeps,
/// rotations and roundings), so both give the same bits; only the work that the Hermitian
/// symmetry makes redundant is skipped: the lower triangle is the conjugate of the upper
/// one, and a rotation's row update of the entries off the pivot rows is exactly the
/// conjugate of its column update.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FixedEigen<const N: usize> {
    /// Eigenvalues in descending order.
    pub values: [f64; N],
    /// `vectors[i][c]` is component `i` of the eigenvector of `values[c]`.
    pub vectors: [[Complex64; N]; N],
}

impl<const N: usize> FixedEigen<N> {
    /// Decomposes the row-major `N x N` matrix `a` (at least `N * N` values).
    // Index loops on purpose: they spell out the same operations, in the same order, as the
    // general solver's, which is what makes the two agree bit for bit.
    #[allow(clippy::needless_range_loop)]
    pub fn of(a: &[Complex64]) -> Self {
        let zero = Complex64::new(0.0, 0.0);
        let mut m = [[zero; N]; N];
        let mut v = [[zero; N]; N];
        for i in 0..N {
            v[i][i] = Complex64::new(1.0, 0.0);
            for j in i..N {
                m[i][j] = a[i * N + j];
            }
            m[i][i].im = 0.0;
            for j in 0..i {
                m[i][j] = m[j][i].conj();
            }
        }
        let scale: f64 = m.iter().flatten().map(|z| z.norm_sqr()).sum::<f64>().sqrt();
        if scale > 0.0 {
            for _sweep in 0..50 {
                let mut off2 = 0.0;
                for i in 0..N {
                    for j in i + 1..N {
                        off2 += m[i][j].norm_sqr();
                    }
                }
                if off2.sqrt() <= 1e-15 * scale {
                    break;
                }
                for p in 0..N {
                    for q in p + 1..N {
                        rotate_fixed(&mut m, &mut v, p, q);
                    }
                }
            }
        }
        let mut order = [0usize; N];
        order.iter_mut().enumerate().for_each(|(i, o)| *o = i);
        order.sort_by(|&x, &y| m[y][y].re.total_cmp(&m[x][x].re));
        let mut values = [0.0; N];
        let mut vectors = [[zero; N]; N];
        for (new_c, &c) in order.iter().enumerate() {
            values[new_c] = m[c][c].re;
            for i in 0..N {
                vectors[i][new_c] = v[i][c];
            }
        }
        Self { values, vectors }
    }

    /// The eigenvector of the `c`-th largest eigenvalue.
    pub fn vector(&self, c: usize) -> [Complex64; N] {
        std::array::from_fn(|i| self.vectors[i][c])
    }
}

/// One complex Jacobi rotation on `(p, q)` of the Hermitian `m` (kept exactly Hermitian),
/// accumulated into `v`; the same operations as [`rotate`] on the entries it keeps.
#[allow(clippy::needless_range_loop)] // (p, q) and k index rows and columns alike
fn rotate_fixed<const N: usize>(
    m: &mut [[Complex64; N]; N],
    v: &mut [[Complex64; N]; N],
    p: usize,
    q: usize,
) {
    let g = m[p][q];
    let abs_g = g.norm();
    if abs_g < 1e-300 {
        return;
    }
    let e = g / abs_g;
    let (app, aqq) = (m[p][p].re, m[q][q].re);
    let tau = (aqq - app) / (2.0 * abs_g);
    let t = tau.signum() / (tau.abs() + (1.0 + tau * tau).sqrt());
    let t = if tau == 0.0 { 1.0 } else { t };
    let c = 1.0 / (1.0 + t * t).sqrt();
    let s = t * c;
    let ec = e.conj();
    // Pivot block: the column update (M U) of rows p and q, then the row update (U^H .)
    // of the diagonal entries only; the off-diagonal pivot entries become zero.
    let (mpp, mpq, mqp, mqq) = (m[p][p], m[p][q], m[q][p], m[q][q]);
    let col_pp = mpp * c - mpq * ec * s;
    let col_pq = mpp * s + mpq * ec * c;
    let col_qp = mqp * c - mqq * ec * s;
    let col_qq = mqp * s + mqq * ec * c;
    let new_pp = col_pp * c - col_qp * e * s;
    let new_qq = col_pq * s + col_qq * e * c;
    for k in 0..N {
        if k == p || k == q {
            continue;
        }
        let (mkp, mkq) = (m[k][p], m[k][q]);
        let kp = mkp * c - mkq * ec * s;
        let kq = mkp * s + mkq * ec * c;
        m[k][p] = kp;
        m[k][q] = kq;
        m[p][k] = kp.conj();
        m[q][k] = kq.conj();
    }
    for row in v.iter_mut() {
        let (vkp, vkq) = (row[p], row[q]);
        row[p] = vkp * c - vkq * ec * s;
        row[q] = vkp * s + vkq * ec * c;
    }
    let zero = Complex64::new(0.0, 0.0);
    m[p][q] = zero;
    m[q][p] = zero;
    m[p][p] = Complex64::new(new_pp.re, 0.0);
    m[q][q] = Complex64::new(new_qq.re, 0.0);
}

/// The general solver (any size, on the heap).
fn hermitian_eigen_general(a: &[Complex64], n: usize) -> HermitianEigen {
    let mut m = a.to_vec();
    let mut v = vec![Complex64::new(0.0, 0.0); n * n];
    for i in 0..n {
        v[i * n + i] = Complex64::new(1.0, 0.0);
        m[i * n + i].im = 0.0;
        for j in 0..i {
            m[i * n + j] = m[j * n + i].conj();
        }
    }
    let scale: f64 = m.iter().map(|z| z.norm_sqr()).sum::<f64>().sqrt();
    if scale > 0.0 {
        for _sweep in 0..50 {
            let off: f64 = (0..n)
                .flat_map(|i| (i + 1..n).map(move |j| (i, j)))
                .map(|(i, j)| m[i * n + j].norm_sqr())
                .sum::<f64>()
                .sqrt();
            if off <= 1e-15 * scale {
                break;
            }
            for p in 0..n {
                for q in p + 1..n {
                    rotate(&mut m, &mut v, n, p, q);
                }
            }
        }
    }
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&x, &y| m[y * n + y].re.total_cmp(&m[x * n + x].re));
    let values = order.iter().map(|&c| m[c * n + c].re).collect();
    let mut vectors = vec![Complex64::new(0.0, 0.0); n * n];
    for (new_c, &c) in order.iter().enumerate() {
        for i in 0..n {
            vectors[i * n + new_c] = v[i * n + c];
        }
    }
    HermitianEigen { values, vectors, n }
}

fn rotate(m: &mut [Complex64], v: &mut [Complex64], n: usize, p: usize, q: usize) {
    let g = m[p * n + q];
    let abs_g = g.norm();
    if abs_g < 1e-300 {
        return;
    }
    let e = g / abs_g;
    let (app, aqq) = (m[p * n + p].re, m[q * n + q].re);
    let tau = (aqq - app) / (2.0 * abs_g);
    let t = tau.signum() / (tau.abs() + (1.0 + tau * tau).sqrt());
    let t = if tau == 0.0 { 1.0 } else { t };
    let c = 1.0 / (1.0 + t * t).sqrt();
    let s = t * c;
    // U = D R with D = diag(1, .., conj(e) at q, ..) and the real rotation
    // R = [[c, s], [-s, c]] on (p, q): U_pp = c, U_pq = s, U_qp = -s conj(e), U_qq = c conj(e).
    let ec = e.conj();
    for k in 0..n {
        // Columns: M <- M U.
        let (mkp, mkq) = (m[k * n + p], m[k * n + q]);
        m[k * n + p] = mkp * c - mkq * ec * s;
        m[k * n + q] = mkp * s + mkq * ec * c;
        let (vkp, vkq) = (v[k * n + p], v[k * n + q]);
        v[k * n + p] = vkp * c - vkq * ec * s;
        v[k * n + q] = vkp * s + vkq * ec * c;
    }
    for k in 0..n {
        // Rows: M <- U^H M.
        let (mpk, mqk) = (m[p * n + k], m[q * n + k]);
        m[p * n + k] = mpk * c - mqk * e * s;
        m[q * n + k] = mpk * s + mqk * e * c;
    }
    m[p * n + q] = Complex64::new(0.0, 0.0);
    m[q * n + p] = Complex64::new(0.0, 0.0);
    m[p * n + p].im = 0.0;
    m[q * n + q].im = 0.0;
}

#[cfg(test)]
mod tests {
    use super::*;

    fn test_matrix(n: usize, seed: u64) -> Vec<Complex64> {
        // A = B B^H from a deterministic B: Hermitian positive semi-definite.
        let mut s = seed;
        let mut next = move || {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((s >> 33) as f64 / (1u64 << 31) as f64) - 0.5
        };
        let b: Vec<Complex64> = (0..n * n).map(|_| Complex64::new(next(), next())).collect();
        let mut a = vec![Complex64::new(0.0, 0.0); n * n];
        for i in 0..n {
            for j in 0..n {
                a[i * n + j] = (0..n).map(|k| b[i * n + k] * b[j * n + k].conj()).sum();
            }
        }
        a
    }

    #[test]
    fn reconstructs_the_matrix_and_agrees_with_faer() {
        for n in [1, 2, 4, 7, 16] {
            let a = test_matrix(n, n as u64 + 3);
            let e = hermitian_eigen(&a, n);
            // A = V diag(l) V^H and V^H V = I.
            for i in 0..n {
                for j in 0..n {
                    let r: Complex64 = (0..n)
                        .map(|c| e.vectors[i * n + c] * e.values[c] * e.vectors[j * n + c].conj())
                        .sum();
                    assert!((r - a[i * n + j]).norm() < 1e-12, "n={n} ({i},{j})");
                    let o: Complex64 = (0..n)
                        .map(|k| e.vectors[k * n + i].conj() * e.vectors[k * n + j])
                        .sum();
                    let want = if i == j { 1.0 } else { 0.0 };
                    assert!((o - want).norm() < 1e-12);
                }
            }
            assert!(e.values.windows(2).all(|w| w[0] >= w[1]));
            // Independent implementation: faer's self-adjoint eigen solver.
            let fm = faer::Mat::<faer::c64>::from_fn(n, n, |i, j| a[i * n + j]);
            let mut fv = fm.self_adjoint_eigenvalues(faer::Side::Lower).unwrap();
            fv.reverse();
            for (x, y) in e.values.iter().zip(&fv) {
                assert!((x - y).abs() < 1e-12 * (1.0 + y.abs()), "{x} vs {y}");
            }
        }
    }

    #[test]
    fn the_fixed_size_solver_gives_the_general_solvers_bits() {
        fn check<const N: usize>(seed: u64) {
            let a = test_matrix(N, seed);
            let fixed = FixedEigen::<N>::of(&a);
            let general = hermitian_eigen_general(&a, N);
            assert_eq!(fixed.values.to_vec(), general.values, "N={N} seed={seed}");
            let flat: Vec<Complex64> = fixed.vectors.iter().flatten().copied().collect();
            assert_eq!(flat, general.vectors, "N={N} seed={seed}");
            assert_eq!(hermitian_eigen(&a, N), general);
        }
        for seed in 0..20 {
            check::<1>(seed);
            check::<2>(seed);
            check::<3>(seed);
            check::<4>(seed);
            check::<5>(seed);
            check::<8>(seed);
        }
        // A rank-one matrix (the FDD case at a clean peak) and a diagonal one.
        let u = [
            Complex64::new(0.5, 0.1),
            Complex64::new(-0.3, 0.7),
            Complex64::new(0.2, -0.2),
            Complex64::new(0.9, 0.0),
        ];
        let rank_one: Vec<Complex64> = (0..16).map(|k| u[k / 4] * u[k % 4].conj()).collect();
        let general = hermitian_eigen_general(&rank_one, 4);
        let fixed = FixedEigen::<4>::of(&rank_one);
        assert_eq!(fixed.values.to_vec(), general.values);
        let diagonal: Vec<Complex64> = (0..16)
            .map(|k| {
                let v = if k % 5 == 0 { (k / 5) as f64 } else { 0.0 };
                Complex64::new(v, 0.0)
            })
            .collect();
        let d = FixedEigen::<4>::of(&diagonal);
        assert_eq!(d.values, [3.0, 2.0, 1.0, 0.0]);
    }

    #[test]
    fn closed_forms_two_by_two_and_a_known_unitary_four_by_four() {
        // 2 x 2 [[a, b], [conj b, d]]: l = (a + d)/2 +- sqrt(((a - d)/2)^2 + |b|^2), and the
        // eigenvector of the larger one is (b, l1 - a) up to a phase.
        for (a, d, b) in [
            (3.0, 1.0, Complex64::new(0.5, -1.2)),
            (1e-3, 2.0, Complex64::new(1e-4, 3e-5)),
            (1.0, 1.0, Complex64::new(0.0, 2.0)),
        ] {
            let m = [Complex64::new(a, 0.0), b, b.conj(), Complex64::new(d, 0.0)];
            let e = FixedEigen::<2>::of(&m);
            let r = (((a - d) / 2.0).powi(2) + b.norm_sqr()).sqrt();
            let (l1, l2) = ((a + d) / 2.0 + r, (a + d) / 2.0 - r);
            assert!((e.values[0] - l1).abs() < 1e-14 * l1.abs());
            assert!((e.values[1] - l2).abs() < 1e-14 * l1.abs());
            let want = [b, Complex64::new(l1 - a, 0.0)];
            let norm = (want[0].norm_sqr() + want[1].norm_sqr()).sqrt();
            let got = e.vector(0);
            let overlap = (got[0] * want[0].conj() + got[1] * want[1].conj()).norm() / norm;
            assert!((overlap - 1.0).abs() < 1e-13, "{overlap}");
        }
        // A = Q diag(l) Q^H with Q a known unitary (a complex Householder reflector times a
        // diagonal of phases): the eigenvalues are l, the eigenvectors Q's columns, also for
        // eigenvalues spanning nine decades (FDD's s1 .. s4 off a peak).
        let w = [
            Complex64::new(0.3, 0.4),
            Complex64::new(-0.5, 0.1),
            Complex64::new(0.2, -0.6),
            Complex64::new(0.1, 0.2),
        ];
        let w2: f64 = w.iter().map(|z| z.norm_sqr()).sum();
        let phases = [0.3f64, -1.1, 2.0, 0.7];
        let q = |i: usize, j: usize| {
            let h = if i == j { 1.0 } else { 0.0 } - 2.0 * w[i] * w[j].conj() / w2;
            h * Complex64::from_polar(1.0, phases[j])
        };
        for l in [[4.0, 3.0, 2.0, 1.0], [1.0, 1e-3, 1e-6, 1e-9]] {
            let a: Vec<Complex64> = (0..16)
                .map(|k| {
                    let (i, j) = (k / 4, k % 4);
                    (0..4).map(|c| q(i, c) * l[c] * q(j, c).conj()).sum()
                })
                .collect();
            let e = FixedEigen::<4>::of(&a);
            for c in 0..4 {
                assert!(
                    (e.values[c] - l[c]).abs() < 1e-12 * l[0],
                    "{} vs {}",
                    e.values[c],
                    l[c]
                );
            }
            let v = e.vector(0);
            let overlap: Complex64 = (0..4).map(|i| v[i] * q(i, 0).conj()).sum();
            assert!((overlap.norm() - 1.0).abs() < 1e-12);
        }
    }

    #[test]
    fn zero_matrix_is_fine() {
        let e = hermitian_eigen(&[Complex64::new(0.0, 0.0); 4], 2);
        assert_eq!(e.values, vec![0.0, 0.0]);
    }
}
