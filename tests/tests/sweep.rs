//! Sweeps: a 2 × 2 grid expands to four points with their values; two shards run locally and
//! collected give the same table as one unsharded run; a bad field path is refused by name.

use hotfrac_cli::sweep::{collect_file, sweep_file, PointOutcome, Shard};
use hotfrac_io::sweep::load_sweep;
use hotfrac_scenario::LabTest;
use hotfrac_tests::{fresh_dir, small_ron, write_file};
use std::path::{Path, PathBuf};

const GRID: &str = "(\n  scenario: \"base.ron\",\n  vary: [\n    \
                    (field: \"material.youngs_modulus_pa\", values: [30e9, 45e9]),\n    \
                    (field: \"test.uniaxial_compression.velocity_m_s\", values: [0.5, 0.25]),\n  \
                    ],\n  mode: grid,\n)\n";

/// A directory with `base.ron` (the small hexagonal UCS scene) and `sweep.ron` = `sweep`.
fn setup(name: &str, sweep: &str) -> (PathBuf, PathBuf) {
    let dir = fresh_dir(name);
    write_file(&dir, "base.ron", &small_ron(""));
    let file = write_file(&dir, "sweep.ron", sweep);
    (dir, file)
}

#[test]
fn a_two_by_two_grid_expands_to_four_points_with_their_values() {
    let (_, file) = setup("sweep_grid", GRID);
    let s = load_sweep(&file).unwrap();
    assert_eq!(s.points.len(), 4);
    let got: Vec<(f64, f64)> = s
        .points
        .iter()
        .map(|p| {
            let v = match &p.scenario.test {
                LabTest::UniaxialCompression(l) => l.velocity_m_s,
                other => panic!("test kind changed to {other:?}"),
            };
            (p.scenario.material.youngs_modulus_pa, v)
        })
        .collect();
    assert_eq!(
        got,
        vec![(30e9, 0.5), (30e9, 0.25), (45e9, 0.5), (45e9, 0.25)]
    );
    // Everything not varied is the base scenario's.
    for p in &s.points {
        assert_eq!(p.scenario.seed, 3);
        assert_eq!(p.scenario.stop.max_steps, 400);
    }
    assert_eq!(
        s.dir_names(),
        vec![
            "000_youngs_modulus_pa=3e10_velocity_m_s=0.5",
            "001_youngs_modulus_pa=3e10_velocity_m_s=0.25",
            "002_youngs_modulus_pa=4.5e10_velocity_m_s=0.5",
            "003_youngs_modulus_pa=4.5e10_velocity_m_s=0.25",
        ]
    );
}

/// The table without the columns that differ between identical runs (wall-clock time,
/// throughput, thread count).
fn comparable_table(out: &Path, file: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let c = collect_file(file, out).unwrap();
    let csv = std::fs::read_to_string(out.join("sweep.csv")).unwrap();
    assert_eq!(csv, c.table.to_csv(), "sweep.csv is the table collected");
    let keep: Vec<usize> = c
        .table
        .header
        .iter()
        .enumerate()
        .filter(|(_, h)| {
            !matches!(
                h.as_str(),
                "wall_seconds" | "particle_steps_per_second" | "threads"
            )
        })
        .map(|(k, _)| k)
        .collect();
    let pick = |row: &Vec<String>| keep.iter().map(|&k| row[k].clone()).collect::<Vec<_>>();
    (
        pick(&c.table.header),
        c.table.rows.iter().map(pick).collect(),
    )
}

#[test]
fn two_shards_collected_give_the_table_of_one_unsharded_run() {
    let (dir, file) = setup("sweep_shards", GRID);
    let whole = dir.join("whole");
    let run = sweep_file(&file, &whole, 2, Shard::ALL).unwrap();
    assert_eq!(run.points.len(), 4);
    let sharded = dir.join("sharded");
    // Before any shard ran, collect names every point as missing.
    let err = collect_file(&file, &sharded).unwrap_err().to_string();
    assert!(err.contains("4 of 4"), "{err}");
    let a = sweep_file(&file, &sharded, 1, "1/2".parse().unwrap()).unwrap();
    let held: Vec<usize> = a.points.iter().map(|p| p.0).collect();
    assert_eq!(held, vec![0, 2]);
    let err = collect_file(&file, &sharded).unwrap_err().to_string();
    assert!(err.contains("2 of 4"), "{err}");
    let b = sweep_file(&file, &sharded, 2, "2/2".parse().unwrap()).unwrap();
    let held: Vec<usize> = b.points.iter().map(|p| p.0).collect();
    assert_eq!(held, vec![1, 3]);

    let (h1, r1) = comparable_table(&whole, &file);
    let (h2, r2) = comparable_table(&sharded, &file);
    assert_eq!(h1, h2);
    assert_eq!(r1, r2);
    assert_eq!(r1.len(), 4);
    // The table holds results that differ between points (not four copies of one run).
    let peak = h1.iter().position(|h| h == "peak_stress_mpa").unwrap();
    assert_ne!(r1[0][peak], r1[2][peak], "E changes the peak stress");
    assert!(h1.contains(&"material.youngs_modulus_pa".to_string()));
    assert_eq!(r1[3][2], "4.5e10");

    // Every point's scenario is written beside its outputs and runs as it is.
    for name in load_sweep(&file).unwrap().dir_names() {
        let p = sharded.join(&name);
        let s = hotfrac_io::scenario::load_scenario(&p.join("scenario.ron")).unwrap();
        let back = hotfrac_io::read_summary(&p.join("summary.json")).unwrap();
        assert_eq!(back.scenario, s.name);
    }
    // A shard run again skips its complete points.
    let again = sweep_file(&file, &sharded, 1, "1/2".parse().unwrap()).unwrap();
    assert!(again
        .points
        .iter()
        .all(|p| matches!(p.2, PointOutcome::Skipped)));
}

#[test]
fn a_bad_field_path_is_refused_with_its_name_and_place() {
    let text = GRID.replace("material.youngs_modulus_pa", "material.youngs_modulus");
    let (dir, file) = setup("sweep_bad", &text);
    let out = dir.join("out");
    let err = format!("{:#}", sweep_file(&file, &out, 1, Shard::ALL).unwrap_err());
    let want = format!("{}:4:13: field `material.youngs_modulus`", file.display());
    assert!(err.contains(&want), "expected `{want}` in: {err}");
    assert!(err.contains("unknown field `youngs_modulus`"), "{err}");
    assert!(
        !out.exists(),
        "a refused sweep must not create its output directory"
    );
}
