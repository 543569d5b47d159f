//! `wair-cli model eval`: one JSON object in, one JSON object out — a way to cross-check HROM from
//! any language. `wair-cli model urdf`: the Rapier plant as URDF, for other simulators.
use crate::InputError;
use anyhow::{Context, Result};
use clap::{Args, Subcommand};
use hrom::ground::ground_forces;
use hrom::kinematics::{foot_position, foot_velocity};
use hrom::{layout, Dfdu, Dfdx, Input, Model, Params, State, NU, NX};
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};
use std::io::Read;
use std::path::PathBuf;

/// Subcommands of `wair-cli model`.
#[derive(Subcommand, Debug)]
pub enum ModelCommand {
    /// Read `{"slope_deg": θ, "x": [42], "u": [27], "params": {...}?}` and print
    /// `{"xdot": [42], "feet": [[x,y,z]×4], "feet_vel": [[x,y,z]×4], "ground_u_g": [12]}`.
    Eval(EvalArgs),
    /// Print Husky's URDF, built from the same parameters as the Rapier plant (links, masses,
    /// inertias, joint axes and limits, ball feet, IMU and thrust frames at the torso COM).
    Urdf(UrdfArgs),
}

/// Arguments of `wair-cli model urdf`.
#[derive(Args, Debug)]
pub struct UrdfArgs {
    /// Write the URDF here instead of stdout.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Scenario TOML whose robot to describe (`robot`, `[plant]` joint ranges, torque limit,
    /// foot radius); default the default scenario's.
    #[arg(long)]
    config: Option<PathBuf>,
}

/// Arguments of `wair-cli model eval`.
#[derive(Args, Debug)]
pub struct EvalArgs {
    /// Read the JSON object from this file instead of stdin.
    #[arg(long)]
    input: Option<PathBuf>,
    /// Also print the analytic Jacobians `dfdx` (42 rows of 42) and `dfdu` (42 rows of 27).
    #[arg(long)]
    jacobians: bool,
}

/// The JSON request.
#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
struct Request {
    /// Slope angle θ (deg), 0–180.
    slope_deg: f64,
    /// State, 42 entries (hrom layout).
    x: Vec<f64>,
    /// Input, 27 entries (hrom layout).
    u: Vec<f64>,
    /// Optional overrides of the default parameters.
    #[serde(default)]
    params: ParamsOverride,
}

/// Optional overrides of [`Params`]; every field keeps its unit from `hrom::Params`.
#[derive(Deserialize, Debug, Default)]
#[serde(deny_unknown_fields)]
struct ParamsOverride {
    /// `"husky"` (default, 6.32 kg) or `"hardware"` (7.6 kg).
    preset: Option<String>,
    mass: Option<f64>,
    inertia: Option<[f64; 3]>,
    hip_offset: Option<[[f64; 3]; 4]>,
    gravity: Option<f64>,
    thrust_max: Option<f64>,
    ground: Option<GroundOverride>,
}

#[derive(Deserialize, Debug, Default)]
#[serde(deny_unknown_fields)]
struct GroundOverride {
    k1: Option<f64>,
    k2: Option<f64>,
    mu_s: Option<f64>,
    mu_c: Option<f64>,
    mu_v: Option<f64>,
    v_s: Option<f64>,
    v_eps: Option<f64>,
}

impl ParamsOverride {
    fn apply(&self) -> Result<Params, InputError> {
        let mut p = match self.preset.as_deref() {
            None | Some("husky") => Params::husky(),
            Some("hardware") => Params::husky_hardware(),
            Some(other) => {
                return Err(InputError(format!("params.preset: unknown preset {other:?} (husky, hardware)")))
            }
        };
        let set = |dst: &mut f64, v: Option<f64>| {
            if let Some(v) = v {
                *dst = v;
            }
        };
        set(&mut p.mass, self.mass);
        if let Some(i) = self.inertia {
            p.inertia = i.into();
        }
        if let Some(h) = self.hip_offset {
            p.hip_offset = h.map(Into::into);
        }
        set(&mut p.gravity, self.gravity);
        set(&mut p.thrust_max, self.thrust_max);
        if let Some(g) = &self.ground {
            set(&mut p.ground.k1, g.k1);
            set(&mut p.ground.k2, g.k2);
            set(&mut p.ground.mu_s, g.mu_s);
            set(&mut p.ground.mu_c, g.mu_c);
            set(&mut p.ground.mu_v, g.mu_v);
            set(&mut p.ground.v_s, g.v_s);
            set(&mut p.ground.v_eps, g.v_eps);
        }
        p.validate().map_err(|e| InputError(format!("params: {e}")))?;
        Ok(p)
    }
}

/// The JSON answer. Every number is checked finite before it is printed.
#[derive(Serialize, Debug)]
struct Answer {
    xdot: Vec<f64>,
    feet: Vec<[f64; 3]>,
    feet_vel: Vec<[f64; 3]>,
    ground_u_g: Vec<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    dfdx: Option<Vec<Vec<f64>>>,
    #[serde(skip_serializing_if = "Option::is_none")]
    dfdu: Option<Vec<Vec<f64>>>,
}

/// HROM at `(x, u)`: derivative, feet, ground forces and (optionally) the Jacobians.
fn evaluate(model: &Model, params: &Params, x: &State, u: &Input, with_jacobians: bool) -> Answer {
    let mut xdot = State::zeros();
    model.f(x, u, &mut xdot);
    let mut answer = Answer {
        xdot: xdot.as_slice().to_vec(),
        feet: (0..4).map(|i| foot_position(params, x, i).into()).collect(),
        feet_vel: (0..4).map(|i| foot_velocity(params, x, i).into()).collect(),
        ground_u_g: ground_forces(params, x).iter().flat_map(|f| [f.x, f.y, f.z]).collect(),
        dfdx: None,
        dfdu: None,
    };
    if with_jacobians {
        let mut a = Box::new(Dfdx::zeros());
        let mut b = Box::new(Dfdu::zeros());
        model.jacobians(x, u, &mut a, &mut b);
        let rows = |m: &dyn Fn(usize, usize) -> f64, cols: usize| -> Vec<Vec<f64>> {
            (0..NX).map(|i| (0..cols).map(|j| m(i, j)).collect()).collect()
        };
        answer.dfdx = Some(rows(&|i, j| a[(i, j)], NX));
        answer.dfdu = Some(rows(&|i, j| b[(i, j)], NU));
    }
    answer
}

/// The input entries that make the output non-finite: the fewest, found by putting entries back
/// to a standing robot at rest (largest departures first) until the output is finite, then
/// dropping those not needed. `None` if even the standing robot's output is not finite (then the
/// parameters are to blame).
fn culprits(model: &Model, params: &Params, x: &State, u: &Input, jac: bool) -> Option<Vec<(String, f64)>> {
    let rest_x =
        layout::standing_state(&Vector3::new(0.0, 0.0, params.nominal_leg_length), params.nominal_height());
    let entries: Vec<(String, f64, f64)> = (0..NX)
        .map(|i| (format!("x[{i}]"), x[i], rest_x[i]))
        .chain((0..NU).map(|j| (format!("u[{j}]"), u[j], 0.0)))
        .collect();
    let finite_with = |reset: &[bool]| {
        let (mut x1, mut u1) = (*x, *u);
        for (k, r) in reset.iter().enumerate() {
            if *r {
                if k < NX {
                    x1[k] = rest_x[k];
                } else {
                    u1[k - NX] = 0.0;
                }
            }
        }
        outfile::json::check(&evaluate(model, params, &x1, &u1, jac)).is_ok()
    };
    let mut order: Vec<usize> = (0..entries.len()).collect();
    order.sort_by(|&a, &b| {
        let d = |k: usize| (entries[k].1 - entries[k].2).abs();
        d(b).total_cmp(&d(a))
    });
    let mut reset = vec![false; entries.len()];
    let mut found = false;
    for &k in &order {
        reset[k] = true;
        if finite_with(&reset) {
            found = true;
            break;
        }
    }
    if !found {
        return None;
    }
    for &k in order.iter().rev() {
        if reset[k] {
            reset[k] = false;
            if !finite_with(&reset) {
                reset[k] = true;
            }
        }
    }
    Some(entries.into_iter().zip(reset).filter(|(_, r)| *r).map(|((name, v, _), _)| (name, v)).collect())
}

/// Evaluates one request: the answer as JSON text, every number finite, or an error naming the
/// input that is wrong or that makes an output non-finite.
fn eval(text: &str, with_jacobians: bool) -> Result<String, InputError> {
    let req: Request =
        serde_json::from_str(text).map_err(|e| InputError(format!("invalid request JSON: {e}")))?;
    if req.x.len() != NX {
        return Err(InputError(format!("x: expected {NX} numbers, got {}", req.x.len())));
    }
    if req.u.len() != NU {
        return Err(InputError(format!("u: expected {NU} numbers, got {}", req.u.len())));
    }
    if let Some(i) = req.x.iter().position(|v| !v.is_finite()) {
        return Err(InputError(format!("x[{i}] is not finite")));
    }
    if let Some(i) = req.u.iter().position(|v| !v.is_finite()) {
        return Err(InputError(format!("u[{i}] is not finite")));
    }
    if !req.slope_deg.is_finite() || !(0.0..=180.0).contains(&req.slope_deg) {
        return Err(InputError(format!("slope_deg = {} is outside [0, 180]", req.slope_deg)));
    }
    let params = req.params.apply()?;
    let model =
        Model::new(params, req.slope_deg.to_radians()).map_err(|e| InputError(format!("model: {e}")))?;
    let x = State::from_column_slice(&req.x);
    let u = Input::from_column_slice(&req.u);
    let answer = evaluate(&model, &params, &x, &u, with_jacobians);
    match outfile::json::to_string(&answer) {
        Ok(text) => Ok(text),
        Err(outfile::json::Error::NonFinite(n)) => {
            let cause = match culprits(&model, &params, &x, &u, with_jacobians) {
                Some(c) => {
                    let named: Vec<String> = c.iter().take(6).map(|(k, v)| format!("{k} = {v:e}")).collect();
                    let more = if c.len() > 6 { format!(" and {} more", c.len() - 6) } else { String::new() };
                    format!("caused by {}{more}", named.join(", "))
                }
                None => "caused by the params (a standing robot gives the same)".into(),
            };
            Err(InputError(format!("{} is {} for this input: f64 overflows, {cause}", n.field, n.value)))
        }
        Err(e) => Err(InputError(format!("encoding the answer: {e}"))),
    }
}

/// Runs `wair-cli model …`.
pub fn run(cmd: ModelCommand) -> Result<()> {
    match cmd {
        ModelCommand::Urdf(args) => {
            let sc = crate::control::load_scenario(args.config.as_ref())?;
            let text = sim::urdf::urdf(&sc.plant_config()).map_err(|e| InputError(e.to_string()))?;
            match &args.out {
                Some(p) => std::fs::write(p, text).with_context(|| format!("writing {}", p.display()))?,
                None => print!("{text}"),
            }
            Ok(())
        }
        ModelCommand::Eval(args) => {
            let text = match &args.input {
                Some(path) => std::fs::read_to_string(path)
                    .map_err(|e| InputError(format!("--input {}: {e}", path.display())))?,
                None => {
                    let mut s = String::new();
                    std::io::stdin().read_to_string(&mut s).context("reading stdin")?;
                    s
                }
            };
            let out = eval(&text, args.jacobians)?;
            outfile::stdout(&(out + "\n"))?;
            Ok(())
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn request(x_len: usize, extra: &str) -> String {
        let mut x = vec![0.0; x_len];
        for (i, v) in x.iter_mut().enumerate().take(12) {
            *v = if i % 3 == 2 { 0.3 } else { 0.0 };
        }
        if x_len == NX {
            for i in [24, 28, 32] {
                x[i] = 1.0;
            }
            x[35] = 0.2585;
        }
        format!(r#"{{"slope_deg": 45, "x": {x:?}, "u": {:?}{extra}}}"#, vec![0.0; NU])
    }

    #[test]
    fn evaluates_a_standing_state() {
        let out: serde_json::Value = serde_json::from_str(&eval(&request(NX, ""), true).unwrap()).unwrap();
        let xdot = out["xdot"].as_array().unwrap();
        assert_eq!(xdot.len(), NX);
        // No forces: the COM accelerates with gravity in S, g_S(45°) = 9.81 (−sin, 0, −cos).
        let g = 9.81 * 45f64.to_radians().sin();
        assert!((xdot[39].as_f64().unwrap() + g).abs() < 1e-12);
        assert_eq!(out["feet"].as_array().unwrap().len(), 4);
        assert_eq!(out["ground_u_g"].as_array().unwrap().len(), 12);
        assert_eq!(out["dfdx"].as_array().unwrap().len(), NX);
    }

    #[test]
    fn bad_requests_name_the_problem() {
        let e = eval(&request(41, ""), false).unwrap_err().0;
        assert!(e.contains("x: expected 42"), "{e}");
        let e = eval(&request(NX, r#", "bogus": 1"#), false).unwrap_err().0;
        assert!(e.contains("bogus"), "{e}");
        let e = eval(&request(NX, r#", "params": {"mass": -1}"#), false).unwrap_err().0;
        assert!(e.contains("mass"), "{e}");
        let e = eval(&request(NX, r#", "params": {"ground": {"k9": 1}}"#), false).unwrap_err().0;
        assert!(e.contains("k9"), "{e}");
        let e =
            eval(&request(NX, "").replace("\"slope_deg\": 45", "\"slope_deg\": 200"), false).unwrap_err().0;
        assert!(e.contains("slope_deg"), "{e}");
        let e = eval(&request(NX, "").replacen("[0.0,", "[NaN,", 1), false).unwrap_err().0;
        assert!(e.contains("invalid request JSON"), "{e}");
    }

    /// An output that overflows is an error naming the output and the input entries behind it,
    /// never `null` in the answer.
    #[test]
    fn non_finite_outputs_name_the_input() {
        // the issue's request: every state entry 1e308
        let x = vec![1e308; NX];
        let text = format!(r#"{{"slope_deg": 45, "x": {x:?}, "u": {:?}}}"#, vec![0.0; NU]);
        let e = eval(&text, false).expect_err("an error").0;
        assert!(e.contains("is NaN") || e.contains("is inf"), "{e}");
        assert!(e.contains("caused by x["), "{e}");
        // one huge leg length (the foot deep in the ground overflows the ground model): named alone
        let mut req: serde_json::Value = serde_json::from_str(&request(NX, "")).unwrap();
        req["x"][5] = serde_json::json!(1e306);
        let e = eval(&req.to_string(), true).expect_err("an error").0;
        assert!(e.contains("caused by x[5] = 1e306") && !e.contains("more"), "{e}");
        // a huge joint rate is linear in f_ROM: finite, answered
        let mut req: serde_json::Value = serde_json::from_str(&request(NX, "")).unwrap();
        req["x"][13] = serde_json::json!(1e200);
        eval(&req.to_string(), false).unwrap();
        // a huge but harmless input still evaluates
        let mut req: serde_json::Value = serde_json::from_str(&request(NX, "")).unwrap();
        req["u"][26] = serde_json::json!(1e6);
        eval(&req.to_string(), true).unwrap();
    }
}
