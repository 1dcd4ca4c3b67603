//! The mechanical world (state) and the pipeline that steps it.
//!
//! [`MechanicsWorld`] holds every piece of simulation state; [`MechanicsPipeline`] owns only
//! scratch buffers, the neighbour search and counters, and can always be rebuilt (rapier's
//! split). One step (leapfrog form of velocity Verlet):
//! 1. walls set their velocities (servo law);
//! 2. the Verlet list is refreshed if some particle moved more than half the skin, and then the
//!    contact candidates and the particle→pair incidence (CSR) are rebuilt;
//! 3. the bond and contact kernels run over fixed-size chunks of pairs in parallel, each pair
//!    writing its own output slot;
//! 4. each particle gathers its pairs' outputs in a fixed order (CSR), adds wall and external
//!    forces and damping, and is integrated: v(t+dt/2) = v(t−dt/2) + dt F/m, x(t+dt) = x(t) +
//!    dt v(t+dt/2);
//! 5. walls move; energies are accumulated from per-chunk partial sums in chunk order.
//!
//! Because every sum has a fixed order and chunks have a fixed size, results are bit-identical
//! at any thread count.

use crate::bonds::{
    bond_kernel, bond_kernel_pair, BondConstants, BondGeometry, BondLane, BondSet, PairInput,
    PairInput2, PairOut,
};
use crate::contacts::{contact_kernel, pair_key, ContactConstants, ContactSet, GapList};
use crate::energy::EnergyAccount;
use crate::params::{
    BondLaw, ConfinementSource, DampingModel, IntegrationParameters, MaterialParameters,
};
use crate::particles::{Motion, ParticleSet};
use crate::timestep::StepEstimator;
use crate::walls::{Wall, WallControl, WallSet};
use hotfrac_core::record::CrackMode;
use hotfrac_core::{Real, Vec2, THICKNESS};
use hotfrac_neighbors::{BroadPhase, VerletList};
use rayon::prelude::*;
use std::time::Instant;

/// Fixed chunk length of the parallel loops (results do not depend on the thread count).
pub const CHUNK: usize = 1024;

/// Sign of a pair's force on side 0 (particle i) and side 1 (particle j) of a CSR item.
const SIDE_SIGN: [Real; 2] = [-1.0, 1.0];

/// A removed bond (MODEL §3.6).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Crack {
    /// Time of removal, s.
    pub time: Real,
    /// First particle.
    pub i: u32,
    /// Second particle.
    pub j: u32,
    /// Failure mode.
    pub mode: CrackMode,
    /// Midpoint at removal, m.
    pub midpoint: Vec2,
    /// Gap at bond creation, m.
    pub gap0: Real,
    /// Body-frame angle of the bond direction in i at creation.
    pub angle_i: Real,
    /// Body-frame angle of the reverse direction in j at creation.
    pub angle_j: Real,
    /// Whether it formed during a thermal stage (set by the coupler through [`MechanicsWorld::thermal_phase`]).
    pub thermal: bool,
}

/// All mechanical state.
#[derive(Clone, Debug)]
pub struct MechanicsWorld {
    /// Particles.
    pub particles: ParticleSet,
    /// Bonds.
    pub bonds: BondSet,
    /// Contact candidates.
    pub contacts: ContactSet,
    /// Walls.
    pub walls: WallSet,
    /// Extra gaps of pairs whose bond broke (Eq. 12), sorted by pair key.
    pub gaps: GapList,
    /// Cracks in order of formation.
    pub cracks: Vec<Crack>,
    /// Energy account.
    pub energy: EnergyAccount,
    /// Material.
    pub material: MaterialParameters,
    /// Integration.
    pub integration: IntegrationParameters,
    /// Simulated time, s.
    pub time: Real,
    /// Steps taken.
    pub step: u64,
    /// Current time step, s.
    pub dt: Real,
    /// Current computed stable step (before the safety factor), s.
    pub dt_stable: Real,
    /// Set by the coupler during a thermal treatment: bonds that break now are marked thermal
    /// cracks and get the extra gap of Eq. 12 (`material.extra_gap_coefficient`).
    pub thermal_phase: bool,
}

/// Errors of building or stepping a world.
#[derive(Debug, thiserror::Error)]
pub enum MechanicsError {
    /// A parameter is out of range.
    #[error("{field} = {value} is not allowed: {allowed}")]
    BadParameter {
        /// Field name.
        field: &'static str,
        /// Given value.
        value: Real,
        /// What is allowed.
        allowed: &'static str,
    },
    /// The state became non-finite.
    #[error("the simulation blew up at step {step} (t = {time:e} s): {what}")]
    NonFinite {
        /// Step.
        step: u64,
        /// Time.
        time: Real,
        /// What was found.
        what: String,
    },
}

impl MechanicsWorld {
    /// A world from particles, bonds and walls. Applies density scaling and validates parameters.
    pub fn new(
        mut particles: ParticleSet,
        bonds: BondSet,
        walls: WallSet,
        material: MaterialParameters,
        integration: IntegrationParameters,
    ) -> Result<Self, MechanicsError> {
        let sf = integration.safety_factor;
        if !(sf > 0.0 && sf <= 1.0) {
            return Err(MechanicsError::BadParameter {
                field: "safety_factor",
                value: sf,
                allowed: "0 < safety_factor ≤ 1 (the computed stable step is an upper bound; a larger step can diverge)",
            });
        }
        if !(integration.density_scaling >= 1.0 && integration.density_scaling.is_finite()) {
            return Err(MechanicsError::BadParameter {
                field: "density_scaling",
                value: integration.density_scaling,
                allowed: "a finite factor ≥ 1",
            });
        }
        if !(integration.verlet_skin > 0.0 && integration.verlet_skin <= 2.0) {
            return Err(MechanicsError::BadParameter {
                field: "verlet_skin",
                value: integration.verlet_skin,
                allowed: "0 < verlet_skin ≤ 2 (fraction of the minimum radius)",
            });
        }
        check_positive("youngs_modulus_pa", material.youngs_modulus_pa)?;
        check_positive("density", material.density)?;
        check_positive(
            "bond_tensile_strength_pa",
            material.bond_tensile_strength_pa,
        )?;
        check_positive("bond_shear_strength_pa", material.bond_shear_strength_pa)?;
        check_positive("stiffness_ratio", material.stiffness_ratio)?;
        if material.friction < 0.0 || !material.friction.is_finite() {
            return Err(MechanicsError::BadParameter {
                field: "friction",
                value: material.friction,
                allowed: "a finite coefficient ≥ 0",
            });
        }
        match integration.damping {
            DampingModel::Local { coefficient } if !(0.0..1.0).contains(&coefficient) => {
                return Err(MechanicsError::BadParameter {
                    field: "damping.local.coefficient",
                    value: coefficient,
                    allowed: "0 ≤ coefficient < 1",
                })
            }
            DampingModel::Viscous { ratio } if !(ratio >= 0.0 && ratio.is_finite()) => {
                return Err(MechanicsError::BadParameter {
                    field: "damping.viscous.ratio",
                    value: ratio,
                    allowed: "a finite ratio ≥ 0",
                })
            }
            _ => {}
        }
        if integration.density_scaling != 1.0 {
            particles.scale_density(integration.density_scaling);
        }
        Ok(Self {
            particles,
            bonds,
            contacts: ContactSet::default(),
            walls,
            gaps: GapList::new(),
            cracks: Vec::new(),
            energy: EnergyAccount::default(),
            material,
            integration,
            time: 0.0,
            step: 0,
            dt: 0.0,
            dt_stable: 0.0,
            thermal_phase: false,
        })
    }

    /// Crack opening (D_n, D_s) now (Eq. 28): D_n = max(0, d − (r_i + r_j + g0)) (0 when the
    /// pair is in contact), D_s = the tangential offset of the two material points that met at
    /// the bond when it was created.
    pub fn crack_opening(&self, c: &Crack) -> (Real, Real) {
        let p = &self.particles;
        let (i, j) = (c.i as usize, c.j as usize);
        let d = p.pos[j] - p.pos[i];
        let dist = d.length();
        let n = d / dist;
        let t = Vec2::new(-n.y, n.x);
        let (ri, rj) = (p.radius[i], p.radius[j]);
        let ai = c.angle_i + p.rot[i];
        let aj = c.angle_j + p.rot[j];
        let pi = p.pos[i] + (ri + 0.5 * c.gap0) * Vec2::new(ai.cos(), ai.sin());
        let pj = p.pos[j] + (rj + 0.5 * c.gap0) * Vec2::new(aj.cos(), aj.sin());
        let delta = pj - pi;
        let dn = (dist - (ri + rj + c.gap0)).max(0.0);
        (dn, delta.dot(t).abs())
    }

    /// Total number of particles × steps so far.
    pub fn particle_steps(&self) -> u64 {
        self.step * self.particles.len() as u64
    }
}

/// sign(x): 1, −1 or 0 (also 0 for NaN).
///
/// NOTE PERF: branch-free; the signs of the velocities are random, and the branchy form
/// mispredicted about half the time (three calls per particle and step).
#[inline(always)]
fn sgn(x: Real) -> Real {
    Real::from(x > 0.0) - Real::from(x < 0.0)
}

fn check_positive(field: &'static str, v: Real) -> Result<(), MechanicsError> {
    if v > 0.0 && v.is_finite() {
        Ok(())
    } else {
        Err(MechanicsError::BadParameter {
            field,
            value: v,
            allowed: "a finite value > 0",
        })
    }
}

/// Per-chunk partial sums of the pair kernels.
#[derive(Clone, Copy, Debug, Default)]
struct PairPartial {
    stored: Real,
    friction: Real,
    bond: Real,
    damping: Real,
    broke: u32,
}

/// Per-chunk partial sums of the particle pass.
#[derive(Clone, Copy, Debug, Default)]
struct ParticlePartial {
    kinetic: Real,
    local_damping: Real,
    wall_force: [Real; 4],
    wall_contacts: [u32; 4],
    wall_stiffness: [Real; 4],
    wall_energy: Real,
    prescribed_work: Real,
    external_work: Real,
    nonfinite: u32,
}

/// The per-particle values a pair kernel reads, packed into one 64-byte record.
///
/// NOTE PERF: a pair reads two of these (two cache lines) instead of six scattered arrays per
/// particle; the records are refreshed from the particle set at the start of every pair stage.
#[derive(Clone, Copy, Debug, Default)]
struct Kin {
    x: Vec2,
    v: Vec2,
    w: Real,
    r: Real,
    stiffness: Real,
    strength: Real,
}

/// The inputs of the bonds (i[0], j[0]) and (i[1], j[1]) in two SIMD lanes, without the contact
/// mass and inertia.
#[inline(always)]
fn pair_input2(kin: &[Kin], i: [usize; 2], j: [usize; 2]) -> PairInput2 {
    let (a0, b0, a1, b1) = (&kin[i[0]], &kin[j[0]], &kin[i[1]], &kin[j[1]]);
    let v = |x: Real, y: Real| wide::f64x2::new([x, y]);
    PairInput2 {
        xi: [v(a0.x.x, a1.x.x), v(a0.x.y, a1.x.y)],
        xj: [v(b0.x.x, b1.x.x), v(b0.x.y, b1.x.y)],
        vi: [v(a0.v.x, a1.v.x), v(a0.v.y, a1.v.y)],
        vj: [v(b0.v.x, b1.v.x), v(b0.v.y, b1.v.y)],
        wi: v(a0.w, a1.w),
        wj: v(b0.w, b1.w),
        ri: v(a0.r, a1.r),
        rj: v(b0.r, b1.r),
        strength: wide::f64x2::splat(0.5)
            * (v(a0.strength, a1.strength) + v(b0.strength, b1.strength)),
    }
}

/// The inputs of the pair (i, j) from the particle records; the contact mass and inertia only
/// with dashpots.
#[inline(always)]
fn pair_input(
    kin: &[Kin],
    mass: &[Real],
    inertia: &[Real],
    viscous: bool,
    i: usize,
    j: usize,
) -> PairInput {
    let (a, b) = (&kin[i], &kin[j]);
    PairInput {
        xi: a.x,
        xj: b.x,
        vi: a.v,
        vj: b.v,
        wi: a.w,
        wj: b.w,
        ri: a.r,
        rj: b.r,
        strength: 0.5 * (a.strength + b.strength),
        mc: if viscous {
            mass[i] * mass[j] / (mass[i] + mass[j])
        } else {
            0.0
        },
        ic: if viscous {
            inertia[i] * inertia[j] / (inertia[i] + inertia[j])
        } else {
            0.0
        },
    }
}

/// Always-on counters of the pipeline.
#[derive(Clone, Debug, Default)]
pub struct Counters {
    /// Verlet rebuilds.
    pub rebuilds: u64,
    /// Seconds in the neighbour search and list rebuilds.
    pub neighbor_seconds: f64,
    /// Seconds in the pair kernels.
    pub pair_seconds: f64,
    /// Seconds in the particle pass.
    pub particle_seconds: f64,
    /// Steps.
    pub steps: u64,
}

/// Scratch buffers, neighbour search and counters for stepping a [`MechanicsWorld`].
pub struct MechanicsPipeline {
    broad: Box<dyn BroadPhase>,
    verlet: VerletList,
    out: Vec<PairOut>,
    kin: Vec<Kin>,
    pair_partials: Vec<PairPartial>,
    particle_partials: Vec<ParticlePartial>,
    csr_offsets: Vec<u32>,
    csr_items: Vec<u32>,
    csr_fill: Vec<u32>,
    /// Particles that may touch a wall (sorted), see [`MechanicsPipeline::refresh_wall_list`].
    wall_near: Vec<u32>,
    /// Wall positions when `wall_near` was built (`None`: absent), or `None` for all when the
    /// list must be rebuilt.
    wall_ref: Option<[Option<Real>; 4]>,
    /// Cached per-bond constants (parallel to the bond list), see [`BondGeometry`].
    bond_geom: Vec<BondGeometry>,
    /// Bits of (E, k_s/k_n, σ_c, τ_c) the cache was computed with, `None` = must recompute.
    geom_key: Option<[u64; 4]>,
    estimator: StepEstimator,
    initialised: bool,
    /// Counters.
    pub counters: Counters,
}

impl MechanicsPipeline {
    /// A pipeline for `world` (uses its broad-phase choice and skin).
    pub fn new(world: &MechanicsWorld) -> Self {
        let rmin = world
            .particles
            .radius0
            .iter()
            .fold(Real::INFINITY, |a, &b| a.min(b));
        let skin = if rmin.is_finite() {
            world.integration.verlet_skin * rmin
        } else {
            1e-3
        };
        Self {
            broad: world.integration.broad_phase.build(),
            verlet: VerletList::new(skin),
            out: Vec::new(),
            kin: Vec::new(),
            pair_partials: Vec::new(),
            particle_partials: Vec::new(),
            csr_offsets: Vec::new(),
            csr_items: Vec::new(),
            csr_fill: Vec::new(),
            wall_near: Vec::new(),
            wall_ref: None,
            bond_geom: Vec::new(),
            geom_key: None,
            estimator: StepEstimator::default(),
            initialised: false,
            counters: Counters::default(),
        }
    }

    /// Name of the broad phase in use.
    pub fn broad_phase_name(&self) -> &'static str {
        self.broad.name()
    }

    /// Recompute the stable step and dt = safety × it (never increasing dt during a run except
    /// on the first call). Returns the stable step.
    pub fn update_time_step(&mut self, w: &mut MechanicsWorld) -> Real {
        self.refresh_neighbors(w, false);
        let st = self.estimator.stable_step(
            &w.particles,
            &w.bonds,
            &w.contacts,
            &w.walls,
            w.material.youngs_modulus_pa,
            w.material.stiffness_ratio,
            w.integration.damping.viscous_ratio(),
        );
        w.dt_stable = st;
        let dt = w.integration.safety_factor * st;
        w.dt = if w.dt > 0.0 { w.dt.min(dt) } else { dt };
        st
    }

    /// Force a full neighbour rebuild (after radii or positions were changed from outside).
    ///
    /// This also drops every cache derived from the bond list (the cached per-bond constants,
    /// which are rebuilt at every neighbour rebuild anyway). Radii, stiffness and strength
    /// factors and material constants may be changed between steps without calling this: the
    /// pipeline compares them with the values its caches were computed from at every step.
    pub fn invalidate_neighbors(&mut self) {
        self.initialised = false;
        self.geom_key = None;
    }

    fn refresh_neighbors(&mut self, w: &mut MechanicsWorld, force: bool) {
        let t0 = Instant::now();
        let n = w.particles.len();
        let rebuilt = if force || !self.initialised {
            self.verlet
                .force_rebuild(&mut *self.broad, &w.particles.pos, &w.particles.radius);
            true
        } else {
            self.verlet
                .update(&mut *self.broad, &w.particles.pos, &w.particles.radius)
        };
        if rebuilt || !self.initialised {
            w.contacts.rebuild(&self.verlet.pairs, &w.gaps);
            if w.bonds.alive_count() != w.bonds.len() {
                w.bonds.compact();
            }
            self.rebuild_csr(n, &w.bonds, &w.contacts);
            self.wall_ref = None;
            // Compaction renumbers bonds: recompute the cached bond constants.
            self.geom_key = None;
            self.counters.rebuilds += 1;
            self.initialised = true;
        }
        self.counters.neighbor_seconds += t0.elapsed().as_secs_f64();
    }

    fn rebuild_csr(&mut self, n: usize, bonds: &BondSet, contacts: &ContactSet) {
        let nb = bonds.len();
        let np = nb + contacts.len();
        self.out.resize(np, PairOut::default());
        self.csr_offsets.clear();
        self.csr_offsets.resize(n + 1, 0);
        let pair = |p: usize| -> (u32, u32) {
            if p < nb {
                (bonds.i[p], bonds.j[p])
            } else {
                (contacts.i[p - nb], contacts.j[p - nb])
            }
        };
        for p in 0..np {
            let (i, j) = pair(p);
            self.csr_offsets[i as usize + 1] += 1;
            self.csr_offsets[j as usize + 1] += 1;
        }
        for k in 0..n {
            self.csr_offsets[k + 1] += self.csr_offsets[k];
        }
        self.csr_items.clear();
        self.csr_items.resize(self.csr_offsets[n] as usize, 0);
        self.csr_fill.clear();
        self.csr_fill.extend_from_slice(&self.csr_offsets[..n]);
        for p in 0..np {
            let (i, j) = pair(p);
            let a = &mut self.csr_fill[i as usize];
            self.csr_items[*a as usize] = (p as u32) << 1;
            *a += 1;
            let b = &mut self.csr_fill[j as usize];
            self.csr_items[*b as usize] = ((p as u32) << 1) | 1;
            *b += 1;
        }
    }

    /// Keep the list of particles that may touch a wall current.
    ///
    /// A particle is listed if, at the Verlet list's reference positions and radii, its gap to
    /// some present wall (at the wall's position when the list is built) is below the skin. The
    /// list is rebuilt with the Verlet list and whenever a wall appears, disappears or moves by
    /// more than skin/4 from its position at the build. An unlisted particle therefore still has
    /// a gap > skin − skin/2 (its drift, counting radius growth, stays ≤ skin/2 between Verlet
    /// rebuilds) − skin/4 > 0 to every wall: skipping it in the wall loop changes nothing.
    ///
    /// NOTE PERF: the wall loop over all particles (4 walls each) cost ≈ 1.0 M of 22.9 M
    /// instructions per step of the 11.5k bench specimen (callgrind); ≈ 3.5 % of its discs are
    /// listed.
    fn refresh_wall_list(&mut self, w: &MechanicsWorld) {
        let skin = self.verlet.skin;
        let now: [Option<Real>; 4] = std::array::from_fn(|k| {
            let wall = &w.walls.walls[k];
            (wall.control != WallControl::Absent).then_some(wall.position)
        });
        if let Some(r) = &self.wall_ref {
            let moved = r.iter().zip(&now).any(|(a, b)| match (a, b) {
                // (NaN counts as moved.)
                (Some(a), Some(b)) => {
                    (a - b).abs().partial_cmp(&(0.25 * skin)) != Some(std::cmp::Ordering::Less)
                }
                (None, None) => false,
                _ => true,
            });
            if !moved {
                return;
            }
        }
        let (pos, radius) = (&self.verlet.ref_pos, &self.verlet.ref_radius);
        self.wall_near.clear();
        for i in 0..pos.len() {
            let near = w.walls.walls.iter().any(|wall| {
                if wall.control == WallControl::Absent {
                    return false;
                }
                let coord = if wall.side.is_horizontal() {
                    pos[i].y
                } else {
                    pos[i].x
                };
                let gap = (coord - wall.position) * wall.side.inward() - radius[i];
                // (NaN counts as near.)
                gap.partial_cmp(&skin) != Some(std::cmp::Ordering::Greater)
            });
            if near {
                self.wall_near.push(i as u32);
            }
        }
        self.wall_ref = Some(now);
    }

    /// Advance the world by one step.
    pub fn step(&mut self, w: &mut MechanicsWorld) -> Result<(), MechanicsError> {
        if w.dt <= 0.0 || (w.step > 0 && w.step % w.integration.dt_update_interval.max(1) == 0) {
            self.update_time_step(w);
        }
        let dt = w.dt;
        w.walls.control(dt);
        self.refresh_neighbors(w, false);

        self.pair_kernels(w);
        let nbc = w.bonds.len().div_ceil(CHUNK);

        // Record cracks (rare; sequential in bond order).
        let broke: u32 = self.pair_partials[..nbc].iter().map(|q| q.broke).sum();
        if broke > 0 {
            self.record_cracks(w, nbc);
        }

        // Particle pass.
        let t1 = Instant::now();
        self.refresh_wall_list(w);
        let wall_near = &self.wall_near;
        let alpha = match w.integration.damping {
            DampingModel::Local { coefficient } => coefficient,
            _ => 0.0,
        };
        let e_mod = w.material.youngs_modulus_pa;
        let walls = w.walls.walls;
        let np = w.particles.len();
        self.particle_partials.clear();
        self.particle_partials
            .resize(np.div_ceil(CHUNK), ParticlePartial::default());
        let out = &self.out;
        let offs = &self.csr_offsets;
        let items = &self.csr_items;
        let ps = &mut w.particles;
        let area_factor = std::f64::consts::PI / (1.0 - ps.porosity).max(1e-6);
        let (radius, mass, inertia, ext, motion, stiff) = (
            &ps.radius,
            &ps.mass,
            &ps.inertia,
            &ps.external_force,
            &ps.motion,
            &ps.stiffness_factor,
        );
        ps.pos
            .par_chunks_mut(CHUNK)
            .zip(ps.vel.par_chunks_mut(CHUNK))
            .zip(ps.rot.par_chunks_mut(CHUNK))
            .zip(ps.ang_vel.par_chunks_mut(CHUNK))
            .zip(ps.force.par_chunks_mut(CHUNK))
            .zip(ps.torque.par_chunks_mut(CHUNK))
            .zip(ps.stress.par_chunks_mut(CHUNK))
            .zip(self.particle_partials.par_iter_mut())
            .enumerate()
            .for_each(
                |(ci, (((((((pos, vel), rot), av), frc), tq), stress), part))| {
                    let base = ci * CHUNK;
                    let near_lo = wall_near.partition_point(|&q| (q as usize) < base);
                    let mut near = wall_near[near_lo..].iter().copied().peekable();
                    for k in 0..pos.len() {
                        let i = base + k;
                        let r = radius[i];
                        let mut f = Vec2::ZERO;
                        let mut t = 0.0;
                        let mut s = [0.0; 3];
                        for &it in &items[offs[i] as usize..offs[i + 1] as usize] {
                            let o = &out[(it >> 1) as usize];
                            // NOTE PERF: branch-free: side 0 is i (−f, t_i), side 1 is j (+f,
                            // t_j); the stress term n ⊗ F is the same for both sides (x_c = ±r n,
                            // f_c = ∓F) and comes precomputed.
                            let side = (it & 1) as usize;
                            f += o.f * SIDE_SIGN[side];
                            t += o.t[side];
                            s[0] += o.s[0];
                            s[1] += o.s[1];
                            s[2] += o.s[2];
                        }
                        // Walls (frictionless, k_w = 2 E t), for listed particles only.
                        let near_wall = near.next_if_eq(&(i as u32)).is_some();
                        let walls_here: &[Wall] = if near_wall { &walls } else { &[] };
                        for (wk, wall) in walls_here.iter().enumerate() {
                            if wall.control == WallControl::Absent {
                                continue;
                            }
                            let coord = if wall.side.is_horizontal() {
                                pos[k].y
                            } else {
                                pos[k].x
                            };
                            let dist = (coord - wall.position) * wall.side.inward();
                            let ov = r - dist;
                            if ov > 0.0 {
                                let kw = 2.0 * e_mod * THICKNESS * stiff[i];
                                let fw = kw * ov;
                                let fv = fw * wall.side.inward();
                                if wall.side.is_horizontal() {
                                    f.y += fv;
                                    s[1] += fw;
                                } else {
                                    f.x += fv;
                                    s[0] += fw;
                                }
                                part.wall_force[wk] += fw;
                                part.wall_contacts[wk] += 1;
                                part.wall_stiffness[wk] += kw;
                                part.wall_energy += 0.5 * fw * ov;
                            }
                        }
                        let ap = area_factor * r * r;
                        // The pair terms above lack the branch length r: σ = (r/A_p) Σ n ⊗ F.
                        let scale = r / ap;
                        stress[k] = [s[0] * scale, s[1] * scale, s[2] * scale];
                        // Wall terms were added as force; they need r/A_p too, which `scale` did.
                        f += ext[i];
                        part.external_work += ext[i].dot(vel[k]) * dt;
                        let v_old = vel[k];
                        let w_old = av[k];
                        match motion[i] {
                            Motion::Free => {
                                let mut fd = Vec2::ZERO;
                                let mut td = 0.0;
                                if alpha > 0.0 {
                                    fd = Vec2::new(
                                        -alpha * f.x.abs() * sgn(vel[k].x),
                                        -alpha * f.y.abs() * sgn(vel[k].y),
                                    );
                                    td = -alpha * t.abs() * sgn(av[k]);
                                }
                                vel[k] += (f + fd) * (dt / mass[i]);
                                av[k] += (t + td) * (dt / inertia[i]);
                                // Dissipation of local damping: −F_d · v at mid-step.
                                part.local_damping -= (fd.dot(0.5 * (v_old + vel[k]))
                                    + td * 0.5 * (w_old + av[k]))
                                    * dt;
                                pos[k] += vel[k] * dt;
                                rot[k] += av[k] * dt;
                            }
                            Motion::Prescribed => {
                                // The grip supplies −f to keep its velocity.
                                part.prescribed_work -= f.dot(vel[k]) * dt;
                                pos[k] += vel[k] * dt;
                            }
                        }
                        frc[k] = f;
                        tq[k] = t;
                        // Kinetic energy at time t, from the mean of the two half-step
                        // velocities, to match the stored energy at the positions x(t).
                        let vm = 0.5 * (v_old + vel[k]);
                        let wm = 0.5 * (w_old + av[k]);
                        let ke = 0.5 * mass[i] * vm.length_squared() + 0.5 * inertia[i] * wm * wm;
                        if !ke.is_finite() || !pos[k].is_finite() {
                            part.nonfinite += 1;
                        }
                        part.kinetic += ke;
                    }
                },
            );
        self.counters.particle_seconds += t1.elapsed().as_secs_f64();

        // Reductions in chunk order.
        let mut kinetic = 0.0;
        let mut local = 0.0;
        let mut wall_energy = 0.0;
        let mut work = 0.0;
        let mut nonfinite = 0;
        let mut wf = [0.0; 4];
        let mut wc = [0u32; 4];
        let mut wkk = [0.0; 4];
        for q in &self.particle_partials {
            kinetic += q.kinetic;
            local += q.local_damping;
            wall_energy += q.wall_energy;
            work += q.prescribed_work + q.external_work;
            nonfinite += q.nonfinite;
            for k in 0..4 {
                wf[k] += q.wall_force[k];
                wc[k] += q.wall_contacts[k];
                wkk[k] += q.wall_stiffness[k];
            }
        }
        for (k, wall) in w.walls.walls.iter_mut().enumerate() {
            wall.force = wf[k];
            wall.contacts = wc[k];
            wall.stiffness = wkk[k];
            // Work of the wall on the particles over this step.
            work += wf[k] * wall.velocity * wall.side.inward() * dt;
        }
        w.walls.advance(dt);
        let mut stored = wall_energy;
        let mut friction = 0.0;
        let mut bond = 0.0;
        let mut damping = local;
        for q in &self.pair_partials {
            stored += q.stored;
            friction += q.friction;
            bond += q.bond;
            damping += q.damping;
        }
        w.energy
            .add_step(work, kinetic, stored, damping, friction, bond);
        w.time += dt;
        w.step += 1;
        self.counters.steps += 1;
        if nonfinite > 0 {
            return Err(MechanicsError::NonFinite {
                step: w.step,
                time: w.time,
                what: format!("{nonfinite} particles have a non-finite position or velocity"),
            });
        }
        Ok(())
    }

    /// Run the bond and contact kernels once at the current state (Eq. 1–7, 14–15): every
    /// pair's force, torques and energy terms land in the pipeline's output slots. `step` calls
    /// this; it is public so that benchmarks can time the kernels alone. The neighbour lists
    /// must be current (call after at least one `step`).
    pub fn pair_kernels(&mut self, w: &mut MechanicsWorld) {
        let dt = w.dt;
        let t0 = Instant::now();
        let mat = &w.material;
        let beta = w.integration.damping.viscous_ratio();
        let bc = BondConstants {
            e: mat.youngs_modulus_pa,
            ratio: mat.stiffness_ratio,
            sigma_c: mat.bond_tensile_strength_pa,
            tau_c: mat.bond_shear_strength_pa,
            inv_e: 1.0 / mat.youngs_modulus_pa,
            inv_ratio: 1.0 / mat.stiffness_ratio,
            inv_sigma_c: 1.0 / mat.bond_tensile_strength_pa,
            inv_tau_c: 1.0 / mat.bond_shear_strength_pa,
            n_d: mat.degradation_n_d_per_mpa,
            applied_sigma3_mpa: match mat.confinement {
                ConfinementSource::LocalStress => -1.0,
                ConfinementSource::AppliedMpa(s) => s.max(0.0),
            },
            moment_factor: mat.bond_moment_factor,
            onset_n: (1.0 - 1e-6) / (mat.youngs_modulus_pa / mat.bond_tensile_strength_pa),
            onset_s: (1.0 - 1e-6)
                / (mat.stiffness_ratio * mat.youngs_modulus_pa / mat.bond_shear_strength_pa),
            elastic_shortcut: mat.bond_moment_factor >= 0.0,
            brittle: mat.bond_law == BondLaw::Brittle,
            beta,
            dt,
        };
        let cc = ContactConstants {
            e: mat.youngs_modulus_pa,
            ratio: mat.stiffness_ratio,
            friction: mat.friction,
            beta,
            dt,
        };
        let nb = w.bonds.len();
        let nbc = nb.div_ceil(CHUNK);
        let ncc = w.contacts.len().div_ceil(CHUNK);
        self.pair_partials.clear();
        self.pair_partials.resize(nbc + ncc, PairPartial::default());
        let (out_b, out_c) = self.out.split_at_mut(nb);
        let (pp_b, pp_c) = self.pair_partials.split_at_mut(nbc);
        let p = &w.particles;
        // Refresh the particle records, noting whether a radius or strength factor changed
        // since the last call (the cached bond constants depend on them).
        let mut changed = self.kin.len() != p.len();
        if changed {
            self.kin.clear();
            self.kin.resize(p.len(), Kin::default());
        }
        // NOTE PERF: the refresh runs in parallel chunks on large scenes (it was the only
        // sequential part of the pair stage; 11.5k bench specimen, 2 threads, fastest of 30
        // rounds: pairs 703–756 → 649–690 µs, 1 thread unchanged); the change flags are OR-ed,
        // so the result does not depend on the thread count.
        let refresh = |ci: usize, ks: &mut [Kin]| -> u64 {
            let base = ci * CHUNK;
            let end = base + ks.len();
            let rows = ks
                .iter_mut()
                .zip(&p.radius[base..end])
                .zip(&p.strength_factor[base..end])
                .zip(&p.pos[base..end])
                .zip(&p.vel[base..end])
                .zip(&p.ang_vel[base..end])
                .zip(&p.stiffness_factor[base..end]);
            let mut diff = 0u64;
            for ((((((k, &r), &strength), &x), &v), &w), &stiffness) in rows {
                diff |= (k.r.to_bits() ^ r.to_bits()) | (k.strength.to_bits() ^ strength.to_bits());
                *k = Kin {
                    x,
                    v,
                    w,
                    r,
                    stiffness,
                    strength,
                };
            }
            diff
        };
        let diff = if p.len() > 4 * CHUNK {
            self.kin
                .par_chunks_mut(CHUNK)
                .enumerate()
                .map(|(ci, ks)| refresh(ci, ks))
                .reduce(|| 0, |a, b| a | b)
        } else {
            self.kin
                .chunks_mut(CHUNK)
                .enumerate()
                .fold(0, |a, (ci, ks)| a | refresh(ci, ks))
        };
        changed |= diff != 0;
        let key = [bc.e, bc.ratio, bc.sigma_c, bc.tau_c].map(Real::to_bits);
        let refresh_geom = changed || self.geom_key != Some(key) || self.bond_geom.len() != nb;
        if self.bond_geom.len() != nb {
            self.bond_geom.resize(nb, BondGeometry::default());
        }
        self.geom_key = Some(key);
        let kin = &self.kin;
        // NOTE PERF: the contact mass and inertia cost two divisions per pair and are used by
        // the dashpots only.
        let viscous = beta > 0.0;
        let (mass, inertia) = (&p.mass, &p.inertia);
        // NOTE PERF: a plain closure here was not inlined (≈ 30 instructions per pair of call
        // and copy overhead; callgrind 21.0 → 20.5 M instructions per step); the function
        // below is forced inline.
        let input = |i: usize, j: usize| pair_input(kin, mass, inertia, viscous, i, j);
        let need_s3 = bc.applied_sigma3_mpa < 0.0 && !bc.brittle;
        let pair_simd = crate::bonds::pair_kernel_applies(&bc);
        // Bonds and contacts run as two parallel loops, one after the other.
        let bond_state = &mut w.bonds.state;
        let bond_plastic = &mut w.bonds.plastic;
        let bond_gap0 = &w.bonds.gap0;
        let contact_state = &mut w.contacts.state;
        let (bi, bj) = (&w.bonds.i, &w.bonds.j);
        let (ci_, cj_) = (&w.contacts.i, &w.contacts.j);
        let bond_geom = &mut self.bond_geom;
        let mut run_bonds = || {
            bond_state
                .par_chunks_mut(CHUNK)
                .zip(bond_plastic.par_chunks_mut(CHUNK))
                .zip(bond_geom.par_chunks_mut(CHUNK))
                .zip(out_b.par_chunks_mut(CHUNK))
                .zip(pp_b.par_iter_mut())
                .enumerate()
                .for_each(|(ci, ((((st, pl), geom), out), part))| {
                    let base = ci * CHUNK;
                    let end = base + st.len();
                    let (bi, bj, gap0) = (&bi[base..end], &bj[base..end], &bond_gap0[base..end]);
                    let refresh = |geom: &mut BondGeometry, i: usize, j: usize| {
                        if refresh_geom {
                            let strength = 0.5 * (kin[i].strength + kin[j].strength);
                            *geom = BondGeometry::new(kin[i].r, kin[j].r, strength, &bc);
                        }
                    };
                    let add = |part: &mut PairPartial, ev: crate::bonds::BondEvent| {
                        part.stored += ev.stored;
                        part.bond += ev.dissipated;
                        part.damping += ev.damping;
                        part.broke += ev.broke as u32;
                    };
                    let scalar = |st: &mut crate::bonds::BondState,
                                  pl: &mut crate::bonds::BondPlastic,
                                  geom: &BondGeometry,
                                  out: &mut PairOut,
                                  i: usize,
                                  j: usize,
                                  gap0: Real| {
                        // NOTE PERF: σ3 of the pair's mean stress needs a square root; it is
                        // computed only for bonds past their damage onset.
                        let s3 = || {
                            if need_s3 {
                                let a = p.stress[i];
                                let b = p.stress[j];
                                crate::particles::principal([
                                    0.5 * (a[0] + b[0]),
                                    0.5 * (a[1] + b[1]),
                                    0.5 * (a[2] + b[2]),
                                ])
                                .1
                            } else {
                                0.0
                            }
                        };
                        bond_kernel(st, pl, gap0, &input(i, j), geom, &bc, s3, out)
                    };
                    // NOTE PERF: zipped slices instead of indices drop seven bounds checks per
                    // bond; bonds go two at a time through the SIMD kernel when both are on
                    // its elastic path.
                    let mut k = 0;
                    if pair_simd {
                        let pairs = st
                            .chunks_exact_mut(2)
                            .zip(pl.chunks_exact_mut(2))
                            .zip(geom.chunks_exact_mut(2))
                            .zip(out.chunks_exact_mut(2))
                            .zip(bi.chunks_exact(2))
                            .zip(bj.chunks_exact(2))
                            .zip(gap0.chunks_exact(2));
                        for ((((((st, pl), geom), out), bi), bj), gap0) in pairs {
                            let (ia, ja) = (bi[0] as usize, bj[0] as usize);
                            let (ib, jb) = (bi[1] as usize, bj[1] as usize);
                            let [ga, gb] = geom else { unreachable!() };
                            refresh(ga, ia, ja);
                            refresh(gb, ib, jb);
                            let [sa, sb] = st else { unreachable!() };
                            let [oa, ob] = out else { unreachable!() };
                            let p2 = pair_input2(kin, [ia, ib], [ja, jb]);
                            let mut la = BondLane {
                                s: &mut *sa,
                                gap0: gap0[0],
                                g: ga,
                                out: &mut *oa,
                            };
                            let mut lb = BondLane {
                                s: &mut *sb,
                                gap0: gap0[1],
                                g: gb,
                                out: &mut *ob,
                            };
                            if let Some([ea, eb]) = bond_kernel_pair(&mut la, &mut lb, &p2, &bc) {
                                add(part, ea);
                                add(part, eb);
                            } else {
                                let [pa, pb] = pl else { unreachable!() };
                                add(part, scalar(sa, pa, ga, oa, ia, ja, gap0[0]));
                                add(part, scalar(sb, pb, gb, ob, ib, jb, gap0[1]));
                            }
                        }
                        k = st.len() / 2 * 2;
                    }
                    let rows = st[k..]
                        .iter_mut()
                        .zip(pl[k..].iter_mut())
                        .zip(geom[k..].iter_mut())
                        .zip(out[k..].iter_mut())
                        .zip(&bi[k..])
                        .zip(&bj[k..])
                        .zip(&gap0[k..]);
                    for ((((((st, pl), geom), out), &i), &j), &gap0) in rows {
                        let (i, j) = (i as usize, j as usize);
                        refresh(geom, i, j);
                        add(part, scalar(st, pl, geom, out, i, j, gap0));
                    }
                });
        };
        let mut run_contacts = || {
            contact_state
                .par_chunks_mut(CHUNK)
                .zip(out_c.par_chunks_mut(CHUNK))
                .zip(pp_c.par_iter_mut())
                .enumerate()
                .for_each(|(ci, ((st, out), part))| {
                    let base = ci * CHUNK;
                    let end = base + st.len();
                    let rows = st
                        .iter_mut()
                        .zip(out.iter_mut())
                        .zip(&ci_[base..end])
                        .zip(&cj_[base..end]);
                    for (((st, out), &i), &j) in rows {
                        let (i, j) = (i as usize, j as usize);
                        // NOTE PERF: about a quarter of the candidates do not touch; they skip
                        // gathering their inputs.
                        if !crate::contacts::touching(st, kin[i].x, kin[j].x, kin[i].r, kin[j].r) {
                            let mut ev = crate::contacts::ContactEvent::default();
                            crate::contacts::release(st, &mut ev);
                            *out = PairOut::default();
                            part.friction += ev.friction;
                            continue;
                        }
                        let sf = 0.5 * (kin[i].stiffness + kin[j].stiffness);
                        let ev = contact_kernel(st, &input(i, j), &cc, sf, out);
                        part.stored += ev.stored;
                        part.friction += ev.friction;
                        part.damping += ev.damping;
                    }
                });
        };
        // NOTE PERF: one parallel loop after the other, not `rayon::join` of the two: nested in
        // a join, each loop's chunks interleave on both threads and the pair stage scaled
        // poorly (11.5k bench specimen, 2 threads, fastest of 20 rounds: 0.887 → 0.750 ms per
        // step; bonds 173 µs and contacts 224 µs in turn against 537 µs joined).
        run_bonds();
        run_contacts();
        self.counters.pair_seconds += t0.elapsed().as_secs_f64();
    }

    fn record_cracks(&mut self, w: &mut MechanicsWorld, nbc: usize) {
        for c in 0..nbc {
            if self.pair_partials[c].broke == 0 {
                continue;
            }
            let end = ((c + 1) * CHUNK).min(w.bonds.len());
            for b in c * CHUNK..end {
                let s = &mut w.bonds.state[b];
                if s.alive || s.recorded {
                    continue;
                }
                let (i, j) = (w.bonds.i[b], w.bonds.j[b]);
                let p = &w.particles;
                let mid = 0.5 * (p.pos[i as usize] + p.pos[j as usize]);
                w.cracks.push(Crack {
                    time: w.time,
                    i,
                    j,
                    mode: if s.normal_dominated {
                        CrackMode::Tensile
                    } else {
                        CrackMode::Shear
                    },
                    midpoint: mid,
                    gap0: w.bonds.gap0[b],
                    angle_i: w.bonds.angle_i[b],
                    angle_j: w.bonds.angle_j[b],
                    thermal: w.thermal_phase,
                });
                s.recorded = true;
                let g = w.material.extra_gap_coefficient
                    * (p.radius0[i as usize] + p.radius0[j as usize]);
                // Eq. 12: the extra gap goes to bonds broken during a thermal phase (thermal
                // cracks), docs/model.md.
                if g > 0.0 && w.thermal_phase {
                    let key = pair_key(i, j);
                    let pos = w.gaps.partition_point(|e| e.0 < key);
                    w.gaps.insert(pos, (key, g));
                    w.contacts.set_gap(i, j, g);
                }
            }
        }
    }
}
