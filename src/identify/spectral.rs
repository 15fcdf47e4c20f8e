//! Steps 2-3 of the identification: the Welch spectral matrix (segment length chosen from
//! the record), the band of interest, FDD singular values and peak picking.
//!
//! # The default Welch segment
//!
//! Enhanced FDD needs the lowest mode's resonance to span several spectral lines, and a
//! Welch estimate needs averages. The default segment is the power of two (in samples)
//! nearest to
//!
//! ```text
//! min(record / 4, max(16 s, 200 / f_low))
//! ```
//!
//! where `f_low` is the lowest frequency of interest: the lower edge of `--band` if one was
//! given, else the lowest peak picked in a first pass with 16 s segments (in memory; a
//! streamed record, which cannot be read a third time, keeps the 16 s first pass unless
//! `--band` gives `f_low`). 200 periods of the lowest mode put its half-power bandwidth
//! `2 zeta f` on `400 zeta` lines: 4 lines at 1 % damping, 8 at 2 %. `record / 4` keeps at
//! least 7 segments at 50 % overlap. On the shipped 60 s Enterprise record the rule gives the
//! same 16 s as before (0.0625 Hz lines); on a 20-minute record of modes from 0.18 Hz it gives
//! 341 s instead of 16 s.

use std::path::Path;

use crate::error::{Error, Result};
use crate::signal::{SpectralMatrix, WelchOptions};

use super::fdd::{SingularValueSpectrum, singular_value_spectrum};
use super::options::IdentifyOptions;
use super::peaks::{Peak, pick_peaks};

/// Periods of the lowest mode of interest a default segment holds (see the module docs).
pub const SEGMENT_PERIODS: f64 = 200.0;

/// The first-pass segment cap, s.
pub const FIRST_PASS_SEGMENT_S: f64 = 16.0;

/// The default segment length in samples for `len` samples at `fs` Hz and the lowest
/// frequency of interest `lowest_hz` (module docs).
pub fn default_segment_len(len: usize, fs: f64, lowest_hz: Option<f64>) -> usize {
    let wanted_s = lowest_hz
        .filter(|f| *f > 0.0 && f.is_finite())
        .map_or(FIRST_PASS_SEGMENT_S, |f| {
            (SEGMENT_PERIODS / f).max(FIRST_PASS_SEGMENT_S)
        });
    let target = (len as f64 / 4.0).min(wanted_s * fs).max(16.0);
    let p = target.log2().round().clamp(4.0, 62.0) as u32;
    (1usize << p).min(len.max(16))
}

/// Welch options for `n` analysed samples at `fs` Hz: `--segment-s`, or the default for the
/// lowest frequency of interest `lowest_hz`.
pub(crate) fn welch_options_for(
    options: &IdentifyOptions,
    fs: f64,
    n: usize,
    lowest_hz: Option<f64>,
    source: &Path,
) -> Result<WelchOptions> {
    let segment_len = match options.welch.segment_s {
        Some(s) => {
            let len = (s * fs).round();
            if !(s.is_finite() && len >= 8.0) {
                return Err(Error::parameter(
                    "welch.segment_s",
                    format!("must give at least 8 samples at {fs} Hz, got {s} s"),
                ));
            }
            if len > n as f64 {
                return Err(Error::parameter(
                    "welch.segment_s",
                    format!(
                        "{s} s is longer than the analysed record ({:.3} s)",
                        n as f64 / fs
                    ),
                ));
            }
            len as usize
        }
        None => default_segment_len(n, fs, lowest_hz),
    };
    if segment_len < 8 || segment_len > n {
        return Err(Error::input(
            crate::error::Location::file(source),
            format!("the record ({n} samples after preprocessing) is too short for spectra"),
        ));
    }
    let welch = WelchOptions {
        segment_len,
        overlap: options.welch.overlap,
        window: options.welch.window,
        remove_segment_mean: true,
    };
    if !(0.0..=0.95).contains(&welch.overlap) {
        return Err(Error::parameter(
            "welch.overlap",
            format!(
                "must be a fraction between 0 and 0.95, got {}",
                welch.overlap
            ),
        ));
    }
    Ok(welch)
}

/// The lowest frequency of interest given by the options (the band's lower edge), if any.
pub(crate) fn lowest_of_interest(options: &IdentifyOptions) -> Option<f64> {
    options.band_hz.map(|b| b.0).filter(|f| *f > 0.0)
}

/// How the segment was chosen, for the report.
pub(crate) fn segment_rule_text(
    options: &IdentifyOptions,
    welch: &WelchOptions,
    fs: f64,
    lowest_hz: Option<f64>,
) -> String {
    let seg = welch.segment_len as f64 / fs;
    match (options.welch.segment_s, lowest_hz) {
        (Some(_), _) => format!("`welch.segment_s`: {seg:.4} s"),
        (None, Some(f)) => format!(
            "power of two nearest min(record / 4, max(16 s, 200 / f_low)) with f_low = {f:.4} Hz: {seg:.4} s"
        ),
        (None, None) => format!("power of two nearest min(record / 4, 16 s): {seg:.4} s"),
    }
}

/// Steps 2-3 from the Welch matrix: band, FDD singular values and peaks.
#[derive(Debug, Clone)]
pub(crate) struct SpectralStage {
    pub(crate) spectra: SpectralMatrix,
    pub(crate) band: (f64, f64),
    pub(crate) lo_line: usize,
    pub(crate) hi_line: usize,
    /// Singular values of the spectral matrix, of the channels divided by `scales` when
    /// those are given.
    pub(crate) sv: SingularValueSpectrum,
    /// RMS of each channel when the SVD was normalised ([`super::checks::SCALE_DISPARITY`]).
    pub(crate) scales: Option<Vec<f64>>,
    pub(crate) floor_log10: Vec<f64>,
    pub(crate) peaks: Vec<Peak>,
}

/// The band of interest: `--band` checked against the Nyquist frequency, or the default from
/// 2 lines above DC to 0.8 x Nyquist.
fn band_of_interest(
    options: &IdentifyOptions,
    nyquist: f64,
    df: f64,
    warnings: &mut Vec<String>,
) -> Result<(f64, f64)> {
    match options.band_hz {
        Some((lo, hi)) => {
            if !(lo.is_finite() && hi.is_finite() && lo >= 0.0 && hi > lo) {
                return Err(Error::parameter(
                    "band_hz",
                    format!("expected LO:HI in Hz with 0 <= LO < HI, got {lo}:{hi}"),
                ));
            }
            if lo >= nyquist {
                return Err(Error::parameter(
                    "band_hz",
                    format!(
                        "the band {lo}:{hi} Hz lies above the Nyquist frequency {nyquist} Hz \
                         of the analysed signals"
                    ),
                ));
            }
            if hi > nyquist {
                warnings.push(format!(
                    "the band's upper edge {hi} Hz is above the Nyquist frequency; using {nyquist} Hz"
                ));
            }
            Ok((lo, hi.min(nyquist)))
        }
        None => Ok((2.0 * df, 0.8 * nyquist)),
    }
}

/// `g` with channel `i` divided by `scales[i]`.
fn normalised(g: &SpectralMatrix, scales: &[f64]) -> SpectralMatrix {
    let m = g.channels;
    let mut out = g.clone();
    for (k, v) in out.values.iter_mut().enumerate() {
        let (i, j) = ((k / m) % m, k % m);
        *v /= scales[i] * scales[j];
    }
    out
}

/// The responses' spectra (with a force, channel 0 of `full` is left out), band, FDD and peak picking on the Welch matrix
/// of `n` samples at `fs` Hz; the SVD runs on channels divided by `scales` if given.
pub(crate) fn spectral_stage(
    full: SpectralMatrix,
    has_force: bool,
    n: usize,
    scales: Option<Vec<f64>>,
    options: &IdentifyOptions,
    warnings: &mut Vec<String>,
) -> Result<SpectralStage> {
    let fs = full.sample_rate_hz;
    // The force's own spectra are not used: the FRFs come from the hits (super::hammer).
    let spectra = if has_force {
        let responses: Vec<usize> = (1..full.channels).collect();
        submatrix(&full, &responses)
    } else {
        full
    };
    let df = spectra.resolution_hz();
    let band = band_of_interest(options, fs / 2.0, df, warnings)?;
    let lo_line = ((band.0 / df).ceil() as usize).max(1);
    let hi_line = ((band.1 / df).floor() as usize).min(spectra.lines() - 2);
    if hi_line < lo_line + 4 {
        return Err(Error::parameter(
            "band_hz",
            format!(
                "the band {}:{} Hz holds fewer than 5 spectral lines of {df:.4} Hz; widen it or \
                 use longer segments (`welch.segment_s`)",
                band.0, band.1
            ),
        ));
    }
    let sv = match &scales {
        Some(s) => singular_value_spectrum(&normalised(&spectra, s)),
        None => singular_value_spectrum(&spectra),
    };
    let picking = pick_peaks(&sv, lo_line, hi_line, &options.guide, &options.peak_rule);
    warnings.extend(picking.warnings.iter().cloned());
    let peaks = picking.peaks.clone();
    if peaks.is_empty() {
        warnings.push(format!(
            "no spectral peak in {:.3}-{:.3} Hz passes the peak rule",
            band.0, band.1
        ));
    }
    let duration = n as f64 / fs;
    if let Some(p) = peaks.first()
        && duration * p.frequency_hz < 20.0
    {
        warnings.push(format!(
            "the record holds only {:.1} periods of the lowest mode ({:.3} Hz); estimates \
             will be uncertain",
            duration * p.frequency_hz,
            p.frequency_hz
        ));
    }
    Ok(SpectralStage {
        spectra,
        band,
        lo_line,
        hi_line,
        sv,
        scales,
        floor_log10: picking.floor_log10,
        peaks,
    })
}

/// The spectral matrix restricted to `channels`.
fn submatrix(g: &SpectralMatrix, channels: &[usize]) -> SpectralMatrix {
    let m = channels.len();
    let mut values = Vec::with_capacity(g.lines() * m * m);
    for k in 0..g.lines() {
        for &i in channels {
            for &j in channels {
                values.push(g.get(k, i, j));
            }
        }
    }
    SpectralMatrix {
        frequencies_hz: g.frequencies_hz.clone(),
        channels: m,
        values,
        segments: g.segments,
        sample_rate_hz: g.sample_rate_hz,
        options: g.options.clone(),
    }
}

/// Parabolic interpolation of `log10 s` around its local maximum at `k`.
pub(crate) fn refine_peak(s: &[f64], k: usize, df: f64) -> f64 {
    if k == 0 || k + 1 >= s.len() || s[k - 1] <= 0.0 || s[k + 1] <= 0.0 || s[k] <= 0.0 {
        return k as f64 * df;
    }
    let (a, b, c) = (s[k - 1].log10(), s[k].log10(), s[k + 1].log10());
    let den = a - 2.0 * b + c;
    if den >= 0.0 {
        return k as f64 * df;
    }
    (k as f64 + (0.5 * (a - c) / den).clamp(-0.5, 0.5)) * df
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_segment_follows_the_lowest_mode_and_keeps_averages() {
        // 60 s at 128 Hz: 16 s whatever the lowest mode (record / 4 caps it).
        assert_eq!(default_segment_len(7680, 128.0, None), 2048);
        assert_eq!(default_segment_len(7680, 128.0, Some(0.5)), 2048);
        // 20 minutes at 12 Hz with modes from 0.18 Hz: 200 periods = 1111 s, capped at
        // record / 4 = 300 s, nearest power of two 4096 samples (341 s).
        assert_eq!(default_segment_len(14400, 12.0, Some(0.18)), 4096);
        // Without a low mode the 16 s first pass.
        assert_eq!(default_segment_len(14400, 12.0, None), 256);
        // A high mode needs no long segment: 200 / 50 Hz = 4 s < 16 s.
        assert_eq!(default_segment_len(1 << 20, 1024.0, Some(50.0)), 16384);
    }
}
