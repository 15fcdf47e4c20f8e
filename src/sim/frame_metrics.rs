//! Figures of merit of a frame's deflection over a ride, as the paper quotes them (section 7,
//! fig. 16): the static deflection at the start, the once-per-revolution change and the frame's
//! own (dynamic) vibration of an interface point in the upright phase, and the spectrum of the
//! dynamic part.
//!
//! The dynamic part is the deflection minus its quasi-static part (the static response to the
//! loads of the same instant, [`super::model::FrameSample`]): zero for a rigid-frame model, the
//! frame's vibration for the flexible one. The once-per-revolution amplitude is the least-
//! squares fit of `a + b cos phi + c sin phi` to the axial deflection over the window (`phi`
//! the spin angle), `sqrt(b^2 + c^2)`.

use realfft::RealFftPlanner;
use serde::Serialize;

use super::frame_deflection::{FrameExtremes, FrameSeries};
use super::frame_interface::InterfacePoint;
use super::sequence::Drive;

/// The upright-phase figures of one interface point, mm.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct WindowMetrics {
    /// Window start, s.
    pub start_s: f64,
    /// Window end, s.
    pub end_s: f64,
    /// Mean axial deflection at the point, mm.
    pub mean_axial_mm: f64,
    /// Amplitude of the once-per-revolution part of the axial deflection at the point, mm.
    pub once_per_revolution_amplitude_mm: f64,
    /// Peak-to-peak of the quasi-static axial deflection at the point, mm.
    pub quasi_static_peak_to_peak_mm: f64,
    /// Largest |dynamic part| of the axial deflection at the point, mm.
    pub dynamic_max_mm: f64,
    /// RMS of the dynamic part at the point, mm.
    pub dynamic_rms_mm: f64,
    /// Largest once-per-revolution amplitude over all interface points, mm.
    pub once_per_revolution_amplitude_max_mm: f64,
    /// Largest |dynamic part| over all interface points, mm.
    pub dynamic_max_all_points_mm: f64,
}

/// Amplitude spectrum (Hann window, mean removed) of the dynamic axial deflection.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Spectrum {
    /// Window start, s.
    pub start_s: f64,
    /// Window end, s.
    pub end_s: f64,
    /// Frequencies, Hz.
    pub frequency_hz: Vec<f64>,
    /// Single-sided amplitude, mm.
    pub amplitude_mm: Vec<f64>,
    /// Frequency of the largest line, Hz.
    pub peak_frequency_hz: f64,
    /// Its amplitude, mm.
    pub peak_amplitude_mm: f64,
}

/// Everything reported about a frame's deflection over a ride.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FrameMetrics {
    /// The interface point of the single-point figures.
    pub point: String,
    /// Axial deflection at t = 0 at the point, mm.
    pub static_axial_mm: f64,
    /// Mean axial deflection at t = 0 over all points, mm.
    pub static_mean_axial_mm: f64,
    /// Figures of the upright phase, if the sequence has one.
    pub upright: Option<WindowMetrics>,
    /// Extremes over the ride and all points.
    pub extremes: Option<FrameExtremes>,
    /// Spectrum of the dynamic part at the point (upright phase, else the whole ride).
    pub spectrum: Option<Spectrum>,
}

/// The figures of `series` (sampled with the prescribed motions `drives`), the single-point
/// figures for point `point` of `points`; `upright` is the upright phase, if any.
pub fn frame_metrics(
    series: &FrameSeries,
    drives: &[Drive],
    points: &[InterfacePoint],
    point: usize,
    upright: Option<(f64, f64)>,
) -> Option<FrameMetrics> {
    let n = series.time_s.len();
    if n == 0 || points.is_empty() || point >= points.len() {
        return None;
    }
    let np = points.len();
    let static_mean = (0..np).map(|p| series.axial_m(0, p)).sum::<f64>() / np as f64;
    let window = upright.map(|(a, b)| window_metrics(series, drives, point, a, b));
    let (a, b) = upright.unwrap_or((series.time_s[0], series.time_s[n - 1]));
    Some(FrameMetrics {
        point: points[point].label.clone(),
        static_axial_mm: 1e3 * series.axial_m(0, point),
        static_mean_axial_mm: 1e3 * static_mean,
        upright: window,
        extremes: series.extremes(points),
        spectrum: spectrum(series, point, a, b),
    })
}

fn indices(series: &FrameSeries, a: f64, b: f64) -> Vec<usize> {
    (0..series.time_s.len())
        .filter(|&i| series.time_s[i] >= a && series.time_s[i] <= b)
        .collect()
}

/// Amplitude of the least-squares fit `c0 + c1 cos phi + c2 sin phi` to `y`.
pub fn once_per_revolution(phi: &[f64], y: &[f64]) -> f64 {
    // Normal equations of the 3-parameter fit.
    let mut a = [[0.0; 3]; 3];
    let mut r = [0.0; 3];
    for (&p, &v) in phi.iter().zip(y) {
        let basis = [1.0, p.cos(), p.sin()];
        for i in 0..3 {
            r[i] += basis[i] * v;
            for j in 0..3 {
                a[i][j] += basis[i] * basis[j];
            }
        }
    }
    let mut flat: Vec<f64> = a.iter().flatten().copied().collect();
    if flat[4] * flat[8] < 1e-12 * flat[0] * flat[0] {
        return 0.0;
    }
    let c = super::flexible::solve_dense(&mut flat, r.to_vec(), 3);
    c[1].hypot(c[2])
}

fn window_metrics(
    series: &FrameSeries,
    drives: &[Drive],
    point: usize,
    a: f64,
    b: f64,
) -> WindowMetrics {
    let idx = indices(series, a, b);
    let np = series.displacement_m.first().map_or(0, Vec::len);
    let phi: Vec<f64> = idx.iter().map(|&i| drives[i].phi).collect();
    let axial = |p: usize| -> Vec<f64> { idx.iter().map(|&i| series.axial_m(i, p)).collect() };
    let dynamic =
        |p: usize| -> Vec<f64> { idx.iter().map(|&i| series.dynamic_axial_m(i, p)).collect() };
    let max_abs = |v: &[f64]| v.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    let uz = axial(point);
    let qs: Vec<f64> = idx
        .iter()
        .map(|&i| series.quasi_static_m[i][point][2])
        .collect();
    let dy = dynamic(point);
    let len = uz.len().max(1) as f64;
    let (lo, hi) = qs
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), &v| {
            (l.min(v), h.max(v))
        });
    WindowMetrics {
        start_s: a,
        end_s: b,
        mean_axial_mm: 1e3 * uz.iter().sum::<f64>() / len,
        once_per_revolution_amplitude_mm: 1e3 * once_per_revolution(&phi, &uz),
        quasi_static_peak_to_peak_mm: if qs.is_empty() { 0.0 } else { 1e3 * (hi - lo) },
        dynamic_max_mm: 1e3 * max_abs(&dy),
        dynamic_rms_mm: 1e3 * (dy.iter().map(|v| v * v).sum::<f64>() / len).sqrt(),
        once_per_revolution_amplitude_max_mm: 1e3
            * (0..np)
                .map(|p| once_per_revolution(&phi, &axial(p)))
                .fold(0.0, f64::max),
        dynamic_max_all_points_mm: 1e3 * (0..np).map(|p| max_abs(&dynamic(p))).fold(0.0, f64::max),
    }
}

/// The amplitude spectrum of the dynamic axial deflection of `point` over `[a, b]` (uniformly
/// sampled output assumed; the window is the samples inside it).
fn spectrum(series: &FrameSeries, point: usize, a: f64, b: f64) -> Option<Spectrum> {
    let idx = indices(series, a, b);
    let n = idx.len();
    if n < 8 {
        return None;
    }
    let dt = (series.time_s[idx[n - 1]] - series.time_s[idx[0]]) / (n - 1) as f64;
    if dt.is_nan() || dt <= 0.0 {
        return None;
    }
    let mut x: Vec<f64> = idx
        .iter()
        .map(|&i| series.dynamic_axial_m(i, point))
        .collect();
    let mean = x.iter().sum::<f64>() / n as f64;
    let w = crate::signal::window::Window::Hann.coefficients(n);
    let sum_w: f64 = w.iter().sum();
    for (v, wi) in x.iter_mut().zip(&w) {
        *v = (*v - mean) * wi;
    }
    let fft = RealFftPlanner::<f64>::new().plan_fft_forward(n);
    let mut out = fft.make_output_vec();
    fft.process(&mut x, &mut out).ok()?;
    let frequency_hz: Vec<f64> = (0..out.len()).map(|k| k as f64 / (n as f64 * dt)).collect();
    let amplitude_mm: Vec<f64> = out
        .iter()
        .enumerate()
        .map(|(k, c)| {
            let one_sided = if k == 0 || (n.is_multiple_of(2) && k == out.len() - 1) {
                1.0
            } else {
                2.0
            };
            1e3 * one_sided * c.norm() / sum_w
        })
        .collect();
    let (peak, amp) =
        amplitude_mm
            .iter()
            .enumerate()
            .skip(1)
            .fold(
                (0, 0.0),
                |(bi, bv), (i, &v)| if v > bv { (i, v) } else { (bi, bv) },
            );
    Some(Spectrum {
        start_s: a,
        end_s: b,
        peak_frequency_hz: frequency_hz[peak],
        peak_amplitude_mm: amp,
        frequency_hz,
        amplitude_mm,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn once_per_revolution_fit_and_spectrum_recover_synthetic_amplitudes() {
        // uz = -2 mm + 2.5 mm cos(phi + 0.3) + 0.4 mm sin(2 pi 3.1 t) (dynamic part only the
        // last term), phi = 1.55 t.
        let rate = 20.0;
        let times: Vec<f64> = (0..=960).map(|i| i as f64 / rate).collect();
        let mut series = FrameSeries::default();
        let mut drives = Vec::new();
        for &t in &times {
            let phi = 1.55 * t;
            let dynamic = 0.4e-3 * (std::f64::consts::TAU * 3.1 * t).sin();
            let qs = -2e-3 + 2.5e-3 * (phi + 0.3).cos();
            series.push(
                t,
                crate::sim::model::FrameSample {
                    displacement_m: vec![[0.0, 0.0, qs + dynamic]],
                    quasi_static_m: vec![[0.0, 0.0, qs]],
                },
            );
            drives.push(Drive {
                phi,
                ..Drive::default()
            });
        }
        let points = vec![InterfacePoint {
            node: 1,
            label: "p".into(),
            xyz_m: [7.3, 0.0, 0.0],
        }];
        let m = frame_metrics(&series, &drives, &points, 0, Some((0.0, 48.0))).unwrap();
        let w = m.upright.unwrap();
        assert!(
            (w.once_per_revolution_amplitude_mm - 2.5).abs() < 0.02,
            "{w:?}"
        );
        assert!((w.dynamic_max_mm - 0.4).abs() < 1e-3, "{w:?}");
        assert!((w.quasi_static_peak_to_peak_mm - 5.0).abs() < 0.01, "{w:?}");
        let s = m.spectrum.unwrap();
        assert!(
            (s.peak_frequency_hz - 3.1).abs() < 0.03,
            "{}",
            s.peak_frequency_hz
        );
        assert!(
            (s.peak_amplitude_mm - 0.4).abs() < 0.03,
            "{}",
            s.peak_amplitude_mm
        );
    }
}
