//! Fixtures shared by the unit tests.

use hotfrac_core::record::{
    CellFrame, CrackCause, CrackMode, CrackRow, ParticleFrame, PhysicsRecord, RecordClock,
    RunRecord, ScalarSeries, Summary, TreatmentStageReport, THERMAL,
};
use std::path::{Path, PathBuf};

/// A scratch directory, removed when dropped unless `HOTFRAC_KEEP_TEST_FILES` is set (to look
/// at the figures the tests draw).
pub(crate) struct TestDir(PathBuf);

impl std::ops::Deref for TestDir {
    type Target = Path;
    fn deref(&self) -> &Path {
        &self.0
    }
}

impl AsRef<Path> for TestDir {
    fn as_ref(&self) -> &Path {
        &self.0
    }
}

impl Drop for TestDir {
    fn drop(&mut self) {
        if std::env::var_os("HOTFRAC_KEEP_TEST_FILES").is_none() {
            let _ = std::fs::remove_dir_all(&self.0);
        }
    }
}

/// A fresh, empty directory under the system temp dir, unique to this process and `name`.
pub(crate) fn test_dir(name: &str) -> TestDir {
    let dir = std::env::temp_dir().join(format!("hotfrac-io-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    TestDir(dir)
}

/// A small summary with every kind of field set.
pub(crate) fn sample_summary() -> Summary {
    Summary {
        scenario: "ucs_25c".into(),
        seed: 7,
        test: "uniaxial_compression".into(),
        particles: 1234,
        bonds: 3000,
        steps: 50_000,
        dt_s: 1.0e-8,
        dt_stable_s: 1.234_567_890_123_456_7e-8,
        simulated_time_s: 5.0e-4,
        wall_seconds: 12.5,
        particle_steps_per_second: 4.9e6,
        threads: 2,
        youngs_modulus_gpa: Some(61.3),
        poisson_ratio: Some(0.21),
        peak_stress_mpa: Some(183.4),
        residual_stress_mpa: None,
        confining_stress_mpa: None,
        tensile_strength_mpa: None,
        peak_strain: Some(0.0031),
        cracks_tensile: 120,
        cracks_shear: 33,
        mean_dn_over_omega_at_peak: Some(0.87),
        energy_balance_error: 0.004,
        stop_reason: "post-peak 70 %".into(),
        thermal_cracks: 5,
        conductivity_w_mk: None,
        heat_balance_error: Some(3.0e-15),
        treatment_temperature_c: Some(600.0),
        treatment_rate_c_per_min: Some(0.45),
        stages: Vec::new(),
        ..Summary::default()
    }
}

/// A stress–strain like series with awkward (non-round) numbers.
pub(crate) fn sample_series() -> ScalarSeries {
    let mut s = ScalarSeries::new(&[
        ("time_s", "s"),
        ("stress_mpa", "MPa (compression positive)"),
        ("strain", "1"),
        ("cracks", "count"),
    ]);
    for k in 0..50 {
        let t = k as f64 * 1.0e-5 / 3.0;
        let strain = t * 7.0;
        let stress = 180.0 * (strain / 2.3e-4).sin().max(0.0) + 1.0 / 3.0;
        s.push(vec![t, stress, strain, (k / 5) as f64]);
    }
    s
}

/// A hexagonal packing of 6 × 8 discs of slightly varying radius in a 12 mm × 14 mm box, with a
/// temperature field and a speed field.
pub(crate) fn sample_frame(time_s: f64, step: u64) -> ParticleFrame {
    let mut f = ParticleFrame {
        time_s,
        step,
        ..ParticleFrame::default()
    };
    let (mut temp, mut speed) = (Vec::new(), Vec::new());
    for row in 0..8 {
        for col in 0..6 {
            let r = 1.0e-3 * (0.85 + 0.1 * (((row * 7 + col * 3) % 5) as f64) / 4.0);
            let x = 1.0e-3 + 2.0e-3 * col as f64 + if row % 2 == 1 { 1.0e-3 } else { 0.0 };
            let y = 1.0e-3 + 1.732e-3 * row as f64;
            f.x.push(x);
            f.y.push(y);
            f.radius.push(r);
            temp.push(25.0 + 575.0 * x / 12.0e-3);
            speed.push(1.0e-3 * (row + col) as f64 / 3.0);
        }
    }
    f.fields.push(("temperature_c".into(), temp));
    f.fields.push(("speed_m_s".into(), speed));
    f
}

/// Cracks between neighbours of [`sample_frame`]: mechanical tensile/shear and thermal ones.
pub(crate) fn sample_cracks() -> Vec<CrackRow> {
    let frame = sample_frame(0.0, 0);
    let pairs = [
        (7u32, 8u32),
        (13, 14),
        (14, 20),
        (25, 26),
        (31, 32),
        (8, 14),
        (33, 39),
    ];
    pairs
        .iter()
        .enumerate()
        .map(|(k, &(i, j))| {
            let (a, b) = (i as usize, j as usize);
            CrackRow {
                time_s: 1.0e-4 * k as f64,
                x: 0.5 * (frame.x[a] + frame.x[b]),
                y: 0.5 * (frame.y[a] + frame.y[b]),
                mode: if k % 3 == 2 {
                    CrackMode::Shear
                } else {
                    CrackMode::Tensile
                },
                i,
                j,
                dn_m: 1.0e-6 * (k + 1) as f64,
                ds_m: 0.3e-6 * k as f64,
                width_m: 1.0e-6 * ((k + 1) as f64).hypot(0.3 * k as f64),
                cause: if k >= 5 {
                    CrackCause::Thermal
                } else {
                    CrackCause::Mechanical
                },
            }
        })
        .collect()
}

/// A complete run record with three frames.
pub(crate) fn sample_record() -> RunRecord {
    let series = sample_series();
    let t_end = series.rows.last().unwrap()[0];
    RunRecord {
        scenario: "ucs_25c".into(),
        schedule: vec![
            "stage 1 heating: thermal every 100 steps".into(),
            "stage 2 loading: wall velocity 0.05 m/s".into(),
        ],
        series,
        frames: vec![
            sample_frame(0.0, 0),
            sample_frame(t_end / 2.0, 25),
            sample_frame(t_end, 50),
        ],
        cracks: sample_cracks(),
        specimen_box: [0.0, 0.0, 12.0e-3, 14.0e-3],
        summary: sample_summary(),
        physics: Vec::new(),
    }
}

/// A thermal treatment record: a heat and a cool stage (awkward numbers), one series row per
/// temperature increment with the coupler's columns, and three frames of [`sample_frame`]'s
/// geometry at the start, the hottest moment and the end, each carrying only `temperature_c`
/// (a gradient that warms, then cools; the middle frame has the highest mean).
pub(crate) fn sample_thermal_record() -> PhysicsRecord {
    let mut series = ScalarSeries::new(&[
        ("time_s", "s (thermal clock)"),
        ("furnace_c", "°C"),
        ("mean_c", "°C"),
        ("min_c", "°C"),
        ("max_c", "°C"),
        ("cracks", "count"),
        ("relax_steps", "count"),
        ("unbalanced_ratio", "1"),
        ("heat_balance_error", "1"),
    ]);
    let heat_s = 575.0 / 0.45 * 60.0 + 1.0 / 3.0;
    let rows = 9;
    for k in 0..rows {
        let t = 2.0 * heat_s * k as f64 / (rows - 1) as f64;
        let furnace = 25.0 + 575.0 * (1.0 - (t / heat_s - 1.0).abs());
        let mean = 25.0 + (furnace - 25.0) * 0.97;
        series.push(vec![
            t,
            furnace,
            mean,
            mean - 3.1,
            mean + 2.9,
            k.min(5) as f64,
            (100 + 37 * k) as f64,
            1.0e-5 / (k + 1) as f64,
            1.1e-16 * k as f64,
        ]);
    }
    let stage = |name: &str, cracks: usize| TreatmentStageReport {
        name: name.into(),
        duration_s: heat_s,
        fourier_number: 0.1 + 0.2,
        increments: 4,
        mechanical_steps: 12_345,
        max_steps_per_increment: 4_001,
        unconverged_increments: if cracks > 0 { 1 } else { 0 },
        cracks,
        heat_steps: 987,
    };
    let frame = |time_s: f64, step: u64, heat: f64| {
        let mut f = sample_frame(time_s, step);
        let x = f.x.clone();
        f.fields = vec![(
            "temperature_c".into(),
            x.iter()
                .map(|x| 25.0 + heat * (0.8 + 0.2 * x / 12.0e-3))
                .collect(),
        )];
        f
    };
    PhysicsRecord {
        name: THERMAL.into(),
        clock: RecordClock::Thermal,
        stages: vec![stage("heat", 5), stage("cool", 0)],
        cells: Vec::new(),
        frames: vec![
            frame(0.0, 0, 0.0),
            frame(heat_s, 40_000, 575.0),
            frame(2.0 * heat_s, 80_000, 13.0),
        ],
        series,
    }
}

/// [`sample_record`] after a thermal treatment: with [`sample_thermal_record`].
pub(crate) fn sample_heated_record() -> RunRecord {
    RunRecord {
        scenario: "ucs_600c".into(),
        physics: vec![sample_thermal_record()],
        ..sample_record()
    }
}

/// Asserts `path` is a PNG of at least `min_bytes` and returns its pixel size.
pub(crate) fn check_png(path: &Path, min_bytes: usize) -> (u32, u32) {
    let bytes = std::fs::read(path).unwrap();
    assert_eq!(
        &bytes[..8],
        b"\x89PNG\r\n\x1a\n",
        "{} is not a PNG",
        path.display()
    );
    assert!(
        bytes.len() >= min_bytes,
        "{} has only {} bytes",
        path.display(),
        bytes.len()
    );
    // IHDR: width and height, big endian, at bytes 16..24.
    let w = u32::from_be_bytes(bytes[16..20].try_into().unwrap());
    let h = u32::from_be_bytes(bytes[20..24].try_into().unwrap());
    (w, h)
}

/// Domains of [`sample_frame`]'s lattice at one instant: a triangle between each disc, its
/// right neighbour and the disc above them, with `pressure_mpa` highest near the centre,
/// `saturation` 0 (dry) in the top rows, partial in the next row, above 1 elsewhere.
pub(crate) fn sample_cells(time_s: f64, step: u64, peak_mpa: f64) -> CellFrame {
    let frame = sample_frame(time_s, step);
    let mut c = CellFrame {
        time_s,
        step,
        offsets: vec![0],
        ..CellFrame::default()
    };
    let (mut p, mut sat) = (Vec::new(), Vec::new());
    let at = |row: usize, col: usize| row * 6 + col;
    for row in 0..7 {
        for col in 0..5 {
            let above = at(row + 1, col + row % 2);
            let tri = [at(row, col), at(row, col + 1), above];
            for &v in &tri {
                c.x.push(frame.x[v]);
                c.y.push(frame.y[v]);
            }
            c.offsets.push(c.x.len() as u32);
            let (cx, cy) = (
                tri.iter().map(|&v| frame.x[v]).sum::<f64>() / 3.0,
                tri.iter().map(|&v| frame.y[v]).sum::<f64>() / 3.0,
            );
            let d = ((cx - 6.0e-3).hypot(cy - 7.0e-3) / 7.0e-3).min(1.0);
            let s = match row {
                6 => 0.0,
                5 => 0.5,
                _ => 1.0 + 1.0e-3 * (1.0 - d),
            };
            p.push(if s > 1.0 { peak_mpa * (1.0 - d) } else { 0.0 });
            sat.push(s);
        }
    }
    c.fields = vec![("pressure_mpa".into(), p), ("saturation".into(), sat)];
    c
}

/// An injection run on [`sample_frame`]'s geometry: the fluid series (borehole pressure rising
/// to 12.5 MPa, then falling), the summary's fluid numbers with a breakdown, hydraulic cracks,
/// and a `fluid` record of no series whose cells match the three frames.
pub(crate) fn sample_injection_record() -> RunRecord {
    let mut series = ScalarSeries::new(&[
        ("time_s", "s (fluid clock)"),
        ("step", "1 (mechanical steps)"),
        ("borehole_pressure_mpa", "MPa"),
        ("injected_m3", "m³ per metre of thickness"),
        ("cracks", "1 (all causes)"),
        ("hydraulic_cracks", "1"),
    ]);
    for k in 0..40 {
        let t = k as f64 * 1.0e-4 / 3.0;
        let p = if k <= 25 {
            12.5 * k as f64 / 25.0
        } else {
            12.5 - 0.6 * (k - 25) as f64
        };
        series.push(vec![t, (k * 10) as f64, p, 1.0e-3 * t, 0.0, 0.0]);
    }
    let t_end = series.rows.last().unwrap()[0];
    let mut cracks = sample_cracks();
    for c in &mut cracks[..3] {
        c.cause = CrackCause::Hydraulic;
    }
    let frames = vec![
        sample_frame(0.0, 0),
        sample_frame(t_end / 2.0, 200),
        sample_frame(t_end, 390),
    ];
    let cells = frames
        .iter()
        .enumerate()
        .map(|(k, f)| sample_cells(f.time_s, f.step, [0.0, 12.5, 6.9][k]))
        .collect();
    RunRecord {
        scenario: "hf_small".into(),
        schedule: vec!["phase inject: mechanics, fluid, measure".into()],
        series,
        frames,
        cracks,
        specimen_box: [0.0, 0.0, 12.0e-3, 14.0e-3],
        summary: Summary {
            scenario: "hf_small".into(),
            test: "injection".into(),
            breakdown_pressure_mpa: Some(12.5),
            peak_borehole_pressure_mpa: Some(12.5),
            injected_volume_m3: Some(1.3e-6),
            fluid_balance_error: Some(2.5e-13),
            hydraulic_cracks: 3,
            ..sample_summary()
        },
        physics: vec![PhysicsRecord {
            cells,
            ..PhysicsRecord::new("fluid", RecordClock::Mechanical)
        }],
    }
}
