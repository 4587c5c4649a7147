//! `graspbench`: solve, benchmark and compare contact force distribution methods.
//!
//! A thin binary over the `grasp-solvers` library: [`cli`] parses the command line into typed
//! arguments, each command lives in its own module, and every failure reaches the user as one line
//! on stderr with a non-zero exit code.
//!
//! Folders by concern: [`data`] (datasets and their generator: `generate`), [`sweep`] (the
//! configuration, the run, traces, the reference and `merge`), [`results`] (a results folder's
//! typed records, its one reader [`results::Results`], the store and provenance), [`plot`]
//! (figures). The other commands sit at the top: `solve`, `build`, `bench`, `report`, `draw` and
//! `reproduce` (every sweep, table and figure behind the paper's claims).

mod bench;
mod build;
mod cli;
mod data;
mod draw;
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

fn main() -> ExitCode {
    let args = match cli::Cli::try_parse() {
        Ok(args) => args,
        Err(e) => return cli::report_parse_error(e),
    };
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
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(message) => {
            eprintln!("graspbench: error: {message}");
            ExitCode::from(2)
        }
    }
}
