//! Non-finite values during a run: the cheap checks after each stage, and, on the error path
//! only, the scan that names the particle, pair or domain at fault.
//!
//! The checks read reductions the stages compute anyway: the mechanics counts particles
//! whose position or kinetic energy is non-finite in its per-block partial sums (a non-finite
//! force or torque makes the velocity non-finite in the same step), and its energy account
//! and wall forces are sums over every pair and wall contact; the heat solver counts
//! non-finite temperatures, the hydraulics non-finite domain volumes and pressures, and their
//! accounts are sums over every particle and domain. A check is a few comparisons per stage
//! run, outside the step loop's kernels.

use crate::error::CouplerError;
use crate::scene::Scene;
use crate::schedule::{Phase, Stage};
use hotfrac_core::{Real, Vec2};
use hotfrac_mechanics::{MechanicsError, MechanicsWorld};

fn fin2(v: Vec2) -> bool {
    v.x.is_finite() && v.y.is_finite()
}

/// The first particle of `w` with a non-finite kinematic or force value, and which.
fn bad_particle(w: &MechanicsWorld) -> Option<String> {
    let p = &w.particles;
    (0..p.len()).find_map(|i| {
        let checks: [(&str, bool); 9] = [
            ("position", fin2(p.pos[i])),
            ("velocity", fin2(p.vel[i])),
            ("force", fin2(p.force[i])),
            ("external force", fin2(p.external_force[i])),
            ("rotation", p.rot[i].is_finite()),
            ("angular velocity", p.ang_vel[i].is_finite()),
            ("torque", p.torque[i].is_finite()),
            ("radius", p.radius[i].is_finite()),
            ("stress", p.stress[i].iter().all(|s| s.is_finite())),
        ];
        let bad: Vec<&str> = checks.iter().filter(|c| !c.1).map(|c| c.0).collect();
        (!bad.is_empty()).then(|| {
            format!(
                "particle {i} has a non-finite {} (position {:?}, velocity {:?}, force {:?})",
                bad.join(", "),
                p.pos[i],
                p.vel[i],
                p.force[i]
            )
        })
    })
}

/// The first bond or contact of `w` with a non-finite force or energy.
fn bad_pair(w: &MechanicsWorld) -> Option<String> {
    let b = &w.bonds;
    let bond = (0..b.len()).find(|&k| {
        let s = &b.state[k];
        s.alive
            && ![s.fn_, s.fs, s.m, s.us, s.theta, s.energy, s.damage]
                .iter()
                .all(|v| v.is_finite())
    });
    if let Some(k) = bond {
        let s = &b.state[k];
        return Some(format!(
            "bond of pair ({}, {}) has a non-finite state (normal force {:e} N, shear force {:e} N, moment {:e} N·m, energy {:e} J)",
            b.i[k], b.j[k], s.fn_, s.fs, s.m, s.energy
        ));
    }
    let c = &w.contacts;
    (0..c.len()).find_map(|k| {
        let s = &c.state[k];
        (![s.fn_, s.fs, s.overlap, s.energy].iter().all(|v| v.is_finite())).then(|| {
            format!(
                "contact of pair ({}, {}) has a non-finite state (normal force {:e} N, shear force {:e} N, overlap {:e} m, energy {:e} J)",
                c.i[k], c.j[k], s.fn_, s.fs, s.overlap, s.energy
            )
        })
    })
}

/// What is non-finite in the mechanics of `w`: a particle, else a pair, else a wall or the
/// energy account.
fn locate_mechanics(w: &MechanicsWorld) -> String {
    if let Some(s) = bad_particle(w) {
        return s;
    }
    if let Some(s) = bad_pair(w) {
        return s;
    }
    for wl in &w.walls.walls {
        if ![wl.position, wl.velocity, wl.force]
            .iter()
            .all(|v| v.is_finite())
        {
            return format!(
                "the {:?} wall has a non-finite position, velocity or force ({:e} m, {:e} m/s, {:e} N)",
                wl.side, wl.position, wl.velocity, wl.force
            );
        }
    }
    format!("the energy account is non-finite: {:?}", w.energy)
}

/// Whether the mechanics' reductions of the last step are finite: the energy account (sums
/// over every pair and particle) and the wall forces (sums over every wall contact).
fn mechanics_finite(w: &MechanicsWorld) -> bool {
    w.energy
        .terms()
        .iter()
        .chain(&[w.time, w.dt])
        .chain(w.walls.walls.iter().map(|wl| &wl.force))
        .all(|v| v.is_finite())
}

fn non_finite(scene: &Scene, phase: &Phase, stage: Stage, what: String) -> CouplerError {
    CouplerError::NonFinite {
        phase: phase.name,
        stage: stage.name(),
        step: scene.world.step,
        what,
    }
}

/// The first particle whose temperature is non-finite.
fn bad_temperature(t: &[Real]) -> Option<String> {
    t.iter()
        .position(|v| !v.is_finite())
        .map(|i| format!("particle {i} has a non-finite temperature ({} °C)", t[i]))
}

/// The first domain whose fluid pressure or volume is non-finite.
fn bad_domain(scene: &Scene) -> Option<String> {
    let h = &scene.fluid.as_ref()?.hyd;
    let d = h.domains();
    (0..d.slots() as u32)
        .filter(|&f| d.is_domain(f))
        .find(|&f| !(h.pressure(f).is_finite() && h.fluid_volume(f).is_finite()))
        .map(|f| {
            format!(
                "domain {f} has a non-finite pressure or fluid volume ({:e} Pa, {:e} m³/m)",
                h.pressure(f),
                h.fluid_volume(f)
            )
        })
}

/// After `stage` of `phase` ran without error: whether the reductions it left are finite;
/// if not, the error naming what is at fault.
pub(crate) fn check(scene: &Scene, phase: &Phase, stage: Stage) -> Result<(), CouplerError> {
    let what = match stage {
        Stage::Mechanics | Stage::Temperature | Stage::Relax | Stage::Fluid
            if !mechanics_finite(&scene.world) =>
        {
            Some(locate_mechanics(&scene.world))
        }
        Stage::Heat => scene.heat.as_ref().and_then(|th| {
            (!(th.account.current.is_finite() && th.account.boundary_in.is_finite())).then(|| {
                bad_temperature(&th.state.temperature)
                    .unwrap_or_else(|| format!("the heat account is non-finite: {:?}", th.account))
            })
        }),
        Stage::Fluid => scene.fluid.as_ref().and_then(|f| {
            let a = f.hyd.account();
            (!a.balance_error().is_finite()).then(|| {
                bad_domain(scene)
                    .unwrap_or_else(|| format!("the fluid account is non-finite: {a:?}"))
            })
        }),
        _ => None,
    };
    match what {
        Some(w) => Err(non_finite(scene, phase, stage, w)),
        None => Ok(()),
    }
}

/// A stage's error `e`, turned into [`CouplerError::NonFinite`] naming the phase, the stage,
/// the step and the particle, pair or domain at fault when it is a physics crate's report of
/// a non-finite value; other errors are returned as they are.
pub(crate) fn name_failure(
    e: CouplerError,
    scene: &Scene,
    phase: &Phase,
    stage: Stage,
) -> CouplerError {
    let what = match &e {
        CouplerError::Mechanics(m @ MechanicsError::NonFinite { .. }) => {
            format!("{}; {m}", locate_mechanics(&scene.world))
        }
        CouplerError::Heat(h @ hotfrac_heat::HeatError::NonFinite { .. }) => {
            let t = scene.temperatures().unwrap_or(&[]);
            match bad_temperature(t) {
                Some(s) => format!("{s}; {h}"),
                None => h.to_string(),
            }
        }
        CouplerError::Fluid(f @ hotfrac_hydraulics::HydraulicError::NonFinite { .. }) => {
            match bad_domain(scene) {
                Some(s) => format!("{s}; {f}"),
                None => f.to_string(),
            }
        }
        _ => return e,
    };
    non_finite(scene, phase, stage, what)
}

/// Refuse a summary with a non-finite number: `summary.json` would hold `null` for it (JSON
/// has no NaN or infinity). A field the run does not produce stays `None` (not applicable,
/// or not reached: e.g. no breakdown, or too few rows in the 10–40 % range for E and ν).
pub(crate) fn check_summary(s: &hotfrac_core::record::Summary) -> Result<(), CouplerError> {
    let some = |v: Option<Real>| v.unwrap_or(0.0);
    let flow = s.steady_flow_in_out_m3_s.unwrap_or([0.0; 2]);
    let fields: [(&'static str, Real); 27] = [
        ("dt_s", s.dt_s),
        ("dt_stable_s", s.dt_stable_s),
        ("simulated_time_s", s.simulated_time_s),
        ("wall_seconds", s.wall_seconds),
        ("particle_steps_per_second", s.particle_steps_per_second),
        ("energy_balance_error", s.energy_balance_error),
        ("youngs_modulus_gpa", some(s.youngs_modulus_gpa)),
        ("poisson_ratio", some(s.poisson_ratio)),
        ("peak_stress_mpa", some(s.peak_stress_mpa)),
        ("residual_stress_mpa", some(s.residual_stress_mpa)),
        ("confining_stress_mpa", some(s.confining_stress_mpa)),
        ("tensile_strength_mpa", some(s.tensile_strength_mpa)),
        ("peak_strain", some(s.peak_strain)),
        (
            "mean_dn_over_omega_at_peak",
            some(s.mean_dn_over_omega_at_peak),
        ),
        ("conductivity_w_mk", some(s.conductivity_w_mk)),
        ("heat_balance_error", some(s.heat_balance_error)),
        ("treatment_temperature_c", some(s.treatment_temperature_c)),
        ("treatment_rate_c_per_min", some(s.treatment_rate_c_per_min)),
        ("breakdown_pressure_mpa", some(s.breakdown_pressure_mpa)),
        (
            "peak_borehole_pressure_mpa",
            some(s.peak_borehole_pressure_mpa),
        ),
        ("stabilised_pressure_mpa", some(s.stabilised_pressure_mpa)),
        ("borehole_volume_m3", some(s.borehole_volume_m3)),
        ("injected_volume_m3", some(s.injected_volume_m3)),
        ("fluid_balance_error", some(s.fluid_balance_error)),
        (
            "hydraulic_conductivity_m_s",
            some(s.hydraulic_conductivity_m_s),
        ),
        ("steady_flow_in_out_m3_s[0]", flow[0]),
        ("steady_flow_in_out_m3_s[1]", flow[1]),
    ];
    match fields.iter().find(|f| !f.1.is_finite()) {
        Some(&(field, value)) => Err(CouplerError::NonFiniteResult { field, value }),
        None => Ok(()),
    }
}

/// Every number the scene's kind reports is there (issue 11: `summary.json` never holds `null`
/// for a number that should exist; values that do not apply are left out of the file).
/// The list per kind is the table of docs/scenarios.md (`summary.json`).
pub(crate) fn check_required(
    s: &hotfrac_core::record::Summary,
    scenario: &hotfrac_scenario::Scenario,
) -> Result<(), CouplerError> {
    use hotfrac_scenario::LabTest;
    let kind = scenario.test.kind();
    let mut need: Vec<(&'static str, bool, &'static str, &str)> = Vec::new();
    let compression = matches!(
        scenario.test,
        LabTest::UniaxialCompression(_) | LabTest::BiaxialCompression(_)
    );
    let lab = compression || matches!(scenario.test, LabTest::DirectTension(_));
    if lab {
        need.push((
            "peak_strain",
            s.peak_strain.is_some(),
            "a recorded row of the loading",
            kind,
        ));
        need.push((
            "residual_stress_mpa",
            s.residual_stress_mpa.is_some(),
            "a recorded row of the loading",
            kind,
        ));
    }
    if compression {
        need.push((
            "peak_stress_mpa",
            s.peak_stress_mpa.is_some(),
            "a recorded row of the loading",
            kind,
        ));
        // E and ν need two rows between 10 and 40 % of the peak before it: a run stopped
        // early (a few hundred steps) has none, so they are left out then, not an error.
    }
    if matches!(scenario.test, LabTest::BiaxialCompression(_)) {
        need.push((
            "confining_stress_mpa",
            s.confining_stress_mpa.is_some(),
            "the scenario's σ3",
            kind,
        ));
    }
    if matches!(scenario.test, LabTest::DirectTension(_)) {
        need.push((
            "tensile_strength_mpa",
            s.tensile_strength_mpa.is_some(),
            "a recorded row of the loading",
            kind,
        ));
    }
    if matches!(scenario.test, LabTest::Conductivity(_)) {
        need.push((
            "conductivity_w_mk",
            s.conductivity_w_mk.is_some(),
            "a heat flux through the specimen at the end of the run (Eq. 30)",
            kind,
        ));
    }
    if matches!(
        scenario.test,
        LabTest::Injection(_) | LabTest::Permeability(_)
    ) {
        need.push((
            "fluid_balance_error",
            s.fluid_balance_error.is_some(),
            "the fluid account",
            kind,
        ));
    }
    if matches!(scenario.test, LabTest::Injection(_)) {
        for (field, v) in [
            ("peak_borehole_pressure_mpa", s.peak_borehole_pressure_mpa),
            ("injected_volume_m3", s.injected_volume_m3),
            ("borehole_volume_m3", s.borehole_volume_m3),
        ] {
            need.push((field, v.is_some(), "the borehole domain", kind));
        }
    }
    if scenario.treatment.is_some() {
        let t = "thermal treatment";
        need.push((
            "treatment_temperature_c",
            s.treatment_temperature_c.is_some(),
            "the scenario's treatment",
            t,
        ));
        need.push((
            "treatment_rate_c_per_min",
            s.treatment_rate_c_per_min.is_some(),
            "the scenario's treatment",
            t,
        ));
    }
    if scenario.heat.is_some() && (scenario.treatment.is_some() || !lab) {
        need.push((
            "heat_balance_error",
            s.heat_balance_error.is_some(),
            "the heat account",
            "heat",
        ));
    }
    match need.into_iter().find(|n| !n.1) {
        Some((field, _, why, kind)) => Err(CouplerError::MissingResult {
            field,
            kind: kind.to_string(),
            why,
        }),
        None => Ok(()),
    }
}
