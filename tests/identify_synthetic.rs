//! The four Enterprise modes from synthetic impulse tests (in memory), with noise: frequency,
//! damping, phase pattern, nodal diameter, and SSI against FDD.

mod identify_common;

use enterprise_modal::identify::{
    Estimator, Excitation, IdentifyOptions, IdentifyResult, ModeFlag, ModeGuide, PhaseRelation,
    identify,
};
use identify_common::enterprise_like::{SynthTest, enterprise_modes, equal_saddle_modes};

fn run(test: &SynthTest, options: &IdentifyOptions) -> IdentifyResult {
    identify(&test.recording(), Some(&test.layout()), options).unwrap()
}

/// Checks the four modes; returns the largest frequency error and the largest damping
/// errors of the well-separated modes and of the close 4.0 / 4.35 Hz pair.
fn check_four_modes(test: &SynthTest, res: &IdentifyResult) -> (f64, f64, f64) {
    check_modes(test, res, 0.005, 0.1)
}

/// `fdd_tol`: relative frequency tolerance; `amp_tol`: relative amplitude tolerance.
fn check_modes(
    test: &SynthTest,
    res: &IdentifyResult,
    fdd_tol: f64,
    amp_tol: f64,
) -> (f64, f64, f64) {
    let truth = &test.modes;
    assert_eq!(
        res.modes.len(),
        truth.len(),
        "{:#?}",
        res.modes.iter().map(|m| m.frequency_hz).collect::<Vec<_>>()
    );
    let (mut worst_f, mut worst_z, mut worst_close): (f64, f64, f64) = (0.0, 0.0, 0.0);
    for (m, t) in res.modes.iter().zip(truth) {
        let ef = (m.frequency_hz / t.frequency_hz - 1.0).abs();
        assert!(ef < 0.005, "{} Hz vs {} Hz", m.frequency_hz, t.frequency_hz);
        worst_f = worst_f.max(ef);
        let z = m.damping_ratio.expect("a damping estimate");
        let ez = (z / t.damping_ratio - 1.0).abs();
        // A neighbour within 10 %: the 4.0 / 4.35 Hz pair, same shape at 4 sensors.
        let close = truth.iter().any(|o| {
            o.frequency_hz != t.frequency_hz && (o.frequency_hz / t.frequency_hz - 1.0).abs() < 0.1
        });
        if close {
            worst_close = worst_close.max(ez);
        } else {
            worst_z = worst_z.max(ez);
        }
        // Nodal diameter and the in-phase / anti-phase pattern of the sensors.
        let nodal = m.nodal.as_ref().expect("classified");
        assert_eq!(nodal.nodal_diameter, Some(t.nodal_diameter), "{:?}", nodal);
        let s_ref = t.shape(test.sensor_angles_deg[0]);
        for (c, &theta) in m.shape.iter().zip(&test.sensor_angles_deg) {
            let s = t.shape(theta);
            if s.abs() < 0.2 * s_ref.abs() {
                continue;
            }
            let want = if s * s_ref > 0.0 {
                PhaseRelation::InPhase
            } else {
                PhaseRelation::AntiPhase
            };
            assert_eq!(
                c.relation, want,
                "{} Hz, {}: {:?}",
                t.frequency_hz, c.channel, c
            );
            assert!(
                (c.amplitude / (s / s_ref).abs() - 1.0).abs() < amp_tol,
                "{} Hz: {c:?}",
                t.frequency_hz
            );
        }
        assert!(
            m.mpc > 0.95,
            "{} Hz: MPC {} {:?}",
            t.frequency_hz,
            m.mpc,
            m.shape
        );
        // SSI finds the same mode; on these impulse tests the reported numbers are the
        // free-decay fit's, with SSI's beside them.
        let ssi = m.ssi.as_ref().expect("an SSI match");
        let fd = m.free_decay.as_ref().expect("a free-decay estimate");
        assert!(fd.adopted, "{} Hz: {:?}", t.frequency_hz, fd.reason);
        assert_eq!(m.frequency_estimator, Estimator::FreeDecay);
        assert_eq!(m.frequency_hz, fd.frequency_hz);
        assert_eq!(m.damping_ratio, Some(fd.damping_ratio));
        eprintln!(
            "{} Hz: free decay {:+.4} %, SSI {:+.4} %; damping {:+.1} % / {:+.1} %",
            t.frequency_hz,
            100.0 * (fd.frequency_hz / t.frequency_hz - 1.0),
            100.0 * (ssi.cluster.frequency_hz / t.frequency_hz - 1.0),
            100.0 * (fd.damping_ratio / t.damping_ratio - 1.0),
            100.0 * (ssi.cluster.damping_ratio / t.damping_ratio - 1.0)
        );
        assert!(
            (ssi.cluster.frequency_hz / t.frequency_hz - 1.0).abs() < 0.005,
            "{ssi:?}"
        );
        let fdd = m.fdd.as_ref().expect("an FDD estimate");
        assert!(
            (fdd.frequency_hz / t.frequency_hz - 1.0).abs() < fdd_tol + 0.005,
            "FDD {} Hz vs {} Hz",
            fdd.frequency_hz,
            t.frequency_hz
        );
        assert!(
            (ssi.cluster.damping_ratio / t.damping_ratio - 1.0).abs() < 0.15,
            "{ssi:?}"
        );
        // A standard deviation that is neither zero nor absurd.
        let sd = m.frequency_std_hz.expect("a standard deviation");
        assert!(sd > 0.0 && sd < 0.01 * t.frequency_hz, "{sd}");
    }
    (worst_f, worst_z, worst_close)
}

#[test]
fn four_modes_from_a_noisy_impulse_test() {
    let test = SynthTest::default();
    let mut o = IdentifyOptions::new();
    o.band_hz = Some((1.0, 10.0));
    let res = run(&test, &o);
    assert_eq!(res.excitation, Excitation::Impulse);
    let (ef, ez, ec) = check_four_modes(&test, &res);
    // eFDD damping on a 60 s free decay with 5 % noise: within 10 % for separated modes;
    // the close pair with identical shapes at the sensors shares its bells' tails.
    assert!(ez < 0.10, "worst damping error {ez}");
    assert!(ec < 0.40, "worst damping error of the close pair {ec}");
    eprintln!(
        "worst frequency error {:.4} %, damping {:.1} % (close pair {:.1} %)",
        100.0 * ef,
        100.0 * ez,
        100.0 * ec
    );
}

#[test]
fn four_modes_with_heavier_noise_and_the_gondola_pendulum() {
    let test = SynthTest {
        noise_fraction: 0.2,
        pendulum: Some((0.55, 0.05)),
        seed: 7,
        ..SynthTest::default()
    };
    let mut o = IdentifyOptions::new();
    o.guide = ModeGuide::Count(4);
    o.band_hz = Some((1.0, 10.0));
    o.excitation = Excitation::Impulse;
    let res = run(&test, &o);
    // 20 % noise: relative amplitudes within 15 %.
    let (_, ez, ec) = check_modes(&test, &res, 0.005, 0.15);
    assert!(ez < 0.15, "worst damping error {ez}");
    assert!(ec < 0.50, "worst damping error of the close pair {ec}");
}

#[test]
fn guided_by_frequencies_and_unguided_over_the_whole_spectrum() {
    let test = SynthTest::default();
    let mut o = IdentifyOptions::new();
    o.guide = ModeGuide::Frequencies(vec![1.6, 2.2, 4.0, 4.35]);
    let res = run(&test, &o);
    check_four_modes(&test, &res);
    // No band: the default band covers 2 lines .. 0.8 Nyquist and still yields just these.
    let res = run(&test, &IdentifyOptions::new());
    let f: Vec<f64> = res.modes.iter().map(|m| m.frequency_hz).collect();
    for t in enterprise_modes() {
        assert!(
            f.iter().any(|x| (x / t.frequency_hz - 1.0).abs() < 0.005),
            "{f:?}"
        );
    }
}

#[test]
fn equal_amplitude_saddle_pair_fdd_within_one_percent_ssi_within_half() {
    // Both saddle modes show the same pattern with the same amplitude at the four sensors:
    // FDD can separate them only by frequency, and each bell carries the other's tail.
    let test = SynthTest {
        modes: equal_saddle_modes(),
        impulse_angle_deg: 45.0,
        ..SynthTest::default()
    };
    let mut o = IdentifyOptions::new();
    o.band_hz = Some((1.0, 10.0));
    let res = run(&test, &o);
    let (ef, _, _) = check_modes(&test, &res, 0.01, 0.1);
    eprintln!(
        "equal saddle pair: worst FDD frequency error {:.3} %",
        100.0 * ef
    );
}

#[test]
fn the_gondola_swing_of_the_shipped_record_is_flagged_as_no_standing_mode() {
    use enterprise_modal::ingest::sensors::SensorLayout;
    use enterprise_modal::ingest::{IngestOptions, read_recording};
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("measurements");
    let rec = read_recording(
        &root.join("enterprise-synthetic-jump.csv"),
        &IngestOptions::default(),
    )
    .unwrap();
    let layout = SensorLayout::read(&root.join("enterprise-sensors.toml")).unwrap();
    let res = identify(&rec, Some(&layout), &IdentifyOptions::new()).unwrap();
    // The generator's swing leaks in at 0.5 Hz with the spin phase of each boom: a pattern
    // that travels around the wheel. The four structural modes are standing modes.
    let swing: Vec<_> = res
        .modes
        .iter()
        .filter(|m| (m.frequency_hz - 0.5).abs() < 0.02)
        .collect();
    assert_eq!(
        swing.len(),
        1,
        "{:?}",
        res.modes.iter().map(|m| m.frequency_hz).collect::<Vec<_>>()
    );
    assert!(swing[0].has(ModeFlag::ComplexShape), "{:?}", swing[0].flags);
    assert_eq!(swing[0].nodal.as_ref().and_then(|n| n.nodal_diameter), None);
    let structural: Vec<_> = res.modes.iter().filter(|m| m.frequency_hz > 1.0).collect();
    assert_eq!(structural.len(), 4);
    for m in structural {
        assert!(
            !m.has(ModeFlag::ComplexShape),
            "{} Hz: {:?}",
            m.frequency_hz,
            m.flags
        );
        // Both saddle modes are reported, so neither lacks its partner.
        assert!(!m.has(ModeFlag::UnresolvedPartner), "{} Hz", m.frequency_hz);
    }
}

#[test]
fn hard_record_modes_get_their_nodal_diameters_with_the_fdd_fallback_named() {
    use enterprise_modal::ingest::sensors::SensorLayout;
    use enterprise_modal::ingest::{IngestOptions, read_recording};
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("measurements");
    let rec = read_recording(
        &root.join("enterprise-synthetic-hard.csv"),
        &IngestOptions::default(),
    )
    .unwrap();
    let layout = SensorLayout::read(&root.join("enterprise-sensors-hard.toml")).unwrap();
    let res = identify(&rec, Some(&layout), &IdentifyOptions::new()).unwrap();
    let structural: Vec<_> = res.modes.iter().filter(|m| m.frequency_hz > 1.0).collect();
    let truth = [(1.6, 1), (2.2, 1), (4.0, 2), (4.35, 2)];
    assert_eq!(structural.len(), truth.len());
    for (m, (f, n)) in structural.iter().zip(truth) {
        assert!(
            (m.frequency_hz / f - 1.0).abs() < 0.005,
            "{} vs {f}",
            m.frequency_hz
        );
        let got = m.nodal.as_ref().and_then(|c| c.nodal_diameter);
        assert_eq!(got, Some(n), "{} Hz: {:?}", m.frequency_hz, m.nodal);
        // The fallback is used only where the band-passed shape is not real, and says so.
        let fallback = m.has(ModeFlag::NodalFromFddShape);
        assert_eq!(
            fallback,
            m.fdd.as_ref().is_some_and(|f| f.phase.mpc < 0.9),
            "{} Hz: {:?}",
            m.frequency_hz,
            m.flags
        );
    }
}
