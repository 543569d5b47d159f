//! Low-level leg control at the physics rate (DESIGN §6), moved here from `sim`: it is what the
//! flight controller runs every millisecond.
//!
//! Per leg, from a planned reference ([`LegCommand`], HROM leg coordinates):
//! - **stance**: the planned GRF `f` (planning frame, the force the ground applies on the foot)
//!   becomes joint torques through the leg Jacobian, `τ = −J_cᵀ Rᵀ f` (the leg pushes on the
//!   ground with `−f`; `J_c` is the Jacobian of the ball's contact point, `foot_radius` below the
//!   foot centre, [`KneeLeg::contact_jacobian`]), plus a joint PD about the planned posture;
//! - **swing**: a Cartesian PD on the foot relative to the hip (body frame) tracks the planned
//!   foot path `d(q_ref)`, `ḋ = D(q_ref) q̇_ref`, mapped by `J_pᵀ`, plus a light joint PD;
//! - both: optional compensation of the leg links' own weight (`τ_g`, static, torso acceleration
//!   neglected); torques clamped to ±`torque_max`, thrust to `‖T‖ ≤ thrust_max`.
//!
//! Planned leg coordinates are mapped to joints with [`KneeLeg::hrom_to_joints`]; an unreachable
//! reference (r outside the thigh + shin reach) is an error, never a panic.
//! [`LegController::compute`] allocates nothing.
#![allow(non_snake_case)]

use crate::error::{check_finite, check_range, OnboardError};
use crate::frame::LegJoints;
use hrom::kinematics::{foot_from_hip, foot_from_hip_jacobian, KneeLeg};
use hrom::{layout, Input, Params, State, N_LEGS};
use nalgebra::{Matrix3, SMatrix, SVector, Vector3};
use serde::{Deserialize, Serialize};

/// Contact phase of a leg in the plan.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum LegMode {
    /// Foot on the ground: GRF feedforward + joint PD.
    #[default]
    Stance,
    /// Foot in the air: track the planned foot path.
    Swing,
}

/// The planned reference of one leg.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct LegCommand {
    /// Stance or swing.
    pub mode: LegMode,
    /// Planned HROM leg coordinates `(φ, γ, r)` (rad, rad, m).
    pub q_ref: Vector3<f64>,
    /// Planned HROM leg rates `(φ̇, γ̇, ṙ)` (rad/s, rad/s, m/s).
    pub qd_ref: Vector3<f64>,
    /// Planned GRF on the foot, planning frame (N). Used in stance only.
    pub grf_ref: Vector3<f64>,
}

/// The plan sample handed to the legs at one tick: four leg commands and the thrust.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PlanReference {
    /// Leg commands, legs 0 FR, 1 FL, 2 HR, 3 HL.
    pub legs: [LegCommand; N_LEGS],
    /// Planned thrust on the torso, planning frame (N).
    pub thrust: Vector3<f64>,
}

impl PlanReference {
    /// The reference of an HROM plan sample `(x, u)`: leg coordinates and rates from `x`, GRF and
    /// thrust from `u`; `stance[i]` selects the mode of leg i.
    pub fn from_hrom(x: &State, u: &Input, stance: [bool; N_LEGS]) -> Self {
        let mut r = Self { thrust: layout::thrust(u), ..Default::default() };
        for (leg, (cmd, &on_ground)) in r.legs.iter_mut().zip(&stance).enumerate() {
            *cmd = LegCommand {
                mode: if on_ground { LegMode::Stance } else { LegMode::Swing },
                q_ref: layout::leg_q(x, leg),
                qd_ref: layout::leg_qd(x, leg),
                grf_ref: layout::grf(u, leg),
            };
        }
        r
    }

    /// Every leg in stance at the same posture `q_ref` with the given GRF, zero thrust.
    pub fn stand(q_ref: &Vector3<f64>, grf: &[Vector3<f64>; N_LEGS]) -> Self {
        let mut r = Self::default();
        for (cmd, f) in r.legs.iter_mut().zip(grf) {
            *cmd = LegCommand { mode: LegMode::Stance, q_ref: *q_ref, qd_ref: Vector3::zeros(), grf_ref: *f };
        }
        r
    }

    /// Errors with [`OnboardError::NonFinite`] if any entry is NaN or infinite.
    pub fn check_finite(&self) -> Result<(), OnboardError> {
        for l in &self.legs {
            check_finite("reference.q_ref", l.q_ref.as_slice())?;
            check_finite("reference.qd_ref", l.qd_ref.as_slice())?;
            check_finite("reference.grf_ref", l.grf_ref.as_slice())?;
        }
        check_finite("reference.thrust", self.thrust.as_slice())
    }
}

/// Gains of the leg controller. Defaults tuned for Husky at 1 kHz.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LegControllerConfig {
    /// Stance joint stiffness per joint (frontal, sagittal, knee) (N·m/rad). Default (20, 20, 20).
    pub kp_stance: [f64; 3],
    /// Stance joint damping (N·m·s/rad). Default (0.15, 0.15, 0.15). Measured with the estimator's
    /// encoder rates (README, three seeds per slope): 0.3 slips 8–21 mm per stance at 90–120°;
    /// 0.05 and 0.1 fall at 135° in two seeds of three; 0.15 climbs 0–135° in every seed, slip
    /// ≤ 4.9 mm.
    pub kd_stance: [f64; 3],
    /// Swing Cartesian foot stiffness, body frame (N/m). Default 600.
    pub kp_swing: f64,
    /// Swing Cartesian foot damping (N·s/m). Default 8.
    pub kd_swing: f64,
    /// Swing joint stiffness, added to the Cartesian PD (N·m/rad). Default (1, 1, 1).
    pub kp_swing_joint: [f64; 3],
    /// Swing joint damping (N·m·s/rad). Default (0.05, 0.05, 0.05).
    pub kd_swing_joint: [f64; 3],
    /// Compensate the weight of the leg links. Default true.
    pub gravity_compensation: bool,
    /// Touchdown-seeking stance start ([`crate::Onboard`]): a planned stance whose foot the body
    /// filter has not yet found standing keeps the swing controller and lengthens the leg at
    /// `touchdown_reach_mps` from its planned posture until it is, or `touchdown_wait_s` has
    /// passed. Default true (false: the stance starts on the schedule; measured over six
    /// two-facet profiles, seeds 0–15, with the plane's 0.3 s memory throughout: 96 of 96 runs
    /// complete, none falls, 65 within 1 cm of slip per stance, against 86, 3 and 44 on the
    /// schedule; README, Terrain).
    pub touchdown_seek: bool,
    /// Leg-length rate while seeking the ground (m/s). Default 0.5 (measured with the terrain
    /// recipe, seeds 0–15: 0.5 m/s and 0.12 s within 1 cm in 65 of 96 runs, no fall; 0.3 m/s and
    /// 0.08 s 54, three falls at the crest).
    pub touchdown_reach_mps: f64,
    /// Longest wait for the touchdown after the planned stance start (s). Default 0.12.
    pub touchdown_wait_s: f64,
}

impl Default for LegControllerConfig {
    fn default() -> Self {
        Self {
            kp_stance: [20.0; 3],
            kd_stance: [0.15; 3],
            kp_swing: 600.0,
            kd_swing: 8.0,
            kp_swing_joint: [1.0; 3],
            kd_swing_joint: [0.05; 3],
            gravity_compensation: true,
            touchdown_seek: true,
            touchdown_reach_mps: 0.5,
            touchdown_wait_s: 0.12,
        }
    }
}

impl LegControllerConfig {
    /// Checks every gain (finite, in [0, 1e5]).
    pub fn validate(&self) -> Result<(), OnboardError> {
        for v in self.kp_stance {
            check_range("leg_control.kp_stance", v, 0.0, 1e5)?;
        }
        for v in self.kd_stance {
            check_range("leg_control.kd_stance", v, 0.0, 1e5)?;
        }
        check_range("leg_control.kp_swing", self.kp_swing, 0.0, 1e5)?;
        check_range("leg_control.kd_swing", self.kd_swing, 0.0, 1e5)?;
        for v in self.kp_swing_joint {
            check_range("leg_control.kp_swing_joint", v, 0.0, 1e5)?;
        }
        for v in self.kd_swing_joint {
            check_range("leg_control.kd_swing_joint", v, 0.0, 1e5)?;
        }
        check_range("leg_control.touchdown_reach_mps", self.touchdown_reach_mps, 0.0, 5.0)?;
        check_range("leg_control.touchdown_wait_s", self.touchdown_wait_s, 0.0, 1.0)?;
        Ok(())
    }
}

/// What the leg controller needs of the robot's state: the torso attitude in the planning frame
/// (to map planned GRFs into the body and gravity into the legs) and the joints.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LegState {
    /// Torso attitude `R` (body → planning frame).
    pub rotation: Matrix3<f64>,
    /// Joint angles per leg `(frontal, sagittal, knee)` (rad).
    pub q: LegJoints,
    /// Joint rates per leg (rad/s).
    pub qd: LegJoints,
}

/// Joint torques and thrust of one tick, in the planning frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LegOutput {
    /// Joint torques per leg `(frontal, sagittal, knee)` (N·m), clamped to ±`torque_max`.
    pub torque: LegJoints,
    /// Thrust on the torso, planning frame (N), `‖T‖ ≤ thrust_max`.
    pub thrust: Vector3<f64>,
    /// The reference's joint rates per leg (rad/s): the planned leg rates mapped to the joints.
    pub qd_ref: LegJoints,
}

impl Default for LegOutput {
    fn default() -> Self {
        Self {
            torque: [Vector3::zeros(); N_LEGS],
            thrust: Vector3::zeros(),
            qd_ref: [Vector3::zeros(); N_LEGS],
        }
    }
}

impl LegOutput {
    /// Clamped to the limits: every joint torque to `[−torque_max, torque_max]`, the thrust to
    /// `‖T‖ ≤ thrust_max` (scaled, direction kept).
    pub fn clamped(&self, torque_max: f64, thrust_max: f64) -> Self {
        let torque = self.torque.map(|t| t.map(|v| v.clamp(-torque_max, torque_max)));
        let n = self.thrust.norm();
        let thrust = if n > thrust_max { self.thrust * (thrust_max / n) } else { self.thrust };
        Self { torque, thrust, qd_ref: self.qd_ref }
    }
}

/// The low-level leg controller. Holds the gains, the leg geometry and the limits; stateless
/// between ticks.
#[derive(Debug, Clone)]
pub struct LegController {
    cfg: LegControllerConfig,
    geom: KneeLeg,
    link_mass: [f64; 3],
    foot_radius: f64,
    torque_max: f64,
    thrust_max: f64,
}

impl LegController {
    /// A controller for a robot with parameters `params` (link masses, lengths, limits) and ball
    /// feet of radius `foot_radius` (m): the stance GRF acts at the ball's contact point,
    /// `foot_radius` below the foot centre along the ground normal.
    pub fn new(cfg: LegControllerConfig, params: &Params, foot_radius: f64) -> Result<Self, OnboardError> {
        cfg.validate()?;
        check_range("foot_radius", foot_radius, 0.0, 0.1)?;
        Ok(Self {
            cfg,
            geom: KneeLeg::from_params(params),
            link_mass: params.link_mass,
            foot_radius,
            torque_max: params.torque_max,
            thrust_max: params.thrust_max,
        })
    }

    /// The gains.
    pub fn config(&self) -> &LegControllerConfig {
        &self.cfg
    }

    /// The knee-leg geometry.
    pub fn geometry(&self) -> &KneeLeg {
        &self.geom
    }

    /// Joint torque limit (N·m) and thrust limit (N) the output is clamped to.
    pub fn limits(&self) -> (f64, f64) {
        (self.torque_max, self.thrust_max)
    }

    /// Static joint torques that hold the leg links of a leg at `q` against gravity `g_b` (body
    /// frame, m/s²) (N·m, frontal, sagittal, knee).
    pub fn gravity_torque(&self, q: &Vector3<f64>, g_b: &Vector3<f64>) -> Vector3<f64> {
        let [_, m_t, m_s] = self.link_mass;
        let (l1, l2) = (self.geom.thigh, self.geom.shin);
        let (sa, ca) = libm::sincos(q.x);
        let rx = Matrix3::new(1.0, 0.0, 0.0, 0.0, ca, -sa, 0.0, sa, ca);
        let (s1, c1) = libm::sincos(q.y);
        let (s12, c12) = libm::sincos(q.y + q.z);
        let knee = rx * Vector3::new(-l1 * s1, 0.0, -l1 * c1);
        let c_thigh = knee * 0.5;
        let c_shin = knee + rx * Vector3::new(-0.5 * l2 * s12, 0.0, -0.5 * l2 * c12);
        let (w_t, w_s) = (g_b * m_t, g_b * m_s);
        let ey = rx * Vector3::y();
        // Gravity moment about each joint axis from the links distal to it; hold = −moment.
        let frontal = Vector3::x().dot(&(c_thigh.cross(&w_t) + c_shin.cross(&w_s)));
        let sagittal = ey.dot(&(c_thigh.cross(&w_t) + c_shin.cross(&w_s)));
        let kneet = ey.dot(&(c_shin - knee).cross(&w_s));
        -Vector3::new(frontal, sagittal, kneet)
    }

    /// Joint torques and thrust for one tick: `s` the robot's (estimated) state, `g` gravity in
    /// the planning frame (m/s²), `reference` the plan sample. Writes the clamped result into
    /// `out`. A non-finite reference or a leg length beyond reach is an error and leaves `out`
    /// as it was.
    pub fn compute(
        &self,
        s: &LegState,
        g: &Vector3<f64>,
        reference: &PlanReference,
        out: &mut LegOutput,
    ) -> Result<(), OnboardError> {
        reference.check_finite()?;
        let Rt = s.rotation.transpose();
        let g_b = Rt * g;
        let contact_offset = Rt * Vector3::new(0.0, 0.0, -self.foot_radius);
        let c = &self.cfg;
        let mut next = LegOutput::default();
        for leg in 0..N_LEGS {
            let cmd = &reference.legs[leg];
            let (q_ref, qd_ref) = self
                .geom
                .hrom_to_joints(&cmd.q_ref, &cmd.qd_ref)
                .map_err(|error| OnboardError::Leg { leg, error })?;
            next.qd_ref[leg] = qd_ref;
            let (q, qd) = (s.q[leg], s.qd[leg]);
            let J = self.geom.jacobian(&q);
            let mut tau = match cmd.mode {
                LegMode::Stance => {
                    let Jc = self.geom.contact_jacobian(&q, &contact_offset);
                    let ff = -(Jc.transpose() * (Rt * cmd.grf_ref));
                    let pd = Vector3::from(c.kp_stance).component_mul(&(q_ref - q))
                        + Vector3::from(c.kd_stance).component_mul(&(qd_ref - qd));
                    ff + pd
                }
                LegMode::Swing => {
                    let d_ref = foot_from_hip(&cmd.q_ref);
                    let dd_ref = foot_from_hip_jacobian(&cmd.q_ref) * cmd.qd_ref;
                    let d = self.geom.foot_from_hip(&q);
                    let dd = J * qd;
                    let f = (d_ref - d) * c.kp_swing + (dd_ref - dd) * c.kd_swing;
                    J.transpose() * f
                        + Vector3::from(c.kp_swing_joint).component_mul(&(q_ref - q))
                        + Vector3::from(c.kd_swing_joint).component_mul(&(qd_ref - qd))
                }
            };
            if c.gravity_compensation {
                tau += self.gravity_torque(&q, &g_b);
            }
            next.torque[leg] = tau;
        }
        next.thrust = reference.thrust;
        *out = next.clamped(self.torque_max, self.thrust_max);
        Ok(())
    }
}

/// Weighted least-norm static GRF: forces `f_i` (planning frame) on the stance feet such that
/// `Σ f_i = −m g − T` and `Σ (p_f,i − c) × f_i = 0` about the COM `c` (both exact).
///
/// The moment balance fixes how the normal load shifts between the feet (on a slope the uphill
/// feet unload); the split of the tangential force is free. The plain least-norm solution splits
/// it equally, which pushes the unloaded feet out of their cones (cone use 1.9 at the front feet on
/// 30°). Here `Σ ‖f_t,i‖² / f_n,i + f_n,i²` is minimised instead (two passes: the first gives the
/// normal loads that weight the second), which makes `f_t,i ∝ f_n,i`, i.e. every foot uses the same
/// share of its friction cone. A tiny Tikhonov term keeps it defined with fewer than three stance
/// feet, where the moment can only be balanced in the least-squares sense. Swing feet get zero.
pub fn static_grf(
    mass: f64,
    com: &Vector3<f64>,
    feet: &[Vector3<f64>; N_LEGS],
    stance: [bool; N_LEGS],
    g: &Vector3<f64>,
    thrust: &Vector3<f64>,
) -> [Vector3<f64>; N_LEGS] {
    let mut b = SVector::<f64, 6>::zeros();
    let total = -(g * mass) - thrust;
    b.fixed_rows_mut::<3>(0).copy_from(&total);
    let n_stance = stance.iter().filter(|&&s| s).count().max(1) as f64;
    let mut f_n = [total.z.abs().max(1.0) / n_stance; N_LEGS];
    let mut f = [Vector3::zeros(); N_LEGS];
    for _pass in 0..2 {
        // Scaled variables y_i = W_i^{1/2} f_i turn the weighted problem into a least-norm one,
        // W_i = diag(1/f_n,i, 1/f_n,i, 1) · f̄ (f̄ the mean load, for conditioning).
        let scale: [Matrix3<f64>; N_LEGS] = core::array::from_fn(|leg| {
            let s_t = libm::sqrt(
                f_n[leg].max(0.05 * total.z.abs()).max(1e-3) / (total.z.abs().max(1.0) / n_stance),
            );
            Matrix3::from_diagonal(&Vector3::new(s_t, s_t, 1.0))
        });
        let mut A = SMatrix::<f64, 6, 12>::zeros();
        for leg in 0..N_LEGS {
            if !stance[leg] {
                continue;
            }
            A.fixed_view_mut::<3, 3>(0, 3 * leg).copy_from(&scale[leg]);
            A.fixed_view_mut::<3, 3>(3, 3 * leg).copy_from(&((feet[leg] - com).cross_matrix() * scale[leg]));
        }
        let AAt = A * A.transpose() + SMatrix::<f64, 6, 6>::identity() * 1e-9;
        let y = AAt.lu().solve(&b).unwrap_or_else(SVector::zeros);
        let y = A.transpose() * y;
        f = core::array::from_fn(|leg| scale[leg] * Vector3::new(y[3 * leg], y[3 * leg + 1], y[3 * leg + 2]));
        f_n = f.map(|fi| fi.z);
    }
    f
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn static_grf_balances_weight_and_moment() {
        let g = Vector3::new(0.0, 0.0, -9.81);
        let com = Vector3::new(0.01, 0.0, 0.27);
        let feet = [
            Vector3::new(0.2, -0.05, 0.0),
            Vector3::new(0.2, 0.05, 0.0),
            Vector3::new(-0.2, -0.05, 0.0),
            Vector3::new(-0.2, 0.05, 0.0),
        ];
        let f = static_grf(6.32, &com, &feet, [true; 4], &g, &Vector3::zeros());
        let total: Vector3<f64> = f.iter().sum();
        assert!((total - Vector3::new(0.0, 0.0, 6.32 * 9.81)).norm() < 1e-6);
        let moment: Vector3<f64> = (0..4).map(|i| (feet[i] - com).cross(&f[i])).sum();
        assert!(moment.norm() < 1e-6, "{moment}");
        // On a 30° slope every foot uses the same share of its cone, tan 30°.
        let th = 30f64.to_radians();
        let g = Vector3::new(-th.sin(), 0.0, -th.cos()) * 9.81;
        let f = static_grf(6.32, &com, &feet, [true; 4], &g, &Vector3::zeros());
        let total: Vector3<f64> = f.iter().sum();
        assert!((total + g * 6.32).norm() < 1e-6);
        let moment: Vector3<f64> = (0..4).map(|i| (feet[i] - com).cross(&f[i])).sum();
        assert!(moment.norm() < 1e-6, "{moment}");
        for fi in f {
            let cone = fi.xy().norm() / fi.z;
            assert!((cone - th.tan()).abs() < 0.01, "cone use {cone} of {fi}");
        }
    }
}
