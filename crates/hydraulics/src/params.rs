//! Fluid parameters (Table 1 and Table 4 of the paper) and the boundary conditions.

use crate::HydraulicError;
use hotfrac_core::Real;
use serde::{Deserialize, Serialize};

/// Which time integrator advances the fluid.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Integrator {
    /// The paper's explicit update (Eq. 16 and 18), sub-stepped under its computed stability
    /// limit dt < min V_r/(K_f ΣC) (Gershgorin bound of the domain network).
    Explicit,
    /// Backward Euler over the saturated domains, one sparse SPD solve (faer's Cholesky) per
    /// step; unconditionally stable. The default: open cracks make the explicit limit fall as w⁻³.
    #[default]
    Implicit,
}

/// Boundary condition of one wall side for the fluid.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum WallCondition {
    /// No flow through the wall (the default).
    #[default]
    Impermeable,
    /// A reservoir at this pressure, Pa, behind the wall: the domains on the specimen's outer
    /// ring near this side exchange fluid with it through their boundary pairs.
    FixedPressure(Real),
    /// A reservoir at P = 0 (drained).
    Drained,
}

impl WallCondition {
    /// The reservoir pressure, Pa, or none for an impermeable wall.
    pub fn pressure(&self) -> Option<Real> {
        match *self {
            WallCondition::Impermeable => None,
            WallCondition::FixedPressure(p) => Some(p),
            WallCondition::Drained => Some(0.0),
        }
    }
}

/// Fluid conditions of the four wall sides.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct WallConditions {
    /// Left side (x = xmin).
    pub left: WallCondition,
    /// Right side (x = xmax).
    pub right: WallCondition,
    /// Bottom side (y = ymin).
    pub bottom: WallCondition,
    /// Top side (y = ymax).
    pub top: WallCondition,
}

impl WallConditions {
    /// The conditions in the order left, right, bottom, top.
    pub fn sides(&self) -> [WallCondition; 4] {
        [self.left, self.right, self.bottom, self.top]
    }
}

/// How the borehole is driven.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum BoreholeDrive {
    /// No injection (the borehole domain is an ordinary domain of porosity 1).
    #[default]
    Closed,
    /// Fed at this rate, m³/s per metre of thickness (Table: 0.001 and 0.01 m³/s).
    Rate(Real),
    /// Held at this pressure, Pa.
    Pressure(Real),
}

/// Fluid parameters. Every field: meaning, unit, default.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct HydraulicParameters {
    /// Fluid bulk modulus K_f of Eq. 18, Pa. Default 2.0e9 (Table 4).
    pub bulk_modulus_pa: Real,
    /// Fluid viscosity μ of Eq. 16, Pa·s. Default 1.0e-4 (0.1 mPa·s, the paper's low-viscosity
    /// fluid; its other fluid is 100 mPa·s = 0.1 Pa·s).
    pub viscosity_pa_s: Real,
    /// Initial aperture w0 of Eq. 17, m. Default 1.5e-7, *calibrated*: with it the
    /// constant-head permeability test (Eq. 29, `cargo xtask reproduce-figures --only perm`) of
    /// the calibrated rock gives 1.91e-12 m/s against the paper's 1.9e-12 (Table 1's 8e-7 gave
    /// 2.9e-10 m/s; docs/calibration.md).
    pub initial_aperture_m: Real,
    /// Assumed porosity φ0 of Eq. 21–22, fraction. Default 0.005 (0.5 %, Table 1).
    pub porosity: Real,
    /// γ_T3 of Eq. 22: φ_T = (1 − γ_T3 (T − 25)) φ0, 1/K. Default 0.00075.
    pub porosity_temperature_coefficient: Real,
    /// Cut-off gap, m, for a fluid of viscosity `cutoff_viscosity_pa_s`: an open pair (broken
    /// bond, near pair) is an edge of the domain graph while its gap is below
    /// [`cutoff_gap`](Self::cutoff_gap) (MODEL §5). Default 1.0e-5 (10 µm, ≈ 12 w0).
    pub cutoff_gap_m: Real,
    /// The viscosity at which `cutoff_gap_m` applies, Pa·s, or `None` for the same cut-off gap
    /// with every fluid. With `Some(μ_c)` the cut-off gap of a fluid of viscosity μ is
    /// `cutoff_gap_m` × (μ/μ_c)^(1/3): one cubic-law conductance w³/(12μ) (Eq. 16) for every
    /// fluid, so merging two domains across an opening pair is the same approximation
    /// (a channel whose flow needs a negligible pressure drop) for water and for a viscous
    /// fluid. Default `Some(1.0e-4)` (the paper's 0.1 mPa·s fluid; at 100 mPa·s the cut-off is
    /// then 100 µm; docs/hydraulic-fracturing.md, "The cut-off gap and the stop rule").
    pub cutoff_viscosity_pa_s: Option<Real>,
    /// Smallest apparent volume V_r used in P = K_f (V_f − V_cap)/V_r, m² (× t): a domain that
    /// closes to zero (or inverted) area keeps this, so its pressure stays finite. Default 1e-12.
    pub min_domain_area_m2: Real,
    /// Initial fill of rock domains, V_f/V_cap in [0, 1]. Default 0 (dry: pressure rises only
    /// once a domain is filled, as the paper describes). The borehole starts full at P = 0.
    pub initial_fill: Real,
    /// Integrator. Default [`Integrator::Implicit`].
    pub integrator: Integrator,
    /// Fraction of the computed stable step used by the explicit integrator, (0, 1]. Default 0.9.
    pub safety_factor: Real,
    /// Most explicit sub-steps one advance may take before it refuses (error). Default 100 000.
    pub max_substeps: u64,
    /// Fluid density ρ_f, kg/m³ (for heads in Eq. 29 and the fluid's heat capacity ρ_f c_f).
    /// Default 1000 (Table 4).
    pub density_kg_m3: Real,
    /// Specific heat capacity of the fluid c_f, J/(kg·K). Default 4200 (Table 4). Carried for
    /// the coupler's fluid-heat stage (Eq. 25–27, `hotfrac_heat::fluid`); the hydraulics does
    /// not read it.
    pub specific_heat_j_kgk: Real,
    /// Surface heat transfer coefficient h between the fluid and the particles (Eq. 25–27),
    /// W/(m²·K). Default 5000 (Table 4). Carried for the coupler, not read here.
    pub heat_transfer_w_m2k: Real,
    /// Temperature of the injected fluid T_f, °C. Default 25 (Table 4). Carried for the
    /// coupler, not read here.
    pub injection_temperature_c: Real,
}

impl Default for HydraulicParameters {
    fn default() -> Self {
        Self {
            bulk_modulus_pa: 2.0e9,
            viscosity_pa_s: 1.0e-4,
            initial_aperture_m: 1.5e-7,
            porosity: 0.005,
            porosity_temperature_coefficient: 0.00075,
            cutoff_gap_m: 1.0e-5,
            cutoff_viscosity_pa_s: Some(1.0e-4),
            min_domain_area_m2: 1.0e-12,
            initial_fill: 0.0,
            integrator: Integrator::Implicit,
            safety_factor: 0.9,
            max_substeps: 100_000,
            density_kg_m3: 1000.0,
            specific_heat_j_kgk: 4200.0,
            heat_transfer_w_m2k: 5000.0,
            injection_temperature_c: 25.0,
        }
    }
}

impl HydraulicParameters {
    /// The cut-off gap of this fluid, m: `cutoff_gap_m` × (μ/μ_c)^(1/3) with
    /// `cutoff_viscosity_pa_s` = `Some(μ_c)`, else `cutoff_gap_m`. A pair open by less is an
    /// edge of the domain graph (MODEL §5); at the cut-off the channel's w³/(12μ) (Eq. 16) is
    /// the same for every fluid.
    pub fn cutoff_gap(&self) -> Real {
        match self.cutoff_viscosity_pa_s {
            Some(mu_c) => self.cutoff_gap_m * (self.viscosity_pa_s / mu_c).cbrt(),
            None => self.cutoff_gap_m,
        }
    }

    /// Check every field.
    pub fn validate(&self) -> Result<(), HydraulicError> {
        let check = |field: &'static str, value: Real, ok: bool, allowed: &'static str| {
            if ok {
                Ok(())
            } else {
                Err(HydraulicError::BadParameter {
                    field,
                    value,
                    allowed,
                })
            }
        };
        let pos = |v: Real| v > 0.0 && v.is_finite();
        check(
            "bulk_modulus_pa",
            self.bulk_modulus_pa,
            pos(self.bulk_modulus_pa),
            "finite > 0 Pa",
        )?;
        check(
            "viscosity_pa_s",
            self.viscosity_pa_s,
            pos(self.viscosity_pa_s),
            "finite > 0 Pa s",
        )?;
        check(
            "initial_aperture_m",
            self.initial_aperture_m,
            self.initial_aperture_m >= 0.0 && self.initial_aperture_m.is_finite(),
            "finite ≥ 0 m",
        )?;
        check(
            "porosity",
            self.porosity,
            self.porosity > 0.0 && self.porosity <= 1.0,
            "0 < φ0 ≤ 1",
        )?;
        check(
            "porosity_temperature_coefficient",
            self.porosity_temperature_coefficient,
            self.porosity_temperature_coefficient.is_finite(),
            "finite, 1/K",
        )?;
        check(
            "cutoff_gap_m",
            self.cutoff_gap_m,
            self.cutoff_gap_m >= 0.0 && self.cutoff_gap_m.is_finite(),
            "finite ≥ 0 m",
        )?;
        if let Some(mu_c) = self.cutoff_viscosity_pa_s {
            check(
                "cutoff_viscosity_pa_s",
                mu_c,
                pos(mu_c),
                "Some(finite > 0 Pa s) or None",
            )?;
        }
        check(
            "min_domain_area_m2",
            self.min_domain_area_m2,
            pos(self.min_domain_area_m2),
            "finite > 0 m²",
        )?;
        check(
            "initial_fill",
            self.initial_fill,
            (0.0..=1.0).contains(&self.initial_fill),
            "0 ≤ fill ≤ 1",
        )?;
        check(
            "safety_factor",
            self.safety_factor,
            self.safety_factor > 0.0 && self.safety_factor <= 1.0,
            "0 < s ≤ 1",
        )?;
        check(
            "max_substeps",
            self.max_substeps as Real,
            self.max_substeps > 0,
            "≥ 1",
        )?;
        check(
            "density_kg_m3",
            self.density_kg_m3,
            pos(self.density_kg_m3),
            "finite > 0 kg/m³",
        )?;
        Ok(())
    }

    /// φ_T of Eq. 22 at temperature `t_c` (°C), clamped to [0, 1].
    pub fn porosity_at(&self, t_c: Real) -> Real {
        ((1.0 - self.porosity_temperature_coefficient * (t_c - 25.0)) * self.porosity)
            .clamp(0.0, 1.0)
    }

    /// Channel aperture of Eq. 17, m: a closed pair under compressive force F (N/m, ≥ 0) with
    /// normal stiffness k_n: w = w0 F0/(F + F0), F0 = k_n w0/2; an open pair of gap g: w0 + g.
    pub fn aperture(&self, closed: bool, force: Real, gap: Real, kn: Real) -> Real {
        let w0 = self.initial_aperture_m;
        if closed {
            let f0 = kn * w0 / 2.0;
            let f = force.max(0.0);
            if f0 + f > 0.0 {
                w0 * f0 / (f + f0)
            } else {
                w0
            }
        } else {
            w0 + gap.max(0.0)
        }
    }

    /// Channel conductance of Eq. 16, m³/(Pa s) per metre: C = w³/(12 μ L_c), so Q = C ΔP.
    pub fn conductance(&self, aperture: Real, length: Real) -> Real {
        aperture * aperture * aperture / (12.0 * self.viscosity_pa_s * length)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_valid_and_eq17() {
        let p = HydraulicParameters::default();
        p.validate().unwrap();
        assert_eq!(p.bulk_modulus_pa, 2.0e9);
        // F = 0: w = w0; F = F0: w0/2.
        let kn = 1e9;
        let f0 = kn * p.initial_aperture_m / 2.0;
        assert_eq!(p.aperture(true, 0.0, 0.0, kn), p.initial_aperture_m);
        assert!((p.aperture(true, f0, 0.0, kn) - p.initial_aperture_m / 2.0).abs() < 1e-22);
        assert_eq!(
            p.aperture(false, 0.0, 5e-5, kn),
            p.initial_aperture_m + 5e-5
        );
        assert!((p.porosity_at(25.0) - 0.005).abs() < 1e-18);
        assert!((p.porosity_at(425.0) - 0.005 * (1.0 - 0.3)).abs() < 1e-15);
        let bad = HydraulicParameters {
            viscosity_pa_s: 0.0,
            ..p
        };
        assert!(bad.validate().is_err());
    }
}
