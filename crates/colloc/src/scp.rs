//! The SCvx loop (Mao, Szmuk, Açıkmeşe 2018) over one [`Transcription`], and [`Scp`], which owns
//! what the loop works on: the [`Horizon`], the [`Iterate`] and the transcription.
//!
//! Each iteration linearises defects and foot constraints about the iterate, solves the convex
//! subproblem with virtual control ν (exact L1 penalty λ‖ν‖₁, slacks ν⁺, ν⁻ ≥ 0) inside a
//! trust-region box `|δ_i| ≤ r σ_i`, and compares the actual reduction of the nonlinear penalised
//! cost `J = cost + λ (Σ|defects| + Σ|foot errors|)` with the predicted reduction of its convex
//! model: `ρ = (J(z̄) − J(z)) / (J(z̄) − L(δ, ν))`. `ρ < ρ0` rejects the step and shrinks r;
//! otherwise the step is accepted and r shrinks if `ρ < ρ1`, grows if `ρ ≥ ρ2`.

use crate::error::CollocError;
use crate::horizon::Horizon;
use crate::iterate::{Iterate, Point};
use crate::plan::{Plan, PlanReport, ScpStatus};
use crate::settings::{Formulation, ProblemSettings, ScpSettings};
use crate::transcription::full::FullQp;
use crate::transcription::torso::TorsoQp;
use crate::transcription::{QpStep, Transcription};
use clarabel::solver::SolverStatus;
use hrom::{layout, Model, State, N_LEGS};

/// One problem under SCP: the horizon, the iterate and the transcription chosen by
/// [`ProblemSettings::formulation`] — the one place that dispatches on it.
pub(crate) struct Scp {
    pub(crate) hz: Horizon,
    pub(crate) it: Iterate,
    pub(crate) tr: Box<dyn Transcription>,
}

impl Scp {
    /// Validates the settings and allocates the horizon, the iterate and the transcription's
    /// workspace; `scp` gives the QP options its structures are built with.
    pub(crate) fn new(model: Model, ps: ProblemSettings, scp: &ScpSettings) -> Result<Self, CollocError> {
        ps.validate()?;
        scp.validate()?;
        let tr: Box<dyn Transcription> = match ps.formulation {
            Formulation::Full => Box::new(FullQp::new(&model, &ps, scp)),
            Formulation::Torso { joint_torque_max } => {
                Box::new(TorsoQp::new(&model, &ps, scp, joint_torque_max))
            }
        };
        Ok(Self { hz: Horizon::new(model, ps), it: Iterate::new(ps.knots), tr })
    }

    /// Sets the horizon from `t0` (s) and `x0` and makes its QP structure active; returns
    /// whether a structure had to be built. Errors for non-finite input.
    pub(crate) fn set_horizon(&mut self, t0: f64, x0: &State) -> Result<bool, CollocError> {
        self.hz.set(t0, x0)?;
        let built = self.tr.select_structure(&self.hz);
        self.tr.set_horizon(&self.hz);
        Ok(built)
    }

    /// Builds (with their Clarabel workspaces) the structures of every horizon start over
    /// `span` seconds, sampled 16 times per knot step, so that later horizons at any start time
    /// of a periodic schedule find theirs ready; stops when the cache is full. Leaves the
    /// horizon's times at the last sample; the next [`Self::set_horizon`] sets them again.
    pub(crate) fn prebuild_structures(&mut self, span: f64) {
        let h = self.hz.ps.h();
        let samples = (span / h * 16.0).ceil() as usize;
        for i in 0..samples {
            self.hz.set_times(i as f64 * h / 16.0);
            if self.tr.select_structure(&self.hz) {
                // set-up and one solve of the all-zero problem: Clarabel sizes its remaining
                // workspaces on a first solve
                let _ = self.tr.qp().solve();
            }
            if self.tr.structures().full {
                break;
            }
        }
    }

    /// Runs SCP from the current iterate with `settings` (its `max_iterations`, tolerances,
    /// trust-region rule, second-order correction and Clarabel tolerance `qp_tol`; the other QP
    /// options are those the structures were built with). `radius` is the trust radius in and
    /// out.
    pub(crate) fn run(&mut self, settings: &ScpSettings, radius: &mut f64) -> PlanReport {
        run(self.tr.as_mut(), &self.hz, &mut self.it, settings, radius)
    }

    /// Copies the iterate into `plan` (no allocation: `plan` has as many knots) with `rep`.
    pub(crate) fn write_plan(&self, plan: &mut Plan, rep: PlanReport) {
        let (hz, it) = (&self.hz, &self.it);
        let n = hz.n;
        plan.t.copy_from_slice(&hz.t);
        plan.x.copy_from_slice(&it.x);
        plan.u.copy_from_slice(&it.u);
        for k in 0..n {
            hz.model.f(&it.x[k], &it.u[k], &mut plan.xdot[k]);
        }
        plan.force_ok.copy_from_slice(&hz.force_ok);
        plan.foot_target.copy_from_slice(&hz.target);
        for k in 0..n - 1 {
            for leg in 0..N_LEGS {
                plan.stance[k][leg] = hz.stance_on_interval(leg, k);
            }
        }
        let mut rep = rep;
        let mut mean = 0.0;
        let mut peak: f64 = 0.0;
        for k in 0..n {
            let tn = layout::thrust(&it.u[k]).norm();
            peak = peak.max(tn);
            mean += hz.w[k] * tn;
        }
        let dur = hz.t[n - 1] - hz.t[0];
        rep.mean_thrust_n = if dur > 0.0 { mean / dur } else { 0.0 };
        rep.peak_thrust_n = peak;
        plan.report = rep;
    }
}

fn solved(s: SolverStatus) -> bool {
    matches!(s, SolverStatus::Solved | SolverStatus::AlmostSolved)
}

/// Predicted merit of a step, +∞ without one.
fn predicted(q: &QpStep) -> f64 {
    q.step.map_or(f64::INFINITY, |s| s.predicted)
}

/// The SCvx loop: at most `settings.max_iterations` iterations from the iterate `it` on the
/// horizon `hz`; the trust radius `radius` in and out.
pub(crate) fn run(
    tr: &mut dyn Transcription,
    hz: &Horizon,
    it: &mut Iterate,
    settings: &ScpSettings,
    radius: &mut f64,
) -> PlanReport {
    let sc = settings;
    let lam = hz.ps.weights.virtual_control;
    tr.qp().set_tol(sc.qp_tol);
    tr.prepare(hz, it);
    let mut m = tr.merit(hz, it, Point::Current);
    let mut j = m.penalised(lam);
    let mut rep = PlanReport {
        status: ScpStatus::MaxIterations,
        max_virtual_control: f64::INFINITY,
        ..PlanReport::default()
    };
    // max |ν| of the last QP solve with a finite solution
    let mut nu_max = 0.0;
    let mut failures = 0;
    for _ in 0..sc.max_iterations {
        rep.scp_iterations += 1;
        tr.linearise(hz, it, *radius);
        let q = tr.solve(hz, it);
        rep.qp_solves += 1;
        rep.qp_iterations += q.result.iterations;
        if let Some(s) = q.step {
            nu_max = s.max_virtual_control;
        }
        let l = predicted(&q);
        if !solved(q.result.status) || !l.is_finite() {
            failures += 1;
            *radius *= sc.shrink;
            if failures >= 2 || *radius < sc.trust_min {
                rep.status = ScpStatus::QpFailed;
                break;
            }
            continue;
        }
        failures = 0;
        rep.max_virtual_control = nu_max;
        let pred = j - l;
        let mut mc = tr.merit(hz, it, Point::Candidate);
        let mut jc = mc.penalised(lam);
        let scale = j.abs().max(1.0);
        if pred <= sc.opt_tol * scale {
            // Stationary for the penalised problem.
            if jc <= j {
                it.accept();
                m = mc;
            }
            rep.status = if m.max_defect <= sc.defect_tol
                && m.max_foot_error <= sc.defect_tol
                && m.max_terminal_error <= sc.defect_tol
                && nu_max <= sc.virtual_tol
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
            tr.second_order_correction(hz);
            let q2 = tr.solve(hz, it);
            rep.qp_solves += 1;
            rep.qp_iterations += q2.result.iterations;
            if let Some(s) = q2.step {
                nu_max = s.max_virtual_control;
            }
            if solved(q2.result.status) {
                let m2 = tr.merit(hz, it, Point::Candidate);
                let j2 = m2.penalised(lam);
                if j2 < jc {
                    mc = m2;
                    jc = j2;
                    rho = (j - jc) / pred;
                } else {
                    // back to the plain candidate: linearise and solve again
                    tr.linearise(hz, it, *radius);
                    if let Some(s) = tr.solve(hz, it).step {
                        nu_max = s.max_virtual_control;
                    }
                    rep.qp_solves += 1;
                    mc = tr.merit(hz, it, Point::Candidate);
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
        it.accept();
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
    rep.max_cone_use = hz.max_cone_use(it);
    rep
}

#[cfg(test)]
pub(crate) mod tests {
    //! The transcriptions' structure policies, seen through the SCP problem.
    use super::Scp;
    use crate::qp::QpData;
    use crate::settings::MpcSettings;
    use clarabel::algebra::CscMatrix;
    use clarabel::qdldl::{QDLDLFactorisation, QDLDLSettingsBuilder};
    use hrom::{Model, Params, N_LEGS};

    /// The MPC defaults with the full transcription (the one with per-pattern structures).
    pub(crate) fn full_mpc() -> MpcSettings {
        let mut s = MpcSettings::default();
        s.problem.formulation = crate::Formulation::Full;
        s
    }

    /// `(nnz(L), Σ_j nnz(L_j)²)` of QDLDL's AMD-ordered factor of the KKT pattern
    /// `[I Aᵀ; A −I]` of a QP (the flop count of the numeric factorisation up to a constant;
    /// Clarabel factors this pattern once per interior-point iteration).
    fn factor_cost(qp: &QpData) -> (usize, usize) {
        let (n, m) = (qp.n, qp.m);
        let (colptr, rowval) = qp.pattern();
        let (mut ii, mut jj) = (vec![], vec![]);
        for j in 0..n {
            ii.push(j);
            jj.push(j);
            for &r in &rowval[colptr[j]..colptr[j + 1]] {
                ii.push(j);
                jj.push(n + r);
            }
        }
        for r in n..n + m {
            ii.push(r);
            jj.push(r);
        }
        let v = vec![1.0; ii.len()];
        let kkt = CscMatrix::new_from_triplets(n + m, n + m, ii, jj, v);
        let signs = (0..n + m).map(|i| if i < n { 1 } else { -1 }).collect();
        let opts = QDLDLSettingsBuilder::default().Dsigns(signs).build().unwrap();
        let f = QDLDLFactorisation::new(&kkt, Some(opts)).unwrap();
        let cp = &f.L.colptr;
        (f.nnzL(), (0..n + m).map(|j| (cp[j + 1] - cp[j]).pow(2)).sum())
    }

    /// The reason for contact-aware structures: a trot horizon factors with fewer flops than
    /// the all-feet pattern (the model-wide pattern used before).
    #[test]
    fn contact_aware_pattern_factors_cheaper() {
        let s = full_mpc();
        let model = Model::new(Params::husky(), 0.7).unwrap();
        let mut p = Scp::new(model, s.problem, &s.scp).unwrap();
        p.hz.set_times(0.0);
        assert!(p.tr.select_structure(&p.hz));
        let (l_trot, f_trot) = factor_cost(p.tr.qp());
        p.hz.force_ok.iter_mut().for_each(|f| *f = [true; N_LEGS]);
        assert!(p.tr.select_structure(&p.hz));
        let (l_all, f_all) = factor_cost(p.tr.qp());
        println!("nnz(L) {l_trot} vs {l_all}, flops {f_trot} vs {f_all}");
        assert!(l_trot < l_all && (f_trot as f64) < 0.9 * f_all as f64);
        // back to the trot flags: a cache hit, nothing built
        p.hz.set_times(0.0);
        assert!(!p.tr.select_structure(&p.hz));
        assert_eq!(p.tr.structures().built, 2);
    }

    /// A horizon with 32 intervals per period visits 32 contact patterns: all are kept, so the
    /// second period builds none (a cache smaller than the cycle would miss on every tick).
    #[test]
    fn long_pattern_cycles_fit_the_cache() {
        let mut s = full_mpc();
        s.problem.intervals_per_period = 32;
        s.problem.knots = 33;
        let model = Model::new(Params::husky(), 0.5).unwrap();
        let mut p = Scp::new(model, s.problem, &s.scp).unwrap();
        let h = s.problem.h();
        for i in 0..32 {
            p.hz.set_times(i as f64 * h);
            p.tr.select_structure(&p.hz);
        }
        let built = p.tr.structures().built;
        for i in 32..96 {
            p.hz.set_times(i as f64 * h);
            assert!(!p.tr.select_structure(&p.hz), "tick {i} built a structure");
        }
        assert_eq!(p.tr.structures().built, built);
    }

    /// The reason for the torso transcription: its QP of the default MPC factors with a small
    /// fraction of the full one's flops (its trot structure at the same start time), and one
    /// structure serves every contact pattern.
    #[test]
    fn torso_qp_factors_far_cheaper() {
        let model = Model::new(Params::husky(), 0.7).unwrap();
        let s = MpcSettings::default();
        let mut t = Scp::new(model, s.problem, &s.scp).unwrap();
        t.hz.set_times(0.0);
        assert!(t.tr.select_structure(&t.hz));
        let s = full_mpc();
        let mut f = Scp::new(model, s.problem, &s.scp).unwrap();
        f.hz.set_times(0.0);
        assert!(f.tr.select_structure(&f.hz));
        let ((lt, ft), (lf, ff)) = (factor_cost(t.tr.qp()), factor_cost(f.tr.qp()));
        let (tn, tm) = (t.tr.qp().n, t.tr.qp().m);
        let (fn_, fm) = (f.tr.qp().n, f.tr.qp().m);
        println!(
            "torso: {tn} vars, {tm} rows, nnz(L) {lt}, flops {ft}; full: {fn_} vars, {fm} rows, nnz(L) {lf}, flops {ff}"
        );
        assert!((ft as f64) < 0.3 * ff as f64 && lt < lf);
        t.hz.set_times(0.1);
        assert!(!t.tr.select_structure(&t.hz));
    }
}
