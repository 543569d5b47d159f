//! The full transcription's QP layout — columns, rows in cone order, trust-region variables,
//! joint boxes — and its structures, one per contact pattern.
//!
//! The sparsity of the linearised defects depends on which feet may carry force: a foot with zero
//! GRF at both ends of an interval has no moment arm in the torso rows, so its leg angles and
//! rates drop out of them, and its GRF columns vanish. Leaving those entries in the pattern as
//! structural zeros (one pattern for every gait phase) makes Clarabel's sparse LDL factor dense
//! 4-leg blocks; leaving them out roughly halves the torso-row coupling in a trot. A periodic
//! gait on the knot grid visits a small, fixed set of flag patterns (8 for the default trot MPC),
//! so the [`crate::Mpc`] builds them all at construction and swaps between them by gait phase
//! ([`crate::transcription::cache`]) with no allocation and no symbolic factorisation in a tick.
#![allow(non_snake_case)]

use crate::horizon::Horizon;
use crate::qp::{Pattern, QpData, QpOptions};
use crate::settings::{ProblemSettings, ScpSettings};
use crate::transcription::blocks::{self, Columns, Fixed, KnotVars, RowCounter, TrustRegion};
use crate::transcription::hermite::{right_tangent, IntervalLin, KnotData, KnotLin, NT, T_QD};
use crate::transcription::sparsity::{input_active, list, Generic, IntervalMasks};
use hrom::kinematics::foot_position_jacobian;
use hrom::layout::{U_G, U_L};
use hrom::{Jac3x, Model, NU, N_LEGS};
use nalgebra::SMatrix;

/// Nonzero `(row, col)` lists of each foot's tangent position Jacobian `∂p_foot/∂δx`.
pub(crate) type FootMasks = [Vec<(usize, usize)>; N_LEGS];

/// A joint or force box row `sign · (z + δ) ≤ sign · bound`.
#[derive(Clone, Copy)]
pub(crate) enum BoxKind {
    /// Tangent state entry `i` of knot `k` with its bound.
    State(usize, usize, f64),
    /// Input entry `i` of knot `k` with its bound.
    Input(usize, usize, f64),
}

#[derive(Clone, Copy)]
pub(crate) struct BoxRow {
    pub(crate) kind: BoxKind,
    pub(crate) sign: f64,
}

impl BoxRow {
    /// Row scale (the bound's magnitude, at least 0.1).
    pub(crate) fn scale(&self) -> f64 {
        match self.kind {
            BoxKind::State(_, _, b) | BoxKind::Input(_, _, b) => b.abs().max(0.1),
        }
    }
}

/// First row of each block.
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

/// What every structure of the transcription shares: columns, rows, the trust region, boxes,
/// foot patterns, QP options.
pub(crate) struct Layout {
    pub(crate) cols: Columns,
    pub(crate) rows: Rows,
    pub(crate) tr: TrustRegion,
    pub(crate) boxes: Vec<BoxRow>,
    pub(crate) feet_masks: FootMasks,
    pub(crate) opts: QpOptions,
}

impl Layout {
    /// The layout of `ps.knots` knots for `model` (its limits bound the joint boxes).
    pub(crate) fn new(model: &Model, ps: &ProblemSettings, scp: &ScpSettings) -> Self {
        let n = ps.knots;
        let nc = (NT + 12) * (n - 1) + 3;
        let cols = Columns { n, v: KnotVars { x0: 0, nx: NT, u0: 0, nu: NU }, nc };
        let sigma = blocks::trust_scales();
        // trust-region variables: states k ≥ 1, all inputs
        let mut tr = TrustRegion::default();
        for k in 1..n {
            tr.0.extend((0..NT).map(|i| (cols.x(k) + i, sigma[i])));
        }
        for k in 0..n {
            tr.0.extend((0..NU).map(|i| (cols.u(k) + i, sigma[NT + i])));
        }
        // joint boxes
        let lim = model.params.limits;
        let qlo = [lim.phi[0], lim.gamma[0], lim.r[0]];
        let qhi = [lim.phi[1], lim.gamma[1], lim.r[1]];
        let qd = [lim.phi_rate, lim.gamma_rate, lim.r_rate];
        let mut boxes = vec![];
        let mut push = |kind, sign| boxes.push(BoxRow { kind, sign });
        for k in 1..n {
            for i in 0..12 {
                push(BoxKind::State(k, i, qhi[i % 3]), 1.0);
                push(BoxKind::State(k, i, qlo[i % 3]), -1.0);
                push(BoxKind::State(k, T_QD + i, qd[i % 3]), 1.0);
                push(BoxKind::State(k, T_QD + i, -qd[i % 3]), -1.0);
            }
        }
        for k in 0..n {
            for i in 0..12 {
                push(BoxKind::Input(k, U_L + i, lim.accel), 1.0);
                push(BoxKind::Input(k, U_L + i, -lim.accel), -1.0);
            }
            for leg in 0..N_LEGS {
                push(BoxKind::Input(k, U_G + 3 * leg + 2, ps.grf_max), 1.0);
            }
        }
        let mut r = RowCounter::default();
        let rows = Rows {
            init: r.take(NT),
            def: r.take(NT * (n - 1)),
            feet: r.take(12 * (n - 1)),
            term: r.take(3),
            nu: r.take(2 * nc),
            tr: r.take(tr.rows()),
            boxes: r.take(boxes.len()),
            fric: r.take(12 * n),
            thrust: r.take(4 * n),
            m: r.total(),
        };
        Self { cols, rows, tr, boxes, feet_masks: foot_masks(model), opts: QpOptions::of(scp) }
    }
}

/// One contact pattern's Clarabel problem and what writing its values needs.
pub(crate) struct FullStructure {
    pub(crate) qp: QpData,
    /// Defect patterns per interval.
    pub(crate) masks: Vec<IntervalMasks>,
    /// First slot of each interval's defect entries.
    pub(crate) slot_def: Vec<usize>,
    /// First slot of each foot row triple (knots k ≥ 1, legs in order).
    pub(crate) slot_feet: Vec<usize>,
    /// First slot of the trust-region rows.
    pub(crate) slot_tr: usize,
    /// First slot of the local friction-cone blocks (`local_cones`).
    pub(crate) slot_cone: usize,
}

impl FullStructure {
    /// Stand-in before the first selection.
    pub(crate) fn placeholder(l: &Layout) -> Self {
        Self {
            qp: QpData::placeholder(l.opts),
            masks: vec![],
            slot_def: vec![],
            slot_feet: vec![],
            slot_cone: 0,
            slot_tr: 0,
        }
    }

    /// Builds the structure for the force flags `force_ok` (one per knot).
    pub(crate) fn build(l: &Layout, hz: &Horizon, force_ok: &[[bool; N_LEGS]]) -> Self {
        let (c, r, n) = (&l.cols, &l.rows, l.cols.n);
        let thrust_on = hz.thrust_enabled();
        let masks: Vec<IntervalMasks> = (0..n - 1)
            .map(|k| interval_masks(&hz.model, &force_ok[k], &force_ok[k + 1], thrust_on))
            .collect();
        let mut pat = Pattern::default();
        let mut fixed = Fixed::new();
        blocks::push_initial(&mut pat, c, r.init, &mut fixed);
        let mut slot_def = Vec::with_capacity(n - 1);
        for (k, mk) in masks.iter().enumerate() {
            slot_def.push(pat.len());
            blocks::push_defects(&mut pat, c, mk, (k, r.def + NT * k, NT), &mut fixed);
        }
        let mut slot_feet = Vec::with_capacity((n - 1) * N_LEGS);
        for k in 1..n {
            for leg in 0..N_LEGS {
                slot_feet.push(pat.len());
                let row = r.feet + 12 * (k - 1) + 3 * leg;
                for &(i, j) in &l.feet_masks[leg] {
                    pat.push(row + i, c.x(k) + j);
                }
                let j0 = NT * (n - 1) + 12 * (k - 1) + 3 * leg;
                blocks::push_virtual_control(&mut pat, c, (row, 3), j0, &mut fixed);
            }
        }
        let term = (r.term, (NT + 12) * (n - 1));
        blocks::push_terminal(&mut pat, c, hz.ps.terminal_velocity, term, &mut fixed);
        blocks::push_virtual_bounds(&mut pat, c, r.nu, &mut fixed);
        let slot_tr = l.tr.push(&mut pat, r.tr);
        for (a, br) in l.boxes.iter().enumerate() {
            let v = match br.kind {
                BoxKind::State(k, i, _) => c.x(k) + i,
                BoxKind::Input(k, i, _) => c.u(k) + i,
            };
            fixed.push((pat.push(r.boxes + a, v), br.sign / br.scale()));
        }
        let slot_cone =
            blocks::push_cones(&mut pat, c, (hz.ps.mu, hz.ps.local_cones), (r.fric, r.thrust), &mut fixed);
        let cones = blocks::cones(r.nu, r.fric - r.nu, n);
        let mut qp = QpData::new(c.len(), r.m, &pat, c.knots(), cones, l.opts);
        for (s, v) in fixed {
            qp.a_slot[s] = v;
        }
        Self { qp, masks, slot_def, slot_feet, slot_tr, slot_cone }
    }
}

/// Structural pattern of one interval's defect blocks for the force flags `f0`, `f1` of its two
/// knots: the union of nonzeros at a few generic points whose inputs respect the flags (every
/// exact zero there is structural). A foot without force on both knots has no moment arm in the
/// torso rows, so its leg drops out of them: this is what makes a contact-aware pattern sparser
/// than the model-wide one. Columns of inactive inputs are left out.
pub(crate) fn interval_masks(
    model: &Model,
    f0: &[bool; N_LEGS],
    f1: &[bool; N_LEGS],
    thrust_on: bool,
) -> IntervalMasks {
    let mut g = Generic(12345);
    let mut mx0 = [[false; NT]; NT];
    let mut mx1 = [[false; NT]; NT];
    let mut mu0 = [[false; NU]; NT];
    let mut mu1 = [[false; NU]; NT];
    let mut k0 = KnotLin::zeros();
    let mut k1 = KnotLin::zeros();
    let mut il = IntervalLin::zeros();
    for _ in 0..3 {
        let (x0, u0) = g.knot(f0, thrust_on);
        let (x1, u1) = g.knot(f1, thrust_on);
        k0.eval(model, &x0, &u0);
        k1.eval(model, &x1, &u1);
        il.eval(model, KnotData { x: &x0, u: &u0, lin: &k0 }, KnotData { x: &x1, u: &u1, lin: &k1 }, 0.05);
        for i in 0..NT {
            for j in 0..NT {
                mx0[i][j] |= il.Gx0[(i, j)] != 0.0;
                mx1[i][j] |= il.Gx1[(i, j)] != 0.0;
            }
            for j in 0..NU {
                mu0[i][j] |= il.Gu0[(i, j)] != 0.0 && input_active(j, f0, thrust_on);
                mu1[i][j] |= il.Gu1[(i, j)] != 0.0 && input_active(j, f1, thrust_on);
            }
        }
    }
    IntervalMasks {
        x0: list(NT, NT, |i, j| mx0[i][j]),
        u0: list(NT, NU, |i, j| mu0[i][j]),
        x1: list(NT, NT, |i, j| mx1[i][j]),
        u1: list(NT, NU, |i, j| mu1[i][j]),
    }
}

/// Structural pattern of each foot's tangent position Jacobian (independent of the schedule).
pub(crate) fn foot_masks(model: &Model) -> FootMasks {
    let mut g = Generic(54321);
    let mut mf = [[[false; NT]; 3]; N_LEGS];
    let mut k1 = KnotLin::zeros();
    let mut jfull = Jac3x::zeros();
    let mut jf = SMatrix::<f64, 3, NT>::zeros();
    for _ in 0..3 {
        let (x1, u1) = g.knot(&[true; N_LEGS], true);
        k1.eval(model, &x1, &u1);
        for (leg, m) in mf.iter_mut().enumerate() {
            foot_position_jacobian(&model.params, &x1, leg, &mut jfull);
            right_tangent(&jfull, &k1.E, &mut jf);
            for i in 0..3 {
                for j in 0..NT {
                    m[i][j] |= jf[(i, j)] != 0.0;
                }
            }
        }
    }
    core::array::from_fn(|leg| list(3, NT, |i, j| mf[leg][i][j]))
}

#[cfg(test)]
mod tests {
    use super::*;
    use hrom::Params;

    /// Contact-aware patterns are subsets of the all-feet pattern and strictly sparser when
    /// feet carry no force.
    #[test]
    fn swing_feet_drop_out_of_the_pattern() {
        let m = Model::new(Params::husky(), 0.5).unwrap();
        let all = interval_masks(&m, &[true; N_LEGS], &[true; N_LEGS], true);
        let trot = [true, false, false, true];
        let some = interval_masks(&m, &trot, &trot, true);
        let nnz = |k: &IntervalMasks| k.x0.len() + k.u0.len() + k.x1.len() + k.u1.len();
        for (a, b) in [(&some.x0, &all.x0), (&some.u0, &all.u0), (&some.x1, &all.x1), (&some.u1, &all.u1)] {
            assert!(a.iter().all(|e| b.contains(e)));
        }
        eprintln!("nnz {} vs {}", nnz(&some), nnz(&all));
        assert!(nnz(&some) < nnz(&all), "{} vs {}", nnz(&some), nnz(&all));
    }
}
