//! `wair-cli campaign`: a grid of runs from a spec ([`wair::campaign`]), resumable and
//! shardable (Slurm job arrays: `--shard $SLURM_ARRAY_TASK_ID/$SLURM_ARRAY_TASK_COUNT`), and
//! `campaign merge`: the success table of one or more output directories; `campaign compare`: two
//! campaigns run for run on the same seeds ([`wair::compare`]).
use crate::args;
use crate::InputError;
use anyhow::{Context, Result};
use clap::{Args, Subcommand};
use indicatif::{ProgressBar, ProgressStyle};
use rayon::prelude::*;
use serde::Serialize;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::Arc;
use std::time::Instant;
use wair::campaign::{self, Campaign, Dir, Run};
use wair::RunHooks;

/// Arguments of `wair-cli campaign`.
#[derive(Args, Debug)]
#[command(args_conflicts_with_subcommands = true)]
pub struct CampaignArgs {
    #[command(subcommand)]
    command: Option<CampaignCommand>,
    /// Campaign spec (TOML: base, cases, variants, grid; see `campaigns/robustness.toml`).
    #[arg(long)]
    spec: Option<PathBuf>,
    /// Output directory: `spec.toml`, `runs/<id>.json` (one record per finished run), a table
    /// `table.{csv,json,md}` when a whole campaign is done. Rerunning skips finished runs.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Run only shard i of n (`i/n`, 0-based): run k belongs to shard k mod n.
    #[arg(long)]
    shard: Option<String>,
    /// Parallel runs (default: the number of cores; each run also has its MPC thread).
    #[arg(long)]
    jobs: Option<usize>,
    /// No progress bar.
    #[arg(long)]
    quiet: bool,
}

#[derive(Subcommand, Debug)]
enum CampaignCommand {
    /// Merge campaign directories into one table: TABLE.csv, TABLE.json, TABLE.md (per cell
    /// success rate with its 95 % Wilson interval, slip, thrust share, friction-limit share,
    /// failures) and TABLE.timing.json (wall times).
    Merge(MergeArgs),
    /// Compare two campaigns run for run on the same seeds (pairs by slope, case and seed):
    /// per case the successes and successes within 1 cm of each side, the pairs only one side
    /// won with their exact sign test, and the median paired difference of the worst slip.
    /// Prints Markdown; `--out STEM` also writes STEM.md and STEM.json.
    Compare(CompareArgs),
}

#[derive(Args, Debug)]
struct CompareArgs {
    /// Side A: campaign output directories (one spec; its shards).
    #[arg(long, required = true, num_args = 1..)]
    a: Vec<PathBuf>,
    /// A's variant (needed when A holds several).
    #[arg(long)]
    a_variant: Option<String>,
    /// Side B: campaign output directories (may be A's, with another variant).
    #[arg(long, required = true, num_args = 1..)]
    b: Vec<PathBuf>,
    /// B's variant (needed when B holds several).
    #[arg(long)]
    b_variant: Option<String>,
    /// Pair the records as they were written, also those this build would not make of the spec
    /// (another build of wair ran them): to compare two builds on the same seeds. Without it
    /// such records are stale and left out.
    #[arg(long)]
    as_recorded: bool,
    /// Also write the comparison to STEM.md and STEM.json.
    #[arg(long)]
    out: Option<PathBuf>,
}

#[derive(Args, Debug)]
struct MergeArgs {
    /// Campaign output directories (the same spec in each; shards of one campaign).
    #[arg(required = true)]
    dirs: Vec<PathBuf>,
    /// Table path without extension (`.csv`, `.json`, `.md` are added).
    #[arg(long)]
    out: PathBuf,
}

fn input(e: wair::RunError) -> anyhow::Error {
    if e.is_input() {
        InputError(e.to_string()).into()
    } else {
        e.into()
    }
}

/// What one invocation did (`DIR/timing-<i>of<n>.json`).
#[derive(Serialize)]
struct InvocationTiming {
    shard: String,
    jobs: usize,
    runs: u64,
    skipped: u64,
    elapsed_s: f64,
    runs_per_hour: f64,
}

/// Runs `wair-cli campaign`.
pub fn run(a: CampaignArgs) -> Result<()> {
    match a.command {
        Some(CampaignCommand::Merge(m)) => return merge(m),
        Some(CampaignCommand::Compare(c)) => return compare(c),
        None => {}
    }
    let spec = a.spec.ok_or_else(|| InputError("wair-cli campaign: --spec FILE is required".into()))?;
    let out = a.out.ok_or_else(|| InputError("wair-cli campaign: --out DIR is required".into()))?;
    let (shard, shards) = match &a.shard {
        Some(s) => args::shard(s)?,
        None => (0, 1),
    };
    if a.jobs == Some(0) {
        return Err(InputError("--jobs 0: expected at least one".into()).into());
    }
    let c = Campaign::load(&spec).map_err(input)?;
    let dir = Dir(out.clone());
    dir.prepare(&c).map_err(input)?;
    let mine: Vec<&Run> = c.shard(shard, shards).collect();
    let todo: Vec<&Run> = mine.iter().copied().filter(|r| !dir.is_done(r)).collect();
    let skipped = (mine.len() - todo.len()) as u64;
    let jobs = a.jobs.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    eprintln!(
        "campaign {}: {} runs in {} cells; shard {shard}/{shards}: {} runs, {} done before, {} to run with {jobs} jobs",
        c.spec.name,
        c.runs.len(),
        c.cells.len(),
        mine.len(),
        skipped,
        todo.len()
    );
    let flag = Arc::new(AtomicBool::new(false));
    {
        let f = flag.clone();
        let _ = ctrlc::set_handler(move || f.store(true, Ordering::Relaxed));
    }
    let bar = if a.quiet { ProgressBar::hidden() } else { ProgressBar::new(mine.len() as u64) };
    bar.set_style(
        ProgressStyle::with_template(
            "{spinner} [{elapsed_precise}] {bar:40} {pos}/{len} runs, eta {eta} {msg}",
        )
        .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    bar.set_position(skipped);
    let (ok, failed, interrupted) = (AtomicU64::new(0), AtomicU64::new(0), AtomicU64::new(0));
    let write_errors = std::sync::Mutex::new(Vec::new());
    let pool =
        rayon::ThreadPoolBuilder::new().num_threads(jobs).build().context("building the thread pool")?;
    let start = Instant::now();
    pool.install(|| {
        todo.par_iter().for_each(|run| {
            if flag.load(Ordering::Relaxed) {
                return;
            }
            let s = c.scenario_for(run, &dir.0);
            let hooks = RunHooks { progress: None, interrupt: Some(&flag), live: None };
            let out = wair::run(&s, &hooks).map(|o| o.summary);
            if matches!(&out, Ok(s) if s.end == "interrupted") {
                // no record: the run is not finished and runs again next time
                interrupted.fetch_add(1, Ordering::Relaxed);
                return;
            }
            let rec = campaign::result_of(run, out);
            if let Err(e) = dir.write(&rec) {
                write_errors.lock().unwrap_or_else(|p| p.into_inner()).push(e.to_string());
                return;
            }
            let counter = if rec.success { &ok } else { &failed };
            counter.fetch_add(1, Ordering::Relaxed);
            bar.inc(1);
            bar.set_message(format!(
                "({} ok, {} failed)",
                ok.load(Ordering::Relaxed),
                failed.load(Ordering::Relaxed)
            ));
        })
    });
    bar.finish_and_clear();
    let elapsed = start.elapsed().as_secs_f64();
    let ran = ok.load(Ordering::Relaxed) + failed.load(Ordering::Relaxed);
    let per_hour = if elapsed > 0.0 { ran as f64 * 3600.0 / elapsed } else { 0.0 };
    eprintln!(
        "{ran} runs in {elapsed:.1} s ({per_hour:.0} runs per hour with {jobs} jobs): {} reached the distance, {} failed",
        ok.load(Ordering::Relaxed),
        failed.load(Ordering::Relaxed)
    );
    let timing = InvocationTiming {
        shard: format!("{shard}/{shards}"),
        jobs,
        runs: ran,
        skipped,
        elapsed_s: elapsed,
        runs_per_hour: per_hour,
    };
    let tpath = out.join(format!("timing-{shard}of{shards}.json"));
    campaign::write_atomic(&tpath, &(serde_json::to_string_pretty(&timing)? + "\n"))
        .with_context(|| format!("writing {}", tpath.display()))?;
    let errors = write_errors.into_inner().unwrap_or_else(|p| p.into_inner());
    if let Some(e) = errors.first() {
        anyhow::bail!("{} record(s) could not be written, first: {e}", errors.len());
    }
    if flag.load(Ordering::Relaxed) || interrupted.load(Ordering::Relaxed) > 0 {
        anyhow::bail!("interrupted: rerun the same command to finish the campaign (finished runs are kept)");
    }
    if shards == 1 {
        let (_, table, _) = campaign::merge(std::slice::from_ref(&out)).map_err(input)?;
        if table.complete() {
            let paths = table.write(&out.join("table"))?;
            print!("{}", table.markdown());
            println!(
                "table: {}",
                paths.iter().map(|p| p.display().to_string()).collect::<Vec<_>>().join(", ")
            );
        }
    }
    Ok(())
}

fn merge(m: MergeArgs) -> Result<()> {
    let (_, table, timing) = campaign::merge(&m.dirs).map_err(input)?;
    let paths = table.write(&m.out)?;
    let tpath = m.out.with_extension("timing.json");
    campaign::write_atomic(&tpath, &(serde_json::to_string_pretty(&timing)? + "\n"))
        .with_context(|| format!("writing {}", tpath.display()))?;
    print!("{}", table.markdown());
    println!("table: {}", paths.iter().map(|p| p.display().to_string()).collect::<Vec<_>>().join(", "));
    if !table.complete() {
        eprintln!(
            "warning: {} of {} runs have no record yet (the table says so per cell)",
            table.expected - table.runs,
            table.expected
        );
    }
    Ok(())
}

fn compare(c: CompareArgs) -> Result<()> {
    let a = wair::compare::Side { dirs: &c.a, variant: c.a_variant.as_deref(), as_recorded: c.as_recorded };
    let b = wair::compare::Side { dirs: &c.b, variant: c.b_variant.as_deref(), as_recorded: c.as_recorded };
    let cmp = wair::compare::compare(a, b).map_err(input)?;
    print!("{}", cmp.markdown());
    if let Some(stem) = &c.out {
        let paths = cmp.write(stem)?;
        println!(
            "comparison: {}",
            paths.iter().map(|p| p.display().to_string()).collect::<Vec<_>>().join(", ")
        );
    }
    Ok(())
}
