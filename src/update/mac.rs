//! The modal assurance criterion (MAC) between a measured shape and model shapes at the
//! sensor DOFs, for one model mode or for the subspace of a near-degenerate cluster.
//!
//! `MAC(t, a) = (t^T a)^2 / ((t^T t)(a^T a))` for real shapes (Allemang & Brown, Proc. 1st
//! IMAC, 1982; Allemang, Sound & Vibration 37, 2003). It is the squared cosine of the angle
//! between the vectors, so it is blind to scale and sign.
//!
//! A cyclically symmetric structure has exactly repeated eigenvalue pairs (the `cos n theta`
//! and `sin n theta` modes); the solver returns an arbitrary orthogonal basis of each pair's
//! two-dimensional eigenspace, and a small asymmetry in the real structure picks another.
//! Comparing a measured shape with one basis vector is then meaningless. The subspace MAC
//! compares it with the whole eigenspace instead:
//!
//! ```text
//! MAC_S(t, A) = ||P_A t||^2 / ||t||^2,     P_A = A (A^T A)^-1 A^T,
//! ```
//!
//! the squared cosine of the angle between `t` and its best approximation `A y` in the span of
//! the cluster's sensor vectors (D'Ambrogio & Fregolent, "Higher-order MAC for the
//! correlation of close and multiple modes", MSSP 17, 2003, use the same idea). It reduces to
//! the ordinary MAC for one column and is invariant to any rotation within the cluster.
//!
//! Derivative: with `y` the least-squares coefficients and `r = t - A y`,
//! `d(t^T P_A t) = 2 r^T dA y` (the terms through `(A^T A)^-1` cancel), so
//! `dMAC_S = 2 r^T dA y / t^T t`.
//!
//! With few sensors some basis vectors can vanish at the sensors (four sensors 90 degrees
//! apart do not see a `sin 2 theta` mode at all) or be parallel there; such columns are dropped
//! (relative tolerance [`RANK_TOLERANCE`]) instead of making `A^T A` singular.

/// Columns whose component orthogonal to the previous ones is below this fraction of their own
/// norm (or of the largest column norm) are dropped from a subspace fit.
pub const RANK_TOLERANCE: f64 = 1e-3;

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// Ordinary MAC of two real vectors (0 if either is zero).
pub fn mac(a: &[f64], b: &[f64]) -> f64 {
    let ab = dot(a, b);
    let aa = dot(a, a);
    let bb = dot(b, b);
    if aa <= 0.0 || bb <= 0.0 {
        0.0
    } else {
        (ab * ab / (aa * bb)).min(1.0)
    }
}

/// The least-squares fit of a target by the span of some basis columns.
#[derive(Debug, Clone, PartialEq)]
pub struct SubspaceFit {
    /// Subspace MAC, 0..1.
    pub mac: f64,
    /// Indices (into the given basis) of the columns used.
    pub used: Vec<usize>,
    /// Coefficients `y` of the used columns.
    pub coefficients: Vec<f64>,
    /// Residual `r = t - A y`.
    pub residual: Vec<f64>,
    /// `t^T t`.
    pub target_norm2: f64,
}

/// Fits `target` by the span of `basis` (all vectors of the same length) and returns the
/// subspace MAC with what its derivative needs.
pub fn subspace_fit(target: &[f64], basis: &[&[f64]]) -> SubspaceFit {
    let tt = dot(target, target);
    let max_norm = basis
        .iter()
        .map(|b| dot(b, b).sqrt())
        .fold(0.0_f64, f64::max);
    // Modified Gram-Schmidt with column dropping: A_used = Q R.
    let mut q: Vec<Vec<f64>> = Vec::new();
    let mut r: Vec<Vec<f64>> = Vec::new(); // r[k] = column k of R (length k + 1)
    let mut used = Vec::new();
    for (j, b) in basis.iter().enumerate() {
        let norm = dot(b, b).sqrt();
        if norm <= RANK_TOLERANCE * max_norm || norm == 0.0 {
            continue;
        }
        let mut v = b.to_vec();
        let mut col = Vec::with_capacity(q.len() + 1);
        for qi in &q {
            let c = dot(qi, &v);
            for (vk, qk) in v.iter_mut().zip(qi) {
                *vk -= c * qk;
            }
            col.push(c);
        }
        let rest = dot(&v, &v).sqrt();
        if rest <= RANK_TOLERANCE * norm {
            continue;
        }
        v.iter_mut().for_each(|x| *x /= rest);
        col.push(rest);
        q.push(v);
        r.push(col);
        used.push(j);
    }
    if tt <= 0.0 || q.is_empty() {
        return SubspaceFit {
            mac: 0.0,
            used: Vec::new(),
            coefficients: Vec::new(),
            residual: target.to_vec(),
            target_norm2: tt,
        };
    }
    // z = Q^T t, y = R^-1 z (back substitution; R is upper triangular, r[k][i] = R_ik).
    let z: Vec<f64> = q.iter().map(|qi| dot(qi, target)).collect();
    let k = z.len();
    let mut y = vec![0.0; k];
    for i in (0..k).rev() {
        let mut s = z[i];
        for (jj, yj) in y.iter().enumerate().skip(i + 1) {
            s -= r[jj][i] * yj;
        }
        y[i] = s / r[i][i];
    }
    let mut residual = target.to_vec();
    for (yi, &j) in y.iter().zip(&used) {
        for (ri, bi) in residual.iter_mut().zip(basis[j]) {
            *ri -= yi * bi;
        }
    }
    let projected: f64 = z.iter().map(|x| x * x).sum();
    SubspaceFit {
        mac: (projected / tt).clamp(0.0, 1.0),
        used,
        coefficients: y,
        residual,
        target_norm2: tt,
    }
}

impl SubspaceFit {
    /// Derivative of the subspace MAC when the basis columns change by `dbasis` (same
    /// indexing as the basis given to [`subspace_fit`]): `2 r^T dA y / t^T t`.
    pub fn derivative(&self, dbasis: &[&[f64]]) -> f64 {
        if self.target_norm2 <= 0.0 {
            return 0.0;
        }
        let mut s = 0.0;
        for (y, &j) in self.coefficients.iter().zip(&self.used) {
            s += y * dot(&self.residual, dbasis[j]);
        }
        2.0 * s / self.target_norm2
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mac_is_scale_and_sign_blind() {
        let a = [1.0, 0.5, -1.0, -0.5];
        let b: Vec<f64> = a.iter().map(|x| -3.0 * x).collect();
        assert!((mac(&a, &b) - 1.0).abs() < 1e-15);
        assert_eq!(mac(&a, &[0.0; 4]), 0.0);
        let c = [0.5, -1.0, -0.5, 1.0]; // orthogonal to a
        assert!(mac(&a, &c).abs() < 1e-15);
    }

    #[test]
    fn subspace_mac_is_rotation_invariant_and_reduces_to_mac() {
        // Sensor values of cos(2 theta) and sin(2 theta) at 5 sensors.
        let angles = [0.1_f64, 1.3, 2.0, 3.9, 5.1];
        let c: Vec<f64> = angles.iter().map(|t| (2.0 * t).cos()).collect();
        let s: Vec<f64> = angles.iter().map(|t| (2.0 * t).sin()).collect();
        let target: Vec<f64> = angles.iter().map(|t| (2.0 * t - 0.7).cos()).collect();
        let fit = subspace_fit(&target, &[&c, &s]);
        assert!((fit.mac - 1.0).abs() < 1e-12, "{}", fit.mac);
        // Rotated basis: same MAC.
        let (ca, sa) = (0.3_f64.cos(), 0.3_f64.sin());
        let r1: Vec<f64> = c.iter().zip(&s).map(|(x, y)| ca * x + sa * y).collect();
        let r2: Vec<f64> = c.iter().zip(&s).map(|(x, y)| -sa * x + ca * y).collect();
        assert!((subspace_fit(&target, &[&r1, &r2]).mac - 1.0).abs() < 1e-12);
        // One column: the ordinary MAC.
        let one = subspace_fit(&target, &[&c]);
        assert!((one.mac - mac(&target, &c)).abs() < 1e-14);
        // A column that vanishes at the sensors is dropped, not a singular fit.
        let zero = vec![0.0; 5];
        let f = subspace_fit(&target, &[&c, &zero]);
        assert_eq!(f.used, vec![0]);
        assert!((f.mac - mac(&target, &c)).abs() < 1e-14);
        // Parallel columns: one is dropped.
        let twice: Vec<f64> = c.iter().map(|x| 2.0 * x).collect();
        assert_eq!(subspace_fit(&target, &[&c, &twice]).used, vec![0]);
    }

    #[test]
    fn subspace_mac_derivative_matches_finite_difference() {
        let target = [1.0, -0.4, 0.3, 0.8, -0.2];
        let a1 = [0.9, -0.1, 0.5, 0.2, 0.1];
        let a2 = [0.1, 0.7, -0.3, 0.4, 0.6];
        let d1 = [0.3, -0.2, 0.1, 0.5, -0.4];
        let d2 = [-0.1, 0.2, 0.6, -0.3, 0.2];
        let fit = subspace_fit(&target, &[&a1, &a2]);
        let analytic = fit.derivative(&[&d1, &d2]);
        let h = 1e-6;
        let shift = |a: &[f64], d: &[f64], s: f64| -> Vec<f64> {
            a.iter().zip(d).map(|(x, y)| x + s * y).collect()
        };
        let plus = subspace_fit(&target, &[&shift(&a1, &d1, h), &shift(&a2, &d2, h)]).mac;
        let minus = subspace_fit(&target, &[&shift(&a1, &d1, -h), &shift(&a2, &d2, -h)]).mac;
        let fd = (plus - minus) / (2.0 * h);
        assert!((fd - analytic).abs() < 1e-8, "{fd} vs {analytic}");
        assert!(fit.mac > 0.0 && fit.mac < 1.0);
    }
}
