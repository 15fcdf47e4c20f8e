//! Decimation: anti-alias low-pass filtering, then keeping every `factor`-th sample.
//!
//! The anti-alias filter is an order-8 Butterworth low-pass at 0.8 times the new Nyquist
//! frequency, applied forward and backward (zero phase, 16th-order magnitude roll-off), the
//! same corner SciPy's `decimate` uses for its Chebyshev filter. Content between 0.8 and
//! 1.0 times the new Nyquist frequency is attenuated but present; do not analyse it.

use crate::error::{Error, Result};

use super::butterworth::{FilterBand, butterworth};

/// Fraction of the new Nyquist frequency at which the anti-alias filter has its -3 dB point.
pub const ANTI_ALIAS_FRACTION: f64 = 0.8;

/// Decimates `x`, sampled at `sample_rate_hz`, by `factor` (1 returns a copy).
pub fn decimate(x: &[f64], factor: usize, sample_rate_hz: f64) -> Result<Vec<f64>> {
    if factor == 0 {
        return Err(Error::parameter(
            "decimate",
            "the factor must be at least 1",
        ));
    }
    if factor == 1 {
        return Ok(x.to_vec());
    }
    if x.len() < 4 * factor {
        return Err(Error::parameter(
            "decimate",
            format!(
                "a factor of {factor} leaves fewer than 4 samples of the {} there are",
                x.len()
            ),
        ));
    }
    let cutoff = ANTI_ALIAS_FRACTION * sample_rate_hz / (2.0 * factor as f64);
    let lp = butterworth(8, FilterBand::LowPass { cutoff_hz: cutoff }, sample_rate_hz)?;
    let y = lp.filtfilt(x);
    Ok(y.into_iter().step_by(factor).collect())
}

/// [`decimate`] of several equally long channels (filtered in lockstep).
pub fn decimate_many(
    channels: &[&[f64]],
    factor: usize,
    sample_rate_hz: f64,
) -> Result<Vec<Vec<f64>>> {
    let Some(first) = channels.first() else {
        return Ok(Vec::new());
    };
    if factor <= 1 || first.len() < 4 * factor {
        return channels
            .iter()
            .map(|c| decimate(c, factor, sample_rate_hz))
            .collect();
    }
    let cutoff = ANTI_ALIAS_FRACTION * sample_rate_hz / (2.0 * factor as f64);
    let lp = butterworth(8, FilterBand::LowPass { cutoff_hz: cutoff }, sample_rate_hz)?;
    Ok(lp
        .filtfilt_many(channels)
        .into_iter()
        .map(|y| y.into_iter().step_by(factor).collect())
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    #[test]
    fn keeps_low_frequencies_and_removes_what_would_alias() {
        let fs = 128.0;
        let n = 128 * 20;
        let keep = |t: f64| (2.0 * PI * 2.0 * t).sin();
        // 28 Hz would alias to 4 Hz after decimating by 4 (new Nyquist 16 Hz).
        let x: Vec<f64> = (0..n)
            .map(|k| {
                let t = k as f64 / fs;
                keep(t) + (2.0 * PI * 28.0 * t).sin()
            })
            .collect();
        let y = decimate(&x, 4, fs).unwrap();
        assert_eq!(y.len(), n / 4);
        let err = y
            .iter()
            .enumerate()
            .skip(20)
            .take(y.len() - 40)
            .map(|(k, v)| (v - keep(k as f64 * 4.0 / fs)).abs())
            .fold(0.0, f64::max);
        assert!(err < 1e-3, "{err}");
        assert!(decimate(&x, 0, fs).is_err());
        assert!(decimate(&x[..10], 4, fs).is_err());
    }
}
