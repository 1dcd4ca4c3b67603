//! The computed stable time step (MODEL §2).
//!
//! The explicit central-difference scheme is stable for ω_max dt ≤ 2 (undamped) and
//! ω_max dt ≤ 2(√(1+β²) − β) with viscous damping ratio β. ω_max² is the largest eigenvalue of
//! M⁻¹K; we bound it from above by Gershgorin's theorem on the mass-normalised stiffness
//! M^{-1/2} K M^{-1/2}, assembled pair by pair from the normal, shear and rotational springs of
//! every bond and touching contact (translation and rotation together) plus the wall springs.
//! The bound is rigorous, so dt = safety × estimate with safety ≤ 1 is always stable for the
//! linear system; the scenario refuses safety > 1.

use crate::bonds::BondSet;
use crate::contacts::ContactSet;
use crate::particles::ParticleSet;
use crate::walls::{WallControl, WallSet};
use hotfrac_core::{Real, Vec2, THICKNESS};

/// Scratch rows of the Gershgorin bound (x, y, θ per particle).
#[derive(Default, Debug, Clone)]
pub struct StepEstimator {
    rows: Vec<[Real; 3]>,
}

impl StepEstimator {
    /// ω_max upper bound, rad/s, for the current bonds and touching contacts.
    pub fn omega_max(
        &mut self,
        p: &ParticleSet,
        bonds: &BondSet,
        contacts: &ContactSet,
        walls: &WallSet,
        e: Real,
        ratio: Real,
    ) -> Real {
        let n = p.len();
        self.rows.clear();
        self.rows.resize(n, [0.0; 3]);
        let mut add = |i: usize, j: usize, kn: Real, ks: Real, kt: Real, ai: Real, aj: Real| {
            let d = p.pos[j] - p.pos[i];
            let len = d.length();
            let nrm = if len > 0.0 { d / len } else { Vec2::X };
            let t = Vec2::new(-nrm.y, nrm.x);
            let (smi, smj) = (p.mass[i].sqrt(), p.mass[j].sqrt());
            let (sii, sij) = (p.inertia[i].sqrt(), p.inertia[j].sqrt());
            let gs = [
                nrm.x.abs() / smi,
                nrm.y.abs() / smi,
                0.0,
                nrm.x.abs() / smj,
                nrm.y.abs() / smj,
                0.0,
            ];
            let gq = [
                t.x.abs() / smi,
                t.y.abs() / smi,
                ai / sii,
                t.x.abs() / smj,
                t.y.abs() / smj,
                aj / sij,
            ];
            let gp = [0.0, 0.0, 1.0 / sii, 0.0, 0.0, 1.0 / sij];
            let (ss, sq, sp): (Real, Real, Real) =
                (gs.iter().sum(), gq.iter().sum(), gp.iter().sum());
            for k in 0..6 {
                let v = kn * gs[k] * ss + ks * gq[k] * sq + kt * gp[k] * sp;
                if k < 3 {
                    self.rows[i][k] += v;
                } else {
                    self.rows[j][k - 3] += v;
                }
            }
        };
        for (b, s) in bonds.state.iter().enumerate() {
            if !s.alive {
                continue;
            }
            let (i, j) = (bonds.i[b] as usize, bonds.j[b] as usize);
            let (ri, rj) = (p.radius[i], p.radius[j]);
            let l = ri + rj;
            let dia = 4.0 * ri * rj / l;
            let keep = 1.0 - s.damage;
            let kn = e * dia * THICKNESS / l * keep;
            let kt = e * dia * dia * dia * THICKNESS / 12.0 / l * keep;
            add(i, j, kn, ratio * kn, kt, 0.5 * l, 0.5 * l);
        }
        for c in 0..contacts.len() {
            let (i, j) = (contacts.i[c] as usize, contacts.j[c] as usize);
            let (ri, rj) = (p.radius[i], p.radius[j]);
            let l = ri + rj;
            // Contacts that are near (within 1 % of touching) count: they may close soon.
            let reach = l - contacts.state[c].gap;
            if (p.pos[j] - p.pos[i]).length() > reach * 1.01 {
                continue;
            }
            let dia = 4.0 * ri * rj / l;
            let sf = 0.5 * (p.stiffness_factor[i] + p.stiffness_factor[j]);
            let kn = e * dia * THICKNESS / l * sf;
            add(i, j, kn, ratio * kn, 0.0, ri, rj);
        }
        // Wall springs k_w = 2 E t on the DOF along the wall normal.
        for i in 0..n {
            for w in &walls.walls {
                if w.control == WallControl::Absent {
                    continue;
                }
                let (coord, k) = if w.side.is_horizontal() {
                    (p.pos[i].y, 1)
                } else {
                    (p.pos[i].x, 0)
                };
                let dist = (coord - w.position) * w.side.inward();
                if dist < p.radius[i] * 1.01 {
                    self.rows[i][k] += 2.0 * e * THICKNESS * p.stiffness_factor[i] / p.mass[i];
                }
            }
        }
        self.rows
            .iter()
            .flat_map(|r| r.iter())
            .fold(0.0, |a: Real, &v| a.max(v))
            .sqrt()
    }
}

/// The stable step for ω_max with viscous damping ratio β: (2/ω)(√(1+β²) − β).
pub fn stable_step(omega_max: Real, beta: Real) -> Real {
    if omega_max <= 0.0 {
        return Real::INFINITY;
    }
    2.0 / omega_max * ((1.0 + beta * beta).sqrt() - beta)
}
