//! Argument parsing and dispatch. Each subcommand lives in its own file with its clap `Args`
//! and a `run` function that calls the library and prints a human summary on stdout;
//! diagnostics go to stderr.
//!
//! Around every command that writes files, [`run`] opens the run's outputs
//! ([`RunOutputs`]): before the command starts, its output locations are checked (writable,
//! of the right kind) and its inputs must not be among the files it would write; after it,
//! the run manifest `run.json` is written last. The commands themselves know nothing of it.

mod demo;
mod equilibrium;
mod flags;
mod generate;
mod identify;
mod modes;
mod reduce;
mod simulate;
mod synth;
mod update;

use std::path::PathBuf;

use clap::{Parser, Subcommand};

use enterprise_modal::Result;
use enterprise_modal::report::index_page::{self, RunKind};
use enterprise_modal::report::output::{OutputTarget, RunOutputs};

/// Experimental modal analysis, FE model updating and ride simulation for the Huss
/// Enterprise amusement ride. All quantities are SI unless a flag says otherwise.
#[derive(Debug, Parser)]
#[command(name = "enterprise-modal", version, about, long_about = None)]
pub struct Cli {
    /// Print nothing on stdout except errors (progress and summaries are suppressed).
    #[arg(long, short, global = true)]
    pub quiet: bool,

    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands, in pipeline order.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Identify natural frequencies, damping and mode shapes from an accelerometer CSV.
    Identify(identify::Args),
    /// Generate a synthetic Enterprise-like impulse test (labelled synthetic).
    Synth(synth::Args),
    /// Generate the Enterprise wheel-frame model file.
    Generate(generate::Args),
    /// Natural modes (and static deflection) of a finite-element model.
    Modes(modes::Args),
    /// Run a model update job: tune model parameters until FE modes match measured ones.
    Update(update::Args),
    /// Reduce a model onto its boundary nodes (Guyan / Craig-Bampton) and export it.
    Reduce(reduce::Args),
    /// Simulate the ride sequence: gondola swing and passenger g-forces.
    Simulate(simulate::Args),
    /// Instantaneous equilibrium swing angle, natural frequency and g-forces over the spin angle.
    Equilibrium(equilibrium::Args),
    /// Run the main job on the shipped example data and write all reports.
    Demo(demo::Args),
}

/// Options every subcommand sees.
#[derive(Debug, Clone, Copy)]
pub struct Context {
    /// Suppress the human summary and progress output.
    pub quiet: bool,
}

impl Context {
    /// Prints a line of the human summary unless `--quiet`.
    pub fn say(&self, line: impl AsRef<str>) {
        use std::io::Write;
        if !self.quiet {
            // A closed stdout (`... | head`) is not an error of the analysis; `println!`
            // would panic on it.
            let _ = writeln!(std::io::stdout().lock(), "{}", line.as_ref());
        }
    }
}

/// Runs the parsed command line (`std::env::args` recorded as the command).
pub fn run(cli: Cli) -> Result<()> {
    run_recorded(cli, std::env::args().collect())
}

/// Runs the parsed command line `cli`, recording `argv` (program first) as its command in the
/// run manifest.
pub fn run_recorded(cli: Cli, argv: Vec<String>) -> Result<()> {
    let Some(plan) = plan(&cli.command) else {
        return dispatch(&cli);
    };
    let outputs = RunOutputs::begin(argv.clone(), &plan.targets, &plan.inputs)
        .map_err(|e| flags::name_flags(&cli.command, e))?;
    match dispatch(&cli).and_then(|()| write_index_pages(&cli.command, &plan, &argv)) {
        Ok(()) => {
            outputs.finish()?;
            Ok(())
        }
        Err(e) => {
            outputs.fail(&e);
            Err(e)
        }
    }
}

/// Writes `index.html` into every output directory of a command that has a page, after its
/// results and before the manifest (so the manifest lists the page too).
fn write_index_pages(command: &Command, plan: &Plan, argv: &[String]) -> Result<()> {
    let kind = match command {
        Command::Identify(_) => RunKind::Identify,
        Command::Modes(_) => RunKind::Modes,
        Command::Update(_) => RunKind::Update,
        Command::Reduce(_) => RunKind::Reduce,
        Command::Simulate(_) => RunKind::Simulate,
        Command::Equilibrium(_) => RunKind::Equilibrium,
        Command::Synth(_) | Command::Generate(_) | Command::Demo(_) => return Ok(()),
    };
    let dirs: Vec<PathBuf> = plan
        .targets
        .iter()
        .filter_map(|t| match t {
            OutputTarget::Dir { path, .. } => Some(path.clone()),
            OutputTarget::File { .. } => None,
        })
        .collect();
    // The results (JSON) are in the last directory: `reduce --report-dir` comes after --out.
    let Some(results) = dirs.last() else {
        return Ok(());
    };
    for dir in &dirs {
        index_page::write_run_index(kind, dir, results, argv)?;
    }
    Ok(())
}

/// What a command writes and which inputs it names on the command line.
struct Plan {
    targets: Vec<OutputTarget>,
    inputs: Vec<PathBuf>,
}

/// Names every command writes into its `--out` directory (beside `run.json`).
const IDENTIFY_FILES: &[&str] = &[
    "index.html",
    "modes.json",
    "modes.csv",
    "modes.uff",
    "spectra.csv",
    "frf.csv",
    "*.svg",
];
const MODES_FILES: &[&str] = &[
    "index.html",
    "modes.json",
    "modes.csv",
    "modes.uff",
    "dof_map.csv",
    "stiffness.mtx",
    "mass.mtx",
    "*.svg",
];
const UPDATE_FILES: &[&str] = &["index.html", "updated-model.toml", "update.json", "*.svg"];
const REDUCE_FILES: &[&str] = &[
    "index.html",
    "stiffness.mtx",
    "mass.mtx",
    "damping.mtx",
    "inertia_*.mtx",
    "reduced.dmig",
    "reduced.json",
    "reduction.json",
    "frequencies_*.csv",
    "static.csv",
    "*.svg",
];
const SIMULATE_FILES: &[&str] = &[
    "index.html",
    "ride.csv",
    "ride.json",
    "frame.csv",
    "compare.csv",
    "*.svg",
];
const EQUILIBRIUM_FILES: &[&str] = &["index.html", "equilibrium.csv", "equilibrium.json", "*.svg"];

fn dir(path: &std::path::Path, names: &'static [&'static str]) -> OutputTarget {
    OutputTarget::Dir {
        path: path.to_path_buf(),
        option: "out",
        names,
    }
}

/// The plan of `command`; `None` for one that writes no files itself (`demo` runs other
/// commands, `synth --print-config` prints).
fn plan(command: &Command) -> Option<Plan> {
    let (targets, inputs) = match command {
        Command::Identify(args) => {
            let o = &args.options;
            let out = identify::out_dir(o);
            let inputs = std::iter::once(o.file.clone())
                .chain(o.sensors.clone())
                .collect();
            (vec![dir(&out, IDENTIFY_FILES)], inputs)
        }
        Command::Synth(args) => {
            let out = args.out.as_ref().filter(|_| !args.print_config)?;
            let mut targets = vec![OutputTarget::File {
                path: out.clone(),
                option: "out",
            }];
            targets.push(OutputTarget::File {
                path: synth::params_out(args, out),
                option: "params_out",
            });
            if let Some(p) = &args.sensors_out {
                targets.push(OutputTarget::File {
                    path: p.clone(),
                    option: "sensors_out",
                });
            }
            let inputs = args.config.iter().chain(&args.sensors).cloned().collect();
            (targets, inputs)
        }
        Command::Generate(args) => (
            vec![OutputTarget::File {
                path: args.out.clone(),
                option: "out",
            }],
            args.config.iter().cloned().collect(),
        ),
        Command::Modes(args) => (vec![dir(&args.out, MODES_FILES)], vec![args.model.clone()]),
        Command::Update(args) => (
            vec![dir(&args.out, UPDATE_FILES)],
            std::iter::once(args.job.clone())
                .chain(args.modes_json.clone())
                .collect(),
        ),
        Command::Reduce(args) => {
            let mut targets = vec![dir(&args.out, REDUCE_FILES)];
            if let Some(r) = &args.report_dir {
                targets.push(OutputTarget::Dir {
                    path: r.clone(),
                    option: "report_dir",
                    names: REDUCE_FILES,
                });
            }
            (targets, vec![args.model.clone()])
        }
        Command::Simulate(args) => {
            let mut inputs: Vec<PathBuf> = args.params.iter().cloned().collect();
            if !matches!(args.sequence.as_str(), "paper" | "consistent") {
                inputs.push(PathBuf::from(&args.sequence));
            }
            if let Some(frame) = &args.frame {
                inputs.push(if frame.is_dir() {
                    frame.join(enterprise_modal::report::reduce::SIDECAR_FILE)
                } else {
                    frame.clone()
                });
            }
            (vec![dir(&args.out, SIMULATE_FILES)], inputs)
        }
        Command::Equilibrium(args) => (
            vec![dir(&args.out, EQUILIBRIUM_FILES)],
            args.params.iter().cloned().collect(),
        ),
        Command::Demo(_) => return None,
    };
    Some(Plan { targets, inputs })
}

/// Runs the command; its errors name options by their flags.
fn dispatch(cli: &Cli) -> Result<()> {
    let ctx = Context { quiet: cli.quiet };
    let result = match &cli.command {
        Command::Identify(args) => identify::run(args, ctx),
        Command::Synth(args) => synth::run(args, ctx),
        Command::Generate(args) => generate::run(args, ctx),
        Command::Modes(args) => modes::run(args, ctx),
        Command::Update(args) => update::run(args, ctx),
        Command::Reduce(args) => reduce::run(args, ctx),
        Command::Simulate(args) => simulate::run(args, ctx),
        Command::Equilibrium(args) => equilibrium::run(args, ctx),
        Command::Demo(args) => demo::run(args, ctx),
    };
    result.map_err(|e| flags::name_flags(&cli.command, e))
}
