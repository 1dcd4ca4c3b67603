//! The heat state of a scene and everything that advances it ([`ThermalRun`]): the heat
//! crate's state, network, solver and account, with the temperature laws of `thermo.rs`.

use crate::thermo::{build_links, capacities, ThermoLaws};
use hotfrac_core::record::{RecordClock, RecordPart, THERMAL};
use hotfrac_core::Real;
use hotfrac_heat::{
    ConductionLinks, HeatAccount, HeatScheme, HeatSolver, HeatState, ThermalParameters,
};
use hotfrac_mechanics::MechanicsWorld;
use hotfrac_scenario::HeatSettings;

/// The heat's record as a part of the run (for the observer's record callbacks): the
/// `thermal` record on the thermal clock.
pub const THERMAL_PART: RecordPart<'static> = RecordPart::Physics {
    name: THERMAL,
    clock: RecordClock::Thermal,
};

/// The heat state of a scene and everything that advances it.
#[derive(serde::Serialize, serde::Deserialize)]
pub struct ThermalRun {
    /// Temperature laws and α_i.
    pub laws: ThermoLaws,
    /// Temperatures, capacities and boundaries.
    pub state: HeatState,
    /// The conduction network.
    pub links: ConductionLinks,
    /// The explicit solver (workspaces and caches only: rebuilt, not kept in a checkpoint).
    #[serde(skip)]
    pub solver: HeatSolver,
    /// The heat account.
    pub account: HeatAccount,
    /// Conductivity, capacity and safety factor.
    pub params: ThermalParameters,
    /// Explicit or implicit stepping.
    pub scheme: HeatScheme,
}

impl ThermalRun {
    /// A uniform state at `initial_c` for `w`'s particles, with the network built from its
    /// current bonds and contacts.
    pub fn new(w: &MechanicsWorld, h: &HeatSettings, seed: u64, initial_c: Real) -> Self {
        let n = w.particles.len();
        let params = ThermalParameters {
            conductivity_w_mk: h.conductivity_w_mk,
            specific_heat_j_kgk: h.specific_heat_j_kgk,
            safety_factor: h.safety_factor,
        };
        let state = HeatState::new(vec![initial_c; n], capacities(w, h.specific_heat_j_kgk));
        let account = HeatAccount::new(&state);
        let mut links = ConductionLinks::default();
        build_links(w, h.conductivity_w_mk, &mut links);
        Self {
            laws: ThermoLaws::new(h, n, seed, initial_c),
            state,
            links,
            solver: HeatSolver::new(),
            account,
            params,
            scheme: h.scheme,
        }
    }

    /// Thermal diffusivity κ = k_t/(ρ c) of the input parameters, m²/s.
    pub fn diffusivity(&self, density: Real) -> Real {
        self.params.conductivity_w_mk / (density * self.params.specific_heat_j_kgk)
    }
}
