//! The paper's phase-based mode shapes: band-pass each channel around a natural frequency
//! (zero phase, so no channel is shifted relative to another), then read each channel's
//! amplitude and phase relative to the reference channel.
//!
//! With `z(t)` the vector of analytic signals (Hilbert transform) of the band-passed
//! channels, the shape is the principal direction of their covariance
//! `C = sum_t z(t) z(t)^H` (its first eigenvector `v`), expressed relative to the reference
//! channel `r`: `phi_j = v_j / v_r`. For a single decaying mode every `z_j` is
//! `A_j exp(i theta_j) g(t)`, `C` has rank one and `phi_j = (A_j / A_r) exp(i (theta_j -
//! theta_r))` exactly. Using all channels, rather than the ratio of each channel to the
//! reference alone, keeps a neighbouring mode's leakage from dominating when the reference
//! happens to move little in this mode. `|phi_j|` is the relative amplitude, `arg phi_j` the
//! phase; near 0 deg the channels move together (in phase), near 180 deg against each other
//! (anti-phase). The modal phase collinearity of `phi` says how real the shape is.
//!
//! The band is `f +- w` with `w = 6 zeta f` (three half-power bandwidths) when the damping is
//! known, limited to `0.45 x` the distance to the nearest other mode and `0.15 f`, and at least
//! two spectral lines; the filter is an order-4 Butterworth band-pass (8 poles), forward and
//! backward.
//!
//! The covariance is summed from three filter time constants after the strongest onset: an
//! impulse starts every mode at once and the band-pass rings at its centre with the other
//! modes' shapes for a while (on the synthetic jump test this ringing alone took the MPC of
//! the weakly excited 1.6 Hz mode down to 0.81; skipping it gives 0.999).
//!
//! Limitation: for modes only a few half-power bandwidths apart, the neighbour's resonance
//! tail that falls inside the pass band leaks into the estimate; at 4.0 / 4.35 Hz with 1 %
//! damping the phase is off by about 3 deg (see the unit test). SSI's shapes do not have this
//! bias, and the MAC between the two is reported.

use realfft::num_complex::Complex64;
use serde::Serialize;

use crate::error::Result;
use crate::signal::{FilterBand, butterworth};

use super::hermitian::hermitian_eigen;
use super::mac::mpc;

/// Band-pass order used for the mode shapes.
pub const SHAPE_FILTER_ORDER: usize = 4;

/// In phase / anti-phase classification of a channel relative to the reference.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum PhaseRelation {
    /// Within 45 deg of the reference's phase.
    InPhase,
    /// Within 45 deg of opposite phase.
    AntiPhase,
    /// Neither (a complex, travelling or poorly estimated component).
    OutOfPhase,
}

impl PhaseRelation {
    /// Classifies a relative phase in degrees.
    pub fn from_phase_deg(phase_deg: f64) -> Self {
        let p = wrap_deg(phase_deg).abs();
        if p <= 45.0 {
            Self::InPhase
        } else if p >= 135.0 {
            Self::AntiPhase
        } else {
            Self::OutOfPhase
        }
    }
}

/// Wraps an angle in degrees into `(-180, 180]`.
pub fn wrap_deg(a: f64) -> f64 {
    let mut x = a % 360.0;
    if x <= -180.0 {
        x += 360.0;
    } else if x > 180.0 {
        x -= 360.0;
    }
    x
}

/// A phase-based shape of one mode.
#[derive(Debug, Clone, PartialEq)]
pub struct PhaseShape {
    /// Band-pass edges in Hz.
    pub band_hz: (f64, f64),
    /// Complex shape relative to the reference (`phi_ref = 1`).
    pub shape: Vec<Complex64>,
    /// Modal phase collinearity of `shape`.
    pub mpc: f64,
    /// An excerpt of the band-passed signals for plotting: start time (s from the first
    /// analysed sample) and samples per channel.
    pub excerpt_start_s: f64,
    /// The excerpt, one vector per channel.
    pub excerpt: Vec<Vec<f64>>,
    /// Kurtosis `E[x^4] / E[x^2]^2` of the band-passed channel that moves most in this mode,
    /// over the analysed range: 3 for Gaussian (random) response, 1.5 for a sinusoid of
    /// constant amplitude (Brincker, Andersen & Møller 2000, "An indicator for separation of
    /// structural and harmonic modes in output-only modal testing", Proc. IMAC XVIII).
    pub kurtosis: f64,
    /// Envelope change of that channel over the analysed range: RMS of its first third over
    /// RMS of its last third. Near 1 for a stationary (harmonic or long ambient) signal,
    /// `exp(2 zeta omega T / 3)` for a free decay over a range of `T` s, so an impulse
    /// response, whose kurtosis is also low, is told apart from a sinusoid.
    pub envelope_decay: f64,
    /// RMS of that channel before the strongest onset (less three filter time constants)
    /// over its RMS in the analysed range, when at least ten periods lie before the onset;
    /// NaN otherwise. A forced component is there before a hit (about 1), a free mode
    /// starts at it (about 0).
    pub pre_onset_level: f64,
}

/// The band used around `frequency_hz` given the other modes' frequencies and, if known,
/// the damping ratio.
pub fn shape_band(
    frequency_hz: f64,
    damping_ratio: Option<f64>,
    others_hz: &[f64],
    resolution_hz: f64,
) -> (f64, f64) {
    let nearest = others_hz
        .iter()
        .map(|o| (o - frequency_hz).abs())
        .filter(|d| *d > 0.0)
        .fold(f64::INFINITY, f64::min);
    let by_damping = damping_ratio
        .filter(|z| *z > 0.0)
        .map_or(f64::INFINITY, |z| 6.0 * z * frequency_hz);
    let w = by_damping
        .min(0.45 * nearest)
        .min(0.15 * frequency_hz)
        .max(2.0 * resolution_hz)
        .min(0.9 * frequency_hz);
    (frequency_hz - w, frequency_hz + w)
}

/// Analytic signal by FFT (zeroing negative frequencies).
pub fn analytic_signal(x: &[f64]) -> Vec<Complex64> {
    analytic_signals(&[x]).pop().unwrap_or_default()
}

/// Analytic signals of equally long channels (the FFTs are planned once and their buffers
/// and scratch space shared by all channels).
pub fn analytic_signals(channels: &[&[f64]]) -> Vec<Vec<Complex64>> {
    let n = channels.first().map_or(0, |c| c.len());
    if n == 0 {
        return channels.iter().map(|_| Vec::new()).collect();
    }
    let r2c = crate::signal::fft_plans::real_forward(n);
    let c2c = crate::signal::fft_plans::complex_inverse(n);
    let mut buffers = AnalyticBuffers {
        input: vec![0.0; n],
        half: r2c.make_output_vec(),
        r2c_scratch: r2c.make_scratch_vec(),
        c2c_scratch: vec![Complex64::new(0.0, 0.0); c2c.get_inplace_scratch_len()],
    };
    channels
        .iter()
        .map(|x| analytic_with(x, r2c.as_ref(), c2c.as_ref(), &mut buffers))
        .collect()
}

/// Work space of [`analytic_with`], reused from channel to channel.
struct AnalyticBuffers {
    input: Vec<f64>,
    half: Vec<Complex64>,
    r2c_scratch: Vec<Complex64>,
    c2c_scratch: Vec<Complex64>,
}

fn analytic_with(
    x: &[f64],
    r2c: &dyn realfft::RealToComplex<f64>,
    c2c: &dyn rustfft::Fft<f64>,
    buffers: &mut AnalyticBuffers,
) -> Vec<Complex64> {
    let n = x.len();
    let AnalyticBuffers {
        input,
        half,
        r2c_scratch,
        c2c_scratch,
    } = buffers;
    input.copy_from_slice(x);
    if r2c.process_with_scratch(input, half, r2c_scratch).is_err() {
        return x.iter().map(|v| Complex64::new(*v, 0.0)).collect();
    }
    let mut full = Vec::with_capacity(n);
    for (k, v) in half.iter().enumerate() {
        let nyquist = n.is_multiple_of(2) && k == n / 2;
        full.push(if k == 0 || nyquist { *v } else { 2.0 * v });
    }
    full.resize(n, Complex64::new(0.0, 0.0));
    c2c.process_with_scratch(&mut full, c2c_scratch);
    let scale = 1.0 / n as f64;
    full.iter_mut().for_each(|z| *z *= scale);
    full
}

/// Phase-based shape of the mode at `frequency_hz` from `channels` sampled at
/// `sample_rate_hz`, relative to channel `reference`.
pub fn phase_shape(
    channels: &[&[f64]],
    sample_rate_hz: f64,
    reference: usize,
    band_hz: (f64, f64),
    frequency_hz: f64,
) -> Result<PhaseShape> {
    let filter = butterworth(
        SHAPE_FILTER_ORDER,
        FilterBand::BandPass {
            low_hz: band_hz.0,
            high_hz: band_hz.1,
        },
        sample_rate_hz,
    )?;
    let filtered = filter.filtfilt_many(channels);
    let refs: Vec<&[f64]> = filtered.iter().map(|c| c.as_slice()).collect();
    let analytic = analytic_signals(&refs);
    let n = channels[reference].len();
    // Leave out the ends, where the analytic signal of a finite record is least accurate.
    let trim = (n / 20).min((2.0 * sample_rate_hz / frequency_hz) as usize * 2);
    let end = n.saturating_sub(trim).max(trim + 1).min(n);
    // Skip the filter's ringing after the strongest onset: an impulse starts every mode at
    // once, and the band-pass rings at its own centre with the *other* modes' shapes for a
    // few of its time constants (tau = 1 / (fs |ln r|), r the largest pole radius).
    let energy: Vec<f64> = (0..n)
        .map(|t| analytic.iter().map(|z| z[t].norm_sqr()).sum())
        .collect();
    let onset = (trim..end)
        .max_by(|&a, &b| energy[a].total_cmp(&energy[b]))
        .unwrap_or(trim);
    let r = filter.max_pole_radius();
    let tau = if r > 0.0 && r < 1.0 {
        1.0 / -r.ln()
    } else {
        0.0
    };
    let start = (onset + (3.0 * tau) as usize)
        .min(end.saturating_sub(end / 4))
        .max(trim);
    let range = start..end;
    let zr = &analytic[reference];
    let l = analytic.len();
    let mut cov = vec![Complex64::new(0.0, 0.0); l * l];
    for i in 0..l {
        for j in i..l {
            let c: Complex64 = analytic[i][range.clone()]
                .iter()
                .zip(&analytic[j][range.clone()])
                .map(|(a, b)| a * b.conj())
                .sum();
            cov[i * l + j] = c;
            cov[j * l + i] = c.conj();
        }
    }
    let v = hermitian_eigen(&cov, l).vector(0);
    let strongest = (0..l)
        .max_by(|&a, &b| v[a].norm_sqr().total_cmp(&v[b].norm_sqr()))
        .unwrap_or(reference);
    let kurtosis = kurtosis(&filtered[strongest][range.clone()]);
    let envelope_decay = envelope_decay(&filtered[strongest][range.clone()]);
    let pre_end = onset.saturating_sub((3.0 * tau) as usize);
    let pre_onset_level = if pre_end >= trim + (10.0 * sample_rate_hz / frequency_hz) as usize {
        rms(&filtered[strongest][trim..pre_end]) / rms(&filtered[strongest][range.clone()])
    } else {
        f64::NAN
    };
    let shape: Vec<Complex64> = if v[reference].norm() > 1e-12 {
        v.iter().map(|z| z / v[reference]).collect()
    } else {
        vec![Complex64::new(0.0, 0.0); l]
    };
    // Excerpt: from one period before the strongest envelope of the reference, 8 periods.
    let peak = range
        .clone()
        .max_by(|&a, &b| zr[a].norm_sqr().total_cmp(&zr[b].norm_sqr()))
        .unwrap_or(0);
    let period = (sample_rate_hz / frequency_hz).max(1.0);
    let start = peak.saturating_sub(period as usize);
    let end = (start + (8.0 * period) as usize).min(n);
    Ok(PhaseShape {
        band_hz,
        mpc: mpc(&shape),
        shape,
        excerpt_start_s: start as f64 / sample_rate_hz,
        excerpt: filtered.iter().map(|c| c[start..end].to_vec()).collect(),
        kurtosis,
        envelope_decay,
        pre_onset_level,
    })
}

fn rms(s: &[f64]) -> f64 {
    (s.iter().map(|v| v * v).sum::<f64>() / s.len().max(1) as f64).sqrt()
}

/// RMS of the first third of `x` over RMS of its last third (NaN when the last third is
/// silent or `x` has fewer than three samples).
pub fn envelope_decay(x: &[f64]) -> f64 {
    let third = x.len() / 3;
    let last = rms(&x[x.len() - third..]);
    if third == 0 || last <= 0.0 {
        return f64::NAN;
    }
    rms(&x[..third]) / last
}

/// `E[x^4] / E[x^2]^2` of a zero-mean signal (NaN for a silent one).
pub fn kurtosis(x: &[f64]) -> f64 {
    let n = x.len().max(1) as f64;
    let m2 = x.iter().map(|v| v * v).sum::<f64>() / n;
    let m4 = x.iter().map(|v| (v * v) * (v * v)).sum::<f64>() / n;
    if m2 > 0.0 { m4 / (m2 * m2) } else { f64::NAN }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    #[test]
    fn separates_close_modes_and_reads_relative_phase() {
        // 4.0 Hz: channels (1, -0.5, 0.8); 4.35 Hz: (1, 1, -1), decaying, 60 s at 128 Hz.
        let fs = 128.0;
        let n = 128 * 60;
        let modes: [(f64, f64, [f64; 3]); 2] = [
            (4.0, 0.01, [1.0, -0.5, 0.8]),
            (4.35, 0.012, [1.0, 1.0, -1.0]),
        ];
        let chans: Vec<Vec<f64>> = (0..3)
            .map(|c| {
                (0..n)
                    .map(|k| {
                        let t = k as f64 / fs;
                        modes
                            .iter()
                            .map(|(f, z, s)| {
                                s[c] * (-z * 2.0 * PI * f * t).exp() * (2.0 * PI * f * t).sin()
                            })
                            .sum()
                    })
                    .collect()
            })
            .collect();
        let refs: Vec<&[f64]> = chans.iter().map(|c| c.as_slice()).collect();
        for (f, _, s) in &modes {
            let others: Vec<f64> = modes.iter().map(|m| m.0).collect();
            let band = shape_band(*f, None, &others, 0.0625);
            let p = phase_shape(&refs, fs, 0, band, *f).unwrap();
            for (got, want) in p.shape.iter().zip(s) {
                assert!(
                    (got.norm() - want.abs()).abs() < 0.03,
                    "{f}: {got} vs {want}"
                );
                let rel = PhaseRelation::from_phase_deg(got.arg().to_degrees());
                let expect = if *want > 0.0 {
                    PhaseRelation::InPhase
                } else {
                    PhaseRelation::AntiPhase
                };
                assert_eq!(rel, expect, "{f}: {got}");
                // The neighbour's resonance tail inside the pass band biases the phase by a
                // few degrees for modes this close (0.35 Hz apart, 0.05 Hz half-bandwidth).
                assert!(got.arg().sin().abs() < 0.1, "{f}: phase {}", got.arg());
            }
            assert!(p.mpc > 0.99, "{}", p.mpc);
            assert_eq!(p.excerpt.len(), 3);
        }
    }

    #[test]
    fn envelope_decay_of_a_sinusoid_and_of_a_free_decay() {
        // 10 s at 200 Hz of a 5 Hz sinusoid: flat envelope (ratio 1).
        let t: Vec<f64> = (0..2000).map(|i| i as f64 / 200.0).collect();
        let sine: Vec<f64> = t.iter().map(|t| (2.0 * PI * 5.0 * t).sin()).collect();
        assert!((envelope_decay(&sine) - 1.0).abs() < 0.01);
        // Free decay at zeta = 0.01: the thirds' centres are 6.67 s apart, so the ratio is
        // exp(zeta omega 6.67) = exp(2.09) = 8.1 (within the RMS-over-a-third averaging).
        let decay: Vec<f64> = t
            .iter()
            .map(|t| (-0.01 * 2.0 * PI * 5.0 * t).exp() * (2.0 * PI * 5.0 * t).sin())
            .collect();
        let r = envelope_decay(&decay);
        assert!(r > 7.0 && r < 10.0, "{r}");
    }

    #[test]
    fn kurtosis_of_a_sinusoid_and_of_gaussian_noise() {
        let sine: Vec<f64> = (0..10_000).map(|k| (0.0137 * k as f64).sin()).collect();
        assert!((kurtosis(&sine) - 1.5).abs() < 0.01);
        let noise = crate::signal::welch::tests::gaussian_noise(100_000, 1.0, 3);
        assert!((kurtosis(&noise) - 3.0).abs() < 0.1);
    }

    #[test]
    fn wraps_and_classifies_phases() {
        assert_eq!(wrap_deg(190.0), -170.0);
        assert_eq!(wrap_deg(-180.0), 180.0);
        assert_eq!(
            PhaseRelation::from_phase_deg(-170.0),
            PhaseRelation::AntiPhase
        );
        assert_eq!(
            PhaseRelation::from_phase_deg(90.0),
            PhaseRelation::OutOfPhase
        );
        let z = analytic_signal(
            &(0..64)
                .map(|k| (2.0 * PI * 4.0 * k as f64 / 64.0).cos())
                .collect::<Vec<_>>(),
        );
        assert!((z[3].norm() - 1.0).abs() < 1e-12);
    }
}
