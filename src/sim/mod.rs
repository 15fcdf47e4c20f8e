//! Ride simulation: the ride sequence, gondola swing (instantaneous equilibrium and the full
//! equation of motion), and passenger g-forces.
//!
//! This is the paper's analytical model (Roubos & Schilder, "Flexible multibody dynamics of the
//! Enterprise amusement ride", sections 2, 3, 7 and appendix A) with the corrections of
//! `ERRATA.md`, built so that the rigid and flexible multibody models can plug in later:
//!
//! - [`sequence`]: the prescribed lift psi(t) and spin phi(t) as data, evaluated exactly;
//! - [`params`]: ride dimensions, masses, operating point, passenger point, hinge damping;
//! - [`kinematics`]: rotation matrices (eq. 3), positions (eq. 4), velocities and accelerations
//!   along the chain of frames, and the passenger g-force in frame P (eq. 12);
//! - [`closed_form`]: the corrected eq. (7) and ERRATA's closed-form g-forces, for checking;
//! - [`equilibrium`]: instantaneous equilibrium (eq. 9), natural frequency (eq. 11) and
//!   equilibrium g-force (eq. 13), with robust root isolation ([`roots`]);
//! - [`model`]: the [`RideModel`] seam; [`point_mass`]: the analytical model behind it;
//! - [`ode`], [`embedded`], [`dopri5`], [`dop853`], [`rk4`]: the integrators and dense output;
//! - [`frame_deflection`]: quasi-static frame deflection from a reduced model of the frame;
//! - [`ride`]: integration through the sequence (restarting at every discontinuity) and
//!   sampling; [`extremes`]: extremes over the ride and over the upright phase.

pub mod closed_form;
pub mod compare;
pub mod dop853;
mod dop853_tableau;
pub mod dopri5;
pub mod embedded;
pub mod equilibrium;
pub mod extremes;
pub mod flexible;
pub mod frame_deflection;
pub mod frame_interface;
pub mod frame_metrics;
pub mod frame_modes;
pub mod gondola;
pub mod hinge;
pub mod kinematics;
pub mod model;
pub mod ode;
pub mod params;
pub mod point_mass;
pub mod ride;
pub mod rigid;
pub mod rk4;
pub mod roots;
pub mod run;
pub mod sequence;
pub mod supported_frame;
#[cfg(test)]
pub(crate) mod test_support;

pub use equilibrium::{EquilibriumModel, EquilibriumState};
pub use model::{FrameSample, GondolaOutput, HingeLoads, ModelKind, RideModel};
pub use params::RideParameters;
pub use point_mass::{EquationForm, PointMassGondolas};
pub use run::{
    AdaptiveMethod, FrameRequest, IntegratorChoice, ModelRun, RideOutcome, RideRequest,
    simulate_ride,
};
pub use sequence::{Drive, RideSequence};
