//! `Mpc::set_mu` and `Mpc::set_thrust_max`: the friction coefficient and the thrust limit
//! change between ticks as values only — no QP structure is rebuilt — and the plans respect the
//! new values; setting the value in use changes nothing, bit for bit.

use colloc::{Formulation, Mpc, MpcSettings, Plan};
use hrom::layout::{self, standing_state};
use hrom::{Model, Params, State};
use nalgebra::Vector3;

fn start() -> (Model, State) {
    let p = Params::husky();
    let model = Model::new(p, 45f64.to_radians()).unwrap();
    (model, standing_state(&Vector3::new(0.0, 0.0, p.nominal_leg_length), p.nominal_height()))
}

fn settings(formulation: Formulation) -> MpcSettings {
    let mut s = MpcSettings::default();
    s.problem.formulation = formulation;
    s.problem.grf_max = 40.0;
    s
}

/// Bits of every knot input of a plan.
fn bits(p: &Plan) -> Vec<u64> {
    p.u.iter().flat_map(|u| u.iter().map(|v| v.to_bits())).collect()
}

/// Largest `‖f_t‖ / f_n` over the loaded stance feet of a plan, and its largest thrust (N).
fn extremes(p: &Plan) -> (f64, f64) {
    let mut cone = 0.0f64;
    let mut thrust = 0.0f64;
    for (k, u) in p.u.iter().enumerate() {
        for leg in 0..4 {
            let f = layout::grf(u, leg);
            if p.force_ok[k][leg] && f.z > 1.0 {
                cone = cone.max(f.xy().norm() / f.z);
            }
        }
        thrust = thrust.max(layout::thrust(u).norm());
    }
    (cone, thrust)
}

fn run(mpc: &mut Mpc, x: &State, ticks: usize, change: impl Fn(&mut Mpc, usize)) -> Vec<Plan> {
    (0..ticks)
        .map(|i| {
            change(mpc, i);
            mpc.tick(0.02 * i as f64, x).unwrap().clone()
        })
        .collect()
}

#[test]
fn same_value_is_bit_identical() {
    for f in [Formulation::Torso { joint_torque_max: 10.0 }, Formulation::Full] {
        let (model, x) = start();
        let mut a = Mpc::new(model, settings(f)).unwrap();
        let mut b = Mpc::new(model, settings(f)).unwrap();
        let pa = run(&mut a, &x, 6, |_, _| {});
        let pb = run(&mut b, &x, 6, |m, _| {
            m.set_mu(0.7).unwrap();
            m.set_thrust_max(78.48).unwrap();
        });
        for (p, q) in pa.iter().zip(&pb) {
            assert_eq!(bits(p), bits(q), "{f:?}");
        }
    }
}

#[test]
fn lower_mu_and_thrust_limit_are_respected_without_rebuilding() {
    for f in [Formulation::Torso { joint_torque_max: 10.0 }, Formulation::Full] {
        let (model, x) = start();
        let mut mpc = Mpc::new(model, settings(f)).unwrap();
        let built = mpc.structures_built();
        let (cone0, _) = extremes(&run(&mut mpc, &x, 4, |_, _| {})[3]);
        assert!(cone0 > 0.5, "{f:?}: the nominal plan uses its cone ({cone0:.3})");
        let plans = run(&mut mpc, &x, 8, |m, i| {
            if i == 0 {
                m.set_mu(0.4).unwrap();
                m.set_thrust_max(50.0).unwrap();
            }
        });
        assert_eq!(mpc.structures_built(), built, "{f:?}: a value change rebuilt a structure");
        assert_eq!((mpc.mu(), mpc.thrust_max()), (0.4, 50.0));
        let (cone, thrust) = extremes(plans.last().unwrap());
        println!(
            "{f:?}: max cone ratio {cone0:.3} at mu 0.7 -> {cone:.3} at mu 0.4, max thrust {thrust:.1} N"
        );
        assert!(cone <= 0.4 * (1.0 + 1e-3) + 1e-6, "{f:?}: {cone}");
        assert!(thrust <= 50.0 * (1.0 + 1e-3), "{f:?}: {thrust}");
        // a planner built with those values uses its cone as far
        let mut s = settings(f);
        s.problem.mu = 0.4;
        s.problem.thrust_max = 50.0;
        let mut fresh = Mpc::new(model, s).unwrap();
        let (c2, _) = extremes(run(&mut fresh, &x, 12, |_, _| {}).last().unwrap());
        assert!((c2 - cone).abs() < 0.02, "{f:?}: {c2} vs {cone}");
    }
}

#[test]
fn bad_values_are_refused_and_keep_the_old_ones() {
    let (model, _) = start();
    let mut mpc = Mpc::new(model, settings(Formulation::Full)).unwrap();
    for mu in [0.0, -0.1, f64::NAN, 11.0] {
        let e = mpc.set_mu(mu).unwrap_err().to_string();
        assert!(e.contains("mu"), "{e}");
    }
    assert_eq!(mpc.mu(), 0.7);
    assert!(mpc.set_thrust_max(0.0).unwrap_err().to_string().contains("thrust_max"));
    assert!(mpc.set_thrust_max(f64::INFINITY).is_err());
    assert_eq!(mpc.thrust_max(), 78.48);
    let mut s = settings(Formulation::Full);
    s.problem.thrust_max = 0.0;
    let mut off = Mpc::new(model, s).unwrap();
    let e = off.set_thrust_max(30.0).unwrap_err().to_string();
    assert!(e.contains("without thrust"), "{e}");
}
