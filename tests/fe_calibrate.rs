//! Calibration harness for the Enterprise generator (not a test of correctness): prints the
//! hub-fixed modes and the static deflection for a configuration given as JSON in
//! `ENTERPRISE_CONFIG` (fields of `EnterpriseConfig`, missing ones default).
//! Run: `ENTERPRISE_CONFIG='{"mesh":2}' cargo test --release --test fe_calibrate -- --ignored --nocapture`

mod fe_support;

use enterprise_modal::fe::enterprise::{EnterpriseConfig, generate};
use enterprise_modal::fe::modal::{RingGeometry, classify, max_translation};
use enterprise_modal::fe::{AssemblyOptions, System};

#[test]
#[ignore = "calibration harness: run with --release -- --ignored --nocapture"]
fn calibrate() {
    let mut config = EnterpriseConfig::default();
    if let Ok(json) = std::env::var("ENTERPRISE_CONFIG") {
        let mut v = serde_json::to_value(&config).unwrap();
        let patch: serde_json::Value = serde_json::from_str(&json).unwrap();
        for (k, x) in patch.as_object().unwrap() {
            v[k] = x.clone();
        }
        config = serde_json::from_value(v).unwrap();
    }
    let count: usize = std::env::var("MODES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(12);
    for gondolas in [true, false] {
        let mut c = config.clone();
        c.gondolas = gondolas;
        let model = generate(&c).unwrap();
        let s = System::build(&model, &AssemblyOptions::default()).unwrap();
        let st = s.stats();
        println!(
            "gondolas {gondolas}: nodes {} nominal dofs {} equations {} beams {} bars {} frame mass {:.0} kg",
            st.nodes,
            st.nominal_dofs,
            st.equations,
            st.beams,
            st.bars,
            s.structural_mass_kg()
        );
        let t = std::time::Instant::now();
        let modes = fe_support::subspace_modes(&s, count, 1e-10);
        let sym = model.cyclic_symmetry.clone().unwrap();
        let ring_ids = model.node_set("interface").unwrap().nodes.clone();
        let pos: Vec<[f64; 3]> = ring_ids
            .iter()
            .map(|id| s.coordinates_m()[s.node_index(*id).unwrap()])
            .collect();
        let ring = RingGeometry::new(&sym, &pos).unwrap();
        for (j, f) in modes.frequencies_hz().iter().enumerate() {
            let q: Vec<f64> = modes.vectors.column(j).iter().copied().collect();
            let u = s.expand(&q);
            let tr: Vec<[f64; 3]> = ring_ids
                .iter()
                .map(|id| {
                    let x = u[s.node_index(*id).unwrap()];
                    [x[0], x[1], x[2]]
                })
                .collect();
            let cl = classify(&ring, &tr, max_translation(&s, &q));
            println!(
                "  mode {:2}: {:8.4} Hz  {:14} purity {:.3} ring {:.3}",
                j + 1,
                f,
                cl.label,
                cl.purity,
                cl.ring_participation
            );
        }
        let f = s.gravity_load(model.gravity_m_s2);
        let u = fe_support::static_solve(&s, &f);
        let disp = s.expand(&u);
        let w: Vec<f64> = ring_ids
            .iter()
            .map(|id| disp[s.node_index(*id).unwrap()][2])
            .collect();
        let max = disp.iter().map(|d| d[2].abs()).fold(0.0, f64::max);
        println!(
            "  static gravity: interface uz {:.3} mm (spread {:.1e}), max |uz| {:.3} mm; solve {:.2} s",
            w[0] * 1e3,
            (w.iter().cloned().fold(f64::MIN, f64::max)
                - w.iter().cloned().fold(f64::MAX, f64::min))
                * 1e3,
            max * 1e3,
            t.elapsed().as_secs_f64()
        );
    }
}
