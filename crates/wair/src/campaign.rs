//! Campaigns: a grid of closed-loop runs (slopes × cases × variants × seeds) from a TOML spec,
//! their records on disk, and the merged success table.
//!
//! ## Spec
//! ```toml
//! name = "robustness"
//! [base]                      # laid over the default scenario for every run (any scenario key)
//! duration_s = 25.0
//! [cases.nominal]             # a case: laid over the base
//! [cases.push_down_1]
//! disturbances.pushes = [{ impulse_ns = 1.0, direction = "down_slope", t_s = 3.0 }]
//! [variants.off]              # a variant: laid over the case (default: one variant, `default`)
//! adaptation = { friction = { enabled = false }, thrust_fault = false }
//! [variants.on]
//! [[grid]]                    # cells: every slope × case × variant, `seeds` runs each
//! slopes = [45.0]
//! seeds = 20                  # seeds first_seed .. first_seed + seeds − 1 (default first_seed 0)
//! cases = ["nominal", "push_down_1"]
//! variants = ["off", "on"]    # default: every variant, in name order
//! ```
//! A run's seed sets its sensor noise and the jitter of its pushes
//! (`[disturbances.push_jitter]`). Errors name the field: an unknown case or variant in a grid
//! entry, an empty grid, a scenario value out of range (`case "x" (variant "on", 45°): …`).
//!
//! ## On disk
//! `DIR/spec.toml` (the spec as given), `DIR/runs/<id>.json` one [`RunResult`] per finished run
//! (written to a temporary file and renamed: an interrupted campaign leaves no half-written
//! record), `DIR/logs/<id>.mcap` with `log = true`. A rerun skips every run whose record exists
//! with the same scenario hash; an interrupted run leaves no record and runs again.
//!
//! ## Merge
//! Per cell: runs, successes (reached the distance without a fall), those of them with no stance
//! slipping over 1 cm ([`SLIP_TARGET_MM`]), the 95 % Wilson interval
//! of the success rate, median and max slip, median thrust share and friction-limit share,
//! the controller's lowest μ_plan, the runs with a chattering stance (a plant-fidelity flag,
//! [`crate::Summary::chattering_stances`]), and the failures by kind. Only deterministic numbers go into
//! the table, so a sharded campaign merges to the same bytes as an unsharded one; wall times
//! are reported separately ([`Timing`]). Two campaigns on the same seeds are compared run for run by
//! [`crate::compare`].
use crate::scenario::Scenario;
use crate::summary::Summary;
use crate::RunError;
use serde::{Deserialize, Serialize};
use std::collections::{BTreeMap, HashMap};
use std::path::{Path, PathBuf};

/// A grid entry of the spec.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GridEntry {
    /// Slope angles (deg).
    pub slopes: Vec<f64>,
    /// Runs per cell (–).
    pub seeds: u64,
    /// First seed. Default 0.
    #[serde(default)]
    pub first_seed: u64,
    /// Case names (`[cases.NAME]`).
    pub cases: Vec<String>,
    /// Variant names (`[variants.NAME]`); default: all, in name order.
    #[serde(default)]
    pub variants: Option<Vec<String>>,
}

/// A campaign spec as written (module docs).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SpecFile {
    /// Name of the campaign.
    pub name: String,
    /// Write an MCAP log of every run (`DIR/logs`). Default false.
    #[serde(default)]
    pub log: bool,
    /// Scenario overlay of every run.
    #[serde(default)]
    pub base: toml::Table,
    /// The cases: scenario overlays by name.
    #[serde(default)]
    pub cases: BTreeMap<String, toml::Table>,
    /// The variants: scenario overlays by name (default: one, `default`, empty).
    #[serde(default)]
    pub variants: BTreeMap<String, toml::Table>,
    /// The grid.
    #[serde(default)]
    pub grid: Vec<GridEntry>,
}

/// One cell of the grid: a slope, a case and a variant.
#[derive(Debug, Clone, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub struct Cell {
    /// Slope (deg), as written in the spec.
    pub slope: String,
    /// Case name.
    pub case: String,
    /// Variant name.
    pub variant: String,
}

/// One run of the campaign.
#[derive(Debug, Clone)]
pub struct Run {
    /// Position in the campaign's run order (shards take `index mod n`).
    pub index: usize,
    /// `45deg-<case>-<variant>-s003`.
    pub id: String,
    /// Its cell.
    pub cell: Cell,
    /// Slope (deg).
    pub slope_deg: f64,
    /// Seed.
    pub seed: u64,
    /// The scenario (output paths not set).
    pub scenario: Scenario,
    /// FNV-1a of the scenario's TOML: a record with another hash is stale.
    pub hash: String,
}

/// A parsed and expanded campaign.
#[derive(Debug, Clone)]
pub struct Campaign {
    /// The spec as parsed.
    pub spec: SpecFile,
    /// The spec's text.
    pub text: String,
    /// Cells in grid order.
    pub cells: Vec<Cell>,
    /// Every run, in order.
    pub runs: Vec<Run>,
}

/// The record of one finished run (`DIR/runs/<id>.json`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunResult {
    /// Run id.
    pub id: String,
    /// Its cell.
    pub cell: Cell,
    /// Seed.
    pub seed: u64,
    /// Scenario hash ([`Run::hash`]).
    pub scenario_hash: String,
    /// Reached the distance without a fall.
    pub success: bool,
    /// The run stopped with an error (the plant blew up, the planner rejected its input): a
    /// failure, with its message.
    pub error: Option<String>,
    /// The run's summary (none after an error).
    pub summary: Option<Summary>,
}

/// The slip target per stance (mm): the paper's 1 cm. A success within it is counted apart
/// ([`CellRow::within_slip_target`]).
pub const SLIP_TARGET_MM: f64 = 10.0;

/// Whether a run succeeded with no stance slipping over [`SLIP_TARGET_MM`].
pub fn within_slip_target(r: &RunResult) -> bool {
    r.success && r.summary.as_ref().is_some_and(|s| s.max_slip_m * 1e3 <= SLIP_TARGET_MM)
}

pub(crate) fn cfg(msg: String) -> RunError {
    RunError::Campaign(msg)
}

fn fnv1a(text: &str) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in text.bytes() {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0100_0000_01b3);
    }
    format!("{h:016x}")
}

fn valid_name(n: &str) -> bool {
    !n.is_empty() && n.chars().all(|c| c.is_ascii_alphanumeric() || matches!(c, '_' | '-' | '.'))
}

/// `45`, `12.5`: the slope as written in ids and tables.
fn slope_name(s: f64) -> String {
    // + 0: −0 is the slope 0 (one id, one pairing key)
    format!("{}", s + 0.0)
}

impl Campaign {
    /// Parses and expands a spec; every run's scenario is validated. Errors name the field.
    pub fn parse(text: &str) -> Result<Self, RunError> {
        let spec: SpecFile = toml::from_str(text).map_err(|e| cfg(format!("campaign spec: {e}")))?;
        if spec.grid.is_empty() {
            return Err(cfg(
                "campaign spec: grid is empty: add a [[grid]] entry with slopes, seeds and cases".into(),
            ));
        }
        for name in spec.cases.keys().chain(spec.variants.keys()) {
            if !valid_name(name) {
                return Err(cfg(format!(
                    "campaign spec: name {name:?}: use letters, digits, `_`, `-` and `.` only"
                )));
            }
        }
        let default_variant = [("default".to_string(), toml::Table::new())].into_iter().collect();
        let variants = if spec.variants.is_empty() { &default_variant } else { &spec.variants };
        let defaults = toml::Table::try_from(Scenario::default()).map_err(|e| cfg(e.to_string()))?;
        let mut cells = Vec::new();
        let mut runs = Vec::new();
        let mut seen = std::collections::HashSet::new();
        // run id → index in `runs`
        let mut ids: HashMap<String, usize> = HashMap::new();
        for (g, entry) in spec.grid.iter().enumerate() {
            let field = |f: &str| format!("campaign spec: grid[{g}].{f}");
            if entry.slopes.is_empty() {
                return Err(cfg(format!("{} is empty", field("slopes"))));
            }
            if entry.cases.is_empty() {
                return Err(cfg(format!("{} is empty", field("cases"))));
            }
            if entry.seeds == 0 {
                return Err(cfg(format!("{} = 0: a cell needs at least one seed", field("seeds"))));
            }
            let names: Vec<String> = match &entry.variants {
                Some(v) if v.is_empty() => return Err(cfg(format!("{} is empty", field("variants")))),
                Some(v) => v.clone(),
                None => variants.keys().cloned().collect(),
            };
            let max = crate::bounds::CAMPAIGN_RUNS_MAX;
            let n = [entry.slopes.len(), entry.cases.len(), names.len()]
                .iter()
                .try_fold(usize::try_from(entry.seeds).unwrap_or(usize::MAX), |a, &b| a.checked_mul(b))
                .and_then(|n| n.checked_add(runs.len()))
                .unwrap_or(usize::MAX);
            if n > max {
                return Err(cfg(format!(
                    "{}: the grid expands to {n} runs, more than the {max} a campaign may have ({})",
                    field("seeds"),
                    crate::bounds::CAMPAIGN_RUNS_WHY
                )));
            }
            if entry.first_seed.checked_add(entry.seeds).is_none_or(|end| end - 1 > crate::bounds::SEED_MAX) {
                return Err(cfg(format!(
                    "{}: seeds {} + {} go beyond the largest seed {}",
                    field("first_seed"),
                    entry.first_seed,
                    entry.seeds,
                    crate::bounds::SEED_MAX
                )));
            }
            for c in &entry.cases {
                if !spec.cases.contains_key(c) {
                    let known: Vec<&str> = spec.cases.keys().map(String::as_str).collect();
                    return Err(cfg(format!(
                        "{}: unknown case {c:?} (defined: {})",
                        field("cases"),
                        known.join(", ")
                    )));
                }
            }
            for v in &names {
                if !variants.contains_key(v) {
                    let known: Vec<&str> = variants.keys().map(String::as_str).collect();
                    return Err(cfg(format!(
                        "{}: unknown variant {v:?} (defined: {})",
                        field("variants"),
                        known.join(", ")
                    )));
                }
            }
            for &slope in &entry.slopes {
                if !slope.is_finite() {
                    return Err(cfg(format!("{}: {slope} is not a slope", field("slopes"))));
                }
                for case in &entry.cases {
                    for variant in &names {
                        let cell =
                            Cell { slope: slope_name(slope), case: case.clone(), variant: variant.clone() };
                        if !seen.insert(cell.clone()) {
                            return Err(cfg(format!(
                                "{}: cell {}° / {case} / {variant} is already in the grid",
                                field("slopes"),
                                cell.slope
                            )));
                        }
                        let ctx = |e: &dyn std::fmt::Display| {
                            cfg(format!("campaign spec: case {case:?} (variant {variant:?}, {slope}°): {e}"))
                        };
                        let mut merged = defaults.clone();
                        crate::scenario::overlay(&mut merged, spec.base.clone());
                        crate::scenario::overlay(&mut merged, spec.cases[case].clone());
                        crate::scenario::overlay(&mut merged, variants[variant].clone());
                        merged.insert("slope_deg".into(), toml::Value::Float(slope));
                        let text = toml::to_string(&merged).map_err(|e| ctx(&e))?;
                        let base = Scenario::from_toml(&text).map_err(|e| ctx(&e))?;
                        base.validate().map_err(|e| ctx(&e))?;
                        for seed in entry.first_seed..entry.first_seed + entry.seeds {
                            let scenario = Scenario { seed, ..base.clone() };
                            let hash = fnv1a(&toml::to_string(&scenario).map_err(|e| ctx(&e))?);
                            let id = format!("{}deg-{case}-{variant}-s{seed:03}", cell.slope);
                            // names with '-' can spell one id twice (case "a-b" with variant "c",
                            // case "a" with variant "b-c"): their records would overwrite each other
                            if let Some(&i) = ids.get(&id) {
                                let other: &Run = &runs[i];
                                return Err(cfg(format!(
                                    "{}: case {case:?} with variant {variant:?} gives the run id {id}, as case {:?} \
                                     with variant {:?} does: rename one",
                                    field("cases"),
                                    other.cell.case,
                                    other.cell.variant
                                )));
                            }
                            ids.insert(id.clone(), runs.len());
                            runs.push(Run {
                                index: runs.len(),
                                id,
                                cell: cell.clone(),
                                slope_deg: slope,
                                seed,
                                scenario,
                                hash,
                            });
                        }
                        cells.push(cell);
                    }
                }
            }
        }
        Ok(Self { spec, text: text.to_string(), cells, runs })
    }

    /// Reads and parses a spec file.
    pub fn load(path: &Path) -> Result<Self, RunError> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| cfg(format!("campaign spec {}: {e}", path.display())))?;
        Self::parse(&text).map_err(|e| match e {
            RunError::Campaign(m) => cfg(format!("{}: {m}", path.display())),
            other => other,
        })
    }

    /// The runs of shard `i` of `n` (run index mod n == i).
    pub fn shard(&self, i: usize, n: usize) -> impl Iterator<Item = &Run> {
        self.runs.iter().filter(move |r| r.index % n.max(1) == i)
    }

    /// The scenario of `run` with its outputs under `dir`: no log unless the spec asks for one,
    /// the run's own summary in `dir/work` (the record is what counts).
    pub fn scenario_for(&self, run: &Run, dir: &Path) -> Scenario {
        let mut s = run.scenario.clone();
        s.output.no_log = !self.spec.log;
        s.output.mcap = self.spec.log.then(|| dir.join("logs").join(format!("{}.mcap", run.id)));
        s.output.summary = Some(dir.join("work").join(format!("{}.summary.json", run.id)));
        // runs are scored by their summaries; no per-stance CSV (one path would be shared)
        s.output.stances = None;
        s
    }
}

/// The directory layout of a campaign's output (module docs).
pub struct Dir(pub PathBuf);

impl Dir {
    /// Creates `runs/`, `work/` (and `logs/` if asked) and writes the spec, refusing a directory
    /// that holds another spec.
    pub fn prepare(&self, c: &Campaign) -> Result<(), RunError> {
        let io =
            |p: &Path, e: std::io::Error| RunError::Summary(outfile::Error::io(p, outfile::Op::Create, e));
        for sub in ["runs", "work"].into_iter().chain(c.spec.log.then_some("logs")) {
            let p = self.0.join(sub);
            std::fs::create_dir_all(&p).map_err(|e| io(&p, e))?;
        }
        let spec = self.0.join("spec.toml");
        if let Ok(old) = std::fs::read_to_string(&spec) {
            if old != c.text {
                return Err(cfg(format!(
                    "{} holds another campaign's spec ({}): use another --out or remove it",
                    self.0.display(),
                    spec.display()
                )));
            }
            return Ok(());
        }
        write_atomic(&spec, &c.text).map_err(|e| io(&spec, e))
    }

    fn record_path(&self, id: &str) -> PathBuf {
        self.0.join("runs").join(format!("{id}.json"))
    }

    /// Whether `run` has a record with its scenario hash (a finished run to skip).
    pub fn is_done(&self, run: &Run) -> bool {
        self.read(&self.record_path(&run.id)).is_some_and(|r| r.scenario_hash == run.hash)
    }

    fn read(&self, path: &Path) -> Option<RunResult> {
        serde_json::from_str(&std::fs::read_to_string(path).ok()?).ok()
    }

    /// Writes a run's record atomically; removes the run's scratch summary.
    pub fn write(&self, r: &RunResult) -> Result<(), RunError> {
        let p = self.record_path(&r.id);
        let text = serde_json::to_string_pretty(r).map_err(|e| cfg(e.to_string()))? + "\n";
        write_atomic(&p, &text)
            .map_err(|e| RunError::Summary(outfile::Error::io(&p, outfile::Op::Write, e)))?;
        let _ = std::fs::remove_file(self.0.join("work").join(format!("{}.summary.json", r.id)));
        Ok(())
    }

    /// Every record in `runs/` (files that do not parse are skipped: a foreign file).
    pub fn records(&self) -> Vec<RunResult> {
        let Ok(rd) = std::fs::read_dir(self.0.join("runs")) else { return Vec::new() };
        let mut paths: Vec<PathBuf> =
            rd.flatten().map(|e| e.path()).filter(|p| p.extension().is_some_and(|x| x == "json")).collect();
        paths.sort();
        paths.iter().filter_map(|p| self.read(p)).collect()
    }
}

/// Writes `text` to `path` through a temporary file in the same directory and a rename, so
/// that `path` is either absent, the old file or the whole new one.
pub fn write_atomic(path: &Path, text: &str) -> std::io::Result<()> {
    let mut tmp = path.as_os_str().to_owned();
    tmp.push(format!(".partial.{}", std::process::id()));
    let tmp = PathBuf::from(tmp);
    std::fs::write(&tmp, text)?;
    std::fs::rename(&tmp, path)
}

/// The outcome of one run as a record.
pub fn result_of(run: &Run, out: Result<Summary, RunError>) -> RunResult {
    let (success, error, summary) = match out {
        Ok(s) => (s.reached_distance && !s.fell, None, Some(s)),
        Err(e) => (false, Some(e.to_string()), None),
    };
    RunResult {
        id: run.id.clone(),
        cell: run.cell.clone(),
        seed: run.seed,
        scenario_hash: run.hash.clone(),
        success,
        error,
        summary,
    }
}

/// Wilson score interval of `k` successes in `n` trials at z = 1.96 (95 %): `(low, high)`.
pub fn wilson(k: u64, n: u64) -> (f64, f64) {
    if n == 0 {
        return (0.0, 1.0);
    }
    let z = 1.959_963_984_540_054_f64;
    let (n, p) = (n as f64, k as f64 / n as f64);
    let den = 1.0 + z * z / n;
    let centre = (p + z * z / (2.0 * n)) / den;
    let half = z * (p * (1.0 - p) / n + z * z / (4.0 * n * n)).sqrt() / den;
    ((centre - half).max(0.0), (centre + half).min(1.0))
}

/// The kind of a failed run, from its record.
pub fn failure_kind(r: &RunResult) -> Option<&'static str> {
    if r.success {
        return None;
    }
    if r.error.is_some() {
        return Some("error");
    }
    let s = r.summary.as_ref()?;
    Some(if s.fall_reason.starts_with("slid") {
        "slid"
    } else if s.fall_reason.contains("tilted") {
        "tilted"
    } else if s.fall_reason.contains("touched") {
        "torso contact"
    } else if s.end == "time_cap" {
        "time cap"
    } else {
        "other"
    })
}

/// The median (mean of the middle two for an even count) of `v`; 0 for none.
pub(crate) fn median(v: &mut [f64]) -> f64 {
    if v.is_empty() {
        return 0.0;
    }
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

/// One row of the merged table.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CellRow {
    /// The cell.
    #[serde(flatten)]
    pub cell: Cell,
    /// Runs the spec asks for (–).
    pub expected: u64,
    /// Runs with a record (–).
    pub runs: u64,
    /// Runs that reached the distance without a fall (–).
    pub successes: u64,
    /// Successes whose every stance slipped at most [`SLIP_TARGET_MM`] (–).
    pub within_slip_target: u64,
    /// `successes / runs` (–).
    pub success_rate: f64,
    /// 95 % Wilson interval of the success rate, low end (–).
    pub ci_low: f64,
    /// … high end (–).
    pub ci_high: f64,
    /// Median over the runs of the largest slip of a stance (mm).
    pub slip_median_mm: f64,
    /// Largest slip of a stance in any run (mm).
    pub slip_max_mm: f64,
    /// Median of the runs' mean thrust over weight (–).
    pub thrust_share_median: f64,
    /// Median of the runs' share of loaded contact samples at the friction limit (–).
    pub limit_share_median: f64,
    /// Median distance climbed (m).
    pub climbed_median_m: f64,
    /// Lowest μ_plan the friction adaptation reached, median over the runs (–).
    pub mu_plan_lowest_median: f64,
    /// Runs in which the adaptation answered a slip (–).
    pub runs_with_slips: u64,
    /// Runs with a chattering stance (the plant's contact, [`crate::Summary::chattering_stances`])
    /// (–): their slip is partly the plant's.
    #[serde(default)]
    pub runs_with_chatter: u64,
    /// Failures by kind (`slid`, `tilted`, `torso contact`, `time cap`, `error`).
    pub failures: BTreeMap<String, u64>,
}

/// The merged table of one campaign.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Table {
    /// Campaign name.
    pub name: String,
    /// Runs the spec asks for (–).
    pub expected: u64,
    /// Runs with a record (–).
    pub runs: u64,
    /// One row per cell, in grid order.
    pub cells: Vec<CellRow>,
}

/// Wall-clock cost of the records merged (not part of the table: it differs between machines
/// and runs).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Timing {
    /// Runs with a summary (–).
    pub runs: u64,
    /// Sum of their wall times (s).
    pub wall_sum_s: f64,
    /// Mean wall time per run (s).
    pub wall_mean_s: f64,
    /// Sum of their simulated times (s).
    pub sim_sum_s: f64,
}

/// The records of `dirs` (one campaign: every directory must hold the same spec), by run id;
/// stale records (another scenario under the same id) are left out, and duplicate records of a
/// run (the same run in two directories) must agree.
pub fn records_of(dirs: &[PathBuf]) -> Result<(Campaign, BTreeMap<String, RunResult>), RunError> {
    records_as(dirs, false)
}

/// [`records_of`], or with `as_recorded` every record of a run of the spec as it was written,
/// stale ones included (those another build of wair made of the same spec: for comparing two
/// builds, `campaign compare --as-recorded`).
pub fn records_as(
    dirs: &[PathBuf],
    as_recorded: bool,
) -> Result<(Campaign, BTreeMap<String, RunResult>), RunError> {
    let first = dirs.first().ok_or_else(|| cfg("campaign: no directory given".into()))?;
    let spec_of = |d: &Path| {
        std::fs::read_to_string(d.join("spec.toml")).map_err(|e| {
            cfg(format!("campaign: {}: {e} (not a campaign directory?)", d.join("spec.toml").display()))
        })
    };
    let text = spec_of(first)?;
    for d in &dirs[1..] {
        if spec_of(d)? != text {
            return Err(cfg(format!(
                "campaign: {} and {} hold different specs",
                first.display(),
                d.display()
            )));
        }
    }
    let c = Campaign::parse(&text)?;
    let hashes: HashMap<&str, &str> = c.runs.iter().map(|r| (r.id.as_str(), r.hash.as_str())).collect();
    let mut by_id: BTreeMap<String, RunResult> = BTreeMap::new();
    for d in dirs {
        for r in Dir(d.clone()).records() {
            // stale records (another scenario under the same id) do not count, unless asked for
            match hashes.get(r.id.as_str()) {
                Some(h) if as_recorded || *h == r.scenario_hash.as_str() => {}
                _ => continue,
            }
            match by_id.get(&r.id) {
                Some(old) if old.success != r.success || old.error != r.error => {
                    return Err(cfg(format!("campaign: two records of run {} disagree", r.id)));
                }
                Some(_) => {}
                None => {
                    by_id.insert(r.id.clone(), r);
                }
            }
        }
    }
    Ok((c, by_id))
}

/// Merges the records of `dirs` ([`records_of`]) into the per-cell table.
pub fn merge(dirs: &[PathBuf]) -> Result<(Campaign, Table, Timing), RunError> {
    let (c, by_id) = records_of(dirs)?;
    let mut by_cell: HashMap<&Cell, Vec<&RunResult>> = HashMap::new();
    let mut expected: HashMap<&Cell, u64> = HashMap::new();
    for run in &c.runs {
        *expected.entry(&run.cell).or_default() += 1;
        if let Some(r) = by_id.get(&run.id) {
            by_cell.entry(&run.cell).or_default().push(r);
        }
    }
    let mut timing = Timing { runs: 0, wall_sum_s: 0.0, wall_mean_s: 0.0, sim_sum_s: 0.0 };
    let cells: Vec<CellRow> = c
        .cells
        .iter()
        .map(|cell| {
            let rs = by_cell.get(cell).map(Vec::as_slice).unwrap_or(&[]);
            for s in rs.iter().filter_map(|r| r.summary.as_ref()) {
                timing.runs += 1;
                timing.wall_sum_s += s.wall_time_s;
                timing.sim_sum_s += s.sim_time_s;
            }
            cell_row(cell, expected.get(cell).copied().unwrap_or(0), rs)
        })
        .collect();
    if timing.runs > 0 {
        timing.wall_mean_s = timing.wall_sum_s / timing.runs as f64;
    }
    let table =
        Table { name: c.spec.name.clone(), expected: c.runs.len() as u64, runs: by_id.len() as u64, cells };
    Ok((c, table, timing))
}

/// The row of `cell` from its records `rs` (of `expected` runs).
fn cell_row(cell: &Cell, expected: u64, rs: &[&RunResult]) -> CellRow {
    let sums: Vec<&Summary> = rs.iter().filter_map(|r| r.summary.as_ref()).collect();
    let col = |f: &dyn Fn(&Summary) -> f64| sums.iter().map(|s| f(s)).collect::<Vec<f64>>();
    let slips = col(&|s| s.max_slip_m * 1e3);
    let n = rs.len() as u64;
    let k = rs.iter().filter(|r| r.success).count() as u64;
    let within = rs.iter().filter(|r| within_slip_target(r)).count() as u64;
    let (ci_low, ci_high) = wilson(k, n);
    let mut failures = BTreeMap::new();
    for r in rs {
        if let Some(kind) = failure_kind(r) {
            *failures.entry(kind.to_string()).or_default() += 1;
        }
    }
    CellRow {
        cell: cell.clone(),
        expected,
        runs: n,
        successes: k,
        within_slip_target: within,
        success_rate: if n > 0 { k as f64 / n as f64 } else { 0.0 },
        ci_low,
        ci_high,
        slip_median_mm: median(&mut slips.clone()),
        slip_max_mm: slips.iter().copied().fold(0.0, f64::max),
        thrust_share_median: median(&mut col(&|s| s.thrust_share)),
        limit_share_median: median(&mut col(&|s| s.cone_limit_fraction)),
        climbed_median_m: median(&mut col(&|s| s.climbed_m)),
        mu_plan_lowest_median: median(&mut col(&|s| s.robustness.mu_plan_lowest)),
        runs_with_slips: sums.iter().filter(|s| s.robustness.slips_detected > 0).count() as u64,
        runs_with_chatter: sums.iter().filter(|s| s.chattering_stances > 0).count() as u64,
        failures,
    }
}

impl Table {
    /// Whether every run the spec asks for has a record.
    pub fn complete(&self) -> bool {
        self.runs == self.expected
    }

    /// `slid ×3, tilted ×1`.
    fn failures(r: &CellRow) -> String {
        if r.failures.is_empty() {
            return "–".into();
        }
        r.failures.iter().map(|(k, n)| format!("{k} ×{n}")).collect::<Vec<_>>().join(", ")
    }

    /// The table as Markdown.
    pub fn markdown(&self) -> String {
        let mut s = format!("Campaign `{}`: {} of {} runs.\n\n", self.name, self.runs, self.expected);
        s.push_str(
            "| slope | case | variant | runs | success | 95 % CI | success, slip ≤ 1 cm | slip median / max (mm) | thrust share | at limit | μ_plan lowest | chattering | failures |\n",
        );
        s.push_str("|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
        for r in &self.cells {
            let runs = if r.runs == r.expected {
                format!("{}", r.runs)
            } else {
                format!("{} of {}", r.runs, r.expected)
            };
            s.push_str(&format!(
                "| {}° | {} | {} | {} | {:.0} % | {:.0}–{:.0} % | {} | {:.1} / {:.1} | {:.1} % | {:.2} % | {:.2} | {} | {} |\n",
                r.cell.slope,
                r.cell.case,
                r.cell.variant,
                runs,
                100.0 * r.success_rate,
                100.0 * r.ci_low,
                100.0 * r.ci_high,
                r.within_slip_target,
                r.slip_median_mm,
                r.slip_max_mm,
                100.0 * r.thrust_share_median,
                100.0 * r.limit_share_median,
                r.mu_plan_lowest_median,
                r.runs_with_chatter,
                Self::failures(r),
            ));
        }
        s
    }

    /// The table as CSV (numbers at full precision).
    pub fn csv(&self) -> String {
        let mut s = String::from(
            "slope_deg,case,variant,expected,runs,successes,within_slip_target,success_rate,ci_low,ci_high,slip_median_mm,slip_max_mm,thrust_share_median,limit_share_median,climbed_median_m,mu_plan_lowest_median,runs_with_slips,runs_with_chatter,failures\n",
        );
        for r in &self.cells {
            s.push_str(&format!(
                "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},\"{}\"\n",
                r.cell.slope,
                r.cell.case,
                r.cell.variant,
                r.expected,
                r.runs,
                r.successes,
                r.within_slip_target,
                r.success_rate,
                r.ci_low,
                r.ci_high,
                r.slip_median_mm,
                r.slip_max_mm,
                r.thrust_share_median,
                r.limit_share_median,
                r.climbed_median_m,
                r.mu_plan_lowest_median,
                r.runs_with_slips,
                r.runs_with_chatter,
                Self::failures(r),
            ));
        }
        s
    }

    /// Writes `<stem>.csv`, `<stem>.json` and `<stem>.md` atomically; returns their paths.
    pub fn write(&self, stem: &Path) -> Result<Vec<PathBuf>, RunError> {
        let json = serde_json::to_string_pretty(self).map_err(|e| cfg(e.to_string()))? + "\n";
        write_files(stem, &[("csv", self.csv()), ("json", json), ("md", self.markdown())])
    }
}

/// Writes `<stem>.<ext>` for each `(ext, text)` atomically, creating the directory; returns the
/// paths.
pub fn write_files(stem: &Path, files: &[(&str, String)]) -> Result<Vec<PathBuf>, RunError> {
    let mut out = Vec::new();
    for (ext, text) in files {
        let p = stem.with_extension(ext);
        if let Some(d) = p.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(d)
                .map_err(|e| RunError::Summary(outfile::Error::io(d, outfile::Op::Create, e)))?;
        }
        write_atomic(&p, text)
            .map_err(|e| RunError::Summary(outfile::Error::io(&p, outfile::Op::Write, e)))?;
        out.push(p);
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    const SPEC: &str = r#"
name = "t"
[base]
duration_s = 1.0
[cases.nominal]
[cases.push]
disturbances.pushes = [{ impulse_ns = 1.0 }]
[variants.off]
adaptation = { friction = { enabled = false } }
[variants.on]
[[grid]]
slopes = [45.0]
seeds = 3
cases = ["nominal", "push"]
[[grid]]
slopes = [30.0, 12.5]
seeds = 2
first_seed = 10
cases = ["push"]
variants = ["on"]
"#;

    #[test]
    fn grid_expands_in_order_with_overlays() {
        let c = Campaign::parse(SPEC).unwrap();
        assert_eq!(c.cells.len(), 4 + 2);
        assert_eq!(c.runs.len(), 12 + 4);
        assert_eq!(c.runs[0].id, "45deg-nominal-off-s000");
        assert_eq!(c.runs[3].id, "45deg-nominal-on-s000");
        assert_eq!(c.runs[15].id, "12.5deg-push-on-s011");
        let r = &c.runs[6];
        assert_eq!((r.cell.case.as_str(), r.cell.variant.as_str()), ("push", "off"));
        assert!(!r.scenario.adaptation.friction.enabled && r.scenario.duration_s == 1.0);
        assert_eq!(r.scenario.disturbances.pushes.len(), 1);
        assert!(c.runs[9].scenario.adaptation.friction.enabled);
        assert_eq!(c.runs[15].scenario.slope_deg, 12.5);
        // seeds change the hash, the same scenario gives the same one
        assert_ne!(c.runs[0].hash, c.runs[1].hash);
        assert_eq!(Campaign::parse(SPEC).unwrap().runs[5].hash, c.runs[5].hash);
        // shards partition the runs
        let n: usize = (0..4).map(|i| c.shard(i, 4).count()).sum();
        assert_eq!(n, c.runs.len());
        // −0 is the slope 0
        let z = Campaign::parse(&SPEC.replace("slopes = [45.0]", "slopes = [-0.0]")).unwrap();
        assert_eq!((z.runs[0].id.as_str(), z.cells[0].slope.as_str()), ("0deg-nominal-off-s000", "0"));
    }

    fn err(spec: &str) -> String {
        Campaign::parse(spec).unwrap_err().to_string()
    }

    #[test]
    fn bad_specs_name_the_field() {
        let e = err(&SPEC.replace("cases = [\"push\"]", "cases = [\"pushh\"]"));
        assert!(e.contains("grid[1].cases") && e.contains("unknown case \"pushh\""), "{e}");
        let e = err("name = \"x\"\n[cases.a]\n");
        assert!(e.contains("grid is empty"), "{e}");
        let e = err(&SPEC.replace("seeds = 3", "seeds = 0"));
        assert!(e.contains("grid[0].seeds"), "{e}");
        let e = err(&SPEC.replace("slopes = [45.0]", "slopes = []"));
        assert!(e.contains("grid[0].slopes is empty"), "{e}");
        let e = err(&SPEC.replace("impulse_ns = 1.0", "impulse_ns = -1.0"));
        assert!(e.contains("disturbances.pushes[0].impulse_ns") && e.contains("case \"push\""), "{e}");
        let e = err(&SPEC.replace("[cases.nominal]", "[cases.nominal]\ndisturbances.thrust.capacity = 1.2"));
        assert!(e.contains("disturbances.thrust.capacity") && e.contains("1.2"), "{e}");
        let e = err(&SPEC.replace("[cases.nominal]", "[cases.nominal]\ndisturbances.thrust.capacityy = 0.5"));
        assert!(e.contains("capacityy"), "{e}");
        let e = err(&SPEC.replace("variants = [\"on\"]", "variants = [\"maybe\"]"));
        assert!(e.contains("grid[1].variants") && e.contains("maybe"), "{e}");
        let e = err(&SPEC.replace("name = \"t\"", "name = \"t\"\nbogus = 1"));
        assert!(e.contains("bogus"), "{e}");
        let e = err(&format!("{SPEC}\n[[grid]]\nslopes = [45.0]\nseeds = 1\ncases = [\"push\"]\n"));
        assert!(e.contains("grid[2]") && e.contains("already in the grid"), "{e}");
        // two cells that spell one run id
        let e = err("name = \"x\"\n[cases.a-b]\n[cases.a]\n[variants.c]\n[variants.b-c]\n\
                     [[grid]]\nslopes = [45.0]\nseeds = 1\ncases = [\"a-b\", \"a\"]\n");
        assert!(
            e.contains("grid[0].cases") && e.contains("45deg-a-b-c-s000") && e.contains("rename one"),
            "{e}"
        );
    }

    /// The grid's size is bounded before anything is expanded: at the bound it parses, one run
    /// beyond it (over all entries) and an overflowing product are refused naming the bound;
    /// seeds beyond the largest seed are refused.
    #[test]
    fn grid_size_is_bounded() {
        let max = crate::bounds::CAMPAIGN_RUNS_MAX;
        let one = |seeds: String, extra: &str| {
            format!("name = \"b\"\n[base]\nduration_s = 1.0\n[cases.a]\n[[grid]]\nslopes = [45.0]\nseeds = {seeds}\ncases = [\"a\"]\n{extra}")
        };
        assert_eq!(Campaign::parse(&one(max.to_string(), "")).unwrap().runs.len(), max);
        let over = one(max.to_string(), "[[grid]]\nslopes = [30.0]\nseeds = 1\ncases = [\"a\"]\n");
        let e = err(&over);
        assert!(
            e.contains("grid[1].seeds")
                && e.contains(&format!("{}", max + 1))
                && e.contains(&max.to_string()),
            "{e}"
        );
        let e = err(&one(u64::MAX.to_string(), ""));
        assert!(e.contains("grid[0]") && e.contains(&max.to_string()), "{e}");
        let e = err(&one("2".into(), &format!("first_seed = {}\n", crate::bounds::SEED_MAX)));
        assert!(e.contains("grid[0].first_seed") && e.contains("largest seed"), "{e}");
    }

    #[test]
    fn shipped_specs_parse_and_the_terrain_variants_are_the_recipes() {
        for (name, text, runs) in [
            ("ci", include_str!("../../../campaigns/ci.toml"), 16),
            ("reduced-45", include_str!("../../../campaigns/reduced-45.toml"), 320),
            ("robustness", include_str!("../../../campaigns/robustness.toml"), 1680),
            ("terrain", include_str!("../../../campaigns/terrain.toml"), 288),
            ("motor-lag", include_str!("../../../campaigns/motor-lag.toml"), 258),
        ] {
            let c = Campaign::parse(text).unwrap_or_else(|e| panic!("campaigns/{name}.toml: {e}"));
            assert_eq!(c.runs.len(), runs, "campaigns/{name}.toml");
        }
        let spec: SpecFile = toml::from_str(include_str!("../../../campaigns/terrain.toml")).unwrap();
        for (variant, recipe) in [
            ("single_plane", include_str!("../../../configs/single-plane.toml")),
            ("steep", include_str!("../../../configs/terrain-steep.toml")),
        ] {
            let recipe: toml::Table = toml::from_str(recipe).unwrap();
            assert_eq!(spec.variants[variant], recipe, "variant {variant} vs configs/");
        }
        // each run's scenario is its recipe on its profile
        let c = Campaign::parse(include_str!("../../../campaigns/terrain.toml")).unwrap();
        let r = c.runs.iter().find(|r| r.id == "45deg-crest_45_to_flat-steep-s015").unwrap();
        assert_eq!((r.scenario.lean, r.scenario.distance_m), (0.6, 2.6));
        assert_eq!(r.scenario.terrain.segments, vec![[45.0, 1.5], [0.0, 2.0]]);
    }

    #[test]
    fn a_row_counts_successes_within_the_slip_target_apart() {
        let rec = |success: bool, slip_mm: f64, reason: &str, error: Option<&str>| RunResult {
            id: "r".into(),
            cell: Cell { slope: "45".into(), case: "c".into(), variant: "v".into() },
            seed: 0,
            scenario_hash: String::new(),
            success,
            error: error.map(str::to_string),
            summary: error.is_none().then(|| Summary {
                max_slip_m: slip_mm * 1e-3,
                fall_reason: reason.into(),
                ..Summary::default()
            }),
        };
        let rs = [
            rec(true, 4.0, "", None),
            rec(true, 10.0, "", None),
            rec(true, 12.0, "", None),
            rec(false, 3.0, "slid 0.3 m", None),
            rec(false, 0.0, "", Some("plant blew up")),
        ];
        let refs: Vec<&RunResult> = rs.iter().collect();
        let row = cell_row(&rs[0].cell, 6, &refs);
        assert_eq!((row.expected, row.runs, row.successes, row.within_slip_target), (6, 5, 3, 2));
        // slips of the four summaries: 3, 4, 10, 12 mm
        assert_eq!((row.slip_median_mm, row.slip_max_mm), (7.0, 12.0));
        assert_eq!(row.failures, BTreeMap::from([("error".into(), 1), ("slid".into(), 1)]));
        assert_eq!(row.runs_with_chatter, 0);
        // a run with a chattering stance is counted, and shows in the CSV and the Markdown
        let mut chatter = rec(true, 4.0, "", None);
        chatter.summary.as_mut().unwrap().chattering_stances = 3;
        let refs: Vec<&RunResult> = rs.iter().chain([&chatter]).collect();
        let row = cell_row(&rs[0].cell, 6, &refs);
        assert_eq!(row.runs_with_chatter, 1);
        let table = Table { name: "t".into(), expected: 6, runs: 6, cells: vec![row] };
        let csv = table.csv();
        let (head, line) = csv.split_once('\n').unwrap();
        let at = head.split(',').position(|h| h == "runs_with_chatter").unwrap();
        assert_eq!(line.split(',').nth(at), Some("1"));
        assert!(table.markdown().contains("| chattering |"));
    }

    #[test]
    fn wilson_interval() {
        // 20 of 20: [0.839, 1]; 0 of 10: [0, 0.278]; 10 of 20: [0.299, 0.701]
        let (l, h) = wilson(20, 20);
        assert!((l - 0.8389).abs() < 1e-4 && h == 1.0, "{l} {h}");
        let (l, h) = wilson(0, 10);
        assert!(l == 0.0 && (h - 0.2775).abs() < 1e-4, "{h}");
        let (l, h) = wilson(10, 20);
        assert!((l - 0.2993).abs() < 1e-4 && (h - 0.7007).abs() < 1e-4);
        assert_eq!(median(&mut [3.0, 1.0, 2.0, 10.0]), 2.5);
    }
}
