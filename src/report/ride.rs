//! Ride-simulation reports: `ride.csv`, `ride.json` and the paper's figures 4, 14 and 15 for
//! `simulate`; `equilibrium.csv`, `equilibrium.json` and figures 5, 6 and 7 for
//! `equilibrium`.
//!
//! `ride.csv` holds 3 + 5 n columns for n gondolas at the output rate; to keep writing it cheap
//! (it is a large part of the command's run time) numbers are written with six decimals
//! (1e-6 deg, 1e-6 deg/s, 1e-6 g; the solution itself is accurate to about 1e-4 deg at the
//! default tolerance) by a small fixed-point formatter, four times faster than `{}`. Plots show gondola 0; their polylines are reduced to the minimum and
//! maximum per pixel column, which keeps every oscillation's envelope and costs nothing
//! visible.

use std::path::{Path, PathBuf};

use serde::Serialize;

use super::output::{CsvTable, ensure_dir, write_atomic, write_json};
use super::plot::{Chart, Series, render_grid};
use crate::error::{Error, Result};
use crate::sim::equilibrium::{EquilibriumCurve, EquilibriumState};
use crate::sim::extremes::WindowExtremes;
use crate::sim::ode::IntegrationStats;
use crate::sim::params::RideParameters;
use crate::sim::ride::RideSamples;
use crate::sim::sequence::{RideSequence, SequenceSpec};

/// Schema tag of `ride.json`.
pub const RIDE_SCHEMA: &str = "enterprise-modal/ride/v1";
/// Schema tag of `equilibrium.json`.
pub const EQUILIBRIUM_SCHEMA: &str = "enterprise-modal/equilibrium/v1";

/// Figure width and per-panel height, px.
const FIG_WIDTH: u32 = 1200;
const PANEL_HEIGHT: u32 = 300;
/// Buckets of the min-max decimation: two points per bucket, about one per pixel column of a
/// panel's plotting area.
const PLOT_BUCKETS: usize = 550;
/// Buckets for smooth curves (the sequence, equilibrium values).
const SMOOTH_BUCKETS: usize = 550;
/// Smallest y span of a g-force panel, g: a component that is zero to round-off (Gy at the
/// centre of mass) is shown as the flat line it is, not as magnified noise.
const MIN_G_SPAN: f64 = 0.1;

/// How the ride was integrated, for the report.
#[derive(Debug, Clone, Serialize)]
pub struct SolverInfo {
    /// Integrator name.
    pub method: String,
    /// Relative tolerance (adaptive method).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub rtol: Option<f64>,
    /// Absolute tolerance (adaptive method).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub atol: Option<f64>,
    /// Requested fixed step, s (fixed-step method).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub fixed_step_s: Option<f64>,
    /// Integration segments (restarts at the sequence's knots).
    pub segments: usize,
    /// Step and evaluation counts.
    #[serde(flatten)]
    pub stats: IntegrationStats,
}

/// Everything `simulate` reports.
#[derive(Debug, Clone)]
pub struct RideReport<'a> {
    /// The sequence that was run.
    pub sequence: &'a RideSequence,
    /// The parameters used.
    pub params: &'a RideParameters,
    /// The model's description.
    pub model: String,
    /// Integration details.
    pub solver: SolverInfo,
    /// Output rate of `ride.csv`, Hz.
    pub output_rate_hz: f64,
    /// The sampled ride.
    pub samples: &'a RideSamples,
    /// Extremes over the whole ride.
    pub ride_extremes: WindowExtremes,
    /// Extremes over the upright phase, if the sequence has one.
    pub upright_extremes: Option<WindowExtremes>,
    /// Times of `equilibrium`, s (a plot's worth: it is smooth).
    pub equilibrium_times: &'a [f64],
    /// Instantaneous equilibrium of gondola 0 at `equilibrium_times` (for fig. 14 and 15).
    pub equilibrium: &'a [Option<EquilibriumState>],
    /// Frame deflection summary (`simulate --frame`), written as the `frame` object.
    pub frame: Option<&'a super::ride_frame::FrameSummary>,
}

#[derive(Serialize)]
struct SequenceJson<'a> {
    name: &'a str,
    source: &'a str,
    description: &'a str,
    duration_s: f64,
    peak_lift_rad: f64,
    peak_lift_deg: f64,
    final_lift_rad: f64,
    returns_to_zero_lift: bool,
    final_spin_rate_rad_s: f64,
    upright_phase_s: Option<[f64; 2]>,
    discontinuities_s: Vec<f64>,
    definition: &'a SequenceSpec,
}

impl<'a> SequenceJson<'a> {
    fn new(s: &'a RideSequence) -> Self {
        let (peak, _) = s.peak_lift();
        let end = s.final_drive();
        SequenceJson {
            name: s.name(),
            source: s.source(),
            description: &s.spec().description,
            duration_s: s.duration_s(),
            peak_lift_rad: peak,
            peak_lift_deg: peak.to_degrees(),
            final_lift_rad: end.psi,
            returns_to_zero_lift: end.psi.abs() < 1e-9,
            final_spin_rate_rad_s: end.phi_dot,
            upright_phase_s: s.upright_interval().map(|(a, b)| [a, b]),
            discontinuities_s: s.discontinuity_times(),
            definition: s.spec(),
        }
    }
}

#[derive(Serialize)]
struct ParametersJson<'a> {
    #[serde(flatten)]
    values: &'a RideParameters,
    omega_0_rad_s: f64,
    hinge_damping_n_m_s_per_rad: f64,
    passenger_at_centre_of_mass: bool,
    note: &'static str,
}

impl<'a> ParametersJson<'a> {
    fn new(p: &'a RideParameters) -> Self {
        Self {
            values: p,
            omega_0_rad_s: p.omega_0_rad_s(),
            hinge_damping_n_m_s_per_rad: p.hinge_damping_n_m_s_per_rad(),
            passenger_at_centre_of_mass: p.passenger_at_centre_of_mass(),
            note: "D_m and H_m are not published; the defaults are plausible choices (models/ride/README.md)",
        }
    }
}

#[derive(Serialize)]
struct RideJson<'a> {
    schema: &'static str,
    model: &'a str,
    sequence: SequenceJson<'a>,
    parameters: ParametersJson<'a>,
    passenger_point: PassengerJson,
    solver: &'a SolverInfo,
    output: OutputJson,
    extremes: ExtremesJson,
    #[serde(skip_serializing_if = "Option::is_none")]
    frame: Option<&'a super::ride_frame::FrameSummary>,
}

#[derive(Serialize)]
struct PassengerJson {
    distance_from_hinge_m: f64,
    at_centre_of_mass: bool,
    frame: &'static str,
}

#[derive(Serialize)]
struct OutputJson {
    csv: &'static str,
    rate_hz: f64,
    samples: usize,
    gondolas: usize,
    columns: Vec<String>,
    figures: Vec<&'static str>,
}

#[derive(Serialize)]
struct ExtremesJson {
    ride: WindowExtremes,
    upright: Option<WindowExtremes>,
}

/// File names of the `simulate` figures.
pub const RIDE_FIGURES: [&str; 3] = [
    "fig04-sequence.svg",
    "fig14-swing.svg",
    "fig15-g-forces.svg",
];

/// The `ride.csv` header for `n` gondolas.
pub fn ride_csv_header(n: usize) -> Vec<String> {
    let mut h = vec![
        "t_s".to_string(),
        "psi_deg".to_string(),
        "phi_deg".to_string(),
    ];
    for k in 0..n {
        h.push(format!("theta_{k}_deg"));
        h.push(format!("thetadot_{k}_deg_s"));
        h.push(format!("gx_{k}"));
        h.push(format!("gy_{k}"));
        h.push(format!("gz_{k}"));
    }
    h
}

/// `ride.csv` as bytes.
pub fn ride_csv(samples: &RideSamples) -> Vec<u8> {
    let n = samples.gondolas.len();
    let header = ride_csv_header(n);
    let rows = samples.time_s.len();
    let mut buf = Vec::with_capacity(header.len() * 10 * (rows + 1));
    buf.extend_from_slice(header.join(",").as_bytes());
    buf.push(b'\n');
    for (i, &t) in samples.time_s.iter().enumerate() {
        let d = &samples.drive[i];
        push_fixed(&mut buf, t, 6);
        buf.push(b',');
        push_fixed(&mut buf, d.psi.to_degrees(), 6);
        buf.push(b',');
        push_fixed(&mut buf, d.phi.to_degrees(), 6);
        for g in &samples.gondolas {
            for v in [
                g.theta_rad[i].to_degrees(),
                g.theta_dot_rad_s[i].to_degrees(),
                g.g_force[0][i],
                g.g_force[1][i],
                g.g_force[2][i],
            ] {
                buf.push(b',');
                push_fixed(&mut buf, v, 6);
            }
        }
        buf.push(b'\n');
    }
    buf
}

/// Appends `x` rounded to `decimals` (at most 9) decimals, trailing zeros trimmed, no
/// exponent; `NaN`, `inf`, `-inf` for non-finite values; values too large for the fast path
/// fall back to `{}`.
pub fn push_fixed(buf: &mut Vec<u8>, x: f64, decimals: u32) {
    use std::io::Write as _;
    let decimals = decimals.min(9);
    if !x.is_finite() {
        let _ = write!(buf, "{x}");
        return;
    }
    let scale = 10u64.pow(decimals);
    // Rounding by truncating x + 0.5 (`f64::round` is a libm call on baseline x86-64).
    let scaled = x.abs() * scale as f64 + 0.5;
    if scaled >= 9.0e15 {
        let _ = write!(buf, "{x}");
        return;
    }
    let v = scaled as u64;
    if v == 0 {
        buf.push(b'0');
        return;
    }
    // Built in a stack buffer and appended once: one copy per number.
    let mut tmp = [0u8; 32];
    let mut n = 0;
    if x < 0.0 {
        tmp[0] = b'-';
        n = 1;
    }
    let (int, mut frac) = (v / scale, v % scale);
    let int_len = if int == 0 {
        1
    } else {
        int.ilog10() as usize + 1
    };
    write_digits(&mut tmp[n..n + int_len], int);
    n += int_len;
    if frac > 0 {
        let mut digits = decimals as usize;
        while frac % 10 == 0 {
            frac /= 10;
            digits -= 1;
        }
        tmp[n] = b'.';
        write_digits(&mut tmp[n + 1..n + 1 + digits], frac);
        n += 1 + digits;
    }
    buf.extend_from_slice(&tmp[..n]);
}

/// "00", "01", ..., "99": two digits per division (the trick of the `itoa` crate).
const DIGIT_PAIRS: &[u8; 200] = b"0001020304050607080910111213141516171819\
2021222324252627282930313233343536373839\
4041424344454647484950515253545556575859\
6061626364656667686970717273747576777879\
8081828384858687888990919293949596979899";

/// Writes `v` right-aligned into `out` (zero-padded on the left).
fn write_digits(out: &mut [u8], mut v: u64) {
    let mut i = out.len();
    while v >= 100 && i >= 2 {
        let d = (v % 100) as usize * 2;
        v /= 100;
        out[i - 2..i].copy_from_slice(&DIGIT_PAIRS[d..d + 2]);
        i -= 2;
    }
    while i > 0 {
        i -= 1;
        out[i] = b'0' + (v % 10) as u8;
        v /= 10;
    }
}

/// Reduces a polyline to at most two points (its minimum and maximum, in order) per bucket of
/// equal x width, `buckets` buckets over the x range. Keeps envelopes and extremes visible.
pub fn decimate_min_max(points: &[(f64, f64)], buckets: usize) -> Vec<(f64, f64)> {
    if points.len() <= 2 * buckets || buckets == 0 {
        return points.to_vec();
    }
    let (x0, x1) = (points[0].0, points[points.len() - 1].0);
    let width = (x1 - x0) / buckets as f64;
    if width.is_nan() || width <= 0.0 {
        return points.to_vec();
    }
    let mut out = Vec::with_capacity(2 * buckets + 2);
    let mut i = 0;
    while i < points.len() {
        let b = (((points[i].0 - x0) / width) as usize).min(buckets - 1);
        let (mut lo, mut hi) = (i, i);
        let mut j = i;
        while j < points.len() && (((points[j].0 - x0) / width) as usize).min(buckets - 1) == b {
            if points[j].1 < points[lo].1 {
                lo = j;
            }
            if points[j].1 > points[hi].1 {
                hi = j;
            }
            j += 1;
        }
        let (first, second) = if lo <= hi { (lo, hi) } else { (hi, lo) };
        out.push(points[first]);
        if second != first {
            out.push(points[second]);
        }
        i = j;
    }
    out
}

pub(crate) fn series(label: &str, x: &[f64], y: impl Iterator<Item = f64>) -> Series {
    series_with(label, x, y, PLOT_BUCKETS)
}

fn smooth_series(label: &str, x: &[f64], y: impl Iterator<Item = f64>) -> Series {
    series_with(label, x, y, SMOOTH_BUCKETS)
}

fn series_with(label: &str, x: &[f64], y: impl Iterator<Item = f64>, buckets: usize) -> Series {
    let pts: Vec<(f64, f64)> = x
        .iter()
        .copied()
        .zip(y)
        .filter(|p| p.1.is_finite())
        .collect();
    Series::line(label, decimate_min_max(&pts, buckets))
}

/// Writes `ride.csv`, `ride.json` and the figures into `dir`; returns the paths written.
pub fn write_ride_report(dir: &Path, r: &RideReport<'_>) -> Result<Vec<PathBuf>> {
    let mut written = vec![write_ride_csv(dir, r.samples)?];
    written.extend(write_ride_summary(dir, r)?);
    Ok(written)
}

/// Writes `ride.csv` into `dir` (created if needed); returns its path. Independent of the
/// rest of the report, so a caller may write it concurrently with [`write_ride_summary`].
pub fn write_ride_csv(dir: &Path, samples: &RideSamples) -> Result<PathBuf> {
    ensure_dir(dir)?;
    let path = dir.join("ride.csv");
    write_atomic(&path, &ride_csv(samples))?;
    Ok(path)
}

/// Writes `ride.json` and the figures into `dir` (created if needed); returns the paths.
pub fn write_ride_summary(dir: &Path, r: &RideReport<'_>) -> Result<Vec<PathBuf>> {
    if r.samples.gondolas.is_empty() || r.samples.time_s.is_empty() {
        return Err(Error::analysis(
            "the ride report needs at least one gondola and one sample",
        ));
    }
    ensure_dir(dir)?;
    let n = r.samples.gondolas.len();
    let mut written = Vec::new();

    let json = RideJson {
        schema: RIDE_SCHEMA,
        model: &r.model,
        sequence: SequenceJson::new(r.sequence),
        parameters: ParametersJson::new(r.params),
        passenger_point: PassengerJson {
            distance_from_hinge_m: r.params.passenger_from_hinge_m,
            at_centre_of_mass: r.params.passenger_at_centre_of_mass(),
            frame: "P: x forward (-y3), y left (x3), z up (z3); g-forces are (a - g) / g",
        },
        solver: &r.solver,
        output: OutputJson {
            csv: "ride.csv",
            rate_hz: r.output_rate_hz,
            samples: r.samples.time_s.len(),
            gondolas: n,
            columns: ride_csv_header(n),
            figures: RIDE_FIGURES.to_vec(),
        },
        extremes: ExtremesJson {
            ride: r.ride_extremes,
            upright: r.upright_extremes,
        },
        frame: r.frame,
    };
    let json_path = dir.join("ride.json");
    write_json(&json_path, &json)?;
    written.push(json_path);

    let tag = format!(
        "sequence `{}`, passenger {:.3} m from hinge",
        r.sequence.name(),
        r.params.passenger_from_hinge_m
    );
    let t = &r.samples.time_s;
    let d = &r.samples.drive;
    let g0 = &r.samples.gondolas[0];
    let eq = r.equilibrium;
    let te = r.equilibrium_times;

    // Fig. 4: the sequence.
    let fig4 = [
        Chart::new(
            format!("spin angle phi ({})", r.sequence.name()),
            "time (s)",
            "phi (rad)",
        )
        .with_series(smooth_series("phi", t, d.iter().map(|x| x.phi))),
        Chart::new(
            format!("lift angle psi ({})", r.sequence.name()),
            "time (s)",
            "psi (deg)",
        )
        .with_series(smooth_series(
            "psi",
            t,
            d.iter().map(|x| x.psi.to_degrees()),
        )),
        Chart::new("spin rate", "time (s)", "phid (rad/s)").with_series(smooth_series(
            "phid",
            t,
            d.iter().map(|x| x.phi_dot),
        )),
        Chart::new("lift rate", "time (s)", "psid (deg/s)").with_series(smooth_series(
            "psid",
            t,
            d.iter().map(|x| x.psi_dot.to_degrees()),
        )),
    ];
    write_svg(dir, RIDE_FIGURES[0], &fig4, 2, &mut written)?;

    // Fig. 14: swing angle of gondola 0 and its derivatives, with the equilibrium angle.
    let fig14 = [
        Chart::new(
            format!("swing angle, gondola 0 ({tag})"),
            "time (s)",
            "theta (deg)",
        )
        .with_series(series(
            "theta (eq. 7)",
            t,
            g0.theta_rad.iter().map(|x| x.to_degrees()),
        ))
        .with_series(smooth_series(
            "theta_eq (eq. 9)",
            te,
            eq.iter()
                .map(|s| s.map_or(f64::NAN, |s| s.theta_rad.to_degrees())),
        )),
        Chart::new("swing rate, gondola 0", "time (s)", "thetad (deg/s)").with_series(series(
            "thetad",
            t,
            g0.theta_dot_rad_s.iter().map(|x| x.to_degrees()),
        )),
        Chart::new(
            "swing acceleration, gondola 0",
            "time (s)",
            "thetadd (deg/s2)",
        )
        .with_series(series(
            "thetadd",
            t,
            g0.theta_ddot_rad_s2.iter().map(|x| x.to_degrees()),
        )),
    ];
    write_svg(dir, RIDE_FIGURES[1], &fig14, 1, &mut written)?;

    // Fig. 15: passenger g-forces of gondola 0 with the equilibrium values of eq. (13).
    let names = ["Gx (forward)", "Gy (left)", "Gz (up)"];
    let fig15: Vec<Chart> = (0..3)
        .map(|c| {
            let (lo, hi) = g0.g_force[c]
                .iter()
                .chain(eq.iter().filter_map(|s| s.as_ref()).map(|s| &s.g_force[c]))
                .filter(|v| v.is_finite())
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
                    (a.min(v), b.max(v))
                });
            let (lo, hi) = if hi - lo < MIN_G_SPAN {
                let mid = if lo.is_finite() { 0.5 * (lo + hi) } else { 0.0 };
                (mid - 0.5 * MIN_G_SPAN, mid + 0.5 * MIN_G_SPAN)
            } else {
                (lo, hi)
            };
            Chart::new(
                format!("passenger g-force {}, gondola 0 ({tag})", names[c]),
                "time (s)",
                format!("{} (g)", &names[c][..2]),
            )
            .with_series(series(
                "dynamic (eq. 7, 12)",
                t,
                g0.g_force[c].iter().copied(),
            ))
            .with_series(smooth_series(
                "equilibrium (eq. 13)",
                te,
                eq.iter().map(|s| s.map_or(f64::NAN, |s| s.g_force[c])),
            ))
            .with_y_range(lo, hi)
        })
        .collect();
    write_svg(dir, RIDE_FIGURES[2], &fig15, 1, &mut written)?;
    Ok(written)
}

fn write_svg(
    dir: &Path,
    name: &str,
    charts: &[Chart],
    columns: usize,
    written: &mut Vec<PathBuf>,
) -> Result<()> {
    let rows = charts.len().div_ceil(columns) as u32;
    let svg = render_grid(charts, columns, FIG_WIDTH, PANEL_HEIGHT * rows)?;
    let path = dir.join(name);
    write_atomic(&path, svg.as_bytes())?;
    written.push(path);
    Ok(())
}

/// File names of the `equilibrium` figures.
pub const EQUILIBRIUM_FIGURES: [&str; 3] = [
    "fig05-theta-eq.svg",
    "fig06-natural-frequency.svg",
    "fig07-gz-eq.svg",
];

/// An angle in degrees with the round-off of the degree-radian-degree trip removed (to 1e-9
/// deg), so that `--lift 30` reports 30, not 29.999999999999996.
fn tidy_deg(rad: f64) -> f64 {
    let d = rad.to_degrees();
    let r = (d * 1e9).round() / 1e9;
    if (r - d).abs() < 1e-9 { r } else { d }
}

/// Summary of one lift's equilibrium curve.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct LiftSummary {
    /// Lift angle, deg.
    pub psi_deg: f64,
    /// Range of theta_eq over phi, deg.
    pub theta_eq_deg: [f64; 2],
    /// Range of omega_n over phi, Hz.
    pub omega_n_hz: [f64; 2],
    /// Range of omega_n / omega_0.
    pub omega_n_over_omega_0: [f64; 2],
    /// Range of Gx_eq.
    pub gx_eq: [f64; 2],
    /// Range of Gz_eq.
    pub gz_eq: [f64; 2],
}

/// Min and max of each curve's quantities.
pub fn summarise_curves(curves: &[EquilibriumCurve]) -> Vec<LiftSummary> {
    let range = |v: &mut dyn Iterator<Item = f64>| {
        v.fold([f64::INFINITY, f64::NEG_INFINITY], |r, x| {
            [r[0].min(x), r[1].max(x)]
        })
    };
    curves
        .iter()
        .map(|c| LiftSummary {
            psi_deg: tidy_deg(c.psi_rad),
            theta_eq_deg: range(&mut c.states.iter().map(|s| s.theta_rad.to_degrees())),
            omega_n_hz: range(
                &mut c
                    .states
                    .iter()
                    .map(|s| s.omega_n_rad_s / std::f64::consts::TAU),
            ),
            omega_n_over_omega_0: range(&mut c.states.iter().map(|s| s.omega_ratio)),
            gx_eq: range(&mut c.states.iter().map(|s| s.g_force[0])),
            gz_eq: range(&mut c.states.iter().map(|s| s.g_force[2])),
        })
        .collect()
}

#[derive(Serialize)]
struct EquilibriumJson<'a> {
    schema: &'static str,
    model: &'static str,
    parameters: ParametersJson<'a>,
    spin_rate_rad_s: f64,
    spin_steps: usize,
    csv: &'static str,
    figures: Vec<&'static str>,
    lifts: Vec<LiftSummary>,
}

/// Writes `equilibrium.csv`, `equilibrium.json` and figures 5-7 into `dir`.
pub fn write_equilibrium_report(
    dir: &Path,
    params: &RideParameters,
    curves: &[EquilibriumCurve],
) -> Result<Vec<PathBuf>> {
    ensure_dir(dir)?;
    let mut written = Vec::new();
    let mut table = CsvTable::new([
        "psi_deg",
        "phi_deg",
        "theta_eq_deg",
        "omega_n_hz",
        "omega_n_over_omega_0",
        "gx_eq",
        "gy_eq",
        "gz_eq",
    ]);
    for c in curves {
        for (phi, s) in c.phi_rad.iter().zip(&c.states) {
            table.push_row(vec![
                tidy_deg(c.psi_rad),
                tidy_deg(*phi),
                s.theta_rad.to_degrees(),
                s.omega_n_rad_s / std::f64::consts::TAU,
                s.omega_ratio,
                s.g_force[0],
                s.g_force[1],
                s.g_force[2],
            ])?;
        }
    }
    let csv_path = dir.join("equilibrium.csv");
    table.write(&csv_path)?;
    written.push(csv_path);

    let json = EquilibriumJson {
        schema: EQUILIBRIUM_SCHEMA,
        model: "instantaneous equilibrium of a point-mass gondola (paper eq. 9, 11, 13)",
        parameters: ParametersJson::new(params),
        spin_rate_rad_s: params.omega_rad_s,
        spin_steps: curves
            .first()
            .map_or(0, |c| c.phi_rad.len().saturating_sub(1)),
        csv: "equilibrium.csv",
        figures: EQUILIBRIUM_FIGURES.to_vec(),
        lifts: summarise_curves(curves),
    };
    let json_path = dir.join("equilibrium.json");
    write_json(&json_path, &json)?;
    written.push(json_path);

    let chart = |title: &str, y_label: &str, f: &dyn Fn(&EquilibriumState) -> f64| {
        let mut ch = Chart::new(
            format!("{title} at Omega = {} rad/s", params.omega_rad_s),
            "spin angle phi (deg)",
            y_label,
        )
        .with_x_range(0.0, 360.0);
        for (i, c) in curves.iter().enumerate() {
            let pts = c
                .phi_rad
                .iter()
                .map(|p| p.to_degrees())
                .zip(c.states.iter().map(f))
                .collect();
            ch = ch.with_series(
                Series::line(format!("psi = {:.0} deg", c.psi_rad.to_degrees()), pts).with_color(i),
            );
        }
        ch
    };
    let figs = [
        chart(
            "instantaneous equilibrium swing angle (eq. 9)",
            "theta_eq (deg)",
            &|s| s.theta_rad.to_degrees(),
        ),
        chart(
            "instantaneous natural frequency (eq. 11)",
            "omega_n / omega_0 (-)",
            &|s| s.omega_ratio,
        ),
        chart("equilibrium vertical g-force (eq. 13)", "Gz_eq (g)", &|s| {
            s.g_force[2]
        }),
    ];
    for (name, fig) in EQUILIBRIUM_FIGURES.iter().zip(figs) {
        let svg = fig.to_svg(900, 520)?;
        let path = dir.join(name);
        write_atomic(&path, svg.as_bytes())?;
        written.push(path);
    }
    Ok(written)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fixed(x: f64, d: u32) -> String {
        let mut b = Vec::new();
        push_fixed(&mut b, x, d);
        String::from_utf8(b).unwrap()
    }

    #[test]
    fn fixed_point_formatting() {
        assert_eq!(fixed(0.0, 6), "0");
        assert_eq!(fixed(-0.0, 6), "0");
        assert_eq!(fixed(-1e-9, 6), "0");
        assert_eq!(fixed(63.5, 6), "63.5");
        assert_eq!(fixed(-2.2400004, 6), "-2.24");
        assert_eq!(fixed(0.0000015, 6), "0.000002");
        assert_eq!(fixed(-12.3456789, 6), "-12.345679");
        assert_eq!(fixed(179.9999999, 6), "180");
        assert_eq!(fixed(1e300, 6).parse::<f64>().unwrap(), 1e300);
        assert_eq!(fixed(f64::NAN, 6), "NaN");
        // Round-trips to within half a unit of the last decimal.
        for &x in &[1.23456789, -0.5, 123456.789012, 7.0e-7] {
            let y: f64 = fixed(x, 6).parse().unwrap();
            assert!((x - y).abs() <= 5e-7 + 1e-15, "{x} {y}");
        }
    }

    #[test]
    fn decimation_keeps_extremes_in_order() {
        let pts: Vec<(f64, f64)> = (0..10_000)
            .map(|i| (i as f64, ((i as f64) * 0.37).sin()))
            .collect();
        let d = decimate_min_max(&pts, 100);
        assert!(d.len() <= 200);
        let max = d.iter().map(|p| p.1).fold(f64::MIN, f64::max);
        let min = d.iter().map(|p| p.1).fold(f64::MAX, f64::min);
        assert_eq!(max, pts.iter().map(|p| p.1).fold(f64::MIN, f64::max));
        assert_eq!(min, pts.iter().map(|p| p.1).fold(f64::MAX, f64::min));
        assert!(d.windows(2).all(|w| w[0].0 < w[1].0));
        assert_eq!(decimate_min_max(&pts[..10], 100).len(), 10);
    }

    #[test]
    fn header_has_five_columns_per_gondola() {
        let h = ride_csv_header(20);
        assert_eq!(h.len(), 103);
        assert_eq!(&h[..4], &["t_s", "psi_deg", "phi_deg", "theta_0_deg"]);
        assert_eq!(h[102], "gz_19");
    }
}
