//! wairlog — the MCAP log of a wair run, for Foxglove and for `wair-cli report`.
//!
//! Owns: the log layout (topics, schemas, the `wair.run` record), [`LogWriter`] (file policy:
//! written to `<path>.partial`, renamed on [`LogWriter::finish`]; see [`writer`]), the 3D scene
//! built from plain poses ([`SceneFrame`]), and [`reader::read`] back into typed series.
//! Must not: depend on the sim, colloc or hrom crates (inputs are plain arrays in the slope frame
//! S, DESIGN §2), or do anything per message beyond JSON encoding into a reused buffer.
//!
//! Topics, all JSON with jsonschema, timestamps in sim time (ns):
//! `/tf` (foxglove.FrameTransforms), `/scene` (foxglove.SceneUpdate), `/grf`, `/cone_use`,
//! `/thrust`, `/joints`, `/body`, `/mpc`, `/plan` (wair.* schemas in `schemas/`). See [`Topic`].
//!
//! In Foxglove: open the file, add a 3D panel with display frame `world` (the slope looks like a
//! slope) or `slope`, and Plot panels on e.g. `/grf.feet[0].normal`, `/thrust.share_of_weight`.
//!
//! ```no_run
//! # fn main() -> Result<(), wairlog::Error> {
//! use wairlog::{ns_from_secs, LogWriter, RunEnd, SceneFrame, ThrustSample};
//! let mut log = LogWriter::create("wair-45deg.mcap")?; // writes wair-45deg.mcap.partial
//! log.set_config(r#"{"slope_deg": 45}"#);
//! let t = ns_from_secs(0.001);
//! log.write_thrust(t, &ThrustSample::new([-20.0, 0.0, 5.0], 62.0))?;
//! log.write_scene(t, &SceneFrame::default())?;
//! log.finish(RunEnd::Completed)?; // renames to wair-45deg.mcap
//! let back = wairlog::read("wair-45deg.mcap")?;
//! assert_eq!(back.thrust.map(|s| s.len()), Some(1));
//! # Ok(()) }
//! ```
//!
//! Cost (example `log_throughput`, this 2-core machine): 1 kHz series on five topics plus a
//! 100 Hz scene with 13 links takes 30–50 ms of wall time per simulated second (zstd on).

pub mod error;
pub mod foxglove;
pub mod geometry;
pub mod reader;
pub mod scene;
pub mod series;
pub mod topics;
pub mod writer;

pub use error::Error;
pub use geometry::{Pose, Quat, Vec3};
pub use reader::{read, read_with, ReadOptions, RunInfo, SceneSnapshot, Series, WairLog};
pub use scene::{LinkShape, LinkVisual, SceneFrame, SceneStyle};
pub use series::{
    BodySample, ConeSample, FootCone, FootGrf, GrfSample, JointSample, MpcSample, PlanSample, ThrustSample,
    JOINT_NAMES, LEG_NAMES,
};
pub use topics::Topic;
pub use writer::{ns_from_secs, LogOptions, LogWriter, RunEnd};
