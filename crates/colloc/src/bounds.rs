//! Upper bounds on the sizes that drive a solve's memory and time, checked by the settings'
//! `validate()` (error [`crate::CollocError::TooLarge`], which states the bound and why).
//!
//! Derived from what this machine (2 shared cores, 23 GB) runs, measured with
//! `cargo run -p colloc --release --example size_bounds` (one process per size, peak RSS):
//!
//! | problem | time | peak RSS |
//! |---|---|---|
//! | open-loop plan, 129 knots (16 per period), full | 24 s (11 SCP / 222 QP iterations) | 71 MB |
//! | open-loop plan, 129 knots, torso | 1.4 s (7 / 158) | 21 MB |
//! | MPC, 129 knots, torso: warm tick | 73 ms | 22 MB |
//! | MPC, full, 65 knots × 16 per period (16 structures) | set-up 2.7 s, warm tick 0.27 s | 373 MB |
//! | MPC, full, 129 knots × 8 per period | set-up 3.6 s, warm tick 0.9 s | 378 MB |
//! | MPC, full, 129 knots × 16 per period | set-up 7.1 s, warm tick 1.9 s | 783 MB |
//!
//! One QP iteration of the full transcription at 129 knots costs ≈ 0.11 s (torso ≈ 9 ms), so the
//! worst case the iteration caps allow for one solve at the largest horizon —
//! [`SCP_ITERATIONS_MAX`] × [`QP_ITERATIONS_MAX`] = 10⁴ QP iterations — is ≈ 18 min (full) or
//! ≈ 1.5 min (torso); the defaults (60 × 60 open loop; 1 × 30 per MPC tick) stay far below.

/// Largest number of knots of a horizon (`knots`): 8 trot periods at the open-loop default of
/// 16 intervals per period, 16 at the MPC's 8.
pub const KNOTS_MAX: usize = 129;

/// Why [`KNOTS_MAX`].
pub const KNOTS_WHY: &str = "129 knots plan in 24 s / 71 MB (full) or 1.4 s / 21 MB (torso) here";

/// Largest number of knot intervals per gait period (`intervals_per_period`): a 7.8 ms step for
/// the 0.5 s trot (the fine grids of the README's defect study, 32 and 64, are accepted).
pub const INTERVALS_PER_PERIOD_MAX: usize = 64;

/// Why [`INTERVALS_PER_PERIOD_MAX`].
pub const INTERVALS_PER_PERIOD_WHY: &str =
    "a 7.8 ms step for the 0.5 s trot; the full MPC keeps one QP structure per interval";

/// Largest `knots × intervals_per_period` of an MPC with the full transcription: it prebuilds one
/// QP structure per contact pattern of a period — up to one per interval — each a Clarabel
/// workspace of ≈ 0.36 MB per knot, so memory grows with the product (378 MB at 129 × 8,
/// 373 MB at 65 × 16; 129 × 16 took 783 MB).
pub const FULL_MPC_KNOT_INTERVALS_MAX: usize = 1056;

/// Why [`FULL_MPC_KNOT_INTERVALS_MAX`].
pub const FULL_MPC_KNOT_INTERVALS_WHY: &str =
    "the full MPC's prebuilt QP structures take ≈ 0.36 MB per knot and interval, ≈ 380 MB at this bound";

/// Largest SCP iteration cap (`scp.max_iterations`, `cold_start_iterations`). SCvx converges in
/// 5–11 iterations on the plans measured (defaults: 60 open loop, 30 for the MPC's cold start).
pub const SCP_ITERATIONS_MAX: usize = 100;

/// Why [`SCP_ITERATIONS_MAX`].
pub const SCP_ITERATIONS_WHY: &str =
    "plans converge in 5–11 SCP iterations; with 100 QP iterations each a 129-knot full solve takes ≤ 18 min here";

/// Largest Clarabel iteration cap per QP (`scp.qp_max_iter`). The QPs take 12–25 interior-point
/// iterations (defaults: 60 open loop, 30 in the MPC).
pub const QP_ITERATIONS_MAX: u32 = 100;

/// Why [`QP_ITERATIONS_MAX`].
pub const QP_ITERATIONS_WHY: &str =
    "the QPs take 12–25 interior-point iterations; one costs up to 0.11 s at 129 knots (full) here";
