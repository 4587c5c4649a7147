//! `graspbench`: solve, benchmark and compare contact force distribution methods.
//!
//! A thin binary over the `grasp-solvers` library: [`cli`] parses the command line into typed
//! arguments, each command lives in its own module, and every failure reaches the user as one line
//! on stderr with a non-zero exit code.
//!
//! Folders by concern: [`data`] (datasets and their generator: `generate`), [`sweep`] (the
//! configuration, the run, traces, the reference and `merge`), [`results`] (a results folder's
//! typed records, its one reader [`results::Results`], the store and provenance), [`plot`]
//! (figures). The other commands sit at the top: `solve`, `build`, `inspect`, `bench`, `report`, `draw` and
//! `reproduce` (every sweep, table and figure behind the paper's claims).

mod bench;
mod build;
mod cli;
mod data;
mod draw;
mod inspect;
mod plot;
mod report;
mod reproduce;
mod results;
mod solve;
mod stats;
mod sweep;
mod table;

// Short paths for the modules every folder uses (`crate::store`, `crate::config`, …).
use data::{dataset, generate};
use results::{integrity, lock, provenance, store};
use sweep::{config, merge, reference, trace};

// Counts heap allocations per thread (allocation_counter's global allocator): the sweep measures
// the memory a prepared solver holds with it.
use allocation_counter as _;

use std::process::ExitCode;

use clap::Parser;

/// The exit code when stdout (or stderr) is a closed pipe (`graspbench solve … | head`): the
/// program ends at once and quietly, with the code a shell reports for a program killed by
/// `SIGPIPE` (128 + 13), as `yes | head` does. A script under `set -o pipefail` therefore sees
/// that the output was cut short; a plain pipeline ignores it.
pub const CLOSED_PIPE_EXIT: i32 = 141;

/// Whether a panic message is the standard library's "failed printing to stdout: Broken pipe":
/// how `println!` reports a reader that went away (Rust ignores `SIGPIPE`, so the write fails
/// with `EPIPE` instead of killing the process, and this crate forbids the `unsafe` call that
/// would restore the signal).
fn is_closed_pipe(message: &str) -> bool {
    message.starts_with("failed printing to std")
        && (message.contains("Broken pipe") || message.contains("os error 32"))
}

/// A panic is a defect, but the user still gets one line, whatever `RUST_BACKTRACE` says: the
/// message (escaped onto one line) and where it happened, then the default exit code 101 of a
/// panicking main thread (a panic on a worker thread reaches main through rayon and ends the
/// same way). The one exception is a closed pipe on stdout or stderr, which is no defect: every
/// command, on any thread, then ends quietly with [`CLOSED_PIPE_EXIT`].
fn install_panic_hook() {
    std::panic::set_hook(Box::new(|info| {
        let payload = info.payload();
        let message = payload
            .downcast_ref::<&str>()
            .map(|s| (*s).to_string())
            .or_else(|| payload.downcast_ref::<String>().cloned())
            .unwrap_or_else(|| "unknown panic".into());
        if is_closed_pipe(&message) {
            std::process::exit(CLOSED_PIPE_EXIT);
        }
        let location = info
            .location()
            .map(|l| format!(" at {}:{}", l.file(), l.line()))
            .unwrap_or_default();
        eprintln!(
            "graspbench: internal error (a bug, please report it): {}{location}",
            grasp_solvers::io::one_line(&message)
        );
    }));
}

fn main() -> ExitCode {
    install_panic_hook();
    // The panic handler's own test (`tests/hostile.rs`) needs a panic on demand.
    if let Ok(message) = std::env::var("GRASPBENCH_TEST_PANIC") {
        panic!("{message}");
    }
    let args = match cli::Cli::try_parse() {
        Ok(args) => args,
        Err(e) => return cli::report_parse_error(e),
    };
    // Flags the chosen solvers do not read: one warning line each, before the work.
    match &args.command {
        cli::Command::Solve(a) => a.settings.warn_unused(&[a.solver], a.hierarchy.is_some()),
        cli::Command::Bench(a) => a.settings.warn_unused(&a.solvers, false),
        cli::Command::Draw(a) if a.wrench.is_some() => a.settings.warn_unused(&[a.solver], false),
        _ => {}
    }
    let result = match args.command {
        cli::Command::Solve(a) => solve::run(&a),
        cli::Command::Bench(a) => bench::run(&a),
        cli::Command::Generate(a) => generate::run(&a),
        cli::Command::Sweep(a) => sweep::run(&a),
        cli::Command::Merge(a) => merge::run(&a),
        cli::Command::Report(a) => report::run(&a),
        cli::Command::Plot(a) => plot::run(&a),
        cli::Command::Draw(a) => draw::run(&a),
        cli::Command::Reproduce(a) => reproduce::run(&a),
        cli::Command::Build(a) => build::run(&a),
        cli::Command::Inspect(a) => inspect::run(&a),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(message) => {
            // Every error is one line, even one quoting a newline from its input.
            eprintln!(
                "graspbench: error: {}",
                grasp_solvers::io::one_line(&message)
            );
            ExitCode::from(2)
        }
    }
}
