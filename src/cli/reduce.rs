//! `enterprise-modal reduce`.

use enterprise_modal::{Error, Result};

use super::Context;

/// Arguments of `reduce`.
#[derive(Debug, clap::Args)]
pub struct Args {}

/// Runs `reduce`.
pub fn run(_args: &Args, ctx: Context) -> Result<()> {
    let _ = ctx.quiet;
    Err(Error::analysis("`reduce` is not implemented yet"))
}
