//! The mechanics pipeline caches values derived from the particles and walls between steps
//! (per-bond constants from radii and strength factors, the list of particles near walls).
//! A thermal coupler changes radii, stiffness and strength factors between steps, and scenes
//! move walls: a stale cache would be a silent physics bug. Each test changes something
//! between steps and checks that the pipeline that has been stepping all along gives a state
//! bit-identical to a fresh pipeline built on a copy of the world at that moment (a fresh
//! pipeline has no caches), and the same energy account to round-off.

use hotfrac_core::Vec2;
use hotfrac_coupler::world_from_packing;
use hotfrac_mechanics::{
    IntegrationParameters, MaterialParameters, MechanicsPipeline, MechanicsWorld, WallControl,
};
use hotfrac_packing::hex_lattice;

/// A small bonded hexagonal specimen between four fixed walls, with a random-looking velocity
/// field, after `warmup` steps.
fn world(warmup: usize) -> (MechanicsWorld, MechanicsPipeline) {
    let p = hex_lattice(10e-3, 20e-3, 0.5e-3, 0.05);
    let mut w = world_from_packing(
        &p,
        &MaterialParameters::default(),
        &IntegrationParameters::default(),
        [WallControl::Fixed; 4],
    )
    .expect("a valid world");
    for i in 0..w.particles.len() {
        let a = (i as f64 * 0.618_033_988_7).fract() - 0.5;
        let b = (i as f64 * 0.414_213_562_4).fract() - 0.5;
        w.particles.vel[i] = Vec2::new(0.2 * a, 0.2 * b);
        w.particles.ang_vel[i] = 0.2 * (a - b) / w.particles.radius[i];
    }
    let mut pipe = MechanicsPipeline::new(&w);
    for _ in 0..warmup {
        pipe.step(&mut w).expect("a stable step");
    }
    (w, pipe)
}

fn assert_same(a: &MechanicsWorld, b: &MechanicsWorld) {
    let (pa, pb) = (&a.particles, &b.particles);
    for i in 0..pa.len() {
        assert_eq!(
            pa.pos[i].to_array().map(f64::to_bits),
            pb.pos[i].to_array().map(f64::to_bits),
            "position {i}"
        );
        assert_eq!(
            pa.vel[i].to_array().map(f64::to_bits),
            pb.vel[i].to_array().map(f64::to_bits),
            "velocity {i}"
        );
        assert_eq!(
            pa.ang_vel[i].to_bits(),
            pb.ang_vel[i].to_bits(),
            "angular velocity {i}"
        );
        assert_eq!(
            pa.stress[i].map(f64::to_bits),
            pb.stress[i].map(f64::to_bits),
            "stress {i}"
        );
    }
    assert_eq!(a.bonds.state, b.bonds.state, "bond states");
    assert_eq!(
        a.bonds.plastic, b.bonds.plastic,
        "bond plastic displacements"
    );
    assert_eq!(a.bonds.gap0, b.bonds.gap0, "bond creation gaps");
    assert_eq!(a.contacts.state, b.contacts.state, "contact states");
    // The energy account's sums are grouped by the order in which the contacts run (touching
    // first, re-ordered at list rebuilds and every 256 steps), which a fresh pipeline sets up
    // anew: equal to round-off, while the state above is bit-identical.
    let (ea, eb) = (&a.energy, &b.energy);
    for (name, x, y) in [
        ("external work", ea.external_work, eb.external_work),
        ("initial", ea.initial, eb.initial),
        ("kinetic", ea.kinetic, eb.kinetic),
        ("strain", ea.strain, eb.strain),
        ("damping", ea.damping, eb.damping),
        ("friction", ea.friction, eb.friction),
        ("bond fracture", ea.bond_fracture, eb.bond_fracture),
    ] {
        let scale = ea.strain.abs().max(ea.damping.abs()).max(1e-300);
        assert!(
            (x - y).abs() <= 1e-12 * scale,
            "energy account, {name}: {x} vs {y}"
        );
    }
    for k in 0..4 {
        assert_eq!(a.walls.walls[k], b.walls.walls[k], "wall {k}");
    }
}

/// Step the cached pipeline and a fresh one on a copy `steps` times after `change`.
fn check_after(change: impl Fn(&mut MechanicsWorld), steps: usize) {
    let (mut w, mut pipe) = world(30);
    change(&mut w);
    let mut w2 = w.clone();
    let mut fresh = MechanicsPipeline::new(&w2);
    for _ in 0..steps {
        pipe.step(&mut w).expect("a stable step");
        fresh.step(&mut w2).expect("a stable step");
    }
    assert_same(&w, &w2);
}

#[test]
fn changed_radii_refresh_the_cached_bond_constants() {
    // Thermal expansion of a few discs, as the coupler applies it (no neighbour invalidation).
    check_after(
        |w| {
            for i in (0..w.particles.len()).step_by(7) {
                w.particles.radius[i] *= 1.0 + 2e-4;
            }
        },
        20,
    );
}

#[test]
fn changed_strength_and_stiffness_factors_refresh_the_cached_bond_constants() {
    check_after(
        |w| {
            for i in (0..w.particles.len()).step_by(2) {
                w.particles.strength_factor[i] = 0.01;
                w.particles.stiffness_factor[i] = 0.9;
            }
        },
        20,
    );
}

#[test]
fn changed_material_refreshes_the_cached_bond_constants() {
    check_after(
        |w| {
            w.material.youngs_modulus_pa *= 0.9;
            w.material.bond_tensile_strength_pa *= 0.5;
        },
        20,
    );
}

#[test]
fn moved_and_added_walls_refresh_the_wall_list() {
    check_after(
        |w| {
            // The top wall jumps into the specimen past the first two rows of discs (far beyond the
            // skin); the left one is removed.
            let top = &mut w.walls.walls[1];
            top.position -= 1.2e-3;
            w.walls.walls[2].control = WallControl::Absent;
        },
        20,
    );
    check_after(
        |w| {
            // A wall moving steadily inwards crosses many rebuild thresholds of the list.
            w.walls.walls[0].control = WallControl::Velocity(50.0);
        },
        200,
    );
}
