//! The wire format of `wair-cli control` (DESIGN §8): newline-delimited JSON, one object per
//! line, UTF-8. The JSON Schema of both directions is `docs/protocol/wair-control.schema.json`.
//!
//! - controller → client, first line: `{"hello": ControllerHello}` (protocol version, physics
//!   step, MPC rate, start-up hold, joint order, units, conventions, the robot's parameters, the
//!   start posture).
//! - client → controller, first line: `{"hello": ClientHello}` (protocol version; optionally its
//!   physics step, the initial joint posture, whether it wants diagnostics).
//! - then per physics step in: `{"t": s, "imu": {"gyro": [3], "accel": [3], "quat": [w,x,y,z]?},
//!   "joints": {"q": [12], "qd": [12]?}}`; out, one line per line in and in order:
//!   `{"t": s, "tau": [12], "thrust_body": [3], "status": "ok" | "calibrating" | "error", …}`.
//!
//! Numbers are written as the shortest decimal that reads back to the same `f64`, and read back
//! exactly (`serde_json`'s `float_roundtrip`), so a stream carries every bit. A bad line is
//! reported by [`decode`] as a [`LineError`] naming the field (`imu.gyro[1]`, `joints.q`, `t`,
//! `line` for text that is not JSON); `NaN` and `Infinity`, which JSON lacks but many encoders
//! write, are recognised and named as non-finite values of their field.
use onboard::{ImuSample, SensorFrame, N_JOINTS};
use serde::{Deserialize, Serialize};
use serde_json::{Map, Value};
use std::collections::BTreeMap;

/// Version of the protocol; a client hello with another version is refused.
pub const PROTOCOL_VERSION: u32 = 1;

/// Where the JSON Schema of both directions lives in the repository.
pub const SCHEMA_PATH: &str = "docs/protocol/wair-control.schema.json";

/// Joint names in wire order: legs FR, FL, HR, HL × (frontal hip, sagittal hip, knee) — the
/// names of the log's `/joints` and of the URDF's joints.
pub const JOINT_ORDER: [&str; N_JOINTS] = wairlog::series::JOINT_NAMES;

/// The controller's first line, `{"hello": …}`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ControllerHello {
    /// [`PROTOCOL_VERSION`].
    pub protocol: u32,
    /// The wair version answering.
    pub wair_version: String,
    /// `lockstep` (default: a plan applies one MPC period after its tick, in sensor time),
    /// `immediate` (config `delay = false`) or `realtime` (plans apply when ready).
    pub mode: String,
    /// Physics step the controller expects between frames (s).
    pub dt: f64,
    /// MPC rate (Hz).
    pub mpc_rate_hz: f64,
    /// Start-up hold (s): send frames from `t = −startup_hold_s` with the robot held still; the
    /// first frame at `t ≥ 0` after the estimator has settled releases the robot.
    pub startup_hold_s: f64,
    /// Joint order of `joints.q`, `joints.qd`, `tau` and `initial_q`.
    pub joint_order: Vec<String>,
    /// Units of every field.
    pub units: BTreeMap<String, String>,
    /// Frames, signs and axes.
    pub conventions: BTreeMap<String, String>,
    /// The robot's parameters in use (those the URDF of `wair-cli model urdf` is built from).
    pub robot: RobotInfo,
    /// The scenario's start posture, joint angles in [`JOINT_ORDER`] (rad).
    pub initial_q: [f64; N_JOINTS],
    /// Path of the JSON Schema in the repository.
    pub schema: String,
}

/// The robot's parameters as the controller uses them.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobotInfo {
    /// `husky` (6.32 kg) or `husky_hardware` (7.6 kg).
    pub name: String,
    /// Total mass (kg).
    pub mass_kg: f64,
    /// Torso mass (kg).
    pub torso_mass_kg: f64,
    /// Hip link, thigh and shin mass of each leg (kg).
    pub link_mass_kg: [f64; 3],
    /// Torso inertia about its COM, body axes, diagonal (kg·m²).
    pub torso_inertia_kgm2: [f64; 3],
    /// Torso COM from the torso's geometric centre, body frame (m).
    pub com_offset_m: [f64; 3],
    /// Frontal hip joint of each leg from the torso COM, body frame (m), legs FR, FL, HR, HL.
    pub hip_offset_m: [[f64; 3]; 4],
    /// Thigh length, hip to knee (m).
    pub thigh_m: f64,
    /// Shin length, knee to the foot ball's centre (m).
    pub shin_m: f64,
    /// Foot ball radius (m).
    pub foot_radius_m: f64,
    /// Joint torque limit, every joint (N·m); commands are clamped to it.
    pub torque_max_nm: f64,
    /// Thrust limit ‖thrust_body‖ (N).
    pub thrust_max_n: f64,
    /// Gravity (m/s²).
    pub gravity_mps2: f64,
    /// Joint ranges `[min, max]` of the frontal hip, sagittal hip and knee (rad).
    pub joint_ranges_rad: [[f64; 2]; 3],
}

/// The client's first line, `{"hello": …}`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ClientHello {
    /// [`PROTOCOL_VERSION`].
    pub protocol: u32,
    /// Free text naming the client (logged).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub client: Option<String>,
    /// The client's physics step (s); must equal the controller's `dt` if given.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub dt: Option<f64>,
    /// The joint posture the robot starts in (rad, [`JOINT_ORDER`]): held by a joint PD while
    /// the controller calibrates. Default: the first frame's `q`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub initial_q: Option<[f64; N_JOINTS]>,
    /// Add a `diag` object to every reply (the estimate, the planned contacts, MPC ticks): what
    /// a plant side needs to score the run like `wair-cli simulate`. Default false.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub diagnostics: bool,
}

/// One sensor frame as it goes on the wire (for writers; [`decode`] reads frames).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FrameLine {
    /// Sensor time (s).
    pub t: f64,
    /// Torso IMU.
    pub imu: ImuLine,
    /// Joint encoders.
    pub joints: JointsLine,
}

/// The IMU part of a [`FrameLine`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ImuLine {
    /// Body angular rate, body frame (rad/s).
    pub gyro: [f64; 3],
    /// Specific force, body frame (m/s²).
    pub accel: [f64; 3],
    /// Attitude `(w, x, y, z)`, body → gravity-aligned (z up, any yaw), if the IMU gives one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub quat: Option<[f64; 4]>,
}

/// The joints part of a [`FrameLine`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct JointsLine {
    /// Joint angles (rad).
    pub q: [f64; N_JOINTS],
    /// Joint rates (rad/s), if the drives report them.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub qd: Option<[f64; N_JOINTS]>,
}

impl From<&SensorFrame> for FrameLine {
    fn from(f: &SensorFrame) -> Self {
        let v = |v: &nalgebra::Vector3<f64>| [v.x, v.y, v.z];
        Self {
            t: f.t,
            imu: ImuLine {
                gyro: v(&f.imu.gyro),
                accel: v(&f.imu.accel),
                quat: f.imu.quat.map(|q| [q.w, q.i, q.j, q.k]),
            },
            joints: JointsLine { q: f.q, qd: f.qd },
        }
    }
}

/// Status of a reply.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Status {
    /// The frame was used; the command is new.
    Ok,
    /// Start-up: the estimator is calibrating (hold the robot still); the command holds the
    /// initial posture by a joint PD, no thrust.
    Calibrating,
    /// The line was rejected (`error` says why); the previous command is repeated.
    Error,
}

/// Why a line was rejected.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LineError {
    /// The offending field, e.g. `imu.gyro[1]`, `joints.q`, `t`, `hello.protocol`; `line` when
    /// the text is not one JSON object.
    pub field: String,
    /// What is wrong with it.
    pub message: String,
}

impl LineError {
    /// An error of `field`.
    pub fn new(field: impl Into<String>, message: impl Into<String>) -> Self {
        Self { field: field.into(), message: message.into() }
    }
}

impl std::fmt::Display for LineError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}: {}", self.field, self.message)
    }
}

/// One reply line.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Reply {
    /// Sensor time of the frame answered (s); `null` if the line had no readable time.
    pub t: Option<f64>,
    /// Joint torques (N·m), [`JOINT_ORDER`].
    pub tau: [f64; N_JOINTS],
    /// Thrust of the propulsion unit on the torso at its COM, body frame (N).
    pub thrust_body: [f64; 3],
    /// Whether the command is new.
    pub status: Status,
    /// Why the line was rejected (with `status = error`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub error: Option<LineError>,
    /// Replies so far that repeated the previous command (with `status = error`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub held: Option<u64>,
    /// Diagnostics, if the client asked for them.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub diag: Option<Diag>,
}

/// Diagnostics of one reply (client hello `"diagnostics": true`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Diag {
    /// Legs the controller has in stance at this step (FR, FL, HR, HL): the active plan's, a
    /// leg still seeking its touchdown counted in swing.
    pub stance: [bool; 4],
    /// Frames the onboard controller rejected so far (range, time and leg faults).
    pub rejected_frames: u64,
    /// The estimate after this frame, if the onboard controller accepted it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub estimate: Option<EstimateDiag>,
    /// The plan activated at this step, if one was.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub plan: Option<PlanDiag>,
}

/// The onboard estimate (the parts that score it against a plant's truth).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EstimateDiag {
    /// Whether calibration is done and the ground plane settled.
    pub ready: bool,
    /// Attitude body → O, rows.
    pub rotation_o: [[f64; 3]; 3],
    /// COM position in O from the start (m).
    pub position_o: [f64; 3],
    /// COM velocity in O (m/s).
    pub velocity_o: [f64; 3],
    /// COM height above the estimated ground plane (m), foot-ball centres on the plane.
    pub height: f64,
    /// Estimated slope θ̂ (rad).
    pub slope: f64,
    /// Axes of Ŝ in O, rows of the matrix whose columns are x̂, ŷ, ẑ.
    pub slope_axes: [[f64; 3]; 3],
}

/// An MPC plan activated at this step.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlanDiag {
    /// Tick time the plan was computed for (s).
    pub t: f64,
    /// The initialisation solve (not an MPC tick).
    pub init: bool,
    /// Wall time of the solve (ms).
    pub solve_ms: f64,
    /// SCP iterations.
    pub scp_iterations: u64,
    /// Solver status (`converged`, `max_iterations`, `qp_failed`, …).
    pub status: String,
}

fn rows(m: &nalgebra::Matrix3<f64>) -> [[f64; 3]; 3] {
    core::array::from_fn(|i| core::array::from_fn(|j| m[(i, j)]))
}

impl EstimateDiag {
    /// From the onboard estimate.
    pub fn of(e: &onboard::Estimate) -> Self {
        let v = |v: &nalgebra::Vector3<f64>| [v.x, v.y, v.z];
        Self {
            ready: e.ready,
            rotation_o: rows(&e.rotation_o),
            position_o: v(&e.position_o),
            velocity_o: v(&e.velocity_o),
            height: e.height,
            slope: e.slope,
            slope_axes: rows(&e.slope_axes),
        }
    }

    /// Back into an [`onboard::Estimate`] (fields not carried are left at their defaults).
    pub fn to_estimate(&self) -> onboard::Estimate {
        let m = |r: &[[f64; 3]; 3]| nalgebra::Matrix3::from_fn(|i, j| r[i][j]);
        onboard::Estimate {
            ready: self.ready,
            rotation_o: m(&self.rotation_o),
            position_o: self.position_o.into(),
            velocity_o: self.velocity_o.into(),
            height: self.height,
            slope: self.slope,
            slope_axes: m(&self.slope_axes),
            ..Default::default()
        }
    }
}

/// A decoded client line.
#[derive(Debug, Clone, PartialEq)]
pub enum Incoming {
    /// `{"hello": …}`.
    Hello(ClientHello),
    /// A sensor frame.
    Frame(SensorFrame),
}

/// A line that could not be used: the error, and its time if that was readable.
#[derive(Debug, Clone, PartialEq)]
pub struct Rejected {
    /// The line's `t`, if it was a finite number.
    pub t: Option<f64>,
    /// What is wrong.
    pub error: LineError,
}

/// Reads one client line. Never panics; every error names its field.
pub fn decode(line: &str) -> Result<Incoming, Rejected> {
    let text = quote_non_finite(line);
    let value: Value = serde_json::from_str(text.as_ref()).map_err(|e| Rejected {
        t: None,
        error: LineError::new("line", format!("not one JSON object: {e}")),
    })?;
    let Value::Object(obj) = value else {
        return Err(Rejected { t: None, error: LineError::new("line", "expected a JSON object") });
    };
    if obj.contains_key("hello") {
        return decode_hello(&obj).map(Incoming::Hello).map_err(|error| Rejected { t: None, error });
    }
    let t = obj.get("t").and_then(Value::as_f64).filter(|t| t.is_finite());
    decode_frame(&obj).map(Incoming::Frame).map_err(|error| Rejected { t, error })
}

/// The line with bare `NaN`, `Infinity` and `-Infinity` tokens (outside strings) quoted, so that
/// they parse and are reported as non-finite values of their field.
fn quote_non_finite(line: &str) -> std::borrow::Cow<'_, str> {
    if !(line.contains("NaN") || line.contains("Infinity")) {
        return line.into();
    }
    let mut out = String::with_capacity(line.len() + 16);
    let (mut in_str, mut escaped) = (false, false);
    let mut rest = line;
    while let Some(c) = rest.chars().next() {
        if in_str {
            if escaped {
                escaped = false;
            } else if c == '\\' {
                escaped = true;
            } else if c == '"' {
                in_str = false;
            }
        } else if c == '"' {
            in_str = true;
        } else if let Some(tok) = ["NaN", "Infinity", "-Infinity"].into_iter().find(|t| rest.starts_with(t)) {
            out.push('"');
            out.push_str(tok);
            out.push('"');
            rest = &rest[tok.len()..];
            continue;
        }
        out.push(c);
        rest = &rest[c.len_utf8()..];
    }
    out.into()
}

fn check_keys(obj: &Map<String, Value>, path: &str, allowed: &[&str]) -> Result<(), LineError> {
    for k in obj.keys() {
        if !allowed.contains(&k.as_str()) {
            let field = if path.is_empty() { k.clone() } else { format!("{path}.{k}") };
            return Err(LineError::new(
                field,
                format!("unknown field (expected one of {})", allowed.join(", ")),
            ));
        }
    }
    Ok(())
}

fn object<'a>(
    obj: &'a Map<String, Value>,
    key: &str,
    path: &str,
) -> Result<&'a Map<String, Value>, LineError> {
    match obj.get(key) {
        Some(Value::Object(o)) => Ok(o),
        Some(_) => Err(LineError::new(path, "expected an object")),
        None => Err(LineError::new(path, "missing")),
    }
}

fn number(v: &Value, path: &str) -> Result<f64, LineError> {
    match v {
        Value::Number(n) => n
            .as_f64()
            .filter(|x| x.is_finite())
            .ok_or_else(|| LineError::new(path, format!("{n} is not a finite number"))),
        Value::String(s) if ["NaN", "Infinity", "-Infinity"].contains(&s.as_str()) => {
            Err(LineError::new(path, format!("{s} is not a finite number")))
        }
        Value::Null => Err(LineError::new(path, "null is not a number")),
        other => Err(LineError::new(path, format!("expected a number, got {other}"))),
    }
}

fn array<const N: usize>(v: &Value, path: &str) -> Result<[f64; N], LineError> {
    let Value::Array(a) = v else {
        return Err(LineError::new(path, format!("expected an array of {N} numbers")));
    };
    if a.len() != N {
        return Err(LineError::new(path, format!("expected {N} numbers, got {}", a.len())));
    }
    let mut out = [0.0; N];
    for (i, (o, x)) in out.iter_mut().zip(a).enumerate() {
        *o = number(x, &format!("{path}[{i}]"))?;
    }
    Ok(out)
}

fn required<const N: usize>(obj: &Map<String, Value>, key: &str, path: &str) -> Result<[f64; N], LineError> {
    match obj.get(key) {
        Some(v) => array(v, path),
        None => Err(LineError::new(path, "missing")),
    }
}

fn optional<const N: usize>(
    obj: &Map<String, Value>,
    key: &str,
    path: &str,
) -> Result<Option<[f64; N]>, LineError> {
    match obj.get(key) {
        None | Some(Value::Null) => Ok(None),
        Some(v) => array(v, path).map(Some),
    }
}

fn decode_frame(obj: &Map<String, Value>) -> Result<SensorFrame, LineError> {
    check_keys(obj, "", &["t", "imu", "joints"])?;
    let t = number(obj.get("t").ok_or_else(|| LineError::new("t", "missing"))?, "t")?;
    let imu = object(obj, "imu", "imu")?;
    check_keys(imu, "imu", &["gyro", "accel", "quat"])?;
    let gyro = required::<3>(imu, "gyro", "imu.gyro")?;
    let accel = required::<3>(imu, "accel", "imu.accel")?;
    let quat = optional::<4>(imu, "quat", "imu.quat")?;
    let joints = object(obj, "joints", "joints")?;
    check_keys(joints, "joints", &["q", "qd"])?;
    let q = required::<N_JOINTS>(joints, "q", "joints.q")?;
    let qd = optional::<N_JOINTS>(joints, "qd", "joints.qd")?;
    Ok(SensorFrame {
        t,
        imu: ImuSample {
            gyro: gyro.into(),
            accel: accel.into(),
            quat: quat.map(|[w, x, y, z]| nalgebra::Quaternion::new(w, x, y, z)),
        },
        q,
        qd,
    })
}

fn decode_hello(obj: &Map<String, Value>) -> Result<ClientHello, LineError> {
    check_keys(obj, "", &["hello"])?;
    let h = object(obj, "hello", "hello")?;
    check_keys(h, "hello", &["protocol", "client", "dt", "initial_q", "diagnostics"])?;
    let protocol = match h.get("protocol") {
        Some(v) => number(v, "hello.protocol")?,
        None => return Err(LineError::new("hello.protocol", "missing")),
    };
    if protocol != f64::from(PROTOCOL_VERSION) {
        return Err(LineError::new(
            "hello.protocol",
            format!("this controller speaks protocol {PROTOCOL_VERSION}, not {protocol}"),
        ));
    }
    let client = match h.get("client") {
        None | Some(Value::Null) => None,
        Some(Value::String(s)) => Some(s.clone()),
        Some(_) => return Err(LineError::new("hello.client", "expected a string")),
    };
    let dt = match h.get("dt") {
        None | Some(Value::Null) => None,
        Some(v) => Some(number(v, "hello.dt")?),
    };
    let initial_q = optional::<N_JOINTS>(h, "initial_q", "hello.initial_q")?;
    let diagnostics = match h.get("diagnostics") {
        None | Some(Value::Null) => false,
        Some(Value::Bool(b)) => *b,
        Some(_) => return Err(LineError::new("hello.diagnostics", "expected true or false")),
    };
    Ok(ClientHello { protocol: PROTOCOL_VERSION, client, dt, initial_q, diagnostics })
}

/// `{"hello": …}` around a hello, as one line (no newline).
pub fn hello_line<T: Serialize>(hello: &T) -> String {
    serde_json::json!({ "hello": hello }).to_string()
}

/// Reads the controller's hello line.
pub fn decode_controller_hello(line: &str) -> Result<ControllerHello, serde_json::Error> {
    #[derive(Deserialize)]
    #[serde(deny_unknown_fields)]
    struct Wrap {
        hello: ControllerHello,
    }
    serde_json::from_str::<Wrap>(line).map(|w| w.hello)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn frame_json() -> String {
        let f = SensorFrame { t: 0.25, ..Default::default() };
        serde_json::to_string(&FrameLine::from(&f)).unwrap()
    }

    #[test]
    fn frames_round_trip_bit_for_bit() {
        let mut f = SensorFrame { t: 1.0 / 3.0, ..Default::default() };
        f.imu.gyro = nalgebra::Vector3::new(0.1 + 0.2, -1e-300, 5e-324);
        f.imu.quat = Some(nalgebra::Quaternion::new(0.9999999999999999, 1e-17, 0.0, -0.0));
        f.q = core::array::from_fn(|i| (i as f64).sin() * std::f64::consts::PI / 7.0);
        f.qd = Some(core::array::from_fn(|i| 1.0 / (i as f64 + 3.0)));
        let line = serde_json::to_string(&FrameLine::from(&f)).unwrap();
        let Ok(Incoming::Frame(back)) = decode(&line) else { panic!("{line}") };
        assert_eq!(back.t.to_bits(), f.t.to_bits());
        for (a, b) in back.imu.gyro.iter().chain(back.q.iter()).zip(f.imu.gyro.iter().chain(f.q.iter())) {
            assert_eq!(a.to_bits(), b.to_bits());
        }
        assert_eq!(back, f);
    }

    #[test]
    fn bad_lines_name_the_field() {
        let good = frame_json();
        let field = |line: &str| decode(line).unwrap_err().error.field;
        assert_eq!(field("{\"t\": 0.1, "), "line");
        assert_eq!(field("[1, 2]"), "line");
        assert_eq!(field(&good.replace("\"gyro\":[0.0,0.0,0.0]", "\"gyro\":[0.0,NaN,0.0]")), "imu.gyro[1]");
        assert_eq!(field(&good.replace("\"gyro\":[0.0,0.0,0.0]", "\"gyro\":[0.0,0.0]")), "imu.gyro");
        assert_eq!(field(&good.replace("\"gyro\"", "\"gryo\"")), "imu.gryo");
        assert_eq!(field(&good.replace("\"t\":0.25", "\"t\":-Infinity")), "t");
        assert_eq!(field(&good.replace("\"t\":0.25,", "")), "t");
        assert_eq!(field(&good.replace("\"q\":[0.0,", "\"q\":[\"a\",")), "joints.q[0]");
        assert_eq!(field(&good.replace("\"q\":[0.0,", "\"q\":[")), "joints.q");
        // strings that merely contain the tokens stay strings
        assert_eq!(
            quote_non_finite(r#"{"a": "NaN \" Infinity", "b": NaN}"#),
            r#"{"a": "NaN \" Infinity", "b": "NaN"}"#
        );
        // the time of a bad frame is kept for the reply
        let r = decode(&good.replace("\"q\":[0.0,", "\"q\":[")).unwrap_err();
        assert_eq!(r.t, Some(0.25));
        assert_eq!(field(r#"{"hello": {"protocol": 2}}"#), "hello.protocol");
        assert_eq!(field(r#"{"hello": {"protocol": 1, "dt": "x"}}"#), "hello.dt");
        let Ok(Incoming::Hello(h)) = decode(r#"{"hello": {"protocol": 1, "diagnostics": true}}"#) else {
            panic!()
        };
        assert!(h.diagnostics && h.initial_q.is_none());
    }
}
