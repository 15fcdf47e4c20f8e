//! The frame's files of a ride on a reduced frame: `frame.csv` (interface-point deflections
//! over the ride; `frame-<model>.csv` for the other models of a comparison), fig. 16 (the
//! deflection of an interface point along the wheel axis over the ride, every model with a
//! frame, and the flexible model's quasi-static part), the spectrum of the frame's dynamic
//! deflection, and `frame-deflection.svg` (four points and the envelope over all of them).
//!
//! `frame.csv` has `t_s` and, per interface point (in order of angle from the reduced model's
//! x axis), `uz_<point>_mm` (displacement along the wheel axis, + = +z of the reduced model)
//! and `u_<point>_mm` (magnitude of the displacement), with six decimals (1 nm).

use std::path::{Path, PathBuf};

use super::output::{ensure_dir, write_atomic};
use super::plot::{Chart, Series};
use super::ride::{model_style, push_fixed, series as line, write_svg};
use crate::error::Result;
use crate::sim::frame_deflection::FrameSeries;
use crate::sim::model::ModelKind;
use crate::sim::run::{REPORTED_POINT, RideOutcome};

/// File name of the deflection table of the primary model.
pub const FRAME_CSV: &str = "frame.csv";
/// File names of the frame figures.
pub const FRAME_FIGURES: [&str; 3] = [
    "fig16-frame-deflection.svg",
    "frame-spectrum.svg",
    "frame-deflection.svg",
];
/// Axes of the reported displacements.
pub const FRAME_AXES: &str = "reduced model (FE) axes, fixed to the wheel: z = wheel axis (+z = \
                              from the lower towards the upper chords; up with the arm \
                              horizontal), x through the first interface point; mm relative to \
                              the rigidly moving bearing";
/// How the centripetal load is represented.
pub const CENTRIPETAL_LOAD: &str = "rigid translation and angular acceleration of the frame \
                                    exact through M_r; centripetal acceleration omega x (omega \
                                    x x) by the full model's consistent loads T^T M X(E) \
                                    (reduced.json `inertia`)";

/// The frame table of run `i`: `frame.csv` for the primary model, `frame-<model>.csv` else.
pub fn frame_csv_name(i: usize, kind: ModelKind) -> String {
    if i == 0 {
        FRAME_CSV.into()
    } else {
        format!("frame-{}.csv", kind.name())
    }
}

/// Header of `frame.csv` for interface points labelled `labels`.
pub fn frame_csv_header(labels: &[String]) -> Vec<String> {
    let mut h = vec!["t_s".to_string()];
    for l in labels {
        h.push(format!("uz_{l}_mm"));
        h.push(format!("u_{l}_mm"));
    }
    h
}

/// `frame.csv` as bytes.
pub fn frame_csv(labels: &[String], series: &FrameSeries) -> Vec<u8> {
    let mut buf = Vec::with_capacity(series.time_s.len() * (12 + 24 * labels.len()));
    buf.extend_from_slice(frame_csv_header(labels).join(",").as_bytes());
    buf.push(b'\n');
    for (i, &t) in series.time_s.iter().enumerate() {
        push_fixed(&mut buf, t, 6);
        for p in 0..labels.len() {
            buf.push(b',');
            push_fixed(&mut buf, series.axial_m(i, p) * 1e3, 6);
            buf.push(b',');
            push_fixed(&mut buf, series.magnitude_m(i, p) * 1e3, 6);
        }
        buf.push(b'\n');
    }
    buf
}

/// Writes the frame files of `outcome` into `dir` (nothing without a frame); returns the paths.
pub fn write_frame_files(dir: &Path, outcome: &RideOutcome) -> Result<Vec<PathBuf>> {
    let Some(info) = &outcome.frame else {
        return Ok(Vec::new());
    };
    ensure_dir(dir)?;
    let labels = &info.points;
    let mut written = Vec::new();
    for (i, run) in outcome.runs.iter().enumerate() {
        if let Some(series) = &run.samples.frame {
            let path = dir.join(frame_csv_name(i, run.kind));
            write_atomic(&path, &frame_csv(labels, series))?;
            written.push(path);
        }
    }
    let point = labels.get(REPORTED_POINT).cloned().unwrap_or_default();
    write_svg(
        dir,
        FRAME_FIGURES[0],
        &[deflection_chart(outcome, &point)],
        1,
        &mut written,
    )?;
    write_svg(
        dir,
        FRAME_FIGURES[1],
        &[spectrum_chart(outcome, &point)],
        1,
        &mut written,
    )?;
    if let Some(series) = outcome.runs.iter().find_map(|r| r.samples.frame.as_ref()) {
        write_svg(
            dir,
            FRAME_FIGURES[2],
            &envelope_charts(labels, series, outcome.sequence.name()),
            1,
            &mut written,
        )?;
    }
    Ok(written)
}

/// Fig. 16: axial deflection of the reported point over the ride, every model with a frame;
/// the flexible model's quasi-static part too.
fn deflection_chart(outcome: &RideOutcome, point: &str) -> Chart {
    let mut chart = Chart::new(
        format!(
            "frame deflection along the wheel axis at {point} ({})",
            outcome.sequence.name()
        ),
        "time (s)",
        "uz (mm)",
    );
    for run in &outcome.runs {
        let Some(s) = &run.samples.frame else {
            continue;
        };
        let (label, color) = model_style(run.kind);
        let n = s.time_s.len();
        if run.kind == ModelKind::Flexible {
            chart.series.push(
                line(
                    "flexible: quasi-static part",
                    &s.time_s,
                    (0..n).map(|i| 1e3 * s.quasi_static_m[i][REPORTED_POINT][2]),
                )
                .with_color(7),
            );
        }
        let label = if run.kind == ModelKind::Flexible {
            label.to_string()
        } else {
            format!("{label}, quasi-static frame")
        };
        chart.series.push(
            line(
                &label,
                &s.time_s,
                (0..n).map(|i| 1e3 * s.axial_m(i, REPORTED_POINT)),
            )
            .with_color(color),
        );
    }
    chart
}

/// Amplitude spectrum of the dynamic part of the reported point's axial deflection.
fn spectrum_chart(outcome: &RideOutcome, point: &str) -> Chart {
    let mut chart = Chart::new(
        format!("spectrum of the frame's dynamic deflection along the wheel axis at {point}"),
        "frequency (Hz)",
        "amplitude (mm)",
    );
    for run in &outcome.runs {
        let Some(s) = run.frame_metrics.as_ref().and_then(|m| m.spectrum.as_ref()) else {
            continue;
        };
        if run.kind != ModelKind::Flexible {
            continue;
        }
        let (label, color) = model_style(run.kind);
        chart.series.push(
            Series::from_xy(
                format!("{label}, {:.0}-{:.0} s, Hann window", s.start_s, s.end_s),
                &s.frequency_hz,
                &s.amplitude_mm,
            )
            .with_color(color),
        );
    }
    chart
}

/// Four points and the envelope over all points, axial and magnitude.
fn envelope_charts(labels: &[String], series: &FrameSeries, sequence_name: &str) -> Vec<Chart> {
    let t = &series.time_s;
    let np = labels.len();
    let fold = |f: &dyn Fn(usize, usize) -> f64, max: bool| -> Vec<f64> {
        (0..t.len())
            .map(|i| {
                let values = (0..np).map(|p| f(i, p) * 1e3);
                if max {
                    values.fold(f64::NEG_INFINITY, f64::max)
                } else {
                    values.fold(f64::INFINITY, f64::min)
                }
            })
            .collect()
    };
    let axial = |i: usize, p: usize| series.axial_m(i, p);
    let magnitude = |i: usize, p: usize| series.magnitude_m(i, p);
    let shown: Vec<usize> = {
        let mut v: Vec<usize> = (0..4).map(|q| q * np / 4).collect();
        v.dedup();
        v
    };
    let mut uz = Chart::new(
        format!("frame deflection along the wheel axis ({sequence_name})"),
        "time (s)",
        "uz (mm)",
    );
    let mut mag = Chart::new("frame deflection magnitude |u|", "time (s)", "|u| (mm)");
    for (c, &p) in shown.iter().enumerate() {
        uz.series
            .push(line(&labels[p], t, (0..t.len()).map(|i| axial(i, p) * 1e3)).with_color(c + 2));
        mag.series.push(
            line(&labels[p], t, (0..t.len()).map(|i| magnitude(i, p) * 1e3)).with_color(c + 2),
        );
    }
    let (axial_min, axial_max) = (fold(&axial, false), fold(&axial, true));
    let (lo, hi) = legend_room(&axial_min, &axial_max);
    uz = uz
        .with_series(line("envelope (min)", t, axial_min.into_iter()).with_color(0))
        .with_series(line("envelope (max)", t, axial_max.into_iter()).with_color(0))
        .with_y_range(lo, hi);
    let magnitude_max = fold(&magnitude, true);
    let (lo, hi) = legend_room(&[0.0], &magnitude_max);
    mag = mag
        .with_series(line("envelope (max)", t, magnitude_max.into_iter()).with_color(0))
        .with_y_range(lo, hi);
    vec![uz, mag]
}

/// A y range over `lo..hi` values with room above the curves for the legend, which the
/// chart draws in the upper right corner.
fn legend_room(lo: &[f64], hi: &[f64]) -> (f64, f64) {
    let min = lo
        .iter()
        .copied()
        .filter(|v| v.is_finite())
        .fold(f64::INFINITY, f64::min);
    let max = hi
        .iter()
        .copied()
        .filter(|v| v.is_finite())
        .fold(f64::NEG_INFINITY, f64::max);
    if !(min.is_finite() && max.is_finite()) {
        return (-1.0, 1.0);
    }
    let span = (max - min).max(1e-3 * max.abs().max(1.0));
    (min - 0.05 * span, max + 1.0 * span)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn csv_has_two_columns_per_point_in_mm() {
        let labels = vec!["a".to_string(), "b".to_string()];
        let d = vec![
            vec![[0.0, 0.0, -0.001], [0.003, 0.0, 0.004]],
            vec![[0.0; 3], [0.0; 3]],
        ];
        let s = FrameSeries {
            time_s: vec![0.0, 0.5],
            displacement_m: d.clone(),
            quasi_static_m: d,
        };
        let text = String::from_utf8(frame_csv(&labels, &s)).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines[0], "t_s,uz_a_mm,u_a_mm,uz_b_mm,u_b_mm");
        assert_eq!(lines[1], "0,-1,1,4,5");
        assert_eq!(lines[2], "0.5,0,0,0,0");
    }
}
