//! The lab tests (paper §3–4, MODEL §8): uniaxial and biaxial compression, direct tension.
//!
//! The runner walks the [`Schedule`]: for each phase, every step runs the stages whose cadence
//! divides the step count. Measured: axial stress from the loading wall (or the top grip),
//! axial strain from wall (grip) displacement, axial and lateral strain from sensor particles
//! (bands of particles at ¼ and ¾ of the height and width, the paper's E and ν), cracks by
//! mode, D_n/ω at peak (Eq. 28, Table 3) and the energy account.

use crate::schedule::{Schedule, Stage};
use crate::specimen::world_from_packing;
use crate::treatment::{run_treatment, ThermalRun};
use crate::CouplerError;
use hotfrac_core::record::{CrackMode, CrackRow, ParticleFrame, RunRecord, ScalarSeries, Summary};
use hotfrac_core::{Real, Vec2, ROOM_TEMPERATURE_C};
use hotfrac_mechanics::{MechanicsPipeline, MechanicsWorld, Motion, Side, WallControl};
use hotfrac_packing::Packing;
use hotfrac_scenario::{LabTest, Scenario};
use std::time::Instant;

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

/// Sensor particle groups.
#[derive(Clone, Debug, Default)]
pub struct Sensors {
    /// Particles of the lower axial band.
    pub bottom: Vec<u32>,
    /// Particles of the upper axial band.
    pub top: Vec<u32>,
    /// Particles of the left lateral band.
    pub left: Vec<u32>,
    /// Particles of the right lateral band.
    pub right: Vec<u32>,
    y0: Real,
    x0: Real,
}

fn mean_coord(w: &MechanicsWorld, ids: &[u32], y: bool) -> Real {
    if ids.is_empty() {
        return 0.0;
    }
    let s: Real = ids
        .iter()
        .map(|&i| {
            let p = w.particles.pos[i as usize];
            if y {
                p.y
            } else {
                p.x
            }
        })
        .sum();
    s / ids.len() as Real
}

impl Sensors {
    /// Bands at ¼ and ¾ of the height (axial) and width (lateral), a band being the particles
    /// whose centres lie within one maximum radius of the line, in the middle half of the
    /// other direction.
    pub fn new(w: &MechanicsWorld, bounds: [Real; 4]) -> Self {
        let rmax = w.particles.radius0.iter().fold(0.0, |a: Real, &b| a.max(b));
        let (x0, y0, x1, y1) = (bounds[0], bounds[1], bounds[2], bounds[3]);
        let (wd, ht) = (x1 - x0, y1 - y0);
        let mut s = Sensors::default();
        for (i, p) in w.particles.pos.iter().enumerate() {
            let i = i as u32;
            let mid_x = (p.x - (x0 + 0.5 * wd)).abs() < 0.25 * wd;
            let mid_y = (p.y - (y0 + 0.5 * ht)).abs() < 0.25 * ht;
            if mid_x && (p.y - (y0 + 0.25 * ht)).abs() < rmax {
                s.bottom.push(i);
            }
            if mid_x && (p.y - (y0 + 0.75 * ht)).abs() < rmax {
                s.top.push(i);
            }
            if mid_y && (p.x - (x0 + 0.25 * wd)).abs() < rmax {
                s.left.push(i);
            }
            if mid_y && (p.x - (x0 + 0.75 * wd)).abs() < rmax {
                s.right.push(i);
            }
        }
        s.y0 = mean_coord(w, &s.top, true) - mean_coord(w, &s.bottom, true);
        s.x0 = mean_coord(w, &s.right, false) - mean_coord(w, &s.left, false);
        s
    }

    /// (axial strain, compression positive; lateral strain, extension positive).
    pub fn strains(&self, w: &MechanicsWorld) -> (Real, Real) {
        let dy = mean_coord(w, &self.top, true) - mean_coord(w, &self.bottom, true);
        let dx = mean_coord(w, &self.right, false) - mean_coord(w, &self.left, false);
        let ea = if self.y0 > 0.0 {
            -(dy - self.y0) / self.y0
        } else {
            0.0
        };
        let el = if self.x0 > 0.0 {
            (dx - self.x0) / self.x0
        } else {
            0.0
        };
        (ea, el)
    }
}

const COLUMNS: &[(&str, &str)] = &[
    ("time_s", "s"),
    ("step", "1"),
    ("axial_strain", "1 (wall based, compression positive)"),
    ("axial_stress_mpa", "MPa (compression positive)"),
    (
        "lateral_stress_mpa",
        "MPa (compression positive; mean of lateral walls)",
    ),
    ("sensor_axial_strain", "1 (compression positive)"),
    ("sensor_lateral_strain", "1 (extension positive)"),
    ("kinetic_j", "J/m"),
    ("strain_energy_j", "J/m"),
    ("damping_j", "J/m"),
    ("friction_j", "J/m"),
    ("bond_fracture_j", "J/m"),
    ("external_work_j", "J/m"),
    ("cracks_tensile", "1"),
    ("cracks_shear", "1"),
    ("energy_balance_error", "1 (relative)"),
    ("loading", "1 during the loading phase, 0 before"),
];

struct Lab<'a> {
    s: &'a Scenario,
    world: MechanicsWorld,
    pipe: MechanicsPipeline,
    schedule: Schedule,
    sensors: Sensors,
    width0: Real,
    height0: Real,
    top_grip: Vec<u32>,
    top_grip_y0: Real,
    series: ScalarSeries,
    frames: Vec<ParticleFrame>,
    peak: Real,
    peak_row: usize,
    peak_strain: Real,
    peak_frame: Option<ParticleFrame>,
    dn_over_omega_at_peak: Option<Real>,
    loading_steps: u64,
    temperature: Option<Vec<Real>>,
}

fn frame_of(w: &MechanicsWorld, temperature: Option<&[Real]>) -> ParticleFrame {
    let p = &w.particles;
    let mut f = ParticleFrame {
        time_s: w.time,
        step: w.step,
        x: p.pos.iter().map(|v| v.x).collect(),
        y: p.pos.iter().map(|v| v.y).collect(),
        radius: p.radius.clone(),
        fields: vec![
            (
                "speed_m_s".into(),
                p.vel.iter().map(|v| v.length()).collect(),
            ),
            (
                "sigma3_mpa".into(),
                (0..p.len())
                    .map(|i| p.minor_principal_stress(i) * 1e-6)
                    .collect(),
            ),
        ],
    };
    if let Some(t) = temperature {
        f.fields.push(("temperature_c".into(), t.to_vec()));
    }
    f
}

impl<'a> Lab<'a> {
    fn tension(&self) -> bool {
        matches!(self.s.test, LabTest::DirectTension(_))
    }

    /// (axial stress MPa compression positive, lateral MPa, wall strain compression positive).
    fn axial(&self) -> (Real, Real, Real) {
        let w = &self.world;
        if self.tension() {
            let f: Real = self
                .top_grip
                .iter()
                .map(|&i| w.particles.force[i as usize].y)
                .sum();
            // The specimen pulls the top grip down (f < 0): tensile stress −f/W, reported as
            // a negative compression.
            let disp = mean_coord(w, &self.top_grip, true) - self.top_grip_y0;
            (f / self.width0 * 1e-6, 0.0, -disp / self.height0)
        } else {
            let b = w.walls.bounds();
            let width = match self.s.test {
                LabTest::BiaxialCompression(_) => b[2] - b[0],
                _ => self.width0,
            };
            let top = w.walls.get(Side::Top);
            let bot = w.walls.get(Side::Bottom);
            let axial = top.force / width * 1e-6;
            let lat = 0.5 * (w.walls.stress(Side::Left) + w.walls.stress(Side::Right)) * 1e-6;
            let strain = (top.displacement + bot.displacement) / self.height0;
            (axial, lat, strain)
        }
    }

    fn measure(&mut self, phase: &'static str, obs: &mut dyn Observer) {
        let (axial, lat, strain) = self.axial();
        let (ea, el) = self.sensors.strains(&self.world);
        let w = &self.world;
        let e = &w.energy;
        let (mut nt, mut ns) = (0usize, 0usize);
        for c in &w.cracks {
            match c.mode {
                CrackMode::Tensile => nt += 1,
                CrackMode::Shear => ns += 1,
            }
        }
        self.series.push(vec![
            w.time,
            w.step as Real,
            strain,
            axial,
            lat,
            ea,
            el,
            e.kinetic,
            e.strain,
            e.damping,
            e.friction,
            e.bond_fracture,
            e.external_work,
            nt as Real,
            ns as Real,
            e.balance_error(),
            if phase == "load" { 1.0 } else { 0.0 },
        ]);
        if phase == "load" {
            let load = if self.tension() { -axial } else { axial };
            if load > self.peak {
                self.peak = load;
                self.peak_row = self.series.rows.len() - 1;
                self.peak_strain = strain.abs();
                self.dn_over_omega_at_peak = mean_dn_over_omega(w);
                self.peak_frame = Some(frame_of(w, self.temperature.as_deref()));
            }
        }
        obs.progress(&Progress {
            phase,
            step: self.world.step,
            max_steps: self.s.stop.max_steps,
            time_s: self.world.time,
            stress_mpa: axial,
            peak_mpa: self.peak,
            strain,
            cracks: nt + ns,
            furnace_c: None,
        });
    }

    fn stop_reason(&self) -> Option<String> {
        let st = &self.s.stop;
        let row = self.series.rows.last()?;
        let axial = row[3];
        let strain = row[2].abs();
        let load = if self.tension() { -axial } else { axial };
        if self.peak > 0.0
            && self.peak_strain >= st.post_peak_min_strain
            && strain > self.peak_strain
            && load < st.post_peak_fraction * self.peak
        {
            return Some(format!(
                "post-peak: stress {:.3} MPa < {} × peak {:.3} MPa",
                load, st.post_peak_fraction, self.peak
            ));
        }
        if strain >= st.max_strain {
            return Some(format!("max strain {} reached", st.max_strain));
        }
        if self.loading_steps >= st.max_steps {
            return Some(format!("max steps {} reached", st.max_steps));
        }
        None
    }

    /// Run steps until `done` (checked at measurements) or `max` steps.
    fn run_phase(
        &mut self,
        phase: &'static str,
        max: u64,
        obs: &mut dyn Observer,
        mut done: impl FnMut(&Lab) -> Option<String>,
    ) -> Result<String, CouplerError> {
        let mut k = 0u64;
        loop {
            self.pipe.step(&mut self.world)?;
            k += 1;
            if phase == "load" {
                self.loading_steps += 1;
            }
            if self.schedule.runs(Stage::Measure, k) {
                self.measure(phase, obs);
            }
            if phase == "load" && self.schedule.runs(Stage::Snapshot, k) {
                self.frames
                    .push(frame_of(&self.world, self.temperature.as_deref()));
            }
            if self.schedule.runs(Stage::StopCheck, k) {
                if let Some(r) = done(self) {
                    return Ok(r);
                }
            }
            if k >= max {
                return Ok(format!("{max} steps"));
            }
        }
    }
}

/// Mean D_n/ω over the cracks that exist now (Table 3), skipping closed cracks (ω = 0).
pub fn mean_dn_over_omega(w: &MechanicsWorld) -> Option<Real> {
    let mut sum = 0.0;
    let mut n = 0usize;
    for c in &w.cracks {
        let (dn, ds) = w.crack_opening(c);
        let om = (dn * dn + ds * ds).sqrt();
        if om > 1e-15 {
            sum += dn / om;
            n += 1;
        }
    }
    (n > 0).then(|| sum / n as Real)
}

/// The particles' extent `[xmin, ymin, xmax, ymax]` (centres ± radii), m.
pub fn particle_extent(w: &MechanicsWorld) -> [Real; 4] {
    let p = &w.particles;
    let mut e = [
        Real::INFINITY,
        Real::INFINITY,
        Real::NEG_INFINITY,
        Real::NEG_INFINITY,
    ];
    for (x, r) in p.pos.iter().zip(&p.radius) {
        e[0] = e[0].min(x.x - r);
        e[1] = e[1].min(x.y - r);
        e[2] = e[2].max(x.x + r);
        e[3] = e[3].max(x.y + r);
    }
    e
}

/// Least-squares slope of y against x.
pub fn slope(x: &[Real], y: &[Real]) -> Option<Real> {
    let n = x.len();
    if n < 2 {
        return None;
    }
    let mx = x.iter().sum::<Real>() / n as Real;
    let my = y.iter().sum::<Real>() / n as Real;
    let sxy: Real = x.iter().zip(y).map(|(a, b)| (a - mx) * (b - my)).sum();
    let sxx: Real = x.iter().map(|a| (a - mx) * (a - mx)).sum();
    (sxx > 0.0).then(|| sxy / sxx)
}

/// Run a lab test on a packing.
///
/// The run executes on a worker thread of the current rayon pool, so the step loop's parallel
/// loops of a small scene (a single chunk) run inline instead of waking another thread at every
/// step (NOTE PERF: that wake-up cost ~50 µs per step on 2 cores).
pub fn run_lab(
    s: &Scenario,
    packing: &Packing,
    obs: &mut dyn Observer,
) -> Result<RunRecord, CouplerError> {
    rayon::scope(|_| run_lab_here(s, packing, obs))
}

fn run_lab_here(
    s: &Scenario,
    packing: &Packing,
    obs: &mut dyn Observer,
) -> Result<RunRecord, CouplerError> {
    s.validate().map_err(|e| {
        CouplerError::Setup(
            e.iter()
                .map(|e| e.to_string())
                .collect::<Vec<_>>()
                .join("; "),
        )
    })?;
    if let LabTest::Conductivity(k) = &s.test {
        return crate::conduction::run_conductivity(s, k, packing, obs);
    }
    let b = packing.bounds;
    let (width0, height0) = (b[2] - b[0], b[3] - b[1]);
    let initial = match &s.test {
        LabTest::UniaxialCompression(_) => [
            WallControl::Fixed,
            WallControl::Fixed,
            WallControl::Absent,
            WallControl::Absent,
        ],
        LabTest::BiaxialCompression(bx) => [WallControl::Servo(bx.confining_mpa * 1e6); 4],
        LabTest::DirectTension(_) | LabTest::Conductivity(_) => [WallControl::Absent; 4],
    };
    let world = world_from_packing(packing, &s.material, &s.integration, initial)?;
    let pipe = MechanicsPipeline::new(&world);
    let sensors = Sensors::new(&world, b);
    let schedule = Schedule::for_scenario(s);
    let mut lab = Lab {
        s,
        world,
        pipe,
        schedule,
        sensors,
        width0,
        height0,
        top_grip: Vec::new(),
        top_grip_y0: 0.0,
        series: ScalarSeries::new(COLUMNS),
        frames: Vec::new(),
        peak: 0.0,
        peak_row: 0,
        peak_strain: 0.0,
        peak_frame: None,
        dn_over_omega_at_peak: None,
        loading_steps: 0,
        temperature: None,
    };
    let t_start = Instant::now();

    // Thermal treatment (MODEL §6): a free specimen in the furnace, then the walls are placed
    // on the treated specimen.
    let mut thermal = None;
    let mut heat_balance = None;
    if let (Some(h), Some(tr)) = (&s.heat, &s.treatment) {
        lab.pipe.update_time_step(&mut lab.world);
        let controls: [WallControl; 4] = std::array::from_fn(|k| lab.world.walls.walls[k].control);
        for wl in &mut lab.world.walls.walls {
            wl.control = WallControl::Absent;
        }
        let mut th = ThermalRun::new(&lab.world, h, s.seed, ROOM_TEMPERATURE_C);
        let rec = run_treatment(&mut lab.world, &mut lab.pipe, &mut th, tr, b, obs)?;
        heat_balance = Some(th.account.balance_error());
        lab.temperature = Some(th.state.temperature.clone());
        let e = particle_extent(&lab.world);
        let pos = [e[1], e[3], e[0], e[2]];
        for (k, wl) in lab.world.walls.walls.iter_mut().enumerate() {
            wl.control = controls[k];
            wl.position = pos[k];
            wl.velocity = 0.0;
            wl.displacement = 0.0;
        }
        lab.width0 = e[2] - e[0];
        lab.height0 = e[3] - e[1];
        lab.pipe.invalidate_neighbors();
        thermal = Some(rec);
    }
    let mut bottom_grip = Vec::new();
    if let LabTest::DirectTension(t) = &s.test {
        let band = t.grip_fraction * height0;
        for (i, p) in lab.world.particles.pos.iter().enumerate() {
            if p.y > b[3] - band {
                lab.top_grip.push(i as u32);
            } else if p.y < b[1] + band {
                bottom_grip.push(i as u32);
            }
        }
        for &i in lab.top_grip.iter().chain(&bottom_grip) {
            lab.world.particles.motion[i as usize] = Motion::Prescribed;
        }
        lab.top_grip_y0 = mean_coord(&lab.world, &lab.top_grip, true);
    }
    let dt_stable = lab.pipe.update_time_step(&mut lab.world);

    // Phase 1.
    match &s.test {
        LabTest::UniaxialCompression(l) => {
            lab.run_phase("settle", l.settle_steps.max(1), obs, |_| None)?;
        }
        LabTest::BiaxialCompression(bx) => {
            let target = bx.confining_mpa;
            let tol = bx.consolidation_tolerance;
            lab.run_phase("consolidate", bx.consolidation_steps.max(1), obs, |lab| {
                let w = &lab.world.walls;
                let ok = Side::ALL.iter().all(|&sd| {
                    let st = w.stress(sd) * 1e-6;
                    (st - target).abs() <= tol * target.max(0.1)
                });
                ok.then(|| "consolidated".to_string())
            })?;
        }
        LabTest::DirectTension(_) => {
            lab.run_phase("settle", 2000, obs, |_| None)?;
        }
        LabTest::Conductivity(_) => unreachable!("run by run_conductivity"),
    }

    // Phase 2: loading.
    lab.top_grip_y0 = mean_coord(&lab.world, &lab.top_grip, true);
    match &s.test {
        LabTest::UniaxialCompression(l) => {
            lab.world.walls.get_mut(Side::Top).control = WallControl::Velocity(l.velocity_m_s);
            for sd in [Side::Bottom, Side::Top] {
                lab.world.walls.get_mut(sd).displacement = 0.0;
            }
        }
        LabTest::BiaxialCompression(bx) => {
            lab.world.walls.get_mut(Side::Top).control = WallControl::Velocity(bx.velocity_m_s);
            lab.world.walls.get_mut(Side::Bottom).control = WallControl::Fixed;
            for sd in Side::ALL {
                lab.world.walls.get_mut(sd).displacement = 0.0;
            }
        }
        LabTest::DirectTension(t) => {
            for &i in &lab.top_grip {
                lab.world.particles.vel[i as usize] = Vec2::new(0.0, t.velocity_m_s);
            }
        }
        LabTest::Conductivity(_) => unreachable!("run by run_conductivity"),
    }
    lab.sensors = Sensors::new(&lab.world, lab.world.walls.bounds());
    lab.peak = 0.0;
    lab.frames
        .push(frame_of(&lab.world, lab.temperature.as_deref()));
    let reason = lab.run_phase("load", s.stop.max_steps, obs, |lab| lab.stop_reason())?;
    let wall = t_start.elapsed().as_secs_f64();
    lab.frames
        .push(frame_of(&lab.world, lab.temperature.as_deref()));
    if let Some(pf) = lab.peak_frame.take() {
        lab.frames.push(pf);
        lab.frames.sort_by_key(|f| f.step);
        lab.frames.dedup_by(|a, b| a.step == b.step);
    }

    // E and ν from the sensors over 10–40 % of the peak before the peak (the linear part,
    // before crack dilation; docs/calibration.md).
    let rows = &lab.series.rows[..=lab.peak_row.min(lab.series.rows.len().saturating_sub(1))];
    let sign = if lab.tension() { -1.0 } else { 1.0 };
    let sel: Vec<&Vec<Real>> = rows
        .iter()
        .filter(|r| {
            let load = sign * (r[3] - if sign > 0.0 { r[4] } else { 0.0 });
            load >= 0.1 * lab.peak && load <= 0.4 * lab.peak
        })
        .collect();
    let ea: Vec<Real> = sel.iter().map(|r| r[5]).collect();
    let el: Vec<Real> = sel.iter().map(|r| r[6]).collect();
    let dev: Vec<Real> = sel.iter().map(|r| r[3] - r[4]).collect();
    let e_gpa = slope(&ea, &dev).map(|e| e * 1e-3);
    let nu = slope(&ea, &el);

    let w = &lab.world;
    let cracks: Vec<CrackRow> = w
        .cracks
        .iter()
        .map(|c| {
            let (dn, ds) = w.crack_opening(c);
            CrackRow {
                time_s: c.time,
                x: c.midpoint.x,
                y: c.midpoint.y,
                mode: c.mode,
                i: c.i,
                j: c.j,
                dn_m: dn,
                ds_m: ds,
                width_m: (dn * dn + ds * ds).sqrt(),
                cause: c.cause,
            }
        })
        .collect();
    let nt = cracks
        .iter()
        .filter(|c| c.mode == CrackMode::Tensile)
        .count();
    let last = lab.series.rows.last().cloned().unwrap_or_default();
    let tension = lab.tension();
    let summary = Summary {
        scenario: s.name.clone(),
        seed: s.seed,
        test: s.test.kind().into(),
        particles: w.particles.len(),
        bonds: w.bonds.installed,
        steps: w.step,
        dt_s: w.dt,
        dt_stable_s: dt_stable,
        simulated_time_s: w.time,
        wall_seconds: wall,
        particle_steps_per_second: w.particle_steps() as Real / wall.max(1e-9),
        threads: rayon::current_num_threads(),
        youngs_modulus_gpa: if tension { None } else { e_gpa },
        poisson_ratio: if tension { None } else { nu },
        peak_stress_mpa: (!tension).then_some(lab.peak),
        residual_stress_mpa: last.get(3).copied(),
        confining_stress_mpa: match &s.test {
            LabTest::BiaxialCompression(bx) => Some(bx.confining_mpa),
            _ => None,
        },
        tensile_strength_mpa: tension.then_some(lab.peak),
        peak_strain: Some(lab.peak_strain),
        cracks_tensile: nt,
        cracks_shear: cracks.len() - nt,
        mean_dn_over_omega_at_peak: lab.dn_over_omega_at_peak,
        energy_balance_error: w.energy.balance_error(),
        stop_reason: reason,
        thermal_cracks: cracks.iter().filter(|c| c.is_thermal()).count(),
        conductivity_w_mk: None,
        heat_balance_error: heat_balance,
        treatment_temperature_c: s.treatment.as_ref().map(|t| t.target_c),
        treatment_rate_c_per_min: s.treatment.as_ref().map(|t| t.rate_c_per_min),
    };
    Ok(RunRecord {
        scenario: s.name.clone(),
        schedule: lab.schedule.lines(),
        series: lab.series,
        frames: lab.frames,
        cracks,
        specimen_box: b,
        summary,
        thermal,
    })
}
