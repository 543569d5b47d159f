//! A bad sensor frame is rejected with an error naming the field, the previous command held and
//! the event counted — never a panic.
mod common;
use common::{at_rest, standing_attitude};
use nalgebra::{Quaternion, Vector3};
use onboard::{ActivePlan, Onboard, OnboardError, OnboardSettings};

fn settled() -> (Onboard, hrom::Params, nalgebra::Matrix3<f64>, Vector3<f64>) {
    let p = hrom::Params::husky();
    let r_wb = standing_attitude(20f64.to_radians(), 0.0);
    let q = Vector3::new(0.0, 0.0, 0.3);
    let mut robot = Onboard::new(OnboardSettings::default(), &p).unwrap();
    let plan = ActivePlan::default();
    for k in 0..600 {
        assert!(robot.step(&at_rest(&p, &r_wb, &q, k as f64 * 1e-3), &plan).status.is_ok());
    }
    assert!(robot.estimate().ready);
    (robot, p, r_wb, q)
}

#[test]
fn bad_frames_hold_the_last_command() {
    let (mut robot, p, r_wb, q) = settled();
    let plan = ActivePlan::default();
    let good = at_rest(&p, &r_wb, &q, 0.6);
    let last = robot.step(&good, &plan).command;
    let mut t = 0.6;
    let mut next = || {
        t += 1e-3;
        at_rest(&p, &r_wb, &q, t)
    };
    type Case = (onboard::SensorFrame, fn(&OnboardError) -> bool);
    let cases: Vec<Case> = vec![
        (
            {
                let mut f = next();
                f.imu.gyro.x = f64::NAN;
                f
            },
            |e| *e == OnboardError::NonFinite { field: "imu.gyro" },
        ),
        (
            {
                let mut f = next();
                f.imu.accel.z = f64::INFINITY;
                f
            },
            |e| *e == OnboardError::NonFinite { field: "imu.accel" },
        ),
        (
            {
                let mut f = next();
                f.imu.accel.y = 400.0;
                f
            },
            |e| matches!(e, OnboardError::OutOfRange { field: "imu.accel", .. }),
        ),
        (
            {
                let mut f = next();
                f.imu.gyro.z = -50.0;
                f
            },
            |e| matches!(e, OnboardError::OutOfRange { field: "imu.gyro", .. }),
        ),
        (
            {
                let mut f = next();
                f.q[4] = f64::NAN;
                f
            },
            |e| *e == OnboardError::NonFinite { field: "joints.q[4]" },
        ),
        (
            {
                let mut f = next();
                f.q[11] = 7.0;
                f
            },
            |e| matches!(e, OnboardError::OutOfRange { field: "joints.q[11]", .. }),
        ),
        (
            {
                let mut f = next();
                f.imu.quat = Some(Quaternion::new(0.5, 0.0, 0.0, 0.0));
                f
            },
            |e| matches!(e, OnboardError::OutOfRange { field: "imu.quat (norm)", .. }),
        ),
        (
            {
                let mut f = next();
                f.t = 0.3;
                f
            },
            |e| matches!(e, OnboardError::Time { .. }),
        ),
        (
            {
                let mut f = next();
                f.t += 1.0;
                f
            },
            |e| matches!(e, OnboardError::Time { .. }),
        ),
        (
            {
                let mut f = next();
                f.t = f64::NAN;
                f
            },
            |e| *e == OnboardError::NonFinite { field: "t" },
        ),
    ];
    for (i, (frame, want)) in cases.into_iter().enumerate() {
        let out = robot.step(&frame, &plan);
        let e = out.status.expect_err("a bad frame was accepted");
        assert!(want(&e), "case {i}: {e}");
        assert_eq!(out.command, last, "case {i}: the command was not held");
        assert_eq!(robot.rejected_frames(), i as u64 + 1);
        assert_eq!(robot.last_error(), Some(e));
        // the message names what was wrong: the field, or the two times
        let msg = e.to_string();
        let named = match e {
            OnboardError::NonFinite { field } | OnboardError::OutOfRange { field, .. } => msg.contains(field),
            OnboardError::Time { t, previous } => {
                msg.contains(&format!("{t} s")) && msg.contains(&format!("{previous} s"))
            }
            _ => false,
        };
        assert!(named, "case {i}: {msg}");
    }
    // and the next good frame is used again
    let out = robot.step(&at_rest(&p, &r_wb, &q, 0.6 + 11e-3), &plan);
    assert!(out.status.is_ok(), "{:?}", out.status);
}

#[test]
fn bad_settings_name_the_field() {
    let p = hrom::Params::husky();
    let mut s = OnboardSettings::default();
    s.estimator.kf.sensor_foot_position = -1.0;
    let e = Onboard::new(s, &p).unwrap_err();
    assert!(e.to_string().contains("estimation.kf.sensor_foot_position"), "{e}");
    let mut s = OnboardSettings::default();
    s.estimator.joints.bandwidth_hz = 0.0;
    let e = Onboard::new(s, &p).unwrap_err();
    assert!(e.to_string().contains("estimation.joints.bandwidth_hz"), "{e}");
    let mut s = OnboardSettings::default();
    s.leg_control.kd_swing = f64::NAN;
    let e = Onboard::new(s, &p).unwrap_err();
    assert!(e.to_string().contains("leg_control.kd_swing"), "{e}");
    let s = OnboardSettings { max_frame_gap_s: 0.0, ..Default::default() };
    assert!(Onboard::new(s, &p).unwrap_err().to_string().contains("max_frame_gap_s"));
}
