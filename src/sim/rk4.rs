//! The classical fourth-order Runge-Kutta method with a fixed step.
//!
//! Each interval [t0, t1] is divided into the smallest whole number of equal steps not longer
//! than the requested step, so steps end exactly on t1 (and on every discontinuity when the
//! caller integrates piecewise). Continuous output is the cubic Hermite interpolant through the
//! step ends, which is fourth-order like the method (Hairer, Norsett & Wanner, *Solving
//! Ordinary Differential Equations I*, sec. II.1 and II.6).

use super::ode::{IntegrationRun, Integrator, check_interval};
use crate::error::{Error, Result};

/// Fixed-step RK4.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rk4 {
    step_s: f64,
}

impl Rk4 {
    /// RK4 with steps of at most `step_s` seconds.
    pub fn new(step_s: f64) -> Result<Self> {
        if !(step_s.is_finite() && step_s > 0.0) {
            return Err(Error::parameter(
                "fixed step",
                format!("the step must be a positive time in s, got {step_s}"),
            ));
        }
        Ok(Self { step_s })
    }

    /// The largest step, s.
    pub fn step_s(&self) -> f64 {
        self.step_s
    }
}

impl Integrator for Rk4 {
    fn name(&self) -> String {
        "runge-kutta-4 (fixed step)".into()
    }

    fn integrate(&self, run: IntegrationRun<'_>) -> Result<Vec<f64>> {
        let n = check_interval(&run)?;
        let (sys, t0, t1, traj, stats) = (run.system, run.t0, run.t1, run.trajectory, run.stats);
        let steps = ((t1 - t0) / self.step_s * (1.0 - 1e-12)).ceil().max(1.0);
        if steps > 1e8 {
            return Err(Error::parameter(
                "fixed step",
                format!(
                    "{} s needs {steps:e} steps of {} s; use a larger step",
                    t1 - t0,
                    self.step_s
                ),
            ));
        }
        let steps = steps as usize;
        let h = (t1 - t0) / steps as f64;
        let mut y = run.y0.to_vec();
        let (mut k1, mut k2, mut k3, mut k4) =
            (vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        let mut ys = vec![0.0; n];
        let mut y1 = vec![0.0; n];
        sys.rhs(t0, &y, &mut k1);
        stats.rhs_evaluations += 1;
        for j in 0..steps {
            let t = t0 + h * j as f64;
            traj.check_room(t)?;
            let t_next = if j + 1 == steps {
                t1
            } else {
                t0 + h * (j + 1) as f64
            };
            let tm = t + 0.5 * h;
            for i in 0..n {
                ys[i] = y[i] + 0.5 * h * k1[i];
            }
            sys.rhs(tm, &ys, &mut k2);
            for i in 0..n {
                ys[i] = y[i] + 0.5 * h * k2[i];
            }
            sys.rhs(tm, &ys, &mut k3);
            for i in 0..n {
                ys[i] = y[i] + h * k3[i];
            }
            sys.rhs(t_next, &ys, &mut k4);
            for i in 0..n {
                y1[i] = y[i] + h / 6.0 * (k1[i] + 2.0 * (k2[i] + k3[i]) + k4[i]);
            }
            // f at the new point: the Hermite end slope and the next step's k1.
            sys.rhs(t_next, &y1, &mut k2);
            stats.rhs_evaluations += 4;
            traj.push_hermite(t, t_next - t, &y, &k1, &y1, &k2);
            stats.accepted_steps += 1;
            std::mem::swap(&mut y, &mut y1);
            std::mem::swap(&mut k1, &mut k2);
        }
        Ok(y)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::ode::{IntegrationStats, OdeSystem, Trajectory};

    struct Decay;
    impl OdeSystem for Decay {
        fn dim(&self) -> usize {
            1
        }
        fn rhs(&self, _t: f64, y: &[f64], d: &mut [f64]) {
            d[0] = -y[0];
        }
    }

    #[test]
    fn fourth_order_convergence_and_exact_end() {
        let err = |h: f64| {
            let mut traj = Trajectory::new(1);
            let mut stats = IntegrationStats::default();
            let y = Rk4::new(h)
                .unwrap()
                .integrate(IntegrationRun {
                    system: &Decay,
                    t0: 0.0,
                    t1: 1.0,
                    y0: &[1.0],
                    trajectory: &mut traj,
                    stats: &mut stats,
                })
                .unwrap();
            assert_eq!(traj.span().map(|s| s.1), Some(1.0));
            (y[0] - (-1.0f64).exp()).abs()
        };
        let (e1, e2) = (err(0.1), err(0.05));
        let order = (e1 / e2).log2();
        assert!((order - 4.0).abs() < 0.1, "observed order {order}");
        // A step that does not divide the interval is shortened to end on it.
        let mut traj = Trajectory::new(1);
        let mut stats = IntegrationStats::default();
        Rk4::new(0.3)
            .unwrap()
            .integrate(IntegrationRun {
                system: &Decay,
                t0: 0.0,
                t1: 1.0,
                y0: &[1.0],
                trajectory: &mut traj,
                stats: &mut stats,
            })
            .unwrap();
        assert_eq!(traj.steps(), 4);
        assert!(Rk4::new(-1.0).is_err());
    }
}
