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

/// Eigen-decomposition of the Hermitian `n x n` matrix `a` (row-major; only its values are
/// read, the lower triangle is taken as the conjugate of the upper).
pub fn hermitian_eigen(a: &[Complex64], n: usize) -> HermitianEigen {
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
    fn zero_matrix_is_fine() {
        let e = hermitian_eigen(&[Complex64::new(0.0, 0.0); 4], 2);
        assert_eq!(e.values, vec![0.0, 0.0]);
    }
}
