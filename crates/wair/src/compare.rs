//! Paired comparison of two campaigns run on the same seeds (`wair-cli campaign compare`).
//!
//! A seed is its own sensor noise and push jitter, and on the hard terrain profiles which seeds
//! fail moves with every setting: two variants can lose and gain a dozen runs each against the
//! other and end with the same count. Counts per cell ([`crate::campaign::merge`]) do not show
//! that; a comparison run for run does. Runs of side A and side B are paired by slope, case and
//! seed. Per case (and over all of them):
//!
//! - successes (the distance reached without a fall) and successes within the slip target
//!   ([`crate::campaign::SLIP_TARGET_MM`]) of each side, and the **discordant pairs**: those where only A or only
//!   B made it;
//! - the exact two-sided **sign test** of the discordant pairs (McNemar's exact test): the
//!   probability of a split at least as uneven if either side were as likely to win a
//!   discordant pair ([`sign_test`]). A p of 0.05 or less says the two differ on these seeds;
//!   a larger p says the seeds do not tell them apart, not that they are equal;
//! - over the pairs where both succeeded, the median of B's worst stance slip minus A's (mm)
//!   and the pairs in which B's is smaller;
//! - the runs of each side with a chattering stance (a plant-fidelity flag,
//!   [`crate::Summary::chattering_stances`]): where one side's runs chatter and the other's do
//!   not, part of the difference in slip is the plant's contact, not the controller.
//!
//! A side is one campaign (one spec, several directories for its shards, as for a merge) and
//! one of its variants; both sides may be the same directories with two variants.
use crate::campaign::{cfg, median, records_as, within_slip_target, Dir, RunResult};
use crate::RunError;
use serde::{Deserialize, Serialize};
use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// One side of a comparison: a campaign's output directories and the variant to take.
#[derive(Debug, Clone, Copy)]
pub struct Side<'a> {
    /// The campaign's output directories (one spec; shards).
    pub dirs: &'a [PathBuf],
    /// The variant; `None`: the only one with records (an error if there are several).
    pub variant: Option<&'a str>,
    /// Take every record as written, also those whose scenario is not what this build makes of
    /// the spec (another build of wair wrote them: comparing two builds); the label says so.
    pub as_recorded: bool,
}

/// Counts of one outcome over paired runs, and the sign test of the discordant pairs.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Split {
    /// Pairs in which A's run has the outcome (–).
    pub a: u64,
    /// Pairs in which B's run has it (–).
    pub b: u64,
    /// Pairs in which only A's run has it (–).
    pub only_a: u64,
    /// Pairs in which only B's run has it (–).
    pub only_b: u64,
    /// Exact two-sided sign test of `only_a` against `only_b` (–, [0, 1]; below ≈ 1e-308, from
    /// about a thousand one-sided pairs, it is 0).
    pub p: f64,
}

/// The paired comparison of one case (slope and case), or of all of them.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PairedRow {
    /// Slope (deg), as written in the spec; `all` for the total.
    pub slope: String,
    /// Case name; `all` for the total.
    pub case: String,
    /// Runs paired (same slope, case and seed on both sides) (–).
    pub pairs: u64,
    /// Reached the distance without a fall.
    pub success: Split,
    /// Succeeded with no stance slipping over [`crate::campaign::SLIP_TARGET_MM`].
    pub within_slip_target: Split,
    /// Pairs in which both succeeded and both records hold a summary (a success always does) (–).
    pub both_succeeded: u64,
    /// Median over those of B's worst stance slip minus A's (mm); `None` without such a pair.
    pub slip_diff_median_mm: Option<f64>,
    /// Of those, the pairs in which B's worst slip is smaller than A's (–).
    pub b_slips_less: u64,
    /// Runs with a chattering stance (the plant's contact, [`crate::Summary::chattering_stances`];
    /// a record without a summary does not count, nor does one written by a build before the
    /// count — it reads 0, as in the campaign table).
    pub chattering: Split,
}

/// A paired comparison of two campaign sides.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Comparison {
    /// Side A: its directories and variant.
    pub a: String,
    /// Side B.
    pub b: String,
    /// One row per case, in the order of A's grid.
    pub rows: Vec<PairedRow>,
    /// Every pair.
    pub total: PairedRow,
    /// Runs of A without a partner in B (–).
    pub unpaired_a: u64,
    /// Runs of B without a partner in A (–).
    pub unpaired_b: u64,
}

/// Exact two-sided sign test: the probability, with `n = only_a + only_b` pairs each won by
/// either side with probability ½, of a split at least as uneven as this one (1 for no
/// discordant pair). Each term of the tail is taken in log space, so no binomial coefficient
/// overflows at any count.
pub fn sign_test(only_a: u64, only_b: u64) -> f64 {
    let n = only_a + only_b;
    let k = only_a.min(only_b);
    if n == 0 {
        return 1.0;
    }
    // ln C(n, i) − n ln 2, term by term
    let mut ln_term = -(n as f64) * std::f64::consts::LN_2;
    let mut tail = ln_term.exp();
    for i in 1..=k {
        ln_term += ((n - i + 1) as f64).ln() - (i as f64).ln();
        tail += ln_term.exp();
    }
    (2.0 * tail).min(1.0)
}

fn split(pairs: &[(&RunResult, &RunResult)], outcome: fn(&RunResult) -> bool) -> Split {
    let count = |f: &dyn Fn(bool, bool) -> bool| {
        pairs.iter().filter(|(a, b)| f(outcome(a), outcome(b))).count() as u64
    };
    let (only_a, only_b) = (count(&|a, b| a && !b), count(&|a, b| b && !a));
    Split { a: count(&|a, _| a), b: count(&|_, b| b), only_a, only_b, p: sign_test(only_a, only_b) }
}

fn row(slope: &str, case: &str, pairs: &[(&RunResult, &RunResult)]) -> PairedRow {
    let mut diffs: Vec<f64> = pairs
        .iter()
        .filter(|(a, b)| a.success && b.success)
        .filter_map(|(a, b)| Some((b.summary.as_ref()?.max_slip_m - a.summary.as_ref()?.max_slip_m) * 1e3))
        .collect();
    PairedRow {
        slope: slope.into(),
        case: case.into(),
        pairs: pairs.len() as u64,
        success: split(pairs, |r| r.success),
        within_slip_target: split(pairs, within_slip_target),
        both_succeeded: diffs.len() as u64,
        b_slips_less: diffs.iter().filter(|d| **d < 0.0).count() as u64,
        slip_diff_median_mm: (!diffs.is_empty()).then(|| median(&mut diffs)),
        chattering: split(pairs, |r| r.summary.as_ref().is_some_and(|s| s.chattering_stances > 0)),
    }
}

/// A run's pairing key: slope, case and seed.
type Key = (String, String, u64);

/// A case: slope and case name.
pub type Case = (String, String);

fn key(r: &RunResult) -> Key {
    (r.cell.slope.clone(), r.cell.case.clone(), r.seed)
}

/// The runs of one side by key; an error if two share one.
fn keyed<'r>(name: &str, runs: &'r [RunResult]) -> Result<BTreeMap<Key, &'r RunResult>, RunError> {
    let mut by_key = BTreeMap::new();
    for r in runs {
        if let Some(other) = by_key.insert(key(r), r) {
            return Err(cfg(format!(
                "campaign compare: side {name} has two runs of slope {}°, case {:?}, seed {} ({} and {})",
                r.cell.slope, r.cell.case, r.seed, other.id, r.id
            )));
        }
    }
    Ok(by_key)
}

/// Pairs the runs of `a` and `b` (each one variant's records) by slope, case and seed; rows in
/// the order of `order` (slope, case), then any case A has that `order` lacks; `labels` name A
/// and B in the output. Errors: two runs of one side with the same slope, case and seed; a pair
/// whose runs walked different terrains (the same-named case of two different specs: not the
/// same experiment).
pub fn pair(
    a: &[RunResult],
    b: &[RunResult],
    order: &[Case],
    labels: (String, String),
) -> Result<Comparison, RunError> {
    let bs = keyed("B", b)?;
    let a_keys: BTreeSet<Key> = keyed("A", a)?.into_keys().collect();
    let mut by_case: BTreeMap<Case, Vec<(&RunResult, &RunResult)>> = BTreeMap::new();
    let mut unpaired_a = 0;
    for r in a {
        match bs.get(&key(r)) {
            Some(p) => {
                if let (Some(sa), Some(sb)) = (&r.summary, &p.summary) {
                    if sa.terrain != sb.terrain {
                        return Err(cfg(format!(
                            "campaign compare: case \"{}\" at {}°, seed {}: side A's run ({}) walked the terrain \
                             {:?}, side B's ({}) {:?} — same-named cases of different specs do not pair",
                            r.cell.case, r.cell.slope, r.seed, r.id, sa.terrain, p.id, sb.terrain
                        )));
                    }
                }
                by_case.entry((r.cell.slope.clone(), r.cell.case.clone())).or_default().push((r, p))
            }
            None => unpaired_a += 1,
        }
    }
    let unpaired_b = b.iter().filter(|r| !a_keys.contains(&key(r))).count() as u64;
    let mut cases: Vec<&Case> = order.iter().filter(|c| by_case.contains_key(*c)).collect();
    for c in by_case.keys() {
        if !cases.contains(&c) {
            cases.push(c);
        }
    }
    let rows: Vec<PairedRow> = cases.iter().map(|c| row(&c.0, &c.1, &by_case[*c])).collect();
    let all: Vec<(&RunResult, &RunResult)> = cases.iter().flat_map(|c| by_case[*c].iter().copied()).collect();
    Ok(Comparison { a: labels.0, b: labels.1, rows, total: row("all", "all", &all), unpaired_a, unpaired_b })
}

/// One side's records of its variant, its cases in grid order and its label.
fn side(name: &str, s: Side) -> Result<(Vec<RunResult>, Vec<Case>, String), RunError> {
    let (c, by_id) = records_as(s.dirs, s.as_recorded)?;
    let dirs = s.dirs.iter().map(|d| d.display().to_string()).collect::<Vec<_>>().join(", ");
    if by_id.is_empty() {
        let distinct: BTreeSet<&PathBuf> = s.dirs.iter().collect();
        let stale: usize = distinct.into_iter().map(|d| Dir(d.clone()).records().len()).sum();
        let why = if stale > 0 {
            format!(
                " ({stale} records are stale: their scenarios are not what this build makes of the spec — \
                 written by another version of wair? `--as-recorded` takes them as written)"
            )
        } else {
            String::new()
        };
        return Err(cfg(format!("campaign compare: side {name} ({dirs}) has no finished run{why}")));
    }
    let variants: BTreeSet<&str> = by_id.values().map(|r| r.cell.variant.as_str()).collect();
    let list = variants.iter().copied().collect::<Vec<_>>().join(", ");
    let variant = match s.variant {
        Some(v) if variants.contains(v) => v.to_string(),
        Some(v) => {
            return Err(cfg(format!(
                "campaign compare: side {name} ({dirs}) has no run of variant \"{v}\" (its variants with runs: {list})"
            )))
        }
        None => match variants.len() {
            1 => list.clone(),
            _ => {
                return Err(cfg(format!(
                    "campaign compare: side {name} ({dirs}) holds the variants {list}: choose one (--{}-variant)",
                    name.to_lowercase()
                )))
            }
        },
    };
    let mut order = Vec::new();
    for cell in &c.cells {
        let k = (cell.slope.clone(), cell.case.clone());
        if !order.contains(&k) {
            order.push(k);
        }
    }
    let records = by_id.into_values().filter(|r| r.cell.variant == variant).collect();
    let how = if s.as_recorded { ", records as written" } else { "" };
    Ok((records, order, format!("{dirs} (variant {variant}{how})")))
}

/// Compares side B against side A run for run (module docs). Errors: a directory that is not a
/// campaign's, a variant missing or not chosen, no pair at all.
pub fn compare(a: Side, b: Side) -> Result<Comparison, RunError> {
    let (ra, order, la) = side("A", a)?;
    let (rb, _, lb) = side("B", b)?;
    let c = pair(&ra, &rb, &order, (la, lb))?;
    if c.total.pairs == 0 {
        return Err(cfg(format!(
            "campaign compare: no run of {} has a partner in {} (same slope, case and seed)",
            c.a, c.b
        )));
    }
    Ok(c)
}

/// A p value for the table: three decimals, `< 0.001` below (a rounded 0.000 would read as
/// impossible, a rounded 0.05 as significant when it is 0.054).
fn p_text(p: f64) -> String {
    if p < 1e-3 {
        "< 0.001".into()
    } else {
        format!("{p:.3}")
    }
}

impl Comparison {
    /// The comparison as Markdown.
    pub fn markdown(&self) -> String {
        let mut s = format!(
            "Paired comparison: A = {}, B = {}; {} pairs (same slope, case and seed), unpaired: {} of A, {} of B. \
             p: exact two-sided sign test of the pairs only one side won.\n\n",
            self.a, self.b, self.total.pairs, self.unpaired_a, self.unpaired_b
        );
        s.push_str(
            "| slope | case | pairs | success A / B | only A / only B | p | within 1 cm A / B | only A / only B | p | worst slip B − A, median (mm) | B slips less | chattering A / B |\n",
        );
        s.push_str("|---|---|---|---|---|---|---|---|---|---|---|---|\n");
        for r in self.rows.iter().chain(std::iter::once(&self.total)) {
            let slope = if r.slope == "all" { "all".to_string() } else { format!("{}°", r.slope) };
            let (su, wi, ch) = (&r.success, &r.within_slip_target, &r.chattering);
            let diff = r.slip_diff_median_mm.map_or("–".to_string(), |d| format!("{d:+.1}"));
            s.push_str(&format!(
                "| {slope} | {} | {} | {} / {} | {} / {} | {} | {} / {} | {} / {} | {} | {diff} | {} of {} | {} / {} |\n",
                r.case,
                r.pairs,
                su.a,
                su.b,
                su.only_a,
                su.only_b,
                p_text(su.p),
                wi.a,
                wi.b,
                wi.only_a,
                wi.only_b,
                p_text(wi.p),
                r.b_slips_less,
                r.both_succeeded,
                ch.a,
                ch.b,
            ));
        }
        s
    }

    /// Writes `<stem>.json` and `<stem>.md` atomically; returns their paths.
    pub fn write(&self, stem: &Path) -> Result<Vec<PathBuf>, RunError> {
        let json = serde_json::to_string_pretty(self).map_err(|e| cfg(e.to_string()))? + "\n";
        crate::campaign::write_files(stem, &[("json", json), ("md", self.markdown())])
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::campaign::Cell;
    use crate::Summary;

    fn rec(case: &str, variant: &str, seed: u64, success: bool, slip_mm: f64) -> RunResult {
        RunResult {
            id: format!("45deg-{case}-{variant}-s{seed:03}"),
            cell: Cell { slope: "45".into(), case: case.into(), variant: variant.into() },
            seed,
            scenario_hash: String::new(),
            success,
            error: None,
            summary: Some(Summary { max_slip_m: slip_mm * 1e-3, ..Summary::default() }),
        }
    }

    #[test]
    fn sign_test_is_the_exact_binomial_tail() {
        assert_eq!(sign_test(0, 0), 1.0);
        // 0 of 5 discordant pairs to one side: 2 · 2⁻⁵
        assert!((sign_test(0, 5) - 0.0625).abs() < 1e-12);
        assert!((sign_test(5, 0) - 0.0625).abs() < 1e-12);
        // 1 against 9: 2 (1 + 10) / 1024
        assert!((sign_test(1, 9) - 22.0 / 1024.0).abs() < 1e-12);
        assert_eq!(sign_test(13, 13), 1.0);
        // large counts against exact rational sums (Python `fractions`, `math.comb`): near and
        // far from 0.05, and beyond the range of C(n, k) and 2ⁿ in f64 (n = 4000)
        let rel = |p: f64, want: f64| ((p - want) / want).abs();
        assert!(rel(sign_test(950, 1050), 0.026824146240280695) < 1e-9);
        assert!(rel(sign_test(1100, 900), 8.457089535503927e-06) < 1e-9);
        assert!(rel(sign_test(1000, 3000), 2.4915145386299067e-229) < 1e-9);
        assert!((sign_test(2000, 2000) - 1.0).abs() < 1e-12);
    }

    #[test]
    fn runs_pair_by_case_and_seed() {
        // case c: seeds 0-3; A succeeds within 1 cm in 0, 1; B in 1, 2, 3 (3 only B, 1 only A
        // within the target: seed 0 slipped 12 mm in B); case d: one pair, both fail; B has a
        // seed 9 that A does not
        let a = vec![
            rec("c", "x", 0, true, 4.0),
            rec("c", "x", 1, true, 5.0),
            rec("c", "x", 2, true, 15.0),
            rec("c", "x", 3, false, 30.0),
            rec("d", "x", 0, false, 1.0),
        ];
        // case e (not in `order`): B alone succeeds in six seeds, p = 2 · 2⁻⁶
        let a: Vec<RunResult> = a.into_iter().chain((0..6).map(|s| rec("e", "x", s, false, 1.0))).collect();
        let b = vec![
            rec("c", "y", 0, true, 12.0),
            rec("c", "y", 1, true, 3.0),
            rec("c", "y", 2, true, 6.0),
            rec("c", "y", 3, true, 7.0),
            rec("d", "y", 0, false, 2.0),
            rec("d", "y", 9, true, 2.0),
        ];
        let b: Vec<RunResult> = b.into_iter().chain((0..6).map(|s| rec("e", "y", s, true, 1.0))).collect();
        // chattering: A's seed 3 of case c (a failure) and B's seeds 2 and 3; B's unpaired seed 9
        // of case d does not count
        let (mut a, mut b) = (a, b);
        let chatter = |r: &mut RunResult| r.summary.as_mut().unwrap().chattering_stances = 2;
        chatter(&mut a[3]);
        [2, 3, 5].into_iter().for_each(|i| chatter(&mut b[i]));
        let order = vec![("45".to_string(), "d".to_string()), ("45".to_string(), "c".to_string())];
        let cmp = pair(&a, &b, &order, ("A".into(), "B".into())).unwrap();
        assert_eq!((cmp.unpaired_a, cmp.unpaired_b), (0, 1));
        assert_eq!(cmp.rows.iter().map(|r| r.case.as_str()).collect::<Vec<_>>(), ["d", "c", "e"]);
        let e = &cmp.rows[2].success;
        assert_eq!((e.a, e.b, e.only_a, e.only_b), (0, 6, 0, 6));
        assert!((e.p - 0.03125).abs() < 1e-12);
        let c = &cmp.rows[1];
        assert_eq!(c.pairs, 4);
        assert_eq!((c.success.a, c.success.b, c.success.only_a, c.success.only_b), (3, 4, 0, 1));
        let w = &c.within_slip_target;
        assert_eq!((w.a, w.b, w.only_a, w.only_b), (2, 3, 1, 2));
        assert!((w.p - 1.0).abs() < 1e-12);
        let ch = &c.chattering;
        assert_eq!((ch.a, ch.b, ch.only_a, ch.only_b), (1, 2, 0, 1));
        assert_eq!((cmp.total.chattering.a, cmp.total.chattering.b), (1, 2));
        // both succeeded in seeds 0-2: B − A = +8, −2, −9 mm
        assert_eq!(c.both_succeeded, 3);
        assert_eq!(c.b_slips_less, 2);
        assert!((c.slip_diff_median_mm.unwrap() + 2.0).abs() < 1e-9);
        assert_eq!(cmp.rows[0].slip_diff_median_mm, None);
        assert_eq!(cmp.total.pairs, 11);
        assert_eq!(cmp.total.success.only_b, 7);
        assert!((cmp.total.success.p - sign_test(0, 7)).abs() < 1e-15);
        let md = cmp.markdown();
        assert!(
            md.contains(
                "| 45° | c | 4 | 3 / 4 | 0 / 1 | 1.000 | 2 / 3 | 1 / 2 | 1.000 | -2.0 | 2 of 3 | 1 / 2 |\n"
            ),
            "{md}"
        );
        assert!(md.contains("| 45° | e | 6 | 0 / 6 | 0 / 6 | 0.031 |"), "{md}");
        assert!(md.contains("| all | all | 11 |"), "{md}");
        assert_eq!((p_text(8e-6), p_text(0.0544)), ("< 0.001".to_string(), "0.054".to_string()));
        // a side with two runs of one slope, case and seed is refused, naming both
        let twice =
            [rec("c", "x", 0, true, 4.0), RunResult { id: "other".into(), ..rec("c", "x", 0, true, 4.0) }];
        let e = pair(&twice, &b, &order, ("A".into(), "B".into())).unwrap_err().to_string();
        assert!(e.contains("side A has two runs") && e.contains("other"), "{e}");
        // a pair whose runs walked different terrains (another spec's case of that name) is refused
        let mut other_spec = b.clone();
        other_spec[1].summary.as_mut().unwrap().terrain = vec![[0.0, 0.6], [30.0, 3.0]];
        let e = pair(&a, &other_spec, &order, ("A".into(), "B".into())).unwrap_err().to_string();
        assert!(e.contains("case \"c\" at 45°, seed 1") && e.contains("[30.0, 3.0]"), "{e}");
    }
}
