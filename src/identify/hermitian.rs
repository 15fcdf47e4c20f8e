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
/// The method is the general solver's (the same cyclic sweeps, rotation angles and
/// convergence test); each rotation is computed more cheaply (see `rotate_fixed`), so the
/// results agree with the general solver's to rounding, about 1e-15 relative (tested).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FixedEigen<const N: usize> {
    /// Eigenvalues in descending order.
    pub values: [f64; N],
    /// `vectors[i][c]` is component `i` of the eigenvector of `values[c]`.
    pub vectors: [[Complex64; N]; N],
}

impl<const N: usize> FixedEigen<N> {
    /// Decomposes the row-major `N x N` matrix `a` (at least `N * N` values).
    pub fn of(a: &[Complex64]) -> Self {
        let mut j = Sweeper::<N>::new(a);
        for _sweep in 0..50 {
            if !j.converged() {
                j.sweep();
            }
        }
        j.finish()
    }

    /// Decomposes two matrices at once, each exactly as [`FixedEigen::of`] would: their
    /// rotations alternate, two independent chains of dependent divisions and square roots
    /// that the core overlaps (a lone 4 x 4 rotation mostly waits on its own latency).
    pub fn of_pair(a: &[Complex64], b: &[Complex64]) -> (Self, Self) {
        let (mut ja, mut jb) = (Sweeper::<N>::new(a), Sweeper::<N>::new(b));
        for _sweep in 0..50 {
            match (ja.converged(), jb.converged()) {
                (true, true) => break,
                (false, true) => ja.sweep(),
                (true, false) => jb.sweep(),
                (false, false) => {
                    for p in 0..N {
                        for q in p + 1..N {
                            rotate_fixed(&mut ja.m, &mut ja.v, p, q);
                            rotate_fixed(&mut jb.m, &mut jb.v, p, q);
                        }
                    }
                }
            }
        }
        (ja.finish(), jb.finish())
    }

    /// The eigenvector of the `c`-th largest eigenvalue.
    pub fn vector(&self, c: usize) -> [Complex64; N] {
        std::array::from_fn(|i| self.vectors[i][c])
    }
}

/// The state of the cyclic Jacobi method on one matrix: the rotated matrix, the accumulated
/// rotations and the convergence test of the general solver.
struct Sweeper<const N: usize> {
    m: [[Complex64; N]; N],
    v: [[Complex64; N]; N],
    scale: f64,
    done: bool,
}

impl<const N: usize> Sweeper<N> {
    // Index loops on purpose: they spell out the set-up of the general solver.
    #[allow(clippy::needless_range_loop)]
    fn new(a: &[Complex64]) -> Self {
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
        Self {
            m,
            v,
            scale,
            done: scale.is_nan() || scale <= 0.0,
        }
    }

    /// Whether the off-diagonal part is negligible (checked before each sweep, once true
    /// it stays true).
    #[allow(clippy::needless_range_loop)]
    fn converged(&mut self) -> bool {
        if !self.done {
            let mut off2 = 0.0;
            for i in 0..N {
                for j in i + 1..N {
                    off2 += self.m[i][j].norm_sqr();
                }
            }
            self.done = off2.sqrt() <= 1e-15 * self.scale;
        }
        self.done
    }

    fn sweep(&mut self) {
        for p in 0..N {
            for q in p + 1..N {
                rotate_fixed(&mut self.m, &mut self.v, p, q);
            }
        }
    }

    fn finish(self) -> FixedEigen<N> {
        let Self { m, v, .. } = self;
        let mut order = [0usize; N];
        order.iter_mut().enumerate().for_each(|(i, o)| *o = i);
        order.sort_by(|&x, &y| m[y][y].re.total_cmp(&m[x][x].re));
        let mut values = [0.0; N];
        let mut vectors = [[Complex64::new(0.0, 0.0); N]; N];
        for (new_c, &c) in order.iter().enumerate() {
            values[new_c] = m[c][c].re;
            for (out, row) in vectors.iter_mut().zip(&v) {
                out[new_c] = row[c];
            }
        }
        FixedEigen { values, vectors }
    }
}

/// One complex Jacobi rotation on `(p, q)` of the Hermitian `m` (kept exactly Hermitian),
/// accumulated into `v`: the rotation of [`rotate`], computed with fewer operations, so the
/// two agree to rounding (about 1e-16 relative per rotation), not bit for bit.
///
/// `|a_pq|` is `sqrt(re^2 + im^2)` rather than `hypot` (several times slower; it only guards
/// against overflow and underflow beyond 1e+-154, far outside spectral densities, and
/// `scale` is already a plain sum of squares); the phase and the rotation are folded into
/// two complex factors once per rotation; the pivots take the closed form of the
/// two-by-two rotation, `a_pp - t |a_pq|` and `a_qq + t |a_pq|` (Golub & Van Loan, sec.
/// 8.5.2), and the entries off the pivot rows are updated once, their mirror images being
/// the conjugates.
#[allow(clippy::needless_range_loop)] // (p, q) and k index rows and columns alike
#[inline(always)] // in the unrolled sweep, p and q become constants
fn rotate_fixed<const N: usize>(
    m: &mut [[Complex64; N]; N],
    v: &mut [[Complex64; N]; N],
    p: usize,
    q: usize,
) {
    let g = m[p][q];
    let abs2 = g.norm_sqr();
    if abs2 < f64::MIN_POSITIVE {
        return;
    }
    let abs_g = abs2.sqrt();
    let inv = 1.0 / abs_g;
    let (app, aqq) = (m[p][p].re, m[q][q].re);
    let tau = (aqq - app) * (0.5 * inv);
    let t = if tau == 0.0 {
        1.0
    } else {
        tau.signum() / (tau.abs() + (1.0 + tau * tau).sqrt())
    };
    let c = 1.0 / (1.0 + t * t).sqrt();
    let s = t * c;
    // conj(e) s and conj(e) c with e = a_pq / |a_pq|.
    let (er, ei) = (g.re * inv, -g.im * inv);
    let ecs = Complex64::new(er * s, ei * s);
    let ecc = Complex64::new(er * c, ei * c);
    for k in 0..N {
        if k == p || k == q {
            continue;
        }
        let (mkp, mkq) = (m[k][p], m[k][q]);
        let kp = mkp * c - mkq * ecs;
        let kq = mkp * s + mkq * ecc;
        m[k][p] = kp;
        m[k][q] = kq;
        m[p][k] = kp.conj();
        m[q][k] = kq.conj();
    }
    for row in v.iter_mut() {
        let (vkp, vkq) = (row[p], row[q]);
        row[p] = vkp * c - vkq * ecs;
        row[q] = vkp * s + vkq * ecc;
    }
    let zero = Complex64::new(0.0, 0.0);
    m[p][q] = zero;
    m[q][p] = zero;
    let shift = t * abs_g;
    m[p][p] = Complex64::new(app - shift, 0.0);
    m[q][q] = Complex64::new(aqq + shift, 0.0);
}

/// The general solver (any size, on the heap).
pub(crate) fn hermitian_eigen_general(a: &[Complex64], n: usize) -> HermitianEigen {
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

    /// `e` agrees with the general solver's decomposition of `a` to rounding: eigenvalues to
    /// 1e-13 of the largest, eigenvectors (where the eigenvalue is separated from the others
    /// by more than 1e-6 of the largest) to 1e-9 in direction, and `A v = l v` to 1e-13.
    fn agrees_with_general(a: &[Complex64], n: usize, values: &[f64], vectors: &[Complex64]) {
        let general = hermitian_eigen_general(a, n);
        let top = general.values.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        for c in 0..n {
            assert!(
                (values[c] - general.values[c]).abs() <= 1e-13 * top,
                "n={n} value {c}: {} vs {}",
                values[c],
                general.values[c]
            );
            let gap = (0..n)
                .filter(|&o| o != c)
                .map(|o| (general.values[o] - general.values[c]).abs())
                .fold(f64::INFINITY, f64::min);
            if gap > 1e-6 * top {
                let overlap: Complex64 = (0..n)
                    .map(|i| vectors[i * n + c] * general.vectors[i * n + c].conj())
                    .sum();
                assert!((overlap.norm() - 1.0).abs() < 1e-9, "n={n} vector {c}");
            }
            for i in 0..n {
                let av: Complex64 = (0..n).map(|j| a[i * n + j] * vectors[j * n + c]).sum();
                assert!((av - values[c] * vectors[i * n + c]).norm() <= 1e-13 * top.max(1e-300));
            }
        }
    }

    #[test]
    fn the_fixed_size_solver_agrees_with_the_general_one() {
        fn check<const N: usize>(seed: u64) {
            let a = test_matrix(N, seed);
            let fixed = FixedEigen::<N>::of(&a);
            let flat: Vec<Complex64> = fixed.vectors.iter().flatten().copied().collect();
            agrees_with_general(&a, N, &fixed.values, &flat);
            let e = hermitian_eigen(&a, N);
            assert_eq!(
                (e.values.clone(), e.vectors.clone()),
                (fixed.values.to_vec(), flat)
            );
            // In pairs, each as alone (also when one converges sweeps before the other).
            let b = test_matrix(N, seed + 100);
            let zero = vec![Complex64::new(0.0, 0.0); N * N];
            for (x, y) in [(&a, &b), (&a, &zero), (&zero, &b)] {
                let (ex, ey) = FixedEigen::<N>::of_pair(x, y);
                assert_eq!(ex, FixedEigen::<N>::of(x));
                assert_eq!(ey, FixedEigen::<N>::of(y));
            }
        }
        for seed in 0..20 {
            check::<1>(seed);
            check::<2>(seed);
            check::<3>(seed);
            check::<4>(seed);
            check::<5>(seed);
            check::<8>(seed);
        }
        // A rank-one matrix (the FDD case at a clean peak), one with eigenvalues spanning
        // twelve decades, and a diagonal one.
        let u = [
            Complex64::new(0.5, 0.1),
            Complex64::new(-0.3, 0.7),
            Complex64::new(0.2, -0.2),
            Complex64::new(0.9, 0.0),
        ];
        let rank_one: Vec<Complex64> = (0..16).map(|k| u[k / 4] * u[k % 4].conj()).collect();
        let fixed = FixedEigen::<4>::of(&rank_one);
        let flat: Vec<Complex64> = fixed.vectors.iter().flatten().copied().collect();
        agrees_with_general(&rank_one, 4, &fixed.values, &flat);
        let b = test_matrix(4, 9);
        let graded: Vec<Complex64> = (0..16)
            .map(|k| {
                let (i, j) = (k / 4, k % 4);
                b[k] * 1e-4f64.powi(i as i32 + j as i32)
            })
            .collect();
        let fixed = FixedEigen::<4>::of(&graded);
        let flat: Vec<Complex64> = fixed.vectors.iter().flatten().copied().collect();
        agrees_with_general(&graded, 4, &fixed.values, &flat);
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
