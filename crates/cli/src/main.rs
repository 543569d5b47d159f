//! `wair-cli`: the command line of wair — simulate, sweep, plan, model, report.
//!
//! Exit codes: 0 success, 1 a run that failed at run time (solver, I/O), 2 bad input (config,
//! flags, JSON), reported with the name of the offending field or path.
mod model;

use clap::{Parser, Subcommand};
use std::process::ExitCode;

/// Thruster-assisted slope climbing for the Husky Carbon quadruped (WAIR).
#[derive(Parser, Debug)]
#[command(name = "wair-cli", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Evaluate the reduced-order model HROM (f_ROM, feet, ground model, Jacobians) from JSON.
    #[command(subcommand)]
    Model(model::ModelCommand),
}

/// An error caused by the user's input: exit code 2.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct InputError(pub String);

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Model(cmd) => model::run(cmd),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            if e.downcast_ref::<InputError>().is_some() {
                ExitCode::from(2)
            } else {
                ExitCode::from(1)
            }
        }
    }
}
