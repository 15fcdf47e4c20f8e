//! Covariance-driven stochastic subspace identification (SSI-cov) with a stabilisation
//! diagram and clustering of stable poles.
//!
//! Peeters & De Roeck 1999, "Reference-based stochastic subspace identification for
//! output-only modal analysis", Mech. Syst. Signal Process. 13(6), and Peeters 2000 (PhD,
//! KU Leuven), ch. 3:
//!
//! 1. Output correlations `R_k` (lags `1..2i-1`) fill the block Toeplitz matrix
//!    `T = [R_i R_{i-1} .. R_1; R_{i+1} .. R_2; ..; R_{2i-1} .. R_i]` (`l i x l i`), which
//!    factors as observability times reversed controllability, `T = O C`.
//! 2. `T = U S V^T`; for model order `n`, `O = U_n S_n^{1/2}`, `C` is its first block row and
//!    `A = O_up^+ O_down` (shift invariance, least squares).
//! 3. Eigenvalues `mu` of `A` give continuous poles `lambda = fs ln(mu)`,
//!    `f = |lambda| / 2 pi`, `zeta = -Re(lambda) / |lambda|`; shapes `phi = C psi`.
//! 4. Orders `2, 4, .., n_max` are solved from one SVD. A pole is *stable* when the previous
//!    order has a pole within 1 % in frequency, 5 % in damping and MAC > 0.98 (the defaults
//!    of pyOMA2 and most commercial tools); only poles with `0 < zeta < 0.2` count.
//! 5. Stable poles are clustered: sorted by frequency, a pole joins a cluster if it is within
//!    1 % of the cluster's first pole in frequency and has MAC >= 0.9 with it. A cluster found
//!    at a quarter of the orders or more (at least 3) is a physical mode; its frequency and
//!    damping are the medians of its poles.

use faer::Mat;
use faer::linalg::solvers::SolveLstsq;
use realfft::num_complex::Complex64;
use serde::Serialize;

use crate::error::{Error, Result};
use crate::signal::CorrelationMatrix;

use super::fdd::normalise_phase;
use super::mac::mac;

/// Options of SSI-cov.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SsiOptions {
    /// Block rows `i` (the Toeplitz matrix is `l i` square); `None` picks it from the lowest
    /// frequency of interest.
    pub block_rows: Option<usize>,
    /// Highest model order; `None` picks it from the number of expected modes.
    pub max_order: Option<usize>,
    /// Stability: largest relative frequency change between orders.
    pub stable_frequency: f64,
    /// Stability: largest relative damping change.
    pub stable_damping: f64,
    /// Stability: least MAC between orders.
    pub stable_mac: f64,
    /// Poles with damping outside `(0, max_damping)` are not physical.
    pub max_damping: f64,
    /// Clustering: largest relative frequency distance to a cluster.
    pub cluster_frequency: f64,
    /// Clustering: least MAC with a cluster.
    pub cluster_mac: f64,
    /// A cluster is a mode if it holds at least this fraction of the orders.
    pub cluster_min_fraction: f64,
}

impl Default for SsiOptions {
    fn default() -> Self {
        Self {
            block_rows: None,
            max_order: None,
            stable_frequency: 0.01,
            stable_damping: 0.05,
            stable_mac: 0.98,
            max_damping: 0.2,
            cluster_frequency: 0.01,
            cluster_mac: 0.9,
            cluster_min_fraction: 0.25,
        }
    }
}

/// Stability class of a pole in the stabilisation diagram.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum PoleStatus {
    /// Stable in frequency, damping and shape.
    Stable,
    /// Stable in frequency only.
    StableFrequency,
    /// New or unstable.
    Unstable,
}

/// One pole of one model order.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Pole {
    /// Model order.
    pub order: usize,
    /// Undamped natural frequency in Hz.
    pub frequency_hz: f64,
    /// Damping ratio.
    pub damping_ratio: f64,
    /// Stability class.
    pub status: PoleStatus,
    /// Mode shape at the outputs (largest component real positive, unit length).
    #[serde(skip)]
    pub shape: Vec<Complex64>,
}

/// A cluster of stable poles: one mode as SSI sees it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SsiMode {
    /// Median frequency in Hz.
    pub frequency_hz: f64,
    /// Median damping ratio.
    pub damping_ratio: f64,
    /// Standard deviation of the cluster's frequencies in Hz.
    pub frequency_std_hz: f64,
    /// Standard deviation of the cluster's damping ratios.
    pub damping_std: f64,
    /// Number of stable poles in the cluster.
    pub poles: usize,
    /// Shape of the pole nearest the median frequency.
    #[serde(skip)]
    pub shape: Vec<Complex64>,
}

/// The SSI-cov result.
#[derive(Debug, Clone, PartialEq)]
pub struct SsiResult {
    /// Block rows used.
    pub block_rows: usize,
    /// Model orders solved.
    pub orders: Vec<usize>,
    /// All poles in the band, for the stabilisation diagram.
    pub poles: Vec<Pole>,
    /// Modes (clusters), sorted by frequency.
    pub modes: Vec<SsiMode>,
    /// Sample rate the correlations were computed at, Hz.
    pub sample_rate_hz: f64,
}

/// Runs SSI-cov on correlations `r` (computed for lags up to at least `2 i - 1`) of signals
/// sampled at `sample_rate_hz`, keeping poles in `band_hz`.
pub fn ssi_cov(
    r: &CorrelationMatrix,
    sample_rate_hz: f64,
    block_rows: usize,
    max_order: usize,
    band_hz: (f64, f64),
    options: &SsiOptions,
) -> Result<SsiResult> {
    let l = r.channels;
    let i = block_rows;
    if i < 2 || r.max_lag < 2 * i - 1 {
        return Err(Error::parameter(
            "ssi block rows",
            format!(
                "need at least 2 block rows and correlations to lag 2i-1 = {}, have {}",
                2 * i - 1,
                r.max_lag
            ),
        ));
    }
    let size = l * i;
    let max_order = max_order.min(size - l).max(2);
    // Toeplitz block (row rr, col cc) = R_{i + rr - cc}.
    let toeplitz = Mat::<f64>::from_fn(size, size, |row, col| {
        let (rr, a) = (row / l, row % l);
        let (cc, b) = (col / l, col % l);
        r.get(i + rr - cc, a, b)
    });
    let svd = toeplitz
        .thin_svd()
        .map_err(|e| Error::analysis(format!("SSI: SVD of the Toeplitz matrix failed: {e:?}")))?;
    let u = svd.U();
    let s = svd.S().column_vector();
    let mut orders = Vec::new();
    let mut poles: Vec<Pole> = Vec::new();
    let mut previous: Vec<Pole> = Vec::new();
    for n in (2..=max_order).step_by(2) {
        orders.push(n);
        let obs = Mat::<f64>::from_fn(size, n, |row, c| u[(row, c)] * s[c].max(0.0).sqrt());
        let up = obs.subrows(0, size - l).to_owned();
        let down = obs.subrows(l, size - l).to_owned();
        let a = up.qr().solve_lstsq(&down);
        let eig = match a.eigen() {
            Ok(e) => e,
            Err(_) => continue,
        };
        let vals = eig.S().column_vector();
        let vecs = eig.U();
        let mut current = Vec::new();
        for k in 0..n {
            let mu = vals[k];
            if mu.im <= 0.0 || mu.norm() == 0.0 {
                continue;
            }
            let lambda = mu.ln() * sample_rate_hz;
            let wn = lambda.norm();
            let f = wn / (2.0 * std::f64::consts::PI);
            let zeta = -lambda.re / wn;
            if f < band_hz.0 || f > band_hz.1 {
                continue;
            }
            let shape: Vec<Complex64> = (0..l)
                .map(|row| (0..n).map(|c| vecs[(c, k)] * obs[(row, c)]).sum())
                .collect();
            let norm = shape.iter().map(|z| z.norm_sqr()).sum::<f64>().sqrt();
            let shape: Vec<Complex64> = if norm > 0.0 {
                normalise_phase(&shape.iter().map(|z| z / norm).collect::<Vec<_>>())
            } else {
                shape
            };
            let physical = zeta > 0.0 && zeta < options.max_damping;
            let status = previous
                .iter()
                .min_by(|a, b| {
                    (a.frequency_hz - f)
                        .abs()
                        .total_cmp(&(b.frequency_hz - f).abs())
                })
                .map_or(PoleStatus::Unstable, |p| {
                    let df = (p.frequency_hz - f).abs() / f;
                    let dz = (p.damping_ratio - zeta).abs() / zeta.abs().max(1e-12);
                    let m = mac(&p.shape, &shape);
                    if df < options.stable_frequency
                        && dz < options.stable_damping
                        && m > options.stable_mac
                        && physical
                    {
                        PoleStatus::Stable
                    } else if df < options.stable_frequency {
                        PoleStatus::StableFrequency
                    } else {
                        PoleStatus::Unstable
                    }
                });
            current.push(Pole {
                order: n,
                frequency_hz: f,
                damping_ratio: zeta,
                status,
                shape,
            });
        }
        poles.extend(current.iter().cloned());
        previous = current;
    }
    let modes = cluster(&poles, orders.len(), options);
    Ok(SsiResult {
        block_rows: i,
        orders,
        poles,
        modes,
        sample_rate_hz,
    })
}

fn cluster(poles: &[Pole], orders: usize, options: &SsiOptions) -> Vec<SsiMode> {
    let mut stable: Vec<&Pole> = poles
        .iter()
        .filter(|p| p.status == PoleStatus::Stable)
        .collect();
    stable.sort_by(|a, b| a.frequency_hz.total_cmp(&b.frequency_hz));
    let mut clusters: Vec<Vec<&Pole>> = Vec::new();
    for p in stable {
        let home = clusters.iter_mut().find(|c| {
            let first = c[0];
            (p.frequency_hz - first.frequency_hz).abs() / first.frequency_hz
                <= options.cluster_frequency
                && mac(&p.shape, &first.shape) >= options.cluster_mac
        });
        match home {
            Some(c) => c.push(p),
            None => clusters.push(vec![p]),
        }
    }
    let min_poles = ((options.cluster_min_fraction * orders as f64).ceil() as usize).max(3);
    let mut modes: Vec<SsiMode> = clusters
        .into_iter()
        .filter(|c| c.len() >= min_poles)
        .map(|c| {
            let f: Vec<f64> = c.iter().map(|p| p.frequency_hz).collect();
            let z: Vec<f64> = c.iter().map(|p| p.damping_ratio).collect();
            let fm = median(&f);
            let rep = c
                .iter()
                .min_by(|a, b| {
                    (a.frequency_hz - fm)
                        .abs()
                        .total_cmp(&(b.frequency_hz - fm).abs())
                })
                .map(|p| p.shape.clone())
                .unwrap_or_default();
            SsiMode {
                frequency_hz: fm,
                damping_ratio: median(&z),
                frequency_std_hz: std_dev(&f),
                damping_std: std_dev(&z),
                poles: c.len(),
                shape: rep,
            }
        })
        .collect();
    modes.sort_by(|a, b| a.frequency_hz.total_cmp(&b.frequency_hz));
    modes
}

fn median(v: &[f64]) -> f64 {
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    let n = s.len();
    if n == 0 {
        f64::NAN
    } else if n % 2 == 1 {
        s[n / 2]
    } else {
        0.5 * (s[n / 2 - 1] + s[n / 2])
    }
}

fn std_dev(v: &[f64]) -> f64 {
    let n = v.len() as f64;
    let m = v.iter().sum::<f64>() / n;
    (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / n).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::signal::{CorrelationEstimator, correlation_functions};
    use std::f64::consts::PI;

    /// Free decays: the correlation functions of a free decay have the same poles.
    #[test]
    fn finds_two_modes_of_a_noisy_free_decay() {
        let fs = 32.0;
        let modes: [(f64, f64, [f64; 3]); 2] =
            [(1.6, 0.02, [1.0, 0.5, -0.3]), (4.0, 0.01, [0.4, -1.0, 0.8])];
        let n = (60.0 * fs) as usize;
        let noise = crate::signal::welch::tests::gaussian_noise(3 * n, 0.01, 9);
        let chans: Vec<Vec<f64>> = (0..3)
            .map(|c| {
                (0..n)
                    .map(|k| {
                        let t = k as f64 / fs;
                        modes
                            .iter()
                            .map(|(f, z, s)| {
                                let w = 2.0 * PI * f;
                                s[c] * (-z * w * t).exp() * (w * (1.0 - z * z).sqrt() * t).sin()
                            })
                            .sum::<f64>()
                            + noise[c * n + k]
                    })
                    .collect()
            })
            .collect();
        let refs: Vec<&[f64]> = chans.iter().map(|c| c.as_slice()).collect();
        // A free decay: the biased estimator keeps the poles exact.
        let r = correlation_functions(&refs, 2 * 20, CorrelationEstimator::Biased).unwrap();
        let res = ssi_cov(&r, fs, 20, 30, (0.5, 12.0), &SsiOptions::default()).unwrap();
        assert_eq!(res.modes.len(), 2, "{:?}", res.modes);
        for (m, (f, z, s)) in res.modes.iter().zip(&modes) {
            assert!((m.frequency_hz / f - 1.0).abs() < 0.002, "{m:?}");
            assert!((m.damping_ratio / z - 1.0).abs() < 0.05, "{m:?}");
            let want: Vec<Complex64> = s.iter().map(|v| Complex64::new(*v, 0.0)).collect();
            assert!(mac(&m.shape, &want) > 0.99);
        }
        assert!(res.poles.iter().any(|p| p.status == PoleStatus::Stable));
        assert!(ssi_cov(&r, fs, 30, 30, (0.5, 12.0), &SsiOptions::default()).is_err());
    }
}
