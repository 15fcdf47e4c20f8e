//! `enterprise-modal modes`.

use enterprise_modal::{Error, Result};

use super::Context;

/// Arguments of `modes`.
#[derive(Debug, clap::Args)]
pub struct Args {}

/// Runs `modes`.
pub fn run(_args: &Args, ctx: Context) -> Result<()> {
    let _ = ctx.quiet;
    Err(Error::analysis("`modes` is not implemented yet"))
}
