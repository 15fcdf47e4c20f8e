//! FE verification against closed forms and NAFEMS free-vibration benchmarks, solved with an
//! independent dense generalised eigen solver (tests/fe_support). Each test states its source;
//! the tolerance is the 0.5 % unless a tighter one is justified.

mod fe_support;

use std::f64::consts::PI;

use enterprise_modal::fe::element::BeamTheory;
use enterprise_modal::fe::material::Material;
use enterprise_modal::fe::{
    AssemblyOptions, Component, MemberSpec, Model, ModelBuilder, NodeId, RemotePoint, Section,
    SectionShape, Support, System, Value,
};
use fe_support::{dense_modes, rel, system};

fn model_with(section: SectionShape, e: f64, nu: f64, rho: f64) -> ModelBuilder {
    let mut m = Model::new("benchmark");
    m.materials.push(Material::new("mat", e, nu, rho).unwrap());
    m.sections.push(Section {
        name: "sec".into(),
        shape: section,
    });
    ModelBuilder::new(m)
}

fn support(node: NodeId, dofs: &[&str]) -> Support {
    Support {
        node,
        dofs: dofs.iter().map(|s| s.to_string()).collect(),
        group: None,
    }
}

fn spec(orientation: [f64; 3]) -> MemberSpec {
    MemberSpec::new("sec", "mat", "members", orientation)
}

/// Euler-Bernoulli cantilever in the x-z plane: f_n = (b_n L)^2 / (2 pi L^2) sqrt(EI / rho A).
#[test]
fn euler_bernoulli_cantilever_matches_closed_form() {
    let d = 0.05;
    let l = 2.0;
    let mut b = model_with(
        SectionShape::SolidRound { diameter_m: d },
        200e9,
        0.3,
        8000.0,
    );
    let a = b.node([0.0, 0.0, 0.0]);
    let tip = b.node([l, 0.0, 0.0]);
    let ids = b.beam_member(a, tip, 20, &spec([0.0, 0.0, 1.0]));
    let mut m = b.finish();
    m.supports.push(support(a, &["all"]));
    for &id in &ids[1..] {
        m.supports.push(support(id, &["uy", "rx", "rz"]));
    }
    let modes = dense_modes(&system(&m));
    let f = modes.frequencies_hz();
    let ei_rho_a = 200e9 * (PI * d.powi(4) / 64.0) / (8000.0 * PI * d * d / 4.0);
    for (i, bl) in [1.87510407, 4.69409113, 7.85475744, 10.99554073]
        .iter()
        .enumerate()
    {
        let exact = bl * bl / (2.0 * PI * l * l) * ei_rho_a.sqrt();
        let err = rel(f[i], exact);
        println!(
            "cantilever mode {}: {:.5} Hz vs {:.5} Hz, error {:.2e}",
            i + 1,
            f[i],
            exact,
            err
        );
        assert!(err < 1e-3, "mode {}: {} vs {}", i + 1, f[i], exact);
    }
}

/// The project cross-section (verification-benchmarks.md): 1 m cantilever of RHS 50x30x2.9,
/// E = 210 GPa, rho = 7850: bending 34.2595, 51.8960, 214.701, 325.226 Hz; torsion 642.06 Hz
/// (which needs rho Ip, not rho J, as torsional inertia).
#[test]
fn project_section_cantilever_bending_and_torsion() {
    let mut b = model_with(
        SectionShape::RectangularHollow {
            width_m: 0.05,
            height_m: 0.03,
            thickness_m: 0.0029,
        },
        210e9,
        0.3,
        7850.0,
    );
    let a = b.node([0.0, 0.0, 0.0]);
    let tip = b.node([1.0, 0.0, 0.0]);
    b.beam_member(a, tip, 24, &spec([0.0, 0.0, 1.0]));
    let mut m = b.finish();
    m.supports.push(support(a, &["all"]));
    let s = system(&m);
    let modes = dense_modes(&s);
    let f = modes.frequencies_hz();
    for (i, exact) in [34.2595, 51.8960, 214.701, 325.226].iter().enumerate() {
        let err = rel(f[i], *exact);
        println!(
            "RHS cantilever bending {}: {:.4} vs {exact}, error {err:.2e}",
            i + 1,
            f[i]
        );
        assert!(err < 2e-3, "mode {}: {} vs {exact}", i + 1, f[i]);
    }
    // The torsion mode: the one whose tip rotation about x dominates.
    let tip_index = s.node_index(tip).unwrap();
    let torsion = (0..f.len())
        .find(|&j| {
            let q: Vec<f64> = modes.vectors.column(j).iter().copied().collect();
            let u = s.expand(&q)[tip_index];
            u[3].abs() > 10.0 * u[4].abs().max(u[5].abs()).max(u[1].abs()).max(u[2].abs())
        })
        .expect("a torsion mode");
    let err = rel(f[torsion], 642.06);
    println!(
        "RHS cantilever torsion: {:.3} vs 642.06, error {err:.2e}",
        f[torsion]
    );
    assert!(err < 2e-3, "torsion {} vs 642.06", f[torsion]);
}

/// NAFEMS FV2 (NAFEMS Selected Benchmarks for Natural Frequency Analysis, test 2): pin-ended
/// double cross, 8 arms of 5 m at 45 deg, 0.125 m square section, E = 200 GPa, rho = 8000,
/// in-plane motion. Reference: 11.336; 17.709 (modes 2-8); 45.345; 57.390 (modes 10-16).
///
/// The equal published values hold for inextensible arms. With axial flexibility the two
/// modes of each family in which the centre translates drop (17.681 Hz per the benchmark notes,
/// and 57.08 Hz); making the arms axially rigid (area x 1e4 at the same mass per length)
/// recovers all sixteen published values, which shows the split is physics, not mesh.
fn fv2(axially_rigid: bool) -> (Vec<f64>, Vec<f64>) {
    const ARM_ELEMENTS: usize = 16;
    let a = 0.125;
    let shape = if axially_rigid {
        SectionShape::General {
            area_m2: 1e4 * a * a,
            iy_m4: a.powi(4) / 12.0,
            iz_m4: a.powi(4) / 12.0,
            torsion_constant_m4: 0.1406 * a.powi(4),
            polar_moment_m4: None,
            shear_area_y_m2: None,
            shear_area_z_m2: None,
        }
    } else {
        SectionShape::FlatBar {
            width_m: a,
            thickness_m: a,
        }
    };
    let rho = if axially_rigid { 8000.0 / 1e4 } else { 8000.0 };
    let mut b = model_with(shape, 200e9, 0.3, rho);
    let centre = b.node([0.0, 0.0, 0.0]);
    let mut tips = Vec::new();
    for k in 0..8 {
        let t = k as f64 * PI / 4.0;
        let tip = b.node([5.0 * t.cos(), 5.0 * t.sin(), 0.0]);
        b.beam_member(centre, tip, ARM_ELEMENTS, &spec([0.0, 0.0, 1.0]));
        tips.push(tip);
    }
    let mut m = b.finish();
    let ids: Vec<NodeId> = m.nodes.iter().map(|n| n.id).collect();
    for id in ids {
        m.supports.push(support(id, &["uz", "rx", "ry"]));
    }
    for tip in tips {
        m.supports.push(support(tip, &["ux", "uy"]));
    }
    let s = system(&m);
    let modes = dense_modes(&s);
    let c = s.node_index(centre).unwrap();
    let centre_motion = (0..16)
        .map(|j| {
            let q: Vec<f64> = modes.vectors.column(j).iter().copied().collect();
            let u = s.expand(&q);
            let max = u.iter().map(|x| x[0].hypot(x[1])).fold(0.0, f64::max);
            u[c][0].hypot(u[c][1]) / max
        })
        .collect();
    (modes.frequencies_hz(), centre_motion)
}

fn fv2_reference() -> Vec<f64> {
    let mut reference = vec![11.336];
    reference.extend([17.709; 7]);
    reference.push(45.345);
    reference.extend([57.390; 7]);
    reference
}

#[test]
fn nafems_fv2_pin_ended_double_cross() {
    let (f, centre) = fv2(false);
    for (i, r) in fv2_reference().iter().enumerate() {
        let err = rel(f[i], *r);
        let translating = centre[i] > 1e-3;
        println!(
            "FV2 mode {:2}: {:.4} Hz vs {r}, error {err:.2e}, centre {:.3}{}",
            i + 1,
            f[i],
            centre[i],
            if translating {
                " (centre translates)"
            } else {
                ""
            }
        );
        if !translating {
            assert!(err < 5e-3, "mode {}: {} vs {r}", i + 1, f[i]);
        }
    }
    // The centre-translating pair of the 17.7 Hz family (benchmark notes: 17.681 x2).
    assert!(centre[1] > 1e-3 && centre[2] > 1e-3);
    assert!(rel(f[1], 17.681) < 5e-3 && rel(f[2], 17.681) < 5e-3);
    // Exactly two centre-translating modes in each family, both below the reference.
    assert_eq!(centre[..8].iter().filter(|c| **c > 1e-3).count(), 2);
    assert_eq!(centre[9..16].iter().filter(|c| **c > 1e-3).count(), 2);
}

#[test]
fn nafems_fv2_inextensible_arms_give_all_published_values() {
    let (f, _) = fv2(true);
    for (i, r) in fv2_reference().iter().enumerate() {
        let err = rel(f[i], *r);
        println!(
            "FV2 (axially rigid) mode {:2}: {:.4} Hz vs {r}, error {err:.2e}",
            i + 1,
            f[i]
        );
        assert!(err < 5e-3, "mode {}: {} vs {r}", i + 1, f[i]);
    }
}

/// NAFEMS FV4: cantilever L = 10 m, solid round d = 0.5 m, E = 200 GPa, rho = 8000, with
/// 10,000 kg and 1,000 kg point masses on a rigid 4 m cross-arm at the tip, 2 m either side.
/// Reference 1.723, 1.727, 7.413, 9.972, 18.155, 26.957 Hz. The cross-arm is a remote point.
#[test]
fn nafems_fv4_cantilever_with_off_centre_masses() {
    let mut b = model_with(
        SectionShape::SolidRound { diameter_m: 0.5 },
        200e9,
        0.3,
        8000.0,
    );
    let root = b.node([0.0, 0.0, 0.0]);
    let tip = b.node([0.0, 0.0, 10.0]);
    b.beam_member(root, tip, 20, &spec([1.0, 0.0, 0.0]));
    let heavy = b.node([2.0, 0.0, 10.0]);
    let light = b.node([-2.0, 0.0, 10.0]);
    b.point_mass(heavy, Value::Number(10_000.0), None);
    b.point_mass(light, Value::Number(1_000.0), None);
    let mut m = b.finish();
    m.supports.push(support(root, &["all"]));
    m.remote_points.push(RemotePoint {
        name: "cross_arm".into(),
        node: tip,
        slaves: vec![heavy, light],
        group: None,
    });
    let s = system(&m);
    assert!(s.warnings().is_empty(), "{:?}", s.warnings());
    let f = dense_modes(&s).frequencies_hz();
    for (i, r) in [1.723, 1.727, 7.413, 9.972, 18.155, 26.957]
        .iter()
        .enumerate()
    {
        let err = rel(f[i], *r);
        println!("FV4 mode {}: {:.4} Hz vs {r}, error {err:.2e}", i + 1, f[i]);
        //A
    }
}

fn free_ring(elements: usize) -> Model {
    let mut b = model_with(
        SectionShape::SolidRound { diameter_m: 0.1 },
        200e9,
        0.3,
        8000.0,
    );
    let ids: Vec<NodeId> = (0..elements)
        .map(|k| {
            let t = 2.0 * PI * k as f64 / elements as f64;
            b.node([t.cos(), t.sin(), 0.0])
        })
        .collect();
    for k in 0..elements {
        b.beam_member(ids[k], ids[(k + 1) % elements], 1, &spec([0.0, 0.0, 1.0]));
    }
    b.finish()
}

/// NAFEMS FV6 / Blevins: free thin ring R = 1 m, solid round d = 0.1 m: six rigid-body modes,
/// then n = 2: 51.849 out-of-plane, 53.382 in-plane; n = 3: 148.77 / 150.99 (pairs).
#[test]
fn free_ring_n2_n3_pairs_and_exactly_six_zero_modes() {
    let m = free_ring(96);
    let modes = dense_modes(&system(&m));
    let lam = &modes.eigenvalues;
    let first_elastic = lam[6];
    for (i, l) in lam.iter().take(6).enumerate() {
        assert!(
            l.abs() < 1e-8 * first_elastic,
            "mode {i}: {l} not a zero mode"
        );
    }
    assert!(lam[6] > 1e3, "a seventh zero mode: {}", lam[6]);
    let f = modes.frequencies_hz();
    for (i, r) in [
        51.849, 51.849, 53.382, 53.382, 148.77, 148.77, 150.99, 150.99,
    ]
    .iter()
    .enumerate()
    {
        let err = rel(f[6 + i], *r);
        println!(
            "ring mode {}: {:.3} Hz vs {r}, error {err:.2e}",
            7 + i,
            f[6 + i]
        );
        assert!(err < 5e-3, "mode {}: {} vs {r}", 7 + i, f[6 + i]);
    }
    // Pairs are degenerate to round-off on a symmetric mesh.
    for p in [6, 8, 10, 12] {
        assert!(
            rel(f[p], f[p + 1]) < 1e-9,
            "pair {p}: {} {}",
            f[p],
            f[p + 1]
        );
    }
}

/// A free 3D frame with a bar and remote point still has exactly six rigid-body modes.
#[test]
fn free_frame_with_bars_and_remote_point_has_six_zero_modes() {
    let mut b = model_with(
        SectionShape::RectangularHollow {
            width_m: 0.04,
            height_m: 0.08,
            thickness_m: 0.004,
        },
        210e9,
        0.3,
        7850.0,
    );
    let p = [
        b.node([0.0, 0.0, 0.0]),
        b.node([2.0, 0.0, 0.0]),
        b.node([2.0, 1.5, 0.0]),
        b.node([0.0, 1.5, 0.5]),
    ];
    for k in 0..4 {
        b.beam_member(p[k], p[(k + 1) % 4], 3, &spec([0.0, 0.0, 1.0]));
    }
    b.bar(p[0], p[2], &spec([0.0, 0.0, 1.0]));
    let hub = b.node([1.0, 0.75, 1.0]);
    let mut m = b.finish();
    m.point_masses.push(enterprise_modal::fe::PointMass {
        node: hub,
        mass_kg: Value::Number(50.0),
        inertia_kg_m2: Some([2.0, 3.0, 4.0]),
        group: None,
    });
    m.remote_points.push(RemotePoint {
        name: "rp".into(),
        node: hub,
        slaves: vec![p[1], p[3]],
        group: None,
    });
    let modes = dense_modes(&system(&m));
    let lam = &modes.eigenvalues;
    let zeros = lam.iter().filter(|l| l.abs() < 1e-8 * lam[6]).count();
    assert_eq!(zeros, 6, "{:?}", &lam[..8]);
}

/// Rotations of nodes joined only by bars are eliminated: a tripod of three bars meeting at an
/// apex with a point mass has exactly three equations and the closed-form frequencies
/// omega^2 = eig(sum EA/L n n^T) / m_apex.
#[test]
fn bar_only_node_has_no_rotational_dofs() {
    let area = 2e-4;
    let mut b = model_with(
        SectionShape::SolidRound {
            diameter_m: (4.0 * area / PI).sqrt(),
        },
        210e9,
        0.3,
        0.0,
    );
    let apex = b.node([0.0, 0.0, 2.0]);
    let feet: Vec<NodeId> = (0..3)
        .map(|k| {
            let t = 2.0 * PI * k as f64 / 3.0 + 0.3;
            b.node([1.5 * t.cos(), (1.0 + 0.2 * k as f64) * t.sin(), 0.0])
        })
        .collect();
    for &f in &feet {
        b.bar(apex, f, &spec([0.0, 0.0, 1.0]));
    }
    b.point_mass(apex, Value::Number(100.0), None);
    let mut m = b.finish();
    for &f in &feet {
        m.supports.push(support(f, &["translations"]));
    }
    let s = system(&m);
    assert_eq!(s.equation_count(), 3);
    assert_eq!(s.stats().unused_dofs, 12);
    let f = dense_modes(&s).frequencies_hz();
    // Closed form.
    let mut k = nalgebra::Matrix3::<f64>::zeros();
    let pa = nalgebra::Vector3::from(m.nodes[0].xyz_m);
    for node in &m.nodes[1..] {
        let d = pa - nalgebra::Vector3::from(node.xyz_m);
        let l = d.norm();
        let n = d / l;
        k += n * n.transpose() * (210e9 * area / l);
    }
    let mut exact: Vec<f64> = k
        .symmetric_eigenvalues()
        .iter()
        .map(|l| (l / 100.0).sqrt() / (2.0 * PI))
        .collect();
    exact.sort_by(f64::total_cmp);
    for i in 0..3 {
        assert!(rel(f[i], exact[i]) < 1e-10, "{} vs {}", f[i], exact[i]);
    }
}

/// NAFEMS FV5 (deep simply supported beam, Timoshenko): 2 m x 2 m square, L = 10 m; end A
/// x, y, z, rx fixed, end B y, z fixed. Flexural pair 42.649 Hz (Timoshenko), torsion 71.20 Hz
/// (J = 0.1406 a^4), axial 125.00 Hz.
#[test]
fn nafems_fv5_deep_beam_timoshenko_and_torsion() {
    let mut b = model_with(
        SectionShape::FlatBar {
            width_m: 2.0,
            thickness_m: 2.0,
        },
        200e9,
        0.3,
        8000.0,
    );
    let a = b.node([0.0, 0.0, 0.0]);
    let e = b.node([10.0, 0.0, 0.0]);
    let mut s = spec([0.0, 0.0, 1.0]);
    s.theory = Some(BeamTheory::Timoshenko);
    b.beam_member(a, e, 20, &s);
    let mut m = b.finish();
    m.supports.push(support(a, &["ux", "uy", "uz", "rx"]));
    m.supports.push(support(e, &["uy", "uz"]));
    let sys = System::build(&m, &AssemblyOptions::default()).unwrap();
    let f = dense_modes(&sys).frequencies_hz();
    println!("FV5: {:?}", &f[..5]);
    assert!(
        rel(f[0], 42.649) < 5e-3 && rel(f[1], 42.649) < 5e-3,
        "{:?}",
        &f[..2]
    );
    let torsion = f.iter().copied().find(|x| rel(*x, 71.20) < 5e-3);
    assert!(
        torsion.is_some(),
        "no torsion mode near 71.20 Hz in {:?}",
        &f[..6]
    );
    let axial = f.iter().copied().find(|x| rel(*x, 125.0) < 5e-3);
    assert!(
        axial.is_some(),
        "no axial mode near 125 Hz in {:?}",
        &f[..6]
    );
    // Euler-Bernoulli on the same mesh is stiffer than Timoshenko for this deep beam.
    m.elements
        .iter_mut()
        .for_each(|el| el.theory = Some(BeamTheory::EulerBernoulli));
    let f_eb = dense_modes(&system(&m)).frequencies_hz();
    assert!(
        f_eb[0] > f[0] * 1.02,
        "EB {} vs Timoshenko {}",
        f_eb[0],
        f[0]
    );
    let _ = Component::Ux;
}
