//! Analytic Jacobians against fourth-order central finite differences (relative 1e-6, absolute
//! 1e-8) on random states and inputs: feet in contact and in the air, slopes 0–120°.
mod common;
use common::{central_diff, close, sample};
use hrom::ground::{ground_force_jacobian, ground_forces, ground_jacobian};
use hrom::kinematics::{foot_position, foot_position_jacobian, foot_velocity, foot_velocity_jacobian};
use hrom::{Dfdu, Dfdx, Input, Jac3x, Model, Params, State, NU, NX};
use nalgebra::{SMatrix, SVector, Vector3};
use proptest::prelude::*;

fn fd_columns<const M: usize, const N: usize>(
    g: impl Fn(&SVector<f64, N>) -> SVector<f64, M>,
    x: &SVector<f64, N>,
    eps: f64,
) -> SMatrix<f64, M, N> {
    let mut out = SMatrix::<f64, M, N>::zeros();
    for j in 0..N {
        out.set_column(j, &central_diff(&g, x, j, eps));
    }
    out
}

/// A tangential foot speed (m/s), either sign: half the draws in the stick band |v| < v_eps =
/// 1e-4 m/s, where the tanh turns and where stance feet sit (the Jacobian is largest there,
/// ≈ μ_s f_z / v_eps), the other half log-uniform over 1e-4–5e-2 m/s (the Stribeck band around
/// v_s = 1e-3 m/s and sliding). A uniform draw over ±0.05 m/s put 0.2 % of the draws in the stick
/// band; `slip_speed_samples_the_stick_band` checks the split.
fn slip_speed() -> impl Strategy<Value = f64> {
    prop_oneof![
        -1e-4..1e-4f64,
        (any::<bool>(), -4.0..-1.3f64).prop_map(|(neg, e)| if neg {
            -(10f64.powf(e))
        } else {
            10f64.powf(e)
        }),
    ]
}

#[test]
fn slip_speed_samples_the_stick_band() {
    use proptest::strategy::ValueTree;
    let mut runner = proptest::test_runner::TestRunner::deterministic();
    let n = 10_000;
    let (mut stick, mut stribeck, mut sliding) = (0, 0, 0);
    for _ in 0..n {
        let v: f64 = slip_speed().new_tree(&mut runner).unwrap().current();
        assert!(v.abs() <= 0.0502, "{v}");
        match v.abs() {
            a if a < 1e-4 => stick += 1,
            a if a < 1e-2 => stribeck += 1,
            _ => sliding += 1,
        }
    }
    println!("slip speeds: {stick} in the stick band, {stribeck} in 1e-4–1e-2, {sliding} above, of {n}");
    // binomial(10 000, ½): σ = 50 draws; ±500 is 10 σ. The log-uniform half puts 2/2.7 of its draws
    // below 1e-2 m/s.
    assert!((stick as i64 - n / 2).abs() < 500, "{stick} of {n} in the stick band");
    assert!(stribeck > n / 4 && sliding > n / 20, "{stribeck} / {sliding}");
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(1000))]

    #[test]
    fn dynamics_jacobians_match_finite_differences(s in sample(), slope_deg in 0.0..120.0f64) {
        let m = Model::new(Params::husky(), slope_deg.to_radians()).unwrap();
        let (x, u) = (s.state(), s.input());
        let mut a = Dfdx::zeros();
        let mut b = Dfdu::zeros();
        m.jacobians(&x, &u, &mut a, &mut b);
        let f_of_x = |y: &State| { let mut d = State::zeros(); m.f(y, &u, &mut d); d };
        let f_of_u = |v: &Input| { let mut d = State::zeros(); m.f(&x, v, &mut d); d };
        let fa = fd_columns::<NX, NX>(f_of_x, &x, 1e-4);
        let fb = fd_columns::<NX, NU>(f_of_u, &u, 1e-3);
        prop_assert!(close(&a, &fa, 1e-6, 1e-8).is_ok(), "df/dx: {}", close(&a, &fa, 1e-6, 1e-8).unwrap_err());
        prop_assert!(close(&b, &fb, 1e-6, 1e-8).is_ok(), "df/du: {}", close(&b, &fb, 1e-6, 1e-8).unwrap_err());
    }

    #[test]
    fn foot_jacobians_match_finite_differences(s in sample(), leg in 0usize..4) {
        let p = Params::husky();
        let x = s.state();
        let mut jp = Jac3x::zeros();
        let mut jv = Jac3x::zeros();
        foot_position_jacobian(&p, &x, leg, &mut jp);
        foot_velocity_jacobian(&p, &x, leg, &mut jv);
        let fp = fd_columns::<3, NX>(|y| foot_position(&p, y, leg), &x, 1e-4);
        let fv = fd_columns::<3, NX>(|y| foot_velocity(&p, y, leg), &x, 1e-4);
        prop_assert!(close(&jp, &fp, 1e-6, 1e-8).is_ok(), "dp_f/dx: {}", close(&jp, &fp, 1e-6, 1e-8).unwrap_err());
        prop_assert!(close(&jv, &fv, 1e-6, 1e-8).is_ok(), "dv_f/dx: {}", close(&jv, &fv, 1e-6, 1e-8).unwrap_err());
    }

    #[test]
    fn ground_force_jacobian_matches_finite_differences(
        pz in -0.02..0.01f64, vx in slip_speed(), vy in slip_speed(), vz in -0.2..0.2f64,
    ) {
        let g = Params::husky().ground;
        let pv = SVector::<f64, 6>::new(0.1, -0.2, pz, vx, vy, vz);
        let fz = -g.k1 * pz - g.k2 * vz;
        // Stay off the kinks (p_z = 0, f_z = 0), where the force is not differentiable.
        prop_assume!(pz.abs() > 1e-4 && fz.abs() > 0.5);
        let force = |y: &SVector<f64, 6>| ground_force_jacobian(&g, &y.fixed_rows::<3>(0).into(), &y.fixed_rows::<3>(3).into()).0;
        let (_, dp, dv) = ground_force_jacobian(&g, &pv.fixed_rows::<3>(0).into(), &pv.fixed_rows::<3>(3).into());
        let mut a = SMatrix::<f64, 3, 6>::zeros();
        a.fixed_view_mut::<3, 3>(0, 0).copy_from(&dp);
        a.fixed_view_mut::<3, 3>(0, 3).copy_from(&dv);
        // The tanh has width 1e-4 m/s, so the step must be far below it; at ε = 1e-7 the
        // round-off of the difference quotient is ≈ 1e-16 |f| / ε ≈ 5e-8 N/(m/s) for |f| ≈ 50 N,
        // above the 1e-8 floor: the absolute tolerance is that round-off floor (×100).
        let eps = 1e-7;
        let fd = fd_columns::<3, 6>(force, &pv, eps);
        let floor = 1e-8 + 1e-14 * force(&pv).amax() / eps;
        prop_assert!(close(&a, &fd, 1e-6, floor).is_ok(), "du_g/d(p,v): {}", close(&a, &fd, 1e-6, floor).unwrap_err());
    }
}

#[test]
fn ground_jacobian_chains_foot_jacobians() {
    // The 12×42 ground Jacobian equals ∂f/∂p_f ∂p_f/∂x + ∂f/∂v_f ∂v_f/∂x, and its finite
    // difference, at a standing state with every foot loaded and sliding slowly.
    let p = Params::husky();
    let mut x = hrom::layout::standing_state(&Vector3::new(0.05, 0.02, 0.30), p.nominal_height() - 0.003);
    hrom::layout::set_velocity(&mut x, &Vector3::new(0.02, -0.01, -0.01));
    let mut a = SMatrix::<f64, 12, NX>::zeros();
    ground_jacobian(&p, &x, &mut a);
    let g = |y: &State| {
        let f = ground_forces(&p, y);
        SVector::<f64, 12>::from_fn(|i, _| f[i / 3][i % 3])
    };
    let eps = 1e-7;
    let fd = fd_columns::<12, NX>(g, &x, eps);
    // Absolute tolerance: the round-off floor of the difference quotient (see above).
    close(&a, &fd, 1e-6, 1e-8 + 1e-14 * g(&x).amax() / eps).unwrap();
}
