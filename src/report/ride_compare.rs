//! The comparison table of a ride run with several models: `compare.csv`, one row per pair of
//! models with the largest differences of swing angle, swing rate, the three g-force
//! components and the frame's axial deflection over all gondolas (points) and samples.

use std::path::{Path, PathBuf};

use super::output::{CsvTable, ensure_dir};
use crate::error::Result;
use crate::sim::run::RideOutcome;

/// File name of the comparison table.
pub const COMPARE_CSV: &str = "compare.csv";

/// Writes `compare.csv` when the ride ran more than one model; returns the paths.
pub fn write_comparison(dir: &Path, outcome: &RideOutcome) -> Result<Vec<PathBuf>> {
    if outcome.differences.is_empty() {
        return Ok(Vec::new());
    }
    ensure_dir(dir)?;
    let mut table = CsvTable::new([
        "pair",
        "theta_max_diff_deg",
        "theta_at_s",
        "theta_gondola",
        "thetadot_max_diff_deg_s",
        "gx_max_diff",
        "gy_max_diff",
        "gz_max_diff",
        "frame_uz_max_diff_mm",
    ]);
    let mut names = Vec::new();
    for d in &outcome.differences {
        names.push(format!("{}-{}", d.a.name(), d.b.name()));
        table.push_row(vec![
            (names.len() - 1) as f64,
            d.theta_deg.value,
            d.theta_deg.t_s,
            d.theta_deg.index as f64,
            d.theta_dot_deg_s.value,
            d.g_force[0].value,
            d.g_force[1].value,
            d.g_force[2].value,
            d.frame_axial_mm.map_or(f64::NAN, |f| f.value),
        ])?;
    }
    // The first column names the pair: CsvTable holds numbers, so put the names in afterwards.
    let text = table.to_csv_string();
    let mut out = String::with_capacity(text.len() + 64);
    for (i, line) in text.lines().enumerate() {
        if i == 0 {
            out.push_str(line);
        } else {
            let rest = line.split_once(',').map_or("", |(_, r)| r);
            out.push_str(&names[i - 1]);
            out.push(',');
            out.push_str(rest);
        }
        out.push('\n');
    }
    let path = dir.join(COMPARE_CSV);
    super::output::write_atomic(&path, out.as_bytes())?;
    Ok(vec![path])
}
