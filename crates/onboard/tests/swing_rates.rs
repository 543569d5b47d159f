//! The swinging legs' joint rates (`[estimation.joints] swing_bandwidth_hz`): a second α–β
//! tracker on the same encoder samples, for the PD of the legs in swing only. The stance legs,
//! the leg odometry and so the whole estimate see the `bandwidth_hz` tracker's rates alone.
mod common;
use common::{at_rest, joints, one_swing_plan, standing_attitude};
use nalgebra::Vector3;
use onboard::{Onboard, OnboardSettings, N_JOINTS};

/// Per step from 0.5 s to 0.7 s: every leg's torques and the estimate's state, for a robot at
/// rest whose leg 0 lifts its foot 3 cm and sets it down again during its planned swing
/// (0.5–0.6 s) while the stance legs shorten and lengthen by 5 mm (a body that bobs: their
/// rates are not zero either). `drive_rates`: the frames carry the joints' true rates.
fn run(swing_bandwidth_hz: f64, drive_rates: bool) -> Vec<([f64; N_JOINTS], hrom::State)> {
    let p = hrom::Params::husky();
    let r_wb = standing_attitude(0.0, 0.0);
    let q = Vector3::new(0.0, 0.0, 0.25);
    let mut settings = OnboardSettings::default();
    settings.leg_control.touchdown_seek = false;
    settings.estimator.joints.swing_bandwidth_hz = swing_bandwidth_hz;
    let mut robot = Onboard::new(settings, &p).unwrap();
    for k in 0..500 {
        assert!(robot
            .step(&at_rest(&p, &r_wb, &q, k as f64 * 1e-3), &onboard::ActivePlan::default())
            .status
            .is_ok());
    }
    let active = one_swing_plan(&q);
    let lift = |s: f64| 0.03 * (core::f64::consts::PI * s).sin();
    let bob = |t: f64| 0.005 * (core::f64::consts::PI * (t - 0.5) / 0.2).sin();
    // the encoder angles at t: leg 0 lifting, the others bobbing
    let at = |t: f64| {
        let s = ((t - 0.5) / 0.1).clamp(0.0, 1.0);
        let mut q_all = joints(&p, &Vector3::new(0.0, 0.0, q.z - bob(t)));
        q_all[..3].copy_from_slice(&joints(&p, &Vector3::new(0.0, 0.0, q.z - lift(s)))[..3]);
        q_all
    };
    let mut out = Vec::new();
    for k in 500..700 {
        let t = k as f64 * 1e-3;
        let mut f = at_rest(&p, &r_wb, &q, t);
        f.q = at(t);
        if drive_rates {
            let h = 1e-7;
            let (ahead, behind) = (at(t + h), at(t - h));
            f.qd = Some(core::array::from_fn(|i| (ahead[i] - behind[i]) / (2.0 * h)));
        }
        let step = robot.step(&f, &active);
        assert!(step.status.is_ok(), "{t}: {:?}", step.status);
        out.push((step.command.tau, robot.estimate().x));
    }
    out
}

#[test]
fn only_a_swinging_leg_uses_the_swing_rates() {
    let (slow, fast) = (run(60.0, false), run(100.0, false));
    let mut swing_diff: f64 = 0.0;
    for (k, ((tau_s, x_s), (tau_f, x_f))) in slow.iter().zip(&fast).enumerate() {
        // the estimate and the stance legs' torques: bit for bit the same
        assert_eq!(x_s, x_f, "estimate differs at step {k}");
        assert_eq!(tau_s[3..], tau_f[3..], "a stance leg's torque differs at step {k}");
        if k < 100 {
            swing_diff = swing_diff.max((0..3).map(|i| (tau_s[i] - tau_f[i]).abs()).fold(0.0, f64::max));
        }
    }
    // the swinging leg 0 is damped on the faster rates: its torques differ (measured 0.37 N·m)
    assert!(swing_diff > 0.05, "swing torques differ by {swing_diff} N·m only");
}

#[test]
fn drive_reported_rates_serve_every_leg() {
    let (slow, fast) = (run(60.0, true), run(100.0, true));
    assert_eq!(slow, fast);
}
