//! Welch estimates of the auto- and cross-spectral density matrix, in memory or streaming.
//!
//! The record is cut into segments of `segment_len` samples overlapping by `overlap`; each
//! segment has its mean removed (optional), is multiplied by the window `w` and transformed
//! with a real FFT. The one-sided spectral density matrix is the average over the `K` segments
//!
//! ```text
//! G_ij(f_k) = c_k / (fs sum(w^2)) * (1/K) sum_segments X_i(f_k) conj(X_j(f_k))
//! ```
//!
//! with `c_k = 2` except at DC and Nyquist (`c_k = 1`), so that `sum_k G_ii(f_k) df` is the
//! mean square of channel `i` and the unit is unit^2/Hz (Welch 1967, IEEE Trans. Audio
//! Electroacoust. 15(2); Bendat & Piersol, *Random Data*, 4th ed., ch. 11). `G` is Hermitian;
//! with this convention the first singular vector of `G(f)` is the operating shape and the
//! phase of `G_ij` is the phase of channel `i` relative to channel `j`. The values agree with
//! `scipy.signal.csd(x_i, x_j)` conjugated (SciPy's `csd(x, y)` is `conj(X) Y`).
//!
//! [`WelchAccumulator`] takes the record block by block and keeps only one segment per channel
//! plus the accumulated matrix, so an hour of 16 channels at 1024 Hz needs a few MB.

use std::sync::Arc;

use realfft::num_complex::Complex64;
use realfft::{RealFftPlanner, RealToComplex};
use serde::Serialize;

use crate::error::{Error, Result};

use super::window::Window;

/// Options of a Welch estimate.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct WelchOptions {
    /// Samples per segment (the frequency resolution is `fs / segment_len`).
    pub segment_len: usize,
    /// Fraction of a segment shared with the next one, in `[0, 0.95]`.
    pub overlap: f64,
    /// Data window.
    pub window: Window,
    /// Remove each segment's mean before windowing (SciPy's `detrend='constant'`).
    pub remove_segment_mean: bool,
}

impl WelchOptions {
    /// Hann window, 50 % overlap, segment means removed.
    pub fn new(segment_len: usize) -> Self {
        Self {
            segment_len,
            overlap: 0.5,
            window: Window::Hann,
            remove_segment_mean: true,
        }
    }

    /// The default segment length for a record of `len` samples at `sample_rate_hz`: the power
    /// of two nearest to `min(len / 4, 16 s)`, at least 16 samples. For 60 s at 128 Hz this is
    /// 2048 samples (16 s, 0.0625 Hz lines, 6 segments at 50 % overlap), which separates
    /// 4.0 from 4.35 Hz by more than five lines.
    pub fn default_segment_len(len: usize, sample_rate_hz: f64) -> usize {
        let target = (len as f64 / 4.0).min(16.0 * sample_rate_hz).max(16.0);
        let p = target.log2().round() as u32;
        (1usize << p).min(len.max(16))
    }

    /// Samples between the starts of consecutive segments.
    pub fn step(&self) -> usize {
        let overlap = (self.overlap * self.segment_len as f64).round() as usize;
        (self.segment_len - overlap.min(self.segment_len - 1)).max(1)
    }

    fn validate(&self) -> Result<()> {
        if self.segment_len < 8 {
            return Err(Error::parameter(
                "segment length",
                format!("must be at least 8 samples, got {}", self.segment_len),
            ));
        }
        if !(0.0..=0.95).contains(&self.overlap) {
            return Err(Error::parameter(
                "overlap",
                format!(
                    "must be a fraction between 0 and 0.95, got {}",
                    self.overlap
                ),
            ));
        }
        Ok(())
    }
}

/// A one-sided spectral density matrix on a uniform frequency grid.
#[derive(Debug, Clone, PartialEq)]
pub struct SpectralMatrix {
    /// Frequencies of the lines in Hz, `k fs / segment_len` for `k = 0 ..= segment_len / 2`.
    pub frequencies_hz: Vec<f64>,
    /// Number of channels `n`.
    pub channels: usize,
    /// Line by line, the `n x n` matrix in row-major order (unit^2/Hz).
    pub values: Vec<Complex64>,
    /// Number of segments averaged.
    pub segments: usize,
    /// Sample rate of the analysed signals in Hz.
    pub sample_rate_hz: f64,
    /// The options used.
    pub options: WelchOptions,
}

impl SpectralMatrix {
    /// Frequency spacing in Hz.
    pub fn resolution_hz(&self) -> f64 {
        self.sample_rate_hz / self.options.segment_len as f64
    }

    /// Number of frequency lines.
    pub fn lines(&self) -> usize {
        self.frequencies_hz.len()
    }

    /// The `n x n` matrix at line `k` (row-major).
    pub fn matrix(&self, k: usize) -> &[Complex64] {
        let nn = self.channels * self.channels;
        &self.values[k * nn..(k + 1) * nn]
    }

    /// `G_ij` at line `k`.
    pub fn get(&self, k: usize, i: usize, j: usize) -> Complex64 {
        self.values[(k * self.channels + i) * self.channels + j]
    }

    /// The auto spectral density of channel `i` on every line (unit^2/Hz).
    pub fn auto(&self, i: usize) -> Vec<f64> {
        (0..self.lines()).map(|k| self.get(k, i, i).re).collect()
    }
}

/// Welch spectral density matrix of equally long, equally sampled channels.
pub fn welch_csd(
    channels: &[&[f64]],
    sample_rate_hz: f64,
    options: &WelchOptions,
) -> Result<SpectralMatrix> {
    let mut acc = WelchAccumulator::new(channels.len(), sample_rate_hz, options.clone())?;
    acc.push(channels)?;
    acc.finish()
}

/// Streaming Welch estimator: feed blocks of any length with [`WelchAccumulator::push`],
/// then [`WelchAccumulator::finish`]. Memory: one segment per channel, a batch of up to
/// [`MAX_BATCH`] segment spectra and the upper triangle of the matrix.
///
/// The cross products are the cost for many channels (`n (n + 1) / 2` pairs x lines per
/// segment). They are laid out for SIMD: each channel's spectrum is stored as separate real
/// and imaginary arrays, the accumulator pair by pair with the lines contiguous, and the
/// kernel runs pair-outer, segment-middle, line-inner over tiles of [`TILE`] lines, so the
/// innermost loop is a plain multiply-add over contiguous slices (vectorised, with AVX2
/// where the CPU has it) and an accumulator tile stays in L1 while a batch is added to it.
pub struct WelchAccumulator {
    options: WelchOptions,
    sample_rate_hz: f64,
    channels: usize,
    lines: usize,
    window: Vec<f64>,
    fft: Arc<dyn RealToComplex<f64>>,
    /// Per channel, samples not yet consumed by a segment (at most one segment long
    /// between pushes).
    pending: Vec<Vec<f64>>,
    input: Vec<f64>,
    scratch: Vec<Complex64>,
    /// The spectrum of the current segment and channel.
    spectrum: Vec<Complex64>,
    /// Upper triangle, one vector of lines per pair `p` of `(i, j)`, `i <= j` (so that
    /// [`WelchAccumulator::finish`] can free each pair once it is copied into the matrix),
    /// real and imaginary parts of `sum X_i conj(X_j)` apart.
    acc_re: Vec<Vec<f64>>,
    acc_im: Vec<Vec<f64>>,
    /// Spectra of up to `batch` segments, `(ch * batch + b) * lines + k`.
    batch_re: Vec<f64>,
    batch_im: Vec<f64>,
    batch: usize,
    in_batch: usize,
    segments: usize,
}

/// Most segments per batch of cross products.
pub const MAX_BATCH: usize = 8;

/// Bytes the batch of segment spectra may take (fewer segments per batch for long
/// segments and many channels).
const BATCH_BYTES: usize = 4 << 20;

/// Lines per tile of the cross-product kernel: two accumulator rows and four spectrum rows
/// of this length fit in L1 together.
pub const TILE: usize = 256;

impl std::fmt::Debug for WelchAccumulator {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("WelchAccumulator")
            .field("options", &self.options)
            .field("channels", &self.channels)
            .field("segments", &self.segments)
            .finish()
    }
}

/// The spectra of one batch of segments as the cross-product kernel reads them: channel
/// `ch`, segment `b`, line `k` at `(ch * stride + b) * lines + k` of `re` and `im`.
struct SegmentBatch<'a> {
    re: &'a [f64],
    im: &'a [f64],
    channels: usize,
    lines: usize,
    /// Segments the batch has room for per channel.
    stride: usize,
    /// Segments filled per channel (`<= stride`).
    used: usize,
}

/// The upper-triangle sums `sum X_i conj(X_j)`, one vector of lines per pair, real and
/// imaginary parts apart.
struct PairSums<'a> {
    re: &'a mut [Vec<f64>],
    im: &'a mut [Vec<f64>],
}

/// Adds `sum_b X_i,b conj(X_j,b)` over the upper-triangle pairs of `batch` to `sums`.
#[inline(always)]
fn cross_products_body(sums: PairSums<'_>, batch: SegmentBatch<'_>) {
    let PairSums {
        re: acc_re,
        im: acc_im,
    } = sums;
    let SegmentBatch {
        re: batch_re,
        im: batch_im,
        channels,
        lines,
        stride,
        used,
    } = batch;
    let row = |ch: usize, b: usize| (ch * stride + b) * lines;
    let mut start = 0;
    while start < lines {
        let len = TILE.min(lines - start);
        let mut p = 0;
        for i in 0..channels {
            for j in i..channels {
                let a_re = &mut acc_re[p][start..start + len];
                let a_im = &mut acc_im[p][start..start + len];
                for b in 0..used {
                    let ri = &batch_re[row(i, b) + start..][..len];
                    let ii = &batch_im[row(i, b) + start..][..len];
                    let rj = &batch_re[row(j, b) + start..][..len];
                    let ij = &batch_im[row(j, b) + start..][..len];
                    // X_i conj(X_j) = (ri rj + ii ij) + i (ii rj - ri ij).
                    for k in 0..len {
                        a_re[k] += ri[k] * rj[k] + ii[k] * ij[k];
                        a_im[k] += ii[k] * rj[k] - ri[k] * ij[k];
                    }
                }
                p += 1;
            }
        }
        start += len;
    }
}

/// [`cross_products_body`] compiled for AVX2 (4 doubles per instruction).
///
/// # Safety
/// The CPU must support AVX2 (checked by the caller at run time).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn cross_products_avx2(sums: PairSums<'_>, batch: SegmentBatch<'_>) {
    cross_products_body(sums, batch);
}

/// Dispatches to the widest kernel the CPU runs. Every kernel performs the same operations
/// in the same order (no fused multiply-add), so results do not depend on the CPU.
fn cross_products(sums: PairSums<'_>, batch: SegmentBatch<'_>) {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: AVX2 support was just checked.
        unsafe {
            cross_products_avx2(sums, batch);
        }
        return;
    }
    cross_products_body(sums, batch);
}

impl WelchAccumulator {
    /// A new accumulator for `channels` channels sampled at `sample_rate_hz`.
    pub fn new(channels: usize, sample_rate_hz: f64, options: WelchOptions) -> Result<Self> {
        options.validate()?;
        if channels == 0 {
            return Err(Error::parameter("channels", "need at least one channel"));
        }
        if !(sample_rate_hz.is_finite() && sample_rate_hz > 0.0) {
            return Err(Error::parameter(
                "sample rate",
                format!("must be a positive number of Hz, got {sample_rate_hz}"),
            ));
        }
        let n = options.segment_len;
        let fft = RealFftPlanner::<f64>::new().plan_fft_forward(n);
        let lines = n / 2 + 1;
        let pairs = channels * (channels + 1) / 2;
        let batch = (BATCH_BYTES / (16 * channels * lines)).clamp(1, MAX_BATCH);
        Ok(Self {
            window: options.window.coefficients(n),
            scratch: fft.make_scratch_vec(),
            input: fft.make_input_vec(),
            spectrum: fft.make_output_vec(),
            fft,
            pending: vec![Vec::with_capacity(n); channels],
            acc_re: vec![vec![0.0; lines]; pairs],
            acc_im: vec![vec![0.0; lines]; pairs],
            batch_re: vec![0.0; lines * channels * batch],
            batch_im: vec![0.0; lines * channels * batch],
            batch,
            in_batch: 0,
            segments: 0,
            lines,
            channels,
            sample_rate_hz,
            options,
        })
    }

    /// Number of segments averaged so far.
    pub fn segments(&self) -> usize {
        self.segments
    }

    /// Bytes held by the accumulator's buffers (segments, batch, matrix), for memory reports.
    pub fn buffer_bytes(&self) -> usize {
        8 * (self.pending.iter().map(|p| p.capacity()).sum::<usize>()
            + self.acc_re.iter().map(Vec::len).sum::<usize>()
            + self.acc_im.iter().map(Vec::len).sum::<usize>()
            + self.batch_re.len()
            + self.batch_im.len()
            + self.window.len()
            + self.input.len())
            + 16 * (self.spectrum.len() + self.scratch.len())
    }

    /// Appends a block: one slice per channel, all of the same length.
    pub fn push(&mut self, block: &[&[f64]]) -> Result<()> {
        if block.len() != self.channels {
            return Err(Error::parameter(
                "block",
                format!("expected {} channels, got {}", self.channels, block.len()),
            ));
        }
        let len = block[0].len();
        if block.iter().any(|c| c.len() != len) {
            return Err(Error::parameter("block", "channels differ in length"));
        }
        let n = self.options.segment_len;
        let step = self.options.step();
        let mut offset = 0;
        while offset < len {
            // Fill the pending buffers up to one segment, process, drop `step` samples.
            let need = n - self.pending[0].len();
            let take = need.min(len - offset);
            for (p, c) in self.pending.iter_mut().zip(block) {
                p.extend_from_slice(&c[offset..offset + take]);
            }
            offset += take;
            if self.pending[0].len() == n {
                self.process_segment()?;
                for p in &mut self.pending {
                    p.drain(..step.min(n));
                }
            }
        }
        Ok(())
    }

    fn process_segment(&mut self) -> Result<()> {
        let n = self.options.segment_len;
        let (lines, b, batch) = (self.lines, self.in_batch, self.batch);
        for ch in 0..self.channels {
            let seg = &self.pending[ch][..n];
            let mean = if self.options.remove_segment_mean {
                seg.iter().sum::<f64>() / n as f64
            } else {
                0.0
            };
            for ((dst, &x), &w) in self.input.iter_mut().zip(seg).zip(&self.window) {
                *dst = (x - mean) * w;
            }
            self.fft
                .process_with_scratch(&mut self.input, &mut self.spectrum, &mut self.scratch)
                .map_err(|e| Error::analysis(format!("FFT failed: {e}")))?;
            let row = (ch * batch + b) * lines;
            let re = &mut self.batch_re[row..row + lines];
            let im = &mut self.batch_im[row..row + lines];
            for ((r, i), x) in re.iter_mut().zip(im.iter_mut()).zip(&self.spectrum) {
                *r = x.re;
                *i = x.im;
            }
        }
        self.in_batch += 1;
        self.segments += 1;
        if self.in_batch == self.batch {
            self.flush_batch();
        }
        Ok(())
    }

    /// Adds `sum_b X_i conj(X_j)` of the batched segments to the accumulator.
    fn flush_batch(&mut self) {
        if self.in_batch == 0 {
            return;
        }
        cross_products(
            PairSums {
                re: &mut self.acc_re,
                im: &mut self.acc_im,
            },
            SegmentBatch {
                re: &self.batch_re,
                im: &self.batch_im,
                channels: self.channels,
                lines: self.lines,
                stride: self.batch,
                used: self.in_batch,
            },
        );
        self.in_batch = 0;
    }

    /// Scales the accumulated sums into the one-sided density matrix.
    pub fn finish(mut self) -> Result<SpectralMatrix> {
        self.flush_batch();
        if self.segments == 0 {
            return Err(Error::parameter(
                "segment length",
                format!(
                    "the record is shorter than one segment of {} samples",
                    self.options.segment_len
                ),
            ));
        }
        let n = self.options.segment_len;
        let lines = n / 2 + 1;
        let c = self.channels;
        // The batch is no longer needed; free it before the matrix is built.
        self.batch_re = Vec::new();
        self.batch_im = Vec::new();
        let w2: f64 = self.window.iter().map(|w| w * w).sum();
        let base_scale = 1.0 / (self.sample_rate_hz * w2 * self.segments as f64);
        let mut values = vec![Complex64::new(0.0, 0.0); lines * c * c];
        let scale = |k: usize| {
            let one_sided = if k == 0 || (n.is_multiple_of(2) && k == n / 2) {
                1.0
            } else {
                2.0
            };
            one_sided * base_scale
        };
        // Pair by pair, freeing each pair's sums once copied: the peak memory is the matrix
        // plus one pair, not the matrix plus the accumulator.
        let mut p = 0;
        for i in 0..c {
            for j in i..c {
                let re = std::mem::take(&mut self.acc_re[p]);
                let im = std::mem::take(&mut self.acc_im[p]);
                for k in 0..lines {
                    let sk = scale(k);
                    let v = if i == j {
                        Complex64::new(re[k] * sk, 0.0)
                    } else {
                        Complex64::new(re[k] * sk, im[k] * sk)
                    };
                    values[(k * c + i) * c + j] = v;
                    values[(k * c + j) * c + i] = v.conj();
                }
                p += 1;
            }
        }
        Ok(SpectralMatrix {
            frequencies_hz: (0..lines)
                .map(|k| k as f64 * self.sample_rate_hz / n as f64)
                .collect(),
            channels: c,
            values,
            segments: self.segments,
            sample_rate_hz: self.sample_rate_hz,
            options: self.options,
        })
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use std::f64::consts::PI;

    /// A small deterministic Gaussian generator (xorshift + Box-Muller) for tests.
    pub(crate) fn gaussian_noise(n: usize, sigma: f64, seed: u64) -> Vec<f64> {
        let mut s = seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1;
        let mut uniform = move || {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            ((s >> 11) as f64 + 0.5) / (1u64 << 53) as f64
        };
        (0..n)
            .map(|_| {
                let (u1, u2) = (uniform(), uniform());
                sigma * (-2.0 * u1.ln()).sqrt() * (2.0 * PI * u2).cos()
            })
            .collect()
    }

    #[test]
    fn white_noise_level_is_sigma2_over_half_fs() {
        let (fs, sigma) = (128.0, 0.3);
        let x = gaussian_noise(128 * 600, sigma, 7);
        let g = welch_csd(&[&x], fs, &WelchOptions::new(512)).unwrap();
        let level = sigma * sigma / (fs / 2.0);
        let inner = &g.auto(0)[5..250];
        let mean = inner.iter().sum::<f64>() / inner.len() as f64;
        // 299 segments x 245 lines: the mean is known to well under 1 %.
        assert!((mean / level - 1.0).abs() < 0.02, "{mean} vs {level}");
    }

    #[test]
    fn sine_amplitude_from_integrated_peak() {
        let (fs, a, f0) = (128.0, 0.7, 4.0);
        let x: Vec<f64> = (0..128 * 64)
            .map(|k| a * (2.0 * PI * f0 * k as f64 / fs + 1.0).sin())
            .collect();
        for window in [Window::Hann, Window::Hamming, Window::FlatTop] {
            let mut o = WelchOptions::new(1024);
            o.window = window;
            let g = welch_csd(&[&x], fs, &o).unwrap();
            let df = g.resolution_hz();
            let k0 = (f0 / df).round() as usize;
            let power: f64 = g.auto(0)[k0 - 8..=k0 + 8].iter().sum::<f64>() * df;
            assert!(
                (power / (a * a / 2.0) - 1.0).abs() < 0.01,
                "{window:?}: {power} vs {}",
                a * a / 2.0
            );
        }
    }

    #[test]
    fn parseval_holds_exactly_for_rectangular_non_overlapping_segments() {
        let x = gaussian_noise(4096, 1.0, 3);
        let o = WelchOptions {
            segment_len: 512,
            overlap: 0.0,
            window: Window::Rectangular,
            remove_segment_mean: false,
        };
        let g = welch_csd(&[&x], 100.0, &o).unwrap();
        let integral: f64 = g.auto(0).iter().sum::<f64>() * g.resolution_hz();
        let mean_square = x.iter().map(|v| v * v).sum::<f64>() / x.len() as f64;
        assert!((integral - mean_square).abs() < 1e-12 * mean_square);
    }

    #[test]
    fn cross_spectrum_phase_is_relative_phase_and_matrix_is_hermitian() {
        let fs = 64.0;
        let lag = 0.6; // rad, channel 1 lags channel 0
        let x0: Vec<f64> = (0..4096)
            .map(|k| (2.0 * PI * 5.0 * k as f64 / fs).sin())
            .collect();
        let x1: Vec<f64> = (0..4096)
            .map(|k| -2.0 * (2.0 * PI * 5.0 * k as f64 / fs - lag).sin())
            .collect();
        let g = welch_csd(&[&x0, &x1], fs, &WelchOptions::new(256)).unwrap();
        let k = (5.0 / g.resolution_hz()).round() as usize;
        let g10 = g.get(k, 1, 0);
        // channel 1 = 2 sin(wt - lag + pi): phase relative to channel 0 is pi - lag.
        assert!((g10.arg() - (PI - lag)).abs() < 1e-6, "{}", g10.arg());
        assert!((g10.norm() / g.get(k, 0, 0).re - 2.0).abs() < 1e-6);
        assert_eq!(g.get(k, 0, 1), g10.conj());
    }

    #[test]
    fn streaming_in_blocks_equals_one_shot() {
        let a = gaussian_noise(10_000, 1.0, 1);
        let b = gaussian_noise(10_000, 2.0, 2);
        let o = WelchOptions::new(1000);
        let whole = welch_csd(&[&a, &b], 50.0, &o).unwrap();
        let mut acc = WelchAccumulator::new(2, 50.0, o).unwrap();
        let mut start = 0;
        for len in [1, 7, 999, 1001, 3000, 10_000] {
            let end = (start + len).min(a.len());
            acc.push(&[&a[start..end], &b[start..end]]).unwrap();
            start = end;
        }
        let streamed = acc.finish().unwrap();
        assert_eq!(streamed.segments, whole.segments);
        for (x, y) in streamed.values.iter().zip(&whole.values) {
            assert!((x - y).norm() <= 1e-12 * (1.0 + y.norm()));
        }
    }

    #[test]
    fn rejects_bad_options_and_short_records() {
        let x = vec![0.0; 100];
        let mut o = WelchOptions::new(256);
        assert!(welch_csd(&[&x], 10.0, &o).is_err());
        o.overlap = 0.99;
        let e = welch_csd(&[&x], 10.0, &o).unwrap_err();
        assert!(e.to_string().contains("overlap"), "{e}");
        assert_eq!(WelchOptions::default_segment_len(7680, 128.0), 2048);
    }
}
