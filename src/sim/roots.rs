//! Scalar root finding: Brent's method on a bracket, and isolation of *all* roots of a smooth
//! function on an interval with Lipschitz bounds.
//!
//! Isolation (a simple interval method, cf. Moore, Kearfott & Cloud, *Introduction to Interval
//! Analysis*, ch. 8): an interval [a, b] without a sign change holds no root if
//! |f(a)| + |f(b)| > M1 (b - a), where M1 >= |f'| on it (a root would need f to fall to zero
//! and come back at slope at most M1). An interval with a sign change holds exactly one root if
//! f' keeps its sign on it, which holds when f'(a) f'(b) > 0 and |f'(a)| + |f'(b)| > M2 (b - a)
//! with M2 >= |f''|; a monotone interval without a sign change holds none. Intervals that
//! pass none of these tests are halved. This finds pairs of close
//! roots that a plain sign-change scan on a grid would miss; only roots closer than `xtol` to
//! each other (tangencies) are reported once, approximately.
//!
//! Brent's method: R. P. Brent, *Algorithms for Minimization without Derivatives* (1973),
//! ch. 4 (`zeroin`), in the form of Press et al., *Numerical Recipes*, sec. 9.3.

/// Finds a root of `f` in `[a, b]`, where `fa = f(a)` and `fb = f(b)` have opposite signs (or
/// one is zero), to an absolute tolerance of about `xtol` (plus 4 machine epsilon relative).
pub fn brent(f: impl Fn(f64) -> f64, a: f64, b: f64, fa: f64, fb: f64, xtol: f64) -> f64 {
    let (mut a, mut b, mut fa, mut fb) = (a, b, fa, fb);
    if fa == 0.0 {
        return a;
    }
    if fb == 0.0 {
        return b;
    }
    let (mut c, mut fc) = (b, fb);
    let (mut d, mut e) = (b - a, b - a);
    for _ in 0..200 {
        if (fb > 0.0) == (fc > 0.0) {
            c = a;
            fc = fa;
            d = b - a;
            e = d;
        }
        if fc.abs() < fb.abs() {
            a = b;
            b = c;
            c = a;
            fa = fb;
            fb = fc;
            fc = fa;
        }
        let tol1 = 2.0 * f64::EPSILON * b.abs() + 0.5 * xtol;
        let xm = 0.5 * (c - b);
        if xm.abs() <= tol1 || fb == 0.0 {
            return b;
        }
        if e.abs() >= tol1 && fa.abs() > fb.abs() {
            // Inverse quadratic interpolation (secant if only two points).
            let s = fb / fa;
            let (mut p, mut q);
            if a == c {
                p = 2.0 * xm * s;
                q = 1.0 - s;
            } else {
                let qa = fa / fc;
                let r = fb / fc;
                p = s * (2.0 * xm * qa * (qa - r) - (b - a) * (r - 1.0));
                q = (qa - 1.0) * (r - 1.0) * (s - 1.0);
            }
            if p > 0.0 {
                q = -q;
            }
            p = p.abs();
            let min1 = 3.0 * xm * q - (tol1 * q).abs();
            let min2 = (e * q).abs();
            if 2.0 * p < min1.min(min2) {
                e = d;
                d = p / q;
            } else {
                d = xm;
                e = d;
            }
        } else {
            d = xm;
            e = d;
        }
        a = b;
        fa = fb;
        b += if d.abs() > tol1 { d } else { tol1.copysign(xm) };
        fb = f(b);
    }
    b
}

/// All roots of `f` on `[lo, hi]`, sorted. `f_df(x)` returns `(f(x), f'(x))`; `m1` and `m2`
/// bound |f'| and |f''| on the interval; the search starts from `pieces` equal intervals and
/// halves intervals down to `xtol`. Roots closer than `10 xtol` are merged.
pub fn isolate_roots(
    f_df: impl Fn(f64) -> (f64, f64),
    lo: f64,
    hi: f64,
    m1: f64,
    m2: f64,
    pieces: usize,
    xtol: f64,
) -> Vec<f64> {
    #[derive(Clone, Copy)]
    struct End {
        x: f64,
        f: f64,
        df: f64,
    }
    let eval = |x: f64| {
        let (f, df) = f_df(x);
        End { x, f, df }
    };
    let pieces = pieces.max(1);
    let mut roots = Vec::new();
    let mut stack: Vec<(End, End)> = Vec::with_capacity(64);
    let mut left = eval(lo);
    for i in 1..=pieces {
        let x = if i == pieces {
            hi
        } else {
            lo + (hi - lo) * i as f64 / pieces as f64
        };
        let right = eval(x);
        stack.push((left, right));
        while let Some((a, b)) = stack.pop() {
            let width = b.x - a.x;
            if a.f == 0.0 {
                roots.push(a.x);
            }
            let sign_change = (a.f < 0.0) != (b.f < 0.0) && a.f != 0.0 && b.f != 0.0;
            // f' keeps its sign on [a, b]: f is monotone there.
            let monotone =
                (a.df > 0.0) == (b.df > 0.0) && a.df != 0.0 && a.df.abs() + b.df.abs() > m2 * width;
            if !sign_change {
                if a.f.abs() + b.f.abs() > m1 * width || monotone {
                    continue; // no root inside
                }
                if width <= xtol {
                    // A tangency (or a pair of roots closer than xtol): report the end with the
                    // smaller residual.
                    roots.push(if a.f.abs() <= b.f.abs() { a.x } else { b.x });
                    continue;
                }
            } else {
                if monotone || width <= xtol {
                    let g = |x: f64| f_df(x).0;
                    roots.push(brent(g, a.x, b.x, a.f, b.f, xtol.min(1e-14)));
                    continue;
                }
            }
            let m = eval(0.5 * (a.x + b.x));
            stack.push((m, b));
            stack.push((a, m));
        }
        left = right;
    }
    if left.f == 0.0 {
        roots.push(left.x);
    }
    roots.sort_by(f64::total_cmp);
    roots.dedup_by(|b, a| (*b - *a).abs() <= 10.0 * xtol);
    roots
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn brent_finds_a_cubic_root() {
        let f = |x: f64| x * x * x - 2.0 * x - 5.0;
        let r = brent(f, 2.0, 3.0, f(2.0), f(3.0), 1e-15);
        assert!((r - 2.094_551_481_542_326_5).abs() < 1e-14, "{r}");
    }

    #[test]
    fn isolation_finds_a_close_pair_that_a_sign_scan_misses() {
        // (x - 0.5)(x - 0.5 - 1e-3) on [0, 1] split in 10: no grid interval has a sign change.
        let f_df = |x: f64| {
            let (p, q) = (x - 0.5, x - 0.501);
            (p * q, p + q)
        };
        let roots = isolate_roots(f_df, 0.0, 1.0, 2.0, 2.0, 10, 1e-12);
        assert_eq!(roots.len(), 2, "{roots:?}");
        assert!((roots[0] - 0.5).abs() < 1e-12 && (roots[1] - 0.501).abs() < 1e-12);
    }

    #[test]
    fn isolation_finds_all_roots_of_a_trig_polynomial() {
        // sin(3x) on (-pi, pi]: roots at k pi / 3.
        let f_df = |x: f64| ((3.0 * x).sin(), 3.0 * (3.0 * x).cos());
        let lo = -std::f64::consts::PI + 0.01;
        let roots = isolate_roots(f_df, lo, lo + std::f64::consts::TAU, 3.0, 9.0, 7, 1e-12);
        assert_eq!(roots.len(), 6, "{roots:?}");
        for (i, r) in roots.iter().enumerate() {
            let expect = (i as f64 - 2.0) * std::f64::consts::PI / 3.0;
            assert!((r - expect).abs() < 1e-13, "{r} {expect}");
        }
        // No roots: exclusion alone.
        let none = isolate_roots(
            |x: f64| (2.0 + x.sin(), x.cos()),
            0.0,
            6.0,
            1.0,
            1.0,
            4,
            1e-12,
        );
        assert!(none.is_empty());
    }
}
