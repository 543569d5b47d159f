//! # colloc — Hermite–Simpson collocation of HROM solved by sequential convex programming
//!
//! Owns the trajectory optimisation of the paper's §IV: the transcription of HROM on knots
//! (cubic Hermite state, linear input, midpoint defects of Eq. 13–14), the constraints (friction
//! cones, thrust cone, joint boxes, stance/swing feet), the gait schedule, the SCvx loop with
//! Clarabel as the convex solver, an open-loop [`Planner`] and a receding-horizon [`Mpc`].
//! It must not simulate a plant or own a model: dynamics and Jacobians come from `hrom`.
//!
//! ## Symbols (code → paper)
//! | code | paper | meaning |
//! |---|---|---|
//! | `x_k`, `u_k` ([`Plan::x`], [`Plan::u`]) | Eq. 9–10 | knot states and inputs |
//! | `f_k` ([`Plan::xdot`]) | Eq. 13 | `f_ROM(x_k, u_k)`, Hermite slopes |
//! | [`transcription::midpoint`] | Eq. 13 | `x_c = (x_k + x_k+1)/2 + h (f_k − f_k+1)/8`, `u_c` |
//! | [`transcription::defect`] | Eq. 14 | `x_k+1 − x_k − h (f_k + 4 f_c + f_k+1)/6` (≡ `f_c − ẋ_c` · 2h/3) |
//! | [`Weights`] | Eq. 11 | diagonal `Q`, `R`, integrated over time |
//! | `μ_plan` ([`ProblemSettings::mu`]) | §IV | friction cone `‖u_g,xy‖ ≤ μ u_g,z` |
//!
//! Rotation: tangent-space decision variables `R = R̄ exp([δθ]×)` and 3-dimensional projected
//! rotational defects, see [`transcription`]. Every iterate is exactly on SO(3); the QP has 36
//! state variables per knot instead of 42. The 6 rotation-defect components normal to SO(3) are
//! Hermite–Simpson's drift off the manifold: they are not decision-relevant and are reported as
//! [`PlanReport::max_defect_full`] (≈ 5e-5–1e-4 at h = 31 ms), not constrained.
//!
//! Feet: every foot is held by a linearised equality at every knot k ≥ 1 — stance feet at their
//! touchdown point, swing feet on the swing reference (apex `gait.swing_apex`, smoothstep in the
//! plane, touchdown under the hip at mid-stance of the reference body). Between knots a stance
//! foot is held only by the cubic Hermite interpolation of the state (it moves by the
//! interpolation error, sub-millimetre at the default step). Swing feet carry exactly zero force;
//! a foot carries force only at knots with stance on both sides, so knots fall on contact
//! switches and the piecewise-linear force never reaches an airborne foot.
//!
//! ## Two transcriptions ([`Formulation`])
//! * [`Formulation::Full`] (the paper's, the [`Planner`]'s default): HROM's whole state, legs
//!   included — 36 tangent state entries and 27 inputs per knot, joint boxes, foot equalities.
//!   One QP structure per contact pattern.
//! * [`Formulation::Torso`] (the [`Mpc`]'s default, [`transcription::torso`]): the massless legs
//!   are condensed out — their coordinates follow from the torso pose and the foot targets by
//!   inverse kinematics, which the full transcription's foot equalities impose anyway — leaving
//!   12 tangent entries and 15 inputs per knot, the leg length kept as a linearised reach bound,
//!   optional joint-torque rows (`joint_torque_max`, its own setting). One QP structure serves
//!   every contact pattern. Same plans up to the joint boxes (tests/torso.rs: mean thrust
//!   0.63 / 12.27 / 42.9 N against the full plan's 0.96 / 12.75 / 43.1 N at 0 / 45 / 90°),
//!   13× fewer factorisation flops.
//!
//! ## How the pieces fit
//! ```text
//! Planner / Mpc ──► scp::Scp ─┬─ Horizon      times, steps, quadrature weights, force flags,
//!   (settings,      owns      │               foot targets, reference, x0; cold / warm starts
//!    plans)                   ├─ Iterate      knots x, u and the QP step's candidate
//!                             └─ Box<dyn Transcription>   FullQp | TorsoQp: own workspaces,
//!                                  │                      Clarabel problems, structure cache
//!                  scp::run(&ScpSettings, …) calls its methods
//! ```
//! * `horizon` and `iterate`: the data every transcription shares — the problem over the
//!   horizon, and the point the SCP is at. They know no QP.
//! * `transcription` ([`transcription`]): the seam, `trait Transcription`, with the maths the
//!   transcriptions are built on ([`transcription::hermite`]: the Hermite–Simpson defect of HROM
//!   on SO(3) and its Jacobians), the QP blocks they share (`blocks`: column layout, defect,
//!   terminal, virtual-control, trust-region and cone rows, cost), structural sparsity
//!   (`sparsity`) and the generic QP-structure cache (`cache`). `transcription::full` and
//!   [`transcription::torso`] are the two implementations; each has a `structure` module (its
//!   rows and Clarabel pattern) and a `mod.rs` (merit, linearisation, step, correction).
//! * `scp`: the SCvx loop, `run(transcription, &Horizon, &mut Iterate, &ScpSettings, radius)`,
//!   with the settings as a value — the [`Mpc`] keeps one for its warm ticks and one for its
//!   cold start — and `Scp`, which owns horizon, iterate and transcription and picks the
//!   transcription from [`ProblemSettings::formulation`] (the only place that dispatches on it).
//! * `qp`: Clarabel data with a fixed pattern, updated in place.
//!
//! Imports go one way: `planner`/`mpc` → `scp` → `transcription::{full, torso}` →
//! `transcription::{blocks, cache, sparsity, hermite}` → `horizon`, `iterate`, `qp` →
//! `settings`, `plan`, `gait`, `error` (no module imports one that imports it back).
//!
//! ## Adding a transcription
//! 1. A variant of [`Formulation`] carrying the transcription's own settings (and its name in
//!    `Formulation::NAMES`, `as_str`, `from_name`, `validate`, and the serde table).
//! 2. A module `transcription/<name>/` with a struct that owns its workspaces and implements
//!    `Transcription`:
//!    * `select_structure(&Horizon) -> bool` — make the QP structure for the horizon's contact
//!      schedule active; keep them in a `cache::StructureCache<Key, Structure>` (key `()` if one
//!      structure serves every schedule);
//!    * `structures()` and `qp()` — the cache's counts and the active Clarabel problem;
//!    * `set_horizon(&Horizon)` — values that change per horizon only (cost diagonal, …);
//!    * `prepare(&Horizon, &mut Iterate)` — optional, make the iterate consistent with the
//!      transcription before a run;
//!    * `merit(&Horizon, &Iterate, Point)` — the nonlinear cost and constraint violation
//!      ([`Merit`]) of the current point or the candidate;
//!    * `linearise(&Horizon, &Iterate, radius)` and `solve(&Horizon, &mut Iterate) -> QpStep` —
//!      the convex subproblem's values, and the candidate from its solution;
//!    * `second_order_correction(&Horizon)` — shift the equality rows by the candidate's
//!      second-order residual.
//!
//!    Build the rows from `blocks` where they are the shared ones (knot variables as a
//!    `KnotVars` sub-vector of HROM's tangent state and input, so the cost, the trust region and
//!    the candidate come for free).
//! 3. One arm in `Scp::new`'s `match` on the formulation. The plans keep HROM's full state and
//!    input whatever the transcription (a reduced one fills in the rest, as the torso one
//!    slaves the legs), so [`Plan`], [`Planner`] and [`Mpc`] need no change.
//!
//! ## The closed loop
//! [`Mpc::tick`]`(t, &x_est)` re-plans (warm start from the shifted previous plan, bounded SCP
//! iterations, the first interval shortened to the knot grid when `t` is off-grid) and
//! [`Mpc::sample`]`(t, &mut PlanSample)` gives the planned state (legs `q`, `q̇` refs),
//! input (`u_L`, `u_g` per leg, `u_T`) and contact schedule at any time. Construction allocates;
//! a tick allocates nothing in this crate (Clarabel 0.11 allocates its timer map once per QP
//! solve — see `tests/alloc.rs`).
//!
//! ## Panics
//! Index arguments out of range (a leg ≥ 4) panic; numerical trouble never does — it ends in
//! an [`ScpStatus`].
#![allow(clippy::needless_range_loop)]

pub mod bounds;
pub mod error;
pub mod gait;
pub(crate) mod horizon;
pub(crate) mod iterate;
pub mod mpc;
pub mod plan;
pub mod planner;
pub(crate) mod qp;
pub(crate) mod scp;
pub mod settings;
pub mod transcription;

pub use error::CollocError;
pub use gait::GaitSchedule;
pub use mpc::{FootGround, Mpc};
pub use plan::{Plan, PlanReport, PlanSample, ScpStatus};
pub use planner::Planner;
pub use settings::{Formulation, MpcSettings, ProblemSettings, Reference, ScpSettings, Weights};
pub use transcription::Merit;
