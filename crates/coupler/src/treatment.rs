//! Staged thermal treatments (MODEL §6, paper §4 and §6).
//!
//! A furnace heats the specimen's outer particles from 25 °C to the target at a real rate
//! (°C/min), holds the target until every particle is within the soak tolerance, and cools
//! back to 25 °C at the same rate. The thermal clock runs in real time with its own explicit
//! step; after every furnace increment of `increment_c` the temperatures are applied to the
//! rock (Eq. 8–11, [`ThermoLaws`]) and the mechanics relax until the unbalanced-force ratio
//! falls below the tolerance (quasi-static). Every increment is a row of the thermal series;
//! every stage reports its Fourier number κ t / L², its increments and how many mechanical
//! steps they needed. Bonds that break during the treatment are thermal cracks (and get the
//! extra gap of Eq. 12); they are counted before any loading starts.

use crate::lab::{Observer, Progress};
use crate::thermo::{build_links, capacities, ThermoLaws};
use crate::CouplerError;
use hotfrac_core::record::{CrackCause, ParticleFrame, ScalarSeries, ThermalRecord, TreatmentStageReport};
use hotfrac_core::{Real, ROOM_TEMPERATURE_C};
use hotfrac_heat::{
    Boundary, ConductionLinks, HeatAccount, HeatScheme, HeatSolver, HeatState, ThermalParameters,
};
use hotfrac_mechanics::{MechanicsPipeline, MechanicsWorld, Motion};
use hotfrac_scenario::{HeatSettings, Treatment};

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

/// Soak and final-cooling chunks allowed before a stage gives up waiting for uniformity.
pub const MAX_SOAK_CHUNKS: u32 = 400;

/// The heat state of a scene and everything that advances it.
pub struct ThermalRun {
    /// Temperature laws and α_i.
    pub laws: ThermoLaws,
    /// Temperatures, capacities and boundaries.
    pub state: HeatState,
    /// The conduction network.
    pub links: ConductionLinks,
    /// The explicit solver.
    pub solver: HeatSolver,
    /// The heat account.
    pub account: HeatAccount,
    /// Conductivity, capacity and safety factor.
    pub params: ThermalParameters,
    /// Explicit or implicit stepping.
    pub scheme: HeatScheme,
}

impl ThermalRun {
    /// A uniform state at `initial_c` for `w`'s particles, with the network built from its
    /// current bonds and contacts.
    pub fn new(w: &MechanicsWorld, h: &HeatSettings, seed: u64, initial_c: Real) -> Self {
        let n = w.particles.len();
        let params = ThermalParameters {
            conductivity_w_mk: h.conductivity_w_mk,
            specific_heat_j_kgk: h.specific_heat_j_kgk,
            safety_factor: h.safety_factor,
        };
        let state = HeatState::new(vec![initial_c; n], capacities(w, h.specific_heat_j_kgk));
        let account = HeatAccount::new(&state);
        let mut links = ConductionLinks::default();
        build_links(w, h.conductivity_w_mk, &mut links);
        Self {
            laws: ThermoLaws::new(h, n, seed, initial_c),
            state,
            links,
            solver: HeatSolver::new(),
            account,
            params,
            scheme: h.scheme,
        }
    }

    /// Thermal diffusivity κ = k_t/(ρ c) of the input parameters, m²/s.
    pub fn diffusivity(&self, density: Real) -> Real {
        self.params.conductivity_w_mk / (density * self.params.specific_heat_j_kgk)
    }
}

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
        if k % RELAX_CHECK_EVERY == 0 || k == max_steps {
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

/// A particle snapshot with the temperature field.
pub fn temperature_frame(w: &MechanicsWorld, t: &[Real], time_s: Real) -> ParticleFrame {
    let p = &w.particles;
    ParticleFrame {
        time_s,
        step: w.step,
        x: p.pos.iter().map(|v| v.x).collect(),
        y: p.pos.iter().map(|v| v.y).collect(),
        radius: p.radius.clone(),
        fields: vec![("temperature_c".into(), t.to_vec())],
    }
}

fn stats(t: &[Real]) -> (Real, Real, Real) {
    let n = t.len().max(1) as Real;
    let mean = t.iter().sum::<Real>() / n;
    let lo = t.iter().fold(Real::INFINITY, |a, &b| a.min(b));
    let hi = t.iter().fold(Real::NEG_INFINITY, |a, &b| a.max(b));
    (mean, lo, hi)
}

struct Treat<'a> {
    w: &'a mut MechanicsWorld,
    pipe: &'a mut MechanicsPipeline,
    th: &'a mut ThermalRun,
    tr: &'a Treatment,
    furnace: Vec<u32>,
    series: ScalarSeries,
    kappa: Real,
    length: Real,
    furnace_c: Real,
    /// The temperatures last applied to the rock.
    t_applied: Vec<Real>,
    /// Applications of each increment's ramp.
    ramp_applications: u64,
    obs: &'a mut dyn Observer,
}

impl Treat<'_> {
    /// Particles that lost every conduction link (grains broken loose) are exposed to the
    /// furnace air: they join the furnace set, so the soak can end.
    fn expose_isolated(&mut self) {
        let n = self.w.particles.len();
        let mut linked = vec![false; n];
        for k in 0..self.th.links.len() {
            linked[self.th.links.i[k] as usize] = true;
            linked[self.th.links.j[k] as usize] = true;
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

    fn thermal_cracks(&self) -> usize {
        self.w.cracks.iter().filter(|c| c.cause == CrackCause::Thermal).count()
    }

    /// Advance the heat by `duration` with the furnace going from `from` to `to`, apply the
    /// temperatures and relax the mechanics.
    fn increment(
        &mut self,
        from: Real,
        to: Real,
        duration: Real,
        stage: &mut TreatmentStageReport,
        phase: &'static str,
    ) -> Result<(), CouplerError> {
        let rate = if duration > 0.0 {
            (to - from) / duration
        } else {
            0.0
        };
        let start = self.th.state.time;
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
            self.th.state.set_boundary(i as usize, b);
        }
        let th = &mut *self.th;
        let rep = th.solver.advance_with(
            &mut th.state,
            &th.links,
            duration,
            &th.params,
            &th.scheme,
            &mut th.account,
        )?;
        // The temperature change reaches the rock gradually over the first steps of the
        // relaxation (`ramp_applications` applications, RAMP_EVERY steps apart): an instant jump
        // of the radii would overshoot dynamically and damage bonds that a quasi-static path
        // leaves intact, making the result depend on the increment size.
        let t_new = th.state.temperature.clone();
        let mut ramp_steps = 0u64;
        let applications = self.ramp_applications;
        for a in 1..=applications {
            let f = a as Real / applications as Real;
            let t: Vec<Real> = self
                .t_applied
                .iter()
                .zip(&t_new)
                .map(|(o, n)| o + (n - o) * f)
                .collect();
            th.laws.apply_affine(&t, self.w);
            for _ in 0..RAMP_EVERY {
                self.pipe.step(self.w)?;
            }
            ramp_steps += RAMP_EVERY;
        }
        self.t_applied = t_new;
        let (relax_steps, ratio, ok) = relax(
            self.w,
            self.pipe,
            self.tr.relax_tolerance,
            self.tr.relax_max_steps,
        )?;
        let steps = ramp_steps + relax_steps;
        build_links(self.w, th.params.conductivity_w_mk, &mut th.links);
        self.expose_isolated();
        self.furnace_c = to;
        stage.duration_s += duration;
        stage.fourier_number = self.kappa * stage.duration_s / (self.length * self.length);
        stage.increments += 1;
        stage.mechanical_steps += steps;
        stage.max_steps_per_increment = stage.max_steps_per_increment.max(steps);
        stage.unconverged_increments += (!ok) as u64;
        stage.heat_steps += rep.steps;
        let (mean, lo, hi) = stats(&self.th.state.temperature);
        let cracks = self.thermal_cracks();
        self.series.push(vec![
            self.th.state.time,
            to,
            mean,
            lo,
            hi,
            cracks as Real,
            steps as Real,
            ratio,
            rep.steps as Real,
            self.th.account.balance_error(),
        ]);
        self.obs.progress(&Progress {
            phase,
            step: self.w.step,
            max_steps: 0,
            time_s: self.th.state.time,
            stress_mpa: 0.0,
            peak_mpa: 0.0,
            strain: 0.0,
            cracks,
            furnace_c: Some(to),
        });
        Ok(())
    }

    /// Ramp the furnace from its current temperature to `to` at the treatment rate.
    fn ramp(
        &mut self,
        to: Real,
        stage: &mut TreatmentStageReport,
        phase: &'static str,
    ) -> Result<(), CouplerError> {
        let rate = self.tr.rate_c_per_min / 60.0;
        let inc = self.tr.increment_c;
        while (self.furnace_c - to).abs() > 1e-9 {
            let from = self.furnace_c;
            let next = if to > from {
                (from + inc).min(to)
            } else {
                (from - inc).max(to)
            };
            self.increment(from, next, (next - from).abs() / rate, stage, phase)?;
        }
        Ok(())
    }

    /// Hold the furnace at its temperature until every particle is within the tolerance.
    fn soak(
        &mut self,
        stage: &mut TreatmentStageReport,
        phase: &'static str,
    ) -> Result<(), CouplerError> {
        let chunk = self.tr.increment_c / (self.tr.rate_c_per_min / 60.0);
        let target = self.furnace_c;
        for _ in 0..MAX_SOAK_CHUNKS {
            let (_, lo, hi) = stats(&self.th.state.temperature);
            if (hi - target).abs().max((lo - target).abs()) <= self.tr.soak_tolerance_c {
                return Ok(());
            }
            self.increment(target, target, chunk, stage, phase)?;
        }
        Ok(())
    }
}

/// Run the treatment on `w` (walls should be absent: the furnace heats a free specimen).
/// Thermal cracks are marked as such; the returned record holds the thermal series, the
/// stages and temperature snapshots (start, after the soak, end).
pub fn run_treatment(
    w: &mut MechanicsWorld,
    pipe: &mut MechanicsPipeline,
    th: &mut ThermalRun,
    tr: &Treatment,
    bounds: [Real; 4],
    obs: &mut dyn Observer,
) -> Result<ThermalRecord, CouplerError> {
    let furnace = furnace_particles(w, bounds);
    let kappa = th.diffusivity(w.material.density);
    let length = 0.5 * (bounds[2] - bounds[0]).min(bounds[3] - bounds[1]);
    let mut frames = vec![temperature_frame(w, &th.state.temperature, th.state.time)];
    w.crack_cause = CrackCause::Thermal;
    let t_applied = th.state.temperature.clone();
    let p = &w.particles;
    let d_mean = 2.0 * p.radius0.iter().sum::<Real>() / p.len().max(1) as Real;
    let across = (bounds[2] - bounds[0]).max(bounds[3] - bounds[1]) / d_mean.max(1e-12);
    let ramp_applications = ((RAMP_STEPS_PER_DIAMETER * across) / RAMP_EVERY as Real)
        .ceil()
        .max(8.0) as u64;
    let mut t = Treat {
        w,
        pipe,
        th,
        tr,
        furnace,
        series: ScalarSeries::new(THERMAL_COLUMNS),
        kappa,
        length,
        furnace_c: ROOM_TEMPERATURE_C,
        t_applied,
        ramp_applications,
        obs,
    };
    let new_stage = |name: &str| TreatmentStageReport {
        name: name.into(),
        ..Default::default()
    };
    let mut stages = Vec::new();
    let mut cracks_before = 0;
    let mut heat = new_stage("heat");
    t.ramp(tr.target_c, &mut heat, "heat")?;
    heat.cracks = t.thermal_cracks() - cracks_before;
    cracks_before += heat.cracks;
    stages.push(heat);
    let mut soak = new_stage("soak");
    t.soak(&mut soak, "soak")?;
    soak.cracks = t.thermal_cracks() - cracks_before;
    cracks_before += soak.cracks;
    stages.push(soak);
    frames.push(temperature_frame(
        t.w,
        &t.th.state.temperature,
        t.th.state.time,
    ));
    if tr.cool {
        let mut cool = new_stage("cool");
        t.ramp(ROOM_TEMPERATURE_C, &mut cool, "cool")?;
        t.soak(&mut cool, "cool")?;
        cool.cracks = t.thermal_cracks() - cracks_before;
        stages.push(cool);
        frames.push(temperature_frame(
            t.w,
            &t.th.state.temperature,
            t.th.state.time,
        ));
    }
    t.w.crack_cause = CrackCause::Mechanical;
    let series = t.series;
    Ok(ThermalRecord {
        series,
        stages,
        frames,
    })
}
