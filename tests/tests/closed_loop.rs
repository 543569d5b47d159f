//! Closed-loop WAIR in the Rapier plant with the defaults — the onboard estimator on IMU and
//! encoder frames (`estimator = "kf"`) — guarding the README's claims. Every number asserted is
//! measured in the plant; each bound says what it guards and what was measured when it was set.
use std::path::PathBuf;
use wair::{Estimator, GaitKind, RunHooks, Scenario, Summary};

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("wair-tests-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d.join(name)
}

fn run(mut s: Scenario) -> Summary {
    s.output.no_log = true;
    let tag = format!("{}-{}-{}-{}", s.stem(), s.thrust, s.seed, s.lean);
    s.output.summary = Some(tmp(&format!("{tag}-{:x}.summary.json", fxhash(&format!("{s:?}")))));
    wair::run(&s, &RunHooks::default()).expect("run").summary
}

/// A small stable hash for unique file names of parallel runs.
fn fxhash(s: &str) -> u64 {
    s.bytes().fold(0xcbf2_9ce4_8422_2325, |h, b| (h ^ u64::from(b)).wrapping_mul(0x100_0000_01b3))
}

/// Runs scenarios in parallel (each run's MPC has its own worker thread too).
fn run_all(scenarios: Vec<Scenario>) -> Vec<Summary> {
    std::thread::scope(|sc| {
        let handles: Vec<_> = scenarios.into_iter().map(|s| sc.spawn(move || run(s))).collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    })
}

fn row(s: &Summary) -> String {
    format!(
        "{:>5.1}° {} climbed {:.3} m fell {} at-limit {:.2} % slip {:.2} mm thrust share {:.3} peak torque {:.2} N·m | v {:?} h {:?} att {:?} slope {:?}",
        s.slope_deg,
        s.estimator,
        s.climbed_m,
        s.fell,
        s.cone_limit_fraction * 100.0,
        s.max_slip_m * 1e3,
        s.thrust_share,
        s.peak_joint_torque_nm,
        s.velocity_rmse_mps,
        s.height_rmse_m,
        s.attitude_rmse_deg,
        s.slope_error_deg_final,
    )
}

/// 2 m without a fall and at most 1 cm of slip in any stance — the climb claim of the README.
fn assert_climbed(s: &Summary) {
    assert!(!s.fell, "{}° fell: {}", s.slope_deg, s.fall_reason);
    assert!(s.climbed_m >= 2.0, "{}° climbed only {} m", s.slope_deg, s.climbed_m);
    assert!(s.max_slip_m <= 0.01, "{}° slipped {} mm in one stance", s.slope_deg, s.max_slip_m * 1e3);
}

/// The estimator's targets (issue: velocity RMSE ≤ 0.02 m/s, height RMSE ≤ 5 mm, attitude RMSE
/// ≤ 0.5°, slope error ≤ 1° at the end and from 1 s on).
fn assert_estimates(s: &Summary) {
    let v = s.velocity_rmse_mps.expect("estimator ran");
    let h = s.height_rmse_m.unwrap();
    let a = s.attitude_rmse_deg.unwrap();
    let (sf, sm) = (s.slope_error_deg_final.unwrap(), s.slope_error_deg_max_after_1s.unwrap());
    let at = format!("{}°", s.slope_deg);
    assert!(v <= 0.02, "{at}: velocity RMSE {v} m/s");
    assert!(h <= 0.005, "{at}: height RMSE {h} m");
    assert!(a <= 0.5, "{at}: attitude RMSE {a}°");
    assert!(sf <= 1.0 && sm <= 1.0, "{at}: slope error {sf}° at the end, {sm}° max after 1 s");
}

/// The paper's slopes with the defaults: 2 m each, slip ≤ 1 cm (measured 2.01–3.74 mm), at most
/// 1 % of the loaded contact samples at the friction limit (measured 0.05–0.2 %; the Coulomb
/// plant cannot exceed its cone, so this share — not the peak cone use — is what can fail),
/// the joints below their 10 N·m limit (measured ≤ 6.5), thrust share rising with the slope, and
/// the estimator's targets met on every one (measured at 45°: 0.0041 m/s, 0.36 mm, 0.085°,
/// 0.14° max after 1 s).
#[test]
fn climbs_the_papers_slopes() {
    let slopes = [0.0, 10.0, 20.0, 30.0, 45.0];
    let summaries =
        run_all(slopes.iter().map(|&slope_deg| Scenario { slope_deg, ..Default::default() }).collect());
    for s in &summaries {
        println!("{}", row(s));
    }
    for s in &summaries {
        assert_eq!(s.estimator, "kf");
        assert_climbed(s);
        assert!(
            s.cone_limit_fraction <= 0.01,
            "{}°: {} % at the limit",
            s.slope_deg,
            s.cone_limit_fraction * 100.0
        );
        assert!(s.peak_joint_torque_nm < 9.5, "{}°: joints at {} N·m", s.slope_deg, s.peak_joint_torque_nm);
        assert_estimates(s);
        assert_eq!(
            s.rejected_frames, 0,
            "{}°: the sensor model produced frames the controller refused",
            s.slope_deg
        );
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

/// A vertical wall and an overhang with the estimator started from θ̂ = 0: 2 m, slip ≤ 1 cm
/// (measured 2.55 / 4.24 mm), the slope found to within 1° (measured 0.22° / 0.95° max after
/// 1 s — 120° is close to the bound, over it in 3 of seeds 0–5, README "Results"; 0.10° / 0.45°
/// with one plane for every foot, `configs/single-plane.toml`), thrust
/// carrying most of the weight on the wall and more than all of it on the overhang.
#[test]
fn climbs_a_wall_and_an_overhang() {
    let s = run_all(vec![
        Scenario { slope_deg: 90.0, ..Default::default() },
        Scenario { slope_deg: 120.0, ..Default::default() },
    ]);
    for x in &s {
        println!("{}", row(x));
        assert_climbed(x);
        assert_estimates(x);
    }
    assert!(
        s[0].thrust_share > 0.7 && s[1].thrust_share > 1.0,
        "thrust shares {} / {}",
        s[0].thrust_share,
        s[1].thrust_share
    );
}

/// The thrust-less recipe (`configs/thrustless.toml`) with the estimator: 2 m within 1 cm of slip
/// per stance at 0° and 20° (measured 2.27 / 4.45 mm; 2.42 / 9.76 mm before the recipe kept the
/// plane level sideways); at 30° and 38° it still climbs the 2 m without a fall, but one front
/// foot drags 57 / 50 mm per stance (README,
/// "Thrusters off"; the cause: the next test but one) — the claim guarded there is the climb, not
/// the slip.
#[test]
fn thrustless_recipe_with_the_estimator() {
    let recipe = Scenario::from_toml(include_str!("../../configs/thrustless.toml")).unwrap();
    let s = run_all(
        [0.0, 20.0, 30.0, 38.0].iter().map(|&slope_deg| Scenario { slope_deg, ..recipe.clone() }).collect(),
    );
    for x in &s {
        println!("{}", row(x));
        assert!(
            !x.thrust && x.mean_thrust_n == 0.0,
            "{}°: the recipe used thrust ({} N)",
            x.slope_deg,
            x.mean_thrust_n
        );
        assert!(!x.fell && x.climbed_m >= 2.0, "{}°: {}", x.slope_deg, row(x));
    }
    assert_climbed(&s[0]);
    assert_climbed(&s[1]);
}

/// The same recipe handed the plant's true state (`estimator = "truth"`): within 1 cm of slip on
/// the steep end too (measured 2.79 mm at 30°), so the estimator's 5 cm there are the estimator's
/// — its joint rates (next test).
#[test]
fn thrustless_recipe_in_truth_mode_at_30_degrees() {
    let recipe = Scenario::from_toml(include_str!("../../configs/thrustless.toml")).unwrap();
    let s = run(Scenario { slope_deg: 30.0, estimator: Estimator::Truth, ..recipe });
    println!("{}", row(&s));
    assert_climbed(&s);
    assert!(s.velocity_rmse_mps.is_none(), "truth mode scored an estimate");
}

/// Why the estimator's front foot drags at 25–38° (above): the stance legs' joint rates. The
/// scheduled stance begins ≈ 10 ms before the foot lands; at the impact the true rates stop
/// within 1–2 ms, the encoders' α–β tracker (60 Hz) follows in ≈ 10 ms, and the recipe's stance
/// damping acts on rates that still say "descending" — the foot slides from its first
/// millisecond down. With joint drives that report their rates (`[sensors] joint_rates = true`,
/// σ 0.01 rad/s) the same recipe holds 30° within 1 cm (measured 7.9 mm at seed 0, 8.1 mm at
/// seed 1, against 56.8 mm on the encoders; 3.5 / 3.9 mm before the recipe kept the plane level
/// sideways; README, "Thrusters off").
#[test]
fn thrustless_recipe_with_drive_reported_joint_rates_at_30_degrees() {
    let mut recipe = Scenario::from_toml(include_str!("../../configs/thrustless.toml")).unwrap();
    recipe.sensors.joint_rates = true;
    let s = run(Scenario { slope_deg: 30.0, ..recipe });
    println!("{}", row(&s));
    assert!(!s.thrust && s.mean_thrust_n == 0.0, "the recipe used thrust");
    assert_climbed(&s);
}

/// Without thrust the duty-0.5 trot falls even on flat ground: at every pair switch no foot may
/// carry force at the knot, and only thrust bridges it (measured with the estimator: fell after
/// 3.3 s at 0°, 2.9 s at 20°).
#[test]
fn thrustless_trot_falls() {
    let s = run_all(
        [0.0, 20.0]
            .iter()
            .map(|&slope_deg| Scenario { slope_deg, thrust: false, ..Default::default() })
            .collect(),
    );
    for x in &s {
        println!("{}", row(x));
        assert!(x.fell, "{}°: the thrust-less duty-0.5 trot did not fall: {}", x.slope_deg, row(x));
    }
}

/// Thrusters off beyond atan(μ) = 45°: every gait fails detectably (a fall or more than 1 cm
/// slip) — and ends in a summary, not an error.
#[test]
fn thrusters_off_steep_slope_fails() {
    let s = run_all(
        GaitKind::ALL
            .iter()
            .map(|&gait| Scenario {
                slope_deg: 50.0,
                gait,
                thrust: false,
                distance_m: 0.5,
                duration_s: 8.0,
                ..Default::default()
            })
            .collect(),
    );
    for x in &s {
        println!("{} {}", x.gait, row(x));
        assert!(x.fell || x.max_slip_m > 0.01, "50° {} without thrust neither fell nor slipped", x.gait);
    }
}

/// The thrust-less limit follows the friction: with μ = 0.6 (atan μ = 31°) the recipe with
/// μ_plan = 0.85 μ climbs 25° (measured slip 4.9 mm) and fails at 35° (slid 0.3 m).
#[test]
fn thrustless_limit_follows_friction() {
    let recipe = Scenario::from_toml(include_str!("../../configs/thrustless.toml")).unwrap();
    let at = |slope_deg| Scenario {
        slope_deg,
        mu: 0.6,
        mu_plan: 0.51,
        distance_m: 0.5,
        duration_s: 8.0,
        ..recipe.clone()
    };
    let s = run_all(vec![at(25.0), at(35.0)]);
    println!("{}\n{}", row(&s[0]), row(&s[1]));
    assert!(!s[0].fell && s[0].climbed_m >= 0.5 && s[0].max_slip_m <= 0.01, "25° at μ 0.6: {}", row(&s[0]));
    assert!(s[1].fell || s[1].max_slip_m > 0.01, "35° at μ 0.6 neither fell nor slipped: {}", row(&s[1]));
}

/// Same scenario and seed → bit-identical results; another seed → other sensor noise, other
/// numbers; the default (noisy) sensors differ from noise-free ones and both climb; twice the
/// sensor noise still climbs the default 45° (measured slip 3.67 mm, velocity RMSE 0.0056 m/s).
#[test]
fn noise_is_seeded_and_survived() {
    let base = Scenario::default();
    let mut noisy = base.clone();
    noisy.sensors.noise_scale = 2.0;
    let mut clean = base.clone();
    clean.sensors.noise_scale = 0.0;
    clean.sensors.bias_scale = 0.0;
    let s = run_all(vec![base.clone(), base.clone(), Scenario { seed: 7, ..base }, noisy, clean]);
    let bits = |x: &Summary| {
        [x.climbed_m, x.max_slip_m, x.mean_thrust_n, x.peak_joint_torque_nm, x.velocity_rmse_mps.unwrap()]
            .map(f64::to_bits)
    };
    assert_eq!(bits(&s[0]), bits(&s[1]), "same seed, different results");
    assert_ne!(bits(&s[0]), bits(&s[2]), "another seed gave the same sensor noise");
    println!("{}\n{}", row(&s[3]), row(&s[4]));
    assert_ne!(bits(&s[0]), bits(&s[3]));
    assert_ne!(bits(&s[0]), bits(&s[4]), "the default sensors behave as noise-free ones");
    for x in &s[3..] {
        assert_climbed(x);
        assert_estimates(x);
    }
}

/// Drives whose torque lags (first-order, 3 ms: a torque bandwidth of 53 Hz) at 45°: with the
/// swinging legs damped on the fast joint-rate tracker (`swing_bandwidth_hz`, 100 Hz by
/// default) the climb is as without the lag (2 m, measured 3.85 mm of slip at seed 0); with
/// the swing on the stance legs' 60 Hz rates — the controller of earlier revisions — it falls
/// (measured: slid 0.3 m back; 2 ms fell as well, README "What it survives").
#[test]
fn survives_a_3_ms_motor_torque_lag() {
    let mut lagged = Scenario::default();
    lagged.disturbances.motors.lag_s = 0.003;
    let mut slow_swing = lagged.clone();
    slow_swing.estimation.joints.swing_bandwidth_hz = 60.0;
    let s = run_all(vec![lagged, slow_swing]);
    println!("{}\n{}", row(&s[0]), row(&s[1]));
    assert_climbed(&s[0]);
    assert_estimates(&s[0]);
    assert!(s[1].fell, "the 60 Hz swing rates no longer fall with a 3 ms lag: {}", row(&s[1]));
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
    // legacy white noise on the true state is a truth-mode option, not a sensor model
    let mut s = Scenario::default();
    s.plant.noise.position = 1e-3;
    let e = wair::run(&s, &RunHooks::default()).unwrap_err();
    assert!(e.to_string().contains("plant.noise"), "{e}");
    let mut s = Scenario::default();
    s.sensors.gyro_noise = -1.0;
    let e = wair::run(&s, &RunHooks::default()).unwrap_err();
    assert!(e.to_string().contains("sensors.gyro_noise"), "{e}");
    let mut s = Scenario::default();
    s.estimation.kf.contact_speed = f64::NAN;
    let e = wair::run(&s, &RunHooks::default()).unwrap_err();
    assert!(e.to_string().contains("estimation.kf.contact_speed"), "{e}");
}
