//! Sweep files (RON): a base scenario and the fields to vary, as data.
//!
//! ```text
//! (
//!   scenario: "ucs.ron",
//!   vary: [
//!     (field: "material.youngs_modulus_pa", values: [30e9, 37e9]),
//!     (field: "seed", values: [1, 2, 3]),
//!   ],
//!   mode: grid,
//! )
//! ```
//!
//! * `scenario` is the base scenario file, relative to the sweep file.
//! * `vary` lists dotted paths into the scenario and the values each takes. A path names the
//!   fields as they are written in scenario files; an enum is entered through its variant's
//!   name (`test.uniaxial_compression.velocity_m_s`, `specimen.packing.random.r_min_m`).
//!   Values are RON numbers, strings, booleans, lists or `( … )` structs.
//! * `mode: grid` (the default) takes the Cartesian product, the first field outermost (the
//!   last one varies fastest); `mode: zip` takes the k-th value of every field for point k, so
//!   every list must have the same length.
//!
//! A point's scenario is made by editing the base scenario as a serde value tree (no code per
//! field): the base scenario is encoded to a JSON value, each varied field's node is replaced,
//! and the tree is decoded back into a [`Scenario`] and validated with
//! [`Scenario::validate`], the same rules as a scenario file. A path that leads to no field,
//! a value of the wrong type and a value out of range are refused naming the field and the
//! point, at the line and column where the field is written in the sweep file.

use crate::scenario::{load_scenario, ScenarioError, ScenarioProblem};
use crate::{read_summary, write_atomic, IoError};
use hotfrac_scenario::{short_number, PackingSource, Scenario};
use ron::extensions::Extensions;
use serde::Deserialize;
use serde_json::Value as Json;
use std::path::{Path, PathBuf};

/// How the value lists of a sweep combine into points.
#[derive(Clone, Copy, Debug, Default, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum SweepMode {
    /// Cartesian product of every list (the first field outermost).
    #[default]
    Grid,
    /// Point k takes the k-th value of every list (all lists of one length).
    Zip,
}

/// One varied field of a sweep file.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Vary {
    /// Dotted path into the scenario, e.g. `material.youngs_modulus_pa`.
    pub field: String,
    /// The values the field takes (at least one).
    pub values: Vec<ron::Value>,
}

/// A sweep file as written.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct SweepFile {
    /// The base scenario file, relative to the sweep file.
    pub scenario: PathBuf,
    /// The fields to vary, in order (no field twice).
    #[serde(default)]
    pub vary: Vec<Vary>,
    /// How the lists combine (default: grid).
    #[serde(default)]
    pub mode: SweepMode,
}

/// One point of an expanded sweep.
#[derive(Clone, Debug, PartialEq)]
pub struct SweepPoint {
    /// 0-based index of the point in the sweep's order.
    pub index: usize,
    /// `(field, value)` of every varied field, in the order of `vary`.
    pub values: Vec<(String, Json)>,
    /// The point's scenario, validated.
    pub scenario: Scenario,
}

impl SweepPoint {
    /// A short label of the point's values: `<last segment>=<value>` joined by `_`, limited to
    /// characters safe in file names (anything else becomes `-`) and to 80 characters.
    pub fn label(&self) -> String {
        let mut parts = Vec::new();
        for (field, v) in &self.values {
            let name = field.rsplit('.').next().unwrap_or(field);
            parts.push(format!("{name}={}", value_text(v)));
        }
        let s: String = if parts.is_empty() {
            "base".to_string()
        } else {
            parts.join("_")
        };
        s.chars()
            .map(|c| {
                if c.is_ascii_alphanumeric() || matches!(c, '.' | '_' | '=' | '-' | '+') {
                    c
                } else {
                    '-'
                }
            })
            .take(80)
            .collect()
    }

    /// The point's run directory name: `<index>_<label>`, the index zero-padded to `width`.
    pub fn dir_name(&self, width: usize) -> String {
        format!("{:0width$}_{}", self.index, self.label())
    }
}

/// An expanded sweep: its points and the directory the base scenario's relative paths are
/// resolved against.
#[derive(Clone, Debug, PartialEq)]
pub struct Sweep {
    /// The sweep file.
    pub path: PathBuf,
    /// The base scenario file (the sweep's `scenario`, resolved against the sweep file).
    pub scenario_path: PathBuf,
    /// The varied fields, in order.
    pub fields: Vec<String>,
    /// Every point, in order.
    pub points: Vec<SweepPoint>,
}

impl Sweep {
    /// The zero-padding width of point indices in directory names (at least 3 digits).
    pub fn index_width(&self) -> usize {
        let n = self.points.len().saturating_sub(1).max(1);
        (n.ilog10() as usize + 1).max(3)
    }

    /// The directory name of every point, in order.
    pub fn dir_names(&self) -> Vec<String> {
        let w = self.index_width();
        self.points.iter().map(|p| p.dir_name(w)).collect()
    }
}

/// The text of a value as it appears in labels and tables: numbers and strings plain, other
/// values as compact JSON.
pub fn value_text(v: &Json) -> String {
    match v {
        Json::Number(n) => match (n.as_i64(), n.as_u64(), n.as_f64()) {
            (Some(i), _, _) => i.to_string(),
            (_, Some(u), _) => u.to_string(),
            (_, _, Some(f)) => short_number(f),
            _ => n.to_string(),
        },
        Json::String(s) => s.clone(),
        other => other.to_string(),
    }
}

fn problem(line: Option<usize>, column: Option<usize>, message: String) -> ScenarioProblem {
    ScenarioProblem {
        line,
        column,
        message,
    }
}

/// Parse sweep text (without expanding it); `path` is only used in messages.
pub fn parse_sweep_file(text: &str, path: &Path) -> Result<SweepFile, ScenarioError> {
    let opts = ron::Options::default()
        .with_default_extension(Extensions::UNWRAP_VARIANT_NEWTYPES | Extensions::IMPLICIT_SOME);
    let f: SweepFile = opts.from_str(text).map_err(|e| ScenarioError {
        path: path.to_path_buf(),
        problems: vec![problem(
            Some(e.span.start.line),
            Some(e.span.start.col),
            format!("{}", e.code),
        )],
    })?;
    let mut problems = Vec::new();
    for (k, v) in f.vary.iter().enumerate() {
        let (line, column) = locate_vary(text, &v.field);
        if v.values.is_empty() {
            problems.push(problem(
                line,
                column,
                format!(
                    "field `{}`: `values` is empty; give at least one value",
                    v.field
                ),
            ));
        }
        if f.vary[..k].iter().any(|o| o.field == v.field) {
            problems.push(problem(
                line,
                column,
                format!("field `{}` is varied twice; list each field once", v.field),
            ));
        }
    }
    if f.mode == SweepMode::Zip {
        if let Some(first) = f.vary.first() {
            for v in &f.vary[1..] {
                if v.values.len() != first.values.len() {
                    let (line, column) = locate_vary(text, &v.field);
                    problems.push(problem(
                        line,
                        column,
                        format!(
                            "mode zip: field `{}` has {} values but `{}` has {}; every list \
                             must have the same length",
                            v.field,
                            v.values.len(),
                            first.field,
                            first.values.len()
                        ),
                    ));
                }
            }
        }
    }
    if problems.is_empty() {
        Ok(f)
    } else {
        Err(ScenarioError {
            path: path.to_path_buf(),
            problems,
        })
    }
}

/// The value indices of every point: grid (first list outermost) or zip.
pub fn combinations(lengths: &[usize], mode: SweepMode) -> Vec<Vec<usize>> {
    match mode {
        SweepMode::Zip => {
            let n = lengths.first().copied().unwrap_or(1);
            (0..n).map(|k| vec![k; lengths.len()]).collect()
        }
        SweepMode::Grid => {
            let mut out = vec![Vec::new()];
            for &len in lengths {
                out = out
                    .into_iter()
                    .flat_map(|prefix| {
                        (0..len).map(move |k| {
                            let mut p = prefix.clone();
                            p.push(k);
                            p
                        })
                    })
                    .collect();
            }
            out
        }
    }
}

/// Replace the node at the dotted `field` of `tree` by `value`. Errors say which segment
/// leads nowhere and what the node there holds.
pub fn set_field(tree: &mut Json, field: &str, value: Json) -> Result<(), String> {
    let segs: Vec<&str> = field.split('.').collect();
    if segs.iter().any(|s| s.is_empty()) {
        return Err(format!("`{field}` is not a dotted path of field names"));
    }
    let mut node = tree;
    for (k, seg) in segs.iter().enumerate() {
        let here = segs[..k].join(".");
        let within = if here.is_empty() {
            "the scenario".to_string()
        } else {
            format!("`{here}`")
        };
        node = match node {
            Json::Object(map) => {
                if !map.contains_key(*seg) {
                    let known: Vec<&str> = map.keys().map(String::as_str).collect();
                    return Err(format!(
                        "unknown field `{seg}` in {within}; it has: {}",
                        known.join(", ")
                    ));
                }
                map.get_mut(*seg)
                    .ok_or_else(|| format!("unknown field `{seg}`"))?
            }
            Json::Null => {
                return Err(format!(
                    "{within} is not set in the base scenario, so it has no field `{seg}`; \
                     set {within} there to vary its fields"
                ))
            }
            Json::String(s) => {
                return Err(format!("{within} is `{s}`, which has no field `{seg}`"))
            }
            other => {
                return Err(format!(
                    "{within} is a {}, which has no field `{seg}`",
                    kind(other)
                ))
            }
        };
    }
    if !node.is_null() && !same_kind(node, &value) {
        return Err(format!(
            "a {} value ({}) cannot replace a {} ({})",
            kind(&value),
            value_text(&value),
            kind(node),
            value_text(node)
        ));
    }
    *node = value;
    Ok(())
}

fn kind(v: &Json) -> &'static str {
    match v {
        Json::Null => "unset",
        Json::Bool(_) => "boolean",
        Json::Number(_) => "number",
        Json::String(_) => "string",
        Json::Array(_) => "list",
        Json::Object(_) => "struct",
    }
}

fn same_kind(a: &Json, b: &Json) -> bool {
    std::mem::discriminant(a) == std::mem::discriminant(b)
}

/// Line and column of the `field: "<name>"` string of a vary entry in the sweep text.
fn locate_vary(text: &str, field: &str) -> (Option<usize>, Option<usize>) {
    let needle = format!("\"{field}\"");
    match text.find(&needle) {
        Some(at) => {
            let line = text[..at].matches('\n').count() + 1;
            let col = text[..at].chars().rev().take_while(|&c| c != '\n').count() + 1;
            (Some(line), Some(col))
        }
        None => (None, None),
    }
}

/// Expand sweep text into its points; `path` is the sweep file (its directory resolves the
/// base scenario) and `base` the base scenario, already loaded.
pub fn expand_sweep(
    text: &str,
    path: &Path,
    scenario_path: &Path,
    base: &Scenario,
) -> Result<Sweep, ScenarioError> {
    let file = parse_sweep_file(text, path)?;
    let err = |field: &str, message: String| {
        let (line, column) = locate_vary(text, field);
        ScenarioError {
            path: path.to_path_buf(),
            problems: vec![problem(line, column, message)],
        }
    };
    let tree = serde_json::to_value(base).map_err(|e| ScenarioError {
        path: scenario_path.to_path_buf(),
        problems: vec![problem(
            None,
            None,
            format!("cannot encode the scenario: {e}"),
        )],
    })?;
    // Every value as JSON, checked against its field once (before any point is built).
    let mut values: Vec<Vec<Json>> = Vec::new();
    for v in &file.vary {
        let mut list = Vec::new();
        for (k, rv) in v.values.iter().enumerate() {
            let j = serde_json::to_value(rv).map_err(|e| {
                err(
                    &v.field,
                    format!("field `{}`, value {}: cannot be used: {e}", v.field, k + 1),
                )
            })?;
            list.push(j);
        }
        values.push(list);
    }
    let lengths: Vec<usize> = values.iter().map(Vec::len).collect();
    let mut points = Vec::new();
    for (index, combo) in combinations(&lengths, file.mode).into_iter().enumerate() {
        let chosen: Vec<(String, Json)> = file
            .vary
            .iter()
            .zip(&combo)
            .zip(&values)
            .map(|((v, &k), list)| (v.field.clone(), list[k].clone()))
            .collect();
        let mut point_tree = tree.clone();
        let describe = |chosen: &[(String, Json)]| {
            let parts: Vec<String> = chosen
                .iter()
                .map(|(f, v)| format!("{f} = {}", value_text(v)))
                .collect();
            format!("point {index} ({})", parts.join(", "))
        };
        for (field, value) in &chosen {
            set_field(&mut point_tree, field, value.clone()).map_err(|m| {
                err(
                    field,
                    format!("field `{field}`, {}: {m}", describe(&chosen)),
                )
            })?;
        }
        let scenario: Scenario = serde_json::from_value(point_tree).map_err(|e| {
            // serde names no field here; every varied field is a suspect, the first is shown.
            let field = chosen.first().map_or("", |(f, _)| f.as_str());
            let fields: Vec<&str> = chosen.iter().map(|(f, _)| f.as_str()).collect();
            err(
                field,
                format!(
                    "{}: a value has the wrong type for its field ({}): {e}",
                    describe(&chosen),
                    fields.join(", ")
                ),
            )
        })?;
        if let Err(errs) = scenario.validate() {
            let first = errs.first().map(|e| e.field.clone()).unwrap_or_default();
            let at = chosen
                .iter()
                .find(|(f, _)| first == *f || first.starts_with(&format!("{f}.")))
                .map_or_else(
                    || chosen.first().map_or(String::new(), |(f, _)| f.clone()),
                    |(f, _)| f.clone(),
                );
            let msgs: Vec<String> = errs.iter().map(|e| e.to_string()).collect();
            return Err(err(
                &at,
                format!(
                    "{} is not a valid scenario: {}",
                    describe(&chosen),
                    msgs.join("; ")
                ),
            ));
        }
        points.push(SweepPoint {
            index,
            values: chosen,
            scenario,
        });
    }
    Ok(Sweep {
        path: path.to_path_buf(),
        scenario_path: scenario_path.to_path_buf(),
        fields: file.vary.iter().map(|v| v.field.clone()).collect(),
        points,
    })
}

/// Read a sweep file, load its base scenario (relative to the sweep file) and expand it.
pub fn load_sweep(path: &Path) -> Result<Sweep, ScenarioError> {
    let text = std::fs::read_to_string(path).map_err(|e| ScenarioError {
        path: path.to_path_buf(),
        problems: vec![problem(
            None,
            None,
            format!("cannot read the sweep file: {e}"),
        )],
    })?;
    let file = parse_sweep_file(&text, path)?;
    let dir = path.parent().unwrap_or(Path::new(""));
    let scenario_path = dir.join(&file.scenario);
    let base = load_scenario(&scenario_path)?;
    expand_sweep(&text, path, &scenario_path, &base)
}

/// The scenario of a point as it is written beside its outputs: its file paths (packing file
/// or table) made absolute against `base_dir` so the file runs from any directory, and
/// `save_packing`, if set, redirected to `packing.json` in the point's directory `point_dir`
/// (points must not overwrite one shared file).
pub fn point_scenario(s: &Scenario, base_dir: &Path, point_dir: &Path) -> Scenario {
    let mut s = s.clone();
    let abs = |p: &str| -> String {
        let j = base_dir.join(p);
        std::path::absolute(&j).unwrap_or(j).display().to_string()
    };
    match &mut s.specimen.packing {
        PackingSource::File(f) | PackingSource::Table(f) => f.path = abs(&f.path),
        _ => {}
    }
    if s.specimen.save_packing.is_some() {
        let p = point_dir.join("packing.json");
        s.specimen.save_packing = Some(std::path::absolute(&p).unwrap_or(p).display().to_string());
    }
    s
}

/// The RON text of a scenario, in the form scenario files are read in (newtype variants
/// unwrapped, `Some` implicit, as [`crate::scenario::parse_scenario`] reads them).
pub fn scenario_to_ron(s: &Scenario) -> Result<String, ron::Error> {
    let cfg = ron::ser::PrettyConfig::default()
        .extensions(Extensions::UNWRAP_VARIANT_NEWTYPES | Extensions::IMPLICIT_SOME);
    ron::ser::to_string_pretty(s, cfg)
}

/// Quote one CSV cell if it needs it (RFC 4180).
fn csv_cell(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

/// The table of a sweep's results: a header and one row per complete point.
#[derive(Clone, Debug, PartialEq)]
pub struct SweepTable {
    /// Column names: `point`, `dir`, the varied fields, then the summaries' numeric fields.
    pub header: Vec<String>,
    /// One row per point, cells as text (empty where a summary has no value).
    pub rows: Vec<Vec<String>>,
}

/// Build the sweep table from `(point, dir name, summary.json as a JSON object)` of every
/// complete point, in order. The numeric columns are the top-level numeric fields of the
/// summaries (the union over points, sorted by name; lists such as `stages` are left out);
/// numbers are written as serde_json writes them (shortest text that reads back to the same
/// f64).
pub fn sweep_table(fields: &[String], points: &[(&SweepPoint, String, Json)]) -> SweepTable {
    let mut numeric: Vec<String> = Vec::new();
    for (_, _, s) in points {
        if let Json::Object(m) = s {
            for (k, v) in m {
                if v.is_number() && !numeric.contains(k) {
                    numeric.push(k.clone());
                }
            }
        }
    }
    numeric.sort();
    let mut header = vec!["point".to_string(), "dir".to_string()];
    header.extend(fields.iter().cloned());
    header.extend(numeric.iter().cloned());
    let rows = points
        .iter()
        .map(|(p, dir, s)| {
            let mut row = vec![p.index.to_string(), dir.clone()];
            row.extend(p.values.iter().map(|(_, v)| value_text(v)));
            for k in &numeric {
                row.push(match s.get(k) {
                    Some(Json::Number(n)) => n.to_string(),
                    _ => String::new(),
                });
            }
            row
        })
        .collect();
    SweepTable { header, rows }
}

impl SweepTable {
    /// The table as CSV text.
    pub fn to_csv(&self) -> String {
        let mut out = String::new();
        for row in std::iter::once(&self.header).chain(&self.rows) {
            let cells: Vec<String> = row.iter().map(|c| csv_cell(c)).collect();
            out.push_str(&cells.join(","));
            out.push('\n');
        }
        out
    }
}

/// What [`collect_sweep`] found: the table of the complete points and the directory names of
/// the points without a `summary.json`.
#[derive(Clone, Debug, PartialEq)]
pub struct Collected {
    /// The table (complete points only).
    pub table: SweepTable,
    /// Directory names of the points whose run is missing or incomplete, in order.
    pub missing: Vec<String>,
}

/// Gather `out/<point dir>/summary.json` of every point of `sweep` into a table and write it
/// to `out/sweep.csv` (atomically), also when some points are missing.
pub fn collect_sweep(sweep: &Sweep, out: &Path) -> Result<Collected, IoError> {
    let names = sweep.dir_names();
    let mut found = Vec::new();
    let mut missing = Vec::new();
    for (p, name) in sweep.points.iter().zip(names) {
        let path = out.join(&name).join("summary.json");
        if !path.exists() {
            missing.push(name);
            continue;
        }
        let summary = read_summary(&path)?;
        let value = serde_json::to_value(&summary).map_err(|e| IoError::json(&path, e))?;
        found.push((p, name, value));
    }
    let table = sweep_table(&sweep.fields, &found);
    std::fs::create_dir_all(out).map_err(|e| IoError::os(out, "create directory", e))?;
    write_atomic(&out.join("sweep.csv"), table.to_csv().as_bytes())?;
    Ok(Collected { table, missing })
}

#[cfg(test)]
mod tests {
    use super::*;

    const BASE: &str = "(name: \"b\", seed: 4, material: (youngs_modulus_pa: 30e9), \
                        test: uniaxial_compression(velocity_m_s: 0.1))";

    fn expand(text: &str) -> Result<Sweep, ScenarioError> {
        let base = crate::scenario::parse_scenario(BASE, Path::new("b.ron")).unwrap();
        expand_sweep(text, Path::new("s.ron"), Path::new("b.ron"), &base)
    }

    #[test]
    fn grid_is_the_cartesian_product_first_field_outermost() {
        assert_eq!(
            combinations(&[2, 3], SweepMode::Grid),
            vec![
                vec![0, 0],
                vec![0, 1],
                vec![0, 2],
                vec![1, 0],
                vec![1, 1],
                vec![1, 2]
            ]
        );
        assert_eq!(
            combinations(&[3, 3], SweepMode::Zip),
            vec![vec![0, 0], vec![1, 1], vec![2, 2]]
        );
        assert_eq!(
            combinations(&[], SweepMode::Grid),
            vec![Vec::<usize>::new()]
        );
    }

    #[test]
    fn points_carry_their_values_into_the_scenario() {
        let s = expand(
            "(scenario: \"b.ron\", vary: [(field: \"material.youngs_modulus_pa\", values: \
             [31e9, 37e9]), (field: \"test.uniaxial_compression.velocity_m_s\", values: [0.2, \
             0.3]), (field: \"seed\", values: [7, 8])], mode: zip)",
        )
        .unwrap();
        assert_eq!(s.points.len(), 2);
        let p = &s.points[1];
        assert_eq!(p.scenario.material.youngs_modulus_pa, 37e9);
        assert_eq!(p.scenario.seed, 8);
        match &p.scenario.test {
            hotfrac_scenario::LabTest::UniaxialCompression(l) => assert_eq!(l.velocity_m_s, 0.3),
            _ => panic!("the test kind changed"),
        }
        assert_eq!(
            p.label(),
            "youngs_modulus_pa=3.7e10_velocity_m_s=0.3_seed=8"
        );
        assert_eq!(
            s.dir_names()[0],
            "000_youngs_modulus_pa=3.1e10_velocity_m_s=0.2_seed=7"
        );
    }

    #[test]
    fn unknown_paths_wrong_types_and_bad_values_name_field_point_and_line() {
        let text =
            "(\n  scenario: \"b.ron\",\n  vary: [\n    (field: \"seed\", values: [1, 2]),\n    \
                    (field: \"material.youngs_modulus\", values: [1e9]),\n  ],\n)";
        let msg = expand(text).unwrap_err().to_string();
        assert!(
            msg.starts_with("s.ron:5:13: field `material.youngs_modulus`, point 0"),
            "{msg}"
        );
        assert!(msg.contains("youngs_modulus_pa"), "{msg}");

        let text = "(scenario: \"b.ron\", vary: [(field: \"seed\", values: [1, \"two\"])])";
        let msg = expand(text).unwrap_err().to_string();
        assert!(msg.contains("field `seed`, point 1 (seed = two)"), "{msg}");
        assert!(msg.contains("string"), "{msg}");

        let text = "(scenario: \"b.ron\", vary: [(field: \"seed\", values: [1.5])])";
        let msg = expand(text).unwrap_err().to_string();
        assert!(msg.contains("point 0 (seed = 1.5)"), "{msg}");
        assert!(msg.contains("wrong type"), "{msg}");

        let text = "(scenario: \"b.ron\", vary: [(field: \"integration.safety_factor\", \
                    values: [0.5, 1.5])])";
        let msg = expand(text).unwrap_err().to_string();
        assert!(
            msg.contains("point 1 (integration.safety_factor = 1.5)"),
            "{msg}"
        );
        assert!(msg.contains("≤ 1"), "{msg}");

        let text =
            "(scenario: \"b.ron\", vary: [(field: \"heat.conductivity_w_mk\", values: [2])])";
        let msg = expand(text).unwrap_err().to_string();
        assert!(
            msg.contains("`heat` is not set in the base scenario"),
            "{msg}"
        );
    }

    #[test]
    fn malformed_sweep_files_are_placed() {
        let msg = expand("(scenario: \"b.ron\", vary: [(feild: \"seed\", values: [1])])")
            .unwrap_err()
            .to_string();
        assert!(msg.starts_with("s.ron:1:"), "{msg}");
        assert!(msg.contains("feild"), "{msg}");
        let msg = expand(
            "(scenario: \"b.ron\", vary: [(field: \"seed\", values: [1, 2]), (field: \
             \"material.density\", values: [2600])], mode: zip)",
        )
        .unwrap_err()
        .to_string();
        assert!(msg.contains("same length"), "{msg}");
        let msg = expand("(scenario: \"b.ron\", vary: [(field: \"seed\", values: [])])")
            .unwrap_err()
            .to_string();
        assert!(msg.contains("empty"), "{msg}");
    }

    #[test]
    fn a_point_scenario_reads_back_as_written() {
        let s = expand("(scenario: \"b.ron\", vary: [(field: \"seed\", values: [9])])").unwrap();
        let text = scenario_to_ron(&s.points[0].scenario).unwrap();
        let back = crate::scenario::parse_scenario(&text, Path::new("p.ron")).unwrap();
        assert_eq!(back, s.points[0].scenario);
    }
}
