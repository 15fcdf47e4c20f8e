//! Step 6: how SSI-cov runs on the analysed record (decimated to about five times the
//! highest frequency of interest, block rows from the lowest, model orders from the number of
//! peaks) and the run itself on signals held in memory.

use crate::error::{Error, Result};
use crate::signal::{HankelAccumulator, decimate_many};

use super::checks::{SCALE_DISPARITY, channel_rms};
use super::peaks::Peak;
use super::ssi_cov::{SsiOptions, SsiResult, ssi_cov};

/// How SSI-cov runs: the responses decimated to about 5x the highest frequency of interest,
/// the block rows, the model orders and the blocks for the covariance.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct SsiPlan {
    /// Decimation factor from the analysed rate.
    pub(crate) factor: usize,
    /// Sample rate SSI works at, Hz.
    pub(crate) sample_rate_hz: f64,
    pub(crate) block_rows: usize,
    pub(crate) max_order: usize,
    pub(crate) band: (f64, f64),
}

impl SsiPlan {
    /// Largest lag SSI needs.
    pub(crate) fn max_lag(&self) -> usize {
        2 * self.block_rows - 1
    }

    /// Samples per covariance block for `rows` samples at the SSI rate: at least two lags'
    /// worth (`2 (2 i - 1)`), at most `options.uncertainty_blocks` blocks.
    pub(crate) fn block_len(&self, rows: usize, options: &SsiOptions) -> usize {
        let blocks = options
            .uncertainty_blocks
            .min(rows / (2 * self.max_lag()).max(1))
            .max(1);
        rows.div_ceil(blocks).max(1)
    }
}

/// The SSI plan for `l` responses at `fs` Hz with these picks.
pub(crate) fn ssi_plan(
    fs: f64,
    band: (f64, f64),
    peaks: &[Peak],
    l: usize,
    options: &SsiOptions,
) -> SsiPlan {
    let top = peaks
        .iter()
        .map(|p| p.frequency_hz)
        .fold(f64::NEG_INFINITY, f64::max);
    let top = if top.is_finite() { 1.25 * top } else { band.1 };
    let q = ((fs / (5.0 * top)).floor() as usize).max(1);
    let fs_ssi = fs / q as f64;
    let f_low = peaks
        .iter()
        .map(|p| p.frequency_hz)
        .fold(f64::INFINITY, f64::min);
    // Lowest frequency of interest: the band's lower edge or 0.8 x the lowest pick.
    let f_low = if f_low.is_finite() {
        0.8 * f_low
    } else {
        f64::INFINITY
    };
    let f_low = if band.0 > 0.0 {
        f_low.min(band.0)
    } else {
        f_low
    };
    let f_low = if f_low.is_finite() {
        f_low
    } else {
        fs_ssi / 100.0
    };
    let max_order = options
        .max_order
        .unwrap_or_else(|| (12 * peaks.len().max(1)).clamp(40, 80));
    // Block rows: lags covering two periods of the lowest frequency, enough rows for the
    // model order, and a Hankel matrix of at most 240 rows (its SVD is the main cost).
    let block_rows = options.block_rows.unwrap_or_else(|| {
        let by_period = (2.0 * fs_ssi / f_low).ceil() as usize;
        let by_order = max_order.div_ceil(l) + 1;
        by_period.clamp(by_order.max(4), (240 / l).max(by_order).max(4))
    });
    SsiPlan {
        factor: q,
        sample_rate_hz: fs_ssi,
        block_rows,
        max_order,
        band: (band.0, band.1.min(0.8 * fs_ssi / 2.0)),
    }
}

/// The channel scales SSI divides by: their RMS when it differs by more than
/// [`SCALE_DISPARITY`], else none.
pub(crate) fn ssi_scales(chans: &[&[f64]]) -> Option<Vec<f64>> {
    let rms = channel_rms(chans);
    let (lo, hi) = rms
        .iter()
        .fold((f64::INFINITY, 0.0_f64), |(a, b), v| (a.min(*v), b.max(*v)));
    (lo > 0.0 && hi / lo > SCALE_DISPARITY).then_some(rms)
}

/// SSI-cov on responses held in memory, decimated (zero-phase) as the plan says.
pub(crate) fn run_ssi(
    chans: &[&[f64]],
    fs: f64,
    plan: &SsiPlan,
    options: &SsiOptions,
) -> Result<SsiResult> {
    let decimated = decimate_many(chans, plan.factor, fs)?;
    let n = decimated[0].len();
    check_ssi_length(n, plan)?;
    let refs: Vec<&[f64]> = decimated.iter().map(|c| c.as_slice()).collect();
    let scales = ssi_scales(&refs);
    let means: Vec<f64> = refs
        .iter()
        .zip(0..)
        .map(|(c, i)| c.iter().sum::<f64>() / n as f64 / scales.as_ref().map_or(1.0, |s| s[i]))
        .collect();
    let mut acc = HankelAccumulator::new(
        refs.len(),
        plan.block_rows,
        plan.block_len(n, options),
        means,
    )?;
    match &scales {
        Some(s) => {
            let scaled: Vec<Vec<f64>> = refs
                .iter()
                .zip(s)
                .map(|(c, k)| c.iter().map(|v| v / k).collect())
                .collect();
            let r: Vec<&[f64]> = scaled.iter().map(|c| c.as_slice()).collect();
            acc.push(&r)?;
        }
        None => acc.push(&refs)?,
    }
    let estimate = acc.finish()?;
    ssi_cov(
        &estimate,
        plan.sample_rate_hz,
        plan.max_order,
        plan.band,
        scales.as_deref().unwrap_or(&[]),
        options,
    )
}

/// Whether `n` decimated samples are enough for the plan's block rows.
pub(crate) fn check_ssi_length(n: usize, plan: &SsiPlan) -> Result<()> {
    if n <= 3 * plan.block_rows {
        return Err(Error::analysis(format!(
            "the record ({n} samples at {} Hz) is too short for {} block rows",
            plan.sample_rate_hz, plan.block_rows
        )));
    }
    Ok(())
}
