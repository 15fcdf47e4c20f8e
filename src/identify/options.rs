//! Everything that controls an identification ([`IdentifyOptions`]), with the defaults and
//! the reasons for them.

use serde::Serialize;

use crate::signal::{Detrend, Window};

use super::efdd::EfddOptions;
use super::nodal::NodalOptions;
use super::peaks::{ModeGuide, PeakRule};
use super::ssi_cov::SsiOptions;

/// Modal phase collinearity below which a shape is flagged `complex_shape` (not a standing
/// mode). Measured standing modes of the shipped examples have MPC >= 0.98; the gondola swing
/// in the synthetic record has 0.01.
pub const COMPLEX_SHAPE_MPC: f64 = 0.5;

/// Below this MPC of the band-passed shape, and at or above it for the FDD singular vector, a
/// mode that the band-passed shape cannot classify is classified by the FDD vector.
pub const FDD_FALLBACK_PHASE_MPC: f64 = 0.9;

/// Preprocessing applied to every channel before analysis.
#[derive(Debug, Clone, PartialEq, Default, Serialize)]
pub struct PreprocessOptions {
    /// Mean or linear detrend.
    pub detrend: Detrend,
    /// Zero-phase order-4 Butterworth high-pass at this frequency in Hz.
    pub highpass_hz: Option<f64>,
    /// Anti-aliased decimation factor.
    pub decimate: Option<usize>,
}

/// Welch settings in physical units.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct WelchSettings {
    /// Segment length in s; `None` chooses it from the record
    /// ([`super::spectral::default_segment_len`]).
    pub segment_s: Option<f64>,
    /// Overlap fraction of consecutive segments.
    pub overlap: f64,
    /// Data window.
    pub window: Window,
}

impl Default for WelchSettings {
    fn default() -> Self {
        Self {
            segment_s: None,
            overlap: 0.5,
            window: Window::Hann,
        }
    }
}

/// What kind of test the record is; it decides how damping is estimated.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Excitation {
    /// Decide from the record (see [`super::pipeline::is_free_decay`]).
    #[default]
    Auto,
    /// A free decay after an impulse (a jump, a hammer hit): eFDD uses the whole-record
    /// spectrum.
    Impulse,
    /// Stationary random response: eFDD uses the Welch spectrum with its lag window divided
    /// out.
    Ambient,
}

impl std::str::FromStr for Excitation {
    type Err = String;

    fn from_str(s: &str) -> std::result::Result<Self, Self::Err> {
        match s.to_ascii_lowercase().as_str() {
            "auto" => Ok(Self::Auto),
            "impulse" | "impact" | "free-decay" => Ok(Self::Impulse),
            "ambient" | "random" => Ok(Self::Ambient),
            other => Err(format!(
                "unknown excitation `{other}`; expected auto, impulse or ambient"
            )),
        }
    }
}

/// When FDD and SSI count as disagreeing, and how they are paired.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Agreement {
    /// Largest relative frequency difference.
    pub frequency_rel: f64,
    /// Largest relative damping difference.
    pub damping_rel: f64,
    /// Largest relative frequency distance for pairing an SSI cluster with an FDD mode.
    pub pairing_rel: f64,
}

impl Default for Agreement {
    fn default() -> Self {
        Self {
            frequency_rel: 0.01,
            damping_rel: 0.5,
            pairing_rel: 0.05,
        }
    }
}

/// When a stable SSI cluster that no FDD peak claims is reported as a mode (`ssi_only`):
/// positive damping below `max_damping`, a standing shape (MPC at least `min_mpc`), and
/// either a stable pole at `min_fraction_of_orders` of the model orders or more, or at
/// `early_fraction_of_orders` of them with the first pole in the lowest
/// `early_first_order_fraction` of the orders and a first-order frequency standard deviation
/// below `early_max_frequency_std_rel`. On 64 randomised Enterprise-like records (seeds 1-64
/// of [`crate::synth::random`]) this kept 47 of the 59 clusters that were modes FDD had not
/// picked and none of the 25 that were not.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SsiOnlyRule {
    /// Fraction of the model orders with a stable pole that suffices alone.
    pub min_fraction_of_orders: f64,
    /// Least fraction of the orders for an early, certain cluster.
    pub early_fraction_of_orders: f64,
    /// "Early": the first pole within this fraction of the highest order.
    pub early_first_order_fraction: f64,
    /// "Certain": first-order frequency standard deviation below this fraction of it.
    pub early_max_frequency_std_rel: f64,
    /// Largest damping ratio.
    pub max_damping: f64,
    /// Least MPC of the SSI shape (a standing mode).
    pub min_mpc: f64,
    /// A cluster closer than this (relative) to an already reported mode is that mode split
    /// over the model orders, not a mode of its own (SSI's own clustering tolerance is 1 %;
    /// the closest distinct modes of the randomised suite are 5 % apart).
    pub min_separation_rel: f64,
}

impl Default for SsiOnlyRule {
    fn default() -> Self {
        Self {
            min_fraction_of_orders: 0.5,
            early_fraction_of_orders: 0.25,
            early_first_order_fraction: 0.25,
            early_max_frequency_std_rel: 0.01,
            max_damping: 0.1,
            min_mpc: 0.5,
            min_separation_rel: 0.01,
        }
    }
}

/// Everything that controls an identification.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct IdentifyOptions {
    /// Reference channel for shapes (default: the first response channel).
    pub reference: Option<String>,
    /// Measured force channel, if any.
    pub force: Option<String>,
    /// Impulse or ambient test.
    pub excitation: Excitation,
    /// Preprocessing.
    pub preprocess: PreprocessOptions,
    /// Frequency band of interest in Hz; default from 2 lines above DC to 0.8 x Nyquist.
    pub band_hz: Option<(f64, f64)>,
    /// Welch settings.
    pub welch: WelchSettings,
    /// Peak picking guidance.
    pub guide: ModeGuide,
    /// Peak picking thresholds.
    pub peak_rule: PeakRule,
    /// Enhanced FDD options.
    pub efdd: EfddOptions,
    /// SSI-cov options; `None` skips SSI.
    pub ssi: Option<SsiOptions>,
    /// Nodal-diameter options.
    pub nodal: NodalOptions,
    /// FDD / SSI agreement tolerances.
    pub agreement: Agreement,
    /// When SSI-only clusters are reported.
    pub ssi_only: SsiOnlyRule,
}

/// The command's defaults: SSI-cov runs (it gives the reported estimates).
impl Default for IdentifyOptions {
    fn default() -> Self {
        Self {
            reference: None,
            force: None,
            excitation: Excitation::default(),
            preprocess: PreprocessOptions::default(),
            band_hz: None,
            welch: WelchSettings::default(),
            guide: ModeGuide::default(),
            peak_rule: PeakRule::default(),
            efdd: EfddOptions::default(),
            ssi: Some(SsiOptions::default()),
            nodal: NodalOptions::default(),
            agreement: Agreement::default(),
            ssi_only: SsiOnlyRule::default(),
        }
    }
}

impl IdentifyOptions {
    /// The defaults (SSI enabled), as [`Default`].
    pub fn new() -> Self {
        Self::default()
    }
}
