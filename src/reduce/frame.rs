//! The structure that is reduced: the model without its support groups and without the
//! masses that the simulator models as separate bodies.
//!
//! For the Enterprise model the defaults leave out
//! - group `bearing`: the rigid coupling of the two remote points to the main-beam end and the
//!   main-beam springs. The frame then floats freely (six rigid-body modes) and the bearing
//!   is handed to the simulator as a [`Support::RigidCoupling`] on the two remote points,
//!   with the main-beam stiffnesses of the model;
//! - group `gondolas`: the gondolas are rigid bodies on hinges in the simulator, so their mass
//!   must not also be lumped into the frame. Their weight is still available as a static
//!   load case ([`Frame::gravity_load`] with the excluded point masses), so the static check
//!   reproduces the loaded frame (the paper's 11.2 mm);
//! - group `arm_rest`: the parked wheel's rest on the lifting arm (a test condition of the
//!   update job `models/update-main-beam.toml`), which does not act once the arm lifts the
//!   wheel.
//!
//! Other excluded items are converted to [`Support`]s when they act on boundary nodes only
//! (supports, springs to ground, remote points whose slaves are boundary nodes); anything
//! else (elements, node-to-node springs) cannot be re-attached and is refused.

use std::collections::{BTreeSet, HashMap};

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::fe::model::parse_dofs;
use crate::fe::parameters::Value;
use crate::fe::{AssemblyOptions, Component, Model, NodeId, Support as FeSupport, System};

use super::boundary::Boundary;
use super::craig_bampton::{CraigBamptonOptions, craig_bampton};
use super::ritz::{RitzOptions, RitzSummary, load_dependent_ritz};
use super::supports::{Stiffness, Support, SupportSpring};
use super::{Method, Reduction};

/// Groups left out by default when the model has them: the supports (`bearing`, and the
/// parked wheel's `arm_rest`, which the ride lifts the wheel off) and the gondola masses
/// (`gondolas`).
pub const DEFAULT_EXCLUDED_GROUPS: [&str; 3] = ["bearing", "gondolas", "arm_rest"];

/// Options of [`Frame::prepare`].
#[derive(Debug, Clone, Default, PartialEq)]
pub struct FrameOptions {
    /// Boundary items (node sets, node names, remote points, ids); empty = the default
    /// boundary ([`super::DEFAULT_BOUNDARY`]).
    pub boundary: Vec<String>,
    /// Groups to leave out; `None` = those of [`DEFAULT_EXCLUDED_GROUPS`] the model has.
    pub exclude_groups: Option<Vec<String>>,
}

/// A point mass left out of the reduced frame (the simulator's business).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ExcludedMass {
    /// Node id.
    pub node: NodeId,
    /// Mass, kg.
    pub mass_kg: f64,
    /// Group.
    pub group: Option<String>,
}

/// The free structure to reduce, its boundary and what was left out.
#[derive(Debug, Clone)]
pub struct Frame {
    /// The source model (unchanged).
    pub model: Model,
    /// The assembled structure without the excluded groups.
    pub system: System,
    /// The boundary.
    pub boundary: Boundary,
    /// Groups left out.
    pub excluded_groups: Vec<String>,
    /// The excluded supports expressed on boundary nodes (for the simulator and the
    /// "as modelled" check).
    pub supports: Vec<Support>,
    /// Point masses left out.
    pub excluded_masses: Vec<ExcludedMass>,
}

impl Frame {
    /// Builds the free structure of `model`.
    pub fn prepare(model: &Model, options: &FrameOptions) -> Result<Self> {
        let groups = model.groups();
        let excluded_groups: Vec<String> = match &options.exclude_groups {
            Some(list) => list.clone(),
            None => DEFAULT_EXCLUDED_GROUPS
                .iter()
                .filter(|g| groups.contains(**g))
                .map(|g| g.to_string())
                .collect(),
        };
        let excluded: BTreeSet<&str> = excluded_groups.iter().map(String::as_str).collect();
        // Structural elements cannot be re-attached to a reduced model.
        if let Some(e) = model
            .elements
            .iter()
            .find(|e| in_groups(&e.group, &excluded))
        {
            return Err(Error::parameter(
                "exclude_groups",
                format!(
                    "group `{}` contains elements (for example nodes {:?}); only supports, \
                     springs to ground, remote points and point masses can be left out of a \
                     reduction",
                    e.group.as_deref().unwrap_or(""),
                    e.nodes
                ),
            ));
        }
        let system = System::build(model, &AssemblyOptions::excluding(&excluded_groups))?;
        let boundary = Boundary::select(model, &system, &options.boundary)?;
        let supports = excluded_supports(model, &excluded, &boundary)?;
        let excluded_masses = model
            .point_masses
            .iter()
            .filter(|p| in_groups(&p.group, &excluded))
            .map(|p| {
                Ok(ExcludedMass {
                    node: p.node,
                    mass_kg: resolve(model, &p.mass_kg)?,
                    group: p.group.clone(),
                })
            })
            .collect::<Result<Vec<_>>>()?;
        Ok(Self {
            model: model.clone(),
            system,
            boundary,
            excluded_groups,
            supports,
            excluded_masses,
        })
    }

    /// Reduces the free structure with `method`.
    pub fn reduce(&self, method: Method) -> Result<Reduction> {
        let k = self.system.stiffness();
        let m = self.system.mass();
        craig_bampton(
            k.as_ref(),
            m.as_ref(),
            &self.boundary.equations,
            &CraigBamptonOptions::for_method(method)?,
        )
    }

    /// Load-dependent Ritz reduction of the free structure; the supported case of the start
    /// vectors holds `held_nodes` (typically the remote points: the hub-fixed frame).
    pub fn reduce_ritz(
        &self,
        options: &RitzOptions,
        held_nodes: &[NodeId],
    ) -> Result<(Reduction, RitzSummary)> {
        let k = self.system.stiffness();
        let m = self.system.mass();
        let mut options = options.clone();
        options.held = self.boundary_positions(held_nodes);
        load_dependent_ritz(k.as_ref(), m.as_ref(), &self.boundary.equations, &options)
    }

    /// Rows (boundary positions) of every DOF of `nodes` that is a boundary DOF.
    pub fn boundary_positions(&self, nodes: &[NodeId]) -> Vec<usize> {
        nodes
            .iter()
            .flat_map(|&n| {
                Component::ALL
                    .iter()
                    .filter_map(move |&c| self.boundary.position(n, c))
            })
            .collect()
    }

    /// The gravity load (N, N m) on the free structure's equations for the model's gravity,
    /// optionally plus the weight of the excluded point masses at their nodes (they must be
    /// nodes with free translations in the frame).
    pub fn gravity_load(&self, with_excluded_masses: bool) -> Result<Vec<f64>> {
        let g = self.model.gravity_m_s2;
        let mut f = self.system.gravity_load(g);
        if with_excluded_masses {
            let dofs = self.system.dofs();
            for m in &self.excluded_masses {
                let index = self.system.node_index(m.node).ok_or_else(|| {
                    Error::analysis(format!("excluded mass on unknown node {}", m.node))
                })?;
                for (c, gc) in g.iter().enumerate() {
                    if *gc == 0.0 {
                        continue;
                    }
                    let row = dofs.row(index, Component::ALL[c]);
                    if row.is_empty() {
                        return Err(Error::analysis(format!(
                            "the excluded point mass on node {} sits on a DOF the frame does \
                             not have ({}); its weight cannot be applied",
                            m.node,
                            Component::ALL[c].name()
                        )));
                    }
                    for &(eq, w) in row {
                        f[eq] += w * m.mass_kg * gc;
                    }
                }
            }
        }
        Ok(f)
    }

    /// The source model with `fixed` nodes fully supported (and the same groups excluded): the
    /// full-model counterpart of fixing those boundary nodes in the reduced model.
    pub fn fixed_model(&self, fixed: &[NodeId]) -> Model {
        let mut model = self.model.clone();
        for &node in fixed {
            model.supports.push(FeSupport {
                node,
                dofs: vec!["all".into()],
                group: None,
            });
        }
        model
    }

    /// Total mass of the excluded point masses, kg.
    pub fn excluded_mass_kg(&self) -> f64 {
        self.excluded_masses.iter().map(|m| m.mass_kg).sum()
    }
}

fn in_groups(group: &Option<String>, excluded: &BTreeSet<&str>) -> bool {
    group.as_deref().is_some_and(|g| excluded.contains(g))
}

fn resolve(model: &Model, v: &Value) -> Result<f64> {
    match v.parameter() {
        None => Ok(v.factor()),
        Some(name) => model
            .parameter(name)
            .map(|p| v.factor() * p.value)
            .ok_or_else(|| Error::parameter(name, "no such model parameter")),
    }
}

/// The excluded supports, springs and remote points as supports on boundary nodes.
fn excluded_supports(
    model: &Model,
    excluded: &BTreeSet<&str>,
    boundary: &Boundary,
) -> Result<Vec<Support>> {
    let is_boundary = |id: NodeId| boundary.node(id).is_some();
    let position: HashMap<NodeId, [f64; 3]> = model.nodes.iter().map(|n| (n.id, n.xyz_m)).collect();
    let mut out = Vec::new();
    let mut used_springs = vec![false; model.springs.len()];
    let mut used_supports = vec![false; model.supports.len()];
    for r in model
        .remote_points
        .iter()
        .filter(|r| in_groups(&r.group, excluded))
    {
        if let Some(s) = r.slaves.iter().find(|s| !is_boundary(**s)) {
            return Err(Error::parameter(
                "exclude_groups",
                format!(
                    "the left-out remote point `{}` couples node {s}, which is not a boundary \
                     node; add it to the boundary or keep the group",
                    r.name
                ),
            ));
        }
        let mut springs = Vec::new();
        for (i, s) in model.springs.iter().enumerate() {
            if s.nodes == [r.node] && in_groups(&s.group, excluded) {
                used_springs[i] = true;
                springs.extend(spring_components(model, s)?);
            }
        }
        for (i, s) in model.supports.iter().enumerate() {
            if s.node == r.node && in_groups(&s.group, excluded) {
                used_supports[i] = true;
                for c in parse_dofs(&s.dofs).map_err(|m| Error::parameter("supports", m))? {
                    springs.push(SupportSpring {
                        component: c,
                        stiffness: Stiffness::RIGID,
                    });
                }
            }
        }
        out.push(Support::RigidCoupling {
            name: r.name.clone(),
            nodes: r.slaves.clone(),
            point_m: position.get(&r.node).copied().unwrap_or([f64::NAN; 3]),
            springs,
        });
    }
    for (i, s) in model.supports.iter().enumerate() {
        if used_supports[i] || !in_groups(&s.group, excluded) {
            continue;
        }
        if !is_boundary(s.node) {
            return Err(not_on_boundary("support", s.node));
        }
        out.push(Support::Fixed {
            node: s.node,
            components: parse_dofs(&s.dofs).map_err(|m| Error::parameter("supports", m))?,
        });
    }
    for (i, s) in model.springs.iter().enumerate() {
        if used_springs[i] || !in_groups(&s.group, excluded) {
            continue;
        }
        if s.nodes.len() != 1 {
            return Err(Error::parameter(
                "exclude_groups",
                format!(
                    "a left-out spring joins nodes {:?}; only springs to ground can be attached \
                     to a reduced model",
                    s.nodes
                ),
            ));
        }
        let node = s.nodes[0];
        if !is_boundary(node) {
            return Err(not_on_boundary("spring", node));
        }
        out.push(Support::RigidCoupling {
            // Named after its group, so a simulator can pick the supports it wants by name.
            name: format!("{}_{node}", s.group.as_deref().unwrap_or("spring")),
            nodes: vec![node],
            point_m: position.get(&node).copied().unwrap_or([f64::NAN; 3]),
            springs: spring_components(model, s)?,
        });
    }
    Ok(out)
}

fn not_on_boundary(what: &str, node: NodeId) -> Error {
    Error::parameter(
        "exclude_groups",
        format!(
            "a left-out {what} acts on node {node}, which is not a boundary node; add it to the \
             boundary or keep the group"
        ),
    )
}

fn spring_components(model: &Model, s: &crate::fe::Spring) -> Result<Vec<SupportSpring>> {
    let mut out = Vec::new();
    for (c, v) in s.components().iter().enumerate() {
        let Some(v) = v else { continue };
        let value = resolve(model, v)?;
        out.push(SupportSpring {
            component: Component::ALL[c],
            stiffness: Stiffness::from_value(value),
        });
    }
    Ok(out)
}
