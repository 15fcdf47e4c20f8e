//! Output correlation functions `R_k = E[y(t + k) y(t)^T]` for lags `0..=max_lag`, computed
//! with FFTs, in memory or streaming.
//!
//! The record is split into segments of `segment_len` samples (the whole record in memory),
//! each zero-padded to at least `segment_len + max_lag` so that the circular correlation has
//! no wrap-around, and the lag products are summed over segments. Lag `k` of a segment of
//! length `M` has `M - k` products; dividing by the total count gives the unbiased estimate
//! (Bendat & Piersol, *Random Data*, sec. 11.4.2). Products across segment boundaries are
//! left out, which loses a fraction `max_lag / segment_len` of the data but biases nothing.
//! These are the correlations SSI-cov builds its block Toeplitz matrix from
//! (Peeters & De Roeck 1999, Mech. Syst. Signal Process. 13(6)).
//!
//! The trap: for a *free decay* (an impulse test) the unbiased estimate is the wrong one.
//! The sum of lag products of a decayed record is already `~ exp(lambda k)`; dividing by
//! `M - k` multiplies it by `M / (M - k) ~ exp(k / M)` and takes `1 / (2 pi f T)` off the
//! damping ratio (0.0017 at 1.6 Hz in 60 s, a tenth of a 2 % damping). For free decays use
//! [`CorrelationEstimator::Biased`] (divide by `M`), for stationary random response
//! [`CorrelationEstimator::Unbiased`].

/// How lag products are normalised.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum CorrelationEstimator {
    /// Divide lag `k` by its number of products `M - k` (stationary random response).
    Unbiased,
    /// Divide every lag by `M` (free decays, where the record holds the whole response).
    Biased,
}

use std::sync::Arc;

use realfft::num_complex::Complex64;
use realfft::{ComplexToReal, RealFftPlanner, RealToComplex};

use crate::error::{Error, Result};

/// Correlation matrices for lags `0..=max_lag`.
#[derive(Debug, Clone, PartialEq)]
pub struct CorrelationMatrix {
    /// Number of channels `l`.
    pub channels: usize,
    /// Largest lag in samples.
    pub max_lag: usize,
    /// Lag-major `l x l` row-major matrices: `values[(k l + i) l + j] = E[y_i(t + k) y_j(t)]`.
    pub values: Vec<f64>,
}

impl CorrelationMatrix {
    /// `R_k[i][j]`.
    pub fn get(&self, k: usize, i: usize, j: usize) -> f64 {
        self.values[(k * self.channels + i) * self.channels + j]
    }
}

/// Correlation functions of equally long channels, for lags `0..=max_lag`.
pub fn correlation_functions(
    channels: &[&[f64]],
    max_lag: usize,
    estimator: CorrelationEstimator,
) -> Result<CorrelationMatrix> {
    let len = channels.first().map_or(0, |c| c.len());
    let mut acc = CorrelationAccumulator::new(channels.len(), max_lag, len.max(1), estimator)?;
    acc.push(channels)?;
    acc.finish()
}

/// Streaming correlation estimator over non-overlapping segments.
pub struct CorrelationAccumulator {
    channels: usize,
    max_lag: usize,
    segment_len: usize,
    estimator: CorrelationEstimator,
    nfft: usize,
    forward: Arc<dyn RealToComplex<f64>>,
    inverse: Arc<dyn ComplexToReal<f64>>,
    pending: Vec<Vec<f64>>,
    sums: Vec<f64>,
    counts: Vec<f64>,
}

impl std::fmt::Debug for CorrelationAccumulator {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("CorrelationAccumulator")
            .field("channels", &self.channels)
            .field("max_lag", &self.max_lag)
            .field("segment_len", &self.segment_len)
            .finish()
    }
}

impl CorrelationAccumulator {
    /// A new accumulator; `segment_len` must exceed `max_lag`.
    pub fn new(
        channels: usize,
        max_lag: usize,
        segment_len: usize,
        estimator: CorrelationEstimator,
    ) -> Result<Self> {
        if channels == 0 {
            return Err(Error::parameter("channels", "need at least one channel"));
        }
        if segment_len <= max_lag {
            return Err(Error::parameter(
                "correlation lags",
                format!(
                    "the largest lag ({max_lag} samples) must be shorter than the record or \
                     segment ({segment_len} samples)"
                ),
            ));
        }
        let nfft = (segment_len + max_lag + 1).next_power_of_two();
        let mut planner = RealFftPlanner::<f64>::new();
        Ok(Self {
            forward: planner.plan_fft_forward(nfft),
            inverse: planner.plan_fft_inverse(nfft),
            pending: vec![Vec::new(); channels],
            sums: vec![0.0; (max_lag + 1) * channels * channels],
            counts: vec![0.0; max_lag + 1],
            channels,
            max_lag,
            segment_len,
            estimator,
            nfft,
        })
    }

    /// Appends a block: one slice per channel, all of the same length.
    pub fn push(&mut self, block: &[&[f64]]) -> Result<()> {
        if block.len() != self.channels || block.iter().any(|c| c.len() != block[0].len()) {
            return Err(Error::parameter(
                "block",
                format!("expected {} channels of equal length", self.channels),
            ));
        }
        let len = block[0].len();
        let mut offset = 0;
        while offset < len {
            let take = (self.segment_len - self.pending[0].len()).min(len - offset);
            for (p, c) in self.pending.iter_mut().zip(block) {
                p.extend_from_slice(&c[offset..offset + take]);
            }
            offset += take;
            if self.pending[0].len() == self.segment_len {
                self.process_pending()?;
            }
        }
        Ok(())
    }

    fn process_pending(&mut self) -> Result<()> {
        let m = self.pending[0].len();
        if m <= self.max_lag {
            return Ok(());
        }
        let l = self.channels;
        let lines = self.nfft / 2 + 1;
        let mut spectra = vec![vec![Complex64::new(0.0, 0.0); lines]; l];
        let mut input = self.forward.make_input_vec();
        for (ch, spectrum) in spectra.iter_mut().enumerate() {
            input.fill(0.0);
            input[..m].copy_from_slice(&self.pending[ch]);
            self.forward
                .process(&mut input, spectrum)
                .map_err(|e| Error::analysis(format!("FFT failed: {e}")))?;
        }
        let mut cross = self.inverse.make_input_vec();
        let mut out = self.inverse.make_output_vec();
        let norm = 1.0 / self.nfft as f64;
        for i in 0..l {
            for j in 0..l {
                for ((c, a), b) in cross.iter_mut().zip(&spectra[i]).zip(&spectra[j]) {
                    *c = a * b.conj();
                }
                cross[0].im = 0.0;
                cross[lines - 1].im = 0.0;
                self.inverse
                    .process(&mut cross, &mut out)
                    .map_err(|e| Error::analysis(format!("inverse FFT failed: {e}")))?;
                for (k, v) in out.iter().take(self.max_lag + 1).enumerate() {
                    self.sums[(k * l + i) * l + j] += v * norm;
                }
            }
        }
        for k in 0..=self.max_lag {
            self.counts[k] += match self.estimator {
                CorrelationEstimator::Unbiased => (m - k) as f64,
                CorrelationEstimator::Biased => m as f64,
            };
        }
        for p in &mut self.pending {
            p.clear();
        }
        Ok(())
    }

    /// Processes what is left and returns the unbiased correlation matrices.
    pub fn finish(mut self) -> Result<CorrelationMatrix> {
        self.process_pending()?;
        if self.counts[self.max_lag] == 0.0 {
            return Err(Error::parameter(
                "correlation lags",
                format!(
                    "the record is too short for lags up to {} samples",
                    self.max_lag
                ),
            ));
        }
        let l = self.channels;
        let mut values = self.sums;
        for k in 0..=self.max_lag {
            for v in &mut values[k * l * l..(k + 1) * l * l] {
                *v /= self.counts[k];
            }
        }
        Ok(CorrelationMatrix {
            channels: l,
            max_lag: self.max_lag,
            values,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn matches_direct_sums_in_memory_and_streaming() {
        let n = 1500;
        let a: Vec<f64> = (0..n)
            .map(|k| ((k * 37 % 101) as f64 - 50.0) / 7.0)
            .collect();
        let b: Vec<f64> = (0..n)
            .map(|k| ((k * 53 % 97) as f64 - 48.0) / 5.0)
            .collect();
        let ch = [a.as_slice(), b.as_slice()];
        let r = correlation_functions(&ch, 30, CorrelationEstimator::Unbiased).unwrap();
        let biased = correlation_functions(&ch, 30, CorrelationEstimator::Biased).unwrap();
        assert!(
            (biased.get(30, 0, 1) - r.get(30, 0, 1) * (n - 30) as f64 / n as f64).abs() < 1e-12
        );
        for k in [0, 1, 17, 30] {
            for i in 0..2 {
                for j in 0..2 {
                    let direct: f64 =
                        (0..n - k).map(|t| ch[i][t + k] * ch[j][t]).sum::<f64>() / (n - k) as f64;
                    assert!((r.get(k, i, j) - direct).abs() < 1e-9, "{k} {i} {j}");
                }
            }
        }
        // Streaming over segments: each segment's lag products only.
        let mut acc =
            CorrelationAccumulator::new(2, 30, 500, CorrelationEstimator::Unbiased).unwrap();
        acc.push(&[&a[..700], &b[..700]]).unwrap();
        acc.push(&[&a[700..], &b[700..]]).unwrap();
        let s = acc.finish().unwrap();
        let k = 5;
        let mut sum = 0.0;
        for seg in 0..3 {
            let o = seg * 500;
            sum += (0..500 - k).map(|t| a[o + t + k] * b[o + t]).sum::<f64>();
        }
        assert!((s.get(k, 0, 1) - sum / (3 * (500 - k)) as f64).abs() < 1e-9);
        assert!(correlation_functions(&[&a[..10]], 10, CorrelationEstimator::Biased).is_err());
    }
}
