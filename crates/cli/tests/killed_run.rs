//! Issue 11 item 1: a `hotfrac run` killed while it goes leaves a readable partial
//! `series.csv` and `run.mcap` (and no `summary.json`), and a run into that directory is
//! refused unless `--overwrite`.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output};
use std::time::{Duration, Instant};

/// A fresh directory `hotfrac-cli-<tag>-<pid>` holding `ucs.ron`: `scenarios/ucs.ron` with
/// `edit` applied. The directory and the scenario's path.
fn ucs_scene(tag: &str, edit: impl FnOnce(String) -> String) -> (PathBuf, PathBuf) {
    let dir = std::env::temp_dir().join(format!("hotfrac-cli-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let ucs = concat!(env!("CARGO_MANIFEST_DIR"), "/../../scenarios/ucs.ron");
    let text = edit(std::fs::read_to_string(ucs).unwrap());
    let scenario = dir.join("ucs.ron");
    std::fs::write(&scenario, text).unwrap();
    (dir, scenario)
}

/// `hotfrac --threads 1 run --out OUT SCENARIO` started in the background.
fn spawn_run(out: &Path, scenario: &Path) -> Child {
    Command::new(env!("CARGO_BIN_EXE_hotfrac"))
        .args(["--threads", "1", "run", "--out"])
        .arg(out)
        .arg(scenario)
        .stdout(std::process::Stdio::null())
        .spawn()
        .unwrap()
}

/// `hotfrac run --out OUT SCENARIO` to its end.
fn run_to_end(out: &Path, scenario: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_hotfrac"))
        .args(["run", "--out"])
        .arg(out)
        .arg(scenario)
        .output()
        .unwrap()
}

/// Rows of `series.csv` so far (0 while it has no complete row).
fn rows(path: &Path) -> usize {
    std::fs::read_to_string(path).map_or(0, |t| t.lines().count().saturating_sub(1))
}

#[test]
fn a_killed_run_leaves_readable_partial_outputs() {
    // scenarios/ucs.ron, a row every 100 steps: a run of minutes, rows within seconds.
    let (dir, scenario) = ucs_scene("killed", |t| {
        t.replace("every_steps: 200", "every_steps: 100")
    });
    let out = dir.join("out");
    let mut child = spawn_run(&out, &scenario);
    let series = out.join("series.csv");
    let t0 = Instant::now();
    // Kill it once three rows are on disk (and a flush later, so run.mcap holds them too).
    while rows(&series) < 3 {
        assert!(
            t0.elapsed() < Duration::from_secs(300),
            "no rows after 300 s"
        );
        assert!(child.try_wait().unwrap().is_none(), "the run ended early");
        std::thread::sleep(Duration::from_millis(100));
    }
    std::thread::sleep(Duration::from_millis(1500));
    child.kill().unwrap();
    child.wait().unwrap();

    assert!(
        !out.join("summary.json").exists(),
        "a killed run is no complete run"
    );
    let csv = hotfrac_io::read_series_csv(&series).expect("series.csv reads");
    assert!(csv.rows.len() >= 3, "{} rows", csv.rows.len());
    assert_eq!(csv.columns[0], "time_s");
    let (rec, complete) =
        hotfrac_io::read_partial_run_mcap(&out.join("run.mcap")).expect("run.mcap reads");
    assert!(!complete);
    assert_eq!(rec.scenario, "ucs");
    assert!(!rec.schedule.is_empty());
    assert!(rec.series.rows.len() >= 3, "{} rows", rec.series.rows.len());
    // What the recording holds is what series.csv holds, up to the last flush of each.
    let k = rec.series.rows.len().min(csv.rows.len());
    assert_eq!(rec.series.rows[..k], csv.rows[..k]);
    let inspect = Command::new(env!("CARGO_BIN_EXE_hotfrac"))
        .arg("inspect")
        .arg(out.join("run.mcap"))
        .output()
        .unwrap();
    assert!(inspect.status.success());
    let text = String::from_utf8(inspect.stdout).unwrap();
    assert!(
        text.contains("INCOMPLETE") && text.contains("/scalars"),
        "{text}"
    );

    // Running again into it is refused, naming the files and the way out.
    let again = run_to_end(&out, &scenario);
    assert!(!again.status.success());
    let err = String::from_utf8(again.stderr).unwrap();
    assert!(
        err.contains("earlier run") && err.contains("series.csv") && err.contains("--overwrite"),
        "{err}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_run_killed_while_it_packs_leaves_a_run_mcap_naming_its_run_and_claims_its_directory() {
    // scenarios/ucs.ron on a specimen four times its area: a packing of tens of seconds.
    let (dir, scenario) = ucs_scene("packing", |t| {
        t.replace("width_m: 0.05", "width_m: 0.1")
            .replace("height_m: 0.1", "height_m: 0.2")
    });
    let out = dir.join("out");
    let mut child = spawn_run(&out, &scenario);
    let mcap = out.join("run.mcap");
    let t0 = Instant::now();
    // The file is started (and flushed) before the packing.
    while hotfrac_io::read_partial_run_mcap(&mcap).is_err() {
        assert!(
            t0.elapsed() < Duration::from_secs(60),
            "no run.mcap after 60 s"
        );
        assert!(child.try_wait().unwrap().is_none(), "the run ended early");
        std::thread::sleep(Duration::from_millis(20));
    }
    let seen = t0.elapsed();
    child.kill().unwrap();
    child.wait().unwrap();

    assert!(
        !out.join("series.csv").exists(),
        "no row before the packing"
    );
    let (rec, complete) = hotfrac_io::read_partial_run_mcap(&mcap).expect("run.mcap reads");
    assert!(!complete);
    assert_eq!(rec.scenario, "ucs");
    assert!(
        rec.schedule.iter().any(|l| l.contains("phase 2: load")),
        "{:?}",
        rec.schedule
    );
    assert!(rec.series.rows.is_empty() && rec.frames.is_empty());
    assert!(
        rec.specimen_box.iter().all(|v| v.is_nan()),
        "no box before the packing"
    );
    let inspect = Command::new(env!("CARGO_BIN_EXE_hotfrac"))
        .arg("inspect")
        .arg(&mcap)
        .output()
        .unwrap();
    assert!(inspect.status.success(), "{inspect:?}");
    let described = String::from_utf8(inspect.stdout).unwrap();
    assert!(
        described.contains("INCOMPLETE") && described.contains("stopped while packing"),
        "{described}"
    );

    // A run into it is refused before it packs (within about the time the first took to start).
    let t1 = Instant::now();
    let again = run_to_end(&out, &scenario);
    assert!(!again.status.success());
    assert!(
        t1.elapsed() < seen + Duration::from_secs(5),
        "refused after {:?}",
        t1.elapsed()
    );
    let err = String::from_utf8(again.stderr).unwrap();
    assert!(
        err.contains("earlier run") && err.contains("run.mcap"),
        "{err}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_run_whose_packing_fails_leaves_no_file_behind() {
    let (dir, scenario) = ucs_scene("badpack", |t| {
        t.replace(
            "packing: random(r_min_m: 5e-4, radius_ratio: 1.66, target_porosity: 0.16, isotropic_stress_pa: 1e6)",
            "packing: table(path: \"missing_discs.txt\")",
        )
    });
    assert!(std::fs::read_to_string(&scenario)
        .unwrap()
        .contains("missing_discs.txt"));
    let out = dir.join("out");
    let run = run_to_end(&out, &scenario);
    assert!(!run.status.success());
    let err = String::from_utf8(run.stderr).unwrap();
    assert!(err.contains("missing_discs.txt"), "{err}");
    assert!(
        !out.exists(),
        "the run created {} and left it",
        out.display()
    );
    // Into a directory that was there, the directory stays (and nothing of the run in it).
    std::fs::create_dir_all(&out).unwrap();
    std::fs::write(out.join("notes.txt"), "mine").unwrap();
    let again = run_to_end(&out, &scenario);
    assert!(!again.status.success());
    let left: Vec<_> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(left, ["notes.txt"], "left behind: {left:?}");
    let _ = std::fs::remove_dir_all(&dir);
}
