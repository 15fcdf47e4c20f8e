//! The paper's analytical model (section 3): every gondola a point mass m on a massless arm of
//! length L, hinged at radius R on the wheel, with optional viscous hinge damping.
//!
//! The equation of motion is derived from the kinematic chain ([`super::kinematics`]) by
//! d'Alembert's principle for the single coordinate theta: with r the centre of mass and
//! J = dr/dtheta = u x (r - r_hinge) (u the hinge axis), the acceleration is
//! a = a0 + thdd J, where a0 is the acceleration at thdd = 0, and the generalised force
//! balance m (a - g) . J = -c thd gives
//!
//! ```text
//! thdd = -((a0 - g) . J + c thd / m) / (J . J).
//! ```
//!
//! This is the corrected eq. (7) of `ERRATA.md` (tests compare the two at random states and
//! over a whole ride, to round-off). The model integrates either form: by default the
//! transcription of eq. (7) ([`EquationForm::ClosedForm`], the analytical model's own equation,
//! about a fifth of the cost), or the kinematic derivation ([`EquationForm::Kinematic`]). The passenger
//! g-force is always (a_p - g) / g at the passenger point on the gondola axis, in frame P,
//! from the kinematic chain: one pass with zero swing acceleration gives a0 at the point,
//! then a_p = a0 + thdd (u x d_p).
//!
//! State layout: `[theta_0, thetadot_0, theta_1, thetadot_1, ...]`.

use super::closed_form;
use super::closed_form::Trig;
use super::equilibrium::EquilibriumModel;
use super::kinematics::{
    EnterpriseChain, FrameMotion, JointMotion, SWING_JOINT, WheelMotion, gravity, passenger_g_force,
};
use super::model::{GondolaOutput, HingeLoads, ModelKind, RideModel};
use super::params::RideParameters;
use super::sequence::Drive;
use crate::error::Result;

/// How the swing acceleration is computed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum EquationForm {
    /// The closed-form corrected eq. (7) of ERRATA (the default: it is the analytical
    /// model's equation, and the cheapest to evaluate).
    #[default]
    ClosedForm,
    /// From the kinematic chain by d'Alembert's principle (general: the route the multibody
    /// models take).
    Kinematic,
}

/// Point-mass gondolas on the Enterprise's chain of frames.
#[derive(Debug, Clone)]
pub struct PointMassGondolas {
    params: RideParameters,
    chain: EnterpriseChain,
    form: EquationForm,
    damping_n_m_s_per_rad: f64,
    /// (sin, cos) of each gondola's spin offset 2 pi k / n.
    offsets: Vec<(f64, f64)>,
}

impl PointMassGondolas {
    /// The model for validated `params`.
    pub fn new(params: &RideParameters, form: EquationForm) -> Result<Self> {
        params.validate()?;
        Ok(Self {
            params: params.clone(),
            chain: EnterpriseChain::new(params),
            form,
            damping_n_m_s_per_rad: params.hinge_damping_n_m_s_per_rad(),
            offsets: (0..params.gondola_count)
                .map(|k| params.gondola_offset_rad(k).sin_cos())
                .collect(),
        })
    }

    /// The parameters.
    pub fn params(&self) -> &RideParameters {
        &self.params
    }

    /// The equation form in use.
    pub fn form(&self) -> EquationForm {
        self.form
    }

    /// Gondola `k`'s frame 3 at (theta, thetadot) with zero swing acceleration.
    fn frame_at_rest_acceleration(
        &self,
        wheel: &WheelMotion,
        k: usize,
        theta: f64,
        theta_dot: f64,
    ) -> FrameMotion {
        self.chain.gondola(
            wheel,
            k,
            JointMotion {
                angle: theta,
                rate: theta_dot,
                accel: 0.0,
            },
        )
    }

    /// d'Alembert on frame 3 computed with zero swing acceleration: thdd such that
    /// m (a0 + thdd J - g) . J = -c thd, J = u x d.
    fn dalembert(&self, frame: &FrameMotion, theta_dot: f64) -> f64 {
        let local = EnterpriseChain::axis_point(self.params.l_m);
        let a0 = frame.point(&local).acceleration;
        let j = frame
            .joint_axis(SWING_JOINT)
            .cross(&(frame.rotation * local));
        let residual = (a0 - gravity(self.params.g_m_s2)).dot(&j);
        -(residual + self.damping_n_m_s_per_rad * theta_dot / self.params.m_kg) / j.norm_squared()
    }

    /// Swing acceleration of gondola `k` by d'Alembert's principle on the kinematic chain.
    pub fn theta_ddot_kinematic(
        &self,
        wheel: &WheelMotion,
        k: usize,
        theta: f64,
        theta_dot: f64,
    ) -> f64 {
        let frame = self.frame_at_rest_acceleration(wheel, k, theta, theta_dot);
        self.dalembert(&frame, theta_dot)
    }

    /// Sines and cosines for gondola `k` given those of the drive's psi and phi.
    fn trig(&self, psi: (f64, f64), phi: (f64, f64), k: usize, theta: f64) -> Trig {
        let (sb, cb) = self.offsets[k];
        Trig {
            psi,
            phi: (phi.0 * cb + phi.1 * sb, phi.1 * cb - phi.0 * sb),
            theta: theta.sin_cos(),
        }
    }

    /// Swing acceleration of gondola `k` from the closed-form corrected eq. (7).
    pub fn theta_ddot_closed_form(
        &self,
        drive: &Drive,
        k: usize,
        theta: f64,
        theta_dot: f64,
    ) -> f64 {
        let trig = self.trig(drive.psi.sin_cos(), drive.phi.sin_cos(), k, theta);
        closed_form::theta_ddot_trig(
            &self.params,
            drive,
            &trig,
            theta_dot,
            self.damping_n_m_s_per_rad,
        )
    }

    /// Outputs of gondola `k` at swing state (theta, thetadot) with the passenger point at
    /// `passenger_from_hinge_m`: one pass down the chain with zero swing acceleration, then
    /// a = a0 + thdd (u x d) at the passenger point.
    pub fn gondola_output(
        &self,
        drive: &Drive,
        wheel: &WheelMotion,
        k: usize,
        theta: f64,
        theta_dot: f64,
        passenger_from_hinge_m: f64,
    ) -> GondolaOutput {
        let frame = self.frame_at_rest_acceleration(wheel, k, theta, theta_dot);
        let theta_ddot = self.swing_acceleration(drive, &frame, k, theta, theta_dot);
        let local = EnterpriseChain::axis_point(passenger_from_hinge_m);
        let a = self.point_acceleration(&frame, &local, theta_ddot);
        GondolaOutput {
            theta_rad: theta,
            theta_dot_rad_s: theta_dot,
            theta_ddot_rad_s2: theta_ddot,
            g_force: passenger_g_force(&frame, &a, self.params.g_m_s2),
        }
    }

    /// Swing acceleration of gondola `k` in the model's equation form, given its frame 3 at
    /// zero swing acceleration.
    fn swing_acceleration(
        &self,
        drive: &Drive,
        frame: &FrameMotion,
        k: usize,
        theta: f64,
        theta_dot: f64,
    ) -> f64 {
        match self.form {
            EquationForm::Kinematic => self.dalembert(frame, theta_dot),
            EquationForm::ClosedForm => self.theta_ddot_closed_form(drive, k, theta, theta_dot),
        }
    }

    /// Absolute acceleration of the point `local` of frame 3 (built with zero swing
    /// acceleration) for the swing acceleration `theta_ddot`.
    fn point_acceleration(
        &self,
        frame: &FrameMotion,
        local: &nalgebra::Vector3<f64>,
        theta_ddot: f64,
    ) -> nalgebra::Vector3<f64> {
        let j = frame
            .joint_axis(SWING_JOINT)
            .cross(&(frame.rotation * local));
        frame.point(local).acceleration + j * theta_ddot
    }

    /// The kinematic chain.
    pub fn chain(&self) -> &EnterpriseChain {
        &self.chain
    }
}

impl RideModel for PointMassGondolas {
    fn kind(&self) -> ModelKind {
        ModelKind::Analytical
    }

    fn name(&self) -> String {
        match self.form {
            EquationForm::Kinematic => {
                "analytical model: point-mass gondolas, equation of motion from the kinematic chain"
                    .into()
            }
            EquationForm::ClosedForm => {
                "analytical model: point-mass gondolas, closed-form corrected eq. (7)".into()
            }
        }
    }

    fn gondola_count(&self) -> usize {
        self.params.gondola_count
    }

    fn state_len(&self) -> usize {
        2 * self.params.gondola_count
    }

    /// Every gondola at rest in its instantaneous equilibrium (eq. 9 at the initial spin rate).
    fn initial_state(&self, drive: &Drive) -> Result<Vec<f64>> {
        let eq = EquilibriumModel::new(&self.params, drive.phi_dot);
        let mut y = vec![0.0; self.state_len()];
        for k in 0..self.params.gondola_count {
            y[2 * k] = eq.theta_eq(drive.psi, drive.phi + self.params.gondola_offset_rad(k))?;
        }
        Ok(y)
    }

    fn derivative(&self, drive: &Drive, state: &[f64], out: &mut [f64]) {
        let n = self.params.gondola_count;
        match self.form {
            EquationForm::Kinematic => {
                let wheel = self.chain.wheel(drive);
                for k in 0..n {
                    let (th, thd) = (state[2 * k], state[2 * k + 1]);
                    out[2 * k] = thd;
                    out[2 * k + 1] = self.theta_ddot_kinematic(&wheel, k, th, thd);
                }
            }
            EquationForm::ClosedForm => {
                let (psi, phi) = (drive.psi.sin_cos(), drive.phi.sin_cos());
                for k in 0..n {
                    let (th, thd) = (state[2 * k], state[2 * k + 1]);
                    let trig = self.trig(psi, phi, k, th);
                    out[2 * k] = thd;
                    out[2 * k + 1] = closed_form::theta_ddot_trig(
                        &self.params,
                        drive,
                        &trig,
                        thd,
                        self.damping_n_m_s_per_rad,
                    );
                }
            }
        }
    }

    fn output_of(&self, drive: &Drive, state: &[f64], k: usize) -> GondolaOutput {
        let wheel = self.chain.wheel(drive);
        let s = self.params.passenger_from_hinge_m;
        self.gondola_output(drive, &wheel, k, state[2 * k], state[2 * k + 1], s)
    }

    fn outputs(&self, drive: &Drive, state: &[f64], out: &mut [GondolaOutput]) {
        let wheel = self.chain.wheel(drive);
        let s = self.params.passenger_from_hinge_m;
        for (k, o) in out.iter_mut().enumerate().take(self.params.gondola_count) {
            *o = self.gondola_output(drive, &wheel, k, state[2 * k], state[2 * k + 1], s);
        }
    }

    /// The point mass's inertial force `-m (a - g)`, half on each tip; the hinge damper's
    /// reaction `c thetad` about the joint axis.
    fn hinge_loads(&self, drive: &Drive, state: &[f64], out: &mut [HingeLoads]) {
        let wheel = self.chain.wheel(drive);
        let to_wheel = wheel.wheel.rotation.transpose();
        let cm = EnterpriseChain::axis_point(self.params.l_m);
        let g = gravity(self.params.g_m_s2);
        for (k, o) in out.iter_mut().enumerate().take(self.params.gondola_count) {
            let (theta, theta_dot) = (state[2 * k], state[2 * k + 1]);
            let frame = self.frame_at_rest_acceleration(&wheel, k, theta, theta_dot);
            let theta_ddot = self.swing_acceleration(drive, &frame, k, theta, theta_dot);
            let a = self.point_acceleration(&frame, &cm, theta_ddot);
            let half = to_wheel * (-(a - g) * (0.5 * self.params.m_kg));
            *o = HingeLoads {
                force_a_n: half,
                force_b_n: half,
                torque_n_m: to_wheel
                    * frame.joint_axis(SWING_JOINT)
                    * (self.damping_n_m_s_per_rad * theta_dot),
            };
        }
    }

    /// The linearised swing frequency (eq. 11) is at most `sqrt(omega_0^2 + Omega^2 (R / L +
    /// 1))`; hinge damping adds the rate `c / (m L^2)`.
    fn fastest_rate_rad_s(&self, spin_rate_rad_s: f64) -> f64 {
        let p = &self.params;
        let w2 = spin_rate_rad_s * spin_rate_rad_s;
        (p.omega_0_rad_s().powi(2) + w2 * (p.r_m / p.l_m + 1.0)).sqrt()
            + self.damping_n_m_s_per_rad / (p.m_kg * p.l_m * p.l_m)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// xorshift64*: deterministic pseudo-random numbers in [lo, hi).
    struct Rng(u64);
    impl Rng {
        fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
            self.0 ^= self.0 >> 12;
            self.0 ^= self.0 << 25;
            self.0 ^= self.0 >> 27;
            let u = (self.0.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 11) as f64 / (1u64 << 53) as f64;
            lo + (hi - lo) * u
        }
    }

    #[test]
    fn kinematic_derivation_agrees_with_the_corrected_eq_7_and_errata_g_forces() {
        let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
        let base = RideParameters::default();
        let mut worst = (0.0f64, 0.0f64, 0.0f64);
        for _ in 0..500 {
            let params = RideParameters {
                d_m: rng.uniform(0.0, 12.0),
                h_m: rng.uniform(-2.0, 2.0),
                hinge_damping_ratio: rng.uniform(0.0, 0.3),
                ..base.clone()
            };
            let model = PointMassGondolas::new(&params, EquationForm::Kinematic).unwrap();
            let drive = Drive {
                psi: rng.uniform(-0.5, 1.6),
                psi_dot: rng.uniform(-0.3, 0.3),
                psi_ddot: rng.uniform(-0.5, 0.5),
                phi: rng.uniform(-7.0, 7.0),
                phi_dot: rng.uniform(-2.0, 2.0),
                phi_ddot: rng.uniform(-0.5, 0.5),
            };
            let k = (rng.uniform(0.0, 20.0) as usize).min(19);
            let (th, thd) = (rng.uniform(-3.0, 3.0), rng.uniform(-3.0, 3.0));
            let wheel = model.chain().wheel(&drive);
            let kin = model.theta_ddot_kinematic(&wheel, k, th, thd);
            let closed = model.theta_ddot_closed_form(&drive, k, th, thd);
            worst.0 = worst.0.max((kin - closed).abs() / (1.0 + closed.abs()));
            let out = model.gondola_output(&drive, &wheel, k, th, thd, params.l_m);
            let dk = Drive {
                phi: drive.phi + params.gondola_offset_rad(k),
                ..drive
            };
            let g = closed_form::g_force_at_centre_of_mass(&params, &dk, th, thd, closed);
            for c in [0, 2] {
                worst.1 = worst.1.max((out.g_force[c] - g[c]).abs());
            }
            // Gy at the centre of mass is the hinge damping torque only.
            let gy_expect = -params.hinge_damping_n_m_s_per_rad() * thd
                / (params.m_kg * params.l_m * params.g_m_s2);
            worst.2 = worst
                .2
                .max((out.g_force[1] - gy_expect).abs())
                .max((g[1] - gy_expect).abs());
        }
        println!(
            "500 random states: kinematic vs corrected eq. 7: thdd {:.1e} (relative), \
             Gx/Gz {:.1e}, Gy {:.1e}",
            worst.0, worst.1, worst.2
        );
        assert!(worst.0 < 1e-12, "theta_ddot mismatch {:e}", worst.0);
        assert!(worst.1 < 1e-12, "Gx/Gz mismatch {:e}", worst.1);
        assert!(worst.2 < 1e-12, "Gy mismatch {:e}", worst.2);
    }

    #[test]
    fn printed_eq_7_disagrees_with_the_kinematics_when_the_arm_moves() {
        let params = RideParameters::default();
        let model = PointMassGondolas::new(&params, EquationForm::Kinematic).unwrap();
        let drive = Drive {
            psi: 0.7,
            psi_dot: 0.04,
            phi: 1.0,
            phi_dot: 1.55,
            ..Drive::default()
        };
        let wheel = model.chain().wheel(&drive);
        let kin = model.theta_ddot_kinematic(&wheel, 0, 1.2, 0.1);
        let printed = closed_form::theta_ddot_as_printed(&params, &drive, 1.2);
        assert!((kin - printed).abs() > 1e-4, "{kin} {printed}");
    }

    #[test]
    fn lateral_g_off_the_centre_of_mass_is_linear_in_the_distance() {
        // Gy(s) = (1 - s / L) Gy(hinge) for the undamped point mass: zero at s = L.
        let params = RideParameters::default();
        let model = PointMassGondolas::new(&params, EquationForm::Kinematic).unwrap();
        let drive = Drive {
            psi: 1.0,
            psi_dot: 0.03,
            phi: 2.0,
            phi_dot: 1.55,
            ..Drive::default()
        };
        let wheel = model.chain().wheel(&drive);
        let gy = |s: f64| model.gondola_output(&drive, &wheel, 3, 1.3, 0.4, s).g_force[1];
        let (g0, l) = (gy(0.0), params.l_m);
        assert!(g0.abs() > 0.01);
        assert!(gy(l).abs() < 1e-13);
        assert!((gy(0.5 * l) - 0.5 * g0).abs() < 1e-12);
    }
}
