//! Plottable series: one typed sample per message, JSON-encoded with a small `wair.*` jsonschema
//! (`schemas/*.json`). In Foxglove's Plot panel, e.g. `/grf.feet[0].normal`,
//! `/cone_use.feet[1].cone_use`, `/thrust.share_of_weight`, `/joints.torque[2]`, `/mpc.solve_ms`.
//! All vectors are in the slope frame S unless the field says otherwise.

use serde::{Deserialize, Serialize};

use crate::geometry::{norm, Vec3};

/// Leg names by index (DESIGN §2): 0 FR, 1 FL, 2 HR, 3 HL.
pub const LEG_NAMES: [&str; 4] = ["FR", "FL", "HR", "HL"];

/// Joint names by index, leg-major: per leg the frontal hip (about body x), the sagittal hip (about
/// y) and the knee (about y).
pub const JOINT_NAMES: [&str; 12] = [
    "FR_hip_x", "FR_hip_y", "FR_knee", "FL_hip_x", "FL_hip_y", "FL_knee", "HR_hip_x", "HR_hip_y", "HR_knee",
    "HL_hip_x", "HL_hip_y", "HL_knee",
];

/// Measured contact force on one foot.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct FootGrf {
    /// Leg name (`LEG_NAMES[i]`).
    pub leg: String,
    /// Foot in contact this step.
    pub contact: bool,
    /// Contact force on the foot, S frame (N).
    pub force: Vec3,
    /// Normal force `force[2]` (N).
    pub normal: f64,
    /// Tangential magnitude `‖(force[0], force[1])‖` (N).
    pub tangential: f64,
    /// Foot centre, S frame (m) — the leg-end trajectory of paper Fig. 6.
    pub position: Vec3,
}

/// `/grf`: per-foot measured ground-reaction force (from the plant's solver).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct GrfSample {
    /// Feet FR, FL, HR, HL.
    pub feet: [FootGrf; 4],
}

impl GrfSample {
    /// From per-foot contact flags, forces (N, S) and foot positions (m, S); fills the leg names,
    /// normal and tangential parts.
    pub fn new(contact: [bool; 4], force: [Vec3; 4], position: [Vec3; 4]) -> Self {
        let foot = |i: usize| FootGrf {
            leg: LEG_NAMES[i].to_owned(),
            contact: contact[i],
            force: force[i],
            normal: force[i][2],
            tangential: force[i][0].hypot(force[i][1]),
            position: position[i],
        };
        Self { feet: [foot(0), foot(1), foot(2), foot(3)] }
    }
}

/// Friction-cone use of one foot.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct FootCone {
    /// Leg name.
    pub leg: String,
    /// Foot in contact.
    pub contact: bool,
    /// `‖f_t‖ / (μ f_n)`; `None` (field absent in JSON, a gap in a plot) when not measured:
    /// swing, or f_n below the threshold (DESIGN §7: 0.5 N).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cone_use: Option<f64>,
}

/// `/cone_use`: per-foot friction-cone use.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct ConeSample {
    /// Friction coefficient μ used in the ratio.
    pub mu: f64,
    /// Feet FR, FL, HR, HL.
    pub feet: [FootCone; 4],
}

impl ConeSample {
    /// From μ, contact flags and per-foot cone use.
    pub fn new(mu: f64, contact: [bool; 4], cone_use: [Option<f64>; 4]) -> Self {
        let foot =
            |i: usize| FootCone { leg: LEG_NAMES[i].to_owned(), contact: contact[i], cone_use: cone_use[i] };
        Self { mu, feet: [foot(0), foot(1), foot(2), foot(3)] }
    }
}

/// `/thrust`: thrust applied to the torso.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct ThrustSample {
    /// Thrust force, S frame (N).
    pub force: Vec3,
    /// `‖force‖` (N).
    pub norm: f64,
    /// `norm / (m g)`, dimensionless.
    pub share_of_weight: f64,
}

impl ThrustSample {
    /// From the force (N, S) and the robot's weight `m g` (N).
    pub fn new(force: Vec3, weight_n: f64) -> Self {
        let n = norm(force);
        Self { force, norm: n, share_of_weight: if weight_n > 0.0 { n / weight_n } else { 0.0 } }
    }
}

/// `/joints`: the 12 leg joints, ordered as [`JOINT_NAMES`].
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct JointSample {
    /// Joint names (12).
    pub names: Vec<String>,
    /// Joint angles (rad).
    pub angle: [f64; 12],
    /// Joint rates (rad/s).
    pub rate: [f64; 12],
    /// Applied joint torques after clamping (N·m).
    pub torque: [f64; 12],
}

impl JointSample {
    /// From angles (rad), rates (rad/s) and torques (N·m), with the default [`JOINT_NAMES`].
    pub fn new(angle: [f64; 12], rate: [f64; 12], torque: [f64; 12]) -> Self {
        Self { names: JOINT_NAMES.iter().map(|s| (*s).to_owned()).collect(), angle, rate, torque }
    }
}

/// `/body`: torso state.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct BodySample {
    /// COM position, S (m).
    pub position: Vec3,
    /// Roll, pitch, yaw of the body relative to S, ZYX convention (rad).
    pub rpy: Vec3,
    /// COM velocity, S (m/s).
    pub velocity: Vec3,
    /// Angular velocity, body frame (rad/s).
    pub omega: Vec3,
    /// Speed up the slope, `velocity[0]` (m/s).
    pub speed_along_slope: f64,
}

/// `/mpc`: one MPC solve.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct MpcSample {
    /// Wall time of the solve (ms).
    pub solve_ms: f64,
    /// Solver status, e.g. `Converged`, `MaxIterations`, `QpFailed`.
    pub status: String,
    /// SCP iterations.
    pub scp_iterations: u32,
    /// Largest nonlinear collocation defect after the solve.
    pub max_defect: f64,
}

/// `/plan`: the planned body path of the current horizon.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct PlanSample {
    /// Sim time of the first knot (s).
    pub t0: f64,
    /// Knot times relative to `t0` (s), one per point (may be empty).
    pub dt: Vec<f64>,
    /// Planned COM positions, S (m).
    pub points: Vec<Vec3>,
}
