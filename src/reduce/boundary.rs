//! Boundary selection: which nodes of a model are kept as physical DOFs of the reduced model.
//!
//! A boundary is a list of nodes (the gondola interface points and the remote points on the
//! axis for the Enterprise frame) and the degrees of freedom of those nodes that are equations
//! of the assembled [`System`]: every free component, in node order and component order
//! `ux, uy, uz, rx, ry, rz`. A component that is fixed by a support or unused (the rotations of
//! a node joined only by bars) is not an equation and therefore not a boundary DOF; a node that
//! is rigidly coupled to a remote point has no equations of its own and cannot be a boundary
//! node (select the remote point instead).
//!
//! The user names boundary nodes by node-set name, node name, remote-point name or numeric
//! node id; [`DEFAULT_BOUNDARY`] is the paper's choice for the Enterprise model (the node sets
//! `interface` and `remote_points`: 22 nodes, 132 DOF).

use std::collections::HashSet;

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::fe::{Component, DofStatus, Model, NodeId, System};

/// The paper's boundary for the Enterprise model: the 20 gondola interface points (node set
/// `interface`) and the 2 remote points on the wheel axis (node set `remote_points`).
pub const DEFAULT_BOUNDARY: [&str; 2] = ["interface", "remote_points"];

/// A boundary node.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BoundaryNode {
    /// Node id in the source model.
    pub id: NodeId,
    /// Node name in the source model, if it has one.
    pub name: Option<String>,
    /// Position (x, y, z), m.
    pub xyz_m: [f64; 3],
}

/// One physical degree of freedom of a boundary node.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct BoundaryDof {
    /// Node id.
    pub node: NodeId,
    /// Component (global axes).
    pub component: Component,
}

/// The boundary of a reduction: its nodes and, in row order, its degrees of freedom.
#[derive(Debug, Clone, PartialEq)]
pub struct Boundary {
    /// Boundary nodes, in the order selected.
    pub nodes: Vec<BoundaryNode>,
    /// Boundary DOFs in the row order of the reduced matrices.
    pub dofs: Vec<BoundaryDof>,
    /// Equation number in the source [`System`] of each entry of `dofs`.
    pub equations: Vec<usize>,
    /// Components of boundary nodes that are not equations (fixed or unused), for the report.
    pub skipped: Vec<(BoundaryDof, DofStatus)>,
}

impl Boundary {
    /// Selects the boundary nodes named by `items` (node-set names, node names, remote-point
    /// names or numeric ids; duplicates are kept once, in first-mention order). An empty list
    /// means [`DEFAULT_BOUNDARY`].
    ///
    /// Errors name every item that matches nothing, and every node that is rigidly coupled to
    /// a remote point or has no free DOF in `system`.
    pub fn select<S: AsRef<str>>(model: &Model, system: &System, items: &[S]) -> Result<Self> {
        let ids = if items.is_empty() {
            resolve_default(model)?
        } else {
            resolve_names(model, items)?
        };
        Self::from_node_ids(system, &ids, model)
    }

    /// The boundary made of the nodes `ids` (in that order).
    pub fn from_node_ids(system: &System, ids: &[NodeId], model: &Model) -> Result<Self> {
        if ids.is_empty() {
            return Err(Error::parameter("boundary", "selects no node"));
        }
        let dofs_map = system.dofs();
        let mut nodes = Vec::with_capacity(ids.len());
        let mut dofs = Vec::new();
        let mut equations = Vec::new();
        let mut skipped = Vec::new();
        let mut coupled = Vec::new();
        let mut empty = Vec::new();
        for &id in ids {
            let Some(index) = system.node_index(id) else {
                return Err(Error::parameter(
                    "boundary",
                    format!("node {id} is not in the assembled model"),
                ));
            };
            let statuses: Vec<DofStatus> = Component::ALL
                .iter()
                .map(|&c| dofs_map.status(index, c))
                .collect();
            if statuses.contains(&DofStatus::Slave) {
                let master = model
                    .remote_points
                    .iter()
                    .find(|r| r.slaves.contains(&id))
                    .map_or_else(|| "a remote point".to_string(), |r| format!("`{}`", r.name));
                coupled.push(format!("{id} (coupled to {master})"));
                continue;
            }
            let mut any = false;
            for (c, status) in Component::ALL.iter().zip(&statuses) {
                let dof = BoundaryDof {
                    node: id,
                    component: *c,
                };
                match status {
                    DofStatus::Free(eq) => {
                        dofs.push(dof);
                        equations.push(*eq);
                        any = true;
                    }
                    other => skipped.push((dof, *other)),
                }
            }
            if !any {
                empty.push(id.to_string());
                continue;
            }
            let name = model
                .nodes
                .iter()
                .find(|n| n.id == id)
                .and_then(|n| n.name.clone());
            nodes.push(BoundaryNode {
                id,
                name,
                xyz_m: system.coordinates_m()[index],
            });
        }
        if !coupled.is_empty() {
            return Err(Error::parameter(
                "boundary",
                format!(
                    "node(s) {} are rigidly coupled to a remote point and have no DOFs of their \
                     own; select the remote point's node instead",
                    coupled.join(", ")
                ),
            ));
        }
        if !empty.is_empty() {
            return Err(Error::parameter(
                "boundary",
                format!(
                    "node(s) {} have no free DOF (fixed by supports or unconnected)",
                    empty.join(", ")
                ),
            ));
        }
        Ok(Self {
            nodes,
            dofs,
            equations,
            skipped,
        })
    }

    /// Number of boundary DOFs.
    pub fn dof_count(&self) -> usize {
        self.dofs.len()
    }

    /// Row of DOF `component` of node `node` among the boundary DOFs.
    pub fn position(&self, node: NodeId, component: Component) -> Option<usize> {
        self.dofs
            .iter()
            .position(|d| d.node == node && d.component == component)
    }

    /// The boundary node with id `id`.
    pub fn node(&self, id: NodeId) -> Option<&BoundaryNode> {
        self.nodes.iter().find(|n| n.id == id)
    }
}

fn resolve_default(model: &Model) -> Result<Vec<NodeId>> {
    let missing: Vec<&str> = DEFAULT_BOUNDARY
        .iter()
        .copied()
        .filter(|s| model.node_set(s).is_none())
        .collect();
    if !missing.is_empty() {
        return Err(Error::parameter(
            "boundary",
            format!(
                "the model has no node set {} (the default boundary); name the boundary nodes \
                 explicitly (node sets, node names, remote points or ids)",
                missing
                    .iter()
                    .map(|s| format!("`{s}`"))
                    .collect::<Vec<_>>()
                    .join(" or ")
            ),
        ));
    }
    resolve_names(model, &DEFAULT_BOUNDARY)
}

/// Resolves boundary items to node ids (order kept, duplicates dropped).
pub fn resolve_names<S: AsRef<str>>(model: &Model, items: &[S]) -> Result<Vec<NodeId>> {
    let known: HashSet<NodeId> = model.nodes.iter().map(|n| n.id).collect();
    let mut ids = Vec::new();
    let mut unknown = Vec::new();
    for item in items {
        let item = item.as_ref().trim();
        if let Some(set) = model.node_set(item) {
            ids.extend(set.nodes.iter().copied());
        } else if let Some(node) = model.node_by_name(item) {
            ids.push(node.id);
        } else if let Some(r) = model.remote_points.iter().find(|r| r.name == item) {
            ids.push(r.node);
        } else if let Some(id) = item.parse::<NodeId>().ok().filter(|id| known.contains(id)) {
            ids.push(id);
        } else {
            unknown.push(format!("`{item}`"));
        }
    }
    if !unknown.is_empty() {
        let sets: Vec<&str> = model.node_sets.iter().map(|s| s.name.as_str()).collect();
        return Err(Error::parameter(
            "boundary",
            format!(
                "{} match(es) no node set, node name, remote point or node id of the model \
                 (node sets: {})",
                unknown.join(", "),
                if sets.is_empty() {
                    "none".to_string()
                } else {
                    sets.join(", ")
                }
            ),
        ));
    }
    let mut seen = HashSet::new();
    ids.retain(|id| seen.insert(*id));
    Ok(ids)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fe::builder::{MemberSpec, ModelBuilder};
    use crate::fe::material::Material;
    use crate::fe::model::{NodeSet, RemotePoint, Support};
    use crate::fe::section::{Section, SectionShape};
    use crate::fe::{AssemblyOptions, Model};

    /// A 3-element beam 1-3-4-2, a bar from node 3 to node 5, a beam 2-6 and a remote point
    /// (node 100) coupled to node 6.
    fn model() -> Model {
        let mut m = Model::new("t");
        m.materials.push(Material::steel("steel"));
        m.sections.push(Section {
            name: "s".into(),
            shape: SectionShape::SolidRound { diameter_m: 0.05 },
        });
        let mut b = ModelBuilder::new(m);
        let spec = MemberSpec::new("s", "steel", "g", [0.0, 0.0, 1.0]);
        let n0 = b.named_node([0.0, 0.0, 0.0], "left");
        let n3 = b.named_node([3.0, 0.0, 0.0], "right");
        b.beam_member(n0, n3, 3, &spec);
        let hang = b.node([1.0, -1.0, 0.0]);
        let tip = b.node([3.0, 1.0, 0.0]);
        b.bar(3, hang, &spec);
        let mut m = b.finish();
        m.elements.push(crate::fe::Element {
            kind: crate::fe::ElementType::Beam,
            nodes: [n3, tip],
            section: "s".into(),
            material: "steel".into(),
            orientation: Some([0.0, 0.0, 1.0]),
            theory: None,
            mass: None,
            group: None,
        });
        let master = 100;
        m.nodes.push(crate::fe::Node {
            id: master,
            xyz_m: [4.0, 0.0, 0.0],
            name: None,
        });
        m.remote_points.push(RemotePoint {
            name: "hub".into(),
            node: master,
            slaves: vec![tip],
            group: None,
        });
        m.supports.push(Support {
            node: n0,
            dofs: vec!["ux".into()],
            group: None,
        });
        m.node_sets.push(NodeSet {
            name: "ends".into(),
            nodes: vec![n0, n3],
        });
        m
    }

    fn system(m: &Model) -> System {
        System::build(m, &AssemblyOptions::default()).unwrap()
    }

    #[test]
    fn selects_sets_names_remote_points_and_ids_in_order_without_duplicates() {
        let m = model();
        let s = system(&m);
        let b = Boundary::select(&m, &s, &["ends", "right", "hub", "3"]).unwrap();
        let ids: Vec<NodeId> = b.nodes.iter().map(|n| n.id).collect();
        assert_eq!(ids, vec![1, 2, 100, 3]);
        // Node 1 (left) has ux fixed: 5 DOFs; the others 6.
        assert_eq!(b.dof_count(), 5 + 6 + 6 + 6);
        assert_eq!(b.skipped.len(), 1);
        assert_eq!(b.skipped[0].0.component, Component::Ux);
        assert_eq!(b.position(2, Component::Ux), Some(5));
        assert_eq!(b.node(1).unwrap().name.as_deref(), Some("left"));
        for (d, &eq) in b.dofs.iter().zip(&b.equations) {
            let n = s.node_index(d.node).unwrap();
            assert_eq!(s.dofs().equation(n, d.component), Some(eq));
        }
    }

    #[test]
    fn unknown_names_are_all_named() {
        let m = model();
        let s = system(&m);
        let e = Boundary::select(&m, &s, &["ends", "nope", "999", "alsonot"])
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("`nope`") && e.contains("`999`") && e.contains("`alsonot`"),
            "{e}"
        );
        assert!(e.contains("ends"), "lists the node sets: {e}");
    }

    #[test]
    fn default_boundary_needs_the_node_sets() {
        let m = model();
        let s = system(&m);
        let e = Boundary::select::<&str>(&m, &s, &[])
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("`interface`") && e.contains("`remote_points`"),
            "{e}"
        );
    }

    #[test]
    fn coupled_and_dof_less_nodes_are_rejected() {
        let m = model();
        let s = system(&m);
        // Node 6 (tip) is a slave of `hub`.
        let tip = m.remote_points[0].slaves[0];
        let e = Boundary::select(&m, &s, &[tip.to_string()])
            .unwrap_err()
            .to_string();
        assert!(e.contains(&tip.to_string()) && e.contains("`hub`"), "{e}");
        // A node with every DOF fixed.
        let mut m2 = model();
        m2.supports[0].dofs = vec!["all".into()];
        let s2 = system(&m2);
        let e = Boundary::select(&m2, &s2, &["left"])
            .unwrap_err()
            .to_string();
        assert!(e.contains("no free DOF"), "{e}");
    }

    #[test]
    fn bar_only_node_contributes_translations_only() {
        let m = model();
        let s = system(&m);
        let hang = 5;
        let b = Boundary::select(&m, &s, &[hang.to_string()]).unwrap();
        assert_eq!(b.dof_count(), 3);
        assert!(b.skipped.iter().all(|(_, st)| *st == DofStatus::Unused));
    }
}
