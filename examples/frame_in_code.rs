//! A small frame built in code and solved, without any file: a 2 m steel cantilever of
//! 50 mm round bar in 20 beam elements, held in the x-z plane, assembled and solved for its
//! four lowest bending modes, compared with the Euler-Bernoulli closed form
//! `f_n = (b_n L)^2 / (2 pi L^2) sqrt(E I / (rho A))`.
//!
//! Run: `cargo run --release --example frame_in_code`

use std::f64::consts::PI;

use enterprise_modal::eigen::{LanczosOptions, shift_invert_lanczos};
use enterprise_modal::fe::material::Material;
use enterprise_modal::fe::{
    AssemblyOptions, MemberSpec, Model, ModelBuilder, Section, SectionShape, Support, System,
};

fn main() -> enterprise_modal::Result<()> {
    let (length_m, diameter_m) = (2.0, 0.05);
    let (young_pa, density_kg_m3) = (200e9, 8000.0);

    let mut model = Model::new("cantilever");
    model
        .materials
        .push(Material::new("steel", young_pa, 0.3, density_kg_m3)?);
    model.sections.push(Section {
        name: "bar".into(),
        shape: SectionShape::SolidRound { diameter_m },
    });
    let mut builder = ModelBuilder::new(model);
    let root = builder.node([0.0, 0.0, 0.0]);
    let tip = builder.node([length_m, 0.0, 0.0]);
    let spec = MemberSpec::new("bar", "steel", "members", [0.0, 0.0, 1.0]);
    let nodes = builder.beam_member(root, tip, 20, &spec);
    let mut model = builder.finish();
    // Clamped root; every other node kept in the x-z plane (no out-of-plane or torsion
    // motion), so each bending mode appears once.
    model.supports.push(Support {
        node: root,
        dofs: vec!["all".into()],
        group: None,
    });
    for &node in &nodes[1..] {
        model.supports.push(Support {
            node,
            dofs: vec!["uy".into(), "rx".into(), "rz".into()],
            group: None,
        });
    }

    let system = System::build(&model, &AssemblyOptions::default())?;
    let (k, m) = (system.stiffness(), system.mass());
    let modes = shift_invert_lanczos(k.as_ref(), m.as_ref(), &LanczosOptions::lowest(4)?)?;

    let area_m2 = PI * diameter_m * diameter_m / 4.0;
    let inertia_m4 = PI * diameter_m.powi(4) / 64.0;
    let stiffness_per_mass = young_pa * inertia_m4 / (density_kg_m3 * area_m2);
    println!(
        "cantilever, {} equations: mode, FE (Hz), Euler-Bernoulli (Hz), relative error",
        system.equation_count()
    );
    let beta_l = [1.875_104_07, 4.694_091_13, 7.854_757_44, 10.995_540_73];
    for (n, (f, bl)) in modes.frequencies_hz().iter().zip(beta_l).enumerate() {
        let exact = bl * bl / (2.0 * PI * length_m * length_m) * stiffness_per_mass.sqrt();
        println!(
            "{:>4} {f:>11.4} {exact:>11.4} {:>10.2e}",
            n + 1,
            (f - exact) / exact
        );
    }
    Ok(())
}
