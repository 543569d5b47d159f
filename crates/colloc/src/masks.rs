//! Structural sparsity of the linearised defect blocks (per model and contact pattern, never per
//! iterate) and of the foot Jacobians (per model).

use crate::transcription::{right_tangent, IntervalLin, KnotData, KnotLin, NT};
use hrom::kinematics::foot_position_jacobian;
use hrom::layout;
use hrom::{Input, Jac3x, Model, State, NU, N_LEGS};
use nalgebra::{SMatrix, Vector3};

/// Nonzero `(row, col)` lists of the defect blocks `∂d/∂δx_k`, `∂d/∂δu_k`, `∂d/∂δx_k+1`,
/// `∂d/∂δu_k+1` of one interval.
#[derive(Debug, Clone, Default, PartialEq)]
pub(crate) struct IntervalMasks {
    pub(crate) x0: Vec<(usize, usize)>,
    pub(crate) u0: Vec<(usize, usize)>,
    pub(crate) x1: Vec<(usize, usize)>,
    pub(crate) u1: Vec<(usize, usize)>,
}

/// Nonzero `(row, col)` lists of each foot's tangent position Jacobian `∂p_foot/∂δx`.
pub(crate) type FootMasks = [Vec<(usize, usize)>; N_LEGS];

/// Deterministic generator of generic points (uniform in [−1, 1]).
struct Generic(u64);

impl Generic {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        ((self.0 >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    }

    /// A generic knot: legs near the nominal posture, any attitude, nonzero rates, every input
    /// nonzero except the GRF of feet without force (`force`) and, when `thrust_on` is false, thrust.
    fn knot(&mut self, force: &[bool; N_LEGS], thrust_on: bool) -> (State, Input) {
        let mut x = State::zeros();
        for leg in 0..N_LEGS {
            let q = Vector3::new(0.4 * self.next(), 0.3 * self.next(), 0.28 + 0.02 * self.next());
            layout::set_leg_q(&mut x, leg, &q);
            layout::set_leg_qd(&mut x, leg, &Vector3::new(self.next(), self.next(), self.next()));
        }
        let r = hrom::so3::exp(&Vector3::new(self.next(), self.next(), self.next()));
        layout::set_rotation(&mut x, &r);
        layout::set_position(&mut x, &Vector3::new(self.next(), self.next(), 0.25 + 0.1 * self.next()));
        layout::set_omega(&mut x, &Vector3::new(self.next(), self.next(), self.next()));
        layout::set_velocity(&mut x, &Vector3::new(self.next(), self.next(), self.next()));
        let mut u = Input::zeros();
        for i in 0..NU {
            u[i] = 10.0 * self.next();
        }
        for (leg, &on) in force.iter().enumerate() {
            if !on {
                layout::set_grf(&mut u, leg, &Vector3::zeros());
            }
        }
        if !thrust_on {
            layout::set_thrust(&mut u, &Vector3::zeros());
        }
        (x, u)
    }
}

/// Whether input entry `j` is a decision at a knot with these force flags (GRF of a foot without
/// force and disabled thrust are fixed at zero and have no column in the defect rows).
pub(crate) fn input_active(j: usize, force_ok: &[bool; N_LEGS], thrust_on: bool) -> bool {
    if (layout::U_G..layout::U_G + 12).contains(&j) {
        force_ok[(j - layout::U_G) / 3]
    } else if j >= layout::U_T {
        thrust_on
    } else {
        true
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

/// Structural pattern of the torso transcription's defect blocks ([`crate::torso`]): every foot
/// with force and thrust on, so that one pattern serves every contact pattern (inactive inputs
/// keep their columns with zero values). The position and velocity rows are sparse (forces act
/// in S, so `ṗ_b`, `p̈_b` do not depend on the attitude or the moment arms).
pub(crate) fn torso_interval_masks(model: &Model) -> IntervalMasks {
    use crate::torso::{
        mid_contacts, torso_input, torso_state, TKnot, TorsoInterval, TorsoKnot, TorsoModel, TT, TU,
    };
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

/// Writes the entries of `m` listed in `mask` into `a` from slot `*s` on, advancing `*s`.
pub(crate) fn write_masked<const R: usize, const C: usize>(
    mask: &[(usize, usize)],
    m: &SMatrix<f64, R, C>,
    a: &mut [f64],
    s: &mut usize,
) {
    for &(i, j) in mask {
        a[*s] = m[(i, j)];
        *s += 1;
    }
}

/// Row-major list of the `true` entries of an `r × c` mask.
fn list(r: usize, c: usize, m: impl Fn(usize, usize) -> bool) -> Vec<(usize, usize)> {
    let mut v = Vec::new();
    for i in 0..r {
        for j in 0..c {
            if m(i, j) {
                v.push((i, j));
            }
        }
    }
    v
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
