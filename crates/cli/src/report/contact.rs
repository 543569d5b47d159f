//! Contact figures: normal vs tangential GRF with the friction cone (paper Fig. 5) and swing
//! leg-end trajectories in the slope frame (paper Fig. 6).

use plotters::coord::Shift;
use plotters::prelude::*;
use wairlog::LEG_NAMES;

use super::{
    axes, grid, leg_color, legend, note_missing, range, stride, DrawResult, Figure, Run, Skip, FONT,
};

/// Smallest normal force counted as a loaded stance contact (N), DESIGN §7.
pub(crate) const MIN_NORMAL_N: f64 = 0.5;
/// Most points drawn per leg and panel (keeps the SVG small).
const MAX_POINTS: usize = 1500;

/// One panel of the GRF figure.
struct GrfPanel {
    label: String,
    mu: f64,
    /// Per leg: (f_n, ‖f_t‖) of loaded stance samples (N).
    points: [Vec<(f64, f64)>; 4],
    /// Share of all loaded samples (not only the drawn ones) inside the cone.
    inside: f64,
    total: usize,
}

/// Paper Fig. 5: measured ‖f_t‖ against f_n at loaded stance feet, one panel per slope.
pub(crate) struct GrfCone {
    panels: Vec<GrfPanel>,
}

/// Prepares [`GrfCone`] from the runs with `/grf`.
pub(crate) fn grf_cone(runs: &[Run]) -> Result<GrfCone, Skip> {
    let (have, missing): (Vec<&Run>, Vec<&Run>) = runs.iter().partition(|r| r.log.grf.is_some());
    if have.is_empty() {
        return Err(Skip("no log has /grf".into()));
    }
    note_missing("grf_cone", "/grf", &missing);
    let panels = have
        .iter()
        .map(|r| {
            let s = r.log.grf.as_ref().map(|s| &s.samples[..]).unwrap_or(&[]);
            let mut all: [Vec<(f64, f64)>; 4] = Default::default();
            for sample in s {
                for (i, f) in sample.feet.iter().enumerate() {
                    if f.contact && f.normal >= MIN_NORMAL_N && f.tangential.is_finite() {
                        all[i].push((f.normal, f.tangential));
                    }
                }
            }
            let total: usize = all.iter().map(Vec::len).sum();
            let inside = all.iter().flatten().filter(|(n, t)| *t <= r.mu * n).count();
            let points = all.map(|v| {
                let k = stride(v.len(), MAX_POINTS);
                v.into_iter().step_by(k).collect()
            });
            GrfPanel {
                label: r.label.clone(),
                mu: r.mu,
                points,
                inside: if total > 0 { inside as f64 / total as f64 } else { f64::NAN },
                total,
            }
        })
        .collect();
    Ok(GrfCone { panels })
}

impl Figure for GrfCone {
    fn name(&self) -> &'static str {
        "grf_cone"
    }

    fn size(&self) -> (u32, u32) {
        let (rows, _) = grid(self.panels.len());
        (1000, if rows == 1 { 500 } else { 380 * rows as u32 })
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult<DB> {
        let root = root.titled("Measured GRF at stance feet vs friction cone", (FONT, 24))?;
        let (rows, cols) = grid(self.panels.len());
        let areas = root.split_evenly((rows, cols));
        for (p, area) in self.panels.iter().zip(areas.iter()) {
            let fn_max = p.points.iter().flatten().map(|q| q.0).fold(1.0, f64::max) * 1.05;
            let ft_max = p.points.iter().flatten().map(|q| q.1).fold(0.0, f64::max).max(p.mu * fn_max * 0.5);
            let caption = if p.total > 0 {
                format!("θ = {}: {:.1} % inside (μ = {})", p.label, 100.0 * p.inside, p.mu)
            } else {
                format!("θ = {}: no loaded stance sample", p.label)
            };
            let mut chart = ChartBuilder::on(area)
                .caption(caption, (FONT, 18))
                .margin(8)
                .x_label_area_size(40)
                .y_label_area_size(50)
                .build_cartesian_2d(0.0..fn_max, 0.0..ft_max * 1.05)?;
            // The cone line ends inside the view (plotters clamps points outside it).
            let fn_end = fn_max.min(ft_max * 1.05 / p.mu);
            axes(&mut chart, "normal force f_n (N)", "tangential ‖f_t‖ (N)", 14)?;
            for (i, pts) in p.points.iter().enumerate() {
                let c = leg_color(i);
                chart
                    .draw_series(pts.iter().map(|&q| Circle::new(q, 2, c.mix(0.5).filled())))?
                    .label(LEG_NAMES[i])
                    .legend(move |(x, y)| Circle::new((x + 10, y), 4, c.filled()));
            }
            let mu = p.mu;
            chart
                .draw_series(LineSeries::new([(0.0, 0.0), (fn_end, mu * fn_end)], BLACK.stroke_width(2)))?
                .label("cone ‖f_t‖ = μ f_n")
                .legend(|(x, y)| PathElement::new([(x, y), (x + 20, y)], BLACK.stroke_width(2)));
            legend(&mut chart, SeriesLabelPosition::UpperLeft, 14)?;
        }
        Ok(())
    }
}

/// One swing of one foot: (x − x_liftoff, z) in S (m).
type Swing = Vec<(f64, f64)>;

struct SwingPanel {
    label: String,
    swings: [Vec<Swing>; 4],
}

/// Paper Fig. 6: swing leg-end paths in the slope frame, x from lift-off vs height above the slope.
pub(crate) struct SwingPaths {
    panels: Vec<SwingPanel>,
}

/// Fewest samples for a swing to be drawn (shorter ones are contact chatter).
const MIN_SWING_SAMPLES: usize = 5;
/// Most swings drawn per foot and panel.
const MAX_SWINGS: usize = 12;

/// Splits the foot track of leg `leg` into swings (maximal runs of `contact == false`).
pub(crate) fn swings_of(s: &[wairlog::GrfSample], leg: usize) -> Vec<Swing> {
    let mut out = Vec::new();
    let mut cur: Option<(f64, Swing)> = None;
    for sample in s {
        let f = &sample.feet[leg];
        if f.contact {
            if let Some((_, sw)) = cur.take() {
                if sw.len() >= MIN_SWING_SAMPLES {
                    out.push(sw);
                }
            }
            continue;
        }
        let (x0, sw) = cur.get_or_insert_with(|| (f.position[0], Vec::new()));
        sw.push((f.position[0] - *x0, f.position[2]));
    }
    if let Some((_, sw)) = cur {
        if sw.len() >= MIN_SWING_SAMPLES {
            out.push(sw);
        }
    }
    out
}

/// Prepares [`SwingPaths`] from the runs with `/grf` (foot positions and contact flags).
pub(crate) fn swing_paths(runs: &[Run]) -> Result<SwingPaths, Skip> {
    let (have, missing): (Vec<&Run>, Vec<&Run>) = runs.iter().partition(|r| r.log.grf.is_some());
    if have.is_empty() {
        return Err(Skip("no log has /grf (foot positions)".into()));
    }
    note_missing("swing_paths", "/grf", &missing);
    let panels = have
        .iter()
        .map(|r| {
            let s = r.log.grf.as_ref().map(|s| &s.samples[..]).unwrap_or(&[]);
            let swings = std::array::from_fn(|leg| {
                let mut v = swings_of(s, leg);
                // The last swings: the gait has settled.
                let n = v.len();
                v.drain(..n.saturating_sub(MAX_SWINGS));
                v
            });
            SwingPanel { label: r.label.clone(), swings }
        })
        .collect();
    Ok(SwingPaths { panels })
}

impl Figure for SwingPaths {
    fn name(&self) -> &'static str {
        "swing_paths"
    }

    fn size(&self) -> (u32, u32) {
        let (rows, _) = grid(self.panels.len());
        (1000, if rows == 1 { 450 } else { 340 * rows as u32 })
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult<DB> {
        let root = root.titled("Swing leg-end paths in the slope frame S (from lift-off)", (FONT, 24))?;
        let (rows, cols) = grid(self.panels.len());
        let areas = root.split_evenly((rows, cols));
        let all = || self.panels.iter().flat_map(|p| p.swings.iter().flatten().flatten());
        let xr = range(all().map(|q| q.0).chain([0.0]));
        let zr = range(all().map(|q| q.1).chain([0.0]));
        // Head room for the legend.
        let zr = zr.start..zr.end + 0.35 * (zr.end - zr.start);
        for (p, area) in self.panels.iter().zip(areas.iter()) {
            let n: usize = p.swings.iter().map(Vec::len).sum();
            let mut chart = ChartBuilder::on(area)
                .caption(format!("θ = {} ({n} swings)", p.label), (FONT, 18))
                .margin(8)
                .x_label_area_size(40)
                .y_label_area_size(55)
                .build_cartesian_2d(xr.clone(), zr.clone())?;
            axes(&mut chart, "x along slope from lift-off (m)", "z normal to slope (m)", 14)?;
            chart
                .draw_series(LineSeries::new(
                    [(xr.start, 0.0), (xr.end, 0.0)],
                    RGBColor(120, 100, 80).stroke_width(3),
                ))?
                .label("slope surface z = 0")
                .legend(|(x, y)| {
                    PathElement::new([(x, y), (x + 20, y)], RGBColor(120, 100, 80).stroke_width(3))
                });
            for (leg, sws) in p.swings.iter().enumerate() {
                let c = leg_color(leg);
                for (k, sw) in sws.iter().enumerate() {
                    let series =
                        chart.draw_series(LineSeries::new(sw.iter().copied(), c.mix(0.6).stroke_width(2)))?;
                    if k == 0 {
                        series
                            .label(LEG_NAMES[leg])
                            .legend(move |(x, y)| PathElement::new([(x, y), (x + 20, y)], c.stroke_width(2)));
                    }
                }
            }
            legend(&mut chart, SeriesLabelPosition::UpperRight, 13)?;
        }
        Ok(())
    }
}
