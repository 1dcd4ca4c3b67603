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
use hotfrac_core::record::RunRecord;
use hotfrac_coupler::{Observer, Progress};
use hotfrac_io::scenario::load_scenario;
use hotfrac_packing::Packing;
use hotfrac_scenario::{PackingSource, Scenario};
use indicatif::{ProgressBar, ProgressStyle};
use std::path::{Path, PathBuf};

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
pub struct Bar(ProgressBar);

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
        Self(pb)
    }

    /// Finish and clear the bar.
    pub fn finish(&self) {
        self.0.finish_and_clear();
    }
}

impl Observer for Bar {
    fn progress(&mut self, p: &Progress) {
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

/// Run a scenario already loaded (its files relative to `base`), writing outputs into `out`.
pub fn run_scenario(s: &Scenario, base: &Path, out: &Path, progress: bool) -> Result<RunRecord> {
    run_scenario_with(s, base, out, progress, &mut hotfrac_coupler::NoCheckpoints)
}

/// [`run_scenario`] with checkpoints taken when `ctl` asks
/// ([`checkpoint::DirCheckpoints`]: every so often and on Ctrl-C).
pub fn run_scenario_with(
    s: &Scenario,
    base: &Path,
    out: &Path,
    progress: bool,
    ctl: &mut dyn hotfrac_coupler::Checkpointer,
) -> Result<RunRecord> {
    let packing = packing_for(s, base).with_context(|| format!("packing of `{}`", s.name))?;
    if let Some(p) = &s.specimen.save_packing {
        hotfrac_io::packing_file::save_packing(&base.join(p), &packing)?;
    }
    let mut bar = Bar::new(&s.name, progress);
    let rec = hotfrac_coupler::run_checkpointed(s, &packing, &mut bar, ctl);
    bar.finish();
    let rec = rec.with_context(|| format!("running `{}`", s.name))?;
    hotfrac_io::outputs::write_run_dir_with(
        out,
        &rec,
        &hotfrac_io::OutputOptions { vtk: s.record.vtk },
    )?;
    Ok(rec)
}

/// Load a scenario file and run it.
pub fn run_file(path: &Path, out: &Path, progress: bool) -> Result<RunRecord> {
    let s = load_scenario(path)?;
    run_scenario(&s, &base_dir(path), out, progress)
}

/// The directory scenario-relative paths are resolved against.
pub fn base_dir(path: &Path) -> PathBuf {
    path.parent()
        .map(Path::to_path_buf)
        .unwrap_or_else(|| PathBuf::from("."))
}
