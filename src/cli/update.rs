//! `enterprise-modal update`: run a model update job. Turns the flags into an
//! [`UpdateRequest`], runs [`update`] with a progress printer, writes the report and prints a
//! summary table. The flags' library names (for error messages) are in [`super::flags`].

use std::path::PathBuf;

use enterprise_modal::Result;
use enterprise_modal::report::update::write_update_report;
use enterprise_modal::update::{
    JobOverrides, Method, Progress, UpdateOutcome, UpdateRequest, update,
};

use super::Context;

/// Arguments of `update`.
#[derive(Debug, clap::Args)]
#[command(
    about = "Tune model parameters (spring stiffnesses, scale factors, masses) until the FE \
             natural frequencies (Hz) and mode shapes match measured ones"
)]
pub struct Args {
    /// The job file (TOML, format enterprise-modal/update-job/v1; see models/UPDATE.md).
    pub job: PathBuf,

    /// Output directory: updated-model.toml, update.json and the SVG figures.
    #[arg(long, value_name = "DIR", default_value = "reports/update")]
    pub out: PathBuf,

    /// Override a start value, `NAME=VALUE` in the parameter's SI unit (repeatable).
    #[arg(long = "start", value_name = "NAME=VALUE", value_parser = parse_assignment)]
    pub start: Vec<(String, f64)>,

    /// Override the optimiser.
    #[arg(long, value_enum)]
    pub method: Option<MethodArg>,

    /// Override the iteration limit.
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u64).range(1..=100000))]
    pub max_iterations: Option<u64>,

    /// Run from the job's own start values only (skip its [[starts]]).
    #[arg(long)]
    pub single_start: bool,

    /// Use this `identify` result (modes.json) instead of the job's `targets.modes_json`
    /// (relative to the working directory; the job's `targets.select` still applies).
    #[arg(long, value_name = "FILE")]
    pub modes_json: Option<PathBuf>,
}

/// Optimiser names on the command line.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum MethodArg {
    /// Levenberg-Marquardt (least squares, analytic Jacobian).
    #[value(name = "levenberg-marquardt")]
    LevenbergMarquardt,
    /// L-BFGS with More-Thuente line search (analytic gradient).
    #[value(name = "lbfgs")]
    Lbfgs,
    /// Nelder-Mead simplex (derivative-free).
    #[value(name = "nelder-mead")]
    NelderMead,
}

fn parse_assignment(s: &str) -> std::result::Result<(String, f64), String> {
    let (name, value) = s
        .split_once('=')
        .ok_or_else(|| format!("expected NAME=VALUE, got `{s}`"))?;
    let v: f64 = value
        .trim()
        .parse()
        .map_err(|_| format!("`{value}` is not a number"))?;
    Ok((name.trim().to_string(), v))
}

fn fmt_opt(v: Option<f64>, f: impl Fn(f64) -> String) -> String {
    v.map_or_else(|| "-".to_string(), f)
}

impl MethodArg {
    fn method(self) -> Method {
        match self {
            Self::LevenbergMarquardt => Method::LevenbergMarquardt,
            Self::Lbfgs => Method::Lbfgs,
            Self::NelderMead => Method::NelderMead,
        }
    }
}

/// The library request of the command line `args`.
fn request(args: &Args) -> UpdateRequest {
    UpdateRequest {
        job: args.job.clone(),
        overrides: JobOverrides {
            modes_json: args.modes_json.clone(),
            start: args.start.clone(),
            method: args.method.map(MethodArg::method),
            max_iterations: args.max_iterations,
            single_start: args.single_start,
        },
    }
}

/// Prints the job and the progress of every run (nothing with `--quiet`).
fn progress_printer(ctx: Context) -> Box<dyn FnMut(&Progress)> {
    Box::new(move |p: &Progress| match p {
        Progress::Job {
            name,
            parameters,
            targets,
            sensors,
            method,
            runs,
            notes,
        } => {
            ctx.say(format!(
                "update job `{name}`: {parameters} parameter(s), {targets} target(s), {sensors} \
                 sensor(s), {method} from {runs} start(s)"
            ));
            for note in notes {
                ctx.say(format!("note: {note}"));
            }
        }
        Progress::Start {
            run,
            runs,
            parameters,
            names,
        } => {
            let values: Vec<String> = names
                .iter()
                .zip(parameters)
                .map(|(n, v)| format!("{n} = {v:.4e}"))
                .collect();
            ctx.say(format!(
                "run {}/{}: start {}",
                run + 1,
                runs,
                values.join(", ")
            ));
        }
        Progress::Iteration {
            iteration,
            cost,
            parameters,
            evaluations,
            ..
        } => {
            let values: Vec<String> = parameters.iter().map(|v| format!("{v:.5e}")).collect();
            ctx.say(format!(
                "  iter {iteration:3}  J = {cost:.4e}  solves {evaluations:3}  [{}]",
                values.join(", ")
            ));
        }
        Progress::Finished { reason, cost, .. } => {
            ctx.say(format!("  done: {reason}; J = {cost:.4e}"));
        }
    })
}

/// Runs `update`.
pub fn run(args: &Args, ctx: Context) -> Result<()> {
    let outcome = update(&request(args), progress_printer(ctx))?;
    let files = write_update_report(&outcome, &args.out)?;
    print_summary(&outcome, ctx);
    ctx.say(format!(
        "wrote {} files to {}",
        files.len(),
        args.out.display()
    ));
    Ok(())
}

/// The result tables: parameters, targets, identifiability, warnings.
fn print_summary(outcome: &UpdateOutcome, ctx: Context) {
    ctx.say(format!(
        "\nbest run {} of {}: J {:.3e} -> {:.3e}, {} iterations, {} eigen solves in total, {:.2} s",
        outcome.best_run + 1,
        outcome.runs.len(),
        outcome.initial_cost,
        outcome.final_cost,
        outcome.runs[outcome.best_run].iterations,
        outcome.evaluations,
        outcome.wall_time_s
    ));
    ctx.say(format!(
        "{:<34} {:>10} {:>10} {:>14} {:>10} {:>14}",
        "parameter", "initial", "final", "bounds", "ratio", "determined"
    ));
    for p in &outcome.parameters {
        ctx.say(format!(
            "{:<34} {:>10.4e} {:>10.4e} {:>14} {:>10.4} {:>14}",
            p.name,
            p.initial,
            p.final_value,
            format!("[{:e}, {:e}]", p.min, p.max),
            p.ratio,
            if p.determined { "yes" } else { "NO" }
        ));
    }
    ctx.say(format!(
        "\n{:<24} {:>9} {:>11} {:>9} {:>11} {:>9} {:>6}  model mode",
        "target", "f (Hz)", "before (Hz)", "error", "after (Hz)", "error", "MAC"
    ));
    for (t, r) in outcome.targets.iter().enumerate() {
        let after_label = r.after.label.clone().unwrap_or_default();
        ctx.say(format!(
            "{:<24} {:>9.4} {:>11} {:>9} {:>11} {:>9} {:>6}  {}",
            r.label,
            r.frequency_hz,
            fmt_opt(r.before.frequency_hz, |f| format!("{f:.4}")),
            fmt_opt(r.before.relative_error, |e| format!("{:+.2}%", 100.0 * e)),
            fmt_opt(r.after.frequency_hz, |f| format!("{f:.4}")),
            fmt_opt(r.after.relative_error, |e| format!("{:+.2}%", 100.0 * e)),
            fmt_opt(r.after.mac, |m| format!("{m:.3}")),
            match r.after.mode {
                Some(j) => format!("{} {after_label}", j + 1),
                None => format!("UNPAIRED (target {})", t + 1),
            }
        ));
    }
    let id = &outcome.identifiability_final;
    ctx.say(format!(
        "\nidentifiability: singular values [{}], condition number {}",
        id.singular_values
            .iter()
            .map(|s| format!("{s:.3e}"))
            .collect::<Vec<_>>()
            .join(", "),
        if id.condition_number.is_finite() {
            format!("{:.3e}", id.condition_number)
        } else {
            "infinite (rank deficient)".to_string()
        }
    ));
    for w in &outcome.warnings {
        ctx.say(format!("warning: {w}"));
    }
}
