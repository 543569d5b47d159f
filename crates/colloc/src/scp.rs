//! The SCvx loop (Mao, Szmuk, Açıkmeşe 2018) over [`crate::problem::Problem`].
//!
//! Each iteration linearises defects and foot constraints about the iterate, solves the convex
//! subproblem with virtual control ν (exact L1 penalty λ‖ν‖₁, slacks ν⁺, ν⁻ ≥ 0) inside a
//! trust-region box `|δ_i| ≤ r σ_i`, and compares the actual reduction of the nonlinear penalised
//! cost `J = cost + λ (Σ|defects| + Σ|foot errors|)` with the predicted reduction of its convex
//! model: `ρ = (J(z̄) − J(z)) / (J(z̄) − L(δ, ν))`. `ρ < ρ0` rejects the step and shrinks r;
//! otherwise the step is accepted and r shrinks if `ρ < ρ1`, grows if `ρ ≥ ρ2`.

use crate::plan::{Plan, PlanReport, ScpStatus};
use crate::problem::Problem;
use clarabel::solver::SolverStatus;
use hrom::layout;

pub(crate) fn run(p: &mut Problem, max_iter: usize, radius: &mut f64) -> PlanReport {
    let sc = p.scp;
    let lam = p.ps.weights.virtual_control;
    p.prepare();
    let mut m = p.merit(false);
    let mut j = m.penalised(lam);
    let mut rep = PlanReport {
        status: ScpStatus::MaxIterations,
        max_virtual_control: f64::INFINITY,
        ..PlanReport::default()
    };
    let mut failures = 0;
    for _ in 0..max_iter {
        rep.scp_iterations += 1;
        p.linearise(*radius);
        let (res, l, _step) = p.solve_qp();
        rep.qp_solves += 1;
        rep.qp_iterations += res.iterations;
        let ok = matches!(res.status, SolverStatus::Solved | SolverStatus::AlmostSolved);
        if !ok || !l.is_finite() {
            failures += 1;
            *radius *= sc.shrink;
            if failures >= 2 || *radius < sc.trust_min {
                rep.status = ScpStatus::QpFailed;
                break;
            }
            continue;
        }
        failures = 0;
        rep.max_virtual_control = p.nu_max;
        let pred = j - l;
        let mut mc = p.merit(true);
        let mut jc = mc.penalised(lam);
        let scale = j.abs().max(1.0);
        if pred <= sc.opt_tol * scale {
            // Stationary for the penalised problem.
            if jc <= j {
                p.accept();
                m = mc;
            }
            rep.status = if m.max_defect <= sc.defect_tol
                && m.max_foot_error <= sc.defect_tol
                && m.max_terminal_error <= sc.defect_tol
                && p.nu_max <= sc.virtual_tol
            {
                ScpStatus::Converged
            } else {
                ScpStatus::Infeasible
            };
            break;
        }
        let mut rho = (j - jc) / pred;
        if sc.second_order_correction && rho < sc.rho2 && pred > sc.opt_tol * scale {
            // Second-order correction against the Maratos effect of the L1 merit.
            p.apply_second_order_correction();
            let (res2, _l2, _) = p.solve_qp();
            rep.qp_solves += 1;
            rep.qp_iterations += res2.iterations;
            if matches!(res2.status, SolverStatus::Solved | SolverStatus::AlmostSolved) {
                let m2 = p.merit(true);
                let j2 = m2.penalised(lam);
                if j2 < jc {
                    mc = m2;
                    jc = j2;
                    rho = (j - jc) / pred;
                } else {
                    // restore the plain candidate (re-solve is not needed: recompute by retraction)
                    p.linearise(*radius);
                    let _ = p.solve_qp();
                    rep.qp_solves += 1;
                    mc = p.merit(true);
                    jc = mc.penalised(lam);
                }
            }
        }
        if rho.is_nan() || rho < sc.rho0 {
            *radius *= sc.shrink;
            if *radius < sc.trust_min {
                rep.status = ScpStatus::TrustRegionCollapsed;
                break;
            }
            continue;
        }
        p.accept();
        m = mc;
        j = jc;
        if rho < sc.rho1 {
            *radius = (*radius * sc.shrink).max(sc.trust_min);
        } else if rho >= sc.rho2 {
            *radius = (*radius * sc.grow).min(sc.trust_max);
        }
    }
    rep.max_defect = m.max_defect;
    rep.max_defect_full = m.max_defect_full;
    rep.max_foot_error = m.max_foot_error;
    rep.cost = m.cost;
    rep.trust_radius = *radius;
    rep.max_cone_use = p.max_cone_use();
    rep
}

/// Copies the iterate of `p` into `plan` (no allocation: `plan` has `p.n` knots).
pub(crate) fn write_plan(p: &mut Problem, plan: &mut Plan, rep: PlanReport) {
    let n = p.n;
    plan.t.copy_from_slice(&p.t);
    plan.x.copy_from_slice(&p.x);
    plan.u.copy_from_slice(&p.u);
    p.knot_derivatives(&mut plan.xdot);
    plan.force_ok.copy_from_slice(&p.force_ok);
    plan.foot_target.copy_from_slice(&p.target);
    let g = p.ps.gait;
    for k in 0..n - 1 {
        let tm = 0.5 * (p.t[k] + p.t[k + 1]);
        for leg in 0..hrom::N_LEGS {
            plan.stance[k][leg] = g.in_stance(leg, tm);
        }
    }
    let mut rep = rep;
    let mut mean = 0.0;
    let mut peak: f64 = 0.0;
    for k in 0..n {
        let tn = layout::thrust(&p.u[k]).norm();
        peak = peak.max(tn);
        mean += p.w[k] * tn;
    }
    let dur = p.t[n - 1] - p.t[0];
    rep.mean_thrust_n = if dur > 0.0 { mean / dur } else { 0.0 };
    rep.peak_thrust_n = peak;
    plan.report = rep;
}
