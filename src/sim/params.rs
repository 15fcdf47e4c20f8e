//! Ride parameters: the dimensions, masses and operating point of the ride, read from a small
//! flat TOML file (`models/ride/enterprise.toml` holds the defaults and documents each value).
//!
//! ```toml
//! R_m = 7.30                    # wheel radius to the gondola hinge line
//! L_m = 0.994                   # hinge line to gondola centre of mass
//! D_m = 9.0                     # lifting-arm length (not published)
//! H_m = 1.0                     # arm to wheel centre, normal to the arm (not published)
//! m_kg = 194.0                  # gondola mass
//! g_m_s2 = 9.81                 # gravitational acceleration
//! Omega_rad_s = 1.55            # operational spin rate
//! gondola_count = 20
//! passenger_from_hinge_m = 0.994  # passenger point on the gondola axis
//! hinge_damping_ratio = 0.0     # c = 2 zeta m L^2 omega_0
//! ```
//!
//! The defaults follow from the paper's numbers (see `../shared/paper/ERRATA.md`): L = g /
//! omega_0^2 with omega_0 = 2 pi 0.5 Hz, R/L = 7.345 from theta_eq = 63.5 deg at 1.55 rad/s.

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::error::{Error, Location, Result};

/// The shipped default parameter file (also compiled in, so the defaults need no file).
pub const DEFAULT_PARAMETERS_TOML: &str = include_str!("../../models/ride/enterprise.toml");

/// Dimensions, masses and operating point of the ride (SI units; keys carry the unit).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RideParameters {
    /// Radius of the wheel frame to the gondola hinge line, m.
    #[serde(rename = "R_m")]
    pub r_m: f64,
    /// Distance from the hinge line to the gondola's centre of mass, m.
    #[serde(rename = "L_m")]
    pub l_m: f64,
    /// Length of the lifting arm (pivot to the wheel plane, along the arm), m.
    #[serde(rename = "D_m")]
    pub d_m: f64,
    /// Distance from the lifting arm to the wheel centre, normal to the arm, m.
    #[serde(rename = "H_m")]
    pub h_m: f64,
    /// Gondola mass, kg.
    pub m_kg: f64,
    /// Gravitational acceleration, m/s^2.
    pub g_m_s2: f64,
    /// Operational spin rate of the wheel, rad/s (used by the equilibrium analysis).
    #[serde(rename = "Omega_rad_s")]
    pub omega_rad_s: f64,
    /// Number of gondolas; gondola k hangs at spin angle phi + 2 pi k / count.
    pub gondola_count: usize,
    /// Passenger point on the gondola axis: distance from the hinge line towards (and beyond)
    /// the centre of mass, m. `L_m` is the centre of mass itself.
    pub passenger_from_hinge_m: f64,
    /// Viscous hinge damping ratio zeta, relative to the gondola's pendulum frequency at
    /// rest: c = 2 zeta m L^2 omega_0 (N m s/rad).
    pub hinge_damping_ratio: f64,
}

impl Default for RideParameters {
    /// The values of `models/ride/enterprise.toml`.
    fn default() -> Self {
        Self {
            r_m: 7.30,
            l_m: 0.994,
            d_m: 9.0,
            h_m: 1.0,
            m_kg: 194.0,
            g_m_s2: 9.81,
            omega_rad_s: 1.55,
            gondola_count: 20,
            passenger_from_hinge_m: 0.994,
            hinge_damping_ratio: 0.0,
        }
    }
}

/// Largest gondola count accepted (a sanity bound, not a physical limit).
pub const MAX_GONDOLA_COUNT: usize = 1000;
/// Largest hinge damping ratio accepted: 10 times critical is a hinge that barely moves; more
/// only makes the swing equation stiff.
pub const MAX_HINGE_DAMPING_RATIO: f64 = 10.0;
/// Largest dimension accepted for R, D, |H|, m (a ride, not a planet).
pub const MAX_RIDE_SIZE_M: f64 = 100.0;
/// Largest hinge-to-centre-of-mass distance and passenger distance, m.
pub const MAX_GONDOLA_LENGTH_M: f64 = 10.0;

/// A small flat TOML file whose values are checked one by one ([`RideParameters`],
/// [`super::gondola::GondolaBody`]): how such a file is parsed, read and validated, written
/// once. A syntax or type error names the line and says the file is not valid `WHAT`; a value
/// [`CheckedToml::check`] refuses names the line of its key.
pub(crate) trait CheckedToml: serde::de::DeserializeOwned {
    /// What the file holds, for messages ("ride parameters").
    const WHAT: &'static str;

    /// The first value out of its range: its key and why.
    fn check(&self) -> std::result::Result<(), (&'static str, String)>;

    /// Parses and checks the TOML `text` of the file `source`.
    fn parse_checked(text: &str, source: &Path) -> Result<Self> {
        let value: Self = toml::from_str(text).map_err(|e| {
            let mut loc = Location::file(source);
            loc.line = e.span().map(|s| line_of_offset(text, s.start));
            Error::input(loc, format!("invalid {}: {}", Self::WHAT, e.message()))
        })?;
        value.check().map_err(|(key, message)| {
            let mut loc = Location::file(source);
            loc.line = key_line(text, key);
            Error::input(loc, message)
        })?;
        Ok(value)
    }

    /// Reads and checks the file `path`.
    fn read_checked(path: &Path) -> Result<Self> {
        let text = crate::files::read_text(path, crate::files::TEXT_LIMIT_BYTES)?;
        Self::parse_checked(&text, path)
    }

    /// [`CheckedToml::check`] as an error that names the parameter.
    fn validate_checked(&self) -> Result<()> {
        self.check()
            .map_err(|(key, message)| Error::parameter(key, message))
    }
}

impl RideParameters {
    /// Parses and validates parameters from TOML text; `source` names the file in errors.
    pub fn from_toml_str(text: &str, source: &Path) -> Result<Self> {
        Self::parse_checked(text, source)
    }

    /// Reads and validates a parameter file.
    pub fn read(path: &Path) -> Result<Self> {
        Self::read_checked(path)
    }

    /// Checks every value; the error names the parameter and its allowed range.
    pub fn validate(&self) -> Result<()> {
        self.validate_checked()
    }

    /// Pendulum frequency of the gondola at rest, omega_0 = sqrt(g / L), rad/s (eq. 1).
    pub fn omega_0_rad_s(&self) -> f64 {
        (self.g_m_s2 / self.l_m).sqrt()
    }

    /// Viscous hinge damping coefficient c = 2 zeta m L^2 omega_0, N m s/rad.
    pub fn hinge_damping_n_m_s_per_rad(&self) -> f64 {
        2.0 * self.hinge_damping_ratio * self.m_kg * self.l_m * self.l_m * self.omega_0_rad_s()
    }

    /// Spin-angle offset of gondola `k`: 2 pi k / gondola_count, rad.
    pub fn gondola_offset_rad(&self, k: usize) -> f64 {
        std::f64::consts::TAU * k as f64 / self.gondola_count as f64
    }

    /// Whether the passenger point is the centre of mass (to 1 micrometre).
    pub fn passenger_at_centre_of_mass(&self) -> bool {
        (self.passenger_from_hinge_m - self.l_m).abs() < 1e-6
    }
}

/// 1-based line of byte offset `offset` in `text`.
pub(crate) fn line_of_offset(text: &str, offset: usize) -> usize {
    crate::error::location::line_column(text.as_bytes(), offset).0
}

/// 1-based line of the first line that assigns `key` (`key = ...`), if any.
pub(crate) fn key_line(text: &str, key: &str) -> Option<usize> {
    text.lines()
        .position(|line| {
            let t = line.trim_start();
            t.strip_prefix(key)
                .is_some_and(|rest| rest.trim_start().starts_with('='))
        })
        .map(|i| i + 1)
}

impl CheckedToml for RideParameters {
    const WHAT: &'static str = "ride parameters";

    fn check(&self) -> std::result::Result<(), (&'static str, String)> {
        fn positive(key: &'static str, v: f64, what: &str) -> Result<(), (&'static str, String)> {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err((key, format!("{key} must be a positive {what}, got {v}")))
            }
        }
        fn non_negative(
            key: &'static str,
            v: f64,
            what: &str,
        ) -> Result<(), (&'static str, String)> {
            if v.is_finite() && v >= 0.0 {
                Ok(())
            } else {
                Err((key, format!("{key} must be a {what} >= 0, got {v}")))
            }
        }
        let within = |key: &'static str, v: f64, lo: f64, hi: f64, what: &str| {
            if v.is_finite() && v >= lo && v <= hi {
                Ok(())
            } else {
                Err((
                    key,
                    format!("{key} must be a {what} in [{lo}, {hi}], got {v}"),
                ))
            }
        };
        positive("R_m", self.r_m, "length in m")?;
        within("R_m", self.r_m, 0.0, MAX_RIDE_SIZE_M, "length in m")?;
        positive("L_m", self.l_m, "length in m")?;
        within("L_m", self.l_m, 0.0, MAX_GONDOLA_LENGTH_M, "length in m")?;
        non_negative("D_m", self.d_m, "length in m")?;
        within("D_m", self.d_m, 0.0, MAX_RIDE_SIZE_M, "length in m")?;
        within(
            "H_m",
            self.h_m,
            -MAX_RIDE_SIZE_M,
            MAX_RIDE_SIZE_M,
            "length in m",
        )?;
        positive("m_kg", self.m_kg, "mass in kg")?;
        within(
            "m_kg",
            self.m_kg,
            0.0,
            super::gondola::MAX_GONDOLA_MASS_KG,
            "mass in kg",
        )?;
        positive("g_m_s2", self.g_m_s2, "acceleration in m/s^2")?;
        within(
            "g_m_s2",
            self.g_m_s2,
            0.1,
            100.0,
            "gravitational acceleration in m/s^2",
        )?;
        within(
            "Omega_rad_s",
            self.omega_rad_s,
            0.0,
            super::sequence::MAX_RATE_RAD_S,
            "spin rate in rad/s",
        )?;
        if self.gondola_count == 0 || self.gondola_count > MAX_GONDOLA_COUNT {
            return Err((
                "gondola_count",
                format!(
                    "gondola_count must be in 1..={MAX_GONDOLA_COUNT}, got {}",
                    self.gondola_count
                ),
            ));
        }
        within(
            "passenger_from_hinge_m",
            self.passenger_from_hinge_m,
            0.0,
            MAX_GONDOLA_LENGTH_M,
            "distance from the hinge in m",
        )?;
        within(
            "hinge_damping_ratio",
            self.hinge_damping_ratio,
            0.0,
            MAX_HINGE_DAMPING_RATIO,
            "damping ratio",
        )?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_unknown_key_in_column_one_is_reported_on_its_own_line() {
        let text = "R_m = 7.3\nL_m = 0.994\nwheel_colour = 1\n";
        let msg = RideParameters::from_toml_str(text, Path::new("r.toml"))
            .unwrap_err()
            .to_string();
        assert!(msg.starts_with("r.toml, line 3"), "{msg}");
    }

    #[test]
    fn shipped_file_equals_the_defaults_and_validates() {
        let p =
            RideParameters::from_toml_str(DEFAULT_PARAMETERS_TOML, Path::new("e.toml")).unwrap();
        assert_eq!(p, RideParameters::default());
        // omega_0 = 2 pi 0.5 Hz to 0.01 %, as the paper's L = g / omega_0^2 implies.
        let f0 = p.omega_0_rad_s() / std::f64::consts::TAU;
        assert!((f0 - 0.5).abs() < 5e-5, "{f0}");
        assert!(p.passenger_at_centre_of_mass());
    }

    #[test]
    fn negative_length_names_file_key_and_line() {
        let bad = DEFAULT_PARAMETERS_TOML.replace("L_m = 0.994", "L_m = -1.0");
        let e = RideParameters::from_toml_str(&bad, Path::new("p.toml")).unwrap_err();
        let msg = e.to_string();
        assert!(
            msg.contains("p.toml") && msg.contains("line 4") && msg.contains("L_m"),
            "{msg}"
        );
        assert_eq!(e.exit_code(), 2);
    }

    #[test]
    fn unknown_key_and_bad_count_are_rejected() {
        let extra = format!("{DEFAULT_PARAMETERS_TOML}\nradius = 3\n");
        let e = RideParameters::from_toml_str(&extra, Path::new("p.toml")).unwrap_err();
        assert!(e.to_string().contains("radius"), "{e}");
        let p = RideParameters {
            gondola_count: 0,
            ..RideParameters::default()
        };
        let e = p.validate().unwrap_err();
        assert!(e.to_string().contains("gondola_count"), "{e}");
        let p = RideParameters {
            hinge_damping_ratio: f64::NAN,
            ..RideParameters::default()
        };
        assert!(p.validate().is_err());
    }

    #[test]
    fn damping_coefficient_follows_its_definition() {
        let p = RideParameters {
            hinge_damping_ratio: 0.1,
            ..RideParameters::default()
        };
        let c = p.hinge_damping_n_m_s_per_rad();
        let expect = 2.0 * 0.1 * 194.0 * 0.994 * 0.994 * (9.81f64 / 0.994).sqrt();
        assert!((c - expect).abs() < 1e-9 * expect);
        assert!((p.gondola_offset_rad(5) - std::f64::consts::FRAC_PI_2).abs() < 1e-15);
    }
}
