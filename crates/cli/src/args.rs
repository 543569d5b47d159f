//! Argument types shared by the subcommands: the names of gaits and transcriptions as clap value
//! enums (spelled by their crates' `as_str`), numeric parsers whose errors state the range, and
//! the check of an output directory.
use crate::InputError;
use clap::builder::PossibleValue;
use clap::ValueEnum;
use colloc::Formulation;
use std::path::Path;
use wair::{bounds, Estimator, GaitKind};

/// `--gait`: the names of [`GaitKind::as_str`] (`walking-trot` accepted too).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct GaitArg(pub GaitKind);

const GAITS: [GaitArg; GaitKind::ALL.len()] = {
    let mut out = [GaitArg(GaitKind::Trot); GaitKind::ALL.len()];
    let mut i = 0;
    while i < out.len() {
        out[i] = GaitArg(GaitKind::ALL[i]);
        i += 1;
    }
    out
};

impl ValueEnum for GaitArg {
    fn value_variants<'a>() -> &'a [Self] {
        &GAITS
    }

    fn to_possible_value(&self) -> Option<PossibleValue> {
        let name = self.0.as_str();
        let v = PossibleValue::new(name);
        Some(if name.contains('_') { v.alias(name.replace('_', "-")) } else { v })
    }
}

/// `--estimator`: what the controller knows — `kf` (the onboard estimator on the sensor frames,
/// the default), `truth` (the plant's true state and slope, the comparison mode) or `shadow`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct EstimatorArg(pub Estimator);

const ESTIMATORS: [EstimatorArg; 3] =
    [EstimatorArg(Estimator::Kf), EstimatorArg(Estimator::Truth), EstimatorArg(Estimator::Shadow)];

impl ValueEnum for EstimatorArg {
    fn value_variants<'a>() -> &'a [Self] {
        &ESTIMATORS
    }

    fn to_possible_value(&self) -> Option<PossibleValue> {
        Some(PossibleValue::new(self.0.name()))
    }
}

/// `--formulation`: the names of [`Formulation::NAMES`], each with its default settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FormulationArg(pub Formulation);

const FORMULATIONS: [FormulationArg; Formulation::NAMES.len()] = [
    // the order of `Formulation::NAMES`; the test below keeps them in step
    FormulationArg(Formulation::Full),
    FormulationArg(Formulation::torso()),
];

impl ValueEnum for FormulationArg {
    fn value_variants<'a>() -> &'a [Self] {
        &FORMULATIONS
    }

    fn to_possible_value(&self) -> Option<PossibleValue> {
        Some(PossibleValue::new(self.0.as_str()))
    }
}

/// An integer flag in `[lo, hi]`; the error states the range (and `why` the upper end).
fn integer(s: &str, lo: i128, hi: i128, why: &str) -> Result<i128, String> {
    let v: i128 = s.trim().parse().map_err(|_| format!("expected an integer in [{lo}, {hi}]"))?;
    if v < lo || v > hi {
        let why = if why.is_empty() { String::new() } else { format!(" ({why})") };
        return Err(format!("{v} is outside [{lo}, {hi}]{why}"));
    }
    Ok(v)
}

/// `--seed`: 0 to [`bounds::SEED_MAX`].
pub fn seed(s: &str) -> Result<u64, String> {
    integer(s, 0, bounds::SEED_MAX.into(), bounds::SEED_WHY).map(|v| v as u64)
}

/// `--jobs`: 1 to [`bounds::JOBS_MAX`].
pub fn jobs(s: &str) -> Result<usize, String> {
    integer(s, 1, bounds::JOBS_MAX as i128, bounds::JOBS_WHY).map(|v| v as usize)
}

/// `plan --knots`: knot intervals per gait cycle, 1 to [`bounds::INTERVALS_PER_PERIOD_MAX`].
pub fn intervals(s: &str) -> Result<usize, String> {
    let max = bounds::INTERVALS_PER_PERIOD_MAX as i128;
    integer(s, 1, max, colloc::bounds::INTERVALS_PER_PERIOD_WHY).map(|v| v as usize)
}

/// `plan --cycles`: 1 to [`bounds::KNOTS_MAX`] − 1 (the horizon's knots are bounded too).
pub fn cycles(s: &str) -> Result<usize, String> {
    integer(s, 1, bounds::KNOTS_MAX as i128 - 1, "the horizon has at most 129 knots").map(|v| v as usize)
}

/// `report --snapshots`: 1 to [`crate::report::SNAPSHOTS_MAX`].
pub fn snapshots(s: &str) -> Result<usize, String> {
    let max = crate::report::SNAPSHOTS_MAX as i128;
    integer(s, 1, max, "the strip is 300 px wide per instant").map(|v| v as usize)
}

/// `report --window`: a duration in (0, 1e6] s (a NaN, negative or zero window is refused, not
/// ignored).
pub fn window(s: &str) -> Result<f64, String> {
    let v: f64 = s.trim().parse().map_err(|_| "expected a number of seconds in (0, 1e6]".to_owned())?;
    if !(v.is_finite() && v > 0.0 && v <= 1e6) {
        return Err(format!("{v} is outside (0, 1e6] s"));
    }
    Ok(v)
}

/// An output directory (`--out`): created if missing; `-` and anything but a directory refused
/// (exit code 2, naming the flag and the path).
pub fn output_dir(flag: &str, dir: &Path) -> anyhow::Result<()> {
    if outfile::is_stdout(dir) {
        return Err(
            InputError(format!("{flag} {}: a directory is needed here, not stdout", dir.display())).into()
        );
    }
    std::fs::create_dir_all(dir).map_err(|e| InputError(format!("{flag} {}: {e}", dir.display())))?;
    Ok(())
}

/// `--shard i/n` (sweep, campaign): shard `i` of `n`, 0-based; anything else is bad input naming
/// the flag.
pub fn shard(s: &str) -> Result<(usize, usize), InputError> {
    let bad = || InputError(format!("--shard {s:?}: expected i/n with 0 <= i < n"));
    let (i, n) = s.split_once('/').ok_or_else(bad)?;
    let (i, n): (usize, usize) = (i.trim().parse().map_err(|_| bad())?, n.trim().parse().map_err(|_| bad())?);
    if n == 0 || i >= n {
        return Err(bad());
    }
    Ok((i, n))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn value_enums_spell_the_crates_names() {
        let names: Vec<String> = GaitArg::value_variants()
            .iter()
            .map(|g| g.to_possible_value().unwrap().get_name().to_owned())
            .collect();
        let want: Vec<&str> = GaitKind::ALL.iter().map(|g| g.as_str()).collect();
        assert_eq!(names, want);
        assert_eq!(GaitArg::from_str("walking-trot", false), Ok(GaitArg(GaitKind::WalkingTrot)));
        let names: Vec<String> = FormulationArg::value_variants()
            .iter()
            .map(|f| f.to_possible_value().unwrap().get_name().to_owned())
            .collect();
        assert_eq!(names, Formulation::NAMES);
        for (f, name) in FormulationArg::value_variants().iter().zip(Formulation::NAMES) {
            assert_eq!(Some(f.0), Formulation::from_name(name));
        }
    }

    #[test]
    fn integer_flags_state_their_range() {
        assert_eq!(seed("9223372036854775807"), Ok(bounds::SEED_MAX));
        let e = seed("-1").unwrap_err();
        assert!(e.contains("-1 is outside [0, 9223372036854775807]"), "{e}");
        assert!(seed("18446744073709551615").unwrap_err().contains("is outside"));
        assert!(seed("x").unwrap_err().contains("expected an integer"));
        assert_eq!(jobs("64"), Ok(64));
        assert!(jobs("65").unwrap_err().contains("[1, 64]"));
        assert!(jobs("0").is_err());
        assert_eq!(intervals("64"), Ok(64));
        assert!(intervals("65").is_err() && intervals("-16").is_err());
        assert_eq!(cycles("128"), Ok(128));
        assert!(cycles("129").is_err());
        assert_eq!(window("2.5"), Ok(2.5));
        for bad in ["0", "-1", "nan", "inf", "1e7"] {
            assert!(window(bad).unwrap_err().contains("is outside (0, 1e6] s"), "{bad}");
        }
    }
}
