//! The lab tests (paper §3–4, MODEL §8): uniaxial and biaxial compression, direct tension.
//!
//! [`LabState`] is what the lab stages of the schedule measure into: axial stress from the
//! loading wall (or the top grip), axial strain from wall (grip) displacement, axial and
//! lateral strain from sensor particles (bands of particles at ¼ and ¾ of the height and
//! width, the paper's E and ν), cracks by mode, D_n/ω at peak (Eq. 28, Table 3) and the energy
//! account. It knows nothing of the schedule: the executor (`scene.rs`) calls it.

use crate::measure::{frame_of, mean_coord, mean_dn_over_omega, slope};
use crate::progress::{Observer, Progress};
use hotfrac_core::record::{CrackMode, CrackRow, ParticleFrame, RecordPart, ScalarSeries, Summary};
use hotfrac_core::{Real, Vec2};
use hotfrac_mechanics::{MechanicsWorld, Motion, Side};
use hotfrac_scenario::{LabTest, Scenario};

/// Settling steps of a direct tension test before the grips move.
pub const TENSION_SETTLE_STEPS: u64 = 2000;

/// Sensor particle groups.
#[derive(Clone, Debug, Default, serde::Serialize, serde::Deserialize)]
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

/// Columns of the lab series.
pub const COLUMNS: &[(&str, &str)] = &[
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

/// How far past the peak, in % axial strain, the lab reads the cracks' openings for Fig. 7 (the
/// window of the suite's fig6 residual and fig7 share).
pub const PAST_PEAK_PCT: Real = 0.3;

/// The share of the removed bonds with ω > 10⁻¹⁵ m whose opening is at least their slip
/// (D_n ≥ D_s, Eq. 28, the openings now), and how many have ω > 0; `None` for none.
fn opening_share(w: &MechanicsWorld) -> Option<(Real, usize)> {
    let (mut n, mut k) = (0usize, 0usize);
    for c in &w.cracks {
        let (dn, ds) = w.crack_opening(c);
        // ω below 10⁻¹⁵ m is rounding (as in `mean_dn_over_omega`).
        if (dn * dn + ds * ds).sqrt() > 1e-15 {
            n += 1;
            k += (dn >= ds) as usize;
        }
    }
    (n > 0).then(|| (k as Real / n as Real, n))
}

/// What the lab stages measure into, and the lab's own boundary state (grips, sizes).
#[derive(serde::Serialize, serde::Deserialize)]
pub struct LabState {
    tension: bool,
    biaxial: bool,
    /// Sensor bands.
    pub sensors: Sensors,
    /// Specimen width for the stress, m.
    pub width0: Real,
    /// Specimen height for the strain, m.
    pub height0: Real,
    /// Particles of the top grip band (tension).
    pub top_grip: Vec<u32>,
    top_grip_y0: Real,
    grips_set: bool,
    /// The series (one row per measurement).
    pub series: ScalarSeries,
    /// Snapshots.
    pub frames: Vec<ParticleFrame>,
    /// Whether the loading phase runs.
    pub loading: bool,
    /// Peak of the loading measure, MPa.
    pub peak: Real,
    peak_row: usize,
    peak_strain: Real,
    peak_frame: Option<ParticleFrame>,
    dn_over_omega_at_peak: Option<Real>,
    opening_share_past_peak: Option<(Real, usize)>,
    /// Temperatures of a treated specimen (after the treatment), for the frames.
    pub temperature: Option<Vec<Real>>,
}

impl LabState {
    /// A lab state for the scenario's test on `w`, whose packing box is `bounds`.
    pub fn new(s: &Scenario, w: &MechanicsWorld, bounds: [Real; 4]) -> Self {
        Self {
            tension: matches!(s.test, LabTest::DirectTension(_)),
            biaxial: matches!(s.test, LabTest::BiaxialCompression(_)),
            sensors: Sensors::new(w, bounds),
            width0: bounds[2] - bounds[0],
            height0: bounds[3] - bounds[1],
            top_grip: Vec::new(),
            top_grip_y0: 0.0,
            grips_set: false,
            series: ScalarSeries::new(COLUMNS),
            frames: Vec::new(),
            loading: false,
            peak: 0.0,
            peak_row: 0,
            peak_strain: 0.0,
            peak_frame: None,
            dn_over_omega_at_peak: None,
            opening_share_past_peak: None,
            temperature: None,
        }
    }

    /// Whether the test is direct tension.
    pub fn tension(&self) -> bool {
        self.tension
    }

    /// Choose the grip bands of a tension test (once): the particles within `fraction` of the
    /// height of the packing box's top and bottom move as prescribed.
    pub fn set_grips(&mut self, w: &mut MechanicsWorld, fraction: Real, bounds: [Real; 4]) {
        if self.grips_set {
            return;
        }
        self.grips_set = true;
        let band = fraction * (bounds[3] - bounds[1]);
        let mut bottom = Vec::new();
        for (i, p) in w.particles.pos.iter().enumerate() {
            if p.y > bounds[3] - band {
                self.top_grip.push(i as u32);
            } else if p.y < bounds[1] + band {
                bottom.push(i as u32);
            }
        }
        for &i in self.top_grip.iter().chain(&bottom) {
            w.particles.motion[i as usize] = Motion::Prescribed;
        }
        self.top_grip_y0 = mean_coord(w, &self.top_grip, true);
    }

    /// Move the top grip up at `v` m/s.
    pub fn pull_grip(&self, w: &mut MechanicsWorld, v: Real) {
        for &i in &self.top_grip {
            w.particles.vel[i as usize] = Vec2::new(0.0, v);
        }
    }

    /// Start measuring a phase: the grip reference is re-read; a loading phase also re-reads
    /// the sensors on the walls' box, resets the peak and stores a first frame (reported to
    /// `obs`).
    pub fn begin_phase(&mut self, w: &MechanicsWorld, loading: bool, obs: &mut dyn Observer) {
        self.top_grip_y0 = mean_coord(w, &self.top_grip, true);
        self.loading = loading;
        if loading {
            self.sensors = Sensors::new(w, w.walls.bounds());
            self.peak = 0.0;
            self.snapshot(w, obs);
        }
    }

    /// (axial stress MPa compression positive, lateral MPa, wall strain compression positive).
    fn axial(&self, w: &MechanicsWorld) -> (Real, Real, Real) {
        if self.tension {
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
            let width = if self.biaxial {
                b[2] - b[0]
            } else {
                self.width0
            };
            let top = w.walls.get(Side::Top);
            let bot = w.walls.get(Side::Bottom);
            let axial = top.force / width * 1e-6;
            let lat = 0.5 * (w.walls.stress(Side::Left) + w.walls.stress(Side::Right)) * 1e-6;
            let strain = (top.displacement + bot.displacement) / self.height0;
            (axial, lat, strain)
        }
    }

    /// The Measure stage: a row of the series; the peak while loading.
    pub fn measure(
        &mut self,
        w: &MechanicsWorld,
        phase: &'static str,
        max_steps: u64,
        obs: &mut dyn Observer,
    ) {
        let (axial, lat, strain) = self.axial(w);
        let (ea, el) = self.sensors.strains(w);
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
            if self.loading { 1.0 } else { 0.0 },
        ]);
        obs.row(RecordPart::Run, &self.series);
        if self.loading {
            let load = if self.tension { -axial } else { axial };
            if load > self.peak {
                self.peak = load;
                self.peak_row = self.series.rows.len() - 1;
                self.peak_strain = strain.abs();
                self.dn_over_omega_at_peak = mean_dn_over_omega(w);
                self.peak_frame = Some(frame_of(w, self.temperature.as_deref()));
                // A new peak: the reading 0.3 % past it is still to come.
                self.opening_share_past_peak = None;
            } else if !self.tension
                && self.opening_share_past_peak.is_none()
                && strain.abs() * 100.0 >= self.peak_strain * 100.0 + PAST_PEAK_PCT
            {
                self.opening_share_past_peak = opening_share(w);
            }
        }
        obs.progress(&Progress {
            phase,
            step: w.step,
            max_steps,
            time_s: w.time,
            stress_mpa: axial,
            peak_mpa: self.peak,
            strain,
            cracks: nt + ns,
            furnace_c: None,
        });
    }

    /// The Snapshot stage: a frame, reported to `obs` with the cracks so far.
    pub fn snapshot(&mut self, w: &MechanicsWorld, obs: &mut dyn Observer) {
        let frame = frame_of(w, self.temperature.as_deref());
        obs.frame(RecordPart::Run, &frame);
        obs.cracks(&crack_rows(w));
        self.frames.push(frame);
    }

    /// The lab stop rule on the last row (MODEL §8): past the peak and below the fraction,
    /// the strain limit, or the loading-step limit (`loading_steps` of the phase so far).
    pub fn stop_reason(
        &self,
        post_peak_fraction: Real,
        post_peak_min_strain: Real,
        max_strain: Real,
        max_steps: u64,
        loading_steps: u64,
    ) -> Option<String> {
        let row = self.series.rows.last()?;
        let axial = row[3];
        let strain = row[2].abs();
        let load = if self.tension { -axial } else { axial };
        if self.peak > 0.0
            && self.peak_strain >= post_peak_min_strain
            && strain > self.peak_strain
            && load < post_peak_fraction * self.peak
        {
            return Some(format!(
                "post-peak: stress {:.3} MPa < {} × peak {:.3} MPa",
                load, post_peak_fraction, self.peak
            ));
        }
        if strain >= max_strain {
            return Some(format!("max strain {max_strain} reached"));
        }
        if loading_steps >= max_steps {
            return Some(format!("max steps {max_steps} reached"));
        }
        None
    }

    /// The end of the run: the last frame (and the peak frame), E and ν from the sensors, the
    /// cracks, and the lab's part of the summary.
    pub fn finish(&mut self, s: &Scenario, w: &MechanicsWorld) -> (Vec<CrackRow>, Summary) {
        self.frames.push(frame_of(w, self.temperature.as_deref()));
        if let Some(pf) = self.peak_frame.take() {
            self.frames.push(pf);
            self.frames.sort_by_key(|f| f.step);
            self.frames.dedup_by(|a, b| a.step == b.step);
        }
        // E and ν from the sensors over 10–40 % of the peak before the peak (the linear part,
        // before crack dilation; docs/calibration.md).
        let rows = &self.series.rows[..(self.peak_row + 1).min(self.series.rows.len())];
        let sign = if self.tension { -1.0 } else { 1.0 };
        let sel: Vec<&Vec<Real>> = rows
            .iter()
            .filter(|r| {
                let load = sign * (r[3] - if sign > 0.0 { r[4] } else { 0.0 });
                load >= 0.1 * self.peak && load <= 0.4 * self.peak
            })
            .collect();
        let ea: Vec<Real> = sel.iter().map(|r| r[5]).collect();
        let el: Vec<Real> = sel.iter().map(|r| r[6]).collect();
        let dev: Vec<Real> = sel.iter().map(|r| r[3] - r[4]).collect();
        let e_gpa = slope(&ea, &dev).map(|e| e * 1e-3);
        let nu = slope(&ea, &el);
        let cracks = crack_rows(w);
        let nt = cracks
            .iter()
            .filter(|c| c.mode == CrackMode::Tensile)
            .count();
        let last = self.series.rows.last().cloned().unwrap_or_default();
        let tension = self.tension;
        let summary = Summary {
            youngs_modulus_gpa: if tension { None } else { e_gpa },
            poisson_ratio: if tension { None } else { nu },
            peak_stress_mpa: (!tension).then_some(self.peak),
            residual_stress_mpa: last.get(3).copied(),
            confining_stress_mpa: match &s.test {
                LabTest::BiaxialCompression(bx) => Some(bx.confining_mpa),
                _ => None,
            },
            tensile_strength_mpa: tension.then_some(self.peak),
            peak_strain: Some(self.peak_strain),
            cracks_tensile: nt,
            cracks_shear: cracks.len() - nt,
            mean_dn_over_omega_at_peak: self.dn_over_omega_at_peak,
            opening_share_past_peak: self.opening_share_past_peak,
            thermal_cracks: cracks.iter().filter(|c| c.is_thermal()).count(),
            ..Default::default()
        };
        (cracks, summary)
    }
}

/// The cracks of `w` with their openings now (Eq. 28).
pub fn crack_rows(w: &MechanicsWorld) -> Vec<CrackRow> {
    w.cracks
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
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use hotfrac_core::record::CrackCause;
    use hotfrac_mechanics::{BondSet, Crack, ParticleSet, WallControl, WallSet};

    #[test]
    fn the_opening_share_counts_removed_bonds_with_a_width() {
        const R: Real = 1e-3;
        // Three touching pairs 1 m apart, bonded along x, all removed.
        let mut pos = Vec::new();
        for k in 0..3 {
            pos.push(Vec2::new(k as Real, 0.0));
            pos.push(Vec2::new(k as Real + 2.0 * R, 0.0));
        }
        let p = ParticleSet::new(pos, vec![R; 6], 2630.0, 0.0);
        let pairs = [(0, 1), (2, 3), (4, 5)];
        let b = BondSet::new(&pairs, &[0.0; 3], &p.pos, &p.rot);
        let walls = WallSet::new([-10.0, -10.0, 10.0, 10.0], [WallControl::Absent; 4]);
        let mut w =
            MechanicsWorld::new(p, b, walls, Default::default(), Default::default()).unwrap();
        assert_eq!(opening_share(&w), None);
        for k in 0..3 {
            w.bonds.state[k].alive = false;
            w.cracks.push(Crack {
                time: 0.0,
                i: w.bonds.i[k],
                j: w.bonds.j[k],
                mode: CrackMode::Tensile,
                midpoint: Vec2::ZERO,
                gap0: 0.0,
                angle_i: w.bonds.angle_i[k],
                angle_j: w.bonds.angle_j[k],
                cause: CrackCause::Mechanical,
            });
        }
        // Pair 0 opened 3 µm and slipped 1 µm (opening-dominated); pair 1 opened 1 µm and
        // slipped 3 µm; pair 2 was pressed 1 µm together without slip (ω = 0, no ratio).
        w.particles.pos[1] += Vec2::new(3e-6, 1e-6);
        w.particles.pos[3] += Vec2::new(1e-6, 3e-6);
        w.particles.pos[5] += Vec2::new(-1e-6, 0.0);
        assert_eq!(opening_share(&w), Some((0.5, 2)));
        // Pair 1 slips back to just under its opening: now opening-dominated too.
        w.particles.pos[3] += Vec2::new(0.0, -2.0 * 1e-6 - 1e-9);
        assert_eq!(opening_share(&w), Some((1.0, 2)));
    }
}
