//! What a long run reports while it goes (progress bars): [`Progress`] and its [`Observer`].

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

/// Receives progress reports (from a worker thread of the rayon pool).
pub trait Observer: Send {
    /// Called at every measurement.
    fn progress(&mut self, _p: &Progress) {}
}

/// An observer that ignores everything.
pub struct Silent;
impl Observer for Silent {}
