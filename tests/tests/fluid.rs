//! Fluid scenes through the coupler (MODEL §5, §7): conservation, the frozen-rock closed form,
//! determinism at any thread count, a stage left out, and hard cases (fast injection into a
//! small borehole, low viscosity in open cracks) that would catch a blow-up, a NaN or a lost
//! drop of fluid.

use hotfrac_core::record::RunRecord;
use hotfrac_coupler::{pack, run_lab, run_with_schedule, Schedule, Silent, Stage};
use hotfrac_hydraulics::{HydraulicParameters, Integrator};
use hotfrac_scenario::{Injection, InjectionSource, LabTest, Scenario};
use hotfrac_tests::{assert_series_finite, small_random, summary_bits, with_threads};

/// A 16 × 16 mm specimen (R_min 0.5 mm, a few hundred discs) with a 2 mm borehole, isotropic
/// 5 MPa, injected at `rate` for `time_s`.
fn injection(rate: f64, time_s: f64) -> Scenario {
    let mut s = small_random(LabTest::default(), 1, 50);
    s.name = "small_injection".into();
    s.specimen.width_m = 0.016;
    s.specimen.height_m = 0.016;
    s.test = LabTest::Injection(Injection {
        borehole_radius_m: 2e-3,
        source: InjectionSource::Rate(rate),
        max_time_s: time_s,
        stable_window_s: 0.2 * time_s,
        consolidation_steps: 3000,
        ..Injection::default()
    });
    s.fluid = Some(HydraulicParameters::default());
    s
}

fn runs(rec: &RunRecord, stage: &str) -> u64 {
    rec.summary
        .stages
        .iter()
        .find(|c| c.stage == stage)
        .map_or(0, |c| c.runs)
}

fn run(s: &Scenario) -> RunRecord {
    let p = pack(s).unwrap();
    run_lab(s, &p, &mut Silent).unwrap_or_else(|e| panic!("{}: {e}", s.name))
}

#[test]
fn an_injection_conserves_fluid_and_its_pressure_rises() {
    let r = run(&injection(1e-3, 3e-4));
    assert_series_finite(&r);
    let e = r.summary.fluid_balance_error.unwrap();
    assert!(e < 1e-9, "fluid balance error {e:e}");
    let p = r.series.column("borehole_pressure_mpa").unwrap();
    assert!(p.last().unwrap() > &1.0, "{p:?}");
    let injected = r.summary.injected_volume_m3.unwrap();
    assert!(
        (injected - 1e-3 * 3e-4).abs() < 1e-3 * 3e-4 * 0.02,
        "{injected:e}"
    );
    assert!(runs(&r, "fluid") > 0);
    assert!(r.physics("fluid").is_some_and(|f| !f.cells.is_empty()));
}

#[test]
fn a_frozen_sealed_rock_pressurises_as_kf_q_t_over_vb() {
    let mut s = injection(1e-3, 1e-4);
    if let LabTest::Injection(i) = &mut s.test {
        i.rigid = true;
    }
    // A fluid this viscous keeps the seepage into the dry pores below 1e-10 of the injected
    // volume: the borehole alone takes the fluid.
    s.fluid.as_mut().unwrap().viscosity_pa_s = 1e3;
    let r = run(&s);
    let vb = r.summary.borehole_volume_m3.unwrap();
    let kf = HydraulicParameters::default().bulk_modulus_pa;
    let t = r.series.column("time_s").unwrap();
    let p = r.series.column("borehole_pressure_mpa").unwrap();
    assert!(t.len() > 10);
    for (ti, pi) in t.iter().zip(&p) {
        let exact = kf * 1e-3 * ti / vb * 1e-6;
        assert!(
            (pi - exact).abs() <= 1e-9 * exact,
            "t {ti:e}: {pi} MPa against {exact}"
        );
    }
    assert!(r.cracks.is_empty());
}

#[test]
fn an_injection_is_bit_identical_at_one_and_two_threads() {
    let s = injection(1e-2, 2e-4);
    let p = pack(&s).unwrap();
    let a = with_threads(1, || run_lab(&s, &p, &mut Silent).unwrap());
    let b = with_threads(2, || run_lab(&s, &p, &mut Silent).unwrap());
    assert_eq!(summary_bits(&a.summary), summary_bits(&b.summary));
    let bits = |r: &RunRecord| -> Vec<u64> {
        r.series
            .rows
            .iter()
            .flatten()
            .map(|v| v.to_bits())
            .collect()
    };
    assert_eq!(bits(&a), bits(&b));
    assert_eq!(a.cracks, b.cracks);
    assert_eq!(a.physics("fluid"), b.physics("fluid"));
}

#[test]
fn an_injection_without_its_fluid_stage_injects_nothing() {
    let s = injection(1e-3, 1e-4);
    let p = pack(&s).unwrap();
    let cut = Schedule::for_scenario(&s).without(Stage::Fluid);
    let r = run_with_schedule(&s, &p, &cut, &mut Silent).unwrap();
    assert_eq!(runs(&r, "fluid"), 0);
    assert_eq!(r.summary.injected_volume_m3, Some(0.0));
    assert!(r
        .series
        .column("borehole_pressure_mpa")
        .unwrap()
        .iter()
        .all(|&v| v == 0.0));
    // A lab test schedules no fluid stage at all.
    let lab = Schedule::for_scenario(&hotfrac_tests::quick_ucs(100));
    assert!(!lab.has(Stage::Fluid));
}

#[test]
fn fast_injection_into_a_small_borehole_breaks_down_and_stays_finite_and_conserved() {
    // 0.01 m³/s per metre into a 2 mm borehole: the pressure rises by hundreds of MPa per ms.
    let r = run(&injection(1e-2, 1e-3));
    assert_series_finite(&r);
    let e = r.summary.fluid_balance_error.unwrap();
    assert!(e < 1e-9, "fluid balance error {e:e}");
    assert!(r.summary.energy_balance_error.is_finite());
    assert!(
        r.summary.breakdown_pressure_mpa.is_some(),
        "no breakdown: {:?}",
        r.summary.stop_reason
    );
    assert!(!r.cracks.is_empty());
}

#[test]
fn low_viscosity_fluid_with_the_explicit_integrator_picks_its_substeps_or_refuses() {
    // 0.1 mPa·s in the cracks a fast injection opens: the explicit bound falls as w⁻³. The
    // integrator must either take its own sub-steps (and conserve) or refuse with an error
    // that names the limit; it must never return a non-finite state.
    let mut s = injection(1e-2, 1e-3);
    s.fluid.as_mut().unwrap().integrator = Integrator::Explicit;
    let p = pack(&s).unwrap();
    match run_lab(&s, &p, &mut Silent) {
        Ok(r) => {
            assert_series_finite(&r);
            let e = r.summary.fluid_balance_error.unwrap();
            assert!(e < 1e-9, "fluid balance error {e:e}");
        }
        Err(e) => {
            let m = e.to_string();
            assert!(m.contains("fluid"), "{m}");
            assert!(
                m.contains("sub-step") || m.contains("substep") || m.contains("stable"),
                "{m}"
            );
        }
    }
}

/// After breakdown the fracture reaches the rim, the rim fills to the confining stress and the
/// jacket lifts (no disc touches the walls): the rim fluid then holds the walls, and the servo
/// must count its stiffness (K_f × wall length × perimeter / V_r, `hold_jacket`). Without it the
/// walls touched nothing, had the gain of a zero stiffness and moved in and out at the servo's
/// maximum speed every fluid step, the rim and borehole pressures swung by about ±11 % around σ
/// and the run never met the stop rule; the wall work booked by the forward rule over those
/// swings left the energy account 16–24 % off (docs/hydraulic-fracturing.md, 25 °C 5 MPa).
/// Here: the pressure settles (the stop rule, every pressure of its window within 1 % of the
/// peak) at the jacket's σ within 5 %, and the energy account closes to 1 %.
#[test]
fn a_lifted_jacket_settles_the_borehole_pressure_at_sigma() {
    let mut s = injection(1e-2, 4e-3);
    if let LabTest::Injection(i) = &mut s.test {
        i.stable_window_s = 2e-4;
    }
    let r = run(&s);
    let e = r.summary.energy_balance_error;
    let rim = r.series.column("rim_pressure_mpa").unwrap();
    assert!(
        r.summary.breakdown_pressure_mpa.is_some(),
        "{}",
        r.summary.stop_reason
    );
    assert!(
        r.summary.stop_reason.contains("stabilised"),
        "{}",
        r.summary.stop_reason
    );
    let last_rim = *rim.last().unwrap();
    assert!((last_rim - 5.0).abs() < 0.25, "rim {last_rim} MPa");
    let end = r.summary.stabilised_pressure_mpa.unwrap();
    assert!((end - 5.0).abs() < 0.25, "stabilised at {end} MPa");
    assert!(e < 0.01, "energy balance error {e:e}");
}
