//! Linear elastic, isotropic materials.

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};

/// An isotropic linear elastic material.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Material {
    /// Name other items use to refer to it.
    pub name: String,
    /// Young's modulus E in Pa.
    pub youngs_modulus_pa: f64,
    /// Poisson's ratio nu (dimensionless), used for the shear modulus G = E / (2 (1 + nu)).
    pub poisson_ratio: f64,
    /// Density in kg/m^3.
    pub density_kg_m3: f64,
}

impl Material {
    /// A material after checking E > 0, -1 < nu < 0.5 and density >= 0.
    pub fn new(
        name: impl Into<String>,
        youngs_modulus_pa: f64,
        poisson_ratio: f64,
        density_kg_m3: f64,
    ) -> Result<Self> {
        let m = Self {
            name: name.into(),
            youngs_modulus_pa,
            poisson_ratio,
            density_kg_m3,
        };
        m.validate()?;
        Ok(m)
    }

    /// Structural steel as used for the Enterprise frame: E = 210 GPa, nu = 0.3,
    /// rho = 7850 kg/m^3 (EN 1993-1-1 nominal values).
    pub fn steel(name: impl Into<String>) -> Self {
        Self {
            name: name.into(),
            youngs_modulus_pa: 210.0e9,
            poisson_ratio: 0.3,
            density_kg_m3: 7850.0,
        }
    }

    /// Checks the ranges; the error names the offending field.
    pub fn validate(&self) -> Result<()> {
        let field = |f: &str| format!("materials.{}.{f}", self.name);
        if !(self.youngs_modulus_pa.is_finite() && self.youngs_modulus_pa > 0.0) {
            return Err(Error::parameter(
                field("youngs_modulus_pa"),
                format!("must be finite and > 0, got {}", self.youngs_modulus_pa),
            ));
        }
        if !(self.poisson_ratio > -1.0 && self.poisson_ratio < 0.5) {
            return Err(Error::parameter(
                field("poisson_ratio"),
                format!("must be in (-1, 0.5), got {}", self.poisson_ratio),
            ));
        }
        if !(self.density_kg_m3.is_finite() && self.density_kg_m3 >= 0.0) {
            return Err(Error::parameter(
                field("density_kg_m3"),
                format!("must be finite and >= 0, got {}", self.density_kg_m3),
            ));
        }
        Ok(())
    }

    /// Shear modulus G = E / (2 (1 + nu)) in Pa.
    pub fn shear_modulus_pa(&self) -> f64 {
        self.youngs_modulus_pa / (2.0 * (1.0 + self.poisson_ratio))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shear_modulus_of_steel() {
        let s = Material::steel("steel");
        assert!((s.shear_modulus_pa() - 210.0e9 / 2.6).abs() < 1.0);
    }

    #[test]
    fn invalid_values_name_the_field() {
        let e = Material::new("m", 1e9, 0.5, 1.0).unwrap_err().to_string();
        assert!(e.contains("poisson_ratio"), "{e}");
        let e = Material::new("m", -1.0, 0.3, 1.0).unwrap_err().to_string();
        assert!(e.contains("youngs_modulus_pa"), "{e}");
        let e = Material::new("m", 1e9, 0.3, f64::NAN)
            .unwrap_err()
            .to_string();
        assert!(e.contains("density_kg_m3"), "{e}");
    }
}
