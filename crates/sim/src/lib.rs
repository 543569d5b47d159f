//! # sim — the simulated world: the Rapier-3D plant of Husky Carbon, its sensors, metrics
//!
//! Owns the honest physics of the project (DESIGN §6): an 18-DOF, 13-body multibody Husky on a
//! slope of any angle with tilted gravity ([`plant`], [`slope`]), thrust at the torso COM, exact
//! joint torques, per-foot contact forces read from Rapier's solver; the robot's sensors — what
//! the onboard controller is given, and all it is given ([`sensors`], DESIGN §8); the projection
//! of the plant state to the HROM state, for the metrics and the `truth` comparison mode
//! ([`projection`]); the run metrics measured in the plant ([`metrics`]); the disturbances
//! and faults the world inflicts on the robot — pushes, model error, a friction patch, actuator
//! faults ([`disturbance`]); and the plant as URDF for other simulators ([`urdf`]).
//!
//! It must not plan or control: plans come from `colloc`, commands from `onboard`; every number
//! it reports is measured on the simulated robot. The plant's truth feeds metrics (and the
//! `truth` estimator mode kept for comparison), never the default controller.
//!
//! Frames and units as in DESIGN §2: SI, the slope frame S is Rapier's world frame (z normal to
//! the slope), body frame b at the torso COM, legs 0 FR, 1 FL, 2 HR, 3 HL. The feet are balls of
//! radius `foot_radius` (default 15 mm): the foot point of the HROM projection is the ball centre
//! (z = radius when standing), the GRF acts at the contact point below it.
//!
//! ## One millisecond of the world
//! ```
//! use onboard::{ActivePlan, Onboard, OnboardSettings};
//! use sim::{Plant, PlantConfig, PlantInput, SensorConfig, SensorModel};
//!
//! let mut plant = Plant::new(PlantConfig { slope_deg: 45.0, ..Default::default() })?;
//! let mut sensors = SensorModel::new(SensorConfig::default(), 0)?;
//! let mut robot = Onboard::new(OnboardSettings::default(), plant.params()).unwrap();
//! let plan = ActivePlan::default(); // no plan yet: the robot stands
//! for k in 0..10 {
//!     let frame = sensors.sample(&plant, plant.measurement(), k as f64 * plant.dt(), plant.dt());
//!     let cmd = robot.step(&frame, &plan).command; // IMU and encoders in, torques and thrust out
//!     let input = PlantInput::from_command(&cmd, &plant.measurement().rotation);
//!     plant.step(&input)?;
//! }
//! # Ok::<(), sim::SimError>(())
//! ```
pub mod config;
pub mod disturbance;
pub mod error;
pub mod estimate_errors;
pub mod measurement;
pub mod metrics;
pub mod noise;
pub mod plant;
pub mod projection;
pub mod sensors;
pub mod slope;
pub mod terrain;
pub mod urdf;

pub use config::{InitialPose, JointRanges, NoiseConfig, PlantConfig, Robot};
pub use disturbance::{DisturbanceConfig, Disturbances, ModelError, TimingFault};
pub use error::SimError;
pub use estimate_errors::{EstimateErrors, StepErrors};
pub use hrom::kinematics::KneeLeg;
pub use metrics::{Metrics, StanceRecord, CONE_LIMIT};
pub use plant::{control_on_truth, standing_reference};
pub use plant::{BodyPose, FootState, LegJoints, Measurement, Plant, PlantInput};
pub use sensors::{SensorConfig, SensorModel};
pub use terrain::{Facet, Locus, Terrain, TerrainConfig};
