//! Verification of the Guyan and Craig-Bampton reductions on small models with closed forms
//! or an independent computation, the supports attached after the reduction, the static
//! check, the sidecar round trip and the error paths.

mod support;

use enterprise_modal::eigen::dense_eigen;
use enterprise_modal::fe::builder::{MemberSpec, ModelBuilder};
use enterprise_modal::fe::element::BeamTheory;
use enterprise_modal::fe::enterprise::{EnterpriseConfig, generate, names};
use enterprise_modal::fe::{AssemblyOptions, Material, Model, Section, SectionShape, System};
use enterprise_modal::reduce::check::{CheckOptions, frequency_study, static_check};
use enterprise_modal::reduce::{
    CraigBamptonOptions, Frame, FrameOptions, Method, ReducedModel, craig_bampton, guyan,
};
use enterprise_modal::report::reduce::{read_reduced_model, write_reduced_model};
use faer::Mat;

const DIAMETER_M: f64 = 0.06;

/// A straight beam along x from 0 to `length_m`, `elements` Euler-Bernoulli elements of a
/// solid round section, free-free; returns the model and the end node ids.
fn beam(length_m: f64, elements: usize) -> (Model, u64, u64) {
    let mut m = Model::new("beam");
    m.beam_theory = BeamTheory::EulerBernoulli;
    m.materials.push(Material::steel("steel"));
    m.sections.push(Section {
        name: "round".into(),
        shape: SectionShape::SolidRound {
            diameter_m: DIAMETER_M,
        },
    });
    let mut b = ModelBuilder::new(m);
    let a = b.named_node([0.0, 0.0, 0.0], "end_a");
    let z = b.named_node([length_m, 0.0, 0.0], "end_b");
    b.beam_member(
        a,
        z,
        elements,
        &MemberSpec::new("round", "steel", "beam", [0.0, 0.0, 1.0]),
    );
    (b.finish(), a, z)
}

fn boundary_equations(system: &System, nodes: &[u64]) -> Vec<usize> {
    let mut eqs = Vec::new();
    for &id in nodes {
        let n = system.node_index(id).unwrap();
        for c in enterprise_modal::fe::Component::ALL {
            if let Some(eq) = system.dofs().equation(n, c) {
                eqs.push(eq);
            }
        }
    }
    eqs
}

/// The closed-form 12 x 12 Euler-Bernoulli stiffness of a beam along x (Przemieniecki,
/// *Theory of Matrix Structural Analysis*, eq. 5.126), DOFs u, v, w, rx, ry, rz per node.
fn beam_stiffness_closed_form(length_m: f64) -> Mat<f64> {
    let e = 210.0e9;
    let g = e / (2.0 * 1.3);
    let d = DIAMETER_M;
    let a = std::f64::consts::PI * d * d / 4.0;
    let i = std::f64::consts::PI * d.powi(4) / 64.0;
    let j = 2.0 * i;
    let l = length_m;
    let mut k = Mat::<f64>::zeros(12, 12);
    let mut set = |r: usize, c: usize, v: f64| {
        k[(r, c)] = v;
        k[(c, r)] = v;
    };
    let (ea, gj, ei) = (e * a / l, g * j / l, e * i);
    set(0, 0, ea);
    set(6, 6, ea);
    set(0, 6, -ea);
    set(3, 3, gj);
    set(9, 9, gj);
    set(3, 9, -gj);
    // Bending in x-y (v, rz).
    let (b1, b2, b3, b4) = (
        12.0 * ei / l.powi(3),
        6.0 * ei / l.powi(2),
        4.0 * ei / l,
        2.0 * ei / l,
    );
    set(1, 1, b1);
    set(7, 7, b1);
    set(1, 7, -b1);
    set(1, 5, b2);
    set(1, 11, b2);
    set(5, 7, -b2);
    set(7, 11, -b2);
    set(5, 5, b3);
    set(11, 11, b3);
    set(5, 11, b4);
    // Bending in x-z (w, ry): opposite sign of the coupling terms.
    set(2, 2, b1);
    set(8, 8, b1);
    set(2, 8, -b1);
    set(2, 4, -b2);
    set(2, 10, -b2);
    set(4, 8, b2);
    set(8, 10, b2);
    set(4, 4, b3);
    set(10, 10, b3);
    set(4, 10, b4);
    k
}

fn assert_close_scaled(a: &Mat<f64>, b: &Mat<f64>, tol: f64, what: &str) {
    assert_eq!(a.nrows(), b.nrows());
    for i in 0..a.nrows() {
        for j in 0..a.ncols() {
            let scale = (a[(i, i)].abs() * a[(j, j)].abs()).sqrt().max(1e-300);
            assert!(
                (a[(i, j)] - b[(i, j)]).abs() <= tol * scale,
                "{what}[{i},{j}]: {} vs {}",
                a[(i, j)],
                b[(i, j)]
            );
        }
    }
}

#[test]
fn guyan_of_a_beam_onto_its_ends_is_the_exact_static_stiffness() {
    // Cubic Hermite shapes are exact static solutions of an Euler-Bernoulli beam, so static
    // condensation of a chain of elements onto its ends must give the single-beam stiffness
    // exactly (and the consistent mass of one element of the whole length).
    let l = 2.4;
    let (model, a, z) = beam(l, 8);
    let s = System::build(&model, &AssemblyOptions::default()).unwrap();
    let k = s.stiffness();
    let m = s.mass();
    let r = guyan(k.as_ref(), m.as_ref(), &boundary_equations(&s, &[a, z])).unwrap();
    assert_eq!(r.method, Method::Guyan);
    assert_eq!(r.dim(), 12);
    assert_close_scaled(&r.stiffness, &beam_stiffness_closed_form(l), 1e-10, "K");
    let (one, a1, z1) = beam(l, 1);
    let s1 = System::build(&one, &AssemblyOptions::default()).unwrap();
    let order = boundary_equations(&s1, &[a1, z1]);
    let m1 = s1.mass().to_dense();
    let m1 = Mat::from_fn(12, 12, |i, j| m1[(order[i], order[j])]);
    assert_close_scaled(&r.mass, &m1, 1e-10, "M");
}

fn dense_frequencies(k: &Mat<f64>, m: &Mat<f64>) -> Vec<f64> {
    enterprise_modal::eigen::dense_eigen_matrices(k.as_ref(), m.as_ref())
        .unwrap()
        .frequencies_hz()
}

/// A small free 3D frame: a 2 x 2 x 1 m box of beams, 3 elements per edge.
fn box_frame() -> (Model, Vec<u64>) {
    let mut m = Model::new("box");
    m.materials.push(Material::steel("steel"));
    m.sections.push(Section {
        name: "rhs".into(),
        shape: SectionShape::RectangularHollow {
            width_m: 0.05,
            height_m: 0.08,
            thickness_m: 0.004,
        },
    });
    let mut b = ModelBuilder::new(m);
    let mut corners = Vec::new();
    for &(x, y, z) in &[
        (0.0, 0.0, 0.0),
        (2.0, 0.0, 0.0),
        (2.0, 2.0, 0.0),
        (0.0, 2.0, 0.0),
        (0.0, 0.0, 1.0),
        (2.0, 0.0, 1.0),
        (2.0, 2.0, 1.0),
        (0.0, 2.0, 1.0),
    ] {
        corners.push(b.node([x, y, z]));
    }
    let edges = [
        (0, 1, [0.0, 0.0, 1.0]),
        (1, 2, [0.0, 0.0, 1.0]),
        (2, 3, [0.0, 0.0, 1.0]),
        (3, 0, [0.0, 0.0, 1.0]),
        (4, 5, [0.0, 0.0, 1.0]),
        (5, 6, [0.0, 0.0, 1.0]),
        (6, 7, [0.0, 0.0, 1.0]),
        (7, 4, [0.0, 0.0, 1.0]),
        (0, 4, [1.0, 0.0, 0.0]),
        (1, 5, [1.0, 0.0, 0.0]),
        (2, 6, [1.0, 0.0, 0.0]),
        (3, 7, [1.0, 0.0, 0.0]),
    ];
    for (i, j, o) in edges {
        b.beam_member(
            corners[i],
            corners[j],
            3,
            &MemberSpec::new("rhs", "steel", "frame", o),
        );
    }
    (b.finish(), corners)
}

#[test]
fn craig_bampton_with_every_interior_mode_is_exact() {
    let (model, corners) = box_frame();
    let s = System::build(&model, &AssemblyOptions::default()).unwrap();
    let (k, m) = (s.stiffness(), s.mass());
    let boundary = boundary_equations(&s, &corners[..4]);
    let ni = s.equation_count() - boundary.len();
    let r = craig_bampton(
        k.as_ref(),
        m.as_ref(),
        &boundary,
        &CraigBamptonOptions::new(ni),
    )
    .unwrap();
    assert_eq!(r.dim(), s.equation_count());
    let full = dense_eigen(k.as_ref(), m.as_ref()).unwrap();
    let red = enterprise_modal::eigen::dense_eigen_matrices(r.stiffness.as_ref(), r.mass.as_ref())
        .unwrap();
    // Six rigid-body modes (zero to rounding), then every elastic eigenvalue.
    let scale = full.eigenvalues.last().unwrap().abs();
    assert_eq!(red.eigenvalues.len(), full.eigenvalues.len());
    for (a, b) in full.eigenvalues[..6].iter().zip(&red.eigenvalues[..6]) {
        assert!(
            a.abs() < 1e-12 * scale && b.abs() < 1e-12 * scale,
            "{a} {b}"
        );
    }
    // Dense generalized eigenvalues carry an absolute rounding error of order
    // eps cond(M) lambda_max; the reduced mass matrix mixes kg, kg m^2 and modal (unit)
    // blocks, so the top of the spectrum is only good to ~1e-8 lambda_max. The low modes,
    // which a reduction is for, must agree to 1e-9 relative.
    for (a, b) in full.eigenvalues[6..].iter().zip(&red.eigenvalues[6..]) {
        let tol = if *a < 1e-2 * scale {
            1e-9 * a
        } else {
            1e-7 * scale
        };
        assert!((a - b).abs() <= tol, "{a} vs {b}");
    }
}

#[test]
fn craig_bampton_frequencies_converge_from_above_monotonically() {
    let (model, corners) = box_frame();
    let s = System::build(&model, &AssemblyOptions::default()).unwrap();
    let (k, m) = (s.stiffness(), s.mass());
    let full = dense_eigen(k.as_ref(), m.as_ref())
        .unwrap()
        .frequencies_hz();
    let boundary = boundary_equations(&s, &[corners[0], corners[2], corners[5], corners[7]]);
    let big = craig_bampton(
        k.as_ref(),
        m.as_ref(),
        &boundary,
        &CraigBamptonOptions::new(32),
    )
    .unwrap();
    let compare = 12;
    let mut previous: Option<Vec<f64>> = None;
    let mut guyan_error = 0.0_f64;
    let mut best_error = 0.0_f64;
    for modes in [0, 1, 2, 4, 8, 16, 32] {
        let r = big.truncated(modes).unwrap();
        let f = dense_frequencies(&r.stiffness, &r.mass);
        // Six rigid-body modes, then elastic ones above the full model's (Rayleigh-Ritz).
        assert!(f[..6].iter().all(|x| x.abs() < 1e-3), "{:?}", &f[..7]);
        assert!(f[6] > 1.0);
        for i in 6..6 + compare {
            assert!(
                f[i] >= full[i] * (1.0 - 1e-10),
                "mode {i}: {} < {}",
                f[i],
                full[i]
            );
            if let Some(p) = &previous {
                assert!(
                    f[i] <= p[i] * (1.0 + 1e-10),
                    "mode {i} rose with {modes} modes"
                );
            }
        }
        let err = (6..6 + compare)
            .map(|i| (f[i] - full[i]) / full[i])
            .fold(0.0, f64::max);
        if modes == 0 {
            guyan_error = err;
        }
        best_error = err;
        previous = Some(f);
    }
    assert!(
        best_error < 0.05 * guyan_error,
        "{best_error} vs {guyan_error}"
    );
}

/// A small Enterprise-like wheel: the small test wheel with 6 booms, a 0.8 m hub and the
/// interface at 4 m.
fn mini_wheel() -> Model {
    generate(&EnterpriseConfig {
        booms: 6,
        hub_radius_m: 0.8,
        interface_radius_m: 4.0,
        ..support::small_wheel_config()
    })
    .unwrap()
}

fn remote_ids(model: &Model) -> Vec<u64> {
    model.node_set("remote_points").unwrap().nodes.clone()
}

#[test]
fn free_frame_reduction_has_six_rigid_body_modes_and_the_full_mass() {
    let model = mini_wheel();
    let frame = Frame::prepare(&model, &FrameOptions::default()).unwrap();
    assert_eq!(frame.excluded_groups, vec!["bearing", "gondolas"]);
    assert_eq!(frame.boundary.nodes.len(), 6 + 2);
    assert_eq!(frame.boundary.dof_count(), 48);
    for method in [Method::Guyan, Method::CraigBampton { modes: 10 }] {
        let r = frame.reduce(method).unwrap();
        let f = dense_frequencies(&r.stiffness, &r.mass);
        let rigid = f.iter().filter(|x| x.abs() < 1e-2).count();
        assert_eq!(rigid, 6, "{method:?}: {:?}", &f[..8]);
        assert!(f[6] > 0.5);
        let reduced = ReducedModel::new(&frame, &r, Some(0.02), None).unwrap();
        let rb = reduced.rigid_body_properties();
        let mass = frame.system.structural_mass_kg();
        assert!(
            (rb.mass_kg - mass).abs() < 1e-9 * mass,
            "{} vs {mass}",
            rb.mass_kg
        );
        // The frame is symmetric about the axis: centre of mass on it.
        assert!(rb.centre_of_mass_m[0].abs() < 1e-9 && rb.centre_of_mass_m[1].abs() < 1e-9);
        assert!(rb.centre_of_mass_m[2] > 0.0 && rb.centre_of_mass_m[2] < 0.472);
        // Gravity through M_r equals the consistently reduced gravity load T^T f.
        let g = model.gravity_m_s2;
        let direct = reduced.gravity_load(g);
        let projected = r.reduce_load(&frame.gravity_load(false).unwrap()).unwrap();
        let scale = projected.iter().fold(0.0_f64, |a, v| a.max(v.abs()));
        for (a, b) in direct.iter().zip(&projected) {
            assert!((a - b).abs() < 1e-9 * scale, "{a} vs {b}");
        }
        let d = reduced.damping.as_ref().unwrap();
        assert_eq!(d.rigid_body_modes, 6);
    }
}

#[test]
fn static_gravity_deflection_matches_the_full_model() {
    let model = mini_wheel();
    let frame = Frame::prepare(&model, &FrameOptions::default()).unwrap();
    let fixed = remote_ids(&model);
    for method in [Method::Guyan, Method::CraigBampton { modes: 12 }] {
        let r = frame.reduce(method).unwrap();
        let cases = static_check(&frame, &r, &fixed).unwrap();
        assert_eq!(cases.len(), 2, "self weight and with the gondola weights");
        for c in &cases {
            assert_eq!(c.nodes.len(), 6);
            assert!(c.max_displacement_m > 1e-5, "{}", c.max_displacement_m);
            assert!(
                c.relative_difference < 1e-9,
                "{method:?} {}: {}",
                c.name,
                c.relative_difference
            );
            assert!(c.mean_deflection_along_gravity_m > 0.0);
        }
        assert!(cases[1].max_displacement_m > cases[0].max_displacement_m);
    }
}

#[test]
fn hub_fixed_and_main_beam_supports_attached_after_reduction_are_exact() {
    // With every interior mode kept the reduction is exact, so the supported reduced model
    // must reproduce the supported full model's spectrum: this checks that attaching supports
    // on the boundary after the reduction equals reducing the supported model.
    let mut model = mini_wheel();
    support::spring_the_main_beam(&mut model, 2.0e6, 5.0e6);
    model.set_parameter(names::DRIVE, 0.0).unwrap();
    let frame = Frame::prepare(&model, &FrameOptions::default()).unwrap();
    let ni = frame.system.equation_count() - frame.boundary.dof_count();
    let exact = frame.reduce(Method::CraigBampton { modes: ni }).unwrap();
    let cases = frequency_study(
        &frame,
        &exact,
        &CheckOptions {
            compare_modes: 12,
            study_modes: vec![0, ni],
            fixed_nodes: remote_ids(&model),
        },
    )
    .unwrap();
    let names: Vec<&str> = cases.iter().map(|c| c.name.as_str()).collect();
    assert_eq!(names, ["free", "hub_fixed", "as_modelled"]);
    assert_eq!(cases[0].full_rigid_body_modes, 6);
    assert_eq!(cases[1].full_rigid_body_modes, 0);
    // Free spin about the axis (drive 0): one rigid-body mode as modelled.
    assert_eq!(cases[2].full_rigid_body_modes, 1);
    for case in &cases {
        let guyan = &case.reduced[0];
        let all = &case.reduced[1];
        assert_eq!(all.method, Method::CraigBampton { modes: ni });
        assert_eq!(
            all.rigid_body_modes, case.full_rigid_body_modes,
            "{}",
            case.name
        );
        for (e, err) in all.elastic_relative_errors.iter().enumerate() {
            assert!(err.abs() < 1e-8, "{} mode {e}: {err}", case.name);
        }
        for err in &guyan.elastic_relative_errors {
            assert!(
                *err > -1e-10,
                "{}: Guyan below the full model ({err})",
                case.name
            );
        }
    }
}

#[test]
fn sidecar_and_matrices_round_trip() {
    let model = mini_wheel();
    let frame = Frame::prepare(&model, &FrameOptions::default()).unwrap();
    let r = frame
        .reduce(Method::CraigBamptonCoupled {
            modes: 7,
            candidates: 30,
        })
        .unwrap();
    let reduced = ReducedModel::new(&frame, &r, Some(0.05), Some("mini.toml".into())).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let written = write_reduced_model(dir.path(), &reduced).unwrap();
    // K, M, C, the six inertia invariants, the DMIG deck and the sidecar.
    assert_eq!(written.len(), 11);
    let back = read_reduced_model(dir.path()).unwrap();
    let (a, b) = (
        back.inertia.as_ref().unwrap(),
        reduced.inertia.as_ref().unwrap(),
    );
    assert_eq!(a.translational_mass, b.translational_mass);
    for (x, y) in a.linear_field_loads.iter().zip(&b.linear_field_loads) {
        assert!(x.iter().zip(y).all(|(p, q)| p == q), "{x:?} {y:?}");
    }
    assert_eq!(back.stiffness, reduced.stiffness);
    assert_eq!(back.mass, reduced.mass);
    assert_eq!(back.damping, reduced.damping);
    // Matrices round-trip bit for bit (MatrixMarket, shortest round-trip numbers); JSON
    // numbers go through serde_json's fast float parser, exact to about 1 ulp.
    let close = |a: f64, b: f64| (a - b).abs() <= 4.0 * f64::EPSILON * a.abs().max(b.abs());
    for (a, b) in back.nodes.iter().zip(&reduced.nodes) {
        assert_eq!((a.id, &a.name), (b.id, &b.name));
        assert!((0..3).all(|c| close(a.xyz_m[c], b.xyz_m[c])));
    }
    assert_eq!(back.boundary_dofs, reduced.boundary_dofs);
    assert_eq!(back.supports, reduced.supports);
    assert_eq!(back.source, reduced.source);
    assert_eq!(back.excluded_masses, reduced.excluded_masses);
    assert_eq!(back.method, reduced.method);
    assert_eq!(back.gravity_m_s2, reduced.gravity_m_s2);
    assert_eq!(back.notes, reduced.notes);
    assert_eq!(back.fixed_interface_frequencies_hz.len(), 7);
    for (a, b) in back
        .fixed_interface_frequencies_hz
        .iter()
        .zip(&reduced.fixed_interface_frequencies_hz)
    {
        assert!(close(*a, *b), "{a} vs {b}");
    }
    let again = read_reduced_model(&dir.path().join("reduced.json")).unwrap();
    assert_eq!(again.dim(), 48 + 7);
    // The bearing is handed to the simulator as a rigid coupling of the two remote points.
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("reduced.json")).unwrap())
            .unwrap();
    assert_eq!(json["format"], "enterprise-modal/reduced/v1");
    assert_eq!(json["supports"][0]["type"], "rigid_coupling");
    assert_eq!(json["supports"][0]["name"], "bearing");
    assert_eq!(json["dofs"][48]["kind"], "modal");
    assert_eq!(json["fixed_interface_selection"], "interface_coupling");
    assert_eq!(json["fixed_interface_candidates"], 30);
    assert_eq!(json["excluded_point_masses"].as_array().unwrap().len(), 12);
}

#[test]
fn corrupt_sidecar_is_refused_with_the_reason() {
    let model = mini_wheel();
    let frame = Frame::prepare(&model, &FrameOptions::default()).unwrap();
    let r = frame.reduce(Method::Guyan).unwrap();
    let reduced = ReducedModel::new(&frame, &r, None, None).unwrap();
    let dir = tempfile::tempdir().unwrap();
    write_reduced_model(dir.path(), &reduced).unwrap();
    let path = dir.path().join("reduced.json");
    let text = std::fs::read_to_string(&path).unwrap();
    let bad = text.replace("\"modal_dof_count\": 0", "\"modal_dof_count\": 3");
    std::fs::write(&path, bad).unwrap();
    let e = read_reduced_model(&path).unwrap_err().to_string();
    assert!(
        e.contains("modal_dof_count") && e.contains("reduced.json"),
        "{e}"
    );
    std::fs::write(&path, text.replace("reduced/v1", "reduced/v9")).unwrap();
    let e = read_reduced_model(&path).unwrap_err().to_string();
    assert!(e.contains("unsupported format"), "{e}");
}

#[test]
fn bad_boundary_and_groups_give_errors_naming_them() {
    let model = mini_wheel();
    let e = Frame::prepare(
        &model,
        &FrameOptions {
            boundary: vec!["interface".into(), "hubcap".into(), "remote_lowr".into()],
            exclude_groups: None,
        },
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("`hubcap`") && e.contains("`remote_lowr`"), "{e}");
    let e = Frame::prepare(
        &model,
        &FrameOptions {
            boundary: vec![],
            exclude_groups: Some(vec!["bearing".into(), "ring_beams".into()]),
        },
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("ring_beams") && e.contains("elements"), "{e}");
    let e = Frame::prepare(
        &model,
        &FrameOptions {
            boundary: vec![],
            exclude_groups: Some(vec!["no_such_group".into()]),
        },
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("no_such_group"), "{e}");
    // Leaving out the bearing but not selecting the remote points it couples.
    let e = Frame::prepare(
        &model,
        &FrameOptions {
            boundary: vec!["interface".into(), "remote_lower".into()],
            exclude_groups: None,
        },
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("bearing") && e.contains("not a boundary node"),
        "{e}"
    );
}

/// Load-dependent Ritz reduction of the mini wheel: six rigid-body modes, every frequency an
/// upper bound of the full model's (dense eigen solution of the full free frame), better than
/// Guyan, nested blocks, exact statics, the sidecar round trip keeps the method and the
/// Nastran deck gives back the matrices.
#[test]
fn ritz_reduction_of_the_mini_wheel_bounds_from_above_and_exports() {
    use enterprise_modal::reduce::RitzOptions;
    let model = mini_wheel();
    let frame = Frame::prepare(&model, &FrameOptions::default()).unwrap();
    let remote = remote_ids(&model);
    let options = RitzOptions {
        guyan_modes: 4,
        blocks: Some(2),
        ..RitzOptions::default()
    };
    let (r, summary) = frame.reduce_ritz(&options, &remote).unwrap();
    assert_eq!(summary.blocks, 2);
    assert_eq!(r.modal_dofs(), summary.vectors);
    // At least 4 start modes per case, more where the 4th ends inside a degenerate pair;
    // two blocks give at most two vectors per start mode.
    assert!(summary.start_modes >= 8, "{summary:?}");
    assert!(
        summary.vectors > 4 && summary.vectors <= 2 * summary.start_modes,
        "{summary:?}"
    );
    let f = dense_frequencies(&r.stiffness, &r.mass);
    assert_eq!(f.iter().filter(|x| x.abs() < 1e-2).count(), 6, "{f:?}");
    let full = dense_eigen(
        frame.system.stiffness().as_ref(),
        frame.system.mass().as_ref(),
    )
    .unwrap()
    .frequencies_hz();
    let guyan = frame.reduce(Method::Guyan).unwrap();
    let fg = dense_frequencies(&guyan.stiffness, &guyan.mass);
    for i in 6..14 {
        assert!(
            f[i] >= full[i] * (1.0 - 1e-9),
            "mode {i}: {} < {}",
            f[i],
            full[i]
        );
        assert!(
            f[i] <= fg[i] * (1.0 + 1e-12),
            "mode {i}: ritz {} guyan {}",
            f[i],
            fg[i]
        );
    }
    // Nested Krylov spaces: a third block can only lower every frequency.
    let (r3, _) = frame
        .reduce_ritz(
            &RitzOptions {
                blocks: Some(3),
                ..options.clone()
            },
            &remote,
        )
        .unwrap();
    let f3 = dense_frequencies(&r3.stiffness, &r3.mass);
    for i in 6..14 {
        assert!(
            f3[i] <= f[i] * (1.0 + 1e-10),
            "mode {i}: {} > {}",
            f3[i],
            f[i]
        );
        assert!(f3[i] >= full[i] * (1.0 - 1e-9));
    }
    for s in static_check(&frame, &r, &remote).unwrap() {
        assert!(
            s.relative_difference < 1e-9,
            "{}: {}",
            s.name,
            s.relative_difference
        );
    }
    // Sidecar round trip keeps the method.
    let reduced = ReducedModel::new(&frame, &r, None, None).unwrap();
    let dir = tempfile::tempdir().unwrap();
    write_reduced_model(dir.path(), &reduced).unwrap();
    let back = read_reduced_model(dir.path()).unwrap();
    assert_eq!(back.method, r.method);
    assert_eq!(back.stiffness, reduced.stiffness);
    // A Ritz reduction cannot be truncated like Craig-Bampton.
    assert!(r.truncated(1).is_err());
    // The Nastran deck: GRID per boundary node, SPOINT per modal DOF, and K2GG / M2GG giving
    // back the matrices (lower triangle, 10 significant digits).
    let deck = std::fs::read_to_string(dir.path().join("reduced.dmig")).unwrap();
    let (k, m, grids, spoints) = parse_dmig(&deck);
    assert_eq!(grids, reduced.nodes.len());
    assert_eq!(spoints, reduced.modal_dofs());
    for (name, parsed, matrix) in [
        ("K2GG", &k, &reduced.stiffness),
        ("M2GG", &m, &reduced.mass),
    ] {
        let scale = (0..matrix.nrows()).fold(0.0_f64, |a, i| a.max(matrix[(i, i)].abs()));
        let rows = rows_of(&reduced);
        let mut count = 0;
        for (&(col, row), &v) in parsed {
            let i = rows.iter().position(|x| *x == row).unwrap();
            let j = rows.iter().position(|x| *x == col).unwrap();
            assert!(i >= j, "{name}: upper-triangle term");
            assert!(
                (v - matrix[(i, j)]).abs() <= 1e-9 * matrix[(i, j)].abs() + 1e-300,
                "{name} ({i}, {j}): {v} vs {}",
                matrix[(i, j)]
            );
            count += 1;
        }
        let nonzero = (0..matrix.ncols())
            .map(|j| {
                (j..matrix.nrows())
                    .filter(|&i| matrix[(i, j)] != 0.0)
                    .count()
            })
            .sum::<usize>();
        assert_eq!(count, nonzero, "{name}");
        assert!(scale > 0.0);
    }
}

/// (grid or scalar point, component) of every row of `reduced`, as the deck numbers them.
fn rows_of(reduced: &ReducedModel) -> Vec<(u64, u64)> {
    let spoint = enterprise_modal::report::dmig::first_spoint(
        &reduced.nodes.iter().map(|n| n.id).collect::<Vec<_>>(),
    );
    reduced
        .boundary_dofs
        .iter()
        .map(|d| {
            let c = enterprise_modal::fe::Component::ALL
                .iter()
                .position(|x| *x == d.component)
                .unwrap() as u64
                + 1;
            (d.node, c)
        })
        .chain((0..reduced.modal_dofs()).map(|k| (spoint + k as u64, 0)))
        .collect()
}

type DmigTerms = std::collections::BTreeMap<((u64, u64), (u64, u64)), f64>;

/// A minimal reader of the large-field deck: returns the K2GG and M2GG terms keyed by
/// ((column grid, component), (row grid, component)), the GRID and the SPOINT count.
fn parse_dmig(deck: &str) -> (DmigTerms, DmigTerms, usize, usize) {
    // Join each card's lines: the name line and its `*` continuations, 16-character fields.
    let mut cards: Vec<(String, Vec<String>)> = Vec::new();
    for line in deck.lines().filter(|l| !l.starts_with('$')) {
        let head = line.get(..8).unwrap_or(line).trim().to_string();
        let fields: Vec<String> = line
            .get(8..)
            .unwrap_or("")
            .as_bytes()
            .chunks(16)
            .map(|c| String::from_utf8_lossy(c).trim().to_string())
            .collect();
        if head == "*" {
            cards.last_mut().unwrap().1.extend(fields);
        } else if head == "SPOINT" {
            cards.push((head, vec![line[8..].trim().to_string()]));
        } else {
            cards.push((head, fields));
        }
    }
    let (mut k, mut m) = (DmigTerms::new(), DmigTerms::new());
    let (mut grids, mut spoints) = (0, 0);
    for (name, f) in &cards {
        match name.as_str() {
            "GRID*" => grids += 1,
            "SPOINT" => spoints += 1,
            "DMIG*" if f[1] != "0" => {
                let col = (f[1].parse().unwrap(), f[2].parse().unwrap());
                let target = if f[0] == "K2GG" { &mut k } else { &mut m };
                for t in f[4..].chunks(4) {
                    let row = (t[0].parse().unwrap(), t[1].parse().unwrap());
                    target.insert((col, row), t[2].parse().unwrap());
                }
            }
            _ => {}
        }
    }
    (k, m, grids, spoints)
}

/// The Ritz reduction of the mini wheel does not depend on the order of the boundary nodes.
/// The wheel is cyclically symmetric, so its Guyan modes come in degenerate pairs; the start
/// vectors take whole clusters, so the Ritz space (and with it every reduced frequency) is the
/// same whichever vectors of a pair the eigen solver returns. `guyan_modes: 7` ends inside a
/// pair of the free mini wheel on purpose (and the default target error picks the blocks).
#[test]
fn ritz_reduction_does_not_depend_on_the_boundary_node_order() {
    use enterprise_modal::reduce::RitzOptions;
    let model = mini_wheel();
    let frame = Frame::prepare(&model, &FrameOptions::default()).unwrap();
    let remote = remote_ids(&model);
    let mut ids: Vec<String> = frame
        .boundary
        .nodes
        .iter()
        .map(|n| n.id.to_string())
        .collect();
    ids.reverse();
    let reversed = Frame::prepare(
        &model,
        &FrameOptions {
            boundary: ids,
            exclude_groups: None,
        },
    )
    .unwrap();
    assert_ne!(reversed.boundary.equations, frame.boundary.equations);
    for guyan_modes in [4, 7, 10] {
        let options = RitzOptions {
            guyan_modes,
            ..RitzOptions::default()
        };
        let (r1, s1) = frame.reduce_ritz(&options, &remote).unwrap();
        let (r2, s2) = reversed.reduce_ritz(&options, &remote).unwrap();
        assert_eq!(s2.vectors, s1.vectors, "guyan_modes {guyan_modes}");
        assert_eq!(s2.blocks, s1.blocks, "guyan_modes {guyan_modes}");
        assert_eq!(s2.start_modes, s1.start_modes, "guyan_modes {guyan_modes}");
        let f1 = dense_frequencies(&r1.stiffness, &r1.mass);
        let f2 = dense_frequencies(&r2.stiffness, &r2.mass);
        let worst = (6..f1.len())
            .map(|i| (f1[i] - f2[i]).abs() / f1[i])
            .fold(0.0_f64, f64::max);
        eprintln!(
            "guyan_modes {guyan_modes}: {} start modes, {} vectors, largest relative \
             difference {worst:.2e}",
            s1.start_modes, s1.vectors
        );
        assert!(worst <= 1e-9, "guyan_modes {guyan_modes}: {worst:.2e}");
    }
}
