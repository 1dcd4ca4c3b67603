//! # hotfrac-scenario
//!
//! The data model of a scene: the specimen and its packing, the material, the time
//! integration, the lab test and its loading, the stop conditions and what to record. Plain
//! serde types with `deny_unknown_fields`; every field documents its unit and default (the
//! reference of `docs/scenarios.md`). Reading a file (RON) lives in `hotfrac-io`; here are only
//! the types and their semantic validation.
//!
//! ```
//! use hotfrac_scenario::*;
//! let s = Scenario::default();
//! assert!(s.validate().is_ok());
//! assert_eq!(s.material.youngs_modulus_pa, 45e9); // Table 1
//! ```

use hotfrac_mechanics::{IntegrationParameters, MaterialParameters};
use serde::{Deserialize, Serialize};

/// A whole scene.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct Scenario {
    /// Name used in outputs. Default `"scene"`.
    pub name: String,
    /// Seed of every random choice (MODEL §0). Default 1.
    pub seed: u64,
    /// The specimen.
    pub specimen: Specimen,
    /// The rock's micro-parameters (Table 1 defaults).
    pub material: MaterialParameters,
    /// Time integration, damping and neighbour search.
    pub integration: IntegrationParameters,
    /// The lab test.
    pub test: LabTest,
    /// When to stop.
    pub stop: StopConditions,
    /// What to record.
    pub record: RecordSettings,
    /// Heat: conduction and the temperature laws of the rock (MODEL §4, §6). Default none: a
    /// scene without heat carries no thermal state at all.
    pub heat: Option<HeatSettings>,
    /// A thermal treatment (heat, soak, cool) run before the lab test (MODEL §6, paper §4).
    /// Needs `heat`. Default none.
    pub treatment: Option<Treatment>,
}

impl Default for Scenario {
    fn default() -> Self {
        Self {
            name: "scene".into(),
            seed: 1,
            specimen: Specimen::default(),
            material: MaterialParameters::default(),
            integration: IntegrationParameters::default(),
            test: LabTest::default(),
            stop: StopConditions::default(),
            record: RecordSettings::default(),
            heat: None,
            treatment: None,
        }
    }
}

/// The specimen: size and packing.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct Specimen {
    /// Width, m. Default 0.05.
    pub width_m: f64,
    /// Height, m. Default 0.1.
    pub height_m: f64,
    /// How the discs are made. Default `random(...)` with its defaults.
    pub packing: PackingSource,
    /// Relative gap tolerance of the bond rule: a bond is installed where the gap is below
    /// this × the pair's mean radius. Default 1e-3.
    pub bond_gap_tolerance: f64,
    /// If set, the packed specimen is saved to this path (JSON, relative to the scenario file)
    /// so later scenes can load it with `file(path: ...)`. Default none.
    pub save_packing: Option<String>,
}

impl Default for Specimen {
    fn default() -> Self {
        Self {
            width_m: 0.05,
            height_m: 0.1,
            packing: PackingSource::Random(RandomPacking::default()),
            bond_gap_tolerance: 1e-3,
            save_packing: None,
        }
    }
}

/// Where the discs come from (MODEL §1).
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(rename_all = "snake_case")]
pub enum PackingSource {
    /// PFC-style random dense packing.
    Random(RandomPacking),
    /// A regular hexagonal lattice of equal discs.
    Hexagonal(HexagonalPacking),
    /// A packing saved by hotfrac (`save_packing`).
    File(PackingFile),
    /// A plain text table, one `x y r` line per disc (metres), e.g. exported from another DEM
    /// code; bonds are installed by the same gap rule.
    Table(PackingFile),
}

/// Parameters of the random dense packing (MODEL §1).
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct RandomPacking {
    /// Minimum radius R_min, m. Default 4e-4 (the calibrated resolution, docs/calibration.md).
    pub r_min_m: f64,
    /// R_max/R_min. Default 1.66 (MODEL §1).
    pub radius_ratio: f64,
    /// Target porosity of the disc packing. Default 0.16 (a dense 2D packing, paper §2.4.1).
    pub target_porosity: f64,
    /// Isotropic stress the packing is relaxed to before bonding, Pa. Default 1e6.
    pub isotropic_stress_pa: f64,
}

impl Default for RandomPacking {
    fn default() -> Self {
        Self {
            r_min_m: 4e-4,
            radius_ratio: 1.66,
            target_porosity: 0.16,
            isotropic_stress_pa: 1e6,
        }
    }
}

/// A hexagonal lattice.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct HexagonalPacking {
    /// Disc radius, m. Default 5e-4.
    pub radius_m: f64,
}

impl Default for HexagonalPacking {
    fn default() -> Self {
        Self { radius_m: 5e-4 }
    }
}

/// A packing file.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq, Default)]
#[serde(deny_unknown_fields, default)]
pub struct PackingFile {
    /// Path, relative to the scenario file. No default (required).
    pub path: String,
}

/// The lab test (MODEL §8, paper §3–4).
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(rename_all = "snake_case")]
pub enum LabTest {
    /// Uniaxial compression: bottom wall fixed, top wall moving down, no lateral walls.
    UniaxialCompression(Loading),
    /// Biaxial compression: lateral walls servo-controlled at σ3, then axial loading.
    BiaxialCompression(Biaxial),
    /// Direct tension: grips (bands of particles at top and bottom) pulled apart.
    DirectTension(Tension),
    /// Heat conduction only (paper Fig. 3): a bottom band held hot, no thermal expansion, the
    /// model conductivity measured by Eq. 30. Needs `heat`.
    Conductivity(Conductivity),
}

impl Default for LabTest {
    fn default() -> Self {
        LabTest::UniaxialCompression(Loading::default())
    }
}

impl LabTest {
    /// Short name used in outputs.
    pub fn kind(&self) -> &'static str {
        match self {
            LabTest::UniaxialCompression(_) => "uniaxial_compression",
            LabTest::BiaxialCompression(_) => "biaxial_compression",
            LabTest::DirectTension(_) => "direct_tension",
            LabTest::Conductivity(_) => "conductivity",
        }
    }
}

/// Axial loading by a moving wall.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct Loading {
    /// Speed of the loading wall, m/s. Default 0.05 (paper §3).
    pub velocity_m_s: f64,
    /// Steps the specimen relaxes after the lateral walls are removed, before loading.
    /// Default 2000.
    pub settle_steps: u64,
}

impl Default for Loading {
    fn default() -> Self {
        Self {
            velocity_m_s: 0.05,
            settle_steps: 2000,
        }
    }
}

/// A biaxial test.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct Biaxial {
    /// Confining stress σ3 held by the servo-controlled lateral walls, MPa. Default 10.
    pub confining_mpa: f64,
    /// Speed of the loading wall, m/s. Default 0.05.
    pub velocity_m_s: f64,
    /// Maximum steps of the isotropic consolidation to σ3 before loading. Default 20000.
    pub consolidation_steps: u64,
    /// Consolidation ends when every wall stress is within this fraction of σ3. Default 0.02.
    pub consolidation_tolerance: f64,
}

impl Default for Biaxial {
    fn default() -> Self {
        Self {
            confining_mpa: 10.0,
            velocity_m_s: 0.05,
            consolidation_steps: 20_000,
            consolidation_tolerance: 0.02,
        }
    }
}

/// A direct tension test.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct Tension {
    /// Speed at which the top grip moves up, m/s (the bottom grip is fixed). Default 0.005
    /// (faster grips break the 50 × 100 mm specimen at two heights, docs/calibration.md).
    pub velocity_m_s: f64,
    /// Height of each grip band as a fraction of the specimen height. Default 0.08.
    pub grip_fraction: f64,
}

impl Default for Tension {
    fn default() -> Self {
        Self {
            velocity_m_s: 0.005,
            grip_fraction: 0.08,
        }
    }
}

/// The conductivity test of paper Fig. 3.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct Conductivity {
    /// Temperature of the held bottom band, °C. Default 100 (paper §3).
    pub hot_c: f64,
    /// Initial temperature of the rest, °C. Default 25.
    pub initial_c: f64,
    /// Height of the held bottom band as a fraction of the specimen height. Default 0.05.
    pub hot_band_fraction: f64,
    /// Real time the heat flows, s. Default 60.
    pub duration_s: f64,
    /// Number of horizontal layers over which Eq. 30 is measured (between the hot band and
    /// the top). Default 10.
    pub layers: u32,
}

impl Default for Conductivity {
    fn default() -> Self {
        Self {
            hot_c: 100.0,
            initial_c: 25.0,
            hot_band_fraction: 0.05,
            duration_s: 60.0,
            layers: 10,
        }
    }
}

/// Distribution of the per-particle thermal expansion coefficient α_i at room temperature
/// (MODEL §4), 1/K.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(rename_all = "snake_case")]
pub enum ExpansionDistribution {
    /// Uniform in [min, max].
    Uniform {
        /// Lower bound, 1/K.
        min: f64,
        /// Upper bound, 1/K.
        max: f64,
    },
    /// Normal (mean, sd) truncated to [min, max] (resampled until inside).
    TruncatedNormal {
        /// Mean, 1/K.
        mean: f64,
        /// Standard deviation, 1/K.
        sd: f64,
        /// Lower bound, 1/K.
        min: f64,
        /// Upper bound, 1/K.
        max: f64,
    },
}

impl Default for ExpansionDistribution {
    fn default() -> Self {
        // Table 4's min/mean/max; the spread is *calibrated* against Fig. 4 and Fig. 5
        // (docs/calibration.md, issue 9: 1.5e-6 gives fig5's 2 % thermal cracks at 800 °C).
        ExpansionDistribution::TruncatedNormal {
            mean: 3e-6,
            sd: 1.5e-6,
            min: 1e-7,
            max: 6e-6,
        }
    }
}

/// Heat conduction and the temperature laws of the rock (MODEL §4, §6).
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct HeatSettings {
    /// Thermal conductivity k_t of Eq. 23, W/(m·K). Default 2.5 (*calibrated*: a random
    /// packing conducts about 1.43 × its input, so 2.5 gives the model conductivity 3.5–3.6
    /// W/(m·K) of the paper's 3.0, docs/calibration.md).
    pub conductivity_w_mk: f64,
    /// Specific heat capacity of the grains c_g, J/(kg·K). Default 920 (Table 1).
    pub specific_heat_j_kgk: f64,
    /// Explicit heat step = this × the computed stable step, 0 < s ≤ 1. Default 0.9.
    pub safety_factor: f64,
    /// Per-particle α_i at room temperature. Default truncated normal (mean 3e-6, sd 1.5e-6,
    /// min 1e-7, max 6e-6 1/K; the spread is *calibrated*, docs/calibration.md).
    pub expansion: ExpansionDistribution,
    /// k_t of Eq. 11: α̃ = α + k_t (T − T_th) above T_th, 1/K². Default 0.75e-8 (MODEL §4).
    pub expansion_slope_per_k2: f64,
    /// γ_T1 of Eq. 9 (bond strength gain per °C up to T_th), 1/K. Default 0.0005.
    pub strength_gain_per_k: f64,
    /// γ_T2 of Eq. 10 (contact stiffness loss per °C above T_th), 1/K. Default 0.003
    /// (*calibrated*, docs/calibration.md).
    pub stiffness_loss_per_k: f64,
    /// Threshold temperature T_th of Eq. 9–11, °C. Default 300.
    pub threshold_c: f64,
    /// Time integration of the heat: `explicit` (forward Euler at `safety_factor` × the stable
    /// step) or `implicit(max_step_s: .., tolerance: ..)` (backward Euler solved by conjugate
    /// gradients; unconditionally stable, exact for quasi-steady ramps). Default `explicit`.
    pub scheme: hotfrac_heat::HeatScheme,
}

impl Default for HeatSettings {
    fn default() -> Self {
        Self {
            conductivity_w_mk: 2.5,
            specific_heat_j_kgk: 920.0,
            safety_factor: 0.9,
            expansion: ExpansionDistribution::default(),
            expansion_slope_per_k2: 0.75e-8,
            strength_gain_per_k: 0.0005,
            stiffness_loss_per_k: 0.003,
            threshold_c: 300.0,
            scheme: hotfrac_heat::HeatScheme::Explicit,
        }
    }
}

/// A furnace treatment: heat the specimen's outer particles from 25 °C to `target_c` at
/// `rate_c_per_min`, soak until the specimen is uniform, cool back to 25 °C at the same rate
/// (MODEL §6). The thermal clock runs in real time; after every `increment_c` of furnace
/// temperature the mechanics relax to `relax_tolerance`.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct Treatment {
    /// Target temperature, °C. Default 600.
    pub target_c: f64,
    /// Heating and cooling rate, °C/min (a real rate). Default 0.45 (paper §4).
    pub rate_c_per_min: f64,
    /// Cool back to 25 °C after the soak. Default true.
    pub cool: bool,
    /// Soak ends when every particle is within this of the furnace temperature, °C.
    /// Default 0.5.
    pub soak_tolerance_c: f64,
    /// Furnace temperature increment between mechanical relaxations, °C. Default 10.
    pub increment_c: f64,
    /// A relaxation ends when the unbalanced-force ratio (mean |resultant force| over mean
    /// pair-force magnitude) is below this. Default 1e-3.
    pub relax_tolerance: f64,
    /// Step limit of one relaxation (an increment that hits it is reported). Default 20000.
    pub relax_max_steps: u64,
}

impl Default for Treatment {
    fn default() -> Self {
        Self {
            target_c: 600.0,
            rate_c_per_min: 0.45,
            cool: true,
            soak_tolerance_c: 0.5,
            increment_c: 10.0,
            relax_tolerance: 1e-3,
            relax_max_steps: 20_000,
        }
    }
}

/// When a run stops (the first condition met).
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct StopConditions {
    /// Stop once the stress has fallen below this fraction of the peak after the peak.
    /// Default 0.7.
    pub post_peak_fraction: f64,
    /// Stop at this axial strain (wall based, |strain|). Default 0.02.
    pub max_strain: f64,
    /// Stop after this many mechanical steps of loading. Default 5,000,000.
    pub max_steps: u64,
    /// The post-peak rule only counts peaks reached beyond this axial strain (wall based), so
    /// that the seating of a treated, rough specimen on the walls is not taken for failure.
    /// Default 0.
    pub post_peak_min_strain: f64,
}

impl Default for StopConditions {
    fn default() -> Self {
        Self {
            post_peak_fraction: 0.7,
            max_strain: 0.02,
            max_steps: 5_000_000,
            post_peak_min_strain: 0.0,
        }
    }
}

/// What to record and how often.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct RecordSettings {
    /// Measure and record a row of the scalar series every this many steps. Default 200.
    pub every_steps: u64,
    /// Store a particle snapshot every this many recorded rows (the initial, peak and final
    /// states are always stored). Default 25.
    pub frame_every_rows: u32,
}

impl Default for RecordSettings {
    fn default() -> Self {
        Self {
            every_steps: 200,
            frame_every_rows: 25,
        }
    }
}

/// A semantic error: which field, what was given, what is allowed.
#[derive(Clone, Debug, PartialEq)]
pub struct FieldError {
    /// Dotted path of the field, e.g. `specimen.width_m`.
    pub field: String,
    /// The value given.
    pub value: String,
    /// What would be accepted.
    pub allowed: String,
}

impl std::fmt::Display for FieldError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "field `{}` = {} is not allowed: {}",
            self.field, self.value, self.allowed
        )
    }
}

struct Checker(Vec<FieldError>);

impl Checker {
    fn check(&mut self, ok: bool, field: &str, value: impl std::fmt::Display, allowed: &str) {
        if !ok {
            self.0.push(FieldError {
                field: field.into(),
                value: value.to_string(),
                allowed: allowed.into(),
            });
        }
    }
    fn positive(&mut self, v: f64, field: &str) {
        self.check(v > 0.0 && v.is_finite(), field, v, "a finite number > 0");
    }
}

impl Scenario {
    /// Check every value for its allowed range. All problems are reported at once.
    pub fn validate(&self) -> Result<(), Vec<FieldError>> {
        let mut c = Checker(Vec::new());
        c.check(!self.name.is_empty(), "name", "\"\"", "a non-empty name");
        let sp = &self.specimen;
        c.positive(sp.width_m, "specimen.width_m");
        c.positive(sp.height_m, "specimen.height_m");
        c.check(
            sp.bond_gap_tolerance >= 0.0 && sp.bond_gap_tolerance < 0.5,
            "specimen.bond_gap_tolerance",
            sp.bond_gap_tolerance,
            "0 ≤ tolerance < 0.5",
        );
        match &sp.packing {
            PackingSource::Random(r) => {
                c.positive(r.r_min_m, "specimen.packing.random.r_min_m");
                c.check(
                    r.r_min_m < 0.2 * sp.width_m.min(sp.height_m),
                    "specimen.packing.random.r_min_m",
                    r.r_min_m,
                    "a radius below a fifth of the specimen's smaller side",
                );
                c.check(
                    (1.0..=5.0).contains(&r.radius_ratio),
                    "specimen.packing.random.radius_ratio",
                    r.radius_ratio,
                    "1 ≤ ratio ≤ 5",
                );
                c.check(
                    (0.1..=0.4).contains(&r.target_porosity),
                    "specimen.packing.random.target_porosity",
                    r.target_porosity,
                    "0.1 ≤ porosity ≤ 0.4 (2D disc packings)",
                );
                c.check(
                    r.isotropic_stress_pa >= 0.0 && r.isotropic_stress_pa <= 50e6,
                    "specimen.packing.random.isotropic_stress_pa",
                    r.isotropic_stress_pa,
                    "0 ≤ stress ≤ 5e7 Pa (a small stress, MODEL §1)",
                );
            }
            PackingSource::Hexagonal(h) => {
                c.positive(h.radius_m, "specimen.packing.hexagonal.radius_m");
            }
            PackingSource::File(f) | PackingSource::Table(f) => {
                c.check(
                    !f.path.is_empty(),
                    "specimen.packing.path",
                    "\"\"",
                    "a file path",
                );
            }
        }
        let m = &self.material;
        c.positive(m.density, "material.density");
        c.positive(m.youngs_modulus_pa, "material.youngs_modulus_pa");
        c.positive(m.stiffness_ratio, "material.stiffness_ratio");
        c.positive(
            m.bond_tensile_strength_pa,
            "material.bond_tensile_strength_pa",
        );
        c.positive(m.bond_shear_strength_pa, "material.bond_shear_strength_pa");
        c.check(
            m.friction >= 0.0 && m.friction.is_finite(),
            "material.friction",
            m.friction,
            "a finite coefficient ≥ 0",
        );
        c.check(
            (0.0..=1.0).contains(&m.bond_moment_factor),
            "material.bond_moment_factor",
            m.bond_moment_factor,
            "0 ≤ β̄ ≤ 1",
        );
        c.check(
            m.degradation_n_d_per_mpa >= 0.0,
            "material.degradation_n_d_per_mpa",
            m.degradation_n_d_per_mpa,
            "n_d ≥ 0 (1/MPa)",
        );
        c.check(
            (0.0..0.5).contains(&m.extra_gap_coefficient),
            "material.extra_gap_coefficient",
            m.extra_gap_coefficient,
            "0 ≤ K_gap < 0.5",
        );
        let ig = &self.integration;
        c.check(
            ig.safety_factor > 0.0 && ig.safety_factor <= 1.0,
            "integration.safety_factor",
            ig.safety_factor,
            "0 < safety_factor ≤ 1: the computed stable step is the largest allowed",
        );
        c.check(
            ig.density_scaling >= 1.0 && ig.density_scaling.is_finite(),
            "integration.density_scaling",
            ig.density_scaling,
            "a finite factor ≥ 1 (1 = off)",
        );
        c.check(
            ig.verlet_skin > 0.0 && ig.verlet_skin <= 2.0,
            "integration.verlet_skin",
            ig.verlet_skin,
            "0 < skin ≤ 2 (fraction of the minimum radius)",
        );
        match ig.damping {
            hotfrac_mechanics::DampingModel::Local { coefficient } => c.check(
                (0.0..1.0).contains(&coefficient),
                "integration.damping.local.coefficient",
                coefficient,
                "0 ≤ coefficient < 1",
            ),
            hotfrac_mechanics::DampingModel::Viscous { ratio } => c.check(
                (0.0..=10.0).contains(&ratio),
                "integration.damping.viscous.ratio",
                ratio,
                "0 ≤ β ≤ 10",
            ),
            hotfrac_mechanics::DampingModel::None => {}
        }
        match &self.test {
            LabTest::UniaxialCompression(l) => {
                c.positive(l.velocity_m_s, "test.uniaxial_compression.velocity_m_s")
            }
            LabTest::BiaxialCompression(b) => {
                c.positive(b.velocity_m_s, "test.biaxial_compression.velocity_m_s");
                c.check(
                    (0.0..=1000.0).contains(&b.confining_mpa),
                    "test.biaxial_compression.confining_mpa",
                    b.confining_mpa,
                    "0 ≤ σ3 ≤ 1000 MPa",
                );
                c.check(
                    b.consolidation_tolerance > 0.0 && b.consolidation_tolerance < 1.0,
                    "test.biaxial_compression.consolidation_tolerance",
                    b.consolidation_tolerance,
                    "0 < tolerance < 1",
                );
            }
            LabTest::DirectTension(t) => {
                c.positive(t.velocity_m_s, "test.direct_tension.velocity_m_s");
                c.check(
                    t.grip_fraction > 0.0 && t.grip_fraction < 0.4,
                    "test.direct_tension.grip_fraction",
                    t.grip_fraction,
                    "0 < fraction < 0.4",
                );
            }
            LabTest::Conductivity(_) => {}
        }
        if let LabTest::Conductivity(k) = &self.test {
            c.check(
                self.heat.is_some(),
                "heat",
                "none",
                "a `heat: (...)` section: the conductivity test needs heat settings",
            );
            c.check(
                k.hot_c.is_finite() && k.initial_c.is_finite(),
                "test.conductivity.hot_c",
                k.hot_c,
                "finite temperatures in °C",
            );
            c.check(
                k.hot_band_fraction > 0.0 && k.hot_band_fraction < 0.5,
                "test.conductivity.hot_band_fraction",
                k.hot_band_fraction,
                "0 < fraction < 0.5",
            );
            c.positive(k.duration_s, "test.conductivity.duration_s");
            c.check(
                (2..=100).contains(&k.layers),
                "test.conductivity.layers",
                k.layers,
                "2 ≤ layers ≤ 100",
            );
            c.check(
                self.treatment.is_none(),
                "treatment",
                "some",
                "none: a conductivity test has no thermal treatment",
            );
        }
        if let Some(h) = &self.heat {
            c.positive(h.conductivity_w_mk, "heat.conductivity_w_mk");
            c.positive(h.specific_heat_j_kgk, "heat.specific_heat_j_kgk");
            c.check(
                h.safety_factor > 0.0 && h.safety_factor <= 1.0,
                "heat.safety_factor",
                h.safety_factor,
                "0 < safety_factor ≤ 1: the computed stable heat step is the largest allowed",
            );
            match h.expansion {
                ExpansionDistribution::Uniform { min, max } => c.check(
                    min >= 0.0 && max >= min && max < 1e-3,
                    "heat.expansion.uniform",
                    format!("(min: {min}, max: {max})"),
                    "0 ≤ min ≤ max < 1e-3 (1/K)",
                ),
                ExpansionDistribution::TruncatedNormal { mean, sd, min, max } => c.check(
                    min >= 0.0
                        && max > min
                        && max < 1e-3
                        && sd >= 0.0
                        && mean >= min
                        && mean <= max,
                    "heat.expansion.truncated_normal",
                    format!("(mean: {mean}, sd: {sd}, min: {min}, max: {max})"),
                    "0 ≤ min ≤ mean ≤ max < 1e-3 and sd ≥ 0 (1/K)",
                ),
            }
            c.check(
                h.expansion_slope_per_k2 >= 0.0 && h.expansion_slope_per_k2 < 1e-6,
                "heat.expansion_slope_per_k2",
                h.expansion_slope_per_k2,
                "0 ≤ k_t < 1e-6 (1/K²)",
            );
            c.check(
                h.strength_gain_per_k >= 0.0 && h.strength_gain_per_k < 0.01,
                "heat.strength_gain_per_k",
                h.strength_gain_per_k,
                "0 ≤ γ_T1 < 0.01 (1/K)",
            );
            c.check(
                h.stiffness_loss_per_k >= 0.0 && h.stiffness_loss_per_k < 0.01,
                "heat.stiffness_loss_per_k",
                h.stiffness_loss_per_k,
                "0 ≤ γ_T2 < 0.01 (1/K)",
            );
            if let Err(e) = h.scheme.validate() {
                c.check(
                    false,
                    "heat.scheme",
                    format!("{:?}", h.scheme),
                    &e.to_string(),
                );
            }
            c.check(
                (25.0..=2000.0).contains(&h.threshold_c),
                "heat.threshold_c",
                h.threshold_c,
                "25 ≤ T_th ≤ 2000 °C",
            );
        }
        if let Some(t) = &self.treatment {
            c.check(
                self.heat.is_some(),
                "treatment",
                "some",
                "a `heat: (...)` section as well: a treatment needs heat settings",
            );
            c.check(
                (25.0..=1200.0).contains(&t.target_c),
                "treatment.target_c",
                t.target_c,
                "25 ≤ target ≤ 1200 °C",
            );
            c.check(
                t.rate_c_per_min > 0.0 && t.rate_c_per_min <= 100.0,
                "treatment.rate_c_per_min",
                t.rate_c_per_min,
                "0 < rate ≤ 100 °C/min",
            );
            c.positive(t.soak_tolerance_c, "treatment.soak_tolerance_c");
            c.check(
                t.increment_c > 0.0 && t.increment_c <= 100.0,
                "treatment.increment_c",
                t.increment_c,
                "0 < increment ≤ 100 °C",
            );
            c.check(
                t.relax_tolerance > 0.0 && t.relax_tolerance < 1.0,
                "treatment.relax_tolerance",
                t.relax_tolerance,
                "0 < tolerance < 1",
            );
            c.check(
                t.relax_max_steps > 0,
                "treatment.relax_max_steps",
                t.relax_max_steps,
                "at least 1",
            );
        }
        let s = &self.stop;
        c.check(
            s.post_peak_fraction > 0.0 && s.post_peak_fraction < 1.0,
            "stop.post_peak_fraction",
            s.post_peak_fraction,
            "0 < fraction < 1",
        );
        c.positive(s.max_strain, "stop.max_strain");
        c.check(
            s.post_peak_min_strain >= 0.0 && s.post_peak_min_strain < s.max_strain,
            "stop.post_peak_min_strain",
            s.post_peak_min_strain,
            "0 ≤ strain < stop.max_strain",
        );
        c.check(s.max_steps > 0, "stop.max_steps", s.max_steps, "at least 1");
        c.check(
            self.record.every_steps > 0,
            "record.every_steps",
            self.record.every_steps,
            "at least 1",
        );
        if c.0.is_empty() {
            Ok(())
        } else {
            Err(c.0)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_validate_and_bad_values_are_named() {
        assert!(Scenario::default().validate().is_ok());
        let mut s = Scenario::default();
        s.specimen.width_m = -1.0;
        s.integration.safety_factor = 1.5;
        let e = s.validate().unwrap_err();
        let fields: Vec<&str> = e.iter().map(|e| e.field.as_str()).collect();
        assert!(fields.contains(&"specimen.width_m"), "{fields:?}");
        assert!(fields.contains(&"integration.safety_factor"), "{fields:?}");
        assert!(e[0].to_string().contains("is not allowed"));
    }

    /// The fields `validate` names for `s` (which must be invalid).
    fn failing_fields(s: &Scenario) -> Vec<String> {
        s.validate()
            .unwrap_err()
            .into_iter()
            .map(|e| e.field)
            .collect()
    }

    #[test]
    fn heat_sections_are_checked() {
        // A treatment or a conductivity test needs heat settings.
        let mut s = Scenario {
            treatment: Some(Treatment::default()),
            ..Default::default()
        };
        let fields = failing_fields(&s);
        assert_eq!(fields, ["treatment"]);
        s.heat = Some(HeatSettings::default());
        assert!(s.validate().is_ok());
        // Out-of-range heat values are named.
        if let Some(h) = &mut s.heat {
            h.safety_factor = 2.0;
            h.expansion = ExpansionDistribution::TruncatedNormal {
                mean: 7e-6,
                sd: 1e-6,
                min: 1e-7,
                max: 6e-6,
            };
        }
        if let Some(t) = &mut s.treatment {
            t.rate_c_per_min = 0.0;
        }
        let fields = failing_fields(&s);
        assert_eq!(
            fields,
            [
                "heat.safety_factor",
                "heat.expansion.truncated_normal",
                "treatment.rate_c_per_min"
            ]
        );
        let c = Scenario {
            test: LabTest::Conductivity(Conductivity::default()),
            ..Default::default()
        };
        let fields = failing_fields(&c);
        assert_eq!(fields, ["heat"]);
    }
}
