//! Eigenvalues of small dense real nonsymmetric matrices (the SSI state matrices, up to about
//! 100 x 100), with eigenvectors of selected eigenvalues only.
//!
//! SSI-cov solves one state matrix per model order and needs every eigenvalue, but the
//! eigenvectors only of the poles in the frequency band (their mode shapes and the MAC of the
//! stability check), a minority. A general eigen-decomposition accumulates the Schur vectors
//! and back-substitutes every eigenvector, about two and a half times the work of the
//! eigenvalues alone; here the eigenvalues come without any vectors and each wanted
//! eigenvector costs `O(n^2)`.
//!
//! Method (Golub & Van Loan, *Matrix Computations*, 4th ed., 7.4-7.6; LAPACK `dlahqr` and
//! `dlaein` as descriptions of the details):
//!
//! 1. The matrix is scaled by a power of two (exact) so that its largest entry is about 1:
//!    nothing below can overflow, and the eigenvalues are scaled back exactly.
//! 2. Householder reduction to upper Hessenberg form `H = Q^T A Q` (GvL 7.4.3), the
//!    reflectors kept below the subdiagonal.
//! 3. Francis implicit double-shift QR on a copy of `H` (GvL 7.5.5), applied to the active
//!    unreduced block only, since no Schur form or vectors are wanted. A subdiagonal entry
//!    is negligible by the Ahues-Tisseur test of `dlahqr` (relative to its neighbours, not to
//!    `||H||`, which keeps small eigenvalues accurate); each 2 x 2 block is standardised
//!    (`dlanv2`) so that a complex pair is exactly conjugate and a pair is real or complex
//!    consistently. After 10 and 20 iterations without deflation an exceptional shift breaks
//!    the cycles the standard shift can fall into (a cyclic permutation matrix is one), and
//!    `30 max(10, n)` iterations without deflation end in an error, never a hang.
//! 4. The eigenvector of one eigenvalue `mu`: inverse iteration on `H - mu I` in complex
//!    arithmetic (GvL 7.6.1), one LU factorisation with partial pivoting (`O(n^2)` for a
//!    Hessenberg matrix), usually one solve; back-transformed by `Q`. The left eigenvector
//!    (`y^T A = mu y^T`) comes from the same LU by transposed solves.

use std::fmt;

use faer::{Mat, MatRef};
use realfft::num_complex::Complex64;

/// Why the eigenvalues or an eigenvector could not be computed.
#[derive(Debug, Clone, PartialEq)]
pub enum StateEigenError {
    /// The matrix is not square.
    NotSquare {
        /// Rows.
        rows: usize,
        /// Columns.
        cols: usize,
    },
    /// An entry is NaN or infinite.
    NonFinite,
    /// The QR iteration did not deflate within the iteration limit.
    NoConvergence {
        /// Iterations spent on the last unreduced block.
        iterations: usize,
        /// Eigenvalues still unreduced.
        unreduced: usize,
    },
    /// An eigenvalue index beyond the matrix size.
    IndexOutOfRange {
        /// The index asked for.
        index: usize,
        /// The matrix size.
        size: usize,
    },
    /// A matrix multiplied with `Q` has the wrong number of columns.
    ColumnMismatch {
        /// Its columns.
        columns: usize,
        /// The matrix size.
        size: usize,
    },
    /// Inverse iteration did not reach a small residual (the eigenvalue is not an accurate
    /// eigenvalue of the matrix).
    NoEigenvector {
        /// The eigenvalue's index.
        index: usize,
    },
}

impl fmt::Display for StateEigenError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::NotSquare { rows, cols } => {
                write!(f, "eigenvalues need a square matrix, not {rows} x {cols}")
            }
            Self::NonFinite => write!(f, "the matrix has a NaN or infinite entry"),
            Self::NoConvergence {
                iterations,
                unreduced,
            } => write!(
                f,
                "the QR iteration did not converge: {unreduced} eigenvalues left after \
                 {iterations} iterations"
            ),
            Self::IndexOutOfRange { index, size } => {
                write!(f, "eigenvalue {index} of a {size} x {size} matrix")
            }
            Self::ColumnMismatch { columns, size } => {
                write!(
                    f,
                    "{columns} columns multiplied with a {size} x {size} matrix"
                )
            }
            Self::NoEigenvector { index } => {
                write!(
                    f,
                    "inverse iteration found no eigenvector of eigenvalue {index}"
                )
            }
        }
    }
}

impl std::error::Error for StateEigenError {}

/// Iterations without deflation before an exceptional shift (`dlahqr`'s `KEXSH`).
const EXCEPTIONAL_SHIFT_AFTER: usize = 10;

/// Inverse-iteration solves before giving up on an eigenvector.
const INVERSE_ITERATIONS: usize = 3;

/// The eigenvalues of a real square matrix, and what is kept to compute the eigenvectors of
/// any of them later: the Hessenberg form and its reflectors.
#[derive(Debug, Clone)]
pub struct RealEigen {
    n: usize,
    /// Power of two the matrix was divided by.
    scale: f64,
    /// `Q^T (A / scale) Q` on and above the subdiagonal, the Householder vectors below it
    /// (column `k` holds reflector `k` from row `k + 2`, its leading 1 implicit).
    packed: Vec<f64>,
    /// Householder coefficients, reflector `k` being `I - tau_k v_k v_k^T` on rows `k + 1..`.
    taus: Vec<f64>,
    /// The Hessenberg form alone, row-major (what inverse iteration factors).
    hessenberg_rows: Vec<f64>,
    /// Frobenius norm of `A / scale` (the same as of the Hessenberg form).
    norm: f64,
    /// Eigenvalues of `A`; a complex pair is adjacent, positive imaginary part first.
    values: Vec<Complex64>,
}

impl RealEigen {
    /// The eigenvalues of `matrix` (square, finite entries).
    pub fn new(matrix: MatRef<'_, f64>) -> Result<Self, StateEigenError> {
        Self::with_iteration_limit(matrix, None)
    }

    /// [`Self::new`] with at most `limit` QR iterations per unreduced block instead of
    /// `30 max(10, n)` (tests reach the error path with it).
    fn with_iteration_limit(
        matrix: MatRef<'_, f64>,
        limit: Option<usize>,
    ) -> Result<Self, StateEigenError> {
        let (rows, cols) = (matrix.nrows(), matrix.ncols());
        if rows != cols {
            return Err(StateEigenError::NotSquare { rows, cols });
        }
        let n = rows;
        let mut largest = 0.0_f64;
        for c in 0..n {
            for r in 0..n {
                let v = matrix[(r, c)];
                if !v.is_finite() {
                    return Err(StateEigenError::NonFinite);
                }
                largest = largest.max(v.abs());
            }
        }
        // A power of two: dividing by it is exact.
        let scale = if largest > 0.0 {
            2.0_f64.powi(largest.log2().round() as i32)
        } else {
            1.0
        };
        let mut packed = vec![0.0; n * n];
        for c in 0..n {
            for r in 0..n {
                packed[r + c * n] = matrix[(r, c)] / scale;
            }
        }
        let taus = dispatch_reduce_to_hessenberg(&mut packed, n);
        let mut work = vec![0.0; n * n];
        let mut hessenberg_rows = vec![0.0; n * n];
        let mut norm_sq = 0.0;
        for c in 0..n {
            for r in 0..n.min(c + 2) {
                let v = packed[r + c * n];
                work[r + c * n] = v;
                hessenberg_rows[r * n + c] = v;
                norm_sq += v * v;
            }
        }
        let mut values = vec![Complex64::new(0.0, 0.0); n];
        let limit = limit.unwrap_or(30 * n.max(10));
        dispatch_hessenberg_eigenvalues(&mut work, n, limit, &mut values)?;
        for v in &mut values {
            *v *= scale;
        }
        Ok(Self {
            n,
            scale,
            packed,
            taus,
            hessenberg_rows,
            norm: norm_sq.sqrt(),
            values,
        })
    }

    /// Matrix size.
    pub fn size(&self) -> usize {
        self.n
    }

    /// The eigenvalues, in the order of the (never formed) real Schur form: a complex pair is
    /// adjacent and exactly conjugate, the one with positive imaginary part first.
    pub fn values(&self) -> &[Complex64] {
        &self.values
    }

    /// The right eigenvector `x` (`A x = mu x`, unit 2-norm) of eigenvalue `index`.
    pub fn right_vector(&self, index: usize) -> Result<Vec<Complex64>, StateEigenError> {
        let lu = self.shifted_lu(index)?;
        let x = lu.inverse_iteration(index, false)?;
        Ok(self.back_transform(x))
    }

    /// The right eigenvector `y` of the Hessenberg form `H = Q^T A Q` (unit 2-norm) of
    /// eigenvalue `index`: `A`'s is `Q y`, and `M Q y` for a few rows `M` is cheapest as
    /// [`Self::rows_times_q`]`(M) y` (SSI's mode shapes `C x`).
    pub fn hessenberg_right_vector(&self, index: usize) -> Result<Vec<Complex64>, StateEigenError> {
        self.shifted_lu(index)?.inverse_iteration(index, false)
    }

    /// `M Q` for a matrix `M` of `n` columns (`Q` the orthogonal factor of the Hessenberg
    /// reduction), one reflector at a time on each row.
    pub fn rows_times_q(&self, rows: MatRef<'_, f64>) -> Result<Mat<f64>, StateEigenError> {
        let n = self.n;
        if rows.ncols() != n {
            return Err(StateEigenError::ColumnMismatch {
                columns: rows.ncols(),
                size: n,
            });
        }
        let mut out = rows.to_owned();
        let mut row = vec![0.0; n];
        for r in 0..out.nrows() {
            for (c, x) in row.iter_mut().enumerate() {
                *x = out[(r, c)];
            }
            // M Q = ((M P_0) P_1) ..: the reflectors in order, each from the right.
            for k in 0..self.taus.len() {
                self.apply_reflector(k, &mut row[k + 1..]);
            }
            for (c, x) in row.iter().enumerate() {
                out[(r, c)] = *x;
            }
        }
        Ok(out)
    }

    /// The right eigenvector `x` (`A x = mu x`) and the left eigenvector `y` (`y^T A = mu y^T`,
    /// a plain transpose), each of unit 2-norm, of eigenvalue `index`, from one factorisation.
    pub fn right_and_left_vectors(
        &self,
        index: usize,
    ) -> Result<(Vec<Complex64>, Vec<Complex64>), StateEigenError> {
        let lu = self.shifted_lu(index)?;
        let x = lu.inverse_iteration(index, false)?;
        let y = lu.inverse_iteration(index, true)?;
        Ok((self.back_transform(x), self.back_transform(y)))
    }

    /// LU factorisation of `H - mu I` (scaled) for eigenvalue `index`.
    fn shifted_lu(&self, index: usize) -> Result<ShiftedHessenbergLu, StateEigenError> {
        let n = self.n;
        if index >= n {
            return Err(StateEigenError::IndexOutOfRange { index, size: n });
        }
        let mu = self.values[index] / self.scale;
        Ok(ShiftedHessenbergLu::new(
            &self.hessenberg_rows,
            n,
            mu,
            self.norm,
        ))
    }

    /// `Q y`: a vector of the Hessenberg form to one of `A` (the reflectors are symmetric, so
    /// the same holds for left vectors: `A^T = Q H^T Q^T`).
    fn back_transform(&self, mut y: Vec<Complex64>) -> Vec<Complex64> {
        for k in (0..self.taus.len()).rev() {
            self.apply_reflector(k, &mut y[k + 1..]);
        }
        y
    }

    /// Applies reflector `k`, `I - tau v v^T` with `v = (1, packed tail)`, to `tail` (the
    /// entries `k + 1..` of a real row or a complex vector; the reflector is symmetric, so
    /// from the left and from the right are the same operation).
    fn apply_reflector<T>(&self, k: usize, tail: &mut [T])
    where
        T: Copy + std::ops::Mul<f64, Output = T> + std::ops::AddAssign + std::ops::SubAssign,
    {
        let tau = self.taus[k];
        if tau == 0.0 {
            return;
        }
        let n = self.n;
        let v = &self.packed[k * n + k + 2..(k + 1) * n];
        let mut s = tail[0];
        for (&x, &vr) in tail[1..].iter().zip(v) {
            s += x * vr;
        }
        let s = s * tau;
        tail[0] -= s;
        for (x, &vr) in tail[1..].iter_mut().zip(v) {
            *x -= s * vr;
        }
    }
}

/// Householder vector of `x` (`dlarfg`): returns `(beta, tau)` with
/// `(I - tau v v^T) x = beta e_1`, `v = (1, x[1..])` after `x[1..]` is overwritten.
/// The entries are at most about 1 (the matrix is scaled), so the plain sum of squares can
/// neither overflow nor lose more than harmless underflow.
#[inline(always)]
fn householder(x: &mut [f64]) -> (f64, f64) {
    let alpha = x[0];
    let tail_sq: f64 = x[1..].iter().map(|v| v * v).sum();
    if tail_sq == 0.0 {
        return (alpha, 0.0);
    }
    let norm = (alpha * alpha + tail_sq).sqrt();
    let beta = if alpha >= 0.0 { -norm } else { norm };
    let tau = (beta - alpha) / beta;
    let f = 1.0 / (alpha - beta);
    for v in &mut x[1..] {
        *v *= f;
    }
    (beta, tau)
}

/// Reduces the column-major `n x n` matrix `a` in place to upper Hessenberg form by
/// Householder similarity transforms, keeping reflector `k` below the subdiagonal of column
/// `k`; returns the coefficients `tau_k`.
#[inline(always)]
fn reduce_to_hessenberg(a: &mut [f64], n: usize) -> Vec<f64> {
    let mut taus = Vec::with_capacity(n.saturating_sub(2));
    let mut w = vec![0.0; n];
    for k in 0..n.saturating_sub(2) {
        let (beta, tau) = householder(&mut a[k * n + k + 1..(k + 1) * n]);
        taus.push(tau);
        if tau == 0.0 {
            continue;
        }
        a[k * n + k + 1] = beta;
        let v = a[k * n + k + 2..(k + 1) * n].to_vec();
        // From the left on rows k+1.., columns k+1.. (column k is already beta e_1).
        for j in k + 1..n {
            let col = &mut a[j * n + k + 1..(j + 1) * n];
            let mut s = col[0];
            for (c, vr) in col[1..].iter().zip(&v) {
                s += c * vr;
            }
            s *= tau;
            col[0] -= s;
            for (c, vr) in col[1..].iter_mut().zip(&v) {
                *c -= s * vr;
            }
        }
        // From the right on columns k+1.., every row: w = A v, A -= tau w v^T.
        w.copy_from_slice(&a[(k + 1) * n..(k + 2) * n]);
        for (j, vj) in v.iter().enumerate() {
            let col = &a[(k + 2 + j) * n..(k + 3 + j) * n];
            for (wr, c) in w.iter_mut().zip(col) {
                *wr += vj * c;
            }
        }
        for (wr, c) in w.iter().zip(&mut a[(k + 1) * n..(k + 2) * n]) {
            *c -= tau * wr;
        }
        for (j, vj) in v.iter().enumerate() {
            let f = tau * vj;
            let col = &mut a[(k + 2 + j) * n..(k + 3 + j) * n];
            for (c, wr) in col.iter_mut().zip(&w) {
                *c -= f * wr;
            }
        }
    }
    taus
}

/// The eigenvalues of the 2 x 2 block `[a b; c d]`, standardised as `dlanv2` does: real
/// eigenvalues when the block is (numerically) reducible to triangular form, else an exactly
/// conjugate pair `(p + i q, p - i q)` with `q > 0` computed from the rotated block with
/// equal diagonal, where `q = sqrt|b'| sqrt|c'|` is accurate.
#[inline(always)]
fn block_eigenvalues(a: f64, b: f64, c: f64, d: f64) -> (Complex64, Complex64) {
    let real = |x: f64, y: f64| (Complex64::new(x, 0.0), Complex64::new(y, 0.0));
    if c == 0.0 || b == 0.0 {
        return real(a, d);
    }
    if a == d && b.signum() != c.signum() {
        let q = b.abs().sqrt() * c.abs().sqrt();
        return (Complex64::new(a, q), Complex64::new(a, -q));
    }
    let temp = a - d;
    let p = 0.5 * temp;
    let bcmax = b.abs().max(c.abs());
    let bcmis = b.abs().min(c.abs()) * b.signum() * c.signum();
    let scale = p.abs().max(bcmax);
    let z = p / scale * p + bcmax / scale * bcmis;
    if z >= 4.0 * f64::EPSILON {
        // Real eigenvalues, computed without cancellation.
        let z = p + p.signum() * scale.sqrt() * z.sqrt();
        return real(d + z, d - bcmax / z * bcmis);
    }
    // Complex or nearly equal real eigenvalues: the rotation that equalises the diagonal.
    let sigma = b + c;
    let tau = sigma.hypot(temp);
    let cs = (0.5 * (1.0 + sigma.abs() / tau)).sqrt();
    let sn = -(p / (tau * cs)) * sigma.signum();
    let (aa, bb) = (a * cs + b * sn, -a * sn + b * cs);
    let (cc, dd) = (c * cs + d * sn, -c * sn + d * cs);
    let b2 = bb * cs + dd * sn;
    let c2 = -aa * sn + cc * cs;
    let mid = 0.5 * ((aa * cs + cc * sn) + (-bb * sn + dd * cs));
    if b2 == 0.0 || c2 == 0.0 {
        return real(mid, mid);
    }
    let q = b2.abs().sqrt() * c2.abs().sqrt();
    if b2.signum() == c2.signum() {
        real(mid + q * c2.signum(), mid - q * c2.signum())
    } else {
        (Complex64::new(mid, q), Complex64::new(mid, -q))
    }
}

/// Whether subdiagonal `h[k][k-1]` is negligible (`dlahqr`'s test): below `smlnum`, or small
/// against its diagonal neighbours and, by Ahues & Tisseur's refinement, against the
/// product that bounds its effect on the eigenvalues.
#[inline(always)]
fn negligible_subdiagonal(t: &[f64], n: usize, k: usize, hi: usize) -> bool {
    let at = |r: usize, c: usize| t[r + c * n];
    let ulp = f64::EPSILON;
    let smlnum = f64::MIN_POSITIVE * (n as f64 / ulp);
    let sub = at(k, k - 1).abs();
    if sub <= smlnum {
        return true;
    }
    let mut tst = at(k - 1, k - 1).abs() + at(k, k).abs();
    if tst == 0.0 {
        if k >= 2 {
            tst += at(k - 1, k - 2).abs();
        }
        if k < hi {
            tst += at(k + 1, k).abs();
        }
    }
    if sub > ulp * tst {
        return false;
    }
    let sup = at(k - 1, k).abs();
    let (ab, ba) = (sub.max(sup), sub.min(sup));
    let diff = (at(k - 1, k - 1) - at(k, k)).abs();
    let dkk = at(k, k).abs();
    let (aa, bb) = (dkk.max(diff), dkk.min(diff));
    let s = aa + ab;
    ba * (ab / s) <= smlnum.max(ulp * (bb * (aa / s)))
}

/// The two shifts of one Francis step on the active block `lo..=hi`, as real and imaginary
/// parts `(s1, s2)`: the eigenvalues of the trailing 2 x 2 block (a real pair is replaced by
/// twice the one nearer the corner entry, `dlahqr`'s choice), or after `since_deflation`
/// reaches a multiple of 10 an exceptional pair built from the subdiagonal.
#[inline(always)]
fn francis_shifts(
    t: &[f64],
    n: usize,
    lo: usize,
    hi: usize,
    since_deflation: usize,
) -> (Complex64, Complex64) {
    let at = |r: usize, c: usize| t[r + c * n];
    let (h11, h21, h12, h22) = if since_deflation.is_multiple_of(2 * EXCEPTIONAL_SHIFT_AFTER) {
        let s = at(hi, hi - 1).abs() + at(hi - 1, hi - 2).abs();
        let h = 0.75 * s + at(hi, hi);
        (h, s, -0.4375 * s, h)
    } else if since_deflation.is_multiple_of(EXCEPTIONAL_SHIFT_AFTER) {
        let s = at(lo + 1, lo).abs() + at(lo + 2, lo + 1).abs();
        let h = 0.75 * s + at(lo, lo);
        (h, s, -0.4375 * s, h)
    } else {
        (
            at(hi - 1, hi - 1),
            at(hi, hi - 1),
            at(hi - 1, hi),
            at(hi, hi),
        )
    };
    let s = h11.abs() + h12.abs() + h21.abs() + h22.abs();
    if s == 0.0 {
        return (Complex64::new(0.0, 0.0), Complex64::new(0.0, 0.0));
    }
    let (h11, h12, h21, h22) = (h11 / s, h12 / s, h21 / s, h22 / s);
    let tr = 0.5 * (h11 + h22);
    let det = (h11 - tr) * (h22 - tr) - h12 * h21;
    let root = det.abs().sqrt();
    if det >= 0.0 {
        (
            Complex64::new(tr * s, root * s),
            Complex64::new(tr * s, -root * s),
        )
    } else {
        let (r1, r2) = (tr + root, tr - root);
        let r = if (r1 - h22).abs() <= (r2 - h22).abs() {
            r1
        } else {
            r2
        };
        let r = Complex64::new(r * s, 0.0);
        (r, r)
    }
}

/// Start row `m` of the bulge and the first column of `(H - s1)(H - s2)` scaled (3 entries)
/// at that row: the lowest `m >= lo` from which two consecutive small subdiagonals make the
/// step start there (GvL 7.5.5, `dlahqr`).
#[inline(always)]
fn bulge_start(
    t: &[f64],
    n: usize,
    lo: usize,
    hi: usize,
    (s1, s2): (Complex64, Complex64),
) -> (usize, [f64; 3]) {
    let at = |r: usize, c: usize| t[r + c * n];
    let mut m = hi - 2;
    loop {
        let mut h21s = at(m + 1, m);
        let s = (at(m, m) - s2.re).abs() + s2.im.abs() + h21s.abs();
        h21s /= s;
        let mut v = [
            h21s * at(m, m + 1) + (at(m, m) - s1.re) * ((at(m, m) - s2.re) / s)
                - s1.im * (s2.im / s),
            h21s * (at(m, m) + at(m + 1, m + 1) - s1.re - s2.re),
            h21s * at(m + 2, m + 1),
        ];
        let s = v[0].abs() + v[1].abs() + v[2].abs();
        for x in &mut v {
            *x /= s;
        }
        if m == lo {
            return (m, v);
        }
        let h00 = at(m, m - 1).abs() * (v[1].abs() + v[2].abs());
        let h01 = v[0].abs() * (at(m - 1, m - 1).abs() + at(m, m).abs() + at(m + 1, m + 1).abs());
        if h00 <= f64::EPSILON * h01 {
            return (m, v);
        }
        m -= 1;
    }
}

/// One implicit double-shift Francis step on the active block `lo..=hi`, chasing the bulge
/// from row `m` with the reflectors applied inside the block only.
#[inline(always)]
fn francis_step(t: &mut [f64], n: usize, lo: usize, hi: usize, m: usize, first: [f64; 3]) {
    let mut v = first;
    for k in m..hi {
        let nr = 3.min(hi - k + 1);
        if k > m {
            for (r, x) in v.iter_mut().enumerate().take(nr) {
                *x = t[k + r + (k - 1) * n];
            }
        }
        let (beta, tau) = householder(&mut v[..nr]);
        if k > m {
            t[k + (k - 1) * n] = beta;
            t[k + 1 + (k - 1) * n] = 0.0;
            if k + 1 < hi {
                t[k + 2 + (k - 1) * n] = 0.0;
            }
        } else if m > lo {
            // The step starts below a negligible (but kept) subdiagonal: the reflector
            // changes it as if the whole column were transformed (`dlahqr`'s form, which
            // stays right when v[1], v[2] underflow).
            t[k + (k - 1) * n] *= 1.0 - tau;
        }
        if tau == 0.0 {
            continue;
        }
        let v2 = v[1];
        let (t1, t2) = (tau, tau * v2);
        if nr == 3 {
            let v3 = v[2];
            let t3 = tau * v3;
            for j in k..=hi {
                let c = &mut t[j * n + k..j * n + k + 3];
                let s = c[0] + v2 * c[1] + v3 * c[2];
                c[0] -= s * t1;
                c[1] -= s * t2;
                c[2] -= s * t3;
            }
            let last = (k + 3).min(hi);
            let (c0, rest) = t[k * n..(k + 3) * n].split_at_mut(n);
            let (c1, c2) = rest.split_at_mut(n);
            for ((x0, x1), x2) in c0[lo..=last]
                .iter_mut()
                .zip(&mut c1[lo..=last])
                .zip(&mut c2[lo..=last])
            {
                let s = *x0 + v2 * *x1 + v3 * *x2;
                *x0 -= s * t1;
                *x1 -= s * t2;
                *x2 -= s * t3;
            }
        } else {
            for j in k..=hi {
                let c = &mut t[j * n + k..j * n + k + 2];
                let s = c[0] + v2 * c[1];
                c[0] -= s * t1;
                c[1] -= s * t2;
            }
            let (c0, c1) = t[k * n..(k + 2) * n].split_at_mut(n);
            for (x0, x1) in c0[lo..=hi].iter_mut().zip(&mut c1[lo..=hi]) {
                let s = *x0 + v2 * *x1;
                *x0 -= s * t1;
                *x1 -= s * t2;
            }
        }
    }
}

/// The eigenvalues of the column-major upper Hessenberg matrix `t` (destroyed) into
/// `values`, at most `limit` iterations per unreduced block.
#[inline(always)]
fn hessenberg_eigenvalues(
    t: &mut [f64],
    n: usize,
    limit: usize,
    values: &mut [Complex64],
) -> Result<(), StateEigenError> {
    // Eigenvalues hi+1.. are found; the block being worked on ends at hi.
    let mut end = n;
    while end > 0 {
        let hi = end - 1;
        let mut lo = 0;
        let mut deflated = false;
        for its in 0..=limit {
            // The lowest negligible subdiagonal splits off the active block lo..=hi.
            let mut k = hi;
            while k > lo && !negligible_subdiagonal(t, n, k, hi) {
                k -= 1;
            }
            lo = k;
            if lo > 0 {
                t[lo + (lo - 1) * n] = 0.0;
            }
            if lo + 1 >= hi {
                deflated = true;
                break;
            }
            if its == limit {
                break;
            }
            let shifts = francis_shifts(t, n, lo, hi, its + 1);
            let (m, first) = bulge_start(t, n, lo, hi, shifts);
            francis_step(t, n, lo, hi, m, first);
        }
        if !deflated {
            return Err(StateEigenError::NoConvergence {
                iterations: limit,
                unreduced: end,
            });
        }
        if lo == hi {
            values[hi] = Complex64::new(t[hi + hi * n], 0.0);
        } else {
            let at = |r: usize, c: usize| t[r + c * n];
            let (e1, e2) = block_eigenvalues(at(lo, lo), at(lo, hi), at(hi, lo), at(hi, hi));
            values[lo] = e1;
            values[hi] = e2;
        }
        end = lo;
    }
    Ok(())
}

/// [`reduce_to_hessenberg`] compiled for AVX2 (4 doubles per instruction).
///
/// # Safety
/// The CPU must support AVX2 (checked by the caller at run time).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn reduce_to_hessenberg_avx2(a: &mut [f64], n: usize) -> Vec<f64> {
    reduce_to_hessenberg(a, n)
}

/// [`hessenberg_eigenvalues`] compiled for AVX2.
///
/// # Safety
/// The CPU must support AVX2 (checked by the caller at run time).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn hessenberg_eigenvalues_avx2(
    t: &mut [f64],
    n: usize,
    limit: usize,
    values: &mut [Complex64],
) -> Result<(), StateEigenError> {
    hessenberg_eigenvalues(t, n, limit, values)
}

/// The reduction on the widest kernel the CPU runs. Every kernel performs the same
/// operations in the same order (no fused multiply-add), so results do not depend on the
/// CPU.
fn dispatch_reduce_to_hessenberg(a: &mut [f64], n: usize) -> Vec<f64> {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: AVX2 support was just checked.
        return unsafe { reduce_to_hessenberg_avx2(a, n) };
    }
    reduce_to_hessenberg(a, n)
}

/// The QR iteration on the widest kernel the CPU runs (the same results on every CPU, as
/// for the reduction).
fn dispatch_hessenberg_eigenvalues(
    t: &mut [f64],
    n: usize,
    limit: usize,
    values: &mut [Complex64],
) -> Result<(), StateEigenError> {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: AVX2 support was just checked.
        return unsafe { hessenberg_eigenvalues_avx2(t, n, limit, values) };
    }
    hessenberg_eigenvalues(t, n, limit, values)
}

/// `P (H - mu I) = L U` for an upper Hessenberg `H`: partial pivoting only ever swaps rows
/// `k` and `k + 1`, so `L` is one multiplier per column and `U` is upper triangular. Complex
/// numbers are held as separate real and imaginary arrays, so that the row operations
/// vectorise.
struct ShiftedHessenbergLu {
    n: usize,
    /// `U`, row-major (the elimination works on rows), real and imaginary parts.
    u_re: Vec<f64>,
    u_im: Vec<f64>,
    /// Multiplier of column `k` and whether rows `k`, `k + 1` were swapped first.
    steps: Vec<(Complex64, bool)>,
    /// Relative residual an eigenvector must reach: `10 sqrt(n) eps`.
    tolerance: f64,
    /// Frobenius norm of `H`.
    norm: f64,
}

/// `x -= m y` on split complex vectors.
fn sub_scaled(x_re: &mut [f64], x_im: &mut [f64], m: Complex64, y_re: &[f64], y_im: &[f64]) {
    for (((xr, xi), yr), yi) in x_re.iter_mut().zip(x_im.iter_mut()).zip(y_re).zip(y_im) {
        *xr -= m.re * yr - m.im * yi;
        *xi -= m.re * yi + m.im * yr;
    }
}

/// `sum x_k y_k` of split complex vectors, four partial sums for instruction parallelism.
fn dot(x_re: &[f64], x_im: &[f64], y_re: &[f64], y_im: &[f64]) -> Complex64 {
    let mut re = [0.0; 4];
    let mut im = [0.0; 4];
    let chunks = x_re.len() / 4 * 4;
    for c in (0..chunks).step_by(4) {
        for q in 0..4 {
            let (a, b, e, f) = (x_re[c + q], x_im[c + q], y_re[c + q], y_im[c + q]);
            re[q] += a * e - b * f;
            im[q] += a * f + b * e;
        }
    }
    for k in chunks..x_re.len() {
        let (a, b, e, f) = (x_re[k], x_im[k], y_re[k], y_im[k]);
        re[0] += a * e - b * f;
        im[0] += a * f + b * e;
    }
    Complex64::new(
        (re[0] + re[1]) + (re[2] + re[3]),
        (im[0] + im[1]) + (im[2] + im[3]),
    )
}

impl ShiftedHessenbergLu {
    /// The factorisation of `H - mu I`, `H` given row-major (`rows`, zero below the
    /// subdiagonal). A pivot below `eps ||H||` (the shift is an eigenvalue, so one is
    /// expected) is raised to it, as inverse iteration wants (`dlaein`).
    fn new(rows: &[f64], n: usize, mu: Complex64, norm: f64) -> Self {
        let mut u_re = rows.to_vec();
        let mut u_im = vec![0.0; n * n];
        for k in 0..n {
            u_re[k * n + k] -= mu.re;
            u_im[k * n + k] = -mu.im;
        }
        let floor = (f64::EPSILON * norm).max(f64::MIN_POSITIVE);
        let mut steps = Vec::with_capacity(n.saturating_sub(1));
        for k in 0..n.saturating_sub(1) {
            let (top_re, rest_re) = u_re.split_at_mut((k + 1) * n);
            let (top_im, rest_im) = u_im.split_at_mut((k + 1) * n);
            let (kr, ki) = (&mut top_re[k * n + k..], &mut top_im[k * n + k..]);
            let (nr, ni) = (&mut rest_re[k..n], &mut rest_im[k..n]);
            let swap = nr[0].abs() + ni[0].abs() > kr[0].abs() + ki[0].abs();
            if swap {
                kr.swap_with_slice(nr);
                ki.swap_with_slice(ni);
            }
            if kr[0].abs() + ki[0].abs() < floor {
                kr[0] = floor;
                ki[0] = 0.0;
            }
            let mult = Complex64::new(nr[0], ni[0]) / Complex64::new(kr[0], ki[0]);
            nr[0] = 0.0;
            ni[0] = 0.0;
            sub_scaled(&mut nr[1..], &mut ni[1..], mult, &kr[1..], &ki[1..]);
            steps.push((mult, swap));
        }
        if n > 0 && u_re[n * n - 1].abs() + u_im[n * n - 1].abs() < floor {
            u_re[n * n - 1] = floor;
            u_im[n * n - 1] = 0.0;
        }
        Self {
            n,
            u_re,
            u_im,
            steps,
            tolerance: 10.0 * (n as f64).sqrt() * f64::EPSILON,
            norm,
        }
    }

    /// Solves `(H - mu I) x = b` (or the transposed system) in place.
    fn solve(&self, b_re: &mut [f64], b_im: &mut [f64], transposed: bool) {
        let n = self.n;
        let pivot = |r: usize| Complex64::new(self.u_re[r * n + r], self.u_im[r * n + r]);
        if !transposed {
            for (k, (mult, swap)) in self.steps.iter().enumerate() {
                if *swap {
                    b_re.swap(k, k + 1);
                    b_im.swap(k, k + 1);
                }
                let bk = Complex64::new(b_re[k], b_im[k]);
                let d = mult * bk;
                b_re[k + 1] -= d.re;
                b_im[k + 1] -= d.im;
            }
            for r in (0..n).rev() {
                let (ur, ui) = (
                    &self.u_re[r * n..(r + 1) * n],
                    &self.u_im[r * n..(r + 1) * n],
                );
                let s = Complex64::new(b_re[r], b_im[r])
                    - dot(&ur[r + 1..], &ui[r + 1..], &b_re[r + 1..], &b_im[r + 1..]);
                let x = s / pivot(r);
                b_re[r] = x.re;
                b_im[r] = x.im;
            }
        } else {
            // U^T z = b by columns of U^T (rows of U), then the steps transposed, reversed.
            for r in 0..n {
                let z = Complex64::new(b_re[r], b_im[r]) / pivot(r);
                b_re[r] = z.re;
                b_im[r] = z.im;
                let (ur, ui) = (
                    &self.u_re[r * n..(r + 1) * n],
                    &self.u_im[r * n..(r + 1) * n],
                );
                let (tr, ti) = (&mut b_re[r + 1..], &mut b_im[r + 1..]);
                sub_scaled(tr, ti, z, &ur[r + 1..], &ui[r + 1..]);
            }
            for (k, (mult, swap)) in self.steps.iter().enumerate().rev() {
                let d = mult * Complex64::new(b_re[k + 1], b_im[k + 1]);
                b_re[k] -= d.re;
                b_im[k] -= d.im;
                if *swap {
                    b_re.swap(k, k + 1);
                    b_im.swap(k, k + 1);
                }
            }
        }
    }

    /// Inverse iteration: solve, normalise, until the relative residual
    /// `||b|| / (||H|| ||x||)` of the solve is below the tolerance. The start vector has
    /// quasi-random positive entries (additive recurrence of the plastic number): a vector
    /// of ones would have no component along some eigenvectors of symmetric-looking
    /// matrices (`[0 1; 1 0]`), and then no growth ever.
    fn inverse_iteration(
        &self,
        index: usize,
        transposed: bool,
    ) -> Result<Vec<Complex64>, StateEigenError> {
        let n = self.n;
        let mut x_re: Vec<f64> = (0..n)
            .map(|r| 0.5 + (0.754_877_666_246_692_7 * r as f64).fract())
            .collect();
        let mut x_im = vec![0.0; n];
        let start_norm = x_re.iter().map(|v| v * v).sum::<f64>().sqrt();
        for v in &mut x_re {
            *v /= start_norm;
        }
        let joined = |re: &[f64], im: &[f64]| {
            re.iter()
                .zip(im)
                .map(|(a, b)| Complex64::new(*a, *b))
                .collect::<Vec<_>>()
        };
        if self.norm == 0.0 {
            // The zero matrix: every vector is an eigenvector.
            return Ok(joined(&x_re, &x_im));
        }
        for _ in 0..INVERSE_ITERATIONS {
            self.solve(&mut x_re, &mut x_im, transposed);
            let norm = x_re
                .iter()
                .zip(&x_im)
                .map(|(a, b)| a * a + b * b)
                .sum::<f64>()
                .sqrt();
            if !norm.is_finite() || norm == 0.0 {
                break;
            }
            for (a, b) in x_re.iter_mut().zip(&mut x_im) {
                *a /= norm;
                *b /= norm;
            }
            if 1.0 <= self.tolerance * self.norm * norm {
                return Ok(joined(&x_re, &x_im));
            }
        }
        Err(StateEigenError::NoEigenvector { index })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::synth::prng::Xoshiro256PlusPlus;
    use faer::linalg::solvers::DenseSolveCore;

    fn random_matrix(n: usize, seed: u64) -> Mat<f64> {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
        Mat::from_fn(n, n, |_, _| rng.standard_normal())
    }

    fn random_orthogonal(n: usize, seed: u64) -> Mat<f64> {
        random_matrix(n, seed).qr().compute_thin_Q()
    }

    fn frobenius(a: &Mat<f64>) -> f64 {
        let mut s = 0.0;
        for c in 0..a.ncols() {
            for r in 0..a.nrows() {
                s += a[(r, c)] * a[(r, c)];
            }
        }
        s.sqrt()
    }

    fn norm(x: &[Complex64]) -> f64 {
        x.iter().map(|z| z.norm_sqr()).sum::<f64>().sqrt()
    }

    /// `|x^H y|^2 / (|x|^2 |y|^2)`.
    fn mac(x: &[Complex64], y: &[Complex64]) -> f64 {
        let d: Complex64 = x.iter().zip(y).map(|(a, b)| a.conj() * b).sum();
        d.norm_sqr() / (norm(x).powi(2) * norm(y).powi(2))
    }

    /// `||M x - mu x|| / (||M|| ||x||)`, `M = A` or `A^T`.
    fn residual(a: &Mat<f64>, transposed: bool, mu: Complex64, x: &[Complex64]) -> f64 {
        let n = a.nrows();
        let r: Vec<Complex64> = (0..n)
            .map(|i| {
                (0..n)
                    .map(|k| x[k] * if transposed { a[(k, i)] } else { a[(i, k)] })
                    .sum::<Complex64>()
                    - mu * x[i]
            })
            .collect();
        norm(&r) / (frobenius(a).max(f64::MIN_POSITIVE) * norm(x))
    }

    /// Pairs each of `ours` with the nearest unused of `theirs`; the largest distance.
    fn match_sets(ours: &[Complex64], theirs: &[Complex64]) -> (f64, Vec<usize>) {
        let mut used = vec![false; theirs.len()];
        let mut worst = 0.0_f64;
        let mut pairing = Vec::new();
        for mu in ours {
            let (j, d) = theirs
                .iter()
                .enumerate()
                .filter(|(j, _)| !used[*j])
                .map(|(j, t)| (j, (mu - t).norm()))
                .min_by(|a, b| a.1.total_cmp(&b.1))
                .unwrap();
            used[j] = true;
            worst = worst.max(d);
            pairing.push(j);
        }
        (worst, pairing)
    }

    /// What one comparison with faer found, relative to `||A||`.
    #[derive(Debug, Default)]
    struct Agreement {
        values: f64,
        right_residual: f64,
        left_residual: f64,
        worst_mac: f64,
    }

    /// Eigenvalues as sets against faer's `eigen()`; every right and left eigenvector by its
    /// residual, and the right ones by MAC against faer's where the eigenvalue is separated
    /// from the others by `separation ||A||` (elsewhere the eigenvector is not determined).
    fn against_faer(a: &Mat<f64>, separation: f64) -> Agreement {
        let ours = RealEigen::new(a.as_ref()).unwrap();
        let reference = a.eigen().unwrap();
        let theirs: Vec<Complex64> = reference.S().column_vector().iter().copied().collect();
        let scale = frobenius(a).max(f64::MIN_POSITIVE);
        let (worst, pairing) = match_sets(ours.values(), &theirs);
        let mut out = Agreement {
            values: worst / scale,
            worst_mac: 1.0,
            ..Agreement::default()
        };
        for (k, (&mu, &j)) in ours.values().iter().zip(&pairing).enumerate() {
            let (x, y) = ours.right_and_left_vectors(k).unwrap();
            assert!((norm(&x) - 1.0).abs() < 1e-12 && (norm(&y) - 1.0).abs() < 1e-12);
            out.right_residual = out.right_residual.max(residual(a, false, mu, &x));
            out.left_residual = out.left_residual.max(residual(a, true, mu, &y));
            let gap = ours
                .values()
                .iter()
                .enumerate()
                .filter(|(i, _)| *i != k)
                .map(|(_, v)| (v - mu).norm())
                .fold(f64::INFINITY, f64::min);
            if gap > separation * scale {
                let faer_x: Vec<Complex64> =
                    (0..a.nrows()).map(|r| reference.U()[(r, j)]).collect();
                out.worst_mac = out.worst_mac.min(mac(&x, &faer_x));
            }
        }
        out
    }

    fn assert_agrees(a: &Mat<f64>, what: &str) {
        let g = against_faer(a, 1e-3);
        assert!(g.values < 1e-12, "{what}: {g:?}");
        assert!(
            g.right_residual < 1e-13 && g.left_residual < 1e-13,
            "{what}: {g:?}"
        );
        assert!(g.worst_mac > 1.0 - 1e-10, "{what}: {g:?}");
    }

    /// Gaussian random matrices (most have complex pairs) of sizes 2..80, three seeds each.
    #[test]
    fn random_matrices_agree_with_faer() {
        for n in [2, 3, 4, 5, 6, 7, 9, 12, 16, 23, 31, 40, 52, 64, 80] {
            for seed in 0..3 {
                let a = random_matrix(n, 1000 * n as u64 + seed);
                let ours = RealEigen::new(a.as_ref()).unwrap();
                if n >= 4 {
                    assert!(ours.values().iter().any(|v| v.im != 0.0), "n = {n}");
                }
                assert_agrees(&a, &format!("n = {n}, seed {seed}"));
            }
        }
    }

    /// Complex pairs come exactly conjugate and adjacent, positive imaginary part first.
    #[test]
    fn complex_pairs_are_exactly_conjugate() {
        let a = random_matrix(30, 7);
        let eig = RealEigen::new(a.as_ref()).unwrap();
        let v = eig.values();
        let mut k = 0;
        while k < v.len() {
            if v[k].im != 0.0 {
                assert!(v[k].im > 0.0 && v[k + 1] == v[k].conj(), "{v:?}");
                k += 2;
            } else {
                k += 1;
            }
        }
    }

    /// `blkdiag(r_k R(theta_k))` turned by a random orthogonal `Q`: eigenvalues
    /// `r_k e^(+-i theta_k)` and eigenvectors `Q (.., 1, -i, ..)` (for `+i theta_k`) in closed
    /// form.
    #[test]
    fn rotations_with_decay_have_their_closed_form_eigenpairs() {
        let blocks: [(f64, f64); 5] = [
            (0.95, 0.3),
            (0.8, 1.1),
            (0.99, 0.05),
            (0.6, 2.5),
            (0.9, 1.7),
        ];
        let n = 2 * blocks.len();
        let mut d = Mat::<f64>::zeros(n, n);
        for (b, (r, th)) in blocks.iter().enumerate() {
            let (c, s) = (th.cos(), th.sin());
            d[(2 * b, 2 * b)] = r * c;
            d[(2 * b, 2 * b + 1)] = -r * s;
            d[(2 * b + 1, 2 * b)] = r * s;
            d[(2 * b + 1, 2 * b + 1)] = r * c;
        }
        let q = random_orthogonal(n, 3);
        let a = &q * &d * q.transpose();
        let eig = RealEigen::new(a.as_ref()).unwrap();
        for (b, (r, th)) in blocks.iter().enumerate() {
            let want = Complex64::from_polar(*r, *th);
            let (k, got) = eig
                .values()
                .iter()
                .enumerate()
                .min_by(|x, y| (x.1 - want).norm().total_cmp(&(y.1 - want).norm()))
                .unwrap();
            assert!((got - want).norm() < 1e-14, "{got} vs {want}");
            let shape: Vec<Complex64> = (0..n)
                .map(|row| {
                    Complex64::new(q[(row, 2 * b)], 0.0) - Complex64::i() * q[(row, 2 * b + 1)]
                })
                .collect();
            let x = eig.right_vector(k).unwrap();
            assert!(1.0 - mac(&x, &shape) < 1e-14, "{}", mac(&x, &shape));
            assert!(
                eig.values()
                    .iter()
                    .any(|v| (v - want.conj()).norm() < 1e-14)
            );
        }
    }

    /// Repeated and close eigenvalues of a normal matrix (well conditioned however close):
    /// the values to rounding, the vectors by residual (a repeated eigenvalue's eigenvector
    /// is any vector of its eigenspace, so no MAC against faer there).
    #[test]
    fn repeated_and_close_eigenvalues() {
        let diag = [
            1.0,
            1.0,
            1.0,
            -0.5,
            -0.5,
            0.3,
            0.3 + 1e-9,
            0.7,
            0.7 + 1e-12,
            0.0,
        ];
        let n = diag.len() + 4;
        let mut d = Mat::<f64>::zeros(n, n);
        for (k, v) in diag.iter().enumerate() {
            d[(k, k)] = *v;
        }
        // A repeated complex pair 0.5 +- 0.5 i.
        for b in 0..2 {
            let k = diag.len() + 2 * b;
            d[(k, k)] = 0.5;
            d[(k + 1, k + 1)] = 0.5;
            d[(k, k + 1)] = -0.5;
            d[(k + 1, k)] = 0.5;
        }
        let q = random_orthogonal(n, 11);
        let a = &q * &d * q.transpose();
        let g = against_faer(&a, 1e-3);
        assert!(g.values < 1e-12, "{g:?}");
        assert!(g.right_residual < 1e-13 && g.left_residual < 1e-13, "{g:?}");
        assert!(g.worst_mac > 1.0 - 1e-10, "{g:?}");
        let eig = RealEigen::new(a.as_ref()).unwrap();
        let mut want: Vec<Complex64> = diag.iter().map(|v| Complex64::new(*v, 0.0)).collect();
        want.extend([Complex64::new(0.5, 0.5), Complex64::new(0.5, -0.5)].repeat(2));
        let (worst, _) = match_sets(eig.values(), &want);
        assert!(worst < 1e-14, "{worst}");
    }

    /// A defective 3 x 3 Jordan block at 0.5 inside a random matrix: its eigenvalue is
    /// determined only to about `eps^(1/3) ~ 6e-6` (by anyone), the others agree with faer,
    /// and every computed eigenvector has a small residual.
    #[test]
    fn defective_jordan_block() {
        let n = 9;
        let mut d = random_matrix(n, 5);
        for r in 0..n {
            for c in 0..r.min(3) {
                d[(r, c)] = 0.0;
            }
        }
        for r in 0..3 {
            for c in 0..3 {
                d[(r, c)] = match c as isize - r as isize {
                    0 => 0.5,
                    1 => 1.0,
                    _ => 0.0,
                };
            }
        }
        let q = random_orthogonal(n, 6);
        let a = &q * &d * q.transpose();
        let eig = RealEigen::new(a.as_ref()).unwrap();
        let near: Vec<&Complex64> = eig
            .values()
            .iter()
            .filter(|v| (*v - 0.5).norm() < 1e-3)
            .collect();
        assert_eq!(near.len(), 3, "{:?}", eig.values());
        let g = against_faer(&a, 1e-2);
        assert!(g.values < 1e-4, "{g:?}");
        assert!(g.right_residual < 1e-13 && g.left_residual < 1e-13, "{g:?}");
        assert!(g.worst_mac > 1.0 - 1e-10, "{g:?}");
        for v in near {
            assert!((v - 0.5).norm() < 1e-4, "{v}");
        }
    }

    /// The zero matrix, a matrix with zero rows and columns, and 0 x 0 / 1 x 1.
    #[test]
    fn zeros_and_tiny_sizes() {
        let z = Mat::<f64>::zeros(6, 6);
        let eig = RealEigen::new(z.as_ref()).unwrap();
        assert!(eig.values().iter().all(|v| *v == Complex64::new(0.0, 0.0)));
        let (x, y) = eig.right_and_left_vectors(2).unwrap();
        assert!((norm(&x) - 1.0).abs() < 1e-15 && (norm(&y) - 1.0).abs() < 1e-15);
        // Zero row and column k: a simple eigenvalue 0 with both eigenvectors e_k; two such
        // pairs, a non-defective double 0.
        let mut a = random_matrix(12, 8);
        for k in 0..12 {
            for j in [3, 7] {
                a[(j, k)] = 0.0;
                a[(k, j)] = 0.0;
            }
        }
        assert_agrees(&a, "zero rows and columns");
        // A zero row and two zero columns elsewhere: 0 is a triple eigenvalue whose left
        // eigenvector is orthogonal to the right ones, a 2 x 2 Jordan block, determined to
        // about sqrt(eps) only (faer's error is 9e-9 too).
        let mut a = random_matrix(12, 8);
        for k in 0..12 {
            a[(3, k)] = 0.0;
            a[(k, 7)] = 0.0;
            a[(k, 10)] = 0.0;
        }
        let g = against_faer(&a, 1e-3);
        assert!(g.values < 1e-7, "{g:?}");
        assert!(g.right_residual < 1e-13 && g.left_residual < 1e-13, "{g:?}");
        let empty = Mat::<f64>::zeros(0, 0);
        assert!(RealEigen::new(empty.as_ref()).unwrap().values().is_empty());
        let one = Mat::from_fn(1, 1, |_, _| -3.5);
        let eig = RealEigen::new(one.as_ref()).unwrap();
        assert_eq!(eig.values(), &[Complex64::new(-3.5, 0.0)]);
        assert_eq!(norm(&eig.right_vector(0).unwrap()), 1.0);
        // Scaling: eigenvalues of 1e200 A and 1e-200 A are those of A, scaled.
        let a = random_matrix(8, 9);
        let base = RealEigen::new(a.as_ref()).unwrap();
        for f in [1e200, 1e-200] {
            let scaled = Mat::from_fn(8, 8, |r, c| a[(r, c)] * f);
            let eig = RealEigen::new(scaled.as_ref()).unwrap();
            for (u, v) in eig.values().iter().zip(base.values()) {
                assert!((u / f - v).norm() < 1e-13 * frobenius(&a), "{u} {v}");
            }
            // (The residual in the test's own unscaled arithmetic: 1e200^2 overflows.)
            let x = eig.right_vector(0).unwrap();
            assert!(residual(&a, false, eig.values()[0] / f, &x) < 1e-13);
        }
    }

    /// Companion matrices of polynomials with known roots (lightly damped pairs like SSI
    /// poles, and real roots): the roots, and agreement with faer.
    #[test]
    fn companion_matrices() {
        let mut roots: Vec<Complex64> = Vec::new();
        for (r, th) in [(0.97, 0.4), (0.9, 1.3), (0.95, 2.2), (0.8, 2.9)] {
            roots.push(Complex64::from_polar(r, th));
            roots.push(Complex64::from_polar(r, -th));
        }
        roots.extend([Complex64::new(0.5, 0.0), Complex64::new(-0.3, 0.0)]);
        // Coefficients of prod (x - r), highest first.
        let mut coef = vec![Complex64::new(1.0, 0.0)];
        for r in &roots {
            let mut next = coef.clone();
            next.push(Complex64::new(0.0, 0.0));
            for (k, c) in coef.iter().enumerate() {
                next[k + 1] -= r * c;
            }
            coef = next;
        }
        let n = roots.len();
        let a = Mat::from_fn(n, n, |r, c| {
            if r == 0 {
                -coef[c + 1].re
            } else if c + 1 == r {
                1.0
            } else {
                0.0
            }
        });
        let eig = RealEigen::new(a.as_ref()).unwrap();
        let (worst, _) = match_sets(eig.values(), &roots);
        assert!(worst < 1e-12, "{worst}");
        assert_agrees(&a, "companion");
    }

    /// The cyclic permutation matrices, on which the standard shifts make no progress (both
    /// are 0 and the step is a permutation): the exceptional shifts must find the roots of
    /// unity.
    #[test]
    fn cyclic_permutations_need_exceptional_shifts() {
        for n in 3..=8 {
            let a = Mat::from_fn(n, n, |r, c| if (c + 1) % n == r { 1.0 } else { 0.0 });
            let eig = RealEigen::new(a.as_ref()).unwrap();
            let roots: Vec<Complex64> = (0..n)
                .map(|k| Complex64::from_polar(1.0, std::f64::consts::TAU * k as f64 / n as f64))
                .collect();
            let (worst, _) = match_sets(eig.values(), &roots);
            assert!(worst < 1e-13, "n = {n}: {worst}");
            for k in 0..n {
                let x = eig.right_vector(k).unwrap();
                assert!(residual(&a, false, eig.values()[k], &x) < 1e-13);
            }
        }
    }

    /// The state matrices of an actual SSI-cov run (ambient response of three modes, two
    /// outputs with noise; orders 2..40): eigenvalues and right eigenvectors against faer,
    /// and the left eigenvectors scaled to `c phi = 1` against the rows of faer's inverse
    /// eigenvector matrix, which is what the first-order uncertainty used before.
    #[test]
    fn ssi_state_matrices_agree_with_faer() {
        use crate::identify::ssi_cov::{Subspace, order_models};
        use crate::signal::block_hankel;
        let fs = 20.0;
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(31);
        let n = 6000;
        let modes = [
            (1.3, 0.01, [1.0, 0.4]),
            (2.9, 0.02, [-0.6, 1.0]),
            (4.4, 0.015, [0.8, 0.8]),
        ];
        let mut outputs = vec![vec![0.0; n]; 2];
        for (f0, z0, shape) in modes {
            let w = std::f64::consts::TAU * f0;
            let (r, th) = ((-z0 * w / fs).exp(), w * (1.0 - z0 * z0).sqrt() / fs);
            let (a1, a2) = (2.0 * r * th.cos(), -r * r);
            let (mut q1, mut q2) = (0.0, 0.0);
            for t in 0..n {
                let q = a1 * q1 + a2 * q2 + rng.standard_normal();
                (q2, q1) = (q1, q);
                for (out, s) in outputs.iter_mut().zip(shape) {
                    out[t] += s * q;
                }
            }
        }
        for out in &mut outputs {
            for v in out.iter_mut() {
                *v += 0.3 * rng.standard_normal();
            }
        }
        let est = block_hankel(&[&outputs[0], &outputs[1]], 25, 8).unwrap();
        let size = est.hankel.size();
        let hm = Mat::<f64>::from_fn(size, size, |r, c| est.hankel.get(r, c));
        let subspace = Subspace::from_gram(hm, 2, 40).unwrap();
        let (mut worst_values, mut worst_mac, mut worst_left) = (0.0_f64, 1.0_f64, 0.0_f64);
        for (order, model) in order_models(&subspace, 40) {
            let a = &model.a;
            let g = against_faer(a, 1e-6);
            assert!(
                g.right_residual < 1e-13 && g.left_residual < 1e-13,
                "{order}: {g:?}"
            );
            worst_values = worst_values.max(g.values);
            worst_mac = worst_mac.min(g.worst_mac);
            let ours = RealEigen::new(a.as_ref()).unwrap();
            let reference = a.eigen().unwrap();
            let theirs: Vec<Complex64> = reference.S().column_vector().iter().copied().collect();
            let inverse = reference.U().partial_piv_lu().inverse();
            let (_, pairing) = match_sets(ours.values(), &theirs);
            for (k, &j) in pairing.iter().enumerate() {
                let (phi, y) = ours.right_and_left_vectors(k).unwrap();
                let overlap: Complex64 = y.iter().zip(&phi).map(|(u, v)| u * v).sum();
                // faer's row j of U^-1 belongs to its column j; ours to our phi: rescale
                // to faer's column to compare.
                let faer_phi: Vec<Complex64> = (0..order).map(|r| reference.U()[(r, j)]).collect();
                let alpha: Complex64 = faer_phi
                    .iter()
                    .zip(&phi)
                    .map(|(u, v)| u * v.conj())
                    .sum::<Complex64>()
                    / phi.iter().map(|v| v.norm_sqr()).sum::<f64>();
                let c: Vec<Complex64> = y.iter().map(|v| v / (overlap * alpha)).collect();
                let row: Vec<Complex64> = (0..order).map(|col| inverse[(j, col)]).collect();
                let diff: Vec<Complex64> = c.iter().zip(&row).map(|(u, v)| u - v).collect();
                worst_left = worst_left.max(norm(&diff) / norm(&row));
            }
        }
        println!(
            "SSI state matrices: values {worst_values:e}, MAC {worst_mac}, left {worst_left:e}"
        );
        assert!(worst_values < 1e-12, "{worst_values}");
        assert!(worst_mac > 1.0 - 1e-10, "{worst_mac}");
        assert!(worst_left < 1e-10, "{worst_left}");
    }

    /// `(M Q) y` with the Hessenberg form's eigenvector `y` is `M x` with `A`'s (the route of
    /// SSI's mode shapes); a matrix of the wrong width is an error.
    #[test]
    fn projected_hessenberg_vectors_are_the_projected_eigenvectors() {
        let a = random_matrix(20, 4);
        let m = Mat::from_fn(3, 20, |r, c| ((r * 20 + c) as f64 * 0.37).sin());
        let eig = RealEigen::new(a.as_ref()).unwrap();
        let mq = eig.rows_times_q(m.as_ref()).unwrap();
        for k in 0..20 {
            let x = eig.right_vector(k).unwrap();
            let y = eig.hessenberg_right_vector(k).unwrap();
            for r in 0..3 {
                let direct: Complex64 = (0..20).map(|c| x[c] * m[(r, c)]).sum();
                let projected: Complex64 = (0..20).map(|c| y[c] * mq[(r, c)]).sum();
                assert!((direct - projected).norm() < 1e-14, "{direct} {projected}");
            }
        }
        let wrong = Mat::<f64>::zeros(3, 19);
        assert_eq!(
            eig.rows_times_q(wrong.as_ref()).unwrap_err(),
            StateEigenError::ColumnMismatch {
                columns: 19,
                size: 20
            }
        );
    }

    /// Bad input and a too small iteration limit are errors, never a panic or a hang.
    #[test]
    fn errors() {
        let mut a = random_matrix(5, 1);
        a[(2, 3)] = f64::NAN;
        assert_eq!(
            RealEigen::new(a.as_ref()).unwrap_err(),
            StateEigenError::NonFinite
        );
        a[(2, 3)] = f64::INFINITY;
        assert_eq!(
            RealEigen::new(a.as_ref()).unwrap_err(),
            StateEigenError::NonFinite
        );
        let rect = Mat::<f64>::zeros(3, 4);
        assert_eq!(
            RealEigen::new(rect.as_ref()).unwrap_err(),
            StateEigenError::NotSquare { rows: 3, cols: 4 }
        );
        let a = random_matrix(6, 2);
        let err = RealEigen::with_iteration_limit(a.as_ref(), Some(1)).unwrap_err();
        assert!(
            matches!(err, StateEigenError::NoConvergence { .. }),
            "{err}"
        );
        let eig = RealEigen::new(a.as_ref()).unwrap();
        assert_eq!(
            eig.right_vector(6).unwrap_err(),
            StateEigenError::IndexOutOfRange { index: 6, size: 6 }
        );
    }
}
