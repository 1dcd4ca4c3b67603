//! The errors of the heat crate.

use hotfrac_core::Real;

/// Errors of stepping the heat solver.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum HeatError {
    /// The requested step exceeds the stable explicit step.
    #[error("dt = {dt:e} s exceeds the stable explicit step {stable:e} s (2/λ_max bound)")]
    StepAboveStable {
        /// Requested step, s.
        dt: Real,
        /// Stable step (Gershgorin bound), s.
        stable: Real,
    },
    /// The conjugate-gradient solve of a backward-Euler step did not reach its tolerance within
    /// its iteration limit. The step was completed with the last iterate and booked in the
    /// account (which still balances; see [`HeatAccount`]).
    #[error("backward-Euler solve at t = {time:e} s stopped after {iterations} CG iterations at relative residual {relative_residual:e} (tolerance {tolerance:e})")]
    NotConverged {
        /// Thermal time after the step, s.
        time: Real,
        /// CG iterations done.
        iterations: u64,
        /// Relative residual reached, ‖b − A T‖₂ / ‖b‖₂.
        relative_residual: Real,
        /// Requested tolerance.
        tolerance: Real,
    },
    /// Some temperatures became non-finite (the step was completed and the state is left as is).
    #[error("{count} particle temperatures are non-finite at t = {time:e} s")]
    NonFinite {
        /// Thermal time after the step, s.
        time: Real,
        /// Number of particles with a non-finite temperature.
        count: usize,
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
    /// The links and the state do not fit together (lengths, indices).
    #[error("inconsistent heat input: {what}")]
    Inconsistent {
        /// What does not fit.
        what: String,
    },
}
