//! The permeability measurement of Eq. 29 (constant-head test).
//!
//! k = Q_s / (A i): Q_s the steady flow through the specimen, m³/s; A the cross-section it
//! crosses (width × thickness), m²; i = Δh / L the hydraulic gradient, Δh = ΔP / (ρ_f g) the
//! head difference over the specimen length L. The result is a hydraulic conductivity, m/s
//! (the paper's calibrated value: 1.9e-12 m/s).

use hotfrac_core::{Real, THICKNESS};

/// Standard gravity, m/s².
pub const GRAVITY: Real = 9.806_65;

/// Hydraulic conductivity of Eq. 29, m/s, from the steady flow `flow_m3_s` (m³/s through the
/// whole thickness t = 1 m), the pressure difference `pressure_drop_pa` (Pa) over the specimen
/// `length_m` (m, along the flow) of `width_m` (m, across it) and the fluid density (kg/m³).
pub fn hydraulic_conductivity(
    flow_m3_s: Real,
    pressure_drop_pa: Real,
    length_m: Real,
    width_m: Real,
    density_kg_m3: Real,
) -> Real {
    let head = pressure_drop_pa / (density_kg_m3 * GRAVITY);
    let gradient = head / length_m;
    let area = width_m * THICKNESS;
    flow_m3_s / (area * gradient)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn eq29_by_hand() {
        // Q = 1e-9 m³/s through 0.05 m × 1 m, 1 MPa over 0.1 m of water:
        // i = (1e6 / (1000 g)) / 0.1, k = 1e-9 / (0.05 i).
        let k = hydraulic_conductivity(1e-9, 1e6, 0.1, 0.05, 1000.0);
        let i = 1e6 / (1000.0 * GRAVITY) / 0.1;
        assert!((k - 1e-9 / (0.05 * i)).abs() < 1e-24);
        assert!((k - 1.961_33e-11).abs() < 1e-16);
    }
}
