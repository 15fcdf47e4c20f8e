//! Correlation functions `R_k = E[y(t + k) y(t)^T]` of a whole record streamed block by
//! block, by direct lag products, in memory bounded by the largest lag.
//!
//! [`super::correlation_functions`] computes the same sums with FFTs on a record held in
//! memory; [`super::CorrelationAccumulator`] streams but drops the products that straddle
//! its segment boundaries. This accumulator keeps the last `max_lag` rows of the record, so
//! every lag product of the record is summed exactly once: for each new row `y(t)` and each
//! lag `k <= min(t, max_lag)` it adds `y(t) y(t - k)^T`. Cost `l^2 (max_lag + 1)` multiply-adds
//! per row (cheap at the decimated rates SSI-cov uses); memory `O(l^2 max_lag)`.
//!
//! Mean removal from running sums: with `S_i` the sum of channel `i`, `mu_i = S_i / n`, and
//! `A_i(k)`, `B_j(k)` the sums of the last `n - k` and first `n - k` samples,
//!
//! ```text
//! sum_t (y_i(t+k) - mu_i)(y_j(t) - mu_j) = P_ij(k) - mu_j A_i(k) - mu_i B_j(k) + (n - k) mu_i mu_j
//! ```
//!
//! where `A_i(k) = S_i - (first k samples)` and `B_j(k) = S_j - (last k samples)` come from
//! the first and the last `max_lag` rows, which are kept. To keep the products small (an
//! accelerometer's offset is often a thousand times its vibration), every sample has its
//! channel's first value subtracted before it is accumulated; the correction above makes
//! the result independent of that offset.

use crate::error::{Error, Result};

use super::correlation::{CorrelationEstimator, CorrelationMatrix};

/// Streaming lag-product correlation accumulator; see the module docs.
#[derive(Debug, Clone)]
pub struct LagCorrelationAccumulator {
    channels: usize,
    max_lag: usize,
    estimator: CorrelationEstimator,
    remove_mean: bool,
    /// Per channel, the provisional offset (first sample).
    offset: Option<Vec<f64>>,
    /// Per channel, the last up to `max_lag` offset samples followed by the current block.
    work: Vec<Vec<f64>>,
    /// Rows of history at the front of `work`.
    history: usize,
    /// Per channel, the first up to `max_lag` offset samples.
    head: Vec<Vec<f64>>,
    /// `sums[(k l + i) l + j] = sum_t y_i(t + k) y_j(t)` of offset samples.
    sums: Vec<f64>,
    totals: Vec<f64>,
    rows: usize,
}

impl LagCorrelationAccumulator {
    /// A new accumulator for lags `0..=max_lag`.
    pub fn new(
        channels: usize,
        max_lag: usize,
        estimator: CorrelationEstimator,
        remove_mean: bool,
    ) -> Result<Self> {
        if channels == 0 {
            return Err(Error::parameter("channels", "need at least one channel"));
        }
        Ok(Self {
            channels,
            max_lag,
            estimator,
            remove_mean,
            offset: None,
            work: vec![Vec::new(); channels],
            history: 0,
            head: vec![Vec::with_capacity(max_lag); channels],
            sums: vec![0.0; (max_lag + 1) * channels * channels],
            totals: vec![0.0; channels],
            rows: 0,
        })
    }

    /// Rows accumulated so far.
    pub fn rows(&self) -> usize {
        self.rows
    }

    /// Bytes held (history, head, sums), for memory reports.
    pub fn buffer_bytes(&self) -> usize {
        8 * (self.work.iter().map(|w| w.capacity()).sum::<usize>()
            + self.head.iter().map(|h| h.capacity()).sum::<usize>()
            + self.sums.len())
    }

    /// Appends a block: one slice per channel, all of the same length.
    pub fn push(&mut self, block: &[&[f64]]) -> Result<()> {
        let l = self.channels;
        if block.len() != l || block.iter().any(|c| c.len() != block[0].len()) {
            return Err(Error::parameter(
                "block",
                format!("expected {l} channels of equal length"),
            ));
        }
        let m = block[0].len();
        if m == 0 {
            return Ok(());
        }
        let offset = self
            .offset
            .get_or_insert_with(|| block.iter().map(|c| c[0]).collect())
            .clone();
        for ch in 0..l {
            let w = &mut self.work[ch];
            let start = w.len();
            w.extend(block[ch].iter().map(|v| v - offset[ch]));
            let new = &w[start..];
            self.totals[ch] += new.iter().sum::<f64>();
            let room = self.max_lag - self.head[ch].len();
            self.head[ch].extend(new.iter().take(room).copied());
        }
        let h = self.history;
        for k in 0..=self.max_lag {
            // New rows t = 0..m (at index h + t) pair with rows h + t - k >= 0.
            let first = k.saturating_sub(h);
            if first >= m {
                continue;
            }
            let len = m - first;
            for i in 0..l {
                let xi = &self.work[i][h + first..h + first + len];
                for j in 0..l {
                    let xj = &self.work[j][h + first - k..h + first - k + len];
                    self.sums[(k * l + i) * l + j] += dot(xi, xj);
                }
            }
        }
        self.rows += m;
        // Keep the last `max_lag` rows as history.
        let keep = (h + m).min(self.max_lag);
        for w in &mut self.work {
            let drop = w.len() - keep;
            w.drain(..drop);
        }
        self.history = keep;
        Ok(())
    }

    /// The correlation matrices for lags `0..=max_lag`.
    pub fn finish(self) -> Result<CorrelationMatrix> {
        let (l, n) = (self.channels, self.rows);
        if n <= self.max_lag {
            return Err(Error::parameter(
                "correlation lags",
                format!(
                    "the record ({n} samples) is too short for lags up to {} samples",
                    self.max_lag
                ),
            ));
        }
        let mu: Vec<f64> = self.totals.iter().map(|s| s / n as f64).collect();
        let mut values = self.sums;
        for k in 0..=self.max_lag {
            let count = (n - k) as f64;
            let denominator = match self.estimator {
                CorrelationEstimator::Unbiased => count,
                CorrelationEstimator::Biased => n as f64,
            };
            for i in 0..l {
                // Sum of y_i over t = k..n (all but the first k samples).
                let a_i = self.totals[i] - self.head[i][..k].iter().sum::<f64>();
                for j in 0..l {
                    // Sum of y_j over t = 0..n-k (all but the last k samples).
                    let w = &self.work[j];
                    let b_j = self.totals[j] - w[w.len() - k..].iter().sum::<f64>();
                    let v = &mut values[(k * l + i) * l + j];
                    if self.remove_mean {
                        *v += -mu[j] * a_i - mu[i] * b_j + count * mu[i] * mu[j];
                    } else {
                        // Undo the provisional offset: y = y' + c.
                        let c = self.offset.as_ref().map_or(0.0, |o| o[i]);
                        let d = self.offset.as_ref().map_or(0.0, |o| o[j]);
                        *v += d * a_i + c * b_j + count * c * d;
                    }
                    *v /= denominator;
                }
            }
        }
        Ok(CorrelationMatrix {
            channels: l,
            max_lag: self.max_lag,
            values,
        })
    }
}

/// Dot product with four independent partial sums (vectorises; no long dependency chain).
/// Shared with [`super::hankel`].
pub(super) fn dot(a: &[f64], b: &[f64]) -> f64 {
    let mut s = [0.0; 4];
    let (ca, cb) = (a.chunks_exact(4), b.chunks_exact(4));
    let (ra, rb) = (ca.remainder(), cb.remainder());
    for (x, y) in ca.zip(cb) {
        for q in 0..4 {
            s[q] += x[q] * y[q];
        }
    }
    let tail: f64 = ra.iter().zip(rb).map(|(x, y)| x * y).sum();
    (s[0] + s[1]) + (s[2] + s[3]) + tail
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::signal::correlation_functions;
    use crate::signal::welch::tests::gaussian_noise;

    #[test]
    fn equals_in_memory_correlations_for_any_blocking_with_and_without_mean() {
        let n = 3000;
        let a: Vec<f64> = gaussian_noise(n, 1.0, 11)
            .iter()
            .map(|v| v + 9.81)
            .collect();
        let b: Vec<f64> = gaussian_noise(n, 0.5, 12)
            .iter()
            .zip(&a)
            .map(|(v, x)| v + 0.3 * x - 2.0)
            .collect();
        let lag = 25;
        for estimator in [CorrelationEstimator::Unbiased, CorrelationEstimator::Biased] {
            // Without mean removal: the raw lag products of the record.
            let whole = correlation_functions(&[&a, &b], lag, estimator).unwrap();
            let mut acc = LagCorrelationAccumulator::new(2, lag, estimator, false).unwrap();
            let mut start = 0;
            for len in [1, 3, 24, 25, 26, 1000, 5000] {
                let end = (start + len).min(n);
                acc.push(&[&a[start..end], &b[start..end]]).unwrap();
                start = end;
            }
            let s = acc.finish().unwrap();
            for (x, y) in s.values.iter().zip(&whole.values) {
                assert!((x - y).abs() < 1e-9 * (1.0 + y.abs()), "{x} {y}");
            }
            // With mean removal: the correlations of the mean-free record.
            let ma = a.iter().sum::<f64>() / n as f64;
            let mb = b.iter().sum::<f64>() / n as f64;
            let a0: Vec<f64> = a.iter().map(|v| v - ma).collect();
            let b0: Vec<f64> = b.iter().map(|v| v - mb).collect();
            let centred = correlation_functions(&[&a0, &b0], lag, estimator).unwrap();
            let mut acc = LagCorrelationAccumulator::new(2, lag, estimator, true).unwrap();
            for (ca, cb) in a.chunks(777).zip(b.chunks(777)) {
                acc.push(&[ca, cb]).unwrap();
            }
            let s = acc.finish().unwrap();
            for (x, y) in s.values.iter().zip(&centred.values) {
                assert!((x - y).abs() < 1e-10, "{x} {y}");
            }
        }
        let mut short =
            LagCorrelationAccumulator::new(1, 10, CorrelationEstimator::Biased, true).unwrap();
        short.push(&[&a[..10]]).unwrap();
        assert!(short.finish().is_err());
        assert!(LagCorrelationAccumulator::new(0, 3, CorrelationEstimator::Biased, true).is_err());
    }
}
