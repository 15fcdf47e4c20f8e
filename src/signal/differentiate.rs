//! Differentiation of a sampled signal in the frequency domain, to turn velocity channels
//! into acceleration (and so never mix the two in one mode shape).
//!
//! The record (mean removed) is extended by its mirror image, `x_0 .. x_(N-1), x_(N-1) ..
//! x_0`, so that its periodic continuation has no jump; the FFT of the extension is
//! multiplied by `i omega` (the Nyquist line set to zero, where the derivative of a real
//! signal is not defined) and transformed back. Exact for band-limited content away from the
//! ends; the mirror's kink in the derivative rings over a few samples at each end.

use realfft::RealFftPlanner;
use realfft::num_complex::Complex64;

/// `dx/dt` of `x` sampled at `sample_rate_hz`.
pub fn differentiate(x: &[f64], sample_rate_hz: f64) -> Vec<f64> {
    let n = x.len();
    if n < 2 {
        return vec![0.0; n];
    }
    let mean = x.iter().sum::<f64>() / n as f64;
    let m = 2 * n;
    let mut planner = RealFftPlanner::<f64>::new();
    let forward = planner.plan_fft_forward(m);
    let inverse = planner.plan_fft_inverse(m);
    let mut input: Vec<f64> = x.iter().chain(x.iter().rev()).map(|v| v - mean).collect();
    let mut spectrum = forward.make_output_vec();
    // Lengths come from the planner itself, so this cannot fail.
    let _ = forward.process(&mut input, &mut spectrum);
    let lines = spectrum.len();
    let dw = std::f64::consts::TAU * sample_rate_hz / m as f64;
    for (k, z) in spectrum.iter_mut().enumerate() {
        *z *= Complex64::new(0.0, k as f64 * dw);
    }
    spectrum[0] = Complex64::new(0.0, 0.0);
    spectrum[lines - 1] = Complex64::new(0.0, 0.0);
    let mut out = inverse.make_output_vec();
    let _ = inverse.process(&mut spectrum, &mut out);
    out.truncate(n);
    let scale = 1.0 / m as f64;
    out.iter_mut().for_each(|v| *v *= scale);
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn derivative_of_a_sinusoid_is_omega_cosine_away_from_the_ends() {
        let fs = 256.0;
        let (f, n) = (3.7, 4096);
        let w = std::f64::consts::TAU * f;
        let v: Vec<f64> = (0..n)
            .map(|k| 0.02 * (w * k as f64 / fs).sin() + 5.0)
            .collect();
        let a = differentiate(&v, fs);
        for (k, got) in a.iter().enumerate().take(n - n / 20).skip(n / 20) {
            let want = 0.02 * w * (w * k as f64 / fs).cos();
            assert!((got - want).abs() < 2e-3 * 0.02 * w, "{k}: {got} vs {want}");
        }
        assert_eq!(differentiate(&[1.0], fs), vec![0.0]);
    }
}
