//! The Eq. 30 conductivity measurement on lattices with a known answer.

mod common;

use common::granite_capacity;
use hotfrac_core::{Real, Vec2, THICKNESS};
use hotfrac_heat::*;

struct Lattice {
    state: HeatState,
    links: ConductionLinks,
    layer_of: Vec<Option<u32>>,
    centre: Vec<Real>,
    width: Real,
}

/// Square grid nx × ny of equal bonded discs (spacing h = 2r) linked to right and up
/// neighbours, or a hexagonal (triangular) lattice with rows offset by h/2 and spaced h√3/2,
/// each disc linked to its right and two upper neighbours. Bottom row Fixed at 100 °C, top row
/// at 25 °C; layers are the rows.
fn lattice(nx: usize, ny: usize, hex: bool, k_t: Real) -> Lattice {
    let r = 1e-3;
    let h = 2.0 * r;
    let dy = if hex {
        h * (3.0 as Real).sqrt() / 2.0
    } else {
        h
    };
    let mut pos = Vec::new();
    let mut layer_of = Vec::new();
    for y in 0..ny {
        for x in 0..nx {
            let off = if hex && y % 2 == 1 { 0.5 * h } else { 0.0 };
            pos.push(Vec2::new(x as Real * h + off, y as Real * dy));
            layer_of.push(Some(y as u32));
        }
    }
    let n = pos.len();
    let mut state = HeatState::new(vec![25.0; n], vec![granite_capacity(r); n]);
    for x in 0..nx {
        state.set_boundary(x, Boundary::Fixed(100.0));
        state.set_boundary((ny - 1) * nx + x, Boundary::Fixed(25.0));
    }
    state.apply_boundaries();
    let id = |x: usize, y: usize| (y * nx + x) as u32;
    let mut links = ConductionLinks::new();
    let mut link = |a: u32, b: u32| {
        let d = pos[a as usize].distance(pos[b as usize]);
        links.push(a, b, conductance(k_t, r, r, d, true));
    };
    for y in 0..ny {
        for x in 0..nx {
            if x + 1 < nx {
                link(id(x, y), id(x + 1, y));
            }
            if y + 1 < ny {
                if !hex {
                    link(id(x, y), id(x, y + 1));
                } else if y % 2 == 0 {
                    // Even row at x h: upper neighbours at (x − ½) h and (x + ½) h.
                    if x > 0 {
                        link(id(x, y), id(x - 1, y + 1));
                    }
                    link(id(x, y), id(x, y + 1));
                } else {
                    // Odd row at (x + ½) h: upper neighbours at x h and (x + 1) h.
                    link(id(x, y), id(x, y + 1));
                    if x + 1 < nx {
                        link(id(x, y), id(x + 1, y + 1));
                    }
                }
            }
        }
    }
    links.sort();
    Lattice {
        state,
        links,
        layer_of,
        centre: (0..ny).map(|y| y as Real * dy).collect(),
        width: nx as Real * h,
    }
}

fn steady(l: &mut Lattice) {
    let mut solver = HeatSolver::new();
    let mut acc = HeatAccount::new(&l.state);
    let p = ThermalParameters::default();
    // Many diffusion times L²/κ (κ = G h²/C ≈ 1.6e-6 m²/s, L ≈ 24 mm: ≈ 400 s).
    solver
        .advance(&mut l.state, &l.links, 8000.0, &p, &mut acc)
        .unwrap();
    assert!(acc.balance_error() < 1e-12);
}

/// Square grid: each column of up-links carries G ΔT_row, so k = G/t = k_t exactly for the
/// bonded Eq. 24 conductance G = k_t (2r t)/(2r). The measurement recovers k_t at steady state.
#[test]
fn square_grid_recovers_k_t() {
    let k_t = 3.0;
    let mut l = lattice(10, 12, false, k_t);
    steady(&mut l);
    let res = layer_conductivity(
        &l.state.temperature,
        &l.links,
        &l.layer_of,
        &l.centre,
        l.width,
    );
    assert_eq!(res.len(), 11);
    let mut worst: Real = 0.0;
    for e in &res {
        let k = e.conductivity.unwrap();
        worst = worst.max((k / k_t - 1.0).abs());
        assert!(e.heat_flow_w > 0.0 && e.delta_t < 0.0);
    }
    eprintln!(
        "square grid: max |k/k_t − 1| = {worst:e} over {} layer pairs",
        res.len()
    );
    assert!(worst < 0.01);
    // Flow is uniform: 10 columns × G × 75 °C / 11 row gaps.
    let q = 10.0 * k_t * THICKNESS * 75.0 / 11.0;
    assert!((res[5].heat_flow_w / q - 1.0).abs() < 1e-6);
}

/// Hexagonal lattice: a triangular conductance network has sheet conductance √3 G, so the
/// Eq. 24 bonded links give k = √3 k_t (less the edge columns: (2nx − 1)/(2nx) of the links),
/// with links crossing the layers diagonally.
#[test]
fn hex_lattice_gives_sqrt3_k_t() {
    let (k_t, nx) = (3.0, 40);
    let mut l = lattice(nx, 10, true, k_t);
    steady(&mut l);
    let res = layer_conductivity(
        &l.state.temperature,
        &l.links,
        &l.layer_of,
        &l.centre,
        l.width,
    );
    let expect = (3.0 as Real).sqrt() * k_t * (2 * nx - 1) as Real / (2 * nx) as Real;
    let mut worst: Real = 0.0;
    for e in &res {
        worst = worst.max((e.conductivity.unwrap() / expect - 1.0).abs());
    }
    eprintln!(
        "hex lattice: k = {:.4} W/(m K) for k_t = {k_t} (√3 k_t = {:.4}), max rel dev from expected {worst:e}",
        res[4].conductivity.unwrap(),
        (3.0 as Real).sqrt() * k_t
    );
    assert!(worst < 0.01);
}

/// Uniform temperature: no ΔT, no conductivity; empty or single layer sets give nothing.
#[test]
fn no_gradient_no_conductivity() {
    let l = lattice(4, 3, false, 3.0);
    let flat = vec![50.0; l.state.len()];
    let res = layer_conductivity(&flat, &l.links, &l.layer_of, &l.centre, l.width);
    assert_eq!(res.len(), 2);
    assert!(res
        .iter()
        .all(|e| e.conductivity.is_none() && e.heat_flow_w == 0.0));
    assert!(layer_conductivity(&flat, &l.links, &l.layer_of, &l.centre[..1], l.width).is_empty());
}
