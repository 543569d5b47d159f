//! One transcription: horizon, schedule data, current iterate, linearisation and the QP.
//!
//! QP variables (Clarabel `x`): `[δx_0 … δx_N−1 (NT each), δu_0 … δu_N−1 (NU each), ν⁺, ν⁻]`.
//! Rows, in cone order:
//! * zero cone: initial state (NT), linearised defects (NT per interval), foot equalities
//!   (12 per knot k ≥ 1; stance feet at their touchdown point, swing feet on the swing reference),
//!   optional terminal body velocity (3; coefficients zero when off). Defect, foot and terminal
//!   rows carry virtual control `ν⁺ − ν⁻` with the L1 cost λ;
//! * nonnegative cone: ν⁺, ν⁻ ≥ 0; trust-region box `|δ_i| ≤ r σ_i`; joint boxes on q_L, q̇_L
//!   (k ≥ 1) and u_L; upper bound of each normal force;
//! * second-order cones: friction `‖(u_gx, u_gy)‖ ≤ μ u_gz` per foot and knot; thrust
//!   `‖u_T‖ ≤ T_max` per knot.
//!
//! Box and cone rows are scaled so that every `b` entry is O(1) (Clarabel's feasibility test is
//! relative to ‖b‖∞); the trust-region rows are `±δ_i / (r σ_i) ≤ 1`, so a new radius changes A
//! values, never the pattern.
//!
//! Swing feet carry no force: a foot that is not in stance on both sides of a knot has its GRF
//! fixed at exactly zero there; its GRF columns, and the moment-arm entries of its leg where it
//! is force-free at both ends of an interval, are left out of the defect pattern (one QP
//! structure per contact pattern, see [`crate::structure`]). With `T_max = 0` thrust is removed
//! the same way.
#![allow(non_snake_case)]

use crate::condensed::{torso_nc, TorsoWs};
use crate::error::CollocError;
use crate::masks::{foot_masks, FootMasks, IntervalMasks};
use crate::qp::{Pattern, QpData, QpOptions, QpResult};
use crate::settings::{Formulation, ProblemSettings, ScpSettings};
use crate::structure::{cache_capacity, Slots, Structure};
use crate::transcription::{IntervalLin, KnotLin, NT, T_P, T_QD, T_TH, T_V, T_W};
use hrom::layout::{self, U_G, U_L, U_T};
use hrom::{Input, Jac3x, Model, State, NU, N_LEGS};
use nalgebra::{SMatrix, Vector3};

/// Variables per knot in the QP.
pub(crate) const NZ: usize = NT + NU;

/// Nonlinear merit of an iterate.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Merit {
    /// Tracking and effort cost.
    pub cost: f64,
    /// Sum of |projected defects| and |foot errors| (without λ).
    pub violation: f64,
    /// Max over intervals of the defect `|x_k+1 − x_k − h (f_k + 4 f_c + f_k+1)/6|` on the 33
    /// vector entries and the 3 rotation entries projected on the tangent space of SO(3) (torso
    /// transcription: 9 + 3).
    pub max_defect: f64,
    /// The same over all 42 entries of the paper form (torso: 18), i.e. including the 6
    /// components of the rotation defect normal to SO(3) (Hermite–Simpson drift off the
    /// manifold, not constrained).
    pub max_defect_full: f64,
    /// Max foot constraint error (m).
    pub max_foot_error: f64,
    /// Max terminal body-velocity error (m/s), 0 unless `terminal_velocity` is on.
    pub max_terminal_error: f64,
}

impl Merit {
    /// Adds the terminal body-velocity error `e` (m/s) to the violation and its max.
    pub(crate) fn add_terminal(&mut self, e: &Vector3<f64>) {
        self.max_terminal_error = e.amax();
        self.violation += e.abs().sum();
    }

    /// Penalised cost `J = cost + λ · violation`.
    pub fn penalised(&self, lambda: f64) -> f64 {
        self.cost + lambda * self.violation
    }
}

pub(crate) struct Problem {
    pub(crate) model: Model,
    pub(crate) ps: ProblemSettings,
    pub(crate) scp: ScpSettings,
    pub(crate) n: usize,
    pub(crate) nc: usize,
    // --- horizon data
    pub(crate) t: Vec<f64>,
    pub(crate) hs: Vec<f64>,
    pub(crate) w: Vec<f64>,
    pub(crate) force_ok: Vec<[bool; N_LEGS]>,
    pub(crate) target: Vec<[Vector3<f64>; N_LEGS]>,
    pub(crate) xref: Vec<State>,
    pub(crate) x0: State,
    // --- iterate and candidate
    pub(crate) x: Vec<State>,
    pub(crate) u: Vec<Input>,
    pub(crate) xc: Vec<State>,
    pub(crate) uc: Vec<Input>,
    // --- linearisation buffers
    pub(crate) knots: Vec<KnotLin>,
    pub(crate) ints: Vec<IntervalLin>,
    pub(crate) fk: Vec<State>,
    pub(crate) jf: Vec<SMatrix<f64, 3, NT>>,
    pub(crate) jfull: Jac3x,
    // --- QP
    pub(crate) qp: QpData,
    /// Defect patterns of the active structure, per interval.
    pub(crate) int_masks: Vec<IntervalMasks>,
    pub(crate) feet_masks: FootMasks,
    pub(crate) slots: Slots,
    /// Force flags the active structure was built for (empty before the first `set_horizon`).
    pub(crate) active_key: Vec<[bool; N_LEGS]>,
    /// Inactive structures, most recently used last (see [`crate::structure`]).
    pub(crate) cache: Vec<Structure>,
    /// Use counter for least-recently-used eviction.
    pub(crate) uses: u64,
    /// QP structures built so far (each one a Clarabel set-up).
    pub(crate) structures_built: u64,
    /// Whether the last `set_horizon` had to build its structure.
    pub(crate) last_structure_built: bool,
    pub(crate) qdiag: [f64; NT],
    pub(crate) rdiag: [f64; NU],
    pub(crate) sigma: [f64; NZ],
    pub(crate) box_rows: Vec<BoxRow>,
    pub(crate) tr_vars: Vec<(usize, f64)>,
    pub(crate) nu_max: f64,
    pub(crate) nu_sol: Vec<f64>,
    pub(crate) cand_d: Vec<[f64; NT]>,
    pub(crate) cand_e: Vec<[Vector3<f64>; N_LEGS]>,
    pub(crate) cand_term: Vector3<f64>,
    /// Buffers of the torso-only transcription ([`Formulation::Torso`]); `None` for the full one.
    pub(crate) torso: Option<Box<TorsoWs>>,
}

#[derive(Clone, Copy)]
pub(crate) enum BoxKind {
    State(usize, usize, f64),
    Input(usize, usize, f64),
}

#[derive(Clone, Copy)]
pub(crate) struct BoxRow {
    pub(crate) kind: BoxKind,
    pub(crate) sign: f64,
}

/// Force scale (N) of the cone rows: rows are divided by it so that every `b` entry is O(1)
/// (Clarabel's feasibility tolerance is relative to ‖b‖∞).
pub(crate) const F_SCALE: f64 = 20.0;

pub(crate) struct Rows {
    pub(crate) init: usize,
    pub(crate) def: usize,
    pub(crate) feet: usize,
    pub(crate) term: usize,
    pub(crate) nu: usize,
    pub(crate) tr: usize,
    pub(crate) boxes: usize,
    pub(crate) fric: usize,
    pub(crate) thrust: usize,
    pub(crate) m: usize,
}

pub(crate) fn var_x(k: usize) -> usize {
    NT * k
}

impl Problem {
    pub(crate) fn var_u(&self, k: usize) -> usize {
        NT * self.n + NU * k
    }
    pub(crate) fn var_nup(&self, j: usize) -> usize {
        NZ * self.n + j
    }
    pub(crate) fn var_num(&self, j: usize) -> usize {
        NZ * self.n + self.nc + j
    }

    pub(crate) fn rows(&self) -> Rows {
        let n = self.n;
        let init = 0;
        let def = init + NT;
        let feet = def + NT * (n - 1);
        let term = feet + 12 * (n - 1);
        let nu = term + 3;
        let tr = nu + 2 * self.nc;
        let boxes = tr + 2 * self.tr_vars.len();
        let fric = boxes + self.box_rows.len();
        let thrust = fric + 12 * n;
        let m = thrust + 4 * n;
        Rows { init, def, feet, term, nu, tr, boxes, fric, thrust, m }
    }

    /// Allocates every buffer and builds the QP pattern for `ps.knots` knots.
    pub fn new(model: Model, ps: ProblemSettings, scp: ScpSettings) -> Result<Self, CollocError> {
        ps.validate()?;
        scp.validate()?;
        let n = ps.knots;
        let torso = ps.formulation == Formulation::Torso;
        let nc = if torso { torso_nc(n) } else { (NT + 12) * (n - 1) + 3 };
        // buffers of the full transcription only (empty for the torso one)
        let nf = if torso { 0 } else { n };
        let feet_masks = foot_masks(&model);
        let lim = model.params.limits;
        // Trust-region scales σ per tangent state / input entry.
        let mut sigma = [0.0; NZ];
        for leg in 0..N_LEGS {
            sigma[3 * leg] = 0.3;
            sigma[3 * leg + 1] = 0.3;
            sigma[3 * leg + 2] = 0.05;
            sigma[T_QD + 3 * leg] = 3.0;
            sigma[T_QD + 3 * leg + 1] = 3.0;
            sigma[T_QD + 3 * leg + 2] = 0.5;
        }
        for i in 0..3 {
            sigma[T_TH + i] = 0.2;
            sigma[T_P + i] = 0.05;
            sigma[T_W + i] = 2.0;
            sigma[T_V + i] = 0.5;
        }
        for i in 0..12 {
            sigma[NT + U_L + i] = 50.0;
            sigma[NT + U_G + i] = 20.0;
        }
        for i in 0..3 {
            sigma[NT + U_T + i] = 20.0;
        }
        let mut p = Self {
            model,
            ps,
            scp,
            n,
            nc,
            t: vec![0.0; n],
            hs: vec![0.0; n - 1],
            w: vec![0.0; n],
            force_ok: vec![[false; N_LEGS]; n],
            target: vec![[Vector3::zeros(); N_LEGS]; n],
            xref: vec![State::zeros(); n],
            x0: State::zeros(),
            x: vec![State::zeros(); n],
            u: vec![Input::zeros(); n],
            xc: vec![State::zeros(); n],
            uc: vec![Input::zeros(); n],
            knots: vec![KnotLin::zeros(); nf],
            ints: vec![IntervalLin::zeros(); nf.saturating_sub(1)],
            fk: vec![State::zeros(); nf],
            jf: vec![SMatrix::zeros(); nf * N_LEGS],
            jfull: Jac3x::zeros(),
            qp: QpData::new(
                1,
                1,
                &Pattern::default(),
                0,
                vec![],
                QpOptions { max_iter: 1, tol: 1e-8, refinement: true },
            ),
            int_masks: vec![],
            feet_masks,
            slots: Slots::default(),
            active_key: vec![],
            // + 1: the outgoing active structure is pushed before an eviction check can run
            cache: Vec::with_capacity(cache_capacity(ps.intervals_per_period) + 1),
            uses: 0,
            structures_built: 0,
            last_structure_built: false,
            qdiag: [0.0; NT],
            rdiag: [0.0; NU],
            sigma,
            box_rows: vec![],
            tr_vars: vec![],
            nu_max: 0.0,
            nu_sol: vec![0.0; nc],
            cand_d: vec![[0.0; NT]; nf.saturating_sub(1)],
            cand_e: vec![[Vector3::zeros(); N_LEGS]; nf],
            cand_term: Vector3::zeros(),
            torso: torso.then(|| Box::new(TorsoWs::new(&model, n, &sigma))),
        };
        p.set_weights();
        if torso {
            return Ok(p);
        }
        // trust-region variables: states k ≥ 1, all inputs
        for k in 1..n {
            for i in 0..NT {
                p.tr_vars.push((var_x(k) + i, sigma[i]));
            }
        }
        for k in 0..n {
            for i in 0..NU {
                p.tr_vars.push((p.var_u(k) + i, sigma[NT + i]));
            }
        }
        // joint boxes
        let qlo = [lim.phi[0], lim.gamma[0], lim.r[0]];
        let qhi = [lim.phi[1], lim.gamma[1], lim.r[1]];
        let qd = [lim.phi_rate, lim.gamma_rate, lim.r_rate];
        for k in 1..n {
            for i in 0..12 {
                p.box_rows.push(BoxRow { kind: BoxKind::State(k, i, qhi[i % 3]), sign: 1.0 });
                p.box_rows.push(BoxRow { kind: BoxKind::State(k, i, qlo[i % 3]), sign: -1.0 });
                p.box_rows.push(BoxRow { kind: BoxKind::State(k, T_QD + i, qd[i % 3]), sign: 1.0 });
                p.box_rows.push(BoxRow { kind: BoxKind::State(k, T_QD + i, -qd[i % 3]), sign: -1.0 });
            }
        }
        for k in 0..n {
            for i in 0..12 {
                p.box_rows.push(BoxRow { kind: BoxKind::Input(k, U_L + i, lim.accel), sign: 1.0 });
                p.box_rows.push(BoxRow { kind: BoxKind::Input(k, U_L + i, -lim.accel), sign: -1.0 });
            }
            for leg in 0..N_LEGS {
                p.box_rows.push(BoxRow { kind: BoxKind::Input(k, U_G + 3 * leg + 2, ps.grf_max), sign: 1.0 });
            }
        }
        Ok(p)
    }

    /// Moves the problem onto a slope of `slope_rad` (rad, [0, π]): gravity `g_S(θ)` of the
    /// dynamics and the slope-dependent references (lean shift). Values only — no QP structure
    /// depends on the slope, so nothing is rebuilt; the same angle twice is a no-op.
    pub(crate) fn set_slope(&mut self, slope_rad: f64) -> Result<(), CollocError> {
        if slope_rad.to_bits() == self.model.slope().to_bits() {
            return Ok(());
        }
        self.model = Model::new(self.model.params, slope_rad)?;
        if let Some(ws) = self.torso.as_mut() {
            ws.model = crate::torso::TorsoModel::new(&self.model);
        }
        Ok(())
    }

    fn set_weights(&mut self) {
        let w = &self.ps.weights;
        let mut q = [0.0; NT];
        for i in 0..12 {
            q[i] = w.posture;
            q[T_QD + i] = w.joint_rate;
        }
        for i in 0..3 {
            q[T_TH + i] = w.attitude;
            q[T_W + i] = w.omega;
            q[T_V + i] = w.velocity;
        }
        q[T_P] = w.position_xy;
        q[T_P + 1] = w.position_xy;
        q[T_P + 2] = w.height;
        let mut r = [0.0; NU];
        for i in 0..12 {
            r[U_L + i] = w.joint_accel;
        }
        for leg in 0..N_LEGS {
            r[U_G + 3 * leg] = w.grf_tangential;
            r[U_G + 3 * leg + 1] = w.grf_tangential;
            r[U_G + 3 * leg + 2] = w.grf_normal;
        }
        for i in 0..3 {
            r[U_T + i] = w.thrust;
        }
        self.qdiag = q;
        self.rdiag = r;
    }

    pub(crate) fn thrust_enabled(&self) -> bool {
        self.ps.thrust_max > 0.0
    }

    /// Nonlinear merit of (xs, us).
    pub fn merit(&mut self, cand: bool) -> Merit {
        if self.torso.is_some() {
            self.torso_merit(cand)
        } else {
            self.full_merit(cand)
        }
    }

    /// Linearises about the iterate and writes A, b, q (trust radius `r`).
    pub fn linearise(&mut self, r: f64) {
        if self.torso.is_some() {
            self.torso_linearise(r)
        } else {
            self.full_linearise(r)
        }
    }

    /// Right-hand sides of the friction cones (3 rows per knot and foot from row `fric`, scaled
    /// by [`F_SCALE`]) and thrust cones (4 rows per knot from row `thrust`) at the iterate; with
    /// thrust disabled its cone radius is a placeholder (the columns are out of the dynamics).
    pub(crate) fn write_cone_rhs(&mut self, fric: usize, thrust: usize) {
        let thrust_on = self.thrust_enabled();
        for k in 0..self.n {
            for leg in 0..N_LEGS {
                let f = layout::grf(&self.u[k], leg);
                let row = fric + 3 * (N_LEGS * k + leg);
                self.qp.b[row] = self.ps.mu * f.z / F_SCALE;
                self.qp.b[row + 1] = f.x / F_SCALE;
                self.qp.b[row + 2] = f.y / F_SCALE;
            }
            let th = layout::thrust(&self.u[k]);
            let row = thrust + 4 * k;
            self.qp.b[row] = if thrust_on { self.ps.thrust_max } else { 1.0 } / F_SCALE;
            for i in 0..3 {
                self.qp.b[row + 1 + i] = th[i] / F_SCALE;
            }
        }
    }

    /// Solves the QP, writes the candidate into (xc, uc) and returns the predicted merit
    /// (linearised cost + λ‖ν‖₁) and the scaled step size.
    pub fn solve_qp(&mut self) -> (QpResult, f64, f64) {
        if self.torso.is_some() {
            self.torso_solve_qp()
        } else {
            self.full_solve_qp()
        }
    }

    /// Second-order correction (Maratos remedy): shifts the right-hand sides of the defect and
    /// foot rows by the second-order residual of the last candidate, keeping the linearisation,
    /// so that the next QP solve returns a step that lands on the nonlinear constraints to
    /// higher order. Needs `merit(true)` of the candidate and the last `solve_qp`.
    pub fn apply_second_order_correction(&mut self) {
        if self.torso.is_some() {
            self.torso_second_order_correction()
        } else {
            self.full_second_order_correction()
        }
    }

    /// Makes the iterate consistent with the formulation before a run (torso: legs slaved).
    pub fn prepare(&mut self) {
        if self.torso.is_some() {
            self.torso_prepare();
        }
    }

    /// Accepts the candidate as the new iterate.
    pub fn accept(&mut self) {
        std::mem::swap(&mut self.x, &mut self.xc);
        std::mem::swap(&mut self.u, &mut self.uc);
    }
}

/// Virtual control `ν = ν⁺ − ν⁻` from the QP solution's tail `[ν⁺ (nc), ν⁻ (nc)]` into `nu`
/// (length nc); returns `(max |ν|, ‖ν‖₁)`.
pub(crate) fn read_virtual_control(tail: &[f64], nu: &mut [f64]) -> (f64, f64) {
    let nc = nu.len();
    let (mut max, mut l1): (f64, f64) = (0.0, 0.0);
    for (j, v) in nu.iter_mut().enumerate() {
        *v = tail[j] - tail[nc + j];
        max = max.max(v.abs());
        l1 += v.abs();
    }
    (max, l1)
}

/// Row scale of a box row (its bound's magnitude, at least 0.1).
pub(crate) fn box_scale(br: &BoxRow) -> f64 {
    match br.kind {
        BoxKind::State(_, _, b) | BoxKind::Input(_, _, b) => b.abs().max(0.1),
    }
}
