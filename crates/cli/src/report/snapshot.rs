//! Snapshot strip (paper Fig. 4): side views of Husky on the steepest slope at a few instants, in
//! the gravity-aligned world frame W (S rotated about y by −θ, so the slope is drawn tilted), with
//! the links, the GRF arrows of the stance feet and the thrust arrow.

use plotters::coord::Shift;
use plotters::prelude::*;
use wairlog::geometry::quat_rotate;
use wairlog::{LinkShape, SceneSnapshot, Vec3};

use super::{fmt_num, note_missing, DrawResult, Figure, Run, Skip, FONT};

/// Arrow length per newton in the drawing (m/N).
const M_PER_N: f64 = 0.004;
/// Half width of the view around the torso (m).
const HALF_VIEW: f64 = 0.34;
/// Panel size (px).
const PANEL: (u32, u32) = (300, 380);
const X_LABELS: u32 = 35;
const Y_LABELS: u32 = 50;
const CAPTION: u32 = 24;
const MARGIN: u32 = 6;

/// Paper Fig. 4: the chosen instants of one run.
pub(crate) struct Strip {
    label: String,
    slope_rad: f64,
    /// The terrain profile `(x, z)` in S, when the run had one.
    profile: Vec<[f64; 2]>,
    frames: Vec<(f64, SceneSnapshot)>,
}

/// Prepares [`Strip`] from the steepest run with a `/scene` topic.
pub(crate) fn strip(runs: &[Run], count: usize) -> Result<Strip, Skip> {
    let (have, missing): (Vec<&Run>, Vec<&Run>) =
        runs.iter().partition(|r| r.log.scene.as_ref().is_some_and(|s| !s.is_empty()));
    let Some(run) = have.iter().max_by(|a, b| a.slope_deg.total_cmp(&b.slope_deg)) else {
        return Err(Skip("no log has /scene".into()));
    };
    if runs.iter().any(|r| r.slope_deg > run.slope_deg) {
        note_missing("snapshots", "/scene", &missing);
    }
    let Some(scene) = run.log.scene.as_ref() else {
        return Err(Skip("no log has /scene".into()));
    };
    let n = count.max(1);
    let frames: Vec<(f64, SceneSnapshot)> = (0..n)
        .map(|k| ((k as f64 + 0.5) / n as f64 * scene.len() as f64) as usize)
        .map(|i| i.min(scene.len() - 1))
        .map(|i| (scene.t_ns[i] as f64 * 1e-9, scene.samples[i].clone()))
        .collect();
    let slope_rad =
        frames.first().map(|f| f.1.slope_rad).filter(|s| *s != 0.0).unwrap_or(run.slope_deg.to_radians());
    Ok(Strip { label: run.label.clone(), slope_rad, profile: run.log.profile.clone(), frames })
}

/// S → W, projected on the x–z plane of W.
fn to_w(theta: f64, p: Vec3) -> (f64, f64) {
    let (s, c) = theta.sin_cos();
    (c * p[0] - s * p[2], s * p[0] + c * p[2])
}

fn add(a: Vec3, b: Vec3) -> Vec3 {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

fn scale(a: Vec3, k: f64) -> Vec3 {
    [a[0] * k, a[1] * k, a[2] * k]
}

/// An arrow from `tail` along `v` (both in the drawing's coordinates) as three line pieces.
fn arrow(tail: (f64, f64), v: (f64, f64)) -> Vec<Vec<(f64, f64)>> {
    let tip = (tail.0 + v.0, tail.1 + v.1);
    let len = v.0.hypot(v.1);
    if !(len.is_finite() && len > 1e-4) {
        return Vec::new();
    }
    let h = (0.3 * len).min(0.03);
    let (ux, uy) = (v.0 / len, v.1 / len);
    let side = |sgn: f64| (tip.0 - h * ux - sgn * 0.5 * h * uy, tip.1 - h * uy + sgn * 0.5 * h * ux);
    vec![vec![tail, tip], vec![side(1.0), tip, side(-1.0)]]
}

/// The part of the convex polygon `poly` with `p · n ≤ 0` (Sutherland–Hodgman, one half-plane).
/// Points on the boundary line are exact zeros of `p · n` (up to rounding).
fn clip_below(poly: &[(f64, f64)], n: (f64, f64)) -> Vec<(f64, f64)> {
    let d = |p: (f64, f64)| p.0 * n.0 + p.1 * n.1;
    let mut out = Vec::with_capacity(poly.len() + 2);
    for (k, &a) in poly.iter().enumerate() {
        let b = poly[(k + 1) % poly.len()];
        let (da, db) = (d(a), d(b));
        if da <= 0.0 {
            out.push(a);
        }
        if (da < 0.0 && db > 0.0) || (da > 0.0 && db < 0.0) {
            let s = da / (da - db);
            let p = (a.0 + s * (b.0 - a.0), a.1 + s * (b.1 - a.1));
            // Snap onto the line so that the caller can find the surface points.
            let e = d(p);
            out.push((p.0 - e * n.0, p.1 - e * n.1));
        }
    }
    out
}

/// Is a link on the robot's left (far side when seen from −y)?
fn far_side(name: &str) -> bool {
    name.starts_with("FL") || name.starts_with("HL")
}

impl Figure for Strip {
    fn name(&self) -> &'static str {
        "snapshots"
    }

    fn size(&self) -> (u32, u32) {
        (PANEL.0 * self.frames.len() as u32, PANEL.1 + 40)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult<DB> {
        let title = format!(
            "Husky on the {} slope, side view in W (GRF green, thrust blue; 1 cm = {} N)",
            self.label,
            fmt_num(0.01 / M_PER_N)
        );
        let root = root.titled(&title, (FONT, 20))?;
        let areas = root.split_evenly((1, self.frames.len()));
        let th = self.slope_rad;
        let ground = RGBColor(150, 130, 100);
        for ((t, f), area) in self.frames.iter().zip(areas.iter()) {
            let torso = f.links.iter().find(|l| l.name == "torso").map(|l| l.pose.position);
            let centre = torso.or_else(|| f.feet.first().copied()).unwrap_or([0.0; 3]);
            let (cx, cz) = to_w(th, centre);
            let (w, h) = area.dim_in_pixel();
            let pw = w.saturating_sub(Y_LABELS + 2 * MARGIN).max(1) as f64;
            let ph = h.saturating_sub(X_LABELS + CAPTION + 2 * MARGIN).max(1) as f64;
            let half_z = HALF_VIEW * ph / pw;
            let (x0, x1, z0, z1) = (cx - HALF_VIEW, cx + HALF_VIEW, cz - half_z, cz + half_z);
            let mut chart = ChartBuilder::on(area)
                .caption(format!("t = {t:.2} s"), (FONT, 17))
                .margin(MARGIN)
                .x_label_area_size(X_LABELS)
                .y_label_area_size(Y_LABELS)
                .build_cartesian_2d(x0..x1, z0..z1)?;
            chart
                .configure_mesh()
                .disable_mesh()
                .x_labels(4)
                .y_labels(5)
                .x_desc("x_W (m)")
                .y_desc("z_W (m)")
                .label_style((FONT, 12))
                .axis_desc_style((FONT, 13))
                .draw()?;
            // The slope: the line z_S = 0 through the view, the ground below it filled. Clipped
            // here: plotters clamps points outside the view, which would bend the line.
            let normal = to_w(th, [0.0, 0.0, 1.0]);
            let view = [(x0, z0), (x1, z0), (x1, z1), (x0, z1)];
            let ground_poly = clip_below(&view, normal);
            let surface: Vec<(f64, f64)> = ground_poly
                .iter()
                .copied()
                .filter(|p| (p.0 * normal.0 + p.1 * normal.1).abs() < 1e-9)
                .collect();
            if self.profile.len() >= 2 {
                // a terrain: its profile in W (plotters clamps the off-view vertices' lines, so
                // only vertices near the view are drawn; the segments are long and straight)
                let pts: Vec<(f64, f64)> = self.profile.iter().map(|v| to_w(th, [v[0], 0.0, v[1]])).collect();
                chart.draw_series(std::iter::once(PathElement::new(pts, ground.stroke_width(3))))?;
            } else {
                if ground_poly.len() >= 3 {
                    chart
                        .draw_series(std::iter::once(Polygon::new(ground_poly, ground.mix(0.35).filled())))?;
                }
                if surface.len() >= 2 {
                    chart.draw_series(std::iter::once(PathElement::new(surface, ground.stroke_width(3))))?;
                }
            }
            // Links: far side first and lighter, then the torso and the near side.
            let mut order: Vec<_> = f.links.iter().collect();
            order.sort_by_key(|l| {
                if far_side(&l.name) {
                    0
                } else if l.name == "torso" {
                    1
                } else {
                    2
                }
            });
            for l in order {
                let q = l.pose.orientation;
                let p = l.pose.position;
                let col = if far_side(&l.name) { RGBColor(160, 160, 170) } else { RGBColor(30, 30, 40) };
                match l.shape {
                    LinkShape::Box => {
                        let (hx, hz) = (0.5 * l.size[0], 0.5 * l.size[2]);
                        let corners: Vec<(f64, f64)> = [(hx, hz), (-hx, hz), (-hx, -hz), (hx, -hz)]
                            .iter()
                            .map(|&(x, z)| to_w(th, add(p, quat_rotate(q, [x, 0.0, z]))))
                            .collect();
                        chart.draw_series(std::iter::once(Polygon::new(
                            corners.clone(),
                            RGBColor(90, 105, 120).mix(0.8).filled(),
                        )))?;
                        let mut ring = corners.clone();
                        ring.extend(corners.first().copied());
                        chart.draw_series(std::iter::once(PathElement::new(ring, col.stroke_width(2))))?;
                    }
                    LinkShape::Cylinder => {
                        let half = scale(quat_rotate(q, [0.0, 0.0, 1.0]), 0.5 * l.size[2]);
                        let ends = vec![to_w(th, add(p, half)), to_w(th, add(p, scale(half, -1.0)))];
                        chart.draw_series(std::iter::once(PathElement::new(ends, col.stroke_width(4))))?;
                    }
                    LinkShape::Sphere => {
                        let col =
                            if far_side(&l.name) { RGBColor(230, 190, 140) } else { RGBColor(220, 130, 30) };
                        chart.draw_series(std::iter::once(Circle::new(to_w(th, p), 5, col.filled())))?;
                    }
                }
            }
            for foot in &f.feet {
                chart.draw_series(std::iter::once(Circle::new(to_w(th, *foot), 4, BLACK.filled())))?;
            }
            let green = RGBColor(20, 160, 40);
            for g in &f.grf {
                let tail = to_w(th, g.tail);
                let v = to_w(th, scale(g.force, M_PER_N));
                for piece in arrow(tail, v) {
                    chart.draw_series(std::iter::once(PathElement::new(piece, green.stroke_width(3))))?;
                }
            }
            if let Some(tr) = &f.thrust {
                let tail = to_w(th, tr.tail);
                let v = to_w(th, scale(tr.force, M_PER_N));
                for piece in arrow(tail, v) {
                    chart.draw_series(std::iter::once(PathElement::new(
                        piece,
                        RGBColor(30, 80, 230).stroke_width(3),
                    )))?;
                }
            }
        }
        Ok(())
    }
}
