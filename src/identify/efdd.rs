//! Damping (and a refined frequency) by enhanced FDD, with a half-power fallback.
//!
//! Enhanced FDD (Brincker, Ventura & Andersen 2001, "Damping estimation by frequency domain
//! decomposition", Proc. IMAC XIX): around a picked peak, the lines whose first singular
//! vector still matches the peak's (MAC above a threshold) form the single-degree-of-freedom
//! "bell" of that mode. The bell, zero elsewhere, is taken back to the time domain by an
//! inverse FFT, which gives the mode's normalised correlation function, a decaying cosine.
//! Its zero crossings give the damped frequency, the logarithmic decrement of its extrema
//! gives the damping: `ln|r(t_k)| = a - sigma t_k`, `omega_n = sqrt(omega_d^2 + sigma^2)`,
//! `zeta = sigma / omega_n`.
//!
//! The trap: a Welch spectrum estimated with window `w` is the true spectrum convolved with
//! `|W|^2`, so its inverse FFT is the correlation function multiplied by the window's
//! normalised autocorrelation ("lag window"), which decays and adds damping. We divide the
//! lag window out and use only lags where it is above 0.2. The bell also stops at the
//! lowest point between this peak and a neighbouring pick, so two close modes with similar
//! shapes (the 4.0 / 4.35 Hz saddle pair) do not share a bell.
//!
//! Fallback: when fewer than three usable extrema remain, the damping comes from the
//! half-power bandwidth of `s1`, `zeta = (f2 - f1) / (2 f0)`, which the window's main lobe
//! biases upwards when the bandwidth is only a few lines.

use realfft::num_complex::Complex64;
use serde::Serialize;

use crate::signal::Window;

use super::fdd::SingularValueSpectrum;
use super::mac::mac;

/// Options of the enhanced-FDD fit.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct EfddOptions {
    /// Lines join the bell while the MAC of their first singular vector with the peak's is
    /// at least this.
    pub mac_threshold: f64,
    /// Extrema smaller than this fraction of the first one are not used: the estimated
    /// correlation function's random error is about constant with lag, so its tail is noise.
    pub min_relative_amplitude: f64,
    /// Lags where the window's normalised autocorrelation is below this are not used.
    pub min_lag_window: f64,
    /// The first extrema skipped (the bell's truncation distorts the start).
    pub skip_extrema: usize,
    /// At most this many extrema are fitted.
    pub max_extrema: usize,
}

impl Default for EfddOptions {
    fn default() -> Self {
        Self {
            mac_threshold: 0.8,
            min_relative_amplitude: 0.3,
            min_lag_window: 0.2,
            skip_extrema: 1,
            max_extrema: 40,
        }
    }
}

/// How a damping value was obtained.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum DampingMethod {
    /// Enhanced FDD (correlation function of the SDOF bell).
    Efdd,
    /// Half-power bandwidth of the first singular value.
    HalfPower,
}

/// The result for one mode.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DampingEstimate {
    /// Undamped natural frequency in Hz (from the correlation function for eFDD; the peak
    /// frequency for half power).
    pub frequency_hz: f64,
    /// Damping ratio (fraction of critical), if one could be estimated.
    pub damping_ratio: Option<f64>,
    /// The method that gave the damping.
    pub method: DampingMethod,
    /// Bell limits in Hz.
    pub bell_hz: (f64, f64),
    /// Extrema used in the decrement fit (0 for half power).
    pub extrema_used: usize,
    /// Coefficient of determination of the log-decrement line (1 for a perfect decay).
    pub fit_r2: Option<f64>,
}

/// Estimates frequency and damping of the mode peaked at `line`, with the bell confined to
/// `limit_lo..=limit_hi` (the valleys towards neighbouring picks or the band edges).
/// `segment_len` is the FFT length behind `sv`; `lag_window` the Welch window whose lag
/// window is divided out (`None` for a single rectangular record of a free decay, whose
/// inverse FFT already is the decay's correlation function).
pub fn efdd_damping(
    sv: &SingularValueSpectrum,
    line: usize,
    peak_frequency_hz: f64,
    limits: (usize, usize),
    segment_len: usize,
    lag_window: Option<Window>,
    options: &EfddOptions,
) -> DampingEstimate {
    let lines = sv.lines();
    let s1 = sv.singular_value(0);
    let u0 = sv.first_vector(line);
    let (mut lo, mut hi) = (line, line);
    while lo > limits.0 && mac(sv.first_vector(lo - 1), u0) >= options.mac_threshold {
        lo -= 1;
    }
    while hi < limits.1
        && hi + 1 < lines
        && mac(sv.first_vector(hi + 1), u0) >= options.mac_threshold
    {
        hi += 1;
    }
    let bell_hz = (sv.frequencies_hz[lo], sv.frequencies_hz[hi]);
    let fs = sv.frequencies_hz[1] * segment_len as f64;
    if let Some(est) = correlation_fit(&s1, lo, hi, segment_len, fs, lag_window, options) {
        return DampingEstimate { bell_hz, ..est };
    }
    let (f, zeta) = half_power(&s1, &sv.frequencies_hz, line, peak_frequency_hz, limits);
    DampingEstimate {
        frequency_hz: f,
        damping_ratio: zeta,
        method: DampingMethod::HalfPower,
        bell_hz,
        extrema_used: 0,
        fit_r2: None,
    }
}

fn correlation_fit(
    s1: &[f64],
    lo: usize,
    hi: usize,
    segment_len: usize,
    fs: f64,
    lag_window: Option<Window>,
    options: &EfddOptions,
) -> Option<DampingEstimate> {
    if hi < lo + 2 {
        return None;
    }
    let lines = segment_len / 2 + 1;
    let mut spectrum = vec![Complex64::new(0.0, 0.0); lines];
    for k in lo..=hi {
        spectrum[k] = Complex64::new(s1[k], 0.0);
    }
    spectrum[0].im = 0.0;
    spectrum[lines - 1].im = 0.0;
    let ifft = crate::signal::fft_plans::real_inverse(segment_len);
    let mut r = ifft.make_output_vec();
    ifft.process(&mut spectrum, &mut r).ok()?;
    let r0 = r[0];
    if r0 <= 0.0 {
        return None;
    }
    // Lag window: normalised autocorrelation of the data window.
    let half = segment_len / 2;
    let mut corrected = Vec::with_capacity(half);
    match lag_window {
        Some(window) => {
            let lag_window = cached_lag_window(window, segment_len);
            for (&rv, &lw) in r.iter().zip(lag_window.iter()).take(half) {
                if lw < options.min_lag_window {
                    break;
                }
                corrected.push(rv / r0 / lw);
            }
        }
        None => corrected.extend(r.iter().take(half).map(|rv| rv / r0)),
    }
    let dt = 1.0 / fs;
    // Zero crossings (linear interpolation) and extrema (parabolic interpolation of |r|).
    let mut crossings = Vec::new();
    let mut extrema: Vec<(f64, f64)> = Vec::new();
    for t in 1..corrected.len() {
        let (a, b) = (corrected[t - 1], corrected[t]);
        if a == 0.0 || a.signum() != b.signum() {
            crossings.push((t as f64 - 1.0 + a / (a - b)) * dt);
        }
        if t + 1 < corrected.len() {
            let (p, q, s) = (
                corrected[t - 1].abs(),
                corrected[t].abs(),
                corrected[t + 1].abs(),
            );
            if q > p && q >= s && corrected[t - 1].signum() == corrected[t].signum() {
                let den = p - 2.0 * q + s;
                let delta = if den < 0.0 { 0.5 * (p - s) / den } else { 0.0 };
                let value = q - 0.25 * (p - s) * delta;
                extrema.push(((t as f64 + delta) * dt, value));
            }
        }
    }
    let first = extrema.first()?.1;
    let used: Vec<(f64, f64)> = extrema
        .iter()
        .skip(options.skip_extrema)
        .take_while(|(_, v)| *v >= options.min_relative_amplitude * first)
        .take(options.max_extrema)
        .copied()
        .collect();
    if used.len() < 3 {
        return None;
    }
    let (t_first, t_last) = (used[0].0, used[used.len() - 1].0);
    let cross: Vec<f64> = crossings
        .iter()
        .copied()
        .filter(|&t| t >= t_first - 1e-12 && t <= t_last + 1e-12)
        .collect();
    if cross.len() < 2 {
        return None;
    }
    let idx: Vec<f64> = (0..cross.len()).map(|i| i as f64).collect();
    let (half_period, _, _) = line_fit(&idx, &cross);
    let logs: Vec<f64> = used.iter().map(|(_, v)| v.ln()).collect();
    let times: Vec<f64> = used.iter().map(|(t, _)| *t).collect();
    let (slope, _, r2) = line_fit(&times, &logs);
    let sigma = -slope;
    if !(half_period > 0.0 && sigma > 0.0) {
        return None;
    }
    let omega_d = std::f64::consts::PI / half_period;
    let omega_n = (omega_d * omega_d + sigma * sigma).sqrt();
    Some(DampingEstimate {
        frequency_hz: omega_n / (2.0 * std::f64::consts::PI),
        damping_ratio: Some(sigma / omega_n),
        method: DampingMethod::Efdd,
        bell_hz: (0.0, 0.0),
        extrema_used: used.len(),
        fit_r2: Some(r2),
    })
}

/// A lag window with the window and length it is of.
type LagWindowEntry = (Window, usize, std::rc::Rc<[f64]>);

thread_local! {
    /// Lag windows already computed on this thread: every peak of a record shares the Welch
    /// window and segment.
    static LAG_WINDOWS: std::cell::RefCell<Vec<LagWindowEntry>> =
        const { std::cell::RefCell::new(Vec::new()) };
}

/// [`Window::lag_window`], computed once per window and length on each thread.
fn cached_lag_window(window: Window, n: usize) -> std::rc::Rc<[f64]> {
    LAG_WINDOWS.with(|cache| {
        let mut cache = cache.borrow_mut();
        if let Some((_, _, lw)) = cache.iter().find(|(w, len, _)| *w == window && *len == n) {
            return lw.clone();
        }
        let lw: std::rc::Rc<[f64]> = window.lag_window(n).into();
        if cache.len() >= 8 {
            cache.remove(0);
        }
        cache.push((window, n, lw.clone()));
        lw
    })
}

/// Least-squares line `y = slope x + intercept`; returns `(slope, intercept, r^2)`.
fn line_fit(x: &[f64], y: &[f64]) -> (f64, f64, f64) {
    let n = x.len() as f64;
    let mx = x.iter().sum::<f64>() / n;
    let my = y.iter().sum::<f64>() / n;
    let sxx: f64 = x.iter().map(|v| (v - mx).powi(2)).sum();
    let sxy: f64 = x.iter().zip(y).map(|(a, b)| (a - mx) * (b - my)).sum();
    let syy: f64 = y.iter().map(|v| (v - my).powi(2)).sum();
    let slope = sxy / sxx;
    let r2 = if syy > 0.0 {
        (sxy * sxy / (sxx * syy)).clamp(0.0, 1.0)
    } else {
        1.0
    };
    (slope, my - slope * mx, r2)
}

/// Half-power bandwidth of `s1` around `line`; returns the peak frequency and the damping.
fn half_power(
    s1: &[f64],
    freqs: &[f64],
    line: usize,
    peak_hz: f64,
    limits: (usize, usize),
) -> (f64, Option<f64>) {
    let half = s1[line] / 2.0;
    let mut f1 = None;
    let mut k = line;
    while k > limits.0 {
        if s1[k - 1] <= half {
            let t = (s1[k] - half) / (s1[k] - s1[k - 1]);
            f1 = Some(freqs[k] - t * (freqs[k] - freqs[k - 1]));
            break;
        }
        k -= 1;
    }
    let mut f2 = None;
    let mut k = line;
    while k < limits.1 && k + 1 < s1.len() {
        if s1[k + 1] <= half {
            let t = (s1[k] - half) / (s1[k] - s1[k + 1]);
            f2 = Some(freqs[k] + t * (freqs[k + 1] - freqs[k]));
            break;
        }
        k += 1;
    }
    let zeta = match (f1, f2) {
        (Some(a), Some(b)) if peak_hz > 0.0 => Some((b - a) / (2.0 * peak_hz)),
        _ => None,
    };
    (peak_hz, zeta)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::identify::fdd::singular_value_spectrum;
    use crate::signal::{WelchOptions, welch_csd};
    use std::f64::consts::PI;

    #[test]
    fn free_decay_damping_from_the_whole_record() {
        // Two channels of a noisy free decay at 1.6 Hz, 2 %, 60 s at 128 Hz.
        let (fs, f0, zeta): (f64, f64, f64) = (128.0, 1.6, 0.02);
        let n = 128 * 60;
        let noise = crate::signal::welch::tests::gaussian_noise(2 * n, 0.002, 4);
        let wn = 2.0 * PI * f0;
        let wd = wn * (1.0 - zeta * zeta).sqrt();
        let chans: Vec<Vec<f64>> = [1.0, -0.6]
            .iter()
            .enumerate()
            .map(|(c, a)| {
                (0..n)
                    .map(|k| {
                        let t = k as f64 / fs;
                        a * (-zeta * wn * t).exp() * (wd * t).sin() + noise[c * n + k]
                    })
                    .collect()
            })
            .collect();
        let refs: Vec<&[f64]> = chans.iter().map(|c| c.as_slice()).collect();
        let (sv, nfft) = crate::identify::fdd::rank_one_spectrum(&refs, fs);
        let line = (f0 / sv.frequencies_hz[1]).round() as usize;
        let est = efdd_damping(
            &sv,
            line,
            f0,
            (line / 2, 2 * line),
            nfft,
            None,
            &EfddOptions::default(),
        );
        assert_eq!(est.method, DampingMethod::Efdd);
        assert!((est.frequency_hz / f0 - 1.0).abs() < 0.002, "{est:?}");
        let z = est.damping_ratio.unwrap();
        assert!((z / zeta - 1.0).abs() < 0.05, "damping {z} vs {zeta}");
    }

    fn sdof_random_response(fs: f64, f0: f64, zeta: f64, seconds: f64) -> Vec<f64> {
        use crate::signal::{Biquad, SosFilter};
        let wn = 2.0 * PI * f0;
        let (m, c, k) = (1.0, 2.0 * zeta * wn, wn * wn);
        let (mm, cc) = (4.0 * m * fs * fs, 2.0 * c * fs);
        let a0 = mm + cc + k;
        let sys = SosFilter {
            sections: vec![Biquad {
                b: [1.0 / a0, 2.0 / a0, 1.0 / a0],
                a: [(2.0 * k - 2.0 * mm) / a0, (mm - cc + k) / a0],
            }],
            sample_rate_hz: fs,
        };
        let mut x = crate::signal::welch::tests::gaussian_noise((fs * seconds) as usize, 1.0, 42);
        sys.filter_in_place(&mut x, false);
        x
    }

    #[test]
    fn recovers_damping_of_a_randomly_excited_sdof() {
        let (fs, f0, zeta) = (64.0, 3.0, 0.02);
        let x = sdof_random_response(fs, f0, zeta, 3600.0);
        let y: Vec<f64> = x.iter().map(|v| -0.5 * v).collect();
        let g = welch_csd(&[&x, &y], fs, &WelchOptions::new(2048)).unwrap();
        let sv = singular_value_spectrum(&g);
        let s1 = sv.singular_value(0);
        let line = (1..s1.len() - 1)
            .max_by(|&a, &b| s1[a].total_cmp(&s1[b]))
            .unwrap();
        let est = efdd_damping(
            &sv,
            line,
            sv.frequencies_hz[line],
            (1, sv.lines() - 2),
            2048,
            Some(Window::Hann),
            &EfddOptions::default(),
        );
        assert_eq!(est.method, DampingMethod::Efdd);
        // The reference is the digital system's own pole: the analog pole mapped by the
        // bilinear transform, taken back with ln(mu) fs (f 2.9817 Hz, zeta 0.0197).
        let wn = 2.0 * PI * f0;
        let s = Complex64::new(-zeta * wn, wn * (1.0 - zeta * zeta).sqrt());
        let lambda = ((2.0 * fs + s) / (2.0 * fs - s)).ln() * fs;
        let (f_ref, z_ref) = (lambda.norm() / (2.0 * PI), -lambda.re / lambda.norm());
        assert!(
            (est.frequency_hz / f_ref - 1.0).abs() < 0.003,
            "{est:?} vs {f_ref}"
        );
        let z = est.damping_ratio.unwrap();
        // One hour holds ~1300 decay times: the random error of the damping is ~10 %.
        assert!((z / z_ref - 1.0).abs() < 0.12, "damping {z} vs {z_ref}");
    }

    #[test]
    fn half_power_of_a_lorentzian() {
        // s1 = 1 / (1 + ((f - f0) / (zeta f0))^2): half power exactly at f0 (1 +- zeta).
        let (f0, zeta, df) = (5.0, 0.02, 0.001);
        let freqs: Vec<f64> = (0..10_000).map(|k| k as f64 * df).collect();
        let s1: Vec<f64> = freqs
            .iter()
            .map(|f| 1.0 / (1.0 + ((f - f0) / (zeta * f0)).powi(2)))
            .collect();
        let (_, z) = half_power(&s1, &freqs, 5000, f0, (1, 9998));
        assert!((z.unwrap() - zeta).abs() < 1e-5, "{z:?}");
    }
}
