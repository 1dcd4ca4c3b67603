//! The coupled step of an injection scene against the mechanical step alone, on the same world.
//!
//! Specimen: a random dense packing of 65 × 65 mm (R_min = 0.25 mm, ratio 1.66, Table 1
//! material; ≈ 10k discs) with a borehole of 3 mm cut at its centre, servo walls at 5 MPa on all
//! sides, 300 confining steps. The fluid is built through the coupler's public API
//! ([`FluidRun::new`], backward Euler, μ = 1e-4 Pa·s, the borehole fed at 0.001 m³/s per metre)
//! and injected for 200 coupled steps so the borehole is pressurised before timing.
//!
//! - `coupled/mechanics_only/10k`: one mechanical step (`MechanicsPipeline::step`);
//! - `coupled/step/10k`: one mechanical step + the fluid stage (`FluidRun::step` over one
//!   mechanical dt), i.e. the fluid every step;
//! - `coupled/every5/10k`: five mechanical steps + one fluid step over 5 dt (the cadence of
//!   `fluid_every_steps = 5`), per iteration; divide by 5 for the cost per mechanical step.
//!
//! `cargo bench -p hotfrac-benches --bench coupled -- --warm-up-time 2 --measurement-time 5`

use criterion::{criterion_group, criterion_main, Criterion};
use hotfrac_core::Vec2;
use hotfrac_coupler::fluid::FluidRun;
use hotfrac_coupler::world_from_packing;
use hotfrac_hydraulics::{
    Borehole, BoreholeDrive, HydraulicParameters, Integrator, WallConditions,
};
use hotfrac_mechanics::{IntegrationParameters, MaterialParameters, WallControl};
use hotfrac_packing::{random_dense, RandomPackingParams};

fn bench_coupled(c: &mut Criterion) {
    let p = RandomPackingParams {
        width: 0.065,
        height: 0.065,
        r_min: 0.25e-3,
        radius_ratio: 1.66,
        ..Default::default()
    };
    let mut packing = random_dense(&p).expect("the packing converges");
    let centre = Vec2::new(0.5 * packing.bounds[2], 0.5 * packing.bounds[3]);
    let borehole = Borehole {
        centre,
        radius: 3e-3,
    };
    packing.cut_disc(centre, borehole.radius);
    let mut w = world_from_packing(
        &packing,
        &MaterialParameters::default(),
        &IntegrationParameters::default(),
        [WallControl::Servo(5e6); 4],
    )
    .expect("a valid world");
    let mut pipe = hotfrac_mechanics::MechanicsPipeline::new(&w);
    pipe.update_time_step(&mut w);
    for _ in 0..300 {
        pipe.step(&mut w).expect("a stable confining step");
    }
    let params = HydraulicParameters {
        viscosity_pa_s: 1e-4,
        integrator: Integrator::Implicit,
        ..HydraulicParameters::default()
    };
    let mut fluid = FluidRun::new(
        &w,
        params,
        WallConditions::default(),
        BoreholeDrive::Rate(1e-3),
        Some(borehole),
        true,
        None,
    )
    .expect("the fluid of the specimen");
    for _ in 0..200 {
        pipe.step(&mut w).expect("a stable step");
        {
            let dt = w.dt;
            fluid.step(&mut w, dt, None)
        }
        .expect("a fluid step");
    }
    eprintln!(
        "10k: {} discs, {} bonds, {} contact candidates, {} domains, borehole at {:.3} MPa, {} saturated",
        w.particles.len(),
        w.bonds.len(),
        w.contacts.len(),
        fluid.hyd.domains().domain_count(),
        fluid.hyd.borehole_pressure() * 1e-6,
        fluid.last.saturated
    );
    let before = fluid.profile;
    let revision = fluid.hyd.domains().revision();
    let mut group = c.benchmark_group("coupled");
    group.sample_size(20);
    group.bench_function("mechanics_only/10k", |b| {
        b.iter(|| pipe.step(&mut w).expect("a stable step"))
    });
    group.bench_function("step/10k", |b| {
        b.iter(|| {
            pipe.step(&mut w).expect("a stable step");
            {
                let dt = w.dt;
                fluid.step(&mut w, dt, None)
            }
            .expect("a fluid step");
        })
    });
    group.bench_function("every5/10k", |b| {
        b.iter(|| {
            for _ in 0..5 {
                pipe.step(&mut w).expect("a stable step");
            }
            {
                let dt = 5.0 * w.dt;
                fluid.step(&mut w, dt, None)
            }
            .expect("a fluid step");
        })
    });
    group.finish();
    let pr = fluid.profile;
    let n = (pr.steps - before.steps).max(1) as f64 * 1e-3;
    eprintln!(
        "fluid step parts over {} timed steps, mean ms: gather {:.3}, topology {:.3}, advance {:.3}, forces {:.3}",
        pr.steps - before.steps,
        (pr.gather_s - before.gather_s) / n,
        (pr.topology_s - before.topology_s) / n,
        (pr.advance_s - before.advance_s) / n,
        (pr.forces_s - before.forces_s) / n,
    );
    eprintln!(
        "topology updates that changed the graph: {} in {} fluid steps",
        fluid.hyd.domains().revision() - revision,
        pr.steps - before.steps
    );
    eprintln!(
        "after: borehole at {:.3} MPa, {} saturated, {} cracks",
        fluid.hyd.borehole_pressure() * 1e-6,
        fluid.last.saturated,
        w.cracks.len()
    );
}

criterion_group!(benches, bench_coupled);
criterion_main!(benches);
