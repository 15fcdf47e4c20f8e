//! `enterprise-modal simulate`.

use enterprise_modal::{Error, Result};

use super::Context;

/// Arguments of `simulate`.
#[derive(Debug, clap::Args)]
pub struct Args {}

/// Runs `simulate`.
pub fn run(_args: &Args, ctx: Context) -> Result<()> {
    let _ = ctx.quiet;
    Err(Error::analysis("`simulate` is not implemented yet"))
}
