//! Time-stamp checks: the nominal sample step, jitter, and when sampling counts as irregular.
//!
//! **Nominal step.** The median of the time steps of the first block of rows (robust to a
//! dropped sample or a glitch), refined as the mean of the steps within +-50 % of that median.
//! The refinement matters for time stamps rounded when written: at 1024 Hz with four
//! decimals the steps are 0.0009 s and 0.0010 s, the median is 0.0010 s (1000 Hz, 2.4 % off)
//! and the trimmed mean 0.000977 s (1023.5 Hz).
//!
//! **Irregular step.** A step `dt` is irregular when `|dt - nominal|` exceeds
//! `tolerance * nominal + min(resolution, nominal / 2)`, where `resolution` is the mean of the
//! two stamps' print resolutions ([`super::cell::print_resolution`]: a stamp written as
//! `0.0023` is known to +-0.00005 s, so a step between two such stamps to +-0.0001 s). The
//! allowance for rounding is capped at half a step so that a dropped sample (a step of twice
//! the nominal) is always caught, however coarsely the stamps are printed.
//!
//! **Why a 1 % default tolerance.** Treating a sample taken `d` seconds early as if it were on
//! the grid changes a sine of frequency `f` by up to `2 pi f d` relative to its amplitude. With
//! every step within 1 % of the nominal, the local misplacement per step stays below 1 % of a
//! step: at a quarter of the sample rate that is a 0.9 degree phase error, a -44 dB error
//! level, well below the noise of any accelerometer test. A slow drift of the clock (the
//! stamps wandering off a uniform grid over many steps, as a phone's sensor clock does) is a
//! rate change of a few ppm and moves identified frequencies by the same few ppm; it is
//! reported, not rejected. Dropped samples, duplicated stamps and phone-style jitter of
//! 10-50 % are rejected with a message that advises `resample`.
//!
//! **Streaming.** The nominal step is fixed from the first block; every later step is checked
//! against it as it is read. The statistics cover the whole record.

use super::TimingReport;
use crate::error::OptionHint;

/// Steps within this factor of the median count for the refined nominal step.
const TRIM_FACTOR: f64 = 0.5;

/// The median and the refined (trimmed-mean) step of a set of positive time steps.
pub fn nominal_step(steps: &[f64]) -> Option<(f64, f64)> {
    let mut sorted: Vec<f64> = steps.iter().copied().filter(|s| *s > 0.0).collect();
    if sorted.is_empty() {
        return None;
    }
    sorted.sort_by(f64::total_cmp);
    let n = sorted.len();
    let median = if n % 2 == 1 {
        sorted[n / 2]
    } else {
        0.5 * (sorted[n / 2 - 1] + sorted[n / 2])
    };
    let (lo, hi) = (median * (1.0 - TRIM_FACTOR), median * (1.0 + TRIM_FACTOR));
    let (sum, count) = sorted
        .iter()
        .filter(|s| (lo..=hi).contains(*s))
        .fold((0.0, 0usize), |(s, c), x| (s + x, c + 1));
    Some((median, sum / count as f64))
}

/// What the checker does with a step it does not like.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TimingMode {
    /// Non-increasing time and irregular steps are errors.
    Enforce,
    /// Non-increasing time is an error; irregular steps are counted (the data are resampled).
    Resample,
    /// Nothing is an error: the time column is not used for the time axis.
    Observe,
}

/// A time stamp as read.
#[derive(Debug, Clone, Copy)]
struct Stamp {
    time_s: f64,
    resolution_s: f64,
    line: usize,
}

/// A time stamp the checker refuses: what is wrong, and the option that would accept it
/// (resampling, for irregular steps).
#[derive(Debug, Clone, PartialEq)]
pub struct TimingProblem {
    /// The message for the user; the caller adds file, line and column.
    pub message: String,
    /// The option that accepts the recording anyway, if any.
    pub hint: Option<OptionHint>,
}

/// Checks each time step as rows arrive and accumulates the jitter statistics.
#[derive(Debug, Clone)]
pub struct TimingChecker {
    mode: TimingMode,
    tolerance: f64,
    median_s: f64,
    nominal_s: f64,
    first: Option<Stamp>,
    prev: Option<Stamp>,
    steps: usize,
    sum_sq_dev: f64,
    max_dev: f64,
    worst_line: Option<usize>,
    min_step: f64,
    max_step: f64,
    irregular: usize,
    largest_gap: Option<(f64, usize)>,
}

impl TimingChecker {
    /// A checker with the nominal step taken from `first_block_steps` (see the module docs).
    /// `None` if that block has no positive step.
    pub fn new(first_block_steps: &[f64], tolerance: f64, mode: TimingMode) -> Option<Self> {
        let (median_s, nominal_s) = nominal_step(first_block_steps)?;
        Some(Self {
            mode,
            tolerance,
            median_s,
            nominal_s,
            first: None,
            prev: None,
            steps: 0,
            sum_sq_dev: 0.0,
            max_dev: 0.0,
            worst_line: None,
            min_step: f64::INFINITY,
            max_step: 0.0,
            irregular: 0,
            largest_gap: None,
        })
    }

    /// The nominal step in s.
    pub fn nominal_step_s(&self) -> f64 {
        self.nominal_s
    }

    /// Checks the stamp `time_s` (print resolution `resolution_s`) read on `line`.
    /// An `Err` holds the message for the user; the caller adds file, line and column.
    pub fn check(
        &mut self,
        time_s: f64,
        resolution_s: f64,
        line: usize,
    ) -> Result<(), TimingProblem> {
        let stamp = Stamp {
            time_s,
            resolution_s,
            line,
        };
        let Some(prev) = self.prev.replace(stamp) else {
            self.first = Some(stamp);
            return Ok(());
        };
        let step = time_s - prev.time_s;
        // Stamps are finite (checked when parsed), so `<=` also covers what `!(>)` would.
        if step <= 0.0 {
            if self.mode == TimingMode::Observe {
                return Ok(());
            }
            self.prev = Some(prev);
            return Err(TimingProblem {
                message: not_increasing_message(time_s, prev.time_s, prev.line),
                hint: None,
            });
        }
        let h = self.nominal_s;
        let dev = (step - h).abs();
        let rounding = (0.5 * (prev.resolution_s + resolution_s)).min(0.5 * h);
        let allowed = self.tolerance * h + rounding;
        self.steps += 1;
        self.sum_sq_dev += dev * dev;
        if dev > self.max_dev || self.worst_line.is_none() {
            self.max_dev = dev;
            self.worst_line = Some(line);
        }
        self.min_step = self.min_step.min(step);
        self.max_step = self.max_step.max(step);
        if step > 1.5 * h && self.largest_gap.is_none_or(|(g, _)| step > g) {
            self.largest_gap = Some((step, line));
        }
        if dev > allowed {
            self.irregular += 1;
            if self.mode == TimingMode::Enforce {
                return Err(TimingProblem {
                    message: self.irregular_message(step, dev, rounding, prev.line),
                    hint: Some(OptionHint::new(
                        "resample",
                        format!(
                            "interpolates all channels linearly onto a uniform {} Hz grid",
                            sig(1.0 / h)
                        ),
                    )),
                });
            }
        }
        Ok(())
    }

    fn irregular_message(&self, step: f64, dev: f64, rounding: f64, prev_line: usize) -> String {
        let h = self.nominal_s;
        let rounding_note = if rounding > 0.1 * self.tolerance * h {
            format!(
                " plus {} s for the rounding of the time stamps",
                sig(rounding)
            )
        } else {
            String::new()
        };
        let cause = if step > 1.5 * h {
            let missing = ((step / h).round() as i64 - 1).max(1);
            format!(
                " A step of {:.1} nominal steps means about {missing} sample{} missing here.",
                step / h,
                if missing == 1 { " is" } else { "s are" }
            )
        } else {
            String::new()
        };
        format!(
            "irregular sampling: the time step from line {prev_line} is {} s, {:.2} % off the \
             nominal step {} s ({} Hz); allowed is {} %{rounding_note}.{cause} Repair the \
             recording, or resample it",
            sig(step),
            100.0 * dev / h,
            sig(h),
            sig(1.0 / h),
            sig(100.0 * self.tolerance),
        )
    }

    /// Number of time steps seen so far.
    pub fn steps(&self) -> usize {
        self.steps
    }

    /// The first and last time stamp in s.
    pub fn span_s(&self) -> Option<(f64, f64)> {
        Some((self.first?.time_s, self.prev?.time_s))
    }

    /// The largest step longer than 1.5 nominal steps, with the line it ends on.
    pub fn largest_gap(&self) -> Option<(f64, usize)> {
        self.largest_gap
    }

    /// Number of steps beyond the tolerance.
    pub fn irregular_steps(&self) -> usize {
        self.irregular
    }

    /// The statistics as a [`TimingReport`].
    pub fn report(&self, resampled: bool) -> TimingReport {
        let mean_step_s = match self.span_s() {
            Some((first, last)) if self.steps > 0 => (last - first) / self.steps as f64,
            _ => self.nominal_s,
        };
        TimingReport {
            median_step_s: self.median_s,
            jitter_rms_s: if self.steps > 0 {
                (self.sum_sq_dev / self.steps as f64).sqrt()
            } else {
                0.0
            },
            jitter_max_s: self.max_dev,
            resampled,
            from_time_column: true,
            nominal_step_s: self.nominal_s,
            mean_step_s,
            min_step_s: if self.steps > 0 {
                self.min_step
            } else {
                self.nominal_s
            },
            max_step_s: if self.steps > 0 {
                self.max_step
            } else {
                self.nominal_s
            },
            worst_step_line: self.worst_line,
            irregular_steps: self.irregular,
            jitter_tolerance: self.tolerance,
        }
    }
}

/// The message for a time stamp `time_s` that does not come after `prev_s` (on `prev_line`).
pub fn not_increasing_message(time_s: f64, prev_s: f64, prev_line: usize) -> String {
    let how = if time_s == prev_s {
        "repeats"
    } else {
        "is before"
    };
    format!(
        "time does not increase: {} s {how} {} s on line {prev_line}; time stamps must be \
         strictly increasing (sorted, no repeated rows)",
        sig(time_s),
        sig(prev_s),
    )
}

/// `x` with six significant digits and no trailing zeros (`0.00235208`, `425.08`).
pub fn sig(x: f64) -> String {
    if x == 0.0 || !x.is_finite() {
        return format!("{x}");
    }
    let magnitude = x.abs().log10().floor() as i32;
    if !(-5..=9).contains(&magnitude) {
        let text = format!("{x:.5e}");
        return match text.split_once('e') {
            Some((mantissa, exp)) if mantissa.contains('.') => format!(
                "{}e{exp}",
                mantissa.trim_end_matches('0').trim_end_matches('.')
            ),
            _ => text,
        };
    }
    let decimals = (5 - magnitude).max(0) as usize;
    let text = format!("{x:.decimals$}");
    if text.contains('.') {
        text.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        text
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nominal_step_is_robust_to_gaps_and_to_rounded_stamps() {
        // A dropped sample does not move the nominal step.
        let (median, nominal) = nominal_step(&[0.01, 0.01, 0.02, 0.01, 0.01]).unwrap();
        assert_eq!((median, nominal), (0.01, 0.01));
        // 1024 Hz printed with four decimals: steps 0.0009 and 0.0010.
        let times: Vec<f64> = (0..2048)
            .map(|i| ((i as f64 / 1024.0) * 1e4).round() / 1e4)
            .collect();
        let steps: Vec<f64> = times.windows(2).map(|w| w[1] - w[0]).collect();
        let (median, nominal) = nominal_step(&steps).unwrap();
        assert!((median - 0.001).abs() < 1e-12, "{median}");
        assert!((1.0 / nominal - 1024.0).abs() < 0.5, "{}", 1.0 / nominal);
        assert!(nominal_step(&[0.0, -1.0]).is_none());
    }

    fn checker(mode: TimingMode) -> TimingChecker {
        TimingChecker::new(&[0.01; 8], 0.01, mode).unwrap()
    }

    #[test]
    fn regular_steps_pass_and_statistics_are_exact() {
        let mut c = checker(TimingMode::Enforce);
        for (i, t) in [0.0, 0.01, 0.0201, 0.0301].iter().enumerate() {
            c.check(*t, 1e-6, i + 2).unwrap();
        }
        let r = c.report(false);
        assert_eq!(c.steps(), 3);
        assert!((r.jitter_max_s - 1e-4).abs() < 1e-12);
        assert!((r.jitter_rms_s - 1e-4 / 3f64.sqrt()).abs() < 1e-12);
        assert_eq!(r.worst_step_line, Some(4));
        assert!((r.mean_step_s - 0.0301 / 3.0).abs() < 1e-12);
        assert!((r.max_step_s - 0.0101).abs() < 1e-12);
        assert!((r.min_step_s - 0.01).abs() < 1e-12);
    }

    #[test]
    fn irregular_step_message_names_the_fix() {
        let mut c = checker(TimingMode::Enforce);
        c.check(0.0, 1e-6, 2).unwrap();
        c.check(0.01, 1e-6, 3).unwrap();
        let problem = c.check(0.025, 1e-6, 4).unwrap_err();
        let msg = problem.message;
        assert!(msg.contains("from line 3 is 0.015 s, 50.00 % off"), "{msg}");
        let hint = problem.hint.unwrap();
        assert!(
            hint.option == "resample" && hint.effect.contains("100 Hz grid"),
            "{hint:?}"
        );
        let msg = c.check(0.045, 1e-6, 5).unwrap_err().message;
        assert!(msg.contains("about 1 sample is missing"), "{msg}");
    }

    #[test]
    fn rounding_of_printed_stamps_is_allowed_for_but_not_a_dropped_sample() {
        let mut c = checker(TimingMode::Enforce);
        // Stamps printed with 3 decimals at 100 Hz: 0.011 instead of 0.0105 is fine ...
        c.check(0.0, 1e-3, 2).unwrap();
        c.check(0.011, 1e-3, 3).unwrap();
        c.check(0.020, 1e-3, 4).unwrap();
        // ... a missing sample is not, even with stamps printed to 0.1 s.
        let msg = c.check(0.040, 0.1, 5).unwrap_err().message;
        assert!(msg.contains("missing"), "{msg}");
    }

    #[test]
    fn non_increasing_time_is_an_error_unless_observing() {
        for mode in [TimingMode::Enforce, TimingMode::Resample] {
            let mut c = checker(mode);
            c.check(0.0, 1e-6, 2).unwrap();
            c.check(0.01, 1e-6, 3).unwrap();
            let msg = c.check(0.01, 1e-6, 4).unwrap_err().message;
            assert!(msg.contains("0.01 s repeats 0.01 s on line 3"), "{msg}");
            let msg = c.check(0.005, 1e-6, 5).unwrap_err().message;
            assert!(msg.contains("is before 0.01 s on line 3"), "{msg}");
        }
        let mut c = checker(TimingMode::Observe);
        c.check(0.0, 1e-6, 2).unwrap();
        c.check(-1.0, 1e-6, 3).unwrap();
    }

    #[test]
    fn resample_mode_counts_irregular_steps() {
        let mut c = checker(TimingMode::Resample);
        for (i, t) in [0.0, 0.01, 0.025, 0.05].iter().enumerate() {
            c.check(*t, 1e-6, i + 2).unwrap();
        }
        assert_eq!(c.irregular_steps(), 2);
        let (gap, line) = c.largest_gap().unwrap();
        assert!((gap - 0.025).abs() < 1e-12 && line == 5, "{gap} {line}");
    }

    #[test]
    fn sig_formats_six_significant_digits() {
        assert_eq!(sig(425.079_702_444), "425.08");
        assert_eq!(sig(0.002_352_083), "0.00235208");
        assert_eq!(sig(100.0), "100");
        assert_eq!(sig(1.0e-7), "1e-7");
        assert_eq!(sig(5.5e-9), "5.5e-9");
        assert_eq!(sig(-1.234_567_89e12), "-1.23457e12");
    }
}
