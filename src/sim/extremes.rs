//! Extremes of the swing angle and of each g-force component over a time window of the ride.
//!
//! The window is scanned at the output samples plus both one-sided limits at every
//! discontinuity of the sequence (the g-forces jump where the prescribed accelerations step).
//! Every discrete local maximum whose optimistic peak estimate (the vertex of the parabola
//! through it and its neighbours plus a bound from the third differences, or the sample plus a
//! bound from the second differences next to a discontinuity) could beat the best refined
//! value is refined by Brent's method on the dense output between its neighbouring samples,
//! inside its own segment. The reported extremes therefore do not depend
//! on the output rate (to about 1e-9 of the bracket), as a test checks.

use serde::Serialize;

use super::model::{GondolaOutput, RideModel};
use super::ride::{RideSamples, RideSolution};
use super::sequence::RideSequence;

/// One extreme value: where and for which gondola it occurs.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Extreme {
    /// The value (deg for theta, g for the g-forces).
    pub value: f64,
    /// Time, s.
    pub t_s: f64,
    /// Gondola index.
    pub gondola: usize,
}

/// Minimum and maximum.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Range {
    /// Smallest value.
    pub min: Extreme,
    /// Largest value.
    pub max: Extreme,
}

/// Extremes over one window of the ride, over all gondolas.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct WindowExtremes {
    /// Window start, s.
    pub start_s: f64,
    /// Window end, s.
    pub end_s: f64,
    /// Swing angle, deg.
    pub theta_deg: Range,
    /// Forward g-force.
    pub gx: Range,
    /// Lateral (left) g-force.
    pub gy: Range,
    /// Vertical (up) g-force.
    pub gz: Range,
}

/// The quantities whose extremes are reported.
const QUANTITIES: usize = 4;

fn quantity(o: &GondolaOutput, q: usize) -> f64 {
    match q {
        0 => o.theta_rad.to_degrees(),
        _ => o.g_force[q - 1],
    }
}

/// Where a scan point's outputs come from.
#[derive(Clone, Copy)]
enum Source {
    /// Sample `i` of the [`RideSamples`].
    Sample(usize),
    /// Extra evaluation `e` (window ends, one-sided limits at discontinuities).
    Extra(usize),
}

struct ScanPoint {
    t: f64,
    seg: usize,
    source: Source,
}

/// The scan of one window: the points (sorted by time, then segment), the outputs of the
/// extra points, and which points are inner points of a smooth piece.
struct Scan {
    points: Vec<ScanPoint>,
    extra_outputs: Vec<Vec<GondolaOutput>>,
    /// `smooth[j]`: points j-1, j, j+1 lie in one segment.
    smooth: Vec<bool>,
}

/// What the extremes of a window are computed from.
#[derive(Clone, Copy)]
struct WindowInput<'a> {
    model: &'a dyn RideModel,
    sequence: &'a RideSequence,
    solution: &'a RideSolution,
    samples: &'a RideSamples,
    /// Window start, clipped to the ride, s.
    a: f64,
    /// Window end, clipped to the ride, s.
    b: f64,
}

/// Bounds of how far one quantity can rise between its scan points, and its sampled range.
#[derive(Clone, Copy)]
struct Margins {
    /// A quarter of the largest second difference over three points of one segment.
    margin2: f64,
    /// The largest third difference.
    d3_max: f64,
    lowest: f64,
    highest: f64,
}

/// A discrete local maximum that may hold the extreme: its optimistic peak estimate, its
/// sampled value, its scan point and gondola.
type Candidate = (f64, f64, usize, usize);

/// Extremes over `[start_s, end_s]` (clipped to the ride).
pub fn window_extremes(
    model: &dyn RideModel,
    sequence: &RideSequence,
    solution: &RideSolution,
    samples: &RideSamples,
    start_s: f64,
    end_s: f64,
) -> WindowExtremes {
    let input = WindowInput {
        model,
        sequence,
        solution,
        samples,
        a: start_s.max(0.0),
        b: end_s.min(sequence.duration_s()),
    };
    let scan = scan_points(&input);
    let (a, b) = (input.a, input.b);
    let unset = Extreme {
        value: f64::NAN,
        t_s: a,
        gondola: 0,
    };
    let mut ranges = [Range {
        min: unset,
        max: unset,
    }; QUANTITIES];
    let ng = model.gondola_count();
    let np = scan.points.len();
    let mut vals = vec![0.0; ng * np];
    for (q, range) in ranges.iter_mut().enumerate() {
        quantity_values(&input, &scan, q, &mut vals);
        let margins = margins(&vals, &scan.smooth, ng);
        if !margins.highest.is_finite() {
            continue;
        }
        for sign in [1.0, -1.0] {
            let candidates = candidates(&scan, &vals, ng, &margins, sign);
            let Some((v_best, t_best, k)) = best_candidate(&input, &scan, &candidates, q, sign)
            else {
                continue;
            };
            let e = Extreme {
                value: sign * v_best,
                t_s: t_best,
                gondola: k,
            };
            if sign > 0.0 {
                range.max = e;
            } else {
                range.min = e;
            }
        }
    }
    WindowExtremes {
        start_s: a,
        end_s: b,
        theta_deg: ranges[0],
        gx: ranges[1],
        gy: ranges[2],
        gz: ranges[3],
    }
}

/// The output samples inside the window plus the window ends and both limits at every segment
/// boundary inside it, with the outputs of those extra points.
fn scan_points(input: &WindowInput<'_>) -> Scan {
    let WindowInput {
        model,
        sequence,
        solution,
        samples,
        a,
        b,
    } = *input;
    let ng = model.gondola_count();
    let mut state = vec![0.0; model.state_len()];
    let mut points: Vec<ScanPoint> = samples
        .time_s
        .iter()
        .enumerate()
        .filter(|(_, t)| **t >= a && **t <= b)
        .map(|(i, &t)| ScanPoint {
            t,
            seg: sequence.segment_at(t),
            source: Source::Sample(i),
        })
        .collect();
    // Window ends and both limits at every segment boundary inside the window.
    let mut extra = vec![
        (a, sequence.segment_at(a)),
        (b, sequence.segment_at_left(b)),
    ];
    for &t in sequence.boundaries() {
        if t >= a && t <= b {
            extra.push((t, sequence.segment_at_left(t)));
            extra.push((t, sequence.segment_at(t)));
        }
    }
    let mut extra_outputs = Vec::with_capacity(extra.len());
    for (e, &(t, seg)) in extra.iter().enumerate() {
        let mut out = vec![GondolaOutput::default(); ng];
        solution.evaluate_in_segment(model, sequence, seg, t, &mut state, &mut out);
        extra_outputs.push(out);
        points.push(ScanPoint {
            t,
            seg,
            source: Source::Extra(e),
        });
    }
    points.sort_by(|p, q| p.t.total_cmp(&q.t).then(p.seg.cmp(&q.seg)));
    let np = points.len();
    let same_seg = |j0: usize, j1: usize| points[j0].seg == points[j1].seg;
    let smooth: Vec<bool> = (0..np)
        .map(|j| j > 0 && j + 1 < np && same_seg(j - 1, j) && same_seg(j, j + 1))
        .collect();
    Scan {
        points,
        extra_outputs,
        smooth,
    }
}

/// `vals[k np + j]`: quantity `q` for gondola k at scan point j, contiguous per gondola.
fn quantity_values(input: &WindowInput<'_>, scan: &Scan, q: usize, vals: &mut [f64]) {
    let np = scan.points.len();
    for k in 0..input.model.gondola_count() {
        let g = &input.samples.gondolas[k];
        let series: &[f64] = if q == 0 {
            &g.theta_rad
        } else {
            &g.g_force[q - 1]
        };
        let to_unit = if q == 0 {
            180.0 / std::f64::consts::PI
        } else {
            1.0
        };
        for (j, p) in scan.points.iter().enumerate() {
            vals[k * np + j] = match p.source {
                Source::Sample(i) => series[i] * to_unit,
                Source::Extra(e) => quantity(&scan.extra_outputs[e][k], q),
            };
        }
    }
}

/// How far the function can rise above (or fall below) its samples, smooth pieces only: about
/// f'' h^2 / 8 next to a sample, bounded here by a quarter of the largest second difference
/// over three samples of one segment (any gondola). Used next to discontinuities, where no
/// parabola is fitted. Also the largest third difference, and the sampled range.
fn margins(vals: &[f64], smooth: &[bool], ng: usize) -> Margins {
    let np = smooth.len();
    let (mut margin2, mut d3_max): (f64, f64) = (0.0, 0.0);
    let (mut lowest, mut highest) = (f64::INFINITY, f64::NEG_INFINITY);
    for k in 0..ng {
        let v = &vals[k * np..(k + 1) * np];
        for j in 0..np {
            if v[j].is_finite() {
                lowest = lowest.min(v[j]);
                highest = highest.max(v[j]);
            }
            if smooth[j] {
                let d2 = v[j + 1] - 2.0 * v[j] + v[j - 1];
                if d2.is_finite() {
                    margin2 = margin2.max(0.25 * d2.abs());
                }
                if j + 2 < np && smooth[j + 1] {
                    let d3 = v[j + 2] - 3.0 * v[j + 1] + 3.0 * v[j] - v[j - 1];
                    if d3.is_finite() {
                        d3_max = d3_max.max(d3.abs());
                    }
                }
            }
        }
    }
    Margins {
        margin2,
        d3_max,
        lowest,
        highest,
    }
}

/// Discrete local maxima of `sign * vals` whose optimistic peak estimate reaches the best
/// sample. The estimate is the vertex of the parabola through the sample and its neighbours
/// plus twice its error bound |f'''| / 6 max |(t - t0)(t - t1)(t - t2)| = 0.064 |f'''| h^3
/// ~ 0.064 |third difference| (from the third differences around j); next to a
/// discontinuity, the sample plus margin2.
fn candidates(
    scan: &Scan,
    vals: &[f64],
    ng: usize,
    margins: &Margins,
    sign: f64,
) -> Vec<Candidate> {
    let (points, smooth) = (&scan.points, &scan.smooth);
    let np = points.len();
    let Margins {
        margin2,
        d3_max,
        lowest,
        highest,
    } = *margins;
    let best_sample = if sign > 0.0 { highest } else { -lowest };
    // The parabola's vertex lies at most |second difference| / 8 <= margin2 / 2 above a
    // local maximum, so no sample lower than this can produce a winning estimate.
    let threshold = best_sample - 1e-12 * (1.0 + best_sample.abs());
    let reach = margin2.max(0.5 * margin2 + 0.13 * d3_max);
    let mut candidates = Vec::new();
    for k in 0..ng {
        let raw = &vals[k * np..(k + 1) * np];
        let v = |j: usize| sign * raw[j];
        for j in 0..np {
            let x = v(j);
            if !x.is_finite() || x + reach < threshold {
                continue;
            }
            let left_ok = j == 0 || v(j - 1) <= x;
            let right_ok = j + 1 == np || v(j + 1) <= x;
            if !(left_ok && right_ok) {
                continue;
            }
            let third = |j0: usize| {
                (j0 + 3 < np && smooth[j0 + 1] && smooth[j0 + 2])
                    .then(|| (v(j0 + 3) - 3.0 * v(j0 + 2) + 3.0 * v(j0 + 1) - v(j0)).abs())
            };
            let estimate = match (
                smooth[j],
                third(j.saturating_sub(2)),
                third(j.saturating_sub(1)),
            ) {
                (true, Some(a), Some(b)) if j >= 2 => {
                    parabola_peak(
                        (points[j - 1].t, v(j - 1)),
                        (points[j].t, x),
                        (points[j + 1].t, v(j + 1)),
                    ) + 0.13 * a.max(b)
                }
                _ => x + margin2,
            };
            if estimate >= threshold {
                candidates.push((estimate, x, j, k));
            }
        }
    }
    candidates
}

/// The best of `candidates` for quantity `q` and `sign`, refined on the dense output:
/// `(value, time, gondola)`. The most promising candidate is refined first; only those that
/// could still beat it need sorting (usually a handful).
fn best_candidate(
    input: &WindowInput<'_>,
    scan: &Scan,
    candidates: &[Candidate],
    q: usize,
    sign: f64,
) -> Option<(f64, f64, usize)> {
    let WindowInput {
        model,
        sequence,
        solution,
        a,
        b,
        ..
    } = *input;
    let points = &scan.points;
    let np = points.len();
    let mut state = vec![0.0; model.state_len()];
    let mut refine = |seg: usize, k: usize, lo: f64, hi: f64| {
        let mut f = |t: f64| {
            let drive = sequence.drive_in_segment(seg, t);
            solution.trajectory.state_at(t, &mut state);
            sign * quantity(&model.output_of(&drive, &state, k), q)
        };
        brent_max(&mut f, lo, hi, 1e-9 * (hi - lo).max(1e-9))
    };
    let mut refine_candidate = |&(estimate, x, j, k): &Candidate| {
        let p = &points[j];
        let (seg_a, seg_b) = sequence.segment(p.seg);
        let lo = if j > 0 { points[j - 1].t } else { p.t }.max(seg_a).max(a);
        let hi = if j + 1 < np { points[j + 1].t } else { p.t }
            .min(seg_b)
            .min(b);
        let (mut t_best, mut v_best) = (p.t, x);
        if hi > lo && estimate > x {
            let (t_r, v_r) = refine(p.seg, k, lo, hi);
            if v_r > v_best {
                (t_best, v_best) = (t_r, v_r);
            }
        }
        (v_best, t_best, k)
    };
    let top = (0..candidates.len()).max_by(|&i, &j| candidates[i].0.total_cmp(&candidates[j].0))?;
    let mut best = refine_candidate(&candidates[top]);
    let eps = |v: f64| 1e-12 * (1.0 + v.abs());
    let mut rest: Vec<Candidate> = candidates
        .iter()
        .enumerate()
        .filter(|&(i, c)| i != top && c.0 > best.0 + eps(best.0))
        .map(|(_, c)| *c)
        .collect();
    rest.sort_by(|a, b| b.0.total_cmp(&a.0));
    for c in &rest {
        // No remaining candidate can beat the best by more than round-off.
        if c.0 <= best.0 + eps(best.0) {
            break;
        }
        let r = refine_candidate(c);
        if r.0 > best.0 {
            best = r;
        }
    }
    Some(best)
}

/// The largest value of the parabola through three points (the middle one a discrete local
/// maximum): its vertex if it is concave, else the middle value.
fn parabola_peak((x0, y0): (f64, f64), (x1, y1): (f64, f64), (x2, y2): (f64, f64)) -> f64 {
    // Newton form: y = y1 + s1 (x - x1) + c (x - x1)(x - x0), with c the second divided
    // difference.
    let s01 = (y1 - y0) / (x1 - x0);
    let s12 = (y2 - y1) / (x2 - x1);
    let c = (s12 - s01) / (x2 - x0);
    if c.is_nan() || c >= 0.0 {
        return y1.max(y0).max(y2);
    }
    // y = y1 + b u + c u^2 with u = x - x1 and b = s01 + c (x1 - x0).
    let b = s01 + c * (x1 - x0);
    y1 - b * b / (4.0 * c)
}

/// Maximum of `f` on `[lo, hi]` by Brent's method (parabolic interpolation safeguarded by
/// golden sections; R. P. Brent, *Algorithms for Minimization without Derivatives*, 1973,
/// ch. 5, `localmin`), returning (argmax, max). Exact for unimodal f, otherwise a local
/// maximum; the ends of the interval are checked too. `tol` is the absolute x tolerance.
pub fn brent_max(f: &mut impl FnMut(f64) -> f64, lo: f64, hi: f64, tol: f64) -> (f64, f64) {
    const CGOLD: f64 = 0.381_966_011_250_105_1;
    let mut g = |x: f64| -f(x);
    let (mut a, mut b) = (lo.min(hi), lo.max(hi));
    let mut x = a + CGOLD * (b - a);
    let (mut w, mut v) = (x, x);
    let mut fx = g(x);
    let (mut fw, mut fv) = (fx, fx);
    let (mut d, mut e): (f64, f64) = (0.0, 0.0);
    for _ in 0..200 {
        let xm = 0.5 * (a + b);
        let tol1 = tol.max(1e-15) + f64::EPSILON * x.abs();
        let tol2 = 2.0 * tol1;
        if (x - xm).abs() <= tol2 - 0.5 * (b - a) {
            break;
        }
        let mut golden = true;
        if e.abs() > tol1 {
            // Parabola through (v, fv), (w, fw), (x, fx).
            let r = (x - w) * (fx - fv);
            let mut q = (x - v) * (fx - fw);
            let mut p = (x - v) * q - (x - w) * r;
            q = 2.0 * (q - r);
            if q > 0.0 {
                p = -p;
            }
            q = q.abs();
            let etemp = e;
            e = d;
            if p.abs() < (0.5 * q * etemp).abs() && p > q * (a - x) && p < q * (b - x) {
                d = p / q;
                let u = x + d;
                if u - a < tol2 || b - u < tol2 {
                    d = tol1.copysign(xm - x);
                }
                golden = false;
            }
        }
        if golden {
            e = if x >= xm { a - x } else { b - x };
            d = CGOLD * e;
        }
        let u = if d.abs() >= tol1 {
            x + d
        } else {
            x + tol1.copysign(d)
        };
        let fu = g(u);
        if fu <= fx {
            if u >= x {
                a = x;
            } else {
                b = x;
            }
            (v, fv) = (w, fw);
            (w, fw) = (x, fx);
            (x, fx) = (u, fu);
        } else {
            if u < x {
                a = u;
            } else {
                b = u;
            }
            if fu <= fw || w == x {
                (v, fv) = (w, fw);
                (w, fw) = (u, fu);
            } else if fu <= fv || v == x || v == w {
                (v, fv) = (u, fu);
            }
        }
    }
    let mut best = (x, -fx);
    for end in [lo, hi] {
        let fe = -g(end);
        if fe > best.1 {
            best = (end, fe);
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parabola_peak_is_exact_for_a_parabola() {
        let f = |x: f64| 3.0 - 2.0 * (x - 0.37).powi(2);
        let p = parabola_peak((0.0, f(0.0)), (0.5, f(0.5)), (1.2, f(1.2)));
        assert!((p - 3.0).abs() < 1e-14, "{p}");
        assert_eq!(parabola_peak((0.0, 1.0), (1.0, 1.0), (2.0, 1.0)), 1.0);
    }

    #[test]
    fn brent_finds_maxima() {
        let mut evals = 0;
        let mut f = |x: f64| {
            evals += 1;
            (x - 0.3).cos() + 0.1 * (x - 0.3).powi(4)
        };
        let (x, v) = brent_max(&mut f, -0.5, 1.0, 1e-10);
        assert!((x - 0.3).abs() < 1e-8 && (v - 1.0).abs() < 1e-15, "{x} {v}");
        assert!(evals < 30, "{evals} evaluations");
        // Monotone: the end of the interval.
        let mut g = |x: f64| x;
        assert_eq!(brent_max(&mut g, 0.0, 1.0, 1e-10), (1.0, 1.0));
    }
}
