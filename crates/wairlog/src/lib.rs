//! wairlog — the MCAP log of a wair run, written through the official Foxglove SDK, for Foxglove
//! (file or live) and for `wair-cli report`.
//!
//! Owns: the log layout (topics, the `wair.run` record), [`LogWriter`] (one SDK context per
//! file; file policy: written to `<path>.partial`, renamed on [`LogWriter::finish`]; see
//! [`writer`]), the live view ([`LiveServer`], paced to a rate, see [`live`]), the 3D scene built
//! from plain poses ([`SceneFrame`]), and [`reader::read`] back into typed series.
//! Must not: depend on the sim, colloc or hrom crates (inputs are plain arrays in the slope frame
//! S, DESIGN §2), or do anything per message beyond encoding into a reused buffer.
//!
//! # Topics
//!
//! Timestamps are sim time in ns (sim time 0 = the Unix epoch in Foxglove).
//!
//! | topic | schema | encoding | what |
//! |---|---|---|---|
//! | `/tf` | `foxglove.FrameTransforms` | protobuf (SDK) | world → slope → body |
//! | `/scene` | `foxglove.SceneUpdate` | protobuf (SDK) | links, feet, GRF and thrust arrows, planned path |
//! | `/terrain` | `foxglove.SceneUpdate` | protobuf (SDK) | static scene: slope and grid, once (re-sent to live clients) |
//! | `/grf` | `wair.Grf` | JSON | [`GrfSample`] |
//! | `/cone_use` | `wair.ConeUse` | JSON | [`ConeSample`] |
//! | `/thrust` | `wair.Thrust` | JSON | [`ThrustSample`] |
//! | `/joints` | `wair.Joints` | JSON | [`JointSample`] |
//! | `/body` | `wair.Body` | JSON | [`BodySample`] |
//! | `/mpc` | `wair.Mpc` | JSON | [`MpcSample`] |
//! | `/plan` | `wair.Plan` | JSON | [`PlanSample`] |
//! | `/estimate` | `wair.Estimate` | JSON | [`EstimateSample`] (when the closed loop logs it) |
//! | `/control` | `wair.Control` | JSON | [`ControlSample`] (the log of `wair-cli control`) |
//!
//! The wair topics are JSON with schemas the SDK generates from the structs (`schemars`), not
//! the SDK's protobuf derive, for schema evolution: see [`WairTopic`].
//!
//! # Adding a topic
//!
//! One struct and one channel, nothing else:
//!
//! 1. In [`series`], a struct deriving `Serialize, Deserialize, JsonSchema` (doc comments with
//!    units on every field; they become the schema's descriptions), following the schema rules
//!    at the top of [`series`] (the test `every_wair_schema_is_one_foxglove_reads` checks them).
//! 2. Its channel: `impl WairTopic for MySample { const TOPIC = "/my_topic"; const SCHEMA =
//!    "wair.MyTopic"; }` in the topic table at the end of [`series`].
//!
//! Then `log.write(t_ns, &sample)` logs it (the channel is created on first use) and
//! [`reader::read_topic::<MySample>`](reader::read_topic) reads it back; add a field to
//! [`WairLog`] if `report` needs it. Renaming or retyping a field of an existing topic breaks old
//! logs for that field only; adding one does not (give it `#[serde(default)]`).
//!
//! # In Foxglove
//!
//! Open the file, or connect to `simulate --live`, and import the layout
//! `docs/foxglove/wair-layout.json` (3D panel following the torso, a side view of the slope,
//! plots of thrust, cone use, joint torques, MPC latency, estimate vs truth).
//!
//! ```no_run
//! # fn main() -> Result<(), wairlog::Error> {
//! use wairlog::{ns_from_secs, LogWriter, RunEnd, SceneFrame, ThrustSample};
//! let mut log = LogWriter::create("wair-45deg.mcap")?; // writes wair-45deg.mcap.partial
//! log.set_config(r#"{"slope_deg": 45}"#);
//! let t = ns_from_secs(0.001);
//! log.write(t, &ThrustSample::new([-20.0, 0.0, 5.0], 62.0))?;
//! log.write_scene(t, &SceneFrame::default())?;
//! log.finish(RunEnd::Completed)?; // renames to wair-45deg.mcap
//! let back = wairlog::read("wair-45deg.mcap")?;
//! assert_eq!(back.thrust.map(|s| s.len()), Some(1));
//! # Ok(()) }
//! ```
//!
//! Cost (example `log_throughput`, this 2-core machine, README "Logs and Foxglove"): the closed
//! loop's rates (1 kHz series on five topics, 100 Hz scene, 50 Hz MPC and plan) take ≈ 10 ms of
//! wall time per simulated second (median of 8 runs), zstd on.

pub mod error;
pub mod geometry;
pub mod live;
pub mod reader;
pub mod scene;
pub mod series;
pub mod topics;
pub mod writer;

pub use error::{DecodeError, Error};
pub use geometry::{Pose, Quat, Vec3};
pub use live::{LiveOptions, LiveServer, Pacer};
pub use reader::{read, read_topic, read_with, ReadOptions, RunInfo, SceneSnapshot, Series, WairLog};
pub use scene::{LinkShape, LinkVisual, SceneFrame, SceneStyle};
pub use series::{
    BodySample, ConeSample, ControlSample, EstimateSample, FootCone, FootGrf, GrfSample, JointSample,
    MpcSample, PlanSample, Point, ThrustSample, JOINT_NAMES, LEG_NAMES,
};
pub use topics::WairTopic;
pub use writer::{ns_from_secs, LogOptions, LogWriter, RunEnd};
