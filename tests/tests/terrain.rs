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

/// `sc` on the two-segment profile `segments`: 2.6 m along the surface without a fall, i.e.
/// `2.6 − first length` along the second segment, and the summary's segment rows account for
/// it: the time on the second segment at least that distance at twice the reference speed
/// (0.15 m/s). The summary, for more checks.
fn climbs_two_segments(mut sc: Scenario, segments: [[f64; 2]; 2], name: &str) -> Summary {
    sc.terrain.segments = segments.to_vec();
    sc.distance_m = 2.6;
    let s = run(sc, name);
    println!("{s:?}");
    assert!(!s.fell && s.climbed_m >= 2.6, "{}", s.fall_reason);
    assert_eq!(s.segments.len(), 2);
    let along_second = 2.6 - segments[0][1];
    assert!(s.segments[1].time_s > along_second / 0.3, "hardly on the second segment: {:?}", s.segments);
    s
}

/// A flat approach (0.6 m) meeting a slope of `angle` (deg) in scenario `sc`: 2 m along the
/// slope, no fall, slip ≤ 1 cm per stance, the slope found at the end (the estimator was never
/// told it) and the elevation of 2 m along it.
fn flat_then(sc: Scenario, angle: f64, name: &str) {
    let s = climbs_two_segments(sc, [[0.0, 0.6], [angle, 3.0]], name);
    assert!(s.max_slip_m <= 0.01, "slip {} mm", s.max_slip_m * 1e3);
    let e = s.slope_error_deg_final.expect("the estimator runs");
    assert!(e < 1.0, "slope error {e}");
    // 2 m along the slope rise 2 sin θ. The distance is the feet's mean arc length and the
    // gain the COM's; the leaned stance keeps the feet λ h tan θ behind the COM on the slope
    // (the COM further up by that times sin θ) and the COM sits h cos θ above the slope instead
    // of h above the flat: the COM ends h (1 − cos θ)/cos θ higher than 2 sin θ at λ = 1, less
    // with the lean's limit; ± 2 cm for the COM's height about its reference. And the run ends
    // when the feet's mean arc length reaches the distance: with a pair in swing that mean
    // leads or trails the COM by up to a quarter stride (0.15 m/s × 0.5 s / 4 along the slope),
    // so ± that × sin θ more (flat → 20° over seeds 0–15 measured 0.710–0.722 m, with and without
    // the touchdown seek; without this term 2 of the 16 fell just outside)
    let (th, h) = (angle.to_radians(), s.reference_height_m);
    let want = 2.0 * th.sin();
    let most = want + h * (1.0 - th.cos()) / th.cos();
    let slack = 0.02 + 0.15 * 0.5 / 4.0 * th.sin();
    assert!(
        s.elevation_gain_m > want - slack && s.elevation_gain_m < most + slack,
        "gain {} not in [{want}, {most}] ± {slack}",
        s.elevation_gain_m
    );
}

/// flat → 20° with the defaults (measured: slip 2.3 mm). With one plane for every foot
/// (`configs/single-plane.toml`, the defaults before the foothold map) the same transition slips
/// 31 mm and runs out of time (README, "Terrain").
#[test]
fn flat_to_20_degrees() {
    flat_then(Scenario::default(), 20.0, "flat-20");
}

/// flat → 30° with the defaults (measured: slip 2.3 mm, no slip detected by the friction
/// adaptation). The front feet map the slope and the hind feet reach it knowing it; without the
/// foothold map (each foot's own two footholds) it slipped 25 mm and ran out of time.
#[test]
fn flat_to_30_degrees() {
    flat_then(Scenario::default(), 30.0, "flat-30");
}

/// The `truth` mode is told the terrain, each foot's facet included: flat → 45°, where the
/// estimator's runs slip 3–27 mm (within 1 cm in 10 of 16 seeds), completes (measured: slip
/// 14.8 mm on the flat and 23.8 mm on the slope — over the 1 cm target, so only the climb is
/// asserted).
#[test]
fn told_the_terrain_the_truth_mode_climbs_flat_to_45() {
    let sc = Scenario { estimator: wair::Estimator::Truth, ..Default::default() };
    climbs_two_segments(sc, [[0.0, 0.6], [45.0, 3.0]], "flat-45-truth");
}

/// flat → 45° with the defaults (seed 0): 2 m along the slope within 1 cm of slip per stance,
/// the slope found (measured: 8.6 mm, close to the bound). Not every seed: over seeds 0–31
/// within 1 cm in 16, every run completing (README, Terrain); the steep recipe below does better
/// there.
#[test]
fn flat_to_45_degrees() {
    flat_then(Scenario::default(), 45.0, "flat-45");
}

fn steep_recipe() -> Scenario {
    Scenario::from_toml(include_str!("../../configs/terrain-steep.toml")).unwrap()
}

/// flat → 45° with `configs/terrain-steep.toml` (leaned for 0.6 of the slope, the stance started
/// on the schedule): 2 m along the slope within 1 cm of slip per stance (measured: 5.2 mm, 3.2 mm
/// with the 60 Hz swing rates of earlier revisions; then within 1 cm in 12 of 16 seeds, README
/// "Terrain"; with the defaults 8.6 mm at this seed, within 1 cm in 10).
#[test]
fn flat_to_45_degrees_with_the_steep_recipe() {
    flat_then(steep_recipe(), 45.0, "flat-45-steep");
}

/// 20° → 45° with the defaults: 2 m along the 45° facet without a fall and within 1 cm of
/// slip per stance (measured: 2.9 mm on the 20° facet, 9.0 mm on the 45° one; completed in 16 of
/// 16 seeds, within 1 cm in 14 — in 1 before the touchdown-seeking stance start, README
/// "Terrain").
#[test]
fn twenty_to_45_degrees() {
    let s = climbs_two_segments(Scenario::default(), [[20.0, 0.6], [45.0, 3.0]], "20-45");
    assert!(s.max_slip_m <= 0.01, "slip {} mm", s.max_slip_m * 1e3);
}

/// 45° → 20° with the defaults (seed 0): 2 m along the 20° facet, no fall, slip ≤ 1 cm per
/// stance (measured: 8.4 mm; 13.8 mm without the convex-edge cone margin
/// `transition_mu_scale`, whose cones at 0.8 μ_plan keep the hind feet on the 45° facet from
/// sliding while the front ones step onto the easier one). Not every seed: over seeds 0–31
/// within 1 cm in 9, sliding more than 5 cm in 5 (README, Terrain).
#[test]
fn forty_five_to_20_degrees() {
    let s = climbs_two_segments(Scenario::default(), [[45.0, 0.6], [20.0, 3.0]], "45-20");
    assert!(s.max_slip_m <= 0.01, "slip {} mm", s.max_slip_m * 1e3);
}

/// 45° → 20° with the steep recipe: 2 m along the 20° facet without a fall (measured: slip
/// 15.4 mm, so only the climb is asserted).
#[test]
fn forty_five_to_20_degrees_with_the_steep_recipe_does_not_fall() {
    climbs_two_segments(steep_recipe(), [[45.0, 0.6], [20.0, 3.0]], "45-20-steep");
}

/// The crest 45° → flat with the defaults: over the crest and on along the flat without a
/// fall — 2.6 m along the surface after a 1.5 m facet is 1.1 m on the flat, more than the 0.5 m
/// asked for (measured: slip 31.6 mm on the 45° facet and 3.1 mm on the flat, 9.7 s on it;
/// over seeds 0–31 31 of 32 complete, 17 within 1 cm; README "Terrain").
#[test]
fn over_the_crest_45_degrees_to_flat() {
    climbs_two_segments(Scenario::default(), [[45.0, 1.5], [0.0, 2.0]], "crest");
}

fn thrustless_recipe() -> Scenario {
    Scenario::from_toml(include_str!("../../configs/thrustless.toml")).unwrap()
}

/// Thrusters off, flat → 30° with the thrust-less recipe and the estimator: 2 m along the slope
/// without a fall, the flat within 1 cm (measured: 2.2 mm on the flat, 60.1 mm on the slope — the
/// recipe's encoder drag on a 30° slope, 59 mm on the infinite one, README "Thrusters off"; so
/// the slope's slip is not asserted). It needs the plane kept level sideways
/// (`[estimation.plane] level_sideways`, in the recipe): without it the plane through footholds
/// on both facets rolls Ŝ and the body rolls over (fell at 0.80 m at this seed).
#[test]
fn thrustless_flat_to_30_degrees_with_the_recipe() {
    let sc = thrustless_recipe();
    assert!(sc.estimation.plane.level_sideways, "the recipe keeps the plane level sideways");
    let s = climbs_two_segments(sc, [[0.0, 0.6], [30.0, 3.0]], "thrustless-30");
    assert!(s.segments[0].max_slip_mm <= 10.0, "flat: {} mm", s.segments[0].max_slip_mm);
    assert_eq!(s.thrust_share, 0.0);
}

/// The cause of the roll-over the level plane cures, cured at its root instead: the thrust-less
/// recipe without `level_sideways` but with the MPC planning with the estimate's full gravity in
/// Ŝ (`[mpc.problem] lateral_gravity`, the lateral part of a plane tilted sideways across the
/// corner) climbs flat → 30° too: 2 m along the slope without a fall, the flat within 1 cm
/// (measured: 2.7 mm on the flat, 59.3 mm on the slope, the recipe's drag; seeds 0–3 all climb,
/// 59.3–60.6 mm; with neither setting it fell at 0.80 m at this seed, in every seed of 0–3).
#[test]
fn thrustless_flat_to_30_degrees_planning_with_the_lateral_gravity() {
    let mut sc = thrustless_recipe();
    sc.estimation.plane.level_sideways = false;
    sc.mpc.problem.lateral_gravity = true;
    let s = climbs_two_segments(sc, [[0.0, 0.6], [30.0, 3.0]], "thrustless-30-lateral-gravity");
    assert!(s.segments[0].max_slip_mm <= 10.0, "flat: {} mm", s.segments[0].max_slip_mm);
}

/// Thrusters off, flat → 20° with the thrust-less recipe and the estimator: 2 m along the slope
/// within 1 cm of slip per stance (measured: 4.0 mm; seeds 0–3 2.6–5.7 mm; 57.6 mm before the
/// plane was kept level sideways, and two seeds of four then ran out of time).
#[test]
fn thrustless_flat_to_20_degrees_with_the_recipe() {
    let sc = thrustless_recipe();
    let s = climbs_two_segments(sc, [[0.0, 0.6], [20.0, 3.0]], "thrustless-20");
    assert!(s.max_slip_m <= 0.01, "slip {} mm", s.max_slip_m * 1e3);
}

/// Thrusters off, flat → 30° with the thrust-less recipe, told the terrain (`truth`) and the
/// body reference over the feet's grounds (`[mpc.problem.reference] follow_ground`): 2 m along
/// the slope, no fall, slip ≤ 1 cm per stance (measured: 4.6 mm; 32.0 mm with the recipe's level
/// reference, so without the setting this fails; 6.4 mm with the setting's first version, whose
/// vertical velocity was `v tan α` and pitch rate zero). With the estimator the recipe needs the plane
/// kept level sideways instead (the test above; before that it fell at the corner with or
/// without `follow_ground`, 0.53–0.88 m over seeds 0–3; README, Terrain).
#[test]
fn thrustless_flat_to_30_told_the_terrain_with_the_ground_following_reference() {
    let mut sc = thrustless_recipe();
    sc.estimator = wair::Estimator::Truth;
    sc.mpc.problem.reference.follow_ground = true;
    let s = climbs_two_segments(sc, [[0.0, 0.6], [30.0, 3.0]], "thrustless-30-truth-follow");
    assert!(s.max_slip_m <= 0.01, "slip {} mm", s.max_slip_m * 1e3);
    assert_eq!(s.thrust_share, 0.0);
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
            // set in code, no segment is the single slope; written out (`segments = []`,
            // `--terrain ""`) it is refused where it is read (wair-cli's input checks)
            let text = "[terrain]\nsegments = []\n";
            let e = Scenario::from_toml(text).unwrap_err().to_string();
            assert!(e.contains("no segment"), "{e}");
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
