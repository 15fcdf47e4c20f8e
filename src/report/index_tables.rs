//! The key tables of each command's `index.html`, read back from the JSON results the run
//! has just written (so the page shows exactly what the files say).
//!
//! A field that a result does not have (an older schema, an optional part of the analysis)
//! is shown as `-`; a result file that is missing or not JSON makes the whole set of tables
//! unavailable, and the page says why.

use std::path::Path;

use serde_json::Value;

use super::index_page::{RunKind, Table};

/// The key tables of a run of `kind` whose results are in `dir`, or why they cannot be read.
pub fn key_tables(kind: RunKind, dir: &Path) -> Result<Vec<Table>, String> {
    let read = |name: &str| read_json(&dir.join(name));
    Ok(match kind {
        RunKind::Identify => vec![identified_modes(&read("modes.json")?)],
        RunKind::Modes => fe_modes(&read("modes.json")?),
        RunKind::Update => update_tables(&read("update.json")?),
        RunKind::Reduce => vec![reduction_summary(&read("reduction.json")?)],
        RunKind::Simulate => ride_tables(&read("ride.json")?),
        RunKind::Equilibrium => vec![equilibrium_table(&read("equilibrium.json")?)],
    })
}

fn read_json(path: &Path) -> Result<Value, String> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| format!("cannot read `{}`: {e}", path.display()))?;
    serde_json::from_str(&text).map_err(|e| format!("`{}` is not JSON: {e}", path.display()))
}

/// The value at a `/`-separated path of keys and array indices.
fn at<'a>(v: &'a Value, path: &str) -> Option<&'a Value> {
    v.pointer(&format!("/{path}"))
}

fn items<'a>(v: &'a Value, path: &str) -> &'a [Value] {
    at(v, path)
        .and_then(Value::as_array)
        .map_or(&[], Vec::as_slice)
}

/// A number with `digits` significant digits, or `-`.
fn num(v: Option<&Value>, digits: usize) -> String {
    v.and_then(Value::as_f64)
        .map_or_else(|| "-".to_string(), |x| significant(x, digits))
}

/// A number times `scale` (e.g. a ratio as a percentage) with `digits` significant digits.
fn scaled(v: Option<&Value>, scale: f64, digits: usize) -> String {
    v.and_then(Value::as_f64)
        .map_or_else(|| "-".to_string(), |x| significant(x * scale, digits))
}

fn text(v: Option<&Value>) -> String {
    match v {
        Some(Value::String(s)) => s.clone(),
        Some(Value::Null) | None => "-".to_string(),
        Some(Value::Bool(b)) => if *b { "yes" } else { "no" }.to_string(),
        Some(Value::Array(a)) if a.is_empty() => "-".to_string(),
        Some(Value::Array(a)) => a
            .iter()
            .map(|x| text(Some(x)))
            .collect::<Vec<_>>()
            .join(" "),
        Some(other) => other.to_string(),
    }
}

/// `x` with `digits` significant digits, in fixed notation unless very large or small.
pub fn significant(x: f64, digits: usize) -> String {
    if !x.is_finite() {
        return x.to_string();
    }
    if x == 0.0 {
        return "0".to_string();
    }
    let magnitude = x.abs().log10().floor() as i32;
    if !(-4..9).contains(&magnitude) {
        return format!("{:.*e}", digits.saturating_sub(1), x);
    }
    let decimals = (digits as i32 - 1 - magnitude).max(0) as usize;
    format!("{x:.decimals$}")
}

fn identified_modes(doc: &Value) -> Table {
    let rows = items(doc, "modes")
        .iter()
        .enumerate()
        .map(|(i, m)| {
            vec![
                (i + 1).to_string(),
                num(m.get("frequency_hz"), 5),
                num(m.get("frequency_std_hz"), 2),
                scaled(m.get("damping_ratio"), 100.0, 3),
                scaled(m.get("damping_std"), 100.0, 2),
                text(at(m, "estimator/frequency")),
                num(m.get("mpc"), 3),
                text(m.get("nodal_diameter")),
                text(m.get("flags")),
            ]
        })
        .collect();
    Table {
        caption: "Identified modes (modes.json; flags explained in its flag_meanings)".into(),
        header: [
            "mode",
            "frequency (Hz)",
            "std (Hz)",
            "damping (%)",
            "std (%)",
            "estimator",
            "MPC",
            "nodal diameter",
            "flags",
        ]
        .map(String::from)
        .to_vec(),
        rows,
    }
}

fn fe_modes(doc: &Value) -> Vec<Table> {
    let rows = items(doc, "modes")
        .iter()
        .map(|m| {
            vec![
                text(m.get("mode")),
                num(m.get("frequency_hz"), 5),
                text(at(m, "classification/kind")),
                text(at(m, "classification/nodal_diameters")),
                num(at(m, "classification/purity"), 3),
            ]
        })
        .collect();
    let mut tables = vec![Table {
        caption: "Natural modes of the model (modes.json)".into(),
        header: [
            "mode",
            "frequency (Hz)",
            "kind",
            "nodal diameters",
            "purity",
        ]
        .map(String::from)
        .to_vec(),
        rows,
    }];
    let points = items(doc, "static_gravity/interface_points");
    if !points.is_empty() {
        tables.push(Table {
            caption: "Static gravity deflection of the interface points (modes.json \
                      static_gravity)"
                .into(),
            header: ["point", "angle (deg)", "ux (mm)", "uy (mm)", "uz (mm)"]
                .map(String::from)
                .to_vec(),
            rows: points
                .iter()
                .map(|p| {
                    vec![
                        text(p.get("name")),
                        num(p.get("angle_deg"), 3),
                        scaled(at(p, "values/0"), 1e3, 4),
                        scaled(at(p, "values/1"), 1e3, 4),
                        scaled(at(p, "values/2"), 1e3, 4),
                    ]
                })
                .collect(),
        });
    }
    tables
}

fn update_tables(doc: &Value) -> Vec<Table> {
    let status = format!(
        "converged: {}, {} iterations, {} evaluations",
        text(at(doc, "status/converged")),
        text(at(doc, "status/iterations")),
        text(at(doc, "status/evaluations"))
    );
    let parameters = Table {
        caption: format!("Parameters (update.json; {status})"),
        header: [
            "parameter",
            "unit",
            "initial",
            "final",
            "final / initial",
            "at bound",
            "determined",
        ]
        .map(String::from)
        .to_vec(),
        rows: items(doc, "parameters")
            .iter()
            .map(|p| {
                vec![
                    text(p.get("name")),
                    text(p.get("unit")),
                    num(p.get("initial"), 4),
                    num(p.get("final"), 4),
                    num(p.get("ratio"), 4),
                    text(p.get("at_bound")),
                    text(p.get("determined")),
                ]
            })
            .collect(),
    };
    let targets = Table {
        caption: "Targets: measured against model frequencies before and after".into(),
        header: [
            "target",
            "measured (Hz)",
            "before (Hz)",
            "error before (%)",
            "after (Hz)",
            "error after (%)",
            "MAC after",
        ]
        .map(String::from)
        .to_vec(),
        rows: items(doc, "targets")
            .iter()
            .map(|t| {
                vec![
                    text(t.get("label")),
                    num(t.get("frequency_hz"), 5),
                    num(at(t, "before/model_frequency_hz"), 5),
                    scaled(at(t, "before/relative_error"), 100.0, 3),
                    num(at(t, "after/model_frequency_hz"), 5),
                    scaled(at(t, "after/relative_error"), 100.0, 3),
                    num(at(t, "after/mac"), 3),
                ]
            })
            .collect(),
    };
    vec![parameters, targets]
}

/// A reduction method as the summary names it (`ritz 15 vectors`, `craig-bampton 20 modes`).
fn method_name(m: Option<&Value>) -> String {
    let Some(Value::Object(fields)) = m else {
        return text(m);
    };
    let mut parts = vec![text(fields.get("method"))];
    // Sizes that are zero (no band modes) say nothing.
    let said = |(k, v): &(&String, &Value)| k.as_str() != "method" && v.as_f64() != Some(0.0);
    for (key, value) in fields.iter().filter(said) {
        parts.push(format!("{} {}", text(Some(value)), key.replace('_', " ")));
    }
    parts.join(", ")
}

fn reduction_summary(doc: &Value) -> Table {
    let case_error = |s: &Value, case: &str, key: &str| {
        let c = items(s, "cases")
            .iter()
            .find(|c| c.get("case").and_then(Value::as_str) == Some(case));
        scaled(c.and_then(|c| c.get(key)), 100.0, 3)
    };
    Table {
        caption: format!(
            "Reduction methods against the full model; exported: {} ({} boundary DOF)",
            method_name(doc.get("exported_method")),
            text(doc.get("boundary_dof_count"))
        ),
        header: [
            "method",
            "extra DOF",
            "free, modes 1-10 (max error %)",
            "free, 1-20 (%)",
            "hub-fixed, 1-10 (%)",
            "hub-fixed, 1-20 (%)",
        ]
        .map(String::from)
        .to_vec(),
        rows: items(doc, "summary")
            .iter()
            .map(|s| {
                vec![
                    method_name(s.get("method")),
                    text(s.get("modal_dofs")),
                    case_error(s, "free", "max_error_first_10"),
                    case_error(s, "free", "max_error_first_20"),
                    case_error(s, "hub_fixed", "max_error_first_10"),
                    case_error(s, "hub_fixed", "max_error_first_20"),
                ]
            })
            .collect(),
    }
}

fn ride_tables(doc: &Value) -> Vec<Table> {
    // One row per model run; a single-model run has its extremes at the top level.
    let models: Vec<&Value> = match items(doc, "models") {
        [] => vec![doc],
        many => many.iter().collect(),
    };
    let extreme = |m: &Value, q: &str, end: &str| {
        let e = at(m, &format!("extremes/ride/{q}/{end}"));
        format!(
            "{} (t = {} s)",
            num(e.and_then(|e| e.get("value")), 4),
            num(e.and_then(|e| e.get("t_s")), 4)
        )
    };
    let mut tables = vec![Table {
        caption: "Extremes over the whole ride, over all gondolas".into(),
        header: [
            "model",
            "theta min (deg)",
            "theta max (deg)",
            "gx min (g)",
            "gx max (g)",
            "gz min (g)",
            "gz max (g)",
        ]
        .map(String::from)
        .to_vec(),
        rows: models
            .iter()
            .map(|m| {
                vec![
                    text(m.get("model")),
                    extreme(m, "theta_deg", "min"),
                    extreme(m, "theta_deg", "max"),
                    extreme(m, "gx", "min"),
                    extreme(m, "gx", "max"),
                    extreme(m, "gz", "min"),
                    extreme(m, "gz", "max"),
                ]
            })
            .collect(),
    }];
    let comparison = items(doc, "comparison");
    if !comparison.is_empty() {
        tables.push(Table {
            caption: "Largest differences between the models (compare.csv)".into(),
            header: [
                "models",
                "theta (deg)",
                "theta rate (deg/s)",
                "gx (g)",
                "gy (g)",
                "gz (g)",
                "frame along the wheel axis (mm)",
            ]
            .map(String::from)
            .to_vec(),
            rows: comparison
                .iter()
                .map(|c| {
                    vec![
                        format!("{} - {}", text(c.get("a")), text(c.get("b"))),
                        num(at(c, "theta_deg/value"), 3),
                        num(at(c, "theta_dot_deg_s/value"), 3),
                        num(at(c, "g_force/0/value"), 3),
                        num(at(c, "g_force/1/value"), 3),
                        num(at(c, "g_force/2/value"), 3),
                        num(at(c, "frame_axial_mm/value"), 3),
                    ]
                })
                .collect(),
        });
    }
    tables
}

fn equilibrium_table(doc: &Value) -> Table {
    let range = |v: &Value, key: &str, digits: usize| {
        let values: Vec<f64> = items(v, key).iter().filter_map(Value::as_f64).collect();
        let lo = values.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        if values.is_empty() {
            "-".to_string()
        } else {
            format!("{} .. {}", significant(lo, digits), significant(hi, digits))
        }
    };
    Table {
        caption: "Equilibrium over the spin angle, per lift angle (range over the turn)".into(),
        header: [
            "lift (deg)",
            "swing angle (deg)",
            "natural frequency (Hz)",
            "gx (g)",
            "gz (g)",
        ]
        .map(String::from)
        .to_vec(),
        rows: items(doc, "lifts")
            .iter()
            .map(|l| {
                vec![
                    num(l.get("psi_deg"), 3),
                    range(l, "theta_eq_deg", 4),
                    range(l, "omega_n_hz", 4),
                    range(l, "gx_eq", 3),
                    range(l, "gz_eq", 4),
                ]
            })
            .collect(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn significant_digits() {
        assert_eq!(significant(1.598042514, 5), "1.5980");
        assert_eq!(significant(0.0205162, 3), "0.0205");
        assert_eq!(significant(17241788.93, 4), "17241789");
        assert_eq!(significant(3.0e10, 3), "3.00e10");
        assert_eq!(significant(-2.9e-11, 2), "-2.9e-11");
        assert_eq!(significant(0.0, 3), "0");
    }

    #[test]
    fn identify_table_reads_the_modes_json_fields() {
        let doc: Value = serde_json::from_str(
            r#"{"modes":[{"frequency_hz":1.598042,"frequency_std_hz":0.00274,
                "damping_ratio":0.020516,"damping_std":0.00205,
                "estimator":{"frequency":"ssi_cov"},"mpc":0.9992,"nodal_diameter":1,
                "flags":["close_pair","ssi_only"]}]}"#,
        )
        .unwrap();
        let t = identified_modes(&doc);
        assert_eq!(
            t.rows,
            vec![vec![
                "1",
                "1.5980",
                "0.0027",
                "2.05",
                "0.21",
                "ssi_cov",
                "0.999",
                "1",
                "close_pair ssi_only"
            ]]
        );
    }

    #[test]
    fn missing_fields_show_as_dashes() {
        let doc: Value = serde_json::from_str(r#"{"modes":[{}]}"#).unwrap();
        let t = identified_modes(&doc);
        assert_eq!(t.rows[0][1], "-");
        assert_eq!(t.rows[0][8], "-");
        assert_eq!(t.rows[0].len(), t.header.len());
    }

    #[test]
    fn reduction_methods_are_named_with_their_sizes() {
        let m: Value =
            serde_json::from_str(r#"{"method":"ritz","vectors":15,"band_modes":0}"#).unwrap();
        assert_eq!(method_name(Some(&m)), "ritz, 15 vectors");
        let m: Value =
            serde_json::from_str(r#"{"method":"ritz","vectors":48,"band_modes":21}"#).unwrap();
        assert_eq!(method_name(Some(&m)), "ritz, 21 band modes, 48 vectors");
    }
}
