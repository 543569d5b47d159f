//! Bad configuration gives a clear error, never a panic; NaN commands are rejected and leave the
//! plant untouched; sensor noise is seeded.
use nalgebra::Vector3;
use onboard::{LegController, LegControllerConfig, PlanReference};
use sim::{Plant, PlantConfig, PlantInput, SimError};

#[test]
fn bad_config_is_a_named_error() {
    let e = Plant::new(PlantConfig { slope_deg: 200.0, ..Default::default() }).err().unwrap();
    assert_eq!(e, SimError::Config { field: "slope_deg", value: 200.0, range: "[-180, 180] deg" });
    assert_eq!(e.to_string(), "config field `slope_deg` = 200 is outside the allowed range [-180, 180] deg");
    let e = Plant::new(PlantConfig { mu: -0.1, ..Default::default() }).err().unwrap();
    assert!(matches!(e, SimError::Config { field: "mu", .. }));
    let e = Plant::new(PlantConfig { dt: 0.0, ..Default::default() }).err().unwrap();
    assert!(matches!(e, SimError::Config { field: "dt", .. }));
    let e = Plant::new(PlantConfig { solver_iterations: 0, ..Default::default() }).err().unwrap();
    assert!(matches!(e, SimError::Config { field: "solver_iterations", .. }));
}

#[test]
fn toml_config_defaults_and_unknown_keys() {
    let c: PlantConfig =
        toml::from_str("slope_deg = 45.0\nrobot = \"husky_hardware\"\n[noise]\nseed = 9\n").unwrap();
    assert_eq!(c.slope_deg, 45.0);
    assert_eq!(c.mu, 1.0);
    assert_eq!(c.noise.seed, 9);
    let plant = Plant::new(c).unwrap();
    assert!((plant.total_mass() - 7.6).abs() < 1e-12);
    assert!(toml::from_str::<PlantConfig>("slope = 45.0\n").is_err());
    let full = toml::to_string(&PlantConfig::default()).unwrap();
    assert_eq!(toml::from_str::<PlantConfig>(&full).unwrap(), PlantConfig::default());
    assert!(toml::from_str::<PlantConfig>("[noise]\nsede = 1\n").is_err());
}

#[test]
fn nan_commands_are_rejected() {
    let mut plant = Plant::new(PlantConfig::default()).unwrap();
    let before = *plant.measurement();
    let mut u = PlantInput::default();
    u.torque[2].y = f64::NAN;
    assert_eq!(plant.step(&u), Err(SimError::NonFiniteCommand { what: "torque" }));
    u = PlantInput { thrust: Vector3::new(0.0, f64::INFINITY, 0.0), ..Default::default() };
    assert_eq!(plant.step(&u), Err(SimError::NonFiniteCommand { what: "thrust" }));
    assert_eq!(plant.steps(), 0);
    assert_eq!(*plant.measurement(), before);

    let ctrl = LegController::new(LegControllerConfig::default(), plant.params(), plant.config().foot_radius)
        .unwrap();
    let mut r = PlanReference::stand(&Vector3::new(0.0, 0.0, 0.3), &[Vector3::zeros(); 4]);
    r.legs[1].grf_ref.x = f64::NAN;
    let e = sim::control_on_truth(&ctrl, plant.measurement(), &plant.gravity_s(), &r, &mut u);
    assert_eq!(e, Err(onboard::OnboardError::NonFinite { field: "reference.grf_ref" }));
    let r = PlanReference::stand(&Vector3::new(0.0, 0.0, 0.45), &[Vector3::zeros(); 4]);
    let e = sim::control_on_truth(&ctrl, plant.measurement(), &plant.gravity_s(), &r, &mut u);
    assert!(matches!(e, Err(onboard::OnboardError::Leg { leg: 0, .. })), "{e:?}");
    let bad = LegControllerConfig { kp_swing: f64::NAN, ..Default::default() };
    assert!(matches!(
        LegController::new(bad, plant.params(), plant.config().foot_radius),
        Err(onboard::OnboardError::NonFinite { field: "leg_control.kp_swing" })
    ));
}

#[test]
fn noise_has_the_configured_spread_and_is_seeded() {
    let mut cfg = PlantConfig::default();
    cfg.noise.seed = 11;
    cfg.noise.position = 2e-3;
    let mut plant = Plant::new(cfg).unwrap();
    let truth = plant.measurement().position;
    let n = 4000;
    let mut s2 = 0.0;
    let mut first = Vec::new();
    for i in 0..n {
        let e = plant.sense().position - truth;
        if i < 10 {
            first.push(e.x.to_bits());
        }
        s2 += e.norm_squared();
    }
    let std = (s2 / (3 * n) as f64).sqrt();
    assert!((std - 2e-3).abs() < 1e-4, "position noise std {std}");
    let mut again = Plant::new(cfg).unwrap();
    let first2: Vec<u64> = (0..10).map(|_| (again.sense().position - truth).x.to_bits()).collect();
    assert_eq!(first, first2);
}
