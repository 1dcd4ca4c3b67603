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
    /// A stage produced a non-finite value: the run stops at once.
    #[error(
        "non-finite value in phase `{phase}`, stage `{stage}`, at mechanical step {step}: {what}"
    )]
    NonFinite {
        /// The phase that ran.
        phase: &'static str,
        /// The stage that produced the value.
        stage: &'static str,
        /// The mechanical step count when it was found.
        step: u64,
        /// Which value, of which particle, pair or domain (the first found), and the physics
        /// crate's own report.
        what: String,
    },
    /// A number of the run's summary came out non-finite (it would be `null` in
    /// `summary.json`).
    #[error("the run's result `{field}` is {value}, not a finite number: the run produced no valid value for it")]
    NonFiniteResult {
        /// The summary field.
        field: &'static str,
        /// Its value.
        value: f64,
    },
    /// A number the run's test kind must report could not be computed (`summary.json` omits
    /// only the values that do not apply to the test; docs/scenarios.md).
    #[error(
        "the run's result `{field}` could not be computed, though a {kind} run reports it: {why}"
    )]
    MissingResult {
        /// The summary field.
        field: &'static str,
        /// The test kind (or the scene part, e.g. `thermal treatment`) that reports it.
        kind: String,
        /// What it takes to compute it.
        why: &'static str,
    },
    /// A checkpoint could not be stored.
    #[error("checkpoint: {0}")]
    Checkpoint(String),
    /// The run stopped after writing a checkpoint, as its checkpointer asked (Ctrl-C).
    #[error("interrupted in phase `{phase}` after tick {tick} (mechanical step {step}); a checkpoint was written")]
    Interrupted {
        /// The phase that was running.
        phase: &'static str,
        /// Ticks of its clock run.
        tick: u64,
        /// Mechanical steps run.
        step: u64,
    },
}
