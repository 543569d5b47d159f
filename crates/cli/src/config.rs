//! `wair-cli config`: print the default scenario (with its bounds) or check a scenario file.
use crate::InputError;
use anyhow::Result;
use clap::Args;
use std::path::{Path, PathBuf};
use wair::{bounds, RunError, Scenario};

/// Arguments of `wair-cli config`.
#[derive(Args, Debug)]
pub struct ConfigArgs {
    /// Print the full default scenario as TOML, the bounds of the sizes that drive memory and
    /// time in comments.
    #[arg(long)]
    print_default: bool,
    /// Check a scenario file and print it with every default filled in.
    #[arg(long)]
    check: Option<PathBuf>,
}

/// A scenario error as the CLI reports it: bad input (exit code 2) or a run-time failure.
pub fn run_error(e: RunError) -> anyhow::Error {
    if e.is_input() {
        InputError(e.to_string()).into()
    } else {
        e.into()
    }
}

/// Reads a scenario file; errors name the file, the field and the line.
pub fn load(path: &Path) -> Result<Scenario> {
    Scenario::load(path).map_err(run_error)
}

/// Runs `wair-cli config`.
pub fn config(a: ConfigArgs) -> Result<()> {
    if let Some(p) = &a.check {
        let s = load(p)?;
        s.validate().map_err(run_error)?;
        let text = toml::to_string_pretty(&s).map_err(|e| InputError(format!("{}: {e}", p.display())))?;
        outfile::stdout(&text)?;
        return Ok(());
    }
    if a.print_default {
        let header = format!(
            "# wair scenario: every field is optional; this is the full default (the 45° WAIR climb).\n\
             # Shared quantities (slope, friction, thrust, gait, speed, robot, seed) are set at the top\n\
             # level only; the same fields inside [plant] and [mpc] must stay at these defaults.\n\
             # Sizes that drive memory and time are bounded (measured on the development machine); the\n\
             # bounds are in the comments. Batch commands: sweep --slopes takes at most {} slopes,\n\
             # --jobs at most {}.\n",
            bounds::SWEEP_SLOPES_MAX,
            bounds::JOBS_MAX
        );
        outfile::stdout(&(header + &Scenario::default_toml_annotated()))?;
        return Ok(());
    }
    Err(InputError("wair-cli config: use --print-default or --check FILE".into()).into())
}
