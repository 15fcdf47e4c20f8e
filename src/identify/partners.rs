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
//! flag says what the layout cannot show; it is not evidence that a partner exists.

use super::flags::ModeFlag;
use super::nodal::NodalClassification;
use super::result::IdentifiedMode;

/// Relative frequency window within which two modes of one sensor shape are a pair (the
/// same window as the same-shape rule of `close_pair`; the randomised suite's saddle pairs are
/// 5-15 % apart, the measured Enterprise pair 8.75 %).
pub const PARTNER_WINDOW_REL: f64 = 0.2;

/// For each mode, given as its frequency (Hz) and nodal classification, the boom angle in
/// degrees where a sensor would see its pair partner's orientation, when the layout cannot
/// and no other mode of the same nodal diameter lies within [`PARTNER_WINDOW_REL`]; `None`
/// otherwise.
pub fn unresolved_partners(modes: &[(f64, Option<&NodalClassification>)]) -> Vec<Option<f64>> {
    let diameter = |c: Option<&NodalClassification>| c.and_then(|c| c.nodal_diameter);
    modes
        .iter()
        .enumerate()
        .map(|(a, &(fa, ca))| {
            let look_at = ca?.unseen_orientation_deg()?;
            let n = diameter(ca);
            let partnered = modes.iter().enumerate().any(|(b, &(fb, cb))| {
                b != a && diameter(cb) == n && (fb - fa).abs() <= PARTNER_WINDOW_REL * fa.min(fb)
            });
            (!partnered).then_some(look_at)
        })
        .collect()
}

/// Flags `unresolved_partner` on the modes [`unresolved_partners`] names, with a warning
/// each. Modes that are not standing modes (`complex_shape`: on the Enterprise the gondolas'
/// swing travelling round the wheel, whose phases can fit a nodal diameter) and harmonic
/// components are neither flagged nor anyone's partner.
pub(crate) fn flag_unresolved_partners(modes: &mut [IdentifiedMode], warnings: &mut Vec<String>) {
    let keys: Vec<(f64, Option<&NodalClassification>)> = modes
        .iter()
        .map(|m| {
            let standing = !m.has(ModeFlag::ComplexShape) && !m.has(ModeFlag::Harmonic);
            (m.frequency_hz, m.nodal.as_ref().filter(|_| standing))
        })
        .collect();
    let verdicts = unresolved_partners(&keys);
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
