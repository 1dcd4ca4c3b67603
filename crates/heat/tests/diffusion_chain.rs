//! A chain heated at one end against the erfc solution of the semi-infinite body.

mod common;

use common::erfc_chain_constants;
use hotfrac_core::Real;
use hotfrac_heat::analytic::semi_infinite_step;
use hotfrac_heat::*;

/// A chain of 400 equal bonded discs (r = 1 mm, spacing h = 2r), node 0 held at 100 °C, the rest
/// at 25 °C. The discrete diffusivity of a chain is κ = G h² / C (G h per unit section gradient,
/// C/h per unit length). After t the profile approaches T = 25 + 75 erfc(x / (2√(κt))),
/// x = i h; the error is the lattice's O(h²/(κt)) plus forward Euler's O(dt/t) and falls as t
/// grows.
#[test]
fn chain_matches_erfc_profile() {
    let params = ThermalParameters::default();
    let (_, h, n, c, g, kappa) = erfc_chain_constants(&params);
    let mut s = HeatState::new(vec![25.0; n], vec![c; n]);
    s.set_boundary(0, Boundary::Fixed(100.0));
    s.apply_boundaries();
    let mut l = ConductionLinks::new();
    for i in 0..n as u32 - 1 {
        l.push(i, i + 1, g);
    }
    let mut solver = HeatSolver::new();
    let mut acc = HeatAccount::new(&s);
    let mut last_err = Real::INFINITY;
    // Diffusion lengths √(κt) = 5h, 10h, 20h (the far end, 400 h away, stays at 25 °C).
    let mut t_prev = 0.0;
    for lengths in [5.0, 10.0, 20.0] {
        let t = (lengths * h) * (lengths * h) / kappa;
        let rep = solver
            .advance(&mut s, &l, t - t_prev, &params, &mut acc)
            .unwrap();
        t_prev = t;
        let mut max_err: Real = 0.0;
        let mut max_err_all: Real = 0.0;
        for i in 0..n {
            let e = (s.temperature[i]
                - semi_infinite_step(i as Real * h, s.time, kappa, 25.0, 100.0))
            .abs();
            max_err_all = max_err_all.max(e);
            if i >= 3 {
                max_err = max_err.max(e);
            }
        }
        eprintln!(
            "√(κt) = {lengths} h (t = {:.1} s, {} steps of {:.3} s): max |T − erfc| = {max_err:.4} °C (nodes ≥ 3), {max_err_all:.4} °C (all)",
            s.time, rep.steps, rep.dt
        );
        assert!(max_err < 1.0, "max error {max_err} °C");
        assert!(max_err_all < 1.5);
        assert!(max_err < last_err, "error should fall with time");
        last_err = max_err;
    }
    assert!(last_err < 0.02);
    assert!(acc.balance_error() < 1e-12);
}
