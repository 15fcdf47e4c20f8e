//! Analytic sensitivities of eigenvalues and of mode shapes at the sensors.
//!
//! Eigenvalues (Fox & Kapoor, AIAA J. 6, 1968; Wittrick 1962): for `K phi = lambda M phi` with
//! `phi^T M phi = 1` and a simple eigenvalue,
//!
//! ```text
//! d lambda / dp = phi^T (dK/dp - lambda dM/dp) phi,
//! ```
//!
//! exact and cheap because `dK/dp`, `dM/dp` are the constant parameter matrices of the
//! assembly. For a frequency `f = sqrt(lambda) / 2 pi`, `df/dp = (d lambda/dp) / (8 pi^2 f)`.
//!
//! Mode shapes, by the modal method (Fox & Kapoor 1968), over the computed modes `j`:
//!
//! ```text
//! d phi_i / dp = -1/2 (phi_i^T dM phi_i) phi_i
//!              + sum_{j not in C(i)} phi_j^T (dK - lambda_i dM) phi_i / (lambda_i - lambda_j) phi_j
//! ```
//!
//! where `C(i)` is the cluster of near-degenerate modes containing `i`. Excluding the cluster is
//! what makes the derivative usable for repeated eigenvalues: the omitted terms only rotate the
//! basis inside the cluster's eigenspace (their denominators vanish), which the subspace MAC
//! does not see. The truncation to the computed modes is exact when every mode is computed
//! (the small-model test) and an approximation otherwise (the omitted high modes contribute
//! with weight `1 / (lambda_i - lambda_j)`, small for `lambda_j >> lambda_i`); it only
//! affects the MAC terms of the gradient, never the frequencies.

use faer::MatRef;

use crate::fe::assembly::sym_matvec;

use super::evaluate::MatrixDerivative;

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// Per mode and parameter: the eigenvalue derivative and, optionally, the sensor-shape
/// derivative.
#[derive(Debug, Clone, PartialEq)]
pub struct ModeSensitivity {
    /// `d lambda / dp` (rad^2/s^2 per parameter unit).
    pub eigenvalue: f64,
    /// `d (C phi) / dp` at the sensors, if requested.
    pub sensor_shape: Option<Vec<f64>>,
}

/// Sensitivities of mode `i` with respect to every parameter (`derivatives[k]`).
///
/// `vectors` are the mass-normalised modes (`n x m`), `eigenvalues` their eigenvalues,
/// `sensor_shapes[j]` the sensor values of mode `j`, `cluster` the modes near-degenerate with
/// `i` (including `i`). With `with_shapes` false only the eigenvalue derivatives are formed.
pub fn mode_sensitivities(
    vectors: MatRef<'_, f64>,
    eigenvalues: &[f64],
    sensor_shapes: &[Vec<f64>],
    i: usize,
    cluster: &[usize],
    derivatives: &[MatrixDerivative],
    with_shapes: bool,
) -> Vec<ModeSensitivity> {
    let n = vectors.nrows();
    let m = vectors.ncols();
    let phi: Vec<f64> = (0..n).map(|r| vectors[(r, i)]).collect();
    let lambda = eigenvalues[i];
    derivatives
        .iter()
        .map(|d| {
            // f = (dK - lambda dM) phi, and dM phi separately for the normalisation term.
            let mut f = match &d.stiffness {
                Some(k) => sym_matvec(k, &phi),
                None => vec![0.0; n],
            };
            let dm_phi = d.mass.as_ref().map(|mm| sym_matvec(mm, &phi));
            if let Some(g) = &dm_phi {
                for (fi, gi) in f.iter_mut().zip(g) {
                    *fi -= lambda * gi;
                }
            }
            let eigenvalue = dot(&phi, &f);
            let sensor_shape = with_shapes.then(|| {
                let s = sensor_shapes[i].len();
                let mut da = vec![0.0; s];
                let c_ii = dm_phi.as_ref().map_or(0.0, |g| dot(&phi, g));
                for (x, a) in da.iter_mut().zip(&sensor_shapes[i]) {
                    *x -= 0.5 * c_ii * a;
                }
                for j in 0..m {
                    if cluster.contains(&j) {
                        continue;
                    }
                    let gap = lambda - eigenvalues[j];
                    if gap == 0.0 {
                        continue;
                    }
                    let col: Vec<f64> = (0..n).map(|r| vectors[(r, j)]).collect();
                    let alpha = dot(&col, &f) / gap;
                    for (x, a) in da.iter_mut().zip(&sensor_shapes[j]) {
                        *x += alpha * a;
                    }
                }
                da
            });
            ModeSensitivity {
                eigenvalue,
                sensor_shape,
            }
        })
        .collect()
}

/// How one parameter moves a cluster of (near-)degenerate modes: the eigenvalues of
/// `D = Phi_C^T (dK - lambda dM) Phi_C` are the derivatives of the cluster's eigenvalues
/// (Mills-Curran, AIAA J. 26, 1988; Dailey, AIAA J. 27, 1989), so their mean moves the
/// cluster and their spread is the fastest rate at which the parameter can split it. Both are
/// independent of the basis the solver chose inside the cluster.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ClusterSensitivity {
    /// Mean of the eigenvalues of `D` (rad^2/s^2 per parameter unit).
    pub mean: f64,
    /// Largest minus smallest eigenvalue of `D`.
    pub spread: f64,
}

/// Cluster sensitivities of the modes `cluster` (columns of `vectors`) for each parameter.
pub fn cluster_sensitivities(
    vectors: MatRef<'_, f64>,
    eigenvalues: &[f64],
    cluster: &[usize],
    derivatives: &[MatrixDerivative],
) -> Vec<ClusterSensitivity> {
    let n = vectors.nrows();
    let c = cluster.len();
    let lambda = cluster.iter().map(|&j| eigenvalues[j]).sum::<f64>() / c.max(1) as f64;
    let cols: Vec<Vec<f64>> = cluster
        .iter()
        .map(|&j| (0..n).map(|r| vectors[(r, j)]).collect())
        .collect();
    derivatives
        .iter()
        .map(|d| {
            let mut f: Vec<Vec<f64>> = Vec::with_capacity(c);
            for phi in &cols {
                let mut v = match &d.stiffness {
                    Some(k) => sym_matvec(k, phi),
                    None => vec![0.0; n],
                };
                if let Some(m) = &d.mass {
                    for (vi, gi) in v.iter_mut().zip(sym_matvec(m, phi)) {
                        *vi -= lambda * gi;
                    }
                }
                f.push(v);
            }
            let dm = nalgebra::DMatrix::from_fn(c, c, |a, b| {
                0.5 * (dot(&cols[a], &f[b]) + dot(&cols[b], &f[a]))
            });
            let eig = dm.symmetric_eigenvalues();
            let max = eig.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            let min = eig.iter().copied().fold(f64::INFINITY, f64::min);
            ClusterSensitivity {
                mean: eig.iter().sum::<f64>() / c.max(1) as f64,
                spread: if c > 1 { max - min } else { 0.0 },
            }
        })
        .collect()
}

/// `df/dp` in Hz per parameter unit from `d lambda / dp` at frequency `f_hz`.
pub fn frequency_derivative(dlambda: f64, f_hz: f64) -> f64 {
    if f_hz == 0.0 {
        return 0.0;
    }
    dlambda / (8.0 * std::f64::consts::PI.powi(2) * f_hz)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::eigen::dense_eigen;
    use crate::fe::model::{Node, PointMass, Spring, Support};
    use crate::fe::parameters::{Parameter, Value};
    use crate::fe::{AssemblyOptions, Model, System};

    /// A 3-mass chain on springs: k1 (to ground), k2, k3, with a mass parameter on node 2.
    fn chain() -> Model {
        let mut m = Model::new("chain");
        m.parameters = vec![
            Parameter::value("k1", 2.0e4, "N/m", "ground spring"),
            Parameter::value("k2", 1.5e4, "N/m", "spring 1-2"),
            Parameter::value("m2", 3.0, "kg", "mass 2"),
        ];
        for (i, x) in [0.0, 1.0, 2.0].iter().enumerate() {
            m.nodes.push(Node {
                id: i as u64 + 1,
                xyz_m: [*x, 0.0, 0.0],
                name: None,
            });
        }
        m.supports = (1..=3)
            .map(|id| Support {
                node: id,
                dofs: vec!["uy".into(), "uz".into(), "rotations".into()],
                group: None,
            })
            .collect();
        m.springs = vec![
            Spring {
                nodes: vec![1],
                ux: Some(Value::Parameter("k1".into())),
                ..Spring::default()
            },
            Spring {
                nodes: vec![1, 2],
                ux: Some(Value::Parameter("k2".into())),
                ..Spring::default()
            },
            Spring {
                nodes: vec![2, 3],
                ux: Some(Value::Number(1.0e4)),
                ..Spring::default()
            },
        ];
        m.point_masses = vec![
            PointMass {
                node: 1,
                mass_kg: Value::Number(2.0),
                inertia_kg_m2: None,
                group: None,
            },
            PointMass {
                node: 2,
                mass_kg: Value::Parameter("m2".into()),
                inertia_kg_m2: None,
                group: None,
            },
            PointMass {
                node: 3,
                mass_kg: Value::Number(1.0),
                inertia_kg_m2: None,
                group: None,
            },
        ];
        m
    }

    #[test]
    fn eigenvalue_and_shape_derivatives_match_finite_differences() {
        let model = chain();
        let names = ["k1", "k2", "m2"];
        let base = [2.0e4, 1.5e4, 3.0];
        let solve = |p: &[f64]| {
            let mut s = System::build(&model, &AssemblyOptions::default()).unwrap();
            for (n, v) in names.iter().zip(p) {
                s.set_parameter(n, *v).unwrap();
            }
            let modes = dense_eigen(s.stiffness().as_ref(), s.mass().as_ref()).unwrap();
            (s, modes)
        };
        let (system, modes) = solve(&base);
        assert_eq!(modes.len(), 3);
        let derivs: Vec<MatrixDerivative> = names
            .iter()
            .map(|n| {
                let p = system.parameters().iter().find(|p| p.name == *n).unwrap();
                MatrixDerivative {
                    stiffness: p
                        .in_stiffness
                        .then(|| system.stiffness_derivative(n).unwrap()),
                    mass: p.in_mass.then(|| system.mass_derivative(n).unwrap()),
                }
            })
            .collect();
        // "Sensors": every DOF, so the shape derivative is the whole eigenvector derivative.
        let shapes = |ms: &crate::eigen::ModeSet| -> Vec<Vec<f64>> {
            (0..ms.len())
                .map(|j| ms.vectors.col_as_slice(j).to_vec())
                .collect()
        };
        let s0 = shapes(&modes);
        for i in 0..3 {
            let sens = mode_sensitivities(
                modes.vectors.as_ref(),
                &modes.eigenvalues,
                &s0,
                i,
                &[i],
                &derivs,
                true,
            );
            for k in 0..3 {
                let h = 1e-6 * base[k];
                let mut pp = base;
                let mut pm = base;
                pp[k] += h;
                pm[k] -= h;
                let (_, mp) = solve(&pp);
                let (_, mm) = solve(&pm);
                let fd = (mp.eigenvalues[i] - mm.eigenvalues[i]) / (2.0 * h);
                let an = sens[k].eigenvalue;
                assert!(
                    (fd - an).abs() <= 1e-6 * an.abs().max(1e-9),
                    "mode {i} param {k}: fd {fd} analytic {an}"
                );
                // Shapes: align the signs of the perturbed vectors with the base one.
                let align = |v: &[f64]| -> Vec<f64> {
                    let s = dot(v, &s0[i]).signum();
                    v.iter().map(|x| s * x).collect()
                };
                let vp = align(mp.vectors.col_as_slice(i));
                let vm = align(mm.vectors.col_as_slice(i));
                let da = sens[k].sensor_shape.as_ref().unwrap();
                let scale = da.iter().map(|x| x.abs()).fold(0.0, f64::max);
                for r in 0..3 {
                    let fd = (vp[r] - vm[r]) / (2.0 * h);
                    assert!(
                        (fd - da[r]).abs() <= 1e-5 * scale,
                        "mode {i} param {k} dof {r}: fd {fd} analytic {}",
                        da[r]
                    );
                }
            }
        }
        // The frequency conversion.
        let f = modes.frequencies_hz()[0];
        let d = frequency_derivative(1.0, f);
        let fd = ((modes.eigenvalues[0] + 1e-3).sqrt() - (modes.eigenvalues[0] - 1e-3).sqrt())
            / (2e-3 * std::f64::consts::TAU);
        assert!((d - fd).abs() < 1e-9 * fd.abs());
    }
}
