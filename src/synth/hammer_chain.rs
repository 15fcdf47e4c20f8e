//! SYNTHETIC hammer test of a two-degree-of-freedom chain with a closed-form answer, the
//! reference the FRF estimators are verified against.
//!
//! The chain: masses of 1 kg, springs `k1 = k2 = 4e4 N/m` (ground - mass 1 - mass 2), so
//! `K = k [[2, -1], [-1, 1]]`, `M = I`, eigenvalues `k (3 -+ sqrt 5) / 2` (natural frequencies
//! 19.67 and 51.50 Hz) and shapes `(1, 2 - lambda / k)`; proportional damping, the same ratio
//! for both modes. The hammer hits mass 1 and the response is the displacement of mass 1, so
//! the receptance is `x1 / f1 = sum_r phi_1r^2 / (omega_r^2 - omega^2 + 2 i zeta omega_r omega)`
//! with mass-normalised shapes.
//!
//! The sampled response is exact for a force held constant over each sample (zero-order
//! hold): each mode's state `(q, q')` moves by its state-transition matrix over one sample and
//! by the response to a unit step held over that sample, with no discretisation error.

use std::f64::consts::PI;

use realfft::num_complex::Complex64;

/// Spring stiffness of the chain, N/m.
const STIFFNESS_N_PER_M: f64 = 4.0e4;

/// The chain's two modes: (natural frequency Hz, residue `phi_1^2` of `x1 / f1`, 1/kg).
pub fn chain_modes() -> [(f64, f64); 2] {
    let k = STIFFNESS_N_PER_M;
    let s5 = 5.0_f64.sqrt();
    [k * (3.0 - s5) / 2.0, k * (3.0 + s5) / 2.0].map(|lambda: f64| {
        let phi = [1.0, 2.0 - lambda / k];
        (
            lambda.sqrt() / (2.0 * PI),
            phi[0] * phi[0] / (phi[0] * phi[0] + phi[1] * phi[1]),
        )
    })
}

/// The closed-form receptance `x1 / f1` at `f` Hz, m/N, for damping ratio `zeta`.
pub fn chain_receptance(f: f64, zeta: f64) -> Complex64 {
    let w = 2.0 * PI * f;
    chain_modes()
        .iter()
        .map(|&(fnat, residue)| {
            let wn = 2.0 * PI * fnat;
            residue / Complex64::new(wn * wn - w * w, 2.0 * zeta * wn * w)
        })
        .sum()
}

/// Half-sine pulses of `duration_s` with peaks `peaks_n` (N) starting at `starts_s`, sampled
/// at `fs` Hz over `n` samples.
pub fn half_sine_pulses(
    n: usize,
    fs: f64,
    starts_s: &[f64],
    peaks_n: &[f64],
    duration_s: f64,
) -> Vec<f64> {
    let mut force = vec![0.0; n];
    for (&t0, &peak) in starts_s.iter().zip(peaks_n) {
        for (k, f) in force.iter_mut().enumerate() {
            let t = k as f64 / fs - t0;
            if (0.0..duration_s).contains(&t) {
                *f = peak * (PI * t / duration_s).sin();
            }
        }
    }
    force
}

/// Displacement of mass 1 (m) under `force` on mass 1 (N, held over each sample at `fs` Hz),
/// from rest, damping ratio `zeta` (0 < zeta < 1) in both modes.
pub fn chain_response(force: &[f64], fs: f64, zeta: f64) -> Vec<f64> {
    let dt = 1.0 / fs;
    let mut x = vec![0.0; force.len()];
    for (fnat, residue) in chain_modes() {
        let wn = 2.0 * PI * fnat;
        let wd = wn * (1.0 - zeta * zeta).sqrt();
        let s = zeta * wn;
        let (e, c, sn) = ((-s * dt).exp(), (wd * dt).cos(), (wd * dt).sin());
        // State transition of (q, q') over dt, and the state a unit force held over dt adds.
        let phi = [
            [e * (c + s / wd * sn), e * sn / wd],
            [-e * wn * wn / wd * sn, e * (c - s / wd * sn)],
        ];
        let gamma = [(1.0 - phi[0][0]) / (wn * wn), phi[0][1]];
        let (mut q, mut v) = (0.0, 0.0);
        for (xk, &fk) in x.iter_mut().zip(force) {
            *xk += q;
            let u = residue * fk;
            (q, v) = (
                phi[0][0] * q + phi[0][1] * v + gamma[0] * u,
                phi[1][0] * q + phi[1][1] * v + gamma[1] * u,
            );
        }
    }
    x
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn modes_solve_the_chain_eigenproblem() {
        // det(K - lambda I) = 0 and the static flexibility x1 / f1 = 1 / k1 (the sum of residues
        // over omega^2).
        let k = STIFFNESS_N_PER_M;
        let mut flexibility = 0.0;
        for (f, r) in chain_modes() {
            let l = (2.0 * PI * f).powi(2);
            assert!(((2.0 * k - l) * (k - l) - k * k).abs() < 1e-6 * k * k);
            flexibility += r / l;
        }
        assert!((flexibility * k - 1.0).abs() < 1e-12, "{flexibility}");
        assert!((chain_receptance(0.0, 0.02).re * k - 1.0).abs() < 1e-12);
    }

    #[test]
    fn held_step_gives_the_closed_form_step_response() {
        // A constant force F from t = 0: q_r(t) = r F / w^2 [1 - exp(-s t)(cos wd t + s / wd sin wd t)].
        let (fs, zeta, f) = (1024.0, 0.03, 10.0);
        let n = 2048;
        let x = chain_response(&vec![f; n], fs, zeta);
        for (kk, &xk) in x.iter().enumerate().step_by(37) {
            let t = kk as f64 / fs;
            let want: f64 = chain_modes()
                .iter()
                .map(|&(fnat, r)| {
                    let wn = 2.0 * PI * fnat;
                    let (s, wd) = (zeta * wn, wn * (1.0 - zeta * zeta).sqrt());
                    r * f / (wn * wn)
                        * (1.0 - (-s * t).exp() * ((wd * t).cos() + s / wd * (wd * t).sin()))
                })
                .sum();
            assert!(
                (xk - want).abs() < 1e-12 * f / STIFFNESS_N_PER_M,
                "t {t}: {xk} vs {want}"
            );
        }
    }

    #[test]
    fn pulses_are_half_sines_at_their_starts() {
        let force = half_sine_pulses(100, 1000.0, &[0.01, 0.05], &[100.0, 50.0], 0.004);
        assert!((force[12] - 100.0).abs() < 1e-9);
        assert!((force[52] - 50.0).abs() < 1e-9);
        for (k, v) in force.iter().enumerate() {
            if !(10..15).contains(&k) && !(50..55).contains(&k) {
                assert_eq!(*v, 0.0, "sample {k}");
            }
        }
    }
}
