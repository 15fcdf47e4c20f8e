//! Checks of the recorded values before they are analysed, so that nothing downstream receives
//! a value it cannot square, sum, plot or invert, and so that what would quietly spoil the
//! result is named:
//!
//! - **Unanalysable values** (an error, exit 2): a non-finite sample, or one beyond
//!   [`MAX_ANALYSABLE_ABS`] whose square summed over a record overflows `f64` (a logger's
//!   overload value such as `1.7e308`), and a sample rate outside [`SAMPLE_RATE_RANGE_HZ`].
//! - **Outliers** (a warning naming channel, sample and time): a sample more than
//!   [`OUTLIER_ROBUST_RATIO`] robust standard deviations (`1.4826 x` the median absolute
//!   deviation) from the channel's median. One such spike spreads over every line of the
//!   spectra and can hide every mode.
//! - **Offset and drift** (a warning): a mean more than 1000 times the vibration RMS (the
//!   record's resolution is spent on the offset), or a linear drift whose RMS after mean
//!   removal exceeds half the vibration RMS (it leaks into the lowest lines; `--detrend
//!   linear` or `--highpass-hz` removes it).
//! - **Duplicated channels** (a warning): two channels with correlation above 0.9999 (a
//!   logger channel recorded twice, or two names for one sensor), from the Welch matrix.
//! - **Scale disparity**: response RMS values more than [`SCALE_DISPARITY`] apart (one
//!   channel in mm/s^2, another in g, unconverted). The SVD, SSI and MPC then work on the
//!   channels divided by their RMS, so that the loud channel does not decide the shapes
//!   alone; shapes are scaled back.

use serde::Serialize;

use crate::error::{Error, Location, Result};

/// Largest absolute sample value that can be analysed: its square times 1e8 samples stays
/// below `f64::MAX` (1.8e308).
pub const MAX_ANALYSABLE_ABS: f64 = 1e150;

/// Sample rates accepted, Hz.
pub const SAMPLE_RATE_RANGE_HZ: (f64, f64) = (1e-3, 1e7);

/// A sample this many robust standard deviations from the median is an outlier.
pub const OUTLIER_ROBUST_RATIO: f64 = 1e4;

/// Channel RMS values further apart than this ratio are normalised for SVD, SSI and MPC.
pub const SCALE_DISPARITY: f64 = 10.0;

/// One outlying sample.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Outlier {
    /// Channel.
    pub channel: String,
    /// Sample index (0 = first sample).
    pub sample: usize,
    /// Time from the record's first sample, s.
    pub time_s: f64,
    /// The value.
    pub value: f64,
    /// Its distance from the median in robust standard deviations.
    pub robust_ratio: f64,
}

/// A strong offset or drift.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct OffsetDrift {
    /// Channel.
    pub channel: String,
    /// Mean of the record.
    pub mean: f64,
    /// Slope of a least-squares line, units per s.
    pub drift_per_s: f64,
    /// RMS after removing the line (the vibration).
    pub vibration_rms: f64,
}

/// What the checks found (`input.checks` in `modes.json`).
#[derive(Debug, Clone, PartialEq, Default, Serialize)]
pub struct InputReport {
    /// RMS of each analysed response channel (after preprocessing).
    pub channel_rms: Vec<f64>,
    /// Largest over smallest RMS.
    pub scale_disparity: f64,
    /// Whether SVD, SSI and MPC used the channels divided by their RMS.
    pub normalised: bool,
    /// Pairs of channels that are (nearly) the same signal.
    pub duplicate_channels: Vec<(String, String)>,
    /// The worst outlier of each channel that has one.
    pub outliers: Vec<Outlier>,
    /// Channels with a strong offset or drift.
    pub offsets: Vec<OffsetDrift>,
    /// Unit conversions applied (e.g. velocity differentiated to acceleration).
    pub conversions: Vec<String>,
}

impl InputReport {
    /// Records how far the channels' RMS (already in `channel_rms`) differ, and returns the
    /// per-channel scales the spectra are divided by when they differ too much (see
    /// [`crate::identify::pipeline`]).
    pub fn set_scale_disparity(&mut self) -> Option<Vec<f64>> {
        let (disparity, scales) = super::pipeline::disparity_scales(&self.channel_rms);
        self.scale_disparity = disparity;
        self.normalised = scales.is_some();
        scales
    }
}

/// Errors for a sample rate outside [`SAMPLE_RATE_RANGE_HZ`].
pub fn check_sample_rate(fs: f64, source: &std::path::Path) -> Result<()> {
    let (lo, hi) = SAMPLE_RATE_RANGE_HZ;
    if !(fs.is_finite() && fs >= lo && fs <= hi) {
        return Err(Error::input(
            Location::file(source),
            format!(
                "sample rate {fs:e} Hz is outside the range identify analyses ({lo:e} to {hi:e} \
                 Hz); check `sample_rate_hz` or the time column's unit"
            ),
        ));
    }
    Ok(())
}

/// Errors for the first non-finite or unanalysable sample of any channel.
pub fn check_values(
    names: &[String],
    channels: &[&[f64]],
    fs: f64,
    source: &std::path::Path,
) -> Result<()> {
    check_values_from(names, channels, 0, fs, source)
}

/// [`check_values`] for a block whose first sample is sample `first` of the record.
pub fn check_values_from(
    names: &[String],
    channels: &[&[f64]],
    first: usize,
    fs: f64,
    source: &std::path::Path,
) -> Result<()> {
    for (name, c) in names.iter().zip(channels) {
        if let Some((k, v)) = c
            .iter()
            .enumerate()
            .find(|(_, v)| !(v.is_finite() && v.abs() <= MAX_ANALYSABLE_ABS))
        {
            return Err(Error::input(
                Location::file(source).column(name),
                format!(
                    "sample {} (t = {:.6} s from the first sample) is {v:e}: beyond +-{MAX_ANALYSABLE_ABS:e}, \
                     its square overflows the spectra; a logger overload value? Remove or mask it \
                     (the ingest options `max_abs` / `spikes = mask`, where available)",
                    first + k + 1,
                    (first + k) as f64 / fs
                ),
            ));
        }
    }
    Ok(())
}

/// The worst outlier of a channel, if any (see the module docs).
pub fn find_outlier(name: &str, x: &[f64], fs: f64) -> Option<Outlier> {
    if x.len() < 16 {
        return None;
    }
    let mut v = x.to_vec();
    let mid = v.len() / 2;
    let median = *v.select_nth_unstable_by(mid, f64::total_cmp).1;
    for d in &mut v {
        *d = (*d - median).abs();
    }
    let mad = *v.select_nth_unstable_by(mid, f64::total_cmp).1;
    let scale = 1.4826 * mad;
    if scale.is_nan() || scale <= 0.0 {
        return None;
    }
    let (k, dev) = x
        .iter()
        .map(|s| (s - median).abs())
        .enumerate()
        .max_by(|a, b| a.1.total_cmp(&b.1))?;
    let ratio = dev / scale;
    (ratio > OUTLIER_ROBUST_RATIO).then(|| Outlier {
        channel: name.to_string(),
        sample: k,
        time_s: k as f64 / fs,
        value: x[k],
        robust_ratio: ratio,
    })
}

/// Offset and drift of a raw channel if they are strong enough to matter (module docs).
pub fn find_offset_drift(name: &str, x: &[f64], fs: f64) -> Option<OffsetDrift> {
    let n = x.len();
    if n < 16 {
        return None;
    }
    let nf = n as f64;
    let mean = x.iter().sum::<f64>() / nf;
    let tm = (nf - 1.0) / 2.0;
    let (mut sxy, mut sxx) = (0.0, 0.0);
    for (k, v) in x.iter().enumerate() {
        let t = k as f64 - tm;
        sxy += t * (v - mean);
        sxx += t * t;
    }
    let slope = sxy / sxx; // per sample
    let rms = (x
        .iter()
        .enumerate()
        .map(|(k, v)| (v - mean - slope * (k as f64 - tm)).powi(2))
        .sum::<f64>()
        / nf)
        .sqrt();
    let drift_rms = slope.abs() * nf / 12f64.sqrt();
    let strong_offset = mean.abs() > 1e3 * rms;
    let strong_drift = drift_rms > 0.5 * rms;
    (rms > 0.0 && (strong_offset || strong_drift)).then(|| OffsetDrift {
        channel: name.to_string(),
        mean,
        drift_per_s: slope * fs,
        vibration_rms: rms,
    })
}

/// Running sums of a raw channel for [`find_offset_drift`] without holding it: sample
/// count, and sums of `x`, `t x`, `x^2` with `x` relative to the first sample.
#[derive(Debug, Clone, Default)]
pub struct DriftSums {
    first: Option<f64>,
    n: f64,
    sx: f64,
    stx: f64,
    sxx: f64,
}

impl DriftSums {
    /// Adds samples.
    pub fn push(&mut self, x: &[f64]) {
        let c = *self.first.get_or_insert(x.first().copied().unwrap_or(0.0));
        for v in x {
            let d = v - c;
            self.sx += d;
            self.stx += self.n * d;
            self.sxx += d * d;
            self.n += 1.0;
        }
    }

    /// The offset and drift if they matter (as [`find_offset_drift`]).
    pub fn finish(&self, name: &str, fs: f64) -> Option<OffsetDrift> {
        let n = self.n;
        if n < 16.0 {
            return None;
        }
        let c = self.first.unwrap_or(0.0);
        let mean_d = self.sx / n;
        let tm = (n - 1.0) / 2.0;
        let stt = n * (n * n - 1.0) / 12.0;
        let sty = self.stx - tm * self.sx;
        let slope = sty / stt;
        let ss_res = (self.sxx - n * mean_d * mean_d - slope * sty).max(0.0);
        let rms = (ss_res / n).sqrt();
        let mean = c + mean_d;
        let drift_rms = slope.abs() * n / 12f64.sqrt();
        (rms > 0.0 && (mean.abs() > 1e3 * rms || drift_rms > 0.5 * rms)).then(|| OffsetDrift {
            channel: name.to_string(),
            mean,
            drift_per_s: slope * fs,
            vibration_rms: rms,
        })
    }
}

/// Pairs of channels whose correlation coefficient exceeds 0.9999, from the Welch matrix:
/// `sum_k Re G_ab / sqrt(sum_k G_aa sum_k G_bb)` is the correlation coefficient of the
/// windowed, mean-free segments (1 for a channel and a scaled copy of it).
pub fn spectral_duplicates(
    names: &[String],
    g: &crate::signal::SpectralMatrix,
) -> Vec<(String, String)> {
    let m = g.channels;
    let mut sums = vec![0.0; m * m];
    for k in 0..g.lines() {
        for (s, v) in sums.iter_mut().zip(g.matrix(k)) {
            *s += v.re;
        }
    }
    let mut out = Vec::new();
    for a in 0..m {
        for b in a + 1..m {
            let d = (sums[a * m + a] * sums[b * m + b]).sqrt();
            if d > 0.0 && (sums[a * m + b] / d).abs() > 0.9999 {
                out.push((names[a].clone(), names[b].clone()));
            }
        }
    }
    out
}

/// RMS of each channel.
pub fn channel_rms(channels: &[&[f64]]) -> Vec<f64> {
    channels
        .iter()
        .map(|c| (c.iter().map(|v| v * v).sum::<f64>() / c.len().max(1) as f64).sqrt())
        .collect()
}

/// The warnings the report carries for what the checks found.
pub fn warnings(report: &InputReport, detrend_linear: bool) -> Vec<String> {
    let mut w = Vec::new();
    for o in &report.outliers {
        w.push(format!(
            "channel `{}`: sample {} (t = {:.3} s) is {:e}, {:.0e} robust standard deviations \
             from the channel's median: an outlier (spike, logger overload?) that spreads over \
             every spectral line; remove or mask it",
            o.channel,
            o.sample + 1,
            o.time_s,
            o.value,
            o.robust_ratio
        ));
    }
    for d in &report.offsets {
        if d.mean.abs() > 1e3 * d.vibration_rms {
            w.push(format!(
                "channel `{}` has an offset of {:.4e} ({:.0e} times its vibration RMS {:.3e}); \
                 the record's digits are spent on the offset",
                d.channel,
                d.mean,
                d.mean.abs() / d.vibration_rms,
                d.vibration_rms
            ));
        }
        if !detrend_linear && d.drift_per_s.abs() > 0.0 {
            w.push(format!(
                "channel `{}` drifts by {:.3e} per s; after mean removal the drift is comparable \
                 to the vibration (RMS {:.3e}) and hides the lowest modes: use `preprocess.detrend = linear` \
                 or `preprocess.highpass_hz`",
                d.channel, d.drift_per_s, d.vibration_rms
            ));
        }
    }
    for (a, b) in &report.duplicate_channels {
        w.push(format!(
            "channels `{a}` and `{b}` are the same signal (correlation above 0.9999): a \
             duplicated channel adds nothing and makes the spectral matrix singular"
        ));
    }
    if report.normalised {
        w.push(format!(
            "the response channels' RMS values differ by a factor of {:.3e}; SVD, SSI and MPC \
             use the channels divided by their RMS (check the units)",
            report.scale_disparity
        ));
    }
    w
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unanalysable_values_and_rates_are_errors_naming_the_place() {
        let src = std::path::Path::new("x.csv");
        let names = vec!["a".to_string(), "b".to_string()];
        let a = vec![0.0, 1.0, 2.0];
        let b = vec![0.0, 1.7e308, 2.0];
        let e = check_values(&names, &[&a, &b], 10.0, src).unwrap_err();
        let msg = e.to_string();
        assert!(
            msg.contains("column b") && msg.contains("sample 2") && msg.contains("1.7e308"),
            "{msg}"
        );
        assert_eq!(e.exit_code(), 2);
        let c = vec![0.0, f64::NAN, 2.0];
        assert!(check_values(&names, &[&a, &c], 10.0, src).is_err());
        assert!(check_values(&names, &[&a, &a], 10.0, src).is_ok());
        let e = check_sample_rate(1e300, src).unwrap_err().to_string();
        assert!(e.contains("1e300") && e.contains("`sample_rate_hz`"), "{e}");
        assert!(check_sample_rate(128.0, src).is_ok());
    }

    #[test]
    fn spike_offset_drift_and_duplicates_are_found() {
        let n = 1000;
        let x: Vec<f64> = (0..n).map(|k| (0.37 * k as f64).sin()).collect();
        let mut spiked = x.clone();
        spiked[400] = 1e9;
        let o = find_outlier("s2", &spiked, 100.0).unwrap();
        assert_eq!((o.sample, o.time_s), (400, 4.0));
        assert!(find_outlier("s1", &x, 100.0).is_none());
        let offset: Vec<f64> = x
            .iter()
            .enumerate()
            .map(|(k, v)| 1000.0 + 0.01 * k as f64 + v)
            .collect();
        let d = find_offset_drift("s3", &offset, 100.0).unwrap();
        assert!((d.drift_per_s - 1.0).abs() < 0.01, "{d:?}");
        assert!(find_offset_drift("s1", &x, 100.0).is_none());
        let mut sums = DriftSums::default();
        for chunk in offset.chunks(77) {
            sums.push(chunk);
        }
        let streamed = sums.finish("s3", 100.0).unwrap();
        assert!((streamed.drift_per_s - d.drift_per_s).abs() < 1e-9);
        assert!((streamed.mean - d.mean).abs() < 1e-9);
        assert!((streamed.vibration_rms / d.vibration_rms - 1.0).abs() < 1e-6);
        let names: Vec<String> = ["a", "b", "c"].iter().map(|s| s.to_string()).collect();
        let twice: Vec<f64> = x.iter().map(|v| 2.0 * v + 1.0).collect();
        let other = crate::signal::welch::tests::gaussian_noise(n, 1.0, 5);
        let g = crate::signal::welch_csd(
            &[&x, &twice, &other],
            100.0,
            &crate::signal::WelchOptions::new(128),
        )
        .unwrap();
        assert_eq!(
            spectral_duplicates(&names, &g),
            vec![("a".to_string(), "b".to_string())]
        );
    }
}
