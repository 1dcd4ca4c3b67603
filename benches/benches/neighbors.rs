//! Broad-phase benchmark: `find_pairs` of the cell list and the parry BVH on a dense packing.
//!
//! The packing is a jittered square grid (spacing 2.4 r, jitter ±0.2 r) with radii
//! uniform in [r, 1.66 r]: fast to generate and close to a real packing's pair density.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use hotfrac_core::{rng::Stream, Vec2};
use hotfrac_neighbors::{BroadPhase, CellList, ParryBvh};
use std::hint::black_box;

/// `n` discs on a jittered grid, radii uniform in [r, 1.66 r], spacing chosen so neighbouring
/// discs mostly touch or overlap slightly (about 3–4 pairs per disc).
fn dense_packing(n: usize, r: f64) -> (Vec<Vec2>, Vec<f64>) {
    let side = (n as f64).sqrt().ceil() as usize;
    let spacing = 2.4 * r;
    let mut rr = Stream::new(1, "bench-radii");
    let mut rp = Stream::new(1, "bench-jitter");
    let mut pos = Vec::with_capacity(n);
    let mut radius = Vec::with_capacity(n);
    for k in 0..n {
        let (i, j) = (k % side, k / side);
        let jitter = Vec2::new(rp.uniform(-0.2, 0.2), rp.uniform(-0.2, 0.2)) * r;
        pos.push(Vec2::new(i as f64, j as f64) * spacing + jitter);
        radius.push(rr.uniform(r, 1.66 * r));
    }
    (pos, radius)
}

fn bench_find_pairs(c: &mut Criterion) {
    let r = 0.25e-3;
    let margin = 0.05 * r;
    let mut group = c.benchmark_group("find_pairs");
    for n in [10_000usize, 100_000] {
        let (pos, radius) = dense_packing(n, r);
        group.throughput(Throughput::Elements(n as u64));
        let mut out = Vec::new();
        let mut cl = CellList::new();
        group.bench_with_input(BenchmarkId::new("cell_list", n), &n, |b, _| {
            b.iter(|| {
                cl.find_pairs(black_box(&pos), black_box(&radius), margin, &mut out);
                black_box(out.len())
            })
        });
        let mut cl_serial = CellList::new();
        cl_serial.parallel_threshold = usize::MAX;
        group.bench_with_input(BenchmarkId::new("cell_list_serial", n), &n, |b, _| {
            b.iter(|| {
                cl_serial.find_pairs(black_box(&pos), black_box(&radius), margin, &mut out);
                black_box(out.len())
            })
        });
        let mut bvh = ParryBvh::new();
        group.bench_with_input(BenchmarkId::new("parry_bvh", n), &n, |b, _| {
            b.iter(|| {
                bvh.find_pairs(black_box(&pos), black_box(&radius), margin, &mut out);
                black_box(out.len())
            })
        });
        println!("n = {n}: {} pairs", out.len());
    }
    group.finish();
}

criterion_group!(benches, bench_find_pairs);
criterion_main!(benches);
