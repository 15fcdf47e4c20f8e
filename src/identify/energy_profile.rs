//! A bounded summary of how a streamed record's energy is spread over time: the
//! mean-removed sum of squares of all channels in at most [`MAX_BINS`] consecutive bins.
//!
//! Bins start one sample long and are merged in pairs whenever the count would exceed
//! [`MAX_BINS`], so the profile of any record has between `MAX_BINS / 2` and `MAX_BINS` bins
//! of `2^m` samples. Each bin keeps the sum of squares (all channels) and each channel's sum,
//! of the samples minus their channel's first value; the mean of the whole record is removed
//! at the end from these sums, so the profile equals that of the mean-free record.
//!
//! It answers two questions the streaming identification needs before its second pass:
//! is the record a free decay ([`EnergyProfile::is_free_decay`], the rule of
//! [`super::pipeline::is_free_decay`] on bins) and where is its strongest event
//! ([`EnergyProfile::strongest_sample`]).

/// Most bins kept.
pub const MAX_BINS: usize = 4096;

/// Energy per time bin of a streamed record; see the module docs.
#[derive(Debug, Clone)]
pub struct EnergyProfile {
    channels: usize,
    bin_len: usize,
    /// Per bin: sum of squares (all channels), then each channel's sum.
    bins: Vec<f64>,
    /// Samples in the last (partial) bin.
    in_last: usize,
    offset: Option<Vec<f64>>,
    totals: Vec<f64>,
    samples: usize,
}

impl EnergyProfile {
    /// An empty profile of `channels` channels.
    pub fn new(channels: usize) -> Self {
        Self {
            channels,
            bin_len: 1,
            bins: Vec::with_capacity(MAX_BINS * (channels + 1)),
            in_last: 0,
            offset: None,
            totals: vec![0.0; channels],
            samples: 0,
        }
    }

    /// Samples seen so far.
    pub fn samples(&self) -> usize {
        self.samples
    }

    /// Appends a block (one slice per channel, equally long).
    pub fn push(&mut self, block: &[&[f64]]) {
        let l = self.channels;
        let m = block.first().map_or(0, |c| c.len());
        if m == 0 || block.len() != l {
            return;
        }
        let offset = self
            .offset
            .get_or_insert_with(|| block.iter().map(|c| c[0]).collect())
            .clone();
        let stride = l + 1;
        for t in 0..m {
            if self.bins.is_empty() || self.in_last == self.bin_len {
                if self.bins.len() / stride == MAX_BINS {
                    self.merge();
                }
                self.bins.extend(std::iter::repeat_n(0.0, stride));
                self.in_last = 0;
            }
            let base = self.bins.len() - stride;
            let mut sq = 0.0;
            for (c, x) in block.iter().enumerate() {
                let v = x[t] - offset[c];
                sq += v * v;
                self.bins[base + 1 + c] += v;
                self.totals[c] += v;
            }
            self.bins[base] += sq;
            self.in_last += 1;
            self.samples += 1;
        }
    }

    /// Halves the number of bins by adding neighbours.
    fn merge(&mut self) {
        let stride = self.channels + 1;
        let count = self.bins.len() / stride;
        let mut merged = Vec::with_capacity(self.bins.capacity());
        for pair in 0..count.div_ceil(2) {
            let a = &self.bins[2 * pair * stride..(2 * pair + 1) * stride];
            match self
                .bins
                .get((2 * pair + 1) * stride..(2 * pair + 2) * stride)
            {
                Some(b) => merged.extend(a.iter().zip(b).map(|(x, y)| x + y)),
                None => merged.extend_from_slice(a),
            }
        }
        // Merges happen when all MAX_BINS (an even number) bins are full, so every merged
        // bin is full too.
        self.bins = merged;
        self.bin_len *= 2;
        self.in_last = self.bin_len;
    }

    /// Mean-removed energy of each bin with its first sample index and length.
    fn energies(&self) -> Vec<(usize, usize, f64)> {
        let stride = self.channels + 1;
        let n = self.samples.max(1) as f64;
        let mu: Vec<f64> = self.totals.iter().map(|s| s / n).collect();
        let mu2: f64 = mu.iter().map(|m| m * m).sum();
        let count = self.bins.len() / stride;
        (0..count)
            .map(|b| {
                let bin = &self.bins[b * stride..(b + 1) * stride];
                let len = if b + 1 == count {
                    self.in_last
                } else {
                    self.bin_len
                };
                let cross: f64 = mu.iter().zip(&bin[1..]).map(|(m, s)| m * s).sum();
                let e = bin[0] - 2.0 * cross + len as f64 * mu2;
                (b * self.bin_len, len, e.max(0.0))
            })
            .collect()
    }

    /// The free-decay rule of [`super::pipeline::is_free_decay`]: the mean square of the last
    /// quarter below 5 % of that of the strongest eighth (bins assigned by their first sample).
    pub fn is_free_decay(&self) -> bool {
        let n = self.samples;
        if n < 16 {
            return false;
        }
        let e = self.energies();
        let block = |a: usize, b: usize| -> f64 {
            let (mut sum, mut len) = (0.0, 0usize);
            for &(start, l, v) in &e {
                if start >= a && start < b {
                    sum += v;
                    len += l;
                }
            }
            if len == 0 { 0.0 } else { sum / len as f64 }
        };
        let strongest = (0..8)
            .map(|i| block(i * n / 8, (i + 1) * n / 8))
            .fold(0.0, f64::max);
        strongest > 0.0 && block(3 * n / 4, n) < 0.05 * strongest
    }

    /// The middle sample of the bin with the largest mean square (0 for an empty profile).
    pub fn strongest_sample(&self) -> usize {
        self.energies()
            .into_iter()
            .filter(|(_, l, _)| *l > 0)
            .max_by(|a, b| (a.2 / a.1 as f64).total_cmp(&(b.2 / b.1 as f64)))
            .map_or(0, |(start, l, _)| start + l / 2)
    }

    /// Samples per bin.
    pub fn bin_len(&self) -> usize {
        self.bin_len
    }
}

#[cfg(test)]
mod tests {
    use super::super::pipeline::is_free_decay;
    use super::*;

    fn decay(n: usize, onset: usize, offset: f64) -> Vec<f64> {
        (0..n)
            .map(|k| {
                let t = k as f64 - onset as f64;
                let v = if t >= 0.0 {
                    (-t / 400.0).exp() * (0.3 * t).sin()
                } else {
                    0.0
                };
                offset + v + 1e-3 * ((k * 7919 % 101) as f64 / 101.0 - 0.5)
            })
            .collect()
    }

    #[test]
    fn finds_the_event_and_agrees_with_the_in_memory_rule_through_merges() {
        for (n, onset) in [(7680, 1000), (50_000, 31_000), (123_457, 2_000)] {
            let a = decay(n, onset, 9.81);
            let b: Vec<f64> = decay(n, onset, -1.0).iter().map(|v| 0.5 * v).collect();
            let mut p = EnergyProfile::new(2);
            for (ca, cb) in a.chunks(1000).zip(b.chunks(1000)) {
                p.push(&[ca, cb]);
            }
            assert_eq!(p.samples(), n);
            assert!(p.bins.len() / 3 <= MAX_BINS);
            let centred = |x: &[f64]| {
                let m = x.iter().sum::<f64>() / x.len() as f64;
                x.iter().map(|v| v - m).collect::<Vec<_>>()
            };
            let (a0, b0) = (centred(&a), centred(&b));
            assert_eq!(p.is_free_decay(), is_free_decay(&[&a0, &b0]), "{n}");
            // The strongest bin lies within a few time constants after the onset.
            let s = p.strongest_sample();
            assert!(
                s + p.bin_len() >= onset && s < onset + 400 + p.bin_len(),
                "{n}: {s}"
            );
        }
        // Stationary noise is not a free decay.
        let noise: Vec<f64> = (0..20_000)
            .map(|k| ((k * 7919 % 101) as f64) - 50.0)
            .collect();
        let mut p = EnergyProfile::new(1);
        p.push(&[&noise]);
        assert!(!p.is_free_decay());
    }
}
