//! The schedule executor reproduces the runs of the loops it replaced (issue 8 item 1).
//!
//! Before the coupler was driven by its schedule, lab tests, furnace treatments and the
//! conductivity test each ran their own loop. The fingerprints below (the summary's numbers as
//! bit patterns and an FNV-1a hash of every series row, thermal series included) were recorded
//! with those loops at commit 1a5ed72 on these small scenes; the executor must give the same
//! bits. A change of physics that moves them on purpose must re-record them and say why.

use hotfrac_core::record::RunRecord;
use hotfrac_scenario::{Conductivity, HeatSettings, LabTest, Scenario, Treatment};
use hotfrac_tests::{biaxial, quick_tension, quick_ucs, run, small_random, summary_bits};

fn fnv(h: &mut u64, v: u64) {
    for b in v.to_le_bytes() {
        *h ^= b as u64;
        *h = h.wrapping_mul(0x100_0000_01b3);
    }
}

/// (summary bits hash, series hash, thermal series hash, crack count).
fn fingerprint(rec: &RunRecord) -> (u64, u64, u64, usize) {
    let mut a = 0xcbf2_9ce4_8422_2325u64;
    for (_, v) in summary_bits(&rec.summary) {
        fnv(&mut a, v.map_or(u64::MAX, |x| x));
    }
    let mut b = 0xcbf2_9ce4_8422_2325u64;
    for r in &rec.series.rows {
        for v in r {
            fnv(&mut b, v.to_bits());
        }
    }
    let mut c = 0xcbf2_9ce4_8422_2325u64;
    if let Some(t) = &rec.thermal {
        for r in &t.series.rows {
            for v in r {
                fnv(&mut c, v.to_bits());
            }
        }
    }
    (a, b, c, rec.cracks.len())
}

fn treated() -> Scenario {
    let mut s = quick_ucs(600);
    s.name = "treated".into();
    s.heat = Some(HeatSettings {
        scheme: hotfrac_heat::HeatScheme::implicit(2000.0),
        ..Default::default()
    });
    s.treatment = Some(Treatment {
        target_c: 225.0,
        rate_c_per_min: 20.0,
        increment_c: 100.0,
        relax_max_steps: 200,
        ..Default::default()
    });
    s
}

fn conductivity() -> Scenario {
    let mut s = small_random(
        LabTest::Conductivity(Conductivity {
            duration_s: 20.0,
            layers: 6,
            ..Default::default()
        }),
        100,
        50,
    );
    s.name = "conduct".into();
    s.heat = Some(HeatSettings::default());
    s
}

fn check(s: Scenario, expected: (u64, u64, u64, usize)) {
    let (_, rec) = run(&s);
    let got = fingerprint(&rec);
    assert_eq!(
        got, expected,
        "scene `{}`: fingerprint (0x{:x}, 0x{:x}, 0x{:x}, {}) differs from the recorded one",
        s.name, got.0, got.1, got.2, got.3
    );
}

#[test]
fn uniaxial_compression_is_unchanged() {
    check(
        quick_ucs(1500),
        (0x970c45c3a4355792, 0x71e1b2523cb76e28, 0xcbf29ce484222325, 37),
    );
}

#[test]
fn biaxial_compression_is_unchanged() {
    let mut s = small_random(biaxial(5.0, 1.0, 3000), 5000, 50);
    s.name = "biaxial".into();
    check(
        s,
        (0x42496e83033744ce, 0xe5fcbe0bf8683b50, 0xcbf29ce484222325, 21),
    );
}

#[test]
fn direct_tension_is_unchanged() {
    check(
        quick_tension(5000),
        (0xe4200e4df686cb31, 0xf7e0144071e343c5, 0xcbf29ce484222325, 0),
    );
}

#[test]
fn a_furnace_treatment_then_ucs_is_unchanged() {
    check(
        treated(),
        (0x529ccfc636aae0a0, 0x10da9a9a829255f8, 0x7f88adb66bd39b00, 16),
    );
}

#[test]
fn the_conductivity_test_is_unchanged() {
    check(
        conductivity(),
        (0xc1d04d15ab2bcfc8, 0xed4719aa41324bec, 0xed4719aa41324bec, 0),
    );
}
