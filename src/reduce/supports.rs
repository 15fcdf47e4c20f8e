//! Supports and joints attached to the boundary DOFs of a reduced model.
//!
//! The reduction is done on the free-floating frame. Whatever holds the frame (the Enterprise
//! bearing on the main beam, or simply "hub fixed") acts only on boundary DOFs, so it is
//! attached to the reduced matrices afterwards by a transformation `u_r = G u_s` and
//!
//! ```text
//! K_s = G^T K_r G + K_springs,   M_s = G^T M_r G,   C_s = G^T C_r G
//! ```
//!
//! - [`Support::Fixed`] removes boundary DOFs (their columns of `G` are dropped);
//! - [`Support::RigidCoupling`] couples a set of boundary nodes rigidly to a master point
//!   (small rotations: `u_s = u_m + theta_m x (x_s - x_m)`, `theta_s = theta_m`, the
//!   RBE2 / remote-point kinematics of [`crate::fe::System`]) and ties the master's six
//!   components to ground with springs (or rigidly, or not at all).
//!
//! Because the transformation `T` of a Guyan or Craig-Bampton reduction does not depend on
//! what is attached to the boundary, the supported reduced model is exactly the reduction of
//! the supported full model with the same boundary.

use std::collections::HashMap;

use faer::Mat;
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::fe::{Component, NodeId};

use super::boundary::{BoundaryDof, BoundaryNode};

/// Stiffness of one support spring component.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum Stiffness {
    /// A finite stiffness, N/m for translations and N m/rad for rotations.
    Elastic(f64),
    /// Rigid (written as the string `"rigid"`).
    Rigid(RigidTag),
}

/// The JSON tag `"rigid"`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum RigidTag {
    /// Rigid.
    #[serde(rename = "rigid")]
    Rigid,
}

impl Stiffness {
    /// Rigid stiffness.
    pub const RIGID: Self = Self::Rigid(RigidTag::Rigid);

    /// From a number; `inf` is rigid.
    pub fn from_value(v: f64) -> Self {
        if v.is_infinite() {
            Self::RIGID
        } else {
            Self::Elastic(v)
        }
    }

    /// The value (`inf` when rigid).
    pub fn value(self) -> f64 {
        match self {
            Self::Elastic(v) => v,
            Self::Rigid(_) => f64::INFINITY,
        }
    }
}

/// One spring component from a master point to ground.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SupportSpring {
    /// The component (global axes).
    pub component: Component,
    /// Its stiffness (N/m for translations, N m/rad for rotations, or `"rigid"`).
    pub stiffness: Stiffness,
}

/// A support acting on boundary nodes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum Support {
    /// Boundary DOFs held fixed.
    Fixed {
        /// Boundary node.
        node: NodeId,
        /// Fixed components.
        components: Vec<Component>,
    },
    /// Boundary nodes coupled rigidly to a master point, which springs tie to ground.
    RigidCoupling {
        /// Name (the source model's remote point, e.g. `bearing`).
        name: String,
        /// The coupled boundary nodes.
        nodes: Vec<NodeId>,
        /// Position of the master point, m.
        point_m: [f64; 3],
        /// Springs from the master to ground; components not listed are free.
        springs: Vec<SupportSpring>,
    },
}

impl Support {
    /// Every component of `node` fixed.
    pub fn fixed_node(node: NodeId) -> Self {
        Self::Fixed {
            node,
            components: Component::ALL.to_vec(),
        }
    }
}

/// A DOF of a supported reduced model.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum SupportedDof {
    /// A boundary DOF that stays as it is.
    Boundary {
        /// Node id.
        node: NodeId,
        /// Component.
        component: Component,
    },
    /// A free component of a rigid coupling's master point.
    Master {
        /// Support name.
        support: String,
        /// Component.
        component: Component,
    },
    /// A modal DOF (fixed-interface mode, 1-based).
    Modal {
        /// Mode number.
        mode: usize,
    },
}

/// A reduced model with supports attached.
#[derive(Debug, Clone)]
pub struct SupportedModel {
    /// `G`, `n_r x n_s`: reduced coordinates from supported coordinates.
    pub map: Mat<f64>,
    /// The DOFs of the supported model.
    pub dofs: Vec<SupportedDof>,
    /// `K_s`.
    pub stiffness: Mat<f64>,
    /// `M_s`.
    pub mass: Mat<f64>,
    /// `C_s`, when the reduced model has damping.
    pub damping: Option<Mat<f64>>,
}

impl SupportedModel {
    /// Reduced coordinates `G x` of supported coordinates `x`.
    pub fn to_reduced(&self, x: &[f64]) -> Vec<f64> {
        (0..self.map.nrows())
            .map(|i| (0..self.map.ncols()).map(|j| self.map[(i, j)] * x[j]).sum())
            .collect()
    }

    /// Supported load `G^T f` for a reduced load `f`.
    pub fn reduce_load(&self, load: &[f64]) -> Vec<f64> {
        (0..self.map.ncols())
            .map(|j| {
                (0..self.map.nrows())
                    .map(|i| self.map[(i, j)] * load[i])
                    .sum()
            })
            .collect()
    }
}

/// A reduced model's matrices with their boundary, as [`attach`] reads them: the boundary
/// `nodes`, the boundary `dofs` (the first `dofs.len()` rows) and `modal_dofs` modal rows.
#[derive(Debug, Clone, Copy)]
pub struct ReducedMatrices<'a> {
    /// The boundary nodes (positions of the coupled ones are needed).
    pub nodes: &'a [BoundaryNode],
    /// The boundary DOFs, in row order.
    pub dofs: &'a [BoundaryDof],
    /// Number of modal rows after the boundary rows.
    pub modal_dofs: usize,
    /// Reduced stiffness.
    pub stiffness: &'a Mat<f64>,
    /// Reduced mass.
    pub mass: &'a Mat<f64>,
    /// Reduced damping, if any.
    pub damping: Option<&'a Mat<f64>>,
}

/// Attaches `supports` to a reduced model.
pub fn attach(reduced: &ReducedMatrices<'_>, supports: &[Support]) -> Result<SupportedModel> {
    let nr = reduced.dofs.len() + reduced.modal_dofs;
    let (stiffness, mass) = (reduced.stiffness, reduced.mass);
    if stiffness.nrows() != nr || mass.nrows() != nr {
        return Err(Error::parameter(
            "supports",
            format!(
                "the reduced matrices are {} x {}, the DOF list has {nr} entries",
                stiffness.nrows(),
                stiffness.ncols()
            ),
        ));
    }
    let position: HashMap<NodeId, [f64; 3]> =
        reduced.nodes.iter().map(|n| (n.id, n.xyz_m)).collect();
    let held = HeldNodes::of(supports, &position)?;
    let coordinates = Coordinates::new(reduced, supports, &held);
    let g = coordinates.map(reduced, supports, &held, &position);
    let mut k_s = congruence_dense(stiffness, &g);
    for &(col, k) in &coordinates.springs {
        k_s[(col, col)] += k;
    }
    let m_s = congruence_dense(mass, &g);
    let c_s = reduced.damping.map(|c| congruence_dense(c, &g));
    Ok(SupportedModel {
        map: g,
        dofs: coordinates.dofs,
        stiffness: k_s,
        mass: m_s,
        damping: c_s,
    })
}

/// What the supports do to each boundary node: fixed components, or coupled to support `s`.
struct HeldNodes {
    fixed: HashMap<NodeId, Vec<Component>>,
    coupled: HashMap<NodeId, usize>,
}

impl HeldNodes {
    /// Checks `supports` against the boundary nodes at `position` and sorts their nodes.
    fn of(supports: &[Support], position: &HashMap<NodeId, [f64; 3]>) -> Result<Self> {
        let mut fixed: HashMap<NodeId, Vec<Component>> = HashMap::new();
        let mut coupled: HashMap<NodeId, usize> = HashMap::new();
        let unknown = |id: NodeId| {
            Error::parameter(
                "supports",
                format!("node {id} is not a boundary node of the reduced model"),
            )
        };
        for (s, support) in supports.iter().enumerate() {
            match support {
                Support::Fixed { node, components } => {
                    if !position.contains_key(node) {
                        return Err(unknown(*node));
                    }
                    fixed.entry(*node).or_default().extend(components);
                }
                Support::RigidCoupling {
                    name,
                    nodes: members,
                    point_m,
                    springs,
                } => {
                    check_coupling(name, members, point_m, springs)?;
                    for id in members {
                        if !position.contains_key(id) {
                            return Err(unknown(*id));
                        }
                        if coupled.insert(*id, s).is_some() {
                            return Err(Error::parameter(
                                "supports",
                                format!("node {id} is in more than one rigid coupling"),
                            ));
                        }
                    }
                }
            }
        }
        if let Some(id) = fixed.keys().find(|id| coupled.contains_key(id)) {
            return Err(Error::parameter(
                "supports",
                format!(
                    "node {id} is both fixed and rigidly coupled; fix the coupling's master \
                     instead"
                ),
            ));
        }
        Ok(Self { fixed, coupled })
    }
}

/// Fails unless the rigid coupling `name` couples some node to a finite point with
/// non-negative springs.
fn check_coupling(
    name: &str,
    members: &[NodeId],
    point_m: &[f64; 3],
    springs: &[SupportSpring],
) -> Result<()> {
    if members.is_empty() {
        return Err(Error::parameter(
            "supports",
            format!("rigid coupling `{name}` couples no node"),
        ));
    }
    if point_m.iter().any(|v| !v.is_finite()) {
        return Err(Error::parameter(
            "supports",
            format!("rigid coupling `{name}`: point_m must be finite"),
        ));
    }
    for sp in springs {
        let v = sp.stiffness.value();
        if v.is_nan() || v < 0.0 {
            return Err(Error::parameter(
                "supports",
                format!(
                    "rigid coupling `{name}`: stiffness of {} must be >= 0 or \"rigid\", got {v}",
                    sp.component.name()
                ),
            ));
        }
    }
    Ok(())
}

/// The supported coordinates: kept boundary DOFs, free master components, modal DOFs.
struct Coordinates {
    dofs: Vec<SupportedDof>,
    /// (reduced row, supported column) of each kept boundary DOF.
    kept: Vec<(usize, usize)>,
    /// `master_column[s][c]`: supported column of component `c` of support `s`'s master
    /// (None: rigid, or not a coupling).
    master_column: Vec<[Option<usize>; 6]>,
    /// (column, stiffness) of each master spring to ground.
    springs: Vec<(usize, f64)>,
    /// Supported column of the first modal DOF.
    modal_start: usize,
}

impl Coordinates {
    fn new(reduced: &ReducedMatrices<'_>, supports: &[Support], held: &HeldNodes) -> Self {
        let mut dofs = Vec::new();
        let mut kept = Vec::new();
        for (row, d) in reduced.dofs.iter().enumerate() {
            let is_fixed = held
                .fixed
                .get(&d.node)
                .is_some_and(|c| c.contains(&d.component));
            if is_fixed || held.coupled.contains_key(&d.node) {
                continue;
            }
            kept.push((row, dofs.len()));
            dofs.push(SupportedDof::Boundary {
                node: d.node,
                component: d.component,
            });
        }
        let mut master_column: Vec<[Option<usize>; 6]> = vec![[None; 6]; supports.len()];
        let mut springs_out = Vec::new();
        for (s, support) in supports.iter().enumerate() {
            let Support::RigidCoupling { name, springs, .. } = support else {
                continue;
            };
            for c in Component::ALL {
                let spring = springs
                    .iter()
                    .filter(|sp| sp.component == c)
                    .map(|sp| sp.stiffness.value())
                    .fold(0.0, |a, v| a + v);
                if spring.is_infinite() {
                    continue;
                }
                let col = dofs.len();
                master_column[s][c.index()] = Some(col);
                dofs.push(SupportedDof::Master {
                    support: name.clone(),
                    component: c,
                });
                if spring > 0.0 {
                    springs_out.push((col, spring));
                }
            }
        }
        let modal_start = dofs.len();
        for k in 0..reduced.modal_dofs {
            dofs.push(SupportedDof::Modal { mode: k + 1 });
        }
        Self {
            dofs,
            kept,
            master_column,
            springs: springs_out,
            modal_start,
        }
    }

    /// `G`: reduced coordinates from these supported coordinates.
    fn map(
        &self,
        reduced: &ReducedMatrices<'_>,
        supports: &[Support],
        held: &HeldNodes,
        position: &HashMap<NodeId, [f64; 3]>,
    ) -> Mat<f64> {
        let boundary = reduced.dofs.len();
        let mut g = Mat::<f64>::zeros(boundary + reduced.modal_dofs, self.dofs.len());
        for &(row, col) in &self.kept {
            g[(row, col)] = 1.0;
        }
        for k in 0..reduced.modal_dofs {
            g[(boundary + k, self.modal_start + k)] = 1.0;
        }
        for (row, d) in reduced.dofs.iter().enumerate() {
            let Some(&s) = held.coupled.get(&d.node) else {
                continue;
            };
            let Support::RigidCoupling { point_m, .. } = &supports[s] else {
                continue;
            };
            let x = position[&d.node];
            let r = [x[0] - point_m[0], x[1] - point_m[1], x[2] - point_m[2]];
            // u_s = u_m + theta_m x r ; theta_s = theta_m.
            let combo: Vec<(usize, f64)> = match d.component {
                Component::Ux => vec![(0, 1.0), (4, r[2]), (5, -r[1])],
                Component::Uy => vec![(1, 1.0), (5, r[0]), (3, -r[2])],
                Component::Uz => vec![(2, 1.0), (3, r[1]), (4, -r[0])],
                c => vec![(c.index(), 1.0)],
            };
            for (c, w) in combo {
                if let Some(col) = self.master_column[s][c] {
                    g[(row, col)] += w;
                }
            }
        }
        g
    }
}

fn congruence_dense(a: &Mat<f64>, g: &Mat<f64>) -> Mat<f64> {
    let mut out = g.transpose() * a * g;
    super::projection::symmetrise(&mut out);
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn node(id: NodeId, x: f64, y: f64) -> BoundaryNode {
        BoundaryNode {
            id,
            name: None,
            xyz_m: [x, y, 0.0],
        }
    }

    fn dofs(ids: &[NodeId]) -> Vec<BoundaryDof> {
        ids.iter()
            .flat_map(|&node| {
                Component::ALL
                    .iter()
                    .map(move |&component| BoundaryDof { node, component })
            })
            .collect()
    }

    /// The matrices of a test model: `k` as stiffness and mass, no damping.
    fn matrices<'a>(
        nodes: &'a [BoundaryNode],
        dofs: &'a [BoundaryDof],
        modal_dofs: usize,
        k: &'a Mat<f64>,
    ) -> ReducedMatrices<'a> {
        ReducedMatrices {
            nodes,
            dofs,
            modal_dofs,
            stiffness: k,
            mass: k,
            damping: None,
        }
    }

    #[test]
    fn fixing_removes_rows_and_columns() {
        let nodes = [node(1, 0.0, 0.0), node(2, 1.0, 0.0)];
        let d = dofs(&[1, 2]);
        let k = Mat::from_fn(13, 13, |i, j| if i == j { 1.0 + i as f64 } else { 0.0 });
        let s = attach(&matrices(&nodes, &d, 1, &k), &[Support::fixed_node(1)]).unwrap();
        assert_eq!(s.dofs.len(), 7);
        assert_eq!(s.stiffness[(0, 0)], 7.0);
        assert_eq!(s.stiffness[(6, 6)], 13.0);
        assert_eq!(s.dofs[6], SupportedDof::Modal { mode: 1 });
    }

    #[test]
    fn rigid_coupling_moves_nodes_with_the_master() {
        // Two nodes at (1, 0) and (-1, 0) coupled to a master at the origin, master free in
        // rz only: rotating it by theta moves node 1 by +theta in y, node 2 by -theta.
        let nodes = [node(1, 1.0, 0.0), node(2, -1.0, 0.0)];
        let d = dofs(&[1, 2]);
        let k = Mat::<f64>::zeros(12, 12);
        let mut springs: Vec<SupportSpring> = Component::ALL[..5]
            .iter()
            .map(|&component| SupportSpring {
                component,
                stiffness: Stiffness::RIGID,
            })
            .collect();
        springs.push(SupportSpring {
            component: Component::Rz,
            stiffness: Stiffness::Elastic(5.0),
        });
        let support = Support::RigidCoupling {
            name: "hub".into(),
            nodes: vec![1, 2],
            point_m: [0.0, 0.0, 0.0],
            springs,
        };
        let s = attach(&matrices(&nodes, &d, 0, &k), &[support]).unwrap();
        assert_eq!(s.dofs.len(), 1);
        assert_eq!(s.stiffness[(0, 0)], 5.0);
        let u = s.to_reduced(&[0.1]);
        assert!((u[1] - 0.1).abs() < 1e-15 && (u[7] + 0.1).abs() < 1e-15);
        assert!((u[5] - 0.1).abs() < 1e-15 && (u[11] - 0.1).abs() < 1e-15);
    }

    #[test]
    fn bad_supports_name_the_problem() {
        let nodes = [node(1, 0.0, 0.0)];
        let d = dofs(&[1]);
        let k = Mat::<f64>::zeros(6, 6);
        let e = attach(&matrices(&nodes, &d, 0, &k), &[Support::fixed_node(9)])
            .unwrap_err()
            .to_string();
        assert!(e.contains("node 9"), "{e}");
        let both = [
            Support::fixed_node(1),
            Support::RigidCoupling {
                name: "x".into(),
                nodes: vec![1],
                point_m: [0.0; 3],
                springs: vec![],
            },
        ];
        assert!(attach(&matrices(&nodes, &d, 0, &k), &both).is_err());
    }

    #[test]
    fn stiffness_serialises_as_number_or_rigid() {
        let s = SupportSpring {
            component: Component::Rx,
            stiffness: Stiffness::RIGID,
        };
        let j = serde_json::to_string(&s).unwrap();
        assert_eq!(j, r#"{"component":"rx","stiffness":"rigid"}"#);
        let back: SupportSpring = serde_json::from_str(&j).unwrap();
        assert_eq!(back, s);
        let e: SupportSpring =
            serde_json::from_str(r#"{"component":"rz","stiffness":2.5e7}"#).unwrap();
        assert_eq!(e.stiffness.value(), 2.5e7);
    }
}
