//! The torso transcription's QP layout — columns, rows in cone order (listed in [`super`]),
//! trust-region variables — and its single structure: every contact pattern in one pattern (a
//! foot without force keeps its GRF columns with zero coefficients), so the gait schedule only
//! changes values.

use super::model::{
    mid_contacts, torso_input, torso_state, TKnot, TorsoInterval, TorsoKnot, TorsoModel, TT, TU, T_OFF, U_OFF,
};
use crate::horizon::Horizon;
use crate::qp::{Pattern, QpData, QpOptions};
use crate::settings::{ProblemSettings, ScpSettings};
use crate::transcription::blocks::{self, Columns, Fixed, KnotVars, RowCounter, TrustRegion};
use crate::transcription::hermite::NT;
use crate::transcription::sparsity::{list, Generic, IntervalMasks};
use hrom::{Model, N_LEGS};
use nalgebra::Vector3;

/// Variables per knot.
pub(crate) const TZ: usize = TT + TU;

/// First row of each block.
pub(crate) struct Rows {
    pub(crate) init: usize,
    pub(crate) def: usize,
    pub(crate) term: usize,
    pub(crate) nu: usize,
    pub(crate) tr: usize,
    pub(crate) fz: usize,
    pub(crate) tq: usize,
    pub(crate) reach: usize,
    pub(crate) fric: usize,
    pub(crate) thrust: usize,
    pub(crate) m: usize,
}

/// What the structure is built from and its rows are written with: columns, rows, the trust
/// region and its scales, the defect pattern, the joint-torque bound, QP options.
pub(crate) struct Layout {
    pub(crate) cols: Columns,
    pub(crate) rows: Rows,
    pub(crate) tr: TrustRegion,
    /// Trust-region scale per torso tangent entry and input.
    pub(crate) sigma: [f64; TZ],
    pub(crate) masks: IntervalMasks,
    pub(crate) torque_max: f64,
    pub(crate) opts: QpOptions,
}

impl Layout {
    /// The layout of `ps.knots` knots, with joint-torque rows when `joint_torque_max` (N·m) is
    /// positive.
    pub(crate) fn new(model: &Model, ps: &ProblemSettings, scp: &ScpSettings, joint_torque_max: f64) -> Self {
        let n = ps.knots;
        let nc = TT * (n - 1) + 3;
        let cols = Columns { n, v: KnotVars { x0: T_OFF, nx: TT, u0: U_OFF, nu: TU }, nc };
        let full = blocks::trust_scales();
        let mut sigma = [0.0; TZ];
        sigma[..TT].copy_from_slice(&full[T_OFF..T_OFF + TT]);
        sigma[TT..].copy_from_slice(&full[NT + U_OFF..NT + U_OFF + TU]);
        // trust-region variables: per knot the state (k ≥ 1), then the input
        let mut tr = TrustRegion::default();
        for k in 0..n {
            if k > 0 {
                tr.0.extend((0..TT).map(|i| (cols.x(k) + i, sigma[i])));
            }
            tr.0.extend((0..TU).map(|j| (cols.u(k) + j, sigma[TT + j])));
        }
        let torque_rows = if joint_torque_max > 0.0 { 2 * 3 * N_LEGS * n } else { 0 };
        let mut r = RowCounter::default();
        let rows = Rows {
            init: r.take(TT),
            def: r.take(TT * (n - 1)),
            term: r.take(3),
            nu: r.take(2 * nc),
            tr: r.take(tr.rows()),
            fz: r.take(N_LEGS * n),
            tq: r.take(torque_rows),
            reach: r.take(N_LEGS * (n - 1)),
            fric: r.take(3 * N_LEGS * n),
            thrust: r.take(4 * n),
            m: r.total(),
        };
        let masks = interval_masks(model);
        Self { cols, rows, tr, sigma, masks, torque_max: joint_torque_max, opts: QpOptions::of(scp) }
    }
}

/// The Clarabel problem and the first slot of each block whose values change per iteration.
pub(crate) struct TorsoStructure {
    pub(crate) qp: QpData,
    pub(crate) slot_def: usize,
    pub(crate) slot_tr: usize,
    pub(crate) slot_tq: usize,
    pub(crate) slot_reach: usize,
    /// First slot of the local friction-cone blocks (`local_cones`).
    pub(crate) slot_cone: usize,
}

impl TorsoStructure {
    /// Stand-in before the first selection.
    pub(crate) fn placeholder(l: &Layout) -> Self {
        Self {
            qp: QpData::placeholder(l.opts),
            slot_def: 0,
            slot_tr: 0,
            slot_tq: 0,
            slot_reach: 0,
            slot_cone: 0,
        }
    }

    /// Builds the structure (rows in [`super`]'s order).
    pub(crate) fn build(l: &Layout, hz: &Horizon) -> Self {
        let (c, r, n) = (&l.cols, &l.rows, l.cols.n);
        let mut pat = Pattern::default();
        let mut fixed = Fixed::new();
        blocks::push_initial(&mut pat, c, r.init, &mut fixed);
        let slot_def = pat.len();
        for k in 0..n - 1 {
            blocks::push_defects(&mut pat, c, &l.masks, (k, r.def + TT * k, TT), &mut fixed);
        }
        blocks::push_terminal(&mut pat, c, hz.ps.terminal_velocity, (r.term, TT * (n - 1)), &mut fixed);
        blocks::push_virtual_bounds(&mut pat, c, r.nu, &mut fixed);
        let slot_tr = l.tr.push(&mut pat, r.tr);
        // normal-force bounds: u_gz / f_max ≤ (f_max − ū_gz) / f_max
        let grf_scale = hz.ps.grf_max.max(0.1);
        for k in 0..n {
            for leg in 0..N_LEGS {
                fixed.push((pat.push(r.fz + N_LEGS * k + leg, c.u(k) + 3 * leg + 2), 1.0 / grf_scale));
            }
        }
        // joint torques: ±(T Rᵀ δf)_j / τ_max ≤ (τ_max ∓ τ̄_j) / τ_max
        let slot_tq = pat.len();
        if l.torque_max > 0.0 {
            for k in 0..n {
                for leg in 0..N_LEGS {
                    let col = c.u(k) + 3 * leg;
                    for row in 0..6 {
                        for i in 0..3 {
                            pat.push(r.tq + 6 * (N_LEGS * k + leg) + row, col + i);
                        }
                    }
                }
            }
        }
        // reach: n̂ᵀ (p̄_hip − c + δp − R̄ [b]× δθ) ≤ ρ (n̂ the iterate's hip-to-foot direction)
        let slot_reach = pat.len();
        for k in 1..n {
            for leg in 0..N_LEGS {
                for j in 0..6 {
                    pat.push(r.reach + N_LEGS * (k - 1) + leg, c.x(k) + j);
                }
            }
        }
        let slot_cone =
            blocks::push_cones(&mut pat, c, (hz.ps.mu, hz.ps.local_cones), (r.fric, r.thrust), &mut fixed);
        let cones = blocks::cones(r.nu, r.fric - r.nu, n);
        let mut qp = QpData::new(c.len(), r.m, &pat, c.knots(), cones, l.opts);
        for (s, v) in fixed {
            qp.a_slot[s] = v;
        }
        Self { qp, slot_def, slot_tr, slot_tq, slot_reach, slot_cone }
    }
}

/// Structural pattern of the torso defect blocks: every foot with force and thrust on, so that
/// one pattern serves every contact pattern (inactive inputs keep their columns with zero
/// values). The position and velocity rows are sparse (forces act in S, so `ṗ_b`, `p̈_b` do not
/// depend on the attitude or the moment arms).
pub(crate) fn interval_masks(model: &Model) -> IntervalMasks {
    let tm = TorsoModel::new(model);
    let mut g = Generic(2468);
    let mut mx0 = [[false; TT]; TT];
    let mut mx1 = [[false; TT]; TT];
    let mut mu0 = [[false; TU]; TT];
    let mut mu1 = [[false; TU]; TT];
    let (mut k0, mut k1, mut il) = (TorsoKnot::zeros(), TorsoKnot::zeros(), TorsoInterval::zeros());
    for _ in 0..3 {
        let (x0, u0) = g.knot(&[true; N_LEGS], true);
        let (x1, u1) = g.knot(&[true; N_LEGS], true);
        let (x0, u0, x1, u1) = (torso_state(&x0), torso_input(&u0), torso_state(&x1), torso_input(&u1));
        let c0: [Vector3<f64>; N_LEGS] = core::array::from_fn(|_| Vector3::new(g.next(), g.next(), g.next()));
        let c1: [Vector3<f64>; N_LEGS] = core::array::from_fn(|_| Vector3::new(g.next(), g.next(), g.next()));
        k0.eval(&tm, &x0, &u0, &c0);
        k1.eval(&tm, &x1, &u1, &c1);
        let cm = mid_contacts(&c0, &c1);
        il.eval(&tm, TKnot { x: &x0, u: &u0, lin: &k0 }, TKnot { x: &x1, u: &u1, lin: &k1 }, &cm, 0.05);
        for i in 0..TT {
            for j in 0..TT {
                mx0[i][j] |= il.Gx0[(i, j)] != 0.0;
                mx1[i][j] |= il.Gx1[(i, j)] != 0.0;
            }
            for j in 0..TU {
                mu0[i][j] |= il.Gu0[(i, j)] != 0.0;
                mu1[i][j] |= il.Gu1[(i, j)] != 0.0;
            }
        }
    }
    IntervalMasks {
        x0: list(TT, TT, |i, j| mx0[i][j]),
        u0: list(TT, TU, |i, j| mu0[i][j]),
        x1: list(TT, TT, |i, j| mx1[i][j]),
        u1: list(TT, TU, |i, j| mu1[i][j]),
    }
}
