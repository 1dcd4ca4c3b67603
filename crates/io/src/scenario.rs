//! Scenario files (RON).
//!
//! A scenario is a RON file of [`hotfrac_scenario::Scenario`]; enum variants are written in
//! snake_case and newtype variants may be written with their fields directly
//! (`random(r_min_m: 4e-4)`; RON's `unwrap_variant_newtypes` extension is on by default).
//! Errors say the file, line and column, the field, and what is allowed: syntax and unknown
//! fields come from the RON parser with their position; out-of-range values come from
//! [`Scenario::validate`] and are placed on the line where the field is written. Bytes that
//! are not UTF-8 are refused with their byte offset ([`parse_scenario_bytes`]).

use hotfrac_scenario::Scenario;
use ron::extensions::Extensions;
use std::fmt;
use std::path::{Path, PathBuf};

/// One problem in a scenario file.
#[derive(Debug, Clone, PartialEq)]
pub struct ScenarioProblem {
    /// 1-based line, if known.
    pub line: Option<usize>,
    /// 1-based column, if known.
    pub column: Option<usize>,
    /// What is wrong, with the field and what is allowed.
    pub message: String,
}

/// A scenario file that cannot be used.
#[derive(Debug, Clone, PartialEq)]
pub struct ScenarioError {
    /// The file.
    pub path: PathBuf,
    /// Every problem found.
    pub problems: Vec<ScenarioProblem>,
}

impl fmt::Display for ScenarioError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (k, p) in self.problems.iter().enumerate() {
            if k > 0 {
                writeln!(f)?;
            }
            write!(f, "{}", self.path.display())?;
            if let Some(l) = p.line {
                write!(f, ":{l}")?;
                if let Some(c) = p.column {
                    write!(f, ":{c}")?;
                }
            }
            write!(f, ": {}", p.message)?;
        }
        Ok(())
    }
}

impl std::error::Error for ScenarioError {}

/// Parse scenario text; `path` is only used in messages.
pub fn parse_scenario(text: &str, path: &Path) -> Result<Scenario, ScenarioError> {
    let opts = ron::Options::default()
        .with_default_extension(Extensions::UNWRAP_VARIANT_NEWTYPES | Extensions::IMPLICIT_SOME);
    let s: Scenario = opts.from_str(text).map_err(|e| {
        let message = match field_before(text, e.span.start.line, e.span.start.col) {
            Some(f) if !matches!(e.code, ron::Error::NoSuchStructField { .. }) => {
                format!("field `{f}`: {}", e.code)
            }
            _ => format!("{}", e.code),
        };
        ScenarioError {
            path: path.to_path_buf(),
            problems: vec![ScenarioProblem {
                line: Some(e.span.start.line),
                column: Some(e.span.start.col),
                message,
            }],
        }
    })?;
    s.validate().map_err(|errs| ScenarioError {
        path: path.to_path_buf(),
        problems: errs
            .iter()
            .map(|e| {
                let (line, column) = locate_field(text, &e.field);
                ScenarioProblem {
                    line,
                    column,
                    message: e.to_string(),
                }
            })
            .collect(),
    })?;
    Ok(s)
}

/// Parse the bytes of a scenario file; `path` is only used in messages. Bytes that are not
/// UTF-8 are refused with their byte offset (and the line and column where they start).
pub fn parse_scenario_bytes(bytes: &[u8], path: &Path) -> Result<Scenario, ScenarioError> {
    match std::str::from_utf8(bytes) {
        Ok(text) => parse_scenario(text, path),
        Err(e) => {
            let at = e.valid_up_to();
            // The prefix up to `at` is valid UTF-8 by the definition of `valid_up_to`.
            let before = std::str::from_utf8(&bytes[..at]).unwrap_or("");
            let line = before.matches('\n').count() + 1;
            let column = before[before.rfind('\n').map_or(0, |p| p + 1)..]
                .chars()
                .count()
                + 1;
            let shown: Vec<String> = bytes[at..]
                .iter()
                .take(e.error_len().unwrap_or(bytes.len() - at).clamp(1, 4))
                .map(|b| format!("0x{b:02X}"))
                .collect();
            Err(ScenarioError {
                path: path.to_path_buf(),
                problems: vec![ScenarioProblem {
                    line: Some(line),
                    column: Some(column),
                    message: format!(
                        "the file is not UTF-8 text: invalid byte(s) {} at byte offset {at}; \
                         scenario files must be UTF-8",
                        shown.join(" ")
                    ),
                }],
            })
        }
    }
}

/// Read and parse a scenario file.
pub fn load_scenario(path: &Path) -> Result<Scenario, ScenarioError> {
    let bytes = std::fs::read(path).map_err(|e| ScenarioError {
        path: path.to_path_buf(),
        problems: vec![ScenarioProblem {
            line: None,
            column: None,
            message: format!("cannot read the scenario file: {e}"),
        }],
    })?;
    parse_scenario_bytes(&bytes, path)
}

/// The field whose value starts at (line, col): the identifier before the nearest `:` behind
/// that position, if the value follows one.
fn field_before(text: &str, line: usize, col: usize) -> Option<String> {
    let start = text
        .split_inclusive('\n')
        .take(line.saturating_sub(1))
        .map(str::len)
        .sum::<usize>();
    let line_text = text[start..].lines().next().unwrap_or("");
    let offset = start
        + line_text
            .char_indices()
            .nth(col.saturating_sub(1))
            .map_or(line_text.len(), |(b, _)| b);
    let before = text.get(..offset)?.trim_end();
    let before = before.strip_suffix(':')?.trim_end();
    let ident: String = before
        .chars()
        .rev()
        .take_while(|c| c.is_alphanumeric() || *c == '_')
        .collect::<Vec<_>>()
        .into_iter()
        .rev()
        .collect();
    (!ident.is_empty()).then_some(ident)
}

/// Line and column of the last segment of a dotted field path (`a.b.c` → `c:`), searching
/// after the earlier segments in order; (None, None) if the field is not written (a default).
fn locate_field(text: &str, dotted: &str) -> (Option<usize>, Option<usize>) {
    let mut from = 0;
    let mut found = None;
    for seg in dotted.split('.') {
        let mut search = from;
        let mut hit = None;
        while let Some(k) = text[search..].find(seg) {
            let at = search + k;
            let before_ok = at == 0
                || !text[..at]
                    .chars()
                    .next_back()
                    .is_some_and(|c| c.is_alphanumeric() || c == '_');
            let rest = text[at + seg.len()..].trim_start();
            let after_ok = rest.starts_with(':') || rest.starts_with('(');
            if before_ok && after_ok {
                hit = Some(at);
                break;
            }
            search = at + seg.len();
        }
        if let Some(at) = hit {
            from = at + seg.len();
            found = Some(at);
        }
    }
    match found {
        Some(at) => {
            let line = text[..at].matches('\n').count() + 1;
            let col = at - text[..at].rfind('\n').map_or(0, |p| p + 1) + 1;
            (Some(line), Some(col))
        }
        None => (None, None),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_minimal_file_parses_with_defaults() {
        let s = parse_scenario(
            "(name: \"t\", test: uniaxial_compression(velocity_m_s: 0.1))",
            Path::new("t.ron"),
        )
        .unwrap();
        assert_eq!(s.name, "t");
        match s.test {
            hotfrac_scenario::LabTest::UniaxialCompression(l) => {
                assert_eq!(l.velocity_m_s, 0.1);
                assert_eq!(l.settle_steps, 2000);
            }
            _ => panic!(),
        }
    }

    #[test]
    fn unknown_fields_name_file_line_and_column_and_what_is_allowed() {
        let text = "(\n  name: \"t\",\n  specimen: (widht_m: 0.05),\n)";
        let e = parse_scenario(text, Path::new("bad.ron")).unwrap_err();
        let msg = e.to_string();
        assert!(msg.starts_with("bad.ron:3:"), "{msg}");
        assert!(msg.contains("widht_m"), "{msg}");
        assert!(msg.contains("width_m"), "{msg}");
    }

    #[test]
    fn heat_and_treatment_sections_parse_and_their_mistakes_are_placed() {
        let ok = parse_scenario(
            "(name: \"h\", heat: (conductivity_w_mk: 2.5, expansion: uniform(min: 1e-6, max: 5e-6)),\n treatment: (target_c: 300.0))",
            Path::new("h.ron"),
        )
        .unwrap();
        assert_eq!(ok.heat.unwrap().conductivity_w_mk, 2.5);
        assert_eq!(ok.treatment.unwrap().target_c, 300.0);
        let text = "(\n  name: \"h\",\n  heat: (\n    conductivty_w_mk: 3.0,\n  ),\n)";
        let msg = parse_scenario(text, Path::new("bad.ron"))
            .unwrap_err()
            .to_string();
        assert!(msg.starts_with("bad.ron:4:"), "{msg}");
        assert!(msg.contains("conductivity_w_mk"), "{msg}");
        let text = "(\n  name: \"h\",\n  treatment: (target_c: 600.0),\n)";
        let msg = parse_scenario(text, Path::new("bad.ron"))
            .unwrap_err()
            .to_string();
        assert!(msg.contains("field `treatment`"), "{msg}");
        assert!(msg.contains("heat"), "{msg}");
    }

    #[test]
    fn out_of_range_values_are_placed_on_their_line() {
        let text = "(\n  name: \"t\",\n  integration: (\n    safety_factor: 1.5,\n  ),\n)";
        let e = parse_scenario(text, Path::new("bad.ron")).unwrap_err();
        let msg = e.to_string();
        assert!(
            msg.starts_with("bad.ron:4:5: field `integration.safety_factor`"),
            "{msg}"
        );
        assert!(msg.contains("≤ 1"), "{msg}");
    }
}
