//! Butterworth IIR filters designed by the bilinear transform, as second-order sections.
//!
//! The analog prototype of order `n` has its poles on the unit circle,
//! `p_k = exp(i pi (2k + n + 1) / 2n)`; low-pass, high-pass and band-pass filters follow by
//! the usual frequency transformations with the band edges pre-warped,
//! `W = 2 fs tan(pi f / fs)`, so that the digital filter has exactly the analog response at
//! the warped frequency: `H(e^{i 2 pi f / fs}) = H_a(i W(f))` (Oppenheim & Schafer,
//! *Discrete-Time Signal Processing*, 3rd ed., sec. 7.2). Poles are mapped one by one,
//! `z = (2 fs + s) / (2 fs - s)`, and paired into second-order sections, which keeps narrow
//! band-pass filters at low normalised frequency numerically sound where a single
//! high-order polynomial would not be. Each section is scaled to unit gain at the pass-band
//! reference point (DC, Nyquist or the band centre), so the cascade has unit gain there and
//! no section amplifies much.

use std::f64::consts::PI;

use realfft::num_complex::Complex64;

use crate::error::{Error, Result};

/// Which frequencies a filter passes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum FilterBand {
    /// Passes below `cutoff_hz` (the -3 dB point).
    LowPass {
        /// -3 dB frequency in Hz.
        cutoff_hz: f64,
    },
    /// Passes above `cutoff_hz` (the -3 dB point).
    HighPass {
        /// -3 dB frequency in Hz.
        cutoff_hz: f64,
    },
    /// Passes between the two -3 dB points.
    BandPass {
        /// Lower -3 dB frequency in Hz.
        low_hz: f64,
        /// Upper -3 dB frequency in Hz.
        high_hz: f64,
    },
}

/// One second-order section `(b0 + b1 z^-1 + b2 z^-2) / (1 + a1 z^-1 + a2 z^-2)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Biquad {
    /// Numerator coefficients `b0, b1, b2`.
    pub b: [f64; 3],
    /// Denominator coefficients `a1, a2` (`a0 = 1`).
    pub a: [f64; 2],
}

impl Biquad {
    fn response(&self, z_inv: Complex64) -> Complex64 {
        let z2 = z_inv * z_inv;
        (self.b[0] + self.b[1] * z_inv + self.b[2] * z2)
            / (1.0 + self.a[0] * z_inv + self.a[1] * z2)
    }

    /// Steady-state gain for a constant input.
    fn dc_gain(&self) -> f64 {
        (self.b[0] + self.b[1] + self.b[2]) / (1.0 + self.a[0] + self.a[1])
    }
}

/// A cascade of second-order sections with its sample rate.
#[derive(Debug, Clone, PartialEq)]
pub struct SosFilter {
    /// The sections, applied in order.
    pub sections: Vec<Biquad>,
    /// Sample rate in Hz the filter was designed for.
    pub sample_rate_hz: f64,
}

/// Designs a Butterworth filter of `order` (1 to 12; a band-pass of order `n` has `2n` poles).
pub fn butterworth(order: usize, band: FilterBand, sample_rate_hz: f64) -> Result<SosFilter> {
    if !(1..=12).contains(&order) {
        return Err(Error::parameter(
            "filter order",
            format!("must be between 1 and 12, got {order}"),
        ));
    }
    if !(sample_rate_hz.is_finite() && sample_rate_hz > 0.0) {
        return Err(Error::parameter(
            "sample rate",
            format!("must be a positive number of Hz, got {sample_rate_hz}"),
        ));
    }
    let nyquist = sample_rate_hz / 2.0;
    let check = |name: &str, f: f64| -> Result<f64> {
        if f.is_finite() && f > 0.0 && f < nyquist {
            Ok(2.0 * sample_rate_hz * (PI * f / sample_rate_hz).tan())
        } else {
            Err(Error::parameter(
                name,
                format!("must be between 0 and the Nyquist frequency {nyquist} Hz, got {f} Hz"),
            ))
        }
    };
    let fs2 = 2.0 * sample_rate_hz;
    let prototype: Vec<Complex64> = (0..order)
        .map(|k| Complex64::from_polar(1.0, PI * (2 * k + order + 1) as f64 / (2 * order) as f64))
        .collect();
    let bilinear = |s: Complex64| (fs2 + s) / (fs2 - s);
    let (poles, numerator, reference): (Vec<Complex64>, [f64; 3], Complex64) = match band {
        FilterBand::LowPass { cutoff_hz } => {
            let wc = check("low-pass cutoff", cutoff_hz)?;
            (
                prototype.iter().map(|&p| bilinear(p * wc)).collect(),
                [1.0, 2.0, 1.0],
                Complex64::new(1.0, 0.0),
            )
        }
        FilterBand::HighPass { cutoff_hz } => {
            let wc = check("high-pass cutoff", cutoff_hz)?;
            (
                prototype.iter().map(|&p| bilinear(wc / p)).collect(),
                [1.0, -2.0, 1.0],
                Complex64::new(-1.0, 0.0),
            )
        }
        FilterBand::BandPass { low_hz, high_hz } => {
            let w1 = check("band-pass lower edge", low_hz)?;
            let w2 = check("band-pass upper edge", high_hz)?;
            if w2 <= w1 {
                return Err(Error::parameter(
                    "band-pass edges",
                    format!("the lower edge {low_hz} Hz must be below the upper edge {high_hz} Hz"),
                ));
            }
            let (w0sq, bw) = (w1 * w2, w2 - w1);
            let mut poles = Vec::with_capacity(2 * order);
            for &p in &prototype {
                let pb = p * bw;
                let root = (pb * pb - 4.0 * w0sq).sqrt();
                poles.push(bilinear((pb + root) / 2.0));
                poles.push(bilinear((pb - root) / 2.0));
            }
            let w0_digital = 2.0 * (w0sq.sqrt() / fs2).atan();
            (
                poles,
                [1.0, 0.0, -1.0],
                Complex64::from_polar(1.0, -w0_digital),
            )
        }
    };
    let mut sections = Vec::new();
    for den in pair_poles(&poles) {
        // A first-order section (odd low/high-pass order) has a single zero.
        let num = if den[1] == 0.0 && !matches!(band, FilterBand::BandPass { .. }) {
            [1.0, numerator[1] / 2.0, 0.0]
        } else {
            numerator
        };
        let mut s = Biquad { b: num, a: den };
        let gain = s.response(reference).norm();
        s.b.iter_mut().for_each(|b| *b /= gain);
        sections.push(s);
    }
    Ok(SosFilter {
        sections,
        sample_rate_hz,
    })
}

/// Pairs digital poles into real denominators `[a1, a2]`: conjugate pairs first, then real
/// poles two by two, a single left-over real pole as a first-order section (`a2 = 0`).
fn pair_poles(poles: &[Complex64]) -> Vec<[f64; 2]> {
    let mut out = Vec::new();
    let mut reals = Vec::new();
    for z in poles {
        if z.im.abs() <= 1e-12 * z.norm().max(1.0) {
            reals.push(z.re);
        } else if z.im > 0.0 {
            out.push([-2.0 * z.re, z.norm_sqr()]);
        }
    }
    reals.sort_by(f64::total_cmp);
    for pair in reals.chunks(2) {
        match pair {
            [r1, r2] => out.push([-(r1 + r2), r1 * r2]),
            [r] => out.push([-r, 0.0]),
            _ => {}
        }
    }
    out
}

impl SosFilter {
    /// Complex frequency response at `f_hz`.
    pub fn response(&self, f_hz: f64) -> Complex64 {
        let z_inv = Complex64::from_polar(1.0, -2.0 * PI * f_hz / self.sample_rate_hz);
        self.sections.iter().map(|s| s.response(z_inv)).product()
    }

    /// Largest pole radius (how slowly the impulse response dies out).
    pub fn max_pole_radius(&self) -> f64 {
        self.sections
            .iter()
            .map(|s| {
                let [a1, a2] = s.a;
                let disc = a1 * a1 - 4.0 * a2;
                if disc < 0.0 {
                    a2.sqrt()
                } else {
                    let r = disc.sqrt();
                    ((-a1 + r) / 2.0).abs().max(((-a1 - r) / 2.0).abs())
                }
            })
            .fold(0.0, f64::max)
    }

    /// Filters `x` in place (causal, direct form II transposed), starting from the
    /// steady state for a constant input equal to `x[0]` when `steady_start` is set, or from
    /// rest otherwise.
    pub fn filter_in_place(&self, x: &mut [f64], steady_start: bool) {
        let Some(&x0) = x.first() else { return };
        let mut level = x0;
        for s in &self.sections {
            let [b0, b1, b2] = s.b;
            let [a1, a2] = s.a;
            let (mut z1, mut z2) = if steady_start {
                // Steady state of the section for a constant input `level` with output
                // `g level`: z1 = (g - b0) level, z2 = (b2 - a2 g) level.
                let g = s.dc_gain();
                ((g - b0) * level, (b2 - a2 * g) * level)
            } else {
                (0.0, 0.0)
            };
            level *= s.dc_gain();
            for v in x.iter_mut() {
                let xin = *v;
                let y = b0 * xin + z1;
                z1 = b1 * xin - a1 * y + z2;
                z2 = b2 * xin - a2 * y;
                *v = y;
            }
        }
    }

    /// Zero-phase forward-backward filtering (the squared magnitude response, no phase
    /// shift), like MATLAB's and SciPy's `filtfilt`.
    ///
    /// Edges: the signal is extended at both ends by odd reflection about its end values
    /// (which continues both level and slope), and each pass starts from the steady state for
    /// its first value. The extension is long enough for the slowest pole to decay by 1e3
    /// (narrow band-pass filters ring for seconds), at least `3 (2 sections + 1)` samples as
    /// in SciPy, and at most `len - 1`.
    pub fn filtfilt(&self, x: &[f64]) -> Vec<f64> {
        self.filtfilt_many(&[x]).pop().unwrap_or_default()
    }

    /// [`SosFilter::filtfilt`] of several equally long signals at once. The channels are
    /// run in lockstep (four at a time), which hides the latency of the recursion: a biquad
    /// is a chain of dependent multiply-adds, and four independent chains keep the core busy.
    pub fn filtfilt_many(&self, channels: &[&[f64]]) -> Vec<Vec<f64>> {
        let mut out = Vec::with_capacity(channels.len());
        for group in channels.chunks(4) {
            out.extend(self.filtfilt_group(group));
        }
        out
    }

    fn pad_len(&self, n: usize) -> usize {
        let r = self.max_pole_radius();
        let settle = if r > 0.0 && r < 1.0 {
            ((1e3f64).ln() / -r.ln()).ceil() as usize
        } else {
            n
        };
        settle
            .max(3 * (2 * self.sections.len() + 1))
            .min(n.saturating_sub(1))
    }

    fn filtfilt_group(&self, group: &[&[f64]]) -> Vec<Vec<f64>> {
        let n = group[0].len();
        if n < 2 || group.iter().any(|c| c.len() != n) {
            return group.iter().map(|c| c.to_vec()).collect();
        }
        let pad = self.pad_len(n);
        let len = n + 2 * pad;
        let g = group.len();
        // Interleaved: sample t of channel c at t * 4 + c (unused lanes stay zero).
        let mut ext = vec![0.0; len * 4];
        for (c, x) in group.iter().enumerate() {
            let (first, last) = (x[0], x[n - 1]);
            for k in 0..pad {
                ext[k * 4 + c] = 2.0 * first - x[pad - k];
                ext[(pad + n + k) * 4 + c] = 2.0 * last - x[n - 2 - k];
            }
            for (t, v) in x.iter().enumerate() {
                ext[(pad + t) * 4 + c] = *v;
            }
        }
        self.filter_lanes(&mut ext, false);
        self.filter_lanes(&mut ext, true);
        (0..g)
            .map(|c| (0..n).map(|t| ext[(pad + t) * 4 + c]).collect())
            .collect()
    }

    /// Filters four interleaved lanes in place, forward or backward in time, each starting
    /// from the steady state for its first value.
    ///
    /// The whole cascade runs sample by sample (every section on sample `t` before sample
    /// `t + 1`) rather than section by section over the whole signal: the same operations in
    /// the same order for each section, so the same bits, but one pass over the buffer instead
    /// of one per section, and the recursions of different sections overlap in the core
    /// instead of each waiting on its own previous sample.
    fn filter_lanes(&self, ext: &mut [f64], backward: bool) {
        macro_rules! fixed {
            ($($k:literal)*) => {
                match self.sections.len() {
                    $($k => self.cascade_dispatch::<$k>(ext, backward),)*
                    _ => self.sectionwise_lanes(ext, backward),
                }
            };
        }
        fixed!(1 2 3 4 5 6 7 8);
    }

    /// [`SosFilter::cascade_lanes`] in the widest form the CPU runs: with AVX2 the four
    /// lanes are one register. The same operations in the same order (no fused
    /// multiply-add), so the results do not depend on the CPU.
    fn cascade_dispatch<const S: usize>(&self, ext: &mut [f64], backward: bool) {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: AVX2 support was just checked.
            unsafe {
                self.cascade_lanes_avx2::<S>(ext, backward);
            }
            return;
        }
        self.cascade_lanes::<S>(ext, backward);
    }

    /// [`SosFilter::cascade_lanes`] compiled for AVX2.
    ///
    /// # Safety
    /// The CPU must support AVX2 (checked by the caller at run time).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn cascade_lanes_avx2<const S: usize>(&self, ext: &mut [f64], backward: bool) {
        self.cascade_lanes::<S>(ext, backward);
    }

    /// The initial states `(z1, z2)` of every section for four lanes starting from
    /// `first`: each section in its steady state for the constant level the sections before
    /// it pass on (see [`SosFilter::filter_in_place`]).
    fn steady_states(&self, first: [f64; 4]) -> Vec<([f64; 4], [f64; 4])> {
        let mut level = first;
        self.sections
            .iter()
            .map(|s| {
                let [b0, _, b2] = s.b;
                let [_, a2] = s.a;
                let gdc = s.dc_gain();
                let mut z1 = [0.0; 4];
                let mut z2 = [0.0; 4];
                for c in 0..4 {
                    z1[c] = (gdc - b0) * level[c];
                    z2[c] = (b2 - a2 * gdc) * level[c];
                    level[c] *= gdc;
                }
                (z1, z2)
            })
            .collect()
    }

    fn first_lanes(ext: &[f64], backward: bool) -> [f64; 4] {
        let len = ext.len() / 4;
        let first = if backward { len - 1 } else { 0 };
        let mut level = [0.0; 4];
        level.copy_from_slice(&ext[first * 4..first * 4 + 4]);
        level
    }

    /// [`SosFilter::filter_lanes`] for `S` sections, the states on the stack.
    #[inline(always)]
    fn cascade_lanes<const S: usize>(&self, ext: &mut [f64], backward: bool) {
        if ext.len() < 4 {
            return;
        }
        let init = self.steady_states(Self::first_lanes(ext, backward));
        let mut z1 = [[0.0; 4]; S];
        let mut z2 = [[0.0; 4]; S];
        let mut coef = [([0.0; 3], [0.0; 2]); S];
        for k in 0..S {
            (z1[k], z2[k]) = init[k];
            coef[k] = (self.sections[k].b, self.sections[k].a);
        }
        // A plain loop (no closure), so that all of it is compiled for the caller's target
        // features.
        let len = ext.len() / 4;
        for i in 0..len {
            let t = if backward { len - 1 - i } else { i };
            let v = &mut ext[4 * t..4 * t + 4];
            let mut x = [v[0], v[1], v[2], v[3]];
            for k in 0..S {
                let ([b0, b1, b2], [a1, a2]) = coef[k];
                for c in 0..4 {
                    let xin = x[c];
                    let y = b0 * xin + z1[k][c];
                    z1[k][c] = b1 * xin - a1 * y + z2[k][c];
                    z2[k][c] = b2 * xin - a2 * y;
                    x[c] = y;
                }
            }
            v.copy_from_slice(&x);
        }
    }

    /// [`SosFilter::filter_lanes`] for any number of sections, one section at a time.
    fn sectionwise_lanes(&self, ext: &mut [f64], backward: bool) {
        if ext.len() < 4 {
            return;
        }
        let init = self.steady_states(Self::first_lanes(ext, backward));
        for (s, (mut z1, mut z2)) in self.sections.iter().zip(init) {
            let [b0, b1, b2] = s.b;
            let [a1, a2] = s.a;
            let mut step = |v: &mut [f64]| {
                for c in 0..4 {
                    let xin = v[c];
                    let y = b0 * xin + z1[c];
                    z1[c] = b1 * xin - a1 * y + z2[c];
                    z2[c] = b2 * xin - a2 * y;
                    v[c] = y;
                }
            };
            if backward {
                ext.chunks_exact_mut(4).rev().for_each(&mut step);
            } else {
                ext.chunks_exact_mut(4).for_each(&mut step);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Analog Butterworth squared magnitude at the pre-warped frequency (closed form).
    fn analytic_mag2(band: FilterBand, order: usize, f: f64, fs: f64) -> f64 {
        let warp = |f: f64| 2.0 * fs * (PI * f / fs).tan();
        let w = warp(f);
        let x = match band {
            FilterBand::LowPass { cutoff_hz } => w / warp(cutoff_hz),
            FilterBand::HighPass { cutoff_hz } => warp(cutoff_hz) / w,
            FilterBand::BandPass { low_hz, high_hz } => {
                let (w1, w2) = (warp(low_hz), warp(high_hz));
                (w * w - w1 * w2) / (w * (w2 - w1))
            }
        };
        1.0 / (1.0 + x.powi(2 * order as i32))
    }

    #[test]
    fn magnitude_matches_closed_form_butterworth() {
        let fs = 128.0;
        let bands = [
            FilterBand::LowPass { cutoff_hz: 10.0 },
            FilterBand::HighPass { cutoff_hz: 0.5 },
            FilterBand::BandPass {
                low_hz: 3.85,
                high_hz: 4.15,
            },
            FilterBand::BandPass {
                low_hz: 0.5,
                high_hz: 50.0,
            },
        ];
        for band in bands {
            for order in 1..=8 {
                let f = butterworth(order, band, fs).unwrap();
                for k in 1..640 {
                    let freq = k as f64 * 0.1;
                    let got = f.response(freq).norm_sqr();
                    let want = analytic_mag2(band, order, freq, fs);
                    assert!(
                        (got - want).abs() < 1e-9 * want.max(1e-3),
                        "{band:?} order {order} at {freq} Hz: {got} vs {want}"
                    );
                }
            }
        }
    }

    #[test]
    fn second_order_low_pass_phase_matches_analog() {
        // H(s) = 1 / (x^2 + sqrt2 x + 1) with x = s / Wc, evaluated at s = i W(f).
        let (fs, fc) = (100.0, 8.0);
        let f = butterworth(2, FilterBand::LowPass { cutoff_hz: fc }, fs).unwrap();
        let warp = |f: f64| 2.0 * fs * (PI * f / fs).tan();
        for k in 1..49 {
            let freq = k as f64;
            let x = Complex64::new(0.0, warp(freq) / warp(fc));
            let want = 1.0 / (x * x + 2f64.sqrt() * x + 1.0);
            let got = f.response(freq);
            assert!((got - want).norm() < 1e-10, "{freq}: {got} vs {want}");
        }
        // Band-pass: zero phase at the band centre.
        let bp = butterworth(
            4,
            FilterBand::BandPass {
                low_hz: 3.8,
                high_hz: 4.2,
            },
            128.0,
        )
        .unwrap();
        let warp = |f: f64| 2.0 * 128.0 * (PI * f / 128.0).tan();
        let w0 = (warp(3.8) * warp(4.2)).sqrt();
        let f0 = 128.0 / PI * (w0 / 256.0).atan();
        let h = bp.response(f0);
        assert!((h - Complex64::new(1.0, 0.0)).norm() < 1e-9, "{h}");
    }

    #[test]
    fn filtfilt_has_zero_phase_and_squared_gain() {
        let fs = 128.0;
        let bp = butterworth(
            2,
            FilterBand::BandPass {
                low_hz: 3.0,
                high_hz: 5.0,
            },
            fs,
        )
        .unwrap();
        let n = 128 * 60;
        let f0 = 4.4;
        let x: Vec<f64> = (0..n)
            .map(|k| (2.0 * PI * f0 * k as f64 / fs + 0.3).sin())
            .collect();
        let y = bp.filtfilt(&x);
        let g = bp.response(f0).norm_sqr();
        // Away from the edges the output is the input scaled by |H|^2, with no shift.
        for k in (n / 4)..(3 * n / 4) {
            assert!(
                (y[k] - g * x[k]).abs() < 1e-6,
                "{k}: {} vs {}",
                y[k],
                g * x[k]
            );
        }
        // The narrow band-pass rings for about a second after each edge; past that, exact.
        for k in (2 * 128..n / 4).chain(3 * n / 4..n - 2 * 128) {
            assert!(
                (y[k] - g * x[k]).abs() < 1e-3,
                "{k}: {} vs {}",
                y[k],
                g * x[k]
            );
        }
    }

    #[test]
    fn odd_extension_keeps_a_ramp_exact_at_the_edges() {
        // Odd reflection continues level and slope, so a low-pass leaves a ramp untouched
        // right up to the first and last samples (zero padding would pull the ends to 0).
        let lp = butterworth(4, FilterBand::LowPass { cutoff_hz: 2.0 }, 100.0).unwrap();
        let x: Vec<f64> = (0..400).map(|k| 1.0 + 0.01 * k as f64).collect();
        let y = lp.filtfilt(&x);
        // The steady start matches the level, not the slope: the ramp's start-up transient
        // has decayed by 1e3 over the extension, leaving ~1e-5.
        for (a, b) in y.iter().zip(&x) {
            assert!((a - b).abs() < 1e-4, "{a} vs {b}");
        }
        // Without the extension (filtering from rest) the ends are pulled far off.
        let mut naive = x.clone();
        lp.filter_in_place(&mut naive, false);
        assert!((naive[0] - x[0]).abs() > 0.5);
    }

    #[test]
    fn lockstep_filtering_equals_one_channel_at_a_time() {
        let bp = butterworth(
            3,
            FilterBand::BandPass {
                low_hz: 1.0,
                high_hz: 3.0,
            },
            50.0,
        )
        .unwrap();
        let chans: Vec<Vec<f64>> = (0..6)
            .map(|c| {
                (0..500)
                    .map(|k| ((k * (c + 3)) % 17) as f64 - 8.0)
                    .collect()
            })
            .collect();
        let refs: Vec<&[f64]> = chans.iter().map(|c| c.as_slice()).collect();
        let many = bp.filtfilt_many(&refs);
        for (c, x) in chans.iter().enumerate() {
            // Reference: the plain scalar path (extend, filter, reverse, filter, reverse).
            let n = x.len();
            let pad = bp.pad_len(n);
            let mut ext: Vec<f64> = (1..=pad).rev().map(|k| 2.0 * x[0] - x[k]).collect();
            ext.extend_from_slice(x);
            ext.extend((1..=pad).map(|k| 2.0 * x[n - 1] - x[n - 1 - k]));
            bp.filter_in_place(&mut ext, true);
            ext.reverse();
            bp.filter_in_place(&mut ext, true);
            ext.reverse();
            for (a, b) in many[c].iter().zip(&ext[pad..pad + n]) {
                assert!((a - b).abs() < 1e-12, "channel {c}: {a} vs {b}");
            }
        }
    }

    #[test]
    fn steady_start_passes_a_constant_through_a_low_pass() {
        let lp = butterworth(4, FilterBand::LowPass { cutoff_hz: 1.0 }, 100.0).unwrap();
        let y = lp.filtfilt(&[3.0; 500]);
        assert!(y.iter().all(|v| (v - 3.0).abs() < 1e-9));
    }

    #[test]
    fn design_rejects_bad_parameters() {
        let e = butterworth(4, FilterBand::LowPass { cutoff_hz: 80.0 }, 128.0).unwrap_err();
        assert!(e.to_string().contains("Nyquist"), "{e}");
        assert!(butterworth(0, FilterBand::LowPass { cutoff_hz: 1.0 }, 128.0).is_err());
        let e = butterworth(
            2,
            FilterBand::BandPass {
                low_hz: 5.0,
                high_hz: 4.0,
            },
            128.0,
        )
        .unwrap_err();
        assert!(e.to_string().contains("below"), "{e}");
    }

    #[test]
    fn the_cascade_gives_the_section_by_section_bits() {
        // Pseudo-random lanes; every band and order, both directions.
        let mut rng = crate::synth::prng::Xoshiro256PlusPlus::seed_from_u64(7);
        let ext: Vec<f64> = (0..4 * 3000).map(|_| rng.uniform() - 0.5 + 3.0).collect();
        let bands = [
            FilterBand::LowPass { cutoff_hz: 10.0 },
            FilterBand::HighPass { cutoff_hz: 0.5 },
            FilterBand::BandPass {
                low_hz: 3.85,
                high_hz: 4.15,
            },
        ];
        for band in bands {
            for order in 1..=12 {
                let f = butterworth(order, band, 128.0).unwrap();
                for backward in [false, true] {
                    let mut fast = ext.clone();
                    f.filter_lanes(&mut fast, backward);
                    if f.sections.len() <= 8 {
                        let mut portable = ext.clone();
                        match f.sections.len() {
                            1 => f.cascade_lanes::<1>(&mut portable, backward),
                            2 => f.cascade_lanes::<2>(&mut portable, backward),
                            3 => f.cascade_lanes::<3>(&mut portable, backward),
                            4 => f.cascade_lanes::<4>(&mut portable, backward),
                            5 => f.cascade_lanes::<5>(&mut portable, backward),
                            6 => f.cascade_lanes::<6>(&mut portable, backward),
                            7 => f.cascade_lanes::<7>(&mut portable, backward),
                            _ => f.cascade_lanes::<8>(&mut portable, backward),
                        }
                        assert!(
                            portable
                                .iter()
                                .zip(&fast)
                                .all(|(a, b)| a.to_bits() == b.to_bits())
                        );
                    }
                    let mut slow = ext.clone();
                    f.sectionwise_lanes(&mut slow, backward);
                    assert!(
                        fast.iter()
                            .zip(&slow)
                            .all(|(a, b)| a.to_bits() == b.to_bits()),
                        "{band:?} order {order} backward {backward}"
                    );
                }
            }
        }
    }
}
