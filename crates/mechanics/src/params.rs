//! Mechanical parameters (Table 1 defaults, MODEL §2–3).
//!
//! Every field states its unit and default; the scenario file embeds these structs directly, so
//! the docs here are the reference of `docs/scenarios.md`.

use serde::{Deserialize, Serialize};

/// The micro-parameters of the bonded-particle rock (paper Table 1, MODEL §2–3).
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct MaterialParameters {
    /// Grain density ρ, kg/m³. Default 2630 (Table 1).
    pub density: f64,
    /// Modulus E of contacts and bonds, Pa: k_n = K_nb = E·D·t/L (MODEL §2). Default 45e9 (Table 1).
    pub youngs_modulus_pa: f64,
    /// Shear-to-normal stiffness ratio k_s/k_n for contacts and bonds. Default 0.4 (Table 1).
    pub stiffness_ratio: f64,
    /// Bond tensile strength σ_c, Pa. Default 11.5e6 (Table 1).
    pub bond_tensile_strength_pa: f64,
    /// Bond shear strength τ_c, Pa. Default 110e6 (Table 1).
    pub bond_shear_strength_pa: f64,
    /// Contact friction coefficient μ_f. Default 0.25 (Table 1).
    pub friction: f64,
    /// The bond law. Default `damage` (MODEL §3).
    pub bond_law: BondLaw,
    /// Moment contribution factor β̄ ∈ [0, 1] of the bond moment to the tensile stress
    /// σ = F_n/A + β̄|M|(D/2)/I and to the normal strain of Eq. 6 (PFC's `pb_mcf`). Default 1
    /// (MODEL §3 as printed); the calibrated scenes use a smaller value, docs/calibration.md.
    pub bond_moment_factor: f64,
    /// Brittle–ductile degradation parameter n_d of Eq. 15, 1/MPa. Default 0.02 (MODEL §3.3,
    /// *calibrated* in docs/calibration.md).
    pub degradation_n_d_per_mpa: f64,
    /// Where σ3 of Eq. 15 comes from. Default `local_stress` (MODEL §3.3).
    pub confinement: ConfinementSource,
    /// Extra gap coefficient K_gap of Eq. 12 given to a pair whose bond broke during a thermal
    /// phase (a thermal crack), dimensionless (gap = K_gap (r_i + r_j)). Default 0.002 (MODEL
    /// §3.6, *calibrated* against Fig. 4 in docs/calibration.md).
    pub extra_gap_coefficient: f64,
}

impl Default for MaterialParameters {
    fn default() -> Self {
        Self {
            density: 2630.0,
            youngs_modulus_pa: 45e9,
            stiffness_ratio: 0.4,
            bond_tensile_strength_pa: 11.5e6,
            bond_shear_strength_pa: 110e6,
            friction: 0.25,
            bond_law: BondLaw::Damage,
            bond_moment_factor: 1.0,
            degradation_n_d_per_mpa: 0.02,
            confinement: ConfinementSource::LocalStress,
            extra_gap_coefficient: 0.002,
        }
    }
}

/// Which bond law the parallel bonds follow.
#[derive(Clone, Copy, Debug, Serialize, Deserialize, PartialEq, Eq, Default)]
#[serde(rename_all = "snake_case")]
pub enum BondLaw {
    /// The damage, softening and brittle–ductile law of MODEL §3 (Eq. 6–7, 13–15).
    #[default]
    Damage,
    /// The classical brittle parallel bond: elastic until σ ≥ σ_c or τ ≥ τ_c, then removed.
    Brittle,
}

/// Source of σ3 in the degradation index γ_d = exp(−n_d σ3) (Eq. 15).
#[derive(Clone, Copy, Debug, Serialize, Deserialize, PartialEq)]
#[serde(rename_all = "snake_case")]
pub enum ConfinementSource {
    /// The minor principal compressive stress at the bond: the mean of the two particles'
    /// stress tensors, clamped ≥ 0 (MODEL §3.3).
    LocalStress,
    /// A fixed, applied confining pressure in MPa (for checks).
    AppliedMpa(f64),
}

/// How kinetic energy is dissipated (MODEL §2).
#[derive(Clone, Copy, Debug, Serialize, Deserialize, PartialEq)]
#[serde(rename_all = "snake_case")]
pub enum DampingModel {
    /// No damping (for energy-conservation checks).
    None,
    /// The paper's viscous dashpots at every contact and bond (Eq. 4–5) with damping ratio β:
    /// C = 2β√(k m_c). The paper uses β = 1.
    Viscous {
        /// Damping ratio β.
        ratio: f64,
    },
    /// PFC local damping: F_d = −α |F| sign(v) per degree of freedom, α typically 0.7.
    Local {
        /// Coefficient α in [0, 1).
        coefficient: f64,
    },
}

impl Default for DampingModel {
    fn default() -> Self {
        DampingModel::Local { coefficient: 0.7 }
    }
}

impl DampingModel {
    /// The viscous damping ratio β that limits the time step (0 unless viscous).
    pub fn viscous_ratio(&self) -> f64 {
        match *self {
            DampingModel::Viscous { ratio } => ratio,
            _ => 0.0,
        }
    }
}

/// Parameters of the time integration.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct IntegrationParameters {
    /// dt = safety × the computed stable step; must lie in (0, 1]. Default 0.8.
    pub safety_factor: f64,
    /// Mass (and inertia) scaling factor ≥ 1 for quasi-static scenes; dt grows as its square root.
    /// Never used where a clock drives fluid or heat (MODEL §2). Default 1 (off).
    pub density_scaling: f64,
    /// Damping model. Default `local(coefficient: 0.7)`.
    pub damping: DampingModel,
    /// Verlet skin of the neighbour list as a fraction of the minimum radius. Default 0.4.
    pub verlet_skin: f64,
    /// Broad phase of the neighbour search. Default `cell_list` (the faster one in whole-run
    /// time, docs/ARCHITECTURE.md).
    pub broad_phase: hotfrac_neighbors::BroadPhaseKind,
    /// Recompute the stable step every this many steps (contacts change it). Default 1000.
    pub dt_update_interval: u64,
}

impl Default for IntegrationParameters {
    fn default() -> Self {
        Self {
            safety_factor: 0.8,
            density_scaling: 1.0,
            damping: DampingModel::default(),
            verlet_skin: 0.4,
            broad_phase: hotfrac_neighbors::BroadPhaseKind::default(),
            dt_update_interval: 1000,
        }
    }
}
