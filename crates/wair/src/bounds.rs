//! Upper bounds on every size that drives a run's memory or time, in one place: the planner's
//! (from [`colloc::bounds`], which measures them), the scenario's, and the batch commands'.
//! Each is stated in its error and in `wair-cli config --print-default`'s comments.
//!
//! Measured on this machine (2 shared cores): the default 45° run (25 s cap, 2 m) takes 4–8 s
//! at a real-time factor of ≈ 3.2 and peaks at 11 MB resident (torso MPC; 32 MB with the full
//! transcription's 8 QP structures). A run is capped at `duration_s` ≤ 600 s of simulated time,
//! ≈ 3 min here at the default rates.
//!
//! A batch's bound goes here with the batch: the sweep's slope count and parallel jobs below;
//! a campaign grid (slopes × cases × variants × seeds) bounds its product, [`CAMPAIGN_RUNS_MAX`].

pub use colloc::bounds::{
    FULL_MPC_KNOT_INTERVALS_MAX, INTERVALS_PER_PERIOD_MAX, KNOTS_MAX, QP_ITERATIONS_MAX, SCP_ITERATIONS_MAX,
};

/// Largest `seed`: TOML integers are signed 64-bit, and a scenario must be writable as TOML
/// (`config --check`, the log's config record is JSON and would hold more).
pub const SEED_MAX: u64 = i64::MAX as u64;

/// Why [`SEED_MAX`].
pub const SEED_WHY: &str = "TOML integers are signed 64-bit; every scenario must be writable as TOML";

/// Largest number of slopes in one `wair-cli sweep` (one per degree of [0, 180]): at the
/// default 25 s cap ≈ 181 × 8 s / 2 jobs ≈ 12 min here; at the 600 s cap ≈ 4.5 h.
pub const SWEEP_SLOPES_MAX: usize = 181;

/// Why [`SWEEP_SLOPES_MAX`].
pub const SWEEP_SLOPES_WHY: &str =
    "one per degree of [0, 180]; ≈ 12 min here at the default 25 s cap on 2 cores";

/// Largest number of parallel runs (`--jobs`): each holds a plant, an MPC worker thread and up to
/// ≈ 380 MB of QP structures (the full transcription at its bound), 24 GB at this bound.
pub const JOBS_MAX: usize = 64;

/// Why [`JOBS_MAX`].
pub const JOBS_WHY: &str = "each run holds two threads and up to ≈ 380 MB of QP structures";

/// Largest number of runs one campaign spec may expand to (the sum over its `[[grid]]` entries of
/// slopes × cases × variants × seeds): ≈ 28 h on one core here at ≈ 720 runs per hour, and
/// every expanded run holds its scenario (a few kB) in memory.
pub const CAMPAIGN_RUNS_MAX: usize = 20_000;

/// Why [`CAMPAIGN_RUNS_MAX`].
pub const CAMPAIGN_RUNS_WHY: &str =
    "≈ 28 h on one core here at ≈ 720 runs per hour; split a larger study into several specs";
