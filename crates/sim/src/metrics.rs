//! Run metrics measured in the plant (DESIGN §7): friction-cone use of loaded contacts, foot slip
//! per stance, peak joint torques, thrust used.
use crate::plant::{Measurement, PlantInput};
use hrom::N_LEGS;
use nalgebra::Vector3;

/// Smallest normal force for which the friction-cone use is computed (N). Lighter contacts are
/// judged by slip instead.
pub const MIN_NORMAL_FORCE: f64 = 0.5;

/// Cone use from which a contact counts as at the friction limit (sliding or about to).
pub const CONE_LIMIT: f64 = 0.999;

/// One completed stance of one foot.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StanceRecord {
    /// Leg index.
    pub leg: usize,
    /// Touchdown time (s).
    pub t_start: f64,
    /// Lift-off time (s): the last step in contact.
    pub t_end: f64,
    /// Largest tangential (x, y of S) displacement of the foot from its touchdown point during the
    /// stance (m).
    pub max_slip: f64,
    /// Tangential displacement at lift-off (m).
    pub final_slip: f64,
    /// Peak friction-cone use during the stance (–), over loaded samples only.
    pub peak_cone_use: f64,
    /// Terrain segment of the touchdown.
    pub segment: usize,
    /// Touchdown point: the ball centre at the first step in contact, S (m).
    pub touchdown: Vector3<f64>,
    /// The controller's stance against the touchdown (s): when its stance flag for this leg
    /// (the flags passed to [`Metrics::update`]) rose, minus `t_start`. Positive: the controller
    /// took the foot after it was down — a touchdown seek waiting for its contact gate, or a
    /// foot that met the ground before its planned stance; negative: the stance control began
    /// before the foot was down (a foot landing late). Each rise of the flag is matched with the
    /// first contact it overlaps; `None` for every other contact: a swing foot's scuff that lifts
    /// off before the flag rises, a foot touching down again within a stance of the controller's
    /// already matched, or a foot already down at the run's start.
    pub control_lag: Option<f64>,
    /// Contact dropouts within the stance (–): the times the foot's contact came back after
    /// fewer contact-free steps than the stance release. A handful is a foot settling; a contact
    /// that drops out every other step is the plant's soft contact chattering at its solver
    /// substep (README, Known problems), and the stance's slip is then partly the plant's.
    pub dropouts: u32,
}

/// What a run did on one terrain segment (the COM over it, or a foot on it).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SegmentStats {
    /// Steps with the COM over the segment (–).
    pub steps: u64,
    /// Sum of the thrust magnitude over those steps (N).
    pub thrust_sum: f64,
    /// Loaded contact samples of feet on the segment (–).
    pub loaded: u64,
    /// Of those, at the friction limit (–).
    pub at_limit: u64,
    /// Largest slip of a stance that touched down on the segment (m).
    pub max_slip: f64,
}

#[derive(Debug, Clone, Copy, Default)]
struct OpenStance {
    t_start: f64,
    t_last: f64,
    segment: usize,
    touchdown: Vector3<f64>,
    max_slip: f64,
    last_slip: f64,
    peak_cone_use: f64,
    gap: usize,
    control_lag: Option<f64>,
    /// `control_lag` is settled (matched, or this contact cannot be matched any more).
    lag_settled: bool,
    dropouts: u32,
}

/// Accumulates the metrics of a run, one [`Metrics::update`] per physics step.
///
/// A stance starts at the first step with contact and ends after `release_steps` consecutive steps
/// without contact (so a one-step flicker of the solver's contact does not split a stance).
#[derive(Debug, Clone)]
pub struct Metrics {
    mu: f64,
    /// Per terrain segment its own μ where it has one (a friction patch); empty: `mu` everywhere.
    segment_mu: Vec<Option<f64>>,
    release_steps: usize,
    open: [Option<OpenStance>; N_LEGS],
    /// Completed stances, in order of lift-off.
    pub stances: Vec<StanceRecord>,
    /// Peak friction-cone use per leg over the run (–).
    pub peak_cone_use: [f64; N_LEGS],
    /// Peak |τ| per leg and joint (frontal, sagittal, knee) of the applied torques (N·m).
    pub peak_torque: [Vector3<f64>; N_LEGS],
    /// Peak thrust magnitude (N).
    pub peak_thrust: f64,
    /// Per terrain segment (one entry on a single slope; grows as the robot reaches segments).
    pub segments: Vec<SegmentStats>,
    /// Cone use of every loaded sample of a foot in contact (f_n ≥ [`MIN_NORMAL_FORCE`]), in
    /// order (for quantiles).
    pub cone_samples: Vec<f64>,
    /// Loaded contact samples at the friction limit (cone use ≥ [`CONE_LIMIT`]), by the
    /// controller's phase of the foot at that step ([`Metrics::update`]'s flags): `[swing,
    /// stance]`.
    pub at_limit: [u64; 2],
    thrust_sum: f64,
    samples: usize,
    /// Per leg: since when the controller's stance flag has been set (s), `None` while clear,
    /// and whether that rise has been matched with a contact.
    stance_flag: [Option<(f64, bool)>; N_LEGS],
}

impl Metrics {
    /// Metrics for friction coefficient `mu` (the plant's μ) and a stance release of
    /// `release_steps` contact-free steps (≥ 1).
    pub fn new(mu: f64, release_steps: usize) -> Self {
        Self {
            mu,
            segment_mu: Vec::new(),
            release_steps: release_steps.max(1),
            open: [None; N_LEGS],
            stances: Vec::new(),
            peak_cone_use: [0.0; N_LEGS],
            peak_torque: [Vector3::zeros(); N_LEGS],
            peak_thrust: 0.0,
            segments: vec![SegmentStats::default()],
            cone_samples: Vec::with_capacity(1 << 16),
            at_limit: [0; 2],
            thrust_sum: 0.0,
            samples: 0,
            stance_flag: [None; N_LEGS],
        }
    }

    /// Cone use on terrain segment `k` is computed with its own μ where `segment_mu[k]` is
    /// `Some` (a friction patch, [`crate::Terrain::with_friction_patch`]).
    pub fn with_segment_mu(mut self, segment_mu: Vec<Option<f64>>) -> Self {
        self.segment_mu = segment_mu;
        self
    }

    /// Adds one step: `m` the measurement after the step, `applied` the input that was applied,
    /// `planned_stance` the controller's stance flags at that step — the legs it controls as
    /// stance legs: the plan's contact flags, after the onboard touchdown seek's override where
    /// one runs (for [`Self::at_limit`] and [`StanceRecord::control_lag`]).
    #[allow(clippy::needless_range_loop)] // legs index parallel arrays
    pub fn update(&mut self, m: &Measurement, applied: &PlantInput, planned_stance: [bool; N_LEGS]) {
        let first = self.samples == 0;
        for (flag, &on) in self.stance_flag.iter_mut().zip(&planned_stance) {
            *flag = if on { Some(flag.unwrap_or((m.t, false))) } else { None };
        }
        self.samples += 1;
        let thrust = applied.thrust.norm();
        self.thrust_sum += thrust;
        self.peak_thrust = self.peak_thrust.max(thrust);
        let seg = self.segment(m.segment);
        seg.steps += 1;
        seg.thrust_sum += thrust;
        for leg in 0..N_LEGS {
            self.peak_torque[leg] =
                self.peak_torque[leg].zip_map(&applied.torque[leg], |a, b| a.max(b.abs()));
            let foot = &m.feet[leg];
            let mu = self.segment_mu.get(foot.segment).copied().flatten().unwrap_or(self.mu);
            let cu = foot.cone_use(mu);
            if let Some(c) = cu {
                self.peak_cone_use[leg] = self.peak_cone_use[leg].max(c);
            }
            if foot.contact {
                if let Some(c) = cu {
                    self.cone_samples.push(c);
                    let seg = self.segment(foot.segment);
                    seg.loaded += 1;
                    if c >= CONE_LIMIT {
                        seg.at_limit += 1;
                        self.at_limit[usize::from(planned_stance[leg])] += 1;
                    }
                }
                let s = self.open[leg].get_or_insert(OpenStance {
                    t_start: m.t,
                    segment: foot.segment,
                    touchdown: foot.position,
                    // down before the first step: its touchdown was not seen
                    lag_settled: first,
                    ..Default::default()
                });
                Self::match_lag(s, &mut self.stance_flag[leg]);
                // displacement along the local surface (x, y of S on a single slope)
                let dp = foot.position - s.touchdown;
                let n = &foot.surface_normal;
                s.last_slip =
                    if *n == Vector3::z() { dp.x.hypot(dp.y) } else { (dp - n * n.dot(&dp)).norm() };
                s.max_slip = s.max_slip.max(s.last_slip);
                s.peak_cone_use = s.peak_cone_use.max(cu.unwrap_or(0.0));
                s.t_last = m.t;
                if s.gap > 0 {
                    s.dropouts += 1;
                }
                s.gap = 0;
            } else if let Some(s) = self.open[leg].as_mut() {
                // a flag rising in a contact-free step of an open stance is still its own
                Self::match_lag(s, &mut self.stance_flag[leg]);
                s.gap += 1;
                if s.gap >= self.release_steps {
                    let s = *s;
                    self.open[leg] = None;
                    self.close(leg, &s);
                }
            }
        }
    }

    /// Matches an open stance with a rise of the controller's stance flag
    /// ([`StanceRecord::control_lag`]): the rise not yet matched to a contact, once.
    fn match_lag(s: &mut OpenStance, flag: &mut Option<(f64, bool)>) {
        if s.lag_settled {
            return;
        }
        if let Some((t0, matched)) = flag {
            if !*matched {
                s.control_lag = Some(*t0 - s.t_start);
                *matched = true;
            }
            // a rise matched before is an earlier contact's: this one is a touch within it
            s.lag_settled = true;
        }
    }

    fn segment(&mut self, k: usize) -> &mut SegmentStats {
        if self.segments.len() <= k {
            self.segments.resize(k + 1, SegmentStats::default());
        }
        &mut self.segments[k]
    }

    fn close(&mut self, leg: usize, s: &OpenStance) {
        let seg = self.segment(s.segment);
        seg.max_slip = seg.max_slip.max(s.max_slip);
        self.stances.push(StanceRecord {
            leg,
            t_start: s.t_start,
            t_end: s.t_last,
            max_slip: s.max_slip,
            final_slip: s.last_slip,
            peak_cone_use: s.peak_cone_use,
            segment: s.segment,
            touchdown: s.touchdown,
            control_lag: s.control_lag,
            dropouts: s.dropouts,
        });
    }

    /// [`StanceRecord::control_lag`] of the completed stances that have one (s), in order.
    pub fn control_lags(&self) -> Vec<f64> {
        self.stances.iter().filter_map(|s| s.control_lag).collect()
    }

    /// Closes the stances still open (call at the end of a run).
    pub fn finish(&mut self) {
        for leg in 0..N_LEGS {
            if let Some(s) = self.open[leg].take() {
                self.close(leg, &s);
            }
        }
    }

    /// Largest slip of any stance so far, open stances included (m).
    pub fn max_slip(&self) -> f64 {
        let closed = self.stances.iter().map(|s| s.max_slip);
        let open = self.open.iter().flatten().map(|s| s.max_slip);
        closed.chain(open).fold(0.0, f64::max)
    }

    /// Mean thrust magnitude over the steps (N).
    pub fn mean_thrust(&self) -> f64 {
        if self.samples == 0 {
            0.0
        } else {
            self.thrust_sum / self.samples as f64
        }
    }

    /// Share of the loaded contact samples at the friction limit (–).
    pub fn cone_limit_fraction(&self) -> f64 {
        (self.at_limit[0] + self.at_limit[1]) as f64 / self.cone_samples.len().max(1) as f64
    }

    /// Largest cone use of a loaded contact sample (–).
    pub fn max_cone_use(&self) -> f64 {
        self.cone_samples.iter().copied().fold(0.0, f64::max)
    }

    /// Largest applied |τ| over every joint (N·m).
    pub fn peak_torque_overall(&self) -> f64 {
        self.peak_torque.iter().map(|t| t.amax()).fold(0.0, f64::max)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cone_use_ignores_light_contacts() {
        let on_plane = |f: Vector3<f64>| {
            let mut foot = crate::measurement::FootState::default();
            foot.set_force(f, &Vector3::z());
            foot
        };
        assert_eq!(on_plane(Vector3::new(1.0, 0.0, 0.4)).cone_use(1.0), None);
        let c = on_plane(Vector3::new(3.0, 4.0, 10.0)).cone_use(1.0).unwrap();
        assert!((c - 0.5).abs() < 1e-15);
    }

    #[test]
    fn slip_is_tangential_displacement_during_contact() {
        let mut mt = Metrics::new(1.0, 2);
        let mut m = Measurement::default();
        let u = PlantInput::default();
        m.feet[0].contact = true;
        m.feet[0].position = Vector3::new(0.0, 0.0, 0.015);
        mt.update(&m, &u, [true; 4]);
        m.feet[0].position = Vector3::new(0.003, 0.004, 0.02);
        mt.update(&m, &u, [true; 4]);
        m.feet[0].contact = false;
        m.feet[0].position = Vector3::new(1.0, 0.0, 0.1);
        mt.update(&m, &u, [true; 4]);
        mt.update(&m, &u, [true; 4]);
        assert_eq!(mt.stances.len(), 1);
        assert!((mt.stances[0].max_slip - 0.005).abs() < 1e-15);
    }

    /// Metrics (stance release `release` steps) over steps k = 1..=n at 1 ms: the feet in
    /// contact `contact(k)`, the controller's stance flags `flags(k)`; finished.
    fn steps(
        release: usize,
        n: usize,
        contact: impl Fn(usize) -> [bool; N_LEGS],
        flags: impl Fn(usize) -> [bool; N_LEGS],
    ) -> Metrics {
        let mut mt = Metrics::new(1.0, release);
        let mut m = Measurement::default();
        for k in 1..=n {
            m.t = k as f64 * 1e-3;
            for (foot, c) in m.feet.iter_mut().zip(contact(k)) {
                foot.contact = c;
            }
            mt.update(&m, &PlantInput::default(), flags(k));
        }
        mt.finish();
        mt
    }

    /// Leg 0 touches down at 3 ms and the controller takes it at 7 ms (+4 ms); leg 1's stance
    /// control begins at 1 ms and its foot lands at 6 ms (−5 ms), lifts off at 8 ms for four
    /// steps (longer than the release) and lands again within the same stance of the
    /// controller's (no lag: a re-contact); leg 2 scuffs the ground at 2–3 ms in swing (none);
    /// leg 3 is down from the first step (none: its touchdown was not seen).
    #[test]
    fn control_lag_is_the_controllers_stance_against_the_touchdown() {
        let contact = |k: usize| [k >= 3, (6..=8).contains(&k) || k >= 13, (2..=3).contains(&k), true];
        let mt = steps(2, 16, contact, |k| [k >= 7, k >= 1, false, true]);
        let lags = |leg: usize| -> Vec<Option<f64>> {
            let mut v: Vec<_> = mt.stances.iter().filter(|s| s.leg == leg).collect();
            v.sort_by(|a, b| a.t_start.total_cmp(&b.t_start));
            v.iter().map(|s| s.control_lag.map(|l| (l * 1e6).round() / 1e3)).collect()
        };
        assert_eq!(lags(0), vec![Some(4.0)]);
        assert_eq!(lags(1), vec![Some(-5.0), None]);
        assert_eq!(lags(2), vec![None]);
        assert_eq!(lags(3), vec![None]);
        let mut all = mt.control_lags();
        all.sort_by(f64::total_cmp);
        assert_eq!(all.len(), 2);
    }

    /// A contact that drops out for fewer steps than the release (3) keeps its stance and counts
    /// each return: leg 0 chatters (off every other step, 5 times), leg 1 lifts off once for
    /// the release and lands again (a new stance, no dropout), leg 2 stands throughout, leg 3
    /// is off for two steps, the longest gap that still counts.
    #[test]
    fn dropouts_count_the_contact_returns_within_a_stance() {
        let contact = |k: usize| {
            [!(3..=11).contains(&k) || k % 2 == 0, !(5..=7).contains(&k), true, !(6..=7).contains(&k)]
        };
        let mt = steps(3, 16, contact, |_| [true; N_LEGS]);
        let of = |leg: usize| -> Vec<u32> {
            let mut v: Vec<_> = mt.stances.iter().filter(|s| s.leg == leg).collect();
            v.sort_by(|a, b| a.t_start.total_cmp(&b.t_start));
            v.iter().map(|s| s.dropouts).collect()
        };
        assert_eq!(of(0), vec![5]);
        assert_eq!(of(1), vec![0, 0]);
        assert_eq!(of(2), vec![0]);
        assert_eq!(of(3), vec![1]);
    }

    /// A flag that rises while an open stance's foot is briefly off the ground (fewer steps than
    /// the release) is matched with its time of rising, not the next contact step's.
    #[test]
    fn control_lag_takes_a_flag_rising_in_a_contact_gap() {
        let mt = steps(
            3,
            12,
            |k| [(2..=4).contains(&k) || k >= 7, false, false, false],
            |k| [k >= 5, false, false, false],
        );
        assert_eq!(mt.stances.len(), 1);
        let lag = mt.stances[0].control_lag.unwrap();
        assert!((lag - 3e-3).abs() < 1e-12, "{lag}");
    }
}
