//! Two-node axial bar (truss / link) element: translations only, no bending or torsion.
//!
//! This is the element for hinged members (ANSYS LINK180): `K = EA/L [n n^T, -n n^T; ...]`
//! with the unit axis `n`. The consistent mass `rho A L / 6 [2 I, I; I, 2 I]` interpolates all
//! three translations linearly, so a rigid bar moving with its two hinges has the exact kinetic
//! energy; the lumped alternative puts half the mass on each node. Hinged members are modelled
//! with one element each: a chain of bars would have unrestrained transverse mid-nodes.

use nalgebra::{SMatrix, Vector3};
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::fe::material::Material;

/// 6 x 6 element matrix (translations of node 1 then node 2).
pub type Matrix6 = SMatrix<f64, 6, 6>;

/// How a bar's mass is distributed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum BarMass {
    /// Linear interpolation of all translations (exact for rigid motion).
    #[default]
    Consistent,
    /// Half the mass on each node.
    Lumped,
}

/// An axial bar with resolved geometry and properties.
#[derive(Debug, Clone)]
pub struct BarElement {
    /// Node 1 position, m.
    pub start_m: Vector3<f64>,
    /// Node 2 position, m.
    pub end_m: Vector3<f64>,
    /// Cross-section area, m^2.
    pub area_m2: f64,
    /// Material.
    pub material: Material,
    /// Mass distribution.
    pub mass: BarMass,
}

impl BarElement {
    /// Element length, m.
    pub fn length_m(&self) -> f64 {
        (self.end_m - self.start_m).norm()
    }

    /// Stiffness and mass in global coordinates (`ux uy uz` of node 1, then node 2).
    pub fn global_matrices(&self) -> Result<(Matrix6, Matrix6)> {
        let axis = self.end_m - self.start_m;
        let l = axis.norm();
        if !(l.is_finite() && l > 0.0) {
            return Err(Error::parameter(
                "nodes",
                "the bar's two nodes coincide (zero length)",
            ));
        }
        let n = axis / l;
        let nn = n * n.transpose();
        let ea_l = self.material.youngs_modulus_pa * self.area_m2 / l;
        let mut k = Matrix6::zeros();
        k.fixed_view_mut::<3, 3>(0, 0).copy_from(&(nn * ea_l));
        k.fixed_view_mut::<3, 3>(3, 3).copy_from(&(nn * ea_l));
        k.fixed_view_mut::<3, 3>(0, 3).copy_from(&(nn * -ea_l));
        k.fixed_view_mut::<3, 3>(3, 0).copy_from(&(nn * -ea_l));
        let total = self.material.density_kg_m3 * self.area_m2 * l;
        let mut m = Matrix6::zeros();
        let (diag, off) = match self.mass {
            BarMass::Consistent => (total / 3.0, total / 6.0),
            BarMass::Lumped => (total / 2.0, 0.0),
        };
        for c in 0..3 {
            m[(c, c)] = diag;
            m[(c + 3, c + 3)] = diag;
            m[(c, c + 3)] = off;
            m[(c + 3, c)] = off;
        }
        Ok((k, m))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn axial_stiffness_and_rigid_modes() {
        let bar = BarElement {
            start_m: Vector3::new(0.0, 0.0, 0.0),
            end_m: Vector3::new(3.0, 4.0, 0.0),
            area_m2: 1e-4,
            material: Material::steel("s"),
            mass: BarMass::Consistent,
        };
        let (k, m) = bar.global_matrices().unwrap();
        // Stretching along the axis: force EA/L * delta.
        let mut u = SMatrix::<f64, 6, 1>::zeros();
        u[3] = 0.6;
        u[4] = 0.8;
        let f = k * u;
        let ea_l = 210e9 * 1e-4 / 5.0;
        assert!((f[3] - 0.6 * ea_l).abs() < 1e-6 * ea_l);
        // Transverse motion of node 2 costs nothing (hinged bar).
        let mut t = SMatrix::<f64, 6, 1>::zeros();
        t[5] = 1.0;
        assert!((k * t).abs().max() < 1e-9 * ea_l);
        // Rigid translation carries the whole mass.
        let mut r = SMatrix::<f64, 6, 1>::zeros();
        r[1] = 1.0;
        r[4] = 1.0;
        let ke = (r.transpose() * m * r)[(0, 0)];
        assert!((ke - 7850.0 * 1e-4 * 5.0).abs() < 1e-9);
    }

    #[test]
    fn lumped_and_consistent_masses_agree_in_total() {
        let mut bar = BarElement {
            start_m: Vector3::zeros(),
            end_m: Vector3::new(0.0, 0.0, 2.0),
            area_m2: 2e-4,
            material: Material::steel("s"),
            mass: BarMass::Lumped,
        };
        let lumped = bar.global_matrices().unwrap().1.sum();
        bar.mass = BarMass::Consistent;
        let consistent = bar.global_matrices().unwrap().1.sum();
        assert!((lumped - consistent).abs() < 1e-9);
    }

    #[test]
    fn zero_length_is_an_error() {
        let bar = BarElement {
            start_m: Vector3::zeros(),
            end_m: Vector3::zeros(),
            area_m2: 1e-4,
            material: Material::steel("s"),
            mass: BarMass::Consistent,
        };
        assert!(bar.global_matrices().is_err());
    }
}
