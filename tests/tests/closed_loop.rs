//! Closed-loop WAIR in the Rapier plant: every number asserted here is measured in the plant.
use std::path::PathBuf;
use wair::{RunHooks, Scenario, Summary};

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("wair-tests-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d.join(name)
}

fn run(mut s: Scenario) -> Summary {
    s.output.no_log = true;
    s.output.summary = Some(tmp(&format!("{}-{}.summary.json", s.stem(), s.thrust)));
    wair::run(&s, &RunHooks::default()).expect("run").summary
}

fn row(s: &Summary) -> String {
    format!(
        "{:>5.1}° climbed {:.3} m fell {} max cone {:.3} at-limit {:.1} % slip {:.2} mm thrust share {:.3} peak torque {:.2} N·m",
        s.slope_deg,
        s.climbed_m,
        s.fell,
        s.max_cone_use,
        s.cone_limit_fraction * 100.0,
        s.max_slip_m * 1e3,
        s.thrust_share,
        s.peak_joint_torque_nm
    )
}

/// The paper's slopes: Husky climbs 2 m at 0, 10, 20, 30 and 45° without falling, inside the
/// friction cone, with at most 1 cm slip per stance; thrust share rises with slope — with the
/// default (leaned) stance.
#[test]
fn climbs_the_papers_slopes() {
    assert_climbs_the_papers_slopes(Scenario::default().lean);
}

/// The same in the paper's own stance (feet under the hips, `lean = 0`).
#[test]
fn climbs_the_papers_slopes_in_the_papers_stance() {
    assert_climbs_the_papers_slopes(0.0);
}

fn assert_climbs_the_papers_slopes(lean: f64) {
    let slopes = [0.0, 10.0, 20.0, 30.0, 45.0];
    let summaries: Vec<Summary> = std::thread::scope(|sc| {
        let handles: Vec<_> = slopes
            .iter()
            .map(|&slope| sc.spawn(move || run(Scenario { slope_deg: slope, lean, ..Default::default() })))
            .collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    });
    for s in &summaries {
        println!("{}", row(s));
    }
    for s in &summaries {
        assert!(!s.fell, "{}° fell: {}", s.slope_deg, s.fall_reason);
        assert!(s.climbed_m >= 2.0, "{}° climbed only {} m", s.slope_deg, s.climbed_m);
        assert!(s.max_cone_use <= 1.0 + 1e-9, "{}° cone use {}", s.slope_deg, s.max_cone_use);
        assert!(s.max_slip_m <= 0.01, "{}° slipped {} m in one stance", s.slope_deg, s.max_slip_m);
    }
    for w in summaries.windows(2) {
        assert!(
            w[1].thrust_share > w[0].thrust_share,
            "thrust share does not rise: {}° {} vs {}° {}",
            w[0].slope_deg,
            w[0].thrust_share,
            w[1].slope_deg,
            w[1].thrust_share
        );
    }
}

/// Thrusters off in the paper's stance (`lean = 0`; the leaned recipe is [`leaned`]).
fn thrust_off(slope_deg: f64, gait: wair::GaitKind) -> Summary {
    let s = run(Scenario {
        slope_deg,
        gait,
        thrust: false,
        lean: 0.0,
        distance_m: 0.5,
        duration_s: 8.0,
        ..Default::default()
    });
    println!("{}", row(&s));
    s
}

/// Thrusters off beyond atan(μ) = 45°: the run fails detectably (a fall or more than 1 cm slip),
/// for every gait and both stances — and ends in a summary, not an error (the crawl's plan once asked for a leg
/// beyond the thigh + shin reach there and aborted the run).
#[test]
fn thrusters_off_steep_slope_fails() {
    for gait in wair::GaitKind::ALL {
        let paper = thrust_off(50.0, gait);
        let leaned = run(Scenario {
            slope_deg: 50.0,
            gait,
            thrust: false,
            distance_m: 0.5,
            duration_s: 8.0,
            ..Default::default()
        });
        println!("{} (leaned)", row(&leaned));
        for (stance, steep) in [("paper", paper), ("leaned", leaned)] {
            assert!(
                steep.fell || steep.max_slip_m > 0.01,
                "50° {} ({stance} stance) without thrust neither fell nor slipped",
                gait.name()
            );
        }
    }
}

/// Thrusters off at `slope_deg` with `gait`: climbs the scenario's 0.5 m without a fall, slip
/// ≤ 1 cm per stance.
fn assert_climbs_without_thrust(slope_deg: f64, gait: wair::GaitKind) {
    let s = thrust_off(slope_deg, gait);
    let what = format!("{slope_deg}° {} without thrust", gait.name());
    assert!(!s.fell, "{what} fell: {}", s.fall_reason);
    assert!(s.climbed_m >= 0.5, "{what} climbed {} m", s.climbed_m);
    assert!(s.max_slip_m <= 0.01, "{what} slipped {} m", s.max_slip_m);
}

/// Thrusters off below atan(μ), with three feet on the ground: the crawl climbs 20°.
#[test]
fn thrusters_off_crawl_climbs_20_degrees() {
    assert_climbs_without_thrust(20.0, wair::GaitKind::Crawl);
}

/// Thrusters off below atan(μ), trot-type gait: the walking trot (duty 0.625, a pair always
/// down) climbs 20°.
#[test]
fn thrusters_off_walking_trot_climbs_20_degrees() {
    assert_climbs_without_thrust(20.0, wair::GaitKind::WalkingTrot);
}

/// Thrusters off at 25°: with the default posture the walking trot falls (the pair's hind foot
/// needs more than the 40 N bound); crouched (COM 0.22 m) with a 45 N bound it climbs.
#[test]
fn thrusters_off_crouched_walking_trot_climbs_25_degrees() {
    let mut sc = Scenario {
        slope_deg: 25.0,
        gait: wair::GaitKind::WalkingTrot,
        thrust: false,
        lean: 0.0,
        distance_m: 0.5,
        duration_s: 8.0,
        ..Default::default()
    };
    sc.mpc.problem.grf_max = 45.0;
    sc.mpc.problem.reference.height = 0.22;
    let s = run(sc);
    println!("{}", row(&s));
    assert!(!s.fell, "crouched 25° walking trot fell: {}", s.fall_reason);
    assert!(s.climbed_m >= 0.5 && s.max_slip_m <= 0.01, "climbed {} m, slip {} m", s.climbed_m, s.max_slip_m);
}

/// The thrust-less recipe for steep slopes: walking trot, stance lean 1 (footholds `h tan θ` down
/// the slope, legs plumb under the COM) at COM height 0.20 m, with the planner's friction μ_plan
/// between tan θ and the plant's μ.
fn leaned(slope_deg: f64, mu: f64, mu_plan: f64) -> Summary {
    let mut sc = Scenario {
        slope_deg,
        gait: wair::GaitKind::WalkingTrot,
        thrust: false,
        mu,
        mu_plan,
        lean: 1.0,
        distance_m: 0.5,
        duration_s: 8.0,
        ..Default::default()
    };
    sc.mpc.problem.reference.height = 0.20;
    let s = run(sc);
    println!("{}", row(&s));
    s
}

/// Thrusters off at 35° and 40° (below atan μ = 45°): leaned, the walking trot climbs without a
/// fall and with slip ≤ 1 cm, and its joints stay clear of the 10 N·m limit that stops the
/// unleaned stance at 25–30°.
#[test]
fn thrusters_off_leaned_walking_trot_climbs_35_and_40_degrees() {
    for (deg, mu_plan) in [(35.0, 0.85), (40.0, 0.9)] {
        let s = leaned(deg, 1.0, mu_plan);
        assert!(!s.fell, "{deg}° fell: {}", s.fall_reason);
        assert!(
            s.climbed_m >= 0.5 && s.max_slip_m <= 0.01,
            "{deg}°: climbed {} m, slip {} m",
            s.climbed_m,
            s.max_slip_m
        );
        assert!(s.peak_joint_torque_nm < 9.0, "{deg}°: joints at {} N·m", s.peak_joint_torque_nm);
    }
}

/// The thrust-less limit follows the friction: with μ = 0.6 (atan μ = 31°) the same recipe
/// (μ_plan = 0.85 μ) climbs 25° and fails detectably at 35°.
#[test]
fn thrusters_off_limit_follows_friction() {
    let below = leaned(25.0, 0.6, 0.51);
    assert!(
        !below.fell && below.climbed_m >= 0.5 && below.max_slip_m <= 0.01,
        "25° at μ 0.6: {}",
        row(&below)
    );
    let above = leaned(35.0, 0.6, 0.51);
    assert!(above.fell || above.max_slip_m > 0.01, "35° at μ 0.6 neither fell nor slipped: {}", row(&above));
}

/// Thrusters off below atan(μ) with the default trot: the target is a successful climb.
/// Measured: it does not hold — the thrust-less duty-0.5 trot falls even on flat ground (after
/// 3.7 s at 0°, 0.67 s at 20°): at every pair switch there is a knot where no foot may carry
/// force, which thrust bridges and nothing else does (see the walking trot and the README).
/// Kept as a visible known failure.
#[test]
#[ignore = "known failure: the thrust-less trot falls on every slope, 0 deg included (README, Results)"]
fn thrusters_off_gentle_slope_climbs() {
    assert_climbs_without_thrust(20.0, wair::GaitKind::Trot);
}

/// Same scenario and seed → bit-identical measured results (wall-clock fields excluded).
#[test]
fn runs_are_deterministic() {
    let s = Scenario { slope_deg: 20.0, duration_s: 1.0, distance_m: 5.0, ..Default::default() };
    let mut noisy = s.clone();
    noisy.plant.noise.position = 1e-4;
    noisy.plant.noise.joint_angle = 1e-4;
    for sc in [s, noisy] {
        let a = run(sc.clone());
        let b = run(sc);
        assert_eq!(a.climbed_m.to_bits(), b.climbed_m.to_bits());
        assert_eq!(a.max_cone_use.to_bits(), b.max_cone_use.to_bits());
        assert_eq!(a.max_slip_m.to_bits(), b.max_slip_m.to_bits());
        assert_eq!(a.mean_thrust_n.to_bits(), b.mean_thrust_n.to_bits());
        assert_eq!(a.peak_joint_torque_nm.to_bits(), b.peak_joint_torque_nm.to_bits());
        assert_eq!(a.scp_iterations_mean.to_bits(), b.scp_iterations_mean.to_bits());
    }
}

/// Bad scenarios and paths are errors naming the field or path, before anything runs.
#[test]
fn bad_input_is_rejected() {
    let e = wair::run(&Scenario { slope_deg: -5.0, ..Default::default() }, &RunHooks::default()).unwrap_err();
    assert!(e.to_string().contains("slope_deg"), "{e}");
    let mut s = Scenario::default();
    s.output.mcap = Some(PathBuf::from("/nonexistent-dir/x.mcap"));
    s.output.summary = Some(tmp("bad.summary.json"));
    let e = wair::run(&s, &RunHooks::default()).unwrap_err();
    assert!(e.to_string().contains("/nonexistent-dir/x.mcap"), "{e}");
    let mut s = Scenario::default();
    s.output.no_log = true;
    s.output.summary = Some(PathBuf::from("/nonexistent-dir/s.json"));
    let e = wair::run(&s, &RunHooks::default()).unwrap_err();
    assert!(e.to_string().contains("/nonexistent-dir/s.json"), "{e}");
}
