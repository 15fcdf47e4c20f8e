//! The block Hankel matrix of output lag products that SSI-cov factors, and the per-block
//! lag products its covariance is estimated from; streamed row block by row block.
//!
//! For `l` outputs `y(t)` (mean removed), `i` block rows and a record of `L` samples, the
//! matrix is the product of the "future" and "past" block Hankel data matrices over one common
//! window of `N = L - 2 i + 1` columns (Peeters & De Roeck 1999; the `cov` Hankel of pyOMA2):
//!
//! ```text
//! H[block rr, block cc] = 1/N sum_{c = 0}^{N - 1} y(i + rr + c) y(cc + c)^T     (rr, cc = 0 .. i-1)
//! ```
//!
//! Each block is a lag-`i + rr - cc` product sum, but over a window that starts at sample
//! `cc`. Why not the usual Toeplitz matrix of correlation functions, each lag summed over all
//! its products? Because with one common window the shift structure `H = O C` holds for a
//! *transient* too: for a deterministic free decay `y(t) = C A^t x0` the sum is
//! `C A^(i + rr) [sum_c A^c x0 x0^T A^cT] (C A^cc)^T` exactly, whether or not the decay has
//! ended before the record does. A correlation function summed over `L - k` products per lag
//! loses that when a jump's response is cut off by the end of the record. For stationary
//! random response both estimate the same matrix.
//!
//! The accumulator sums, for every lag `k <= 2 i - 1`, the products `y(t + k) y(t)^T` over the
//! whole record, attributed to the block of `t` (blocks of `block_len` samples), and keeps
//! the first `3 i` and the last `2 i - 1` rows; the windowed sums are the whole-record sums
//! minus the few products outside each window. The per-block sums, each divided by its
//! number of products, are the `R_(k, b)` whose spread over the blocks estimates the
//! covariance of the Hankel matrix (Döhler & Mevel 2013, Mech. Syst. Signal Process. 38,
//! sec. 3.2 and 5.1): `cov(vec H) ~ 1 / (nb (nb - 1)) sum_b (h_b - h)(h_b - h)^T`.
//! Cost `l^2 2 i` multiply-adds per row; memory `O(nb l^2 i)`.

use crate::error::{Error, Result};

use super::lag_correlation::dot;

/// A block Hankel matrix of lag products (see the module docs).
#[derive(Debug, Clone, PartialEq)]
pub struct BlockHankel {
    /// Outputs `l`.
    pub channels: usize,
    /// Block rows `i` (the matrix is `l i x l i`).
    pub block_rows: usize,
    /// Row-major values.
    pub values: Vec<f64>,
    /// Columns of the data window, `N`.
    pub window: usize,
}

impl BlockHankel {
    /// Rows (and columns) of the matrix, `l i`.
    pub fn size(&self) -> usize {
        self.channels * self.block_rows
    }

    /// Element at `(row, col)`.
    pub fn get(&self, row: usize, col: usize) -> f64 {
        self.values[row * self.size() + col]
    }
}

/// Lag-product sums of one block of the record, each lag divided by its number of products.
#[derive(Debug, Clone, PartialEq)]
pub struct BlockCorrelation {
    /// `values[(k l + a) l + b] = mean_t y_a(t + k) y_b(t)` over the block's `t`.
    pub values: Vec<f64>,
    /// Samples `t` in the block.
    pub samples: usize,
}

/// The Hankel matrix and the per-block correlations of one record.
#[derive(Debug, Clone, PartialEq)]
pub struct HankelEstimate {
    /// The windowed block Hankel matrix.
    pub hankel: BlockHankel,
    /// Per-block lag products for lags `0..=2 i - 1` (empty if the record is too short for
    /// two blocks).
    pub blocks: Vec<BlockCorrelation>,
}

/// Streaming estimator of a [`HankelEstimate`]; see the module docs.
#[derive(Debug, Clone)]
pub struct HankelAccumulator {
    channels: usize,
    block_rows: usize,
    max_lag: usize,
    block_len: usize,
    means: Vec<f64>,
    /// Per channel: the last up to `max_lag` rows (mean removed) followed by the current push.
    work: Vec<Vec<f64>>,
    history: usize,
    /// Per channel, the first `3 i` rows (mean removed).
    head: Vec<Vec<f64>>,
    /// Per block, `sums[(k l + a) l + b]`.
    sums: Vec<Vec<f64>>,
    /// Per block, the number of products of each lag.
    counts: Vec<Vec<usize>>,
    rows: usize,
}

impl HankelAccumulator {
    /// An accumulator for `channels` outputs with the given `means` removed, `block_rows`
    /// block rows and blocks of `block_len` samples for the covariance.
    pub fn new(
        channels: usize,
        block_rows: usize,
        block_len: usize,
        means: Vec<f64>,
    ) -> Result<Self> {
        if channels == 0 || means.len() != channels {
            return Err(Error::parameter(
                "hankel channels",
                format!(
                    "need at least one channel and one mean per channel, got {channels} / {}",
                    means.len()
                ),
            ));
        }
        if block_rows < 2 || block_len == 0 {
            return Err(Error::parameter(
                "hankel block rows",
                format!(
                    "need at least 2 block rows and blocks of at least one sample, got {block_rows} / {block_len}"
                ),
            ));
        }
        let max_lag = 2 * block_rows - 1;
        Ok(Self {
            channels,
            block_rows,
            max_lag,
            block_len,
            means,
            work: vec![Vec::new(); channels],
            history: 0,
            head: vec![Vec::with_capacity(3 * block_rows); channels],
            sums: Vec::new(),
            counts: Vec::new(),
            rows: 0,
        })
    }

    /// Rows accumulated so far.
    pub fn rows(&self) -> usize {
        self.rows
    }

    /// Bytes held, for memory reports.
    pub fn buffer_bytes(&self) -> usize {
        8 * (self.work.iter().map(|w| w.capacity()).sum::<usize>()
            + self.head.iter().map(|h| h.capacity()).sum::<usize>()
            + self.sums.iter().map(|s| s.len()).sum::<usize>())
    }

    fn block(&mut self, b: usize) -> (&mut Vec<f64>, &mut Vec<usize>) {
        let size = (self.max_lag + 1) * self.channels * self.channels;
        while self.sums.len() <= b {
            self.sums.push(vec![0.0; size]);
            self.counts.push(vec![0; self.max_lag + 1]);
        }
        (&mut self.sums[b], &mut self.counts[b])
    }

    /// Appends rows: one slice per channel, all of the same length.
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
        for (ch, samples) in block.iter().enumerate() {
            let mu = self.means[ch];
            let w = &mut self.work[ch];
            let start = w.len();
            w.extend(samples.iter().map(|v| v - mu));
            let room = (3 * self.block_rows).saturating_sub(self.head[ch].len());
            let new: Vec<f64> = w[start..].iter().take(room).copied().collect();
            self.head[ch].extend(new);
        }
        let (h, g0) = (self.history, self.rows);
        let mut acc = vec![0.0; l * l];
        for k in 0..=self.max_lag {
            // New rows t = g0 .. g0 + m pair with t - k >= 0; the product belongs to the
            // block of t - k. Local index of global row g: g - g0 + h.
            let t_first = g0.max(k);
            let t_end = g0 + m;
            if t_first >= t_end {
                continue;
            }
            let mut s = t_first - k; // earlier row of the first product
            while s + k < t_end {
                let b = s / self.block_len;
                let seg_end = ((b + 1) * self.block_len).min(t_end - k);
                let len = seg_end - s;
                let (lo, hi) = (s + k - g0 + h, s - g0 + h);
                for a in 0..l {
                    let xa = &self.work[a][lo..lo + len];
                    for c in 0..l {
                        acc[a * l + c] = dot(xa, &self.work[c][hi..hi + len]);
                    }
                }
                let (sums, counts) = self.block(b);
                for (v, x) in sums[k * l * l..(k + 1) * l * l].iter_mut().zip(&acc) {
                    *v += x;
                }
                counts[k] += len;
                s = seg_end;
            }
        }
        self.rows += m;
        let keep = (h + m).min(self.max_lag);
        for w in &mut self.work {
            let drop = w.len() - keep;
            w.drain(..drop);
        }
        self.history = keep;
        Ok(())
    }

    /// The windowed Hankel matrix and the per-block correlations.
    pub fn finish(self) -> Result<HankelEstimate> {
        let (l, i, n) = (self.channels, self.block_rows, self.rows);
        if n < 3 * i {
            return Err(Error::parameter(
                "ssi block rows",
                format!(
                    "the record ({n} samples) is too short for {i} block rows (needs {})",
                    3 * i
                ),
            ));
        }
        let window = n - 2 * i + 1;
        let size = l * i;
        // Whole-record lag sums.
        let mut total = vec![0.0; (self.max_lag + 1) * l * l];
        for s in &self.sums {
            for (t, v) in total.iter_mut().zip(s) {
                *t += v;
            }
        }
        let head = &self.head;
        // The last `max_lag` rows: global row g is tail index g - (n - max_lag).
        let tail = &self.work;
        let tail_start = n - self.history;
        let row = |g: usize, ch: usize| -> f64 {
            if g < head[ch].len() {
                head[ch][g]
            } else {
                tail[ch][g - tail_start]
            }
        };
        // Block (rr, cc) holds the lag-k products y(t + k) y(t)^T, k = i + rr - cc, over the
        // window t = cc .. cc + window - 1: the whole-record sum minus the products with
        // t < cc and with t >= cc + window. Along a block diagonal (k fixed) both corrections
        // change by one product per step of cc, so each is updated instead of re-summed.
        let mut values = vec![0.0; size * size];
        for k in 1..2 * i {
            // rr = cc + k - i, both in 0..i.
            let c_first = i.saturating_sub(k);
            let c_end = (2 * i - k).min(i);
            for a in 0..l {
                for b in 0..l {
                    let p = |t: usize| row(t + k, a) * row(t, b);
                    let mut before: f64 = (0..c_first).map(p).sum();
                    let mut after: f64 = (c_first + window..n - k).map(p).sum();
                    for cc in c_first..c_end {
                        let rr = cc + k - i;
                        let v = total[(k * l + a) * l + b] - before - after;
                        values[(rr * l + a) * size + cc * l + b] = v / window as f64;
                        before += p(cc);
                        if cc + window < n - k {
                            after -= p(cc + window);
                        }
                    }
                }
            }
        }
        let blocks = if self.sums.len() >= 2 {
            self.sums
                .iter()
                .zip(&self.counts)
                .map(|(s, c)| BlockCorrelation {
                    values: s
                        .iter()
                        .enumerate()
                        .map(|(idx, v)| {
                            let k = idx / (l * l);
                            if c[k] > 0 { v / c[k] as f64 } else { 0.0 }
                        })
                        .collect(),
                    samples: c[0],
                })
                .collect()
        } else {
            Vec::new()
        };
        Ok(HankelEstimate {
            hankel: BlockHankel {
                channels: l,
                block_rows: i,
                values,
                window,
            },
            blocks,
        })
    }
}

/// The Hankel estimate of channels held in memory (means removed here).
pub fn block_hankel(
    channels: &[&[f64]],
    block_rows: usize,
    blocks: usize,
) -> Result<HankelEstimate> {
    let n = channels.first().map_or(0, |c| c.len());
    let means = channels
        .iter()
        .map(|c| c.iter().sum::<f64>() / n.max(1) as f64)
        .collect();
    let block_len = n.div_ceil(blocks.max(1)).max(1);
    let mut acc = HankelAccumulator::new(channels.len(), block_rows, block_len, means)?;
    acc.push(channels)?;
    acc.finish()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::signal::welch::tests::gaussian_noise;

    /// The definition, summed directly.
    fn direct(y: &[Vec<f64>], i: usize) -> Vec<f64> {
        let (l, n) = (y.len(), y[0].len());
        let mu: Vec<f64> = y.iter().map(|c| c.iter().sum::<f64>() / n as f64).collect();
        let window = n - 2 * i + 1;
        let size = l * i;
        let mut h = vec![0.0; size * size];
        for rr in 0..i {
            for cc in 0..i {
                for a in 0..l {
                    for b in 0..l {
                        let s: f64 = (0..window)
                            .map(|c| (y[a][i + rr + c] - mu[a]) * (y[b][cc + c] - mu[b]))
                            .sum();
                        h[(rr * l + a) * size + cc * l + b] = s / window as f64;
                    }
                }
            }
        }
        h
    }

    #[test]
    fn streamed_windowed_hankel_equals_the_definition_for_any_blocking() {
        let n = 700;
        let a: Vec<f64> = gaussian_noise(n, 1.0, 3).iter().map(|v| v + 9.81).collect();
        let b: Vec<f64> = gaussian_noise(n, 0.5, 4)
            .iter()
            .zip(&a)
            .map(|(v, x)| v + 0.4 * x)
            .collect();
        let i = 7;
        let want = direct(&[a.clone(), b.clone()], i);
        let whole = block_hankel(&[&a, &b], i, 5).unwrap();
        let mu = vec![
            a.iter().sum::<f64>() / n as f64,
            b.iter().sum::<f64>() / n as f64,
        ];
        let mut acc = HankelAccumulator::new(2, i, 140, mu).unwrap();
        let mut start = 0;
        for len in [1, 2, 13, 14, 15, 200, 1000] {
            let end = (start + len).min(n);
            acc.push(&[&a[start..end], &b[start..end]]).unwrap();
            start = end;
        }
        let streamed = acc.finish().unwrap();
        for (x, y) in whole.hankel.values.iter().zip(&want) {
            assert!((x - y).abs() < 1e-10, "{x} {y}");
        }
        assert_eq!(whole.hankel.window, n - 2 * i + 1);
        for (x, y) in streamed.hankel.values.iter().zip(&want) {
            assert!((x - y).abs() < 1e-10, "{x} {y}");
        }
        // The blocks' lag products add up to the whole record's.
        assert_eq!(whole.blocks.len(), 5);
        assert_eq!(streamed.blocks.len(), 5);
        let (l, k) = (2, 3);
        let total: f64 = streamed
            .blocks
            .iter()
            .map(|blk| blk.values[(k * l + 1) * l] * (blk.samples.min(n - k) as f64))
            .sum();
        let mu_a = a.iter().sum::<f64>() / n as f64;
        let mu_b = b.iter().sum::<f64>() / n as f64;
        let want_total: f64 = (0..n - k).map(|t| (b[t + k] - mu_b) * (a[t] - mu_a)).sum();
        // The last block has fewer lag-k products than samples; compare loosely there.
        assert!(
            (total - want_total).abs() < 0.05 * want_total.abs().max(1.0),
            "{total} {want_total}"
        );
        assert!(block_hankel(&[&a[..20]], 7, 2).is_err());
    }

    #[test]
    fn a_truncated_free_decay_keeps_the_shift_structure() {
        // y = exp(-s t) cos(w t), cut off while still ringing: H[rr+1] = H[rr] A exactly, so
        // the Hankel has rank 2.
        let (n, i) = (300, 10);
        let y: Vec<f64> = (0..n)
            .map(|t| (-0.002 * t as f64).exp() * (0.3 * t as f64).cos())
            .collect();
        // No mean removal: pass a zero mean through the accumulator.
        let mut acc = HankelAccumulator::new(1, i, 100, vec![0.0]).unwrap();
        acc.push(&[&y]).unwrap();
        let h = acc.finish().unwrap().hankel;
        let m = faer::Mat::<f64>::from_fn(i, i, |r, c| h.get(r, c));
        let s = m.singular_values().unwrap();
        assert!(s[2] < 1e-10 * s[0], "{:?}", &s[..4]);
    }
}
