//! The touchdown-seeking stance start (`[leg_control] touchdown_seek`): a planned stance whose
//! foot is still moving (not standing, by the body filter's gate) stays a swing that lengthens
//! the leg, until the foot stands or the wait is over; without the setting the stance starts on
//! the schedule.
mod common;
use common::{at_rest, joints, one_swing_plan, standing_attitude};
use nalgebra::Vector3;
use onboard::{ActivePlan, LegMode, Onboard, OnboardSettings};

/// Steps a robot settled at rest through its swing (0.5–0.6 s) and on to `t_down` with leg 0
/// still lengthening (its foot moving at 0.2 m/s, not yet down), then at rest; returns leg 0's
/// commanded mode and leg length at 0.62 s and at `t_late`.
fn touchdown(seek: bool, t_down: f64, t_late: f64) -> [(LegMode, f64); 2] {
    let p = hrom::Params::husky();
    let r_wb = standing_attitude(0.0, 0.0);
    let q = Vector3::new(0.0, 0.0, 0.25);
    let mut settings = OnboardSettings::default();
    settings.leg_control.touchdown_seek = seek;
    let mut robot = Onboard::new(settings, &p).unwrap();
    for k in 0..500 {
        assert!(robot.step(&at_rest(&p, &r_wb, &q, k as f64 * 1e-3), &ActivePlan::default()).status.is_ok());
    }
    let active = one_swing_plan(&q);
    let mut seen = [(LegMode::Stance, 0.0); 2];
    let late = (t_late * 1e3).round() as usize;
    for k in 500..=late {
        let t = k as f64 * 1e-3;
        let mut f = at_rest(&p, &r_wb, &q, t);
        // leg 0 still descending until t_down: its length grows 0.2 m/s towards the planned 0.25 m
        let r0 = q.z - 0.2 * (t_down - t).max(0.0);
        f.q[..3].copy_from_slice(&joints(&p, &Vector3::new(q.x, q.y, r0))[..3]);
        assert!(robot.step(&f, &active).status.is_ok(), "{t}");
        let leg = robot.reference().legs[0];
        if k == 620 {
            seen[0] = (leg.mode, leg.q_ref.z);
        }
        if k == late {
            seen[1] = (leg.mode, leg.q_ref.z);
        }
    }
    seen
}

#[test]
fn a_stance_whose_foot_is_not_down_seeks_the_ground() {
    let [before, after] = touchdown(true, 0.63, 0.68);
    // 20 ms after the planned touchdown the foot is still moving: a swing, the leg
    // `touchdown_reach_mps` (0.5 m/s) × 20 ms longer than planned
    assert_eq!(before.0, LegMode::Swing);
    assert!((before.1 - (0.25 + 0.5 * 0.02)).abs() < 1e-9, "{}", before.1);
    // once it stands, the planned stance
    assert_eq!(after, (LegMode::Stance, 0.25));
}

#[test]
fn without_the_setting_the_stance_starts_on_the_schedule() {
    let [before, after] = touchdown(false, 0.63, 0.68);
    assert_eq!(before, (LegMode::Stance, 0.25));
    assert_eq!(after, (LegMode::Stance, 0.25));
}

#[test]
fn a_foot_that_never_stands_gets_its_stance_after_the_wait() {
    // still moving at 0.73 s, beyond `touchdown_wait_s` (0.12 s) after the planned touchdown
    let [before, after] = touchdown(true, 0.8, 0.73);
    assert_eq!(before.0, LegMode::Swing);
    assert_eq!(after, (LegMode::Stance, 0.25));
}
