//! Reports of `update`: the updated model file, `update.json` (schema
//! `enterprise-modal/update/v1`) and SVG figures: convergence history, parameter paths, MAC
//! matrices before and after, frequency comparison.
//!
//! `update.json` keys (units in the names):
//! - `schema`, `job` (name, file, model origin, method, parameters tuned), `status`
//!   (`converged`, `reason`, `iterations`, `evaluations`, `wall_time_s`);
//! - `parameters[]`: `name`, `unit`, `initial`, `final`, `min`, `max`, `scaling`, `ratio`,
//!   `at_bound`, `determined`;
//! - `targets[]`: `label`, `frequency_hz`, `nodal_diameter`, `before` / `after` with
//!   `model_frequency_hz`, `relative_error`, `mac` (subspace MAC of the pair, null without a
//!   shape), `single_mac`, `mode` (0-based), `label`, `cluster_size`;
//! - `objective`: `initial`, `final`, `history[]` of the best run (`iteration`, `cost`,
//!   `best_cost`, `parameters`, `evaluations`);
//! - `runs[]`: every starting point with its start, final values, cost, iterations, reason;
//! - `identifiability`: `initial` / `final` with `singular_values`, `condition_number` (null
//!   when infinite, `rank_deficient` true), `column_norms`, `insensitive`, `weak_directions`;
//!   `residuals` (row labels) and `sensitivity_final` (`d r / d x`, scaled variables);
//! - `degenerate_pairings[]`: targets sharing one degenerate model pair and the split
//!   sensitivity per parameter (the evidence when a split is not reachable);
//! - `modes_before` / `modes_after`: model frequencies, labels, MAC matrix `[target][mode]`;
//! - `warnings`, `notes`, `files`.

use std::path::{Path, PathBuf};

use plotters::prelude::*;

use crate::report::svg::SvgWriter;
use serde::Serialize;

use crate::error::Result;
use crate::fe::model_file::model_to_toml;
use crate::report::output::{ensure_dir, write_atomic, write_json};
use crate::report::plot::{
    Chart, LABEL_FONT_PX, Series, SeriesStyle, TICK_FONT_PX, TITLE_FONT_PX, draw_error, palette,
    render_grid,
};
use crate::update::driver::{PairedState, UpdateOutcome};
use crate::update::identifiability::Identifiability;
use crate::update::job::ModelOrigin;

/// Schema string of `update.json`.
pub const SCHEMA: &str = "enterprise-modal/update/v1";

/// File name of the updated model.
pub const UPDATED_MODEL_FILE: &str = "updated-model.toml";

#[derive(Serialize)]
struct Document<'a> {
    schema: &'static str,
    job: JobSection<'a>,
    status: StatusSection<'a>,
    parameters: Vec<ParameterEntry<'a>>,
    targets: Vec<TargetEntry<'a>>,
    objective: ObjectiveSection<'a>,
    runs: &'a [crate::update::driver::RunSummary],
    identifiability: IdentifiabilitySection<'a>,
    degenerate_pairings: &'a [crate::update::driver::DegeneratePairing],
    modes_before: &'a crate::update::driver::ModeSummary,
    modes_after: &'a crate::update::driver::ModeSummary,
    warnings: &'a [String],
    failed_evaluations: &'a [crate::update::objective::FailedEvaluation],
    notes: &'a [String],
    files: Vec<String>,
}

#[derive(Serialize)]
struct JobSection<'a> {
    name: &'a str,
    file: String,
    description: &'a str,
    model: String,
    method: &'a str,
    equations: usize,
    modes_per_evaluation: usize,
    fixed_parameters: &'a std::collections::BTreeMap<String, f64>,
    sensors: &'a [crate::update::sensors::ResolvedSensor],
}

#[derive(Serialize)]
struct StatusSection<'a> {
    converged: bool,
    reason: &'a str,
    best_run: usize,
    iterations: u64,
    evaluations: usize,
    wall_time_s: f64,
}

#[derive(Serialize)]
struct ParameterEntry<'a> {
    name: &'a str,
    unit: &'a Option<String>,
    initial: f64,
    #[serde(rename = "final")]
    final_value: f64,
    min: f64,
    max: f64,
    scaling: crate::update::parametrisation::Scaling,
    ratio: f64,
    at_bound: bool,
    determined: bool,
}

#[derive(Serialize)]
struct PairEntry<'a> {
    mode: Option<usize>,
    model_frequency_hz: Option<f64>,
    relative_error: Option<f64>,
    mac: Option<f64>,
    single_mac: Option<f64>,
    label: &'a Option<String>,
    cluster_size: usize,
}

impl<'a> From<&'a PairedState> for PairEntry<'a> {
    fn from(p: &'a PairedState) -> Self {
        Self {
            mode: p.mode,
            model_frequency_hz: p.frequency_hz,
            relative_error: p.relative_error,
            mac: p.mac,
            single_mac: p.single_mac,
            label: &p.label,
            cluster_size: p.cluster_size,
        }
    }
}

#[derive(Serialize)]
struct TargetEntry<'a> {
    label: &'a str,
    source: &'a str,
    frequency_hz: f64,
    nodal_diameter: Option<usize>,
    has_shape: bool,
    frequency_weight: f64,
    mac_weight: f64,
    before: PairEntry<'a>,
    after: PairEntry<'a>,
}

#[derive(Serialize)]
struct ObjectiveSection<'a> {
    initial: f64,
    #[serde(rename = "final")]
    final_value: f64,
    history: &'a [crate::update::problem::IterationRecord],
}

#[derive(Serialize)]
struct IdentifiabilityEntry<'a> {
    singular_values: &'a [f64],
    condition_number: Option<f64>,
    rank_deficient: bool,
    column_norms: &'a [f64],
    insensitive: &'a [String],
    weak_directions: &'a [crate::update::identifiability::WeakDirection],
    rcond: f64,
}

impl<'a> From<&'a Identifiability> for IdentifiabilityEntry<'a> {
    fn from(i: &'a Identifiability) -> Self {
        Self {
            singular_values: &i.singular_values,
            condition_number: i.condition_number.is_finite().then_some(i.condition_number),
            rank_deficient: !i.condition_number.is_finite(),
            column_norms: &i.column_norms,
            insensitive: &i.insensitive,
            weak_directions: &i.weak_directions,
            rcond: i.rcond,
        }
    }
}

#[derive(Serialize)]
struct IdentifiabilitySection<'a> {
    parameters: &'a [String],
    initial: IdentifiabilityEntry<'a>,
    #[serde(rename = "final")]
    final_value: IdentifiabilityEntry<'a>,
    residuals: &'a [String],
    sensitivity_final: &'a [Vec<f64>],
}

/// Writes the updated model, `update.json` and the figures into `out_dir`; returns the
/// paths written.
pub fn write_update_report(outcome: &UpdateOutcome, out_dir: &Path) -> Result<Vec<PathBuf>> {
    ensure_dir(out_dir)?;
    let mut files = Vec::new();
    let model_path = out_dir.join(UPDATED_MODEL_FILE);
    write_atomic(
        &model_path,
        model_to_toml(&outcome.updated_model).as_bytes(),
    )?;
    files.push(model_path);

    let figures: [(&str, String); 5] = [
        ("convergence.svg", convergence_svg(outcome)?),
        ("parameters.svg", parameters_svg(outcome)?),
        (
            "mac-before.svg",
            mac_svg(outcome, false, "MAC before the update")?,
        ),
        (
            "mac-after.svg",
            mac_svg(outcome, true, "MAC after the update")?,
        ),
        ("frequencies.svg", frequencies_svg(outcome)?),
    ];
    for (name, svg) in &figures {
        let p = out_dir.join(name);
        write_atomic(&p, svg.as_bytes())?;
        files.push(p);
    }

    let mut file_names: Vec<String> = files
        .iter()
        .filter_map(|p| p.file_name().map(|n| n.to_string_lossy().into_owned()))
        .collect();
    file_names.push("update.json".into());
    let json_path = out_dir.join("update.json");
    write_json(&json_path, &document(outcome, file_names))?;
    files.push(json_path);
    Ok(files)
}

/// The `update.json` document of `outcome`, listing `files`.
fn document(outcome: &UpdateOutcome, files: Vec<String>) -> Document<'_> {
    let best = &outcome.runs[outcome.best_run];
    let setup = &outcome.setup;
    Document {
        schema: SCHEMA,
        job: JobSection {
            name: &outcome.job,
            file: setup.file.display().to_string(),
            description: &setup.description,
            model: match &setup.origin {
                ModelOrigin::File(p) => format!("file {}", p.display()),
                ModelOrigin::Generator(_) => "Enterprise generator".to_string(),
            },
            method: &outcome.method,
            equations: outcome.equations,
            modes_per_evaluation: outcome.modes_per_evaluation,
            fixed_parameters: &setup.fixed_parameters,
            sensors: &setup.sensors,
        },
        status: StatusSection {
            converged: best.converged,
            reason: &best.reason,
            best_run: outcome.best_run,
            iterations: best.iterations,
            evaluations: outcome.evaluations,
            wall_time_s: outcome.wall_time_s,
        },
        parameters: outcome
            .parameters
            .iter()
            .map(|p| ParameterEntry {
                name: &p.name,
                unit: &p.unit,
                initial: p.initial,
                final_value: p.final_value,
                min: p.min,
                max: p.max,
                scaling: p.scaling,
                ratio: p.ratio,
                at_bound: p.at_bound,
                determined: p.determined,
            })
            .collect(),
        targets: outcome
            .targets
            .iter()
            .map(|t| TargetEntry {
                label: &t.label,
                source: &t.source,
                frequency_hz: t.frequency_hz,
                nodal_diameter: t.nodal_diameter,
                has_shape: t.has_shape,
                frequency_weight: t.frequency_weight,
                mac_weight: t.mac_weight,
                before: (&t.before).into(),
                after: (&t.after).into(),
            })
            .collect(),
        objective: ObjectiveSection {
            initial: outcome.initial_cost,
            final_value: outcome.final_cost,
            history: &best.history,
        },
        runs: &outcome.runs,
        identifiability: IdentifiabilitySection {
            parameters: &outcome.identifiability_final.parameters,
            initial: (&outcome.identifiability_initial).into(),
            final_value: (&outcome.identifiability_final).into(),
            residuals: &outcome.residual_labels,
            sensitivity_final: &outcome.sensitivity_final,
        },
        degenerate_pairings: &outcome.degenerate_pairings,
        modes_before: &outcome.modes_before,
        modes_after: &outcome.modes_after,
        warnings: &outcome.warnings,
        failed_evaluations: &outcome.failed_evaluations,
        notes: &outcome.notes,
        files,
    }
}

/// Objective against iteration for every run (log scale).
pub fn convergence_svg(outcome: &UpdateOutcome) -> Result<String> {
    let mut chart = Chart::new(
        format!("Convergence ({})", outcome.method),
        "iteration (-)",
        "objective J (-)",
    )
    .with_log_y();
    for (i, run) in outcome.runs.iter().enumerate() {
        let pts: Vec<(f64, f64)> = run
            .history
            .iter()
            .map(|h| (h.iteration as f64, h.best_cost.min(h.cost).max(1e-300)))
            .collect();
        let label = if i == outcome.best_run {
            format!("start {} (best)", i + 1)
        } else {
            format!("start {}", i + 1)
        };
        chart = chart.with_series(
            Series::line(label, pts)
                .with_style(SeriesStyle::LineAndPoints)
                .with_color(i),
        );
    }
    chart.to_svg(820, 480)
}

/// One panel per parameter: its value (absolute, in the parameter's unit) against iteration
/// for every run; `update.json` has the ratio to the start (`parameters[].ratio`).
pub fn parameters_svg(outcome: &UpdateOutcome) -> Result<String> {
    let charts: Vec<Chart> = outcome
        .parameters
        .iter()
        .enumerate()
        .map(|(k, p)| {
            let unit = p.unit.clone().unwrap_or_else(|| "-".into());
            let mut c = Chart::new(p.name.clone(), "iteration (-)", format!("value ({unit})"));
            for (i, run) in outcome.runs.iter().enumerate() {
                let pts: Vec<(f64, f64)> = run
                    .history
                    .iter()
                    .map(|h| (h.iteration as f64, h.parameters[k]))
                    .collect();
                c = c.with_series(
                    Series::line(format!("start {}", i + 1), pts)
                        .with_style(SeriesStyle::LineAndPoints)
                        .with_color(i),
                );
            }
            c
        })
        .collect();
    let columns = charts.len().min(2);
    let rows = charts.len().div_ceil(columns) as u32;
    render_grid(&charts, columns, 1000, 360 * rows)
}

fn mac_colour(v: f64) -> RGBColor {
    // White (0) to dark blue (1).
    let v = v.clamp(0.0, 1.0);
    let lerp = |a: f64, b: f64| (a + (b - a) * v).round() as u8;
    RGBColor(lerp(255.0, 8.0), lerp(255.0, 48.0), lerp(255.0, 107.0))
}

/// Heat map of the MAC between targets (rows) and model modes (columns), numbers in the
/// cells; the paired cell of each target is outlined.
pub fn mac_svg(outcome: &UpdateOutcome, after: bool, title: &str) -> Result<String> {
    let modes = if after {
        &outcome.modes_after
    } else {
        &outcome.modes_before
    };
    let n_t = outcome.targets.len();
    let n_m = modes.frequencies_hz.len();
    let any_shape = outcome.targets.iter().any(|t| t.has_shape);
    let (w, h) = (
        (160 + 62 * n_m as u32).max(520),
        (150 + 44 * n_t as u32).max(300),
    );
    let mut svg = String::new();
    {
        let root = SvgWriter::with_string(&mut svg, (w, h)).into_drawing_area();
        root.fill(&WHITE).map_err(draw_error)?;
        let caption = if any_shape {
            title.to_string()
        } else {
            format!(
                "{title}: the targets carry no mode shapes (pairing by frequency and nodal diameter)"
            )
        };
        let mut chart = ChartBuilder::on(&root)
            .caption(caption, ("sans-serif", TITLE_FONT_PX))
            .margin(10)
            .x_label_area_size(70)
            .y_label_area_size(140)
            .build_cartesian_2d(0.0..n_m as f64, 0.0..n_t as f64)
            .map_err(draw_error)?;
        let freq = modes.frequencies_hz.clone();
        let labels: Vec<String> = outcome.targets.iter().map(|t| t.label.clone()).collect();
        let x_fmt = move |v: &f64| {
            let j = v.floor() as usize;
            if (v - v.floor() - 0.5).abs() < 1e-6 && j < freq.len() {
                format!("{} {:.2}", j + 1, freq[j])
            } else {
                String::new()
            }
        };
        let y_fmt = move |v: &f64| {
            let t = v.floor() as usize;
            if (v - v.floor() - 0.5).abs() < 1e-6 && t < labels.len() {
                labels[labels.len() - 1 - t].clone()
            } else {
                String::new()
            }
        };
        chart
            .configure_mesh()
            .disable_mesh()
            .x_labels(2 * n_m + 1)
            .y_labels(2 * n_t + 1)
            .x_label_formatter(&x_fmt)
            .y_label_formatter(&y_fmt)
            .x_desc("model mode (number, Hz)")
            .y_desc("target")
            .axis_desc_style(("sans-serif", LABEL_FONT_PX))
            .label_style(("sans-serif", TICK_FONT_PX))
            .draw()
            .map_err(draw_error)?;
        for t in 0..n_t {
            let row = (n_t - 1 - t) as f64;
            for j in 0..n_m {
                let v = modes.mac_matrix.get(t).and_then(|r| r.get(j)).copied();
                let (fill, text) = match v {
                    Some(v) if v.is_finite() => (mac_colour(v), format!("{v:.2}")),
                    _ => (RGBColor(240, 240, 240), "-".to_string()),
                };
                let x = j as f64;
                chart
                    .draw_series(std::iter::once(Rectangle::new(
                        [(x, row), (x + 1.0, row + 1.0)],
                        fill.filled(),
                    )))
                    .map_err(draw_error)?;
                let text_colour = if v.is_some_and(|v| v > 0.55) {
                    WHITE
                } else {
                    BLACK
                };
                chart
                    .draw_series(std::iter::once(Text::new(
                        text,
                        (x + 0.3, row + 0.62),
                        ("sans-serif", TICK_FONT_PX).into_font().color(&text_colour),
                    )))
                    .map_err(draw_error)?;
            }
            let pair = if after {
                &outcome.targets[t].after
            } else {
                &outcome.targets[t].before
            };
            if let Some(j) = pair.mode {
                let x = j as f64;
                chart
                    .draw_series(std::iter::once(Rectangle::new(
                        [(x + 0.03, row + 0.03), (x + 0.97, row + 0.97)],
                        ShapeStyle::from(&palette(1)).stroke_width(3),
                    )))
                    .map_err(draw_error)?;
            }
        }
        root.present().map_err(draw_error)?;
    }
    Ok(svg)
}

/// Grouped bars per target: measured, model before, model after (Hz), with the relative
/// errors written above the model bars.
pub fn frequencies_svg(outcome: &UpdateOutcome) -> Result<String> {
    let n = outcome.targets.len();
    let fmax = outcome
        .targets
        .iter()
        .flat_map(|t| {
            [
                Some(t.frequency_hz),
                t.before.frequency_hz,
                t.after.frequency_hz,
            ]
        })
        .flatten()
        .fold(0.0_f64, f64::max)
        .max(1e-3);
    let mut svg = String::new();
    {
        let root =
            SvgWriter::with_string(&mut svg, ((180 * n as u32).max(640), 480)).into_drawing_area();
        root.fill(&WHITE).map_err(draw_error)?;
        let mut chart = ChartBuilder::on(&root)
            .caption(
                "Natural frequencies: measured and model",
                ("sans-serif", TITLE_FONT_PX),
            )
            .margin(12)
            .x_label_area_size(60)
            .y_label_area_size(70)
            .build_cartesian_2d(0.0..n as f64, 0.0..1.22 * fmax)
            .map_err(draw_error)?;
        let labels: Vec<String> = outcome.targets.iter().map(|t| t.label.clone()).collect();
        let x_fmt = move |v: &f64| {
            let t = v.floor() as usize;
            if (v - v.floor() - 0.5).abs() < 1e-6 && t < labels.len() {
                labels[t].clone()
            } else {
                String::new()
            }
        };
        chart
            .configure_mesh()
            .disable_x_mesh()
            .x_labels(2 * n + 1)
            .x_label_formatter(&x_fmt)
            .x_desc("target")
            .y_desc("frequency (Hz)")
            .axis_desc_style(("sans-serif", LABEL_FONT_PX))
            .label_style(("sans-serif", TICK_FONT_PX))
            .draw()
            .map_err(draw_error)?;
        let series: [(&str, usize); 3] = [("measured", 7), ("model before", 0), ("model after", 1)];
        for (s, (name, colour)) in series.iter().enumerate() {
            let bars: Vec<(f64, f64, Option<f64>)> = outcome
                .targets
                .iter()
                .enumerate()
                .filter_map(|(t, tr)| {
                    let (f, err) = match s {
                        0 => (Some(tr.frequency_hz), None),
                        1 => (tr.before.frequency_hz, tr.before.relative_error),
                        _ => (tr.after.frequency_hz, tr.after.relative_error),
                    };
                    f.map(|f| (t as f64 + 0.12 + 0.26 * s as f64, f, err))
                })
                .collect();
            let colour = palette(*colour);
            chart
                .draw_series(
                    bars.iter().map(|&(x, f, _)| {
                        Rectangle::new([(x, 0.0), (x + 0.24, f)], colour.filled())
                    }),
                )
                .map_err(draw_error)?
                .label(*name)
                .legend(move |(x, y)| {
                    Rectangle::new([(x, y - 5), (x + 14, y + 5)], colour.filled())
                });
            chart
                .draw_series(bars.iter().filter_map(|&(x, f, err)| {
                    err.map(|e| {
                        Text::new(
                            format!("{:+.1}%", 100.0 * e),
                            (x - 0.02, f + 0.04 * fmax),
                            ("sans-serif", TICK_FONT_PX - 3),
                        )
                    })
                }))
                .map_err(draw_error)?;
        }
        chart
            .configure_series_labels()
            .label_font(("sans-serif", TICK_FONT_PX))
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .position(SeriesLabelPosition::UpperLeft)
            .draw()
            .map_err(draw_error)?;
        root.present().map_err(draw_error)?;
    }
    Ok(svg)
}
