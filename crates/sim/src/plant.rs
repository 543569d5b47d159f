//! The Rapier-3D Husky plant: 13 bodies (torso; per leg a hip link, thigh and shin), 18 DOF
//! (6 torso + 12 revolute), one reduced-coordinate multibody, spherical feet on the slope.
//!
//! ## Model
//! - Torso: the multibody root (free joint). Its rigid-body frame is the body frame b of DESIGN §2,
//!   origin at the torso COM, so the Rapier pose of the torso is `(R, p_b)` directly. Mass
//!   `torso_mass`, inertia diag `Params::inertia`. A cuboid collider (no mass) at the torso's
//!   geometric centre touches the ground only if the robot falls (`Measurement::torso_contact`).
//! - Per leg: frontal hip joint about body x at the hip `l_h,i` (torso → hip link), sagittal hip
//!   joint about the hip link's y at the same point (hip link → thigh), knee about the thigh's y at
//!   the thigh end (thigh → shin). Hip link: point-like mass at the hip; thigh and shin: uniform
//!   rods. The foot is a ball collider (no mass) centred at the shin end.
//! - Only the feet and the torso collide, and only with the ground ([`crate::slope`]); multibody
//!   self-contacts are off. Rapier's default joint damping (0.1 on angular DOFs) is set to zero,
//!   so the joints are ideal.
//!
//! ## Exact joint torques
//! Rapier has no generalized-force input for multibody joints, so a joint torque τ about the
//! joint axis `a` (world frame) is applied as a pure torque pair: `+τ a` on the child link and
//! `−τ a` on the parent link. Rapier maps link wrenches to generalized forces with the link body
//! Jacobians (`Q = Σ_links Jᵀ w`). A pure torque has no linear part; the child's angular Jacobian
//! equals the parent's plus `a` in the joint's own column, so the pair produces exactly `τ` on that
//! joint's DOF and zero on every other DOF (torso included). No motors are used (they would be
//! velocity-level constraints with an unknown force). `tests/torque.rs` checks the static holding
//! torques of hanging legs against the analytic gravity torques.
//!
//! ## Thrust
//! A force on the torso at its COM, in S, cleared and re-applied every step, clamped to
//! `‖T‖ ≤ thrust_max` (direction kept).
#![allow(non_snake_case)]

use crate::config::PlantConfig;
use crate::disturbance::ModelError;
use crate::error::{check_finite, SimError};
pub use crate::measurement::{BodyPose, FootState, Measurement};
use crate::noise::Gaussian;
use crate::slope::{self, to_na, to_rp};
use crate::terrain::Terrain;
use hrom::kinematics::KneeLeg;
use hrom::{Params, State, N_LEGS};
use nalgebra::{Matrix3, Quaternion, UnitQuaternion, Vector3};
use rapier3d_f64::prelude as rp;

/// Number of rigid bodies of the robot.
pub const N_BODIES: usize = 13;
/// Number of degrees of freedom of the robot (6 torso + 12 joints).
pub const N_DOF: usize = 18;
/// Number of actuated joints (3 per leg: frontal, sagittal, knee).
pub const N_JOINTS: usize = 12;

pub use onboard::LegJoints;

/// Half extents of the torso collision box (m). The torso box is an assumption (not published).
pub const TORSO_HALF_EXTENTS: [f64; 3] = [0.23, 0.09, 0.05];
/// Radius used for the rotational inertia of the thigh and shin rods and of the hip link (m).
pub(crate) const LINK_RADIUS: f64 = 0.01;
/// Radius of the (sphere-like) hip link for its inertia (m).
pub(crate) const HIP_LINK_RADIUS: f64 = 0.03;

/// What the plant applies during one step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlantInput {
    /// Joint torques per leg `(frontal, sagittal, knee)` (N·m); clamped to ±`torque_max`.
    pub torque: LegJoints,
    /// Thrust force on the torso at its COM, S frame (N); clamped to ‖T‖ ≤ `thrust_max`.
    pub thrust: Vector3<f64>,
}

impl Default for PlantInput {
    fn default() -> Self {
        Self { torque: [Vector3::zeros(); N_LEGS], thrust: Vector3::zeros() }
    }
}

impl PlantInput {
    /// Errors with [`SimError::NonFiniteCommand`] if any torque or thrust entry is NaN or infinite.
    pub fn check_finite(&self) -> Result<(), SimError> {
        for t in &self.torque {
            check_finite("torque", t.as_slice())?;
        }
        check_finite("thrust", self.thrust.as_slice())
    }

    /// The leg controller's output as the plant's input, when the controller's planning frame is
    /// S itself (the `truth` estimator mode): torques and thrust as they are.
    pub fn from_output(out: &onboard::LegOutput) -> Self {
        Self { torque: out.torque, thrust: out.thrust }
    }

    /// What the actuators do with a command: joint torques as commanded, the propulsion unit's
    /// body-frame thrust turned into S by the torso's true attitude `rotation` (body → S).
    pub fn from_command(cmd: &onboard::ActuatorCommand, rotation: &Matrix3<f64>) -> Self {
        Self { torque: onboard::frame::legs_from_flat(&cmd.tau), thrust: rotation * cmd.thrust_body }
    }

    /// The input clamped to the limits: every joint torque to `[−torque_max, torque_max]`, the
    /// thrust to `‖T‖ ≤ thrust_max` (scaled, direction kept).
    pub fn clamped(&self, torque_max: f64, thrust_max: f64) -> Self {
        let torque = self.torque.map(|t| t.map(|v| v.clamp(-torque_max, torque_max)));
        let n = self.thrust.norm();
        let thrust = if n > thrust_max { self.thrust * (thrust_max / n) } else { self.thrust };
        Self { torque, thrust }
    }
}

#[derive(Debug, Clone, Copy)]
struct LegBodies {
    hip: rp::RigidBodyHandle,
    thigh: rp::RigidBodyHandle,
    shin: rp::RigidBodyHandle,
    /// Frontal, sagittal, knee joint (the handle of each joint's child link).
    joints: [rp::MultibodyJointHandle; 3],
    foot: rp::ColliderHandle,
}

/// The Rapier Husky plant. See the module docs for the model.
pub struct Plant {
    config: PlantConfig,
    params: Params,
    geom: KneeLeg,
    slope: f64,
    g_s: Vector3<f64>,
    world: rp::PhysicsWorld,
    torso: rp::RigidBodyHandle,
    torso_collider: rp::ColliderHandle,
    ground: Vec<rp::ColliderHandle>,
    terrain: Terrain,
    legs: [LegBodies; N_LEGS],
    time: f64,
    steps: u64,
    applied: PlantInput,
    truth: Measurement,
    noise: Gaussian,
    /// The torso's true COM in its body frame (m): zero unless a model error moves it.
    torso_com: Vector3<f64>,
    /// External force on the torso COM, S frame (N): a push ([`crate::disturbance`]).
    external: Vector3<f64>,
}

fn quat_to_matrix(q: &rp::Rotation) -> Matrix3<f64> {
    UnitQuaternion::new_unchecked(Quaternion::new(q.w, q.x, q.y, q.z)).to_rotation_matrix().into_inner()
}

fn matrix_to_quat(r: &Matrix3<f64>) -> rp::Rotation {
    let q = UnitQuaternion::from_matrix(r);
    rp::Rotation::from_xyzw(q.i, q.j, q.k, q.w).normalize()
}

pub(crate) fn rod_inertia(m: f64, len: f64) -> rp::Vector {
    let t = m * (len * len / 12.0 + LINK_RADIUS * LINK_RADIUS / 4.0);
    rp::Vector::new(t, t, 0.5 * m * LINK_RADIUS * LINK_RADIUS)
}

impl Plant {
    /// Builds the plant of `config` on the infinite slope of `config.slope_deg`, standing in
    /// `config.initial` with zero velocity.
    ///
    /// Allocates the Rapier world (13 bodies, 6 colliders, one multibody); stepping it afterwards
    /// reuses Rapier's buffers.
    pub fn new(config: PlantConfig) -> Result<Self, SimError> {
        let terrain = Terrain::single(config.slope_deg);
        Self::with_terrain(config, terrain)
    }

    /// Builds the plant of `config` on `terrain` ([`crate::terrain`]): the plant frame is the
    /// first segment's (its angle must be `config.slope_deg`), the robot starts on it.
    pub fn with_terrain(config: PlantConfig, terrain: Terrain) -> Result<Self, SimError> {
        Self::with_model(config, terrain, &ModelError::default())
    }

    /// [`Self::with_terrain`] with a plant that differs from the model of `config`
    /// ([`ModelError`]): the torso's mass, inertia and COM (a payload included) and the leg
    /// masses are `model`'s; the body frame stays where the model puts the COM, so hips,
    /// colliders and the joints are where the model has them. [`Self::params`] are then the
    /// true parameters (masses); the controller must be built from `config.params()`.
    pub fn with_model(config: PlantConfig, terrain: Terrain, model: &ModelError) -> Result<Self, SimError> {
        config.validate()?;
        if terrain.first_angle() != config.slope_rad() {
            return Err(SimError::Terrain {
                segment: 0,
                field: "angle_deg",
                value: terrain.first_angle().to_degrees(),
                range: "the plant's slope_deg (the plant frame is the first segment's)",
            });
        }
        let nominal = config.params();
        let params = model.apply(&nominal);
        let geom = KneeLeg::from_params(&params);
        let slope = config.slope_rad();
        let g_s = slope::gravity_s(config.gravity, slope);
        let (mut world, ground) = slope::new_world(&config, &terrain);
        // the robot's colliders carry the largest μ of the ground: with the `Min` rule each
        // ground collider's own μ is then the one in effect (a friction patch, crate::terrain)
        let mu = terrain.max_mu().map_or(config.mu, |m| m.max(config.mu));

        // Initial posture: every leg at the HROM coordinates of `initial.leg`, torso level, feet on
        // the slope (ball centres at z = foot_radius), plus `drop`.
        let leg_h = Vector3::from(config.initial.leg);
        let (q0, _) = geom.hrom_to_joints(&leg_h, &Vector3::zeros())?;
        let d0 = geom.foot_from_hip(&q0);
        let z0 = config.foot_radius - (params.hip_offset[0].z + d0.z) + config.initial.drop;
        let p0 = Vector3::new(config.initial.x, 0.0, z0);

        let torso_builder =
            if config.fixed_base { rp::RigidBodyBuilder::fixed() } else { rp::RigidBodyBuilder::dynamic() };
        let inertia = params.inertia;
        let (torso_props, torso_com) = if model.is_none() {
            (rp::MassProperties::new(rp::Vector::ZERO, params.torso_mass, to_rp(&inertia)), Vector3::zeros())
        } else {
            let (m, c, i) = model.torso_mass_properties(&nominal);
            let cols = [0, 1, 2].map(|k| rp::Vector::new(i[(0, k)], i[(1, k)], i[(2, k)]));
            let mat = rapier3d_f64::math::Matrix::from_cols(cols[0], cols[1], cols[2]);
            (rp::MassProperties::with_inertia_matrix(to_rp(&c), m, mat), c)
        };
        let torso = world.insert_body(
            torso_builder.translation(to_rp(&p0)).additional_mass_properties(torso_props).can_sleep(false),
        );
        let centre = -params.com_offset;
        let h = TORSO_HALF_EXTENTS;
        let torso_collider = world.insert_collider(
            slope::contact_material(rp::ColliderBuilder::cuboid(h[0], h[1], h[2]), mu)
                .translation(to_rp(&centre)),
            Some(torso),
        );

        let [m_hip, m_thigh, m_shin] = params.link_mass;
        let (l1, l2) = (geom.thigh, geom.shin);
        let jr = config.joint_ranges;
        let mut legs = Vec::with_capacity(N_LEGS);
        for leg in 0..N_LEGS {
            let hip_b = params.hip_offset[leg];
            let hip_s = p0 + hip_b;
            let dynamic = || rp::RigidBodyBuilder::dynamic().can_sleep(false);
            let i_hip = 0.4 * m_hip * HIP_LINK_RADIUS * HIP_LINK_RADIUS;
            let hip = world.insert_body(dynamic().translation(to_rp(&hip_s)).additional_mass_properties(
                rp::MassProperties::new(rp::Vector::ZERO, m_hip, rp::Vector::splat(i_hip)),
            ));
            let thigh = world.insert_body(dynamic().translation(to_rp(&hip_s)).additional_mass_properties(
                rp::MassProperties::new(
                    rp::Vector::new(0.0, 0.0, -0.5 * l1),
                    m_thigh,
                    rod_inertia(m_thigh, l1),
                ),
            ));
            let knee_s = hip_s - Vector3::new(0.0, 0.0, l1);
            let shin = world.insert_body(dynamic().translation(to_rp(&knee_s)).additional_mass_properties(
                rp::MassProperties::new(
                    rp::Vector::new(0.0, 0.0, -0.5 * l2),
                    m_shin,
                    rod_inertia(m_shin, l2),
                ),
            ));
            let foot = world.insert_collider(
                slope::contact_material(rp::ColliderBuilder::ball(config.foot_radius), mu)
                    .translation(rp::Vector::new(0.0, 0.0, -l2)),
                Some(shin),
            );
            let frontal = rp::RevoluteJointBuilder::new(rp::Vector::X)
                .local_anchor1(to_rp(&hip_b))
                .local_anchor2(rp::Vector::ZERO)
                .limits(jr.frontal)
                .contacts_enabled(false);
            let sagittal = rp::RevoluteJointBuilder::new(rp::Vector::Y)
                .local_anchor1(rp::Vector::ZERO)
                .local_anchor2(rp::Vector::ZERO)
                .limits(jr.sagittal)
                .contacts_enabled(false);
            let knee = rp::RevoluteJointBuilder::new(rp::Vector::Y)
                .local_anchor1(rp::Vector::new(0.0, 0.0, -l1))
                .local_anchor2(rp::Vector::ZERO)
                .limits(jr.knee)
                .contacts_enabled(false);
            let mb = &mut world.multibody_joints;
            let j0 = mb.insert(torso, hip, frontal, true);
            let j1 = mb.insert(hip, thigh, sagittal, true);
            let j2 = mb.insert(thigh, shin, knee, true);
            let (Some(j0), Some(j1), Some(j2)) = (j0, j1, j2) else {
                return Err(SimError::LegMapping { leg, reason: "Rapier refused a multibody joint" });
            };
            legs.push(LegBodies { hip, thigh, shin, joints: [j0, j1, j2], foot });
        }
        let legs: [LegBodies; N_LEGS] = [legs[0], legs[1], legs[2], legs[3]];

        let mut plant = Self {
            noise: Gaussian::new(config.noise.seed),
            config,
            params,
            geom,
            slope,
            g_s,
            world,
            torso,
            torso_collider,
            ground,
            terrain,
            legs,
            time: 0.0,
            steps: 0,
            applied: PlantInput::default(),
            truth: Measurement::default(),
            torso_com,
            external: Vector3::zeros(),
        };
        {
            let (mb, _) = plant.multibody_mut();
            mb.damping_mut().fill(0.0);
            mb.set_self_contacts_enabled(false);
        }
        plant.set_posture(&Matrix3::identity(), &p0, &[q0; N_LEGS])?;
        Ok(plant)
    }

    fn multibody_mut(&mut self) -> (&mut rp::Multibody, &mut rp::RigidBodySet) {
        let h = self.legs[0].joints[0];
        let (mb, _) = self.world.multibody_joints.get_mut(h).expect("robot multibody exists");
        (mb, &mut self.world.bodies)
    }

    /// Puts the robot at rest in the given posture: torso attitude `R` and COM position `p` (S),
    /// plant joint angles per leg. Clears velocities (joint and torso) and the last contact forces.
    pub fn set_posture(
        &mut self,
        rotation: &Matrix3<f64>,
        position: &Vector3<f64>,
        q: &LegJoints,
    ) -> Result<(), SimError> {
        check_finite("posture.rotation", rotation.as_slice())?;
        check_finite("posture.position", position.as_slice())?;
        for qi in q {
            check_finite("posture.q", qi.as_slice())?;
        }
        let pose = rp::Pose::from_parts(to_rp(position), matrix_to_quat(rotation));
        if let Some(rb) = self.world.bodies.get_mut(self.torso) {
            rb.set_position(pose, true);
            rb.set_linvel(rp::Vector::ZERO, true);
            rb.set_angvel(rp::Vector::ZERO, true);
        }
        let legs = self.legs;
        let mut targets = Vec::with_capacity(N_JOINTS);
        for (leg, lb) in legs.iter().enumerate() {
            for (j, h) in lb.joints.iter().enumerate() {
                if let Some((mb, id)) = self.world.multibody_joints.get(*h) {
                    if let Some(link) = mb.link(id) {
                        targets.push((link.assembly_id(), q[leg][j] - link.joint().coords()[3]));
                    }
                }
            }
        }
        let (mb, bodies) = self.multibody_mut();
        let mut disp = vec![0.0; mb.ndofs()];
        for (i, v) in targets {
            disp[i] = v;
        }
        mb.apply_displacements(&disp);
        mb.generalized_velocity_mut().fill(0.0);
        mb.forward_kinematics(bodies, true);
        mb.update_rigid_bodies(bodies, true);
        for lb in legs {
            for b in [lb.hip, lb.thigh, lb.shin] {
                if let Some(rb) = bodies.get_mut(b) {
                    rb.set_linvel(rp::Vector::ZERO, true);
                    rb.set_angvel(rp::Vector::ZERO, true);
                }
            }
        }
        self.truth = self.read_truth(false);
        Ok(())
    }

    /// Advances the physics by one step `dt` with `input` (clamped to the limits first; the clamped
    /// value is [`Plant::applied`]). NaN/∞ in the input → [`SimError::NonFiniteCommand`] and the
    /// plant is left untouched.
    pub fn step(&mut self, input: &PlantInput) -> Result<(), SimError> {
        input.check_finite()?;
        let u = input.clamped(self.config.torque_max, self.config.thrust_max);
        self.apply(&u);
        self.world.step();
        self.steps += 1;
        self.time = self.steps as f64 * self.config.dt;
        self.applied = u;
        self.truth = self.read_truth(true);
        let m = &self.truth;
        let finite = m.position.iter().chain(m.velocity.iter()).chain(m.omega.iter()).all(|v| v.is_finite())
            && m.q.iter().chain(m.qd.iter()).all(|v| v.iter().all(|x| x.is_finite()));
        if finite {
            Ok(())
        } else {
            Err(SimError::NonFiniteState { t: self.time })
        }
    }

    fn apply(&mut self, u: &PlantInput) {
        let bodies = &mut self.world.bodies;
        let rot = |b: &rp::RigidBodySet, h: rp::RigidBodyHandle| {
            b.get(h).map(|rb| *rb.rotation()).unwrap_or_default()
        };
        for h in core::iter::once(self.torso).chain(self.legs.iter().flat_map(|l| [l.hip, l.thigh, l.shin])) {
            if let Some(rb) = bodies.get_mut(h) {
                rb.reset_forces(false);
                rb.reset_torques(false);
            }
        }
        if let Some(rb) = bodies.get_mut(self.torso) {
            if self.external == Vector3::zeros() {
                rb.add_force(to_rp(&u.thrust), true);
            } else {
                rb.add_force(to_rp(&(u.thrust + self.external)), true);
            }
        }
        for (leg, lb) in self.legs.iter().enumerate() {
            let axes = [
                rot(bodies, self.torso) * rp::Vector::X,
                rot(bodies, lb.hip) * rp::Vector::Y,
                rot(bodies, lb.thigh) * rp::Vector::Y,
            ];
            let pairs = [(self.torso, lb.hip), (lb.hip, lb.thigh), (lb.thigh, lb.shin)];
            for j in 0..3 {
                let t = axes[j] * u.torque[leg][j];
                let (parent, child) = pairs[j];
                if let Some(rb) = bodies.get_mut(child) {
                    rb.add_torque(t, true);
                }
                if let Some(rb) = bodies.get_mut(parent) {
                    rb.add_torque(-t, true);
                }
            }
        }
    }

    fn read_truth(&self, with_contacts: bool) -> Measurement {
        let bodies = &self.world.bodies;
        let mut m = Measurement { t: self.time, ..Default::default() };
        if let Some(rb) = bodies.get(self.torso) {
            m.rotation = quat_to_matrix(rb.rotation());
            m.position = to_na(rb.translation());
        }
        // Velocities come from the multibody's generalized velocity (what the positions are
        // integrated with); Rapier's per-body `linvel`/`angvel` of multibody links lag one step.
        // The free root's first six DOFs are the torso COM velocity and angular velocity in S.
        let mbs = &self.world.multibody_joints;
        if !self.config.fixed_base {
            if let Some((mb, _)) = mbs.get(self.legs[0].joints[0]) {
                let v = mb.generalized_velocity();
                if v.len() >= 6 {
                    m.velocity = Vector3::new(v[0], v[1], v[2]);
                    m.omega = m.rotation.transpose() * Vector3::new(v[3], v[4], v[5]);
                    if self.torso_com != Vector3::zeros() {
                        // the free joint moves the true COM; the body frame's origin is the
                        // model's COM point
                        m.velocity -= Vector3::new(v[3], v[4], v[5]).cross(&(m.rotation * self.torso_com));
                    }
                }
            }
        }
        for (leg, lb) in self.legs.iter().enumerate() {
            for (j, h) in lb.joints.iter().enumerate() {
                if let Some((mb, id)) = mbs.get(*h) {
                    if let Some(link) = mb.link(id) {
                        m.q[leg][j] = link.joint().coords()[3];
                        m.qd[leg][j] = mb.joint_velocity(link)[0];
                    }
                }
            }
            let foot = &mut m.feet[leg];
            if let Some(rb) = bodies.get(lb.shin) {
                foot.position =
                    to_na(rb.position().transform_point(rp::Vector::new(0.0, 0.0, -self.geom.shin)));
            }
            foot.contact_point = foot.position - Vector3::new(0.0, 0.0, self.config.foot_radius);
            // Foot velocity from the generalized velocity: v_b + R (ω × l_i + J_p q̇).
            let l = self.params.hip_offset[leg] + self.geom.foot_from_hip(&m.q[leg]);
            foot.velocity =
                m.velocity + m.rotation * (m.omega.cross(&l) + self.geom.jacobian(&m.q[leg]) * m.qd[leg]);
            if with_contacts {
                let (f, touching) = slope::contact_force(&self.world, &self.ground, lb.foot, self.config.dt);
                foot.segment = self.terrain.locate(&foot.position).segment;
                let n = self.terrain.facets()[foot.segment].normal;
                foot.set_force(f, &n);
                foot.contact = touching;
            }
        }
        let here = self.terrain.locate(&m.position);
        (m.segment, m.arc_length, m.height) = (here.segment, here.s, here.height);
        if !self.terrain.is_single() {
            // On a terrain the COM's nearest facet is ambiguous in a valley (the robot standing on
            // the floor next to a wall is nearer the wall): progress is where the feet are —
            // their mean arc length —, the surface under the robot the facet under most feet.
            let feet = m.feet.map(|f| self.terrain.locate(&f.position));
            m.arc_length = feet.iter().map(|l| l.s).sum::<f64>() / N_LEGS as f64;
            let mut count = [0usize; crate::terrain::MAX_SEGMENTS];
            for l in &feet {
                count[l.segment.min(crate::terrain::MAX_SEGMENTS - 1)] += 1;
            }
            let best = (0..crate::terrain::MAX_SEGMENTS).max_by_key(|&k| (count[k], k)).unwrap_or(0);
            m.segment = best;
            let f = &self.terrain.facets()[best.min(self.terrain.facets().len() - 1)];
            m.height = (m.position - f.start).dot(&f.normal);
        }
        if with_contacts {
            m.torso_contact =
                slope::contact_force(&self.world, &self.ground, self.torso_collider, self.config.dt).1;
        }
        m
    }

    /// The true state after the last step (contact forces of the last step).
    pub fn measurement(&self) -> &Measurement {
        &self.truth
    }

    /// The sensed state: [`Plant::measurement`] plus Gaussian noise of `config.noise` (attitude
    /// noise as a body-frame rotation vector). Advances the noise generator; without noise it
    /// returns the true state and draws nothing.
    pub fn sense(&mut self) -> Measurement {
        let mut m = self.truth;
        let n = self.config.noise;
        if !n.is_active() {
            return m;
        }
        let g = &mut self.noise;
        let mut v3 = |std: f64| Vector3::new(g.sample(std), g.sample(std), g.sample(std));
        m.position += v3(n.position);
        let dth = v3(n.attitude);
        m.rotation *= UnitQuaternion::from_scaled_axis(dth).to_rotation_matrix().into_inner();
        m.velocity += v3(n.velocity);
        m.omega += v3(n.omega);
        for leg in 0..N_LEGS {
            m.q[leg] += v3(n.joint_angle);
            m.qd[leg] += v3(n.joint_rate);
            let f = m.feet[leg].force + v3(n.force);
            let normal = m.feet[leg].surface_normal;
            m.feet[leg].set_force(f, &normal);
        }
        m
    }

    /// The HROM state of the true plant state ([`Measurement::hrom_state`]).
    pub fn hrom_state(&self, x: &mut State) -> Result<(), SimError> {
        self.truth.hrom_state(&self.geom, x)
    }

    /// The true state in the planner's convention (the `truth` estimator mode): `m` (the true or
    /// the noisy sensed state) projected to HROM, with the feet's ball centres — `foot_radius`
    /// above the slope when standing — on the planner's ground plane z = 0, i.e. the COM height
    /// lowered by the foot radius.
    /// On a terrain the planner's frame is that of `facet` (typically the one under the COM):
    /// the state is turned into it and measured from its start point
    /// ([`crate::terrain::Facet::frame`]).
    pub fn truth_estimate(&self, m: &Measurement, facet: usize, x: &mut State) -> Result<(), SimError> {
        m.hrom_state(&self.geom, x)?;
        if !self.terrain.is_single() {
            let f = &self.terrain.facets()[facet.min(self.terrain.facets().len() - 1)];
            let r = f.frame();
            let rt = r.transpose();
            hrom::layout::set_rotation(x, &(rt * m.rotation));
            hrom::layout::set_position(x, &(rt * (m.position - f.start)));
            hrom::layout::set_velocity(x, &(rt * m.velocity));
        }
        x[hrom::layout::P_B + 2] -= self.config.foot_radius;
        Ok(())
    }

    /// Poses of the 13 bodies: torso, then per leg hip link, thigh, shin.
    pub fn body_poses(&self) -> [BodyPose; N_BODIES] {
        let mut out = [BodyPose { position: Vector3::zeros(), rotation: Matrix3::identity() }; N_BODIES];
        let handles =
            core::iter::once(self.torso).chain(self.legs.iter().flat_map(|l| [l.hip, l.thigh, l.shin]));
        for (o, h) in out.iter_mut().zip(handles) {
            if let Some(rb) = self.world.bodies.get(h) {
                o.position = to_na(rb.translation());
                o.rotation = quat_to_matrix(rb.rotation());
            }
        }
        out
    }

    /// Total mass of the 13 bodies (kg): torso + 4 × (hip + thigh + shin).
    pub fn total_mass(&self) -> f64 {
        self.params.torso_mass + 4.0 * self.params.link_mass.iter().sum::<f64>()
    }

    /// Centre of mass of the whole robot (13 bodies) in S (m), from the body poses and the
    /// configured link masses (hip link at the hip, thigh and shin at their midpoints).
    pub fn com(&self) -> Vector3<f64> {
        let poses = self.body_poses();
        let [m_h, m_t, m_s] = self.params.link_mass;
        let torso = poses[0].position + poses[0].rotation * self.torso_com;
        let mut c = torso * self.params.torso_mass;
        for leg in 0..N_LEGS {
            let [hip, thigh, shin] = [&poses[1 + 3 * leg], &poses[2 + 3 * leg], &poses[3 + 3 * leg]];
            c += hip.position * m_h;
            c += (thigh.position + thigh.rotation * Vector3::new(0.0, 0.0, -0.5 * self.geom.thigh)) * m_t;
            c += (shin.position + shin.rotation * Vector3::new(0.0, 0.0, -0.5 * self.geom.shin)) * m_s;
        }
        c / self.total_mass()
    }

    /// Sets the external force on the torso COM (S frame, N) from the next step on, until it is
    /// set again — a push ([`crate::disturbance`]); not part of [`Self::applied`].
    pub fn set_external_force(&mut self, f: &Vector3<f64>) {
        self.external = *f;
    }

    /// The external force on the torso COM (S frame, N).
    pub fn external_force(&self) -> Vector3<f64> {
        self.external
    }

    /// The last input actually applied (after clamping).
    pub fn applied(&self) -> &PlantInput {
        &self.applied
    }

    /// Simulation time (s).
    pub fn time(&self) -> f64 {
        self.time
    }

    /// Number of steps taken.
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// Physics step (s).
    pub fn dt(&self) -> f64 {
        self.config.dt
    }

    /// Slope angle θ (rad) of the plant frame: the (first) segment's.
    pub fn slope(&self) -> f64 {
        self.slope
    }

    /// The terrain.
    pub fn terrain(&self) -> &Terrain {
        &self.terrain
    }

    /// Gravity in S (m/s²).
    pub fn gravity_s(&self) -> Vector3<f64> {
        self.g_s
    }

    /// The configuration the plant was built from.
    pub fn config(&self) -> &PlantConfig {
        &self.config
    }

    /// The parameters the plant realises: the model's (`config.params()`) unless built
    /// [`Self::with_model`] with a model error, then the true masses and inertia.
    pub fn params(&self) -> &Params {
        &self.params
    }

    /// The leg geometry (thigh and shin lengths).
    pub fn geometry(&self) -> &KneeLeg {
        &self.geom
    }

    /// The robot's generalized velocity (Rapier multibody order: torso linear and angular velocity
    /// in S, then the joints in insertion order) — for diagnostics.
    pub fn generalized_velocity(&self) -> Vec<f64> {
        let h = self.legs[0].joints[0];
        self.world
            .multibody_joints
            .get(h)
            .map(|(mb, _)| mb.generalized_velocity().iter().copied().collect())
            .unwrap_or_default()
    }

    /// Read access to the Rapier world (for logging and tests).
    pub fn world(&self) -> &rp::PhysicsWorld {
        &self.world
    }
}

/// A reference that holds the plant standing on all four feet at leg posture `q_ref` (HROM
/// `(φ, γ, r)`) with thrust `thrust` (S, N): [`onboard::static_grf`] for the plant's true mass
/// and COM about the measured contact points — a test fixture that knows the truth; the onboard
/// controller's own standing reference uses its estimate.
pub fn standing_reference(
    plant: &Plant,
    q_ref: &Vector3<f64>,
    thrust: &Vector3<f64>,
) -> onboard::PlanReference {
    let feet = plant.measurement().feet.map(|f| f.contact_point);
    let grf = onboard::static_grf(
        plant.total_mass(),
        &plant.com(),
        &feet,
        [true; N_LEGS],
        &plant.gravity_s(),
        thrust,
    );
    let mut r = onboard::PlanReference::stand(q_ref, &grf);
    r.thrust = *thrust;
    r
}

/// One step of the onboard leg controller on the plant's *true* state `m` (the `truth` mode and
/// test fixtures): `ctrl.compute` on [`Measurement::leg_state`], its output written into `u` as
/// it is (S is the planning frame).
pub fn control_on_truth(
    ctrl: &onboard::LegController,
    m: &Measurement,
    g_s: &Vector3<f64>,
    reference: &onboard::PlanReference,
    u: &mut PlantInput,
) -> Result<(), onboard::OnboardError> {
    let mut out = onboard::LegOutput { torque: u.torque, thrust: u.thrust, ..Default::default() };
    ctrl.compute(&m.leg_state(), g_s, reference, &mut out)?;
    *u = PlantInput::from_output(&out);
    Ok(())
}
