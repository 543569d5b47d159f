//! Terrain: a profile of planar segments `(angle, length)` along the walking direction, extruded
//! sideways (DESIGN §8) — a flat approach, slopes that change, crests, walls.
//!
//! **Frame.** The plant integrates in the frame S₀ of the *first* segment: W turned about y by
//! the first angle θ₀, gravity turned with it (`g_S(θ₀)`, [`crate::slope`]). That is the world
//! with real gravity seen from a tilted frame — the same physics — and a single-segment terrain is
//! then exactly the infinite slope of earlier revisions, bit for bit. Segment k rises at θ_k in
//! W, i.e. at `θ_k − θ₀` in S₀.
//!
//! **Colliders.** One convex prism per segment: its top face the segment, its end faces along the
//! bisector planes of the junctions, so neighbouring prisms meet face to face without a gap or an
//! overlap at both valleys and crests; extruded ±[`HALF_WIDTH`] sideways. A ball foot on a valley
//! touches both faces (two contacts, each with its face's normal); on a crest it meets the
//! shared edge — the real geometry of a crest. No triangle mesh (thin, internal-edge ghost
//! contacts) and no height field (cannot hold walls or overhangs). A single segment keeps the
//! large cuboid of the infinite slope.
//!
//! The profile starts at the robot's start point (arc length s = 0, the origin of S₀); the first
//! segment also runs [`LEAD_IN`] behind it and the last one [`LEAD_OUT`] beyond its end.
use crate::error::SimError;
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

/// Most segments a profile may have.
pub const MAX_SEGMENTS: usize = 64;
/// The first segment continues this far behind the start (m).
pub const LEAD_IN: f64 = 1.0;
/// The last segment continues this far beyond its given length (m).
pub const LEAD_OUT: f64 = 20.0;
/// Half width of the extruded profile (m).
pub const HALF_WIDTH: f64 = 5.0;
/// Largest turn between neighbouring segments (deg): beyond it the profile folds back.
pub const MAX_TURN_DEG: f64 = 170.0;
/// Length given to the open end of an infinite slope split by a friction patch (m).
pub const PATCHED_OPEN_LENGTH: f64 = 200.0;

/// The profile as configured: `segments = [[angle_deg, length_m], …]` (TOML `[terrain]`); empty:
/// one infinite slope of the scenario's `slope_deg`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(default, deny_unknown_fields)]
pub struct TerrainConfig {
    /// Segments along the walking direction: slope angle in W (deg, [−180, 180]; 90 a wall,
    /// beyond an overhang) and length along the surface (m, > 0). Default empty (absent: the
    /// single slope, and not written out); written out empty (`segments = []`) it is an error,
    /// not the single slope.
    #[serde(deserialize_with = "at_least_one_segment", skip_serializing_if = "Vec::is_empty")]
    pub segments: Vec<[f64; 2]>,
}

/// `segments = []` is refused where it is read: a profile written out with no segment is a
/// mistake, and the single slope is what leaving `segments` out gives.
fn at_least_one_segment<'de, D: serde::Deserializer<'de>>(d: D) -> Result<Vec<[f64; 2]>, D::Error> {
    let v = Vec::<[f64; 2]>::deserialize(d)?;
    if v.is_empty() {
        return Err(serde::de::Error::custom(
            "no segment: give at least one [angle_deg, length_m], or leave `segments` out for the \
             single slope of `slope_deg`",
        ));
    }
    Ok(v)
}

/// Where a point is over the terrain.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Locus {
    /// Index of the segment under the point.
    pub segment: usize,
    /// Arc length of the point's projection along the profile, from the start (m).
    pub s: f64,
    /// Height of the point above that segment's surface, along its normal (m).
    pub height: f64,
}

/// One planar segment in S₀.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Facet {
    /// Slope angle in W (rad).
    pub angle: f64,
    /// Start point on the surface, S₀ (m).
    pub start: Vector3<f64>,
    /// Unit direction along the surface, up the segment, S₀.
    pub dir: Vector3<f64>,
    /// Unit normal out of the ground, S₀.
    pub normal: Vector3<f64>,
    /// Length along the surface (m); the last one is open-ended beyond it.
    pub length: f64,
    /// Arc length at `start` (m).
    pub s0: f64,
    /// The segment's own friction coefficient (–), a friction patch
    /// ([`Terrain::with_friction_patch`]); `None`: the plant's μ.
    pub mu: Option<f64>,
}

impl Facet {
    /// The facet's own slope frame in S₀ (columns: `dir`, y, `normal`): a vector `v` in it is
    /// `frame() · v` in S₀.
    pub fn frame(&self) -> nalgebra::Matrix3<f64> {
        nalgebra::Matrix3::from_columns(&[self.dir, Vector3::y(), self.normal])
    }
}

/// The terrain of a run (see the module docs).
#[derive(Debug, Clone, PartialEq)]
pub struct Terrain {
    facets: Vec<Facet>,
}

fn bad(segment: usize, field: &'static str, value: f64, range: &'static str) -> SimError {
    SimError::Terrain { segment, field, value, range }
}

/// Whether the 2D segments (x, z) a–b and c–d cross (proper intersection).
fn crosses(a: (f64, f64), b: (f64, f64), c: (f64, f64), d: (f64, f64)) -> bool {
    let orient =
        |p: (f64, f64), q: (f64, f64), r: (f64, f64)| (q.0 - p.0) * (r.1 - p.1) - (q.1 - p.1) * (r.0 - p.0);
    let (d1, d2) = (orient(c, d, a), orient(c, d, b));
    let (d3, d4) = (orient(a, b, c), orient(a, b, d));
    d1 * d2 < 0.0 && d3 * d4 < 0.0
}

impl Terrain {
    /// The infinite slope of `slope_deg` (the single segment of earlier revisions).
    pub fn single(slope_deg: f64) -> Self {
        Self::from_segments(&[[slope_deg, f64::INFINITY]]).unwrap_or(Self { facets: Vec::new() })
    }

    /// The profile of `segments` (`[angle_deg, length_m]` each). Errors name the segment and the
    /// field: no segment, an angle outside [−180, 180]°, a non-positive or non-finite length, a
    /// turn of more than [`MAX_TURN_DEG`] between neighbours, or a profile that crosses itself.
    pub fn from_segments(segments: &[[f64; 2]]) -> Result<Self, SimError> {
        if segments.is_empty() {
            return Err(SimError::Terrain {
                segment: 0,
                field: "segments",
                value: 0.0,
                range: "at least one segment",
            });
        }
        if segments.len() > MAX_SEGMENTS {
            return Err(bad(MAX_SEGMENTS, "segments", segments.len() as f64, "at most 64 segments"));
        }
        let single = segments.len() == 1;
        for (k, &[a, l]) in segments.iter().enumerate() {
            if !a.is_finite() || !(-180.0..=180.0).contains(&a) {
                return Err(bad(k, "angle_deg", a, "[-180, 180] deg"));
            }
            let len_ok = if single { l > 0.0 } else { l.is_finite() && l > 0.0 && l <= 1e3 };
            if !len_ok || l.is_nan() {
                return Err(bad(k, "length_m", l, "(0, 1000] m"));
            }
            if k > 0 {
                // the turn from the previous segment, wrapped: 170° → −170° is a 20° turn
                let turn = (a - segments[k - 1][0] + 540.0).rem_euclid(360.0) - 180.0;
                if turn.abs() > MAX_TURN_DEG {
                    return Err(bad(
                        k,
                        "angle_deg",
                        a,
                        "within 170 deg of the previous segment's (the profile folds back)",
                    ));
                }
            }
        }
        let th0 = segments[0][0].to_radians();
        let mut facets = Vec::with_capacity(segments.len());
        let (mut p, mut s) = (Vector3::zeros(), 0.0);
        for &[a, l] in segments {
            let d = a.to_radians() - th0;
            let dir = Vector3::new(d.cos(), 0.0, d.sin());
            let normal = Vector3::new(-d.sin(), 0.0, d.cos());
            facets.push(Facet { angle: a.to_radians(), start: p, dir, normal, length: l, s0: s, mu: None });
            if l.is_finite() {
                p += dir * l;
                s += l;
            }
        }
        // the profile must not cross itself (non-neighbouring segments, in the x-z plane)
        let pts: Vec<(f64, f64)> = facets
            .iter()
            .map(|f| (f.start.x, f.start.z))
            .chain(facets.last().map(|f| {
                let e = f.start + f.dir * f.length.min(LEAD_OUT);
                (e.x, e.z)
            }))
            .collect();
        for i in 0..facets.len() {
            for j in i + 2..facets.len() {
                if crosses(pts[i], pts[i + 1], pts[j], pts[j + 1]) {
                    return Err(bad(j, "angle_deg", segments[j][0], "a profile that does not cross itself"));
                }
            }
        }
        Ok(Self { facets })
    }

    /// The terrain with a friction patch: the stretch `[start_m, start_m + length_m]` of arc
    /// length (m, from the start point) gets its own friction coefficient `mu`, across the full
    /// width. Segments are split where the patch begins and ends (the pieces of a segment keep
    /// its plane, so the surface is unchanged); an infinite single slope becomes three segments,
    /// the last one [`PATCHED_OPEN_LENGTH`] long. Errors name the field for a patch that starts
    /// behind the start point or ends beyond the profile.
    pub fn with_friction_patch(&self, start_m: f64, length_m: f64, mu: f64) -> Result<Self, SimError> {
        let end = start_m + length_m;
        let cfg = |field, value, range| SimError::Config { field, value, range };
        if !(start_m >= 0.0 && start_m.is_finite()) {
            return Err(cfg(
                "disturbances.friction_patch.start_m",
                start_m,
                "[0, 100] m (from the start point)",
            ));
        }
        if !(length_m > 0.0 && mu > 0.0 && mu.is_finite()) {
            return Err(cfg("disturbances.friction_patch.length_m", length_m, "(0, 100] m"));
        }
        let mut facets = self.facets.clone();
        if let Some(last) = facets.last_mut() {
            if !last.length.is_finite() {
                last.length = PATCHED_OPEN_LENGTH;
            }
        }
        let total: f64 = facets.iter().map(|f| f.length).sum();
        if end > total {
            return Err(cfg(
                "disturbances.friction_patch.length_m",
                length_m,
                "a patch that ends on the terrain",
            ));
        }
        for s in [start_m, end] {
            let k = facets.iter().position(|f| s > f.s0 + 1e-12 && s < f.s0 + f.length - 1e-12);
            if let Some(k) = k {
                let f = facets[k];
                let cut = s - f.s0;
                facets[k].length = cut;
                let rest = Facet { start: f.start + f.dir * cut, s0: s, length: f.length - cut, ..f };
                facets.insert(k + 1, rest);
            }
        }
        if facets.len() > MAX_SEGMENTS {
            return Err(bad(MAX_SEGMENTS, "segments", facets.len() as f64, "at most 64 segments"));
        }
        for f in &mut facets {
            let mid = f.s0 + 0.5 * f.length;
            if mid > start_m && mid < end {
                f.mu = Some(mu);
            }
        }
        Ok(Self { facets })
    }

    /// The largest segment friction coefficient of a patch, if there is one.
    pub fn max_mu(&self) -> Option<f64> {
        self.facets.iter().filter_map(|f| f.mu).reduce(f64::max)
    }

    /// Whether this is one infinite slope.
    pub fn is_single(&self) -> bool {
        self.facets.len() == 1
    }

    /// The segments, in order.
    pub fn facets(&self) -> &[Facet] {
        &self.facets
    }

    /// Slope angle of the first segment in W, the plant frame's tilt θ₀ (rad).
    pub fn first_angle(&self) -> f64 {
        self.facets.first().map_or(0.0, |f| f.angle)
    }

    /// Length of the profile as given (m); infinite for a single slope.
    pub fn length(&self) -> f64 {
        self.facets.iter().map(|f| f.length).sum()
    }

    /// The segment under `p` (S₀, m) and `p`'s arc length and height over it: of the segments
    /// whose extent (with the lead-in and lead-out) contains `p`'s projection, the one `p` is
    /// least high above (the surface it would land on), else the nearest end point's segment.
    /// For a single slope: segment 0, `s = p.x`, `height = p.z` exactly.
    pub fn locate(&self, p: &Vector3<f64>) -> Locus {
        if self.is_single() {
            return Locus { segment: 0, s: p.x, height: p.z };
        }
        let n = self.facets.len();
        let mut best: Option<Locus> = None;
        for (k, f) in self.facets.iter().enumerate() {
            let rel = p - f.start;
            let t = rel.dot(&f.dir);
            let lo = if k == 0 { -LEAD_IN } else { 0.0 };
            let hi = if k + 1 == n { f.length + LEAD_OUT } else { f.length };
            if t < lo || t > hi {
                continue;
            }
            let h = rel.dot(&f.normal);
            let cand = Locus { segment: k, s: f.s0 + t, height: h };
            let better = match best {
                None => true,
                Some(b) => {
                    (h >= 0.0 && (b.height < 0.0 || h < b.height))
                        || (h < 0.0 && b.height < 0.0 && h > b.height)
                }
            };
            if better {
                best = Some(cand);
            }
        }
        best.unwrap_or_else(|| {
            // between two segments' extents (outside a crest): the nearest junction
            let (k, f) = self
                .facets
                .iter()
                .enumerate()
                .min_by(|a, b| (p - a.1.start).norm().total_cmp(&(p - b.1.start).norm()))
                .expect("a terrain has a segment");
            Locus { segment: k, s: f.s0, height: (p - f.start).norm() }
        })
    }

    /// The prism corners of every segment (S₀, m): eight points each, for a convex hull.
    pub fn prisms(&self) -> Vec<[Vector3<f64>; 8]> {
        let n = self.facets.len();
        // ends of every segment on the surface, lead-in and lead-out included
        let ends: Vec<(Vector3<f64>, Vector3<f64>)> = self
            .facets
            .iter()
            .enumerate()
            .map(|(k, f)| {
                let a = if k == 0 { f.start - f.dir * LEAD_IN } else { f.start };
                let b = f.start + f.dir * if k + 1 == n { f.length + LEAD_OUT } else { f.length };
                (a, b)
            })
            .collect();
        // the bisector of the junction between k−1 and k (the segment's own normal at the ends)
        let bisector = |k: usize| -> Vector3<f64> {
            if k == 0 || k == n {
                self.facets[k.min(n - 1)].normal
            } else {
                (self.facets[k - 1].normal + self.facets[k].normal).normalize()
            }
        };
        (0..n)
            .map(|k| {
                let f = &self.facets[k];
                let len = (ends[k].1 - ends[k].0).norm();
                // depth along the normal, short enough that the two end planes do not cross
                let (b0, b1) = (bisector(k), bisector(k + 1));
                let tan_half = |b: &Vector3<f64>| {
                    let c = b.dot(&f.normal).clamp(1e-3, 1.0);
                    (1.0 - c * c).sqrt() / c
                };
                let depth = 0.5f64.min(0.45 * len / (tan_half(&b0) + tan_half(&b1) + 1e-9));
                let down = |p: Vector3<f64>, b: &Vector3<f64>| p - b * (depth / b.dot(&f.normal).max(1e-3));
                let quad = [ends[k].0, ends[k].1, down(ends[k].1, &b1), down(ends[k].0, &b0)];
                let y = Vector3::new(0.0, HALF_WIDTH, 0.0);
                core::array::from_fn(|i| if i < 4 { quad[i] + y } else { quad[i - 4] - y })
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn flat_then_slope() {
        let t = Terrain::from_segments(&[[0.0, 0.6], [45.0, 3.0]]).unwrap();
        assert!(!t.is_single());
        let f = t.facets();
        assert!((f[1].start - Vector3::new(0.6, 0.0, 0.0)).norm() < 1e-15);
        let c = 45f64.to_radians().cos();
        assert!((f[1].dir - Vector3::new(c, 0.0, c)).norm() < 1e-15);
        // a point 0.3 m above the slope, 1 m along it
        let p = f[1].start + f[1].dir * 1.0 + f[1].normal * 0.3;
        let l = t.locate(&p);
        assert_eq!(l.segment, 1);
        assert!((l.s - 1.6).abs() < 1e-12 && (l.height - 0.3).abs() < 1e-12);
        // over the flat
        let l = t.locate(&Vector3::new(0.2, 0.0, 0.26));
        assert_eq!((l.segment, l.s), (0, 0.2));
        // behind the start, on the lead-in
        assert_eq!(t.locate(&Vector3::new(-0.3, 0.0, 0.2)).segment, 0);
        assert_eq!(t.prisms().len(), 2);
    }

    /// A patch splits the single slope into three coplanar segments, the middle one with its μ;
    /// on a profile it splits the segment it starts in.
    #[test]
    fn friction_patch_splits_segments() {
        let t = Terrain::single(45.0).with_friction_patch(0.6, 0.3, 0.4).unwrap();
        let f = t.facets();
        assert_eq!(f.len(), 3);
        assert_eq!(f.iter().map(|f| f.mu).collect::<Vec<_>>(), vec![None, Some(0.4), None]);
        assert!((f[1].s0 - 0.6).abs() < 1e-15 && (f[1].length - 0.3).abs() < 1e-12);
        assert!(f.iter().all(|g| g.normal == Vector3::z() && g.angle == f[0].angle));
        assert!((f[2].start - Vector3::new(0.9, 0.0, 0.0)).norm() < 1e-12);
        assert_eq!(t.max_mu(), Some(0.4));
        assert_eq!(t.locate(&Vector3::new(0.75, 0.0, 0.2)).segment, 1);
        assert_eq!(t.prisms().len(), 3);
        let t = Terrain::from_segments(&[[0.0, 0.5], [30.0, 2.0]])
            .unwrap()
            .with_friction_patch(0.3, 0.4, 0.5)
            .unwrap();
        let mu: Vec<_> = t.facets().iter().map(|f| (f.angle.to_degrees().round(), f.length, f.mu)).collect();
        assert_eq!(mu.len(), 4, "{mu:?}");
        assert_eq!((mu[1].2, mu[2].2, mu[3].2), (Some(0.5), Some(0.5), None), "{mu:?}");
        let e = Terrain::single(45.0).with_friction_patch(-0.1, 0.3, 0.4).unwrap_err().to_string();
        assert!(e.contains("start_m"), "{e}");
    }

    #[test]
    fn single_slope_is_the_plane() {
        let t = Terrain::single(30.0);
        assert!(t.is_single());
        let p = Vector3::new(1.25, 0.1, 0.27);
        assert_eq!(t.locate(&p), Locus { segment: 0, s: 1.25, height: 0.27 });
        assert_eq!(t.first_angle(), 30f64.to_radians());
    }

    /// The prisms of a valley and a crest meet face to face: the shared end faces coincide.
    #[test]
    fn prisms_meet_at_the_bisector() {
        for segs in [[[0.0, 0.6], [45.0, 1.0]], [[45.0, 1.0], [0.0, 2.0]]] {
            let t = Terrain::from_segments(&segs).unwrap();
            let p = t.prisms();
            // prism 0's far end (corners 1, 2) equals prism 1's near end (corners 0, 3)
            assert!((p[0][1] - p[1][0]).norm() < 1e-12, "{segs:?}");
            assert!((p[0][2] - p[1][3]).norm() < 1e-9, "{segs:?}: {} vs {}", p[0][2], p[1][3]);
        }
    }

    #[test]
    fn bad_profiles_name_the_segment() {
        let e = Terrain::from_segments(&[]).unwrap_err().to_string();
        assert!(e.contains("segments"), "{e}");
        let e = Terrain::from_segments(&[[0.0, 1.0], [200.0, 1.0]]).unwrap_err().to_string();
        assert!(e.contains("segment 1") && e.contains("angle_deg"), "{e}");
        let e = Terrain::from_segments(&[[0.0, 1.0], [30.0, -1.0]]).unwrap_err().to_string();
        assert!(e.contains("segment 1") && e.contains("length_m"), "{e}");
        let e = Terrain::from_segments(&[[0.0, f64::NAN]]).unwrap_err().to_string();
        assert!(e.contains("length_m"), "{e}");
        let e = Terrain::from_segments(&[[0.0, 1.0], [0.0, f64::INFINITY]]).unwrap_err().to_string();
        assert!(e.contains("length_m"), "{e}");
        // a hairpin folds back
        let e = Terrain::from_segments(&[[0.0, 1.0], [175.0, 1.0]]).unwrap_err().to_string();
        assert!(e.contains("folds back"), "{e}");
        // turning 120° twice closes a triangle and crosses the first segment
        let e = Terrain::from_segments(&[[0.0, 2.0], [120.0, 1.0], [-120.0, 2.0]]).unwrap_err().to_string();
        assert!(e.contains("segment 2") && e.contains("cross"), "{e}");
        // over the top of a ceiling is a small turn, not a fold
        Terrain::from_segments(&[[170.0, 1.0], [-170.0, 1.0]]).unwrap();
    }
}
