//! Checkpoint and resume (issue 11 item 2): a run stopped at a safe point in the middle of a
//! phase, its checkpoint encoded to bytes and decoded again (what a fresh process reads from
//! `checkpoint.bin`), and resumed, ends with the same summary (but for wall-clock times), the
//! same series, cracks, frames and physics records, and the same final state hash as the
//! uninterrupted run, bit for bit, at 1 and 2 threads; for a lab test (UCS), a furnace
//! treatment (`scenarios/heat_treated_ucs.ron`, small) and an injection
//! (`scenarios/injection.ron`, small). Checkpoints taken without stopping leave a run
//! unchanged; a checkpoint of another format version is refused.

use hotfrac_core::record::RunRecord;
use hotfrac_coupler::{
    pack, resume, run_checkpointed, Checkpoint, CheckpointRequest, Checkpointer, Restored,
    Scenario, Silent,
};
use hotfrac_io::checkpoint;
use hotfrac_packing::Packing;
use hotfrac_tests::{
    comparable, quick_ucs, small_injection, small_treated, summary_bits, with_threads,
};
use std::path::Path;

/// Stops the run at its `stop_at`-th safe point (0: never) and, every `save_every` safe points
/// (0: never), checkpoints without stopping; keeps the last checkpoint's bytes, the number of
/// safe points seen and the final state hash.
#[derive(Default)]
struct Ctl {
    stop_at: u64,
    save_every: u64,
    seen: u64,
    saves: u64,
    bytes: Option<Vec<u8>>,
    hash: Option<u64>,
}

impl Checkpointer for Ctl {
    fn request(&mut self) -> CheckpointRequest {
        self.seen += 1;
        if self.stop_at > 0 && self.seen == self.stop_at {
            CheckpointRequest::SaveAndStop
        } else if self.save_every > 0 && self.seen.is_multiple_of(self.save_every) {
            CheckpointRequest::Save
        } else {
            CheckpointRequest::None
        }
    }
    fn save(&mut self, ck: &Checkpoint<'_>) -> Result<(), String> {
        self.saves += 1;
        self.bytes = Some(checkpoint::encode(ck).map_err(|e| e.to_string())?);
        Ok(())
    }
    fn finished(&mut self, h: u64) {
        self.hash = Some(h);
    }
}

fn assert_same(a: &RunRecord, b: &RunRecord, what: &str) {
    for ((name, x), (_, y)) in summary_bits(&a.summary)
        .iter()
        .zip(summary_bits(&b.summary))
    {
        assert_eq!(*x, y, "{what}: summary field `{name}` differs");
    }
    assert_eq!(comparable(&a.summary), comparable(&b.summary), "{what}");
    assert_eq!(
        a.series.rows.len(),
        b.series.rows.len(),
        "{what}: series rows"
    );
    for (k, (ra, rb)) in a.series.rows.iter().zip(&b.series.rows).enumerate() {
        let (ba, bb): (Vec<u64>, Vec<u64>) = (
            ra.iter().map(|v| v.to_bits()).collect(),
            rb.iter().map(|v| v.to_bits()).collect(),
        );
        assert_eq!(ba, bb, "{what}: series row {k}");
    }
    assert_eq!(a.cracks, b.cracks, "{what}: cracks");
    assert_eq!(a.frames, b.frames, "{what}: frames");
    assert_eq!(a.physics, b.physics, "{what}: physics records");
    assert_eq!(a.schedule, b.schedule, "{what}: schedule");
}

struct Case {
    /// Safe points of the uninterrupted run.
    safe_points: u64,
    /// Bytes of the mid-run checkpoint.
    size: usize,
}

/// Where to stop: at a fraction of the safe points, or at the n-th.
#[derive(Clone, Copy)]
enum Stop {
    Fraction(f64),
    At(u64),
}

/// The uninterrupted run, a run stopped at `stop` and resumed from the bytes, and a run
/// checkpointed without stopping, at `threads`; all compared. `phase` names the phase the
/// checkpoint must fall in.
fn check_resume(s: &Scenario, p: &Packing, threads: usize, stop: Stop, phase: &str) -> Case {
    with_threads(threads, || {
        let mut full = Ctl::default();
        let a = run_checkpointed(s, p, &mut Silent, &mut full).expect("uninterrupted run");
        let stop_at = match stop {
            Stop::Fraction(f) => ((full.seen as f64 * f) as u64).max(2),
            Stop::At(n) => n,
        };

        let mut first = Ctl {
            stop_at,
            ..Ctl::default()
        };
        let e = run_checkpointed(s, p, &mut Silent, &mut first).unwrap_err();
        assert!(
            matches!(e, hotfrac_coupler::CouplerError::Interrupted { .. }),
            "{e}"
        );
        assert!(first.hash.is_none(), "a stopped run does not finish");
        let bytes = first.bytes.expect("a checkpoint");
        let restored: Restored =
            checkpoint::decode(&bytes, Path::new("checkpoint.bin")).expect("decode");
        // Mid-phase: the checkpoint is inside a phase, not at its start.
        assert!(
            restored.position.tick > 0,
            "checkpoint at the start of phase {}",
            restored.position.phase
        );
        let line = restored
            .schedule
            .iter()
            .find(|l| l.starts_with(&format!("phase {}:", restored.position.phase + 1)))
            .expect("the phase's line");
        assert!(
            line.contains(phase),
            "checkpoint in `{line}`, not in phase `{phase}`"
        );
        let mut second = Ctl::default();
        let b = resume(restored, &mut Silent, &mut second).expect("resumed run");
        assert_same(&a, &b, &format!("{} resumed at {threads} threads", s.name));
        assert_eq!(full.hash, second.hash, "{}: final state hash", s.name);
        assert!(full.hash.is_some());
        assert_eq!(
            first.seen + second.seen,
            full.seen,
            "the resumed run continues at the safe point it stopped at"
        );

        // Checkpoints taken along the way do not perturb the run.
        let mut along = Ctl {
            save_every: (full.seen / 3).max(1),
            ..Ctl::default()
        };
        let c = run_checkpointed(s, p, &mut Silent, &mut along).expect("checkpointed run");
        assert!(along.saves >= 2);
        assert_same(&a, &c, &format!("{} with checkpoints", s.name));
        assert_eq!(full.hash, along.hash);
        Case {
            safe_points: full.seen,
            size: bytes.len(),
        }
    })
}

/// A 32 × 64 mm UCS specimen (about 1200 discs: several chunks of the parallel loops).
fn ucs() -> Scenario {
    let mut s = quick_ucs(1500);
    s.specimen.width_m = 32e-3;
    s.specimen.height_m = 64e-3;
    s
}

#[test]
fn a_resumed_ucs_equals_the_uninterrupted_run_at_one_and_two_threads() {
    let s = ucs();
    let p = pack(&s).unwrap();
    assert!(p.len() > hotfrac_mechanics::world::CHUNK);
    for t in [1, 2] {
        let c = check_resume(&s, &p, t, Stop::Fraction(0.6), "load ");
        println!(
            "ucs: {} discs, {} safe points, checkpoint {} bytes",
            p.len(),
            c.safe_points,
            c.size
        );
    }
}

#[test]
fn a_resumed_furnace_treatment_equals_the_uninterrupted_run_at_one_and_two_threads() {
    let s = small_treated(800);
    let p = pack(&s).unwrap();
    // In the furnace's heating phase (its 2nd increment of 3), and in the loading phase.
    for (t, stop, phase) in [
        (1, Stop::At(2), "heat "),
        (2, Stop::At(2), "heat "),
        (1, Stop::Fraction(0.8), "load "),
        (2, Stop::Fraction(0.8), "load "),
    ] {
        let c = check_resume(&s, &p, t, stop, phase);
        println!(
            "heat_treated_ucs small: {} discs, {} safe points, checkpoint {} bytes",
            p.len(),
            c.safe_points,
            c.size
        );
    }
}

#[test]
fn a_resumed_injection_equals_the_uninterrupted_run_at_one_and_two_threads() {
    let s = small_injection();
    let p = pack(&s).unwrap();
    // In the consolidation and in the injection.
    for (t, stop, phase) in [
        (1, Stop::Fraction(0.9), "inject "),
        (2, Stop::Fraction(0.9), "inject "),
        (2, Stop::At(100), "consolidate "),
    ] {
        let c = check_resume(&s, &p, t, stop, phase);
        println!(
            "injection small: {} discs, {} safe points, checkpoint {} bytes",
            p.len(),
            c.safe_points,
            c.size
        );
    }
}

#[test]
fn a_checkpoint_taken_at_one_thread_resumes_at_two() {
    let s = quick_ucs(800);
    let p = pack(&s).unwrap();
    let (a, h) = with_threads(1, || {
        let mut c = Ctl::default();
        let a = run_checkpointed(&s, &p, &mut Silent, &mut c).unwrap();
        (a, c.hash)
    });
    let bytes = with_threads(1, || {
        let mut c = Ctl {
            stop_at: 900,
            ..Ctl::default()
        };
        run_checkpointed(&s, &p, &mut Silent, &mut c).unwrap_err();
        c.bytes.unwrap()
    });
    let (b, h2) = with_threads(2, || {
        let r: Restored = checkpoint::decode(&bytes, Path::new("c")).unwrap();
        let mut c = Ctl::default();
        let b = resume(r, &mut Silent, &mut c).unwrap();
        (b, c.hash)
    });
    assert_same(&a, &b, "1 → 2 threads");
    assert_eq!(h, h2);
}

#[test]
fn a_checkpoint_of_another_format_version_is_refused() {
    let s = quick_ucs(100);
    let p = pack(&s).unwrap();
    let mut c = Ctl {
        stop_at: 50,
        ..Ctl::default()
    };
    // The coupler's checkpoint encoded under the next version number.
    struct Next(Ctl);
    impl Checkpointer for Next {
        fn request(&mut self) -> CheckpointRequest {
            self.0.request()
        }
        fn save(&mut self, ck: &Checkpoint<'_>) -> Result<(), String> {
            self.0.bytes = Some(
                checkpoint::encode_version(ck, checkpoint::FORMAT_VERSION + 1)
                    .map_err(|e| e.to_string())?,
            );
            Ok(())
        }
    }
    let mut next = Next(std::mem::take(&mut c));
    next.0.stop_at = 50;
    run_checkpointed(&s, &p, &mut Silent, &mut next).unwrap_err();
    let bytes = next.0.bytes.unwrap();
    let e = match checkpoint::decode::<Restored>(&bytes, Path::new("runs/x/checkpoint.bin")) {
        Ok(_) => panic!("a checkpoint of another version was read"),
        Err(e) => e.to_string(),
    };
    assert!(
        e.contains("runs/x/checkpoint.bin")
            && e.contains(&format!(
                "format version {}, but this hotfrac reads version {} only",
                checkpoint::FORMAT_VERSION + 1,
                checkpoint::FORMAT_VERSION
            )),
        "{e}"
    );
}

/// Writes `DIR/checkpoint.bin` and stops at its `stop_at`-th safe point (0: never).
struct DirStop {
    dir: std::path::PathBuf,
    stop_at: u64,
    seen: u64,
}

impl Checkpointer for DirStop {
    fn request(&mut self) -> CheckpointRequest {
        self.seen += 1;
        if self.stop_at > 0 && self.seen == self.stop_at {
            CheckpointRequest::SaveAndStop
        } else {
            CheckpointRequest::None
        }
    }
    fn save(&mut self, ck: &Checkpoint<'_>) -> Result<(), String> {
        checkpoint::write(&self.dir, ck)
            .map(|_| ())
            .map_err(|e| e.to_string())
    }
}

/// A resumed run streams its outputs like a fresh one (issue 11): `resume_dir` rewrites
/// `series.csv` and `run.mcap` from the checkpoint's record and then grows them as it goes, so
/// a resumed run stopped again holds every row up to its own stop (the old resume wrote them
/// only at its end); resumed to the end, the files hold the uninterrupted run's record.
#[test]
fn a_resumed_run_streams_its_outputs() {
    let root = std::env::temp_dir().join(format!("hotfrac-resume-stream-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&root);
    let s = quick_ucs(1500);
    let base = Path::new(".");
    let options = hotfrac_cli::RunOptions::default();
    with_threads(1, || {
        let full_dir = root.join("full");
        let mut count = DirStop {
            dir: full_dir.clone(),
            stop_at: 0,
            seen: 0,
        };
        let a = hotfrac_cli::run_scenario_with(&s, base, &full_dir, &options, &mut count)
            .expect("uninterrupted run");
        let n = count.seen;
        assert!(n >= 6, "{n} safe points");

        let dir = root.join("stopped");
        let mut first = DirStop {
            dir: dir.clone(),
            stop_at: n / 3,
            seen: 0,
        };
        hotfrac_cli::run_scenario_with(&s, base, &dir, &options, &mut first)
            .expect_err("stopped at its checkpoint");
        let rows_first = hotfrac_io::read_series_csv(&dir.join("series.csv"))
            .unwrap()
            .rows
            .len();
        // The stopped run flushed what it streamed: every row up to its stop.
        assert!(rows_first > 0);

        let mut second = DirStop {
            dir: dir.clone(),
            stop_at: n / 3,
            seen: 0,
        };
        hotfrac_cli::checkpoint::resume_dir(&dir, false, &mut second)
            .expect_err("stopped again at its checkpoint");
        assert!(!dir.join("summary.json").exists());
        let csv = hotfrac_io::read_series_csv(&dir.join("series.csv")).unwrap();
        assert!(
            csv.rows.len() > rows_first,
            "the resumed run streamed no row: {} rows, {rows_first} before it",
            csv.rows.len()
        );
        let (partial, complete) = hotfrac_io::read_partial_run_mcap(&dir.join("run.mcap")).unwrap();
        assert!(!complete);
        // No row twice, none missing: the files hold the uninterrupted run's first rows.
        assert_eq!(csv.rows[..], a.series.rows[..csv.rows.len()]);
        assert_eq!(
            partial.series.rows[..],
            a.series.rows[..partial.series.rows.len()]
        );
        assert_eq!(partial.series.rows.len(), csv.rows.len());

        let mut last = DirStop {
            dir: dir.clone(),
            stop_at: 0,
            seen: 0,
        };
        let b = hotfrac_cli::checkpoint::resume_dir(&dir, false, &mut last).expect("resumed");
        assert_eq!(first.seen + second.seen + last.seen, n);
        // Equal but for wall-clock times and the CLI's own stages (`packing` runs once, in
        // the first session; `outputs` counts the records each session wrote).
        let core = |s: &hotfrac_core::record::Summary| {
            let mut c = comparable(s);
            c.stages
                .retain(|st| st.stage != "packing" && st.stage != "outputs");
            c
        };
        assert_eq!(core(&a.summary), core(&b.summary));
        assert!(b.summary.stages.iter().any(|st| st.stage == "outputs"));
        assert!(!checkpoint::path_in(&dir).exists());
        let rec = hotfrac_io::read_run_mcap(&dir.join("run.mcap")).unwrap();
        let full = hotfrac_io::read_run_mcap(&full_dir.join("run.mcap")).unwrap();
        assert_eq!(rec.series, full.series);
        assert_eq!(rec.frames, full.frames);
        assert_eq!(rec.cracks, full.cracks);
        assert_eq!(
            std::fs::read(dir.join("series.csv")).unwrap(),
            std::fs::read(full_dir.join("series.csv")).unwrap()
        );
    });
    let _ = std::fs::remove_dir_all(&root);
}
