//! Hard cases: high confinement, fast loading, an unsafe time step, heavy viscous damping.

use hotfrac_coupler::{pack, run_lab, world_from_packing, Silent};
use hotfrac_mechanics::{
    BondSet, DampingModel, MechanicsError, MechanicsWorld, ParticleSet, WallControl, WallSet,
};
use hotfrac_tests::{assert_series_finite, biaxial, quick_ucs, run, small_random};

fn col(rec: &hotfrac_core::record::RunRecord, name: &str) -> Vec<f64> {
    rec.series
        .column(name)
        .unwrap_or_else(|| panic!("no column {name}"))
}

#[test]
fn biaxial_at_150_mpa_confinement_is_stable_and_stronger_than_sigma3() {
    let mut s = small_random(biaxial(150.0, 0.5, 5000), 6000, 50);
    s.name = "biaxial_150".into();
    let (_, rec) = run(&s);
    let su = &rec.summary;
    assert_series_finite(&rec);
    assert!(
        su.stop_reason.contains("max steps") || su.stop_reason.contains("post-peak"),
        "{}",
        su.stop_reason
    );
    assert_eq!(su.confining_stress_mpa, Some(150.0));
    assert!(
        su.energy_balance_error < 0.05,
        "energy error {}",
        su.energy_balance_error
    );
    let peak = su.peak_stress_mpa.unwrap();
    assert!(peak.is_finite(), "peak {peak} MPa");
    assert!(su.dt_s.is_finite() && su.dt_s > 0.0 && su.dt_s <= su.dt_stable_s);
    // The servo really holds σ3 on the lateral walls while the axial load rises.
    let lat = col(&rec, "lateral_stress_mpa");
    let n = lat.len();
    let late = &lat[n / 2..];
    let mean = late.iter().sum::<f64>() / late.len() as f64;
    assert!(
        (mean - 150.0).abs() < 0.15 * 150.0,
        "mean lateral stress {mean} MPa during loading, want ≈ 150"
    );
    // Confinement strengthens the rock (any friction angle > 0): the deviatoric stress
    // σ1 − σ3 at the peak exceeds the unconfined strength of the same specimen loaded at the
    // same speed, so the peak is well above the 150 MPa that a barely moved wall already gives.
    let axial = col(&rec, "axial_stress_mpa");
    assert!(axial.iter().all(|v| v.is_finite()));
    let k = (0..axial.len())
        .max_by(|&a, &b| axial[a].total_cmp(&axial[b]))
        .unwrap();
    let deviator = axial[k] - lat[k];
    let mut u = small_random(hotfrac_tests::ucs(0.5, 500), 6000, 50);
    u.name = "ucs_same_specimen".into();
    let (_, ucs) = run(&u);
    let q = ucs.summary.peak_stress_mpa.unwrap();
    println!("150 MPa: peak {peak:.1} MPa, deviator at peak {deviator:.1} MPa; UCS {q:.1} MPa");
    assert!(
        deviator > q,
        "deviator at peak {deviator} MPa vs UCS {q} MPa of the same specimen"
    );
}

#[test]
fn uniaxial_loaded_ten_times_faster_stays_finite_and_balanced() {
    let mut s = quick_ucs(6000);
    s.name = "fast_ucs".into();
    let (_, rec) = run(&s);
    let su = &rec.summary;
    assert_series_finite(&rec);
    assert!(
        su.energy_balance_error < 0.05,
        "energy error {}",
        su.energy_balance_error
    );
    for (k, row) in rec.series.rows.iter().enumerate() {
        assert!(row[15] < 0.05, "row {k}: energy balance error {}", row[15]);
    }
    let peak = su.peak_stress_mpa.unwrap();
    assert!(peak.is_finite() && peak > 0.0, "peak {peak}");
    assert!(su.cracks_tensile + su.cracks_shear > 0);
    assert!(rec
        .cracks
        .iter()
        .all(|c| c.width_m.is_finite() && c.dn_m >= 0.0));
    for f in &rec.frames {
        assert!(f
            .x
            .iter()
            .chain(&f.y)
            .chain(&f.radius)
            .all(|v| v.is_finite()));
    }
}

#[test]
fn safety_factor_above_one_is_refused_everywhere() {
    let mut s = quick_ucs(100);
    s.integration.safety_factor = 1.2;
    let errs = s.validate().unwrap_err();
    assert_eq!(errs.len(), 1, "{errs:?}");
    assert_eq!(errs[0].field, "integration.safety_factor");
    assert!(errs[0].to_string().contains("1.2"), "{}", errs[0]);

    let p = pack(&quick_ucs(100)).unwrap();
    let e = run_lab(&s, &p, &mut Silent).unwrap_err();
    assert!(e.to_string().contains("safety_factor"), "{e}");

    let e =
        world_from_packing(&p, &s.material, &s.integration, [WallControl::Fixed; 4]).unwrap_err();
    assert!(e.to_string().contains("safety_factor"), "{e}");

    let particles = ParticleSet::new(p.pos.clone(), p.radius.clone(), 2630.0, p.porosity);
    let bonds = BondSet::new(&p.bonds, &p.bond_gap, &particles.pos, &particles.rot);
    let walls = WallSet::new(p.bounds, [WallControl::Fixed; 4]);
    match MechanicsWorld::new(
        particles.clone(),
        bonds.clone(),
        walls.clone(),
        s.material.clone(),
        s.integration.clone(),
    ) {
        Err(e @ MechanicsError::BadParameter { field, value, .. }) => {
            assert_eq!(field, "safety_factor");
            assert_eq!(value, 1.2);
            assert!(e.to_string().contains("safety_factor"), "{e}");
        }
        Err(e) => panic!("wrong error: {e}"),
        Ok(_) => panic!("safety_factor 1.2 was accepted by MechanicsWorld::new"),
    }
    // The boundary value 1 is allowed.
    let mut ok = s.integration.clone();
    ok.safety_factor = 1.0;
    assert!(MechanicsWorld::new(particles, bonds, walls, s.material.clone(), ok).is_ok());
    let mut s1 = s.clone();
    s1.integration.safety_factor = 1.0;
    assert!(s1.validate().is_ok());
}

fn viscous(beta: f64, max_steps: u64) -> hotfrac_scenario::Scenario {
    let mut s = quick_ucs(max_steps);
    s.name = "viscous".into();
    s.integration.damping = DampingModel::Viscous { ratio: beta };
    s
}

#[test]
fn viscous_damping_shrinks_the_time_step_by_the_damped_factor() {
    let local = quick_ucs(200);
    let p = pack(&local).unwrap();
    let a = run_lab(&local, &p, &mut Silent).unwrap().summary;
    let beta = 1.0f64;
    let b = run_lab(&viscous(beta, 200), &p, &mut Silent)
        .unwrap()
        .summary;
    // Each disc carries several dashpots (normal, shear, rotation, on every bond and contact),
    // so its damping ratio exceeds β and the step shrinks by more than the single-mode factor
    // √(1+β²) − β = 0.414; MODEL §2 expects about 7× in all (docs/model.md).
    let single = (1.0 + beta * beta).sqrt() - beta;
    for (name, r) in [
        ("dt_s", b.dt_s / a.dt_s),
        ("dt_stable_s", b.dt_stable_s / a.dt_stable_s),
    ] {
        assert!(
            r < single && r > 0.05,
            "{name}: viscous/local = {r}, want within (0.05, {single})"
        );
    }
}

#[test]
fn viscous_damping_beta_one_runs_stably() {
    let s = viscous(1.0, 3000);
    let (_, rec) = run(&s);
    assert_series_finite(&rec);
    // The specimen at rest under fixed walls must not crack while it settles.
    let settle_rows: Vec<&Vec<f64>> = rec.series.rows.iter().filter(|r| r[1] <= 500.0).collect();
    let settle_cracks = settle_rows.last().map_or(0.0, |r| r[13] + r[14]);
    assert_eq!(settle_cracks, 0.0, "cracks formed while settling");
    // Damping cannot dissipate more than was put in.
    for (k, row) in rec.series.rows.iter().enumerate() {
        assert!(row[15] < 0.05, "row {k}: energy balance error {}", row[15]);
    }
    assert!(rec.summary.energy_balance_error < 0.05);
}
