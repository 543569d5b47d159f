//! The torso model — HROM with its massless legs condensed out — and its Hermite–Simpson defect
//! with the Jacobians of the torso transcription.
//!
//! HROM's legs are massless, and the transcription prescribes every foot at every knot (stance
//! feet at their touchdown point, swing feet on the swing reference; swing feet carry no force).
//! The leg coordinates are therefore fixed by the torso pose and the foot targets — inverse
//! kinematics — and enter the torso dynamics only through the moment arms of the stance forces.
//! Written with the contact points `c_i` (S frame) instead of the leg coordinates, Eq. 2–6 become
//! ```text
//! Ṙ = R [ω]×,   ṗ_b = ṗ_b,
//! J ω̇ = −ω × Jω + Rᵀ Σ_i (c_i − p_b) × u_g,i,
//! m p̈_b = m g_S + Σ_i u_g,i + u_T,
//! ```
//! identical to [`hrom::Model::f`] whenever the legs reach their targets
//! (`l_i = Rᵀ (c_i − p_b)`, test `matches_hrom_with_legs_on_their_targets`). The state is the last
//! 18 entries of HROM's `x` (`vec(R)`, `p_b`, `ω_b`, `ṗ_b`, same order), the input the last 15 of
//! `u` (`u_g`, `u_T`), the QP's tangent state the last 12 of the full tangent
//! (`δθ, δp_b, δω, δṗ_b`). The defect is the paper's Eq. 14 on these 18 entries, the rotation rows
//! projected on the tangent space of SO(3) exactly as in [`crate::transcription::hermite`].
//!
//! What the condensation drops: the joint boxes (only the leg length, as a linearised reach bound, is kept by
//! the QP, see [`crate::transcription::torso`]) and the leg-coordinate defects, which for massless
//! legs are kinematics, not dynamics.
#![allow(non_snake_case)]

use crate::transcription::hermite::{rotation_basis, rotation_projection};
use hrom::so3::skew;
use hrom::{Input, Model, State, N_LEGS};
use nalgebra::{Matrix3, SMatrix, SVector, Vector3};

/// Torso state entries: `vec(R)` (9), `p_b` (3), `ω_b` (3), `ṗ_b` (3).
pub const TX: usize = 18;
/// Torso tangent entries: `δθ, δp_b, δω, δṗ_b`.
pub const TT: usize = 12;
/// Torso input entries: `u_g` (12, S frame, N), `u_T` (3, S frame, N).
pub const TU: usize = 15;
/// Offset of the torso state in HROM's `x`.
pub const X_OFF: usize = hrom::layout::R;
/// Offset of the torso input in HROM's `u`.
pub const U_OFF: usize = hrom::layout::U_G;
/// Offset of the torso tangent in the full tangent state.
pub const T_OFF: usize = crate::transcription::hermite::T_TH;

const R0: usize = 0;
const P: usize = 9;
const W: usize = 12;
const V: usize = 15;

/// Torso state (18).
pub type TState = SVector<f64, TX>;
/// Torso input (15).
pub type TInput = SVector<f64, TU>;
/// `∂f/∂x`, 18×18.
pub type TA = SMatrix<f64, TX, TX>;
/// `∂f/∂u`, 18×15.
pub type TB = SMatrix<f64, TX, TU>;
/// Full × tangent, 18×12.
pub type TE = SMatrix<f64, TX, TT>;

/// The torso part of a HROM state.
pub fn torso_state(x: &State) -> TState {
    TState::from_fn(|i, _| x[X_OFF + i])
}

/// The torso part of a HROM input.
pub fn torso_input(u: &Input) -> TInput {
    TInput::from_fn(|i, _| u[U_OFF + i])
}

/// Torso dynamics on a slope: mass, inertia and gravity of a [`Model`].
#[derive(Debug, Clone, Copy)]
pub struct TorsoModel {
    mass: f64,
    inertia: Vector3<f64>,
    j_inv: Vector3<f64>,
    g_s: Vector3<f64>,
}

fn rot(x: &TState) -> Matrix3<f64> {
    Matrix3::from_column_slice(&x.as_slice()[R0..R0 + 9])
}

fn v3(x: &TState, i: usize) -> Vector3<f64> {
    Vector3::new(x[i], x[i + 1], x[i + 2])
}

fn grf(u: &TInput, leg: usize) -> Vector3<f64> {
    Vector3::new(u[3 * leg], u[3 * leg + 1], u[3 * leg + 2])
}

impl TorsoModel {
    /// The torso of `m`.
    pub fn new(m: &Model) -> Self {
        let p = &m.params;
        Self { mass: p.mass, inertia: p.inertia, j_inv: p.inertia.map(|v| 1.0 / v), g_s: m.gravity_s() }
    }

    /// `ẋ = f(x, u; c)` with contact points `c` (S, m).
    pub fn f(&self, x: &TState, u: &TInput, c: &[Vector3<f64>; N_LEGS], out: &mut TState) {
        let r = rot(x);
        let w = v3(x, W);
        let p = v3(x, P);
        let rdot = r * skew(&w);
        out.as_mut_slice()[R0..R0 + 9].copy_from_slice(rdot.as_slice());
        let mut a = Vector3::zeros();
        let mut force = self.g_s * self.mass + Vector3::new(u[12], u[13], u[14]);
        for (leg, ci) in c.iter().enumerate() {
            let f = grf(u, leg);
            a += (ci - p).cross(&f);
            force += f;
        }
        let tau = -w.cross(&self.inertia.component_mul(&w)) + r.transpose() * a;
        for i in 0..3 {
            out[P + i] = x[V + i];
            out[W + i] = tau[i] * self.j_inv[i];
            out[V + i] = force[i] / self.mass;
        }
    }

    /// Analytic `∂f/∂x` and `∂f/∂u` (both overwritten).
    pub fn jacobians(&self, x: &TState, u: &TInput, c: &[Vector3<f64>; N_LEGS], A: &mut TA, B: &mut TB) {
        A.fill(0.0);
        B.fill(0.0);
        let r = rot(x);
        let w = v3(x, W);
        let p = v3(x, P);
        let cols = [r.column(0).into_owned(), r.column(1).into_owned(), r.column(2).into_owned()];
        let I3 = Matrix3::<f64>::identity();
        // Ṙ columns: ċ_1 = ω3 c_2 − ω2 c_3; ċ_2 = −ω3 c_1 + ω1 c_3; ċ_3 = ω2 c_1 − ω1 c_2.
        let blocks = [(0, 1, w.z), (0, 2, -w.y), (1, 0, -w.z), (1, 2, w.x), (2, 0, w.y), (2, 1, -w.x)];
        for (i, j, s) in blocks {
            A.fixed_view_mut::<3, 3>(R0 + 3 * i, R0 + 3 * j).copy_from(&(I3 * s));
        }
        let z = Vector3::zeros();
        let dc_dw = [[z, -cols[2], cols[1]], [cols[2], z, -cols[0]], [-cols[1], cols[0], z]];
        for (j, cs) in dc_dw.iter().enumerate() {
            for (k, col) in cs.iter().enumerate() {
                A.fixed_view_mut::<3, 1>(R0 + 3 * j, W + k).copy_from(col);
            }
        }
        A.fixed_view_mut::<3, 3>(P, V).copy_from(&I3);
        let jinv = Matrix3::from_diagonal(&self.j_inv);
        let Jm = Matrix3::from_diagonal(&self.inertia);
        let dtau_dw = -skew(&w) * Jm + skew(&self.inertia.component_mul(&w));
        A.fixed_view_mut::<3, 3>(W, W).copy_from(&(jinv * dtau_dw));
        let mut a = Vector3::zeros();
        let mut sf = Matrix3::zeros();
        let rt = r.transpose();
        for (leg, ci) in c.iter().enumerate() {
            let f = grf(u, leg);
            a += (ci - p).cross(&f);
            // ∂((c − p) × f)/∂p = [f]×
            sf += skew(&f);
            B.fixed_view_mut::<3, 3>(W, 3 * leg).copy_from(&(jinv * rt * skew(&(ci - p))));
            B.fixed_view_mut::<3, 3>(V, 3 * leg).copy_from(&(I3 / self.mass));
        }
        B.fixed_view_mut::<3, 3>(V, 12).copy_from(&(I3 / self.mass));
        A.fixed_view_mut::<3, 3>(W, P).copy_from(&(jinv * rt * sf));
        // τ_m = c_m · a (c_m column m of R): ∂τ/∂c_j = e_j aᵀ
        for j in 0..3 {
            for k in 0..3 {
                A[(W + j, R0 + 3 * j + k)] = self.j_inv[j] * a[k];
            }
        }
    }
}

/// `E` (18×12): tangent map at `R` (rotation basis on `vec(R)`, identity on the vector parts).
fn tangent_map(x: &TState) -> TE {
    let mut e = TE::zeros();
    e.fixed_view_mut::<9, 3>(R0, 0).copy_from(&rotation_basis(&rot(x)));
    for i in 0..9 {
        e[(P + i, 3 + i)] = 1.0;
    }
    e
}

/// 18-row block → 12 defect rows (rotation rows projected with `Pr`).
fn project<const C: usize>(m: &SMatrix<f64, TX, C>, pr: &SMatrix<f64, 3, 9>) -> SMatrix<f64, TT, C> {
    let mut out = SMatrix::<f64, TT, C>::zeros();
    out.fixed_view_mut::<3, C>(0, 0).copy_from(&(pr * m.fixed_view::<9, C>(R0, 0)));
    out.fixed_view_mut::<9, C>(3, 0).copy_from(&m.fixed_view::<9, C>(P, 0));
    out
}

/// Model evaluation at a knot.
#[derive(Clone, Debug)]
pub struct TorsoKnot {
    /// `f_k`.
    pub f: TState,
    /// `∂f/∂x`.
    pub A: TA,
    /// `∂f/∂u`.
    pub B: TB,
    /// Tangent map `E_k`.
    pub E: TE,
    /// `A_k E_k`.
    pub AE: TE,
}

impl TorsoKnot {
    /// Zero buffers.
    pub fn zeros() -> Self {
        Self { f: TState::zeros(), A: TA::zeros(), B: TB::zeros(), E: TE::zeros(), AE: TE::zeros() }
    }

    /// Evaluates `f`, Jacobians and tangent maps at `(x, u)` with contacts `c`.
    pub fn eval(&mut self, m: &TorsoModel, x: &TState, u: &TInput, c: &[Vector3<f64>; N_LEGS]) {
        m.f(x, u, c, &mut self.f);
        m.jacobians(x, u, c, &mut self.A, &mut self.B);
        self.E = tangent_map(x);
        self.AE = self.A * self.E;
    }
}

/// Midpoint of an interval (Eq. 13).
pub fn midpoint(
    x0: &TState,
    x1: &TState,
    f0: &TState,
    f1: &TState,
    u0: &TInput,
    u1: &TInput,
    h: f64,
) -> (TState, TInput) {
    ((x0 + x1) * 0.5 + (f0 - f1) * (h / 8.0), (u0 + u1) * 0.5)
}

/// Projected defect (12) of the full 18-entry defect `D` at `R_k+1`.
pub fn project_defect(d: &TState, x1: &TState) -> [f64; TT] {
    let pr = rotation_projection(&rot(x1));
    let dr = pr * d.fixed_rows::<9>(R0);
    let mut out = [0.0; TT];
    out[..3].copy_from_slice(dr.as_slice());
    out[3..].copy_from_slice(&d.as_slice()[P..]);
    out
}

/// Contact points of an interval's midpoint: the mean of the knots' targets (equal for every
/// foot that carries force on the interval, so exact where it matters).
pub fn mid_contacts(c0: &[Vector3<f64>; N_LEGS], c1: &[Vector3<f64>; N_LEGS]) -> [Vector3<f64>; N_LEGS] {
    core::array::from_fn(|i| 0.5 * (c0[i] + c1[i]))
}

/// Nonlinear defect of one interval: full 18 entries (Eq. 14) and its 12-entry projection.
#[allow(clippy::too_many_arguments)]
pub fn interval_defect(
    m: &TorsoModel,
    x0: &TState,
    u0: &TInput,
    f0: &TState,
    x1: &TState,
    u1: &TInput,
    f1: &TState,
    cm: &[Vector3<f64>; N_LEGS],
    h: f64,
) -> (TState, [f64; TT]) {
    let (xc, uc) = midpoint(x0, x1, f0, f1, u0, u1, h);
    let mut fc = TState::zeros();
    m.f(&xc, &uc, cm, &mut fc);
    let d = x1 - x0 - (f0 + fc * 4.0 + f1) * (h / 6.0);
    let dp = project_defect(&d, x1);
    (d, dp)
}

/// Linearised defect of one interval in tangent coordinates.
#[derive(Clone, Debug)]
pub struct TorsoInterval {
    /// Projected defect (12).
    pub d: [f64; TT],
    /// Full 18-entry defect.
    pub d_full: TState,
    /// `∂d/∂δx_k`.
    pub Gx0: SMatrix<f64, TT, TT>,
    /// `∂d/∂δu_k`.
    pub Gu0: SMatrix<f64, TT, TU>,
    /// `∂d/∂δx_k+1`.
    pub Gx1: SMatrix<f64, TT, TT>,
    /// `∂d/∂δu_k+1`.
    pub Gu1: SMatrix<f64, TT, TU>,
}

/// One knot as an interval sees it.
#[derive(Clone, Copy)]
pub struct TKnot<'a> {
    /// State.
    pub x: &'a TState,
    /// Input.
    pub u: &'a TInput,
    /// Evaluation at the knot.
    pub lin: &'a TorsoKnot,
}

impl TorsoInterval {
    /// Zero buffers.
    pub fn zeros() -> Self {
        Self {
            d: [0.0; TT],
            d_full: TState::zeros(),
            Gx0: SMatrix::zeros(),
            Gu0: SMatrix::zeros(),
            Gx1: SMatrix::zeros(),
            Gu1: SMatrix::zeros(),
        }
    }

    /// Linearises the defect of `[k, k+1]` (step `h`, midpoint contacts `cm`); the chain rule is
    /// that of [`crate::transcription::IntervalLin::eval`] on the 18-entry torso state.
    pub fn eval(&mut self, m: &TorsoModel, a: TKnot<'_>, b: TKnot<'_>, cm: &[Vector3<f64>; N_LEGS], h: f64) {
        let (k0, k1) = (a.lin, b.lin);
        let (xc, uc) = midpoint(a.x, b.x, &k0.f, &k1.f, a.u, b.u, h);
        let mut fc = TState::zeros();
        let mut Ac = TA::zeros();
        let mut Bc = TB::zeros();
        m.f(&xc, &uc, cm, &mut fc);
        m.jacobians(&xc, &uc, cm, &mut Ac, &mut Bc);
        self.d_full = b.x - a.x - (k0.f + fc * 4.0 + k1.f) * (h / 6.0);
        self.d = project_defect(&self.d_full, b.x);
        let pr = rotation_projection(&rot(b.x));
        let h6 = h / 6.0;
        let full0 = -k0.E - (k0.AE + Ac * k0.E * 2.0 + Ac * k0.AE * (h * 0.5)) * h6;
        self.Gx0 = project(&full0, &pr);
        let full1 = k1.E - (k1.AE + Ac * k1.E * 2.0 - Ac * k1.AE * (h * 0.5)) * h6;
        self.Gx1 = project(&full1, &pr);
        // the projection turns with R_k+1 (see IntervalLin::eval)
        let dr = Matrix3::from_column_slice(&self.d_full.as_slice()[R0..R0 + 9]);
        let mrt = rot(b.x).transpose() * dr;
        for j in 0..3 {
            let mut ej = Vector3::zeros();
            ej[j] = 1.0;
            let c = skew(&ej) * mrt;
            self.Gx1[(0, j)] -= 0.5 * (c[(2, 1)] - c[(1, 2)]);
            self.Gx1[(1, j)] -= 0.5 * (c[(0, 2)] - c[(2, 0)]);
            self.Gx1[(2, j)] -= 0.5 * (c[(1, 0)] - c[(0, 1)]);
        }
        self.Gu0 = project(&(-(k0.B + Ac * k0.B * (h * 0.5) + Bc * 2.0) * h6), &pr);
        self.Gu1 = project(&(-(k1.B - Ac * k1.B * (h * 0.5) + Bc * 2.0) * h6), &pr);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use hrom::kinematics::{foot_position, leg_ik};
    use hrom::{layout, Params};

    struct Rng(u64);
    impl Rng {
        fn next(&mut self) -> f64 {
            self.0 = self.0.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            ((self.0 >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
        }
    }

    fn knot(g: &mut Rng) -> (TState, TInput) {
        let mut x = TState::zeros();
        let r = hrom::so3::exp(&Vector3::new(0.3 * g.next(), 0.3 * g.next(), 0.3 * g.next()));
        x.as_mut_slice()[..9].copy_from_slice(r.as_slice());
        for i in 9..18 {
            x[i] = g.next();
        }
        (x, TInput::from_fn(|_, _| 10.0 * g.next()))
    }

    /// `x ⊕ δ` on the torso: vector parts add, `R ← R exp([δθ]×)` (the QP's steps go through
    /// HROM's [`crate::transcription::retract`]; this one is for differencing the torso model).
    fn retract(x: &TState, dx: &[f64]) -> TState {
        let mut y = *x;
        for i in 0..9 {
            y[P + i] += dx[3 + i];
        }
        let r = rot(x) * hrom::so3::exp(&Vector3::new(dx[0], dx[1], dx[2]));
        y.as_mut_slice()[R0..R0 + 9].copy_from_slice(r.as_slice());
        y
    }

    fn contacts(g: &mut Rng) -> [Vector3<f64>; N_LEGS] {
        core::array::from_fn(|_| Vector3::new(g.next(), g.next(), 0.1 * g.next()))
    }

    /// The condensation is exact: with the legs on their targets (IK), the torso rows of
    /// `hrom::Model::f` equal the torso model's.
    #[test]
    fn matches_hrom_with_legs_on_their_targets() {
        let pr = Params::husky();
        let m = Model::new(pr, 0.6).unwrap();
        let tm = TorsoModel::new(&m);
        let mut x =
            layout::standing_state(&Vector3::new(0.0, 0.0, pr.nominal_leg_length), pr.nominal_height());
        layout::set_rotation(&mut x, &hrom::so3::exp(&Vector3::new(0.05, -0.1, 0.2)));
        layout::set_omega(&mut x, &Vector3::new(0.3, -0.2, 0.5));
        layout::set_velocity(&mut x, &Vector3::new(0.2, 0.0, -0.1));
        let c: [Vector3<f64>; 4] = core::array::from_fn(|leg| {
            foot_position(&pr, &x, leg) + Vector3::new(0.01 * leg as f64, -0.005, 0.0)
        });
        for (leg, ci) in c.iter().enumerate() {
            let rel = layout::rotation(&x).transpose() * (ci - layout::position(&x));
            layout::set_leg_q(&mut x, leg, &leg_ik(&pr, leg, &rel).unwrap());
        }
        let mut u = Input::zeros();
        for i in 12..27 {
            u[i] = 3.0 + i as f64;
        }
        let mut f = State::zeros();
        m.f(&x, &u, &mut f);
        let mut ft = TState::zeros();
        tm.f(&torso_state(&x), &torso_input(&u), &c, &mut ft);
        for i in 0..TX {
            assert!((f[X_OFF + i] - ft[i]).abs() < 1e-12, "entry {i}: {} vs {}", f[X_OFF + i], ft[i]);
        }
    }

    /// Analytic Jacobians of `f` and of the linearised defect vs. central differences (through
    /// the retraction for the state).
    #[test]
    fn jacobians_match_finite_differences() {
        let m = TorsoModel::new(&Model::new(Params::husky(), 0.5).unwrap());
        let mut g = Rng(3);
        let (x0, u0) = knot(&mut g);
        let (x1, u1) = knot(&mut g);
        let (c0, c1) = (contacts(&mut g), contacts(&mut g));
        let cm = mid_contacts(&c0, &c1);
        let h = 0.05;
        let defect = |x0: &TState, u0: &TInput, x1: &TState, u1: &TInput| {
            let (mut f0, mut f1) = (TState::zeros(), TState::zeros());
            m.f(x0, u0, &c0, &mut f0);
            m.f(x1, u1, &c1, &mut f1);
            interval_defect(&m, x0, u0, &f0, x1, u1, &f1, &cm, h).1
        };
        let (mut k0, mut k1) = (TorsoKnot::zeros(), TorsoKnot::zeros());
        k0.eval(&m, &x0, &u0, &c0);
        k1.eval(&m, &x1, &u1, &c1);
        let mut il = TorsoInterval::zeros();
        il.eval(&m, TKnot { x: &x0, u: &u0, lin: &k0 }, TKnot { x: &x1, u: &u1, lin: &k1 }, &cm, h);
        let d0 = defect(&x0, &u0, &x1, &u1);
        for i in 0..TT {
            assert!((d0[i] - il.d[i]).abs() < 1e-14);
        }
        let eps = 1e-6;
        let mut worst: f64 = 0.0;
        let mut cmp = |fd: f64, an: f64| worst = worst.max((fd - an).abs() / (1.0 + an.abs()));
        for j in 0..TT {
            let mut dp = [0.0; TT];
            dp[j] = eps;
            let mut dm = [0.0; TT];
            dm[j] = -eps;
            let a = defect(&retract(&x0, &dp), &u0, &x1, &u1);
            let b = defect(&retract(&x0, &dm), &u0, &x1, &u1);
            let c = defect(&x0, &u0, &retract(&x1, &dp), &u1);
            let d = defect(&x0, &u0, &retract(&x1, &dm), &u1);
            for i in 0..TT {
                cmp((a[i] - b[i]) / (2.0 * eps), il.Gx0[(i, j)]);
                cmp((c[i] - d[i]) / (2.0 * eps), il.Gx1[(i, j)]);
            }
        }
        for j in 0..TU {
            let (mut up, mut um) = (u0, u0);
            up[j] += eps;
            um[j] -= eps;
            let (a, b) = (defect(&x0, &up, &x1, &u1), defect(&x0, &um, &x1, &u1));
            let (mut vp, mut vm) = (u1, u1);
            vp[j] += eps;
            vm[j] -= eps;
            let (c, d) = (defect(&x0, &u0, &x1, &vp), defect(&x0, &u0, &x1, &vm));
            for i in 0..TT {
                cmp((a[i] - b[i]) / (2.0 * eps), il.Gu0[(i, j)]);
                cmp((c[i] - d[i]) / (2.0 * eps), il.Gu1[(i, j)]);
            }
        }
        assert!(worst < 1e-6, "worst relative FD mismatch {worst}");
    }
}
