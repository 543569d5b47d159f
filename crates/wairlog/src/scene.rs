//! The 3D scene: a caller-friendly [`SceneFrame`] (plain poses in the slope frame S) turned into
//! the SDK's protobuf `foxglove.SceneUpdate` (`/scene`, `/terrain`) and `foxglove.FrameTransforms`
//! (`/tf`).
//!
//! Frames: `world` (W, gravity-aligned, z up) → `slope` (S = W rotated about y by −θ) → `body`
//! (torso COM). Scene entities are drawn in `slope`; choose `world` as the display frame in
//! Foxglove to see the slope as a slope, and follow `body` to ride along with the robot.
//!
//! Entities (ids) on `/scene`: `link/<name>` (one primitive per link), `feet` (spheres), `grf`
//! (one arrow per stance foot), `thrust` (an arrow at the COM), `plan` (the planned COM path, a
//! line strip). On `/terrain`: `slope` (a thin box and a 0.5 m grid on z = 0, frame-locked,
//! lifetime 0 = until replaced). Arrow entities carry their scale in metadata key `m_per_n`;
//! `slope` carries `slope_deg`.

use foxglove::messages::{
    line_primitive, ArrowPrimitive, Color, CubePrimitive, CylinderPrimitive, FrameTransform, FrameTransforms,
    KeyValuePair, LinePrimitive, Point3, Pose as FxPose, Quaternion, SceneEntity, SceneUpdate,
    SpherePrimitive, Timestamp, Vector3,
};
use serde::{Deserialize, Serialize};

use crate::geometry::{norm, quat_x_to, slope_in_world, Pose, Vec3, QUAT_IDENTITY};

/// Frame id of the gravity-aligned world W.
pub const FRAME_WORLD: &str = "world";
/// Frame id of the slope frame S.
pub const FRAME_SLOPE: &str = "slope";
/// Frame id of the torso (body frame b, origin at the COM).
pub const FRAME_BODY: &str = "body";

/// Shape of a link's visual.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum LinkShape {
    /// A cuboid; `size` is its extent along the link's x, y, z (m).
    #[default]
    Box,
    /// A cylinder along the link's z; `size` = (diameter, diameter, length) (m).
    Cylinder,
    /// A sphere/ellipsoid; `size` = diameters (m).
    Sphere,
}

/// One link of the robot as drawn.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LinkVisual {
    /// Link name (e.g. `FR_thigh`), unique among the links; the entity id is `link/<name>`.
    pub name: String,
    /// Shape.
    pub shape: LinkShape,
    /// Pose of the shape's centre in S.
    pub pose: Pose,
    /// Size (m), see [`LinkShape`].
    pub size: Vec3,
    /// Colour RGBA in [0, 1].
    pub color: [f64; 4],
}

/// Everything drawn at one instant. Reuse one value across frames (clear and refill the vectors)
/// to avoid allocating on the caller's side.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct SceneFrame {
    /// Slope angle θ (rad).
    pub slope_rad: f64,
    /// Torso pose in S (origin at the COM).
    pub body: Pose,
    /// Links, poses in S.
    pub links: Vec<LinkVisual>,
    /// Foot centres, S (m).
    pub feet: [Vec3; 4],
    /// Stance flags; GRF arrows are drawn for stance feet only.
    pub contact: [bool; 4],
    /// Contact force on each foot, S (N).
    pub grf: [Vec3; 4],
    /// Friction-cone use per foot, colours the GRF arrow (green → orange at 0.8 → red at 1).
    pub cone_use: [Option<f64>; 4],
    /// Thrust on the torso, S (N), drawn from the COM.
    pub thrust: Vec3,
    /// Planned COM path, S (m).
    pub planned_path: Vec<Vec3>,
    /// Terrain profile: its vertices `(x, z)` in S (m), from the lead-in's start to the lead-out's
    /// end (extruded along y). Empty: the single slope z = 0.
    pub profile: Vec<[f64; 2]>,
}

/// How the scene is drawn. Defaults suit Husky (0.4 m long) on the default 2 m climb.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SceneStyle {
    /// Arrow length per newton for GRF and thrust (m/N). Default 0.01.
    pub m_per_n: f64,
    /// Foot sphere diameter (m). Default 0.04.
    pub foot_diameter: f64,
    /// Slope surface extent along S x (m), from `slope_x0`. Default 4 (the default 2 m climb
    /// with the robot's length and a margin on both ends).
    pub slope_length: f64,
    /// Slope surface start along S x (m). Default −0.5.
    pub slope_x0: f64,
    /// Slope surface width along S y (m), centred on y = 0. Default 2.
    pub slope_width: f64,
    /// Slope surface colour RGBA. Default grey.
    pub slope_color: [f64; 4],
}

impl Default for SceneStyle {
    fn default() -> Self {
        Self {
            m_per_n: 0.01,
            foot_diameter: 0.04,
            slope_length: 4.0,
            slope_x0: -0.5,
            slope_width: 2.0,
            slope_color: [0.55, 0.55, 0.5, 1.0],
        }
    }
}

const SLOPE_THICKNESS: f64 = 0.01;
const GRID_STEP: f64 = 0.5;

/// Sim time (ns) as a Foxglove timestamp (saturates at `u32::MAX` seconds, ~136 years).
pub fn timestamp(t_ns: u64) -> Timestamp {
    let sec = (t_ns / 1_000_000_000).min(u64::from(u32::MAX)) as u32;
    Timestamp::new(sec, (t_ns % 1_000_000_000) as u32)
}

fn v3(v: Vec3) -> Vector3 {
    Vector3 { x: v[0], y: v[1], z: v[2] }
}

fn p3(v: Vec3) -> Point3 {
    Point3 { x: v[0], y: v[1], z: v[2] }
}

fn color(c: [f64; 4]) -> Option<Color> {
    Some(Color { r: c[0], g: c[1], b: c[2], a: c[3] })
}

fn quat(q: [f64; 4]) -> Quaternion {
    Quaternion { x: q[0], y: q[1], z: q[2], w: q[3] }
}

fn pose(p: Pose) -> Option<FxPose> {
    Some(FxPose { position: Some(v3(p.position)), orientation: Some(quat(p.orientation)) })
}

fn kv(key: &str, value: String) -> KeyValuePair {
    KeyValuePair { key: key.to_owned(), value }
}

fn entity(t: Timestamp, id: String) -> SceneEntity {
    SceneEntity { timestamp: Some(t), frame_id: FRAME_SLOPE.to_owned(), id, ..SceneEntity::default() }
}

/// An arrow from `tail` along `v` (N) scaled by `m_per_n`; `None` if shorter than 1 mm.
fn arrow(tail: Vec3, v: Vec3, m_per_n: f64, c: [f64; 4]) -> Option<ArrowPrimitive> {
    let len = norm(v) * m_per_n;
    if !(len.is_finite() && len > 1e-3) {
        return None;
    }
    let head = (0.25 * len).min(0.04);
    Some(ArrowPrimitive {
        pose: pose(Pose { position: tail, orientation: quat_x_to(v) }),
        shaft_length: len - head,
        shaft_diameter: 0.008,
        head_length: head,
        head_diameter: 0.02,
        color: color(c),
    })
}

fn cone_color(cone_use: Option<f64>) -> [f64; 4] {
    match cone_use {
        Some(c) if c >= 1.0 => [0.9, 0.1, 0.1, 1.0],
        Some(c) if c >= 0.8 => [1.0, 0.6, 0.0, 1.0],
        Some(_) => [0.1, 0.8, 0.2, 1.0],
        None => [0.5, 0.7, 1.0, 1.0],
    }
}

/// The `/terrain` message: the static scene (slope surface and grid) for slope angle
/// `slope_rad`, frame-locked to `slope` so that it stays put whatever time a viewer is at. With a
/// `profile` (see [`SceneFrame::profile`]) one slab per segment and the profile's edges instead,
/// the vertices in the metadata `profile` (JSON `[[x, z], …]`).
pub fn terrain_update(t_ns: u64, slope_rad: f64, profile: &[[f64; 2]], s: &SceneStyle) -> SceneUpdate {
    let mut e = entity(timestamp(t_ns), "slope".to_owned());
    e.frame_locked = true;
    e.metadata.push(kv("slope_deg", format!("{}", slope_rad.to_degrees())));
    if profile.len() >= 2 {
        e.metadata.push(kv("profile", serde_json::to_string(profile).unwrap_or_default()));
        let hw = 0.5 * s.slope_width;
        let mut points = Vec::new();
        for w in profile.windows(2) {
            let (a, b) = (w[0], w[1]);
            let (dx, dz) = (b[0] - a[0], b[1] - a[1]);
            let len = dx.hypot(dz);
            if len <= 0.0 {
                continue;
            }
            let ang = dz.atan2(dx);
            // the slab under the segment: centred half a thickness below it, turned about y
            let (nx, nz) = (-dz / len, dx / len);
            let c = [
                0.5 * (a[0] + b[0]) - nx * 0.5 * SLOPE_THICKNESS,
                0.0,
                0.5 * (a[1] + b[1]) - nz * 0.5 * SLOPE_THICKNESS,
            ];
            let half = -0.5 * ang;
            e.cubes.push(CubePrimitive {
                pose: pose(Pose { position: c, orientation: [0.0, half.sin(), 0.0, half.cos()] }),
                size: Some(v3([len, s.slope_width, SLOPE_THICKNESS])),
                color: color(s.slope_color),
            });
            for y in [-hw, hw] {
                points.push(p3([a[0], y, a[1] + 1e-3]));
                points.push(p3([b[0], y, b[1] + 1e-3]));
            }
        }
        for v in profile {
            points.push(p3([v[0], -hw, v[1] + 1e-3]));
            points.push(p3([v[0], hw, v[1] + 1e-3]));
        }
        e.lines.push(grid_lines(points));
        return SceneUpdate { deletions: Vec::new(), entities: vec![e] };
    }
    e.cubes.push(CubePrimitive {
        pose: pose(Pose {
            position: [s.slope_x0 + 0.5 * s.slope_length, 0.0, -0.5 * SLOPE_THICKNESS],
            orientation: QUAT_IDENTITY,
        }),
        size: Some(v3([s.slope_length, s.slope_width, SLOPE_THICKNESS])),
        color: color(s.slope_color),
    });
    let mut points = Vec::new();
    let (x0, x1, hw) = (s.slope_x0, s.slope_x0 + s.slope_length, 0.5 * s.slope_width);
    let z = 1e-3;
    let nx = (s.slope_length / GRID_STEP).floor() as usize;
    for i in 0..=nx {
        let x = x0 + i as f64 * GRID_STEP;
        points.push(p3([x, -hw, z]));
        points.push(p3([x, hw, z]));
    }
    let ny = (s.slope_width / GRID_STEP).floor() as usize;
    for j in 0..=ny {
        let y = -hw + j as f64 * GRID_STEP;
        points.push(p3([x0, y, z]));
        points.push(p3([x1, y, z]));
    }
    e.lines.push(grid_lines(points));
    SceneUpdate { deletions: Vec::new(), entities: vec![e] }
}

/// The static scene's grid lines (or the terrain's edges): thin grey line pairs in the world
/// frame.
fn grid_lines(points: Vec<Point3>) -> LinePrimitive {
    LinePrimitive {
        r#type: line_primitive::Type::LineList as i32,
        pose: pose(Pose::IDENTITY),
        thickness: 0.005,
        scale_invariant: false,
        points,
        color: color([0.3, 0.3, 0.3, 1.0]),
        colors: Vec::new(),
        indices: Vec::new(),
    }
}

/// The `/scene` message for one frame (everything that moves).
pub fn scene_update(t_ns: u64, f: &SceneFrame, s: &SceneStyle) -> SceneUpdate {
    let t = timestamp(t_ns);
    let mut entities = Vec::with_capacity(f.links.len() + 4);
    for l in &f.links {
        let mut e = entity(t, format!("link/{}", l.name));
        let (pose, size, color) = (pose(l.pose), Some(v3(l.size)), color(l.color));
        match l.shape {
            LinkShape::Box => e.cubes.push(CubePrimitive { pose, size, color }),
            LinkShape::Sphere => e.spheres.push(SpherePrimitive { pose, size, color }),
            LinkShape::Cylinder => {
                e.cylinders.push(CylinderPrimitive { pose, size, bottom_scale: 1.0, top_scale: 1.0, color })
            }
        }
        entities.push(e);
    }
    let mut feet = entity(t, "feet".to_owned());
    for (i, p) in f.feet.iter().enumerate() {
        let c = if f.contact[i] { [0.1, 0.1, 0.1, 1.0] } else { [0.6, 0.6, 0.6, 1.0] };
        feet.spheres.push(SpherePrimitive {
            pose: pose(Pose { position: *p, orientation: QUAT_IDENTITY }),
            size: Some(v3([s.foot_diameter; 3])),
            color: color(c),
        });
    }
    entities.push(feet);
    let mut grf = entity(t, "grf".to_owned());
    grf.metadata.push(kv("m_per_n", format!("{}", s.m_per_n)));
    for i in 0..4 {
        if f.contact[i] {
            grf.arrows.extend(arrow(f.feet[i], f.grf[i], s.m_per_n, cone_color(f.cone_use[i])));
        }
    }
    entities.push(grf);
    let mut thrust = entity(t, "thrust".to_owned());
    thrust.metadata.push(kv("m_per_n", format!("{}", s.m_per_n)));
    thrust.arrows.extend(arrow(f.body.position, f.thrust, s.m_per_n, [0.2, 0.4, 1.0, 1.0]));
    entities.push(thrust);
    let mut plan = entity(t, "plan".to_owned());
    if f.planned_path.len() >= 2 {
        plan.lines.push(LinePrimitive {
            r#type: line_primitive::Type::LineStrip as i32,
            pose: pose(Pose::IDENTITY),
            thickness: 0.01,
            scale_invariant: false,
            points: f.planned_path.iter().map(|p| p3(*p)).collect(),
            color: color([1.0, 0.8, 0.0, 1.0]),
            colors: Vec::new(),
            indices: Vec::new(),
        });
    }
    entities.push(plan);
    SceneUpdate { deletions: Vec::new(), entities }
}

fn transform(t: Timestamp, parent: &str, child: &str, p: Pose) -> FrameTransform {
    FrameTransform {
        timestamp: Some(t),
        parent_frame_id: parent.to_owned(),
        child_frame_id: child.to_owned(),
        translation: Some(v3(p.position)),
        rotation: Some(quat(p.orientation)),
    }
}

/// The `/tf` message for one frame: world → slope, slope → body.
pub fn frame_transforms(t_ns: u64, f: &SceneFrame) -> FrameTransforms {
    let t = timestamp(t_ns);
    FrameTransforms {
        transforms: vec![
            transform(
                t,
                FRAME_WORLD,
                FRAME_SLOPE,
                Pose { position: [0.0; 3], orientation: slope_in_world(f.slope_rad) },
            ),
            transform(t, FRAME_SLOPE, FRAME_BODY, f.body),
        ],
    }
}
