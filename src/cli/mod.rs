//! Argument parsing and dispatch. Each subcommand lives in its own file with its clap `Args`
//! and a `run` function that calls the library and prints a human summary on stdout;
//! diagnostics go to stderr.

mod demo;
mod equilibrium;
mod generate;
mod identify;
mod modes;
mod reduce;
mod simulate;
mod synth;
mod update;

use clap::{Parser, Subcommand};

use enterprise_modal::Result;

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
        if !self.quiet {
            println!("{}", line.as_ref());
        }
    }
}

/// Runs the parsed command line.
pub fn run(cli: Cli) -> Result<()> {
    let ctx = Context { quiet: cli.quiet };
    match &cli.command {
        Command::Identify(args) => identify::run(args, ctx),
        Command::Synth(args) => synth::run(args, ctx),
        Command::Generate(args) => generate::run(args, ctx),
        Command::Modes(args) => modes::run(args, ctx),
        Command::Update(args) => update::run(args, ctx),
        Command::Reduce(args) => reduce::run(args, ctx),
        Command::Simulate(args) => simulate::run(args, ctx),
        Command::Equilibrium(args) => equilibrium::run(args, ctx),
        Command::Demo(args) => demo::run(args, ctx),
    }
}
