//! `enterprise-modal demo`.

use enterprise_modal::{Error, Result};

use super::Context;

/// Arguments of `demo`.
#[derive(Debug, clap::Args)]
pub struct Args {}

/// Runs `demo`.
pub fn run(_args: &Args, ctx: Context) -> Result<()> {
    ctx.say("demo: nothing to run yet");
    Err(Error::analysis("`demo` is not implemented yet"))
}
