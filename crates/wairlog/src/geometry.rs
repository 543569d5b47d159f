//! Plain-array geometry used at the log's boundary: vectors `[x, y, z]`, unit quaternions
//! `[x, y, z, w]` (Foxglove's order) and poses. Kept free of the sim crate so that any producer can
//! log; with the `nalgebra` feature, [`Pose`] converts from `nalgebra::Isometry3<f64>`.

/// A 3-vector `[x, y, z]` (m, N or m/s, as the field says).
pub type Vec3 = [f64; 3];

/// A unit quaternion `[x, y, z, w]` (Foxglove's and nalgebra's storage order).
pub type Quat = [f64; 4];

/// The identity rotation.
pub const QUAT_IDENTITY: Quat = [0.0, 0.0, 0.0, 1.0];

/// A rigid pose: `position` of the frame's origin and its `orientation` in the parent frame.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Pose {
    /// Origin in the parent frame (m).
    pub position: Vec3,
    /// Orientation in the parent frame, unit quaternion `[x, y, z, w]`.
    pub orientation: Quat,
}

impl Default for Pose {
    fn default() -> Self {
        Self::IDENTITY
    }
}

impl Pose {
    /// The identity pose.
    pub const IDENTITY: Pose = Pose { position: [0.0; 3], orientation: QUAT_IDENTITY };

    /// A pose from a position and a rotation matrix `R` (rows first), e.g. the body's `R` mapping
    /// body vectors into S.
    pub fn from_position_matrix(position: Vec3, r: &[[f64; 3]; 3]) -> Self {
        Self { position, orientation: quat_from_matrix(r) }
    }

    /// `self⁻¹ · other`: the pose of `other` seen from `self` (both in the same parent frame).
    pub fn relative(&self, other: &Pose) -> Pose {
        let qi = quat_conj(self.orientation);
        let d = sub(other.position, self.position);
        Pose { position: quat_rotate(qi, d), orientation: quat_normalize(quat_mul(qi, other.orientation)) }
    }
}

/// `a − b`.
pub fn sub(a: Vec3, b: Vec3) -> Vec3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

/// Euclidean norm.
pub fn norm(a: Vec3) -> f64 {
    (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt()
}

/// Hamilton product `a ⊗ b` (apply `b` first, then `a`).
pub fn quat_mul(a: Quat, b: Quat) -> Quat {
    let [ax, ay, az, aw] = a;
    let [bx, by, bz, bw] = b;
    [
        aw * bx + ax * bw + ay * bz - az * by,
        aw * by - ax * bz + ay * bw + az * bx,
        aw * bz + ax * by - ay * bx + az * bw,
        aw * bw - ax * bx - ay * by - az * bz,
    ]
}

/// Conjugate (the inverse of a unit quaternion).
pub fn quat_conj(q: Quat) -> Quat {
    [-q[0], -q[1], -q[2], q[3]]
}

/// `q / ‖q‖`; the identity for a zero or non-finite quaternion.
pub fn quat_normalize(q: Quat) -> Quat {
    let n = (q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]).sqrt();
    if n.is_finite() && n > 0.0 {
        [q[0] / n, q[1] / n, q[2] / n, q[3] / n]
    } else {
        QUAT_IDENTITY
    }
}

/// Rotates `v` by the unit quaternion `q`.
pub fn quat_rotate(q: Quat, v: Vec3) -> Vec3 {
    let p = quat_mul(quat_mul(q, [v[0], v[1], v[2], 0.0]), quat_conj(q));
    [p[0], p[1], p[2]]
}

/// Rotation by `angle` (rad) about the unit `axis`.
pub fn quat_from_axis_angle(axis: Vec3, angle: f64) -> Quat {
    let (s, c) = (0.5 * angle).sin_cos();
    [axis[0] * s, axis[1] * s, axis[2] * s, c]
}

/// Unit quaternion of a rotation matrix (rows first); Shepperd's method, stable for all angles.
pub fn quat_from_matrix(r: &[[f64; 3]; 3]) -> Quat {
    let tr = r[0][0] + r[1][1] + r[2][2];
    let q = if tr > 0.0 {
        let s = 2.0 * (tr + 1.0).sqrt();
        [(r[2][1] - r[1][2]) / s, (r[0][2] - r[2][0]) / s, (r[1][0] - r[0][1]) / s, 0.25 * s]
    } else if r[0][0] > r[1][1] && r[0][0] > r[2][2] {
        let s = 2.0 * (1.0 + r[0][0] - r[1][1] - r[2][2]).sqrt();
        [0.25 * s, (r[0][1] + r[1][0]) / s, (r[0][2] + r[2][0]) / s, (r[2][1] - r[1][2]) / s]
    } else if r[1][1] > r[2][2] {
        let s = 2.0 * (1.0 + r[1][1] - r[0][0] - r[2][2]).sqrt();
        [(r[0][1] + r[1][0]) / s, 0.25 * s, (r[1][2] + r[2][1]) / s, (r[0][2] - r[2][0]) / s]
    } else {
        let s = 2.0 * (1.0 + r[2][2] - r[0][0] - r[1][1]).sqrt();
        [(r[0][2] + r[2][0]) / s, (r[1][2] + r[2][1]) / s, 0.25 * s, (r[1][0] - r[0][1]) / s]
    };
    quat_normalize(q)
}

/// The shortest rotation taking +x onto the direction of `v` (identity for a zero vector). This is
/// the orientation of a Foxglove arrow pointing along `v`.
pub fn quat_x_to(v: Vec3) -> Quat {
    let n = norm(v);
    if !(n.is_finite() && n > 0.0) {
        return QUAT_IDENTITY;
    }
    let d = [v[0] / n, v[1] / n, v[2] / n];
    // x × d = (0, −d_z, d_y); cos = d_x.
    if d[0] < -1.0 + 1e-12 {
        return [0.0, 0.0, 1.0, 0.0]; // half turn about z
    }
    quat_normalize([0.0, -d[2], d[1], 1.0 + d[0]])
}

/// World frame W from slope frame S: S is W rotated about y by −θ (DESIGN §2), so the slope's x
/// axis points up the hill in W. Returns the orientation of S in W.
pub fn slope_in_world(slope_rad: f64) -> Quat {
    quat_from_axis_angle([0.0, 1.0, 0.0], -slope_rad)
}

#[cfg(feature = "nalgebra")]
mod nalgebra_conv {
    use super::Pose;
    use nalgebra::{Isometry3, UnitQuaternion};

    impl From<&Isometry3<f64>> for Pose {
        fn from(iso: &Isometry3<f64>) -> Self {
            let t = iso.translation.vector;
            let q = iso.rotation.quaternion();
            Pose { position: [t.x, t.y, t.z], orientation: [q.i, q.j, q.k, q.w] }
        }
    }

    impl From<Isometry3<f64>> for Pose {
        fn from(iso: Isometry3<f64>) -> Self {
            Pose::from(&iso)
        }
    }

    impl From<Pose> for Isometry3<f64> {
        fn from(p: Pose) -> Self {
            let [x, y, z, w] = p.orientation;
            Isometry3::from_parts(
                p.position.into(),
                UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(w, x, y, z)),
            )
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: Vec3, b: Vec3) -> bool {
        (0..3).all(|i| (a[i] - b[i]).abs() < 1e-12)
    }

    #[test]
    fn slope_x_axis_points_up_the_hill_in_world() {
        let th = 30f64.to_radians();
        let q = slope_in_world(th);
        assert!(close(quat_rotate(q, [1.0, 0.0, 0.0]), [th.cos(), 0.0, th.sin()]));
        // Gravity in W, seen in S, is DESIGN's g_S(θ).
        let g_s = quat_rotate(quat_conj(q), [0.0, 0.0, -9.81]);
        assert!(close(g_s, [-9.81 * th.sin(), 0.0, -9.81 * th.cos()]));
    }

    #[test]
    fn arrow_rotation_maps_x_onto_the_vector() {
        for v in [[0.0, 0.0, 3.0], [-1.0, 0.0, 0.0], [0.3, -0.4, 0.5], [1.0, 0.0, 0.0]] {
            let d = quat_rotate(quat_x_to(v), [1.0, 0.0, 0.0]);
            let n = norm(v);
            assert!(close(d, [v[0] / n, v[1] / n, v[2] / n]), "{v:?} -> {d:?}");
        }
    }

    #[test]
    fn matrix_round_trip_and_relative_pose() {
        let q = quat_normalize([0.2, -0.5, 0.3, 0.8]);
        let cols = [
            quat_rotate(q, [1.0, 0.0, 0.0]),
            quat_rotate(q, [0.0, 1.0, 0.0]),
            quat_rotate(q, [0.0, 0.0, 1.0]),
        ];
        let r = [
            [cols[0][0], cols[1][0], cols[2][0]],
            [cols[0][1], cols[1][1], cols[2][1]],
            [cols[0][2], cols[1][2], cols[2][2]],
        ];
        let q2 = quat_from_matrix(&r);
        let same =
            (0..4).all(|i| (q[i] - q2[i]).abs() < 1e-12) || (0..4).all(|i| (q[i] + q2[i]).abs() < 1e-12);
        assert!(same);
        let a = Pose { position: [1.0, 2.0, 3.0], orientation: q };
        let b = Pose { position: [0.5, -1.0, 2.0], orientation: quat_normalize([0.1, 0.0, 0.9, 0.4]) };
        let rel = a.relative(&b);
        // a ∘ rel == b
        let p = quat_rotate(a.orientation, rel.position);
        assert!(close([p[0] + 1.0, p[1] + 2.0, p[2] + 3.0], b.position));
    }

    #[cfg(feature = "nalgebra")]
    #[test]
    fn nalgebra_isometry_round_trip() {
        use nalgebra::{Isometry3, Translation3, UnitQuaternion};
        let iso = Isometry3::from_parts(
            Translation3::new(1.0, -2.0, 0.5),
            UnitQuaternion::from_euler_angles(0.1, -0.4, 0.7),
        );
        let p = Pose::from(&iso);
        let v = iso.transform_vector(&nalgebra::Vector3::new(0.3, 0.2, -0.1));
        let w = quat_rotate(p.orientation, [0.3, 0.2, -0.1]);
        assert!(close([v.x, v.y, v.z], w));
        let back: Isometry3<f64> = p.into();
        assert!((back.translation.vector - iso.translation.vector).norm() < 1e-15);
    }
}
