//! # hotfrac-heat
//!
//! Heat transfer between particles (MODEL §6, Eq. 23–24): conduction over bonds and contacts
//! through [`ConductionLinks`] with conductance G = k_t A_c / Δx ([`conductance`], Eq. 24),
//! particles held at a fixed or ramped temperature ([`Boundary`]), a [`HeatSolver`] stepping
//! explicitly (forward Euler, with a Gershgorin bound of its stable step) or implicitly
//! (backward Euler by preconditioned conjugate gradients, [`HeatScheme`]), deterministic at any
//! thread count,
//! a [`HeatAccount`] of the heat balance and the conductivity measurement of Eq. 30
//! ([`layer_conductivity`]).
//!
//! ## Time stepping: explicit or implicit
//! [`HeatSolver::advance_with`] takes a [`HeatScheme`]:
//!
//! - **Explicit** (forward Euler, the default, also [`HeatSolver::advance`]):
//!   T_i^{n+1} = T_i^n + (dt/C_i) Σ_j G_ij (T_j^n − T_i^n), stable only for dt ≤ 2/λ_max(C⁻¹L)
//!   (≈ C/(2G), a fraction of a second for mm grains), taken in sub-steps ≤ safety × that bound.
//!   One link pass and one gather per step. Use it for short durations and fast transients.
//! - **Implicit** (backward Euler, [`HeatSolver::step_implicit`]):
//!   (C_i/dt) (T_i^{n+1} − T_i^n) = Σ_j G_ij (T_j^{n+1} − T_i^{n+1}), i.e.
//!   (C/dt + L) T^{n+1} = (C/dt) T^n with prescribed particles as Dirichlet values at t^{n+1},
//!   solved by Jacobi-preconditioned conjugate gradients to a relative residual `tolerance`.
//!   Unconditionally stable and monotone (maximum principle) at any dt, first-order accurate,
//!   and exact for a quasi-steady profile under a linear ramp (T = a t + f(x)). A step costs
//!   tens to hundreds of matrix–vector products but may be 10²–10⁴ explicit steps long: use it
//!   to advance long furnace increments (hundreds to thousands of seconds), with `max_step_s`
//!   small against the time scales of the transients one wants resolved.
//!
//! Heat exchange with the fluid (Eq. 25–27: convection between domains and their particles,
//! advection through channels with the exact exponential of Eq. 27) is in [`fluid`], on plain
//! slices the coupler fills from the hydraulics.
//!
//! This crate knows nothing of forces, bonds as mechanical objects, fluid or files: the coupler
//! builds the links from the bonds and contacts and the capacities m_i c_g from the particles.
//!
//! ## Units
//! °C, seconds, J/K and W/K per metre of thickness (t = [`THICKNESS`](hotfrac_core::THICKNESS)
//! = 1 m), W/(m K) for conductivity.
//!
//! ## Heat balance
//! E = Σ C_i T_i over all particles; the boundary input Q_in books, for every prescribed
//! particle and step, its own change of stored heat plus the heat it gave its neighbours, so
//! E_now = E_0 + Q_in to round-off ([`HeatAccount`]). A backward-Euler step books the change of
//! stored heat of all particles, which equals that boundary flux up to the residual of its
//! inexact solve; the difference is reported separately ([`HeatAccount::solve_defect`],
//! [`StepReport::solve_defect`]).
//!
//! ## Determinism
//! Every sum runs in a fixed order over fixed chunks of [`CHUNK`] items (per-chunk partial sums
//! reduced in chunk order), so results are bit-identical at any rayon thread count.
//!
//! ```
//! use hotfrac_heat::*;
//! // A chain of 10 granite discs (r = 1 mm), bonded, the first held at 100 °C.
//! let params = ThermalParameters::default();
//! let r: f64 = 1e-3;
//! let mass = 2630.0 * std::f64::consts::PI * r * r; // kg per metre of thickness
//! let n = 10;
//! let mut state = HeatState::new(vec![25.0; n], vec![params.capacity(mass); n]);
//! state.set_boundary(0, Boundary::Fixed(100.0));
//! state.apply_boundaries();
//! let mut links = ConductionLinks::new();
//! for i in 0..n as u32 - 1 {
//!     links.push(i, i + 1, params.conductance(r, r, 2.0 * r, true));
//! }
//! let mut solver = HeatSolver::new();
//! let mut account = HeatAccount::new(&state);
//! let report = solver.advance(&mut state, &links, 60.0, &params, &mut account).unwrap();
//! assert!(report.dt <= params.safety_factor * solver.stable_step(&state, &links));
//! assert!((state.time - 60.0).abs() < 1e-12);
//! // Heat spreads from the hot end: temperatures fall monotonically along the chain.
//! assert!(state.temperature.windows(2).all(|w| w[0] > w[1]));
//! assert!(state.temperature[1] > 80.0 && state.temperature[n - 1] > 25.0);
//! // The heat that entered through the fixed particle is all there.
//! assert!(account.boundary_in > 0.0);
//! assert!(account.balance_error() < 1e-12);
//!
//! // The same 60 s in two backward-Euler steps of 30 s (≈ 24 explicit stable steps each).
//! let scheme = HeatScheme::Implicit { max_step_s: 30.0, tolerance: 1e-12 };
//! let mut implicit = HeatState::new(vec![25.0; n], vec![params.capacity(mass); n]);
//! implicit.set_boundary(0, Boundary::Fixed(100.0));
//! implicit.apply_boundaries();
//! let mut acc = HeatAccount::new(&implicit);
//! let rep = solver
//!     .advance_with(&mut implicit, &links, 60.0, &params, &scheme, &mut acc)
//!     .unwrap();
//! assert_eq!(rep.steps, 2);
//! assert!(rep.max_relative_residual < 1e-12 && acc.balance_error() < 1e-12);
//! // First order in dt: close to the explicit result, not equal to it.
//! for (a, b) in implicit.temperature.iter().zip(&state.temperature) {
//!     assert!((a - b).abs() < 5.0);
//! }
//! ```

pub mod analytic;
pub mod error;
pub mod fluid;
pub mod links;
pub mod measure;
pub mod params;
pub mod solver;
pub mod state;

pub use error::HeatError;
pub use fluid::{
    convect, stable_convection_step, Advector, Channels, DomainArcs, DomainHeat, ExchangeReport,
    FluidHeatAccount, FluidHeatParameters, FluidStep, Remap,
};
pub use links::ConductionLinks;
pub use measure::{layer_conductivity, LayerConductivity};
pub use params::{conductance, ThermalParameters};
pub use solver::{HeatScheme, HeatSolver, StepReport, CHUNK};
pub use state::{Boundary, HeatAccount, HeatState};
