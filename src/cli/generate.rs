//! `enterprise-modal generate`: writes the parametric Enterprise wheel-frame model file.

use std::path::PathBuf;

use enterprise_modal::error::Location;
use enterprise_modal::fe::element::BeamTheory;
use enterprise_modal::fe::enterprise::{EnterpriseConfig, generate};
use enterprise_modal::fe::{AssemblyOptions, System};
use enterprise_modal::report::fe::write_model;
use enterprise_modal::{Error, Result};

use super::Context;

/// Beam theory choice on the command line.
#[derive(Debug, Clone, Copy, clap::ValueEnum)]
pub enum Theory {
    /// Bernoulli-Euler beams.
    EulerBernoulli,
    /// Timoshenko beams (shear deformation and rotary inertia; the default, like ANSYS BEAM188).
    Timoshenko,
}

/// Arguments of `generate`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Model file to write (TOML, format enterprise-modal/model/v1).
    #[arg(long, value_name = "FILE")]
    pub out: PathBuf,
    /// Mesh density: beam elements per boom panel (default 5: 2,783 nodes, 16,698 nominal DOF).
    #[arg(long, value_name = "N")]
    pub mesh: Option<usize>,
    /// Leave out the gondola point masses.
    #[arg(long)]
    pub no_gondolas: bool,
    /// Mass of one gondola in kg (default 194), half on each of the two tips it hangs from.
    #[arg(long, value_name = "KG")]
    pub gondola_mass_kg: Option<f64>,
    /// Beam theory of the welded members.
    #[arg(long, value_enum)]
    pub beam_theory: Option<Theory>,
    /// TOML file with generator settings (any fields of the generator configuration, see
    /// models/README.md); flags given on the command line override it.
    #[arg(long, value_name = "FILE")]
    pub config: Option<PathBuf>,
}

/// Runs `generate`.
pub fn run(args: &Args, ctx: Context) -> Result<()> {
    let mut config = match &args.config {
        Some(path) => {
            let text = enterprise_modal::files::read_text(
                path,
                enterprise_modal::files::TEXT_LIMIT_BYTES,
            )?;
            toml::from_str::<EnterpriseConfig>(&text).map_err(|e| {
                let loc = match e.span() {
                    Some(span) => Location::in_text(path, text.as_bytes(), span.start),
                    None => Location::file(path),
                };
                Error::input(loc, e.message().trim().to_string())
            })?
        }
        None => EnterpriseConfig::default(),
    };
    if let Some(m) = args.mesh {
        config.mesh = m;
    }
    if args.no_gondolas {
        config.gondolas = false;
    }
    if let Some(m) = args.gondola_mass_kg {
        config.gondola_mass_kg = m;
    }
    if let Some(t) = args.beam_theory {
        config.beam_theory = match t {
            Theory::EulerBernoulli => BeamTheory::EulerBernoulli,
            Theory::Timoshenko => BeamTheory::Timoshenko,
        };
    }
    let model = generate(&config)?;
    let system = System::build(&model, &AssemblyOptions::default())?;
    let s = system.stats();
    write_model(&args.out, &model)?;
    ctx.say(format!("wrote {}", args.out.display()));
    ctx.say(format!(
        "  {} nodes ({} nominal DOF), {} beam and {} bar elements, {} point masses; {} equations with the hub fixed",
        s.nodes,
        s.nominal_dofs,
        s.beams,
        s.bars,
        s.point_masses,
        s.equations
    ));
    ctx.say(format!(
        "  frame mass {:.0} kg, gondolas {}",
        system.structural_mass_kg(),
        if config.gondolas {
            format!("{} x {} kg", config.booms, config.gondola_mass_kg)
        } else {
            "left out".to_string()
        }
    ));
    Ok(())
}
