//! Scenario TOML: a file laid over the full default scenario, its errors naming the file, the
//! field and the line; and the default scenario as TOML with the bounds stated in comments.
use crate::bounds;
use crate::error::{RunError, TomlError};
use crate::scenario::{self, Scenario};
use std::path::Path;
use toml::de::{DeTable, DeValue};

/// Byte offset → (line, column), both 1-based, columns in characters.
fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let mut end = offset.min(text.len());
    while !text.is_char_boundary(end) {
        end -= 1;
    }
    let before = &text[..end];
    let line = before.matches('\n').count() + 1;
    let col = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, col)
}

/// The key a TOML line assigns (`a.b = …` → `a.b`), for errors the parser reports without a
/// field (a duplicate key, a syntax error after the key).
fn key_at(text: &str, offset: usize) -> Option<String> {
    let start = text[..offset.min(text.len())].rfind('\n').map_or(0, |i| i + 1);
    let line = text[start..].lines().next()?;
    let (key, _) = line.split_once('=')?;
    let key: String = key.split('.').map(|k| k.trim().trim_matches('"')).collect::<Vec<_>>().join(".");
    let plain = |c: char| c.is_ascii_alphanumeric() || c == '_' || c == '-' || c == '.';
    (!key.is_empty() && key.chars().all(plain)).then_some(key)
}

/// serde's type names in the scenario's words.
fn plain(message: &str) -> String {
    message
        .replace("expected usize", "expected an integer in [0, 18446744073709551615]")
        .replace("expected u64", "expected an integer in [0, 18446744073709551615]")
        .replace("expected u32", "expected an integer in [0, 4294967295]")
        .replace("expected u8", "expected an integer in [0, 255]")
        .replace("expected f64", "expected a number")
}

/// Recursively replaces the entries of `base` by those of `top` (tables merge, values replace).
fn overlay<'a>(base: &mut DeTable<'a>, top: DeTable<'a>) {
    for (k, v) in top {
        let key: &str = k.get_ref();
        match (base.get_mut(key).map(|b| b.get_mut()), v.get_ref()) {
            (Some(DeValue::Table(b)), DeValue::Table(_)) => {
                let DeValue::Table(t) = v.into_inner() else { unreachable!("matched a table") };
                overlay(b, t);
            }
            _ => {
                base.insert(k, v);
            }
        }
    }
}

/// Parses `text` (from `file`, if given) laid over the default scenario.
pub(crate) fn parse(text: &str, file: Option<&Path>) -> Result<Scenario, RunError> {
    let err = |field: Option<String>, span: Option<std::ops::Range<usize>>, message: &str| {
        RunError::Toml(Box::new(TomlError {
            file: file.map(Path::to_path_buf),
            field,
            at: span.map(|s| line_col(text, s.start)),
            message: plain(message),
        }))
    };
    let user = DeTable::parse(text)
        .map_err(|e| err(e.span().and_then(|s| key_at(text, s.start)), e.span(), e.message()))?;
    let defaults_text = toml::to_string(&Scenario::default())
        .map_err(|e| err(None, None, &format!("the default scenario does not serialise: {e}")))?;
    // the defaults' spans point into their own text; only the user's values can be wrong
    let defaults = DeTable::parse(&defaults_text).map_err(|e| err(None, None, e.message()))?;
    let mut merged = defaults.into_inner();
    overlay(&mut merged, user.into_inner());
    let de = toml::Deserializer::from(toml::Spanned::new(0..text.len(), merged));
    serde_path_to_error::deserialize(de).map_err(|e| {
        let field = e.path().to_string();
        let inner = e.into_inner();
        err(Some(field).filter(|f| f != "."), inner.span(), inner.message())
    })
}

/// Reads and parses a scenario file.
pub(crate) fn load(path: &Path) -> Result<Scenario, RunError> {
    let text = std::fs::read_to_string(path)
        .map_err(|source| RunError::Read { path: path.to_path_buf(), source })?;
    parse(&text, Some(path))
}

/// `(section, key, comment)`: the bounds and ranges that drive a run's memory and time.
fn annotations() -> Vec<(&'static str, &'static str, String)> {
    let c = &colloc::bounds::KNOTS_WHY;
    vec![
        ("", "duration_s", format!("range {}: the run's time cap", scenario::DURATION_S)),
        ("", "mpc_rate_hz", format!("range {}, a divisor of the physics rate", scenario::MPC_RATE_HZ)),
        ("", "seed", format!("0 to {} (TOML integers are signed 64-bit)", bounds::SEED_MAX)),
        ("mpc", "cold_start_iterations", format!("1 to {}", bounds::SCP_ITERATIONS_MAX)),
        (
            "mpc.problem",
            "knots",
            format!(
                "2 to {} ({c}); full transcription: knots × intervals_per_period ≤ {}",
                bounds::KNOTS_MAX,
                bounds::FULL_MPC_KNOT_INTERVALS_MAX
            ),
        ),
        ("mpc.problem", "intervals_per_period", format!("1 to {}", bounds::INTERVALS_PER_PERIOD_MAX)),
        (
            "mpc.scp",
            "max_iterations",
            format!("1 to {} (SCP iterations per tick)", bounds::SCP_ITERATIONS_MAX),
        ),
        (
            "mpc.scp",
            "qp_max_iter",
            format!("1 to {} (Clarabel iterations per QP)", bounds::QP_ITERATIONS_MAX),
        ),
        (
            "terrain",
            "segments",
            format!("[[angle_deg, length_m], …], at most {} segments", sim::terrain::MAX_SEGMENTS),
        ),
    ]
}

/// Keys the default leaves out (absent means something of its own), shown commented out with an
/// example value: `(section, key, example, what absent means)`.
const ABSENT_BY_DEFAULT: [(&str, &str, &str, &str); 1] =
    [("terrain", "segments", "[[0.0, 0.6], [45.0, 3.0]]", "absent: the single slope of `slope_deg`")];

/// The default scenario as TOML with the bounds of [`annotations`] as trailing comments.
pub(crate) fn annotated_default() -> String {
    let notes = annotations();
    let mut section = String::new();
    let mut out = String::new();
    for line in Scenario::default_toml().lines() {
        let t = line.trim();
        if let Some(name) = t.strip_prefix('[').and_then(|s| s.strip_suffix(']')) {
            section = name.trim_matches(|c| c == '[' || c == ']').to_owned();
            out.push_str(line);
            out.push('\n');
            for (_, key, example, absent) in ABSENT_BY_DEFAULT.iter().filter(|a| a.0 == section) {
                let note = notes.iter().find(|(s, k, _)| *s == section && k == key).map(|n| n.2.as_str());
                out.push_str(&format!("# {key} = {example}  # {}; {absent}\n", note.unwrap_or("")));
            }
            continue;
        }
        out.push_str(line);
        let key = t.split_once('=').map(|(k, _)| k.trim());
        if let Some((_, _, note)) = notes.iter().find(|(s, k, _)| *s == section && Some(*k) == key) {
            out.push_str("  # ");
            out.push_str(note);
        }
        out.push('\n');
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn toml_error(text: &str) -> TomlError {
        match parse(text, Some(Path::new("run.toml"))) {
            Err(RunError::Toml(e)) => *e,
            other => panic!("{text:?}: expected a TOML error, got {other:?}"),
        }
    }

    /// Type and overflow errors name the file, the field and the line (and the column).
    #[test]
    fn type_and_overflow_errors_name_file_field_and_line() {
        let cases: [(&str, &str, usize, &str); 7] = [
            ("slope_deg = 30\nseed = 18446744073709551615\n", "seed", 2, "9223372036854775807"),
            ("seed = 18446744073709551616\n", "seed", 1, ""),
            ("seed = -1\n", "seed", 1, "[0, 18446744073709551615]"),
            (
                "# a comment\n\n[mpc.problem]\nknots = -3\n",
                "mpc.problem.knots",
                4,
                "[0, 18446744073709551615]",
            ),
            ("slope_deg = \"steep\"\n", "slope_deg", 1, "expected a number"),
            ("[mpc.scp]\nqp_max_iter = 5000000000\n", "mpc.scp.qp_max_iter", 2, "[0, 4294967295]"),
            ("thrust = 1\n", "thrust", 1, "boolean"),
        ];
        for (text, field, line, says) in cases {
            let e = toml_error(text);
            assert_eq!(e.file.as_deref(), Some(Path::new("run.toml")), "{text:?}");
            assert_eq!(e.field.as_deref(), Some(field), "{text:?}: {e}");
            assert_eq!(e.at.map(|(l, _)| l), Some(line), "{text:?}: {e}");
            let msg = e.to_string();
            assert!(msg.starts_with(&format!("run.toml:{line}:")) && msg.contains(field), "{msg}");
            assert!(msg.contains(says), "{text:?}: {msg}");
        }
        // an unknown key names itself, a syntax error its line
        let e = toml_error("[mpc.problem]\nknotz = 3\n");
        assert!(e.to_string().contains("knotz") && e.at.is_some_and(|(l, _)| l == 2), "{e}");
        let e = toml_error("slope_deg = 30\nmu = = 1\n");
        assert_eq!((e.at.map(|(l, _)| l), e.field.as_deref()), (Some(2), Some("mu")), "{e}");
        // a key given twice: the parser's error, with the key of its line
        let e = toml_error("plant.dt = 0.001\nplant.dt = 0.002\n");
        assert_eq!((e.at.map(|(l, _)| l), e.field.as_deref()), (Some(2), Some("plant.dt")), "{e}");
        // the largest seed TOML holds is accepted
        let s = parse("seed = 9223372036854775807\n", None).unwrap();
        assert_eq!(s.seed, bounds::SEED_MAX);
    }

    #[test]
    fn a_missing_file_is_named() {
        let e = load(Path::new("/no/such/run.toml")).unwrap_err();
        assert!(matches!(e, RunError::Read { .. }) && e.is_input(), "{e:?}");
        assert!(e.to_string().contains("/no/such/run.toml"), "{e}");
    }

    /// `config --print-default`'s comments state every size bound, and the text still parses.
    #[test]
    fn the_annotated_default_states_the_bounds_and_parses() {
        let text = annotated_default();
        for (section, key, note) in annotations() {
            let line = text
                .lines()
                .map(|l| l.trim_start().trim_start_matches("# "))
                .find(|l| l.starts_with(&format!("{key} =")) && l.contains(&note))
                .unwrap_or_else(|| panic!("[{section}] {key}: no comment in\n{text}"));
            assert!(line.contains("  # "), "{line}");
        }
        assert!(text.contains(&format!("knots = 9  # 2 to {}", bounds::KNOTS_MAX)), "{text}");
        assert_eq!(parse(&text, None).unwrap(), Scenario::default());
    }
}
