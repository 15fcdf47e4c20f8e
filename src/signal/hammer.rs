//! Impact-hammer tests: hits found on the force channel, force and exponential windows, and
//! FRFs averaged over the hits.
//!
//! 1. **Triggering.** The force's baseline (its median: most samples of a hammer record lie
//!    between hits) is removed, which takes out a charge amplifier's offset. A hit starts
//!    where `|force - baseline|` first reaches `trigger_fraction` of its largest value. Its
//!    block starts `pre_trigger_s` earlier and is `block_s` long; the trigger re-arms only
//!    after the block ends, so ringing and double hits inside one block stay in that block.
//!    A hit whose block would run past the record is dropped.
//! 2. **Force window** (Ewins, *Modal Testing*, 2nd ed., sec. 3.9.5): the pulse is kept and the
//!    rest of the block set to zero, which removes the noise (and any later contact) that the
//!    force channel records while the structure rings. The pulse ends where `|force|` falls
//!    below `pulse_end_fraction` of the hit's peak; the window keeps twice the pulse length
//!    from the trigger (at least four samples) and tapers to zero over a quarter of that.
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

use crate::error::{Error, Result};

/// Options of the hit detection and windows.
#[derive(Debug, Clone, PartialEq)]
pub struct HammerOptions {
    /// Trigger level as a fraction of the record's largest `|force|`.
    pub trigger_fraction: f64,
    /// Seconds of each block before the trigger.
    pub pre_trigger_s: f64,
    /// Block length in seconds (the FRF's resolution is `1 / block_s`).
    pub block_s: f64,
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
            block_s: 4.0,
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
    /// Samples of the force window (from the block start) that are kept.
    pub force_window_len: usize,
    /// Largest `|force|` of the hit.
    pub peak: f64,
}

/// Hits found on a force record; see step 1 of the module docs.
#[derive(Debug, Clone, PartialEq)]
pub struct Hits {
    /// The hits whose blocks fit in the record.
    pub hits: Vec<Hit>,
    /// Block length in samples.
    pub block_len: usize,
    /// Triggers dropped because their block would run past the end of the record.
    pub dropped: usize,
    /// The force baseline (median) removed before triggering and in the FRFs.
    pub baseline: f64,
}

/// Finds the hits in `force` sampled at `fs` Hz.
pub fn find_hits(force: &[f64], fs: f64, options: &HammerOptions) -> Result<Hits> {
    let block_len = (options.block_s * fs).round();
    if !(fs > 0.0 && block_len >= 16.0) {
        return Err(Error::parameter(
            "hammer block",
            format!(
                "the block must hold at least 16 samples, got {} s at {fs} Hz",
                options.block_s
            ),
        ));
    }
    if !(options.trigger_fraction > 0.0 && options.trigger_fraction < 1.0) {
        return Err(Error::parameter(
            "hammer trigger",
            format!(
                "the trigger level must be a fraction between 0 and 1 of the largest force, got {}",
                options.trigger_fraction
            ),
        ));
    }
    let block_len = block_len as usize;
    let pre = (options.pre_trigger_s.max(0.0) * fs).round() as usize;
    let mut sorted = force.to_vec();
    sorted.sort_by(f64::total_cmp);
    let baseline = sorted.get(sorted.len() / 2).copied().unwrap_or(0.0);
    let force: Vec<f64> = force.iter().map(|v| v - baseline).collect();
    let peak_all = force.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
    if !(peak_all > 0.0 && peak_all.is_finite()) {
        return Err(Error::parameter(
            "force",
            "the force channel is zero or not finite: no hit to trigger on",
        ));
    }
    let level = options.trigger_fraction * peak_all;
    let (mut hits, mut dropped, mut t) = (Vec::new(), 0, 0);
    while t < force.len() {
        if force[t].abs() < level {
            t += 1;
            continue;
        }
        let start = t.saturating_sub(pre);
        if start + block_len > force.len() {
            dropped += 1;
            break;
        }
        let block = &force[start..start + block_len];
        let (peak_at, peak) = block
            .iter()
            .enumerate()
            .skip(t - start)
            .take(block_len / 4)
            .fold((t - start, 0.0_f64), |(i, m), (k, v)| {
                if v.abs() > m { (k, v.abs()) } else { (i, m) }
            });
        let end = (peak_at..block_len)
            .find(|&k| block[k].abs() < options.pulse_end_fraction * peak)
            .unwrap_or(block_len);
        let pulse = end - (t - start);
        let force_window_len = (t - start + 2 * pulse).max(t - start + 4).min(block_len);
        hits.push(Hit {
            trigger: t,
            start,
            force_window_len,
            peak,
        });
        t = start + block_len;
    }
    Ok(Hits {
        hits,
        block_len,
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
            "exponential window",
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
            .map(|k| (force[hit.start + k] - hits.baseline) * fw[k] * weight(k))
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
/// accelerance alike after conversion to receptance) by a least-squares fit of
/// `1 / H = k - m omega^2 + i c omega` over the lines `lines` around the peak: exact for a
/// single-degree-of-freedom receptance, a good local model where one mode dominates.
/// `power` is the FRF's order of time derivative (0 receptance, 1 mobility, 2 accelerance).
pub fn sdof_fit(
    h: &[Complex64],
    frequencies_hz: &[f64],
    lines: std::ops::RangeInclusive<usize>,
    power: u32,
) -> Option<(f64, f64)> {
    // Normal equations of Re(1/H) = k - m w^2 and of Im(1/H) = c w.
    let (mut s11, mut s12, mut s22, mut b1, mut b2) = (0.0, 0.0, 0.0, 0.0, 0.0);
    let (mut cww, mut cw) = (0.0, 0.0);
    for k in lines {
        let w = std::f64::consts::TAU * *frequencies_hz.get(k)?;
        let z = *h.get(k)?;
        if z.norm() == 0.0 || w == 0.0 {
            continue;
        }
        // Receptance from mobility / accelerance: divide by (i w)^power.
        let receptance = z / Complex64::new(0.0, w).powu(power);
        let inv = 1.0 / receptance;
        let x2 = -w * w;
        s11 += 1.0;
        s12 += x2;
        s22 += x2 * x2;
        b1 += inv.re;
        b2 += x2 * inv.re;
        cww += w * w;
        cw += w * inv.im;
    }
    let det = s11 * s22 - s12 * s12;
    if det.abs() <= 0.0 || cww == 0.0 {
        return None;
    }
    let stiffness = (s22 * b1 - s12 * b2) / det;
    let mass = (s11 * b2 - s12 * b1) / det;
    let damping = cw / cww;
    if !(stiffness > 0.0 && mass > 0.0) {
        return None;
    }
    let wn = (stiffness / mass).sqrt();
    Some((wn / std::f64::consts::TAU, damping / (2.0 * mass * wn)))
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    /// SYNTHETIC hammer record: `hits` half-sine pulses (2 ms, peaks 100-160 N) every
    /// `spacing_s`, on a 2-DOF chain (m 1 kg each, k1 = k2 = 4e4 N/m, proportional damping);
    /// response: displacement of mass 1, force on mass 1; exact state transition between
    /// samples with the force held over each sample (zero-order hold) at `fs`.
    struct Record {
        fs: f64,
        force: Vec<f64>,
        response: Vec<f64>,
    }

    /// Modal model of the 2-DOF chain: (natural frequency Hz, damping, residue of x1 / f1).
    fn chain_modes(zeta: f64) -> Vec<(f64, f64, f64)> {
        // K = k [[2, -1], [-1, 1]], M = I: eigenvalues k (3 -+ sqrt 5) / 2.
        let k = 4.0e4;
        let s5 = 5.0_f64.sqrt();
        let lambdas = [k * (3.0 - s5) / 2.0, k * (3.0 + s5) / 2.0];
        lambdas
            .iter()
            .map(|&l| {
                // Mode shape (1, 2 - l / k), mass-normalised.
                let phi = [1.0, 2.0 - l / k];
                let norm = (phi[0] * phi[0] + phi[1] * phi[1]).sqrt();
                let p1 = phi[0] / norm;
                (l.sqrt() / (2.0 * PI), zeta, p1 * p1)
            })
            .collect()
    }

    /// The closed-form receptance x1 / f1 of the chain at `f` Hz.
    fn receptance(modes: &[(f64, f64, f64)], f: f64) -> Complex64 {
        let w = 2.0 * PI * f;
        modes
            .iter()
            .map(|&(fnat, z, r)| {
                let wn = 2.0 * PI * fnat;
                r / Complex64::new(wn * wn - w * w, 2.0 * z * wn * w)
            })
            .sum()
    }

    fn record(hits: usize, spacing_s: f64, zeta: f64, noise: f64) -> Record {
        let fs = 1024.0;
        let n = ((hits as f64 * spacing_s + 1.0) * fs) as usize;
        let mut force = vec![0.0; n];
        for h in 0..hits {
            let t0 = 0.5 + h as f64 * spacing_s;
            let peak = 100.0 + 20.0 * (h % 4) as f64;
            for (k, f) in force.iter_mut().enumerate() {
                let t = k as f64 / fs - t0;
                if (0.0..0.002).contains(&t) {
                    *f = peak * (PI * t / 0.002).sin();
                }
            }
        }
        // Modal superposition, each mode's exact ZOH recursion: q'' + 2 z w q' + w^2 q = r f.
        let dt = 1.0 / fs;
        let mut response = vec![0.0; n];
        for (fnat, z, r) in chain_modes(zeta) {
            let wn = 2.0 * PI * fnat;
            let wd = wn * (1.0 - z * z).sqrt();
            let s = z * wn;
            let (e, c, sn) = ((-s * dt).exp(), (wd * dt).cos(), (wd * dt).sin());
            // State transition of (q, q') over dt and the response to a unit step held over dt.
            let phi = [
                [e * (c + s / wd * sn), e * sn / wd],
                [-e * wn * wn / wd * sn, e * (c - s / wd * sn)],
            ];
            let gamma = [(1.0 - phi[0][0]) / (wn * wn), phi[0][1]];
            let (mut q, mut v) = (0.0, 0.0);
            for k in 0..n {
                response[k] += q;
                let u = r * force[k];
                let nq = phi[0][0] * q + phi[0][1] * v + gamma[0] * u;
                let nv = phi[1][0] * q + phi[1][1] * v + gamma[1] * u;
                q = nq;
                v = nv;
            }
        }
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
        let options = HammerOptions::default();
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

    /// Averaged H1 of five hits against the closed-form receptance of the 2-DOF chain.
    #[test]
    fn averaged_h1_matches_the_closed_form_frf_and_coherence_is_one_at_resonance() {
        let rec = record(5, 4.5, 0.02, 0.002);
        let options = HammerOptions::default();
        let hits = find_hits(&rec.force, rec.fs, &options).unwrap();
        let frf = hammer_frf(&rec.force, &[&rec.response], rec.fs, &hits, &options).unwrap();
        let modes = chain_modes(0.02);
        assert_eq!(frf.hits, 5);
        let mut worst: f64 = 0.0;
        for (k, &f) in frf.frequencies_hz.iter().enumerate() {
            // Within 20 % of each resonance (the anti-resonance between them, where the
            // closed form is near zero, would turn any small error into a large relative one).
            if !modes.iter().any(|m| (f / m.0 - 1.0).abs() < 0.2) {
                continue;
            }
            let want = receptance(&modes, f);
            let got = frf.h1[0][k];
            // The ZOH force lags half a sample: compare with that delay taken off.
            let delay = Complex64::from_polar(1.0, PI * f / rec.fs);
            worst = worst.max((got * delay - want).norm() / want.norm());
        }
        assert!(worst < 0.02, "worst relative H1 error {worst}");
        let coh = frf.coherence.as_ref().unwrap();
        for &(fnat, _, _) in &modes {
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
            block_s: 2.0,
            exponential_tau_s: Some(tau),
            ..HammerOptions::default()
        };
        let hits = find_hits(&rec.force, rec.fs, &options).unwrap();
        assert_eq!(hits.hits.len(), 4);
        let frf = hammer_frf(&rec.force, &[&rec.response], rec.fs, &hits, &options).unwrap();
        let (f1, _, _) = chain_modes(zeta)[0];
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
        let modes = [(12.0, 0.03, 1.0)];
        let freqs: Vec<f64> = (0..400).map(|k| k as f64 * 0.1).collect();
        let h: Vec<Complex64> = freqs.iter().map(|&f| receptance(&modes, f)).collect();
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
    }
}
