//! Terrain the controller does not know (`[terrain]`): the single segment is the infinite slope,
//! transitions measured in the plant, bad profiles rejected naming the segment.
use std::path::PathBuf;
use wair::{RunHooks, Scenario, Summary};

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("wair-terrain-tests-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d.join(name)
}

fn run(mut s: Scenario, name: &str) -> Summary {
    s.output.no_log = true;
    s.output.summary = Some(tmp(&format!("{name}.summary.json")));
    wair::run(&s, &RunHooks::default()).expect("run").summary
}

fn recipe() -> Scenario {
    Scenario::from_toml(include_str!("../../configs/terrain.toml")).unwrap()
}

/// A one-segment terrain is the infinite slope of earlier revisions bit for bit: the plant keeps
/// its single ground box and every terrain-aware quantity (arc length, surface normal, slip along
/// the surface, fall tilt) reduces to the single-slope arithmetic exactly.
#[test]
fn a_single_segment_is_the_infinite_slope() {
    let (a, b) = std::thread::scope(|s| {
        let a = s.spawn(|| run(Scenario::default(), "plain"));
        let b = s.spawn(|| {
            let mut sc = Scenario::default();
            sc.terrain.segments = vec![[45.0, 3.0]];
            run(sc, "one-segment")
        });
        (a.join().unwrap(), b.join().unwrap())
    });
    let bits = |x: &Summary| {
        [
            x.climbed_m,
            x.max_slip_m,
            x.cone_limit_fraction,
            x.mean_thrust_n,
            x.peak_joint_torque_nm,
            x.elevation_gain_m,
            x.velocity_rmse_mps.unwrap(),
            x.slope_error_deg_final.unwrap(),
        ]
        .map(f64::to_bits)
    };
    assert_eq!(bits(&a), bits(&b));
    assert_eq!(a.segments, b.segments);
    assert_eq!(b.terrain, vec![[45.0, 3.0]]);
}

/// A flat approach meeting a 20° slope, with the terrain recipe (`configs/terrain.toml`): 2 m
/// along the slope after the 0.6 m of flat, no fall, slip ≤ 1 cm per stance (measured 2.1 mm),
/// the slope found (the estimator was never told it). With the defaults the same transition
/// slips 45 mm (README, "Terrain").
#[test]
fn flat_to_20_degrees_with_the_terrain_recipe() {
    let mut sc = recipe();
    sc.terrain.segments = vec![[0.0, 0.6], [20.0, 3.0]];
    sc.distance_m = 2.6;
    let s = run(sc, "flat-20");
    println!("{s:?}");
    assert!(!s.fell && s.climbed_m >= 2.6, "{}", s.fall_reason);
    assert!(s.max_slip_m <= 0.01, "slip {} mm", s.max_slip_m * 1e3);
    assert_eq!(s.segments.len(), 2);
    assert!(s.segments[1].time_s > 10.0, "hardly on the slope: {:?}", s.segments);
    assert!(s.slope_error_deg_final.unwrap() < 1.0, "slope error {:?}", s.slope_error_deg_final);
    // 2 m along a 20° slope: 0.68 m up
    assert!(
        (s.elevation_gain_m - 2.0 * 20f64.to_radians().sin()).abs() < 0.03,
        "gain {}",
        s.elevation_gain_m
    );
}

/// Bad profiles are errors naming the segment and the field, before anything runs.
#[test]
fn bad_profiles_are_rejected() {
    for (segments, want) in [
        (vec![], "segments"),
        (vec![[0.0, 0.6], [200.0, 3.0]], "segment 1"),
        (vec![[0.0, -1.0]], "length_m"),
        (vec![[0.0, f64::INFINITY], [10.0, 1.0]], "length_m"),
        (vec![[0.0, 1.0], [175.0, 1.0]], "folds back"),
        (vec![[0.0, 2.0], [120.0, 1.0], [-120.0, 2.0]], "cross"),
    ] {
        let mut sc = Scenario::default();
        sc.terrain.segments = segments.clone();
        sc.output.no_log = true;
        sc.output.summary = Some(tmp("bad.summary.json"));
        if segments.is_empty() {
            // no segment is the default single slope, not an error
            continue;
        }
        let e = wair::run(&sc, &RunHooks::default()).unwrap_err().to_string();
        assert!(e.contains(want), "{segments:?}: {e}");
    }
    let mut sc = Scenario { slope_deg: 30.0, ..Default::default() };
    sc.terrain.segments = vec![[0.0, 0.6], [45.0, 3.0]];
    let e = sc.validate().unwrap_err().to_string();
    assert!(e.contains("slope_deg") && e.contains("terrain"), "{e}");
}
