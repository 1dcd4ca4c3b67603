//! Shared builders of the integration tests.
#![allow(dead_code)]

use hotfrac_core::rng::Stream;
use hotfrac_core::{Real, Vec2};
use hotfrac_heat::*;

/// A jittered square lattice of nx × ny particles with links to the right, up and up-right
/// neighbours (random conductances 0.5–1.5 × g), random capacities (0.5–2 × c) and random
/// temperatures 20–300 °C. Links are pushed in sorted (i, j) order.
pub fn random_network(
    nx: usize,
    ny: usize,
    c: Real,
    g: Real,
    seed: u64,
) -> (Vec<Vec2>, HeatState, ConductionLinks) {
    let mut rng = Stream::new(seed, "heat-test-network");
    let n = nx * ny;
    let mut pos = Vec::with_capacity(n);
    let mut temp = Vec::with_capacity(n);
    let mut cap = Vec::with_capacity(n);
    for y in 0..ny {
        for x in 0..nx {
            pos.push(Vec2::new(
                x as Real + rng.uniform(-0.2, 0.2),
                y as Real + rng.uniform(-0.2, 0.2),
            ));
            temp.push(rng.uniform(20.0, 300.0));
            cap.push(c * rng.uniform(0.5, 2.0));
        }
    }
    let mut links = ConductionLinks::with_capacity(3 * n);
    let id = |x: usize, y: usize| (y * nx + x) as u32;
    for y in 0..ny {
        for x in 0..nx {
            // Neighbours in increasing index order: right, up, up-right.
            let mut nb = Vec::new();
            if x + 1 < nx {
                nb.push(id(x + 1, y));
            }
            if y + 1 < ny {
                nb.push(id(x, y + 1));
                if x + 1 < nx {
                    nb.push(id(x + 1, y + 1));
                }
            }
            for j in nb {
                // Drop about a tenth of the links to make the graph irregular.
                if rng.next_f64() < 0.9 {
                    links.push(id(x, y), j, g * rng.uniform(0.5, 1.5));
                }
            }
        }
    }
    (pos, HeatState::new(temp, cap), links)
}

/// Heat capacity of a granite disc of radius r (ρ = 2630 kg/m³, c = 920 J/(kg K)), J/K per m.
pub fn granite_capacity(r: Real) -> Real {
    ThermalParameters::default().capacity(2630.0 * std::f64::consts::PI * r * r)
}
