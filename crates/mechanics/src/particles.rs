//! The particle set: structure-of-arrays state of the discs.

use hotfrac_core::{Real, Vec2, THICKNESS};

/// How a particle moves.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
pub enum Motion {
    /// Integrated from its forces (Newton).
    #[default]
    Free,
    /// Moves with a prescribed velocity and no rotation (grips of a tension test); the force it
    /// takes is recorded.
    Prescribed,
}

/// Structure-of-arrays particle state (one entry per disc, stable indices).
#[derive(Clone, Debug, Default, serde::Serialize, serde::Deserialize)]
pub struct ParticleSet {
    /// Centre position, m.
    pub pos: Vec<Vec2>,
    /// Velocity at the last half step, m/s.
    pub vel: Vec<Vec2>,
    /// Rotation angle, rad.
    pub rot: Vec<Real>,
    /// Angular velocity at the last half step, rad/s.
    pub ang_vel: Vec<Real>,
    /// Radius at room temperature r⁰, m.
    pub radius0: Vec<Real>,
    /// Current radius r^T (Eq. 8, set by the coupler; equals r⁰ without heat), m.
    pub radius: Vec<Real>,
    /// Mass per unit thickness (with density scaling), kg/m.
    pub mass: Vec<Real>,
    /// Moment of inertia per unit thickness (with density scaling), kg·m.
    pub inertia: Vec<Real>,
    /// Resultant force of the last step (pairs + walls + external), N/m.
    pub force: Vec<Vec2>,
    /// Resultant torque of the last step, N·m/m.
    pub torque: Vec<Real>,
    /// Extra external force added every step (e.g. fluid pressure from the coupler), N/m.
    pub external_force: Vec<Vec2>,
    /// Contact-stiffness factor (Eq. 10; 1 at room temperature), dimensionless.
    pub stiffness_factor: Vec<Real>,
    /// Bond-strength factor (Eq. 9; 1 at room temperature), dimensionless.
    pub strength_factor: Vec<Real>,
    /// Motion kind.
    pub motion: Vec<Motion>,
    /// Stress tensor [σxx, σyy, σxy] of the last step, Pa, **compression positive**
    /// (σ_p = −(1/A_p) Σ_c x_c ⊗ f_c, A_p = π r² / (1 − n), MODEL §3.3).
    pub stress: Vec<[Real; 3]>,
    /// Porosity n of the packing used in A_p.
    pub porosity: Real,
}

impl ParticleSet {
    /// Discs at rest from centres and radii, with the given density (kg/m³) and packing porosity.
    pub fn new(pos: Vec<Vec2>, radius: Vec<Real>, density: Real, porosity: Real) -> Self {
        assert_eq!(pos.len(), radius.len(), "one radius per centre");
        let n = pos.len();
        let mass: Vec<Real> = radius
            .iter()
            .map(|r| density * std::f64::consts::PI * r * r * THICKNESS)
            .collect();
        let inertia = mass
            .iter()
            .zip(&radius)
            .map(|(m, r)| 0.5 * m * r * r)
            .collect();
        Self {
            pos,
            vel: vec![Vec2::ZERO; n],
            rot: vec![0.0; n],
            ang_vel: vec![0.0; n],
            radius0: radius.clone(),
            radius,
            mass,
            inertia,
            force: vec![Vec2::ZERO; n],
            torque: vec![0.0; n],
            external_force: vec![Vec2::ZERO; n],
            stiffness_factor: vec![1.0; n],
            strength_factor: vec![1.0; n],
            motion: vec![Motion::Free; n],
            stress: vec![[0.0; 3]; n],
            porosity,
        }
    }

    /// Number of particles.
    pub fn len(&self) -> usize {
        self.pos.len()
    }

    /// True when there are no particles.
    pub fn is_empty(&self) -> bool {
        self.pos.is_empty()
    }

    /// Multiply masses and inertias by `factor` (density scaling, MODEL §2).
    pub fn scale_density(&mut self, factor: Real) {
        for m in &mut self.mass {
            *m *= factor;
        }
        for i in &mut self.inertia {
            *i *= factor;
        }
    }

    /// Kinetic energy ½ m v² + ½ I ω², J/m.
    pub fn kinetic_energy(&self) -> Real {
        (0..self.len())
            .map(|i| {
                0.5 * self.mass[i] * self.vel[i].length_squared()
                    + 0.5 * self.inertia[i] * self.ang_vel[i] * self.ang_vel[i]
            })
            .sum()
    }

    /// Minor principal compressive stress of particle `i` (Pa, compression positive).
    pub fn minor_principal_stress(&self, i: usize) -> Real {
        principal(self.stress[i]).1
    }
}

/// Principal values (major, minor) of a symmetric 2D tensor [xx, yy, xy].
#[inline]
pub fn principal(s: [Real; 3]) -> (Real, Real) {
    let c = 0.5 * (s[0] + s[1]);
    let r = (0.25 * (s[0] - s[1]) * (s[0] - s[1]) + s[2] * s[2]).sqrt();
    (c + r, c - r)
}
