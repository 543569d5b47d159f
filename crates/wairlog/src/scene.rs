//! The 3D scene: a caller-friendly [`SceneFrame`] (plain poses in the slope frame S) turned into
//! `foxglove.SceneUpdate` (`/scene`) and `foxglove.FrameTransforms` (`/tf`).
//!
//! Frames: `world` (W, gravity-aligned, z up) → `slope` (S = W rotated about y by −θ) → `body`
//! (torso COM) → one frame per link (named as the link). Scene entities are drawn in `slope`; choose
//! `world` as the display frame in Foxglove to see the slope as a slope.
//!
//! Entities (ids): `slope` (a thin box and a 0.5 m grid on z = 0), `link/<name>` (one primitive per
//! link), `feet` (spheres), `grf` (one arrow per stance foot), `thrust` (an arrow at the COM),
//! `plan` (the planned COM path, a line strip). Arrow entities carry their scale in metadata key
//! `m_per_n`; `slope` carries `slope_deg`.

use serde::{Deserialize, Serialize};

use crate::foxglove::{
    ArrowPrimitive, Color, CubePrimitive, CylinderPrimitive, FrameTransform, FrameTransforms, KeyValuePair,
    LinePrimitive, Pose as FxPose, SceneEntity, SceneUpdate, Time, Vector3,
};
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
    /// Link name, also its tf frame id (e.g. `FR_thigh`); must differ from `world`, `slope`,
    /// `body` and the other links.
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
}

/// How the scene is drawn. Defaults suit Husky (0.4 m long) on a few metres of slope.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SceneStyle {
    /// Arrow length per newton for GRF and thrust (m/N). Default 0.01.
    pub m_per_n: f64,
    /// Foot sphere diameter (m). Default 0.04.
    pub foot_diameter: f64,
    /// Slope surface extent along S x (m), from `slope_x0`. Default 8.
    pub slope_length: f64,
    /// Slope surface start along S x (m). Default −1.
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
            slope_length: 8.0,
            slope_x0: -1.0,
            slope_width: 2.0,
            slope_color: [0.55, 0.55, 0.5, 1.0],
        }
    }
}

const SLOPE_THICKNESS: f64 = 0.01;
const GRID_STEP: f64 = 0.5;

fn kv(key: &str, value: String) -> KeyValuePair {
    KeyValuePair { key: key.to_owned(), value }
}

fn entity(t: Time, id: String) -> SceneEntity {
    SceneEntity { timestamp: t, frame_id: FRAME_SLOPE.to_owned(), id, ..SceneEntity::default() }
}

/// An arrow from `tail` along `v` (N) scaled by `m_per_n`; `None` if shorter than 1 mm.
fn arrow(tail: Vec3, v: Vec3, m_per_n: f64, color: [f64; 4]) -> Option<ArrowPrimitive> {
    let len = norm(v) * m_per_n;
    if !(len.is_finite() && len > 1e-3) {
        return None;
    }
    let head = (0.25 * len).min(0.04);
    Some(ArrowPrimitive {
        pose: Pose { position: tail, orientation: quat_x_to(v) }.into(),
        shaft_length: len - head,
        shaft_diameter: 0.008,
        head_length: head,
        head_diameter: 0.02,
        color: color.into(),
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

fn slope_entity(t: Time, f: &SceneFrame, s: &SceneStyle) -> SceneEntity {
    let mut e = entity(t, "slope".to_owned());
    e.metadata.push(kv("slope_deg", format!("{}", f.slope_rad.to_degrees())));
    e.cubes.push(CubePrimitive {
        pose: Pose {
            position: [s.slope_x0 + 0.5 * s.slope_length, 0.0, -0.5 * SLOPE_THICKNESS],
            orientation: QUAT_IDENTITY,
        }
        .into(),
        size: [s.slope_length, s.slope_width, SLOPE_THICKNESS].into(),
        color: s.slope_color.into(),
    });
    let mut points = Vec::new();
    let (x0, x1, hw) = (s.slope_x0, s.slope_x0 + s.slope_length, 0.5 * s.slope_width);
    let z = 1e-3;
    let nx = (s.slope_length / GRID_STEP).floor() as usize;
    for i in 0..=nx {
        let x = x0 + i as f64 * GRID_STEP;
        points.push(Vector3::from([x, -hw, z]));
        points.push(Vector3::from([x, hw, z]));
    }
    let ny = (s.slope_width / GRID_STEP).floor() as usize;
    for j in 0..=ny {
        let y = -hw + j as f64 * GRID_STEP;
        points.push(Vector3::from([x0, y, z]));
        points.push(Vector3::from([x1, y, z]));
    }
    e.lines.push(LinePrimitive {
        kind: LinePrimitive::LINE_LIST,
        pose: Pose::IDENTITY.into(),
        thickness: 0.005,
        scale_invariant: false,
        points,
        color: [0.3, 0.3, 0.3, 1.0].into(),
        colors: Vec::new(),
        indices: Vec::new(),
    });
    e
}

/// The `/scene` message for one frame.
pub fn scene_update(t_ns: u64, f: &SceneFrame, s: &SceneStyle) -> SceneUpdate {
    let t = Time::from_ns(t_ns);
    let mut entities = Vec::with_capacity(f.links.len() + 5);
    entities.push(slope_entity(t, f, s));
    for l in &f.links {
        let mut e = entity(t, format!("link/{}", l.name));
        let pose: FxPose = l.pose.into();
        let size: Vector3 = l.size.into();
        let color: Color = l.color.into();
        match l.shape {
            LinkShape::Box => e.cubes.push(CubePrimitive { pose, size, color }),
            LinkShape::Sphere => e.spheres.push(CubePrimitive { pose, size, color }),
            LinkShape::Cylinder => {
                e.cylinders.push(CylinderPrimitive { pose, size, bottom_scale: 1.0, top_scale: 1.0, color })
            }
        }
        entities.push(e);
    }
    let mut feet = entity(t, "feet".to_owned());
    for (i, p) in f.feet.iter().enumerate() {
        let color = if f.contact[i] { [0.1, 0.1, 0.1, 1.0] } else { [0.6, 0.6, 0.6, 1.0] };
        feet.spheres.push(CubePrimitive {
            pose: Pose { position: *p, orientation: QUAT_IDENTITY }.into(),
            size: [s.foot_diameter; 3].into(),
            color: color.into(),
        });
    }
    entities.push(feet);
    let mut grf = entity(t, "grf".to_owned());
    grf.metadata.push(kv("m_per_n", format!("{}", s.m_per_n)));
    for i in 0..4 {
        if f.contact[i] {
            let c = cone_color(f.cone_use[i]);
            grf.arrows.extend(arrow(f.feet[i], f.grf[i], s.m_per_n, c));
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
            kind: LinePrimitive::LINE_STRIP,
            pose: Pose::IDENTITY.into(),
            thickness: 0.01,
            scale_invariant: false,
            points: f.planned_path.iter().map(|p| Vector3::from(*p)).collect(),
            color: [1.0, 0.8, 0.0, 1.0].into(),
            colors: Vec::new(),
            indices: Vec::new(),
        });
    }
    entities.push(plan);
    SceneUpdate { deletions: Vec::new(), entities }
}

fn transform(t: Time, parent: &str, child: &str, p: Pose) -> FrameTransform {
    let fx: FxPose = p.into();
    FrameTransform {
        timestamp: t,
        parent_frame_id: parent.to_owned(),
        child_frame_id: child.to_owned(),
        translation: fx.position,
        rotation: fx.orientation,
    }
}

/// The `/tf` message for one frame: world → slope, slope → body, body → each link.
pub fn frame_transforms(t_ns: u64, f: &SceneFrame) -> FrameTransforms {
    let t = Time::from_ns(t_ns);
    let mut transforms = Vec::with_capacity(2 + f.links.len());
    transforms.push(transform(
        t,
        FRAME_WORLD,
        FRAME_SLOPE,
        Pose { position: [0.0; 3], orientation: slope_in_world(f.slope_rad) },
    ));
    transforms.push(transform(t, FRAME_SLOPE, FRAME_BODY, f.body));
    for l in &f.links {
        transforms.push(transform(t, FRAME_BODY, &l.name, f.body.relative(&l.pose)));
    }
    FrameTransforms { transforms }
}
