//! Inertia invariants of a reduced frame: what a floating-frame-of-reference simulator needs
//! from the full model beyond `K_r` and `M_r`.
//!
//! A reduced model `u = T x` moving with a reference frame (origin acceleration `a_O`, angular
//! velocity `omega`, angular acceleration `alpha`, all in frame axes) carries the inertia load
//! of the acceleration field
//!
//! ```text
//! a(X + u) = a_O + alpha x (X + u) + omega x (omega x (X + u)) + 2 omega x u' + u''
//! ```
//!
//! at every material point `X` (Shabana, *Dynamics of Multibody Systems*, 4th ed., ch. 5).
//! The parts of it that are **rigid-body motions** (`a_O`, `alpha x X`) are exact through
//! `M_r`, because the constraint modes contain the rigid-body motions. The **centripetal**
//! part `S X` with `S = omega omega^T - |omega|^2 I` is not a rigid-body motion: its
//! consistent reduced load `T^T M (S X)` needs the full model's mass matrix and node
//! positions. With `S = sum_e S_e E_e` over the six entries of the symmetric `S`
//! ([`FIELD_ENTRIES`]; `E_e` the unit symmetric matrix of entry `e`) it is
//!
//! ```text
//! T^T M (S X) = sum_e S_e l_e,    l_e = T^T M X(E_e),
//! ```
//!
//! where `X(E)` is the equation vector with `E x_n` on the translations of node `n` and zero
//! on its rotations ([`FrameInertia::linear_field_loads`]). Any linear acceleration field
//! `E x` (symmetric `E`) is covered the same way. This is the load a full-model FE static
//! solve applies for a spinning structure (nodal accelerations times the consistent mass), so
//! the reduced model reproduces that solve exactly at the boundary (Guyan and Craig-Bampton
//! alike: the boundary rows of a consistently reduced static problem are exact).
//!
//! The **velocity and displacement terms of the elastic motion** (Coriolis `2 omega x u'`,
//! centrifugal softening `omega x (omega x u)`, Euler `alpha x u`) are quadratic forms in the
//! nodal translations. They are built from the *nodal translational mass* (row sums of the
//! translational part of `M`, `m_nc = (M r_c)_nc` for a rigid translation `r_c`): with `T_nc`
//! the row of `T` of component `c` of node `n`,
//!
//! ```text
//! J_cd = sum_n sqrt(m_nc m_nd) T_nc^T T_nd      (c, d in x, y, z;  J_dc = J_cd^T),
//! ```
//!
//! the gyroscopic matrix is `2 sum_cd [omega]x_cd J_cd` (skew-symmetric), the softening
//! matrix `sum_cd S_cd J_cd` and the Euler matrix `sum_cd [alpha]x_cd J_cd`
//! ([`FrameInertia::translational_mass`], the six `J_cd` with `c <= d`). Rotary inertia of the
//! members is left out of these terms (the usual lumped-mass FFRF invariants; Exudyn's
//! `ObjectFFRFreducedOrder` makes the same choice for its 3-DOF nodes).
//!
//! Nodes eliminated by a rigid coupling (the hub nodes, slaves of the remote points) follow
//! their master in `X(E)`: their share of the load is that of the master's rigid motion.
//!
//! Everything is computed from `T` and the full mass matrix only, so it applies to any basis
//! (Guyan, Craig-Bampton, Ritz vectors).

use faer::linalg::matmul::matmul;
use faer::{Accum, Mat, MatRef, Par};

use crate::error::{Error, Result};
use crate::fe::assembly::sym_matvec;
use crate::fe::{Component, System};

/// Entries `(i, j)` of a symmetric 3 x 3 matrix in the order of the invariants: xx, yy, zz,
/// xy, xz, yz.
pub const FIELD_ENTRIES: [(usize, usize); 6] = [(0, 0), (1, 1), (2, 2), (0, 1), (0, 2), (1, 2)];

/// Names of [`FIELD_ENTRIES`], as written in the sidecar.
pub const FIELD_ENTRY_NAMES: [&str; 6] = ["xx", "yy", "zz", "xy", "xz", "yz"];

/// The unit symmetric matrix `E_e` of entry `e` of [`FIELD_ENTRIES`]: 1 at `(i, i)`, or 1 at
/// `(i, j)` and `(j, i)`.
pub fn unit_field(e: usize) -> [[f64; 3]; 3] {
    let (i, j) = FIELD_ENTRIES[e];
    let mut m = [[0.0; 3]; 3];
    m[i][j] = 1.0;
    m[j][i] = 1.0;
    m
}

/// Inertia invariants of a reduced model (see the module docs).
#[derive(Debug, Clone, PartialEq)]
pub struct FrameInertia {
    /// `l_e = T^T M X(E_e)` for the six entries of [`FIELD_ENTRIES`], reduced coordinates
    /// (N per (m/s^2 per m), i.e. kg m): the consistent reduced load of the acceleration field
    /// `E_e x` is `l_e`; of `S x` it is `sum_e S_e l_e`.
    pub linear_field_loads: [Vec<f64>; 6],
    /// `J_cd` for the six `(c, d)` of [`FIELD_ENTRIES`] (`c <= d`), `dim x dim`, kg (in the
    /// units of the reduced coordinates): the nodal translational mass seen through `T`.
    pub translational_mass: [Mat<f64>; 6],
    /// Sum of the nodal translational masses, kg (the frame's mass, as a check).
    pub lumped_mass_kg: f64,
}

impl FrameInertia {
    /// Size of the reduced coordinates.
    pub fn dim(&self) -> usize {
        self.linear_field_loads[0].len()
    }

    /// `J_cd` for any `c, d` in 0..3 (transposed from the stored `J_dc` when `c > d`).
    pub fn j(&self, c: usize, d: usize) -> MatRef<'_, f64> {
        let (a, b) = if c <= d { (c, d) } else { (d, c) };
        let e = FIELD_ENTRIES.iter().position(|&p| p == (a, b)).unwrap_or(0);
        if c <= d {
            self.translational_mass[e].as_ref()
        } else {
            self.translational_mass[e].transpose()
        }
    }

    /// The consistent reduced load `T^T M (S X)` of the linear acceleration field `S x` for a
    /// symmetric `S` (only its upper triangle is read).
    pub fn linear_field_load(&self, s: &[[f64; 3]; 3]) -> Vec<f64> {
        let mut out = vec![0.0; self.dim()];
        for (e, &(i, j)) in FIELD_ENTRIES.iter().enumerate() {
            let w = s[i][j];
            if w != 0.0 {
                for (o, l) in out.iter_mut().zip(&self.linear_field_loads[e]) {
                    *o += w * l;
                }
            }
        }
        out
    }

    /// Checks sizes and finiteness against a reduced model of dimension `dim`; `context`
    /// names the source in the message.
    pub fn check(&self, dim: usize, context: &str) -> Result<()> {
        let bad = |m: String| Error::parameter(context, m);
        for (e, l) in self.linear_field_loads.iter().enumerate() {
            if l.len() != dim {
                return Err(bad(format!(
                    "inertia: linear_field_loads.{} has {} entries, dimension is {dim}",
                    FIELD_ENTRY_NAMES[e],
                    l.len()
                )));
            }
            if l.iter().any(|v| !v.is_finite()) {
                return Err(bad(format!(
                    "inertia: linear_field_loads.{} has non-finite entries",
                    FIELD_ENTRY_NAMES[e]
                )));
            }
        }
        for (e, j) in self.translational_mass.iter().enumerate() {
            if j.nrows() != dim || j.ncols() != dim {
                return Err(bad(format!(
                    "inertia: the translational mass matrix {} is {} x {}, dimension is {dim}",
                    FIELD_ENTRY_NAMES[e],
                    j.nrows(),
                    j.ncols()
                )));
            }
        }
        if !(self.lumped_mass_kg.is_finite() && self.lumped_mass_kg > 0.0) {
            return Err(bad(format!(
                "inertia: lumped_mass_kg must be a positive mass, got {}",
                self.lumped_mass_kg
            )));
        }
        Ok(())
    }
}

/// Computes the invariants of the reduction `transformation` (`T`, rows in the equation order
/// of `system`) from the full mass matrix and node positions of `system`.
pub fn frame_inertia(system: &System, transformation: MatRef<'_, f64>) -> Result<FrameInertia> {
    let n = system.equation_count();
    if transformation.nrows() != n {
        return Err(Error::analysis(format!(
            "internal: the transformation has {} rows, the system {n} equations",
            transformation.nrows()
        )));
    }
    let mass = system.mass();
    let dofs = system.dofs();
    let xyz = system.coordinates_m();
    let r = transformation.ncols();

    // Consistent loads of the six unit linear fields.
    let mut linear_field_loads: [Vec<f64>; 6] = Default::default();
    for (e, load) in linear_field_loads.iter_mut().enumerate() {
        let field = unit_field(e);
        let x: Vec<f64> = (0..n)
            .map(|eq| {
                let (node, c) = dofs.dof_of_equation(eq);
                if c.is_rotation() {
                    0.0
                } else {
                    let p = xyz[node];
                    let row = field[c.index()];
                    row[0] * p[0] + row[1] * p[1] + row[2] * p[2]
                }
            })
            .collect();
        *load = reduce_vector(transformation, &sym_matvec(&mass, &x));
    }

    // Nodal translational masses: M r_c on the translation equations of component c.
    let mut lumped = vec![0.0; n];
    for c in [Component::Ux, Component::Uy, Component::Uz] {
        let rc: Vec<f64> = (0..n)
            .map(|eq| f64::from(u8::from(dofs.dof_of_equation(eq).1 == c)))
            .collect();
        let mrc = sym_matvec(&mass, &rc);
        for eq in 0..n {
            if dofs.dof_of_equation(eq).1 == c {
                lumped[eq] = mrc[eq];
            }
        }
    }
    if let Some(eq) = (0..n).find(|&eq| lumped[eq] < 0.0) {
        let (node, c) = dofs.dof_of_equation(eq);
        return Err(Error::analysis(format!(
            "the lumped translational mass of node {} ({}) is negative ({} kg): the row-sum \
             lumping of this mass matrix is not usable",
            system.node_ids()[node],
            c.name(),
            lumped[eq]
        )));
    }
    // Per node, the equation of each translation (if any).
    let nodes = dofs.node_count();
    let mut node_eq = vec![[None::<usize>; 3]; nodes];
    for eq in 0..n {
        let (node, c) = dofs.dof_of_equation(eq);
        if !c.is_rotation() {
            node_eq[node][c.index()] = Some(eq);
        }
    }
    let lumped_mass_kg = (0..nodes)
        .map(|nd| {
            let m: Vec<f64> = node_eq[nd].iter().flatten().map(|&eq| lumped[eq]).collect();
            if m.is_empty() {
                0.0
            } else {
                m.iter().sum::<f64>() / m.len() as f64
            }
        })
        .sum();

    // J_cd = A_c^T A_d with A_c = rows of T of component c scaled by sqrt(m): only nodes
    // having both translations c and d contribute.
    let translational_mass: [Mat<f64>; 6] = std::array::from_fn(|e| {
        let (c, d) = FIELD_ENTRIES[e];
        let pairs: Vec<(usize, usize, f64)> = node_eq
            .iter()
            .filter_map(|eqs| match (eqs[c], eqs[d]) {
                (Some(a), Some(b)) => Some((a, b, (lumped[a] * lumped[b]).sqrt())),
                _ => None,
            })
            .collect();
        let weighted = |pick: usize| {
            Mat::<f64>::from_fn(pairs.len(), r, |i, k| {
                let (a, b, w) = pairs[i];
                let eq = if pick == 0 { a } else { b };
                w.sqrt() * transformation[(eq, k)]
            })
        };
        let ac = weighted(0);
        let ad = if c == d { ac.clone() } else { weighted(1) };
        let mut j = Mat::<f64>::zeros(r, r);
        matmul(
            j.as_mut(),
            Accum::Replace,
            ac.transpose(),
            ad.as_ref(),
            1.0,
            Par::Seq,
        );
        j
    });
    Ok(FrameInertia {
        linear_field_loads,
        translational_mass,
        lumped_mass_kg,
    })
}

/// `T^T f`.
fn reduce_vector(transformation: MatRef<'_, f64>, f: &[f64]) -> Vec<f64> {
    let mut out = Mat::<f64>::zeros(transformation.ncols(), 1);
    matmul(
        out.as_mut(),
        Accum::Replace,
        transformation.transpose(),
        faer::MatRef::from_column_major_slice(f, f.len(), 1),
        1.0,
        Par::Seq,
    );
    out.col_as_slice(0).to_vec()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fe::enterprise::{EnterpriseConfig, generate};
    use crate::reduce::{Frame, FrameOptions, Method};

    #[test]
    fn invariants_of_the_coarse_wheel_have_their_rigid_body_values() {
        let model = generate(&EnterpriseConfig {
            mesh: 1,
            ..EnterpriseConfig::default()
        })
        .unwrap();
        let frame = Frame::prepare(&model, &FrameOptions::default()).unwrap();
        let red = frame.reduce(Method::CraigBampton { modes: 3 }).unwrap();
        let inertia = frame_inertia(&frame.system, red.transformation.as_ref()).unwrap();
        let total = frame.system.structural_mass_kg();
        assert!(
            (inertia.lumped_mass_kg - total).abs() < 1e-9 * total,
            "{} {total}",
            inertia.lumped_mass_kg
        );
        // Rigid translations x_c of the reduced model: x_c^T J_cc x_c = the mass, and the
        // linear field E = I gives the first moments: r_c^T l_(cc) = sum m x_c = m * centroid_c
        // on the model's own mass matrix.
        let nb = red.boundary_dofs();
        let rigid = |c: usize| -> Vec<f64> {
            let mut x = vec![0.0; red.dim()];
            for (row, &eq) in red.boundary_equations.iter().enumerate().take(nb) {
                if frame.system.dofs().dof_of_equation(eq).1.index() == c {
                    x[row] = 1.0;
                }
            }
            x
        };
        for c in 0..3 {
            let x = rigid(c);
            let j = inertia.j(c, c);
            let q: f64 = (0..red.dim())
                .map(|a| x[a] * (0..red.dim()).map(|b| j[(a, b)] * x[b]).sum::<f64>())
                .sum();
            assert!((q - total).abs() < 1e-9 * total, "{c}: {q} {total}");
            // J_cd between rigid translations: x_c . J_cd x_c = 0 (a translation along c has
            // no d component), x_c . J_cd x_d = the mass (isotropic nodal masses).
            for d in 0..3 {
                if d != c {
                    let y = rigid(d);
                    let jcd = inertia.j(c, d);
                    let form = |u: &[f64], v: &[f64]| -> f64 {
                        (0..red.dim())
                            .map(|a| u[a] * (0..red.dim()).map(|b| jcd[(a, b)] * v[b]).sum::<f64>())
                            .sum()
                    };
                    assert!(form(&x, &x).abs() < 1e-9 * total, "{c}{d}");
                    assert!((form(&x, &y) - total).abs() < 1e-9 * total, "{c}{d}");
                }
            }
        }
        // J_cd^T = J_dc as stored.
        let (a, b) = (inertia.j(0, 1), inertia.j(1, 0));
        assert_eq!(a[(3, 7)], b[(7, 3)]);
        // The first moment about the wheel plane: r_z . l_zz = sum m z (consistent mass).
        let rz = frame
            .system
            .rigid_body_vector(crate::fe::RigidBodyMotion::Translation([0.0, 0.0, 1.0]));
        let xz: Vec<f64> = (0..frame.system.equation_count())
            .map(|eq| {
                let (node, c) = frame.system.dofs().dof_of_equation(eq);
                if c == Component::Uz {
                    frame.system.coordinates_m()[node][2]
                } else {
                    0.0
                }
            })
            .collect();
        let first_moment: f64 = rz
            .iter()
            .zip(sym_matvec(&frame.system.mass(), &xz))
            .map(|(a, b)| a * b)
            .sum();
        let reduced_moment: f64 = rigid(2)
            .iter()
            .zip(&inertia.linear_field_loads[2])
            .map(|(a, b)| a * b)
            .sum();
        assert!(
            (first_moment - reduced_moment).abs() < 1e-9 * first_moment.abs(),
            "{first_moment} {reduced_moment}"
        );
        assert!(inertia.check(red.dim(), "test").is_ok());
        assert!(inertia.check(red.dim() + 1, "test").is_err());
    }
}
