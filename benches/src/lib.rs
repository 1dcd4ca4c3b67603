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
//! * the bond and contact kernels alone are timed through `MechanicsPipeline::pair_kernels`
//!   (the pipeline's own pair stage, without the particle pass).

use hotfrac_core::{rng::Stream, Vec2};
use hotfrac_coupler::world_from_packing;
use hotfrac_mechanics::{
    IntegrationParameters, MaterialParameters, MechanicsPipeline, MechanicsWorld, WallControl,
};
use hotfrac_packing::{from_discs, random_dense, Packing, RandomPackingParams};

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
