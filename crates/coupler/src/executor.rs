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
//!
//! # Safe points and resuming
//! Before each tick (between mechanical steps, and between thermal increments), the executor
//! asks its [`Checkpointer`] whether it wants a checkpoint; if so it hands it a
//! [`Checkpoint`] of the whole state: its [`ExecPosition`] (phase, tick, counters, the reason
//! the last phase ended) and the scene's state. The pipelines (neighbour search, caches, solver
//! workspaces) are not part of it: they are rebuilt from the state, and give the same bits
//! (the mechanics pipeline from the world and its `NeighborMemo`: the Verlet reference and
//! the contact order, which decide when the next rebuild happens and the order of the sums).
//! [`run_schedule_from`] continues from a position: the phase's boundary was applied before
//! the checkpoint (its effects are in the state), so it is not applied again.
//!
//! # Non-finite values
//! Every physics stage counts non-finite values on the reductions it computes anyway (the
//! mechanics on the per-block kinetic energy and positions, the heat on its temperatures, the
//! fluid on its domain volumes and pressures). The executor turns such a failure into
//! [`CouplerError::NonFinite`], naming the phase, the stage, the mechanical step and the first
//! particle, pair or domain at fault (found by a scan on the error path only).

use crate::error::CouplerError;
use crate::scene::Scene;
use crate::scene::{SceneState, SceneView};
use crate::schedule::{Schedule, Stage, StageEntry};
use crate::stage::CouplingStage;
use hotfrac_core::record::StageCount;
use hotfrac_scenario::Scenario;
use serde::{Deserialize, Serialize};
use std::time::Instant;

/// Runs and seconds of every stage, in [`Stage::ALL`] order.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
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

/// Where the executor is in its schedule: with the scene's state, everything a checkpoint
/// needs to continue the run.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ExecPosition {
    /// Index of the running phase in the schedule.
    pub phase: usize,
    /// Ticks of that phase's clock run so far.
    pub tick: u64,
    /// Why the last finished phase ended (empty before the first ended).
    pub stop_reason: String,
    /// Per-stage counters so far.
    pub counters: StageCounters,
    /// Wall-clock seconds the run took up to this position, over all its sessions, s.
    pub wall_seconds: f64,
}

/// What a [`Checkpointer`] wants at a safe point.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum CheckpointRequest {
    /// Go on.
    #[default]
    None,
    /// Hand over a checkpoint, then go on.
    Save,
    /// Hand over a checkpoint, then stop the run with [`CouplerError::Interrupted`].
    SaveAndStop,
}

/// Decides when checkpoints are taken and stores them (the CLI writes them with
/// `hotfrac_io::checkpoint`; the coupler knows no file format).
pub trait Checkpointer: Send {
    /// Asked at every safe point (before each tick of every phase): whether to checkpoint now.
    /// Called once per mechanical step on the mechanical clock: keep it cheap.
    fn request(&mut self) -> CheckpointRequest;
    /// Store `ck` (serialize it now: it borrows the running scene). An error stops the run.
    fn save(&mut self, ck: &Checkpoint<'_>) -> Result<(), String>;
    /// Called once when the run's schedule is done, with the final state's
    /// [`state_hash`](crate::state_hash) (equal for a resumed and an uninterrupted run).
    fn finished(&mut self, _state_hash: u64) {}
}

/// A [`Checkpointer`] that never checkpoints.
pub struct NoCheckpoints;

impl Checkpointer for NoCheckpoints {
    fn request(&mut self) -> CheckpointRequest {
        CheckpointRequest::None
    }
    fn save(&mut self, _ck: &Checkpoint<'_>) -> Result<(), String> {
        Ok(())
    }
}

/// The whole state of a run at a safe point, borrowed from the running scene (serialize it;
/// read it back as a [`Restored`]: the two have the same fields in the same order).
#[derive(Serialize)]
pub struct Checkpoint<'s> {
    /// The scenario the run was started with.
    pub scenario: &'s Scenario,
    /// The schedule's lines ([`Schedule::lines`]): a resumed run rebuilds the schedule from
    /// the scenario and refuses to continue if its lines differ.
    pub schedule: Vec<String>,
    /// Where the executor is.
    pub position: ExecPosition,
    /// The scene's state (the record so far included: series, frames, reports).
    pub scene: SceneView<'s>,
}

/// A [`Checkpoint`] read back: everything a run continues from.
#[derive(Deserialize)]
pub struct Restored {
    /// The scenario the run was started with.
    pub scenario: Scenario,
    /// The schedule's lines when the checkpoint was taken.
    pub schedule: Vec<String>,
    /// Where the executor was.
    pub position: ExecPosition,
    /// The scene's state.
    pub scene: SceneState,
}

/// Run every phase of `schedule` on `scene` with the stage values `stages` (one per
/// [`Stage`], in [`Stage::ALL`] order: [`crate::stage::all_stages`]).
pub fn run_schedule(
    schedule: &Schedule,
    stages: &mut [Box<dyn CouplingStage>],
    scene: &mut Scene,
) -> Result<Outcome, CouplerError> {
    run_schedule_from(
        schedule,
        stages,
        scene,
        &mut ExecPosition::default(),
        false,
        &mut NoCheckpoints,
    )
}

/// Run `schedule` on `scene` from `pos`: from its start (`resumed` false: `pos` is the default
/// position), or, with `resumed`, continuing the phase `pos.phase` after `pos.tick` ticks as a
/// checkpoint left it (its boundary is not applied again). `pos` follows the run (its
/// `wall_seconds` are those of earlier sessions plus this one's).
///
/// At each safe point `ctl` may ask for a checkpoint; with
/// [`CheckpointRequest::SaveAndStop`] the run returns [`CouplerError::Interrupted`] once the
/// observer has stored it.
pub fn run_schedule_from(
    schedule: &Schedule,
    stages: &mut [Box<dyn CouplingStage>],
    scene: &mut Scene,
    pos: &mut ExecPosition,
    resumed: bool,
    ctl: &mut dyn Checkpointer,
) -> Result<Outcome, CouplerError> {
    for (k, st) in Stage::ALL.iter().enumerate() {
        if stages.get(k).map(|s| s.stage()) != Some(*st) {
            return Err(CouplerError::Setup(format!(
                "the stage set must hold one value per stage in order; slot {k} is not `{}`",
                st.name()
            )));
        }
    }
    if pos.phase > schedule.phases.len() || (resumed && pos.phase == schedule.phases.len()) {
        return Err(CouplerError::Setup(format!(
            "the position names phase {} of a schedule of {} phases",
            pos.phase,
            schedule.phases.len()
        )));
    }
    let t_session = Instant::now();
    let wall_before = pos.wall_seconds;
    let first = pos.phase;
    for (pi, phase) in schedule.phases.iter().enumerate().skip(first) {
        pos.phase = pi;
        if resumed && pi == first {
            scene.stop = None;
            scene.tick = pos.tick;
        } else {
            pos.tick = 0;
            scene.begin_phase(phase)?;
        }
        let before = phase.until.checked_before_tick();
        let limit = phase.until.limit();
        let mut tick = pos.tick;
        let mut fresh = resumed && pi == first;
        let reason = loop {
            // The safe point: the state between two ticks (not the one just restored).
            if !std::mem::take(&mut fresh) {
                let req = ctl.request();
                if req != CheckpointRequest::None {
                    pos.tick = tick;
                    pos.wall_seconds = wall_before + t_session.elapsed().as_secs_f64();
                    let ck = Checkpoint {
                        scenario: scene.scenario,
                        schedule: schedule.lines(),
                        position: pos.clone(),
                        scene: SceneView::of(scene),
                    };
                    ctl.save(&ck).map_err(CouplerError::Checkpoint)?;
                    if req == CheckpointRequest::SaveAndStop {
                        return Err(CouplerError::Interrupted {
                            phase: phase.name,
                            tick,
                            step: scene.world.step,
                        });
                    }
                }
            }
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
                if !tick.is_multiple_of(every.max(1)) {
                    continue;
                }
                let t0 = Instant::now();
                let r = stages[stage.index()].run(scene, phase);
                pos.counters.seconds[stage.index()] += t0.elapsed().as_secs_f64();
                pos.counters.runs[stage.index()] += 1;
                if let Err(e) = r {
                    return Err(crate::finite::name_failure(e, scene, phase, stage));
                }
                crate::finite::check(scene, phase, stage)?;
            }
            if let Some(r) = scene.stop.take() {
                break r;
            }
            if !before && tick >= limit {
                break format!("{limit} steps");
            }
        };
        pos.tick = tick;
        scene.end_phase(phase)?;
        pos.stop_reason = reason;
    }
    pos.phase = schedule.phases.len();
    pos.wall_seconds = wall_before + t_session.elapsed().as_secs_f64();
    Ok(Outcome {
        stop_reason: pos.stop_reason.clone(),
        counters: pos.counters.clone(),
    })
}
