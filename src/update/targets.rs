//! Measured targets of an update: natural frequencies, optionally with nodal diameters and
//! real mode shapes at the sensors, from an `identify` result or an explicit list.
//!
//! `identify` writes `modes.json` (schema `enterprise-modal/identify/v1`) with, per mode,
//! `frequency_hz`, `damping_ratio`, `nodal_diameter` and `shape[] { channel, amplitude,
//! phase_deg }`, the amplitude relative to the reference channel and the phase near 0 or
//! 180 degrees for a real (classically damped) mode. The real shape used here is
//! `amplitude * sign(cos(phase))`; a component whose phase is more than
//! [`MAX_PHASE_SCATTER_DEG`] away from 0 / 180 degrees is kept but reported, because the MAC
//! with a real model shape then understates the agreement.

use std::path::Path;

use serde::Deserialize;

use crate::error::{Error, Location, Result};

/// Schema string of an `identify` result.
pub const IDENTIFY_SCHEMA: &str = "enterprise-modal/identify/v1";

/// Phases further than this from 0 or 180 degrees make a shape component "complex".
pub const MAX_PHASE_SCATTER_DEG: f64 = 30.0;

/// One measured mode as the update uses it.
#[derive(Debug, Clone, PartialEq)]
pub struct Target {
    /// Short name for reports (`"1.60 Hz n=1"`).
    pub label: String,
    /// Measured natural frequency, Hz (> 0).
    pub frequency_hz: f64,
    /// Measured damping ratio, if known (reported only).
    pub damping_ratio: Option<f64>,
    /// Nodal diameters, if known (a hard pairing constraint for cyclic models).
    pub nodal_diameter: Option<usize>,
    /// Real shape at the job's sensors, in sensor order; `None` for a sensor the mode has no
    /// value for. `None` altogether: no shape, pairing by frequency (and nodal diameter) only.
    pub shape: Option<Vec<Option<f64>>>,
    /// Weight of the relative frequency residual.
    pub frequency_weight: f64,
    /// Weight of the `1 - MAC` residual (ignored without a shape).
    pub mac_weight: f64,
    /// Where the target came from (`modes.json mode 2`, `targets.modes[1]`).
    pub source: String,
}

impl Target {
    /// Whether the target has a shape with at least two known components.
    pub fn has_shape(&self) -> bool {
        self.shape
            .as_ref()
            .is_some_and(|s| s.iter().filter(|v| v.is_some()).count() >= 2)
    }
}

/// A mode read from an `identify` result, before mapping channels to sensors.
#[derive(Debug, Clone, PartialEq)]
pub struct MeasuredMode {
    /// Frequency, Hz.
    pub frequency_hz: f64,
    /// Damping ratio.
    pub damping_ratio: Option<f64>,
    /// Nodal diameters.
    pub nodal_diameter: Option<usize>,
    /// `(channel, real value)` pairs.
    pub shape: Vec<(String, f64)>,
    /// Channels whose phase was far from 0 / 180 degrees.
    pub complex_channels: Vec<String>,
}

#[derive(Deserialize)]
struct ModesFile {
    schema: Option<String>,
    modes: Vec<ModesFileMode>,
}

#[derive(Deserialize)]
struct ModesFileMode {
    frequency_hz: f64,
    #[serde(default)]
    damping_ratio: Option<f64>,
    #[serde(default)]
    nodal_diameter: Option<usize>,
    #[serde(default)]
    shape: Vec<ModesFileComponent>,
}

#[derive(Deserialize)]
struct ModesFileComponent {
    channel: String,
    amplitude: f64,
    phase_deg: f64,
}

/// Parses an `identify` result (`modes.json` text); `path` names it in errors.
pub fn parse_identify_modes(text: &str, path: &Path) -> Result<Vec<MeasuredMode>> {
    let file: ModesFile = serde_json::from_str(text).map_err(|e| {
        Error::input(
            Location::file(path).line(e.line()).column(e.column()),
            format!("not an identify result (modes.json): {e}"),
        )
    })?;
    match file.schema.as_deref() {
        Some(IDENTIFY_SCHEMA) => {}
        other => {
            return Err(Error::input(
                Location::file(path).column("schema"),
                format!(
                    "expected schema \"{IDENTIFY_SCHEMA}\", found {}",
                    other.map_or("none".to_string(), |s| format!("\"{s}\""))
                ),
            ));
        }
    }
    let mut out = Vec::with_capacity(file.modes.len());
    for (i, m) in file.modes.iter().enumerate() {
        let at = |field: &str| Location::file(path).column(format!("modes[{i}].{field}"));
        if !(m.frequency_hz.is_finite() && m.frequency_hz > 0.0) {
            return Err(Error::input(
                at("frequency_hz"),
                format!("must be a positive frequency in Hz, got {}", m.frequency_hz),
            ));
        }
        let mut shape = Vec::with_capacity(m.shape.len());
        let mut complex_channels = Vec::new();
        for (j, c) in m.shape.iter().enumerate() {
            if !(c.amplitude.is_finite() && c.amplitude >= 0.0 && c.phase_deg.is_finite()) {
                return Err(Error::input(
                    at(&format!("shape[{j}]")),
                    format!(
                        "amplitude must be finite and >= 0 and phase_deg finite, got {} / {}",
                        c.amplitude, c.phase_deg
                    ),
                ));
            }
            let cos = c.phase_deg.to_radians().cos();
            if cos.abs() < MAX_PHASE_SCATTER_DEG.to_radians().cos() {
                complex_channels.push(c.channel.clone());
            }
            shape.push((c.channel.clone(), c.amplitude * cos.signum()));
        }
        out.push(MeasuredMode {
            frequency_hz: m.frequency_hz,
            damping_ratio: m.damping_ratio,
            nodal_diameter: m.nodal_diameter,
            shape,
            complex_channels,
        });
    }
    Ok(out)
}

/// Reads an `identify` result file.
pub fn read_identify_modes(path: &Path) -> Result<Vec<MeasuredMode>> {
    let text = crate::files::read_text(path, crate::files::MODEL_LIMIT_BYTES)?;
    parse_identify_modes(&text, path)
}

/// The shape of `mode` at `channels` (sensor order): the value for each channel, `None`
/// where the mode has none. Channels of the mode that no sensor maps are returned second.
pub fn shape_at_channels(
    mode: &MeasuredMode,
    channels: &[String],
) -> (Vec<Option<f64>>, Vec<String>) {
    let values = channels
        .iter()
        .map(|c| {
            mode.shape
                .iter()
                .find(|(name, _)| name == c)
                .map(|(_, v)| *v)
        })
        .collect();
    let unmapped = mode
        .shape
        .iter()
        .filter(|(name, _)| !channels.contains(name))
        .map(|(name, _)| name.clone())
        .collect();
    (values, unmapped)
}

/// A default label: frequency and nodal diameters.
pub fn default_label(frequency_hz: f64, nodal_diameter: Option<usize>) -> String {
    match nodal_diameter {
        Some(n) => format!("{frequency_hz:.3} Hz n={n}"),
        None => format!("{frequency_hz:.3} Hz"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const MODES: &str = r#"{
      "schema": "enterprise-modal/identify/v1",
      "input": { "file": "x.csv" },
      "modes": [
        { "frequency_hz": 1.6, "damping_ratio": 0.02, "nodal_diameter": 1,
          "shape": [ { "channel": "s1", "amplitude": 1.0, "phase_deg": 0.0 },
                     { "channel": "s2", "amplitude": 0.4, "phase_deg": 178.0 },
                     { "channel": "s3", "amplitude": 0.9, "phase_deg": -60.0 } ] },
        { "frequency_hz": 4.0, "nodal_diameter": null, "shape": [] }
      ]
    }"#;

    #[test]
    fn reads_real_shapes_and_flags_complex_components() {
        let m = parse_identify_modes(MODES, Path::new("modes.json")).unwrap();
        assert_eq!(m.len(), 2);
        assert_eq!(m[0].nodal_diameter, Some(1));
        assert_eq!(m[0].shape[1], ("s2".to_string(), -0.4));
        assert_eq!(m[0].shape[2].1, 0.9);
        assert_eq!(m[0].complex_channels, vec!["s3".to_string()]);
        assert_eq!(m[1].nodal_diameter, None);
        let (v, unmapped) = shape_at_channels(&m[0], &["s2".into(), "s9".into()]);
        assert_eq!(v, vec![Some(-0.4), None]);
        assert_eq!(unmapped, vec!["s1".to_string(), "s3".to_string()]);
    }

    #[test]
    fn errors_name_the_field() {
        let bad = MODES.replace("\"frequency_hz\": 4.0", "\"frequency_hz\": -4.0");
        let e = parse_identify_modes(&bad, Path::new("m.json"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("modes[1].frequency_hz"), "{e}");
        let bad = MODES.replace("identify/v1", "identify/v0");
        let e = parse_identify_modes(&bad, Path::new("m.json"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("schema"), "{e}");
        let e = parse_identify_modes("{ \"modes\": 3 }", Path::new("m.json"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("m.json") && e.contains("line 1"), "{e}");
    }
}
