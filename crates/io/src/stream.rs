//! Outputs written while the run goes ([`StreamWriter`]): `series.csv` and every physics
//! series `<name>.csv` gain their rows, and `run.mcap` its messages ([`McapStream`]), as they
//! are recorded; the figures, the ParaView files and, last and atomically, `summary.json` (its
//! presence marks a complete run) are written by [`StreamWriter::finish`] from the finished
//! record.
//!
//! Writes go to in-memory buffers that are written out every
//! [`StreamOptions::flush_every`] (whole CSV lines; the MCAP chunk is closed), so the
//! cost per record is a copy and the file system sees a few writes per second; a process
//! killed at any time leaves `series.csv` and `run.mcap` readable up to the last flush
//! ([`crate::read_partial_run_mcap`], `hotfrac inspect`).
//!
//! A directory that holds the outputs of an earlier run is refused
//! ([`StreamOptions::overwrite`] removes them first), so the outputs of two runs never mix.
//! Other files (a sweep point's `scenario.ron`) are left alone.

use crate::csv::{check_columns, format_row};
use crate::error::IoError;
use crate::mcap::McapStream;
use crate::outputs::{write_run_files, OutputOptions};
use hotfrac_core::record::{
    CellFrame, CrackRow, ParticleFrame, RecordPart, RunRecord, ScalarSeries, Summary,
};
use std::collections::BTreeMap;
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// How a [`StreamWriter`] writes.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct StreamOptions {
    /// The optional outputs written at the end (ParaView files). Default none.
    pub outputs: OutputOptions,
    /// Remove the outputs of an earlier run in the directory first instead of refusing.
    /// Default false.
    pub overwrite: bool,
    /// Wall-clock time between two flushes of the buffered rows and messages to the files.
    /// Default 1 s.
    pub flush_every: Duration,
    /// Least wall-clock time between two streamed crack lists (`/cracks` messages): each holds
    /// every crack so far, so on the UCS run one per snapshot made `run.mcap` 31 % larger.
    /// Default 30 s; the finished record's list is always written.
    pub cracks_every: Duration,
}

impl Default for StreamOptions {
    fn default() -> Self {
        Self {
            outputs: OutputOptions::default(),
            overwrite: false,
            flush_every: Duration::from_secs(1),
            cracks_every: Duration::from_secs(30),
        }
    }
}

/// Whether `name` (a file or directory in a run directory) is an output of a run.
pub fn is_run_output(name: &str) -> bool {
    matches!(
        name,
        "summary.json" | "series.csv" | "run.mcap" | "run.pvd" | "thermal.pvd" | "vtk"
    ) || name.ends_with(".png")
        || name.ends_with(".csv")
        || (name.starts_with('.') && name.contains(".tmp"))
}

/// The outputs of an earlier run in `dir` (sorted names; none when `dir` does not exist).
pub fn earlier_outputs(dir: &Path) -> Result<Vec<String>, IoError> {
    let entries = match std::fs::read_dir(dir) {
        Ok(e) => e,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(Vec::new()),
        Err(e) => return Err(IoError::os(dir, "read directory", e)),
    };
    let mut names = Vec::new();
    for e in entries {
        let e = e.map_err(|e| IoError::os(dir, "read directory", e))?;
        let name = e.file_name().to_string_lossy().into_owned();
        if is_run_output(&name) {
            names.push(name);
        }
    }
    names.sort();
    Ok(names)
}

/// One CSV file written row by row: the header first, whole lines at each flush.
struct CsvStream {
    path: PathBuf,
    file: File,
    buffer: String,
    columns: usize,
    rows: usize,
}

impl CsvStream {
    fn create(path: PathBuf, series: &ScalarSeries) -> Result<Self, IoError> {
        check_columns(&path, series)?;
        let file = File::create(&path).map_err(|e| IoError::os(&path, "create", e))?;
        let mut buffer = series.columns.join(",");
        buffer.push('\n');
        Ok(Self {
            path,
            file,
            buffer,
            columns: series.columns.len(),
            rows: 0,
        })
    }

    /// Append the rows of `series` not yet written.
    fn rows(&mut self, series: &ScalarSeries) -> Result<(), IoError> {
        for (k, row) in series.rows.iter().enumerate().skip(self.rows) {
            if row.len() != self.columns || series.columns.len() != self.columns {
                return Err(IoError::format(
                    &self.path,
                    format!(
                        "row {k} has {} values but there are {} columns",
                        row.len(),
                        self.columns
                    ),
                ));
            }
            format_row(&mut self.buffer, row);
        }
        self.rows = self.rows.max(series.rows.len());
        Ok(())
    }

    fn flush(&mut self) -> Result<(), IoError> {
        if !self.buffer.is_empty() {
            self.file
                .write_all(self.buffer.as_bytes())
                .map_err(|e| IoError::os(&self.path, "write", e))?;
            self.buffer.clear();
        }
        Ok(())
    }
}

/// The outputs of one run, written as the run goes (see the module documentation).
///
/// ```
/// use hotfrac_core::record::{RecordPart, RunRecord, ScalarSeries};
/// use hotfrac_io::stream::{StreamOptions, StreamWriter};
///
/// let dir = std::env::temp_dir().join(format!("hotfrac-stream-doc-{}", std::process::id()));
/// # let _ = std::fs::remove_dir_all(&dir);
/// let start = RunRecord { scenario: "doc".into(), ..Default::default() };
/// let mut w = StreamWriter::start(&dir, &start, &StreamOptions::default())?;
/// let mut run = start.clone();
/// run.series = ScalarSeries::new(&[("time_s", "s"), ("stress_mpa", "MPa")]);
/// for k in 0..3 {
///     run.series.push(vec![k as f64 * 1e-6, 2.0 * k as f64]);
///     w.row(RecordPart::Run, &run.series)?; // series.csv and run.mcap grow
/// }
/// w.finish(&run)?; // figures, then summary.json
/// assert_eq!(hotfrac_io::read_run_mcap(&dir.join("run.mcap"))?, run);
/// # std::fs::remove_dir_all(&dir)?;
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub struct StreamWriter {
    dir: PathBuf,
    options: StreamOptions,
    series: Option<CsvStream>,
    physics: BTreeMap<String, CsvStream>,
    mcap: McapStream<BufWriter<File>>,
    last_flush: Instant,
    /// When the last crack list was written, and how many cracks it held.
    last_cracks: Option<(Instant, usize)>,
}

impl StreamWriter {
    /// Start the outputs of a run in `dir` (created if needed) with everything `run` holds so
    /// far (possibly nothing but the scenario's name, schedule and specimen box; a checkpointed
    /// partial record when a run resumes), then continue with the record callbacks.
    ///
    /// Refuses a directory that holds outputs of an earlier run unless
    /// [`StreamOptions::overwrite`], which removes them first.
    pub fn start(dir: &Path, run: &RunRecord, options: &StreamOptions) -> Result<Self, IoError> {
        std::fs::create_dir_all(dir).map_err(|e| IoError::os(dir, "create directory", e))?;
        let earlier = earlier_outputs(dir)?;
        if !earlier.is_empty() {
            if !options.overwrite {
                return Err(IoError::format(
                    dir,
                    format!(
                        "the directory holds the outputs of an earlier run ({}); choose \
                         another --out, or pass --overwrite to remove them first",
                        earlier.join(", ")
                    ),
                ));
            }
            for name in &earlier {
                let p = dir.join(name);
                let r = if p.is_dir() {
                    std::fs::remove_dir_all(&p)
                } else {
                    std::fs::remove_file(&p)
                };
                r.map_err(|e| IoError::os(&p, "remove earlier output", e))?;
            }
        }
        let path = dir.join("run.mcap");
        let file = File::create(&path).map_err(|e| IoError::os(&path, "create", e))?;
        let mcap = McapStream::new(&path, BufWriter::new(file), run)?;
        let mut w = Self {
            dir: dir.to_path_buf(),
            options: options.clone(),
            series: None,
            physics: BTreeMap::new(),
            mcap,
            last_flush: Instant::now(),
            last_cracks: None,
        };
        if !run.series.columns.is_empty() {
            w.csv_rows(RecordPart::Run, &run.series)?;
        }
        for p in &run.physics {
            if !p.series.columns.is_empty() {
                let part = RecordPart::Physics {
                    name: &p.name,
                    clock: p.clock,
                };
                w.csv_rows(part, &p.series)?;
            }
        }
        w.flush()?;
        Ok(w)
    }

    /// The CSV file of `part`'s series gets the rows of `series` it does not have.
    fn csv_rows(&mut self, part: RecordPart<'_>, series: &ScalarSeries) -> Result<(), IoError> {
        let csv = match part {
            RecordPart::Run => match &mut self.series {
                Some(c) => c,
                None => self
                    .series
                    .insert(CsvStream::create(self.dir.join("series.csv"), series)?),
            },
            RecordPart::Physics { name, .. } => {
                if !self.physics.contains_key(name) {
                    let path = self.dir.join(format!("{name}.csv"));
                    let c = CsvStream::create(path, series)?;
                    self.physics.insert(name.to_string(), c);
                }
                self.physics.get_mut(name).expect("inserted above")
            }
        };
        csv.rows(series)
    }

    /// Flush when [`StreamOptions::flush_every`] has passed since the last flush.
    fn maybe_flush(&mut self) -> Result<(), IoError> {
        if self.last_flush.elapsed() >= self.options.flush_every {
            self.flush()?;
        }
        Ok(())
    }

    /// Write every buffered row and message to the files (the MCAP chunk is closed).
    pub fn flush(&mut self) -> Result<(), IoError> {
        if let Some(c) = &mut self.series {
            c.flush()?;
        }
        for c in self.physics.values_mut() {
            c.flush()?;
        }
        self.mcap.flush()?;
        self.last_flush = Instant::now();
        Ok(())
    }

    /// A row was appended to `series` of `part` (its last row is new).
    pub fn row(&mut self, part: RecordPart<'_>, series: &ScalarSeries) -> Result<(), IoError> {
        self.csv_rows(part, series)?;
        self.mcap.row(part, series)?;
        self.maybe_flush()
    }

    /// The specimen box of a run whose outputs were started before its packing was made
    /// (`run.mcap` gets it in a [`crate::mcap::SPECIMEN_METADATA_NAME`] record; flushed).
    pub fn specimen(&mut self, specimen_box: [f64; 4]) -> Result<(), IoError> {
        self.mcap.specimen(specimen_box)?;
        self.flush()
    }

    /// A particle frame of `part`.
    pub fn frame(&mut self, part: RecordPart<'_>, frame: &ParticleFrame) -> Result<(), IoError> {
        self.mcap.frame(part, frame)?;
        self.maybe_flush()
    }

    /// A cell frame of the physics record `part`.
    pub fn cells(&mut self, part: RecordPart<'_>, cells: &CellFrame) -> Result<(), IoError> {
        self.mcap.cells(part, cells)?;
        self.maybe_flush()
    }

    /// The cracks so far (widths now): written when the list grew and
    /// [`StreamOptions::cracks_every`] passed since the last one.
    pub fn cracks(&mut self, cracks: &[CrackRow]) -> Result<(), IoError> {
        let due = self
            .last_cracks
            .is_none_or(|(t, n)| cracks.len() != n && t.elapsed() >= self.options.cracks_every);
        if due {
            self.mcap.cracks(cracks)?;
            self.last_cracks = Some((Instant::now(), cracks.len()));
        }
        self.maybe_flush()
    }

    /// The run finished with `run`: the rows and messages it holds beyond what was streamed,
    /// the figures and ParaView files, the closed `run.mcap`, and last `summary.json`.
    pub fn finish(self, run: &RunRecord) -> Result<(), IoError> {
        self.finish_outputs(run)?.write_summary(&run.summary)
    }

    /// [`StreamWriter::finish`] but `summary.json`: the caller writes it with
    /// [`Finished::write_summary`] (e.g. with the time the outputs took in its stages).
    pub fn finish_outputs(mut self, run: &RunRecord) -> Result<Finished, IoError> {
        // Like the end-of-run writer, a run without a series still has a `series.csv`.
        self.csv_rows(RecordPart::Run, &run.series)?;
        for p in run.physics.iter().filter(|p| !p.series.columns.is_empty()) {
            let part = RecordPart::Physics {
                name: &p.name,
                clock: p.clock,
            };
            self.csv_rows(part, &p.series)?;
        }
        if let Some(c) = &mut self.series {
            c.flush()?;
        }
        for c in self.physics.values_mut() {
            c.flush()?;
        }
        let mcap_path = self.dir.join("run.mcap");
        let file = self
            .mcap
            .finish(run)?
            .into_inner()
            .map_err(|e| IoError::os(&mcap_path, "write", e.into_error()))?;
        file.sync_all()
            .map_err(|e| IoError::os(&mcap_path, "flush", e))?;
        for c in self.series.iter().chain(self.physics.values()) {
            c.file
                .sync_all()
                .map_err(|e| IoError::os(&c.path, "flush", e))?;
        }
        write_run_files(&self.dir, run, &self.options.outputs)?;
        Ok(Finished { dir: self.dir })
    }
}

/// Every output of a run but `summary.json` is written ([`StreamWriter::finish_outputs`]).
#[must_use = "the run is complete only once its summary.json is written"]
pub struct Finished {
    dir: PathBuf,
}

impl Finished {
    /// Write `summary.json` (atomically, last: it marks a complete run).
    pub fn write_summary(self, summary: &Summary) -> Result<(), IoError> {
        crate::write_summary(&self.dir.join("summary.json"), summary)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_support::{
        sample_heated_record, sample_injection_record, sample_record, test_dir,
    };
    use crate::{read_partial_run_mcap, read_run_mcap, read_series_csv, write_run_dir_with};
    use hotfrac_core::record::PhysicsRecord;

    /// What a run knows before its first record: names, schedule, box.
    fn empty_start(run: &RunRecord) -> RunRecord {
        RunRecord {
            scenario: run.scenario.clone(),
            schedule: run.schedule.clone(),
            specimen_box: run.specimen_box,
            ..RunRecord::default()
        }
    }

    /// Stream `run` as the coupler would: each physics record's rows and frames, then the
    /// run's rows and frames in time order, leaving out the last `keep_rows` rows and the
    /// second frame (a lab test's peak frame arrives only with the finished record), and the
    /// cracks at each frame. Returns the number of rows and frames streamed.
    fn replay(w: &mut StreamWriter, run: &RunRecord, keep_rows: usize) -> (usize, usize) {
        for p in &run.physics {
            let part = RecordPart::Physics {
                name: &p.name,
                clock: p.clock,
            };
            let mut s = ScalarSeries {
                rows: Vec::new(),
                ..p.series.clone()
            };
            for row in &p.series.rows {
                s.rows.push(row.clone());
                w.row(part, &s).unwrap();
            }
            for f in &p.frames {
                w.frame(part, f).unwrap();
            }
            for c in &p.cells {
                w.cells(part, c).unwrap();
            }
        }
        let n = run.series.rows.len().saturating_sub(keep_rows);
        let mut s = ScalarSeries {
            rows: Vec::new(),
            ..run.series.clone()
        };
        let (mut frames, mut next) = (0, 0);
        for row in &run.series.rows[..n] {
            s.rows.push(row.clone());
            w.row(RecordPart::Run, &s).unwrap();
            while next < run.frames.len() && run.frames[next].time_s <= row[0] {
                if next != 1 {
                    w.frame(RecordPart::Run, &run.frames[next]).unwrap();
                    w.cracks(&run.cracks[..next.min(run.cracks.len())]).unwrap();
                    frames += 1;
                }
                next += 1;
            }
        }
        (n, frames)
    }

    /// The bytes of every file in `dir` by name.
    fn files(dir: &Path) -> BTreeMap<String, Vec<u8>> {
        std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap())
            .filter(|e| e.path().is_file())
            .map(|e| {
                (
                    e.file_name().to_string_lossy().into_owned(),
                    std::fs::read(e.path()).unwrap(),
                )
            })
            .collect()
    }

    #[test]
    fn streamed_outputs_equal_the_end_of_run_writer() {
        let options = OutputOptions { vtk: true };
        for (name, run) in [
            ("lab", sample_record()),
            ("heated", sample_heated_record()),
            ("injection", sample_injection_record()),
        ] {
            let batch = test_dir(&format!("stream_eq_batch_{name}"));
            write_run_dir_with(&batch, &run, &options).unwrap();
            let dir = test_dir(&format!("stream_eq_stream_{name}"));
            let stream_options = StreamOptions {
                outputs: options.clone(),
                flush_every: Duration::ZERO,
                cracks_every: Duration::ZERO,
                ..StreamOptions::default()
            };
            let mut w = StreamWriter::start(&dir, &empty_start(&run), &stream_options).unwrap();
            let (rows, frames) = replay(&mut w, &run, 2);
            assert!(
                rows > 0 && frames > 0,
                "{name}: {rows} rows, {frames} frames"
            );
            w.finish(&run).unwrap();
            let (a, b) = (files(&batch), files(&dir));
            assert_eq!(
                a.keys().collect::<Vec<_>>(),
                b.keys().collect::<Vec<_>>(),
                "{name}"
            );
            for (file, bytes) in &a {
                if file != "run.mcap" {
                    assert!(bytes == &b[file], "{name}: {file} differs");
                }
            }
            let streamed = read_run_mcap(&dir.join("run.mcap")).unwrap();
            assert_eq!(streamed, read_run_mcap(&batch.join("run.mcap")).unwrap());
            assert_eq!(streamed, run, "{name}");
            assert_eq!(
                read_partial_run_mcap(&dir.join("run.mcap")).unwrap(),
                (run.clone(), true)
            );
        }
    }

    #[test]
    fn a_run_resumed_from_a_partial_record_writes_it_first() {
        let run = sample_heated_record();
        // A checkpointed partial record: half the rows, the first frame.
        let mut partial = run.clone();
        partial.series.rows.truncate(run.series.rows.len() / 2);
        partial.frames.truncate(1);
        partial.cracks.clear();
        let th: &mut PhysicsRecord = partial.thermal_mut().unwrap();
        th.series.rows.truncate(4);
        th.frames.truncate(1);
        let dir = test_dir("stream_resume");
        let mut w = StreamWriter::start(&dir, &partial, &StreamOptions::default()).unwrap();
        w.flush().unwrap();
        let (back, complete) = read_partial_run_mcap(&dir.join("run.mcap")).unwrap();
        assert!(!complete);
        assert_eq!(back.series.rows, partial.series.rows);
        assert_eq!(back.frames, partial.frames);
        assert_eq!(
            back.thermal().unwrap().series,
            partial.thermal().unwrap().series
        );
        let csv = read_series_csv(&dir.join("series.csv")).unwrap();
        assert_eq!(csv.rows, partial.series.rows);
        // Then the run goes on: every later row once.
        let mut s = partial.series.clone();
        for row in &run.series.rows[s.rows.len()..] {
            s.rows.push(row.clone());
            w.row(RecordPart::Run, &s).unwrap();
        }
        w.finish(&run).unwrap();
        assert_eq!(read_run_mcap(&dir.join("run.mcap")).unwrap(), run);
        let batch = test_dir("stream_resume_batch");
        write_run_dir_with(&batch, &run, &OutputOptions::default()).unwrap();
        for f in ["series.csv", "thermal.csv", "summary.json"] {
            assert_eq!(
                std::fs::read(dir.join(f)).unwrap(),
                std::fs::read(batch.join(f)).unwrap(),
                "{f}"
            );
        }
    }

    #[test]
    fn a_killed_stream_reads_back_up_to_its_last_flush() {
        let run = sample_record();
        let dir = test_dir("stream_killed");
        let options = StreamOptions {
            flush_every: Duration::ZERO,
            cracks_every: Duration::ZERO,
            ..StreamOptions::default()
        };
        let mut w = StreamWriter::start(&dir, &empty_start(&run), &options).unwrap();
        let mut s = ScalarSeries {
            rows: Vec::new(),
            ..run.series.clone()
        };
        for row in &run.series.rows[..30] {
            s.rows.push(row.clone());
            w.row(RecordPart::Run, &s).unwrap();
        }
        w.frame(RecordPart::Run, &run.frames[0]).unwrap();
        w.cracks(&run.cracks[..3]).unwrap();
        // The process dies: nothing is finished, dropped or flushed again.
        std::mem::forget(w);
        assert!(!dir.join("summary.json").exists());
        let path = dir.join("run.mcap");
        let (back, complete) = read_partial_run_mcap(&path).unwrap();
        assert!(!complete);
        assert_eq!(back.scenario, run.scenario);
        assert_eq!(back.schedule, run.schedule);
        assert_eq!(back.specimen_box, run.specimen_box);
        assert_eq!(back.series.columns, run.series.columns);
        assert_eq!(back.series.rows, s.rows);
        assert_eq!(back.frames, run.frames[..1]);
        assert_eq!(back.cracks, run.cracks[..3]);
        assert!(
            read_run_mcap(&path).is_err(),
            "an unfinished run is not a run"
        );
        let text = crate::describe_mcap(&path).unwrap();
        for needle in [
            "INCOMPLETE",
            "/scalars",
            "      30 messages",
            "last frame: 48 particles",
            "summary: none (the run did not finish)",
        ] {
            assert!(text.contains(needle), "missing {needle:?} in\n{text}");
        }
        let csv = read_series_csv(&dir.join("series.csv")).unwrap();
        assert_eq!(csv.rows, s.rows);
        // The official reader streams the same messages (the file has no summary section).
        let bytes = std::fs::read(&path).unwrap();
        let n = ::mcap::MessageStream::new_with_options(
            &bytes,
            ::mcap::read::Options::IgnoreEndMagic.into(),
        )
        .unwrap()
        .take_while(Result::is_ok)
        .count();
        // 30 rows, the frame's point cloud and its `_info` message, the cracks.
        assert_eq!(n, 30 + 2 + 1);
        // Cut inside a chunk (each flush closed one): the chunks before it still read.
        std::fs::write(&path, &bytes[..bytes.len() / 3]).unwrap();
        let (cut, complete) = read_partial_run_mcap(&path).unwrap();
        assert!(!complete);
        let k = cut.series.rows.len();
        assert!(k > 0 && k < 30, "{k} rows");
        assert_eq!(cut.series.rows[..], s.rows[..k]);
    }

    #[test]
    fn a_directory_with_an_earlier_run_is_refused_unless_overwrite() {
        let run = sample_record();
        let dir = test_dir("stream_refuse");
        write_run_dir_with(&dir, &run, &OutputOptions::default()).unwrap();
        std::fs::write(dir.join("scenario.ron"), "(name: \"x\")").unwrap();
        let err = StreamWriter::start(&dir, &run, &StreamOptions::default())
            .err()
            .expect("refused")
            .to_string();
        assert!(
            err.contains("earlier run")
                && err.contains("summary.json")
                && err.contains("--overwrite"),
            "{err}"
        );
        // Nothing was touched.
        assert!(dir.join("summary.json").exists());
        let options = StreamOptions {
            overwrite: true,
            ..StreamOptions::default()
        };
        let w = StreamWriter::start(&dir, &empty_start(&run), &options).unwrap();
        assert!(!dir.join("summary.json").exists());
        assert!(!dir.join("cracks.png").exists());
        assert!(dir.join("scenario.ron").exists(), "not an output: kept");
        w.finish(&run).unwrap();
        assert_eq!(read_run_mcap(&dir.join("run.mcap")).unwrap(), run);
        // A directory with only a scenario (a sweep point) is no earlier run.
        let point = test_dir("stream_point");
        std::fs::write(point.join("scenario.ron"), "(name: \"x\")").unwrap();
        assert!(earlier_outputs(&point).unwrap().is_empty());
        StreamWriter::start(&point, &run, &StreamOptions::default()).unwrap();
    }
}
