//! The rigid gondola of the multibody models: mass, centre of mass, inertia tensor about the
//! centre of mass and the passenger point, read from a small TOML file
//! (`models/ride/gondola.toml` holds the defaults and says how they were chosen).
//!
//! Body axes are the paper's frame 3 at theta = 0 (x radially outward, y along the hinge line,
//! z along the wheel axis; the gondola hangs along -z), with the origin at the midpoint of the
//! hinge line through the two boom tips.
//!
//! ```toml
//! mass_kg = 194.0
//! centre_of_mass_m = [0.0, 0.0, -0.7920]
//! inertia_kg_m2 = [69.5, 31.04, 63.87, 0.0, 0.0, 0.0]   # Jxx Jyy Jzz Jxy Jxz Jyz about the CoM
//! passenger_m = [0.0, 0.0, -0.7920]
//! ```

use std::path::Path;

use nalgebra::{Matrix3, Vector3};
use serde::{Deserialize, Serialize};

use super::params::{CheckedToml, RideParameters};
use crate::error::Result;

/// `models/ride/gondola.toml`, compiled in.
pub const DEFAULT_GONDOLA_TOML: &str = include_str!("../../models/ride/gondola.toml");

/// Largest gondola mass accepted, kg (a sanity bound: the Enterprise's is 194 kg).
pub const MAX_GONDOLA_MASS_KG: f64 = 10_000.0;
/// Largest distance of the centre of mass or the passenger from the hinge midpoint, m.
pub const MAX_GONDOLA_SIZE_M: f64 = 10.0;

/// A rigid gondola (see the module docs for the axes).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GondolaBody {
    /// Mass, kg.
    pub mass_kg: f64,
    /// Centre of mass, body axes from the hinge-line midpoint, m.
    pub centre_of_mass_m: [f64; 3],
    /// Inertia tensor about the centre of mass, body axes: `[Jxx, Jyy, Jzz, Jxy, Jxz, Jyz]`,
    /// kg m^2 (products of inertia as tensor components, `J_xy = -sum m x y`).
    pub inertia_kg_m2: [f64; 6],
    /// Passenger point, body axes from the hinge-line midpoint, m.
    pub passenger_m: [f64; 3],
}

impl Default for GondolaBody {
    /// The values of `models/ride/gondola.toml`.
    fn default() -> Self {
        Self {
            mass_kg: 194.0,
            centre_of_mass_m: [0.0, 0.0, -0.7920],
            inertia_kg_m2: [69.5, 31.04, 63.87, 0.0, 0.0, 0.0],
            passenger_m: [0.0, 0.0, -0.7920],
        }
    }
}

impl GondolaBody {
    /// The paper's point-mass gondola of `params`: mass `m`, centre of mass `L` below the
    /// hinge, no rotary inertia, passenger `passenger_from_hinge_m` below the hinge.
    pub fn point_mass(params: &RideParameters) -> Self {
        Self {
            mass_kg: params.m_kg,
            centre_of_mass_m: [0.0, 0.0, -params.l_m],
            inertia_kg_m2: [0.0; 6],
            passenger_m: [0.0, 0.0, -params.passenger_from_hinge_m],
        }
    }

    /// Parses and validates a gondola from TOML text; `source` names the file in errors.
    pub fn from_toml_str(text: &str, source: &Path) -> Result<Self> {
        Self::parse_checked(text, source)
    }

    /// Reads and validates a gondola file.
    pub fn read(path: &Path) -> Result<Self> {
        Self::read_checked(path)
    }

    /// Checks every value; the error names the key and its allowed range.
    pub fn validate(&self) -> Result<()> {
        self.validate_checked()
    }

    /// The inertia tensor about the centre of mass, body axes.
    pub fn inertia(&self) -> Matrix3<f64> {
        let [xx, yy, zz, xy, xz, yz] = self.inertia_kg_m2;
        Matrix3::new(xx, xy, xz, xy, yy, yz, xz, yz, zz)
    }

    /// Centre of mass from the hinge midpoint, body axes.
    pub fn centre_of_mass(&self) -> Vector3<f64> {
        Vector3::from(self.centre_of_mass_m)
    }

    /// Passenger point from the hinge midpoint, body axes.
    pub fn passenger(&self) -> Vector3<f64> {
        Vector3::from(self.passenger_m)
    }

    /// Moment of inertia about the hinge line (body y axis through the midpoint), kg m^2.
    pub fn hinge_inertia_kg_m2(&self) -> f64 {
        let r = self.centre_of_mass();
        self.inertia()[(1, 1)] + self.mass_kg * (r.x * r.x + r.z * r.z)
    }

    /// Pendulum frequency of the gondola hanging at rest under gravity `g`, rad/s:
    /// `sqrt(m g L_c / J_hinge)` with `L_c` the distance of the centre of mass from the hinge
    /// line.
    pub fn pendulum_frequency_rad_s(&self, g_m_s2: f64) -> f64 {
        let r = self.centre_of_mass();
        (self.mass_kg * g_m_s2 * r.x.hypot(r.z) / self.hinge_inertia_kg_m2()).sqrt()
    }
}

impl CheckedToml for GondolaBody {
    const WHAT: &'static str = "gondola";

    fn check(&self) -> std::result::Result<(), (&'static str, String)> {
        if !(self.mass_kg.is_finite() && self.mass_kg > 0.0 && self.mass_kg <= MAX_GONDOLA_MASS_KG)
        {
            return Err((
                "mass_kg",
                format!(
                    "mass_kg must be a mass in (0, {MAX_GONDOLA_MASS_KG}] kg, got {}",
                    self.mass_kg
                ),
            ));
        }
        for (key, p) in [
            ("centre_of_mass_m", self.centre_of_mass_m),
            ("passenger_m", self.passenger_m),
        ] {
            let v = Vector3::from(p);
            if !(v.iter().all(|x| x.is_finite()) && v.norm() <= MAX_GONDOLA_SIZE_M) {
                return Err((
                    key,
                    format!(
                        "{key} must be a point within {MAX_GONDOLA_SIZE_M} m of the hinge \
                         midpoint, got {p:?}"
                    ),
                ));
            }
        }
        let j = self.inertia();
        if !j.iter().all(|x| x.is_finite()) {
            return Err(("inertia_kg_m2", "inertia_kg_m2 must be finite".into()));
        }
        // A physical inertia tensor is positive semi-definite and its principal moments obey
        // the triangle inequality (J_1 <= J_2 + J_3).
        let eig = j.symmetric_eigenvalues();
        let scale = eig.iter().fold(0.0f64, |a, v| a.max(v.abs())).max(1e-12);
        let sum: f64 = eig.iter().sum();
        if eig
            .iter()
            .any(|&e| e < -1e-9 * scale || e > 0.5 * sum + 1e-9 * scale)
        {
            return Err((
                "inertia_kg_m2",
                format!(
                    "inertia_kg_m2 is not the inertia tensor of a body: its principal moments \
                     {:.4?} kg m^2 must be >= 0 and none larger than the sum of the other two",
                    eig.as_slice()
                ),
            ));
        }
        let r = self.centre_of_mass();
        if r.x.hypot(r.z) < 1e-3 {
            return Err((
                "centre_of_mass_m",
                format!(
                    "the centre of mass must hang off the hinge line (at least 1 mm in x or z), \
                     got {:?}: a gondola balanced on its hinge does not swing back",
                    self.centre_of_mass_m
                ),
            ));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_unknown_key_in_column_one_is_reported_on_its_own_line() {
        let text = format!("{DEFAULT_GONDOLA_TOML}\nwheel_colour = 1\n");
        let line = text.lines().count();
        let msg = GondolaBody::from_toml_str(&text, Path::new("g.toml"))
            .unwrap_err()
            .to_string();
        assert!(msg.starts_with(&format!("g.toml, line {line}")), "{msg}");
    }

    #[test]
    fn shipped_file_equals_the_defaults_and_swings_at_half_a_hertz() {
        let g = GondolaBody::from_toml_str(DEFAULT_GONDOLA_TOML, Path::new("g.toml")).unwrap();
        assert_eq!(g, GondolaBody::default());
        let f = g.pendulum_frequency_rad_s(9.81) / std::f64::consts::TAU;
        assert!((f - 0.5).abs() < 1e-4, "{f}");
        // The point mass of the ride parameters has the same frequency.
        let p = GondolaBody::point_mass(&RideParameters::default());
        let fp = p.pendulum_frequency_rad_s(9.81) / std::f64::consts::TAU;
        assert!((fp - f).abs() < 1e-4, "{fp} {f}");
        assert_eq!(p.hinge_inertia_kg_m2(), 194.0 * 0.994 * 0.994);
    }

    #[test]
    fn unphysical_gondolas_name_the_key_and_line() {
        let bad = DEFAULT_GONDOLA_TOML.replace("69.5, 31.04", "1.0, 31.04");
        let e = GondolaBody::from_toml_str(&bad, Path::new("g.toml")).unwrap_err();
        let m = e.to_string();
        assert!(m.contains("g.toml") && m.contains("inertia_kg_m2"), "{m}");
        assert_eq!(e.exit_code(), 2);
        let bad = DEFAULT_GONDOLA_TOML.replace("mass_kg = 194.0", "mass_kg = -1");
        let m = GondolaBody::from_toml_str(&bad, Path::new("g.toml"))
            .unwrap_err()
            .to_string();
        assert!(m.contains("mass_kg") && m.contains("line"), "{m}");
        let hinge = GondolaBody {
            centre_of_mass_m: [0.0, 0.3, 0.0],
            ..GondolaBody::default()
        };
        assert!(hinge.validate().is_err());
        let extra = format!("{DEFAULT_GONDOLA_TOML}\ncolour = 1\n");
        assert!(GondolaBody::from_toml_str(&extra, Path::new("g.toml")).is_err());
    }
}
