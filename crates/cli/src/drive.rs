//! `wair-cli drive`: the plant side of `wair-cli control` — the Rapier plant, the sensor model,
//! the metrics, the summary and the log of `simulate`, driving a controller process over pipes
//! (`wair::remote`). By default the controller is this executable's `control` with the same
//! scenario; after `--` any command that speaks the protocol (a bridge under test).
//!
//! In the default lockstep timing the summary equals `simulate`'s bit for bit (timing fields
//! aside): the test of the process boundary, and its throughput measurement.
use crate::config::run_error;
use crate::control::load_scenario;
use anyhow::{Context, Result};
use clap::Args;
use std::path::PathBuf;
use std::process::{Command, Stdio};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use wair::RunHooks;

/// Arguments of `wair-cli drive`.
#[derive(Args, Debug)]
pub struct DriveArgs {
    /// Scenario TOML (as for `simulate`); the default controller gets the same file.
    #[arg(long)]
    config: Option<PathBuf>,
    /// Slope angle θ (deg), overriding the config.
    #[arg(long, allow_negative_numbers = true)]
    slope: Option<f64>,
    /// Time cap (s), at most 600, overriding the config.
    #[arg(long, allow_negative_numbers = true)]
    duration: Option<f64>,
    /// Plant-side MCAP log path (default `wair-<slope>deg.mcap`); `-` streams it to stdout.
    #[arg(long)]
    log: Option<PathBuf>,
    /// Write no plant-side MCAP log.
    #[arg(long)]
    no_log: bool,
    /// Summary JSON path (default `wair-<slope>deg.summary.json`); `-` prints it on stdout.
    #[arg(long)]
    summary: Option<PathBuf>,
    /// Print only the summary table.
    #[arg(long)]
    quiet: bool,
    /// The controller command and its arguments (default: `wair-cli control --config …`).
    #[arg(last = true)]
    controller: Vec<String>,
}

/// Runs `wair-cli drive`.
pub fn run(a: DriveArgs) -> Result<()> {
    let mut s = load_scenario(a.config.as_ref())?;
    let overridden = a.slope.is_some() || a.duration.is_some();
    if let Some(v) = a.slope {
        s.slope_deg = v;
    }
    if let Some(v) = a.duration {
        s.duration_s = v;
    }
    if a.log.is_some() {
        s.output.mcap = a.log.clone();
    }
    if a.no_log {
        s.output.no_log = true;
    }
    if a.summary.is_some() {
        s.output.summary = a.summary.clone();
    }
    s.validate().map_err(run_error)?;
    // the log or the summary on stdout: the table goes to stderr
    let table_out = crate::simulate::table_output(&s)?;
    // The default controller reads the same scenario: the file given, or the effective one.
    let mut scratch = None;
    let mut cmd = if a.controller.is_empty() {
        let exe = std::env::current_exe().context("locating wair-cli")?;
        let mut c = Command::new(exe);
        c.arg("control").arg("--quiet");
        let config = if overridden {
            let p = std::env::temp_dir().join(format!("wair-drive-{}.toml", std::process::id()));
            let text = toml::to_string_pretty(&s).context("writing the scenario for the controller")?;
            std::fs::write(&p, text).with_context(|| format!("writing {}", p.display()))?;
            scratch = Some(p.clone());
            Some(p)
        } else {
            a.config.clone()
        };
        if let Some(p) = config {
            c.arg("--config").arg(p);
        }
        c
    } else {
        let mut c = Command::new(&a.controller[0]);
        c.args(&a.controller[1..]);
        c
    };
    // Its own process group: a Ctrl-C in the terminal stops this side, which then ends the
    // controller's session with EOF (it would otherwise race us to the pipe).
    #[cfg(unix)]
    std::os::unix::process::CommandExt::process_group(&mut cmd, 0);
    let mut child = cmd
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(if a.quiet { Stdio::null() } else { Stdio::inherit() })
        .spawn()
        .with_context(|| format!("starting the controller {cmd:?}"))?;
    let (Some(stdin), Some(stdout)) = (child.stdin.take(), child.stdout.take()) else {
        anyhow::bail!("the controller's pipes are missing");
    };
    let flag = Arc::new(AtomicBool::new(false));
    let f = flag.clone();
    let _ = ctrlc::set_handler(move || f.store(true, Ordering::Relaxed));
    let hooks = RunHooks { progress: None, interrupt: Some(&flag), live: None };
    let out = wair::remote::run(&s, std::io::BufReader::new(stdout), std::io::BufWriter::new(stdin), &hooks);
    // stdin was moved into the run and is closed now: the controller sees EOF and exits.
    let status = child.wait().context("waiting for the controller")?;
    if let Some(p) = scratch {
        let _ = std::fs::remove_file(p);
    }
    let out = out.map_err(run_error)?;
    let mut text = format!(
        "WAIR closed loop through `wair-cli control` — {}° slope, {}\n",
        s.slope_deg,
        s.gait.as_str()
    );
    text.push_str(&out.summary.table());
    if let Some(p) = &out.log {
        text.push_str(&format!("  log                    {}\n", crate::simulate::shown(p)));
    }
    text.push_str(&format!("  summary                {}\n", crate::simulate::shown(&s.summary_path())));
    table_out(&text)?;
    if !status.success() && out.summary.end != "interrupted" {
        anyhow::bail!("the controller exited with {status}");
    }
    if out.summary.end == "interrupted" {
        anyhow::bail!("interrupted");
    }
    Ok(())
}
