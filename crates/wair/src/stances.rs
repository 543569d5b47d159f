//! Every stance of a run as CSV (`[output] stances`, `wair-cli simulate --stances`): which foot
//! slipped where and when, for a look at the log at that time — the summary keeps only the
//! three worst ([`crate::Summary::worst_stances`]).
//!
//! One row per stance, in the order they ended: leg (index and name), the terrain segment of the
//! touchdown and its angle, touchdown and lift-off time, the touchdown point (ball centre, S₀ —
//! the plant's frame, that of the first segment) and its arc length along the profile, the
//! largest and the final tangential displacement from it along the surface (the summary's slip),
//! the stance's peak friction-cone use, when the controller took the foot against its
//! touchdown ([`sim::StanceRecord::control_lag`], ms; empty for a contact it never took as a
//! stance), and its contact dropouts ([`sim::StanceRecord::dropouts`]). Measured in the plant
//! (truth), like every metric.
use crate::error::RunError;
use sim::{Metrics, Plant};
use std::fmt::Write as _;
use std::path::Path;
use wairlog::LEG_NAMES;

/// The CSV header.
pub const HEADER: &str = "leg,name,segment,angle_deg,t_start_s,t_end_s,touchdown_x_m,touchdown_y_m,\
touchdown_z_m,touchdown_arc_m,max_slip_mm,final_slip_mm,peak_cone_use,control_lag_ms,dropouts";

/// The stances of `metrics` (finished: [`Metrics::finish`]) on `plant`'s terrain as CSV text.
pub fn to_csv(metrics: &Metrics, plant: &Plant) -> String {
    let terrain = plant.terrain();
    let mut out = String::with_capacity(128 * (metrics.stances.len() + 1));
    out.push_str(HEADER);
    out.push('\n');
    for s in &metrics.stances {
        let angle = terrain.facets().get(s.segment).map_or(plant.slope(), |f| f.angle).to_degrees();
        let p = &s.touchdown;
        let arc = terrain.locate(p).s;
        let lag = s.control_lag.map_or(String::new(), |l| format!("{:.0}", l * 1e3));
        let _ = writeln!(
            out,
            "{},{},{},{:.3},{:.3},{:.3},{:.5},{:.5},{:.5},{:.5},{:.3},{:.3},{:.4},{},{}",
            s.leg,
            LEG_NAMES[s.leg % 4],
            s.segment,
            angle,
            s.t_start,
            s.t_end,
            p.x,
            p.y,
            p.z,
            arc,
            s.max_slip * 1e3,
            s.final_slip * 1e3,
            s.peak_cone_use,
            lag,
            s.dropouts
        );
    }
    out
}

/// Writes [`to_csv`] to `path` under the [`outfile`] policy (a regular file atomically).
///
/// # Errors
/// [`RunError::Stances`] naming the path if it cannot be written.
pub fn write(path: &Path, metrics: &Metrics, plant: &Plant) -> Result<(), RunError> {
    outfile::write(path, to_csv(metrics, plant).as_bytes()).map(|_| ()).map_err(RunError::Stances)
}
