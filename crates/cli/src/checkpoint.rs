//! Checkpoints of `hotfrac run` and `hotfrac resume`: `--checkpoint-every DURATION`
//! (wall-clock), Ctrl-C (write one and stop), and continuing a run directory's checkpoint.

use anyhow::{Context, Result};
use hotfrac_core::record::RunRecord;
use hotfrac_coupler::{Checkpoint, CheckpointRequest, Checkpointer, CouplerError, Restored};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// Parse a wall-clock duration written as a number and a unit: `s`, `min` or `h` (`30s`,
/// `5min`, `1.5h`).
pub fn parse_duration(text: &str) -> Result<Duration, String> {
    let t = text.trim();
    let bad = || {
        format!(
            "`{text}` is not a duration: write a positive number followed by s, min or h \
             (e.g. `30s`, `5min`, `1h`)"
        )
    };
    let split = t
        .find(|c: char| !(c.is_ascii_digit() || c == '.'))
        .ok_or_else(bad)?;
    let (num, unit) = t.split_at(split);
    let v: f64 = num.parse().map_err(|_| bad())?;
    let scale = match unit.trim() {
        "s" => 1.0,
        "min" => 60.0,
        "h" => 3600.0,
        _ => return Err(bad()),
    };
    let secs = v * scale;
    if !(secs > 0.0 && secs < 1e9) {
        return Err(format!(
            "`{text}` is not a usable checkpoint interval: it must be more than 0 s and less than 10⁹ s"
        ));
    }
    Ok(Duration::from_secs_f64(secs))
}

/// The Ctrl-C flag: set by the handler, read at every safe point of the run.
///
/// The first Ctrl-C asks the run to write a checkpoint and stop; a second one exits at once
/// (status 130), for a run that does not reach its next safe point.
pub fn install_interrupt() -> Arc<AtomicBool> {
    let flag = Arc::new(AtomicBool::new(false));
    let f = flag.clone();
    // Only one handler per process: a failure (already set) leaves Ctrl-C as it is.
    let _ = ctrlc::set_handler(move || {
        if f.swap(true, Ordering::SeqCst) {
            eprintln!("\nsecond interrupt: exiting without a checkpoint");
            std::process::exit(130);
        }
    });
    flag
}

/// The checkpointer of a run directory: every `every` of wall-clock time, and on Ctrl-C
/// (then the run stops), it writes `DIR/checkpoint.bin`.
pub struct DirCheckpoints {
    dir: PathBuf,
    every: Option<Duration>,
    last: Instant,
    interrupt: Arc<AtomicBool>,
    /// The last checkpoint written: its path and size in bytes.
    pub written: Option<(PathBuf, usize)>,
    /// Checkpoints written.
    pub count: u64,
    /// The final state hash, once the run finished.
    pub state_hash: Option<u64>,
}

impl DirCheckpoints {
    /// Checkpoints into `dir` every `every` (none: on Ctrl-C only), watching `interrupt`.
    pub fn new(dir: &Path, every: Option<Duration>, interrupt: Arc<AtomicBool>) -> Self {
        Self {
            dir: dir.to_path_buf(),
            every,
            last: Instant::now(),
            interrupt,
            written: None,
            count: 0,
            state_hash: None,
        }
    }
}

impl Checkpointer for DirCheckpoints {
    fn request(&mut self) -> CheckpointRequest {
        if self.interrupt.load(Ordering::Relaxed) {
            return CheckpointRequest::SaveAndStop;
        }
        match self.every {
            Some(e) if self.last.elapsed() >= e => CheckpointRequest::Save,
            _ => CheckpointRequest::None,
        }
    }

    fn save(&mut self, ck: &Checkpoint<'_>) -> Result<(), String> {
        let w = hotfrac_io::checkpoint::write(&self.dir, ck).map_err(|e| e.to_string())?;
        self.written = Some(w);
        self.count += 1;
        self.last = Instant::now();
        Ok(())
    }

    fn finished(&mut self, h: u64) {
        self.state_hash = Some(h);
    }
}

/// The line that tells how to continue an interrupted run, if `e` is the interruption.
pub fn resume_hint(e: &anyhow::Error, ctl: &DirCheckpoints) -> Option<String> {
    let interrupted = e.chain().any(|c| {
        matches!(
            c.downcast_ref::<CouplerError>(),
            Some(CouplerError::Interrupted { .. })
        )
    });
    let (path, size) = ctl.written.as_ref()?;
    interrupted.then(|| {
        format!(
            "interrupted: checkpoint written to {} ({size} bytes); continue with: hotfrac resume {}",
            path.display(),
            ctl.dir.display()
        )
    })
}

/// Continue the run of directory `dir` from its checkpoint and write its outputs there. The
/// outputs are rewritten, then streamed: `series.csv`, the physics series and `run.mcap` are
/// first written anew with the record the checkpoint holds (what the interrupted run wrote
/// after its checkpoint is dropped, since the resumed run records it again), then grow as the
/// resumed run records, like a fresh run's; the figures and last `summary.json` are written at
/// the end. The checkpoint is removed once the outputs are written (the run is complete).
///
/// `ctl` is asked at every safe point as in a fresh run ([`DirCheckpoints`] for `hotfrac
/// resume`).
pub fn resume_dir(
    dir: &Path,
    progress: bool,
    ctl: &mut dyn hotfrac_coupler::Checkpointer,
) -> Result<RunRecord> {
    let path = hotfrac_io::checkpoint::path_in(dir);
    if !path.is_file() {
        anyhow::bail!(
            "{} holds no checkpoint to resume ({}): a run writes one on Ctrl-C or with \
             --checkpoint-every, and removes it once its outputs are complete",
            dir.display(),
            path.display()
        );
    }
    let r: Restored = hotfrac_io::checkpoint::read(dir)
        .with_context(|| format!("reading the checkpoint of {}", dir.display()))?;
    let s = r.scenario.clone();
    let stream_options = hotfrac_io::StreamOptions {
        outputs: hotfrac_io::OutputOptions { vtk: s.record.vtk },
        // The interrupted run's outputs are this run's: they are rewritten from the checkpoint.
        overwrite: true,
        ..hotfrac_io::StreamOptions::default()
    };
    let start = hotfrac_coupler::record_so_far(&r);
    let mut obs = crate::Streaming::start(&s.name, dir, &start, &stream_options, progress)?;
    let rec = hotfrac_coupler::resume(r, &mut obs, ctl);
    obs.bar.finish();
    let mut rec = obs
        .ended(rec)
        .with_context(|| format!("resuming `{}`", s.name))?;
    obs.finish(&mut rec, None, dir)?;
    let ck = hotfrac_io::checkpoint::path_in(dir);
    std::fs::remove_file(&ck).with_context(|| format!("removing {}", ck.display()))?;
    Ok(rec)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn durations_parse_in_s_min_and_h() {
        assert_eq!(parse_duration("30s").unwrap(), Duration::from_secs(30));
        assert_eq!(parse_duration("5min").unwrap(), Duration::from_secs(300));
        assert_eq!(parse_duration("1h").unwrap(), Duration::from_secs(3600));
        assert_eq!(parse_duration("1.5h").unwrap(), Duration::from_secs(5400));
        assert_eq!(parse_duration(" 2 min ").unwrap(), Duration::from_secs(120));
    }

    #[test]
    fn bad_durations_say_what_is_allowed() {
        for t in [
            "30",
            "5 minutes",
            "h",
            "-1s",
            "1e3s",
            "0s",
            "s30",
            "1.2.3s",
            "",
        ] {
            let e = parse_duration(t).unwrap_err();
            assert!(
                e.contains(&format!("`{t}`"))
                    && (e.contains("s, min or h") || e.contains("more than 0 s")),
                "{t}: {e}"
            );
        }
    }
}
