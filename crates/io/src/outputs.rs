//! The output directory of one run (`hotfrac run --out DIR`).
//!
//! Writes `summary.json`, `series.csv`, `stress_strain.png`, `cracks.png` and `run.mcap`, each
//! atomically. `summary.json` is written last, so its presence marks a complete run.

use crate::error::IoError;
use crate::{crack_pattern_png, line_plot_png, write_run_mcap, write_series_csv, write_summary};
use crate::{Curve, LinePlot};
use hotfrac_core::record::RunRecord;
use std::path::Path;

/// The stress–strain curve of a run's loading phase (axial strain in %, axial stress in MPa)
/// from its series.
pub fn stress_strain_curve(run: &RunRecord, label: &str) -> Curve {
    let s = &run.series;
    let e = s.column("axial_strain").unwrap_or_default();
    let st = s.column("axial_stress_mpa").unwrap_or_default();
    let loading = s.column("loading").unwrap_or_else(|| vec![1.0; e.len()]);
    let tension = run.summary.test == "direct_tension";
    let sign = if tension { -1.0 } else { 1.0 };
    let rows = || (0..e.len()).filter(|&k| loading[k] > 0.5);
    Curve {
        label: label.to_string(),
        x: rows().map(|k| sign * e[k] * 100.0).collect(),
        y: rows().map(|k| sign * st[k]).collect(),
    }
}

/// Write every output of a run into `dir` (created if needed).
pub fn write_run_dir(dir: &Path, run: &RunRecord) -> Result<(), IoError> {
    std::fs::create_dir_all(dir).map_err(|e| IoError::os(dir, "create directory", e))?;
    write_series_csv(&dir.join("series.csv"), &run.series)?;
    let tension = run.summary.test == "direct_tension";
    line_plot_png(
        &dir.join("stress_strain.png"),
        &LinePlot {
            title: format!("{}: {}", run.scenario, run.summary.test.replace('_', " ")),
            x_label: if tension {
                "axial strain (%, extension positive)".into()
            } else {
                "axial strain (%, compression positive)".into()
            },
            y_label: if tension {
                "tensile stress (MPa)".into()
            } else {
                "axial stress (MPa, compression positive)".into()
            },
            curves: vec![stress_strain_curve(run, &run.scenario)],
            log_x: false,
            log_y: false,
            points: false,
        },
    )?;
    if let Some(frame) = run.frames.last() {
        crack_pattern_png(
            &dir.join("cracks.png"),
            frame,
            &run.cracks,
            run.specimen_box,
            &format!("{}: cracks at the end of the run", run.scenario),
        )?;
    }
    write_run_mcap(&dir.join("run.mcap"), run)?;
    write_summary(&dir.join("summary.json"), &run.summary)?;
    Ok(())
}
