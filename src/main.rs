//! The `enterprise-modal` command line: parses arguments and calls the library.

mod cli;

use std::process::ExitCode;

use clap::Parser;

fn main() -> ExitCode {
    // clap prints usage errors itself and exits with status 2.
    let args = cli::Cli::parse();
    // faer's dense kernels (SVDs and eigen decompositions of spectral, Hankel and reduced
    // matrices) would otherwise run on a rayon pool sized to the machine. Our matrices are
    // small (at most a few hundred rows), so the pool's spin-waiting costs more than it gains:
    // it doubled the kernel time of `identify` on a loaded 2-core machine. The sparse solvers
    // pass `Par::Seq` explicitly; the ride simulator splits its gondolas over two std threads.
    faer::set_global_parallelism(faer::Par::Seq);
    match cli::run(args) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(e.exit_code() as u8)
        }
    }
}
