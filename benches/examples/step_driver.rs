//! A small driver for profiling and checking the mechanical step on the bench specimen.
//!
//! `cargo run --release -p hotfrac-benches --example step_driver -- [STEPS] [THREADS] [KICK] [SPEC]`
//! builds the world of `benches/benches/kernel.rs` (SPEC = `granite`, the 11.5k reference
//! packing, cached as JSON in the system temp directory because packing takes ≈ 15 s; or
//! `hexN` for an N-disc jittered lattice), multiplies the velocities by KICK (1 = the bench's
//! loading; ≈ 30 damages and breaks bonds), runs STEPS steps on a pool of THREADS threads and
//! prints a hash of the whole state (positions, velocities, forces, stresses, bond and contact
//! states, cracks, energies). Equal hashes mean bit-identical results; with
//! `HOTFRAC_STATE_HASH=1` the energies are left out of the hash. Under
//! `valgrind --tool=callgrind --toggle-collect=*run_steps*` only the steps are counted.

use hotfrac_benches::{granite_specimen, jittered_hex_specimen, loaded_world, pool};
use hotfrac_mechanics::{MechanicsPipeline, MechanicsWorld};
use hotfrac_packing::Packing;

struct Hasher(u64);

impl Hasher {
    fn f(&mut self, x: f64) {
        self.u(x.to_bits());
    }
    fn u(&mut self, x: u64) {
        for b in x.to_le_bytes() {
            self.0 ^= b as u64;
            self.0 = self.0.wrapping_mul(0x100_0000_01b3);
        }
    }
}

fn state_hash(w: &MechanicsWorld) -> u64 {
    let mut h = Hasher(0xcbf2_9ce4_8422_2325);
    let p = &w.particles;
    for i in 0..p.len() {
        for x in [
            p.pos[i].x,
            p.pos[i].y,
            p.vel[i].x,
            p.vel[i].y,
            p.rot[i],
            p.ang_vel[i],
            p.force[i].x,
            p.force[i].y,
            p.torque[i],
            p.stress[i][0],
            p.stress[i][1],
            p.stress[i][2],
        ] {
            h.f(x);
        }
    }
    for (k, s) in w.bonds.state.iter().enumerate() {
        let (g, q) = (w.bonds.gap0[k], &w.bonds.plastic[k]);
        for x in [
            g, s.us, s.theta, q.un_p, q.us_p, q.theta_p, s.fn_, s.fs, s.m, s.un_prev, s.energy,
            s.damage,
        ] {
            h.f(x);
        }
        h.u(s.alive as u64 | (s.normal_dominated as u64) << 1 | (s.recorded as u64) << 2);
    }
    for s in &w.contacts.state {
        for x in [s.fs, s.fn_, s.overlap, s.energy, s.gap] {
            h.f(x);
        }
    }
    for c in &w.cracks {
        h.f(c.time);
        h.u((c.i as u64) << 32 | c.j as u64);
    }
    // HOTFRAC_STATE_HASH=1: the state alone, without the energy account (whose sums may be
    // grouped differently by a change that leaves the state bit-identical).
    if std::env::var_os("HOTFRAC_STATE_HASH").is_some() {
        return h.0;
    }
    let e = &w.energy;
    for x in [
        e.external_work,
        e.initial,
        e.kinetic,
        e.strain,
        e.damping,
        e.friction,
        e.bond_fracture,
    ] {
        h.f(x);
    }
    for wall in &w.walls.walls {
        h.f(wall.force);
        h.f(wall.stiffness);
    }
    h.f(w.time);
    h.f(w.dt);
    h.0
}

fn granite_cached() -> Packing {
    let path = std::env::temp_dir().join("hotfrac_granite_specimen.json");
    if let Ok(s) = std::fs::read_to_string(&path) {
        if let Ok(p) = serde_json::from_str(&s) {
            return p;
        }
    }
    let p = granite_specimen();
    std::fs::write(&path, serde_json::to_string(&p).expect("serialisable")).expect("writable");
    p
}

#[inline(never)]
fn run_steps(w: &mut MechanicsWorld, pipe: &mut MechanicsPipeline, steps: usize) {
    for _ in 0..steps {
        pipe.step(w).expect("a stable step");
    }
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let steps: usize = args.get(1).map_or(200, |s| s.parse().expect("STEPS"));
    let threads: usize = args.get(2).map_or(1, |s| s.parse().expect("THREADS"));
    let kick: f64 = args.get(3).map_or(1.0, |s| s.parse().expect("KICK"));
    let spec = args.get(4).map_or("granite", |s| s.as_str());
    let packing = if let Some(n) = spec.strip_prefix("hex") {
        jittered_hex_specimen(n.parse().expect("hexN"))
    } else {
        granite_cached()
    };
    let (mut w, _) = loaded_world(&packing, 50);
    for v in &mut w.particles.vel {
        *v *= kick;
    }
    for a in &mut w.particles.ang_vel {
        *a *= kick;
    }
    let mut pipe = MechanicsPipeline::new(&w);
    let t0 = std::time::Instant::now();
    pool(threads).install(|| run_steps(&mut w, &mut pipe, steps));
    let secs = t0.elapsed().as_secs_f64();
    // HOTFRAC_ROUNDS=R: time R more rounds of 100 steps on a copy (the hash is not affected)
    // and print the fastest round, which is robust against other processes.
    if let Some(rounds) = std::env::var("HOTFRAC_ROUNDS")
        .ok()
        .and_then(|r| r.parse::<usize>().ok())
    {
        let (mut w2, mut p2) = (w.clone(), MechanicsPipeline::new(&w));
        let pl = pool(threads);
        pl.install(|| run_steps(&mut w2, &mut p2, 10));
        let mut best = (f64::INFINITY, 0.0, 0.0);
        for _ in 0..rounds {
            let c0 = p2.counters.clone();
            let t = std::time::Instant::now();
            pl.install(|| run_steps(&mut w2, &mut p2, 100));
            let dt = t.elapsed().as_secs_f64() / 100.0;
            if dt < best.0 {
                best = (
                    dt,
                    (p2.counters.pair_seconds - c0.pair_seconds) / 100.0,
                    (p2.counters.particle_seconds - c0.particle_seconds) / 100.0,
                );
            }
        }
        println!(
            "best of {rounds} rounds: {:.3} ms/step (sweep {:.0} µs, deferred particles {:.0} µs)",
            1e3 * best.0,
            1e6 * best.1,
            1e6 * best.2
        );
    }
    let c = &pipe.counters;
    let per = |s: f64| 1e6 * s / steps as f64;
    println!(
        "{spec}: {} particles, {} bonds ({} alive), {} contacts, {} cracks, {steps} steps on {threads} threads: {:.3} ms/step (sweep {:.0} µs, deferred particles {:.0} µs, neighbours {:.0} µs); hash {:016x}",
        w.particles.len(),
        w.bonds.len(),
        w.bonds.alive_count(),
        w.contacts.len(),
        w.cracks.len(),
        1e3 * secs / steps as f64,
        per(c.pair_seconds),
        per(c.particle_seconds),
        per(c.neighbor_seconds),
        state_hash(&w)
    );
}
