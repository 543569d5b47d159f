//! Standing still on flat ground without thrust for 10 s.
use nalgebra::Vector3;
use onboard::static_grf;
use onboard::{LegController, LegControllerConfig, PlanReference};
use sim::metrics::Metrics;
use sim::{Plant, PlantConfig, PlantInput};

#[test]
fn stands_still_for_ten_seconds() {
    let mut plant = Plant::new(PlantConfig::default()).unwrap();
    let ctrl = LegController::new(LegControllerConfig::default(), plant.params(), plant.config().foot_radius)
        .unwrap();
    let q_ref = Vector3::new(0.0, 0.0, 0.30);
    let mass = plant.total_mass();
    let weight = mass * plant.config().gravity;
    let p0 = plant.measurement().position;
    let mut u = PlantInput::default();
    let (mut max_drift, mut max_force_err, mut sum_fn, mut n) = (0.0f64, 0.0f64, 0.0, 0);
    let steps = (10.0 / plant.dt()).round() as usize;
    for k in 0..steps {
        let m = *plant.measurement();
        let feet = m.feet.map(|f| f.contact_point);
        let grf = static_grf(mass, &plant.com(), &feet, [true; 4], &plant.gravity_s(), &Vector3::zeros());
        sim::control_on_truth(&ctrl, &m, &plant.gravity_s(), &PlanReference::stand(&q_ref, &grf), &mut u)
            .unwrap();
        plant.step(&u).unwrap();
        let m = plant.measurement();
        max_drift = max_drift.max((m.position - p0).norm());
        if k >= 500 {
            let fnz = m.total_normal_force();
            max_force_err = max_force_err.max((fnz - weight).abs() / weight);
            sum_fn += fnz;
            n += 1;
        }
    }
    let m = plant.measurement();
    println!(
        "standing 10 s: mass {mass:.4} kg, drift max {:.3} mm (final {:.3} mm), Σf_n mean {:.4} N vs m·g {weight:.4} N, max rel err after 0.5 s {:.3} %",
        max_drift * 1e3,
        (m.position - p0).norm() * 1e3,
        sum_fn / n as f64,
        max_force_err * 100.0
    );
    println!("final q {:?}", m.q);
    assert!(max_drift < 5e-3, "drift {max_drift}");
    assert!(max_force_err < 0.02, "normal force error {max_force_err}");
}

/// Stands for `seconds` on a slope with the standing controller; thrust `thrust_fraction` × the
/// along-slope weight pushes up the slope. Returns (max torso drift m, max slip m, peak cone use).
fn stand_on_slope(slope_deg: f64, thrust_fraction: f64, seconds: f64) -> (f64, f64, f64) {
    let mut plant = Plant::new(PlantConfig { slope_deg, ..Default::default() }).unwrap();
    let ctrl = LegController::new(LegControllerConfig::default(), plant.params(), plant.config().foot_radius)
        .unwrap();
    let mass = plant.total_mass();
    let g = plant.gravity_s();
    let thrust = Vector3::new(-g.x * mass * thrust_fraction, 0.0, 0.0);
    let mut metrics = Metrics::new(plant.config().mu, 5);
    let p0 = plant.measurement().position;
    let mut u = PlantInput::default();
    let mut drift: f64 = 0.0;
    for _ in 0..(seconds / plant.dt()).round() as usize {
        let m = *plant.measurement();
        let feet = m.feet.map(|f| f.contact_point);
        let grf = static_grf(mass, &plant.com(), &feet, [true; 4], &g, &thrust);
        let mut r = PlanReference::stand(&Vector3::new(0.0, 0.0, 0.30), &grf);
        r.thrust = thrust;
        sim::control_on_truth(&ctrl, &m, &g, &r, &mut u).unwrap();
        plant.step(&u).unwrap();
        metrics.update(plant.measurement(), plant.applied(), [true; 4]);
        drift = drift.max((plant.measurement().position - p0).norm());
    }
    metrics.finish();
    (drift, metrics.max_slip(), metrics.peak_cone_use.iter().copied().fold(0.0, f64::max))
}

#[test]
fn stands_on_slopes_with_and_without_thrust() {
    let (d30, s30, c30) = stand_on_slope(30.0, 0.0, 3.0);
    println!(
        "30°, no thrust: drift {:.3} mm, max slip {:.3} mm, peak cone use {c30:.3}",
        d30 * 1e3,
        s30 * 1e3
    );
    let (d45, s45, c45) = stand_on_slope(45.0, 1.0, 3.0);
    println!(
        "45°, thrust = along-slope weight: drift {:.3} mm, max slip {:.3} mm, peak cone use {c45:.3}",
        d45 * 1e3,
        s45 * 1e3
    );
    let (d45n, s45n, c45n) = stand_on_slope(45.0, 0.0, 3.0);
    println!(
        "45°, no thrust (cone use ≈ tan 45° = μ): drift {:.3} mm, max slip {:.3} mm, peak cone use {c45n:.3}",
        d45n * 1e3,
        s45n * 1e3
    );
    assert!(d30 < 5e-3 && s30 < 1e-3, "30° stance slipped");
    // Static need is tan 30° = 0.577; the peak includes the touchdown transient of the start
    // (measured 0.82 with the default stance damping 0.15 N·m·s/rad, 0.77 with the former 0.3).
    assert!(c30 > 0.5 && c30 < 0.85, "30° stance cone use {c30}");
    assert!(d45 < 5e-3 && s45 < 1e-3 && c45 < 0.1, "45° stance with thrust slipped");
    // Without thrust the 45° stance needs the whole cone (tan 45° = μ = 1): it slides.
    assert!(d45n > 0.1, "45° stance without thrust should slide: {d45n}");
}
