//! # hotfrac-mechanics
//!
//! Bonded-particle distinct element mechanics (MODEL §2–3): discs with linear frictional
//! contacts (Eq. 3), parallel bonds with damage, softening and the brittle–ductile transition
//! (Eq. 1, 2, 6, 7, 13–15; or the classical brittle bond), viscous dashpots (Eq. 4–5) or local
//! damping, leapfrog velocity-Verlet integration with a computed stable step, rigid walls with
//! velocity or servo control, per-particle stress tensors, crack records and an energy account.
//!
//! This crate knows nothing of fluid or heat: temperature reaches it only as radii
//! ([`ParticleSet::radius`]), contact-stiffness and bond-strength factors, and fluid only as
//! [`ParticleSet::external_force`].
//!
//! ```
//! use hotfrac_core::Vec2;
//! use hotfrac_mechanics::*;
//! // Two bonded discs pulled apart slowly by a prescribed grip.
//! let r = 1e-3;
//! let mut p = ParticleSet::new(vec![Vec2::ZERO, Vec2::new(2.0 * r, 0.0)], vec![r, r], 2630.0, 0.0);
//! p.motion[0] = Motion::Prescribed;
//! p.motion[1] = Motion::Prescribed;
//! p.vel[1] = Vec2::new(1e-3, 0.0);
//! let bonds = BondSet::new(&[(0, 1)], &[0.0], &p.pos, &p.rot);
//! let walls = WallSet::new([-1.0, -1.0, 1.0, 1.0], [WallControl::Absent; 4]);
//! let mut world = MechanicsWorld::new(p, bonds, walls, MaterialParameters::default(),
//!     IntegrationParameters::default()).unwrap();
//! let mut pipe = MechanicsPipeline::new(&world);
//! for _ in 0..100 { pipe.step(&mut world).unwrap(); }
//! // The bond pulls back on particle 1 (force towards −x).
//! assert!(world.particles.force[1].x < 0.0);
//! ```

pub mod bonds;
pub mod contacts;
pub mod energy;
pub mod geometry;
pub mod pair;
pub mod params;
pub mod particles;
mod sweep;
pub mod timestep;
pub mod walls;
pub mod world;

pub use bonds::{BondPlastic, BondSet, BondState};
pub use contacts::ContactSet;
pub use energy::EnergyAccount;
pub use params::{
    BondLaw, ConfinementSource, DampingModel, IntegrationParameters, MaterialParameters,
};
pub use particles::{Motion, ParticleSet};
pub use walls::{Side, Wall, WallControl, WallSet};
pub use world::{
    BreakCursor, Crack, MechanicsError, MechanicsPipeline, MechanicsWorld, NeighborMemo,
};
