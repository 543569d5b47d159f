//! `wair-cli`: the command line of wair — simulate, sweep, campaign, control, drive, plan, model,
//! report.
//!
//! Exit codes: 0 success, 1 a run that failed at run time (solver, I/O: a full disk, a closed
//! pipe, an unwritable output path), 2 bad input (config, flags, JSON), reported with the name of
//! the offending field or path. Output paths follow [`outfile`]'s policy.
mod args;
mod campaign;
mod config;
mod control;
mod drive;
mod model;
mod plan;
mod report;
mod simulate;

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
    /// Run the closed-loop WAIR climb (defaults: 45° slope, trot, 2 m) and log it.
    Simulate(simulate::SimulateArgs),
    /// Run closed-loop climbs over several slopes in parallel; table as stdout, CSV and JSON.
    Sweep(simulate::SweepArgs),
    /// Run a campaign (slopes × cases × variants × seeds from a spec), resumable and shardable;
    /// `campaign merge DIR… --out TABLE` tabulates success rates, `campaign compare --a DIR… --b
    /// DIR…` compares two run for run on the same seeds.
    Campaign(campaign::CampaignArgs),
    /// Run wair's onboard controller and MPC behind newline-delimited JSON on stdin/stdout, for
    /// another simulator or a robot bridge (protocol: README, docs/protocol/).
    Control(control::ControlArgs),
    /// Drive a controller process (default `wair-cli control`) with the Rapier plant over pipes:
    /// `simulate` through the process boundary.
    Drive(drive::DriveArgs),
    /// Solve one open-loop trajectory optimisation from standing still.
    Plan(plan::PlanArgs),
    /// Evaluate the reduced-order model HROM (f_ROM, feet, ground model, Jacobians) from JSON.
    #[command(subcommand)]
    Model(model::ModelCommand),
    /// Print or check scenario configuration.
    Config(config::ConfigArgs),
    /// Draw the paper's figures (PNG and SVG) from logs: GRF vs friction cone, swing paths, joints, thrust, snapshots.
    Report(report::ReportArgs),
}

/// An error caused by the user's input: exit code 2.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct InputError(pub String);

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Simulate(a) => simulate::simulate(a),
        Command::Sweep(a) => simulate::sweep(a),
        Command::Campaign(a) => campaign::run(a),
        Command::Control(a) => control::run(a),
        Command::Drive(a) => drive::run(a),
        Command::Plan(a) => plan::run(a),
        Command::Model(cmd) => model::run(cmd),
        Command::Config(a) => config::config(a),
        Command::Report(a) => report::run(a),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            // Print the chain, skipping causes whose text the previous message already contains.
            let mut msg = e.to_string();
            for cause in e.chain().skip(1) {
                let c = cause.to_string();
                if !msg.contains(&c) {
                    msg = format!("{msg}: {c}");
                }
            }
            eprintln!("error: {msg}");
            if e.downcast_ref::<InputError>().is_some() {
                ExitCode::from(2)
            } else {
                ExitCode::from(1)
            }
        }
    }
}
