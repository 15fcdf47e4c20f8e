//! `enterprise-modal identify`.

use enterprise_modal::{Error, Result};

use super::Context;

/// Arguments of `identify`.
#[derive(Debug, clap::Args)]
pub struct Args {}

/// Runs `identify`.
pub fn run(_args: &Args, ctx: Context) -> Result<()> {
    let _ = ctx.quiet;
    Err(Error::analysis("`identify` is not implemented yet"))
}
