//! Outlier screening: samples no analysis may receive, found row by row as the file is read.
//!
//! Two kinds, both named with their line and column:
//! - **out of range**: non-finite (a value that overflows on conversion to SI, `1.7e308 g`) or
//!   beyond the channel's limit: `max_abs` when given, else a physical range by unit
//!   ([`physical_limit`]: 10^6 m/s^2, about 100,000 g, beyond any accelerometer on a
//!   structure; 10^3 m/s; 10^9 N). A logger's overload value (`1.7e308`, `9.9e37`) is the
//!   typical case: left in, it makes every spectrum non-finite and hung the plotting.
//! - **isolated spikes**: a single sample far from both its neighbours while they agree with
//!   each other and with the sample before (see [`Screen`] for the test and its threshold).
//!   Force channels (unit N) are not tested: a hammer's force is a pulse a few samples long.
//!
//! [`SpikePolicy::Refuse`] (the default) makes the first one an error; [`SpikePolicy::Mask`]
//! replaces each by the mean of its neighbours (the previous sample alone when the next is
//! bad too) and reports every masked sample's line in the warnings. A run of more than
//! [`MAX_MASKED_RUN`] bad samples in a row is not an isolated outlier and stays an error.
//!
//! The screen delays the rows by one (a spike is recognised when the next sample is known),
//! the same in memory and when streaming.

use serde::Serialize;

use super::Unit;

/// Largest number of consecutive bad samples of one channel that masking bridges.
pub const MAX_MASKED_RUN: usize = 8;

/// How far (in units of the local spread, see [`Screen`]) a sample must stand from its
/// neighbours to count as a spike. With Gaussian noise the test needs a deviation of at least
/// about 8 standard deviations: probability ~1e-15 per sample.
pub const SPIKE_FACTOR: f64 = 10.0;

/// Masked samples listed by line in the warning, per channel.
const LISTED: usize = 5;

/// What to do with out-of-range samples and spikes (`spikes` of the ingest options).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum SpikePolicy {
    /// The first one is an error naming its line and column.
    #[default]
    Refuse,
    /// Each is replaced by the mean of its neighbours and reported in the warnings.
    Mask,
}

impl std::str::FromStr for SpikePolicy {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "refuse" => Ok(Self::Refuse),
            "mask" => Ok(Self::Mask),
            _ => Err(format!("expected refuse or mask, got `{s}`")),
        }
    }
}

/// The physical range of a channel in its SI unit: samples beyond it are refused or masked.
pub fn physical_limit(unit: &Unit) -> f64 {
    match unit {
        // Unknown units are read as accelerations (`units_override` applies to them).
        Unit::MetersPerSecond2 | Unit::Unknown => 1e6,
        Unit::MetersPerSecond => 1e3,
        Unit::Newton => 1e9,
        // Only guards the arithmetic: squares and sums of squares stay finite.
        Unit::Other(_) => 1e15,
    }
}

/// Why a sample was singled out.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum OutlierKind {
    /// Non-finite or beyond `limit` (in the channel's SI unit).
    OutOfRange {
        /// The largest magnitude accepted (SI).
        limit: f64,
    },
    /// An isolated spike: `deviation` from the mean of its neighbours, `spread` the local
    /// spread it was compared with.
    Spike {
        /// Distance from the mean of the two neighbours (SI).
        deviation: f64,
        /// The local spread it was compared with (SI).
        spread: f64,
    },
    /// More than [`MAX_MASKED_RUN`] bad samples in a row, ending on this line.
    LongRun {
        /// The line of the first bad sample of the run.
        first_line: usize,
        /// The range limit in force (SI).
        limit: f64,
    },
}

/// One outlier: channel index, line, value (in SI) and kind.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Outlier {
    /// Index of the channel.
    pub channel: usize,
    /// 1-based line of the sample.
    pub line: usize,
    /// The sample, in the channel's SI unit.
    pub value: f64,
    /// Why.
    pub kind: OutlierKind,
}

/// Masked samples of one channel.
#[derive(Debug, Clone, Default)]
struct Masked {
    count: usize,
    listed: Vec<Outlier>,
}

/// The screen for one recording: row by row, delayed by one row.
///
/// The spike test for sample `x[r]` of a channel, with `x[r-2]`, `x[r-1]` its (already
/// screened) predecessors and `x[r+1]` the next sample:
/// `|x[r] - (x[r-1] + x[r+1]) / 2| > SPIKE_FACTOR * (spread + s)`, where `spread` is the
/// larger of `|x[r-1] - x[r-2]|` and `|x[r+1] - x[r-1]|` (the neighbours move little) and `s`
/// the channel's median absolute first difference over the first block of rows (the noise
/// level). A step, an impact that rings on, or a signal near the Nyquist frequency (whose
/// neighbours move a lot) does not pass; a lone value that jumps away and straight back does.
/// A channel whose first block has no non-zero difference is not tested (no scale to judge).
#[derive(Debug, Clone)]
pub struct Screen<M> {
    policy: SpikePolicy,
    limits: Vec<f64>,
    scales: Vec<f64>,
    held: Vec<f64>,
    held_bad: Vec<bool>,
    held_meta: Option<(M, usize)>,
    ready: Vec<f64>,
    spare: Vec<f64>,
    spare_bad: Vec<bool>,
    prev1: Vec<f64>,
    prev2: Vec<f64>,
    history: usize,
    bad_run: Vec<usize>,
    bad_run_start: Vec<usize>,
    masked: Vec<Masked>,
}

impl<M: Copy> Screen<M> {
    /// A screen for channels with the given limits (SI units); `spike_tested[c]` says whether
    /// channel `c` is tested for spikes. Spike scales are set by [`Screen::set_scales`].
    pub fn new(policy: SpikePolicy, limits: Vec<f64>, spike_tested: &[bool]) -> Self {
        let n = limits.len();
        Self {
            policy,
            limits,
            scales: spike_tested
                .iter()
                .map(|&t| if t { f64::NAN } else { 0.0 })
                .collect(),
            held: vec![0.0; n],
            held_bad: vec![false; n],
            held_meta: None,
            ready: vec![0.0; n],
            spare: vec![0.0; n],
            spare_bad: vec![false; n],
            prev1: vec![0.0; n],
            prev2: vec![0.0; n],
            history: 0,
            bad_run: vec![0; n],
            bad_run_start: vec![0; n],
            masked: vec![Masked::default(); n],
        }
    }

    /// Sets the noise scale of every tested channel from `rows` rows of raw values (row-major,
    /// one value per channel): the median absolute first difference of the in-range values.
    pub fn set_scales(&mut self, values: &[f64], rows: usize) {
        let n = self.limits.len();
        if n == 0 || rows < 2 {
            return;
        }
        let mut diffs = Vec::with_capacity(rows);
        for c in 0..n {
            if self.scales[c] == 0.0 {
                continue;
            }
            diffs.clear();
            let ok = |x: f64| x.is_finite() && x.abs() <= self.limits[c];
            for r in 1..rows {
                let (a, b) = (values[(r - 1) * n + c], values[r * n + c]);
                if ok(a) && ok(b) && a != b {
                    diffs.push((b - a).abs());
                }
            }
            self.scales[c] = if diffs.is_empty() {
                0.0
            } else {
                let mid = diffs.len() / 2;
                *diffs.select_nth_unstable_by(mid, f64::total_cmp).1
            };
        }
    }

    /// Takes the next raw row (`values`, with `meta` and `line`); returns the previous row,
    /// screened, as its meta and line, with its values in [`Screen::ready`].
    pub fn push(
        &mut self,
        values: &[f64],
        meta: M,
        line: usize,
    ) -> Result<Option<(M, usize)>, Outlier> {
        let mut incoming = std::mem::take(&mut self.spare);
        incoming.clear();
        incoming.extend_from_slice(values);
        let mut incoming_bad = std::mem::take(&mut self.spare_bad);
        incoming_bad.clear();
        incoming_bad.resize(values.len(), false);
        for (c, &x) in values.iter().enumerate() {
            if x.is_finite() && x.abs() <= self.limits[c] {
                self.bad_run[c] = 0;
                continue;
            }
            let outlier = Outlier {
                channel: c,
                line,
                value: x,
                kind: OutlierKind::OutOfRange {
                    limit: self.limits[c],
                },
            };
            if self.policy == SpikePolicy::Refuse {
                return Err(outlier);
            }
            incoming_bad[c] = true;
            if self.bad_run[c] == 0 {
                self.bad_run_start[c] = line;
            }
            self.bad_run[c] += 1;
            if self.bad_run[c] > MAX_MASKED_RUN {
                return Err(Outlier {
                    kind: OutlierKind::LongRun {
                        first_line: self.bad_run_start[c],
                        limit: self.limits[c],
                    },
                    ..outlier
                });
            }
        }
        let result = match self.held_meta.take() {
            Some(meta_line) => {
                self.finalize(Some((&incoming, &incoming_bad)), meta_line.1)?;
                std::mem::swap(&mut self.ready, &mut self.held);
                Some(meta_line)
            }
            None => None,
        };
        self.spare = std::mem::replace(&mut self.held, incoming);
        self.spare_bad = std::mem::replace(&mut self.held_bad, incoming_bad);
        self.held_meta = Some((meta, line));
        Ok(result)
    }

    /// The last held row, screened without a successor (at the end of the record).
    pub fn flush(&mut self) -> Result<Option<(M, usize)>, Outlier> {
        let Some(meta_line) = self.held_meta.take() else {
            return Ok(None);
        };
        self.finalize(None, meta_line.1)?;
        std::mem::swap(&mut self.ready, &mut self.held);
        Ok(Some(meta_line))
    }

    /// The values of the row last returned by [`Screen::push`] or [`Screen::flush`].
    pub fn ready(&self) -> &[f64] {
        &self.ready
    }

    /// Screens the held row in place (its successor `next`, if any) and moves the history on.
    fn finalize(&mut self, next: Option<(&[f64], &[bool])>, line: usize) -> Result<(), Outlier> {
        for c in 0..self.held.len() {
            let x = self.held[c];
            let next_ok = next.filter(|(_, bad)| !bad[c]).map(|(v, _)| v[c]);
            let prev = (self.history >= 1).then_some(self.prev1[c]);
            if self.held_bad[c] {
                let replacement = match (prev, next_ok) {
                    (Some(p), Some(n)) => 0.5 * (p + n),
                    (Some(p), None) => p,
                    (None, Some(n)) => n,
                    (None, None) => {
                        return Err(Outlier {
                            channel: c,
                            line,
                            value: x,
                            kind: OutlierKind::LongRun {
                                first_line: line,
                                limit: self.limits[c],
                            },
                        });
                    }
                };
                self.note_masked(Outlier {
                    channel: c,
                    line,
                    value: x,
                    kind: OutlierKind::OutOfRange {
                        limit: self.limits[c],
                    },
                });
                self.held[c] = replacement;
                continue;
            }
            let scale = self.scales[c];
            if scale > 0.0
                && self.history >= 2
                && let Some(n) = next_ok
            {
                let p1 = self.prev1[c];
                let spread = (p1 - self.prev2[c]).abs().max((n - p1).abs());
                let level = 0.5 * (p1 + n);
                let deviation = x - level;
                if deviation.abs() > SPIKE_FACTOR * (spread + scale) {
                    let outlier = Outlier {
                        channel: c,
                        line,
                        value: x,
                        kind: OutlierKind::Spike {
                            deviation,
                            spread: spread + scale,
                        },
                    };
                    if self.policy == SpikePolicy::Refuse {
                        return Err(outlier);
                    }
                    self.note_masked(outlier);
                    self.held[c] = level;
                }
            }
        }
        std::mem::swap(&mut self.prev2, &mut self.prev1);
        self.prev1.copy_from_slice(&self.held);
        self.history += 1;
        Ok(())
    }

    fn note_masked(&mut self, outlier: Outlier) {
        let m = &mut self.masked[outlier.channel];
        m.count += 1;
        if m.listed.len() < LISTED {
            m.listed.push(outlier);
        }
    }

    /// Number of masked samples per channel.
    pub fn masked_counts(&self) -> Vec<usize> {
        self.masked.iter().map(|m| m.count).collect()
    }

    /// One warning per channel with masked samples, naming the first lines.
    pub fn warnings(&self, names: &[String], units: &[Unit]) -> Vec<String> {
        self.masked
            .iter()
            .enumerate()
            .filter(|(_, m)| m.count > 0)
            .map(|(c, m)| {
                let lines: Vec<String> = m
                    .listed
                    .iter()
                    .map(|o| format!("line {} ({})", o.line, describe(o, &units[c])))
                    .collect();
                format!(
                    "channel `{}`: {} sample{} masked by `spikes = mask` (replaced by the mean of \
                     the neighbours): {}{}",
                    names[c],
                    m.count,
                    if m.count == 1 { "" } else { "s" },
                    lines.join(", "),
                    if m.count > m.listed.len() {
                        ", ..."
                    } else {
                        ""
                    }
                )
            })
            .collect()
    }
}

/// A short description of an outlier: its value and why it was singled out.
pub fn describe(o: &Outlier, unit: &Unit) -> String {
    let u = super::checks::unit_suffix(unit);
    match o.kind {
        OutlierKind::OutOfRange { .. } if !o.value.is_finite() => {
            format!("{}{u}, not a finite number after conversion to SI", o.value)
        }
        OutlierKind::OutOfRange { limit } => {
            format!("{:e}{u}, beyond the limit +-{limit:e}{u}", o.value)
        }
        OutlierKind::Spike { deviation, spread } => format!(
            "{:e}{u}, an isolated spike {:.3e}{u} from its neighbours, {:.0} times their spread",
            o.value,
            deviation.abs(),
            deviation.abs() / spread
        ),
        OutlierKind::LongRun { first_line, limit } => format!(
            "{:e}{u}: samples beyond +-{limit:e}{u} on every line from {first_line}, more than \
             {MAX_MASKED_RUN} in a row, are not isolated outliers",
            o.value
        ),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Runs one channel through a screen; the screened values or the first outlier.
    fn run(policy: SpikePolicy, x: &[f64], limit: f64) -> Result<Vec<f64>, Outlier> {
        let mut s: Screen<()> = Screen::new(policy, vec![limit], &[true]);
        s.set_scales(x, x.len().min(64));
        let mut out = Vec::new();
        for (i, &v) in x.iter().enumerate() {
            if s.push(&[v], (), i + 2)?.is_some() {
                out.push(s.ready()[0]);
            }
        }
        if s.flush()?.is_some() {
            out.push(s.ready()[0]);
        }
        Ok(out)
    }

    fn noisy(n: usize) -> Vec<f64> {
        // A deterministic, noise-like signal: a 4 Hz sine at 128 Hz plus a chaotic sequence.
        let mut z = 0.3_f64;
        (0..n)
            .map(|k| {
                z = 3.99 * z * (1.0 - z);
                (2.0 * std::f64::consts::PI * 4.0 * k as f64 / 128.0).sin() + 0.05 * (z - 0.5)
            })
            .collect()
    }

    #[test]
    fn clean_signals_pass_unchanged() {
        let x = noisy(2000);
        assert_eq!(run(SpikePolicy::Refuse, &x, 1e6).unwrap(), x);
        // A step, a decaying impact and a signal at the Nyquist frequency are not spikes.
        let mut step = vec![0.01, -0.01, 0.02, 0.0, -0.02, 0.01];
        step.extend([5.0, 5.01, 4.99, 5.02, 5.0, 4.98]);
        assert!(run(SpikePolicy::Refuse, &step, 1e6).is_ok());
        let impact: Vec<f64> = (0..200)
            .map(|k| {
                if k < 50 {
                    0.01 * ((k % 3) as f64 - 1.0)
                } else {
                    40.0 * (-0.05 * (k - 50) as f64).exp() * ((k - 50) as f64 * 0.9).cos()
                }
            })
            .collect();
        assert!(run(SpikePolicy::Refuse, &impact, 1e6).is_ok());
        let nyquist: Vec<f64> = (0..200)
            .map(|k| if k % 2 == 0 { 1.0 } else { -1.0 } * (1.0 + 0.001 * k as f64))
            .collect();
        assert!(run(SpikePolicy::Refuse, &nyquist, 1e6).is_ok());
    }

    #[test]
    fn an_isolated_spike_is_refused_or_masked_with_its_line() {
        let mut x = noisy(500);
        x[300] = 1e3;
        let e = run(SpikePolicy::Refuse, &x, 1e6).unwrap_err();
        assert_eq!((e.line, e.value), (302, 1e3));
        assert!(matches!(e.kind, OutlierKind::Spike { .. }));
        let masked = run(SpikePolicy::Mask, &x, 1e6).unwrap();
        assert_eq!(masked.len(), x.len());
        assert!((masked[300] - 0.5 * (x[299] + x[301])).abs() < 1e-12);
        assert_eq!(&masked[..300], &x[..300]);
        assert_eq!(&masked[301..], &x[301..]);
    }

    #[test]
    fn out_of_range_and_non_finite_samples() {
        let mut x = noisy(100);
        x[40] = 1.7e308;
        let e = run(SpikePolicy::Refuse, &x, 1e6).unwrap_err();
        assert_eq!(e.line, 42);
        assert!(matches!(e.kind, OutlierKind::OutOfRange { limit } if limit == 1e6));
        x[41] = f64::INFINITY;
        let m = run(SpikePolicy::Mask, &x, 1e6).unwrap();
        // Two bad samples in a row: the first takes the previous sample, the second the mean
        // of the (masked) previous and the next.
        assert_eq!(m[40], x[39]);
        assert_eq!(m[41], 0.5 * (m[40] + x[42]));
        assert!(m.iter().all(|v| v.is_finite()));
        // A configured limit below the signal refuses it.
        assert!(run(SpikePolicy::Refuse, &noisy(100), 0.5).is_err());
    }

    #[test]
    fn a_long_run_of_bad_samples_is_not_masked() {
        let mut x = noisy(100);
        for v in &mut x[20..20 + MAX_MASKED_RUN + 1] {
            *v = 1e9;
        }
        let e = run(SpikePolicy::Mask, &x, 1e6).unwrap_err();
        assert!(
            matches!(e.kind, OutlierKind::LongRun { first_line: 22, .. }),
            "{e:?}"
        );
        for v in &mut x[20..] {
            *v = 0.1;
        }
        x[20] = 1e9;
        assert!(run(SpikePolicy::Mask, &x, 1e6).is_ok());
    }

    #[test]
    fn a_channel_without_a_noise_scale_is_not_spike_tested() {
        let mut x = vec![0.0; 100];
        x[50] = 1.0;
        // The first block (all of it here) has differences only at the blip: its scale is 1.
        assert!(run(SpikePolicy::Refuse, &x, 1e6).is_ok());
    }
}
