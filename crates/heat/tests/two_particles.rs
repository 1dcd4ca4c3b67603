//! Two particles and one link: the exact exponential relaxation.

use hotfrac_core::Real;
use hotfrac_heat::*;

fn run(dt: Real, t_end: Real) -> (HeatState, Real) {
    let (c1, c2, g) = (2.0, 3.0, 0.5);
    let mut s = HeatState::new(vec![100.0, 20.0], vec![c1, c2]);
    let mut l = ConductionLinks::new();
    l.push(0, 1, g);
    let mut solver = HeatSolver::new();
    let mut acc = HeatAccount::new(&s);
    let steps = (t_end / dt).round() as usize;
    for _ in 0..steps {
        solver.step(&mut s, &l, dt, &mut acc).unwrap();
    }
    let lambda = g * (1.0 / c1 + 1.0 / c2);
    (s, lambda)
}

/// ΔT(t) = ΔT₀ e^{−G(1/C₁+1/C₂)t}: the explicit result is exactly (1 − λdt)ⁿ, lies below the
/// exact curve with the implicit (1 + λdt)⁻ⁿ above it, its error is first order in dt and small,
/// and C₁T₁ + C₂T₂ is conserved.
#[test]
fn exponential_relaxation() {
    let t_end = 5.0;
    let dt0 = 0.01;
    let mut errors = Vec::new();
    for dt in [dt0, dt0 / 2.0, dt0 / 4.0] {
        let (s, lambda) = run(dt, t_end);
        let n = (t_end / dt).round() as i32;
        let dtemp = s.temperature[0] - s.temperature[1];
        let exact = 80.0 * (-lambda * t_end).exp();
        let explicit = 80.0 * (1.0 - lambda * dt).powi(n);
        let implicit = 80.0 * (1.0 + lambda * dt).powi(-n);
        assert!(
            ((dtemp - explicit) / explicit).abs() < 1e-12,
            "{dtemp} vs {explicit}"
        );
        assert!(explicit < exact && exact < implicit);
        let rel = (dtemp - exact).abs() / exact;
        // Leading error of forward Euler: λ² dt t / 2.
        let predicted = 0.5 * lambda * lambda * dt * t_end;
        assert!(
            (rel / predicted - 1.0).abs() < 0.05,
            "rel {rel:e} vs {predicted:e}"
        );
        assert!(rel < 5e-3);
        errors.push(rel);
        // Heat conserved to round-off.
        let e = 2.0 * s.temperature[0] + 3.0 * s.temperature[1];
        assert!((e - 260.0).abs() < 1e-13 * 260.0, "heat {e}");
        eprintln!("dt = {dt}: ΔT = {dtemp}, exact {exact}, rel err {rel:e}");
    }
    for w in errors.windows(2) {
        let order = w[0] / w[1];
        assert!((1.9..2.1).contains(&order), "error ratio {order}");
    }
}

/// The stable step of the pair is the Gershgorin bound 2 / max_i G(1/C_i + 1/√(C₁C₂)), below the
/// exact limit 2/λ.
#[test]
fn two_particle_stable_step() {
    let (c1, c2, g): (Real, Real, Real) = (2.0, 3.0, 0.5);
    let s = HeatState::new(vec![100.0, 20.0], vec![c1, c2]);
    let mut l = ConductionLinks::new();
    l.push(0, 1, g);
    let st = HeatSolver::new().stable_step(&s, &l);
    let bound = g / c1 + g / (c1 * c2).sqrt();
    assert!((st - 2.0 / bound).abs() < 1e-15 * st);
    assert!(st < 2.0 / (g * (1.0 / c1 + 1.0 / c2)));
}
