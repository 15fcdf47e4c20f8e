//! Step 6 of the refinement: the search for the partners of lone pair modes in the decays
//! (module docs of [`super`] and of [`crate::identify::decay_partner`]).

use crate::identify::decay_partner::{
    DecayPartnerOptions, PartnerFound, SearchSpace, partner_diameter, search_partner,
};
use crate::identify::fdd_stage::ModalStageInput;
use crate::identify::partners::has_partner_within;
use crate::identify::result::IdentifiedMode;

use super::events::{DecayRecord, decay_windows};
use super::fit::{DecayFit, damping_at_bound, fit_free_decays};
use super::{FreeDecayOptions, PartnerTest, refinable};

/// The reported modes and the refinement's model of them.
pub(crate) struct ModelModes<'a> {
    /// All reported modes.
    pub modes: &'a [IdentifiedMode],
    /// The modes in the fitted model, by index in `modes`, in the fit's slot order.
    pub in_model: &'a [usize],
    /// The modes whose estimates may be adopted, by index in `modes`.
    pub targets: &'a [usize],
}

/// What the searches found.
pub(crate) struct PartnerSearches {
    /// Every search, as `analysis.free_decay.partner_tests` lists it.
    pub tests: Vec<PartnerTest>,
    /// The partners kept: (the lone mode's index in `modes`, the partner's slot in the fit).
    pub partners: Vec<(usize, usize)>,
}

/// Searches a partner for every lone pair mode of `model` in the decays of `record`, with
/// `fit` the converged fit of the model and `noise` the noise covariance of the test. Each
/// partner kept is added to `fit` (its last slot) and the fit redone with it.
pub(crate) fn search_lone_partners(
    search: &DecayPartnerOptions,
    record: &DecayRecord,
    fit: &mut DecayFit,
    model: &ModelModes<'_>,
    noise: &[Vec<f64>],
    input: &ModalStageInput<'_>,
    options: &FreeDecayOptions,
) -> PartnerSearches {
    let fsd = record.fs;
    let mut partner_tests = Vec::new();
    let mut partners: Vec<(usize, usize)> = Vec::new();
    let gap = search.min_separation_cells / options.window_s;
    // The test's windows start later (module docs of decay_partner): the same model
    // fitted to them first.
    let test_options = FreeDecayOptions {
        start_after_peak_s: search.start_after_peak_s,
        ..options.clone()
    };
    let test_blocks = record.blocks_of(&decay_windows(
        &record.events,
        record.samples(),
        fsd,
        &test_options,
    ));
    let mut test_fit = (test_blocks.len() == record.blocks.len())
        .then(|| fit_free_decays(&test_blocks, fsd, &fit.poles(), options.max_iterations))
        .flatten()
        .filter(|f| f.converged);
    for slot in lone_pair_modes(model, search.window_rel) {
        let Some(base) = test_fit.as_ref() else {
            break;
        };
        let f = model.modes[model.in_model[slot]].frequency_hz;
        let range = (
            (f / (1.0 + search.window_rel)).max(record.edges.0),
            (f * (1.0 + search.window_rel)).min(record.edges.1),
        );
        let space = SearchSpace {
            range_hz: range,
            gap_hz: gap,
            window_s: options.window_s,
        };
        let found: Option<PartnerFound> = search_partner(
            &test_blocks,
            fsd,
            base,
            &space,
            noise,
            options.max_iterations,
        );
        // A partner has its lone mode's nodal diameter.
        let diameter = model.modes[model.in_model[slot]]
            .nodal
            .as_ref()
            .and_then(|c| c.nodal_diameter);
        // The enlarged model fitted again to the refinement's windows, from the test's
        // poles; its new pole must stay clear of the others there too.
        let clear = |e: &DecayFit| {
            let last = e.frequency_hz.len() - 1;
            let (fp, zp) = (e.frequency_hz[last], e.damping_ratio[last]);
            e.converged
                && !damping_at_bound(zp)
                && e.frequency_hz[..last]
                    .iter()
                    .zip(&e.damping_ratio[..last])
                    .all(|(q, z)| (q - fp).abs() >= gap.max(zp * fp + z * q))
        };
        let verdict: Result<DecayFit, String> = match found.as_ref() {
            None => Err(
                "no candidate: no fit from the scan's starts passed its checks \
                         (bounds, separation, the other poles in place)"
                    .to_string(),
            ),
            Some(p) if p.false_alarm > search.false_alarm => Err(format!(
                "false-alarm probability {:.2e} above the level {}",
                p.false_alarm, search.false_alarm
            )),
            Some(p) => {
                match fit_free_decays(&record.blocks, fsd, &p.fit.poles(), options.max_iterations) {
                    Some(e) if clear(&e) => {
                        let last = e.frequency_hz.len() - 1;
                        let got = partner_diameter(&e, last, input);
                        if got == diameter {
                            Ok(e)
                        } else {
                            Err(format!(
                                "its shape is not a standing mode of the lone mode's nodal \
                                 diameter ({})",
                                got.map_or("none".to_string(), |n| format!("n = {n}"))
                            ))
                        }
                    }
                    _ => Err("the enlarged model fitted to the refinement's windows did \
                              not converge or its new pole came too close to another"
                        .to_string()),
                }
            }
        };
        let last = |v: &[f64]| v.last().copied();
        partner_tests.push(PartnerTest {
            lone_mode_hz: f,
            range_hz: range,
            candidate_hz: found.as_ref().and_then(|p| last(&p.fit.frequency_hz)),
            candidate_damping: found.as_ref().and_then(|p| last(&p.fit.damping_ratio)),
            statistic: found.as_ref().map(|p| p.statistic),
            dof: found.as_ref().map(|p| p.dof),
            false_alarm: found.as_ref().map(|p| p.false_alarm),
            kept: verdict.is_ok(),
            reason: verdict.as_ref().err().cloned(),
        });
        if let (Ok(full), Some(p)) = (verdict, found) {
            partners.push((model.in_model[slot], full.frequency_hz.len() - 1));
            *fit = full;
            test_fit = Some(p.fit);
        }
    }
    PartnerSearches {
        tests: partner_tests,
        partners,
    }
}

/// The lone pair modes among `in_model` (module docs of [`super::decay_partner`]): standing
/// modes with `n >= 1` nodal diameters, enough periods in a window, and no other standing
/// mode of that nodal diameter within `window_rel`.
fn lone_pair_modes(model: &ModelModes<'_>, window_rel: f64) -> Vec<usize> {
    let ModelModes {
        modes,
        in_model,
        targets,
    } = *model;
    let keys: Vec<(f64, Option<usize>)> = modes
        .iter()
        .map(|m| {
            let n = m.nodal.as_ref().and_then(|c| c.nodal_diameter);
            (m.frequency_hz, n.filter(|_| refinable(m)))
        })
        .collect();
    (0..in_model.len())
        .filter(|&slot| {
            let i = in_model[slot];
            keys[i].1.is_some_and(|n| n >= 1)
                && targets.contains(&i)
                && !has_partner_within(&keys, i, window_rel)
        })
        .collect()
}
