//! Prescribed changes of particle size and contact stiffness, with their work booked.
//!
//! A coupler may change radii (thermal expansion, Eq. 8) and contact-stiffness factors (Eq. 10)
//! between steps. Such a change moves energy into or out of the springs without any particle
//! moving, so [`MechanicsWorld::update_geometry`] books it as work done on the system
//! (`EnergyAccount::external_work`), keeping the energy balance closed:
//!
//! - bond: the normal displacement u_n = d − (r_i + r_j + g0) jumps by Δd − Δl (Δl the change
//!   of r_i + r_j, Δd that of the centre distance when particles are moved too); the work is the
//!   midpoint rule ½ (F_old + F_new) Δu_n, F_new = F_old + k_n Δu_n (k_n with its damage,
//!   Eq. 7), tension positive (a uniform dilation moves pairs apart along their normal only, so
//!   the shear springs and moments are untouched);
//! - contact: the stored ½ k_n δ² + ½ F_s²/k_s at the new overlap and stiffness minus the old
//!   (δ = r_i + r_j − g − d, Eq. 3);
//! - wall: ½ k_w ov² at the new overlap and stiffness minus the old.

use crate::world::MechanicsWorld;
use crate::WallControl;
use hotfrac_core::{Real, Vec2, THICKNESS};

impl MechanicsWorld {
    /// Set every particle's radius and contact-stiffness factor, booking the elastic energy
    /// this puts into (or takes out of) bonds, contacts and walls as external work. Returns
    /// that work, J/m. The neighbour lists follow on the next step (the Verlet list watches
    /// growth); call `MechanicsPipeline::invalidate_neighbors` to rebuild them at once.
    pub fn update_geometry(&mut self, radius: &[Real], stiffness_factor: &[Real]) -> Real {
        self.update_geometry_moved(None, radius, stiffness_factor)
    }

    /// As [`update_geometry`](Self::update_geometry), and move every particle to `pos` at the
    /// same time (a prescribed, kinematic displacement, e.g. the affine part of a uniform
    /// thermal expansion); the elastic energy the move and the size change put into the springs
    /// is booked as external work. Returns that work, J/m.
    pub fn update_geometry_moved(
        &mut self,
        pos: Option<&[Vec2]>,
        radius: &[Real],
        stiffness_factor: &[Real],
    ) -> Real {
        let p = &self.particles;
        let new_pos: &[Vec2] = pos.unwrap_or(&p.pos);
        assert_eq!(new_pos.len(), p.len(), "one position per particle");
        assert_eq!(radius.len(), p.len(), "one radius per particle");
        assert_eq!(
            stiffness_factor.len(),
            p.len(),
            "one stiffness factor per particle"
        );
        let e = self.material.youngs_modulus_pa;
        let ratio = self.material.stiffness_ratio;
        let mut work = 0.0;
        // Bonds.
        for k in 0..self.bonds.len() {
            let s = &self.bonds.state[k];
            if !s.alive {
                continue;
            }
            let (i, j) = (self.bonds.i[k] as usize, self.bonds.j[k] as usize);
            let l_old = p.radius[i] + p.radius[j];
            let dl = radius[i] + radius[j] - l_old;
            let dd = (new_pos[j] - new_pos[i]).length() - (p.pos[j] - p.pos[i]).length();
            // Change of u_n = d − (r_i + r_j + g0), tension positive.
            let dun = dd - dl;
            if dun == 0.0 {
                continue;
            }
            let dia = 4.0 * p.radius[i] * p.radius[j] / l_old;
            let kn = e * dia * THICKNESS / l_old * (1.0 - s.damage);
            let f_new = s.fn_ + kn * dun;
            work += 0.5 * (s.fn_ + f_new) * dun;
        }
        // Contacts.
        let kn_of = |ri: Real, rj: Real, sf: Real| {
            let l = ri + rj;
            e * 4.0 * ri * rj * THICKNESS / (l * l) * sf
        };
        for k in 0..self.contacts.len() {
            let (i, j) = (self.contacts.i[k] as usize, self.contacts.j[k] as usize);
            let s = &mut self.contacts.state[k];
            let d_old = (p.pos[j] - p.pos[i]).length();
            let d_new = (new_pos[j] - new_pos[i]).length();
            let ov_old = (p.radius[i] + p.radius[j] - s.gap - d_old).max(0.0);
            let ov_new = (radius[i] + radius[j] - s.gap - d_new).max(0.0);
            if ov_old == 0.0 && ov_new == 0.0 {
                continue;
            }
            let sf_old = 0.5 * (p.stiffness_factor[i] + p.stiffness_factor[j]);
            let sf_new = 0.5 * (stiffness_factor[i] + stiffness_factor[j]);
            let kn_old = kn_of(p.radius[i], p.radius[j], sf_old);
            let kn_new = kn_of(radius[i], radius[j], sf_new);
            let mut de = 0.5 * (kn_new * ov_new * ov_new - kn_old * ov_old * ov_old);
            if s.fs != 0.0 {
                de += 0.5 * s.fs * s.fs * (1.0 / (ratio * kn_new) - 1.0 / (ratio * kn_old));
            }
            work += de;
            if kn_new != kn_old && s.fn_ > 0.0 {
                // The kernel's memory of its last step (force and stored energy at its last
                // overlap) moves to the new stiffness, so that its next step books only the
                // work of the motion and of the size change at the new stiffness: without
                // this it counted the stiffness change a second time, as friction (the loss
                // of stiffness of Eq. 10 during a furnace treatment released ½ Δk δ² into
                // the input here and again into the dissipation there).
                let ks_new = ratio * kn_new;
                s.fn_ = kn_new * s.overlap;
                s.energy = 0.5 * (kn_new * s.overlap * s.overlap + s.fs * s.fs / ks_new);
            }
        }
        // Walls (k_w = 2 E t × the particle's factor).
        for wall in &self.walls.walls {
            if wall.control == WallControl::Absent {
                continue;
            }
            for i in 0..p.len() {
                let coord = |x: Vec2| if wall.side.is_horizontal() { x.y } else { x.x };
                let dist_old = (coord(p.pos[i]) - wall.position) * wall.side.inward();
                let dist_new = (coord(new_pos[i]) - wall.position) * wall.side.inward();
                let ov_old = (p.radius[i] - dist_old).max(0.0);
                let ov_new = (radius[i] - dist_new).max(0.0);
                let kw_old = 2.0 * e * THICKNESS * p.stiffness_factor[i];
                let kw_new = 2.0 * e * THICKNESS * stiffness_factor[i];
                work += 0.5 * (kw_new * ov_new * ov_new - kw_old * ov_old * ov_old);
            }
        }
        if let Some(x) = pos {
            self.particles.pos.copy_from_slice(x);
        }
        self.particles.radius.copy_from_slice(radius);
        self.particles
            .stiffness_factor
            .copy_from_slice(stiffness_factor);
        self.energy.add_work(work);
        work
    }
}
