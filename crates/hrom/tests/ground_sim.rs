//! HROM-only simulation on the compliant ground (paper Eq. 7) with the semi-implicit integrator:
//! standing still, holding on a slope below the static friction angle and sliding above it.
use hrom::integrate::semi_implicit_step;
use hrom::layout;
use hrom::{Input, Model, Params, State};
use nalgebra::Vector3;

/// Legs locked in a crouched, wide stance: front feet forward (φ = −0.3 rad), hind feet back
/// (φ = +0.4 rad), lengths chosen so that all feet sit at one depth, COM 0.226 m above them. The
/// gravity line then meets the slope inside the support polygon up to atan(0.332/0.226) ≈ 56°;
/// with legs straight down (hind feet 0.219 m behind the COM, COM 0.258 m high) Husky would
/// topple backwards beyond ≈ 40°, whatever the friction.
fn crouched() -> State {
    let r_front = 0.28;
    let (phi_f, phi_h): (f64, f64) = (-0.3, 0.4);
    let r_hind = r_front * phi_f.cos() / phi_h.cos();
    let mut x = layout::standing_state(&Vector3::new(phi_f, 0.0, r_front), 0.0);
    for leg in [2, 3] {
        layout::set_leg_q(&mut x, leg, &Vector3::new(phi_h, 0.0, r_hind));
    }
    x
}

/// Releases `x0` at rest with its feet pressed into the ground by the mean static load
/// `m g cos θ / (4 k1)` and simulates `seconds` at step `h`; returns the initial and final states.
/// (Dropped from the surface instead, it would pick up ≈ 0.17 m/s down a 45° slope before the
/// springs load — already sliding, with μ_c = tan 45°.)
fn release(mut x0: State, slope_deg: f64, seconds: f64, h: f64) -> (State, State) {
    let p = Params::husky();
    let m = Model::new(p, slope_deg.to_radians()).unwrap();
    let sink = p.mass * p.gravity * slope_deg.to_radians().cos() / (4.0 * p.ground.k1);
    let foot_z = p.hip_offset[0].z + hrom::kinematics::foot_from_hip(&layout::leg_q(&x0, 0)).z;
    layout::set_position(&mut x0, &Vector3::new(0.0, 0.0, -foot_z - sink));
    let u = Input::zeros();
    let mut x = x0;
    let mut next = State::zeros();
    for _ in 0..((seconds / h).round() as usize) {
        semi_implicit_step(&m, &x, &u, h, &mut next);
        assert!(next.iter().all(|v| v.is_finite()));
        x = next;
    }
    (x0, x)
}

#[test]
fn standing_on_flat_ground_does_not_drift() {
    let p = Params::husky();
    let straight = layout::standing_state(&Vector3::new(0.0, 0.0, p.nominal_leg_length), 0.0);
    let (x0, x) = release(straight, 0.0, 5.0, 1e-4);
    let d = layout::position(&x) - layout::position(&x0);
    let horizontal = (d.x * d.x + d.y * d.y).sqrt();
    assert!(horizontal < 0.01, "horizontal drift {horizontal} m");
    // Settled on the springs: the ground carries the weight.
    let fz: f64 = hrom::ground::ground_forces(&p, &x).iter().map(|f| f.z).sum();
    assert!((fz - p.mass * p.gravity).abs() < 1e-3 * p.mass * p.gravity, "Σ f_z = {fz} N");
    assert!(layout::velocity(&x).norm() < 1e-4);
}

#[test]
fn locked_legs_hold_on_45_degrees() {
    let (x0, x) = release(crouched(), 45.0, 5.0, 1e-4);
    let d = layout::position(&x) - layout::position(&x0);
    // tan 45° = 1 < μ_s = 1.8: only the creep of the tanh-smoothed friction remains.
    assert!(d.x.abs() < 5e-3, "slid {} m down the slope", -d.x);
    assert!(layout::velocity(&x).norm() < 1e-3, "still moving at {} m/s", layout::velocity(&x).norm());
}

#[test]
fn locked_legs_slide_on_70_degrees() {
    let (x0, x) = release(crouched(), 70.0, 1.0, 1e-4);
    let d = layout::position(&x) - layout::position(&x0);
    // tan 70° = 2.75 > μ_s: sliding at ≈ g (sin θ − μ_c cos θ) = 5.9 m/s² once it breaks away.
    assert!(d.x < -1.0, "moved only {} m along the slope in 1 s", d.x);
}
