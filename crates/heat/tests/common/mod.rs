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

/// The prescribed particles of the balance tests on a 40 × 30 `random_network`: particle 0
/// Fixed at 500 °C, 17 heated by a ramp 25 → 400 °C from t = 5 s, 900 cooled 300 → 0 °C; the
/// ramp rates are `heat_rate` and −`cool_rate`, °C/s.
pub fn prescribe_balance_boundaries(s: &mut HeatState, heat_rate: Real, cool_rate: Real) {
    s.set_boundary(0, Boundary::Fixed(500.0));
    s.set_boundary(
        17,
        Boundary::Ramp {
            from: 25.0,
            to: 400.0,
            rate_c_per_s: heat_rate,
            start_s: 5.0,
        },
    );
    s.set_boundary(
        900,
        Boundary::Ramp {
            from: 300.0,
            to: 0.0,
            rate_c_per_s: -cool_rate,
            start_s: 0.0,
        },
    );
}

/// The network of the thread-count tests: 150 × 140 particles (several chunks), particle 0
/// Fixed at 400 °C, the last one on a ramp 25 → 600 °C at `rate` °C/s.
pub fn thread_test_network(rate: Real) -> (HeatState, ConductionLinks) {
    let (_, mut s, links) = random_network(150, 140, granite_capacity(1e-3), 3.0, 3);
    s.set_boundary(0, Boundary::Fixed(400.0));
    s.set_boundary(
        20_999,
        Boundary::Ramp {
            from: 25.0,
            to: 600.0,
            rate_c_per_s: rate,
            start_s: 0.0,
        },
    );
    assert!(s.len() > 16 * CHUNK && links.len() > 40 * CHUNK);
    (s, links)
}

/// The erfc chain: 400 equal bonded discs of r = 1 mm at spacing h = 2r. Returns (r, h, n, C,
/// G, κ = G h²/C), the discrete diffusivity of the chain.
pub fn erfc_chain_constants(params: &ThermalParameters) -> (Real, Real, usize, Real, Real, Real) {
    let r = 1e-3;
    let h = 2.0 * r;
    let n = 400;
    let c = granite_capacity(r);
    let g = params.conductance(r, r, h, true);
    (r, h, n, c, g, g * h * h / c)
}
