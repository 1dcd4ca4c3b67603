//! Shared helpers of the workspace integration tests.
//!
//! Every helper builds a *small* scene in code (a few hundred discs, a few thousand steps) so
//! that the whole test crate runs in well under three minutes in release mode on two cores.
//! Tests that need a file on disk write the scenario with [`write_file`] into a fresh
//! directory from [`fresh_dir`].

use hotfrac_core::record::{RunRecord, Summary};
use hotfrac_coupler::{pack, run_lab, Silent};
use hotfrac_packing::Packing;
use hotfrac_scenario::{
    Biaxial, HeatSettings, HexagonalPacking, InjectionSource, LabTest, Loading, PackingSource,
    RandomPacking, Scenario, Tension, Treatment,
};
use std::path::{Path, PathBuf};

/// Width of the small test specimens, m.
pub const WIDTH_M: f64 = 10e-3;
/// Height of the small test specimens, m.
pub const HEIGHT_M: f64 = 20e-3;
/// Minimum radius of the small random packings, m.
pub const R_MIN_M: f64 = 0.5e-3;

/// A small random specimen (10 × 20 mm, R_min 0.5 mm, a few hundred discs) with the default
/// material and integration, the given test, seed 7, and short stop conditions:
/// `max_steps` loading steps, a row every `every_steps` steps.
pub fn small_random(test: LabTest, max_steps: u64, every_steps: u64) -> Scenario {
    let mut s = Scenario {
        name: "small".into(),
        seed: 7,
        test,
        ..Scenario::default()
    };
    s.specimen.width_m = WIDTH_M;
    s.specimen.height_m = HEIGHT_M;
    s.specimen.packing = PackingSource::Random(RandomPacking {
        r_min_m: R_MIN_M,
        ..RandomPacking::default()
    });
    s.stop.max_steps = max_steps;
    s.record.every_steps = every_steps;
    s
}

/// A small hexagonal-lattice specimen of radius 0.5 mm otherwise like [`small_random`], in a
/// box that the lattice fills exactly (about 10 × 20 mm: 10 discs a row, 23 rows), so the
/// walls touch the outer discs.
pub fn small_hex(test: LabTest, max_steps: u64, every_steps: u64) -> Scenario {
    let r = R_MIN_M;
    let mut s = small_random(test, max_steps, every_steps);
    s.name = "small_hex".into();
    s.specimen.width_m = 2.0 * r * 10.0 + r;
    s.specimen.height_m = 2.0 * r + 22.0 * 3f64.sqrt() * r;
    s.specimen.packing = PackingSource::Hexagonal(HexagonalPacking { radius_m: r });
    s
}

/// Uniaxial compression at `velocity_m_s` after `settle_steps` steps of settling.
pub fn ucs(velocity_m_s: f64, settle_steps: u64) -> LabTest {
    LabTest::UniaxialCompression(Loading {
        velocity_m_s,
        settle_steps,
    })
}

/// Biaxial compression at σ3 = `confining_mpa`, loading at `velocity_m_s`, with at most
/// `consolidation_steps` of consolidation (tolerance 0.05).
pub fn biaxial(confining_mpa: f64, velocity_m_s: f64, consolidation_steps: u64) -> LabTest {
    LabTest::BiaxialCompression(Biaxial {
        confining_mpa,
        velocity_m_s,
        consolidation_steps,
        consolidation_tolerance: 0.05,
    })
}

/// Direct tension at `velocity_m_s` with the default grip bands.
pub fn tension(velocity_m_s: f64) -> LabTest {
    LabTest::DirectTension(Tension {
        velocity_m_s,
        ..Tension::default()
    })
}

/// A small UCS scene that reaches its peak quickly: random packing, loading at 0.5 m/s after
/// 500 settling steps, at most `max_steps` loading steps, a row every 50 steps.
pub fn quick_ucs(max_steps: u64) -> Scenario {
    let mut s = small_random(ucs(0.5, 500), max_steps, 50);
    s.name = "quick_ucs".into();
    s
}

/// A small direct tension scene: random packing, grips pulled apart at 0.5 m/s, at most
/// `max_steps` loading steps, a row every 50 steps.
pub fn quick_tension(max_steps: u64) -> Scenario {
    let mut s = small_random(tension(0.5), max_steps, 50);
    s.name = "quick_tension".into();
    s
}

/// Pack and run a scenario in memory (no files), panicking with the error on failure.
pub fn run(s: &Scenario) -> (Packing, RunRecord) {
    let p = pack(s).unwrap_or_else(|e| panic!("packing `{}` failed: {e}", s.name));
    let rec =
        run_lab(s, &p, &mut Silent).unwrap_or_else(|e| panic!("run `{}` failed: {e}", s.name));
    (p, rec)
}

/// Run `f` inside a fresh rayon pool of `threads` worker threads.
pub fn with_threads<T: Send>(threads: usize, f: impl FnOnce() -> T + Send) -> T {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("a rayon pool")
        .install(f)
}

/// The summary with the fields that legitimately differ between identical runs (wall-clock
/// time, throughput, thread count, seconds per stage) zeroed, so two summaries can be
/// compared with `==`.
pub fn comparable(s: &Summary) -> Summary {
    let mut c = Summary {
        wall_seconds: 0.0,
        particle_steps_per_second: 0.0,
        threads: 0,
        ..s.clone()
    };
    for st in &mut c.stages {
        st.seconds = 0.0;
    }
    c
}

/// The numeric fields of a summary as bit patterns, named, for exact comparison with readable
/// failure messages (`None` → `None`). Excludes wall_seconds, particle_steps_per_second and
/// threads.
pub fn summary_bits(s: &Summary) -> Vec<(&'static str, Option<u64>)> {
    let f = |v: f64| Some(v.to_bits());
    let o = |v: Option<f64>| v.map(f64::to_bits);
    vec![
        ("seed", Some(s.seed)),
        ("particles", Some(s.particles as u64)),
        ("bonds", Some(s.bonds as u64)),
        ("steps", Some(s.steps)),
        ("dt_s", f(s.dt_s)),
        ("dt_stable_s", f(s.dt_stable_s)),
        ("simulated_time_s", f(s.simulated_time_s)),
        ("youngs_modulus_gpa", o(s.youngs_modulus_gpa)),
        ("poisson_ratio", o(s.poisson_ratio)),
        ("peak_stress_mpa", o(s.peak_stress_mpa)),
        ("residual_stress_mpa", o(s.residual_stress_mpa)),
        ("confining_stress_mpa", o(s.confining_stress_mpa)),
        ("tensile_strength_mpa", o(s.tensile_strength_mpa)),
        ("peak_strain", o(s.peak_strain)),
        ("cracks_tensile", Some(s.cracks_tensile as u64)),
        ("cracks_shear", Some(s.cracks_shear as u64)),
        (
            "mean_dn_over_omega_at_peak",
            o(s.mean_dn_over_omega_at_peak),
        ),
        ("energy_balance_error", f(s.energy_balance_error)),
        ("thermal_cracks", Some(s.thermal_cracks as u64)),
        ("conductivity_w_mk", o(s.conductivity_w_mk)),
        ("heat_balance_error", o(s.heat_balance_error)),
    ]
}

/// The scenario file `scenarios/<name>` of the workspace, loaded and validated.
pub fn scenario_file(name: &str) -> Scenario {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../scenarios")
        .join(name);
    hotfrac_io::scenario::load_scenario(&path).expect("scenario file")
}

/// `scenarios/heat_treated_ucs.ron` on a 10 × 20 mm specimen, to 225 °C in 100 °C increments
/// at 20 °C/min (implicit heat, 2000 s steps, at most 200 relaxation steps), and a short UCS:
/// 300 settling steps, 0.5 m/s, `max_steps` loading steps, a row every 50.
pub fn small_treated(max_steps: u64) -> Scenario {
    let mut s = scenario_file("heat_treated_ucs.ron");
    s.specimen.width_m = 10e-3;
    s.specimen.height_m = 20e-3;
    s.treatment = Some(Treatment {
        target_c: 225.0,
        rate_c_per_min: 20.0,
        increment_c: 100.0,
        relax_max_steps: 200,
        ..s.treatment.clone().expect("a treatment")
    });
    s.heat = Some(HeatSettings {
        scheme: hotfrac_heat::HeatScheme::implicit(2000.0),
        ..s.heat.clone().expect("heat")
    });
    if let LabTest::UniaxialCompression(l) = &mut s.test {
        l.settle_steps = 300;
        l.velocity_m_s = 0.5;
    }
    s.stop.max_steps = max_steps;
    s.record.every_steps = 50;
    s
}

/// `scenarios/injection.ron` on a 16 × 16 mm specimen with a 2 mm borehole, 1e-3 m³/s per
/// metre, 3000 consolidation steps and 0.3 ms of injection (stable window 0.06 ms), a row
/// every 50 steps.
pub fn small_injection() -> Scenario {
    let mut s = scenario_file("injection.ron");
    s.specimen.width_m = 16e-3;
    s.specimen.height_m = 16e-3;
    let LabTest::Injection(inj) = &mut s.test else {
        panic!("an injection scene")
    };
    inj.borehole_radius_m = 2e-3;
    inj.source = InjectionSource::Rate(1e-3);
    inj.max_time_s = 3e-4;
    inj.stable_window_s = 6e-5;
    inj.consolidation_steps = 3000;
    s.record.every_steps = 50;
    s
}

/// A fresh, empty directory under the system temp dir, unique per process and `name`.
/// The directory itself exists; paths inside it do not.
pub fn fresh_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("hotfrac-tests-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).expect("create a temp dir");
    d
}

/// Write `text` to `dir/name` and return the path.
pub fn write_file(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).expect("write a test file");
    p
}

/// The RON text of a small, valid UCS scenario on a hexagonal lattice (quick to run), with
/// `extra` inserted as further top-level fields (e.g. `"integration: (safety_factor: 1.5),"`).
/// The `name:` field is on line 2, `specimen:` opens on line 3 and `extra` starts on line 12.
pub fn small_ron(extra: &str) -> String {
    format!(
        "(\n  name: \"ron_small\",\n  specimen: (\n    width_m: 0.004,\n    height_m: 0.008,\n    \
         packing: hexagonal(radius_m: 5e-4),\n  ),\n  test: uniaxial_compression(velocity_m_s: 0.5, \
         settle_steps: 100),\n  stop: (max_steps: 400),\n  record: (every_steps: 50),\n  \
         seed: 3,\n{extra}\n)\n"
    )
}

/// Assert every value of every series row is finite.
pub fn assert_series_finite(rec: &RunRecord) {
    for (k, row) in rec.series.rows.iter().enumerate() {
        for (c, v) in row.iter().enumerate() {
            assert!(
                v.is_finite(),
                "series row {k}, column `{}` is {v}",
                rec.series.columns[c]
            );
        }
    }
}
