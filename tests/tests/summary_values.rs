//! `summary.json` never holds `null` (issue 11 item 3): a value that does not apply to the
//! scene is left out of the file, a value the scene's kind reports is there (or the run is an
//! error naming it). A small scene of each kind: UCS, biaxial, direct tension, a furnace
//! treatment and UCS, an injection, a conductivity test.

use hotfrac_coupler::Scenario;
use hotfrac_scenario::LabTest;
use hotfrac_tests::{
    biaxial, fresh_dir, quick_tension, quick_ucs, scenario_file, small_injection, small_random,
    small_treated,
};
use std::path::Path;

/// Run `s` with the CLI's writer into a fresh directory; the text of its `summary.json`.
fn summary_text(s: &Scenario) -> (String, serde_json::Value) {
    let dir = fresh_dir(&format!("summary-values-{}", s.name));
    hotfrac_cli::run_scenario(s, Path::new("."), &dir, false)
        .unwrap_or_else(|e| panic!("{}: {e:#}", s.name));
    let text = std::fs::read_to_string(dir.join("summary.json")).unwrap();
    let value: serde_json::Value = serde_json::from_str(&text).unwrap();
    let _ = std::fs::remove_dir_all(&dir);
    (text, value)
}

/// The summary has no `null` and holds every key of `present`, none of `absent`.
fn check(s: &Scenario, present: &[&str], absent: &[&str]) {
    let (text, v) = summary_text(s);
    assert!(!text.contains("null"), "{}: a null in\n{text}", s.name);
    for k in present {
        assert!(
            v.get(k).is_some_and(|x| !x.is_null()),
            "{}: no `{k}` in\n{text}",
            s.name
        );
    }
    for k in absent {
        assert!(
            v.get(k).is_none(),
            "{}: `{k}` does not apply, in\n{text}",
            s.name
        );
    }
}

#[test]
fn lab_tests_write_their_numbers_and_leave_out_the_others() {
    let mut ucs = quick_ucs(1500);
    ucs.name = "sv_ucs".into();
    // (1 500 steps stop before two rows lie in 10–40 % of the peak, so E and ν are left out
    // rather than required: docs/scenarios.md.)
    check(
        &ucs,
        &[
            "peak_stress_mpa",
            "peak_strain",
            "residual_stress_mpa",
            "energy_balance_error",
        ],
        &[
            "tensile_strength_mpa",
            "confining_stress_mpa",
            "conductivity_w_mk",
            "heat_balance_error",
            "fluid_balance_error",
            "breakdown_pressure_mpa",
        ],
    );
    let mut bx = small_random(biaxial(5.0, 0.5, 1500), 1500, 50);
    bx.name = "sv_biaxial".into();
    check(
        &bx,
        &["peak_stress_mpa", "confining_stress_mpa"],
        &["tensile_strength_mpa"],
    );
    let mut ten = quick_tension(1500);
    ten.name = "sv_tension".into();
    check(
        &ten,
        &["tensile_strength_mpa", "peak_strain", "residual_stress_mpa"],
        &["peak_stress_mpa", "youngs_modulus_gpa", "poisson_ratio"],
    );
}

#[test]
fn a_furnace_treatment_writes_its_numbers() {
    let mut s = small_treated(1500);
    s.name = "sv_treated".into();
    check(
        &s,
        &[
            "treatment_temperature_c",
            "treatment_rate_c_per_min",
            "heat_balance_error",
            "peak_stress_mpa",
            "youngs_modulus_gpa",
        ],
        &["fluid_balance_error", "conductivity_w_mk"],
    );
}

#[test]
fn an_injection_writes_its_numbers() {
    let mut s = small_injection();
    s.name = "sv_injection".into();
    check(
        &s,
        &[
            "peak_borehole_pressure_mpa",
            "injected_volume_m3",
            "borehole_volume_m3",
            "fluid_balance_error",
        ],
        &[
            "youngs_modulus_gpa",
            "peak_stress_mpa",
            "treatment_temperature_c",
        ],
    );
}

#[test]
fn a_conductivity_test_writes_its_numbers() {
    let mut s = scenario_file("conductivity.ron");
    s.name = "sv_conductivity".into();
    s.specimen.width_m = 10e-3;
    s.specimen.height_m = 20e-3;
    if let LabTest::Conductivity(k) = &mut s.test {
        k.duration_s = 30.0;
        k.layers = 4;
    }
    check(
        &s,
        &["conductivity_w_mk", "heat_balance_error"],
        &[
            "peak_stress_mpa",
            "fluid_balance_error",
            "youngs_modulus_gpa",
        ],
    );
}
