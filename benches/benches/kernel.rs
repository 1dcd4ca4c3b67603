//! Mechanics benchmark: the bond + contact force kernels and the whole mechanical step.
//!
//! Specimens (see `hotfrac_benches`): the reference random dense packing (50 × 100 mm,
//! R_min = 0.25 mm, ratio 1.66, ≈ 11.5k discs; packed once, ≈ 15 s) and a ≈ 100k-disc
//! hexagonal lattice with a 5 % random radius jitter. Each world has Table 1 material, default
//! integration (local damping 0.7, cell list) and four fixed walls, and is given a small random
//! velocity field and warmed up, so contacts and bonds are loaded.
//!
//! Groups, each at 1 and 2 threads:
//! * `kernel/step` — `MechanicsPipeline::step`, throughput in pairs (bonds + contact candidates);
//! * `kernel/pairs` — the bond and contact kernels alone (no particle pass), pairs;
//! * `step_particles` — `MechanicsPipeline::step`, throughput in particles (particle-steps/s).
//!
//! Each measurement runs its whole batch of iterations inside `ThreadPool::install` of a pool of
//! the given size (`iter_custom`), so no per-iteration pool entry is timed.
//!
//! Run: `cargo bench -p hotfrac-benches --bench kernel -- --warm-up-time 2 --measurement-time 5`.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use hotfrac_benches::{granite_specimen, jittered_hex_specimen, loaded_world, pair_count, pool};
use hotfrac_mechanics::{MechanicsPipeline, MechanicsWorld};
use std::hint::black_box;
use std::time::Instant;

const THREADS: [usize; 2] = [1, 2];

/// A fresh pipeline on a copy of the warmed-up world, warmed up by a few more steps.
fn fresh(base: &MechanicsWorld) -> (MechanicsWorld, MechanicsPipeline) {
    let mut w = base.clone();
    let mut pipe = MechanicsPipeline::new(&w);
    for _ in 0..5 {
        pipe.step(&mut w).unwrap();
    }
    (w, pipe)
}

/// Print the specimen and the pipeline's own stage timing over `steps` serial steps.
fn describe(label: &str, base: &MechanicsWorld, steps: usize) {
    let (mut w, mut pipe) = fresh(base);
    let c0 = pipe.counters.clone();
    pool(1).install(|| {
        for _ in 0..steps {
            pipe.step(&mut w).unwrap();
        }
    });
    let c = &pipe.counters;
    let per = |s: f64| 1e6 * s / steps as f64;
    println!(
        "{label}: {} particles, {} bonds, {} contact candidates, dt = {:.3e} s; \
         1 thread per step: neighbours {:.1} µs ({} rebuilds), sweep {:.1} µs, deferred particles {:.1} µs",
        w.particles.len(),
        w.bonds.len(),
        w.contacts.len(),
        w.dt,
        per(c.neighbor_seconds - c0.neighbor_seconds),
        c.rebuilds - c0.rebuilds,
        per(c.pair_seconds - c0.pair_seconds),
        per(c.particle_seconds - c0.particle_seconds),
    );
}

fn bench_kernel(c: &mut Criterion) {
    let worlds: Vec<(&str, MechanicsWorld)> = vec![
        ("11.5k", loaded_world(&granite_specimen(), 50).0),
        ("100k", loaded_world(&jittered_hex_specimen(100_000), 50).0),
    ];
    for (label, w) in &worlds {
        describe(label, w, 200);
    }
    for (group_name, per_particle) in [("kernel", false), ("step_particles", true)] {
        let mut group = c.benchmark_group(group_name);
        for (label, base) in &worlds {
            let n = base.particles.len();
            group.sample_size(if n > 50_000 { 20 } else { 100 });
            let elements = if per_particle { n } else { pair_count(base) };
            group.throughput(Throughput::Elements(elements as u64));
            for threads in THREADS {
                let id = BenchmarkId::new("step", format!("{label}/{threads}t"));
                let (mut w, mut pipe) = fresh(base);
                let pool = pool(threads);
                group.bench_function(id, |b| {
                    b.iter_custom(|iters| {
                        pool.install(|| {
                            let t0 = Instant::now();
                            for _ in 0..iters {
                                pipe.step(black_box(&mut w)).unwrap();
                            }
                            t0.elapsed()
                        })
                    })
                });
            }
            if !per_particle {
                for threads in THREADS {
                    let id = BenchmarkId::new("pairs", format!("{label}/{threads}t"));
                    let (mut w, mut pipe) = fresh(base);
                    let pool = pool(threads);
                    group.bench_function(id, |b| {
                        b.iter_custom(|iters| {
                            pool.install(|| {
                                let t0 = Instant::now();
                                for _ in 0..iters {
                                    pipe.pair_kernels(black_box(&mut w));
                                }
                                t0.elapsed()
                            })
                        })
                    });
                }
            }
        }
        group.finish();
    }
}

criterion_group!(benches, bench_kernel);
criterion_main!(benches);
