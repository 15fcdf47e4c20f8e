//! Units written in CSV headers: `a (m/s^2)`, `s1 [g]`, `F (N)`, `v (m/s)`, `acc_m_s2`.
//!
//! A header field is split into a name and a unit text, and the unit text is recognised
//! leniently (case, spaces, `^`, `**`, `²`, `/s/s` and `s-2` spellings all mean the same).
//! Recognised units are converted to SI on reading: g (standard gravity, 9.80665 m/s^2, CGPM
//! 1901), mg, Gal (cm/s^2), mm/s, kN, lbf; time in s, ms, us. Anything else is kept as
//! [`Unit::Other`] with its text and left unscaled.

use super::{STANDARD_GRAVITY_M_S2, Unit};

/// One pound-force in N (exact by definition: 0.45359237 kg x 9.80665 m/s^2).
const POUND_FORCE_N: f64 = 4.448_221_615_260_5;

/// What a unit text denotes: a time unit (for the time column) or a channel unit.
#[derive(Debug, Clone, PartialEq)]
pub enum ParsedUnit {
    /// A time unit; multiply by `to_seconds` to get s.
    Time {
        /// Factor to seconds (1e-3 for ms).
        to_seconds: f64,
    },
    /// A channel unit; multiply by `to_si` to get values in `unit`.
    Channel {
        /// The SI unit the values are stored in.
        unit: Unit,
        /// Factor from the written unit to `unit` (9.80665 for g).
        to_si: f64,
    },
}

/// Recognises a unit text (`m/s2`, `g`, `ms`, ...); unknown text gives [`Unit::Other`].
pub fn parse_unit(text: &str) -> ParsedUnit {
    let key = normalise(text);
    let channel = |unit: Unit, to_si: f64| ParsedUnit::Channel { unit, to_si };
    match key.as_str() {
        "s" | "sec" | "seconds" | "second" => ParsedUnit::Time { to_seconds: 1.0 },
        "ms" | "msec" | "millisecond" | "milliseconds" => ParsedUnit::Time { to_seconds: 1e-3 },
        "us" | "µs" | "μs" | "microseconds" => ParsedUnit::Time { to_seconds: 1e-6 },
        "m/s2" | "ms-2" | "m/s/s" | "mps2" | "m_s2" | "ms2" | "m/sec2" | "m.s-2" | "m*s-2" => {
            channel(Unit::MetersPerSecond2, 1.0)
        }
        "g" | "g0" | "gn" | "g's" => channel(Unit::MetersPerSecond2, STANDARD_GRAVITY_M_S2),
        "mg" => channel(Unit::MetersPerSecond2, 1e-3 * STANDARD_GRAVITY_M_S2),
        "cm/s2" | "gal" => channel(Unit::MetersPerSecond2, 1e-2),
        "mm/s2" => channel(Unit::MetersPerSecond2, 1e-3),
        "m/s" | "ms-1" | "mps" | "m_s" | "m/sec" => channel(Unit::MetersPerSecond, 1.0),
        "mm/s" | "mms-1" => channel(Unit::MetersPerSecond, 1e-3),
        "cm/s" => channel(Unit::MetersPerSecond, 1e-2),
        "n" | "newton" => channel(Unit::Newton, 1.0),
        "kn" => channel(Unit::Newton, 1e3),
        "lbf" => channel(Unit::Newton, POUND_FORCE_N),
        _ => channel(Unit::Other(text.trim().to_string()), 1.0),
    }
}

/// A channel unit identify knows (acceleration, velocity or force) and its factor to SI;
/// `None` for a time unit or one kept as [`Unit::Other`].
pub fn channel_unit(text: &str) -> Option<(Unit, f64)> {
    match parse_unit(text) {
        ParsedUnit::Channel { unit, to_si } if !matches!(unit, Unit::Other(_) | Unit::Unknown) => {
            Some((unit, to_si))
        }
        _ => None,
    }
}

/// Parses a `channel_units` spec, `s1=m/s,s2=m/s2`: `NAME=UNIT` pairs separated by commas.
pub fn parse_channel_units(spec: &str) -> crate::error::Result<Vec<(String, String)>> {
    let mut out: Vec<(String, String)> = Vec::new();
    for entry in spec.split(',').map(str::trim).filter(|e| !e.is_empty()) {
        let Some((name, unit)) = entry.rsplit_once('=') else {
            return Err(crate::error::Error::parameter(
                "channel_units",
                format!("`{entry}`: expected NAME=UNIT, e.g. s1=m/s2"),
            ));
        };
        let (name, unit) = (name.trim(), unit.trim());
        if channel_unit(unit).is_none() {
            return Err(crate::error::Error::parameter(
                "channel_units",
                format!(
                    "`{entry}`: unit `{unit}` is not one identify converts (m/s2, g, mg, Gal, m/s, \
                     mm/s, N, kN, lbf)"
                ),
            ));
        }
        if out.iter().any(|(n, _)| n == name) {
            return Err(crate::error::Error::parameter(
                "channel_units",
                format!("channel `{name}` is given twice"),
            ));
        }
        out.push((name.to_string(), unit.to_string()));
    }
    Ok(out)
}

/// Where the per-channel units given to [`apply_channel_units`] came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum UnitsSource {
    /// The option `channel_units` (possibly merged with the sensor layout's entries).
    Option,
    /// Only the `unit` entries of the sensor layout.
    SensorLayout,
}

impl UnitsSource {
    /// The parameter errors are reported against.
    fn parameter(self) -> &'static str {
        match self {
            Self::Option => "channel_units",
            Self::SensorLayout => "sensors.unit",
        }
    }

    /// How messages name the source; the option is quoted so a front end can spell it.
    fn phrase(self) -> &'static str {
        match self {
            Self::Option => "`channel_units`",
            Self::SensorLayout => "the sensor layout",
        }
    }
}

/// Gives the channels of `recording` the units named in `units` (`(channel, unit text)`):
/// a channel whose header gave no unit is scaled to SI and takes the unit; one whose header
/// gave the same quantity in the same unit is left alone; any other disagreement with the
/// header is an error (the header's unit has already been applied to the samples).
/// `source` says where the units came from; errors are reported against its parameter.
/// Returns notes for the report.
pub fn apply_channel_units(
    recording: &mut super::Recording,
    units: &[(String, String)],
    source: UnitsSource,
) -> crate::error::Result<Vec<String>> {
    let (parameter, origin) = (source.parameter(), source.phrase());
    let mut notes = Vec::new();
    for (name, text) in units {
        let names = recording.channel_names();
        let Some(ch) = recording.channels.iter_mut().find(|c| &c.name == name) else {
            return Err(crate::error::Error::parameter(
                parameter,
                format!("no channel `{name}`; channels are: {}", names.join(", ")),
            ));
        };
        let Some((unit, to_si)) = channel_unit(text) else {
            return Err(crate::error::Error::parameter(
                parameter,
                format!("channel `{name}`: unit `{text}` is not one identify converts"),
            ));
        };
        match &ch.unit {
            Unit::Unknown => {
                if to_si != 1.0 {
                    ch.samples.iter_mut().for_each(|v| *v *= to_si);
                }
                notes.push(format!("channel `{name}`: unit {text} ({origin})"));
                ch.unit = unit;
            }
            header if *header == unit && to_si == 1.0 => {}
            header => {
                return Err(crate::error::Error::parameter(
                    parameter,
                    format!(
                        "channel `{name}`: the header gives {header}, {origin} says {text}; give \
                         the unit in one place only"
                    ),
                ));
            }
        }
    }
    Ok(notes)
}

/// Lower case, no spaces, `²`/`^2`/`**2` as `2`, `/s/s` as `/s2`.
fn normalise(text: &str) -> String {
    let mut s: String = text
        .trim()
        .chars()
        .filter(|c| !c.is_whitespace())
        .flat_map(char::to_lowercase)
        .collect();
    s = s.replace('²', "2").replace("**", "").replace('^', "");
    s = s.replace('·', ".");
    s
}

/// Header unit suffixes written with underscores (`acc_m_s2`), as (suffix, unit text).
/// Only unambiguous spellings: `_s`/`_ms` are time units and only count for time columns.
const SUFFIX_UNITS: [(&str, &str); 11] = [
    ("_m_s2", "m/s2"),
    ("_m_s^2", "m/s2"),
    ("_mps2", "m/s2"),
    ("_ms2", "m/s2"),
    ("_g", "g"),
    ("_mg", "mg"),
    ("_m_s", "m/s"),
    ("_mps", "m/s"),
    ("_mm_s", "mm/s"),
    ("_n", "N"),
    ("_kn", "kN"),
];

/// Time-unit suffixes (`t_ms`, `time_s`).
const TIME_SUFFIXES: [(&str, &str); 3] = [("_s", "s"), ("_ms", "ms"), ("_us", "us")];

/// A header field split into its name and unit text (`None`: no unit written).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct HeaderField {
    /// The column name with the unit removed, e.g. `X-Axis`.
    pub name: String,
    /// The unit text, e.g. `m/s2`.
    pub unit: Option<String>,
}

/// Splits `Time (s)` into `Time` + `s`, `s1 [g]` into `s1` + `g`, `acc_m_s2` into `acc` +
/// `m/s2`. `time_names` are base names of time columns, for which the time-unit suffixes
/// (`_s`, `_ms`, `_us`) are recognised too.
pub fn split_header_field(text: &str, time_names: &[&str]) -> HeaderField {
    let text = text.trim();
    if let Some(close) = text.chars().last().filter(|c| *c == ')' || *c == ']') {
        let open = if close == ')' { '(' } else { '[' };
        if let Some(pos) = text.rfind(open) {
            let name = text[..pos].trim().trim_end_matches(['_', '-', ' ']).trim();
            let unit = text[pos + 1..text.len() - 1].trim();
            if !name.is_empty() && !unit.is_empty() {
                return HeaderField {
                    name: name.to_string(),
                    unit: Some(unit.to_string()),
                };
            }
        }
    }
    // `name in m/s2`, `name / (m/s2)` are rare enough to leave as they are.
    let lower = text.to_ascii_lowercase();
    for (suffix, unit) in TIME_SUFFIXES {
        if let Some(base) = lower.strip_suffix(suffix)
            && time_names.contains(&base)
        {
            return HeaderField {
                name: text[..base.len()].to_string(),
                unit: Some(unit.to_string()),
            };
        }
    }
    for (suffix, unit) in SUFFIX_UNITS {
        if lower.len() > suffix.len() && lower.ends_with(suffix) {
            let base = &text[..text.len() - suffix.len()];
            return HeaderField {
                name: base.to_string(),
                unit: Some(unit.to_string()),
            };
        }
    }
    HeaderField {
        name: text.to_string(),
        unit: None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn channel(text: &str) -> (Unit, f64) {
        match parse_unit(text) {
            ParsedUnit::Channel { unit, to_si } => (unit, to_si),
            ParsedUnit::Time { .. } => panic!("{text} parsed as time"),
        }
    }

    #[test]
    fn acceleration_spellings() {
        for text in ["m/s2", "m/s^2", "m/s²", "M/S**2", "m s^-2", "m/s/s", "ms-2"] {
            assert_eq!(channel(text), (Unit::MetersPerSecond2, 1.0), "{text}");
        }
        assert_eq!(
            channel("g"),
            (Unit::MetersPerSecond2, STANDARD_GRAVITY_M_S2)
        );
        assert_eq!(
            channel("G"),
            (Unit::MetersPerSecond2, STANDARD_GRAVITY_M_S2)
        );
        assert_eq!(channel("mg").1, 1e-3 * STANDARD_GRAVITY_M_S2);
        assert_eq!(channel("Gal"), (Unit::MetersPerSecond2, 0.01));
    }

    #[test]
    fn velocity_force_and_other() {
        assert_eq!(channel("m/s"), (Unit::MetersPerSecond, 1.0));
        assert_eq!(channel("mm/s"), (Unit::MetersPerSecond, 1e-3));
        assert_eq!(channel("N"), (Unit::Newton, 1.0));
        assert_eq!(channel("kN"), (Unit::Newton, 1e3));
        assert_eq!(channel(" V "), (Unit::Other("V".into()), 1.0));
    }

    #[test]
    fn channel_units_parse_apply_and_refuse_conflicts() {
        let u = parse_channel_units("vib_l_vel=mm/s, ref_x_acc=m/s2").unwrap();
        assert_eq!(u[0], ("vib_l_vel".to_string(), "mm/s".to_string()));
        for (bad, needle) in [
            ("s1", "NAME=UNIT"),
            ("s1=furlong", "furlong"),
            ("s1=g,s1=m/s2", "twice"),
        ] {
            let e = parse_channel_units(bad).unwrap_err().to_string();
            assert!(
                e.contains("invalid parameter `channel_units`") && e.contains(needle),
                "{bad}: {e}"
            );
        }
        let mut r = crate::ingest::parse_recording(
            "t,a,b (g)\n0,1,1\n0.1,2,3\n0.2,3,2\n",
            std::path::Path::new("x.csv"),
            &crate::ingest::IngestOptions::default(),
        )
        .unwrap();
        let notes = apply_channel_units(&mut r, &u[..0], UnitsSource::Option).unwrap();
        assert!(notes.is_empty());
        apply_channel_units(&mut r, &[("a".into(), "mm/s".into())], UnitsSource::Option).unwrap();
        assert_eq!(r.channels[0].unit, Unit::MetersPerSecond);
        assert!((r.channels[0].samples[2] - 0.003).abs() < 1e-15);
        let e = apply_channel_units(&mut r, &[("b".into(), "m/s".into())], UnitsSource::Option)
            .unwrap_err()
            .to_string();
        assert!(e.contains("header gives"), "{e}");
        let e = apply_channel_units(&mut r, &[("zz".into(), "m/s".into())], UnitsSource::Option)
            .unwrap_err()
            .to_string();
        assert!(e.contains("channels are: a, b"), "{e}");
    }

    #[test]
    fn time_units() {
        assert_eq!(parse_unit("s"), ParsedUnit::Time { to_seconds: 1.0 });
        assert_eq!(parse_unit("ms"), ParsedUnit::Time { to_seconds: 1e-3 });
        assert_eq!(parse_unit("µs"), ParsedUnit::Time { to_seconds: 1e-6 });
    }

    #[test]
    fn header_fields_split_into_name_and_unit() {
        let t = ["time", "t"];
        let f = |s| split_header_field(s, &t);
        let hf = |n: &str, u: Option<&str>| HeaderField {
            name: n.into(),
            unit: u.map(Into::into),
        };
        assert_eq!(f("Time (s)"), hf("Time", Some("s")));
        assert_eq!(f("Time [s]"), hf("Time", Some("s")));
        assert_eq!(f("X-Axis (m/s2)"), hf("X-Axis", Some("m/s2")));
        assert_eq!(f(" s1 [g] "), hf("s1", Some("g")));
        assert_eq!(f("acc_m_s2"), hf("acc", Some("m/s2")));
        assert_eq!(f("force_N"), hf("force", Some("N")));
        assert_eq!(f("t_ms"), hf("t", Some("ms")));
        assert_eq!(f("time_s"), hf("time", Some("s")));
        // `_s` is a time suffix only for time names; `dof1_s` stays a name.
        assert_eq!(f("dof1_s"), hf("dof1_s", None));
        assert_eq!(f("ref_x_acc"), hf("ref_x_acc", None));
        assert_eq!(f("(m/s2)"), hf("(m/s2)", None));
    }
}
