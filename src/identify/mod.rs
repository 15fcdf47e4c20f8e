//! Identification of natural frequencies, damping ratios and mode shapes from measured
//! responses: frequency-domain decomposition (FDD / enhanced FDD), covariance-driven stochastic
//! subspace identification (SSI-cov) with first-order uncertainty, and the phase-based mode
//! shapes of the paper.
//!
//! [`identify`] runs the whole analysis on a [`Recording`](crate::ingest::Recording)
//! ([`pipeline`]): input checks ([`checks`]), Welch spectra and peaks ([`spectral`]), eFDD
//! damping ([`efdd`]) and phase-based shapes ([`phase_shapes`]) per peak ([`fdd_stage`]),
//! SSI-cov ([`ssi_cov()`], [`ssi_uncertainty`], [`ssi_stage`]) and one reported estimate per
//! mode ([`merge`]); with a sensor layout, nodal diameters ([`nodal`]) and the split pairs
//! the layout cannot tell apart by shape ([`partners`]).
//! [`identify_file_streaming`] does the same for records too large for memory, in two passes
//! over the file with bounded memory ([`streaming`]). [`run_identify`] is the command's one
//! call ([`request`]: reading CSV or Universal Files, channel units). [`flags`] explains every
//! remark a mode can carry.

pub mod checks;
pub mod decay_partner;
pub mod efdd;
pub mod energy_profile;
pub mod fdd;
pub mod fdd_stage;
pub mod flags;
pub mod free_decay;
pub mod hammer;
pub mod hermitian;
pub mod mac;
pub mod merge;
pub mod nodal;
pub mod options;
pub mod partners;
pub mod peaks;
pub mod phase_shapes;
pub mod pipeline;
pub mod request;
pub mod result;
pub mod spectral;
pub mod ssi_cov;
pub mod ssi_stage;
pub mod ssi_uncertainty;
pub mod state_eigen;
pub mod streaming;

pub use checks::InputReport;
pub use decay_partner::DecayPartnerOptions;
pub use efdd::{DampingEstimate, DampingMethod, EfddOptions};
pub use fdd::{SingularValueSpectrum, singular_value_spectrum};
pub use flags::ModeFlag;
pub use free_decay::{FreeDecayEstimate, FreeDecayOptions, FreeDecaySummary, PartnerTest};
pub use hammer::{FrfKind, FrfMode, HammerAnalysis, HitReport, hammer_analysis};
pub use mac::{mac, mpc};
pub use nodal::{NodalClassification, NodalOptions, classify_nodal_diameter};
pub use options::{
    Agreement, DistinctShapeRule, Excitation, FddOnlyRule, IdentifyOptions, PartnerSearch,
    PreprocessOptions, SharedPeakRule, SsiOnlyRule, WelchSettings,
};
pub use peaks::{ModeGuide, Peak, PeakRule, pick_peaks};
pub use phase_shapes::{PhaseRelation, PhaseShape, phase_shape};
pub use pipeline::{identify, is_free_decay};
pub use request::{IdentifyOutcome, IdentifyRequest, InputFormat, StreamMode, run_identify};
pub use result::{
    AnalysedSignals, Estimator, FddCandidate, FddEstimate, FrfAtMode, IdentifiedMode,
    IdentifyResult, ShapeComponent, ShapeSource, SsiEstimate,
};
pub use ssi_cov::{Pole, PoleStatus, SsiMode, SsiOptions, SsiResult, ssi_cov};
pub use ssi_uncertainty::PoleUncertainty;
pub use streaming::{
    BufferReport, StreamingReport, identify_file_streaming, identify_stream, should_stream,
};
