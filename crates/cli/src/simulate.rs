//! `wair-cli simulate` and `sweep`: closed-loop runs.
//!
//! Output paths follow the policy of [`outfile`] (regular files replaced atomically, links
//! followed, `-`, FIFOs and devices written directly). With the log, the summary or the
//! per-stance CSV on stdout the results table goes to stderr.
use crate::args::{self, GaitArg};
use crate::config::run_error;
use crate::InputError;
use anyhow::{Context, Result};
use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};
use rayon::prelude::*;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use wair::{bounds, RunHooks, Scenario, Summary};

/// Flags shared by `simulate` and `sweep`; each overrides the config file.
#[derive(Args, Debug, Clone, Default)]
pub struct ScenarioFlags {
    /// Scenario TOML (every field optional; see `wair-cli config --print-default`).
    #[arg(long)]
    config: Option<PathBuf>,
    /// Gait: trot, walking_trot (duty 0.625, walks without thrust) or crawl.
    #[arg(long)]
    gait: Option<GaitArg>,
    /// Distance to climb along the slope (m).
    #[arg(long, allow_negative_numbers = true)]
    distance: Option<f64>,
    /// Time cap (s), at most 600.
    #[arg(long, allow_negative_numbers = true)]
    duration: Option<f64>,
    /// Commanded speed up the slope (m/s).
    #[arg(long, allow_negative_numbers = true)]
    speed: Option<f64>,
    /// Plant friction coefficient μ.
    #[arg(long, allow_negative_numbers = true)]
    mu: Option<f64>,
    /// Planning friction coefficient μ_plan.
    #[arg(long, allow_negative_numbers = true)]
    mu_plan: Option<f64>,
    /// Stance lean λ ∈ [0, 1] (default 1): footholds `λ h tan θ` down the slope, under the COM's
    /// gravity line; 0 is the paper's stance (feet under the hips)
    #[arg(long, allow_negative_numbers = true)]
    lean: Option<f64>,
    /// Thrusters off.
    #[arg(long)]
    no_thrust: bool,
    /// What the controller knows: kf (the onboard estimator on the IMU and encoder frames, the
    /// default), truth (the plant's true state and slope: the comparison mode) or shadow (truth
    /// controls, the estimator is scored beside it).
    #[arg(long)]
    estimator: Option<args::EstimatorArg>,
    /// Seed, 0 to 2^63 - 1.
    #[arg(long, allow_negative_numbers = true, value_parser = args::seed)]
    seed: Option<u64>,
    /// MPC rate (Hz).
    #[arg(long, allow_negative_numbers = true)]
    mpc_rate: Option<f64>,
    /// No computational delay (plans act in the tick they are computed).
    #[arg(long)]
    no_delay: bool,
    /// Write no MCAP log.
    #[arg(long)]
    no_log: bool,
    /// Terrain profile `angle:length,…` (deg:m along the surface), e.g. `0:0.6,45:3` — 0.6 m flat,
    /// then 45° for 3 m; the robot starts on the first segment.
    #[arg(long, value_name = "ANGLE:LENGTH,...", allow_hyphen_values = true)]
    terrain: Option<String>,
}

/// `0:0.6,45:3` → `[[0, 0.6], [45, 3]]`; an error names the piece.
fn parse_terrain(text: &str) -> Result<Vec<[f64; 2]>, String> {
    if text.trim().is_empty() {
        return Err("--terrain: no segment (expected ANGLE:LENGTH,...; leave the flag out for the single slope of --slope)".into());
    }
    text.split(',')
        .enumerate()
        .map(|(k, piece)| {
            let (a, l) = piece
                .split_once(':')
                .ok_or_else(|| format!("--terrain segment {k} `{piece}`: expected ANGLE:LENGTH (deg:m)"))?;
            let num = |v: &str, what: &str| {
                v.trim().parse::<f64>().map_err(|e| format!("--terrain segment {k} {what} `{v}`: {e}"))
            };
            Ok([num(a, "angle_deg")?, num(l, "length_m")?])
        })
        .collect()
}

impl ScenarioFlags {
    fn scenario(&self) -> Result<Scenario> {
        let mut s = match &self.config {
            Some(p) => crate::config::load(p)?,
            None => Scenario::default(),
        };
        if let Some(g) = self.gait {
            s.gait = g.0;
        }
        let set = |dst: &mut f64, v: Option<f64>| {
            if let Some(v) = v {
                *dst = v;
            }
        };
        set(&mut s.distance_m, self.distance);
        set(&mut s.duration_s, self.duration);
        set(&mut s.speed_mps, self.speed);
        set(&mut s.mu, self.mu);
        set(&mut s.mu_plan, self.mu_plan);
        set(&mut s.lean, self.lean);
        set(&mut s.mpc_rate_hz, self.mpc_rate);
        if let Some(seed) = self.seed {
            s.seed = seed;
        }
        if self.no_thrust {
            s.thrust = false;
        }
        if let Some(e) = self.estimator {
            s.estimator = e.0;
        }
        if self.no_delay {
            s.delay = false;
        }
        if self.no_log {
            s.output.no_log = true;
        }
        if let Some(t) = &self.terrain {
            s.terrain.segments = parse_terrain(t).map_err(InputError)?;
        }
        Ok(s)
    }
}

/// Arguments of `wair-cli simulate`.
#[derive(Args, Debug)]
pub struct SimulateArgs {
    /// Slope angle θ (deg).
    #[arg(long, allow_negative_numbers = true)]
    slope: Option<f64>,
    #[command(flatten)]
    flags: ScenarioFlags,
    /// MCAP log path (default `wair-<slope>deg.mcap`); `-` streams it to stdout.
    #[arg(long)]
    log: Option<PathBuf>,
    /// Summary JSON path (default `wair-<slope>deg.summary.json`); `-` prints it on stdout.
    #[arg(long)]
    summary: Option<PathBuf>,
    /// Per-stance CSV path (every stance: foot, terrain segment, touchdown time and point, slip,
    /// peak cone use); `-` prints it on stdout. Default: none.
    #[arg(long)]
    stances: Option<PathBuf>,
    /// No progress bar.
    #[arg(long)]
    quiet: bool,
    /// Serve the run live to Foxglove while it goes (WebSocket; in Foxglove: Open connection →
    /// Foxglove WebSocket), paced to `--live-rate`. Needs the log (not with `--no-log`).
    #[arg(long)]
    live: bool,
    /// Live view address, host:port (port 0 picks a free port; the URL is printed).
    #[arg(long, default_value = "127.0.0.1:8765", requires = "live")]
    live_addr: String,
    /// Live pacing: sim seconds per wall second (1 = real time, 0 = as fast as it runs).
    #[arg(long, default_value_t = 1.0, requires = "live", allow_negative_numbers = true)]
    live_rate: f64,
}

fn interrupt_flag() -> Arc<AtomicBool> {
    let flag = Arc::new(AtomicBool::new(false));
    let f = flag.clone();
    // A second Ctrl-C while the log is being finished is ignored; the run stops at the next step.
    let _ = ctrlc::set_handler(move || f.store(true, Ordering::Relaxed));
    flag
}

/// Runs `wair-cli simulate`.
pub fn simulate(a: SimulateArgs) -> Result<()> {
    let mut s = a.flags.scenario()?;
    if let Some(slope) = a.slope {
        s.slope_deg = slope;
    }
    if a.log.is_some() {
        s.output.mcap = a.log.clone();
    }
    if a.summary.is_some() {
        s.output.summary = a.summary.clone();
    }
    if a.stances.is_some() {
        s.output.stances = a.stances.clone();
    }
    s.validate().map_err(run_error)?;
    // the log, the summary or the stances on stdout: the table goes to stderr
    let table_out = table_output(&s)?;
    let live = if a.live { Some(start_live(&a, &s)?) } else { None };
    let flag = interrupt_flag();
    let bar = if a.quiet { ProgressBar::hidden() } else { ProgressBar::new((s.duration_s * 10.0) as u64) };
    bar.set_style(
        ProgressStyle::with_template("{spinner} [{elapsed_precise}] {bar:40} sim {msg}")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    let progress = |t: f64, climbed: f64| {
        bar.set_position((t * 10.0) as u64);
        bar.set_message(format!("{t:.1} s, climbed {climbed:.2} m"));
    };
    let hooks = RunHooks { progress: Some(&progress), interrupt: Some(&flag), live: live.as_ref() };
    let out = wair::run(&s, &hooks).map_err(run_error);
    bar.finish_and_clear();
    if let Some(l) = &live {
        l.stop();
    }
    let out = out?;
    let mut text = format!(
        "WAIR closed loop — {}, {}, thrust {}{}\n",
        s.ground_title(),
        s.gait.as_str(),
        if s.thrust { "on" } else { "off" },
        if s.lean > 0.0 {
            format!(", lean {} at COM height {} m", s.lean, s.mpc.problem.reference.height)
        } else {
            String::new()
        }
    );
    text.push_str(&out.summary.table());
    if let Some(p) = &out.log {
        text.push_str(&format!("  log                    {}\n", shown(p)));
    }
    text.push_str(&format!("  summary                {}\n", shown(&s.summary_path())));
    if let Some(p) = &s.output.stances {
        text.push_str(&format!("  stances                {}\n", shown(p)));
    }
    table_out(&text)?;
    if out.summary.end == "interrupted" {
        return Err(anyhow::anyhow!("interrupted"));
    }
    Ok(())
}

/// Where the results table goes: stdout, or stderr when the log, the summary or the stances are
/// written to stdout; two of them on stdout is refused (exit code 2).
pub(crate) fn table_output(s: &Scenario) -> Result<fn(&str) -> Result<()>> {
    let on_stdout: Vec<&str> = [
        ("--log", s.mcap_path()),
        ("--summary", Some(s.summary_path())),
        ("--stances", s.output.stances.clone()),
    ]
    .into_iter()
    .filter(|(_, p)| p.as_deref().is_some_and(outfile::is_stdout))
    .map(|(flag, _)| flag)
    .collect();
    if on_stdout.len() > 1 {
        let msg = format!("{} both write to stdout; send one of them to a file", on_stdout.join(" and "));
        return Err(InputError(msg).into());
    }
    Ok(if on_stdout.is_empty() { print } else { eprint })
}

/// A path for the table: `-` as `stdout`.
pub(crate) fn shown(p: &Path) -> String {
    if outfile::is_stdout(p) {
        "stdout".into()
    } else {
        p.display().to_string()
    }
}

fn print(text: &str) -> Result<()> {
    Ok(outfile::stdout(text)?)
}

fn eprint(text: &str) -> Result<()> {
    eprint!("{text}");
    Ok(())
}

/// `--live`: starts the WebSocket server and says where it is (stderr; stdout is the table).
fn start_live(a: &SimulateArgs, s: &Scenario) -> Result<wairlog::LiveServer> {
    if s.output.no_log {
        return Err(InputError("--live serves the log as it is written: drop --no-log".into()).into());
    }
    if !(a.live_rate.is_finite() && a.live_rate >= 0.0) {
        let msg = format!("--live-rate {}: expected a finite rate ≥ 0 (0 = as fast as it runs)", a.live_rate);
        return Err(InputError(msg).into());
    }
    let opts = wairlog::LiveOptions { addr: a.live_addr.clone(), rate: a.live_rate };
    let live = wairlog::LiveServer::start(&opts).map_err(|e| match e {
        wairlog::Error::LiveOptions { .. } => anyhow::Error::from(InputError(format!("--live-addr: {e}"))),
        other => other.into(),
    })?;
    let pace = if a.live_rate > 0.0 { format!("{}x real time", a.live_rate) } else { "unpaced".into() };
    eprintln!("live view: {} ({pace}); in Foxglove: Open connection -> Foxglove WebSocket", live.url());
    Ok(live)
}

/// Arguments of `wair-cli sweep`.
#[derive(Args, Debug)]
pub struct SweepArgs {
    /// Slope angles (deg), comma-separated, distinct, at most 181.
    #[arg(long, value_delimiter = ',', allow_hyphen_values = true,
          default_values_t = vec![0.0, 10.0, 20.0, 30.0, 45.0, 60.0, 75.0, 90.0])]
    slopes: Vec<f64>,
    /// Parallel jobs, 1 to 64 (default: number of cores).
    #[arg(long, allow_negative_numbers = true, value_parser = args::jobs)]
    jobs: Option<usize>,
    /// Run only shard i of n (`i/n`, 0-based): slope j belongs to shard j mod n.
    #[arg(long, allow_hyphen_values = true)]
    shard: Option<String>,
    /// Output directory for logs, summaries and the table.
    #[arg(long, default_value = "sweep")]
    out: PathBuf,
    #[command(flatten)]
    flags: ScenarioFlags,
}

/// Runs `wair-cli sweep`.
pub fn sweep(a: SweepArgs) -> Result<()> {
    let base = a.flags.scenario()?;
    let (shard, shards) = match &a.shard {
        Some(s) => args::shard(s)?,
        None => (0, 1),
    };
    if a.slopes.len() > bounds::SWEEP_SLOPES_MAX {
        let (n, max, why) = (a.slopes.len(), bounds::SWEEP_SLOPES_MAX, bounds::SWEEP_SLOPES_WHY);
        return Err(InputError(format!("--slopes: {n} slopes is above {max} ({why})")).into());
    }
    for (i, x) in a.slopes.iter().enumerate() {
        // each run writes wair-<slope>deg.*: a repeated slope would write the same files
        if a.slopes[..i].iter().any(|y| y == x) {
            return Err(InputError(format!(
                "--slopes: {x} is listed twice (its runs would share their files)"
            ))
            .into());
        }
    }
    crate::args::output_dir("--out", &a.out)?;
    let scenarios: Vec<Scenario> = a
        .slopes
        .iter()
        .enumerate()
        .filter(|(j, _)| j % shards == shard)
        .map(|(_, &slope)| {
            let mut s = base.clone();
            s.slope_deg = slope;
            s.output.mcap =
                if base.output.no_log { None } else { Some(a.out.join(format!("{}.mcap", s.stem()))) };
            s.output.summary = Some(a.out.join(format!("{}.summary.json", s.stem())));
            // a per-stance CSV asked for in the config: one per run beside its summary
            s.output.stances =
                base.output.stances.as_ref().map(|_| a.out.join(format!("{}.stances.csv", s.stem())));
            s
        })
        .collect();
    for s in &scenarios {
        s.validate().map_err(run_error)?;
    }
    let flag = interrupt_flag();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(a.jobs.unwrap_or(0))
        .build()
        .context("building the thread pool")?;
    let bar = ProgressBar::new(scenarios.len() as u64);
    let results: Vec<(f64, Result<Summary, String>)> = pool.install(|| {
        scenarios
            .par_iter()
            .map(|s| {
                let hooks = RunHooks { progress: None, interrupt: Some(&flag), live: None };
                let r = wair::run(s, &hooks).map(|o| o.summary).map_err(|e| e.to_string());
                bar.inc(1);
                (s.slope_deg, r)
            })
            .collect()
    });
    bar.finish_and_clear();
    let mut ok: Vec<Summary> = Vec::new();
    let mut failures = 0;
    for (slope, r) in &results {
        match r {
            Ok(s) => ok.push(s.clone()),
            Err(e) => {
                failures += 1;
                eprintln!("slope {slope}°: {e}");
            }
        }
    }
    let table = sweep_table(&ok);
    let suffix = if shards > 1 { format!("-shard{shard}of{shards}") } else { String::new() };
    let csv_path = a.out.join(format!("sweep{suffix}.csv"));
    outfile::write(&csv_path, sweep_csv(&ok).as_bytes())?;
    let json_path = a.out.join(format!("sweep{suffix}.json"));
    let json = outfile::json::to_string_pretty(&ok).with_context(|| format!("{}", json_path.display()))?;
    outfile::write(&json_path, (json + "\n").as_bytes())?;
    print(&format!("{table}table: {} and {}\n", csv_path.display(), json_path.display()))?;
    if failures > 0 {
        anyhow::bail!("{failures} run(s) failed");
    }
    Ok(())
}

const COLUMNS: [&str; 17] = [
    "slope_deg",
    "climbed_m",
    "mean_speed_mps",
    "fell",
    "max_cone_use",
    "p99_cone_use",
    "at_limit_pct",
    "max_slip_mm",
    "mean_thrust_n",
    "thrust_share",
    "peak_joint_torque_nm",
    "mpc_ms_p50",
    "mpc_ms_p99",
    "real_time_factor",
    "thrust",
    "mu_plan",
    "lean",
];

fn row(s: &Summary) -> [String; COLUMNS.len()] {
    [
        format!("{}", s.slope_deg),
        format!("{:.3}", s.climbed_m),
        format!("{:.3}", s.mean_speed_mps),
        if s.fell { format!("yes: {}", s.fall_reason) } else { "no".into() },
        format!("{:.3}", s.max_cone_use),
        format!("{:.3}", s.p99_cone_use),
        format!("{:.1}", s.cone_limit_fraction * 100.0),
        format!("{:.2}", s.max_slip_m * 1e3),
        format!("{:.2}", s.mean_thrust_n),
        format!("{:.3}", s.thrust_share),
        format!("{:.2}", s.peak_joint_torque_nm),
        format!("{:.2}", s.mpc_ms_p50),
        format!("{:.2}", s.mpc_ms_p99),
        format!("{:.2}", s.real_time_factor),
        if s.thrust { "on".into() } else { "off".into() },
        format!("{}", s.mu_plan),
        format!("{}", s.lean),
    ]
}

/// The sweep as a Markdown table.
pub fn sweep_table(rows: &[Summary]) -> String {
    let mut s = format!("| {} |\n|{}\n", COLUMNS.join(" | "), "---|".repeat(COLUMNS.len()));
    for r in rows {
        s.push_str(&format!("| {} |\n", row(r).join(" | ")));
    }
    s
}

fn sweep_csv(rows: &[Summary]) -> String {
    let mut s = COLUMNS.join(",") + "\n";
    for r in rows {
        let cells: Vec<String> =
            row(r).iter().map(|c| if c.contains(',') { format!("\"{c}\"") } else { c.clone() }).collect();
        s.push_str(&(cells.join(",") + "\n"));
    }
    s
}
