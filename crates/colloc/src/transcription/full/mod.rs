//! The paper's transcription ([`crate::Formulation::Full`]): HROM's full state, legs included —
//! 36 tangent entries and 27 inputs per knot — with the nonlinear merit, the linearisation into
//! the QP's values, the step read back and the second-order correction.
//!
//! QP variables: `[δx_0 … δx_N−1 (36 each), δu_0 … δu_N−1 (27 each), ν⁺, ν⁻]`. Rows, in cone
//! order:
//! * zero cone: initial state (36), linearised defects (36 per interval), foot equalities
//!   (12 per knot k ≥ 1; stance feet at their touchdown point, swing feet on the swing
//!   reference), terminal body velocity (3; coefficients zero when off). Defect, foot and
//!   terminal rows carry virtual control `ν⁺ − ν⁻` with the L1 cost λ;
//! * nonnegative cone: ν⁺, ν⁻ ≥ 0; trust-region box `±δ_i / (r σ_i) ≤ 1`; joint boxes on q_L,
//!   q̇_L (k ≥ 1) and u_L; upper bound of each normal force;
//! * second-order cones: friction `‖(u_gx, u_gy)‖ ≤ μ u_gz` per foot and knot; thrust
//!   `‖u_T‖ ≤ T_max` per knot.
//!
//! Swing feet carry no force: a foot that is not in stance on both sides of a knot has its GRF
//! fixed at exactly zero there; its GRF columns, and the moment-arm entries of its leg where it
//! is force-free at both ends of an interval, are left out of the defect pattern — one QP
//! structure per contact pattern ([`structure`]). With `T_max = 0` thrust is removed the same way.
#![allow(non_snake_case)]

pub(crate) mod structure;

use super::blocks::{self, Cost, NZ};
use super::cache::{cache_capacity, CacheInfo, StructureCache};
use super::hermite::{
    defect, full_index, midpoint, project_defect, right_tangent, rotation_projection, IntervalLin, KnotData,
    KnotLin, NT,
};
use super::sparsity::{write_defect_blocks, write_masked};
use super::{Merit, QpStep, Step, Transcription};
use crate::horizon::Horizon;
use crate::iterate::{Iterate, Point};
use crate::qp::QpData;
use crate::settings::{ProblemSettings, ScpSettings};
use hrom::kinematics::{foot_position, foot_position_jacobian};
use hrom::layout;
use hrom::{Jac3x, Model, State, N_LEGS};
use nalgebra::{SMatrix, Vector3};
use structure::{BoxKind, FullStructure, Layout};

/// The full transcription's workspace (allocated in `new` for `n` knots: per knot a model
/// evaluation with its Jacobians, per interval a linearised defect with its scratch, per foot
/// and knot a tangent foot Jacobian; the Clarabel problems are built on structure selection).
pub(crate) struct FullQp {
    l: Layout,
    cost: Cost,
    cache: StructureCache<Vec<[bool; N_LEGS]>, FullStructure>,
    knots: Vec<KnotLin>,
    ints: Vec<IntervalLin>,
    fk: Vec<State>,
    jf: Vec<SMatrix<f64, 3, NT>>,
    jfull: Jac3x,
    nu_sol: Vec<f64>,
    cand_d: Vec<[f64; NT]>,
    cand_e: Vec<[Vector3<f64>; N_LEGS]>,
    cand_term: Vector3<f64>,
}

impl FullQp {
    /// Allocates the workspace for `ps.knots` knots (no structure is built yet).
    pub(crate) fn new(model: &Model, ps: &ProblemSettings, scp: &ScpSettings) -> Self {
        let n = ps.knots;
        let l = Layout::new(model, ps, scp);
        Self {
            cache: StructureCache::new(
                FullStructure::placeholder(&l),
                cache_capacity(ps.intervals_per_period),
            ),
            nu_sol: vec![0.0; l.cols.nc],
            l,
            cost: Cost::new(&ps.weights),
            knots: vec![KnotLin::zeros(); n],
            ints: vec![IntervalLin::zeros(); n - 1],
            fk: vec![State::zeros(); n],
            jf: vec![SMatrix::zeros(); n * N_LEGS],
            jfull: Jac3x::zeros(),
            cand_d: vec![[0.0; NT]; n - 1],
            cand_e: vec![[Vector3::zeros(); N_LEGS]; n],
            cand_term: Vector3::zeros(),
        }
    }
}

impl Transcription for FullQp {
    fn select_structure(&mut self, hz: &Horizon) -> bool {
        let l = &self.l;
        self.cache.select(&hz.force_ok, |key| FullStructure::build(l, hz, key))
    }

    fn structures(&self) -> CacheInfo {
        self.cache.info()
    }

    fn qp(&mut self) -> &mut QpData {
        &mut self.cache.active_mut().qp
    }

    fn set_horizon(&mut self, hz: &Horizon) {
        let qp = &mut self.cache.active_mut().qp;
        self.cost.write_p(hz, &self.l.cols, &mut qp.p_diag);
    }

    fn merit(&mut self, hz: &Horizon, it: &Iterate, point: Point) -> Merit {
        let (xs, us) = it.knots(point);
        let cand = point == Point::Candidate;
        let n = hz.n;
        for k in 0..n {
            hz.model.f(&xs[k], &us[k], &mut self.fk[k]);
        }
        let mut m = Merit::default();
        let mut fc = State::zeros();
        let mut dproj = [0.0; NT];
        for k in 0..n - 1 {
            let h = hz.hs[k];
            let (xm, um) = midpoint(&xs[k], &xs[k + 1], &self.fk[k], &self.fk[k + 1], &us[k], &us[k + 1], h);
            hz.model.f(&xm, &um, &mut fc);
            let d = defect(&xs[k], &xs[k + 1], &self.fk[k], &self.fk[k + 1], &fc, h);
            m.max_defect_full = m.max_defect_full.max(d.amax());
            let pr = rotation_projection(&layout::rotation(&xs[k + 1]));
            project_defect(&d, &pr, &mut dproj);
            m.max_defect = dproj.iter().fold(m.max_defect, |a, b| a.max(b.abs()));
            if cand {
                self.cand_d[k] = dproj;
            }
            m.violation += dproj.iter().map(|a| a.abs()).sum::<f64>();
        }
        let p = &hz.model.params;
        for k in 1..n {
            for leg in 0..N_LEGS {
                let e = hz.target[k][leg] - foot_position(p, &xs[k], leg);
                if cand {
                    self.cand_e[k][leg] = e;
                }
                m.max_foot_error = m.max_foot_error.max(e.amax());
                m.violation += e.abs().sum();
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
        debug_assert!(self.cache.has_active(), "linearise before set_horizon: no QP structure");
        let n = hz.n;
        let (l, rows) = (&self.l, &self.l.rows);
        for k in 0..n {
            self.knots[k].eval(&hz.model, &it.x[k], &it.u[k]);
        }
        for k in 0..n - 1 {
            let (a, b) = self.knots.split_at(k + 1);
            self.ints[k].eval(
                &hz.model,
                KnotData { x: &it.x[k], u: &it.u[k], lin: &a[k] },
                KnotData { x: &it.x[k + 1], u: &it.u[k + 1], lin: &b[0] },
                hz.hs[k],
            );
        }
        let p = hz.model.params;
        let st = self.cache.active_mut();
        let (a, qp_b) = (&mut st.qp.a_slot, &mut st.qp.b);
        // ---- defects (ν entries fixed)
        for k in 0..n - 1 {
            let il = &self.ints[k];
            let mut s = st.slot_def[k];
            write_defect_blocks(&st.masks[k], (&il.Gx0, &il.Gu0, &il.Gx1, &il.Gu1), a, &mut s);
            for i in 0..NT {
                qp_b[rows.def + NT * k + i] = -il.d[i];
            }
        }
        // ---- feet (ν entries fixed)
        for k in 1..n {
            let e = &self.knots[k].E;
            for leg in 0..N_LEGS {
                foot_position_jacobian(&p, &it.x[k], leg, &mut self.jfull);
                let jf = &mut self.jf[k * N_LEGS + leg];
                right_tangent(&self.jfull, e, jf);
                let mut s = st.slot_feet[(k - 1) * N_LEGS + leg];
                write_masked(&l.feet_masks[leg], jf, a, &mut s);
                let err = hz.target[k][leg] - foot_position(&p, &it.x[k], leg);
                for i in 0..3 {
                    qp_b[rows.feet + 12 * (k - 1) + 3 * leg + i] = err[i];
                }
            }
        }
        blocks::write_terminal(hz, it, qp_b, rows.term);
        blocks::write_initial(hz, it, l.cols.v, qp_b, rows.init);
        qp_b[rows.nu..rows.nu + 2 * l.cols.nc].fill(0.0);
        l.tr.write(a, qp_b, (st.slot_tr, rows.tr), r);
        // ---- boxes: sign·δ ≤ sign·(bound − current)
        for (i, br) in l.boxes.iter().enumerate() {
            let (cur, bound) = match br.kind {
                BoxKind::State(k, i, bd) => (it.x[k][full_index(i)], bd),
                BoxKind::Input(k, i, bd) => (it.u[k][i], bd),
            };
            qp_b[rows.boxes + i] = br.sign * (bound - cur) / br.scale();
        }
        blocks::write_cones(hz, it, qp_b, (rows.fric, rows.thrust));
        if hz.ps.local_cones {
            blocks::write_cone_axes(hz, &mut st.qp.a_slot, st.slot_cone);
        } else {
            blocks::write_cone_mu(hz, &mut st.qp.a_slot, st.slot_cone);
        }
        self.cost.write_q(hz, it, &l.cols, &mut st.qp.q);
    }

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
        let (max_virtual_control, l1) = blocks::read_virtual_control(&sol[NZ * hz.n..], &mut self.nu_sol);
        predicted += hz.ps.weights.virtual_control * l1;
        QpStep { result, step: Some(Step { predicted, max_virtual_control }) }
    }

    fn second_order_correction(&mut self, hz: &Horizon) {
        let n = hz.n;
        let rows = &self.l.rows;
        let b = &mut self.cache.active_mut().qp.b;
        blocks::correct_defects(b, rows.def, &self.nu_sol, &self.cand_d);
        for k in 1..n {
            for leg in 0..N_LEGS {
                for i in 0..3 {
                    let j = NT * (n - 1) + 12 * (k - 1) + 3 * leg + i;
                    let r = rows.feet + 12 * (k - 1) + 3 * leg + i;
                    b[r] += self.cand_e[k][leg][i] - self.nu_sol[j];
                }
            }
        }
        blocks::correct_terminal(hz, b, (rows.term, (NT + 12) * (n - 1)), &self.nu_sol, &self.cand_term);
    }
}
