//! In-memory synthetic Enterprise-like impulse tests for the identify tests and benches.
//! SYNTHETIC data: sums of exponentially decaying sinusoids with known frequency, damping,
//! nodal diameter and orientation, excited by an impulse at a known boom angle, plus white
//! noise and (optionally) a slow steady gondola-pendulum component.

#![allow(dead_code)]

use std::f64::consts::PI;
use std::path::PathBuf;

use enterprise_modal::ingest::sensors::{Sensor, SensorDirection, SensorLayout};
use enterprise_modal::ingest::{Channel, Recording, TimingReport, Unit};

/// One synthetic mode: `S(theta) = cos(n (theta - orientation))` (or `sin` when `sine`).
#[derive(Debug, Clone, Copy)]
pub struct SynthMode {
    pub frequency_hz: f64,
    pub damping_ratio: f64,
    pub nodal_diameter: usize,
    pub orientation_deg: f64,
    pub sine: bool,
}

impl SynthMode {
    pub fn shape(&self, theta_deg: f64) -> f64 {
        let x = self.nodal_diameter as f64 * (theta_deg - self.orientation_deg).to_radians();
        if self.sine { x.sin() } else { x.cos() }
    }
}

/// The paper's four modes: 1.6 and 2.2 Hz with one nodal diameter, 4.0 and 4.35 Hz with two,
/// oriented like the shipped synthetic example (antinodes at 45, 135, 30 and 75 deg) so that
/// every sensor sees every mode.
pub fn enterprise_modes() -> Vec<SynthMode> {
    let mode = |f, z, n, a| SynthMode {
        frequency_hz: f,
        damping_ratio: z,
        nodal_diameter: n,
        orientation_deg: a,
        sine: false,
    };
    vec![
        mode(1.6, 0.02, 1, 45.0),
        mode(2.2, 0.015, 1, 135.0),
        mode(4.0, 0.01, 2, 30.0),
        mode(4.35, 0.012, 2, 75.0),
    ]
}

/// A harder variant: the saddle pair oriented so that both show the same pattern with the
/// same amplitude at the sensors, and the n = 1 pair rotated by 20 deg.
pub fn equal_saddle_modes() -> Vec<SynthMode> {
    let mode = |f, z, n, a, sine| SynthMode {
        frequency_hz: f,
        damping_ratio: z,
        nodal_diameter: n,
        orientation_deg: a,
        sine,
    };
    vec![
        mode(1.6, 0.02, 1, 20.0, false),
        mode(2.2, 0.015, 1, 20.0, true),
        mode(4.0, 0.01, 2, 10.0, false),
        mode(4.35, 0.012, 2, 10.0, true),
    ]
}

/// Parameters of a synthetic test.
#[derive(Debug, Clone)]
pub struct SynthTest {
    pub modes: Vec<SynthMode>,
    pub sensor_angles_deg: Vec<f64>,
    pub impulse_angle_deg: f64,
    pub impulse_time_s: f64,
    pub sample_rate_hz: f64,
    pub duration_s: f64,
    /// White-noise standard deviation relative to the largest channel's RMS.
    pub noise_fraction: f64,
    /// Steady pendulum component: frequency in Hz and amplitude relative to the peak.
    pub pendulum: Option<(f64, f64)>,
    pub seed: u64,
}

impl Default for SynthTest {
    fn default() -> Self {
        Self {
            modes: enterprise_modes(),
            sensor_angles_deg: vec![0.0, 90.0, 180.0, 270.0],
            impulse_angle_deg: 288.0,
            impulse_time_s: 5.0,
            sample_rate_hz: 128.0,
            duration_s: 60.0,
            noise_fraction: 0.05,
            pendulum: None,
            seed: 1,
        }
    }
}

pub fn gaussian(n: usize, seed: u64) -> Vec<f64> {
    let mut s = seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1;
    let mut u = move || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        ((s >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    };
    (0..n)
        .map(|_| {
            let (a, b) = (u(), u());
            (-2.0 * a.ln()).sqrt() * (2.0 * PI * b).cos()
        })
        .collect()
}

impl SynthTest {
    /// Acceleration of sensor `j` (m/s^2) without noise.
    pub fn clean_channels(&self) -> Vec<Vec<f64>> {
        let n = (self.duration_s * self.sample_rate_hz) as usize;
        self.sensor_angles_deg
            .iter()
            .enumerate()
            .map(|(j, &theta)| {
                (0..n)
                    .map(|k| {
                        let t = k as f64 / self.sample_rate_hz;
                        let mut a = 0.0;
                        if t >= self.impulse_time_s {
                            let tau = t - self.impulse_time_s;
                            for m in &self.modes {
                                let w = 2.0 * PI * m.frequency_hz;
                                let wd = w * (1.0 - m.damping_ratio.powi(2)).sqrt();
                                a += m.shape(self.impulse_angle_deg)
                                    * m.shape(theta)
                                    * w
                                    * (-m.damping_ratio * w * tau).exp()
                                    * (wd * tau).sin();
                            }
                        }
                        if let Some((f, amp)) = self.pendulum {
                            a += amp * 10.0 * (2.0 * PI * f * t + j as f64).sin();
                        }
                        0.01 * a
                    })
                    .collect()
            })
            .collect()
    }

    pub fn recording(&self) -> Recording {
        let mut chans = self.clean_channels();
        let rms = chans
            .iter()
            .map(|c| (c.iter().map(|v| v * v).sum::<f64>() / c.len() as f64).sqrt())
            .fold(0.0, f64::max);
        for (j, c) in chans.iter_mut().enumerate() {
            let noise = gaussian(c.len(), self.seed * 100 + j as u64);
            for (v, e) in c.iter_mut().zip(noise) {
                *v += self.noise_fraction * rms * e;
            }
        }
        Recording {
            source: PathBuf::from("synthetic-enterprise.csv"),
            sample_rate_hz: self.sample_rate_hz,
            start_time_s: 0.0,
            channels: chans
                .into_iter()
                .enumerate()
                .map(|(j, samples)| Channel {
                    name: format!("s{}", j + 1),
                    unit: Unit::MetersPerSecond2,
                    samples,
                })
                .collect(),
            timing: TimingReport::uniform(self.sample_rate_hz),
            warnings: Vec::new(),
        }
    }

    pub fn layout(&self) -> SensorLayout {
        SensorLayout {
            sensors: self
                .sensor_angles_deg
                .iter()
                .enumerate()
                .map(|(j, a)| Sensor {
                    channel: format!("s{}", j + 1),
                    boom_angle_deg: *a,
                    direction: SensorDirection::Normal,
                    polarity: 1,
                    unit: None,
                })
                .collect(),
        }
    }
}
