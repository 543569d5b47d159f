//! The closed loop's hooks for `[disturbances]` (DESIGN §6: the simulated world) and what the
//! controller did about them (`[adaptation]`, [`onboard::adapt`]).
//!
//! - `World`: the world's side of a physics step — pushes and the actuator model of
//!   [`sim::Disturbances`] between the controller's command and the plant, and the propulsion
//!   unit's fault report to the controller.
//! - `PlanTiming`: the MPC computer's side — extra computational delay, tick jitter and
//!   dropped ticks ([`sim::TimingFault`]): a collected plan reaches the legs later, or never.
//! - [`Robustness`]: the summary's record of both.
//!
//! With an empty `[disturbances]` every hook returns at once and the run is bit-identical to
//! one without them.
use crate::controller::Controller;
use colloc::Plan;
use serde::{Deserialize, Serialize};
use sim::noise::Gaussian;
use sim::{Disturbances, Plant, PlantInput, TimingFault};

/// The world's side of a step.
pub(crate) struct World {
    d: Disturbances,
    reported: bool,
}

impl World {
    /// The disturbances of the scenario for its seed.
    pub(crate) fn new(cfg: &sim::DisturbanceConfig, seed: u64) -> Result<Self, sim::SimError> {
        Ok(Self { d: Disturbances::new(cfg, seed)?, reported: false })
    }

    /// What the plant gets for the controller's command `cmd` this step (pushes set on the
    /// plant, actuator faults applied); a thrust fault is reported to `ctl` once, when it occurs.
    pub(crate) fn actuate(
        &mut self,
        plant: &mut Plant,
        cmd: &PlantInput,
        ctl: &mut Controller,
    ) -> PlantInput {
        if self.d.is_nominal() {
            return *cmd;
        }
        if !self.reported {
            if let Some(c) = self.d.reported_thrust_capacity(plant.time()) {
                ctl.report_thrust_capacity(c);
                self.reported = true;
            }
        }
        self.d.actuate(plant, cmd)
    }

    /// The pushes as resolved for the run: `[t_start_s, t_end_s, f_x, f_y, f_z]` (S frame, N).
    fn pushes(&self) -> Vec<[f64; 5]> {
        self.d.pushes().iter().map(|p| [p.t0, p.t1, p.force.x, p.force.y, p.force.z]).collect()
    }
}

/// Seed offset of the MPC timing stream.
const TIMING_SALT: u64 = 0x71C4_0D20_9B1E_0017;

/// A plan waiting to reach the legs.
struct Queued {
    due: u64,
    plan: Plan,
    slope: f64,
    t_tick: f64,
}

/// The MPC computer's side: when a collected plan reaches the legs (module docs).
pub(crate) struct PlanTiming {
    cfg: TimingFault,
    rng: Gaussian,
    extra_steps: u64,
    jitter_steps: f64,
    queue: Vec<Queued>,
    pool: Vec<Plan>,
    out: Option<Queued>,
    dropped: u64,
    delayed: u64,
}

impl PlanTiming {
    /// The timing of `cfg` at physics step `dt` (s) for the run of `seed`.
    pub(crate) fn new(cfg: &TimingFault, seed: u64, dt: f64) -> Self {
        Self {
            cfg: *cfg,
            rng: Gaussian::new(seed ^ TIMING_SALT),
            extra_steps: (cfg.extra_delay_s / dt).round() as u64,
            jitter_steps: cfg.tick_jitter_s / dt,
            queue: Vec::new(),
            pool: Vec::new(),
            out: None,
            dropped: 0,
            delayed: 0,
        }
    }

    /// A plan computed at the tick of time `t_tick` (s), collected at physics step `now`, with
    /// the slope to activate it on: `true` if it reaches the legs at once (no timing fault, or
    /// this plan's delay rounds to zero); else it is queued ([`Self::due`]) or dropped.
    pub(crate) fn arrive(&mut self, plan: &Plan, slope: f64, now: u64, t_tick: f64) -> bool {
        if self.cfg.is_none() {
            return true;
        }
        // two draws per tick whatever the settings, so that one fault does not move another's
        let (u_drop, u_jitter) = (self.rng.uniform(), self.rng.uniform());
        if u_drop < self.cfg.drop_rate {
            self.dropped += 1;
            return false;
        }
        let delay = self.extra_steps + (self.jitter_steps * u_jitter).round() as u64;
        if delay == 0 {
            // newer than everything queued: those are superseded
            self.recycle_queue();
            return true;
        }
        let mut p = self.pool.pop().unwrap_or_else(|| plan.clone());
        crate::delayed_mpc::copy_plan(&mut p, plan);
        self.queue.push(Queued { due: now + delay, plan: p, slope, t_tick });
        self.delayed += 1;
        false
    }

    fn recycle_queue(&mut self) {
        for q in self.queue.drain(..) {
            self.pool.push(q.plan);
        }
    }

    /// The plan that reaches the legs at physics step `now`, with its slope and tick time: the
    /// newest queued one that is due (older ones are superseded and dropped from the queue).
    pub(crate) fn due(&mut self, now: u64) -> Option<(&Plan, f64, f64)> {
        if self.queue.is_empty() {
            return None;
        }
        let i = self.queue.iter().rposition(|q| q.due <= now)?;
        if let Some(old) = self.out.take() {
            self.pool.push(old.plan);
        }
        let mut taken = self.queue.drain(..=i).collect::<Vec<_>>();
        let newest = taken.pop()?;
        for q in taken {
            self.pool.push(q.plan);
        }
        let q = self.out.insert(newest);
        Some((&q.plan, q.slope, q.t_tick))
    }
}

/// What the disturbances did and what the controller answered (summary `robustness`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(default)]
pub struct Robustness {
    /// Whether any `[disturbances]` entry was set.
    pub disturbed: bool,
    /// The plant's true total mass (kg): the model's unless a model error changes it.
    pub true_mass_kg: f64,
    /// Pushes as applied: `[t_start_s, t_end_s, f_x, f_y, f_z]` (s, s, N in S).
    pub pushes: Vec<[f64; 5]>,
    /// Slips the friction adaptation answered (each lowered μ_plan) (–).
    pub slips_detected: u32,
    /// μ_plan the planner had at the end (–).
    pub mu_plan_final: f64,
    /// The lowest μ_plan of the run (–).
    pub mu_plan_lowest: f64,
    /// T_max the planner had at the end (N).
    pub thrust_max_plan_final: f64,
    /// MPC plans that never reached the legs (dropped ticks) (–).
    pub plans_dropped: u64,
    /// MPC plans that reached the legs late (extra delay, jitter) (–).
    pub plans_delayed: u64,
}

impl Robustness {
    /// The record of a finished run.
    pub(crate) fn record(
        sc: &crate::Scenario,
        plant: &Plant,
        world: &World,
        timing: Option<&PlanTiming>,
        ctl: &Controller,
    ) -> Self {
        let (mu_final, mu_low, slips, thrust) = match ctl.kf() {
            Some(k) if sc.estimator == crate::Estimator::Kf => {
                let a = k.onboard.friction_adapter();
                (a.mu(), a.mu_lowest(), a.slips(), k.onboard.planner_thrust_max())
            }
            _ => (sc.mu_plan, sc.mu_plan, 0, sc.mpc_settings(plant.params()).problem.thrust_max),
        };
        Self {
            disturbed: !sc.disturbances.is_nominal(),
            true_mass_kg: plant.total_mass(),
            pushes: world.pushes(),
            slips_detected: slips,
            mu_plan_final: mu_final,
            mu_plan_lowest: mu_low,
            thrust_max_plan_final: if sc.thrust { thrust } else { 0.0 },
            plans_dropped: timing.map_or(0, |t| t.dropped),
            plans_delayed: timing.map_or(0, |t| t.delayed),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn plan(tag: f64) -> Plan {
        let mut p = colloc::Mpc::new(
            hrom::Model::new(hrom::Params::husky(), 0.0).unwrap(),
            crate::Scenario::default().mpc_settings(&hrom::Params::husky()),
        )
        .unwrap()
        .plan()
        .clone();
        p.t[0] = tag;
        p
    }

    /// Extra delay holds a plan back by its steps; a newer due plan supersedes older queued ones;
    /// no fault: every plan passes at once.
    #[test]
    fn delayed_plans_arrive_in_order_and_newer_ones_win() {
        let p1 = plan(1.0);
        let p2 = plan(2.0);
        let mut none = PlanTiming::new(&TimingFault::default(), 0, 1e-3);
        assert!(none.arrive(&p1, 0.1, 20, 0.0) && none.due(20).is_none());
        let cfg = TimingFault { extra_delay_s: 0.02, ..Default::default() };
        let mut t = PlanTiming::new(&cfg, 0, 1e-3);
        assert!(!t.arrive(&p1, 0.1, 20, 0.0));
        assert!(t.due(39).is_none());
        assert!(!t.arrive(&p2, 0.2, 40, 0.0));
        let (p, s, _) = t.due(40).unwrap();
        assert_eq!((p.t[0], s), (1.0, 0.1));
        assert!(t.due(59).is_none());
        assert_eq!(t.due(60).unwrap().0.t[0], 2.0);
        // jitter can overtake: a plan due before an older one drops the older
        let mut t = PlanTiming::new(&cfg, 0, 1e-3);
        t.arrive(&p1, 0.1, 20, 0.0);
        t.arrive(&p2, 0.2, 40, 0.0);
        assert_eq!(t.due(100).unwrap().0.t[0], 2.0);
        assert!(t.due(200).is_none());
        // drops: about the configured share
        let mut t = PlanTiming::new(&TimingFault { drop_rate: 0.3, ..Default::default() }, 5, 1e-3);
        let passed = (0..1000).filter(|&k| t.arrive(&p1, 0.0, k, 0.0)).count();
        assert!((650..750).contains(&passed), "{passed}");
        assert_eq!(t.dropped as usize, 1000 - passed);
    }
}
