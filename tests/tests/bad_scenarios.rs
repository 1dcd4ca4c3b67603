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

    // Running again into the same directory is refused (outputs of two runs never mix) ...
    let e = hotfrac_cli::run_file(&path, &out, false).expect_err("an earlier run is there");
    let msg = format!("{e:#}");
    assert!(
        msg.contains("earlier run") && msg.contains("--overwrite"),
        "{msg}"
    );
    // ... unless asked to overwrite, which replaces the outputs and leaves no temporary file.
    let options = hotfrac_cli::RunOptions {
        progress: false,
        overwrite: true,
    };
    let again = hotfrac_cli::run_file_with(&path, &out, &options).expect("a second run");
    assert_eq!(
        hotfrac_tests::comparable(&again.summary),
        hotfrac_tests::comparable(&rec.summary)
    );
    assert!(file_names(&out).iter().all(|n| !n.contains(".tmp")));
    assert_eq!(file_names(&out).len(), 5);
    let _ = std::fs::remove_dir_all(&dir);
}

// ---- issue 11 item 3: `check` refuses what `run` would, on copies of scenarios/ucs.ron ----

/// The text of `scenarios/ucs.ron` with `from` replaced by `to` (which must occur once).
fn ucs_with(from: &str, to: &str) -> String {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../scenarios/ucs.ron");
    let text = std::fs::read_to_string(path).expect("scenarios/ucs.ron");
    assert_eq!(text.matches(from).count(), 1, "`{from}` must occur once");
    text.replace(from, to)
}

/// The 1-based line and column where `needle` starts in `text`.
fn position_of(text: &str, needle: &str) -> (usize, usize) {
    let at = text.find(needle).expect("needle");
    let line = text[..at].matches('\n').count() + 1;
    let col = at - text[..at].rfind('\n').map_or(0, |p| p + 1) + 1;
    (line, col)
}

/// Refuse a copy of ucs.ron with `from` → `to`: exactly one problem, on the line and column
/// of the changed field, naming `field`, the value in a short form (≤ 12 characters) and
/// what is allowed (`allowed` appears in the message).
fn refuse_ucs(dir: &str, from: &str, to: &str, field: &str, allowed: &str) -> String {
    let text = ucs_with(from, to);
    let key = to.split(':').next().unwrap();
    let (line, col) = position_of(&text, key);
    let (path, err, cli) = refuse(dir, &text);
    assert_eq!(err.problems.len(), 1, "{err}");
    assert_eq!(err.problems[0].line, Some(line), "{err}");
    assert_eq!(err.problems[0].column, Some(col), "{err}");
    let msg = err.to_string();
    for m in [&msg, &cli] {
        assert_located(&path, m, line, Some(col));
        assert!(m.contains(&format!("field `{field}`")), "{m}");
        assert!(m.contains(allowed), "{m}");
        assert!(!m.contains("00000000000"), "a long number in: {m}");
    }
    msg
}

#[test]
fn issue_example_huge_width_is_refused_on_its_line() {
    let m = refuse_ucs(
        "i11_width",
        "width_m: 0.05",
        "width_m: 1e26",
        "specimen.width_m",
        "≤ 1e3 m",
    );
    assert!(m.contains("= 1e26 "), "{m}");
}

#[test]
fn issue_example_subnormal_density_is_refused_on_its_line() {
    let m = refuse_ucs(
        "i11_density",
        "density: 2630.0",
        "density: 1e-320",
        "material.density",
        "subnormal",
    );
    assert!(m.contains("= 1e-320 "), "{m}");
}

#[test]
fn issue_example_subnormal_r_min_is_refused_without_a_330_digit_number() {
    let m = refuse_ucs(
        "i11_rmin",
        "r_min_m: 5e-4",
        "r_min_m: 1e-320",
        "specimen.packing.random.r_min_m",
        "subnormal",
    );
    assert!(m.len() < 300, "{m}");
}

#[test]
fn issue_example_loading_faster_than_the_waves_allow_is_refused_unless_dynamic() {
    let m = refuse_ucs(
        "i11_velocity",
        "velocity_m_s: 0.05",
        "velocity_m_s: 1.8e19",
        "test.uniaxial_compression.velocity_m_s",
        "dynamic_loading",
    );
    // The limit is stated: 1e-3 × √(37e9/2630) = 3.7508 m/s.
    assert!(m.contains("3.7508 m/s"), "{m}");
    // 5 m/s is refused as quasi-static but accepted as a dynamic test; 1.8e19 never.
    let fast = ucs_with("velocity_m_s: 0.05", "velocity_m_s: 5.0");
    let dir = fresh_dir("i11_dynamic");
    let p = write_file(&dir, "q.ron", &fast);
    assert!(hotfrac_io::scenario::load_scenario(&p).is_err());
    let dynamic = fast.replacen(
        "name: \"ucs\",",
        "name: \"ucs\",\n    dynamic_loading: true,",
        1,
    );
    let p = write_file(&dir, "d.ron", &dynamic);
    let s = hotfrac_io::scenario::load_scenario(&p).expect("a dynamic test may load fast");
    assert!(s.dynamic_loading);
    let never = ucs_with("velocity_m_s: 0.05", "velocity_m_s: 1.8e19").replacen(
        "name: \"ucs\",",
        "name: \"ucs\",\n    dynamic_loading: true,",
        1,
    );
    let p = write_file(&dir, "n.ron", &never);
    let e = hotfrac_io::scenario::load_scenario(&p).unwrap_err();
    assert!(e.to_string().contains("the wave speed"), "{e}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn issue_example_subnormal_stiffness_ratio_is_refused_on_its_line() {
    refuse_ucs(
        "i11_ks",
        "stiffness_ratio: 0.6",
        "stiffness_ratio: 1e-320",
        "material.stiffness_ratio",
        "subnormal",
    );
}

#[test]
fn issue_example_values_that_ran_for_minutes_without_progress_are_refused() {
    // Each of these ran for over 20 s (`hotfrac run`, before this check) without finishing:
    // E = 1e300 (the packing never converges), a wall at 1e-300 m/s, and a zero packing stress
    // the packing refuses only after it started.
    refuse_ucs(
        "i11_e",
        "youngs_modulus_pa: 37e9",
        "youngs_modulus_pa: 1e300",
        "material.youngs_modulus_pa",
        "≤ 1e13 Pa",
    );
    refuse_ucs(
        "i11_slow",
        "velocity_m_s: 0.05",
        "velocity_m_s: 1e-300",
        "test.uniaxial_compression.velocity_m_s",
        "1e-9 ≤ v",
    );
    refuse_ucs(
        "i11_iso",
        "isotropic_stress_pa: 1e6",
        "isotropic_stress_pa: 0.0",
        "specimen.packing.random.isotropic_stress_pa",
        "0 < stress",
    );
    refuse_ucs(
        "i11_sigma",
        "bond_tensile_strength_pa: 11.5e6",
        "bond_tensile_strength_pa: 1e-300",
        "material.bond_tensile_strength_pa",
        "1 ≤ σ_c",
    );
}

#[test]
fn the_disc_limit_is_the_packings() {
    assert_eq!(
        hotfrac_scenario::MAX_DISCS,
        hotfrac_packing::random::MAX_PARTICLES
    );
}

#[test]
fn a_file_that_is_not_utf8_is_refused_with_its_byte_offset() {
    let dir = fresh_dir("not_utf8");
    let mut bytes = small_ron("").into_bytes();
    let at = bytes.windows(4).position(|w| w == b"seed").unwrap();
    bytes.splice(at..at, [0xff, 0xfe]);
    let path = dir.join("bad.ron");
    std::fs::write(&path, &bytes).unwrap();
    let e = hotfrac_io::scenario::load_scenario(&path).unwrap_err();
    let msg = e.to_string();
    assert!(msg.contains("not UTF-8"), "{msg}");
    assert!(msg.contains(&format!("byte offset {at}")), "{msg}");
    assert!(msg.contains("0xFF"), "{msg}");
    assert_located(&path.display().to_string(), &msg, 11, Some(3));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn check_derives_the_stable_step_the_run_uses() {
    // On a hexagonal lattice the patch of `hotfrac check` has the specimen's discs, so its
    // Gershgorin step must equal the run's to rounding.
    let dir = fresh_dir("derive_dt");
    let path = write_file(&dir, "s.ron", &small_ron(""));
    let s = hotfrac_io::scenario::load_scenario(&path).unwrap();
    let d = hotfrac_cli::check::derive(&s, &dir).expect("derived quantities");
    let rec = hotfrac_cli::run_file(&path, &dir.join("out"), false).unwrap();
    let rel = (d.dt_stable_s - rec.summary.dt_stable_s).abs() / rec.summary.dt_stable_s;
    assert!(
        rel < 1e-9,
        "patch {} vs run {}",
        d.dt_stable_s,
        rec.summary.dt_stable_s
    );
    assert_eq!(d.discs, rec.summary.particles as f64);
    assert!(d.memory_bytes > hotfrac_cli::check::MEMORY_BASE_BYTES);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn record_vtk_writes_a_paraview_series_that_reads_back() {
    let dir = fresh_dir("vtk_run");
    let text = small_ron("").replace(
        "record: (every_steps: 50)",
        "record: (every_steps: 50, vtk: true)",
    );
    let path = write_file(&dir, "vtk.ron", &text);
    let out = dir.join("out");
    let rec = hotfrac_cli::run_file(&path, &out, false).expect("a run with VTK output");
    let entries = hotfrac_io::read_pvd(&out.join("run.pvd")).expect("run.pvd");
    assert_eq!(entries.len(), 3 * rec.frames.len());
    assert!(rec.frames.len() >= 2);
    for (k, frame) in rec.frames.iter().enumerate() {
        let e = &entries[3 * k];
        assert_eq!(e.time_s, frame.time_s);
        let p = hotfrac_io::read_polydata(&out.join(&e.file)).expect("particles");
        assert_eq!(p.num_points(), rec.summary.particles);
        let mut names = Vec::new();
        for a in &p.data.point {
            if let vtkio::model::Attribute::DataArray(d) = a {
                names.push(d.name.clone());
                let v: Vec<f64> = d.data.clone().cast_into().unwrap();
                let want = if d.name == "radius_m" {
                    &frame.radius
                } else {
                    &frame.fields.iter().find(|f| f.0 == d.name).unwrap().1
                };
                assert_eq!(&v, want, "{}", d.name);
            }
        }
        assert_eq!(names, ["radius_m", "speed_m_s", "sigma3_mpa"]);
    }
    // The crack file of the last frame holds every crack of the run.
    let last = &entries[entries.len() - 2];
    let c = hotfrac_io::read_polydata(&out.join(&last.file)).expect("cracks");
    assert_eq!(c.num_points(), 2 * rec.cracks.len());
    // summary.json is still written (last), and nothing temporary is left.
    assert!(out.join("summary.json").exists());
    for e in std::fs::read_dir(out.join("vtk")).unwrap() {
        let n = e.unwrap().file_name().into_string().unwrap();
        assert!(!n.contains(".tmp"), "{n}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

// ---- Non-finite values during a run (issue 11 item 3, the runtime half) --------------------
//
// A value forced to NaN in the middle of a run (by a stage wrapped around the real one) stops
// it with an error naming the phase, the stage, the step and the particle (or the account).

/// Runs the real stage `inner`; at its `at`-th run, first (or, with `after`, then) lets
/// `poke` spoil the scene.
struct Poke<F: FnMut(&mut hotfrac_coupler::scene::Scene) + Send> {
    inner: Box<dyn hotfrac_coupler::CouplingStage>,
    at: u64,
    runs: u64,
    after: bool,
    poke: F,
}

impl<F: FnMut(&mut hotfrac_coupler::scene::Scene) + Send> hotfrac_coupler::CouplingStage
    for Poke<F>
{
    fn stage(&self) -> hotfrac_coupler::Stage {
        self.inner.stage()
    }
    fn run(
        &mut self,
        scene: &mut hotfrac_coupler::scene::Scene,
        phase: &hotfrac_coupler::Phase,
    ) -> Result<(), hotfrac_coupler::CouplerError> {
        self.runs += 1;
        let now = self.runs == self.at;
        if now && !self.after {
            (self.poke)(scene);
        }
        let r = self.inner.run(scene, phase);
        if now && self.after {
            (self.poke)(scene);
        }
        r
    }
}

/// Run `s` with the stage `stage` wrapped in a [`Poke`]; the error.
fn poked(
    s: &hotfrac_scenario::Scenario,
    stage: hotfrac_coupler::Stage,
    at: u64,
    after: bool,
    poke: impl FnMut(&mut hotfrac_coupler::scene::Scene) + Send + 'static,
) -> hotfrac_coupler::CouplerError {
    let p = hotfrac_coupler::pack(s).unwrap();
    let mut stages = hotfrac_coupler::stage::all_stages();
    let inner = stages.remove(stage.index());
    stages.insert(
        stage.index(),
        Box::new(Poke {
            inner,
            at,
            runs: 0,
            after,
            poke,
        }),
    );
    match hotfrac_coupler::run_with_stages(s, &p, stages, &mut hotfrac_coupler::Silent) {
        Ok(_) => panic!("a run with a NaN forced into it finished"),
        Err(e) => e,
    }
}

#[test]
fn a_nan_force_mid_run_stops_it_naming_the_stage_the_step_and_the_particle() {
    let s = hotfrac_tests::quick_ucs(800);
    let e = poked(&s, hotfrac_coupler::Stage::Mechanics, 700, false, |sc| {
        sc.world.particles.external_force[37] = hotfrac_core::Vec2::new(f64::NAN, 0.0);
    });
    let m = e.to_string();
    println!("{m}");
    assert!(
        matches!(
            e,
            hotfrac_coupler::CouplerError::NonFinite {
                phase: "load",
                stage: "mechanics",
                step: 700,
                ..
            }
        ),
        "{m}"
    );
    assert!(
        m.contains("stage `mechanics`") && m.contains("step 700") && m.contains("particle 37 "),
        "{m}"
    );
    assert!(
        m.contains("velocity") && m.contains("external force"),
        "{m}"
    );
}

#[test]
fn a_nan_in_the_energy_account_stops_the_run_instead_of_writing_null() {
    // The stiffness ratio 1e-320 of the issue made the energy account NaN and wrote
    // `energy_balance_error: null`; `check` refuses that value now (above), and a NaN that
    // reaches the account anyway stops the run at the step it appeared.
    let s = hotfrac_tests::quick_ucs(800);
    let e = poked(&s, hotfrac_coupler::Stage::Mechanics, 300, true, |sc| {
        sc.world.energy.friction = f64::NAN;
    });
    let m = e.to_string();
    println!("{m}");
    assert!(
        m.contains("phase `settle`, stage `mechanics`, at mechanical step 300")
            && m.contains("energy account is non-finite"),
        "{m}"
    );
}

#[test]
fn a_nan_temperature_mid_treatment_stops_it_naming_the_heat_stage_and_the_particle() {
    let mut s = hotfrac_tests::quick_ucs(400);
    s.heat = Some(hotfrac_scenario::HeatSettings {
        scheme: hotfrac_heat::HeatScheme::Explicit,
        ..Default::default()
    });
    s.treatment = Some(hotfrac_scenario::Treatment {
        target_c: 225.0,
        rate_c_per_min: 20.0,
        increment_c: 100.0,
        relax_max_steps: 100,
        ..Default::default()
    });
    let e = poked(&s, hotfrac_coupler::Stage::Heat, 2, false, |sc| {
        // A conducting particle: the one nearest the centre (the furnace holds the outer ones).
        let p = &sc.world.particles.pos;
        let c = p.iter().fold(hotfrac_core::Vec2::ZERO, |a, &b| a + b) / p.len() as f64;
        let k = (0..p.len())
            .min_by(|&a, &b| p[a].distance(c).total_cmp(&p[b].distance(c)))
            .unwrap();
        sc.heat.as_mut().unwrap().state.temperature[k] = f64::NAN;
    });
    let m = e.to_string();
    println!("{m}");
    assert!(
        matches!(
            e,
            hotfrac_coupler::CouplerError::NonFinite { stage: "heat", .. }
        ),
        "{m}"
    );
    assert!(
        m.contains("phase `heat`")
            && m.contains("non-finite temperature")
            && m.contains("particle "),
        "{m}"
    );
}
