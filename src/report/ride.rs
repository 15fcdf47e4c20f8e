//! Ride-simulation reports: `ride.csv` (one per model), `ride.json` and the paper's figures 4,
//! 14 and 15 (every model overlaid) for `simulate`; `equilibrium.csv`, `equilibrium.json` and
//! figures 5, 6 and 7 for `equilibrium`. The frame's files are in [`super::ride_frame`], the
//! comparison table in [`super::ride_compare`].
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
use crate::sim::compare::ModelDifference;
use crate::sim::equilibrium::{EquilibriumCurve, EquilibriumState};
use crate::sim::extremes::WindowExtremes;
use crate::sim::frame_metrics::FrameMetrics;
use crate::sim::gondola::GondolaBody;
use crate::sim::model::ModelKind;
use crate::sim::params::RideParameters;
use crate::sim::ride::RideSamples;
use crate::sim::run::{FrameInfo, ModelRun, RideOutcome, SolverInfo};
use crate::sim::sequence::{RideSequence, SequenceSpec};

/// Schema tag of `ride.json`.
pub const RIDE_SCHEMA: &str = "enterprise-modal/ride/v2";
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
    hinge_damping_n_m_s_per_deg: f64,
    passenger_at_centre_of_mass: bool,
    note: &'static str,
}

impl<'a> ParametersJson<'a> {
    fn new(p: &'a RideParameters) -> Self {
        Self {
            values: p,
            omega_0_rad_s: p.omega_0_rad_s(),
            hinge_damping_n_m_s_per_rad: p.hinge_damping_n_m_s_per_rad(),
            hinge_damping_n_m_s_per_deg: p.hinge_damping_n_m_s_per_rad().to_radians(),
            passenger_at_centre_of_mass: p.passenger_at_centre_of_mass(),
            note: "D_m and H_m are not published; the defaults are plausible choices (models/ride/README.md)",
        }
    }
}

#[derive(Serialize)]
struct GondolaJson<'a> {
    #[serde(flatten)]
    body: &'a GondolaBody,
    source: &'a str,
    hinge_inertia_kg_m2: f64,
    pendulum_frequency_hz: f64,
    axes: &'static str,
    used_by: &'static str,
}

#[derive(Serialize)]
struct PassengerJson {
    analytical_distance_from_hinge_m: f64,
    multibody_point_m: [f64; 3],
    frame: &'static str,
}

#[derive(Serialize)]
struct OutputJson {
    csv: String,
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

#[derive(Serialize)]
struct ModelJson<'a> {
    model: ModelKind,
    description: &'a str,
    csv: String,
    frame_csv: Option<String>,
    solver: &'a SolverInfo,
    extremes: ExtremesJson,
    frame: Option<&'a FrameMetrics>,
}

#[derive(Serialize)]
struct FrameJson<'a> {
    #[serde(flatten)]
    info: &'a FrameInfo,
    axes: &'static str,
    centripetal_load: &'static str,
    csv: &'static str,
    figures: Vec<&'static str>,
}

#[derive(Serialize)]
struct RideJson<'a> {
    schema: &'static str,
    model: ModelKind,
    description: &'a str,
    sequence: SequenceJson<'a>,
    parameters: ParametersJson<'a>,
    gondola: GondolaJson<'a>,
    passenger_point: PassengerJson,
    solver: &'a SolverInfo,
    output: OutputJson,
    extremes: ExtremesJson,
    #[serde(skip_serializing_if = "Option::is_none")]
    frame: Option<FrameJson<'a>>,
    models: Vec<ModelJson<'a>>,
    comparison: &'a [ModelDifference],
    notes: &'a [String],
}

/// File names of the `simulate` figures.
pub const RIDE_FIGURES: [&str; 3] = [
    "fig04-sequence.svg",
    "fig14-swing.svg",
    "fig15-g-forces.svg",
];

/// The `ride.csv` of run `i` of a ride: `ride.csv` for the first (primary) model,
/// `ride-<model>.csv` for the others.
pub fn ride_csv_name(i: usize, kind: ModelKind) -> String {
    if i == 0 {
        "ride.csv".into()
    } else {
        format!("ride-{}.csv", kind.name())
    }
}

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
    // The CSV files' 6 decimals get their own copy with the scale a constant, so that the
    // divisions by it are multiplications.
    match decimals.min(9) {
        6 => push_fixed_with(buf, x, 6),
        d => push_fixed_with(buf, x, d),
    }
}

#[inline(always)]
fn push_fixed_with(buf: &mut Vec<u8>, x: f64, decimals: u32) {
    use std::io::Write as _;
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

pub(crate) fn smooth_series(label: &str, x: &[f64], y: impl Iterator<Item = f64>) -> Series {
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

/// Writes every file of a ride into `dir`: the ride CSVs (on a second thread: they are most
/// of the output), `ride.json`, the figures, the frame's files and the comparison table.
/// `gondola_source` names the gondola file. Returns the paths written.
pub fn write_ride_report(
    dir: &Path,
    outcome: &RideOutcome,
    gondola_source: &str,
) -> Result<Vec<PathBuf>> {
    if outcome.runs.is_empty()
        || outcome.runs[0].samples.gondolas.is_empty()
        || outcome.runs[0].samples.time_s.is_empty()
    {
        return Err(Error::analysis(
            "the ride report needs at least one model, one gondola and one sample",
        ));
    }
    ensure_dir(dir)?;
    let (csvs, rest) = std::thread::scope(|scope| {
        let csv = scope.spawn(|| -> Result<Vec<PathBuf>> {
            let mut written = Vec::new();
            for (i, run) in outcome.runs.iter().enumerate() {
                let path = dir.join(ride_csv_name(i, run.kind));
                write_atomic(&path, &ride_csv(&run.samples))?;
                written.push(path);
            }
            Ok(written)
        });
        let rest = (|| -> Result<Vec<PathBuf>> {
            let mut written = vec![write_ride_json(dir, outcome, gondola_source)?];
            written.extend(write_ride_figures(dir, outcome)?);
            written.extend(super::ride_frame::write_frame_files(dir, outcome)?);
            written.extend(super::ride_compare::write_comparison(dir, outcome)?);
            Ok(written)
        })();
        let csv = csv
            .join()
            .unwrap_or_else(|_| Err(Error::analysis("writing ride.csv failed (thread panicked)")));
        (csv, rest)
    });
    let mut written = csvs?;
    written.extend(rest?);
    Ok(written)
}

fn model_json<'a>(i: usize, run: &'a ModelRun) -> ModelJson<'a> {
    ModelJson {
        model: run.kind,
        description: &run.name,
        csv: ride_csv_name(i, run.kind),
        frame_csv: run
            .samples
            .frame
            .as_ref()
            .map(|_| super::ride_frame::frame_csv_name(i, run.kind)),
        solver: &run.solver,
        extremes: ExtremesJson {
            ride: run.ride_extremes,
            upright: run.upright_extremes,
        },
        frame: run.frame_metrics.as_ref(),
    }
}

/// Writes `ride.json`; returns its path.
fn write_ride_json(dir: &Path, outcome: &RideOutcome, gondola_source: &str) -> Result<PathBuf> {
    let primary = &outcome.runs[0];
    let n = primary.samples.gondolas.len();
    let p = &outcome.params;
    let json = RideJson {
        schema: RIDE_SCHEMA,
        model: primary.kind,
        description: &primary.name,
        sequence: SequenceJson::new(&outcome.sequence),
        parameters: ParametersJson::new(p),
        gondola: GondolaJson {
            body: &outcome.gondola,
            source: gondola_source,
            hinge_inertia_kg_m2: outcome.gondola.hinge_inertia_kg_m2(),
            pendulum_frequency_hz: outcome.gondola.pendulum_frequency_rad_s(p.g_m_s2)
                / std::f64::consts::TAU,
            axes: "frame 3 at theta = 0 from the hinge-line midpoint: x radially out, y along \
                   the hinge line, z along the wheel axis",
            used_by: "the rigid and flexible multibody models (the analytical model is the point \
                      mass of the ride parameters)",
        },
        passenger_point: PassengerJson {
            analytical_distance_from_hinge_m: p.passenger_from_hinge_m,
            multibody_point_m: outcome.gondola.passenger_m,
            frame: "P: x forward (-y3), y left (x3), z up (z3); g-forces are (a - g) / g",
        },
        solver: &primary.solver,
        output: OutputJson {
            csv: ride_csv_name(0, primary.kind),
            rate_hz: outcome.output_rate_hz,
            samples: primary.samples.time_s.len(),
            gondolas: n,
            columns: ride_csv_header(n),
            figures: RIDE_FIGURES.to_vec(),
        },
        extremes: ExtremesJson {
            ride: primary.ride_extremes,
            upright: primary.upright_extremes,
        },
        frame: outcome.frame.as_ref().map(|info| FrameJson {
            info,
            axes: super::ride_frame::FRAME_AXES,
            centripetal_load: super::ride_frame::CENTRIPETAL_LOAD,
            csv: super::ride_frame::FRAME_CSV,
            figures: super::ride_frame::FRAME_FIGURES.to_vec(),
        }),
        models: outcome
            .runs
            .iter()
            .enumerate()
            .map(|(i, r)| model_json(i, r))
            .collect(),
        comparison: &outcome.differences,
        notes: &outcome.notes,
    };
    let path = dir.join("ride.json");
    write_json(&path, &json)?;
    Ok(path)
}

/// Legend label and palette index of a model's curves.
pub(crate) fn model_style(kind: ModelKind) -> (&'static str, usize) {
    match kind {
        ModelKind::Analytical => ("analytical (eq. 7)", 0),
        ModelKind::Rigid => ("rigid multibody", 2),
        ModelKind::Flexible => ("flexible multibody", 1),
    }
}

/// Writes figures 4, 14 and 15; returns the paths.
fn write_ride_figures(dir: &Path, outcome: &RideOutcome) -> Result<Vec<PathBuf>> {
    let mut written = Vec::new();
    let primary = &outcome.runs[0];
    let t = &primary.samples.time_s;
    let d = &primary.samples.drive;
    let name = outcome.sequence.name();
    let fig4 = [
        Chart::new(format!("spin angle phi ({name})"), "time (s)", "phi (rad)")
            .with_series(smooth_series("phi", t, d.iter().map(|x| x.phi))),
        Chart::new(format!("lift angle psi ({name})"), "time (s)", "psi (deg)").with_series(
            smooth_series("psi", t, d.iter().map(|x| x.psi.to_degrees())),
        ),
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
    write_svg(
        dir,
        RIDE_FIGURES[1],
        &swing_figure(outcome),
        1,
        &mut written,
    )?;
    write_svg(
        dir,
        RIDE_FIGURES[2],
        &g_force_figure(outcome),
        1,
        &mut written,
    )?;
    Ok(written)
}

/// Fig. 14: swing angle of gondola 0 and its derivatives for every model, with the
/// equilibrium angle.
fn swing_figure(outcome: &RideOutcome) -> Vec<Chart> {
    let eq = &outcome.equilibrium;
    let te = &outcome.equilibrium_times;
    let mut charts = [
        Chart::new("swing angle, gondola 0", "time (s)", "theta (deg)").with_series(
            smooth_series(
                "instantaneous equilibrium (eq. 9)",
                te,
                eq.iter()
                    .map(|s| s.map_or(f64::NAN, |s| s.theta_rad.to_degrees())),
            )
            .with_color(7),
        ),
        Chart::new("swing rate, gondola 0", "time (s)", "thetad (deg/s)"),
        Chart::new(
            "swing acceleration, gondola 0",
            "time (s)",
            "thetadd (deg/s2)",
        ),
    ];
    for run in &outcome.runs {
        let (label, color) = model_style(run.kind);
        let g0 = &run.samples.gondolas[0];
        let t = &run.samples.time_s;
        let values: [&Vec<f64>; 3] = [&g0.theta_rad, &g0.theta_dot_rad_s, &g0.theta_ddot_rad_s2];
        for (chart, v) in charts.iter_mut().zip(values) {
            chart
                .series
                .push(series(label, t, v.iter().map(|x| x.to_degrees())).with_color(color));
        }
    }
    charts.to_vec()
}

/// Fig. 15: passenger g-forces of gondola 0 for every model, with the equilibrium values of
/// eq. (13).
fn g_force_figure(outcome: &RideOutcome) -> Vec<Chart> {
    let eq = &outcome.equilibrium;
    let te = &outcome.equilibrium_times;
    let names = ["Gx (forward)", "Gy (left)", "Gz (up)"];
    (0..3)
        .map(|c| {
            let values = outcome
                .runs
                .iter()
                .flat_map(|r| r.samples.gondolas[0].g_force[c].iter())
                .chain(eq.iter().filter_map(|s| s.as_ref()).map(|s| &s.g_force[c]));
            let (lo, hi) = values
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
            let mut chart = Chart::new(
                format!("passenger g-force {}, gondola 0", names[c]),
                "time (s)",
                format!("{} (g)", &names[c][..2]),
            )
            .with_series(
                smooth_series(
                    "equilibrium (eq. 13)",
                    te,
                    eq.iter().map(|s| s.map_or(f64::NAN, |s| s.g_force[c])),
                )
                .with_color(7),
            );
            for run in &outcome.runs {
                let (label, color) = model_style(run.kind);
                chart = chart.with_series(
                    series(
                        label,
                        &run.samples.time_s,
                        run.samples.gondolas[0].g_force[c].iter().copied(),
                    )
                    .with_color(color),
                );
            }
            chart.with_y_range(lo, hi)
        })
        .collect()
}

pub(crate) fn write_svg(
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
/// deg), so that a lift of 30 deg reports 30, not 29.999999999999996.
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
