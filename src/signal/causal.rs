//! Causal (one-pass, stateful) filtering and decimation of multichannel blocks, for records
//! streamed block by block.
//!
//! The in-memory pipeline filters zero-phase (forward and backward, [`SosFilter::filtfilt`]),
//! which needs the whole record. A stream can only be filtered forward: [`CausalFilter`]
//! runs the same second-order sections (direct form II transposed) once, keeping each
//! channel's section states between blocks, so that filtering a record in blocks of any
//! length gives exactly the result of filtering it in one go. Each channel starts from the
//! steady state for a constant input equal to its first sample (like SciPy's `lfilter_zi`),
//! so an accelerometer offset does not ring through a high-pass.
//!
//! [`CausalFilter::twice`] runs the sections twice forward: the magnitude response is then
//! `|H|^2`, exactly that of the zero-phase filter, and what differs is only a phase lag.
//! The lag is the same for every channel, so cross-spectra, correlation functions (their
//! spectral weighting is `|H|^4` either way), relative phases and amplitudes are unchanged;
//! only the signals' time origin shifts by the group delay, and the start-up transient
//! differs from `filtfilt`'s reflected edges.
//!
//! [`CausalDecimator`] is the streaming counterpart of [`super::decimate()`]: the same
//! order-8 Butterworth anti-alias low-pass at 0.8 times the new Nyquist frequency, run twice
//! forward, then every `factor`-th sample, counted across block boundaries.

use crate::error::{Error, Result};

use super::butterworth::{FilterBand, SosFilter, butterworth};
use super::decimate::ANTI_ALIAS_FRACTION;

/// A second-order-section filter applied causally to several channels, block by block.
#[derive(Debug, Clone)]
pub struct CausalFilter {
    filter: SosFilter,
    /// Per channel, per section, the two states `(z1, z2)`; `None` until the first sample.
    states: Vec<Option<Vec<[f64; 2]>>>,
}

impl CausalFilter {
    /// A filter for `channels` channels.
    pub fn new(filter: SosFilter, channels: usize) -> Self {
        Self {
            filter,
            states: vec![None; channels],
        }
    }

    /// `filter` run twice forward (magnitude `|H|^2`, like the zero-phase filter), for
    /// `channels` channels.
    pub fn twice(filter: SosFilter, channels: usize) -> Self {
        let mut sections = filter.sections.clone();
        sections.extend_from_slice(&filter.sections);
        Self::new(
            SosFilter {
                sections,
                sample_rate_hz: filter.sample_rate_hz,
            },
            channels,
        )
    }

    /// The filter design (the sections actually run).
    pub fn design(&self) -> &SosFilter {
        &self.filter
    }

    /// Filters channel `ch` of the next block in place.
    pub fn process(&mut self, ch: usize, x: &mut [f64]) {
        let Some(&x0) = x.first() else { return };
        let sections = &self.filter.sections;
        let states = self.states[ch].get_or_insert_with(|| {
            // Steady state for a constant input x0 (see `SosFilter::filter_in_place`).
            let mut level = x0;
            sections
                .iter()
                .map(|s| {
                    let g = (s.b[0] + s.b[1] + s.b[2]) / (1.0 + s.a[0] + s.a[1]);
                    let z = [(g - s.b[0]) * level, (s.b[2] - s.a[1] * g) * level];
                    level *= g;
                    z
                })
                .collect()
        });
        for (s, z) in sections.iter().zip(states.iter_mut()) {
            let [b0, b1, b2] = s.b;
            let [a1, a2] = s.a;
            let [mut z1, mut z2] = *z;
            for v in x.iter_mut() {
                let xin = *v;
                let y = b0 * xin + z1;
                z1 = b1 * xin - a1 * y + z2;
                z2 = b2 * xin - a2 * y;
                *v = y;
            }
            *z = [z1, z2];
        }
    }
}

/// Anti-aliased decimation of several channels, block by block.
#[derive(Debug, Clone)]
pub struct CausalDecimator {
    factor: usize,
    filter: Option<CausalFilter>,
    /// Samples to skip at the start of the next block before the next kept one.
    phase: usize,
}

impl CausalDecimator {
    /// Decimation of `channels` channels sampled at `sample_rate_hz` by `factor` (1 passes
    /// the samples through unchanged).
    pub fn new(factor: usize, sample_rate_hz: f64, channels: usize) -> Result<Self> {
        if factor == 0 {
            return Err(Error::parameter(
                "decimate",
                "the factor must be at least 1",
            ));
        }
        let filter = if factor > 1 {
            let cutoff = ANTI_ALIAS_FRACTION * sample_rate_hz / (2.0 * factor as f64);
            Some(CausalFilter::twice(
                butterworth(8, FilterBand::LowPass { cutoff_hz: cutoff }, sample_rate_hz)?,
                channels,
            ))
        } else {
            None
        };
        Ok(Self {
            factor,
            filter,
            phase: 0,
        })
    }

    /// The decimation factor.
    pub fn factor(&self) -> usize {
        self.factor
    }

    /// Filters and decimates the next block (one vector per channel, equally long) in
    /// place: each vector is replaced by its kept samples.
    pub fn process(&mut self, block: &mut [Vec<f64>]) {
        let len = block.first().map_or(0, |c| c.len());
        if self.factor == 1 || len == 0 {
            return;
        }
        for (ch, x) in block.iter_mut().enumerate() {
            if let Some(f) = &mut self.filter {
                f.process(ch, x);
            }
            let mut w = 0;
            let mut r = self.phase;
            while r < len {
                x[w] = x[r];
                w += 1;
                r += self.factor;
            }
            x.truncate(w);
        }
        // Next kept sample, counted from the start of the next block.
        let kept_last =
            self.phase + self.factor * ((len - 1 - self.phase.min(len - 1)) / self.factor);
        self.phase = if self.phase >= len {
            self.phase - len
        } else {
            kept_last + self.factor - len
        };
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::signal::welch::tests::gaussian_noise;

    #[test]
    fn blockwise_filtering_equals_one_pass_and_steady_start_has_no_transient() {
        let fs = 100.0;
        let x: Vec<f64> = gaussian_noise(3000, 1.0, 5)
            .iter()
            .map(|v| v + 9.81)
            .collect();
        let hp = butterworth(4, FilterBand::HighPass { cutoff_hz: 0.5 }, fs).unwrap();
        let mut whole = x.clone();
        hp.filter_in_place(&mut whole, true);
        let mut f = CausalFilter::new(hp.clone(), 1);
        let mut out = Vec::new();
        let mut start = 0;
        for len in [1, 2, 17, 500, 1000, 3000] {
            let end = (start + len).min(x.len());
            let mut b = x[start..end].to_vec();
            f.process(0, &mut b);
            out.extend(b);
            start = end;
        }
        assert_eq!(out.len(), x.len());
        for (a, b) in out.iter().zip(&whole) {
            assert!((a - b).abs() < 1e-12, "{a} {b}");
        }
        // A constant input stays constant times the DC gain (zero for a high-pass) from the
        // first sample on.
        let mut c = vec![9.81; 50];
        CausalFilter::new(hp, 1).process(0, &mut c);
        assert!(c.iter().all(|v| v.abs() < 1e-9), "{c:?}");
    }

    #[test]
    fn decimator_keeps_every_factor_th_sample_across_blocks_and_passes_low_frequencies() {
        let fs = 128.0;
        let n = 128 * 20;
        let x: Vec<f64> = (0..n)
            .map(|k| (2.0 * std::f64::consts::PI * 1.0 * k as f64 / fs).sin())
            .collect();
        let one = {
            let mut d = CausalDecimator::new(4, fs, 1).unwrap();
            let mut b = vec![x.clone()];
            d.process(&mut b);
            b.pop().unwrap()
        };
        assert_eq!(one.len(), n / 4);
        let mut d = CausalDecimator::new(4, fs, 1).unwrap();
        let mut pieces = Vec::new();
        let mut start = 0;
        for len in [1, 2, 3, 5, 7, 100, 1001, 5000] {
            let end = (start + len).min(n);
            let mut b = vec![x[start..end].to_vec()];
            d.process(&mut b);
            pieces.extend(b.pop().unwrap());
            start = end;
        }
        assert_eq!(pieces, one);
        // 1 Hz is deep in the pass band (cutoff 12.8 Hz): amplitude kept.
        let amp = one[200..].iter().fold(0.0f64, |m, v| m.max(v.abs()));
        assert!((amp - 1.0).abs() < 1e-3, "{amp}");
        // Twice forward has the zero-phase filter's magnitude |H|^2 at every frequency.
        let lp = butterworth(8, FilterBand::LowPass { cutoff_hz: 12.8 }, fs).unwrap();
        let two = CausalFilter::twice(lp.clone(), 1);
        for f in [1.0, 10.0, 12.8, 14.0, 20.0] {
            let want = lp.response(f).norm_sqr();
            let got = two.design().response(f).norm();
            assert!((got - want).abs() < 1e-12, "{f}: {got} vs {want}");
        }
        assert!(CausalDecimator::new(0, fs, 1).is_err());
    }
}
