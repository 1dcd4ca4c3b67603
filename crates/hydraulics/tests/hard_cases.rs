//! Item 6 hard cases: tests that catch a blow-up, a NaN or a lost drop.

mod common;
use common::{closed, domains, Scene};
use hotfrac_core::{Real, Vec2};
use hotfrac_hydraulics::*;

/// A 30 × 30 mm hex lattice of 0.5 mm discs with a borehole of `radius` at its centre.
fn specimen(borehole_radius: Real) -> Scene {
    let mut s = Scene::hex(0.03, 0.03, 5e-4);
    s.cut_borehole(Vec2::new(0.015, 0.015), borehole_radius);
    s
}

fn all_finite(h: &Hydraulics) -> bool {
    domains(h)
        .iter()
        .all(|&f| h.pressure(f).is_finite() && h.fluid_volume(f).is_finite())
}

/// 0.1 mPa·s fluid in cracks opened to 50 µm: the explicit integrator picks its own sub-steps
/// (or refuses when they exceed its limit, leaving the state untouched); the implicit one holds.
#[test]
fn low_viscosity_fluid_in_50_um_cracks() {
    let mut s = specimen(2e-3);
    // A crack from the borehole to 3 mm short of the right wall, kept as channels (cut-off
    // above 50 µm), w = w0 + 50 µm.
    let opened = s.open_crack(0.0151, 0.016, 0.027, 5e-5);
    assert!(opened > 10);
    let base = HydraulicParameters {
        viscosity_pa_s: 1e-4,
        cutoff_gap_m: 1e-4,
        ..HydraulicParameters::default()
    };
    let dt = 1e-6;
    // Explicit, picking its sub-steps.
    let p = HydraulicParameters {
        integrator: Integrator::Explicit,
        ..base
    };
    let mut h = Hydraulics::new(
        p,
        WallConditions::default(),
        BoreholeDrive::Rate(1e-3),
        &s.input(),
    )
    .unwrap();
    h.domains().assert_well_formed(&s.pos);
    let stable = h.stable_step(&s.input()).unwrap();
    assert!(
        stable < 1e-8,
        "open cracks make the explicit step short: {stable:e}"
    );
    let mut substeps = 0;
    for _ in 0..5 {
        let rep = h.advance(&s.input(), dt).unwrap();
        assert!(rep.dt <= p.safety_factor * rep.stable * (1.0 + 1e-12));
        substeps += rep.steps;
    }
    assert!(substeps as Real >= 5.0 * dt / stable);
    assert!(all_finite(&h));
    assert!(h.account().balance_error() < 1e-9, "{:?}", h.account());
    let explicit_pb = h.borehole_pressure();
    // Explicit with a sub-step limit it cannot meet: refuses, state untouched.
    let p_lim = HydraulicParameters {
        max_substeps: 100,
        ..p
    };
    let mut lim = Hydraulics::new(
        p_lim,
        WallConditions::default(),
        BoreholeDrive::Rate(1e-3),
        &s.input(),
    )
    .unwrap();
    let acc = *lim.account();
    assert!(matches!(
        lim.advance(&s.input(), dt),
        Err(HydraulicError::TooManySubsteps { .. })
    ));
    assert_eq!(lim.account().injected, acc.injected);
    // Implicit: one step per dt.
    let mut h = Hydraulics::new(
        base,
        WallConditions::default(),
        BoreholeDrive::Rate(1e-3),
        &s.input(),
    )
    .unwrap();
    for _ in 0..5 {
        let rep = h.advance(&s.input(), dt).unwrap();
        assert_eq!(rep.steps, 1);
    }
    assert!(all_finite(&h));
    assert!(h.account().balance_error() < 1e-9, "{:?}", h.account());
    let pb = h.borehole_pressure();
    // Maximum principle: no domain above the only fed one.
    for f in domains(&h) {
        assert!(h.pressure(f) >= 0.0 && h.pressure(f) <= pb * (1.0 + 1e-9));
    }
    // Backward Euler is first order: ten times smaller steps bring it closer to the explicit
    // result (which resolves every time scale).
    let mut fine = Hydraulics::new(
        base,
        WallConditions::default(),
        BoreholeDrive::Rate(1e-3),
        &s.input(),
    )
    .unwrap();
    for _ in 0..50 {
        fine.advance(&s.input(), dt / 10.0).unwrap();
    }
    let (coarse_gap, fine_gap) = (
        (pb - explicit_pb).abs(),
        (fine.borehole_pressure() - explicit_pb).abs(),
    );
    eprintln!("borehole pressure after 5 µs: explicit {explicit_pb:.4e} Pa, implicit dt = 1 µs {pb:.4e}, 0.1 µs {:.4e}", fine.borehole_pressure());
    assert!(fine_gap < 0.3 * coarse_gap, "{coarse_gap:e} {fine_gap:e}");
}

/// 0.01 m³/s into a 2 mm borehole: the pressure climbs at almost K_f Q / V_b (the rigid rate;
/// leakage into the rock only lowers it), without NaN or lost fluid, in both integrators.
#[test]
fn high_rate_into_a_2mm_borehole() {
    let s = specimen(2e-3);
    let q = 0.01;
    for integrator in [Integrator::Explicit, Integrator::Implicit] {
        let p = HydraulicParameters {
            integrator,
            ..HydraulicParameters::default()
        };
        let mut h = Hydraulics::new(
            p,
            WallConditions::default(),
            BoreholeDrive::Rate(q),
            &s.input(),
        )
        .unwrap();
        let b = h.borehole().unwrap();
        let vb = h.apparent_volume(b);
        assert!(vb > 0.9 * std::f64::consts::PI * 4e-6 && vb < 2.0 * std::f64::consts::PI * 4e-6);
        let dt = 1e-7;
        for _ in 0..100 {
            h.advance(&s.input(), dt).unwrap();
        }
        let rigid = p.bulk_modulus_pa * q * 100.0 * dt / vb;
        let pb = h.borehole_pressure();
        assert!(
            pb <= rigid * (1.0 + 1e-12) && pb > 0.9 * rigid,
            "{integrator:?}: {pb:e} vs {rigid:e}"
        );
        assert!(all_finite(&h));
        assert!(
            h.account().balance_error() < 1e-9,
            "{integrator:?}: {:?}",
            h.account()
        );
        assert!((h.account().injected - q * 100.0 * dt).abs() < 1e-12 * q * 100.0 * dt);
    }
}

/// Fluid through a thousand domains merging in one update: volumes pooled, nothing lost, the
/// next step finite.
#[test]
fn thousand_domains_merge_with_fluid() {
    let r = 1e-3;
    let mut s = Scene::hex(2.0 * r * 1002.0, 0.03, r);
    let p = HydraulicParameters {
        initial_fill: 1.0,
        ..HydraulicParameters::default()
    };
    let mut h = closed(p, &s);
    // A pressure field rising with x.
    let width = 2.0 * r * 1002.0;
    for f in domains(&h) {
        let x = h.domains().centroid(f).x;
        let pr = 1e6 * (1.0 + x / width);
        let v = h.capacity(f) + pr * h.apparent_volume(f) / p.bulk_modulus_pa;
        h.set_fluid_volume(f, v);
    }
    let stored = h.account().stored;
    let n0 = domains(&h).len();
    let y = s.pos[0].y + 10.5 * 3f64.sqrt() * r;
    let opened = s.open_crack(y, 6.0 * r, width - 8.0 * r, 1e-3);
    assert!(opened >= 1000);
    let change = h.sync_topology(&s.input()).unwrap();
    assert!(!change.full);
    h.domains().assert_well_formed(&s.pos);
    assert!(n0 - domains(&h).len() >= 1000);
    assert!((h.account().stored - stored).abs() < 1e-12 * stored);
    assert!(h.account().balance_error() < 1e-12);
    h.advance(&s.input(), 1e-6).unwrap();
    assert!(all_finite(&h));
    assert!(h.account().balance_error() < 1e-9);
}

/// A domain that closes to zero area (and past it): its V_r stays at the floor, its pressure
/// finite, its fluid goes to the neighbour, none is lost — in both integrators.
#[test]
fn domain_closing_to_zero_area() {
    let r = 1e-3;
    let h3 = 3f64.sqrt() * r;
    for integrator in [Integrator::Implicit, Integrator::Explicit] {
        let mut s = common::rhombus(r);
        let p = HydraulicParameters {
            initial_fill: 1.0,
            integrator,
            ..HydraulicParameters::default()
        };
        let mut h = closed(p, &s);
        let lower = h.domains().face_of(0, 1).unwrap();
        let v = h.capacity(lower) + 1e6 * h.apparent_volume(lower) / p.bulk_modulus_pa;
        h.set_fluid_volume(lower, v);
        // Particle 0 moves onto the edge 1–2 (zero area), then past it (inverted).
        for target in [0.5, 0.6] {
            s.pos[0] = Vec2::new(2.0 * r, 0.0).lerp(Vec2::new(r, h3), target);
            match h.advance(&s.input(), 1e-6) {
                Ok(_) => {}
                Err(HydraulicError::TooManySubsteps { .. })
                    if integrator == Integrator::Explicit =>
                {
                    // The explicit limit of a zero-area domain is below its sub-step budget:
                    // it refuses; nothing was changed.
                    assert!(h.account().balance_error() < 1e-9);
                    continue;
                }
                Err(e) => panic!("{integrator:?}: {e}"),
            }
            assert!(h.apparent_volume(lower) == p.min_domain_area_m2);
            assert!(all_finite(&h), "{integrator:?}");
            assert!(
                h.account().balance_error() < 1e-9,
                "{integrator:?}: {:?}",
                h.account()
            );
        }
    }
}

/// Fluid is conserved with a held-pressure borehole, dry rock, an open crack and a drained wall,
/// in both integrators; the balance is printed.
#[test]
fn conservation_in_both_integrators() {
    let mut s = specimen(2e-3);
    s.open_crack(0.0151, 0.016, 0.03, 5e-6);
    let walls = WallConditions {
        right: WallCondition::Drained,
        top: WallCondition::FixedPressure(1e5),
        ..WallConditions::default()
    };
    for integrator in [Integrator::Explicit, Integrator::Implicit] {
        for drive in [BoreholeDrive::Pressure(1e7), BoreholeDrive::Rate(1e-3)] {
            let p = HydraulicParameters {
                integrator,
                ..HydraulicParameters::default()
            };
            let mut h = Hydraulics::new(p, walls, drive, &s.input()).unwrap();
            for _ in 0..30 {
                h.advance(&s.input(), 2e-6).unwrap();
            }
            let a = h.account();
            eprintln!(
                "{integrator:?} {drive:?}: injected {:.3e} stored {:.3e} drained {:.3e} balance error {:.2e}",
                a.injected, a.stored - a.initial, a.drained, a.balance_error()
            );
            assert!(a.injected > 0.0);
            assert!(a.balance_error() < 1e-9);
            assert!(all_finite(&h));
        }
    }
}
