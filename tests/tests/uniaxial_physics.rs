//! Physics of the small lab tests: moduli, strengths and crack statistics in plausible ranges,
//! and a mechanics-only schedule.

use hotfrac_core::record::{CrackMode, RunRecord};
use hotfrac_scenario::{PackingSource, Scenario};
use hotfrac_tests::{assert_series_finite, run, small_random, tension, ucs};
use std::sync::OnceLock;

const SETTLE: u64 = 1000;

fn fine(mut s: Scenario) -> Scenario {
    if let PackingSource::Random(r) = &mut s.specimen.packing {
        r.r_min_m = 0.4e-3;
    }
    s
}

/// A quasi-static UCS test (0.05 m/s) on a 10 × 20 mm random specimen, R_min 0.4 mm.
fn ucs_run() -> &'static RunRecord {
    static R: OnceLock<RunRecord> = OnceLock::new();
    R.get_or_init(|| run(&fine(small_random(ucs(0.05, SETTLE), 30_000, 20))).1)
}

/// A direct tension test at 0.05 m/s on the same specimen.
fn tension_run() -> &'static RunRecord {
    static R: OnceLock<RunRecord> = OnceLock::new();
    R.get_or_init(|| run(&fine(small_random(tension(0.05), 30_000, 20))).1)
}

#[test]
fn uniaxial_compression_gives_plausible_elastic_constants_and_strength() {
    let rec = ucs_run();
    let su = &rec.summary;
    assert_series_finite(rec);
    assert_eq!(su.test, "uniaxial_compression");
    assert!(
        su.particles > 100 && su.bonds > su.particles,
        "{} discs, {} bonds",
        su.particles,
        su.bonds
    );
    assert!(
        su.stop_reason.starts_with("post-peak"),
        "did not pass the peak: {}",
        su.stop_reason
    );
    let e = su.youngs_modulus_gpa.expect("E");
    assert!((10.0..=200.0).contains(&e), "E = {e} GPa");
    let nu = su.poisson_ratio.expect("ν");
    assert!(nu > 0.0 && nu < 0.5, "ν = {nu}");
    let peak = su.peak_stress_mpa.expect("peak");
    assert!(peak > 0.0, "peak {peak}");
    assert!(su.peak_strain.unwrap() > 0.0);
    assert!(su.cracks_tensile + su.cracks_shear > 0, "no cracks");
    assert_eq!(su.cracks_tensile + su.cracks_shear, rec.cracks.len());
    let dn = su.mean_dn_over_omega_at_peak.expect("D_n/ω at peak");
    assert!((0.0..=1.0).contains(&dn), "D_n/ω = {dn}");
    assert!(su.tensile_strength_mpa.is_none());
    assert!(su.confining_stress_mpa.is_none());
    assert!(
        su.energy_balance_error < 0.05,
        "{}",
        su.energy_balance_error
    );
    // Secant modulus at peak is below the tangent modulus (damage softens) but same order.
    let secant = peak / su.peak_strain.unwrap() * 1e-3;
    assert!(
        secant > 0.2 * e && secant < 2.0 * e,
        "secant {secant} GPa vs E {e} GPa"
    );
}

#[test]
fn peak_stress_is_the_maximum_of_the_loading_series() {
    let rec = ucs_run();
    let s = &rec.series;
    let step = s.column_index("step").unwrap();
    let stress = s.column_index("axial_stress_mpa").unwrap();
    let strain = s.column_index("axial_strain").unwrap();
    let load: Vec<&Vec<f64>> = s.rows.iter().filter(|r| r[step] > SETTLE as f64).collect();
    let (max, at) = load
        .iter()
        .map(|r| (r[stress], r[strain]))
        .fold((f64::MIN, 0.0), |a, b| if b.0 > a.0 { b } else { a });
    assert_eq!(rec.summary.peak_stress_mpa, Some(max));
    assert_eq!(rec.summary.peak_strain, Some(at));
    // Residual stress is the last row's and lies below the peak.
    let last = s.rows.last().unwrap()[stress];
    assert_eq!(rec.summary.residual_stress_mpa, Some(last));
    assert!(last < max);
    // Wall strain grows monotonically during loading.
    for w in load.windows(2) {
        assert!(w[1][strain] >= w[0][strain], "wall strain decreased");
    }
    // Crack counts never decrease.
    let nt = s.column_index("cracks_tensile").unwrap();
    for w in s.rows.windows(2) {
        assert!(w[1][nt] >= w[0][nt]);
    }
}

#[test]
fn direct_tension_strength_is_a_fraction_of_the_bond_strength() {
    let rec = tension_run();
    let su = &rec.summary;
    assert_series_finite(rec);
    assert_eq!(su.test, "direct_tension");
    assert!(
        su.stop_reason.starts_with("post-peak"),
        "did not pass the peak: {}",
        su.stop_reason
    );
    let sigma_c = 11.5; // Table 1 bond tensile strength, MPa (the default material).
    let t = su.tensile_strength_mpa.expect("tensile strength");
    assert!(
        t > 0.1 * sigma_c && t < 1.5 * sigma_c,
        "tensile strength {t} MPa"
    );
    assert!(su.peak_stress_mpa.is_none() && su.youngs_modulus_gpa.is_none());
    assert!(su.cracks_tensile > 0);
    assert!(
        su.cracks_tensile >= su.cracks_shear,
        "tension should break bonds in tension"
    );
    assert!(
        rec.cracks
            .iter()
            .filter(|c| c.mode == CrackMode::Tensile)
            .count()
            == su.cracks_tensile
    );
    // Stress in the series is tension negative; its most negative value is the strength.
    let st = rec.series.column("axial_stress_mpa").unwrap();
    let min = st.iter().cloned().fold(f64::INFINITY, f64::min);
    assert!(
        (min + t).abs() <= 1e-9 * t,
        "series minimum {min} vs strength {t}"
    );
    assert!(
        su.energy_balance_error < 0.05,
        "{}",
        su.energy_balance_error
    );
    // The tensile strength is far below the compressive one (rock).
    let ucs = ucs_run().summary.peak_stress_mpa.unwrap();
    assert!(t < 0.5 * ucs, "tension {t} MPa vs UCS {ucs} MPa");
}

#[test]
fn lab_schedules_are_mechanics_only() {
    for rec in [ucs_run(), tension_run()] {
        assert!(!rec.schedule.is_empty());
        assert!(
            rec.schedule.iter().any(|l| l.contains("mechanics")),
            "{:?}",
            rec.schedule
        );
        for l in &rec.schedule {
            let l = l.to_lowercase();
            assert!(
                !l.contains("heat") && !l.contains("hydraulic") && !l.contains("fluid"),
                "{l}"
            );
        }
        assert!(rec.schedule.iter().any(|l| l.contains("load")));
    }
}

#[test]
fn hexagonal_lattice_in_a_tight_box_carries_load() {
    let (p, rec) = run(&hotfrac_tests::small_hex(ucs(0.5, 200), 1500, 50));
    assert_eq!(p.len(), 230, "lattice size");
    assert_series_finite(&rec);
    let peak = rec.summary.peak_stress_mpa.unwrap();
    assert!(peak > 1.0, "peak {peak} MPa");
    assert!(rec.summary.energy_balance_error < 0.05);
}

#[test]
fn hexagonal_lattice_in_a_round_box_touches_its_walls() {
    let mut s = hotfrac_tests::small_hex(ucs(0.5, 200), 3000, 50);
    s.specimen.width_m = hotfrac_tests::WIDTH_M;
    s.specimen.height_m = hotfrac_tests::HEIGHT_M;
    let p = hotfrac_coupler::pack(&s).unwrap();
    let top = p
        .pos
        .iter()
        .zip(&p.radius)
        .map(|(c, r)| c.y + r)
        .fold(f64::MIN, f64::max);
    assert!(
        (p.bounds[3] - top).abs() < 1e-3 * s.specimen.height_m,
        "gap of {} m between the top disc and the box",
        p.bounds[3] - top
    );
    let (_, rec) = run(&s);
    assert!(rec.summary.peak_stress_mpa.unwrap() > 1.0);
}

/// The calibrated rock of `scenarios/ucs.ron` on the quick specimen of the figure suite
/// (25 × 50 mm, R_min 0.5 mm, 720 discs) has the laboratory's elastic constants and strength
/// (Lac du Bonnet, paper Table 2: E 69 ± 5.8 GPa, ν 0.26 ± 0.04, UCS 200 ± 22 MPa): what the
/// defaults of the small tests above only bound loosely, the scene must meet at the lab's
/// tolerances (a stiffness or strength fault moves E or UCS out of them).
#[test]
fn the_calibrated_scene_meets_table_2() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let mut s = hotfrac_io::scenario::load_scenario(&root.join("scenarios/ucs.ron")).unwrap();
    s.specimen.width_m = 0.025;
    s.specimen.height_m = 0.05;
    s.specimen.save_packing = None;
    let p = hotfrac_cli::packing_for(&s, &root.join("scenarios")).unwrap();
    let rec = hotfrac_coupler::run_lab(&s, &p, &mut hotfrac_coupler::Silent).unwrap();
    let su = &rec.summary;
    let e = su.youngs_modulus_gpa.unwrap();
    let nu = su.poisson_ratio.unwrap();
    let q = su.peak_stress_mpa.unwrap();
    assert!((e - 69.0).abs() <= 5.8, "E {e} GPa");
    assert!((nu - 0.26).abs() <= 0.04, "ν {nu}");
    assert!((q - 200.0).abs() <= 22.0, "UCS {q} MPa");
    assert!(
        su.stop_reason.starts_with("post-peak"),
        "{}",
        su.stop_reason
    );
}
