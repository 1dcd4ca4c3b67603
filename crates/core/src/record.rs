//! The in-memory record of a run: what the coupler measures and `hotfrac-io` writes.
//!
//! These are plain data types with no file format attached; `hotfrac-io` owns every format
//! (JSON, CSV, MCAP, PNG). Stresses are compression positive (MODEL §0).

use serde::{Deserialize, Serialize};

/// A table of scalar samples over time. Column 0 is always `time_s`.
#[derive(Clone, Debug, Default, Serialize, Deserialize, PartialEq)]
pub struct ScalarSeries {
    /// Column names, e.g. `["time_s", "stress_mpa", ...]`.
    pub columns: Vec<String>,
    /// Unit of each column, e.g. `["s", "MPa (compression positive)", ...]`.
    pub units: Vec<String>,
    /// One row per sample, each with `columns.len()` values.
    pub rows: Vec<Vec<f64>>,
}

impl ScalarSeries {
    /// An empty table with the given `(name, unit)` columns.
    pub fn new(columns: &[(&str, &str)]) -> Self {
        Self {
            columns: columns.iter().map(|c| c.0.to_string()).collect(),
            units: columns.iter().map(|c| c.1.to_string()).collect(),
            rows: Vec::new(),
        }
    }

    /// Index of a column by name.
    pub fn column_index(&self, name: &str) -> Option<usize> {
        self.columns.iter().position(|c| c == name)
    }

    /// All values of one column.
    pub fn column(&self, name: &str) -> Option<Vec<f64>> {
        let k = self.column_index(name)?;
        Some(self.rows.iter().map(|r| r[k]).collect())
    }

    /// Append a row; panics if its length does not match the columns (a programming error).
    pub fn push(&mut self, row: Vec<f64>) {
        assert_eq!(
            row.len(),
            self.columns.len(),
            "row length must match columns"
        );
        self.rows.push(row);
    }
}

/// A snapshot of every particle at one instant.
#[derive(Clone, Debug, Default, Serialize, Deserialize, PartialEq)]
pub struct ParticleFrame {
    /// Simulated time, s.
    pub time_s: f64,
    /// Mechanical step number.
    pub step: u64,
    /// Centre x, m.
    pub x: Vec<f64>,
    /// Centre y, m.
    pub y: Vec<f64>,
    /// Current radius, m.
    pub radius: Vec<f64>,
    /// Extra per-particle fields `(name, values)`, e.g. `("speed_m_s", ...)`.
    pub fields: Vec<(String, Vec<f64>)>,
}

/// How a bond broke (MODEL §3 item 6).
#[derive(Clone, Copy, Debug, Serialize, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum CrackMode {
    /// The normal (tensile) part dominated the damage.
    Tensile,
    /// The shear part dominated the damage.
    Shear,
}

/// What made a crack, as the coupler knew it when the bond broke (MODEL §7: the coupler sets
/// the cause of the stage that is running; the mechanics only copies it into the crack).
#[derive(Clone, Copy, Debug, Default, Serialize, Deserialize, PartialEq, Eq, Hash)]
#[serde(rename_all = "snake_case")]
pub enum CrackCause {
    /// Mechanical loading (walls, grips): the default.
    #[default]
    Mechanical,
    /// Heating or cooling in a thermal treatment, before any loading.
    Thermal,
    /// Fluid pressure (a pressurised domain beside the bond when it broke).
    Hydraulic,
    /// Cooling by the injected fluid (the paper's thermal stress cracks during injection): no
    /// pressurised domain beside the bond when it broke, and its two particles' mean
    /// temperature had fallen by more than the scene's `injection.cooling_crack_delta_c` since
    /// injection started.
    Cooling,
}

impl CrackCause {
    /// Name used in outputs.
    pub fn name(self) -> &'static str {
        match self {
            CrackCause::Mechanical => "mechanical",
            CrackCause::Thermal => "thermal",
            CrackCause::Hydraulic => "hydraulic",
            CrackCause::Cooling => "cooling",
        }
    }
}

/// One crack: a fully damaged bond (MODEL §3 item 6, width by Eq. 28).
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct CrackRow {
    /// Time the bond was removed, s.
    pub time_s: f64,
    /// Midpoint of the pair at breakage, m.
    pub x: f64,
    /// Midpoint of the pair at breakage, m.
    pub y: f64,
    /// Failure mode.
    pub mode: CrackMode,
    /// First particle index.
    pub i: u32,
    /// Second particle index.
    pub j: u32,
    /// Normal opening D_n (0 in compression), m, at the time of the record.
    pub dn_m: f64,
    /// Tangential offset D_s, m, at the time of the record.
    pub ds_m: f64,
    /// Crack width ω = √(D_n² + D_s²) (Eq. 28), m.
    pub width_m: f64,
    /// What made it (set by the coupler's running stage).
    pub cause: CrackCause,
}

impl CrackRow {
    /// Whether the crack formed during a thermal treatment (before loading).
    pub fn is_thermal(&self) -> bool {
        self.cause == CrackCause::Thermal
    }

    /// Whether the crack slipped more than it opened by the time of its record (the stop, for a
    /// finished run): D_s > D_n of Eq. 28, the split between shear and opening that fig5, fig7
    /// and the slip map read.
    pub fn slipped(&self) -> bool {
        self.ds_m > self.dn_m
    }
}

/// What every run reports in `summary.json` (issue 2 item 8). Stresses in MPa, compression
/// positive; `None` where a quantity does not apply to the scene.
#[derive(Clone, Debug, Default, Serialize, Deserialize, PartialEq)]
pub struct Summary {
    /// Scenario name.
    pub scenario: String,
    /// Scenario seed.
    pub seed: u64,
    /// Scene kind, e.g. `"uniaxial_compression"`.
    pub test: String,
    /// Number of particles.
    pub particles: usize,
    /// Number of bonds installed at the start.
    pub bonds: usize,
    /// Mechanical steps run.
    pub steps: u64,
    /// Mechanical time step, s.
    pub dt_s: f64,
    /// Computed stable step before the safety factor, s.
    pub dt_stable_s: f64,
    /// Simulated time, s.
    pub simulated_time_s: f64,
    /// Wall-clock seconds of the stepping loop.
    pub wall_seconds: f64,
    /// particles × steps / wall_seconds.
    pub particle_steps_per_second: f64,
    /// Threads used by the step loop.
    pub threads: usize,
    /// Young's modulus from sensor particles (tangent at 50 % of peak), GPa.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub youngs_modulus_gpa: Option<f64>,
    /// Poisson's ratio from sensor particles.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub poisson_ratio: Option<f64>,
    /// Peak axial stress (UCS or biaxial peak), MPa, compression positive.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub peak_stress_mpa: Option<f64>,
    /// Residual axial stress at the end of the run, MPa.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub residual_stress_mpa: Option<f64>,
    /// Confining stress σ3 of a biaxial test, MPa.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub confining_stress_mpa: Option<f64>,
    /// Peak tensile stress of a direct tension test, MPa (tension positive here).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tensile_strength_mpa: Option<f64>,
    /// Axial strain at peak (wall-based), dimensionless.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub peak_strain: Option<f64>,
    /// Bonds broken with tensile mode.
    pub cracks_tensile: usize,
    /// Bonds broken with shear mode.
    pub cracks_shear: usize,
    /// Mean D_n/ω over cracks existing at peak stress (Table 3).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mean_dn_over_omega_at_peak: Option<f64>,
    /// The removed bonds that exist 0.3 % axial strain past the peak (compression tests) and
    /// the share of them, among those with ω > 0, that opened at least as much as they slipped
    /// (D_n ≥ D_s, Eq. 28), their openings read at that moment: `(share, cracks with ω > 0)`;
    /// `None` if the run stopped before 0.3 % past its peak or has no such crack. Fig. 7.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub opening_share_past_peak: Option<(f64, usize)>,
    /// Relative energy balance error |W_ext − (E_k + E_s + E_damp + E_fric + E_frac)| / W_ext.
    pub energy_balance_error: f64,
    /// Why the run stopped.
    pub stop_reason: String,
    /// Cracks formed during the thermal treatment, before any loading (issue 3).
    #[serde(default)]
    pub thermal_cracks: usize,
    /// Conductivity of the particle model measured by Eq. 30, W/(m·K) (conductivity scenes).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub conductivity_w_mk: Option<f64>,
    /// Relative heat balance error |E − E₀ − Q_in| / max(|E₀|, |Q_in|) of the heat account; in
    /// an injection with heat, of rock and fluid together over the injection
    /// (|E − E₀ − injected + drained + spilled − Q_in| / max(|E₀|, |injected|, |Q_in|),
    /// E = Σ C_i T_i + Σ ρ_f c_f V_d T_d).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub heat_balance_error: Option<f64>,
    /// Target temperature of the thermal treatment, °C.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub treatment_temperature_c: Option<f64>,
    /// Heating (and cooling) rate of the thermal treatment, °C/min.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub treatment_rate_c_per_min: Option<f64>,
    /// Breakdown pressure of an injection (the peak borehole pressure, once the pressure fell
    /// 5 % below it), MPa; none without breakdown.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub breakdown_pressure_mpa: Option<f64>,
    /// Highest borehole pressure of an injection, MPa.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub peak_borehole_pressure_mpa: Option<f64>,
    /// Stabilised borehole pressure of an injection that met the stop rule: the mean borehole
    /// pressure over the rule's window, MPa (every pressure of the window lies within the
    /// rule's band); none when the run ended on its time limit.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stabilised_pressure_mpa: Option<f64>,
    /// Apparent volume V_b of the borehole domain when injection started, m³ per metre.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub borehole_volume_m3: Option<f64>,
    /// Fluid injected into the borehole, m³ per metre of thickness.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub injected_volume_m3: Option<f64>,
    /// Relative fluid balance error |stored − initial − injected + drained + spilled| / scale.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fluid_balance_error: Option<f64>,
    /// Hydraulic conductivity of the permeability test (Eq. 29), m/s.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub hydraulic_conductivity_m_s: Option<f64>,
    /// Steady inflow and outflow of the permeability test, m³/s per metre.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub steady_flow_in_out_m3_s: Option<[f64; 2]>,
    /// Bonds broken with a pressurised domain beside them (cause `hydraulic`).
    #[serde(default)]
    pub hydraulic_cracks: usize,
    /// Bonds broken by the cooling of the injected fluid (cause `cooling`: no pressurised domain
    /// beside them, their pair cooled by more than `injection.cooling_crack_delta_c`).
    #[serde(default)]
    pub cooling_cracks: usize,
    /// Bonds broken by mechanical load (cause `mechanical`: walls, or during injection neither
    /// pressure nor cooling beside them); counted in fluid scenes (0 in lab tests, whose
    /// cracks are `cracks_tensile` + `cracks_shear` − `thermal_cracks`).
    #[serde(default)]
    pub load_cracks: usize,
    /// Heat the rock received from the fluid during injection (convection, Eq. 25, and the
    /// channel exchange, Eq. 27), J per metre of thickness; negative when the fluid cooled the
    /// rock. None without fluid heat.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fluid_heat_to_rock_j: Option<f64>,
    /// Heat that entered with the injected fluid (at T_f), J per metre of thickness.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub injected_heat_j: Option<f64>,
    /// Mean temperature of the borehole's ring particles when injection started and at the end,
    /// °C.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub borehole_wall_mean_c: Option<[f64; 2]>,
    /// Lowest temperature a particle of the borehole's ring has at the end, °C.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub borehole_wall_min_c: Option<f64>,
    /// Runs and wall-clock seconds of every stage that ran (the schedule's counters).
    #[serde(default)]
    pub stages: Vec<StageCount>,
}

/// How often a stage of the schedule ran and how long it took (always-on counters).
#[derive(Clone, Debug, Default, Serialize, Deserialize, PartialEq)]
pub struct StageCount {
    /// Stage name (`mechanics`, `measure`, `heat`, ...).
    pub stage: String,
    /// Runs.
    pub runs: u64,
    /// Wall-clock seconds.
    pub seconds: f64,
}

/// One stage of a thermal treatment (heat, soak, cool) as reported (MODEL §6).
#[derive(Clone, Debug, Default, Serialize, Deserialize, PartialEq)]
pub struct TreatmentStageReport {
    /// `"heat"`, `"soak"` or `"cool"`.
    pub name: String,
    /// Real (thermal-clock) duration of the stage, s.
    pub duration_s: f64,
    /// Fourier number κ t / L² of the stage (κ = k_t/(ρ c), L = half the smaller side).
    pub fourier_number: f64,
    /// Temperature increments (each followed by a mechanical relaxation).
    pub increments: u64,
    /// Mechanical steps of all relaxations of the stage.
    pub mechanical_steps: u64,
    /// Most mechanical steps one increment needed.
    pub max_steps_per_increment: u64,
    /// Increments whose relaxation hit the step limit before the tolerance.
    pub unconverged_increments: u64,
    /// Cracks formed during the stage.
    pub cracks: usize,
    /// Explicit heat steps of the stage.
    pub heat_steps: u64,
}

/// Name of the heat's physics record (furnace treatments, the conductivity test).
pub const THERMAL: &str = "thermal";

/// The clock a physics record's times are on.
#[derive(Clone, Copy, Debug, Default, Serialize, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum RecordClock {
    /// Simulated time of the mechanical steps.
    #[default]
    Mechanical,
    /// Real time of a thermal treatment or a heat-only scene (hours).
    Thermal,
}

impl RecordClock {
    /// Name used in outputs.
    pub fn name(self) -> &'static str {
        match self {
            RecordClock::Mechanical => "mechanical",
            RecordClock::Thermal => "thermal",
        }
    }
}

/// Polygonal cells at one instant (the fluid's domains): polygon `k` has the vertices
/// `x[offsets[k]..offsets[k + 1]]`, `y[..]` (m), and one value per polygon in each field
/// (e.g. `pressure_mpa`).
#[derive(Clone, Debug, Default, Serialize, Deserialize, PartialEq)]
pub struct CellFrame {
    /// Time on the record's clock, s.
    pub time_s: f64,
    /// Mechanical step number.
    pub step: u64,
    /// Start of each polygon in `x`/`y`, with a last entry = `x.len()`.
    pub offsets: Vec<u32>,
    /// Vertex x, m.
    pub x: Vec<f64>,
    /// Vertex y, m.
    pub y: Vec<f64>,
    /// Per-polygon fields `(name, values)`.
    pub fields: Vec<(String, Vec<f64>)>,
}

impl CellFrame {
    /// Number of polygons.
    pub fn len(&self) -> usize {
        self.offsets.len().saturating_sub(1)
    }

    /// Whether there is no polygon.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// What one physics besides the mechanics recorded, under its name (`thermal`, `fluid`):
/// a series, particle frames and per-phase reports. Every output writes each physics record
/// the same way, under names made from its `name` (MCAP topics `/<name>` and
/// `/<name>_particles`, CSV `<name>.csv`), so a new physics needs no new field anywhere.
#[derive(Clone, Debug, Default, Serialize, Deserialize, PartialEq)]
pub struct PhysicsRecord {
    /// Name of the physics, a lower-case identifier.
    pub name: String,
    /// The clock of its times.
    pub clock: RecordClock,
    /// One row per increment of its clock (column 0 `time_s`).
    pub series: ScalarSeries,
    /// Particle snapshots with the physics' fields (e.g. `temperature_c`).
    pub frames: Vec<ParticleFrame>,
    /// Per-phase reports (the stages of a treatment).
    pub stages: Vec<TreatmentStageReport>,
    /// Polygonal cell snapshots (the fluid's domains coloured by pressure).
    #[serde(default)]
    pub cells: Vec<CellFrame>,
}

impl PhysicsRecord {
    /// An empty record.
    pub fn new(name: &str, clock: RecordClock) -> Self {
        Self {
            name: name.into(),
            clock,
            ..Default::default()
        }
    }
}

/// Everything a run produced, in memory.
#[derive(Clone, Debug, Default, Serialize, Deserialize, PartialEq)]
pub struct RunRecord {
    /// Scenario name.
    pub scenario: String,
    /// The sub-step schedule as printed lines (stage, clock, every N steps).
    pub schedule: Vec<String>,
    /// Scalar time series (stress, strain, energies, crack counts).
    pub series: ScalarSeries,
    /// Particle snapshots.
    pub frames: Vec<ParticleFrame>,
    /// Cracks at the end of the run (widths measured at the end).
    pub cracks: Vec<CrackRow>,
    /// Initial specimen box `[xmin, ymin, xmax, ymax]`, m.
    pub specimen_box: [f64; 4],
    /// The summary.
    pub summary: Summary,
    /// The records of the other physics of the scene (heat, fluid), by name, in the order
    /// the scene added them.
    #[serde(default)]
    pub physics: Vec<PhysicsRecord>,
}

impl RunRecord {
    /// The physics record named `name`.
    pub fn physics(&self, name: &str) -> Option<&PhysicsRecord> {
        self.physics.iter().find(|p| p.name == name)
    }

    /// The physics record named `name`, mutably.
    pub fn physics_mut(&mut self, name: &str) -> Option<&mut PhysicsRecord> {
        self.physics.iter_mut().find(|p| p.name == name)
    }

    /// The heat's record ([`THERMAL`]), if the scene has heat.
    pub fn thermal(&self) -> Option<&PhysicsRecord> {
        self.physics(THERMAL)
    }

    /// The heat's record, mutably.
    pub fn thermal_mut(&mut self) -> Option<&mut PhysicsRecord> {
        self.physics_mut(THERMAL)
    }

    /// Add a physics record, replacing one of the same name.
    pub fn insert_physics(&mut self, p: PhysicsRecord) {
        match self.physics.iter_mut().find(|q| q.name == p.name) {
            Some(q) => *q = p,
            None => self.physics.push(p),
        }
    }
}

/// Which part of a [`RunRecord`] a streamed record belongs to (the coupler's observer reports
/// each row and frame with it, and the streaming writer of `hotfrac-io` files it there).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RecordPart<'a> {
    /// The run's own series ([`RunRecord::series`]) and frames ([`RunRecord::frames`]).
    Run,
    /// The physics record of this name and clock ([`PhysicsRecord`]).
    Physics {
        /// [`PhysicsRecord::name`].
        name: &'a str,
        /// [`PhysicsRecord::clock`].
        clock: RecordClock,
    },
}
