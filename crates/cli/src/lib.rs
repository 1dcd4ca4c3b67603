//! # hotfrac-cli
//!
//! What the `hotfrac` program and the figure suite share: loading a scenario file, getting its
//! packing (generated, or read from a file relative to the scenario), running it with a
//! progress bar and writing the outputs.
//!
//! ```no_run
//! let out = hotfrac_cli::run_file(
//!     std::path::Path::new("scenarios/ucs.ron"),
//!     std::path::Path::new("runs/ucs"),
//!     true,
//! ).unwrap();
//! println!("UCS {:?} MPa", out.summary.peak_stress_mpa);
//! ```

pub mod check;
pub mod checkpoint;
pub mod sweep;

use anyhow::{Context, Result};
use hotfrac_core::record::{
    CellFrame, CrackRow, ParticleFrame, RecordPart, RunRecord, ScalarSeries, StageCount,
};
use hotfrac_coupler::{Observer, Progress};
use hotfrac_io::scenario::load_scenario;
use hotfrac_packing::Packing;
use hotfrac_scenario::{PackingSource, Scenario};
use indicatif::{ProgressBar, ProgressStyle};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// The packing of a scenario: generated, or loaded from a file relative to `base`.
pub fn packing_for(s: &Scenario, base: &Path) -> Result<Packing> {
    let p = match &s.specimen.packing {
        PackingSource::File(f) => hotfrac_io::packing_file::load_packing(&base.join(&f.path))?,
        PackingSource::Table(f) => hotfrac_io::packing_file::load_table(
            &base.join(&f.path),
            s.specimen.bond_gap_tolerance,
            s.seed,
        )?,
        _ => hotfrac_coupler::pack(s)?,
    };
    Ok(p)
}

/// A progress bar on a terminal (hidden otherwise) showing steps, simulated time and stress.
/// The bar, and whether it ticks on its own (until the run's first progress report).
pub struct Bar(ProgressBar, bool);

impl Bar {
    /// A bar for a scene named `name`.
    pub fn new(name: &str, show: bool) -> Self {
        let pb = if show {
            ProgressBar::new_spinner()
        } else {
            ProgressBar::hidden()
        };
        pb.set_style(
            ProgressStyle::with_template("{spinner} {prefix} [{elapsed_precise}] {msg}")
                .unwrap_or_else(|_| ProgressStyle::default_spinner()),
        );
        pb.set_prefix(name.to_string());
        Self(pb, false)
    }

    /// Show `text` as the bar's message, ticking on its own until the run's first progress
    /// report (a step that takes seconds, like packing, before the run reports).
    pub fn message(&self, text: &str) {
        self.0.set_message(text.to_string());
        self.0
            .enable_steady_tick(std::time::Duration::from_millis(250));
    }

    /// Finish and clear the bar.
    pub fn finish(&self) {
        self.0.finish_and_clear();
    }
}

impl Observer for Bar {
    fn progress(&mut self, p: &Progress) {
        if std::mem::take(&mut self.1) {
            self.0.disable_steady_tick();
        }
        if let Some(f) = p.furnace_c {
            self.0.set_message(format!(
                "{:<11} furnace {:6.1} °C  real time {:7.2} h  mechanical step {:>9}  cracks {}",
                p.phase,
                f,
                p.time_s / 3600.0,
                p.step,
                p.cracks
            ));
            self.0.tick();
            return;
        }
        self.0.set_message(format!(
            "{:<11} step {:>9}  t = {:.3e} s  strain {:.4} %  stress {:8.2} MPa  peak {:8.2} MPa  cracks {}",
            p.phase,
            p.step,
            p.time_s,
            p.strain * 100.0,
            p.stress_mpa,
            p.peak_mpa,
            p.cracks
        ));
        self.0.tick();
    }
}

/// How a run writes its outputs.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct RunOptions {
    /// Show a progress bar. Default false.
    pub progress: bool,
    /// Remove the outputs of an earlier run in the output directory first (`--overwrite`);
    /// without it such a directory is refused. Default false.
    pub overwrite: bool,
}

/// The observer of a run: the progress bar, and every record streamed to the outputs as it is
/// made ([`hotfrac_io::StreamWriter`]). The first write error stops the writing (the run goes
/// on; the error is reported when it ends).
pub(crate) struct Streaming {
    bar: Bar,
    writer: Option<hotfrac_io::StreamWriter>,
    error: Option<hotfrac_io::IoError>,
    /// Records written and the wall-clock seconds the writes took.
    records: u64,
    seconds: f64,
}

impl Streaming {
    /// Start the outputs in `out` with the record so far `start` (its scenario's name and
    /// schedule for a fresh run; a checkpoint's record for a resumed one).
    pub(crate) fn start(
        name: &str,
        out: &Path,
        start: &RunRecord,
        options: &hotfrac_io::StreamOptions,
        progress: bool,
    ) -> Result<Self> {
        let t_start = Instant::now();
        let writer = hotfrac_io::StreamWriter::start(out, start, options)?;
        Ok(Self {
            bar: Bar::new(name, progress),
            writer: Some(writer),
            error: None,
            records: 0,
            seconds: t_start.elapsed().as_secs_f64(),
        })
    }

    /// The specimen box, once the packing of a run started before it is made.
    pub(crate) fn specimen(&mut self, specimen_box: [f64; 4]) -> Result<()> {
        let t = Instant::now();
        if let Some(w) = self.writer.as_mut() {
            w.specimen(specimen_box)?;
        }
        self.seconds += t.elapsed().as_secs_f64();
        Ok(())
    }

    /// The run failed before it made anything (its packing): remove the `run.mcap` begun in
    /// `out`, and `out` itself if the run `created` it, so that nothing of it stays behind.
    pub(crate) fn abandon(mut self, out: &Path, created: bool) {
        self.bar.finish();
        drop(self.writer.take());
        let _ = std::fs::remove_file(out.join("run.mcap"));
        if created {
            // Only an empty directory is removed.
            let _ = std::fs::remove_dir(out);
        }
    }

    /// The run returned `r`: on an error (an interruption after its checkpoint, a failure),
    /// flush what was streamed so that the files hold every record up to the stop.
    pub(crate) fn ended<T>(
        &mut self,
        r: Result<T, hotfrac_coupler::CouplerError>,
    ) -> Result<T, hotfrac_coupler::CouplerError> {
        if r.is_err() {
            if let Some(w) = self.writer.as_mut() {
                // The run's own error is the one to report.
                let _ = w.flush();
            }
        }
        r
    }

    /// The run ended with `rec`: report a write error, else add the `outputs` stage (and
    /// `packing` when given) to its summary and write the rest of the outputs.
    pub(crate) fn finish(
        mut self,
        rec: &mut RunRecord,
        packing_seconds: Option<f64>,
        out: &Path,
    ) -> Result<()> {
        if let Some(e) = self.error.take() {
            return Err(anyhow::Error::new(e).context(format!(
                "writing the outputs of `{}` into {}",
                rec.scenario,
                out.display()
            )));
        }
        let writer = self
            .writer
            .take()
            .expect("no write error: the writer is there");
        // The same summary goes into run.mcap and summary.json, so the end-of-run files' own
        // time cannot be in it: `outputs` is what the writes cost while the run went.
        let stages = &mut rec.summary.stages;
        if let Some(seconds) = packing_seconds {
            stages.insert(
                0,
                StageCount {
                    stage: "packing".into(),
                    runs: 1,
                    seconds,
                },
            );
        }
        stages.push(StageCount {
            stage: "outputs".into(),
            runs: self.records,
            seconds: self.seconds,
        });
        writer.finish(rec)?;
        Ok(())
    }

    fn write(
        &mut self,
        f: impl FnOnce(&mut hotfrac_io::StreamWriter) -> Result<(), hotfrac_io::IoError>,
    ) {
        if let Some(w) = self.writer.as_mut() {
            let t = Instant::now();
            if let Err(e) = f(w) {
                self.error = Some(e);
                self.writer = None;
            }
            self.seconds += t.elapsed().as_secs_f64();
            self.records += 1;
        }
    }
}

impl Observer for Streaming {
    fn progress(&mut self, p: &Progress) {
        self.bar.progress(p);
    }
    fn row(&mut self, part: RecordPart<'_>, series: &ScalarSeries) {
        self.write(|w| w.row(part, series));
    }
    fn frame(&mut self, part: RecordPart<'_>, frame: &ParticleFrame) {
        self.write(|w| w.frame(part, frame));
    }
    fn cells(&mut self, part: RecordPart<'_>, cells: &CellFrame) {
        self.write(|w| w.cells(part, cells));
    }
    fn cracks(&mut self, cracks: &[CrackRow]) {
        self.write(|w| w.cracks(cracks));
    }
}

/// Run a scenario already loaded (its files relative to `base`), writing outputs into `out`
/// (refused if it holds an earlier run's outputs).
pub fn run_scenario(s: &Scenario, base: &Path, out: &Path, progress: bool) -> Result<RunRecord> {
    let options = RunOptions {
        progress,
        overwrite: false,
    };
    run_scenario_with(s, base, out, &options, &mut hotfrac_coupler::NoCheckpoints)
}

/// [`run_scenario`] with `options`. The series rows and `run.mcap` messages are written as they
/// are recorded; the figures, the ParaView files and last `summary.json` when the run ends.
/// The summary's `stages` gain `packing` (making or loading the packing) and `outputs` (the
/// writes of the records streamed while the run went, runs = records), around the coupler's
/// `setup` and the schedule's stages.
///
/// Checkpoints are taken when `ctl` asks ([`checkpoint::DirCheckpoints`]: every so often and
/// on Ctrl-C).
pub fn run_scenario_with(
    s: &Scenario,
    base: &Path,
    out: &Path,
    options: &RunOptions,
    ctl: &mut dyn hotfrac_coupler::Checkpointer,
) -> Result<RunRecord> {
    // The outputs start before the packing is made (which takes seconds for a generated
    // specimen): the directory is claimed (an earlier run's outputs refused) at once, and a run
    // killed while it packs leaves a `run.mcap` naming its scenario and schedule.
    let start = RunRecord {
        scenario: s.name.clone(),
        schedule: hotfrac_coupler::Schedule::for_scenario(s).lines(),
        specimen_box: [f64::NAN; 4],
        ..RunRecord::default()
    };
    let stream_options = hotfrac_io::StreamOptions {
        outputs: hotfrac_io::OutputOptions { vtk: s.record.vtk },
        overwrite: options.overwrite,
        ..hotfrac_io::StreamOptions::default()
    };
    let created = !out.exists();
    let mut obs = Streaming::start(&s.name, out, &start, &stream_options, options.progress)?;
    obs.bar.message("packing the specimen");
    let t_packing = Instant::now();
    let packed = packing_for(s, base).and_then(|p| {
        if let Some(f) = &s.specimen.save_packing {
            hotfrac_io::packing_file::save_packing(&base.join(f), &p)?;
        }
        Ok(p)
    });
    let packing = match packed {
        Ok(p) => p,
        Err(e) => {
            // Nothing of the run was made: leave no file of it behind.
            obs.abandon(out, created);
            return Err(e.context(format!("packing of `{}`", s.name)));
        }
    };
    let packing_seconds = t_packing.elapsed().as_secs_f64();
    obs.specimen(packing.bounds)?;
    let rec = hotfrac_coupler::run_checkpointed(s, &packing, &mut obs, ctl);
    obs.bar.finish();
    let mut rec = obs
        .ended(rec)
        .with_context(|| format!("running `{}`", s.name))?;
    obs.finish(&mut rec, Some(packing_seconds), out)?;
    Ok(rec)
}

/// Load a scenario file and run it.
pub fn run_file(path: &Path, out: &Path, progress: bool) -> Result<RunRecord> {
    let s = load_scenario(path)?;
    run_scenario(&s, &base_dir(path), out, progress)
}

/// Load a scenario file and run it with `options`.
pub fn run_file_with(path: &Path, out: &Path, options: &RunOptions) -> Result<RunRecord> {
    let s = load_scenario(path)?;
    run_scenario_with(
        &s,
        &base_dir(path),
        out,
        options,
        &mut hotfrac_coupler::NoCheckpoints,
    )
}

/// The directory scenario-relative paths are resolved against.
pub fn base_dir(path: &Path) -> PathBuf {
    path.parent()
        .map(Path::to_path_buf)
        .unwrap_or_else(|| PathBuf::from("."))
}
