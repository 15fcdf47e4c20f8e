//! The `enterprise-modal` command line: parses arguments and calls the library.

mod cli;

use std::process::ExitCode;

use clap::Parser;

fn main() -> ExitCode {
    keep_freed_memory();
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

/// glibc's allocator hands freed blocks above 128 KiB back to the kernel at once (`mmap`),
/// trims the heap's top above 128 KiB and gives the SSI thread an arena of its own, so each
/// stage's matrices (a few hundred KiB each) come back as fresh, zero-filled pages: about
/// 3,000 page faults per `identify` of the shipped record. Keeping freed memory for reuse
/// (thresholds of 32 and 64 MiB, one arena) leaves about 2,200 and takes 5 % less CPU, at the
/// same peak memory. Other C libraries keep their own policy.
#[cfg(all(target_os = "linux", target_env = "gnu"))]
fn keep_freed_memory() {
    // SAFETY: `mallopt` only sets allocator parameters; it is called before any other thread
    // exists and before anything is allocated that the new parameters could not handle.
    unsafe {
        libc::mallopt(libc::M_MMAP_THRESHOLD, 32 << 20);
        libc::mallopt(libc::M_TRIM_THRESHOLD, 64 << 20);
        libc::mallopt(libc::M_ARENA_MAX, 1);
    }
}

#[cfg(not(all(target_os = "linux", target_env = "gnu")))]
fn keep_freed_memory() {}
