//! `wair-cli control` as a client sees it: every line both ways valid against the shipped JSON
//! Schema (`docs/protocol/wair-control.schema.json`), one test per class of bad line (an error
//! reply naming the field, the previous command held, the process alive and answering the next
//! frame), the hello rules, EOF and Ctrl-C finishing the controller's log.
use jsonschema::Validator;
use serde_json::{json, Value};
use sim::{Plant, PlantInput, SensorConfig, SensorModel};
use std::io::{BufRead, BufReader, Write};
use std::path::PathBuf;
use std::process::{Child, ChildStdin, ChildStdout, Command, Stdio};
use wair::protocol::FrameLine;

fn schema() -> Value {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../docs/protocol/wair-control.schema.json");
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

/// Validators of one direction: `to_controller` or `from_controller`.
fn validator(def: &str) -> Validator {
    let s = schema();
    jsonschema::validator_for(&json!({ "$ref": format!("#/$defs/{def}"), "$defs": s["$defs"] })).unwrap()
}

fn tmp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("wair-control-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// A `wair-cli control` child with its pipes; every line checked against the schema.
struct Session {
    child: Child,
    stdin: Option<ChildStdin>,
    stdout: BufReader<ChildStdout>,
    to: Validator,
    from: Validator,
}

impl Session {
    fn spawn(args: &[&str]) -> Self {
        let mut child = Command::new(env!("CARGO_BIN_EXE_wair-cli"))
            .arg("control")
            .args(args)
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::null())
            .spawn()
            .unwrap();
        let stdin = child.stdin.take();
        let stdout = BufReader::new(child.stdout.take().unwrap());
        Self { child, stdin, stdout, to: validator("to_controller"), from: validator("from_controller") }
    }

    /// Sends one line (checked against the schema if `valid` says it is a valid one) and returns
    /// the reply (always checked).
    fn send_checked(&mut self, line: &str, valid: bool) -> Value {
        if valid {
            let v: Value = serde_json::from_str(line).unwrap();
            let errors: Vec<String> = self.to.iter_errors(&v).map(|e| e.to_string()).collect();
            assert!(errors.is_empty(), "{line}: {errors:?}");
        }
        let stdin = self.stdin.as_mut().unwrap();
        stdin.write_all(line.as_bytes()).unwrap();
        stdin.write_all(b"\n").unwrap();
        stdin.flush().unwrap();
        let mut reply = String::new();
        assert!(self.stdout.read_line(&mut reply).unwrap() > 0, "the controller died on {line}");
        let v: Value = serde_json::from_str(&reply).unwrap();
        let errors: Vec<String> = self.from.iter_errors(&v).map(|e| e.to_string()).collect();
        assert!(errors.is_empty(), "reply {reply}: {errors:?}");
        v
    }

    fn send(&mut self, line: &str) -> Value {
        self.send_checked(line, true)
    }

    /// Closes stdin (EOF) and waits.
    fn close(mut self) -> std::process::ExitStatus {
        self.stdin = None;
        self.child.wait().unwrap()
    }
}

fn frame_line(f: &onboard::SensorFrame) -> String {
    serde_json::to_string(&FrameLine::from(f)).unwrap()
}

/// The client side of a standing robot: the Rapier plant of the default scenario and its sensors.
struct World {
    plant: Plant,
    sensors: SensorModel,
}

impl World {
    fn new() -> Self {
        let sc = wair::Scenario::default();
        Self {
            plant: Plant::new(sc.plant_config()).unwrap(),
            sensors: SensorModel::new(SensorConfig::default(), 0).unwrap(),
        }
    }

    /// The frame of the next step (or of the hold at `t < 0`, at rest).
    fn frame(&mut self, t: Option<f64>) -> onboard::SensorFrame {
        let m = *self.plant.measurement();
        match t {
            Some(t) => self.sensors.sample(&self.plant, &m, t, 0.0),
            None => self.sensors.sample(&self.plant, &m, self.plant.time(), self.plant.dt()),
        }
    }

    fn apply(&mut self, reply: &Value) {
        let cmd = command(reply);
        let input = PlantInput::from_command(&cmd, &self.plant.measurement().rotation);
        self.plant.step(&input).unwrap();
    }
}

fn command(reply: &Value) -> onboard::ActuatorCommand {
    let tau: [f64; 12] = serde_json::from_value(reply["tau"].clone()).unwrap();
    let thrust: [f64; 3] = serde_json::from_value(reply["thrust_body"].clone()).unwrap();
    onboard::ActuatorCommand { tau, thrust_body: thrust.into() }
}

fn hello(s: &mut Session) -> Value {
    let h = s.send(
        r#"{"hello": {"protocol": 1, "client": "conformance test", "dt": 0.001, "diagnostics": true}}"#,
    );
    assert_eq!(h["hello"]["protocol"], 1, "{h}");
    h
}

/// The start-up hold and the release: every line valid, `calibrating` until t = 0, then `ok`
/// with the initialisation plan in the diagnostics.
fn start(s: &mut Session, w: &mut World) -> Value {
    let hello = hello(s);
    let dt = hello["hello"]["dt"].as_f64().unwrap();
    let n = (hello["hello"]["startup_hold_s"].as_f64().unwrap() / dt).round() as i64;
    for k in (1..=n).rev() {
        let f = w.frame(Some(-(k as f64) * dt));
        let r = s.send(&frame_line(&f));
        assert_eq!(r["status"], "calibrating", "{r}");
    }
    let f = w.frame(None);
    let r = s.send(&frame_line(&f));
    assert_eq!(r["status"], "ok", "{r}");
    assert_eq!(r["diag"]["plan"]["init"], true, "{r}");
    w.apply(&r);
    r
}

#[test]
fn every_line_matches_the_schema_and_bad_lines_hold_the_command() {
    let dir = tmp("classes");
    let log = dir.join("control.mcap");
    let mut s = Session::spawn(&["--log", log.to_str().unwrap()]);
    let mut w = World::new();
    let mut last = start(&mut s, &mut w);
    for _ in 0..50 {
        let f = w.frame(None);
        last = s.send(&frame_line(&f));
        assert_eq!(last["status"], "ok", "{last}");
        w.apply(&last);
    }
    // A bad line in place of the next frame: the controller says which field, repeats the
    // previous command, and the client applies it and steps on.
    let dt = w.plant.dt();
    // (class, the bad line from the good one and its t, the field named, schema-valid?)
    type Make = Box<dyn Fn(&str, f64) -> String>;
    let classes: Vec<(&str, Make, &str, bool)> = vec![
        ("not JSON", Box::new(|_, _| r#"{"t": 0.1, "imu": "#.into()), "line", false),
        ("not an object", Box::new(|_, _| "[1, 2, 3]".into()), "line", false),
        ("empty line", Box::new(|_, _| String::new()), "line", false),
        ("gyro of 2", Box::new(|l, _| l.replace(&gyro_of(l), "[0.1,0.2]")), "imu.gyro", false),
        ("q of 11", Box::new(|l, _| drop_first_q(l)), "joints.q", false),
        ("NaN", Box::new(|l, _| l.replace(&gyro_of(l), "[0.0,NaN,0.0]")), "imu.gyro[1]", false),
        ("Infinity", Box::new(|l, _| set_q(l, 4, "Infinity")), "joints.q[4]", false),
        ("null", Box::new(|l, _| set_q(l, 2, "null")), "joints.q[2]", false),
        ("a string", Box::new(|l, _| set_q(l, 0, "\"a\"")), "joints.q[0]", false),
        ("missing imu", Box::new(|l, _| without(l, "imu")), "imu", false),
        ("missing t", Box::new(|l, _| without(l, "t")), "t", false),
        ("unknown field", Box::new(|l, _| l.replacen('{', "{\"seq\":7,", 1)), "seq", false),
        ("misspelt field", Box::new(|l, _| l.replace("\"accel\"", "\"acel\"")), "imu.acel", false),
        (
            "accelerometer beyond its range",
            Box::new(|l, _| l.replace(&accel_of(l), "[0.0,0.0,300.0]")),
            "imu.accel",
            true,
        ),
        ("time backwards", Box::new(move |l, t| with_t(l, t - 3.0 * dt)), "t", true),
        ("time repeated", Box::new(move |l, t| with_t(l, t - dt)), "t", true),
        ("time jump", Box::new(|l, t| with_t(l, t + 2.0)), "t", true),
        ("a second hello", Box::new(|_, _| r#"{"hello": {"protocol": 1}}"#.into()), "hello", true),
    ];
    let mut held = 0;
    for (name, make, field, schema_valid) in &classes {
        let f = w.frame(None);
        let good = frame_line(&f);
        let bad = make(&good, f.t);
        assert_ne!(bad, good, "{name}: the mutation did nothing");
        let r = s.send_checked(&bad, *schema_valid);
        if !schema_valid {
            let v = serde_json::from_str(&bad).unwrap_or(Value::Null);
            assert!(!s.to.is_valid(&v), "{name}: the schema accepts {bad}");
        }
        assert_eq!(r["status"], "error", "{name}: {r}");
        assert_eq!(r["error"]["field"], *field, "{name}: {r}");
        held += 1;
        assert_eq!(r["held"], held, "{name}: {r}");
        assert_eq!(
            (&r["tau"], &r["thrust_body"]),
            (&last["tau"], &last["thrust_body"]),
            "{name}: command not held"
        );
        w.apply(&r);
        // alive, and back on track with the next frame
        let f = w.frame(None);
        last = s.send(&frame_line(&f));
        assert_eq!(last["status"], "ok", "{name}, the frame after: {last}");
        w.apply(&last);
    }
    assert!(w.plant.measurement().position.z > 0.15, "the robot fell while the controller was tested");
    let status = s.close();
    assert!(status.success(), "EOF must end the session cleanly: {status}");
    let read = wairlog::read(&log).unwrap();
    assert_eq!(read.run.expect("wair.run metadata").status, "completed");
    let control = wairlog::reader::read_topic::<wairlog::ControlSample>(&log).unwrap().unwrap();
    let errors = control.samples.iter().filter(|c| c.status == "error").count();
    assert_eq!(errors, classes.len(), "every rejected line is in the log");
    assert!(read.mpc.is_some_and(|m| !m.samples.is_empty()), "the plans are in the log");
}

fn gyro_of(line: &str) -> String {
    let v: Value = serde_json::from_str(line).unwrap();
    serde_json::to_string(&v["imu"]["gyro"]).unwrap()
}

fn accel_of(line: &str) -> String {
    let v: Value = serde_json::from_str(line).unwrap();
    serde_json::to_string(&v["imu"]["accel"]).unwrap()
}

fn edit(line: &str, f: impl FnOnce(&mut serde_json::Map<String, Value>)) -> String {
    let mut v: Value = serde_json::from_str(line).unwrap();
    f(v.as_object_mut().unwrap());
    v.to_string()
}

fn without(line: &str, key: &str) -> String {
    edit(line, |o| {
        o.remove(key);
    })
}

fn with_t(line: &str, t: f64) -> String {
    edit(line, |o| {
        o.insert("t".into(), json!(t));
    })
}

fn drop_first_q(line: &str) -> String {
    edit(line, |o| {
        o["joints"]["q"].as_array_mut().unwrap().remove(0);
    })
}

/// The line with `joints.q[i]` replaced by the raw JSON token `token`.
fn set_q(line: &str, i: usize, token: &str) -> String {
    let marker = "\"__marker__\"";
    let v = edit(line, |o| {
        o["joints"]["q"][i] = json!("__marker__");
    });
    v.replace(marker, token)
}

#[test]
fn hello_comes_first_and_names_what_is_wrong() {
    let mut s = Session::spawn(&[]);
    let mut w = World::new();
    let f = w.frame(Some(-0.5));
    let r = s.send(&frame_line(&f));
    assert_eq!((&r["status"], &r["error"]["field"]), (&json!("error"), &json!("hello")), "{r}");
    let r = s.send_checked(r#"{"hello": {"protocol": 2}}"#, false);
    assert_eq!(r["error"]["field"], "hello.protocol", "{r}");
    let r = s.send(r#"{"hello": {"protocol": 1, "dt": 0.002}}"#);
    assert_eq!(r["error"]["field"], "hello.dt", "{r}");
    let r = s.send_checked(r#"{"hello": {"protocol": 1, "colour": "red"}}"#, false);
    assert_eq!(r["error"]["field"], "hello.colour", "{r}");
    let r = s.send(r#"{"hello": {"protocol": 1, "initial_q": [0,0,0,0,0,0,0,0,0,0,0,9]}}"#);
    assert_eq!(r["error"]["field"], "hello.initial_q[11]", "{r}");
    // the controller's hello says what the README says
    let h = s.send(r#"{"hello": {"protocol": 1}}"#);
    let h = &h["hello"];
    assert_eq!(h["mode"], "lockstep");
    assert_eq!(h["dt"], 0.001);
    assert_eq!(h["joint_order"][0], "FR_hip_x");
    assert_eq!(h["joint_order"][11], "HL_knee");
    assert_eq!(h["robot"]["mass_kg"].as_f64().unwrap(), hrom::Params::husky().mass);
    assert_eq!(h["robot"]["torque_max_nm"], 10.0);
    // without diagnostics a reply is the bare command; calibrating holds the first posture
    let f = w.frame(Some(-0.5));
    let r = s.send(&frame_line(&f));
    assert_eq!(r["status"], "calibrating");
    assert!(r.get("diag").is_none(), "{r}");
    assert!(s.close().success());
}

/// `--realtime`: plans are used when their solve finishes; the session answers like lockstep.
#[test]
fn realtime_timing_answers_and_plans_arrive() {
    let mut s = Session::spawn(&["--realtime"]);
    let mut w = World::new();
    let h = s.send(r#"{"hello": {"protocol": 1, "diagnostics": true}}"#);
    assert_eq!(h["hello"]["mode"], "realtime");
    for k in (1..=500).rev() {
        let f = w.frame(Some(-(k as f64) * 1e-3));
        s.send(&frame_line(&f));
    }
    // Frames come much faster than real time here, so most ticks find the solve still running
    // and are skipped; a plan must arrive all the same (bounded wait, no clock in the test).
    let mut first_plan = None;
    for k in 0..20_000 {
        let f = w.frame(None);
        let r = s.send(&frame_line(&f));
        assert_eq!(r["status"], "ok", "{r}");
        w.apply(&r);
        if r["diag"]["plan"]["init"] == false {
            first_plan = Some(k);
            break;
        }
    }
    assert!(first_plan.is_some(), "no MPC plan arrived in 20 s of sensor time");
    assert!(s.close().success());
}

#[test]
fn ctrl_c_finishes_the_controller_log() {
    let dir = tmp("sigint");
    let log = dir.join("control.mcap");
    let mut s = Session::spawn(&["--log", log.to_str().unwrap()]);
    let mut w = World::new();
    hello(&mut s);
    for k in (1..=20).rev() {
        let f = w.frame(Some(-(k as f64) * 1e-3));
        s.send(&frame_line(&f));
    }
    let kill = Command::new("kill").args(["-INT", &s.child.id().to_string()]).status().unwrap();
    assert!(kill.success());
    let status = s.child.wait().unwrap();
    assert!(!status.success(), "an interrupted session must not exit 0");
    let read = wairlog::read(&log).unwrap();
    assert_eq!(read.run.expect("wair.run metadata").status, "interrupted");
    assert!(!read.truncated);
}

/// The JSON Schema itself compiles, and the README's example session and controller hello are
/// valid against it (its bad line is not).
#[test]
fn schema_compiles_and_the_readme_session_is_valid() {
    jsonschema::validator_for(&schema()).unwrap();
    let readme = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../../README.md")).unwrap();
    let (to, from) = (validator("to_controller"), validator("from_controller"));
    let mut n = 0;
    for line in readme.lines().filter(|l| !l.contains('…')) {
        for (prefix, v) in [("> ", &to), ("< ", &from)] {
            if let Some(json) = line.strip_prefix(prefix).filter(|l| l.starts_with('{')) {
                if prefix == "> " && json.contains("NaN") {
                    assert!(serde_json::from_str::<Value>(json).is_err(), "the bad line is bad");
                    continue;
                }
                let value: Value = serde_json::from_str(json).unwrap_or_else(|e| panic!("{json}: {e}"));
                let errors: Vec<String> = v.iter_errors(&value).map(|e| e.to_string()).collect();
                assert!(errors.is_empty(), "README line {json}: {errors:?}");
                n += 1;
            }
        }
    }
    assert!(n >= 8, "the README's example session has {n} lines");
    let block = readme.split("<!-- controller-hello -->\n```json\n").nth(1).expect("the hello block");
    let hello: Value = serde_json::from_str(block.split("\n```").next().unwrap()).unwrap();
    let errors: Vec<String> = from.iter_errors(&hello).map(|e| e.to_string()).collect();
    assert!(errors.is_empty() && hello.get("hello").is_some(), "README hello: {errors:?}");
    // and it is the hello the default controller sends
    let mut s = Session::spawn(&[]);
    let live = s.send(r#"{"hello": {"protocol": 1}}"#);
    assert_eq!(live, hello, "the README's controller hello is out of date");
    assert!(s.close().success());
}
