//! A toy reduced frame with closed-form answers, for the unit tests of the frame models.

use faer::Mat;

use crate::fe::{Component, NodeId};
use crate::reduce::ReducedModel;
use crate::reduce::reduced_model::SourceInfo;
use crate::reduce::{BoundaryDof, BoundaryNode, Method};

pub const K: f64 = 1e6;
pub const M: f64 = 3.0;

/// A toy "frame": `n` rim nodes on radius 2 m (ux, uy, uz only), each on its own spring
/// `K` to ground with lumped mass `M`: every deflection has a closed form.
pub fn toy(n: usize, z_of_last: f64) -> ReducedModel {
    let nodes: Vec<BoundaryNode> = (0..n)
        .map(|i| {
            let a = std::f64::consts::TAU * i as f64 / n as f64;
            BoundaryNode {
                id: i as NodeId + 1,
                name: Some(format!("tip_{i}")),
                xyz_m: [
                    2.0 * a.cos(),
                    2.0 * a.sin(),
                    if i == n - 1 { z_of_last } else { 0.0 },
                ],
            }
        })
        .collect();
    let boundary_dofs: Vec<BoundaryDof> = nodes
        .iter()
        .flat_map(|b| {
            [Component::Ux, Component::Uy, Component::Uz].map(|component| BoundaryDof {
                node: b.id,
                component,
            })
        })
        .collect();
    let d = boundary_dofs.len();
    let nodes_xyz: Vec<[f64; 3]> = nodes.iter().map(|b| b.xyz_m).collect();
    ReducedModel {
        method: Method::Guyan,
        nodes,
        boundary_dofs,
        fixed_interface_frequencies_hz: vec![],
        stiffness: Mat::from_fn(d, d, |i, j| if i == j { K } else { 0.0 }),
        mass: Mat::from_fn(d, d, |i, j| if i == j { M } else { 0.0 }),
        damping: None,
        gravity_m_s2: [0.0, 0.0, -9.81],
        supports: vec![],
        excluded_masses: vec![],
        source: SourceInfo {
            model_name: "toy".into(),
            model_file: None,
            full_equations: d,
            excluded_groups: vec![],
            parameters: vec![],
        },
        notes: vec![],
        inertia: Some(toy_inertia(&nodes_xyz, d)),
    }
}

/// T = I, lumped mass M on every translation: `l_e = M E_e x_n`, `J_cd` = M on the
/// (node c, node d) pairs.
fn toy_inertia(xyz: &[[f64; 3]], d: usize) -> crate::reduce::inertia::FrameInertia {
    use crate::reduce::inertia::unit_field;
    let loads: [Vec<f64>; 6] = std::array::from_fn(|e| {
        let f = unit_field(e);
        (0..d)
            .map(|row| {
                let (p, c) = (row / 3, row % 3);
                M * (0..3).map(|k| f[c][k] * xyz[p][k]).sum::<f64>()
            })
            .collect()
    });
    let mats = std::array::from_fn(|e| {
        let (c, dd) = crate::reduce::inertia::FIELD_ENTRIES[e];
        Mat::from_fn(d, d, |i, j| {
            if i / 3 == j / 3 && i % 3 == c && j % 3 == dd {
                M
            } else {
                0.0
            }
        })
    });
    crate::reduce::inertia::FrameInertia {
        linear_field_loads: loads,
        translational_mass: mats,
        lumped_mass_kg: M * (d / 3) as f64,
    }
}
