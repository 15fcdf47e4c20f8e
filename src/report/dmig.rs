//! The reduced model as a Nastran bulk-data deck (`reduced.dmig`): `GRID*` cards for the
//! boundary nodes, `SPOINT` cards for the modal DOFs and the symmetric direct matrix input
//! `DMIG* K2GG` / `DMIG* M2GG` (and `B2GG` with damping), so a Nastran-family solver or
//! pyNastran (`BDF.read_bdf(..., punch=True)`) reads the superelement.
//!
//! Large-field format (16-character fields): each `DMIG*` column card lists its column
//! (grid, component) and then the terms `(grid, component, value)` of the lower triangle
//! (`IFO = 6`, symmetric: Nastran wants one triangle only), real double precision (`TIN = 2`).
//! Components 1-6 are ux, uy, uz, rx, ry, rz of the boundary nodes (global axes of the source
//! model, which is the basic system: `CP = CD = 0`); scalar points have component 0. Values
//! carry 10 significant digits, exact zeros are left out. Units SI (m, kg, N, s).

use std::fmt::Write as _;
use std::path::Path;

use faer::Mat;

use crate::error::Result;
use crate::fe::{Component, NodeId};
use crate::reduce::ReducedModel;
use crate::report::output::write_atomic;

/// File name of the deck inside an export directory.
pub const DMIG_FILE: &str = "reduced.dmig";

/// First scalar-point id of the modal DOFs: the smallest power of ten above the largest
/// boundary node id, plus one (`10001` for node ids up to 9999).
pub fn first_spoint(nodes: &[NodeId]) -> u64 {
    let max = nodes.iter().copied().max().unwrap_or(0);
    let mut base = 10u64;
    while base <= max {
        base = base.saturating_mul(10);
    }
    base + 1
}

/// A large-field real of at most 16 characters: `-1.234567890E+06`.
fn real16(v: f64) -> String {
    if v == 0.0 {
        return format!("{:>16}", "0.0");
    }
    let e = v.abs().log10().floor() as i32;
    let mut m = v / 10f64.powi(e);
    let mut e = e;
    // Rounding to 9 decimals may give 10.000000000.
    if (m.abs() * 1e9).round() / 1e9 >= 10.0 {
        m /= 10.0;
        e += 1;
    }
    let sign = if e < 0 { '-' } else { '+' };
    format!("{m:.9}E{sign}{:02}", e.abs())
}

fn int16(v: u64) -> String {
    format!("{v:>16}")
}

fn component_code(c: Component) -> u64 {
    Component::ALL.iter().position(|x| *x == c).unwrap_or(0) as u64 + 1
}

/// One large-field card: the name and then logical fields, 4 per line, continued with `*`.
fn card(out: &mut String, name: &str, fields: &[String]) {
    let head = format!("{name}*");
    for (line, chunk) in fields.chunks(4).enumerate() {
        let _ = write!(out, "{:<8}", if line == 0 { head.as_str() } else { "*" });
        for f in chunk {
            let _ = write!(out, "{f:>16}");
        }
        out.push('\n');
    }
}

/// The text of the deck for `model`.
pub fn dmig_text(model: &ReducedModel) -> String {
    let ids: Vec<NodeId> = model.nodes.iter().map(|n| n.id).collect();
    let spoint = first_spoint(&ids);
    // (grid or scalar point, component) of every row.
    let rows: Vec<(u64, u64)> = model
        .boundary_dofs
        .iter()
        .map(|d| (d.node, component_code(d.component)))
        .chain((0..model.modal_dofs()).map(|k| (spoint + k as u64, 0)))
        .collect();
    let mut out = String::new();
    let _ = writeln!(
        out,
        "$ enterprise-modal reduced model ({}), {} boundary DOFs + {} modal DOFs",
        model.method.label(),
        model.boundary_dofs.len(),
        model.modal_dofs()
    );
    let _ = writeln!(
        out,
        "$ units SI: m, kg, N, s; K2GG stiffness, M2GG mass{}; rows and units also in reduced.json",
        if model.damping.is_some() {
            ", B2GG modal damping"
        } else {
            ""
        }
    );
    let _ = writeln!(
        out,
        "$ modal DOFs: SPOINT {}..{} (omega/2pi in Hz of each below)",
        spoint,
        spoint + model.modal_dofs().max(1) as u64 - 1
    );
    for (k, f) in model.fixed_interface_frequencies_hz.iter().enumerate() {
        let _ = writeln!(out, "$   SPOINT {} {:.6} Hz", spoint + k as u64, f);
    }
    for n in &model.nodes {
        card(
            &mut out,
            "GRID",
            &[
                int16(n.id),
                String::new(),
                real16(n.xyz_m[0]),
                real16(n.xyz_m[1]),
                real16(n.xyz_m[2]),
                String::new(),
            ],
        );
    }
    for k in 0..model.modal_dofs() {
        let _ = writeln!(out, "SPOINT  {:>8}", spoint + k as u64);
    }
    matrix_cards(&mut out, "K2GG", &model.stiffness, &rows);
    matrix_cards(&mut out, "M2GG", &model.mass, &rows);
    if let Some(d) = &model.damping {
        matrix_cards(&mut out, "B2GG", &d.matrix, &rows);
    }
    out
}

fn matrix_cards(out: &mut String, name: &str, a: &Mat<f64>, rows: &[(u64, u64)]) {
    // Header: NAME, 0, IFO = 6 (symmetric), TIN = 2 (real double), TOUT = 0.
    card(
        out,
        "DMIG",
        &[
            name.to_string(),
            int16(0),
            int16(6),
            int16(2),
            int16(0),
            String::new(),
            String::new(),
            String::new(),
        ],
    );
    for (j, &(gj, cj)) in rows.iter().enumerate() {
        let mut fields = vec![name.to_string(), int16(gj), int16(cj), String::new()];
        for (i, &(gi, ci)) in rows.iter().enumerate().skip(j) {
            let v = a[(i, j)];
            if v != 0.0 {
                fields.extend([int16(gi), int16(ci), real16(v), String::new()]);
            }
        }
        card(out, "DMIG", &fields);
    }
}

/// Writes [`dmig_text`] to `path` atomically.
pub fn write_dmig(path: &Path, model: &ReducedModel) -> Result<()> {
    write_atomic(path, dmig_text(model).as_bytes())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reals_fit_16_characters_and_read_back() {
        for v in [
            1.0,
            -1.0,
            123456.789,
            -9.9999999999e-7,
            2.5e10,
            9.9999999999,
            1e-300,
        ] {
            let s = real16(v);
            assert!(s.len() <= 16, "{s}");
            let back: f64 = s.trim().parse().unwrap();
            assert!((back - v).abs() <= 1e-9 * v.abs(), "{v}: {s}");
        }
        assert_eq!(real16(0.0).trim(), "0.0");
        assert_eq!(real16(-1.5e-7), "-1.500000000E-07");
    }

    #[test]
    fn spoints_start_above_every_node_id() {
        assert_eq!(first_spoint(&[13, 2782]), 10001);
        assert_eq!(first_spoint(&[5]), 11);
        assert_eq!(first_spoint(&[999]), 1001);
        assert_eq!(first_spoint(&[1000]), 10001);
    }
}
