//! Files of `simulate --frame`: `frame.csv` (interface-point deflections over the ride),
//! `frame-deflection.svg`, and the `frame` object of `ride.json`.
//!
//! `frame.csv` has `t_s` and, per interface point (in order of angle from the reduced model's
//! x axis), `uz_<point>_mm` (displacement along the wheel axis, + = +z of the reduced model)
//! and `u_<point>_mm` (magnitude of the displacement), with six decimals (1 nm).

use std::path::{Path, PathBuf};

use serde::Serialize;

use super::output::{ensure_dir, write_atomic};
use super::plot::{Chart, render_grid};
use super::ride::{push_fixed, series as line};
use crate::error::Result;
use crate::sim::frame_deflection::{FrameDeflection, FrameExtreme, FrameSeries};

/// File name of the deflection table.
pub const FRAME_CSV: &str = "frame.csv";
/// File name of the deflection figure.
pub const FRAME_FIGURE: &str = "frame-deflection.svg";

/// The `frame` object of `ride.json`.
#[derive(Debug, Clone, Serialize)]
pub struct FrameSummary {
    /// The reduced model file, as given.
    pub reduced_model: String,
    /// How the deflection was computed.
    pub method: String,
    /// Reduction method of the file.
    pub reduction: String,
    /// DOFs of the supported reduced model.
    pub supported_dofs: usize,
    /// Axes of the reported displacements.
    pub axes: &'static str,
    /// How simulator gondolas map to interface points.
    pub gondola_mapping: String,
    /// The two interface points each simulator gondola (0, 1, ...) hangs from.
    pub hangs_from: Vec<[String; 2]>,
    /// How the centripetal inertia of the frame is represented.
    pub centripetal_load: &'static str,
    /// Largest displacement magnitude over the ride and the interface points.
    pub max_deflection: Option<FrameExtreme>,
    /// Largest displacement along +z (wheel axis).
    pub max_axial: Option<FrameExtreme>,
    /// Most negative displacement along z.
    pub min_axial: Option<FrameExtreme>,
    /// Output files.
    pub csv: &'static str,
    /// Figure.
    pub figure: &'static str,
    /// Things to know (mass or gravity of the reduced model differing from the ride's).
    pub notes: Vec<String>,
}

impl FrameSummary {
    /// The summary of `series` computed with `model` from the file `reduced_model`.
    pub fn new(
        model: &FrameDeflection,
        reduction: String,
        reduced_model: String,
        series: &FrameSeries,
        notes: Vec<String>,
    ) -> Self {
        let points = model.points();
        let extremes = series.extremes(points);
        let n = model.gondola_count();
        Self {
            reduced_model,
            method: model.description().to_string(),
            reduction,
            supported_dofs: model.supported_dofs(),
            axes: "reduced model (FE) axes, fixed to the wheel: z = wheel axis (+z = from the \
                   lower towards the upper chords; up with the arm horizontal), x through the \
                   first interface point; mm relative to the rigidly moving bearing",
            gondola_mapping: format!(
                "model axes = wheel frame 2 rotated about z by {:.4} deg; simulator gondola k \
                 (spin phase phi + 2 pi k / {n}) hangs between the interface points \
                 (n - k) mod n and (n - k + 1) mod n in angle order, i.e. FE gondola \
                 (n - k) mod n; half of its hinge force on each",
                model
                    .wheel_to_model()
                    .column(0)
                    .y
                    .atan2(model.wheel_to_model().column(0).x)
                    .to_degrees()
            ),
            hangs_from: (0..n)
                .map(|k| model.hangs_from(k).map(|p| points[p].label.clone()))
                .collect(),
            centripetal_load: "rigid translation and angular acceleration of the frame exact \
                               through M_r; centripetal acceleration omega x (omega x x) by the \
                               full model's consistent loads T^T M X(E) (reduced.json `inertia`); \
                               gyroscopic moments of the members left out",
            max_deflection: extremes.as_ref().map(|e| e.max_deflection.clone()),
            max_axial: extremes.as_ref().map(|e| e.max_axial.clone()),
            min_axial: extremes.as_ref().map(|e| e.min_axial.clone()),
            csv: FRAME_CSV,
            figure: FRAME_FIGURE,
            notes,
        }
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

/// Writes `frame.csv` and `frame-deflection.svg` into `dir`; returns the paths.
pub fn write_frame_files(
    dir: &Path,
    model: &FrameDeflection,
    series: &FrameSeries,
    sequence_name: &str,
) -> Result<Vec<PathBuf>> {
    ensure_dir(dir)?;
    let labels: Vec<String> = model.points().iter().map(|p| p.label.clone()).collect();
    let csv_path = dir.join(FRAME_CSV);
    write_atomic(&csv_path, &frame_csv(&labels, series))?;

    let t = &series.time_s;
    let np = labels.len();
    let fold = |f: &dyn Fn(usize, usize) -> f64, max: bool| -> Vec<f64> {
        (0..t.len())
            .map(|i| {
                (0..np).map(|p| f(i, p) * 1e3).fold(
                    if max {
                        f64::NEG_INFINITY
                    } else {
                        f64::INFINITY
                    },
                    |a, v| if max { a.max(v) } else { a.min(v) },
                )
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
    for (c, &p) in shown.iter().enumerate() {
        uz = uz.with_series(
            line(&labels[p], t, (0..t.len()).map(|i| axial(i, p) * 1e3)).with_color(c + 2),
        );
    }
    let (axial_min, axial_max) = (fold(&axial, false), fold(&axial, true));
    let (lo, hi) = legend_room(&axial_min, &axial_max);
    uz = uz
        .with_series(line("envelope (min)", t, axial_min.into_iter()).with_color(0))
        .with_series(line("envelope (max)", t, axial_max.into_iter()).with_color(0))
        .with_y_range(lo, hi);
    let mut mag = Chart::new("frame deflection magnitude |u|", "time (s)", "|u| (mm)");
    for (c, &p) in shown.iter().enumerate() {
        mag = mag.with_series(
            line(&labels[p], t, (0..t.len()).map(|i| magnitude(i, p) * 1e3)).with_color(c + 2),
        );
    }
    let magnitude_max = fold(&magnitude, true);
    let (lo, hi) = legend_room(&[0.0], &magnitude_max);
    mag = mag
        .with_series(line("envelope (max)", t, magnitude_max.into_iter()).with_color(0))
        .with_y_range(lo, hi);
    let svg = render_grid(&[uz, mag], 1, 1200, 760)?;
    let fig_path = dir.join(FRAME_FIGURE);
    write_atomic(&fig_path, svg.as_bytes())?;
    Ok(vec![csv_path, fig_path])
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
        let s = FrameSeries {
            time_s: vec![0.0, 0.5],
            displacement_m: vec![
                vec![[0.0, 0.0, -0.001], [0.003, 0.0, 0.004]],
                vec![[0.0; 3], [0.0; 3]],
            ],
        };
        let text = String::from_utf8(frame_csv(&labels, &s)).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines[0], "t_s,uz_a_mm,u_a_mm,uz_b_mm,u_b_mm");
        assert_eq!(lines[1], "0,-1,1,4,5");
        assert_eq!(lines[2], "0.5,0,0,0,0");
    }
}
