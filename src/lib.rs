//! # enterprise-modal
//!
//! Experimental modal analysis and finite-element model updating of amusement-ride
//! structures, starting with the Huss "Enterprise".
//!
//! The modules follow the pipeline; a module uses those before it, never those after it:
//!
//! 1. [`ingest`]: accelerometer CSVs and sensor layouts into validated recordings;
//! 2. [`signal`]: detrending, filtering, Welch spectra;
//! 3. [`identify`]: natural frequencies, damping and mode shapes (FDD, SSI-cov, phase-based);
//! 4. [`synth`]: synthetic impulse tests with known modes, for examples and tests;
//! 5. [`fe`]: the finite-element model and the Enterprise wheel-frame generator;
//! 6. [`eigen`]: sparse factorisation, shift-invert Lanczos, static solves;
//! 7. [`update`]: model updating against measured modes;
//! 8. [`reduce`]: load-dependent Ritz, Craig-Bampton and Guyan reduction and export;
//! 9. [`sim`]: the ride simulator;
//! 10. [`report`]: SVG figures and JSON/CSV results.
//!
//! [`error`] holds the error type shared by all of them, [`files`] the bounded reading of
//! input files and the record of what a command run read and wrote.

#![warn(missing_docs)]

pub mod eigen;
pub mod error;
pub mod fe;
pub mod files;
pub mod identify;
pub mod ingest;
pub mod reduce;
pub mod report;
pub mod signal;
pub mod sim;
pub mod synth;
pub mod update;

pub use error::{Error, Result};
