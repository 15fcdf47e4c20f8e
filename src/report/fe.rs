//! The files of the `modes` command: `modes.json` (the data of
//! [`crate::eigen::modal_summary`]), `modes.csv`, `modes.uff`, SVG views of the undeformed and
//! deformed frame per mode and of the static gravity deflection, and optionally K and M in
//! MatrixMarket format with a DOF map.
//!
//! The computation is [`crate::eigen::modal_analysis()`] and [`ModesAnalysis::report`]; this
//! module only writes and draws what they found.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use plotters::prelude::*;

use crate::report::svg::SvgWriter;

use crate::eigen::ModesAnalysis;
use crate::error::Result;
use crate::fe::modal::EFFECTIVE_MASS_DIRECTIONS;
use crate::fe::model_file::model_to_toml;
use crate::fe::{ElementType, Model, NodeId, System};
use crate::report::matrix_market::{Symmetry, write_sparse};
use crate::report::output::{ensure_dir, write_atomic, write_json};
use crate::report::plot::{LABEL_FONT_PX, TICK_FONT_PX, TITLE_FONT_PX, draw_error, palette};

/// Writes a model file atomically (the text of [`model_to_toml`]).
pub fn write_model(path: &Path, model: &Model) -> Result<()> {
    write_atomic(path, model_to_toml(model).as_bytes())
}

/// `modes.csv`: one row per mode.
pub fn modes_csv(analysis: &ModesAnalysis) -> String {
    let mut out = String::from(
        "mode,frequency_hz,eigenvalue_rad2_s2,kind,nodal_diameters,purity,generalised_mass_kg",
    );
    for d in EFFECTIVE_MASS_DIRECTIONS {
        let unit = if d.starts_with('r') { "kg_m2" } else { "kg" };
        let _ = write!(out, ",effective_mass_{d}_{unit}");
    }
    out.push_str(",residual\n");
    let f = analysis.modes.frequencies_hz();
    for j in 0..analysis.modes.len() {
        let (kind, n, purity) = match &analysis.classifications {
            Some(c) => (
                c[j].label.clone(),
                c[j].nodal_diameters.to_string(),
                format!("{}", c[j].purity),
            ),
            None => (String::new(), String::new(), String::new()),
        };
        let _ = write!(
            out,
            "{},{},{},{},{},{},{}",
            j + 1,
            f[j],
            analysis.modes.eigenvalues[j],
            kind,
            n,
            purity,
            analysis.masses[j].generalised_mass
        );
        for e in analysis.masses[j].effective_mass {
            let _ = write!(out, ",{e}");
        }
        let _ = writeln!(out, ",{}", analysis.modes.residuals[j]);
    }
    out
}

/// What [`write_modes_report`] writes besides `modes.json` and `modes.csv`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ReportOptions {
    /// SVG views of each mode and of the static deflection.
    pub plots: bool,
    /// K and M in MatrixMarket format with a DOF map.
    pub export_matrices: bool,
}

/// Writes the report files into `dir` (created if needed); returns their paths.
pub fn write_modes_report(
    dir: &Path,
    analysis: &ModesAnalysis,
    model_path: Option<&Path>,
    options: ReportOptions,
) -> Result<Vec<PathBuf>> {
    ensure_dir(dir)?;
    let mut written = Vec::new();
    let report = analysis.report(model_path);
    let p = dir.join("modes.json");
    write_json(&p, &report)?;
    written.push(p);
    let p = dir.join("modes.csv");
    write_atomic(&p, modes_csv(analysis).as_bytes())?;
    written.push(p);
    // Universal File (datasets 15, 82, 55): the mesh and the mode shapes for test engineers'
    // tools (pyuff, ME'scope, Simcenter).
    written.push(crate::report::uff::write_fe_modes_uff(
        dir,
        &analysis.model,
        &analysis.system,
        &analysis.modes,
    )?);
    if options.plots {
        let frame = FrameGeometry::new(&analysis.model, &analysis.excluded_groups);
        let f = analysis.modes.frequencies_hz();
        for j in 0..analysis.modes.len() {
            let q = analysis.modes.vectors.col_as_slice(j);
            let label = analysis
                .classifications
                .as_ref()
                .map(|c| format!(", {}", c[j].label))
                .unwrap_or_default();
            let title = format!("Mode {}: {:.4} Hz{label}", j + 1, f[j]);
            let svg = frame.svg(&analysis.system.expand(q), &title)?;
            let p = dir.join(format!("mode_{:02}.svg", j + 1));
            write_atomic(&p, svg.as_bytes())?;
            written.push(p);
        }
        if let Some(u) = &analysis.static_displacement {
            let mean = report
                .static_gravity
                .as_ref()
                .and_then(|s| s.interface_mean_along_gravity_m)
                .map(|m| format!(", interface points {:.2} mm along g", m * 1e3))
                .unwrap_or_default();
            let title = format!("Static gravity deflection{mean}");
            let svg = frame.svg(&analysis.system.expand(u), &title)?;
            let p = dir.join("static.svg");
            write_atomic(&p, svg.as_bytes())?;
            written.push(p);
        }
    }
    if options.export_matrices {
        let comment = |what: &str| {
            format!(
                "enterprise-modal {what} of model `{}`: SI units (N/m, N m/rad, kg, kg m^2); equation numbers as in dof_map.csv",
                analysis.model.name
            )
        };
        let p = dir.join("stiffness.mtx");
        write_sparse(
            &p,
            analysis.system.stiffness().as_ref(),
            Symmetry::Symmetric,
            &comment("stiffness matrix K"),
        )?;
        written.push(p);
        let p = dir.join("mass.mtx");
        write_sparse(
            &p,
            analysis.system.mass().as_ref(),
            Symmetry::Symmetric,
            &comment("mass matrix M"),
        )?;
        written.push(p);
        let p = dir.join("dof_map.csv");
        write_atomic(
            &p,
            dof_map_csv(&analysis.model, &analysis.system).as_bytes(),
        )?;
        written.push(p);
    }
    Ok(written)
}

/// The DOF map: one row per equation (1-based, as in the MatrixMarket files).
pub fn dof_map_csv(model: &Model, system: &System) -> String {
    let names: std::collections::HashMap<NodeId, &str> = model
        .nodes
        .iter()
        .filter_map(|n| n.name.as_deref().map(|s| (n.id, s)))
        .collect();
    let mut out = String::from("equation,node,component,x_m,y_m,z_m,node_name\n");
    for eq in 0..system.equation_count() {
        let (n, c) = system.dofs().dof_of_equation(eq);
        let id = system.node_ids()[n];
        let x = system.coordinates_m()[n];
        let _ = writeln!(
            out,
            "{},{},{},{},{},{},{}",
            eq + 1,
            id,
            c.name(),
            x[0],
            x[1],
            x[2],
            names.get(&id).copied().unwrap_or("")
        );
    }
    out
}

/// The frame as polylines (chains of elements), for drawing.
#[derive(Debug, Clone)]
pub struct FrameGeometry {
    /// Node coordinates (node-index order), m.
    coordinates: Vec<[f64; 3]>,
    /// Beam trails as node indices.
    beams: Vec<Vec<usize>>,
    /// Bar trails as node indices.
    bars: Vec<Vec<usize>>,
    /// Ring (interface) nodes to mark.
    marks: Vec<usize>,
}

impl FrameGeometry {
    /// Joins the (non-excluded) elements of `model` into polylines: greedy trails that pass
    /// through junctions (far fewer SVG paths than one per element or per member).
    pub fn new(model: &Model, excluded: &[String]) -> Self {
        let index = model.node_index_map();
        let skip = |g: &Option<String>| g.as_ref().is_some_and(|g| excluded.iter().any(|x| x == g));
        let mut beam_edges = Vec::new();
        let mut bar_edges = Vec::new();
        for e in model.elements.iter().filter(|e| !skip(&e.group)) {
            let edge = (index[&e.nodes[0]], index[&e.nodes[1]]);
            match e.kind {
                ElementType::Beam => beam_edges.push(edge),
                ElementType::Bar => bar_edges.push(edge),
            }
        }
        let n = model.nodes.len();
        let marks = model
            .cyclic_symmetry
            .as_ref()
            .and_then(|c| model.node_set(&c.node_set))
            .map(|s| {
                s.nodes
                    .iter()
                    .filter_map(|id| index.get(id).copied())
                    .collect()
            })
            .unwrap_or_default();
        Self {
            coordinates: model.nodes.iter().map(|n| n.xyz_m).collect(),
            beams: trails(n, &beam_edges),
            bars: trails(n, &bar_edges),
            marks,
        }
    }

    /// Plan (x-y) and side (x-z) views of the undeformed frame (grey) and the frame deformed
    /// by `displacement` (6 values per node), scaled so the largest translation is 8 % of the
    /// frame's size.
    pub fn svg(&self, displacement: &[[f64; 6]], title: &str) -> Result<String> {
        let max_u = displacement
            .iter()
            .map(|d| (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt())
            .fold(0.0, f64::max);
        let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
        for x in &self.coordinates {
            for c in 0..3 {
                lo[c] = lo[c].min(x[c]);
                hi[c] = hi[c].max(x[c]);
            }
        }
        let size = (0..3).map(|c| hi[c] - lo[c]).fold(0.0, f64::max).max(1e-9);
        let scale = if max_u > 0.0 {
            0.08 * size / max_u
        } else {
            0.0
        };
        let deformed: Vec<[f64; 3]> = self
            .coordinates
            .iter()
            .zip(displacement)
            .map(|(x, d)| {
                [
                    x[0] + scale * d[0],
                    x[1] + scale * d[1],
                    x[2] + scale * d[2],
                ]
            })
            .collect();
        let pad = 0.1 * size;
        let mut svg = String::new();
        {
            let root = SvgWriter::with_string(&mut svg, (1300, 670)).into_drawing_area();
            root.fill(&WHITE).map_err(draw_error)?;
            let root = root
                .titled(
                    &format!("{title} (deformation x {scale:.3e})"),
                    ("sans-serif", TITLE_FONT_PX),
                )
                .map_err(draw_error)?;
            let (charts, legend) = root.split_vertically(600);
            legend
                .draw(&Text::new(
                    "grey: undeformed; blue: beams; red: hinged bars; dots: interface points, coloured by the displacement normal to the view (red +, blue -, size ~ magnitude) when it matters",
                    (70, 8),
                    ("sans-serif", TICK_FONT_PX),
                ))
                .map_err(draw_error)?;
            let (left, right) = charts.split_horizontally(620);
            // Plan view, equal scales.
            let cx = 0.5 * (lo[0] + hi[0]);
            let cy = 0.5 * (lo[1] + hi[1]);
            let half = 0.5 * (hi[0] - lo[0]).max(hi[1] - lo[1]) + pad;
            let plan = View {
                caption: "plan view",
                labels: ("x (m)", "y (m)"),
                x_range: (cx - half, cx + half),
                y_range: (cy - half, cy + half),
                axes: (0, 1),
            };
            self.draw_view(&left, &plan, &deformed, displacement)?;
            // Side view: the z range is widened to show the deflection.
            let zlo = deformed.iter().map(|x| x[2]).fold(lo[2], f64::min);
            let zhi = deformed.iter().map(|x| x[2]).fold(hi[2], f64::max);
            let zpad = 0.15 * (zhi - zlo).max(0.05 * size);
            let side = View {
                caption: "side view",
                labels: ("x (m)", "z (m)"),
                x_range: (lo[0] - pad, hi[0] + pad),
                y_range: (zlo - zpad, zhi + zpad),
                axes: (0, 2),
            };
            self.draw_view(&right, &side, &deformed, displacement)?;
            root.present().map_err(draw_error)?;
        }
        Ok(svg)
    }

    /// Draws the frame (undeformed and `deformed`) projected onto `view`'s two axes.
    fn draw_view(
        &self,
        area: &DrawingArea<SvgWriter<'_>, plotters::coord::Shift>,
        view: &View<'_>,
        deformed: &[[f64; 3]],
        displacement: &[[f64; 6]],
    ) -> Result<()> {
        let View {
            caption,
            labels,
            x_range: xr,
            y_range: yr,
            axes,
        } = *view;
        let mut chart = ChartBuilder::on(area)
            .caption(caption, ("sans-serif", LABEL_FONT_PX))
            .margin(10)
            .x_label_area_size(40)
            .y_label_area_size(55)
            .build_cartesian_2d(xr.0..xr.1, yr.0..yr.1)
            .map_err(draw_error)?;
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc(labels.0)
            .y_desc(labels.1)
            .label_style(("sans-serif", TICK_FONT_PX))
            .axis_desc_style(("sans-serif", LABEL_FONT_PX))
            .draw()
            .map_err(draw_error)?;
        let (a, b) = axes;
        let grey = ShapeStyle::from(&RGBColor(200, 200, 200)).stroke_width(1);
        let beam = ShapeStyle::from(&palette(0)).stroke_width(1);
        let bar = ShapeStyle::from(&palette(1)).stroke_width(1);
        for (pts, styles) in [
            (&self.coordinates[..], (grey, grey)),
            (deformed, (beam, bar)),
        ] {
            for (lines, style) in [(&self.beams, styles.0), (&self.bars, styles.1)] {
                chart
                    .draw_series(lines.iter().map(|trail| {
                        PathElement::new(
                            trail
                                .iter()
                                .map(|&i| (pts[i][a], pts[i][b]))
                                .collect::<Vec<_>>(),
                            style,
                        )
                    }))
                    .map_err(draw_error)?;
            }
        }
        // The view hides the displacement normal to it (an out-of-plane mode looks undeformed
        // in plan), so the interface points show it: red along +normal, blue along -normal,
        // the dot's area growing with the share of the largest normal displacement.
        let normal = 3 - a - b;
        let max_normal = self
            .marks
            .iter()
            .map(|&i| displacement[i][normal].abs())
            .fold(0.0, f64::max);
        let max_u = displacement
            .iter()
            .map(|d| (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt())
            .fold(0.0, f64::max);
        let shows_normal = max_u > 0.0 && max_normal > 0.05 * max_u;
        chart
            .draw_series(self.marks.iter().map(|&i| {
                let (radius, colour) = if shows_normal {
                    let share = displacement[i][normal] / max_normal;
                    let colour = if share >= 0.0 { RED_UP } else { BLUE_DOWN };
                    ((2.0 + 5.0 * share.abs().sqrt()).round() as i32, colour)
                } else {
                    (3, palette(3))
                };
                Circle::new((deformed[i][a], deformed[i][b]), radius, colour.filled())
            }))
            .map_err(draw_error)?;
        Ok(())
    }
}

/// One projection of the frame: a caption, axis labels, the ranges in m and the two
/// coordinate axes (0 = x, 1 = y, 2 = z) it shows.
struct View<'a> {
    caption: &'a str,
    labels: (&'a str, &'a str),
    x_range: (f64, f64),
    y_range: (f64, f64),
    axes: (usize, usize),
}

/// Colour of an interface point moving along +normal to a view.
const RED_UP: RGBColor = RGBColor(214, 39, 40);
/// Colour of an interface point moving along -normal to a view.
const BLUE_DOWN: RGBColor = RGBColor(31, 119, 180);

/// Decomposes the graph of `edges` on `n` nodes into trails (walks that use each edge once),
/// starting from odd-degree nodes so that their number stays near the minimum.
fn trails(n: usize, edges: &[(usize, usize)]) -> Vec<Vec<usize>> {
    let mut adjacency: Vec<Vec<(usize, usize)>> = vec![Vec::new(); n];
    for (k, &(a, b)) in edges.iter().enumerate() {
        adjacency[a].push((b, k));
        adjacency[b].push((a, k));
    }
    let mut used = vec![false; edges.len()];
    let mut cursor = vec![0usize; n];
    let mut out = Vec::new();
    let odd_first = (0..n)
        .filter(|&i| !adjacency[i].len().is_multiple_of(2))
        .chain((0..n).filter(|&i| adjacency[i].len().is_multiple_of(2)));
    for start in odd_first.collect::<Vec<_>>() {
        loop {
            let mut trail = vec![start];
            let mut cur = start;
            loop {
                let adj = &adjacency[cur];
                while cursor[cur] < adj.len() && used[adj[cursor[cur]].1] {
                    cursor[cur] += 1;
                }
                if cursor[cur] == adj.len() {
                    break;
                }
                let (next, k) = adj[cursor[cur]];
                used[k] = true;
                trail.push(next);
                cur = next;
            }
            if trail.len() < 2 {
                break;
            }
            out.push(trail);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::eigen::modal_analysis::tests::small_wheel;
    use crate::eigen::{ModesRequest, ModesTarget, modal_analysis};

    #[test]
    fn modes_files_of_a_small_wheel() {
        let request = ModesRequest {
            target: ModesTarget::Lowest(6),
            static_gravity: true,
            ..ModesRequest::default()
        };
        let a = modal_analysis(&small_wheel(), &request).unwrap();
        let dir = tempfile::tempdir().unwrap();
        let files = write_modes_report(
            dir.path(),
            &a,
            None,
            ReportOptions {
                plots: true,
                export_matrices: true,
            },
        )
        .unwrap();
        // modes.json, modes.csv, modes.uff, 6 mode views, static view, K, M and the DOF map.
        assert_eq!(files.len(), 3 + 6 + 1 + 3);
        let json: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(dir.path().join("modes.json")).unwrap())
                .unwrap();
        assert_eq!(json, serde_json::to_value(a.report(None)).unwrap());
        let svg = std::fs::read_to_string(dir.path().join("mode_01.svg")).unwrap();
        assert!(svg.contains("plan view") && svg.contains("Mode 1"));
        let csv = std::fs::read_to_string(dir.path().join("modes.csv")).unwrap();
        assert_eq!(csv.lines().count(), 7);
        let map = std::fs::read_to_string(dir.path().join("dof_map.csv")).unwrap();
        assert_eq!(map.lines().count(), a.system.equation_count() + 1);
    }

    #[test]
    fn trails_cover_every_edge_once() {
        // A square with a diagonal and a pendant edge.
        let edges = [(0, 1), (1, 2), (2, 3), (3, 0), (0, 2), (2, 4)];
        let t = trails(5, &edges);
        let mut seen: Vec<(usize, usize)> = t
            .iter()
            .flat_map(|w| w.windows(2).map(|p| (p[0].min(p[1]), p[0].max(p[1]))))
            .collect();
        seen.sort_unstable();
        let mut expected: Vec<(usize, usize)> =
            edges.iter().map(|&(a, b)| (a.min(b), a.max(b))).collect();
        expected.sort_unstable();
        assert_eq!(seen, expected);
        // Two odd-degree nodes (0 with degree 3, 4 with degree 1): a single trail.
        assert_eq!(t.len(), 1);
    }
}
