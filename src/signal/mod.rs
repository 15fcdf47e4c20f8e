//! Signal processing: detrending, Butterworth filtering (zero-phase), decimation, windows,
//! Welch auto- and cross-spectral densities (in memory and streaming), FRF estimators and
//! correlation functions. Pure functions and accumulators on sample slices; no I/O.
//!
//! Conventions: samples are uniformly spaced at `sample_rate_hz`; spectral densities are
//! one-sided in unit^2/Hz; cross-spectra are `G_ij = E[X_i conj(X_j)]`, so `arg G_ij` is the
//! phase of channel `i` relative to channel `j`.

pub mod butterworth;
pub mod causal;
pub mod correlation;
pub mod decimate;
pub mod detrend;
pub mod differentiate;
pub mod fft_plans;
pub mod frf;
pub mod hammer;
pub mod hankel;
pub mod lag_correlation;
pub mod welch;
pub mod window;

pub use butterworth::{Biquad, FilterBand, SosFilter, butterworth};
pub use causal::{CausalDecimator, CausalFilter};
pub use correlation::{
    CorrelationAccumulator, CorrelationEstimator, CorrelationMatrix, correlation_functions,
};
pub use decimate::{decimate, decimate_many};
pub use detrend::{Detrend, detrend_linear, detrend_mean};
pub use differentiate::differentiate;
pub use frf::{FrfEstimate, frf_estimates};
pub use hankel::{BlockHankel, HankelAccumulator, HankelEstimate, block_hankel};
pub use lag_correlation::LagCorrelationAccumulator;
pub use welch::{SpectralMatrix, WelchAccumulator, WelchOptions, welch_csd};
pub use window::Window;
