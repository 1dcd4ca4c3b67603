//! The mechanical world (state) and the pipeline that steps it.
//!
//! [`MechanicsWorld`] holds every piece of simulation state; [`MechanicsPipeline`] owns only
//! scratch buffers, the neighbour search and counters, and can always be rebuilt (rapier's
//! split). One step (leapfrog form of velocity Verlet):
//! 1. walls set their velocities (servo law);
//! 2. the Verlet list is refreshed if some particle moved more than half the skin, and then the
//!    contact candidates and the particle→pair incidence (CSR) are rebuilt;
//! 3. one sweep over blocks of particles (`crate::sweep`) runs the bond and contact kernels of
//!    the pairs whose first particle lies in the block, each pair writing its own output slot,
//!    and then integrates the block's particles: each gathers its pairs' outputs in a fixed
//!    order, adds wall and external forces and damping, and moves: v(t+dt/2) = v(t−dt/2) +
//!    dt F/m, x(t+dt) = x(t) + dt v(t+dt/2). Segments of blocks run in parallel; the few
//!    particles with a pair in an earlier segment are integrated after the sweep;
//! 4. walls move; energies are accumulated from per-block partial sums in block order.
//!
//! Because every sum has a fixed order and the blocks are fixed by the particle count, results
//! are bit-identical at any thread count.

use crate::bonds::{BondConstants, BondGeometry, BondSet};
use crate::contacts::{ContactConstants, ContactSet, GapList};
use crate::energy::EnergyAccount;
use crate::pair::{pair_key, PairOut};
use crate::params::{
    BondLaw, ConfinementSource, DampingModel, IntegrationParameters, MaterialParameters,
};
use crate::particles::ParticleSet;
use crate::sweep::{
    run_deferred, Kin, OutView, PairCtx, PairPartial, ParticleCtx, ParticleMut, ParticlePartial,
    Segments, SweepLayout,
};
use crate::timestep::StepEstimator;
use crate::walls::{WallControl, WallSet};
use hotfrac_core::record::{CrackCause, CrackMode};
use hotfrac_core::{Real, Vec2};
use hotfrac_neighbors::{BroadPhase, VerletList};
use rayon::prelude::*;
use std::time::Instant;

/// Steps between re-orderings of the contacts by touching state (`SweepLayout::order_contacts`).
const ORDER_EVERY: u64 = 256;

/// Fixed chunk length of the parallel loops (results do not depend on the thread count).
pub const CHUNK: usize = 1024;

/// A removed bond (MODEL §3.6).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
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
    /// What made it: the coupler's [`MechanicsWorld::crack_cause`] when the bond broke.
    pub cause: CrackCause,
}

/// A reader's position in the break events of a world ([`MechanicsWorld::cracks`] is the
/// append-only log of every bond removal: which pair, where, when, how).
///
/// Each consumer (the domain topology, a recorder) keeps its own cursor, so draining never
/// mutates the world and several consumers see every event once, in order of formation.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct BreakCursor {
    next: usize,
}

impl BreakCursor {
    /// A cursor at the start of the log (sees every break).
    pub fn new() -> Self {
        Self::default()
    }

    /// A cursor past every break that exists now (sees only later ones).
    pub fn at_end(w: &MechanicsWorld) -> Self {
        Self {
            next: w.cracks.len(),
        }
    }

    /// The breaks since the last drain, in order of formation; the cursor moves past them.
    pub fn drain<'a>(&mut self, w: &'a MechanicsWorld) -> &'a [Crack] {
        let new = &w.cracks[self.next.min(w.cracks.len())..];
        self.next = w.cracks.len();
        new
    }
}

/// All mechanical state.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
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
    /// Set by the coupler to the cause of the stage that runs (MODEL §7): bonds that break now
    /// are recorded with it. Cracks of cause [`CrackCause::Thermal`] get the extra gap of Eq. 12
    /// (`material.extra_gap_coefficient`). Default [`CrackCause::Mechanical`].
    pub crack_cause: CrackCause,
    /// Revision of the bond topology: incremented at every step in which a bond was removed.
    /// A consumer that cached something derived from the bonded pairs (domains, conduction
    /// links) re-derives it when this changed. Pair identity is the particle pair `(i, j)`,
    /// `i < j`, which survives neighbour rebuilds (contact candidates are re-listed, sorted by
    /// that key, at every rebuild).
    pub topology_revision: u64,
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
            crack_cause: CrackCause::Mechanical,
            topology_revision: 0,
        })
    }

    /// Crack opening (D_n, D_s) now (Eq. 28): D_n = max(0, d − (r_i + r_j + g0)) (0 when the
    /// pair is in contact), D_s = the tangential offset of the two material points that met at
    /// the bond when it was created.
    pub fn crack_opening(&self, c: &Crack) -> (Real, Real) {
        self.pair_opening(c.i, c.j, c.gap0, c.angle_i, c.angle_j)
    }

    /// The same opening (Eq. 28) for the bond `k` of [`MechanicsWorld::bonds`], alive or not:
    /// D_n = max(0, u_n) with u_n = d − (r_i + r_j + g0) the bond's normal displacement, D_s
    /// the tangential offset of its two material points.
    pub fn bond_opening(&self, k: usize) -> (Real, Real) {
        let b = &self.bonds;
        self.pair_opening(b.i[k], b.j[k], b.gap0[k], b.angle_i[k], b.angle_j[k])
    }

    /// The opening (D_n, D_s) of Eq. 28 of the pair (i, j) bonded with gap `gap0` and body-frame
    /// angles `angle_i`, `angle_j` at creation.
    fn pair_opening(
        &self,
        i: u32,
        j: u32,
        gap0: Real,
        angle_i: Real,
        angle_j: Real,
    ) -> (Real, Real) {
        let p = &self.particles;
        let (i, j) = (i as usize, j as usize);
        let d = p.pos[j] - p.pos[i];
        let dist = d.length();
        let n = d / dist;
        let t = Vec2::new(-n.y, n.x);
        let (ri, rj) = (p.radius[i], p.radius[j]);
        let ai = angle_i + p.rot[i];
        let aj = angle_j + p.rot[j];
        let pi = p.pos[i] + (ri + 0.5 * gap0) * Vec2::new(ai.cos(), ai.sin());
        let pj = p.pos[j] + (rj + 0.5 * gap0) * Vec2::new(aj.cos(), aj.sin());
        let delta = pj - pi;
        let dn = (dist - (ri + rj + gap0)).max(0.0);
        (dn, delta.dot(t).abs())
    }

    /// The compressive normal force of the contact of the pair (i, j) now (N/m, compression
    /// positive), 0 when the pair does not touch.
    pub fn contact_compression(&self, i: u32, j: u32) -> Real {
        let c = &self.contacts;
        let k = crate::pair::pair_key(i.min(j), i.max(j));
        // The candidates are sorted by pair key (ContactSet).
        let (mut lo, mut hi) = (0, c.i.len());
        while lo < hi {
            let mid = (lo + hi) / 2;
            if crate::pair::pair_key(c.i[mid], c.j[mid]) < k {
                lo = mid + 1;
            } else {
                hi = mid;
            }
        }
        if lo < c.i.len() && crate::pair::pair_key(c.i[lo], c.j[lo]) == k {
            c.state[lo].fn_.max(0.0)
        } else {
            0.0
        }
    }

    /// Total number of particles × steps so far.
    pub fn particle_steps(&self) -> u64 {
        self.step * self.particles.len() as u64
    }

    /// Call between two steps after `particles.external_force` was replaced, with `old` the
    /// forces before: books the work the energy account would otherwise miss. A step books
    /// an external force F_n as F_n · (x_n − x_{n−1}), but the leapfrog's kinetic energy
    /// follows ½ (F_{n−1} + F_n) · (x_n − x_{n−1}) (the trapezoid rule, as the pair kernels
    /// book their springs); the two agree while the force is constant. For a force replaced
    /// between the steps the difference ½ (F_old − F_new) · v dt is booked here (v dt the
    /// next step's x_n − x_{n−1}: the velocities and step of the last step). A force that
    /// changes with the motion (a fluid pressure falling as its domain opens) otherwise left a
    /// drift in the account.
    pub fn external_force_replaced(&mut self, old: &[Vec2]) {
        let p = &self.particles;
        let mut work = 0.0;
        for ((f_old, f_new), v) in old.iter().zip(&p.external_force).zip(&p.vel) {
            work += 0.5 * (*f_old - *f_new).dot(*v);
        }
        self.energy.add_work(work * self.dt);
    }
}

/// sign(x): 1, −1 or 0 (also 0 for NaN).
///
/// NOTE PERF: branch-free; the signs of the velocities are random, and the branchy form
/// mispredicted about half the time (three calls per particle and step).
#[inline(always)]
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

/// The constants and switches of one step's pair kernels.
struct PairConfig {
    bc: BondConstants,
    cc: ContactConstants,
    viscous: bool,
    need_s3: bool,
    pair_simd: bool,
    refresh_geom: bool,
}

/// Always-on counters of the pipeline.
#[derive(Clone, Debug, Default)]
pub struct Counters {
    /// Verlet rebuilds.
    pub rebuilds: u64,
    /// Seconds in the neighbour search and list rebuilds.
    pub neighbor_seconds: f64,
    /// Seconds in the pair stage: the particle records' refresh and the sweep of pairs fused
    /// with the particle updates (see the module docs).
    pub pair_seconds: f64,
    /// Seconds in the particle updates after the sweep (deferred particles with a pair outside
    /// their join-tree node; none on row-ordered specimens).
    pub particle_seconds: f64,
    /// Steps.
    pub steps: u64,
}

/// The two things a [`MechanicsPipeline`] keeps between steps that decide later bits: the
/// Verlet list's reference positions and radii (when the next neighbour rebuild happens) and
/// the contact order of the sweep (the order of the per-block energy sums). Everything else
/// of the pipeline is rebuilt from the world; the candidate pairs are the world's contacts.
/// A checkpoint stores this so that a resumed run equals an uninterrupted one to the bit.
#[derive(Clone, Debug, Default, serde::Serialize, serde::Deserialize)]
pub struct NeighborMemo {
    /// Whether the neighbour lists were built (false: the next step rebuilds them anyway).
    pub built: bool,
    /// Positions at the last rebuild, m.
    pub ref_pos: Vec<Vec2>,
    /// Radii at the last rebuild, m.
    pub ref_radius: Vec<Real>,
    /// The sweep's contact order, if made after the last rebuild.
    pub contact_order: Option<Vec<u32>>,
}

/// Scratch buffers, neighbour search and counters for stepping a [`MechanicsWorld`].
pub struct MechanicsPipeline {
    broad: Box<dyn BroadPhase>,
    verlet: VerletList,
    out: Vec<PairOut>,
    kin: Vec<Kin>,
    pub(crate) layout: SweepLayout,
    /// Pair partial sums per block, bonds and contacts.
    pp_b: Vec<PairPartial>,
    pp_c: Vec<PairPartial>,
    /// Particle partial sums per block, and per segment for deferred particles.
    pp_part: Vec<ParticlePartial>,
    pp_def: Vec<ParticlePartial>,
    /// The stresses the step writes (swapped with the particle set's after the step).
    stress_next: Vec<[Real; 3]>,
    /// Tests only: run all pairs first and then all particles (the order the fused sweep must
    /// reproduce bit for bit).
    #[cfg(test)]
    pub(crate) unfused: bool,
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
            layout: SweepLayout::default(),
            pp_b: Vec::new(),
            pp_c: Vec::new(),
            pp_part: Vec::new(),
            pp_def: Vec::new(),
            stress_next: Vec::new(),
            #[cfg(test)]
            unfused: false,
            wall_near: Vec::new(),
            wall_ref: None,
            bond_geom: Vec::new(),
            geom_key: None,
            estimator: StepEstimator::default(),
            initialised: false,
            counters: Counters::default(),
        }
    }

    /// What this pipeline keeps between steps that decides later bits ([`NeighborMemo`]).
    pub fn memo(&self) -> NeighborMemo {
        if !self.initialised {
            return NeighborMemo::default();
        }
        NeighborMemo {
            built: true,
            ref_pos: self.verlet.ref_pos.clone(),
            ref_radius: self.verlet.ref_radius.clone(),
            contact_order: self.layout.current_order().map(<[u32]>::to_vec),
        }
    }

    /// A pipeline for `world` in the state a pipeline with [`memo`](Self::memo) `memo` had:
    /// the candidate pairs are the world's contacts, the layout is rebuilt from its bonds
    /// and contacts, the caches (bond constants, wall list) are recomputed at the next step.
    pub fn restore(world: &MechanicsWorld, memo: NeighborMemo) -> Self {
        let mut p = Self::new(world);
        let n = world.particles.len();
        if !memo.built || memo.ref_pos.len() != n || memo.ref_radius.len() != n {
            return p;
        }
        let c = &world.contacts;
        let pairs = c.i.iter().zip(&c.j).map(|(&i, &j)| (i, j)).collect();
        p.verlet = VerletList::restore(p.verlet.skin, pairs, memo.ref_pos, memo.ref_radius);
        p.rebuild_csr(n, &world.bonds, &world.contacts);
        if let Some(order) = memo.contact_order {
            if order.len() == c.len() {
                p.layout.restore_order(order);
            }
        }
        p.initialised = true;
        p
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
            // The sweep needs the bonds sorted by (i, j) (BondSet::new stores them so).
            w.bonds.sort();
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
        // All slots zero: a contact candidate that has never touched writes nothing to its slot.
        self.out.clear();
        self.out
            .resize(bonds.len() + contacts.len(), PairOut::default());
        self.layout.rebuild(n, bonds, contacts);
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
        self.layout.set_wall_flags(&self.wall_near);
        self.wall_ref = Some(now);
    }

    /// Advance the world by one step.
    pub fn step(&mut self, w: &mut MechanicsWorld) -> Result<(), MechanicsError> {
        // Each wall's force at the last step and its move since (x_n − x_{n−1}, inward): the
        // wall's work over that move is booked by the trapezoid rule below.
        let last: [(Real, Real); 4] = std::array::from_fn(|k| {
            let wl = &w.walls.walls[k];
            (wl.force, wl.velocity * wl.side.inward() * w.dt)
        });
        if w.dt <= 0.0
            || (w.step > 0
                && w.step
                    .is_multiple_of(w.integration.dt_update_interval.max(1)))
        {
            self.update_time_step(w);
        }
        let dt = w.dt;
        w.walls.control(dt);
        self.refresh_neighbors(w, false);
        if !self.layout.order_current() || w.step.is_multiple_of(ORDER_EVERY) {
            self.layout.order_contacts(&w.contacts.state);
        }
        self.refresh_wall_list(w);

        // Pairs and particles in one sweep (crate::sweep), then the deferred particles.
        let cfg = self.prepare_pairs(w);
        self.sweep(w, &cfg, true);

        // Record cracks (rare; sequential in bond order).
        let broke: u32 = self.pp_b.iter().map(|q| q.broke).sum();
        if broke > 0 {
            self.record_cracks(w);
        }

        // Reductions in block order (then the deferred particles in segment order).
        let mut kinetic = 0.0;
        let mut local = 0.0;
        let mut wall_energy = 0.0;
        let mut work = 0.0;
        let mut nonfinite = 0;
        let mut wf = [0.0; 4];
        let mut wc = [0u32; 4];
        let mut wkk = [0.0; 4];
        for q in self.pp_part.iter().chain(&self.pp_def) {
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
        let mut ww = 0.0;
        for (k, wall) in w.walls.walls.iter_mut().enumerate() {
            wall.force = wf[k];
            wall.contacts = wc[k];
            wall.stiffness = wkk[k];
            // Work of the wall on the particles over its last move x_{n−1} → x_n, by the
            // trapezoid rule ½ (F_{n−1} + F_n) Δx, to match the wall energy stored at x_n (exact
            // for the linear wall spring). The forward rule F_n Δx_{n+1} booked −k Δx² per
            // in-and-out cycle of a servo wall (−0.33 J/m in 0.05 ms in the 25 °C, 5 MPa
            // injection once its jacket lifted: docs/hydraulic-fracturing.md).
            let (f_last, moved) = last[k];
            ww += 0.5 * (f_last + wf[k]) * moved;
        }
        work += ww;
        w.walls.advance(dt);
        let mut stored = wall_energy;
        let mut friction = 0.0;
        let mut bond = 0.0;
        let mut damping = local;
        for q in self.pp_b.iter().chain(&self.pp_c) {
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

    /// Refresh the particle records and the cached bond constants, size the partial sums, and
    /// return the constants of this step's pair kernels.
    fn prepare_pairs(&mut self, w: &MechanicsWorld) -> PairConfig {
        let dt = w.dt;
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
        let nblk = self.layout.n_blocks();
        for v in [&mut self.pp_b, &mut self.pp_c] {
            v.clear();
            v.resize(nblk, PairPartial::default());
        }
        self.pp_part.clear();
        self.pp_part.resize(nblk, ParticlePartial::default());
        self.pp_def.clear();
        self.pp_def
            .resize(self.layout.n_segments(), ParticlePartial::default());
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
        PairConfig {
            bc,
            cc,
            viscous: beta > 0.0,
            need_s3: bc.applied_sigma3_mpa < 0.0 && !bc.brittle,
            pair_simd: crate::bonds::pair_kernel_applies(&bc),
            refresh_geom,
        }
    }

    /// Run the bond and contact kernels once at the current state (Eq. 1–7, 14–15): every
    /// pair's force, torques and energy terms land in the pipeline's output slots. `step` runs
    /// the same kernels fused with the particle updates; this is public so that benchmarks can
    /// time the kernels alone. The neighbour lists must be current (call after at least one
    /// `step`).
    pub fn pair_kernels(&mut self, w: &mut MechanicsWorld) {
        let cfg = self.prepare_pairs(w);
        self.sweep(w, &cfg, false);
    }

    /// The sweep of `crate::sweep` over all segments: the pair kernels, and with `integrate`
    /// the particle updates (the deferred ones after the sweep) and the new stresses.
    fn sweep(&mut self, w: &mut MechanicsWorld, cfg: &PairConfig, integrate: bool) {
        let t0 = Instant::now();
        let dt = w.dt;
        let nseg = self.layout.n_segments();
        self.stress_next.resize(w.particles.len(), [0.0; 3]);
        let alpha = match w.integration.damping {
            DampingModel::Local { coefficient } => coefficient,
            _ => 0.0,
        };
        let ps = &mut w.particles;
        let pairs = PairCtx {
            kin: &self.kin,
            mass: &ps.mass,
            inertia: &ps.inertia,
            stress: &ps.stress,
            bc: cfg.bc,
            cc: cfg.cc,
            viscous: cfg.viscous,
            need_s3: cfg.need_s3,
            pair_simd: cfg.pair_simd,
            refresh_geom: cfg.refresh_geom,
            bi: &w.bonds.i,
            bj: &w.bonds.j,
            gap0: &w.bonds.gap0,
            ci: &w.contacts.i,
            cj: &w.contacts.j,
        };
        let pctx = ParticleCtx {
            radius: &ps.radius,
            mass: &ps.mass,
            inertia: &ps.inertia,
            ext: &ps.external_force,
            motion: &ps.motion,
            stiff: &ps.stiffness_factor,
            walls: w.walls.walls,
            alpha,
            e_mod: w.material.youngs_modulus_pa,
            dt,
            area_factor: std::f64::consts::PI / (1.0 - ps.porosity).max(1e-6),
            layout: &self.layout,
        };
        #[cfg(test)]
        let fused = integrate && !self.unfused;
        #[cfg(not(test))]
        let fused = integrate;
        let mut segs = Segments {
            s0: 0,
            s1: nseg,
            pm: ParticleMut {
                first: 0,
                pos: &mut ps.pos,
                vel: &mut ps.vel,
                rot: &mut ps.rot,
                av: &mut ps.ang_vel,
                frc: &mut ps.force,
                tq: &mut ps.torque,
                stress: &mut self.stress_next,
            },
            b_first: 0,
            bst: &mut w.bonds.state,
            bpl: &mut w.bonds.plastic,
            bgeom: &mut self.bond_geom,
            c_first: 0,
            cst: &mut w.contacts.state,
            o_first: 0,
            out: &mut self.out,
            ppb: &mut self.pp_b,
            ppc: &mut self.pp_c,
            ppart: &mut self.pp_part,
            pdef: &mut self.pp_def,
        };
        if nseg > 0 {
            segs.run(&pairs, fused.then_some(&pctx), &self.layout);
        }
        let t1 = Instant::now();
        self.counters.pair_seconds += (t1 - t0).as_secs_f64();
        if !integrate {
            return;
        }
        // The same borrows again, for the particles left for after the sweep (`ppart` serves
        // the tests' reference path only).
        #[allow(unused_variables)]
        let Segments {
            mut pm,
            out,
            ppart,
            pdef,
            ..
        } = segs;
        let view = OutView { out, first: 0 };
        #[cfg(test)]
        if !fused {
            crate::sweep::run_all(&pctx, &mut pm, &view, &self.layout, ppart, pdef);
        }
        run_deferred(&pctx, &mut pm, &view, &self.layout, pdef);
        std::mem::swap(&mut ps.stress, &mut self.stress_next);
        self.counters.particle_seconds += t1.elapsed().as_secs_f64();
    }

    fn record_cracks(&mut self, w: &mut MechanicsWorld) {
        w.topology_revision += 1;
        for (c, q) in self.pp_b.iter().enumerate() {
            if q.broke == 0 {
                continue;
            }
            let (b0, b1) = (self.layout.block_bond(c), self.layout.block_bond(c + 1));
            for b in b0..b1 {
                let s = &mut w.bonds.state[b];
                if s.alive || s.recorded {
                    continue;
                }
                let (i, j) = (w.bonds.i[b], w.bonds.j[b]);
                let p = &w.particles;
                // The positions at which the bond broke (the step's snapshot).
                let mid = 0.5 * (self.kin[i as usize].x + self.kin[j as usize].x);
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
                    cause: w.crack_cause,
                });
                s.recorded = true;
                let g = w.material.extra_gap_coefficient
                    * (p.radius0[i as usize] + p.radius0[j as usize]);
                // Eq. 12: the extra gap goes to bonds broken during a thermal phase (thermal
                // cracks), docs/model.md.
                if g > 0.0 && w.crack_cause == CrackCause::Thermal {
                    let key = pair_key(i, j);
                    let pos = w.gaps.partition_point(|e| e.0 < key);
                    w.gaps.insert(pos, (key, g));
                    w.contacts.set_gap(i, j, g);
                }
            }
        }
    }
}
