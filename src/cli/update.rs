//! `enterprise-modal update`.

use enterprise_modal::{Error, Result};

use super::Context;

/// Arguments of `update`.
#[derive(Debug, clap::Args)]
pub struct Args {}

/// Runs `update`.
pub fn run(_args: &Args, ctx: Context) -> Result<()> {
    let _ = ctx.quiet;
    Err(Error::analysis("`update` is not implemented yet"))
}
