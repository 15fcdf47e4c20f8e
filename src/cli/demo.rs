//! `enterprise-modal demo`: the whole pipeline on the shipped example data.
//!
//! The demo is a script of ordinary subcommands: each step is parsed from the same argument
//! text a user would type (shown on stdout) and run through the same code, so the demo can
//! never drift from what the commands really do.

use std::path::{Path, PathBuf};
use std::time::Instant;

use clap::Parser;

use enterprise_modal::report::index_page::{self, DemoStep, RunKind};
use enterprise_modal::report::update::UPDATED_MODEL_FILE;
use enterprise_modal::{Error, Result};

use super::{Cli, Context};

/// Arguments of `demo`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Directory for all reports (one sub-directory per step).
    #[arg(long, default_value = "reports/demo")]
    pub out: PathBuf,

    /// Repository root holding `measurements/` and `models/` (default: the current directory
    /// if it has them, else the source tree this binary was built from).
    #[arg(long)]
    pub root: Option<PathBuf>,
}

/// Runs `demo`.
pub fn run(args: &Args, ctx: Context) -> Result<()> {
    let root = find_root(args.root.as_deref())?;
    let data = |p: &str| root.join(p).display().to_string();
    let out = |p: &str| args.out.join(p).display().to_string();
    let steps: Vec<(&str, Vec<String>)> = vec![
        (
            "identify the modes of the shipped (synthetic) jump test",
            vec![
                "identify".into(),
                data("measurements/enterprise-synthetic-jump.csv"),
                "--sensors".into(),
                data("measurements/enterprise-sensors.toml"),
                "--out".into(),
                out("identify"),
            ],
        ),
        (
            "natural modes and static gravity deflection of the hub-fixed wheel-frame model",
            vec![
                "modes".into(),
                data("models/enterprise-wheel.toml"),
                "--count".into(),
                "20".into(),
                "--static".into(),
                "--out".into(),
                out("fe-modes"),
            ],
        ),
        (
            "update the main-beam stiffnesses against the identified modes",
            vec![
                "update".into(),
                data("models/update-synthetic.toml"),
                "--modes-json".into(),
                out("identify/modes.json"),
                "--out".into(),
                out("update"),
            ],
        ),
        (
            "reduce the updated model onto its 22 boundary nodes (load-dependent Ritz)",
            vec![
                "reduce".into(),
                out(&format!("update/{UPDATED_MODEL_FILE}")),
                "--out".into(),
                out("reduced"),
            ],
        ),
        (
            "instantaneous equilibrium over the spin angle",
            vec![
                "equilibrium".into(),
                "--lift".into(),
                "0,30,60,76,90".into(),
                "--out".into(),
                out("equilibrium"),
            ],
        ),
        (
            "the flexible multibody ride (consistent sequence): rigid gondolas on the flexible \
             frame of the reduced model just built, next to the analytical and rigid models",
            vec![
                "simulate".into(),
                "--sequence".into(),
                "consistent".into(),
                "--frame".into(),
                out("reduced/reduced.json"),
                "--compare".into(),
                "--out".into(),
                out("ride"),
            ],
        ),
    ];

    let total = Instant::now();
    let mut done = Vec::new();
    for (i, (what, argv)) in steps.iter().enumerate() {
        ctx.say(format!(
            "\n== step {}/{}: {what}\n$ enterprise-modal {}",
            i + 1,
            steps.len(),
            argv.join(" ")
        ));
        let start = Instant::now();
        let mut full = vec!["enterprise-modal".to_string()];
        if ctx.quiet {
            full.push("--quiet".into());
        }
        full.extend(argv.iter().cloned());
        let cli = Cli::try_parse_from(&full).map_err(|e| {
            Error::analysis(format!("demo step {} has invalid arguments: {e}", i + 1))
        })?;
        super::run_recorded(cli, full)?;
        let seconds = start.elapsed().as_secs_f64();
        ctx.say(format!("   ({seconds:.2} s)"));
        done.push(demo_step(what, argv, &args.out, seconds));
    }
    let page = index_page::write_demo_index(&args.out, &done)?;
    ctx.say(format!("\nwrote {}", page.display()));
    ctx.say(format!(
        "\ndemo finished in {:.1} s; reports in {}",
        total.elapsed().as_secs_f64(),
        args.out.display()
    ));
    Ok(())
}

/// A finished step as the demo page shows it: its `--out` directory relative to `out`.
fn demo_step(what: &str, argv: &[String], out: &Path, seconds: f64) -> DemoStep {
    let dir = argv
        .iter()
        .position(|a| a == "--out")
        .and_then(|i| argv.get(i + 1))
        .map(|d| {
            Path::new(d)
                .strip_prefix(out)
                .map_or_else(|_| d.clone(), |rel| rel.display().to_string())
        })
        .unwrap_or_default();
    let kind = match argv.first().map(String::as_str) {
        Some("identify") => Some(RunKind::Identify),
        Some("modes") => Some(RunKind::Modes),
        Some("update") => Some(RunKind::Update),
        Some("reduce") => Some(RunKind::Reduce),
        Some("simulate") => Some(RunKind::Simulate),
        Some("equilibrium") => Some(RunKind::Equilibrium),
        _ => None,
    };
    DemoStep {
        description: what.to_string(),
        command: argv.to_vec(),
        dir,
        kind,
        seconds,
    }
}

/// The directory that holds the shipped `measurements/` and `models/`.
fn find_root(given: Option<&Path>) -> Result<PathBuf> {
    let has_data = |p: &Path| p.join("measurements").is_dir() && p.join("models").is_dir();
    if let Some(root) = given {
        return if has_data(root) {
            Ok(root.to_path_buf())
        } else {
            Err(Error::parameter(
                "--root",
                format!(
                    "`{}` has no measurements/ and models/ directories",
                    root.display()
                ),
            ))
        };
    }
    let cwd = PathBuf::from(".");
    if has_data(&cwd) {
        return Ok(cwd);
    }
    let source = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    if has_data(&source) {
        return Ok(source);
    }
    Err(Error::parameter(
        "--root",
        "cannot find the shipped measurements/ and models/; run from the repository root or \
         pass --root DIR",
    ))
}
