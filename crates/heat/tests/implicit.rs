//! The backward-Euler (implicit) scheme: accuracy, heat balance, determinism, stability at
//! huge steps, and its cost against the explicit scheme.

mod common;

use common::{
    erfc_chain_constants, granite_capacity, prescribe_balance_boundaries, random_network,
    thread_test_network,
};
use hotfrac_core::Real;
use hotfrac_heat::analytic::semi_infinite_step;
use hotfrac_heat::*;
use std::time::Instant;

fn chain(n: usize, c: Real, g: Real, t0: Real) -> (HeatState, ConductionLinks) {
    let s = HeatState::new(vec![t0; n], vec![c; n]);
    let mut l = ConductionLinks::new();
    for i in 0..n as u32 - 1 {
        l.push(i, i + 1, g);
    }
    (s, l)
}

fn max_diff(a: &[Real], b: &[Real]) -> Real {
    a.iter()
        .zip(b)
        .fold(0.0, |m: Real, (x, y)| m.max((x - y).abs()))
}

/// Two particles and one link: backward Euler gives ΔT_n = ΔT₀ (1 + λdt)^{−n} (λ = G(1/C₁ +
/// 1/C₂)) to 1e-10, at small and very large dt; its error against the exact e^{−λt} is first
/// order (halves with dt, close to the leading term λ² dt t / 2) and it lies above the exact
/// curve; C₁T₁ + C₂T₂ is conserved.
#[test]
fn two_particles_match_backward_euler_and_converge_first_order() {
    let (c1, c2, g) = (2.0, 3.0, 0.5);
    let lambda: Real = g * (1.0 / c1 + 1.0 / c2);
    let t_end = 5.0;
    let mut errors = Vec::new();
    for dt in [0.1, 0.05, 0.025, 0.0125, 2.5, 5.0] {
        let mut s = HeatState::new(vec![100.0, 20.0], vec![c1, c2]);
        let mut l = ConductionLinks::new();
        l.push(0, 1, g);
        let mut solver = HeatSolver::new();
        let mut acc = HeatAccount::new(&s);
        let steps = (t_end / dt as Real).round() as i32;
        let mut iters = 0;
        for _ in 0..steps {
            let rep = solver
                .step_implicit(&mut s, &l, dt, 1e-14, &mut acc)
                .unwrap();
            iters = iters.max(rep.cg_iterations);
        }
        let dtemp = s.temperature[0] - s.temperature[1];
        let be = 80.0 * (1.0 + lambda * dt).powi(-steps);
        let exact = 80.0 * (-lambda * t_end).exp();
        let rel_be = ((dtemp - be) / be).abs();
        let rel = (dtemp - exact) / exact;
        let predicted = 0.5 * lambda * lambda * dt * t_end;
        eprintln!(
            "dt = {dt}: ΔT = {dtemp:.12}, (1+λdt)^-n = {be:.12} (rel {rel_be:.1e}), exact {exact:.12}, rel err {rel:.3e} (λ²dt t/2 = {predicted:.3e}), ≤ {iters} CG iterations"
        );
        assert!(rel_be < 1e-10, "dt = {dt}: {dtemp} vs {be}");
        assert!(rel > 0.0, "backward Euler decays too slowly, so lies above");
        assert!(iters <= 2);
        let e = c1 * s.temperature[0] + c2 * s.temperature[1];
        assert!((e - 260.0).abs() < 1e-13 * 260.0, "heat {e}");
        assert!(acc.balance_error() < 1e-14);
        if dt < 0.05 + 1e-12 {
            assert!(
                (rel / predicted - 1.0).abs() < 0.05,
                "{rel:e} vs {predicted:e}"
            );
        }
        errors.push(rel);
    }
    for w in errors[..4].windows(2) {
        let order = w[0] / w[1];
        assert!((1.9..2.1).contains(&order), "error ratio {order}");
    }
    // advance_with splits 5 s into equal steps ≤ max_step_s: same bits as stepping by hand.
    let mut s = HeatState::new(vec![100.0, 20.0], vec![c1, c2]);
    let mut l = ConductionLinks::new();
    l.push(0, 1, g);
    let mut acc = HeatAccount::new(&s);
    let scheme = HeatScheme::Implicit {
        max_step_s: 0.3,
        tolerance: 1e-14,
    };
    let rep = HeatSolver::new()
        .advance_with(
            &mut s,
            &l,
            5.0,
            &ThermalParameters::default(),
            &scheme,
            &mut acc,
        )
        .unwrap();
    assert_eq!(rep.steps, 17);
    assert!((rep.dt - 5.0 / 17.0).abs() < 1e-15);
    assert_eq!(s.time, 5.0);
    let be = 80.0 * (1.0 + lambda * rep.dt).powi(-17);
    assert!(((s.temperature[0] - s.temperature[1] - be) / be).abs() < 1e-10);
}

/// A chain of 50 granite discs (r = 1 mm) whose node 0 follows a linear ramp of 0.01 °C/s, the
/// far end insulated. After the start-up transient (slowest time constant ≈ 2 600 s) the profile
/// is quasi-steady, T_i = a t − (C a / G) Σ_{k<i} (N − 1 − k): forward and backward Euler both
/// reproduce it exactly (the time derivative of a linear function is exact in both), so
/// backward Euler with dt = 100 × the explicit stable step matches the explicit run (and the
/// closed form) closely.
#[test]
fn ramp_quasi_steady_profile_at_100x_explicit_step() {
    let params = ThermalParameters::default();
    let r = 1e-3;
    let n = 50;
    let c = granite_capacity(r);
    let g = params.conductance(r, r, 2.0 * r, true);
    let rate = 0.01;
    let ramp = Boundary::Ramp {
        from: 25.0,
        to: 2000.0,
        rate_c_per_s: rate,
        start_s: 0.0,
    };
    let t_end = 40_000.0;
    let (mut ex, links) = chain(n, c, g, 25.0);
    ex.set_boundary(0, ramp);
    let mut im = ex.clone();
    let mut solver = HeatSolver::new();
    let stable = solver.stable_step(&ex, &links);
    let mut acc_ex = HeatAccount::new(&ex);
    let rep_ex = solver
        .advance(&mut ex, &links, t_end, &params, &mut acc_ex)
        .unwrap();
    let scheme = HeatScheme::Implicit {
        max_step_s: 100.0 * stable,
        tolerance: 1e-12,
    };
    let mut acc_im = HeatAccount::new(&im);
    let rep_im = solver
        .advance_with(&mut im, &links, t_end, &params, &scheme, &mut acc_im)
        .unwrap();
    // The closed-form quasi-steady profile.
    let t0 = 25.0 + rate * t_end;
    let mut quasi = vec![t0; n];
    for i in 1..n {
        quasi[i] = quasi[i - 1] - c * rate / g * (n - i) as Real;
    }
    let d = max_diff(&im.temperature, &ex.temperature);
    let d_ex = max_diff(&ex.temperature, &quasi);
    let d_im = max_diff(&im.temperature, &quasi);
    eprintln!(
        "ramp chain: explicit {} steps of {:.3} s, implicit {} steps of {:.1} s ({} CG iterations, ≤ {} per step); \
         profile drop {:.2} °C; max |implicit − explicit| = {d:.2e} °C, |explicit − closed form| = {d_ex:.2e}, |implicit − closed form| = {d_im:.2e}",
        rep_ex.steps,
        rep_ex.dt,
        rep_im.steps,
        rep_im.dt,
        rep_im.cg_iterations,
        rep_im.max_step_iterations,
        quasi[0] - quasi[n - 1],
    );
    assert!(rep_im.dt > 99.0 * stable && rep_im.dt <= 100.0 * stable);
    assert!(quasi[0] - quasi[n - 1] > 20.0, "a real profile");
    assert!(d < 0.05, "implicit vs explicit {d} °C");
    assert!(d_im < 0.05 && d_ex < 0.05);
    assert!(acc_im.balance_error() < 1e-12);
    // Mid-transient (t = 1 000 s, below the slowest time constant) the 127 s steps are not
    // accurate — first order: the profile has not settled yet — but they are bounded and close.
    let (mut ex2, _) = chain(n, c, g, 25.0);
    ex2.set_boundary(0, ramp);
    let mut im2 = ex2.clone();
    let mut a = HeatAccount::new(&ex2);
    solver
        .advance(&mut ex2, &links, 1000.0, &params, &mut a)
        .unwrap();
    let mut b = HeatAccount::new(&im2);
    solver
        .advance_with(&mut im2, &links, 1000.0, &params, &scheme, &mut b)
        .unwrap();
    let d_tr = max_diff(&im2.temperature, &ex2.temperature);
    eprintln!("at t = 1000 s (transient): max |implicit − explicit| = {d_tr:.3} °C");
    assert!(d_tr < 2.0);
}

/// A 400-node chain, node 0 held at 100 °C from t = 0, against the erfc profile of the
/// semi-infinite body (as tests/diffusion_chain.rs does for the explicit scheme). Backward Euler
/// adds an O(dt/t) error to the lattice's: with dt ≈ 4 × the explicit stable step the profile at
/// √(κt) = 20 h is within 0.1 °C, and the error falls as dt does (first order).
#[test]
fn fixed_end_matches_erfc_for_small_enough_dt() {
    let params = ThermalParameters::default();
    let (r, h, n, c, g, kappa) = erfc_chain_constants(&params);
    let t = (20.0 * h) * (20.0 * h) / kappa;
    let mut errors = Vec::new();
    for dt in [40.0, 20.0, 5.0] {
        let (mut s, l) = chain(n, c, g, 25.0);
        s.set_boundary(0, Boundary::Fixed(100.0));
        s.apply_boundaries();
        let mut solver = HeatSolver::new();
        let stable = solver.stable_step(&s, &l);
        let mut acc = HeatAccount::new(&s);
        let scheme = HeatScheme::Implicit {
            max_step_s: dt,
            tolerance: 1e-12,
        };
        let rep = solver
            .advance_with(&mut s, &l, t, &params, &scheme, &mut acc)
            .unwrap();
        let mut err: Real = 0.0;
        for i in 3..n {
            let e =
                s.temperature[i] - semi_infinite_step(i as Real * h, s.time, kappa, 25.0, 100.0);
            err = err.max(e.abs());
        }
        eprintln!(
            "erfc: t = {t:.1} s in {} steps of {:.2} s (= {:.1} × explicit stable), {} CG iterations: max |T − erfc| = {err:.4} °C",
            rep.steps,
            rep.dt,
            rep.dt / stable,
            rep.cg_iterations
        );
        assert!(acc.balance_error() < 1e-12);
        errors.push((rep.dt, err));
    }
    let (dt_small, err_small) = errors[2];
    assert!(dt_small > 3.0 * granite_capacity(r) / (2.0 * g));
    assert!(err_small < 0.1, "error {err_small} °C at dt = {dt_small} s");
    assert!(errors[0].1 > errors[1].1 && errors[1].1 > errors[2].1);
}

/// Fixed and Ramp particles (heating and cooling, switched on and off mid-run), insulated edges,
/// many implicit steps at loose and tight tolerances (and an explicit stretch in between):
/// E_now = E_0 + Q_in to relative round-off 1e-12 throughout; the solve defect — the part of
/// Q_in that is the residual of the inexact solve — is small and falls with the tolerance.
#[test]
fn heat_balance_to_round_off_with_prescribed_particles() {
    let c = granite_capacity(1e-3);
    let params = ThermalParameters::default();
    let mut defects = Vec::new();
    for tolerance in [1e-6, 1e-12] {
        let (_, mut s, links) = random_network(40, 30, c, 3.0, 11);
        prescribe_balance_boundaries(&mut s, 0.3, 0.2);
        let mut solver = HeatSolver::new();
        let mut acc = HeatAccount::default();
        let scheme = HeatScheme::Implicit {
            max_step_s: 10.0,
            tolerance,
        };
        let r1 = solver
            .advance_with(&mut s, &links, 1000.0, &params, &scheme, &mut acc)
            .unwrap();
        assert_eq!(r1.steps, 100);
        assert_eq!(s.temperature[0], 500.0);
        assert_eq!(s.temperature[17], 25.0 + 0.3 * 995.0);
        assert!((s.temperature[900] - 100.0).abs() < 1e-9);
        let b1 = acc.balance_error();
        // Switch boundaries, a stretch of explicit steps, then long implicit steps.
        s.set_boundary(0, Boundary::Conducting);
        s.set_boundary(1199, Boundary::Fixed(-50.0));
        solver
            .advance(&mut s, &links, 20.0, &params, &mut acc)
            .unwrap();
        let b2 = acc.balance_error();
        let scheme = HeatScheme::Implicit {
            max_step_s: 200.0,
            tolerance,
        };
        let r2 = solver
            .advance_with(&mut s, &links, 20_000.0, &params, &scheme, &mut acc)
            .unwrap();
        let b3 = acc.balance_error();
        eprintln!(
            "tolerance {tolerance:e}: {} + {} implicit steps ({} + {} CG iterations, residual ≤ {:.1e}), Q_in = {:.6e} J/m, E0 = {:.6e}, \
             balance error {b1:.1e}, {b2:.1e}, {b3:.1e}; solve defect {:.3e} J/m",
            r1.steps,
            r2.steps,
            r1.cg_iterations,
            r2.cg_iterations,
            r1.max_relative_residual.max(r2.max_relative_residual),
            acc.boundary_in,
            acc.initial,
            acc.solve_defect
        );
        assert!(acc.boundary_in.abs() > 1e-2 * acc.initial.abs());
        for b in [b1, b2, b3] {
            assert!(b < 1e-12, "balance error {b:e}");
        }
        assert!(acc.balance().abs() < 1e-12 * acc.initial);
        assert!(r1.max_relative_residual.max(r2.max_relative_residual) < 10.0 * tolerance);
        assert!((r1.solve_defect + r2.solve_defect - acc.solve_defect).abs() < 1e-9 * acc.initial);
        assert!((s.time - 21_020.0).abs() < 1e-9);
        defects.push(acc.solve_defect.abs() / acc.boundary_in.abs());
    }
    assert!(
        defects[0] < 1e-3,
        "loose solve defect {:e} of Q_in",
        defects[0]
    );
    assert!(
        defects[1] < 1e-8,
        "tight solve defect {:e} of Q_in",
        defects[1]
    );
    assert!(defects[1] < defects[0]);

    // Insulated network: nothing comes in but the solve defect; E is conserved to the solver
    // tolerance and the account to round-off.
    let (_, mut s, links) = random_network(40, 30, c, 3.0, 7);
    let e0 = s.total_heat();
    let mut solver = HeatSolver::new();
    let mut acc = HeatAccount::new(&s);
    let scheme = HeatScheme::Implicit {
        max_step_s: 50.0,
        tolerance: 1e-11,
    };
    solver
        .advance_with(&mut s, &links, 5000.0, &params, &scheme, &mut acc)
        .unwrap();
    let drift = (s.total_heat() - e0) / e0;
    eprintln!(
        "insulated: ΔE/E0 = {drift:.2e}, Q_in = {:.3e} (= defect {:.3e}), balance error {:.1e}",
        acc.boundary_in,
        acc.solve_defect,
        acc.balance_error()
    );
    assert!(drift.abs() < 1e-10);
    assert!(acc.balance_error() < 1e-12);
    assert!((acc.boundary_in - acc.solve_defect).abs() < 1e-12 * e0);
}

fn run_threads(threads: usize) -> (Vec<u64>, [u64; 4], StepReport) {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    pool.install(|| {
        let (mut s, links) = thread_test_network(0.5);
        let mut solver = HeatSolver::new();
        let mut acc = HeatAccount::new(&s);
        let scheme = HeatScheme::Implicit {
            max_step_s: 100.0,
            tolerance: 1e-10,
        };
        let rep = solver
            .advance_with(
                &mut s,
                &links,
                400.0,
                &ThermalParameters::default(),
                &scheme,
                &mut acc,
            )
            .unwrap();
        (
            s.temperature.iter().map(|t| t.to_bits()).collect(),
            [
                acc.current.to_bits(),
                acc.boundary_in.to_bits(),
                acc.solve_defect.to_bits(),
                rep.max_relative_residual.to_bits(),
            ],
            rep,
        )
    })
}

/// 21 000 particles, ≈ 57 000 links (≥ 20 chunks), Fixed and Ramp particles: implicit
/// temperatures, account, iteration counts and residuals are bit-identical at 1, 2 and 4
/// threads.
#[test]
fn implicit_bit_identical_across_thread_counts() {
    let t = Instant::now();
    let one = run_threads(1);
    let t1 = t.elapsed();
    let t = Instant::now();
    let two = run_threads(2);
    let t2 = t.elapsed();
    let four = run_threads(4);
    assert_eq!(one.0, two.0, "temperatures differ between 1 and 2 threads");
    assert_eq!(one.1, two.1, "account differs between 1 and 2 threads");
    assert_eq!(one.2, two.2);
    assert_eq!(one.0, four.0);
    assert_eq!(one.1, four.1);
    assert_eq!(one.2, four.2);
    assert!(one.2.cg_iterations > 4 * one.2.steps, "a real solve");
    eprintln!(
        "{} implicit steps of {} s, {} CG iterations: bit-identical at 1, 2, 4 threads ({:.2} s with 1 thread, {:.2} s with 2)",
        one.2.steps,
        one.2.dt,
        one.2.cg_iterations,
        t1.as_secs_f64(),
        t2.as_secs_f64()
    );
}

/// dt = 10⁶ × the explicit stable step: every step stays within the range of the initial and
/// boundary values (maximum principle) and the solution is the steady state — the linear
/// profile between two Fixed ends of a chain, a harmonic field (zero net flow into every
/// conducting particle) on a network.
#[test]
fn huge_steps_are_bounded_and_reach_steady_state() {
    // Chain: 0 °C and 100 °C ends, rough start inside [0, 100].
    let n = 100;
    let (c, g) = (7.6, 3.0);
    let (mut s, l) = chain(n, c, g, 0.0);
    for (i, t) in s.temperature.iter_mut().enumerate() {
        *t = 50.0 + 49.0 * ((i * 7) as Real).sin();
    }
    s.set_boundary(0, Boundary::Fixed(0.0));
    s.set_boundary(n - 1, Boundary::Fixed(100.0));
    s.apply_boundaries();
    let mut solver = HeatSolver::new();
    let dt = 1e6 * solver.stable_step(&s, &l);
    let mut acc = HeatAccount::new(&s);
    // The slowest mode decays by 1/(1 + λ₁dt), λ₁dt ≈ 500: a factor ≈ 500 per step.
    let mut last = Real::INFINITY;
    for step in 0..3 {
        let rep = solver
            .step_implicit(&mut s, &l, dt, 1e-12, &mut acc)
            .unwrap();
        let (lo, hi) = range(&s.temperature);
        let lin = (0..n)
            .map(|i| 100.0 * i as Real / (n - 1) as Real)
            .collect::<Vec<_>>();
        let err = max_diff(&s.temperature, &lin);
        eprintln!(
            "chain, dt = {dt:.3e} s, step {step}: {} CG iterations, T in [{lo:.3e}, {hi:.6}], max |T − linear| = {err:.2e}",
            rep.cg_iterations
        );
        assert!(lo >= -1e-9 && hi <= 100.0 + 1e-9);
        assert!(
            err < 0.05 && err < last / 100.0,
            "not converging: {err} after {last}"
        );
        last = err;
    }
    assert!(last < 1e-6, "not the steady state: {last}");
    assert!(acc.balance_error() < 1e-12);

    // Network: 0 °C and 500 °C corners, start 20–300 °C.
    let (_, mut s, links) = random_network(40, 30, granite_capacity(1e-3), 3.0, 5);
    s.set_boundary(0, Boundary::Fixed(0.0));
    s.set_boundary(1199, Boundary::Fixed(500.0));
    s.apply_boundaries();
    let dt = 1e6 * solver.stable_step(&s, &links);
    let mut acc = HeatAccount::new(&s);
    let scheme = HeatScheme::Implicit {
        max_step_s: dt,
        tolerance: 1e-12,
    };
    // λ₁dt ≈ 100 (the slowest mode: the heat stored in the far-from-boundary bulk): the
    // change shrinks by ≈ 100 per step.
    let mut last_change = Real::INFINITY;
    let mut worst = Real::INFINITY;
    for step in 0..5 {
        let before = s.temperature.clone();
        let rep = solver
            .advance_with(
                &mut s,
                &links,
                dt,
                &ThermalParameters::default(),
                &scheme,
                &mut acc,
            )
            .unwrap();
        let (lo, hi) = range(&s.temperature);
        // Net flow into each conducting particle, relative to G × the boundary range.
        let mut net = vec![0.0; s.len()];
        for k in 0..links.len() {
            let (i, j) = (links.i[k] as usize, links.j[k] as usize);
            let q = links.conductance[k] * (s.temperature[j] - s.temperature[i]);
            net[i] += q;
            net[j] -= q;
        }
        worst = (1..1199).fold(0.0, |m: Real, i| m.max(net[i].abs())) / (3.0 * 500.0);
        let change = max_diff(&before, &s.temperature);
        eprintln!(
            "network, dt = {dt:.3e} s, step {step}: {} CG iterations, T in [{lo:.4}, {hi:.4}], max |net flow| / (G ΔT) = {worst:.2e}, max change {change:.2e} °C",
            rep.cg_iterations
        );
        assert!(lo >= -1e-9 && hi <= 500.0 + 1e-9);
        if step > 0 {
            assert!(change < last_change / 30.0, "{change} after {last_change}");
        }
        last_change = change;
    }
    assert!(last_change < 1e-5, "still changing by {last_change} °C");
    assert!(worst < 1e-10, "not harmonic: {worst:e}");
    assert!(acc.balance_error() < 1e-12);
}

fn range(t: &[Real]) -> (Real, Real) {
    t.iter()
        .fold((Real::INFINITY, Real::NEG_INFINITY), |(a, b), &x| {
            (a.min(x), b.max(x))
        })
}

/// Cost on a 3 000-particle irregular network over 2 000 s: explicit steps against implicit CG
/// iterations at dt = 20 s and 2 000 s (printed with --nocapture). Counted in CSR gathers (one
/// per explicit step; one per CG iteration plus two per implicit step), implicit needs fewer.
#[test]
fn cost_report_explicit_vs_implicit() {
    let (_, s0, links) = random_network(60, 50, granite_capacity(1e-3), 3.0, 21);
    let mut s0 = s0;
    s0.set_boundary(0, Boundary::Fixed(600.0));
    s0.set_boundary(
        2999,
        Boundary::Ramp {
            from: 25.0,
            to: 400.0,
            rate_c_per_s: 0.1,
            start_s: 0.0,
        },
    );
    s0.apply_boundaries();
    let params = ThermalParameters::default();
    let duration = 2000.0;
    let mut solver = HeatSolver::new();
    let mut ex = s0.clone();
    let mut acc = HeatAccount::new(&ex);
    let t = Instant::now();
    let rep_ex = solver
        .advance(&mut ex, &links, duration, &params, &mut acc)
        .unwrap();
    let t_ex = t.elapsed().as_secs_f64();
    eprintln!(
        "{} particles, {} links; explicit: {} steps of {:.3} s, {:.3} s wall",
        s0.len(),
        links.len(),
        rep_ex.steps,
        rep_ex.dt,
        t_ex
    );
    for dt in [20.0, 2000.0] {
        let mut im = s0.clone();
        let mut acc = HeatAccount::new(&im);
        let scheme = HeatScheme::Implicit {
            max_step_s: dt,
            tolerance: 1e-10,
        };
        let t = Instant::now();
        let rep = solver
            .advance_with(&mut im, &links, duration, &params, &scheme, &mut acc)
            .unwrap();
        let t_im = t.elapsed().as_secs_f64();
        let gathers = rep.cg_iterations + 2 * rep.steps;
        eprintln!(
            "implicit dt = {dt} s: {} steps, {:.1} CG iterations per step (max {}), residual ≤ {:.1e}, {gathers} gathers, {t_im:.4} s wall ({:.1}× faster); \
             max |implicit − explicit| = {:.3} °C, balance error {:.1e}",
            rep.steps,
            rep.cg_iterations as Real / rep.steps as Real,
            rep.max_step_iterations,
            rep.max_relative_residual,
            t_ex / t_im,
            max_diff(&im.temperature, &ex.temperature),
            acc.balance_error()
        );
        assert!(
            gathers < rep_ex.steps,
            "{gathers} vs {} explicit steps",
            rep_ex.steps
        );
    }
}
