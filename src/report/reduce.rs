//! Files of the `reduce` command: the exported reduced model (MatrixMarket `K`, `M`, `C` and
//! the `enterprise-modal/reduced/v1` sidecar, see `models/REDUCED.md`; the reader is
//! [`crate::reduce::file`], re-exported here), and the reduction-error report (JSON, CSV, SVG
//! convergence plot, terminal table).
//!
//! The matrices are written first and the sidecar last, each atomically, so a reader that
//! finds a sidecar also finds complete matrices.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use faer::Mat;
use faer::sparse::{SparseColMat, Triplet};
use serde::Serialize;

use crate::error::{Error, Result};
use crate::reduce::ReducedModel;
use crate::reduce::RitzSummary;
use crate::reduce::check::{FrequencyCase, MethodSummary, ReducedFrequencies, StaticCase};
use crate::reduce::export::MatrixFiles;
use crate::reduce::request::{ReduceOutcome, StudyOutcome};
use crate::reduce::{Frame, Method};
use crate::report::matrix_market::{self, Symmetry};
use crate::report::output::{CsvTable, ensure_dir, write_atomic, write_json};
use crate::report::plot::{Chart, Series, SeriesStyle, render_grid};

pub use crate::reduce::file::{SIDECAR_FILE, read_reduced_model};

/// Schema of the reduction report.
pub const REPORT_FORMAT: &str = "enterprise-modal/reduction-check/v1";

fn dense_to_sparse(a: &Mat<f64>) -> Result<SparseColMat<usize, f64>> {
    let mut t = Vec::new();
    for j in 0..a.ncols() {
        for i in 0..a.nrows() {
            let v = a[(i, j)];
            if v != 0.0 {
                t.push(Triplet::new(i, j, v));
            }
        }
    }
    SparseColMat::try_new_from_triplets(a.nrows(), a.ncols(), &t)
        .map_err(|e| Error::analysis(format!("cannot build sparse matrix: {e:?}")))
}

/// Writes `model` into `dir` (created if needed): `stiffness.mtx`, `mass.mtx`, `damping.mtx`
/// (if the model has damping), the Nastran deck `reduced.dmig` ([`crate::report::dmig`]) and
/// the sidecar [`SIDECAR_FILE`], last. Returns the paths.
pub fn write_reduced_model(dir: &Path, model: &ReducedModel) -> Result<Vec<PathBuf>> {
    ensure_dir(dir)?;
    let sidecar = model.to_sidecar(&MatrixFiles::default());
    let header = |what: &str, unit: &str| {
        format!(
            "enterprise-modal reduced model ({}): {what}, {unit}\n\
             rows/columns: {} boundary DOFs then {} modal DOFs, order and units in {SIDECAR_FILE}",
            model.method.label(),
            sidecar.boundary_dof_count,
            sidecar.modal_dof_count
        )
    };
    let mut written = Vec::new();
    let mut write = |file: &str, matrix: &Mat<f64>, comment: String| -> Result<()> {
        let path = dir.join(file);
        matrix_market::write_sparse(
            &path,
            dense_to_sparse(matrix)?.as_ref(),
            Symmetry::Symmetric,
            &comment,
        )?;
        written.push(path);
        Ok(())
    };
    write(
        &sidecar.matrices.stiffness,
        &model.stiffness,
        header("stiffness", "N/m, N/rad, N m/rad"),
    )?;
    write(
        &sidecar.matrices.mass,
        &model.mass,
        header("mass", "kg, kg m, kg m^2"),
    )?;
    if let (Some(file), Some(d)) = (&sidecar.matrices.damping, &model.damping) {
        write(
            file,
            &d.matrix,
            header(
                &format!("modal damping, ratio {} of every elastic mode", d.ratio),
                "N s/m, N s/rad, N m s/rad",
            ),
        )?;
    }
    if let (Some(info), Some(inertia)) = (&sidecar.inertia, &model.inertia) {
        for (file, j) in info
            .translational_mass_files
            .iter()
            .zip(&inertia.translational_mass)
        {
            let path = dir.join(file);
            matrix_market::write_sparse(
                &path,
                dense_to_sparse(j)?.as_ref(),
                Symmetry::General,
                &header(
                    &format!(
                        "nodal translational mass seen through T, J_{} (inertia invariant)",
                        file.trim_start_matches("inertia_").trim_end_matches(".mtx")
                    ),
                    "kg",
                ),
            )?;
            written.push(path);
        }
    }
    let path = dir.join(crate::report::dmig::DMIG_FILE);
    crate::report::dmig::write_dmig(&path, model)?;
    written.push(path);
    let path = dir.join(SIDECAR_FILE);
    write_json(&path, &sidecar)?;
    written.push(path);
    Ok(written)
}

/// The reduction-error report (`reduction.json`).
#[derive(Debug, Clone, Serialize)]
pub struct ReductionReport {
    /// [`REPORT_FORMAT`].
    pub format: String,
    /// Source model file.
    pub model_file: String,
    /// The exported reduction's method.
    pub exported_method: Method,
    /// Boundary DOFs.
    pub boundary_dof_count: usize,
    /// Boundary nodes.
    pub boundary_node_count: usize,
    /// Equations of the full free frame.
    pub full_equations: usize,
    /// Groups left out of the reduction.
    pub excluded_groups: Vec<String>,
    /// The Ritz vector generation of the exported reduction (Ritz method only).
    pub ritz: Option<RitzSummary>,
    /// The errors of every method of the study: largest error over the first 10 and 20
    /// elastic modes per case and the reduced model's highest frequency.
    pub summary: Vec<MethodSummary>,
    /// Frequency comparison.
    pub frequency_cases: Vec<FrequencyCase>,
    /// Static deflection check (of the exported reduction).
    pub static_cases: Vec<StaticCase>,
    /// Wall-clock time per step, s.
    pub timings_s: BTreeMap<String, f64>,
    /// Notes.
    pub notes: Vec<String>,
}

impl ReductionReport {
    /// The report of a `reduce` run of `model_file` on `frame`, with its error `study` and
    /// the wall-clock `timings_s` of every step.
    pub fn new(
        model_file: &str,
        frame: &Frame,
        outcome: &ReduceOutcome,
        study: &StudyOutcome,
        timings_s: BTreeMap<String, f64>,
    ) -> Self {
        Self {
            format: REPORT_FORMAT.into(),
            model_file: model_file.to_string(),
            exported_method: outcome.reduced.method,
            boundary_dof_count: frame.boundary.dof_count(),
            boundary_node_count: frame.boundary.nodes.len(),
            full_equations: frame.system.equation_count(),
            excluded_groups: frame.excluded_groups.clone(),
            ritz: outcome.ritz.clone(),
            summary: study.summary.clone(),
            frequency_cases: study.cases.clone(),
            static_cases: study.statics.clone(),
            timings_s,
            notes: outcome.reduced.notes.clone(),
        }
    }
}

fn method_short(m: Method) -> String {
    match m {
        Method::Guyan => "Guyan".into(),
        Method::CraigBampton { modes } => format!("CB {modes}"),
        Method::CraigBamptonCoupled { modes, .. } => format!("CBc {modes}"),
        Method::Ritz {
            vectors,
            band_modes: 0,
        } => format!("LDR {vectors}"),
        Method::Ritz {
            vectors,
            band_modes,
        } => format!("LDR {vectors}+{band_modes}"),
    }
}

fn method_key(m: Method) -> String {
    match m {
        Method::Guyan => "guyan".into(),
        Method::CraigBampton { modes } => format!("cb{modes}"),
        Method::CraigBamptonCoupled { modes, .. } => format!("cbc{modes}"),
        Method::Ritz {
            vectors,
            band_modes,
        } => format!("ritz{vectors}_{band_modes}"),
    }
}

/// The frequency comparison of one case as a terminal table.
pub fn frequency_table(case: &FrequencyCase) -> String {
    let mut out = String::new();
    let _ = writeln!(
        out,
        "{} ({}): full model {} DOF, {} rigid-body mode(s)",
        case.name, case.description, case.full_dofs, case.full_rigid_body_modes
    );
    let _ = write!(out, "{:>5} {:>10}", "mode", "full Hz");
    for r in &case.reduced {
        let _ = write!(
            out,
            " {:>18}",
            format!("{} ({} DOF)", method_short(r.method), r.dofs)
        );
    }
    out.push('\n');
    let rigid = case.full_rigid_body_modes;
    for (i, f) in case.full_hz.iter().enumerate() {
        let _ = write!(out, "{:>5} {:>10.4}", i + 1, f);
        for r in &case.reduced {
            let cell = if i < rigid {
                match r.frequencies_hz.get(i) {
                    Some(x) if i < r.rigid_body_modes => format!("{x:.4}"),
                    _ => "-".into(),
                }
            } else {
                let e = i - rigid;
                match (
                    r.frequencies_hz.get(r.rigid_body_modes + e),
                    r.elastic_relative_errors.get(e),
                ) {
                    (Some(x), Some(err)) => format!("{x:.4} {:+.2}%", 100.0 * err),
                    _ => "-".into(),
                }
            };
            let _ = write!(out, " {cell:>18}");
        }
        out.push('\n');
    }
    out
}

pub use crate::reduce::check::max_error;

/// The study summary as a terminal table: one row per method, per case the largest error over
/// the first 10 and 20 elastic modes and the reduced model's highest frequency.
pub fn summary_table(summary: &[MethodSummary]) -> String {
    let mut out = String::new();
    let Some(first) = summary.first() else {
        return out;
    };
    let _ = write!(out, "{:<52} {:>6}", "method", "extra");
    for c in &first.cases {
        let _ = write!(
            out,
            " {:>11} {:>11} {:>10}",
            format!("{} 1-10", short_case(&c.case)),
            format!("{} 1-20", short_case(&c.case)),
            "max Hz"
        );
    }
    out.push('\n');
    for m in summary {
        let _ = write!(out, "{:<52} {:>6}", m.method.label(), m.modal_dofs);
        for c in &m.cases {
            let _ = write!(
                out,
                " {:>10.3}% {:>10.3}% {:>10.1}",
                100.0 * c.max_error_first_10,
                100.0 * c.max_error_first_20,
                c.highest_frequency_hz
            );
        }
        out.push('\n');
    }
    out
}

fn short_case(name: &str) -> &str {
    match name {
        "hub_fixed" => "hub",
        "as_modelled" => "model",
        other => other,
    }
}

/// Writes `reduction.json`, `frequencies_<case>.csv`, `static.csv` and `convergence.svg`
/// into `dir` (created if needed). Returns the paths.
pub fn write_reduction_report(dir: &Path, report: &ReductionReport) -> Result<Vec<PathBuf>> {
    ensure_dir(dir)?;
    let mut written = Vec::new();
    let path = dir.join("reduction.json");
    write_json(&path, report)?;
    written.push(path);
    for case in &report.frequency_cases {
        let mut header = vec!["elastic_mode".to_string(), "full_hz".to_string()];
        for r in &case.reduced {
            let k = method_key(r.method);
            header.push(format!("{k}_hz"));
            header.push(format!("{k}_error_percent"));
        }
        let mut table = CsvTable::new(header);
        let rigid = case.full_rigid_body_modes;
        for (e, f) in case.full_hz[rigid..].iter().enumerate() {
            let mut row = vec![(e + 1) as f64, *f];
            for r in &case.reduced {
                row.push(
                    r.frequencies_hz
                        .get(r.rigid_body_modes + e)
                        .copied()
                        .unwrap_or(f64::NAN),
                );
                row.push(
                    r.elastic_relative_errors
                        .get(e)
                        .map_or(f64::NAN, |x| 100.0 * x),
                );
            }
            table.push_row(row)?;
        }
        let path = dir.join(format!("frequencies_{}.csv", case.name));
        table.write(&path)?;
        written.push(path);
    }
    if !report.static_cases.is_empty() {
        let mut text = String::from(
            "case,node,name,full_ux_m,full_uy_m,full_uz_m,reduced_ux_m,reduced_uy_m,reduced_uz_m\n",
        );
        for case in &report.static_cases {
            for n in &case.nodes {
                let _ = writeln!(
                    text,
                    "{},{},{},{},{},{},{},{},{}",
                    case.name,
                    n.node,
                    n.name.as_deref().unwrap_or(""),
                    n.full_m[0],
                    n.full_m[1],
                    n.full_m[2],
                    n.reduced_m[0],
                    n.reduced_m[1],
                    n.reduced_m[2]
                );
            }
        }
        let path = dir.join("static.csv");
        write_atomic(&path, text.as_bytes())?;
        written.push(path);
    }
    if !report.frequency_cases.is_empty() {
        let path = dir.join("convergence.svg");
        write_atomic(
            &path,
            convergence_svg(&report.frequency_cases, 20)?.as_bytes(),
        )?;
        written.push(path);
    }
    Ok(written)
}

/// Floor of the error axis, %: errors below it (exact to rounding) are drawn on it.
const ERROR_FLOOR_PERCENT: f64 = 1e-5;

/// Largest relative frequency error (%, log scale) over the first 10 and the first `modes`
/// elastic modes against the DOFs added to the boundary, one chart per case: Guyan and
/// Craig-Bampton with the lowest fixed-interface modes as lines, every other method (the
/// Ritz bases, coupled selection) as points.
pub fn convergence_svg(cases: &[FrequencyCase], modes: usize) -> Result<String> {
    let charts: Vec<Chart> = cases
        .iter()
        .map(|case| {
            let max_m = case
                .reduced
                .iter()
                .map(|r| r.method.modal_dofs())
                .max()
                .unwrap_or(0) as f64;
            let mut chart = Chart::new(
                format!("Reduction error, {} frame", case.name.replace('_', "-")),
                "DOFs added to the boundary (0 = Guyan)",
                "largest |f_reduced - f_full| / f_full (%)",
            )
            .with_log_y()
            .with_x_range(0.0, max_m.max(1.0))
            // Beside the plot: inside, the legend of up to eleven series hid the Craig-Bampton
            // curves it describes.
            .with_legend_outside();
            let err = |r: &ReducedFrequencies, n: usize| {
                (100.0 * max_error(r, n)).max(ERROR_FLOOR_PERCENT)
            };
            let classical = |r: &&ReducedFrequencies| {
                matches!(r.method, Method::Guyan | Method::CraigBampton { .. })
            };
            for (k, n) in [(0, 10.min(modes)), (1, modes)] {
                let line: Vec<(f64, f64)> = case
                    .reduced
                    .iter()
                    .filter(classical)
                    .map(|r| (r.method.modal_dofs() as f64, err(r, n)))
                    .collect();
                chart = chart.with_series(
                    Series::line(format!("Craig-Bampton, lowest modes: modes 1-{n}"), line)
                        .with_style(SeriesStyle::LineAndPoints)
                        .with_color(k),
                );
                for (j, r) in case.reduced.iter().filter(|r| !classical(r)).enumerate() {
                    chart = chart.with_series(
                        Series::points(
                            format!("{}: modes 1-{n}", r.method.label()),
                            vec![(r.method.modal_dofs() as f64, err(r, n))],
                        )
                        .with_color(2 + 2 * j + k)
                        .with_size(5),
                    );
                }
            }
            chart.with_series(
                Series::line("1 %", vec![(0.0, 1.0), (max_m.max(1.0), 1.0)])
                    .with_color(7)
                    .with_size(1),
            )
        })
        .collect();
    // One column: each chart keeps the full width beside its long legend labels.
    render_grid(&charts, 1, 1200, 480 * charts.len() as u32)
}
