//! `enterprise-modal synth`.

use enterprise_modal::{Error, Result};

use super::Context;

/// Arguments of `synth`.
#[derive(Debug, clap::Args)]
pub struct Args {}

/// Runs `synth`.
pub fn run(_args: &Args, ctx: Context) -> Result<()> {
    let _ = ctx.quiet;
    Err(Error::analysis("`synth` is not implemented yet"))
}
