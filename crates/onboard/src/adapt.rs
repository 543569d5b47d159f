//! The controller's answers to what the world does to it (TOML `[adaptation]`): values the
//! planner gets at every MPC tick instead of its configured ones.
//!
//! - **Friction adaptation** ([`FrictionAdapter`]). A stance foot that slides is seen by the
//!   body filter: its contact point moves against the filter's predicted body velocity
//!   ([`crate::Estimate::foot_speed`], what the standing gate tests). A fully trusted stance foot
//!   reading more than `slip_speed` for `slip_time_s` is a slip; each slip lowers μ_plan by the
//!   factor `decrease` (at most once per `hold_s`, the time the planner needs to answer: a tick,
//!   the computational delay and a few steps), down to `mu_min`. After `recover_after_s` without
//!   a slip μ_plan rises back towards its configured value at `recover_rate` per second. The
//!   planner keeps the friction cones at μ_plan, so thrust takes over what the feet can no
//!   longer carry.
//! - **Thrust fault** ([`ThrustLimit`]). When the propulsion unit reports a capacity loss (a fan
//!   out: its ESC telemetry), the planner's T_max becomes `capacity · T_max · thrust_margin`, so
//!   the plans ask the fans only for what they can still give.
//!
//! Each is switched by its own `enabled` flag; friction adaptation acts only with thrusters on
//! ([`crate::OnboardSettings::thrust`]). With nothing to answer — no slip, no fault — the
//! values are the configured ones exactly, and the planner's numbers do not change.
use crate::error::{check_range, OnboardError};
use crate::estimator::Estimate;
use hrom::N_LEGS;
use serde::{Deserialize, Serialize};

/// Friction adaptation settings (`[adaptation.friction]`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct FrictionAdaptSettings {
    /// On. Default true.
    pub enabled: bool,
    /// A fully trusted stance foot moving faster than this against the filter slips (m/s).
    /// Measured at 45° with the default sensors: a standing foot reads at most 0.12 m/s
    /// (p99 0.09), a sliding one 0.3–1.5 m/s. Range [1e-6, 10]. Default 0.25.
    pub slip_speed: f64,
    /// ... for this long without interruption (s). Range [0, 1]. Default 0.01.
    pub slip_time_s: f64,
    /// μ_plan × this at each slip (–). Range [0.001, 0.999]. Default 0.85.
    pub decrease: f64,
    /// Shortest time between two decreases (s). Range [0, 10]. Default 0.1.
    pub hold_s: f64,
    /// Lowest μ_plan (–). Range [0.001, 10]. Default 0.2.
    pub mu_min: f64,
    /// Time without a slip before μ_plan rises back (s). Range [0, 600]. Default 2.
    pub recover_after_s: f64,
    /// Rate at which it rises back to the configured μ_plan (1/s). Range [0, 10]. Default 0.02.
    pub recover_rate: f64,
}

impl Default for FrictionAdaptSettings {
    fn default() -> Self {
        Self {
            enabled: true,
            slip_speed: 0.25,
            slip_time_s: 0.01,
            decrease: 0.85,
            hold_s: 0.1,
            mu_min: 0.2,
            recover_after_s: 2.0,
            recover_rate: 0.02,
        }
    }
}

/// Settings of the controller's answers (TOML `[adaptation]`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct AdaptSettings {
    /// Slip detection and online μ_plan.
    pub friction: FrictionAdaptSettings,
    /// A reported thrust fault lowers the planner's T_max. Default true.
    pub thrust_fault: bool,
    /// The planner's T_max after a fault, as a share of the capacity left (–). Range
    /// [0.001, 1]. Default 0.95.
    pub thrust_margin: f64,
}

impl Default for AdaptSettings {
    fn default() -> Self {
        Self { friction: FrictionAdaptSettings::default(), thrust_fault: true, thrust_margin: 0.95 }
    }
}

impl AdaptSettings {
    /// Both answers off.
    pub fn off() -> Self {
        let mut s = Self::default();
        s.friction.enabled = false;
        s.thrust_fault = false;
        s
    }

    /// Checks every entry; the error names the field.
    pub fn validate(&self) -> Result<(), OnboardError> {
        let f = &self.friction;
        check_range("adaptation.friction.slip_speed", f.slip_speed, 1e-6, 10.0)?;
        check_range("adaptation.friction.slip_time_s", f.slip_time_s, 0.0, 1.0)?;
        check_range("adaptation.friction.decrease", f.decrease, 1e-3, 0.999)?;
        check_range("adaptation.friction.hold_s", f.hold_s, 0.0, 10.0)?;
        check_range("adaptation.friction.mu_min", f.mu_min, 1e-3, 10.0)?;
        check_range("adaptation.friction.recover_after_s", f.recover_after_s, 0.0, 600.0)?;
        check_range("adaptation.friction.recover_rate", f.recover_rate, 0.0, 10.0)?;
        check_range("adaptation.thrust_margin", self.thrust_margin, 1e-3, 1.0)
    }
}

/// Slip detection and the online μ_plan (module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrictionAdapter {
    s: FrictionAdaptSettings,
    nominal: f64,
    mu: f64,
    slip_for: [f64; N_LEGS],
    last_decrease: f64,
    last_slip: f64,
    t_prev: Option<f64>,
    slips: u32,
    mu_low: f64,
}

impl FrictionAdapter {
    /// An adapter around the configured μ_plan `nominal` (–).
    pub fn new(s: FrictionAdaptSettings, nominal: f64) -> Self {
        Self {
            s,
            nominal,
            mu: nominal,
            slip_for: [0.0; N_LEGS],
            last_decrease: f64::NEG_INFINITY,
            last_slip: f64::NEG_INFINITY,
            t_prev: None,
            slips: 0,
            mu_low: nominal,
        }
    }

    /// One estimator step: the slip test on `est`'s trusted stance feet, then μ_plan lowered on
    /// a slip or raised back after a quiet spell. Disabled: nothing changes.
    pub fn update(&mut self, est: &Estimate) {
        if !self.s.enabled || !est.ready {
            self.t_prev = Some(est.t);
            return;
        }
        let t = est.t;
        let dt = self.t_prev.map_or(0.0, |tp| (t - tp).max(0.0));
        self.t_prev = Some(t);
        let mut slipping = false;
        for leg in 0..N_LEGS {
            if est.trust[leg] >= 1.0 - 1e-9 && est.foot_speed[leg] > self.s.slip_speed {
                self.slip_for[leg] += dt;
                slipping |= self.slip_for[leg] >= self.s.slip_time_s - 1e-12;
            } else {
                self.slip_for[leg] = 0.0;
            }
        }
        if slipping {
            self.last_slip = t;
            if t - self.last_decrease >= self.s.hold_s - 1e-12 {
                self.mu = (self.mu * self.s.decrease).max(self.s.mu_min.min(self.nominal));
                self.mu_low = self.mu_low.min(self.mu);
                self.last_decrease = t;
                self.slips += 1;
            }
        } else if self.mu < self.nominal && t - self.last_slip >= self.s.recover_after_s {
            self.mu = (self.mu + self.s.recover_rate * dt).min(self.nominal);
        }
    }

    /// μ_plan to plan with now (–).
    pub fn mu(&self) -> f64 {
        self.mu
    }

    /// The lowest μ_plan so far (–).
    pub fn mu_lowest(&self) -> f64 {
        self.mu_low
    }

    /// Slips that lowered μ_plan so far.
    pub fn slips(&self) -> u32 {
        self.slips
    }
}

/// The planner's thrust limit after a reported fault (module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ThrustLimit {
    enabled: bool,
    margin: f64,
    nominal: f64,
    capacity: f64,
}

impl ThrustLimit {
    /// Around the configured T_max `nominal` (N).
    pub fn new(s: &AdaptSettings, nominal: f64) -> Self {
        Self { enabled: s.thrust_fault, margin: s.thrust_margin, nominal, capacity: 1.0 }
    }

    /// The propulsion unit reports the share of its thrust still available (–, clamped to [0, 1]).
    pub fn report(&mut self, capacity: f64) {
        self.capacity = capacity.clamp(0.0, 1.0);
    }

    /// The share reported last (1 without a fault).
    pub fn capacity(&self) -> f64 {
        self.capacity
    }

    /// T_max to plan with now (N): the configured one, or after a reported fault (when enabled)
    /// `capacity · T_max · margin`, at least 1 % of T_max (the planner keeps thrust as a decision).
    pub fn thrust_max(&self) -> f64 {
        if self.enabled && self.capacity < 1.0 {
            (self.nominal * self.capacity * self.margin).max(0.01 * self.nominal)
        } else {
            self.nominal
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn est(t: f64, speed: f64) -> Estimate {
        Estimate {
            t,
            ready: true,
            trust: [1.0, 0.0, 0.0, 1.0],
            foot_speed: [speed, 0.0, 0.0, 0.02],
            ..Default::default()
        }
    }

    #[test]
    fn slips_lower_mu_and_quiet_raises_it_back() {
        let mut a = FrictionAdapter::new(FrictionAdaptSettings::default(), 0.7);
        // a standing foot's noise: nothing happens, the value is the configured one exactly
        for k in 0..2000 {
            a.update(&est(k as f64 * 1e-3, 0.12));
        }
        assert_eq!((a.mu(), a.slips()), (0.7, 0));
        // a slide of 0.3 s: one decrease per hold (0.1 s), the first after slip_time
        let mut t = 2.0;
        for _ in 0..300 {
            t += 1e-3;
            a.update(&est(t, 0.5));
        }
        assert_eq!(a.slips(), 3);
        assert!((a.mu() - 0.7 * 0.85f64.powi(3)).abs() < 1e-12);
        let low = a.mu();
        // 2 s quiet: no change; then 0.02 per second
        for _ in 0..2000 {
            t += 1e-3;
            a.update(&est(t, 0.0));
        }
        assert!((a.mu() - low).abs() < 1e-3, "{}", a.mu());
        for _ in 0..5000 {
            t += 1e-3;
            a.update(&est(t, 0.0));
        }
        assert!((a.mu() - (low + 0.1)).abs() < 2e-3, "{} vs {}", a.mu(), low + 0.1);
        assert_eq!(a.mu_lowest(), low);
        // a foot in swing (trust 0) never slips
        let mut b = FrictionAdapter::new(FrictionAdaptSettings::default(), 0.7);
        for k in 0..500 {
            let mut e = est(k as f64 * 1e-3, 0.0);
            e.foot_speed[1] = 3.0;
            b.update(&e);
        }
        assert_eq!(b.slips(), 0);
        // disabled: never changes
        let mut c = FrictionAdapter::new(FrictionAdaptSettings { enabled: false, ..Default::default() }, 0.7);
        for k in 0..500 {
            c.update(&est(k as f64 * 1e-3, 2.0));
        }
        assert_eq!(c.mu(), 0.7);
        // the floor
        let mut d = FrictionAdapter::new(FrictionAdaptSettings::default(), 0.7);
        for k in 0..20_000 {
            d.update(&est(k as f64 * 1e-3, 2.0));
        }
        assert_eq!(d.mu(), 0.2);
    }

    #[test]
    fn thrust_limit_follows_the_report() {
        let s = AdaptSettings::default();
        let mut l = ThrustLimit::new(&s, 78.48);
        assert_eq!(l.thrust_max(), 78.48);
        l.report(0.75);
        assert!((l.thrust_max() - 78.48 * 0.75 * 0.95).abs() < 1e-12);
        let mut off = ThrustLimit::new(&AdaptSettings::off(), 78.48);
        off.report(0.5);
        assert_eq!(off.thrust_max(), 78.48);
        let e = AdaptSettings { thrust_margin: 0.0, ..Default::default() }.validate().unwrap_err();
        assert!(matches!(e, OnboardError::OutOfRange { field: "adaptation.thrust_margin", .. }), "{e:?}");
    }
}
