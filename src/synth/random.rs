//! Randomised Enterprise-like tests: many synthetic records with known modes, drawn from a
//! seed, to check an identification over cases instead of one hand-made example.
//!
//! [`random_enterprise_test`] draws one [`ImpulseTest`] from the ranges of
//! [`RandomTestRanges`] (the defaults are the cases of the identification acceptance suite):
//!
//! - four sensors on booms 0, 5, 10 and 15 (0/90/180/270 deg), normal, polarity +1;
//! - a close pair of one-nodal-diameter modes in 1.3-2.8 Hz, oriented 90 deg apart (the two
//!   orthogonal shapes of a split pair of a cyclic structure), at least 8 % apart in
//!   frequency (the measured Enterprise pair 1.6 / 2.2 Hz: 37 %); its orientation is uniform, so a sensor can sit on a nodal line (a shape
//!   component near zero: the node-line cases);
//! - a close pair of two-nodal-diameter modes in 3.6-4.7 Hz, 45 deg apart, 5 % to 15 %
//!   apart in frequency (the measured Enterprise pair 4.0 / 4.35 Hz: 8.75 %) and at least the sum of their damping ratios (their half-power bands
//!   do not overlap: two modes with one shape and overlapping bands are one resonance that
//!   beats, not two that any method can resolve). With four sensors 90 deg apart both have
//!   the *same* sensor shape `c (+1, -1, +1, -1)`; the orientation is drawn so that each
//!   keeps `|c| >= 0.35` (a saddle mode with a node at every sensor cannot be seen by any
//!   method);
//! - damping ratios log-uniform in 0.6-3 % (a scale parameter: each factor of the range as
//!   likely; a quarter of the modes above 2 %), modal mass 4000 kg;
//! - 1 to 3 countermovement jumps (55-95 kg, 0.15-0.35 m) on random booms, at least 12 s
//!   apart, the first 2-8 s into the record, the last at least 10 s before its end; the booms
//!   are redrawn until every mode has a participation of at least 0.3 in one of the jumps (as
//!   a test engineer plans them); single jumps may still sit near a node of a mode that
//!   another jump excites;
//! - ambient random loading at the 20 boom tips ([`AmbientExcitation`]) with a force spectral
//!   density drawn so that the ambient response of a mode is a few hundredths of m/s^2;
//! - 45-90 s at 128 or 256 Hz, 0.01-0.03 m/s^2 RMS noise, a gondola swing of 0-0.05 m/s^2.
//!
//! The draws use the crate's documented generator ([`super::prng`]), stream
//! [`RANDOM_TEST_STREAM`] of the seed; the record's own noise and ambient forces use the seed's
//! other streams, so a seed gives the same test everywhere.

use super::force::ForceShape;
use super::impulse_test::{AmbientExcitation, GondolaSwing, ImpulseTest, Jump, SynthSensor};
use super::mode::Mode;
use super::prng::Xoshiro256PlusPlus;
use crate::error::Result;
use crate::ingest::sensors::SensorDirection;

/// PRNG stream of the parameter draws.
pub const RANDOM_TEST_STREAM: u64 = 0x300;

/// Least participation (shape at the jump's boom) of every mode in one of the jumps.
pub const MIN_PARTICIPATION: f64 = 0.3;

/// The ranges the parameters are drawn from (uniformly unless stated).
#[derive(Debug, Clone, PartialEq)]
pub struct RandomTestRanges {
    /// Frequency range of the one-nodal-diameter pair, Hz.
    pub pair_n1_hz: (f64, f64),
    /// Least relative separation of that pair.
    pub pair_n1_min_separation: f64,
    /// Frequency range of the two-nodal-diameter pair, Hz.
    pub pair_n2_hz: (f64, f64),
    /// Relative separation of that pair, least and largest.
    pub pair_n2_separation: (f64, f64),
    /// Damping ratios (drawn log-uniformly).
    pub damping_ratio: (f64, f64),
    /// Record length, s.
    pub duration_s: (f64, f64),
    /// Sample rates to choose from (equally likely), Hz.
    pub sample_rates_hz: Vec<f64>,
    /// Number of jumps, least and most.
    pub jumps: (usize, usize),
    /// Ambient force RMS per boom at 128 Hz, N (scaled with `sqrt(fs / 128)` so that the
    /// force spectral density does not depend on the sample rate).
    pub ambient_force_rms_n_at_128_hz: (f64, f64),
    /// Measurement noise RMS, m/s^2.
    pub noise_rms_m_s2: (f64, f64),
    /// Gondola-swing amplitude, m/s^2.
    pub swing_amplitude_m_s2: (f64, f64),
}

impl Default for RandomTestRanges {
    fn default() -> Self {
        Self {
            pair_n1_hz: (1.3, 2.8),
            pair_n1_min_separation: 0.08,
            pair_n2_hz: (3.6, 4.7),
            pair_n2_separation: (0.05, 0.15),
            damping_ratio: (0.006, 0.03),
            duration_s: (45.0, 90.0),
            sample_rates_hz: vec![128.0, 256.0],
            jumps: (1, 3),
            ambient_force_rms_n_at_128_hz: (5.0, 20.0),
            noise_rms_m_s2: (0.01, 0.03),
            swing_amplitude_m_s2: (0.0, 0.05),
        }
    }
}

struct Draw(Xoshiro256PlusPlus);

impl Draw {
    fn uniform(&mut self, (lo, hi): (f64, f64)) -> f64 {
        lo + (hi - lo) * self.0.uniform()
    }
    fn index(&mut self, n: usize) -> usize {
        ((self.0.uniform() * n as f64) as usize).min(n.saturating_sub(1))
    }
}

/// Draws the pair `(f_low, f_high)` in `range` with relative separation in `separation`.
fn pair(d: &mut Draw, range: (f64, f64), separation: (f64, f64)) -> (f64, f64) {
    loop {
        let a = d.uniform(range);
        let b = a * (1.0 + d.uniform(separation));
        if b <= range.1 {
            return (a, b);
        }
    }
}

/// One randomised Enterprise-like test (see the module docs). SYNTHETIC.
pub fn random_enterprise_test(seed: u64, ranges: &RandomTestRanges) -> Result<ImpulseTest> {
    let mut d = Draw(Xoshiro256PlusPlus::stream(seed, RANDOM_TEST_STREAM));
    let fs = ranges.sample_rates_hz[d.index(ranges.sample_rates_hz.len())];
    let duration_s = (2.0 * d.uniform(ranges.duration_s)).round() / 2.0;
    let (fa, fb) = pair(
        &mut d,
        ranges.pair_n1_hz,
        (ranges.pair_n1_min_separation, 1.0),
    );
    let alpha_1 = d.uniform((0.0, 180.0));
    // Saddle orientation with |cos 2a| and |sin 2a| >= 0.35: 2a mod 90 in [20.5, 69.5] deg.
    let alpha_2 = loop {
        let a = d.uniform((0.0, 90.0));
        let c = (2.0 * a).to_radians();
        if c.cos().abs() >= 0.35 && c.sin().abs() >= 0.35 {
            break a;
        }
    };
    let (zlo, zhi) = ranges.damping_ratio;
    let mut zeta = || (zlo.ln() + (zhi.ln() - zlo.ln()) * d.0.uniform()).exp();
    let (za, zb, zc, zd) = (zeta(), zeta(), zeta(), zeta());
    // The saddle pair's half-power bands must not overlap.
    let (fc, fdd) = loop {
        let (a, b) = pair(&mut d, ranges.pair_n2_hz, ranges.pair_n2_separation);
        if b / a - 1.0 >= zc + zd {
            break (a, b);
        }
    };
    let modes = vec![
        Mode::out_of_plane(fa, za, 1, alpha_1)?,
        Mode::out_of_plane(fb, zb, 1, (alpha_1 + 90.0) % 360.0)?,
        Mode::out_of_plane(fc, zc, 2, alpha_2)?,
        Mode::out_of_plane(fdd, zd, 2, alpha_2 + 45.0)?,
    ];
    let count = ranges.jumps.0 + d.index(ranges.jumps.1 - ranges.jumps.0 + 1);
    let mut times = Vec::with_capacity(count);
    let mut t = d.uniform((2.0, 8.0));
    for _ in 0..count {
        if t > duration_s - 10.0 {
            break;
        }
        times.push(t);
        t += d.uniform((12.0, 25.0));
    }
    let forces: Vec<ForceShape> = times
        .iter()
        .map(|_| ForceShape::countermovement_jump(d.uniform((55.0, 95.0)), d.uniform((0.15, 0.35))))
        .collect();
    let booms = loop {
        let booms: Vec<f64> = times.iter().map(|_| 18.0 * d.index(20) as f64).collect();
        let excited = modes.iter().all(|m| {
            booms
                .iter()
                .any(|&b| m.shape(b, SensorDirection::Normal).abs() >= MIN_PARTICIPATION)
        });
        if excited {
            break booms;
        }
    };
    let jumps = times
        .iter()
        .zip(&booms)
        .zip(forces)
        .map(|((&t, &b), f)| Jump::new(b, t, f))
        .collect::<Result<Vec<_>>>()?;
    let ambient = d.uniform(ranges.ambient_force_rms_n_at_128_hz) * (fs / 128.0).sqrt();
    let swing = GondolaSwing {
        amplitude_m_s2: d.uniform(ranges.swing_amplitude_m_s2),
        damping_ratio: d.uniform((0.005, 0.01)),
        ..GondolaSwing::default()
    };
    let noise = d.uniform(ranges.noise_rms_m_s2);
    let sensors = (0..4)
        .map(|i| {
            SynthSensor::new(
                format!("s{}", i + 1),
                90.0 * f64::from(i),
                SensorDirection::Normal,
            )
        })
        .collect();
    ImpulseTest::enterprise()
        .with_seed(seed)?
        .with_sample_rate_hz(fs)?
        .with_duration_s(duration_s)?
        .with_sensors(sensors)?
        .with_modes(modes)?
        .with_jumps(jumps)?
        .with_ambient(Some(AmbientExcitation::at_booms(ambient)?))?
        .with_gondola_swing(swing)?
        .with_noise_rms_m_s2(noise)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn draws_are_inside_the_ranges_and_repeat_with_the_seed() {
        let ranges = RandomTestRanges::default();
        for seed in 1..40 {
            let t = random_enterprise_test(seed, &ranges).unwrap();
            t.validate().unwrap();
            assert_eq!(t, random_enterprise_test(seed, &ranges).unwrap());
            let m = t.modes();
            assert_eq!(m.len(), 4);
            for k in 0..2 {
                assert!((1.3..=2.8).contains(&m[k].frequency_hz));
                assert!((3.6..=4.7).contains(&m[k + 2].frequency_hz));
            }
            assert!(m[1].frequency_hz >= 1.08 * m[0].frequency_hz - 1e-12);
            let sep = m[3].frequency_hz / m[2].frequency_hz - 1.0;
            assert!((0.05 - 1e-12..=0.15 + 1e-12).contains(&sep), "{sep}");
            assert!(sep >= m[2].damping_ratio + m[3].damping_ratio);
            for mode in m {
                assert!(
                    t.jumps()
                        .iter()
                        .any(|j| j.participation(mode).abs() >= MIN_PARTICIPATION)
                );
            }
            assert!(m.iter().all(|m| (0.006..=0.03).contains(&m.damping_ratio)));
            assert!((1..=3).contains(&t.jumps().len()));
            assert!((45.0..=90.0).contains(&t.duration_s()));
            // Every saddle mode is seen by every sensor.
            for row in t.sensor_shapes() {
                assert!(row[2].abs() >= 0.35 - 1e-9 && row[3].abs() >= 0.35 - 1e-9);
            }
            assert!(t.ambient().is_some_and(|a| a.force_rms_n > 0.0));
        }
        assert_ne!(
            random_enterprise_test(1, &ranges).unwrap(),
            random_enterprise_test(2, &ranges).unwrap()
        );
    }
}
