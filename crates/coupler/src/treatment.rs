//! Staged thermal treatments (MODEL §6, paper §4 and §6).
//!
//! A furnace heats the specimen's outer particles from 25 °C to the target at a real rate
//! (°C/min), holds the target until every particle is within the soak tolerance, and cools
//! back to 25 °C at the same rate. The thermal clock runs in real time; one tick is one
//! furnace increment of `increment_c`, and the schedule runs four stages at every tick:
//!
//! 1. **heat** ([`TreatState::heat`]): the furnace particles follow the ramp (or hold), the
//!    heat advances over the increment (Eq. 23–24);
//! 2. **temperature** ([`TreatState::apply_temperatures`]): the new temperatures reach the rock
//!    (Eq. 8–11, [`ThermoLaws`](crate::thermo::ThermoLaws)) over a ramp of mechanical steps;
//! 3. **relax** ([`TreatState::relax`]): the mechanics relax until the unbalanced-force ratio
//!    falls below the tolerance (quasi-static); the conduction network follows the bonds;
//! 4. **measure** ([`TreatState::measure`]): a row of the thermal series and the stage report
//!    (Fourier number κ t / L², increments, mechanical steps).
//!
//! A `cycled` treatment (MODEL §6, PFC-style thermal cycling) has no relax stage: the
//! temperature stage spends exactly the increment's share of a fixed budget of N mechanical
//! steps per minute of furnace time (the budget is cumulative: after t minutes of furnace
//! time ⌊N t⌋ steps have run) while the increment's temperatures reach the rock, and the
//! next increment starts from whatever dynamic state that left. A faster rate gives fewer
//! steps per °C (N / rate), so the thermal strains load the bonds dynamically: the rate effect
//! of this mode is a time-scale effect of the model, not a gradient effect.
//!
//! Bonds that break during the treatment are thermal cracks (the coupler sets the crack cause;
//! they get the extra gap of Eq. 12); they are counted before any loading starts.

use crate::error::CouplerError;
use crate::measure::temperature_frame;
use crate::progress::{Observer, Progress};
use crate::thermal::{ThermalRun, THERMAL_PART};
use crate::thermo::build_links;
use hotfrac_core::record::{
    CrackCause, ParticleFrame, PhysicsRecord, RecordClock, ScalarSeries, TreatmentStageReport,
    THERMAL,
};
use hotfrac_core::{Real, ROOM_TEMPERATURE_C};
use hotfrac_heat::{Boundary, StepReport};
use hotfrac_mechanics::{MechanicsPipeline, MechanicsWorld, Motion};
use hotfrac_scenario::{Treatment, TreatmentMechanics};

/// Columns of the thermal series.
pub const THERMAL_COLUMNS: &[(&str, &str)] = &[
    ("time_s", "s (real thermal-clock time)"),
    ("furnace_c", "°C (temperature of the outer particles)"),
    ("mean_c", "°C"),
    ("min_c", "°C"),
    ("max_c", "°C"),
    ("thermal_cracks", "1 (cumulative)"),
    (
        "relax_steps",
        "1 (mechanical steps of this increment's relaxation)",
    ),
    (
        "unbalanced_ratio",
        "1 (mean |resultant| / mean pair force, at the end)",
    ),
    ("heat_steps", "1 (explicit heat steps of this increment)"),
    ("heat_balance_error", "1 (relative)"),
];

/// Mechanical steps between two applications of an increment's temperature ramp.
pub const RAMP_EVERY: u64 = 25;
/// Ramp length per particle diameter across the specimen's longer side, mechanical steps: an
/// increment reaches the rock over about one settling time of the specimen (measured: 1000
/// steps on 25 × 50 mm make 20 and 40 °C increments agree within 4 % in UCS and 1 % in E,
/// where an instant jump gave 149 against 224 MPa).
pub const RAMP_STEPS_PER_DIAMETER: Real = 25.0;

/// Mechanical steps between two checks of the unbalanced-force ratio.
pub const RELAX_CHECK_EVERY: u64 = 25;

/// Soak and final-cooling holds allowed before a stage gives up waiting for uniformity.
pub const MAX_SOAK_CHUNKS: u32 = 400;

/// Mean |resultant force| over free particles divided by the mean force magnitude of the
/// loaded pairs (bonds and contacts): PFC's mean unbalanced-force ratio. 0 when no pair
/// carries force.
pub fn unbalanced_ratio(w: &MechanicsWorld) -> Real {
    let p = &w.particles;
    let (mut fsum, mut nf) = (0.0, 0usize);
    for i in 0..p.len() {
        if p.motion[i] == Motion::Free {
            fsum += p.force[i].length();
            nf += 1;
        }
    }
    let (mut psum, mut np) = (0.0, 0usize);
    for s in w.bonds.state.iter().filter(|s| s.alive) {
        let f = s.fn_.hypot(s.fs);
        if f > 0.0 {
            psum += f;
            np += 1;
        }
    }
    for s in &w.contacts.state {
        let f = s.fn_.hypot(s.fs);
        if f > 0.0 {
            psum += f;
            np += 1;
        }
    }
    if nf == 0 || np == 0 || psum <= 0.0 {
        return 0.0;
    }
    (fsum / nf as Real) / (psum / np as Real)
}

/// Step the mechanics until the unbalanced-force ratio is below `tolerance` (checked every
/// [`RELAX_CHECK_EVERY`] steps) or `max_steps` ran. Returns (steps, final ratio, converged).
pub fn relax(
    w: &mut MechanicsWorld,
    pipe: &mut MechanicsPipeline,
    tolerance: Real,
    max_steps: u64,
) -> Result<(u64, Real, bool), CouplerError> {
    let mut k = 0u64;
    let mut ratio = Real::INFINITY;
    while k < max_steps {
        pipe.step(w)?;
        k += 1;
        if k.is_multiple_of(RELAX_CHECK_EVERY) || k == max_steps {
            ratio = unbalanced_ratio(w);
            if ratio < tolerance {
                return Ok((k, ratio, true));
            }
        }
    }
    Ok((k, ratio, false))
}

/// The outer particles the furnace heats: those whose surface lies within one maximum radius
/// of the specimen's bounding box `[xmin, ymin, xmax, ymax]`.
pub fn furnace_particles(w: &MechanicsWorld, b: [Real; 4]) -> Vec<u32> {
    let p = &w.particles;
    let rmax = p.radius0.iter().fold(0.0, |a: Real, &r| a.max(r));
    (0..p.len())
        .filter(|&i| {
            let (x, y, r) = (p.pos[i].x, p.pos[i].y, p.radius0[i]);
            let d = (x - r - b[0])
                .min(b[2] - x - r)
                .min(y - r - b[1])
                .min(b[3] - y - r);
            d < rmax
        })
        .map(|i| i as u32)
        .collect()
}

fn stats(t: &[Real]) -> (Real, Real, Real) {
    let n = t.len().max(1) as Real;
    let mean = t.iter().sum::<Real>() / n;
    let lo = t.iter().fold(Real::INFINITY, |a, &b| a.min(b));
    let hi = t.iter().fold(Real::NEG_INFINITY, |a, &b| a.max(b));
    (mean, lo, hi)
}

/// The increment of the thermal clock in progress (filled by the stages in turn).
#[derive(Clone, Copy, Debug, Default, serde::Serialize, serde::Deserialize)]
struct Increment {
    to: Real,
    duration: Real,
    heat: StepReport,
    steps: u64,
    ratio: Real,
    converged: bool,
}

/// The furnace treatment's state: furnace set, thermal series, stage reports.
#[derive(serde::Serialize, serde::Deserialize)]
pub struct TreatState {
    tr: Treatment,
    furnace: Vec<u32>,
    series: ScalarSeries,
    kappa: Real,
    length: Real,
    /// Furnace temperature now, °C.
    pub furnace_c: Real,
    /// The temperatures last applied to the rock.
    t_applied: Vec<Real>,
    /// Applications of each increment's ramp.
    ramp_applications: u64,
    stages: Vec<TreatmentStageReport>,
    frames: Vec<ParticleFrame>,
    cracks_at_phase_start: usize,
    current: Increment,
    /// Furnace (thermal-clock) time of the increments run so far, min.
    furnace_minutes: Real,
    /// Mechanical steps a cycled treatment spent so far.
    cycled_steps: u64,
}

impl TreatState {
    /// The treatment of the free specimen `w` (packing box `bounds`) with the heat state
    /// `th`: the furnace particles, the Fourier length and the ramp length.
    pub fn new(w: &MechanicsWorld, th: &ThermalRun, tr: &Treatment, bounds: [Real; 4]) -> Self {
        let furnace = furnace_particles(w, bounds);
        let kappa = th.diffusivity(w.material.density);
        let length = 0.5 * (bounds[2] - bounds[0]).min(bounds[3] - bounds[1]);
        let frames = vec![temperature_frame(w, &th.state.temperature, th.state.time)];
        let p = &w.particles;
        let d_mean = 2.0 * p.radius0.iter().sum::<Real>() / p.len().max(1) as Real;
        let across = (bounds[2] - bounds[0]).max(bounds[3] - bounds[1]) / d_mean.max(1e-12);
        let ramp_applications = ((RAMP_STEPS_PER_DIAMETER * across) / RAMP_EVERY as Real)
            .ceil()
            .max(8.0) as u64;
        Self {
            tr: tr.clone(),
            furnace,
            series: ScalarSeries::new(THERMAL_COLUMNS),
            kappa,
            length,
            furnace_c: ROOM_TEMPERATURE_C,
            t_applied: th.state.temperature.clone(),
            ramp_applications,
            stages: Vec::new(),
            frames,
            cracks_at_phase_start: 0,
            current: Increment::default(),
            furnace_minutes: 0.0,
            cycled_steps: 0,
        }
    }

    /// Mechanical steps a cycled treatment spent so far (0 for a quasi-static one).
    pub fn cycled_steps(&self) -> u64 {
        self.cycled_steps
    }

    /// Furnace (thermal-clock) time of the increments measured so far, min.
    pub fn furnace_minutes(&self) -> Real {
        self.furnace_minutes
    }

    /// The budget of a cycled treatment after `minutes` of furnace time: ⌊N t⌋ steps (with a
    /// relative allowance of 1e-12 for the round-off of summed increment durations).
    fn cycled_budget(n: Real, minutes: Real) -> u64 {
        (n * minutes * (1.0 + 1e-12)).floor() as u64
    }

    fn thermal_cracks(w: &MechanicsWorld) -> usize {
        w.cracks
            .iter()
            .filter(|c| c.cause == CrackCause::Thermal)
            .count()
    }

    /// A furnace phase starts: its stage report exists; thermal cracks are counted from here.
    pub fn begin_phase(&mut self, w: &MechanicsWorld, report: &str) {
        if !self.stages.iter().any(|s| s.name == report) {
            self.stages.push(TreatmentStageReport {
                name: report.into(),
                ..Default::default()
            });
        }
        self.cracks_at_phase_start = Self::thermal_cracks(w);
    }

    /// A furnace phase ended: its cracks go to its report; a hold (soak) stores a frame
    /// (reported to `obs`).
    pub fn end_phase(
        &mut self,
        w: &MechanicsWorld,
        th: &ThermalRun,
        report: &str,
        hold: bool,
        obs: &mut dyn Observer,
    ) {
        let cracks = Self::thermal_cracks(w) - self.cracks_at_phase_start;
        self.report_mut(report).cracks += cracks;
        if hold {
            let frame = temperature_frame(w, &th.state.temperature, th.state.time);
            obs.frame(THERMAL_PART, &frame);
            self.frames.push(frame);
        }
    }

    /// Report the frames recorded so far (the start frame of [`TreatState::new`]) to `obs`.
    pub fn report_frames(&self, obs: &mut dyn Observer) {
        for f in &self.frames {
            obs.frame(THERMAL_PART, f);
        }
    }

    fn report_mut(&mut self, name: &str) -> &mut TreatmentStageReport {
        let k = self
            .stages
            .iter()
            .position(|s| s.name == name)
            .expect("begin_phase created the report");
        &mut self.stages[k]
    }

    /// The hold or ramp rule of the phase: whether the furnace reached `to_c`.
    pub fn furnace_reached(&self, to_c: Real) -> bool {
        (self.furnace_c - to_c).abs() <= 1e-9
    }

    /// Whether every particle is within `tolerance_c` of the furnace.
    pub fn soaked(&self, th: &ThermalRun, tolerance_c: Real) -> bool {
        let (_, lo, hi) = stats(&th.state.temperature);
        let target = self.furnace_c;
        (hi - target).abs().max((lo - target).abs()) <= tolerance_c
    }

    /// Heat stage: the furnace particles follow this increment's ramp towards `to_c` (or hold
    /// it), and the heat advances over the increment.
    pub fn heat(
        &mut self,
        th: &mut ThermalRun,
        to_c: Real,
        rate_c_per_min: Real,
        increment_c: Real,
        hold: bool,
    ) -> Result<(), CouplerError> {
        let rate_s = rate_c_per_min / 60.0;
        let from = self.furnace_c;
        let (to, duration) = if hold {
            (from, increment_c / rate_s)
        } else {
            let next = if to_c > from {
                (from + increment_c).min(to_c)
            } else {
                (from - increment_c).max(to_c)
            };
            (next, (next - from).abs() / rate_s)
        };
        let rate = if duration > 0.0 {
            (to - from) / duration
        } else {
            0.0
        };
        let start = th.state.time;
        for &i in &self.furnace {
            let b = if rate == 0.0 {
                Boundary::Fixed(to)
            } else {
                Boundary::Ramp {
                    from,
                    to,
                    rate_c_per_s: rate,
                    start_s: start,
                }
            };
            th.state.set_boundary(i as usize, b);
        }
        let rep = th.solver.advance_with(
            &mut th.state,
            &th.links,
            duration,
            &th.params,
            &th.scheme,
            &mut th.account,
        )?;
        self.current = Increment {
            to,
            duration,
            heat: rep,
            ..Default::default()
        };
        Ok(())
    }

    /// Temperature stage: the increment's temperature change reaches the rock gradually over
    /// `ramp_applications` applications, [`RAMP_EVERY`] mechanical steps apart. An instant
    /// jump of the radii would overshoot dynamically and damage bonds that a quasi-static path
    /// leaves intact, making the result depend on the increment size.
    ///
    /// Cycled (MODEL §6): the ramp spans the increment's share of the budget instead,
    /// ⌊N (t + Δt)⌋ − ⌊N t⌋ steps for the furnace time t before it and its duration Δt
    /// (minutes), applied every [`RAMP_EVERY`] steps (the last applications share the rest);
    /// then the conduction network follows the bonds, as the relax stage does in the
    /// quasi-static mode. Nothing waits for equilibrium.
    pub fn apply_temperatures(
        &mut self,
        th: &mut ThermalRun,
        w: &mut MechanicsWorld,
        pipe: &mut MechanicsPipeline,
    ) -> Result<(), CouplerError> {
        let t_new = th.state.temperature.clone();
        let mut t = vec![0.0; t_new.len()];
        match self.tr.mechanics {
            TreatmentMechanics::QuasiStatic => {
                let applications = self.ramp_applications;
                for a in 1..=applications {
                    let f = a as Real / applications as Real;
                    for ((v, o), n) in t.iter_mut().zip(&self.t_applied).zip(&t_new) {
                        *v = o + (n - o) * f;
                    }
                    th.laws.apply_affine(&t, w);
                    for _ in 0..RAMP_EVERY {
                        pipe.step(w)?;
                    }
                    self.current.steps += RAMP_EVERY;
                }
            }
            TreatmentMechanics::Cycled { steps_per_minute } => {
                let end = self.furnace_minutes + self.current.duration / 60.0;
                let total = Self::cycled_budget(steps_per_minute, end);
                let steps = total.saturating_sub(self.cycled_steps);
                let applications = steps.div_ceil(RAMP_EVERY).max(1);
                let mut done = 0u64;
                for a in 1..=applications {
                    let f = a as Real / applications as Real;
                    for ((v, o), n) in t.iter_mut().zip(&self.t_applied).zip(&t_new) {
                        *v = o + (n - o) * f;
                    }
                    // PFC-style: the radii change where the grains are and the mechanics
                    // must move them (no affine displacement), so the expansion and the
                    // contraction load the bonds dynamically when the steps per °C are few.
                    // (With the affine move a faster rate gave a stronger rock instead,
                    // docs/calibration.md, "Heating rate".)
                    th.laws.apply(&t, w);
                    // Steps 0..steps shared out evenly over the applications.
                    let upto = steps * a / applications;
                    for _ in done..upto {
                        pipe.step(w)?;
                    }
                    done = upto;
                }
                self.cycled_steps += steps;
                self.current.steps += steps;
                self.current.ratio = unbalanced_ratio(w);
                // No relaxation to converge: every increment ran its budget.
                self.current.converged = true;
                self.follow_bonds(th, w);
            }
        }
        self.t_applied = t_new;
        Ok(())
    }

    /// The conduction network follows the bonds; particles that lost every link join the
    /// furnace set.
    fn follow_bonds(&mut self, th: &mut ThermalRun, w: &MechanicsWorld) {
        build_links(w, th.params.conductivity_w_mk, &mut th.links);
        self.expose_isolated(th, w.particles.len());
    }

    /// Relax stage: the mechanics relax to the tolerance; the conduction network follows the
    /// bonds; particles that lost every link join the furnace set.
    pub fn relax(
        &mut self,
        th: &mut ThermalRun,
        w: &mut MechanicsWorld,
        pipe: &mut MechanicsPipeline,
    ) -> Result<(), CouplerError> {
        let (steps, ratio, ok) = relax(w, pipe, self.tr.relax_tolerance, self.tr.relax_max_steps)?;
        self.current.steps += steps;
        self.current.ratio = ratio;
        self.current.converged = ok;
        self.follow_bonds(th, w);
        Ok(())
    }

    /// Particles that lost every conduction link (grains broken loose) are exposed to the
    /// furnace air: they join the furnace set, so the soak can end.
    fn expose_isolated(&mut self, th: &ThermalRun, n: usize) {
        let mut linked = vec![false; n];
        for k in 0..th.links.len() {
            linked[th.links.i[k] as usize] = true;
            linked[th.links.j[k] as usize] = true;
        }
        let mut furnace = vec![false; n];
        for &i in &self.furnace {
            furnace[i as usize] = true;
        }
        for i in 0..n {
            if !linked[i] && !furnace[i] {
                self.furnace.push(i as u32);
            }
        }
    }

    /// Measure stage: the increment ends; a row of the thermal series, the stage report.
    pub fn measure(
        &mut self,
        th: &ThermalRun,
        w: &MechanicsWorld,
        report: &str,
        phase: &'static str,
        obs: &mut dyn Observer,
    ) {
        let inc = self.current;
        self.furnace_c = inc.to;
        self.furnace_minutes += inc.duration / 60.0;
        let (kappa, length) = (self.kappa, self.length);
        let stage = self.report_mut(report);
        stage.duration_s += inc.duration;
        stage.fourier_number = kappa * stage.duration_s / (length * length);
        stage.increments += 1;
        stage.mechanical_steps += inc.steps;
        stage.max_steps_per_increment = stage.max_steps_per_increment.max(inc.steps);
        stage.unconverged_increments += (!inc.converged) as u64;
        stage.heat_steps += inc.heat.steps;
        let (mean, lo, hi) = stats(&th.state.temperature);
        let cracks = Self::thermal_cracks(w);
        self.series.push(vec![
            th.state.time,
            inc.to,
            mean,
            lo,
            hi,
            cracks as Real,
            inc.steps as Real,
            inc.ratio,
            inc.heat.steps as Real,
            th.account.balance_error(),
        ]);
        obs.row(THERMAL_PART, &self.series);
        obs.progress(&Progress {
            phase,
            step: w.step,
            max_steps: 0,
            time_s: th.state.time,
            stress_mpa: 0.0,
            peak_mpa: 0.0,
            strain: 0.0,
            cracks,
            furnace_c: Some(inc.to),
        });
    }

    /// The record of the treatment so far (a resumed run's outputs start from it).
    pub fn record_so_far(&self) -> PhysicsRecord {
        PhysicsRecord {
            series: self.series.clone(),
            stages: self.stages.clone(),
            frames: self.frames.clone(),
            ..PhysicsRecord::new(THERMAL, RecordClock::Thermal)
        }
    }

    /// The record of the treatment (the `thermal` physics record, on the thermal clock).
    pub fn into_record(self) -> PhysicsRecord {
        PhysicsRecord {
            series: self.series,
            stages: self.stages,
            frames: self.frames,
            ..PhysicsRecord::new(THERMAL, RecordClock::Thermal)
        }
    }
}
