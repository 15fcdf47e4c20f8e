//! The Enterprise wheel model: counts, cyclic symmetry (degenerate pairs), supports, the
//! sparse solver against independent solvers, and (heavy, release) the calibrated hub-fixed
//! mode pattern and static deflection of the default mesh.

mod fe_support;

use enterprise_modal::eigen::modal_analysis::classify_modes;
use enterprise_modal::eigen::{self, LanczosOptions, ModeSet};
use enterprise_modal::fe::enterprise::{EnterpriseConfig, generate, groups, names};
use enterprise_modal::fe::modal::ModeKind;
use enterprise_modal::fe::{AssemblyOptions, Model, System};
use fe_support::rel;

mod support;

use support::coarse_config as coarse;

fn lanczos(system: &System, count: usize) -> ModeSet {
    let k = system.stiffness();
    let m = system.mass();
    eigen::shift_invert_lanczos(
        k.as_ref(),
        m.as_ref(),
        &LanczosOptions::lowest(count).unwrap(),
    )
    .unwrap()
}

fn kinds(model: &Model, system: &System, modes: &ModeSet) -> Vec<(ModeKind, usize)> {
    classify_modes(model, system, modes)
        .unwrap()
        .expect("the Enterprise model declares cyclic symmetry")
        .into_iter()
        .map(|c| (c.kind, c.nodal_diameters))
        .collect()
}

#[test]
fn default_mesh_counts_match_the_paper_scale() {
    let model = generate(&EnterpriseConfig::default()).unwrap();
    let s = System::build(&model, &AssemblyOptions::default()).unwrap();
    let st = s.stats();
    // The paper: 2,766 nodes / 16,596 DOF. Ours: 2,783 nodes / 16,698 nominal DOF.
    assert_eq!(st.nodes, 2783);
    assert_eq!(st.nominal_dofs, 16_698);
    assert_eq!(st.beams, 3140);
    assert_eq!(st.bars, 200);
    assert_eq!(st.point_masses, 40);
    // Hub fixed: bearing node fixed (6), remote points and boom roots slaved (42 nodes).
    assert_eq!(st.fixed_dofs, 6);
    assert_eq!(st.slave_dofs, 6 * 42);
    assert_eq!(st.unused_dofs, 0);
    assert_eq!(st.equations, 16_698 - 6 - 252);
    assert!(
        rel(s.structural_mass_kg(), 3899.5) < 1e-3,
        "{}",
        s.structural_mass_kg()
    );
}

/// 20-fold symmetry with rigid, symmetric supports: the n = 1 and n = 2 pairs are degenerate.
#[test]
fn cyclic_symmetry_gives_degenerate_pairs() {
    let model = generate(&coarse()).unwrap();
    let s = System::build(&model, &AssemblyOptions::default()).unwrap();
    let modes = lanczos(&s, 8);
    let f = modes.frequencies_hz();
    let k = kinds(&model, &s, &modes);
    assert_eq!(k[0], (ModeKind::Torsion, 0), "{k:?}");
    assert_eq!(
        &k[1..5],
        &[
            (ModeKind::Bending, 1),
            (ModeKind::Bending, 1),
            (ModeKind::Bending, 2),
            (ModeKind::Bending, 2)
        ],
        "{k:?}"
    );
    for p in [1, 3] {
        let split = rel(f[p + 1], f[p]);
        println!(
            "pair {}-{}: {:.6} / {:.6} Hz, split {split:.1e}",
            p + 1,
            p + 2,
            f[p],
            f[p + 1]
        );
        assert!(split < 1e-6, "pair {p}: {} {}", f[p], f[p + 1]);
    }
    // The umbrella and torsion modes are single.
    assert!(rel(f[1], f[0]) > 1e-2);
}

/// The sparse shift-invert Lanczos agrees with two dense solvers (eigen::dense_eigen and the
/// independent nalgebra solver of tests/fe_support) on a small wheel.
#[test]
fn sparse_and_dense_solvers_agree_on_a_small_wheel() {
    let model = support::small_wheel();
    let s = System::build(&model, &AssemblyOptions::default()).unwrap();
    let sparse = lanczos(&s, 10);
    let dense = fe_support::dense_modes(&s);
    let k = s.stiffness();
    let m = s.mass();
    let dense2 = eigen::dense_eigen(k.as_ref(), m.as_ref()).unwrap();
    for j in 0..10 {
        let a = sparse.eigenvalues[j];
        assert!(
            rel(a, dense.eigenvalues[j]) < 1e-9,
            "mode {j}: {a} vs {}",
            dense.eigenvalues[j]
        );
        assert!(
            rel(a, dense2.eigenvalues[j]) < 1e-9,
            "mode {j}: {a} vs {}",
            dense2.eigenvalues[j]
        );
    }
    assert!(sparse.sturm.unwrap().passed());
}

/// Finite main-beam stiffnesses let the wheel rock: the n = 1 pair drops and splits (torsion
/// about x and bending about y differ), the n = 2 pair does not load the hub and stays.
#[test]
fn main_beam_springs_split_the_one_nodal_diameter_pair() {
    let mut model = generate(&coarse()).unwrap();
    let rigid = System::build(&model, &AssemblyOptions::default()).unwrap();
    let f_rigid = lanczos(&rigid, 6).frequencies_hz();
    support::spring_the_main_beam(&mut model, 2.0e7, 5.0e7);
    let s = System::build(&model, &AssemblyOptions::default()).unwrap();
    let modes = lanczos(&s, 8);
    let f = modes.frequencies_hz();
    let k = kinds(&model, &s, &modes);
    println!("rigid {f_rigid:?}\nsprung {f:?}\n{k:?}");
    let n1: Vec<f64> = (0..8)
        .filter(|&j| k[j] == (ModeKind::Bending, 1))
        .map(|j| f[j])
        .collect();
    let n2: Vec<f64> = (0..8)
        .filter(|&j| k[j] == (ModeKind::Bending, 2))
        .map(|j| f[j])
        .collect();
    assert_eq!(n1.len(), 2, "{k:?}");
    assert!(
        n1[0] < 0.8 * f_rigid[1] && n1[1] < 0.9 * f_rigid[1],
        "{n1:?} vs {}",
        f_rigid[1]
    );
    assert!(
        rel(n1[1], n1[0]) > 0.05,
        "the rocking pair should split: {n1:?}"
    );
    assert_eq!(n2.len(), 2);
    assert!(rel(n2[0], f_rigid[3]) < 1e-6, "{n2:?} vs {}", f_rigid[3]);
    // The derivative of K with respect to the torsion spring is one diagonal entry.
    let dk = s.stiffness_derivative(names::MAIN_BEAM_TORSION).unwrap();
    assert_eq!(dk.val().iter().filter(|v| **v != 0.0).count(), 1);
}

/// The parked wheel's rest under the tip of boom 0 breaks the cyclic symmetry at the rim: by
/// the mirror symmetry y -> -y that remains, modes antisymmetric about the arm's axis x
/// (sin n theta, a node at the rest) keep their hub-only frequency exactly, their symmetric
/// partners (cos n theta) are stiffened. So the rest splits the n = 2 pair, more the stiffer it
/// is, and saturates when it becomes rigid.
#[test]
fn arm_rest_splits_the_saddle_pair_and_saturates() {
    let sprung = |config: &EnterpriseConfig| {
        let mut model = generate(config).unwrap();
        support::spring_the_main_beam(&mut model, 2.0e7, 5.0e7);
        let s = System::build(&model, &AssemblyOptions::default()).unwrap();
        let modes = lanczos(&s, 8);
        let k = kinds(&model, &s, &modes);
        let f = modes.frequencies_hz();
        let pick = |n: usize| -> Vec<f64> {
            (0..8)
                .filter(|&j| k[j] == (ModeKind::Bending, n))
                .map(|j| f[j])
                .collect()
        };
        (pick(1), pick(2), model)
    };
    let (n1_free, n2_free, _) = sprung(&coarse());
    assert_eq!(n2_free.len(), 2);
    assert!(rel(n2_free[1], n2_free[0]) < 1e-8, "{n2_free:?}");
    let mut splits = Vec::new();
    for k in [1.0e5, 1.0e6, 1.0e7, f64::INFINITY] {
        let (n1, n2, model) = sprung(&EnterpriseConfig {
            arm_rest_booms: vec![0],
            arm_rest_stiffness_n_m: k,
            ..coarse()
        });
        assert_eq!(model.springs.len(), 2);
        assert_eq!(n2.len(), 2, "k = {k}: {n2:?}");
        // The antisymmetric saddle mode has a node at the rest: unchanged.
        assert!(
            rel(n2[0], n2_free[0]) < 1e-7,
            "k = {k}: {n2:?} vs {n2_free:?}"
        );
        assert!(n2[1] > n2[0]);
        // Rocking about x (main-beam torsion) has a node line through the rest: unchanged;
        // rocking about y lifts boom 0: stiffened.
        assert!(
            rel(n1[0], n1_free[0]) < 1e-7,
            "k = {k}: {n1:?} vs {n1_free:?}"
        );
        assert!(n1[1] > n1_free[1]);
        splits.push(n2[1] / n2[0] - 1.0);
    }
    println!("n = 2 split against the rest stiffness 1e5, 1e6, 1e7, inf N/m: {splits:?}");
    assert!(splits.windows(2).all(|w| w[1] > w[0]), "{splits:?}");
    // Saturation: from 1e7 N/m to rigid the split grows by less than a tenth.
    assert!(splits[3] < 1.1 * splits[2], "{splits:?}");
    assert!(splits[0] > 1e-3, "{splits:?}");
}

/// A free drive (zero stiffness about the axis) turns the torsion mode into a rigid rotation;
/// without the bearing the frame floats freely with exactly six zero modes.
#[test]
fn free_spin_and_free_frame() {
    let mut model = generate(&coarse()).unwrap();
    model.set_parameter(names::DRIVE, 0.0).unwrap();
    let s = System::build(&model, &AssemblyOptions::default()).unwrap();
    let f = lanczos(&s, 3).frequencies_hz();
    assert!(f[0].abs() < 1e-3, "{f:?}");
    assert!(f[1] > 4.0, "{f:?}");

    let model = generate(&coarse()).unwrap();
    let free = System::build(&model, &AssemblyOptions::excluding(&[groups::BEARING])).unwrap();
    let modes = lanczos(&free, 8);
    let zeros = modes.eigenvalues.iter().filter(|l| l.abs() < 1e-6).count();
    assert_eq!(zeros, 6, "{:?}", modes.frequencies_hz());
    assert!(modes.frequencies_hz()[6] > 1.0);
}

#[test]
fn gondolas_lower_the_frequencies_and_can_be_left_out() {
    let model = generate(&coarse()).unwrap();
    let with = System::build(&model, &AssemblyOptions::default()).unwrap();
    let without = System::build(&model, &AssemblyOptions::excluding(&[groups::GONDOLAS])).unwrap();
    let a = lanczos(&with, 3).frequencies_hz();
    let b = lanczos(&without, 3).frequencies_hz();
    assert!(b[1] > 2.0 * a[1], "{a:?} {b:?}");
    // The gondola mass parameter scales the mass linearly: dM/dp has 40 * 3 entries of 0.5.
    let dm = with.mass_derivative(names::GONDOLA_MASS).unwrap();
    let nz: Vec<f64> = dm.val().iter().copied().filter(|v| *v != 0.0).collect();
    assert_eq!(nz.len(), 60, "20 tips x 3 translations");
    assert!(
        nz.iter().all(|v| (*v - 1.0).abs() < 1e-12),
        "two halves per tip"
    );
}

/// The calibrated default (hub fixed, gondolas on): torsion first, the n = 1 pair at 4.44 Hz,
/// the n = 2 pair at 4.51 Hz, then the umbrella mode; static gravity deflection 11.2 mm at the
/// interface points. Also checks the sparse solver against the independent subspace iteration
/// of tests/fe_support at full size.
#[test]
#[ignore = "heavy: run with --release -- --ignored"]
fn calibrated_default_wheel_hub_fixed() {
    let model = generate(&EnterpriseConfig::default()).unwrap();
    let s = System::build(&model, &AssemblyOptions::default()).unwrap();
    let modes = lanczos(&s, 20);
    let f = modes.frequencies_hz();
    let k = kinds(&model, &s, &modes);
    for j in 0..8 {
        println!("mode {}: {:.4} Hz {:?}", j + 1, f[j], k[j]);
    }
    assert_eq!(k[0].0, ModeKind::Torsion);
    assert_eq!(
        &k[1..6],
        &[
            (ModeKind::Bending, 1),
            (ModeKind::Bending, 1),
            (ModeKind::Bending, 2),
            (ModeKind::Bending, 2),
            (ModeKind::Umbrella, 0)
        ]
    );
    assert!(f[0] < 0.7 * f[1]);
    assert!(rel(f[1], 4.44) < 5e-3, "n = 1 at {} Hz", f[1]);
    assert!(rel(f[3], 4.50) < 5e-3, "n = 2 at {} Hz", f[3]);
    for p in [1, 3] {
        assert!(
            rel(f[p + 1], f[p]) < 1e-6,
            "pair split {} {}",
            f[p],
            f[p + 1]
        );
    }
    assert!(modes.sturm.unwrap().passed());
    // Independent solver.
    let sub = fe_support::subspace_modes(&s, 8, 1e-12);
    for j in 0..8 {
        assert!(
            rel(sub.eigenvalues[j], modes.eigenvalues[j]) < 1e-8,
            "mode {j}"
        );
    }
    // Static gravity deflection of the interface points.
    let load = s.gravity_load(model.gravity_m_s2);
    let u = eigen::static_solve(s.stiffness().as_ref(), &load).unwrap();
    let disp = s.expand(&u);
    let w: Vec<f64> = model
        .node_set("interface")
        .unwrap()
        .nodes
        .iter()
        .map(|id| -disp[s.node_index(*id).unwrap()][2])
        .collect();
    println!("static deflection {:.3} mm", w[0] * 1e3);
    assert!(rel(w[0], 11.2e-3) < 0.02, "{} mm", w[0] * 1e3);
    let spread =
        w.iter().cloned().fold(f64::MIN, f64::max) - w.iter().cloned().fold(f64::MAX, f64::min);
    assert!(spread < 1e-9 * w[0], "symmetric load, symmetric deflection");
}

/// The inline generator table the job-file tests use is the library's small wheel.
#[test]
fn the_small_wheel_generator_table_is_the_small_config() {
    let parsed: EnterpriseConfig =
        toml::from_str(&format!("g = {}", support::SMALL_WHEEL_GENERATOR))
            .map(|t: std::collections::BTreeMap<String, EnterpriseConfig>| t["g"].clone())
            .unwrap();
    assert_eq!(parsed, EnterpriseConfig::small());
}
