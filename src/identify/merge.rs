//! Step 7: one reported estimate per mode. FDD modes and SSI-cov clusters are paired
//! (closest first, one to one, within [`Agreement::pairing_rel`]); the reported frequency and
//! damping are SSI's where a cluster exists (the SSI-cov cluster median is the better
//! estimate: it is not limited by the Welch line spacing nor biased by the window), FDD's
//! otherwise, and the estimator is named. Stable clusters that no FDD peak claims are
//! reported as `ssi_only` modes when they pass [`SsiOnlyRule`] (enough orders, positive
//! damping under a bound, a standing shape), with the SSI mode vector as their shape, and
//! so are stable clusters inside the FDD peak of a mode with the same sensor shape
//! ([`super::options::SharedPeakRule`], flag `shares_fdd_peak`). FDD peaks without a cluster
//! are reported (`no_ssi_match`) only when they pass [`super::options::FddOnlyRule`]; the
//! others are listed as `fdd_candidates`. A paired cluster that disagrees in frequency and
//! has another shape ([`Agreement::shape_mac`]) leaves the FDD numbers reported.
//! Two reported modes within four spectral lines, or with the same sensor shape (MAC > 0.9)
//! and within 20 % in frequency, are both flagged `close_pair`; SSI-separated modes are
//! never merged. Harmonic components are flagged by the kurtosis of the band-passed signal
//! together with near-zero SSI damping, a steady envelope and presence before the
//! strongest onset (a free decay has a low kurtosis too).

use realfft::num_complex::Complex64;

use crate::error::Result;
use crate::ingest::sensors::SensorLayout;

use super::fdd_stage::{FddMode, ModalStageInput, normalised_channels, physical_phase_shape};
use super::flags::ModeFlag;
use super::mac::{mac, mpc};
use super::nodal::classify_nodal_diameter;
use super::options::{Agreement, COMPLEX_SHAPE_MPC, DistinctShapeRule, SsiOnlyRule};
use super::partners::PARTNER_WINDOW_REL;
use super::peaks::ModeGuide;
use super::phase_shapes::{phase_shape, shape_band};
use super::result::{
    Estimator, FddCandidate, FddEstimate, IdentifiedMode, ShapeComponent, ShapeSource, SsiEstimate,
};
use super::ssi_cov::{SsiMode, SsiResult};

/// Kurtosis below which a component counts as harmonic (a sinusoid has 1.5, Gaussian
/// response 3; a decaying free response more than 3).
pub const HARMONIC_KURTOSIS: f64 = 2.0;

/// SSI damping ratio below which a low-kurtosis component can be harmonic. A sinusoid's
/// pole has the damping of the noise and of its frequency drift only; lightly
/// damped structures reach 0.1-0.3 % (the guyed-mast record: 0.14-0.28 %), and over a
/// record of few envelope correlation times (`1 / (zeta omega)`, 24 s at 0.14 % and
/// 4.8 Hz) their kurtosis estimate scatters down to 1.5-2, so the bound sits below them.
pub const HARMONIC_DAMPING: f64 = 0.001;

/// Largest change of the band-passed envelope (RMS of the first third of the analysed
/// range over the last third, or its inverse) for a harmonic: a sinusoid of constant
/// amplitude has 1, a free decay `exp(2 zeta omega T / 3)`.
pub const HARMONIC_ENVELOPE_RATIO: f64 = 1.5;

/// Smallest level before the strongest onset, relative to after it, for a harmonic.
pub const HARMONIC_PRE_ONSET_LEVEL: f64 = 0.5;

/// Lines within which two modes are a close pair.
pub const CLOSE_PAIR_LINES: f64 = 4.0;

/// The paired FDD modes, the SSI-only modes, the clusters left over and the FDD peaks not
/// reported.
pub(crate) struct Merged {
    pub(crate) modes: Vec<IdentifiedMode>,
    /// What the free-decay refinement did, when it ran ([`super::free_decay`]).
    pub(crate) free_decay: Option<super::free_decay::FreeDecaySummary>,
    pub(crate) unmatched: Vec<SsiMode>,
    pub(crate) fdd_candidates: Vec<FddCandidate>,
}

/// Pairs, reports and flags (see the module docs).
pub(crate) fn merge(
    fdd: Vec<FddMode>,
    ssi: Option<&SsiResult>,
    input: &ModalStageInput<'_>,
    warnings: &mut Vec<String>,
) -> Result<Merged> {
    let options = input.options;
    let clusters: &[SsiMode] = ssi.map_or(&[], |s| s.modes.as_slice());
    let pairs = pair(&fdd, clusters, &options.agreement);
    let mut claimed = vec![false; clusters.len()];
    let mut modes = Vec::with_capacity(fdd.len() + clusters.len());
    let mut fdd_candidates = Vec::new();
    let automatic = matches!(options.guide, ModeGuide::Automatic);
    for (fi, m) in fdd.into_iter().enumerate() {
        let cluster = pairs[fi].map(|ci| {
            claimed[ci] = true;
            &clusters[ci]
        });
        if cluster.is_none()
            && ssi.is_some()
            && automatic
            && let Some(c) = fdd_only_rejection(&m, input)
        {
            warnings.push(format!(
                "FDD peak at {:.4} Hz without a stable SSI-cov mode within {:.0} % is not \
                 reported ({}); listed in fdd_candidates",
                c.frequency_hz,
                100.0 * options.agreement.pairing_rel,
                c.reason
            ));
            fdd_candidates.push(c);
            continue;
        }
        modes.push(fdd_mode_report(m, cluster, ssi.is_some(), input, warnings));
    }
    let mut unmatched = Vec::new();
    let max_order = ssi.and_then(|s| s.orders.last().copied()).unwrap_or(0);
    for (ci, c) in clusters.iter().enumerate() {
        if claimed[ci] {
            continue;
        }
        let verdict = judge_unclaimed(c, &modes, input, max_order);
        if let Some(w) = verdict.warning(c, &options.ssi_only) {
            warnings.push(w);
        }
        match verdict {
            Unclaimed::Twin(_) | Unclaimed::Unclear => unmatched.push(c.clone()),
            Unclaimed::Clear => modes.push(ssi_only_report(c, input)?),
            Unclaimed::SharesFddPeak(_) => {
                let mut m = ssi_only_report(c, input)?;
                m.flags.push(ModeFlag::SharesFddPeak);
                modes.push(m);
            }
            Unclaimed::DistinctShape(_) => {
                let mut m = ssi_only_report(c, input)?;
                m.flags.push(ModeFlag::DistinctShape);
                modes.push(m);
            }
        }
    }
    modes.sort_by(|a, b| a.frequency_hz.total_cmp(&b.frequency_hz));
    let df = input.stage.spectra.resolution_hz();
    flag_close_pairs(&mut modes, df);
    for m in &mut modes {
        flag_harmonic(m, df, warnings);
        flag_coherence(m);
    }
    Ok(Merged {
        modes,
        free_decay: None,
        unmatched,
        fdd_candidates,
    })
}

/// What becomes of a stable SSI cluster that no FDD peak claims.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Unclaimed {
    /// Within [`SsiOnlyRule::min_separation_rel`] of this reported mode: its pole split over
    /// the orders; not reported.
    Twin(f64),
    /// Clear enough to report alone ([`SsiOnlyRule`]).
    Clear,
    /// Inside the FDD peak of this reported mode of the same shape
    /// ([`super::options::SharedPeakRule`]).
    SharesFddPeak(f64),
    /// Orthogonal to every reported neighbour, the nearest at this frequency
    /// ([`DistinctShapeRule`]).
    DistinctShape(f64),
    /// None of these: listed in `ssi_unmatched`.
    Unclear,
}

impl Unclaimed {
    /// The warning that says what was done with cluster `c` (none for a clear one).
    fn warning(self, c: &SsiMode, rule: &SsiOnlyRule) -> Option<String> {
        let f = c.frequency_hz;
        match self {
            Unclaimed::Twin(twin) => Some(format!(
                "SSI-cov has a second stable cluster at {f:.4} Hz within {} % of the mode at \
                 {twin:.4} Hz: the same mode split over the model orders, not reported",
                100.0 * rule.min_separation_rel
            )),
            Unclaimed::Clear => None,
            Unclaimed::SharesFddPeak(host) => Some(format!(
                "SSI-cov separates a mode at {f:.4} Hz from the FDD peak at {host:.4} Hz: same \
                 sensor shape, one bell in the singular values; reported (shares_fdd_peak)"
            )),
            Unclaimed::DistinctShape(neighbour) => Some(format!(
                "SSI-cov finds a mode at {f:.4} Hz whose shape is orthogonal to the mode at \
                 {neighbour:.4} Hz and every other reported neighbour: under that mode's tail \
                 in the singular values; reported (distinct_shape)"
            )),
            Unclaimed::Unclear => Some(format!(
                "SSI-cov finds a stable mode at {f:.3} Hz (damping {:.4}, {} of {} orders) that \
                 FDD did not pick and that is not clear enough to report alone",
                c.damping_ratio, c.poles, c.orders
            )),
        }
    }
}

/// The rules of [`SsiOnlyRule`] in turn, for cluster `c` beside the modes `reported` so far;
/// `max_order` is the highest model order solved. Out-of-band clusters are only twins or
/// unclear.
fn judge_unclaimed(
    c: &SsiMode,
    reported: &[IdentifiedMode],
    input: &ModalStageInput<'_>,
    max_order: usize,
) -> Unclaimed {
    let rule = &input.options.ssi_only;
    let frequencies: Vec<f64> = reported.iter().map(|m| m.frequency_hz).collect();
    if let Some(twin) = split_twin(&frequencies, c.frequency_hz, rule.min_separation_rel) {
        return Unclaimed::Twin(twin);
    }
    let band = input.stage.band;
    if c.frequency_hz < band.0 || c.frequency_hz > band.1 {
        return Unclaimed::Unclear;
    }
    if qualifies(c, rule, max_order) {
        return Unclaimed::Clear;
    }
    let df = input.stage.spectra.resolution_hz();
    if let Some(host) = shared_fdd_peak(c, reported, rule, df) {
        return Unclaimed::SharesFddPeak(host);
    }
    distinct_shape(c, reported, rule).map_or(Unclaimed::Unclear, Unclaimed::DistinctShape)
}

/// For each FDD mode, the index of its SSI cluster (closest pairs first, one to one).
fn pair(fdd: &[FddMode], clusters: &[SsiMode], tol: &Agreement) -> Vec<Option<usize>> {
    let mut candidates: Vec<(f64, usize, usize)> = Vec::new();
    for (fi, m) in fdd.iter().enumerate() {
        let f = m.estimate.frequency_hz;
        for (ci, c) in clusters.iter().enumerate() {
            let d = (c.frequency_hz - f).abs() / f;
            if d <= tol.pairing_rel {
                candidates.push((d, fi, ci));
            }
        }
    }
    candidates.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut out = vec![None; fdd.len()];
    let mut used = vec![false; clusters.len()];
    for (_, fi, ci) in candidates {
        if out[fi].is_none() && !used[ci] {
            out[fi] = Some(ci);
            used[ci] = true;
        }
    }
    out
}

/// The reported frequency closer than `rel` (relative) to `f`, if any: a cluster there is the
/// same mode split over the model orders.
fn split_twin(reported_hz: &[f64], f: f64, rel: f64) -> Option<f64> {
    reported_hz
        .iter()
        .copied()
        .find(|r| (r / f - 1.0).abs() < rel)
}

/// Whether an unclaimed cluster is reported on its own ([`SsiOnlyRule`]); `max_order` is
/// the highest model order solved.
fn qualifies(c: &SsiMode, rule: &SsiOnlyRule, max_order: usize) -> bool {
    let fraction = c.poles as f64 / c.orders.max(1) as f64;
    let early = c.first_order as f64 <= rule.early_first_order_fraction * max_order as f64;
    let certain = c
        .covariance
        .as_ref()
        .is_some_and(|u| u.frequency_std_hz < rule.early_max_frequency_std_rel * c.frequency_hz);
    let clear = fraction >= rule.min_fraction_of_orders
        || (fraction >= rule.early_fraction_of_orders && early && certain);
    clear && c.damping_ratio > 0.0 && c.damping_ratio < rule.max_damping && c.mpc >= rule.min_mpc
}

/// The FDD-only rule ([`super::options::FddOnlyRule`]): `None` when the peak is reported
/// as a mode, else the candidate with the reasons.
fn fdd_only_rejection(m: &FddMode, input: &ModalStageInput<'_>) -> Option<FddCandidate> {
    let rule = &input.options.fdd_only;
    let sv = &input.stage.sv;
    let peak = &m.estimate.peak;
    let k = peak.line;
    let line = &sv.values[k * sv.channels..(k + 1) * sv.channels];
    let dominance = (sv.channels > 1).then(|| (line[0] / line[1].max(1e-300 * line[0])).log10());
    let u = sv.first_vector(k);
    let neighbour_mac = [k.checked_sub(1), (k + 1 < sv.lines()).then_some(k + 1)]
        .into_iter()
        .flatten()
        .map(|j| mac(u, sv.first_vector(j)))
        .fold(1.0, f64::min);
    let mut reasons = Vec::new();
    if peak.prominence_decades < rule.min_prominence_decades {
        reasons.push(format!(
            "prominence {:.2} < {} decades",
            peak.prominence_decades, rule.min_prominence_decades
        ));
    }
    if let Some(d) = dominance.filter(|d| *d < rule.min_dominance_decades) {
        reasons.push(format!(
            "s1 only {d:.2} decades above s2 (< {})",
            rule.min_dominance_decades
        ));
    }
    if neighbour_mac < rule.min_neighbour_mac {
        reasons.push(format!(
            "singular vector MAC {neighbour_mac:.2} with the next lines (< {})",
            rule.min_neighbour_mac
        ));
    }
    (!reasons.is_empty()).then(|| FddCandidate {
        frequency_hz: m.estimate.frequency_hz,
        damping_ratio: m.estimate.damping_ratio,
        height_decades: peak.height_decades,
        prominence_decades: peak.prominence_decades,
        dominance_decades: dominance,
        neighbour_mac,
        reason: reasons.join("; "),
    })
}

/// The frequency of the reported FDD mode whose peak holds cluster `c` too
/// ([`SharedPeakRule`]): the same sensor shape nearby, and a stable, physical cluster.
fn shared_fdd_peak(
    c: &SsiMode,
    reported: &[IdentifiedMode],
    rule: &SsiOnlyRule,
    df: f64,
) -> Option<f64> {
    let p = &rule.shared_peak;
    if !stable_cluster(c, rule, p.min_mpc) {
        return None;
    }
    // The shape each reported mode is compared by: its FDD singular vector, else SSI's.
    let same_shape: Vec<(f64, bool)> = reported
        .iter()
        .filter(|m| {
            let shape = m.fdd.as_ref().map_or(comparison_shape(m), |f| &f.fdd_shape);
            mac(shape, &c.shape) >= p.min_mac
        })
        .map(|m| (m.frequency_hz, m.fdd.is_some()))
        .collect();
    // Within the main lobe of a mode of the same shape: that mode's pole split by noise.
    if same_shape
        .iter()
        .any(|(f, _)| (f - c.frequency_hz).abs() < p.min_distance_lines * df)
    {
        return None;
    }
    same_shape
        .iter()
        .filter(|(f, fdd)| *fdd && (f / c.frequency_hz - 1.0).abs() <= p.max_distance_rel)
        .map(|(f, _)| *f)
        .min_by(|a, b| {
            (a - c.frequency_hz)
                .abs()
                .total_cmp(&(b - c.frequency_hz).abs())
        })
}

/// Whether cluster `c` is as stable as [`SharedPeakRule`] asks (orders, frequency and
/// damping spread), physical (damping positive under [`SsiOnlyRule::max_damping`]) and a
/// standing mode (MPC at least `min_mpc`).
fn stable_cluster(c: &SsiMode, rule: &SsiOnlyRule, min_mpc: f64) -> bool {
    let p = &rule.shared_peak;
    let fraction = c.poles as f64 / c.orders.max(1) as f64;
    fraction >= p.min_fraction_of_orders
        && c.frequency_spread_hz <= p.max_frequency_spread_rel * c.frequency_hz
        && c.damping_ratio > 0.0
        && c.damping_ratio < rule.max_damping
        && c.damping_spread <= p.max_damping_spread_rel * c.damping_ratio
        && c.mpc >= min_mpc
}

/// The frequency of the nearest reported neighbour of cluster `c` when `c` qualifies under
/// [`DistinctShapeRule`]: stable, standing, and orthogonal to every reported neighbour.
fn distinct_shape(c: &SsiMode, reported: &[IdentifiedMode], rule: &SsiOnlyRule) -> Option<f64> {
    if !stable_cluster(c, rule, rule.distinct_shape.min_mpc) {
        return None;
    }
    let shapes: Vec<(f64, &[Complex64])> = reported
        .iter()
        .map(|m| (m.frequency_hz, comparison_shape(m)))
        .collect();
    orthogonal_to_neighbours(c.frequency_hz, &c.shape, &shapes, &rule.distinct_shape)
}

/// The nearest of the `reported` (frequency, shape) pairs within
/// [`DistinctShapeRule::neighbour_ratio`] of `f`, provided there is one and `shape` has a MAC
/// under [`DistinctShapeRule::max_mac`] with each of them.
fn orthogonal_to_neighbours(
    f: f64,
    shape: &[Complex64],
    reported: &[(f64, &[Complex64])],
    rule: &DistinctShapeRule,
) -> Option<f64> {
    let neighbours: Vec<&(f64, &[Complex64])> = reported
        .iter()
        .filter(|(fr, _)| {
            let ratio = fr / f;
            ratio < rule.neighbour_ratio && ratio > 1.0 / rule.neighbour_ratio
        })
        .collect();
    if neighbours
        .iter()
        .any(|(_, s)| mac(shape, s) >= rule.max_mac)
    {
        return None;
    }
    neighbours
        .iter()
        .map(|(fr, _)| *fr)
        .min_by(|a, b| (a - f).abs().total_cmp(&(b - f).abs()))
}

/// An FDD mode with its SSI partner, if any: SSI's numbers reported where they exist.
fn fdd_mode_report(
    m: FddMode,
    cluster: Option<&SsiMode>,
    ssi_ran: bool,
    input: &ModalStageInput<'_>,
    warnings: &mut Vec<String>,
) -> IdentifiedMode {
    let FddMode {
        estimate,
        nodal,
        frf,
        mut flags,
    } = m;
    let tol = &input.options.agreement;
    let ssi = cluster.map(|c| {
        let df = (c.frequency_hz - estimate.frequency_hz) / estimate.frequency_hz;
        let dz = estimate
            .damping_ratio
            .filter(|z| *z > 0.0)
            .map(|z| (c.damping_ratio - z) / z);
        let f_ok = df.abs() <= tol.frequency_rel;
        let z_ok = dz.is_none_or(|d| d.abs() <= tol.damping_rel);
        if !f_ok {
            flags.push(ModeFlag::SsiFrequencyDisagrees);
            warnings.push(format!(
                "mode at {:.3} Hz: FDD gives {:.3} Hz ({:+.1} % from SSI)",
                c.frequency_hz,
                estimate.frequency_hz,
                -100.0 * df / (1.0 + df)
            ));
        }
        if !z_ok {
            flags.push(ModeFlag::SsiDampingDisagrees);
            warnings.push(format!(
                "mode at {:.3} Hz: damping {:.4} (SSI) vs {:.4} (FDD)",
                c.frequency_hz,
                c.damping_ratio,
                estimate.damping_ratio.unwrap_or(f64::NAN)
            ));
        }
        SsiEstimate {
            cluster: c.clone(),
            shape: ShapeComponent::from_complex(input.names, &c.shape, input.reference),
            mac_phase: Some(mac(&c.shape, &estimate.phase.shape)),
            frequency_difference_rel: Some(df),
            damping_difference_rel: dz,
            agrees: Some(f_ok && z_ok),
        }
    });
    if ssi.is_none() && ssi_ran {
        flags.push(ModeFlag::NoSsiMatch);
        warnings.push(format!(
            "mode at {:.3} Hz: SSI-cov has no stable mode within {:.0} %; frequency and damping \
             from FDD",
            estimate.frequency_hz,
            100.0 * tol.pairing_rel
        ));
    }
    // An SSI cluster off by more than the tolerance whose shape is not the FDD singular
    // vector's is another pole that happened to lie within the pairing distance.
    let ssi_trusted = ssi.as_ref().filter(|s| {
        s.agrees.unwrap_or(true)
            || s.frequency_difference_rel
                .is_none_or(|d| d.abs() <= tol.frequency_rel)
            || mac(&s.cluster.shape, &estimate.fdd_shape) >= tol.shape_mac
    });
    if let (Some(s), None) = (&ssi, ssi_trusted) {
        warnings.push(format!(
            "mode at {:.3} Hz: the SSI cluster at {:.3} Hz has another shape (MAC {:.2} with \
             the FDD singular vector); frequency and damping from FDD",
            estimate.frequency_hz,
            s.cluster.frequency_hz,
            mac(&s.cluster.shape, &estimate.fdd_shape)
        ));
    }
    let reported = reported_numbers(&estimate, ssi_trusted);
    let shape_complex = estimate.phase.shape.clone();
    IdentifiedMode {
        frequency_hz: reported.frequency_hz,
        frequency_std_hz: reported.frequency_std_hz,
        frequency_estimator: reported.frequency_estimator,
        damping_ratio: reported.damping_ratio,
        damping_std: reported.damping_std,
        damping_estimator: reported.damping_estimator,
        shape: ShapeComponent::from_complex(input.names, &shape_complex, input.reference),
        shape_complex,
        shape_source: ShapeSource::PhaseBandpass,
        mpc: estimate.phase.mpc,
        nodal,
        kurtosis: Some(estimate.phase.kurtosis),
        envelope_decay: Some(estimate.phase.envelope_decay),
        pre_onset_level: Some(estimate.phase.pre_onset_level),
        fdd: Some(estimate),
        ssi,
        free_decay: None,
        frf,
        flags,
    }
}

/// The numbers reported for an FDD mode and their estimators.
struct Reported {
    frequency_hz: f64,
    frequency_std_hz: Option<f64>,
    frequency_estimator: Estimator,
    damping_ratio: Option<f64>,
    damping_std: Option<f64>,
    damping_estimator: Option<Estimator>,
}

/// SSI's numbers where its cluster is trusted, FDD's otherwise.
fn reported_numbers(estimate: &FddEstimate, ssi: Option<&SsiEstimate>) -> Reported {
    match ssi {
        Some(s) => Reported {
            frequency_hz: s.cluster.frequency_hz,
            frequency_std_hz: Some(s.cluster.frequency_std_hz),
            frequency_estimator: Estimator::SsiCov,
            damping_ratio: Some(s.cluster.damping_ratio),
            damping_std: Some(s.cluster.damping_std),
            damping_estimator: Some(Estimator::SsiCov),
        },
        None => Reported {
            frequency_hz: estimate.frequency_hz,
            frequency_std_hz: None,
            frequency_estimator: estimate.frequency_estimator,
            damping_ratio: estimate.damping_ratio,
            damping_std: None,
            damping_estimator: estimate
                .damping_ratio
                .map(|_| match estimate.damping.method {
                    super::efdd::DampingMethod::Efdd => Estimator::Efdd,
                    super::efdd::DampingMethod::HalfPower => Estimator::HalfPower,
                }),
        },
    }
}

/// A mode only SSI found: SSI's numbers and mode vector; the band-pass around it gives the
/// kurtosis (its band-passed shape would mix in the neighbour FDD saw).
fn ssi_only_report(c: &SsiMode, input: &ModalStageInput<'_>) -> Result<IdentifiedMode> {
    let r = input.reference;
    let rel: Vec<Complex64> = {
        let big = c.shape.iter().map(|z| z.norm()).fold(0.0, f64::max);
        if c.shape[r].norm() > 1e-9 * big {
            c.shape.iter().map(|z| z / c.shape[r]).collect()
        } else {
            c.shape.clone()
        }
    };
    let mut flags = vec![ModeFlag::SsiOnly];
    let nodal = input.layout.and_then(|l: &SensorLayout| {
        classify_nodal_diameter(input.names, &rel, l, &input.options.nodal)
    });
    let scales = input.stage.scales.as_deref();
    let normalised = normalised_channels(input.chans, scales);
    let chans: Vec<&[f64]> = match &normalised {
        Some(n) => n.iter().map(|v| v.as_slice()).collect(),
        None => input.chans.to_vec(),
    };
    let band = shape_band(
        c.frequency_hz,
        Some(c.damping_ratio),
        &[],
        input.stage.sv.frequencies_hz[1],
    );
    let phase = phase_shape(&chans, input.fs, r, band, c.frequency_hz)
        .ok()
        .map(|p| physical_phase_shape(p, scales, r));
    let kurtosis = phase.as_ref().map(|p| p.kurtosis);
    let envelope_decay = phase.as_ref().map(|p| p.envelope_decay);
    let pre_onset_level = phase.as_ref().map(|p| p.pre_onset_level);
    // MPC of the shape of normalised channels when the scales differ.
    let mpc_value = match scales {
        Some(s) => mpc(&c
            .shape
            .iter()
            .zip(s)
            .map(|(z, k)| z / k)
            .collect::<Vec<_>>()),
        None => c.mpc,
    };
    if input.names.len() > 1 && mpc_value < COMPLEX_SHAPE_MPC {
        flags.push(ModeFlag::ComplexShape);
    }
    Ok(IdentifiedMode {
        frequency_hz: c.frequency_hz,
        frequency_std_hz: Some(c.frequency_std_hz),
        frequency_estimator: Estimator::SsiCov,
        damping_ratio: Some(c.damping_ratio),
        damping_std: Some(c.damping_std),
        damping_estimator: Some(Estimator::SsiCov),
        shape: ShapeComponent::from_complex(input.names, &rel, r),
        shape_complex: rel,
        shape_source: ShapeSource::SsiModeVector,
        mpc: mpc_value,
        nodal,
        fdd: None,
        ssi: Some(SsiEstimate {
            cluster: c.clone(),
            shape: ShapeComponent::from_complex(input.names, &c.shape, r),
            mac_phase: None,
            frequency_difference_rel: None,
            damping_difference_rel: None,
            agrees: None,
        }),
        free_decay: None,
        frf: super::fdd_stage::frf_at(input, c.frequency_hz),
        kurtosis,
        envelope_decay,
        pre_onset_level,
        flags,
    })
}

/// The shape used to compare modes: SSI's where there is one (free of band-pass leakage).
fn comparison_shape(m: &IdentifiedMode) -> &[Complex64] {
    m.ssi
        .as_ref()
        .map_or(&m.shape_complex, |s| &s.cluster.shape)
}

/// Flags `close_pair` on every mode within [`CLOSE_PAIR_LINES`] lines of another, or of the
/// same sensor shape within [`PARTNER_WINDOW_REL`].
pub(crate) fn flag_close_pairs(modes: &mut [IdentifiedMode], df: f64) {
    let n = modes.len();
    let mut close = vec![false; n];
    for a in 0..n {
        for b in a + 1..n {
            let (fa, fb) = (modes[a].frequency_hz, modes[b].frequency_hz);
            let near = (fb - fa).abs() <= CLOSE_PAIR_LINES * df;
            let same_shape = (fb - fa).abs() <= PARTNER_WINDOW_REL * fa.min(fb)
                && mac(comparison_shape(&modes[a]), comparison_shape(&modes[b])) > 0.9;
            if near || same_shape {
                close[a] = true;
                close[b] = true;
            }
        }
    }
    for (m, c) in modes.iter_mut().zip(close) {
        if c {
            m.flags.push(ModeFlag::ClosePair);
        }
    }
}

fn flag_harmonic(m: &mut IdentifiedMode, df: f64, warnings: &mut Vec<String>) {
    let Some(k) = m.kurtosis.filter(|k| k.is_finite()) else {
        return;
    };
    // Near-zero damping: SSI's, or, without SSI, an FDD peak no wider than the window's
    // main lobe (half-power bandwidth 2 zeta f within two lines).
    let lightly_damped = match (&m.ssi, &m.fdd) {
        (Some(s), _) => s.cluster.damping_ratio < HARMONIC_DAMPING,
        (None, Some(f)) => f
            .damping_ratio
            .is_none_or(|z| 2.0 * z * f.frequency_hz <= 2.0 * df),
        (None, None) => true,
    };
    // A free decay also has a low kurtosis; its envelope falls over the record.
    let stationary = m
        .envelope_decay
        .is_some_and(|r| r.is_finite() && r.max(1.0 / r) <= HARMONIC_ENVELOPE_RATIO);
    // ... and starts at its hit: a forced component is there before the strongest onset.
    // With too little record before it (a hit in the first periods, as in most hammer
    // tests) a mode that barely decays over the record cannot be told from a sinusoid, so
    // it is not flagged.
    let before_onset = m
        .pre_onset_level
        .is_some_and(|l| l.is_finite() && l >= HARMONIC_PRE_ONSET_LEVEL);
    if k < HARMONIC_KURTOSIS && lightly_damped && stationary && before_onset {
        m.flags.push(ModeFlag::Harmonic);
        warnings.push(format!(
            "component at {:.3} Hz: kurtosis {k:.2} of the band-passed signal (a sinusoid has \
             1.5, random response 3), a steady envelope (first / last third {:.2}) and \
             damping {}: a harmonic (forced) component, not a free vibration mode",
            m.frequency_hz,
            m.envelope_decay.unwrap_or(f64::NAN),
            m.damping_ratio
                .map_or("unknown".to_string(), |z| format!("{z:.4}"))
        ));
    }
}

fn flag_coherence(m: &mut IdentifiedMode) {
    if !m.frf.is_empty() && m.frf.iter().all(|f| f.coherence.is_some_and(|c| c < 0.8)) {
        m.flags.push(ModeFlag::LowCoherence);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_cluster_within_one_percent_of_a_reported_mode_is_its_twin() {
        // 212.11 / 212.18 Hz: one hammer-test mode split over the orders (0.03 %).
        assert_eq!(split_twin(&[34.05, 212.11], 212.18, 0.01), Some(212.11));
        // 4.0 / 4.2 Hz: two modes 5 % apart (the closest pair of the randomised suite).
        assert_eq!(split_twin(&[1.6, 4.0], 4.2, 0.01), None);
    }

    /// An n = 1 shape oriented `deg` at four sensors 90 deg apart.
    fn n1_shape(deg: f64) -> Vec<Complex64> {
        let (s, c) = deg.to_radians().sin_cos();
        [c, s, -c, -s]
            .iter()
            .map(|&x| Complex64::new(x, 0.0))
            .collect()
    }

    #[test]
    fn a_shape_orthogonal_to_every_neighbour_qualifies_and_names_the_nearest() {
        let rule = DistinctShapeRule::default();
        // The two shapes of an n = 1 pair are 90 deg apart; the saddle (+1, -1, +1, -1).
        let strong = n1_shape(37.0);
        let weak = n1_shape(127.0);
        let saddle: Vec<Complex64> = [1.0, -1.0, 1.0, -1.0]
            .iter()
            .map(|&x| Complex64::new(x, 0.0))
            .collect();
        let reported = [(1.576, strong.as_slice()), (4.03, saddle.as_slice())];
        assert_eq!(
            orthogonal_to_neighbours(1.95, &weak, &reported, &rule),
            Some(1.576)
        );
        // The strong mode's shape rotated by 30 deg (MAC cos^2 30 = 0.75): not distinct.
        let rotated = n1_shape(67.0);
        assert!((mac(&rotated, &strong) - 0.75).abs() < 1e-12);
        assert_eq!(
            orthogonal_to_neighbours(1.95, &rotated, &reported, &rule),
            None
        );
        // At 70 deg from it (MAC 0.117) it is.
        assert!(orthogonal_to_neighbours(1.95, &n1_shape(107.0), &reported, &rule).is_some());
        // No reported mode within a factor 1.5: nothing to be distinct from.
        assert_eq!(
            orthogonal_to_neighbours(1.95, &weak, &[(4.03, saddle.as_slice())], &rule),
            None
        );
    }
}
