//! # wair — closed-loop wing-assisted incline running
//!
//! Owns the closed loop of DESIGN §6–7: the receding-horizon planner of `colloc` drives the Rapier
//! plant of `sim` through its low-level leg controller, with the computational delay modelled and
//! the state estimate taken from the plant's sensing. It records what the plant did — never what
//! the plan said — as a [`Summary`] and an MCAP log (`wairlog`).
//!
//! It must not implement physics, planning or leg control itself: those stay in their crates.
//!
//! ```no_run
//! let scenario = wair::Scenario { slope_deg: 30.0, ..Default::default() };
//! let out = wair::run(&scenario, &wair::RunHooks::default())?;
//! println!("climbed {:.2} m", out.summary.climbed_m);
//! # Ok::<(), wair::RunError>(())
//! ```
pub mod closed_loop;
pub mod recorder;
pub mod scenario;
pub mod summary;

pub use closed_loop::{run, RunHooks, RunOutput};
pub use scenario::{GaitKind, OutputConfig, Scenario};
pub use summary::Summary;

/// What can stop a run before it starts or abort it: bad configuration, solver setup, plant
/// errors, log I/O. A fall or a failed QP is an outcome recorded in the [`Summary`], not an error.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// A scenario value out of range or inconsistent.
    #[error("config: {0}")]
    Config(String),
    /// The plant rejected its configuration or a command.
    #[error("plant: {0}")]
    Plant(#[from] sim::SimError),
    /// The planner rejected its configuration or the state estimate.
    #[error("mpc: {0}")]
    Mpc(#[from] colloc::CollocError),
    /// The model rejected its parameters.
    #[error("model: {0}")]
    Model(#[from] hrom::HromError),
    /// A bug: a worker thread panicked or state went missing.
    #[error("internal error: {0}")]
    Internal(String),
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
