//! The paper's transcription: HROM's full state (legs included, 36 tangent entries and 27 inputs
//! per knot) — nonlinear merit, linearisation into the QP's values, the step read back, and the
//! second-order correction. The QP's rows are listed in [`crate::problem`]; the torso-only
//! transcription is [`crate::condensed`].
#![allow(non_snake_case)]

use crate::masks::{input_active, write_masked};
use crate::problem::{box_scale, read_virtual_control, var_x, BoxKind, Merit, Problem, NZ};
use crate::qp::QpResult;
use crate::transcription::{right_tangent, tangent_error, KnotData, NT};
use hrom::kinematics::{foot_position, foot_position_jacobian};
use hrom::layout;
use hrom::{State, NU, N_LEGS};

impl Problem {
    pub(crate) fn full_merit(&mut self, cand: bool) -> Merit {
        let (xs, us) = if cand { (&self.xc, &self.uc) } else { (&self.x, &self.u) };
        let n = self.n;
        for k in 0..n {
            self.model.f(&xs[k], &us[k], &mut self.fk[k]);
        }
        let mut m = Merit::default();
        let mut fc = State::zeros();
        let mut dproj = [0.0; NT];
        for k in 0..n - 1 {
            let h = self.hs[k];
            let (xm, um) = crate::transcription::midpoint(
                &xs[k],
                &xs[k + 1],
                &self.fk[k],
                &self.fk[k + 1],
                &us[k],
                &us[k + 1],
                h,
            );
            self.model.f(&xm, &um, &mut fc);
            let d = crate::transcription::defect(&xs[k], &xs[k + 1], &self.fk[k], &self.fk[k + 1], &fc, h);
            m.max_defect_full = m.max_defect_full.max(d.amax());
            let pr = crate::transcription::rotation_projection(&layout::rotation(&xs[k + 1]));
            crate::transcription::project_defect(&d, &pr, &mut dproj);
            m.max_defect = dproj.iter().fold(m.max_defect, |a, b| a.max(b.abs()));
            if cand {
                self.cand_d[k] = dproj;
            }
            m.violation += dproj.iter().map(|a| a.abs()).sum::<f64>();
        }
        let p = &self.model.params;
        for k in 1..n {
            for leg in 0..N_LEGS {
                let e = self.target[k][leg] - foot_position(p, &xs[k], leg);
                if cand {
                    self.cand_e[k][leg] = e;
                }
                m.max_foot_error = m.max_foot_error.max(e.amax());
                m.violation += e.abs().sum();
            }
        }
        if self.ps.terminal_velocity {
            let e = layout::velocity(&self.xref[n - 1]) - layout::velocity(&xs[n - 1]);
            if cand {
                self.cand_term = e;
            }
            m.add_terminal(&e);
        }
        let mut e = [0.0; NT];
        for k in 0..n {
            tangent_error(&xs[k], &self.xref[k], &mut e);
            let mut c = 0.0;
            for i in 0..NT {
                c += self.qdiag[i] * e[i] * e[i];
            }
            for i in 0..NU {
                c += self.rdiag[i] * us[k][i] * us[k][i];
            }
            m.cost += self.w[k] * c;
        }
        m
    }

    pub(crate) fn full_linearise(&mut self, r: f64) {
        debug_assert!(!self.active_key.is_empty(), "linearise before set_horizon: no QP structure");
        let n = self.n;
        let rows = self.rows();
        for k in 0..n {
            self.knots[k].eval(&self.model, &self.x[k], &self.u[k]);
        }
        for k in 0..n - 1 {
            let (a, b) = self.knots.split_at(k + 1);
            self.ints[k].eval(
                &self.model,
                KnotData { x: &self.x[k], u: &self.u[k], lin: &a[k] },
                KnotData { x: &self.x[k + 1], u: &self.u[k + 1], lin: &b[0] },
                self.hs[k],
            );
        }
        let p = self.model.params;
        // ---- A values: defects
        for k in 0..n - 1 {
            let il = &self.ints[k];
            let mk = &self.int_masks[k];
            let mut s = self.slots.def[k];
            let a = &mut self.qp.a_slot;
            write_masked(&mk.x0, &il.Gx0, a, &mut s);
            write_masked(&mk.u0, &il.Gu0, a, &mut s);
            write_masked(&mk.x1, &il.Gx1, a, &mut s);
            write_masked(&mk.u1, &il.Gu1, a, &mut s);
            for _ in 0..NT {
                a[s] = 1.0;
                s += 1;
            }
            for _ in 0..NT {
                a[s] = -1.0;
                s += 1;
            }
            for i in 0..NT {
                self.qp.b[rows.def + NT * k + i] = -il.d[i];
            }
        }
        // ---- feet
        for k in 1..n {
            let e = &self.knots[k].E;
            for leg in 0..N_LEGS {
                foot_position_jacobian(&p, &self.x[k], leg, &mut self.jfull);
                let jf = &mut self.jf[k * N_LEGS + leg];
                right_tangent(&self.jfull, e, jf);
                let mut s = self.slots.feet[(k - 1) * N_LEGS + leg];
                let a = &mut self.qp.a_slot;
                for &(i, j) in &self.feet_masks[leg] {
                    a[s] = jf[(i, j)];
                    s += 1;
                }
                for _ in 0..3 {
                    a[s] = 1.0;
                    s += 1;
                }
                for _ in 0..3 {
                    a[s] = -1.0;
                    s += 1;
                }
                let err = self.target[k][leg] - foot_position(&p, &self.x[k], leg);
                for i in 0..3 {
                    self.qp.b[rows.feet + 12 * (k - 1) + 3 * leg + i] = err[i];
                }
            }
        }
        // ---- terminal body velocity (coefficients 0 when disabled: ν is then 0)
        let on = self.ps.terminal_velocity;
        let ev = layout::velocity(&self.xref[n - 1]) - layout::velocity(&self.x[n - 1]);
        for i in 0..3 {
            let s = self.slots.term + 3 * i;
            self.qp.a_slot[s] = if on { 1.0 } else { 0.0 };
            self.qp.a_slot[s + 1] = 1.0;
            self.qp.a_slot[s + 2] = -1.0;
            self.qp.b[rows.term + i] = if on { ev[i] } else { 0.0 };
        }
        // ---- initial state
        let mut e0 = [0.0; NT];
        tangent_error(&self.x0, &self.x[0], &mut e0);
        self.qp.b[rows.init..rows.init + NT].copy_from_slice(&e0);
        // ---- ν rows: b = 0
        for i in 0..2 * self.nc {
            self.qp.b[rows.nu + i] = 0.0;
        }
        // ---- trust region
        // rows scaled to `±δ/(r σ) ≤ 1`
        for (a, &(_, sg)) in self.tr_vars.iter().enumerate() {
            let inv = 1.0 / (r * sg);
            self.qp.a_slot[self.slots.tr + 2 * a] = inv;
            self.qp.a_slot[self.slots.tr + 2 * a + 1] = -inv;
            self.qp.b[rows.tr + 2 * a] = 1.0;
            self.qp.b[rows.tr + 2 * a + 1] = 1.0;
        }
        // ---- boxes
        let mut e = [0.0; NT];
        for (a, br) in self.box_rows.iter().enumerate() {
            let (cur, bound) = match br.kind {
                BoxKind::State(k, i, bd) => {
                    let xi = self.x[k][crate::transcription::full_index(i)];
                    (xi, bd)
                }
                BoxKind::Input(k, i, bd) => (self.u[k][i], bd),
            };
            // sign·δ ≤ sign·(bound − cur)
            self.qp.b[rows.boxes + a] = br.sign * (bound - cur) / box_scale(br);
        }
        // ---- friction and thrust cones
        self.write_cone_rhs(rows.fric, rows.thrust);
        // ---- linear cost
        let lam = self.ps.weights.virtual_control;
        for k in 0..n {
            tangent_error(&self.x[k], &self.xref[k], &mut e);
            for i in 0..NT {
                self.qp.q[var_x(k) + i] = 2.0 * self.w[k] * self.qdiag[i] * e[i];
            }
            let base = self.var_u(k);
            for i in 0..NU {
                self.qp.q[base + i] = 2.0 * self.w[k] * self.rdiag[i] * self.u[k][i];
            }
        }
        for j in 0..2 * self.nc {
            self.qp.q[NZ * n + j] = lam;
        }
    }

    pub(crate) fn full_solve_qp(&mut self) -> (QpResult, f64, f64) {
        let res = self.qp.solve();
        let n = self.n;
        let sol = self.qp.x();
        if sol.len() != self.qp.n || sol.iter().any(|v| !v.is_finite()) {
            return (res, f64::INFINITY, 0.0);
        }
        let thrust_on = self.ps.thrust_max > 0.0;
        let mut pred = 0.0;
        let mut step: f64 = 0.0;
        let mut e = [0.0; NT];
        for k in 0..n {
            let dx = &sol[var_x(k)..var_x(k) + NT];
            let base = NT * n + NU * k;
            let mut du = [0.0; NU];
            du.copy_from_slice(&sol[base..base + NU]);
            for (j, d) in du.iter_mut().enumerate() {
                if !input_active(j, &self.force_ok[k], thrust_on) {
                    *d = -self.u[k][j];
                }
            }
            self.xc[k] = if k == 0 { self.x0 } else { crate::transcription::retract(&self.x[k], dx) };
            let mut uc = self.u[k];
            for i in 0..NU {
                uc[i] += du[i];
                step = step.max((du[i] / self.sigma[NT + i]).abs());
            }
            self.clean_input(k, &mut uc);
            self.uc[k] = uc;
            tangent_error(&self.x[k], &self.xref[k], &mut e);
            let mut c = 0.0;
            for i in 0..NT {
                let d = if k == 0 { 0.0 } else { dx[i] };
                if k > 0 {
                    step = step.max((d / self.sigma[i]).abs());
                }
                c += self.qdiag[i] * (e[i] + d) * (e[i] + d);
            }
            for i in 0..NU {
                c += self.rdiag[i] * uc[i] * uc[i];
            }
            pred += self.w[k] * c;
        }
        let l1;
        (self.nu_max, l1) = read_virtual_control(&sol[NZ * n..], &mut self.nu_sol);
        pred += self.ps.weights.virtual_control * l1;
        (res, pred, step)
    }

    pub(crate) fn full_second_order_correction(&mut self) {
        let n = self.n;
        let rows = self.rows();
        for k in 0..n - 1 {
            for i in 0..NT {
                let r = rows.def + NT * k + i;
                self.qp.b[r] -= self.nu_sol[NT * k + i] + self.cand_d[k][i];
            }
        }
        for k in 1..n {
            for leg in 0..N_LEGS {
                for i in 0..3 {
                    let j = NT * (n - 1) + 12 * (k - 1) + 3 * leg + i;
                    let r = rows.feet + 12 * (k - 1) + 3 * leg + i;
                    self.qp.b[r] += self.cand_e[k][leg][i] - self.nu_sol[j];
                }
            }
        }
        if self.ps.terminal_velocity {
            for i in 0..3 {
                let j = (NT + 12) * (n - 1) + i;
                self.qp.b[rows.term + i] += self.cand_term[i] - self.nu_sol[j];
            }
        }
    }
}
