//! Conveniences for building models in code: nodes by position, members split into several
//! beam elements, bars, springs and masses. The Enterprise generator and the tests use it; it
//! only appends to a [`Model`], whose [`Model::validate`] remains the single check.

use crate::fe::element::BeamTheory;
use crate::fe::model::{Element, ElementType, Model, Node, NodeId, PointMass};
use crate::fe::parameters::Value;

/// Appends nodes and elements to a model, numbering nodes consecutively.
#[derive(Debug)]
pub struct ModelBuilder {
    /// The model being built.
    pub model: Model,
    next_id: NodeId,
    positions: std::collections::HashMap<NodeId, [f64; 3]>,
}

/// Properties shared by the elements of one member.
#[derive(Debug, Clone)]
pub struct MemberSpec {
    /// Section name.
    pub section: String,
    /// Material name.
    pub material: String,
    /// Group name.
    pub group: Option<String>,
    /// Beams: reference vector (direction of the section height).
    pub orientation: [f64; 3],
    /// Beams: theory override.
    pub theory: Option<BeamTheory>,
}

impl MemberSpec {
    /// A member of `section` / `material` in `group`, section height along `orientation`.
    pub fn new(section: &str, material: &str, group: &str, orientation: [f64; 3]) -> Self {
        Self {
            section: section.to_string(),
            material: material.to_string(),
            group: Some(group.to_string()),
            orientation,
            theory: None,
        }
    }
}

impl ModelBuilder {
    /// Starts from `model` (which may already hold materials, sections, parameters).
    pub fn new(model: Model) -> Self {
        let next_id = model.nodes.iter().map(|n| n.id).max().unwrap_or(0) + 1;
        let positions = model.nodes.iter().map(|n| (n.id, n.xyz_m)).collect();
        Self {
            model,
            next_id,
            positions,
        }
    }

    /// Adds a node and returns its id.
    pub fn node(&mut self, xyz_m: [f64; 3]) -> NodeId {
        let id = self.next_id;
        self.next_id += 1;
        self.positions.insert(id, xyz_m);
        self.model.nodes.push(Node {
            id,
            xyz_m,
            name: None,
        });
        id
    }

    /// Adds a named node and returns its id.
    pub fn named_node(&mut self, xyz_m: [f64; 3], name: impl Into<String>) -> NodeId {
        let id = self.node(xyz_m);
        if let Some(n) = self.model.nodes.last_mut() {
            n.name = Some(name.into());
        }
        id
    }

    /// Position of node `id` (NaN for an unknown id, which validation then rejects).
    pub fn position(&self, id: NodeId) -> [f64; 3] {
        self.positions.get(&id).copied().unwrap_or([f64::NAN; 3])
    }

    /// A straight member from node `a` to node `b` split into `elements` beam elements (at
    /// least one); returns all node ids along it, `a` first and `b` last.
    pub fn beam_member(
        &mut self,
        a: NodeId,
        b: NodeId,
        elements: usize,
        spec: &MemberSpec,
    ) -> Vec<NodeId> {
        let elements = elements.max(1);
        let (pa, pb) = (self.position(a), self.position(b));
        let mut ids = vec![a];
        for k in 1..elements {
            let t = k as f64 / elements as f64;
            ids.push(self.node([
                pa[0] + t * (pb[0] - pa[0]),
                pa[1] + t * (pb[1] - pa[1]),
                pa[2] + t * (pb[2] - pa[2]),
            ]));
        }
        ids.push(b);
        for w in ids.windows(2) {
            self.model.elements.push(Element {
                kind: ElementType::Beam,
                nodes: [w[0], w[1]],
                section: spec.section.clone(),
                material: spec.material.clone(),
                orientation: Some(spec.orientation),
                theory: spec.theory,
                mass: None,
                group: spec.group.clone(),
            });
        }
        ids
    }

    /// A hinged member as one bar element.
    pub fn bar(&mut self, a: NodeId, b: NodeId, spec: &MemberSpec) {
        self.model.elements.push(Element {
            kind: ElementType::Bar,
            nodes: [a, b],
            section: spec.section.clone(),
            material: spec.material.clone(),
            orientation: None,
            theory: None,
            mass: None,
            group: spec.group.clone(),
        });
    }

    /// A point mass.
    pub fn point_mass(&mut self, node: NodeId, mass_kg: Value, group: Option<&str>) {
        self.model.point_masses.push(PointMass {
            node,
            mass_kg,
            inertia_kg_m2: None,
            group: group.map(str::to_string),
        });
    }

    /// Finishes and returns the model.
    pub fn finish(self) -> Model {
        self.model
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn member_nodes_are_evenly_spaced() {
        let mut b = ModelBuilder::new(Model::new("t"));
        let a = b.node([0.0, 0.0, 0.0]);
        let c = b.node([3.0, 0.0, 0.0]);
        let spec = MemberSpec::new("s", "m", "g", [0.0, 0.0, 1.0]);
        let ids = b.beam_member(a, c, 3, &spec);
        assert_eq!(ids.len(), 4);
        assert_eq!(b.position(ids[1]), [1.0, 0.0, 0.0]);
        assert_eq!(b.model.elements.len(), 3);
        let m = b.finish();
        assert_eq!(m.nodes.len(), 4);
    }
}
