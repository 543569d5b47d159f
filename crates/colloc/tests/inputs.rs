//! Bad input is an error naming the field; a failed QP is a status, never a panic; plans are
//! bit-identical across planners, reuse and threads.

use colloc::{
    CollocError, GaitSchedule, Mpc, MpcSettings, Plan, PlanSample, Planner, ProblemSettings, ScpSettings,
    ScpStatus,
};
use hrom::layout::standing_state;
use hrom::{Model, Params, State};
use nalgebra::Vector3;

fn model() -> Model {
    Model::new(Params::husky(), 0.5).unwrap()
}

fn x0() -> State {
    let p = Params::husky();
    standing_state(&Vector3::new(0.0, 0.0, 0.3), p.nominal_height())
}

fn field(e: CollocError) -> &'static str {
    match e {
        CollocError::OutOfRange { field, .. }
        | CollocError::NonFinite { field, .. }
        | CollocError::InconsistentGait { field, .. } => field,
        other => panic!("unexpected {other:?}"),
    }
}

fn planner_err(ps: ProblemSettings) -> &'static str {
    field(Planner::new(model(), ps, ScpSettings::default()).err().expect("must fail"))
}

#[test]
fn too_few_knots() {
    let ps = ProblemSettings { knots: 1, ..Default::default() };
    assert_eq!(planner_err(ps), "knots");
}

#[test]
fn non_positive_step() {
    let mut ps = ProblemSettings::default();
    ps.gait.period = -0.5;
    assert_eq!(planner_err(ps), "h");
    let mut ps = ProblemSettings::default();
    ps.gait.period = 0.0;
    assert_eq!(planner_err(ps), "h");
    let ps = ProblemSettings { intervals_per_period: 0, ..Default::default() };
    assert_eq!(planner_err(ps), "intervals_per_period");
}

#[test]
fn bad_friction_and_thrust() {
    for mu in [0.0, -0.3, f64::NAN] {
        let ps = ProblemSettings { mu, ..Default::default() };
        assert_eq!(planner_err(ps), "mu");
    }
    let ps = ProblemSettings { thrust_max: -1.0, ..Default::default() };
    assert_eq!(planner_err(ps), "thrust_max");
    for s in [0.0, -0.5, 1.5, f64::NAN] {
        let ps = ProblemSettings { transition_mu_scale: s, ..Default::default() };
        assert_eq!(planner_err(ps), "transition_mu_scale");
    }
    for a in [-1.0, 181.0, f64::NAN] {
        let ps = ProblemSettings { transition_angle_deg: a, ..Default::default() };
        assert_eq!(planner_err(ps), "transition_angle_deg");
    }
}

#[test]
fn inconsistent_gait() {
    let mut ps = ProblemSettings::default();
    ps.gait.phase_offset[1] = 0.3; // touchdown between knots of a 16-interval grid
    assert_eq!(planner_err(ps), "gait.phase_offset[1]");
    let mut ps = ProblemSettings::default();
    ps.gait.duty[2] = 0.0;
    assert_eq!(planner_err(ps), "gait.duty[2]");
    let ps = ProblemSettings { gait: GaitSchedule::crawl(), intervals_per_period: 6, ..Default::default() }; // crawl lifts off at 3/4 of the period: not on a 6-grid
    assert_eq!(planner_err(ps), "gait.duty[0]");
}

#[test]
fn nan_initial_state() {
    let mut pl = Planner::new(model(), ProblemSettings::default(), ScpSettings::default()).unwrap();
    let mut x = x0();
    x[30] = f64::NAN;
    assert_eq!(field(pl.plan(0.0, &x).err().unwrap()), "x0");
    let mut mpc = Mpc::new(model(), MpcSettings::default()).unwrap();
    assert_eq!(field(mpc.tick(0.0, &x).err().unwrap()), "x0");
    assert_eq!(field(mpc.tick(f64::NAN, &x0()).err().unwrap()), "t0");
}

#[test]
fn bad_scp_settings() {
    let scp = ScpSettings { shrink: 1.5, ..Default::default() };
    let e = Planner::new(model(), ProblemSettings::default(), scp).err().unwrap();
    assert_eq!(field(e), "scp.shrink");
}

/// Clarabel capped at one interior-point iteration cannot solve: the planner reports
/// `QpFailed` with the (initial-guess) plan instead of panicking.
#[test]
fn failed_qp_is_a_status() {
    let scp = ScpSettings { qp_max_iter: 1, ..Default::default() };
    let ps = ProblemSettings { knots: 5, ..Default::default() };
    let mut pl = Planner::new(model(), ps, scp).unwrap();
    let plan = pl.plan(0.0, &x0()).unwrap();
    assert_eq!(plan.report.status, ScpStatus::QpFailed);
    assert_eq!(plan.x.len(), 5);
    assert!(plan.x.iter().all(|x| x.iter().all(|v| v.is_finite())));
}

/// FNV-1a over the `to_bits()` of every number of a plan (knot times, states, inputs, slopes,
/// contact flags, foot targets) and of its report except the wall time.
fn digest(plans: &[&Plan]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    let mut word = |v: u64| {
        for b in v.to_le_bytes() {
            h ^= b as u64;
            h = h.wrapping_mul(0x0000_0100_0000_01b3);
        }
    };
    for p in plans {
        for k in 0..p.knots() {
            word(p.t[k].to_bits());
            p.x[k].iter().chain(p.u[k].iter()).chain(p.xdot[k].iter()).for_each(|v| word(v.to_bits()));
            for leg in 0..4 {
                word(p.force_ok[k][leg] as u64);
                p.foot_target[k][leg].iter().for_each(|v| word(v.to_bits()));
            }
        }
        p.stance.iter().flatten().for_each(|&s| word(s as u64));
        let r = &p.report;
        for v in [r.status as u64, r.scp_iterations as u64, r.qp_solves as u64, r.qp_iterations as u64] {
            word(v);
        }
        for v in [r.max_defect, r.max_defect_full, r.max_cone_use, r.mean_thrust_n, r.cost, r.trust_radius] {
            word(v.to_bits());
        }
    }
    h
}

/// An open-loop plan of the default (full) transcription on 30°, 5 knots.
fn open_loop(pl: &mut Planner) -> u64 {
    digest(&[&pl.plan(0.0, &x0()).unwrap()])
}

fn open_loop_planner() -> Planner {
    let ps = ProblemSettings { knots: 5, ..Default::default() };
    Planner::new(Model::new(Params::husky(), 30f64.to_radians()).unwrap(), ps, ScpSettings::default())
        .unwrap()
}

/// The closed loop's use of the default MPC (torso transcription), 45°: ticks at 50 Hz (off the
/// 62.5 ms knot grid) from the state the previous plan predicts, the slope estimate moving under
/// it, then a reset and a cold start off the grid.
fn mpc_sequence(mpc: &mut Mpc) -> u64 {
    let mut x = x0();
    let mut s = PlanSample::default();
    let mut plans = Vec::new();
    for i in 0..12 {
        let t = 0.3 + 0.02 * i as f64;
        mpc.set_slope(f64::to_radians(45.0 + 0.3 * i as f64)).unwrap();
        plans.push(mpc.tick(t, &x).unwrap().clone());
        mpc.sample(t + 0.02, &mut s);
        x = s.x;
    }
    mpc.reset();
    plans.push(mpc.tick(0.5137, &x).unwrap().clone());
    digest(&plans.iter().collect::<Vec<_>>())
}

fn mpc() -> Mpc {
    Mpc::new(Model::new(Params::husky(), 45f64.to_radians()).unwrap(), MpcSettings::default()).unwrap()
}

/// Bit-identical plans wherever a difference could enter within a build: a second `Planner` / `Mpc`
/// built after the first (allocator state, Clarabel's per-solve timer map with its randomly seeded
/// hasher), a workspace reused for a second plan or a second sequence after `reset`, and threads —
/// four planners and two MPCs solving at once, one MPC moved to a worker thread as the closed
/// loop does. (Across processes and builds the numbers are pinned by `tests/digests.rs`.)
#[test]
fn deterministic() {
    let mut first = open_loop_planner();
    let reference = open_loop(&mut first);
    assert_eq!(open_loop(&mut first), reference, "a reused planner planned differently");
    assert_eq!(open_loop(&mut open_loop_planner()), reference, "a second planner planned differently");
    let mut m1 = mpc();
    let seq = mpc_sequence(&mut m1);
    assert_eq!(mpc_sequence(&mut mpc()), seq, "a second MPC ticked differently");
    // the reused MPC: `reset` before the sequence, whose first tick then cold-starts as on a new one
    m1.reset();
    assert_eq!(mpc_sequence(&mut m1), seq, "an MPC reused after reset ticked differently");

    std::thread::scope(|scope| {
        let planners: Vec<_> = (0..4).map(|_| scope.spawn(|| open_loop(&mut open_loop_planner()))).collect();
        let mpcs: Vec<_> = (0..2).map(|_| scope.spawn(|| mpc_sequence(&mut mpc()))).collect();
        for (i, p) in planners.into_iter().enumerate() {
            assert_eq!(p.join().unwrap(), reference, "planner on thread {i}");
        }
        for (i, m) in mpcs.into_iter().enumerate() {
            assert_eq!(m.join().unwrap(), seq, "MPC on thread {i}");
        }
    });
    // built here, ticked on another thread (the closed loop's worker)
    let mut moved = mpc();
    assert_eq!(
        std::thread::spawn(move || mpc_sequence(&mut moved)).join().unwrap(),
        seq,
        "MPC moved to a thread"
    );
}

/// Sampling a plan: knots are reproduced, R stays on SO(3), contact follows the gait.
#[test]
fn plan_sampling() {
    let ps = ProblemSettings { knots: 9, intervals_per_period: 8, ..Default::default() };
    let mut pl = Planner::new(model(), ps, ScpSettings::default()).unwrap();
    let plan = pl.plan(0.0, &x0()).unwrap();
    assert_eq!(plan.report.status, ScpStatus::Converged, "{:?}", plan.report);
    let mut s = colloc::PlanSample::default();
    for k in 0..plan.knots() {
        plan.sample(plan.t[k], &mut s);
        assert!((s.x - plan.x[k]).amax() < 1e-9);
        assert!((s.u - plan.u[k]).amax() < 1e-12);
    }
    plan.sample(0.1, &mut s);
    let r = hrom::layout::rotation(&s.x);
    assert!((r.transpose() * r - nalgebra::Matrix3::identity()).amax() < 1e-12);
    assert_eq!(s.stance, [true, false, false, true]);
    plan.sample(0.3, &mut s);
    assert_eq!(s.stance, [false, true, true, false]);
}

/// A crawl (one leg in swing at a time) on 30° also converges: the gait is data.
#[test]
fn crawl_plan_converges() {
    let ps = ProblemSettings {
        gait: GaitSchedule::crawl(),
        knots: 9,
        intervals_per_period: 8,
        ..Default::default()
    };
    let m = Model::new(Params::husky(), 30f64.to_radians()).unwrap();
    let mut pl = Planner::new(m, ps, ScpSettings::default()).unwrap();
    let plan = pl.plan(0.0, &x0()).unwrap();
    println!("crawl 30°: {:?}", plan.report);
    assert_eq!(plan.report.status, ScpStatus::Converged, "{:?}", plan.report);
    assert!(plan.report.max_cone_use <= 1.0 + 1e-6);
}

/// `Mpc::set_gravity`: the slope's own gravity `g_S(θ)` plans exactly as `set_slope(θ)`; a
/// lateral part changes the plan; a non-finite vector or one far from g is an error naming it and
/// keeps the old gravity (the next plan is the same as without the call).
#[test]
fn gravity_vector_of_the_planning_frame() {
    let th = 45f64.to_radians();
    let g = Params::husky().gravity;
    let tick = |mpc: &mut Mpc| digest(&[mpc.tick(0.3, &x0()).unwrap()]);
    let plain = tick(&mut mpc());
    let mut m = mpc();
    m.set_gravity(&hrom::gravity_in_slope_frame(g, th)).unwrap();
    assert_eq!(tick(&mut m), plain, "g_S(θ) planned differently from the slope θ");
    let roll = 3f64.to_radians();
    let mut m = mpc();
    m.set_gravity(&(Vector3::new(-th.sin() * roll.cos(), roll.sin(), -th.cos() * roll.cos()) * g)).unwrap();
    assert_ne!(tick(&mut m), plain, "the lateral part was ignored");
    for (bad, name) in [
        (Vector3::new(f64::NAN, 0.0, -g), "gravity"),
        (Vector3::new(0.0, 0.0, -0.2 * g), "gravity magnitude"),
    ] {
        let mut m = mpc();
        let e = m.set_gravity(&bad).expect_err("must fail").to_string();
        assert!(e.contains(name), "{bad}: {e}");
        assert_eq!(tick(&mut m), plain, "{bad} changed the plan");
    }
}
