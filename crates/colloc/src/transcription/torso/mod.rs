//! The torso transcription ([`crate::Formulation::Torso`]): HROM's massless legs condensed out
//! by inverse kinematics, the torso dynamics ([`model`]) on the knots, the legs slaved back
//! after every step (`legs`) so that a plan has the same shape as a full one.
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
//! One QP structure for every contact pattern (`structure`): a foot without force keeps its GRF
//! columns with zero coefficients, and its GRF goes to zero by the cost and is cleaned to exactly
//! zero — the gait schedule only changes values. After every step the legs are slaved to the
//! torso: inverse kinematics to the foot targets at each knot, rates from the targets' velocity,
//! `u_L` by central differences (clamped to the joint boxes).
#![allow(non_snake_case)]

pub(crate) mod legs;
pub mod model;
pub(crate) mod structure;

pub use model::*;

use super::blocks::{self, Cost};
use super::cache::{CacheInfo, StructureCache};
use super::sparsity::{input_active, write_defect_blocks};
use super::{Merit, QpStep, Step, Transcription};
use crate::horizon::Horizon;
use crate::iterate::{Iterate, Point};
use crate::qp::QpData;
use crate::settings::{ProblemSettings, ScpSettings};
use hrom::kinematics::{foot_position, KneeLeg};
use hrom::layout;
use hrom::so3::skew;
use hrom::{Model, N_LEGS};
use structure::{Layout, TorsoStructure};

/// Margin of the linearised reach row below the leg-length limit (m): the half-space lets the
/// length grow at second order in a tangential step; the margin absorbs that creep before the
/// inverse kinematics would clamp the leg.
const REACH_MARGIN: f64 = 2e-3;
/// Largest per-iteration pull of a leg already beyond its reach back towards the bound (m); the
/// pull is also capped at half of what the trust box allows, so the row never makes the QP
/// infeasible. Rows of feet off a stance point (reach) or without force (torque) have zero
/// coefficients and `b = 1`.
const REACH_PULL: f64 = 0.02;

/// The torso transcription's workspace (allocated in `new` for `n` knots: torso states, inputs,
/// slopes and Jacobians per knot, linearised defects per interval; the Clarabel problem is built
/// on the first structure selection).
pub(crate) struct TorsoQp {
    l: Layout,
    cost: Cost,
    /// Torso dynamics on the horizon's slope (refreshed by `set_horizon`).
    model: TorsoModel,
    cache: StructureCache<(), TorsoStructure>,
    knots: Vec<TorsoKnot>,
    ints: Vec<TorsoInterval>,
    xt: Vec<TState>,
    ut: Vec<TInput>,
    ft: Vec<TState>,
    /// Whether each foot is on a stance point at each knot (reach row active).
    on_point: Vec<[bool; N_LEGS]>,
    nu_sol: Vec<f64>,
    cand_d: Vec<[f64; TT]>,
    cand_term: nalgebra::Vector3<f64>,
}

impl TorsoQp {
    /// Allocates the workspace for `ps.knots` knots, joint-torque rows when `joint_torque_max`
    /// (N·m) is positive (no structure is built yet).
    pub(crate) fn new(model: &Model, ps: &ProblemSettings, scp: &ScpSettings, joint_torque_max: f64) -> Self {
        let n = ps.knots;
        let l = Layout::new(model, ps, scp, joint_torque_max);
        Self {
            cache: StructureCache::new(TorsoStructure::placeholder(&l), 0),
            nu_sol: vec![0.0; l.cols.nc],
            l,
            cost: Cost::new(&ps.weights),
            model: TorsoModel::new(model),
            knots: vec![TorsoKnot::zeros(); n],
            ints: vec![TorsoInterval::zeros(); n - 1],
            xt: vec![TState::zeros(); n],
            ut: vec![TInput::zeros(); n],
            ft: vec![TState::zeros(); n],
            on_point: vec![[false; N_LEGS]; n],
            cand_d: vec![[0.0; TT]; n - 1],
            cand_term: nalgebra::Vector3::zeros(),
        }
    }
}

/// Joint-torque rows at the iterate (slots from `slot`): coefficients `±(T Rᵀ)_j / τ_max`
/// and bounds, for feet that may carry force (zero rows with `b = 1` for the others).
fn write_torque_rows(
    l: &Layout,
    (hz, it): (&Horizon, &Iterate),
    (r, slot): (f64, usize),
    a: &mut [f64],
    b: &mut [f64],
) {
    let tau_max = l.torque_max;
    let p = &hz.model.params;
    // largest per-component force step the trust box allows (N)
    let df = r * l.sigma[TT];
    for k in 0..hz.n {
        let rt = layout::rotation(&it.x[k]).transpose();
        for leg in 0..N_LEGS {
            let on = hz.force_ok[k][leg];
            let map = KneeLeg::from_params(p).torque_map(&layout::leg_q(&it.x[k], leg)) * rt;
            let tau = map * layout::grf(&it.u[k], leg);
            let base = 6 * (N_LEGS * k + leg);
            for j in 0..3 {
                // an iterate beyond the bound is pulled back by at most half of what the
                // trust box allows, so the row never makes the QP infeasible
                let reach = map.row(j).abs().sum() * df;
                let bound = tau_max.max(tau[j].abs() - 0.5 * reach);
                for (side, sign) in [(0, 1.0), (1, -1.0)] {
                    let row = base + 2 * j + side;
                    for i in 0..3 {
                        a[slot + 3 * row + i] = if on { sign * map[(j, i)] / tau_max } else { 0.0 };
                    }
                    b[l.rows.tq + row] = if on { (bound - sign * tau[j]) / tau_max } else { 1.0 };
                }
            }
        }
    }
}

/// Reach rows at the iterate (slots from `slot`, active where `on_point`): `b − A z ≥ 0`
/// with `A = n̂ᵀ [−R̄[b]×, I]`, `b = ρ − ‖gap‖`.
fn write_reach_rows(
    l: &Layout,
    (hz, it, on_point): (&Horizon, &Iterate, &[[bool; N_LEGS]]),
    (r, slot): (f64, usize),
    a: &mut [f64],
    b: &mut [f64],
) {
    let p = &hz.model.params;
    let r_max = p.limits.r[1] - REACH_MARGIN;
    let pull = 0.5 * r * l.sigma[3];
    for k in 1..hz.n {
        let rot = layout::rotation(&it.x[k]);
        let pos = layout::position(&it.x[k]);
        for leg in 0..N_LEGS {
            let row = l.rows.reach + N_LEGS * (k - 1) + leg;
            let gap = pos + rot * p.hip_offset[leg] - hz.target[k][leg];
            let len = gap.norm().max(1e-9);
            let nh = gap / len;
            let on = on_point[k][leg];
            // a leg beyond reach is pulled back by at most half of what the trust box allows
            let rho = r_max.max(len - REACH_PULL.min(pull));
            b[row] = if on { rho - len } else { 1.0 };
            let th = -(nh.transpose() * rot * skew(&p.hip_offset[leg]));
            let s0 = slot + 6 * (N_LEGS * (k - 1) + leg);
            for j in 0..3 {
                a[s0 + j] = if on { th[j] } else { 0.0 };
                a[s0 + 3 + j] = if on { nh[j] } else { 0.0 };
            }
        }
    }
}

impl Transcription for TorsoQp {
    fn select_structure(&mut self, hz: &Horizon) -> bool {
        let l = &self.l;
        self.cache.select(&(), |_| TorsoStructure::build(l, hz))
    }

    fn structures(&self) -> CacheInfo {
        self.cache.info()
    }

    fn qp(&mut self) -> &mut QpData {
        &mut self.cache.active_mut().qp
    }

    /// Cost diagonal, reach-row activity, and the torso model of the horizon's slope.
    fn set_horizon(&mut self, hz: &Horizon) {
        self.model = TorsoModel::new(&hz.model);
        let qp = &mut self.cache.active_mut().qp;
        self.cost.write_p(hz, &self.l.cols, &mut qp.p_diag);
        let n = hz.n;
        for (k, on) in self.on_point.iter_mut().enumerate() {
            for (leg, o) in on.iter_mut().enumerate() {
                *o = (k > 0 && hz.stance_on_interval(leg, k - 1))
                    || (k + 1 < n && hz.stance_on_interval(leg, k));
            }
        }
    }

    /// Slaves the legs of the iterate to its torso.
    fn prepare(&mut self, hz: &Horizon, it: &mut Iterate) {
        legs::slave_legs(hz, &mut it.x, &mut it.u);
    }

    /// Torso defects; foot errors are reported (the slaved legs keep them at the IK's accuracy).
    fn merit(&mut self, hz: &Horizon, it: &Iterate, point: Point) -> Merit {
        let n = hz.n;
        let (xs, us) = it.knots(point);
        let cand = point == Point::Candidate;
        for k in 0..n {
            self.xt[k] = torso_state(&xs[k]);
            self.ut[k] = torso_input(&us[k]);
            self.model.f(&self.xt[k], &self.ut[k], &hz.target[k], &mut self.ft[k]);
        }
        let mut m = Merit::default();
        for k in 0..n - 1 {
            let cm = mid_contacts(&hz.target[k], &hz.target[k + 1]);
            let (d, dp) = interval_defect(
                &self.model,
                &self.xt[k],
                &self.ut[k],
                &self.ft[k],
                &self.xt[k + 1],
                &self.ut[k + 1],
                &self.ft[k + 1],
                &cm,
                hz.hs[k],
            );
            m.max_defect_full = m.max_defect_full.max(d.amax());
            m.max_defect = dp.iter().fold(m.max_defect, |a, b| a.max(b.abs()));
            m.violation += dp.iter().map(|a| a.abs()).sum::<f64>();
            if cand {
                self.cand_d[k] = dp;
            }
        }
        let p = &hz.model.params;
        for k in 1..n {
            for leg in 0..N_LEGS {
                let e = hz.target[k][leg] - foot_position(p, &xs[k], leg);
                m.max_foot_error = m.max_foot_error.max(e.amax());
            }
        }
        if let Some(e) = blocks::terminal_error(hz, xs) {
            if cand {
                self.cand_term = e;
            }
            m.add_terminal(&e);
        }
        for k in 0..n {
            m.cost += self.cost.knot(hz, self.l.cols.v, k, &xs[k], &us[k]);
        }
        m
    }

    fn linearise(&mut self, hz: &Horizon, it: &Iterate, r: f64) {
        let n = hz.n;
        let thrust_on = hz.thrust_enabled();
        for k in 0..n {
            self.xt[k] = torso_state(&it.x[k]);
            self.ut[k] = torso_input(&it.u[k]);
            self.knots[k].eval(&self.model, &self.xt[k], &self.ut[k], &hz.target[k]);
        }
        for k in 0..n - 1 {
            let cm = mid_contacts(&hz.target[k], &hz.target[k + 1]);
            let (a, b) = self.knots.split_at(k + 1);
            let il = &mut self.ints[k];
            il.eval(
                &self.model,
                TKnot { x: &self.xt[k], u: &self.ut[k], lin: &a[k] },
                TKnot { x: &self.xt[k + 1], u: &self.ut[k + 1], lin: &b[0] },
                &cm,
                hz.hs[k],
            );
            // inputs fixed at zero (force-free feet, disabled thrust) get zero coefficients
            for j in 0..TU {
                if !input_active(U_OFF + j, &hz.force_ok[k], thrust_on) {
                    il.Gu0.column_mut(j).fill(0.0);
                }
                if !input_active(U_OFF + j, &hz.force_ok[k + 1], thrust_on) {
                    il.Gu1.column_mut(j).fill(0.0);
                }
            }
        }
        let st = self.cache.active_mut();
        let rows = &self.l.rows;
        let (a, qp_b) = (&mut st.qp.a_slot, &mut st.qp.b);
        // ---- defects (ν entries fixed)
        let mut s = st.slot_def;
        for k in 0..n - 1 {
            let il = &self.ints[k];
            write_defect_blocks(&self.l.masks, (&il.Gx0, &il.Gu0, &il.Gx1, &il.Gu1), a, &mut s);
            s += 2 * TT;
            for i in 0..TT {
                qp_b[rows.def + TT * k + i] = -il.d[i];
            }
        }
        blocks::write_terminal(hz, it, qp_b, rows.term);
        blocks::write_initial(hz, it, self.l.cols.v, qp_b, rows.init);
        qp_b[rows.nu..rows.tr].fill(0.0);
        self.l.tr.write(a, qp_b, (st.slot_tr, rows.tr), r);
        // ---- normal-force bounds, joint torques, cones, reach
        let grf_scale = hz.ps.grf_max.max(0.1);
        for k in 0..n {
            for leg in 0..N_LEGS {
                let fz = layout::grf(&it.u[k], leg).z;
                qp_b[rows.fz + N_LEGS * k + leg] = (hz.ps.grf_max - fz) / grf_scale;
            }
        }
        if self.l.torque_max > 0.0 {
            write_torque_rows(&self.l, (hz, it), (r, st.slot_tq), a, qp_b);
        }
        blocks::write_cones(hz, it, qp_b, (rows.fric, rows.thrust));
        if hz.ps.local_cones {
            blocks::write_cone_axes(hz, a, st.slot_cone);
        } else {
            blocks::write_cone_mu(hz, a, st.slot_cone);
        }
        write_reach_rows(&self.l, (hz, it, &self.on_point), (r, st.slot_reach), a, qp_b);
        self.cost.write_q(hz, it, &self.l.cols, &mut st.qp.q);
    }

    /// Solves the QP, writes the candidate with its legs slaved.
    fn solve(&mut self, hz: &Horizon, it: &mut Iterate) -> QpStep {
        let st = self.cache.active_mut();
        let result = st.qp.solve();
        let sol = st.qp.x();
        if sol.len() != st.qp.n || sol.iter().any(|v| !v.is_finite()) {
            return QpStep { result, step: None };
        }
        let c = &self.l.cols;
        let mut predicted = 0.0;
        for k in 0..hz.n {
            predicted += self.cost.candidate(hz, c, sol, it, k);
        }
        let (max_virtual_control, l1) = blocks::read_virtual_control(&sol[c.knots()..], &mut self.nu_sol);
        predicted += hz.ps.weights.virtual_control * l1;
        legs::slave_legs(hz, &mut it.cand_x, &mut it.cand_u);
        QpStep { result, step: Some(Step { predicted, max_virtual_control }) }
    }

    fn second_order_correction(&mut self, hz: &Horizon) {
        let rows = &self.l.rows;
        let b = &mut self.cache.active_mut().qp.b;
        blocks::correct_defects(b, rows.def, &self.nu_sol, &self.cand_d);
        blocks::correct_terminal(hz, b, (rows.term, TT * (hz.n - 1)), &self.nu_sol, &self.cand_term);
    }
}
