//! The output directory of one run (`hotfrac run --out DIR`).
//!
//! Writes, each atomically:
//!
//! * `series.csv`, `stress_strain.png` (not for a fluid run), `cracks.png` (every crack on the
//!   last frame, thermal ones yellow–red; only when the run has a frame);
//! * for a fluid run (its series has a `borehole_pressure_mpa` column: injection and
//!   permeability scenes): `borehole_pressure.png`, the borehole pressure against time (ms)
//!   with the breakdown marked when [`Summary::breakdown_pressure_mpa`] is set (the series
//!   itself is `series.csv`);
//! * for every physics record with cells (the `fluid` record's domains): `<name>_map.png`
//!   ([`crate::plot::fluid_map_png`]) of its last cell frame, on the particle frame of the
//!   same step (else the last frame), with every crack of the run, its colour bar spanning the
//!   pressures of that frame;
//! * with a thermal record ([`RunRecord::thermal`]): `thermal.csv` (its series, one row per
//!   temperature increment) and temperature maps of its frames on one shared colour scale:
//!   `temperature_start.png` (first frame), `temperature_end.png` (last frame; the same snapshot
//!   when there is only one) and, with three frames or more, `temperature_peak.png` (the frame of
//!   highest mean temperature). Only frames with a `temperature_c` field count;
//! * when any crack is thermal: `cracks_thermal.png`, the thermal cracks alone (before loading)
//!   on the last thermal frame, else on the last frame;
//! * with [`OutputOptions::vtk`] (the scenario's `record.vtk`): the ParaView files of
//!   [`crate::vtk::write_run_vtk`] (`run.pvd`, `thermal.pvd`, `vtk/*.vtp`);
//! * `run.mcap`, then `summary.json` last, so its presence marks a complete run.
//!
//! [`write_run_dir_with`] writes them all at the end from the finished record (replacing the
//! files of the same names); `StreamWriter` (the `stream` module) writes the same files, the series
//! and `run.mcap` as the run goes.

use crate::error::IoError;
use crate::plot::{
    fluid_map_png, line_plot_marked_png, pressure_range, temperature_map_png, Marker,
    TEMPERATURE_FIELD, TEMPERATURE_LABEL,
};
use crate::{crack_pattern_png, line_plot_png, particle_field_png};
use crate::{write_run_mcap, write_series_csv, write_summary};
use crate::{Curve, LinePlot};
#[cfg(doc)]
use hotfrac_core::record::Summary;
use hotfrac_core::record::{CrackRow, ParticleFrame, PhysicsRecord, RunRecord};

/// Column of the borehole pressure in a fluid run's series, MPa.
pub const BOREHOLE_PRESSURE_COLUMN: &str = "borehole_pressure_mpa";

/// The borehole pressure plot of a fluid run (its series has a [`BOREHOLE_PRESSURE_COLUMN`]):
/// pressure (MPa) against time (ms), and a marker at the peak labelled with the breakdown
/// pressure when the summary has one. `None` for any other run.
pub fn borehole_pressure_plot(run: &RunRecord) -> Option<(LinePlot, Vec<Marker>)> {
    let p = run.series.column(BOREHOLE_PRESSURE_COLUMN)?;
    let t_ms: Vec<f64> = run
        .series
        .column("time_s")
        .unwrap_or_default()
        .iter()
        .map(|t| t * 1e3)
        .collect();
    let mut markers = Vec::new();
    if let Some(pb) = run.summary.breakdown_pressure_mpa {
        // The breakdown is the peak of the curve: mark the (first) highest sample, at pb.
        let peak = p.iter().enumerate().filter(|(_, v)| v.is_finite()).fold(
            None,
            |best: Option<(usize, f64)>, (k, &v)| match best {
                Some((_, b)) if b >= v => best,
                _ => Some((k, v)),
            },
        );
        if let Some(&t) = peak.and_then(|(k, _)| t_ms.get(k)) {
            markers.push(Marker {
                x: t,
                y: pb,
                label: format!("breakdown {} MPa at {} ms", fmt_3(pb), fmt_3(t)),
            });
        }
    }
    let plot = LinePlot {
        title: format!("{}: borehole pressure", run.scenario),
        x_label: "time (ms)".into(),
        y_label: "borehole pressure (MPa)".into(),
        curves: vec![Curve {
            label: String::new(),
            x: t_ms,
            y: p,
        }],
        log_x: false,
        log_y: false,
        points: false,
    };
    Some((plot, markers))
}

/// Three significant digits, without trailing zeros.
fn fmt_3(v: f64) -> String {
    if v == 0.0 || !v.is_finite() {
        return format!("{v}");
    }
    let decimals = (2 - v.abs().log10().floor() as i32).max(0) as usize;
    let s = format!("{v:.decimals$}");
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}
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

/// The thermal frames worth a temperature map, by role: `("start", first)`, `("end", last)`
/// and, with three frames or more, `("peak", highest mean temperature)` (the earliest of equal
/// means). Only frames with a `temperature_c` field count; the file of role `r` is
/// `temperature_<r>.png`.
pub fn temperature_snapshots(thermal: &PhysicsRecord) -> Vec<(&'static str, &ParticleFrame)> {
    let frames: Vec<(&ParticleFrame, &[f64])> = thermal
        .frames
        .iter()
        .filter_map(|f| Some((f, temperatures(f)?)))
        .collect();
    let (Some(first), Some(last)) = (frames.first(), frames.last()) else {
        return Vec::new();
    };
    let mut out = vec![("start", first.0), ("end", last.0)];
    if frames.len() >= 3 {
        let mut peak = (f64::NEG_INFINITY, first.0);
        for &(f, t) in &frames {
            let m = mean_finite(t);
            if m > peak.0 {
                peak = (m, f);
            }
        }
        out.push(("peak", peak.1));
    }
    out
}

/// The range `(min, max)` of every finite `temperature_c` value over `frames`, °C (`None`
/// when there is none), so that the temperature maps of one run share a colour scale.
pub fn temperature_range<'f>(
    frames: impl IntoIterator<Item = &'f ParticleFrame>,
) -> Option<(f64, f64)> {
    let (lo, hi) = frames
        .into_iter()
        .filter_map(temperatures)
        .flatten()
        .filter(|t| t.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &t| {
            (a.min(t), b.max(t))
        });
    (lo <= hi).then_some((lo, hi))
}

/// The `temperature_c` field of a frame.
fn temperatures(frame: &ParticleFrame) -> Option<&[f64]> {
    frame
        .fields
        .iter()
        .find(|(n, _)| n == TEMPERATURE_FIELD)
        .map(|(_, v)| v.as_slice())
}

/// Mean of the finite values (−∞ when there are none, so such a frame is never the peak).
fn mean_finite(values: &[f64]) -> f64 {
    let (sum, n) = values
        .iter()
        .filter(|v| v.is_finite())
        .fold((0.0, 0usize), |(s, n), &v| (s + v, n + 1));
    if n > 0 {
        sum / n as f64
    } else {
        f64::NEG_INFINITY
    }
}

/// A thermal-clock time for a figure title: minutes below two hours, else hours.
fn fmt_clock(seconds: f64) -> String {
    let short = |v: f64| {
        let s = format!("{v:.1}");
        s.strip_suffix(".0").map(str::to_string).unwrap_or(s)
    };
    if seconds.abs() < 7200.0 {
        format!("{} min", short(seconds / 60.0))
    } else {
        format!("{} h", short(seconds / 3600.0))
    }
}

/// The title of `cracks.png`.
fn cracks_title(scenario: &str, cracks: &[CrackRow]) -> String {
    if !cracks.is_empty() && cracks.iter().all(|c| c.is_thermal()) {
        format!("{scenario}: cracks at the end of the run (all thermal)")
    } else {
        format!("{scenario}: cracks at the end of the run")
    }
}

/// Write every output of a run into `dir` (created if needed); see the module documentation
/// for the files.
pub fn write_run_dir(dir: &Path, run: &RunRecord) -> Result<(), IoError> {
    write_run_dir_with(dir, run, &OutputOptions::default())
}

/// Which optional outputs [`write_run_dir_with`] writes.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct OutputOptions {
    /// The ParaView files of [`crate::vtk::write_run_vtk`] (`run.pvd`, `vtk/*.vtp`; the
    /// scenario's `record.vtk`). Default false.
    pub vtk: bool,
}

/// [`write_run_dir`] with the optional outputs of `options`.
pub fn write_run_dir_with(
    dir: &Path,
    run: &RunRecord,
    options: &OutputOptions,
) -> Result<(), IoError> {
    std::fs::create_dir_all(dir).map_err(|e| IoError::os(dir, "create directory", e))?;
    write_series_csv(&dir.join("series.csv"), &run.series)?;
    // Every physics record's series as `<name>.csv`.
    for p in run.physics.iter().filter(|p| !p.series.columns.is_empty()) {
        write_series_csv(&dir.join(format!("{}.csv", p.name)), &p.series)?;
    }
    write_run_files(dir, run, options)?;
    write_run_mcap(&dir.join("run.mcap"), run)?;
    write_summary(&dir.join("summary.json"), &run.summary)?;
    Ok(())
}

/// The outputs of a run made from the finished record only: the figures and the ParaView
/// files (not the series CSVs, `run.mcap` and `summary.json`, which
/// `StreamWriter` (the `stream` module) writes as the run goes).
pub(crate) fn write_run_files(
    dir: &Path,
    run: &RunRecord,
    options: &OutputOptions,
) -> Result<(), IoError> {
    match borehole_pressure_plot(run) {
        Some((plot, markers)) => {
            line_plot_marked_png(&dir.join("borehole_pressure.png"), &plot, &markers)?
        }
        None => stress_strain_png(dir, run)?,
    }
    if let Some(frame) = run.frames.last() {
        crack_pattern_png(
            &dir.join("cracks.png"),
            frame,
            &run.cracks,
            run.specimen_box,
            &cracks_title(&run.scenario, &run.cracks),
        )?;
    }
    for p in &run.physics {
        let (Some(cells), Some(last)) = (p.cells.last(), run.frames.last()) else {
            continue;
        };
        let frame = run
            .frames
            .iter()
            .rev()
            .find(|f| f.step == cells.step)
            .unwrap_or(last);
        // The shown frame's own range: the end state often holds a small fraction of the
        // run's peak pressure, which the run's range would wash out (the bar gives the scale).
        let range = pressure_range(std::iter::once(cells)).unwrap_or((0.0, 0.0));
        let title = format!(
            "{}: {} pressure and cracks, t = {} ms",
            run.scenario,
            p.name,
            fmt_3(cells.time_s * 1e3)
        );
        fluid_map_png(
            &dir.join(format!("{}_map.png", p.name)),
            frame,
            cells,
            &run.cracks,
            run.specimen_box,
            range,
            &title,
        )?;
    }
    write_thermal_files(dir, run)?;
    if options.vtk {
        crate::vtk::write_run_vtk(dir, run)?;
    }
    Ok(())
}

/// `stress_strain.png`: the loading curve of the series.
fn stress_strain_png(dir: &Path, run: &RunRecord) -> Result<(), IoError> {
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
    )
}

/// The temperature maps and `cracks_thermal.png` (see the module documentation).
fn write_thermal_files(dir: &Path, run: &RunRecord) -> Result<(), IoError> {
    if let Some(thermal) = run.thermal() {
        let snapshots = temperature_snapshots(thermal);
        let range = temperature_range(&thermal.frames);
        for (role, frame) in &snapshots {
            let path = dir.join(format!("temperature_{role}.png"));
            let title = format!(
                "{}: temperature at {role}, t = {}",
                run.scenario,
                fmt_clock(frame.time_s)
            );
            match range {
                Some(range) => temperature_map_png(&path, frame, range, &title)?,
                // No finite temperature anywhere: grey discs, "no finite values" on the bar.
                None => {
                    particle_field_png(&path, frame, TEMPERATURE_FIELD, TEMPERATURE_LABEL, &title)?
                }
            }
        }
    }
    let thermal_cracks: Vec<CrackRow> = run
        .cracks
        .iter()
        .filter(|c| c.is_thermal())
        .cloned()
        .collect();
    let thermal_frame = run.thermal().and_then(|t| t.frames.last());
    if let (false, Some(frame)) = (
        thermal_cracks.is_empty(),
        thermal_frame.or(run.frames.last()),
    ) {
        crack_pattern_png(
            &dir.join("cracks_thermal.png"),
            frame,
            &thermal_cracks,
            run.specimen_box,
            &format!("{}: thermal cracks (before loading)", run.scenario),
        )?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::read_series_csv;
    use crate::test_support::{
        sample_heated_record, sample_injection_record, sample_record, test_dir,
    };
    use std::collections::BTreeSet;

    /// The file names in `dir`.
    fn names(dir: &Path) -> BTreeSet<String> {
        std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect()
    }

    /// Asserts `path` is a PNG and not tiny.
    fn assert_png(path: &Path) {
        crate::test_support::check_png(path, 10_000);
    }

    #[test]
    fn run_dir_writes_the_thermal_files() {
        let dir = test_dir("out_thermal");
        let run = sample_heated_record();
        write_run_dir(&dir, &run).unwrap();
        let expected: BTreeSet<String> = [
            "series.csv",
            "stress_strain.png",
            "cracks.png",
            "thermal.csv",
            "temperature_start.png",
            "temperature_peak.png",
            "temperature_end.png",
            "cracks_thermal.png",
            "run.mcap",
            "summary.json",
        ]
        .iter()
        .map(|s| s.to_string())
        .collect();
        // Exactly these: no temporary file left behind.
        assert_eq!(names(&dir), expected);
        for png in expected.iter().filter(|n| n.ends_with(".png")) {
            assert_png(&dir.join(png));
        }
        let thermal = run.thermal().unwrap();
        let csv = read_series_csv(&dir.join("thermal.csv")).unwrap();
        assert_eq!(csv.rows.len(), 9);
        assert_eq!(csv.columns, thermal.series.columns);
        assert_eq!(csv.rows, thermal.series.rows);
        let text = std::fs::read_to_string(dir.join("thermal.csv")).unwrap();
        assert_eq!(text.lines().count(), 1 + 9);
        assert!(text.starts_with("time_s,furnace_c,mean_c,"), "{text}");
        assert_eq!(crate::read_run_mcap(&dir.join("run.mcap")).unwrap(), run);
    }

    #[test]
    fn injection_run_dir_has_the_pressure_curve_and_the_fluid_map() {
        let dir = test_dir("out_injection");
        let run = sample_injection_record();
        write_run_dir_with(&dir, &run, &OutputOptions { vtk: true }).unwrap();
        let got = names(&dir);
        for name in [
            "series.csv",
            "borehole_pressure.png",
            "cracks.png",
            "fluid_map.png",
            "cracks_thermal.png",
            "run.mcap",
            "run.pvd",
            "summary.json",
            "vtk",
        ] {
            assert!(got.contains(name), "no {name} in {got:?}");
        }
        // No stress–strain curve (a fluid run has none), no fluid.csv (no columns of its own).
        assert!(!got.contains("stress_strain.png"), "{got:?}");
        assert!(!got.contains("fluid.csv"), "{got:?}");
        assert_eq!(got.len(), 9, "{got:?}");
        assert_png(&dir.join("borehole_pressure.png"));
        assert_png(&dir.join("fluid_map.png"));
        let csv = read_series_csv(&dir.join("series.csv")).unwrap();
        assert_eq!(csv.rows, run.series.rows);
        assert_eq!(crate::read_run_mcap(&dir.join("run.mcap")).unwrap(), run);
        // The cells are parts of run.pvd, one per cell frame, after the particles, cracks, walls.
        let pvd = crate::read_pvd(&dir.join("run.pvd")).unwrap();
        let cells: Vec<_> = pvd.iter().filter(|e| e.part == 3).collect();
        assert_eq!(cells.len(), 3);
        assert_eq!(cells[2].file, "vtk/fluid_cells_0002.vtp");
        assert_eq!(cells[2].time_s, run.frames[2].time_s);
    }

    #[test]
    fn borehole_plot_marks_the_breakdown_at_the_peak() {
        let mut run = sample_injection_record();
        let (plot, markers) = borehole_pressure_plot(&run).unwrap();
        assert_eq!(plot.curves.len(), 1);
        let c = &plot.curves[0];
        assert_eq!(c.y, run.series.column("borehole_pressure_mpa").unwrap());
        // Time in ms.
        assert_eq!(c.x[3], run.series.rows[3][0] * 1e3);
        assert_eq!(markers.len(), 1);
        let m = &markers[0];
        assert_eq!((m.x, m.y), (c.x[25], 12.5));
        assert_eq!(m.label, "breakdown 12.5 MPa at 0.833 ms");
        // No breakdown: the curve without a marker; no pressure column: no plot.
        run.summary.breakdown_pressure_mpa = None;
        assert!(borehole_pressure_plot(&run).unwrap().1.is_empty());
        assert!(borehole_pressure_plot(&sample_record()).is_none());
        let dir = test_dir("out_no_breakdown");
        write_run_dir(&dir, &run).unwrap();
        assert_png(&dir.join("borehole_pressure.png"));
        assert_eq!(fmt_3(0.000_123_4), "0.000123");
        assert_eq!(fmt_3(1234.0), "1234");
        assert_eq!(fmt_3(2.0), "2");
    }

    #[test]
    fn run_dir_without_thermal_record_draws_thermal_cracks_on_the_last_frame() {
        let dir = test_dir("out_plain");
        let mut run = sample_record();
        write_run_dir(&dir, &run).unwrap();
        let got = names(&dir);
        // The sample has two thermal cracks but no thermal record.
        assert!(got.contains("cracks_thermal.png"), "{got:?}");
        assert_png(&dir.join("cracks_thermal.png"));
        assert!(!got.contains("thermal.csv"), "{got:?}");
        assert!(
            !got.iter().any(|n| n.starts_with("temperature_")),
            "{got:?}"
        );

        // No thermal crack: no thermal crack figure.
        let dir = test_dir("out_mechanical");
        run.cracks.retain(|c| !c.is_thermal());
        write_run_dir(&dir, &run).unwrap();
        assert!(!names(&dir).contains("cracks_thermal.png"));
        assert_eq!(names(&dir).len(), 5);
    }

    #[test]
    fn heat_only_run_without_mechanical_frames_still_maps_its_cracks() {
        let dir = test_dir("out_heat_only");
        let mut run = sample_heated_record();
        run.frames.clear();
        write_run_dir(&dir, &run).unwrap();
        let got = names(&dir);
        assert!(!got.contains("cracks.png"), "{got:?}");
        assert!(got.contains("cracks_thermal.png"), "{got:?}");
        assert!(got.contains("temperature_peak.png"), "{got:?}");
    }

    #[test]
    fn snapshots_pick_start_peak_and_end() {
        let mut thermal = sample_heated_record().thermal().unwrap().clone();
        let roles = |t: &PhysicsRecord| -> Vec<(&'static str, u64)> {
            temperature_snapshots(t)
                .iter()
                .map(|(r, f)| (*r, f.step))
                .collect()
        };
        // The middle frame (step 40000) is the hottest.
        assert_eq!(
            roles(&thermal),
            [("start", 0), ("end", 80_000), ("peak", 40_000)]
        );
        let (lo, hi) = temperature_range(&thermal.frames).unwrap();
        assert_eq!(lo, 25.0);
        let max = thermal.frames[1].fields[0]
            .1
            .iter()
            .copied()
            .fold(0.0, f64::max);
        assert_eq!(hi, max);
        assert!(hi > 500.0);

        // Frames without temperatures do not count; two frames have no peak.
        thermal.frames[1].fields.clear();
        assert_eq!(roles(&thermal), [("start", 0), ("end", 80_000)]);
        assert!(temperature_range(&thermal.frames).unwrap().1 < 100.0);
        thermal.frames.truncate(1);
        assert_eq!(roles(&thermal), [("start", 0), ("end", 0)]);
        thermal.frames[0].fields[0].1.fill(f64::NAN);
        assert_eq!(temperature_range(&thermal.frames), None);
        thermal.frames.clear();
        assert!(roles(&thermal).is_empty());
    }

    #[test]
    fn temperature_maps_without_any_finite_temperature_still_draw() {
        let dir = test_dir("out_nan_temperature");
        let mut run = sample_heated_record();
        for f in &mut run.thermal_mut().unwrap().frames {
            f.fields[0].1.fill(f64::NAN);
        }
        write_run_dir(&dir, &run).unwrap();
        assert_png(&dir.join("temperature_start.png"));
        assert_png(&dir.join("temperature_peak.png"));
    }

    #[test]
    fn titles_read_well() {
        assert_eq!(fmt_clock(0.0), "0 min");
        assert_eq!(fmt_clock(5400.0), "90 min");
        assert_eq!(fmt_clock(76_667.0), "21.3 h");
        let mut cracks = crate::test_support::sample_cracks();
        assert_eq!(
            cracks_title("a", &cracks),
            "a: cracks at the end of the run"
        );
        cracks.retain(|c| c.is_thermal());
        assert_eq!(
            cracks_title("a", &cracks),
            "a: cracks at the end of the run (all thermal)"
        );
        assert_eq!(cracks_title("a", &[]), "a: cracks at the end of the run");
    }
}
