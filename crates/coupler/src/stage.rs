//! The stages of the schedule as values of one small trait, [`CouplingStage`] (salva's
//! `CouplingManager` is the model: each reads what it needs, advances on its clock and writes
//! its contribution back through the fields the coupling contract of [`crate::scene`] gives
//! it).
//!
//! A stage is a role; what it does in a phase follows the phase's boundary: the heat stage of
//! a furnace phase advances the heat over one furnace increment, that of the conductivity test
//! over one chunk of its duration; the measure stage of a mechanical phase measures the lab
//! test, that of a thermal phase writes the thermal row.

use crate::error::CouplerError;
use crate::scene::{missing, Scene};
use crate::schedule::{Boundary, Phase, Stage};
use crate::thermal::ThermalRun;
use hotfrac_core::record::RecordPart;

/// One stage of the schedule.
pub trait CouplingStage: Send {
    /// Which stage this value runs.
    fn stage(&self) -> Stage;
    /// Run once at the current tick of `phase`.
    fn run(&mut self, scene: &mut Scene, phase: &Phase) -> Result<(), CouplerError>;
}

/// One mechanical step (MODEL §2–3): walls, neighbours, pair kernels, integration, breaks.
pub struct MechanicsStage;

impl CouplingStage for MechanicsStage {
    fn stage(&self) -> Stage {
        Stage::Mechanics
    }
    fn run(&mut self, scene: &mut Scene, _phase: &Phase) -> Result<(), CouplerError> {
        scene.pipe.step(&mut scene.world)?;
        Ok(())
    }
}

/// Measure what the phase's physics has: the lab test (a row of the series, the peak), the
/// furnace increment (a row of the thermal series, the stage report) or the conductivity
/// (Eq. 30).
pub struct MeasureStage;

impl CouplingStage for MeasureStage {
    fn stage(&self) -> Stage {
        Stage::Measure
    }
    fn run(&mut self, scene: &mut Scene, phase: &Phase) -> Result<(), CouplerError> {
        match &phase.boundary {
            Boundary::Mechanical { .. } => {
                let max_steps = scene.scenario.stop.max_steps;
                let lab = scene
                    .lab
                    .as_mut()
                    .ok_or_else(|| missing("a lab test", phase))?;
                lab.measure(&scene.world, phase.name, max_steps, &mut *scene.obs);
            }
            Boundary::Furnace { report, .. } => {
                let th = scene.heat.as_ref().ok_or_else(|| missing("heat", phase))?;
                let t = scene
                    .treat
                    .as_mut()
                    .ok_or_else(|| missing("a furnace", phase))?;
                t.measure(th, &scene.world, report, phase.name, &mut *scene.obs);
            }
            Boundary::HeldBand { .. } => {
                let th = scene.heat.as_ref().ok_or_else(|| missing("heat", phase))?;
                let c = scene
                    .cond
                    .as_mut()
                    .ok_or_else(|| missing("a conductivity test", phase))?;
                c.measure(th, &mut *scene.obs);
            }
            Boundary::Injection { .. } | Boundary::HeldPressures { .. } => {
                let (Some(f), Some(m)) = (&scene.fluid, scene.fluid_measure.as_mut()) else {
                    return Err(missing("the fluid", phase));
                };
                m.measure(f, &scene.world, phase.name, &mut *scene.obs);
            }
        }
        Ok(())
    }
}

/// Store a particle snapshot of the lab test.
pub struct SnapshotStage;

impl CouplingStage for SnapshotStage {
    fn stage(&self) -> Stage {
        Stage::Snapshot
    }
    fn run(&mut self, scene: &mut Scene, phase: &Phase) -> Result<(), CouplerError> {
        if let Some(lab) = scene.lab.as_mut() {
            lab.snapshot(&scene.world, &mut *scene.obs);
        } else if let (Some(m), Some(f)) = (scene.fluid_measure.as_mut(), scene.fluid.as_ref()) {
            let temps = scene
                .heat
                .as_ref()
                .map(|th| th.state.temperature.as_slice());
            let frame = crate::measure::frame_of(&scene.world, temps);
            let cells = crate::injection::domain_cells(f, &scene.world);
            scene.obs.frame(RecordPart::Run, &frame);
            scene.obs.cells(crate::injection::FLUID_PART, &cells);
            scene.obs.cracks(&crate::lab::crack_rows(&scene.world));
            m.frames.push(frame);
            m.cells.push(cells);
        } else {
            return Err(missing("a lab test or a fluid", phase));
        }
        Ok(())
    }
}

/// Evaluate the phase's `until` rule; when met, the phase ends after this tick.
pub struct StopCheckStage;

impl CouplingStage for StopCheckStage {
    fn stage(&self) -> Stage {
        Stage::StopCheck
    }
    fn run(&mut self, scene: &mut Scene, phase: &Phase) -> Result<(), CouplerError> {
        scene.stop = scene.until_met(phase, scene.tick)?;
        Ok(())
    }
}

/// Advance the heat (Eq. 23–24) by one tick of the thermal clock.
pub struct HeatStage;

impl CouplingStage for HeatStage {
    fn stage(&self) -> Stage {
        Stage::Heat
    }
    fn run(&mut self, scene: &mut Scene, phase: &Phase) -> Result<(), CouplerError> {
        let th = scene.heat.as_mut().ok_or_else(|| missing("heat", phase))?;
        match &phase.boundary {
            Boundary::Furnace {
                to_c,
                rate_c_per_min,
                increment_c,
                hold,
                ..
            } => {
                let t = scene
                    .treat
                    .as_mut()
                    .ok_or_else(|| missing("a furnace", phase))?;
                t.heat(th, *to_c, *rate_c_per_min, *increment_c, *hold)
            }
            Boundary::HeldBand { .. } => {
                let c = scene
                    .cond
                    .as_mut()
                    .ok_or_else(|| missing("a conductivity test", phase))?;
                c.heat(th)
            }
            Boundary::Injection { .. } => {
                // The thermal clock follows the mechanical one (MODEL §6): conduction over
                // the bonds and contacts as they are now, then convection with the fluid.
                let dt = scene.world.dt * phase_every(phase, Stage::Heat) as hotfrac_core::Real;
                crate::thermo::build_links(
                    &scene.world,
                    th.params.conductivity_w_mk,
                    &mut th.links,
                );
                // Explicit whatever the scene's scheme: N mechanical steps (µs) lie far below
                // the explicit stable step (≈ C/ΣG, tens of ms for mm grains), which the solver
                // computes and would sub-step under; one forward-Euler pass is then exact to
                // O(dt²) where a backward-Euler step would cost a CG solve and its tolerance.
                th.solver
                    .advance(&mut th.state, &th.links, dt, &th.params, &mut th.account)?;
                let fluid = scene
                    .fluid
                    .as_mut()
                    .ok_or_else(|| missing("the fluid", phase))?;
                if let Some(h) = fluid.heat.as_mut() {
                    let p = &scene.world.particles;
                    h.convect(&fluid.hyd, &p.pos, &p.radius, th, dt)?;
                }
                Ok(())
            }
            Boundary::Mechanical { .. } | Boundary::HeldPressures { .. } => {
                Err(missing("a thermal boundary for the heat stage", phase))
            }
        }
    }
}

/// The cadence of `stage` in `phase` (1 if absent).
fn phase_every(phase: &Phase, stage: Stage) -> u64 {
    phase
        .stages
        .iter()
        .find(|e| e.stage == stage)
        .map_or(1, |e| e.every.max(1))
}

/// Apply the increment's temperatures to the rock (Eq. 8–11) over a ramp of mechanical steps.
pub struct TemperatureStage;

impl CouplingStage for TemperatureStage {
    fn stage(&self) -> Stage {
        Stage::Temperature
    }
    fn run(&mut self, scene: &mut Scene, phase: &Phase) -> Result<(), CouplerError> {
        let th = scene.heat.as_mut().ok_or_else(|| missing("heat", phase))?;
        if let Boundary::Injection { .. } = phase.boundary {
            // On the mechanical clock the temperatures reach the rock at once (they change by
            // little per heat step): the borehole wall's cooling shrinks its grains and loads
            // the bonds (Eq. 8–11).
            let ThermalRun { laws, state, .. } = th;
            laws.apply(&state.temperature, &mut scene.world);
            return Ok(());
        }
        let t = scene
            .treat
            .as_mut()
            .ok_or_else(|| missing("a furnace", phase))?;
        t.apply_temperatures(th, &mut scene.world, &mut scene.pipe)
    }
}

/// Relax the mechanics to the unbalanced-force tolerance; the conduction network follows.
pub struct RelaxStage;

impl CouplingStage for RelaxStage {
    fn stage(&self) -> Stage {
        Stage::Relax
    }
    fn run(&mut self, scene: &mut Scene, phase: &Phase) -> Result<(), CouplerError> {
        let th = scene.heat.as_mut().ok_or_else(|| missing("heat", phase))?;
        let t = scene
            .treat
            .as_mut()
            .ok_or_else(|| missing("a furnace", phase))?;
        t.relax(th, &mut scene.world, &mut scene.pipe)
    }
}

/// The fluid (MODEL §5) on its cadence: coupled to the mechanics in an injection phase
/// (topology, fluid, crack causes, forces: [`crate::fluid::FluidRun::step`], over the
/// mechanical time since its last run), alone with the rock frozen in a permeability phase.
pub struct FluidStage;

impl CouplingStage for FluidStage {
    fn stage(&self) -> Stage {
        Stage::Fluid
    }
    fn run(&mut self, scene: &mut Scene, phase: &Phase) -> Result<(), CouplerError> {
        let temps = scene
            .heat
            .as_ref()
            .map(|th| th.state.temperature.as_slice());
        let fluid = scene
            .fluid
            .as_mut()
            .ok_or_else(|| missing("the fluid", phase))?;
        match &phase.boundary {
            Boundary::HeldPressures { step_s, .. } => {
                fluid.advance_frozen(&scene.world, *step_s, temps)
            }
            _ => {
                let dt = scene.world.dt * phase_every(phase, Stage::Fluid) as hotfrac_core::Real;
                fluid.step(&mut scene.world, dt, temps)?;
                if let Some(th) = scene.heat.as_mut() {
                    fluid.exchange_heat(&scene.world, th)?;
                }
                // The servo walls feel the fluid between them and the outer ring.
                if let Some(m) = scene.fluid_measure.as_mut() {
                    m.hold_jacket(fluid, &mut scene.world, phase_every(phase, Stage::Fluid));
                }
                Ok(())
            }
        }
    }
}

/// One value of every stage, in [`Stage::ALL`] order.
pub fn all_stages() -> Vec<Box<dyn CouplingStage>> {
    vec![
        Box::new(MechanicsStage),
        Box::new(MeasureStage),
        Box::new(SnapshotStage),
        Box::new(StopCheckStage),
        Box::new(HeatStage),
        Box::new(TemperatureStage),
        Box::new(RelaxStage),
        Box::new(FluidStage),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn all_stages_are_in_stage_order() {
        let v = all_stages();
        assert_eq!(v.len(), Stage::ALL.len());
        for (s, st) in v.iter().zip(Stage::ALL) {
            assert_eq!(s.stage(), st);
        }
    }
}
