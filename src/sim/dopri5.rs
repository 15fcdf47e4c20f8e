//! Dormand-Prince 5(4): an explicit embedded Runge-Kutta pair with error control and dense
//! output.
//!
//! The coefficients, the error estimate, the PI step-size controller and the continuous
//! extension follow Hairer's `DOPRI5` (E. Hairer, S. P. Norsett, G. Wanner, *Solving Ordinary
//! Differential Equations I*, 2nd ed., Springer 1993, sec. II.4-II.6 and the published
//! Fortran code): J. R. Dormand and P. J. Prince, "A family of embedded Runge-Kutta formulae",
//! J. Comput. Appl. Math. 6 (1980) 19-26.
//!
//! The local error of the 4th-order embedded solution is kept below
//! `atol + rtol max(|y0|, |y1|)` per component in the RMS norm; the 5th-order solution is
//! propagated (local extrapolation). The last step of an interval is shortened to end exactly
//! on `t1`: integrate piecewise between discontinuities and the method never steps over one.

use super::ode::{IntegrationStats, Integrator, OdeSystem, Trajectory, check_interval};
use crate::error::{Error, Result};

const C2: f64 = 1.0 / 5.0;
const C3: f64 = 3.0 / 10.0;
const C4: f64 = 4.0 / 5.0;
const C5: f64 = 8.0 / 9.0;
const A21: f64 = 1.0 / 5.0;
const A31: f64 = 3.0 / 40.0;
const A32: f64 = 9.0 / 40.0;
const A41: f64 = 44.0 / 45.0;
const A42: f64 = -56.0 / 15.0;
const A43: f64 = 32.0 / 9.0;
const A51: f64 = 19372.0 / 6561.0;
const A52: f64 = -25360.0 / 2187.0;
const A53: f64 = 64448.0 / 6561.0;
const A54: f64 = -212.0 / 729.0;
const A61: f64 = 9017.0 / 3168.0;
const A62: f64 = -355.0 / 33.0;
const A63: f64 = 46732.0 / 5247.0;
const A64: f64 = 49.0 / 176.0;
const A65: f64 = -5103.0 / 18656.0;
const A71: f64 = 35.0 / 384.0;
const A73: f64 = 500.0 / 1113.0;
const A74: f64 = 125.0 / 192.0;
const A75: f64 = -2187.0 / 6784.0;
const A76: f64 = 11.0 / 84.0;
const E1: f64 = 71.0 / 57600.0;
const E3: f64 = -71.0 / 16695.0;
const E4: f64 = 71.0 / 1920.0;
const E5: f64 = -17253.0 / 339200.0;
const E6: f64 = 22.0 / 525.0;
const E7: f64 = -1.0 / 40.0;
const D1: f64 = -12715105075.0 / 11282082432.0;
const D3: f64 = 87487479700.0 / 32700410799.0;
const D4: f64 = -10690763975.0 / 1880347072.0;
const D5: f64 = 701980252875.0 / 199316789632.0;
const D6: f64 = -1453857185.0 / 822651844.0;
const D7: f64 = 69997945.0 / 29380423.0;

/// Safety factor, step-ratio limits and PI exponent of Hairer's controller.
const SAFE: f64 = 0.9;
const FAC_MIN: f64 = 0.2;
const FAC_MAX: f64 = 10.0;
const BETA: f64 = 0.04;

/// The Dormand-Prince 5(4) integrator.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Dopri5 {
    rtol: f64,
    atol: f64,
    max_step_s: f64,
    max_steps: usize,
}

impl Dopri5 {
    /// A solver with relative tolerance `rtol` and absolute tolerance `atol`.
    pub fn new(rtol: f64, atol: f64) -> Result<Self> {
        if !(rtol.is_finite() && (1e-14..=1e-1).contains(&rtol)) {
            return Err(Error::parameter(
                "rtol",
                format!("relative tolerance must be in [1e-14, 0.1], got {rtol}"),
            ));
        }
        if !(atol.is_finite() && atol > 0.0) {
            return Err(Error::parameter(
                "atol",
                format!("absolute tolerance must be positive, got {atol}"),
            ));
        }
        Ok(Self {
            rtol,
            atol,
            max_step_s: f64::INFINITY,
            max_steps: 10_000_000,
        })
    }

    /// Limits the step size, s.
    pub fn with_max_step(mut self, max_step_s: f64) -> Result<Self> {
        if max_step_s.is_nan() || max_step_s <= 0.0 {
            return Err(Error::parameter(
                "max_step_s",
                format!("maximum step must be positive, got {max_step_s}"),
            ));
        }
        self.max_step_s = max_step_s;
        Ok(self)
    }

    /// Limits the number of steps per call (a guard against endless runs).
    pub fn with_max_steps(mut self, max_steps: usize) -> Self {
        self.max_steps = max_steps.max(1);
        self
    }

    /// Relative tolerance.
    pub fn rtol(&self) -> f64 {
        self.rtol
    }

    /// Absolute tolerance.
    pub fn atol(&self) -> f64 {
        self.atol
    }

    fn scale(&self, a: f64, b: f64) -> f64 {
        self.atol + self.rtol * a.abs().max(b.abs())
    }

    /// Hairer's initial step guess (`HINIT`): one explicit Euler step and a second-derivative
    /// estimate so that h^5 max(|f'|, |f''|) ~ tol. Uses one extra evaluation.
    fn initial_step(
        &self,
        sys: &dyn OdeSystem,
        t0: f64,
        y0: &[f64],
        f0: &[f64],
        span: f64,
        stats: &mut IntegrationStats,
    ) -> f64 {
        let n = y0.len();
        let (mut dnf, mut dny) = (0.0, 0.0);
        for i in 0..n {
            let sk = self.scale(y0[i], y0[i]);
            dnf += (f0[i] / sk).powi(2);
            dny += (y0[i] / sk).powi(2);
        }
        let mut h = if dnf <= 1e-10 || dny <= 1e-10 {
            1e-6
        } else {
            0.01 * (dny / dnf).sqrt()
        };
        h = h.min(self.max_step_s).min(span);
        let y1: Vec<f64> = (0..n).map(|i| y0[i] + h * f0[i]).collect();
        let mut f1 = vec![0.0; n];
        sys.rhs(t0 + h, &y1, &mut f1);
        stats.rhs_evaluations += 1;
        let mut der2 = 0.0;
        for i in 0..n {
            let sk = self.scale(y0[i], y0[i]);
            der2 += ((f1[i] - f0[i]) / sk).powi(2);
        }
        let der2 = (der2 / n as f64).sqrt() / h;
        let der12 = der2.max((dnf / n as f64).sqrt());
        let h1 = if der12 <= 1e-15 {
            (h * 1e-3).max(1e-6)
        } else {
            (0.01 / der12).powf(0.2)
        };
        (100.0 * h).min(h1).min(self.max_step_s).min(span)
    }
}

impl Integrator for Dopri5 {
    fn name(&self) -> String {
        "dormand-prince-5(4)".into()
    }

    fn integrate(
        &self,
        sys: &dyn OdeSystem,
        t0: f64,
        t1: f64,
        y0: &[f64],
        traj: &mut Trajectory,
        stats: &mut IntegrationStats,
    ) -> Result<Vec<f64>> {
        let n = check_interval(sys, t0, t1, y0, traj)?;
        let mut y = y0.to_vec();
        let mut k1 = vec![0.0; n];
        sys.rhs(t0, &y, &mut k1);
        stats.rhs_evaluations += 1;
        let mut h = self.initial_step(sys, t0, &y, &k1, t1 - t0, stats);
        let (mut k2, mut k3, mut k4, mut k5, mut k6, mut k7) = (
            vec![0.0; n],
            vec![0.0; n],
            vec![0.0; n],
            vec![0.0; n],
            vec![0.0; n],
            vec![0.0; n],
        );
        let mut ys = vec![0.0; n];
        let mut y1 = vec![0.0; n];
        let (mut r2, mut r3, mut r4, mut r5) =
            (vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        let mut t = t0;
        let mut fac_old: f64 = 1e-4;
        let mut rejected_last = false;
        let expo1 = 0.2 - BETA * 0.75;
        let span = t1 - t0;
        let mut steps = 0usize;
        loop {
            steps += 1;
            if steps > self.max_steps {
                return Err(Error::analysis(format!(
                    "Dormand-Prince: more than {} steps between t = {t0} s and {t1} s (stopped at {t} s)",
                    self.max_steps
                )));
            }
            // End exactly on t1 (Hairer: if x + 1.01 h > xend, h = xend - x).
            let last = t + 1.01 * h >= t1;
            if last {
                h = t1 - t;
            }
            if h < 1e-14 * span.max(t.abs()) {
                return Err(Error::analysis(format!(
                    "Dormand-Prince: step size underflow at t = {t} s (h = {h:e} s)"
                )));
            }
            for i in 0..n {
                ys[i] = y[i] + h * A21 * k1[i];
            }
            sys.rhs(t + C2 * h, &ys, &mut k2);
            for i in 0..n {
                ys[i] = y[i] + h * (A31 * k1[i] + A32 * k2[i]);
            }
            sys.rhs(t + C3 * h, &ys, &mut k3);
            for i in 0..n {
                ys[i] = y[i] + h * (A41 * k1[i] + A42 * k2[i] + A43 * k3[i]);
            }
            sys.rhs(t + C4 * h, &ys, &mut k4);
            for i in 0..n {
                ys[i] = y[i] + h * (A51 * k1[i] + A52 * k2[i] + A53 * k3[i] + A54 * k4[i]);
            }
            sys.rhs(t + C5 * h, &ys, &mut k5);
            for i in 0..n {
                ys[i] = y[i]
                    + h * (A61 * k1[i] + A62 * k2[i] + A63 * k3[i] + A64 * k4[i] + A65 * k5[i]);
            }
            let t_new = if last { t1 } else { t + h };
            sys.rhs(t_new, &ys, &mut k6);
            for i in 0..n {
                y1[i] = y[i]
                    + h * (A71 * k1[i] + A73 * k3[i] + A74 * k4[i] + A75 * k5[i] + A76 * k6[i]);
            }
            sys.rhs(t_new, &y1, &mut k7);
            stats.rhs_evaluations += 6;
            let mut err = 0.0;
            for i in 0..n {
                let e = h
                    * (E1 * k1[i] + E3 * k3[i] + E4 * k4[i] + E5 * k5[i] + E6 * k6[i] + E7 * k7[i]);
                let sk = self.scale(y[i], y1[i]);
                err += (e / sk).powi(2);
            }
            let err = (err / n as f64).sqrt();
            if !err.is_finite() {
                return Err(Error::analysis(format!(
                    "Dormand-Prince: the solution is not finite at t = {t} s"
                )));
            }
            let fac11 = err.powf(expo1);
            if err <= 1.0 {
                traj.check_room(t)?;
                // Accepted: dense output, then the PI controller (Lund stabilisation).
                for i in 0..n {
                    let ydiff = y1[i] - y[i];
                    let bspl = h * k1[i] - ydiff;
                    r2[i] = ydiff;
                    r3[i] = bspl;
                    r4[i] = ydiff - h * k7[i] - bspl;
                    r5[i] = h
                        * (D1 * k1[i]
                            + D3 * k3[i]
                            + D4 * k4[i]
                            + D5 * k5[i]
                            + D6 * k6[i]
                            + D7 * k7[i]);
                }
                traj.push_step(t, h, [&y, &r2, &r3, &r4, &r5]);
                stats.accepted_steps += 1;
                let fac = (fac11 / fac_old.powf(BETA) / SAFE).clamp(1.0 / FAC_MAX, 1.0 / FAC_MIN);
                let mut h_new = h / fac;
                fac_old = err.max(1e-4);
                std::mem::swap(&mut y, &mut y1);
                std::mem::swap(&mut k1, &mut k7); // FSAL
                t = t_new;
                if last {
                    return Ok(y);
                }
                h_new = h_new.min(self.max_step_s);
                if rejected_last {
                    h_new = h_new.min(h);
                }
                rejected_last = false;
                h = h_new;
            } else {
                stats.rejected_steps += 1;
                rejected_last = true;
                h /= (fac11 / SAFE).min(1.0 / FAC_MIN);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Harmonic oscillator x'' = -w^2 x.
    struct Oscillator(f64);
    impl OdeSystem for Oscillator {
        fn dim(&self) -> usize {
            2
        }
        fn rhs(&self, _t: f64, y: &[f64], d: &mut [f64]) {
            d[0] = y[1];
            d[1] = -self.0 * self.0 * y[0];
        }
    }

    #[test]
    fn oscillator_matches_the_exact_solution_and_dense_output_is_accurate() {
        let w = 5.0;
        let solver = Dopri5::new(1e-10, 1e-10).unwrap();
        let mut traj = Trajectory::new(2);
        let mut stats = IntegrationStats::default();
        let y = solver
            .integrate(
                &Oscillator(w),
                0.0,
                10.0,
                &[1.0, 0.0],
                &mut traj,
                &mut stats,
            )
            .unwrap();
        let exact = |t: f64| ((w * t).cos(), -w * (w * t).sin());
        assert!(
            (y[0] - exact(10.0).0).abs() < 1e-8,
            "{}",
            y[0] - exact(10.0).0
        );
        assert!((y[1] - exact(10.0).1).abs() < 5e-8);
        assert_eq!(traj.span(), Some((0.0, 10.0)));
        let mut out = [0.0; 2];
        let mut worst: f64 = 0.0;
        for i in 0..=997 {
            let t = i as f64 * 10.0 / 997.0;
            traj.state_at(t, &mut out);
            worst = worst.max((out[0] - exact(t).0).abs());
        }
        assert!(worst < 1e-8, "dense output error {worst}");
        assert_eq!(
            stats.rhs_evaluations,
            2 + 6 * (stats.accepted_steps + stats.rejected_steps)
        );
    }

    #[test]
    fn error_falls_with_the_tolerance() {
        let w = 5.0;
        let err = |tol: f64| {
            let mut traj = Trajectory::new(2);
            let mut stats = IntegrationStats::default();
            let y = Dopri5::new(tol, tol)
                .unwrap()
                .integrate(
                    &Oscillator(w),
                    0.0,
                    20.0,
                    &[1.0, 0.0],
                    &mut traj,
                    &mut stats,
                )
                .unwrap();
            (y[0] - (w * 20.0).cos()).abs()
        };
        let (e6, e8, e10) = (err(1e-6), err(1e-8), err(1e-10));
        // Tolerance proportionality: two decades of tolerance buy at least one of error.
        assert!(e8 < e6 / 10.0 && e10 < e8 / 10.0, "{e6:e} {e8:e} {e10:e}");
    }

    #[test]
    fn bad_tolerances_are_rejected() {
        assert!(Dopri5::new(0.0, 1e-8).is_err());
        assert!(Dopri5::new(1e-8, -1.0).is_err());
        assert!(Dopri5::new(1e-8, 1e-8).unwrap().with_max_step(0.0).is_err());
    }
}
