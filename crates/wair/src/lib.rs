//! # wair — closed-loop wing-assisted incline running
//!
//! Owns the closed loop of DESIGN §6–8: the simulated world of `sim` (plant and sensors), the
//! onboard controller of `onboard` (estimator and leg control, at the physics rate) and the
//! receding-horizon planner of `colloc` (on its own thread, with the computational delay
//! modelled). By default the controller sees only the sensor frames; the `truth` mode hands it
//! the plant's state, for comparison. It records what the plant did — never what the plan said
//! — as a [`Summary`] and an MCAP log (`wairlog`). The same per-step sequencing ([`stepper`])
//! also runs behind a process boundary: [`control`] answers the line protocol of [`protocol`]
//! (`wair-cli control`), [`remote`] is the plant side that drives it through a pipe.
//!
//! It must not implement physics, estimation, planning or leg control itself: those stay in
//! their crates.
//!
//! ```no_run
//! let scenario = wair::Scenario { slope_deg: 30.0, ..Default::default() };
//! let out = wair::run(&scenario, &wair::RunHooks::default())?;
//! println!("climbed {:.2} m", out.summary.climbed_m);
//! # Ok::<(), wair::RunError>(())
//! ```
pub mod campaign;
pub mod closed_loop;
pub mod control;
mod controller;
pub mod delayed_mpc;
pub mod faults;
pub mod protocol;
pub mod recorder;
pub mod remote;
pub mod scenario;
pub mod stepper;
pub mod summary;

pub use closed_loop::{run, RunHooks, RunOutput};
pub use faults::Robustness;
pub use scenario::{Estimator, GaitKind, OutputConfig, Scenario};
pub use summary::Summary;

/// What can stop a run before it starts or abort it: bad configuration, solver setup, plant
/// errors, log I/O. A fall or a failed QP is an outcome recorded in the [`Summary`], not an error.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// A scenario value out of range or inconsistent.
    #[error("config: {0}")]
    Config(String),
    /// The plant rejected its configuration or a command (or the terrain).
    #[error("plant: {0}")]
    Plant(#[from] sim::SimError),
    /// The planner rejected its configuration or the state estimate.
    #[error("mpc: {0}")]
    Mpc(#[from] colloc::CollocError),
    /// The model rejected its parameters.
    #[error("model: {0}")]
    Model(#[from] hrom::HromError),
    /// The onboard controller rejected its configuration.
    #[error("onboard: {0}")]
    Onboard(#[from] onboard::OnboardError),
    /// The start-up did not give the controller what it needs to walk.
    #[error("start-up: {reason}")]
    StartUp {
        /// What went wrong.
        reason: &'static str,
    },
    /// The MPC worker thread stopped or was misused (a bug).
    #[error("MPC worker: {what}")]
    MpcWorker {
        /// What happened.
        what: &'static str,
    },
    /// A bug: state went missing.
    #[error("internal error: {0}")]
    Internal(String),
    /// The link to a controller in another process failed ([`remote`]).
    #[error("controller link: {0}")]
    Link(#[from] remote::LinkError),
    /// Writing the log failed.
    #[error("log: {0}")]
    Log(#[from] wairlog::Error),
    /// Writing the summary failed.
    #[error("summary {path}: {source}")]
    Summary {
        /// The summary path.
        path: std::path::PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
}
