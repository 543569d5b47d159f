//! Friction is real: a passive box on the slope (μ = 1.0) holds at 40° and slides at 50°, the
//! contact force read from the solver balances gravity while it holds, and the breakaway angle of a
//! point contact is atan μ.
use nalgebra::Vector3;
use rapier3d_f64::prelude as rp;
use sim::slope::{self, contact_force};
use sim::PlantConfig;

#[derive(Clone, Copy)]
enum Body {
    /// 0.2 × 0.2 × 0.1 m box, free to rotate.
    Box,
    /// The same box with its rotations locked (it cannot rock while sliding).
    LockedBox,
    /// A ball of radius 0.05 m with rotations locked: a single point contact, like a foot.
    LockedBall,
}

/// Runs a 5 kg body for 2 s on a slope (μ = 1); returns its displacement along x of S and the mean
/// contact force on it over the last 0.5 s (S frame, N).
fn run(slope_deg: f64, body: Body) -> (f64, Vector3<f64>) {
    let cfg = PlantConfig { slope_deg, mu: 1.0, ..Default::default() };
    let (mut world, ground) = slope::new_world(&cfg, &sim::Terrain::single(cfg.slope_deg));
    let mut rb = rp::RigidBodyBuilder::dynamic()
        .translation(rp::Vector::new(0.0, 0.0, 0.05))
        .additional_mass(5.0)
        .can_sleep(false);
    if !matches!(body, Body::Box) {
        rb = rb.lock_rotations();
    }
    let handle = world.insert_body(rb);
    let shape = match body {
        Body::LockedBall => rp::ColliderBuilder::ball(0.05),
        _ => rp::ColliderBuilder::cuboid(0.1, 0.1, 0.05),
    };
    let collider = world.insert_collider(slope::contact_material(shape, cfg.mu), Some(handle));
    let steps = 2000;
    let mut f_mean = Vector3::zeros();
    for k in 0..steps {
        world.step();
        if k >= steps - 500 {
            f_mean += contact_force(&world, &ground, collider, cfg.dt).0 / 500.0;
        }
    }
    (world.bodies[handle].translation().x, f_mean)
}

#[test]
fn box_holds_at_40_and_slides_at_50_degrees() {
    let (x40, f40) = run(40.0, Body::Box);
    let (x50, f50) = run(50.0, Body::Box);
    let (m, g) = (5.0, 9.81);
    let th = 40f64.to_radians();
    println!(
        "box 40°: x = {x40:.3e} m, contact force {:?} (expected (+{:.3}, 0, {:.3}))",
        f40.as_slice(),
        m * g * th.sin(),
        m * g * th.cos()
    );
    println!("box 50°: x = {x50:.3} m after 2 s, sliding ‖f_t‖/f_n = {:.4}", f50.x.hypot(f50.y) / f50.z);
    assert!(x40.abs() < 1e-3, "box crept {x40} m at 40°");
    assert!(x50 < -1.0, "box did not slide at 50°: {x50}");
    // The solver's force on the box balances gravity: friction up the slope (+x), normal m g cos θ.
    assert!((f40.x - m * g * th.sin()).abs() < 0.01 * m * g);
    assert!((f40.z - m * g * th.cos()).abs() < 0.01 * m * g);
    assert!(f40.y.abs() < 1e-6 * m * g);
}

#[test]
fn point_contact_breaks_away_at_atan_mu() {
    for body in [Body::LockedBall, Body::LockedBox] {
        let (x_hold, f_hold) = run(44.8, body);
        let (x_slide, f_slide) = run(45.2, body);
        let r_slide = f_slide.x.hypot(f_slide.y) / f_slide.z;
        println!(
            "44.8°: x = {x_hold:.3e} m, ‖f_t‖/f_n = {:.4}; 45.2°: x = {x_slide:.3} m, sliding ‖f_t‖/f_n = {r_slide:.4}",
            f_hold.x.hypot(f_hold.y) / f_hold.z
        );
        assert!(x_hold.abs() < 1e-4, "held body crept {x_hold} m");
        assert!(x_slide < -0.01, "body did not slide at 45.2°");
        assert!((r_slide - 1.0).abs() < 1e-3, "sliding friction ratio {r_slide}, configured μ = 1");
    }
}
