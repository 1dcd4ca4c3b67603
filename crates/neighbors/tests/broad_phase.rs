//! Broad phases agree with each other and with the O(n²) reference; Verlet list guarantee.

use hotfrac_core::{rng::Stream, Vec2};
use hotfrac_neighbors::{
    brute_force_pairs, BroadPhase, BroadPhaseKind, CellList, ParryBvh, VerletList,
};

/// Random discs in a box of side chosen for an area fraction `phi`, radii in [r, ratio·r].
fn random_discs(n: usize, r: f64, ratio: f64, phi: f64, seed: u64) -> (Vec<Vec2>, Vec<f64>) {
    let mut rs = Stream::new(seed, "test-radii");
    let radius: Vec<f64> = (0..n).map(|_| rs.uniform(r, ratio * r)).collect();
    let area: f64 = radius.iter().map(|r| std::f64::consts::PI * r * r).sum();
    let side = (area / phi).sqrt();
    let mut ps = Stream::new(seed, "test-positions");
    let pos = (0..n)
        .map(|_| Vec2::new(ps.uniform(0.0, side), ps.uniform(0.0, 2.0 * side) - side))
        .collect();
    (pos, radius)
}

fn all_agree(pos: &[Vec2], radius: &[f64], margin: f64, with_brute: bool) -> usize {
    let mut a = Vec::new();
    let mut b = Vec::new();
    let mut cl = CellList::new();
    let mut bvh = ParryBvh::new();
    cl.find_pairs(pos, radius, margin, &mut a);
    bvh.find_pairs(pos, radius, margin, &mut b);
    assert_eq!(
        a,
        b,
        "cell list and parry differ (n = {}, margin = {margin})",
        pos.len()
    );
    assert!(a.windows(2).all(|w| w[0] < w[1]), "not sorted/unique");
    assert!(a.iter().all(|&(i, j)| i < j));
    if with_brute {
        let mut c = Vec::new();
        brute_force_pairs(pos, radius, margin, &mut c);
        assert_eq!(a, c, "cell list and brute force differ");
    }
    // Second call on the same (warmed-up) structures gives the same answer.
    let mut a2 = Vec::new();
    cl.find_pairs(pos, radius, margin, &mut a2);
    bvh.find_pairs(pos, radius, margin, &mut b);
    assert_eq!(a, a2);
    assert_eq!(a, b);
    a.len()
}

#[test]
fn small_random_against_brute_force() {
    for (seed, n) in [(1u64, 10usize), (2, 100), (3, 500), (4, 1500)] {
        for margin in [0.0, 0.01, 0.3] {
            for phi in [0.1, 0.8, 3.0] {
                let (pos, radius) = random_discs(n, 0.1, 1.66, phi, seed);
                all_agree(&pos, &radius, margin, true);
            }
        }
    }
}

#[test]
fn large_random_cell_list_equals_parry() {
    for (seed, n) in [(10u64, 1000usize), (11, 4000), (12, 10_000), (13, 30_000)] {
        for margin in [0.0, 0.005, 0.05] {
            let (pos, radius) = random_discs(n, 0.1, 1.66, 0.85, seed);
            let k = all_agree(&pos, &radius, margin, false);
            assert!(k > n / 2, "too few pairs: {k}");
        }
    }
}

#[test]
fn parallel_and_serial_cell_list_agree() {
    let (pos, radius) = random_discs(50_000, 0.1, 1.66, 0.85, 5);
    let mut par = CellList::new();
    par.parallel_threshold = 0;
    let mut ser = CellList::new();
    ser.parallel_threshold = usize::MAX;
    let (mut a, mut b) = (Vec::new(), Vec::new());
    par.find_pairs(&pos, &radius, 0.01, &mut a);
    ser.find_pairs(&pos, &radius, 0.01, &mut b);
    assert_eq!(a, b);
}

#[test]
fn moving_particles_keep_agreeing() {
    // The BVH is updated in place and rebuilt; the cell list re-binned.
    let (mut pos, radius) = random_discs(2000, 0.1, 1.66, 0.8, 6);
    let mut cl = CellList::new();
    let mut bvh = ParryBvh::new();
    let mut s = Stream::new(6, "moves");
    let (mut a, mut b) = (Vec::new(), Vec::new());
    for _ in 0..10 {
        for x in pos.iter_mut() {
            *x += Vec2::new(s.uniform(-0.05, 0.05), s.uniform(-0.05, 0.05));
        }
        cl.find_pairs(&pos, &radius, 0.01, &mut a);
        bvh.find_pairs(&pos, &radius, 0.01, &mut b);
        assert_eq!(a, b);
    }
}

#[test]
fn degenerate_inputs() {
    for kind in [BroadPhaseKind::CellList, BroadPhaseKind::Parry] {
        let mut bp = kind.build();
        let mut out = vec![(7, 8)];
        bp.find_pairs(&[], &[], 0.1, &mut out);
        assert!(out.is_empty(), "{}", bp.name());
        out.push((1, 2));
        bp.find_pairs(&[Vec2::ZERO], &[1.0], 0.1, &mut out);
        assert!(out.is_empty());
        bp.find_pairs(
            &[Vec2::ZERO, Vec2::new(2.5, 0.0)],
            &[1.0, 1.0],
            0.2,
            &mut out,
        );
        assert!(out.is_empty());
        bp.find_pairs(
            &[Vec2::ZERO, Vec2::new(2.5, 0.0)],
            &[1.0, 1.0],
            0.2501,
            &mut out,
        );
        assert_eq!(out, vec![(0, 1)]);
        bp.find_pairs(
            &[Vec2::new(2.5, 0.0), Vec2::ZERO],
            &[1.0, 1.0],
            0.3,
            &mut out,
        );
        assert_eq!(out, vec![(0, 1)]);
        bp.find_pairs(
            &[Vec2::ZERO, Vec2::new(2.5, 0.0)],
            &[1.0, 1.0],
            0.1,
            &mut out,
        );
        assert!(out.is_empty());
        // Exactly touching is not a pair with zero margin (strict test).
        bp.find_pairs(
            &[Vec2::ZERO, Vec2::new(2.0, 0.0)],
            &[1.0, 1.0],
            0.0,
            &mut out,
        );
        assert!(out.is_empty());
        // All particles at the same position: every pair.
        let n = 300;
        let pos = vec![Vec2::new(0.3, -0.2); n];
        let radius = vec![0.01; n];
        bp.find_pairs(&pos, &radius, 0.0, &mut out);
        assert_eq!(out.len(), n * (n - 1) / 2);
        assert!(out.windows(2).all(|w| w[0] < w[1]));
        // Two far-apart clusters (sparse bounding box).
        let mut pos = vec![Vec2::ZERO, Vec2::new(0.5, 0.0), Vec2::new(1e6, 1e6)];
        pos.push(Vec2::new(1e6 + 0.5, 1e6));
        let radius = vec![0.3; 4];
        bp.find_pairs(&pos, &radius, 0.0, &mut out);
        assert_eq!(out, vec![(0, 1), (2, 3)]);
    }
}

fn contacts(pos: &[Vec2], radius: &[f64]) -> Vec<(u32, u32)> {
    let mut c = Vec::new();
    CellList::new().find_pairs(pos, radius, 0.0, &mut c);
    c
}

#[test]
fn verlet_list_guarantee_and_lazy_rebuilds() {
    let n = 1500;
    let (mut pos, mut radius) = random_discs(n, 0.1, 1.66, 0.8, 21);
    let skin = 0.02;
    for kind in [BroadPhaseKind::CellList, BroadPhaseKind::Parry] {
        let mut bp = kind.build();
        let mut v = VerletList::new(skin);
        assert!(v.update(bp.as_mut(), &pos, &radius));
        let mut s = Stream::new(21, "verlet-moves");
        let mut rebuilds = 1u64;
        let mut drift_since = vec![0.0f64; n];
        for step in 0..400 {
            for (i, x) in pos.iter_mut().enumerate() {
                let d = Vec2::new(s.uniform(-1.0, 1.0), s.uniform(-1.0, 1.0)) * 0.0015;
                *x += d;
                // Occasionally grow a radius a little.
                if step % 7 == 0 && i % 13 == 0 {
                    radius[i] *= 1.0 + 0.002 * s.next_f64();
                }
            }
            let expected = v.max_drift(&pos, &radius) > 0.5 * skin;
            let rebuilt = v.update(bp.as_mut(), &pos, &radius);
            assert_eq!(rebuilt, expected, "rebuild only when needed (step {step})");
            if rebuilt {
                rebuilds += 1;
                drift_since.iter_mut().for_each(|d| *d = 0.0);
            }
            for &p in &contacts(&pos, &radius) {
                assert!(
                    v.pairs.binary_search(&p).is_ok(),
                    "contact {p:?} missing at step {step}"
                );
            }
        }
        assert_eq!(v.rebuilds, rebuilds);
        assert!(rebuilds > 3 && rebuilds < 200, "rebuilds {rebuilds}");
        // Particle count change forces a rebuild.
        let p2 = &pos[..n - 1];
        let r2 = &radius[..n - 1];
        assert!(v.update(bp.as_mut(), p2, r2));
        assert!(!v.update(bp.as_mut(), p2, r2));
        v.force_rebuild(bp.as_mut(), p2, r2);
        assert_eq!(v.rebuilds, rebuilds + 2);
    }
}
