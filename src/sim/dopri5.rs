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
//! propagated (local extrapolation). The step-size loop is [`super::embedded`]'s.

use super::embedded::{Controller, EmbeddedPair, StageVectors, Tolerances, integrate_pair};
use super::ode::{IntegrationRun, Integrator, OdeSystem, Trajectory};
use crate::error::Result;

/// Nodes `c_2..c_5` of the stages (`c_6 = c_7 = 1`).
const C: [f64; 4] = [1.0 / 5.0, 3.0 / 10.0, 4.0 / 5.0, 8.0 / 9.0];
/// Rows of the Butcher tableau, `a_{i,1..i-1}` for stages 2 to 6.
const A2: [f64; 1] = [1.0 / 5.0];
const A3: [f64; 2] = [3.0 / 40.0, 9.0 / 40.0];
const A4: [f64; 3] = [44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0];
const A5: [f64; 4] = [
    19372.0 / 6561.0,
    -25360.0 / 2187.0,
    64448.0 / 6561.0,
    -212.0 / 729.0,
];
const A6: [f64; 5] = [
    9017.0 / 3168.0,
    -355.0 / 33.0,
    46732.0 / 5247.0,
    49.0 / 176.0,
    -5103.0 / 18656.0,
];
/// The 5th-order weights (stage 7, first same as last), `b_2 = 0` left out: `b_1, b_3..b_6`.
const B: [f64; 5] = [
    35.0 / 384.0,
    500.0 / 1113.0,
    125.0 / 192.0,
    -2187.0 / 6784.0,
    11.0 / 84.0,
];
/// Error weights `e_1, e_3..e_7` (5th minus 4th order).
const E: [f64; 6] = [
    71.0 / 57600.0,
    -71.0 / 16695.0,
    71.0 / 1920.0,
    -17253.0 / 339200.0,
    22.0 / 525.0,
    -1.0 / 40.0,
];
/// Dense-output weights `d_1, d_3..d_7`.
const D: [f64; 6] = [
    -12715105075.0 / 11282082432.0,
    87487479700.0 / 32700410799.0,
    -10690763975.0 / 1880347072.0,
    701980252875.0 / 199316789632.0,
    -1453857185.0 / 822651844.0,
    69997945.0 / 29380423.0,
];

/// Hairer's controller of `DOPRI5`: safety 0.9, steps between 0.2 and 10 times the last one,
/// PI exponents `1/5 - 0.75 beta` and `beta = 0.04`.
const CONTROLLER: Controller = Controller {
    order: 5,
    expo: 0.2 - 0.04 * 0.75,
    beta: 0.04,
    safe: 0.9,
    max_shrink: 0.2,
    max_growth: 10.0,
};

/// The Dormand-Prince 5(4) integrator.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Dopri5 {
    tol: Tolerances,
}

impl Dopri5 {
    /// A solver with relative tolerance `rtol` and absolute tolerance `atol`.
    pub fn new(rtol: f64, atol: f64) -> Result<Self> {
        Ok(Self {
            tol: Tolerances::new(rtol, atol)?,
        })
    }

    /// A solver with the tolerances and limits `tol`.
    pub fn with_tolerances(tol: Tolerances) -> Self {
        Self { tol }
    }

    /// Its tolerances and limits.
    pub fn tolerances(&self) -> &Tolerances {
        &self.tol
    }
}

impl Integrator for Dopri5 {
    fn name(&self) -> String {
        "dormand-prince-5(4)".into()
    }

    fn integrate(&self, run: IntegrationRun<'_>) -> Result<Vec<f64>> {
        integrate_pair::<7, 4>(&self.tol, run)
    }
}

impl EmbeddedPair for Workspace {
    const NAME: &'static str = "Dormand-Prince";
    const CONTROLLER: Controller = CONTROLLER;
    const ATTEMPT_EVALUATIONS: usize = 6;
    const ACCEPT_EVALUATIONS: usize = 0;

    fn attempt(
        &mut self,
        sys: &dyn OdeSystem,
        t: f64,
        h: f64,
        t_new: f64,
        tol: &Tolerances,
    ) -> f64 {
        self.stages(sys, t, h, t_new);
        self.error_norm(tol, h)
    }

    fn accept(
        &mut self,
        _sys: &dyn OdeSystem,
        trajectory: &mut Trajectory,
        t: f64,
        h: f64,
        _t_new: f64,
    ) {
        self.push_dense_output(trajectory, t, h);
        self.advance(6);
    }
}

impl Workspace {
    /// The RMS norm of the local error estimate of the step of size `h`, scaled by the
    /// tolerances.
    fn error_norm(&self, tol: &Tolerances, h: f64) -> f64 {
        let k = &self.k;
        let n = self.y.len();
        let mut err = 0.0;
        for (i, (&y0, &y1)) in self.y.iter().zip(&self.y1).enumerate() {
            let e = h
                * (E[0] * k[0][i]
                    + E[1] * k[2][i]
                    + E[2] * k[3][i]
                    + E[3] * k[4][i]
                    + E[4] * k[5][i]
                    + E[5] * k[6][i]);
            let sk = tol.scale(y0, y1);
            err += (e / sk).powi(2);
        }
        (err / n as f64).sqrt()
    }
}

/// The vectors of one step: the stages `k_1..k_7` and the dense-output coefficients `r_2..r_5`.
type Workspace = StageVectors<7, 4>;

impl Workspace {
    /// Stages 2 to 7 of the step from `(t, y)` of size `h` ending at `t_new` (`k_1` is given),
    /// and the 5th-order solution `y1`.
    fn stages(&mut self, sys: &dyn OdeSystem, t: f64, h: f64, t_new: f64) {
        let (y, ys, k) = (&self.y, &mut self.ys, &mut self.k);
        let n = y.len();
        for i in 0..n {
            ys[i] = y[i] + h * A2[0] * k[0][i];
        }
        sys.rhs(t + C[0] * h, ys, &mut k[1]);
        for i in 0..n {
            ys[i] = y[i] + h * (A3[0] * k[0][i] + A3[1] * k[1][i]);
        }
        sys.rhs(t + C[1] * h, ys, &mut k[2]);
        for i in 0..n {
            ys[i] = y[i] + h * (A4[0] * k[0][i] + A4[1] * k[1][i] + A4[2] * k[2][i]);
        }
        sys.rhs(t + C[2] * h, ys, &mut k[3]);
        for i in 0..n {
            ys[i] =
                y[i] + h * (A5[0] * k[0][i] + A5[1] * k[1][i] + A5[2] * k[2][i] + A5[3] * k[3][i]);
        }
        sys.rhs(t + C[3] * h, ys, &mut k[4]);
        for i in 0..n {
            ys[i] = y[i]
                + h * (A6[0] * k[0][i]
                    + A6[1] * k[1][i]
                    + A6[2] * k[2][i]
                    + A6[3] * k[3][i]
                    + A6[4] * k[4][i]);
        }
        sys.rhs(t_new, ys, &mut k[5]);
        for i in 0..n {
            self.y1[i] = y[i]
                + h * (B[0] * k[0][i]
                    + B[1] * k[2][i]
                    + B[2] * k[3][i]
                    + B[3] * k[4][i]
                    + B[4] * k[5][i]);
        }
        sys.rhs(t_new, &self.y1, &mut k[6]);
    }

    /// Appends the accepted step `[t, t + h]` with its continuous extension to `trajectory`.
    fn push_dense_output(&mut self, trajectory: &mut Trajectory, t: f64, h: f64) {
        let (y, y1, k) = (&self.y, &self.y1, &self.k);
        let [r2, r3, r4, r5] = &mut self.r;
        for i in 0..y.len() {
            let ydiff = y1[i] - y[i];
            let bspl = h * k[0][i] - ydiff;
            r2[i] = ydiff;
            r3[i] = bspl;
            r4[i] = ydiff - h * k[6][i] - bspl;
            r5[i] = h
                * (D[0] * k[0][i]
                    + D[1] * k[2][i]
                    + D[2] * k[3][i]
                    + D[3] * k[4][i]
                    + D[4] * k[5][i]
                    + D[5] * k[6][i]);
        }
        trajectory.push_step(t, h, &[y, r2, r3, r4, r5]);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::ode::IntegrationStats;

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
            .integrate(IntegrationRun {
                system: &Oscillator(w),
                t0: 0.0,
                t1: 10.0,
                y0: &[1.0, 0.0],
                trajectory: &mut traj,
                stats: &mut stats,
            })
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
                .integrate(IntegrationRun {
                    system: &Oscillator(w),
                    t0: 0.0,
                    t1: 20.0,
                    y0: &[1.0, 0.0],
                    trajectory: &mut traj,
                    stats: &mut stats,
                })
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
        assert!(
            Tolerances::new(1e-8, 1e-8)
                .unwrap()
                .with_max_step(0.0)
                .is_err()
        );
    }
}
