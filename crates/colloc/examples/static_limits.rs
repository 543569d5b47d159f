//! Static joint-torque limit of a thrust-less four-foot stance on a slope: the smallest possible
//! max |joint torque| that holds Husky still, found as one SOCP (Clarabel) per stance geometry —
//! GRF `f_i` with `Σ f_i = −m g_S`, `Σ (c_i − p) × f_i = 0`, `‖f_t,i‖ ≤ μ f_n,i`, and
//! `|T_i f_i|_j ≤ t` with `T_i` the plant's knee-leg torque map ([`hrom::kinematics::KneeLeg::torque_map`]),
//! minimising t. Reported for the paper's stance (feet under the hips), the same crouched, the
//! leaned stance of `Reference::lean` and the best of a grid of heights and fore/aft foot offsets
//! (the grid's optimum often sits on its edge: a bound, not the true minimum).
//!
//! `cargo run --release -p colloc --example static_limits [mu]`
#![allow(non_snake_case)]
use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, NonnegativeConeT, SecondOrderConeT, SolverStatus,
    ZeroConeT,
};
use colloc::Reference;
use hrom::kinematics::leg_ik_from_hip;
use hrom::kinematics::KneeLeg;
use hrom::so3::skew;
use hrom::Params;
use nalgebra::Vector3;

/// Stance geometry in the slope frame: COM height and the feet's along-slope offsets from under
/// the hips (m).
#[derive(Clone, Copy, Debug)]
struct Stance {
    height: f64,
    front: f64,
    hind: f64,
}

/// Smallest max |joint torque| (N·m) holding the stance statically, or None (unreachable or
/// infeasible).
fn min_max_torque(p: &Params, theta: f64, mu: f64, st: Stance) -> Option<f64> {
    let com = Vector3::new(0.0, 0.0, st.height);
    let weight = hrom::dynamics::gravity_in_slope_frame(p.gravity, theta) * p.mass;
    let n = 13; // 4 × f_i, t
    let mut rows: Vec<Vec<f64>> = Vec::new();
    let mut b = Vec::new();
    let mut push = |coef: &[(usize, f64)], rhs: f64| {
        let mut r = vec![0.0; n];
        for &(c, v) in coef {
            r[c] = v;
        }
        rows.push(r);
        b.push(rhs);
    };
    let mut feet = Vec::new();
    for i in 0..4 {
        let hip = com + p.hip_offset[i];
        let dx = if i < 2 { st.front } else { st.hind };
        let c = Vector3::new(hip.x + dx, hip.y, 0.0);
        let q = leg_ik_from_hip(&(c - hip), &p.limits).ok()?;
        feet.push((skew(&(c - com)), KneeLeg::from_params(p).torque_map(&q)));
    }
    // zero cone: force and moment balance
    for a in 0..3 {
        push(&(0..4).map(|i| (3 * i + a, 1.0)).collect::<Vec<_>>(), -weight[a]);
    }
    for a in 0..3 {
        let coef: Vec<_> = (0..4).flat_map(|i| (0..3).map(move |k| (i, k))).collect();
        push(&coef.iter().map(|&(i, k)| (3 * i + k, feet[i].0[(a, k)])).collect::<Vec<_>>(), 0.0);
    }
    // nonnegative: ±τ_ij − t ≤ 0
    for (i, (_, map)) in feet.iter().enumerate() {
        for j in 0..3 {
            for s in [1.0, -1.0] {
                let mut coef: Vec<_> = (0..3).map(|k| (3 * i + k, s * map[(j, k)])).collect();
                coef.push((12, -1.0));
                push(&coef, 0.0);
            }
        }
    }
    // second-order: (μ f_z, f_x, f_y)
    for i in 0..4 {
        for (k, w) in [(2, mu), (0, 1.0), (1, 1.0)] {
            push(&[(3 * i + k, -w)], 0.0);
        }
    }
    let cones = [
        ZeroConeT(6),
        NonnegativeConeT(24),
        SecondOrderConeT(3),
        SecondOrderConeT(3),
        SecondOrderConeT(3),
        SecondOrderConeT(3),
    ];
    let A = CscMatrix::from(&rows);
    let P = CscMatrix::<f64>::zeros((n, n));
    let mut q = vec![0.0; n];
    q[12] = 1.0;
    let settings = DefaultSettingsBuilder::default().verbose(false).build().ok()?;
    let mut solver = DefaultSolver::new(&P, &q, &A, &b, &cones, settings).ok()?;
    solver.solve();
    (solver.solution.status == SolverStatus::Solved).then(|| solver.solution.x[12])
}

fn main() {
    let p = Params::husky();
    let mu: f64 = std::env::args().nth(1).and_then(|s| s.parse().ok()).unwrap_or(1.0);
    let show = |t: Option<f64>| t.map_or("infeasible".to_string(), |t| format!("{t:5.2} N·m"));
    println!("thrust-less 4-foot stance, mu = {mu}: min over GRF of max |joint torque|");
    println!("slope | feet under hips, h 0.2585 (paper) | under hips, h 0.20 | leaned, h 0.20 (lean 1) | best of grid (h, front, hind)");
    for deg in [0.0, 10.0, 20.0, 25.0, 30.0, 35.0, 40.0f64] {
        let th = deg.to_radians();
        let paper = min_max_torque(&p, th, mu, Stance { height: 0.2585, front: 0.0, hind: 0.0 });
        let crouched = min_max_torque(&p, th, mu, Stance { height: 0.20, front: 0.0, hind: 0.0 });
        let rf = Reference { height: 0.20, lean: 1.0, ..Reference::default() };
        let shift = rf.lean_shift(th, &p);
        let leaned = min_max_torque(&p, th, mu, Stance { height: 0.20, front: shift, hind: shift });
        let mut best: Option<(f64, Stance)> = None;
        for hi in 0..8 {
            for fi in 0..11 {
                for bi in 0..11 {
                    let st = Stance {
                        height: 0.16 + 0.02 * hi as f64,
                        front: -0.15 + 0.025 * fi as f64,
                        hind: -0.15 + 0.025 * bi as f64,
                    };
                    if let Some(t) = min_max_torque(&p, th, mu, st) {
                        if best.is_none_or(|(b, _)| t < b) {
                            best = Some((t, st));
                        }
                    }
                }
            }
        }
        let grid = best.map_or("infeasible".into(), |(t, s)| {
            format!("{t:5.2} N·m ({:.2}, {:+.3}, {:+.3})", s.height, s.front, s.hind)
        });
        println!("{deg:4.0}° | {} | {} | {} | {grid}", show(paper), show(crouched), show(leaned));
    }
}
