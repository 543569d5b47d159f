//! # sim — the Rapier-3D plant of Husky Carbon and its low-level control
//!
//! Owns the honest physics of the project (DESIGN §6): an 18-DOF, 13-body multibody Husky on a
//! slope of any angle with tilted gravity ([`plant`], [`slope`]), thrust at the torso COM, exact
//! joint torques, per-foot contact forces read from Rapier's solver, optional seeded sensor noise
//! ([`noise`]); the projection of the plant state to the HROM state and back ([`projection`]); the
//! low-level leg controller running at the physics rate ([`leg_control`]); the computational-delay
//! line ([`delay`]); and the run metrics measured in the plant ([`metrics`]).
//!
//! It must not plan: plans come from `colloc`; it must not replay plans either — every number it
//! reports is measured on the simulated robot.
//!
//! Frames and units as in DESIGN §2: SI, the slope frame S is Rapier's world frame (z normal to
//! the slope), body frame b at the torso COM, legs 0 FR, 1 FL, 2 HR, 3 HL.
pub mod config;
pub mod delay;
pub mod error;
pub mod leg_control;
pub mod metrics;
pub mod noise;
pub mod plant;
pub mod projection;
pub mod slope;

pub use config::{InitialPose, JointRanges, NoiseConfig, PlantConfig, Robot};
pub use delay::DelayLine;
pub use error::SimError;
pub use leg_control::{LegCommand, LegController, LegControllerConfig, LegMode, PlanReference};
pub use plant::{FootState, LegJoints, Measurement, Plant, PlantInput};
pub use projection::LegGeometry;
