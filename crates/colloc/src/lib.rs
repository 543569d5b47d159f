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
//! * `Full` (the paper's, the [`Planner`]'s default): HROM's whole state, legs included — 36
//!   tangent state entries and 27 inputs per knot, joint boxes, foot equalities.
//! * `Torso` (the [`Mpc`]'s default, [`torso`] and `condensed`): the massless legs are condensed
//!   out — their coordinates follow from the torso pose and the foot targets by inverse
//!   kinematics, which the full transcription's foot equalities impose anyway — leaving 12
//!   tangent entries and 15 inputs per knot, the leg length kept as a linearised reach bound. One QP
//!   structure serves every contact pattern. Same plans up to the joint boxes (tests/torso.rs:
//!   mean thrust 0.63 / 12.27 / 42.9 N against the full plan's 0.96 / 12.75 / 43.1 N at
//!   0 / 45 / 90°), 13× fewer factorisation flops.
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

pub(crate) mod condensed;
pub mod error;
pub(crate) mod full;
pub mod gait;
pub(crate) mod horizon;
pub(crate) mod masks;
pub mod mpc;
pub mod plan;
pub mod planner;
pub(crate) mod problem;
pub(crate) mod qp;
pub(crate) mod scp;
pub mod settings;
pub(crate) mod structure;
pub mod torso;
pub mod transcription;

pub use error::CollocError;
pub use gait::GaitSchedule;
pub use mpc::Mpc;
pub use plan::{Plan, PlanReport, PlanSample, ScpStatus};
pub use planner::Planner;
pub use problem::Merit;
pub use settings::{Formulation, MpcSettings, ProblemSettings, Reference, ScpSettings, Weights};
