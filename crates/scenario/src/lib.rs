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

mod fluid;
pub use fluid::{Injection, InjectionSource, Permeability};

/// The fluid's thermal parameters (Table 4) of a scenario's `fluid` section, for the heat
/// crate's fluid exchange (Eq. 25–27): ρ_f, c_f, h and T_f as given there, and the particle-side
/// safety factor 0.9 of [`hotfrac_heat::FluidHeatParameters`].
pub fn fluid_heat(
    f: &hotfrac_hydraulics::HydraulicParameters,
) -> hotfrac_heat::FluidHeatParameters {
    hotfrac_heat::FluidHeatParameters {
        density_kg_m3: f.density_kg_m3,
        specific_heat_j_kgk: f.specific_heat_j_kgk,
        heat_transfer_w_m2k: f.heat_transfer_w_m2k,
        injection_temperature_c: f.injection_temperature_c,
        ..Default::default()
    }
}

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
    /// The fluid in the pores and cracks (MODEL §5). Needed by the `injection` and
    /// `permeability` tests; a scene without it carries no fluid state. Default none.
    pub fluid: Option<hotfrac_hydraulics::HydraulicParameters>,
    /// The test is meant to be dynamic: the loading wall may move faster than
    /// [`QUASI_STATIC_FRACTION`] (1e-3) × the rock's wave speed √(E/(ρ·density_scaling)), up to
    /// the wave speed itself. Without it such a speed is refused, because the stress is then not
    /// uniform over the specimen when it fails. Default false.
    pub dynamic_loading: bool,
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
            fluid: None,
            dynamic_loading: false,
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
    /// Injection into a central borehole under servo-controlled confinement (paper §5).
    /// Needs `fluid`.
    Injection(Injection),
    /// Constant-head permeability test (Eq. 29): pressures held top and bottom, rock frozen.
    /// Needs `fluid`.
    Permeability(Permeability),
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
            LabTest::Injection(_) => "injection",
            LabTest::Permeability(_) => "permeability",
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
    /// Which reading of Eq. 11 (MODEL §4): `additive` (α̃_i = α_i + k_t (T − T_th): every grain
    /// gains the same, no new mismatch) or `proportional` (α̃_i = α_i (1 + k'_t (T − T_th)) with
    /// k'_t = k_t / mean α_i: the same mean gain, but the grain-to-grain mismatch grows above
    /// T_th). Default `additive` (the calibrated set; the proportional reading is left to the
    /// thermal calibration, docs/calibration.md).
    pub expansion_reading: ExpansionReading,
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
            expansion_reading: ExpansionReading::Additive,
            strength_gain_per_k: 0.0005,
            stiffness_loss_per_k: 0.003,
            threshold_c: 300.0,
            scheme: hotfrac_heat::HeatScheme::Explicit,
        }
    }
}

/// The two readings of Eq. 11 that MODEL §4 allows.
#[derive(Clone, Copy, Debug, Default, Serialize, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum ExpansionReading {
    /// α̃_i = α_i + k_t (T − T_th) above T_th.
    #[default]
    Additive,
    /// α̃_i = α_i (1 + k'_t (T − T_th)) above T_th, k'_t = k_t / mean α_i.
    Proportional,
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
    /// Also write the particle snapshots, cracks and walls as a ParaView time series
    /// (`particles.pvd` with one VTK XML file per snapshot, `cracks.vtp`, `walls.vtp`; open it
    /// with `paraview OUT/particles.pvd`). Default false.
    pub vtk: bool,
}

impl Default for RecordSettings {
    fn default() -> Self {
        Self {
            every_steps: 200,
            frame_every_rows: 25,
            vtk: false,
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

/// Largest number of discs a specimen may hold, the limit of the random packing
/// (`hotfrac_packing::random::MAX_PARTICLES`; the two are checked equal in
/// `tests/tests/bad_scenarios.rs`). The same limit applies to hexagonal lattices.
pub const MAX_DISCS: f64 = 5e6;

/// A loading wall may move at most this fraction of the rock's bar-wave speed
/// c = √(E/(ρ·density_scaling)) unless the scenario sets `dynamic_loading: true`.
///
/// Why 1e-3: a wall at speed v strains the specimen by v/c during one transit of a wave
/// across it. Granite peaks at an axial strain of about 5e-3 (σ_c/E ≈ 200 MPa / 40 GPa), so at
/// v = 1e-3 c the stress wave crosses the specimen only about five times before the peak; at
/// higher speeds the stress is no longer uniform over the specimen when it fails and the test
/// measures inertia, not strength. The calibrated scenes load at 0.05 m/s ≈ 1.3e-5 c.
pub const QUASI_STATIC_FRACTION: f64 = 1e-3;

/// The smallest loading speed accepted, m/s (slower walls would not move a disc by a
/// measurable strain within any step budget `stop.max_steps` allows).
pub const MIN_VELOCITY_M_S: f64 = 1e-9;

/// A number printed in a short form with at most five significant digits: plain from 1e-3 to
/// 1e6 (`0.05`, `1.5`, `3750.8`), otherwise in scientific notation (`1e-320`, `1.8e19`,
/// `3.3333e-7`, `5e7`). Never hundreds of digits.
///
/// ```
/// use hotfrac_scenario::short_number;
/// assert_eq!(short_number(0.05), "0.05");
/// assert_eq!(short_number(1e-320), "1e-320");
/// assert_eq!(short_number(1.8e19), "1.8e19");
/// assert_eq!(short_number(3750.799), "3750.8");
/// assert_eq!(short_number(5e7), "5e7");
/// assert_eq!(short_number(-1.0), "-1");
/// assert_eq!(short_number(f64::NAN), "NaN");
/// ```
pub fn short_number(v: f64) -> String {
    if !v.is_finite() {
        return format!("{v}");
    }
    if v == 0.0 {
        return "0".into();
    }
    let trim = |t: String| -> String {
        if t.contains('.') {
            t.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            t
        }
    };
    // The shortest text that reads back as `v` (`1e-320` for 1e-320, although that is
    // stored as 9.99989e-321), if it has at most five significant digits.
    let digits = |t: &str| {
        t.split('e')
            .next()
            .unwrap_or("")
            .trim_start_matches('-')
            .replace('.', "")
            .trim_start_matches('0')
            .len()
    };
    let exp = v.abs().log10().floor();
    let shortest = if (-3.0..6.0).contains(&exp) {
        format!("{v}")
    } else {
        format!("{v:e}")
    };
    if digits(&shortest) <= 5 {
        return shortest;
    }
    if (-3.0..6.0).contains(&exp) {
        // Five significant digits.
        let decimals = (4.0 - exp).max(0.0) as usize;
        return trim(format!("{v:.decimals$}"));
    }
    let sci = format!("{v:.4e}");
    match sci.split_once('e') {
        Some((mant, e)) => format!("{}e{e}", trim(mant.to_string())),
        None => sci,
    }
}

/// A value shown in a [`FieldError`].
trait Shown {
    fn shown(&self) -> String;
}

impl Shown for f64 {
    fn shown(&self) -> String {
        short_number(*self)
    }
}

impl Shown for u64 {
    fn shown(&self) -> String {
        self.to_string()
    }
}

impl Shown for u32 {
    fn shown(&self) -> String {
        self.to_string()
    }
}

impl Shown for &str {
    fn shown(&self) -> String {
        (*self).to_string()
    }
}

impl Shown for String {
    fn shown(&self) -> String {
        self.clone()
    }
}

/// Whether `v` is finite and not subnormal (0 itself is allowed).
fn normal_or_zero(v: f64) -> bool {
    v.is_finite() && (v == 0.0 || v.abs() >= f64::MIN_POSITIVE)
}

struct Checker(Vec<FieldError>);

impl Checker {
    fn check(&mut self, ok: bool, field: &str, value: impl Shown, allowed: impl AsRef<str>) {
        if !ok {
            self.0.push(FieldError {
                field: field.into(),
                value: value.shown(),
                allowed: allowed.as_ref().into(),
            });
        }
    }

    /// A finite, normal number in [lo, hi]; a subnormal, infinite or NaN value is named as such.
    fn range(&mut self, v: f64, lo: f64, hi: f64, field: &str, allowed: impl AsRef<str>) {
        if !normal_or_zero(v) {
            let what = if v.is_nan() {
                "NaN"
            } else if v.is_infinite() {
                "infinite"
            } else {
                "subnormal (0 < |v| < 2.2e-308: too small to compute with)"
            };
            self.check(
                false,
                field,
                v,
                format!("{}; this value is {what}", allowed.as_ref()),
            );
        } else {
            self.check(v >= lo && v <= hi, field, v, allowed);
        }
    }

    /// A finite number > 0 that is not subnormal.
    fn positive(&mut self, v: f64, field: &str) {
        self.range(v, f64::MIN_POSITIVE, f64::MAX, field, "a finite number > 0");
    }
}

impl Scenario {
    /// The bar-wave speed c = √(E/(ρ·density_scaling)) of the rock's micro-modulus, m/s: the
    /// speed a loading wall is compared with ([`QUASI_STATIC_FRACTION`]).
    pub fn wave_speed_m_s(&self) -> f64 {
        (self.material.youngs_modulus_pa
            / (self.material.density * self.integration.density_scaling))
            .sqrt()
    }

    /// The loading wall's speed, m/s, if the test has one.
    pub fn loading_velocity_m_s(&self) -> Option<f64> {
        match &self.test {
            LabTest::UniaxialCompression(l) => Some(l.velocity_m_s),
            LabTest::BiaxialCompression(b) => Some(b.velocity_m_s),
            LabTest::DirectTension(t) => Some(t.velocity_m_s),
            LabTest::Conductivity(_) | LabTest::Injection(_) | LabTest::Permeability(_) => None,
        }
    }

    /// Estimated number of discs of a generated specimen: for a random packing the solid area
    /// (1 − porosity) × width × height over the mean disc area π R_min² (1 + k + k²)/3 of radii
    /// uniform in [R_min, k R_min] (the estimate of the packing itself); for a hexagonal
    /// lattice its rows × discs per row. `None` for packings read from files.
    pub fn estimated_discs(&self) -> Option<f64> {
        let sp = &self.specimen;
        match &sp.packing {
            PackingSource::Random(r) => {
                let k = r.radius_ratio;
                let mean_area =
                    std::f64::consts::PI * r.r_min_m * r.r_min_m * (1.0 + k + k * k) / 3.0;
                Some((1.0 - r.target_porosity) * sp.width_m * sp.height_m / mean_area)
            }
            PackingSource::Hexagonal(h) => {
                // The lattice of `hotfrac_packing::hex_lattice`: rows √3 r apart, every other
                // row shifted by r (and so one disc shorter when the width is tight).
                let r = h.radius_m;
                let eps = 1e-9;
                let count = |span: f64, pitch: f64| (span / pitch + eps).floor().max(-1.0) + 1.0;
                let rows = count(sp.height_m - 2.0 * r, 3f64.sqrt() * r);
                let even = count(sp.width_m - 2.0 * r, 2.0 * r);
                let odd = count(sp.width_m - 3.0 * r, 2.0 * r);
                Some((rows / 2.0).ceil() * even + (rows / 2.0).floor() * odd)
            }
            PackingSource::File(_) | PackingSource::Table(_) => None,
        }
    }

    /// Check every value for its allowed range, before anything is packed or run: every limit
    /// the packing, the mechanical world, the time step and the heat solver apply is checked
    /// here, so that `hotfrac check` refuses what `hotfrac run` would. Subnormal, infinite and
    /// NaN values and absurd magnitudes are refused. All problems are reported at once.
    pub fn validate(&self) -> Result<(), Vec<FieldError>> {
        let mut c = Checker(Vec::new());
        c.check(!self.name.is_empty(), "name", "\"\"", "a non-empty name");
        let sp = &self.specimen;
        c.range(
            sp.width_m,
            1e-4,
            1e3,
            "specimen.width_m",
            "1e-4 ≤ width ≤ 1e3 m (a finite number > 0)",
        );
        c.range(
            sp.height_m,
            1e-4,
            1e3,
            "specimen.height_m",
            "1e-4 ≤ height ≤ 1e3 m (a finite number > 0)",
        );
        let side = sp.width_m.min(sp.height_m);
        let sizes_ok = [sp.width_m, sp.height_m]
            .iter()
            .all(|v| normal_or_zero(*v) && (1e-4..=1e3).contains(v));
        c.range(
            sp.bond_gap_tolerance,
            0.0,
            0.5 - f64::EPSILON,
            "specimen.bond_gap_tolerance",
            "0 ≤ tolerance < 0.5",
        );
        let discs = self.estimated_discs();
        match &sp.packing {
            PackingSource::Random(r) => {
                let f = "specimen.packing.random.r_min_m";
                c.positive(r.r_min_m, f);
                c.range(
                    r.radius_ratio,
                    1.0,
                    5.0,
                    "specimen.packing.random.radius_ratio",
                    "1 ≤ ratio ≤ 5",
                );
                if sizes_ok && normal_or_zero(r.r_min_m) && r.r_min_m > 0.0 {
                    c.check(
                        4.0 * r.r_min_m * r.radius_ratio <= side,
                        f,
                        r.r_min_m,
                        format!(
                            "a radius whose largest disc (radius_ratio × r_min_m) has a diameter \
                             of at most half the specimen's smaller side: r_min_m ≤ {} m",
                            short_number(side / (4.0 * r.radius_ratio))
                        ),
                    );
                }
                c.range(
                    r.target_porosity,
                    0.1,
                    0.4,
                    "specimen.packing.random.target_porosity",
                    "0.1 ≤ porosity ≤ 0.4 (2D disc packings)",
                );
                let cap = 50e6_f64.min(0.01 * self.material.youngs_modulus_pa);
                c.range(
                    r.isotropic_stress_pa,
                    f64::MIN_POSITIVE,
                    cap,
                    "specimen.packing.random.isotropic_stress_pa",
                    format!(
                        "0 < stress ≤ {} Pa (a small stress, MODEL §1: at most 5e7 Pa and 1 % of \
                         material.youngs_modulus_pa, so that overlaps stay small)",
                        short_number(cap)
                    ),
                );
                if let (Some(n), true) = (discs, sizes_ok && normal_or_zero(r.r_min_m)) {
                    c.check(
                        n <= MAX_DISCS,
                        f,
                        r.r_min_m,
                        format!(
                            "a radius large enough that the specimen holds at most {} discs \
                             (this one would hold ≈ {})",
                            short_number(MAX_DISCS),
                            short_number(n)
                        ),
                    );
                }
            }
            PackingSource::Hexagonal(h) => {
                let f = "specimen.packing.hexagonal.radius_m";
                c.positive(h.radius_m, f);
                if sizes_ok && normal_or_zero(h.radius_m) && h.radius_m > 0.0 {
                    c.check(
                        2.0 * h.radius_m <= side,
                        f,
                        h.radius_m,
                        format!(
                            "a radius whose disc fits the specimen: radius_m ≤ {} m",
                            short_number(side / 2.0)
                        ),
                    );
                    if let (Some(n), true) = (discs, sizes_ok) {
                        c.check(
                            n <= MAX_DISCS,
                            f,
                            h.radius_m,
                            format!(
                                "a radius large enough that the specimen holds at most {} discs \
                                 (this one would hold ≈ {})",
                                short_number(MAX_DISCS),
                                short_number(n)
                            ),
                        );
                    }
                }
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
        c.range(
            m.density,
            10.0,
            1e5,
            "material.density",
            "10 ≤ ρ ≤ 1e5 kg/m³",
        );
        c.range(
            m.youngs_modulus_pa,
            1e5,
            1e13,
            "material.youngs_modulus_pa",
            "1e5 ≤ E ≤ 1e13 Pa",
        );
        c.range(
            m.stiffness_ratio,
            1e-3,
            10.0,
            "material.stiffness_ratio",
            "1e-3 ≤ k_s/k_n ≤ 10",
        );
        c.range(
            m.bond_tensile_strength_pa,
            1.0,
            1e11,
            "material.bond_tensile_strength_pa",
            "1 ≤ σ_c ≤ 1e11 Pa",
        );
        c.range(
            m.bond_shear_strength_pa,
            1.0,
            1e11,
            "material.bond_shear_strength_pa",
            "1 ≤ τ_c ≤ 1e11 Pa",
        );
        c.range(
            m.friction,
            0.0,
            10.0,
            "material.friction",
            "a finite coefficient, 0 ≤ μ_f ≤ 10",
        );
        c.range(
            m.bond_moment_factor,
            0.0,
            1.0,
            "material.bond_moment_factor",
            "0 ≤ β̄ ≤ 1",
        );
        c.range(
            m.degradation_n_d_per_mpa,
            0.0,
            100.0,
            "material.degradation_n_d_per_mpa",
            "0 ≤ n_d ≤ 100 (1/MPa)",
        );
        if let hotfrac_mechanics::ConfinementSource::AppliedMpa(p) = m.confinement {
            c.range(
                p,
                0.0,
                1000.0,
                "material.confinement.applied_mpa",
                "0 ≤ σ3 ≤ 1000 MPa",
            );
        }
        c.range(
            m.extra_gap_coefficient,
            0.0,
            0.5 - f64::EPSILON,
            "material.extra_gap_coefficient",
            "0 ≤ K_gap < 0.5",
        );
        let ig = &self.integration;
        c.range(
            ig.safety_factor,
            f64::MIN_POSITIVE,
            1.0,
            "integration.safety_factor",
            "0 < safety_factor ≤ 1: the computed stable step is the largest allowed",
        );
        c.range(
            ig.density_scaling,
            1.0,
            1e8,
            "integration.density_scaling",
            "a finite factor, 1 ≤ factor ≤ 1e8 (1 = off)",
        );
        c.range(
            ig.verlet_skin,
            1e-3,
            2.0,
            "integration.verlet_skin",
            "1e-3 ≤ skin ≤ 2 (fraction of the minimum radius)",
        );
        match ig.damping {
            hotfrac_mechanics::DampingModel::Local { coefficient } => c.range(
                coefficient,
                0.0,
                1.0 - f64::EPSILON,
                "integration.damping.local.coefficient",
                "0 ≤ coefficient < 1",
            ),
            hotfrac_mechanics::DampingModel::Viscous { ratio } => c.range(
                ratio,
                0.0,
                10.0,
                "integration.damping.viscous.ratio",
                "0 ≤ β ≤ 10",
            ),
            hotfrac_mechanics::DampingModel::None => {}
        }
        let steps_allowed = "at most 1e8 steps";
        match &self.test {
            LabTest::UniaxialCompression(l) => {
                self.check_velocity(&mut c, l.velocity_m_s, "test.uniaxial_compression");
                c.check(
                    l.settle_steps <= 100_000_000,
                    "test.uniaxial_compression.settle_steps",
                    l.settle_steps,
                    steps_allowed,
                );
            }
            LabTest::BiaxialCompression(b) => {
                self.check_velocity(&mut c, b.velocity_m_s, "test.biaxial_compression");
                c.range(
                    b.confining_mpa,
                    0.0,
                    1000.0,
                    "test.biaxial_compression.confining_mpa",
                    "0 ≤ σ3 ≤ 1000 MPa",
                );
                c.range(
                    b.consolidation_tolerance,
                    f64::MIN_POSITIVE,
                    1.0 - f64::EPSILON,
                    "test.biaxial_compression.consolidation_tolerance",
                    "0 < tolerance < 1",
                );
                c.check(
                    b.consolidation_steps <= 100_000_000,
                    "test.biaxial_compression.consolidation_steps",
                    b.consolidation_steps,
                    steps_allowed,
                );
            }
            LabTest::DirectTension(t) => {
                self.check_velocity(&mut c, t.velocity_m_s, "test.direct_tension");
                c.range(
                    t.grip_fraction,
                    f64::MIN_POSITIVE,
                    0.4 - f64::EPSILON,
                    "test.direct_tension.grip_fraction",
                    "0 < fraction < 0.4",
                );
            }
            LabTest::Conductivity(_) => {}
            LabTest::Injection(i) => i.validate(sp.width_m, sp.height_m, &mut c.0),
            LabTest::Permeability(k) => k.validate(&mut c.0),
        }
        if matches!(self.test, LabTest::Injection(_) | LabTest::Permeability(_)) {
            c.check(
                self.fluid.is_some(),
                "fluid",
                "none",
                "a `fluid: (...)` section: injection and permeability tests need a fluid",
            );
        }
        if let Some(f) = &self.fluid {
            if let Err(hotfrac_heat::HeatError::BadParameter {
                field,
                value,
                allowed,
            }) = fluid_heat(f).validate()
            {
                c.0.push(FieldError {
                    field: format!("fluid.{field}"),
                    value: format!("{value:e}"),
                    allowed: allowed.to_string(),
                });
            }
            if let Err(e) = f.validate() {
                let (field, value, allowed) = match &e {
                    hotfrac_hydraulics::HydraulicError::BadParameter {
                        field,
                        value,
                        allowed,
                    } => (
                        format!("fluid.{field}"),
                        format!("{value:e}"),
                        allowed.to_string(),
                    ),
                    other => ("fluid".to_string(), String::new(), other.to_string()),
                };
                c.0.push(FieldError {
                    field,
                    value,
                    allowed,
                });
            }
        }
        if let LabTest::Conductivity(k) = &self.test {
            c.check(
                self.heat.is_some(),
                "heat",
                "none",
                "a `heat: (...)` section: the conductivity test needs heat settings",
            );
            c.range(
                k.hot_c,
                -273.15,
                2000.0,
                "test.conductivity.hot_c",
                "−273.15 ≤ T ≤ 2000 °C",
            );
            c.range(
                k.initial_c,
                -273.15,
                2000.0,
                "test.conductivity.initial_c",
                "−273.15 ≤ T ≤ 2000 °C",
            );
            c.range(
                k.hot_band_fraction,
                f64::MIN_POSITIVE,
                0.5 - f64::EPSILON,
                "test.conductivity.hot_band_fraction",
                "0 < fraction < 0.5",
            );
            c.range(
                k.duration_s,
                f64::MIN_POSITIVE,
                1e6,
                "test.conductivity.duration_s",
                "0 < duration ≤ 1e6 s",
            );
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
            c.range(
                h.conductivity_w_mk,
                1e-3,
                1e3,
                "heat.conductivity_w_mk",
                "1e-3 ≤ k_t ≤ 1e3 W/(m·K)",
            );
            c.range(
                h.specific_heat_j_kgk,
                10.0,
                1e5,
                "heat.specific_heat_j_kgk",
                "10 ≤ c_g ≤ 1e5 J/(kg·K)",
            );
            c.range(
                h.safety_factor,
                f64::MIN_POSITIVE,
                1.0,
                "heat.safety_factor",
                "0 < safety_factor ≤ 1: the computed stable heat step is the largest allowed",
            );
            match h.expansion {
                ExpansionDistribution::Uniform { min, max } => c.check(
                    [min, max].iter().all(|v| normal_or_zero(*v))
                        && min >= 0.0
                        && max >= min
                        && max < 1e-3,
                    "heat.expansion.uniform",
                    format!("(min: {}, max: {})", short_number(min), short_number(max)),
                    "0 ≤ min ≤ max < 1e-3 (1/K), finite and not subnormal",
                ),
                ExpansionDistribution::TruncatedNormal { mean, sd, min, max } => c.check(
                    [mean, sd, min, max].iter().all(|v| normal_or_zero(*v))
                        && min >= 0.0
                        && max > min
                        && max < 1e-3
                        && sd >= 0.0
                        && mean >= min
                        && mean <= max,
                    "heat.expansion.truncated_normal",
                    format!(
                        "(mean: {}, sd: {}, min: {}, max: {})",
                        short_number(mean),
                        short_number(sd),
                        short_number(min),
                        short_number(max)
                    ),
                    "0 ≤ min ≤ mean ≤ max < 1e-3 and sd ≥ 0 (1/K), finite and not subnormal",
                ),
            }
            c.range(
                h.expansion_slope_per_k2,
                0.0,
                1e-6 * (1.0 - f64::EPSILON),
                "heat.expansion_slope_per_k2",
                "0 ≤ k_t < 1e-6 (1/K²)",
            );
            c.range(
                h.strength_gain_per_k,
                0.0,
                0.01 * (1.0 - f64::EPSILON),
                "heat.strength_gain_per_k",
                "0 ≤ γ_T1 < 0.01 (1/K)",
            );
            c.range(
                h.stiffness_loss_per_k,
                0.0,
                0.01 * (1.0 - f64::EPSILON),
                "heat.stiffness_loss_per_k",
                "0 ≤ γ_T2 < 0.01 (1/K)",
            );
            if let hotfrac_heat::HeatScheme::Implicit { max_step_s, .. } = h.scheme {
                c.range(
                    max_step_s,
                    1e-9,
                    1e7,
                    "heat.scheme.implicit.max_step_s",
                    "1e-9 ≤ max_step_s ≤ 1e7 s",
                );
            }
            if let Err(e) = h.scheme.validate() {
                c.check(
                    false,
                    "heat.scheme",
                    format!("{:?}", h.scheme),
                    e.to_string(),
                );
            }
            c.range(
                h.threshold_c,
                25.0,
                2000.0,
                "heat.threshold_c",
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
            c.range(
                t.target_c,
                25.0,
                1200.0,
                "treatment.target_c",
                "25 ≤ target ≤ 1200 °C",
            );
            c.range(
                t.rate_c_per_min,
                1e-6,
                100.0,
                "treatment.rate_c_per_min",
                "0 < rate ≤ 100 °C/min (at least 1e-6)",
            );
            c.range(
                t.soak_tolerance_c,
                1e-6,
                100.0,
                "treatment.soak_tolerance_c",
                "1e-6 ≤ tolerance ≤ 100 °C",
            );
            c.range(
                t.increment_c,
                1e-3,
                100.0,
                "treatment.increment_c",
                "0 < increment ≤ 100 °C (at least 1e-3)",
            );
            c.range(
                t.relax_tolerance,
                1e-12,
                1.0 - f64::EPSILON,
                "treatment.relax_tolerance",
                "0 < tolerance < 1 (at least 1e-12)",
            );
            c.check(
                (1..=100_000_000).contains(&t.relax_max_steps),
                "treatment.relax_max_steps",
                t.relax_max_steps,
                "1 ≤ steps ≤ 1e8",
            );
        }
        let s = &self.stop;
        c.range(
            s.post_peak_fraction,
            f64::MIN_POSITIVE,
            1.0 - f64::EPSILON,
            "stop.post_peak_fraction",
            "0 < fraction < 1",
        );
        c.range(
            s.max_strain,
            1e-9,
            0.5,
            "stop.max_strain",
            "1e-9 ≤ strain ≤ 0.5",
        );
        c.range(
            s.post_peak_min_strain,
            0.0,
            s.max_strain * (1.0 - f64::EPSILON),
            "stop.post_peak_min_strain",
            "0 ≤ strain < stop.max_strain",
        );
        c.check(
            (1..=10_000_000_000).contains(&s.max_steps),
            "stop.max_steps",
            s.max_steps,
            "1 ≤ steps ≤ 1e10",
        );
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

    /// The loading speed of `test.<kind>.velocity_m_s`: at least [`MIN_VELOCITY_M_S`], at most
    /// [`QUASI_STATIC_FRACTION`] × the wave speed (the wave speed itself with
    /// `dynamic_loading`).
    fn check_velocity(&self, c: &mut Checker, v: f64, test: &str) {
        let field = format!("{test}.velocity_m_s");
        let wave = self.wave_speed_m_s();
        if !wave.is_finite() || wave <= 0.0 {
            // The material is refused on its own fields; no limit can be stated.
            c.positive(v, &field);
            return;
        }
        let (limit, why) = if self.dynamic_loading {
            (
                wave,
                "the wave speed (a dynamic test, `dynamic_loading: true`)".to_string(),
            )
        } else {
            (
                QUASI_STATIC_FRACTION * wave,
                format!(
                    "{} × the wave speed (quasi-static; set `dynamic_loading: true` for a \
                     dynamic test)",
                    short_number(QUASI_STATIC_FRACTION)
                ),
            )
        };
        c.range(
            v,
            MIN_VELOCITY_M_S,
            limit,
            &field,
            format!(
                "{} ≤ v ≤ {} m/s: {why}; the wave speed √(E/(ρ·density_scaling)) of this rock is \
                 {} m/s",
                short_number(MIN_VELOCITY_M_S),
                short_number(limit),
                short_number(wave)
            ),
        );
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

    #[test]
    fn subnormal_and_absurd_magnitudes_are_refused_by_name_in_short_form() {
        type Setter = fn(&mut Scenario);
        let cases: [(&str, Setter); 6] = [
            ("specimen.width_m", |s| s.specimen.width_m = 1e26),
            ("material.density", |s| s.material.density = 1e-320),
            ("specimen.packing.random.r_min_m", |s| {
                s.specimen.packing = PackingSource::Random(RandomPacking {
                    r_min_m: 1e-320,
                    ..RandomPacking::default()
                })
            }),
            ("material.stiffness_ratio", |s| {
                s.material.stiffness_ratio = 1e-320
            }),
            ("material.youngs_modulus_pa", |s| {
                s.material.youngs_modulus_pa = 1e300
            }),
            ("test.uniaxial_compression.velocity_m_s", |s| {
                s.test = LabTest::UniaxialCompression(Loading {
                    velocity_m_s: 1.8e19,
                    settle_steps: 10,
                })
            }),
        ];
        for (field, set) in cases {
            let mut s = Scenario::default();
            set(&mut s);
            let e = s.validate().unwrap_err();
            assert_eq!(e.len(), 1, "{field}: {e:?}");
            assert_eq!(e[0].field, field);
            let msg = e[0].to_string();
            assert!(msg.len() < 400, "{msg}");
            assert!(e[0].value.len() <= 12, "{msg}");
        }
        let mut s = Scenario::default();
        s.material.density = 1e-320;
        assert!(s.validate().unwrap_err()[0].allowed.contains("subnormal"));
    }

    #[test]
    fn a_fast_loading_wall_needs_dynamic_loading() {
        let mut s = Scenario::default();
        let c = s.wave_speed_m_s();
        assert!((c - (45e9_f64 / 2630.0).sqrt()).abs() < 1e-9 * c);
        // Just below and above the quasi-static limit.
        s.test = LabTest::UniaxialCompression(Loading {
            velocity_m_s: 0.99 * QUASI_STATIC_FRACTION * c,
            settle_steps: 10,
        });
        assert!(s.validate().is_ok());
        s.test = LabTest::UniaxialCompression(Loading {
            velocity_m_s: 1.01 * QUASI_STATIC_FRACTION * c,
            settle_steps: 10,
        });
        let e = s.validate().unwrap_err();
        assert!(e[0].allowed.contains("dynamic_loading"), "{}", e[0]);
        s.dynamic_loading = true;
        assert!(s.validate().is_ok());
        // Even a dynamic test stays below the wave speed.
        s.test = LabTest::UniaxialCompression(Loading {
            velocity_m_s: 1.01 * c,
            settle_steps: 10,
        });
        assert!(s.validate().is_err());
        // Density scaling slows the waves and lowers the limit.
        let mut q = Scenario::default();
        q.integration.density_scaling = 100.0;
        q.test = LabTest::UniaxialCompression(Loading {
            velocity_m_s: 0.2 * QUASI_STATIC_FRACTION * c,
            settle_steps: 10,
        });
        assert!(q.validate().is_err());
    }

    #[test]
    fn limits_of_the_packing_are_checked_up_front() {
        let mut s = Scenario::default();
        s.specimen.packing = PackingSource::Random(RandomPacking {
            isotropic_stress_pa: 0.0,
            ..RandomPacking::default()
        });
        assert_eq!(
            failing_fields(&s),
            ["specimen.packing.random.isotropic_stress_pa"]
        );
        // The largest disc must fit a quarter of the smaller side (the packing's rule).
        s.specimen.packing = PackingSource::Random(RandomPacking {
            r_min_m: 0.05 / (4.0 * 1.66) * 1.01,
            ..RandomPacking::default()
        });
        assert_eq!(failing_fields(&s), ["specimen.packing.random.r_min_m"]);
        // Too many discs.
        s.specimen.packing = PackingSource::Random(RandomPacking {
            r_min_m: 1e-5,
            ..RandomPacking::default()
        });
        let e = s.validate().unwrap_err();
        assert_eq!(e[0].field, "specimen.packing.random.r_min_m");
        assert!(e[0].allowed.contains("5e6 discs"), "{}", e[0]);
        // A hexagonal disc larger than the specimen (the lattice would panic).
        s.specimen.packing = PackingSource::Hexagonal(HexagonalPacking { radius_m: 0.03 });
        assert_eq!(failing_fields(&s), ["specimen.packing.hexagonal.radius_m"]);
        // NaN is named as such.
        s.specimen.packing = Specimen::default().packing;
        s.material.friction = f64::NAN;
        let e = s.validate().unwrap_err();
        assert!(e[0].allowed.contains("NaN"), "{}", e[0]);
    }

    #[test]
    fn short_numbers_read_back_close_to_the_value() {
        for v in [
            0.05,
            1.5,
            2630.0,
            3750.799,
            1e-320,
            1.8e19,
            -1.0,
            5e7,
            1.0 / 3.0,
            1e-9,
        ] {
            let t = short_number(v);
            assert!(t.len() <= 11, "{t}");
            let back: f64 = t.parse().unwrap();
            assert!((back - v).abs() <= 1e-4 * v.abs(), "{v} → {t}");
        }
    }
}
