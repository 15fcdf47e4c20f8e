//! Modal assurance criterion and modal phase collinearity, the two shape-quality numbers.
//!
//! - MAC (Allemang & Brown 1982): `|a^H b|^2 / ((a^H a)(b^H b))`, 1 for parallel vectors,
//!   0 for orthogonal ones.
//! - MPC (Pappa, Elliott & Schenk 1993, J. Guidance Control Dyn. 16(5)): how close a complex
//!   shape is to a real (mono-phase) one, 1 for a normal mode, 0 for a travelling wave. It
//!   equals `((l1 - l2) / (l1 + l2))^2` with `l1, l2` the eigenvalues of the covariance of the
//!   real and imaginary parts, which simplifies to `|sum phi_i^2|^2 / (sum |phi_i|^2)^2`.

use realfft::num_complex::Complex64;

/// MAC of two complex vectors (0 if either is zero).
pub fn mac(a: &[Complex64], b: &[Complex64]) -> f64 {
    let ab: Complex64 = a.iter().zip(b).map(|(x, y)| x.conj() * y).sum();
    let aa: f64 = a.iter().map(|x| x.norm_sqr()).sum();
    let bb: f64 = b.iter().map(|x| x.norm_sqr()).sum();
    if aa == 0.0 || bb == 0.0 {
        0.0
    } else {
        (ab.norm_sqr() / (aa * bb)).clamp(0.0, 1.0)
    }
}

/// MPC of a complex shape (1 for a real shape; 0 for a zero vector).
pub fn mpc(phi: &[Complex64]) -> f64 {
    let sum_sq: Complex64 = phi.iter().map(|z| z * z).sum();
    let norm2: f64 = phi.iter().map(|z| z.norm_sqr()).sum();
    if norm2 == 0.0 {
        0.0
    } else {
        (sum_sq.norm_sqr() / (norm2 * norm2)).clamp(0.0, 1.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn c(re: f64, im: f64) -> Complex64 {
        Complex64::new(re, im)
    }

    #[test]
    fn mac_of_parallel_and_orthogonal_vectors() {
        let a = [c(1.0, 0.0), c(-2.0, 0.0)];
        let b = [c(0.0, 3.0), c(0.0, -6.0)]; // i 3 a: parallel
        assert!((mac(&a, &b) - 1.0).abs() < 1e-15);
        assert!(mac(&a, &[c(2.0, 0.0), c(1.0, 0.0)]).abs() < 1e-15);
        assert_eq!(mac(&a, &[c(0.0, 0.0); 2]), 0.0);
    }

    #[test]
    fn mpc_of_real_rotated_and_travelling_shapes() {
        let real = [c(1.0, 0.0), c(-0.5, 0.0), c(0.2, 0.0)];
        assert!((mpc(&real) - 1.0).abs() < 1e-15);
        let rotated: Vec<_> = real
            .iter()
            .map(|z| z * Complex64::from_polar(1.0, 0.7))
            .collect();
        assert!((mpc(&rotated) - 1.0).abs() < 1e-12);
        // Four sensors 90 deg apart seeing a travelling n = 1 wave: phases 0, 90, 180, 270.
        let wave: Vec<_> = (0..4)
            .map(|k| Complex64::from_polar(1.0, k as f64 * std::f64::consts::FRAC_PI_2))
            .collect();
        assert!(mpc(&wave) < 1e-15);
        // Against the eigenvalue form of Pappa et al. for a general complex vector.
        let z = [c(1.0, 0.2), c(-0.4, 0.5), c(0.3, -0.1)];
        let (sxx, syy, sxy) = z.iter().fold((0.0, 0.0, 0.0), |(a, b, d), v| {
            (a + v.re * v.re, b + v.im * v.im, d + v.re * v.im)
        });
        let tr = sxx + syy;
        let det = sxx * syy - sxy * sxy;
        let disc = (tr * tr / 4.0 - det).sqrt();
        let (l1, l2) = (tr / 2.0 + disc, tr / 2.0 - disc);
        let want = ((l1 - l2) / (l1 + l2)).powi(2);
        assert!((mpc(&z) - want).abs() < 1e-12);
    }
}
