//! `enterprise-modal equilibrium`: instantaneous equilibrium swing angle, natural frequency
//! and g-force over the spin angle for several lifts (paper fig. 5, 6, 7).

use std::path::PathBuf;

use enterprise_modal::report::ride::{summarise_curves, write_equilibrium_report};
use enterprise_modal::sim::RideParameters;
use enterprise_modal::sim::equilibrium::equilibrium_sweep;
use enterprise_modal::{Error, Result};

use super::Context;

/// Arguments of `equilibrium`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Lift angles psi in degrees, comma separated.
    #[arg(
        long = "lift-deg",
        visible_alias = "lift",
        value_delimiter = ',',
        default_value = "0,30,60,76,90",
        value_name = "DEG,..."
    )]
    pub lift_deg: Vec<f64>,

    /// Number of steps of the spin angle phi over one turn (0 to 360 deg).
    #[arg(long, default_value_t = 360, value_name = "N")]
    pub spin_steps: usize,

    /// Ride parameter TOML file (default: the built-in models/ride/enterprise.toml).
    #[arg(long, value_name = "FILE")]
    pub params: Option<PathBuf>,

    /// Spin rate Omega in rad/s, overriding the parameter file.
    #[arg(long, value_name = "RAD_S")]
    pub spin_rate_rad_s: Option<f64>,

    /// Output directory.
    #[arg(long, default_value = "reports/equilibrium", value_name = "DIR")]
    pub out: PathBuf,
}

/// Runs `equilibrium`.
pub fn run(args: &Args, ctx: Context) -> Result<()> {
    let mut params = match &args.params {
        Some(p) => RideParameters::read(p)?,
        None => RideParameters::default(),
    };
    if let Some(w) = args.spin_rate_rad_s {
        params.omega_rad_s = w;
        params
            .validate()
            .map_err(|e| Error::parameter("--spin-rate-rad-s", e.to_string()))?;
    }
    if args.lift_deg.is_empty() {
        return Err(Error::parameter(
            "--lift-deg",
            "give at least one lift angle",
        ));
    }
    if let Some(bad) = args
        .lift_deg
        .iter()
        .find(|x| !x.is_finite() || x.abs() > 360.0)
    {
        return Err(Error::parameter(
            "--lift-deg",
            format!("lift angles must be finite degrees in [-360, 360], got {bad}"),
        ));
    }
    if !(1..=100_000).contains(&args.spin_steps) {
        return Err(Error::parameter(
            "--spin-steps",
            format!("must be in 1..=100000, got {}", args.spin_steps),
        ));
    }
    let lifts: Vec<f64> = args.lift_deg.iter().map(|d| d.to_radians()).collect();
    let curves = equilibrium_sweep(&params, &lifts, args.spin_steps)?;
    let written = write_equilibrium_report(&args.out, &params, &curves)?;
    ctx.say(format!(
        "instantaneous equilibrium (eq. 9, 11, 13): Omega = {} rad/s, R = {} m, L = {} m, \
         omega_0 = {:.4} Hz, {} spin steps",
        params.omega_rad_s,
        params.r_m,
        params.l_m,
        params.omega_0_rad_s() / std::f64::consts::TAU,
        args.spin_steps
    ));
    for s in summarise_curves(&curves) {
        ctx.say(format!(
            "  psi = {:>5.1} deg: theta_eq {:.2} to {:.2} deg, omega_n {:.3} to {:.3} Hz \
             ({:.3} to {:.3} omega_0), Gz_eq {:.3} to {:.3}",
            s.psi_deg,
            s.theta_eq_deg[0],
            s.theta_eq_deg[1],
            s.omega_n_hz[0],
            s.omega_n_hz[1],
            s.omega_n_over_omega_0[0],
            s.omega_n_over_omega_0[1],
            s.gz_eq[0],
            s.gz_eq[1]
        ));
    }
    ctx.say(format!(
        "wrote {} files to {}",
        written.len(),
        args.out.display()
    ));
    Ok(())
}
