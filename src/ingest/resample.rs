//! Resampling irregularly time-stamped rows onto a uniform grid by linear interpolation.
//!
//! The grid starts at the first time stamp and steps by the nominal step (see
//! [`super::timing`]); it ends at the last grid point not after the last stamp. Each grid
//! value is the straight line between the two raw samples around it. Linear interpolation is
//! simple, local (so it streams with one row of state) and never overshoots; its price is a
//! slight low-pass: for a sine of frequency `f` sampled at `fs` the error is at most
//! `(pi f / fs)^2 / 2` of the amplitude (0.6 % at `fs / 20`, 2.4 % at `fs / 10`), which is
//! why resampling is an explicit choice (`resample`) and not the default. Gaps (dropped samples) are
//! bridged by a straight line; the stream warns about them.

/// Streaming linear resampler: push raw rows in time order, take grid rows out.
#[derive(Debug, Clone)]
pub struct LinearResampler {
    start_s: f64,
    step_s: f64,
    next_index: u64,
    prev_time_s: f64,
    prev: Vec<f64>,
    cur_time_s: f64,
    cur: Vec<f64>,
    pushed: usize,
}

impl LinearResampler {
    /// A resampler for `channels` channels onto the grid `start_s + k * step_s`.
    pub fn new(start_s: f64, step_s: f64, channels: usize) -> Self {
        Self {
            start_s,
            step_s,
            next_index: 0,
            prev_time_s: f64::NAN,
            prev: vec![0.0; channels],
            cur_time_s: f64::NAN,
            cur: vec![0.0; channels],
            pushed: 0,
        }
    }

    /// Adds the raw row `values` stamped `time_s` (later than every earlier stamp).
    pub fn push(&mut self, time_s: f64, values: &[f64]) {
        std::mem::swap(&mut self.prev, &mut self.cur);
        self.prev_time_s = self.cur_time_s;
        self.cur.copy_from_slice(values);
        self.cur_time_s = time_s;
        self.pushed += 1;
    }

    fn grid_time(&self, k: u64) -> f64 {
        self.start_s + k as f64 * self.step_s
    }

    /// Whether a grid point up to the latest stamp is still to be emitted.
    pub fn pending(&self) -> bool {
        self.pushed > 0 && self.grid_time(self.next_index) <= self.cur_time_s
    }

    /// Appends up to `limit` grid rows (one value per channel to each of `out`) that lie up
    /// to the latest stamp; returns how many.
    pub fn emit(&mut self, limit: usize, out: &mut [Vec<f64>]) -> usize {
        let mut emitted = 0;
        while emitted < limit && self.pending() {
            let t = self.grid_time(self.next_index);
            if self.pushed == 1 || t >= self.cur_time_s {
                for (o, &c) in out.iter_mut().zip(&self.cur) {
                    o.push(c);
                }
            } else {
                let w = (t - self.prev_time_s) / (self.cur_time_s - self.prev_time_s);
                for ((o, &p), &c) in out.iter_mut().zip(&self.prev).zip(&self.cur) {
                    o.push(p + w * (c - p));
                }
            }
            self.next_index += 1;
            emitted += 1;
        }
        emitted
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    fn run(times: &[f64], values: &[f64], step: f64) -> Vec<f64> {
        let mut r = LinearResampler::new(times[0], step, 1);
        let mut out = vec![Vec::new()];
        for (&t, &v) in times.iter().zip(values) {
            r.push(t, &[v]);
            // A limit of 1 per call exercises resuming inside a gap.
            while r.emit(1, &mut out) == 1 {}
        }
        out.pop().unwrap()
    }

    #[test]
    fn linear_data_are_reproduced_exactly_across_jitter_and_gaps() {
        let times = [0.0, 0.011, 0.019, 0.05, 0.061];
        let values: Vec<f64> = times.iter().map(|t| 3.0 - 2.0 * t).collect();
        let out = run(&times, &values, 0.01);
        assert_eq!(out.len(), 7);
        for (k, v) in out.iter().enumerate() {
            assert!(
                (v - (3.0 - 2.0 * 0.01 * k as f64)).abs() < 1e-12,
                "{k}: {v}"
            );
        }
    }

    #[test]
    fn jittered_sine_stays_within_the_linear_interpolation_bound() {
        // fs = 100 Hz, f = 5 Hz, stamps jittered by up to 20 % of a step (deterministic).
        let (fs, f) = (100.0, 5.0);
        let times: Vec<f64> = (0..400)
            .map(|i| (i as f64 + 0.2 * ((i * 7919 % 11) as f64 / 10.0 - 0.5)) / fs)
            .collect();
        let values: Vec<f64> = times.iter().map(|t| (2.0 * PI * f * t).sin()).collect();
        let out = run(&times, &values, 1.0 / fs);
        // Chord error of a unit sine over a raw interval of at most 1.2 steps.
        let bound = (2.0 * PI * f * 1.2 / fs).powi(2) / 8.0;
        for (k, v) in out.iter().enumerate() {
            let exact = (2.0 * PI * f * (times[0] + k as f64 / fs)).sin();
            assert!((v - exact).abs() <= bound, "{k}: {v} vs {exact}");
        }
        assert!(out.len() >= 398);
    }
}
