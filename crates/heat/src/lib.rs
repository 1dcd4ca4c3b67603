//! # hotfrac-heat
//!
//! Heat transfer between particles (MODEL §6, Eq. 23–24): conduction over bonds and contacts
//! through [`ConductionLinks`] with conductance G = k_t A_c / Δx ([`conductance`], Eq. 24),
//! particles held at a fixed or ramped temperature ([`Boundary`]), an explicit forward-Euler
//! [`HeatSolver`] with a Gershgorin bound of its stable step, deterministic at any thread count,
//! a [`HeatAccount`] of the heat balance and the conductivity measurement of Eq. 30
//! ([`layer_conductivity`]).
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
//! E_now = E_0 + Q_in to round-off ([`HeatAccount`]).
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
//! ```

pub mod analytic;
pub mod links;
pub mod measure;
pub mod params;
pub mod solver;
pub mod state;

pub use links::ConductionLinks;
pub use measure::{layer_conductivity, LayerConductivity};
pub use params::{conductance, ThermalParameters};
pub use solver::{HeatError, HeatSolver, StepReport, CHUNK};
pub use state::{Boundary, HeatAccount, HeatState};
