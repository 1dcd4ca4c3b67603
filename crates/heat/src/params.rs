//! Thermal parameters (Table 1) and the pair conductance of Eq. 23–24.

use hotfrac_core::{Real, THICKNESS};
use serde::{Deserialize, Serialize};

use crate::error::HeatError;

/// Thermal material and stepping parameters.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct ThermalParameters {
    /// Thermal conductivity k_t of Eq. 23, W/(m K) (Table 1: 3.0).
    pub conductivity_w_mk: Real,
    /// Specific heat c_g of the grains, J/(kg K) (Table 1: 920). The heat capacity of a particle
    /// is m_i c_g, J/K per metre of thickness.
    pub specific_heat_j_kgk: Real,
    /// Fraction of the computed stable step used by [`HeatSolver::advance`](crate::HeatSolver::advance),
    /// 0 < s ≤ 1 (default 0.9).
    pub safety_factor: Real,
}

impl Default for ThermalParameters {
    fn default() -> Self {
        Self {
            conductivity_w_mk: 3.0,
            specific_heat_j_kgk: 920.0,
            safety_factor: 0.9,
        }
    }
}

impl ThermalParameters {
    /// Check every field: k_t and c_g finite and > 0, 0 < safety_factor ≤ 1.
    pub fn validate(&self) -> Result<(), HeatError> {
        if !(self.conductivity_w_mk > 0.0 && self.conductivity_w_mk.is_finite()) {
            return Err(HeatError::BadParameter {
                field: "conductivity_w_mk",
                value: self.conductivity_w_mk,
                allowed: "a finite value > 0",
            });
        }
        if !(self.specific_heat_j_kgk > 0.0 && self.specific_heat_j_kgk.is_finite()) {
            return Err(HeatError::BadParameter {
                field: "specific_heat_j_kgk",
                value: self.specific_heat_j_kgk,
                allowed: "a finite value > 0",
            });
        }
        if !(self.safety_factor > 0.0 && self.safety_factor <= 1.0) {
            return Err(HeatError::BadParameter {
                field: "safety_factor",
                value: self.safety_factor,
                allowed: "0 < safety_factor ≤ 1 (the computed stable step is an upper bound; a larger step can diverge)",
            });
        }
        Ok(())
    }

    /// Heat capacity C = m c_g of a particle of mass `mass_kg` (kg per metre of thickness),
    /// J/K per metre of thickness.
    pub fn capacity(&self, mass_kg: Real) -> Real {
        mass_kg * self.specific_heat_j_kgk
    }

    /// [`conductance`] with this k_t, W/K per metre of thickness.
    pub fn conductance(&self, ri: Real, rj: Real, dist: Real, bonded: bool) -> Real {
        conductance(self.conductivity_w_mk, ri, rj, dist, bonded)
    }
}

/// Conductance of a particle pair (Eq. 23–24): G = k_t A_c / Δx, W/K per metre of thickness,
/// so that the heat flow into i is Q_ij = G (T_j − T_i) (Eq. 23).
///
/// - `k_t`: conductivity, W/(m K);
/// - `ri`, `rj`: radii, m;
/// - `dist`: centre distance Δx, m (must be > 0);
/// - `bonded`: A_c = (4 r_i r_j / (r_i + r_j)) t for a bonded pair (= 2r t = D t for equal
///   radii), (r_i r_j / (r_i + r_j)) t for a contact (= r t / 2 for equal radii), t = [`THICKNESS`].
#[inline]
pub fn conductance(k_t: Real, ri: Real, rj: Real, dist: Real, bonded: bool) -> Real {
    let harmonic = ri * rj / (ri + rj);
    let a_c = if bonded { 4.0 * harmonic } else { harmonic } * THICKNESS;
    k_t * a_c / dist
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_table_1_and_valid() {
        let p = ThermalParameters::default();
        assert_eq!(p.conductivity_w_mk, 3.0);
        assert_eq!(p.specific_heat_j_kgk, 920.0);
        assert_eq!(p.safety_factor, 0.9);
        p.validate().unwrap();
        for sf in [0.0, 1.5, Real::NAN] {
            let bad = ThermalParameters {
                safety_factor: sf,
                ..p
            };
            assert!(bad.validate().is_err());
        }
    }

    #[test]
    fn eq24_equal_radii() {
        let (k, r) = (3.0, 1e-3);
        let d = 2.0 * r;
        // Bonded: A_c = 2r t, G = k 2r / 2r = k t.
        let gb = conductance(k, r, r, d, true);
        assert!((gb - k * 2.0 * r * THICKNESS / d).abs() < 1e-15 * gb);
        assert!((gb - 3.0).abs() < 1e-14);
        // Unbonded: A_c = r/2 t.
        let gu = conductance(k, r, r, d, false);
        assert!((gu - k * 0.5 * r * THICKNESS / d).abs() < 1e-15 * gu);
        assert!((gb / gu - 4.0).abs() < 1e-14);
        // Unequal radii: harmonic combination, symmetric.
        let g1 = conductance(k, 1e-3, 2e-3, 3e-3, true);
        let g2 = conductance(k, 2e-3, 1e-3, 3e-3, true);
        assert_eq!(g1, g2);
        assert!((g1 - k * 4.0 * (2e-6 / 3e-3) / 3e-3).abs() < 1e-12 * g1);
        // Through the parameters.
        let p = ThermalParameters::default();
        assert_eq!(p.conductance(r, r, d, false), gu);
        assert_eq!(p.capacity(2.0), 1840.0);
    }
}
