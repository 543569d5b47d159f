//! `wair-cli report`: the paper's figures regenerated from wair logs.
//!
//! Input: MCAP logs (`wair-<slope>deg.mcap`, as written by `simulate` and `sweep`) or directories
//! scanned for `*.mcap` (unfinished `*.mcap.partial` files are ignored). Beside each log, the
//! summary `wair-<slope>deg.summary.json` is used when present (thrust share).
//!
//! Output, each as PNG and SVG in `--out`:
//! `grf_cone` (paper Fig. 5), `swing_paths` (Fig. 6), `front_joint_angles` (Fig. 7),
//! `front_joint_torques` (Fig. 8), `thrust` (thrust over time, thrust share vs slope) and
//! `snapshots` (Fig. 4, the steepest slope). A figure whose topic no log has is skipped with a
//! message on stderr; the others are made. A missing or foreign file is an [`InputError`] naming it.
//!
//! Text is drawn with plotters' pure-Rust `ab_glyph` backend in DejaVu Sans, compiled in from
//! `crates/cli/fonts` (its licence there): no system font library or font package is needed.
//! Figures are rendered in memory and written under the output path policy of [`outfile`].

mod contact;
mod snapshot;
mod timeseries;

use std::path::{Path, PathBuf};

use anyhow::anyhow;
use image::ImageEncoder;
use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::prelude::*;
use wairlog::{ReadOptions, WairLog};

use crate::InputError;

/// Arguments of `wair-cli report`.
#[derive(clap::Args, Debug, Clone)]
pub struct ReportArgs {
    /// Logs (`*.mcap`) or directories scanned for them (`*.partial` ignored).
    #[arg(long, required = true, num_args = 1..)]
    pub from: Vec<PathBuf>,
    /// Output directory for the figures (PNG and SVG); created if missing.
    #[arg(long, default_value = "docs/figures")]
    pub out: PathBuf,
    /// Plot only the last this many seconds of each run in the time plots (s), in (0, 1e6].
    /// Default: all.
    #[arg(long, allow_negative_numbers = true, value_parser = crate::args::window)]
    pub window: Option<f64>,
    /// Number of instants in the snapshot strip, 1 to 12. Default 5.
    #[arg(long, default_value_t = 5, allow_negative_numbers = true, value_parser = crate::args::snapshots)]
    pub snapshots: usize,
}

/// Most instants in the snapshot strip (`--snapshots`): the strip is 300 px wide per instant.
pub const SNAPSHOTS_MAX: usize = 12;

/// DejaVu Sans 2.37 (`crates/cli/fonts`, Bitstream Vera / Arev licences): the figures' only font.
static FONT_DATA: &[u8] = include_bytes!("../fonts/DejaVuSans.ttf");

/// Registers the shipped font for every family plotters may ask for.
fn register_fonts() -> anyhow::Result<()> {
    for family in [FONT, "serif", "monospace"] {
        plotters::style::register_font(family, FontStyle::Normal, FONT_DATA)
            .map_err(|_| anyhow!("the shipped font crates/cli/fonts/DejaVuSans.ttf does not load"))?;
    }
    Ok(())
}

/// One log with what the figures need to label it.
#[derive(Debug)]
pub(crate) struct Run {
    /// Slope angle θ (deg): config `slope_deg`, else the scene, else the file name.
    pub slope_deg: f64,
    /// Plant friction coefficient μ: config `mu`, else the `/cone_use` topic, else 1.
    pub mu: f64,
    /// Mean thrust over weight (–): summary JSON `thrust_share`, else the log's mean.
    pub thrust_share: Option<f64>,
    /// Legend label, e.g. `45°`.
    pub label: String,
    /// The log.
    pub log: WairLog,
}

impl Run {
    /// The file name, for messages.
    pub fn file(&self) -> String {
        self.log.path.display().to_string()
    }
}

/// Why a figure is not made (printed on stderr).
#[derive(Debug)]
pub(crate) struct Skip(pub String);

/// Result of drawing on a backend `DB`.
pub(crate) type DrawResult<DB> = Result<(), DrawingAreaErrorKind<<DB as DrawingBackend>::ErrorType>>;

/// A figure with its data prepared; drawn once per backend (PNG, SVG).
pub(crate) trait Figure {
    /// File stem, e.g. `grf_cone`.
    fn name(&self) -> &'static str;
    /// Size in pixels.
    fn size(&self) -> (u32, u32);
    /// Draws onto `root` (already filled white).
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult<DB>;
}

/// Font family of every text.
pub(crate) const FONT: &str = "sans-serif";

/// Plot panel in data coordinates (f64 on both axes).
pub(crate) type Panel<'a, DB> = ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// Axis titles `x`, `y` and tick labels of a panel at font size `size` (titles one larger).
pub(crate) fn axes<DB: DrawingBackend>(
    chart: &mut Panel<'_, DB>,
    x: &str,
    y: &str,
    size: u32,
) -> DrawResult<DB> {
    chart
        .configure_mesh()
        .x_desc(x)
        .y_desc(y)
        .label_style((FONT, size))
        .axis_desc_style((FONT, size + 1))
        .draw()
}

/// The series legend of a panel at `pos`, font size `size`, on a translucent white box.
pub(crate) fn legend<'a, DB: DrawingBackend + 'a>(
    chart: &mut Panel<'a, DB>,
    pos: SeriesLabelPosition,
    size: u32,
) -> DrawResult<DB> {
    chart
        .configure_series_labels()
        .position(pos)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font((FONT, size))
        .draw()
}

/// Colour of run `i` of `n` (sorted by slope): blue (gentle) → red (steep).
pub(crate) fn slope_color(i: usize, n: usize) -> RGBColor {
    const C: [RGBColor; 8] = [
        RGBColor(31, 119, 180),
        RGBColor(44, 160, 44),
        RGBColor(188, 189, 34),
        RGBColor(255, 127, 14),
        RGBColor(214, 39, 40),
        RGBColor(148, 103, 189),
        RGBColor(140, 86, 75),
        RGBColor(23, 190, 207),
    ];
    let _ = n;
    C[i % C.len()]
}

/// Colour of leg `i` (FR, FL, HR, HL).
pub(crate) fn leg_color(i: usize) -> RGBColor {
    [RGBColor(214, 39, 40), RGBColor(31, 119, 180), RGBColor(255, 127, 14), RGBColor(44, 160, 44)][i % 4]
}

/// `[lo, hi]` of the finite values, padded by 5 % (±1 if empty or flat).
pub(crate) fn range(values: impl IntoIterator<Item = f64>) -> std::ops::Range<f64> {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values.into_iter().filter(|v| v.is_finite()) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if lo > hi {
        return -1.0..1.0;
    }
    let pad = if hi - lo > 1e-9 { 0.05 * (hi - lo) } else { 1.0f64.max(lo.abs() * 0.1) };
    (lo - pad)..(hi + pad)
}

/// Step that keeps at most `max` of `n` samples.
pub(crate) fn stride(n: usize, max: usize) -> usize {
    n.div_ceil(max.max(1)).max(1)
}

/// Rows and columns for `n` panels.
pub(crate) fn grid(n: usize) -> (usize, usize) {
    match n {
        0 | 1 => (1, 1),
        2 => (1, 2),
        3 => (1, 3),
        4 => (2, 2),
        n => (n.div_ceil(3), 3),
    }
}

/// The `*.mcap` files named by `from`: files as given, directories scanned (sorted by name).
///
/// # Errors
/// [`InputError`] naming a path that does not exist, or a directory holding no `*.mcap`.
pub(crate) fn collect_inputs(from: &[PathBuf]) -> anyhow::Result<Vec<PathBuf>> {
    let mut files = Vec::new();
    for p in from {
        if p.is_dir() {
            let rd = std::fs::read_dir(p)
                .map_err(|e| InputError(format!("cannot read directory {}: {e}", p.display())))?;
            let mut found: Vec<PathBuf> = rd
                .filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|f| f.is_file() && f.extension().is_some_and(|x| x == "mcap"))
                .collect();
            if found.is_empty() {
                return Err(InputError(format!("no *.mcap log in directory {}", p.display())).into());
            }
            found.sort();
            files.extend(found);
        } else if p.exists() {
            files.push(p.clone());
        } else {
            return Err(InputError(format!("no such file or directory: {}", p.display())).into());
        }
    }
    Ok(files)
}

/// `wair-45deg.mcap` → `wair-45deg.summary.json` in the same directory.
fn summary_path(log: &Path) -> PathBuf {
    let stem = log.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
    log.with_file_name(format!("{stem}.summary.json"))
}

/// Slope from a file name like `wair-45deg.mcap`.
fn slope_from_name(log: &Path) -> Option<f64> {
    let stem = log.file_stem()?.to_str()?;
    stem.strip_prefix("wair-")?.strip_suffix("deg")?.parse().ok()
}

/// Reads one log (with its scene) and its labels.
///
/// # Errors
/// [`InputError`] with the reader's message (which names the file) if it is missing, not MCAP,
/// not a wair log or damaged.
pub(crate) fn load(path: &Path) -> anyhow::Result<Run> {
    let log = wairlog::read_with(path, ReadOptions { scene: true }).map_err(|e| InputError(e.to_string()))?;
    if log.truncated {
        eprintln!("report: {} is truncated (no footer); using what was read", path.display());
    }
    let config = log.run.as_ref().and_then(|r| r.config.as_ref());
    let cfg = |k: &str| config.and_then(|c| c.get(k)).and_then(serde_json::Value::as_f64);
    let slope_deg = cfg("slope_deg")
        .or_else(|| log.scene.as_ref().and_then(|s| s.samples.first()).map(|s| s.slope_rad.to_degrees()))
        .or_else(|| slope_from_name(path))
        .unwrap_or_else(|| {
            eprintln!(
                "report: {}: slope unknown (no config, scene or wair-<θ>deg name); using 0°",
                path.display()
            );
            0.0
        });
    let mu = cfg("mu")
        .or_else(|| log.cone_use.as_ref().and_then(|s| s.samples.first()).map(|c| c.mu))
        .filter(|m| m.is_finite() && *m > 0.0)
        .unwrap_or(1.0);
    let sp = summary_path(path);
    let from_summary = std::fs::read_to_string(&sp)
        .ok()
        .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok())
        .and_then(|v| v.get("thrust_share").and_then(serde_json::Value::as_f64));
    let from_log = log
        .thrust
        .as_ref()
        .filter(|s| !s.is_empty())
        .map(|s| s.samples.iter().map(|x| x.share_of_weight).sum::<f64>() / s.len() as f64);
    let label = format!("{}°", fmt_num(slope_deg));
    Ok(Run { slope_deg, mu, thrust_share: from_summary.or(from_log), label, log })
}

/// `45` for 45.0, `12.5` for 12.5.
pub(crate) fn fmt_num(v: f64) -> String {
    if (v - v.round()).abs() < 1e-9 {
        format!("{v:.0}")
    } else {
        format!("{v:.1}")
    }
}

/// Draws `fig` as `<out>/<name>.png` and `.svg` (rendered in memory, each written whole under
/// the output path policy); returns both paths.
fn save<F: Figure>(fig: &F, out: &Path) -> anyhow::Result<Vec<PathBuf>> {
    let png = out.join(format!("{}.png", fig.name()));
    let svg = out.join(format!("{}.svg", fig.name()));
    let (w, h) = fig.size();
    let mut rgb = vec![0u8; w as usize * h as usize * 3];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, (w, h)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| anyhow!("{}: {e}", png.display()))?;
        fig.draw(&root).map_err(|e| anyhow!("drawing {}: {e}", png.display()))?;
        root.present().map_err(|e| anyhow!("drawing {}: {e}", png.display()))?;
    }
    let mut encoded = Vec::new();
    image::codecs::png::PngEncoder::new(&mut encoded)
        .write_image(&rgb, w, h, image::ColorType::Rgb8)
        .map_err(|e| anyhow!("encoding {}: {e}", png.display()))?;
    outfile::write(&png, &encoded)?;
    let mut text = String::new();
    {
        let root = SVGBackend::with_string(&mut text, (w, h)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| anyhow!("{}: {e}", svg.display()))?;
        fig.draw(&root).map_err(|e| anyhow!("drawing {}: {e}", svg.display()))?;
        root.present().map_err(|e| anyhow!("drawing {}: {e}", svg.display()))?;
    }
    outfile::write(&svg, text.as_bytes())?;
    Ok(vec![png, svg])
}

/// What a report made.
#[derive(Debug, Default)]
pub(crate) struct Outcome {
    /// Files written.
    pub written: Vec<PathBuf>,
    /// Figures skipped, with the reason.
    pub skipped: Vec<(&'static str, String)>,
}

impl Outcome {
    fn add<F: Figure>(&mut self, name: &'static str, fig: Result<F, Skip>, out: &Path) -> anyhow::Result<()> {
        match fig {
            Ok(f) => self.written.extend(save(&f, out)?),
            Err(Skip(why)) => {
                eprintln!("report: skipping figure {name}: {why}");
                self.skipped.push((name, why));
            }
        }
        Ok(())
    }
}

/// Loads the logs of `args.from` and writes every figure their topics allow.
pub(crate) fn generate(args: &ReportArgs) -> anyhow::Result<Outcome> {
    let files = collect_inputs(&args.from)?;
    let mut runs = files.iter().map(|f| load(f)).collect::<anyhow::Result<Vec<_>>>()?;
    runs.sort_by(|a, b| a.slope_deg.total_cmp(&b.slope_deg));
    crate::args::output_dir("--out", &args.out)?;
    register_fonts()?;
    let out = &args.out;
    let window = args.window;
    let mut o = Outcome::default();
    o.add("grf_cone", contact::grf_cone(&runs), out)?;
    o.add("swing_paths", contact::swing_paths(&runs), out)?;
    o.add("front_joint_angles", timeseries::joints(&runs, timeseries::Quantity::Angle, window), out)?;
    o.add("front_joint_torques", timeseries::joints(&runs, timeseries::Quantity::Torque, window), out)?;
    o.add("thrust", timeseries::thrust(&runs, window), out)?;
    o.add("snapshots", snapshot::strip(&runs, args.snapshots), out)?;
    Ok(o)
}

/// `wair-cli report`.
pub fn run(args: ReportArgs) -> anyhow::Result<()> {
    let o = generate(&args)?;
    let list: String = o.written.iter().map(|f| format!("{}\n", f.display())).collect();
    outfile::stdout(&list)?;
    eprintln!("report: {} files written, {} figures skipped", o.written.len(), o.skipped.len());
    Ok(())
}

/// Warns about runs left out of figure `name` for lack of `topic`.
pub(crate) fn note_missing(name: &str, topic: &str, runs: &[&Run]) {
    for r in runs {
        eprintln!("report: {name}: {} has no {topic}; left out", r.file());
    }
}

#[cfg(test)]
mod tests;
