//! The `cycled` treatment of MODEL §6 (issue 9 item 4): a fixed budget of mechanical steps per
//! minute of furnace time, spent as the temperatures rise, with no wait for equilibrium.

use hotfrac_core::record::RunRecord;
use hotfrac_core::{Real, ROOM_TEMPERATURE_C};
use hotfrac_coupler::thermal::ThermalRun;
use hotfrac_coupler::treatment::{relax, TreatState};
use hotfrac_coupler::{pack, world_from_packing, Schedule, Silent, Stage};
use hotfrac_mechanics::{MechanicsPipeline, MechanicsWorld, WallControl};
use hotfrac_scenario::{
    ExpansionDistribution, HeatSettings, Scenario, Treatment, TreatmentMechanics,
};
use hotfrac_tests::{fresh_dir, quick_ucs, run, small_ron, write_file};

/// A small treated UCS scene: 25 → 225 °C at `rate` °C/min in 50 °C increments, cooled.
fn treated(mechanics: TreatmentMechanics, rate: Real) -> Scenario {
    let mut s = quick_ucs(300);
    s.name = "cycled".into();
    s.heat = Some(HeatSettings {
        scheme: hotfrac_heat::HeatScheme::implicit(2000.0),
        ..Default::default()
    });
    s.treatment = Some(Treatment {
        target_c: 225.0,
        rate_c_per_min: rate,
        increment_c: 50.0,
        relax_max_steps: 400,
        mechanics,
        ..Default::default()
    });
    s
}

fn runs_of(rec: &RunRecord, stage: Stage) -> u64 {
    rec.summary
        .stages
        .iter()
        .find(|c| c.stage == stage.name())
        .map_or(0, |c| c.runs)
}

#[test]
fn a_cycled_treatment_spends_its_budget_exactly() {
    // 73.3 steps per minute at 20 °C/min: 183.25 steps per 50 °C increment, so the budget's
    // floor matters at every increment and the last, shorter increment of each ramp.
    let n = 73.3;
    let s = treated(
        TreatmentMechanics::Cycled {
            steps_per_minute: n,
        },
        20.0,
    );
    let sch = Schedule::for_scenario(&s);
    assert!(
        !sch.has(Stage::Relax),
        "a cycled treatment has no relax stage"
    );
    let text = sch.to_string();
    assert!(text.contains("73.3 steps per furnace minute"), "{text}");
    assert!(text.contains("3.665 steps per °C"), "{text}");
    let (_, rec) = run(&s);
    let th = rec.thermal().expect("a thermal record");
    let minutes: Real = th.stages.iter().map(|st| st.duration_s).sum::<Real>() / 60.0;
    let spent: u64 = th.stages.iter().map(|st| st.mechanical_steps).sum();
    let increments: u64 = th.stages.iter().map(|st| st.increments).sum();
    // 200 °C up and down at 20 °C/min is 20 min, plus the soak holds of 2.5 min each.
    assert!(minutes >= 20.0, "{minutes} min");
    assert_eq!(spent, (n * minutes).floor() as u64, "{minutes} min");
    // The executor's counters: no relaxation ran, one temperature stage per increment, and
    // every mechanical step outside the lab phases is the treatment's budget.
    assert_eq!(runs_of(&rec, Stage::Relax), 0);
    assert_eq!(runs_of(&rec, Stage::Temperature), increments);
    assert_eq!(rec.summary.steps - runs_of(&rec, Stage::Mechanics), spent);
    // The thermal series' per-increment steps add up to the same budget.
    let col = th.series.column("relax_steps").expect("steps column");
    assert_eq!(col.iter().sum::<Real>() as u64, spent);
    // Per stage: ⌊N t⌋ at its end minus ⌊N t⌋ at its start.
    let mut t0 = 0.0;
    for st in &th.stages {
        let t1 = t0 + st.duration_s / 60.0;
        let expected = (n * t1).floor() as u64 - (n * t0).floor() as u64;
        assert_eq!(st.mechanical_steps, expected, "stage {}", st.name);
        t0 = t1;
    }
}

#[test]
fn quasi_static_stays_the_default_and_relaxes() {
    assert_eq!(
        Treatment::default().mechanics,
        TreatmentMechanics::QuasiStatic
    );
    let s = treated(TreatmentMechanics::QuasiStatic, 20.0);
    let sch = Schedule::for_scenario(&s);
    assert!(sch.has(Stage::Relax));
    assert!(sch
        .to_string()
        .contains("mechanics relaxed after every 50 °C"));
}

#[test]
fn the_mechanics_field_is_read_and_unknown_fields_are_refused() {
    let dir = fresh_dir("cycled_ron");
    let heat = "heat: (scheme: implicit(max_step_s: 600.0, tolerance: 1e-10)),";
    let ok = write_file(
        &dir,
        "ok.ron",
        &small_ron(&format!(
            "{heat}\n  treatment: (target_c: 100.0, mechanics: cycled(steps_per_minute: 30.0)),"
        )),
    );
    let s = hotfrac_io::scenario::load_scenario(&ok).expect("a valid cycled treatment");
    assert_eq!(
        s.treatment.map(|t| t.mechanics),
        Some(TreatmentMechanics::Cycled {
            steps_per_minute: 30.0
        })
    );
    let omitted = write_file(
        &dir,
        "omitted.ron",
        &small_ron(&format!("{heat}\n  treatment: (target_c: 100.0),")),
    );
    let s = hotfrac_io::scenario::load_scenario(&omitted).expect("valid");
    assert_eq!(
        s.treatment.map(|t| t.mechanics),
        Some(TreatmentMechanics::QuasiStatic)
    );
    let unknown = write_file(
        &dir,
        "unknown.ron",
        &small_ron(&format!(
            "{heat}\n  treatment: (mechanics: cycled(steps_per_minute: 30.0, steps: 2)),"
        )),
    );
    let e = hotfrac_io::scenario::load_scenario(&unknown)
        .expect_err("an unknown field of cycled")
        .to_string();
    assert!(e.contains("steps"), "{e}");
    let small = write_file(
        &dir,
        "small.ron",
        &small_ron(&format!(
            "{heat}\n  treatment: (mechanics: cycled(steps_per_minute: 0.2)),"
        )),
    );
    let e = hotfrac_io::scenario::load_scenario(&small)
        .expect_err("a budget below one step per minute")
        .to_string();
    assert!(
        e.contains("treatment.mechanics.cycled.steps_per_minute") && e.contains("1e6"),
        "{e}"
    );
}

/// A free specimen with a wide α spread, its heat state and a treatment of `mechanics`.
fn furnace(
    mechanics: TreatmentMechanics,
) -> (MechanicsWorld, MechanicsPipeline, ThermalRun, TreatState) {
    let mut s = quick_ucs(1);
    let h = HeatSettings {
        expansion: ExpansionDistribution::TruncatedNormal {
            mean: 3e-6,
            sd: 2e-6,
            min: 1e-7,
            max: 6e-6,
        },
        scheme: hotfrac_heat::HeatScheme::implicit(2000.0),
        ..Default::default()
    };
    s.heat = Some(h.clone());
    let tr = Treatment {
        relax_max_steps: 20_000,
        mechanics,
        ..Default::default()
    };
    let p = pack(&s).expect("packing");
    let mut w = world_from_packing(&p, &s.material, &s.integration, [WallControl::Absent; 4])
        .expect("world");
    let mut pipe = MechanicsPipeline::new(&w);
    pipe.update_time_step(&mut w);
    relax(&mut w, &mut pipe, 1e-4, 20_000).expect("relax");
    let th = ThermalRun::new(&w, &h, s.seed, ROOM_TEMPERATURE_C);
    let b = [0.0, 0.0, s.specimen.width_m, s.specimen.height_m];
    let ts = TreatState::new(&w, &th, &tr, b);
    (w, pipe, th, ts)
}

/// Heat to `to_c` and cool back to 25 °C at `rate` °C/min in 10 °C increments: the largest
/// bond normal force at the end of any heating increment, N/m, and the bonds broken.
fn heat_and_cool(mechanics: TreatmentMechanics, rate: Real, to_c: Real) -> (Real, usize) {
    let (mut w, mut pipe, mut th, mut ts) = furnace(mechanics);
    let mut max_fn: Real = 0.0;
    for (to, report) in [(to_c, "heat"), (ROOM_TEMPERATURE_C, "cool")] {
        ts.begin_phase(&w, report);
        while !ts.furnace_reached(to) {
            ts.heat(&mut th, to, rate, 10.0, false).expect("heat");
            ts.apply_temperatures(&mut th, &mut w, &mut pipe)
                .expect("temperatures");
            if mechanics == TreatmentMechanics::QuasiStatic {
                ts.relax(&mut th, &mut w, &mut pipe).expect("relax");
            }
            ts.measure(&th, &w, report, report, &mut Silent);
            if report == "heat" {
                let f = w
                    .bonds
                    .state
                    .iter()
                    .filter(|b| b.alive)
                    .map(|b| b.fn_.abs())
                    .fold(0.0, Real::max);
                max_fn = max_fn.max(f);
            }
        }
        ts.end_phase(&w, &th, report, false, &mut hotfrac_coupler::Silent);
    }
    let broken = w.bonds.state.iter().filter(|b| !b.alive).count();
    (max_fn, broken)
}

#[test]
fn a_fast_cycled_treatment_loads_bonds_more_than_a_quasi_static_one() {
    // The same specimen heated to 200 °C (below T_th: no stiffness loss, no Eq. 11 gain) and
    // cooled, quasi-static and cycled at 5 steps per minute at 20 °C/min (0.25 steps per °C): the
    // grains grow and shrink faster than the rock settles, so at the same furnace temperatures
    // the bonds carry larger forces, and the lagging contraction breaks bonds that the
    // quasi-static path leaves intact.
    let (qs_fn, qs_broken) = heat_and_cool(TreatmentMechanics::QuasiStatic, 20.0, 200.0);
    let (cy_fn, cy_broken) = heat_and_cool(
        TreatmentMechanics::Cycled {
            steps_per_minute: 5.0,
        },
        20.0,
        200.0,
    );
    println!(
        "quasi-static: {qs_fn} N/m, {qs_broken} broken; cycled: {cy_fn} N/m, {cy_broken} broken"
    );
    assert!(
        cy_fn > 1.5 * qs_fn && cy_broken > qs_broken,
        "largest bond force at the end of a heating increment: quasi-static {qs_fn} N/m, cycled {cy_fn} N/m; bonds broken {qs_broken} / {cy_broken}"
    );
}
