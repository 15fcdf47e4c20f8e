//! Differences between the models of one ride (a ride run with several models): the largest
//! difference in swing angle and in each g-force component over all gondolas and samples, and
//! in the frame's axial deflection, for every pair of models.

use serde::Serialize;

use super::model::ModelKind;
use super::ride::RideSamples;

/// The largest difference of one quantity: value, when and where.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct LargestDifference {
    /// `|a - b|` (deg for theta, g for the g-forces, mm for the deflection).
    pub value: f64,
    /// Time, s.
    pub t_s: f64,
    /// Gondola (or interface point) index.
    pub index: usize,
}

/// The differences of model `a` from model `b` over one ride.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ModelDifference {
    /// The model compared.
    pub a: ModelKind,
    /// The model it is compared with.
    pub b: ModelKind,
    /// Swing angle, deg.
    pub theta_deg: LargestDifference,
    /// Swing rate, deg/s.
    pub theta_dot_deg_s: LargestDifference,
    /// Gx, Gy, Gz, g.
    pub g_force: [LargestDifference; 3],
    /// Axial frame deflection, mm (both models with a frame).
    pub frame_axial_mm: Option<LargestDifference>,
}

fn largest(values: impl Iterator<Item = (f64, f64, usize)>) -> LargestDifference {
    values.fold(
        LargestDifference {
            value: 0.0,
            t_s: 0.0,
            index: 0,
        },
        |best, (v, t, i)| {
            if v > best.value {
                LargestDifference {
                    value: v,
                    t_s: t,
                    index: i,
                }
            } else {
                best
            }
        },
    )
}

/// The differences of `a` from `b`, sampled at the same times.
pub fn difference(a: (ModelKind, &RideSamples), b: (ModelKind, &RideSamples)) -> ModelDifference {
    let (sa, sb) = (a.1, b.1);
    let t = &sa.time_s;
    let over = |f: &dyn Fn(usize, usize) -> f64| {
        largest(
            (0..sa.gondolas.len())
                .flat_map(|k| (0..t.len()).map(move |i| (k, i)))
                .map(|(k, i)| (f(k, i).abs(), t[i], k)),
        )
    };
    let theta_deg =
        over(&|k, i| (sa.gondolas[k].theta_rad[i] - sb.gondolas[k].theta_rad[i]).to_degrees());
    let theta_dot_deg_s = over(&|k, i| {
        (sa.gondolas[k].theta_dot_rad_s[i] - sb.gondolas[k].theta_dot_rad_s[i]).to_degrees()
    });
    let g_force = [0, 1, 2]
        .map(|c| over(&|k, i| sa.gondolas[k].g_force[c][i] - sb.gondolas[k].g_force[c][i]));
    let frame_axial_mm = match (&sa.frame, &sb.frame) {
        (Some(fa), Some(fb)) => {
            let np = fa.displacement_m.first().map_or(0, Vec::len);
            Some(largest(
                (0..np)
                    .flat_map(|p| (0..fa.time_s.len()).map(move |i| (p, i)))
                    .map(|(p, i)| {
                        (
                            1e3 * (fa.axial_m(i, p) - fb.axial_m(i, p)).abs(),
                            fa.time_s[i],
                            p,
                        )
                    }),
            ))
        }
        _ => None,
    };
    ModelDifference {
        a: a.0,
        b: b.0,
        theta_deg,
        theta_dot_deg_s,
        g_force,
        frame_axial_mm,
    }
}
