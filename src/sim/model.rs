//! The seam between ride models and the rest of the simulator.
//!
//! A [`RideModel`] owns a state vector for all gondolas (and, for a flexible model, the frame's
//! elastic coordinates), gives its time derivative for a prescribed motion of the arm and wheel,
//! and reports per gondola the swing angle, its rates and the passenger g-force. The ride
//! sequence, the integrators, the sampling, the extremes and the plots only talk to this trait,
//! so the rigid and flexible multibody models plug into the same pipeline as the analytical
//! point-mass model ([`super::point_mass::PointMassGondolas`]).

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

/// A model of the gondolas (and possibly the frame) driven by the prescribed ride motion.
pub trait RideModel {
    /// Short description for reports.
    fn name(&self) -> String;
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
}
