//! The energy account (MODEL §8).
//!
//! Work done on the particles by walls, grips and external forces must equal the kinetic
//! energy, the elastic energy stored in contacts, bonds and wall contacts, and what damping,
//! friction and bond damage/fracture dissipated. Each pair kernel returns the work done on its
//! springs (midpoint rule) minus the change of its stored energy as its dissipation, so the
//! balance error measures the integration itself (and lost contact energy at separation).

use hotfrac_core::Real;

/// Cumulative energies, J per metre of thickness.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct EnergyAccount {
    /// Work done on the particles by walls, grips and external forces since the start, and by
    /// prescribed changes of radius and contact stiffness (`MechanicsWorld::update_geometry`).
    pub external_work: Real,
    /// Energy present at the start of the account (kinetic + stored).
    pub initial: Real,
    /// Kinetic energy now.
    pub kinetic: Real,
    /// Elastic energy stored now (contacts, bonds, wall contacts).
    pub strain: Real,
    /// Dissipated by viscous or local damping.
    pub damping: Real,
    /// Dissipated by contact sliding (and shear energy lost at separation).
    pub friction: Real,
    /// Dissipated by bond plasticity, damage and removal.
    pub bond_fracture: Real,
    started: bool,
}

impl EnergyAccount {
    /// Every term of the account, in declaration order: external work, initial, kinetic,
    /// strain, damping, friction, bond fracture (J per metre of thickness).
    pub fn terms(&self) -> [Real; 7] {
        [
            self.external_work,
            self.initial,
            self.kinetic,
            self.strain,
            self.damping,
            self.friction,
            self.bond_fracture,
        ]
    }

    /// Add one step: the step's work and dissipations, and the kinetic and stored energy now.
    pub fn add_step(
        &mut self,
        work: Real,
        kinetic: Real,
        stored: Real,
        damping: Real,
        friction: Real,
        bond: Real,
    ) {
        if !self.started {
            self.started = true;
            self.initial = kinetic + stored + damping + friction + bond - work;
        }
        self.external_work += work;
        self.kinetic = kinetic;
        self.strain = stored;
        self.damping += damping;
        self.friction += friction;
        self.bond_fracture += bond;
    }

    /// Book work done on the system between steps (a prescribed change of radii or contact
    /// stiffness). Before the first step it is part of the initial energy and is not booked.
    pub fn add_work(&mut self, work: Real) {
        if self.started {
            self.external_work += work;
        }
    }

    /// Energy put in: initial plus external work.
    pub fn input(&self) -> Real {
        self.initial + self.external_work
    }

    /// Energy accounted for: kinetic + stored + dissipated.
    pub fn accounted(&self) -> Real {
        self.kinetic + self.strain + self.damping + self.friction + self.bond_fracture
    }

    /// Relative balance error |input − accounted| / max(|input|, |accounted|) (0 when both are 0).
    pub fn balance_error(&self) -> Real {
        let a = self.input();
        let b = self.accounted();
        let scale = a.abs().max(b.abs());
        if scale == 0.0 {
            0.0
        } else {
            (a - b).abs() / scale
        }
    }
}
