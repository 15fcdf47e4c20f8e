//! Automatic selection of modal peaks in the first singular value spectrum.
//!
//! The rule, applied inside the frequency band of interest:
//!
//! 1. Work on `L(f) = log10 s1(f)` (decades), so the rule does not depend on units or gain.
//! 2. The *floor* is a running median of `L` over `+-h` lines, `h = max(8 lines, 1 Hz)`: a
//!    peak occupies few lines, so the median follows the noise and the broad background.
//! 3. Candidates are local maxima of `L`. Each has a *height* above the floor and a
//!    topographic *prominence* (how far it rises above the higher of the two lowest points
//!    between it and the nearest higher line on each side, as in SciPy's `peak_prominences`).
//! 4. A candidate is a mode if height >= 0.5 decade, prominence >= 0.3 decade and it lies
//!    within 4 decades of the band's highest peak.
//! 5. Candidates are taken in order of decreasing prominence; one that lies within 4 lines
//!    (the main-lobe width of a Hann window) of an already picked peak *and* has nearly the
//!    same first singular vector (MAC > 0.8) is the same mode seen twice and is dropped.
//!    Close peaks with different shapes are kept, which is how 4.0 and 4.35 Hz come apart.
//!
//! `--modes N` keeps the N most prominent candidates that survive step 5 (thresholds of
//! step 4 relaxed, with a warning for each weak pick); `--freqs f1,f2,..` takes, for each
//! requested frequency, the highest local maximum within `max(3 lines, 5 %)`.
//! Each picked frequency is refined beyond the line spacing by fitting a parabola to `L` at
//! the peak line and its two neighbours.

use serde::Serialize;

use super::fdd::SingularValueSpectrum;
use super::mac::mac;

/// How peak picking is guided.
#[derive(Debug, Clone, PartialEq, Default, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ModeGuide {
    /// Pick every peak that passes the rule.
    #[default]
    Automatic,
    /// Pick this many peaks, the most prominent.
    Count(usize),
    /// Pick the peak nearest each of these frequencies in Hz.
    Frequencies(Vec<f64>),
}

/// Thresholds of the peak rule.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PeakRule {
    /// Least height above the running-median floor, in decades of `s1`.
    pub min_height_decades: f64,
    /// Least topographic prominence, in decades.
    pub min_prominence_decades: f64,
    /// Largest distance below the band's highest peak, in decades.
    pub dynamic_range_decades: f64,
    /// Half-width of the running median in Hz (at least 8 lines are used).
    pub floor_half_width_hz: f64,
    /// Two peaks within this many lines are one mode if their shapes agree.
    pub min_separation_lines: usize,
    /// MAC above which two nearby peaks count as the same mode.
    pub same_mode_mac: f64,
}

impl Default for PeakRule {
    fn default() -> Self {
        Self {
            min_height_decades: 0.5,
            min_prominence_decades: 0.3,
            dynamic_range_decades: 4.0,
            floor_half_width_hz: 1.0,
            min_separation_lines: 4,
            same_mode_mac: 0.8,
        }
    }
}

/// A picked peak.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Peak {
    /// Line index of the local maximum.
    pub line: usize,
    /// Refined frequency in Hz (parabolic interpolation of `log10 s1`).
    pub frequency_hz: f64,
    /// `s1` at the line (unit^2/Hz).
    pub singular_value: f64,
    /// Height above the floor, decades.
    pub height_decades: f64,
    /// Topographic prominence, decades.
    pub prominence_decades: f64,
    /// Whether the peak passed the automatic thresholds.
    pub passes_rule: bool,
}

/// The picks and what the rule saw.
#[derive(Debug, Clone, PartialEq)]
pub struct PeakPicking {
    /// Picked peaks, sorted by frequency.
    pub peaks: Vec<Peak>,
    /// The running-median floor of `log10 s1` on every line (NaN outside the band).
    pub floor_log10: Vec<f64>,
    /// Remarks about the picking (weak peaks, requested frequencies without a peak, ...).
    pub warnings: Vec<String>,
}

struct Candidate {
    line: usize,
    height: f64,
    prominence: f64,
}

/// Picks modal peaks of `sv` between lines `lo..=hi`.
pub fn pick_peaks(
    sv: &SingularValueSpectrum,
    lo: usize,
    hi: usize,
    guide: &ModeGuide,
    rule: &PeakRule,
) -> PeakPicking {
    let lines = sv.lines();
    let hi = hi.min(lines.saturating_sub(1));
    let mut warnings = Vec::new();
    let s1 = sv.singular_value(0);
    let log: Vec<f64> = s1.iter().map(|v| v.max(1e-300).log10()).collect();
    let df = if lines > 1 {
        sv.frequencies_hz[1] - sv.frequencies_hz[0]
    } else {
        1.0
    };
    let h = ((rule.floor_half_width_hz / df).ceil() as usize).max(8);
    let floor = running_median(&log, lo, hi, h);
    let mut candidates = Vec::new();
    if hi >= lo + 2 {
        for k in lo + 1..hi {
            if log[k] > log[k - 1] && log[k] >= log[k + 1] {
                candidates.push(Candidate {
                    line: k,
                    height: log[k] - floor[k],
                    prominence: prominence(&log, k, lo, hi),
                });
            }
        }
    }
    let top = candidates
        .iter()
        .map(|c| log[c.line])
        .fold(f64::NEG_INFINITY, f64::max);
    let passes = |c: &Candidate| {
        c.height >= rule.min_height_decades
            && c.prominence >= rule.min_prominence_decades
            && log[c.line] >= top - rule.dynamic_range_decades
    };
    candidates.sort_by(|a, b| b.prominence.total_cmp(&a.prominence));
    // Step 5: drop a peak that is the same mode as a more prominent nearby one.
    let mut distinct: Vec<&Candidate> = Vec::new();
    for c in &candidates {
        let duplicate = distinct.iter().any(|d| {
            d.line.abs_diff(c.line) <= rule.min_separation_lines
                && mac(sv.first_vector(d.line), sv.first_vector(c.line)) > rule.same_mode_mac
        });
        if !duplicate {
            distinct.push(c);
        }
    }
    let chosen: Vec<&Candidate> = match guide {
        ModeGuide::Automatic => distinct.iter().copied().filter(|c| passes(c)).collect(),
        ModeGuide::Count(n) => {
            let picked: Vec<&Candidate> = distinct.iter().copied().take(*n).collect();
            if picked.len() < *n {
                warnings.push(format!(
                    "asked for {n} modes but the band holds only {} distinct peaks",
                    picked.len()
                ));
            }
            picked
        }
        ModeGuide::Frequencies(targets) => {
            let mut picked: Vec<&Candidate> = Vec::new();
            for &f in targets {
                let tol = (3.0 * df).max(0.05 * f);
                let best = distinct
                    .iter()
                    .copied()
                    .filter(|c| (sv.frequencies_hz[c.line] - f).abs() <= tol)
                    .max_by(|a, b| log[a.line].total_cmp(&log[b.line]));
                match best {
                    Some(c) if !picked.iter().any(|p| p.line == c.line) => picked.push(c),
                    Some(_) => warnings.push(format!(
                        "requested {f} Hz falls on the same peak as another requested frequency"
                    )),
                    None => warnings.push(format!(
                        "no spectral peak within {tol:.3} Hz of the requested {f} Hz"
                    )),
                }
            }
            picked
        }
    };
    let mut peaks: Vec<Peak> = chosen
        .iter()
        .map(|c| {
            let ok = passes(c);
            let f = refine_frequency(&log, c.line, df, sv.frequencies_hz[c.line]);
            if !ok && !matches!(guide, ModeGuide::Automatic) {
                warnings.push(format!(
                    "the peak at {f:.3} Hz is weak (height {:.2}, prominence {:.2} decades)",
                    c.height, c.prominence
                ));
            }
            Peak {
                line: c.line,
                frequency_hz: f,
                singular_value: s1[c.line],
                height_decades: c.height,
                prominence_decades: c.prominence,
                passes_rule: ok,
            }
        })
        .collect();
    peaks.sort_by(|a, b| a.frequency_hz.total_cmp(&b.frequency_hz));
    PeakPicking {
        peaks,
        floor_log10: floor,
        warnings,
    }
}

/// The running median of `log` over `+-h` lines within `lo..=hi` (NaN outside): the floor
/// of step 2. The window is kept sorted as it slides (one value leaves, one enters), which
/// gives the medians of sorting every window afresh.
fn running_median(log: &[f64], lo: usize, hi: usize, h: usize) -> Vec<f64> {
    let mut floor = vec![f64::NAN; log.len()];
    if hi < lo || hi >= log.len() {
        return floor;
    }
    let mut window: Vec<f64> = log[lo..=(lo + h).min(hi)].to_vec();
    window.sort_by(f64::total_cmp);
    for k in lo..=hi {
        if k > lo {
            // The window of k is [max(k - h, lo), min(k + h, hi)].
            if k > lo + h {
                let leaving = log[k - h - 1];
                if let Ok(i) = window.binary_search_by(|v| v.total_cmp(&leaving)) {
                    window.remove(i);
                }
            }
            if k + h <= hi {
                let entering = log[k + h];
                let i = window.partition_point(|v| v.total_cmp(&entering).is_lt());
                window.insert(i, entering);
            }
        }
        floor[k] = window[window.len() / 2];
    }
    floor
}

/// Topographic prominence of the local maximum at `k` within `lo..=hi`.
fn prominence(log: &[f64], k: usize, lo: usize, hi: usize) -> f64 {
    let peak = log[k];
    let mut left_min = peak;
    let mut i = k;
    while i > lo {
        i -= 1;
        if log[i] > peak {
            break;
        }
        left_min = left_min.min(log[i]);
    }
    let mut right_min = peak;
    let mut j = k;
    while j < hi {
        j += 1;
        if log[j] > peak {
            break;
        }
        right_min = right_min.min(log[j]);
    }
    peak - left_min.max(right_min)
}

/// Parabolic interpolation of the peak of `log` around line `k`.
fn refine_frequency(log: &[f64], k: usize, df: f64, f_line: f64) -> f64 {
    if k == 0 || k + 1 >= log.len() {
        return f_line;
    }
    let (a, b, c) = (log[k - 1], log[k], log[k + 1]);
    let den = a - 2.0 * b + c;
    if den >= 0.0 {
        return f_line;
    }
    let delta = (0.5 * (a - c) / den).clamp(-0.5, 0.5);
    f_line + delta * df
}

#[cfg(test)]
mod tests {
    use super::*;
    use realfft::num_complex::Complex64;

    /// A two-channel singular value spectrum with Lorentzian peaks and given shapes.
    fn spectrum(peaks: &[(f64, f64, [f64; 2])], df: f64, lines: usize) -> SingularValueSpectrum {
        let mut values = Vec::new();
        let mut vecs = Vec::new();
        for k in 0..lines {
            let f = k as f64 * df;
            let (mut best, mut shape) = (1e-3, [1.0, 0.0]);
            for &(f0, width, s) in peaks {
                let v = 1.0 / (1.0 + ((f - f0) / width).powi(2));
                if v > best {
                    best = v;
                    shape = s;
                }
            }
            values.extend([best + 1e-3, 1e-3]);
            let n = (shape[0] * shape[0] + shape[1] * shape[1]).sqrt();
            vecs.extend([
                Complex64::new(shape[0] / n, 0.0),
                Complex64::new(shape[1] / n, 0.0),
            ]);
        }
        SingularValueSpectrum {
            frequencies_hz: (0..lines).map(|k| k as f64 * df).collect(),
            channels: 2,
            values,
            first_vectors: vecs,
        }
    }

    #[test]
    fn picks_close_peaks_with_different_shapes_and_refines_them() {
        let df = 0.0625;
        let sv = spectrum(
            &[
                (1.6, 0.03, [1.0, 0.2]),
                (2.2, 0.04, [0.2, 1.0]),
                (4.0, 0.05, [1.0, -1.0]),
                (4.35, 0.05, [1.0, 1.0]),
            ],
            df,
            160,
        );
        let p = pick_peaks(&sv, 2, 150, &ModeGuide::Automatic, &PeakRule::default());
        let f: Vec<f64> = p.peaks.iter().map(|p| p.frequency_hz).collect();
        assert_eq!(f.len(), 4, "{f:?}");
        for (got, want) in f.iter().zip([1.6, 2.2, 4.0, 4.35]) {
            // Lorentzian peaks between lines: parabolic refinement gets well inside a line.
            assert!((got - want).abs() < 0.3 * df, "{got} vs {want}");
        }
        let two = pick_peaks(&sv, 2, 150, &ModeGuide::Count(2), &PeakRule::default());
        assert_eq!(two.peaks.len(), 2);
        let guided = pick_peaks(
            &sv,
            2,
            150,
            &ModeGuide::Frequencies(vec![2.2, 7.0]),
            &PeakRule::default(),
        );
        assert_eq!(guided.peaks.len(), 1);
        assert!((guided.peaks[0].frequency_hz - 2.2).abs() < 0.05);
        assert!(
            guided.warnings.iter().any(|w| w.contains("7 Hz")),
            "{:?}",
            guided.warnings
        );
    }

    #[test]
    fn the_sliding_median_is_the_median_of_each_sorted_window() {
        let mut rng = crate::synth::prng::Xoshiro256PlusPlus::seed_from_u64(11);
        let mut log: Vec<f64> = (0..300)
            .map(|_| ((rng.next_u64() >> 11) % 50) as f64 * 0.1 - 2.0)
            .collect();
        log[40] = -0.0;
        log[41] = 0.0;
        for (lo, hi, h) in [
            (0, 299, 8),
            (5, 250, 16),
            (10, 20, 30),
            (7, 7, 8),
            (3, 40, 1),
        ] {
            let got = running_median(&log, lo, hi, h);
            for k in 0..log.len() {
                if k < lo || k > hi {
                    assert!(got[k].is_nan());
                    continue;
                }
                let mut w = log[k.saturating_sub(h).max(lo)..=(k + h).min(hi)].to_vec();
                w.sort_by(f64::total_cmp);
                assert_eq!(
                    got[k].to_bits(),
                    w[w.len() / 2].to_bits(),
                    "{lo} {hi} {h} {k}"
                );
            }
        }
    }

    #[test]
    fn a_flat_spectrum_has_no_modes() {
        let sv = spectrum(&[], 0.1, 100);
        let p = pick_peaks(&sv, 1, 98, &ModeGuide::Automatic, &PeakRule::default());
        assert!(p.peaks.is_empty());
    }
}
