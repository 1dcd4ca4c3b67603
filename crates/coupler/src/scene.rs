//! The state a scene's stages share ([`Scene`]): the physics states, what the measurements
//! fill, and the two things only the coupler does between stages: applying a phase's
//! [`Boundary`] and evaluating its [`Until`] rule.
//!
//! # The coupling contract (who writes what)
//! - The **mechanics** stage writes positions, velocities, rotations, forces, stresses, pair
//!   states and cracks (`MechanicsPipeline::step`).
//! - The **temperature** stage writes the radii r^T (Eq. 8), the bond-strength and
//!   contact-stiffness factors (Eq. 9–10) of the particle set; nothing else in the mechanics.
//! - The **heat** stage writes temperatures and the heat account only.
//! - The coupler (this module) writes the walls' controls and positions, the grips'
//!   velocities and motion kinds, and the crack cause ([`MechanicsWorld::crack_cause`]) at
//!   each phase start. The particles' `external_force` belongs to the coupler too: no stage of
//!   the mechanical and thermal scenes writes it, so it stays zero; a stage that contributes a
//!   force (fluid pressure, Eq. 19–20) must add to it after the coupler zeroed it at the start
//!   of the step's force stage, never overwrite it.

use crate::conduction::CondState;
use crate::error::CouplerError;
use crate::fluid::FluidRun;
use crate::injection::FluidMeasure;
use crate::lab::LabState;
use crate::measure::particle_extent;
use crate::progress::Observer;
use crate::schedule::{Boundary, Phase, Until, WallPlan};
use crate::thermal::ThermalRun;
use crate::treatment::TreatState;
use hotfrac_core::record::CrackCause;
use hotfrac_core::Real;
use hotfrac_hydraulics::{Borehole, BoreholeDrive, WallCondition, WallConditions};
use hotfrac_mechanics::{MechanicsPipeline, MechanicsWorld, NeighborMemo, Side, WallControl};
use hotfrac_scenario::{InjectionSource, LabTest, Scenario};
use serde::{Deserialize, Serialize};

/// Everything the stages of one run share.
pub struct Scene<'a> {
    /// The scenario.
    pub scenario: &'a Scenario,
    /// The packing's box `[xmin, ymin, xmax, ymax]`, m.
    pub bounds: [Real; 4],
    /// The mechanical state.
    pub world: MechanicsWorld,
    /// The mechanical pipeline (scratch, neighbours, counters).
    pub pipe: MechanicsPipeline,
    /// The heat state, when the scene has heat.
    pub heat: Option<ThermalRun>,
    /// The lab test's measurements, when the scene is a lab test.
    pub lab: Option<LabState>,
    /// The furnace treatment, when the scene has one.
    pub treat: Option<TreatState>,
    /// The conductivity test, when the scene is one.
    pub cond: Option<CondState>,
    /// The fluid, from the start of the first fluid phase.
    pub fluid: Option<FluidRun>,
    /// What the fluid phases measure.
    pub fluid_measure: Option<FluidMeasure>,
    /// The borehole of an injection scene.
    pub borehole: Option<Borehole>,
    /// The stable step computed at the start of the first mechanical phase, s.
    pub dt_stable: Real,
    /// Progress reports.
    pub obs: &'a mut dyn Observer,
    /// Set by the stop-check stage when the phase's rule is met: why.
    pub stop: Option<String>,
    /// Tick of the running phase's clock (1-based while its stages run).
    pub tick: u64,
    /// Whether a mechanical phase has started (the grips and the stable step are set once).
    mechanical_started: bool,
}

/// The state of a [`Scene`] borrowed for a checkpoint: every field but the scenario, the
/// pipeline (rebuilt from the world and its [`NeighborMemo`]), the observer and the running
/// tick (kept by the executor's position). [`SceneState`] is the same read back.
#[derive(Serialize)]
pub struct SceneView<'s> {
    /// [`Scene::bounds`].
    pub bounds: [Real; 4],
    /// [`Scene::world`].
    pub world: &'s MechanicsWorld,
    /// What the pipeline keeps that decides later bits (the Verlet reference and the
    /// sweep's contact order); the rest of it is rebuilt.
    pub neighbors: NeighborMemo,
    /// [`Scene::heat`].
    pub heat: &'s Option<ThermalRun>,
    /// [`Scene::lab`].
    pub lab: &'s Option<LabState>,
    /// [`Scene::treat`].
    pub treat: &'s Option<TreatState>,
    /// [`Scene::cond`].
    pub cond: &'s Option<CondState>,
    /// [`Scene::fluid`].
    pub fluid: &'s Option<FluidRun>,
    /// [`Scene::fluid_measure`].
    pub fluid_measure: &'s Option<FluidMeasure>,
    /// [`Scene::borehole`].
    pub borehole: Option<Borehole>,
    /// [`Scene::dt_stable`].
    pub dt_stable: Real,
    /// Whether a mechanical phase has started.
    pub mechanical_started: bool,
}

impl<'s> SceneView<'s> {
    /// The state of `scene` now.
    pub fn of(scene: &'s Scene<'_>) -> Self {
        Self {
            bounds: scene.bounds,
            world: &scene.world,
            neighbors: scene.pipe.memo(),
            heat: &scene.heat,
            lab: &scene.lab,
            treat: &scene.treat,
            cond: &scene.cond,
            fluid: &scene.fluid,
            fluid_measure: &scene.fluid_measure,
            borehole: scene.borehole,
            dt_stable: scene.dt_stable,
            mechanical_started: scene.mechanical_started,
        }
    }
}

/// A [`SceneView`] read back (owned).
#[derive(Deserialize)]
pub struct SceneState {
    /// [`Scene::bounds`].
    pub bounds: [Real; 4],
    /// [`Scene::world`].
    pub world: MechanicsWorld,
    /// What the pipeline kept that decides later bits.
    pub neighbors: NeighborMemo,
    /// [`Scene::heat`].
    pub heat: Option<ThermalRun>,
    /// [`Scene::lab`].
    pub lab: Option<LabState>,
    /// [`Scene::treat`].
    pub treat: Option<TreatState>,
    /// [`Scene::cond`].
    pub cond: Option<CondState>,
    /// [`Scene::fluid`].
    pub fluid: Option<FluidRun>,
    /// [`Scene::fluid_measure`].
    pub fluid_measure: Option<FluidMeasure>,
    /// [`Scene::borehole`].
    pub borehole: Option<Borehole>,
    /// [`Scene::dt_stable`].
    pub dt_stable: Real,
    /// Whether a mechanical phase has started.
    pub mechanical_started: bool,
}

/// The error of a phase that needs a state the scene lacks.
pub(crate) fn missing(what: &str, phase: &Phase) -> CouplerError {
    CouplerError::Setup(format!(
        "phase `{}` needs {what}, which this scene does not have",
        phase.name
    ))
}

impl<'a> Scene<'a> {
    /// A scene with the mechanics only; the builder adds the other states.
    pub fn new(
        scenario: &'a Scenario,
        bounds: [Real; 4],
        world: MechanicsWorld,
        pipe: MechanicsPipeline,
        obs: &'a mut dyn Observer,
    ) -> Self {
        Self {
            scenario,
            bounds,
            world,
            pipe,
            heat: None,
            lab: None,
            treat: None,
            cond: None,
            fluid: None,
            fluid_measure: None,
            borehole: None,
            dt_stable: 0.0,
            obs,
            stop: None,
            tick: 0,
            mechanical_started: false,
        }
    }

    /// A scene continuing from a checkpoint's state: the pipeline is rebuilt from the world.
    pub fn restore(scenario: &'a Scenario, st: SceneState, obs: &'a mut dyn Observer) -> Self {
        let pipe = MechanicsPipeline::restore(&st.world, st.neighbors);
        Self {
            scenario,
            bounds: st.bounds,
            world: st.world,
            pipe,
            heat: st.heat,
            lab: st.lab,
            treat: st.treat,
            cond: st.cond,
            fluid: st.fluid,
            fluid_measure: st.fluid_measure,
            borehole: st.borehole,
            dt_stable: st.dt_stable,
            obs,
            stop: None,
            tick: 0,
            mechanical_started: st.mechanical_started,
        }
    }

    /// The heat state, or an error naming the phase.
    pub fn heat_mut(&mut self, phase: &Phase) -> Result<&mut ThermalRun, CouplerError> {
        self.heat.as_mut().ok_or_else(|| missing("heat", phase))
    }

    /// The lab state, or an error naming the phase.
    pub fn lab_mut(&mut self, phase: &Phase) -> Result<&mut LabState, CouplerError> {
        self.lab
            .as_mut()
            .ok_or_else(|| missing("a lab test", phase))
    }

    /// Apply the phase's boundary conditions (MODEL §7: the coupler owns walls, grips and the
    /// crack cause).
    pub fn begin_phase(&mut self, phase: &Phase) -> Result<(), CouplerError> {
        self.stop = None;
        self.tick = 0;
        match &phase.boundary {
            Boundary::Furnace { report, .. } => {
                // The furnace heats a free specimen; the walls are placed after the treatment.
                self.world.crack_cause = CrackCause::Thermal;
                for wl in &mut self.world.walls.walls {
                    wl.control = WallControl::Absent;
                }
                let treat = self
                    .treat
                    .as_mut()
                    .ok_or_else(|| missing("a furnace treatment", phase))?;
                treat.begin_phase(&self.world, report);
            }
            Boundary::HeldBand { .. } => {
                if self.cond.is_none() {
                    return Err(missing("a conductivity test", phase));
                }
            }
            Boundary::Injection { source } => {
                let drive = match *source {
                    InjectionSource::Rate(q) => BoreholeDrive::Rate(q),
                    InjectionSource::Pressure(p) => BoreholeDrive::Pressure(p),
                };
                if self.borehole.is_none() {
                    return Err(missing("a borehole", phase));
                }
                self.start_fluid(phase, WallConditions::default(), drive)?;
            }
            Boundary::HeldPressures {
                bottom_pa, top_pa, ..
            } => {
                let walls = WallConditions {
                    bottom: WallCondition::FixedPressure(*bottom_pa),
                    top: WallCondition::FixedPressure(*top_pa),
                    ..Default::default()
                };
                // The rock is frozen: the contact list is filled once, no step is taken.
                if !self.mechanical_started {
                    self.mechanical_started = true;
                    self.dt_stable = self.pipe.update_time_step(&mut self.world);
                }
                self.start_fluid(phase, walls, BoreholeDrive::Closed)?;
            }
            Boundary::Mechanical {
                walls,
                grip_velocity_m_s,
                loading,
            } => {
                self.world.crack_cause = CrackCause::Mechanical;
                match walls {
                    WallPlan::Keep => {}
                    WallPlan::Set(c) => {
                        for (k, wl) in self.world.walls.walls.iter_mut().enumerate() {
                            wl.control = c[k];
                            wl.displacement = 0.0;
                        }
                    }
                    WallPlan::PlaceOnSpecimen(c) => {
                        let e = particle_extent(&self.world);
                        let pos = [e[1], e[3], e[0], e[2]];
                        for (k, wl) in self.world.walls.walls.iter_mut().enumerate() {
                            assert_eq!(
                                wl.side,
                                Side::ALL[k],
                                "walls are stored in Side::ALL order"
                            );
                            wl.control = c[k];
                            wl.position = pos[k];
                            wl.velocity = 0.0;
                            wl.displacement = 0.0;
                        }
                        if let Some(lab) = self.lab.as_mut() {
                            lab.width0 = e[2] - e[0];
                            lab.height0 = e[3] - e[1];
                            if let Some(th) = &self.heat {
                                lab.temperature = Some(th.state.temperature.clone());
                            }
                        }
                        self.pipe.invalidate_neighbors();
                    }
                }
                if !self.mechanical_started {
                    self.mechanical_started = true;
                    if let (LabTest::DirectTension(t), Some(lab)) =
                        (&self.scenario.test, self.lab.as_mut())
                    {
                        lab.set_grips(&mut self.world, t.grip_fraction, self.bounds);
                    }
                    self.dt_stable = self.pipe.update_time_step(&mut self.world);
                }
                if let Some(lab) = self.lab.as_mut() {
                    if let Some(v) = grip_velocity_m_s {
                        lab.pull_grip(&mut self.world, *v);
                    }
                    lab.begin_phase(&self.world, *loading, &mut *self.obs);
                } else if grip_velocity_m_s.is_some() || *loading {
                    return Err(missing("a lab test", phase));
                }
            }
        }
        Ok(())
    }

    /// The temperatures of the heat state, if the scene has heat.
    pub fn temperatures(&self) -> Option<&[Real]> {
        self.heat.as_ref().map(|th| th.state.temperature.as_slice())
    }

    /// The fluid and its measurements, or an error naming the phase.
    pub fn fluid_parts(&self, phase: &Phase) -> Result<(&FluidRun, &FluidMeasure), CouplerError> {
        match (&self.fluid, &self.fluid_measure) {
            (Some(f), Some(m)) => Ok((f, m)),
            _ => Err(missing("the fluid", phase)),
        }
    }

    /// Start the fluid of a fluid phase on the current state of the rock: the domains are
    /// detected now, so they follow the consolidated (or treated) specimen.
    fn start_fluid(
        &mut self,
        phase: &Phase,
        walls: WallConditions,
        drive: BoreholeDrive,
    ) -> Result<(), CouplerError> {
        let params = self
            .scenario
            .fluid
            .ok_or_else(|| missing("a `fluid` section", phase))?;
        let temps = self.heat.as_ref().map(|th| th.state.temperature.clone());
        let mut fluid = FluidRun::new(
            &self.world,
            params,
            walls,
            drive,
            self.borehole,
            true,
            temps.as_deref(),
        )?;
        if let (Some(th), Boundary::Injection { .. }) = (&self.heat, &phase.boundary) {
            fluid.start_heat(th, hotfrac_scenario::fluid_heat(&params));
            if let (Some(h), LabTest::Injection(inj)) = (fluid.heat.as_mut(), &self.scenario.test) {
                h.cooling_crack_delta_c = inj.cooling_crack_delta_c;
            }
        }
        self.world.crack_cause = CrackCause::Mechanical;
        let measure = FluidMeasure {
            borehole_volume0: fluid.hyd.borehole().map(|b| fluid.hyd.apparent_volume(b)),
            ..Default::default()
        };
        self.fluid = Some(fluid);
        self.fluid_measure = Some(measure);
        Ok(())
    }

    /// The phase ended.
    pub fn end_phase(&mut self, phase: &Phase) -> Result<(), CouplerError> {
        if let Boundary::Furnace { report, hold, .. } = &phase.boundary {
            let th = self.heat.as_ref().ok_or_else(|| missing("heat", phase))?;
            if let Some(t) = self.treat.as_mut() {
                t.end_phase(&self.world, th, report, *hold, &mut *self.obs);
            }
        }
        Ok(())
    }

    /// Whether the phase's rule is met at tick `tick` (ticks run so far), and why.
    pub fn until_met(&mut self, phase: &Phase, tick: u64) -> Result<Option<String>, CouplerError> {
        Ok(match &phase.until {
            Until::Ticks(n) => (tick >= *n).then(|| format!("{n} steps")),
            Until::Consolidated {
                targets_mpa,
                tolerance,
                ..
            } => {
                let w = &self.world.walls;
                let ok = Side::ALL.iter().all(|&sd| {
                    let st = w.stress(sd) * 1e-6;
                    let target = targets_mpa[sd.index()];
                    (st - target).abs() <= tolerance * target.max(0.1)
                });
                ok.then(|| "consolidated".to_string())
            }
            Until::Stabilised {
                tolerance,
                mean_tolerance,
                window_s,
                max_time_s,
            } => {
                // The phase's own clock: a tick is one mechanical step of dt, whether or not
                // the mechanics or the fluid stage runs in it, so the time limit always ends it.
                let elapsed = tick as Real * self.world.dt;
                let m = self
                    .fluid_measure
                    .as_mut()
                    .ok_or_else(|| missing("the fluid", phase))?;
                m.injection_done(elapsed, *max_time_s, *window_s, *tolerance, *mean_tolerance)
            }
            Until::SteadyFlow {
                tolerance,
                max_time_s,
            } => {
                let (_, m) = self.fluid_parts(phase)?;
                let Boundary::HeldPressures { step_s, .. } = phase.boundary else {
                    return Err(missing("held pressures", phase));
                };
                m.steady(tick as Real * step_s, *max_time_s, *tolerance)
            }
            Until::LabStop {
                post_peak_fraction,
                post_peak_min_strain,
                max_strain,
                max_steps,
            } => {
                let lab = self
                    .lab
                    .as_ref()
                    .ok_or_else(|| missing("a lab test", phase))?;
                lab.stop_reason(
                    *post_peak_fraction,
                    *post_peak_min_strain,
                    *max_strain,
                    *max_steps,
                    tick,
                )
            }
            Until::FurnaceReached => {
                let Boundary::Furnace { to_c, .. } = phase.boundary else {
                    return Err(missing("a furnace boundary", phase));
                };
                let t = self
                    .treat
                    .as_ref()
                    .ok_or_else(|| missing("a furnace", phase))?;
                t.furnace_reached(to_c)
                    .then(|| format!("furnace at {to_c} °C"))
            }
            Until::Soaked { tolerance_c, .. } => {
                let t = self
                    .treat
                    .as_ref()
                    .ok_or_else(|| missing("a furnace", phase))?;
                let th = self.heat.as_ref().ok_or_else(|| missing("heat", phase))?;
                t.soaked(th, *tolerance_c)
                    .then(|| format!("every particle within {tolerance_c} °C"))
            }
        })
    }
}
