//! Tests of the packing constructors (MODEL §1).

use hotfrac_core::Vec2;
use hotfrac_packing::{
    from_discs, hex_lattice, install_bonds, random_dense, random_dense_with_report, Packing,
    PackingError, RandomPackingParams,
};

fn small(seed: u64) -> RandomPackingParams {
    RandomPackingParams {
        width: 10e-3,
        height: 12e-3,
        r_min: 0.25e-3,
        seed,
        ..Default::default()
    }
}

fn brute_bonds(pos: &[Vec2], radius: &[f64], tol: f64) -> Vec<(u32, u32)> {
    let mut v = Vec::new();
    for i in 0..pos.len() {
        for j in i + 1..pos.len() {
            let gap = (pos[j] - pos[i]).length() - radius[i] - radius[j];
            if gap < tol * 0.5 * (radius[i] + radius[j]) {
                v.push((i as u32, j as u32));
            }
        }
    }
    v
}

#[test]
fn random_dense_meets_targets() {
    // 120 x 120 minimum radii: large enough that the wall layer does not dominate the porosity.
    let p = RandomPackingParams {
        width: 30e-3,
        height: 30e-3,
        r_min: 0.25e-3,
        seed: 3,
        ..Default::default()
    };
    let (pk, rep) = random_dense_with_report(&p).unwrap();
    pk.assert_well_formed();
    assert_eq!(rep.particles, pk.len());
    assert!(
        (pk.porosity - p.target_porosity).abs() < 0.01,
        "porosity {} vs target {}",
        pk.porosity,
        p.target_porosity
    );
    assert!(
        (rep.wall_stress_pa - p.isotropic_stress_pa).abs() < 0.1 * p.isotropic_stress_pa,
        "wall stress {}",
        rep.wall_stress_pa
    );
    assert!(rep.floaters_remaining <= rep.floaters_initial);
    assert!(rep.floaters_remaining < pk.len() / 10, "{rep:?}");
    assert!(rep.mean_bonds > 3.0 && rep.mean_bonds < 6.0, "{rep:?}");
    // Inside the box: centres inside, overlaps with the walls tiny.
    let [x0, y0, x1, y1] = pk.bounds;
    assert_eq!(pk.bounds, [0.0, 0.0, p.width, p.height]);
    for (x, &r) in pk.pos.iter().zip(&pk.radius) {
        assert!(
            x.x > x0 && x.x < x1 && x.y > y0 && x.y < y1,
            "centre {x} outside"
        );
        let tol = 1e-3 * r;
        assert!(
            x.x - r > x0 - tol && x.x + r < x1 + tol,
            "disc {x} r {r} through a side wall"
        );
        assert!(
            x.y - r > y0 - tol && x.y + r < y1 + tol,
            "disc {x} r {r} through a wall"
        );
        // Radii stay in the drawn range up to the stress scaling and floater growth.
        assert!(r > 0.9 * p.r_min && r < 1.06 * p.radius_ratio * p.r_min);
    }
    // Bonds: exactly the pairs of the gap rule, with their gaps.
    assert_eq!(
        pk.bonds,
        brute_bonds(&pk.pos, &pk.radius, p.bond_gap_tolerance)
    );
    for (&(i, j), &g) in pk.bonds.iter().zip(&pk.bond_gap) {
        let (i, j) = (i as usize, j as usize);
        let gap = (pk.pos[j] - pk.pos[i]).length() - pk.radius[i] - pk.radius[j];
        assert_eq!(g, gap);
        assert!(g < p.bond_gap_tolerance * 0.5 * (pk.radius[i] + pk.radius[j]));
        // Near-touching: overlaps are small at 1 MPa.
        assert!(g > -1e-3 * (pk.radius[i] + pk.radius[j]), "overlap {g}");
    }
}

#[test]
fn random_dense_is_deterministic() {
    let a = random_dense(&small(11)).unwrap();
    let b = random_dense(&small(11)).unwrap();
    assert_eq!(a, b);
    let bits = |p: &Packing| -> Vec<u64> {
        p.pos
            .iter()
            .flat_map(|x| [x.x.to_bits(), x.y.to_bits()])
            .chain(p.radius.iter().map(|r| r.to_bits()))
            .chain(p.bond_gap.iter().map(|g| g.to_bits()))
            .collect()
    };
    assert_eq!(bits(&a), bits(&b));
    let c = random_dense(&small(12)).unwrap();
    assert_ne!(a.pos, c.pos);
    assert_eq!(a.seed, 11);
    // The parry broad phase gives the same packing (identical pair lists).
    let mut q = small(11);
    q.broad_phase = hotfrac_neighbors::BroadPhaseKind::Parry;
    assert_eq!(random_dense(&q).unwrap(), a);
    // Serde round trip.
    let json = serde_json::to_string(&a).unwrap();
    let back: Packing = serde_json::from_str(&json).unwrap();
    assert_eq!(back, a);
}

#[test]
fn random_dense_rejects_bad_params() {
    let cases: Vec<(RandomPackingParams, &str)> = vec![
        (
            RandomPackingParams {
                width: -1.0,
                ..small(1)
            },
            "width",
        ),
        (
            RandomPackingParams {
                height: f64::NAN,
                ..small(1)
            },
            "height",
        ),
        (
            RandomPackingParams {
                r_min: 0.0,
                ..small(1)
            },
            "r_min",
        ),
        (
            RandomPackingParams {
                r_min: 5e-3,
                ..small(1)
            },
            "r_min",
        ),
        (
            RandomPackingParams {
                radius_ratio: 0.5,
                ..small(1)
            },
            "radius_ratio",
        ),
        (
            RandomPackingParams {
                target_porosity: 0.9,
                ..small(1)
            },
            "target_porosity",
        ),
        (
            RandomPackingParams {
                isotropic_stress_pa: 0.0,
                ..small(1)
            },
            "isotropic_stress_pa",
        ),
        (
            RandomPackingParams {
                youngs_modulus_pa: -3.0,
                ..small(1)
            },
            "youngs_modulus_pa",
        ),
        (
            RandomPackingParams {
                density: 0.0,
                ..small(1)
            },
            "density",
        ),
        (
            RandomPackingParams {
                bond_gap_tolerance: -1e-3,
                ..small(1)
            },
            "bond_gap_tolerance",
        ),
    ];
    for (p, field) in cases {
        match random_dense(&p) {
            Err(e @ PackingError::InvalidParam { field: f, .. }) => {
                assert_eq!(f, field);
                let msg = e.to_string();
                assert!(msg.contains(field), "{msg}");
            }
            other => panic!("{field}: expected InvalidParam, got {other:?}"),
        }
    }
}

#[test]
fn hex_lattice_exact_bonds_and_zero_gaps() {
    let r = 0.5e-3;
    let (w, h) = (10.3e-3, 8.1e-3);
    let pk = hex_lattice(w, h, r, 1e-6);
    pk.assert_well_formed();
    // Expected counts from the lattice indices alone.
    let dy = 3f64.sqrt() * r;
    let rows = ((h - 2.0 * r) / dy + 1e-9).floor() as usize + 1;
    let n_even = ((w - 2.0 * r) / (2.0 * r) + 1e-9).floor() as usize + 1;
    let n_odd = ((w - 3.0 * r) / (2.0 * r) + 1e-9).floor() as usize + 1;
    let count = |row: usize| if row.is_multiple_of(2) { n_even } else { n_odd };
    let n: usize = (0..rows).map(count).sum();
    assert_eq!(pk.len(), n);
    let mut bonds = 0;
    for row in 0..rows {
        bonds += count(row) - 1; // along the row
        if row + 1 < rows {
            // Odd-row disc k sits between even-row discs k and k + 1.
            let (odd, even) = (n_odd, n_even);
            bonds += (0..odd)
                .map(|k| usize::from(k < even) + usize::from(k + 1 < even))
                .sum::<usize>();
        }
    }
    assert_eq!(pk.bonds.len(), bonds);
    for &g in &pk.bond_gap {
        assert!(g.abs() < 1e-12 * 2.0 * r, "gap {g}");
    }
    let counts = pk.contact_counts();
    assert_eq!(*counts.iter().max().unwrap(), 6);
    assert!(counts.iter().filter(|&&c| c == 6).count() > n / 2);
    // Every disc inside the box.
    for x in &pk.pos {
        assert!(
            x.x >= r - 1e-15 && x.x <= w - r + 1e-12 && x.y >= r - 1e-15 && x.y <= h - r + 1e-12
        );
    }
    // A tolerance of zero bonds nothing that only touches.
    let none = hex_lattice(w, h, r, 0.0);
    assert!(none.bonds.len() < bonds / 2);
}

#[test]
fn from_discs_validates_and_bonds() {
    let pos = vec![
        Vec2::new(0.0, 0.0),
        Vec2::new(2.0, 0.0),
        Vec2::new(4.5, 0.0),
    ];
    let pk = from_discs(pos.clone(), vec![1.0, 1.0, 1.0], 1e-3, 7).unwrap();
    pk.assert_well_formed();
    assert_eq!(pk.bonds, vec![(0, 1)]);
    assert_eq!(pk.bounds, [-1.0, -1.0, 5.5, 1.0]);
    assert_eq!(pk.seed, 7);
    let e = from_discs(pos.clone(), vec![1.0, -1.0, 1.0], 1e-3, 0).unwrap_err();
    assert!(
        matches!(e, PackingError::InvalidDisc { index: 1, .. }),
        "{e}"
    );
    assert!(e.to_string().contains("radius"), "{e}");
    let e = from_discs(pos.clone(), vec![1.0, 1.0, f64::NAN], 1e-3, 0).unwrap_err();
    assert!(
        matches!(e, PackingError::InvalidDisc { index: 2, .. }),
        "{e}"
    );
    let mut bad = pos.clone();
    bad[0].y = f64::NAN;
    let e = from_discs(bad, vec![1.0; 3], 1e-3, 0).unwrap_err();
    assert!(
        matches!(e, PackingError::InvalidDisc { index: 0, .. }),
        "{e}"
    );
    assert!(e.to_string().contains("not finite"), "{e}");
    let e = from_discs(pos.clone(), vec![1.0; 2], 1e-3, 0).unwrap_err();
    assert!(matches!(e, PackingError::InvalidDisc { .. }), "{e}");
    let e = from_discs(pos, vec![1.0; 3], f64::NAN, 0).unwrap_err();
    assert!(
        matches!(
            e,
            PackingError::InvalidParam {
                field: "bond_gap_tolerance",
                ..
            }
        ),
        "{e}"
    );
    let empty = from_discs(vec![], vec![], 1e-3, 0).unwrap();
    empty.assert_well_formed();
}

#[test]
fn cut_disc_removes_exactly_the_centres_inside() {
    let mut pk = hex_lattice(10e-3, 10e-3, 0.25e-3, 1e-6);
    let before = pk.clone();
    let (c, rad) = (Vec2::new(5e-3, 5e-3), 1.6e-3);
    pk.cut_disc(c, rad);
    pk.assert_well_formed();
    let kept: Vec<usize> = (0..before.len())
        .filter(|&i| (before.pos[i] - c).length() >= rad)
        .collect();
    assert!(kept.len() < before.len() && !kept.is_empty());
    assert_eq!(pk.len(), kept.len());
    for (k, &i) in kept.iter().enumerate() {
        assert_eq!(pk.pos[k], before.pos[i]);
        assert_eq!(pk.radius[k], before.radius[i]);
    }
    // Bonds are exactly the old bonds between kept particles, remapped.
    let mut expect = Vec::new();
    for (b, &(i, j)) in before.bonds.iter().enumerate() {
        if let (Ok(ni), Ok(nj)) = (
            kept.binary_search(&(i as usize)),
            kept.binary_search(&(j as usize)),
        ) {
            expect.push(((ni as u32, nj as u32), before.bond_gap[b]));
        }
    }
    let got: Vec<_> = pk
        .bonds
        .iter()
        .copied()
        .zip(pk.bond_gap.iter().copied())
        .collect();
    assert_eq!(got, expect);
    // Same as re-installing the bonds on the cut assembly.
    assert_eq!(install_bonds(&pk.pos, &pk.radius, 1e-6).0, pk.bonds);
}

#[test]
fn install_bonds_matches_brute_force() {
    let pk = random_dense(&small(5)).unwrap();
    for tol in [0.0, 1e-3, 0.05, 0.3] {
        let (b, g) = install_bonds(&pk.pos, &pk.radius, tol);
        assert_eq!(b, brute_bonds(&pk.pos, &pk.radius, tol), "tol {tol}");
        assert_eq!(b.len(), g.len());
    }
}
