//! Sparse assembly of the global stiffness and mass matrices.
//!
//! Plan once, fill many (the faer idea, see the crate notes): [`System::build`] numbers the
//! equations, eliminates fixed, unused and rigidly coupled DOFs, fixes the sparsity pattern
//! (both triangles, full diagonal, shared by K and M so `K - sigma M` needs no union), and
//! stores one value array per *parameter group*. Because every model parameter enters
//! linearly (see [`crate::fe::parameters`]),
//!
//! ```text
//! K(p) = K_0 + sum_i p_i K_i,      M(p) = M_0 + sum_i p_i M_i,
//! ```
//!
//! so re-assembling after a parameter change is a weighted sum of value arrays on a fixed
//! pattern, and `dK/dp_i = K_i` is exact and free. The matrices are
//! `faer::sparse::SparseColMat<usize, f64>`, symmetric with both triangles stored.

use std::collections::HashMap;

use faer::sparse::{SparseColMat, SymbolicSparseColMat};
use nalgebra::{DMatrix, Vector3};

use crate::error::{Error, Result};
use crate::fe::dof::{Component, DofMap, DofStatus};
use crate::fe::element::{BarElement, BarMass, BeamElement};
use crate::fe::model::{ElementType, Model, ModelError, NodeId, parse_dofs};
use crate::fe::parameters::{ScaleTarget, Value};
use crate::fe::topology;

/// Options of [`System::build`].
#[derive(Debug, Clone, Default)]
pub struct AssemblyOptions {
    /// Groups to leave out: every element, point mass, spring, support and remote point whose
    /// `group` is listed (`gondolas` removes the gondola masses, a support group gives the
    /// free structure).
    pub exclude_groups: Vec<String>,
}

impl AssemblyOptions {
    /// Options excluding the given groups.
    pub fn excluding<S: AsRef<str>>(groups: &[S]) -> Self {
        Self {
            exclude_groups: groups.iter().map(|g| g.as_ref().to_string()).collect(),
        }
    }
}

/// A rigid-body motion, for participation factors, effective masses and gravity loads.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum RigidBodyMotion {
    /// Unit translation along the (normalised) direction.
    Translation([f64; 3]),
    /// Unit rotation (1 rad) about the (normalised) axis through `point_m`.
    Rotation {
        /// Axis direction.
        axis: [f64; 3],
        /// A point on the axis, m.
        point_m: [f64; 3],
    },
}

/// A parameter as the assembled system sees it.
#[derive(Debug, Clone, PartialEq)]
pub struct SystemParameter {
    /// Name.
    pub name: String,
    /// Current value.
    pub value: f64,
    /// True if the value was `inf` at build time: the DOFs it supports are eliminated and the
    /// value cannot change without rebuilding the system.
    pub rigid: bool,
    /// True if some stiffness depends on it.
    pub in_stiffness: bool,
    /// True if some mass depends on it.
    pub in_mass: bool,
}

/// Counts describing an assembled system.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize)]
pub struct SystemStats {
    /// Nodes in the model.
    pub nodes: usize,
    /// Nominal DOF count, 6 per node (what ANSYS reports for a beam model).
    pub nominal_dofs: usize,
    /// Beam elements assembled.
    pub beams: usize,
    /// Bar elements assembled.
    pub bars: usize,
    /// Point masses assembled.
    pub point_masses: usize,
    /// Springs assembled.
    pub springs: usize,
    /// Remote points (rigid couplings) applied.
    pub remote_points: usize,
    /// Independent equations after elimination.
    pub equations: usize,
    /// DOFs fixed by supports or rigid springs.
    pub fixed_dofs: usize,
    /// DOFs nothing gives stiffness to (rotations of bar-only nodes, unconnected nodes).
    pub unused_dofs: usize,
    /// DOFs eliminated by rigid couplings.
    pub slave_dofs: usize,
    /// Stored entries of each matrix (both triangles).
    pub nonzeros: usize,
}

#[derive(Debug, Clone)]
struct Group {
    parameter: Option<usize>,
    stiffness: Vec<f64>,
    mass: Vec<f64>,
}

/// The assembled model: equation numbering, sparsity pattern and parameter groups.
#[derive(Debug, Clone)]
pub struct System {
    dofs: DofMap,
    node_ids: Vec<NodeId>,
    coordinates_m: Vec<[f64; 3]>,
    symbolic: SymbolicSparseColMat<usize>,
    groups: Vec<Group>,
    parameters: Vec<SystemParameter>,
    stats: SystemStats,
    structural_mass_kg: f64,
    warnings: Vec<String>,
    held: bool,
}

/// One contribution to a global matrix before mapping through the DOF rows.
struct Contribution {
    /// Physical DOFs `6 * node + component`.
    dofs: Vec<usize>,
    /// Dense symmetric block on those DOFs (row-major).
    values: Vec<f64>,
    /// Parameter whose value multiplies the block (`None`: constant).
    parameter: Option<usize>,
    /// Stiffness (false) or mass (true).
    is_mass: bool,
}

/// Bytes the assembly of one element takes (its dense stiffness and mass blocks, then its share
/// of the sparse pattern and of the parameter-group value arrays): measured allocation
/// patterns rounded up, 6 KiB for a 12-DOF beam, 1.5 KiB for a 6-DOF bar.
const BEAM_ASSEMBLY_BYTES: f64 = 6144.0;
const BAR_ASSEMBLY_BYTES: f64 = 1536.0;

/// Refuses, before allocating, a model whose assembly needs more memory than is available.
fn check_assembly_memory(model: &Model, excluded: &dyn Fn(&Option<String>) -> bool) -> Result<()> {
    let bytes: f64 = model
        .elements
        .iter()
        .filter(|e| !excluded(&e.group))
        .map(|e| match e.kind {
            ElementType::Beam => BEAM_ASSEMBLY_BYTES,
            ElementType::Bar => BAR_ASSEMBLY_BYTES,
        })
        .sum();
    crate::fe::memory::check_available(
        bytes,
        &format!(
            "assembling the model ({} nodes, {} elements)",
            model.nodes.len(),
            model.elements.len()
        ),
    )
}

/// A dense element block in row-major order (nalgebra stores columns; the blocks are
/// symmetric, so this is the transpose for clarity, not for correctness).
fn flatten<const N: usize>(block: &nalgebra::SMatrix<f64, N, N>) -> Vec<f64> {
    block.transpose().iter().copied().collect()
}

/// A `Value` resolved against the parameters: (parameter, factor, numeric value now).
type Resolver<'a> = dyn Fn(&Value) -> (Option<usize>, f64, f64) + 'a;

/// A point mass on a node that nothing gives translational stiffness to would vanish from the
/// eigenproblem (its DOFs are not equations): an error naming the node, with the others.
fn check_point_masses(
    model: &Model,
    index: &HashMap<NodeId, usize>,
    dofs: &DofMap,
    excluded: &dyn Fn(&Option<String>) -> bool,
    resolve: &Resolver<'_>,
) -> Result<()> {
    let unheld: Vec<(usize, NodeId)> = model
        .point_masses
        .iter()
        .enumerate()
        .filter(|(_, m)| !excluded(&m.group))
        .filter(|(_, m)| {
            let (p, _, value) = resolve(&m.mass_kg);
            let n = index[&m.node];
            (value > 0.0 || p.is_some())
                && Component::ALL[..3]
                    .iter()
                    .all(|&c| dofs.row(n, c).is_empty() && dofs.status(n, c) == DofStatus::Unused)
        })
        .map(|(i, m)| (i, m.node))
        .collect();
    let Some(&(first, node)) = unheld.first() else {
        return Ok(());
    };
    let nodes: Vec<NodeId> = unheld.iter().map(|(_, n)| *n).collect();
    Err(ModelError::new(
        "point_masses",
        first,
        "node",
        format!(
            "node {node} carries a point mass, but no element or spring connects it (none of \
             its translations has stiffness), so the mass would vanish from the model; connect \
             the node or remove the mass{}",
            if nodes.len() > 1 {
                format!(
                    " (point masses on unconnected nodes: {})",
                    topology::list_nodes(&nodes, 8)
                )
            } else {
                String::new()
            }
        ),
    )
    .into_error())
}

/// The error of item `list[index]` from an element builder: a parameter error names the
/// item's field (`elements[4].orientation`); any other error passes through.
fn item_error(list: &'static str, index: usize, e: Error) -> Error {
    match e {
        Error::InvalidParameter { name, message } => {
            ModelError::new(list, index, name, message).into_error()
        }
        other => other,
    }
}

/// The model as the assembly reads it: node indices, coordinates, parameter values and the
/// groups left out.
struct Assembler<'a> {
    model: &'a Model,
    exclude: &'a [String],
    index: HashMap<NodeId, usize>,
    coords: Vec<[f64; 3]>,
    param_values: Vec<f64>,
}

/// Step 1: which DOFs something gives stiffness to, which are fixed, which are slaves.
struct DofMarks {
    active: Vec<[bool; 6]>,
    fixed: Vec<[bool; 6]>,
    /// Parameters that were `inf` (rigid springs to ground).
    rigid_params: Vec<bool>,
    /// The remote point each node is a slave of.
    slave_of: Vec<Option<usize>>,
    /// Remote points applied.
    remote_points: usize,
}

/// Step 5: the contributions on their equations, and the pattern entries they need.
struct ReducedBlocks {
    /// Per equation (column): the rows with an entry, unsorted, with repeats.
    columns: Vec<Vec<u32>>,
    /// Per contribution: its sorted equations, its dense block on them (row-major) and its
    /// value-array slot (`2 group + is_mass`).
    blocks: Vec<(Vec<u32>, Vec<f64>, u32)>,
    /// The parameter of each group (group 0: constant).
    group_params: Vec<Option<usize>>,
}

impl<'a> Assembler<'a> {
    fn new(model: &'a Model, options: &'a AssemblyOptions) -> Self {
        Self {
            model,
            exclude: &options.exclude_groups,
            index: model.node_index_map(),
            coords: model.nodes.iter().map(|n| n.xyz_m).collect(),
            param_values: model.parameters.iter().map(|p| p.value).collect(),
        }
    }

    fn excluded(&self, g: &Option<String>) -> bool {
        g.as_ref()
            .is_some_and(|g| self.exclude.iter().any(|x| x == g))
    }

    /// Resolved value of a `Value`: (parameter, factor, numeric value now).
    fn resolve(&self, v: &Value) -> (Option<usize>, f64, f64) {
        match v.parameter() {
            None => (None, v.factor(), v.factor()),
            Some(name) => {
                // Validated: the parameter exists.
                let i = self.model.parameter_index(name).unwrap_or(usize::MAX);
                let value = self.param_values.get(i).copied().unwrap_or(f64::NAN);
                (Some(i), v.factor(), v.factor() * value)
            }
        }
    }

    /// The scale parameter of `target` acting on `group`.
    fn scale_of(&self, group: &Option<String>, target: ScaleTarget) -> Option<usize> {
        let g = group.as_ref()?;
        self.model
            .parameters
            .iter()
            .position(|p| p.scales == Some(target) && p.groups.iter().any(|x| x == g))
    }

    /// Step 1.
    fn mark_dofs(&self) -> Result<DofMarks> {
        let n_nodes = self.model.nodes.len();
        let mut marks = DofMarks {
            active: vec![[false; 6]; n_nodes],
            fixed: vec![[false; 6]; n_nodes],
            rigid_params: vec![false; self.model.parameters.len()],
            slave_of: vec![None; n_nodes],
            remote_points: 0,
        };
        for e in self
            .model
            .elements
            .iter()
            .filter(|e| !self.excluded(&e.group))
        {
            let comps = match e.kind {
                ElementType::Beam => 6,
                ElementType::Bar => 3,
            };
            for id in e.nodes {
                for a in marks.active[self.index[&id]].iter_mut().take(comps) {
                    *a = true;
                }
            }
        }
        self.mark_springs(&mut marks)?;
        for (si, s) in self.model.supports.iter().enumerate() {
            if self.excluded(&s.group) {
                continue;
            }
            let comps = parse_dofs(&s.dofs)
                .map_err(|m| ModelError::new("supports", si, "dofs", m).into_error())?;
            for c in comps {
                marks.fixed[self.index[&s.node]][c.index()] = true;
            }
        }
        // Rigid-parameter uses other than springs to ground were rejected by validation
        // (point masses) or by `mark_springs` (node-to-node springs).
        self.mark_remote_points(&mut marks)?;
        Ok(marks)
    }

    /// Springs: a finite stiffness activates its DOFs, an infinite one (to ground) fixes it.
    fn mark_springs(&self, marks: &mut DofMarks) -> Result<()> {
        for (si, s) in self.model.springs.iter().enumerate() {
            if self.excluded(&s.group) {
                continue;
            }
            for (c, v) in s.components().iter().enumerate() {
                let Some(v) = v else { continue };
                let (p, _, value) = self.resolve(v);
                if value.is_infinite() {
                    if s.nodes.len() != 1 {
                        return Err(ModelError::new(
                            "springs",
                            si,
                            Component::ALL[c].name(),
                            "an infinite (rigid) stiffness is only allowed for springs to ground",
                        )
                        .into_error());
                    }
                    marks.fixed[self.index[&s.nodes[0]]][c] = true;
                    if let Some(p) = p {
                        marks.rigid_params[p] = true;
                    }
                } else if value != 0.0 || p.is_some() {
                    for id in &s.nodes {
                        marks.active[self.index[id]][c] = true;
                    }
                }
            }
        }
        Ok(())
    }

    /// Remote points: the master gets all 6 DOFs, each slave (coupled once, not supported)
    /// is marked.
    fn mark_remote_points(&self, marks: &mut DofMarks) -> Result<()> {
        let model = self.model;
        for (ri, r) in model.remote_points.iter().enumerate() {
            if self.excluded(&r.group) {
                continue;
            }
            marks.remote_points += 1;
            marks.active[self.index[&r.node]] = [true; 6];
            for s in &r.slaves {
                let si = self.index[s];
                let problem = if let Some(other) = marks.slave_of[si] {
                    format!(
                        "node {s} is already coupled to remote point `{}`",
                        model.remote_points[other].name
                    )
                } else if marks.fixed[si].iter().any(|f| *f) {
                    format!(
                        "node {s} has a support or rigid spring; put it on the remote point's node instead"
                    )
                } else {
                    marks.slave_of[si] = Some(ri);
                    continue;
                };
                return Err(ModelError::new("remote_points", ri, "slaves", problem).into_error());
            }
        }
        Ok(())
    }

    /// Step 3: rows. Free DOFs map to themselves, slaves to the rigid combination of their
    /// master's rows (resolved through chains of remote points).
    fn dof_rows(
        &self,
        status: &[[DofStatus; 6]],
        slave_of: &[Option<usize>],
    ) -> Result<Vec<Vec<(usize, f64)>>> {
        let n_nodes = status.len();
        let mut rows: Vec<Vec<(usize, f64)>> = vec![Vec::new(); 6 * n_nodes];
        let mut done: Vec<bool> = slave_of.iter().map(Option::is_none).collect();
        for n in 0..n_nodes {
            for c in 0..6 {
                if let DofStatus::Free(eq) = status[n][c] {
                    rows[6 * n + c] = vec![(eq, 1.0)];
                }
            }
        }
        let model = self.model;
        let mut pending: Vec<usize> = (0..model.remote_points.len())
            .filter(|&r| !self.excluded(&model.remote_points[r].group))
            .collect();
        while !pending.is_empty() {
            let before = pending.len();
            pending.retain(|&ri| {
                let r = &model.remote_points[ri];
                let m = self.index[&r.node];
                if !done[m] {
                    return true;
                }
                for s in &r.slaves {
                    let si = self.index[s];
                    self.couple_rigidly(&mut rows, m, si);
                    done[si] = true;
                }
                false
            });
            if pending.len() == before {
                let names: Vec<&str> = pending
                    .iter()
                    .map(|&r| model.remote_points[r].name.as_str())
                    .collect();
                return Err(Error::parameter(
                    "remote_points",
                    format!(
                        "the rigid couplings {} form a cycle (a remote point depends on itself)",
                        names.join(", ")
                    ),
                ));
            }
        }
        Ok(rows)
    }

    /// The rows of slave node `si` from those of its master `m`:
    /// `u_s = u_m + theta_m x d`, `theta_s = theta_m`, with `d = x_s - x_m`.
    fn couple_rigidly(&self, rows: &mut [Vec<(usize, f64)>], m: usize, si: usize) {
        let coords = &self.coords;
        let master: Vec<Vec<(usize, f64)>> = (0..6).map(|c| rows[6 * m + c].clone()).collect();
        let d = [
            coords[si][0] - coords[m][0],
            coords[si][1] - coords[m][1],
            coords[si][2] - coords[m][2],
        ];
        let combos: [Vec<(usize, f64)>; 3] = [
            vec![(0, 1.0), (4, d[2]), (5, -d[1])],
            vec![(1, 1.0), (5, d[0]), (3, -d[2])],
            vec![(2, 1.0), (3, d[1]), (4, -d[0])],
        ];
        for (c, combo) in combos.iter().enumerate() {
            rows[6 * si + c] = combine(&master, combo);
        }
        for c in 3..6 {
            rows[6 * si + c] = master[c].clone();
        }
    }

    /// Step 4a: the stiffness and mass blocks of every beam and bar; returns the mass of the
    /// members.
    fn element_contributions(
        &self,
        stats: &mut SystemStats,
        out: &mut Vec<Contribution>,
    ) -> Result<f64> {
        let model = self.model;
        let mut structural_mass_kg = 0.0;
        for (ei, e) in model.elements.iter().enumerate() {
            if self.excluded(&e.group) {
                continue;
            }
            let (a, b) = (self.index[&e.nodes[0]], self.index[&e.nodes[1]]);
            // Validated: the section and material exist.
            let section = model
                .sections
                .iter()
                .find(|s| s.name == e.section)
                .ok_or_else(|| Error::parameter("section", "unknown"))?;
            let material = model
                .materials
                .iter()
                .find(|s| s.name == e.material)
                .ok_or_else(|| Error::parameter("material", "unknown"))?;
            let props = section
                .properties()
                .map_err(|err| item_error("elements", ei, err))?;
            let start = Vector3::from(self.coords[a]);
            let end = Vector3::from(self.coords[b]);
            structural_mass_kg += material.density_kg_m3 * props.area_m2 * (end - start).norm();
            let (comps, k, m) = match e.kind {
                ElementType::Beam => {
                    stats.beams += 1;
                    let beam = BeamElement {
                        start_m: start,
                        end_m: end,
                        orientation: Vector3::from(e.orientation.unwrap_or([0.0, 0.0, 1.0])),
                        section: props,
                        material: material.clone(),
                        theory: e.theory.unwrap_or(model.beam_theory),
                    };
                    let (k, m) = beam
                        .global_matrices()
                        .map_err(|err| item_error("elements", ei, err))?;
                    (6, flatten(&k), flatten(&m))
                }
                ElementType::Bar => {
                    stats.bars += 1;
                    let bar = BarElement {
                        start_m: start,
                        end_m: end,
                        area_m2: props.area_m2,
                        material: material.clone(),
                        mass: e.mass.unwrap_or(BarMass::Consistent),
                    };
                    let (k, m) = bar
                        .global_matrices()
                        .map_err(|err| item_error("elements", ei, err))?;
                    (3, flatten(&k), flatten(&m))
                }
            };
            let node_dofs: Vec<usize> = (0..comps)
                .map(|c| 6 * a + c)
                .chain((0..comps).map(|c| 6 * b + c))
                .collect();
            out.push(Contribution {
                dofs: node_dofs.clone(),
                values: k,
                parameter: self.scale_of(&e.group, ScaleTarget::Stiffness),
                is_mass: false,
            });
            out.push(Contribution {
                dofs: node_dofs,
                values: m,
                parameter: self.scale_of(&e.group, ScaleTarget::Mass),
                is_mass: true,
            });
        }
        Ok(structural_mass_kg)
    }

    /// Step 4b: the stiffness of every finite spring component.
    fn spring_contributions(&self, stats: &mut SystemStats, out: &mut Vec<Contribution>) {
        for s in self
            .model
            .springs
            .iter()
            .filter(|s| !self.excluded(&s.group))
        {
            stats.springs += 1;
            for (c, v) in s.components().iter().enumerate() {
                let Some(v) = v else { continue };
                let (p, factor, value) = self.resolve(v);
                if value.is_infinite() || (value == 0.0 && p.is_none()) {
                    continue;
                }
                let (dofs, values) = if s.nodes.len() == 1 {
                    (vec![6 * self.index[&s.nodes[0]] + c], vec![factor])
                } else {
                    (
                        vec![
                            6 * self.index[&s.nodes[0]] + c,
                            6 * self.index[&s.nodes[1]] + c,
                        ],
                        vec![factor, -factor, -factor, factor],
                    )
                };
                out.push(Contribution {
                    dofs,
                    values,
                    parameter: p,
                    is_mass: false,
                });
            }
        }
    }

    /// Step 4c: point masses and rotary inertias, with a warning for each part that lands on
    /// a DOF nothing gives stiffness to.
    fn mass_contributions(
        &self,
        dofs: &DofMap,
        stats: &mut SystemStats,
        out: &mut Vec<Contribution>,
        warnings: &mut Vec<String>,
    ) {
        for m in self
            .model
            .point_masses
            .iter()
            .filter(|m| !self.excluded(&m.group))
        {
            stats.point_masses += 1;
            let n = self.index[&m.node];
            let (p, factor, value) = self.resolve(&m.mass_kg);
            if value > 0.0 || p.is_some() {
                for c in 0..3 {
                    if dofs.row(n, Component::ALL[c]).is_empty()
                        && dofs.status(n, Component::ALL[c]) == DofStatus::Unused
                    {
                        warnings.push(format!(
                            "point mass on node {}: no element or spring connects its {} DOF, that part of the mass is ignored",
                            m.node,
                            Component::ALL[c].name()
                        ));
                    }
                    out.push(Contribution {
                        dofs: vec![6 * n + c],
                        values: vec![factor],
                        parameter: p,
                        is_mass: true,
                    });
                }
            }
            for (c, &inertia) in m.inertia_kg_m2.iter().flatten().enumerate() {
                if inertia == 0.0 {
                    continue;
                }
                if dofs.status(n, Component::ALL[3 + c]) == DofStatus::Unused {
                    warnings.push(format!(
                        "point mass on node {}: its rotation {} is unused (no beam or rotational spring), the rotary inertia is ignored",
                        m.node,
                        Component::ALL[3 + c].name()
                    ));
                }
                out.push(Contribution {
                    dofs: vec![6 * n + 3 + c],
                    values: vec![inertia],
                    parameter: None,
                    is_mass: true,
                });
            }
        }
    }
}

/// Step 2: equation numbers, in node order.
fn number_equations(marks: &DofMarks) -> Vec<[DofStatus; 6]> {
    let mut status = vec![[DofStatus::Unused; 6]; marks.active.len()];
    let mut next = 0;
    for (n, node_status) in status.iter_mut().enumerate() {
        for (c, st) in node_status.iter_mut().enumerate() {
            *st = if marks.slave_of[n].is_some() {
                DofStatus::Slave
            } else if marks.fixed[n][c] {
                DofStatus::Fixed
            } else if marks.active[n][c] {
                next += 1;
                DofStatus::Free(next - 1)
            } else {
                DofStatus::Unused
            };
        }
    }
    status
}

/// Step 5: maps each contribution through the DOF rows, `R = T^T V T`, onto the sorted set
/// of equations it touches, and records its non-zero entries in the pattern.
fn reduce_contributions(dofs: &DofMap, contributions: &[Contribution]) -> ReducedBlocks {
    let neq = dofs.equation_count();
    let mut group_of: HashMap<Option<usize>, usize> = HashMap::new();
    group_of.insert(None, 0);
    let mut group_params = vec![None];
    let mut columns: Vec<Vec<u32>> = (0..neq).map(|i| vec![i as u32]).collect();
    let mut local = vec![u32::MAX; neq];
    let mut blocks: Vec<(Vec<u32>, Vec<f64>, u32)> = Vec::with_capacity(contributions.len());
    for c in contributions {
        let g = *group_of.entry(c.parameter).or_insert_with(|| {
            group_params.push(c.parameter);
            group_params.len() - 1
        });
        let slot = (2 * g + usize::from(c.is_mass)) as u32;
        let mut eqs: Vec<u32> = c
            .dofs
            .iter()
            .flat_map(|&d| dofs_row(dofs, d).iter().map(|&(e, _)| e as u32))
            .collect();
        eqs.sort_unstable();
        eqs.dedup();
        if eqs.is_empty() {
            continue;
        }
        for (k, &e) in eqs.iter().enumerate() {
            local[e as usize] = k as u32;
        }
        let reduced = reduce_block(dofs, c, &local, eqs.len());
        // Only entries that are non-zero for unit parameter values enter the pattern:
        // every entry is linear in its parameter, so a zero stays zero for any value.
        // Both (a, b) and (b, a) are recorded so that round-off in the sums can never
        // make the stored pattern unsymmetric.
        let m = eqs.len();
        for (jb, &b) in eqs.iter().enumerate() {
            for (ia, &a) in eqs.iter().enumerate().skip(jb) {
                if reduced[ia * m + jb] != 0.0 || reduced[jb * m + ia] != 0.0 {
                    columns[b as usize].push(a);
                    if a != b {
                        columns[a as usize].push(b);
                    }
                }
            }
        }
        for &e in &eqs {
            local[e as usize] = u32::MAX;
        }
        blocks.push((eqs, reduced, slot));
    }
    ReducedBlocks {
        columns,
        blocks,
        group_params,
    }
}

/// `T^T V T` of one contribution on its `m` equations (`local`: equation -> position).
fn reduce_block(dofs: &DofMap, c: &Contribution, local: &[u32], m: usize) -> Vec<f64> {
    let n = c.dofs.len();
    let mut reduced = vec![0.0; m * m];
    for i in 0..n {
        let ri = dofs_row(dofs, c.dofs[i]);
        for j in 0..n {
            let v = c.values[i * n + j];
            if v == 0.0 {
                continue;
            }
            for &(a, wa) in ri {
                let la = local[a] as usize;
                for &(b, wb) in dofs_row(dofs, c.dofs[j]) {
                    reduced[la * m + local[b] as usize] += wa * wb * v;
                }
            }
        }
    }
    reduced
}

/// Step 6a: the pattern, both triangles, sorted rows, full diagonal: `(col_ptr, row_idx)`.
fn pattern_of(columns: Vec<Vec<u32>>) -> (Vec<usize>, Vec<usize>) {
    let mut col_ptr = Vec::with_capacity(columns.len() + 1);
    let mut row_idx = Vec::new();
    col_ptr.push(0usize);
    for mut col in columns {
        col.sort_unstable();
        col.dedup();
        row_idx.extend(col.iter().map(|&r| r as usize));
        col_ptr.push(row_idx.len());
    }
    (col_ptr, row_idx)
}

/// Step 6b: the value arrays of every parameter group on the pattern.
fn group_values(
    reduced: &ReducedBlocks,
    col_ptr: &[usize],
    row_idx: &[usize],
) -> Result<Vec<Group>> {
    let nnz = row_idx.len();
    let mut groups: Vec<Group> = reduced
        .group_params
        .iter()
        .map(|&parameter| Group {
            parameter,
            stiffness: vec![0.0; nnz],
            mass: vec![0.0; nnz],
        })
        .collect();
    for (eqs, block, slot) in &reduced.blocks {
        let m = eqs.len();
        let g = &mut groups[(*slot / 2) as usize];
        let target = if slot % 2 == 0 {
            &mut g.stiffness
        } else {
            &mut g.mass
        };
        for (jb, &b) in eqs.iter().enumerate() {
            // Merge-walk the sorted block rows against the sorted column.
            let (start, end) = (col_ptr[b as usize], col_ptr[b as usize + 1]);
            let mut p = start;
            for (ia, &a) in eqs.iter().enumerate() {
                let v = block[ia * m + jb];
                if v == 0.0 {
                    continue;
                }
                while p < end && row_idx[p] < a as usize {
                    p += 1;
                }
                if p == end || row_idx[p] != a as usize {
                    return Err(Error::analysis(
                        "internal: assembly entry outside the pattern",
                    ));
                }
                target[p] += v;
            }
        }
    }
    Ok(groups)
}

/// Refuses groups to exclude that the model does not have.
fn check_excluded_groups(model: &Model, options: &AssemblyOptions) -> Result<()> {
    let known = model.groups();
    match options.exclude_groups.iter().find(|g| !known.contains(*g)) {
        None => Ok(()),
        Some(g) => Err(Error::parameter(
            "exclude_groups",
            format!(
                "the model has no group `{g}`; its groups are: {}",
                known.iter().cloned().collect::<Vec<_>>().join(", ")
            ),
        )),
    }
}

impl System {
    /// Numbers the equations and assembles the parameter groups of `model`.
    pub fn build(model: &Model, options: &AssemblyOptions) -> Result<Self> {
        model.check()?;
        check_excluded_groups(model, options)?;
        let asm = Assembler::new(model, options);
        let excluded = |g: &Option<String>| asm.excluded(g);
        let marks = asm.mark_dofs()?;
        let status = number_equations(&marks);
        let rows = asm.dof_rows(&status, &marks.slave_of)?;
        let dofs = DofMap::new(status, rows);
        check_point_masses(model, &asm.index, &dofs, &excluded, &|v| asm.resolve(v))?;
        check_assembly_memory(model, &excluded)?;
        let parts = topology::parts(model, &excluded);
        let held = parts.iter().any(|p| p.held);
        let mut warnings: Vec<String> = topology::parts_warning(&parts).into_iter().collect();

        let n_nodes = model.nodes.len();
        let mut stats = SystemStats {
            nodes: n_nodes,
            nominal_dofs: 6 * n_nodes,
            remote_points: marks.remote_points,
            ..SystemStats::default()
        };
        let mut contributions = Vec::new();
        let structural_mass_kg = asm.element_contributions(&mut stats, &mut contributions)?;
        asm.spring_contributions(&mut stats, &mut contributions);
        asm.mass_contributions(&dofs, &mut stats, &mut contributions, &mut warnings);

        let mut reduced = reduce_contributions(&dofs, &contributions);
        drop(contributions);
        let neq = dofs.equation_count();
        let (col_ptr, row_idx) = pattern_of(std::mem::take(&mut reduced.columns));
        let groups = group_values(&reduced, &col_ptr, &row_idx)?;
        let nnz = row_idx.len();
        let symbolic = SymbolicSparseColMat::new_checked(neq, neq, col_ptr, None, row_idx);
        let (_, n_fixed, n_unused, n_slave) = dofs.counts();
        stats.equations = neq;
        stats.fixed_dofs = n_fixed;
        stats.unused_dofs = n_unused;
        stats.slave_dofs = n_slave;
        stats.nonzeros = nnz;
        let parameters = system_parameters(model, &marks.rigid_params, &groups);
        Ok(Self {
            dofs,
            node_ids: model.nodes.iter().map(|n| n.id).collect(),
            coordinates_m: asm.coords,
            symbolic,
            groups,
            parameters,
            stats,
            structural_mass_kg,
            warnings,
            held,
        })
    }

    /// Number of equations.
    pub fn equation_count(&self) -> usize {
        self.dofs.equation_count()
    }

    /// The DOF map.
    pub fn dofs(&self) -> &DofMap {
        &self.dofs
    }

    /// Counts.
    pub fn stats(&self) -> SystemStats {
        self.stats
    }

    /// Warnings from the assembly (ignored masses and similar).
    pub fn warnings(&self) -> &[String] {
        &self.warnings
    }

    /// Whether a support or a spring to ground holds the model (then a zero-frequency mode is
    /// a mechanism, see [`crate::fe::modal::mechanism_warning`]).
    pub fn is_held(&self) -> bool {
        self.held
    }

    /// Mass of the assembled beams and bars, kg.
    pub fn structural_mass_kg(&self) -> f64 {
        self.structural_mass_kg
    }

    /// Node ids in node-index order.
    pub fn node_ids(&self) -> &[NodeId] {
        &self.node_ids
    }

    /// Node coordinates in node-index order, m.
    pub fn coordinates_m(&self) -> &[[f64; 3]] {
        &self.coordinates_m
    }

    /// Index of the node with id `id`.
    pub fn node_index(&self, id: NodeId) -> Option<usize> {
        self.node_ids.iter().position(|&n| n == id)
    }

    /// The shared sparsity pattern of K and M.
    pub fn pattern(&self) -> &SymbolicSparseColMat<usize> {
        &self.symbolic
    }

    /// The parameters and their current values.
    pub fn parameters(&self) -> &[SystemParameter] {
        &self.parameters
    }

    /// Current value of parameter `name`.
    pub fn parameter_value(&self, name: &str) -> Option<f64> {
        self.parameters
            .iter()
            .find(|p| p.name == name)
            .map(|p| p.value)
    }

    fn parameter_position(&self, name: &str) -> Result<usize> {
        self.parameters
            .iter()
            .position(|p| p.name == name)
            .ok_or_else(|| {
                Error::parameter(
                    name,
                    format!(
                        "no such model parameter; the model has: {}",
                        self.parameters
                            .iter()
                            .map(|p| p.name.as_str())
                            .collect::<Vec<_>>()
                            .join(", ")
                    ),
                )
            })
    }

    /// Changes a parameter value; the next [`System::stiffness`] / [`System::mass`] use it.
    /// Rigid (`inf`) parameters cannot change: rebuild the system from a model with a finite
    /// value instead (the DOF numbering differs).
    pub fn set_parameter(&mut self, name: &str, value: f64) -> Result<()> {
        let i = self.parameter_position(name)?;
        if self.parameters[i].rigid {
            return Err(Error::parameter(
                name,
                "was inf (rigid) when the system was built, so its DOFs are eliminated; rebuild the system with a finite value",
            ));
        }
        if !(value.is_finite() && value >= 0.0) {
            return Err(Error::parameter(
                name,
                format!("must be finite and >= 0, got {value}"),
            ));
        }
        self.parameters[i].value = value;
        Ok(())
    }

    fn weight(&self, g: &Group) -> f64 {
        g.parameter.map_or(1.0, |p| self.parameters[p].value)
    }

    /// Writes the current stiffness values (in pattern order) into `out`.
    pub fn fill_stiffness(&self, out: &mut [f64]) {
        self.fill(out, false);
    }

    /// Writes the current mass values (in pattern order) into `out`.
    pub fn fill_mass(&self, out: &mut [f64]) {
        self.fill(out, true);
    }

    fn fill(&self, out: &mut [f64], mass: bool) {
        out.iter_mut().for_each(|v| *v = 0.0);
        for g in &self.groups {
            let w = self.weight(g);
            let src = if mass { &g.mass } else { &g.stiffness };
            if w == 0.0 {
                continue;
            }
            for (o, v) in out.iter_mut().zip(src) {
                *o += w * v;
            }
        }
    }

    /// The stiffness matrix K for the current parameter values.
    pub fn stiffness(&self) -> SparseColMat<usize, f64> {
        let mut v = vec![0.0; self.stats.nonzeros];
        self.fill_stiffness(&mut v);
        SparseColMat::new(self.symbolic.clone(), v)
    }

    /// The mass matrix M for the current parameter values.
    pub fn mass(&self) -> SparseColMat<usize, f64> {
        let mut v = vec![0.0; self.stats.nonzeros];
        self.fill_mass(&mut v);
        SparseColMat::new(self.symbolic.clone(), v)
    }

    /// dK/dp for parameter `name` (exact: K is linear in every parameter).
    pub fn stiffness_derivative(&self, name: &str) -> Result<SparseColMat<usize, f64>> {
        self.derivative(name, false)
    }

    /// dM/dp for parameter `name`.
    pub fn mass_derivative(&self, name: &str) -> Result<SparseColMat<usize, f64>> {
        self.derivative(name, true)
    }

    fn derivative(&self, name: &str, mass: bool) -> Result<SparseColMat<usize, f64>> {
        let i = self.parameter_position(name)?;
        if self.parameters[i].rigid {
            return Err(Error::parameter(
                name,
                "is inf (rigid): its derivative is not defined",
            ));
        }
        let mut v = vec![0.0; self.stats.nonzeros];
        for g in self.groups.iter().filter(|g| g.parameter == Some(i)) {
            let src = if mass { &g.mass } else { &g.stiffness };
            for (o, s) in v.iter_mut().zip(src) {
                *o += s;
            }
        }
        Ok(SparseColMat::new(self.symbolic.clone(), v))
    }

    /// The equation vector of a rigid-body motion. For a supported structure the components
    /// at fixed DOFs are simply absent, which is what participation factors need.
    pub fn rigid_body_vector(&self, motion: RigidBodyMotion) -> Vec<f64> {
        let mut r = vec![0.0; self.equation_count()];
        for (eq, v) in r.iter_mut().enumerate() {
            let (n, c) = self.dofs.dof_of_equation(eq);
            let x = Vector3::from(self.coordinates_m[n]);
            *v = match motion {
                RigidBodyMotion::Translation(d) => {
                    let d = Vector3::from(d).normalize();
                    if c.is_rotation() { 0.0 } else { d[c.index()] }
                }
                RigidBodyMotion::Rotation { axis, point_m } => {
                    let a = Vector3::from(axis).normalize();
                    if c.is_rotation() {
                        a[c.index() - 3]
                    } else {
                        a.cross(&(x - Vector3::from(point_m)))[c.index()]
                    }
                }
            };
        }
        r
    }

    /// The gravity load vector `f = M a` for the acceleration `g_m_s2` (N, N m).
    pub fn gravity_load(&self, g_m_s2: [f64; 3]) -> Vec<f64> {
        let norm = Vector3::from(g_m_s2).norm();
        if norm == 0.0 {
            return vec![0.0; self.equation_count()];
        }
        let r: Vec<f64> = self
            .rigid_body_vector(RigidBodyMotion::Translation(g_m_s2))
            .into_iter()
            .map(|v| v * norm)
            .collect();
        sym_matvec(&self.mass(), &r)
    }

    /// Physical displacements (6 per node, node-index order) from an equation vector.
    pub fn expand(&self, q: &[f64]) -> Vec<[f64; 6]> {
        (0..self.dofs.node_count())
            .map(|n| self.dofs.node_values(n, q))
            .collect()
    }
}

/// The parameters as the system sees them: value, rigid, and which matrices depend on them.
fn system_parameters(model: &Model, rigid: &[bool], groups: &[Group]) -> Vec<SystemParameter> {
    let depends = |i: usize, mass: bool| {
        groups.iter().any(|g| {
            let values = if mass { &g.mass } else { &g.stiffness };
            g.parameter == Some(i) && values.iter().any(|v| *v != 0.0)
        })
    };
    model
        .parameters
        .iter()
        .enumerate()
        .map(|(i, p)| SystemParameter {
            name: p.name.clone(),
            value: p.value,
            rigid: rigid[i],
            in_stiffness: depends(i, false),
            in_mass: depends(i, true),
        })
        .collect()
}

fn dofs_row(dofs: &DofMap, physical: usize) -> &[(usize, f64)] {
    dofs.row(physical / 6, Component::ALL[physical % 6])
}

/// Combines master rows: `sum_k w_k rows[c_k]`, merging equal equations.
fn combine(rows: &[Vec<(usize, f64)>], combo: &[(usize, f64)]) -> Vec<(usize, f64)> {
    let mut out: Vec<(usize, f64)> = Vec::new();
    for &(c, w) in combo {
        if w == 0.0 {
            continue;
        }
        for &(eq, v) in &rows[c] {
            match out.iter_mut().find(|(e, _)| *e == eq) {
                Some(entry) => entry.1 += w * v,
                None => out.push((eq, w * v)),
            }
        }
    }
    out.retain(|(_, v)| *v != 0.0);
    out
}

/// `y = A x` for a sparse matrix stored with both triangles.
pub fn sym_matvec(a: &SparseColMat<usize, f64>, x: &[f64]) -> Vec<f64> {
    let mut y = vec![0.0; a.nrows()];
    let (sym, val) = a.parts();
    let col_ptr = sym.col_ptr();
    let row_idx = sym.row_idx();
    for (j, &xj) in x.iter().enumerate().take(a.ncols()) {
        if xj == 0.0 {
            continue;
        }
        for p in col_ptr[j]..col_ptr[j + 1] {
            y[row_idx[p]] += val[p] * xj;
        }
    }
    y
}

/// Converts a sparse matrix to a dense nalgebra matrix (for small models and tests).
pub fn to_dense(a: &SparseColMat<usize, f64>) -> DMatrix<f64> {
    let mut d = DMatrix::zeros(a.nrows(), a.ncols());
    let (sym, val) = a.parts();
    for j in 0..a.ncols() {
        for p in sym.col_ptr()[j]..sym.col_ptr()[j + 1] {
            d[(sym.row_idx()[p], j)] += val[p];
        }
    }
    d
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fe::material::Material;
    use crate::fe::model::{Element, Node, PointMass, RemotePoint, Spring, Support};
    use crate::fe::parameters::Parameter;
    use crate::fe::section::{Section, SectionShape};

    fn base() -> Model {
        let mut m = Model::new("test");
        m.materials.push(Material::steel("steel"));
        m.sections.push(Section {
            name: "rod".into(),
            shape: SectionShape::SolidRound { diameter_m: 0.02 },
        });
        for (id, x) in [(1, 0.0), (2, 1.0), (3, 2.0)] {
            m.nodes.push(Node {
                id,
                xyz_m: [x, 0.0, 0.0],
                name: None,
            });
        }
        m
    }

    fn beam(a: NodeId, b: NodeId) -> Element {
        Element {
            kind: ElementType::Beam,
            nodes: [a, b],
            section: "rod".into(),
            material: "steel".into(),
            orientation: Some([0.0, 0.0, 1.0]),
            theory: None,
            mass: None,
            group: None,
        }
    }

    #[test]
    fn bar_only_nodes_have_no_rotational_equations() {
        let mut m = base();
        m.elements.push(beam(1, 2));
        m.elements.push(Element {
            kind: ElementType::Bar,
            orientation: None,
            ..beam(2, 3)
        });
        let s = System::build(&m, &AssemblyOptions::default()).unwrap();
        // Nodes 1 and 2: 6 each; node 3: 3 translations.
        assert_eq!(s.equation_count(), 15);
        assert_eq!(s.stats().unused_dofs, 3);
        assert_eq!(s.dofs().status(2, Component::Rx), DofStatus::Unused);
        let k = to_dense(&s.stiffness());
        assert_eq!(k, k.transpose());
    }

    #[test]
    fn rigid_spring_fixes_and_parameter_scales_linearly() {
        let mut m = base();
        m.elements.push(beam(1, 2));
        m.parameters
            .push(Parameter::value("k", 1e6, "N/m", "test spring"));
        m.springs.push(Spring {
            nodes: vec![1],
            ux: Some(f64::INFINITY.into()),
            uy: Some(f64::INFINITY.into()),
            uz: Some(f64::INFINITY.into()),
            rx: Some(f64::INFINITY.into()),
            ry: Some(f64::INFINITY.into()),
            rz: Some(Value::Parameter("k".into())),
            ..Spring::default()
        });
        let mut s = System::build(&m, &AssemblyOptions::default()).unwrap();
        assert_eq!(s.equation_count(), 7);
        let k1 = to_dense(&s.stiffness());
        s.set_parameter("k", 3e6).unwrap();
        let k3 = to_dense(&s.stiffness());
        let dk = to_dense(&s.stiffness_derivative("k").unwrap());
        let diff = &k3 - &k1 - &dk * 2e6;
        assert!(diff.abs().max() < 1e-6, "{}", diff.abs().max());
        assert_eq!(dk.iter().filter(|v| **v != 0.0).count(), 1);
        assert!(s.set_parameter("k", -1.0).is_err());
        assert!(s.set_parameter("nope", 1.0).is_err());
    }

    #[test]
    fn rigid_parameter_cannot_change() {
        let mut m = base();
        m.elements.push(beam(1, 2));
        m.parameters
            .push(Parameter::value("k", f64::INFINITY, "N/m", "rigid"));
        m.springs.push(Spring {
            nodes: vec![1],
            ux: Some(Value::Parameter("k".into())),
            ..Spring::default()
        });
        let mut s = System::build(&m, &AssemblyOptions::default()).unwrap();
        assert_eq!(s.dofs().status(0, Component::Ux), DofStatus::Fixed);
        let e = s.set_parameter("k", 1.0).unwrap_err().to_string();
        assert!(e.contains("rebuild"), "{e}");
    }

    #[test]
    fn remote_point_slaves_move_rigidly() {
        let mut m = base();
        m.nodes.push(Node {
            id: 10,
            xyz_m: [1.0, 1.0, 0.0],
            name: None,
        });
        m.elements.push(beam(1, 2));
        m.elements.push(beam(2, 3));
        m.remote_points.push(RemotePoint {
            name: "rp".into(),
            node: 10,
            slaves: vec![1, 3],
            group: None,
        });
        let s = System::build(&m, &AssemblyOptions::default()).unwrap();
        // Node 2 (6) + master (6); nodes 1 and 3 are slaves.
        assert_eq!(s.equation_count(), 12);
        // A rotation of the master about z moves slave 1 (at d = (-1, -1, 0)) by
        // theta x d = (d_y... ) = (1, -1, 0) * theta.
        let mut q = vec![0.0; 12];
        let rz = s.dofs().equation(3, Component::Rz).unwrap();
        q[rz] = 1.0;
        let u = s.expand(&q);
        assert!((u[0][0] - 1.0).abs() < 1e-12 && (u[0][1] + 1.0).abs() < 1e-12);
        assert_eq!(u[0][5], 1.0);
        // Rigid body modes of the coupled structure are still strain free.
        let k = s.stiffness();
        for motion in [
            RigidBodyMotion::Translation([0.0, 1.0, 0.0]),
            RigidBodyMotion::Rotation {
                axis: [0.3, 0.2, 1.0],
                point_m: [0.5, 2.0, -1.0],
            },
        ] {
            let r = s.rigid_body_vector(motion);
            let f = sym_matvec(&k, &r);
            let scale = to_dense(&k).abs().max();
            assert!(f.iter().all(|v| v.abs() < 1e-9 * scale));
        }
    }

    #[test]
    fn chained_and_cyclic_remote_points() {
        let mut m = base();
        m.nodes.push(Node {
            id: 10,
            xyz_m: [0.0, 1.0, 0.0],
            name: None,
        });
        m.elements.push(beam(2, 3));
        m.remote_points.push(RemotePoint {
            name: "a".into(),
            node: 1,
            slaves: vec![2],
            group: None,
        });
        m.remote_points.push(RemotePoint {
            name: "b".into(),
            node: 10,
            slaves: vec![1],
            group: None,
        });
        let s = System::build(&m, &AssemblyOptions::default()).unwrap();
        assert_eq!(s.equation_count(), 12);
        m.remote_points[1].slaves = vec![1];
        m.remote_points.push(RemotePoint {
            name: "c".into(),
            node: 2,
            slaves: vec![10],
            group: None,
        });
        let e = System::build(&m, &AssemblyOptions::default())
            .unwrap_err()
            .to_string();
        assert!(e.contains("cycle"), "{e}");
    }

    #[test]
    fn supports_on_slaves_and_unknown_groups_are_errors() {
        let mut m = base();
        m.elements.push(beam(1, 2));
        m.remote_points.push(RemotePoint {
            name: "a".into(),
            node: 3,
            slaves: vec![2],
            group: None,
        });
        m.supports.push(Support {
            node: 2,
            dofs: vec!["all".into()],
            group: None,
        });
        let e = System::build(&m, &AssemblyOptions::default())
            .unwrap_err()
            .to_string();
        assert!(e.contains("remote_points[0].slaves"), "{e}");
        m.supports.clear();
        let e = System::build(&m, &AssemblyOptions::excluding(&["nope"]))
            .unwrap_err()
            .to_string();
        assert!(e.contains("no group `nope`"), "{e}");
    }

    #[test]
    fn gravity_load_is_total_weight_and_groups_can_be_excluded() {
        let mut m = base();
        m.elements.push(beam(1, 2));
        m.elements.push(beam(2, 3));
        m.point_masses.push(PointMass {
            node: 3,
            mass_kg: 10.0.into(),
            inertia_kg_m2: None,
            group: Some("extra".into()),
        });
        let s = System::build(&m, &AssemblyOptions::default()).unwrap();
        let f = s.gravity_load([0.0, 0.0, -9.81]);
        let fz: f64 = (0..s.equation_count())
            .filter(|&e| s.dofs().dof_of_equation(e).1 == Component::Uz)
            .map(|e| f[e])
            .sum();
        let beam_mass = s.structural_mass_kg();
        assert!((fz + 9.81 * (beam_mass + 10.0)).abs() < 1e-9);
        let s2 = System::build(&m, &AssemblyOptions::excluding(&["extra"])).unwrap();
        let f2 = s2.gravity_load([0.0, 0.0, -9.81]);
        let fz2: f64 = (0..s2.equation_count())
            .filter(|&e| s2.dofs().dof_of_equation(e).1 == Component::Uz)
            .map(|e| f2[e])
            .sum();
        assert!((fz2 + 9.81 * beam_mass).abs() < 1e-9);
        assert_eq!(s2.stats().point_masses, 0);
    }
}
