//! Domain detection: invariants, incremental updates against full re-detection, degenerate
//! graphs.

mod common;
use common::Scene;
use hotfrac_core::Vec2;
use hotfrac_hydraulics::*;

fn params() -> HydraulicParameters {
    HydraulicParameters::default()
}

/// A hex lattice of touching equal discs: every domain is a triangle of area √3 r².
#[test]
fn hex_lattice_domains_are_triangles() {
    let r = 1e-3;
    let s = Scene::hex(0.02, 0.02, r);
    let d = DomainSet::detect(&s.input(), &params()).unwrap();
    d.assert_well_formed(&s.pos);
    let tri = 3f64.sqrt() * r * r;
    let mut count = 0;
    for f in 0..d.slots() as u32 {
        if d.is_domain(f) {
            assert_eq!(d.cycle(f).len(), 3);
            assert!((d.area(f) - tri).abs() < 1e-9 * tri);
            count += 1;
        }
    }
    // V − E + F = 2 for one component: F = E − V + 2, domains = F − 1.
    assert_eq!(count, d.edge_count() - s.pos.len() + 1);
    assert_eq!(d.dropped_crossings(), 0);
}

/// Breaking bonds one update at a time and all at once both give the faces of a full
/// re-detection; merged domains add their areas.
#[test]
fn incremental_update_equals_full_detection() {
    let r = 1e-3;
    let mut s = Scene::hex(0.03, 0.03, r);
    let p = params();
    let mut inc = DomainSet::detect(&s.input(), &p).unwrap();
    // A deterministic scatter of pairs opened beyond the cut-off, in three batches.
    let m = s.i.len();
    for batch in 0..3 {
        let mut changed = Vec::new();
        for k in (batch * 7..m).step_by(23) {
            s.open(k, 1e-4);
            changed.push((s.i[k], s.j[k]));
        }
        let ch = inc.update(&s.input(), &p, &changed).unwrap();
        assert!(!ch.full);
        inc.assert_well_formed(&s.pos);
        let full = DomainSet::detect(&s.input(), &p).unwrap();
        assert_eq!(
            inc.canonical_faces(),
            full.canonical_faces(),
            "batch {batch}"
        );
    }
    // Close some of them again (contacts made): faces split back.
    let mut changed = Vec::new();
    for k in (0..m).step_by(46) {
        s.kind[k] = PairKind::Contact;
        changed.push((s.i[k], s.j[k]));
    }
    inc.update(&s.input(), &p, &changed).unwrap();
    inc.assert_well_formed(&s.pos);
    let full = DomainSet::detect(&s.input(), &p).unwrap();
    assert_eq!(inc.canonical_faces(), full.canonical_faces());
    // The scan finds nothing left to change.
    let mut left = Vec::new();
    inc.changed_pairs(&s.input(), &p, &mut left);
    assert!(left.is_empty());
}

/// An open pair stays an edge below the cut-off gap and leaves the graph above it.
#[test]
fn cutoff_gap_decides_open_edges() {
    let r = 1e-3;
    let mut s = Scene::hex(0.01, 0.01, r);
    let p = params();
    let mut d = DomainSet::detect(&s.input(), &p).unwrap();
    let n0 = d.domain_count();
    let k = s.i.len() / 2;
    s.open(k, 0.5 * p.cutoff_gap());
    let mut ch = Vec::new();
    d.changed_pairs(&s.input(), &p, &mut ch);
    assert!(ch.is_empty());
    s.gap[k] = 2.0 * p.cutoff_gap();
    d.changed_pairs(&s.input(), &p, &mut ch);
    assert_eq!(ch, vec![(s.i[k], s.j[k])]);
    d.update(&s.input(), &p, &ch).unwrap();
    d.assert_well_formed(&s.pos);
    // An interior edge: two triangles become one rhombus.
    assert_eq!(d.domain_count(), n0 - 1);
}

/// The cut-off gap scales as μ^(1/3) (MODEL §5, `cutoff_viscosity_pa_s`): one cubic-law
/// conductance w³/(12μ) (Eq. 16) at the cut-off for every fluid. A pair open by 50 µm leaves
/// the graph of a 0.1 mPa·s fluid (cut-off 10 µm) but stays an edge of a 100 mPa·s one
/// (cut-off 100 µm) until it passes 100 µm; with `None` both fluids share 10 µm.
#[test]
fn the_cutoff_gap_is_one_conductance_for_every_fluid() {
    let water = params();
    let viscous = HydraulicParameters {
        viscosity_pa_s: 0.1,
        ..water
    };
    assert!((water.cutoff_gap() - 1e-5).abs() < 1e-18);
    assert!((viscous.cutoff_gap() - 1e-4).abs() < 1e-15);
    let c = |p: &HydraulicParameters| p.cutoff_gap().powi(3) / (12.0 * p.viscosity_pa_s);
    assert!((c(&viscous) / c(&water) - 1.0).abs() < 1e-12);
    let fixed = HydraulicParameters {
        cutoff_viscosity_pa_s: None,
        ..viscous
    };
    assert_eq!(fixed.cutoff_gap(), water.cutoff_gap_m);

    // An interior pair of the lattice, open by 50 µm, then by 150 µm.
    let mut s = Scene::hex(0.01, 0.01, 1e-3);
    let n0 = DomainSet::detect(&s.input(), &water)
        .unwrap()
        .domain_count();
    let k = s.i.len() / 2;
    s.open(k, 5e-5);
    for (p, edge) in [(&water, false), (&viscous, true), (&fixed, false)] {
        let d = DomainSet::detect(&s.input(), p).unwrap();
        let expected = if edge { n0 } else { n0 - 1 };
        assert_eq!(d.domain_count(), expected, "μ {} Pa s", p.viscosity_pa_s);
    }
    s.gap[k] = 1.5e-4;
    let d = DomainSet::detect(&s.input(), &viscous).unwrap();
    assert_eq!(d.domain_count(), n0 - 1);
}

/// Item 6: a crack through a thousand domains in one update (a long row of bonds breaking at
/// once) merges them into one domain whose area is their sum.
#[test]
fn thousand_domains_merge_at_once() {
    let r = 1e-3;
    // 1002 discs per row: the bonds between rows 10 and 11 (away from the side walls) border
    // ≈ 1990 triangles; breaking them all makes one strip domain.
    let mut s = Scene::hex(2.0 * r * 1002.0, 0.04, r);
    let p = params();
    let mut d = DomainSet::detect(&s.input(), &p).unwrap();
    let n0 = d.domain_count();
    let y0 = s.pos[0].y;
    let dy = 3f64.sqrt() * r;
    let row = |y: f64| ((y - y0) / dy).round() as i64;
    let mut changed = Vec::new();
    for k in 0..s.i.len() {
        let (a, b) = (s.i[k] as usize, s.j[k] as usize);
        let (ra, rb) = (row(s.pos[a].y), row(s.pos[b].y));
        let x = s.pos[a].x.min(s.pos[b].x);
        let interior = x > 5.0 * r && x < 2.0 * r * 1002.0 - 8.0 * r;
        if (ra.min(rb), ra.max(rb)) == (10, 11) && interior {
            s.open(k, 1e-3);
            changed.push((s.i[k], s.j[k]));
        }
    }
    let areas_before: f64 = (0..d.slots() as u32)
        .filter(|&f| d.is_domain(f))
        .map(|f| d.area(f))
        .sum();
    let ch = d.update(&s.input(), &p, &changed).unwrap();
    d.assert_well_formed(&s.pos);
    assert!(!ch.full);
    let merged = n0 - d.domain_count();
    assert!(merged >= 1000, "{merged} domains merged");
    let big: Vec<u32> = (0..d.slots() as u32)
        .filter(|&f| d.is_domain(f) && d.cycle(f).len() > 3)
        .collect();
    assert_eq!(big.len(), 1, "one strip domain");
    let tri = 3f64.sqrt() * r * r;
    assert!((d.area(big[0]) - (merged + 1) as f64 * tri).abs() < 1e-9 * d.area(big[0]));
    let areas_after: f64 = (0..d.slots() as u32)
        .filter(|&f| d.is_domain(f))
        .map(|f| d.area(f))
        .sum();
    // One strip domain now; the total area is kept.
    assert!((areas_after - areas_before).abs() < 1e-9 * areas_before);
    let full = DomainSet::detect(&s.input(), &p).unwrap();
    assert_eq!(d.canonical_faces(), full.canonical_faces());
}

/// Dangling edges, isolated particles and crossing edges are handled deterministically.
#[test]
fn degenerate_graphs() {
    let r = 1.0;
    // A unit square 0-1-2-3 with both diagonals (crossing: equal length, the larger (i, j)
    // (1, 3) is dropped), a dangling particle 4 off corner 2, an isolated particle 5.
    let mut s = Scene {
        pos: vec![
            Vec2::new(0.0, 0.0),
            Vec2::new(2.0, 0.0),
            Vec2::new(2.0, 2.0),
            Vec2::new(0.0, 2.0),
            Vec2::new(3.0, 3.0),
            Vec2::new(9.0, 9.0),
        ],
        radius: vec![r; 6],
        ..Scene::default()
    };
    s.set_pairs(vec![
        (0, 1, PairKind::Contact),
        (1, 2, PairKind::Contact),
        (2, 3, PairKind::Contact),
        (0, 3, PairKind::Contact),
        (0, 2, PairKind::Contact),
        (1, 3, PairKind::Contact),
        (2, 4, PairKind::Contact),
    ]);
    let d = DomainSet::detect(&s.input(), &params()).unwrap();
    d.assert_well_formed(&s.pos);
    assert_eq!(d.dropped_crossings(), 1);
    assert!(d.face_of(1, 3).is_none() && d.face_of(0, 2).is_some());
    assert_eq!(d.domain_count(), 2);
    // The dangling edge borders the outer face on both sides.
    assert_eq!(d.face_of(2, 4), d.face_of(4, 2));
    assert!(!d.is_domain(d.face_of(2, 4).unwrap()));
    assert!(d.neighbours(5).is_empty());
    // The same input gives the same structure.
    let again = DomainSet::detect(&s.input(), &params()).unwrap();
    assert_eq!(d.canonical_faces(), again.canonical_faces());
}
