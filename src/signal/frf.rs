//! Frequency response function estimators from a measured force and responses.
//!
//! With `G` the Welch spectral matrix (`G_ij = E[X_i conj(X_j)]`), force `f` and response `x`:
//!
//! - `H1 = G_xf / G_ff`: unbiased by noise on the response (the usual choice near
//!   anti-resonances and for impact tests with a clean force);
//! - `H2 = G_xx / G_fx`: unbiased by noise on the force (better at resonances);
//! - ordinary coherence `gamma^2 = |G_xf|^2 / (G_ff G_xx)` in `[0, 1]`, and
//!   `H1 = gamma^2 H2`.
//!
//! (Bendat & Piersol, *Random Data*, 4th ed., sec. 9.2; Ewins, *Modal Testing*, sec. 3.9.)

use realfft::num_complex::Complex64;

use crate::error::{Error, Result};

use super::welch::SpectralMatrix;

/// FRF estimates of several responses to one force, on the spectral matrix's lines.
#[derive(Debug, Clone, PartialEq)]
pub struct FrfEstimate {
    /// Frequencies in Hz.
    pub frequencies_hz: Vec<f64>,
    /// Per response, `H1` on every line (response unit per force unit).
    pub h1: Vec<Vec<Complex64>>,
    /// Per response, `H2` on every line.
    pub h2: Vec<Vec<Complex64>>,
    /// Per response, ordinary coherence on every line.
    pub coherence: Vec<Vec<f64>>,
}

/// Computes H1, H2 and coherence of channels `responses` to channel `force` of `g`.
pub fn frf_estimates(g: &SpectralMatrix, force: usize, responses: &[usize]) -> Result<FrfEstimate> {
    if force >= g.channels || responses.iter().any(|&r| r >= g.channels || r == force) {
        return Err(Error::parameter(
            "force",
            "force and response channels must be distinct channels of the spectral matrix",
        ));
    }
    let lines = g.lines();
    let mut out = FrfEstimate {
        frequencies_hz: g.frequencies_hz.clone(),
        h1: Vec::with_capacity(responses.len()),
        h2: Vec::with_capacity(responses.len()),
        coherence: Vec::with_capacity(responses.len()),
    };
    let tiny = f64::MIN_POSITIVE;
    for &r in responses {
        let mut h1 = Vec::with_capacity(lines);
        let mut h2 = Vec::with_capacity(lines);
        let mut coh = Vec::with_capacity(lines);
        for k in 0..lines {
            let gff = g.get(k, force, force).re;
            let gxx = g.get(k, r, r).re;
            let gxf = g.get(k, r, force);
            h1.push(gxf / gff.max(tiny));
            let gfx = gxf.conj();
            h2.push(if gfx.norm() > tiny {
                Complex64::new(gxx, 0.0) / gfx
            } else {
                Complex64::new(0.0, 0.0)
            });
            coh.push((gxf.norm_sqr() / (gff * gxx).max(tiny)).clamp(0.0, 1.0));
        }
        out.h1.push(h1);
        out.h2.push(h2);
        out.coherence.push(coh);
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::signal::butterworth::{Biquad, SosFilter};
    use crate::signal::welch::{WelchOptions, welch_csd};
    use std::f64::consts::PI;

    /// Receptance of a mass-spring-damper, 1 / (k - m w^2 + i c w).
    fn sdof(m: f64, c: f64, k: f64, w: f64) -> Complex64 {
        1.0 / Complex64::new(k - m * w * w, c * w)
    }

    #[test]
    fn h1_h2_recover_a_known_sdof_frf() {
        let (fs, m, fnat, zeta) = (256.0, 2.0, 10.0, 0.05);
        let wn = 2.0 * PI * fnat;
        let (k, c) = (m * wn * wn, 2.0 * zeta * m * wn);
        // Bilinear discretisation: the digital FRF is exactly sdof(i W) with
        // W = 2 fs tan(pi f / fs).
        let (mm, cc) = (4.0 * m * fs * fs, 2.0 * c * fs);
        let a0 = mm + cc + k;
        let sys = SosFilter {
            sections: vec![Biquad {
                b: [1.0 / a0, 2.0 / a0, 1.0 / a0],
                a: [(2.0 * k - 2.0 * mm) / a0, (mm - cc + k) / a0],
            }],
            sample_rate_hz: fs,
        };
        let force = crate::signal::welch::tests::gaussian_noise(256 * 600, 10.0, 11);
        let mut x = force.clone();
        sys.filter_in_place(&mut x, false);
        let g = welch_csd(&[&force, &x], fs, &WelchOptions::new(4096)).unwrap();
        let frf = frf_estimates(&g, 0, &[1]).unwrap();
        let mut worst: f64 = 0.0;
        for (kk, &f) in frf.frequencies_hz.iter().enumerate() {
            if !(2.0..=60.0).contains(&f) {
                continue;
            }
            let want_digital = sdof(m, c, k, 2.0 * fs * (PI * f / fs).tan());
            for h in [frf.h1[0][kk], frf.h2[0][kk]] {
                worst = worst.max((h - want_digital).norm() / want_digital.norm());
            }
            // Near resonance the response carries over from the previous segment (decay
            // time 0.3 s against 16 s segments), which costs a little coherence.
            assert!(frf.coherence[0][kk] > 0.95, "{f}: {}", frf.coherence[0][kk]);
            // Well below resonance and Nyquist the digital and continuous systems agree (near
            // resonance the bilinear map's frequency warping moves the peak by 1 %).
            if f < 5.0 {
                let want = sdof(m, c, k, 2.0 * PI * f);
                assert!((frf.h1[0][kk] - want).norm() / want.norm() < 0.03, "{f}");
            }
        }
        assert!(worst < 0.02, "worst relative FRF error {worst}");
    }

    #[test]
    fn response_noise_lowers_coherence_and_h1_stays_unbiased() {
        let fs = 100.0;
        let force = crate::signal::welch::tests::gaussian_noise(100 * 400, 1.0, 5);
        let noise = crate::signal::welch::tests::gaussian_noise(100 * 400, 1.0, 6);
        let x: Vec<f64> = force.iter().zip(&noise).map(|(f, n)| 3.0 * f + n).collect();
        let g = welch_csd(&[&force, &x], fs, &WelchOptions::new(256)).unwrap();
        let frf = frf_estimates(&g, 0, &[1]).unwrap();
        let k = 40;
        assert!((frf.h1[0][k].re - 3.0).abs() < 0.1, "{}", frf.h1[0][k]);
        // H2 = H1 / coherence: biased up by the response noise (|H2| ~ 3 + 1/3).
        assert!(frf.h2[0][k].norm() > 3.2, "{}", frf.h2[0][k]);
        let c = frf.coherence[0][k];
        assert!((c - 0.9).abs() < 0.06, "{c}");
        assert!(frf_estimates(&g, 0, &[0]).is_err());
    }
}
