//! Shared generators of the hrom integration tests.
#![allow(dead_code, missing_docs)]
use hrom::layout;
use hrom::so3::exp;
use hrom::{Input, Params, State};
use nalgebra::Vector3;
use proptest::prelude::*;

/// Raw numbers from which a state and an input are built.
#[derive(Debug, Clone)]
pub struct Sample {
    pub q: [f64; 12],
    pub qd: [f64; 12],
    pub rot: [f64; 3],
    pub p: [f64; 3],
    pub w: [f64; 3],
    pub v: [f64; 3],
    pub u: [f64; 27],
}

/// Strategy over states and inputs in the joint box, attitudes up to ~1 rad, COM heights from
/// 0.15 m (feet deep in the ground) to 0.40 m (feet in the air), slopes chosen by the caller.
pub fn sample() -> impl Strategy<Value = Sample> {
    let lim = Params::husky().limits;
    let q = proptest::array::uniform12(0.0..1.0f64).prop_map(move |a| {
        let mut q = [0.0; 12];
        for leg in 0..4 {
            q[3 * leg] = lim.phi[0] + (lim.phi[1] - lim.phi[0]) * a[3 * leg];
            q[3 * leg + 1] = lim.gamma[0] + (lim.gamma[1] - lim.gamma[0]) * a[3 * leg + 1];
            q[3 * leg + 2] = lim.r[0] + (lim.r[1] - lim.r[0]) * a[3 * leg + 2];
        }
        q
    });
    (
        q,
        proptest::array::uniform12(-3.0..3.0f64),
        proptest::array::uniform3(-0.6..0.6f64),
        (-0.5..0.5f64, -0.5..0.5f64, 0.15..0.40f64),
        proptest::array::uniform3(-3.0..3.0f64),
        proptest::array::uniform3(-1.0..1.0f64),
        proptest::collection::vec(-40.0..40.0f64, 27),
    )
        .prop_map(|(q, qd, rot, p, w, v, u)| Sample {
            q,
            qd,
            rot,
            p: [p.0, p.1, p.2],
            w,
            v,
            u: core::array::from_fn(|i| u[i]),
        })
}

impl Sample {
    pub fn state(&self) -> State {
        let mut x = State::zeros();
        x.as_mut_slice()[0..12].copy_from_slice(&self.q);
        x.as_mut_slice()[12..24].copy_from_slice(&self.qd);
        layout::set_rotation(&mut x, &exp(&Vector3::from(self.rot)));
        layout::set_position(&mut x, &Vector3::from(self.p));
        layout::set_omega(&mut x, &Vector3::from(self.w));
        layout::set_velocity(&mut x, &Vector3::from(self.v));
        x
    }
    pub fn input(&self) -> Input {
        Input::from_column_slice(&self.u)
    }
}

/// Fourth-order central difference of `g` along `dir`: error O(ε⁴) truncation, O(1e-16 |g| / ε)
/// round-off.
pub fn central_diff<const N: usize, const M: usize>(
    g: impl Fn(&nalgebra::SVector<f64, N>) -> nalgebra::SVector<f64, M>,
    x: &nalgebra::SVector<f64, N>,
    j: usize,
    eps: f64,
) -> nalgebra::SVector<f64, M> {
    let at = |s: f64| {
        let mut y = *x;
        y[j] += s * eps;
        g(&y)
    };
    (at(-2.0) - at(2.0) + (at(1.0) - at(-1.0)) * 8.0) / (12.0 * eps)
}

/// `|a − b| ≤ abs + rel · max(|a|, |b|)` entrywise; returns the worst offending entry.
pub fn close<const R: usize, const C: usize>(
    a: &nalgebra::SMatrix<f64, R, C>,
    b: &nalgebra::SMatrix<f64, R, C>,
    rel: f64,
    abs: f64,
) -> Result<(), String> {
    for i in 0..R {
        for j in 0..C {
            let (x, y) = (a[(i, j)], b[(i, j)]);
            if (x - y).abs() > abs + rel * x.abs().max(y.abs()) {
                return Err(format!("entry ({i},{j}): analytic {x:e} vs finite difference {y:e}"));
            }
        }
    }
    Ok(())
}
