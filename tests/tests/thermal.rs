//! Heat in the rock against closed forms (issue 3 item 8) and a hard thermal case.

use hotfrac_core::{Real, ROOM_TEMPERATURE_C};
use hotfrac_coupler::thermo::ThermoLaws;
use hotfrac_coupler::treatment::{relax, unbalanced_ratio};
use hotfrac_coupler::world_from_packing;
use hotfrac_mechanics::{MechanicsPipeline, MechanicsWorld, Side, WallControl};
use hotfrac_packing::hex_lattice;
use hotfrac_scenario::{ExpansionDistribution, HeatSettings, Scenario, Treatment};
use hotfrac_tests::{assert_series_finite, quick_ucs, run};

const ALPHA: Real = 3e-6;

/// A bonded hexagonal lattice with uniform α (no threshold effects below 300 °C).
fn lattice(controls: [WallControl; 4]) -> (MechanicsWorld, MechanicsPipeline, ThermoLaws) {
    let p = hex_lattice(6e-3, 6e-3, 5e-4, 1e-3);
    let s = Scenario::default();
    let mut w = world_from_packing(&p, &s.material, &s.integration, controls).unwrap();
    let mut pipe = MechanicsPipeline::new(&w);
    pipe.update_time_step(&mut w);
    let h = HeatSettings {
        expansion: ExpansionDistribution::Uniform {
            min: ALPHA,
            max: ALPHA,
        },
        ..Default::default()
    };
    let laws = ThermoLaws::new(&h, w.particles.len(), 1, ROOM_TEMPERATURE_C);
    (w, pipe, laws)
}

fn max_pair_force(w: &MechanicsWorld) -> Real {
    let b = w
        .bonds
        .state
        .iter()
        .map(|s| s.fn_.abs().max(s.fs.abs()))
        .fold(0.0, Real::max);
    let c = w
        .contacts
        .state
        .iter()
        .map(|s| s.fn_.abs())
        .fold(0.0, Real::max);
    b.max(c)
}

/// Centre distances of every bonded pair (a rigid motion leaves them unchanged).
fn bond_lengths(w: &MechanicsWorld) -> Vec<Real> {
    let p = &w.particles;
    (0..w.bonds.len())
        .map(|k| (p.pos[w.bonds.j[k] as usize] - p.pos[w.bonds.i[k] as usize]).length())
        .collect()
}

#[test]
fn uniform_expansion_of_a_free_specimen_gives_no_force_and_strain_alpha_dt() {
    let (mut w, mut pipe, mut laws) = lattice([WallControl::Absent; 4]);
    let l0 = bond_lengths(&w);
    let dt_c = 200.0;
    // Heated gradually (as the treatment does), so no dynamic overshoot locks in friction.
    for k in 1..=50 {
        let t = vec![ROOM_TEMPERATURE_C + dt_c * k as Real / 50.0; w.particles.len()];
        laws.apply(&t, &mut w);
        for _ in 0..40 {
            pipe.step(&mut w).unwrap();
        }
    }
    let (steps, ratio, ok) = relax(&mut w, &mut pipe, 1e-6, 200_000).unwrap();
    assert!(ok, "relaxed in {steps} steps to ratio {ratio}");
    // A bond of stiffness E D t/L ~ 45e9 N/m at the αΔT r ~ 3e-7 m mismatch of one particle
    // would carry ~1e4 N/m; uniform expansion leaves essentially nothing.
    let f = max_pair_force(&w);
    assert!(f < 1.0, "largest pair force {f} N/m");
    let expect = ALPHA * dt_c;
    for (a, b) in l0.iter().zip(bond_lengths(&w)) {
        let strain = b / a - 1.0;
        assert!(
            (strain - expect).abs() < 1e-3 * expect,
            "strain {strain:e}, αΔT {expect:e}"
        );
    }
    assert!(
        w.energy.balance_error() < 0.05,
        "{}",
        w.energy.balance_error()
    );
}

#[test]
fn the_affine_application_of_a_uniform_expansion_is_already_in_equilibrium() {
    // apply_affine dilates the centres with the grains: a uniform expansion of a free specimen
    // needs no relaxation at all, and puts no energy into the springs.
    let (mut w, mut pipe, mut laws) = lattice([WallControl::Absent; 4]);
    pipe.step(&mut w).unwrap();
    let l0 = bond_lengths(&w);
    let f0 = max_pair_force(&w);
    let t = vec![ROOM_TEMPERATURE_C + 500.0; w.particles.len()];
    let work = laws.apply_affine(&t, &mut w);
    pipe.step(&mut w).unwrap();
    let f = max_pair_force(&w);
    assert!(
        f <= f0 + 1e-6,
        "pair force {f} N/m after the dilation (before {f0})"
    );
    // 525 °C is above T_th: Eq. 11 gives α̃ = α + k_t (T − T_th).
    let expect = (ALPHA + 0.75e-8 * 225.0) * 500.0;
    for (a, b) in l0.iter().zip(bond_lengths(&w)) {
        let strain = b / a - 1.0;
        assert!(
            (strain - expect).abs() < 1e-6 * expect,
            "strain {strain:e}, expected {expect:e}"
        );
    }
    assert!(work.abs() < 1e-9, "spring work {work} J/m");
}

#[test]
fn uniform_expansion_in_a_rigid_box_gives_a_compressive_stress_linear_in_dt() {
    let (mut w, mut pipe, mut laws) = lattice([WallControl::Fixed; 4]);
    let mut stress = Vec::new();
    for dt_c in [50.0, 100.0] {
        let t = vec![ROOM_TEMPERATURE_C + dt_c; w.particles.len()];
        laws.apply(&t, &mut w);
        pipe.invalidate_neighbors();
        let (steps, ratio, ok) = relax(&mut w, &mut pipe, 1e-5, 200_000).unwrap();
        assert!(ok, "relaxed in {steps} steps to ratio {ratio}");
        let s: Vec<Real> = Side::ALL.iter().map(|&sd| w.walls.stress(sd)).collect();
        stress.push(s);
    }
    for (k, (&a, &b)) in stress[0].iter().zip(&stress[1]).enumerate() {
        assert!(a > 0.0, "wall {k} not compressed: {a} Pa");
        assert!(
            (b / a - 2.0).abs() < 0.02,
            "wall {k}: {a} Pa at 50 K, {b} Pa at 100 K"
        );
    }
    // Equilibrium: opposite walls carry the same stress (measured to ≈ 5e-6 relative; the
    // relaxation tolerance is 1e-5).
    for (a, b) in [(0, 1), (2, 3)] {
        let (sa, sb) = (stress[1][a], stress[1][b]);
        assert!(
            (sa / sb - 1.0).abs() < 2e-5,
            "walls {a} and {b}: {sa} Pa and {sb} Pa"
        );
    }
    // Neither axis exceeds the fully blocked lattice: with every centre held, each pair (bond
    // and contact, k_n = E t each) is compressed by 2 r α ΔT and the triangular lattice carries
    // σ = √3 F/d = 2√3 E α ΔT on both axes. The walls' own contact compliance and the zigzag
    // rows at the sides relieve part of it, differently on the two axes (bottom/top 27.1 MPa,
    // left/right 22.6 MPa at 100 K, measured), so the axes are not equal, but both lie in
    // (0.4, 1) × the blocked value.
    let blocked =
        2.0 * 3f64.sqrt() * Scenario::default().material.youngs_modulus_pa * ALPHA * 100.0;
    for (k, &s) in stress[1].iter().enumerate() {
        let f = s / blocked;
        assert!(
            f > 0.4 && f < 1.0,
            "wall {k}: {s} Pa = {f} × the blocked {blocked} Pa"
        );
    }
    // The interior is in a state of pure normal stress along the lattice axes (σ_xy ≈ 0).
    let ps = &w.particles.stress;
    let interior: Vec<[Real; 3]> = (0..ps.len())
        .filter(|&i| {
            let x = w.particles.pos[i];
            (1.5e-3..4.5e-3).contains(&x.x) && (1.5e-3..4.5e-3).contains(&x.y)
        })
        .map(|i| ps[i])
        .collect();
    assert!(!interior.is_empty());
    let mean = |k: usize| interior.iter().map(|s| s[k]).sum::<Real>() / interior.len() as Real;
    let scale = 0.5 * (mean(0).abs() + mean(1).abs());
    assert!(
        mean(2).abs() < 1e-3 * scale,
        "interior σ_xy {} Pa against σ_xx, σ_yy {} and {} Pa",
        mean(2),
        mean(0),
        mean(1)
    );
    assert!(unbalanced_ratio(&w) < 1e-5);
}

#[test]
fn a_fast_treatment_to_800_c_stays_finite_and_balanced() {
    // Hard case: 800 °C at 50 °C/min with 100 °C increments on the small test specimen.
    let mut s = quick_ucs(4000);
    s.name = "hot_800".into();
    s.heat = Some(HeatSettings::default());
    s.treatment = Some(Treatment {
        target_c: 800.0,
        rate_c_per_min: 50.0,
        increment_c: 100.0,
        relax_max_steps: 3000,
        ..Default::default()
    });
    s.material.extra_gap_coefficient = 0.005;
    s.stop.post_peak_min_strain = 1e-3;
    let (_, rec) = run(&s);
    assert_series_finite(&rec);
    let su = &rec.summary;
    assert!(
        su.energy_balance_error < 0.05,
        "{}",
        su.energy_balance_error
    );
    let hb = su.heat_balance_error.unwrap();
    assert!(hb < 1e-9, "heat balance error {hb}");
    let th = rec.thermal().expect("a thermal record");
    let names: Vec<&str> = th.stages.iter().map(|s| s.name.as_str()).collect();
    assert_eq!(names, ["heat", "soak", "cool"]);
    let max_c = th.series.column("max_c").unwrap();
    assert!(max_c.iter().all(|t| t.is_finite()));
    assert!(max_c.iter().copied().fold(0.0, Real::max) >= 799.0);
    let last = th.series.rows.last().unwrap();
    let mean_end = last[th.series.column_index("mean_c").unwrap()];
    assert!((mean_end - 25.0).abs() < 1.0, "cooled to {mean_end} °C");
    assert!(th
        .stages
        .iter()
        .all(|s| s.fourier_number.is_finite() && s.fourier_number > 0.0 || s.increments == 0));
    assert_eq!(su.treatment_temperature_c, Some(800.0));
    assert!(su.peak_stress_mpa.unwrap().is_finite());
}
