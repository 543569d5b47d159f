//! Transcriptions of HROM into the SCP's convex subproblems, and the seam between them and the
//! SCP loop: `Transcription` (crate-internal; the crate docs say how to add one).
//!
//! * [`hermite`] (re-exported here): the Hermite–Simpson defect of HROM on SO(3) and its
//!   Jacobians in tangent coordinates — the maths both transcriptions are built on.
//! * `full` ([`crate::Formulation::Full`], `FullQp`): the paper's transcription, HROM's whole
//!   state; one QP structure per contact pattern.
//! * [`torso`] ([`crate::Formulation::Torso`], `TorsoQp`): the legs condensed out by inverse
//!   kinematics; one QP structure for every contact pattern.
//! * `blocks`: the QP blocks both share (column layout, defect, terminal-velocity, virtual-control,
//!   trust-region and cone rows, cost); `sparsity`: structural patterns from generic points;
//!   `cache`: the generic QP-structure cache.
//!
//! A transcription owns its workspaces, its Clarabel problems and its structure policy; it reads
//! the shared `Horizon` and writes the candidate of the shared `Iterate`.

pub(crate) mod blocks;
pub(crate) mod cache;
pub(crate) mod full;
pub mod hermite;
pub(crate) mod sparsity;
pub mod torso;

pub use hermite::*;

use crate::horizon::Horizon;
use crate::iterate::{Iterate, Point};
use crate::qp::{QpData, QpResult};
use nalgebra::Vector3;

/// Nonlinear merit of an iterate.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Merit {
    /// Tracking and effort cost.
    pub cost: f64,
    /// Sum of |projected defects| and |foot errors| (without λ).
    pub violation: f64,
    /// Max over intervals of the defect `|x_k+1 − x_k − h (f_k + 4 f_c + f_k+1)/6|` on the 33
    /// vector entries and the 3 rotation entries projected on the tangent space of SO(3) (torso
    /// transcription: 9 + 3).
    pub max_defect: f64,
    /// The same over all 42 entries of the paper form (torso: 18), i.e. including the 6
    /// components of the rotation defect normal to SO(3) (Hermite–Simpson drift off the
    /// manifold, not constrained).
    pub max_defect_full: f64,
    /// Max foot constraint error (m).
    pub max_foot_error: f64,
    /// Max terminal body-velocity error (m/s), 0 unless `terminal_velocity` is on.
    pub max_terminal_error: f64,
}

impl Merit {
    /// Adds the terminal body-velocity error `e` (m/s) to the violation and its max.
    pub(crate) fn add_terminal(&mut self, e: &Vector3<f64>) {
        self.max_terminal_error = e.amax();
        self.violation += e.abs().sum();
    }

    /// Penalised cost `J = cost + λ · violation`.
    pub fn penalised(&self, lambda: f64) -> f64 {
        self.cost + lambda * self.violation
    }
}

/// What a solved QP step gives the SCP loop (the candidate itself is in the [`Iterate`]).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Step {
    /// Predicted merit: the convex model's cost plus λ‖ν‖₁ at the step.
    pub(crate) predicted: f64,
    /// Max |ν| of the step (virtual control).
    pub(crate) max_virtual_control: f64,
}

/// Outcome of one QP solve: Clarabel's status and, if its solution is finite, the step.
#[derive(Debug, Clone, Copy)]
pub(crate) struct QpStep {
    /// Clarabel's status and iterations.
    pub(crate) result: QpResult,
    /// The step; `None` if Clarabel returned no finite solution (no candidate written).
    pub(crate) step: Option<Step>,
}

/// One transcription of the problem into convex subproblems: what the SCP loop
/// ([`crate::scp`]) and the planners need, nothing more. Every method takes the shared
/// [`Horizon`] and (where it needs one) the [`Iterate`]; the transcription keeps only its own
/// workspaces between calls.
///
/// Call order: [`Self::select_structure`] and [`Self::set_horizon`] once per horizon; then per
/// SCP run [`Self::prepare`], [`Self::merit`] of the current point, and per iteration
/// [`Self::linearise`], [`Self::solve`], [`Self::merit`] of the candidate, optionally
/// [`Self::second_order_correction`] and another [`Self::solve`]. `Send`: the closed loop runs
/// the [`crate::Mpc`] on a worker thread.
pub(crate) trait Transcription: Send {
    /// Makes the QP structure for the horizon's contact schedule (`hz.force_ok`, knot count) the
    /// active one: a no-op, a swap with a kept one, or a build (a Clarabel set-up on the first
    /// solve). Returns whether it built one.
    fn select_structure(&mut self, hz: &Horizon) -> bool;

    /// Counts of the structure cache (for [`crate::Mpc::structures_built`] and prebuilding).
    fn structures(&self) -> cache::CacheInfo;

    /// The Clarabel problem of the active structure (tolerance changes, the warm-up solve).
    fn qp(&mut self) -> &mut QpData;

    /// Writes the values that depend on the horizon but not on the iterate (cost diagonal,
    /// which rows are active, the model's slope).
    fn set_horizon(&mut self, hz: &Horizon);

    /// Makes the iterate consistent with the transcription before a run (torso: legs slaved to
    /// the torso). Default: nothing.
    fn prepare(&mut self, _hz: &Horizon, _it: &mut Iterate) {}

    /// Nonlinear merit of `point`; of the candidate it also keeps the residuals that
    /// [`Self::second_order_correction`] needs.
    fn merit(&mut self, hz: &Horizon, it: &Iterate, point: Point) -> Merit;

    /// Linearises about the current iterate and writes the QP's values (trust radius `radius`).
    fn linearise(&mut self, hz: &Horizon, it: &Iterate, radius: f64);

    /// Solves the QP and writes the candidate into `it` (when the solution is finite).
    fn solve(&mut self, hz: &Horizon, it: &mut Iterate) -> QpStep;

    /// Second-order correction (Maratos remedy): shifts the right-hand sides of the linearised
    /// equality rows by the second-order residual of the last candidate, keeping the
    /// linearisation, so that the next [`Self::solve`] lands on the nonlinear constraints to
    /// higher order. Needs [`Self::merit`] of the candidate after the last solve.
    fn second_order_correction(&mut self, hz: &Horizon);
}
