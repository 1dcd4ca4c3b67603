//! Small measurements every scene shares (MODEL §8): the particles' extent, band means,
//! least-squares slopes, the mean D_n/ω of the cracks (Eq. 28, Table 3) and particle frames.

use hotfrac_core::record::ParticleFrame;
use hotfrac_core::Real;
use hotfrac_mechanics::MechanicsWorld;

/// Mean x (`y == false`) or y coordinate of the particles `ids`; 0 for none.
pub fn mean_coord(w: &MechanicsWorld, ids: &[u32], y: bool) -> Real {
    if ids.is_empty() {
        return 0.0;
    }
    let s: Real = ids
        .iter()
        .map(|&i| {
            let p = w.particles.pos[i as usize];
            if y {
                p.y
            } else {
                p.x
            }
        })
        .sum();
    s / ids.len() as Real
}

/// Mean D_n/ω over the cracks that exist now (Eq. 28, Table 3).
///
/// The cracks of Eq. 28's text are the pairs "whether bonded or not": every removed bond
/// (MODEL §3.6) and every bond still in place whose damage D of Eq. 6 has started (D > 0: the
/// bond is past the strains at which the undamaged parallel bond reaches its strength, where a
/// classical parallel bond would have broken). For each, D_n and D_s are those of
/// [`MechanicsWorld::bond_opening`] / [`MechanicsWorld::crack_opening`], and D_n = 0 when the
/// normal force between the two particles is compressive (Eq. 28's text: the bond's normal
/// force, tension positive, less the contact's compression). ω = √(D_n² + D_s²); pairs with
/// ω = 0 have no ratio and are skipped. `None` when no pair has a ratio.
pub fn mean_dn_over_omega(w: &MechanicsWorld) -> Option<Real> {
    let mut sum = 0.0;
    let mut n = 0usize;
    let mut add = |(dn, ds): (Real, Real), compressive: bool| {
        let dn = if compressive { 0.0 } else { dn };
        let om = (dn * dn + ds * ds).sqrt();
        if om > 1e-15 {
            sum += dn / om;
            n += 1;
        }
    };
    for c in &w.cracks {
        add(w.crack_opening(c), w.contact_compression(c.i, c.j) > 0.0);
    }
    let b = &w.bonds;
    for (k, s) in b.state.iter().enumerate() {
        if s.alive && s.damage > 0.0 {
            let normal = s.fn_ - w.contact_compression(b.i[k], b.j[k]);
            add(w.bond_opening(k), normal < 0.0);
        }
    }
    (n > 0).then(|| sum / n as Real)
}

/// The particles' extent `[xmin, ymin, xmax, ymax]` (centres ± radii), m.
pub fn particle_extent(w: &MechanicsWorld) -> [Real; 4] {
    let p = &w.particles;
    let mut e = [
        Real::INFINITY,
        Real::INFINITY,
        Real::NEG_INFINITY,
        Real::NEG_INFINITY,
    ];
    for (x, r) in p.pos.iter().zip(&p.radius) {
        e[0] = e[0].min(x.x - r);
        e[1] = e[1].min(x.y - r);
        e[2] = e[2].max(x.x + r);
        e[3] = e[3].max(x.y + r);
    }
    e
}

/// Least-squares slope of y against x.
pub fn slope(x: &[Real], y: &[Real]) -> Option<Real> {
    let n = x.len();
    if n < 2 {
        return None;
    }
    let mx = x.iter().sum::<Real>() / n as Real;
    let my = y.iter().sum::<Real>() / n as Real;
    let sxy: Real = x.iter().zip(y).map(|(a, b)| (a - mx) * (b - my)).sum();
    let sxx: Real = x.iter().map(|a| (a - mx) * (a - mx)).sum();
    (sxx > 0.0).then(|| sxy / sxx)
}

/// A particle snapshot with speed and σ3 (and the temperature field when given).
pub fn frame_of(w: &MechanicsWorld, temperature: Option<&[Real]>) -> ParticleFrame {
    let p = &w.particles;
    let mut f = ParticleFrame {
        time_s: w.time,
        step: w.step,
        x: p.pos.iter().map(|v| v.x).collect(),
        y: p.pos.iter().map(|v| v.y).collect(),
        radius: p.radius.clone(),
        fields: vec![
            (
                "speed_m_s".into(),
                p.vel.iter().map(|v| v.length()).collect(),
            ),
            (
                "sigma3_mpa".into(),
                (0..p.len())
                    .map(|i| p.minor_principal_stress(i) * 1e-6)
                    .collect(),
            ),
        ],
    };
    if let Some(t) = temperature {
        f.fields.push(("temperature_c".into(), t.to_vec()));
    }
    f
}

/// A particle snapshot with the temperature field only, at thermal-clock time `time_s`.
pub fn temperature_frame(w: &MechanicsWorld, t: &[Real], time_s: Real) -> ParticleFrame {
    let p = &w.particles;
    ParticleFrame {
        time_s,
        step: w.step,
        x: p.pos.iter().map(|v| v.x).collect(),
        y: p.pos.iter().map(|v| v.y).collect(),
        radius: p.radius.clone(),
        fields: vec![("temperature_c".into(), t.to_vec())],
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use hotfrac_core::record::{CrackCause, CrackMode};
    use hotfrac_core::Vec2;
    use hotfrac_mechanics::contacts::ContactState;
    use hotfrac_mechanics::{BondSet, Crack, ParticleSet, WallControl, WallSet};

    const R: Real = 1e-3;

    /// Overlap at creation of the last pair, m.
    const OVERLAP: Real = 2e-6;

    /// Five pairs of discs of radius R, 1 m apart, bonded along x: four touching (gap 0), the
    /// last bonded at an overlap (gap −OVERLAP).
    fn world() -> MechanicsWorld {
        let mut pos = Vec::new();
        let mut gap0 = Vec::new();
        for k in 0..5 {
            let g = if k == 4 { -OVERLAP } else { 0.0 };
            pos.push(Vec2::new(k as Real, 0.0));
            pos.push(Vec2::new(k as Real + 2.0 * R + g, 0.0));
            gap0.push(g);
        }
        let p = ParticleSet::new(pos, vec![R; 10], 2630.0, 0.0);
        let pairs: Vec<(u32, u32)> = (0..5).map(|k| (2 * k, 2 * k + 1)).collect();
        let b = BondSet::new(&pairs, &gap0, &p.pos, &p.rot);
        let walls = WallSet::new([-10.0, -10.0, 10.0, 10.0], [WallControl::Absent; 4]);
        MechanicsWorld::new(p, b, walls, Default::default(), Default::default()).unwrap()
    }

    /// Move particle `j` by (a, b) along (x, y) without rotation.
    fn shift(w: &mut MechanicsWorld, j: usize, a: Real, b: Real) {
        w.particles.pos[j] += Vec2::new(a, b);
    }

    /// The ratio of a pair of R-discs whose second disc moved by (a, b) from touching: D_n is
    /// the stretch of the centre distance, D_s the offset of the two material points across the
    /// new centre line (Eq. 28), computed here from the geometry.
    fn expected(a: Real, b: Real) -> Real {
        let d = ((2.0 * R + a).powi(2) + b * b).sqrt();
        let (n, t) = ((2.0 * R + a) / d, b / d);
        // The material points: x_i + R e_x and x_j − R e_x; their offset (a, b) seen across
        // the unit normal (n, t): tangential part |−t a + n b|.
        let dn = d - 2.0 * R;
        let ds = (-t * a + n * b).abs();
        dn / (dn * dn + ds * ds).sqrt()
    }

    #[test]
    fn the_mean_runs_over_removed_and_damaged_bonds_with_d_n_zero_in_compression() {
        let mut w = world();
        let (a, b) = (2e-6, 1e-6);
        // Pair 0: damaged, stretched and slipped: D_n/ω from the geometry.
        shift(&mut w, 1, a, b);
        w.bonds.state[0].damage = 0.3;
        w.bonds.state[0].fn_ = 1.0;
        // Pair 1: stretched the same but undamaged (D = 0): not a crack, not counted.
        shift(&mut w, 3, a, b);
        // Pair 2: damaged and stretched, but its normal force is compressive (a plastic
        // normal displacement): D_n = 0 (Eq. 28's text), ratio 0.
        shift(&mut w, 5, a, b);
        w.bonds.state[2].damage = 0.5;
        w.bonds.state[2].fn_ = -1.0;
        // Pair 3: removed, opened along the normal only: ratio 1.
        shift(&mut w, 7, 3e-6, 0.0);
        // Pair 4: removed, bonded at an overlap of 2 µm and moved 1 µm apart with a 2 µm slip:
        // it opened past its creation distance (geometric D_n ≈ 1 µm) but the discs still
        // overlap and the contact is in compression: D_n = 0 (Eq. 28's text), ratio 0.
        shift(&mut w, 9, 1e-6, 2e-6);
        for k in [3usize, 4] {
            w.bonds.state[k].alive = false;
            w.cracks.push(Crack {
                time: 0.0,
                i: w.bonds.i[k],
                j: w.bonds.j[k],
                mode: CrackMode::Tensile,
                midpoint: Vec2::ZERO,
                gap0: w.bonds.gap0[k],
                angle_i: w.bonds.angle_i[k],
                angle_j: w.bonds.angle_j[k],
                cause: CrackCause::Mechanical,
            });
        }
        w.contacts.i = vec![8];
        w.contacts.j = vec![9];
        w.contacts.state = vec![ContactState {
            fn_: 5.0,
            ..Default::default()
        }];
        let r0 = expected(a, b);
        assert!((r0 - 2.0 / 5f64.sqrt()).abs() < 1e-3, "{r0}");
        let mean = mean_dn_over_omega(&w).unwrap();
        let want = (r0 + 0.0 + 1.0 + 0.0) / 4.0;
        assert!((mean - want).abs() < 1e-9, "{mean} vs {want}");
        // The contact's compression is what zeroes pair 4's D_n: without it the pair counts
        // its geometric opening, D_n/ω ≈ 1/√5.
        w.contacts.state[0].fn_ = 0.0;
        let open4 = 4.0 * mean_dn_over_omega(&w).unwrap() - 4.0 * want;
        assert!((open4 - 1.0 / 5f64.sqrt()).abs() < 2e-3, "{open4}");
        w.contacts.state[0].fn_ = 5.0;
        // Pair 2's compressive force is what zeroes its D_n: in tension it counts.
        w.bonds.state[2].fn_ = 1.0;
        let want2 = (2.0 * r0 + 1.0) / 4.0;
        assert!((mean_dn_over_omega(&w).unwrap() - want2).abs() < 1e-9);
        // No damaged bond and no crack: no ratio.
        let w = world();
        assert_eq!(mean_dn_over_omega(&w), None);
    }
}
