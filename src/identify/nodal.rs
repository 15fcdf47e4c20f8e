//! Nodal-diameter classification of a measured shape from the sensors' positions on the wheel.
//!
//! A wheel of cyclically repeated booms has modes whose out-of-plane motion around the rim
//! follows `a cos(n theta) + b sin(n theta)`: `n = 0` the umbrella (all booms together),
//! `n = 1` "half up, half down" (rocking about a diameter), `n = 2` the saddle, and so on
//! (the classification of the paper's section 5 and appendix C). For each candidate `n` the
//! measured complex shape (polarity corrected) is fitted in the least-squares sense with that
//! basis sampled at the sensor angles; the relative residual says how well `n` explains it.
//!
//! The sensors can only tell what their angles can: with 4 sensors 90 deg apart,
//! `cos(3 theta)` and `cos(theta)` take the same values at the sensors (spatial aliasing), so
//! `n = 1` and `n = 3` fit equally well; and a candidate whose basis has as many independent
//! columns as there are sensors fits anything and proves nothing. The reported nodal diameter
//! is the lowest `n` that fits (residual below the tolerance) *and* leaves at least one
//! degree of freedom to test; the other fitting `n` are listed as aliases. Sensors measuring
//! tangentially classify in-plane modes; `n = 0` there is torsion (rotation about the axis).

use realfft::num_complex::Complex64;
use serde::Serialize;

use crate::ingest::sensors::{SensorDirection, SensorLayout};

/// Options of the classification.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct NodalOptions {
    /// Highest nodal diameter tried (10 for a 20-boom wheel).
    pub max_n: usize,
    /// Largest relative residual `|d - fit| / |d|` for `n` to count as consistent.
    pub tolerance: f64,
}

impl Default for NodalOptions {
    fn default() -> Self {
        Self {
            max_n: 10,
            tolerance: 0.3,
        }
    }
}

/// Fit of one candidate `n`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct NodalFit {
    /// Nodal diameters.
    pub n: usize,
    /// Relative residual of the least-squares fit.
    pub residual: f64,
    /// Independent basis columns at the sensor angles (1 or 2).
    pub rank: usize,
    /// Whether the fit leaves degrees of freedom to test (rank < sensors).
    pub testable: bool,
    /// Fitted `(a, b)` of `a cos(n theta) + b sin(n theta)` (complex).
    #[serde(skip)]
    pub coefficients: (Complex64, Complex64),
}

/// The classification of one mode.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct NodalClassification {
    /// The lowest consistent, testable nodal diameter, if any.
    pub nodal_diameter: Option<usize>,
    /// Every consistent `n` (the nodal diameter and its aliases).
    pub consistent: Vec<usize>,
    /// The sensor direction used.
    pub direction: SensorDirection,
    /// Channels used, with their boom angles in degrees.
    pub sensors: Vec<(String, f64)>,
    /// A description for people ("saddle", "half up, half down", "torsion", ...).
    pub description: String,
    /// What the sensors cannot tell, if anything.
    pub note: Option<String>,
    /// All fits, `n = 0 ..= max_n`.
    pub fits: Vec<NodalFit>,
}

/// Classifies `shape` (one complex value per channel in `channels`) with `layout`.
/// Returns `None` when no channel of the shape has a sensor in the layout.
pub fn classify_nodal_diameter(
    channels: &[String],
    shape: &[Complex64],
    layout: &SensorLayout,
    options: &NodalOptions,
) -> Option<NodalClassification> {
    // Group by direction; use the direction carrying most of the shape's energy.
    let mut best: Option<(SensorDirection, f64)> = None;
    for dir in [
        SensorDirection::Normal,
        SensorDirection::Tangential,
        SensorDirection::Radial,
    ] {
        let e: f64 = channels
            .iter()
            .zip(shape)
            .filter(|(c, _)| layout.sensor_for(c).is_some_and(|s| s.direction == dir))
            .map(|(_, z)| z.norm_sqr())
            .sum();
        let count = channels
            .iter()
            .filter(|c| layout.sensor_for(c).is_some_and(|s| s.direction == dir))
            .count();
        if count > 0 && best.is_none_or(|(_, be)| e > be) {
            best = Some((dir, e));
        }
    }
    let (direction, _) = best?;
    let mut angles = Vec::new();
    let mut data = Vec::new();
    let mut sensors = Vec::new();
    for (c, z) in channels.iter().zip(shape) {
        if let Some(s) = layout.sensor_for(c).filter(|s| s.direction == direction) {
            angles.push(s.boom_angle_deg.to_radians());
            data.push(z * f64::from(s.polarity));
            sensors.push((c.clone(), s.boom_angle_deg));
        }
    }
    let m = data.len();
    let norm: f64 = data.iter().map(|z| z.norm_sqr()).sum::<f64>().sqrt();
    let fits: Vec<NodalFit> = (0..=options.max_n)
        .map(|n| fit(n, &angles, &data, norm))
        .collect();
    let consistent: Vec<usize> = fits
        .iter()
        .filter(|f| f.testable && f.residual <= options.tolerance)
        .map(|f| f.n)
        .collect();
    let nodal_diameter = consistent.first().copied();
    let angle_list = sensors
        .iter()
        .map(|(_, a)| format!("{a}"))
        .collect::<Vec<_>>()
        .join(", ");
    let note = if m < 2 {
        Some(format!(
            "{m} sensor in this direction cannot tell any nodal diameter"
        ))
    } else if norm == 0.0 {
        Some("the shape is zero at every sensor".to_string())
    } else if let Some(n) = nodal_diameter {
        let aliases: Vec<String> = consistent[1..].iter().map(|a| a.to_string()).collect();
        (!aliases.is_empty()).then(|| {
            format!(
                "{m} sensors at {angle_list} deg cannot tell n = {n} from n = {}",
                aliases.join(", ")
            )
        })
    } else if fits
        .iter()
        .all(|f| !f.testable || f.residual > options.tolerance)
    {
        let untestable: Vec<String> = fits
            .iter()
            .filter(|f| !f.testable)
            .map(|f| f.n.to_string())
            .collect();
        Some(if untestable.is_empty() {
            format!(
                "no n up to {} fits the shape within a residual of {}",
                options.max_n, options.tolerance
            )
        } else {
            format!(
                "no testable n fits; {m} sensors fit n = {} trivially and cannot tell",
                untestable.join(", ")
            )
        })
    } else {
        None
    };
    let description = describe(nodal_diameter, direction);
    Some(NodalClassification {
        nodal_diameter,
        consistent,
        direction,
        sensors,
        description,
        note,
        fits,
    })
}

impl NodalClassification {
    /// A boom angle (degrees) where a sensor would see the orientation of this mode's
    /// nodal-diameter pair that the layout cannot, or `None` when the layout sees both. The
    /// modes of a cyclic wheel with `n >= 1` nodal diameters come in pairs, `cos(n theta)` and
    /// `sin(n theta)` about some orientation; when `n theta` of every sensor is the same modulo
    /// 180 deg (four sensors 90 deg apart and `n = 2`), the two sampled patterns are one vector
    /// (rank 1 in [`NodalFit::rank`]) and a partner split off in frequency has this mode's
    /// sensor shape. A sensor `90 / n` deg from the first one sees the other pattern's antinode.
    pub fn unseen_orientation_deg(&self) -> Option<f64> {
        let n = self.nodal_diameter.filter(|&n| n >= 1)?;
        let fit = self.fits.iter().find(|f| f.n == n)?;
        let first = self.sensors.first()?.1;
        (fit.rank == 1).then(|| (first + 90.0 / n as f64).rem_euclid(360.0))
    }
}

fn describe(n: Option<usize>, direction: SensorDirection) -> String {
    match (direction, n) {
        (_, None) => "unknown".to_string(),
        (SensorDirection::Normal, Some(0)) => "umbrella (n = 0)".to_string(),
        (SensorDirection::Normal, Some(1)) => "half up, half down (n = 1)".to_string(),
        (SensorDirection::Normal, Some(2)) => "saddle (n = 2)".to_string(),
        (SensorDirection::Normal, Some(n)) => format!("{n} nodal diameters, out of plane"),
        (SensorDirection::Tangential, Some(0)) => {
            "torsion: rotation about the wheel axis (n = 0)".to_string()
        }
        (SensorDirection::Tangential, Some(n)) => format!("in plane, tangential, n = {n}"),
        (SensorDirection::Radial, Some(0)) => "in plane, breathing (n = 0)".to_string(),
        (SensorDirection::Radial, Some(n)) => format!("in plane, radial, n = {n}"),
    }
}

/// Least-squares fit of `data` with the `n`-th cyclic basis at `angles`.
fn fit(n: usize, angles: &[f64], data: &[Complex64], norm: f64) -> NodalFit {
    let m = data.len();
    let cols: Vec<Vec<f64>> = if n == 0 {
        vec![vec![1.0; m]]
    } else {
        vec![
            angles.iter().map(|t| (n as f64 * t).cos()).collect(),
            angles.iter().map(|t| (n as f64 * t).sin()).collect(),
        ]
    };
    // Gram-Schmidt on the (real) columns, dropping dependent ones.
    let mut basis: Vec<Vec<f64>> = Vec::new();
    let mut raw_index = Vec::new();
    for (ci, c) in cols.iter().enumerate() {
        let mut v = c.clone();
        for b in &basis {
            let d: f64 = v.iter().zip(b).map(|(x, y)| x * y).sum();
            v.iter_mut().zip(b).for_each(|(x, y)| *x -= d * y);
        }
        let len = v.iter().map(|x| x * x).sum::<f64>().sqrt();
        if len > 1e-8 * (m as f64).sqrt() {
            v.iter_mut().for_each(|x| *x /= len);
            basis.push(v);
            raw_index.push(ci);
        }
    }
    let rank = basis.len();
    let mut resid: Vec<Complex64> = data.to_vec();
    for b in &basis {
        let d: Complex64 = resid.iter().zip(b).map(|(x, y)| x * y).sum();
        resid.iter_mut().zip(b).for_each(|(x, y)| *x -= d * y);
    }
    let residual = if norm > 0.0 {
        resid.iter().map(|z| z.norm_sqr()).sum::<f64>().sqrt() / norm
    } else {
        1.0
    };
    // Coefficients in the raw basis (for drawing): solve the small normal equations.
    let coefficients = raw_coefficients(&cols, data);
    NodalFit {
        n,
        residual,
        rank,
        testable: rank < m,
        coefficients,
    }
}

fn raw_coefficients(cols: &[Vec<f64>], data: &[Complex64]) -> (Complex64, Complex64) {
    let zero = Complex64::new(0.0, 0.0);
    let dot = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(x, y)| x * y).sum::<f64>();
    let proj = |a: &[f64]| a.iter().zip(data).map(|(x, z)| z * *x).sum::<Complex64>();
    match cols {
        [c] => {
            let cc = dot(c, c);
            (if cc > 0.0 { proj(c) / cc } else { zero }, zero)
        }
        [c, s] => {
            let (a11, a12, a22) = (dot(c, c), dot(c, s), dot(s, s));
            let det = a11 * a22 - a12 * a12;
            let (p, q) = (proj(c), proj(s));
            if det.abs() > 1e-10 * (a11 * a22).max(1e-300) {
                ((p * a22 - q * a12) / det, (q * a11 - p * a12) / det)
            } else if a11 >= a22 && a11 > 0.0 {
                (p / a11, zero)
            } else if a22 > 0.0 {
                (zero, q / a22)
            } else {
                (zero, zero)
            }
        }
        _ => (zero, zero),
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::ingest::sensors::Sensor;

    pub(crate) fn layout(angles: &[f64], dir: SensorDirection) -> (SensorLayout, Vec<String>) {
        let names: Vec<String> = (1..=angles.len()).map(|i| format!("s{i}")).collect();
        let sensors = names
            .iter()
            .zip(angles)
            .map(|(c, a)| Sensor {
                channel: c.clone(),
                boom_angle_deg: *a,
                direction: dir,
                polarity: 1,
                unit: None,
            })
            .collect();
        (SensorLayout { sensors }, names)
    }

    pub(crate) fn pattern(n: usize, angles: &[f64], orient_deg: f64) -> Vec<Complex64> {
        angles
            .iter()
            .map(|a| Complex64::new((n as f64 * (a - orient_deg).to_radians()).cos(), 0.0))
            .collect()
    }

    #[test]
    fn a_layout_blind_to_one_orientation_names_where_to_look() {
        let classify = |angles: &[f64], n: usize, orient: f64| {
            let (l, names) = layout(angles, SensorDirection::Normal);
            classify_nodal_diameter(
                &names,
                &pattern(n, angles, orient),
                &l,
                &NodalOptions::default(),
            )
            .unwrap()
        };
        let quad = [0.0, 90.0, 180.0, 270.0];
        // n = 2 at 0/90/180/270: cos 2t = (1, -1, 1, -1), sin 2t = 0; look at 45 deg.
        let saddle = classify(&quad, 2, 20.0);
        assert_eq!(saddle.nodal_diameter, Some(2));
        assert_eq!(saddle.unseen_orientation_deg(), Some(45.0));
        // n = 1 is seen in both orientations by the same sensors.
        let rocking = classify(&quad, 1, 30.0);
        assert_eq!(rocking.nodal_diameter, Some(1));
        assert_eq!(rocking.unseen_orientation_deg(), None);
        // Three sensors 120 deg apart see both n = 1 orientations, and both n = 2 ones.
        let tri = [10.0, 130.0, 250.0];
        assert_eq!(classify(&tri, 1, 0.0).unseen_orientation_deg(), None);
        // Eight sensors 45 deg apart see both n = 2 orientations, one n = 4 orientation.
        let octo: Vec<f64> = (0..8).map(|k| 45.0 * f64::from(k)).collect();
        assert_eq!(classify(&octo, 2, 20.0).unseen_orientation_deg(), None);
        assert_eq!(classify(&octo, 4, 0.0).unseen_orientation_deg(), Some(22.5));
    }

    #[test]
    fn four_sensors_at_90_deg_classify_and_state_aliases() {
        let angles = [0.0, 90.0, 180.0, 270.0];
        let (l, names) = layout(&angles, SensorDirection::Normal);
        let o = NodalOptions::default();
        let one = classify_nodal_diameter(&names, &pattern(1, &angles, 30.0), &l, &o).unwrap();
        assert_eq!(one.nodal_diameter, Some(1));
        assert_eq!(one.consistent, vec![1, 3, 5, 7, 9]);
        assert!(
            one.note.as_deref().unwrap().contains("n = 3"),
            "{:?}",
            one.note
        );
        assert!(one.description.contains("half up"));
        let two = classify_nodal_diameter(&names, &pattern(2, &angles, 10.0), &l, &o).unwrap();
        assert_eq!(two.nodal_diameter, Some(2));
        assert_eq!(two.consistent, vec![2, 6, 10]);
        assert!(two.description.contains("saddle"));
        let zero = classify_nodal_diameter(&names, &pattern(0, &angles, 0.0), &l, &o).unwrap();
        assert_eq!(zero.nodal_diameter, Some(0));
        assert_eq!(zero.consistent, vec![0, 4, 8]);
    }

    #[test]
    fn irregular_sensors_separate_n1_from_n3_and_two_sensors_cannot_tell() {
        let angles = [0.0, 72.0, 162.0, 234.0, 306.0];
        let (l, names) = layout(&angles, SensorDirection::Normal);
        let o = NodalOptions::default();
        let c = classify_nodal_diameter(&names, &pattern(3, &angles, 15.0), &l, &o).unwrap();
        assert_eq!(c.nodal_diameter, Some(3), "{:?}", c.fits);
        let (l2, names2) = layout(&[0.0, 90.0], SensorDirection::Normal);
        let c2 =
            classify_nodal_diameter(&names2, &pattern(1, &[0.0, 90.0], 20.0), &l2, &o).unwrap();
        assert_eq!(c2.nodal_diameter, None);
        assert!(c2.note.unwrap().contains("cannot tell"));
    }

    #[test]
    fn tangential_sensors_in_phase_are_torsion_and_polarity_is_applied() {
        let angles = [0.0, 90.0, 180.0, 270.0];
        let (mut l, names) = layout(&angles, SensorDirection::Tangential);
        l.sensors[2].polarity = -1;
        let mut shape = pattern(0, &angles, 0.0);
        shape[2] = -shape[2];
        let c = classify_nodal_diameter(&names, &shape, &l, &NodalOptions::default()).unwrap();
        assert_eq!(c.nodal_diameter, Some(0));
        assert!(c.description.contains("torsion"));
    }
}
