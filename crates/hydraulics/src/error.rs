//! The errors of the hydraulics crate.

use hotfrac_core::Real;

/// Errors of domain detection and fluid stepping.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum HydraulicError {
    /// The input slices do not fit together.
    #[error("inconsistent hydraulic input: {what}")]
    Inconsistent {
        /// What does not fit.
        what: String,
    },
    /// A parameter is out of range.
    #[error("{field} = {value} is not allowed: {allowed}")]
    BadParameter {
        /// Field name.
        field: &'static str,
        /// Given value.
        value: Real,
        /// What is allowed.
        allowed: &'static str,
    },
    /// An explicit step above the computed stable step was asked for.
    #[error("explicit fluid step dt = {dt:e} s exceeds the stable step {stable:e} s (min V_r/(K_f ΣC), Gershgorin)")]
    StepAboveStable {
        /// Requested step, s.
        dt: Real,
        /// Stable step, s.
        stable: Real,
    },
    /// The explicit integrator would need more sub-steps than allowed.
    #[error("explicit fluid advance of {duration:e} s needs {needed} sub-steps of ≤ {stable:e} s, more than max_substeps = {max}")]
    TooManySubsteps {
        /// Requested duration, s.
        duration: Real,
        /// Sub-steps needed.
        needed: u64,
        /// The limit.
        max: u64,
        /// Stable step, s.
        stable: Real,
    },
    /// Some pressures or volumes became non-finite.
    #[error("{count} domains have a non-finite fluid volume or pressure")]
    NonFinite {
        /// Number of domains.
        count: usize,
    },
    /// The network solver failed.
    #[error(transparent)]
    Network(#[from] hotfrac_network::NetworkError),
}
