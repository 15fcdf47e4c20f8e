//! The header row: which column is time, what the channels are called and in which unit.
//!
//! - A time column is recognised by its name without unit, case-insensitive: `time`, `t`,
//!   `timestamp`, `zeit`, ... ([`TIME_NAMES`]); its unit (`Time (s)`, `time (ms)`, `t_ms`)
//!   converts it to s, and none means s. A time-named column with a non-time unit (`T (°C)`)
//!   is an ordinary channel. Only the first time column is used; further ones are ignored
//!   with a warning.
//! - Every other column is a channel named by its header without the unit.
//! - [`IngestOptions::units_override`] sets the unit of every acceleration
//!   channel, i.e. one whose header gives an acceleration unit or no unit at all; velocity,
//!   force and unrecognised units are left alone.
//! - One empty trailing header field (a trailing delimiter) is dropped.

use std::path::Path;

use super::units::{ParsedUnit, parse_unit, split_header_field};
use super::{IngestOptions, STANDARD_GRAVITY_M_S2, Unit, cell};
use crate::error::{Error, Location, OptionHint, Result};

/// Base names (lower case, unit removed) that mark the time column.
pub const TIME_NAMES: [&str; 8] = [
    "time",
    "t",
    "timestamp",
    "time_stamp",
    "zeit",
    "temps",
    "tiempo",
    "seconds",
];

/// What a column holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ColumnRole {
    /// The time axis.
    Time,
    /// The channel with this index in [`ColumnLayout::channels`].
    Channel(usize),
    /// Read (so that it is validated) but not used.
    Ignored,
}

/// The time column.
#[derive(Debug, Clone, PartialEq)]
pub struct TimeColumn {
    /// 0-based column index.
    pub index: usize,
    /// The header text, for messages.
    pub label: String,
    /// Factor from the written unit to s.
    pub to_seconds: f64,
}

/// A channel column.
#[derive(Debug, Clone, PartialEq)]
pub struct ChannelColumn {
    /// 0-based column index.
    pub index: usize,
    /// Name without the unit.
    pub name: String,
    /// Unit the samples are stored in.
    pub unit: Unit,
    /// Factor from the written values to `unit`.
    pub to_si: f64,
    /// The header text, for messages.
    pub label: String,
}

/// The meaning of every column of a file.
#[derive(Debug, Clone, PartialEq)]
pub struct ColumnLayout {
    /// Number of columns a data row must have (a trailing empty field may come on top).
    pub width: usize,
    /// Role of each column.
    pub roles: Vec<ColumnRole>,
    /// Header text of each column.
    pub labels: Vec<String>,
    /// The time column, if there is one.
    pub time: Option<TimeColumn>,
    /// The channels, in file order.
    pub channels: Vec<ChannelColumn>,
    /// Line of the header row (1-based).
    pub line: usize,
    /// Notes about the header for [`super::Recording::warnings`].
    pub warnings: Vec<String>,
}

impl ColumnLayout {
    /// `3 (s2)`: column number and header text, as used in error locations.
    pub fn column_label(&self, index: usize) -> String {
        match self.labels.get(index) {
            Some(label) => format!("{} ({label})", index + 1),
            None => format!("{}", index + 1),
        }
    }
}

/// Decodes a header field: UTF-8, or Latin-1 (Windows exports write `m/s²` as byte 0xB2).
pub fn decode_text(bytes: &[u8]) -> String {
    match std::str::from_utf8(bytes) {
        Ok(s) => s.to_string(),
        Err(_) => bytes.iter().map(|&b| char::from(b)).collect(),
    }
}

/// Interprets the header row `fields` (found on `line` of `source`).
pub fn parse_header(
    fields: &[String],
    line: usize,
    source: &Path,
    options: &IngestOptions,
) -> Result<ColumnLayout> {
    let at = HeaderLine { source, line };
    let labels = header_labels(fields, &at)?;
    let Columns {
        roles,
        time,
        mut channels,
        mut warnings,
    } = classify_columns(&labels, &at)?;
    if let Some(override_unit) = &options.units_override {
        apply_units_override(&mut channels, override_unit, &mut warnings)?;
    }
    check_columns(time.as_ref(), &channels, options, &at)?;
    Ok(ColumnLayout {
        width: labels.len(),
        roles,
        labels,
        time,
        channels,
        line,
        warnings,
    })
}

/// The header row's place in its file, for error locations.
struct HeaderLine<'a> {
    source: &'a Path,
    line: usize,
}

impl HeaderLine<'_> {
    /// The header line, at `column` if given.
    fn at(&self, column: Option<String>) -> Location {
        let loc = Location::file(self.source).line(self.line);
        match column {
            Some(c) => loc.column(c),
            None => loc,
        }
    }
}

/// The trimmed column names of the header `fields` (one empty trailing field dropped);
/// fails unless every column has a printable name and the row is not a row of numbers.
fn header_labels(fields: &[String], header: &HeaderLine<'_>) -> Result<Vec<String>> {
    let mut labels: Vec<String> = fields.iter().map(|f| f.trim().to_string()).collect();
    if labels.len() > 1 && labels.last().is_some_and(String::is_empty) {
        labels.pop();
    }
    if labels.iter().all(String::is_empty) {
        return Err(Error::input(
            header.at(None),
            "the header row is empty: expected column names such as `time,s1,s2`",
        ));
    }
    if labels
        .iter()
        .all(|l| cell::parse_number(l.as_bytes(), false).is_ok())
    {
        return Err(Error::input(
            header.at(None),
            format!(
                "expected a header row with column names, found numbers (`{}`); add a first \
                 line such as `time,s1,s2` (time in s) or `s1,s2`",
                labels.join(",")
            ),
        )
        .with_hints(vec![OptionHint::set(
            "sample_rate_hz",
            "HZ",
            "gives the sample rate of a file without a time column",
        )]));
    }
    if let Some(i) = labels.iter().position(String::is_empty) {
        return Err(Error::input(
            header.at(Some(format!("{}", i + 1))),
            "the header names no column here: every column needs a name",
        ));
    }
    if let Some((i, c)) = labels
        .iter()
        .enumerate()
        .find_map(|(i, l)| l.chars().find(|c| c.is_control()).map(|c| (i, c)))
    {
        return Err(Error::input(
            header.at(Some(format!("{}", i + 1))),
            format!(
                "the column name holds a control character (U+{:04X}{}): column names must be \
                 printable text on one line",
                c as u32,
                if c == '\n' || c == '\r' {
                    ", a line end"
                } else {
                    ""
                }
            ),
        ));
    }
    Ok(labels)
}

/// The columns of a header as [`classify_columns`] sorts them.
struct Columns {
    roles: Vec<ColumnRole>,
    time: Option<TimeColumn>,
    channels: Vec<ChannelColumn>,
    warnings: Vec<String>,
}

/// Sorts the columns named `labels` into the time axis, channels and ignored ones.
fn classify_columns(labels: &[String], header: &HeaderLine<'_>) -> Result<Columns> {
    let mut warnings = Vec::new();
    let mut roles = Vec::with_capacity(labels.len());
    // Channel name -> column index, so that duplicates are found in linear time (10^5
    // columns took 70 s with a search per column).
    let mut seen: std::collections::HashMap<String, usize> =
        std::collections::HashMap::with_capacity(labels.len());
    let mut time: Option<TimeColumn> = None;
    let mut channels: Vec<ChannelColumn> = Vec::new();
    for (index, label) in labels.iter().enumerate() {
        let field = split_header_field(label, &TIME_NAMES);
        let is_time_name = TIME_NAMES.contains(&field.name.to_ascii_lowercase().as_str());
        let unit = field.unit.as_deref().map(parse_unit);
        if is_time_name {
            let to_seconds = match unit {
                None => Some(1.0),
                Some(ParsedUnit::Time { to_seconds }) => Some(to_seconds),
                Some(ParsedUnit::Channel { .. }) => None,
            };
            if let Some(to_seconds) = to_seconds {
                if let Some(first) = &time {
                    warnings.push(format!(
                        "column {} ({label}) ignored: column {} ({}) is already the time axis",
                        index + 1,
                        first.index + 1,
                        first.label
                    ));
                    roles.push(ColumnRole::Ignored);
                } else {
                    time = Some(TimeColumn {
                        index,
                        label: label.clone(),
                        to_seconds,
                    });
                    roles.push(ColumnRole::Time);
                }
                continue;
            }
        }
        let (unit, to_si) = match unit {
            None => (Unit::Unknown, 1.0),
            Some(ParsedUnit::Channel { unit, to_si }) => (unit, to_si),
            // A time unit on a channel (`delay (s)`): not converted.
            Some(ParsedUnit::Time { .. }) => (Unit::Other(field.unit.unwrap_or_default()), 1.0),
        };
        if let Some(previous) = seen.insert(field.name.clone(), index) {
            return Err(Error::input(
                header.at(Some(format!("{} ({label})", index + 1))),
                format!(
                    "duplicate channel name `{}` (also column {}); channel names must be unique",
                    field.name,
                    previous + 1
                ),
            ));
        }
        roles.push(ColumnRole::Channel(channels.len()));
        channels.push(ChannelColumn {
            index,
            name: field.name,
            unit,
            to_si,
            label: label.clone(),
        });
    }
    Ok(Columns {
        roles,
        time,
        channels,
        warnings,
    })
}

/// Fails unless there is a time axis (a column or the sample rate) and enough channels.
fn check_columns(
    time: Option<&TimeColumn>,
    channels: &[ChannelColumn],
    options: &IngestOptions,
    header: &HeaderLine<'_>,
) -> Result<()> {
    if time.is_none() && options.sample_rate_hz.is_none() {
        return Err(Error::input(
            header.at(None),
            format!(
                "no time column (looked for a column named {}, with an optional unit such as \
                 `Time (s)` or `t_ms`) and no sample rate given: add a time column in s",
                TIME_NAMES.join(", ")
            ),
        )
        .with_hints(vec![OptionHint::set(
            "sample_rate_hz",
            "HZ",
            "gives the sample rate instead",
        )]));
    }
    if channels.len() < options.min_channels {
        let names: Vec<&str> = channels.iter().map(|c| c.name.as_str()).collect();
        return Err(Error::input(
            header.at(None),
            format!(
                "found {} channel{} ({}) but this analysis needs at least {}",
                channels.len(),
                if channels.len() == 1 { "" } else { "s" },
                if names.is_empty() {
                    "none besides time".to_string()
                } else {
                    names.join(", ")
                },
                options.min_channels
            ),
        ));
    }
    Ok(())
}

/// Sets the unit of every acceleration (or unit-less) channel to `units_override`.
fn apply_units_override(
    channels: &mut [ChannelColumn],
    override_unit: &Unit,
    warnings: &mut Vec<String>,
) -> Result<()> {
    let (to_si, value) = override_factor(override_unit)?;
    let mut applied = 0;
    for channel in channels.iter_mut() {
        let is_acceleration = matches!(channel.unit, Unit::MetersPerSecond2 | Unit::Unknown);
        if !is_acceleration {
            continue;
        }
        if channel.unit == Unit::MetersPerSecond2 && channel.to_si != to_si {
            warnings.push(format!(
                "channel `{}`: header `{}` overridden by `units_override = {value}`",
                channel.name, channel.label
            ));
        }
        channel.unit = Unit::MetersPerSecond2;
        channel.to_si = to_si;
        applied += 1;
    }
    if applied == 0 {
        warnings.push(format!(
            "`units_override = {value}` applies to no channel: all channels have a \
             non-acceleration unit"
        ));
    }
    Ok(())
}

/// Factor to m/s^2 and spelling of a `units_override` value: [`Unit::MetersPerSecond2`], or
/// g as `Unit::Other("g")` (see [`Unit::parse_override`]).
fn override_factor(unit: &Unit) -> Result<(f64, &'static str)> {
    match unit {
        Unit::MetersPerSecond2 => Ok((1.0, "m/s2")),
        Unit::Other(text) if text.trim().eq_ignore_ascii_case("g") => {
            Ok((STANDARD_GRAVITY_M_S2, "g"))
        }
        other => Err(Error::parameter(
            "units_override",
            format!("expected g or m/s2, got `{other}`"),
        )),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn header(text: &str, options: &IngestOptions) -> Result<ColumnLayout> {
        let fields: Vec<String> = text.split(',').map(String::from).collect();
        parse_header(&fields, 1, Path::new("run.csv"), options)
    }

    fn ok(text: &str) -> ColumnLayout {
        header(text, &IngestOptions::default()).unwrap()
    }

    #[test]
    fn time_column_names_and_units() {
        for (text, to_s) in [
            ("time,s1", 1.0),
            ("t,s1", 1.0),
            ("Time (s),s1", 1.0),
            ("time_s,s1", 1.0),
            ("Time [s],s1", 1.0),
            ("TIMESTAMP,s1", 1.0),
            ("time (ms),s1", 1e-3),
            ("t_ms,s1", 1e-3),
        ] {
            let layout = ok(text);
            let time = layout.time.expect(text);
            assert_eq!((time.index, time.to_seconds), (0, to_s), "{text}");
            assert_eq!(layout.channels.len(), 1);
            assert_eq!(layout.channels[0].name, "s1");
        }
        // Time need not be first.
        let layout = ok("s1,time,s2");
        assert_eq!(layout.time.unwrap().index, 1);
        assert_eq!(
            layout.roles,
            vec![
                ColumnRole::Channel(0),
                ColumnRole::Time,
                ColumnRole::Channel(1)
            ]
        );
    }

    #[test]
    fn temperature_named_t_is_a_channel() {
        let layout = ok("time,T (°C),s1");
        assert_eq!(layout.time.unwrap().index, 0);
        assert_eq!(layout.channels[0].name, "T");
        assert_eq!(layout.channels[0].unit, Unit::Other("°C".into()));
    }

    #[test]
    fn units_are_stripped_and_converted() {
        let layout = ok("Time (s),X-Axis (m/s2),ay [g],F (N),v (m/s),raw");
        let got: Vec<(&str, Unit, f64)> = layout
            .channels
            .iter()
            .map(|c| (c.name.as_str(), c.unit.clone(), c.to_si))
            .collect();
        assert_eq!(
            got,
            vec![
                ("X-Axis", Unit::MetersPerSecond2, 1.0),
                ("ay", Unit::MetersPerSecond2, STANDARD_GRAVITY_M_S2),
                ("F", Unit::Newton, 1.0),
                ("v", Unit::MetersPerSecond, 1.0),
                ("raw", Unit::Unknown, 1.0),
            ]
        );
    }

    #[test]
    fn units_override_applies_to_acceleration_and_unitless_channels() {
        let options = IngestOptions {
            units_override: Some(Unit::g()),
            ..IngestOptions::default()
        };
        let layout = header("time,s1,s2 (m/s2),F (N)", &options).unwrap();
        let units: Vec<(Unit, f64)> = layout
            .channels
            .iter()
            .map(|c| (c.unit.clone(), c.to_si))
            .collect();
        assert_eq!(
            units,
            vec![
                (Unit::MetersPerSecond2, STANDARD_GRAVITY_M_S2),
                (Unit::MetersPerSecond2, STANDARD_GRAVITY_M_S2),
                (Unit::Newton, 1.0)
            ]
        );
        assert!(layout.warnings[0].contains("overridden by `units_override = g`"));

        let options = IngestOptions {
            units_override: Some(Unit::Newton),
            ..IngestOptions::default()
        };
        let err = header("time,s1", &options).unwrap_err();
        assert!(err.to_string().contains("`units_override`"), "{err}");
    }

    #[test]
    fn trailing_empty_header_field_is_dropped() {
        let layout = ok("time,a,b,");
        assert_eq!(layout.width, 3);
        assert_eq!(layout.channels.len(), 2);
    }

    #[test]
    fn header_errors_name_line_and_column() {
        let d = IngestOptions::default();
        let err = header("0.0,1.5,2", &d).unwrap_err().to_string();
        assert!(
            err.starts_with("run.csv, line 1:") && err.contains("expected a header row"),
            "{err}"
        );
        let err = header("time,,s2", &d).unwrap_err().to_string();
        assert!(err.contains("line 1, column 2:"), "{err}");
        let err = header("time,s1,s1", &d).unwrap_err().to_string();
        assert!(
            err.contains("column 3 (s1)") && err.contains("duplicate channel name `s1`"),
            "{err}"
        );
        let err = header("s1,s2", &d).unwrap_err().to_string();
        assert!(
            err.contains("`sample_rate_hz = HZ` gives the sample rate instead"),
            "{err}"
        );
        let err = header(",", &d).unwrap_err().to_string();
        assert!(err.contains("header row is empty"), "{err}");
    }

    #[test]
    fn no_time_column_with_sample_rate_and_channel_minimum() {
        let options = IngestOptions {
            sample_rate_hz: Some(128.0),
            min_channels: 2,
            ..IngestOptions::default()
        };
        let layout = header("s1,s2", &options).unwrap();
        assert!(layout.time.is_none());
        let err = header("time,s1", &options).unwrap_err().to_string();
        assert!(
            err.contains("found 1 channel (s1) but this analysis needs at least 2"),
            "{err}"
        );
    }

    #[test]
    fn second_time_column_is_ignored_with_a_warning() {
        let layout = ok("time,timestamp,s1");
        assert_eq!(layout.roles[1], ColumnRole::Ignored);
        assert!(layout.warnings[0].contains("column 2 (timestamp) ignored"));
    }

    #[test]
    fn latin1_header_is_decoded() {
        assert_eq!(decode_text(b"a (m/s\xB2)"), "a (m/s²)");
        assert_eq!(decode_text("a (m/s²)".as_bytes()), "a (m/s²)");
    }
}
