//! DOP853: the explicit Runge-Kutta method of order 8 of Dormand and Prince with Hairer's
//! error estimator (orders 5 and 3 combined) and his continuous extension of order 7.
//!
//! The coefficients (module `dop853_tableau`), the error estimate, the step-size controller
//! and the dense output follow Hairer's `DOP853` (E. Hairer, S. P. Norsett, G. Wanner, *Solving
//! Ordinary Differential Equations I*, 2nd ed., Springer 1993, sec. II.5 and II.10, and the
//! published Fortran code): J. R. Dormand and P. J. Prince, "High order embedded Runge-Kutta
//! formulae", J. Comput. Appl. Math. 7 (1981) 67-75.
//!
//! A step takes 12 evaluations of the right-hand side (the last one, at the new state, is the
//! next step's first stage) and the dense output 3 more per accepted step: against the 6 of
//! Dormand-Prince 5(4), it pays off once the steps are more than 2.5 times as long, which at
//! tight tolerances they are (the local error falls as `h^8` instead of `h^5`). The error
//! norm is Hairer's
//!
//! ```text
//! err = |h| e5^2 / sqrt(e5^2 + 0.01 e3^2),
//! ```
//!
//! `e5`, `e3` the RMS norms (scaled by the tolerances) of the 5th- and 3rd-order estimates:
//! the 5th-order estimate, made smaller where the 3rd-order one is larger, which keeps it
//! asymptotically of order `h^8`. The step-size loop is [`super::embedded`]'s.

use super::dop853_tableau::{A, BHH, C, D, ER};
use super::embedded::{Controller, EmbeddedPair, StageVectors, Tolerances, integrate_pair};
use super::ode::{IntegrationRun, Integrator, OdeSystem, Trajectory};
use crate::error::Result;

/// Stages of a step (0 to 11; stage 11 is at the step's end).
const STAGES: usize = 12;
/// The derivative at the new state (the next step's stage 0).
const END: usize = 12;
/// Stages with the dense output's three extra ones.
const ALL_STAGES: usize = 16;
/// Coefficient vectors of the dense output per step.
const TERMS: usize = 8;

/// Hairer's controller of `DOP853`: safety 0.9, steps between 0.333 and 6 times the last one,
/// error exponent 1/8 and no Lund stabilisation (`beta = 0`, the code's default).
const CONTROLLER: Controller = Controller {
    order: 8,
    expo: 1.0 / 8.0,
    beta: 0.0,
    safe: 0.9,
    max_shrink: 0.333,
    max_growth: 6.0,
};

/// The DOP853 integrator.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Dop853 {
    tol: Tolerances,
}

impl Dop853 {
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

impl Integrator for Dop853 {
    fn name(&self) -> String {
        "dop853 (dormand-prince 8(5,3))".into()
    }

    fn dense_output_terms(&self) -> usize {
        TERMS
    }

    fn integrate(&self, run: IntegrationRun<'_>) -> Result<Vec<f64>> {
        if run.trajectory.terms() != TERMS {
            return Err(crate::error::Error::analysis(format!(
                "internal: DOP853 fills a trajectory of {TERMS} terms per step, not {}",
                run.trajectory.terms()
            )));
        }
        integrate_pair::<ALL_STAGES, { TERMS - 1 }>(&self.tol, run)
    }
}

/// The vectors of one step: the stages `k_0..k_15` (12 for the step, 4 more for the dense
/// output) and the dense output's coefficients `r2..r8`.
type Workspace = StageVectors<ALL_STAGES, { TERMS - 1 }>;

/// `sum_j a_j k_j[i]` over the sparse row `row`.
fn combine(row: &[(usize, f64)], k: &[Vec<f64>], i: usize) -> f64 {
    row.iter().fold(0.0, |acc, &(j, a)| acc + a * k[j][i])
}

impl Workspace {
    /// Stage `s` of the step from `(t, y)` of size `h`, evaluated at `t_s`.
    fn stage(&mut self, sys: &dyn OdeSystem, s: usize, t_s: f64, h: f64) {
        let row = A[s];
        for (i, (ys, &y)) in self.ys.iter_mut().zip(&self.y).enumerate() {
            *ys = y + h * combine(row, &self.k, i);
        }
        sys.rhs(t_s, &self.ys, &mut self.k[s]);
    }

    /// The error norm of the step of size `h` (with `y1` and the stages computed).
    fn error_norm(&self, tol: &Tolerances, h: f64) -> f64 {
        let (mut err5, mut err3) = (0.0, 0.0);
        for (i, (&y0, &y1)) in self.y.iter().zip(&self.y1).enumerate() {
            let sk = tol.scale(y0, y1);
            let e3 = combine(A[END], &self.k, i) - combine(&BHH, &self.k, i);
            let e5 = combine(&ER, &self.k, i);
            err3 += (e3 / sk).powi(2);
            err5 += (e5 / sk).powi(2);
        }
        let mut deno = err5 + 0.01 * err3;
        if deno <= 0.0 {
            deno = 1.0;
        }
        h.abs() * err5 * (1.0 / (self.y.len() as f64 * deno)).sqrt()
    }

    /// The dense output of the accepted step `[t, t + h]` (stages 12 to 15 computed),
    /// appended to `trajectory`.
    fn push_dense_output(&mut self, trajectory: &mut Trajectory, t: f64, h: f64) {
        let k = &self.k;
        let [r2, r3, r4, rest @ ..] = &mut self.r;
        for i in 0..self.y.len() {
            let ydiff = self.y1[i] - self.y[i];
            let bspl = h * k[0][i] - ydiff;
            r2[i] = ydiff;
            r3[i] = bspl;
            r4[i] = ydiff - h * k[END][i] - bspl;
            for (r, row) in rest.iter_mut().zip(D) {
                r[i] = h * combine(row, k, i);
            }
        }
        let [r2, r3, r4, r5, r6, r7, r8] = &self.r;
        trajectory.push_step(t, h, &[&self.y, r2, r3, r4, r5, r6, r7, r8]);
    }
}

impl EmbeddedPair for Workspace {
    const NAME: &'static str = "DOP853";
    const CONTROLLER: Controller = CONTROLLER;
    const ATTEMPT_EVALUATIONS: usize = STAGES - 1;
    const ACCEPT_EVALUATIONS: usize = 1 + ALL_STAGES - END - 1;

    fn attempt(
        &mut self,
        sys: &dyn OdeSystem,
        t: f64,
        h: f64,
        t_new: f64,
        tol: &Tolerances,
    ) -> f64 {
        for (s, &c) in C.iter().enumerate().take(STAGES).skip(1) {
            let t_s = if c == 1.0 { t_new } else { t + c * h };
            self.stage(sys, s, t_s, h);
        }
        for (i, (y1, &y)) in self.y1.iter_mut().zip(&self.y).enumerate() {
            *y1 = y + h * combine(A[END], &self.k, i);
        }
        self.error_norm(tol, h)
    }

    fn accept(
        &mut self,
        sys: &dyn OdeSystem,
        trajectory: &mut Trajectory,
        t: f64,
        h: f64,
        t_new: f64,
    ) {
        sys.rhs(t_new, &self.y1, &mut self.k[END]);
        for (s, &c) in C.iter().enumerate().take(ALL_STAGES).skip(END + 1) {
            self.stage(sys, s, t + c * h, h);
        }
        self.push_dense_output(trajectory, t, h);
        self.advance(END);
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

    /// y' = y cos t, y(0) = 1: y = exp(sin t) (a non-autonomous, non-linear-in-t solution).
    struct ExpSin;
    impl OdeSystem for ExpSin {
        fn dim(&self) -> usize {
            1
        }
        fn rhs(&self, t: f64, y: &[f64], d: &mut [f64]) {
            d[0] = y[0] * t.cos();
        }
    }

    fn run(
        solver: &dyn Integrator,
        system: &dyn OdeSystem,
        t1: f64,
        y0: &[f64],
    ) -> (Vec<f64>, Trajectory, IntegrationStats) {
        let mut traj = Trajectory::with_terms(y0.len(), solver.dense_output_terms());
        let mut stats = IntegrationStats::default();
        let y = solver
            .integrate(IntegrationRun {
                system,
                t0: 0.0,
                t1,
                y0,
                trajectory: &mut traj,
                stats: &mut stats,
            })
            .unwrap();
        (y, traj, stats)
    }

    #[test]
    fn oscillator_matches_the_exact_solution_and_dense_output_is_accurate() {
        let w = 5.0;
        let (y, traj, stats) = run(
            &Dop853::new(1e-10, 1e-10).unwrap(),
            &Oscillator(w),
            10.0,
            &[1.0, 0.0],
        );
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
        // 1 + HINIT's 1, 11 per attempt, 4 per accepted step.
        assert_eq!(
            stats.rhs_evaluations,
            2 + 11 * (stats.accepted_steps + stats.rejected_steps) + 4 * stats.accepted_steps
        );
    }

    /// Integrates `system` over `[0, t1]` with `steps` equal steps of the pair (no step-size
    /// control).
    fn fixed_steps(system: &dyn OdeSystem, t1: f64, y0: &[f64], steps: usize) -> Trajectory {
        let h = t1 / steps as f64;
        let tol = Tolerances::new(1e-8, 1e-8).unwrap();
        let mut w = Workspace::new(y0);
        let mut traj = Trajectory::with_terms(y0.len(), TERMS);
        system.rhs(0.0, &w.y, &mut w.k[0]);
        for j in 0..steps {
            let (t, t_new) = (j as f64 * h, (j + 1) as f64 * h);
            w.attempt(system, t, h, t_new, &tol);
            w.accept(system, &mut traj, t, h, t_new);
        }
        traj
    }

    #[test]
    fn global_error_falls_as_the_eighth_power_of_the_step_and_dense_output_as_the_seventh() {
        // Fixed steps on y' = y cos t (y = exp(sin t)) over [0, 4]: the error at the end
        // (order 8) and the largest error of the dense output between the steps, where the
        // interpolant's own error (a continuous extension of order 7: O(h^8) inside each
        // step) adds to the global error (order 8). Halving the step must divide both by
        // about 2^8 (measured slopes 8.2 and 8.1).
        let exact = |t: f64| t.sin().exp();
        let errors = |steps: usize| {
            let traj = fixed_steps(&ExpSin, 4.0, &[1.0], steps);
            let mut y = [0.0];
            traj.state_at(4.0, &mut y);
            let end = (y[0] - exact(4.0)).abs();
            let mut dense: f64 = 0.0;
            for i in 0..steps {
                for s in [0.17, 0.5, 0.83] {
                    let t = 4.0 * (i as f64 + s) / steps as f64;
                    traj.state_at(t, &mut y);
                    dense = dense.max((y[0] - exact(t)).abs());
                }
            }
            (end, dense)
        };
        let (e1, d1) = errors(8);
        let (e2, d2) = errors(16);
        let (e3, d3) = errors(32);
        let slope = |a: f64, b: f64| (a / b).log2();
        println!(
            "DOP853 on exp(sin t): end error {e1:.2e} {e2:.2e} {e3:.2e} (slopes {:.2} {:.2}), \
             dense output {d1:.2e} {d2:.2e} {d3:.2e} (slopes {:.2} {:.2})",
            slope(e1, e2),
            slope(e2, e3),
            slope(d1, d2),
            slope(d2, d3)
        );
        assert!(e3 > 1e-14, "the errors must stay above rounding: {e3:e}");
        assert!((slope(e2, e3) - 8.0).abs() < 0.6, "{e1:e} {e2:e} {e3:e}");
        assert!((slope(d2, d3) - 8.0).abs() < 0.6, "{d1:e} {d2:e} {d3:e}");
    }

    #[test]
    fn oscillator_dense_output_error_falls_as_the_eighth_power_of_the_step() {
        // Harmonic oscillator, fixed steps: the interpolant's largest error inside the steps
        // falls as h^8 (measured slope 8.0).
        let w = 2.0;
        let dense_error = |steps: usize| {
            let traj = fixed_steps(&Oscillator(w), 3.0, &[1.0, 0.0], steps);
            let mut y = [0.0; 2];
            (0..steps * 7)
                .map(|i| {
                    let t = 3.0 * (i as f64 + 0.5) / (steps * 7) as f64;
                    traj.state_at(t, &mut y);
                    (y[0] - (w * t).cos()).abs()
                })
                .fold(0.0, f64::max)
        };
        let (a, b) = (dense_error(6), dense_error(12));
        let slope = (a / b).log2();
        println!("DOP853 dense output on the oscillator: {a:.2e} {b:.2e}, slope {slope:.2}");
        assert!((slope - 8.0).abs() < 0.6, "{a:e} {b:e}");
    }

    #[test]
    fn error_falls_with_the_tolerance_and_needs_fewer_evaluations_than_dopri5() {
        let w = 5.0;
        let at = |solver: &dyn Integrator| {
            let (y, _, stats) = run(solver, &Oscillator(w), 20.0, &[1.0, 0.0]);
            ((y[0] - (w * 20.0).cos()).abs(), stats.rhs_evaluations)
        };
        let (e6, _) = at(&Dop853::new(1e-6, 1e-6).unwrap());
        let (e8, n8) = at(&Dop853::new(1e-8, 1e-8).unwrap());
        let (e10, _) = at(&Dop853::new(1e-10, 1e-10).unwrap());
        assert!(e8 < e6 / 10.0 && e10 < e8 / 10.0, "{e6:e} {e8:e} {e10:e}");
        let (d8, m8) = at(&super::super::dopri5::Dopri5::new(1e-8, 1e-8).unwrap());
        println!("oscillator at 1e-8: DOP853 {e8:.2e} in {n8}, DOPRI5 {d8:.2e} in {m8}");
        assert!(n8 < m8, "{n8} {m8}");
    }

    #[test]
    fn a_trajectory_of_the_wrong_size_is_refused() {
        let mut traj = Trajectory::new(2);
        let mut stats = IntegrationStats::default();
        let r = Dop853::new(1e-8, 1e-8).unwrap().integrate(IntegrationRun {
            system: &Oscillator(1.0),
            t0: 0.0,
            t1: 1.0,
            y0: &[1.0, 0.0],
            trajectory: &mut traj,
            stats: &mut stats,
        });
        assert!(r.is_err());
        assert!(Dop853::new(0.0, 1e-8).is_err());
    }
}
