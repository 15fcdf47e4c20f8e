//! Steps 1-3 of the refinement: the band-passed, decimated responses, the impulsive events in
//! them and the free-decay windows after each event (module docs of [`super`]).

use nalgebra::DMatrix;

use crate::signal::{FilterBand, butterworth};

use super::FreeDecayOptions;

/// Energy of all channels per sample, smoothed by a centred moving average of `width`
/// samples.
pub fn smoothed_energy(channels: &[Vec<f64>], width: usize) -> Vec<f64> {
    let n = channels.first().map_or(0, Vec::len);
    let mut e = vec![0.0; n];
    for c in channels {
        for (ei, v) in e.iter_mut().zip(c) {
            *ei += v * v;
        }
    }
    let width = width.clamp(1, n.max(1));
    let mut prefix = Vec::with_capacity(n + 1);
    prefix.push(0.0);
    for v in &e {
        let last = prefix.last().copied().unwrap_or(0.0);
        prefix.push(last + v);
    }
    let half = width / 2;
    (0..n)
        .map(|i| {
            let a = i.saturating_sub(half);
            let b = (i + width - half).min(n);
            (prefix[b] - prefix[a]) / (b - a) as f64
        })
        .collect()
}

/// The samples of the events in `energy` (sample rate `fs`), in time order (module docs,
/// step 2).
pub fn detect_events(energy: &[f64], fs: f64, options: &FreeDecayOptions) -> Vec<usize> {
    let n = energy.len();
    if n == 0 {
        return Vec::new();
    }
    let mut sorted: Vec<f64> = energy.to_vec();
    sorted.sort_by(f64::total_cmp);
    let median = sorted[n / 2];
    if median <= 0.0 {
        return Vec::new();
    }
    let lookback = (options.lookback_s * fs).round() as usize;
    let separation = options.min_separation_s * fs;
    let least_history = (0.5 * fs).round() as usize;
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&a, &b| energy[b].total_cmp(&energy[a]));
    let mut events: Vec<usize> = Vec::new();
    for i in order {
        if energy[i] < options.min_peak_ratio * median {
            break;
        }
        if events.iter().any(|&p| (p.abs_diff(i) as f64) < separation) {
            continue;
        }
        let lo = i.saturating_sub(lookback);
        if i - lo < least_history {
            continue;
        }
        let least = energy[lo..i].iter().copied().fold(f64::INFINITY, f64::min);
        if energy[i] >= options.min_rise * least {
            events.push(i);
        }
    }
    events.sort_unstable();
    events
}

/// The fitted window `[start, end)` of each event, in samples (module docs, step 3); events
/// whose window would be shorter than two seconds are left out.
pub fn decay_windows(
    events: &[usize],
    n: usize,
    fs: f64,
    options: &FreeDecayOptions,
) -> Vec<(usize, usize)> {
    let after = (options.start_after_peak_s * fs).round() as usize;
    let len = (options.window_s * fs).round() as usize;
    let lookback = (options.lookback_s * fs).round() as usize;
    let least = (2.0 * fs).round() as usize;
    events
        .iter()
        .enumerate()
        .filter_map(|(i, &p)| {
            let start = p + after;
            let next = events.get(i + 1).map_or(n, |&q| q.saturating_sub(lookback));
            let end = (start + len).min(next).min(n);
            (end > start && end - start >= least).then_some((start, end))
        })
        .collect()
}

/// The record as the fit sees it (steps 1-3): the responses band-passed around the modes
/// and decimated, the events found in them and the windows after each.
pub(crate) struct DecayRecord {
    /// Band-pass edges, Hz.
    pub edges: (f64, f64),
    /// Sample rate after decimation, Hz.
    pub fs: f64,
    /// The band-passed, decimated channels.
    pub y: Vec<Vec<f64>>,
    /// The events' energy peaks, samples of `y`.
    pub events: Vec<usize>,
    /// The windows `[start, end)`, samples of `y`.
    pub windows: Vec<(usize, usize)>,
    /// The windows of `y`, each `samples x channels`.
    pub blocks: Vec<DMatrix<f64>>,
}

impl DecayRecord {
    /// Band-passes `channels` (sampled at `fs`) to `edges`, decimates them to about four
    /// samples per period of the upper edge and finds the events and their windows. `None`
    /// when the filter cannot be designed or no window is left.
    pub(crate) fn prepare(
        channels: &[&[f64]],
        fs: f64,
        edges: (f64, f64),
        options: &FreeDecayOptions,
    ) -> Option<Self> {
        let filter = butterworth(
            4,
            FilterBand::BandPass {
                low_hz: edges.0,
                high_hz: edges.1,
            },
            fs,
        )
        .ok()?;
        let step = ((fs / (4.0 * edges.1)).floor() as usize).max(1);
        let fsd = fs / step as f64;
        let filtered = filter.filtfilt_many(channels);
        let y: Vec<Vec<f64>> = filtered
            .iter()
            .map(|c| c.iter().step_by(step).copied().collect())
            .collect();
        let energy = smoothed_energy(&y, (options.smoothing_s * fsd).round() as usize);
        let events = detect_events(&energy, fsd, options);
        let mut record = Self {
            edges,
            fs: fsd,
            events,
            windows: Vec::new(),
            blocks: Vec::new(),
            y,
        };
        record.windows = decay_windows(&record.events, record.samples(), fsd, options);
        record.blocks = record.blocks_of(&record.windows);
        (!record.windows.is_empty()).then_some(record)
    }

    /// Samples per channel.
    pub(crate) fn samples(&self) -> usize {
        self.y.first().map_or(0, Vec::len)
    }

    /// The windows `windows` of the channels, each `samples x channels`.
    pub(crate) fn blocks_of(&self, windows: &[(usize, usize)]) -> Vec<DMatrix<f64>> {
        let s = self.y.len();
        windows
            .iter()
            .map(|&(a, b)| DMatrix::from_fn(b - a, s, |t, c| self.y[c][a + t]))
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::identify::free_decay::test_signals::{decay, narrow_band_noise};
    use crate::synth::prng::Xoshiro256PlusPlus;

    #[test]
    fn a_prepared_record_holds_the_decay_after_its_event() {
        // 40 s at 128 Hz, two channels: weak narrow-band noise, and from 12 s the decay of
        // a 2.2 Hz mode (damping 1.5 %) with other amplitudes per channel.
        let (fs, n, onset) = (128.0, 40 * 128, 12 * 128);
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(7);
        let free = decay(n - onset, fs, &[(2.2, 0.015, 1.0, 0.0)]);
        let channels: Vec<Vec<f64>> = [1.0, -0.6]
            .iter()
            .map(|&gain| {
                let mut c = narrow_band_noise(&mut rng, n, fs, (2.2, 0.015), 0.01);
                for (ci, v) in c[onset..].iter_mut().zip(&free) {
                    *ci += gain * v;
                }
                c
            })
            .collect();
        let views: Vec<&[f64]> = channels.iter().map(Vec::as_slice).collect();
        let options = FreeDecayOptions::default();
        let record = DecayRecord::prepare(&views, fs, (1.4, 3.5), &options).expect("a record");
        // Decimated to about four samples per period of the upper edge: 128 / 9.
        assert_eq!(record.fs, fs / 9.0);
        assert_eq!(record.y.len(), 2);
        assert_eq!(record.samples(), n.div_ceil(9));
        // One event, at the decay's start (within the energy's smoothing), and its window
        // from `start_after_peak_s` after it for `window_s`.
        assert_eq!(record.events.len(), 1, "{:?}", record.events);
        let peak_s = record.events[0] as f64 / record.fs;
        assert!((peak_s - 12.0).abs() < options.smoothing_s, "{peak_s}");
        let (a, b) = record.windows[0];
        assert_eq!(record.windows.len(), 1);
        assert_eq!(
            a - record.events[0],
            (options.start_after_peak_s * record.fs).round() as usize
        );
        assert_eq!(b - a, (options.window_s * record.fs).round() as usize);
        // The blocks are those windows of the band-passed channels.
        assert_eq!(record.blocks.len(), 1);
        assert_eq!(record.blocks[0].shape(), (b - a, 2));
        for t in 0..b - a {
            for c in 0..2 {
                assert_eq!(record.blocks[0][(t, c)], record.y[c][a + t]);
            }
        }
        // The channels keep their ratio through the filter: the decay dominates the window.
        let ratio = record.blocks[0].column(1).dot(&record.blocks[0].column(0))
            / record.blocks[0].column(0).norm_squared();
        assert!((ratio + 0.6).abs() < 0.02, "{ratio}");
        // Noise alone has no event, so no record.
        let quiet: Vec<Vec<f64>> = (0..2)
            .map(|_| narrow_band_noise(&mut rng, n, fs, (2.2, 0.015), 0.01))
            .collect();
        let views: Vec<&[f64]> = quiet.iter().map(Vec::as_slice).collect();
        assert!(DecayRecord::prepare(&views, fs, (1.4, 3.5), &options).is_none());
    }

    #[test]
    fn events_are_sharp_rises_and_not_decay_tails() {
        // Baseline energy 1, two events at 10 s and 30 s decaying with a 3 s time constant,
        // and a slow swell at 50 s that rises over 10 s.
        let fs = 20.0;
        let n = (70.0 * fs) as usize;
        let energy: Vec<f64> = (0..n)
            .map(|i| {
                let t = i as f64 / fs;
                let event = |t0: f64, peak: f64| {
                    if t >= t0 {
                        peak * (-(t - t0) / 3.0).exp()
                    } else {
                        0.0
                    }
                };
                let swell = 20.0 * (-(t - 50.0).powi(2) / 50.0).exp();
                1.0 + event(10.0, 400.0) + event(30.0, 60.0) + swell
            })
            .collect();
        let events = detect_events(&energy, fs, &FreeDecayOptions::default());
        let times: Vec<f64> = events.iter().map(|&e| e as f64 / fs).collect();
        assert_eq!(times, vec![10.0, 30.0]);
        let windows = decay_windows(&events, n, fs, &FreeDecayOptions::default());
        assert_eq!(windows, vec![(206, 326), (606, 726)]);
    }
}
