//! Step 7, last: split pairs the sensors cannot tell apart by shape. The modes of a cyclic
//! wheel with `n >= 1` nodal diameters come in pairs of orientations; a mistuned wheel splits
//! each pair in frequency (the Enterprise's saddle pair, 4.0 / 4.35 Hz). When the sensor
//! layout samples both orientations of an `n`-diameter pair as one vector (four sensors
//! 90 deg apart and `n = 2`: [`NodalClassification::unseen_orientation_deg`]), the partner
//! has this mode's sensor shape and only its frequency can separate it: in the first singular
//! value it is a shoulder of the stronger mode, and SSI-cov resolves it only when the records
//! excite it well enough (on the randomised suite of [`crate::synth::random`] the weaker one
//! is not reported in about one record in eight). A reported mode with no other mode of its
//! nodal diameter within [`PARTNER_WINDOW_REL`] is then flagged `unresolved_partner`, and the
//! warning names the boom angle where one more sensor would see the other orientation. The
//! flag says what the layout cannot show; it is not evidence that a partner exists. On a
//! record with impulsive events the free-decay refinement then searches the partner in the
//! decays ([`super::decay_partner`]) and removes the flag when it reports one.

use crate::error::Result;

use super::fdd_stage::{FddMode, ModalStageInput};
use super::flags::ModeFlag;
use super::merge::{Merged, flag_close_pairs, merge};
use super::nodal::NodalClassification;
use super::result::IdentifiedMode;
use super::ssi_cov::SsiResult;

/// Relative frequency window within which two modes of one sensor shape are a pair (the
/// same window as the same-shape rule of `close_pair`; the randomised suite's saddle pairs are
/// 5-15 % apart, the measured Enterprise pair 8.75 %).
pub const PARTNER_WINDOW_REL: f64 = 0.2;

/// For each mode, given as its frequency (Hz) and nodal classification, the boom angle in
/// degrees where a sensor would see its pair partner's orientation, when the layout cannot
/// and no other mode of the same nodal diameter lies within [`PARTNER_WINDOW_REL`]; `None`
/// otherwise.
pub fn unresolved_partners(modes: &[(f64, Option<&NodalClassification>)]) -> Vec<Option<f64>> {
    let keys: Vec<(f64, Option<usize>)> = modes
        .iter()
        .map(|&(f, c)| (f, c.and_then(|c| c.nodal_diameter)))
        .collect();
    modes
        .iter()
        .enumerate()
        .map(|(a, &(_, ca))| {
            let look_at = ca?.unseen_orientation_deg()?;
            (!has_partner_within(&keys, a, PARTNER_WINDOW_REL)).then_some(look_at)
        })
        .collect()
}

/// Whether a mode of `modes` (frequency in Hz, nodal diameter) other than mode `a` has its
/// nodal diameter and lies within `window_rel` of its frequency (relative to the lower of
/// the two).
pub(crate) fn has_partner_within(
    modes: &[(f64, Option<usize>)],
    a: usize,
    window_rel: f64,
) -> bool {
    let (fa, n) = modes[a];
    modes
        .iter()
        .enumerate()
        .any(|(b, &(fb, nb))| b != a && nb == n && (fb - fa).abs() <= window_rel * fa.min(fb))
}

/// [`unresolved_partners`] of reported modes. Modes that are not standing modes
/// (`complex_shape`: on the Enterprise the gondolas' swing travelling round the wheel, whose
/// phases can fit a nodal diameter) and harmonic components are neither flagged nor anyone's
/// partner.
fn unresolved_among(modes: &[IdentifiedMode]) -> Vec<Option<f64>> {
    let keys: Vec<(f64, Option<&NodalClassification>)> = modes
        .iter()
        .map(|m| {
            let standing = !m.has(ModeFlag::ComplexShape) && !m.has(ModeFlag::Harmonic);
            (m.frequency_hz, m.nodal.as_ref().filter(|_| standing))
        })
        .collect();
    unresolved_partners(&keys)
}

/// The second look ([`super::options::PartnerSearch`]): when a reported mode's partner is
/// unresolved, SSI-cov runs again through `rerun` (given the block rows) and the reported
/// modes' FDD estimates are merged with it as in the first pass; each SSI-only mode of that
/// merge within [`PARTNER_WINDOW_REL`] of an unresolved mode and at least three spectral
/// lines (the shared-peak rule's distance) from every reported mode joins `merged`, flagged
/// `long_lag_ssi`. The first run's clusters stay in the stabilisation diagram; a cluster of
/// `ssi_unmatched` at a joined mode's frequency is dropped from that list.
pub(crate) fn second_look<R>(
    merged: &mut Merged,
    first: &SsiResult,
    rerun: R,
    input: &ModalStageInput<'_>,
    warnings: &mut Vec<String>,
) -> Result<()>
where
    R: FnOnce(usize) -> Result<SsiResult>,
{
    let Some(search) = input.options.partner_search.as_ref() else {
        return Ok(());
    };
    let hosts: Vec<f64> = merged
        .modes
        .iter()
        .zip(unresolved_among(&merged.modes))
        .filter(|(_, look_at)| look_at.is_some())
        .map(|(m, _)| m.frequency_hz)
        .collect();
    let channels = input.chans.len().max(1);
    let block_rows = search.hankel_rows / channels;
    if hosts.is_empty() || block_rows <= first.block_rows {
        return Ok(());
    }
    let second = match rerun(block_rows) {
        Ok(s) => s,
        Err(e) => {
            warnings.push(format!(
                "the second SSI-cov run for unresolved partners ({block_rows} block rows) did \
                 not run: {e}"
            ));
            return Ok(());
        }
    };
    let fdd: Vec<FddMode> = merged
        .modes
        .iter()
        .filter_map(FddMode::for_pairing)
        .collect();
    let mut ignored = Vec::new();
    let candidates = merge(fdd, Some(&second), input, &mut ignored)?.modes;
    let df = input.stage.spectra.resolution_hz();
    let min_distance = input.options.ssi_only.shared_peak.min_distance_lines * df;
    let mut joined = Vec::new();
    // Only modes SSI separated (the FDD modes' copies have no band-passed excerpt).
    for mut m in candidates.into_iter().filter(|m| m.fdd.is_none()) {
        let f = m.frequency_hz;
        let host = hosts
            .iter()
            .copied()
            .find(|h| (f - h).abs() <= PARTNER_WINDOW_REL * f.min(*h));
        let clear = merged
            .modes
            .iter()
            .chain(&joined)
            .all(|r: &IdentifiedMode| (r.frequency_hz - f).abs() >= min_distance);
        let Some(host) = host.filter(|_| clear) else {
            continue;
        };
        warnings.push(format!(
            "SSI-cov with {block_rows} block rows instead of {} separates a mode at {f:.4} Hz \
             beside the mode at {host:.4} Hz, whose partner the sensors cannot tell by shape; \
             reported (long_lag_ssi)",
            first.block_rows
        ));
        m.flags.retain(|g| *g != ModeFlag::ClosePair);
        m.flags.push(ModeFlag::LongLagSsi);
        joined.push(m);
    }
    if joined.is_empty() {
        return Ok(());
    }
    let separation = input.options.ssi_only.min_separation_rel;
    merged.unmatched.retain(|c| {
        joined
            .iter()
            .all(|m| (c.frequency_hz / m.frequency_hz - 1.0).abs() >= separation)
    });
    merged.modes.extend(joined);
    merged
        .modes
        .sort_by(|a, b| a.frequency_hz.total_cmp(&b.frequency_hz));
    for m in &mut merged.modes {
        m.flags.retain(|g| *g != ModeFlag::ClosePair);
    }
    flag_close_pairs(&mut merged.modes, df);
    Ok(())
}

/// Flags `unresolved_partner` on the modes [`unresolved_partners`] names (standing modes
/// only, see [`unresolved_among`]), with a warning each.
pub(crate) fn flag_unresolved_partners(modes: &mut [IdentifiedMode], warnings: &mut Vec<String>) {
    let verdicts = unresolved_among(modes);
    for (m, look_at) in modes.iter_mut().zip(verdicts) {
        let (Some(look_at), Some(c)) = (look_at, m.nodal.as_ref()) else {
            continue;
        };
        let n = c.nodal_diameter.unwrap_or_default();
        let angles: Vec<String> = c.sensors.iter().map(|(_, a)| format!("{a}")).collect();
        warnings.push(format!(
            "mode at {:.3} Hz (n = {n}): the {} sensors at {} deg see both orientations of an \
             n = {n} pair as one shape and no other n = {n} mode is reported within {:.0} %; a \
             partner split from it in frequency would have the same sensor shape and may be \
             hidden in its peak (unresolved_partner). A sensor at {look_at} deg would see the \
             other orientation",
            m.frequency_hz,
            angles.len(),
            angles.join(", "),
            100.0 * PARTNER_WINDOW_REL
        ));
        m.flags.push(ModeFlag::UnresolvedPartner);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::identify::nodal::tests::{layout, pattern};
    use crate::identify::nodal::{NodalOptions, classify_nodal_diameter};
    use crate::ingest::sensors::SensorDirection;

    fn classified(angles: &[f64], n: usize, orient_deg: f64) -> NodalClassification {
        let (l, names) = layout(angles, SensorDirection::Normal);
        let shape = pattern(n, angles, orient_deg);
        classify_nodal_diameter(&names, &shape, &l, &NodalOptions::default()).unwrap()
    }

    #[test]
    fn a_lone_saddle_mode_seen_by_four_sensors_90_deg_apart_is_flagged() {
        let quad = [0.0, 90.0, 180.0, 270.0];
        let rocking = classified(&quad, 1, 30.0);
        let saddle = classified(&quad, 2, 20.0);
        let partner = classified(&quad, 2, 65.0);
        // The n = 1 pair is seen in both orientations; the lone saddle mode is not.
        let alone = [(1.6, Some(&rocking)), (4.0, Some(&saddle))];
        assert_eq!(unresolved_partners(&alone), vec![None, Some(45.0)]);
        // With its partner 8.75 % above, both are resolved ...
        let pair = [(4.0, Some(&saddle)), (4.35, Some(&partner))];
        assert_eq!(unresolved_partners(&pair), vec![None, None]);
        // ... not with a mode of that diameter 30 % away, nor with another diameter close by.
        let far = [(4.0, Some(&saddle)), (5.2, Some(&partner))];
        assert_eq!(unresolved_partners(&far), vec![Some(45.0), Some(45.0)]);
        let other = [(4.0, Some(&saddle)), (4.2, Some(&rocking))];
        assert_eq!(unresolved_partners(&other), vec![Some(45.0), None]);
        // Without a layout nothing is known.
        assert_eq!(unresolved_partners(&[(4.0, None)]), vec![None]);
    }

    #[test]
    fn eight_sensors_45_deg_apart_see_both_saddle_orientations() {
        let octo: Vec<f64> = (0..8).map(|k| 45.0 * f64::from(k)).collect();
        let saddle = classified(&octo, 2, 20.0);
        assert_eq!(unresolved_partners(&[(4.0, Some(&saddle))]), vec![None]);
    }
}
