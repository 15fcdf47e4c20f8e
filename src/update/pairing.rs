//! Pairing measured targets with model modes, redone at every evaluation of the objective so
//! that modes which swap order during the update stay with the right target.
//!
//! 1. Clusters: consecutive model modes whose frequencies differ by less than
//!    `degenerate_tolerance` (relative) form a cluster, the numerical image of a repeated
//!    eigenvalue (the `cos` / `sin` pairs of a cyclically symmetric wheel).
//! 2. Correlation: for a target with a shape, every mode gets the subspace MAC of the target
//!    against its whole cluster at the sensors the target has values for ([`super::mac`]);
//!    for an isolated mode this is the ordinary MAC.
//! 3. Cost of pairing target `t` with mode `j`: `eps^2 + (1 - MAC)^2` with the relative
//!    frequency error `eps = (f_j - f_t) / f_t` (a 10 % frequency error weighs as much as a MAC
//!    of 0.9). A pair is infeasible when the nodal diameters are both known and differ, when
//!    `|eps|` exceeds `max_frequency_error`, when the target has a shape and the MAC is
//!    below `min_mac`, or when the sensors cannot see the mode's cluster (visibility below
//!    `min_visibility`: an in-plane mode is no candidate for a target measured normal to the
//!    wheel, even when the target has no shape).
//! 4. Assignment: the one-to-one pairing of minimum total cost by the Hungarian method
//!    ([`super::assignment`]), with one "unpaired" option per target that costs more than any
//!    feasible pair, so that every target is paired whenever a feasible pairing exists.
//!
//! Within a cluster the shapes cannot choose (the subspace MAC is the same for every member),
//! so the frequencies do: two targets paired with a two-mode cluster get its modes in
//! frequency order.

use serde::Serialize;

use crate::error::{Error, Result};

use super::assignment::assign_min_cost;
use super::mac::{mac, subspace_fit};
use super::targets::Target;

/// Options of [`pair_modes`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PairingOptions {
    /// Relative frequency spacing below which neighbouring model modes form a cluster.
    pub degenerate_tolerance: f64,
    /// Largest relative frequency error of an acceptable pair.
    pub max_frequency_error: f64,
    /// Smallest MAC of an acceptable pair (targets with shapes).
    pub min_mac: f64,
    /// Whether known nodal diameters must agree.
    pub use_nodal_diameter: bool,
    /// Smallest visibility of a mode's cluster at the sensors (see
    /// [`super::evaluate::ModalState::visibility`]); 0 disables the check.
    pub min_visibility: f64,
}

impl Default for PairingOptions {
    fn default() -> Self {
        Self {
            degenerate_tolerance: 0.01,
            max_frequency_error: 0.5,
            min_mac: 0.2,
            use_nodal_diameter: true,
            min_visibility: 0.05,
        }
    }
}

impl PairingOptions {
    /// Checks the ranges; the error names `pairing.<field>`.
    pub fn validate(&self) -> Result<()> {
        if !(0.0..0.5).contains(&self.degenerate_tolerance) {
            return Err(Error::parameter(
                "pairing.degenerate_tolerance",
                format!("must be in [0, 0.5), got {}", self.degenerate_tolerance),
            ));
        }
        if !(self.max_frequency_error > 0.0 && self.max_frequency_error <= 10.0) {
            return Err(Error::parameter(
                "pairing.max_frequency_error",
                format!("must be in (0, 10], got {}", self.max_frequency_error),
            ));
        }
        if !(0.0..=1.0).contains(&self.min_mac) {
            return Err(Error::parameter(
                "pairing.min_mac",
                format!("must be in [0, 1], got {}", self.min_mac),
            ));
        }
        if !(0.0..=1.0).contains(&self.min_visibility) {
            return Err(Error::parameter(
                "pairing.min_visibility",
                format!("must be in [0, 1], got {}", self.min_visibility),
            ));
        }
        Ok(())
    }
}

/// The model modes as pairing sees them.
#[derive(Debug, Clone, Copy)]
pub struct ModelModes<'a> {
    /// Natural frequencies, Hz, ascending.
    pub frequencies_hz: &'a [f64],
    /// Sensor values of each mode (`[mode][sensor]`).
    pub sensor_shapes: &'a [Vec<f64>],
    /// Nodal diameters of each mode, where the model is cyclic.
    pub nodal_diameters: &'a [Option<usize>],
    /// Visibility of each mode at the sensors (empty: not checked).
    pub visibility: &'a [f64],
}

/// One paired target.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Pair {
    /// Model mode index.
    pub mode: usize,
    /// The mode's cluster (itself alone if isolated).
    pub cluster: Vec<usize>,
    /// The MAC used: subspace MAC against the cluster (NaN without a shape).
    pub mac: f64,
    /// Ordinary MAC against the mode alone (NaN without a shape).
    pub single_mac: f64,
    /// `(f_model - f_target) / f_target`.
    pub frequency_error: f64,
}

/// The result of a pairing.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Pairing {
    /// For each target, its pair or `None` (unpaired).
    pub pairs: Vec<Option<Pair>>,
    /// The clusters of model modes (each sorted, covering every mode).
    pub clusters: Vec<Vec<usize>>,
    /// Ordinary MAC of every target against every mode, `[target][mode]` (NaN where the target
    /// has no shape).
    pub mac_matrix: Vec<Vec<f64>>,
}

impl Pairing {
    /// Indices of the unpaired targets.
    pub fn unpaired(&self) -> Vec<usize> {
        self.pairs
            .iter()
            .enumerate()
            .filter(|(_, p)| p.is_none())
            .map(|(i, _)| i)
            .collect()
    }
}

/// Groups modes (frequencies ascending) into clusters of near-equal frequency.
pub fn clusters(frequencies_hz: &[f64], tolerance: f64) -> Vec<Vec<usize>> {
    let mut out: Vec<Vec<usize>> = Vec::new();
    for (j, &f) in frequencies_hz.iter().enumerate() {
        match out.last_mut() {
            Some(c) => {
                let prev = frequencies_hz[*c.last().unwrap_or(&j)];
                if (f - prev).abs() <= tolerance * prev.abs().max(f64::MIN_POSITIVE) {
                    c.push(j);
                } else {
                    out.push(vec![j]);
                }
            }
            None => out.push(vec![j]),
        }
    }
    out
}

/// The masked target shape and the matching masked columns of `shapes`.
pub(crate) fn masked(shape: &[Option<f64>], values: &[f64]) -> Vec<f64> {
    shape
        .iter()
        .zip(values)
        .filter_map(|(s, v)| s.map(|_| *v))
        .collect()
}

/// The known components of a target shape.
pub(crate) fn known(shape: &[Option<f64>]) -> Vec<f64> {
    shape.iter().filter_map(|s| *s).collect()
}

/// The clusters of near-equal modes, each mode's cluster and whether its cluster is visible
/// at the sensors.
struct Clusters {
    groups: Vec<Vec<usize>>,
    cluster_of: Vec<usize>,
    visible: Vec<bool>,
}

fn cluster_modes(modes: &ModelModes<'_>, options: &PairingOptions) -> Clusters {
    let n_modes = modes.frequencies_hz.len();
    let groups = clusters(modes.frequencies_hz, options.degenerate_tolerance);
    let mut cluster_of = vec![0; n_modes];
    let mut visible = vec![true; n_modes];
    for (c, g) in groups.iter().enumerate() {
        let v = g
            .iter()
            .map(|&j| modes.visibility.get(j).copied().unwrap_or(1.0))
            .fold(0.0_f64, f64::max);
        for &j in g {
            cluster_of[j] = c;
            visible[j] = v >= options.min_visibility;
        }
    }
    Clusters {
        groups,
        cluster_of,
        visible,
    }
}

/// Ordinary MAC of every target against every mode, and the subspace MAC against each mode's
/// cluster, `[target][mode]` (NaN where the target has no shape).
fn mac_matrices(
    targets: &[Target],
    modes: &ModelModes<'_>,
    groups: &[Vec<usize>],
) -> (Vec<Vec<f64>>, Vec<Vec<f64>>) {
    let n_modes = modes.frequencies_hz.len();
    let mut mac_matrix = vec![vec![f64::NAN; n_modes]; targets.len()];
    let mut subspace = vec![vec![f64::NAN; n_modes]; targets.len()];
    for (t, target) in targets.iter().enumerate() {
        if !target.has_shape() {
            continue;
        }
        let Some(shape) = &target.shape else { continue };
        let tv = known(shape);
        let cols: Vec<Vec<f64>> = modes
            .sensor_shapes
            .iter()
            .map(|s| masked(shape, s))
            .collect();
        for j in 0..n_modes {
            mac_matrix[t][j] = mac(&tv, &cols[j]);
        }
        for g in groups {
            let basis: Vec<&[f64]> = g.iter().map(|&j| cols[j].as_slice()).collect();
            let m = if g.len() == 1 {
                mac_matrix[t][g[0]]
            } else {
                subspace_fit(&tv, &basis).mac
            };
            for &j in g {
                subspace[t][j] = m;
            }
        }
    }
    (mac_matrix, subspace)
}

/// The assignment's cost matrix (`n_t` rows; `n_modes` real columns, then `n_t` "unpaired"
/// columns, row-major) and which target-mode pairs are feasible.
fn pairing_costs(
    targets: &[Target],
    modes: &ModelModes<'_>,
    options: &PairingOptions,
    subspace: &[Vec<f64>],
    visible: &[bool],
) -> (Vec<f64>, Vec<Vec<bool>>) {
    let n_modes = modes.frequencies_hz.len();
    let n_t = targets.len();
    let unpaired_cost = options.max_frequency_error.powi(2) + 2.0;
    let infeasible = 10.0 * unpaired_cost;
    let cols = n_modes + n_t;
    let mut cost = vec![infeasible; n_t * cols];
    let mut feasible = vec![vec![false; n_modes]; n_t];
    for (t, target) in targets.iter().enumerate() {
        for j in 0..n_modes {
            let eps = (modes.frequencies_hz[j] - target.frequency_hz) / target.frequency_hz;
            let nd_ok = !options.use_nodal_diameter
                || match (target.nodal_diameter, modes.nodal_diameters[j]) {
                    (Some(a), Some(b)) => a == b,
                    _ => true,
                };
            let shaped = target.has_shape();
            let m = subspace[t][j];
            let mac_ok = !shaped || m >= options.min_mac;
            if nd_ok && mac_ok && visible[j] && eps.abs() <= options.max_frequency_error {
                feasible[t][j] = true;
                let shape_cost = if shaped { (1.0 - m).powi(2) } else { 0.0 };
                cost[t * cols + j] = eps * eps + shape_cost;
            }
        }
        for k in 0..n_t {
            cost[t * cols + n_modes + k] = unpaired_cost;
        }
    }
    (cost, feasible)
}

/// Within each cluster, hands out the paired modes in target-frequency order (the assignment
/// is indifferent between equal-cost permutations only up to rounding).
fn order_within_clusters(
    pairs: &mut [Option<Pair>],
    targets: &[Target],
    modes: &ModelModes<'_>,
    clusters: &Clusters,
    mac_matrix: &[Vec<f64>],
) {
    let cluster_of = &clusters.cluster_of;
    for g in &clusters.groups {
        let mut members: Vec<usize> = (0..targets.len())
            .filter(|&t| {
                pairs[t]
                    .as_ref()
                    .is_some_and(|p| cluster_of[p.mode] == cluster_of[g[0]])
            })
            .collect();
        if members.len() < 2 {
            continue;
        }
        let mut assigned: Vec<usize> = members
            .iter()
            .filter_map(|&t| pairs[t].as_ref().map(|p| p.mode))
            .collect();
        assigned.sort_unstable();
        members.sort_by(|&a, &b| targets[a].frequency_hz.total_cmp(&targets[b].frequency_hz));
        for (&t, &j) in members.iter().zip(&assigned) {
            if let Some(p) = pairs[t].as_mut() {
                p.mode = j;
                p.single_mac = mac_matrix[t][j];
                p.frequency_error =
                    (modes.frequencies_hz[j] - targets[t].frequency_hz) / targets[t].frequency_hz;
            }
        }
    }
}

/// Pairs `targets` with `modes` (see the module doc).
pub fn pair_modes(
    targets: &[Target],
    modes: &ModelModes<'_>,
    options: &PairingOptions,
) -> Result<Pairing> {
    let n_modes = modes.frequencies_hz.len();
    if modes.sensor_shapes.len() != n_modes
        || modes.nodal_diameters.len() != n_modes
        || !(modes.visibility.is_empty() || modes.visibility.len() == n_modes)
    {
        return Err(Error::parameter(
            "modes",
            "frequencies, sensor shapes, nodal diameters and visibilities must have one entry per mode",
        ));
    }
    let clusters = cluster_modes(modes, options);
    let (mac_matrix, subspace) = mac_matrices(targets, modes, &clusters.groups);
    let (cost, feasible) = pairing_costs(targets, modes, options, &subspace, &clusters.visible);
    let n_t = targets.len();
    let assignment = assign_min_cost(&cost, n_t, n_modes + n_t)?;
    let mut pairs: Vec<Option<Pair>> = assignment
        .iter()
        .enumerate()
        .map(|(t, &j)| {
            if j >= n_modes || !feasible[t][j] {
                return None;
            }
            Some(Pair {
                mode: j,
                cluster: clusters.groups[clusters.cluster_of[j]].clone(),
                mac: subspace[t][j],
                single_mac: mac_matrix[t][j],
                frequency_error: (modes.frequencies_hz[j] - targets[t].frequency_hz)
                    / targets[t].frequency_hz,
            })
        })
        .collect();
    order_within_clusters(&mut pairs, targets, modes, &clusters, &mac_matrix);
    Ok(Pairing {
        pairs,
        clusters: clusters.groups,
        mac_matrix,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn target(f: f64, nd: Option<usize>, shape: Option<Vec<f64>>) -> Target {
        Target {
            label: format!("{f}"),
            frequency_hz: f,
            damping_ratio: None,
            nodal_diameter: nd,
            shape: shape.map(|s| s.into_iter().map(Some).collect()),
            frequency_weight: 1.0,
            mac_weight: 1.0,
            source: "test".into(),
        }
    }

    static NO_DIAMETERS: [Option<usize>; 4] = [None; 4];

    /// Model modes with no nodal diameters and no visibility check (at most 4 modes).
    fn without_cyclic_data<'a>(
        frequencies_hz: &'a [f64],
        sensor_shapes: &'a [Vec<f64>],
    ) -> ModelModes<'a> {
        ModelModes {
            frequencies_hz,
            sensor_shapes,
            nodal_diameters: &NO_DIAMETERS[..frequencies_hz.len()],
            visibility: &[],
        }
    }

    /// Values of `cos(n (theta - phase))` at sensors at the given angles (degrees).
    fn harmonic(n: f64, phase_deg: f64, angles: &[f64]) -> Vec<f64> {
        angles
            .iter()
            .map(|a| (n * (a - phase_deg).to_radians()).cos())
            .collect()
    }

    #[test]
    fn swapped_modes_stay_paired_by_shape() {
        let angles = [0.0, 72.0, 144.0, 216.0, 288.0];
        let bend = harmonic(1.0, 0.0, &angles);
        let saddle = harmonic(2.0, 0.0, &angles);
        let targets = vec![
            target(2.0, None, Some(bend.clone())),
            target(2.2, None, Some(saddle.clone())),
        ];
        // Before: bend 2.05, saddle 2.25. After a parameter change they swap order:
        // saddle 2.1 (mode 0), bend 2.15 (mode 1). Frequency alone would pair them wrongly.
        for (freqs, shapes, expect) in [
            (vec![2.05, 2.25], vec![bend.clone(), saddle.clone()], [0, 1]),
            (vec![2.10, 2.15], vec![saddle.clone(), bend.clone()], [1, 0]),
        ] {
            let p = pair_modes(
                &targets,
                &without_cyclic_data(&freqs, &shapes),
                &PairingOptions::default(),
            )
            .unwrap();
            let got: Vec<usize> = p.pairs.iter().map(|x| x.as_ref().unwrap().mode).collect();
            assert_eq!(got, expect);
            assert!(p.pairs.iter().all(|x| x.as_ref().unwrap().mac > 0.99));
        }
    }

    #[test]
    fn nodal_diameter_decides_without_shapes() {
        let targets = vec![target(4.0, Some(2), None), target(4.4, Some(1), None)];
        let freqs = [4.38, 4.41];
        let shapes = vec![vec![], vec![]];
        let p = pair_modes(
            &targets,
            &ModelModes {
                frequencies_hz: &freqs,
                sensor_shapes: &shapes,
                nodal_diameters: &[Some(1), Some(2)],
                visibility: &[0.7, 0.7],
            },
            &PairingOptions {
                degenerate_tolerance: 0.0,
                ..PairingOptions::default()
            },
        )
        .unwrap();
        assert_eq!(p.pairs[0].as_ref().unwrap().mode, 1);
        assert_eq!(p.pairs[1].as_ref().unwrap().mode, 0);
    }

    #[test]
    fn degenerate_pair_is_compared_as_a_subspace() {
        // Five sensors; the model's n = 2 pair comes out rotated by 30 degrees against the
        // measured orientation; each single MAC is poor, the subspace MAC is 1.
        let angles = [0.0, 72.0, 144.0, 216.0, 288.0];
        let t1 = harmonic(2.0, 0.0, &angles);
        let t2 = harmonic(2.0, 45.0, &angles);
        let targets = vec![
            target(4.0, Some(2), Some(t1)),
            target(4.35, Some(2), Some(t2)),
        ];
        let m1 = harmonic(2.0, 15.0, &angles);
        let m2 = harmonic(2.0, 60.0, &angles);
        let freqs = [4.5, 4.5000001];
        let shapes = vec![m1, m2];
        let p = pair_modes(
            &targets,
            &ModelModes {
                frequencies_hz: &freqs,
                sensor_shapes: &shapes,
                nodal_diameters: &[Some(2), Some(2)],
                visibility: &[0.7, 0.0],
            },
            &PairingOptions::default(),
        )
        .unwrap();
        assert_eq!(p.clusters, vec![vec![0, 1]]);
        let a = p.pairs[0].as_ref().unwrap();
        let b = p.pairs[1].as_ref().unwrap();
        assert_eq!(
            (a.mode, b.mode),
            (0, 1),
            "frequency order inside the cluster"
        );
        assert!(a.mac > 0.999 && b.mac > 0.999, "{} {}", a.mac, b.mac);
        assert!(a.single_mac < 0.8, "{}", a.single_mac);
    }

    #[test]
    fn unpaired_targets_are_reported() {
        let targets = vec![target(1.0, None, None), target(9.0, None, None)];
        let freqs = [1.05, 3.0];
        let shapes = vec![vec![], vec![]];
        let p = pair_modes(
            &targets,
            &without_cyclic_data(&freqs, &shapes),
            &PairingOptions {
                max_frequency_error: 0.3,
                ..PairingOptions::default()
            },
        )
        .unwrap();
        assert_eq!(p.pairs[0].as_ref().unwrap().mode, 0);
        assert_eq!(p.unpaired(), vec![1]);
        // Two targets competing for the only mode: the closer one gets it.
        let targets = vec![target(1.2, None, None), target(1.0, None, None)];
        let p = pair_modes(
            &targets,
            &without_cyclic_data(&freqs[..1], &shapes[..1]),
            &PairingOptions::default(),
        )
        .unwrap();
        assert_eq!(p.unpaired(), vec![0]);
    }

    #[test]
    fn clusters_group_near_equal_frequencies() {
        assert_eq!(
            clusters(&[1.0, 1.001, 2.0, 4.5, 4.5, 4.52], 0.002),
            vec![vec![0, 1], vec![2], vec![3, 4], vec![5]]
        );
        assert!(
            PairingOptions {
                min_mac: 2.0,
                ..PairingOptions::default()
            }
            .validate()
            .is_err()
        );
    }
}
