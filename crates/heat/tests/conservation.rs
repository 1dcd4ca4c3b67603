//! Heat conservation and the heat account.

mod common;

use common::{granite_capacity, prescribe_balance_boundaries, random_network};
use hotfrac_core::Real;
use hotfrac_heat::*;

/// Insulated network (≈ 3000 links): Σ C_i T_i is conserved to round-off over many steps, and
/// the solver's own sum is the same bits as `HeatState::total_heat`.
#[test]
fn insulated_network_conserves_heat() {
    let c = granite_capacity(1e-3);
    let (_, mut s, links) = random_network(40, 30, c, 3.0, 7);
    assert!(links.len() > 2500, "{} links", links.len());
    let mut solver = HeatSolver::new();
    let mut acc = HeatAccount::new(&s);
    let e0 = s.total_heat();
    let dt = 0.9 * solver.stable_step(&s, &links);
    let spread0 = spread(&s);
    let mut worst: Real = 0.0;
    for _ in 0..5000 {
        solver.step(&mut s, &links, dt, &mut acc).unwrap();
        worst = worst.max(((s.total_heat() - e0) / e0).abs());
    }
    assert_eq!(acc.current.to_bits(), s.total_heat().to_bits());
    assert_eq!(acc.boundary_in, 0.0);
    eprintln!(
        "{} links, 5000 steps: worst |E − E0|/E0 = {worst:e}, balance error {:e}, spread {spread0:.1} → {:.3} °C",
        links.len(),
        acc.balance_error(),
        spread(&s)
    );
    assert!(worst < 1e-12);
    assert!(acc.balance_error() < 1e-12);
    // It did conduct: the temperature spread shrank a lot.
    assert!(spread(&s) < 0.5 * spread0);
}

fn spread(s: &HeatState) -> Real {
    let (lo, hi) = s
        .temperature
        .iter()
        .fold((Real::INFINITY, Real::NEG_INFINITY), |(a, b), &t| {
            (a.min(t), b.max(t))
        });
    hi - lo
}

/// With Fixed and Ramp particles (heating and cooling, switched on mid-run and back to
/// conducting), E_now = E_0 + Q_in to round-off, and Q_in is what went in.
#[test]
fn account_balances_with_prescribed_particles() {
    let c = granite_capacity(1e-3);
    let (_, mut s, links) = random_network(40, 30, c, 3.0, 11);
    let params = ThermalParameters::default();
    prescribe_balance_boundaries(&mut s, 2.0, 1.0);
    let mut solver = HeatSolver::new();
    let mut acc = HeatAccount::default();
    let e_start = s.total_heat();
    solver
        .advance(&mut s, &links, 100.0, &params, &mut acc)
        .unwrap();
    assert_eq!(acc.initial, e_start);
    assert_eq!(s.temperature[0], 500.0);
    assert_eq!(s.temperature[17], 25.0 + 2.0 * 95.0);
    assert!((s.temperature[900] - 200.0).abs() < 1e-9);
    let b1 = acc.balance_error();
    // Switch: one more Fixed, the hot one back to conducting.
    s.set_boundary(0, Boundary::Conducting);
    s.set_boundary(1199, Boundary::Fixed(-50.0));
    solver
        .advance(&mut s, &links, 200.0, &params, &mut acc)
        .unwrap();
    let b2 = acc.balance_error();
    eprintln!(
        "Q_in = {:.6e} J/m, E0 = {:.6e}, balance error {b1:e} then {b2:e}, {} steps",
        acc.boundary_in, acc.initial, acc.steps
    );
    assert!(acc.boundary_in.abs() > 1e-3 * acc.initial.abs());
    assert!(b1 < 1e-12 && b2 < 1e-12);
    assert!((s.time - 300.0).abs() < 1e-12);
    // The absolute imbalance is round-off of the total.
    assert!(acc.balance().abs() < 1e-12 * acc.initial);
}

/// A chain heated by a single Fixed end: the boundary input equals the heat gained.
#[test]
fn boundary_input_equals_heat_gained() {
    let n = 20;
    let mut s = HeatState::new(vec![25.0; n], vec![2.0; n]);
    s.set_boundary(0, Boundary::Fixed(100.0));
    s.apply_boundaries();
    let mut l = ConductionLinks::new();
    for i in 0..n as u32 - 1 {
        l.push(i, i + 1, 1.0);
    }
    let mut solver = HeatSolver::new();
    let mut acc = HeatAccount::new(&s);
    let e0 = s.total_heat();
    // Long enough to reach 100 °C everywhere.
    solver
        .advance(&mut s, &l, 20000.0, &ThermalParameters::default(), &mut acc)
        .unwrap();
    assert!(s.temperature.iter().all(|&t| (t - 100.0).abs() < 1e-6));
    let gained = s.total_heat() - e0;
    assert!((gained - 19.0 * 2.0 * 75.0).abs() < 1e-4);
    eprintln!(
        "Q_in = {}, gained = {gained}, steps {}",
        acc.boundary_in, acc.steps
    );
    assert!((acc.boundary_in - gained).abs() < 1e-12 * e0);
}
