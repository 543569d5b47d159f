//! Body position and velocity by the linear Kalman filter of the legged-robot literature (MIT
//! Cheetah's `PositionVelocityEstimator`, Bledt et al. 2018): state `p`, `v` and the four foot
//! positions; process `ṗ = v`, `v̇ = R̂ f_b + g`, feet at rest; measurements per foot its position
//! relative to the body from leg kinematics, and for stance feet the body velocity that the
//! foot's kinematic velocity implies (a standing foot does not move) — with the stance trust
//! ramping in and out around contact switches (noise ×(1 + 100 (1 − trust)), MIT's rule).
//!
//! **Not flat ground.** MIT's filter also measures every stance foot's height as z = 0 — wrong on
//! a slope. Here the height measurement is the foot's distance along the estimated ground normal,
//! `n̂ · p_f = d̂` ([`crate::plane`]).
//!
//! **Accelerometer bias.** Beyond MIT's filter, each axis carries the accelerometer's bias `b`
//! (`v̇ = R̂ f_b + g − b`, a slow random walk): the feet's positions make it observable, and
//! without it a bias of 0.2 m/s² (the top of a MEMS data sheet) left a 0.044 m/s velocity error
//! at the filter's low process noise (measured at 45°).
//!
//! **Axes.** The filter works in the axes A of the estimated slope frame Ŝ (z along the ground
//! normal) with origin at O's: there every measurement acts on one axis and the process noise is
//! isotropic, so the 21-state filter splits exactly into three 7-state filters (`p_a, v_a, b_a`,
//! four `f_{i,a}`) — x and y even share one covariance, as they see the same measurements. This
//! is why a step costs a few µs instead of a 21×21 update. When the plane estimate turns the axes, the
//! means are rotated exactly and the per-axis covariances kept (the cross-axis terms this drops
//! are of the order of the turn times the x/z covariance difference; the plane turns slowly once
//! it has settled).
use crate::error::{check_range, OnboardError};
use hrom::N_LEGS;
use nalgebra::{Matrix3, SMatrix, SVector, Vector3};
use serde::{Deserialize, Serialize};

type M6 = SMatrix<f64, NS, NS>;
type V6 = SVector<f64, NS>;
/// States per axis: position, velocity, accelerometer bias, four feet.
const NS: usize = 7;
const P: usize = 0;
const V: usize = 1;
const B: usize = 2;
const F0: usize = 3;

/// Noise model of the body filter. Standard deviations; process ones per √s.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct KfSettings {
    /// Position process noise (m/√s). Default 1e-3.
    pub process_position: f64,
    /// Velocity process noise: accelerometer noise, vibration and attitude error (m/s/√s).
    /// Default 0.05 (a scan at 45°: 0.5 → 0.042 m/s velocity RMSE, 0.1 → 0.008, 0.05 → 0.0045;
    /// the accelerometer's own white noise is 1.3e-3 m/s/√s).
    pub process_velocity: f64,
    /// Process noise of a stance foot (m/√s): how far it may creep. Default 1e-3.
    pub process_foot: f64,
    /// Random walk of the accelerometer-bias state (m/s²/√s). Default 1e-3.
    pub process_accel_bias: f64,
    /// Initial standard deviation of the accelerometer bias (m/s²). Default 0.1.
    pub initial_accel_bias: f64,
    /// Kinematic foot position relative to the body (m). Default 2e-3.
    pub sensor_foot_position: f64,
    /// Body velocity implied by a stance foot's kinematics (m/s). Default 0.2: the encoder rates
    /// lag the touchdown by 10–30 ms (0.25 m/s errors right after it, measured), so the
    /// positions carry most of the information.
    pub sensor_foot_velocity: f64,
    /// Stance foot height above the estimated ground plane (m). Default 5e-3.
    pub sensor_foot_height: f64,
    /// Variance inflation of a partly trusted foot: `1 + inflation (1 − trust)` (–). Default 100
    /// (MIT).
    pub trust_inflation: f64,
    /// Contact inference: a planned stance foot whose implied body velocity differs from the
    /// filter's by more than this is not standing still — it slips, or carries no load and moves
    /// with the leg (on an overhang half of the planned stance samples hover 0–5 mm off the
    /// surface at 0.13 m/s, measured) — and is treated as in swing this step (m/s). Default 0.04
    /// (feet in contact move at < 0.022 m/s, 99th percentile, measured; at 135° 0.08 lets the
    /// robot fall in five seeds of six, 0.05 slips 15 mm in one of six, 0.04 ≤ 5.6 mm in all when
    /// it was chosen; since the ground is fitted per foot and the heading transported, 0.04 gives
    /// 3.1–6.1 mm at 135° over seeds 0–5 with the friction adaptation on, 3.1–8.9 mm without it,
    /// every run climbing 2 m).
    pub contact_speed: f64,
}

impl Default for KfSettings {
    fn default() -> Self {
        Self {
            process_position: 1e-3,
            process_velocity: 0.05,
            process_foot: 1e-3,
            process_accel_bias: 1e-3,
            initial_accel_bias: 0.1,
            sensor_foot_position: 2e-3,
            sensor_foot_velocity: 0.2,
            sensor_foot_height: 5e-3,
            trust_inflation: 100.0,
            contact_speed: 0.04,
        }
    }
}

impl KfSettings {
    /// Checks every entry (finite, positive, at most 1e3).
    pub fn validate(&self) -> Result<(), OnboardError> {
        for (f, v) in [
            ("estimation.kf.process_position", self.process_position),
            ("estimation.kf.process_velocity", self.process_velocity),
            ("estimation.kf.process_foot", self.process_foot),
            ("estimation.kf.process_accel_bias", self.process_accel_bias),
            ("estimation.kf.initial_accel_bias", self.initial_accel_bias),
            ("estimation.kf.sensor_foot_position", self.sensor_foot_position),
            ("estimation.kf.sensor_foot_velocity", self.sensor_foot_velocity),
            ("estimation.kf.sensor_foot_height", self.sensor_foot_height),
            ("estimation.kf.contact_speed", self.contact_speed),
        ] {
            check_range(f, v, 1e-9, 1e3)?;
        }
        check_range("estimation.kf.trust_inflation", self.trust_inflation, 0.0, 1e6)
    }
}

/// What one leg tells the filter in one step (A axes).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FootObservation {
    /// Foot position relative to the body COM, `R̂ l_i(q)` (m).
    pub position: Vector3<f64>,
    /// Foot velocity relative to the body, `R̂ (ω × l_i + J_i q̇_i)` (m/s): a standing foot
    /// implies the body velocity `v = −this`.
    pub velocity: Vector3<f64>,
    /// Stance trust ∈ [0, 1]: 0 in swing, ramping to 1 inside a stance.
    pub trust: f64,
}

/// The body filter: three per-axis 6-state Kalman filters (see the module docs).
#[derive(Debug, Clone)]
pub struct BodyKf {
    s: SettingsCache,
    x: [V6; 3],
    p_xy: M6,
    p_z: M6,
    /// Velocity correction of the last update, A axes (m/s).
    dv: Vector3<f64>,
    /// Which feet passed the gate in the last update.
    accepted: [bool; N_LEGS],
    /// Each trusted foot's speed against the predicted body velocity in the last update (m/s);
    /// 0 for untrusted feet.
    foot_speed: [f64; N_LEGS],
}

#[derive(Debug, Clone, Copy)]
struct SettingsCache {
    k: KfSettings,
}

/// Covariance of a foot state `f = p + r` re-initialised from the body: its row and column those
/// of `p`, its variance `P_pp + r`.
fn reset_foot(cov: &mut M6, f: usize, r: f64) {
    let row = cov.row(P).into_owned();
    cov.set_row(f, &row);
    cov.set_column(f, &row.transpose());
    cov[(f, f)] = cov[(P, P)] + r;
}

#[inline]
fn sq(a: f64) -> f64 {
    a * a
}

/// Scalar measurement on one axis filter: row `h` (sparse: index, coefficient), value `z` per
/// state, variance `r`. Updates the shared covariance once and every state with its own
/// innovation; returns the gain entry on `v` times each innovation (the velocity corrections).
fn scalar_update<const K: usize>(
    cov: &mut M6,
    states: [&mut V6; K],
    h: &[(usize, f64)],
    z: [f64; K],
    r: f64,
) -> [f64; K] {
    let mut ph = V6::zeros();
    for &(j, c) in h {
        ph += cov.column(j) * c;
    }
    let s: f64 = h.iter().map(|&(j, c)| c * ph[j]).sum::<f64>() + r;
    let k = ph / s;
    *cov -= k * ph.transpose();
    let mut dv = [0.0; K];
    for (i, x) in states.into_iter().enumerate() {
        let pred: f64 = h.iter().map(|&(j, c)| c * x[j]).sum();
        let nu = z[i] - pred;
        *x += k * nu;
        dv[i] = k[V] * nu;
    }
    dv
}

impl BodyKf {
    /// A filter with the body at `p` (A axes, m) at rest and the feet at `feet` (A axes, m).
    pub fn new(settings: KfSettings, p: &Vector3<f64>, feet: &[Vector3<f64>; N_LEGS]) -> Self {
        let mut x = [V6::zeros(); 3];
        for a in 0..3 {
            x[a][P] = p[a];
            for i in 0..N_LEGS {
                x[a][F0 + i] = feet[i][a];
            }
        }
        // start: position known to the kinematics' accuracy, velocity to 0.1 m/s
        let k = settings;
        let mut p0 = M6::zeros();
        p0[(P, P)] = 1e-6;
        p0[(V, V)] = 1e-2;
        p0[(B, B)] = k.initial_accel_bias * k.initial_accel_bias;
        for i in 0..N_LEGS {
            p0[(F0 + i, F0 + i)] = k.sensor_foot_position * k.sensor_foot_position + 1e-6;
        }
        Self {
            s: SettingsCache { k },
            x,
            p_xy: p0,
            p_z: p0,
            dv: Vector3::zeros(),
            accepted: [false; N_LEGS],
            foot_speed: [0.0; N_LEGS],
        }
    }

    /// Body position (A axes, m).
    pub fn position(&self) -> Vector3<f64> {
        Vector3::new(self.x[0][P], self.x[1][P], self.x[2][P])
    }

    /// Body velocity (A axes, m/s).
    pub fn velocity(&self) -> Vector3<f64> {
        Vector3::new(self.x[0][V], self.x[1][V], self.x[2][V])
    }

    /// Position of foot `leg` (A axes, m).
    pub fn foot(&self, leg: usize) -> Vector3<f64> {
        Vector3::new(self.x[0][F0 + leg], self.x[1][F0 + leg], self.x[2][F0 + leg])
    }

    /// Velocity correction of the last [`Self::update`] (A axes, m/s).
    pub fn velocity_correction(&self) -> &Vector3<f64> {
        &self.dv
    }

    /// Feet taken as standing still in the last update (trusted and consistent).
    pub fn accepted(&self) -> [bool; N_LEGS] {
        self.accepted
    }

    /// Speed of each trusted foot's contact point against the filter's predicted body velocity
    /// in the last [`Self::update`] (m/s; 0 for feet out of stance): what the standing gate
    /// ([`KfSettings::contact_speed`]) tests — a stance foot that slides shows here.
    pub fn foot_speeds(&self) -> [f64; N_LEGS] {
        self.foot_speed
    }

    /// Standard deviations of the position and velocity estimates (m, m/s), normal axis z.
    pub fn std_dev(&self) -> (Vector3<f64>, Vector3<f64>) {
        let sd = |c: &M6, i| libm::sqrt(c[(i, i)].max(0.0));
        (
            Vector3::new(sd(&self.p_xy, P), sd(&self.p_xy, P), sd(&self.p_z, P)),
            Vector3::new(sd(&self.p_xy, V), sd(&self.p_xy, V), sd(&self.p_z, V)),
        )
    }

    /// Accelerometer-bias estimate (A axes, m/s²).
    pub fn accel_bias(&self) -> Vector3<f64> {
        Vector3::new(self.x[0][B], self.x[1][B], self.x[2][B])
    }

    /// Propagates by `dt` (s) with the body acceleration `a` (A axes, m/s², bias not removed)
    /// and each foot's trust (a foot in swing gets the inflated process noise).
    pub fn predict(&mut self, a: &Vector3<f64>, trust: &[f64; N_LEGS], dt: f64) {
        for (ax, x) in self.x.iter_mut().enumerate() {
            let acc = a[ax] - x[B];
            x[P] += x[V] * dt + 0.5 * acc * dt * dt;
            x[V] += acc * dt;
        }
        let k = &self.s.k;
        let mut q = V6::zeros();
        q[P] = k.process_position * k.process_position * dt;
        q[V] = k.process_velocity * k.process_velocity * dt;
        q[B] = k.process_accel_bias * k.process_accel_bias * dt;
        for i in 0..N_LEGS {
            let infl = 1.0 + k.trust_inflation * (1.0 - trust[i].clamp(0.0, 1.0));
            q[F0 + i] = k.process_foot * k.process_foot * infl * dt;
        }
        let mut f = M6::identity();
        f[(P, V)] = dt;
        f[(P, B)] = -0.5 * dt * dt;
        f[(V, B)] = -dt;
        for cov in [&mut self.p_xy, &mut self.p_z] {
            *cov = f * *cov * f.transpose();
            for i in 0..NS {
                cov[(i, i)] += q[i];
            }
        }
    }

    /// Which trusted feet stand still: those whose implied body velocity `−w_i` is within
    /// `contact_speed` of the filter's `v̂`; if none is but some are trusted, the most consistent
    /// one if within four times that (a filter that has drifted must not lose every anchor).
    fn standing(&mut self, feet: &[FootObservation; N_LEGS]) -> [bool; N_LEGS] {
        let v = self.velocity();
        let gate = self.s.k.contact_speed;
        let miss: [f64; N_LEGS] = core::array::from_fn(|i| {
            if feet[i].trust > 0.0 {
                (-feet[i].velocity - v).norm()
            } else {
                f64::INFINITY
            }
        });
        self.foot_speed = miss.map(|m| if m.is_finite() { m } else { 0.0 });
        let mut ok = miss.map(|m| m <= gate);
        if !ok.iter().any(|&o| o) {
            let (best, m) =
                miss.iter()
                    .enumerate()
                    .fold((0, f64::INFINITY), |b, (i, &m)| if m < b.1 { (i, m) } else { b });
            if m <= 4.0 * gate {
                ok[best] = true;
            }
        }
        ok
    }

    /// Measurement update with the four feet and the ground plane's offset `plane_z` (A axes: the
    /// plane is `z = plane_z`; `None` while the plane has not settled: no height rows). A foot
    /// out of stance, or in stance but not standing still ([`KfSettings::contact_speed`]), is
    /// re-initialised from the kinematics; the standing ones correct the state.
    pub fn update(&mut self, feet: &[FootObservation; N_LEGS], plane_z: Option<f64>) {
        let k = self.s.k;
        let infl = |trust: f64| 1.0 + k.trust_inflation * (1.0 - trust.clamp(0.0, 1.0));
        let mut dv = Vector3::zeros();
        let r_pos = sq(k.sensor_foot_position);
        self.accepted = self.standing(feet);
        // feet not standing: re-initialised from the kinematics, f = p + r
        for (i, o) in feet.iter().enumerate() {
            if !self.accepted[i] {
                for a in 0..3 {
                    self.x[a][F0 + i] = self.x[a][P] + o.position[a];
                }
                reset_foot(&mut self.p_xy, F0 + i, r_pos);
                reset_foot(&mut self.p_z, F0 + i, r_pos);
            }
        }
        let [x0, x1, x2] = &mut self.x;
        for (i, o) in feet.iter().enumerate() {
            if !self.accepted[i] {
                continue;
            }
            // relative position, p_f − p = r
            let r = r_pos * infl(o.trust);
            let h = [(P, -1.0), (F0 + i, 1.0)];
            let d = scalar_update(&mut self.p_xy, [&mut *x0, &mut *x1], &h, [o.position.x, o.position.y], r);
            dv.x += d[0];
            dv.y += d[1];
            dv.z += scalar_update(&mut self.p_z, [&mut *x2], &h, [o.position.z], r)[0];
            // the body velocity a standing foot implies, v = −w
            let rv = sq(k.sensor_foot_velocity) * infl(o.trust);
            let z = -o.velocity;
            let h = [(V, 1.0)];
            let d = scalar_update(&mut self.p_xy, [&mut *x0, &mut *x1], &h, [z.x, z.y], rv);
            dv.x += d[0];
            dv.y += d[1];
            dv.z += scalar_update(&mut self.p_z, [&mut *x2], &h, [z.z], rv)[0];
            // its height on the ground plane
            if let Some(zp) = plane_z {
                let rh = sq(k.sensor_foot_height) * infl(o.trust);
                dv.z += scalar_update(&mut self.p_z, [&mut *x2], &[(F0 + i, 1.0)], [zp], rh)[0];
            }
        }
        for cov in [&mut self.p_xy, &mut self.p_z] {
            *cov = (*cov + cov.transpose()) * 0.5;
        }
        self.dv = dv;
    }

    /// Re-expresses the state in axes turned by `turn` (new ← old): `p`, `v` and the feet are
    /// rotated exactly; the per-axis covariances are kept (module docs).
    pub fn rotate(&mut self, turn: &Matrix3<f64>) {
        for j in [P, V, B, F0, F0 + 1, F0 + 2, F0 + 3] {
            let v = turn * Vector3::new(self.x[0][j], self.x[1][j], self.x[2][j]);
            for a in 0..3 {
                self.x[a][j] = v[a];
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn feet() -> [Vector3<f64>; 4] {
        [
            Vector3::new(0.2, -0.05, -0.26),
            Vector3::new(0.2, 0.05, -0.26),
            Vector3::new(-0.2, -0.05, -0.26),
            Vector3::new(-0.2, 0.05, -0.26),
        ]
    }

    /// A body moving at constant velocity over four standing feet, observed through exact
    /// kinematics: the filter's velocity converges to the true one and its position follows.
    #[test]
    fn velocity_converges_with_exact_kinematics() {
        let v_true = Vector3::new(0.15, -0.02, 0.01);
        let f = feet();
        let mut kf = BodyKf::new(KfSettings::default(), &Vector3::zeros(), &f);
        let dt = 1e-3;
        // 6 s: the accelerometer-bias state settles with the velocity
        for k in 1..=6000 {
            let p = v_true * (k as f64 * dt);
            kf.predict(&Vector3::zeros(), &[1.0; 4], dt);
            let obs = core::array::from_fn(|i| FootObservation {
                position: f[i] - p,
                velocity: -v_true,
                trust: 1.0,
            });
            kf.update(&obs, Some(-0.26));
        }
        // velocity and bias decorrelate through the positions only, at about 1/t (measured
        // 2.5e-5 m/s after 2 s, 8.9e-6 after 6 s)
        assert!((kf.velocity() - v_true).norm() < 2e-5, "{}", kf.velocity());
        let p = v_true * 6.0;
        assert!((kf.position() - p).norm() < 1e-3, "{} vs {p}", kf.position());
        // weakly observable at constant velocity: 2.5e-4 m/s² left after 6 s (measured)
        assert!(kf.accel_bias().norm() < 1e-3, "{}", kf.accel_bias());
        assert_eq!(kf.accepted(), [true; 4]);
    }

    /// A "stance" foot that moves (it slips, or carries no load) is not taken as standing.
    #[test]
    fn a_moving_stance_foot_is_gated_out() {
        let f = feet();
        let mut kf = BodyKf::new(KfSettings::default(), &Vector3::zeros(), &f);
        for _ in 0..200 {
            kf.predict(&Vector3::zeros(), &[1.0; 4], 1e-3);
            let mut obs = core::array::from_fn(|i| FootObservation {
                position: f[i],
                velocity: Vector3::zeros(),
                trust: 1.0,
            });
            obs[2].velocity = Vector3::new(0.8, 0.0, 0.0);
            kf.update(&obs, Some(-0.26));
        }
        assert_eq!(kf.accepted(), [true, true, false, true]);
        assert!(kf.velocity().norm() < 1e-3);
    }

    #[test]
    fn rotation_turns_the_means() {
        let f = feet();
        let mut kf = BodyKf::new(KfSettings::default(), &Vector3::new(1.0, 2.0, 3.0), &f);
        let turn = hrom::so3::exp(&Vector3::new(0.0, 0.3, 0.0));
        kf.rotate(&turn);
        assert!((kf.position() - turn * Vector3::new(1.0, 2.0, 3.0)).norm() < 1e-12);
        assert!((kf.foot(1) - turn * f[1]).norm() < 1e-12);
    }
}
