//! Heat exchange between the rock and the injected fluid through the coupler (MODEL §6,
//! Eq. 25–27): exact heat balance over injections whose domains merge and split, the heated
//! specimen's borehole wall cooled by the 25 °C fluid, the temperature laws acting during
//! injection, and a hard case (800 °C rock, 0.1 mPa·s fluid, 0.01 m³/s) that would catch a
//! blow-up, a NaN or lost heat.

use hotfrac_core::record::RunRecord;
use hotfrac_coupler::{pack, run_lab, Silent};
use hotfrac_heat::HeatScheme;
use hotfrac_hydraulics::HydraulicParameters;
use hotfrac_scenario::{HeatSettings, Injection, InjectionSource, LabTest, Scenario, Treatment};
use hotfrac_tests::{assert_series_finite, small_random};

/// A 16 × 16 mm specimen (R_min 0.5 mm, a few hundred discs) with a 2 mm borehole, isotropic
/// 5 MPa, injected at `rate` for `time_s`, with heat; heated to `t_c` by a fast furnace
/// treatment without cooling when `t_c` > 25.
fn heated_injection(t_c: f64, rate: f64, time_s: f64) -> Scenario {
    let mut s = small_random(LabTest::default(), 1, 50);
    s.name = format!("heated_injection_{t_c}");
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
    s.heat = Some(HeatSettings {
        scheme: HeatScheme::implicit(2000.0),
        ..Default::default()
    });
    if t_c > 25.0 {
        s.treatment = Some(Treatment {
            target_c: t_c,
            rate_c_per_min: 20.0,
            increment_c: 100.0,
            relax_max_steps: 300,
            soak_tolerance_c: 5.0,
            cool: false,
            ..Default::default()
        });
    }
    s
}

fn run(s: &Scenario) -> RunRecord {
    let p = pack(s).unwrap();
    run_lab(s, &p, &mut Silent).unwrap_or_else(|e| panic!("{}: {e}", s.name))
}

fn runs(rec: &RunRecord, stage: &str) -> u64 {
    rec.summary
        .stages
        .iter()
        .find(|c| c.stage == stage)
        .map_or(0, |c| c.runs)
}

fn last_temperatures(r: &RunRecord) -> Vec<f64> {
    r.frames
        .last()
        .and_then(|f| f.fields.iter().find(|(n, _)| n == "temperature_c"))
        .map(|(_, v)| v.clone())
        .expect("the last frame carries temperatures")
}

/// Room-temperature rock and 25 °C fluid: the heat stages run, and nothing moves the
/// temperatures off 25 °C (a fault in the exchange would create or lose heat here first).
#[test]
fn fluid_at_the_rock_temperature_changes_nothing() {
    let r = run(&heated_injection(25.0, 1e-3, 2e-4));
    assert_series_finite(&r);
    assert!(runs(&r, "heat") > 0 && runs(&r, "temperature") > 0);
    let t = last_temperatures(&r);
    assert!(t.iter().all(|&x| (x - 25.0).abs() < 1e-9), "{t:?}");
    let e = r.summary.heat_balance_error.unwrap();
    assert!(e < 1e-12, "heat balance error {e:e}");
}

/// A specimen heated to 400 °C (furnace, no cooling), then injected with 25 °C fluid: the
/// borehole wall cools, nothing leaves the range [25, 400] °C, and rock and fluid together
/// balance to round-off.
#[test]
fn injected_fluid_cools_the_heated_borehole_wall_and_heat_balances() {
    let r = run(&heated_injection(400.0, 1e-3, 5e-4));
    assert_series_finite(&r);
    let s = &r.summary;
    let e = s.heat_balance_error.unwrap();
    assert!(e < 1e-10, "heat balance error {e:e}");
    let [before, after] = s.borehole_wall_mean_c.unwrap();
    assert!(before > 390.0, "wall at {before} °C before injection");
    // Eq. 25 bounds the cooling: a wall grain of radius r ≥ R_min loses at most h × its whole
    // circumference 2πr × (T − T_f) per unit time, so in 0.5 ms it cools by less than
    // 2 h t (T − T_f)/(ρ_g r c_g) = 1.55 °C (h 5000, ρ_g 2630, c_g 920, r 0.5 mm); the borehole
    // side of its circle is about half of it, so it must cool by a good fraction of that.
    let bound = 2.0 * 5000.0 * 5e-4 * (before - 25.0) / (2630.0 * 0.5e-3 * 920.0);
    assert!(
        after < before - 0.2 * bound && after > before - bound,
        "wall {before} → {after} °C (bound {bound} °C)"
    );
    assert!(s.fluid_heat_to_rock_j.unwrap() < 0.0);
    let t = last_temperatures(&r);
    assert!(
        t.iter().all(|&x| (25.0 - 1e-6..=400.0 + 5.0).contains(&x)),
        "{:?}",
        t.iter()
            .cloned()
            .fold((f64::MAX, f64::MIN), |a, x| (a.0.min(x), a.1.max(x)))
    );
}

/// The hard case: 800 °C rock, 0.1 mPa·s fluid at 0.01 m³/s into a 2 mm borehole of weak rock
/// (bonds break, domains merge and split): finite, balanced to round-off, temperatures within
/// the range of the rock and the fluid.
#[test]
fn hot_rock_fast_thin_fluid_stays_finite_and_balanced() {
    let mut s = heated_injection(800.0, 1e-2, 3e-4);
    s.material.bond_tensile_strength_pa = 2e6;
    s.fluid.as_mut().unwrap().viscosity_pa_s = 1e-4;
    let r = run(&s);
    assert_series_finite(&r);
    assert!(!r.cracks.is_empty(), "the hard case must break bonds");
    let e = r.summary.heat_balance_error.unwrap();
    assert!(e < 1e-10, "heat balance error {e:e}");
    let t = last_temperatures(&r);
    assert!(t
        .iter()
        .all(|x| x.is_finite() && (25.0 - 1e-6..=805.0).contains(x)));
    let [before, after] = r.summary.borehole_wall_mean_c.unwrap();
    assert!(after < before, "{before} → {after}");
    // Every crack of the run has one cause, counted in the summary.
    let sm = &r.summary;
    assert_eq!(
        sm.thermal_cracks + sm.cooling_cracks + sm.hydraulic_cracks + sm.load_cracks,
        r.cracks.len()
    );
    assert!(
        sm.hydraulic_cracks > 0,
        "fluid pressure must break bonds here"
    );
}

/// Cracks by cause: with a cooling threshold below any cooling the run has, every crack of
/// the injection beside a cooled pair and no pressurised domain is a cooling crack, so the
/// count can only grow against the default threshold; pressure cracks do not change (the
/// rule gives pressure precedence). The same run with the threshold above any cooling has
/// none.
#[test]
fn cracks_by_cause_follow_the_cooling_threshold() {
    let base = {
        let mut s = heated_injection(800.0, 1e-2, 3e-4);
        s.material.bond_tensile_strength_pa = 2e6;
        s
    };
    let with = |delta: f64| {
        let mut s = base.clone();
        if let LabTest::Injection(i) = &mut s.test {
            i.cooling_crack_delta_c = delta;
        }
        run(&s).summary
    };
    let (low, high) = (with(1e-9), with(1e3));
    assert_eq!(high.cooling_cracks, 0);
    assert!(low.cooling_cracks > 0, "the borehole wall cools and cracks");
    assert_eq!(low.hydraulic_cracks, high.hydraulic_cracks);
    assert_eq!(
        low.cooling_cracks + low.load_cracks,
        high.cooling_cracks + high.load_cracks
    );
}

/// The mechanical energy account of a heated, viscous injection closes (TARGETS.md: a run
/// whose balance error exceeds its tolerance fails; the suite's tolerance is 5 %): rock heated
/// to 600 °C (Eq. 10 takes 90 % of the contact stiffness), confined at 30 MPa, 100 mPa·s fluid.
/// The account books the work of the walls, of the fluid's pressure and channel-shear forces
/// (Eq. 19–20) and of every change of radius and stiffness of the temperature laws; before
/// the contacts' memory followed the stiffness change (`MechanicsWorld::update_geometry`), the
/// loss of stiffness was booked twice and this scene missed its balance.
#[test]
fn heated_viscous_injection_closes_its_energy_balance() {
    let mut s = heated_injection(600.0, 1e-3, 5e-4);
    s.fluid.as_mut().unwrap().viscosity_pa_s = 0.1;
    if let LabTest::Injection(inj) = &mut s.test {
        inj.sigma_x_mpa = 30.0;
        inj.sigma_y_mpa = 30.0;
    }
    let r = run(&s);
    assert_series_finite(&r);
    let e = r.summary.energy_balance_error;
    assert!(e < 0.01, "energy balance error {e:e}");
    let f = r.summary.fluid_balance_error.unwrap();
    assert!(f < 1e-12, "fluid balance error {f:e}");
}
