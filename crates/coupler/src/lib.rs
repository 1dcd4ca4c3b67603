//! # hotfrac-coupler
//!
//! The only crate that sees several physics crates. It turns a [`Scenario`] into a
//! [`Schedule`] of sub-steps (data: stage, clock, cadence; MODEL §7), builds the specimen,
//! runs the scene and fills a [`RunRecord`](hotfrac_core::record::RunRecord). It reads and
//! writes no file: packings from files and every output format live in `hotfrac-io`.
//!
//! ```
//! use hotfrac_coupler::{pack, run_lab, Silent};
//! use hotfrac_scenario::*;
//! // A tiny uniaxial test on a hexagonal lattice, stopped early.
//! let mut s = Scenario::default();
//! s.specimen.width_m = 4e-3;
//! s.specimen.height_m = 8e-3;
//! s.specimen.packing = PackingSource::Hexagonal(HexagonalPacking { radius_m: 5e-4 });
//! s.test = LabTest::UniaxialCompression(Loading { velocity_m_s: 0.5, settle_steps: 100 });
//! s.stop.max_steps = 400;
//! s.record.every_steps = 50;
//! let packing = pack(&s).unwrap();
//! let rec = run_lab(&s, &packing, &mut Silent).unwrap();
//! assert!(rec.summary.peak_stress_mpa.unwrap() > 0.0);
//! assert!(rec.schedule.iter().any(|l| l.contains("mechanics")));
//! ```

pub mod conduction;
pub mod lab;
pub mod schedule;
pub mod specimen;
pub mod thermo;
pub mod treatment;

pub use hotfrac_scenario::Scenario;
pub use lab::{run_lab, Observer, Progress, Silent};
pub use schedule::{Clock, Schedule, Stage, StageEntry};
pub use specimen::{pack, world_from_packing};

/// Errors of setting up or running a scene.
#[derive(Debug, thiserror::Error)]
pub enum CouplerError {
    /// The scene cannot be set up as given.
    #[error("scene set-up: {0}")]
    Setup(String),
    /// Packing failed.
    #[error("packing: {0}")]
    Packing(#[from] hotfrac_packing::PackingError),
    /// The mechanics failed (bad parameter or blow-up).
    #[error("mechanics: {0}")]
    Mechanics(#[from] hotfrac_mechanics::MechanicsError),
    /// The heat transfer failed (bad parameter, step above the stable one, blow-up).
    #[error("heat: {0}")]
    Heat(#[from] hotfrac_heat::HeatError),
}
