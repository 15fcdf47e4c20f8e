//! Universal File Format (UFF / UNV) output: nodes (dataset 15), trace lines (dataset 82) and
//! data at nodes (dataset 55, real normal modes or complex modes), the exchange format test
//! engineers' tools read (ME'scope, I-DEAS / Simcenter, pyuff, pyOMA).
//!
//! The record layouts follow the dataset descriptions of the University of Cincinnati SDRL
//! (<https://www.ceas3.uc.edu/sdrluff/>): every dataset starts with a line `    -1`, then its
//! number in columns 1-6, and ends with `    -1`. Numbers are written in the fixed Fortran
//! formats of the description (`I10`, `E13.5`), with exponents of two digits (values below
//! 1e-99 are written as zero).
//!
//! - [`identify_modes_uff`]: the sensors as nodes (at their boom angle on a circle of
//!   [`WHEEL_RADIUS_M`] with a sensor layout, else on a line 1 m apart), the rim and spokes as
//!   trace lines, and one complex mode per identified mode (dataset 55, analysis type 3, the
//!   eigenvalue `-zeta omega + i omega sqrt(1 - zeta^2)` in rad/s), each sensor's value along
//!   its measuring direction with its polarity applied.
//! - [`fe_modes_uff`]: a finite-element model's nodes, its beams and bars as trace lines, and
//!   one real normal mode per eigenvector (analysis type 2, 6 values per node: x, y, z
//!   translations and rotations, mass-normalised).

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use realfft::num_complex::Complex64;

use crate::eigen::ModeSet;
use crate::error::{Error, Result};
use crate::fe::assembly::System;
use crate::fe::model::Model;
use crate::identify::{IdentifiedMode, IdentifyResult};
use crate::ingest::sensors::{SensorDirection, SensorLayout};

use super::output::write_atomic;

/// Radius of the circle the sensors are placed on in `modes.uff`, m (the Enterprise's
/// gondola radius `R` of the paper; a sensor layout gives angles only).
pub const WHEEL_RADIUS_M: f64 = 7.3;

/// Most entries of one trace line (the SDRL description's limit).
pub const TRACE_LINE_MAX_NODES: usize = 250;

/// A node of dataset 15.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UffNode {
    /// Node label (1 to 999 999 999).
    pub label: u64,
    /// Position in the global system, m.
    pub xyz_m: [f64; 3],
}

/// One node's values of a dataset 55.
#[derive(Debug, Clone, PartialEq)]
pub enum NodalValues {
    /// Real values (3 or 6 per node).
    Real(Vec<f64>),
    /// Complex values (3 or 6 per node).
    Complex(Vec<Complex64>),
}

/// What a dataset 55 holds.
#[derive(Debug, Clone, PartialEq)]
pub enum ModeKind {
    /// A real normal mode (analysis type 2): frequency in Hz and modal mass.
    Normal {
        /// Frequency, Hz.
        frequency_hz: f64,
        /// Modal mass (1 for a mass-normalised shape).
        modal_mass: f64,
        /// Viscous damping ratio.
        damping_ratio: f64,
    },
    /// A complex mode (analysis type 3): the continuous-time eigenvalue in rad/s.
    Complex {
        /// `lambda = -zeta omega + i omega_d`.
        eigenvalue: Complex64,
    },
}

/// A dataset 55 of one mode.
#[derive(Debug, Clone, PartialEq)]
pub struct UffMode {
    /// Five identification lines (blank ones become `NONE`).
    pub id_lines: [String; 5],
    /// Mode number.
    pub number: usize,
    /// Normal or complex.
    pub kind: ModeKind,
    /// Values per node: 3 (translations) or 6 (translations and rotations).
    pub values_per_node: usize,
    /// `(node label, values)`.
    pub nodes: Vec<(u64, NodalValues)>,
}

/// A number in the Fortran format `Ew.d` (two-digit exponent), right-aligned in `width`.
pub fn fortran_e(x: f64, width: usize, decimals: usize) -> String {
    let text = if !x.is_finite() || x.abs() < 1e-99 {
        format!("{:.*}E+00", decimals, 0.0)
    } else {
        let mut exp = x.abs().log10().floor() as i32;
        let mut mantissa = x.abs() / 10f64.powi(exp);
        // Rounding may carry into the next decade (9.999996 -> 10.00000).
        let rounded: f64 = format!("{mantissa:.decimals$}").parse().unwrap_or(mantissa);
        if rounded >= 10.0 {
            exp += 1;
            mantissa = x.abs() / 10f64.powi(exp);
        }
        if exp > 99 {
            exp = 99;
            mantissa = 9.99999;
        }
        let sign = if x < 0.0 { "-" } else { "" };
        format!(
            "{sign}{mantissa:.decimals$}E{}{:02}",
            if exp < 0 { '-' } else { '+' },
            exp.abs()
        )
    };
    format!("{text:>width$}")
}

fn begin(out: &mut String, number: u32) {
    let _ = writeln!(out, "{:>6}\n{:>6}", -1, number);
}

fn end(out: &mut String) {
    let _ = writeln!(out, "{:>6}", -1);
}

fn check_label(label: u64) -> Result<()> {
    if (1..=999_999_999).contains(&label) {
        Ok(())
    } else {
        Err(Error::analysis(format!(
            "UFF node label {label} does not fit the I10 field (1 to 999999999)"
        )))
    }
}

/// Dataset 15: nodes.
pub fn dataset_15(out: &mut String, nodes: &[UffNode]) -> Result<()> {
    begin(out, 15);
    for n in nodes {
        check_label(n.label)?;
        let _ = writeln!(
            out,
            "{:>10}{:>10}{:>10}{:>10}{}{}{}",
            n.label,
            0,
            0,
            0,
            fortran_e(n.xyz_m[0], 13, 5),
            fortran_e(n.xyz_m[1], 13, 5),
            fortran_e(n.xyz_m[2], 13, 5)
        );
    }
    end(out);
    Ok(())
}

/// Dataset 82: one trace line, `entries` node labels with 0 meaning "move to the next node".
pub fn dataset_82(out: &mut String, number: usize, label: &str, entries: &[u64]) -> Result<()> {
    if entries.is_empty() || entries.len() > TRACE_LINE_MAX_NODES {
        return Err(Error::analysis(format!(
            "a UFF trace line holds 1 to {TRACE_LINE_MAX_NODES} entries, got {}",
            entries.len()
        )));
    }
    begin(out, 82);
    let _ = writeln!(out, "{:>10}{:>10}{:>10}", number, entries.len(), 0);
    let id = if label.trim().is_empty() {
        "NONE"
    } else {
        label
    };
    let _ = writeln!(out, "{:<80}", &id[..id.len().min(80)]);
    for chunk in entries.chunks(8) {
        for e in chunk {
            let _ = write!(out, "{e:>10}");
        }
        out.push('\n');
    }
    end(out);
    Ok(())
}

/// Dataset 55: one mode.
pub fn dataset_55(out: &mut String, mode: &UffMode) -> Result<()> {
    if mode.values_per_node != 3 && mode.values_per_node != 6 {
        return Err(Error::analysis(format!(
            "UFF dataset 55: 3 or 6 values per node, got {}",
            mode.values_per_node
        )));
    }
    begin(out, 55);
    for line in &mode.id_lines {
        let t = line.trim();
        let t = if t.is_empty() { "NONE" } else { t };
        let _ = writeln!(out, "{:<80}", &t[..t.len().min(80)]);
    }
    let complex_data = mode
        .nodes
        .first()
        .is_some_and(|(_, v)| matches!(v, NodalValues::Complex(_)));
    let (analysis_type, data_type) = match mode.kind {
        ModeKind::Normal { .. } => (2, if complex_data { 5 } else { 2 }),
        ModeKind::Complex { .. } => (3, 5),
    };
    let characteristic = if mode.values_per_node == 6 { 3 } else { 2 };
    // Model type 1 (structural), specific data type 8 (displacement).
    let _ = writeln!(
        out,
        "{:>10}{:>10}{:>10}{:>10}{:>10}{:>10}",
        1, analysis_type, characteristic, 8, data_type, mode.values_per_node
    );
    match mode.kind {
        ModeKind::Normal {
            frequency_hz,
            modal_mass,
            damping_ratio,
        } => {
            let _ = writeln!(out, "{:>10}{:>10}{:>10}{:>10}", 2, 4, 1, mode.number);
            let _ = writeln!(
                out,
                "{}{}{}{}",
                fortran_e(frequency_hz, 13, 5),
                fortran_e(modal_mass, 13, 5),
                fortran_e(damping_ratio, 13, 5),
                fortran_e(0.0, 13, 5)
            );
        }
        ModeKind::Complex { eigenvalue } => {
            let _ = writeln!(out, "{:>10}{:>10}{:>10}{:>10}", 2, 6, 1, mode.number);
            let vals = [eigenvalue.re, eigenvalue.im, 0.0, 0.0, 0.0, 0.0];
            for v in vals {
                out.push_str(&fortran_e(v, 13, 5));
            }
            out.push('\n');
        }
    }
    for (label, values) in &mode.nodes {
        check_label(*label)?;
        let _ = writeln!(out, "{label:>10}");
        let numbers: Vec<f64> = match values {
            NodalValues::Real(v) => v.clone(),
            NodalValues::Complex(v) => v.iter().flat_map(|z| [z.re, z.im]).collect(),
        };
        for chunk in numbers.chunks(6) {
            for v in chunk {
                out.push_str(&fortran_e(*v, 13, 5));
            }
            out.push('\n');
        }
    }
    end(out);
    Ok(())
}

/// A sensor's measuring direction in global coordinates (the wheel in the x-y plane).
fn direction_vector(direction: SensorDirection, boom_angle_deg: f64) -> [f64; 3] {
    let a = boom_angle_deg.to_radians();
    match direction {
        SensorDirection::Normal => [0.0, 0.0, 1.0],
        SensorDirection::Radial => [a.cos(), a.sin(), 0.0],
        SensorDirection::Tangential => [-a.sin(), a.cos(), 0.0],
    }
}

/// A sensor as a UFF node: label, position, measuring direction, polarity and boom angle
/// (`None` without a layout entry).
struct PlacedSensor {
    label: u64,
    xyz_m: [f64; 3],
    direction: [f64; 3],
    polarity: f64,
    boom_angle_deg: Option<f64>,
}

/// Label of the wheel's centre node in [`identify_modes_uff`].
pub const CENTRE_NODE: u64 = 1000;

/// `modes.uff` of an identification (see the module docs).
pub fn identify_modes_uff(r: &IdentifyResult, layout: Option<&SensorLayout>) -> Result<String> {
    let placed = place_sensors(&r.signals.names, layout);
    let mut out = String::new();
    write_sensor_geometry(&mut out, &placed)?;
    let file = r.source.file_name().map_or_else(
        || r.source.display().to_string(),
        |f| f.to_string_lossy().into_owned(),
    );
    for (k, m) in r.modes.iter().enumerate() {
        dataset_55(&mut out, &identified_mode(k, m, r, &file, &placed))?;
    }
    Ok(out)
}

/// Every channel as a node: at its boom angle on the wheel's radius when the layout names it,
/// else on a line 1 m apart.
fn place_sensors(names: &[String], layout: Option<&SensorLayout>) -> Vec<PlacedSensor> {
    names
        .iter()
        .enumerate()
        .map(|(k, name)| {
            let label = k as u64 + 1;
            match layout.and_then(|l| l.sensor_for(name)) {
                Some(s) => {
                    let a = s.boom_angle_deg.to_radians();
                    PlacedSensor {
                        label,
                        xyz_m: [WHEEL_RADIUS_M * a.cos(), WHEEL_RADIUS_M * a.sin(), 0.0],
                        direction: direction_vector(s.direction, s.boom_angle_deg),
                        polarity: f64::from(s.polarity),
                        boom_angle_deg: Some(s.boom_angle_deg),
                    }
                }
                None => PlacedSensor {
                    label,
                    xyz_m: [k as f64, 0.0, 0.0],
                    direction: [0.0, 0.0, 1.0],
                    polarity: 1.0,
                    boom_angle_deg: None,
                },
            }
        })
        .collect()
}

/// Dataset 15 (the sensors, and the wheel's centre when any sensor is on the wheel) and the
/// trace lines of dataset 82 (rim and booms, or the sensors in channel order).
fn write_sensor_geometry(out: &mut String, placed: &[PlacedSensor]) -> Result<()> {
    let mut nodes: Vec<UffNode> = placed
        .iter()
        .map(|p| UffNode {
            label: p.label,
            xyz_m: p.xyz_m,
        })
        .collect();
    let on_wheel: Vec<&PlacedSensor> = placed
        .iter()
        .filter(|p| p.boom_angle_deg.is_some())
        .collect();
    if !on_wheel.is_empty() {
        nodes.push(UffNode {
            label: CENTRE_NODE,
            xyz_m: [0.0, 0.0, 0.0],
        });
    }
    dataset_15(out, &nodes)?;
    if on_wheel.len() >= 2 {
        let mut by_angle = on_wheel.clone();
        let angle = |p: &PlacedSensor| p.boom_angle_deg.unwrap_or(0.0).rem_euclid(360.0);
        by_angle.sort_by(|a, b| angle(a).total_cmp(&angle(b)));
        let mut rim: Vec<u64> = by_angle.iter().map(|p| p.label).collect();
        rim.push(rim[0]);
        dataset_82(out, 1, "rim through the sensors", &rim)?;
    }
    if !on_wheel.is_empty() {
        let mut spokes = Vec::new();
        for p in &on_wheel {
            if !spokes.is_empty() {
                spokes.push(0);
            }
            spokes.extend([CENTRE_NODE, p.label]);
        }
        dataset_82(out, 2, "booms of the sensors", &spokes)?;
    } else if placed.len() >= 2 {
        let line: Vec<u64> = placed.iter().map(|p| p.label).collect();
        dataset_82(out, 1, "sensors in channel order", &line)?;
    }
    Ok(())
}

/// Dataset 55 of identified mode `k`: a complex mode, each sensor's value along its
/// measuring direction with its polarity applied.
fn identified_mode(
    k: usize,
    m: &IdentifiedMode,
    r: &IdentifyResult,
    file: &str,
    placed: &[PlacedSensor],
) -> UffMode {
    let omega = std::f64::consts::TAU * m.frequency_hz;
    let zeta = m.damping_ratio.unwrap_or(0.0).clamp(0.0, 0.999);
    let flags: Vec<&str> = m.flags.iter().map(|f| f.name()).collect();
    UffMode {
        id_lines: [
            format!("enterprise-modal identify {file}"),
            format!(
                "mode {}: {:.5} Hz, damping {:.5}, {}",
                k + 1,
                m.frequency_hz,
                zeta,
                m.frequency_estimator.name()
            ),
            format!(
                "shape: {} relative to {}",
                m.shape_source.name(),
                r.reference
            ),
            format!(
                "nodal diameter {}",
                m.nodal
                    .as_ref()
                    .and_then(|n| n.nodal_diameter)
                    .map_or("unknown".to_string(), |n| n.to_string())
            ),
            if flags.is_empty() {
                "NONE".to_string()
            } else {
                flags.join(" ")
            },
        ],
        number: k + 1,
        kind: ModeKind::Complex {
            eigenvalue: Complex64::new(-zeta * omega, omega * (1.0 - zeta * zeta).sqrt()),
        },
        values_per_node: 3,
        nodes: placed
            .iter()
            .zip(&m.shape_complex)
            .map(|(p, z)| {
                (
                    p.label,
                    NodalValues::Complex(
                        p.direction.iter().map(|d| z * (d * p.polarity)).collect(),
                    ),
                )
            })
            .collect(),
    }
}

/// The element edges of `model` chained into polylines, as trace-line entries of at most
/// [`TRACE_LINE_MAX_NODES`] (0 = move to the next node).
fn element_traces(model: &Model, label: impl Fn(u64) -> u64) -> Vec<Vec<u64>> {
    let mut lines = Vec::new();
    let mut current: Vec<u64> = Vec::new();
    let mut last: Option<u64> = None;
    for e in &model.elements {
        let (a, b) = (label(e.nodes[0]), label(e.nodes[1]));
        let needed = if last == Some(a) { 1 } else { 3 };
        if current.len() + needed > TRACE_LINE_MAX_NODES {
            lines.push(std::mem::take(&mut current));
            last = None;
        }
        if last != Some(a) {
            if !current.is_empty() {
                current.push(0);
            }
            current.push(a);
        }
        current.push(b);
        last = Some(b);
    }
    if !current.is_empty() {
        lines.push(current);
    }
    lines
}

/// `modes.uff` of a finite-element modal analysis (see the module docs). Node ids that do not
/// fit the I10 field are renumbered 1..n in model order (ID line 3 says so).
pub fn fe_modes_uff(model: &Model, system: &System, modes: &ModeSet) -> Result<String> {
    let ids = system.node_ids();
    let fits = ids.iter().all(|&id| (1..=999_999_999).contains(&id));
    let label_of = |index: usize| if fits { ids[index] } else { index as u64 + 1 };
    let index_of: std::collections::HashMap<u64, usize> =
        ids.iter().enumerate().map(|(k, &id)| (id, k)).collect();
    let by_id = |id: u64| index_of.get(&id).map_or(0, |&k| label_of(k));
    let mut out = String::new();
    let nodes: Vec<UffNode> = system
        .coordinates_m()
        .iter()
        .enumerate()
        .map(|(k, xyz)| UffNode {
            label: label_of(k),
            xyz_m: *xyz,
        })
        .collect();
    dataset_15(&mut out, &nodes)?;
    for (k, line) in element_traces(model, by_id).iter().enumerate() {
        dataset_82(
            &mut out,
            k + 1,
            &format!("{} elements part {}", model.name, k + 1),
            line,
        )?;
    }
    let freqs = modes.frequencies_hz();
    for (k, f) in freqs.iter().enumerate() {
        let q: Vec<f64> = (0..modes.vectors.nrows())
            .map(|r| modes.vectors[(r, k)])
            .collect();
        let values = system.expand(&q);
        let mode = UffMode {
            id_lines: [
                format!("enterprise-modal modes {}", model.name),
                format!("mode {}: {f:.6} Hz (mass-normalised)", k + 1),
                if fits {
                    "node labels are the model's node ids".to_string()
                } else {
                    "node labels renumbered 1..n in model order".to_string()
                },
                "x y z translations (m) and rotations (rad) per unit modal mass".to_string(),
                "NONE".to_string(),
            ],
            number: k + 1,
            kind: ModeKind::Normal {
                frequency_hz: *f,
                modal_mass: 1.0,
                damping_ratio: 0.0,
            },
            values_per_node: 6,
            nodes: values
                .iter()
                .enumerate()
                .map(|(n, v)| (label_of(n), NodalValues::Real(v.to_vec())))
                .collect(),
        };
        dataset_55(&mut out, &mode)?;
    }
    Ok(out)
}

/// Writes [`fe_modes_uff`] to `dir/modes.uff`; returns the path.
pub fn write_fe_modes_uff(
    dir: &Path,
    model: &Model,
    system: &System,
    modes: &ModeSet,
) -> Result<PathBuf> {
    let path = dir.join("modes.uff");
    write_atomic(&path, fe_modes_uff(model, system, modes)?.as_bytes())?;
    Ok(path)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fortran_exponent_format() {
        assert_eq!(fortran_e(1.0, 13, 5), "  1.00000E+00");
        assert_eq!(fortran_e(-0.000123456, 13, 5), " -1.23456E-04");
        assert_eq!(fortran_e(9.999996, 13, 5), "  1.00000E+01");
        assert_eq!(fortran_e(0.0, 13, 5), "  0.00000E+00");
        assert_eq!(fortran_e(1e-120, 13, 5), "  0.00000E+00");
        assert_eq!(fortran_e(123456.0, 13, 5).len(), 13);
    }

    #[test]
    fn datasets_have_the_fixed_layout() {
        let mut s = String::new();
        dataset_15(
            &mut s,
            &[UffNode {
                label: 7,
                xyz_m: [1.0, -2.5, 0.0],
            }],
        )
        .unwrap();
        let lines: Vec<&str> = s.lines().collect();
        assert_eq!(lines[0], "    -1");
        assert_eq!(lines[1], "    15");
        assert_eq!(lines[2].len(), 79);
        assert_eq!(&lines[2][..10], "         7");
        assert_eq!(lines[3], "    -1");
        let mut t = String::new();
        dataset_82(&mut t, 1, "rim", &[1, 2, 3, 0, 4, 5, 6, 7, 8, 9]).unwrap();
        let lines: Vec<&str> = t.lines().collect();
        assert_eq!(lines[2], "         1        10         0");
        assert_eq!(lines[4].len(), 80);
        assert_eq!(lines[5], format!("{:>10}{:>10}", 8, 9));
        assert!(dataset_82(&mut t, 2, "x", &[]).is_err());
        assert!(
            dataset_15(
                &mut t,
                &[UffNode {
                    label: 10_000_000_000,
                    xyz_m: [0.0; 3]
                }]
            )
            .is_err()
        );
    }
}
