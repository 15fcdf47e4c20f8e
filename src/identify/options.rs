//! Everything that controls an identification ([`IdentifyOptions`]), with the defaults and
//! the reasons for them.

use serde::Serialize;

use crate::signal::hammer::HammerOptions;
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

impl Excitation {
    /// The kind of test: as given, or for [`Excitation::Auto`] an impulse when the record is a
    /// free decay (`free_decay`), else ambient.
    pub fn resolve(self, free_decay: bool) -> Self {
        match self {
            Self::Auto if free_decay => Self::Impulse,
            Self::Auto => Self::Ambient,
            e => e,
        }
    }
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
    /// A paired cluster whose frequency disagrees (beyond `frequency_rel`) and whose shape
    /// has a MAC below this with the FDD singular vector is another pole: the FDD numbers
    /// are reported (seen once in 136 randomised records: MAC 0.86, SSI 1.27 % off the
    /// true frequency, FDD 0.15 %; every other paired cluster had 0.94 or more).
    pub shape_mac: f64,
}

impl Default for Agreement {
    fn default() -> Self {
        Self {
            frequency_rel: 0.01,
            damping_rel: 0.5,
            pairing_rel: 0.05,
            shape_mac: 0.9,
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
    /// The looser rule for a cluster inside the FDD peak of a mode with the same sensor
    /// shape.
    pub shared_peak: SharedPeakRule,
    /// The looser rule for a cluster whose shape is orthogonal to its reported neighbours.
    pub distinct_shape: DistinctShapeRule,
}

/// When a stable SSI cluster that no FDD peak claims is reported because it shares the FDD
/// peak of a neighbouring mode (`shares_fdd_peak`): with identical sensor shapes (the two
/// n = 2 modes seen by four sensors 90 deg apart) the first singular value holds both modes
/// in one bell, the weaker as a shoulder that no peak rule can pick, and SSI's time shifts
/// separate them. Such a cluster is reported when its SSI shape matches the FDD singular
/// vector of a reported mode within `max_distance_rel` (MAC at least `min_mac`) and the
/// cluster is stable: a pole at `min_fraction_of_orders` of the orders or more, frequency
/// spread over the orders below `max_frequency_spread_rel`, damping spread below
/// `max_damping_spread_rel` of the damping, MPC at least `min_mpc`, damping positive under
/// [`SsiOnlyRule::max_damping`], and at least `min_distance_lines` from every reported mode
/// of the same shape. Measured on the randomised records of [`crate::synth::random`]: on seeds
/// 101-164 it reports 8 clusters, 7 of them the missed pair mode (5 within 0.5 %, 2 at
/// 1.4-1.5 %) and one no mode; on seeds 1-64, 5 clusters, 3 of them pair modes; on 201-208
/// none. No record gets more than one spurious mode in 1-6 Hz from it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SharedPeakRule {
    /// Least MAC between the cluster's SSI shape and the FDD singular vector.
    pub min_mac: f64,
    /// Largest relative frequency distance to that FDD mode.
    pub max_distance_rel: f64,
    /// Least distance in spectral lines to every reported mode of the same shape: within
    /// the Hann main lobe (two lines either side) a second cluster of the same shape is that
    /// mode's own pole split by noise.
    pub min_distance_lines: f64,
    /// Least fraction of the model orders with a stable pole.
    pub min_fraction_of_orders: f64,
    /// Largest standard deviation of the frequency over the orders, relative.
    pub max_frequency_spread_rel: f64,
    /// Largest standard deviation of the damping over the orders, relative to the damping.
    pub max_damping_spread_rel: f64,
    /// Least MPC of the SSI shape.
    pub min_mpc: f64,
}

impl Default for SharedPeakRule {
    fn default() -> Self {
        Self {
            min_mac: 0.95,
            max_distance_rel: 0.15,
            min_distance_lines: 3.0,
            min_fraction_of_orders: 0.25,
            max_frequency_spread_rel: 0.005,
            max_damping_spread_rel: 0.5,
            min_mpc: 0.95,
        }
    }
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
            shared_peak: SharedPeakRule::default(),
            distinct_shape: DistinctShapeRule::default(),
        }
    }
}

/// When a stable SSI cluster that no FDD peak claims is reported because its sensor shape is
/// orthogonal to every reported mode near it (`distinct_shape`): a weak mode beside a strong
/// one of another shape (the weaker n = 1 mode of a split pair, excited by a jump near its
/// node line) is under the strong mode's tail in the first singular value, too small a bump
/// for the peak rule, while SSI-cov's state space separates it by its shape. Such a cluster is
/// reported when it is as stable as [`SharedPeakRule`] asks (a pole in a quarter of the
/// orders, frequency spread under 0.5 %, damping spread under half the damping), its shape is
/// a standing mode (MPC at least `min_mpc`), and its MAC with every reported mode within a
/// factor `neighbour_ratio` in frequency, of which there is at least one, is under `max_mac`.
/// Measured on the randomised records of [`crate::synth::random`] (seeds 1-64, 101-164,
/// 201-264, 301-364; 83 clusters in `ssi_unmatched`): it reports the 4 clusters that were
/// missed n = 1 modes (errors +0.28, -0.70, -0.76 and -2.9 %) and none of the other 79; the
/// two closest of those have MPC 0.48 and 0.65. On seeds it was not tuned on (401-464,
/// 501-564, 601-664; 768 modes): one more mode within 0.5 % and within 1 %, no spurious one.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DistinctShapeRule {
    /// Largest MAC with a reported neighbour.
    pub max_mac: f64,
    /// Neighbours are the reported modes within this factor in frequency (either way).
    pub neighbour_ratio: f64,
    /// Least MPC of the SSI shape.
    pub min_mpc: f64,
}

impl Default for DistinctShapeRule {
    fn default() -> Self {
        Self {
            max_mac: 0.2,
            neighbour_ratio: 1.5,
            min_mpc: 0.99,
        }
    }
}

/// When an automatically picked FDD peak that SSI-cov does not confirm (no stable cluster
/// within [`Agreement::pairing_rel`]) is still reported as a mode (flag `no_ssi_match`);
/// otherwise it is listed in `fdd_candidates`. A mode dominates the spectral matrix at its
/// peak and stands out of its surroundings; noise ripples and the shoulders of a
/// neighbour's bell do neither. The peak must have
/// - a topographic prominence of at least `min_prominence_decades` (the automatic peak
///   rule asks 0.3),
/// - a first singular value at least `min_dominance_decades` above the second (with two or
///   more responses: the spectral matrix is near rank one there),
/// - a first singular vector that stays the same one line either side (MAC at least
///   `min_neighbour_mac`).
///
/// Measured (prominence / dominance in decades): the 10 FDD-only peaks of the 20-minute
/// shear-frame record and the 4 of the guyed-mast record, none of them a mode of the
/// reference solutions, have 0.30-0.68 / 0.76-2.31 and 0.30-0.45 / 1.07-1.78, and none
/// passes both bounds; the FDD-only peaks that are modes in 136 randomised records
/// (seeds 1-64, 101-164, 201-208 of [`crate::synth::random`]: the 0.5 Hz gondola swing,
/// and two second modes of an identical-shape pair) have 0.56-2.50 / 1.60-2.73. Peaks
/// picked on request (`--modes`, `--freqs`) are always reported.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FddOnlyRule {
    /// Least prominence of the peak, decades of the first singular value.
    pub min_prominence_decades: f64,
    /// Least `log10(s1 / s2)` at the peak.
    pub min_dominance_decades: f64,
    /// Least MAC of the first singular vector with its neighbours one line away.
    pub min_neighbour_mac: f64,
}

impl Default for FddOnlyRule {
    fn default() -> Self {
        Self {
            min_prominence_decades: 0.5,
            min_dominance_decades: 1.5,
            min_neighbour_mac: 0.9,
        }
    }
}

/// Everything that controls an identification.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct IdentifyOptions {
    /// Reference channel for shapes (default: the first response channel).
    pub reference: Option<String>,
    /// Measured force channel, if any: a hammer test ([`super::hammer`]).
    pub force: Option<String>,
    /// Hit detection and windows of a hammer test (with `force`).
    pub hammer: HammerOptions,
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
    /// When FDD peaks without an SSI cluster are reported.
    pub fdd_only: FddOnlyRule,
    /// The second SSI-cov run for split partners the sensors cannot tell by shape; `None`
    /// skips it.
    pub partner_search: Option<PartnerSearch>,
    /// The free-decay refinement of the reported modes after impulsive events
    /// ([`super::free_decay`]); `None` skips it.
    pub free_decay: Option<super::free_decay::FreeDecayOptions>,
}

/// The second look for the partner of a mode flagged `unresolved_partner`
/// ([`super::partners`]): SSI-cov runs again on the same decimated responses with a larger
/// Hankel matrix, `hankel_rows` rows (block rows `hankel_rows / channels`) instead of at most
/// 240, so that its lags span longer and separate two poles of one sensor shape by frequency
/// alone; a mode of that run within 20 % of the flagged one and at least three spectral
/// lines from every reported mode is reported (`long_lag_ssi`). Its cost falls only on
/// records with such a mode. A larger Hankel matrix for every record was measured and not
/// kept: at 400 rows it found 10 more saddle partners on seeds 401-464 and 501-564 but
/// reported 16 spurious modes instead of 1, and took 1.6 times the CPU of the whole
/// `identify`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PartnerSearch {
    /// Rows of the second run's Hankel matrix (channels x block rows).
    pub hankel_rows: usize,
}

impl Default for PartnerSearch {
    fn default() -> Self {
        Self { hankel_rows: 400 }
    }
}

/// The command's defaults: SSI-cov runs (it gives the reported estimates).
impl Default for IdentifyOptions {
    fn default() -> Self {
        Self {
            reference: None,
            force: None,
            hammer: HammerOptions::default(),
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
            fdd_only: FddOnlyRule::default(),
            partner_search: Some(PartnerSearch::default()),
            free_decay: Some(super::free_decay::FreeDecayOptions::default()),
        }
    }
}

impl IdentifyOptions {
    /// The defaults (SSI enabled), as [`Default`].
    pub fn new() -> Self {
        Self::default()
    }
}
