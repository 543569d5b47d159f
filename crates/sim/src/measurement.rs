//! What the plant reports: torso pose and twist, joint angles and rates, per-foot kinematics and
//! the contact force read from Rapier's solver.
use crate::error::SimError;
use crate::projection::{project_to_hrom, TorsoState};
use hrom::kinematics::KneeLeg;
use hrom::{State, N_LEGS};
use nalgebra::{Matrix3, Vector3};
use onboard::LegJoints;

/// One foot as sensed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FootState {
    /// Foot point (ball centre) in S (m).
    pub position: Vector3<f64>,
    /// Foot point velocity in S (m/s).
    pub velocity: Vector3<f64>,
    /// Contact point of the ball with the slope plane, S (m): `position − (0, 0, foot_radius)`.
    /// This is where the contact force acts (use it for moment balances).
    pub contact_point: Vector3<f64>,
    /// Contact force the ground applied on the foot during the last step, S frame (N), from the
    /// solver's impulses / dt.
    pub force: Vector3<f64>,
    /// Normal of the terrain segment under the foot, S frame (z of S on a single slope).
    pub surface_normal: Vector3<f64>,
    /// Normal component `f_n = force · n` (N; ≥ 0 from the solver).
    pub normal_force: f64,
    /// Tangential component `force − n f_n` in S (N): `(f_x, f_y, 0)` on a single slope.
    pub tangential_force: Vector3<f64>,
    /// Whether the solver applied a positive normal impulse on the foot in the last step.
    pub contact: bool,
    /// Terrain segment under the foot.
    pub segment: usize,
}

impl Default for FootState {
    fn default() -> Self {
        Self {
            position: Vector3::zeros(),
            velocity: Vector3::zeros(),
            contact_point: Vector3::zeros(),
            force: Vector3::zeros(),
            surface_normal: Vector3::z(),
            normal_force: 0.0,
            tangential_force: Vector3::zeros(),
            contact: false,
            segment: 0,
        }
    }
}

impl FootState {
    /// Sets the contact force and its components along and across the surface normal `n` (unit,
    /// S frame). For `n = e_z` the arithmetic is exactly `(f_z, (f_x, f_y, 0))`.
    pub fn set_force(&mut self, f: Vector3<f64>, n: &Vector3<f64>) {
        self.force = f;
        self.surface_normal = *n;
        if *n == Vector3::z() {
            self.normal_force = f.z;
            self.tangential_force = Vector3::new(f.x, f.y, 0.0);
        } else {
            self.normal_force = f.dot(n);
            self.tangential_force = f - n * self.normal_force;
        }
    }

    /// Friction-cone use `‖f_t‖ / (μ f_n)` of this foot's force on its local surface, or `None`
    /// for a light contact (`f_n` below [`crate::metrics::MIN_NORMAL_FORCE`]) or `μ ≤ 0`.
    pub fn cone_use(&self, mu: f64) -> Option<f64> {
        (self.normal_force >= crate::metrics::MIN_NORMAL_FORCE && mu > 0.0)
            .then(|| self.tangential_magnitude() / (mu * self.normal_force))
    }

    /// `‖f_t‖` (N): on the S plane (`f_t.z = 0`) exactly `hypot(f_x, f_y)`.
    pub fn tangential_magnitude(&self) -> f64 {
        let t = &self.tangential_force;
        if t.z == 0.0 {
            t.x.hypot(t.y)
        } else {
            t.norm()
        }
    }
}

/// A plant measurement: the true state ([`crate::Plant::measurement`]) or the sensed one with noise
/// ([`crate::Plant::sense`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Measurement {
    /// Simulation time (s).
    pub t: f64,
    /// Torso attitude `R` (body → S).
    pub rotation: Matrix3<f64>,
    /// Torso COM position in S (m).
    pub position: Vector3<f64>,
    /// Torso angular velocity, body frame (rad/s).
    pub omega: Vector3<f64>,
    /// Torso COM velocity in S (m/s).
    pub velocity: Vector3<f64>,
    /// Joint angles per leg `(frontal, sagittal, knee)` (rad).
    pub q: LegJoints,
    /// Joint rates per leg (rad/s).
    pub qd: LegJoints,
    /// Feet, legs 0 FR, 1 FL, 2 HR, 3 HL.
    pub feet: [FootState; N_LEGS],
    /// Whether the torso box touched the ground in the last step (a fall).
    pub torso_contact: bool,
    /// Terrain segment under the robot: on a single slope 0; on a terrain the one under most
    /// feet (ties: the later one).
    pub segment: usize,
    /// Progress along the terrain profile (m): the COM's `x` of S on a single slope; on a terrain
    /// the feet's mean arc length (continuous through valleys and crests).
    pub arc_length: f64,
    /// Height of the COM above the surface of [`Self::segment`], along its normal (m): `z` of S
    /// on a single slope.
    pub height: f64,
}

impl Default for Measurement {
    fn default() -> Self {
        Self {
            t: 0.0,
            rotation: Matrix3::identity(),
            position: Vector3::zeros(),
            omega: Vector3::zeros(),
            velocity: Vector3::zeros(),
            q: [Vector3::zeros(); N_LEGS],
            qd: [Vector3::zeros(); N_LEGS],
            feet: [FootState::default(); N_LEGS],
            torso_contact: false,
            segment: 0,
            arc_length: 0.0,
            height: 0.0,
        }
    }
}

impl Measurement {
    /// Sum of the feet's normal forces (N).
    pub fn total_normal_force(&self) -> f64 {
        self.feet.iter().map(|f| f.normal_force).sum()
    }

    /// Sum of the feet's contact forces, S frame (N).
    pub fn total_force(&self) -> Vector3<f64> {
        self.feet.iter().map(|f| f.force).sum()
    }

    /// The joints and attitude a leg controller needs, from this (true or sensed) state.
    pub fn leg_state(&self) -> onboard::LegState {
        onboard::LegState { rotation: self.rotation, q: self.q, qd: self.qd }
    }

    /// Projection to the HROM state (DESIGN §6): legs from the foot relative to the hip via HROM's
    /// IK, leg rates through the leg Jacobians, torso pose and twist directly.
    pub fn hrom_state(&self, geom: &KneeLeg, x: &mut State) -> Result<(), SimError> {
        let torso = TorsoState {
            rotation: &self.rotation,
            position: &self.position,
            omega: &self.omega,
            velocity: &self.velocity,
        };
        project_to_hrom(geom, &torso, &self.q, &self.qd, x)
    }
}

/// Pose of one rigid body of the robot, S frame (for logs and visualisation).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BodyPose {
    /// Origin of the body's frame in S (m): torso COM, hip point, hip point, knee.
    pub position: Vector3<f64>,
    /// Attitude (body → S).
    pub rotation: Matrix3<f64>,
}
