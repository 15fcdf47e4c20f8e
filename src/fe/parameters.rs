//! Named model parameters: the knobs a model update turns.
//!
//! Every parameter enters the matrices linearly, so the assembly keeps one matrix per
//! parameter and `K(p) = K0 + sum_i p_i K_i`, `dK/dp_i = K_i` exactly:
//! - a *value* parameter is referenced by name from spring stiffnesses or point masses
//!   (`rx = "main_beam_torsion_n_m_per_rad"`, `mass_kg = { parameter = "gondola_mass_kg",
//!   factor = 0.5 }`);
//! - a *scale* parameter multiplies the stiffness or the mass of whole element groups (beams
//!   and bars; at most one scale parameter per group and matrix)
//!   (`scales = "stiffness"`, `groups = ["boom_chords"]`): Young's modulus or section-stiffness
//!   scaling, density scaling.
//!
//! A value of `inf` is allowed for parameters used only as stiffnesses of springs to ground: the
//! DOF is then fixed (eliminated), which is how "rigid" supports are written without
//! ill-conditioning the matrices.

use serde::{Deserialize, Serialize};

/// What a scale parameter multiplies.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ScaleTarget {
    /// The stiffness matrices of the listed element groups.
    Stiffness,
    /// The mass matrices of the listed element groups.
    Mass,
}

/// A named parameter.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Parameter {
    /// Name, unique in the model; by convention it ends with its unit (`_kg`, `_n_m_per_rad`).
    pub name: String,
    /// Current value (SI). `inf` means rigid (only for spring stiffnesses to ground).
    pub value: f64,
    /// Unit, for humans (`"N m/rad"`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub unit: Option<String>,
    /// What the parameter is and where its value comes from.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub description: Option<String>,
    /// Lower bound a model update should respect.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub min: Option<f64>,
    /// Upper bound a model update should respect.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max: Option<f64>,
    /// For scale parameters: which matrix they multiply.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub scales: Option<ScaleTarget>,
    /// For scale parameters: the element groups they multiply.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub groups: Vec<String>,
}

impl Parameter {
    /// A value parameter.
    pub fn value(name: impl Into<String>, value: f64, unit: &str, description: &str) -> Self {
        Self {
            name: name.into(),
            value,
            unit: Some(unit.to_string()),
            description: Some(description.to_string()),
            min: None,
            max: None,
            scales: None,
            groups: Vec::new(),
        }
    }

    /// A scale parameter (dimensionless factor, 1 = nominal) for the given groups.
    pub fn scale(
        name: impl Into<String>,
        target: ScaleTarget,
        groups: &[&str],
        description: &str,
    ) -> Self {
        Self {
            name: name.into(),
            value: 1.0,
            unit: Some("-".to_string()),
            description: Some(description.to_string()),
            min: None,
            max: None,
            scales: Some(target),
            groups: groups.iter().map(|g| g.to_string()).collect(),
        }
    }
}

/// A number, or a (scaled) reference to a value parameter.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum Value {
    /// A plain number (SI).
    Number(f64),
    /// The value of the named parameter.
    Parameter(String),
    /// `factor` times the value of the named parameter.
    Scaled {
        /// Parameter name.
        parameter: String,
        /// Multiplier.
        factor: f64,
    },
}

impl Value {
    /// The referenced parameter, if any.
    pub fn parameter(&self) -> Option<&str> {
        match self {
            Self::Number(_) => None,
            Self::Parameter(p) | Self::Scaled { parameter: p, .. } => Some(p),
        }
    }

    /// The factor applied to the parameter (or the number itself).
    pub fn factor(&self) -> f64 {
        match self {
            Self::Number(x) => *x,
            Self::Parameter(_) => 1.0,
            Self::Scaled { factor, .. } => *factor,
        }
    }
}

impl From<f64> for Value {
    fn from(x: f64) -> Self {
        Self::Number(x)
    }
}
