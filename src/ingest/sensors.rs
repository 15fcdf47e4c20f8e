//! Sensor layouts: where each channel's accelerometer sits on the wheel and which way it
//! measures, read from a small TOML file.
//!
//! ```toml
//! # Enterprise test: four accelerometers on booms near the gondola interface points.
//! [[sensor]]
//! channel = "s1"          # column name in the CSV
//! boom_angle_deg = 0.0    # angle around the wheel axis, degrees
//! direction = "normal"    # normal (out of the wheel plane), radial or tangential
//! polarity = 1            # optional, +1 or -1 if the sensor was mounted upside down
//! unit = "m/s2"           # optional: the channel's unit when the CSV header has none
//! ```

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::error::{Error, Location, Result};

/// The direction a sensor measures in, relative to the wheel.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SensorDirection {
    /// Normal to the wheel plane (along the wheel axis): "up" when the wheel is horizontal.
    Normal,
    /// Radially outward in the wheel plane.
    Radial,
    /// Tangential in the wheel plane, positive in the direction of increasing boom angle.
    Tangential,
}

/// One sensor of a layout.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Sensor {
    /// The CSV channel this sensor recorded.
    pub channel: String,
    /// Angle of the sensor's boom around the wheel axis, in degrees.
    pub boom_angle_deg: f64,
    /// Measuring direction.
    pub direction: SensorDirection,
    /// +1, or -1 for a sensor mounted the other way round.
    #[serde(default = "default_polarity")]
    pub polarity: i8,
    /// The channel's unit (`m/s2`, `g`, `m/s`, `mm/s`, ...), for records whose header gives
    /// none; the same as a `channel_units` entry `NAME=UNIT`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub unit: Option<String>,
}

fn default_polarity() -> i8 {
    1
}

/// The sensors of one test, in file order.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SensorLayout {
    /// The sensors.
    #[serde(rename = "sensor")]
    pub sensors: Vec<Sensor>,
}

impl SensorLayout {
    /// Parses and validates a layout from TOML text; `source` names the file in errors.
    pub fn from_toml_str(text: &str, source: &Path) -> Result<Self> {
        let layout: SensorLayout = toml::from_str(text).map_err(|e| {
            let loc = match e.span() {
                Some(span) => Location::in_text(source, text.as_bytes(), span.start),
                None => Location::file(source),
            };
            Error::input(loc, format!("invalid sensor layout: {}", e.message()))
        })?;
        layout.validate(source)?;
        Ok(layout)
    }

    /// Reads and validates a layout file.
    pub fn read(path: &Path) -> Result<Self> {
        let text = crate::files::read_text(path, crate::files::TEXT_LIMIT_BYTES)?;
        Self::from_toml_str(&text, path)
    }

    /// The sensor that recorded `channel`, if any.
    pub fn sensor_for(&self, channel: &str) -> Option<&Sensor> {
        self.sensors.iter().find(|s| s.channel == channel)
    }

    fn validate(&self, source: &Path) -> Result<()> {
        if self.sensors.is_empty() {
            return Err(Error::input(
                Location::file(source),
                "the layout lists no [[sensor]] entries",
            ));
        }
        for (i, s) in self.sensors.iter().enumerate() {
            let what = format!("sensor {} (`{}`)", i + 1, s.channel);
            if !s.boom_angle_deg.is_finite() {
                return Err(Error::input(
                    Location::file(source),
                    format!("{what}: boom_angle_deg must be a finite number of degrees"),
                ));
            }
            if s.polarity != 1 && s.polarity != -1 {
                return Err(Error::input(
                    Location::file(source),
                    format!("{what}: polarity must be 1 or -1, found {}", s.polarity),
                ));
            }
            if let Some(u) = &s.unit
                && super::units::channel_unit(u).is_none()
            {
                return Err(Error::input(
                    Location::file(source),
                    format!(
                        "{what}: unit `{u}` is not one identify converts (m/s2, g, mg, m/s, mm/s, N, kN, ...)"
                    ),
                ));
            }
            if self.sensors[..i].iter().any(|o| o.channel == s.channel) {
                return Err(Error::input(
                    Location::file(source),
                    format!("{what}: channel listed twice"),
                ));
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_unknown_key_in_column_one_is_reported_on_its_own_line() {
        // Line 5 of FOUR is the first sensor's `direction = ...`; an unknown key there starts
        // in column 1 (the former `text[..offset].lines()` count said line 4).
        let line5 = FOUR.lines().nth(4).unwrap_or_default().to_string();
        let bad = FOUR.replacen(&line5, "colour = \"red\"", 1);
        let msg = SensorLayout::from_toml_str(&bad, Path::new("s.toml"))
            .unwrap_err()
            .to_string();
        assert!(msg.starts_with("s.toml, line 5, column 1:"), "{msg}");
    }

    const FOUR: &str = r#"
[[sensor]]
channel = "s1"
boom_angle_deg = 0
direction = "normal"

[[sensor]]
channel = "s2"
boom_angle_deg = 90.0
direction = "normal"
polarity = -1
"#;

    #[test]
    fn parses_a_layout() {
        let l = SensorLayout::from_toml_str(FOUR, Path::new("s.toml")).unwrap();
        assert_eq!(l.sensors.len(), 2);
        assert_eq!(l.sensors[1].boom_angle_deg, 90.0);
        assert_eq!(l.sensors[1].polarity, -1);
        assert_eq!(l.sensors[0].direction, SensorDirection::Normal);
        assert!(l.sensor_for("s2").is_some());
        assert!(l.sensor_for("s9").is_none());
    }

    #[test]
    fn unknown_direction_names_file_and_line() {
        let bad = FOUR.replace(
            "direction = \"normal\"\npolarity",
            "direction = \"up\"\npolarity",
        );
        let e = SensorLayout::from_toml_str(&bad, Path::new("s.toml")).unwrap_err();
        let msg = e.to_string();
        assert!(msg.contains("s.toml") && msg.contains("line"), "{msg}");
        assert_eq!(e.exit_code(), 2);
    }

    #[test]
    fn duplicate_channel_and_bad_polarity_are_rejected() {
        let dup = FOUR.replace("\"s2\"", "\"s1\"");
        assert!(SensorLayout::from_toml_str(&dup, Path::new("s.toml")).is_err());
        let pol = FOUR.replace("polarity = -1", "polarity = 2");
        let e = SensorLayout::from_toml_str(&pol, Path::new("s.toml")).unwrap_err();
        assert!(e.to_string().contains("polarity"), "{e}");
    }
}
