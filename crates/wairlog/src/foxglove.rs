//! Foxglove's published message types in their JSON encoding (field names as in
//! `foxglove-sdk/schemas/jsonschema`), as far as wair uses them. The schema text registered in the
//! MCAP file is in `schemas/*.json` (inlined, trimmed to these fields).

use serde::{Deserialize, Serialize};

use crate::geometry::{Pose as PlainPose, Vec3};

/// Foxglove `time`/`duration` in JSON: whole seconds and nanoseconds.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Time {
    /// Whole seconds.
    pub sec: u32,
    /// Nanoseconds, `0..=999_999_999`.
    pub nsec: u32,
}

impl Time {
    /// From nanoseconds of sim time (saturates at `u32::MAX` seconds, ~136 years).
    pub fn from_ns(ns: u64) -> Self {
        let sec = (ns / 1_000_000_000).min(u64::from(u32::MAX)) as u32;
        Self { sec, nsec: (ns % 1_000_000_000) as u32 }
    }
}

/// `foxglove.Vector3` (also used for `foxglove.Point3`, which has the same fields).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Vector3 {
    /// x component.
    pub x: f64,
    /// y component.
    pub y: f64,
    /// z component.
    pub z: f64,
}

impl From<Vec3> for Vector3 {
    fn from(v: Vec3) -> Self {
        Self { x: v[0], y: v[1], z: v[2] }
    }
}

impl From<Vector3> for Vec3 {
    fn from(v: Vector3) -> Self {
        [v.x, v.y, v.z]
    }
}

/// `foxglove.Quaternion`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Quaternion {
    /// x.
    pub x: f64,
    /// y.
    pub y: f64,
    /// z.
    pub z: f64,
    /// w (scalar part).
    pub w: f64,
}

/// `foxglove.Pose`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Pose {
    /// Position.
    pub position: Vector3,
    /// Orientation.
    pub orientation: Quaternion,
}

impl From<PlainPose> for Pose {
    fn from(p: PlainPose) -> Self {
        let [x, y, z, w] = p.orientation;
        Self { position: p.position.into(), orientation: Quaternion { x, y, z, w } }
    }
}

impl From<Pose> for PlainPose {
    fn from(p: Pose) -> Self {
        let q = p.orientation;
        PlainPose { position: p.position.into(), orientation: [q.x, q.y, q.z, q.w] }
    }
}

/// `foxglove.Color`, components in [0, 1].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Color {
    /// Red.
    pub r: f64,
    /// Green.
    pub g: f64,
    /// Blue.
    pub b: f64,
    /// Alpha (1 = opaque).
    pub a: f64,
}

impl From<[f64; 4]> for Color {
    fn from(c: [f64; 4]) -> Self {
        Self { r: c[0], g: c[1], b: c[2], a: c[3] }
    }
}

/// `foxglove.KeyValuePair`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct KeyValuePair {
    /// Key.
    pub key: String,
    /// Value.
    pub value: String,
}

/// `foxglove.ArrowPrimitive`: tail at `pose.position`, pointing along the pose's +x.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ArrowPrimitive {
    /// Tail position and direction.
    pub pose: Pose,
    /// Shaft length (m).
    pub shaft_length: f64,
    /// Shaft diameter (m).
    pub shaft_diameter: f64,
    /// Head length (m).
    pub head_length: f64,
    /// Head diameter (m).
    pub head_diameter: f64,
    /// Colour.
    pub color: Color,
}

/// `foxglove.CubePrimitive` (also the shape of `foxglove.SpherePrimitive`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CubePrimitive {
    /// Centre and orientation.
    pub pose: Pose,
    /// Size along each axis (m); for a sphere, the diameters.
    pub size: Vector3,
    /// Colour.
    pub color: Color,
}

/// `foxglove.SpherePrimitive`.
pub type SpherePrimitive = CubePrimitive;

/// `foxglove.CylinderPrimitive`: axis along the pose's z.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CylinderPrimitive {
    /// Centre and orientation.
    pub pose: Pose,
    /// Bounding box size (m): diameters in x, y and length in z.
    pub size: Vector3,
    /// Bottom radius scale in [0, 1].
    pub bottom_scale: f64,
    /// Top radius scale in [0, 1].
    pub top_scale: f64,
    /// Colour.
    pub color: Color,
}

/// `foxglove.LinePrimitive`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LinePrimitive {
    /// 0 LINE_STRIP, 1 LINE_LOOP, 2 LINE_LIST.
    #[serde(rename = "type")]
    pub kind: u8,
    /// Origin of the points.
    pub pose: Pose,
    /// Thickness (m, or pixels if `scale_invariant`).
    pub thickness: f64,
    /// Thickness in screen pixels.
    pub scale_invariant: bool,
    /// Points.
    pub points: Vec<Vector3>,
    /// Colour of the whole line.
    pub color: Color,
    /// Per-point colours (empty: use `color`).
    pub colors: Vec<Color>,
    /// Indices into `points` (empty: all in order).
    pub indices: Vec<u32>,
}

impl LinePrimitive {
    /// `type` value of a line strip.
    pub const LINE_STRIP: u8 = 0;
    /// `type` value of a list of segments (pairs of points).
    pub const LINE_LIST: u8 = 2;
}

/// `foxglove.TriangleListPrimitive`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TriangleListPrimitive {
    /// Origin of the points.
    pub pose: Pose,
    /// Vertices, taken in triples.
    pub points: Vec<Vector3>,
    /// Colour of the whole shape.
    pub color: Color,
    /// Per-vertex colours (empty: use `color`).
    pub colors: Vec<Color>,
    /// Indices into `points` (empty: all in order).
    pub indices: Vec<u32>,
}

/// `foxglove.SceneEntity`: primitives sharing one frame; replaces the entity with the same `id`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct SceneEntity {
    /// Timestamp.
    pub timestamp: Time,
    /// Frame of reference.
    pub frame_id: String,
    /// Identifier.
    pub id: String,
    /// Lifetime; zero keeps the entity until replaced.
    pub lifetime: Time,
    /// Follow `frame_id` as it moves.
    pub frame_locked: bool,
    /// Metadata.
    pub metadata: Vec<KeyValuePair>,
    /// Arrows.
    pub arrows: Vec<ArrowPrimitive>,
    /// Cuboids.
    pub cubes: Vec<CubePrimitive>,
    /// Spheres.
    pub spheres: Vec<SpherePrimitive>,
    /// Cylinders.
    pub cylinders: Vec<CylinderPrimitive>,
    /// Lines.
    pub lines: Vec<LinePrimitive>,
    /// Triangle lists.
    pub triangles: Vec<TriangleListPrimitive>,
    /// Texts (unused by wair, present for schema completeness).
    #[serde(default)]
    pub texts: Vec<serde_json::Value>,
}

impl SceneEntity {
    /// The metadata value for `key`, if any.
    pub fn meta(&self, key: &str) -> Option<&str> {
        self.metadata.iter().find(|kv| kv.key == key).map(|kv| kv.value.as_str())
    }
}

/// `foxglove.SceneEntityDeletion`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SceneEntityDeletion {
    /// Only entities earlier than this are deleted.
    pub timestamp: Time,
    /// 0 MATCHING_ID, 1 ALL.
    #[serde(rename = "type")]
    pub kind: u8,
    /// Entity id for MATCHING_ID.
    pub id: String,
}

/// `foxglove.SceneUpdate`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct SceneUpdate {
    /// Entities to delete.
    pub deletions: Vec<SceneEntityDeletion>,
    /// Entities to add or replace.
    pub entities: Vec<SceneEntity>,
}

/// `foxglove.FrameTransform`: pose of `child_frame_id` in `parent_frame_id`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FrameTransform {
    /// Timestamp.
    pub timestamp: Time,
    /// Parent frame.
    pub parent_frame_id: String,
    /// Child frame.
    pub child_frame_id: String,
    /// Child origin in the parent (m).
    pub translation: Vector3,
    /// Child orientation in the parent.
    pub rotation: Quaternion,
}

/// `foxglove.FrameTransforms`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct FrameTransforms {
    /// Transforms.
    pub transforms: Vec<FrameTransform>,
}
