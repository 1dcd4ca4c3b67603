//! Issue 11 item 1: a `hotfrac run` killed while it goes leaves a readable partial
//! `series.csv` and `run.mcap` (and no `summary.json`), and a run into that directory is
//! refused unless `--overwrite`.

use std::path::Path;
use std::process::Command;
use std::time::{Duration, Instant};

/// Rows of `series.csv` so far (0 while it has no complete row).
fn rows(path: &Path) -> usize {
    std::fs::read_to_string(path).map_or(0, |t| t.lines().count().saturating_sub(1))
}

#[test]
fn a_killed_run_leaves_readable_partial_outputs() {
    let dir = std::env::temp_dir().join(format!("hotfrac-cli-killed-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    // scenarios/ucs.ron, a row every 100 steps: a run of minutes, rows within seconds.
    let ucs = concat!(env!("CARGO_MANIFEST_DIR"), "/../../scenarios/ucs.ron");
    let text = std::fs::read_to_string(ucs)
        .unwrap()
        .replace("every_steps: 200", "every_steps: 100");
    let scenario = dir.join("ucs.ron");
    std::fs::write(&scenario, text).unwrap();
    let out = dir.join("out");
    let mut child = Command::new(env!("CARGO_BIN_EXE_hotfrac"))
        .args(["--threads", "1", "run", "--out"])
        .arg(&out)
        .arg(&scenario)
        .stdout(std::process::Stdio::null())
        .spawn()
        .unwrap();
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
    let again = Command::new(env!("CARGO_BIN_EXE_hotfrac"))
        .args(["run", "--out"])
        .arg(&out)
        .arg(&scenario)
        .output()
        .unwrap();
    assert!(!again.status.success());
    let err = String::from_utf8(again.stderr).unwrap();
    assert!(
        err.contains("earlier run") && err.contains("series.csv") && err.contains("--overwrite"),
        "{err}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
