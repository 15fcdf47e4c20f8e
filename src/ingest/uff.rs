//! Reading time records from Universal File Format files: dataset 58 ("function at nodal
//! DOF"), ASCII and binary (58b), one dataset per channel, as data acquisition systems export
//! them. Other datasets (151 header, 164 units, 15 nodes, 55 shapes, ...) are skipped.
//!
//! Layout of a dataset 58 (University of Cincinnati SDRL description,
//! <https://www.ceas3.uc.edu/sdrluff/>): a line `    -1`, the number `    58` (with `b` and
//! the binary parameters for 58b), five ID lines, record 6 (function type, response entity,
//! node and direction), record 7 (ordinate data type 2/4 real single/double, 5/6 complex,
//! number of points, 1 for even abscissa spacing, first abscissa value, increment), records
//! 8-11 (abscissa, ordinate, denominator and z-axis data characteristics with the unit label),
//! then the values (`6E13.5` single, `4E20.12` double; pairs of abscissa and ordinate when the
//! spacing is uneven; for 58b `n_bytes` of IEEE values after the eleven ASCII lines) and
//! `    -1`.
//!
//! What becomes of it: every time response (function type 1) is a channel; its name is the
//! first ID line when that names something (not `NONE`), else `<node><direction>` (`12+Z`);
//! its unit the ordinate's unit label (`m/s^2`, `g`, `mm/s`, `N`, as in CSV headers,
//! converted to SI), or, without a label, the ordinate's specific data type (12
//! acceleration, 11 velocity, 8 displacement, 13 or 9 force) in SI. All channels must share
//! the sample increment, the number of points and the start; uneven abscissas must be
//! uniform to the same 1 % as CSV time stamps.

use std::path::Path;

use crate::error::{Error, Location, Result};

use super::units::{ParsedUnit, parse_unit};
use super::{Channel, IngestOptions, Recording, TimingReport, Unit};

/// Whether `path` looks like a Universal File: extension `.uff`, `.unv` or `.uf`, or a first
/// non-blank line `-1`.
pub fn looks_like_uff(path: &Path) -> bool {
    let by_extension = path
        .extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| matches!(e.to_ascii_lowercase().as_str(), "uff" | "unv" | "uf"));
    by_extension || {
        use std::io::Read;
        let mut head = [0u8; 256];
        std::fs::File::open(path)
            .and_then(|mut f| f.read(&mut head))
            .map(|n| {
                String::from_utf8_lossy(&head[..n])
                    .lines()
                    .find(|l| !l.trim().is_empty())
                    .is_some_and(|l| l.trim() == "-1")
            })
            .unwrap_or(false)
    }
}

/// Reads a Universal File's time records into a [`Recording`].
pub fn read_uff_recording(path: &Path, options: &IngestOptions) -> Result<Recording> {
    let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
    parse_uff_recording(&bytes, path, options)
}

/// One time response read from a dataset 58.
#[derive(Debug, Clone)]
struct TimeRecord {
    name: String,
    unit: Unit,
    start_s: f64,
    step_s: f64,
    values: Vec<f64>,
    line: usize,
}

/// A cursor over the file's lines that also hands out raw bytes (for 58b).
struct Cursor<'a> {
    bytes: &'a [u8],
    pos: usize,
    line: usize,
}

impl<'a> Cursor<'a> {
    /// The next line without its line end, and its 1-based number.
    fn next_line(&mut self) -> Option<(&'a str, usize)> {
        if self.pos >= self.bytes.len() {
            return None;
        }
        let rest = &self.bytes[self.pos..];
        let end = rest.iter().position(|&b| b == b'\n').unwrap_or(rest.len());
        let raw = &rest[..end];
        self.pos += (end + 1).min(rest.len());
        self.line += 1;
        let raw = raw.strip_suffix(b"\r").unwrap_or(raw);
        Some((std::str::from_utf8(raw).unwrap_or(""), self.line))
    }

    fn take_bytes(&mut self, n: usize) -> Option<&'a [u8]> {
        let out = self.bytes.get(self.pos..self.pos + n)?;
        self.line += out.iter().filter(|&&b| b == b'\n').count();
        self.pos += n;
        Some(out)
    }
}

fn field(line: &str, start: usize, width: usize) -> &str {
    let end = (start + width).min(line.len());
    line.get(start.min(end)..end).unwrap_or("").trim()
}

/// Parses a Universal File's time records; `source` names it in messages.
pub fn parse_uff_recording(
    bytes: &[u8],
    source: &Path,
    options: &IngestOptions,
) -> Result<Recording> {
    options.validate()?;
    let mut cursor = Cursor {
        bytes,
        pos: 0,
        line: 0,
    };
    let mut records = Vec::new();
    let mut warnings = Vec::new();
    let err = |line: usize, msg: String| Error::input(Location::file(source).line(line), msg);
    while let Some((text, line)) = cursor.next_line() {
        if text.trim() != "-1" {
            continue;
        }
        let Some((head, head_line)) = cursor.next_line() else {
            break;
        };
        let number = field(head, 0, 6);
        let binary = head.get(6..7).is_some_and(|c| c.eq_ignore_ascii_case("b"));
        match number {
            "58" => {
                if let Some(r) =
                    read_58(&mut cursor, head, head_line, binary, source, &mut warnings)?
                {
                    records.push(r);
                }
            }
            "" => {
                return Err(err(
                    head_line,
                    "a dataset number was expected after `-1`".to_string(),
                ));
            }
            _ => skip_dataset(&mut cursor),
        }
        let _ = line;
    }
    if records.is_empty() {
        return Err(Error::input(
            Location::file(source),
            "no time response (dataset 58, function type 1) in this Universal File",
        ));
    }
    assemble_recording(records, source, options, warnings)
}

/// Skips to the line `-1` that ends the current dataset.
fn skip_dataset(cursor: &mut Cursor<'_>) {
    while let Some((text, _)) = cursor.next_line() {
        if text.trim() == "-1" {
            break;
        }
    }
}

/// The header values of a dataset 58 that matter here.
struct Header58 {
    function_type: i64,
    name: String,
    ordinate_type: i64,
    points: usize,
    even: bool,
    start: f64,
    step: f64,
    unit: Unit,
    to_si: f64,
}

fn parse_int(text: &str, what: &str, line: usize, source: &Path) -> Result<i64> {
    text.parse().map_err(|_| {
        Error::input(
            Location::file(source).line(line),
            format!("dataset 58: {what} must be an integer, found `{text}`"),
        )
    })
}

fn parse_real(text: &str, what: &str, line: usize, source: &Path) -> Result<f64> {
    let t = text.replace(['D', 'd'], "E");
    t.parse().map_err(|_| {
        Error::input(
            Location::file(source).line(line),
            format!("dataset 58: {what} must be a number, found `{text}`"),
        )
    })
}

/// The unit of a channel from the ordinate's unit label, or its specific data type.
fn ordinate_unit(label: &str, spec: i64) -> (Unit, f64) {
    let label = label.trim();
    if !label.is_empty()
        && !label.eq_ignore_ascii_case("none")
        && let ParsedUnit::Channel { unit, to_si } = parse_unit(label)
        && !matches!(unit, Unit::Other(_))
    {
        return (unit, to_si);
    }
    match spec {
        12 => (Unit::MetersPerSecond2, 1.0),
        11 => (Unit::MetersPerSecond, 1.0),
        9 | 13 => (Unit::Newton, 1.0),
        8 => (Unit::Other("m".to_string()), 1.0),
        _ if label.is_empty() || label.eq_ignore_ascii_case("none") => (Unit::Unknown, 1.0),
        _ => (Unit::Other(label.to_string()), 1.0),
    }
}

fn read_header_58(lines: &[(&str, usize)], source: &Path) -> Result<Header58> {
    let id1 = lines[0].0.trim();
    let (rec6, l6) = lines[5];
    let (rec7, l7) = lines[6];
    let (rec9, _) = lines[8];
    let function_type = parse_int(
        field(rec6, 0, 5),
        "the function type (record 6, field 1)",
        l6,
        source,
    )?;
    let entity = field(rec6, 30, 11);
    let node = field(rec6, 41, 10);
    let dir = field(rec6, 51, 4);
    let direction = match dir.parse::<i64>() {
        Ok(d) if (1..=6).contains(&d.abs()) => {
            let axis = ["X", "Y", "Z", "RX", "RY", "RZ"][(d.unsigned_abs() - 1) as usize];
            format!("{}{axis}", if d < 0 { "-" } else { "+" })
        }
        _ => String::new(),
    };
    let name = if !id1.is_empty() && !id1.eq_ignore_ascii_case("none") {
        id1.to_string()
    } else if !entity.is_empty() && !entity.eq_ignore_ascii_case("none") {
        format!("{entity}:{node}{direction}")
    } else {
        format!("{node}{direction}")
    };
    let ordinate_type = parse_int(
        field(rec7, 0, 10),
        "the ordinate data type (record 7)",
        l7,
        source,
    )?;
    let points = parse_int(
        field(rec7, 10, 10),
        "the number of points (record 7)",
        l7,
        source,
    )?;
    let spacing = parse_int(
        field(rec7, 20, 10),
        "the abscissa spacing (record 7)",
        l7,
        source,
    )?;
    let start = parse_real(
        field(rec7, 30, 13),
        "the abscissa minimum (record 7)",
        l7,
        source,
    )?;
    let step = parse_real(
        field(rec7, 43, 13),
        "the abscissa increment (record 7)",
        l7,
        source,
    )?;
    let spec = field(rec9, 0, 10).parse::<i64>().unwrap_or(0);
    let label = field(rec9, 46, 21);
    let (unit, to_si) = ordinate_unit(label, spec);
    if points < 0 {
        return Err(Error::input(
            Location::file(source).line(l7),
            format!("dataset 58: negative number of points {points}"),
        ));
    }
    Ok(Header58 {
        function_type,
        name,
        ordinate_type,
        points: points as usize,
        even: spacing == 1,
        start,
        step,
        unit,
        to_si,
    })
}

/// Reads the rest of a dataset 58 (after its number line); `None` for a function that is not
/// a time response (skipped with a warning).
fn read_58(
    cursor: &mut Cursor<'_>,
    head: &str,
    head_line: usize,
    binary: bool,
    source: &Path,
    warnings: &mut Vec<String>,
) -> Result<Option<TimeRecord>> {
    let err = |line: usize, msg: String| Error::input(Location::file(source).line(line), msg);
    let mut lines = Vec::with_capacity(11);
    for _ in 0..11 {
        let (t, l) = cursor.next_line().ok_or_else(|| {
            err(
                head_line,
                "dataset 58 ends before its 11 header records".to_string(),
            )
        })?;
        lines.push((t, l));
    }
    let h = read_header_58(&lines, source)?;
    let data_line = lines[10].1 + 1;
    if h.function_type != 1 {
        warnings.push(format!(
            "{}, line {head_line}: dataset 58 `{}` is function type {} (not a time response); skipped",
            source.display(),
            h.name,
            h.function_type
        ));
        skip_dataset(cursor);
        return Ok(None);
    }
    let double = double_precision(&h, lines[6].1, source)?;
    let per_point = if h.even { 1 } else { 2 };
    let values: Vec<f64> = if binary {
        let layout = BinaryLayout {
            head,
            double,
            data_line,
        };
        read_binary_values(cursor, &h, &layout, source)?
    } else {
        read_ascii_values(cursor, double, h.even, &h.name, source)?
    };
    let want = h.points * per_point;
    if values.len() < want {
        return Err(err(
            data_line,
            format!(
                "dataset 58 `{}`: {} values for {} points (record 7)",
                h.name,
                values.len(),
                h.points
            ),
        ));
    }
    let (start_s, step_s, ys) = if h.even {
        (h.start, h.step, values[..h.points].to_vec())
    } else {
        uneven_to_uniform(&values[..want], &h.name, data_line, source)?
    };
    if !(step_s.is_finite() && step_s > 0.0) {
        return Err(err(
            lines[6].1,
            format!(
                "dataset 58 `{}`: the abscissa increment must be positive, got {step_s}",
                h.name
            ),
        ));
    }
    Ok(Some(TimeRecord {
        name: h.name,
        unit: h.unit,
        start_s,
        step_s,
        values: ys.iter().map(|v| v * h.to_si).collect(),
        line: head_line,
    }))
}

/// Whether the ordinates of dataset 58 `h` are double precision (type 4) or single (2);
/// complex ones are refused. `line` is record 7's.
fn double_precision(h: &Header58, line: usize, source: &Path) -> Result<bool> {
    let at = Location::file(source).line(line);
    match h.ordinate_type {
        2 => Ok(false),
        4 => Ok(true),
        5 | 6 => Err(Error::input(
            at,
            format!(
                "dataset 58 `{}`: complex ordinates; a time response must be real",
                h.name
            ),
        )),
        other => Err(Error::input(
            at,
            format!(
                "dataset 58 `{}`: ordinate data type {other}; expected 2 or 4 (real)",
                h.name
            ),
        )),
    }
}

/// How the data of a dataset 58b are stored: its number line `head` (byte order, byte
/// count), the precision, and the line the data start on.
struct BinaryLayout<'a> {
    head: &'a str,
    double: bool,
    data_line: usize,
}

/// The binary values of dataset 58b `h`; skips to the end of the dataset.
fn read_binary_values(
    cursor: &mut Cursor<'_>,
    h: &Header58,
    layout: &BinaryLayout<'_>,
    source: &Path,
) -> Result<Vec<f64>> {
    let &BinaryLayout {
        head,
        double,
        data_line,
    } = layout;
    let per_point = if h.even { 1 } else { 2 };
    let width = if double { 8 } else { 4 };
    let fields: Vec<i64> = [(7, 6), (13, 6), (19, 12), (31, 12)]
        .iter()
        .map(|&(s, w)| field(head, s, w).parse().unwrap_or(0))
        .collect();
    let little = fields[0] != 2;
    let n_bytes = if fields[3] > 0 {
        fields[3] as usize
    } else {
        h.points * per_point * width
    };
    let raw = cursor.take_bytes(n_bytes).ok_or_else(|| {
        Error::input(
            Location::file(source).line(data_line),
            format!(
                "dataset 58b `{}`: the file ends inside its {n_bytes} bytes of data",
                h.name
            ),
        )
    })?;
    let v: Vec<f64> = raw
        .chunks_exact(width)
        .map(|c| match (double, little) {
            (true, true) => f64::from_le_bytes(c.try_into().unwrap_or([0; 8])),
            (true, false) => f64::from_be_bytes(c.try_into().unwrap_or([0; 8])),
            (false, true) => f64::from(f32::from_le_bytes(c.try_into().unwrap_or([0; 4]))),
            (false, false) => f64::from(f32::from_be_bytes(c.try_into().unwrap_or([0; 4]))),
        })
        .collect();
    skip_dataset(cursor);
    Ok(v)
}

/// The values of an ASCII dataset up to its closing `-1`: fixed fields (13 or 20 characters
/// wide; the abscissa of uneven data in 13), or whitespace-separated when the writer did not
/// keep the widths.
fn read_ascii_values(
    cursor: &mut Cursor<'_>,
    double: bool,
    even: bool,
    name: &str,
    source: &Path,
) -> Result<Vec<f64>> {
    let mut values = Vec::new();
    while let Some((text, line)) = cursor.next_line() {
        if text.trim() == "-1" {
            return Ok(values);
        }
        let widths: Vec<usize> = match (double, even) {
            (false, _) => vec![13; 6],
            (true, true) => vec![20; 4],
            (true, false) => vec![13, 20, 13, 20],
        };
        let mut at = 0;
        let mut fixed_ok = true;
        let mut got = Vec::new();
        for w in widths {
            let f = field(text, at, w);
            at += w;
            if f.is_empty() {
                continue;
            }
            match f.replace(['D', 'd'], "E").parse::<f64>() {
                Ok(v) => got.push(v),
                Err(_) => {
                    fixed_ok = false;
                    break;
                }
            }
        }
        if !fixed_ok {
            got.clear();
            for tok in text.split_whitespace() {
                got.push(tok.replace(['D', 'd'], "E").parse::<f64>().map_err(|_| {
                    Error::input(
                        Location::file(source).line(line),
                        format!("dataset 58 `{name}`: `{tok}` is not a number"),
                    )
                })?);
            }
        }
        values.extend(got);
    }
    Err(Error::input(
        Location::file(source),
        format!("dataset 58 `{name}` is not closed by a line `-1`"),
    ))
}

/// Abscissa-ordinate pairs onto (start, step, values), if the abscissa is uniform.
fn uneven_to_uniform(
    pairs: &[f64],
    name: &str,
    line: usize,
    source: &Path,
) -> Result<(f64, f64, Vec<f64>)> {
    let xs: Vec<f64> = pairs.iter().step_by(2).copied().collect();
    let ys: Vec<f64> = pairs.iter().skip(1).step_by(2).copied().collect();
    if xs.len() < 2 {
        return Err(Error::input(
            Location::file(source).line(line),
            format!("dataset 58 `{name}`: fewer than two points"),
        ));
    }
    let step = (xs[xs.len() - 1] - xs[0]) / (xs.len() - 1) as f64;
    for (k, w) in xs.windows(2).enumerate() {
        if ((w[1] - w[0]) - step).abs() > 0.01 * step.abs() {
            return Err(Error::input(
                Location::file(source).line(line),
                format!(
                    "dataset 58 `{name}`: uneven abscissa, step {} at point {} against {step} on average; identify needs a uniform time axis",
                    w[1] - w[0],
                    k + 1
                ),
            ));
        }
    }
    Ok((xs[0], step, ys))
}

/// Checks the records against each other and builds the recording.
fn assemble_recording(
    records: Vec<TimeRecord>,
    source: &Path,
    options: &IngestOptions,
    mut warnings: Vec<String>,
) -> Result<Recording> {
    let first = records[0].clone();
    for r in &records[1..] {
        let same_step = (r.step_s / first.step_s - 1.0).abs() < 1e-6;
        if !same_step
            || r.values.len() != first.values.len()
            || (r.start_s - first.start_s).abs() > 0.5 * first.step_s
        {
            return Err(Error::input(
                Location::file(source).line(r.line),
                format!(
                    "dataset 58 `{}`: {} points from {} s every {} s, but `{}` has {} points from {} s every {} s; all channels must share one time axis",
                    r.name,
                    r.values.len(),
                    r.start_s,
                    r.step_s,
                    first.name,
                    first.values.len(),
                    first.start_s,
                    first.step_s
                ),
            ));
        }
    }
    let mut names: Vec<String> = Vec::new();
    for r in &records {
        let mut n = r.name.clone();
        let mut k = 2;
        while names.contains(&n) {
            n = format!("{}_{k}", r.name);
            k += 1;
        }
        names.push(n);
    }
    if records.len() < options.min_channels {
        return Err(Error::input(
            Location::file(source),
            format!(
                "{} time response(s); at least {} channels are needed",
                records.len(),
                options.min_channels
            ),
        ));
    }
    let mut fs = 1.0 / first.step_s;
    if let Some(given) = options.sample_rate_hz {
        warnings.push(format!(
            "`sample_rate_hz = {given}` overrides the files' increment ({fs} Hz)"
        ));
        fs = given;
    }
    // `units_override` (g or m/s2) gives the unit of channels whose dataset names none.
    let channels: Vec<Channel> = records
        .into_iter()
        .zip(names)
        .map(|(r, name)| {
            let (unit, samples) = match (&options.units_override, &r.unit) {
                (Some(Unit::Other(g)), Unit::Unknown) if g.eq_ignore_ascii_case("g") => (
                    Unit::MetersPerSecond2,
                    r.values
                        .iter()
                        .map(|v| v * super::STANDARD_GRAVITY_M_S2)
                        .collect(),
                ),
                (Some(Unit::MetersPerSecond2), Unit::Unknown) => (Unit::MetersPerSecond2, r.values),
                _ => (r.unit, r.values),
            };
            Channel {
                name,
                unit,
                samples,
            }
        })
        .collect();
    if let Some(w) = super::checks::short_record_warning(
        channels[0].samples.len() as f64 / fs,
        options.lowest_frequency_hz,
    ) {
        warnings.push(w);
    }
    Ok(Recording {
        source: source.to_path_buf(),
        sample_rate_hz: fs,
        start_time_s: first.start_s,
        channels,
        timing: TimingReport {
            from_time_column: true,
            ..TimingReport::uniform(fs)
        },
        warnings,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `text` read as the file `name` with the default options.
    fn parse_default(text: &[u8], name: &str) -> Result<Recording> {
        parse_uff_recording(text, Path::new(name), &IngestOptions::default())
    }

    fn ds58(name: &str, node: i64, values: &[f64], step: f64, unit: &str, spec: i64) -> String {
        let mut s = String::new();
        s.push_str("    -1\n    58\n");
        s.push_str(&format!("{name:<80}\nNONE\nNONE\nNONE\nNONE\n"));
        s.push_str(&format!(
            "{:>5}{:>10}{:>5}{:>10} {:<10}{:>10}{:>4} {:<10}{:>10}{:>4}\n",
            1, 0, 0, 0, "NONE", node, 3, "NONE", 0, 0
        ));
        s.push_str(&format!(
            "{:>10}{:>10}{:>10}{:>13.5E}{:>13.5E}{:>13.5E}\n",
            2,
            values.len(),
            1,
            0.0,
            step,
            0.0
        ));
        s.push_str(&format!(
            "{:>10}{:>5}{:>5}{:>5} {:<20} {:<20}\n",
            17, 0, 0, 0, "Time", "s"
        ));
        s.push_str(&format!(
            "{:>10}{:>5}{:>5}{:>5} {:<20} {:<20}\n",
            spec, 1, 0, 0, "Acceleration", unit
        ));
        s.push_str(&format!(
            "{:>10}{:>5}{:>5}{:>5} {:<20} {:<20}\n",
            0, 0, 0, 0, "NONE", "NONE"
        ));
        s.push_str(&format!(
            "{:>10}{:>5}{:>5}{:>5} {:<20} {:<20}\n",
            0, 0, 0, 0, "NONE", "NONE"
        ));
        for chunk in values.chunks(6) {
            for v in chunk {
                s.push_str(&crate::report::uff::fortran_e(*v, 13, 5));
            }
            s.push('\n');
        }
        s.push_str("    -1\n");
        s
    }

    #[test]
    fn reads_ascii_dataset_58_channels_with_units() {
        let a: Vec<f64> = (0..20).map(|k| (0.3 * k as f64).sin()).collect();
        let b: Vec<f64> = (0..20).map(|k| (0.2 * k as f64).cos()).collect();
        let text = format!(
            "    -1\n   151\nheader\n    -1\n{}{}",
            ds58("s1", 1, &a, 0.01, "m/s^2", 12),
            ds58("NONE", 7, &b, 0.01, "g", 12)
        );
        let r = parse_default(text.as_bytes(), "run.uff").unwrap();
        assert_eq!(r.channel_names(), ["s1", "7+Z"]);
        assert!((r.sample_rate_hz - 100.0).abs() < 1e-9);
        assert_eq!(r.len(), 20);
        assert!((r.channels[0].samples[3] - a[3]).abs() < 1e-5);
        assert!((r.channels[1].samples[3] - 9.80665 * b[3]).abs() < 1e-4);
        assert_eq!(r.channels[1].unit, Unit::MetersPerSecond2);
    }

    #[test]
    fn mismatched_channels_and_missing_data_are_errors_naming_the_line() {
        let a = vec![1.0; 12];
        let text = format!(
            "{}{}",
            ds58("s1", 1, &a, 0.01, "m/s^2", 12),
            ds58("s2", 2, &a, 0.02, "m/s^2", 12)
        );
        let e = parse_default(text.as_bytes(), "x.uff").unwrap_err();
        let msg = e.to_string();
        assert!(
            msg.contains("x.uff") && msg.contains("line") && msg.contains("one time axis"),
            "{msg}"
        );
        assert_eq!(e.exit_code(), 2);
        let e = parse_default(b"    -1\n    15\n    -1\n", "y.uff").unwrap_err();
        assert!(e.to_string().contains("no time response"), "{e}");
        let whole = ds58("s1", 1, &a, 0.01, "m/s^2", 12);
        let truncated = &whole[..whole.len() - 7];
        let e = parse_default(truncated.as_bytes(), "z.uff").unwrap_err();
        assert!(e.to_string().contains("not closed"), "{e}");
    }
}
