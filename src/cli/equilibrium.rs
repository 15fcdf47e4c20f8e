//! `enterprise-modal equilibrium`.

use enterprise_modal::{Error, Result};

use super::Context;

/// Arguments of `equilibrium`.
#[derive(Debug, clap::Args)]
pub struct Args {}

/// Runs `equilibrium`.
pub fn run(_args: &Args, ctx: Context) -> Result<()> {
    let _ = ctx.quiet;
    Err(Error::analysis("`equilibrium` is not implemented yet"))
}
