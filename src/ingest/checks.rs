//! Per-channel and per-record checks that need the whole record: flat channels (an error),
//! clipping, short records and an unexpected sample rate (warnings).
//!
//! All are accumulated sample by sample, so they work the same when streaming.
//!
//! **Clipping.** A sensor or ADC driven past its range holds its extreme value: the signal
//! shows flat tops at the same maximum (or minimum) on one or several peaks. A healthy,
//! finely quantised vibration signal reaches its exact extreme once. The warning fires when
//! the maximum or minimum is held for [`CLIP_RUN`] consecutive samples, or is reached
//! [`CLIP_COUNT`] times in all. Both thresholds are far from what free vibration does: at 128 Hz
//! a 1.6 Hz mode with a 16-bit ADC stays within one quantum of its peak for at most two
//! samples. On the four public recordings in the project's validation set each extreme occurs
//! exactly once.

use super::Unit;
use super::timing::sig;

/// A run of this many equal samples at a channel's extreme counts as clipping.
pub const CLIP_RUN: usize = 4;

/// This many samples equal to a channel's extreme count as clipping.
pub const CLIP_COUNT: usize = 8;

/// A record shorter than this many periods of the lowest frequency of interest is "short".
pub const MIN_PERIODS: f64 = 10.0;

/// Relative difference from the expected sample rate that gives a warning.
pub const RATE_TOLERANCE: f64 = 0.01;

/// How often and how long a channel sits at one extreme.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Extreme {
    value: f64,
    count: usize,
    longest_run: usize,
}

impl Extreme {
    fn new(value: f64) -> Self {
        Self {
            value,
            count: 1,
            longest_run: 1,
        }
    }
}

/// Running statistics of one channel.
#[derive(Debug, Clone)]
pub struct ChannelStats {
    samples: usize,
    prev: f64,
    run: usize,
    max: Extreme,
    min: Extreme,
}

impl Default for ChannelStats {
    fn default() -> Self {
        Self {
            samples: 0,
            prev: f64::NAN,
            run: 0,
            max: Extreme::new(f64::NEG_INFINITY),
            min: Extreme::new(f64::INFINITY),
        }
    }
}

impl ChannelStats {
    /// Adds one sample.
    #[inline]
    pub fn push(&mut self, x: f64) {
        self.samples += 1;
        self.run = if x == self.prev { self.run + 1 } else { 1 };
        self.prev = x;
        if x > self.max.value {
            self.max = Extreme::new(x);
        } else if x == self.max.value {
            self.max.count += 1;
            self.max.longest_run = self.max.longest_run.max(self.run);
        }
        if x < self.min.value {
            self.min = Extreme::new(x);
        } else if x == self.min.value {
            self.min.count += 1;
            self.min.longest_run = self.min.longest_run.max(self.run);
        }
    }

    /// Number of samples.
    pub fn samples(&self) -> usize {
        self.samples
    }

    /// Whether all samples are equal (zero variance); then `Some(value)`.
    pub fn flat_value(&self) -> Option<f64> {
        (self.samples > 0 && self.max.value == self.min.value).then_some(self.max.value)
    }

    /// A clipping warning for channel `name` (values in `unit`), if its extremes look held.
    pub fn clipping_warning(&self, name: &str, unit: &Unit) -> Option<String> {
        let describe = |which: &str, e: &Extreme| {
            (e.longest_run >= CLIP_RUN || e.count >= CLIP_COUNT).then(|| {
                format!(
                    "channel `{name}`: {} samples sit at the {which} {}{} (longest run {}): \
                     possible clipping (the sensor or recorder range exceeded) or a coarsely quantised signal",
                    e.count,
                    sig(e.value),
                    unit_suffix(unit),
                    e.longest_run
                )
            })
        };
        describe("maximum", &self.max).or_else(|| describe("minimum", &self.min))
    }
}

/// ` m/s^2` for a value's unit in a message, nothing when the unit is unknown.
pub fn unit_suffix(unit: &Unit) -> String {
    match unit {
        Unit::Unknown => String::new(),
        other => format!(" {other}"),
    }
}

/// A warning if the record is shorter than [`MIN_PERIODS`] periods of `lowest_frequency_hz`.
pub fn short_record_warning(duration_s: f64, lowest_frequency_hz: Option<f64>) -> Option<String> {
    let f = lowest_frequency_hz?;
    let needed_s = MIN_PERIODS / f;
    (duration_s < needed_s).then(|| {
        format!(
            "the record is {} s long, shorter than {MIN_PERIODS} periods of the lowest \
             frequency of interest ({} Hz needs at least {} s): damping and the lowest \
             frequencies will be poorly resolved",
            sig(duration_s),
            sig(f),
            sig(needed_s)
        )
    })
}

/// A warning if `rate_hz` differs from `expected_hz` by more than [`RATE_TOLERANCE`].
pub fn rate_warning(rate_hz: f64, expected_hz: Option<f64>) -> Option<String> {
    let expected = expected_hz?;
    let off = (rate_hz - expected) / expected;
    (off.abs() > RATE_TOLERANCE).then(|| {
        format!(
            "the sample rate is {} Hz, {:+.1} % from the expected {} Hz",
            sig(rate_hz),
            100.0 * off,
            sig(expected)
        )
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn stats(xs: &[f64]) -> ChannelStats {
        let mut s = ChannelStats::default();
        xs.iter().for_each(|&x| s.push(x));
        s
    }

    #[test]
    fn flat_channel_is_detected() {
        assert_eq!(stats(&[2.0; 5]).flat_value(), Some(2.0));
        assert_eq!(stats(&[2.0, 2.0, 2.0000001]).flat_value(), None);
    }

    #[test]
    fn held_extreme_is_clipping() {
        let sine: Vec<f64> = (0..1000).map(|i| (0.0628 * i as f64).sin()).collect();
        assert!(
            stats(&sine)
                .clipping_warning("s1", &Unit::MetersPerSecond2)
                .is_none()
        );
        let clipped: Vec<f64> = sine.iter().map(|x| x.clamp(-0.8, 0.8)).collect();
        let w = stats(&clipped)
            .clipping_warning("s1", &Unit::MetersPerSecond2)
            .unwrap();
        assert!(
            w.contains("channel `s1`") && w.contains("maximum 0.8 m/s^2"),
            "{w}"
        );
        // Clipped only at the bottom.
        let low: Vec<f64> = sine.iter().map(|x| x.max(-0.9)).collect();
        let w = stats(&low).clipping_warning("s2", &Unit::Unknown).unwrap();
        assert!(w.contains("minimum -0.9"), "{w}");
    }

    #[test]
    fn repeated_extreme_without_runs_is_clipping() {
        // Eight separate single samples at the same maximum.
        let spikes = |n: usize| -> Vec<f64> {
            (0..n)
                .map(|i| if i % 8 == 0 { 1.0 } else { 0.001 * i as f64 })
                .collect()
        };
        let w = stats(&spikes(64)).clipping_warning("s", &Unit::Unknown);
        assert!(w.unwrap().contains("8 samples sit at the maximum 1"));
        assert!(
            stats(&spikes(56))
                .clipping_warning("s", &Unit::Unknown)
                .is_none()
        );
    }

    #[test]
    fn exactly_periodic_synthetic_sine_is_flagged() {
        // A known limitation: 1 Hz sampled at 128 Hz reaches exactly 1.0 once per period, which
        // is what a recorder's rail looks like. Measured data are never exactly periodic.
        let xs: Vec<f64> = (0..1280)
            .map(|i| (std::f64::consts::TAU * i as f64 / 128.0).sin())
            .collect();
        assert!(stats(&xs).clipping_warning("s", &Unit::Unknown).is_some());
    }

    #[test]
    fn short_record_and_rate_warnings() {
        assert!(short_record_warning(60.0, Some(0.5)).is_none());
        let w = short_record_warning(15.0, Some(0.5)).unwrap();
        assert!(w.contains("needs at least 20 s"), "{w}");
        assert!(short_record_warning(1.0, None).is_none());
        assert!(rate_warning(128.0, Some(128.5)).is_none());
        let w = rate_warning(100.0, Some(128.0)).unwrap();
        assert!(w.contains("-21.9 %") && w.contains("128 Hz"), "{w}");
    }
}
