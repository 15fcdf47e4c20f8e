//! The ride sequence: prescribed lift psi(t) and spin phi(t) as data.
//!
//! Each axis is given by its angular acceleration, either as piecewise-constant steps (like the
//! paper's section 2) or as a table of values interpolated linearly, plus the initial angle and
//! rate. The acceleration is therefore piecewise linear, the angle piecewise cubic, and
//! [`RideSequence`] evaluates psi, psid, psidd, phi, phid, phidd exactly (up to round-off) at any
//! time. The knots of both axes split the ride into *segments* inside which the prescribed
//! motion is a polynomial; integrators restart at every segment boundary, so they never step
//! across a discontinuity of the acceleration (or of its slope).
//!
//! ```toml
//! name = "paper"
//! description = "..."
//! duration_s = 180.0
//!
//! [spin]                      # phi: wheel spin
//! initial_angle_rad = 0.0     # optional, default 0
//! initial_rate_rad_s = 0.0    # optional, default 0
//! steps = [                   # acceleration outside the steps is 0
//!     { start_s = 0.0, end_s = 25.0, acceleration_rad_s2 = 0.062 },
//! ]
//!
//! [lift]                      # psi: arm lift
//! # instead of steps: a table, linear between points, 0 outside its time range
//! table = { time_s = [25.0, 26.0, 27.0], acceleration_rad_s2 = [0.0, 0.04, 0.0] }
//! ```
//!
//! The shipped sequences are `models/ride/paper.toml` (exactly as printed: the lowering leaves
//! psi at -0.03 rad, see `ERRATA.md`) and `models/ride/consistent.toml` (lowering at
//! -/+11/750 rad/s^2 so that psi returns to 0); both are compiled in and available by name.

use std::path::Path;

use serde::{Deserialize, Serialize};

use super::params::{key_line, line_of_offset};
use crate::error::{Error, Location, Result};

/// `models/ride/paper.toml`: the sequence exactly as printed in the paper.
pub const PAPER_SEQUENCE_TOML: &str = include_str!("../../models/ride/paper.toml");
/// `models/ride/consistent.toml`: the paper's sequence with a lowering that returns to psi = 0.
pub const CONSISTENT_SEQUENCE_TOML: &str = include_str!("../../models/ride/consistent.toml");

/// Largest angular rate a sequence may reach, rad/s (the Enterprise spins at 1.55 rad/s; 10
/// rad/s is 95 rpm).
pub const MAX_RATE_RAD_S: f64 = 10.0;
/// Largest angular acceleration a sequence may prescribe, rad/s^2 (the Enterprise's are 0.062
/// and 0.02).
pub const MAX_ACCELERATION_RAD_S2: f64 = 10.0;
/// Longest ride, s.
pub const MAX_DURATION_S: f64 = 3600.0;
/// Largest lift angle, rad (the arm turns less than half a turn either way).
pub const MAX_LIFT_RAD: f64 = std::f64::consts::PI;
/// Largest initial spin angle, rad.
pub const MAX_SPIN_ANGLE_RAD: f64 = 1.0e4;

/// Knots closer than this (s) are merged into one segment boundary.
const KNOT_MERGE_S: f64 = 1e-9;

/// Prescribed motion of the lifting arm (psi) and the wheel (phi) at one instant, rad, rad/s,
/// rad/s^2.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct Drive {
    /// Lift angle psi, rad.
    pub psi: f64,
    /// Lift rate, rad/s.
    pub psi_dot: f64,
    /// Lift acceleration, rad/s^2.
    pub psi_ddot: f64,
    /// Spin angle phi, rad.
    pub phi: f64,
    /// Spin rate, rad/s.
    pub phi_dot: f64,
    /// Spin acceleration, rad/s^2.
    pub phi_ddot: f64,
}

/// One piecewise-constant acceleration step on `[start_s, end_s]`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AccelerationStep {
    /// Start time, s.
    pub start_s: f64,
    /// End time, s (greater than `start_s`).
    pub end_s: f64,
    /// Angular acceleration during the step, rad/s^2.
    pub acceleration_rad_s2: f64,
}

/// Tabulated angular acceleration, linear between points and zero outside the table.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AccelerationTable {
    /// Strictly increasing times, s.
    pub time_s: Vec<f64>,
    /// Angular acceleration at each time, rad/s^2.
    pub acceleration_rad_s2: Vec<f64>,
}

/// The description of one axis as written in the file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AxisSpec {
    /// Angle at t = 0, rad.
    #[serde(default)]
    pub initial_angle_rad: f64,
    /// Rate at t = 0, rad/s.
    #[serde(default)]
    pub initial_rate_rad_s: f64,
    /// Piecewise-constant acceleration steps (exclusive with `table`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub steps: Option<Vec<AccelerationStep>>,
    /// Tabulated acceleration (exclusive with `steps`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub table: Option<AccelerationTable>,
}

/// A ride sequence as written in the file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SequenceSpec {
    /// Short name (`paper`, `consistent`, ...), used in reports.
    pub name: String,
    /// One line saying what the sequence is.
    #[serde(default)]
    pub description: String,
    /// Length of the ride, s; the sequence is defined on `[0, duration_s]`.
    pub duration_s: f64,
    /// Wheel spin phi.
    pub spin: AxisSpec,
    /// Arm lift psi.
    pub lift: AxisSpec,
}

/// One axis as a piecewise polynomial: on piece i, for tau = t - knot_i,
/// acceleration = a_i + j_i tau, rate = r_i + a_i tau + j_i tau^2 / 2,
/// angle = q_i + r_i tau + a_i tau^2 / 2 + j_i tau^3 / 6.
#[derive(Debug, Clone, PartialEq)]
pub struct AxisMotion {
    knots: Vec<f64>,
    accel: Vec<f64>,
    jerk: Vec<f64>,
    rate: Vec<f64>,
    angle: Vec<f64>,
}

/// The acceleration at the start and the jerk of the piece `[a, b]`.
type PieceAcceleration = Box<dyn Fn(f64, f64) -> (f64, f64)>;

/// An axis' initial angle and rate, against their ranges.
fn check_initial_state(spec: &AxisSpec, axis: &str) -> std::result::Result<(), (String, String)> {
    if !spec.initial_angle_rad.is_finite() || !spec.initial_rate_rad_s.is_finite() {
        return Err((
            format!("{axis}.initial_angle_rad"),
            format!("[{axis}] initial angle and rate must be finite"),
        ));
    }
    if spec.initial_rate_rad_s.abs() > MAX_RATE_RAD_S {
        return Err((
            format!("{axis}.initial_rate_rad_s"),
            format!(
                "[{axis}] initial_rate_rad_s = {} is outside the physical range                      +-{MAX_RATE_RAD_S} rad/s",
                spec.initial_rate_rad_s
            ),
        ));
    }
    if spec.initial_angle_rad.abs() > MAX_SPIN_ANGLE_RAD {
        return Err((
            format!("{axis}.initial_angle_rad"),
            format!(
                "[{axis}] initial_angle_rad = {} is outside +-{MAX_SPIN_ANGLE_RAD} rad",
                spec.initial_angle_rad
            ),
        ));
    }
    Ok(())
}

/// The pieces of constant-acceleration `steps`, checked; their ends are added to `knots`.
fn step_pieces(
    steps: &[AccelerationStep],
    duration_s: f64,
    axis: &str,
    knots: &mut Vec<f64>,
) -> std::result::Result<PieceAcceleration, (String, String)> {
    for (i, s) in steps.iter().enumerate() {
        let what = format!("{axis}.steps[{i}]");
        if !(s.start_s.is_finite() && s.end_s.is_finite() && s.acceleration_rad_s2.is_finite()) {
            return Err((what.clone(), format!("{what}: values must be finite")));
        }
        if s.start_s < 0.0 || s.end_s > duration_s {
            return Err((
                what.clone(),
                format!(
                    "{what}: step [{}, {}] s lies outside the ride [0, {duration_s}] s",
                    s.start_s, s.end_s
                ),
            ));
        }
        if s.end_s <= s.start_s {
            return Err((
                what.clone(),
                format!(
                    "{what}: end_s ({}) must be greater than start_s ({})",
                    s.end_s, s.start_s
                ),
            ));
        }
        for (j, o) in steps[..i].iter().enumerate() {
            if s.start_s < o.end_s && o.start_s < s.end_s {
                return Err((
                    what.clone(),
                    format!("{what} overlaps {axis}.steps[{j}]: steps must not overlap"),
                ));
            }
        }
        knots.push(s.start_s);
        knots.push(s.end_s);
    }
    let steps = steps.to_vec();
    Ok(Box::new(move |a, b| {
        let mid = 0.5 * (a + b);
        let acc = steps
            .iter()
            .filter(|s| s.start_s <= mid && mid <= s.end_s)
            .map(|s| s.acceleration_rad_s2)
            .sum();
        (acc, 0.0)
    }))
}

/// The pieces of a linearly interpolated acceleration `table`, checked; its times are added to
/// `knots`.
fn table_pieces(
    table: &AccelerationTable,
    duration_s: f64,
    axis: &str,
    knots: &mut Vec<f64>,
) -> std::result::Result<PieceAcceleration, (String, String)> {
    let what = format!("{axis}.table");
    if table.time_s.len() != table.acceleration_rad_s2.len() {
        return Err((
            what.clone(),
            format!(
                "{what}: time_s has {} values, acceleration_rad_s2 has {}",
                table.time_s.len(),
                table.acceleration_rad_s2.len()
            ),
        ));
    }
    if table.time_s.len() < 2 {
        return Err((what.clone(), format!("{what}: needs at least two points")));
    }
    for (i, (&t, &a)) in table
        .time_s
        .iter()
        .zip(&table.acceleration_rad_s2)
        .enumerate()
    {
        if !t.is_finite() || !a.is_finite() {
            return Err((what.clone(), format!("{what}: point {i} is not finite")));
        }
        if t < 0.0 || t > duration_s {
            return Err((
                what.clone(),
                format!("{what}: time {t} s lies outside the ride [0, {duration_s}] s"),
            ));
        }
        if i > 0 && t <= table.time_s[i - 1] {
            return Err((
                what.clone(),
                format!("{what}: time_s must increase strictly (point {i}: {t} s)"),
            ));
        }
        knots.push(t);
    }
    let table = table.clone();
    Ok(Box::new(move |a, b| {
        let mid = 0.5 * (a + b);
        let ts = &table.time_s;
        let n = ts.len();
        if mid < ts[0] || mid > ts[n - 1] {
            return (0.0, 0.0);
        }
        let j = ts.partition_point(|&t| t <= mid).clamp(1, n - 1) - 1;
        let slope =
            (table.acceleration_rad_s2[j + 1] - table.acceleration_rad_s2[j]) / (ts[j + 1] - ts[j]);
        (table.acceleration_rad_s2[j] + slope * (a - ts[j]), slope)
    }))
}

impl AxisMotion {
    /// Builds the piecewise polynomial of `spec` on `[0, duration_s]`; `axis` names the axis
    /// in error messages. Errors are `(parameter path, message)`.
    fn new(
        spec: &AxisSpec,
        duration_s: f64,
        axis: &str,
    ) -> std::result::Result<Self, (String, String)> {
        check_initial_state(spec, axis)?;
        // Pieces as (start, end, acceleration at start, jerk).
        let mut knots = vec![0.0, duration_s];
        let piece_accel = match (&spec.steps, &spec.table) {
            (Some(_), Some(_)) => {
                return Err((
                    axis.to_string(),
                    format!("[{axis}] gives both `steps` and `table`; use one"),
                ));
            }
            (None, None) => {
                return Err((
                    axis.to_string(),
                    format!("[{axis}] needs `steps` or `table` (an empty `steps = []` for none)"),
                ));
            }
            (Some(steps), None) => step_pieces(steps, duration_s, axis, &mut knots)?,
            (None, Some(table)) => table_pieces(table, duration_s, axis, &mut knots)?,
        };
        let motion = Self::from_pieces(merge_knots(knots), &piece_accel, spec);
        motion.check_ranges(axis)?;
        Ok(motion)
    }

    /// The polynomial on the pieces between `knots` with the accelerations `piece_accel`,
    /// starting from the initial angle and rate of `spec`.
    fn from_pieces(knots: Vec<f64>, piece_accel: &PieceAcceleration, spec: &AxisSpec) -> Self {
        let pieces = knots.len() - 1;
        let mut motion = AxisMotion {
            accel: Vec::with_capacity(pieces),
            jerk: Vec::with_capacity(pieces),
            rate: Vec::with_capacity(pieces),
            angle: Vec::with_capacity(pieces),
            knots,
        };
        let (mut q, mut r) = (spec.initial_angle_rad, spec.initial_rate_rad_s);
        for i in 0..pieces {
            let (a, b) = (motion.knots[i], motion.knots[i + 1]);
            let (acc, jerk) = piece_accel(a, b);
            motion.accel.push(acc);
            motion.jerk.push(jerk);
            motion.rate.push(r);
            motion.angle.push(q);
            let (qe, re, _) = motion.eval_piece(i, b);
            q = qe;
            r = re;
        }
        motion
    }

    /// The stated physical ranges: accelerations within [`MAX_ACCELERATION_RAD_S2`], rates
    /// within [`MAX_RATE_RAD_S`] over the whole ride, the lift within [`MAX_LIFT_RAD`].
    fn check_ranges(&self, axis: &str) -> std::result::Result<(), (String, String)> {
        let bad = |what: String| Err((format!("{axis}.steps"), format!("[{axis}] {what}")));
        for i in 0..self.accel.len() {
            let (a, b) = (self.knots[i], self.knots[i + 1]);
            let mut times = self.rate_extreme_candidates(i);
            // The angle is cubic: also where the rate vanishes, sampled finely enough.
            times.extend((1..16).map(|j| a + (b - a) * j as f64 / 16.0));
            for t in times {
                let (angle, rate, acc) = self.eval_piece(i, t);
                if acc.abs() > MAX_ACCELERATION_RAD_S2 * (1.0 + 1e-12) {
                    return bad(format!(
                        "the acceleration {acc} rad/s^2 at t = {t} s is outside the physical                          range +-{MAX_ACCELERATION_RAD_S2} rad/s^2"
                    ));
                }
                if rate.abs() > MAX_RATE_RAD_S * (1.0 + 1e-12) {
                    return bad(format!(
                        "reaches {rate:.6} rad/s at t = {t:.3} s, outside the physical range                          +-{MAX_RATE_RAD_S} rad/s"
                    ));
                }
                let limit = if axis == "lift" {
                    MAX_LIFT_RAD
                } else {
                    MAX_SPIN_ANGLE_RAD + MAX_RATE_RAD_S * MAX_DURATION_S
                };
                if angle.abs() > limit {
                    return bad(format!(
                        "reaches the angle {angle:.6} rad at t = {t:.3} s, outside +-{limit} rad"
                    ));
                }
            }
        }
        Ok(())
    }

    /// Where the rate of piece `i` can be extreme: the acceleration is linear and the rate
    /// quadratic on a piece, so its ends and the vertex if inside.
    fn rate_extreme_candidates(&self, i: usize) -> Vec<f64> {
        let (a, b) = (self.knots[i], self.knots[i + 1]);
        let mut times = vec![a, b];
        if self.jerk[i] != 0.0 {
            let vertex = a - self.accel[i] / self.jerk[i];
            if vertex > a && vertex < b {
                times.push(vertex);
            }
        }
        times
    }

    /// The largest |rate| over the ride and when: `(t, rate)`.
    pub fn max_rate(&self) -> (f64, f64) {
        let mut best = (0.0, 0.0f64);
        for i in 0..self.accel.len() {
            for t in self.rate_extreme_candidates(i) {
                let rate = self.eval_piece(i, t).1;
                if rate.abs() > best.1.abs() {
                    best = (t, rate);
                }
            }
        }
        best
    }

    /// (angle, rate, acceleration) of piece `i`'s polynomial at time `t` (any t: pieces
    /// extend as polynomials beyond their ends).
    pub fn eval_piece(&self, i: usize, t: f64) -> (f64, f64, f64) {
        let tau = t - self.knots[i];
        let (a, j) = (self.accel[i], self.jerk[i]);
        let acc = a + j * tau;
        let rate = self.rate[i] + tau * (a + 0.5 * j * tau);
        let angle = self.angle[i] + tau * (self.rate[i] + tau * (0.5 * a + j * tau / 6.0));
        (angle, rate, acc)
    }

    /// Index of the piece containing `t`, right-continuous (`t` at a knot belongs to the piece
    /// that starts there); clamped to the first and last piece outside `[0, duration]`.
    pub fn piece_at(&self, t: f64) -> usize {
        let n = self.accel.len();
        self.knots.partition_point(|&k| k <= t).clamp(1, n) - 1
    }

    /// The knots (piece boundaries), s, including 0 and the duration.
    pub fn knots(&self) -> &[f64] {
        &self.knots
    }

    /// Largest angle over the ride and the first time it is reached.
    pub fn max_angle(&self) -> (f64, f64) {
        let mut best = (f64::NEG_INFINITY, 0.0);
        let mut consider = |q: f64, t: f64| {
            if q > best.0 + 1e-15 {
                best = (q, t);
            }
        };
        for i in 0..self.accel.len() {
            let (a, b) = (self.knots[i], self.knots[i + 1]);
            consider(self.eval_piece(i, a).0, a);
            // Interior stationary points: rate(tau) = r + a tau + j tau^2 / 2 = 0.
            let (r, acc, j) = (self.rate[i], self.accel[i], self.jerk[i]);
            let mut roots = Vec::new();
            if j.abs() > 0.0 {
                let disc = acc * acc - 2.0 * j * r;
                if disc >= 0.0 {
                    let s = disc.sqrt();
                    roots.push((-acc + s) / j);
                    roots.push((-acc - s) / j);
                }
            } else if acc.abs() > 0.0 {
                roots.push(-r / acc);
            }
            for tau in roots {
                if tau > 0.0 && a + tau < b {
                    consider(self.eval_piece(i, a + tau).0, a + tau);
                }
            }
            consider(self.eval_piece(i, b).0, b);
        }
        best
    }

    /// Intervals (merged over adjacent pieces) where the angle stays within `tol` of `level`
    /// with zero rate and acceleration: the dwell phases at a given angle.
    fn dwell_intervals(&self, level: f64, tol: f64) -> Vec<(f64, f64)> {
        let mut out: Vec<(f64, f64)> = Vec::new();
        for i in 0..self.accel.len() {
            let (a, b) = (self.knots[i], self.knots[i + 1]);
            let (qa, ra, _) = self.eval_piece(i, a);
            let dwell = (qa - level).abs() <= tol
                && ra.abs() <= tol
                && self.accel[i] == 0.0
                && self.jerk[i] == 0.0;
            if dwell {
                match out.last_mut() {
                    Some(last) if (last.1 - a).abs() <= KNOT_MERGE_S => last.1 = b,
                    _ => out.push((a, b)),
                }
            }
        }
        out
    }
}

/// Best-effort 1-based line of a parameter path (`duration_s`, `lift.steps[2]`, `spin.table`)
/// in the TOML text, for error messages.
fn spec_key_line(text: &str, key: &str) -> Option<usize> {
    let Some((axis, rest)) = key.split_once('.') else {
        return key_line(text, key);
    };
    let header = format!("[{axis}]");
    let start = text.lines().position(|l| l.trim() == header)?;
    let body = text.lines().enumerate().skip(start + 1);
    if let Some(index) = rest
        .strip_prefix("steps[")
        .and_then(|r| r.strip_suffix(']'))
        .and_then(|i| i.parse::<usize>().ok())
    {
        return body
            .filter(|(_, l)| l.contains("start_s"))
            .nth(index)
            .map(|(i, _)| i + 1);
    }
    let leaf = rest.split('[').next().unwrap_or(rest);
    body.take_while(|(_, l)| !l.trim_start().starts_with('['))
        .find(|(_, l)| l.trim_start().starts_with(leaf))
        .map(|(i, _)| i + 1)
        .or(Some(start + 1))
}

/// Sorts, and merges knots closer than [`KNOT_MERGE_S`].
fn merge_knots(mut knots: Vec<f64>) -> Vec<f64> {
    knots.sort_by(f64::total_cmp);
    let mut out: Vec<f64> = Vec::with_capacity(knots.len());
    for k in knots {
        match out.last() {
            Some(&last) if k - last <= KNOT_MERGE_S => {}
            _ => out.push(k),
        }
    }
    out
}

/// A validated ride sequence, ready to evaluate.
#[derive(Debug, Clone, PartialEq)]
pub struct RideSequence {
    spec: SequenceSpec,
    source: String,
    lift: AxisMotion,
    spin: AxisMotion,
    boundaries: Vec<f64>,
    /// Piece index of (lift, spin) in each segment.
    segment_pieces: Vec<(usize, usize)>,
}

impl RideSequence {
    /// Builds a sequence from its description; `source` says where it came from (a built-in
    /// name or a file path) for reports. Errors name the offending parameter.
    pub fn from_spec(spec: SequenceSpec, source: impl Into<String>) -> Result<Self> {
        Self::build(spec, source.into()).map_err(|(key, message)| Error::parameter(key, message))
    }

    fn build(spec: SequenceSpec, source: String) -> std::result::Result<Self, (String, String)> {
        if !(spec.duration_s.is_finite()
            && spec.duration_s > 0.0
            && spec.duration_s <= MAX_DURATION_S)
        {
            return Err((
                "duration_s".into(),
                format!(
                    "duration_s must be a ride length in (0, {MAX_DURATION_S}] s, got {}",
                    spec.duration_s
                ),
            ));
        }
        let lift = AxisMotion::new(&spec.lift, spec.duration_s, "lift")?;
        let spin = AxisMotion::new(&spec.spin, spec.duration_s, "spin")?;
        let mut all = lift.knots.clone();
        all.extend_from_slice(&spin.knots);
        let boundaries = merge_knots(all);
        let segment_pieces = boundaries
            .windows(2)
            .map(|w| {
                let mid = 0.5 * (w[0] + w[1]);
                (lift.piece_at(mid), spin.piece_at(mid))
            })
            .collect();
        Ok(Self {
            spec,
            source,
            lift,
            spin,
            boundaries,
            segment_pieces,
        })
    }

    /// Parses and validates a sequence from TOML text; `source` names the file in errors.
    pub fn from_toml_str(text: &str, source: &Path) -> Result<Self> {
        let spec: SequenceSpec = toml::from_str(text).map_err(|e| {
            let mut loc = Location::file(source);
            loc.line = e.span().map(|s| line_of_offset(text, s.start));
            Error::input(loc, format!("invalid ride sequence: {}", e.message()))
        })?;
        Self::build(spec, source.display().to_string()).map_err(|(key, message)| {
            let mut loc = Location::file(source);
            loc.line = spec_key_line(text, &key);
            Error::input(loc, message)
        })
    }

    /// Reads and validates a sequence file.
    pub fn read(path: &Path) -> Result<Self> {
        let text = crate::files::read_text(path, crate::files::TEXT_LIMIT_BYTES)?;
        Self::from_toml_str(&text, path)
    }

    /// A built-in sequence by name: `paper` or `consistent`.
    pub fn builtin(name: &str) -> Option<Self> {
        let text = match name {
            "paper" => PAPER_SEQUENCE_TOML,
            "consistent" => CONSISTENT_SEQUENCE_TOML,
            _ => return None,
        };
        let path = format!("models/ride/{name}.toml");
        let mut seq = Self::from_toml_str(text, Path::new(&path)).ok()?;
        seq.source = format!("built-in `{name}` ({path})");
        Some(seq)
    }

    /// A built-in name (`paper`, `consistent`) or the path of a sequence file.
    pub fn resolve(name_or_path: &str) -> Result<Self> {
        match Self::builtin(name_or_path) {
            Some(seq) => Ok(seq),
            None => Self::read(Path::new(name_or_path)),
        }
    }

    /// The description the sequence was built from.
    pub fn spec(&self) -> &SequenceSpec {
        &self.spec
    }

    /// Short name.
    pub fn name(&self) -> &str {
        &self.spec.name
    }

    /// Where the sequence came from (built-in name or file path).
    pub fn source(&self) -> &str {
        &self.source
    }

    /// Length of the ride, s.
    pub fn duration_s(&self) -> f64 {
        self.spec.duration_s
    }

    /// The lift axis psi.
    pub fn lift(&self) -> &AxisMotion {
        &self.lift
    }

    /// The spin axis phi.
    pub fn spin(&self) -> &AxisMotion {
        &self.spin
    }

    /// Segment boundaries, s: 0, every knot of either axis, and the duration. Inside a segment
    /// the prescribed motion is one polynomial.
    pub fn boundaries(&self) -> &[f64] {
        &self.boundaries
    }

    /// Number of segments.
    pub fn segment_count(&self) -> usize {
        self.segment_pieces.len()
    }

    /// `(start, end)` of segment `seg`, s.
    pub fn segment(&self, seg: usize) -> (f64, f64) {
        (self.boundaries[seg], self.boundaries[seg + 1])
    }

    /// The segment containing `t`, right-continuous (a boundary belongs to the segment that
    /// starts there; the end of the ride to the last segment).
    pub fn segment_at(&self, t: f64) -> usize {
        let n = self.segment_pieces.len();
        self.boundaries.partition_point(|&b| b <= t).clamp(1, n) - 1
    }

    /// The segment containing `t`, left-continuous (a boundary belongs to the segment that
    /// ends there; t = 0 to the first segment).
    pub fn segment_at_left(&self, t: f64) -> usize {
        let n = self.segment_pieces.len();
        self.boundaries.partition_point(|&b| b < t).clamp(1, n) - 1
    }

    /// The prescribed motion at `t` using segment `seg`'s polynomials (valid and exact on the
    /// closed segment, so an integrator may evaluate at both ends).
    pub fn drive_in_segment(&self, seg: usize, t: f64) -> Drive {
        let (li, si) = self.segment_pieces[seg];
        let (psi, psi_dot, psi_ddot) = self.lift.eval_piece(li, t);
        let (phi, phi_dot, phi_ddot) = self.spin.eval_piece(si, t);
        Drive {
            psi,
            psi_dot,
            psi_ddot,
            phi,
            phi_dot,
            phi_ddot,
        }
    }

    /// The prescribed motion at `t`; at a discontinuity the right limit.
    pub fn drive(&self, t: f64) -> Drive {
        self.drive_in_segment(self.segment_at(t), t)
    }

    /// The prescribed motion at `t`; at a discontinuity the left limit.
    pub fn drive_left(&self, t: f64) -> Drive {
        self.drive_in_segment(self.segment_at_left(t), t)
    }

    /// Interior times where the acceleration of either axis (or its slope) jumps, s.
    pub fn discontinuity_times(&self) -> Vec<f64> {
        (1..self.segment_count())
            .filter(|&i| {
                let t = self.boundaries[i];
                let (l, r) = (self.segment_pieces[i - 1], self.segment_pieces[i]);
                let jump = |m: &AxisMotion, a: usize, b: usize| {
                    a != b
                        && (m.eval_piece(a, t).2 != m.eval_piece(b, t).2 || m.jerk[a] != m.jerk[b])
                };
                jump(&self.lift, l.0, r.0) || jump(&self.spin, l.1, r.1)
            })
            .map(|i| self.boundaries[i])
            .collect()
    }

    /// Peak lift angle psi over the ride, rad, and the first time it is reached.
    pub fn peak_lift(&self) -> (f64, f64) {
        self.lift.max_angle()
    }

    /// The upright phase: the longest interval where psi dwells at its peak (zero rate and
    /// acceleration, within 1e-9 rad); `None` if the arm never dwells at its peak.
    pub fn upright_interval(&self) -> Option<(f64, f64)> {
        let (peak, _) = self.peak_lift();
        self.lift
            .dwell_intervals(peak, 1e-9)
            .into_iter()
            .max_by(|a, b| (a.1 - a.0).total_cmp(&(b.1 - b.0)))
    }

    /// The prescribed motion at the end of the ride.
    pub fn final_drive(&self) -> Drive {
        self.drive_left(self.duration_s())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_unknown_key_in_column_one_is_reported_on_its_own_line() {
        let text = "name = \"x\"\nduration_s = 10.0\nspeed = 3\n";
        let msg = RideSequence::from_toml_str(text, Path::new("q.toml"))
            .unwrap_err()
            .to_string();
        assert!(msg.starts_with("q.toml, line 3"), "{msg}");
    }

    fn paper() -> RideSequence {
        RideSequence::builtin("paper").unwrap()
    }

    #[test]
    fn paper_sequence_integrals_match_the_errata() {
        let s = paper();
        let (peak, t_peak) = s.peak_lift();
        assert!((peak - 1.32).abs() < 1e-12, "{peak}");
        assert!((peak.to_degrees() - 75.63).abs() < 0.01);
        assert_eq!(t_peak, 60.0);
        // The printed lowering removes 1.35 rad: psi ends at -0.03 rad.
        let end = s.final_drive();
        assert!((end.psi + 0.03).abs() < 1e-12, "{}", end.psi);
        assert!(end.psi_dot.abs() < 1e-15);
        // Spin: 1.55 rad/s after 25 s, back to rest at 180 s, 240.25 rad turned.
        assert!((s.drive(25.0).phi_dot - 1.55).abs() < 1e-12);
        assert!(end.phi_dot.abs() < 1e-12);
        assert!((end.phi - 240.25).abs() < 1e-9, "{}", end.phi);
        assert_eq!(s.upright_interval(), Some((60.0, 108.0)));
    }

    #[test]
    fn consistent_sequence_returns_to_zero() {
        let s = RideSequence::builtin("consistent").unwrap();
        let end = s.final_drive();
        assert!(end.psi.abs() < 1e-14, "{}", end.psi);
        assert!((s.peak_lift().0 - 1.32).abs() < 1e-12);
    }

    #[test]
    fn evaluation_is_exact_and_limits_differ_only_in_acceleration() {
        let s = paper();
        // Inside the first lift step: psi = 0.01 (t - 25)^2.
        let d = s.drive(26.0);
        assert!((d.psi - 0.01).abs() < 1e-15 && (d.psi_dot - 0.02).abs() < 1e-15);
        assert_eq!(d.psi_ddot, 0.02);
        // At 25 s the spin acceleration stops and the lift acceleration starts.
        let (l, r) = (s.drive_left(25.0), s.drive(25.0));
        assert_eq!((l.phi_ddot, l.psi_ddot), (0.062, 0.0));
        assert_eq!((r.phi_ddot, r.psi_ddot), (0.0, 0.02));
        assert_eq!(l.phi, r.phi);
        assert_eq!(l.phi_dot, r.phi_dot);
        assert_eq!(
            s.discontinuity_times(),
            vec![25.0, 27.0, 58.0, 60.0, 108.0, 110.0, 153.0, 155.0]
        );
        assert_eq!(s.boundaries().first(), Some(&0.0));
        assert_eq!(s.boundaries().last(), Some(&180.0));
    }

    #[test]
    fn tabulated_acceleration_integrates_exactly() {
        // A triangle of acceleration: 0 -> 1 -> 0 over [1, 3] s gives rate 1 rad/s.
        let spec = SequenceSpec {
            name: "tri".into(),
            description: String::new(),
            duration_s: 4.0,
            spin: AxisSpec {
                initial_angle_rad: 0.0,
                initial_rate_rad_s: 0.0,
                steps: None,
                table: Some(AccelerationTable {
                    time_s: vec![1.0, 2.0, 3.0],
                    acceleration_rad_s2: vec![0.0, 1.0, 0.0],
                }),
            },
            lift: AxisSpec {
                initial_angle_rad: 0.5,
                initial_rate_rad_s: 0.0,
                steps: Some(vec![]),
                table: None,
            },
        };
        let s = RideSequence::from_spec(spec, "test").unwrap();
        let d = s.drive(2.0);
        // phi(2) = int_1^2 (t-1)^3/6 ... = 1/6; rate 1/2.
        assert!((d.phi - 1.0 / 6.0).abs() < 1e-15 && (d.phi_dot - 0.5).abs() < 1e-15);
        let d = s.drive(1.5);
        assert!((d.phi_ddot - 0.5).abs() < 1e-15);
        assert!((d.phi - 0.5f64.powi(3) / 6.0).abs() < 1e-15);
        let e = s.final_drive();
        assert!((e.phi_dot - 1.0).abs() < 1e-15);
        // phi(3) = 1 (symmetric triangle: 1/6 + 1/2 + 1/3), then 1 more second at 1 rad/s.
        assert!((e.phi - 2.0).abs() < 1e-14, "{}", e.phi);
        assert_eq!(d.psi, 0.5);
        assert_eq!(s.discontinuity_times(), vec![1.0, 2.0, 3.0]);
        assert_eq!(s.upright_interval(), Some((0.0, 4.0)));
    }

    #[test]
    fn bad_sequences_name_the_problem() {
        let overlap = PAPER_SEQUENCE_TOML.replace("start_s = 58.0", "start_s = 26.0");
        let e = RideSequence::from_toml_str(&overlap, Path::new("s.toml")).unwrap_err();
        assert!(e.to_string().contains("overlap"), "{e}");
        let reversed = PAPER_SEQUENCE_TOML.replace("end_s = 27.0", "end_s = 24.0");
        let e = RideSequence::from_toml_str(&reversed, Path::new("s.toml")).unwrap_err();
        assert!(
            e.to_string().contains("end_s") && e.to_string().contains("s.toml"),
            "{e}"
        );
        // The first lift step is on line 25 of paper.toml.
        assert!(e.to_string().contains("line 25"), "{e}");
        let outside = PAPER_SEQUENCE_TOML.replace("duration_s = 180.0", "duration_s = 170.0");
        let e = RideSequence::from_toml_str(&outside, Path::new("s.toml")).unwrap_err();
        assert!(e.to_string().contains("outside"), "{e}");
        let typo = PAPER_SEQUENCE_TOML.replace("acceleration_rad_s2 = 0.02 ", "accel = 0.02 ");
        let e = RideSequence::from_toml_str(&typo, Path::new("s.toml")).unwrap_err();
        assert!(e.to_string().contains("line"), "{e}");
        assert_eq!(e.exit_code(), 2);
        assert!(RideSequence::resolve("no/such/file.toml").is_err());
    }
}
