//! Plans (knots + interpolation) and their reports.

use hrom::layout;
use hrom::{Input, State, N_LEGS};
use nalgebra::Vector3;

/// How an SCP run ended. An outcome, not an error: the best plan found is always returned.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
pub enum ScpStatus {
    /// Max nonlinear defect and foot error ≤ `defect_tol`, virtual control ≤ `virtual_tol` and
    /// the predicted reduction of the penalised cost is below `opt_tol`.
    Converged,
    /// The penalised problem is stationary but virtual control (dynamics or foot constraints
    /// violated) remains: the constraints cannot be met, e.g. a slope steeper than atan(μ)
    /// without thrust.
    Infeasible,
    /// The iteration cap was reached (the normal outcome of a bounded MPC tick).
    #[default]
    MaxIterations,
    /// The trust region shrank below `trust_min` without an acceptable step.
    TrustRegionCollapsed,
    /// Clarabel did not return a solution (numerical error, iteration cap or a certificate).
    QpFailed,
}

impl ScpStatus {
    /// Stable snake-case name (for logs and JSON).
    pub fn as_str(&self) -> &'static str {
        match self {
            ScpStatus::Converged => "converged",
            ScpStatus::Infeasible => "infeasible",
            ScpStatus::MaxIterations => "max_iterations",
            ScpStatus::TrustRegionCollapsed => "trust_region_collapsed",
            ScpStatus::QpFailed => "qp_failed",
        }
    }
}

/// Statistics of one SCP run (open-loop solve or one MPC tick).
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct PlanReport {
    /// How the run ended.
    pub status: ScpStatus,
    /// SCP iterations (QP solves) in this run.
    pub scp_iterations: usize,
    /// Clarabel solves in this run (SCP iterations plus second-order corrections).
    pub qp_solves: usize,
    /// Clarabel interior-point iterations summed over the run.
    pub qp_iterations: u32,
    /// Max over intervals of `|x_k+1 − x_k − h (f_k + 4 f_c + f_k+1)/6|` over the 33 vector
    /// state entries and the 3 tangent-space rotation entries (what the SCP drives to zero); for
    /// the torso transcription over its 9 vector entries and 3 rotation entries.
    pub max_defect: f64,
    /// The same over all 42 entries of the paper's `vec(R)` form (torso: its 18 entries),
    /// including the 6 components normal to SO(3) (Hermite–Simpson drift off the manifold;
    /// reported, not constrained).
    pub max_defect_full: f64,
    /// Max foot-constraint error at the knots (m).
    pub max_foot_error: f64,
    /// Max |ν| of the last QP (virtual control).
    pub max_virtual_control: f64,
    /// Max friction-cone use `‖(u_gx, u_gy)‖ / (μ_plan u_gz)` over stance knots (u_gz > 1 mN).
    pub max_cone_use: f64,
    /// Time-averaged thrust magnitude over the horizon (N, trapezoid over knots).
    pub mean_thrust_n: f64,
    /// Peak thrust magnitude at the knots (N).
    pub peak_thrust_n: f64,
    /// Tracking and effort cost of the plan.
    pub cost: f64,
    /// Final trust radius.
    pub trust_radius: f64,
    /// Wall time of the run (s), measured outside the QP for reporting only.
    pub solve_time_s: f64,
}

/// A plan sampled at one time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlanSample {
    /// State on the cubic Hermite interpolant (paper Eq. 13), `R` re-orthonormalised.
    pub x: State,
    /// Input, linear between knots: `u_L` (joint acceleration refs), `u_g` per leg, `u_T`.
    pub u: Input,
    /// Contact schedule at this time (true = stance), legs 0 FR, 1 FL, 2 HR, 3 HL.
    pub stance: [bool; N_LEGS],
}

impl PlanSample {
    /// Planned ground reaction force on foot `leg` (S frame, N); zero in swing.
    pub fn grf(&self, leg: usize) -> Vector3<f64> {
        layout::grf(&self.u, leg)
    }

    /// Planned thrust `u_T` (S frame, N).
    pub fn thrust(&self) -> Vector3<f64> {
        layout::thrust(&self.u)
    }

    /// Planned leg coordinates `(φ, γ, r)` of `leg` (rad, rad, m).
    pub fn leg_q(&self, leg: usize) -> Vector3<f64> {
        layout::leg_q(&self.x, leg)
    }

    /// Planned leg rates `(φ̇, γ̇, ṙ)` of `leg`.
    pub fn leg_qd(&self, leg: usize) -> Vector3<f64> {
        layout::leg_qd(&self.x, leg)
    }

    /// Planned leg accelerations `u_L` of `leg`.
    pub fn leg_accel(&self, leg: usize) -> Vector3<f64> {
        layout::leg_accel(&self.u, leg)
    }
}

impl Default for PlanSample {
    fn default() -> Self {
        Self { x: State::zeros(), u: Input::zeros(), stance: [false; N_LEGS] }
    }
}

/// A trajectory on the knots with the data to interpolate it.
#[derive(Debug, Clone, PartialEq)]
pub struct Plan {
    /// Knot times (s).
    pub t: Vec<f64>,
    /// Knot states.
    pub x: Vec<State>,
    /// Knot inputs.
    pub u: Vec<Input>,
    /// `f_ROM(x_k, u_k)` at the knots (Hermite slopes).
    pub xdot: Vec<State>,
    /// Contact per interval (true = stance), `t.len() − 1` entries.
    pub stance: Vec<[bool; N_LEGS]>,
    /// Whether a foot may carry force at each knot (stance on both sides).
    pub force_ok: Vec<[bool; N_LEGS]>,
    /// Foot targets at the knots (S, m): touchdown points in stance, swing reference in swing.
    pub foot_target: Vec<[Vector3<f64>; N_LEGS]>,
    /// Report of the run that produced the plan.
    pub report: PlanReport,
}

impl Plan {
    pub(crate) fn with_knots(n: usize) -> Self {
        Self {
            t: vec![0.0; n],
            x: vec![State::zeros(); n],
            u: vec![Input::zeros(); n],
            xdot: vec![State::zeros(); n],
            stance: vec![[false; N_LEGS]; n.saturating_sub(1)],
            force_ok: vec![[false; N_LEGS]; n],
            foot_target: vec![[Vector3::zeros(); N_LEGS]; n],
            report: PlanReport::default(),
        }
    }

    /// Number of knots.
    pub fn knots(&self) -> usize {
        self.t.len()
    }

    /// First knot time (s).
    pub fn start_time(&self) -> f64 {
        self.t[0]
    }

    /// Last knot time (s).
    pub fn end_time(&self) -> f64 {
        self.t[self.t.len() - 1]
    }

    /// Samples the plan at `t` (clamped to its horizon) into `out` ([`hrom::interp`]: cubic
    /// Hermite state with R re-orthonormalised, linear input). No allocation.
    pub fn sample(&self, t: f64, out: &mut PlanSample) {
        let (k, s) = hrom::interp::locate(&self.t, t);
        let knot = |i: usize| hrom::interp::Knot { x: &self.x[i], xdot: &self.xdot[i], u: &self.u[i] };
        hrom::interp::sample(knot(k), knot(k + 1), self.t[k + 1] - self.t[k], s, &mut out.x, &mut out.u);
        out.stance = self.stance[k];
    }

    /// Planned state at `t` (Hermite, R re-orthonormalised).
    pub fn state_at(&self, t: f64) -> State {
        let mut s = PlanSample::default();
        self.sample(t, &mut s);
        s.x
    }

    /// Planned input at `t` (linear).
    pub fn input_at(&self, t: f64) -> Input {
        let mut s = PlanSample::default();
        self.sample(t, &mut s);
        s.u
    }
}
