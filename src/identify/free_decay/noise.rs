//! Step 5 of the refinement: the noise under the decays, estimated from the record outside
//! them, and the sandwich covariance of the fitted poles (module docs of [`super`]).

use nalgebra::DMatrix;
use realfft::RealFftPlanner;
use realfft::num_complex::Complex64;

use super::FreeDecayOptions;
use super::events::DecayRecord;
use super::fit::{DecayFit, design};

/// Cross-covariance functions `C_ab(l) = mean_t x_a(t) x_b(t + l)` for `l = 0..=max_lag` of
/// the channels `x` over the samples where `mask` is true (each lag averaged over its pairs
/// of kept samples). Indexed `[l][a * channels + b]`.
pub fn masked_cross_covariance(x: &[Vec<f64>], mask: &[bool], max_lag: usize) -> Vec<Vec<f64>> {
    let s = x.len();
    let n = mask.len();
    let mut out = vec![vec![0.0; s * s]; max_lag + 1];
    if n == 0 || s == 0 {
        return out;
    }
    let size = (n + max_lag + 1).next_power_of_two();
    let mut planner = RealFftPlanner::<f64>::new();
    let r2c = planner.plan_fft_forward(size);
    let c2r = planner.plan_fft_inverse(size);
    let spectrum = |v: &mut Vec<f64>| -> Vec<Complex64> {
        let mut out = r2c.make_output_vec();
        // The lengths match the plan, so the transform cannot fail.
        let _ = r2c.process(v, &mut out);
        out
    };
    let kept: Vec<f64> = mask.iter().map(|&m| f64::from(u8::from(m))).collect();
    let mut padded_mask = kept.clone();
    padded_mask.resize(size, 0.0);
    let mask_spec = spectrum(&mut padded_mask);
    let specs: Vec<Vec<Complex64>> = x
        .iter()
        .map(|c| {
            let mut v: Vec<f64> = c.iter().zip(&kept).map(|(a, m)| a * m).collect();
            v.resize(size, 0.0);
            spectrum(&mut v)
        })
        .collect();
    let correlate = |a: &[Complex64], b: &[Complex64]| -> Vec<f64> {
        let mut prod: Vec<Complex64> = a.iter().zip(b).map(|(p, q)| p.conj() * q).collect();
        // A real inverse transform needs real end points; they are, up to rounding.
        if let Some(first) = prod.first_mut() {
            first.im = 0.0;
        }
        if let Some(last) = prod.last_mut() {
            last.im = 0.0;
        }
        let mut out = c2r.make_output_vec();
        let _ = c2r.process(&mut prod, &mut out);
        out
    };
    let counts = correlate(&mask_spec, &mask_spec);
    for a in 0..s {
        for b in 0..s {
            let c = correlate(&specs[a], &specs[b]);
            for (l, row) in out.iter_mut().enumerate() {
                let pairs = (counts[l] / size as f64).round();
                row[a * s + b] = if pairs >= 1.0 {
                    c[l] / size as f64 / pairs
                } else {
                    0.0
                };
            }
        }
    }
    out
}

/// The sandwich covariance of the fitted parameters (module docs, step 5): `jacobians` per
/// window as in [`DecayFit`], `noise` the cross-covariance functions of
/// [`masked_cross_covariance`] over `channels`, tapered by Bartlett weights over its lags.
/// `None` when `J^T J` is singular.
pub fn sandwich_covariance(
    jacobians: &[DMatrix<f64>],
    noise: &[Vec<f64>],
    channels: usize,
) -> Option<DMatrix<f64>> {
    let p = jacobians.first()?.ncols();
    let s = channels;
    let lags = noise.len().saturating_sub(1);
    let mut h = DMatrix::<f64>::zeros(p, p);
    let mut omega = DMatrix::<f64>::zeros(p, p);
    let mut planner = RealFftPlanner::<f64>::new();
    for j in jacobians {
        h += j.transpose() * j;
        let m = j.nrows() / s;
        let size = (m + lags + 1).next_power_of_two();
        let r2c = planner.plan_fft_forward(size);
        let bins = size / 2 + 1;
        // Spectra of the Jacobian columns per channel: jhat[(a * p + i)][k].
        let mut jhat: Vec<Vec<Complex64>> = Vec::with_capacity(s * p);
        for a in 0..s {
            for i in 0..p {
                let mut v: Vec<f64> = (0..m).map(|t| j[(t * s + a, i)]).collect();
                v.resize(size, 0.0);
                let mut out = r2c.make_output_vec();
                let _ = r2c.process(&mut v, &mut out);
                jhat.push(out);
            }
        }
        // Tapered noise covariance as a two-sided sequence per channel pair.
        let mut chat: Vec<Vec<Complex64>> = Vec::with_capacity(s * s);
        for a in 0..s {
            for b in 0..s {
                let mut v = vec![0.0; size];
                for (l, row) in noise.iter().enumerate() {
                    let w = 1.0 - l as f64 / (lags + 1) as f64;
                    if l == 0 {
                        v[0] = row[a * s + b];
                    } else {
                        v[l] = w * row[a * s + b];
                        v[size - l] = w * row[b * s + a];
                    }
                }
                let mut out = r2c.make_output_vec();
                let _ = r2c.process(&mut v, &mut out);
                chat.push(out);
            }
        }
        // Omega_ij = (1 / N) sum_k sum_ab jhat_ai(k) chat_ab(k) conj(jhat_bj(k)); the bins
        // above N / 2 are the conjugates of those below.
        let mut v = vec![Complex64::new(0.0, 0.0); s * p];
        for k in 0..bins {
            // `size` is a power of two: bin `size / 2` is real.
            let weight = if k == 0 || k == bins - 1 { 1.0 } else { 2.0 };
            for b in 0..s {
                for i in 0..p {
                    let mut acc = Complex64::new(0.0, 0.0);
                    for a in 0..s {
                        acc += jhat[a * p + i][k] * chat[a * s + b][k];
                    }
                    v[b * p + i] = acc;
                }
            }
            for i in 0..p {
                for jj in i..p {
                    let mut acc = 0.0;
                    for b in 0..s {
                        acc += (v[b * p + i] * jhat[b * p + jj][k].conj()).re;
                    }
                    omega[(i, jj)] += weight * acc / size as f64;
                }
            }
        }
    }
    for i in 0..p {
        for jj in 0..i {
            omega[(i, jj)] = omega[(jj, i)];
        }
    }
    let hinv = h.try_inverse()?;
    Some(&hinv * omega * &hinv)
}

/// The noise of the sandwich (module docs, step 5): the cross-covariance functions of the
/// record `y` outside the windows and the forced intervals, each window's fitted decay
/// extrapolated up to the next event's forced interval and subtracted, with the seconds of
/// record they come from. `None` when fewer than [`FreeDecayOptions::min_noise_s`] remain.
pub(crate) fn decay_noise(
    record: &DecayRecord,
    fit: &DecayFit,
    options: &FreeDecayOptions,
) -> (Option<Vec<Vec<f64>>>, f64) {
    let (y, events, windows, fsd) = (&record.y, &record.events, &record.windows, record.fs);
    let n = record.samples();
    let lookback = (options.lookback_s * fsd).round() as usize;
    let after = (options.start_after_peak_s * fsd).round() as usize;
    let mut remainder = y.to_vec();
    let mut mask = vec![true; n];
    let sinusoids = fit.sinusoids();
    for (w, &(a, b)) in windows.iter().enumerate() {
        // The window starts after its own event's peak: the first event after its start is
        // the next one.
        let next = events
            .iter()
            .find(|&&e| e > a)
            .map_or(n, |&e| e.saturating_sub(lookback))
            .max(b);
        let ext = design(next - a, fsd, &sinusoids) * &fit.amplitudes[w];
        for (c, rc) in remainder.iter_mut().enumerate() {
            for t in a..next {
                rc[t] -= ext[(t - a, c)];
            }
        }
        mask[a..b].iter_mut().for_each(|v| *v = false);
    }
    for &e in events {
        let lo = e.saturating_sub(lookback);
        let hi = (e + after).min(n);
        mask[lo..hi].iter_mut().for_each(|v| *v = false);
    }
    let noise_samples = mask.iter().filter(|&&v| v).count();
    let noise_s = noise_samples as f64 / fsd;
    let lags = (options.noise_lag_s * fsd).round() as usize;
    let noise = (noise_s >= options.min_noise_s && noise_samples > 2 * lags)
        .then(|| masked_cross_covariance(&remainder, &mask, lags));
    (noise, noise_s)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::identify::free_decay::fit_free_decays;
    use crate::identify::free_decay::test_signals::{decay, narrow_band_noise};
    use crate::synth::prng::Xoshiro256PlusPlus;

    /// The standard deviations of the sandwich against the spread of the estimates over
    /// independent noise draws (an estimate of the estimator's own scatter, not a model of
    /// it): white noise, and noise as narrow-band as the ambient response under a decay.
    fn monte_carlo_against_reported(narrow_band: bool) -> (f64, f64) {
        let (fs, f, z, m) = (25.6, 2.0, 0.015, 154);
        let clean = decay(m, fs, &[(f, z, 1.0, 0.4)]);
        let sigma = 0.05;
        let runs = 200;
        // Lags over the whole window, as `noise_lag_s = window_s` does.
        let lags = m;
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(11);
        // Narrow band: white noise through a lightly damped oscillator at 2.1 Hz (the
        // ambient response of a neighbouring mode), scaled to the same RMS.
        let draw = |rng: &mut Xoshiro256PlusPlus, n: usize| -> Vec<f64> {
            if narrow_band {
                narrow_band_noise(rng, n, fs, (2.1, 0.01), sigma)
            } else {
                (0..n).map(|_| sigma * rng.standard_normal()).collect()
            }
        };
        let (mut estimates, mut reported) = (Vec::new(), Vec::new());
        for _ in 0..runs {
            let noise = draw(&mut rng, m);
            let y: Vec<f64> = clean.iter().zip(&noise).map(|(a, b)| a + b).collect();
            let window = DMatrix::from_fn(m, 1, |t, _| y[t]);
            let fit = fit_free_decays(&[window], fs, &[(2.01, 0.02)], 60).expect("a fit");
            // The noise covariance from a separate stretch of noise alone, as outside the
            // windows of a record.
            let stretch = draw(&mut rng, 2000);
            let noise_cov = masked_cross_covariance(&[stretch], &[true; 2000], lags);
            let v = sandwich_covariance(&fit.jacobians, &noise_cov, 1).expect("a covariance");
            estimates.push(fit.frequency_hz[0]);
            reported.push(v[(0, 0)].sqrt());
        }
        let mean = estimates.iter().sum::<f64>() / runs as f64;
        let spread =
            (estimates.iter().map(|e| (e - mean).powi(2)).sum::<f64>() / (runs - 1) as f64).sqrt();
        let typical = reported.iter().sum::<f64>() / runs as f64;
        (spread, typical)
    }

    #[test]
    fn the_reported_standard_deviation_matches_the_scatter_in_white_noise() {
        let (spread, reported) = monte_carlo_against_reported(false);
        // 200 draws give the spread to about 5 %.
        assert!(
            (reported / spread - 1.0).abs() < 0.15,
            "reported {reported:.3e} Hz, scatter {spread:.3e} Hz"
        );
    }

    #[test]
    fn the_reported_standard_deviation_matches_the_scatter_in_narrow_band_noise() {
        let (spread, reported) = monte_carlo_against_reported(true);
        assert!(
            (reported / spread - 1.0).abs() < 0.2,
            "reported {reported:.3e} Hz, scatter {spread:.3e} Hz"
        );
        // A white-noise covariance would be far off here: the check has teeth.
        let (white_spread, _) = monte_carlo_against_reported(false);
        assert!(spread > 1.5 * white_spread, "{spread} vs {white_spread}");
    }

    #[test]
    fn masked_cross_covariance_is_the_direct_sum() {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(3);
        let n = 300;
        let x: Vec<Vec<f64>> = (0..2)
            .map(|_| (0..n).map(|_| rng.standard_normal()).collect())
            .collect();
        let mask: Vec<bool> = (0..n)
            .map(|i| !(100..160).contains(&i) && i % 7 != 0)
            .collect();
        let c = masked_cross_covariance(&x, &mask, 12);
        for l in 0..=12 {
            for a in 0..2 {
                for b in 0..2 {
                    let (mut sum, mut pairs) = (0.0, 0);
                    for t in 0..n - l {
                        if mask[t] && mask[t + l] {
                            sum += x[a][t] * x[b][t + l];
                            pairs += 1;
                        }
                    }
                    let want = sum / pairs as f64;
                    assert!((c[l][a * 2 + b] - want).abs() < 1e-12, "lag {l} {a}{b}");
                }
            }
        }
    }

    #[test]
    fn the_sandwich_by_fft_is_the_direct_sum_over_lags() {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(5);
        let (m, s, p, lags) = (40, 2, 3, 6);
        let j = DMatrix::from_fn(m * s, p, |_, _| rng.standard_normal());
        let mut noise: Vec<Vec<f64>> = (0..=lags)
            .map(|_| (0..s * s).map(|_| rng.standard_normal()).collect())
            .collect();
        // A covariance at lag 0 is symmetric.
        noise[0][1] = noise[0][2];
        let v = sandwich_covariance(std::slice::from_ref(&j), &noise, s).expect("a covariance");
        // Direct: sum over t and l of J(t)^T w_l C(l) J(t + l), both signs of l.
        let mut omega = DMatrix::<f64>::zeros(p, p);
        let c = |l: i64, a: usize, b: usize| -> f64 {
            let w = 1.0 - l.unsigned_abs() as f64 / (lags + 1) as f64;
            if l >= 0 {
                w * noise[l as usize][a * s + b]
            } else {
                w * noise[(-l) as usize][b * s + a]
            }
        };
        for t in 0..m as i64 {
            for l in -(lags as i64)..=lags as i64 {
                let u = t + l;
                if u < 0 || u >= m as i64 {
                    continue;
                }
                for a in 0..s {
                    for b in 0..s {
                        let w = c(l, a, b);
                        for i in 0..p {
                            for k in 0..p {
                                omega[(i, k)] +=
                                    j[(t as usize * s + a, i)] * w * j[(u as usize * s + b, k)];
                            }
                        }
                    }
                }
            }
        }
        let hinv = (j.transpose() * &j).try_inverse().expect("invertible");
        let want = &hinv * omega * &hinv;
        assert!((&v - &want).norm() < 1e-10 * want.norm(), "{v} vs {want}");
    }
}
