//! Impact-hammer tests: hits found on the force channel, force and exponential windows, and
//! FRFs averaged over the hits.
//!
//! 1. **Triggering.** The force's baseline (its median: most samples of a hammer record lie
//!    between hits) is removed, which takes out a charge amplifier's offset. A hit starts
//!    where `|force - baseline|` first reaches `trigger_fraction` of its largest value; its
//!    pulse ends where the force falls below `pulse_end_fraction` of the pulse's peak or
//!    changes sign. Its block starts `pre_trigger_s` earlier (or at the record's start).
//!    **Block length**: `block_s` if given (the trigger then re-arms only after the block
//!    ends, so ringing and double hits stay in their block); otherwise chosen from the
//!    record: the shortest spacing between the starts of consecutive hits, or with a single
//!    hit everything from its start to the record's end (triggers re-arm [`REARM_S`] after a
//!    pulse ends). A hit whose block would run past the record is dropped.
//! 2. **Force window** (Ewins, *Modal Testing*, 2nd ed., sec. 3.9.5): the pulse is kept and the
//!    rest of the block set to zero, which removes the noise (and any later contact) that the
//!    force channel records while the structure rings. The window keeps twice the pulse
//!    length from the trigger (at least four samples) and tapers to zero over a quarter of
//!    that. Each hit's own baseline (the median of the block before the trigger and of as
//!    many samples after the window, at least 16) is removed from its force: an amplifier
//!    whose offset moves after the hit (the pulse's AC coupling) leaves no step in the pulse.
//!    A second contact after the window (a double hit) is reported, not hidden.
//! 3. **Exponential window** on the responses (and the force, so both carry the same factor):
//!    `w(t) = exp(-t / tau)` from the trigger on. A response `exp(-sigma t)` becomes
//!    `exp(-(sigma + 1 / tau) t)`: every pole's decay rate grows by `1 / tau` and its damped
//!    frequency is unchanged. [`correct_exponential_damping`] takes the added decay back off
//!    an estimate: `sigma = zeta_m omega_m - 1 / tau`, `omega_d = omega_m sqrt(1 - zeta_m^2)`,
//!    `omega = sqrt(omega_d^2 + sigma^2)`, `zeta = sigma / omega`.
//! 4. **Averaging** over the hits of one record (Bendat & Piersol, *Random Data*, sec. 9.2):
//!    `G_ff = mean |F|^2`, `G_xf = mean X conj(F)`, `G_xx = mean |X|^2`, `H1 = G_xf / G_ff`,
//!    `H2 = G_xx / G_fx`, ordinary coherence `|G_xf|^2 / (G_ff G_xx)`. With one hit the
//!    coherence is 1 at every line by construction and says nothing: it is not computed
//!    (`None`), rather than shown as a value.

use realfft::RealFftPlanner;
use realfft::num_complex::Complex64;
use serde::Serialize;

use crate::error::{Error, Result};

/// A new hit is looked for this long after the previous pulse ended (automatic blocks): a
/// hammer that bounces within it makes a double hit, reported in [`Hit::second_contact`].
pub const REARM_S: f64 = 0.05;

/// A hit's peak must stand out of the force's noise (1.4826 x its median absolute deviation
/// from the baseline, the standard deviation of Gaussian noise) by this factor.
pub const MIN_HIT_TO_NOISE: f64 = 10.0;

/// Options of the hit detection and windows.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct HammerOptions {
    /// Trigger level as a fraction of the record's largest `|force - baseline|`.
    pub trigger_fraction: f64,
    /// Seconds of each block before the trigger (fewer when the record starts sooner).
    pub pre_trigger_s: f64,
    /// Block length in seconds (the FRF's resolution is `1 / block_s`); `None`: from the
    /// record (module docs, step 1).
    pub block_s: Option<f64>,
    /// The pulse ends where `|force|` falls below this fraction of the hit's peak.
    pub pulse_end_fraction: f64,
    /// Time constant of the exponential window in s; `None`: no exponential window.
    pub exponential_tau_s: Option<f64>,
}

impl Default for HammerOptions {
    fn default() -> Self {
        Self {
            trigger_fraction: 0.1,
            pre_trigger_s: 0.01,
            block_s: None,
            pulse_end_fraction: 0.02,
            exponential_tau_s: None,
        }
    }
}

/// One hit.
#[derive(Debug, Clone, PartialEq)]
pub struct Hit {
    /// Sample where `|force|` reached the trigger level.
    pub trigger: usize,
    /// First sample of the block.
    pub start: usize,
    /// Sample where the pulse ended (step 2 of the module docs).
    pub pulse_end: usize,
    /// Samples of the force window (from the block start) that are kept.
    pub force_window_len: usize,
    /// Largest `|force - baseline|` of the hit.
    pub peak: f64,
    /// The hit's own force baseline (median of the block's samples before the trigger and
    /// of as many after the force window), removed in the FRFs.
    pub baseline: f64,
    /// First sample after the force window where the force reaches the trigger level again
    /// within the block (a double hit: the force window drops that contact).
    pub second_contact: Option<usize>,
}

/// Hits found on a force record; see step 1 of the module docs.
#[derive(Debug, Clone, PartialEq)]
pub struct Hits {
    /// The hits whose blocks fit in the record.
    pub hits: Vec<Hit>,
    /// Block length in samples.
    pub block_len: usize,
    /// Whether the block length was chosen from the record (`block_s` not given).
    pub block_from_record: bool,
    /// Triggers dropped because their block would run past the end of the record.
    pub dropped: usize,
    /// The force baseline (median of the record) removed before triggering.
    pub baseline: f64,
}

/// End of the pulse that starts at `t` on `force` (baseline removed): the first sample after
/// the trigger where the force falls below `end_fraction` of the pulse's peak so far or
/// changes sign.
fn pulse_end(force: &[f64], t: usize, end_fraction: f64) -> usize {
    let sign = force[t].signum();
    let mut peak = force[t].abs();
    let mut k = t;
    while k < force.len() && force[k] * sign > end_fraction * peak {
        peak = peak.max(force[k].abs());
        k += 1;
    }
    k
}

/// Finds the hits in `force` sampled at `fs` Hz.
pub fn find_hits(force: &[f64], fs: f64, options: &HammerOptions) -> Result<Hits> {
    if let Some(block_s) = options.block_s
        && !(fs > 0.0 && (block_s * fs).round() >= 16.0)
    {
        return Err(Error::parameter(
            "hammer.block_s",
            format!("the block must hold at least 16 samples, got {block_s} s at {fs} Hz"),
        ));
    }
    if !(options.trigger_fraction > 0.0 && options.trigger_fraction < 1.0) {
        return Err(Error::parameter(
            "hammer.trigger_fraction",
            format!(
                "the trigger level must be a fraction between 0 and 1 of the largest force, got {}",
                options.trigger_fraction
            ),
        ));
    }
    if !(options.pre_trigger_s >= 0.0 && options.pre_trigger_s.is_finite()) {
        return Err(Error::parameter(
            "hammer.pre_trigger_s",
            format!("must be 0 s or more, got {} s", options.pre_trigger_s),
        ));
    }
    let fixed_len = options.block_s.map(|b| (b * fs).round() as usize);
    let pre = (options.pre_trigger_s * fs).round() as usize;
    let mut sorted = force.to_vec();
    sorted.sort_by(f64::total_cmp);
    let baseline = sorted.get(sorted.len() / 2).copied().unwrap_or(0.0);
    let force: Vec<f64> = force.iter().map(|v| v - baseline).collect();
    let peak_all = force.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
    if !(peak_all > 0.0 && peak_all.is_finite()) {
        return Err(Error::parameter(
            "force",
            "the force channel is constant or not finite: no hit to trigger on",
        ));
    }
    // The force's noise: the median absolute deviation (hits are a few samples of many).
    let mut deviation: Vec<f64> = force.iter().map(|v| v.abs()).collect();
    deviation.sort_by(f64::total_cmp);
    let noise = 1.4826 * deviation[deviation.len() / 2];
    if peak_all < MIN_HIT_TO_NOISE * noise {
        return Err(Error::parameter(
            "force",
            format!(
                "no hit: the largest force ({peak_all:.4e} from the baseline) is only {:.1} \
                 times the force's noise level ({noise:.4e}, from its median absolute \
                 deviation); a hit stands out by {MIN_HIT_TO_NOISE} times or more",
                peak_all / noise
            ),
        ));
    }
    let level = options.trigger_fraction * peak_all;
    let rearm = (REARM_S * fs).ceil() as usize;
    // Pass 1: the pulses.
    let mut pulses = Vec::new();
    let mut t = 0;
    while t < force.len() {
        if force[t].abs() < level {
            t += 1;
            continue;
        }
        let end = pulse_end(&force, t, options.pulse_end_fraction);
        pulses.push((t, end));
        t = match fixed_len {
            Some(len) => (t.saturating_sub(pre) + len).max(end),
            None => end + rearm,
        };
    }
    let starts: Vec<usize> = pulses.iter().map(|p| p.0.saturating_sub(pre)).collect();
    let block_len = match (fixed_len, starts.windows(2).map(|w| w[1] - w[0]).min()) {
        (Some(len), _) => len,
        (None, Some(spacing)) => spacing,
        (None, None) => starts.first().map_or(0, |s| force.len() - s),
    };
    // Pass 2: the blocks that fit.
    let (mut hits, mut dropped) = (Vec::new(), 0);
    for (&(trigger, end), &start) in pulses.iter().zip(&starts) {
        if start + block_len > force.len() || block_len < 16 {
            dropped += 1;
            continue;
        }
        let pulse = end - trigger;
        let from = trigger - start;
        let force_window_len = (from + 2 * pulse).max(from + 4).min(block_len);
        let block = &force[start..start + block_len];
        let quiet_end = (force_window_len + force_window_len.max(16)).min(block_len);
        let mut quiet: Vec<f64> = block[..from]
            .iter()
            .chain(&block[force_window_len..quiet_end])
            .copied()
            .collect();
        quiet.sort_by(f64::total_cmp);
        let own = quiet.get(quiet.len() / 2).copied().unwrap_or(0.0);
        let peak = block[from..end - start]
            .iter()
            .fold(0.0_f64, |m, v| m.max((v - own).abs()));
        let second_contact = (force_window_len..block_len)
            .find(|&k| (block[k] - own).abs() >= level)
            .map(|k| start + k);
        hits.push(Hit {
            trigger,
            start,
            pulse_end: end,
            force_window_len,
            peak,
            baseline: baseline + own,
            second_contact,
        });
    }
    Ok(Hits {
        hits,
        block_len,
        block_from_record: fixed_len.is_none(),
        dropped,
        baseline,
    })
}

/// The force window of a hit: 1 over the kept part, a half-cosine taper over the last quarter
/// of it, 0 after.
pub fn force_window(hit: &Hit, block_len: usize) -> Vec<f64> {
    let keep = hit.force_window_len.min(block_len);
    let pulse_from = hit.trigger - hit.start;
    let taper = ((keep - pulse_from.min(keep)) / 4).max(1);
    (0..block_len)
        .map(|k| {
            if k >= keep {
                0.0
            } else if k + taper >= keep {
                let x = (keep - k) as f64 / taper as f64;
                0.5 - 0.5 * (std::f64::consts::PI * x).cos()
            } else {
                1.0
            }
        })
        .collect()
}

/// The exponential window `exp(-(k - trigger) / (tau fs))` from the trigger on, 1 before.
pub fn exponential_window(hit: &Hit, block_len: usize, fs: f64, tau_s: f64) -> Vec<f64> {
    let from = hit.trigger - hit.start;
    (0..block_len)
        .map(|k| {
            if k <= from {
                1.0
            } else {
                (-((k - from) as f64) / (tau_s * fs)).exp()
            }
        })
        .collect()
}

/// Frequency and damping of a pole measured through an exponential window of time constant
/// `tau_s`, with the window's added decay `1 / tau` removed (module docs, step 3).
pub fn correct_exponential_damping(frequency_hz: f64, damping: f64, tau_s: f64) -> (f64, f64) {
    let omega_m = std::f64::consts::TAU * frequency_hz;
    let sigma = damping * omega_m - 1.0 / tau_s;
    let omega_d = omega_m * (1.0 - damping * damping).max(0.0).sqrt();
    let omega = omega_d.hypot(sigma);
    (omega / std::f64::consts::TAU, sigma / omega)
}

/// FRFs of several responses to the force, averaged over the hits.
#[derive(Debug, Clone, PartialEq)]
pub struct HammerFrf {
    /// Frequencies in Hz (`k / block_s`).
    pub frequencies_hz: Vec<f64>,
    /// Per response, `H1` on every line (response unit per force unit).
    pub h1: Vec<Vec<Complex64>>,
    /// Per response, `H2` on every line.
    pub h2: Vec<Vec<Complex64>>,
    /// Per response, ordinary coherence over the hits; `None` with a single hit (always 1,
    /// meaningless).
    pub coherence: Option<Vec<Vec<f64>>>,
    /// Hits averaged.
    pub hits: usize,
    /// Time constant of the exponential window applied, s.
    pub exponential_tau_s: Option<f64>,
}

/// H1, H2 and coherence of `responses` to `force` over `hits` (module docs, steps 2-4).
pub fn hammer_frf(
    force: &[f64],
    responses: &[&[f64]],
    fs: f64,
    hits: &Hits,
    options: &HammerOptions,
) -> Result<HammerFrf> {
    let n = hits.block_len;
    if hits.hits.is_empty() {
        return Err(Error::parameter(
            "force",
            "no hit whose block fits in the record was found on the force channel",
        ));
    }
    if responses.iter().any(|r| r.len() != force.len()) {
        return Err(Error::parameter(
            "responses",
            "every response must have as many samples as the force",
        ));
    }
    if let Some(tau) = options.exponential_tau_s
        && !(tau > 0.0 && tau.is_finite())
    {
        return Err(Error::parameter(
            "hammer.exponential_tau_s",
            format!("the time constant must be positive, got {tau} s"),
        ));
    }
    let fft = RealFftPlanner::<f64>::new().plan_fft_forward(n);
    let lines = n / 2 + 1;
    let zero = Complex64::new(0.0, 0.0);
    let mut gff = vec![0.0; lines];
    let mut gxf = vec![vec![zero; lines]; responses.len()];
    let mut gxx = vec![vec![0.0; lines]; responses.len()];
    let mut spectrum_f = fft.make_output_vec();
    let mut spectrum_x = fft.make_output_vec();
    for hit in &hits.hits {
        let exp = options
            .exponential_tau_s
            .map(|tau| exponential_window(hit, n, fs, tau));
        let weight = |k: usize| exp.as_ref().map_or(1.0, |e| e[k]);
        let fw = force_window(hit, n);
        let mut block: Vec<f64> = (0..n)
            .map(|k| (force[hit.start + k] - hit.baseline) * fw[k] * weight(k))
            .collect();
        fft.process(&mut block, &mut spectrum_f)
            .map_err(|e| Error::analysis(format!("hammer FFT failed: {e}")))?;
        for (g, z) in gff.iter_mut().zip(&spectrum_f) {
            *g += z.norm_sqr();
        }
        for (r, resp) in responses.iter().enumerate() {
            let mut block: Vec<f64> = (0..n).map(|k| resp[hit.start + k] * weight(k)).collect();
            fft.process(&mut block, &mut spectrum_x)
                .map_err(|e| Error::analysis(format!("hammer FFT failed: {e}")))?;
            for k in 0..lines {
                gxf[r][k] += spectrum_x[k] * spectrum_f[k].conj();
                gxx[r][k] += spectrum_x[k].norm_sqr();
            }
        }
    }
    let tiny = f64::MIN_POSITIVE;
    let h1 = gxf
        .iter()
        .map(|g| g.iter().zip(&gff).map(|(x, f)| x / f.max(tiny)).collect())
        .collect();
    let h2 = gxf
        .iter()
        .zip(&gxx)
        .map(|(g, xx)| {
            g.iter()
                .zip(xx)
                .map(|(x, xx)| {
                    if x.norm() > tiny {
                        Complex64::new(*xx, 0.0) / x.conj()
                    } else {
                        zero
                    }
                })
                .collect()
        })
        .collect();
    let coherence = (hits.hits.len() >= 2).then(|| {
        gxf.iter()
            .zip(&gxx)
            .map(|(g, xx)| {
                g.iter()
                    .zip(xx)
                    .zip(&gff)
                    .map(|((x, xx), f)| (x.norm_sqr() / (f * xx).max(tiny)).clamp(0.0, 1.0))
                    .collect()
            })
            .collect()
    });
    Ok(HammerFrf {
        frequencies_hz: (0..lines).map(|k| k as f64 * fs / n as f64).collect(),
        h1,
        h2,
        coherence,
        hits: hits.hits.len(),
        exponential_tau_s: options.exponential_tau_s,
    })
}

/// Natural frequency and damping of one mode from an FRF (receptance, mobility or
/// accelerance alike after conversion to receptance) over the lines `lines` around its peak:
/// a least-squares fit of the rational SDOF model with a residual,
/// `H(s) = (a0 + a1 s + a2 s^2) / (s^2 + b1 s + b0)`, `s = i omega`, linearised as
/// `b0 H + b1 s H - a0 - a1 s - a2 s^2 = -s^2 H` (Levy's method; real coefficients, so a
/// line gives two equations). The numerator absorbs the residue (of either sign: a sensor
/// mounted the other way round) and the other modes' residual flexibility near the peak;
/// `omega_n = sqrt(b0)`, `zeta = b1 / (2 omega_n)`. Exact for a single mode plus a constant.
/// `power` is the FRF's order of time derivative (0 receptance, 1 mobility, 2 accelerance).
/// `None` with fewer than 3 usable lines or no oscillating pole.
pub fn sdof_fit(
    h: &[Complex64],
    frequencies_hz: &[f64],
    lines: std::ops::RangeInclusive<usize>,
    power: u32,
) -> Option<(f64, f64)> {
    let centre = std::f64::consts::TAU * *frequencies_hz.get((lines.start() + lines.end()) / 2)?;
    if centre <= 0.0 {
        return None;
    }
    // Normal equations of the 5 real unknowns (b0, b1, a0, a1, a2), in units of `centre`.
    let mut ata = [[0.0; 5]; 5];
    let mut atb = [0.0; 5];
    let mut used = 0;
    for k in lines {
        let w = std::f64::consts::TAU * *frequencies_hz.get(k)?;
        let z = *h.get(k)?;
        if z.norm() == 0.0 || w == 0.0 {
            continue;
        }
        let receptance = z / Complex64::new(0.0, w).powu(power);
        let s = Complex64::new(0.0, w / centre);
        let row = [
            receptance,
            s * receptance,
            -Complex64::new(1.0, 0.0),
            -s,
            -s * s,
        ];
        let rhs = -s * s * receptance;
        for (part, r) in [(0, rhs.re), (1, rhs.im)] {
            let coef: Vec<f64> = row
                .iter()
                .map(|c| if part == 0 { c.re } else { c.im })
                .collect();
            for i in 0..5 {
                atb[i] += coef[i] * r;
                for j in 0..5 {
                    ata[i][j] += coef[i] * coef[j];
                }
            }
        }
        used += 1;
    }
    if used < 3 {
        return None;
    }
    let x = solve5(ata, atb)?;
    let (b0, b1) = (x[0], x[1]);
    if !(b0 > 0.0 && b0.is_finite() && b1.is_finite()) {
        return None;
    }
    let wn = b0.sqrt();
    Some((wn * centre / std::f64::consts::TAU, b1 / (2.0 * wn)))
}

/// Gaussian elimination with partial pivoting of a 5 x 5 system; `None` if singular.
fn solve5(mut a: [[f64; 5]; 5], mut b: [f64; 5]) -> Option<[f64; 5]> {
    let scale = a.iter().flatten().fold(0.0_f64, |m, v| m.max(v.abs()));
    for col in 0..5 {
        let pivot = (col..5).max_by(|&i, &j| a[i][col].abs().total_cmp(&a[j][col].abs()))?;
        if a[pivot][col].abs() <= 1e-14 * scale {
            return None;
        }
        a.swap(col, pivot);
        b.swap(col, pivot);
        for row in col + 1..5 {
            let f = a[row][col] / a[col][col];
            let pivot_row = a[col];
            for (x, p) in a[row].iter_mut().zip(pivot_row).skip(col) {
                *x -= f * p;
            }
            b[row] -= f * b[col];
        }
    }
    let mut x = [0.0; 5];
    for row in (0..5).rev() {
        let sum: f64 = (row + 1..5).map(|k| a[row][k] * x[k]).sum();
        x[row] = (b[row] - sum) / a[row][row];
    }
    Some(x)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::synth::hammer_chain::{
        chain_modes, chain_receptance, chain_response, half_sine_pulses,
    };
    use std::f64::consts::PI;

    /// SYNTHETIC hammer record of the 2-DOF chain of [`crate::synth::hammer_chain`]: `hits`
    /// half-sine pulses (2 ms, peaks 100-160 N) every `spacing_s` on mass 1, the displacement
    /// of mass 1 (exact with the force held over each sample), relative noise `noise`.
    struct Record {
        fs: f64,
        force: Vec<f64>,
        response: Vec<f64>,
    }

    fn record(hits: usize, spacing_s: f64, zeta: f64, noise: f64) -> Record {
        let fs = 1024.0;
        let n = ((hits as f64 * spacing_s + 1.0) * fs) as usize;
        let starts: Vec<f64> = (0..hits).map(|h| 0.5 + h as f64 * spacing_s).collect();
        let peaks: Vec<f64> = (0..hits).map(|h| 100.0 + 20.0 * (h % 4) as f64).collect();
        let mut force = half_sine_pulses(n, fs, &starts, &peaks, 0.002);
        let mut response = chain_response(&force, fs, zeta);
        let e = crate::signal::welch::tests::gaussian_noise(2 * n, 1.0, 17);
        let rms = (response.iter().map(|x| x * x).sum::<f64>() / n as f64).sqrt();
        for k in 0..n {
            response[k] += noise * rms * e[k];
            force[k] += noise * 100.0 * e[n + k] * 0.01;
        }
        Record {
            fs,
            force,
            response,
        }
    }

    #[test]
    fn finds_every_hit_with_pre_trigger_and_drops_a_cut_off_one() {
        let rec = record(5, 4.5, 0.02, 0.0);
        let options = HammerOptions {
            block_s: Some(4.0),
            ..HammerOptions::default()
        };
        let hits = find_hits(&rec.force, rec.fs, &options).unwrap();
        assert_eq!(hits.hits.len(), 5, "{hits:?}");
        for (h, hit) in hits.hits.iter().enumerate() {
            let t = hit.trigger as f64 / rec.fs;
            let want = 0.5 + h as f64 * 4.5;
            assert!((t - want).abs() < 0.002, "{t} {want}");
            assert_eq!(hit.trigger - hit.start, 10);
            // 2 ms pulse at 1024 Hz: about 2 samples, kept twice over plus the pre-trigger.
            assert!((12..=20).contains(&hit.force_window_len), "{hit:?}");
        }
        // A record that ends 1 s after the last hit cannot hold its 4 s block.
        let short = &rec.force[..(rec.force.len() - (2.0 * rec.fs) as usize)];
        let cut = find_hits(short, rec.fs, &options).unwrap();
        assert_eq!((cut.hits.len(), cut.dropped), (4, 1));
        assert!(find_hits(&vec![0.0; 10_000], rec.fs, &options).is_err());
        // Noise alone has no hit.
        let noise = crate::signal::welch::tests::gaussian_noise(10_000, 1.0, 3);
        let e = find_hits(&noise, rec.fs, &options).unwrap_err().to_string();
        assert!(e.contains("no hit"), "{e}");
        // An amplifier offset larger than the trigger level changes nothing.
        let offset: Vec<f64> = rec.force.iter().map(|f| f - 30.0).collect();
        let shifted = find_hits(&offset, rec.fs, &options).unwrap();
        let at = |h: &Hits| -> Vec<(usize, usize, usize)> {
            h.hits
                .iter()
                .map(|x| (x.trigger, x.start, x.force_window_len))
                .collect()
        };
        assert_eq!(at(&shifted), at(&hits));
        assert!((shifted.baseline + 30.0).abs() < 1e-9);
    }

    #[test]
    fn automatic_block_is_the_hit_spacing_or_the_rest_of_the_record() {
        let rec = record(3, 4.5, 0.02, 0.0);
        let options = HammerOptions::default();
        let hits = find_hits(&rec.force, rec.fs, &options).unwrap();
        assert!(hits.block_from_record);
        assert_eq!((hits.hits.len(), hits.dropped), (3, 0));
        // Hits 4.5 s apart at 1024 Hz: 4608 samples.
        assert_eq!(hits.block_len, 4608);
        // The first hit alone: its block runs to the end of the record.
        let one = &rec.force[..4 * 1024];
        let single = find_hits(one, rec.fs, &options).unwrap();
        assert_eq!(single.hits.len(), 1);
        assert_eq!(single.block_len, one.len() - single.hits[0].start);
        assert!(single.hits[0].second_contact.is_none());
    }

    /// A force whose offset steps when the hammer hits and then drifts (as an AC-coupled
    /// amplifier's does): the hit's own baseline is the level just after the pulse, not the
    /// record's median, and the pulse ends where the force crosses that level.
    #[test]
    fn the_hit_baseline_is_the_level_around_the_pulse() {
        let n = 4096;
        let mut force: Vec<f64> = (0..n)
            .map(|k| -0.0185 + 0.006 * k as f64 / n as f64)
            .collect();
        for (k, f) in force.iter_mut().enumerate().take(4) {
            *f += 0.09 * (PI * (k as f64 + 0.5) / 4.0).sin();
        }
        let hits = find_hits(&force, 1280.0, &HammerOptions::default()).unwrap();
        assert_eq!(hits.hits.len(), 1);
        let hit = &hits.hits[0];
        assert_eq!((hit.trigger, hit.start, hits.block_len), (0, 0, n));
        assert!((hit.baseline + 0.0185).abs() < 1e-4, "{}", hit.baseline);
        assert!((4..=10).contains(&hit.force_window_len), "{hit:?}");
        assert!(
            (hit.peak - 0.09 * (PI * 1.5 / 4.0).sin()).abs() < 1e-3,
            "{}",
            hit.peak
        );
    }

    /// A second contact 20 ms after the first is reported.
    #[test]
    fn a_double_hit_is_reported() {
        let mut rec = record(1, 4.5, 0.02, 0.0);
        let at = (0.52 * rec.fs) as usize;
        rec.force[at] = 60.0;
        let hits = find_hits(&rec.force, rec.fs, &HammerOptions::default()).unwrap();
        assert_eq!(hits.hits.len(), 1);
        assert_eq!(hits.hits[0].second_contact, Some(at));
    }

    /// Averaged H1 of five hits against the closed-form receptance of the 2-DOF chain.
    #[test]
    fn averaged_h1_matches_the_closed_form_frf_and_coherence_is_one_at_resonance() {
        let rec = record(5, 4.5, 0.02, 0.002);
        let options = HammerOptions {
            block_s: Some(4.0),
            ..HammerOptions::default()
        };
        let hits = find_hits(&rec.force, rec.fs, &options).unwrap();
        let frf = hammer_frf(&rec.force, &[&rec.response], rec.fs, &hits, &options).unwrap();
        let modes = chain_modes();
        assert_eq!(frf.hits, 5);
        let mut worst: f64 = 0.0;
        for (k, &f) in frf.frequencies_hz.iter().enumerate() {
            // Within 20 % of each resonance (the anti-resonance between them, where the
            // closed form is near zero, would turn any small error into a large relative one).
            if !modes.iter().any(|m| (f / m.0 - 1.0).abs() < 0.2) {
                continue;
            }
            let want = chain_receptance(f, 0.02);
            let got = frf.h1[0][k];
            // The ZOH force lags half a sample: compare with that delay taken off.
            let delay = Complex64::from_polar(1.0, PI * f / rec.fs);
            worst = worst.max((got * delay - want).norm() / want.norm());
        }
        assert!(worst < 0.02, "worst relative H1 error {worst}");
        let coh = frf.coherence.as_ref().unwrap();
        for &(fnat, _) in &modes {
            let k = (fnat * 4.0).round() as usize;
            assert!(coh[0][k] > 0.99, "coherence at {fnat} Hz: {}", coh[0][k]);
        }
        // One hit: coherence is not computed.
        let one = Hits {
            hits: hits.hits[..1].to_vec(),
            ..hits.clone()
        };
        let single = hammer_frf(&rec.force, &[&rec.response], rec.fs, &one, &options).unwrap();
        assert!(single.coherence.is_none());
    }

    /// An exponential window adds 1 / tau to every decay rate; the fit of H1 finds the
    /// added damping and the correction takes it back off.
    #[test]
    fn exponential_window_damping_is_corrected() {
        let zeta = 0.004;
        // Lightly damped: the first mode (about 19.7 Hz) decays with a 2 s time constant, as
        // long as the 2 s block: without a window the block cuts the ringing off at 37 %.
        // With tau = 0.5 s it is down to 0.7 % at the block's end.
        let rec = record(4, 10.0, zeta, 0.001);
        let tau = 0.5;
        let options = HammerOptions {
            block_s: Some(2.0),
            exponential_tau_s: Some(tau),
            ..HammerOptions::default()
        };
        let hits = find_hits(&rec.force, rec.fs, &options).unwrap();
        assert_eq!(hits.hits.len(), 4);
        let frf = hammer_frf(&rec.force, &[&rec.response], rec.fs, &hits, &options).unwrap();
        let (f1, _) = chain_modes()[0];
        let line = (f1 / frf.frequencies_hz[1]).round() as usize;
        let (fm, zm) = sdof_fit(&frf.h1[0], &frf.frequencies_hz, line - 3..=line + 3, 0).unwrap();
        // Measured through the window: zeta + 1 / (tau omega) = 0.004 + 0.016.
        let added = 1.0 / (tau * 2.0 * PI * f1);
        assert!((zm - (zeta + added)).abs() < 0.1 * added, "{zm}");
        let (fc, zc) = correct_exponential_damping(fm, zm, tau);
        assert!((fc / f1 - 1.0).abs() < 0.005, "{fc} {f1}");
        // Stated tolerance: within 25 % of the true 0.4 % (0.001 absolute), while the window
        // added four times the true damping.
        assert!((zc - zeta).abs() < 0.25 * zeta, "corrected {zc} vs {zeta}");
    }

    #[test]
    fn the_correction_inverts_an_added_decay_exactly() {
        let (f, zeta, tau) = (3.0, 0.01, 0.5);
        let w = 2.0 * PI * f;
        let (sigma, wd) = (zeta * w + 1.0 / tau, w * (1.0 - zeta * zeta).sqrt());
        let wm = wd.hypot(sigma);
        let (fc, zc) = correct_exponential_damping(wm / (2.0 * PI), sigma / wm, tau);
        assert!(
            (fc - f).abs() < 1e-12 && (zc - zeta).abs() < 1e-12,
            "{fc} {zc}"
        );
    }

    #[test]
    fn sdof_fit_of_an_exact_receptance() {
        // Receptance of one mode at 12 Hz, 3 % damping, unit residue.
        let wn = 2.0 * PI * 12.0;
        let freqs: Vec<f64> = (0..400).map(|k| k as f64 * 0.1).collect();
        let h: Vec<Complex64> = freqs
            .iter()
            .map(|&f| {
                let w = 2.0 * PI * f;
                1.0 / Complex64::new(wn * wn - w * w, 2.0 * 0.03 * wn * w)
            })
            .collect();
        let (f, z) = sdof_fit(&h, &freqs, 110..=130, 0).unwrap();
        assert!(
            (f - 12.0).abs() < 1e-9 && (z - 0.03).abs() < 1e-9,
            "{f} {z}"
        );
        // The same as accelerance.
        let a: Vec<Complex64> = h
            .iter()
            .zip(&freqs)
            .map(|(z, f)| -z * (2.0 * PI * f).powi(2))
            .collect();
        let (f2, z2) = sdof_fit(&a, &freqs, 110..=130, 2).unwrap();
        assert!((f2 - 12.0).abs() < 1e-9 && (z2 - 0.03).abs() < 1e-9);
        // With a constant residual (another mode's flexibility) the fit is still exact.
        let with_residual: Vec<Complex64> = h.iter().map(|z| z + 2e-4).collect();
        let (f4, z4) = sdof_fit(&with_residual, &freqs, 115..=125, 0).unwrap();
        assert!(
            (f4 - 12.0).abs() < 1e-6 && (z4 - 0.03).abs() < 1e-6,
            "{f4} {z4}"
        );
        // A sensor mounted the other way round.
        let flipped: Vec<Complex64> = a.iter().map(|z| -z).collect();
        let (f3, z3) = sdof_fit(&flipped, &freqs, 110..=130, 2).unwrap();
        assert!((f3 - 12.0).abs() < 1e-9 && (z3 - 0.03).abs() < 1e-9);
    }
}
