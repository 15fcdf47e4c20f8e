//! The in-memory finite-element model: what a model file holds and the Enterprise generator
//! produces, before any numbering or assembly.
//!
//! Nodes carry user ids (any positive integers, unique); everything else refers to nodes by id
//! and to materials, sections, parameters and groups by name. [`Model::validate`] checks every
//! reference and range and reports the offending item as `list[index].field`, which the file
//! reader turns into a file/line location.

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::fe::dof::Component;
use crate::fe::element::{BarMass, BeamTheory};
use crate::fe::material::Material;
use crate::fe::parameters::{Parameter, ScaleTarget, Value};
use crate::fe::section::Section;

/// The schema string every model file starts with.
pub const MODEL_FORMAT: &str = "enterprise-modal/model/v1";

/// User node identifier.
pub type NodeId = u64;

/// A node.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Node {
    /// Unique id.
    pub id: NodeId,
    /// Position (x, y, z), m.
    pub xyz_m: [f64; 3],
    /// Optional unique name (`interface_01`), used in reports.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
}

/// Element type.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ElementType {
    /// 3D beam, 6 DOF per node (welded members).
    Beam,
    /// Axial bar, translations only (hinged members; one element per member).
    Bar,
}

/// A two-node element.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Element {
    /// Element type.
    #[serde(rename = "type")]
    pub kind: ElementType,
    /// The two node ids.
    pub nodes: [NodeId; 2],
    /// Section name.
    pub section: String,
    /// Material name.
    pub material: String,
    /// Beams: reference vector in the local x-z plane (the direction of the section height).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub orientation: Option<[f64; 3]>,
    /// Beams: theory (default: the model's `beam_theory`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub theory: Option<BeamTheory>,
    /// Bars: mass distribution (default consistent).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mass: Option<BarMass>,
    /// Group name (for scale parameters, exclusion and reports).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub group: Option<String>,
}

/// A point mass with optional rotary inertia (global axes).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PointMass {
    /// Node id.
    pub node: NodeId,
    /// Mass, kg (number or parameter reference).
    pub mass_kg: Value,
    /// Rotary inertia about the global x, y, z axes through the node, kg m^2.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub inertia_kg_m2: Option<[f64; 3]>,
    /// Group name.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub group: Option<String>,
}

/// A linear spring in global axes: node to ground (one node) or node to node (two nodes).
/// Translational components in N/m, rotational in N m/rad; absent components are zero.
/// A component to ground may be `inf` (rigid: the DOF is fixed).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Spring {
    /// One node (to ground) or two nodes.
    pub nodes: Vec<NodeId>,
    /// Stiffness along x, N/m.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ux: Option<Value>,
    /// Stiffness along y, N/m.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub uy: Option<Value>,
    /// Stiffness along z, N/m.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub uz: Option<Value>,
    /// Rotational stiffness about x, N m/rad.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rx: Option<Value>,
    /// Rotational stiffness about y, N m/rad.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ry: Option<Value>,
    /// Rotational stiffness about z, N m/rad.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rz: Option<Value>,
    /// Group name.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub group: Option<String>,
}

impl Spring {
    /// The component values in DOF order (`ux uy uz rx ry rz`).
    pub fn components(&self) -> [Option<&Value>; 6] {
        [
            self.ux.as_ref(),
            self.uy.as_ref(),
            self.uz.as_ref(),
            self.rx.as_ref(),
            self.ry.as_ref(),
            self.rz.as_ref(),
        ]
    }

    /// Sets component `c`.
    pub fn set(&mut self, c: Component, v: Value) {
        let slot = match c {
            Component::Ux => &mut self.ux,
            Component::Uy => &mut self.uy,
            Component::Uz => &mut self.uz,
            Component::Rx => &mut self.rx,
            Component::Ry => &mut self.ry,
            Component::Rz => &mut self.rz,
        };
        *slot = Some(v);
    }
}

/// Fixed DOFs of a node (boundary condition by elimination).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Support {
    /// Node id.
    pub node: NodeId,
    /// Fixed components: `ux uy uz rx ry rz`, or `all`.
    pub dofs: Vec<String>,
    /// Group name.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub group: Option<String>,
}

/// Rigid coupling of a set of nodes to a remote point (RBE2 / ANSYS rigid remote point): the
/// slave nodes move with the master as a rigid body, `u_s = u_m + theta_m x (x_s - x_m)`,
/// `theta_s = theta_m`. Slaves are eliminated; the master keeps its 6 DOF.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RemotePoint {
    /// Name, unique.
    pub name: String,
    /// The master node (the remote point itself).
    pub node: NodeId,
    /// The coupled (slave) nodes.
    pub slaves: Vec<NodeId>,
    /// Group name.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub group: Option<String>,
}

/// A named set of nodes (for reports and classification).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NodeSet {
    /// Name, unique.
    pub name: String,
    /// Node ids.
    pub nodes: Vec<NodeId>,
}

/// Cyclic symmetry of the structure, used to classify modes by nodal diameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CyclicSymmetry {
    /// Number of identical sectors.
    pub sectors: usize,
    /// A point on the symmetry axis, m.
    pub axis_point_m: [f64; 3],
    /// Direction of the symmetry axis.
    pub axis_direction: [f64; 3],
    /// The node set (one node per sector, around the axis) whose displacements classify modes.
    pub node_set: String,
}

/// A complete model.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Model {
    /// Short name.
    pub name: String,
    /// What the model represents, its assumptions and origin.
    pub description: String,
    /// Gravity acceleration vector of the static load case, m/s^2.
    pub gravity_m_s2: [f64; 3],
    /// Default beam theory for beams that do not name one.
    pub beam_theory: BeamTheory,
    /// Named parameters.
    pub parameters: Vec<Parameter>,
    /// Materials.
    pub materials: Vec<Material>,
    /// Cross-sections.
    pub sections: Vec<Section>,
    /// Remote points (rigid couplings).
    pub remote_points: Vec<RemotePoint>,
    /// Named node sets.
    pub node_sets: Vec<NodeSet>,
    /// Optional cyclic symmetry description.
    pub cyclic_symmetry: Option<CyclicSymmetry>,
    /// Nodes.
    pub nodes: Vec<Node>,
    /// Beam and bar elements.
    pub elements: Vec<Element>,
    /// Point masses.
    pub point_masses: Vec<PointMass>,
    /// Springs.
    pub springs: Vec<Spring>,
    /// Supports (fixed DOFs).
    pub supports: Vec<Support>,
}

/// Which model item an error refers to: `list[index].field`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ItemRef {
    /// The list: `nodes`, `elements`, `parameters`, ...
    pub list: &'static str,
    /// Index in that list (0-based).
    pub index: usize,
    /// The field inside the item (may be empty).
    pub field: String,
}

impl std::fmt::Display for ItemRef {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if self.field.is_empty() {
            write!(f, "{}[{}]", self.list, self.index)
        } else {
            write!(f, "{}[{}].{}", self.list, self.index, self.field)
        }
    }
}

/// A validation failure pointing at one item.
#[derive(Debug, Clone, PartialEq)]
pub struct ModelError {
    /// The item.
    pub item: ItemRef,
    /// What is wrong and what was expected.
    pub message: String,
}

impl ModelError {
    /// A new error for `list[index].field`.
    pub fn new(
        list: &'static str,
        index: usize,
        field: impl Into<String>,
        message: impl Into<String>,
    ) -> Self {
        Self {
            item: ItemRef {
                list,
                index,
                field: field.into(),
            },
            message: message.into(),
        }
    }

    /// The error of item `list[index]` from a builder that validates it: a parameter error
    /// names the field (`materials[0].poisson_ratio`), any other error is the message.
    pub fn of(list: &'static str, index: usize, e: Error) -> Self {
        match e {
            Error::InvalidParameter { name, message } => Self::new(list, index, name, message),
            other => Self::new(list, index, "", other.to_string()),
        }
    }

    /// As a crate error naming the item as a parameter (for models built in code).
    pub fn into_error(self) -> Error {
        Error::parameter(self.item.to_string(), self.message)
    }
}

/// Parses a DOF name list (`ux` ... `rz`, `all`, `translations`, `rotations`).
pub fn parse_dofs(names: &[String]) -> std::result::Result<Vec<Component>, String> {
    let mut out = Vec::new();
    for n in names {
        match n.as_str() {
            "all" => out.extend(Component::ALL),
            "translations" => out.extend(&Component::ALL[..3]),
            "rotations" => out.extend(&Component::ALL[3..]),
            other => match Component::from_name(other) {
                Some(c) => out.push(c),
                None => {
                    return Err(format!(
                        "unknown DOF `{other}`: expected ux, uy, uz, rx, ry, rz, translations, rotations or all"
                    ));
                }
            },
        }
    }
    out.sort();
    out.dedup();
    Ok(out)
}

fn finite3(v: &[f64; 3]) -> bool {
    v.iter().all(|x| x.is_finite())
}

impl Model {
    /// An empty model with standard gravity along -z.
    pub fn new(name: impl Into<String>) -> Self {
        Self {
            name: name.into(),
            description: String::new(),
            gravity_m_s2: [0.0, 0.0, -9.81],
            beam_theory: BeamTheory::EulerBernoulli,
            parameters: Vec::new(),
            materials: Vec::new(),
            sections: Vec::new(),
            remote_points: Vec::new(),
            node_sets: Vec::new(),
            cyclic_symmetry: None,
            nodes: Vec::new(),
            elements: Vec::new(),
            point_masses: Vec::new(),
            springs: Vec::new(),
            supports: Vec::new(),
        }
    }

    /// Index of the parameter `name`.
    pub fn parameter_index(&self, name: &str) -> Option<usize> {
        self.parameters.iter().position(|p| p.name == name)
    }

    /// The parameter `name`.
    pub fn parameter(&self, name: &str) -> Option<&Parameter> {
        self.parameters.iter().find(|p| p.name == name)
    }

    /// Sets the value of parameter `name` (checks it exists and the value is allowed).
    pub fn set_parameter(&mut self, name: &str, value: f64) -> Result<()> {
        let Some(i) = self.parameter_index(name) else {
            return Err(Error::parameter(
                name,
                format!(
                    "no such model parameter; the model has: {}",
                    self.parameter_names().join(", ")
                ),
            ));
        };
        check_parameter_value(&self.parameters[i], value).map_err(|m| Error::parameter(name, m))?;
        self.parameters[i].value = value;
        Ok(())
    }

    /// Names of all parameters.
    pub fn parameter_names(&self) -> Vec<String> {
        self.parameters.iter().map(|p| p.name.clone()).collect()
    }

    /// The node set `name`.
    pub fn node_set(&self, name: &str) -> Option<&NodeSet> {
        self.node_sets.iter().find(|s| s.name == name)
    }

    /// Position of the node with id `id` in [`Model::nodes`].
    pub fn node_index_map(&self) -> std::collections::HashMap<NodeId, usize> {
        self.nodes
            .iter()
            .enumerate()
            .map(|(i, n)| (n.id, i))
            .collect()
    }

    /// The node named `name`.
    pub fn node_by_name(&self, name: &str) -> Option<&Node> {
        self.nodes.iter().find(|n| n.name.as_deref() == Some(name))
    }

    /// All group names used by elements, masses, springs, supports and remote points.
    pub fn groups(&self) -> std::collections::BTreeSet<String> {
        let mut g = std::collections::BTreeSet::new();
        let items = self
            .elements
            .iter()
            .map(|e| &e.group)
            .chain(self.point_masses.iter().map(|e| &e.group))
            .chain(self.springs.iter().map(|e| &e.group))
            .chain(self.supports.iter().map(|e| &e.group))
            .chain(self.remote_points.iter().map(|e| &e.group));
        for name in items.flatten() {
            g.insert(name.clone());
        }
        g
    }

    /// Checks every reference and range. The first problem found is returned.
    pub fn validate(&self) -> std::result::Result<(), ModelError> {
        self.check_names()?;
        if !finite3(&self.gravity_m_s2) {
            return Err(ModelError::new(
                "model",
                0,
                "gravity_m_s2",
                "must be finite",
            ));
        }
        for (i, m) in self.materials.iter().enumerate() {
            m.validate()
                .map_err(|e| ModelError::of("materials", i, e))?;
        }
        for (i, s) in self.sections.iter().enumerate() {
            s.shape
                .properties()
                .map_err(|e| ModelError::of("sections", i, e))?;
        }
        self.check_parameters()?;
        let refs = References::new(self)?;
        for (i, e) in self.elements.iter().enumerate() {
            refs.check_element(i, e)?;
        }
        for (i, m) in self.point_masses.iter().enumerate() {
            refs.check_point_mass(i, m)?;
        }
        for (i, s) in self.springs.iter().enumerate() {
            refs.check_spring(i, s)?;
        }
        for (i, s) in self.supports.iter().enumerate() {
            refs.node("supports", i, "node", s.node)?;
            let dofs =
                parse_dofs(&s.dofs).map_err(|m| ModelError::new("supports", i, "dofs", m))?;
            if dofs.is_empty() {
                return Err(ModelError::new(
                    "supports",
                    i,
                    "dofs",
                    "list at least one DOF",
                ));
            }
        }
        for (i, r) in self.remote_points.iter().enumerate() {
            refs.check_remote_point(i, r)?;
        }
        for (i, s) in self.node_sets.iter().enumerate() {
            for &n in &s.nodes {
                refs.node("node_sets", i, "nodes", n)?;
            }
        }
        match &self.cyclic_symmetry {
            Some(c) => self.check_cyclic_symmetry(c),
            None => Ok(()),
        }
    }

    /// Names of parameters, materials, sections, remote points and node sets: present and
    /// unique in their list.
    fn check_names(&self) -> std::result::Result<(), ModelError> {
        fn unique<'a>(
            list: &'static str,
            names: impl Iterator<Item = &'a str>,
        ) -> std::result::Result<(), ModelError> {
            let mut seen = std::collections::HashSet::new();
            for (i, n) in names.enumerate() {
                if n.is_empty() {
                    return Err(ModelError::new(
                        list,
                        i,
                        "name",
                        "the name must not be empty",
                    ));
                }
                if !seen.insert(n) {
                    return Err(ModelError::new(
                        list,
                        i,
                        "name",
                        format!("duplicate name `{n}`"),
                    ));
                }
            }
            Ok(())
        }
        unique(
            "parameters",
            self.parameters.iter().map(|p| p.name.as_str()),
        )?;
        unique("materials", self.materials.iter().map(|p| p.name.as_str()))?;
        unique("sections", self.sections.iter().map(|p| p.name.as_str()))?;
        unique(
            "remote_points",
            self.remote_points.iter().map(|p| p.name.as_str()),
        )?;
        unique("node_sets", self.node_sets.iter().map(|p| p.name.as_str()))
    }

    /// Parameter values, bounds and the groups scale parameters act on.
    fn check_parameters(&self) -> std::result::Result<(), ModelError> {
        // Scale parameters act on element groups only: a point mass already takes a value
        // parameter, and a product of two parameters would make K non-linear in them.
        let groups: std::collections::BTreeSet<&str> = self
            .elements
            .iter()
            .filter_map(|e| e.group.as_deref())
            .collect();
        let mut scaled: std::collections::HashMap<(&str, ScaleTarget), &str> =
            std::collections::HashMap::new();
        for (i, p) in self.parameters.iter().enumerate() {
            let err =
                |field: &str, message: String| ModelError::new("parameters", i, field, message);
            check_parameter_value(p, p.value).map_err(|m| err("value", m))?;
            for (field, b) in [("min", p.min), ("max", p.max)] {
                if b.is_some_and(f64::is_nan) {
                    return Err(err(field, "must be a number".into()));
                }
            }
            if let (Some(lo), Some(hi)) = (p.min, p.max)
                && lo > hi
            {
                return Err(err("min", format!("min {lo} > max {hi}")));
            }
            let Some(target) = p.scales else {
                if !p.groups.is_empty() {
                    return Err(err(
                        "groups",
                        "groups are only allowed with `scales = \"stiffness\"` or `\"mass\"`"
                            .into(),
                    ));
                }
                continue;
            };
            if p.groups.is_empty() {
                return Err(err(
                    "groups",
                    "a scale parameter must list the groups it scales".into(),
                ));
            }
            for g in &p.groups {
                if !groups.contains(g.as_str()) {
                    return Err(err("groups", format!("no element belongs to group `{g}`")));
                }
                if let Some(other) = scaled.insert((g.as_str(), target), p.name.as_str()) {
                    return Err(err(
                        "groups",
                        format!(
                            "group `{g}` is already scaled by parameter `{other}` (one scale parameter per group and matrix keeps K linear in each parameter)"
                        ),
                    ));
                }
            }
        }
        Ok(())
    }

    fn check_cyclic_symmetry(&self, c: &CyclicSymmetry) -> std::result::Result<(), ModelError> {
        let err =
            |field: &str, message: String| ModelError::new("cyclic_symmetry", 0, field, message);
        if c.sectors < 2 {
            return Err(err("sectors", "must be at least 2".into()));
        }
        if !finite3(&c.axis_point_m) {
            return Err(err("axis_point_m", "must be finite".into()));
        }
        if !finite3(&c.axis_direction) || c.axis_direction.iter().all(|x| *x == 0.0) {
            return Err(err("axis_direction", "must be finite and non-zero".into()));
        }
        if self.node_set(&c.node_set).is_none() {
            return Err(err(
                "node_set",
                format!("unknown node set `{}`", c.node_set),
            ));
        }
        Ok(())
    }

    /// [`Model::validate`] as a crate error.
    pub fn check(&self) -> Result<()> {
        self.validate().map_err(ModelError::into_error)
    }
}

/// The checks of the items that refer to nodes and parameters, once the nodes are known.
struct References<'a> {
    model: &'a Model,
    ids: std::collections::HashSet<NodeId>,
}

impl<'a> References<'a> {
    /// Checks the nodes (unique ids and names, finite coordinates) and indexes their ids.
    fn new(model: &'a Model) -> std::result::Result<Self, ModelError> {
        let mut ids = std::collections::HashSet::new();
        let mut names = std::collections::HashSet::new();
        for (i, n) in model.nodes.iter().enumerate() {
            if !ids.insert(n.id) {
                return Err(ModelError::new(
                    "nodes",
                    i,
                    "id",
                    format!("duplicate node id {}", n.id),
                ));
            }
            if !finite3(&n.xyz_m) {
                return Err(ModelError::new(
                    "nodes",
                    i,
                    "xyz_m",
                    "coordinates must be finite",
                ));
            }
            if let Some(name) = &n.name
                && !names.insert(name.as_str())
            {
                return Err(ModelError::new(
                    "nodes",
                    i,
                    "name",
                    format!("duplicate node name `{name}`"),
                ));
            }
        }
        Ok(Self { model, ids })
    }

    /// The node `id` that `list[i].field` refers to exists.
    fn node(
        &self,
        list: &'static str,
        i: usize,
        field: &str,
        id: NodeId,
    ) -> std::result::Result<(), ModelError> {
        if self.ids.contains(&id) {
            Ok(())
        } else {
            Err(ModelError::new(
                list,
                i,
                field,
                format!("unknown node id {id}"),
            ))
        }
    }

    /// A stiffness or mass value: a non-negative number (`inf` only where `allow_inf`), or a
    /// factor times an existing value parameter.
    fn value(
        &self,
        item: (&'static str, usize, &str),
        v: &Value,
        allow_inf: bool,
    ) -> std::result::Result<(), ModelError> {
        let (list, i, field) = item;
        let err = |message: String| ModelError::new(list, i, field, message);
        let factor = v.factor();
        if factor.is_nan() || factor < 0.0 || (factor.is_infinite() && !allow_inf) {
            return Err(err(format!(
                "must be {} and >= 0, got {factor}",
                if allow_inf {
                    "a number or inf"
                } else {
                    "finite"
                }
            )));
        }
        let Some(p) = v.parameter() else {
            return Ok(());
        };
        match self.model.parameter(p) {
            None => return Err(err(format!("unknown parameter `{p}`"))),
            Some(par) if par.scales.is_some() => {
                return Err(err(format!(
                    "parameter `{p}` is a scale parameter and cannot be used as a value"
                )));
            }
            Some(par) if par.value.is_infinite() && !allow_inf => {
                return Err(err(format!(
                    "parameter `{p}` is inf, which is only allowed for springs to ground"
                )));
            }
            Some(_) => {}
        }
        if factor.is_infinite() {
            return Err(err("a parameter factor must be finite".into()));
        }
        Ok(())
    }

    fn check_element(&self, i: usize, e: &Element) -> std::result::Result<(), ModelError> {
        let err = |field: &str, message: String| ModelError::new("elements", i, field, message);
        self.node("elements", i, "nodes", e.nodes[0])?;
        self.node("elements", i, "nodes", e.nodes[1])?;
        if e.nodes[0] == e.nodes[1] {
            return Err(err("nodes", "the two nodes must differ".into()));
        }
        if !self.model.sections.iter().any(|s| s.name == e.section) {
            return Err(err("section", format!("unknown section `{}`", e.section)));
        }
        if !self.model.materials.iter().any(|s| s.name == e.material) {
            return Err(err(
                "material",
                format!("unknown material `{}`", e.material),
            ));
        }
        match e.kind {
            ElementType::Beam => {
                let Some(o) = e.orientation else {
                    return Err(err(
                        "orientation",
                        "a beam needs a reference vector (the direction of its section height)"
                            .into(),
                    ));
                };
                if !finite3(&o) || o.iter().all(|x| *x == 0.0) {
                    return Err(err("orientation", "must be finite and non-zero".into()));
                }
                if e.mass.is_some() {
                    return Err(err("mass", "only bars take a mass option".into()));
                }
            }
            ElementType::Bar => {
                if e.orientation.is_some() {
                    return Err(err("orientation", "a bar takes no orientation".into()));
                }
                if e.theory.is_some() {
                    return Err(err("theory", "a bar takes no beam theory".into()));
                }
            }
        }
        Ok(())
    }

    fn check_point_mass(&self, i: usize, m: &PointMass) -> std::result::Result<(), ModelError> {
        self.node("point_masses", i, "node", m.node)?;
        self.value(("point_masses", i, "mass_kg"), &m.mass_kg, false)?;
        if let Some(j) = m.inertia_kg_m2
            && !j.iter().all(|x| x.is_finite() && *x >= 0.0)
        {
            return Err(ModelError::new(
                "point_masses",
                i,
                "inertia_kg_m2",
                "must be finite and >= 0",
            ));
        }
        Ok(())
    }

    fn check_spring(&self, i: usize, s: &Spring) -> std::result::Result<(), ModelError> {
        let err = |field: &str, message: String| ModelError::new("springs", i, field, message);
        if !matches!(s.nodes.len(), 1 | 2) {
            return Err(err(
                "nodes",
                format!(
                    "expected 1 node (to ground) or 2 nodes, got {}",
                    s.nodes.len()
                ),
            ));
        }
        for &n in &s.nodes {
            self.node("springs", i, "nodes", n)?;
        }
        if s.nodes.len() == 2 && s.nodes[0] == s.nodes[1] {
            return Err(err("nodes", "the two nodes must differ".into()));
        }
        let mut any = false;
        for (c, v) in Component::ALL.iter().zip(s.components()) {
            if let Some(v) = v {
                any = true;
                self.value(("springs", i, c.name()), v, s.nodes.len() == 1)?;
            }
        }
        if !any {
            return Err(err(
                "",
                "a spring needs at least one of ux uy uz rx ry rz".into(),
            ));
        }
        Ok(())
    }

    fn check_remote_point(&self, i: usize, r: &RemotePoint) -> std::result::Result<(), ModelError> {
        let err = |message: String| ModelError::new("remote_points", i, "slaves", message);
        self.node("remote_points", i, "node", r.node)?;
        if r.slaves.is_empty() {
            return Err(err("list at least one coupled node".into()));
        }
        let mut seen = std::collections::HashSet::new();
        for &s in &r.slaves {
            self.node("remote_points", i, "slaves", s)?;
            if s == r.node {
                return Err(err("the remote point cannot be its own slave".into()));
            }
            if !seen.insert(s) {
                return Err(err(format!("node {s} is listed twice")));
            }
        }
        Ok(())
    }
}

/// Checks a parameter value against its kind and bounds.
fn check_parameter_value(p: &Parameter, value: f64) -> std::result::Result<(), String> {
    if value.is_nan() {
        return Err("must be a number".into());
    }
    if value < 0.0 {
        return Err(format!("must be >= 0, got {value}"));
    }
    if p.scales.is_some() && !(value.is_finite() && value > 0.0) {
        return Err(format!(
            "a scale factor must be finite and > 0, got {value}"
        ));
    }
    if let Some(lo) = p.min
        && value < lo
    {
        return Err(format!("{value} is below the parameter's min {lo}"));
    }
    // `inf` (rigid) is the conventional default of support stiffnesses; bounds are for the
    // finite values an update explores.
    if let Some(hi) = p.max
        && value.is_finite()
        && value > hi
    {
        return Err(format!("{value} is above the parameter's max {hi}"));
    }
    Ok(())
}
