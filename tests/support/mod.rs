//! Fixtures shared by the integration tests: the Enterprise generator configurations the
//! tests build wheels from. One definition here instead of one per test file.
#![allow(dead_code)]

use enterprise_modal::fe::Model;
use enterprise_modal::fe::enterprise::{EnterpriseConfig, generate, names};

/// The default wheel (20 booms) on the coarsest mesh (one element per member).
pub fn coarse_config() -> EnterpriseConfig {
    EnterpriseConfig {
        mesh: 1,
        ..EnterpriseConfig::default()
    }
}

/// The default wheel on the coarsest mesh, generated.
pub fn coarse_wheel() -> Model {
    generate(&coarse_config()).expect("the coarse wheel generates")
}

/// The small Enterprise-like wheel ([`EnterpriseConfig::small`]).
pub fn small_wheel_config() -> EnterpriseConfig {
    EnterpriseConfig::small()
}

/// [`small_wheel_config`] as the TOML inline table a job file's `model.generator` takes.
pub const SMALL_WHEEL_GENERATOR: &str = "{ booms = 8, panels = 2, lower_rings = [1, 2], \
     upper_rings = [2], lower_bracing_panels = [0], upper_bracing_panels = [1], mesh = 1 }";

/// The small wheel, generated.
pub fn small_wheel() -> Model {
    generate(&small_wheel_config()).expect("the small wheel generates")
}

/// The top of a model file (TOML, `enterprise-modal/model/v1`) named `name`: one material
/// `steel` (E = 210 GPa, nu = 0.3, 7850 kg/m^3) and one section `tube` (RHS 30 x 50 x
/// 2.9 mm). The `[mesh]` table follows it.
pub fn steel_tube_model_header(name: &str) -> String {
    format!(
        r#"
format = "enterprise-modal/model/v1"
name = "{name}"
materials = [
  {{ name = "steel", youngs_modulus_pa = 2.1e11, poisson_ratio = 0.3, density_kg_m3 = 7850 }},
]
sections = [
  {{ name = "tube", shape = "rectangular_hollow", width_m = 0.03, height_m = 0.05, thickness_m = 0.0029 }},
]
"#
    )
}

/// Gives a generated wheel's main beam finite springs: `torsion` about the beam (x) and
/// `bending` about y, both N m/rad.
pub fn spring_the_main_beam(model: &mut Model, torsion: f64, bending: f64) {
    model
        .set_parameter(names::MAIN_BEAM_TORSION, torsion)
        .expect("the wheel has a main-beam torsion spring");
    model
        .set_parameter(names::MAIN_BEAM_BENDING, bending)
        .expect("the wheel has a main-beam bending spring");
}

/// Largest difference of the swing angle between two rides (first model of each), over every
/// gondola and sample, rad.
pub fn theta_difference(
    a: &enterprise_modal::sim::RideOutcome,
    b: &enterprise_modal::sim::RideOutcome,
) -> f64 {
    let (sa, sb) = (&a.runs[0].samples, &b.runs[0].samples);
    sa.gondolas
        .iter()
        .zip(&sb.gondolas)
        .flat_map(|(x, y)| {
            x.theta_rad
                .iter()
                .zip(&y.theta_rad)
                .map(|(u, v)| (u - v).abs())
        })
        .fold(0.0, f64::max)
}
