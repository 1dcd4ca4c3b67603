//! The schedule executor reproduces the runs of the loops it replaced (issue 8 item 1).
//!
//! Before the coupler was driven by its schedule, lab tests, furnace treatments and the
//! conductivity test each ran their own loop. The fingerprints below (the summary's numbers as
//! bit patterns and an FNV-1a hash of every series row, thermal series included) were recorded
//! with those loops at commit 1a5ed72 on these small scenes, and the executor gave the same
//! bits. A change of physics that moves them on purpose must re-record them and say why:
//! - the break rule of MODEL §3.6 as corrected (bonds break on D, not D̃; issue 9) moved the
//!   UCS, biaxial and treated scenes, whose bonds are confined (37 → 51, 21 → 114 and 16 → 36
//!   cracks); they were re-recorded then. Tension and conductivity, which it cannot move, still
//!   carry the old loops' values.
//! - the mean D_n/ω of Table 3 now runs over every crack of Eq. 28's text (removed and damaged
//!   bonds, D_n = 0 under a compressive normal force; issue 9, docs/model.md): the summary
//!   hashes of the UCS, biaxial, tension and treated scenes were re-recorded; their series
//!   hashes and crack counts, the physics, are unchanged.
//! - a contact whose stiffness changes under Eq. 10 (the temperature laws) now keeps its stored
//!   force and energy consistent with the new stiffness, so the change is no longer booked twice
//!   in the energy account (branch hfbal, mechanics/geometry.rs): the treated scene's summary and
//!   series hashes were re-recorded; its thermal series and crack count (36) are unchanged.
//! - a wall's work is booked by the trapezoid rule over its last move (½ (F_{n−1} + F_n) Δx,
//!   matching the wall energy stored at x_n) instead of F_n × the next move (branch hf2,
//!   mechanics/world.rs): only the energy account moves (the dynamics are untouched), so the
//!   summary and series hashes of the UCS, biaxial and treated scenes (servo or moving walls)
//!   were re-recorded; their crack counts (51, 114, 36) and the treated scene's thermal series
//!   are unchanged.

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
    if let Some(t) = rec.thermal() {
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
        (
            0x5e82a5867f9d0a23,
            0xab56671be0ebe36f,
            0xcbf29ce484222325,
            51,
        ),
    );
}

#[test]
fn biaxial_compression_is_unchanged() {
    let mut s = small_random(biaxial(5.0, 1.0, 3000), 5000, 50);
    s.name = "biaxial".into();
    check(
        s,
        (
            0xb39fd763fabc616f,
            0xf2e82f174558fe24,
            0xcbf29ce484222325,
            114,
        ),
    );
}

#[test]
fn direct_tension_is_unchanged() {
    check(
        quick_tension(5000),
        (
            0xde60cd72be93a6a4,
            0xf7e0144071e343c5,
            0xcbf29ce484222325,
            0,
        ),
    );
}

#[test]
fn a_furnace_treatment_then_ucs_is_unchanged() {
    check(
        treated(),
        (
            0xadc968874c763532,
            0xb4f4c39b3c43cd60,
            0x239f0cad75a20848,
            36,
        ),
    );
}

#[test]
fn the_conductivity_test_is_unchanged() {
    check(
        conductivity(),
        (
            0xc1d04d15ab2bcfc8,
            0xed4719aa41324bec,
            0xed4719aa41324bec,
            0,
        ),
    );
}

fn runs(rec: &RunRecord, stage: &str) -> u64 {
    rec.summary
        .stages
        .iter()
        .find(|c| c.stage == stage)
        .map_or(0, |c| c.runs)
}

#[test]
fn a_lab_test_runs_exactly_its_scheduled_stages() {
    let (_, rec) = run(&quick_ucs(1000));
    // 500 settling steps + the loading steps; a row every 50 steps in both phases.
    assert_eq!(runs(&rec, "mechanics"), rec.summary.steps);
    assert_eq!(runs(&rec, "measure") as usize, rec.series.rows.len());
    assert_eq!(runs(&rec, "measure"), rec.summary.steps / 50);
    for st in ["heat", "temperature", "relax"] {
        assert_eq!(runs(&rec, st), 0, "{st} ran in a lab test");
    }
}

#[test]
fn a_stage_left_out_of_the_schedule_does_not_run() {
    let mut s = quick_ucs(1000);
    s.record.frame_every_rows = 4;
    let p = hotfrac_coupler::pack(&s).unwrap();
    let full = hotfrac_coupler::Schedule::for_scenario(&s);
    let with =
        hotfrac_coupler::run_with_schedule(&s, &p, &full, &mut hotfrac_coupler::Silent).unwrap();
    let cut = full.without(hotfrac_coupler::Stage::Snapshot);
    let without =
        hotfrac_coupler::run_with_schedule(&s, &p, &cut, &mut hotfrac_coupler::Silent).unwrap();
    assert!(runs(&with, "snapshot") > 0);
    assert_eq!(runs(&without, "snapshot"), 0);
    // Snapshots only read: the physics is the same bit for bit, with fewer frames.
    assert_eq!(summary_bits(&with.summary), summary_bits(&without.summary));
    assert!(without.frames.len() < with.frames.len());
    // Without the measure stage, no row is written and the stop rule sees none, so the run
    // cannot report what a compression test must: the error names the missing result.
    let blind = full.without(hotfrac_coupler::Stage::Measure);
    let err = hotfrac_coupler::run_with_schedule(&s, &p, &blind, &mut hotfrac_coupler::Silent)
        .unwrap_err();
    assert!(
        matches!(
            err,
            hotfrac_coupler::CouplerError::MissingResult {
                field: "residual_stress_mpa",
                ..
            }
        ),
        "{err:?}"
    );
}

#[test]
fn a_treatment_without_its_relax_stage_relaxes_nothing() {
    let s = treated();
    let p = hotfrac_coupler::pack(&s).unwrap();
    let full = hotfrac_coupler::Schedule::for_scenario(&s);
    let cut = full.without(hotfrac_coupler::Stage::Relax);
    let a =
        hotfrac_coupler::run_with_schedule(&s, &p, &full, &mut hotfrac_coupler::Silent).unwrap();
    let b = hotfrac_coupler::run_with_schedule(&s, &p, &cut, &mut hotfrac_coupler::Silent).unwrap();
    assert!(runs(&a, "relax") > 0);
    assert_eq!(runs(&b, "relax"), 0);
    assert_eq!(runs(&b, "heat"), runs(&b, "temperature"));
    // Every increment's mechanical steps are then the temperature ramp's alone, the same
    // number each time; with the relax stage some increments need more.
    let steps =
        |r: &RunRecord| -> Vec<f64> { r.thermal().unwrap().series.column("relax_steps").unwrap() };
    let (sa, sb) = (steps(&a), steps(&b));
    assert!(sb.iter().all(|&v| v == sb[0]), "{sb:?}");
    assert!(sa.iter().any(|&v| v > sb[0]), "{sa:?} vs {}", sb[0]);
}

#[test]
fn the_conductivity_test_runs_heat_and_measure_once_per_chunk() {
    let (_, rec) = run(&conductivity());
    let chunks = hotfrac_coupler::conduction::CHUNKS as u64;
    assert_eq!(runs(&rec, "heat"), chunks);
    assert_eq!(runs(&rec, "measure"), chunks);
    assert_eq!(runs(&rec, "mechanics"), 0);
}
