//! Results are bit-identical at any thread count, and packings are a function of the seed.
//!
//! The specimen is large enough (over 1024 discs and pairs) that the fixed-size chunks of the
//! parallel loops (`hotfrac_mechanics::world::CHUNK`) really are split over several threads.

use hotfrac_core::record::RunRecord;
use hotfrac_coupler::{pack, run_lab, Silent};
use hotfrac_mechanics::world::CHUNK;
use hotfrac_packing::Packing;
use hotfrac_scenario::Scenario;
use hotfrac_tests::{
    comparable, quick_tension, quick_ucs, small_random, summary_bits, ucs, with_threads,
};
use std::sync::OnceLock;

/// A 32 × 64 mm specimen at R_min 0.5 mm: about 1200 discs, so several chunks.
fn big(mut s: Scenario) -> Scenario {
    s.specimen.width_m = 32e-3;
    s.specimen.height_m = 64e-3;
    s
}

/// The big packing, made once for every test of this file.
fn big_packing() -> &'static Packing {
    static P: OnceLock<Packing> = OnceLock::new();
    P.get_or_init(|| pack(&big(quick_ucs(1))).expect("big packing"))
}

fn run_at(threads: usize, s: &Scenario, p: &Packing) -> RunRecord {
    with_threads(threads, || run_lab(s, p, &mut Silent).expect("run"))
}

fn assert_identical(a: &RunRecord, b: &RunRecord) {
    for ((name, x), (_, y)) in summary_bits(&a.summary)
        .iter()
        .zip(summary_bits(&b.summary))
    {
        assert_eq!(
            *x, y,
            "summary field `{name}` differs between thread counts"
        );
    }
    assert_eq!(comparable(&a.summary), comparable(&b.summary));
    assert_eq!(a.series.columns, b.series.columns);
    assert_eq!(
        a.series.rows.len(),
        b.series.rows.len(),
        "number of series rows"
    );
    for (k, (ra, rb)) in a.series.rows.iter().zip(&b.series.rows).enumerate() {
        for (c, (x, y)) in ra.iter().zip(rb).enumerate() {
            assert_eq!(
                x.to_bits(),
                y.to_bits(),
                "series row {k}, column `{}`: {x:e} vs {y:e}",
                a.series.columns[c]
            );
        }
    }
    assert_eq!(a.cracks, b.cracks, "crack lists differ");
    assert_eq!(a.frames.len(), b.frames.len());
    for (fa, fb) in a.frames.iter().zip(&b.frames) {
        assert_eq!(fa, fb, "particle frame at step {} differs", fa.step);
    }
    assert_eq!(a.schedule, b.schedule);
}

#[test]
fn uniaxial_compression_is_bit_identical_at_one_and_two_threads() {
    let p = big_packing();
    assert!(p.len() > CHUNK, "only {} discs: one chunk", p.len());
    assert!(
        p.bonds.len() > CHUNK,
        "only {} bonds: one chunk",
        p.bonds.len()
    );
    let s = big(quick_ucs(1500));
    let a = run_at(1, &s, p);
    let b = run_at(2, &s, p);
    assert_eq!(a.summary.threads, 1);
    assert_eq!(b.summary.threads, 2);
    assert!(
        a.summary.cracks_tensile + a.summary.cracks_shear > 0,
        "no crack: a weak test"
    );
    assert!(a.series.rows.len() > 10);
    assert_identical(&a, &b);
}

#[test]
fn direct_tension_is_bit_identical_at_one_and_two_threads() {
    let p = big_packing();
    let s = big(quick_tension(1500));
    let a = run_at(1, &s, p);
    let b = run_at(2, &s, p);
    assert_eq!(a.summary.threads, 1);
    assert_eq!(b.summary.threads, 2);
    assert!(a.summary.tensile_strength_mpa.unwrap() > 0.0);
    assert_identical(&a, &b);
}

#[test]
fn a_run_repeated_on_the_same_pool_is_bit_identical() {
    let s = quick_ucs(1000);
    let p = pack(&s).unwrap();
    let a = run_at(2, &s, &p);
    let b = run_at(2, &s, &p);
    assert_identical(&a, &b);
}

#[test]
fn a_thermal_treatment_is_bit_identical_at_one_and_two_threads() {
    // Heat (the implicit scheme of the treated scenes; both schemes are thread-tested in
    // crates/heat), the ramped temperature laws, the relaxations and the loading after them;
    // the big specimen spans several chunks.
    {
        let scheme = hotfrac_heat::HeatScheme::implicit(2000.0);
        let mut s = big(quick_ucs(600));
        s.name = "treated".into();
        s.heat = Some(hotfrac_scenario::HeatSettings {
            scheme,
            ..Default::default()
        });
        s.treatment = Some(hotfrac_scenario::Treatment {
            target_c: 225.0,
            rate_c_per_min: 20.0,
            increment_c: 100.0,
            relax_max_steps: 200,
            ..Default::default()
        });
        let p = big_packing();
        let a = run_at(1, &s, p);
        let b = run_at(2, &s, p);
        assert_identical(&a, &b);
        let (ta, tb) = (a.thermal().unwrap(), b.thermal().unwrap());
        assert_eq!(ta.series.rows.len(), tb.series.rows.len());
        for (ra, rb) in ta.series.rows.iter().zip(&tb.series.rows) {
            let bits = |r: &Vec<f64>| r.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(ra), bits(rb), "thermal series differs");
        }
        assert_eq!(ta.frames, tb.frames, "temperature frames differ");
        assert_eq!(ta.stages, tb.stages);
    }
}

fn assert_same_packing(a: &Packing, b: &Packing) {
    assert_eq!(a.len(), b.len());
    for (x, y) in a.pos.iter().zip(&b.pos) {
        assert_eq!(
            (x.x.to_bits(), x.y.to_bits()),
            (y.x.to_bits(), y.y.to_bits())
        );
    }
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    assert_eq!(bits(&a.radius), bits(&b.radius));
    assert_eq!(a.bonds, b.bonds);
    assert_eq!(bits(&a.bond_gap), bits(&b.bond_gap));
    assert_eq!(a.bounds, b.bounds);
    assert_eq!(a.porosity.to_bits(), b.porosity.to_bits());
    assert_eq!(a.seed, b.seed);
}

#[test]
fn the_same_seed_gives_the_same_packing_at_any_thread_count() {
    let s = small_random(ucs(0.5, 100), 100, 50);
    let a = with_threads(1, || pack(&s).unwrap());
    let b = with_threads(2, || pack(&s).unwrap());
    let c = pack(&s).unwrap();
    a.assert_well_formed();
    assert_same_packing(&a, &b);
    assert_same_packing(&a, &c);
    assert_eq!(a.seed, s.seed);
}

#[test]
fn another_seed_gives_another_packing() {
    let mut s = small_random(ucs(0.5, 100), 100, 50);
    let a = pack(&s).unwrap();
    s.seed += 1;
    let b = pack(&s).unwrap();
    b.assert_well_formed();
    assert_eq!(b.seed, s.seed);
    let differ = a.len() != b.len()
        || a.pos
            .iter()
            .zip(&b.pos)
            .any(|(x, y)| x.x != y.x || x.y != y.y)
        || a.radius.iter().zip(&b.radius).any(|(x, y)| x != y);
    assert!(
        differ,
        "seeds {} and {} gave the same packing",
        s.seed - 1,
        s.seed
    );
    // Same kind of specimen though: similar disc counts.
    let (na, nb) = (a.len() as f64, b.len() as f64);
    assert!((na - nb).abs() < 0.2 * na, "{na} vs {nb} discs");
}
