//! Two-node 3D beam (frame) element with 6 DOF per node.
//!
//! Local DOF order per node: `u, v, w, theta_x, theta_y, theta_z`; local x runs from node 1 to
//! node 2, local z is the part of the reference vector perpendicular to x, local y = z x x.
//!
//! Stiffness: axial `EA/L`, Saint-Venant torsion `GJ/L`, and cubic bending in the two principal
//! planes. With [`BeamTheory::Timoshenko`] the bending terms carry the shear parameter
//! `Phi = 12 EI / (G As L^2)` (Przemieniecki, Theory of Matrix Structural Analysis, 1968,
//! eq. 5.116); with [`BeamTheory::EulerBernoulli`] `Phi = 0`.
//!
//! Consistent mass: linear axial and torsional interpolation, with torsional inertia
//! `rho Ip L` (polar moment, not the torsion constant J: J < Ip for non-circular sections and
//! using J would raise torsional frequencies, a classic error noted in the NAFEMS FV5 reports);
//! cubic Hermite translational mass `rho A L / 420 [156, 22L, 54, -13L, ...]` for
//! Euler-Bernoulli. The Timoshenko option uses the shear-consistent mass of Friedman & Kosmatka
//! (Computers & Structures 47, 1993) including the rotary inertia `rho I` of the section.

use nalgebra::{Matrix3, SMatrix, Vector3};
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::fe::material::Material;
use crate::fe::section::SectionProperties;

/// 12 x 12 element matrix.
pub type Matrix12 = SMatrix<f64, 12, 12>;

/// Which beam theory the element uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum BeamTheory {
    /// Bernoulli-Euler: no shear deformation, no rotary inertia of the section.
    #[default]
    EulerBernoulli,
    /// Timoshenko: shear deformation (needs shear areas) and rotary inertia.
    Timoshenko,
}

/// A beam element with its geometry and properties resolved.
#[derive(Debug, Clone)]
pub struct BeamElement {
    /// Node 1 position, m.
    pub start_m: Vector3<f64>,
    /// Node 2 position, m.
    pub end_m: Vector3<f64>,
    /// Reference vector in the local x-z plane (not parallel to the axis).
    pub orientation: Vector3<f64>,
    /// Section properties.
    pub section: SectionProperties,
    /// Material.
    pub material: Material,
    /// Beam theory.
    pub theory: BeamTheory,
}

/// The local-to-global rotation: rows are the local x, y, z axes in global coordinates.
pub fn local_axes(
    start: &Vector3<f64>,
    end: &Vector3<f64>,
    orientation: &Vector3<f64>,
) -> Result<Matrix3<f64>> {
    let axis = end - start;
    let length = axis.norm();
    if !(length.is_finite() && length > 0.0) {
        return Err(Error::parameter(
            "nodes",
            "the element's two nodes coincide (zero length)",
        ));
    }
    let ex = axis / length;
    let v = orientation;
    let vn = v.norm();
    if !(vn.is_finite() && vn > 0.0) {
        return Err(Error::parameter(
            "orientation",
            "the reference vector must be finite and non-zero",
        ));
    }
    let z = v - ex * ex.dot(v);
    if z.norm() < 1e-6 * vn {
        return Err(Error::parameter(
            "orientation",
            format!(
                "the reference vector [{}, {}, {}] is parallel to the element axis",
                v.x, v.y, v.z
            ),
        ));
    }
    let ez = z.normalize();
    let ey = ez.cross(&ex);
    Ok(Matrix3::from_rows(&[
        ex.transpose(),
        ey.transpose(),
        ez.transpose(),
    ]))
}

/// Expands a 3 x 3 rotation into the 12 x 12 block-diagonal transformation.
pub fn transformation12(rot: &Matrix3<f64>) -> Matrix12 {
    let mut t = Matrix12::zeros();
    for b in 0..4 {
        t.fixed_view_mut::<3, 3>(3 * b, 3 * b).copy_from(rot);
    }
    t
}

/// Places a symmetric 4 x 4 bending block on the given local DOFs.
fn place4(m: &mut Matrix12, dofs: [usize; 4], block: &[[f64; 4]; 4], scale: f64) {
    for i in 0..4 {
        for j in 0..4 {
            m[(dofs[i], dofs[j])] += scale * block[i][j];
        }
    }
}

/// Places a 2 x 2 `[2 1; 1 2] / 6`-type or `[1 -1; -1 1]` block.
fn place2(m: &mut Matrix12, dofs: [usize; 2], block: [[f64; 2]; 2], scale: f64) {
    for i in 0..2 {
        for j in 0..2 {
            m[(dofs[i], dofs[j])] += scale * block[i][j];
        }
    }
}

/// Flips the sign of the rotation terms for bending in the x-z plane, where
/// `theta_y = -dw/dx` (the x-y plane block is written for `theta_z = +dv/dx`).
fn xz_block(b: &[[f64; 4]; 4]) -> [[f64; 4]; 4] {
    let s = [1.0, -1.0, 1.0, -1.0];
    let mut out = [[0.0; 4]; 4];
    for i in 0..4 {
        for j in 0..4 {
            out[i][j] = s[i] * s[j] * b[i][j];
        }
    }
    out
}

impl BeamElement {
    /// Element length, m.
    pub fn length_m(&self) -> f64 {
        (self.end_m - self.start_m).norm()
    }

    fn shear_parameters(&self, l: f64) -> Result<(f64, f64)> {
        match self.theory {
            BeamTheory::EulerBernoulli => Ok((0.0, 0.0)),
            BeamTheory::Timoshenko => {
                let g = self.material.shear_modulus_pa();
                let e = self.material.youngs_modulus_pa;
                let s = &self.section;
                let (Some(ay), Some(az)) = (s.shear_area_y_m2, s.shear_area_z_m2) else {
                    return Err(Error::parameter(
                        "theory",
                        "the Timoshenko beam needs a section with shear areas",
                    ));
                };
                // Phi_y governs bending in x-y (uses Iz and shear along y), Phi_z the x-z plane.
                Ok((
                    12.0 * e * s.iz_m4 / (g * ay * l * l),
                    12.0 * e * s.iy_m4 / (g * az * l * l),
                ))
            }
        }
    }

    /// Stiffness matrix in local coordinates.
    pub fn local_stiffness(&self) -> Result<Matrix12> {
        let l = self.length_m();
        let e = self.material.youngs_modulus_pa;
        let g = self.material.shear_modulus_pa();
        let s = &self.section;
        let (phi_y, phi_z) = self.shear_parameters(l)?;
        let mut k = Matrix12::zeros();
        place2(
            &mut k,
            [0, 6],
            [[1.0, -1.0], [-1.0, 1.0]],
            e * s.area_m2 / l,
        );
        place2(
            &mut k,
            [3, 9],
            [[1.0, -1.0], [-1.0, 1.0]],
            g * s.torsion_constant_m4 / l,
        );
        let bend = |phi: f64| {
            [
                [12.0, 6.0 * l, -12.0, 6.0 * l],
                [6.0 * l, (4.0 + phi) * l * l, -6.0 * l, (2.0 - phi) * l * l],
                [-12.0, -6.0 * l, 12.0, -6.0 * l],
                [6.0 * l, (2.0 - phi) * l * l, -6.0 * l, (4.0 + phi) * l * l],
            ]
        };
        // x-y plane: v and theta_z.
        place4(
            &mut k,
            [1, 5, 7, 11],
            &bend(phi_y),
            e * s.iz_m4 / ((1.0 + phi_y) * l.powi(3)),
        );
        // x-z plane: w and theta_y.
        place4(
            &mut k,
            [2, 4, 8, 10],
            &xz_block(&bend(phi_z)),
            e * s.iy_m4 / ((1.0 + phi_z) * l.powi(3)),
        );
        Ok(k)
    }

    /// Consistent mass matrix in local coordinates.
    pub fn local_mass(&self) -> Result<Matrix12> {
        let l = self.length_m();
        let rho = self.material.density_kg_m3;
        let s = &self.section;
        let (phi_y, phi_z) = self.shear_parameters(l)?;
        let mut m = Matrix12::zeros();
        let m_axial = rho * s.area_m2 * l / 6.0;
        place2(&mut m, [0, 6], [[2.0, 1.0], [1.0, 2.0]], m_axial);
        place2(
            &mut m,
            [3, 9],
            [[2.0, 1.0], [1.0, 2.0]],
            rho * s.polar_moment_m4 * l / 6.0,
        );
        // Translational inertia (Friedman & Kosmatka 1993, eq. 24; Phi = 0 gives the
        // Hermite-cubic matrix rho A L / 420 [156, 22L, 54, -13L; ...]).
        let translational = |p: f64| {
            let a = 13.0 / 35.0 + 7.0 * p / 10.0 + p * p / 3.0;
            let b = (11.0 / 210.0 + 11.0 * p / 120.0 + p * p / 24.0) * l;
            let c = 9.0 / 70.0 + 3.0 * p / 10.0 + p * p / 6.0;
            let d = (13.0 / 420.0 + 3.0 * p / 40.0 + p * p / 24.0) * l;
            let e = (1.0 / 105.0 + p / 60.0 + p * p / 120.0) * l * l;
            let f = (1.0 / 140.0 + p / 60.0 + p * p / 120.0) * l * l;
            [[a, b, c, -d], [b, e, d, -f], [c, d, a, -b], [-d, -f, -b, e]]
        };
        // Rotary inertia of the section (Friedman & Kosmatka 1993, eq. 25).
        let rotary = |p: f64| {
            let a = 6.0 / 5.0;
            let b = (1.0 / 10.0 - p / 2.0) * l;
            let e = (2.0 / 15.0 + p / 6.0 + p * p / 3.0) * l * l;
            let f = (-1.0 / 30.0 - p / 6.0 + p * p / 6.0) * l * l;
            [[a, b, -a, b], [b, e, -b, f], [-a, -b, a, -b], [b, f, -b, e]]
        };
        let mass_line = rho * s.area_m2 * l;
        place4(
            &mut m,
            [1, 5, 7, 11],
            &translational(phi_y),
            mass_line / (1.0 + phi_y).powi(2),
        );
        place4(
            &mut m,
            [2, 4, 8, 10],
            &xz_block(&translational(phi_z)),
            mass_line / (1.0 + phi_z).powi(2),
        );
        if self.theory == BeamTheory::Timoshenko {
            place4(
                &mut m,
                [1, 5, 7, 11],
                &rotary(phi_y),
                rho * s.iz_m4 / ((1.0 + phi_y).powi(2) * l),
            );
            place4(
                &mut m,
                [2, 4, 8, 10],
                &xz_block(&rotary(phi_z)),
                rho * s.iy_m4 / ((1.0 + phi_z).powi(2) * l),
            );
        }
        Ok(m)
    }

    /// Stiffness and mass in global coordinates (DOFs: node 1 then node 2, each
    /// `ux uy uz rx ry rz`).
    pub fn global_matrices(&self) -> Result<(Matrix12, Matrix12)> {
        let rot = local_axes(&self.start_m, &self.end_m, &self.orientation)?;
        let t = transformation12(&rot);
        let k = t.transpose() * self.local_stiffness()? * t;
        let m = t.transpose() * self.local_mass()? * t;
        Ok((symmetrize(k), symmetrize(m)))
    }
}

/// Removes round-off asymmetry from `T^T A T`.
pub fn symmetrize<const N: usize>(a: SMatrix<f64, N, N>) -> SMatrix<f64, N, N> {
    (a + a.transpose()) * 0.5
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fe::section::SectionShape;

    fn element(theory: BeamTheory) -> BeamElement {
        BeamElement {
            start_m: Vector3::new(0.1, 0.2, 0.3),
            end_m: Vector3::new(1.1, 0.9, -0.2),
            orientation: Vector3::new(0.0, 0.0, 1.0),
            section: SectionShape::RectangularHollow {
                width_m: 0.03,
                height_m: 0.05,
                thickness_m: 0.0029,
            }
            .properties()
            .unwrap(),
            material: Material::steel("steel"),
            theory,
        }
    }

    /// The six rigid-body motions of the element in global DOFs.
    fn rigid_modes(e: &BeamElement) -> Vec<SMatrix<f64, 12, 1>> {
        let mut out = Vec::new();
        for dir in 0..3 {
            let mut v = SMatrix::<f64, 12, 1>::zeros();
            v[dir] = 1.0;
            v[6 + dir] = 1.0;
            out.push(v);
        }
        for axis in 0..3 {
            let mut a = Vector3::zeros();
            a[axis] = 1.0;
            let mut v = SMatrix::<f64, 12, 1>::zeros();
            for (n, x) in [e.start_m, e.end_m].iter().enumerate() {
                let u = a.cross(x);
                for c in 0..3 {
                    v[6 * n + c] = u[c];
                    v[6 * n + 3 + c] = a[c];
                }
            }
            out.push(v);
        }
        out
    }

    #[test]
    fn rigid_body_motions_are_strain_free_and_carry_the_right_mass() {
        for theory in [BeamTheory::EulerBernoulli, BeamTheory::Timoshenko] {
            let e = element(theory);
            let (k, m) = e.global_matrices().unwrap();
            let scale = k.abs().max();
            for v in rigid_modes(&e) {
                let f = k * v;
                assert!(
                    f.abs().max() < 1e-9 * scale,
                    "{theory:?}: {}",
                    f.abs().max()
                );
            }
            // Kinetic energy of a unit translation is the element mass rho A L.
            let mass = 7850.0 * e.section.area_m2 * e.length_m();
            for v in rigid_modes(&e).into_iter().take(3) {
                let ke = (v.transpose() * m * v)[(0, 0)];
                assert!((ke - mass).abs() < 1e-12 * mass, "{ke} vs {mass}");
            }
        }
    }

    #[test]
    fn torsional_inertia_uses_the_polar_moment() {
        let e = element(BeamTheory::EulerBernoulli);
        let m = e.local_mass().unwrap();
        let l = e.length_m();
        // A unit uniform twist has kinetic energy rho Ip L (not rho J L).
        let expected = 7850.0 * e.section.polar_moment_m4 * l;
        let total = m[(3, 3)] + m[(9, 9)] + 2.0 * m[(3, 9)];
        assert!((total - expected).abs() < 1e-12 * expected);
        assert!(e.section.polar_moment_m4 > e.section.torsion_constant_m4);
    }

    #[test]
    fn cantilever_tip_deflection_is_exact() {
        // P L^3 / 3EI (+ P L / G As for Timoshenko) from one element.
        for theory in [BeamTheory::EulerBernoulli, BeamTheory::Timoshenko] {
            let e = BeamElement {
                start_m: Vector3::zeros(),
                end_m: Vector3::new(2.0, 0.0, 0.0),
                orientation: Vector3::new(0.0, 0.0, 1.0),
                ..element(theory)
            };
            let k = e.local_stiffness().unwrap();
            // Clamp node 1: solve the 6 x 6 block of node 2 for a unit load along z.
            let k22 = k.fixed_view::<6, 6>(6, 6).into_owned();
            let mut f = SMatrix::<f64, 6, 1>::zeros();
            f[2] = 1.0;
            let u = k22.lu().solve(&f).unwrap();
            let s = e.section;
            let ei = 210e9 * s.iy_m4;
            let mut expected = 8.0 / (3.0 * ei);
            if theory == BeamTheory::Timoshenko {
                expected += 2.0 / (210e9 / 2.6 * s.shear_area_z_m2.unwrap());
            }
            assert!((u[2] - expected).abs() < 1e-10 * expected, "{theory:?}");
            // Tip slope: theta_y = -dw/dx = -P L^2 / 2EI.
            assert!((u[4] + 4.0 / (2.0 * ei)).abs() < 1e-9 * 4.0 / ei);
        }
    }

    #[test]
    fn parallel_orientation_is_rejected() {
        let e = BeamElement {
            orientation: Vector3::new(1.0, 0.7, -0.5),
            ..element(BeamTheory::EulerBernoulli)
        };
        let err = e.global_matrices().unwrap_err().to_string();
        assert!(err.contains("parallel"), "{err}");
    }

    #[test]
    fn local_axes_are_right_handed() {
        let r = local_axes(
            &Vector3::zeros(),
            &Vector3::new(0.0, 3.0, 0.0),
            &Vector3::new(0.0, 0.0, 2.0),
        )
        .unwrap();
        assert!((r.determinant() - 1.0).abs() < 1e-12);
        assert!((r.row(2) - Vector3::z().transpose()).norm() < 1e-12);
        assert!((r.row(1) + Vector3::x().transpose()).norm() < 1e-12);
    }
}
