//! Hammer tests (`force` given): the FRFs of every response to the measured force from the
//! hits of the record ([`crate::signal::hammer`]: triggering, force and exponential windows,
//! H1 / H2 / coherence averaged over the hits), and natural frequencies and damping from
//! them.
//!
//! 1. Hits, blocks and windows as [`crate::signal::hammer`] describes (the block from the
//!    record unless `hammer.block_s` is given).
//! 2. **Coherence needs two hits or more.** With one hit `|G_xf|^2 = G_ff G_xx` on every line:
//!    the coherence is 1 by construction and `H2 = H1`, so neither says anything about noise
//!    or nonlinearity. It is then not reported (`None`, with [`COHERENCE_NEEDS`] as the
//!    reason); the hit count is.
//! 3. **Modes from the FRF.** Peaks of the FRF mode indicator `sum_i |H1_i|^2` are picked by
//!    the rule of [`super::peaks`] (the same band, `guide` and thresholds as the spectra). Each
//!    peak's natural frequency and damping come from [`sdof_fit`] of the strongest response's
//!    H1 over the lines within the half-power band (at least two either side, at most half way
//!    to the neighbouring peaks), as receptance, mobility or accelerance after the response's
//!    unit (accelerance when it has none: accelerometers). With an exponential window the
//!    window's added decay is taken off ([`correct_exponential_damping`]); the values
//!    measured through the window are kept beside the corrected ones.

use realfft::num_complex::Complex64;
use serde::Serialize;

use crate::error::{Error, OptionHint, Result};
use crate::ingest::Unit;
use crate::signal::hammer::{
    HammerFrf, HammerOptions, Hits, correct_exponential_damping, find_hits, hammer_frf, sdof_fit,
};

use super::fdd::SingularValueSpectrum;
use super::options::IdentifyOptions;
use super::peaks::{PeakRule, pick_peaks};
use super::result::FrfAtMode;

/// Why the coherence is not reported with a single hit.
pub const COHERENCE_NEEDS: &str = "coherence needs at least 2 hits: with one hit |G_xf|^2 = \
    G_ff G_xx on every line, so it is 1 by construction (and H2 = H1)";

/// What the FRF is, after the response's unit.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum FrfKind {
    /// Displacement per force.
    Receptance,
    /// Velocity per force.
    Mobility,
    /// Acceleration per force.
    Accelerance,
}

impl FrfKind {
    /// The FRF of a response in `unit`, and whether that was assumed (no unit given).
    pub fn of(unit: &Unit) -> (Self, bool) {
        match unit {
            Unit::MetersPerSecond => (Self::Mobility, false),
            Unit::Other(u) if matches!(u.as_str(), "m" | "mm" | "um") => (Self::Receptance, false),
            Unit::Unknown => (Self::Accelerance, true),
            _ => (Self::Accelerance, false),
        }
    }

    /// The order of time derivative of the response (0 receptance, 2 accelerance).
    pub fn power(self) -> u32 {
        match self {
            Self::Receptance => 0,
            Self::Mobility => 1,
            Self::Accelerance => 2,
        }
    }
}

/// One hit as reported.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct HitReport {
    /// Trigger time from the record's start, s.
    pub time_s: f64,
    /// Peak force above the hit's baseline (force channel unit, N).
    pub peak_force_n: f64,
    /// Pulse length from the trigger, ms.
    pub pulse_ms: f64,
    /// The hit's force baseline removed (force channel unit).
    pub baseline: f64,
    /// Time of a second contact after the force window (a double hit), s.
    pub second_contact_s: Option<f64>,
}

/// A mode from the FRF.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FrfMode {
    /// Natural frequency, Hz (the exponential window's decay removed, if any).
    pub frequency_hz: f64,
    /// Damping ratio (the exponential window's decay removed, if any).
    pub damping_ratio: f64,
    /// Frequency as measured through the exponential window, Hz.
    pub measured_frequency_hz: f64,
    /// Damping ratio as measured through the exponential window.
    pub measured_damping_ratio: f64,
    /// Whether the exponential-window correction was applied.
    pub exponential_window_corrected: bool,
    /// The response whose H1 was fitted (the largest |H1| at the peak).
    pub channel: String,
    /// Frequency of the peak line of the mode indicator, Hz.
    pub peak_frequency_hz: f64,
    /// Lines fitted, first and last frequency, Hz.
    pub fit_band_hz: (f64, f64),
    /// FRF values of every response at the peak line.
    pub frf: Vec<FrfAtMode>,
}

/// The hammer-test analysis of a record.
#[derive(Debug, Clone, PartialEq)]
pub struct HammerAnalysis {
    /// Options used.
    pub options: HammerOptions,
    /// The hits found and the block.
    pub hits: Hits,
    /// Sample rate of the analysed signals, Hz.
    pub sample_rate_hz: f64,
    /// Each hit as reported.
    pub hit_reports: Vec<HitReport>,
    /// How the block length was chosen.
    pub block_rule: String,
    /// H1, H2, coherence.
    pub frf: HammerFrf,
    /// Why there is no coherence (one hit), if there is none.
    pub coherence_note: Option<String>,
    /// What the FRF is.
    pub kind: FrfKind,
    /// Whether `kind` was assumed (responses without a unit).
    pub kind_assumed: bool,
    /// Modes from the FRF, sorted by frequency.
    pub modes: Vec<FrfMode>,
}

impl HammerAnalysis {
    /// Block length, s.
    pub fn block_s(&self) -> f64 {
        self.hits.block_len as f64 / self.sample_rate_hz
    }

    /// FRF values of every response at the line nearest `frequency_hz`.
    pub fn at(&self, names: &[String], frequency_hz: f64) -> Vec<FrfAtMode> {
        let df = self.frf.frequencies_hz.get(1).copied().unwrap_or(1.0);
        let last = self.frf.frequencies_hz.len().saturating_sub(1);
        let line = ((frequency_hz / df).round().max(0.0) as usize).min(last);
        frf_at_line(&self.frf, names, line)
    }
}

fn frf_at_line(frf: &HammerFrf, names: &[String], line: usize) -> Vec<FrfAtMode> {
    names
        .iter()
        .enumerate()
        .map(|(r, c)| FrfAtMode {
            channel: c.clone(),
            h1_magnitude: frf.h1[r][line].norm(),
            h1_phase_deg: frf.h1[r][line].arg().to_degrees(),
            h2_magnitude: frf.h2[r][line].norm(),
            coherence: frf.coherence.as_ref().map(|c| c[r][line]),
        })
        .collect()
}

/// The signals a hammer analysis reads.
pub struct HammerInput<'a> {
    /// The force.
    pub force: &'a [f64],
    /// The responses.
    pub responses: &'a [&'a [f64]],
    /// Their names.
    pub names: &'a [String],
    /// Their (common) unit.
    pub unit: &'a Unit,
    /// Sample rate, Hz.
    pub fs: f64,
    /// Band of interest, Hz.
    pub band: (f64, f64),
}

/// Steps 1-3 of the module docs.
pub fn hammer_analysis(
    input: &HammerInput<'_>,
    options: &IdentifyOptions,
    warnings: &mut Vec<String>,
) -> Result<HammerAnalysis> {
    let h = &options.hammer;
    let fs = input.fs;
    let hits = find_hits(input.force, fs, h)?;
    if hits.hits.is_empty() {
        return Err(Error::parameter(
            "force",
            format!(
                "no hit on the force channel `{}` whose block fits in the record ({} trigger(s) \
                 at {} of the largest force, block {:.3} s)",
                options.force.as_deref().unwrap_or("?"),
                hits.dropped,
                h.trigger_fraction,
                hits.block_len as f64 / fs
            ),
        )
        .with_hints(vec![OptionHint::set(
            "hammer.block_s",
            "S",
            "sets a block short enough to fit after the last hit",
        )]));
    }
    if hits.dropped > 0 {
        warnings.push(format!(
            "hammer: {} hit(s) dropped, their {:.3} s block runs past the end of the record",
            hits.dropped,
            hits.block_len as f64 / fs
        ));
    }
    let hit_reports: Vec<HitReport> = hits
        .hits
        .iter()
        .map(|hit| HitReport {
            time_s: hit.trigger as f64 / fs,
            peak_force_n: hit.peak,
            pulse_ms: 1000.0 * (hit.pulse_end - hit.trigger) as f64 / fs,
            baseline: hit.baseline,
            second_contact_s: hit.second_contact.map(|k| k as f64 / fs),
        })
        .collect();
    for (hit, rep) in hits.hits.iter().zip(&hit_reports) {
        if let Some(t) = rep.second_contact_s {
            warnings.push(format!(
                "hammer: the hit at {:.3} s has a second contact at {t:.3} s (a double hit); \
                 the force window keeps only the first pulse, so the FRF of that block is biased",
                hit.trigger as f64 / fs
            ));
        }
    }
    let block_s = hits.block_len as f64 / fs;
    let block_rule = if hits.block_from_record {
        if hits.hits.len() + hits.dropped > 1 {
            format!("the shortest spacing between consecutive hits: {block_s:.4} s")
        } else {
            format!("one hit: from its block start to the record's end: {block_s:.4} s")
        }
    } else {
        format!("hammer.block_s: {block_s:.4} s")
    };
    let frf = hammer_frf(input.force, input.responses, fs, &hits, h)?;
    let coherence_note = frf
        .coherence
        .is_none()
        .then(|| format!("{COHERENCE_NEEDS}; this record has {} hit", hits.hits.len()));
    let (kind, kind_assumed) = FrfKind::of(input.unit);
    let modes = frf_modes(&frf, input, options, kind, warnings);
    Ok(HammerAnalysis {
        options: h.clone(),
        hits,
        sample_rate_hz: fs,
        hit_reports,
        block_rule,
        frf,
        coherence_note,
        kind,
        kind_assumed,
        modes,
    })
}

/// Step 3: modes from the FRF mode indicator.
fn frf_modes(
    frf: &HammerFrf,
    input: &HammerInput<'_>,
    options: &IdentifyOptions,
    kind: FrfKind,
    warnings: &mut Vec<String>,
) -> Vec<FrfMode> {
    let lines = frf.frequencies_hz.len();
    let df = frf.frequencies_hz.get(1).copied().unwrap_or(1.0);
    let indicator: Vec<f64> = (0..lines)
        .map(|k| frf.h1.iter().map(|h| h[k].norm_sqr()).sum())
        .collect();
    let n = input.names.len();
    let mif = SingularValueSpectrum {
        frequencies_hz: frf.frequencies_hz.clone(),
        channels: 1,
        values: indicator.clone(),
        first_vectors: vec![Complex64::new(1.0, 0.0); lines],
    };
    let lo = ((input.band.0 / df).ceil() as usize).max(1);
    let hi = ((input.band.1 / df).floor() as usize).min(lines.saturating_sub(2));
    if hi < lo + 4 {
        warnings.push(format!(
            "hammer: the band {:.3}-{:.3} Hz holds fewer than 5 FRF lines of {df:.4} Hz; no \
             modes from the FRF",
            input.band.0, input.band.1
        ));
        return Vec::new();
    }
    // An FRF has no noise floor to follow: the running median spans 40 lines at least, so
    // that a well-damped mode's bell (51 Hz at 2 %: 2 Hz wide) does not raise its own floor.
    let rule = PeakRule {
        floor_half_width_hz: options.peak_rule.floor_half_width_hz.max(40.0 * df),
        ..options.peak_rule.clone()
    };
    let picking = pick_peaks(&mif, lo, hi, &options.guide, &rule);
    warnings.extend(picking.warnings.iter().map(|w| format!("hammer FRF: {w}")));
    let peaks: Vec<usize> = picking.peaks.iter().map(|p| p.line).collect();
    let mut modes = Vec::new();
    for (i, &k) in peaks.iter().enumerate() {
        let left = if i > 0 { (peaks[i - 1] + k) / 2 + 1 } else { 1 };
        let right = peaks.get(i + 1).map_or(lines - 1, |&next| (k + next) / 2);
        let half = indicator[k] / 2.0;
        let (mut a, mut b) = (k, k);
        while a > left && indicator[a - 1] >= half {
            a -= 1;
        }
        while b < right && indicator[b + 1] >= half {
            b += 1;
        }
        let (a, b) = (
            a.min(k.saturating_sub(2)).max(left),
            (b.max(k + 2)).min(right),
        );
        let strongest = (0..n)
            .max_by(|&x, &y| frf.h1[x][k].norm().total_cmp(&frf.h1[y][k].norm()))
            .unwrap_or(0);
        let Some((fm, zm)) = sdof_fit(&frf.h1[strongest], &frf.frequencies_hz, a..=b, kind.power())
        else {
            warnings.push(format!(
                "hammer: the FRF peak at {:.3} Hz has no single-mode fit (negative stiffness or \
                 mass); not reported",
                k as f64 * df
            ));
            continue;
        };
        let (f, z) = match options.hammer.exponential_tau_s {
            Some(tau) => correct_exponential_damping(fm, zm, tau),
            None => (fm, zm),
        };
        if z <= 0.0 {
            warnings.push(format!(
                "hammer: the FRF mode at {f:.3} Hz has a damping ratio of {z:.5} (measured \
                 {zm:.5}{}): the mode's own damping is below what this block resolves",
                options
                    .hammer
                    .exponential_tau_s
                    .map_or(String::new(), |tau| format!(
                        " through the exponential window, which adds {:.5}",
                        1.0 / (tau * std::f64::consts::TAU * fm)
                    ))
            ));
        }
        modes.push(FrfMode {
            frequency_hz: f,
            damping_ratio: z,
            measured_frequency_hz: fm,
            measured_damping_ratio: zm,
            exponential_window_corrected: options.hammer.exponential_tau_s.is_some(),
            channel: input.names[strongest].clone(),
            peak_frequency_hz: k as f64 * df,
            fit_band_hz: (a as f64 * df, b as f64 * df),
            frf: frf_at_line(frf, input.names, k),
        });
    }
    modes
}
