//! The slope: the plane z = 0 of the slope frame S as the top face of a large fixed cuboid, with
//! gravity tilted instead of the ground, `g_S(θ) = g (−sin θ, 0, −cos θ)` (DESIGN §2).
//!
//! Rapier's world frame *is* S. Friction: every collider that can touch the slope carries the same
//! coefficient μ with [`rp::CoefficientCombineRule::Min`], so the configured μ is the one in effect
//! (Rapier picks the highest-priority rule of the pair; `Min` of equal values is that value).
//! A terrain segment with its own μ (a friction patch) carries it on its collider and the robot's
//! colliders carry the largest μ of the ground, so `Min` gives each segment's μ.
use crate::config::PlantConfig;
use nalgebra::Vector3;
use rapier3d_f64::prelude as rp;

/// Collision group of the slope.
pub const GROUP_GROUND: rp::Group = rp::Group::GROUP_1;
/// Collision group of everything standing on the slope (robot feet, torso, test boxes).
pub const GROUP_ROBOT: rp::Group = rp::Group::GROUP_2;

/// Half thickness of the ground cuboid (m); its top face is z = 0.
pub const GROUND_HALF_THICKNESS: f64 = 1.0;
/// Half extent of the ground along x and y of S (m).
pub const GROUND_HALF_EXTENT: f64 = 500.0;

/// Interaction groups of colliders standing on the slope: they touch the ground only, never each
/// other (no self-collision between robot links).
pub fn robot_groups() -> rp::InteractionGroups {
    rp::InteractionGroups::new(GROUP_ROBOT, GROUP_GROUND, rp::InteractionTestMode::And)
}

/// Gravity in S (m/s²): `g (−sin θ, 0, −cos θ)`.
pub fn gravity_s(g: f64, slope_rad: f64) -> Vector3<f64> {
    hrom::gravity_in_slope_frame(g, slope_rad)
}

/// Converts a nalgebra vector into Rapier's vector type.
#[inline]
pub fn to_rp(v: &Vector3<f64>) -> rp::Vector {
    rp::Vector::new(v.x, v.y, v.z)
}

/// Converts a Rapier vector into nalgebra.
#[inline]
pub fn to_na(v: rp::Vector) -> Vector3<f64> {
    Vector3::new(v.x, v.y, v.z)
}

/// A Rapier world with the slope of `cfg` (ground collider, tilted gravity, integration parameters
/// of the plant). Returns the world and the ground colliders' handles (one per terrain segment;
/// each carries its segment's own μ if it has one, else `cfg.mu`).
///
/// Integration parameters: `dt = cfg.dt`, `num_solver_iterations = cfg.solver_iterations`,
/// contact softness from `cfg.contact_frequency` and `cfg.contact_damping_ratio`, per-point
/// Coulomb friction, no contact clustering and no contact recycling (so every step's
/// contact points and impulses are fresh and per foot).
pub fn new_world(
    cfg: &PlantConfig,
    terrain: &crate::terrain::Terrain,
) -> (rp::PhysicsWorld, Vec<rp::ColliderHandle>) {
    let mut world = rp::PhysicsWorld::new();
    world.gravity = to_rp(&gravity_s(cfg.gravity, cfg.slope_rad()));
    let ip = &mut world.integration_parameters;
    ip.dt = cfg.dt;
    ip.num_solver_iterations = cfg.solver_iterations;
    ip.friction_model = rp::FrictionModel::Coulomb;
    ip.contact_clustering = false;
    ip.contact_recycling = false;
    ip.static_contact_softness = rp::SpringCoefficients {
        natural_frequency: cfg.contact_frequency,
        damping_ratio: cfg.contact_damping_ratio,
    };
    ip.contact_softness = ip.static_contact_softness;
    let ground = world.insert_body(rp::RigidBodyBuilder::fixed());
    let material = |b: rp::ColliderBuilder, mu: f64| {
        b.friction(mu)
            .friction_combine_rule(rp::CoefficientCombineRule::Min)
            .restitution(0.0)
            .restitution_combine_rule(rp::CoefficientCombineRule::Min)
            .collision_groups(rp::InteractionGroups::new(
                GROUP_GROUND,
                rp::Group::ALL,
                rp::InteractionTestMode::And,
            ))
    };
    let mut handles = Vec::new();
    if terrain.is_single() {
        let collider =
            rp::ColliderBuilder::cuboid(GROUND_HALF_EXTENT, GROUND_HALF_EXTENT, GROUND_HALF_THICKNESS)
                .translation(rp::Vector::new(0.0, 0.0, -GROUND_HALF_THICKNESS));
        handles.push(world.insert_collider(material(collider, cfg.mu), Some(ground)));
    } else {
        for (prism, facet) in terrain.prisms().iter().zip(terrain.facets()) {
            let pts: Vec<rp::Vector> = prism.iter().map(to_rp).collect();
            // eight corners of a non-degenerate prism always have a hull
            if let Some(b) = rp::ColliderBuilder::convex_hull(&pts) {
                let mu = facet.mu.unwrap_or(cfg.mu);
                handles.push(world.insert_collider(material(b, mu), Some(ground)));
            }
        }
    }
    (world, handles)
}

/// A collider builder with the slope's contact material (friction μ with the `Min` rule, no
/// restitution, no mass: bodies get their mass from explicit mass properties) and robot groups.
pub fn contact_material(builder: rp::ColliderBuilder, mu: f64) -> rp::ColliderBuilder {
    builder
        .friction(mu)
        .friction_combine_rule(rp::CoefficientCombineRule::Min)
        .restitution(0.0)
        .restitution_combine_rule(rp::CoefficientCombineRule::Min)
        .density(0.0)
        .collision_groups(robot_groups())
}

/// Force (N, S frame) that the `ground` colliders applied on `other` during the last step, read from the solver's
/// contact impulses (normal and both friction directions, summed over the pair's contact points)
/// divided by `dt`. Returns the force and whether any point carried a positive normal impulse.
///
/// Rapier solves each contact along `n₁ = −manifold.normal` (force on collider 1) and the tangent
/// basis `t₁ = n₁.orthonormal_vector()`, `t₂ = n₁ × t₁`, a deterministic function of the normal;
/// the impulses stored on the manifold points are in that basis and summed over the substeps.
pub fn contact_force(
    world: &rp::PhysicsWorld,
    ground: &[rp::ColliderHandle],
    other: rp::ColliderHandle,
    dt: f64,
) -> (Vector3<f64>, bool) {
    let (mut f, mut touching) = (Vector3::zeros(), false);
    for (i, &g) in ground.iter().enumerate() {
        let (fi, ti) = pair_force(world, g, other, dt);
        // one ground collider (a single slope): its force as it is, bit for bit
        f = if i == 0 { fi } else { f + fi };
        touching |= ti;
    }
    (f, touching)
}

/// [`contact_force`] of one ground collider.
fn pair_force(
    world: &rp::PhysicsWorld,
    ground: rp::ColliderHandle,
    other: rp::ColliderHandle,
    dt: f64,
) -> (Vector3<f64>, bool) {
    use rapier3d_f64::utils::OrthonormalBasis;
    let Some(pair) = world.narrow_phase.contact_pair(ground, other) else {
        return (Vector3::zeros(), false);
    };
    let mut impulse_on_1 = rp::Vector::ZERO;
    let mut touching = false;
    for m in pair.solver_manifolds() {
        let n1 = -m.data.normal;
        let t1 = n1.orthonormal_vector();
        let t2 = n1.cross(t1);
        for p in &m.points {
            let d = &p.data;
            if d.impulse > 0.0 {
                touching = true;
            }
            impulse_on_1 += n1 * d.impulse + t1 * d.tangent_impulse.x + t2 * d.tangent_impulse.y;
        }
    }
    let sign = if pair.collider1 == other { 1.0 } else { -1.0 };
    (to_na(impulse_on_1) * (sign / dt), touching)
}
