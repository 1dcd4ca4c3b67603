//! The executor: the one loop that runs a [`Schedule`] (MODEL §7: "the schedule is the
//! program").
//!
//! For each phase in order: the coupler applies its boundary ([`Scene::begin_phase`]); then
//! the phase ticks on its clock, and at every tick each [`StageEntry`] whose cadence divides
//! the tick count runs, in the phase's order. A phase ends
//! - on the thermal clock (and for a plain tick count), when its `until` rule holds *before* a
//!   tick: a furnace already at its target runs no increment;
//! - on the mechanical clock, when the stop-check stage found the rule met after a step;
//! - in any case at the rule's tick limit.
//!
//! Stages not in the schedule never run; every run of a stage is counted and timed
//! ([`StageCounters`], always on, as rapier's counters).

use crate::error::CouplerError;
use crate::scene::Scene;
use crate::schedule::{Schedule, Stage, StageEntry};
use crate::stage::CouplingStage;
use hotfrac_core::record::StageCount;
use std::time::Instant;

/// Runs and seconds of every stage, in [`Stage::ALL`] order.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct StageCounters {
    /// Runs per stage.
    pub runs: [u64; Stage::ALL.len()],
    /// Wall-clock seconds per stage.
    pub seconds: [f64; Stage::ALL.len()],
}

impl StageCounters {
    /// Runs of `stage`.
    pub fn runs_of(&self, stage: Stage) -> u64 {
        self.runs[stage.index()]
    }

    /// The counters of the stages that ran, as recorded in the summary.
    pub fn counts(&self) -> Vec<StageCount> {
        Stage::ALL
            .iter()
            .filter(|s| self.runs[s.index()] > 0)
            .map(|s| StageCount {
                stage: s.name().into(),
                runs: self.runs[s.index()],
                seconds: self.seconds[s.index()],
            })
            .collect()
    }
}

/// What a run of a schedule ended with.
#[derive(Clone, Debug, Default)]
pub struct Outcome {
    /// Why the last phase ended.
    pub stop_reason: String,
    /// Per-stage counters.
    pub counters: StageCounters,
}

/// Run every phase of `schedule` on `scene` with the stage values `stages` (one per
/// [`Stage`], in [`Stage::ALL`] order: [`crate::stage::all_stages`]).
pub fn run_schedule(
    schedule: &Schedule,
    stages: &mut [Box<dyn CouplingStage>],
    scene: &mut Scene,
) -> Result<Outcome, CouplerError> {
    for (k, st) in Stage::ALL.iter().enumerate() {
        if stages.get(k).map(|s| s.stage()) != Some(*st) {
            return Err(CouplerError::Setup(format!(
                "the stage set must hold one value per stage in order; slot {k} is not `{}`",
                st.name()
            )));
        }
    }
    let mut out = Outcome::default();
    for phase in &schedule.phases {
        scene.begin_phase(phase)?;
        let before = phase.until.checked_before_tick();
        let limit = phase.until.limit();
        let mut tick = 0u64;
        let reason = loop {
            if before {
                if let Some(r) = scene.until_met(phase, tick)? {
                    break r;
                }
            }
            if tick >= limit {
                break format!("{limit} ticks");
            }
            tick += 1;
            scene.tick = tick;
            for &StageEntry { stage, every, .. } in &phase.stages {
                if tick % every.max(1) != 0 {
                    continue;
                }
                let t0 = Instant::now();
                stages[stage.index()].run(scene, phase)?;
                out.counters.seconds[stage.index()] += t0.elapsed().as_secs_f64();
                out.counters.runs[stage.index()] += 1;
            }
            if let Some(r) = scene.stop.take() {
                break r;
            }
            if !before && tick >= limit {
                break format!("{limit} steps");
            }
        };
        scene.end_phase(phase)?;
        out.stop_reason = reason;
    }
    Ok(out)
}
