//! Shared set-up of the criterion benchmarks.
//!
//! The mechanics benchmark (`benches/kernel.rs`) needs realistic bonded specimens, a warmed-up
//! [`MechanicsWorld`] with loaded contacts and bonds, and a way to run work on a pool with a
//! fixed number of threads. Those pieces live here so the bench file stays short:
//!
//! * [`granite_specimen`] — the PFC random dense packing of the reference specimen
//!   (50 × 100 mm, R_min = 0.25 mm, R_max/R_min = 1.66, ≈ 11.5k discs; ≈ 15 s to pack);
//! * [`jittered_hex_specimen`] — a large (≈ 100k discs) hexagonal lattice with a small random
//!   radius jitter, fast to build, bonded with the packing's gap rule;
//! * [`loaded_world`] — the mechanical world of a packing (Table 1 material, default
//!   integration, four fixed walls), given a small random velocity field and warmed up;
//! * [`pool`] — a rayon pool of `n` threads;
//! * [`PairBench`] — the bond and contact kernels alone, run over a world's pairs exactly as the
//!   pipeline runs them (fixed chunks, one output slot per pair), without the particle pass.

use hotfrac_core::{rng::Stream, Vec2};
use hotfrac_coupler::world_from_packing;
use hotfrac_mechanics::bonds::{bond_kernel, BondConstants, PairInput, PairOut};
use hotfrac_mechanics::contacts::{contact_kernel, ContactConstants};
use hotfrac_mechanics::world::CHUNK;
use hotfrac_mechanics::{
    BondLaw, ConfinementSource, IntegrationParameters, MaterialParameters, MechanicsPipeline,
    MechanicsWorld, WallControl,
};
use hotfrac_packing::{from_discs, random_dense, Packing, RandomPackingParams};
use rayon::prelude::*;

/// The reference granite specimen: [`random_dense`] with its defaults, i.e. 50 mm × 100 mm,
/// R_min = 0.25 mm, ratio 1.66, porosity 0.16, relaxed to 1 MPa, gap tolerance 1e-3, seed 1
/// (≈ 11.5k discs, ≈ 30k bonds). Takes ≈ 15 s; call it once per bench binary.
pub fn granite_specimen() -> Packing {
    let p = RandomPackingParams {
        width: 0.05,
        height: 0.1,
        r_min: 0.25e-3,
        radius_ratio: 1.66,
        ..Default::default()
    };
    random_dense(&p).expect("the reference packing converges")
}

/// Radius jitter of [`jittered_hex_specimen`]: radii are `R (1 − HEX_JITTER · u)`, u uniform
/// in [0, 1).
pub const HEX_JITTER: f64 = 0.05;

/// Bond gap tolerance of [`jittered_hex_specimen`] (relative to the pair's mean radius): larger
/// than the biggest gap the jitter opens (≈ 2 · [`HEX_JITTER`] R), so every lattice neighbour is
/// bonded (6 bonds for interior discs), as in [`hotfrac_packing::hex_lattice`].
pub const HEX_BOND_TOLERANCE: f64 = 0.12;

/// About `n` discs on a hexagonal lattice of pitch 2R (R = 0.3 mm) in a box twice as high as
/// wide, with radii shrunk by a random jitter of up to [`HEX_JITTER`] (seed 7), bonded by the
/// packing's gap rule ([`from_discs`], tolerance [`HEX_BOND_TOLERANCE`]; the gap at creation is
/// kept so the bonds start unstressed). Builds in well under a second even for 100k discs,
/// unlike [`random_dense`]. Unlike a random packing it has no initial contact overlaps, so the
/// contact candidates are essentially the bonded pairs.
pub fn jittered_hex_specimen(n: usize) -> Packing {
    let r = 0.3e-3;
    let dy = 3f64.sqrt() * r;
    // n ≈ (W / 2R)(2W / √3 R) = W² / (√3 R²)  ⇒  W = R √(√3 n).
    let width = r * (3f64.sqrt() * n as f64).sqrt();
    let height = 2.0 * width;
    let mut rng = Stream::new(7, "bench-hex-radii");
    let mut pos = Vec::with_capacity(n + n / 50);
    let mut radius = Vec::with_capacity(n + n / 50);
    let mut row = 0usize;
    loop {
        let y = r + row as f64 * dy;
        if y > height - r {
            break;
        }
        let mut k = 0usize;
        loop {
            let x = r + (row % 2) as f64 * r + 2.0 * r * k as f64;
            if x > width - r {
                break;
            }
            pos.push(Vec2::new(x, y));
            radius.push(r * (1.0 - HEX_JITTER * rng.next_f64()));
            k += 1;
        }
        row += 1;
    }
    from_discs(pos, radius, HEX_BOND_TOLERANCE, 7).expect("valid lattice")
}

/// Peak speed of the random velocity field of [`loaded_world`], m/s. A speed v strains a
/// pair by about v/c (c = √(E/ρ) ≈ 4 km/s), so 0.1 m/s loads the springs to ≈ 2e-5, far below
/// the bond failure strain σ_c/E ≈ 2.6e-4: the bench measures loaded, intact bonds.
pub const RANDOM_SPEED: f64 = 0.1;

/// The world of `packing` (Table 1 [`MaterialParameters`], default [`IntegrationParameters`]
/// (local damping 0.7, cell list), four fixed walls) and its pipeline, after giving every
/// particle a random velocity (components uniform in ±[`RANDOM_SPEED`], angular velocity
/// ±RANDOM_SPEED/r; seed 3) and `warmup` steps, so contacts and bonds carry forces, the Verlet
/// list, CSR and time step are built and the buffers are warm.
pub fn loaded_world(packing: &Packing, warmup: usize) -> (MechanicsWorld, MechanicsPipeline) {
    let mut w = world_from_packing(
        packing,
        &MaterialParameters::default(),
        &IntegrationParameters::default(),
        [WallControl::Fixed; 4],
    )
    .expect("a valid world");
    let mut rng = Stream::new(3, "bench-velocities");
    let p = &mut w.particles;
    for i in 0..p.len() {
        p.vel[i] = Vec2::new(
            rng.uniform(-RANDOM_SPEED, RANDOM_SPEED),
            rng.uniform(-RANDOM_SPEED, RANDOM_SPEED),
        );
        p.ang_vel[i] = rng.uniform(-RANDOM_SPEED, RANDOM_SPEED) / p.radius[i];
    }
    let mut pipe = MechanicsPipeline::new(&w);
    for _ in 0..warmup {
        pipe.step(&mut w).expect("a stable warm-up");
    }
    (w, pipe)
}

/// Number of pairs the step evaluates: stored bonds + contact candidates.
pub fn pair_count(w: &MechanicsWorld) -> usize {
    w.bonds.len() + w.contacts.len()
}

/// A rayon pool of exactly `threads` threads (run the work with `pool(n).install(|| ...)`).
pub fn pool(threads: usize) -> rayon::ThreadPool {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("a thread pool")
}

/// The bond and contact kernels alone, over the pairs of a world, in the pipeline's fixed
/// chunks of [`CHUNK`] pairs with one [`PairOut`] slot per pair (the same loop as
/// `MechanicsPipeline::step`'s pair stage, without energy partial sums, crack recording or the
/// particle pass).
///
/// The kernels are called with `dt = 0`, so the incremental shear displacement and rotation do
/// not grow from call to call and every call does the same arithmetic on the same loaded state
/// (the work per pair does not depend on dt); the state of the world is not changed otherwise.
pub struct PairBench {
    bc: BondConstants,
    cc: ContactConstants,
    out: Vec<PairOut>,
}

impl PairBench {
    /// Constants from the world's material (as the pipeline builds them) with dt = 0.
    pub fn new(w: &MechanicsWorld) -> Self {
        let mat = &w.material;
        let beta = w.integration.damping.viscous_ratio();
        let bc = BondConstants {
            e: mat.youngs_modulus_pa,
            ratio: mat.stiffness_ratio,
            sigma_c: mat.bond_tensile_strength_pa,
            tau_c: mat.bond_shear_strength_pa,
            n_d: mat.degradation_n_d_per_mpa,
            applied_sigma3_mpa: match mat.confinement {
                ConfinementSource::LocalStress => -1.0,
                ConfinementSource::AppliedMpa(s) => s.max(0.0),
            },
            moment_factor: mat.bond_moment_factor,
            brittle: mat.bond_law == BondLaw::Brittle,
            beta,
            dt: 0.0,
        };
        let cc = ContactConstants {
            e: mat.youngs_modulus_pa,
            ratio: mat.stiffness_ratio,
            friction: mat.friction,
            beta,
            dt: 0.0,
        };
        Self {
            bc,
            cc,
            out: vec![PairOut::default(); pair_count(w)],
        }
    }

    /// Evaluate every bond and contact once (in parallel on the current rayon pool). Returns the
    /// summed stored energy so the work cannot be optimised away.
    pub fn run(&mut self, w: &mut MechanicsWorld) -> f64 {
        let nb = w.bonds.len();
        let (out_b, out_c) = self.out.split_at_mut(nb);
        let p = &w.particles;
        let input = |i: usize, j: usize| PairInput {
            xi: p.pos[i],
            xj: p.pos[j],
            vi: p.vel[i],
            vj: p.vel[j],
            wi: p.ang_vel[i],
            wj: p.ang_vel[j],
            ri: p.radius[i],
            rj: p.radius[j],
            mc: p.mass[i] * p.mass[j] / (p.mass[i] + p.mass[j]),
            ic: p.inertia[i] * p.inertia[j] / (p.inertia[i] + p.inertia[j]),
        };
        let bc = &self.bc;
        let cc = &self.cc;
        let need_s3 = bc.applied_sigma3_mpa < 0.0 && !bc.brittle;
        let (bi, bj) = (&w.bonds.i, &w.bonds.j);
        let e_bonds: f64 = w
            .bonds
            .state
            .par_chunks_mut(CHUNK)
            .zip(out_b.par_chunks_mut(CHUNK))
            .enumerate()
            .map(|(ci, (st, out))| {
                let base = ci * CHUNK;
                let mut e = 0.0;
                for k in 0..st.len() {
                    let (i, j) = (bi[base + k] as usize, bj[base + k] as usize);
                    let s3 = if need_s3 {
                        let (a, b) = (p.stress[i], p.stress[j]);
                        hotfrac_mechanics::particles::principal([
                            0.5 * (a[0] + b[0]),
                            0.5 * (a[1] + b[1]),
                            0.5 * (a[2] + b[2]),
                        ])
                        .1
                    } else {
                        0.0
                    };
                    let strength = 0.5 * (p.strength_factor[i] + p.strength_factor[j]);
                    e +=
                        bond_kernel(&mut st[k], &input(i, j), bc, s3, strength, &mut out[k]).stored;
                }
                e
            })
            .sum();
        let (ci_, cj_) = (&w.contacts.i, &w.contacts.j);
        let e_contacts: f64 = w
            .contacts
            .state
            .par_chunks_mut(CHUNK)
            .zip(out_c.par_chunks_mut(CHUNK))
            .enumerate()
            .map(|(ci, (st, out))| {
                let base = ci * CHUNK;
                let mut e = 0.0;
                for k in 0..st.len() {
                    let (i, j) = (ci_[base + k] as usize, cj_[base + k] as usize);
                    let sf = 0.5 * (p.stiffness_factor[i] + p.stiffness_factor[j]);
                    e += contact_kernel(&mut st[k], &input(i, j), cc, sf, &mut out[k]).stored;
                }
                e
            })
            .sum();
        e_bonds + e_contacts
    }
}
