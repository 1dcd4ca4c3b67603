//! Mechanics against closed-form cases.

use hotfrac_core::Vec2;
use hotfrac_mechanics::*;

fn world(
    pos: Vec<Vec2>,
    r: Vec<f64>,
    bonds: &[(u32, u32)],
    damping: DampingModel,
    mat: MaterialParameters,
    walls: WallSet,
) -> MechanicsWorld {
    let p = ParticleSet::new(pos, r, 2630.0, 0.0);
    let g = vec![0.0; bonds.len()];
    let b = BondSet::new(bonds, &g, &p.pos, &p.rot);
    let integ = IntegrationParameters {
        damping,
        ..Default::default()
    };
    MechanicsWorld::new(p, b, walls, mat, integ).unwrap()
}

fn no_walls() -> WallSet {
    WallSet::new([-10.0, -10.0, 10.0, 10.0], [WallControl::Absent; 4])
}

/// Hexagonal patch of equal touching discs with bonds between neighbours.
fn hex(nx: usize, ny: usize, r: f64) -> (Vec<Vec2>, Vec<f64>, Vec<(u32, u32)>) {
    let mut pos = Vec::new();
    for j in 0..ny {
        for i in 0..nx {
            let x = 2.0 * r * i as f64 + if j % 2 == 1 { r } else { 0.0 };
            pos.push(Vec2::new(x, j as f64 * r * 3f64.sqrt()));
        }
    }
    let mut bonds = Vec::new();
    for a in 0..pos.len() {
        for b in a + 1..pos.len() {
            if (pos[a] - pos[b]).length() < 2.0 * r * 1.0001 {
                bonds.push((a as u32, b as u32));
            }
        }
    }
    let n = pos.len();
    (pos, vec![r; n], bonds)
}

#[test]
fn free_particles_move_exactly_as_newton_says() {
    let mut w = world(
        vec![Vec2::ZERO, Vec2::new(1.0, 0.0)],
        vec![1e-3, 1e-3],
        &[],
        DampingModel::None,
        MaterialParameters::default(),
        no_walls(),
    );
    w.particles.vel[0] = Vec2::new(2.0, -1.0);
    w.particles.ang_vel[1] = 3.0;
    let m = w.particles.mass[0];
    w.particles.external_force[0] = Vec2::new(0.0, 5.0);
    let mut pipe = MechanicsPipeline::new(&w);
    pipe.step(&mut w).unwrap();
    let dt = w.dt;
    let n = 1000;
    for _ in 1..n {
        pipe.step(&mut w).unwrap();
    }
    let t = n as f64 * dt;
    // Leapfrog with a constant force: x = v0 t + a dt² n(n+1)/2.
    let a = 5.0 / m;
    let x_expected = Vec2::new(2.0 * t, -t + a * dt * dt * (n * (n + 1)) as f64 / 2.0);
    assert!(
        (w.particles.pos[0] - x_expected).length() < 1e-12,
        "{:?} vs {:?}",
        w.particles.pos[0],
        x_expected
    );
    assert_eq!(w.particles.pos[1], Vec2::new(1.0, 0.0));
    assert!((w.particles.rot[1] - 3.0 * t).abs() < 1e-12);
    // Energy: the work of the external force equals the kinetic energy gained.
    assert!(
        w.energy.balance_error() < 1e-4,
        "{}",
        w.energy.balance_error()
    );
}

#[test]
fn undamped_bonded_lattice_conserves_energy() {
    let r = 1e-3;
    let (pos, rad, bonds) = hex(8, 8, r);
    // Spread the lattice by a small gap so that only the bonds act (contacts never touch and
    // so cannot dissipate by friction); the bonds are created with that gap.
    let gap = 1e-4 * r;
    let f = 1.0 + gap / (2.0 * r);
    let pos: Vec<Vec2> = pos.iter().map(|p| *p * f).collect();
    let p = ParticleSet::new(pos, rad, 2630.0, 0.0);
    let b = BondSet::new(&bonds, &vec![gap; bonds.len()], &p.pos, &p.rot);
    // Leapfrog conserves a shadow energy: the measured one oscillates by O((ω dt)²), so a
    // small safety factor shows conservation sharply.
    let integ = IntegrationParameters {
        damping: DampingModel::None,
        safety_factor: 0.2,
        ..Default::default()
    };
    let mut w =
        MechanicsWorld::new(p, b, no_walls(), MaterialParameters::default(), integ).unwrap();
    // A random-ish initial velocity field, small enough to stay elastic.
    for i in 0..w.particles.len() {
        let s = ((i * 7919) % 13) as f64 / 13.0 - 0.5;
        let c = ((i * 104729) % 17) as f64 / 17.0 - 0.5;
        w.particles.vel[i] = Vec2::new(s, c) * 1e-4;
        w.particles.ang_vel[i] = s * 0.05;
    }
    let mut pipe = MechanicsPipeline::new(&w);
    pipe.step(&mut w).unwrap();
    let e0 = w.energy.kinetic + w.energy.strain;
    for _ in 0..20_000 {
        pipe.step(&mut w).unwrap();
    }
    let e1 = w.energy.kinetic + w.energy.strain;
    assert!(w.cracks.is_empty());
    assert!(
        ((e1 - e0) / e0).abs() < 5e-3,
        "energy drift {}",
        (e1 - e0) / e0
    );
    assert!(
        w.energy.balance_error() < 5e-3,
        "{}",
        w.energy.balance_error()
    );
}

#[test]
fn uniform_expansion_with_free_boundary_gives_zero_force() {
    let r = 1e-3;
    let (pos, rad, bonds) = hex(6, 6, r);
    let mut w = world(
        pos,
        rad,
        &bonds,
        DampingModel::None,
        MaterialParameters::default(),
        no_walls(),
    );
    // Uniform α ΔT: scale radii and positions about the origin by the same factor.
    let f = 1.0 + 6e-6 * 500.0;
    for i in 0..w.particles.len() {
        w.particles.radius[i] *= f;
        w.particles.pos[i] *= f;
    }
    let mut pipe = MechanicsPipeline::new(&w);
    pipe.step(&mut w).unwrap();
    let fmax = w
        .particles
        .force
        .iter()
        .map(|f| f.length())
        .fold(0.0, f64::max);
    assert!(fmax < 1e-6, "max force {fmax} N/m");
    for s in &w.bonds.state {
        assert!(s.fn_.abs() < 1e-6);
    }
}

/// Pull a single bond apart at constant speed and follow its force.
fn pull_bond(n_d_sigma3: Option<f64>) -> Vec<(f64, f64)> {
    let r = 1e-3;
    let mut mat = MaterialParameters::default();
    if let Some(s3) = n_d_sigma3 {
        mat.confinement = ConfinementSource::AppliedMpa(s3);
    }
    let mut w = world(
        vec![Vec2::ZERO, Vec2::new(2.0 * r, 0.0)],
        vec![r, r],
        &[(0, 1)],
        DampingModel::None,
        mat,
        no_walls(),
    );
    w.particles.motion = vec![Motion::Prescribed; 2];
    let v = 1e-3;
    w.particles.vel[1] = Vec2::new(v, 0.0);
    let mut pipe = MechanicsPipeline::new(&w);
    let mut out = Vec::new();
    for _ in 0..200_000 {
        pipe.step(&mut w).unwrap();
        let un = w.particles.pos[1].x - w.particles.pos[0].x - 2.0 * r;
        out.push((un, -w.particles.force[1].x));
        if w.bonds.alive_count() == 0 {
            break;
        }
    }
    out
}

#[test]
fn a_bond_past_its_strength_softens_exponentially() {
    let r = 1e-3;
    let e = 45e9;
    let sc = 11.5e6;
    let area = 2.0 * r; // D = 2r for equal discs, t = 1 m
    let l = 2.0 * r;
    let eu = sc / e;
    let curve = pull_bond(None);
    let peak = curve.iter().map(|c| c.1).fold(0.0, f64::max);
    // Peak force = σ_c A (damage starts exactly at the strength, MODEL §3.1).
    assert!(
        (peak / (sc * area) - 1.0).abs() < 2e-3,
        "peak {peak} vs {}",
        sc * area
    );
    // Post-peak: F = σ_c A exp(−(ε − ε_u)/ε_u) (Eq. 6–7 with γ_d = 1).
    for &(un, f) in curve
        .iter()
        .filter(|c| c.0 / l > 1.5 * eu && c.0 / l < 6.0 * eu)
    {
        let x = (un / l - eu) / eu;
        let expected = sc * area * (-x).exp();
        assert!(
            (f - expected).abs() / (sc * area) < 5e-3,
            "ε/εu = {} f {f} expected {expected}",
            un / l / eu
        );
    }
    // Removed once D > 0.999: at ε ≈ ε_u (1 + ln 1000).
    let (un_last, _) = *curve.last().unwrap();
    let x = (un_last / l - eu) / eu;
    assert!((x - 1000f64.ln()).abs() < 0.05, "broke at x = {x}");
}

#[test]
fn confinement_makes_the_bond_ductile_and_it_still_breaks_on_d() {
    // γ_d = exp(−0.02 × 100) = 0.135: the capacity follows σ_c A (1 − γ_d D) ≥ 0.865 σ_c A
    // (Eq. 7 with D̃ = γ_d D), and the bond is removed when the raw D passes 0.999 (MODEL §3.6),
    // at the same strain as without confinement, ε = ε_u (1 + ln 1000).
    let r = 1e-3;
    let e = 45e9;
    let sc = 11.5e6;
    let area = 2.0 * r;
    let l = 2.0 * r;
    let eu = sc / e;
    let gamma = (-0.02f64 * 100.0).exp();
    let curve = pull_bond(Some(100.0));
    let mut checked = 0;
    for &(un, f) in curve
        .iter()
        .filter(|c| c.0 / l > 1.5 * eu && c.0 / l < 7.5 * eu)
    {
        let x = (un / l - eu) / eu;
        let expected = sc * area * (1.0 - gamma * (1.0 - (-x).exp()));
        assert!(
            (f - expected).abs() / (sc * area) < 5e-3,
            "ε/εu = {} f {f} expected {expected}",
            un / l / eu
        );
        checked += 1;
    }
    assert!(checked > 100, "only {checked} points past the onset");
    let (un_last, f_last) = *curve.last().unwrap();
    let x = (un_last / l - eu) / eu;
    assert!((x - 1000f64.ln()).abs() < 0.05, "broke at x = {x}");
    assert!(f_last == 0.0, "a removed bond carries no force ({f_last})");
    let before = curve[curve.len() - 2].1;
    assert!(
        before > 0.86 * sc * area,
        "the ductile bond held {} of its strength just before the break",
        before / (sc * area)
    );
}

#[test]
fn servo_walls_hold_their_stress() {
    let r = 1e-3;
    let (pos, rad, bonds) = hex(10, 10, r);
    let xmax = pos.iter().map(|p| p.x).fold(f64::MIN, f64::max) + r;
    let ymax = pos.iter().map(|p| p.y).fold(f64::MIN, f64::max) + r;
    let target = 5e6;
    let walls = WallSet::new([-r, -r, xmax, ymax], [WallControl::Servo(target); 4]);
    let mut w = world(
        pos,
        rad,
        &bonds,
        DampingModel::Local { coefficient: 0.7 },
        MaterialParameters::default(),
        walls,
    );
    let mut pipe = MechanicsPipeline::new(&w);
    for _ in 0..30_000 {
        pipe.step(&mut w).unwrap();
    }
    for s in Side::ALL {
        let st = w.walls.stress(s);
        assert!((st - target).abs() < 0.02 * target, "{s:?}: {st}");
    }
}

#[test]
fn a_step_above_the_stable_one_is_refused() {
    let p = ParticleSet::new(vec![Vec2::ZERO], vec![1e-3], 2630.0, 0.0);
    let b = BondSet::new(&[], &[], &p.pos, &p.rot);
    let integ = IntegrationParameters {
        safety_factor: 1.2,
        ..Default::default()
    };
    let e =
        MechanicsWorld::new(p, b, no_walls(), MaterialParameters::default(), integ).unwrap_err();
    assert!(e.to_string().contains("safety_factor"), "{e}");
}

fn lattice_energy_after(dt_factor: f64) -> f64 {
    let r = 1e-3;
    let (pos, rad, bonds) = hex(8, 8, r);
    let mut w = world(
        pos,
        rad,
        &bonds,
        DampingModel::None,
        MaterialParameters::default(),
        no_walls(),
    );
    for i in 0..w.particles.len() {
        w.particles.vel[i] =
            Vec2::new(((i * 31) % 7) as f64 - 3.0, ((i * 17) % 5) as f64 - 2.0) * 1e-3;
    }
    let mut pipe = MechanicsPipeline::new(&w);
    pipe.update_time_step(&mut w);
    // Bypass the safety check deliberately: the test sets dt directly.
    w.dt = w.dt_stable * dt_factor;
    w.integration.dt_update_interval = u64::MAX;
    let mut e = 0.0;
    for _ in 0..5000 {
        if pipe.step(&mut w).is_err() {
            return f64::INFINITY;
        }
        e = w.energy.kinetic + w.energy.strain;
        if !e.is_finite() || e > 1e6 {
            return f64::INFINITY;
        }
    }
    e
}

#[test]
fn the_computed_step_is_stable_and_a_much_larger_one_diverges() {
    let e_ok = lattice_energy_after(1.0);
    assert!(e_ok.is_finite());
    let e_bad = lattice_energy_after(3.0);
    assert!(
        e_bad > 100.0 * e_ok,
        "3× the computed step did not diverge: {e_bad} vs {e_ok}"
    );
}

fn damped_lattice_energy(damping: DampingModel, steps: usize) -> (f64, f64) {
    let r = 1e-3;
    let (pos, rad, bonds) = hex(8, 8, r);
    let mut w = world(
        pos,
        rad,
        &bonds,
        damping,
        MaterialParameters::default(),
        no_walls(),
    );
    for i in 0..w.particles.len() {
        w.particles.vel[i] =
            Vec2::new(((i * 31) % 7) as f64 - 3.0, ((i * 17) % 5) as f64 - 2.0) * 1e-3;
    }
    let mut pipe = MechanicsPipeline::new(&w);
    pipe.step(&mut w).unwrap();
    let e0 = w.energy.kinetic + w.energy.strain;
    for _ in 0..steps {
        pipe.step(&mut w).unwrap();
    }
    (e0, w.energy.kinetic + w.energy.strain)
}

#[test]
fn viscous_and_local_damping_dissipate_without_blowing_up() {
    for d in [
        DampingModel::Viscous { ratio: 1.0 },
        DampingModel::Local { coefficient: 0.7 },
    ] {
        let (e0, e1) = damped_lattice_energy(d, 5000);
        assert!(e1.is_finite() && e1 < 0.05 * e0, "{d:?}: {e0} → {e1}");
    }
}

/// A wall that moves in and out every step against a disc (a servo wall with nothing to hold it
/// dithers so) does work equal to the energy it stores in the wall contact: the wall's work is
/// booked by the trapezoid rule over each move, exact
/// for the linear wall spring. The forward rule (F_n × the next move) lost k Δx² per in-and-out
/// cycle: here 1000 cycles × k (0.1 m/s dt)², over 10 % of the stored energy.
#[test]
fn a_wall_moving_in_and_out_books_the_energy_it_stores() {
    let r = 1e-3;
    // The disc held still (a grip at zero velocity: it does no work), so that all the wall's
    // work goes into the wall contact.
    let mut p = ParticleSet::new(vec![Vec2::ZERO], vec![r], 2630.0, 0.0);
    p.motion[0] = Motion::Prescribed;
    let b = BondSet::new(&[], &[], &p.pos, &p.rot);
    let walls = WallSet::new(
        [-r + 2e-6, -10.0, 10.0, 10.0],
        [
            WallControl::Absent,
            WallControl::Absent,
            WallControl::Fixed,
            WallControl::Absent,
        ],
    );
    let integ = IntegrationParameters {
        damping: DampingModel::None,
        ..Default::default()
    };
    let mut w = MechanicsWorld::new(p, b, walls, MaterialParameters::default(), integ).unwrap();
    let mut pipe = MechanicsPipeline::new(&w);
    for k in 0..2000 {
        let v = if k % 2 == 0 { 0.1 } else { -0.1 };
        w.walls.get_mut(Side::Left).control = WallControl::Velocity(v);
        pipe.step(&mut w).unwrap();
    }
    let e = &w.energy;
    assert!(e.strain > 0.0, "the wall must touch the disc");
    let stored = e.kinetic + e.strain;
    let put_in = e.initial + e.external_work;
    assert!(
        (put_in - stored).abs() <= 1e-9 * stored,
        "work in {put_in:e} J/m against kinetic + stored {stored:e} J/m"
    );
    assert!(e.balance_error() < 1e-9, "{}", e.balance_error());
}

/// A free disc pushed by an external force that is re-set every 5 steps from its position, as
/// the fluid's pressure forces are (here a fluid spring F = −k x, k giving a period of 400
/// steps: a pressure that falls as its domain opens): with each replacement booked by
/// `external_force_replaced` (the trapezoid rule), the external work equals the kinetic
/// energy gained to round-off; booked by the step alone (F_n · (x_n − x_{n−1})) the account
/// drifts by ½ ΔF · Δx at every replacement.
#[test]
fn an_external_force_replaced_between_steps_is_booked_by_the_trapezoid_rule() {
    let run = |book: bool| {
        let mut w = world(
            vec![Vec2::ZERO],
            vec![1e-3],
            &[],
            DampingModel::None,
            MaterialParameters::default(),
            no_walls(),
        );
        w.particles.vel[0] = Vec2::new(1e-3, 0.0);
        let mut pipe = MechanicsPipeline::new(&w);
        pipe.step(&mut w).unwrap();
        let (m, dt) = (w.particles.mass[0], w.dt);
        let omega = 2.0 * std::f64::consts::PI / (400.0 * dt);
        let k = m * omega * omega;
        for n in 1..20_000 {
            if n % 5 == 0 {
                let old = w.particles.external_force.clone();
                w.particles.external_force[0] = -k * w.particles.pos[0];
                if book {
                    w.external_force_replaced(&old);
                }
            }
            pipe.step(&mut w).unwrap();
        }
        let e = &w.energy;
        assert!(e.kinetic > 0.0);
        (e.input() - e.accounted()).abs() / e.kinetic.max(e.input().abs())
    };
    let booked = run(true);
    let unbooked = run(false);
    assert!(booked < 1e-4, "with the trapezoid share: {booked:e}");
    assert!(
        unbooked > 1e3 * booked,
        "without it: {unbooked:e} (the test must be sensitive)"
    );
}
