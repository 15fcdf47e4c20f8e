//! Quasi-static deflection of the wheel frame along the ride, from a reduced (Guyan or
//! Craig-Bampton) model of the frame (`enterprise-modal/reduced/v1`, `models/REDUCED.md`).
//!
//! At every output time the frame, held by its bearing (the supports listed in the reduced
//! model, attached to the boundary DOFs), is loaded in the wheel-fixed frame by
//!
//! - the **hinge forces** of the gondolas: gondola k (point mass m at its centre of mass)
//!   exerts `F_k = -m (a_k - g)` on the frame, `a_k` its absolute acceleration from the
//!   kinematic chain with the sampled swing angle, rate and acceleration; half of `F_k` is
//!   applied at each of the two boom tips it hangs between (statically equivalent to the force
//!   at the hinge midpoint; the split of the component along the hinge line is a choice);
//! - the frame's own **gravity and inertia** (d'Alembert): `f = -M_r x_a`, where `x_a` are the
//!   reduced coordinates of the acceleration field minus gravity,
//!   `a(x) - g = (a_O - g) + alpha x x + omega x (omega x x)`, with `a_O`, `omega`, `alpha`
//!   the wheel frame's origin acceleration, angular velocity and acceleration. The rigid part
//!   (translation `a_O - g` and rotation `alpha`) is represented exactly
//!   ([`ReducedModel::rigid_translation`], [`ReducedModel::rigid_rotation`]: the constraint
//!   modes contain the rigid-body motions). The centripetal part `S x` with
//!   `S = omega omega^T - |omega|^2 I` is not a rigid-body motion: it takes the consistent
//!   loads `T^T M X(E_e)` of the full model that `reduce` exports
//!   ([`crate::reduce::inertia`]), so the deflection equals a full-model FE static solve under
//!   the same loads (`tests/ride_frame_static.rs`). (Representing it by its values at the
//!   boundary translations times `M_r`, as an earlier version did, is off by 3.7 mm along the
//!   wheel axis in the upright phase of the shipped wheel.) Gyroscopic moments on the
//!   rotational inertia of the members are left out;
//!
//! and `K_s u = G^T f` is solved for the supported coordinates (`K_s = G^T K_r G` + springs,
//! factored once by Cholesky). The load is linear in 3 components per gondola and 12 field
//! parameters (`a_O - g`, `alpha`, the six entries of `S`), so the interface deflections of
//! unit values of each are computed once (an influence matrix) and every sample costs one
//! small matrix-vector product.
//!
//! **Frames.** The reduced model's coordinates are the FE model's (wheel axis z, wheel plane
//! z = 0 through the gondola interface points, boom k at 360 k / n degrees from x; the
//! generator `src/fe/enterprise.rs` hangs FE gondola j between tips j and j + 1). The
//! simulator's wheel frame 2 (`super::kinematics`) has the wheel axis z2 and its origin on
//! the axis in the hinge plane, and puts gondola k at the angle -2 pi k / n about z2 (the
//! chain's fixed `R_z(-2 pi k / n)`). The model frame is the wheel frame rotated about z by
//! `beta = angle(tip 0) + pi / n`, `x_model = R_z(beta) x_2`, so that simulator gondola 0
//! hangs between model tips 0 and 1; then simulator gondola k (spin phase phi + 2 pi k / n)
//! hangs between model tips (n - k) mod n and (n - k + 1) mod n, i.e. FE gondola
//! (n - k) mod n (a proper rotation keeps z, so the numbering runs the other way round).
//!
//! References: d'Alembert loads on a moving superelement, e.g. Shabana, *Dynamics of
//! Multibody Systems*, 4th ed., ch. 5 (floating frame of reference, quasi-static limit);
//! Craig & Kurdila, *Fundamentals of Structural Dynamics*, 2nd ed., ch. 19.

use faer::linalg::solvers::Solve;
use faer::{Mat, Side};
use nalgebra::{Matrix3, Vector3};

use super::kinematics::{EnterpriseChain, JointMotion, gravity};
use super::params::RideParameters;
use super::ride::RideSamples;
use crate::error::{Error, Result};
use crate::fe::{Component, NodeId};
use crate::reduce::{ReducedModel, Support};

/// Field parameters after the hinge forces: `a_O - g` (3), `alpha` (3), `S` (6).
const FIELD_PARAMETERS: usize = 12;
/// Order of the six entries of the symmetric centripetal matrix `S`.
const S_ENTRIES: [(usize, usize); 6] = [(0, 0), (1, 1), (2, 2), (0, 1), (0, 2), (1, 2)];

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

/// The loads on the frame at one instant, in model-frame components.
#[derive(Debug, Clone, PartialEq)]
pub struct FrameLoads {
    /// Force of each simulator gondola on the frame, N.
    pub hinge_forces_n: Vec<Vector3<f64>>,
    /// Acceleration of the model origin minus gravity, m/s^2.
    pub origin_acceleration_minus_g_m_s2: Vector3<f64>,
    /// Angular velocity of the frame, rad/s.
    pub angular_velocity_rad_s: Vector3<f64>,
    /// Angular acceleration of the frame, rad/s^2.
    pub angular_acceleration_rad_s2: Vector3<f64>,
}

/// Quasi-static deflection model of the frame: the supported reduced model, factored, as an
/// influence matrix from the loads to the interface-point displacements.
#[derive(Debug, Clone)]
pub struct FrameDeflection {
    points: Vec<InterfacePoint>,
    /// Simulator gondola k -> the two interface points (indices into `points`) it hangs from.
    hangs_from: Vec<[usize; 2]>,
    /// `R_z(beta)`: model components from wheel-frame components.
    wheel_to_model: Matrix3<f64>,
    /// `3 n_points x (3 n_gondolas + 12)`, row-major: displacements (m) per unit load
    /// parameter (row-major so each output is one contiguous dot product).
    influence: Vec<f64>,
    /// Columns of `influence`.
    parameters: usize,
    supported_dofs: usize,
    description: String,
}

/// Deflections of the interface points over the ride.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct FrameSeries {
    /// Sample times, s.
    pub time_s: Vec<f64>,
    /// Per sample, per interface point: displacement (model frame), m.
    pub displacement_m: Vec<Vec<[f64; 3]>>,
}

impl FrameSeries {
    /// Displacement along the wheel axis of point `p` at sample `i`, m.
    pub fn axial_m(&self, i: usize, p: usize) -> f64 {
        self.displacement_m[i][p][2]
    }

    /// Magnitude of the displacement of point `p` at sample `i`, m.
    pub fn magnitude_m(&self, i: usize, p: usize) -> f64 {
        let u = self.displacement_m[i][p];
        (u[0] * u[0] + u[1] * u[1] + u[2] * u[2]).sqrt()
    }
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
                "frame-supports",
                format!(
                    "{context} lists no support named `{n}` (it has: {})",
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

impl FrameDeflection {
    /// Builds the model from `reduced` for a ride with `gondola_count` gondolas; `context`
    /// (the reduced model's file) names the source in error messages.
    ///
    /// The interface points are the boundary nodes off the wheel axis: there must be exactly
    /// `gondola_count` of them, at one radius in the plane z = 0, spaced 2 pi / n apart.
    pub fn new(reduced: &ReducedModel, gondola_count: usize, context: &str) -> Result<Self> {
        Self::on_supports(reduced, &reduced.supports, gondola_count, context)
    }

    /// As [`Self::new`], with the frame held by `supports` (a selection of the file's, see
    /// [`select_supports`]) instead of every support the file lists.
    pub fn on_supports(
        reduced: &ReducedModel,
        supports: &[Support],
        gondola_count: usize,
        context: &str,
    ) -> Result<Self> {
        let bad = |msg: String| Error::parameter(context, msg);
        let n = gondola_count;
        // Interface points: boundary nodes off the axis, sorted by angle from +x.
        let radius = |p: &[f64; 3]| p[0].hypot(p[1]);
        let r_max = reduced
            .nodes
            .iter()
            .map(|b| radius(&b.xyz_m))
            .fold(0.0, f64::max);
        if r_max <= 0.0 {
            return Err(bad(
                "no boundary node lies off the wheel axis (z): the reduced model has \
                 no gondola interface points"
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
                (
                    a,
                    InterfacePoint {
                        node: b.id,
                        label: b.name.clone().unwrap_or_else(|| format!("node_{}", b.id)),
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

        // Rows of the interface translations in the reduced coordinates.
        let row_of = |node: NodeId, c: Component| {
            reduced
                .boundary_dofs
                .iter()
                .position(|d| d.node == node && d.component == c)
        };
        let mut rows = Vec::with_capacity(3 * n);
        for p in &points {
            for c in [Component::Ux, Component::Uy, Component::Uz] {
                rows.push(row_of(p.node, c).ok_or_else(|| {
                    bad(format!(
                        "interface point {} has no {} row: the gondola forces cannot be applied",
                        p.label,
                        c.name()
                    ))
                })?);
            }
        }

        let supported = reduced.with_supports(supports).map_err(|e| {
            bad(format!(
                "cannot attach the supports listed in the file: {e}"
            ))
        })?;
        let llt = supported.stiffness.llt(Side::Lower).map_err(|e| {
            bad(format!(
                "the frame on its supports is not stiff in every direction ({e:?}): a \
                 quasi-static deflection needs supports that hold all rigid-body motions"
            ))
        })?;

        // Reduced loads of unit load parameters, one column each.
        let dim = reduced.dim();
        let cols = 3 * n + FIELD_PARAMETERS;
        let mut loads = Mat::<f64>::zeros(dim, cols);
        for k in 0..n {
            for c in 0..3 {
                for &p in &hangs_from[k] {
                    loads[(rows[3 * p + c], 3 * k + c)] += 0.5;
                }
            }
        }
        let mut field_columns: Vec<Vec<f64>> = Vec::with_capacity(FIELD_PARAMETERS);
        for c in 0..3 {
            let mut e = [0.0; 3];
            e[c] = 1.0;
            field_columns.push(reduced.rigid_translation(e));
        }
        for c in 0..3 {
            let mut e = [0.0; 3];
            e[c] = 1.0;
            field_columns.push(reduced.rigid_rotation(e));
        }
        let inertia = reduced.inertia.as_ref().ok_or_else(|| {
            bad(
                "has no `inertia` entry (written by an older `reduce`): the centripetal load \
                 of the spinning frame needs the full model's mass distribution; re-run \
                 `enterprise-modal reduce` to write it"
                    .into(),
            )
        })?;
        for (col, x) in field_columns.iter().enumerate() {
            // f = -M_r x (rigid-body fields: exact)
            for r in 0..dim {
                let mut s = 0.0;
                for (q, xq) in x.iter().enumerate() {
                    if *xq != 0.0 {
                        s += reduced.mass[(r, q)] * xq;
                    }
                }
                loads[(r, 3 * n + col)] = -s;
            }
        }
        // The centripetal field S x: the consistent loads T^T M X(E_e) of the full model.
        for (e, l) in inertia.linear_field_loads.iter().enumerate() {
            for r in 0..dim {
                loads[(r, 3 * n + 6 + e)] = -l[r];
            }
        }
        // Supported loads G^T f, solve, back to reduced coordinates.
        let g = &supported.map;
        let fs = g.transpose() * &loads;
        let us = llt.solve(&fs);
        let ur = g * &us;
        let influence: Vec<f64> = (0..3 * n)
            .flat_map(|i| (0..cols).map(move |j| (i, j)))
            .map(|(i, j)| ur[(rows[i], j)])
            .collect();
        if influence.iter().any(|v| !v.is_finite()) {
            return Err(bad(
                "the supported stiffness gave non-finite deflections (ill-conditioned supports)"
                    .into(),
            ));
        }
        Ok(Self {
            points,
            hangs_from,
            wheel_to_model,
            influence,
            parameters: cols,
            supported_dofs: supported.dofs.len(),
            description: format!(
                "quasi-static: {} reduced model ({} DOF, {} on its supports), hinge forces of \
                 point-mass gondolas split half/half onto the two tips, frame gravity and \
                 rigid-body inertia -M_r a (centripetal part by the full model's consistent loads)",
                reduced.method.label(),
                dim,
                supported.dofs.len()
            ),
        })
    }

    /// The interface points, in order of angle from the model's x axis.
    pub fn points(&self) -> &[InterfacePoint] {
        &self.points
    }

    /// The two interface points (indices into [`Self::points`]) that simulator gondola `k`
    /// hangs from.
    pub fn hangs_from(&self, k: usize) -> [usize; 2] {
        self.hangs_from[k]
    }

    /// Model-frame components from wheel-frame (frame 2) components.
    pub fn wheel_to_model(&self) -> &Matrix3<f64> {
        &self.wheel_to_model
    }

    /// Number of DOFs of the supported reduced model.
    pub fn supported_dofs(&self) -> usize {
        self.supported_dofs
    }

    /// One-line description of the method.
    pub fn description(&self) -> &str {
        &self.description
    }

    /// Number of gondolas.
    pub fn gondola_count(&self) -> usize {
        self.hangs_from.len()
    }

    /// Interface-point displacements (model frame, m) under `loads`.
    pub fn deflection(&self, loads: &FrameLoads) -> Result<Vec<[f64; 3]>> {
        let n = self.gondola_count();
        if loads.hinge_forces_n.len() != n {
            return Err(Error::parameter(
                "hinge forces",
                format!(
                    "{} given, the model has {n} gondolas",
                    loads.hinge_forces_n.len()
                ),
            ));
        }
        let mut p = vec![0.0; 3 * n + FIELD_PARAMETERS];
        for (k, f) in loads.hinge_forces_n.iter().enumerate() {
            p[3 * k..3 * k + 3].copy_from_slice(f.as_slice());
        }
        let w = &loads.angular_velocity_rad_s;
        let s = w * w.transpose() - Matrix3::identity() * w.norm_squared();
        for c in 0..3 {
            p[3 * n + c] = loads.origin_acceleration_minus_g_m_s2[c];
            p[3 * n + 3 + c] = loads.angular_acceleration_rad_s2[c];
        }
        for (e, &(i, j)) in S_ENTRIES.iter().enumerate() {
            p[3 * n + 6 + e] = s[(i, j)];
        }
        Ok(self.apply(&p))
    }

    fn apply(&self, p: &[f64]) -> Vec<[f64; 3]> {
        let mut rows = self.influence.chunks_exact(self.parameters);
        (0..self.points.len())
            .map(|_| {
                let mut u = [0.0; 3];
                for uc in &mut u {
                    let row = rows.next().unwrap_or(&[]);
                    *uc = row.iter().zip(p).map(|(a, b)| a * b).sum();
                }
                u
            })
            .collect()
    }

    /// The loads at sample `i` of `samples`, for point-mass gondolas with `params`.
    pub fn loads_at(
        &self,
        chain: &EnterpriseChain,
        params: &RideParameters,
        samples: &RideSamples,
        i: usize,
    ) -> FrameLoads {
        let motion = chain.wheel(&samples.drive[i]);
        let r2 = motion.wheel.rotation;
        let to_model = self.wheel_to_model * r2.transpose();
        let g = gravity(params.g_m_s2);
        let cm = EnterpriseChain::axis_point(params.l_m);
        let hinge_forces_n = samples
            .gondolas
            .iter()
            .enumerate()
            .map(|(k, s)| {
                let frame = chain.gondola(
                    &motion,
                    k,
                    JointMotion {
                        angle: s.theta_rad[i],
                        rate: s.theta_dot_rad_s[i],
                        accel: s.theta_ddot_rad_s2[i],
                    },
                );
                let a = frame.point(&cm).acceleration;
                to_model * (-(a - g) * params.m_kg)
            })
            .collect();
        FrameLoads {
            hinge_forces_n,
            origin_acceleration_minus_g_m_s2: to_model * (motion.wheel.acceleration - g),
            angular_velocity_rad_s: to_model * motion.wheel.angular_velocity,
            angular_acceleration_rad_s2: to_model * motion.wheel.angular_acceleration,
        }
    }

    /// The deflections at every sample of a ride of point-mass gondolas with `params`.
    pub fn along_ride(
        &self,
        params: &RideParameters,
        samples: &RideSamples,
    ) -> Result<FrameSeries> {
        if samples.gondolas.len() != self.gondola_count() {
            return Err(Error::parameter(
                "frame",
                format!(
                    "the ride has {} gondolas, the frame model {}",
                    samples.gondolas.len(),
                    self.gondola_count()
                ),
            ));
        }
        let chain = EnterpriseChain::new(params);
        // Samples are independent: split them over two threads (the kinematics of 20
        // gondolas per sample is most of the cost).
        let m = samples.time_s.len();
        let half = m.div_ceil(2);
        let range = |r: std::ops::Range<usize>| -> Result<Vec<Vec<[f64; 3]>>> {
            r.map(|i| self.deflection(&self.loads_at(&chain, params, samples, i)))
                .collect()
        };
        let (first, second) = std::thread::scope(|scope| {
            let h = scope.spawn(|| range(half..m));
            let first = range(0..half);
            let second = h.join().unwrap_or_else(|e| std::panic::resume_unwind(e));
            (first, second)
        });
        let mut displacement_m = first?;
        displacement_m.extend(second?);
        Ok(FrameSeries {
            time_s: samples.time_s.clone(),
            displacement_m,
        })
    }
}

/// The largest value of a quantity over the ride: where and when.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct FrameExtreme {
    /// Value, mm.
    pub value_mm: f64,
    /// Time, s.
    pub time_s: f64,
    /// Interface point (label).
    pub point: String,
}

/// Extremes of the interface deflections over a ride.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct FrameExtremes {
    /// Largest displacement magnitude.
    pub max_deflection: FrameExtreme,
    /// Largest displacement along the wheel axis (+z).
    pub max_axial: FrameExtreme,
    /// Smallest (most negative) displacement along the wheel axis.
    pub min_axial: FrameExtreme,
}

impl FrameSeries {
    /// Extremes over all samples and points, labelled with `points`.
    pub fn extremes(&self, points: &[InterfacePoint]) -> Option<FrameExtremes> {
        if self.time_s.is_empty() || points.is_empty() {
            return None;
        }
        let at = |v: f64, i: usize, p: usize| FrameExtreme {
            value_mm: v * 1e3,
            time_s: self.time_s[i],
            point: points[p].label.clone(),
        };
        let (mut mag, mut hi, mut lo) = (
            (f64::NEG_INFINITY, 0, 0),
            (f64::NEG_INFINITY, 0, 0),
            (f64::INFINITY, 0, 0),
        );
        for i in 0..self.time_s.len() {
            for p in 0..points.len() {
                let m = self.magnitude_m(i, p);
                let z = self.axial_m(i, p);
                if m > mag.0 {
                    mag = (m, i, p);
                }
                if z > hi.0 {
                    hi = (z, i, p);
                }
                if z < lo.0 {
                    lo = (z, i, p);
                }
            }
        }
        Some(FrameExtremes {
            max_deflection: at(mag.0, mag.1, mag.2),
            max_axial: at(hi.0, hi.1, hi.2),
            min_axial: at(lo.0, lo.1, lo.2),
        })
    }
}

#[cfg(test)]
mod tests {

    #[test]
    fn the_ride_picks_its_supports_by_name_and_leaves_test_conditions_out() {
        let bearing = Support::RigidCoupling {
            name: "bearing".into(),
            nodes: vec![1, 2],
            point_m: [0.0; 3],
            springs: vec![],
        };
        let rest = Support::RigidCoupling {
            name: "arm_rest_13".into(),
            nodes: vec![13],
            point_m: [7.3, 0.0, 0.0],
            springs: vec![],
        };
        let all = [bearing.clone(), rest.clone()];
        let picked = select_supports(&all, &["bearing".into()], "r.json").unwrap();
        assert_eq!(picked, vec![bearing.clone()]);
        let picked =
            select_supports(&all, &["bearing".into(), "arm_rest".into()], "r.json").unwrap();
        assert_eq!(picked, vec![bearing, rest]);
        // `arm` is not a name prefix followed by `_<node>` of anything.
        let e = select_supports(&all, &["arm".into()], "r.json")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("r.json") && e.contains("`arm`") && e.contains("bearing, arm_rest_13"),
            "{e}"
        );
    }

    use super::*;
    use crate::reduce::reduced_model::SourceInfo;
    use crate::reduce::{BoundaryDof, BoundaryNode, Method};

    const K: f64 = 1e6;
    const M: f64 = 3.0;

    /// A toy "frame": `n` rim nodes on radius 2 m (ux, uy, uz only), each on its own spring
    /// `K` to ground with lumped mass `M`: every deflection has a closed form.
    fn toy(n: usize, z_of_last: f64) -> ReducedModel {
        let nodes: Vec<BoundaryNode> = (0..n)
            .map(|i| {
                let a = std::f64::consts::TAU * i as f64 / n as f64;
                BoundaryNode {
                    id: i as NodeId + 1,
                    name: Some(format!("tip_{i}")),
                    xyz_m: [
                        2.0 * a.cos(),
                        2.0 * a.sin(),
                        if i == n - 1 { z_of_last } else { 0.0 },
                    ],
                }
            })
            .collect();
        let boundary_dofs: Vec<BoundaryDof> = nodes
            .iter()
            .flat_map(|b| {
                [Component::Ux, Component::Uy, Component::Uz].map(|component| BoundaryDof {
                    node: b.id,
                    component,
                })
            })
            .collect();
        let d = boundary_dofs.len();
        let nodes_xyz: Vec<[f64; 3]> = nodes.iter().map(|b| b.xyz_m).collect();
        ReducedModel {
            method: Method::Guyan,
            nodes,
            boundary_dofs,
            fixed_interface_frequencies_hz: vec![],
            stiffness: Mat::from_fn(d, d, |i, j| if i == j { K } else { 0.0 }),
            mass: Mat::from_fn(d, d, |i, j| if i == j { M } else { 0.0 }),
            damping: None,
            gravity_m_s2: [0.0, 0.0, -9.81],
            supports: vec![],
            excluded_masses: vec![],
            source: SourceInfo {
                model_name: "toy".into(),
                model_file: None,
                full_equations: d,
                excluded_groups: vec![],
                parameters: vec![],
            },
            notes: vec![],
            inertia: Some(toy_inertia(&nodes_xyz, d)),
        }
    }

    /// T = I, lumped mass M on every translation: `l_e = M E_e x_n`, `J_cd` = M on the
    /// (node c, node d) pairs.
    fn toy_inertia(xyz: &[[f64; 3]], d: usize) -> crate::reduce::inertia::FrameInertia {
        use crate::reduce::inertia::unit_field;
        let loads: [Vec<f64>; 6] = std::array::from_fn(|e| {
            let f = unit_field(e);
            (0..d)
                .map(|row| {
                    let (p, c) = (row / 3, row % 3);
                    M * (0..3).map(|k| f[c][k] * xyz[p][k]).sum::<f64>()
                })
                .collect()
        });
        let mats = std::array::from_fn(|e| {
            let (c, dd) = crate::reduce::inertia::FIELD_ENTRIES[e];
            Mat::from_fn(d, d, |i, j| {
                if i / 3 == j / 3 && i % 3 == c && j % 3 == dd {
                    M
                } else {
                    0.0
                }
            })
        });
        crate::reduce::inertia::FrameInertia {
            linear_field_loads: loads,
            translational_mass: mats,
            lumped_mass_kg: M * (d / 3) as f64,
        }
    }

    fn quiet(n: usize) -> FrameLoads {
        FrameLoads {
            hinge_forces_n: vec![Vector3::zeros(); n],
            origin_acceleration_minus_g_m_s2: Vector3::zeros(),
            angular_velocity_rad_s: Vector3::zeros(),
            angular_acceleration_rad_s2: Vector3::zeros(),
        }
    }

    #[test]
    fn hinge_forces_go_half_and_half_to_the_two_tips() {
        let f = FrameDeflection::new(&toy(4, 0.0), 4, "toy.json").unwrap();
        assert_eq!(f.hangs_from(0), [0, 1]);
        assert_eq!(f.hangs_from(1), [3, 0]);
        assert_eq!(f.hangs_from(3), [1, 2]);
        // Gondola 0 sits at +45 degrees in the model frame (between tips 0 and 1).
        let x = f.wheel_to_model() * Vector3::x();
        assert!((x.y.atan2(x.x) - std::f64::consts::FRAC_PI_4).abs() < 1e-15);
        let mut loads = quiet(4);
        loads.hinge_forces_n[1] = Vector3::new(0.0, 0.0, -100.0);
        let u = f.deflection(&loads).unwrap();
        for (p, up) in u.iter().enumerate() {
            let expect = if p == 3 || p == 0 { -50.0 / K } else { 0.0 };
            assert!((up[2] - expect).abs() < 1e-18, "{p}: {up:?}");
            assert!(up[0].abs() < 1e-18 && up[1].abs() < 1e-18);
        }
    }

    #[test]
    fn frame_inertia_loads_have_their_closed_forms() {
        let f = FrameDeflection::new(&toy(4, 0.0), 4, "toy.json").unwrap();
        // Gravity (a - g = +g z): the frame sags by M g / K.
        let mut loads = quiet(4);
        loads.origin_acceleration_minus_g_m_s2 = Vector3::new(0.0, 0.0, 9.81);
        for u in f.deflection(&loads).unwrap() {
            assert!((u[2] + M * 9.81 / K).abs() < 1e-18);
        }
        // Angular acceleration about z: tip 0 at (2, 0, 0) is pushed back along -y.
        let mut loads = quiet(4);
        loads.angular_acceleration_rad_s2 = Vector3::new(0.0, 0.0, 1.0);
        let u = f.deflection(&loads).unwrap();
        assert!((u[0][1] + 2.0 * M / K).abs() < 1e-18 && u[0][0].abs() < 1e-18);
        // Spin about z: centrifugal load outwards, M omega^2 r.
        let mut loads = quiet(4);
        loads.angular_velocity_rad_s = Vector3::new(0.0, 0.0, 1.5);
        let u = f.deflection(&loads).unwrap();
        assert!((u[1][1] - M * 2.25 * 2.0 / K).abs() < 1e-15 * M / K);
        assert!(u[1][0].abs() < 1e-18 && u[1][2].abs() < 1e-18);
    }

    #[test]
    fn bad_reduced_models_are_refused_with_the_file_name() {
        let e = FrameDeflection::new(&toy(4, 0.0), 5, "toy.json").unwrap_err();
        assert!(e.to_string().contains("toy.json") && e.to_string().contains("5 gondolas"));
        assert_eq!(e.exit_code(), 2);
        let e = FrameDeflection::new(&toy(4, 0.3), 4, "toy.json")
            .unwrap_err()
            .to_string();
        assert!(e.contains("plane z = 0"), "{e}");
        let f = FrameDeflection::new(&toy(4, 0.0), 4, "toy.json").unwrap();
        assert!(f.deflection(&quiet(3)).is_err());
    }
}
