//! The seam between ride models and the rest of the simulator.
//!
//! A [`RideModel`] owns a state vector for all gondolas (and, for a flexible model, the frame's
//! elastic coordinates), gives its time derivative for a prescribed motion of the arm and wheel,
//! and reports per gondola the swing angle, its rates and the passenger g-force, the loads the
//! gondolas put on the frame and, for a model that carries the frame, its deflection. The ride
//! sequence, the integrators, the sampling, the extremes and the plots only talk to this trait,
//! so the analytical point-mass model ([`super::point_mass::PointMassGondolas`]), the rigid
//! multibody model ([`super::rigid::RigidGondolas`]) and the flexible one
//! ([`super::flexible::FlexibleRide`]) run through the same pipeline.

use nalgebra::Vector3;
use serde::Serialize;

use super::sequence::Drive;
use crate::error::Result;

/// What a model reports for one gondola at one instant.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct GondolaOutput {
    /// Swing angle theta, rad.
    pub theta_rad: f64,
    /// Swing rate, rad/s.
    pub theta_dot_rad_s: f64,
    /// Swing acceleration, rad/s^2.
    pub theta_ddot_rad_s2: f64,
    /// Passenger g-force (Gx forward, Gy left, Gz up), dimensionless (divided by g).
    pub g_force: [f64; 3],
}

/// The loads of one gondola on the frame, wheel-frame (frame 2) components.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct HingeLoads {
    /// Force on the tip A the gondola hangs from (the spherical joint), N.
    pub force_a_n: Vector3<f64>,
    /// Force on tip B (the telescopic joint), N.
    pub force_b_n: Vector3<f64>,
    /// Torque of the hinge damper on the frame, N m (taken half by each tip).
    pub torque_n_m: Vector3<f64>,
}

/// The frame's deflection at the interface points at one instant, reduced-model axes, m.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct FrameSample {
    /// The deflection.
    pub displacement_m: Vec<[f64; 3]>,
    /// Its quasi-static part: the static response to the instantaneous loads (equal to
    /// `displacement_m` for a model without frame dynamics).
    pub quasi_static_m: Vec<[f64; 3]>,
}

/// The three levels of the paper.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ModelKind {
    /// Point-mass gondolas on a rigid frame (corrected eq. 7).
    Analytical,
    /// Rigid gondolas on their two hinge points, rigid frame.
    Rigid,
    /// Rigid gondolas on the flexible frame of a reduced model.
    Flexible,
}

impl ModelKind {
    /// `analytical`, `rigid` or `flexible`.
    pub fn name(self) -> &'static str {
        match self {
            Self::Analytical => "analytical",
            Self::Rigid => "rigid",
            Self::Flexible => "flexible",
        }
    }
}

/// A model of the gondolas (and possibly the frame) driven by the prescribed ride motion.
pub trait RideModel {
    /// Short description for reports.
    fn name(&self) -> String;
    /// Which level of the paper the model is.
    fn kind(&self) -> ModelKind;
    /// Number of gondolas.
    fn gondola_count(&self) -> usize;
    /// Length of the state vector.
    fn state_len(&self) -> usize;
    /// The state at the start of the ride, for the prescribed motion `drive` at t = 0.
    fn initial_state(&self, drive: &Drive) -> Result<Vec<f64>>;
    /// Writes d state / dt into `out` for the prescribed motion `drive`.
    fn derivative(&self, drive: &Drive, state: &[f64], out: &mut [f64]);
    /// Writes each gondola's outputs into `out` (length [`Self::gondola_count`]).
    fn outputs(&self, drive: &Drive, state: &[f64], out: &mut [GondolaOutput]);
    /// The outputs of gondola `k` alone (the default computes all and picks one; models
    /// override it when one gondola is cheaper).
    fn output_of(&self, drive: &Drive, state: &[f64], k: usize) -> GondolaOutput {
        let mut out = vec![GondolaOutput::default(); self.gondola_count()];
        self.outputs(drive, state, &mut out);
        out[k]
    }
    /// Writes the loads of each gondola on the frame into `out` (length
    /// [`Self::gondola_count`]).
    fn hinge_loads(&self, drive: &Drive, state: &[f64], out: &mut [HingeLoads]);
    /// The frame's deflection, for a model that carries the frame (`None` otherwise).
    fn frame_output(&self, _drive: &Drive, _state: &[f64]) -> Option<FrameSample> {
        None
    }
    /// The outputs (into `out`) and the frame's deflection at one instant: what sampling asks
    /// for. The default calls [`Self::outputs`] and [`Self::frame_output`]; a model that solves
    /// both together overrides it.
    fn sample(
        &self,
        drive: &Drive,
        state: &[f64],
        out: &mut [GondolaOutput],
    ) -> Option<FrameSample> {
        self.outputs(drive, state, out);
        self.frame_output(drive, state)
    }
    /// A bound on the fastest rate (rad/s) of the model's own motion when the wheel spins at
    /// up to `spin_rate_rad_s`: the swing frequency, hinge damping rates, the frame's highest
    /// mode kept. A fixed-step integrator must resolve it.
    fn fastest_rate_rad_s(&self, spin_rate_rad_s: f64) -> f64;
}
