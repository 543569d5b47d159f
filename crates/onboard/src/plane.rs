//! The ground plane under the robot, fitted through its recent stance footholds, and the
//! estimated slope frame Ŝ built on it (DESIGN §8).
//!
//! Each step every trusted stance foot adds its position (O frame, from the body filter) with
//! weight `trust · Δt` to exponentially forgotten moments (time constant `memory_s`, the shorter
//! `facet_memory_s` while a foot stands on a facet of its own): weight
//! `W`, first moment `S₁`, second moment `S₂`. The plane's normal `n̂` is the eigenvector of the
//! smallest eigenvalue of the weighted scatter `C = S₂/W − μ μᵀ` (`μ = S₁/W`), found by one
//! inverse iteration per step from the last normal; its offset `d̂ = n̂ · μ` (plane
//! `n̂ · p = d̂`). Walls and overhangs need no special case: the normal may point anywhere.
//!
//! **Prior.** On start-up nobody tells the robot the slope: the fit starts from θ̂ = 0 (normal
//! along gravity), held by the term `w₀(t) (I − e_z e_zᵀ)` added to `C`, which penalises tilting
//! the normal away from vertical, with `w₀(t) = prior_weight · exp(−t / prior_s)`. Once the
//! robot has stood a few `prior_s` on its four feet, the footholds decide.
//!
//! **Ŝ.** z along `n̂`, x the walking direction (a heading the estimator keeps, projected on
//! the plane), y = z × x. Facing up a slope, x is its steepest line; on level ground, where
//! the steepest line is not defined (noise would turn it at will), it stays the heading; and
//! walking down, x points down the slope and the slope along x is negative. The plane's own
//! angle θ̂ = angle(n̂, e_z) ∈ [0, π] is [`GroundPlane::slope`]; the planner's signed slope
//! along x comes from gravity in Ŝ ([`crate::Estimate::slope`]). (Yaw is integrated: the
//! calibrated gyro drifts by ≈ 3.5e-4 rad/s, 0.6° over 30 s, which turns x off the steepest
//! line by as much — gravity's sideways share in Ŝ is then `g sin θ` times that.)
use crate::error::{check_range, OnboardError};
use nalgebra::{Matrix3, Vector3};
use serde::{Deserialize, Serialize};

/// Settings of the plane fit.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PlaneSettings {
    /// Memory of the foothold moments (s): footholds older than a few of these no longer count.
    /// Default 1.0 (two trot periods), which averages the footholds' noise on a uniform slope.
    pub memory_s: f64,
    /// The memory while a foot stands on a facet of its own (s): with the estimator's local
    /// grounds, while any foot's ground departs from the plane (a transition), the plane forgets
    /// in this instead of [`Self::memory_s`], so that it turns onto a new facet within a stride.
    /// Default 0.3 (0.6 of a trot period; README, Terrain). Without local grounds it is unused.
    pub facet_memory_s: f64,
    /// Initial weight of the level prior (m²; compare with the footholds' spread, ≈ 0.04 m²
    /// along the body). Default 0.1.
    pub prior_weight: f64,
    /// Decay time of the level prior (s). Default 0.02.
    pub prior_s: f64,
    /// Keep the plane level sideways: its normal in the vertical plane of the walking direction
    /// ([`GroundPlane::level_along`] after every refit; the estimator's Ŝ then has no roll
    /// against gravity). For profiles extruded sideways — the terrains wair walks — where a
    /// plane fitted through footholds that stand on two facets (a front foot on the new slope,
    /// the other on the old one) tilts sideways, and Ŝ with it: the MPC's reference is level in
    /// Ŝ and its gravity `g_S(θ̂)` has no lateral part, so a tilted Ŝ rolls the body (planning
    /// with the full gravity instead, `[mpc.problem] lateral_gravity`, cures it too). Default
    /// false (a genuine side slope would be levelled away). Measured (README, Terrain): the
    /// thrust-less recipe falls at flat → 30° in every seed without it (0.53–0.88 m, seeds 0–3)
    /// and climbs 2.6 m in every seed with it.
    pub level_sideways: bool,
}

/// Weight of the level prior below which it has faded and the footholds carry the fit (m²;
/// [`GroundPlane::settled`]).
pub const PRIOR_FADED: f64 = 1e-7;

impl PlaneSettings {
    /// Time for the level prior to fade from `prior_weight` to [`PRIOR_FADED`] (s): 0.28 s with
    /// the defaults (14 `prior_s`).
    pub fn prior_fade_s(&self) -> f64 {
        if self.prior_weight <= PRIOR_FADED {
            0.0
        } else {
            self.prior_s * libm::log(self.prior_weight / PRIOR_FADED)
        }
    }
}

impl Default for PlaneSettings {
    fn default() -> Self {
        Self { memory_s: 1.0, facet_memory_s: 0.3, prior_weight: 0.1, prior_s: 0.02, level_sideways: false }
    }
}

impl PlaneSettings {
    /// Checks every entry.
    pub fn validate(&self) -> Result<(), OnboardError> {
        check_range("estimation.plane.memory_s", self.memory_s, 1e-3, 1e3)?;
        check_range("estimation.plane.facet_memory_s", self.facet_memory_s, 1e-3, 1e3)?;
        check_range("estimation.plane.prior_weight", self.prior_weight, 0.0, 1e6)?;
        check_range("estimation.plane.prior_s", self.prior_s, 1e-4, 1e3)
    }
}

/// The fitted plane `n̂ · p = d̂` (O frame) and its moments.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GroundPlane {
    s: PlaneSettings,
    w: f64,
    s1: Vector3<f64>,
    s2: Matrix3<f64>,
    prior: f64,
    n: Vector3<f64>,
    d: f64,
}

impl GroundPlane {
    /// A plane through `point` (O frame, m) with the level prior at full weight.
    pub fn new(s: PlaneSettings, point: &Vector3<f64>) -> Self {
        Self {
            s,
            w: 0.0,
            s1: Vector3::zeros(),
            s2: Matrix3::zeros(),
            prior: s.prior_weight,
            n: Vector3::z(),
            d: point.z,
        }
    }

    /// Unit normal `n̂` (O frame).
    pub fn normal(&self) -> &Vector3<f64> {
        &self.n
    }

    /// Offset `d̂` (m): the plane is `n̂ · p = d̂`.
    pub fn offset(&self) -> f64 {
        self.d
    }

    /// Slope angle θ̂ = angle(n̂, e_z) (rad, [0, π]).
    pub fn slope(&self) -> f64 {
        libm::acos(self.n.z.clamp(-1.0, 1.0))
    }

    /// Whether the level prior has faded — its weight below 1e-7 m², 14 `prior_s` after start-up
    /// with the defaults, when it tilts the normal by < 1e-4° — and footholds carry the fit. Only
    /// then do the stance feet's heights pin them to the plane: pinned earlier, the feet follow
    /// the not-yet-tilted plane and the two converge together at the plane's memory (measured:
    /// settled at 1e-4 m², θ̂ was still 0.03° off and took seconds to reach 1e-4°).
    pub fn settled(&self) -> bool {
        self.prior < PRIOR_FADED && self.w > 0.0
    }

    /// Signed distance of `p` (O frame, m) above the plane (m).
    pub fn height(&self, p: &Vector3<f64>) -> f64 {
        self.n.dot(p) - self.d
    }

    /// Forgets by one step `dt` (s): the moments decay with `memory_s` (`facet_memory_s` when
    /// `on_facets`: a foot stands on a facet of its own), the prior with `prior_s`.
    pub fn decay(&mut self, dt: f64, on_facets: bool) {
        let memory = if on_facets { self.s.facet_memory_s } else { self.s.memory_s };
        let f = libm::exp(-dt / memory);
        self.w *= f;
        self.s1 *= f;
        self.s2 *= f;
        self.prior *= libm::exp(-dt / self.s.prior_s);
    }

    /// Adds a foothold `p` (O frame, m) with weight `w` (s).
    pub fn add(&mut self, p: &Vector3<f64>, w: f64) {
        if w > 0.0 {
            self.w += w;
            self.s1 += p * w;
            self.s2 += p * p.transpose() * w;
        }
    }

    /// Re-fits the plane: one inverse iteration for the normal from the last one, oriented
    /// towards `above` (a point known to be above the ground, e.g. the body), and the offset.
    /// Without footholds yet it keeps the prior (level through its start point).
    pub fn refit(&mut self, above: &Vector3<f64>) {
        if self.w <= 1e-9 {
            return;
        }
        let mu = self.s1 / self.w;
        let c = self.s2 / self.w - mu * mu.transpose();
        let ez = Vector3::z();
        let m = c + (Matrix3::identity() - ez * ez.transpose()) * self.prior + Matrix3::identity() * 1e-12;
        if let Some(inv) = m.try_inverse() {
            // two iterations: the eigen-gap is large (in-plane spread ≫ normal scatter)
            let mut n = self.n;
            for _ in 0..2 {
                let v = inv * n;
                let norm = v.norm();
                if norm.is_finite() && norm > 0.0 {
                    n = v / norm;
                }
            }
            if n.dot(&(above - mu)) < 0.0 {
                n = -n;
            }
            self.n = n;
        }
        self.d = self.n.dot(&mu);
    }

    /// Removes the normal's component along `side` (a unit vector, O frame: the horizontal normal
    /// of the vertical plane the normal is kept in), keeping the plane through the footholds'
    /// centroid ([`PlaneSettings::level_sideways`]; without footholds, through the plane's point
    /// nearest O's origin). A normal within ≈ 84° of `side` (a side slope that steep: less than a
    /// tenth of it left in that vertical plane) is kept as it is.
    pub fn level_along(&mut self, side: &Vector3<f64>) {
        let n = self.n - side * side.dot(&self.n);
        if n.norm() > 0.1 {
            let point = if self.w > 1e-9 { self.s1 / self.w } else { self.n * self.d };
            self.n = n.normalize();
            self.d = self.n.dot(&point);
        }
    }

    /// Axes of Ŝ in O (columns x̂, ŷ, n̂): x the walking direction `heading` (a horizontal unit
    /// vector, O frame) projected on the plane (module docs).
    pub fn slope_axes(&self, heading: &Vector3<f64>) -> Matrix3<f64> {
        let n = self.n;
        let mut x = heading - n * n.dot(heading);
        if x.norm() < 1e-9 {
            // a ceiling seen straight up along the heading: any in-plane axis
            x = n.cross(&Vector3::y());
        }
        let x = x.normalize();
        let y = n.cross(&x);
        Matrix3::from_columns(&[x, y, n])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Footholds on a plane tilted sideways (left feet 13 mm higher over a 9 cm track, the
    /// fit across a transition): levelled along y, the normal has no y part and the plane still
    /// passes through the footholds' centroid.
    #[test]
    fn levelled_sideways_the_normal_loses_its_roll() {
        let feet = [(0.2, -0.045, 0.0), (0.2, 0.045, 0.013), (-0.2, -0.045, 0.0), (-0.2, 0.045, 0.013)]
            .map(|(x, y, z)| Vector3::new(x, y, z - 0.3));
        let mut g = GroundPlane::new(PlaneSettings::default(), &Vector3::new(0.0, 0.0, -0.3));
        for _ in 0..100 {
            g.decay(0.01, false);
            for f in &feet {
                g.add(f, 0.01);
            }
            g.refit(&Vector3::zeros());
        }
        assert!(g.normal().y.abs() > 0.1, "the fit rolls: {}", g.normal());
        g.level_along(&Vector3::y());
        let n = *g.normal();
        assert!(n.y.abs() < 1e-15 && (n.norm() - 1.0).abs() < 1e-12 && n.z > 0.99, "{n}");
        let centroid = feet.iter().sum::<Vector3<f64>>() / 4.0;
        assert!((n.dot(&centroid) - g.offset()).abs() < 1e-12);
        // a normal nearly along `side` (a side slope over 84°) is kept
        let before = (*g.normal(), g.offset());
        let side = (Vector3::new(0.0, 0.05, 1.0)).normalize();
        g.level_along(&side);
        assert_eq!((*g.normal(), g.offset()), before);
        // without footholds the plane turns about its point nearest the origin (−0.3 m below it)
        let mut empty = GroundPlane::new(PlaneSettings::default(), &Vector3::new(0.0, 0.0, -0.3));
        empty.n = Vector3::new(0.0, 0.6, 0.8);
        empty.d = -0.3;
        empty.level_along(&Vector3::y());
        assert_eq!(*empty.normal(), Vector3::z());
        assert!((empty.offset() - 0.8 * -0.3).abs() < 1e-15, "{}", empty.offset());
    }

    /// Four footholds on a 45° plane after the prior has decayed: the plane exactly.
    #[test]
    fn plane_through_four_footholds() {
        let th: f64 = 45f64.to_radians();
        // plane through the origin rising along +x: normal (−sin θ, 0, cos θ)
        let along = Vector3::new(th.cos(), 0.0, th.sin());
        let feet = [(0.2, -0.06), (0.2, 0.06), (-0.2, -0.06), (-0.2, 0.06)]
            .map(|(a, b): (f64, f64)| along * a + Vector3::y() * b + Vector3::new(0.0, 0.0, -0.3));
        let mut g = GroundPlane::new(PlaneSettings::default(), &Vector3::new(0.0, 0.0, -0.3));
        assert_eq!(g.slope(), 0.0);
        let body = Vector3::new(0.0, 0.0, 0.0);
        for _ in 0..500 {
            g.decay(1e-3, false);
            for f in &feet {
                g.add(f, 1e-3);
            }
            g.refit(&body);
        }
        assert!((g.slope() - th).abs() < 1e-6, "θ̂ = {}", g.slope().to_degrees());
        let n_true = Vector3::new(-th.sin(), 0.0, th.cos());
        assert!((g.normal() - n_true).norm() < 1e-6);
        // the remnant of the prior (e^{-20} after 0.5 s) tilts the normal by ~1e-8 rad
        assert!(g.height(&feet[0]).abs() < 1e-8, "{}", g.height(&feet[0]));
        // Ŝ: x up the slope, z the normal
        let axes = g.slope_axes(&Vector3::x());
        assert!((axes.column(0) - along).norm() < 1e-6 && (axes.column(2) - n_true).norm() < 1e-6);
    }

    /// Walls and overhangs: the normal turns past horizontal.
    #[test]
    fn plane_of_an_overhang() {
        let th: f64 = 120f64.to_radians();
        let along = Vector3::new(th.cos(), 0.0, th.sin());
        let n_true = Vector3::new(-th.sin(), 0.0, th.cos());
        let feet = [(0.2, -0.06), (0.2, 0.06), (-0.2, -0.06), (-0.2, 0.06)]
            .map(|(a, b): (f64, f64)| along * a + Vector3::y() * b - n_true * 0.3);
        let mut g = GroundPlane::new(PlaneSettings::default(), &feet[0]);
        for _ in 0..500 {
            g.decay(1e-3, false);
            for f in &feet {
                g.add(f, 1e-3);
            }
            g.refit(&Vector3::zeros());
        }
        assert!((g.slope() - th).abs() < 1e-6, "θ̂ = {}", g.slope().to_degrees());
        assert!((g.height(&Vector3::zeros()) - 0.3).abs() < 1e-9);
        // the walking direction given up the overhang (O's x projected on it points down it)
        let axes = g.slope_axes(&along);
        assert!((axes.column(0) - along).norm() < 1e-6);
        assert!((g.slope_axes(&Vector3::x()).column(0) + along).norm() < 1e-6);
    }

    /// On level ground Ŝ's x is the heading, not the (undefined) steepest line.
    #[test]
    fn level_ground_keeps_the_heading() {
        let g = GroundPlane::new(PlaneSettings::default(), &Vector3::zeros());
        let axes = g.slope_axes(&Vector3::x());
        assert!((axes - Matrix3::identity()).norm() < 1e-12);
    }
}
