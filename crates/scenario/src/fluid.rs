//! The two fluid tests (MODEL §5, paper §2.3 and §5): injection into a central borehole, and
//! the constant-head permeability test of Eq. 29. The fluid's own properties and integrator
//! are the hydraulics crate's `HydraulicParameters` (the scenario's `fluid` section).

use crate::FieldError;
use serde::{Deserialize, Serialize};

/// What feeds the borehole.
#[derive(Clone, Copy, Debug, Serialize, Deserialize, PartialEq)]
#[serde(rename_all = "snake_case")]
pub enum InjectionSource {
    /// A volume rate, m³/s per metre of thickness (paper §5: 0.001 and 0.01).
    Rate(f64),
    /// A held pressure, Pa.
    Pressure(f64),
}

/// Injection into a central borehole (paper §5): servo walls bring the specimen to σ_x, σ_y,
/// then fluid enters the borehole.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct Injection {
    /// Radius of the borehole cut at the specimen's centre, m. Default 2e-3.
    pub borehole_radius_m: f64,
    /// What feeds the borehole. Default `rate(0.001)`.
    pub source: InjectionSource,
    /// Confining stress of the left and right walls (horizontal, along x), MPa. Default 5.
    pub sigma_x_mpa: f64,
    /// Confining stress of the bottom and top walls (vertical, along y), MPa. Default 5.
    pub sigma_y_mpa: f64,
    /// Maximum steps of the consolidation to σ_x, σ_y before injection. Default 20000.
    pub consolidation_steps: u64,
    /// Consolidation ends when every wall is within this fraction of its stress. Default 0.02.
    pub consolidation_tolerance: f64,
    /// Freeze the rock during injection (no mechanical step: the schedule omits the mechanics
    /// stage; the `pressurise` check's rigid case). Default false.
    pub rigid: bool,
    /// Simulated injection time after which the run stops in any case, s. Default 0.01.
    pub max_time_s: f64,
    /// The borehole pressure has stabilised when, after breakdown, every pressure recorded
    /// over the last `stable_window_s` (a window after the peak) lies within a band of this
    /// fraction of the peak (max − min) and above 0; the stabilised pressure is their mean.
    /// Default 0.01.
    pub stable_tolerance: f64,
    /// Window of the stabilisation rule, s. Default 5e-4.
    pub stable_window_s: f64,
    /// The second way a borehole pressure stabilises: one that keeps cycling after breakdown
    /// (a saw-tooth wider than the band of `stable_tolerance`: a crack mouth that opens and
    /// closes, docs/hydraulic-fracturing.md) has stabilised when the means of its last three
    /// windows of `stable_window_s` (all after the peak) lie within this fraction of the peak
    /// of each other, i.e. it has no trend; the stabilised pressure is then the last window's
    /// mean and the stop line gives the cycle's band. Default 0.0025; 0 turns it off.
    pub stable_mean_tolerance: f64,
    /// Mechanical steps between two fluid updates (the fluid clock follows the mechanical
    /// one, MODEL §7; each update advances the fluid over the steps since the last). Default 5:
    /// on the first fluid-driven fracture scene (908 discs, 25 °C, 5 MPa) it moves the
    /// breakdown pressure by 4e-6 relative and the borehole pressure before breakdown by at most
    /// 1.6 kPa against 1 (10: 5e-4 and 11 kPa; 20: 1.5e-3 and 20 kPa; docs/performance.md,
    /// "Coupled step").
    pub fluid_every_steps: u64,
    /// Mechanical steps between two heat updates of a scene with `heat` (MODEL §6: during
    /// injection the thermal clock follows the mechanical one): each runs conduction
    /// (Eq. 23–24), convection between the domains and their particles (Eq. 25) and applies
    /// the temperatures to the rock (Eq. 8–11) over the steps since the last. The advection
    /// through the channels (Eq. 26–27) runs with every fluid update, over the fluid's own
    /// step, so that the heat moves with exactly the volumes the fluid moved. Default 5.
    pub heat_every_steps: u64,
    /// In a scene with heat, a bond that breaks during injection with no pressurised domain
    /// beside it is a cooling crack (the paper's thermal stress cracks) when its two particles'
    /// mean temperature has fallen by more than this since injection started, °C; otherwise
    /// a load crack. Default 10 (the grains' radii then shrink by α ΔT ≈ 3e-5, a tenth of the
    /// strain σ_c/E ≈ 3e-4 that breaks a bond: below that, cooling alone hardly loads a bond).
    pub cooling_crack_delta_c: f64,
}

impl Default for Injection {
    fn default() -> Self {
        Self {
            borehole_radius_m: 2e-3,
            source: InjectionSource::Rate(1e-3),
            sigma_x_mpa: 5.0,
            sigma_y_mpa: 5.0,
            consolidation_steps: 20_000,
            consolidation_tolerance: 0.02,
            rigid: false,
            max_time_s: 0.01,
            stable_tolerance: 0.01,
            stable_window_s: 5e-4,
            stable_mean_tolerance: 0.0025,
            fluid_every_steps: 5,
            heat_every_steps: 5,
            cooling_crack_delta_c: 10.0,
        }
    }
}

/// The constant-head permeability test of Eq. 29: pressures held at the top and bottom
/// boundaries, impermeable sides, the rock frozen; the hydraulic conductivity from the steady
/// flow.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct Permeability {
    /// Pressure held at the bottom boundary, Pa. Default 1e5.
    pub bottom_pressure_pa: f64,
    /// Pressure held at the top boundary, Pa. Default 0.
    pub top_pressure_pa: f64,
    /// Steady when flow in and flow out differ by less than this fraction. Default 0.001.
    pub steady_tolerance: f64,
    /// Fluid-clock time after which the test stops in any case, s. Default 100.
    pub max_time_s: f64,
    /// Fluid step (backward Euler) of one tick of the fluid clock, s. Default 1e-3.
    pub step_s: f64,
}

impl Default for Permeability {
    fn default() -> Self {
        Self {
            bottom_pressure_pa: 1e5,
            top_pressure_pa: 0.0,
            steady_tolerance: 1e-3,
            max_time_s: 100.0,
            step_s: 1e-3,
        }
    }
}

fn err(out: &mut Vec<FieldError>, ok: bool, field: &str, value: f64, allowed: &str) {
    if !ok {
        out.push(FieldError {
            field: field.into(),
            value: format!("{value:e}"),
            allowed: allowed.into(),
        });
    }
}

impl Injection {
    /// Range checks for a specimen of `width` × `height` m (appended to `out`).
    pub fn validate(&self, width: f64, height: f64, out: &mut Vec<FieldError>) {
        err(
            out,
            self.borehole_radius_m > 0.0 && 4.0 * self.borehole_radius_m < width.min(height),
            "test.injection.borehole_radius_m",
            self.borehole_radius_m,
            "0 < radius < a quarter of the specimen's smaller side",
        );
        match self.source {
            InjectionSource::Rate(q) => err(
                out,
                q.is_finite() && q > 0.0 && q <= 1.0,
                "test.injection.source.rate",
                q,
                "0 < Q ≤ 1 m³/s per metre",
            ),
            InjectionSource::Pressure(p) => err(
                out,
                p.is_finite() && p > 0.0 && p <= 1e10,
                "test.injection.source.pressure",
                p,
                "0 < P ≤ 1e10 Pa",
            ),
        }
        for (v, f) in [
            (self.sigma_x_mpa, "test.injection.sigma_x_mpa"),
            (self.sigma_y_mpa, "test.injection.sigma_y_mpa"),
        ] {
            err(out, (0.0..=1000.0).contains(&v), f, v, "0 ≤ σ ≤ 1000 MPa");
        }
        err(
            out,
            self.consolidation_tolerance > 0.0 && self.consolidation_tolerance < 1.0,
            "test.injection.consolidation_tolerance",
            self.consolidation_tolerance,
            "0 < tolerance < 1",
        );
        err(
            out,
            self.max_time_s.is_finite() && self.max_time_s > 0.0,
            "test.injection.max_time_s",
            self.max_time_s,
            "a finite time > 0 s",
        );
        err(
            out,
            self.stable_tolerance > 0.0 && self.stable_tolerance < 1.0,
            "test.injection.stable_tolerance",
            self.stable_tolerance,
            "0 < tolerance < 1",
        );
        err(
            out,
            (0.0..1.0).contains(&self.stable_mean_tolerance),
            "test.injection.stable_mean_tolerance",
            self.stable_mean_tolerance,
            "0 ≤ tolerance < 1 (0: off)",
        );
        err(
            out,
            self.fluid_every_steps >= 1,
            "test.injection.fluid_every_steps",
            self.fluid_every_steps as f64,
            "at least 1",
        );
        err(
            out,
            self.cooling_crack_delta_c.is_finite() && self.cooling_crack_delta_c > 0.0,
            "test.injection.cooling_crack_delta_c",
            self.cooling_crack_delta_c,
            "a finite ΔT > 0 °C",
        );
        err(
            out,
            (1..=1_000_000).contains(&self.heat_every_steps),
            "test.injection.heat_every_steps",
            self.heat_every_steps as f64,
            "1 ≤ N ≤ 1 000 000 mechanical steps",
        );
        err(
            out,
            self.stable_window_s > 0.0 && self.stable_window_s < self.max_time_s,
            "test.injection.stable_window_s",
            self.stable_window_s,
            "0 < window < max_time_s",
        );
    }
}

impl Permeability {
    /// Range checks (appended to `out`).
    pub fn validate(&self, out: &mut Vec<FieldError>) {
        for (v, f) in [
            (
                self.bottom_pressure_pa,
                "test.permeability.bottom_pressure_pa",
            ),
            (self.top_pressure_pa, "test.permeability.top_pressure_pa"),
        ] {
            err(out, (0.0..=1e9).contains(&v), f, v, "0 ≤ P ≤ 1e9 Pa");
        }
        err(
            out,
            self.bottom_pressure_pa != self.top_pressure_pa,
            "test.permeability.bottom_pressure_pa",
            self.bottom_pressure_pa,
            "a pressure other than the top's (a head difference drives the flow)",
        );
        err(
            out,
            self.steady_tolerance > 0.0 && self.steady_tolerance < 0.5,
            "test.permeability.steady_tolerance",
            self.steady_tolerance,
            "0 < tolerance < 0.5",
        );
        err(
            out,
            self.step_s > 0.0 && self.step_s < self.max_time_s,
            "test.permeability.step_s",
            self.step_s,
            "0 < step < max_time_s",
        );
        err(
            out,
            self.max_time_s.is_finite() && self.max_time_s > 0.0,
            "test.permeability.max_time_s",
            self.max_time_s,
            "a finite time > 0 s",
        );
    }
}
