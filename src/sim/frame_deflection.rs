//! Quasi-static deflection of the wheel frame along the ride, from a reduced model of the frame
//! (`enterprise-modal/reduced/v1`, `models/REDUCED.md`), for the models whose frame is rigid
//! (analytical, rigid multibody): the frame's static response to the loads of each instant.
//!
//! At every output time the frame, held by its supports ([`super::supported_frame`]), is
//! loaded in the wheel-fixed frame by
//!
//! - the **hinge loads** of the gondolas, as their model gives them
//!   ([`super::model::RideModel::hinge_loads`]): the point-mass gondola's `-m (a - g)` half on
//!   each of its two tips, the rigid gondola's joint forces (spherical joint at tip A, the
//!   telescopic joint's force perpendicular to the hinge line at tip B), and the hinge damper's
//!   torque half on each tip;
//! - the frame's own **gravity and inertia** (d'Alembert) for the acceleration field
//!   `a(x) - g = (a_O - g) + alpha x x + omega x (omega x x)` of the wheel frame: the rigid part
//!   (translation `a_O - g` and rotation `alpha`) exactly through `M_r` (the constraint modes
//!   contain the rigid-body motions); the centripetal part `S x` with
//!   `S = omega omega^T - |omega|^2 I` by the consistent loads `T^T M X(E_e)` of the full model
//!   that `reduce` exports ([`crate::reduce::inertia`]), so that the deflection equals a
//!   full-model FE static solve under the same loads (`tests/ride_frame_static.rs`).
//!   Representing it by its values at the boundary translations times `M_r`, as an earlier
//!   version did, is off by 3.7 mm along the wheel axis in the upright phase of the shipped
//!   wheel. Gyroscopic moments on the rotary inertia of the members are left out;
//!
//! and `K_s u = G^T f` gives the interface displacements relative to the rigidly moving bearing.
//! The load is linear in the load parameters of [`super::frame_interface`], so the interface
//! deflections of unit values of each are computed once (an influence matrix) and every sample
//! costs one small matrix-vector product.
//!
//! References: d'Alembert loads on a moving superelement, e.g. Shabana, *Dynamics of
//! Multibody Systems*, 4th ed., ch. 5 (floating frame of reference, quasi-static limit);
//! Craig & Kurdila, *Fundamentals of Structural Dynamics*, 2nd ed., ch. 19.

use faer::Mat;

use super::frame_interface::{FrameInterface, FrameLoads, InterfacePoint};
use super::hinge::WheelState;
use super::kinematics::EnterpriseChain;
use super::model::{FrameSample, GondolaOutput, HingeLoads, ModelKind, RideModel};
use super::params::RideParameters;
use super::sequence::Drive;
use super::supported_frame::SupportedFrame;
use crate::error::Result;

/// Quasi-static deflection model of the frame: an influence matrix from the load parameters to
/// the interface-point displacements.
#[derive(Debug, Clone)]
pub struct FrameDeflection {
    interface: FrameInterface,
    /// `3 n_points x parameters`, row-major (each output is one contiguous dot product).
    influence: Vec<f64>,
    supported_dofs: usize,
    description: String,
}

/// Row-major copy of `m`.
pub(crate) fn row_major(m: &Mat<f64>) -> Vec<f64> {
    (0..m.nrows())
        .flat_map(|i| (0..m.ncols()).map(move |j| m[(i, j)]))
        .collect()
}

/// `y = A p` for a row-major `A` with `p.len()` columns, as displacement triples.
pub(crate) fn apply_row_major(a: &[f64], p: &[f64]) -> Vec<[f64; 3]> {
    let mut rows = a.chunks_exact(p.len());
    let n = a.len() / p.len().max(1) / 3;
    (0..n)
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

impl FrameDeflection {
    /// The quasi-static model of `frame`, described as a reduction `method`.
    pub fn new(frame: &SupportedFrame, method: &str) -> Self {
        let influence = frame.static_influence();
        Self {
            interface: frame.interface.clone(),
            influence: row_major(&influence),
            supported_dofs: frame.dofs(),
            description: format!(
                "quasi-static: {method} reduced model on its supports ({} DOF); hinge loads of \
                 the gondola model; frame gravity and rigid-body inertia -M_r a, centripetal \
                 load by the full model's consistent loads",
                frame.dofs()
            ),
        }
    }

    /// The interface with the ride.
    pub fn interface(&self) -> &FrameInterface {
        &self.interface
    }

    /// The interface points, in order of angle from the model's x axis.
    pub fn points(&self) -> &[InterfacePoint] {
        self.interface.points()
    }

    /// Number of DOFs of the supported reduced model.
    pub fn supported_dofs(&self) -> usize {
        self.supported_dofs
    }

    /// One-line description of the method.
    pub fn description(&self) -> &str {
        &self.description
    }

    /// Interface-point displacements (model frame, m) under `loads`.
    pub fn deflection(&self, loads: &FrameLoads) -> Vec<[f64; 3]> {
        apply_row_major(&self.influence, &loads.parameters())
    }
}

/// A ride model with a rigid frame plus the frame's quasi-static deflection under its loads.
pub struct QuasiStaticFrame<M: RideModel> {
    model: M,
    frame: FrameDeflection,
    chain: EnterpriseChain,
    g_m_s2: f64,
}

impl<M: RideModel> QuasiStaticFrame<M> {
    /// `model` with the frame `frame`; `params` gives the chain of frames and gravity.
    pub fn new(model: M, frame: FrameDeflection, params: &RideParameters) -> Self {
        Self {
            model,
            frame,
            chain: EnterpriseChain::new(params),
            g_m_s2: params.g_m_s2,
        }
    }

    /// The quasi-static frame model.
    pub fn frame(&self) -> &FrameDeflection {
        &self.frame
    }

    /// The frame loads at `drive`, `state`.
    pub fn loads(&self, drive: &Drive, state: &[f64]) -> FrameLoads {
        let mut hinges = vec![HingeLoads::default(); self.model.gondola_count()];
        self.model.hinge_loads(drive, state, &mut hinges);
        let wheel = WheelState::from_motion(&self.chain.wheel(drive).wheel, self.g_m_s2);
        self.frame.interface.loads(&wheel, &hinges)
    }
}

impl<M: RideModel> RideModel for QuasiStaticFrame<M> {
    fn name(&self) -> String {
        self.model.name()
    }
    fn kind(&self) -> ModelKind {
        self.model.kind()
    }
    fn gondola_count(&self) -> usize {
        self.model.gondola_count()
    }
    fn state_len(&self) -> usize {
        self.model.state_len()
    }
    fn initial_state(&self, drive: &Drive) -> Result<Vec<f64>> {
        self.model.initial_state(drive)
    }
    fn derivative(&self, drive: &Drive, state: &[f64], out: &mut [f64]) {
        self.model.derivative(drive, state, out);
    }
    fn outputs(&self, drive: &Drive, state: &[f64], out: &mut [GondolaOutput]) {
        self.model.outputs(drive, state, out);
    }
    fn output_of(&self, drive: &Drive, state: &[f64], k: usize) -> GondolaOutput {
        self.model.output_of(drive, state, k)
    }
    fn hinge_loads(&self, drive: &Drive, state: &[f64], out: &mut [HingeLoads]) {
        self.model.hinge_loads(drive, state, out);
    }
    fn frame_output(&self, drive: &Drive, state: &[f64]) -> Option<FrameSample> {
        let u = self.frame.deflection(&self.loads(drive, state));
        Some(FrameSample {
            displacement_m: u.clone(),
            quasi_static_m: u,
        })
    }
    fn fastest_rate_rad_s(&self, spin_rate_rad_s: f64) -> f64 {
        self.model.fastest_rate_rad_s(spin_rate_rad_s)
    }
}

/// Deflections of the interface points over the ride.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct FrameSeries {
    /// Sample times, s.
    pub time_s: Vec<f64>,
    /// Per sample, per interface point: displacement (model frame), m.
    pub displacement_m: Vec<Vec<[f64; 3]>>,
    /// Per sample, per interface point: its quasi-static part, m.
    pub quasi_static_m: Vec<Vec<[f64; 3]>>,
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

    /// The dynamic part along the wheel axis (displacement minus its quasi-static part) of
    /// point `p` at sample `i`, m.
    pub fn dynamic_axial_m(&self, i: usize, p: usize) -> f64 {
        self.displacement_m[i][p][2] - self.quasi_static_m[i][p][2]
    }

    /// Appends one sample.
    pub fn push(&mut self, t: f64, sample: FrameSample) {
        self.time_s.push(t);
        self.displacement_m.push(sample.displacement_m);
        self.quasi_static_m.push(sample.quasi_static_m);
    }

    /// Joins consecutive pieces.
    pub fn concat(parts: Vec<FrameSeries>) -> FrameSeries {
        let mut all = FrameSeries::default();
        for p in parts {
            all.time_s.extend(p.time_s);
            all.displacement_m.extend(p.displacement_m);
            all.quasi_static_m.extend(p.quasi_static_m);
        }
        all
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
    use super::*;
    use crate::reduce::Support;
    use crate::sim::frame_interface::select_supports;
    use crate::sim::test_support::{K, M, toy};
    use nalgebra::Vector3;

    /// Ride parameters whose hinge radius matches the toy's (radius 2 m, n tips).
    fn toy_params(n: usize) -> RideParameters {
        RideParameters {
            r_m: 2.0 * (std::f64::consts::PI / n as f64).cos(),
            gondola_count: n,
            ..RideParameters::default()
        }
    }

    fn toy_frame(n: usize) -> FrameDeflection {
        let red = toy(n, 0.0);
        let frame = SupportedFrame::new(&red, &[], &toy_params(n), "toy.json").unwrap();
        FrameDeflection::new(&frame, "toy")
    }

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

    #[test]
    fn tip_forces_load_their_own_point_and_gondolas_map_to_their_two_tips() {
        let f = toy_frame(4);
        let i = f.interface();
        assert_eq!(i.hangs_from(0), [0, 1]);
        assert_eq!(i.hangs_from(1), [3, 0]);
        assert_eq!(i.hangs_from(3), [1, 2]);
        // Gondola 0 sits at +45 degrees in the model frame (between tips 0 and 1).
        let x = f.interface().wheel_to_model() * Vector3::x();
        assert!((x.y.atan2(x.x) - std::f64::consts::FRAC_PI_4).abs() < 1e-15);
        let mut loads = FrameLoads::zero(4);
        loads.tip_forces_n[3] = Vector3::new(0.0, 0.0, -50.0);
        let u = f.deflection(&loads);
        for (p, up) in u.iter().enumerate() {
            let expect = if p == 3 { -50.0 / K } else { 0.0 };
            assert!((up[2] - expect).abs() < 1e-18, "{p}: {up:?}");
            assert!(up[0].abs() < 1e-18 && up[1].abs() < 1e-18);
        }
        // A gondola's loads land on its tips A and B, in model axes.
        let wheel = WheelState {
            omega: Vector3::zeros(),
            alpha: Vector3::zeros(),
            origin_acceleration: Vector3::zeros(),
            gravity: Vector3::zeros(),
        };
        let mut hinges = vec![HingeLoads::default(); 4];
        hinges[1].force_a_n = Vector3::new(0.0, 0.0, -30.0);
        hinges[1].force_b_n = Vector3::new(0.0, 0.0, -70.0);
        let l = i.loads(&wheel, &hinges);
        assert_eq!(l.tip_forces_n[3].z, -30.0);
        assert_eq!(l.tip_forces_n[0].z, -70.0);
    }

    #[test]
    fn frame_inertia_loads_have_their_closed_forms() {
        let f = toy_frame(4);
        // Gravity (a - g = +g z): the frame sags by M g / K.
        let mut loads = FrameLoads::zero(4);
        loads.origin_acceleration_minus_g_m_s2 = Vector3::new(0.0, 0.0, 9.81);
        for u in f.deflection(&loads) {
            assert!((u[2] + M * 9.81 / K).abs() < 1e-18);
        }
        // Angular acceleration about z: tip 0 at (2, 0, 0) is pushed back along -y.
        let mut loads = FrameLoads::zero(4);
        loads.angular_acceleration_rad_s2 = Vector3::new(0.0, 0.0, 1.0);
        let u = f.deflection(&loads);
        assert!((u[0][1] + 2.0 * M / K).abs() < 1e-18 && u[0][0].abs() < 1e-18);
        // Spin about z: centrifugal load outwards, M omega^2 r.
        let mut loads = FrameLoads::zero(4);
        loads.angular_velocity_rad_s = Vector3::new(0.0, 0.0, 1.5);
        let u = f.deflection(&loads);
        assert!((u[1][1] - M * 2.25 * 2.0 / K).abs() < 1e-15 * M / K);
        assert!(u[1][0].abs() < 1e-18 && u[1][2].abs() < 1e-18);
    }

    #[test]
    fn bad_reduced_models_are_refused_with_the_file_name() {
        let e = SupportedFrame::new(&toy(4, 0.0), &[], &toy_params(5), "toy.json").unwrap_err();
        assert!(e.to_string().contains("toy.json") && e.to_string().contains("5 gondolas"));
        assert_eq!(e.exit_code(), 2);
        let e = SupportedFrame::new(&toy(4, 0.3), &[], &toy_params(4), "toy.json")
            .unwrap_err()
            .to_string();
        assert!(e.contains("plane z = 0"), "{e}");
        // Lengths in mm: the hinge lines are a thousand times the ride's radius.
        let e = SupportedFrame::new(
            &toy(4, 0.0),
            &[],
            &RideParameters {
                r_m: 1.414e-3,
                gondola_count: 4,
                ..RideParameters::default()
            },
            "toy.json",
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("units"), "{e}");
        // A non-symmetric or indefinite matrix, an old file without inertia.
        let mut red = toy(4, 0.0);
        red.stiffness[(0, 1)] = 10.0;
        let e = SupportedFrame::new(&red, &[], &toy_params(4), "toy.json")
            .unwrap_err()
            .to_string();
        assert!(e.contains("not symmetric"), "{e}");
        let mut red = toy(4, 0.0);
        red.stiffness[(2, 2)] = -K;
        let e = SupportedFrame::new(&red, &[], &toy_params(4), "toy.json")
            .unwrap_err()
            .to_string();
        assert!(e.contains("indefinite"), "{e}");
        let mut red = toy(4, 0.0);
        red.mass[(2, 2)] = 0.0;
        let e = SupportedFrame::new(&red, &[], &toy_params(4), "toy.json")
            .unwrap_err()
            .to_string();
        assert!(e.contains("mass matrix"), "{e}");
        let mut red = toy(4, 0.0);
        red.inertia = None;
        let e = SupportedFrame::new(&red, &[], &toy_params(4), "toy.json")
            .unwrap_err()
            .to_string();
        assert!(e.contains("re-run") && e.contains("toy.json"), "{e}");
    }
}
