//! Bounded parameters by reparametrisation: the optimisers work on unbounded variables `u`,
//! the model sees physical values `p` that can never leave `[min, max]`.
//!
//! argmin 0.11 has no bound-constrained solver for smooth problems (no L-BFGS-B, no
//! Levenberg-Marquardt with bounds), so bounds are built into the variable (Nocedal & Wright,
//! Numerical Optimization, 2nd ed., sec. 17; the "logistic transform" of FEMtools and
//! PEST-style updating):
//!
//! ```text
//! linear:  p = min + (max - min) s(u)
//! log:     p = exp(ln min + (ln max - ln min) s(u)),     s(u) = 1 / (1 + exp(-u))
//! ```
//!
//! The logistic `s` maps the real line onto `(0, 1)`, so every `u` is feasible and the bounds
//! hold by construction (at `|u| > ~37` the value rounds onto the bound itself). Log scaling
//! makes equal steps in `u` equal *relative* changes of `p`, which is what stiffnesses spanning
//! decades need.
//!
//! Sensitivities are reported in *scaled* variables `x` so that columns are comparable:
//! `dx = dp / p` (a relative change) for log parameters, `dx = dp / (max - min)` for linear
//! ones.

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};

/// How a parameter is scaled for the optimiser.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Scaling {
    /// Logarithmic: relative steps (stiffnesses, masses; needs `min > 0`).
    Log,
    /// Linear: absolute steps.
    Linear,
}

/// One parameter to tune: which model parameter, where to start, and its bounds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ParameterSpec {
    /// Name of the model parameter.
    pub name: String,
    /// Start value (SI), strictly inside `(min, max)`.
    pub start: f64,
    /// Lower bound (SI), finite.
    pub min: f64,
    /// Upper bound (SI), finite, above `min`.
    pub max: f64,
    /// Scaling.
    pub scaling: Scaling,
}

impl ParameterSpec {
    /// Checks the bounds and the start value; the error names the parameter and the field.
    pub fn validate(&self) -> Result<()> {
        let key = |field: &str| format!("parameters.{}.{field}", self.name);
        if !(self.min.is_finite() && self.max.is_finite()) {
            return Err(Error::parameter(
                key("min/max"),
                format!("bounds must be finite, got [{}, {}]", self.min, self.max),
            ));
        }
        if self.max <= self.min {
            return Err(Error::parameter(
                key("max"),
                format!("must be above min = {}, got {}", self.min, self.max),
            ));
        }
        if self.scaling == Scaling::Log && self.min <= 0.0 {
            return Err(Error::parameter(
                key("min"),
                format!(
                    "must be > 0 for log scaling, got {} (use scaling = \"linear\")",
                    self.min
                ),
            ));
        }
        if !(self.start.is_finite() && self.start > self.min && self.start < self.max) {
            return Err(Error::parameter(
                key("start"),
                format!(
                    "must lie strictly inside the bounds ({}, {}), got {}",
                    self.min, self.max, self.start
                ),
            ));
        }
        Ok(())
    }

    fn range(&self) -> (f64, f64) {
        match self.scaling {
            Scaling::Log => (self.min.ln(), self.max.ln()),
            Scaling::Linear => (self.min, self.max),
        }
    }
}

fn logistic(u: f64) -> f64 {
    if u >= 0.0 {
        1.0 / (1.0 + (-u).exp())
    } else {
        let e = u.exp();
        e / (1.0 + e)
    }
}

/// The map between unbounded optimiser variables and physical parameter values.
#[derive(Debug, Clone, PartialEq)]
pub struct Parametrisation {
    specs: Vec<ParameterSpec>,
}

impl Parametrisation {
    /// Validates every spec (and that names are unique).
    pub fn new(specs: Vec<ParameterSpec>) -> Result<Self> {
        if specs.is_empty() {
            return Err(Error::parameter(
                "parameters",
                "the job tunes no parameters; list at least one [[parameters]] entry",
            ));
        }
        for (i, s) in specs.iter().enumerate() {
            s.validate()?;
            if specs[..i].iter().any(|o| o.name == s.name) {
                return Err(Error::parameter(
                    format!("parameters.{}", s.name),
                    "is listed twice",
                ));
            }
        }
        Ok(Self { specs })
    }

    /// The specs.
    pub fn specs(&self) -> &[ParameterSpec] {
        &self.specs
    }

    /// Number of parameters.
    pub fn len(&self) -> usize {
        self.specs.len()
    }

    /// Whether there are no parameters (never, after [`Parametrisation::new`]).
    pub fn is_empty(&self) -> bool {
        self.specs.is_empty()
    }

    /// Names in order.
    pub fn names(&self) -> Vec<String> {
        self.specs.iter().map(|s| s.name.clone()).collect()
    }

    /// Start values (physical).
    pub fn start(&self) -> Vec<f64> {
        self.specs.iter().map(|s| s.start).collect()
    }

    /// Physical values for unbounded variables `u` (always within the bounds).
    pub fn to_physical(&self, u: &[f64]) -> Vec<f64> {
        self.specs
            .iter()
            .zip(u)
            .map(|(s, &u)| {
                let (a, b) = s.range();
                let t = a + (b - a) * logistic(u);
                let p = match s.scaling {
                    Scaling::Log => t.exp(),
                    Scaling::Linear => t,
                };
                // Rounding of exp/ln must not step outside the bounds.
                p.clamp(s.min, s.max)
            })
            .collect()
    }

    /// Unbounded variables for physical values strictly inside the bounds.
    pub fn to_unbounded(&self, p: &[f64]) -> Result<Vec<f64>> {
        self.specs
            .iter()
            .zip(p)
            .map(|(s, &p)| {
                if !(p > s.min && p < s.max) {
                    return Err(Error::parameter(
                        format!("parameters.{}", s.name),
                        format!(
                            "value {p} is not strictly inside the bounds ({}, {})",
                            s.min, s.max
                        ),
                    ));
                }
                let (a, b) = s.range();
                let t = match s.scaling {
                    Scaling::Log => p.ln(),
                    Scaling::Linear => p,
                };
                let f = ((t - a) / (b - a)).clamp(1e-300, 1.0 - 1e-16);
                Ok((f / (1.0 - f)).ln())
            })
            .collect()
    }

    /// `dp_i / du_i` at `u`.
    pub fn dphysical_du(&self, u: &[f64]) -> Vec<f64> {
        let p = self.to_physical(u);
        self.specs
            .iter()
            .zip(u)
            .zip(p)
            .map(|((s, &u), p)| {
                let (a, b) = s.range();
                let sig = logistic(u);
                let ds = sig * (1.0 - sig) * (b - a);
                match s.scaling {
                    Scaling::Log => p * ds,
                    Scaling::Linear => ds,
                }
            })
            .collect()
    }

    /// `dp_i / dx_i` of the scaled variables (see the module doc): `p` for log parameters,
    /// `max - min` for linear ones.
    pub fn dphysical_dscaled(&self, p: &[f64]) -> Vec<f64> {
        self.specs
            .iter()
            .zip(p)
            .map(|(s, &p)| match s.scaling {
                Scaling::Log => p,
                Scaling::Linear => s.max - s.min,
            })
            .collect()
    }

    /// Whether value `p_i` lies within `rel` (fraction of the scaled range) of a bound.
    pub fn at_bound(&self, p: &[f64], rel: f64) -> Vec<bool> {
        self.specs
            .iter()
            .zip(p)
            .map(|(s, &p)| {
                let (a, b) = s.range();
                let t = match s.scaling {
                    Scaling::Log => p.max(f64::MIN_POSITIVE).ln(),
                    Scaling::Linear => p,
                };
                let f = (t - a) / (b - a);
                f < rel || f > 1.0 - rel
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spec(scaling: Scaling, min: f64, max: f64, start: f64) -> ParameterSpec {
        ParameterSpec {
            name: "k".into(),
            start,
            min,
            max,
            scaling,
        }
    }

    #[test]
    fn round_trip_and_bounds_hold_for_any_u() {
        for s in [
            spec(Scaling::Log, 1e5, 1e9, 3e7),
            spec(Scaling::Linear, -2.0, 5.0, 1.5),
        ] {
            let p = Parametrisation::new(vec![s.clone()]).unwrap();
            let u = p.to_unbounded(&[s.start]).unwrap();
            let back = p.to_physical(&u)[0];
            assert!((back - s.start).abs() <= 1e-12 * s.start.abs().max(1.0));
            for u in [-1e6, -800.0, -40.0, -3.0, 0.0, 2.5, 40.0, 800.0, 1e6] {
                let v = p.to_physical(&[u])[0];
                assert!(v >= s.min && v <= s.max, "{u} -> {v}");
            }
            // Monotone.
            let a = p.to_physical(&[-1.0])[0];
            let b = p.to_physical(&[1.0])[0];
            assert!(a < b);
        }
    }

    #[test]
    fn derivative_matches_finite_difference() {
        let p = Parametrisation::new(vec![
            spec(Scaling::Log, 1e5, 1e9, 3e7),
            ParameterSpec {
                name: "m".into(),
                ..spec(Scaling::Linear, 100.0, 300.0, 194.0)
            },
        ])
        .unwrap();
        let u = vec![0.7, -1.3];
        let d = p.dphysical_du(&u);
        for i in 0..2 {
            let h = 1e-6;
            let mut up = u.clone();
            let mut um = u.clone();
            up[i] += h;
            um[i] -= h;
            let fd = (p.to_physical(&up)[i] - p.to_physical(&um)[i]) / (2.0 * h);
            assert!((fd - d[i]).abs() < 1e-7 * d[i].abs(), "{fd} vs {}", d[i]);
        }
        // Log: equal steps in u near the middle are nearly equal relative changes.
        let s = p.dphysical_dscaled(&p.to_physical(&u));
        assert!((s[1] - 200.0).abs() < 1e-12);
    }

    #[test]
    fn invalid_specs_name_the_field() {
        let e = spec(Scaling::Log, 0.0, 1.0, 0.5).validate().unwrap_err();
        assert!(e.to_string().contains("parameters.k.min"), "{e}");
        let e = spec(Scaling::Linear, 0.0, 1.0, 1.0).validate().unwrap_err();
        assert!(e.to_string().contains("parameters.k.start"), "{e}");
        let e = spec(Scaling::Linear, 2.0, 1.0, 1.5).validate().unwrap_err();
        assert!(e.to_string().contains("parameters.k.max"), "{e}");
        let e = spec(Scaling::Linear, 0.0, f64::INFINITY, 1.0)
            .validate()
            .unwrap_err();
        assert!(e.to_string().contains("finite"), "{e}");
        let e = Parametrisation::new(vec![
            spec(Scaling::Linear, 0.0, 2.0, 1.0),
            spec(Scaling::Linear, 0.0, 2.0, 1.0),
        ])
        .unwrap_err();
        assert!(e.to_string().contains("twice"), "{e}");
        assert!(Parametrisation::new(vec![]).is_err());
        let p = Parametrisation::new(vec![spec(Scaling::Linear, 0.0, 2.0, 1.0)]).unwrap();
        assert!(p.to_unbounded(&[2.0]).is_err());
        assert_eq!(p.at_bound(&[1.999], 0.01), vec![true]);
        assert_eq!(p.at_bound(&[1.0], 0.01), vec![false]);
    }
}
