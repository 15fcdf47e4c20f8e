//! Rigid-body kinematics of a chain of frames: rotation matrices, positions, velocities and
//! accelerations, propagated joint by joint with angular velocity and acceleration vectors.
//!
//! A frame's motion is its orientation (frame -> inertial rotation), the position, velocity and
//! acceleration of its origin, and its angular velocity and acceleration, all in inertial
//! components. A child frame sits at a fixed offset in its parent and is rotated by a revolute
//! joint about one of the parent's axes (or by a fixed rotation). The recursion is the standard
//! one (e.g. Shabana, *Dynamics of Multibody Systems*, ch. 2; Featherstone, *Rigid Body Dynamics
//! Algorithms*, ch. 3):
//!
//! - o_c = o_p + R_p s,   v_c = v_p + w_p x R_p s,
//!   a_c = a_p + alpha_p x R_p s + w_p x (w_p x R_p s);
//! - R_c = R_p R_joint(q), u = R_p e_axis (the joint axis),
//!   w_c = w_p + u qd,     alpha_c = alpha_p + u qdd + w_p x u qd.
//!
//! [`EnterpriseChain`] builds the paper's chain (fig. 2, eq. 3-4): the lifting arm rotates by
//! `R_1^O = R_y(-psi)` about the inertial y axis, the wheel by `R_2^1 = R_z(-phi)` about the
//! arm's z axis at offset (D, 0, H), gondola k by a fixed `R_z(-2 pi k / n)` and its hinge
//! `R_3^2 = R_y(-theta)` at offset (R, 0, 0); its centre of mass is at (0, 0, -L) in frame 3.
//! The same frames will carry the rigid and flexible multibody models.

use nalgebra::{Matrix3, Vector3};

use super::params::RideParameters;
use super::sequence::Drive;

/// A coordinate axis of a frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Axis {
    /// The x axis.
    X = 0,
    /// The y axis.
    Y = 1,
    /// The z axis.
    Z = 2,
}

impl Axis {
    /// The unit vector along the axis.
    pub fn unit(self) -> Vector3<f64> {
        match self {
            Axis::X => Vector3::x(),
            Axis::Y => Vector3::y(),
            Axis::Z => Vector3::z(),
        }
    }

    /// Right-handed rotation by `angle` (rad) about this axis.
    pub fn rotation(self, angle: f64) -> Matrix3<f64> {
        let (s, c) = angle.sin_cos();
        Self::rotation_sc(self, s, c)
    }

    /// `m * R_axis(angle)` given the sine and cosine of the angle: only two columns of `m`
    /// mix, so this costs 12 multiplications instead of a full matrix product.
    pub fn rotate_columns(self, m: &Matrix3<f64>, s: f64, c: f64) -> Matrix3<f64> {
        let (x, y, z) = (m.column(0), m.column(1), m.column(2));
        match self {
            Axis::X => Matrix3::from_columns(&[x.into_owned(), y * c + z * s, z * c - y * s]),
            Axis::Y => Matrix3::from_columns(&[x * c - z * s, y.into_owned(), x * s + z * c]),
            Axis::Z => Matrix3::from_columns(&[x * c + y * s, y * c - x * s, z.into_owned()]),
        }
    }

    /// Right-handed rotation about this axis given the sine and cosine of the angle.
    pub fn rotation_sc(self, s: f64, c: f64) -> Matrix3<f64> {
        match self {
            Axis::X => Matrix3::new(1.0, 0.0, 0.0, 0.0, c, -s, 0.0, s, c),
            Axis::Y => Matrix3::new(c, 0.0, s, 0.0, 1.0, 0.0, -s, 0.0, c),
            Axis::Z => Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0),
        }
    }
}

/// Angle, rate and acceleration of one joint coordinate.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct JointMotion {
    /// Angle, rad.
    pub angle: f64,
    /// Rate, rad/s.
    pub rate: f64,
    /// Acceleration, rad/s^2.
    pub accel: f64,
}

/// A revolute joint: rotation by `sense * q` about `axis` of the parent frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RevoluteJoint {
    /// The parent's axis the child rotates about.
    pub axis: Axis,
    /// +1 or -1: the paper's matrices rotate by -psi, -phi, -theta.
    pub sense: f64,
}

/// Position, velocity and acceleration of a point, inertial components.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PointMotion {
    /// Position, m.
    pub position: Vector3<f64>,
    /// Velocity, m/s.
    pub velocity: Vector3<f64>,
    /// Acceleration, m/s^2.
    pub acceleration: Vector3<f64>,
}

/// The motion of a frame, inertial components.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrameMotion {
    /// Orientation: maps frame components to inertial components.
    pub rotation: Matrix3<f64>,
    /// Position of the origin, m.
    pub origin: Vector3<f64>,
    /// Velocity of the origin, m/s.
    pub velocity: Vector3<f64>,
    /// Acceleration of the origin, m/s^2.
    pub acceleration: Vector3<f64>,
    /// Angular velocity, rad/s.
    pub angular_velocity: Vector3<f64>,
    /// Angular acceleration, rad/s^2.
    pub angular_acceleration: Vector3<f64>,
}

impl FrameMotion {
    /// The inertial frame at rest.
    pub fn inertial() -> Self {
        Self {
            rotation: Matrix3::identity(),
            origin: Vector3::zeros(),
            velocity: Vector3::zeros(),
            acceleration: Vector3::zeros(),
            angular_velocity: Vector3::zeros(),
            angular_acceleration: Vector3::zeros(),
        }
    }

    /// Motion of the point with local coordinates `local` fixed in this frame.
    pub fn point(&self, local: &Vector3<f64>) -> PointMotion {
        let r = self.rotation * local;
        let w = &self.angular_velocity;
        let w_r = w.cross(&r);
        PointMotion {
            position: self.origin + r,
            velocity: self.velocity + w_r,
            acceleration: self.acceleration + self.angular_acceleration.cross(&r) + w.cross(&w_r),
        }
    }

    /// A child frame at the same origin, rotated by a fixed angle about `axis`, given the
    /// angle's sine and cosine.
    pub fn rotated_child(&self, axis: Axis, s: f64, c: f64) -> Self {
        Self {
            rotation: axis.rotate_columns(&self.rotation, s, c),
            ..*self
        }
    }

    /// A child frame at `offset` (local coordinates of this frame) with a fixed relative
    /// orientation `rotation`.
    pub fn fixed_child(&self, offset: &Vector3<f64>, rotation: &Matrix3<f64>) -> Self {
        let p = self.point(offset);
        Self {
            rotation: self.rotation * rotation,
            origin: p.position,
            velocity: p.velocity,
            acceleration: p.acceleration,
            angular_velocity: self.angular_velocity,
            angular_acceleration: self.angular_acceleration,
        }
    }

    /// A child frame at `offset` (local coordinates of this frame) rotated by `joint` through
    /// the coordinate `q`.
    pub fn revolute_child(
        &self,
        offset: &Vector3<f64>,
        joint: RevoluteJoint,
        q: JointMotion,
    ) -> Self {
        let p = self.point(offset);
        let (s, c) = (joint.sense * q.angle).sin_cos();
        // The joint axis is an axis of the parent (and of the child), in inertial components.
        let u = self.rotation.column(joint.axis as usize) * joint.sense;
        let w_rel = u * q.rate;
        Self {
            rotation: joint.axis.rotate_columns(&self.rotation, s, c),
            origin: p.position,
            velocity: p.velocity,
            acceleration: p.acceleration,
            angular_velocity: self.angular_velocity + w_rel,
            angular_acceleration: self.angular_acceleration
                + u * q.accel
                + self.angular_velocity.cross(&w_rel),
        }
    }

    /// The axis of `joint` in inertial components, for a frame made by
    /// [`Self::revolute_child`] with that joint (the axis is the same in parent and child).
    pub fn joint_axis(&self, joint: RevoluteJoint) -> Vector3<f64> {
        self.rotation.column(joint.axis as usize) * joint.sense
    }

    /// Column `i` of the rotation: the frame's i-th axis in inertial components.
    pub fn axis(&self, i: usize) -> Vector3<f64> {
        self.rotation.column(i).into_owned()
    }
}

/// The lift joint: `R_1^O = R_y(-psi)`.
pub const LIFT_JOINT: RevoluteJoint = RevoluteJoint {
    axis: Axis::Y,
    sense: -1.0,
};
/// The spin joint: `R_2^1 = R_z(-phi)`.
pub const SPIN_JOINT: RevoluteJoint = RevoluteJoint {
    axis: Axis::Z,
    sense: -1.0,
};
/// The gondola hinge: `R_3^2 = R_y(-theta)`.
pub const SWING_JOINT: RevoluteJoint = RevoluteJoint {
    axis: Axis::Y,
    sense: -1.0,
};

/// Gravity in inertial components for `g` (m/s^2): `g^O = (0, 0, -g)`.
pub fn gravity(g_m_s2: f64) -> Vector3<f64> {
    Vector3::new(0.0, 0.0, -g_m_s2)
}

/// The Enterprise's chain of frames (paper fig. 2, eq. 3-4) for one set of parameters.
#[derive(Debug, Clone, PartialEq)]
pub struct EnterpriseChain {
    arm_to_wheel: Vector3<f64>,
    wheel_to_hinge: Vector3<f64>,
    /// (sin, cos) of the fixed rotation `R_z(-2 pi k / n)` of each gondola k.
    gondola_offsets: Vec<(f64, f64)>,
    l_m: f64,
}

/// Arm and wheel frames at one instant (shared by all gondolas).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WheelMotion {
    /// Frame 1, the lifting arm.
    pub arm: FrameMotion,
    /// Frame 2, the wheel (at spin angle phi).
    pub wheel: FrameMotion,
}

impl EnterpriseChain {
    /// The chain for `params` (R, L, D, H and the gondola count are used).
    pub fn new(params: &RideParameters) -> Self {
        let n = params.gondola_count;
        Self {
            arm_to_wheel: Vector3::new(params.d_m, 0.0, params.h_m),
            wheel_to_hinge: Vector3::new(params.r_m, 0.0, 0.0),
            gondola_offsets: (0..n)
                .map(|k| (SPIN_JOINT.sense * params.gondola_offset_rad(k)).sin_cos())
                .collect(),
            l_m: params.l_m,
        }
    }

    /// Number of gondolas.
    pub fn gondola_count(&self) -> usize {
        self.gondola_offsets.len()
    }

    /// Arm (frame 1) and wheel (frame 2) for the prescribed motion `drive`.
    pub fn wheel(&self, drive: &Drive) -> WheelMotion {
        let arm = FrameMotion::inertial().revolute_child(
            &Vector3::zeros(),
            LIFT_JOINT,
            JointMotion {
                angle: drive.psi,
                rate: drive.psi_dot,
                accel: drive.psi_ddot,
            },
        );
        let wheel = arm.revolute_child(
            &self.arm_to_wheel,
            SPIN_JOINT,
            JointMotion {
                angle: drive.phi,
                rate: drive.phi_dot,
                accel: drive.phi_ddot,
            },
        );
        WheelMotion { arm, wheel }
    }

    /// Frame 3 of gondola `k` (origin on the hinge line) swinging by `swing`.
    pub fn gondola(&self, wheel: &WheelMotion, k: usize, swing: JointMotion) -> FrameMotion {
        let (s, c) = self.gondola_offsets[k];
        wheel
            .wheel
            .rotated_child(SPIN_JOINT.axis, s, c)
            .revolute_child(&self.wheel_to_hinge, SWING_JOINT, swing)
    }

    /// The point at distance `s` (m) from the hinge along the gondola axis, local coordinates
    /// of frame 3: (0, 0, -s). `s = L` is the centre of mass.
    pub fn axis_point(s_m: f64) -> Vector3<f64> {
        Vector3::new(0.0, 0.0, -s_m)
    }

    /// Distance from the hinge to the centre of mass, m.
    pub fn l_m(&self) -> f64 {
        self.l_m
    }
}

/// Passenger g-force (dimensionless, frame P: x forward = -y3, y left = x3, z up = z3) of a
/// point with acceleration `acceleration` in a gondola frame `gondola`: (a - g^O) / g.
pub fn passenger_g_force(
    gondola: &FrameMotion,
    acceleration: &Vector3<f64>,
    g_m_s2: f64,
) -> [f64; 3] {
    let f = (acceleration - gravity(g_m_s2)) / g_m_s2;
    let r = &gondola.rotation;
    let along = |i: usize| r[(0, i)] * f.x + r[(1, i)] * f.y + r[(2, i)] * f.z;
    [-along(1), along(0), along(2)]
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The rotation matrices exactly as printed in eq. (3).
    fn printed_r1(psi: f64) -> Matrix3<f64> {
        let (s, c) = psi.sin_cos();
        Matrix3::new(c, 0.0, -s, 0.0, 1.0, 0.0, s, 0.0, c)
    }
    fn printed_r2(phi: f64) -> Matrix3<f64> {
        let (s, c) = phi.sin_cos();
        Matrix3::new(c, s, 0.0, -s, c, 0.0, 0.0, 0.0, 1.0)
    }

    fn drive_at(t: f64) -> (Drive, JointMotion) {
        // Smooth test motions with non-trivial rates and accelerations.
        let drive = Drive {
            psi: 0.3 + 0.2 * (0.7 * t).sin(),
            psi_dot: 0.14 * (0.7 * t).cos(),
            psi_ddot: -0.098 * (0.7 * t).sin(),
            phi: 1.1 * t + 0.05 * t * t,
            phi_dot: 1.1 + 0.1 * t,
            phi_ddot: 0.1,
        };
        let theta = JointMotion {
            angle: 1.0 + 0.3 * (2.1 * t).cos(),
            rate: -0.63 * (2.1 * t).sin(),
            accel: -1.323 * (2.1 * t).cos(),
        };
        (drive, theta)
    }

    #[test]
    fn chain_reproduces_rotations_and_position_of_eq_3_and_4() {
        let p = RideParameters::default();
        let chain = EnterpriseChain::new(&p);
        let (drive, theta) = drive_at(0.8);
        let w = chain.wheel(&drive);
        let g = chain.gondola(&w, 0, theta);
        let r1 = printed_r1(drive.psi);
        let r12 = r1 * printed_r2(drive.phi);
        let r123 = r12 * printed_r1(theta.angle); // R_3^2 has the same form as R_1^O
        assert!((g.rotation - r123).abs().max() < 1e-15);
        let cm = g.point(&EnterpriseChain::axis_point(p.l_m)).position;
        let eq4 = r1 * Vector3::new(p.d_m, 0.0, p.h_m)
            + r12 * Vector3::new(p.r_m, 0.0, 0.0)
            + r123 * Vector3::new(0.0, 0.0, -p.l_m);
        assert!((cm - eq4).norm() < 1e-13);
        // Gondola k sits at spin angle phi + 2 pi k / n.
        let k = 7;
        let gk = chain.gondola(&w, k, theta);
        let dk = Drive {
            phi: drive.phi + p.gondola_offset_rad(k),
            ..drive
        };
        let g0 = chain.gondola(&chain.wheel(&dk), 0, theta);
        assert!((gk.rotation - g0.rotation).abs().max() < 1e-14);
        assert!((gk.origin - g0.origin).norm() < 1e-13);
    }

    #[test]
    fn velocities_and_accelerations_match_finite_differences() {
        let p = RideParameters::default();
        let chain = EnterpriseChain::new(&p);
        let local = EnterpriseChain::axis_point(0.6);
        let state = |t: f64| {
            let (d, th) = drive_at(t);
            let g = chain.gondola(&chain.wheel(&d), 3, th);
            (g, g.point(&local))
        };
        let (t, h) = (1.3, 1e-4);
        let (g, p0) = state(t);
        let (gm, pm) = state(t - h);
        let (gp, pp) = state(t + h);
        let v_fd = (pp.position - pm.position) / (2.0 * h);
        let a_fd = (pp.position - 2.0 * p0.position + pm.position) / (h * h);
        assert!(
            (v_fd - p0.velocity).norm() < 1e-6 * p0.velocity.norm(),
            "{v_fd} {}",
            p0.velocity
        );
        assert!(
            (a_fd - p0.acceleration).norm() < 1e-5 * p0.acceleration.norm(),
            "{a_fd} {}",
            p0.acceleration
        );
        // Angular velocity from dR/dt = [w]x R.
        let rdot = (gp.rotation - gm.rotation) / (2.0 * h);
        let wx = rdot * g.rotation.transpose();
        let w_fd = Vector3::new(wx[(2, 1)], wx[(0, 2)], wx[(1, 0)]);
        assert!((w_fd - g.angular_velocity).norm() < 1e-6);
        let alpha_fd = (gp.angular_velocity - gm.angular_velocity) / (2.0 * h);
        assert!((alpha_fd - g.angular_acceleration).norm() < 1e-6);
    }

    #[test]
    fn column_rotation_equals_the_matrix_product() {
        let m = Axis::X.rotation(0.3) * Axis::Z.rotation(-1.1) * Axis::Y.rotation(2.0);
        for axis in [Axis::X, Axis::Y, Axis::Z] {
            let (s, c) = 0.7f64.sin_cos();
            let fast = axis.rotate_columns(&m, s, c);
            assert!((fast - m * axis.rotation(0.7)).abs().max() < 1e-15);
            let f = FrameMotion::inertial().rotated_child(axis, s, c);
            assert!((f.rotation - axis.rotation(0.7)).abs().max() < 1e-15);
            let g = FrameMotion::inertial().fixed_child(&Vector3::zeros(), &axis.rotation(0.7));
            assert!((g.rotation - f.rotation).abs().max() < 1e-15);
        }
    }

    #[test]
    fn passenger_at_rest_feels_one_g_up() {
        let p = RideParameters::default();
        let chain = EnterpriseChain::new(&p);
        let g = chain.gondola(&chain.wheel(&Drive::default()), 0, JointMotion::default());
        let a = g.point(&EnterpriseChain::axis_point(p.l_m)).acceleration;
        let gf = passenger_g_force(&g, &a, p.g_m_s2);
        assert!((gf[0]).abs() < 1e-15 && gf[1].abs() < 1e-15 && (gf[2] - 1.0).abs() < 1e-15);
    }
}
