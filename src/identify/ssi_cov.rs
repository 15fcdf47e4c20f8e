//! Covariance-driven stochastic subspace identification (SSI-cov) with a stabilisation
//! diagram, clustering of stable poles and first-order uncertainty of every cluster.
//!
//! Peeters & De Roeck 1999, "Reference-based stochastic subspace identification for
//! output-only modal analysis", Mech. Syst. Signal Process. 13(6), and Peeters 2000 (PhD,
//! KU Leuven), ch. 3:
//!
//! 1. The block Hankel matrix of output lag products `H` ([`crate::signal::hankel`], `l i`
//!    square, one common data window for every block) factors as observability times
//!    controllability, `H = O C`.
//! 2. `H = U S V^T`; for model order `n`, `O = U_n S_n^{1/2}` and `A = O_up^+ O_down` (shift
//!    invariance, least squares). One QR of the highest order's `O_up` serves every order:
//!    the leading `n` columns of a QR factorisation are the QR factorisation of the leading
//!    `n` columns, so `A_n = R_n^{-1} (Q^T O_down)_n` (the "fast" SSI of Döhler & Mevel 2012).
//! 3. Eigenvalues `mu` of `A` give continuous poles `lambda = fs ln(mu)`,
//!    `f = |lambda| / 2 pi`, `zeta = -Re(lambda) / |lambda|`; shapes `phi = C psi`.
//! 4. Orders `2, 4, .., n_max`. A pole is *stable* when the previous order has a pole within
//!    1 % in frequency, `10 % zeta + 0.002` in damping (an absolute allowance, so that lightly
//!    damped modes, whose damping estimate jitters by more than 5 % of a small number, are not
//!    lost) and MAC >= 0.95, and `0 < zeta < 0.2`.
//! 5. Clustering, order by order: each order's stable poles join the nearest cluster within
//!    1 % that has no pole of that order yet (a cluster holds at most one pole per order, so
//!    two modes that one order separates are never merged, even with identical shapes);
//!    the others start new clusters. Two clusters within 1 % that never share an order are
//!    one mode seen in two pieces and are joined. A cluster with poles at a quarter of the
//!    orders or more (at least 3) is a mode; its frequency and damping are the medians of
//!    its poles, its shape the shape of the pole at the median frequency (of an even count,
//!    the lower of the two middle ones).
//! 6. Uncertainty ([`super::ssi_uncertainty`]): the spread of the cluster over the orders,
//!    and the first-order propagation of the Hankel matrix's covariance (estimated from the
//!    spread of the same lag products over blocks of the record) to the pole at the
//!    median, as in Reynders, Pintelon & De Roeck 2008 (Mech. Syst. Signal Process. 22) and
//!    Döhler & Mevel 2013 (same journal, 38), which pyOMA2 1.2 implements.

use faer::Mat;
use realfft::num_complex::Complex64;
use serde::Serialize;

use crate::error::{Error, Result};
use crate::signal::HankelEstimate;

use super::fdd::normalise_phase;
use super::mac::{mac, mpc};
use super::ssi_uncertainty::{PoleUncertainty, UncertaintyWork, pole_uncertainty};
use super::state_eigen::RealEigen;

/// Options of SSI-cov.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SsiOptions {
    /// Block rows `i` (the Hankel matrix is `l i` square); `None` picks it from the lowest
    /// frequency of interest.
    pub block_rows: Option<usize>,
    /// Highest model order; `None` picks it from the number of expected modes.
    pub max_order: Option<usize>,
    /// Stability: largest relative frequency change between orders.
    pub stable_frequency: f64,
    /// Stability: largest relative damping change between orders ...
    pub stable_damping: f64,
    /// ... plus this absolute allowance (damping ratio).
    pub stable_damping_abs: f64,
    /// Stability: least MAC between orders.
    pub stable_mac: f64,
    /// Poles with damping outside `(0, max_damping)` are not physical.
    pub max_damping: f64,
    /// Clustering: largest relative frequency distance to a cluster.
    pub cluster_frequency: f64,
    /// A cluster is a mode if it holds at least this fraction of the orders.
    pub cluster_min_fraction: f64,
    /// Blocks of the record for the covariance of the Hankel matrix (0: no covariance-based
    /// uncertainty, only the spread over orders).
    pub uncertainty_blocks: usize,
}

impl Default for SsiOptions {
    fn default() -> Self {
        Self {
            block_rows: None,
            max_order: None,
            stable_frequency: 0.01,
            stable_damping: 0.1,
            stable_damping_abs: 0.002,
            stable_mac: 0.95,
            max_damping: 0.2,
            cluster_frequency: 0.01,
            cluster_min_fraction: 0.25,
            uncertainty_blocks: 12,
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
    /// Index of the eigenvalue at its order (for the uncertainty).
    #[serde(skip)]
    pub eigen_index: usize,
}

/// A cluster of stable poles: one mode as SSI sees it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SsiMode {
    /// Median frequency in Hz.
    pub frequency_hz: f64,
    /// Median damping ratio.
    pub damping_ratio: f64,
    /// Standard deviation of the frequency estimate in Hz: the first-order (covariance)
    /// value and the spread over the orders combined, `sqrt(cov^2 + spread^2)`.
    pub frequency_std_hz: f64,
    /// Standard deviation of the damping ratio, combined the same way.
    pub damping_std: f64,
    /// Standard deviation of the cluster's frequencies over the orders, Hz.
    pub frequency_spread_hz: f64,
    /// Standard deviation of the cluster's damping ratios over the orders.
    pub damping_spread: f64,
    /// First-order standard deviations of the pole at the median (`None` when the
    /// record was too short for blocks or the propagation failed).
    pub covariance: Option<PoleUncertainty>,
    /// Number of stable poles in the cluster.
    pub poles: usize,
    /// Number of model orders solved.
    pub orders: usize,
    /// Lowest model order in the cluster.
    pub first_order: usize,
    /// Order of the pole at the median (its shape and uncertainty are reported).
    pub representative_order: usize,
    /// Modal phase collinearity of the shape.
    pub mpc: f64,
    /// Shape of the pole at the median frequency (unit length, largest component real
    /// positive), in the units of the channels (any normalisation undone).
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
    /// Sample rate the Hankel matrix was computed at, Hz.
    pub sample_rate_hz: f64,
    /// Blocks of the record the covariance was estimated from (0: none).
    pub uncertainty_blocks: usize,
}

/// The factorisation shared by every model order: `H = U S V^T` with all left singular
/// vectors `U` and values `S` (the first-order uncertainty needs the whole complement of
/// `U_n`) but only the leading right singular vectors `V` (nothing needs the others:
/// `V_perp S_perp = H^T U_perp`).
pub(crate) struct Subspace {
    /// All left singular vectors, by decreasing singular value.
    pub(crate) u: Mat<f64>,
    /// The leading right singular vectors (at least the highest model order's).
    pub(crate) v: Mat<f64>,
    /// All singular values, decreasing.
    pub(crate) s: Vec<f64>,
    pub(crate) channels: usize,
    /// The Hankel matrix itself.
    pub(crate) hankel: Mat<f64>,
}

impl Subspace {
    /// The factorisation of `hankel` from the eigen-decomposition of its Gram matrix
    /// `H H^T = U S^2 U^T` (symmetric: about a third of the work of the full SVD of the
    /// square Hankel matrix), with the first `keep` right vectors `v_j = H^T u_j / s_j`.
    /// Squaring costs relative accuracy only in singular values below about `1e-8 s_1`,
    /// deep in the noise; `tests::gram_subspace_reproduces_the_full_svd` checks the poles and
    /// their uncertainty against the full SVD.
    pub(crate) fn from_gram(hankel: Mat<f64>, channels: usize, keep: usize) -> Result<Self> {
        let size = hankel.nrows();
        let gram = Self::gram_lower(hankel.as_ref());
        let evd = gram.self_adjoint_eigen(faer::Side::Lower).map_err(|e| {
            Error::analysis(format!(
                "SSI: eigen-decomposition of the Hankel Gram matrix failed: {e:?}"
            ))
        })?;
        let values = evd.S().column_vector();
        let vectors = evd.U();
        // Ascending eigenvalues: reverse to decreasing singular values.
        let s: Vec<f64> = (0..size)
            .map(|k| values[size - 1 - k].max(0.0).sqrt())
            .collect();
        let u = Mat::<f64>::from_fn(size, size, |r, c| vectors[(r, size - 1 - c)]);
        let keep = keep.min(size);
        let hv = hankel.transpose() * u.subcols(0, keep);
        let v = Mat::<f64>::from_fn(
            size,
            keep,
            |r, c| {
                if s[c] > 0.0 { hv[(r, c)] / s[c] } else { 0.0 }
            },
        );
        Ok(Self {
            u,
            v,
            s,
            channels,
            hankel,
        })
    }

    /// The lower triangle (diagonal included) of `H H^T`, all the symmetric eigen-solver
    /// reads (`Side::Lower`); the strict upper triangle is left zero. Half the products of
    /// the full `H H^T`, with the same entries bit for bit (faer forms each block of the
    /// triangle with the same kernel and order of summation; `tests::gram_lower_is_the_full_products_lower_triangle`).
    fn gram_lower(hankel: faer::MatRef<'_, f64>) -> Mat<f64> {
        use faer::linalg::matmul::triangular::{BlockStructure, matmul};
        let size = hankel.nrows();
        let mut gram = Mat::<f64>::zeros(size, size);
        matmul(
            gram.as_mut(),
            BlockStructure::TriangularLower,
            faer::Accum::Replace,
            hankel,
            BlockStructure::Rectangular,
            hankel.transpose(),
            BlockStructure::Rectangular,
            1.0,
            faer::get_global_parallelism(),
        );
        gram
    }

    /// The factorisation from the full SVD (the reference the Gram route is tested against).
    #[cfg(test)]
    pub(crate) fn from_full_svd(hankel: Mat<f64>, channels: usize) -> Self {
        let svd = hankel.thin_svd().unwrap();
        Self {
            u: svd.U().to_owned(),
            v: svd.V().to_owned(),
            s: svd.S().column_vector().iter().copied().collect(),
            channels,
            hankel,
        }
    }

    pub(crate) fn size(&self) -> usize {
        self.u.nrows()
    }

    /// `O = U_n S_n^{1/2}`.
    pub(crate) fn observability(&self, n: usize) -> Mat<f64> {
        let size = self.size();
        Mat::from_fn(size, n, |r, c| self.u[(r, c)] * self.s[c].max(0.0).sqrt())
    }
}

/// The state matrices of one order: `A` and `C` (the first block row of `O`).
pub(crate) struct OrderModel {
    pub(crate) a: Mat<f64>,
    pub(crate) c: Mat<f64>,
}

/// Continuous pole of a discrete eigenvalue at `fs`: (frequency Hz, damping ratio).
pub(crate) fn continuous(mu: Complex64, fs: f64) -> (Complex64, f64, f64) {
    let lambda = mu.ln() * fs;
    let wn = lambda.norm();
    (lambda, wn / std::f64::consts::TAU, -lambda.re / wn)
}

/// Runs SSI-cov on a Hankel estimate of signals sampled at `sample_rate_hz`, keeping poles in
/// `band_hz`. `channel_scales` are the factors the channels were divided by before the
/// Hankel matrix was formed (shapes are multiplied back); empty for none.
pub fn ssi_cov(
    estimate: &HankelEstimate,
    sample_rate_hz: f64,
    max_order: usize,
    band_hz: (f64, f64),
    channel_scales: &[f64],
    options: &SsiOptions,
) -> Result<SsiResult> {
    let h = &estimate.hankel;
    let (l, i) = (h.channels, h.block_rows);
    if i < 2 {
        return Err(Error::parameter(
            "ssi block rows",
            format!("need at least 2 block rows, have {i}"),
        ));
    }
    let size = l * i;
    let max_order = max_order.min(size - l).max(2);
    let hm = Mat::<f64>::from_fn(size, size, |r, c| h.get(r, c));
    let subspace = Subspace::from_gram(hm, l, max_order)?;
    Ok(ssi_from_subspace(
        estimate,
        &subspace,
        SsiRun {
            sample_rate_hz,
            max_order,
            band_hz,
            channel_scales,
        },
        options,
    ))
}

/// What [`ssi_from_subspace`] runs with besides the factorisation.
struct SsiRun<'a> {
    sample_rate_hz: f64,
    max_order: usize,
    band_hz: (f64, f64),
    channel_scales: &'a [f64],
}

/// Steps 2-6 of the module docs on a factorised Hankel matrix.
fn ssi_from_subspace(
    estimate: &HankelEstimate,
    subspace: &Subspace,
    run: SsiRun<'_>,
    options: &SsiOptions,
) -> SsiResult {
    let SsiRun {
        sample_rate_hz,
        max_order,
        band_hz,
        channel_scales,
    } = run;
    let i = estimate.hankel.block_rows;
    let models = order_models(subspace, max_order);
    let mut orders = Vec::new();
    let mut poles: Vec<Pole> = Vec::new();
    let mut previous: Vec<Pole> = Vec::new();
    for (n, model) in &models {
        orders.push(*n);
        let current = order_poles(*n, model, sample_rate_hz, band_hz, &previous, options);
        poles.extend(current.iter().cloned());
        previous = current;
    }
    let clusters = cluster(&poles, orders.len(), options);
    let uncertainty_blocks = if options.uncertainty_blocks > 0 {
        estimate.blocks.len()
    } else {
        0
    };
    let mut work = (uncertainty_blocks >= 2).then(|| UncertaintyWork::new(subspace, max_order));
    let mut modes: Vec<SsiMode> = clusters
        .into_iter()
        .map(|members| {
            let mut m = summarise(&poles, &members, orders.len());
            if let Some(work) = work.as_mut() {
                let rep = &poles[median_member(&poles, &members)];
                m.covariance =
                    models
                        .iter()
                        .find(|(n, _)| *n == rep.order)
                        .and_then(|(n, model)| {
                            pole_uncertainty(
                                subspace,
                                *n,
                                model,
                                rep.eigen_index,
                                estimate,
                                sample_rate_hz,
                                work,
                            )
                        });
            }
            if let Some(c) = &m.covariance {
                m.frequency_std_hz = c.frequency_std_hz.hypot(m.frequency_spread_hz);
                m.damping_std = c.damping_std.hypot(m.damping_spread);
            }
            m.shape = rescale(&m.shape, channel_scales);
            m.mpc = mpc(&m.shape);
            m
        })
        .collect();
    modes.sort_by(|a, b| a.frequency_hz.total_cmp(&b.frequency_hz));
    for p in &mut poles {
        p.shape = rescale(&p.shape, channel_scales);
    }
    SsiResult {
        block_rows: i,
        orders,
        poles,
        modes,
        sample_rate_hz,
        uncertainty_blocks,
    }
}

/// Multiplies each component by its channel's scale and renormalises.
fn rescale(shape: &[Complex64], scales: &[f64]) -> Vec<Complex64> {
    if scales.len() != shape.len() {
        return shape.to_vec();
    }
    let v: Vec<Complex64> = shape.iter().zip(scales).map(|(z, s)| z * s).collect();
    let norm = v.iter().map(|z| z.norm_sqr()).sum::<f64>().sqrt();
    if norm > 0.0 {
        normalise_phase(&v.iter().map(|z| z / norm).collect::<Vec<_>>())
    } else {
        v
    }
}

/// `A` and `C` for orders `2, 4, .., max_order` from one QR of the highest order's `O_up`.
pub(crate) fn order_models(subspace: &Subspace, max_order: usize) -> Vec<(usize, OrderModel)> {
    let (size, l) = (subspace.size(), subspace.channels);
    let obs = subspace.observability(max_order);
    let up = obs.subrows(0, size - l).to_owned();
    let down = obs.subrows(l, size - l).to_owned();
    let qr = up.qr();
    let q = qr.compute_thin_Q();
    let r = qr.thin_R().to_owned();
    let qtd = q.transpose() * &down;
    // R row-major and Q^T O_down row-major, so that the back substitution below runs along
    // rows: for each row of `A`, the same subtractions in the same order as one column at a
    // time would make them (identical results), but across all columns at once.
    let m = r.ncols();
    let r_rows: Vec<f64> = (0..m * m).map(|x| r[(x / m, x % m)]).collect();
    let qtd_rows: Vec<f64> = (0..m * m).map(|x| qtd[(x / m, x % m)]).collect();
    let mut a_rows = vec![0.0; m * m];
    let mut out = Vec::new();
    for n in (2..=max_order).step_by(2) {
        // Solve R_n A = (Q^T O_down)_n by back substitution, `A` row-major (`n` wide).
        let a_rows = &mut a_rows[..n * n];
        for row in (0..n).rev() {
            let (upper, lower) = a_rows.split_at_mut((row + 1) * n);
            let v = &mut upper[row * n..];
            v.copy_from_slice(&qtd_rows[row * m..row * m + n]);
            for k in row + 1..n {
                let rk = r_rows[row * m + k];
                let a_k = &lower[(k - row - 1) * n..(k - row) * n];
                for (x, y) in v.iter_mut().zip(a_k) {
                    *x -= rk * y;
                }
            }
            let d = r_rows[row * m + row];
            for x in v.iter_mut() {
                *x = if d != 0.0 { *x / d } else { 0.0 };
            }
        }
        let a = Mat::<f64>::from_fn(n, n, |row, col| a_rows[row * n + col]);
        let c = Mat::<f64>::from_fn(l, n, |row, col| obs[(row, col)]);
        out.push((n, OrderModel { a, c }));
    }
    out
}

/// The poles of one order in the band, classified against the previous order's.
fn order_poles(
    n: usize,
    model: &OrderModel,
    fs: f64,
    band_hz: (f64, f64),
    previous: &[Pole],
    options: &SsiOptions,
) -> Vec<Pole> {
    // Eigenvalues of every pole, eigenvectors only of those in the band (most are not).
    // The shapes C x = (C Q) y from the Hessenberg form's eigenvectors y (H = Q^T A Q).
    let Ok((eig, cq)) = RealEigen::new(model.a.as_ref())
        .and_then(|eig| eig.rows_times_q(model.c.as_ref()).map(|cq| (eig, cq)))
    else {
        return Vec::new();
    };
    let l = model.c.nrows();
    let mut current = Vec::new();
    for (k, &mu) in eig.values().iter().enumerate() {
        if mu.im <= 0.0 || mu.norm() == 0.0 || !mu.re.is_finite() {
            continue;
        }
        let (_, f, zeta) = continuous(mu, fs);
        if !(f >= band_hz.0 && f <= band_hz.1) {
            continue;
        }
        let Ok(y) = eig.hessenberg_right_vector(k) else {
            continue;
        };
        let shape: Vec<Complex64> = (0..l)
            .map(|row| (0..n).map(|c| y[c] * cq[(row, c)]).sum())
            .collect();
        let norm = shape.iter().map(|z| z.norm_sqr()).sum::<f64>().sqrt();
        let shape = if norm > 0.0 {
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
                let dz = (p.damping_ratio - zeta).abs();
                let m = mac(&p.shape, &shape);
                if df < options.stable_frequency
                    && dz < options.stable_damping * zeta.abs() + options.stable_damping_abs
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
            eigen_index: k,
        });
    }
    current
}

/// Clusters of stable poles (indices into `poles`), at most one pole per order each; see
/// step 5 of the module docs.
fn cluster(poles: &[Pole], orders: usize, options: &SsiOptions) -> Vec<Vec<usize>> {
    let tol = options.cluster_frequency;
    let mut clusters: Vec<Vec<usize>> = Vec::new();
    let mut centre: Vec<f64> = Vec::new();
    let mut by_order: Vec<usize> = (0..poles.len())
        .filter(|&p| poles[p].status == PoleStatus::Stable)
        .collect();
    by_order.sort_by_key(|&p| poles[p].order);
    let mut start = 0;
    while start < by_order.len() {
        let order = poles[by_order[start]].order;
        let end = by_order[start..]
            .iter()
            .position(|&p| poles[p].order != order)
            .map_or(by_order.len(), |e| start + e);
        let these = &by_order[start..end];
        // Closest (pole, cluster) pairs first.
        let mut pairs: Vec<(f64, usize, usize)> = Vec::new();
        for (pi, &p) in these.iter().enumerate() {
            for (ci, c) in centre.iter().enumerate() {
                let d = (poles[p].frequency_hz - c).abs() / c;
                if d <= tol {
                    pairs.push((d, pi, ci));
                }
            }
        }
        pairs.sort_by(|a, b| a.0.total_cmp(&b.0));
        let mut pole_done = vec![false; these.len()];
        let mut cluster_done = vec![false; clusters.len()];
        for (_, pi, ci) in pairs {
            if pole_done[pi] || cluster_done[ci] {
                continue;
            }
            pole_done[pi] = true;
            cluster_done[ci] = true;
            clusters[ci].push(these[pi]);
            centre[ci] = median(
                &clusters[ci]
                    .iter()
                    .map(|&q| poles[q].frequency_hz)
                    .collect::<Vec<_>>(),
            );
        }
        for (pi, &p) in these.iter().enumerate() {
            if !pole_done[pi] {
                clusters.push(vec![p]);
                centre.push(poles[p].frequency_hz);
            }
        }
        start = end;
    }
    // Join pieces of one mode: within the tolerance and never at the same order.
    let mut joined = true;
    while joined {
        joined = false;
        'outer: for a in 0..clusters.len() {
            for b in a + 1..clusters.len() {
                let (ca, cb) = (centre[a], centre[b]);
                if (ca - cb).abs() / ca.min(cb) > tol {
                    continue;
                }
                let overlap = clusters[a].iter().any(|&p| {
                    clusters[b]
                        .iter()
                        .any(|&q| poles[p].order == poles[q].order)
                });
                if !overlap {
                    let moved = clusters.remove(b);
                    centre.remove(b);
                    clusters[a].extend(moved);
                    centre[a] = median(
                        &clusters[a]
                            .iter()
                            .map(|&q| poles[q].frequency_hz)
                            .collect::<Vec<_>>(),
                    );
                    joined = true;
                    break 'outer;
                }
            }
        }
    }
    let min_poles = ((options.cluster_min_fraction * orders as f64).ceil() as usize).max(3);
    clusters.retain(|c| c.len() >= min_poles);
    clusters
}

/// Index (into `poles`) of the member at the median frequency: the middle one by frequency
/// (ties by order), the lower middle of an even count. Not "the member nearest the median":
/// with an even count the two middle members are equally near it, and rounding at 1e-15
/// would decide which shape and uncertainty are reported.
fn median_member(poles: &[Pole], members: &[usize]) -> usize {
    let mut sorted = members.to_vec();
    sorted.sort_by(|&a, &b| {
        poles[a]
            .frequency_hz
            .total_cmp(&poles[b].frequency_hz)
            .then(poles[a].order.cmp(&poles[b].order))
    });
    sorted[(sorted.len().max(1) - 1) / 2]
}

/// Medians, spreads and the representative shape of a cluster.
fn summarise(poles: &[Pole], members: &[usize], orders: usize) -> SsiMode {
    let f: Vec<f64> = members.iter().map(|&p| poles[p].frequency_hz).collect();
    let z: Vec<f64> = members.iter().map(|&p| poles[p].damping_ratio).collect();
    let fm = median(&f);
    let rep = &poles[median_member(poles, members)];
    let (fs, zs) = (std_dev(&f), std_dev(&z));
    SsiMode {
        frequency_hz: fm,
        damping_ratio: median(&z),
        frequency_std_hz: fs,
        damping_std: zs,
        frequency_spread_hz: fs,
        damping_spread: zs,
        covariance: None,
        poles: members.len(),
        orders,
        first_order: members.iter().map(|&p| poles[p].order).min().unwrap_or(0),
        representative_order: rep.order,
        mpc: mpc(&rep.shape),
        shape: rep.shape.clone(),
    }
}

pub(crate) fn median(v: &[f64]) -> f64 {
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
    if v.len() < 2 {
        return 0.0;
    }
    let m = v.iter().sum::<f64>() / n;
    (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1.0)).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::signal::block_hankel;
    use std::f64::consts::PI;

    /// The triangular Gram product against the full product (bit for bit: the poles and
    /// their uncertainty must not move) and against plain sums, for square Hankel sizes of
    /// 2..16 channels and up to 60 block rows and a non-square matrix.
    #[test]
    fn gram_lower_is_the_full_products_lower_triangle() {
        let mut rng = crate::synth::prng::Xoshiro256PlusPlus::seed_from_u64(7);
        let shapes = [(2, 3), (3, 20), (4, 60), (5, 37), (16, 20), (7, 41), (4, 1)]
            .map(|(l, i)| (l * i, l * i))
            .into_iter()
            .chain([(97, 300)]);
        for (rows, cols) in shapes {
            let h = Mat::<f64>::from_fn(rows, cols, |_, _| rng.standard_normal());
            let full = &h * h.transpose();
            let low = Subspace::gram_lower(h.as_ref());
            for c in 0..rows {
                for r in 0..rows {
                    if r >= c {
                        assert_eq!(
                            low[(r, c)].to_bits(),
                            full[(r, c)].to_bits(),
                            "{rows} x {cols}: entry ({r}, {c})"
                        );
                        let plain: f64 = (0..cols).map(|k| h[(r, k)] * h[(c, k)]).sum();
                        let scale: f64 = (0..cols).map(|k| (h[(r, k)] * h[(c, k)]).abs()).sum();
                        assert!((low[(r, c)] - plain).abs() <= 1e-13 * scale.max(1e-300));
                    } else {
                        assert_eq!(low[(r, c)], 0.0);
                    }
                }
            }
        }
    }

    fn decay(
        fs: f64,
        seconds: f64,
        modes: &[(f64, f64, [f64; 3])],
        noise: f64,
        seed: u64,
    ) -> Vec<Vec<f64>> {
        let n = (seconds * fs) as usize;
        let e = crate::signal::welch::tests::gaussian_noise(3 * n, noise, seed);
        (0..3)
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
                            + e[c * n + k]
                    })
                    .collect()
            })
            .collect()
    }

    /// Free decays: the windowed Hankel matrix of a free decay has the decay's poles.
    #[test]
    fn finds_two_modes_of_a_noisy_free_decay() {
        let fs = 32.0;
        let modes: [(f64, f64, [f64; 3]); 2] =
            [(1.6, 0.02, [1.0, 0.5, -0.3]), (4.0, 0.01, [0.4, -1.0, 0.8])];
        let chans = decay(fs, 60.0, &modes, 0.01, 9);
        let refs: Vec<&[f64]> = chans.iter().map(|c| c.as_slice()).collect();
        let est = block_hankel(&refs, 20, 8).unwrap();
        let res = ssi_cov(&est, fs, 30, (0.5, 12.0), &[], &SsiOptions::default()).unwrap();
        assert_eq!(res.modes.len(), 2, "{:?}", res.modes);
        for (m, (f, z, s)) in res.modes.iter().zip(&modes) {
            assert!((m.frequency_hz / f - 1.0).abs() < 0.002, "{m:?}");
            assert!((m.damping_ratio / z - 1.0).abs() < 0.05, "{m:?}");
            let want: Vec<Complex64> = s.iter().map(|v| Complex64::new(*v, 0.0)).collect();
            assert!(mac(&m.shape, &want) > 0.99);
            assert!(m.mpc > 0.99);
            assert!(m.frequency_std_hz > 0.0 && m.covariance.is_some());
        }
        assert!(res.poles.iter().any(|p| p.status == PoleStatus::Stable));
    }

    /// The Gram-matrix factorisation against the full SVD of the same Hankel matrix: the
    /// same clusters, frequencies, damping ratios and first-order standard deviations.
    #[test]
    fn gram_subspace_reproduces_the_full_svd() {
        let fs = 32.0;
        let modes: [(f64, f64, [f64; 3]); 3] = [
            (1.6, 0.02, [1.0, 0.5, -0.3]),
            (2.2, 0.015, [0.2, 1.0, 0.6]),
            (4.0, 0.01, [0.4, -1.0, 0.8]),
        ];
        let chans = decay(fs, 60.0, &modes, 0.05, 21);
        let refs: Vec<&[f64]> = chans.iter().map(|c| c.as_slice()).collect();
        let est = block_hankel(&refs, 40, 8).unwrap();
        let size = est.hankel.size();
        let hm = || Mat::<f64>::from_fn(size, size, |r, c| est.hankel.get(r, c));
        let run = || SsiRun {
            sample_rate_hz: fs,
            max_order: 40,
            band_hz: (0.5, 12.0),
            channel_scales: &[],
        };
        let options = SsiOptions::default();
        let gram = ssi_from_subspace(
            &est,
            &Subspace::from_gram(hm(), 3, 40).unwrap(),
            run(),
            &options,
        );
        let full = ssi_from_subspace(&est, &Subspace::from_full_svd(hm(), 3), run(), &options);
        assert_eq!(gram.modes.len(), full.modes.len());
        assert!(gram.modes.len() >= 3, "{:?}", gram.modes);
        let rel = |a: f64, b: f64| (a - b).abs() / b.abs().max(1e-300);
        let mut worst = [0.0_f64; 4];
        for (g, f) in gram.modes.iter().zip(&full.modes) {
            assert_eq!(g.poles, f.poles);
            let (gc, fc) = (
                g.covariance.as_ref().unwrap(),
                f.covariance.as_ref().unwrap(),
            );
            for (w, d) in worst.iter_mut().zip([
                rel(g.frequency_hz, f.frequency_hz),
                rel(g.damping_ratio, f.damping_ratio),
                rel(gc.frequency_std_hz, fc.frequency_std_hz),
                rel(gc.damping_std, fc.damping_std),
            ]) {
                *w = w.max(d);
            }
        }
        println!("worst relative differences (f, zeta, std f, std zeta): {worst:?}");
        assert!(worst[0] < 1e-9 && worst[1] < 1e-7, "{worst:?}");
        assert!(worst[2] < 1e-6 && worst[3] < 1e-6, "{worst:?}");
    }

    /// Two modes 1.5 % apart with the same shape: one cluster per mode, never merged.
    #[test]
    fn two_close_modes_with_one_shape_stay_two_clusters() {
        let fs = 32.0;
        let s = [1.0, -1.0, 1.0];
        let modes: [(f64, f64, [f64; 3]); 2] = [(4.0, 0.005, s), (4.06, 0.006, s)];
        let chans = decay(fs, 90.0, &modes, 0.002, 5);
        let refs: Vec<&[f64]> = chans.iter().map(|c| c.as_slice()).collect();
        let est = block_hankel(&refs, 30, 8).unwrap();
        let res = ssi_cov(&est, fs, 30, (0.5, 12.0), &[], &SsiOptions::default()).unwrap();
        let near: Vec<&SsiMode> = res
            .modes
            .iter()
            .filter(|m| (m.frequency_hz - 4.03).abs() < 0.2)
            .collect();
        assert_eq!(near.len(), 2, "{:?}", res.modes);
        assert!((near[0].frequency_hz / 4.0 - 1.0).abs() < 0.002, "{near:?}");
        assert!(
            (near[1].frequency_hz / 4.06 - 1.0).abs() < 0.002,
            "{near:?}"
        );
    }
}
