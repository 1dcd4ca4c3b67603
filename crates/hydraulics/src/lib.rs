//! # hotfrac-hydraulics
//!
//! Fluid in the rock (MODEL §5; the channel–domain model of the paper's §2.3, Eq. 16–22): the
//! pores between particles are **domains**, the faces of the planar graph of closed particle
//! pairs ([`DomainSet`]); fluid flows between neighbouring domains through **channels**
//! (Poiseuille, Eq. 16, apertures by Eq. 17); each domain's pressure follows from its conserved
//! fluid volume (Eq. 18 integrated, with the assumed porosity of Eq. 21–22); pressures push the
//! particles (Eq. 19) and channel flow drags them (Eq. 20) ([`Hydraulics::add_forces`]).
//!
//! It sees the solid only as plain slices ([`HydraulicInput`]: positions, radii, pairs with their
//! kind and normal force or gap, walls, borehole), never the mechanics: the coupler fills the
//! input and adds the forces into the particles' external force. The network problem (CSR,
//! stable step, backward-Euler solve) is the one heat solves, from `hotfrac-network`.
//!
//! ## Units
//! m, s, Pa; volumes and flows per metre of thickness (t = [`THICKNESS`](hotfrac_core::THICKNESS)
//! = 1 m): m³/m for volumes, m³/s per m for flows, N/m for forces.
//!
//! ## Determinism
//! Domains are walked in vertex order, slots are reused lowest first, every sum runs in a fixed
//! order and the Cholesky solve runs sequentially: results depend on the input only.
//!
//! # See also
//! [`hydraulic_conductivity`] for Eq. 29; docs/hydraulics.md for the model choices and the
//! measured speed.

pub mod domains;
pub mod error;
pub mod flow;
pub mod input;
pub mod params;
pub mod perm;

pub use domains::{DomainSet, TopologyChange};
pub use error::HydraulicError;
pub use flow::{ChannelView, FluidAccount, FluidStepReport, Hydraulics};
pub use input::{Borehole, HydraulicInput, PairKind, PairView, WallBox};
pub use params::{BoreholeDrive, HydraulicParameters, Integrator, WallCondition, WallConditions};
pub use perm::{hydraulic_conductivity, GRAVITY};
