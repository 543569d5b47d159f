//! The Hermite–Simpson defect of HROM (paper Eq. 13–14) and its Jacobians in tangent coordinates
//! on SO(3): the maths both transcriptions build on.
//!
//! ## Rotation scheme
//! The QP never sees `vec(R)`. Its state variables are tangent perturbations
//! `δx = [δq_L (12), δq̇_L (12), δθ (3), δp_b (3), δω (3), δṗ_b (3)]` (`NT = 36`) about the current
//! iterate `x̄`, retracted by `R = R̄ exp([δθ]×)` ([`retract`]), so every iterate is exactly on
//! SO(3) and the QP is 6 variables per knot smaller. The defect itself is the paper's, computed in
//! the full 42-dimensional `vec(R)` space:
//! `D_k = x_k+1 − x_k − h (f_k + 4 f_c + f_k+1)/6` with `x_c = (x_k + x_k+1)/2 + h (f_k − f_k+1)/8`,
//! `u_c = (u_k + u_k+1)/2`, `f_c = f_ROM(x_c, u_c)` (equivalent to `f_c − ẋ_c = 0`, Eq. 14).
//! Its 9 rotation rows are projected on the tangent space at `R̄_k+1`,
//! `d_θ = vee(skew(R̄_k+1ᵀ D_R))` (3 rows), which is exactly the rotation error the QP can correct;
//! the normal part (6 rows) is the Hermite–Simpson drift off SO(3) (it vanishes for constant ω,
//! because HS is the (2,2) Padé approximant of exp) and is reported in `max_defect`, not
//! constrained. Jacobians follow by the chain rule from hrom's analytic `∂f/∂x`, `∂f/∂u`.
#![allow(non_snake_case)]

use hrom::layout::{P_B, R as R_OFF};
use hrom::so3::{exp, log, skew};
use hrom::{Dfdu, Dfdx, Input, Model, State, NU, NX};
use nalgebra::{Matrix3, SMatrix, Vector3};

/// Tangent state dimension: 12 + 12 + 3 + 3 + 3 + 3.
pub const NT: usize = 36;
/// Tangent offset of δq_L.
pub const T_Q: usize = 0;
/// Tangent offset of δq̇_L.
pub const T_QD: usize = 12;
/// Tangent offset of δθ (body-frame rotation perturbation).
pub const T_TH: usize = 24;
/// Tangent offset of δp_b.
pub const T_P: usize = 27;
/// Tangent offset of δω.
pub const T_W: usize = 30;
/// Tangent offset of δṗ_b.
pub const T_V: usize = 33;

/// Tangent-state block `NT×NT`.
pub type Mtt = SMatrix<f64, NT, NT>;
/// Tangent-state × input block `NT×NU`.
pub type Mtu = SMatrix<f64, NT, NU>;
/// Full-state × tangent block `NX×NT`.
pub type Mxt = SMatrix<f64, NX, NT>;
/// Full-state × input block `NX×NU`.
pub type Mxu = SMatrix<f64, NX, NU>;

/// `x ⊕ δx`: vector parts add, `R ← R exp([δθ]×)`.
pub fn retract(x: &State, dx: &[f64]) -> State {
    let mut y = *x;
    for i in 0..24 {
        y[i] += dx[i];
    }
    for i in 0..9 {
        // p_b, ω, ṗ_b: full offsets 33..42 ← tangent 27..36.
        y[P_B + i] += dx[T_P + i];
    }
    let th = Vector3::new(dx[T_TH], dx[T_TH + 1], dx[T_TH + 2]);
    let r = hrom::layout::rotation(x) * exp(&th);
    hrom::layout::set_rotation(&mut y, &r);
    y
}

/// Tangent difference `x ⊖ x_ref` (vector parts subtract, rotation `log(R_refᵀ R)`).
pub fn tangent_error(x: &State, x_ref: &State, out: &mut [f64; NT]) {
    for i in 0..24 {
        out[i] = x[i] - x_ref[i];
    }
    for i in 0..9 {
        out[T_P + i] = x[P_B + i] - x_ref[P_B + i];
    }
    let r = hrom::layout::rotation(x_ref).transpose() * hrom::layout::rotation(x);
    let th = log(&r);
    out[T_TH..T_TH + 3].copy_from_slice(th.as_slice());
}

/// Full-state index of tangent index `i` for the non-rotation entries.
#[inline]
pub fn full_index(i: usize) -> usize {
    if i < T_TH {
        i
    } else {
        i + 6
    }
}

/// `∂vec(R exp([δθ]×))/∂δθ` at δθ = 0: column j is `vec(R [e_j]×)`, 9×3.
pub fn rotation_basis(r: &Matrix3<f64>) -> SMatrix<f64, 9, 3> {
    let mut e = SMatrix::<f64, 9, 3>::zeros();
    for j in 0..3 {
        let mut ej = Vector3::zeros();
        ej[j] = 1.0;
        let m = r * skew(&ej);
        // vec: columns stacked.
        for c in 0..3 {
            for row in 0..3 {
                e[(3 * c + row, j)] = m[(row, c)];
            }
        }
    }
    e
}

/// Linear map `D_R (9, vec) ↦ vee(skew(Rᵀ D_R))`, 3×9.
pub fn rotation_projection(r: &Matrix3<f64>) -> SMatrix<f64, 3, 9> {
    let mut p = SMatrix::<f64, 3, 9>::zeros();
    for a in 0..9 {
        let mut d = Matrix3::zeros();
        d[(a % 3, a / 3)] = 1.0;
        let m = r.transpose() * d;
        p[(0, a)] = 0.5 * (m[(2, 1)] - m[(1, 2)]);
        p[(1, a)] = 0.5 * (m[(0, 2)] - m[(2, 0)]);
        p[(2, a)] = 0.5 * (m[(1, 0)] - m[(0, 1)]);
    }
    p
}

/// `out = M E` where `E` (NX×NT) is the tangent map at `R`: copies the vector columns and
/// combines the 9 rotation columns with [`rotation_basis`].
pub fn right_tangent<const ROWS: usize>(
    m: &SMatrix<f64, ROWS, NX>,
    e: &SMatrix<f64, 9, 3>,
    out: &mut SMatrix<f64, ROWS, NT>,
) {
    for i in 0..NT {
        if (T_TH..T_TH + 3).contains(&i) {
            continue;
        }
        out.set_column(i, &m.column(full_index(i)));
    }
    for j in 0..3 {
        for r in 0..ROWS {
            let mut s = 0.0;
            for a in 0..9 {
                s += m[(r, R_OFF + a)] * e[(a, j)];
            }
            out[(r, T_TH + j)] = s;
        }
    }
}

/// `out = A X` for a sparse-in-practice `A` (NX×NX): skips the zero entries of `A`.
fn sparse_mul<const C: usize>(a: &Dfdx, x: &SMatrix<f64, NX, C>, out: &mut SMatrix<f64, NX, C>) {
    out.fill(0.0);
    for j in 0..NX {
        for i in 0..NX {
            let v = a[(i, j)];
            if v != 0.0 {
                for c in 0..C {
                    out[(i, c)] += v * x[(j, c)];
                }
            }
        }
    }
}

/// Project full 42-row block onto the 36 defect rows (`P` on the rotation rows).
fn project_rows<const C: usize>(
    m: &SMatrix<f64, NX, C>,
    p: &SMatrix<f64, 3, 9>,
    out: &mut SMatrix<f64, NT, C>,
) {
    for c in 0..C {
        for i in 0..NT {
            if (T_TH..T_TH + 3).contains(&i) {
                continue;
            }
            out[(i, c)] = m[(full_index(i), c)];
        }
        for r in 0..3 {
            let mut s = 0.0;
            for a in 0..9 {
                s += p[(r, a)] * m[(R_OFF + a, c)];
            }
            out[(T_TH + r, c)] = s;
        }
    }
}

/// Projected 36-dimensional defect from the full 42-dimensional one.
pub fn project_defect(d: &State, p: &SMatrix<f64, 3, 9>, out: &mut [f64]) {
    for i in 0..NT {
        if (T_TH..T_TH + 3).contains(&i) {
            continue;
        }
        out[i] = d[full_index(i)];
    }
    for r in 0..3 {
        let mut s = 0.0;
        for a in 0..9 {
            s += p[(r, a)] * d[R_OFF + a];
        }
        out[T_TH + r] = s;
    }
}

/// Model evaluation at a knot: `f_k`, `A_k = ∂f/∂x`, `B_k = ∂f/∂u`, tangent maps.
#[derive(Clone)]
pub struct KnotLin {
    /// `f_k = f_ROM(x_k, u_k)`.
    pub f: State,
    /// `∂f/∂x` at the knot, NX×NX.
    pub A: Dfdx,
    /// `∂f/∂u` at the knot, NX×NU.
    pub B: Dfdu,
    /// `A_k E_k`, NX×NT.
    pub AE: Mxt,
    /// Tangent basis of `vec(R_k)`, 9×3.
    pub E: SMatrix<f64, 9, 3>,
}

impl KnotLin {
    /// Zero-initialised buffers.
    pub fn zeros() -> Self {
        Self { f: State::zeros(), A: Dfdx::zeros(), B: Dfdu::zeros(), AE: Mxt::zeros(), E: SMatrix::zeros() }
    }

    /// Evaluates `f`, the Jacobians and the tangent maps at `(x, u)`.
    pub fn eval(&mut self, m: &Model, x: &State, u: &Input) {
        m.f(x, u, &mut self.f);
        m.jacobians(x, u, &mut self.A, &mut self.B);
        self.E = rotation_basis(&hrom::layout::rotation(x));
        right_tangent(&self.A, &self.E, &mut self.AE);
    }
}

/// One knot as seen by an interval: state, input and their model evaluation.
#[derive(Clone, Copy)]
pub struct KnotData<'a> {
    /// Knot state.
    pub x: &'a State,
    /// Knot input.
    pub u: &'a Input,
    /// `f`, Jacobians and tangent maps at the knot.
    pub lin: &'a KnotLin,
}

/// Linearised defect of one interval in tangent coordinates, all blocks NT rows.
#[derive(Clone)]
pub struct IntervalLin {
    /// Projected nonlinear defect at the iterate (36).
    pub d: [f64; NT],
    /// Full 42-entry nonlinear defect (paper form, for reporting).
    pub d_full: State,
    /// `∂d/∂δx_k`.
    pub Gx0: Mtt,
    /// `∂d/∂δu_k`.
    pub Gu0: Mtu,
    /// `∂d/∂δx_k+1`.
    pub Gx1: Mtt,
    /// `∂d/∂δu_k+1`.
    pub Gu1: Mtu,
    // scratch
    fc: State,
    Ac: Dfdx,
    Bc: Dfdu,
    t_xt: Mxt,
    t_xt2: Mxt,
    t_xu: Mxu,
}

/// Midpoint of interval: `x_c`, `u_c` (Eq. 13).
pub fn midpoint(
    x0: &State,
    x1: &State,
    f0: &State,
    f1: &State,
    u0: &Input,
    u1: &Input,
    h: f64,
) -> (State, Input) {
    let xc = (x0 + x1) * 0.5 + (f0 - f1) * (h / 8.0);
    let uc = (u0 + u1) * 0.5;
    (xc, uc)
}

/// Full nonlinear defect `x_k+1 − x_k − h (f_k + 4 f_c + f_k+1)/6`.
pub fn defect(x0: &State, x1: &State, f0: &State, f1: &State, fc: &State, h: f64) -> State {
    x1 - x0 - (f0 + fc * 4.0 + f1) * (h / 6.0)
}

impl IntervalLin {
    /// Zero-initialised buffers.
    pub fn zeros() -> Self {
        Self {
            d: [0.0; NT],
            d_full: State::zeros(),
            Gx0: Mtt::zeros(),
            Gu0: Mtu::zeros(),
            Gx1: Mtt::zeros(),
            Gu1: Mtu::zeros(),
            fc: State::zeros(),
            Ac: Dfdx::zeros(),
            Bc: Dfdu::zeros(),
            t_xt: Mxt::zeros(),
            t_xt2: Mxt::zeros(),
            t_xu: Mxu::zeros(),
        }
    }

    /// Linearises the defect of interval `[k, k+1]` (step `h`) given both knots.
    pub fn eval(&mut self, m: &Model, a: KnotData<'_>, b: KnotData<'_>, h: f64) {
        let (x0, u0, k0) = (a.x, a.u, a.lin);
        let (x1, u1, k1) = (b.x, b.u, b.lin);
        let (xc, uc) = midpoint(x0, x1, &k0.f, &k1.f, u0, u1, h);
        m.f(&xc, &uc, &mut self.fc);
        m.jacobians(&xc, &uc, &mut self.Ac, &mut self.Bc);
        self.d_full = defect(x0, x1, &k0.f, &k1.f, &self.fc, h);
        let P = rotation_projection(&hrom::layout::rotation(x1));
        project_defect(&self.d_full, &P, &mut self.d);
        let h6 = h / 6.0;
        // ---- ∂D/∂x_k E_k = −E_k − h/6 (A_k E_k + 2 A_c E_k + h/2 A_c A_k E_k)
        // t_xt = E_k as NX×NT
        let mut ek = Mxt::zeros();
        tangent_identity(&k0.E, &mut ek);
        sparse_mul(&self.Ac, &ek, &mut self.t_xt); // A_c E_k
        sparse_mul(&self.Ac, &k0.AE, &mut self.t_xt2); // A_c A_k E_k
        let full0 = -ek - (k0.AE + self.t_xt * 2.0 + self.t_xt2 * (h * 0.5)) * h6;
        project_rows(&full0, &P, &mut self.Gx0);
        // ---- ∂D/∂x_k+1 E_k+1 = E_k+1 − h/6 (A_k+1 E + 2 A_c E − h/2 A_c A_k+1 E)
        let mut e1 = Mxt::zeros();
        tangent_identity(&k1.E, &mut e1);
        sparse_mul(&self.Ac, &e1, &mut self.t_xt);
        sparse_mul(&self.Ac, &k1.AE, &mut self.t_xt2);
        let full1 = e1 - (k1.AE + self.t_xt * 2.0 - self.t_xt2 * (h * 0.5)) * h6;
        project_rows(&full1, &P, &mut self.Gx1);
        // The projection itself turns with R_k+1 = R̄ exp([δθ]×): Rᵀ ≈ (I − [δθ]×) R̄ᵀ, which adds
        // −vee(skew([e_j]× R̄ᵀ D_R)) to column δθ_j (first order in the defect).
        let mut dr = Matrix3::zeros();
        for a in 0..9 {
            dr[(a % 3, a / 3)] = self.d_full[R_OFF + a];
        }
        let mrt = hrom::layout::rotation(x1).transpose() * dr;
        for j in 0..3 {
            let mut ej = Vector3::zeros();
            ej[j] = 1.0;
            let c = skew(&ej) * mrt;
            self.Gx1[(T_TH, T_TH + j)] -= 0.5 * (c[(2, 1)] - c[(1, 2)]);
            self.Gx1[(T_TH + 1, T_TH + j)] -= 0.5 * (c[(0, 2)] - c[(2, 0)]);
            self.Gx1[(T_TH + 2, T_TH + j)] -= 0.5 * (c[(1, 0)] - c[(0, 1)]);
        }
        // ---- ∂D/∂u_k = −h/6 (B_k + h/2 A_c B_k + 2 B_c)
        sparse_mul(&self.Ac, &k0.B, &mut self.t_xu);
        let fu0 = -(k0.B + self.t_xu * (h * 0.5) + self.Bc * 2.0) * h6;
        project_rows(&fu0, &P, &mut self.Gu0);
        sparse_mul(&self.Ac, &k1.B, &mut self.t_xu);
        let fu1 = -(k1.B - self.t_xu * (h * 0.5) + self.Bc * 2.0) * h6;
        project_rows(&fu1, &P, &mut self.Gu1);
    }
}

/// The tangent map `E` as an NX×NT matrix (identity on vector parts).
pub fn tangent_identity(e: &SMatrix<f64, 9, 3>, out: &mut Mxt) {
    out.fill(0.0);
    for i in 0..NT {
        if !(T_TH..T_TH + 3).contains(&i) {
            out[(full_index(i), i)] = 1.0;
        }
    }
    for a in 0..9 {
        for j in 0..3 {
            out[(R_OFF + a, T_TH + j)] = e[(a, j)];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use hrom::Params;

    fn rand_state(seed: &mut u64) -> (State, Input) {
        let mut r = || {
            *seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            ((*seed >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
        };
        let mut x = State::zeros();
        for leg in 0..4 {
            hrom::layout::set_leg_q(&mut x, leg, &Vector3::new(0.3 * r(), 0.2 * r(), 0.28 + 0.03 * r()));
            hrom::layout::set_leg_qd(&mut x, leg, &Vector3::new(r(), r(), 0.2 * r()));
        }
        let rot = exp(&Vector3::new(0.3 * r(), 0.3 * r(), 0.3 * r()));
        hrom::layout::set_rotation(&mut x, &rot);
        hrom::layout::set_position(&mut x, &Vector3::new(r(), r(), 0.25 + 0.02 * r()));
        hrom::layout::set_omega(&mut x, &Vector3::new(r(), r(), r()));
        hrom::layout::set_velocity(&mut x, &Vector3::new(r(), r(), r()));
        let mut u = Input::zeros();
        for i in 0..NU {
            u[i] = 10.0 * r();
        }
        (x, u)
    }

    /// Linearised defect vs. central finite differences through the retraction.
    #[test]
    fn defect_jacobians_match_finite_differences() {
        let m = Model::new(Params::husky(), 0.5).unwrap();
        let mut seed = 7;
        let (x0, u0) = rand_state(&mut seed);
        let (x1, u1) = rand_state(&mut seed);
        let h = 0.04;
        let eval_d = |x0: &State, u0: &Input, x1: &State, u1: &Input, _p: &SMatrix<f64, 3, 9>| {
            let p = &rotation_projection(&hrom::layout::rotation(x1));
            let mut f0 = State::zeros();
            let mut f1 = State::zeros();
            let mut fc = State::zeros();
            m.f(x0, u0, &mut f0);
            m.f(x1, u1, &mut f1);
            let (xc, uc) = midpoint(x0, x1, &f0, &f1, u0, u1, h);
            m.f(&xc, &uc, &mut fc);
            let d = defect(x0, x1, &f0, &f1, &fc, h);
            let mut out = [0.0; NT];
            project_defect(&d, p, &mut out);
            out
        };
        let mut k0 = KnotLin::zeros();
        let mut k1 = KnotLin::zeros();
        k0.eval(&m, &x0, &u0);
        k1.eval(&m, &x1, &u1);
        let mut il = IntervalLin::zeros();
        il.eval(&m, KnotData { x: &x0, u: &u0, lin: &k0 }, KnotData { x: &x1, u: &u1, lin: &k1 }, h);
        let p = rotation_projection(&hrom::layout::rotation(&x1));
        let eps = 1e-6;
        let mut worst: f64 = 0.0;
        for j in 0..NT {
            let mut dp = [0.0; NT];
            dp[j] = eps;
            let mut dm = [0.0; NT];
            dm[j] = -eps;
            for side in 0..2 {
                let (a, b) = if side == 0 {
                    (
                        eval_d(&retract(&x0, &dp), &u0, &x1, &u1, &p),
                        eval_d(&retract(&x0, &dm), &u0, &x1, &u1, &p),
                    )
                } else {
                    (
                        eval_d(&x0, &u0, &retract(&x1, &dp), &u1, &p),
                        eval_d(&x0, &u0, &retract(&x1, &dm), &u1, &p),
                    )
                };
                for i in 0..NT {
                    let fd = (a[i] - b[i]) / (2.0 * eps);
                    let an = if side == 0 { il.Gx0[(i, j)] } else { il.Gx1[(i, j)] };
                    worst = worst.max((fd - an).abs() / (1.0 + an.abs()));
                }
            }
        }
        for j in 0..NU {
            let mut up = u0;
            up[j] += eps;
            let mut um = u0;
            um[j] -= eps;
            let a = eval_d(&x0, &up, &x1, &u1, &p);
            let b = eval_d(&x0, &um, &x1, &u1, &p);
            for i in 0..NT {
                let fd = (a[i] - b[i]) / (2.0 * eps);
                worst = worst.max((fd - il.Gu0[(i, j)]).abs() / (1.0 + il.Gu0[(i, j)].abs()));
            }
            let mut up = u1;
            up[j] += eps;
            let mut um = u1;
            um[j] -= eps;
            let a = eval_d(&x0, &u0, &x1, &up, &p);
            let b = eval_d(&x0, &u0, &x1, &um, &p);
            for i in 0..NT {
                let fd = (a[i] - b[i]) / (2.0 * eps);
                worst = worst.max((fd - il.Gu1[(i, j)]).abs() / (1.0 + il.Gu1[(i, j)].abs()));
            }
        }
        assert!(worst < 1e-6, "worst relative FD mismatch {worst}");
    }
}
