//! Identification of natural frequencies, damping ratios and mode shapes from measured
//! responses: frequency-domain decomposition (FDD / enhanced FDD), covariance-driven stochastic
//! subspace identification (SSI-cov), and the phase-based mode shapes of the paper.
//!
//! [`identify`] runs the whole analysis on a [`Recording`](crate::ingest::Recording):
//! preprocessing ([`pipeline`]), Welch spectra, FDD peak picking ([`peaks`]), eFDD damping
//! ([`efdd`]), SSI-cov ([`ssi_cov`]) side by side with FDD, phase-based shapes
//! ([`phase_shapes`]) and, with a sensor layout, nodal diameters ([`nodal`]).
//! [`identify_file_streaming`] does the same for records too large for memory, in two passes
//! over the file with bounded memory ([`streaming`]).

pub mod efdd;
pub mod energy_profile;
pub mod fdd;
pub mod hermitian;
pub mod mac;
pub mod nodal;
pub mod peaks;
pub mod phase_shapes;
pub mod pipeline;
pub mod ssi_cov;
pub mod streaming;

pub use efdd::{DampingEstimate, DampingMethod, EfddOptions};
pub use fdd::{SingularValueSpectrum, singular_value_spectrum};
pub use mac::{mac, mpc};
pub use nodal::{NodalClassification, NodalOptions, classify_nodal_diameter};
pub use peaks::{ModeGuide, Peak, PeakRule, pick_peaks};
pub use phase_shapes::{PhaseRelation, PhaseShape, phase_shape};
pub use pipeline::{
    Agreement, Excitation, IdentifiedMode, IdentifyOptions, IdentifyResult, PreprocessOptions,
    ShapeComponent, SsiComparison, WelchSettings, identify,
};
pub use ssi_cov::{Pole, PoleStatus, SsiMode, SsiOptions, SsiResult, ssi_cov};
pub use streaming::{
    BufferReport, StreamingReport, identify_file_streaming, identify_stream, should_stream,
};
