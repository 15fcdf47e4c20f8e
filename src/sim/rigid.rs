//! The rigid multibody model (paper section 4): rigid gondolas with rotary inertia, each hung
//! from the two boom tips it sits between by a spherical and a telescopic joint (a hinge about
//! the tip-to-tip line, [`super::hinge`]), on a rigid wheel frame driven by the prescribed lift
//! and spin.
//!
//! With the frame rigid the tips do not move relative to the wheel frame W, so the swing of
//! each gondola is one rotation about a fixed axis of W and its equation of motion is the
//! moment balance about that axis. [`RigidGondolas::derivative`] evaluates it in the gondola's
//! body axes, where its centre of mass and inertia tensor are constant (a fifth of the work of
//! the general moving-tip form in [`super::hinge::HingeDynamics`], which the outputs and the
//! hinge loads use, and which a test checks it against). With zero rotary inertia and the
//! centre of mass on the gondola axis this is the analytical model's equation (corrected eq. 7),
//! whatever the tips' distance.
//!
//! State layout: `[theta_0, thetadot_0, theta_1, thetadot_1, ...]`.

use nalgebra::{Matrix3, Vector3};

use super::gondola::GondolaBody;
use super::hinge::{HingeDynamics, Suspension, WheelState};
use super::kinematics::EnterpriseChain;
use super::model::{GondolaOutput, HingeLoads, ModelKind, RideModel};
use super::params::RideParameters;
use super::sequence::Drive;
use crate::error::{Error, Result};

/// Where the gondolas hang: tips A and B of each gondola in wheel-frame (W) components.
#[derive(Debug, Clone, PartialEq)]
pub struct HingeGeometry {
    /// Per gondola `[tip A, tip B]`, W components, m (A at the smaller angle about the wheel
    /// axis, so that the hinge axis A -> B points along the spin direction of the angle).
    pub tips: Vec<[Vector3<f64>; 2]>,
    /// Where the geometry came from.
    pub source: String,
}

impl HingeGeometry {
    /// The analytical model's geometry: gondola k's hinge line is tangential at radius `R`,
    /// at spin angle `-2 pi k / n` in W (the chain's `R_z(-2 pi k / n)`), and its tips are
    /// where the lines of neighbouring gondolas meet, `R tan(pi / n)` either side.
    pub fn from_params(params: &RideParameters) -> Self {
        let n = params.gondola_count;
        let half = params.r_m * (std::f64::consts::PI / n as f64).tan();
        let tips = (0..n)
            .map(|k| {
                let (s, c) = (-params.gondola_offset_rad(k)).sin_cos();
                let at = |y: f64| Vector3::new(params.r_m * c - y * s, params.r_m * s + y * c, 0.0);
                [at(-half), at(half)]
            })
            .collect();
        Self {
            tips,
            source: format!(
                "ride parameters: hinge lines tangential at R = {} m, tips {:.4} m either side",
                params.r_m, half
            ),
        }
    }

    /// Radius of the hinge lines' midpoints, averaged over the gondolas, m.
    pub fn hinge_radius_m(&self) -> f64 {
        let n = self.tips.len().max(1) as f64;
        self.tips
            .iter()
            .map(|[a, b]| (0.5 * (a + b)).xy().norm())
            .sum::<f64>()
            / n
    }
}

/// Per-gondola constants of the fast rigid-frame evaluation.
#[derive(Debug, Clone, PartialEq)]
struct FixedHinge {
    /// (sin, cos) of the angle of the hinge frame H about the wheel axis (H = R_z(angle)).
    heading: (f64, f64),
    /// Tip A in H components.
    tip_a: Vector3<f64>,
}

/// The body-axes quantities of one gondola at one instant.
struct BodyState {
    theta_ddot: f64,
    /// Absolute acceleration of tip A.
    tip_a: Vector3<f64>,
    /// Absolute angular velocity.
    omega: Vector3<f64>,
    /// Absolute angular acceleration at theta'' = 0.
    alpha_0: Vector3<f64>,
    gravity: Vector3<f64>,
}

/// Rigid gondolas on a rigid frame.
#[derive(Debug, Clone)]
pub struct RigidGondolas {
    params: RideParameters,
    body: GondolaBody,
    chain: EnterpriseChain,
    suspensions: Vec<Suspension>,
    fixed: Vec<FixedHinge>,
    geometry_source: String,
    damping_n_m_s_per_rad: f64,
}

impl RigidGondolas {
    /// Gondolas `body` hung as `geometry` says, with the lift and spin of `params` and its
    /// hinge damping.
    pub fn new(
        params: &RideParameters,
        body: &GondolaBody,
        geometry: &HingeGeometry,
    ) -> Result<Self> {
        params.validate()?;
        body.validate()?;
        if geometry.tips.len() != params.gondola_count {
            return Err(Error::parameter(
                "gondola geometry",
                format!(
                    "{} hinge lines for {} gondolas",
                    geometry.tips.len(),
                    params.gondola_count
                ),
            ));
        }
        let suspensions: Vec<Suspension> = geometry
            .tips
            .iter()
            .map(|[a, b]| Suspension::new(body, *a, *b))
            .collect();
        let fixed = suspensions
            .iter()
            .map(|s| {
                let x = s.frame.column(0);
                let heading = (x.y, x.x);
                FixedHinge {
                    heading,
                    tip_a: s.frame.transpose() * s.tip_a,
                }
            })
            .collect();
        Ok(Self {
            params: params.clone(),
            body: body.clone(),
            chain: EnterpriseChain::new(params),
            suspensions,
            fixed,
            geometry_source: geometry.source.clone(),
            damping_n_m_s_per_rad: params.hinge_damping_n_m_s_per_rad(),
        })
    }

    /// The gondola.
    pub fn body(&self) -> &GondolaBody {
        &self.body
    }

    /// The suspensions, one per gondola.
    pub fn suspensions(&self) -> &[Suspension] {
        &self.suspensions
    }

    /// The wheel frame's state for `drive`.
    pub fn wheel_state(&self, drive: &Drive) -> WheelState {
        WheelState::from_motion(&self.chain.wheel(drive).wheel, self.params.g_m_s2)
    }

    /// Swing acceleration of gondola `k` by the fast body-axes evaluation.
    pub fn theta_ddot(&self, wheel: &WheelState, k: usize, theta: f64, theta_dot: f64) -> f64 {
        self.body_state(wheel, k, theta, theta_dot).theta_ddot
    }

    /// The fast body-axes evaluation of gondola `k`: with the joint axis `s = -y` (body),
    /// `Omega = w - thd y`, `alpha_0 = alpha + w x (-thd y)`, the moment about tip A gives
    /// `theta''`. Inlined: the right-hand side keeps only `theta''`, and the compiler then
    /// drops the rest.
    #[inline(always)]
    fn body_state(&self, wheel: &WheelState, k: usize, theta: f64, theta_dot: f64) -> BodyState {
        let f = &self.fixed[k];
        let (s, c) = f.heading;
        // W -> H (a rotation about z), then H -> body (R_y(-theta)^T).
        let to_h = |v: &Vector3<f64>| Vector3::new(c * v.x + s * v.y, c * v.y - s * v.x, v.z);
        let (st, ct) = theta.sin_cos();
        let to_b = |v: Vector3<f64>| Vector3::new(ct * v.x + st * v.z, v.y, ct * v.z - st * v.x);
        let w_h = to_h(&wheel.omega);
        let alpha_h = to_h(&wheel.alpha);
        let a_a = to_h(&wheel.origin_acceleration)
            + alpha_h.cross(&f.tip_a)
            + w_h.cross(&w_h.cross(&f.tip_a));
        let w = to_b(w_h);
        let alpha = to_b(alpha_h);
        let gravity = to_b(to_h(&wheel.gravity));
        let sus = &self.suspensions[k];
        let r = &sus.centre_of_mass;
        let j = &sus.inertia;
        let omega = Vector3::new(w.x, w.y - theta_dot, w.z);
        let alpha_0 = Vector3::new(
            alpha.x + theta_dot * w.z,
            alpha.y,
            alpha.z - theta_dot * w.x,
        );
        let tip_a = to_b(a_a);
        let a_c0 = tip_a + alpha_0.cross(r) + omega.cross(&omega.cross(r));
        let moment_y =
            (r.cross(&((a_c0 - gravity) * sus.mass_kg)) + j * alpha_0 + omega.cross(&(j * omega)))
                .y;
        BodyState {
            theta_ddot: (moment_y - self.damping_n_m_s_per_rad * theta_dot) / sus.hinge_inertia,
            tip_a,
            omega,
            alpha_0,
            gravity,
        }
    }

    /// Outputs of gondola `k` by the fast body-axes evaluation.
    fn output(&self, wheel: &WheelState, k: usize, theta: f64, theta_dot: f64) -> GondolaOutput {
        let b = self.body_state(wheel, k, theta, theta_dot);
        let rho = &self.suspensions[k].passenger;
        let alpha = Vector3::new(b.alpha_0.x, b.alpha_0.y - b.theta_ddot, b.alpha_0.z);
        let a = b.tip_a + alpha.cross(rho) + b.omega.cross(&b.omega.cross(rho));
        let f = (a - b.gravity) / b.gravity.norm();
        GondolaOutput {
            theta_rad: theta,
            theta_dot_rad_s: theta_dot,
            theta_ddot_rad_s2: b.theta_ddot,
            g_force: [-f.y, f.x, f.z],
        }
    }

    /// The general moving-tip dynamics of gondola `k` with the tips at rest on the rigid frame.
    pub fn hinge_dynamics(
        &self,
        wheel: &WheelState,
        k: usize,
        theta: f64,
        theta_dot: f64,
    ) -> HingeDynamics {
        let s = &self.suspensions[k];
        HingeDynamics::new(
            s,
            wheel,
            &s.rest(),
            theta,
            theta_dot,
            self.damping_n_m_s_per_rad,
        )
    }

    /// Swing angle at which gondola `k` is at rest relative to the wheel for the motion `wheel`
    /// (its swing acceleration zero at zero rate), starting from the analytical model's
    /// equilibrium `guess`.
    pub fn equilibrium_angle(&self, wheel: &WheelState, k: usize, guess: f64) -> Result<f64> {
        let f = |th: f64| self.theta_ddot(wheel, k, th, 0.0);
        solve_equilibrium(&f, guess).ok_or_else(|| {
            Error::analysis(format!(
                "no rest angle of rigid gondola {k} near {:.2} deg at the start of the ride",
                guess.to_degrees()
            ))
        })
    }
}

/// A zero of the swing acceleration `f(theta)` near `guess` where it is stable (`f` falls
/// through zero): steps of 0.02 rad outwards from `guess` until `f` changes sign, then Newton
/// with a finite-difference slope safeguarded by bisection.
pub(crate) fn solve_equilibrium(f: &dyn Fn(f64) -> f64, guess: f64) -> Option<f64> {
    const STEP: f64 = 0.02;
    let f0 = f(guess);
    if !f0.is_finite() {
        return None;
    }
    if f0 == 0.0 {
        return Some(guess);
    }
    // f > 0 below the stable root and f < 0 above it: walk towards the sign change.
    let dir = if f0 > 0.0 { 1.0 } else { -1.0 };
    let (mut a, mut fa) = (guess, f0);
    let mut bracket = None;
    for i in 1..=160 {
        let b = guess + dir * STEP * i as f64;
        let fb = f(b);
        if fb.signum() != fa.signum() {
            bracket = Some(if dir > 0.0 { (a, b) } else { (b, a) });
            break;
        }
        (a, fa) = (b, fb);
    }
    let (mut lo, mut hi) = bracket?;
    let mut x = 0.5 * (lo + hi);
    for _ in 0..200 {
        let fx = f(x);
        if fx.abs() < 1e-14 || hi - lo < 1e-15 {
            break;
        }
        if fx > 0.0 {
            lo = x;
        } else {
            hi = x;
        }
        let h = 1e-7;
        let slope = (f(x + h) - f(x - h)) / (2.0 * h);
        let newton = x - fx / slope;
        x = if slope < 0.0 && newton > lo && newton < hi {
            newton
        } else {
            0.5 * (lo + hi)
        };
    }
    Some(x)
}

impl RideModel for RigidGondolas {
    fn name(&self) -> String {
        format!(
            "rigid multibody model: rigid gondolas ({} kg, hinge inertia {:.2} kg m^2) on a \
             spherical and a telescopic joint at two boom tips of a rigid frame ({})",
            self.body.mass_kg,
            self.body.hinge_inertia_kg_m2(),
            self.geometry_source
        )
    }

    fn kind(&self) -> ModelKind {
        ModelKind::Rigid
    }

    fn gondola_count(&self) -> usize {
        self.params.gondola_count
    }

    fn state_len(&self) -> usize {
        2 * self.params.gondola_count
    }

    /// Every gondola at rest relative to the wheel at the start (zero acceleration of the
    /// drive).
    fn initial_state(&self, drive: &Drive) -> Result<Vec<f64>> {
        let still = Drive {
            psi_ddot: 0.0,
            phi_ddot: 0.0,
            ..*drive
        };
        let wheel = self.wheel_state(&still);
        let eq = super::equilibrium::EquilibriumModel::new(&self.params, drive.phi_dot);
        let mut y = vec![0.0; self.state_len()];
        for k in 0..self.params.gondola_count {
            let guess = eq.theta_eq(drive.psi, drive.phi + self.params.gondola_offset_rad(k))?;
            y[2 * k] = self.equilibrium_angle(&wheel, k, guess)?;
        }
        Ok(y)
    }

    fn derivative(&self, drive: &Drive, state: &[f64], out: &mut [f64]) {
        let wheel = self.wheel_state(drive);
        for k in 0..self.params.gondola_count {
            let (th, thd) = (state[2 * k], state[2 * k + 1]);
            out[2 * k] = thd;
            out[2 * k + 1] = self.theta_ddot(&wheel, k, th, thd);
        }
    }

    fn outputs(&self, drive: &Drive, state: &[f64], out: &mut [GondolaOutput]) {
        let wheel = self.wheel_state(drive);
        for (k, o) in out.iter_mut().enumerate().take(self.params.gondola_count) {
            *o = self.output(&wheel, k, state[2 * k], state[2 * k + 1]);
        }
    }

    fn output_of(&self, drive: &Drive, state: &[f64], k: usize) -> GondolaOutput {
        self.output(&self.wheel_state(drive), k, state[2 * k], state[2 * k + 1])
    }

    fn hinge_loads(&self, drive: &Drive, state: &[f64], out: &mut [HingeLoads]) {
        let wheel = self.wheel_state(drive);
        for (k, o) in out.iter_mut().enumerate().take(self.params.gondola_count) {
            let d = self.hinge_dynamics(&wheel, k, state[2 * k], state[2 * k + 1]);
            *o = HingeLoads {
                force_a_n: d.loads_0[0],
                force_b_n: d.loads_0[1],
                torque_n_m: d.torque_on_frame,
            };
        }
    }

    /// A bound of the linearised swing frequency: `(m L_c (g + Omega^2 (R + L_c)) + Omega^2
    /// J_max) / J_hinge`, plus the damping rate `c / J_hinge`.
    fn fastest_rate_rad_s(&self, spin_rate_rad_s: f64) -> f64 {
        let s = &self.suspensions[0];
        let w2 = spin_rate_rad_s * spin_rate_rad_s;
        let lc = s.centre_of_mass.x.hypot(s.centre_of_mass.z);
        let radius = s.tip_a.xy().norm() + s.centre_of_mass.norm();
        let j_max = s.inertia.symmetric_eigenvalues().max();
        let stiffness = s.mass_kg * lc * (self.params.g_m_s2 + w2 * radius) + w2 * j_max;
        (stiffness / s.hinge_inertia).sqrt() + self.damping_n_m_s_per_rad / s.hinge_inertia
    }
}

/// `R_z(angle)` from its (sin, cos).
pub fn heading_rotation(sin: f64, cos: f64) -> Matrix3<f64> {
    Matrix3::new(cos, -sin, 0.0, sin, cos, 0.0, 0.0, 0.0, 1.0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::point_mass::{EquationForm, PointMassGondolas};

    #[test]
    fn fast_evaluation_equals_the_general_moving_tip_form() {
        let params = RideParameters {
            hinge_damping_ratio: 0.2,
            ..RideParameters::default()
        };
        let model = RigidGondolas::new(
            &params,
            &GondolaBody::default(),
            &HingeGeometry::from_params(&params),
        )
        .unwrap();
        let drive = Drive {
            psi: 0.7,
            psi_dot: 0.03,
            psi_ddot: -0.02,
            phi: 2.1,
            phi_dot: 1.5,
            phi_ddot: 0.06,
        };
        let wheel = model.wheel_state(&drive);
        let z = Vector3::zeros();
        for k in [0, 3, 11, 19] {
            let fast = model.theta_ddot(&wheel, k, 1.2, -0.4);
            let d = model.hinge_dynamics(&wheel, k, 1.2, -0.4);
            let general = d.theta_ddot_0;
            assert!(
                (fast - general).abs() < 1e-12 * (1.0 + general.abs()),
                "{k}: {fast} {general}"
            );
            let a = d.point_acceleration(&model.suspensions()[k].passenger, general, &z, &z);
            let g = d.g_force(&a, &wheel.gravity);
            let o = model.output(&wheel, k, 1.2, -0.4);
            for (c, gc) in g.iter().enumerate() {
                assert!((o.g_force[c] - gc).abs() < 1e-12, "{k} {c}");
            }
        }
    }

    #[test]
    fn point_mass_rigid_gondola_is_the_analytical_model() {
        let params = RideParameters {
            hinge_damping_ratio: 0.1,
            passenger_from_hinge_m: 0.6,
            ..RideParameters::default()
        };
        let rigid = RigidGondolas::new(
            &params,
            &GondolaBody::point_mass(&params),
            &HingeGeometry::from_params(&params),
        )
        .unwrap();
        let analytical = PointMassGondolas::new(&params, EquationForm::Kinematic).unwrap();
        let drive = Drive {
            psi: 1.1,
            psi_dot: -0.02,
            psi_ddot: 0.015,
            phi: -0.4,
            phi_dot: 1.55,
            phi_ddot: -0.062,
        };
        let state: Vec<f64> = (0..40).map(|i| 0.3 + 0.05 * i as f64).collect();
        let (mut da, mut dr) = (vec![0.0; 40], vec![0.0; 40]);
        analytical.derivative(&drive, &state, &mut da);
        rigid.derivative(&drive, &state, &mut dr);
        let (mut oa, mut or) = (
            vec![GondolaOutput::default(); 20],
            vec![GondolaOutput::default(); 20],
        );
        analytical.outputs(&drive, &state, &mut oa);
        rigid.outputs(&drive, &state, &mut or);
        let (mut la, mut lr) = (
            vec![HingeLoads::default(); 20],
            vec![HingeLoads::default(); 20],
        );
        analytical.hinge_loads(&drive, &state, &mut la);
        rigid.hinge_loads(&drive, &state, &mut lr);
        for k in 0..20 {
            assert!((da[2 * k + 1] - dr[2 * k + 1]).abs() < 1e-11, "{k}");
            for c in 0..3 {
                assert!(
                    (oa[k].g_force[c] - or[k].g_force[c]).abs() < 1e-12,
                    "{k} {c}"
                );
            }
            // Same total force and torque on the frame (the split between the tips differs: the
            // point-mass model halves it, the joints do not).
            let total = |l: &HingeLoads| l.force_a_n + l.force_b_n;
            assert!((total(&la[k]) - total(&lr[k])).norm() < 1e-9, "{k}");
            assert!((la[k].torque_n_m - lr[k].torque_n_m).norm() < 1e-9, "{k}");
        }
    }
}
