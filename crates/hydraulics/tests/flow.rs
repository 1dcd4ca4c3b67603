//! Fluid against closed forms: Poiseuille flux, rigid borehole pressurisation, two domains
//! equalising, conservation, the explicit bound, forces, splits, permeability (Eq. 29).

mod common;
use common::{closed, domains, rhombus, Scene};
use hotfrac_core::{Real, Vec2};
use hotfrac_hydraulics::*;

/// A ring of n touching discs of radius r around the origin (a borehole domain).
fn ring(n: usize, r: Real) -> Scene {
    let big = r / (std::f64::consts::PI / n as Real).sin();
    let mut s = Scene::default();
    for k in 0..n {
        let a = 2.0 * std::f64::consts::PI * k as Real / n as Real;
        s.pos.push(big * Vec2::new(a.cos(), a.sin()));
        s.radius.push(r);
    }
    s.set_pairs(
        (0..n as u32)
            .map(|k| (k, (k + 1) % n as u32, PairKind::Bonded))
            .collect(),
    );
    s.borehole = Some(Borehole {
        centre: Vec2::ZERO,
        radius: big - r,
    });
    s
}

fn saturated(integrator: Integrator) -> HydraulicParameters {
    HydraulicParameters {
        initial_fill: 1.0,
        integrator,
        ..HydraulicParameters::default()
    }
}

/// Set domain f to pressure p (saturated).
fn set_pressure(h: &mut Hydraulics, f: u32, p: Real) {
    let v = h.capacity(f) + p * h.apparent_volume(f) / h.params.bulk_modulus_pa;
    h.set_fluid_volume(f, v);
}

#[test]
fn poiseuille_flux_through_one_channel() {
    let r = 1e-3;
    let mut s = rhombus(r);
    // The shared pair carries a compressive force F: w = w0 F0/(F + F0), F0 = k_n w0/2.
    let k = s.pair(1, 2);
    s.force[k] = 300.0;
    s.kn[k] = 2e9;
    let p = saturated(Integrator::Implicit);
    let mut h = closed(p, &s);
    let d: Vec<u32> = domains(&h);
    assert_eq!(d.len(), 2);
    set_pressure(&mut h, d[0], 3e6);
    set_pressure(&mut h, d[1], 1e6);
    h.stable_step(&s.input()).unwrap();
    let flows = h.channel_flows();
    assert_eq!(flows.len(), 1);
    let w0 = p.initial_aperture_m;
    let f0 = 2e9 * w0 / 2.0;
    let w = w0 * f0 / (300.0 + f0);
    // Centroids of the two triangles are 2r/√3 apart (< r_i + r_j = 2r: not capped).
    let lc = 2.0 * r / 3f64.sqrt();
    let c0 = h.domains().centroid(d[0]);
    let c1 = h.domains().centroid(d[1]);
    assert!((c0.distance(c1) - lc).abs() < 1e-12 * lc);
    let (a, _, q) = flows[0];
    let sign = if a == d[0] { 1.0 } else { -1.0 };
    let expected = w.powi(3) / (12.0 * p.viscosity_pa_s) * 2e6 / lc;
    assert!(
        (sign * q - expected).abs() < 1e-12 * expected,
        "{q:e} vs {expected:e}"
    );
}

/// Rigid borehole fed at Q: P(t) = K_f Q t / V_b, in both integrators.
#[test]
fn rigid_borehole_pressurisation() {
    let s = ring(24, 1e-3);
    for integrator in [Integrator::Explicit, Integrator::Implicit] {
        let q = 1e-3;
        let mut h = Hydraulics::new(
            saturated(integrator),
            WallConditions::default(),
            BoreholeDrive::Rate(q),
            &s.input(),
        )
        .unwrap();
        let b = h.borehole().expect("borehole found");
        let n = 24.0;
        let big = 1e-3 / (std::f64::consts::PI / n).sin();
        let vb = 0.5 * n * big * big * (2.0 * std::f64::consts::PI / n).sin();
        assert!((h.apparent_volume(b) - vb).abs() < 1e-12 * vb);
        let dt = 1e-7;
        for step in 1..=50 {
            h.advance(&s.input(), dt).unwrap();
            let t = step as Real * dt;
            let exact = 2.0e9 * q * t / vb;
            let got = h.borehole_pressure();
            assert!(
                (got - exact).abs() < 1e-9 * exact,
                "{integrator:?} step {step}: {got:e} vs {exact:e}"
            );
        }
        assert!(h.account().balance_error() < 1e-12);
        assert!((h.account().injected - q * 50.0 * dt).abs() < 1e-15 * q);
    }
}

/// Two saturated domains joined by one channel: ΔP decays as exp(−C (1/c₁ + 1/c₂) t), c = V_r/K_f.
#[test]
fn two_domains_equalise_at_the_linear_rate() {
    let r = 1e-3;
    let s = rhombus(r);
    let mut results = Vec::new();
    for integrator in [Integrator::Explicit, Integrator::Implicit] {
        let p = saturated(integrator);
        let mut h = closed(p, &s);
        let d: Vec<u32> = domains(&h);
        set_pressure(&mut h, d[0], 5e6);
        set_pressure(&mut h, d[1], 1e6);
        let stable = h.stable_step(&s.input()).unwrap();
        let flows = h.channel_flows();
        let c = flows[0].2 / 4e6;
        let cap = |f: u32| h.apparent_volume(f) / p.bulk_modulus_pa;
        let rate = c * (1.0 / cap(d[0]) + 1.0 / cap(d[1]));
        // Gershgorin of two equal nodes is exact: stable step 2/λ.
        assert!((stable - 2.0 / rate).abs() < 1e-12 * stable);
        let tau = 1.0 / rate;
        let dt = tau / 2000.0;
        for _ in 0..2000 {
            h.advance(&s.input(), dt).unwrap();
        }
        let dp = h.pressure(d[0]) - h.pressure(d[1]);
        let exact = 4e6 * (-1.0f64).exp();
        // First-order schemes at dt = τ/2000: error ≈ t dt rate²/2 = 2.5e-4 relative.
        assert!(
            ((dp - exact) / exact).abs() < 4e-4,
            "{integrator:?}: {dp:e} vs {exact:e}"
        );
        assert!(h.account().balance_error() < 1e-12);
        results.push(dp);
    }
    // Forward and backward Euler bracket the exponential.
    assert!(results[0] < 4e6 * (-1.0f64).exp() && results[1] > 4e6 * (-1.0f64).exp());
}

/// As dt → 0 the implicit result approaches the explicit one (first order: 10× smaller dt,
/// ≈ 10× smaller gap).
#[test]
fn implicit_equals_explicit_as_dt_goes_to_zero() {
    let s = rhombus(1e-3);
    let run = |integrator: Integrator, steps: usize| {
        let mut h = closed(saturated(integrator), &s);
        let d: Vec<u32> = domains(&h);
        set_pressure(&mut h, d[0], 5e6);
        set_pressure(&mut h, d[1], 1e6);
        let tau = 0.5 * h.stable_step(&s.input()).unwrap();
        for _ in 0..steps {
            h.advance(&s.input(), tau / steps as Real).unwrap();
        }
        h.pressure(d[0])
    };
    let gap = |n| (run(Integrator::Explicit, n) - run(Integrator::Implicit, n)).abs();
    let (g1, g2) = (gap(100), gap(1000));
    assert!(g2 < 0.15 * g1 && g2 < 1e-3 * 5e6, "{g1:e} {g2:e}");
}

/// The explicit integrator refuses a step above its bound, and an advance that would need more
/// sub-steps than allowed; the state is untouched.
#[test]
fn explicit_refuses_steps_above_its_bound() {
    let s = rhombus(1e-3);
    let p = HydraulicParameters {
        max_substeps: 10,
        ..saturated(Integrator::Explicit)
    };
    let mut h = closed(p, &s);
    let d: Vec<u32> = domains(&h);
    set_pressure(&mut h, d[0], 5e6);
    let stable = h.stable_step(&s.input()).unwrap();
    let before = h.pressure(d[0]);
    assert!(matches!(
        h.substep_explicit(&s.input(), 1.01 * stable),
        Err(HydraulicError::StepAboveStable { .. })
    ));
    assert!(matches!(
        h.advance(&s.input(), 20.0 * stable),
        Err(HydraulicError::TooManySubsteps { needed: 23, .. })
    ));
    assert_eq!(h.pressure(d[0]), before);
    h.substep_explicit(&s.input(), stable).unwrap();
    let rep = h.advance(&s.input(), 5.0 * stable).unwrap();
    assert_eq!(rep.steps, 6);
}

/// Eq. 19 forces of one closed domain sum to zero, point outwards, and are added.
#[test]
fn pressure_forces_of_a_closed_domain_sum_to_zero() {
    let s = ring(16, 1e-3);
    let mut h = Hydraulics::new(
        saturated(Integrator::Implicit),
        WallConditions::default(),
        BoreholeDrive::Rate(1e-3),
        &s.input(),
    )
    .unwrap();
    h.advance(&s.input(), 1e-6).unwrap();
    let p = h.borehole_pressure();
    assert!(p > 0.0);
    let mut force = vec![Vec2::new(1.0, -2.0); s.pos.len()];
    h.add_forces(&s.input(), &mut force);
    let mut sum = Vec2::ZERO;
    for (k, f) in force.iter().enumerate() {
        let own = *f - Vec2::new(1.0, -2.0);
        sum += own;
        // Outwards (away from the borehole centre), magnitude P × chord (= P × 2r sin(π/16)·…).
        assert!(own.dot(s.pos[k]) > 0.0);
    }
    let scale = p * 1e-3;
    assert!(sum.length() < 1e-12 * scale, "{sum:?}");
}

/// Splits share V_f so that the pressures match; merges add; the fluid is conserved.
#[test]
fn merge_adds_and_split_shares() {
    let r = 1e-3;
    let mut s = rhombus(r);
    let p = saturated(Integrator::Implicit);
    let mut h = closed(p, &s);
    let d: Vec<u32> = domains(&h);
    set_pressure(&mut h, d[0], 4e6);
    set_pressure(&mut h, d[1], 2e6);
    let before = h.account().stored;
    let total = |h: &Hydraulics| -> Real {
        (0..h.domains().slots() as u32)
            .filter(|&f| h.domains().is_domain(f))
            .map(|f| h.fluid_volume(f))
            .sum()
    };
    let vf = total(&h);
    // Merge: open the shared edge beyond the cut-off.
    let k = s.pair(1, 2);
    s.open(k, 1e-3);
    h.sync_topology(&s.input()).unwrap();
    let one: Vec<u32> = domains(&h);
    assert_eq!(one.len(), 1);
    assert!((total(&h) - vf).abs() < 1e-15 * vf);
    // Merged pressure: K_f (ΣV_f − ΣV_cap)/ΣV_r = V_r-weighted mean of 4 and 2 MPa (equal V_r).
    assert!((h.pressure(one[0]) - 3e6).abs() < 1e-6 * 3e6);
    // Split again: both halves at the same pressure.
    s.kind[k] = PairKind::Contact;
    h.sync_topology(&s.input()).unwrap();
    let two: Vec<u32> = domains(&h);
    assert_eq!(two.len(), 2);
    assert!((h.pressure(two[0]) - h.pressure(two[1])).abs() < 1e-9 * 3e6);
    assert!((h.pressure(two[0]) - 3e6).abs() < 1e-6 * 3e6);
    assert!((total(&h) - vf).abs() < 1e-15 * vf);
    h.advance(&s.input(), 1e-6).unwrap();
    assert!(
        h.account().balance_error() < 1e-12,
        "{:?} {before}",
        h.account()
    );
}

/// Eq. 29 on a regular network: a square lattice of touching discs, pressure fixed on top,
/// drained at the bottom. Every channel has L_c = 2r and w = w0, so each of the nx − 1 columns
/// of ny − 1 square domains is ny equal conductances C = w0³/(12 μ 2r) in series:
/// Q = (nx − 1) C ΔP / ny, and k = ρ g Q H / (ΔP W) by Eq. 29.
#[test]
fn permeability_of_a_regular_network() {
    let (nx, ny, r) = (12usize, 9usize, 1e-3);
    let s = Scene::square(nx, ny, r);
    let dp = 1e6;
    let walls = WallConditions {
        top: WallCondition::FixedPressure(dp),
        bottom: WallCondition::Drained,
        ..WallConditions::default()
    };
    let p = saturated(Integrator::Implicit);
    let mut h = Hydraulics::new(p, walls, BoreholeDrive::Closed, &s.input()).unwrap();
    h.domains().assert_well_formed(&s.pos);
    assert_eq!(h.domains().domain_count(), (nx - 1) * (ny - 1));
    // Steady state in three long backward-Euler steps, then steps of 20 s (≈ 25 × the slowest
    // time scale, ≈ 0.8 s): the state-derived pressures after a step of dt carry a round-off of
    // ε |Q| dt / (V_r/K_f), which the short steps relax away.
    for _ in 0..3 {
        h.advance(&s.input(), 1e6).unwrap();
    }
    for _ in 0..6 {
        h.advance(&s.input(), 20.0).unwrap();
    }
    let slots = h.domains().slots() as u32;
    let (mut q_in, mut q_out) = (0.0, 0.0);
    for (_, b, q) in h.channel_flows() {
        if b == slots + 3 {
            q_in -= q;
        } else if b == slots + 2 {
            q_out += q;
        }
    }
    let c = p.initial_aperture_m.powi(3) / (12.0 * p.viscosity_pa_s * 2.0 * r);
    let exact = (nx - 1) as Real * c * dp / ny as Real;
    assert!(
        (q_out - exact).abs() < 1e-9 * exact,
        "{q_out:e} vs {exact:e}"
    );
    assert!((q_in - q_out).abs() < 1e-9 * exact);
    let (height, width) = (2.0 * r * ny as Real, 2.0 * r * nx as Real);
    let k = hydraulic_conductivity(q_out, dp, height, width, p.density_kg_m3);
    let k_exact = p.density_kg_m3 * GRAVITY * (nx - 1) as Real * c * height / (ny as Real * width);
    assert!((k - k_exact).abs() < 1e-9 * k_exact);
    assert!(h.account().balance_error() < 1e-9, "{:?}", h.account());
}

/// Eq. 18 integrated: a saturated domain whose ring expands by dV_r drops to
/// P = K_f (V_f − V_cap − dV_r)/(V_r + dV_r) with no flow.
#[test]
fn volume_change_moves_the_pressure_by_eq18() {
    let mut s = ring(12, 1e-3);
    let p = saturated(Integrator::Implicit);
    let mut h = closed(p, &s);
    let b = h.borehole().unwrap();
    set_pressure(&mut h, b, 2e7);
    let (vf, vcap, vr) = (h.fluid_volume(b), h.capacity(b), h.apparent_volume(b));
    for q in s.pos.iter_mut() {
        *q *= 1.0 + 1e-5;
    }
    h.advance(&s.input(), 1e-6).unwrap();
    let vr1 = vr * (1.0 + 1e-5) * (1.0 + 1e-5);
    let dv = vr1 - vr;
    assert!((h.apparent_volume(b) - vr1).abs() < 1e-12 * vr1);
    let exact = p.bulk_modulus_pa * (vf - vcap - dv) / vr1;
    assert!(
        (h.pressure(b) - exact).abs() < 1e-9 * exact,
        "{} vs {exact}",
        h.pressure(b)
    );
    assert!(h.pressure(b) < 2e7);
    assert_eq!(h.fluid_volume(b), vf);
}

/// Eq. 20: channel shear (w/2) ΔP on both particles of the channel; with Eq. 19 summing to zero
/// per domain, the total fluid force is w ΔP along the line between the centroids.
#[test]
fn channel_shear_is_w_half_delta_p_on_both_particles() {
    let r = 1e-3;
    let s = rhombus(r);
    let p = saturated(Integrator::Implicit);
    let mut h = closed(p, &s);
    let d: Vec<u32> = domains(&h);
    set_pressure(&mut h, d[0], 3e6);
    set_pressure(&mut h, d[1], 1e6);
    h.stable_step(&s.input()).unwrap();
    let mut force = vec![Vec2::ZERO; 4];
    h.add_forces(&s.input(), &mut force);
    let total: Vec2 = force.iter().copied().sum();
    let dir = (h.domains().centroid(d[1]) - h.domains().centroid(d[0])).normalize();
    let expected = p.initial_aperture_m * 2e6 * dir;
    assert!(
        (total - expected).length() < 1e-9 * expected.length(),
        "{total:?} vs {expected:?}"
    );
}

/// A hexagonal specimen with a central borehole fed at 1e-3 m³/s, a crack then opened from the
/// borehole to the right wall; `walls` whether the wall box is given (impermeable sides).
fn crack_to_the_wall(walls: bool) -> (Hydraulics, Real, Real) {
    let r = 1e-3;
    let mut s = Scene::hex(0.03, 0.03, r);
    let b = s.walls.unwrap();
    let c = Vec2::new(0.5 * (b.xmin + b.xmax), 0.5 * (b.ymin + b.ymax));
    s.cut_borehole(c, 3.0 * r);
    if !walls {
        s.walls = None;
    }
    let mut h = Hydraulics::new(
        HydraulicParameters::default(),
        WallConditions::default(),
        BoreholeDrive::Rate(1e-3),
        &s.input(),
    )
    .unwrap();
    for _ in 0..5 {
        h.advance(&s.input(), 1e-5).unwrap();
    }
    let before = h.account().stored;
    // Midway between two rows of the lattice, from the borehole centre to past the wall.
    let row = 3f64.sqrt() * r;
    let y = r + ((c.y - r) / row).round() * row + 0.5 * row;
    let opened = s.open_crack(y, c.x, b.xmax + r, 1e-4);
    assert!(opened > 10, "{opened} pairs opened");
    h.sync_topology(&s.input()).unwrap();
    (h, before, y)
}

#[test]
fn a_crack_to_an_impermeable_wall_keeps_its_fluid() {
    let (mut h, before, _) = crack_to_the_wall(true);
    let a = *h.account();
    // Nothing leaves through an impermeable wall: the borehole opened into the rim, which
    // holds the fluid and is still fed.
    assert_eq!(a.spilled, 0.0);
    assert!(h.rim().is_some());
    assert_eq!(h.borehole(), h.rim());
    assert!(
        (a.stored - before).abs() <= 1e-12 * before,
        "{} {before}",
        a.stored
    );
    assert!(a.balance_error() < 1e-12);
    let s_before = a.stored;
    let r = 1e-3;
    let mut s = Scene::hex(0.03, 0.03, r);
    let b = s.walls.unwrap();
    let c = Vec2::new(0.5 * (b.xmin + b.xmax), 0.5 * (b.ymin + b.ymax));
    s.cut_borehole(c, 3.0 * r);
    let row = 3f64.sqrt() * r;
    let y = r + ((c.y - r) / row).round() * row + 0.5 * row;
    s.open_crack(y, c.x, b.xmax + r, 1e-4);
    for _ in 0..10 {
        h.advance(&s.input(), 1e-5).unwrap();
    }
    let a = *h.account();
    // Ten more steps of 1e-5 s at 1e-3 m³/s: 1e-7 m³/m injected and stored.
    assert!(
        ((a.stored - s_before) - 1e-7).abs() < 1e-15,
        "{}",
        a.stored - s_before
    );
    assert!(a.balance_error() < 1e-12);
    // The rim's pressure is the state's: K_f (V_f − V_cap)/V_r once saturated, else 0.
    let f = h.rim().unwrap();
    let excess = h.fluid_volume(f) - h.capacity(f);
    let p = (h.params.bulk_modulus_pa * excess / h.apparent_volume(f)).max(0.0);
    assert!((h.rim_pressure() - p).abs() <= 1e-9 * p.max(1.0));
}

#[test]
fn without_walls_a_crack_to_the_edge_spills() {
    // The same crack with no wall box: the outer face is unbounded and its fluid is booked as
    // spilled (the account still balances), and the borehole is gone.
    let (h, before, _) = crack_to_the_wall(false);
    let a = h.account();
    assert!(a.spilled > 0.5 * before, "{} {before}", a.spilled);
    assert!(h.rim().is_none() && h.borehole().is_none());
    assert!(a.balance_error() < 1e-12);
}

/// MODEL §5: V_f ≥ 0. A dry domain squeezed by more than its pore volume (V_r down 5 %,
/// φ 0.5 %: V_cap < 0) has its pores shut and no fluid: its pressure is 0, it drives nothing
/// out, and a saturated neighbour fills it. Before the pore floor it had a pressure
/// K_f |V_cap|/V_r ≈ 90 MPa without fluid, pushed fluid it did not hold into the neighbour
/// and was left with V_f < 0 (as the Q 0.01 injections left −1e-9 m³/m). Fluid stays
/// conserved to round-off in both integrators.
#[test]
fn a_dry_domain_squeezed_shut_holds_no_pressure_and_no_negative_fluid() {
    for integrator in [Integrator::Implicit, Integrator::Explicit] {
        let r = 1e-3;
        let mut s = rhombus(r);
        let p = HydraulicParameters {
            integrator,
            ..HydraulicParameters::default()
        };
        let mut h = closed(p, &s);
        let d: Vec<u32> = domains(&h);
        assert_eq!(d.len(), 2);
        // Which triangle has disc 3 (the one squeezed)?
        let (wet, dry) = if h.domains().cycle(d[0]).contains(&3) {
            (d[1], d[0])
        } else {
            (d[0], d[1])
        };
        set_pressure(&mut h, wet, 1e6);
        let vr = h.apparent_volume(dry);
        // Disc 3 moves 5 % of its height towards the edge 1–2: the dry triangle loses 5 %.
        let mid = 0.5 * (s.pos[1] + s.pos[2]);
        s.pos[3] = mid + (s.pos[3] - mid) * 0.95;
        let before = h.fluid_volume(wet);
        for _ in 0..20 {
            h.advance(&s.input(), 1e-5).unwrap();
            for &f in &d {
                assert!(
                    h.fluid_volume(f) >= 0.0,
                    "{integrator:?}: V_f = {:e} in domain {f}",
                    h.fluid_volume(f)
                );
            }
        }
        assert!(h.apparent_volume(dry) < 0.96 * vr);
        assert_eq!(h.capacity(dry), 0.0, "{integrator:?}: the pores are shut");
        assert!(
            h.fluid_volume(dry) > 0.0 && h.fluid_volume(wet) < before,
            "{integrator:?}: the wet domain fills the shut one"
        );
        assert!(
            h.account().balance_error() < 1e-12,
            "{integrator:?}: {:?}",
            h.account()
        );
    }
}
