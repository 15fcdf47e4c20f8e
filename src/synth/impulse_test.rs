//! [`ImpulseTest`]: the parameters of one synthetic jump test on the wheel, and the generator
//! that turns them into a [`Recording`].
//!
//! Signal model, sensor `s` at boom angle `theta_s`, measuring in direction `d_s` with polarity
//! `p_s` (+1, or -1 when mounted the other way round):
//!
//! ```text
//! y_s(t) = p_s [ sum_k phi_k(theta_s, d_s) q_k''(t) + g_s(t) ] + o_s + r_s t + e_s(t)
//! ```
//!
//! - `q_k` obeys `q'' + 2 zeta_k omega_k q' + omega_k^2 q = sum_j phi_k(theta_j, d_j) F_j(t) / m_k`,
//!   solved exactly by [`ModalOscillator`] for the jump forces `F_j` of [`super::force`];
//!   a jump pushes down, i.e. along -normal, so `phi_k(theta_j, d_j)` is minus the normal shape;
//! - `g_s(t) = A exp(-zeta_p omega_p t) sin(omega_p sqrt(1 - zeta_p^2) t + psi_s)` is the
//!   gondolas' pendulum swing leaking into the boom sensors: `omega_p = sqrt(g / L)` with
//!   `L = 0.994 m`, i.e. 0.5 Hz; the gondolas are already swinging when the record starts
//!   (boarding, wind), with a phase `psi_s` per sensor drawn from the seed. It is a nuisance
//!   component (not coupled to the modes) that an identification must not mistake for a mode;
//! - `o_s + r_s t` is the sensor's offset and drift; `e_s` white Gaussian noise of RMS
//!   `noise_rms_m_s2`, an independent stream of the seed per channel.
//!
//! Everything is in SI: accelerations in m/s^2.

use std::path::PathBuf;

use serde::{Deserialize, Serialize};

use super::force::ForceShape;
use super::mode::{MAX_DAMPING_RATIO, Mode};
use super::prng::Xoshiro256PlusPlus;
use super::sdof::{LinearLoadRecurrence, ModalOscillator};
use super::{GONDOLA_PENDULUM_LENGTH_M, GRAVITY_M_S2};
use crate::error::{Error, Result};
use crate::ingest::sensors::{Sensor, SensorDirection, SensorLayout};
use crate::ingest::{Channel, Recording, TimingReport, Unit};

/// Largest number of samples (all channels together) one test may have: 50 million values
/// (400 MB), far beyond an hour of 16 channels at 128 Hz.
pub const MAX_TOTAL_SAMPLES: usize = 50_000_000;

/// Fewest samples per channel.
pub const MIN_SAMPLES: usize = 16;

/// PRNG stream of the gondola-swing phases; noise channel `c` uses `NOISE_STREAM_BASE + c`.
const SWING_STREAM: u64 = 1;
const NOISE_STREAM_BASE: u64 = 0x100;
/// Ambient load point `b` uses `AMBIENT_STREAM_BASE + b`.
const AMBIENT_STREAM_BASE: u64 = 0x200;

/// One synthetic sensor: where it sits, how it measures, and its errors.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SynthSensor {
    /// Channel name (CSV column without the unit).
    pub channel: String,
    /// Angle of the sensor's boom around the wheel axis, degrees.
    pub boom_angle_deg: f64,
    /// Measuring direction.
    pub direction: SensorDirection,
    /// +1, or -1 for a sensor mounted the other way round (declared in the layout).
    #[serde(default = "default_polarity")]
    pub polarity: i8,
    /// Constant offset of the recorded signal, m/s^2.
    #[serde(default)]
    pub offset_m_s2: f64,
    /// Linear drift of the recorded signal, m/s^2 per s.
    #[serde(default)]
    pub drift_m_s2_per_s: f64,
}

fn default_polarity() -> i8 {
    1
}

impl SynthSensor {
    /// A sensor with polarity +1 and no offset or drift.
    pub fn new(
        channel: impl Into<String>,
        boom_angle_deg: f64,
        direction: SensorDirection,
    ) -> Self {
        Self {
            channel: channel.into(),
            boom_angle_deg,
            direction,
            polarity: 1,
            offset_m_s2: 0.0,
            drift_m_s2_per_s: 0.0,
        }
    }

    /// The same sensor as an entry of a [`SensorLayout`] (what the test report declares).
    pub fn to_sensor(&self) -> Sensor {
        Sensor {
            channel: self.channel.clone(),
            boom_angle_deg: self.boom_angle_deg,
            direction: self.direction,
            polarity: self.polarity,
            unit: None,
        }
    }

    /// A sensor from a layout entry, without offset or drift.
    pub fn from_sensor(sensor: &Sensor) -> Self {
        Self {
            channel: sensor.channel.clone(),
            boom_angle_deg: sensor.boom_angle_deg,
            direction: sensor.direction,
            polarity: sensor.polarity,
            offset_m_s2: 0.0,
            drift_m_s2_per_s: 0.0,
        }
    }

    fn validate(&self, name: &str) -> Result<()> {
        let c = &self.channel;
        if c.is_empty() || c.trim() != c || c.contains([',', ';', '\t', '"', '\n', '\r']) {
            return Err(Error::parameter(
                format!("{name}.channel"),
                format!(
                    "`{c}`: a channel name must be non-empty, without surrounding spaces and \
                     without , ; tab \" or line breaks (it becomes a CSV column)"
                ),
            ));
        }
        let lower = c.to_ascii_lowercase();
        if lower == "t" || lower.starts_with("time") {
            return Err(Error::parameter(
                format!("{name}.channel"),
                format!("`{c}` would be taken for the time column; choose another name"),
            ));
        }
        if !self.boom_angle_deg.is_finite() {
            return Err(Error::parameter(
                format!("{name}.boom_angle_deg"),
                format!(
                    "must be a finite angle in degrees, got {}",
                    self.boom_angle_deg
                ),
            ));
        }
        if self.polarity != 1 && self.polarity != -1 {
            return Err(Error::parameter(
                format!("{name}.polarity"),
                format!("must be 1 or -1, got {}", self.polarity),
            ));
        }
        for (field, v) in [
            ("offset_m_s2", self.offset_m_s2),
            ("drift_m_s2_per_s", self.drift_m_s2_per_s),
        ] {
            if !v.is_finite() {
                return Err(Error::parameter(
                    format!("{name}.{field}"),
                    format!("must be finite, got {v}"),
                ));
            }
        }
        Ok(())
    }
}

/// Which way a jump's force acts on the boom.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum ForceDirection {
    /// Down, i.e. along -normal (a person jumping on the horizontal wheel).
    #[default]
    Down,
    /// Along +tangential (someone pushing the wheel round; excites torsion modes).
    Tangential,
}

/// One excitation: a force history applied at a boom tip from `time_s` on.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Jump {
    /// Boom angle of the load point, degrees.
    pub boom_angle_deg: f64,
    /// Start of the force history, s from the start of the record.
    pub time_s: f64,
    /// Direction of the force.
    #[serde(default)]
    pub direction: ForceDirection,
    /// The force history.
    #[serde(default)]
    pub force: ForceShape,
}

impl Jump {
    /// A downward jump at `boom_angle_deg` starting at `time_s` with the given force.
    pub fn new(boom_angle_deg: f64, time_s: f64, force: ForceShape) -> Result<Self> {
        let j = Self {
            boom_angle_deg,
            time_s,
            direction: ForceDirection::Down,
            force,
        };
        j.validate("jump", f64::INFINITY)?;
        Ok(j)
    }

    /// The same jump pushing in `direction`.
    pub fn with_direction(mut self, direction: ForceDirection) -> Self {
        self.direction = direction;
        self
    }

    /// The participation of `mode` in this load: its shape at the load point in the load's
    /// direction (minus the normal shape for a downward push).
    pub fn participation(&self, mode: &Mode) -> f64 {
        match self.direction {
            ForceDirection::Down => -mode.shape(self.boom_angle_deg, SensorDirection::Normal),
            ForceDirection::Tangential => {
                mode.shape(self.boom_angle_deg, SensorDirection::Tangential)
            }
        }
    }

    fn validate(&self, name: &str, duration_s: f64) -> Result<()> {
        if !self.boom_angle_deg.is_finite() {
            return Err(Error::parameter(
                format!("{name}.boom_angle_deg"),
                format!(
                    "must be a finite angle in degrees, got {}",
                    self.boom_angle_deg
                ),
            ));
        }
        if !(self.time_s.is_finite() && self.time_s >= 0.0 && self.time_s < duration_s) {
            return Err(Error::parameter(
                format!("{name}.time_s"),
                format!(
                    "must lie in the record, [0, {duration_s}) s, got {}",
                    self.time_s
                ),
            ));
        }
        self.force.validate(&format!("{name}.force"))
    }
}

/// The gondolas' slow pendulum swing as it leaks into the boom sensors.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GondolaSwing {
    /// Hinge to centre of mass of a gondola, m (0.994 m gives 0.5 Hz).
    #[serde(default = "default_pendulum_length_m")]
    pub pendulum_length_m: f64,
    /// Gravitational acceleration, m/s^2.
    #[serde(default = "default_gravity_m_s2")]
    pub gravity_m_s2: f64,
    /// Amplitude of the leaked acceleration at t = 0, m/s^2 (0 switches the swing off).
    #[serde(default = "default_swing_amplitude_m_s2")]
    pub amplitude_m_s2: f64,
    /// Damping ratio of the swing, in [0, 0.5].
    #[serde(default = "default_swing_damping_ratio")]
    pub damping_ratio: f64,
}

fn default_pendulum_length_m() -> f64 {
    GONDOLA_PENDULUM_LENGTH_M
}
fn default_gravity_m_s2() -> f64 {
    GRAVITY_M_S2
}
fn default_swing_amplitude_m_s2() -> f64 {
    0.03
}
fn default_swing_damping_ratio() -> f64 {
    0.01
}

impl Default for GondolaSwing {
    /// The Enterprise's gondolas: L = 0.994 m (0.5 Hz), 0.03 m/s^2 leaked, 1 % damping.
    fn default() -> Self {
        Self {
            pendulum_length_m: default_pendulum_length_m(),
            gravity_m_s2: default_gravity_m_s2(),
            amplitude_m_s2: default_swing_amplitude_m_s2(),
            damping_ratio: default_swing_damping_ratio(),
        }
    }
}

impl GondolaSwing {
    /// No swing at all.
    pub fn none() -> Self {
        Self {
            amplitude_m_s2: 0.0,
            ..Self::default()
        }
    }

    /// Small-angle pendulum frequency `sqrt(g / L) / (2 pi)`, Hz.
    pub fn frequency_hz(&self) -> f64 {
        (self.gravity_m_s2 / self.pendulum_length_m).sqrt() / std::f64::consts::TAU
    }

    fn validate(&self, name: &str) -> Result<()> {
        for (field, v) in [
            ("pendulum_length_m", self.pendulum_length_m),
            ("gravity_m_s2", self.gravity_m_s2),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(Error::parameter(
                    format!("{name}.{field}"),
                    format!("must be positive and finite, got {v}"),
                ));
            }
        }
        if !(self.amplitude_m_s2.is_finite() && self.amplitude_m_s2 >= 0.0) {
            return Err(Error::parameter(
                format!("{name}.amplitude_m_s2"),
                format!(
                    "must be >= 0 m/s^2 (0: no swing), got {}",
                    self.amplitude_m_s2
                ),
            ));
        }
        if !(self.damping_ratio >= 0.0 && self.damping_ratio <= MAX_DAMPING_RATIO) {
            return Err(Error::parameter(
                format!("{name}.damping_ratio"),
                format!(
                    "must be in [0, {MAX_DAMPING_RATIO}], got {}",
                    self.damping_ratio
                ),
            ));
        }
        Ok(())
    }
}

/// Stationary random (ambient) loading of the frame, as wind and machinery give: at each of
/// `load_points` equally spaced boom tips (the first at 0 deg) a vertical force that is white
/// Gaussian on the sample grid with RMS `force_rms_n` and linear in between, independent from
/// point to point (one PRNG stream per point). Each mode responds exactly to its modal force
/// `sum_b -phi_k(theta_b) F_b(t) / m_k` ([`LinearLoadRecurrence`]), from rest at t = 0.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AmbientExcitation {
    /// RMS of the random force at each load point, N.
    pub force_rms_n: f64,
    /// Number of load points around the wheel (default 20, one per boom).
    #[serde(default = "default_ambient_load_points")]
    pub load_points: usize,
}

fn default_ambient_load_points() -> usize {
    20
}

impl AmbientExcitation {
    /// Random forces of RMS `force_rms_n` at the 20 boom tips.
    pub fn at_booms(force_rms_n: f64) -> Result<Self> {
        let a = Self {
            force_rms_n,
            load_points: default_ambient_load_points(),
        };
        a.validate("ambient")?;
        Ok(a)
    }

    fn validate(&self, name: &str) -> Result<()> {
        if !(self.force_rms_n.is_finite() && self.force_rms_n >= 0.0 && self.force_rms_n <= 1e7) {
            return Err(Error::parameter(
                format!("{name}.force_rms_n"),
                format!("must be in [0, 1e7] N, got {}", self.force_rms_n),
            ));
        }
        if !(1..=360).contains(&self.load_points) {
            return Err(Error::parameter(
                format!("{name}.load_points"),
                format!("must be 1 to 360, got {}", self.load_points),
            ));
        }
        Ok(())
    }

    /// Boom angle of load point `b`, degrees.
    pub fn load_point_deg(&self, b: usize) -> f64 {
        360.0 * b as f64 / self.load_points as f64
    }
}

/// The separate parts of a generated test, per sensor channel, m/s^2 (see the module docs).
#[derive(Debug, Clone, PartialEq)]
pub struct SignalComponents {
    /// Modal acceleration `q_k''(t)` of each mode (rows: modes).
    pub modal: Vec<Vec<f64>>,
    /// Structural response at each sensor, `sum_k phi_k q_k''`, before polarity.
    pub structural: Vec<Vec<f64>>,
    /// Gondola-swing leak at each sensor, before polarity.
    pub swing: Vec<Vec<f64>>,
    /// Offset plus drift of each sensor.
    pub bias: Vec<Vec<f64>>,
    /// Measurement noise of each sensor.
    pub noise: Vec<Vec<f64>>,
    /// Swing phase `psi_s` of each sensor, degrees.
    pub swing_phase_deg: Vec<f64>,
}

/// The mode shape an identification should find at one channel.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ExpectedShapeEntry {
    /// Channel name.
    pub channel: String,
    /// Shape component as recorded (polarity included).
    pub value: f64,
    /// |value| relative to the reference channel's.
    pub amplitude: f64,
    /// 0 (in phase with the reference channel) or 180 (anti-phase), degrees.
    pub phase_deg: f64,
}

/// What an identification of the generated record should find for one mode.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ExpectedMode {
    /// Undamped natural frequency, Hz.
    pub frequency_hz: f64,
    /// Damped natural frequency (what a free decay oscillates at), Hz.
    pub damped_frequency_hz: f64,
    /// Damping ratio.
    pub damping_ratio: f64,
    /// Out-of-plane or torsion.
    pub kind: super::mode::ModeKind,
    /// Number of nodal diameters.
    pub nodal_diameter: u32,
    /// Boom angle of the +1 antinode, degrees.
    pub orientation_deg: f64,
    /// The channel the amplitudes and phases are relative to: the first channel that sees
    /// the mode (`None` if no sensor does).
    pub reference_channel: Option<String>,
    /// The shape at each channel.
    pub shape: Vec<ExpectedShapeEntry>,
    /// The mode's shape at each jump's load point in the load's direction.
    pub jump_participation: Vec<f64>,
}

/// Parameters of a synthetic impulse test. [`ImpulseTest::enterprise`] is the Enterprise case;
/// `with_*` builders change one thing and validate it; [`ImpulseTest::generate`] checks the
/// whole (modes below Nyquist, jumps inside the record) and makes the data.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ImpulseTest {
    sample_rate_hz: f64,
    duration_s: f64,
    seed: u64,
    noise_rms_m_s2: f64,
    #[serde(rename = "sensor")]
    sensors: Vec<SynthSensor>,
    #[serde(rename = "mode")]
    modes: Vec<Mode>,
    #[serde(rename = "jump")]
    jumps: Vec<Jump>,
    gondola_swing: GondolaSwing,
    /// Random loading besides the jumps (absent: none; files written before it existed
    /// read and write unchanged).
    #[serde(skip_serializing_if = "Option::is_none")]
    ambient: Option<AmbientExcitation>,
}

impl Default for ImpulseTest {
    fn default() -> Self {
        Self::enterprise()
    }
}

impl ImpulseTest {
    /// The Enterprise test of the paper's appendix C, as far as it is published: four
    /// accelerometers on booms 0, 5, 10 and 15 of the 20 (0/90/180/270 deg, "evenly spaced")
    /// measuring normal to the wheel, 128 Hz for 60 s, a 75 kg person's countermovement jump
    /// on boom 16 (288 deg) at t = 5 s, the four measured modes 1.6 / 2.2 Hz (n = 1) and
    /// 4.0 / 4.35 Hz (n = 2) with 2.0 / 1.5 / 1.0 / 1.2 % damping and 4000 kg modal mass each,
    /// MEMS-class noise of 0.02 m/s^2 RMS and the 0.5 Hz gondola swing (0.03 m/s^2).
    ///
    /// Mode orientations (antinode boom angles; the wheel stops anywhere relative to the main
    /// beam, so they are free): the n = 1 pair at 45 and 135 deg (rocking about the two
    /// diagonals between the sensors), the n = 2 pair at 30 and 75 deg. Why: at sensors
    /// 90 deg apart an n = 2 shape reads `cos 2 alpha` times (+1, -1, +1, -1), so a saddle mode
    /// oriented at 45 deg (or 0 deg for its partner) would have a node at every sensor. At
    /// 30 / 75 deg every sensor sees every mode with |shape| >= 0.5, the jump boom excites
    /// each with |shape| >= 0.4, and the saddle pair's contributions have the same sign at
    /// every sensor, so the spectrum dips between 4.0 and 4.35 Hz (an anti-resonance) instead
    /// of filling in. Both saddle modes still have the same (+, -, +, -) pattern: four evenly
    /// spaced sensors tell n = 2 but not its orientation.
    pub fn enterprise() -> Self {
        let n = |f, z, nd, o| Mode {
            frequency_hz: f,
            damping_ratio: z,
            kind: super::mode::ModeKind::OutOfPlane,
            nodal_diameter: nd,
            orientation_deg: o,
            modal_mass_kg: super::mode::DEFAULT_MODAL_MASS_KG,
        };
        Self {
            sample_rate_hz: 128.0,
            duration_s: 60.0,
            seed: 1,
            noise_rms_m_s2: 0.02,
            sensors: (0..4)
                .map(|i| {
                    SynthSensor::new(
                        format!("s{}", i + 1),
                        90.0 * f64::from(i),
                        SensorDirection::Normal,
                    )
                })
                .collect(),
            modes: vec![
                n(1.6, 0.020, 1, 45.0),
                n(2.2, 0.015, 1, 135.0),
                n(4.0, 0.010, 2, 30.0),
                n(4.35, 0.012, 2, 75.0),
            ],
            jumps: vec![Jump {
                boom_angle_deg: 288.0,
                time_s: 5.0,
                direction: ForceDirection::Down,
                force: ForceShape::default(),
            }],
            gondola_swing: GondolaSwing::default(),
            ambient: None,
        }
    }

    /// Sample rate, Hz.
    pub fn sample_rate_hz(&self) -> f64 {
        self.sample_rate_hz
    }
    /// Record length, s.
    pub fn duration_s(&self) -> f64 {
        self.duration_s
    }
    /// Seed of the noise and swing phases.
    pub fn seed(&self) -> u64 {
        self.seed
    }
    /// RMS of the white measurement noise, m/s^2.
    pub fn noise_rms_m_s2(&self) -> f64 {
        self.noise_rms_m_s2
    }
    /// The sensors.
    pub fn sensors(&self) -> &[SynthSensor] {
        &self.sensors
    }
    /// The modes.
    pub fn modes(&self) -> &[Mode] {
        &self.modes
    }
    /// The jumps.
    pub fn jumps(&self) -> &[Jump] {
        &self.jumps
    }
    /// The gondola swing.
    pub fn gondola_swing(&self) -> &GondolaSwing {
        &self.gondola_swing
    }
    /// The ambient (random) loading, if any.
    pub fn ambient(&self) -> Option<&AmbientExcitation> {
        self.ambient.as_ref()
    }

    /// Samples per channel: `round(duration_s * sample_rate_hz)`.
    pub fn samples_per_channel(&self) -> usize {
        (self.duration_s * self.sample_rate_hz).round() as usize
    }

    /// The sensor layout as a test report would declare it (the sensor layout file that
    /// `identify` reads).
    pub fn sensor_layout(&self) -> SensorLayout {
        SensorLayout {
            sensors: self.sensors.iter().map(SynthSensor::to_sensor).collect(),
        }
    }

    /// Sets the sample rate in Hz, in (0, 1e6].
    pub fn with_sample_rate_hz(mut self, sample_rate_hz: f64) -> Result<Self> {
        check_sample_rate_hz(sample_rate_hz)?;
        self.sample_rate_hz = sample_rate_hz;
        Ok(self)
    }

    /// Sets the record length in s (> 0).
    pub fn with_duration_s(mut self, duration_s: f64) -> Result<Self> {
        check_duration_s(duration_s)?;
        self.duration_s = duration_s;
        Ok(self)
    }

    /// Sets the seed (at most 2^63 - 1, so that it fits a TOML integer).
    pub fn with_seed(mut self, seed: u64) -> Result<Self> {
        check_seed(seed)?;
        self.seed = seed;
        Ok(self)
    }

    /// Sets the RMS of the white measurement noise in m/s^2 (>= 0).
    pub fn with_noise_rms_m_s2(mut self, noise_rms_m_s2: f64) -> Result<Self> {
        check_noise_rms_m_s2(noise_rms_m_s2)?;
        self.noise_rms_m_s2 = noise_rms_m_s2;
        Ok(self)
    }

    /// Replaces the sensors (at least one; channel names unique).
    pub fn with_sensors(mut self, sensors: Vec<SynthSensor>) -> Result<Self> {
        validate_sensors(&sensors)?;
        self.sensors = sensors;
        Ok(self)
    }

    /// Replaces the sensors by those of a layout file, without offsets or drift.
    pub fn with_sensor_layout(self, layout: &SensorLayout) -> Result<Self> {
        self.with_sensors(
            layout
                .sensors
                .iter()
                .map(SynthSensor::from_sensor)
                .collect(),
        )
    }

    /// Replaces the modes.
    pub fn with_modes(mut self, modes: Vec<Mode>) -> Result<Self> {
        for (i, m) in modes.iter().enumerate() {
            m.validate(&format!("mode[{i}]"))?;
        }
        self.modes = modes;
        Ok(self)
    }

    /// Replaces the jumps (none is allowed: a record of noise and swing only).
    pub fn with_jumps(mut self, jumps: Vec<Jump>) -> Result<Self> {
        for (i, j) in jumps.iter().enumerate() {
            j.validate(&format!("jump[{i}]"), f64::INFINITY)?;
        }
        self.jumps = jumps;
        Ok(self)
    }

    /// Sets (or, with `None`, removes) the ambient random loading.
    pub fn with_ambient(mut self, ambient: Option<AmbientExcitation>) -> Result<Self> {
        if let Some(a) = &ambient {
            a.validate("ambient")?;
        }
        self.ambient = ambient;
        Ok(self)
    }

    /// Replaces the gondola swing.
    pub fn with_gondola_swing(mut self, swing: GondolaSwing) -> Result<Self> {
        swing.validate("gondola_swing")?;
        self.gondola_swing = swing;
        Ok(self)
    }

    /// Checks every parameter and their combinations (modes below the Nyquist frequency, jumps
    /// inside the record, a sane number of samples).
    pub fn validate(&self) -> Result<()> {
        // Re-run the single-parameter checks: the struct may come from a file.
        check_sample_rate_hz(self.sample_rate_hz)?;
        check_duration_s(self.duration_s)?;
        check_seed(self.seed)?;
        check_noise_rms_m_s2(self.noise_rms_m_s2)?;
        validate_sensors(&self.sensors)?;
        self.gondola_swing.validate("gondola_swing")?;
        if let Some(a) = &self.ambient {
            a.validate("ambient")?;
        }
        let nyquist = self.sample_rate_hz / 2.0;
        for (i, m) in self.modes.iter().enumerate() {
            m.validate(&format!("mode[{i}]"))?;
            if m.frequency_hz >= nyquist {
                return Err(Error::parameter(
                    "sample_rate_hz",
                    format!(
                        "{} Hz puts the Nyquist frequency ({nyquist} Hz) at or below \
                         mode[{i}].frequency_hz = {} Hz; every mode must lie below \
                         sample_rate_hz / 2",
                        self.sample_rate_hz, m.frequency_hz
                    ),
                ));
            }
        }
        if self.gondola_swing.amplitude_m_s2 > 0.0 && self.gondola_swing.frequency_hz() >= nyquist {
            return Err(Error::parameter(
                "sample_rate_hz",
                format!(
                    "{} Hz puts the Nyquist frequency at or below the gondola swing's {} Hz",
                    self.sample_rate_hz,
                    self.gondola_swing.frequency_hz()
                ),
            ));
        }
        for (i, j) in self.jumps.iter().enumerate() {
            j.validate(&format!("jump[{i}]"), self.duration_s)?;
        }
        let n = self.samples_per_channel();
        if n < MIN_SAMPLES {
            return Err(Error::parameter(
                "duration_s",
                format!(
                    "{} s at {} Hz gives {n} samples; at least {MIN_SAMPLES} are needed",
                    self.duration_s, self.sample_rate_hz
                ),
            ));
        }
        if n.saturating_mul(self.sensors.len()) > MAX_TOTAL_SAMPLES {
            return Err(Error::parameter(
                "duration_s",
                format!(
                    "{} s at {} Hz on {} channels is {} values; at most {MAX_TOTAL_SAMPLES} \
                     are generated in memory",
                    self.duration_s,
                    self.sample_rate_hz,
                    self.sensors.len(),
                    n.saturating_mul(self.sensors.len())
                ),
            ));
        }
        Ok(())
    }

    /// Shape component of every mode at every sensor in its measuring direction, before
    /// polarity: `[sensor][mode]`.
    pub fn sensor_shapes(&self) -> Vec<Vec<f64>> {
        self.sensors
            .iter()
            .map(|s| {
                self.modes
                    .iter()
                    .map(|m| m.shape(s.boom_angle_deg, s.direction))
                    .collect()
            })
            .collect()
    }

    /// The phase `psi_s` of the gondola swing at each sensor, degrees in [0, 360): uniform
    /// draws from the seed's swing stream, in sensor order.
    pub fn swing_phases_deg(&self) -> Vec<f64> {
        let mut rng = Xoshiro256PlusPlus::stream(self.seed, SWING_STREAM);
        self.sensors.iter().map(|_| 360.0 * rng.uniform()).collect()
    }

    /// The random forces of the ambient loading at each load point, N (`None` without one).
    pub fn ambient_forces(&self) -> Option<Vec<Vec<f64>>> {
        let a = self.ambient.as_ref().filter(|a| a.force_rms_n > 0.0)?;
        let n = self.samples_per_channel();
        Some(
            (0..a.load_points)
                .map(|b| {
                    let mut rng =
                        Xoshiro256PlusPlus::stream(self.seed, AMBIENT_STREAM_BASE + b as u64);
                    (0..n)
                        .map(|_| a.force_rms_n * rng.standard_normal())
                        .collect()
                })
                .collect(),
        )
    }

    /// The signal components separately (see [`SignalComponents`]).
    pub fn components(&self) -> Result<SignalComponents> {
        self.validate()?;
        let n = self.samples_per_channel();
        let fs = self.sample_rate_hz;

        let ambient_forces = self.ambient_forces();
        let mut modal = Vec::with_capacity(self.modes.len());
        for (k, mode) in self.modes.iter().enumerate() {
            let osc = ModalOscillator::new(mode.frequency_hz, mode.damping_ratio)
                .map_err(|e| Error::parameter(format!("mode[{k}]"), e.to_string()))?;
            let mut acc = vec![0.0; n];
            for jump in &self.jumps {
                let scale = jump.participation(mode) / mode.modal_mass_kg;
                let pieces = jump.force.pieces(jump.time_s)?;
                osc.add_acceleration(&pieces, scale, 0.0, fs, &mut acc);
            }
            if let Some(forces) = &ambient_forces {
                let recurrence = LinearLoadRecurrence::new(osc, fs)?;
                let mut modal_force = vec![0.0; n];
                for (b, f) in forces.iter().enumerate() {
                    let angle = self.ambient.as_ref().map_or(0.0, |a| a.load_point_deg(b));
                    let weight = -mode.shape(angle, SensorDirection::Normal);
                    if weight != 0.0 {
                        for (m, fi) in modal_force.iter_mut().zip(f) {
                            *m += weight * fi;
                        }
                    }
                }
                recurrence.add_acceleration(&modal_force, 1.0 / mode.modal_mass_kg, &mut acc);
            }
            modal.push(acc);
        }

        let shapes = self.sensor_shapes();
        let structural: Vec<Vec<f64>> = shapes
            .iter()
            .map(|row| {
                let mut y = vec![0.0; n];
                for (gain, q) in row.iter().zip(&modal) {
                    if *gain != 0.0 {
                        for (yi, qi) in y.iter_mut().zip(q) {
                            *yi += gain * qi;
                        }
                    }
                }
                y
            })
            .collect();

        let sw = &self.gondola_swing;
        let swing_phase_deg = self.swing_phases_deg();
        let omega_p = std::f64::consts::TAU * sw.frequency_hz();
        let sigma_p = sw.damping_ratio * omega_p;
        let omega_pd = omega_p * (1.0 - sw.damping_ratio * sw.damping_ratio).sqrt();
        let swing: Vec<Vec<f64>> = swing_phase_deg
            .iter()
            .map(|phase| {
                if sw.amplitude_m_s2 == 0.0 {
                    return vec![0.0; n];
                }
                let psi = phase.to_radians();
                (0..n)
                    .map(|i| {
                        let t = i as f64 / fs;
                        sw.amplitude_m_s2 * (-sigma_p * t).exp() * (omega_pd * t + psi).sin()
                    })
                    .collect()
            })
            .collect();

        let bias: Vec<Vec<f64>> = self
            .sensors
            .iter()
            .map(|s| {
                (0..n)
                    .map(|i| s.offset_m_s2 + s.drift_m_s2_per_s * (i as f64 / fs))
                    .collect()
            })
            .collect();

        let noise: Vec<Vec<f64>> = (0..self.sensors.len())
            .map(|c| {
                if self.noise_rms_m_s2 == 0.0 {
                    return vec![0.0; n];
                }
                let mut rng = Xoshiro256PlusPlus::stream(self.seed, NOISE_STREAM_BASE + c as u64);
                (0..n)
                    .map(|_| self.noise_rms_m_s2 * rng.standard_normal())
                    .collect()
            })
            .collect();

        Ok(SignalComponents {
            modal,
            structural,
            swing,
            bias,
            noise,
            swing_phase_deg,
        })
    }

    /// Generates the test: one channel per sensor in m/s^2, as recorded (polarity, offset,
    /// drift and noise included).
    pub fn generate(&self) -> Result<Recording> {
        let c = self.components()?;
        let channels = self
            .sensors
            .iter()
            .enumerate()
            .map(|(s, sensor)| {
                let p = f64::from(sensor.polarity);
                let samples = (0..self.samples_per_channel())
                    .map(|i| {
                        p * (c.structural[s][i] + c.swing[s][i]) + c.bias[s][i] + c.noise[s][i]
                    })
                    .collect();
                Channel {
                    name: sensor.channel.clone(),
                    unit: Unit::MetersPerSecond2,
                    samples,
                }
            })
            .collect();
        Ok(Recording {
            source: PathBuf::from(format!(
                "synthetic (enterprise-modal synth, seed {})",
                self.seed
            )),
            sample_rate_hz: self.sample_rate_hz,
            start_time_s: 0.0,
            channels,
            // Generated on an exact uniform grid (the CSV writes it as a time column).
            timing: TimingReport {
                from_time_column: true,
                ..TimingReport::uniform(self.sample_rate_hz)
            },
            warnings: Vec::new(),
        })
    }

    /// What an identification should find: each mode's frequencies, damping, nodal diameter
    /// and its shape at the channels as recorded (polarity included), relative to the first
    /// channel that sees it.
    pub fn expected_modes(&self) -> Vec<ExpectedMode> {
        let shapes = self.sensor_shapes();
        self.modes
            .iter()
            .enumerate()
            .map(|(k, mode)| {
                let values: Vec<f64> = self
                    .sensors
                    .iter()
                    .zip(&shapes)
                    .map(|(s, row)| f64::from(s.polarity) * row[k])
                    .collect();
                let largest = values.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
                let reference = values
                    .iter()
                    .position(|v| largest > 0.0 && v.abs() >= 1e-6 * largest);
                let ref_value = reference.map(|r| values[r]);
                let shape = self
                    .sensors
                    .iter()
                    .zip(&values)
                    .map(|(s, &v)| {
                        let (amplitude, phase_deg) = match ref_value {
                            Some(r) if v.abs() >= 1e-6 * largest => {
                                ((v / r).abs(), if v / r > 0.0 { 0.0 } else { 180.0 })
                            }
                            _ => (0.0, 0.0),
                        };
                        ExpectedShapeEntry {
                            channel: s.channel.clone(),
                            value: clean_zero(v),
                            amplitude,
                            phase_deg,
                        }
                    })
                    .collect();
                ExpectedMode {
                    frequency_hz: mode.frequency_hz,
                    damped_frequency_hz: mode.damped_frequency_hz(),
                    damping_ratio: mode.damping_ratio,
                    kind: mode.kind,
                    nodal_diameter: mode.nodal_diameter,
                    orientation_deg: mode.orientation_deg,
                    reference_channel: reference.map(|r| self.sensors[r].channel.clone()),
                    shape,
                    jump_participation: self
                        .jumps
                        .iter()
                        .map(|j| clean_zero(j.participation(mode)))
                        .collect(),
                }
            })
            .collect()
    }
}

/// Rounds shape values that are zero up to rounding (cos of 90 deg) to exactly 0.
fn clean_zero(v: f64) -> f64 {
    if v.abs() < 1e-12 { 0.0 } else { v }
}

fn check_sample_rate_hz(sample_rate_hz: f64) -> Result<()> {
    if sample_rate_hz.is_finite() && sample_rate_hz > 0.0 && sample_rate_hz <= 1.0e6 {
        Ok(())
    } else {
        Err(Error::parameter(
            "sample_rate_hz",
            format!("must be in (0, 1e6] Hz, got {sample_rate_hz}"),
        ))
    }
}

fn check_duration_s(duration_s: f64) -> Result<()> {
    if duration_s.is_finite() && duration_s > 0.0 {
        Ok(())
    } else {
        Err(Error::parameter(
            "duration_s",
            format!("must be a positive number of seconds, got {duration_s}"),
        ))
    }
}

fn check_seed(seed: u64) -> Result<()> {
    if seed <= i64::MAX as u64 {
        Ok(())
    } else {
        Err(Error::parameter(
            "seed",
            format!("must be at most {} (a TOML integer), got {seed}", i64::MAX),
        ))
    }
}

fn check_noise_rms_m_s2(noise_rms_m_s2: f64) -> Result<()> {
    if noise_rms_m_s2.is_finite() && noise_rms_m_s2 >= 0.0 {
        Ok(())
    } else {
        Err(Error::parameter(
            "noise_rms_m_s2",
            format!("must be >= 0 m/s^2, got {noise_rms_m_s2}"),
        ))
    }
}

fn validate_sensors(sensors: &[SynthSensor]) -> Result<()> {
    if sensors.is_empty() {
        return Err(Error::parameter("sensor", "at least one sensor is needed"));
    }
    for (i, s) in sensors.iter().enumerate() {
        s.validate(&format!("sensor[{i}]"))?;
        if sensors[..i].iter().any(|o| o.channel == s.channel) {
            return Err(Error::parameter(
                format!("sensor[{i}].channel"),
                format!(
                    "`{}` is used by an earlier sensor; channel names must be unique",
                    s.channel
                ),
            ));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::synth::sdof::tests::prony_frequency_and_damping;

    fn quiet(test: ImpulseTest) -> ImpulseTest {
        test.with_noise_rms_m_s2(0.0)
            .unwrap()
            .with_gondola_swing(GondolaSwing::none())
            .unwrap()
    }

    #[test]
    fn every_enterprise_mode_is_seen_by_every_sensor_and_excited_by_the_jump() {
        let t = ImpulseTest::enterprise();
        t.validate().unwrap();
        for row in t.sensor_shapes() {
            for v in row {
                assert!(v.abs() >= 0.5 - 1e-12, "a sensor is near a node: {v}");
            }
        }
        let expected = t.expected_modes();
        for e in &expected {
            assert!(e.jump_participation[0].abs() >= 0.4, "{e:?}");
            assert_eq!(e.reference_channel.as_deref(), Some("s1"));
        }
        // The saddle pair (modes 3 and 4) contributes with the same sign at every sensor.
        for s in 0..4 {
            let c3 = expected[2].shape[s].value * expected[2].jump_participation[0];
            let c4 = expected[3].shape[s].value * expected[3].jump_participation[0];
            assert!(c3 * c4 > 0.0, "sensor {s}: {c3} vs {c4}");
        }
        let rec = t.generate().unwrap();
        assert_eq!(rec.channels.len(), 4);
        assert_eq!(rec.len(), 7680);
        assert_eq!(rec.channel_names(), ["s1", "s2", "s3", "s4"]);
        assert!(
            rec.channels
                .iter()
                .all(|c| c.unit == Unit::MetersPerSecond2)
        );
    }

    #[test]
    fn single_mode_response_has_the_phase_pattern_cos_n_theta() {
        for mode in [
            Mode::out_of_plane(1.6, 0.02, 1, 30.0).unwrap(),
            Mode::out_of_plane(4.35, 0.012, 2, 75.0).unwrap(),
            Mode::out_of_plane(6.0, 0.01, 0, 0.0).unwrap(),
        ] {
            let sensors: Vec<SynthSensor> = [0.0, 72.0, 180.0, 234.0, 300.0]
                .iter()
                .enumerate()
                .map(|(i, &a)| SynthSensor::new(format!("a{i}"), a, SensorDirection::Normal))
                .collect();
            let t = quiet(ImpulseTest::enterprise())
                .with_sensors(sensors)
                .unwrap()
                .with_modes(vec![mode.clone()])
                .unwrap();
            let c = t.components().unwrap();
            let q = &c.modal[0];
            let peak = q.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
            assert!(peak > 0.01, "mode not excited: {peak}");
            for (s, sensor) in t.sensors().iter().enumerate() {
                let expected = (f64::from(mode.nodal_diameter)
                    * (sensor.boom_angle_deg - mode.orientation_deg).to_radians())
                .cos();
                for (i, (&y, &qi)) in c.structural[s].iter().zip(q).enumerate() {
                    assert!(
                        (y - expected * qi).abs() <= 1e-12 * peak,
                        "{} sensor {s} sample {i}",
                        mode.describe()
                    );
                }
            }
        }
    }

    #[test]
    fn jump_sign_and_reversed_polarity() {
        // A downward push at a mode's antinode accelerates the tip downwards (a half-sine push
        // shows the sign directly; the countermovement jump starts with an unweighting dip).
        let mode = Mode::out_of_plane(1.6, 0.02, 1, 0.0).unwrap();
        let push = ForceShape::HalfSine {
            peak_force_n: 1000.0,
            duration_s: 0.05,
        };
        let mut sensors = vec![
            SynthSensor::new("up", 0.0, SensorDirection::Normal),
            SynthSensor::new("flipped", 0.0, SensorDirection::Normal),
        ];
        sensors[1].polarity = -1;
        let t = quiet(ImpulseTest::enterprise())
            .with_sensors(sensors)
            .unwrap()
            .with_modes(vec![mode])
            .unwrap()
            .with_jumps(vec![Jump::new(0.0, 1.0, push).unwrap()])
            .unwrap();
        let rec = t.generate().unwrap();
        // During the push the boom tip accelerates downwards (negative normal acceleration).
        let i = (1.025 * 128.0) as usize;
        assert!(rec.channels[0].samples[i] < 0.0);
        for (a, b) in rec.channels[0].samples.iter().zip(&rec.channels[1].samples) {
            assert_eq!(*a, -*b);
        }
        let e = t.expected_modes();
        assert_eq!(e[0].shape[1].phase_deg, 180.0);
        assert_eq!(e[0].shape[1].amplitude, 1.0);
    }

    #[test]
    fn generated_free_decay_has_the_modal_frequency_and_damping() {
        let t = quiet(ImpulseTest::enterprise());
        let c = t.components().unwrap();
        let fs = t.sample_rate_hz();
        // Free decay from 1 s after the end of the 1.2 s jump (t = 7.2 s) for 20 s.
        let (i0, i1) = ((7.2 * fs) as usize, (27.2 * fs) as usize);
        for (mode, q) in t.modes().iter().zip(&c.modal) {
            let (fd, zeta) = prony_frequency_and_damping(&q[i0..i1], 1.0 / fs);
            assert!(
                (fd - mode.damped_frequency_hz()).abs() < 1e-9 * mode.frequency_hz,
                "{}: {fd}",
                mode.describe()
            );
            assert!(
                (zeta - mode.damping_ratio).abs() < 1e-8,
                "{}: {zeta}",
                mode.describe()
            );
        }
    }

    #[test]
    fn noise_has_the_requested_rms_and_follows_the_seed() {
        let t = quiet(ImpulseTest::enterprise())
            .with_noise_rms_m_s2(0.05)
            .unwrap()
            .with_duration_s(240.0)
            .unwrap();
        let c = t.components().unwrap();
        let n = c.noise[0].len() as f64;
        for noise in &c.noise {
            let mean = noise.iter().sum::<f64>() / n;
            let rms = (noise.iter().map(|v| v * v).sum::<f64>() / n).sqrt();
            // Sample RMS of N Gaussian values: relative standard error 1 / sqrt(2 N) = 2.3e-3.
            assert!(
                (rms / 0.05 - 1.0).abs() < 4.0 / (2.0 * n).sqrt(),
                "rms {rms}"
            );
            assert!(mean.abs() < 4.0 * 0.05 / n.sqrt(), "mean {mean}");
        }
        // Channels are independent streams (correlation ~ 1/sqrt(N)).
        let corr: f64 = c.noise[0]
            .iter()
            .zip(&c.noise[1])
            .map(|(a, b)| a * b)
            .sum::<f64>()
            / (n * 0.05 * 0.05);
        assert!(corr.abs() < 4.0 / n.sqrt(), "correlation {corr}");

        let again = t.clone().components().unwrap();
        assert_eq!(c.noise, again.noise);
        let other = t.clone().with_seed(2).unwrap().components().unwrap();
        assert_ne!(c.noise[0], other.noise[0]);
        // The seed changes only the noise and swing phases, not the structural response.
        assert_eq!(c.structural, other.structural);
    }

    #[test]
    fn same_seed_same_recording_different_seed_different_noise() {
        let a = ImpulseTest::enterprise().generate().unwrap();
        let b = ImpulseTest::enterprise().generate().unwrap();
        assert_eq!(a, b);
        let c = ImpulseTest::enterprise()
            .with_seed(99)
            .unwrap()
            .generate()
            .unwrap();
        for (x, y) in a.channels.iter().zip(&c.channels) {
            let differing = x
                .samples
                .iter()
                .zip(&y.samples)
                .filter(|(p, q)| p != q)
                .count();
            assert!(differing > x.samples.len() * 9 / 10);
        }
    }

    #[test]
    fn gondola_swing_is_half_a_hertz_with_the_given_amplitude() {
        let sw = GondolaSwing::default();
        assert!(
            (sw.frequency_hz() - 0.5).abs() < 1e-4,
            "{}",
            sw.frequency_hz()
        );
        let t = ImpulseTest::enterprise();
        let c = t.components().unwrap();
        let fs = t.sample_rate_hz();
        for (s, g) in c.swing.iter().enumerate() {
            let (fd, zeta) = prony_frequency_and_damping(g, 1.0 / fs);
            assert!((fd - sw.frequency_hz() * (1.0 - 1e-4_f64).sqrt()).abs() < 1e-9);
            assert!((zeta - 0.01).abs() < 1e-9);
            let psi = c.swing_phase_deg[s].to_radians();
            assert!((g[0] - 0.03 * psi.sin()).abs() < 1e-15);
        }
    }

    #[test]
    fn offsets_and_drift_are_added_as_recorded() {
        let mut sensors = ImpulseTest::enterprise().sensors().to_vec();
        sensors[2].offset_m_s2 = 0.25;
        sensors[2].drift_m_s2_per_s = -0.002;
        let base = quiet(ImpulseTest::enterprise());
        let with_bias = base.clone().with_sensors(sensors).unwrap();
        let (a, b) = (base.generate().unwrap(), with_bias.generate().unwrap());
        for (i, (x, y)) in a.channels[2]
            .samples
            .iter()
            .zip(&b.channels[2].samples)
            .enumerate()
        {
            let t = i as f64 / 128.0;
            assert!((y - x - (0.25 - 0.002 * t)).abs() < 1e-12);
        }
        assert_eq!(a.channels[0], b.channels[0]);
    }

    #[test]
    fn torsion_mode_is_seen_only_tangentially_and_excited_only_by_a_tangential_push() {
        let sensors = vec![
            SynthSensor::new("n", 0.0, SensorDirection::Normal),
            SynthSensor::new("tan", 90.0, SensorDirection::Tangential),
        ];
        let t = quiet(ImpulseTest::enterprise())
            .with_sensors(sensors)
            .unwrap()
            .with_modes(vec![Mode::torsion(3.0, 0.01).unwrap()])
            .unwrap();
        let down = t.generate().unwrap();
        assert!(
            down.channels
                .iter()
                .all(|c| c.samples.iter().all(|&v| v == 0.0))
        );
        let push = Jump::new(18.0, 2.0, ForceShape::default())
            .unwrap()
            .with_direction(ForceDirection::Tangential);
        let twisted = t.with_jumps(vec![push]).unwrap().generate().unwrap();
        assert!(twisted.channels[0].samples.iter().all(|&v| v == 0.0));
        assert!(twisted.channels[1].samples.iter().any(|&v| v.abs() > 1e-3));
    }

    #[test]
    fn invalid_parameters_name_the_parameter() {
        let t = ImpulseTest::enterprise();
        let name = |r: Result<ImpulseTest>| r.unwrap_err().to_string();
        assert!(name(t.clone().with_sample_rate_hz(0.0)).contains("`sample_rate_hz`"));
        assert!(name(t.clone().with_duration_s(f64::NAN)).contains("`duration_s`"));
        assert!(name(t.clone().with_noise_rms_m_s2(-1.0)).contains("`noise_rms_m_s2`"));
        assert!(name(t.clone().with_seed(u64::MAX)).contains("`seed`"));
        assert!(name(t.clone().with_sensors(vec![])).contains("`sensor`"));
        let dup = vec![
            SynthSensor::new("a", 0.0, SensorDirection::Normal),
            SynthSensor::new("a", 90.0, SensorDirection::Normal),
        ];
        assert!(name(t.clone().with_sensors(dup)).contains("`sensor[1].channel`"));
        let bad_name = vec![SynthSensor::new("a,b", 0.0, SensorDirection::Normal)];
        assert!(name(t.clone().with_sensors(bad_name)).contains("`sensor[0].channel`"));
        let time_name = vec![SynthSensor::new("Time", 0.0, SensorDirection::Normal)];
        assert!(name(t.clone().with_sensors(time_name)).contains("`sensor[0].channel`"));
        let mut bad_mode = Mode::out_of_plane(1.6, 0.02, 1, 0.0).unwrap();
        bad_mode.damping_ratio = 2.0;
        let ok = Mode::out_of_plane(1.6, 0.02, 1, 0.0).unwrap();
        assert!(name(t.clone().with_modes(vec![ok, bad_mode])).contains("`mode[1].damping_ratio`"));
        let swing = GondolaSwing {
            pendulum_length_m: 0.0,
            ..GondolaSwing::default()
        };
        assert!(
            name(t.clone().with_gondola_swing(swing)).contains("`gondola_swing.pendulum_length_m`")
        );

        // Cross-checks happen in generate(): Nyquist, jump inside the record, sample count.
        let e = t
            .clone()
            .with_sample_rate_hz(8.0)
            .unwrap()
            .generate()
            .unwrap_err();
        assert!(
            e.to_string().contains("`sample_rate_hz`") && e.to_string().contains("mode[2]"),
            "{e}"
        );
        assert_eq!(e.exit_code(), 2);
        let e = t
            .clone()
            .with_duration_s(4.0)
            .unwrap()
            .generate()
            .unwrap_err();
        assert!(e.to_string().contains("`jump[0].time_s`"), "{e}");
        let e = t
            .clone()
            .with_jumps(vec![])
            .unwrap()
            .with_duration_s(0.05)
            .unwrap()
            .generate();
        assert!(e.unwrap_err().to_string().contains("`duration_s`"));
        let e = t
            .clone()
            .with_duration_s(1.0e6)
            .unwrap()
            .generate()
            .unwrap_err();
        assert!(e.to_string().contains("`duration_s`"), "{e}");
    }
}
