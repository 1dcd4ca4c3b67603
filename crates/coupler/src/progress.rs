//! What a long run reports while it goes: [`Progress`] (for progress bars) and, through the
//! same [`Observer`], every record as it is made (a row of a series, a particle frame, a cell
//! frame), so that outputs can be streamed while the run goes (`hotfrac-io`'s
//! `StreamWriter`). The coupler knows no file format: it only calls these.

use hotfrac_core::record::{CellFrame, CrackRow, ParticleFrame, RecordPart, ScalarSeries};
use hotfrac_core::Real;

/// What a long run reports while it goes (for progress bars).
#[derive(Clone, Debug, Default)]
pub struct Progress {
    /// Phase name.
    pub phase: &'static str,
    /// Mechanical steps so far.
    pub step: u64,
    /// Upper bound of steps (the stop condition's max_steps).
    pub max_steps: u64,
    /// Simulated time, s.
    pub time_s: Real,
    /// Current axial stress, MPa (compression positive; tension negative).
    pub stress_mpa: Real,
    /// Peak of the loading measure so far, MPa.
    pub peak_mpa: Real,
    /// Axial strain (wall based).
    pub strain: Real,
    /// Cracks so far.
    pub cracks: usize,
    /// Furnace temperature during a thermal treatment, °C (`time_s` is then the real
    /// thermal-clock time).
    pub furnace_c: Option<Real>,
}

/// Receives progress reports and records as they are made (from a worker thread of the rayon
/// pool). Every method has a no-op default.
///
/// The record callbacks see each record once, in the order the run makes it, and only records
/// that end up in the finished `RunRecord` (which may hold more: the end-of-run frames and the
/// peak frame of a lab test, the cracks with their final widths, the summary). A frame of the
/// finished record has a distinct step; a streamed one whose step it already holds is that
/// frame.
pub trait Observer: Send {
    /// Called at every measurement.
    fn progress(&mut self, _p: &Progress) {}
    /// A row was appended to a series of `part`: `series` as it is now, the new row its last.
    fn row(&mut self, _part: RecordPart<'_>, _series: &ScalarSeries) {}
    /// A particle frame of `part` was recorded.
    fn frame(&mut self, _part: RecordPart<'_>, _frame: &ParticleFrame) {}
    /// A cell frame (domain polygons) of the physics record `part` was recorded.
    fn cells(&mut self, _part: RecordPart<'_>, _cells: &CellFrame) {}
    /// The cracks so far with their widths now, at each particle snapshot of the run (the
    /// finished record's list has the widths at the end).
    fn cracks(&mut self, _cracks: &[CrackRow]) {}
}

/// An observer that ignores everything.
pub struct Silent;
impl Observer for Silent {}
