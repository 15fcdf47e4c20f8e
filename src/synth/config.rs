//! Parameter files of `synth`: a TOML configuration (every key optional, defaults are the
//! Enterprise case) or a parameter sidecar JSON written by an earlier run (its `parameters`
//! object), so that any shipped data file can be regenerated from its own label.
//!
//! ```toml
//! sample_rate_hz = 128.0
//! duration_s = 60.0
//! seed = 1
//! noise_rms_m_s2 = 0.02
//!
//! [[sensor]]               # replaces the default four sensors when present
//! channel = "s1"
//! boom_angle_deg = 0.0
//! direction = "normal"     # normal | radial | tangential
//! polarity = 1             # -1: mounted the other way round
//! offset_m_s2 = 0.0
//! drift_m_s2_per_s = 0.0
//!
//! [[mode]]                 # replaces the default four modes when present
//! frequency_hz = 1.6
//! damping_ratio = 0.02
//! kind = "out_of_plane"    # out_of_plane | torsion
//! nodal_diameter = 1
//! orientation_deg = 45.0   # boom angle of the +1 antinode
//! modal_mass_kg = 4000.0
//!
//! [[jump]]
//! boom_angle_deg = 288.0
//! time_s = 5.0
//! direction = "down"       # down | tangential
//! force = { shape = "countermovement_jump", body_mass_kg = 75.0, jump_height_m = 0.25 }
//! # or { shape = "half_sine", peak_force_n = 2000.0, duration_s = 0.25 }
//! # or { shape = "piecewise_linear", time_s = [0, 0.1, 0.3], force_n = [0, 1500, 0] }
//!
//! [gondola_swing]
//! pendulum_length_m = 0.994
//! gravity_m_s2 = 9.81
//! amplitude_m_s2 = 0.03    # 0 switches the swing off
//! damping_ratio = 0.01
//! ```

use std::path::Path;

use super::impulse_test::ImpulseTest;
use crate::error::{Error, Location, Result};

impl ImpulseTest {
    /// Parses and validates a TOML configuration; `source` names the file in errors.
    pub fn from_toml_str(text: &str, source: &Path) -> Result<Self> {
        let test: ImpulseTest = toml::from_str(text).map_err(|e| {
            let mut loc = Location::file(source);
            // toml places an unknown key's error on its table; point at the key's own line.
            loc.line = unknown_key_line(text, e.message()).or_else(|| {
                e.span()
                    .map(|span| crate::error::location::line_column(text.as_bytes(), span.start).0)
            });
            Error::input(loc, format!("invalid synth configuration: {}", e.message()))
        })?;
        test.validate()
            .map_err(|e| Error::input(Location::file(source), e.to_string()))?;
        Ok(test)
    }

    /// The parameters as a TOML configuration that [`ImpulseTest::from_toml_str`] reads back
    /// to the same test.
    pub fn to_toml_string(&self) -> Result<String> {
        toml::to_string(self)
            .map_err(|e| Error::analysis(format!("cannot write the synth configuration: {e}")))
    }

    /// The sensor layout as a TOML file in the [`crate::ingest::sensors::SensorLayout`]
    /// format (the sensor layout `identify` reads), with a comment saying where it came from.
    pub fn sensor_layout_toml(&self) -> Result<String> {
        let body = toml::to_string(&self.sensor_layout())
            .map_err(|e| Error::analysis(format!("cannot write the sensor layout: {e}")))?;
        Ok(format!(
            "# Sensor layout of a SYNTHETIC test written by `enterprise-modal synth`.\n\
             # boom_angle_deg: angle of the sensor's boom around the wheel axis, degrees;\n\
             # direction normal = out of the wheel plane; polarity -1 = mounted the other way round.\n\n\
             {body}"
        ))
    }

    /// Reads the `parameters` of a parameter sidecar JSON written by `synth`.
    pub fn from_sidecar_json_str(text: &str, source: &Path) -> Result<Self> {
        let mut value: serde_json::Value = serde_json::from_str(text).map_err(|e| {
            Error::input(
                Location::file(source).line(e.line()).column(e.column()),
                format!("invalid JSON: {e}"),
            )
        })?;
        let schema = value.get("schema").and_then(|s| s.as_str()).unwrap_or("");
        if !schema.starts_with("enterprise-modal/synth/") {
            return Err(Error::input(
                Location::file(source),
                format!(
                    "not a synth parameter sidecar (schema `{schema}`, expected \
                     `{}`)",
                    super::sidecar::SCHEMA
                ),
            ));
        }
        let parameters = value
            .get_mut("parameters")
            .map(serde_json::Value::take)
            .ok_or_else(|| Error::input(Location::file(source), "no `parameters` object"))?;
        let test: ImpulseTest = serde_json::from_value(parameters).map_err(|e| {
            Error::input(Location::file(source), format!("invalid `parameters`: {e}"))
        })?;
        test.validate()
            .map_err(|e| Error::input(Location::file(source), e.to_string()))?;
        Ok(test)
    }

    /// Reads a configuration file: a sidecar if its name ends in `.json`, TOML otherwise.
    pub fn read_config(path: &Path) -> Result<Self> {
        let text = crate::files::read_text(path, crate::files::TEXT_LIMIT_BYTES)?;
        let is_json = path
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("json"));
        if is_json {
            Self::from_sidecar_json_str(&text, path)
        } else {
            Self::from_toml_str(&text, path)
        }
    }
}

/// The 1-based line of the first `key =` assignment of the key named in an
/// "unknown field `key`" message.
fn unknown_key_line(text: &str, message: &str) -> Option<usize> {
    let key = message.strip_prefix("unknown field `")?.split('`').next()?;
    text.lines()
        .position(|line| {
            line.trim_start()
                .strip_prefix(key)
                .is_some_and(|rest| rest.trim_start().starts_with('='))
        })
        .map(|i| i + 1)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::synth::{ForceShape, Jump};

    #[test]
    fn sensor_layout_toml_reads_back_as_a_layout() {
        let mut sensors = ImpulseTest::enterprise().sensors().to_vec();
        sensors[2].polarity = -1;
        let t = ImpulseTest::enterprise().with_sensors(sensors).unwrap();
        let text = t.sensor_layout_toml().unwrap();
        assert!(text.starts_with("# Sensor layout of a SYNTHETIC test"));
        let layout =
            crate::ingest::sensors::SensorLayout::from_toml_str(&text, Path::new("s.toml"))
                .unwrap();
        assert_eq!(layout, t.sensor_layout());
        assert_eq!(layout.sensors[2].polarity, -1);
    }

    #[test]
    fn an_empty_file_is_the_enterprise_case() {
        let t = ImpulseTest::from_toml_str("", Path::new("c.toml")).unwrap();
        assert_eq!(t, ImpulseTest::enterprise());
    }

    #[test]
    fn toml_round_trip_keeps_every_parameter() {
        let mut sensors = ImpulseTest::enterprise().sensors().to_vec();
        sensors[2].polarity = -1;
        sensors[1].offset_m_s2 = 0.1;
        let t = ImpulseTest::enterprise()
            .with_sensors(sensors)
            .unwrap()
            .with_jumps(vec![
                Jump::new(288.0, 5.0, ForceShape::default()).unwrap(),
                Jump::new(
                    198.0,
                    30.0,
                    ForceShape::PiecewiseLinear {
                        time_s: vec![0.0, 0.1, 0.3],
                        force_n: vec![0.0, 1500.0, 0.0],
                    },
                )
                .unwrap(),
                Jump::new(
                    0.0,
                    40.0,
                    ForceShape::HalfSine {
                        peak_force_n: 900.0,
                        duration_s: 0.2,
                    },
                )
                .unwrap(),
            ])
            .unwrap()
            .with_seed(123)
            .unwrap();
        let text = t.to_toml_string().unwrap();
        let back = ImpulseTest::from_toml_str(&text, Path::new("c.toml")).unwrap();
        assert_eq!(back, t);
    }

    #[test]
    fn partial_files_keep_the_other_defaults() {
        let text = "sample_rate_hz = 100.0\n[[mode]]\nfrequency_hz = 3.0\ndamping_ratio = 0.01\n\
                    nodal_diameter = 2\n";
        let t = ImpulseTest::from_toml_str(text, Path::new("c.toml")).unwrap();
        assert_eq!(t.sample_rate_hz(), 100.0);
        assert_eq!(t.modes().len(), 1);
        assert_eq!(t.modes()[0].modal_mass_kg, 4000.0);
        assert_eq!(t.sensors().len(), 4);
        assert_eq!(t.jumps(), ImpulseTest::enterprise().jumps());
    }

    #[test]
    fn bad_files_name_the_file_line_or_parameter() {
        let e = ImpulseTest::from_toml_str("seed = 3\nsample_rate = 100.0\n", Path::new("c.toml"))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("c.toml") && e.contains("line 2") && e.contains("sample_rate"),
            "{e}"
        );
        let e = ImpulseTest::from_toml_str(
            "[[mode]]\nfrequency_hz = 1.0\ndamping_ratio = 0.01\n  damping = 0.1\n",
            Path::new("c.toml"),
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("line 4") && e.contains("damping"), "{e}");
        let e = ImpulseTest::from_toml_str(
            "duration_s = 60.0\n\n[[mode]]\nfrequency_hz = 1.0\ndamping_ratio = -0.1\n",
            Path::new("c.toml"),
        )
        .unwrap_err();
        assert!(
            e.to_string().contains("c.toml") && e.to_string().contains("mode[0].damping_ratio"),
            "{e}"
        );
        assert_eq!(e.exit_code(), 2);
        let e = ImpulseTest::from_toml_str(
            "[[jump]]\nboom_angle_deg = 0.0\ntime_s = 1.0\nforce = { shape = \"square\" }\n",
            Path::new("c.toml"),
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("line 4") && e.contains("square"), "{e}");
        let e = ImpulseTest::from_sidecar_json_str("{\"schema\": \"x\"}", Path::new("a.json"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("a.json") && e.contains("sidecar"), "{e}");
    }
}
