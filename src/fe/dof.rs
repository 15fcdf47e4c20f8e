//! Degrees of freedom: the six components of a node and the map between (node, component) and
//! equation numbers after boundary conditions, rigid couplings and unused DOFs are eliminated.
//!
//! Every physical DOF gets a *row*: the linear combination of equations that gives its value.
//! A free DOF is one equation with coefficient 1; a fixed or unused DOF has an empty row; a
//! DOF of a node rigidly coupled to a remote point is the rigid-body combination of the
//! master's equations (which may themselves be coupled to another remote point: chains are
//! resolved). Element matrices are mapped with these rows, `K_red = T^T K T`, so slave DOFs
//! never appear in the equations (master-slave elimination, Cook et al., Concepts and
//! Applications of FEA, 4th ed., sec. 9.2).

use serde::{Deserialize, Serialize};

/// One of the six nodal DOF components (global axes).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Component {
    /// Translation along x.
    Ux,
    /// Translation along y.
    Uy,
    /// Translation along z.
    Uz,
    /// Rotation about x.
    Rx,
    /// Rotation about y.
    Ry,
    /// Rotation about z.
    Rz,
}

impl Component {
    /// All six in DOF order.
    pub const ALL: [Component; 6] = [
        Component::Ux,
        Component::Uy,
        Component::Uz,
        Component::Rx,
        Component::Ry,
        Component::Rz,
    ];

    /// 0..6 index.
    pub fn index(self) -> usize {
        self as usize
    }

    /// The component with index `i` (0..6).
    pub fn from_index(i: usize) -> Option<Self> {
        Self::ALL.get(i).copied()
    }

    /// `ux` ... `rz`.
    pub fn name(self) -> &'static str {
        ["ux", "uy", "uz", "rx", "ry", "rz"][self.index()]
    }

    /// Parses `ux` ... `rz`.
    pub fn from_name(s: &str) -> Option<Self> {
        Self::ALL.iter().copied().find(|c| c.name() == s)
    }

    /// True for rotations.
    pub fn is_rotation(self) -> bool {
        self.index() >= 3
    }
}

/// The state of one physical DOF.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum DofStatus {
    /// An independent unknown with this equation number.
    Free(usize),
    /// Fixed by a support or a rigid spring to ground.
    Fixed,
    /// Nothing gives it stiffness (for example the rotations of a node joined only by bars).
    Unused,
    /// Eliminated by a rigid coupling; its value follows the master.
    Slave,
}

/// The map between physical DOFs (node index, component) and equations.
#[derive(Debug, Clone)]
pub struct DofMap {
    status: Vec<[DofStatus; 6]>,
    equations: Vec<(usize, Component)>,
    row_start: Vec<usize>,
    row_entries: Vec<(usize, f64)>,
}

impl DofMap {
    /// Builds the map from per-node statuses and the rows of every physical DOF
    /// (`rows[6 * node + component]`).
    pub(crate) fn new(status: Vec<[DofStatus; 6]>, rows: Vec<Vec<(usize, f64)>>) -> Self {
        let mut equations = Vec::new();
        for (n, s) in status.iter().enumerate() {
            for c in Component::ALL {
                if let DofStatus::Free(eq) = s[c.index()] {
                    debug_assert_eq!(eq, equations.len());
                    equations.push((n, c));
                }
            }
        }
        let mut row_start = Vec::with_capacity(rows.len() + 1);
        let mut row_entries = Vec::new();
        row_start.push(0);
        for r in rows {
            row_entries.extend(r);
            row_start.push(row_entries.len());
        }
        Self {
            status,
            equations,
            row_start,
            row_entries,
        }
    }

    /// Number of equations (independent unknowns).
    pub fn equation_count(&self) -> usize {
        self.equations.len()
    }

    /// Number of nodes.
    pub fn node_count(&self) -> usize {
        self.status.len()
    }

    /// Status of DOF `c` of the node with index `node`.
    pub fn status(&self, node: usize, c: Component) -> DofStatus {
        self.status[node][c.index()]
    }

    /// The equation of a free DOF.
    pub fn equation(&self, node: usize, c: Component) -> Option<usize> {
        match self.status(node, c) {
            DofStatus::Free(eq) => Some(eq),
            _ => None,
        }
    }

    /// The (node index, component) of equation `eq`.
    pub fn dof_of_equation(&self, eq: usize) -> (usize, Component) {
        self.equations[eq]
    }

    /// The linear combination `(equation, coefficient)` giving physical DOF `c` of `node`.
    pub fn row(&self, node: usize, c: Component) -> &[(usize, f64)] {
        let p = 6 * node + c.index();
        &self.row_entries[self.row_start[p]..self.row_start[p + 1]]
    }

    /// Counts of DOFs by status: (free, fixed, unused, slave).
    pub fn counts(&self) -> (usize, usize, usize, usize) {
        let mut c = (0, 0, 0, 0);
        for s in self.status.iter().flatten() {
            match s {
                DofStatus::Free(_) => c.0 += 1,
                DofStatus::Fixed => c.1 += 1,
                DofStatus::Unused => c.2 += 1,
                DofStatus::Slave => c.3 += 1,
            }
        }
        c
    }

    /// Physical value of DOF `c` of `node` for the equation vector `q`.
    pub fn value(&self, node: usize, c: Component, q: &[f64]) -> f64 {
        self.row(node, c).iter().map(|&(eq, w)| w * q[eq]).sum()
    }

    /// All six physical values of `node`.
    pub fn node_values(&self, node: usize, q: &[f64]) -> [f64; 6] {
        let mut out = [0.0; 6];
        for c in Component::ALL {
            out[c.index()] = self.value(node, c, q);
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn component_names_round_trip() {
        for c in Component::ALL {
            assert_eq!(Component::from_name(c.name()), Some(c));
            assert_eq!(Component::from_index(c.index()), Some(c));
        }
        assert_eq!(Component::from_name("uw"), None);
        assert!(Component::Rx.is_rotation() && !Component::Uz.is_rotation());
    }

    #[test]
    fn rows_combine_equations() {
        let status = vec![[
            DofStatus::Free(0),
            DofStatus::Fixed,
            DofStatus::Unused,
            DofStatus::Free(1),
            DofStatus::Slave,
            DofStatus::Fixed,
        ]];
        let mut rows = vec![Vec::new(); 6];
        rows[0] = vec![(0, 1.0)];
        rows[3] = vec![(1, 1.0)];
        rows[4] = vec![(0, 2.0), (1, -1.0)];
        let map = DofMap::new(status, rows);
        assert_eq!(map.equation_count(), 2);
        assert_eq!(map.dof_of_equation(1), (0, Component::Rx));
        assert_eq!(map.value(0, Component::Ry, &[3.0, 4.0]), 2.0);
        assert_eq!(map.counts(), (2, 2, 1, 1));
    }
}
