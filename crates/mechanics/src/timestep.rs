//! The computed stable time step (MODEL §2).
//!
//! The explicit central-difference scheme is stable for ω_max dt ≤ 2 (undamped) and
//! ω dt ≤ 2(√(1+ζ²) − ζ) with damping ratio ζ (MODEL §2). ω_max² is the largest eigenvalue of
//! M⁻¹K; we bound it from above by Gershgorin's theorem on the mass-normalised stiffness
//! M^{-1/2} K M^{-1/2}, assembled pair by pair from the normal, shear and rotational springs of
//! every bond and touching contact (translation and rotation together) plus the wall springs.
//! With viscous dashpots the damping matrix is bounded the same way, row by row, and each
//! degree of freedom gets its own ζ = c_row/(2 ω_row): a disc with many dashpots is damped more
//! than β (for six neighbours about 1.2 β), so the step uses that ζ, not β.
//! The bound is rigorous for the linear system, so dt = safety × estimate with safety ≤ 1 is
//! stable; the scenario refuses safety > 1.

use crate::bonds::BondSet;
use crate::contacts::ContactSet;
use crate::particles::ParticleSet;
use crate::walls::{WallControl, WallSet};
use hotfrac_core::{Real, Vec2, THICKNESS};

/// Scratch rows of the Gershgorin bound (x, y, θ per particle).
#[derive(Default, Debug, Clone)]
pub struct StepEstimator {
    rows: Vec<[Real; 3]>,
    damp: Vec<[Real; 3]>,
}

impl StepEstimator {
    /// The stable step, s, for the current bonds and touching contacts with viscous damping
    /// ratio `beta` (0 = undamped or local damping).
    #[allow(clippy::too_many_arguments)]
    pub fn stable_step(
        &mut self,
        p: &ParticleSet,
        bonds: &BondSet,
        contacts: &ContactSet,
        walls: &WallSet,
        e: Real,
        ratio: Real,
        beta: Real,
    ) -> Real {
        let n = p.len();
        self.rows.clear();
        self.rows.resize(n, [0.0; 3]);
        self.damp.clear();
        self.damp.resize(n, [0.0; 3]);
        let rows = &mut self.rows;
        let damp = &mut self.damp;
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
            // Dashpots of the same springs: c = 2β√(k m_c) (Eq. 5), C_θ = 2β√(K_θ I_c).
            let mc = p.mass[i] * p.mass[j] / (p.mass[i] + p.mass[j]);
            let ic = p.inertia[i] * p.inertia[j] / (p.inertia[i] + p.inertia[j]);
            let (cn, cs, ct) = (
                2.0 * beta * (kn * mc).sqrt(),
                2.0 * beta * (ks * mc).sqrt(),
                2.0 * beta * (kt * ic).sqrt(),
            );
            for k in 0..6 {
                let v = kn * gs[k] * ss + ks * gq[k] * sq + kt * gp[k] * sp;
                let c = cn * gs[k] * ss + cs * gq[k] * sq + ct * gp[k] * sp;
                if k < 3 {
                    rows[i][k] += v;
                    damp[i][k] += c;
                } else {
                    rows[j][k - 3] += v;
                    damp[j][k - 3] += c;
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
                    let kw = 2.0 * e * THICKNESS * p.stiffness_factor[i];
                    rows[i][k] += kw / p.mass[i];
                    damp[i][k] += 2.0 * beta * (kw * p.mass[i]).sqrt() / p.mass[i];
                }
            }
        }
        // A disc with no spring yet still meets others: every row holds at least one contact
        // of stiffness E t with a disc of its own mass, so the step is always finite.
        let mut dt = Real::INFINITY;
        for i in 0..n {
            let k_min = 2.0 * e * THICKNESS / p.mass[i];
            let c_min = 2.0 * beta * (e * THICKNESS * 0.5 * p.mass[i]).sqrt() * 2.0 / p.mass[i];
            for d in 0..3 {
                let om = rows[i][d].max(k_min).sqrt();
                let zeta = damp[i][d].max(c_min) / (2.0 * om);
                dt = dt.min(stable_step(om, zeta));
            }
        }
        dt
    }
}

/// The stable step of one mode of frequency ω and damping ratio ζ: (2/ω)(√(1+ζ²) − ζ).
pub fn stable_step(omega: Real, zeta: Real) -> Real {
    if omega <= 0.0 {
        return Real::INFINITY;
    }
    2.0 / omega * ((1.0 + zeta * zeta).sqrt() - zeta)
}
