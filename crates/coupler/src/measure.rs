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

/// Mean D_n/ω over the cracks that exist now (Table 3), skipping closed cracks (ω = 0).
pub fn mean_dn_over_omega(w: &MechanicsWorld) -> Option<Real> {
    let mut sum = 0.0;
    let mut n = 0usize;
    for c in &w.cracks {
        let (dn, ds) = w.crack_opening(c);
        let om = (dn * dn + ds * ds).sqrt();
        if om > 1e-15 {
            sum += dn / om;
            n += 1;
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
