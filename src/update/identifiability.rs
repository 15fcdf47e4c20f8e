//! Which parameters the targets can determine: the singular value decomposition of the scaled
//! sensitivity matrix.
//!
//! `S_ij = d r_i / d x_j` is the derivative of the weighted residual `i` with respect to the
//! scaled parameter `x_j` (a relative change `dp/p` for log parameters, `dp/(max - min)` for
//! linear ones; see [`super::parametrisation`]). Near the solution the residual changes by
//! `S dx`, so (Friswell & Mottershead, Finite Element Model Updating in Structural Dynamics,
//! Kluwer 1995, ch. 5 and 9):
//!
//! - a column with (near) zero norm is a parameter the targets do not depend on at all: any
//!   value fits equally, and an optimiser would let it drift;
//! - a singular value that is small against the largest (`sigma_k / sigma_1 < rcond`) is a
//!   combination of parameters (the right singular vector `v_k`) that the targets cannot
//!   resolve, for example two parameters that move the same frequencies in the same
//!   proportion; the parameters with large entries in `v_k` are named;
//! - the condition number `sigma_1 / sigma_p` summarises both (infinite when rank deficient).

use nalgebra::DMatrix;
use serde::Serialize;

/// Default relative singular-value threshold below which a direction counts as undetermined.
pub const DEFAULT_RCOND: f64 = 1e-3;

/// Entries of a right singular vector above this magnitude name its parameters.
const NAMING_THRESHOLD: f64 = 0.3;

/// A parameter combination the targets cannot resolve.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct WeakDirection {
    /// Its singular value.
    pub singular_value: f64,
    /// `singular_value / largest singular value`.
    pub relative: f64,
    /// The right singular vector (one entry per parameter).
    pub direction: Vec<f64>,
    /// Parameters with entries above 0.3 in magnitude.
    pub parameters: Vec<String>,
}

/// Identifiability summary of one sensitivity matrix.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Identifiability {
    /// Parameter names (columns).
    pub parameters: Vec<String>,
    /// Singular values, descending.
    pub singular_values: Vec<f64>,
    /// `sigma_max / sigma_min` (infinite when the smallest is 0 or there are fewer residuals
    /// than parameters).
    pub condition_number: f64,
    /// Column norms `||S_:j||` (sensitivity of all residuals to each parameter).
    pub column_norms: Vec<f64>,
    /// Parameters the targets do not depend on (column norm below `rcond` times the largest).
    pub insensitive: Vec<String>,
    /// Undetermined combinations (relative singular value below `rcond`).
    pub weak_directions: Vec<WeakDirection>,
    /// The threshold used.
    pub rcond: f64,
}

impl Identifiability {
    /// Whether every parameter is determined.
    pub fn is_identifiable(&self) -> bool {
        self.insensitive.is_empty() && self.weak_directions.is_empty()
    }

    /// Names of every parameter that is not determined (insensitive or in a weak direction).
    pub fn undetermined(&self) -> Vec<String> {
        let mut out = self.insensitive.clone();
        for w in &self.weak_directions {
            for p in &w.parameters {
                if !out.contains(p) {
                    out.push(p.clone());
                }
            }
        }
        out
    }
}

/// Analyses `sensitivity` (`rows x cols`, row-major: `sensitivity[i][j] = d r_i / d x_j`).
pub fn analyse(sensitivity: &[Vec<f64>], names: &[String], rcond: f64) -> Identifiability {
    let rows = sensitivity.len();
    let cols = names.len();
    let s = DMatrix::from_fn(rows, cols, |i, j| {
        sensitivity[i].get(j).copied().unwrap_or(0.0)
    });
    let column_norms: Vec<f64> = (0..cols).map(|j| s.column(j).norm()).collect();
    let max_norm = column_norms.iter().copied().fold(0.0_f64, f64::max);
    let insensitive: Vec<String> = names
        .iter()
        .zip(&column_norms)
        .filter(|(_, n)| **n <= rcond * max_norm || **n == 0.0)
        .map(|(name, _)| name.clone())
        .collect();
    if rows == 0 || cols == 0 {
        return Identifiability {
            parameters: names.to_vec(),
            singular_values: Vec::new(),
            condition_number: f64::INFINITY,
            column_norms,
            insensitive: names.to_vec(),
            weak_directions: Vec::new(),
            rcond,
        };
    }
    // Thin SVD; with fewer residuals than parameters the missing singular values are zero.
    let svd = s.svd(false, true);
    let mut pairs: Vec<(f64, Vec<f64>)> = match &svd.v_t {
        Some(vt) => (0..svd.singular_values.len())
            .map(|k| {
                (
                    svd.singular_values[k],
                    (0..cols).map(|j| vt[(k, j)]).collect(),
                )
            })
            .collect(),
        None => Vec::new(),
    };
    pairs.sort_by(|a, b| b.0.total_cmp(&a.0));
    let mut singular_values: Vec<f64> = pairs.iter().map(|p| p.0).collect();
    // Directions missing from a wide matrix: the null space, found as the orthogonal
    // complement of the computed right singular vectors.
    let mut directions: Vec<Vec<f64>> = pairs.iter().map(|p| p.1.clone()).collect();
    while directions.len() < cols {
        let mut best: Option<Vec<f64>> = None;
        for e in 0..cols {
            let mut v = vec![0.0; cols];
            v[e] = 1.0;
            for d in &directions {
                let c: f64 = d.iter().zip(&v).map(|(a, b)| a * b).sum();
                for (vi, di) in v.iter_mut().zip(d) {
                    *vi -= c * di;
                }
            }
            let n = v.iter().map(|x| x * x).sum::<f64>().sqrt();
            if n > 1e-8
                && best
                    .as_ref()
                    .is_none_or(|b| n > b.iter().map(|x| x * x).sum::<f64>().sqrt())
            {
                best = Some(v);
            }
        }
        let Some(mut v) = best else { break };
        let n = v.iter().map(|x| x * x).sum::<f64>().sqrt();
        v.iter_mut().for_each(|x| *x /= n);
        directions.push(v);
        singular_values.push(0.0);
    }
    let largest = singular_values.first().copied().unwrap_or(0.0);
    let smallest = singular_values.last().copied().unwrap_or(0.0);
    let condition_number = if smallest > 0.0 {
        largest / smallest
    } else {
        f64::INFINITY
    };
    let weak_directions = singular_values
        .iter()
        .zip(&directions)
        .filter(|(s, _)| largest == 0.0 || **s < rcond * largest)
        .map(|(s, v)| WeakDirection {
            singular_value: *s,
            relative: if largest > 0.0 { s / largest } else { 0.0 },
            direction: v.clone(),
            parameters: names
                .iter()
                .zip(v)
                .filter(|(_, x)| x.abs() > NAMING_THRESHOLD)
                .map(|(n, _)| n.clone())
                .collect(),
        })
        .collect();
    Identifiability {
        parameters: names.to_vec(),
        singular_values,
        condition_number,
        column_norms,
        insensitive,
        weak_directions,
        rcond,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn names(n: usize) -> Vec<String> {
        (0..n).map(|i| format!("p{i}")).collect()
    }

    #[test]
    fn well_posed_problem_is_identifiable() {
        let s = vec![vec![1.0, 0.2], vec![0.1, 0.8], vec![0.3, 0.3]];
        let id = analyse(&s, &names(2), DEFAULT_RCOND);
        assert!(id.is_identifiable(), "{id:?}");
        assert!(id.condition_number > 1.0 && id.condition_number < 10.0);
        // Singular values of a diagonal matrix.
        let d = analyse(&[vec![3.0, 0.0], vec![0.0, 0.5]], &names(2), DEFAULT_RCOND);
        assert!((d.singular_values[0] - 3.0).abs() < 1e-12);
        assert!((d.condition_number - 6.0).abs() < 1e-12);
    }

    #[test]
    fn insensitive_and_collinear_parameters_are_named() {
        // p2 does nothing; p0 and p1 act identically.
        let s = vec![
            vec![1.0, 1.0, 0.0],
            vec![0.5, 0.5, 0.0],
            vec![2.0, 2.0, 0.0],
        ];
        let id = analyse(&s, &names(3), DEFAULT_RCOND);
        assert_eq!(id.insensitive, vec!["p2".to_string()]);
        assert!(id.condition_number.is_infinite());
        assert_eq!(id.weak_directions.len(), 2);
        let combo = id
            .weak_directions
            .iter()
            .find(|w| w.parameters.contains(&"p0".to_string()))
            .unwrap();
        assert!(combo.parameters.contains(&"p1".to_string()));
        assert!((combo.direction[0] + combo.direction[1]).abs() < 1e-9);
        assert_eq!(id.undetermined().len(), 3);
    }

    #[test]
    fn more_parameters_than_residuals_has_a_null_space() {
        let s = vec![vec![1.0, 0.0, 0.0], vec![0.0, 1.0, 0.0]];
        let id = analyse(&s, &names(3), DEFAULT_RCOND);
        assert_eq!(id.singular_values.len(), 3);
        assert_eq!(id.singular_values[2], 0.0);
        assert!(id.undetermined().contains(&"p2".to_string()));
    }
}
