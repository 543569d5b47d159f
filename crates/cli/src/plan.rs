//! `wair-cli plan`: one open-loop trajectory optimisation from standing still.
use crate::args::{self, FormulationArg};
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
    #[arg(long, default_value_t = 45.0, allow_negative_numbers = true)]
    slope: f64,
    /// Knot intervals per gait cycle, 1 to 64.
    #[arg(long, default_value_t = 16, allow_negative_numbers = true, value_parser = args::intervals)]
    knots: usize,
    /// Gait cycles in the horizon (knots × cycles + 1 ≤ 129).
    #[arg(long, default_value_t = 1, allow_negative_numbers = true, value_parser = args::cycles)]
    cycles: usize,
    /// Plan without thrust (T_max = 0).
    #[arg(long)]
    no_thrust: bool,
    /// Planning friction coefficient μ_plan.
    #[arg(long, default_value_t = 0.7, allow_negative_numbers = true)]
    mu: f64,
    /// Stance lean λ ∈ [0, 1]: footholds `λ h tan θ` down the slope (`colloc::Reference::lean`);
    /// the plan starts standing in that stance.
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    lean: f64,
    /// Transcription: `full` (the paper's, HROM with legs) or `torso` (legs condensed out by
    /// inverse kinematics; the MPC's default).
    #[arg(long, value_enum, default_value = "full")]
    formulation: FormulationArg,
    /// Write the plan (knot times, states, inputs, contact schedule) as JSON to this file (`-`:
    /// stdout, the summary then goes to stderr).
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
    // both are bounded by their parsers; their product is the horizon's knot count
    let knots = a.knots * a.cycles + 1;
    if knots > wair::bounds::KNOTS_MAX {
        let (max, why) = (wair::bounds::KNOTS_MAX, colloc::bounds::KNOTS_WHY);
        let msg =
            format!("--knots {} × --cycles {} + 1 = {knots} knots is above {max} ({why})", a.knots, a.cycles);
        return Err(InputError(msg).into());
    }
    if let Some(path) = &a.out {
        // before the solve: an unwritable path fails now, not after it
        outfile::check(path)?;
    }
    let params = Params::husky();
    let model = Model::new(params, a.slope.to_radians()).map_err(|e| InputError(format!("model: {e}")))?;
    let mut ps = ProblemSettings {
        knots,
        intervals_per_period: a.knots,
        mu: a.mu,
        formulation: a.formulation.0,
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
        let text = outfile::json::to_string(&json).with_context(|| format!("--out {}", path.display()))?;
        outfile::write(path, (text + "\n").as_bytes())?;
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
    let text = if a.json {
        // a non-finite report number (a failed solve) is named, not printed as null
        outfile::json::to_string(&line).context("the plan's report")? + "\n"
    } else {
        let (vector, full) = match ps.formulation {
            Formulation::Full => (33, 42),
            Formulation::Torso { .. } => (9, 18),
        };
        [
            format!(
                "open-loop plan, {}° slope, {} knots ({} cycle(s)), thrust {}",
                a.slope,
                plan.knots(),
                a.cycles,
                if a.no_thrust { "off" } else { "on" }
            ),
            format!("  status              {}", r.status.as_str()),
            format!("  SCP iterations      {}", r.scp_iterations),
            format!(
                "  max defect          {:.2e} ({vector} vector entries + rotation on the tangent of SO(3))",
                r.max_defect
            ),
            format!(
                "  max defect, {full} ent. {:.2e} (the paper's vec(R) form, incl. drift normal to SO(3))",
                r.max_defect_full
            ),
            format!("  max virtual control {:.2e}", r.max_virtual_control),
            format!("  max cone use        {:.4}", r.max_cone_use),
            format!("  thrust mean / peak  {:.2} / {:.2} N", r.mean_thrust_n, r.peak_thrust_n),
            format!("  solve time          {:.1} ms\n", r.solve_time_s * 1e3),
        ]
        .join("\n")
    };
    if a.out.as_deref().is_some_and(outfile::is_stdout) {
        eprint!("{text}");
    } else {
        outfile::stdout(&text)?;
    }
    Ok(())
}
