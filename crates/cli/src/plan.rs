//! `wair-cli plan`: one open-loop trajectory optimisation from standing still.
use crate::InputError;
use anyhow::{Context, Result};
use clap::Args;
use colloc::{Formulation, Planner, ProblemSettings, ScpSettings};
use hrom::{layout, Model, Params};
use nalgebra::Vector3;
use std::path::PathBuf;

/// Arguments of `wair-cli plan`.
#[derive(Args, Debug)]
pub struct PlanArgs {
    /// Slope angle θ (deg), 0–180.
    #[arg(long, default_value_t = 45.0)]
    slope: f64,
    /// Knot intervals per gait cycle.
    #[arg(long, default_value_t = 16)]
    knots: usize,
    /// Gait cycles in the horizon.
    #[arg(long, default_value_t = 1)]
    cycles: usize,
    /// Plan without thrust (T_max = 0).
    #[arg(long)]
    no_thrust: bool,
    /// Planning friction coefficient μ_plan.
    #[arg(long, default_value_t = 0.7)]
    mu: f64,
    /// Stance lean λ ∈ [0, 1]: footholds `λ h tan θ` down the slope (`colloc::Reference::lean`);
    /// the plan starts standing in that stance.
    #[arg(long, default_value_t = 0.0)]
    lean: f64,
    /// Transcription: `full` (the paper's, HROM with legs) or `torso` (legs condensed out by
    /// inverse kinematics; the MPC's default).
    #[arg(long, default_value = "full", value_parser = clap::builder::PossibleValuesParser::new(Formulation::NAMES))]
    formulation: String,
    /// Write the plan (knot times, states, inputs, contact schedule) as JSON to this file.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Print one JSON line instead of a table.
    #[arg(long)]
    json: bool,
}

/// Runs `wair-cli plan`.
pub fn run(a: PlanArgs) -> Result<()> {
    if !a.slope.is_finite() || !(0.0..=180.0).contains(&a.slope) {
        return Err(InputError(format!("--slope {} is outside [0, 180] deg", a.slope)).into());
    }
    if a.knots < 1 || a.cycles < 1 {
        return Err(InputError("--knots and --cycles must be at least 1".into()).into());
    }
    let params = Params::husky();
    let model = Model::new(params, a.slope.to_radians()).map_err(|e| InputError(format!("model: {e}")))?;
    let mut ps = ProblemSettings {
        knots: a.knots * a.cycles + 1,
        intervals_per_period: a.knots,
        mu: a.mu,
        formulation: Formulation::from_name(&a.formulation)
            .ok_or_else(|| InputError(format!("--formulation {}", a.formulation)))?,
        ..Default::default()
    };
    if a.no_thrust {
        ps.thrust_max = 0.0;
    }
    ps.reference.lean = a.lean;
    let mut planner =
        Planner::new(model, ps, ScpSettings::default()).map_err(|e| InputError(format!("planner: {e}")))?;
    // standing still: legs straight down at the nominal length, or on the leaned footholds at
    // the reference height
    let x0 = if a.lean == 0.0 {
        layout::standing_state(&Vector3::new(0.0, 0.0, params.nominal_leg_length), params.nominal_height())
    } else {
        let q0 = ps.reference.leaned_posture(a.slope.to_radians(), &params);
        layout::standing_state(&Vector3::from(q0), ps.reference.height)
    };
    let plan = planner.plan(0.0, &x0).context("planning")?;
    let r = &plan.report;
    if let Some(path) = &a.out {
        let rows = |v: &[nalgebra::SVector<f64, { hrom::NX }>]| -> Vec<Vec<f64>> {
            v.iter().map(|x| x.as_slice().to_vec()).collect()
        };
        let json = serde_json::json!({
            "slope_deg": a.slope,
            "t": plan.t,
            "x": rows(&plan.x),
            "u": plan.u.iter().map(|u| u.as_slice().to_vec()).collect::<Vec<_>>(),
            "stance": plan.stance,
            "status": r.status.as_str(),
        });
        std::fs::write(path, serde_json::to_string(&json)? + "\n")
            .with_context(|| format!("writing --out {}", path.display()))?;
    }
    let line = serde_json::json!({
        "status": r.status.as_str(),
        "scp_iterations": r.scp_iterations,
        "max_defect": r.max_defect,
        "max_defect_full": r.max_defect_full,
        "max_virtual_control": r.max_virtual_control,
        "max_cone_use": r.max_cone_use,
        "mean_thrust_n": r.mean_thrust_n,
        "peak_thrust_n": r.peak_thrust_n,
        "solve_ms": r.solve_time_s * 1e3,
    });
    if a.json {
        println!("{line}");
    } else {
        println!(
            "open-loop plan, {}° slope, {} knots ({} cycle(s)), thrust {}",
            a.slope,
            plan.knots(),
            a.cycles,
            if a.no_thrust { "off" } else { "on" }
        );
        println!("  status              {}", r.status.as_str());
        println!("  SCP iterations      {}", r.scp_iterations);
        let (vector, full) = match ps.formulation {
            Formulation::Full => (33, 42),
            Formulation::Torso { .. } => (9, 18),
        };
        println!(
            "  max defect          {:.2e} ({vector} vector entries + rotation on the tangent of SO(3))",
            r.max_defect
        );
        println!(
            "  max defect, {full} ent. {:.2e} (the paper's vec(R) form, incl. drift normal to SO(3))",
            r.max_defect_full
        );
        println!("  max virtual control {:.2e}", r.max_virtual_control);
        println!("  max cone use        {:.4}", r.max_cone_use);
        println!("  thrust mean / peak  {:.2} / {:.2} N", r.mean_thrust_n, r.peak_thrust_n);
        println!("  solve time          {:.1} ms", r.solve_time_s * 1e3);
    }
    Ok(())
}
