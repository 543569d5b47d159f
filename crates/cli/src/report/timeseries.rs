//! Time plots: front-leg joint angles (paper Fig. 7) and torques (Fig. 8), and thrust over time
//! with the thrust share vs slope.

use plotters::coord::Shift;
use plotters::prelude::*;

use super::{
    axes, fmt_num, legend, note_missing, range, slope_color, stride, DrawResult, Figure, Run, Skip, FONT,
};

/// Most points per drawn line.
const MAX_POINTS: usize = 2500;

/// Which joint quantity to plot.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Quantity {
    /// Joint angle (rad).
    Angle,
    /// Applied joint torque (N·m).
    Torque,
}

/// Joints of a leg, as in [`wairlog::JOINT_NAMES`].
const JOINTS: [&str; 3] = ["frontal hip", "sagittal hip", "knee"];
/// The front legs (FR, FL) and their names.
const FRONT: [(usize, &str); 2] = [(0, "FR"), (1, "FL")];

/// `(t, value)` lines, one per run.
struct Line {
    label: String,
    color: RGBColor,
    points: Vec<(f64, f64)>,
}

/// Times (s) at or after `t_end − window` of a series (all of them without a window).
fn keep(t: &[f64], window: Option<f64>) -> usize {
    match (window, t.last()) {
        (Some(w), Some(&last)) => t.partition_point(|&x| x < last - w),
        _ => 0,
    }
}

/// Runs with their index in the slope-sorted list.
type Indexed<'a> = Vec<(usize, &'a Run)>;

/// The runs for which `has` holds, and the others.
fn split(runs: &[Run], has: impl Fn(&Run) -> bool) -> (Indexed<'_>, Indexed<'_>) {
    runs.iter().enumerate().partition(|(_, r)| has(r))
}

/// Paper Fig. 7 / 8: one panel per front-leg joint, one line per slope.
pub(crate) struct Joints {
    quantity: Quantity,
    /// `[leg][joint]` → lines.
    panels: [[Vec<Line>; 3]; 2],
}

/// Prepares [`Joints`] from the runs with `/joints`.
pub(crate) fn joints(runs: &[Run], quantity: Quantity, window: Option<f64>) -> Result<Joints, Skip> {
    let name = match quantity {
        Quantity::Angle => "front_joint_angles",
        Quantity::Torque => "front_joint_torques",
    };
    let (have, missing) = split(runs, |r| r.log.joints.is_some());
    if have.is_empty() {
        return Err(Skip("no log has /joints".into()));
    }
    note_missing(name, "/joints", &missing.iter().map(|(_, r)| *r).collect::<Vec<_>>());
    let mut panels: [[Vec<Line>; 3]; 2] = Default::default();
    for &(k, r) in &have {
        let Some(s) = r.log.joints.as_ref() else { continue };
        let t: Vec<f64> = s.t_s().collect();
        let i0 = keep(&t, window);
        let step = stride(t.len() - i0, MAX_POINTS);
        for (l, (leg, _)) in FRONT.iter().enumerate() {
            for (j, panel) in panels[l].iter_mut().enumerate() {
                let idx = 3 * leg + j;
                let points = (i0..t.len())
                    .step_by(step)
                    .map(|i| {
                        let smp = &s.samples[i];
                        (t[i], if quantity == Quantity::Angle { smp.angle[idx] } else { smp.torque[idx] })
                    })
                    .filter(|p| p.1.is_finite())
                    .collect();
                panel.push(Line {
                    label: format!("θ = {}", r.label),
                    color: slope_color(k, runs.len()),
                    points,
                });
            }
        }
    }
    Ok(Joints { quantity, panels })
}

impl Figure for Joints {
    fn name(&self) -> &'static str {
        match self.quantity {
            Quantity::Angle => "front_joint_angles",
            Quantity::Torque => "front_joint_torques",
        }
    }

    fn size(&self) -> (u32, u32) {
        (1000, 900)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult<DB> {
        let (title, unit) = match self.quantity {
            Quantity::Angle => ("Front-leg joint angles", "angle (rad)"),
            Quantity::Torque => ("Front-leg joint torques (applied)", "torque (N·m)"),
        };
        let root = root.titled(title, (FONT, 24))?;
        let areas = root.split_evenly((3, 2));
        let all_t = || self.panels.iter().flatten().flatten().flat_map(|l| l.points.iter().map(|p| p.0));
        let tr = range(all_t());
        let tr = tr.start.max(0.0)..tr.end;
        for j in 0..3 {
            for (l, (_, leg)) in FRONT.iter().enumerate() {
                let lines = &self.panels[l][j];
                let yr = range(lines.iter().flat_map(|l| l.points.iter().map(|p| p.1)));
                let mut chart = ChartBuilder::on(&areas[2 * j + l])
                    .caption(format!("{leg} {}", JOINTS[j]), (FONT, 17))
                    .margin(6)
                    .x_label_area_size(35)
                    .y_label_area_size(55)
                    .build_cartesian_2d(tr.clone(), yr)?;
                axes(&mut chart, "time (s)", unit, 13)?;
                for line in lines {
                    let c = line.color;
                    chart
                        .draw_series(LineSeries::new(line.points.iter().copied(), c.stroke_width(1)))?
                        .label(line.label.clone())
                        .legend(move |(x, y)| PathElement::new([(x, y), (x + 20, y)], c.stroke_width(2)));
                }
                if j == 0 && l == 0 {
                    legend(&mut chart, SeriesLabelPosition::UpperRight, 13)?;
                }
            }
        }
        Ok(())
    }
}

/// Thrust magnitude over time per slope, and thrust share vs slope.
pub(crate) struct Thrust {
    lines: Vec<Line>,
    /// (slope deg, mean thrust / weight in %).
    share: Vec<(f64, f64)>,
}

/// Prepares [`Thrust`] from the runs with `/thrust` (the share also from summaries alone).
pub(crate) fn thrust(runs: &[Run], window: Option<f64>) -> Result<Thrust, Skip> {
    let (have, missing) = split(runs, |r| r.log.thrust.is_some());
    let share: Vec<(f64, f64)> =
        runs.iter().filter_map(|r| r.thrust_share.map(|s| (r.slope_deg, 100.0 * s))).collect();
    if have.is_empty() && share.is_empty() {
        return Err(Skip("no log has /thrust and no summary gives thrust_share".into()));
    }
    note_missing("thrust", "/thrust", &missing.iter().map(|(_, r)| *r).collect::<Vec<_>>());
    let lines = have
        .iter()
        .filter_map(|&(k, r)| {
            let s = r.log.thrust.as_ref()?;
            let t: Vec<f64> = s.t_s().collect();
            let i0 = keep(&t, window);
            let step = stride(t.len() - i0, MAX_POINTS);
            let points = (i0..t.len()).step_by(step).map(|i| (t[i], s.samples[i].norm)).collect();
            Some(Line { label: format!("θ = {}", r.label), color: slope_color(k, runs.len()), points })
        })
        .collect();
    Ok(Thrust { lines, share })
}

impl Figure for Thrust {
    fn name(&self) -> &'static str {
        "thrust"
    }

    fn size(&self) -> (u32, u32) {
        (1000, 450)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult<DB> {
        let root = root.titled("Thrust", (FONT, 24))?;
        let (left, right) = root.split_horizontally(580);
        let tr = range(self.lines.iter().flat_map(|l| l.points.iter().map(|p| p.0)));
        let tr = tr.start.max(0.0)..tr.end;
        let ymax = self.lines.iter().flat_map(|l| l.points.iter().map(|p| p.1)).fold(1.0, f64::max) * 1.1;
        let mut chart = ChartBuilder::on(&left)
            .caption("thrust magnitude over time", (FONT, 18))
            .margin(8)
            .x_label_area_size(40)
            .y_label_area_size(55)
            .build_cartesian_2d(tr, 0.0..ymax)?;
        axes(&mut chart, "time (s)", "‖u_T‖ (N)", 14)?;
        for line in &self.lines {
            let c = line.color;
            chart
                .draw_series(LineSeries::new(line.points.iter().copied(), c.stroke_width(1)))?
                .label(line.label.clone())
                .legend(move |(x, y)| PathElement::new([(x, y), (x + 20, y)], c.stroke_width(2)));
        }
        if !self.lines.is_empty() {
            legend(&mut chart, SeriesLabelPosition::UpperLeft, 13)?;
        }
        let xr = range(self.share.iter().map(|p| p.0).chain([0.0]));
        // Room for the last point's label.
        let xr = xr.start..xr.end + 0.1 * (xr.end - xr.start);
        let smax = self.share.iter().map(|p| p.1).fold(10.0, f64::max) * 1.15;
        let mut chart = ChartBuilder::on(&right)
            .caption("mean thrust / weight", (FONT, 18))
            .margin(8)
            .x_label_area_size(40)
            .y_label_area_size(55)
            .build_cartesian_2d(xr, 0.0..smax)?;
        axes(&mut chart, "slope θ (deg)", "thrust share (%)", 14)?;
        let mut pts = self.share.clone();
        pts.sort_by(|a, b| a.0.total_cmp(&b.0));
        chart.draw_series(LineSeries::new(pts.iter().copied(), BLACK.stroke_width(2)))?;
        chart.draw_series(pts.iter().map(|&p| Circle::new(p, 5, RGBColor(214, 39, 40).filled())))?;
        chart.draw_series(pts.iter().map(|&(x, y)| {
            EmptyElement::at((x, y))
                + Text::new(
                    format!("{}%", fmt_num((y * 10.0).round() / 10.0)),
                    (8, -18),
                    (FONT, 14).into_font(),
                )
        }))?;
        Ok(())
    }
}
