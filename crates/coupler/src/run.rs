//! Running a scene: build its [`Scene`] and [`Schedule`] from the scenario, run the executor,
//! and assemble the [`RunRecord`].

use crate::conduction::CondState;
use crate::error::CouplerError;
use crate::executor::{
    run_schedule_from, Checkpointer, ExecPosition, NoCheckpoints, Outcome, Restored,
};
use crate::injection::FLUID;
use crate::lab::LabState;
use crate::progress::Observer;
use crate::scene::Scene;
use crate::schedule::{initial_walls, Schedule};
use crate::specimen::world_from_packing;
use crate::stage::all_stages;
use crate::thermal::ThermalRun;
use crate::treatment::TreatState;
use hotfrac_core::record::{
    CrackCause, PhysicsRecord, RecordClock, RunRecord, StageCount, Summary,
};
use hotfrac_core::{Real, Vec2, ROOM_TEMPERATURE_C};
use hotfrac_hydraulics::Borehole;
use hotfrac_mechanics::MechanicsPipeline;
use hotfrac_packing::Packing;
use hotfrac_scenario::{LabTest, Scenario};
use std::time::Instant;

/// Run a scene on a packing with the schedule its scenario needs.
///
/// The run executes on a worker thread of the current rayon pool, so the step loop's parallel
/// loops of a small scene (a single chunk) run inline instead of waking another thread at every
/// step (NOTE PERF: that wake-up cost ~50 µs per step on 2 cores).
pub fn run_lab(
    s: &Scenario,
    packing: &Packing,
    obs: &mut dyn Observer,
) -> Result<RunRecord, CouplerError> {
    run_with_schedule(s, packing, &Schedule::for_scenario(s), obs)
}

/// Run a scene on a packing with a given schedule (normally [`Schedule::for_scenario`]; a
/// stage left out of it does not run).
pub fn run_with_schedule(
    s: &Scenario,
    packing: &Packing,
    schedule: &Schedule,
    obs: &mut dyn Observer,
) -> Result<RunRecord, CouplerError> {
    rayon::scope(|_| run_here(s, packing, schedule, obs, &mut NoCheckpoints, all_stages()))
}

/// [`run_lab`] with the stage values `stages` (one per [`Stage`](crate::Stage), in
/// [`Stage::ALL`](crate::Stage::ALL) order) instead of [`all_stages`]: a stage wrapped to
/// observe or to inject a fault (the tests of the non-finite checks force a NaN this way).
pub fn run_with_stages(
    s: &Scenario,
    packing: &Packing,
    stages: Vec<Box<dyn crate::CouplingStage>>,
    obs: &mut dyn Observer,
) -> Result<RunRecord, CouplerError> {
    let schedule = Schedule::for_scenario(s);
    rayon::scope(|_| run_here(s, packing, &schedule, obs, &mut NoCheckpoints, stages))
}

/// [`run_lab`] with checkpoints: at every safe point `ctl` may take one (and stop the run,
/// [`CouplerError::Interrupted`]); at the end it receives the final [`state_hash`].
pub fn run_checkpointed(
    s: &Scenario,
    packing: &Packing,
    obs: &mut dyn Observer,
    ctl: &mut dyn Checkpointer,
) -> Result<RunRecord, CouplerError> {
    rayon::scope(|_| {
        run_here(
            s,
            packing,
            &Schedule::for_scenario(s),
            obs,
            ctl,
            all_stages(),
        )
    })
}

/// Continue a run from a checkpoint read back ([`Restored`]): the schedule is rebuilt from
/// the checkpoint's scenario (and must give the same lines), the pipeline from its world; the
/// record is the whole run's (the series, frames and reports so far are in the state), equal
/// to an uninterrupted run's bit for bit but for wall-clock times. `ctl` may checkpoint again.
pub fn resume(
    r: Restored,
    obs: &mut dyn Observer,
    ctl: &mut dyn Checkpointer,
) -> Result<RunRecord, CouplerError> {
    rayon::scope(|_| resume_here(r, obs, ctl))
}

/// The record a checkpoint holds so far: scenario, schedule, specimen box, and the series,
/// frames and cells recorded up to the checkpoint, laid out as the finished run's record
/// (physics records in the same order, a treatment's before the fluid's). A resumed run's
/// outputs start from it and then stream like a fresh run's (`hotfrac resume`).
pub fn record_so_far(r: &Restored) -> RunRecord {
    let sc = &r.scene;
    let mut rec = RunRecord {
        scenario: r.scenario.name.clone(),
        schedule: r.schedule.clone(),
        specimen_box: sc.bounds,
        summary: Summary {
            scenario: r.scenario.name.clone(),
            ..Summary::default()
        },
        ..RunRecord::default()
    };
    if let Some(cond) = &sc.cond {
        let thermal = cond.record_so_far();
        rec.series = thermal.series.clone();
        rec.frames = thermal.frames.clone();
        rec.physics = vec![thermal];
        return rec;
    }
    rec.physics = sc.treat.iter().map(TreatState::record_so_far).collect();
    if let Some(m) = &sc.fluid_measure {
        rec.series = m.series.clone();
        rec.frames = m.frames.clone();
        rec.physics.push(PhysicsRecord {
            cells: m.cells.clone(),
            ..PhysicsRecord::new(FLUID, RecordClock::Mechanical)
        });
    } else if let Some(lab) = &sc.lab {
        rec.series = lab.series.clone();
        rec.frames = lab.frames.clone();
    }
    rec
}

fn validate(s: &Scenario) -> Result<(), CouplerError> {
    s.validate().map_err(|e| {
        CouplerError::Setup(
            e.iter()
                .map(|e| e.to_string())
                .collect::<Vec<_>>()
                .join("; "),
        )
    })
}

fn resume_here(
    r: Restored,
    obs: &mut dyn Observer,
    ctl: &mut dyn Checkpointer,
) -> Result<RunRecord, CouplerError> {
    let Restored {
        scenario,
        schedule: lines,
        mut position,
        scene,
    } = r;
    let t_setup = Instant::now();
    validate(&scenario)?;
    let schedule = Schedule::for_scenario(&scenario);
    if schedule.lines() != lines {
        return Err(CouplerError::Setup(format!(
            "the checkpoint's schedule is not the one this program builds for its scenario \
             (written by another version?): checkpoint `{}`, now `{}`",
            lines.join(" | "),
            schedule.lines().join(" | ")
        )));
    }
    if scene.world.particles.len() != scene.world.particles.pos.len() {
        return Err(CouplerError::Setup(
            "the checkpoint's particle set is inconsistent".into(),
        ));
    }
    let bounds = scene.bounds;
    let mut scene = Scene::restore(&scenario, scene, obs);
    let mut stages = all_stages();
    // The set-up of a resumed run: restoring the scene and rebuilding its pipeline.
    let setup = t_setup.elapsed().as_secs_f64();
    let outcome = run_schedule_from(&schedule, &mut stages, &mut scene, &mut position, true, ctl)?;
    ctl.finished(state_hash(&scene));
    finish(
        &scenario,
        &schedule,
        scene,
        outcome,
        (setup, position.wall_seconds),
        bounds,
    )
}

fn run_here(
    s: &Scenario,
    packing: &Packing,
    schedule: &Schedule,
    obs: &mut dyn Observer,
    ctl: &mut dyn Checkpointer,
    mut stages: Vec<Box<dyn crate::CouplingStage>>,
) -> Result<RunRecord, CouplerError> {
    let t_setup = Instant::now();
    validate(s)?;
    let b = packing.bounds;
    // An injection scene's borehole is cut at the centre of the specimen (MODEL §1).
    let cut;
    let (packing, borehole) = match &s.test {
        LabTest::Injection(inj) => {
            let centre = Vec2::new(0.5 * (b[0] + b[2]), 0.5 * (b[1] + b[3]));
            let mut p = packing.clone();
            p.cut_disc(centre, inj.borehole_radius_m);
            cut = p;
            (
                &cut,
                Some(Borehole {
                    centre,
                    radius: inj.borehole_radius_m,
                }),
            )
        }
        _ => (packing, None),
    };
    let initial = initial_walls(s);
    let world = world_from_packing(packing, &s.material, &s.integration, initial)?;
    let pipe = MechanicsPipeline::new(&world);
    let mut scene = Scene::new(s, b, world, pipe, obs);
    scene.borehole = borehole;
    if let LabTest::Conductivity(k) = &s.test {
        let h = s
            .heat
            .as_ref()
            .ok_or_else(|| CouplerError::Setup("the conductivity test needs `heat`".into()))?;
        // Fills the contact list (the network includes touching contacts); no step is taken.
        scene.pipe.update_time_step(&mut scene.world);
        let mut th = ThermalRun::new(&scene.world, h, s.seed, k.initial_c);
        let cond = CondState::new(&scene.world, &mut th, k);
        cond.report_frames(&mut *scene.obs);
        scene.cond = Some(cond);
        scene.heat = Some(th);
    } else {
        if !matches!(s.test, LabTest::Injection(_) | LabTest::Permeability(_)) {
            scene.lab = Some(LabState::new(s, &scene.world, b));
        }
        if let (Some(h), Some(tr)) = (&s.heat, &s.treatment) {
            // The network includes touching contacts: fill the contact list first.
            scene.pipe.update_time_step(&mut scene.world);
            let th = ThermalRun::new(&scene.world, h, s.seed, ROOM_TEMPERATURE_C);
            let treat = TreatState::new(&scene.world, &th, tr, b);
            treat.report_frames(&mut *scene.obs);
            scene.treat = Some(treat);
            scene.heat = Some(th);
        } else if let (Some(h), LabTest::Injection(_)) = (&s.heat, &s.test) {
            // An injection at room temperature with heat: the rock starts at 25 °C.
            scene.pipe.update_time_step(&mut scene.world);
            scene.heat = Some(ThermalRun::new(&scene.world, h, s.seed, ROOM_TEMPERATURE_C));
        }
    }
    let setup = t_setup.elapsed().as_secs_f64();
    let mut position = ExecPosition::default();
    let outcome = run_schedule_from(schedule, &mut stages, &mut scene, &mut position, false, ctl)?;
    ctl.finished(state_hash(&scene));
    finish(
        s,
        schedule,
        scene,
        outcome,
        (setup, position.wall_seconds),
        b,
    )
}

/// FNV-1a over 64-bit words.
struct Fnv(u64);

impl Fnv {
    fn word(&mut self, v: u64) {
        for b in v.to_le_bytes() {
            self.0 ^= b as u64;
            self.0 = self.0.wrapping_mul(0x100_0000_01b3);
        }
    }
    fn real(&mut self, v: Real) {
        self.word(v.to_bits());
    }
    fn reals(&mut self, v: &[Real]) {
        self.word(v.len() as u64);
        v.iter().for_each(|&x| self.real(x));
    }
    fn vecs(&mut self, v: &[Vec2]) {
        self.word(v.len() as u64);
        v.iter().for_each(|x| {
            self.real(x.x);
            self.real(x.y);
        });
    }
}

/// A hash of the physical state of a scene (FNV-1a over the bits): the particles' kinematics,
/// forces, radii, factors and stresses; the live bonds and the contacts that carry a force or
/// history, by pair; the walls; the clocks and the energy account; the cracks; the
/// temperatures and the heat account; the domains' pressures and volumes and the fluid
/// account. Two runs with the same hash are in the same state to the bit (dead bonds and idle
/// contact candidates, which neighbour rebuilds add and drop, are left out).
pub fn state_hash(scene: &Scene) -> u64 {
    let mut h = Fnv(0xcbf2_9ce4_8422_2325);
    let w = &scene.world;
    let p = &w.particles;
    h.vecs(&p.pos);
    h.vecs(&p.vel);
    h.reals(&p.rot);
    h.reals(&p.ang_vel);
    h.vecs(&p.force);
    h.reals(&p.torque);
    h.reals(&p.radius);
    h.reals(&p.stiffness_factor);
    h.reals(&p.strength_factor);
    p.stress.iter().flatten().for_each(|&x| h.real(x));
    let b = &w.bonds;
    for k in (0..b.len()).filter(|&k| b.state[k].alive) {
        let st = &b.state[k];
        h.word((b.i[k] as u64) << 32 | b.j[k] as u64);
        for v in [
            st.us, st.theta, st.fn_, st.fs, st.m, st.un_prev, st.energy, st.damage,
        ] {
            h.real(v);
        }
    }
    let c = &w.contacts;
    for k in 0..c.len() {
        let st = &c.state[k];
        if st.overlap > 0.0 || st.fn_ != 0.0 || st.fs != 0.0 {
            h.word((c.i[k] as u64) << 32 | c.j[k] as u64);
            for v in [st.fs, st.fn_, st.overlap, st.energy, st.gap] {
                h.real(v);
            }
        }
    }
    for wl in &w.walls.walls {
        for v in [wl.position, wl.velocity, wl.force, wl.displacement] {
            h.real(v);
        }
    }
    h.real(w.time);
    h.real(w.dt);
    w.energy.terms().iter().for_each(|&v| h.real(v));
    h.word(w.step);
    h.word(w.cracks.len() as u64);
    for cr in &w.cracks {
        h.real(cr.time);
        h.word((cr.i as u64) << 32 | cr.j as u64);
    }
    if let Some(th) = &scene.heat {
        h.reals(&th.state.temperature);
        h.real(th.state.time);
        h.real(th.account.current);
        h.real(th.account.boundary_in);
    }
    if let Some(f) = &scene.fluid {
        let d = f.hyd.domains();
        for s in 0..d.slots() as u32 {
            if d.is_domain(s) {
                h.word(s as u64);
                h.real(f.hyd.pressure(s));
                h.real(f.hyd.fluid_volume(s));
            }
        }
        h.real(f.hyd.time());
        let a = f.hyd.account();
        h.real(a.balance_error());
    }
    h.0
}

/// Assemble the record and refuse a summary with a non-finite number in it.
fn finish(
    s: &Scenario,
    schedule: &Schedule,
    scene: Scene,
    outcome: Outcome,
    times: (Real, Real),
    bounds: [Real; 4],
) -> Result<RunRecord, CouplerError> {
    let rec = assemble(s, schedule, scene, outcome, times, bounds);
    crate::finite::check_summary(&rec.summary)?;
    crate::finite::check_required(&rec.summary, s)?;
    Ok(rec)
}

fn assemble(
    s: &Scenario,
    schedule: &Schedule,
    mut scene: Scene,
    outcome: Outcome,
    (setup, wall): (Real, Real),
    bounds: [Real; 4],
) -> RunRecord {
    let mut stages = vec![StageCount {
        stage: "setup".into(),
        runs: 1,
        seconds: setup,
    }];
    stages.extend(outcome.counters.counts());
    let common = Summary {
        scenario: s.name.clone(),
        seed: s.seed,
        test: s.test.kind().into(),
        particles: scene.world.particles.len(),
        bonds: scene.world.bonds.installed,
        wall_seconds: wall,
        threads: rayon::current_num_threads(),
        heat_balance_error: scene.heat.as_ref().map(|th| th.account.balance_error()),
        stop_reason: outcome.stop_reason,
        stages,
        ..Default::default()
    };
    if let Some(cond) = scene.cond.take() {
        let th = scene.heat.as_mut().expect("a conductivity scene has heat");
        let stable = th.solver.stable_step(&th.state, &th.links);
        let w = &scene.world;
        let steps = cond.steps;
        let summary = Summary {
            steps,
            dt_s: cond.dt,
            dt_stable_s: stable,
            simulated_time_s: th.state.time,
            particle_steps_per_second: steps as Real * w.particles.len() as Real / wall.max(1e-9),
            conductivity_w_mk: cond.conductivity,
            stop_reason: match &s.test {
                LabTest::Conductivity(k) => format!("{} s of conduction", k.duration_s),
                _ => common.stop_reason.clone(),
            },
            ..common
        };
        let thermal = cond.finish(w, th);
        return RunRecord {
            scenario: s.name.clone(),
            schedule: schedule.lines(),
            series: thermal.series.clone(),
            frames: thermal.frames.clone(),
            cracks: Vec::new(),
            specimen_box: bounds,
            summary,
            physics: vec![thermal],
        };
    }
    let w = &scene.world;
    let thermal = scene.treat.take().map(TreatState::into_record);
    if let (Some(fluid), Some(m)) = (scene.fluid.take(), scene.fluid_measure.take()) {
        let a = fluid.hyd.account();
        let mut summary = Summary {
            steps: w.step,
            dt_s: w.dt,
            dt_stable_s: scene.dt_stable,
            simulated_time_s: fluid.hyd.time(),
            particle_steps_per_second: w.particle_steps() as Real / wall.max(1e-9),
            energy_balance_error: w.energy.balance_error(),
            cracks_tensile: w
                .cracks
                .iter()
                .filter(|c| c.mode == hotfrac_core::record::CrackMode::Tensile)
                .count(),
            cracks_shear: w
                .cracks
                .iter()
                .filter(|c| c.mode == hotfrac_core::record::CrackMode::Shear)
                .count(),
            thermal_cracks: w
                .cracks
                .iter()
                .filter(|c| c.cause == CrackCause::Thermal)
                .count(),
            hydraulic_cracks: w
                .cracks
                .iter()
                .filter(|c| c.cause == CrackCause::Hydraulic)
                .count(),
            cooling_cracks: w
                .cracks
                .iter()
                .filter(|c| c.cause == CrackCause::Cooling)
                .count(),
            load_cracks: w
                .cracks
                .iter()
                .filter(|c| c.cause == CrackCause::Mechanical)
                .count(),
            treatment_temperature_c: s.treatment.as_ref().map(|t| t.target_c),
            treatment_rate_c_per_min: s.treatment.as_ref().map(|t| t.rate_c_per_min),
            fluid_balance_error: Some(a.balance_error()),
            ..common
        };
        if let (Some(h), Some(th)) = (fluid.heat.as_ref(), scene.heat.as_ref()) {
            let mut h = h.clone();
            h.refresh(th);
            let t = &th.state.temperature;
            summary.heat_balance_error = Some(h.account.balance_error());
            summary.fluid_heat_to_rock_j = Some(h.account.to_rock);
            summary.injected_heat_j = Some(h.account.injected);
            summary.borehole_wall_mean_c = h
                .wall_mean(&h.start_temperature)
                .zip(h.wall_mean(t))
                .map(|(a, b)| [a, b]);
            summary.borehole_wall_min_c = h.wall_min(t);
        }
        match &s.test {
            LabTest::Injection(_) => {
                summary.peak_borehole_pressure_mpa = Some(m.peak.0 * 1e-6);
                summary.stabilised_pressure_mpa = m.stabilised.map(|p| p * 1e-6);
                summary.breakdown_pressure_mpa = m.broke_down.then_some(m.peak.0 * 1e-6);
                summary.injected_volume_m3 = Some(a.injected);
                summary.borehole_volume_m3 = m.borehole_volume0;
            }
            LabTest::Permeability(k) => {
                let b = bounds;
                let density = fluid.hyd.params.density_kg_m3;
                if let Some((kh, qin, qout)) = m.conductivity(
                    b[3] - b[1],
                    b[2] - b[0],
                    (k.bottom_pressure_pa - k.top_pressure_pa).abs(),
                    density,
                ) {
                    summary.hydraulic_conductivity_m_s = Some(kh);
                    summary.steady_flow_in_out_m3_s = Some([qin, qout]);
                }
            }
            _ => {}
        }
        // The last state as a frame and its domains (the maps of the end state).
        let temps = scene
            .heat
            .as_ref()
            .map(|th| th.state.temperature.as_slice());
        let (mut frames, mut cells) = (m.frames, m.cells);
        if frames.last().is_none_or(|f| f.step != w.step) {
            frames.push(crate::measure::frame_of(w, temps));
            cells.push(crate::injection::domain_cells(&fluid, w));
        }
        let fluid_record = PhysicsRecord {
            cells,
            ..PhysicsRecord::new(FLUID, RecordClock::Mechanical)
        };
        let mut physics: Vec<PhysicsRecord> = thermal.into_iter().collect();
        physics.push(fluid_record);
        return RunRecord {
            scenario: s.name.clone(),
            schedule: schedule.lines(),
            series: m.series,
            frames,
            cracks: crate::lab::crack_rows(w),
            specimen_box: bounds,
            summary,
            physics,
        };
    }
    let mut lab = scene.lab.take().expect("a lab scene has a lab state");
    let (cracks, lab_summary) = lab.finish(s, w);
    let summary = Summary {
        steps: w.step,
        dt_s: w.dt,
        dt_stable_s: scene.dt_stable,
        simulated_time_s: w.time,
        particle_steps_per_second: w.particle_steps() as Real / wall.max(1e-9),
        energy_balance_error: w.energy.balance_error(),
        treatment_temperature_c: s.treatment.as_ref().map(|t| t.target_c),
        treatment_rate_c_per_min: s.treatment.as_ref().map(|t| t.rate_c_per_min),
        ..Summary {
            scenario: common.scenario,
            seed: common.seed,
            test: common.test,
            particles: common.particles,
            bonds: common.bonds,
            wall_seconds: common.wall_seconds,
            threads: common.threads,
            heat_balance_error: common.heat_balance_error,
            stop_reason: common.stop_reason,
            stages: common.stages,
            ..lab_summary
        }
    };
    RunRecord {
        scenario: s.name.clone(),
        schedule: schedule.lines(),
        series: lab.series,
        frames: lab.frames,
        cracks,
        specimen_box: bounds,
        summary,
        physics: thermal.into_iter().collect(),
    }
}
