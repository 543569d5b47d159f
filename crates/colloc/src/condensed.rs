//! The torso-only QP ([`crate::Formulation::Torso`]) on the horizon, iterate and SCP loop of
//! [`Problem`].
//!
//! QP variables: `[δx_0 … δx_N−1 (TT = 12 each: δθ, δp_b, δω, δṗ_b), δu_0 … δu_N−1 (TU = 15 each:
//! u_g, u_T), ν⁺, ν⁻]`. Rows, in cone order:
//! * zero cone: initial torso state (12), linearised torso defects (12 per interval, with virtual
//!   control), terminal body velocity (3, coefficients zero when off);
//! * nonnegative cone: ν⁺, ν⁻ ≥ 0; trust-region box `±δ_i/(r σ_i) ≤ 1`; normal-force bound;
//!   optional joint-torque bounds `±(T_i Rᵀ u_g,i)_j ≤ τ_max` ([`hrom::kinematics::KneeLeg::torque_map`]
//!   at the iterate's leg posture); the leg *reach row* per foot and knot k ≥ 1: the leg length
//!   `‖p_hip,i − c_i‖ ≤ r_max` linearised at the iterate, `n̂ᵀ (p̄_hip,i − c_i + δp − R̄ [b_i]× δθ)
//!   ≤ ρ` with `n̂` the iterate's hip-to-foot direction (exact to first order; as a second-order
//!   cone it measured 15 % slower per tick), active for feet on a stance point, `ρ = max(r_max − 2 mm,
//!   current length − min(2 cm, half the trust box's reach))`, so that a guess beyond reach is
//!   pulled back without making the QP infeasible; the torque rows relax the same way;
//! * second-order cones: friction per foot and knot, thrust per knot.
//!
//! One QP structure for every contact pattern: a foot without force keeps its GRF columns with
//! zero coefficients, and its GRF goes to zero by the cost and is cleaned to exactly zero — the
//! gait schedule only changes values. After every step the legs are slaved to the torso: inverse
//! kinematics to the foot targets at each knot, rates from the targets' velocity, `u_L` by
//! central differences (clamped to the joint boxes), so a plan has the same shape as a full one.
#![allow(non_snake_case)]

use crate::masks::{torso_interval_masks, write_masked, IntervalMasks};
use crate::problem::{read_virtual_control, Merit, Problem};
use crate::torso::{
    interval_defect, mid_contacts, torso_input, torso_state, TInput, TKnot, TState, TorsoInterval, TorsoKnot,
    TorsoModel, TT, TU, T_OFF, U_OFF,
};
use crate::transcription::{retract, tangent_error, NT};
use hrom::kinematics::{foot_position, leg_ik_from_hip_clamped, leg_rates_from_hip_velocity, KneeLeg};
use hrom::layout;
use hrom::so3::skew;
use hrom::{Input, Params, State, N_LEGS};
use nalgebra::Vector3;

/// Variables per knot.
pub(crate) const TZ: usize = TT + TU;
/// Tangent offset of δṗ_b within the torso tangent.
pub(crate) const TV: usize = 9;
/// Margin of the linearised reach row below the leg-length limit (m): the half-space lets the
/// length grow at second order in a tangential step; the margin absorbs that creep before the
/// inverse kinematics would clamp the leg.
const REACH_MARGIN: f64 = 2e-3;
/// Largest per-iteration pull of a leg already beyond its reach back towards the bound (m); the
/// pull is also capped at half of what the trust box allows, so the row never makes the QP
/// infeasible. Rows of feet off a stance point (reach) or without force (torque) have zero
/// coefficients and `b = 1`.
const REACH_PULL: f64 = 0.02;

/// Buffers of the torso transcription.
pub(crate) struct TorsoWs {
    pub(crate) model: TorsoModel,
    knots: Vec<TorsoKnot>,
    ints: Vec<TorsoInterval>,
    xt: Vec<TState>,
    ut: Vec<TInput>,
    ft: Vec<TState>,
    /// Trust-region scale per torso tangent entry and input.
    sigma: [f64; TZ],
    /// Whether each foot is on a stance point at each knot (reach row active).
    on_point: Vec<[bool; N_LEGS]>,
    cand_d: Vec<[f64; TT]>,
    /// Structural pattern of the defect blocks (one for every contact pattern).
    pub(crate) masks: IntervalMasks,
    pub(crate) slot_def: usize,
    pub(crate) slot_term: usize,
    pub(crate) slot_tr: usize,
    pub(crate) slot_reach: usize,
    pub(crate) slot_tq: usize,
    pub(crate) built: bool,
}

pub(crate) struct Rows {
    pub(crate) init: usize,
    pub(crate) def: usize,
    pub(crate) term: usize,
    pub(crate) nu: usize,
    pub(crate) tr: usize,
    pub(crate) fz: usize,
    pub(crate) tq: usize,
    pub(crate) fric: usize,
    pub(crate) thrust: usize,
    pub(crate) reach: usize,
    pub(crate) m: usize,
}

pub(crate) fn var_x(k: usize) -> usize {
    TT * k
}

impl TorsoWs {
    /// Buffers for `n` knots; `sigma_full` is the full transcription's trust-region scale.
    pub(crate) fn new(hrom_model: &hrom::Model, n: usize, sigma_full: &[f64]) -> Self {
        let model = TorsoModel::new(hrom_model);
        let mut sigma = [0.0; TZ];
        sigma[..TT].copy_from_slice(&sigma_full[T_OFF..T_OFF + TT]);
        sigma[TT..].copy_from_slice(&sigma_full[NT + U_OFF..NT + U_OFF + TU]);
        Self {
            model,
            knots: vec![TorsoKnot::zeros(); n],
            ints: vec![TorsoInterval::zeros(); n - 1],
            xt: vec![TState::zeros(); n],
            ut: vec![TInput::zeros(); n],
            ft: vec![TState::zeros(); n],
            sigma,
            on_point: vec![[false; N_LEGS]; n],
            cand_d: vec![[0.0; TT]; n - 1],
            masks: torso_interval_masks(hrom_model),
            slot_def: 0,
            slot_term: 0,
            slot_tr: 0,
            slot_reach: 0,
            slot_tq: 0,
            built: false,
        }
    }
}

/// Virtual-control entries of the torso transcription for `n` knots.
pub(crate) fn torso_nc(n: usize) -> usize {
    TT * (n - 1) + 3
}

/// Slaves the legs of knots `1..n` to the torso and the foot targets (see the module doc);
/// `u_L` of every knot from the rates.
fn slave_legs(p: &Params, t: &[f64], target: &[[Vector3<f64>; N_LEGS]], xs: &mut [State], us: &mut [Input]) {
    let n = xs.len();
    let lim = &p.limits;
    let rate = [lim.phi_rate, lim.gamma_rate, lim.r_rate];
    let span = |k: usize| (k.saturating_sub(1), (k + 1).min(n - 1));
    for k in 1..n {
        let (a, b) = span(k);
        let x = &mut xs[k];
        let r = layout::rotation(x);
        let pos = layout::position(x);
        let w = layout::omega(x);
        let v = layout::velocity(x);
        for leg in 0..N_LEGS {
            let rel = r.transpose() * (target[k][leg] - pos);
            let q = leg_ik_from_hip_clamped(&(rel - p.hip_offset[leg]), &p.limits);
            let cdot = (target[b][leg] - target[a][leg]) / (t[b] - t[a]);
            let d_dot = r.transpose() * (cdot - v) - w.cross(&rel);
            let mut qd = leg_rates_from_hip_velocity(&q, &d_dot).unwrap_or_else(Vector3::zeros);
            for i in 0..3 {
                qd[i] = qd[i].clamp(-rate[i], rate[i]);
            }
            layout::set_leg_q(x, leg, &q);
            layout::set_leg_qd(x, leg, &qd);
        }
    }
    for k in 0..n {
        let (a, b) = span(k);
        for leg in 0..N_LEGS {
            let acc = (layout::leg_qd(&xs[b], leg) - layout::leg_qd(&xs[a], leg)) / (t[b] - t[a]);
            layout::set_leg_accel(&mut us[k], leg, &acc.map(|a| a.clamp(-lim.accel, lim.accel)));
        }
    }
}

impl Problem {
    pub(crate) fn torso_rows(&self) -> Rows {
        let n = self.n;
        let init = 0;
        let def = TT;
        let term = def + TT * (n - 1);
        let nu = term + 3;
        let tr = nu + 2 * self.nc;
        let fz = tr + 2 * (TT * (n - 1) + TU * n);
        let tq = fz + N_LEGS * n;
        let reach = tq + self.torque_rows();
        let fric = reach + N_LEGS * (n - 1);
        let thrust = fric + 3 * N_LEGS * n;
        let m = thrust + 4 * n;
        Rows { init, def, term, nu, tr, fz, tq, fric, thrust, reach, m }
    }

    /// Joint-torque rows (± per joint, foot and knot), none when `joint_torque_max` is 0.
    pub(crate) fn torque_rows(&self) -> usize {
        if self.ps.joint_torque_max > 0.0 {
            2 * 3 * N_LEGS * self.n
        } else {
            0
        }
    }

    pub(crate) fn tvar_u(&self, k: usize) -> usize {
        TT * self.n + TU * k
    }

    pub(crate) fn tvar_nu(&self, j: usize, minus: bool) -> usize {
        TZ * self.n + j + if minus { self.nc } else { 0 }
    }

    pub(crate) fn ws(&mut self) -> &mut TorsoWs {
        self.torso.as_deref_mut().expect("torso formulation")
    }

    /// Schedule-dependent data of the torso QP: cost diagonal and reach-row activity.
    pub(crate) fn torso_set_horizon(&mut self) {
        let n = self.n;
        for k in 0..n {
            for i in 0..TT {
                self.qp.p_diag[var_x(k) + i] = 2.0 * self.w[k] * self.qdiag[T_OFF + i];
            }
            let base = self.tvar_u(k);
            for j in 0..TU {
                self.qp.p_diag[base + j] = 2.0 * self.w[k] * self.rdiag[U_OFF + j];
            }
        }
        let g = self.ps.gait;
        let t = &self.t;
        let stance = |leg: usize, k: usize| g.in_stance(leg, 0.5 * (t[k] + t[k + 1]));
        let ws = self.torso.as_deref_mut().expect("torso formulation");
        for (k, on) in ws.on_point.iter_mut().enumerate() {
            for (leg, o) in on.iter_mut().enumerate() {
                *o = (k > 0 && stance(leg, k - 1)) || (k + 1 < n && stance(leg, k));
            }
        }
    }

    /// Slaves the legs of the iterate to its torso (called before the first merit of a run).
    pub(crate) fn torso_prepare(&mut self) {
        slave_legs(&self.model.params, &self.t, &self.target, &mut self.x, &mut self.u);
    }

    fn torso_cost(&self, k: usize, x: &State, u: &Input) -> f64 {
        let mut e = [0.0; NT];
        tangent_error(x, &self.xref[k], &mut e);
        let mut c = 0.0;
        for i in T_OFF..T_OFF + TT {
            c += self.qdiag[i] * e[i] * e[i];
        }
        for j in U_OFF..U_OFF + TU {
            c += self.rdiag[j] * u[j] * u[j];
        }
        self.w[k] * c
    }

    /// Nonlinear merit of the iterate or the candidate (torso defects; foot errors reported).
    pub(crate) fn torso_merit(&mut self, cand: bool) -> Merit {
        let n = self.n;
        let mut ws = self.torso.take().expect("torso formulation");
        let (xs, us) = if cand { (&self.xc, &self.uc) } else { (&self.x, &self.u) };
        for k in 0..n {
            ws.xt[k] = torso_state(&xs[k]);
            ws.ut[k] = torso_input(&us[k]);
            ws.model.f(&ws.xt[k], &ws.ut[k], &self.target[k], &mut ws.ft[k]);
        }
        let mut m = Merit::default();
        for k in 0..n - 1 {
            let cm = mid_contacts(&self.target[k], &self.target[k + 1]);
            let (d, dp) = interval_defect(
                &ws.model,
                &ws.xt[k],
                &ws.ut[k],
                &ws.ft[k],
                &ws.xt[k + 1],
                &ws.ut[k + 1],
                &ws.ft[k + 1],
                &cm,
                self.hs[k],
            );
            m.max_defect_full = m.max_defect_full.max(d.amax());
            m.max_defect = dp.iter().fold(m.max_defect, |a, b| a.max(b.abs()));
            m.violation += dp.iter().map(|a| a.abs()).sum::<f64>();
            if cand {
                ws.cand_d[k] = dp;
            }
        }
        let p = &self.model.params;
        for k in 1..n {
            for leg in 0..N_LEGS {
                let e = self.target[k][leg] - foot_position(p, &xs[k], leg);
                m.max_foot_error = m.max_foot_error.max(e.amax());
            }
        }
        if self.ps.terminal_velocity {
            let e = layout::velocity(&self.xref[n - 1]) - layout::velocity(&xs[n - 1]);
            if cand {
                self.cand_term = e;
            }
            m.add_terminal(&e);
        }
        for k in 0..n {
            m.cost += self.torso_cost(k, &xs[k], &us[k]);
        }
        self.torso = Some(ws);
        m
    }

    /// Linearises the torso transcription about the iterate (trust radius `r`).
    pub(crate) fn torso_linearise(&mut self, r: f64) {
        let n = self.n;
        let rows = self.torso_rows();
        let thrust_on = self.thrust_enabled();
        let mut ws = self.torso.take().expect("torso formulation");
        for k in 0..n {
            ws.xt[k] = torso_state(&self.x[k]);
            ws.ut[k] = torso_input(&self.u[k]);
            ws.knots[k].eval(&ws.model, &ws.xt[k], &ws.ut[k], &self.target[k]);
        }
        for k in 0..n - 1 {
            let cm = mid_contacts(&self.target[k], &self.target[k + 1]);
            let (a, b) = ws.knots.split_at(k + 1);
            ws.ints[k].eval(
                &ws.model,
                TKnot { x: &ws.xt[k], u: &ws.ut[k], lin: &a[k] },
                TKnot { x: &ws.xt[k + 1], u: &ws.ut[k + 1], lin: &b[0] },
                &cm,
                self.hs[k],
            );
            // inputs fixed at zero (force-free feet, disabled thrust) get zero coefficients
            for (side, kk) in [(0, k), (1, k + 1)] {
                for j in 0..TU {
                    if !crate::masks::input_active(U_OFF + j, &self.force_ok[kk], thrust_on) {
                        let g = if side == 0 { &mut ws.ints[k].Gu0 } else { &mut ws.ints[k].Gu1 };
                        g.column_mut(j).fill(0.0);
                    }
                }
            }
        }
        // ---- defects (pattern order: the masks' entries of Gx0, Gu0, Gx1, Gu1, then ν⁺ ν⁻ per row)
        let a = &mut self.qp.a_slot;
        let mut s = ws.slot_def;
        for k in 0..n - 1 {
            let il = &ws.ints[k];
            let mk = &ws.masks;
            write_masked(&mk.x0, &il.Gx0, a, &mut s);
            write_masked(&mk.u0, &il.Gu0, a, &mut s);
            write_masked(&mk.x1, &il.Gx1, a, &mut s);
            write_masked(&mk.u1, &il.Gu1, a, &mut s);
            s += 2 * TT;
            for i in 0..TT {
                self.qp.b[rows.def + TT * k + i] = -il.d[i];
            }
        }
        // ---- terminal body velocity
        let on = self.ps.terminal_velocity;
        let ev = layout::velocity(&self.xref[n - 1]) - layout::velocity(&self.x[n - 1]);
        for i in 0..3 {
            let s = ws.slot_term + 3 * i;
            a[s] = if on { 1.0 } else { 0.0 };
            a[s + 1] = 1.0;
            a[s + 2] = -1.0;
            self.qp.b[rows.term + i] = if on { ev[i] } else { 0.0 };
        }
        // ---- initial state
        let mut e0 = [0.0; NT];
        tangent_error(&self.x0, &self.x[0], &mut e0);
        self.qp.b[rows.init..rows.init + TT].copy_from_slice(&e0[T_OFF..T_OFF + TT]);
        self.qp.b[rows.nu..rows.tr].fill(0.0);
        // ---- trust region
        let mut t = 0;
        for k in 0..n {
            let idx = (if k > 0 { 0..TT } else { 0..0 }).chain(TT..TZ);
            for i in idx {
                let inv = 1.0 / (r * ws.sigma[i]);
                a[ws.slot_tr + 2 * t] = inv;
                a[ws.slot_tr + 2 * t + 1] = -inv;
                self.qp.b[rows.tr + 2 * t] = 1.0;
                self.qp.b[rows.tr + 2 * t + 1] = 1.0;
                t += 1;
            }
        }
        // ---- force bounds, friction and thrust cones
        let grf_scale = self.ps.grf_max.max(0.1);
        for k in 0..n {
            for leg in 0..N_LEGS {
                let fz = layout::grf(&self.u[k], leg).z;
                self.qp.b[rows.fz + N_LEGS * k + leg] = (self.ps.grf_max - fz) / grf_scale;
            }
        }
        let tau_max = self.ps.joint_torque_max;
        if tau_max > 0.0 {
            let p = &self.model.params;
            // largest per-component force step the trust box allows (N)
            let df = r * ws.sigma[TT];
            for k in 0..n {
                let rt = layout::rotation(&self.x[k]).transpose();
                for leg in 0..N_LEGS {
                    let on = self.force_ok[k][leg];
                    let map = KneeLeg::from_params(p).torque_map(&layout::leg_q(&self.x[k], leg)) * rt;
                    let tau = map * layout::grf(&self.u[k], leg);
                    let base = 6 * (N_LEGS * k + leg);
                    for j in 0..3 {
                        // an iterate beyond the bound is pulled back by at most half of what the
                        // trust box allows, so the row never makes the QP infeasible
                        let reach = map.row(j).abs().sum() * df;
                        let bound = tau_max.max(tau[j].abs() - 0.5 * reach);
                        for (side, sign) in [(0, 1.0), (1, -1.0)] {
                            let row = base + 2 * j + side;
                            for i in 0..3 {
                                a[ws.slot_tq + 3 * row + i] =
                                    if on { sign * map[(j, i)] / tau_max } else { 0.0 };
                            }
                            self.qp.b[rows.tq + row] =
                                if on { (bound - sign * tau[j]) / tau_max } else { 1.0 };
                        }
                    }
                }
            }
        }
        self.torso = Some(ws);
        self.write_cone_rhs(rows.fric, rows.thrust);
        let ws = self.torso.as_deref().expect("torso formulation");
        let a = &mut self.qp.a_slot;
        // ---- reach: nonneg row b − A z ≥ 0 with A = n̂ᵀ [−R̄[b]×, I], b = ρ − ‖gap‖
        let p = &self.model.params;
        let r_max = p.limits.r[1] - REACH_MARGIN;
        let pull = 0.5 * r * ws.sigma[3];
        for k in 1..n {
            let rot = layout::rotation(&self.x[k]);
            let pos = layout::position(&self.x[k]);
            for leg in 0..N_LEGS {
                let row = rows.reach + N_LEGS * (k - 1) + leg;
                let gap = pos + rot * p.hip_offset[leg] - self.target[k][leg];
                let len = gap.norm().max(1e-9);
                let nh = gap / len;
                let on = ws.on_point[k][leg];
                // a leg beyond reach is pulled back by at most half of what the trust box allows
                let rho = r_max.max(len - REACH_PULL.min(pull));
                self.qp.b[row] = if on { rho - len } else { 1.0 };
                let th = -(nh.transpose() * rot * skew(&p.hip_offset[leg]));
                let s0 = ws.slot_reach + 6 * (N_LEGS * (k - 1) + leg);
                for j in 0..3 {
                    a[s0 + j] = if on { th[j] } else { 0.0 };
                    a[s0 + 3 + j] = if on { nh[j] } else { 0.0 };
                }
            }
        }
        // ---- linear cost
        let mut e = [0.0; NT];
        for k in 0..n {
            tangent_error(&self.x[k], &self.xref[k], &mut e);
            for i in 0..TT {
                self.qp.q[var_x(k) + i] = 2.0 * self.w[k] * self.qdiag[T_OFF + i] * e[T_OFF + i];
            }
            let base = TT * n + TU * k;
            for j in 0..TU {
                self.qp.q[base + j] = 2.0 * self.w[k] * self.rdiag[U_OFF + j] * self.u[k][U_OFF + j];
            }
        }
        let lam = self.ps.weights.virtual_control;
        self.qp.q[TZ * n..].fill(lam);
    }

    /// Solves the torso QP, writes the candidate (legs slaved) and returns the predicted merit
    /// and the scaled step (as [`Problem::solve_qp`]).
    pub(crate) fn torso_solve_qp(&mut self) -> (crate::qp::QpResult, f64, f64) {
        let res = self.qp.solve();
        let n = self.n;
        let sol = self.qp.x();
        if sol.len() != self.qp.n || sol.iter().any(|v| !v.is_finite()) {
            return (res, f64::INFINITY, 0.0);
        }
        let ws = self.torso.as_deref().expect("torso formulation");
        let thrust_on = self.thrust_enabled();
        let mut pred = 0.0;
        let mut step: f64 = 0.0;
        let mut e = [0.0; NT];
        for k in 0..n {
            let mut dx = [0.0; NT];
            if k > 0 {
                dx[T_OFF..T_OFF + TT].copy_from_slice(&sol[var_x(k)..var_x(k) + TT]);
                for i in 0..TT {
                    step = step.max((dx[T_OFF + i] / ws.sigma[i]).abs());
                }
            }
            let mut uc = self.u[k];
            let base = TT * n + TU * k;
            for j in 0..TU {
                let fj = U_OFF + j;
                let du = if crate::masks::input_active(fj, &self.force_ok[k], thrust_on) {
                    sol[base + j]
                } else {
                    -self.u[k][fj]
                };
                uc[fj] += du;
                step = step.max((du / ws.sigma[TT + j]).abs());
            }
            self.clean_input(k, &mut uc);
            self.xc[k] = if k == 0 { self.x0 } else { retract(&self.x[k], &dx) };
            self.uc[k] = uc;
            tangent_error(&self.x[k], &self.xref[k], &mut e);
            let mut c = 0.0;
            for i in T_OFF..T_OFF + TT {
                c += self.qdiag[i] * (e[i] + dx[i]) * (e[i] + dx[i]);
            }
            for j in U_OFF..U_OFF + TU {
                c += self.rdiag[j] * uc[j] * uc[j];
            }
            pred += self.w[k] * c;
        }
        let l1;
        (self.nu_max, l1) = read_virtual_control(&sol[TZ * n..], &mut self.nu_sol);
        pred += self.ps.weights.virtual_control * l1;
        slave_legs(&self.model.params, &self.t, &self.target, &mut self.xc, &mut self.uc);
        (res, pred, step)
    }

    /// Second-order correction of the torso rows (see [`Problem::apply_second_order_correction`]).
    pub(crate) fn torso_second_order_correction(&mut self) {
        let n = self.n;
        let rows = self.torso_rows();
        let ws = self.torso.as_deref().expect("torso formulation");
        for k in 0..n - 1 {
            for i in 0..TT {
                self.qp.b[rows.def + TT * k + i] -= self.nu_sol[TT * k + i] + ws.cand_d[k][i];
            }
        }
        if self.ps.terminal_velocity {
            for i in 0..3 {
                self.qp.b[rows.term + i] += self.cand_term[i] - self.nu_sol[TT * (n - 1) + i];
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use crate::problem::Problem;
    use crate::structure::tests::{factor_cost, full_mpc};
    use crate::MpcSettings;

    /// The reason for the condensation: the torso QP of the default MPC factors with a small
    /// fraction of the full one's flops (its trot structure at the same start time).
    #[test]
    fn condensed_qp_factors_far_cheaper() {
        let model = hrom::Model::new(hrom::Params::husky(), 0.7).unwrap();
        let s = MpcSettings::default();
        let mut t = Problem::new(model, s.problem, s.scp).unwrap();
        t.set_force_flags(0.0);
        assert!(t.torso_select_structure());
        let s = full_mpc();
        let mut f = Problem::new(model, s.problem, s.scp).unwrap();
        f.set_force_flags(0.0);
        assert!(f.select_structure());
        let ((lt, ft), (lf, ff)) = (factor_cost(&t), factor_cost(&f));
        println!(
            "torso: {} vars, {} rows, nnz(L) {lt}, flops {ft}; full: {} vars, {} rows, nnz(L) {lf}, flops {ff}",
            t.qp.n, t.qp.m, f.qp.n, f.qp.m
        );
        assert!((ft as f64) < 0.3 * ff as f64 && lt < lf);
        // one structure for every contact pattern: another start time builds nothing
        t.set_force_flags(0.1);
        assert!(!t.torso_select_structure());
    }
}
