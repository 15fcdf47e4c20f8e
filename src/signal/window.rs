//! Data windows for spectral estimation.
//!
//! Windows are generated in the *periodic* (DFT-even) form used for spectral analysis
//! (Harris 1978, "On the use of windows for harmonic analysis with the discrete Fourier
//! transform", Proc. IEEE 66(1)): the length-`n` window is the first `n` points of the
//! symmetric window of length `n + 1`. This is what SciPy's `get_window(..., fftbins=True)`
//! returns, so Welch estimates here can be compared with `scipy.signal.welch`.

use std::f64::consts::PI;
use std::str::FromStr;

use serde::Serialize;

/// A data window.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Window {
    /// Hann (raised cosine): the usual choice for random-vibration spectra.
    Hann,
    /// Hamming: lower first side lobe, slower side-lobe decay than Hann.
    Hamming,
    /// Rectangular (no window): exact Parseval, worst leakage.
    Rectangular,
    /// Flat-top (SciPy / HP coefficients): amplitude-accurate peaks, very wide main lobe.
    FlatTop,
}

impl Window {
    /// The `n` periodic window coefficients.
    pub fn coefficients(self, n: usize) -> Vec<f64> {
        let cosine_sum = |a: &[f64]| -> Vec<f64> {
            (0..n)
                .map(|k| {
                    let x = 2.0 * PI * k as f64 / n as f64;
                    a.iter()
                        .enumerate()
                        .map(|(m, &am)| {
                            let sign = if m % 2 == 0 { 1.0 } else { -1.0 };
                            sign * am * (m as f64 * x).cos()
                        })
                        .sum()
                })
                .collect()
        };
        match self {
            Self::Rectangular => vec![1.0; n],
            Self::Hann => cosine_sum(&[0.5, 0.5]),
            Self::Hamming => cosine_sum(&[0.54, 0.46]),
            Self::FlatTop => cosine_sum(&[
                0.215_578_95,
                0.416_631_58,
                0.277_263_158,
                0.083_578_947,
                0.006_947_368,
            ]),
        }
    }

    /// The window's normalised autocorrelation ("lag window") of length `n`:
    /// `lw[tau] = sum_t w[t] w[t + tau] / sum_t w[t]^2` for `tau = 0 .. n - 1`. A Welch
    /// spectrum's inverse FFT is the correlation function times this. Computed as
    /// `|FFT(w zero-padded to 2 n)|^2` taken back, `O(n log n)` instead of the `O(n^2)` sums.
    pub fn lag_window(self, n: usize) -> Vec<f64> {
        if n == 0 {
            return Vec::new();
        }
        let w = self.coefficients(n);
        let w0: f64 = w.iter().map(|v| v * v).sum();
        let forward = super::fft_plans::real_forward(2 * n);
        let inverse = super::fft_plans::real_inverse(2 * n);
        let mut padded = w;
        padded.resize(2 * n, 0.0);
        let mut spectrum = forward.make_output_vec();
        let mut lags = inverse.make_output_vec();
        // Lengths match the plans by construction, so neither call can fail.
        if forward.process(&mut padded, &mut spectrum).is_err() || w0 <= 0.0 {
            return vec![0.0; n];
        }
        for z in spectrum.iter_mut() {
            *z = realfft::num_complex::Complex64::new(z.norm_sqr(), 0.0);
        }
        if inverse.process(&mut spectrum, &mut lags).is_err() {
            return vec![0.0; n];
        }
        // realfft's inverse is unnormalised: divide by the length 2 n.
        lags.truncate(n);
        lags.iter().map(|v| v / (2 * n) as f64 / w0).collect()
    }

    /// The name used on the command line and in reports.
    pub fn name(self) -> &'static str {
        match self {
            Self::Hann => "hann",
            Self::Hamming => "hamming",
            Self::Rectangular => "rectangular",
            Self::FlatTop => "flattop",
        }
    }
}

impl FromStr for Window {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s.to_ascii_lowercase().as_str() {
            "hann" | "hanning" => Ok(Self::Hann),
            "hamming" => Ok(Self::Hamming),
            "rectangular" | "rect" | "boxcar" | "none" => Ok(Self::Rectangular),
            "flattop" | "flat-top" | "flat_top" => Ok(Self::FlatTop),
            other => Err(format!(
                "unknown window `{other}`; expected hann, hamming, rectangular or flattop"
            )),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hann_is_periodic_and_sums_to_half_length() {
        let w = Window::Hann.coefficients(8);
        assert!(w[0].abs() < 1e-15);
        assert!((w[4] - 1.0).abs() < 1e-15);
        // Periodic Hann: sum = n/2 exactly, sum of squares = 3n/8.
        assert!((w.iter().sum::<f64>() - 4.0).abs() < 1e-12);
        assert!((w.iter().map(|v| v * v).sum::<f64>() - 3.0).abs() < 1e-12);
    }

    #[test]
    fn flat_top_peak_is_one_and_hamming_edges() {
        let w = Window::FlatTop.coefficients(64);
        assert!((w[32] - 1.0).abs() < 1e-6, "{}", w[32]);
        let h = Window::Hamming.coefficients(10);
        assert!((h[0] - 0.08).abs() < 1e-12);
        assert_eq!(Window::Rectangular.coefficients(3), vec![1.0; 3]);
    }

    /// The FFT lag window against the direct sums, for every window.
    #[test]
    fn lag_window_equals_the_direct_autocorrelation() {
        for window in [
            Window::Hann,
            Window::Hamming,
            Window::Rectangular,
            Window::FlatTop,
        ] {
            let n = 100;
            let w = window.coefficients(n);
            let w0: f64 = w.iter().map(|v| v * v).sum();
            let lw = window.lag_window(n);
            assert_eq!(lw.len(), n);
            for (tau, got) in lw.iter().enumerate() {
                let want = (0..n - tau).map(|t| w[t] * w[t + tau]).sum::<f64>() / w0;
                assert!((got - want).abs() < 1e-12, "{window:?} {tau}: {got} {want}");
            }
            assert!((lw[0] - 1.0).abs() < 1e-12);
        }
        // Rectangular: the triangle 1 - tau / n.
        let r = Window::Rectangular.lag_window(8);
        assert!((r[2] - 0.75).abs() < 1e-12, "{r:?}");
        assert!(Window::Hann.lag_window(0).is_empty());
    }

    #[test]
    fn parses_names_and_rejects_others() {
        assert_eq!("Hann".parse::<Window>().unwrap(), Window::Hann);
        assert_eq!("flattop".parse::<Window>().unwrap(), Window::FlatTop);
        let e = "kaiser".parse::<Window>().unwrap_err();
        assert!(e.contains("kaiser") && e.contains("hann"), "{e}");
    }
}
