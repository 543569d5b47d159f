//! The QP blocks both transcriptions share: where the variables sit, the row blocks' patterns
//! and values (initial state, defects with virtual control, terminal body velocity, ν ≥ 0,
//! trust region, friction and thrust cones), the cost, and reading a step back into a
//! candidate.
//!
//! Columns (Clarabel `x`): `[δx_0 … δx_N−1 (nx each), δu_0 … δu_N−1 (nu each), ν⁺ (nc), ν⁻ (nc)]`.
//! The knot variables are a sub-vector of HROM's tangent state and input ([`KnotVars`]): all of
//! them for the full transcription, the torso part for the torso one. Entries whose values never
//! change (identity, ±1 of virtual control, cone scales) are written once when a structure is
//! built ([`Fixed`]); the rest at every linearisation. Box and cone rows are scaled so that every
//! `b` entry is O(1) (Clarabel's feasibility test is relative to ‖b‖∞); the trust-region rows
//! are `±δ_i / (r σ_i) ≤ 1`, so a new radius changes A values, never the pattern.

use super::hermite::{retract, tangent_error, NT, T_P, T_QD, T_TH, T_V, T_W};
use super::sparsity::{input_active, IntervalMasks};
use crate::horizon::Horizon;
use crate::iterate::Iterate;
use crate::qp::Pattern;
use crate::settings::Weights;
use clarabel::solver::SupportedConeT;
use hrom::layout::{self, U_G, U_L, U_T};
use hrom::{Input, State, NU, N_LEGS};
use nalgebra::Vector3;

/// Force scale (N) of the cone rows: rows are divided by it so that every `b` entry is O(1).
pub(crate) const F_SCALE: f64 = 20.0;

/// Entries per knot of HROM's tangent state and input.
pub(crate) const NZ: usize = NT + NU;

/// Which entries of HROM's tangent state (`x0 .. x0 + nx` of the `NT`) and input
/// (`u0 .. u0 + nu` of the `NU`) a transcription's knot variables are.
#[derive(Debug, Clone, Copy)]
pub(crate) struct KnotVars {
    pub(crate) x0: usize,
    pub(crate) nx: usize,
    pub(crate) u0: usize,
    pub(crate) nu: usize,
}

/// Column indices of the QP variables for `n` knots and `nc` virtual-control entries.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Columns {
    pub(crate) n: usize,
    pub(crate) v: KnotVars,
    pub(crate) nc: usize,
}

impl Columns {
    /// First column of `δx_k`.
    pub(crate) fn x(&self, k: usize) -> usize {
        self.v.nx * k
    }
    /// First column of `δu_k`.
    pub(crate) fn u(&self, k: usize) -> usize {
        self.v.nx * self.n + self.v.nu * k
    }
    /// Columns of knot variables (the ones with a quadratic cost).
    pub(crate) fn knots(&self) -> usize {
        (self.v.nx + self.v.nu) * self.n
    }
    /// Column of `ν⁺_j`.
    pub(crate) fn nu_plus(&self, j: usize) -> usize {
        self.knots() + j
    }
    /// Column of `ν⁻_j`.
    pub(crate) fn nu_minus(&self, j: usize) -> usize {
        self.knots() + self.nc + j
    }
    /// All columns.
    pub(crate) fn len(&self) -> usize {
        self.knots() + 2 * self.nc
    }
}

/// Hands out consecutive row blocks in cone order.
#[derive(Debug, Default)]
pub(crate) struct RowCounter(usize);

impl RowCounter {
    /// First row of the next block of `len` rows.
    pub(crate) fn take(&mut self, len: usize) -> usize {
        self.0 += len;
        self.0 - len
    }
    /// Rows handed out.
    pub(crate) fn total(&self) -> usize {
        self.0
    }
}

/// Slots whose value is fixed when a structure is built, with that value.
pub(crate) type Fixed = Vec<(usize, f64)>;

/// Cones in row order: zero rows, nonnegative rows, then a friction cone per foot and knot
/// and a thrust cone per knot.
pub(crate) fn cones(zero: usize, nonnegative: usize, n: usize) -> Vec<SupportedConeT<f64>> {
    let mut c = vec![SupportedConeT::ZeroConeT(zero), SupportedConeT::NonnegativeConeT(nonnegative)];
    c.extend((0..N_LEGS * n).map(|_| SupportedConeT::SecondOrderConeT(3)));
    c.extend((0..n).map(|_| SupportedConeT::SecondOrderConeT(4)));
    c
}

/// Initial-state rows from `row`: `δx_0 = x0 ⊖ x̄_0` (coefficients 1).
pub(crate) fn push_initial(pat: &mut Pattern, c: &Columns, row: usize, fixed: &mut Fixed) {
    for i in 0..c.v.nx {
        fixed.push((pat.push(row + i, c.x(0) + i), 1.0));
    }
}

/// Right-hand side of the initial-state rows at the iterate.
pub(crate) fn write_initial(hz: &Horizon, it: &Iterate, v: KnotVars, b: &mut [f64], row: usize) {
    let mut e0 = [0.0; NT];
    tangent_error(&hz.x0, &it.x[0], &mut e0);
    b[row..row + v.nx].copy_from_slice(&e0[v.x0..v.x0 + v.nx]);
}

/// `rows` rows from `row` carrying virtual control `ν⁺_j − ν⁻_j` (`j = j0 …`), coefficients
/// 1 and −1, after the caller's own entries.
pub(crate) fn push_virtual_control(
    pat: &mut Pattern,
    c: &Columns,
    (row, rows): (usize, usize),
    j0: usize,
    fixed: &mut Fixed,
) {
    for i in 0..rows {
        fixed.push((pat.push(row + i, c.nu_plus(j0 + i)), 1.0));
    }
    for i in 0..rows {
        fixed.push((pat.push(row + i, c.nu_minus(j0 + i)), -1.0));
    }
}

/// Pattern of the `R` linearised defect rows of interval `k` from `row`: the masked blocks of
/// `∂d/∂(δx_k, δu_k, δx_k+1, δu_k+1)`, then virtual control from `j0`. Values in the same
/// order: [`super::sparsity::write_defect_blocks`], then `2 R` fixed slots.
pub(crate) fn push_defects(
    pat: &mut Pattern,
    c: &Columns,
    mk: &IntervalMasks,
    (k, row, rows): (usize, usize, usize),
    fixed: &mut Fixed,
) {
    for &(i, j) in &mk.x0 {
        pat.push(row + i, c.x(k) + j);
    }
    for &(i, j) in &mk.u0 {
        pat.push(row + i, c.u(k) + j);
    }
    for &(i, j) in &mk.x1 {
        pat.push(row + i, c.x(k + 1) + j);
    }
    for &(i, j) in &mk.u1 {
        pat.push(row + i, c.u(k + 1) + j);
    }
    push_virtual_control(pat, c, (row, rows), rows * k, fixed);
}

/// Second-order correction of the defect rows from `row`: `b −= ν + d(candidate)` (see
/// [`super::Transcription::second_order_correction`]).
pub(crate) fn correct_defects<const R: usize>(b: &mut [f64], row: usize, nu: &[f64], cand_d: &[[f64; R]]) {
    for (k, d) in cand_d.iter().enumerate() {
        for i in 0..R {
            b[row + R * k + i] -= nu[R * k + i] + d[i];
        }
    }
}

/// The terminal body-velocity rows `δṗ_b,N−1 + ν = ṗ_ref − ṗ_b,N−1` (3 rows from `row`,
/// virtual control from `j0`); coefficients 0 when `terminal_velocity` is off (ν is then 0).
pub(crate) fn push_terminal(
    pat: &mut Pattern,
    c: &Columns,
    on: bool,
    (row, j0): (usize, usize),
    fixed: &mut Fixed,
) {
    let col = c.x(c.n - 1) + T_V - c.v.x0;
    for i in 0..3 {
        fixed.push((pat.push(row + i, col + i), if on { 1.0 } else { 0.0 }));
        fixed.push((pat.push(row + i, c.nu_plus(j0 + i)), 1.0));
        fixed.push((pat.push(row + i, c.nu_minus(j0 + i)), -1.0));
    }
}

/// Terminal body-velocity error `ṗ_ref − ṗ_b` at the last knot of `xs`, if required.
pub(crate) fn terminal_error(hz: &Horizon, xs: &[State]) -> Option<Vector3<f64>> {
    let n = hz.n;
    hz.ps.terminal_velocity.then(|| layout::velocity(&hz.xref[n - 1]) - layout::velocity(&xs[n - 1]))
}

/// Right-hand side of the terminal rows at the iterate (0 when off).
pub(crate) fn write_terminal(hz: &Horizon, it: &Iterate, b: &mut [f64], row: usize) {
    let on = hz.ps.terminal_velocity;
    let n = hz.n;
    let ev = layout::velocity(&hz.xref[n - 1]) - layout::velocity(&it.x[n - 1]);
    for i in 0..3 {
        b[row + i] = if on { ev[i] } else { 0.0 };
    }
}

/// Second-order correction of the terminal rows (error `e` of the candidate, ν from `j0`).
pub(crate) fn correct_terminal(
    hz: &Horizon,
    b: &mut [f64],
    (row, j0): (usize, usize),
    nu: &[f64],
    e: &Vector3<f64>,
) {
    if hz.ps.terminal_velocity {
        for i in 0..3 {
            b[row + i] += e[i] - nu[j0 + i];
        }
    }
}

/// The rows `ν⁺ ≥ 0`, `ν⁻ ≥ 0` (2 nc from `row`, `b = 0`).
pub(crate) fn push_virtual_bounds(pat: &mut Pattern, c: &Columns, row: usize, fixed: &mut Fixed) {
    for j in 0..c.nc {
        fixed.push((pat.push(row + 2 * j, c.nu_plus(j)), -1.0));
        fixed.push((pat.push(row + 2 * j + 1, c.nu_minus(j)), -1.0));
    }
}

/// Trust-region scales σ per entry of HROM's tangent state and input.
pub(crate) fn trust_scales() -> [f64; NZ] {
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
    sigma
}

/// The trust-region box `|δ_i| ≤ r σ_i` as row pairs `±δ_i / (r σ_i) ≤ 1`, one per `(column,
/// σ)` in row order.
#[derive(Debug, Default)]
pub(crate) struct TrustRegion(pub(crate) Vec<(usize, f64)>);

impl TrustRegion {
    /// Rows of the box.
    pub(crate) fn rows(&self) -> usize {
        2 * self.0.len()
    }

    /// Pattern from `row`; returns the first slot.
    pub(crate) fn push(&self, pat: &mut Pattern, row: usize) -> usize {
        let slot = pat.len();
        for (a, &(v, _)) in self.0.iter().enumerate() {
            pat.push(row + 2 * a, v);
            pat.push(row + 2 * a + 1, v);
        }
        slot
    }

    /// Values for radius `r` (slots from `slot`, rows from `row`).
    pub(crate) fn write(&self, a: &mut [f64], b: &mut [f64], (slot, row): (usize, usize), r: f64) {
        for (t, &(_, sg)) in self.0.iter().enumerate() {
            let inv = 1.0 / (r * sg);
            a[slot + 2 * t] = inv;
            a[slot + 2 * t + 1] = -inv;
            b[row + 2 * t] = 1.0;
            b[row + 2 * t + 1] = 1.0;
        }
    }
}

/// Friction cones `‖(u_gx, u_gy)‖ ≤ μ u_gz` (3 rows per knot and foot from `fric`) and thrust
/// cones `‖u_T‖ ≤ T_max` (4 rows per knot from `thrust`), all divided by [`F_SCALE`]. With
/// `local` the friction rows are `‖(t₁ᵀ u_g, t₂ᵀ u_g)‖ ≤ μ nᵀ u_g` about each foot's normal: a
/// dense 3×3 block per foot and knot whose values [`write_cone_axes`] writes from the returned
/// first slot.
pub(crate) fn push_cones(
    pat: &mut Pattern,
    c: &Columns,
    (mu, local): (f64, bool),
    (fric, thrust): (usize, usize),
    fixed: &mut Fixed,
) -> usize {
    let (g, t) = (U_G - c.v.u0, U_T - c.v.u0);
    let slot = pat.len();
    for k in 0..c.n {
        for leg in 0..N_LEGS {
            let row = fric + 3 * (N_LEGS * k + leg);
            let col = c.u(k) + g + 3 * leg;
            if local {
                for r in 0..3 {
                    for i in 0..3 {
                        pat.push(row + r, col + i);
                    }
                }
                continue;
            }
            fixed.push((pat.push(row, col + 2), -mu / F_SCALE));
            fixed.push((pat.push(row + 1, col), -1.0 / F_SCALE));
            fixed.push((pat.push(row + 2, col + 1), -1.0 / F_SCALE));
        }
    }
    for k in 0..c.n {
        for i in 0..3 {
            fixed.push((pat.push(thrust + 4 * k + 1 + i, c.u(k) + t + i), -1.0 / F_SCALE));
        }
    }
    slot
}

/// The μ entries of the friction-cone rows ([`push_cones`] without `local`): `−μ / F_SCALE`
/// per foot and knot at `slot + 3 (N_LEGS k + leg)`, so that a new μ_plan (`Mpc::set_mu`) is a
/// change of values; written at every linearisation (the same value while μ is unchanged).
pub(crate) fn write_cone_mu(hz: &Horizon, a: &mut [f64], slot: usize) {
    let v = -hz.ps.mu / F_SCALE;
    for k in 0..hz.n {
        for leg in 0..N_LEGS {
            a[slot + 3 * (N_LEGS * k + leg)] = v;
        }
    }
}

/// The values of the local friction-cone rows ([`push_cones`] with `local`): `−[μ nᵀ; t₁ᵀ;
/// t₂ᵀ] / F_SCALE` per foot and knot from `slot`.
pub(crate) fn write_cone_axes(hz: &Horizon, a: &mut [f64], slot: usize) {
    let mu = hz.cone_mu();
    for k in 0..hz.n {
        for leg in 0..N_LEGS {
            let ax = hz.cone_axes(leg);
            let base = slot + 9 * (N_LEGS * k + leg);
            for r in 0..3 {
                let scale = if r == 0 { mu } else { 1.0 };
                for i in 0..3 {
                    a[base + 3 * r + i] = -scale * ax[(r, i)] / F_SCALE;
                }
            }
        }
    }
}

/// Right-hand sides of the friction and thrust cones at the iterate; with thrust disabled its
/// cone radius is a placeholder (the columns are out of the dynamics).
pub(crate) fn write_cones(hz: &Horizon, it: &Iterate, b: &mut [f64], (fric, thrust): (usize, usize)) {
    let thrust_on = hz.thrust_enabled();
    let local = hz.ps.local_cones;
    let mu = hz.cone_mu();
    for k in 0..hz.n {
        for leg in 0..N_LEGS {
            let f = layout::grf(&it.u[k], leg);
            let row = fric + 3 * (N_LEGS * k + leg);
            if local {
                let g = hz.cone_axes(leg) * f;
                b[row] = mu * g.x / F_SCALE;
                b[row + 1] = g.y / F_SCALE;
                b[row + 2] = g.z / F_SCALE;
                continue;
            }
            b[row] = hz.ps.mu * f.z / F_SCALE;
            b[row + 1] = f.x / F_SCALE;
            b[row + 2] = f.y / F_SCALE;
        }
        let th = layout::thrust(&it.u[k]);
        let row = thrust + 4 * k;
        b[row] = if thrust_on { hz.ps.thrust_max } else { 1.0 } / F_SCALE;
        for i in 0..3 {
            b[row + 1 + i] = th[i] / F_SCALE;
        }
    }
}

/// Diagonal cost `Σ_k w_k (e_kᵀ Q e_k + u_kᵀ R u_k)` (paper Eq. 11, integrated over time) on
/// HROM's tangent error `e_k = x_k ⊖ x_ref,k` and input.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Cost {
    q: [f64; NT],
    r: [f64; NU],
}

impl Cost {
    /// The diagonals of `w`.
    pub(crate) fn new(w: &Weights) -> Self {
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
        Self { q, r }
    }

    /// Cost of the knot entries `v` of knot `k` at `(x, u)`.
    pub(crate) fn knot(&self, hz: &Horizon, v: KnotVars, k: usize, x: &State, u: &Input) -> f64 {
        let mut e = [0.0; NT];
        tangent_error(x, &hz.xref[k], &mut e);
        self.knot_at(hz.w[k], v, &e, &[0.0; NT], u)
    }

    /// `w (Σ_i Q_i (e_i + δ_i)² + Σ_j R_j u_j²)` over the entries `v`.
    fn knot_at(&self, w: f64, v: KnotVars, e: &[f64; NT], dx: &[f64; NT], u: &Input) -> f64 {
        let mut c = 0.0;
        for i in v.x0..v.x0 + v.nx {
            c += self.q[i] * (e[i] + dx[i]) * (e[i] + dx[i]);
        }
        for j in v.u0..v.u0 + v.nu {
            c += self.r[j] * u[j] * u[j];
        }
        w * c
    }

    /// The QP's quadratic cost diagonal `2 w_k Q`, `2 w_k R` (the first `c.knots()` columns).
    pub(crate) fn write_p(&self, hz: &Horizon, c: &Columns, p_diag: &mut [f64]) {
        let v = c.v;
        for k in 0..c.n {
            for i in 0..v.nx {
                p_diag[c.x(k) + i] = 2.0 * hz.w[k] * self.q[v.x0 + i];
            }
            for j in 0..v.nu {
                p_diag[c.u(k) + j] = 2.0 * hz.w[k] * self.r[v.u0 + j];
            }
        }
    }

    /// The QP's linear cost at the iterate: the cost's gradient on the knot columns, λ on ν.
    pub(crate) fn write_q(&self, hz: &Horizon, it: &Iterate, c: &Columns, q: &mut [f64]) {
        let v = c.v;
        let mut e = [0.0; NT];
        for k in 0..c.n {
            tangent_error(&it.x[k], &hz.xref[k], &mut e);
            for i in 0..v.nx {
                q[c.x(k) + i] = 2.0 * hz.w[k] * self.q[v.x0 + i] * e[v.x0 + i];
            }
            for j in 0..v.nu {
                q[c.u(k) + j] = 2.0 * hz.w[k] * self.r[v.u0 + j] * it.u[k][v.u0 + j];
            }
        }
        q[c.knots()..].fill(hz.ps.weights.virtual_control);
    }

    /// Writes the candidate of knot `k` from the QP solution `sol` (`δx_0 = 0`: knot 0 stays
    /// x0; inputs fixed at zero by the schedule cleaned to exactly zero) and returns the convex
    /// model's cost of that knot at the step.
    pub(crate) fn candidate(
        &self,
        hz: &Horizon,
        c: &Columns,
        sol: &[f64],
        it: &mut Iterate,
        k: usize,
    ) -> f64 {
        let v = c.v;
        let mut dx = [0.0; NT];
        if k > 0 {
            dx[v.x0..v.x0 + v.nx].copy_from_slice(&sol[c.x(k)..c.x(k) + v.nx]);
        }
        let thrust_on = hz.thrust_enabled();
        let mut uc = it.u[k];
        for j in 0..v.nu {
            let fj = v.u0 + j;
            uc[fj] +=
                if input_active(fj, &hz.force_ok[k], thrust_on) { sol[c.u(k) + j] } else { -it.u[k][fj] };
        }
        hz.clean_input(k, &mut uc);
        it.cand_x[k] = if k == 0 { hz.x0 } else { retract(&it.x[k], &dx) };
        it.cand_u[k] = uc;
        let mut e = [0.0; NT];
        tangent_error(&it.x[k], &hz.xref[k], &mut e);
        self.knot_at(hz.w[k], v, &e, &dx, &uc)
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
