//! Structural sparsity of the linearised defect blocks and foot Jacobians (fixed per model, so
//! the QP pattern never depends on the iterate or the gait phase).

use crate::transcription::{right_tangent, IntervalLin, KnotData, KnotLin, NT};
use hrom::kinematics::foot_position_jacobian;
use hrom::layout;
use hrom::{Input, Jac3x, Model, State, NU, N_LEGS};
use nalgebra::{SMatrix, Vector3};

/// Nonzero `(row, col)` lists of the defect blocks `∂d/∂δx_k`, `∂d/∂δu_k`, `∂d/∂δx_k+1`,
/// `∂d/∂δu_k+1` and of each foot's tangent position Jacobian.
pub(crate) struct Masks {
    pub(crate) x0: Vec<(usize, usize)>,
    pub(crate) u0: Vec<(usize, usize)>,
    pub(crate) x1: Vec<(usize, usize)>,
    pub(crate) u1: Vec<(usize, usize)>,
    pub(crate) foot: [Vec<(usize, usize)>; N_LEGS],
}

/// Structural nonzero patterns of the tangent defect blocks and foot Jacobians, found as the
/// union of nonzeros at a few generic points (every exact zero there is structural).
pub(crate) fn structural_masks(model: &Model) -> Masks {
    let mut seed: u64 = 12345;
    let mut rnd = move || {
        seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        ((seed >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    };
    let mut mx0 = [[false; NT]; NT];
    let mut mx1 = [[false; NT]; NT];
    let mut mu0 = [[false; NU]; NT];
    let mut mu1 = [[false; NU]; NT];
    let mut mf = [[[false; NT]; 3]; N_LEGS];
    let mut k0 = KnotLin::zeros();
    let mut k1 = KnotLin::zeros();
    let mut il = IntervalLin::zeros();
    let mut jfull = Jac3x::zeros();
    let mut jf = SMatrix::<f64, 3, NT>::zeros();
    for _ in 0..3 {
        let mut gen = || {
            let mut x = State::zeros();
            for leg in 0..N_LEGS {
                layout::set_leg_q(&mut x, leg, &Vector3::new(0.4 * rnd(), 0.3 * rnd(), 0.28 + 0.02 * rnd()));
                layout::set_leg_qd(&mut x, leg, &Vector3::new(rnd(), rnd(), rnd()));
            }
            let r = hrom::so3::exp(&Vector3::new(rnd(), rnd(), rnd()));
            layout::set_rotation(&mut x, &r);
            layout::set_position(&mut x, &Vector3::new(rnd(), rnd(), 0.25 + 0.1 * rnd()));
            layout::set_omega(&mut x, &Vector3::new(rnd(), rnd(), rnd()));
            layout::set_velocity(&mut x, &Vector3::new(rnd(), rnd(), rnd()));
            let mut u = Input::zeros();
            for i in 0..NU {
                u[i] = 10.0 * rnd();
            }
            (x, u)
        };
        let (x0, u0) = gen();
        let (x1, u1) = gen();
        k0.eval(model, &x0, &u0);
        k1.eval(model, &x1, &u1);
        il.eval(model, KnotData { x: &x0, u: &u0, lin: &k0 }, KnotData { x: &x1, u: &u1, lin: &k1 }, 0.05);
        for i in 0..NT {
            for j in 0..NT {
                mx0[i][j] |= il.Gx0[(i, j)] != 0.0;
                mx1[i][j] |= il.Gx1[(i, j)] != 0.0;
            }
            for j in 0..NU {
                mu0[i][j] |= il.Gu0[(i, j)] != 0.0;
                mu1[i][j] |= il.Gu1[(i, j)] != 0.0;
            }
        }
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
    let list = |m: &dyn Fn(usize, usize) -> bool, c: usize| {
        let mut v = Vec::new();
        for i in 0..NT {
            for j in 0..c {
                if m(i, j) {
                    v.push((i, j));
                }
            }
        }
        v
    };
    let foot = core::array::from_fn(|leg| {
        let mut v = Vec::new();
        for i in 0..3 {
            for j in 0..NT {
                if mf[leg][i][j] {
                    v.push((i, j));
                }
            }
        }
        v
    });
    Masks {
        x0: list(&|i, j| mx0[i][j], NT),
        u0: list(&|i, j| mu0[i][j], NU),
        x1: list(&|i, j| mx1[i][j], NT),
        u1: list(&|i, j| mu1[i][j], NU),
        foot,
    }
}
