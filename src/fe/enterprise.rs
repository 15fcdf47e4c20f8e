//! Parametric model of the Huss Enterprise wheel frame.
//!
//! The real drawings are not published. The paper (Roubos & Schilder, section 5) gives: a
//! wire-frame of 20 radial booms interconnected by beams, six member cross-sections (RHS
//! 50x30x2.9, 80x40x4 and 40x40x2.9, flat bar 50x5, round bars 38 and 16 mm), welded members as
//! beams and hinged slender members as single bar elements, 20 gondola interface points at the
//! boom tips, 2 remote points on the axis carrying the frame, and 2,766 nodes / 16,596 DOF.
//! ERRATA.md puts the interface points on R = 7.30 m. Everything else here is an assumption,
//! listed in `models/README.md` and chosen so that the hub-fixed model reproduces the paper's
//! modal pattern (torsion first, then the n = 1 and n = 2 bending pairs near 4.44-4.5 Hz) and
//! its 11.2 mm static deflection.
//!
//! Layout (wheel axis = global z, wheel plane z = 0, boom k at angle 18 k degrees):
//! - each boom is a tapered Pratt girder in its radial-axial plane: lower chord (RHS 80x40x4)
//!   in the wheel plane from the hub radius to the tip, upper chord (RHS 80x40x4) falling from
//!   the hub depth to the tip depth, verticals (RHS 40x40x2.9) and diagonals (flat 50x5) at
//!   every panel point;
//! - ring beams (RHS 50x30x2.9) join neighbouring booms at chosen panel points of the lower and
//!   upper chords (always at the rim);
//! - hinged X-bracing between neighbouring booms: 38 mm round bars in the lower plane and
//!   16 mm round bars in the upper plane of chosen panels (one bar element per member);
//! - the lower chord tips are the gondola interface points; gondola k hangs between tips k and
//!   k+1, half its mass on each (point masses, group `gondolas`);
//! - the boom roots are rigidly coupled to two remote points on the axis, `remote_lower` (lower
//!   chords, z = 0) and `remote_upper` (upper chords, z = hub depth): the hub drum is far
//!   stiffer than the booms;
//! - both remote points are rigidly coupled to `main_beam_end` at the bearing centre, which is
//!   tied to ground by springs (group `bearing`): translations rigid, rotation about x (the
//!   lifting arm's axis: main-beam torsion), about y (main-beam bending) and about z (the drive)
//!   set by named parameters, rigid by default (the paper's hub-fixed case);
//! - optionally (`arm_rest_booms`, off by default) the parked wheel's rest on the lifting arm:
//!   a vertical spring to ground at a lower-chord panel point of the booms above the arm
//!   (group `arm_rest`, stiffness parameter `arm_rest_stiffness_n_m`). It is the only
//!   feature here that breaks the 20-fold symmetry at the rim, and so the only one that can
//!   split the n >= 2 pairs (a hub support only reaches n = 0 and n = 1 deflections).

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::fe::builder::{MemberSpec, ModelBuilder};
use crate::fe::element::BeamTheory;
use crate::fe::material::Material;
use crate::fe::model::{CyclicSymmetry, Model, NodeId, NodeSet, RemotePoint, Spring};
use crate::fe::parameters::{Parameter, ScaleTarget, Value};
use crate::fe::section::{Section, SectionShape};

/// Parameter names the generator defines (the update jobs refer to them).
pub mod names {
    /// Mass of one gondola, kg.
    pub const GONDOLA_MASS: &str = "gondola_mass_kg";
    /// Main-beam torsion: rotation of the bearing about x, N m/rad.
    pub const MAIN_BEAM_TORSION: &str = "main_beam_torsion_n_m_per_rad";
    /// Main-beam bending: rotation of the bearing about y, N m/rad.
    pub const MAIN_BEAM_BENDING: &str = "main_beam_bending_n_m_per_rad";
    /// Drive: rotation of the wheel about its axis, N m/rad (0 = free spin).
    pub const DRIVE: &str = "drive_n_m_per_rad";
    /// Stiffness scale of the boom girders (chords, verticals, diagonals).
    pub const BOOM_STIFFNESS: &str = "boom_stiffness_scale";
    /// Stiffness scale of the ring beams.
    pub const RING_STIFFNESS: &str = "ring_stiffness_scale";
    /// Stiffness scale of the hinged bracing bars.
    pub const BRACING_STIFFNESS: &str = "bracing_stiffness_scale";
    /// Mass (density) scale of all frame members.
    pub const FRAME_MASS: &str = "frame_mass_scale";
    /// Vertical stiffness of each contact of the parked wheel on the lifting arm's rest, N/m
    /// (only with `arm_rest_booms`).
    pub const ARM_REST_STIFFNESS: &str = "arm_rest_stiffness_n_m";
}

/// Group names the generator uses.
pub mod groups {
    /// Boom lower chords.
    pub const LOWER_CHORDS: &str = "boom_lower_chords";
    /// Boom upper chords.
    pub const UPPER_CHORDS: &str = "boom_upper_chords";
    /// Boom verticals.
    pub const VERTICALS: &str = "boom_verticals";
    /// Boom diagonals.
    pub const DIAGONALS: &str = "boom_diagonals";
    /// Ring beams.
    pub const RINGS: &str = "ring_beams";
    /// Lower-plane bracing bars.
    pub const LOWER_BRACING: &str = "lower_bracing";
    /// Upper-plane bracing bars.
    pub const UPPER_BRACING: &str = "upper_bracing";
    /// Gondola point masses.
    pub const GONDOLAS: &str = "gondolas";
    /// The bearing: coupling of the remote points to the main beam and its springs.
    pub const BEARING: &str = "bearing";
    /// The vertical springs of the parked wheel's rest on the lifting arm.
    pub const ARM_REST: &str = "arm_rest";
}

/// Geometry and options of the generated wheel. All lengths in metres.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct EnterpriseConfig {
    /// Number of booms (and gondolas).
    pub booms: usize,
    /// Radius of the gondola interface points (boom tips), m.
    pub interface_radius_m: f64,
    /// Radius at which the booms leave the (rigid) hub, m.
    pub hub_radius_m: f64,
    /// Girder depth at the hub (height of the upper chord root), m.
    pub hub_depth_m: f64,
    /// Girder depth at the tip, m.
    pub tip_depth_m: f64,
    /// Panels per boom girder.
    pub panels: usize,
    /// Panel points (1..=panels) with a lower ring beam; the rim (panels) is always included.
    pub lower_rings: Vec<usize>,
    /// Panel points (1..=panels) with an upper ring beam.
    pub upper_rings: Vec<usize>,
    /// Panels (0-based, from the hub) with 38 mm X-bracing in the lower plane.
    pub lower_bracing_panels: Vec<usize>,
    /// Panels (0-based) with 16 mm X-bracing in the upper plane.
    pub upper_bracing_panels: Vec<usize>,
    /// Mesh density: beam elements per boom panel length (other members get the same element
    /// length).
    pub mesh: usize,
    /// Include the gondola point masses.
    pub gondolas: bool,
    /// Mass of one gondola, kg.
    pub gondola_mass_kg: f64,
    /// Beam theory of the welded members.
    pub beam_theory: BeamTheory,
    /// Booms (0-based; boom k lies at 360 k / booms degrees from x, the lifting arm's
    /// direction) whose lower chord rests on the parked lifting arm through a vertical spring
    /// to ground. Empty (the default): no rest, the hub-only support of the paper's FE model.
    pub arm_rest_booms: Vec<usize>,
    /// Lower-chord panel point (1..=panels, `panels` = the boom tip) where the rest touches.
    pub arm_rest_panel_point: usize,
    /// Initial value of the parameter `arm_rest_stiffness_n_m`: vertical stiffness of each
    /// rest contact, N/m (> 0; `inf` = a rigid rest, which an update cannot tune).
    pub arm_rest_stiffness_n_m: f64,
}

impl EnterpriseConfig {
    /// The names of all configuration fields (the keys of a generator TOML table).
    pub const FIELDS: &'static [&'static str] = &[
        "booms",
        "interface_radius_m",
        "hub_radius_m",
        "hub_depth_m",
        "tip_depth_m",
        "panels",
        "lower_rings",
        "upper_rings",
        "lower_bracing_panels",
        "upper_bracing_panels",
        "mesh",
        "gondolas",
        "gondola_mass_kg",
        "beam_theory",
        "arm_rest_booms",
        "arm_rest_panel_point",
        "arm_rest_stiffness_n_m",
    ];
}

impl EnterpriseConfig {
    /// A small Enterprise-like wheel for quick studies, examples and tests: 8 booms, 2 panels,
    /// one ring of each kind kept with its bracing, the coarsest mesh. It keeps the cyclic
    /// symmetry (n = 1 and n = 2 pairs) and the main-beam parameters of the full wheel and is
    /// small enough for dense eigen solvers and update runs of a few seconds.
    pub fn small() -> Self {
        Self {
            booms: 8,
            panels: 2,
            lower_rings: vec![1, 2],
            upper_rings: vec![2],
            lower_bracing_panels: vec![0],
            upper_bracing_panels: vec![1],
            mesh: 1,
            ..Self::default()
        }
    }
}

impl Default for EnterpriseConfig {
    /// The calibrated default (see `models/README.md`): hub-fixed torsion 2.56 Hz, n = 1 pair
    /// 4.44 Hz, n = 2 pair 4.51 Hz, static gravity deflection 11.2 mm at the interface points,
    /// 2,783 nodes.
    fn default() -> Self {
        Self {
            booms: 20,
            interface_radius_m: 7.30,
            hub_radius_m: 0.80,
            hub_depth_m: 0.472,
            tip_depth_m: 0.28,
            panels: 6,
            lower_rings: vec![1, 2, 3, 4, 5, 6],
            upper_rings: vec![3, 6],
            lower_bracing_panels: vec![0],
            upper_bracing_panels: vec![1, 2, 3, 4],
            mesh: 5,
            gondolas: true,
            gondola_mass_kg: 194.0,
            beam_theory: BeamTheory::Timoshenko,
            arm_rest_booms: Vec::new(),
            arm_rest_panel_point: 6,
            arm_rest_stiffness_n_m: 3.0e5,
        }
    }
}

impl EnterpriseConfig {
    /// Checks every field; the error names it and its allowed range.
    pub fn validate(&self) -> Result<()> {
        let p = |name: &str, msg: String| Err(Error::parameter(name, msg));
        if !(3..=200).contains(&self.booms) {
            return p("booms", format!("must be in 3..=200, got {}", self.booms));
        }
        if !(self.interface_radius_m.is_finite() && self.interface_radius_m > 0.0) {
            return p(
                "interface_radius_m",
                format!("must be > 0, got {}", self.interface_radius_m),
            );
        }
        if !(self.hub_radius_m > 0.0 && self.hub_radius_m < 0.5 * self.interface_radius_m) {
            return p(
                "hub_radius_m",
                format!(
                    "must be in (0, interface_radius_m / 2), got {}",
                    self.hub_radius_m
                ),
            );
        }
        for (name, v) in [
            ("hub_depth_m", self.hub_depth_m),
            ("tip_depth_m", self.tip_depth_m),
        ] {
            if !(v.is_finite() && v > 0.0 && v < 5.0) {
                return p(name, format!("must be in (0, 5) m, got {v}"));
            }
        }
        if !(1..=50).contains(&self.panels) {
            return p("panels", format!("must be in 1..=50, got {}", self.panels));
        }
        if !(1..=40).contains(&self.mesh) {
            return p(
                "mesh",
                format!("must be in 1..=40 elements per panel, got {}", self.mesh),
            );
        }
        for (name, list) in [
            ("lower_rings", &self.lower_rings),
            ("upper_rings", &self.upper_rings),
        ] {
            if let Some(j) = list.iter().find(|&&j| j == 0 || j > self.panels) {
                return p(
                    name,
                    format!("panel points must be in 1..={}, got {j}", self.panels),
                );
            }
        }
        for (name, list) in [
            ("lower_bracing_panels", &self.lower_bracing_panels),
            ("upper_bracing_panels", &self.upper_bracing_panels),
        ] {
            if let Some(j) = list.iter().find(|&&j| j >= self.panels) {
                return p(
                    name,
                    format!("panels must be in 0..{}, got {j}", self.panels),
                );
            }
        }
        if !(self.gondola_mass_kg.is_finite() && self.gondola_mass_kg >= 0.0) {
            return p(
                "gondola_mass_kg",
                format!("must be >= 0, got {}", self.gondola_mass_kg),
            );
        }
        if !self.arm_rest_booms.is_empty() {
            if let Some(k) = self.arm_rest_booms.iter().find(|&&k| k >= self.booms) {
                return p(
                    "arm_rest_booms",
                    format!("booms must be in 0..{}, got {k}", self.booms),
                );
            }
            let mut sorted = self.arm_rest_booms.clone();
            sorted.sort_unstable();
            sorted.dedup();
            if sorted.len() != self.arm_rest_booms.len() {
                return p("arm_rest_booms", "a boom is listed twice".to_string());
            }
            if !(1..=self.panels).contains(&self.arm_rest_panel_point) {
                return p(
                    "arm_rest_panel_point",
                    format!(
                        "must be in 1..={} (the panel points of the lower chord), got {}",
                        self.panels, self.arm_rest_panel_point
                    ),
                );
            }
            // inf is a rigid rest (the DOF is eliminated; it cannot be tuned then).
            if self.arm_rest_stiffness_n_m.is_nan() || self.arm_rest_stiffness_n_m <= 0.0 {
                return p(
                    "arm_rest_stiffness_n_m",
                    format!(
                        "must be > 0 N/m (inf = rigid), got {}",
                        self.arm_rest_stiffness_n_m
                    ),
                );
            }
        }
        Ok(())
    }
}

/// Section names of the paper's figure 10.
pub mod sections {
    /// RHS 80x40x4: boom chords.
    pub const CHORD: &str = "rhs_80x40x4";
    /// RHS 40x40x2.9: boom verticals.
    pub const VERTICAL: &str = "rhs_40x40x2.9";
    /// RHS 50x30x2.9: ring beams.
    pub const RING: &str = "rhs_50x30x2.9";
    /// Flat 50x5: boom diagonals.
    pub const DIAGONAL: &str = "flat_50x5";
    /// Round 38: lower bracing bars.
    pub const ROUND_38: &str = "round_38";
    /// Round 16: upper bracing bars.
    pub const ROUND_16: &str = "round_16";
}

fn paper_sections() -> Vec<Section> {
    use sections::*;
    vec![
        Section {
            name: CHORD.into(),
            shape: SectionShape::RectangularHollow {
                width_m: 0.040,
                height_m: 0.080,
                thickness_m: 0.004,
            },
        },
        Section {
            name: VERTICAL.into(),
            shape: SectionShape::RectangularHollow {
                width_m: 0.040,
                height_m: 0.040,
                thickness_m: 0.0029,
            },
        },
        Section {
            name: RING.into(),
            shape: SectionShape::RectangularHollow {
                width_m: 0.030,
                height_m: 0.050,
                thickness_m: 0.0029,
            },
        },
        Section {
            name: DIAGONAL.into(),
            shape: SectionShape::FlatBar {
                width_m: 0.050,
                thickness_m: 0.005,
            },
        },
        Section {
            name: ROUND_38.into(),
            shape: SectionShape::SolidRound { diameter_m: 0.038 },
        },
        Section {
            name: ROUND_16.into(),
            shape: SectionShape::SolidRound { diameter_m: 0.016 },
        },
    ]
}

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn norm(a: [f64; 3]) -> f64 {
    (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt()
}

/// Bytes a generated model takes per element: the element and its share of the nodes in the
/// model (about 300 B), then its assembly ([`crate::fe::System::build`], 6 KiB for a beam).
const BYTES_PER_ELEMENT: f64 = 300.0 + 6144.0;

/// Estimates, from the same configuration at mesh 1 (cheap: a fortieth of the elements at
/// most), whether the model and its assembly fit into the memory left, before generating it:
/// the largest configuration allowed (200 booms, 50 panels, mesh 40) needs about 20 GiB.
fn check_generate_memory(config: &EnterpriseConfig) -> Result<()> {
    if config.mesh <= 1 {
        return Ok(());
    }
    let coarse = generate(&EnterpriseConfig {
        mesh: 1,
        ..config.clone()
    })?;
    let elements = coarse.elements.len() as f64 * config.mesh as f64;
    crate::fe::memory::check_available(
        elements * BYTES_PER_ELEMENT,
        &format!(
            "the model ({} booms, {} panels, mesh {}: about {:.1e} elements)",
            config.booms, config.panels, config.mesh, elements
        ),
    )
}

/// Generates the wheel-frame model.
pub fn generate(config: &EnterpriseConfig) -> Result<Model> {
    config.validate()?;
    check_generate_memory(config)?;
    let c = config;
    let mut b = ModelBuilder::new(base_model(c));
    let panel_len = (c.interface_radius_m - c.hub_radius_m) / c.panels as f64;
    let booms = panel_points(&mut b, c, panel_len);
    let element_len = panel_len / c.mesh as f64;
    boom_girders(&mut b, c, &booms, element_len);
    rings_and_bracing(&mut b, c, &booms, element_len);
    if c.gondolas {
        gondola_masses(&mut b, c, &booms);
    }
    let hub = HubNodes {
        remote_lower: b.named_node([0.0, 0.0, 0.0], "remote_lower"),
        remote_upper: b.named_node([0.0, 0.0, c.hub_depth_m], "remote_upper"),
        bearing: b.named_node([0.0, 0.0, 0.5 * c.hub_depth_m], "main_beam_end"),
    };
    let mut model = b.finish();
    support_on_hub(&mut model, c, &booms, &hub);
    model.node_sets = vec![
        NodeSet {
            name: "interface".into(),
            nodes: booms.lower.iter().map(|l| l[c.panels]).collect(),
        },
        NodeSet {
            name: "remote_points".into(),
            nodes: vec![hub.remote_lower, hub.remote_upper],
        },
    ];
    model.cyclic_symmetry = Some(CyclicSymmetry {
        sectors: c.booms,
        axis_point_m: [0.0, 0.0, 0.0],
        axis_direction: [0.0, 0.0, 1.0],
        node_set: "interface".into(),
    });
    model.check()?;
    Ok(model)
}

/// Panel-point nodes of every boom: `lower[k][j]`, `upper[k][j]` for boom `k` and panel point
/// `j` (0 at the hub, `panels` at the tip).
struct BoomNodes {
    lower: Vec<Vec<NodeId>>,
    upper: Vec<Vec<NodeId>>,
}

/// The nodes on the axis: the two remote points and the bearing centre.
struct HubNodes {
    remote_lower: NodeId,
    remote_upper: NodeId,
    bearing: NodeId,
}

/// Angle of boom `k` of `n`, rad.
fn boom_angle(k: usize, n: usize) -> f64 {
    2.0 * std::f64::consts::PI * k as f64 / n as f64
}

/// The model without mesh: description, material, sections and parameters.
fn base_model(c: &EnterpriseConfig) -> Model {
    let mut model = Model::new("Enterprise wheel frame");
    model.description = description(c);
    model.beam_theory = c.beam_theory;
    model.materials.push(Material::steel("steel"));
    model.sections = paper_sections();
    model.parameters = parameters(c);
    model
}

fn description(c: &EnterpriseConfig) -> String {
    format!(
        "Parametric model of the Huss Enterprise wheel frame generated by `enterprise-modal generate` \
         (assumptions: models/README.md). {} booms, interface radius {} m, hub radius {} m, girder depth \
         {} m at the hub and {} m at the tip, {} panels, lower rings at panel points {:?}, upper rings at \
         {:?}, 38 mm bracing in lower panels {:?}, 16 mm bracing in upper panels {:?}, mesh {} elements \
         per panel, gondolas {} ({} kg each, half at each of the two tips it hangs from). Wheel axis = z, \
         main beam (lifting arm) along x; gravity along -z is the horizontal-wheel (arm down) load case.{}",
        c.booms,
        c.interface_radius_m,
        c.hub_radius_m,
        c.hub_depth_m,
        c.tip_depth_m,
        c.panels,
        c.lower_rings,
        c.upper_rings,
        c.lower_bracing_panels,
        c.upper_bracing_panels,
        c.mesh,
        if c.gondolas { "included" } else { "excluded" },
        c.gondola_mass_kg,
        if c.arm_rest_booms.is_empty() {
            String::new()
        } else {
            format!(
                " The parked wheel rests on the lifting arm: a vertical spring to ground \
                 (`arm_rest_stiffness_n_m` each) at lower-chord panel point {} of booms {:?}.",
                c.arm_rest_panel_point, c.arm_rest_booms
            )
        }
    )
}

/// The named parameters (see [`names`]); a bracing scale is left out when there is no
/// bracing, the arm-rest stiffness when there is no rest.
fn parameters(c: &EnterpriseConfig) -> Vec<Parameter> {
    let mut parameters = vec![
        Parameter {
            min: Some(0.0),
            ..Parameter::value(
                names::GONDOLA_MASS,
                c.gondola_mass_kg,
                "kg",
                "mass of one gondola, lumped half on each of the two boom tips it hangs from",
            )
        },
        Parameter::value(
            names::MAIN_BEAM_TORSION,
            f64::INFINITY,
            "N m/rad",
            "main-beam torsion: rotational stiffness of the bearing about x (the lifting arm's axis); inf = hub fixed",
        ),
        Parameter::value(
            names::MAIN_BEAM_BENDING,
            f64::INFINITY,
            "N m/rad",
            "main-beam bending: rotational stiffness of the bearing about y; inf = hub fixed",
        ),
        Parameter::value(
            names::DRIVE,
            f64::INFINITY,
            "N m/rad",
            "drive: rotational stiffness about the wheel axis z; inf = hub fixed, 0 = free spin",
        ),
        Parameter::scale(
            names::BOOM_STIFFNESS,
            ScaleTarget::Stiffness,
            &[
                groups::LOWER_CHORDS,
                groups::UPPER_CHORDS,
                groups::VERTICALS,
                groups::DIAGONALS,
            ],
            "Young's modulus scale of the boom girders (1 = steel, 210 GPa)",
        ),
        Parameter::scale(
            names::RING_STIFFNESS,
            ScaleTarget::Stiffness,
            &[groups::RINGS],
            "Young's modulus scale of the ring beams",
        ),
        Parameter::scale(
            names::BRACING_STIFFNESS,
            ScaleTarget::Stiffness,
            &bracing_groups(c),
            "Young's modulus scale of the hinged bracing bars",
        ),
        Parameter::scale(
            names::FRAME_MASS,
            ScaleTarget::Mass,
            &all_frame_groups(c),
            "density scale of all frame members (1 = 7850 kg/m^3)",
        ),
    ];
    if !c.arm_rest_booms.is_empty() {
        parameters.push(Parameter {
            min: Some(0.0),
            ..Parameter::value(
                names::ARM_REST_STIFFNESS,
                c.arm_rest_stiffness_n_m,
                "N/m",
                "vertical stiffness of each contact of the parked wheel on the lifting arm's rest",
            )
        });
    }
    // Drop a bracing scale parameter if the layout has no bracing at all.
    parameters.retain(|p| p.scales.is_none() || !p.groups.is_empty());
    parameters
}

/// The panel-point nodes of every boom; the lower-chord tips are named `interface_NN`.
fn panel_points(b: &mut ModelBuilder, c: &EnterpriseConfig, panel_len: f64) -> BoomNodes {
    let mut booms = BoomNodes {
        lower: Vec::with_capacity(c.booms),
        upper: Vec::with_capacity(c.booms),
    };
    for k in 0..c.booms {
        let (s, co) = boom_angle(k, c.booms).sin_cos();
        let mut lo = Vec::new();
        let mut up = Vec::new();
        for j in 0..=c.panels {
            let r = c.hub_radius_m + panel_len * j as f64;
            let depth =
                c.hub_depth_m + (c.tip_depth_m - c.hub_depth_m) * j as f64 / c.panels as f64;
            let lo_id = if j == c.panels {
                b.named_node([r * co, r * s, 0.0], format!("interface_{:02}", k + 1))
            } else {
                b.node([r * co, r * s, 0.0])
            };
            lo.push(lo_id);
            up.push(b.node([r * co, r * s, depth]));
        }
        booms.lower.push(lo);
        booms.upper.push(up);
    }
    booms
}

/// A welded member from `a` to `bb` meshed with elements of about `element_len`.
fn member(b: &mut ModelBuilder, a: NodeId, bb: NodeId, element_len: f64, spec: &MemberSpec) {
    let elements =
        ((norm(sub(b.position(bb), b.position(a))) / element_len).round() as usize).max(1);
    b.beam_member(a, bb, elements, spec);
}

/// Each boom's Pratt girder: lower and upper chords, verticals and diagonals.
fn boom_girders(b: &mut ModelBuilder, c: &EnterpriseConfig, booms: &BoomNodes, element_len: f64) {
    let z = [0.0, 0.0, 1.0];
    let (lower, upper) = (&booms.lower, &booms.upper);
    for k in 0..c.booms {
        let (s, co) = boom_angle(k, c.booms).sin_cos();
        let tangential = [-s, co, 0.0];
        let radial = [co, s, 0.0];
        let chord_lo = MemberSpec::new(sections::CHORD, "steel", groups::LOWER_CHORDS, z);
        let chord_up = MemberSpec::new(sections::CHORD, "steel", groups::UPPER_CHORDS, z);
        let vertical = MemberSpec::new(sections::VERTICAL, "steel", groups::VERTICALS, radial);
        // The flat bar's 50 mm width lies in the girder plane (thickness along the tangent).
        let diagonal = MemberSpec::new(sections::DIAGONAL, "steel", groups::DIAGONALS, tangential);
        for j in 0..c.panels {
            member(b, lower[k][j], lower[k][j + 1], element_len, &chord_lo);
            member(b, upper[k][j], upper[k][j + 1], element_len, &chord_up);
            member(b, lower[k][j + 1], upper[k][j + 1], element_len, &vertical);
            member(b, lower[k][j], upper[k][j + 1], element_len, &diagonal);
        }
    }
}

/// Ring beams and hinged X-bracing between boom k and k+1.
fn rings_and_bracing(
    b: &mut ModelBuilder,
    c: &EnterpriseConfig,
    booms: &BoomNodes,
    element_len: f64,
) {
    let z = [0.0, 0.0, 1.0];
    let (lower, upper) = (&booms.lower, &booms.upper);
    let ring = MemberSpec::new(sections::RING, "steel", groups::RINGS, z);
    let brace_lo = MemberSpec::new(sections::ROUND_38, "steel", groups::LOWER_BRACING, z);
    let brace_up = MemberSpec::new(sections::ROUND_16, "steel", groups::UPPER_BRACING, z);
    let mut lower_rings = c.lower_rings.clone();
    if !lower_rings.contains(&c.panels) {
        lower_rings.push(c.panels);
    }
    let n = c.booms;
    for k in 0..n {
        let k2 = (k + 1) % n;
        for &j in &lower_rings {
            member(b, lower[k][j], lower[k2][j], element_len, &ring);
        }
        for &j in &c.upper_rings {
            member(b, upper[k][j], upper[k2][j], element_len, &ring);
        }
        for &j in &c.lower_bracing_panels {
            b.bar(lower[k][j], lower[k2][j + 1], &brace_lo);
            b.bar(lower[k][j + 1], lower[k2][j], &brace_lo);
        }
        for &j in &c.upper_bracing_panels {
            b.bar(upper[k][j], upper[k2][j + 1], &brace_up);
            b.bar(upper[k][j + 1], upper[k2][j], &brace_up);
        }
    }
}

/// Gondola k hangs between tips k and k+1: half its mass on each.
fn gondola_masses(b: &mut ModelBuilder, c: &EnterpriseConfig, booms: &BoomNodes) {
    let n = c.booms;
    for k in 0..n {
        for tip in [booms.lower[k][c.panels], booms.lower[(k + 1) % n][c.panels]] {
            b.point_mass(
                tip,
                Value::Scaled {
                    parameter: names::GONDOLA_MASS.into(),
                    factor: 0.5,
                },
                Some(groups::GONDOLAS),
            );
        }
    }
}

/// The hub: the boom roots on the two remote points, both on the bearing, the bearing on its
/// springs to ground, and the optional rest on the lifting arm.
fn support_on_hub(model: &mut Model, c: &EnterpriseConfig, booms: &BoomNodes, hub: &HubNodes) {
    model.remote_points = vec![
        RemotePoint {
            name: "remote_lower".into(),
            node: hub.remote_lower,
            slaves: booms.lower.iter().map(|l| l[0]).collect(),
            group: None,
        },
        RemotePoint {
            name: "remote_upper".into(),
            node: hub.remote_upper,
            slaves: booms.upper.iter().map(|u| u[0]).collect(),
            group: None,
        },
        RemotePoint {
            name: "bearing".into(),
            node: hub.bearing,
            slaves: vec![hub.remote_lower, hub.remote_upper],
            group: Some(groups::BEARING.into()),
        },
    ];
    model.springs = vec![Spring {
        nodes: vec![hub.bearing],
        ux: Some(Value::Number(f64::INFINITY)),
        uy: Some(Value::Number(f64::INFINITY)),
        uz: Some(Value::Number(f64::INFINITY)),
        rx: Some(Value::Parameter(names::MAIN_BEAM_TORSION.into())),
        ry: Some(Value::Parameter(names::MAIN_BEAM_BENDING.into())),
        rz: Some(Value::Parameter(names::DRIVE.into())),
        group: Some(groups::BEARING.into()),
    }];
    for &k in &c.arm_rest_booms {
        model.springs.push(Spring {
            nodes: vec![booms.lower[k][c.arm_rest_panel_point]],
            uz: Some(Value::Parameter(names::ARM_REST_STIFFNESS.into())),
            group: Some(groups::ARM_REST.into()),
            ..Spring::default()
        });
    }
}

fn bracing_groups(c: &EnterpriseConfig) -> Vec<&'static str> {
    let mut g = Vec::new();
    if !c.lower_bracing_panels.is_empty() {
        g.push(groups::LOWER_BRACING);
    }
    if !c.upper_bracing_panels.is_empty() {
        g.push(groups::UPPER_BRACING);
    }
    g
}

fn all_frame_groups(c: &EnterpriseConfig) -> Vec<&'static str> {
    let mut g = vec![
        groups::LOWER_CHORDS,
        groups::UPPER_CHORDS,
        groups::VERTICALS,
        groups::DIAGONALS,
        groups::RINGS,
    ];
    g.extend(bracing_groups(c));
    g
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fe::{AssemblyOptions, System};

    #[test]
    fn default_model_is_valid_and_symmetric() {
        let m = generate(&EnterpriseConfig::default()).unwrap();
        let interface = m.node_set("interface").unwrap();
        assert_eq!(interface.nodes.len(), 20);
        for id in &interface.nodes {
            let node = m.nodes.iter().find(|n| n.id == *id).unwrap();
            let r = node.xyz_m[0].hypot(node.xyz_m[1]);
            assert!((r - 7.30).abs() < 1e-12);
        }
        assert_eq!(m.point_masses.len(), 40);
        let s = System::build(&m, &AssemblyOptions::default()).unwrap();
        assert!(s.warnings().is_empty(), "{:?}", s.warnings());
        // Hub fixed: the bearing, both remote points and the boom roots are eliminated.
        assert!(s.stats().slave_dofs >= 6 * 42);
    }

    #[test]
    fn gondola_mass_totals_194_kg_each() {
        let m = generate(&EnterpriseConfig::default()).unwrap();
        let total: f64 = m
            .point_masses
            .iter()
            .map(|p| p.mass_kg.factor() * 194.0)
            .sum();
        assert!((total - 20.0 * 194.0).abs() < 1e-9);
        let none = generate(&EnterpriseConfig {
            gondolas: false,
            ..EnterpriseConfig::default()
        })
        .unwrap();
        assert!(none.point_masses.is_empty());
    }

    #[test]
    fn partial_config_files_take_defaults() {
        let c: EnterpriseConfig = toml::from_str("mesh = 2\nhub_depth_m = 0.5\n").unwrap();
        assert_eq!(c.mesh, 2);
        assert_eq!(c.hub_depth_m, 0.5);
        assert_eq!(c.panels, EnterpriseConfig::default().panels);
        assert!(toml::from_str::<EnterpriseConfig>("meshh = 2").is_err());
    }

    #[test]
    fn arm_rest_is_off_by_default_and_adds_one_spring_per_boom() {
        let m = generate(&EnterpriseConfig::default()).unwrap();
        assert_eq!(m.springs.len(), 1);
        assert!(m.parameter(names::ARM_REST_STIFFNESS).is_none());
        assert!(!m.description.contains("rest"));
        let c = EnterpriseConfig {
            arm_rest_booms: vec![0, 10],
            arm_rest_panel_point: 3,
            arm_rest_stiffness_n_m: 2.0e6,
            mesh: 1,
            ..EnterpriseConfig::default()
        };
        let m = generate(&c).unwrap();
        assert_eq!(m.springs.len(), 3);
        assert_eq!(m.parameter(names::ARM_REST_STIFFNESS).unwrap().value, 2.0e6);
        for (spring, x) in m.springs[1..].iter().zip([1.0, -1.0]) {
            assert_eq!(spring.group.as_deref(), Some(groups::ARM_REST));
            assert!(spring.ux.is_none() && spring.rx.is_none());
            assert_eq!(
                spring.uz,
                Some(Value::Parameter(names::ARM_REST_STIFFNESS.into()))
            );
            // Panel point 3 of the lower chord: radius 0.8 + 3 (7.3 - 0.8) / 6, z = 0.
            let node = m.nodes.iter().find(|n| n.id == spring.nodes[0]).unwrap();
            assert!((node.xyz_m[0] - x * 4.05).abs() < 1e-9, "{:?}", node.xyz_m);
            assert!(node.xyz_m[1].abs() < 1e-9 && node.xyz_m[2] == 0.0);
        }
        // A rigid rest is allowed (a support), the stiffness is then fixed.
        generate(&EnterpriseConfig {
            arm_rest_stiffness_n_m: f64::INFINITY,
            ..c.clone()
        })
        .unwrap();
        for (bad, field) in [
            (
                EnterpriseConfig {
                    arm_rest_booms: vec![20],
                    ..c.clone()
                },
                "arm_rest_booms",
            ),
            (
                EnterpriseConfig {
                    arm_rest_booms: vec![3, 3],
                    ..c.clone()
                },
                "arm_rest_booms",
            ),
            (
                EnterpriseConfig {
                    arm_rest_panel_point: 0,
                    ..c.clone()
                },
                "arm_rest_panel_point",
            ),
            (
                EnterpriseConfig {
                    arm_rest_stiffness_n_m: 0.0,
                    ..c.clone()
                },
                "arm_rest_stiffness_n_m",
            ),
        ] {
            let e = generate(&bad).unwrap_err().to_string();
            assert!(e.contains(field), "{e}");
        }
        // Without rest booms the other rest fields are not checked (the default panel point
        // need not exist in a coarser girder).
        generate(&EnterpriseConfig {
            panels: 4,
            lower_rings: vec![1, 2, 3, 4],
            upper_rings: vec![2, 4],
            upper_bracing_panels: vec![1, 2],
            mesh: 1,
            ..EnterpriseConfig::default()
        })
        .unwrap();
    }

    #[test]
    fn config_fields_list_every_field() {
        let t = toml::Table::try_from(EnterpriseConfig::default()).unwrap();
        let keys: Vec<&str> = t.keys().map(String::as_str).collect();
        let mut fields = EnterpriseConfig::FIELDS.to_vec();
        fields.sort_unstable();
        let mut keys = keys;
        keys.sort_unstable();
        assert_eq!(keys, fields);
    }

    #[test]
    fn bad_config_names_the_field() {
        let e = generate(&EnterpriseConfig {
            mesh: 0,
            ..EnterpriseConfig::default()
        })
        .unwrap_err()
        .to_string();
        assert!(e.contains("mesh"), "{e}");
        let e = generate(&EnterpriseConfig {
            lower_rings: vec![9],
            ..EnterpriseConfig::default()
        })
        .unwrap_err()
        .to_string();
        assert!(e.contains("lower_rings"), "{e}");
    }
}
