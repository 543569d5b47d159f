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
pub mod bounds;
pub mod campaign;
pub mod closed_loop;
pub mod compare;
pub mod control;
mod controller;
pub mod delayed_mpc;
pub mod error;
pub mod faults;
pub mod protocol;
pub mod recorder;
pub mod remote;
pub mod scenario;
mod scenario_file;
pub mod stances;
pub mod stepper;
pub mod summary;

pub use closed_loop::{run, RunHooks, RunOutput};
pub use error::{Range, RunError, SectionError, TomlError};
pub use faults::Robustness;
pub use scenario::{Estimator, GaitKind, OutputConfig, Scenario};
pub use summary::Summary;
