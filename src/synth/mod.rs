//! Synthetic example data: Enterprise-like impulse tests generated from a known modal model,
//! so that an identification can be checked against the parameters that made the data.
//! Everything this module makes is synthetic and is labelled so (see [`sidecar`]).
//!
//! There is no public recording of the Enterprise. The paper's appendix C describes the test:
//! four accelerometers on four booms, "evenly spaced", near the gondola interface points; one
//! person jumping on another boom; 128 Hz for about 60 s; peaks at 1.6, 2.2, 4.0 and 4.35 Hz,
//! the first pair "half up, half down" (one nodal diameter, lowered from the FE model's 4.44 Hz
//! by the main beam's flexibility), the second pair saddle-shaped (two nodal diameters).
//! [`ImpulseTest::enterprise`] reproduces that setting; every parameter can be changed.
//!
//! The pipeline:
//! - [`mode`]: modes with frequency, damping, modal mass and a `cos(n (theta - theta_0))`
//!   shape around the wheel (or torsion);
//! - [`force`]: what a jump puts on the boom (countermovement jump, half-sine, piecewise
//!   linear);
//! - [`sdof`]: the exact response of each modal oscillator to that force (closed form, no time
//!   step);
//! - [`impulse_test`]: sensors, jumps, gondola swing, noise, offsets: [`ImpulseTest`] and its
//!   generator returning an [`crate::ingest::Recording`];
//! - [`prng`]: the documented, platform-independent random numbers (SplitMix64, xoshiro256++,
//!   Box-Muller);
//! - [`csv`], [`config`], [`sidecar`], [`spec`]: CSV text, TOML/JSON parameter files, the
//!   parameter sidecar that labels each data file, and the CLI's compact specs.

pub mod config;
pub mod csv;
pub mod force;
pub mod hammer_chain;
pub mod impulse_test;
pub mod mode;
pub mod prng;
pub mod random;
pub mod sdof;
pub mod sidecar;
pub mod spec;

pub use force::ForceShape;
pub use impulse_test::{
    AmbientExcitation, ExpectedMode, ExpectedShapeEntry, ForceDirection, GondolaSwing, ImpulseTest,
    Jump, SignalComponents, SynthSensor,
};
pub use mode::{Mode, ModeKind};
pub use sidecar::Sidecar;

/// Gravitational acceleration used for body weight and the gondola pendulum, m/s^2 (the
/// paper's value; with it the gondolas' 0.994 m pendulum length gives 0.49999 Hz).
pub const GRAVITY_M_S2: f64 = 9.81;

/// Hinge to centre of mass of an Enterprise gondola, m: `L = g / (2 pi 0.5 Hz)^2` (see the
/// paper's errata).
pub const GONDOLA_PENDULUM_LENGTH_M: f64 = 0.994;
