//! Natural modes of the synthetic wheel: frequency, damping, modal mass and a shape on the
//! circle of boom tips.
//!
//! A wheel of identical booms is a cyclically symmetric structure; its modes have shapes that
//! vary around the wheel like `cos(n (theta - theta_0))` with an integer number `n` of nodal
//! diameters (e.g. Thomas, "Dynamics of rotationally periodic structures", Int. J. Num. Meth.
//! Eng. 14, 1979). For the out-of-plane (normal) motion of the boom tips:
//!
//! - `n = 0`: umbrella mode, all tips move together;
//! - `n = 1`: "half up, half down", the wheel rocks about the nodal diameter at
//!   `orientation_deg + 90`; on the Enterprise the main beam's flexibility makes this pair
//!   1.6 / 2.2 Hz (rocking about two perpendicular axes of different stiffness);
//! - `n = 2`: saddle, nodal diameters at `orientation_deg +- 45`; 4.0 / 4.35 Hz measured.
//!
//! A perfectly symmetric wheel has each `n >= 1` mode as a degenerate pair (`cos` and `sin`);
//! the main beam breaks the symmetry, splits the pairs in frequency and fixes their
//! orientations: `orientation_deg` is the boom angle of the antinode where the shape is +1.
//! A torsion mode (the frame twisting about the wheel axis, only possible with the hub held)
//! moves every tip tangentially by the same amount and nothing normally.
//!
//! Shapes are normalised to a maximum of 1 at the boom tips, where the sensors and the jumps
//! are assumed to be; the modal mass belongs to that normalisation.

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::ingest::sensors::SensorDirection;

/// Highest nodal diameter a 20-boom wheel can show (`N / 2` for `N` booms); higher ones alias.
pub const MAX_NODAL_DIAMETER: u32 = 10;

/// Highest damping ratio accepted: far above structural damping, and keeps the closed-form
/// underdamped solution well conditioned.
pub const MAX_DAMPING_RATIO: f64 = 0.5;

/// Default modal mass, kg: an estimate for the Enterprise wheel (about 6 t of gondolas at the
/// tips plus the frame's tip-equivalent mass, times 1/2 for a `cos(n theta)` shape).
pub const DEFAULT_MODAL_MASS_KG: f64 = 4000.0;

/// What the boom tips do in the mode.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum ModeKind {
    /// Normal (out of the wheel plane) motion `cos(n (theta - orientation))`.
    #[default]
    OutOfPlane,
    /// Uniform tangential motion (twist about the wheel axis).
    Torsion,
}

/// One natural mode.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Mode {
    /// Undamped natural frequency, Hz.
    pub frequency_hz: f64,
    /// Viscous damping ratio (fraction of critical), in (0, 0.5].
    pub damping_ratio: f64,
    /// Out-of-plane (default) or torsion.
    #[serde(default)]
    pub kind: ModeKind,
    /// Number of nodal diameters n (0 for torsion).
    #[serde(default)]
    pub nodal_diameter: u32,
    /// Boom angle of the antinode where the shape is +1, degrees (irrelevant for n = 0).
    #[serde(default)]
    pub orientation_deg: f64,
    /// Modal (generalised) mass for the shape normalised to 1 at its antinode, kg.
    #[serde(default = "default_modal_mass_kg")]
    pub modal_mass_kg: f64,
}

fn default_modal_mass_kg() -> f64 {
    DEFAULT_MODAL_MASS_KG
}

impl Mode {
    /// An out-of-plane mode with `nodal_diameter` nodal diameters and its antinode at
    /// `orientation_deg`, with the default modal mass.
    pub fn out_of_plane(
        frequency_hz: f64,
        damping_ratio: f64,
        nodal_diameter: u32,
        orientation_deg: f64,
    ) -> Result<Self> {
        let m = Self {
            frequency_hz,
            damping_ratio,
            kind: ModeKind::OutOfPlane,
            nodal_diameter,
            orientation_deg,
            modal_mass_kg: DEFAULT_MODAL_MASS_KG,
        };
        m.validate("mode")?;
        Ok(m)
    }

    /// A torsion mode about the wheel axis, with the default modal mass.
    pub fn torsion(frequency_hz: f64, damping_ratio: f64) -> Result<Self> {
        let m = Self {
            frequency_hz,
            damping_ratio,
            kind: ModeKind::Torsion,
            nodal_diameter: 0,
            orientation_deg: 0.0,
            modal_mass_kg: DEFAULT_MODAL_MASS_KG,
        };
        m.validate("mode")?;
        Ok(m)
    }

    /// Sets the modal mass in kg (> 0): the larger it is, the weaker the mode responds.
    pub fn with_modal_mass_kg(mut self, modal_mass_kg: f64) -> Result<Self> {
        self.modal_mass_kg = modal_mass_kg;
        self.validate("mode")?;
        Ok(self)
    }

    /// Checks every field; `name` prefixes the parameter names in errors (e.g. `mode[2]`).
    pub fn validate(&self, name: &str) -> Result<()> {
        if !(self.frequency_hz.is_finite() && self.frequency_hz > 0.0) {
            return Err(Error::parameter(
                format!("{name}.frequency_hz"),
                format!(
                    "must be a positive frequency in Hz, got {}",
                    self.frequency_hz
                ),
            ));
        }
        if !(self.damping_ratio > 0.0 && self.damping_ratio <= MAX_DAMPING_RATIO) {
            return Err(Error::parameter(
                format!("{name}.damping_ratio"),
                format!(
                    "must be in (0, {MAX_DAMPING_RATIO}] (fraction of critical; 0.02 is 2 %), \
                     got {}",
                    self.damping_ratio
                ),
            ));
        }
        match self.kind {
            ModeKind::OutOfPlane if self.nodal_diameter > MAX_NODAL_DIAMETER => {
                return Err(Error::parameter(
                    format!("{name}.nodal_diameter"),
                    format!(
                        "must be 0..={MAX_NODAL_DIAMETER} (a 20-boom wheel shows at most 10 \
                         nodal diameters), got {}",
                        self.nodal_diameter
                    ),
                ));
            }
            ModeKind::Torsion if self.nodal_diameter != 0 => {
                return Err(Error::parameter(
                    format!("{name}.nodal_diameter"),
                    format!(
                        "a torsion mode moves every boom alike and has no nodal diameter; \
                         must be 0, got {}",
                        self.nodal_diameter
                    ),
                ));
            }
            _ => {}
        }
        if !self.orientation_deg.is_finite() {
            return Err(Error::parameter(
                format!("{name}.orientation_deg"),
                format!(
                    "must be a finite angle in degrees, got {}",
                    self.orientation_deg
                ),
            ));
        }
        if !(self.modal_mass_kg.is_finite() && self.modal_mass_kg > 0.0) {
            return Err(Error::parameter(
                format!("{name}.modal_mass_kg"),
                format!("must be a positive mass in kg, got {}", self.modal_mass_kg),
            ));
        }
        Ok(())
    }

    /// Damped natural frequency `f sqrt(1 - zeta^2)`, Hz: what a free decay oscillates at.
    pub fn damped_frequency_hz(&self) -> f64 {
        self.frequency_hz * (1.0 - self.damping_ratio * self.damping_ratio).sqrt()
    }

    /// The shape's component at the boom tip at `boom_angle_deg` in `direction`.
    pub fn shape(&self, boom_angle_deg: f64, direction: SensorDirection) -> f64 {
        match (self.kind, direction) {
            (ModeKind::OutOfPlane, SensorDirection::Normal) => {
                if self.nodal_diameter == 0 {
                    1.0
                } else {
                    (f64::from(self.nodal_diameter)
                        * (boom_angle_deg - self.orientation_deg).to_radians())
                    .cos()
                }
            }
            (ModeKind::Torsion, SensorDirection::Tangential) => 1.0,
            _ => 0.0,
        }
    }

    /// A short human description, e.g. `1.6 Hz, 2.0 %, n = 1 at 30 deg`.
    pub fn describe(&self) -> String {
        let what = match self.kind {
            ModeKind::OutOfPlane if self.nodal_diameter == 0 => "n = 0 (umbrella)".to_string(),
            ModeKind::OutOfPlane => {
                format!(
                    "n = {} at {} deg",
                    self.nodal_diameter, self.orientation_deg
                )
            }
            ModeKind::Torsion => "torsion".to_string(),
        };
        format!(
            "{} Hz, {:.2} % damping, {what}",
            self.frequency_hz,
            100.0 * self.damping_ratio
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn out_of_plane_shapes_follow_cos_n_theta() {
        let rock = Mode::out_of_plane(1.6, 0.02, 1, 30.0).unwrap();
        assert!((rock.shape(30.0, SensorDirection::Normal) - 1.0).abs() < 1e-15);
        assert!((rock.shape(210.0, SensorDirection::Normal) + 1.0).abs() < 1e-15);
        assert!(rock.shape(120.0, SensorDirection::Normal).abs() < 1e-15);
        let saddle = Mode::out_of_plane(4.0, 0.01, 2, 30.0).unwrap();
        for (angle, expected) in [(30.0, 1.0), (75.0, 0.0), (120.0, -1.0), (210.0, 1.0)] {
            assert!((saddle.shape(angle, SensorDirection::Normal) - expected).abs() < 1e-15);
        }
        // Out-of-plane modes do not move the tips in the plane.
        assert_eq!(saddle.shape(30.0, SensorDirection::Radial), 0.0);
        assert_eq!(saddle.shape(30.0, SensorDirection::Tangential), 0.0);
        let umbrella = Mode::out_of_plane(6.0, 0.01, 0, 77.0).unwrap();
        assert_eq!(umbrella.shape(123.0, SensorDirection::Normal), 1.0);
    }

    #[test]
    fn torsion_moves_every_tip_tangentially() {
        let t = Mode::torsion(3.0, 0.01).unwrap();
        for angle in [0.0, 72.0, 300.0] {
            assert_eq!(t.shape(angle, SensorDirection::Tangential), 1.0);
            assert_eq!(t.shape(angle, SensorDirection::Normal), 0.0);
        }
    }

    #[test]
    fn invalid_modes_name_the_parameter() {
        let cases = [
            (Mode::out_of_plane(0.0, 0.02, 1, 0.0), "frequency_hz"),
            (Mode::out_of_plane(1.0, 0.0, 1, 0.0), "damping_ratio"),
            (Mode::out_of_plane(1.0, 0.8, 1, 0.0), "damping_ratio"),
            (Mode::out_of_plane(1.0, 0.02, 11, 0.0), "nodal_diameter"),
            (
                Mode::out_of_plane(1.0, 0.02, 1, f64::NAN),
                "orientation_deg",
            ),
        ];
        for (result, name) in cases {
            let e = result.unwrap_err();
            assert!(e.to_string().contains(&format!("mode.{name}")), "{e}");
            assert_eq!(e.exit_code(), 2);
        }
        let e = Mode::torsion(1.0, 0.02)
            .unwrap()
            .with_modal_mass_kg(-1.0)
            .unwrap_err();
        assert!(e.to_string().contains("modal_mass_kg"), "{e}");
        let mut t = Mode::torsion(1.0, 0.02).unwrap();
        t.nodal_diameter = 2;
        assert!(
            t.validate("mode[0]")
                .unwrap_err()
                .to_string()
                .contains("mode[0].nodal_diameter")
        );
    }
}
