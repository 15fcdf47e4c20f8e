//! Post-processing of natural modes: generalised and effective masses, mode shapes at named
//! nodes, and the classification of wheel modes by nodal diameters.
//!
//! Everything here takes eigenpairs as plain data (eigenvalues and an `n x k` matrix of
//! vectors in equation space) so it does not depend on the solver that produced them.
//!
//! Effective mass (Chopra, Dynamics of Structures, sec. 13.2): for the rigid-body vector `r` of
//! a unit translation or rotation, the participation factor is `Gamma = phi^T M r / phi^T M
//! phi` and the effective mass `Gamma^2 phi^T M phi`; summed over all modes it gives the total
//! mass that the supports do not hold.
//!
//! Classification: the displacements of a ring of nodes around the symmetry axis (the 20
//! gondola interface points) are split into axial (out-of-plane), radial and tangential parts
//! and Fourier-analysed around the circumference. A cyclically symmetric structure's modes are
//! pure harmonics `cos(n theta)`, `sin(n theta)` (Thomas, Int. J. Numer. Meth. Eng. 14, 1979):
//! `n` is the number of nodal diameters. Out-of-plane `n = 0` is the umbrella mode, in-plane
//! tangential `n = 0` the torsion about the axis, out-of-plane `n >= 1` the bending modes
//! ("half up, half down" for n = 1, saddle for n = 2).

use faer::MatRef;
use nalgebra::Vector3;
use serde::Serialize;

use crate::error::{Error, Result};
use crate::fe::assembly::{RigidBodyMotion, System, sym_matvec};
use crate::fe::model::{CyclicSymmetry, NodeId};

/// What kind of motion a mode is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ModeKind {
    /// Rigid rotation / in-plane twist about the symmetry axis (in-plane, n = 0, tangential).
    Torsion,
    /// All interface points move along the axis together (out-of-plane, n = 0).
    Umbrella,
    /// Uniform radial expansion (in-plane, n = 0, radial).
    Breathing,
    /// Out-of-plane bending with `n >= 1` nodal diameters.
    Bending,
    /// In-plane deformation with `n >= 1` nodal diameters.
    InPlane,
    /// The interface ring hardly moves: a local mode of some member.
    Local,
    /// A zero-frequency rigid-body motion (free or partly free structure).
    RigidBody,
}

/// Plane of the dominant motion.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ModeFamily {
    /// Along the axis.
    OutOfPlane,
    /// Radial and tangential.
    InPlane,
}

/// Classification of one mode.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Classification {
    /// Kind.
    pub kind: ModeKind,
    /// Dominant plane.
    pub family: ModeFamily,
    /// Number of nodal diameters of the dominant harmonic.
    pub nodal_diameters: usize,
    /// Fraction of the ring's displacement energy in the dominant (family, n), 0..1.
    pub purity: f64,
    /// RMS translation of the ring nodes over the largest nodal translation of the mode.
    pub ring_participation: f64,
    /// Energy fraction per harmonic n = 0..=N/2 of the axial component.
    pub axial_harmonics: Vec<f64>,
    /// Energy fraction per harmonic of the in-plane (radial + tangential) components.
    pub in_plane_harmonics: Vec<f64>,
    /// A short label such as `torsion`, `umbrella`, `bending n=2`.
    pub label: String,
}

/// Axial, radial and tangential displacement components of ring nodes.
#[derive(Debug, Clone, PartialEq)]
pub struct RingGeometry {
    /// Unit axis.
    pub axis: Vector3<f64>,
    /// Angle of each node about the axis, rad.
    pub angles_rad: Vec<f64>,
    /// Unit radial direction of each node.
    pub radial: Vec<Vector3<f64>>,
    /// Unit tangential direction of each node (`axis x radial`).
    pub tangential: Vec<Vector3<f64>>,
}

impl RingGeometry {
    /// Geometry of `positions` around the axis of `symmetry`.
    pub fn new(symmetry: &CyclicSymmetry, positions: &[[f64; 3]]) -> Result<Self> {
        let axis = Vector3::from(symmetry.axis_direction).normalize();
        let p0 = Vector3::from(symmetry.axis_point_m);
        // A fixed reference direction perpendicular to the axis for the angles.
        let trial = if axis.x.abs() < 0.9 {
            Vector3::x()
        } else {
            Vector3::y()
        };
        let e1 = (trial - axis * axis.dot(&trial)).normalize();
        let e2 = axis.cross(&e1);
        let mut out = Self {
            axis,
            angles_rad: Vec::new(),
            radial: Vec::new(),
            tangential: Vec::new(),
        };
        for x in positions {
            let d = Vector3::from(*x) - p0;
            let d = d - axis * axis.dot(&d);
            if d.norm() < 1e-9 {
                return Err(Error::parameter(
                    "cyclic_symmetry.node_set",
                    "a ring node lies on the symmetry axis",
                ));
            }
            let er = d.normalize();
            out.angles_rad.push(er.dot(&e2).atan2(er.dot(&e1)));
            out.tangential.push(axis.cross(&er));
            out.radial.push(er);
        }
        Ok(out)
    }
}

fn harmonic_energies(values: &[f64], angles: &[f64], n_max: usize) -> Vec<f64> {
    (0..=n_max)
        .map(|n| {
            let (mut c, mut s) = (0.0, 0.0);
            for (v, t) in values.iter().zip(angles) {
                c += v * (n as f64 * t).cos();
                s += v * (n as f64 * t).sin();
            }
            // Normalised so that, for equally spaced nodes, the sum over n equals sum v^2 (Parseval).
            let m = values.len() as f64;
            let w = if n == 0 || 2 * n == values.len() {
                1.0
            } else {
                2.0
            };
            w * (c * c + s * s) / m
        })
        .collect()
}

/// Classifies a mode from the translations of the ring nodes (`ring_translations[k]`) and the
/// largest translation anywhere in the mode (`max_translation`).
pub fn classify(
    ring: &RingGeometry,
    ring_translations: &[[f64; 3]],
    max_translation: f64,
) -> Classification {
    let n_nodes = ring_translations.len();
    let n_max = n_nodes / 2;
    let mut axial = Vec::with_capacity(n_nodes);
    let mut radial = Vec::with_capacity(n_nodes);
    let mut tangential = Vec::with_capacity(n_nodes);
    for (k, u) in ring_translations.iter().enumerate() {
        let u = Vector3::from(*u);
        axial.push(u.dot(&ring.axis));
        radial.push(u.dot(&ring.radial[k]));
        tangential.push(u.dot(&ring.tangential[k]));
    }
    let ea = harmonic_energies(&axial, &ring.angles_rad, n_max);
    let er = harmonic_energies(&radial, &ring.angles_rad, n_max);
    let et = harmonic_energies(&tangential, &ring.angles_rad, n_max);
    let total: f64 = ea
        .iter()
        .chain(&er)
        .chain(&et)
        .sum::<f64>()
        .max(f64::MIN_POSITIVE);
    let axial_h: Vec<f64> = ea.iter().map(|e| e / total).collect();
    let in_plane_h: Vec<f64> = er.iter().zip(&et).map(|(r, t)| (r + t) / total).collect();
    let (mut best, mut family, mut n_best) = (-1.0, ModeFamily::OutOfPlane, 0);
    for n in 0..=n_max {
        if axial_h[n] > best {
            (best, family, n_best) = (axial_h[n], ModeFamily::OutOfPlane, n);
        }
        if in_plane_h[n] > best {
            (best, family, n_best) = (in_plane_h[n], ModeFamily::InPlane, n);
        }
    }
    let rms = (ring_translations
        .iter()
        .map(|u| u.iter().map(|x| x * x).sum::<f64>())
        .sum::<f64>()
        / n_nodes.max(1) as f64)
        .sqrt();
    let participation = if max_translation > 0.0 {
        rms / max_translation
    } else {
        0.0
    };
    let kind = if participation < 0.02 {
        ModeKind::Local
    } else {
        match (family, n_best) {
            (ModeFamily::OutOfPlane, 0) => ModeKind::Umbrella,
            (ModeFamily::InPlane, 0) if et[0] >= er[0] => ModeKind::Torsion,
            (ModeFamily::InPlane, 0) => ModeKind::Breathing,
            (ModeFamily::OutOfPlane, _) => ModeKind::Bending,
            (ModeFamily::InPlane, _) => ModeKind::InPlane,
        }
    };
    let label = match kind {
        ModeKind::Torsion => "torsion".to_string(),
        ModeKind::Umbrella => "umbrella".to_string(),
        ModeKind::Breathing => "breathing".to_string(),
        ModeKind::Bending => format!("bending n={n_best}"),
        ModeKind::InPlane => format!("in-plane n={n_best}"),
        ModeKind::Local => "local".to_string(),
        ModeKind::RigidBody => "rigid body".to_string(),
    };
    Classification {
        kind,
        family,
        nodal_diameters: n_best,
        purity: best.max(0.0),
        ring_participation: participation,
        axial_harmonics: axial_h,
        in_plane_harmonics: in_plane_h,
        label,
    }
}

/// Frequency below which a mode counts as a rigid-body mode, Hz.
pub const RIGID_BODY_HZ: f64 = 1e-3;

/// Marks a classification as a rigid-body mode if `frequency_hz` is below [`RIGID_BODY_HZ`]
/// (the shape of a zero-frequency mode is an arbitrary rigid motion, so its harmonic content
/// says nothing about the structure).
pub fn mark_rigid_body(c: &mut Classification, frequency_hz: f64) {
    if frequency_hz.abs() < RIGID_BODY_HZ {
        c.kind = ModeKind::RigidBody;
        c.label = "rigid body".to_string();
    }
}

/// The warning for zero-frequency modes (below [`RIGID_BODY_HZ`]) of a model that supports or
/// springs to ground hold: they are mechanisms (the structure moves without deforming), and the
/// nodes that move most in the first of them are named. `shape(j)` is mode `j` in equations.
pub fn mechanism_warning(
    system: &System,
    frequencies_hz: &[f64],
    shape: &dyn Fn(usize) -> Vec<f64>,
) -> Option<String> {
    if !system.is_held() {
        return None;
    }
    let zero: Vec<usize> = frequencies_hz
        .iter()
        .enumerate()
        .filter(|(_, f)| f.abs() < RIGID_BODY_HZ)
        .map(|(j, _)| j)
        .collect();
    let &first = zero.first()?;
    let motion = system.expand(&shape(first));
    let mut by_motion: Vec<(f64, NodeId)> = motion
        .iter()
        .zip(system.node_ids())
        .map(|(d, &id)| ((d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt(), id))
        .collect();
    by_motion.sort_by(|a, b| b.0.total_cmp(&a.0));
    let largest = by_motion.first().map_or(0.0, |m| m.0);
    let nodes: Vec<String> = by_motion
        .iter()
        .take_while(|m| m.0 >= 0.5 * largest && largest > 0.0)
        .take(8)
        .map(|m| m.1.to_string())
        .collect();
    Some(format!(
        "{} zero-frequency mode{} (below {RIGID_BODY_HZ} Hz) in a supported model: a mechanism, \
         the structure can move without deforming; mode {} moves most at node{} {}: check the \
         connections there (hinged bars, a missing support or rotational restraint)",
        zero.len(),
        if zero.len() == 1 { "" } else { "s" },
        first + 1,
        if nodes.len() == 1 { "" } else { "s" },
        if nodes.is_empty() {
            "(none: rotations only)".to_string()
        } else {
            nodes.join(", ")
        }
    ))
}

/// Directions for effective masses: translations x, y, z and rotations about x, y, z through
/// a reference point.
pub const EFFECTIVE_MASS_DIRECTIONS: [&str; 6] = ["x", "y", "z", "rx", "ry", "rz"];

/// Modal quantities of one mode.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ModalMasses {
    /// `phi^T M phi` (1 for mass-normalised vectors), kg.
    pub generalised_mass: f64,
    /// Participation factors for x, y, z (kg^0.5 for mass-normalised vectors) and rx, ry, rz.
    pub participation: [f64; 6],
    /// Effective masses: kg for x, y, z; kg m^2 for rx, ry, rz about the reference point.
    pub effective_mass: [f64; 6],
}

/// Generalised masses, participation factors and effective masses of each column of
/// `vectors`, with rotations taken about `reference_point_m`.
pub fn modal_masses(
    system: &System,
    vectors: MatRef<'_, f64>,
    reference_point_m: [f64; 3],
) -> Vec<ModalMasses> {
    let mass = system.mass();
    let rigid: Vec<Vec<f64>> = (0..6)
        .map(|d| {
            let mut a = [0.0; 3];
            a[d % 3] = 1.0;
            let motion = if d < 3 {
                RigidBodyMotion::Translation(a)
            } else {
                RigidBodyMotion::Rotation {
                    axis: a,
                    point_m: reference_point_m,
                }
            };
            sym_matvec(&mass, &system.rigid_body_vector(motion))
        })
        .collect();
    (0..vectors.ncols())
        .map(|j| {
            let phi: Vec<f64> = (0..vectors.nrows()).map(|i| vectors[(i, j)]).collect();
            let m_phi = sym_matvec(&mass, &phi);
            let gm: f64 = phi.iter().zip(&m_phi).map(|(a, b)| a * b).sum();
            let mut participation = [0.0; 6];
            let mut effective_mass = [0.0; 6];
            for d in 0..6 {
                let l: f64 = phi.iter().zip(&rigid[d]).map(|(a, b)| a * b).sum();
                participation[d] = l / gm;
                effective_mass[d] = l * l / gm;
            }
            ModalMasses {
                generalised_mass: gm,
                participation,
                effective_mass,
            }
        })
        .collect()
}

/// Physical displacements of the listed nodes for equation vector `q`.
pub fn node_displacements(system: &System, nodes: &[NodeId], q: &[f64]) -> Result<Vec<[f64; 6]>> {
    nodes
        .iter()
        .map(|&id| {
            let n = system.node_index(id).ok_or_else(|| {
                Error::parameter("nodes", format!("node {id} is not in the model"))
            })?;
            Ok(system.dofs().node_values(n, q))
        })
        .collect()
}

/// The largest nodal translation magnitude of `q`.
pub fn max_translation(system: &System, q: &[f64]) -> f64 {
    system
        .expand(q)
        .iter()
        .map(|u| (u[0] * u[0] + u[1] * u[1] + u[2] * u[2]).sqrt())
        .fold(0.0, f64::max)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ring(n: usize) -> (RingGeometry, Vec<[f64; 3]>) {
        let pos: Vec<[f64; 3]> = (0..n)
            .map(|k| {
                let t = 2.0 * std::f64::consts::PI * k as f64 / n as f64;
                [7.3 * t.cos(), 7.3 * t.sin(), 0.0]
            })
            .collect();
        let sym = CyclicSymmetry {
            sectors: n,
            axis_point_m: [0.0; 3],
            axis_direction: [0.0, 0.0, 1.0],
            node_set: "interface".into(),
        };
        (RingGeometry::new(&sym, &pos).unwrap(), pos)
    }

    #[test]
    fn pure_harmonics_are_classified() {
        let (g, _) = ring(20);
        // Out-of-plane n = 2 with a phase.
        let u: Vec<[f64; 3]> = g
            .angles_rad
            .iter()
            .map(|t| [0.0, 0.0, (2.0 * t + 0.4).cos()])
            .collect();
        let c = classify(&g, &u, 1.0);
        assert_eq!((c.kind, c.nodal_diameters), (ModeKind::Bending, 2));
        assert!((c.purity - 1.0).abs() < 1e-12, "{}", c.purity);
        // Tangential uniform: torsion.
        let u: Vec<[f64; 3]> = g
            .tangential
            .iter()
            .map(|t| [t.x * 0.1, t.y * 0.1, 0.0])
            .collect();
        assert_eq!(classify(&g, &u, 0.1).kind, ModeKind::Torsion);
        // Uniform axial: umbrella.
        let u = vec![[0.0, 0.0, 1.0]; 20];
        assert_eq!(classify(&g, &u, 1.0).kind, ModeKind::Umbrella);
        // A rigid in-plane translation is in-plane n = 1.
        let u = vec![[1.0, 0.0, 0.0]; 20];
        let c = classify(&g, &u, 1.0);
        assert_eq!((c.kind, c.nodal_diameters), (ModeKind::InPlane, 1));
        // Tiny ring motion: local.
        let u = vec![[0.0, 0.0, 1e-3]; 20];
        assert_eq!(classify(&g, &u, 1.0).kind, ModeKind::Local);
    }

    #[test]
    fn zero_frequency_modes_are_rigid_body() {
        let (g, _) = ring(20);
        let mut c = classify(&g, &vec![[0.0, 0.0, 1.0]; 20], 1.0);
        mark_rigid_body(&mut c, 2e-4);
        assert_eq!(c.kind, ModeKind::RigidBody);
        let mut c = classify(&g, &vec![[0.0, 0.0, 1.0]; 20], 1.0);
        mark_rigid_body(&mut c, 0.5);
        assert_eq!(c.kind, ModeKind::Umbrella);
    }

    #[test]
    fn harmonic_energies_satisfy_parseval() {
        let (g, _) = ring(20);
        let v: Vec<f64> = (0..20).map(|k| ((k * 7 + 3) % 11) as f64 - 5.0).collect();
        let e = harmonic_energies(&v, &g.angles_rad, 10);
        let sum: f64 = e.iter().sum();
        let direct: f64 = v.iter().map(|x| x * x).sum();
        assert!((sum - direct).abs() < 1e-9 * direct);
    }

    #[test]
    fn node_on_axis_is_rejected() {
        let sym = CyclicSymmetry {
            sectors: 3,
            axis_point_m: [0.0; 3],
            axis_direction: [0.0, 0.0, 2.0],
            node_set: "s".into(),
        };
        assert!(RingGeometry::new(&sym, &[[0.0, 0.0, 1.0]]).is_err());
    }
}
