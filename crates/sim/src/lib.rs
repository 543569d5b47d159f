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
//! the slope), body frame b at the torso COM, legs 0 FR, 1 FL, 2 HR, 3 HL. The feet are balls of
//! radius `foot_radius` (default 15 mm): the foot point of the HROM projection is the ball centre
//! (z = radius when standing), the GRF acts at the contact point below it.
//!
//! ## One closed-loop tick (what issue 5 calls every 1 ms)
//! ```
//! use nalgebra::Vector3;
//! use sim::{DelayLine, LegController, LegControllerConfig, Plant, PlantConfig, PlantInput, PlanReference};
//!
//! let mut plant = Plant::new(PlantConfig { slope_deg: 45.0, ..Default::default() })?;
//! let legs = LegController::for_plant(LegControllerConfig::default(), &plant)?;
//! let mut delay = DelayLine::new(1, PlanReference::default()); // plan reaches the legs one tick late
//! let mut u = PlantInput::default();
//! let mut x = hrom::State::zeros();
//! let thrust = Vector3::new(9.81 * 45f64.to_radians().sin() * plant.total_mass(), 0.0, 0.0);
//! for _ in 0..10 {
//!     let m = plant.sense(); // true state + configured noise
//!     m.hrom_state(plant.geometry(), &mut x)?; // HROM state for the planner
//!     // ... a planner turns x into (x_k, u_k); PlanReference::from_hrom(&x_k, &u_k, stance) ...
//!     let plan = PlanReference::standing(&plant, &Vector3::new(0.0, 0.0, 0.30), &thrust);
//!     let plan = delay.push(plan);
//!     legs.compute(&m, &plant.gravity_s(), &plan, &mut u)?;
//!     plant.step(&u)?;
//! }
//! # Ok::<(), sim::SimError>(())
//! ```
pub mod config;
pub mod delay;
pub mod error;
pub mod leg_control;
pub mod measurement;
pub mod metrics;
pub mod noise;
pub mod plant;
pub mod projection;
pub mod slope;

pub use config::{InitialPose, JointRanges, NoiseConfig, PlantConfig, Robot};
pub use delay::DelayLine;
pub use error::SimError;
pub use hrom::kinematics::KneeLeg;
pub use leg_control::{static_grf, LegCommand, LegController, LegControllerConfig, LegMode, PlanReference};
pub use metrics::{cone_use, Metrics, StanceRecord};
pub use plant::{BodyPose, FootState, LegJoints, Measurement, Plant, PlantInput};
