//! The randomised Enterprise-like acceptance suite: SYNTHETIC records drawn by
//! `synth::random::random_enterprise_test` (four sensors 90 deg apart, a one-nodal-diameter
//! pair in 1.3-2.8 Hz oriented 90 deg apart, a two-nodal-diameter pair in 3.6-4.7 Hz with
//! identical sensor shapes, damping 0.6-3 %, 1-3 jumps plus ambient loading, 45-90 s at 128
//! or 256 Hz; the module docs list every range), identified with the default options.
//!
//! Asserted: at least 28 of 32 reported frequencies within 0.5 % of the true natural
//! frequency (over each test's records), at most one spurious mode per record in 1-6 Hz, and
//! over 64 records the reported standard deviations cover the true errors about as often as
//! a normal distribution says; on seeds 101-164 also the per-block criteria (see
//! [`check_met_criteria`]).

use enterprise_modal::identify::{
    IdentifiedMode, IdentifyOptions, IdentifyResult, ModeFlag, identify,
};
use enterprise_modal::synth::impulse_test::ExpectedMode;
use enterprise_modal::synth::random::{RandomTestRanges, random_enterprise_test};

/// What one record gave.
#[derive(Debug, Default)]
struct RecordOutcome {
    seed: u64,
    /// Relative frequency error of each true mode (`None`: not reported).
    frequency_errors: Vec<Option<f64>>,
    /// `(f - f_true) / std_f` and `(zeta - zeta_true) / std_zeta` of each reported true mode
    /// that has standard deviations.
    frequency_z: Vec<f64>,
    damping_z: Vec<f64>,
    /// Reported modes in 1-6 Hz that match no true mode.
    spurious: Vec<f64>,
}

/// Identifies the record of `seed` and matches reported modes to the true ones (closest
/// first, one to one, within 5 %).
fn run_seed(seed: u64) -> RecordOutcome {
    let (truth, res) = identified(seed, &IdentifyOptions::default());
    let mut candidates = Vec::new();
    for (ti, t) in truth.iter().enumerate() {
        for (mi, m) in res.modes.iter().enumerate() {
            let e = (m.frequency_hz / t.frequency_hz - 1.0).abs();
            if e < 0.05 {
                candidates.push((e, ti, mi));
            }
        }
    }
    candidates.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut of_truth = vec![None; truth.len()];
    let mut used = vec![false; res.modes.len()];
    for (_, ti, mi) in candidates {
        if of_truth[ti].is_none() && !used[mi] {
            of_truth[ti] = Some(mi);
            used[mi] = true;
        }
    }
    let mut out = RecordOutcome {
        seed,
        ..RecordOutcome::default()
    };
    for (t, mi) in truth.iter().zip(&of_truth) {
        let Some(mi) = *mi else {
            out.frequency_errors.push(None);
            continue;
        };
        let m = &res.modes[mi];
        out.frequency_errors
            .push(Some(m.frequency_hz / t.frequency_hz - 1.0));
        if let Some(sd) = m.frequency_std_hz.filter(|s| *s > 0.0) {
            out.frequency_z.push((m.frequency_hz - t.frequency_hz) / sd);
        }
        if let (Some(z), Some(sd)) = (m.damping_ratio, m.damping_std.filter(|s| *s > 0.0)) {
            out.damping_z.push((z - t.damping_ratio) / sd);
        }
    }
    out.spurious = res
        .modes
        .iter()
        .zip(&used)
        .filter(|(m, u)| !**u && (1.0..=6.0).contains(&m.frequency_hz))
        .map(|(m, _)| m.frequency_hz)
        .collect();
    out
}

/// The counts of a set of records.
#[derive(Debug)]
struct Summary {
    modes: usize,
    within_half_percent: usize,
    within_one_percent: usize,
    /// Records where one of the identical-shape pair (modes 3 and 4) is not reported.
    pair_missed: Vec<u64>,
    /// Records with more than one spurious mode in 1-6 Hz.
    too_many_spurious: Vec<(u64, Vec<f64>)>,
}

fn summarise(records: &[RecordOutcome]) -> Summary {
    let errors: Vec<Option<f64>> = records
        .iter()
        .flat_map(|r| r.frequency_errors.iter().copied())
        .collect();
    let within = |tol: f64| {
        errors
            .iter()
            .filter(|e| e.is_some_and(|e| e.abs() <= tol))
            .count()
    };
    let s = Summary {
        modes: errors.len(),
        within_half_percent: within(0.005),
        within_one_percent: within(0.01),
        pair_missed: records
            .iter()
            .filter(|r| r.frequency_errors[2].is_none() || r.frequency_errors[3].is_none())
            .map(|r| r.seed)
            .collect(),
        too_many_spurious: records
            .iter()
            .filter(|r| r.spurious.len() > 1)
            .map(|r| (r.seed, r.spurious.clone()))
            .collect(),
    };
    eprintln!(
        "seeds {}-{}: {}/{} within 0.5 %, {}/{} within 1 %, pair missed in {:?}, more than \
         one spurious mode in {:?}",
        records[0].seed,
        records[records.len() - 1].seed,
        s.within_half_percent,
        s.modes,
        s.within_one_percent,
        s.modes,
        s.pair_missed,
        s.too_many_spurious
    );
    s
}

/// The criteria asserted on any records given: at least 28 of 32 modes within 0.5 % and at
/// most one spurious mode per record. The heavy test below asserts the per-block criteria on
/// seeds 101-164. Measured there with the default options: 243/256 within 0.5 % (blocks of
/// 8: 31, 29, 30, 31, 30, 29, 31, 32 of 32), 251/256 within 1 % (blocks: 32, 31, 31, 31, 31,
/// 31, 32, 32), no mode of the identical-shape pair missed (seed 140's before the partner
/// search in the free decays, `decay_partner`). Before the free-decay refinement (`free_decay`): 237/256 within 0.5 % with a block at 27;
/// before the second look for partners (`long_lag_ssi`): 235, 248 and 5 misses; before the
/// `shares_fdd_peak` rule: 230, 241 and 12 misses; before the `distinct_shape` rule, 247
/// within 1 % and an n = 1 mode missed (seed 121).
fn check_met_criteria(s: &Summary) {
    assert!(
        s.within_half_percent * 32 >= 28 * s.modes,
        "{}/{} within 0.5 %",
        s.within_half_percent,
        s.modes
    );
    assert!(
        s.too_many_spurious.is_empty(),
        "spurious modes in 1-6 Hz: {:?}",
        s.too_many_spurious
    );
}

/// Fraction of `z` with `|z| <= k`.
fn covered(z: &[f64], k: f64) -> f64 {
    z.iter().filter(|v| v.abs() <= k).count() as f64 / z.len() as f64
}

/// Checks that the standard deviations cover the errors as a normal distribution would:
/// 68.3 % within one, 95.4 % within two. `n` samples give the fraction within one to about
/// `+-0.47 / sqrt(n)` (one sigma of a binomial).
fn check_coverage(what: &str, z: &[f64], one_sigma: (f64, f64), two_sigma_min: f64) {
    let (c1, c2) = (covered(z, 1.0), covered(z, 2.0));
    eprintln!(
        "{what}: {} modes, {:.1} % within 1 std, {:.1} % within 2 std",
        z.len(),
        100.0 * c1,
        100.0 * c2
    );
    assert!(
        c1 >= one_sigma.0 && c1 <= one_sigma.1,
        "{what}: {c1} within one std"
    );
    assert!(c2 >= two_sigma_min, "{what}: {c2} within two std");
}

/// One block of 8 records (32 modes, seeds outside the 1-64 the `ssi_only` rule was tuned
/// on), fast enough for every test run in release (about 2 s).
#[test]
fn eight_random_records_meet_the_accuracy_criteria() {
    let block: Vec<RecordOutcome> = (201..=208).map(run_seed).collect();
    check_met_criteria(&summarise(&block));
}

/// 64 records (256 modes), and the coverage of the standard deviations over them. On these
/// seeds every block of 8 records meets both per-block criteria (28 of its 32 modes within
/// 0.5 %, all but one within 1 %; the first since the free-decay refinement, a block had 27
/// before) and no mode of the identical-shape pair is missed (since the partner search in
/// the free decays; one before, 5 before the second look for partners): asserted here as a
/// regression check of these seeds, not as the criteria met in general (on the nine seed sets
/// of docs/identify.md 3 blocks of 72 still have two modes or more off by over 1 %).
#[test]
#[ignore = "heavy: 64 records; run with --release -- --ignored"]
fn sixty_four_random_records_meet_the_accuracy_and_coverage_criteria() {
    let all: Vec<RecordOutcome> = (101..=164).map(run_seed).collect();
    let fz: Vec<f64> = all.iter().flat_map(|r| r.frequency_z.clone()).collect();
    let dz: Vec<f64> = all.iter().flat_map(|r| r.damping_z.clone()).collect();
    for block in all.chunks(8) {
        let b = summarise(block);
        assert!(
            b.within_half_percent * 32 >= 28 * b.modes,
            "seeds {}-{}: {}/{} within 0.5 %",
            block[0].seed,
            block[block.len() - 1].seed,
            b.within_half_percent,
            b.modes
        );
        assert!(
            b.within_one_percent + 1 >= b.modes,
            "seeds {}-{}: {}/{} within 1 %",
            block[0].seed,
            block[block.len() - 1].seed,
            b.within_one_percent,
            b.modes
        );
    }
    let s = summarise(&all);
    check_met_criteria(&s);
    assert!(
        s.pair_missed.is_empty(),
        "pair missed in {:?}",
        s.pair_missed
    );
    check_coverage("frequency", &fz, (0.60, 0.80), 0.90);
    check_coverage("damping", &dz, (0.60, 0.80), 0.90);
}

/// The truth and the identification (with `options`) of the record of `seed`.
fn identified(seed: u64, options: &IdentifyOptions) -> (Vec<ExpectedMode>, IdentifyResult) {
    let test = random_enterprise_test(seed, &RandomTestRanges::default()).unwrap();
    let recording = test.generate().unwrap();
    let res = identify(&recording, Some(&test.sensor_layout()), options).unwrap();
    (test.expected_modes(), res)
}

/// The reported mode within `tol` (relative) of `f` Hz, if any.
fn mode_near(res: &IdentifyResult, f: f64, tol: f64) -> Option<&IdentifiedMode> {
    res.modes
        .iter()
        .find(|m| (m.frequency_hz / f - 1.0).abs() < tol)
}

fn nodal_diameter(m: &IdentifiedMode) -> Option<usize> {
    m.nodal.as_ref().and_then(|n| n.nodal_diameter)
}

/// Seed 34: the n = 1 pair at 1.576 / 1.949 Hz (damping 1.74 / 1.05 %), one jump, on boom 0,
/// where the weaker mode's shape is 0.3. Its bump under the stronger mode's tail in the first
/// singular value is too small for the peak rule; SSI-cov has it in a quarter of the orders,
/// with a shape orthogonal to its neighbour's. Before the `distinct_shape` rule it sat in
/// `ssi_unmatched` and the record had three modes.
#[test]
fn a_weak_mode_orthogonal_to_its_strong_neighbour_is_reported() {
    let (truth, res) = identified(34, &IdentifyOptions::default());
    let weak = truth[1].frequency_hz;
    let found = mode_near(&res, weak, 0.005)
        .unwrap_or_else(|| panic!("no mode within 0.5 % of {weak} Hz: {:?}", res.modes.len()));
    assert!(found.has(ModeFlag::SsiOnly) && found.has(ModeFlag::DistinctShape));
    assert_eq!(nodal_diameter(found), Some(1));
    assert!(
        res.ssi_unmatched
            .iter()
            .all(|c| (c.frequency_hz / weak - 1.0).abs() > 0.01)
    );
}

/// Seed 208: a saddle pair at 3.645 / 3.845 Hz (damping 1.37 / 2.32 %) that the four
/// sensors 90 deg apart see with one shape. SSI-cov (both runs) has no stable cluster of the
/// weaker mode; the partner search in the free decays finds it (Wald test far below its 1 %
/// level), with the lone mode's nodal diameter, and the lone mode is no longer
/// `unresolved_partner`. Without the search the record has three modes.
#[test]
fn a_saddle_partner_that_ssi_misses_is_found_in_the_free_decays() {
    let (truth, res) = identified(208, &IdentifyOptions::default());
    let weak = truth[3].frequency_hz;
    let found = mode_near(&res, weak, 0.005)
        .unwrap_or_else(|| panic!("no mode within 0.5 % of {weak} Hz: {:?}", res.modes));
    assert!(found.has(ModeFlag::DecayPartner), "{:?}", found.flags);
    assert_eq!(found.shape_source.name(), "free_decay_amplitudes");
    assert_eq!(nodal_diameter(found), Some(2));
    let std = found.frequency_std_hz.expect("a standard deviation");
    assert!(
        (found.frequency_hz - weak).abs() < 3.0 * std,
        "{} +- {std}",
        found.frequency_hz
    );
    let strong = mode_near(&res, truth[2].frequency_hz, 0.005).expect("the strong saddle mode");
    assert!(
        !strong.has(ModeFlag::UnresolvedPartner),
        "{:?}",
        strong.flags
    );
    let summary = res.free_decay.as_ref().expect("the free-decay summary");
    let kept: Vec<_> = summary.partner_tests.iter().filter(|t| t.kept).collect();
    assert_eq!(kept.len(), 1, "{:?}", summary.partner_tests);
    assert!(
        kept[0].false_alarm.is_some_and(|p| p < 1e-6),
        "{:?}",
        kept[0]
    );
    // Every search that keeps nothing says why.
    assert!(
        summary
            .partner_tests
            .iter()
            .all(|t| t.kept == t.reason.is_none()),
        "{:?}",
        summary.partner_tests
    );

    let mut without = IdentifyOptions::default();
    if let Some(fd) = without.free_decay.as_mut() {
        fd.partner = None;
    }
    let (_, res) = identified(208, &without);
    assert!(
        mode_near(&res, weak, 0.02).is_none(),
        "found without the search"
    );
}

/// Seed 453: one jump and a saddle pair at 4.161 / 4.456 Hz (damping 2.35 / 1.82 %), both
/// SSI-only, with a third SSI mode at 4.198 Hz between them whose decay the window does not
/// hold. In the free-decay model that pole ran to the damping bound and the fit stopped
/// after 60 iterations without converging, so every mode kept its SSI estimate (the upper
/// saddle mode 1.1 % low). The mode is now taken out of the model, the fit of the others
/// converges, and both saddle modes take their free-decay estimates (measured -0.67 % and
/// -0.11 %, within 2 standard deviations).
#[test]
fn a_model_mode_without_a_decay_no_longer_stops_the_free_decay_fit() {
    let (truth, res) = identified(453, &IdentifyOptions::default());
    let summary = res.free_decay.as_ref().expect("the free-decay summary");
    assert!(summary.converged, "{summary:?}");
    let removed: Vec<&IdentifiedMode> = res
        .modes
        .iter()
        .filter(|m| {
            m.free_decay.as_ref().is_some_and(|e| {
                e.reason
                    .as_deref()
                    .is_some_and(|r| r.contains("taken out of the model"))
            })
        })
        .collect();
    assert_eq!(removed.len(), 1, "{:?}", res.modes);
    assert!(
        truth
            .iter()
            .all(|t| (removed[0].frequency_hz / t.frequency_hz - 1.0).abs() > 0.005)
    );
    for t in &truth[2..] {
        let m = mode_near(&res, t.frequency_hz, 0.01)
            .unwrap_or_else(|| panic!("no mode within 1 % of {} Hz", t.frequency_hz));
        assert_eq!(m.frequency_estimator.name(), "free_decay", "{m:?}");
        let std = m.frequency_std_hz.expect("a standard deviation");
        assert!(
            (m.frequency_hz - t.frequency_hz).abs() < 3.0 * std,
            "{} +- {std} against {}",
            m.frequency_hz,
            t.frequency_hz
        );
    }
}

/// Seed 416: one jump, at boom 234 deg, and a saddle pair at 4.299 / 4.535 Hz (damping 0.69 /
/// 2.09 %) that the four sensors 90 deg apart see with one shape. The weaker mode is in no
/// stable SSI-cov cluster, in the first run or the second look (its poles scatter by 1-2 %
/// over the orders), and is not reported; the reported saddle mode says that the layout
/// cannot separate its partner by shape and that a sensor at 45 deg would.
#[test]
fn a_lone_saddle_mode_names_where_a_sensor_would_see_its_partner() {
    let (truth, res) = identified(416, &IdentifyOptions::default());
    assert!(
        mode_near(&res, truth[3].frequency_hz, 0.05).is_none(),
        "the weak partner was found"
    );
    let saddle = mode_near(&res, truth[2].frequency_hz, 0.005).expect("the strong saddle mode");
    assert_eq!(nodal_diameter(saddle), Some(2));
    assert!(
        saddle.has(ModeFlag::UnresolvedPartner),
        "{:?}",
        saddle.flags
    );
    assert!(
        res.warnings
            .iter()
            .any(|w| w.contains("unresolved_partner") && w.contains("A sensor at 45 deg")),
        "{:#?}",
        res.warnings
    );
    // The n = 1 pair is seen in both orientations by the same sensors.
    for m in res.modes.iter().filter(|m| nodal_diameter(m) == Some(1)) {
        assert!(!m.has(ModeFlag::UnresolvedPartner), "{} Hz", m.frequency_hz);
    }
}

/// Seed 25: a saddle pair at 3.886 / 4.160 Hz (damping 1.83 % each) with one shape at the four
/// sensors. The first SSI-cov run (60 block rows) has no stable cluster for the lower mode and
/// the upper one is flagged `unresolved_partner`; the second look with 100 block rows finds
/// the lower one within 0.1 %. Without the second look it stays missing.
///
/// The free-decay refinement is off here: the test is about what the second look reports (on
/// this record the refinement moves the pair to -0.96 / +0.98 %, within 2.6 of its standard
/// deviations).
#[test]
fn the_second_look_with_longer_lags_finds_a_hidden_saddle_partner() {
    let with = IdentifyOptions {
        free_decay: None,
        ..IdentifyOptions::default()
    };
    let (truth, res) = identified(25, &with);
    let found = mode_near(&res, truth[2].frequency_hz, 0.005).expect("the hidden partner");
    assert!(found.has(ModeFlag::LongLagSsi), "{:?}", found.flags);
    assert!(found.has(ModeFlag::ClosePair), "{:?}", found.flags);
    assert_eq!(nodal_diameter(found), Some(2));
    assert!(found.frequency_std_hz.is_some_and(|s| s > 0.0));
    let host = mode_near(&res, truth[3].frequency_hz, 0.01).expect("the saddle mode");
    assert!(!host.has(ModeFlag::UnresolvedPartner), "{:?}", host.flags);
    assert!(!host.has(ModeFlag::LongLagSsi), "{:?}", host.flags);
    // The first run's stabilisation diagram is the one reported.
    assert_eq!(res.ssi.as_ref().map(|s| s.block_rows), Some(60));

    let without = IdentifyOptions {
        partner_search: None,
        ..with
    };
    let (_, res) = identified(25, &without);
    assert!(mode_near(&res, truth[2].frequency_hz, 0.05).is_none());
    let host = mode_near(&res, truth[3].frequency_hz, 0.01).expect("the saddle mode");
    assert!(host.has(ModeFlag::UnresolvedPartner), "{:?}", host.flags);
}
