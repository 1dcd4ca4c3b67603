//! The stable explicit step and its enforcement.

use hotfrac_core::Real;
use hotfrac_heat::*;

fn chain(n: usize, c: Real, g: Real) -> (HeatState, ConductionLinks) {
    let temps = (0..n)
        .map(|i| 25.0 + if i % 2 == 0 { 1.0 } else { -1.0 })
        .collect();
    let s = HeatState::new(temps, vec![c; n]);
    let mut l = ConductionLinks::new();
    for i in 0..n as u32 - 1 {
        l.push(i, i + 1, g);
    }
    (s, l)
}

/// λ_max of a free–free uniform chain, (2G/C)(1 + cos(π/n)).
fn true_limit(n: usize, c: Real, g: Real) -> Real {
    2.0 / (2.0 * g / c * (1.0 + (std::f64::consts::PI / n as Real).cos()))
}

/// `step` refuses 1.05 × the true limit and any dt above `stable_step`, accepts `stable_step`
/// itself, and 0.95 × the true limit (≤ stable_step) stays bounded for thousands of steps.
#[test]
fn step_refuses_above_stable_and_is_bounded_below() {
    let (n, c, g) = (50, 7.6, 3.0);
    let (mut s, l) = chain(n, c, g);
    let mut solver = HeatSolver::new();
    let mut acc = HeatAccount::new(&s);
    let stable = solver.stable_step(&s, &l);
    let limit = true_limit(n, c, g);
    eprintln!(
        "stable_step = {stable:e} s, true limit = {limit:e} s, ratio {}",
        stable / limit
    );
    assert!(stable <= limit);
    let before = s.clone();
    for dt in [1.05 * limit, stable * (1.0 + 1e-12)] {
        match solver.step(&mut s, &l, dt, &mut acc) {
            Err(HeatError::StepAboveStable { dt: d, stable: st }) => {
                assert_eq!(d, dt);
                assert_eq!(st, stable);
            }
            other => panic!("expected StepAboveStable, got {other:?}"),
        }
    }
    assert_eq!(s.temperature, before.temperature);
    assert_eq!(s.time, 0.0);
    solver.step(&mut s, &l, stable, &mut acc).unwrap();
    let dt = 0.95 * limit;
    assert!(dt <= stable);
    let mut worst: Real = 0.0;
    for _ in 0..5000 {
        solver.step(&mut s, &l, dt, &mut acc).unwrap();
        let dev = s
            .temperature
            .iter()
            .fold(0.0, |a: Real, &t| a.max((t - 25.0).abs()));
        worst = worst.max(dev);
    }
    assert!(worst <= 1.0, "deviation {worst}");
    // advance never exceeds safety × stable.
    let p = ThermalParameters::default();
    let rep = solver.advance(&mut s, &l, 100.0, &p, &mut acc).unwrap();
    assert!(rep.dt <= p.safety_factor * stable);
    assert!(rep.dt * rep.steps as Real >= 100.0 * (1.0 - 1e-12));
    assert!((rep.steps - 1) as Real * p.safety_factor * stable < 100.0);
}

/// Gershgorin is tight for the uniform chain: stable_step = C/(2G), λ̂ = 4G/C, and the true
/// limit tends to it as the chain grows.
#[test]
fn gershgorin_tight_for_uniform_chain() {
    let (c, g) = (7.6, 3.0);
    for n in [10usize, 100, 1000] {
        let (s, l) = chain(n, c, g);
        let st = HeatSolver::new().stable_step(&s, &l);
        assert!((2.0 / st - 4.0 * g / c).abs() < 1e-14 * 4.0 * g / c);
        let ratio = st / true_limit(n, c, g);
        eprintln!("n = {n}: stable_step / true limit = {ratio:.8}");
        assert!(ratio <= 1.0 && ratio > 1.0 - 3.0 / (n * n) as Real);
    }
}

/// Bad input is reported, not stepped.
#[test]
fn bad_input_is_reported() {
    let (mut s, l) = chain(5, 1.0, 1.0);
    let mut solver = HeatSolver::new();
    let mut acc = HeatAccount::new(&s);
    assert!(matches!(
        solver.step(&mut s, &l, -1.0, &mut acc),
        Err(HeatError::BadParameter { field: "dt", .. })
    ));
    let p = ThermalParameters {
        safety_factor: 1.5,
        ..Default::default()
    };
    assert!(matches!(
        solver.advance(&mut s, &l, 1.0, &p, &mut acc),
        Err(HeatError::BadParameter {
            field: "safety_factor",
            ..
        })
    ));
    let mut bad = l.clone();
    bad.push(2, 9, 1.0);
    assert!(matches!(
        solver.step(&mut s, &bad, 0.1, &mut acc),
        Err(HeatError::Inconsistent { .. })
    ));
    s.capacity[1] = 0.0;
    s.touch();
    assert!(matches!(
        solver.step(&mut s, &l, 0.1, &mut acc),
        Err(HeatError::BadParameter {
            field: "capacity",
            ..
        })
    ));
    assert_eq!(solver.stable_step(&s, &l), 0.0);
    s.capacity[1] = 1.0;
    s.touch();
    s.temperature[3] = Real::NAN;
    assert!(matches!(
        solver.step(&mut s, &l, 0.1, &mut acc),
        Err(HeatError::NonFinite { .. })
    ));
}
