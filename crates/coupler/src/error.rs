//! The coupler's error type.

/// Errors of setting up or running a scene.
#[derive(Debug, thiserror::Error)]
pub enum CouplerError {
    /// The scene cannot be set up as given.
    #[error("scene set-up: {0}")]
    Setup(String),
    /// Packing failed.
    #[error("packing: {0}")]
    Packing(#[from] hotfrac_packing::PackingError),
    /// The mechanics failed (bad parameter or blow-up).
    #[error("mechanics: {0}")]
    Mechanics(#[from] hotfrac_mechanics::MechanicsError),
    /// The heat transfer failed (bad parameter, step above the stable one, blow-up).
    #[error("heat: {0}")]
    Heat(#[from] hotfrac_heat::HeatError),
    /// The fluid failed (bad parameter, inconsistent input, too many sub-steps, blow-up).
    #[error("fluid: {0}")]
    Fluid(hotfrac_hydraulics::HydraulicError),
}
