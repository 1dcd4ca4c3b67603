//! # hotfrac-coupler
//!
//! The only crate that sees several physics crates. It turns a [`Scenario`] into a
//! [`Schedule`] (data: phases with their boundary conditions and `until` rules, each with the
//! stages that run at every tick of its clock; MODEL §7), builds the specimen, and runs the
//! schedule with one executor ([`run_schedule`]): each stage is a value implementing
//! [`CouplingStage`]; what is not in the schedule does not run. The run fills a
//! [`RunRecord`](hotfrac_core::record::RunRecord). It reads and writes no file: packings from
//! files and every output format live in `hotfrac-io`.
//!
//! Modules, leaves first: `progress`, `measure`, `thermo` (Eq. 8–12), `thermal` (the heat
//! state), `fluid_heat` (the fluid's heat beside the hydraulics, Eq. 25–27), `lab`, `treatment`, `conduction` (each scene kind's measurements and stage bodies,
//! none importing another), `schedule` (the data), `scene` (the shared state, boundaries and
//! until rules, the coupling contract), `stage` (the trait and its values), `finite` (the checks
//! of non-finite values after each stage), `executor` (the loop, its safe points and
//! checkpoints), `run` (scenario → scene → record, and resuming from a checkpoint).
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
//! // A lab test runs mechanics alone: no heat stage ran.
//! assert!(rec.summary.stages.iter().all(|c| c.stage != "heat"));
//! ```

pub mod conduction;
mod error;
pub mod executor;
mod finite;
pub mod fluid;
pub mod fluid_heat;
pub mod injection;
pub mod lab;
pub mod measure;
pub mod progress;
pub mod run;
pub mod scene;
pub mod schedule;
pub mod specimen;
pub mod stage;
pub mod thermal;
pub mod thermo;
pub mod treatment;

pub use error::CouplerError;
pub use executor::Checkpoint;
pub use executor::{
    run_schedule, run_schedule_from, CheckpointRequest, Checkpointer, ExecPosition, NoCheckpoints,
    Restored, StageCounters,
};
pub use hotfrac_scenario::Scenario;
pub use progress::{Observer, Progress, Silent};
pub use run::{
    record_so_far, resume, run_checkpointed, run_lab, run_with_schedule, run_with_stages,
    state_hash,
};
pub use schedule::{Boundary, Clock, Phase, Schedule, Stage, StageEntry, Until, WallPlan};
pub use specimen::{pack, world_from_packing};
pub use stage::CouplingStage;
