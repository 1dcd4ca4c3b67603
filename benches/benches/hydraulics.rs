//! Hydraulics benchmarks: domain detection, re-detection after one bond break, and the fluid
//! step (backward Euler by sparse Cholesky, and one explicit sub-step) at 10k and 100k discs.
//!
//! The specimen is the jittered hexagonal lattice of [`jittered_hex_specimen`] (bonded by the
//! packing's gap rule) with a borehole of 5 radii cut at its centre, every bond a closed pair
//! (normal force 0, k_n = 1e9 N/m): ≈ 2 domains per disc.
//!
//! `cargo bench -p hotfrac-benches --bench hydraulics -- --warm-up-time 1 --measurement-time 3`

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use hotfrac_benches::jittered_hex_specimen;
use hotfrac_core::{Real, Vec2};
use hotfrac_hydraulics::*;
use std::hint::black_box;

struct Scene {
    pos: Vec<Vec2>,
    radius: Vec<Real>,
    i: Vec<u32>,
    j: Vec<u32>,
    kind: Vec<PairKind>,
    zero: Vec<Real>,
    kn: Vec<Real>,
    borehole: Borehole,
}

impl Scene {
    fn new(n: usize) -> Self {
        let p = jittered_hex_specimen(n);
        let centre = Vec2::new(0.5 * p.bounds[2], 0.5 * p.bounds[3]);
        let rb = 5.0 * p.radius[0];
        let keep: Vec<bool> = p.pos.iter().map(|q| q.distance(centre) >= rb).collect();
        let mut id = vec![u32::MAX; p.pos.len()];
        let mut m = 0u32;
        for (k, &kp) in keep.iter().enumerate() {
            if kp {
                id[k] = m;
                m += 1;
            }
        }
        let pos = (0..p.pos.len())
            .filter(|&k| keep[k])
            .map(|k| p.pos[k])
            .collect();
        let radius = (0..p.pos.len())
            .filter(|&k| keep[k])
            .map(|k| p.radius[k])
            .collect();
        let mut pairs: Vec<(u32, u32)> = p
            .bonds
            .iter()
            .filter(|&&(a, b)| keep[a as usize] && keep[b as usize])
            .map(|&(a, b)| {
                let (a, b) = (id[a as usize], id[b as usize]);
                (a.min(b), a.max(b))
            })
            .collect();
        pairs.sort_unstable();
        pairs.dedup();
        let np = pairs.len();
        Scene {
            pos,
            radius,
            i: pairs.iter().map(|p| p.0).collect(),
            j: pairs.iter().map(|p| p.1).collect(),
            kind: vec![PairKind::Bonded; np],
            zero: vec![0.0; np],
            kn: vec![1e9; np],
            borehole: Borehole { centre, radius: rb },
        }
    }

    fn input(&self) -> HydraulicInput<'_> {
        HydraulicInput {
            pos: &self.pos,
            radius: &self.radius,
            temperature: None,
            pairs: PairView {
                i: &self.i,
                j: &self.j,
                kind: &self.kind,
                normal_force: &self.zero,
                gap: &self.zero,
                normal_stiffness: &self.kn,
            },
            walls: None,
            borehole: Some(self.borehole),
        }
    }
}

fn bench_hydraulics(c: &mut Criterion) {
    let params = HydraulicParameters {
        initial_fill: 1.0,
        ..HydraulicParameters::default()
    };
    let mut group = c.benchmark_group("hydraulics");
    group.sample_size(10);
    for n in [10_000usize, 100_000] {
        let mut scene = Scene::new(n);
        let label = format!("{}k", n / 1000);
        let domains = DomainSet::detect(&scene.input(), &params).unwrap();
        domains.assert_well_formed(&scene.pos);
        eprintln!(
            "{label}: {} discs, {} edges, {} domains",
            scene.pos.len(),
            domains.edge_count(),
            domains.domain_count()
        );
        group.bench_with_input(BenchmarkId::new("detect", &label), &n, |b, _| {
            b.iter(|| DomainSet::detect(black_box(&scene.input()), &params).unwrap())
        });
        // One bond breaks (opens beyond the cut-off) in the middle of the specimen.
        let k = scene.i.len() / 2 + 17;
        let pair = (scene.i[k], scene.j[k]);
        let mut broken_kind = scene.kind.clone();
        broken_kind[k] = PairKind::Open;
        let mut broken_gap = scene.zero.clone();
        broken_gap[k] = 1.0;
        {
            let mut input = scene.input();
            input.pairs.kind = &broken_kind;
            input.pairs.gap = &broken_gap;
            // One iteration = the break and its healing (two updates on the same structure,
            // so the buffers are warm as in a run).
            let intact = scene.input();
            let mut d = domains.clone();
            group.bench_with_input(
                BenchmarkId::new("redetect_break_heal", &label),
                &n,
                |b, _| {
                    b.iter(|| {
                        let ch = d.update(black_box(&input), &params, &[pair]).unwrap();
                        assert!(!ch.full && ch.groups > 0);
                        let ch = d.update(black_box(&intact), &params, &[pair]).unwrap();
                        assert!(!ch.full && ch.groups > 0);
                    })
                },
            );
        }
        // The fluid step: borehole fed at 0.001 m³/s, every domain saturated.
        let mut h = Hydraulics::new(
            params,
            WallConditions::default(),
            BoreholeDrive::Rate(1e-3),
            &scene.input(),
        )
        .unwrap();
        h.advance(&scene.input(), 1e-6).unwrap();
        group.bench_with_input(BenchmarkId::new("solve_implicit", &label), &n, |b, _| {
            b.iter(|| h.advance(black_box(&scene.input()), 1e-6).unwrap())
        });
        let mut e = Hydraulics::new(
            HydraulicParameters {
                integrator: Integrator::Explicit,
                ..params
            },
            WallConditions::default(),
            BoreholeDrive::Rate(1e-3),
            &scene.input(),
        )
        .unwrap();
        let stable = e.stable_step(&scene.input()).unwrap();
        group.bench_with_input(
            BenchmarkId::new("solve_explicit_substep", &label),
            &n,
            |b, _| {
                b.iter(|| {
                    e.substep_explicit(black_box(&scene.input()), stable)
                        .unwrap()
                })
            },
        );
        scene.kind[k] = PairKind::Bonded;
    }
    group.finish();
}

criterion_group!(benches, bench_hydraulics);
criterion_main!(benches);
