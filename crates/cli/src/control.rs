//! `wair-cli control`: wair's onboard controller and MPC behind newline-delimited JSON on
//! stdin/stdout (protocol: `wair::protocol`, session: `wair::control`), diagnostics on stderr,
//! the controller's own MCAP log on request.
//!
//! Input is read on a thread of its own so that Ctrl-C (SIGINT) is seen while a read blocks: the
//! log is finished as interrupted and the exit code is 1, as for `simulate`. EOF on stdin ends
//! the session cleanly (log finished, exit 0). Replies are flushed whenever no further input is
//! waiting, so a lockstep client gets each reply at once and a replayed file streams.
use crate::config::run_error;
use anyhow::{Context, Result};
use clap::Args;
use std::io::{BufRead, Write};
use std::path::PathBuf;
use std::sync::mpsc::{channel, Sender, TryRecvError};
use wair::control::{ControlSession, LineKind};
use wair::stepper::Timing;
use wair::Scenario;
use wairlog::RunEnd;

/// Arguments of `wair-cli control`.
#[derive(Args, Debug)]
pub struct ControlArgs {
    /// Scenario TOML with the controller's settings: MPC, gait, speed, thrust, lean, leg
    /// control, estimator, robot, `[plant] dt`. Of the simulated world's, the slope only sets the
    /// start posture announced in the hello; friction, `[sensors]` and `[plant]` contact are unused.
    #[arg(long)]
    config: Option<PathBuf>,
    /// Write the controller's own MCAP log here (what it saw and decided: /control, /joints,
    /// /mpc, /plan).
    #[arg(long)]
    log: Option<PathBuf>,
    /// Use each plan as soon as its solve finishes (a robot) instead of the deterministic
    /// lockstep (a plan applies one MPC period after its tick, in sensor time).
    #[arg(long)]
    realtime: bool,
    /// Report on stderr only the start, the release and the end (not every rejected line).
    #[arg(long)]
    quiet: bool,
}

/// What the input thread hands over.
enum Input {
    Line(String),
    Eof,
    Failed(std::io::Error),
    Interrupt,
}

/// Rejected lines reported one by one on stderr before only every 1000th is.
const REPORT_FIRST: u64 = 20;

/// Loads the scenario of `--config` (or the default) and validates it.
pub fn load_scenario(path: Option<&PathBuf>) -> Result<Scenario> {
    let s = match path {
        Some(p) => crate::config::load(p)?,
        None => Scenario::default(),
    };
    s.validate().map_err(run_error)?;
    Ok(s)
}

fn spawn_reader(tx: Sender<Input>) {
    std::thread::spawn(move || {
        let stdin = std::io::stdin();
        let mut lock = stdin.lock();
        loop {
            let mut line = String::new();
            let msg = match lock.read_line(&mut line) {
                Ok(0) => Input::Eof,
                Ok(_) => {
                    while line.ends_with('\n') || line.ends_with('\r') {
                        line.pop();
                    }
                    Input::Line(line)
                }
                Err(e) if e.kind() == std::io::ErrorKind::InvalidData => {
                    Input::Line("\u{fffd} (not UTF-8)".into())
                }
                Err(e) => Input::Failed(e),
            };
            let last = !matches!(msg, Input::Line(_));
            if tx.send(msg).is_err() || last {
                break;
            }
        }
    });
}

/// Runs `wair-cli control`.
pub fn run(a: ControlArgs) -> Result<()> {
    let sc = load_scenario(a.config.as_ref())?;
    let timing = if a.realtime { Timing::Realtime } else { Timing::of(&sc) };
    let mut session = ControlSession::new(&sc, timing).map_err(run_error)?;
    if let Some(p) = &a.log {
        // an unwritable path is a run-time failure naming it (exit code 1), as for `simulate`
        let w = wairlog::LogWriter::create(p).with_context(|| format!("--log {}", p.display()))?;
        session.set_log(w);
    }
    let hello = session.hello();
    eprintln!(
        "wair-cli control: {} timing, dt {} s, MPC {} Hz, start-up hold {} s; waiting for the client's hello on stdin",
        hello.mode, hello.dt, hello.mpc_rate_hz, hello.startup_hold_s
    );
    let (tx, rx) = channel();
    let interrupt = tx.clone();
    // A second Ctrl-C while the log is being finished is ignored.
    let _ = ctrlc::set_handler(move || {
        let _ = interrupt.send(Input::Interrupt);
    });
    spawn_reader(tx);
    let stdout = std::io::stdout();
    let mut out = std::io::BufWriter::with_capacity(1 << 16, stdout.lock());
    let mut reply = String::new();
    let (mut lines, mut frames, mut rejected) = (0u64, 0u64, 0u64);
    let mut released = false;
    let end: Result<RunEnd> = loop {
        let msg = match rx.try_recv() {
            Ok(m) => m,
            Err(TryRecvError::Empty) => {
                if out.flush().is_err() {
                    break Ok(RunEnd::Completed);
                }
                match rx.recv() {
                    Ok(m) => m,
                    Err(_) => Input::Eof,
                }
            }
            Err(TryRecvError::Disconnected) => Input::Eof,
        };
        let line = match msg {
            Input::Line(l) => l,
            Input::Eof => break Ok(RunEnd::Completed),
            Input::Interrupt => break Ok(RunEnd::Interrupted),
            Input::Failed(e) => break Err(anyhow::Error::from(e).context("reading stdin")),
        };
        lines += 1;
        let kind = match session.handle(&line, &mut reply) {
            Ok(k) => k,
            Err(e) => break Err(anyhow::Error::from(e).context(format!("line {lines}"))),
        };
        match kind {
            LineKind::Frame => frames += 1,
            LineKind::Hello => {
                let c = session.client();
                eprintln!(
                    "wair-cli control: hello from {} (diagnostics {})",
                    c.client.as_deref().unwrap_or("an unnamed client"),
                    if c.diagnostics { "on" } else { "off" }
                );
            }
            LineKind::Rejected => {
                rejected += 1;
                if !a.quiet && (rejected <= REPORT_FIRST || rejected % 1000 == 0) {
                    let why = serde_json::from_str::<wair::protocol::Reply>(&reply)
                        .ok()
                        .and_then(|r| r.error)
                        .map(|e| e.to_string())
                        .unwrap_or_default();
                    eprintln!("wair-cli control: line {lines} rejected ({rejected} so far): {why}");
                }
            }
        }
        if !released && session.released() {
            released = true;
            eprintln!("wair-cli control: released at line {lines}; the MPC drives the legs");
        }
        if out.write_all(reply.as_bytes()).and_then(|_| out.write_all(b"\n")).is_err() {
            // the client closed our stdout: the session is over
            break Ok(RunEnd::Completed);
        }
    };
    let _ = out.flush();
    let (held, onboard_rejected, skipped) =
        (session.held(), session.rejected_frames(), session.skipped_ticks());
    let (end, result) = match end {
        Ok(e) => (e, Ok(())),
        Err(e) => (RunEnd::Error { msg: format!("{e:#}") }, Err(e)),
    };
    let interrupted = matches!(end, RunEnd::Interrupted);
    let log = session.finish(end).context("finishing the log")?;
    eprintln!(
        "wair-cli control: {} after {lines} lines: {frames} frames answered, {held} held the previous command, {onboard_rejected} frames rejected by the onboard controller{}{}",
        if interrupted { "interrupted" } else if result.is_err() { "stopped" } else { "end of input" },
        if skipped > 0 { format!(", {skipped} MPC ticks skipped (solve still running)") } else { String::new() },
        log.map(|p| format!("; log {}", p.display())).unwrap_or_default()
    );
    result?;
    if interrupted {
        anyhow::bail!("interrupted");
    }
    Ok(())
}
