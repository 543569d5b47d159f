//! QP structures per contact pattern.
//!
//! The sparsity of the linearised defects depends on which feet may carry force: a foot with zero
//! GRF at both ends of an interval has no moment arm in the torso rows, so its leg angles and
//! rates drop out of them, and its GRF columns vanish. Leaving those entries in the pattern as
//! structural zeros (one pattern for every gait phase) makes Clarabel's sparse LDL factor dense
//! 4-leg blocks; leaving them out roughly halves the torso-row coupling in a trot.
//!
//! A *structure* is the Clarabel problem (pattern, solver workspace, slot map) for one horizon
//! shape — knots and the per-knot force flags. Within a structure every SCP iteration only
//! updates values, as before. A periodic gait on the knot grid visits a small, fixed set of
//! flag patterns (8 for the default trot MPC), so the [`crate::Mpc`] builds them all at
//! construction ([`Problem::prebuild_structures`]) and swaps between them by gait phase with no
//! allocation and no symbolic factorisation in a tick; a pattern outside that set (an unusual
//! start time) is built on first use and kept; beyond [`cache_capacity`] inactive structures the
//! least recently used is dropped.
#![allow(non_snake_case)]

use crate::condensed::{var_x as tvar_x, TV, TZ};
use crate::masks::{interval_masks, IntervalMasks};
use crate::problem::{box_scale, var_x, BoxKind, Problem, F_SCALE, NZ};
use crate::qp::{Pattern, QpData, QpOptions};
use crate::torso::{TT, TU};
use crate::transcription::{NT, T_V};
use clarabel::solver::SupportedConeT;
use hrom::layout::{U_G, U_T};
use hrom::N_LEGS;

/// Inactive QP structures kept at least (each holds a Clarabel workspace; for the default MPC a
/// KKT of ≈ 12k and an LDL factor of ≈ 21k nonzeros).
const STRUCTURE_CACHE_MIN: usize = 24;

/// Inactive structures kept for a problem with `intervals_per_period` knot intervals per gait
/// period: a horizon's contact pattern depends on its start knot modulo the period, so a periodic
/// schedule visits up to that many (plus off-grid start times); a cache smaller than the cycle
/// would miss on every tick under least-recently-used eviction.
pub(crate) fn cache_capacity(intervals_per_period: usize) -> usize {
    STRUCTURE_CACHE_MIN.max(2 * intervals_per_period + 2)
}

/// First slot of each block of A entries in the active pattern.
#[derive(Debug, Default)]
pub(crate) struct Slots {
    pub(crate) def: Vec<usize>,
    pub(crate) feet: Vec<usize>,
    pub(crate) fric: usize,
    pub(crate) tr: usize,
    pub(crate) term: usize,
}

/// An inactive QP structure kept for reuse.
pub(crate) struct Structure {
    key: Vec<[bool; N_LEGS]>,
    qp: QpData,
    slots: Slots,
    masks: Vec<IntervalMasks>,
    used: u64,
}

impl Problem {
    /// Makes the QP structure of the current force flags (`force_ok`) the active one: a no-op
    /// when it already is, a swap with a cached one, or a build. Returns whether it built one.
    pub(crate) fn select_structure(&mut self) -> bool {
        self.uses += 1;
        if self.active_key == self.force_ok {
            return false;
        }
        let hit = self.cache.iter().position(|s| s.key == self.force_ok);
        let built = hit.is_none();
        let mut s = match hit {
            Some(i) => self.cache.remove(i),
            None => {
                if self.cache.len() >= cache_capacity(self.ps.intervals_per_period) {
                    let lru = (0..self.cache.len()).min_by_key(|&i| self.cache[i].used).unwrap_or(0);
                    self.cache.remove(lru);
                }
                Structure {
                    key: vec![],
                    qp: QpData::new(1, 1, &Pattern::default(), 0, vec![], self.qp_options()),
                    slots: Slots::default(),
                    masks: vec![],
                    used: 0,
                }
            }
        };
        std::mem::swap(&mut s.key, &mut self.active_key);
        std::mem::swap(&mut s.qp, &mut self.qp);
        std::mem::swap(&mut s.slots, &mut self.slots);
        std::mem::swap(&mut s.masks, &mut self.int_masks);
        s.used = self.uses;
        if !s.key.is_empty() {
            self.cache.push(s);
        }
        if built {
            self.active_key.clone_from(&self.force_ok);
            let thrust_on = self.thrust_enabled();
            self.int_masks = (0..self.n - 1)
                .map(|k| interval_masks(&self.model, &self.force_ok[k], &self.force_ok[k + 1], thrust_on))
                .collect();
            self.build_qp();
            self.structures_built += 1;
        }
        built
    }

    /// Builds (with their Clarabel workspaces) the structures of every horizon start over
    /// `span` seconds, sampled 16 times per knot step, so that later ticks at any start time in
    /// a periodic schedule find theirs ready. Leaves the force flags of the last sample; the
    /// next `set_horizon` sets them again.
    pub(crate) fn prebuild_structures(&mut self, span: f64) {
        if self.torso.is_some() {
            // one structure for every contact pattern
            self.set_force_flags(0.0);
            if self.torso_select_structure() {
                let _ = self.qp.solve();
            }
            return;
        }
        let h = self.ps.h();
        let samples = (span / h * 16.0).ceil() as usize;
        for i in 0..samples {
            self.set_force_flags(i as f64 * h / 16.0);
            if self.select_structure() {
                // set-up and one solve of the all-zero problem: Clarabel sizes its remaining
                // workspaces on a first solve
                let _ = self.qp.solve();
            }
            if self.cache.len() >= cache_capacity(self.ps.intervals_per_period) {
                break;
            }
        }
    }

    fn qp_options(&self) -> QpOptions {
        QpOptions { max_iter: self.scp.qp_max_iter, tol: self.scp.qp_tol, refinement: self.scp.qp_refinement }
    }

    /// Builds the QP pattern for the current force flags into the active fields.
    fn build_qp(&mut self) {
        let n = self.n;
        let r = self.rows();
        let mut pat = Pattern::default();
        for i in 0..NT {
            pat.push(r.init + i, var_x(0) + i);
        }
        let mut def = Vec::with_capacity(n - 1);
        for k in 0..n - 1 {
            def.push(pat.len());
            let row = r.def + NT * k;
            let mk = &self.int_masks[k];
            for &(i, j) in &mk.x0 {
                pat.push(row + i, var_x(k) + j);
            }
            for &(i, j) in &mk.u0 {
                pat.push(row + i, self.var_u(k) + j);
            }
            for &(i, j) in &mk.x1 {
                pat.push(row + i, var_x(k + 1) + j);
            }
            for &(i, j) in &mk.u1 {
                pat.push(row + i, self.var_u(k + 1) + j);
            }
            for i in 0..NT {
                pat.push(row + i, self.var_nup(NT * k + i));
            }
            for i in 0..NT {
                pat.push(row + i, self.var_num(NT * k + i));
            }
        }
        let mut feet = Vec::with_capacity((n - 1) * N_LEGS);
        for k in 1..n {
            for leg in 0..N_LEGS {
                feet.push(pat.len());
                let row = r.feet + 12 * (k - 1) + 3 * leg;
                let j0 = NT * (n - 1) + 12 * (k - 1) + 3 * leg;
                for &(i, j) in &self.feet_masks[leg] {
                    pat.push(row + i, var_x(k) + j);
                }
                for i in 0..3 {
                    pat.push(row + i, self.var_nup(j0 + i));
                }
                for i in 0..3 {
                    pat.push(row + i, self.var_num(j0 + i));
                }
            }
        }
        let term_slot = pat.len();
        for i in 0..3 {
            let j = (NT + 12) * (n - 1) + i;
            pat.push(r.term + i, var_x(n - 1) + T_V + i);
            pat.push(r.term + i, self.var_nup(j));
            pat.push(r.term + i, self.var_num(j));
        }
        let nu_slot = pat.len();
        for j in 0..self.nc {
            pat.push(r.nu + 2 * j, self.var_nup(j));
            pat.push(r.nu + 2 * j + 1, self.var_num(j));
        }
        let tr_slot = pat.len();
        for (a, &(v, _)) in self.tr_vars.iter().enumerate() {
            pat.push(r.tr + 2 * a, v);
            pat.push(r.tr + 2 * a + 1, v);
        }
        for (a, br) in self.box_rows.iter().enumerate() {
            let v = match br.kind {
                BoxKind::State(k, i, _) => var_x(k) + i,
                BoxKind::Input(k, i, _) => self.var_u(k) + i,
            };
            pat.push(r.boxes + a, v);
        }
        let fric = pat.len();
        for k in 0..n {
            for leg in 0..N_LEGS {
                let row = r.fric + 12 * k + 3 * leg;
                let c = self.var_u(k) + U_G + 3 * leg;
                pat.push(row, c + 2);
                pat.push(row + 1, c);
                pat.push(row + 2, c + 1);
            }
        }
        for k in 0..n {
            for i in 0..3 {
                pat.push(r.thrust + 4 * k + 1 + i, self.var_u(k) + U_T + i);
            }
        }
        let nvar = NZ * n + 2 * self.nc;
        let n_zero = r.nu;
        let n_nn = r.fric - r.nu;
        let mut cones = vec![SupportedConeT::ZeroConeT(n_zero), SupportedConeT::NonnegativeConeT(n_nn)];
        for _ in 0..N_LEGS * n {
            cones.push(SupportedConeT::SecondOrderConeT(3));
        }
        for _ in 0..n {
            cones.push(SupportedConeT::SecondOrderConeT(4));
        }
        self.qp = QpData::new(nvar, r.m, &pat, NZ * n, cones, self.qp_options());
        self.slots = Slots { def, feet, fric, tr: tr_slot, term: term_slot };
        // constant entries
        let s = &mut self.qp.a_slot;
        for v in s.iter_mut().take(NT) {
            *v = 1.0;
        }
        let mut idx = nu_slot;
        for _ in 0..self.nc {
            s[idx] = -1.0;
            s[idx + 1] = -1.0;
            idx += 2;
        }
        for _ in 0..self.tr_vars.len() {
            s[idx] = 1.0;
            s[idx + 1] = -1.0;
            idx += 2;
        }
        for br in &self.box_rows {
            s[idx] = br.sign / box_scale(br);
            idx += 1;
        }
        debug_assert_eq!(idx, self.slots.fric);
        let mu = self.ps.mu;
        for _ in 0..N_LEGS * n {
            s[idx] = -mu / F_SCALE;
            s[idx + 1] = -1.0 / F_SCALE;
            s[idx + 2] = -1.0 / F_SCALE;
            idx += 3;
        }
        for _ in 0..3 * n {
            s[idx] = -1.0 / F_SCALE;
            idx += 1;
        }
        debug_assert_eq!(idx, s.len());
    }
}

/// The torso transcription's single structure ([`crate::condensed`]): every contact pattern in
/// one pattern, so the gait schedule only changes values.
impl Problem {
    /// Builds the single torso QP structure on first use; returns whether it built it.
    pub(crate) fn torso_select_structure(&mut self) -> bool {
        if self.ws().built {
            return false;
        }
        let n = self.n;
        let r = self.torso_rows();
        let mut pat = Pattern::default();
        let mut one = vec![];
        for i in 0..TT {
            one.push(pat.push(r.init + i, tvar_x(0) + i));
        }
        let slot_def = pat.len();
        let mk = &self.torso.as_deref().expect("torso formulation").masks;
        let per = mk.x0.len() + mk.u0.len() + mk.x1.len() + mk.u1.len();
        let mut nu_minus = vec![];
        for k in 0..n - 1 {
            let row = r.def + TT * k;
            for &(i, j) in &mk.x0 {
                pat.push(row + i, tvar_x(k) + j);
            }
            for &(i, j) in &mk.u0 {
                pat.push(row + i, self.tvar_u(k) + j);
            }
            for &(i, j) in &mk.x1 {
                pat.push(row + i, tvar_x(k + 1) + j);
            }
            for &(i, j) in &mk.u1 {
                pat.push(row + i, self.tvar_u(k + 1) + j);
            }
            for i in 0..TT {
                one.push(pat.push(row + i, self.tvar_nu(TT * k + i, false)));
                nu_minus.push(pat.push(row + i, self.tvar_nu(TT * k + i, true)));
            }
        }
        debug_assert_eq!(pat.len(), slot_def + (n - 1) * (per + 2 * TT));
        let slot_term = pat.len();
        for i in 0..3 {
            let j = TT * (n - 1) + i;
            pat.push(r.term + i, tvar_x(n - 1) + TV + i);
            pat.push(r.term + i, self.tvar_nu(j, false));
            pat.push(r.term + i, self.tvar_nu(j, true));
        }
        let mut fixed: Vec<(usize, f64)> = vec![];
        for j in 0..self.nc {
            fixed.push((pat.push(r.nu + 2 * j, self.tvar_nu(j, false)), -1.0));
            fixed.push((pat.push(r.nu + 2 * j + 1, self.tvar_nu(j, true)), -1.0));
        }
        let slot_tr = pat.len();
        let mut a = 0;
        for k in 0..n {
            let vars = (if k > 0 { tvar_x(k)..tvar_x(k) + TT } else { 0..0 })
                .chain(self.tvar_u(k)..self.tvar_u(k) + TU);
            for v in vars {
                pat.push(r.tr + 2 * a, v);
                pat.push(r.tr + 2 * a + 1, v);
                a += 1;
            }
        }
        let grf_scale = self.ps.grf_max.max(0.1);
        let (mu, f) = (self.ps.mu, F_SCALE);
        for k in 0..n {
            for leg in 0..N_LEGS {
                let c = self.tvar_u(k) + 3 * leg;
                fixed.push((pat.push(r.fz + N_LEGS * k + leg, c + 2), 1.0 / grf_scale));
                let row = r.fric + 3 * (N_LEGS * k + leg);
                fixed.push((pat.push(row, c + 2), -mu / f));
                fixed.push((pat.push(row + 1, c), -1.0 / f));
                fixed.push((pat.push(row + 2, c + 1), -1.0 / f));
            }
        }
        for k in 0..n {
            for i in 0..3 {
                fixed.push((pat.push(r.thrust + 4 * k + 1 + i, self.tvar_u(k) + 12 + i), -1.0 / f));
            }
        }
        // joint torques: ±(T Rᵀ δf)_j / τ_max ≤ (τ_max ∓ τ̄_j) / τ_max
        let slot_tq = pat.len();
        if self.torque_rows() > 0 {
            for k in 0..n {
                for leg in 0..N_LEGS {
                    let c = self.tvar_u(k) + 3 * leg;
                    for row in 0..6 {
                        for i in 0..3 {
                            pat.push(r.tq + 6 * (N_LEGS * k + leg) + row, c + i);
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
                    pat.push(r.reach + N_LEGS * (k - 1) + leg, tvar_x(k) + j);
                }
            }
        }
        let nvar = TZ * n + 2 * self.nc;
        let mut cones =
            vec![SupportedConeT::ZeroConeT(r.nu), SupportedConeT::NonnegativeConeT(r.fric - r.nu)];
        cones.extend((0..N_LEGS * n).map(|_| SupportedConeT::SecondOrderConeT(3)));
        cones.extend((0..n).map(|_| SupportedConeT::SecondOrderConeT(4)));
        let opts = QpOptions {
            max_iter: self.scp.qp_max_iter,
            tol: self.scp.qp_tol,
            refinement: self.scp.qp_refinement,
        };
        self.qp = QpData::new(nvar, r.m, &pat, TZ * n, cones, opts);
        for s in one {
            self.qp.a_slot[s] = 1.0;
        }
        for s in nu_minus {
            self.qp.a_slot[s] = -1.0;
        }
        for (s, v) in fixed {
            self.qp.a_slot[s] = v;
        }
        let ws = self.ws();
        ws.slot_def = slot_def;
        ws.slot_term = slot_term;
        ws.slot_tr = slot_tr;
        ws.slot_reach = slot_reach;
        ws.slot_tq = slot_tq;
        ws.built = true;
        self.structures_built += 1;
        true
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::settings::MpcSettings;
    use clarabel::algebra::CscMatrix;
    use clarabel::qdldl::{QDLDLFactorisation, QDLDLSettingsBuilder};

    /// The MPC defaults with the full transcription (the one with per-pattern structures).
    pub(crate) fn full_mpc() -> MpcSettings {
        let mut s = MpcSettings::default();
        s.problem.formulation = crate::Formulation::Full;
        s
    }

    /// `(nnz(L), Σ_j nnz(L_j)²)` of QDLDL's AMD-ordered factor of the KKT pattern
    /// `[I Aᵀ; A −I]` of the active structure (the flop count of the numeric factorisation up to
    /// a constant; Clarabel factors this pattern once per interior-point iteration).
    pub(crate) fn factor_cost(p: &Problem) -> (usize, usize) {
        let (n, m) = (p.qp.n, p.qp.m);
        let (colptr, rowval) = p.qp.pattern();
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
        let model = hrom::Model::new(hrom::Params::husky(), 0.7).unwrap();
        let mut p = Problem::new(model, s.problem, s.scp).unwrap();
        p.set_force_flags(0.0);
        assert!(p.select_structure());
        let (l_trot, f_trot) = factor_cost(&p);
        p.force_ok.iter_mut().for_each(|f| *f = [true; N_LEGS]);
        assert!(p.select_structure());
        let (l_all, f_all) = factor_cost(&p);
        println!("nnz(L) {l_trot} vs {l_all}, flops {f_trot} vs {f_all}");
        assert!(l_trot < l_all && (f_trot as f64) < 0.9 * f_all as f64);
        // back to the trot flags: a cache hit, nothing built
        p.set_force_flags(0.0);
        assert!(!p.select_structure());
        assert_eq!(p.structures_built, 2);
    }

    /// A horizon with 32 intervals per period visits 32 contact patterns: all are kept, so the
    /// second period builds none (a cache smaller than the cycle would miss on every tick).
    #[test]
    fn long_pattern_cycles_fit_the_cache() {
        let mut s = full_mpc();
        s.problem.intervals_per_period = 32;
        s.problem.knots = 33;
        let model = hrom::Model::new(hrom::Params::husky(), 0.5).unwrap();
        let mut p = Problem::new(model, s.problem, s.scp).unwrap();
        let h = p.ps.h();
        for i in 0..32 {
            p.set_force_flags(i as f64 * h);
            p.select_structure();
        }
        let built = p.structures_built;
        for i in 32..96 {
            p.set_force_flags(i as f64 * h);
            assert!(!p.select_structure(), "tick {i} built a structure");
        }
        assert_eq!(p.structures_built, built);
    }

    /// An MPC prebuilds one gait period of structures; ticking through two periods at the closed
    /// loop's 50 Hz builds none (trot and crawl).
    #[test]
    fn mpc_ticks_build_no_structures() {
        use hrom::layout::standing_state;
        let pr = hrom::Params::husky();
        for gait in [crate::GaitSchedule::trot(), crate::GaitSchedule::crawl()] {
            let model = hrom::Model::new(pr, 0.5).unwrap();
            let mut s = full_mpc();
            s.problem.gait = gait;
            let mut mpc = crate::Mpc::new(model, s).unwrap();
            let pre = mpc.structures_built();
            assert!(pre >= 2);
            let x =
                standing_state(&nalgebra::Vector3::new(0.0, 0.0, pr.nominal_leg_length), pr.nominal_height());
            let p = mpc.problem_mut();
            let ticks = (2.0 * gait.period / 0.02) as usize;
            for i in 0..ticks {
                p.set_horizon(0.02 * i as f64, &x).unwrap();
                assert!(!p.last_structure_built, "tick {i} built a structure");
            }
            assert_eq!(p.structures_built, pre);
            println!("period {} s: {pre} structures", gait.period);
        }
    }
}
