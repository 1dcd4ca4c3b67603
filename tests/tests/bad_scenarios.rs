//! Bad scenario files are refused with a message naming the file, line, column, field and what
//! is allowed, and nothing is written; a good run writes every output, atomically, and the
//! recording reads back.

use hotfrac_tests::{fresh_dir, small_ron, write_file};
use std::path::Path;

/// Load `text` as a scenario file and run it through the CLI library into a fresh `out` path;
/// both must fail, nothing may be written. Returns (path, load message, CLI message).
fn refuse(dir_name: &str, text: &str) -> (String, hotfrac_io::scenario::ScenarioError, String) {
    let dir = fresh_dir(dir_name);
    let path = write_file(&dir, "bad.ron", text);
    let err = hotfrac_io::scenario::load_scenario(&path).expect_err("the file must be refused");
    let out = dir.join("out");
    let cli = hotfrac_cli::run_file(&path, &out, false).expect_err("the run must be refused");
    let cli = format!("{cli:#}");
    assert!(
        !out.exists(),
        "a refused scenario must not create its output directory {}",
        out.display()
    );
    let names: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    assert_eq!(names, vec!["bad.ron".to_string()], "stray files: {names:?}");
    (path.display().to_string(), err, cli)
}

fn assert_located(path: &str, msg: &str, line: usize, col: Option<usize>) {
    let want = match col {
        Some(c) => format!("{path}:{line}:{c}: "),
        None => format!("{path}:{line}:"),
    };
    assert!(msg.contains(&want), "expected `{want}` in: {msg}");
}

#[test]
fn unknown_top_level_field_is_refused_with_position_and_the_allowed_fields() {
    let (path, err, cli) = refuse("unknown_top", &small_ron("  frobnicate: 1,"));
    assert_eq!(err.problems.len(), 1);
    assert_eq!(err.problems[0].line, Some(12));
    assert_eq!(err.problems[0].column, Some(3));
    for msg in [err.to_string(), cli] {
        assert_located(&path, &msg, 12, Some(3));
        assert!(msg.contains("frobnicate"), "{msg}");
        for allowed in ["name", "specimen", "integration", "stop", "record"] {
            assert!(msg.contains(&format!("`{allowed}`")), "{msg}");
        }
    }
}

#[test]
fn unknown_nested_field_is_refused_with_position_and_the_allowed_fields() {
    let (path, err, cli) = refuse(
        "unknown_nested",
        &small_ron("  integration: (safty_factor: 0.5),"),
    );
    for msg in [err.to_string(), cli] {
        assert_located(&path, &msg, 12, Some(17));
        assert!(msg.contains("safty_factor"), "{msg}");
        assert!(msg.contains("`safety_factor`"), "{msg}");
    }
}

#[test]
fn unknown_enum_variant_is_refused_with_the_allowed_variants() {
    let (path, err, cli) = refuse(
        "unknown_variant",
        &small_ron("  integration: (damping: sticky(coefficient: 0.5)),"),
    );
    for msg in [err.to_string(), cli] {
        assert_located(&path, &msg, 12, None);
        assert!(msg.contains("sticky"), "{msg}");
        for v in ["none", "viscous", "local"] {
            assert!(msg.contains(&format!("`{v}`")), "{msg}");
        }
    }
}

#[test]
fn syntax_error_is_refused_with_its_position() {
    let text = small_ron("").replace("height_m: 0.008,", "height_m: 0.008 0.009,");
    let (path, err, cli) = refuse("syntax", &text);
    assert_eq!(err.problems.len(), 1);
    assert_eq!(err.problems[0].line, Some(5), "{err}");
    assert!(err.problems[0].column.is_some(), "{err}");
    for msg in [err.to_string(), cli] {
        assert_located(&path, &msg, 5, None);
        assert!(msg.to_lowercase().contains("comma"), "{msg}");
    }
}

#[test]
fn unclosed_parenthesis_is_refused() {
    let (path, err, cli) = refuse(
        "unclosed",
        &small_ron("  integration: (safety_factor: 0.5,"),
    );
    assert!(err.problems[0].line.is_some(), "{err}");
    for msg in [err.to_string(), cli] {
        assert!(msg.starts_with(&format!("{path}:")), "{msg}");
    }
}

#[test]
fn wrong_type_is_refused_with_its_position_and_what_is_expected() {
    let (path, err, cli) = refuse(
        "wrong_type",
        &small_ron("  integration: (safety_factor: \"big\"),"),
    );
    for msg in [err.to_string(), cli] {
        assert_located(&path, &msg, 12, None);
        assert!(msg.contains("float"), "{msg}");
    }
}

#[test]
fn wrong_type_message_names_the_field() {
    let (_, err, cli) = refuse(
        "wrong_type_field",
        &small_ron("  integration: (safety_factor: \"big\"),"),
    );
    for msg in [err.to_string(), cli] {
        assert!(msg.contains("safety_factor"), "{msg}");
    }
    let (_, err, _) = refuse(
        "wrong_type_field2",
        &small_ron("  material: (density: true),"),
    );
    assert!(err.to_string().contains("density"), "{err}");
}

#[test]
fn out_of_range_safety_factor_is_refused_on_its_line() {
    let (path, err, cli) = refuse(
        "range_safety",
        &small_ron("  integration: (safety_factor: 1.5),"),
    );
    assert_eq!(err.problems.len(), 1, "{err}");
    for msg in [err.to_string(), cli] {
        assert_located(&path, &msg, 12, Some(17));
        assert!(msg.contains("integration.safety_factor"), "{msg}");
        assert!(msg.contains("1.5"), "{msg}");
        assert!(msg.contains("≤ 1"), "{msg}");
    }
}

#[test]
fn out_of_range_width_is_refused_on_its_line() {
    let text = small_ron("").replace("width_m: 0.004", "width_m: -1.0");
    let (path, err, cli) = refuse("range_width", &text);
    for msg in [err.to_string(), cli] {
        assert_located(&path, &msg, 4, Some(5));
        assert!(msg.contains("specimen.width_m"), "{msg}");
        assert!(msg.contains("-1"), "{msg}");
        assert!(msg.contains("> 0"), "{msg}");
    }
}

#[test]
fn several_out_of_range_values_are_all_reported() {
    let text = small_ron("  integration: (safety_factor: 1.5),")
        .replace("width_m: 0.004", "width_m: -1.0");
    let (path, err, cli) = refuse("range_both", &text);
    assert_eq!(err.problems.len(), 2, "{err}");
    assert_located(&path, &cli, 4, Some(5));
    assert_located(&path, &cli, 12, Some(17));
}

#[test]
fn missing_scenario_file_is_refused_naming_it_and_writes_nothing() {
    let dir = fresh_dir("missing_file");
    let path = dir.join("nope.ron");
    let out = dir.join("out");
    let e = hotfrac_cli::run_file(&path, &out, false).unwrap_err();
    assert!(format!("{e:#}").contains("nope.ron"), "{e:#}");
    assert!(!out.exists());
}

#[test]
fn missing_packing_file_is_refused_and_writes_nothing() {
    let text = small_ron("").replace(
        "packing: hexagonal(radius_m: 5e-4)",
        "packing: file(path: \"no_such_packing.json\")",
    );
    let dir = fresh_dir("missing_packing");
    let path = write_file(&dir, "s.ron", &text);
    hotfrac_io::scenario::load_scenario(&path).expect("the file itself is valid");
    let out = dir.join("out");
    let e = hotfrac_cli::run_file(&path, &out, false).unwrap_err();
    assert!(format!("{e:#}").contains("no_such_packing.json"), "{e:#}");
    assert!(
        !out.exists(),
        "a failed run must not create {}",
        out.display()
    );
}

fn file_names(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    v.sort();
    v
}

#[test]
fn good_run_writes_every_output_atomically_and_the_recording_reads_back() {
    let dir = fresh_dir("good_run");
    let path = write_file(&dir, "good.ron", &small_ron(""));
    let out = dir.join("nested").join("out");
    let rec = hotfrac_cli::run_file(&path, &out, false).expect("a good run");
    assert_eq!(
        file_names(&out),
        [
            "cracks.png",
            "run.mcap",
            "series.csv",
            "stress_strain.png",
            "summary.json"
        ]
    );
    for name in file_names(&out) {
        assert!(!name.contains(".tmp"), "temporary file left: {name}");
        let len = std::fs::metadata(out.join(&name)).unwrap().len();
        assert!(len > 0, "{name} is empty");
    }
    for png in ["cracks.png", "stress_strain.png"] {
        let bytes = std::fs::read(out.join(png)).unwrap();
        assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "{png} is not a PNG");
    }
    assert_eq!(rec.summary.scenario, "ron_small");
    assert_eq!(rec.summary.seed, 3);

    let back = hotfrac_io::read_run_mcap(&out.join("run.mcap")).expect("read run.mcap");
    assert_eq!(back.summary, rec.summary);
    assert_eq!(back.schedule, rec.schedule);
    assert_eq!(back.scenario, rec.scenario);
    assert_eq!(back.series.columns, rec.series.columns);
    assert_eq!(back.series.rows, rec.series.rows);
    assert_eq!(back.cracks, rec.cracks);
    assert_eq!(back.specimen_box, rec.specimen_box);
    assert_eq!(back.frames.len(), rec.frames.len());

    let summary = hotfrac_io::read_summary(&out.join("summary.json")).expect("summary.json");
    assert_eq!(summary, rec.summary);
    let series = hotfrac_io::read_series_csv(&out.join("series.csv")).expect("series.csv");
    assert_eq!(series.columns, rec.series.columns);
    assert_eq!(series.rows, rec.series.rows);

    // Running again into the same directory replaces the outputs and still leaves no
    // temporary file.
    let again = hotfrac_cli::run_file(&path, &out, false).expect("a second run");
    assert_eq!(
        hotfrac_tests::comparable(&again.summary),
        hotfrac_tests::comparable(&rec.summary)
    );
    assert!(file_names(&out).iter().all(|n| !n.contains(".tmp")));
    assert_eq!(file_names(&out).len(), 5);
    let _ = std::fs::remove_dir_all(&dir);
}
