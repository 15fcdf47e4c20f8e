//! `enterprise-modal modes`: natural modes (and static deflection) of a model file.

use std::path::PathBuf;
use std::time::Instant;

use enterprise_modal::eigen::modal_analysis::{
    ModesAnalysis, ModesRequest, ModesTarget, modal_analysis,
};
use enterprise_modal::fe::model_file::read_model;
use enterprise_modal::report::fe::{ReportOptions, write_modes_report};
use enterprise_modal::{Error, Result};

use super::Context;

/// Arguments of `modes`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Model file (TOML, format enterprise-modal/model/v1).
    #[arg(value_name = "MODEL")]
    pub model: PathBuf,
    /// Number of lowest modes to compute.
    #[arg(long, default_value_t = 20, conflicts_with = "band")]
    pub count: usize,
    /// Compute every mode in a frequency band LO:HI, in Hz (for example 0:10).
    #[arg(long, value_name = "LO:HI")]
    pub band: Option<String>,
    /// Shift in Hz for the lowest-mode search (sigma = sign(f) (2 pi f)^2); the default just
    /// below zero also finds rigid-body modes.
    #[arg(long, value_name = "HZ", allow_hyphen_values = true)]
    pub shift: Option<f64>,
    /// Leave out the group `gondolas` (the gondola point masses).
    #[arg(long)]
    pub no_gondolas: bool,
    /// Leave out a group of elements, masses, springs or supports (repeatable), for example
    /// `bearing` for the free-floating frame.
    #[arg(long, value_name = "GROUP")]
    pub exclude: Vec<String>,
    /// Set a model parameter, NAME=VALUE in SI units (repeatable), for example
    /// main_beam_torsion_n_m_per_rad=2e7; `inf` means rigid.
    #[arg(long, value_name = "NAME=VALUE")]
    pub set: Vec<String>,
    /// Also solve the static gravity load case (the model's gravity_m_s2).
    #[arg(long = "static")]
    pub static_gravity: bool,
    /// Also write K and M (MatrixMarket) and the DOF map.
    #[arg(long)]
    pub export_matrices: bool,
    /// Do not draw the SVG views.
    #[arg(long)]
    pub no_plots: bool,
    /// Lanczos block size (1..=16; default 4). Larger blocks help with many repeated modes.
    #[arg(long, value_name = "N")]
    pub block_size: Option<usize>,
    /// Lanczos basis size before a restart (default: 2 x count + 2 x block size, at least
    /// 8 x block size).
    #[arg(long, value_name = "N")]
    pub basis_size: Option<usize>,
    /// Output directory.
    #[arg(long, value_name = "DIR", default_value = "reports/fe-modes")]
    pub out: PathBuf,
}

fn parse_band(s: &str) -> Result<(f64, f64)> {
    let bad = || {
        Error::parameter(
            "--band",
            format!("expected LO:HI in Hz with 0 <= LO < HI, got `{s}`"),
        )
    };
    let (lo, hi) = s.split_once(':').ok_or_else(bad)?;
    let lo: f64 = lo.trim().parse().map_err(|_| bad())?;
    let hi: f64 = hi.trim().parse().map_err(|_| bad())?;
    if !(lo >= 0.0 && hi > lo && hi.is_finite()) {
        return Err(bad());
    }
    Ok((lo, hi))
}

fn parse_set(s: &str) -> Result<(String, f64)> {
    let bad = || {
        Error::parameter(
            "--set",
            format!("expected NAME=VALUE with a number (or inf), got `{s}`"),
        )
    };
    let (name, value) = s.split_once('=').ok_or_else(bad)?;
    let value: f64 = value.trim().parse().map_err(|_| bad())?;
    Ok((name.trim().to_string(), value))
}

/// Runs `modes`.
pub fn run(args: &Args, ctx: Context) -> Result<()> {
    let start = Instant::now();
    let (model, source) = read_model(&args.model)?;
    let read_s = start.elapsed().as_secs_f64();
    let request = request(args)?;
    let analysis = modal_analysis(&model, &request).map_err(|e| source.locate(e))?;
    let t = Instant::now();
    let files = write_modes_report(
        &args.out,
        &analysis,
        Some(&args.model),
        ReportOptions {
            plots: !args.no_plots,
            export_matrices: args.export_matrices,
        },
    )?;
    let write_s = t.elapsed().as_secs_f64();
    print_summary(args, &analysis, &ctx);
    let t = analysis.timings;
    ctx.say(format!(
        "time: read {read_s:.3} s, assemble {:.3} s, eigen {:.3} s, post {:.3} s, static {:.3} s, write {write_s:.3} s",
        t.assembly_s, t.eigen_s, t.post_processing_s, t.static_s
    ));
    ctx.say(format!(
        "wrote {} files to {}",
        files.len(),
        args.out.display()
    ));
    Ok(())
}

/// The modal analysis the flags ask for.
fn request(args: &Args) -> Result<ModesRequest> {
    let target = match &args.band {
        Some(b) => {
            let (low_hz, high_hz) = parse_band(b)?;
            ModesTarget::Band { low_hz, high_hz }
        }
        None => ModesTarget::Lowest(args.count),
    };
    let mut exclude_groups = args.exclude.clone();
    if args.no_gondolas && !exclude_groups.iter().any(|g| g == "gondolas") {
        exclude_groups.push("gondolas".into());
    }
    Ok(ModesRequest {
        target,
        shift_hz: args.shift,
        exclude_groups,
        parameters: args
            .set
            .iter()
            .map(|s| parse_set(s))
            .collect::<Result<_>>()?,
        static_gravity: args.static_gravity,
        block_size: args.block_size,
        basis_size: args.basis_size,
    })
}

/// The terminal lines: model size, warnings, the mode table, the Sturm check and the static
/// deflection.
fn print_summary(args: &Args, analysis: &ModesAnalysis, ctx: &Context) {
    let s = analysis.system.stats();
    ctx.say(format!(
        "{}: {} nodes, {} equations ({} beams, {} bars, {} point masses){}",
        args.model.display(),
        s.nodes,
        s.equations,
        s.beams,
        s.bars,
        s.point_masses,
        if analysis.excluded_groups.is_empty() {
            String::new()
        } else {
            format!(", without {}", analysis.excluded_groups.join(", "))
        }
    ));
    // Diagnostics go to stderr, so `--quiet` does not hide them.
    for w in analysis.warnings() {
        eprintln!("warning: {w}");
    }
    for n in &analysis.modes.notes {
        ctx.say(format!("note: {n}"));
    }
    ctx.say(" mode  frequency_hz  kind");
    let f = analysis.modes.frequencies_hz();
    for (j, freq) in f.iter().enumerate() {
        let label = analysis
            .classifications
            .as_ref()
            .map(|c| c[j].label.clone())
            .unwrap_or_default();
        ctx.say(format!("{:5}  {:12.4}  {label}", j + 1, freq));
    }
    if let Some(st) = &analysis.modes.sturm {
        ctx.say(format!(
            "Sturm check: {} eigenvalues counted, {} returned{} -> {}",
            st.counted(),
            st.returned,
            if st.known_beyond > 0 {
                format!(" (+{} of a cut cluster)", st.known_beyond)
            } else {
                String::new()
            },
            if st.passed() {
                "no mode missed"
            } else {
                "MODES MISSED"
            }
        ));
    }
    ctx.say(format!(
        "max residual {:.1e}",
        analysis.modes.max_residual()
    ));
    if let Some(st) = analysis.static_report() {
        if let Some(mean) = st.interface_mean_along_gravity_m {
            ctx.say(format!(
                "static gravity load of the supported model (M g on its free DOFs): interface points move {:.3} mm along g; largest translation {:.3} mm at node {}",
                mean * 1e3,
                st.max_translation_m * 1e3,
                st.max_translation_node
            ));
        } else {
            ctx.say(format!(
                "static gravity load of the supported model (M g on its free DOFs): largest translation {:.3} mm at node {}",
                st.max_translation_m * 1e3,
                st.max_translation_node
            ));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn band_and_set_parsing() {
        assert_eq!(parse_band("0:10").unwrap(), (0.0, 10.0));
        assert!(parse_band("10:1").is_err());
        assert!(parse_band("x").is_err());
        assert_eq!(parse_set("a=inf").unwrap().1, f64::INFINITY);
        assert!(parse_set("a").is_err());
        assert!(parse_set("a=b").unwrap_err().to_string().contains("--set"));
    }
}
