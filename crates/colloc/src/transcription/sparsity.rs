//! Structural sparsity of linearised blocks, found as the union of nonzeros at a few generic
//! points (per model and contact pattern, never per iterate): the tools both transcriptions use
//! for their defect patterns, and writing values in pattern order.

use hrom::layout;
use hrom::{Input, State, NU, N_LEGS};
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

/// Deterministic generator of generic points (uniform in [−1, 1]).
pub(crate) struct Generic(pub(crate) u64);

impl Generic {
    pub(crate) fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        ((self.0 >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    }

    /// A generic knot: legs near the nominal posture, any attitude, nonzero rates, every input
    /// nonzero except the GRF of feet without force (`force`) and, when `thrust_on` is false, thrust.
    pub(crate) fn knot(&mut self, force: &[bool; N_LEGS], thrust_on: bool) -> (State, Input) {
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

/// Writes the masked entries of the four defect blocks `∂d/∂δx_k`, `∂d/∂δu_k`, `∂d/∂δx_k+1`,
/// `∂d/∂δu_k+1` into `a` from slot `*s` on, in pattern order, advancing `*s`.
pub(crate) fn write_defect_blocks<const R: usize, const X: usize, const U: usize>(
    mk: &IntervalMasks,
    g: (&SMatrix<f64, R, X>, &SMatrix<f64, R, U>, &SMatrix<f64, R, X>, &SMatrix<f64, R, U>),
    a: &mut [f64],
    s: &mut usize,
) {
    write_masked(&mk.x0, g.0, a, s);
    write_masked(&mk.u0, g.1, a, s);
    write_masked(&mk.x1, g.2, a, s);
    write_masked(&mk.u1, g.3, a, s);
}

/// Row-major list of the `true` entries of an `r × c` mask.
pub(crate) fn list(r: usize, c: usize, m: impl Fn(usize, usize) -> bool) -> Vec<(usize, usize)> {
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
