//! Plottable series: one typed sample per message, JSON-encoded through the Foxglove SDK with a
//! `wair.*` jsonschema generated from the struct by `schemars` (see [`WairTopic`]). In Foxglove's
//! Plot panel, e.g. `/grf.feet[0].normal`, `/cone_use.feet[1].cone_use`,
//! `/thrust.share_of_weight`, `/joints.torque[2]`, `/mpc.solve_ms`, `/estimate.height_est`.
//! All vectors are in the slope frame S unless the field says otherwise.
//!
//! Schema rules (what Foxglove 1.48's jsonschema reader accepts; checked by a test): every field
//! has one plain `type` (no `["number", "null"]`: optional numbers are declared `f64` and left
//! out of the message when absent); no arrays of arrays (a list of points is a list of
//! [`Point`] objects); no `$ref` (the SDK inlines definitions).

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use crate::geometry::{norm, Vec3};
use crate::topics::WairTopic;

/// Leg names by index (DESIGN §2): 0 FR, 1 FL, 2 HR, 3 HL.
pub const LEG_NAMES: [&str; 4] = ["FR", "FL", "HR", "HL"];

/// Joint names by index, leg-major: per leg the frontal hip (about body x), the sagittal hip (about
/// y) and the knee (about y).
pub const JOINT_NAMES: [&str; 12] = [
    "FR_hip_x", "FR_hip_y", "FR_knee", "FL_hip_x", "FL_hip_y", "FL_knee", "HR_hip_x", "HR_hip_y", "HR_knee",
    "HL_hip_x", "HL_hip_y", "HL_knee",
];

/// Measured contact force on one foot.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize, JsonSchema)]
pub struct FootGrf {
    /// Leg name (`LEG_NAMES[i]`).
    pub leg: String,
    /// Foot in contact this step.
    pub contact: bool,
    /// Contact force on the foot, S frame (N).
    pub force: Vec3,
    /// Unit normal of the surface under the foot, S frame (`[0, 0, 1]` on a single slope).
    pub surface_normal: Vec3,
    /// Normal force `force · surface_normal` (N).
    pub normal: f64,
    /// Tangential magnitude `‖force − surface_normal · normal‖` (N): along the surface under the
    /// foot, not along the S plane, so a foot on a later terrain segment reads its own cone.
    pub tangential: f64,
    /// Foot centre, S frame (m) — the leg-end trajectory of paper Fig. 6.
    pub position: Vec3,
}

/// `/grf`: per-foot measured ground-reaction force (from the plant's solver).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize, JsonSchema)]
pub struct GrfSample {
    /// Feet FR, FL, HR, HL.
    pub feet: [FootGrf; 4],
}

impl GrfSample {
    /// From per-foot contact flags, forces (N, S) and foot positions (m, S), every foot on the S
    /// plane (a single slope): fills the leg names, `surface_normal = [0, 0, 1]`, `normal =
    /// force[2]` and `tangential = ‖(force[0], force[1])‖`. A foot on a terrain segment of its
    /// own gets its parts from the caller, who knows its surface (a [`FootGrf`] of its own).
    pub fn new(contact: [bool; 4], force: [Vec3; 4], position: [Vec3; 4]) -> Self {
        let foot = |i: usize| FootGrf {
            leg: LEG_NAMES[i].to_owned(),
            contact: contact[i],
            force: force[i],
            surface_normal: [0.0, 0.0, 1.0],
            normal: force[i][2],
            tangential: force[i][0].hypot(force[i][1]),
            position: position[i],
        };
        Self { feet: [foot(0), foot(1), foot(2), foot(3)] }
    }
}

/// Friction-cone use of one foot.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize, JsonSchema)]
pub struct FootCone {
    /// Leg name.
    pub leg: String,
    /// Foot in contact.
    pub contact: bool,
    /// `‖f_t‖ / (μ f_n)`; `None` (field absent in JSON, a gap in a plot) when not measured:
    /// swing, or f_n below the threshold (DESIGN §7: 0.5 N).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(with = "f64")]
    pub cone_use: Option<f64>,
}

/// `/cone_use`: per-foot friction-cone use.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize, JsonSchema)]
pub struct ConeSample {
    /// The plant's friction coefficient μ used in the ratio; a foot on a segment with its own μ
    /// (a friction patch) is divided by that one.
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
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize, JsonSchema)]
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
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize, JsonSchema)]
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
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize, JsonSchema)]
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
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize, JsonSchema)]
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

/// A point or vector as an object, for lists of them (Foxglove plots `points[3].x`; it cannot
/// read a list of `[x, y, z]` arrays).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize, JsonSchema)]
pub struct Point {
    /// x.
    pub x: f64,
    /// y.
    pub y: f64,
    /// z.
    pub z: f64,
}

impl From<Vec3> for Point {
    fn from(v: Vec3) -> Self {
        Self { x: v[0], y: v[1], z: v[2] }
    }
}

impl From<Point> for Vec3 {
    fn from(p: Point) -> Self {
        [p.x, p.y, p.z]
    }
}

/// `/plan`: the plan of one MPC tick over its horizon.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize, JsonSchema)]
pub struct PlanSample {
    /// Sim time of the first knot (s).
    pub t0: f64,
    /// Knot times relative to `t0` (s), one per point.
    pub dt: Vec<f64>,
    /// Planned COM positions, S (m).
    pub points: Vec<Point>,
    /// Planned thrust at each knot, S (N) (empty if not planned).
    pub thrust: Vec<Point>,
}

/// `/estimate`: the controller's state estimate against the plant's truth (DESIGN §8), for the
/// "estimate vs truth" plots. Angles of attitude are roll and pitch of the body w.r.t. gravity.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize, JsonSchema)]
pub struct EstimateSample {
    /// Sim time (s).
    pub t: f64,
    /// Estimated body velocity (m/s), in the frame the estimator reports (odometry frame O).
    pub velocity_est: Vec3,
    /// True body velocity (m/s), same frame as `velocity_est`.
    pub velocity_true: Vec3,
    /// Estimated COM height above the ground plane (m).
    pub height_est: f64,
    /// True COM height above the slope (m).
    pub height_true: f64,
    /// Estimated roll and pitch w.r.t. gravity (rad).
    pub roll_pitch_est: [f64; 2],
    /// True roll and pitch w.r.t. gravity (rad).
    pub roll_pitch_true: [f64; 2],
    /// Estimated slope angle θ̂ (deg).
    pub slope_est_deg: f64,
    /// True slope angle θ (deg).
    pub slope_true_deg: f64,
}

/// `/control`: what `wair-cli control` saw and decided at one sensor frame — its own log, with
/// no plant truth (the joints of the frame and the commanded torques go to `/joints`).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize, JsonSchema)]
pub struct ControlSample {
    /// Reply status: `ok`, `calibrating` or `error`.
    pub status: String,
    /// Why the frame was rejected (`field: message`), empty if it was not.
    #[serde(default)]
    pub error: String,
    /// Gyro reading, body frame (rad/s).
    pub gyro: Vec3,
    /// Accelerometer reading (specific force), body frame (m/s²).
    pub accel: Vec3,
    /// Commanded thrust, body frame (N).
    pub thrust_body: Vec3,
    /// Estimated COM velocity in the odometry frame O (m/s).
    pub velocity_est: Vec3,
    /// Estimated COM height above the ground plane (m).
    pub height_est: f64,
    /// Estimated slope angle θ̂ (deg).
    pub slope_est_deg: f64,
    /// Replies so far that repeated the previous command (bad lines).
    pub held: u64,
}

// The topic table: which channel each sample goes to (see `WairTopic`).

impl WairTopic for GrfSample {
    const TOPIC: &'static str = "/grf";
    const SCHEMA: &'static str = "wair.Grf";
}

impl WairTopic for ConeSample {
    const TOPIC: &'static str = "/cone_use";
    const SCHEMA: &'static str = "wair.ConeUse";
}

impl WairTopic for ThrustSample {
    const TOPIC: &'static str = "/thrust";
    const SCHEMA: &'static str = "wair.Thrust";
}

impl WairTopic for JointSample {
    const TOPIC: &'static str = "/joints";
    const SCHEMA: &'static str = "wair.Joints";
}

impl WairTopic for BodySample {
    const TOPIC: &'static str = "/body";
    const SCHEMA: &'static str = "wair.Body";
}

impl WairTopic for MpcSample {
    const TOPIC: &'static str = "/mpc";
    const SCHEMA: &'static str = "wair.Mpc";
}

impl WairTopic for PlanSample {
    const TOPIC: &'static str = "/plan";
    const SCHEMA: &'static str = "wair.Plan";
}

impl WairTopic for EstimateSample {
    const TOPIC: &'static str = "/estimate";
    const SCHEMA: &'static str = "wair.Estimate";
}

impl WairTopic for ControlSample {
    const TOPIC: &'static str = "/control";
    const SCHEMA: &'static str = "wair.Control";
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::Value;

    /// What Foxglove 1.48's jsonschema reader (`parseJsonSchema`) rejects, as `path: reason`:
    /// a field without one plain type (`["number", "null"]`, `$ref`, `anyOf`), an array of
    /// arrays (`Unsupported type "array" for array item …`).
    fn foxglove_problems(schema: &Value, at: &str, out: &mut Vec<String>) {
        for k in ["$ref", "anyOf", "allOf", "oneOf"] {
            if schema.get(k).is_some() {
                out.push(format!("{at}: {k}"));
            }
        }
        match schema.get("type").and_then(Value::as_str) {
            Some("object") => {
                for (name, sub) in schema["properties"].as_object().into_iter().flatten() {
                    foxglove_problems(sub, &format!("{at}.{name}"), out);
                }
            }
            Some("array") => {
                let items = &schema["items"];
                if items.get("type").and_then(Value::as_str) == Some("array") {
                    out.push(format!("{at}: array of arrays"));
                }
                foxglove_problems(items, &format!("{at}[]"), out);
            }
            Some("number" | "integer" | "string" | "boolean") => {}
            _ => out.push(format!("{at}: type {}", schema.get("type").unwrap_or(&Value::Null))),
        }
    }

    fn problems<T: WairTopic>() -> Vec<String> {
        let schema = T::schema();
        assert_eq!(schema.name, T::SCHEMA);
        assert_eq!(schema.encoding, "jsonschema");
        let v: Value = serde_json::from_slice(&schema.data).unwrap();
        assert_eq!(v["type"], "object", "{}", T::TOPIC);
        let mut out = Vec::new();
        foxglove_problems(&v, T::TOPIC, &mut out);
        out
    }

    #[test]
    fn every_wair_schema_is_one_foxglove_reads() {
        let all = [
            problems::<GrfSample>(),
            problems::<ConeSample>(),
            problems::<ThrustSample>(),
            problems::<JointSample>(),
            problems::<BodySample>(),
            problems::<MpcSample>(),
            problems::<PlanSample>(),
            problems::<EstimateSample>(),
            problems::<ControlSample>(),
        ];
        let bad: Vec<&String> = all.iter().flatten().collect();
        assert!(bad.is_empty(), "{bad:?}");
        // The check catches what broke `/plan` before (and what a plain Option would do).
        #[derive(Serialize, Deserialize, JsonSchema)]
        struct Bad {
            points: Vec<Vec3>,
            maybe: Option<f64>,
        }
        impl WairTopic for Bad {
            const TOPIC: &'static str = "/bad";
            const SCHEMA: &'static str = "wair.Bad";
        }
        let found = problems::<Bad>();
        assert!(found.iter().any(|p| p.contains("/bad.points: array of arrays")), "{found:?}");
        assert!(found.iter().any(|p| p.starts_with("/bad.maybe")), "{found:?}");
    }

    #[test]
    fn topic_names_and_schema_names_are_unique() {
        let names = [
            (GrfSample::TOPIC, GrfSample::SCHEMA),
            (ConeSample::TOPIC, ConeSample::SCHEMA),
            (ThrustSample::TOPIC, ThrustSample::SCHEMA),
            (JointSample::TOPIC, JointSample::SCHEMA),
            (BodySample::TOPIC, BodySample::SCHEMA),
            (MpcSample::TOPIC, MpcSample::SCHEMA),
            (PlanSample::TOPIC, PlanSample::SCHEMA),
            (EstimateSample::TOPIC, EstimateSample::SCHEMA),
        ];
        let topics: std::collections::BTreeSet<_> = names.iter().map(|n| n.0).collect();
        let schemas: std::collections::BTreeSet<_> = names.iter().map(|n| n.1).collect();
        assert_eq!((topics.len(), schemas.len()), (names.len(), names.len()));
        for (t, s) in names {
            assert!(t.starts_with('/') && s.starts_with("wair."), "{t} {s}");
        }
    }
}
