//! The ground ahead of and under each foot, from the footholds of all four feet (DESIGN §8).
//!
//! A blind robot learns the terrain where it stands. The terrains wair walks are profiles
//! extruded sideways, so a foothold of any foot says where the ground is at its position along
//! the walking direction: the front feet map a new facet first, and the hind feet reach it
//! already knowing it. [`FootholdMap`] keeps the last [`MAP_CAPACITY`] touchdown points (O
//! frame) of all feet in a ring; [`FootholdMap::ground`] answers "where is the ground at
//! distance `s` along Ŝ's x": the total-least-squares line, in Ŝ's (x, z) plane, through the
//! [`MAP_NEIGHBOURS`] footholds nearest to `s` along x. Its normal is level sideways with Ŝ (the
//! profile has no side slope), and a face steep against Ŝ needs no special case (total least
//! squares treats x and z alike). Footholds closer than [`MAP_MIN_GAP_M`] along x are one spot,
//! so a foot that slid or hovered in place does not make a wall out of its heights — which also
//! means a face steeper than ≈ 80° against Ŝ has no ground of its own (three spots 15 mm apart
//! along x are 17 cm apart along an 80° face, 34 cm along an 85° one): its feet stay on Ŝ's
//! plane until Ŝ turns.
//!
//! What a foothold map cannot know: the facet a front foot is about to step onto for the first
//! time. There the nearest footholds are behind the foot and the answer is the ground they
//! span — the old facet, or the chord from it to the first foothold on the new one. Across a
//! kink the fit is the chord of the footholds on both sides: within one or two footholds'
//! spacing (≈ 4 cm at the default trot) of the kink the normal is between the facets'.
use nalgebra::{Matrix3, Vector3};

/// Footholds the map keeps (all feet): 16 stances of each foot, 8 s of the default trot.
pub const MAP_CAPACITY: usize = 64;

/// Footholds a ground estimate is fitted through.
pub const MAP_NEIGHBOURS: usize = 3;

/// Farthest a foothold may be from the query along x and still count (m).
pub const MAP_REACH_M: f64 = 0.3;

/// Least distance along Ŝ's x between two footholds of one fit (m): closer ones are one spot —
/// a foot that stood still, or slid and hovered in place, whose heights would make a wall.
pub const MAP_MIN_GAP_M: f64 = 0.015;

/// The last footholds of all feet (O frame, m), a ring; fixed size, no heap.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FootholdMap {
    points: [Vector3<f64>; MAP_CAPACITY],
    len: usize,
    next: usize,
}

impl Default for FootholdMap {
    fn default() -> Self {
        Self { points: [Vector3::zeros(); MAP_CAPACITY], len: 0, next: 0 }
    }
}

impl FootholdMap {
    /// Records a touchdown point (O frame, m); the oldest is forgotten when the ring is full.
    pub fn add(&mut self, p_o: &Vector3<f64>) {
        self.points[self.next] = *p_o;
        self.next = (self.next + 1) % MAP_CAPACITY;
        self.len = (self.len + 1).min(MAP_CAPACITY);
    }

    /// Number of footholds held.
    pub fn len(&self) -> usize {
        self.len
    }

    /// Whether the map holds no foothold.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// The ground at distance `s` along Ŝ's x axis (m, Ŝ coordinates of the O origin's frame:
    /// `axes` are Ŝ's axes in O, columns x̂, ŷ, n̂): a point on it and its unit normal, both in
    /// those Ŝ axes (the point is a foothold centroid; the caller subtracts the plane's
    /// offset). The normal points to the side of `above` (Ŝ axes, e.g. the body). `None` with
    /// fewer than [`MAP_NEIGHBOURS`] footholds [`MAP_MIN_GAP_M`] apart within [`MAP_REACH_M`].
    pub fn ground(
        &self,
        axes: &Matrix3<f64>,
        s: f64,
        above: &Vector3<f64>,
    ) -> Option<(Vector3<f64>, Vector3<f64>)> {
        // the nearest footholds along x, each at least MAP_MIN_GAP_M along x from those already
        // taken (a foot that stands still, or a left and a right foot side by side, is one spot)
        let mut near = [Vector3::zeros(); MAP_NEIGHBOURS];
        for i in 0..MAP_NEIGHBOURS {
            let mut best: Option<(f64, Vector3<f64>)> = None;
            for p in &self.points[..self.len] {
                let c = axes.transpose() * p;
                let d = libm::fabs(c.x - s);
                let apart = near[..i].iter().all(|q| libm::fabs(q.x - c.x) >= MAP_MIN_GAP_M);
                if d <= MAP_REACH_M && apart && best.is_none_or(|(b, _)| d < b) {
                    best = Some((d, c));
                }
            }
            near[i] = best?.1;
        }
        let k = MAP_NEIGHBOURS as f64;
        let mean = near.iter().sum::<Vector3<f64>>() / k;
        let (mut sxx, mut sxz, mut szz) = (0.0, 0.0, 0.0);
        for c in &near {
            let (dx, dz) = (c.x - mean.x, c.z - mean.z);
            sxx += dx * dx;
            sxz += dx * dz;
            szz += dz * dz;
        }
        // principal direction of the (x, z) scatter: the ground line
        let phi = 0.5 * libm::atan2(2.0 * sxz, sxx - szz);
        let (sin, cos) = (libm::sin(phi), libm::cos(phi));
        let mut n = Vector3::new(-sin, 0.0, cos);
        if n.dot(&(above - mean)) < 0.0 {
            n = -n;
        }
        Some((mean, n))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn profile_point(x: f64, kink: f64, angle: f64) -> Vector3<f64> {
        // flat to `kink`, then rising at `angle` (rad), measured along the ground
        if x <= kink {
            Vector3::new(x, 0.0, 0.0)
        } else {
            let d = x - kink;
            Vector3::new(kink + d * libm::cos(angle), 0.0, d * libm::sin(angle))
        }
    }

    #[test]
    fn finds_each_facet_away_from_the_kink_and_a_chord_at_it() {
        let angle = 30f64.to_radians();
        let mut map = FootholdMap::default();
        for i in 0..20 {
            map.add(&profile_point(0.04 * f64::from(i), 0.4, angle));
        }
        let axes = Matrix3::identity();
        let up = Vector3::new(0.0, 0.0, 1.0);
        let (_, n_flat) = map.ground(&axes, 0.1, &up).unwrap();
        assert!(n_flat.angle(&Vector3::z()) < 1e-9, "{n_flat}");
        let (p, n_slope) = map.ground(&axes, 0.65, &(up * 2.0)).unwrap();
        assert!((n_slope.angle(&Vector3::z()) - angle).abs() < 1e-9, "{n_slope}");
        assert!(n_slope.x < 0.0, "the normal leans back from a rising slope: {n_slope}");
        assert!((p.z - (p.x - 0.4) * angle.tan()).abs() < 1e-9);
        let (_, n_kink) = map.ground(&axes, 0.4, &up).unwrap();
        let a = n_kink.angle(&Vector3::z());
        assert!(a > 0.0 && a < angle, "{a}");
    }

    #[test]
    fn a_steep_face_is_found_and_a_foot_in_place_is_no_ground() {
        // footholds 4 cm apart along faces of 70° and 80° (x steps of 13.7 and 6.9 mm): found;
        // 85° (3.5 mm steps): beyond the gap, no ground
        for (deg, found) in [(70.0, true), (80.0, true), (85.0, false)] {
            let a = f64::to_radians(deg);
            let mut map = FootholdMap::default();
            for i in 0..10 {
                let d = 0.04 * f64::from(i);
                map.add(&Vector3::new(1.0 + d * a.cos(), 0.0, d * a.sin()));
            }
            let g = map.ground(&Matrix3::identity(), 1.0 + 0.1 * a.cos(), &Vector3::new(0.7, 0.0, 0.2));
            assert_eq!(g.is_some(), found, "{deg}°: {g:?}");
            if let Some((_, n)) = g {
                let expected = Vector3::new(-a.sin(), 0.0, a.cos());
                assert!((n - expected).norm() < 1e-9, "{deg}°: the face leans towards the robot: {n}");
            }
        }
        // one foot that slid up and down in place: heights 0-30 mm at one spot
        let mut spot = FootholdMap::default();
        for i in 0..4 {
            spot.add(&Vector3::new(0.2 + 0.001 * f64::from(i), 0.0, 0.01 * f64::from(i)));
        }
        assert_eq!(spot.ground(&Matrix3::identity(), 0.2, &Vector3::z()), None);
        assert_eq!(FootholdMap::default().ground(&Matrix3::identity(), 0.0, &Vector3::z()), None);
    }

    #[test]
    fn the_normal_faces_the_body_and_far_footholds_do_not_count() {
        let mut map = FootholdMap::default();
        for i in 0..5 {
            map.add(&Vector3::new(0.05 * f64::from(i), 0.0, 0.0));
        }
        // a ceiling: the body below the footholds gets the normal pointing down
        let (_, n) = map.ground(&Matrix3::identity(), 0.1, &Vector3::new(0.1, 0.0, -0.3)).unwrap();
        assert!((n + Vector3::z()).norm() < 1e-12, "{n}");
        // beyond MAP_REACH_M of every foothold but the last two: fewer than three, none
        let far = 0.2 + MAP_REACH_M - 0.01;
        assert!(map.ground(&Matrix3::identity(), far, &Vector3::z()).is_none());
        assert!(map.ground(&Matrix3::identity(), 0.2 + MAP_REACH_M - 0.11, &Vector3::z()).is_some());
    }

    #[test]
    fn the_ring_forgets_the_oldest() {
        let mut map = FootholdMap::default();
        for i in 0..(MAP_CAPACITY + 5) {
            map.add(&Vector3::new(0.02 * i as f64, 0.0, 0.0));
        }
        assert_eq!(map.len(), MAP_CAPACITY);
        // footholds 0..5 are gone: the nearest three to x = 0 are 5, 6, 7
        let (p, _) = map.ground(&Matrix3::identity(), 0.0, &Vector3::z()).unwrap();
        assert!((p.x - 0.12).abs() < 1e-12, "{p}");
    }
}
