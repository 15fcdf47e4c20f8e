//! How a reduced model of the wheel frame meets the ride: its gondola interface points, which
//! gondola hangs from which two of them, the rotation between the reduced model's axes and the
//! wheel frame, the supports that hold it, and the loads on it as one parameter vector.
//!
//! **Frames.** The reduced model's coordinates are the FE model's (wheel axis z, wheel plane
//! z = 0 through the gondola interface points, boom k at 360 k / n degrees from x; the
//! generator `src/fe/enterprise.rs` hangs FE gondola j between tips j and j + 1). The
//! simulator's wheel frame 2 (W, [`super::kinematics`]) has the wheel axis z2 and its origin on
//! the axis in the hinge plane, and puts gondola k at the angle -2 pi k / n about z2 (the
//! chain's fixed `R_z(-2 pi k / n)`). The model frame is the wheel frame rotated about z by
//! `beta = angle(tip 0) + pi / n`, `x_model = R_z(beta) x_W`, so that simulator gondola 0
//! hangs between model tips 0 and 1; then simulator gondola k (spin phase phi + 2 pi k / n)
//! hangs between model tips (n - k) mod n (its tip A, the spherical joint) and
//! (n - k + 1) mod n (tip B), i.e. FE gondola (n - k) mod n (a proper rotation keeps z, so the
//! numbering runs the other way round).
//!
//! **Loads.** Everything that loads the frame is linear in [`LOAD_PARAMETERS`] field values
//! (`a_O - g`, `alpha`, the six entries of `S = omega omega^T - |omega|^2 I`, model axes) and
//! in the forces and moments at the interface points: [`FrameLoads::parameters`] is that
//! vector, and [`FrameInterface::unit_loads`] the reduced loads of its unit entries.

use faer::Mat;
use nalgebra::{Matrix3, Vector3};

use super::hinge::WheelState;
use super::model::HingeLoads;
use super::rigid::HingeGeometry;
use crate::error::{Error, Result};
use crate::fe::{Component, NodeId};
use crate::reduce::inertia::FIELD_ENTRIES;
use crate::reduce::{ReducedModel, Support};

/// Field parameters before the tip loads: `a_O - g` (3), `alpha` (3), `S` (6).
pub const LOAD_PARAMETERS: usize = 12;

/// A gondola interface point of the reduced model.
#[derive(Debug, Clone, PartialEq)]
pub struct InterfacePoint {
    /// Node id in the source model.
    pub node: NodeId,
    /// Label for columns and reports: the node name, or `node_<id>`.
    pub label: String,
    /// Position in the model frame, m.
    pub xyz_m: [f64; 3],
}

/// The loads on the frame at one instant, model-frame components.
#[derive(Debug, Clone, PartialEq)]
pub struct FrameLoads {
    /// Force at each interface point (in the order of [`FrameInterface::points`]), N.
    pub tip_forces_n: Vec<Vector3<f64>>,
    /// Moment at each interface point, N m.
    pub tip_moments_n_m: Vec<Vector3<f64>>,
    /// Acceleration of the model origin minus gravity, m/s^2.
    pub origin_acceleration_minus_g_m_s2: Vector3<f64>,
    /// Angular velocity of the frame, rad/s.
    pub angular_velocity_rad_s: Vector3<f64>,
    /// Angular acceleration of the frame, rad/s^2.
    pub angular_acceleration_rad_s2: Vector3<f64>,
}

impl FrameLoads {
    /// No load on `points` interface points.
    pub fn zero(points: usize) -> Self {
        Self {
            tip_forces_n: vec![Vector3::zeros(); points],
            tip_moments_n_m: vec![Vector3::zeros(); points],
            origin_acceleration_minus_g_m_s2: Vector3::zeros(),
            angular_velocity_rad_s: Vector3::zeros(),
            angular_acceleration_rad_s2: Vector3::zeros(),
        }
    }

    /// The load parameter vector: the [`LOAD_PARAMETERS`] field values, then 3 force
    /// components per point, then 3 moment components per point.
    pub fn parameters(&self) -> Vec<f64> {
        let np = self.tip_forces_n.len();
        let mut p = vec![0.0; LOAD_PARAMETERS + 6 * np];
        field_parameters(
            &self.origin_acceleration_minus_g_m_s2,
            &self.angular_acceleration_rad_s2,
            &self.angular_velocity_rad_s,
            &mut p[..LOAD_PARAMETERS],
        );
        for (i, f) in self.tip_forces_n.iter().enumerate() {
            p[LOAD_PARAMETERS + 3 * i..LOAD_PARAMETERS + 3 * i + 3].copy_from_slice(f.as_slice());
        }
        for (i, m) in self.tip_moments_n_m.iter().enumerate() {
            let at = LOAD_PARAMETERS + 3 * np + 3 * i;
            p[at..at + 3].copy_from_slice(m.as_slice());
        }
        p
    }
}

/// Writes the 12 field parameters (`a_O - g`, `alpha`, `S` entries) into `out`.
pub fn field_parameters(
    origin_minus_g: &Vector3<f64>,
    alpha: &Vector3<f64>,
    omega: &Vector3<f64>,
    out: &mut [f64],
) {
    out[..3].copy_from_slice(origin_minus_g.as_slice());
    out[3..6].copy_from_slice(alpha.as_slice());
    let w2 = omega.norm_squared();
    for (e, &(i, j)) in FIELD_ENTRIES.iter().enumerate() {
        out[6 + e] = omega[i] * omega[j] - if i == j { w2 } else { 0.0 };
    }
}

/// The interface of a reduced frame with the ride.
#[derive(Debug, Clone)]
pub struct FrameInterface {
    points: Vec<InterfacePoint>,
    /// Simulator gondola k -> its tips A and B (indices into `points`).
    hangs_from: Vec<[usize; 2]>,
    /// `R_z(beta)`: model components from wheel-frame components.
    wheel_to_model: Matrix3<f64>,
    /// Rows of the reduced coordinates: the translations of each point.
    translation_rows: Vec<[usize; 3]>,
    /// Rows of each point's rotations, if the reduced model has them.
    rotation_rows: Vec<Option<[usize; 3]>>,
}

/// The supports of a reduced model's file that hold the frame during the ride: those named in
/// `names` (a support named `NAME` or `NAME_<node>`, the form `reduce` gives springs of a group).
///
/// The file lists every support of the source model's left-out groups, and some of them are
/// test conditions, not ride conditions: the Enterprise update model's `arm_rest` (the parked
/// wheel resting on its lifting arm) must not hold the wheel in the air. Hence the ride picks
/// its supports by name, `bearing` by default.
pub fn select_supports(
    supports: &[Support],
    names: &[String],
    context: &str,
) -> Result<Vec<Support>> {
    let name_of = |s: &Support| match s {
        Support::RigidCoupling { name, .. } => name.clone(),
        Support::Fixed { node, .. } => format!("fixed_{node}"),
    };
    let matches = |s: &Support, n: &str| {
        let name = name_of(s);
        name == n
            || name
                .strip_prefix(n)
                .and_then(|rest| rest.strip_prefix('_'))
                .is_some_and(|id| !id.is_empty() && id.bytes().all(|b| b.is_ascii_digit()))
    };
    let mut out = Vec::new();
    for n in names {
        let picked: Vec<&Support> = supports.iter().filter(|s| matches(s, n)).collect();
        if picked.is_empty() {
            let available: Vec<String> = supports.iter().map(name_of).collect();
            return Err(Error::parameter(
                "frame.supports",
                format!(
                    "{context} lists no support named `{n}`; it has: {}",
                    if available.is_empty() {
                        "none".to_string()
                    } else {
                        available.join(", ")
                    }
                ),
            ));
        }
        out.extend(picked.into_iter().cloned());
    }
    Ok(out)
}

impl FrameInterface {
    /// The interface of `reduced` for a ride with `gondola_count` gondolas; `context` (the
    /// reduced model's file) names the source in error messages.
    ///
    /// The interface points are the boundary nodes off the wheel axis: there must be exactly
    /// `gondola_count` of them, at one radius in the plane z = 0, spaced 2 pi / n apart, each
    /// with its three translations.
    pub fn new(reduced: &ReducedModel, gondola_count: usize, context: &str) -> Result<Self> {
        let bad = |msg: String| Error::parameter(context, msg);
        let n = gondola_count;
        let radius = |p: &[f64; 3]| p[0].hypot(p[1]);
        let r_max = reduced
            .nodes
            .iter()
            .map(|b| radius(&b.xyz_m))
            .fold(0.0, f64::max);
        if r_max <= 0.0 {
            return Err(bad(
                "no boundary node lies off the wheel axis (z): the reduced model has no gondola \
                 interface points"
                    .into(),
            ));
        }
        let mut points: Vec<(f64, InterfacePoint)> = reduced
            .nodes
            .iter()
            .filter(|b| radius(&b.xyz_m) > 0.5 * r_max)
            .map(|b| {
                let a = b.xyz_m[1]
                    .atan2(b.xyz_m[0])
                    .rem_euclid(std::f64::consts::TAU);
                let label = b.name.clone().unwrap_or_else(|| format!("node_{}", b.id));
                (
                    a,
                    InterfacePoint {
                        node: b.id,
                        label,
                        xyz_m: b.xyz_m,
                    },
                )
            })
            .collect();
        if points.len() != n {
            return Err(bad(format!(
                "has {} boundary nodes at the rim (radius > {:.3} m), the ride has {n} gondolas: \
                 expected one interface point per gondola",
                points.len(),
                0.5 * r_max
            )));
        }
        points.sort_by(|a, b| a.0.total_cmp(&b.0));
        let step = std::f64::consts::TAU / n as f64;
        let a0 = points[0].0;
        for (i, (a, p)) in points.iter().enumerate() {
            let expected = a0 + step * i as f64;
            let tol = 1e-6 * r_max;
            if ((a - expected) * r_max).abs() > tol
                || (radius(&p.xyz_m) - r_max).abs() > tol
                || p.xyz_m[2].abs() > tol
            {
                return Err(bad(format!(
                    "interface point {} at ({:.4}, {:.4}, {:.4}) m: the {n} rim points must lie \
                     at one radius in the plane z = 0, {:.1} degrees apart",
                    p.label,
                    p.xyz_m[0],
                    p.xyz_m[1],
                    p.xyz_m[2],
                    step.to_degrees()
                )));
            }
        }
        let wheel_to_model = nalgebra::Rotation3::from_axis_angle(
            &Vector3::z_axis(),
            a0 + std::f64::consts::PI / n as f64,
        )
        .into_inner();
        let points: Vec<InterfacePoint> = points.into_iter().map(|(_, p)| p).collect();
        let hangs_from: Vec<[usize; 2]> = (0..n).map(|k| [(n - k) % n, (n - k + 1) % n]).collect();
        let row_of = |node: NodeId, c: Component| {
            reduced
                .boundary_dofs
                .iter()
                .position(|d| d.node == node && d.component == c)
        };
        let mut translation_rows = Vec::with_capacity(n);
        let mut rotation_rows = Vec::with_capacity(n);
        for p in &points {
            let mut rows = [0; 3];
            for (c, comp) in [Component::Ux, Component::Uy, Component::Uz]
                .into_iter()
                .enumerate()
            {
                rows[c] = row_of(p.node, comp).ok_or_else(|| {
                    bad(format!(
                        "interface point {} has no {} row: the gondola forces cannot be applied",
                        p.label,
                        comp.name()
                    ))
                })?;
            }
            translation_rows.push(rows);
            let rot: Option<Vec<usize>> = [Component::Rx, Component::Ry, Component::Rz]
                .into_iter()
                .map(|c| row_of(p.node, c))
                .collect();
            rotation_rows.push(rot.map(|r| [r[0], r[1], r[2]]));
        }
        Ok(Self {
            points,
            hangs_from,
            wheel_to_model,
            translation_rows,
            rotation_rows,
        })
    }

    /// The interface points, in order of angle from the model's x axis.
    pub fn points(&self) -> &[InterfacePoint] {
        &self.points
    }

    /// Tips A and B (indices into [`Self::points`]) of simulator gondola `k`.
    pub fn hangs_from(&self, k: usize) -> [usize; 2] {
        self.hangs_from[k]
    }

    /// Number of gondolas.
    pub fn gondola_count(&self) -> usize {
        self.hangs_from.len()
    }

    /// Model-frame components from wheel-frame (frame 2) components.
    pub fn wheel_to_model(&self) -> &Matrix3<f64> {
        &self.wheel_to_model
    }

    /// Rows of the translations of point `p` in the reduced coordinates.
    pub fn translation_rows(&self, p: usize) -> [usize; 3] {
        self.translation_rows[p]
    }

    /// Rows of the rotations of point `p`, if the reduced model has them.
    pub fn rotation_rows(&self, p: usize) -> Option<[usize; 3]> {
        self.rotation_rows[p]
    }

    /// Whether every interface point has rotation rows (moments can be applied).
    pub fn has_rotations(&self) -> bool {
        self.rotation_rows.iter().all(Option::is_some)
    }

    /// The undeformed tips of every gondola in wheel-frame components.
    pub fn hinge_geometry(&self, source: &str) -> HingeGeometry {
        let to_wheel = self.wheel_to_model.transpose();
        let at = |p: usize| to_wheel * Vector3::from(self.points[p].xyz_m);
        HingeGeometry {
            tips: self
                .hangs_from
                .iter()
                .map(|[a, b]| [at(*a), at(*b)])
                .collect(),
            source: format!("the interface points of {source}"),
        }
    }

    /// Length of the load parameter vector ([`FrameLoads::parameters`]).
    pub fn parameter_count(&self) -> usize {
        LOAD_PARAMETERS + 6 * self.points.len()
    }

    /// The frame loads for the wheel's motion `wheel` and the gondolas' loads `hinges` (W
    /// components); each damper torque is split half and half onto the two tips.
    pub fn loads(&self, wheel: &WheelState, hinges: &[HingeLoads]) -> FrameLoads {
        let m = &self.wheel_to_model;
        let mut loads = FrameLoads::zero(self.points.len());
        for (k, h) in hinges.iter().enumerate() {
            let [a, b] = self.hangs_from[k];
            loads.tip_forces_n[a] += m * h.force_a_n;
            loads.tip_forces_n[b] += m * h.force_b_n;
            let half = m * h.torque_n_m * 0.5;
            loads.tip_moments_n_m[a] += half;
            loads.tip_moments_n_m[b] += half;
        }
        loads.origin_acceleration_minus_g_m_s2 = m * (wheel.origin_acceleration - wheel.gravity);
        loads.angular_velocity_rad_s = m * wheel.omega;
        loads.angular_acceleration_rad_s2 = m * wheel.alpha;
        loads
    }

    /// Reduced loads (`dim x parameter_count`) of unit load parameters: the frame's d'Alembert
    /// loads `-M_r r` for the rigid-body fields (exact: the constraint modes contain them),
    /// `-l_e` for the centripetal field entries (the full model's consistent loads,
    /// [`crate::reduce::inertia`]), and unit forces and moments at the interface points.
    pub fn unit_loads(&self, reduced: &ReducedModel, context: &str) -> Result<Mat<f64>> {
        let inertia = reduced.inertia.as_ref().ok_or_else(|| {
            Error::parameter(
                context,
                "has no `inertia` entry (written by an older `reduce`): the centripetal load \
                 of the spinning frame needs the full model's mass distribution; re-run \
                 `enterprise-modal reduce` to write it",
            )
        })?;
        let dim = reduced.dim();
        let np = self.points.len();
        let mut loads = Mat::<f64>::zeros(dim, self.parameter_count());
        let mut rigid: Vec<Vec<f64>> = Vec::with_capacity(6);
        for c in 0..3 {
            let mut e = [0.0; 3];
            e[c] = 1.0;
            rigid.push(reduced.rigid_translation(e));
        }
        for c in 0..3 {
            let mut e = [0.0; 3];
            e[c] = 1.0;
            rigid.push(reduced.rigid_rotation(e));
        }
        for (col, x) in rigid.iter().enumerate() {
            for r in 0..dim {
                let mut s = 0.0;
                for (q, xq) in x.iter().enumerate() {
                    if *xq != 0.0 {
                        s += reduced.mass[(r, q)] * xq;
                    }
                }
                loads[(r, col)] = -s;
            }
        }
        for (e, l) in inertia.linear_field_loads.iter().enumerate() {
            for r in 0..dim {
                loads[(r, 6 + e)] = -l[r];
            }
        }
        for p in 0..np {
            for c in 0..3 {
                loads[(self.translation_rows[p][c], LOAD_PARAMETERS + 3 * p + c)] = 1.0;
                if let Some(rows) = self.rotation_rows[p] {
                    loads[(rows[c], LOAD_PARAMETERS + 3 * np + 3 * p + c)] = 1.0;
                }
            }
        }
        Ok(loads)
    }
}
