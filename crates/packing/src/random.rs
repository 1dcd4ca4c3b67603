//! Random dense packing, the PFC procedure (MODEL §1; Potyondy & Cundall 2004).
//!
//! [`random_dense`] runs these stages, all serial with fixed summation orders and sorted pair
//! lists, so the result is bit-identical for a given seed:
//!
//! 1. **Radii.** Radii are drawn uniform in `[r_min, radius_ratio·r_min]` (stream
//!    `"packing-radii"`) until `Σπr²` reaches `(1 − target_porosity)·W·H`; the last disc is kept
//!    only if that brings the area closer to the target.
//! 2. **Placement.** Every disc is placed at half size at a uniform random position inside the
//!    box (stream `"packing-positions"`), rejecting positions that overlap an already placed disc
//!    (up to 50 tries; after that it is placed overlapping and the DEM pushes it out). The discs
//!    are then renumbered in a spatial order (serpentine rows of cells) for cache locality.
//! 3. **Growth.** Radii grow back to full size in 4 stages (0.5 → 0.625 → 0.75 → 0.875 → 1),
//!    each a linear ramp over 300 steps followed by relaxation, cycling a minimal explicit DEM:
//!    frictionless linear normal springs `k_n = E·t·D/L` (`D = 4 r_i r_j/(r_i + r_j)`,
//!    `L = r_i + r_j`, MODEL §2) between discs and `k_n = E·t` against the four fixed rigid walls,
//!    no rotation, mass `ρ·π·r²·t` of the full-size disc, PFC local damping (coefficient 0.7),
//!    time step `0.5·√(m_min/(E·t))`, neighbours from a [`VerletList`] (skin `0.2·r_min`) over
//!    the chosen broad phase. A relaxation ends when the mean unbalanced force ratio
//!    `mean|F_i| / mean|f_c|` (walls included) drops below 1e-2.
//! 4. **Isotropic stress.** The mean wall stress `σ = ½(ΣF_x/(2H) + ΣF_y/(2W))` (compression
//!    positive) is servo-controlled by one radius factor: every step all radii are multiplied by
//!    `1 + clamp(0.005·(σ_target − σ)/E, ±1e-5)`, until at a check (every 25 steps) the stress is
//!    within 2.5 % of `isotropic_stress_pa` and the unbalanced force ratio is below 5e-3. After
//!    400 000 steps without that, [`PackingError::NotConverged`] says how far it ended.
//! 5. **Floaters.** A floater is a particle with fewer than 3 contacts (disc–disc overlaps and
//!    wall contacts both count, so discs on a wall are not exempt). Up to 6 rounds: every
//!    floater's radius grows by 1 % (at most 5 % in total over all rounds) and the assembly is
//!    relaxed (ratio 1e-2). The growth raises the stress, so if it left ±10 % stage 4 is
//!    repeated. The number of floaters left at the end is reported
//!    ([`PackingReport::floaters_remaining`]); in a frictionless packing most of them are rattlers
//!    in cages larger than 5 % growth can fill.
//! 6. **Bonds.** [`install_bonds`] with `bond_gap_tolerance`.
//!
//! The porosity reported is the final `1 − Σπr²/(W·H)`. Because the discs are frictionless the
//! assembly jams near the random close packing of this radius distribution (porosity ≈ 0.16 for
//! ratio 1.66); `target_porosity` fixes the number of discs, and the stress stage then sets the
//! final radii, so a target far from the jamming porosity is not reached (the report says
//! where it ended). Walls loosen the layer of discs next to them: small specimens end more
//! porous (25 × 50 mm at R_min = 0.5 mm: ≈ 0.172; 50 × 100 mm at 0.25 mm: ≈ 0.161).

use crate::{install_bonds, Packing, PackingError};
use hotfrac_core::{rng::Stream, Vec2, THICKNESS};
use hotfrac_neighbors::{BroadPhase, BroadPhaseKind, VerletList};
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// Parameters of [`random_dense`].
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct RandomPackingParams {
    /// Box width W (m).
    pub width: f64,
    /// Box height H (m).
    pub height: f64,
    /// Smallest radius R_min (m).
    pub r_min: f64,
    /// Largest / smallest radius (≥ 1; PFC: 1.66).
    pub radius_ratio: f64,
    /// Porosity that fixes the number of discs (0.16).
    pub target_porosity: f64,
    /// Isotropic wall stress at the end of packing (Pa, compression positive).
    pub isotropic_stress_pa: f64,
    /// Contact modulus E (Pa): `k_n = E·t·D/L` (MODEL §2).
    pub youngs_modulus_pa: f64,
    /// Particle density (kg/m³).
    pub density: f64,
    /// Bond gap tolerance relative to the pair's mean radius (see
    /// [`install_bonds`]).
    pub bond_gap_tolerance: f64,
    /// Seed of every random choice.
    pub seed: u64,
    /// Broad phase of the Verlet list.
    pub broad_phase: BroadPhaseKind,
}

impl Default for RandomPackingParams {
    /// 50 mm × 100 mm, R_min = 0.25 mm, ratio 1.66, porosity 0.16, 1 MPa, E = 45 GPa,
    /// ρ = 2630 kg/m³, gap tolerance 1e-3, seed 1, cell list.
    fn default() -> Self {
        Self {
            width: 0.05,
            height: 0.1,
            r_min: 0.25e-3,
            radius_ratio: 1.66,
            target_porosity: 0.16,
            isotropic_stress_pa: 1e6,
            youngs_modulus_pa: 45e9,
            density: 2630.0,
            bond_gap_tolerance: 1e-3,
            seed: 1,
            broad_phase: BroadPhaseKind::CellList,
        }
    }
}

/// What [`random_dense_with_report`] measured.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct PackingReport {
    /// Number of discs.
    pub particles: usize,
    /// DEM steps cycled in total.
    pub steps: u64,
    /// Verlet list rebuilds.
    pub verlet_rebuilds: u64,
    /// Final mean wall stress (Pa, compression positive).
    pub wall_stress_pa: f64,
    /// Final mean unbalanced force ratio.
    pub unbalanced_ratio: f64,
    /// Radius-scaling trials of the stress stage (all passes).
    pub stress_iterations: u32,
    /// Floaters (< 3 contacts) before floater elimination.
    pub floaters_initial: usize,
    /// Floaters left at the end.
    pub floaters_remaining: usize,
    /// Mean contact coordination (disc–disc overlaps, 2·contacts/N) at the end.
    pub mean_contacts: f64,
    /// Mean bond coordination 2·bonds/N.
    pub mean_bonds: f64,
    /// Final porosity.
    pub porosity: f64,
}

/// Pack with the PFC procedure (module docs); see [`random_dense_with_report`].
pub fn random_dense(p: &RandomPackingParams) -> Result<Packing, PackingError> {
    random_dense_with_report(p).map(|(pk, _)| pk)
}

fn check(
    field: &'static str,
    value: f64,
    ok: bool,
    allowed: &'static str,
) -> Result<(), PackingError> {
    if ok && value.is_finite() {
        Ok(())
    } else {
        Err(PackingError::InvalidParam {
            field,
            value,
            allowed,
        })
    }
}

/// Largest number of discs [`random_dense`] accepts.
pub const MAX_PARTICLES: f64 = 5e6;

fn validate(p: &RandomPackingParams) -> Result<(), PackingError> {
    check("width", p.width, p.width > 0.0, "finite and > 0 (m)")?;
    check("height", p.height, p.height > 0.0, "finite and > 0 (m)")?;
    check(
        "radius_ratio",
        p.radius_ratio,
        p.radius_ratio >= 1.0 && p.radius_ratio <= 10.0,
        "in [1, 10]",
    )?;
    check("r_min", p.r_min, p.r_min > 0.0, "finite and > 0 (m)")?;
    let r_max = p.r_min * p.radius_ratio;
    check(
        "r_min",
        p.r_min,
        4.0 * r_max <= p.width.min(p.height),
        "small enough that the largest disc's diameter is at most half the box's smaller side",
    )?;
    check(
        "target_porosity",
        p.target_porosity,
        p.target_porosity >= 0.05 && p.target_porosity <= 0.6,
        "in [0.05, 0.6]",
    )?;
    let mean_area = PI * p.r_min * p.r_min * (1.0 + p.radius_ratio + p.radius_ratio.powi(2)) / 3.0;
    let n_est = (1.0 - p.target_porosity) * p.width * p.height / mean_area;
    check(
        "r_min",
        p.r_min,
        n_est <= MAX_PARTICLES,
        "large enough that the box holds at most 5e6 discs",
    )?;
    check(
        "youngs_modulus_pa",
        p.youngs_modulus_pa,
        p.youngs_modulus_pa > 0.0,
        "finite and > 0 (Pa)",
    )?;
    check(
        "isotropic_stress_pa",
        p.isotropic_stress_pa,
        p.isotropic_stress_pa > 0.0,
        "finite and > 0 (Pa)",
    )?;
    check(
        "isotropic_stress_pa",
        p.isotropic_stress_pa,
        p.isotropic_stress_pa <= 0.01 * p.youngs_modulus_pa,
        "at most 1 % of youngs_modulus_pa (overlaps must stay small)",
    )?;
    check(
        "density",
        p.density,
        p.density > 0.0,
        "finite and > 0 (kg/m³)",
    )?;
    check(
        "bond_gap_tolerance",
        p.bond_gap_tolerance,
        (0.0..=1.0).contains(&p.bond_gap_tolerance),
        "in [0, 1]",
    )?;
    Ok(())
}

/// Minimal frictionless DEM of the packing stage.
struct Dem {
    pos: Vec<Vec2>,
    vel: Vec<Vec2>,
    force: Vec<Vec2>,
    radius: Vec<f64>,
    inv_mass: Vec<f64>,
    bounds: [f64; 4],
    et: f64,
    dt: f64,
    damping: f64,
    verlet: VerletList,
    bp: Box<dyn BroadPhase>,
    steps: u64,
    /// Σ|F_i| and Σ|f_c| of the last step.
    last_unbalanced: f64,
    last_contact: f64,
    last_contacts: usize,
    /// Wall forces of the last step: left, right, bottom, top (compression positive).
    wall_force: [f64; 4],
}

impl Dem {
    fn step(&mut self) {
        self.verlet
            .update(self.bp.as_mut(), &self.pos, &self.radius);
        for f in self.force.iter_mut() {
            *f = Vec2::ZERO;
        }
        let mut sum_fc = 0.0;
        let mut ncontacts = 0usize;
        for &(i, j) in &self.verlet.pairs {
            let (i, j) = (i as usize, j as usize);
            let (ri, rj) = (self.radius[i], self.radius[j]);
            let d = self.pos[j] - self.pos[i];
            let l = ri + rj;
            let dist2 = d.length_squared();
            if dist2 >= l * l {
                continue;
            }
            let dist = dist2.sqrt();
            let n = if dist > 0.0 { d / dist } else { Vec2::X };
            let kn = self.et * 4.0 * ri * rj / (l * l);
            let f = kn * (l - dist);
            self.force[i] -= f * n;
            self.force[j] += f * n;
            sum_fc += f;
            ncontacts += 1;
        }
        let [x0, y0, x1, y1] = self.bounds;
        let mut wall = [0.0; 4];
        for i in 0..self.pos.len() {
            let (x, r) = (self.pos[i], self.radius[i]);
            let mut f = self.force[i];
            let ov = [
                x0 - (x.x - r),
                (x.x + r) - x1,
                y0 - (x.y - r),
                (x.y + r) - y1,
            ];
            // Inward normals of the left, right, bottom and top walls.
            const INWARD: [Vec2; 4] = [Vec2::X, Vec2::NEG_X, Vec2::Y, Vec2::NEG_Y];
            for k in 0..4 {
                if ov[k] > 0.0 {
                    let w = self.et * ov[k];
                    f += INWARD[k] * w;
                    wall[k] += w;
                    sum_fc += w;
                    ncontacts += 1;
                }
            }
            self.force[i] = f;
        }
        // Local damping and central-difference update.
        let mut sum_f = 0.0;
        let (a, dt) = (self.damping, self.dt);
        for i in 0..self.pos.len() {
            let f = self.force[i];
            sum_f += f.length();
            let v = self.vel[i];
            let fd = Vec2::new(
                f.x - a * f.x.abs() * sign(v.x),
                f.y - a * f.y.abs() * sign(v.y),
            );
            let v = v + fd * (self.inv_mass[i] * dt);
            self.vel[i] = v;
            self.pos[i] += v * dt;
        }
        self.last_unbalanced = sum_f;
        self.last_contact = sum_fc;
        self.last_contacts = ncontacts;
        self.wall_force = wall;
        self.steps += 1;
    }

    /// Mean unbalanced force over mean contact force of the last step (0 with no contacts).
    fn unbalanced_ratio(&self) -> f64 {
        if self.last_contacts == 0 || self.last_contact == 0.0 {
            return 0.0;
        }
        (self.last_unbalanced / self.pos.len() as f64)
            / (self.last_contact / self.last_contacts as f64)
    }

    /// Cycle until the unbalanced ratio is below `tol` (checked every 25 steps after
    /// `min_steps`) or `max_steps` are done. Returns the final ratio.
    fn relax(&mut self, tol: f64, min_steps: u64, max_steps: u64) -> f64 {
        let mut k = 0;
        loop {
            self.step();
            k += 1;
            if k >= min_steps && k % 25 == 0 {
                let r = self.unbalanced_ratio();
                if r < tol || k >= max_steps {
                    return r;
                }
            }
        }
    }

    /// Mean wall stress (Pa, compression positive) of the last step.
    fn wall_stress(&self) -> f64 {
        let [x0, y0, x1, y1] = self.bounds;
        let (w, h) = (x1 - x0, y1 - y0);
        let sx = (self.wall_force[0] + self.wall_force[1]) / (2.0 * h * THICKNESS);
        let sy = (self.wall_force[2] + self.wall_force[3]) / (2.0 * w * THICKNESS);
        0.5 * (sx + sy)
    }

    /// Contacts of each particle now (disc–disc overlaps and walls).
    fn contact_counts(&self) -> (Vec<u32>, usize) {
        let mut c = vec![0u32; self.pos.len()];
        let mut pp = 0;
        for &(i, j) in &self.verlet.pairs {
            let (iu, ju) = (i as usize, j as usize);
            let l = self.radius[iu] + self.radius[ju];
            if (self.pos[ju] - self.pos[iu]).length_squared() < l * l {
                c[iu] += 1;
                c[ju] += 1;
                pp += 1;
            }
        }
        let [x0, y0, x1, y1] = self.bounds;
        for (i, ci) in c.iter_mut().enumerate() {
            let (x, r) = (self.pos[i], self.radius[i]);
            *ci += u32::from(x.x - r < x0)
                + u32::from(x.x + r > x1)
                + u32::from(x.y - r < y0)
                + u32::from(x.y + r > y1);
        }
        (c, pp)
    }

    fn scale_radii(&mut self, f: f64) {
        for r in self.radius.iter_mut() {
            *r *= f;
        }
    }
}

#[inline(always)]
fn sign(v: f64) -> f64 {
    if v > 0.0 {
        1.0
    } else if v < 0.0 {
        -1.0
    } else {
        0.0
    }
}

const RELAX_TOL: f64 = 5e-3;
const FLOATER_RELAX_TOL: f64 = 1e-2;
const RELAX_MAX: u64 = 30_000;

/// Stage 4: servo-control one radius scale factor until the wall stress is within `rel` of the
/// target with the assembly in equilibrium. Every step the radii are multiplied by
/// `1 + clamp(SERVO_GAIN·(σ_target − σ)/E, ±SERVO_MAX_RATE)` until, at a check every 25 steps,
/// the stress is within `rel/2` of the target and the unbalanced ratio below RELAX_TOL.
fn match_stress(
    dem: &mut Dem,
    target: f64,
    rel: f64,
    iterations: &mut u32,
) -> Result<(), PackingError> {
    let e = dem.et / THICKNESS;
    let start = dem.steps;
    let mut k = 0u64;
    loop {
        dem.step();
        k += 1;
        let sig = dem.wall_stress();
        let rate = (SERVO_GAIN * (target - sig) / e).clamp(-SERVO_MAX_RATE, SERVO_MAX_RATE);
        dem.scale_radii(1.0 + rate);
        if k.is_multiple_of(25)
            && (sig - target).abs() < 0.5 * rel * target
            && dem.unbalanced_ratio() < RELAX_TOL
        {
            *iterations += 1;
            return Ok(());
        }
        if dem.steps - start > SERVO_MAX_STEPS {
            return Err(PackingError::NotConverged {
                stage: "stress",
                detail: format!(
                    "mean wall stress {sig:.4e} Pa after {} steps, target {target:.4e} Pa \
                     ({:+.1} %), unbalanced force ratio {:.2e}",
                    dem.steps - start,
                    100.0 * (sig - target) / target,
                    dem.unbalanced_ratio()
                ),
            });
        }
    }
}

/// Servo gain of the stress stage (strain per step per unit (σ_target − σ)/E).
const SERVO_GAIN: f64 = 0.005;
/// Largest radius strain per step of the stress stage.
const SERVO_MAX_RATE: f64 = 1e-5;
/// Step budget of one stress stage.
const SERVO_MAX_STEPS: u64 = 400_000;

/// Pack with the PFC procedure (module docs) and report what was measured.
pub fn random_dense_with_report(
    p: &RandomPackingParams,
) -> Result<(Packing, PackingReport), PackingError> {
    validate(p)?;
    let (w, h) = (p.width, p.height);
    let r_max = p.r_min * p.radius_ratio;
    // 1. Radii.
    let target_area = (1.0 - p.target_porosity) * w * h;
    let mut rs = Stream::new(p.seed, "packing-radii");
    let mut r_full = Vec::new();
    let mut area = 0.0;
    loop {
        let r = rs.uniform(p.r_min, r_max);
        let a = PI * r * r;
        if area + a >= target_area {
            if (area + a - target_area) < (target_area - area) || r_full.is_empty() {
                r_full.push(r);
            }
            break;
        }
        r_full.push(r);
        area += a;
    }
    let n = r_full.len();
    // 2. Placement at half size, rejection of overlaps on a bucket grid.
    let r0: Vec<f64> = r_full.iter().map(|r| 0.5 * r).collect();
    let mut ps = Stream::new(p.seed, "packing-positions");
    let cell = 2.0 * 0.5 * r_max;
    let (gx, gy) = ((w / cell) as usize + 1, (h / cell) as usize + 1);
    let mut grid: Vec<Vec<u32>> = vec![Vec::new(); gx * gy];
    let mut pos: Vec<Vec2> = Vec::with_capacity(n);
    for (i, &r) in r0.iter().enumerate() {
        let mut x = Vec2::ZERO;
        for _ in 0..50 {
            x = Vec2::new(ps.uniform(r, w - r), ps.uniform(r, h - r));
            let (cx, cy) = ((x.x / cell) as usize, (x.y / cell) as usize);
            let mut free = true;
            'scan: for yy in cy.saturating_sub(1)..=(cy + 1).min(gy - 1) {
                for xx in cx.saturating_sub(1)..=(cx + 1).min(gx - 1) {
                    for &j in &grid[yy * gx + xx] {
                        let j = j as usize;
                        let l = r + r0[j];
                        if (pos[j] - x).length_squared() < l * l {
                            free = false;
                            break 'scan;
                        }
                    }
                }
            }
            if free {
                break;
            }
        }
        let (cx, cy) = ((x.x / cell) as usize, (x.y / cell) as usize);
        grid[cy.min(gy - 1) * gx + cx.min(gx - 1)].push(i as u32);
        pos.push(x);
    }
    drop(grid);
    // Spatial order (rows of cells, serpentine) for cache locality of the DEM loops; stable, so
    // deterministic.
    let key = |x: Vec2| {
        let (cx, cy) = ((x.x / cell) as usize, (x.y / cell) as usize);
        let cx = if cy % 2 == 0 {
            cx
        } else {
            gx - 1 - cx.min(gx - 1)
        };
        cy * gx + cx
    };
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by_key(|&i| key(pos[i]));
    let pos: Vec<Vec2> = order.iter().map(|&i| pos[i]).collect();
    let r_full: Vec<f64> = order.iter().map(|&i| r_full[i]).collect();
    let r0: Vec<f64> = order.iter().map(|&i| r0[i]).collect();
    // 3. Growth.
    let et = p.youngs_modulus_pa * THICKNESS;
    let inv_mass: Vec<f64> = r_full
        .iter()
        .map(|r| 1.0 / (p.density * PI * r * r * THICKNESS))
        .collect();
    let m_min = p.density * PI * p.r_min * p.r_min * THICKNESS;
    let mut dem = Dem {
        vel: vec![Vec2::ZERO; n],
        force: vec![Vec2::ZERO; n],
        pos,
        radius: r0,
        inv_mass,
        bounds: [0.0, 0.0, w, h],
        et,
        dt: 0.5 * (m_min / et).sqrt(),
        damping: 0.7,
        verlet: VerletList::new(0.2 * p.r_min),
        bp: p.broad_phase.build(),
        steps: 0,
        last_unbalanced: 0.0,
        last_contact: 0.0,
        last_contacts: 0,
        wall_force: [0.0; 4],
    };
    const RAMP: u64 = 300;
    let stages = [0.5, 0.625, 0.75, 0.875, 1.0];
    for s in stages.windows(2) {
        for k in 1..=RAMP {
            let f = s[0] + (s[1] - s[0]) * k as f64 / RAMP as f64;
            for (r, rf) in dem.radius.iter_mut().zip(&r_full) {
                *r = f * rf;
            }
            dem.step();
        }
        dem.relax(1e-2, 50, RELAX_MAX);
    }
    // 4. Isotropic stress.
    let mut stress_iterations = 0;
    match_stress(
        &mut dem,
        p.isotropic_stress_pa,
        0.05,
        &mut stress_iterations,
    )?;
    // 5. Floaters.
    let grown_from = dem.radius.clone();
    let (counts, _) = dem.contact_counts();
    let floaters_initial = counts.iter().filter(|&&c| c < 3).count();
    let mut floaters = floaters_initial;
    for _round in 0..6 {
        if floaters == 0 {
            break;
        }
        let (counts, _) = dem.contact_counts();
        for i in 0..n {
            if counts[i] < 3 {
                dem.radius[i] = (dem.radius[i] * 1.01).min(grown_from[i] * 1.05);
            }
        }
        dem.relax(FLOATER_RELAX_TOL, 100, RELAX_MAX);
        floaters = dem.contact_counts().0.iter().filter(|&&c| c < 3).count();
    }
    let sig = dem.wall_stress();
    if (sig - p.isotropic_stress_pa).abs() > 0.1 * p.isotropic_stress_pa {
        match_stress(
            &mut dem,
            p.isotropic_stress_pa,
            0.05,
            &mut stress_iterations,
        )?;
        floaters = dem.contact_counts().0.iter().filter(|&&c| c < 3).count();
    }
    let ratio = dem.unbalanced_ratio();
    let (_, pp_contacts) = dem.contact_counts();
    // 6. Bonds.
    let (bonds, bond_gap) = install_bonds(&dem.pos, &dem.radius, p.bond_gap_tolerance);
    let bounds = [0.0, 0.0, w, h];
    let porosity = crate::box_porosity(&dem.radius, bounds);
    let report = PackingReport {
        particles: n,
        steps: dem.steps,
        verlet_rebuilds: dem.verlet.rebuilds,
        wall_stress_pa: dem.wall_stress(),
        unbalanced_ratio: ratio,
        stress_iterations,
        floaters_initial,
        floaters_remaining: floaters,
        mean_contacts: 2.0 * pp_contacts as f64 / n as f64,
        mean_bonds: 2.0 * bonds.len() as f64 / n as f64,
        porosity,
    };
    let packing = Packing {
        pos: dem.pos,
        radius: dem.radius,
        bonds,
        bond_gap,
        bounds,
        porosity,
        seed: p.seed,
    };
    Ok((packing, report))
}
