//! A rigid gondola hung from two boom tips that may move: the paper's Simscape suspension, a
//! spherical joint at tip A and a telescopic joint (spherical plus a slide along the line to
//! tip A) at tip B.
//!
//! Together the two joints leave the gondola one rotation, the swing theta about the current
//! tip-to-tip line, and nothing is over-constrained when the tips move relative to each other:
//! the gondola's hinge point stays on A, its hinge axis follows `b = (p_B - p_A) / |p_B - p_A|`,
//! and the slide at B takes up any change of the tips' distance.
//!
//! **Kinematics.** Everything is in the components of the wheel frame W (frame 2 of the
//! kinematic chain), whose motion is given: origin acceleration `a_O`, angular velocity
//! `omega`, angular acceleration `alpha`, gravity `g`. The gondola's orientation relative to W
//! is `R = Q(b0 -> b) H R_y(-theta)`: `H` the gondola's reference frame at theta = 0 (x radially
//! out, y = the undeformed hinge axis `b0`, z the wheel axis), `R_y(-theta)` the swing (the
//! paper's `R_3^2`), and `Q` the smallest rotation that turns `b0` into `b`,
//! `Q = (a.b) I + [a x b]x + (a x b)(a x b)^T / (1 + a.b)` with `a = b0`. Its angular velocity
//! and acceleration are computed exactly from `Q'` and `Q''` (`[w]x = Q' Q^T`,
//! `[w']x = skew(Q'' Q^T)`), so the model is the Lagrangian system of its coordinates and
//! conserves the Jacobi integral without damping (a test checks it). The joint axis of theta
//! is `s = -b`, as in the analytical model (`R_y(-theta)`).
//!
//! **Dynamics.** With `r` the centre of mass from A, `J` the inertia tensor about the centre of
//! mass, `Omega`, `alpha_g` the gondola's absolute angular velocity and acceleration and `a_c`
//! the acceleration of its centre of mass, the moment about A of the joint forces is
//!
//! ```text
//! M_A = r x m (a_c - g) + J alpha_g + Omega x J Omega = l b x F_B + tau s,
//! ```
//!
//! whose component along `s` is the equation of motion of theta (`tau = -c thetad`, the hinge
//! damping on the gondola) and whose other two components give the telescopic joint's force
//! `F_B = (M_A x b) / l` (perpendicular to `b`; `l` the tips' distance). The spherical joint
//! carries the rest, `F_A = m (a_c - g) - F_B`. Everything is affine in theta'' and the tips'
//! elastic accelerations `u_A''`, `u_B''`; [`HingeDynamics`] holds that affine map, so that a
//! flexible frame can solve for its own accelerations and the gondolas' together.
//!
//! References: the joints, Simscape Multibody documentation ("Telescoping Joint"); Newton-Euler
//! about a moving point, e.g. Shabana, *Dynamics of Multibody Systems*, 4th ed., ch. 3; the
//! swing rotation between two unit vectors, e.g. the Rodrigues formula in Murray, Li & Sastry,
//! *A Mathematical Introduction to Robotic Manipulation*, ch. 2.

use nalgebra::{Matrix3, Matrix6, Vector3};

use super::gondola::GondolaBody;
use super::kinematics::{Axis, FrameMotion, gravity};

/// Motion of the wheel frame W, in its own components.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WheelState {
    /// Angular velocity, rad/s.
    pub omega: Vector3<f64>,
    /// Angular acceleration, rad/s^2.
    pub alpha: Vector3<f64>,
    /// Absolute acceleration of the origin, m/s^2.
    pub origin_acceleration: Vector3<f64>,
    /// Gravity, m/s^2.
    pub gravity: Vector3<f64>,
}

impl WheelState {
    /// The state of the wheel frame `wheel` (inertial components, as the kinematic chain gives
    /// it) in its own components, with gravity `g_m_s2` along the inertial -z.
    pub fn from_motion(wheel: &FrameMotion, g_m_s2: f64) -> Self {
        let rt = wheel.rotation.transpose();
        Self {
            omega: rt * wheel.angular_velocity,
            alpha: rt * wheel.angular_acceleration,
            origin_acceleration: rt * wheel.acceleration,
            gravity: rt * gravity(g_m_s2),
        }
    }

    /// Absolute acceleration of the point at `p` (W components, from the origin) moving with
    /// relative velocity `v` (and zero relative acceleration).
    pub fn point_acceleration(&self, p: &Vector3<f64>, v: &Vector3<f64>) -> Vector3<f64> {
        self.origin_acceleration
            + self.alpha.cross(p)
            + self.omega.cross(&self.omega.cross(p))
            + 2.0 * self.omega.cross(v)
    }
}

/// Positions (from the W origin) and velocities relative to W of the two tips, W components.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TipMotion {
    /// Tip A (spherical joint), m.
    pub position_a: Vector3<f64>,
    /// Tip B (telescopic joint), m.
    pub position_b: Vector3<f64>,
    /// Velocity of tip A relative to W, m/s.
    pub velocity_a: Vector3<f64>,
    /// Velocity of tip B relative to W, m/s.
    pub velocity_b: Vector3<f64>,
}

/// One gondola on its two tips: the fixed data.
#[derive(Debug, Clone, PartialEq)]
pub struct Suspension {
    /// Undeformed tip A, W components, m.
    pub tip_a: Vector3<f64>,
    /// Undeformed tip B, W components, m.
    pub tip_b: Vector3<f64>,
    /// Reference frame `H` at theta = 0 (columns: radial, hinge axis b0 from A to B, wheel
    /// axis), W components.
    pub frame: Matrix3<f64>,
    /// Mass, kg.
    pub mass_kg: f64,
    /// Centre of mass from tip A, body axes, m.
    pub centre_of_mass: Vector3<f64>,
    /// Passenger point from tip A, body axes, m.
    pub passenger: Vector3<f64>,
    /// Inertia tensor about the centre of mass, body axes, kg m^2.
    pub inertia: Matrix3<f64>,
    /// Moment of inertia about the hinge line, kg m^2 (constant in body axes).
    pub hinge_inertia: f64,
}

impl Suspension {
    /// The gondola `body` hung from the tips `tip_a`, `tip_b` (W components) of a wheel whose
    /// axis is W's z: the hinge midpoint is the body's origin.
    pub fn new(body: &GondolaBody, tip_a: Vector3<f64>, tip_b: Vector3<f64>) -> Self {
        let along = (tip_b - tip_a).normalize();
        let radial = along.cross(&Vector3::z()).normalize();
        let frame = Matrix3::from_columns(&[radial, along, radial.cross(&along)]);
        let half = 0.5 * (tip_b - tip_a).norm();
        let from_a = Vector3::new(0.0, half, 0.0);
        Self {
            tip_a,
            tip_b,
            frame,
            mass_kg: body.mass_kg,
            centre_of_mass: body.centre_of_mass() + from_a,
            passenger: body.passenger() + from_a,
            inertia: body.inertia(),
            hinge_inertia: body.hinge_inertia_kg_m2(),
        }
    }

    /// The undeformed tips at rest relative to W.
    pub fn rest(&self) -> TipMotion {
        TipMotion {
            position_a: self.tip_a,
            position_b: self.tip_b,
            velocity_a: Vector3::zeros(),
            velocity_b: Vector3::zeros(),
        }
    }

    /// The body's orientation relative to `H` for swing angle `theta`: `R_y(-theta)`.
    pub fn swing(theta: f64) -> Matrix3<f64> {
        Axis::Y.rotation(-theta)
    }
}

/// `vee(skew(A))`: the axial vector of the skew-symmetric part of `a`.
#[cfg(test)]
fn vee_skew(a: &Matrix3<f64>) -> Vector3<f64> {
    0.5 * Vector3::new(
        a[(2, 1)] - a[(1, 2)],
        a[(0, 2)] - a[(2, 0)],
        a[(1, 0)] - a[(0, 1)],
    )
}

/// The smallest rotation `Q` from the unit vector `a` to the unit vector `b`, its angular
/// velocity `w` (`Q' Q^T = [w]x`) for the rate `b'`, and the angular acceleration as
/// `w' = w'_0 + W b''` (`w'_0` the part with `b'' = 0`).
///
/// With `k = a x b`, `c = a . b`: `Q = c I + [k]x + k k^T / (1 + c)`, and differentiating
/// `Q Q^T = I` gives the closed form `w = W b'`, `W = [b]x - b k^T / (1 + c)` (the rotation
/// turns `b` with `b x b'` and twists about `b` by `-(k . b') / (1 + c)`), whence
/// `w' = W b'' - b' (k . b') / (1 + c) + b (k . b') (a . b') / (1 + c)^2` (a test checks both
/// against finite differences of `Q`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SwingRotation {
    /// `Q`.
    pub rotation: Matrix3<f64>,
    /// Angular velocity, rad/s.
    pub angular_velocity: Vector3<f64>,
    /// Angular acceleration at `b'' = 0`, rad/s^2.
    pub angular_acceleration_0: Vector3<f64>,
    /// `d w' / d b''` (= `d w / d b'`).
    pub acceleration_map: Matrix3<f64>,
}

impl SwingRotation {
    /// For `b` close to `a` (their angle far from 180 degrees).
    pub fn new(a: &Vector3<f64>, b: &Vector3<f64>, b_dot: &Vector3<f64>) -> Self {
        let k = a.cross(b);
        let f = 1.0 / (1.0 + a.dot(b));
        let rotation = Matrix3::identity() * a.dot(b) + k.cross_matrix() + k * k.transpose() * f;
        let map = b.cross_matrix() - b * k.transpose() * f;
        let k_bd = k.dot(b_dot);
        Self {
            rotation,
            angular_velocity: map * b_dot,
            angular_acceleration_0: b * (k_bd * a.dot(b_dot) * f * f) - b_dot * (k_bd * f),
            acceleration_map: map,
        }
    }
}

/// The gondola's equation of motion and its loads on the tips at one instant, affine in the
/// swing acceleration and the tips' elastic accelerations (see the module docs). With
/// `u_d'' = u_B'' - u_A''`: `theta'' = theta''_0 + g_a . u_A'' + g_d . u_d''`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HingeDynamics {
    /// Swing acceleration at zero tip accelerations, rad/s^2.
    pub theta_ddot_0: f64,
    /// `d theta'' / d u_A''` (at fixed `u_d''`), rad/m.
    pub g_a: Vector3<f64>,
    /// `d theta'' / d u_d''`, rad/m.
    pub g_d: Vector3<f64>,
    /// Forces of the gondola on the frame at tips A and B at zero tip accelerations, N, W
    /// components: `[f_A; f_B]`.
    pub loads_0: [Vector3<f64>; 2],
    /// `d [f_A; f_B] / d [u_A''; u_B'']`, kg.
    pub load_map: Matrix6<f64>,
    /// Torque of the hinge damper on the frame, N m, W components (half at each tip).
    pub torque_on_frame: Vector3<f64>,
    /// Orientation of the body relative to W (body components to W components).
    pub rotation: Matrix3<f64>,
    /// Absolute angular velocity of the gondola, W components, rad/s.
    pub angular_velocity: Vector3<f64>,
    /// Absolute angular acceleration at theta'' = 0 and zero tip accelerations, rad/s^2.
    pub angular_acceleration_0: Vector3<f64>,
    /// Absolute acceleration of tip A at zero elastic acceleration, m/s^2.
    pub tip_a_acceleration_0: Vector3<f64>,
    /// The joint axis `s = -b`.
    pub axis: Vector3<f64>,
    /// Tilt map: the hinge axis' contribution to the angular acceleration is `tilt u_d''`.
    pub tilt: Matrix3<f64>,
}

impl HingeDynamics {
    /// The dynamics of `suspension` at swing state (`theta`, `theta_dot`), tips `tips`, wheel
    /// `wheel`, with hinge damping `damping_n_m_s_per_rad`.
    ///
    /// Inlined so that a caller that keeps only some of the fields does not compute the rest;
    /// divisions by the tips' distance and by the hinge inertia are multiplications by their
    /// reciprocals (this is the inner loop of the flexible ride).
    #[inline(always)]
    pub fn new(
        suspension: &Suspension,
        wheel: &WheelState,
        tips: &TipMotion,
        theta: f64,
        theta_dot: f64,
        damping_n_m_s_per_rad: f64,
    ) -> Self {
        let m = suspension.mass_kg;
        let dp = tips.position_b - tips.position_a;
        let l = dp.norm();
        let inv_l = 1.0 / l;
        let b = dp * inv_l;
        let dv = tips.velocity_b - tips.velocity_a;
        let b_dot = (dv - b * b.dot(&dv)) * inv_l;
        let b_ddot_q = (-2.0 * b.dot(&dv) * b_dot - b * b_dot.dot(&dv)) * inv_l;
        let a0 = suspension.frame.column(1).into_owned();
        let swing = SwingRotation::new(&a0, &b, &b_dot);
        let w_q = swing.angular_velocity;
        let wd_q = swing.angular_acceleration_0 + swing.acceleration_map * b_ddot_q;
        // tilt = W (I - b b^T) / l with W = [b]x - b k^T / (1 + a.b): [b]x b = 0, so
        // tilt = ([b]x - b (P k)^T / (1 + a.b)) / l, P k = k - b (b.k).
        let k = a0.cross(&b);
        let pk = k - b * b.dot(&k);
        let tilt = (b.cross_matrix() - b * (pk / (1.0 + a0.dot(&b))).transpose()) * inv_l;

        let (st, ct) = theta.sin_cos();
        let rotation = Axis::Y.rotate_columns(&(swing.rotation * suspension.frame), -st, ct);
        let s = -b;
        let r = rotation * suspension.centre_of_mass;
        let j = rotation * (suspension.inertia * rotation.transpose());
        let omega = wheel.omega + w_q + s * theta_dot;
        let alpha_0 = wheel.alpha
            + wd_q
            + wheel.omega.cross(&w_q)
            + (w_q + wheel.omega).cross(&s) * theta_dot;
        let a_a0 = wheel.point_acceleration(&tips.position_a, &tips.velocity_a);
        let a_c0 = a_a0 + alpha_0.cross(&r) + omega.cross(&omega.cross(&r));
        let rx = r.cross_matrix();
        // [r]x^2 = r r^T - |r|^2 I.
        let mut j_a = j - r * r.transpose() * m;
        let r2m = r.norm_squared() * m;
        for i in 0..3 {
            j_a[(i, i)] += r2m;
        }
        let moment_0 =
            r.cross(&((a_c0 - wheel.gravity) * m)) + j * alpha_0 + omega.cross(&(j * omega));
        let j_a_s = j_a * s;
        let kappa = s.dot(&j_a_s);
        let inv_kappa = 1.0 / kappa;
        let theta_ddot_0 = (-damping_n_m_s_per_rad * theta_dot - s.dot(&moment_0)) * inv_kappa;
        let s_x_r = s.cross(&r);
        let g_a = -s_x_r * (m * inv_kappa);
        let g_d = -(tilt.transpose() * j_a_s) * inv_kappa;

        // Loads at theta'' = theta''_0 and their derivatives (u_a = u_A'', u_d = u_B'' - u_A'').
        let f_tot_0 = (a_c0 - wheel.gravity) * m + s_x_r * (m * theta_ddot_0);
        let m_a_0 = moment_0 + j_a_s * theta_ddot_0;
        // F_B = -[b]x M_A / l; [b]x [r]x = r b^T - (b . r) I.
        let b_j_a_s = b.cross(&j_a_s);
        let mut b_rx = r * b.transpose();
        let br = b.dot(&r);
        for i in 0..3 {
            b_rx[(i, i)] -= br;
        }
        let d_ftot_da = s_x_r * g_a.transpose() * m + Matrix3::identity() * m;
        let d_ftot_dd = s_x_r * g_d.transpose() * m - rx * tilt * m;
        let fb_0 = b.cross(&m_a_0) * -inv_l;
        let d_fb_da = (b_j_a_s * g_a.transpose() + b_rx * m) * -inv_l;
        let d_fb_dd = (b_j_a_s * g_d.transpose() + b.cross_matrix() * (j_a * tilt)) * -inv_l;
        // On the frame: f_A = F_B - F_tot, f_B = -F_B; d/du_A'' = d/du_a - d/du_d.
        let d_fa_da = d_fb_da - d_ftot_da;
        let d_fa_dd = d_fb_dd - d_ftot_dd;
        let mut load_map = Matrix6::zeros();
        load_map
            .fixed_view_mut::<3, 3>(0, 0)
            .copy_from(&(d_fa_da - d_fa_dd));
        load_map.fixed_view_mut::<3, 3>(0, 3).copy_from(&d_fa_dd);
        load_map
            .fixed_view_mut::<3, 3>(3, 0)
            .copy_from(&(d_fb_dd - d_fb_da));
        load_map.fixed_view_mut::<3, 3>(3, 3).copy_from(&(-d_fb_dd));
        Self {
            theta_ddot_0,
            g_a,
            g_d,
            loads_0: [fb_0 - f_tot_0, -fb_0],
            load_map,
            torque_on_frame: s * (damping_n_m_s_per_rad * theta_dot),
            rotation,
            angular_velocity: omega,
            angular_acceleration_0: alpha_0,
            tip_a_acceleration_0: a_a0,
            axis: s,
            tilt,
        }
    }

    /// The swing acceleration for tip accelerations `u_a` (tip A) and `u_b` (tip B), W
    /// components.
    pub fn theta_ddot(&self, u_a: &Vector3<f64>, u_b: &Vector3<f64>) -> f64 {
        self.theta_ddot_0 + self.g_a.dot(u_a) + self.g_d.dot(&(u_b - u_a))
    }

    /// Forces of the gondola on tips A and B for tip accelerations `u_a`, `u_b`.
    pub fn loads(&self, u_a: &Vector3<f64>, u_b: &Vector3<f64>) -> [Vector3<f64>; 2] {
        let z = nalgebra::Vector6::new(u_a.x, u_a.y, u_a.z, u_b.x, u_b.y, u_b.z);
        let d = self.load_map * z;
        [
            self.loads_0[0] + d.fixed_rows::<3>(0),
            self.loads_0[1] + d.fixed_rows::<3>(3),
        ]
    }

    /// Absolute acceleration of the body point `local` (body axes, from tip A) for swing
    /// acceleration `theta_ddot` and tip accelerations `u_a`, `u_b`.
    pub fn point_acceleration(
        &self,
        local: &Vector3<f64>,
        theta_ddot: f64,
        u_a: &Vector3<f64>,
        u_b: &Vector3<f64>,
    ) -> Vector3<f64> {
        let rho = self.rotation * local;
        let alpha = self.angular_acceleration_0 + self.axis * theta_ddot + self.tilt * (u_b - u_a);
        let w = &self.angular_velocity;
        self.tip_a_acceleration_0 + u_a + alpha.cross(&rho) + w.cross(&w.cross(&rho))
    }

    /// Passenger g-force (frame P: x forward = -y3, y left = x3, z up = z3) of the body point
    /// with absolute acceleration `acceleration`, gravity `gravity` (W components).
    pub fn g_force(&self, acceleration: &Vector3<f64>, gravity: &Vector3<f64>) -> [f64; 3] {
        let f = (acceleration - gravity) / gravity.norm();
        let r = &self.rotation;
        let along = |i: usize| r[(0, i)] * f.x + r[(1, i)] * f.y + r[(2, i)] * f.z;
        [-along(1), along(0), along(2)]
    }
}

/// The gondola's share of the Jacobi integral relative to W (for a W rotating uniformly with
/// gravity constant in W): kinetic energy relative to W plus the potentials of gravity and of
/// the centrifugal field, J.
pub fn jacobi_energy(
    suspension: &Suspension,
    wheel: &WheelState,
    tips: &TipMotion,
    theta: f64,
    theta_dot: f64,
) -> f64 {
    let dp = tips.position_b - tips.position_a;
    let l = dp.norm();
    let b = dp / l;
    let dv = tips.velocity_b - tips.velocity_a;
    let b_dot = (dv - b * b.dot(&dv)) / l;
    let swing = SwingRotation::new(&suspension.frame.column(1).into_owned(), &b, &b_dot);
    let rotation = swing.rotation * suspension.frame * Suspension::swing(theta);
    let r = rotation * suspension.centre_of_mass;
    let j = rotation * suspension.inertia * rotation.transpose();
    let w_rel = swing.angular_velocity - b * theta_dot;
    let v_c = tips.velocity_a + w_rel.cross(&r);
    let c = tips.position_a + r;
    let m = suspension.mass_kg;
    let w = &wheel.omega;
    0.5 * m * v_c.norm_squared() + 0.5 * w_rel.dot(&(j * w_rel))
        - m * wheel.gravity.dot(&c)
        - 0.5 * (m * w.cross(&c).norm_squared() + w.dot(&(j * w)))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn unit(v: Vector3<f64>) -> Vector3<f64> {
        v.normalize()
    }

    /// b(t) on the unit sphere near a, with its exact first and second derivatives.
    fn path(t: f64) -> (Vector3<f64>, Vector3<f64>, Vector3<f64>) {
        let v = |t: f64| {
            Vector3::new(
                0.03 * (1.3 * t).sin(),
                1.0,
                0.02 * (0.7 * t).cos() + 0.01 * t,
            )
        };
        let h = 1e-4;
        let b = |t: f64| unit(v(t));
        let b0 = b(t);
        let bd = (b(t + h) - b(t - h)) / (2.0 * h);
        let bdd = (b(t + h) - 2.0 * b0 + b(t - h)) / (h * h);
        (b0, bd, bdd)
    }

    #[test]
    fn swing_rotation_turns_a_into_b_with_its_exact_rates() {
        let a = Vector3::y();
        let t = 0.8;
        let (b, bd, bdd) = path(t);
        let sw = SwingRotation::new(&a, &b, &bd);
        assert!((sw.rotation * a - b).norm() < 1e-14);
        assert!((sw.rotation.transpose() * sw.rotation - Matrix3::identity()).norm() < 1e-14);
        // Angular velocity and acceleration against finite differences of Q(b(t)).
        let q = |t: f64| {
            let (b, bd, _) = path(t);
            SwingRotation::new(&a, &b, &bd)
        };
        let h = 1e-4;
        let qd = (q(t + h).rotation - q(t - h).rotation) / (2.0 * h);
        let w_fd = vee_skew(&(qd * sw.rotation.transpose()));
        assert!(
            (w_fd - sw.angular_velocity).norm() < 1e-8,
            "{w_fd} {}",
            sw.angular_velocity
        );
        let wd_fd = (q(t + h).angular_velocity - q(t - h).angular_velocity) / (2.0 * h);
        let wd = sw.angular_acceleration_0 + sw.acceleration_map * bdd;
        assert!((wd_fd - wd).norm() < 1e-6, "{wd_fd} {wd}");
    }

    fn suspension() -> Suspension {
        let body = GondolaBody::default();
        Suspension::new(
            &body,
            Vector3::new(7.2, -1.14, 0.0),
            Vector3::new(7.2, 1.14, 0.0),
        )
    }

    #[test]
    fn fixed_tips_give_the_rigid_hinge_and_its_reactions_balance_the_gondola() {
        let s = suspension();
        let wheel = WheelState {
            omega: Vector3::new(0.1, -0.05, 1.5),
            alpha: Vector3::new(0.01, 0.02, 0.06),
            origin_acceleration: Vector3::new(0.3, 0.1, -0.2),
            gravity: Vector3::new(1.0, -2.0, -9.5),
        };
        let d = HingeDynamics::new(&s, &wheel, &s.rest(), 1.1, 0.4, 200.0);
        // Newton: the forces on the frame are minus (joint forces on the gondola), whose sum is
        // m (a_c - g).
        let z = Vector3::zeros();
        let a_c = d.point_acceleration(&s.centre_of_mass, d.theta_ddot_0, &z, &z);
        let [fa, fb] = d.loads(&z, &z);
        assert!((fa + fb + (a_c - wheel.gravity) * s.mass_kg).norm() < 1e-9);
        // The telescopic joint carries no force along the hinge line.
        assert!(fb.dot(&d.axis).abs() < 1e-9);
        // Changing the swing acceleration away from the solution breaks the moment balance
        // about the hinge: check theta'' against a direct evaluation of s . M_A.
        let moment = |thdd: f64| {
            let a_c = d.point_acceleration(&s.centre_of_mass, thdd, &z, &z);
            let r = d.rotation * s.centre_of_mass;
            let j = d.rotation * s.inertia * d.rotation.transpose();
            let alpha = d.angular_acceleration_0 + d.axis * thdd;
            let w = d.angular_velocity;
            d.axis.dot(
                &(r.cross(&((a_c - wheel.gravity) * s.mass_kg)) + j * alpha + w.cross(&(j * w))),
            )
        };
        assert!((moment(d.theta_ddot_0) + 200.0 * 0.4).abs() < 1e-9);
    }

    #[test]
    fn load_map_and_theta_map_are_the_derivatives() {
        let s = suspension();
        let wheel = WheelState {
            omega: Vector3::new(0.0, 0.02, 1.55),
            alpha: Vector3::zeros(),
            origin_acceleration: Vector3::zeros(),
            gravity: Vector3::new(0.0, 3.0, -9.3),
        };
        let tips = TipMotion {
            position_a: s.tip_a + Vector3::new(1e-3, -2e-3, 3e-3),
            position_b: s.tip_b + Vector3::new(-2e-3, 1e-3, -4e-3),
            velocity_a: Vector3::new(0.01, 0.0, -0.02),
            velocity_b: Vector3::new(0.0, 0.015, 0.03),
        };
        let d = HingeDynamics::new(&s, &wheel, &tips, 0.9, -0.3, 50.0);
        // With tip accelerations, theta'' and the loads follow from the full balance: check
        // the balance (Newton and the moment about A) at the predicted values.
        let ua = Vector3::new(0.3, -0.2, 0.5);
        let ub = Vector3::new(-0.4, 0.1, 0.2);
        let thdd = d.theta_ddot(&ua, &ub);
        let a_c = d.point_acceleration(&s.centre_of_mass, thdd, &ua, &ub);
        let [fa, fb] = d.loads(&ua, &ub);
        assert!((fa + fb + (a_c - wheel.gravity) * s.mass_kg).norm() < 1e-8);
        let r = d.rotation * s.centre_of_mass;
        let j = d.rotation * s.inertia * d.rotation.transpose();
        let alpha = d.angular_acceleration_0 + d.axis * thdd + d.tilt * (ub - ua);
        let w = d.angular_velocity;
        let m_a = r.cross(&((a_c - wheel.gravity) * s.mass_kg)) + j * alpha + w.cross(&(j * w));
        let l = (tips.position_b - tips.position_a).norm();
        let b = -d.axis;
        // l b x F_B(on gondola) + tau s = M_A, with F_B(on gondola) = -fb.
        let tau = -50.0 * -0.3;
        assert!(
            (l * b.cross(&(-fb)) + d.axis * tau - m_a).norm() < 1e-8,
            "{m_a}"
        );
        // The load map is minus the gondola's added mass seen at the tips: symmetric (the
        // kinematics derive from one kinetic energy) and negative semi-definite, with the
        // slide of the telescopic joint (B along the hinge line) free.
        let h = d.load_map;
        assert!(
            (h - h.transpose()).abs().max() < 1e-12 * h.abs().max(),
            "{h}"
        );
        let eig = h.symmetric_eigen().eigenvalues;
        assert!(eig.iter().all(|&e| e < 1e-9 * h.abs().max()), "{eig}");
        let slide = nalgebra::Vector6::new(0.0, 0.0, 0.0, b.x, b.y, b.z);
        assert!((h * slide).norm() < 1e-9 * h.abs().max());
    }
}
