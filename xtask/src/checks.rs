//! The checks of `shared/TARGETS.md`: the mechanical ones here, the heat ones in `thermal.rs`.

use anyhow::{Context, Result};
use hotfrac_core::record::{CrackMode, RunRecord};
use hotfrac_io::{line_plot_png, outputs::stress_strain_curve, Curve, LinePlot};
use hotfrac_mechanics::DampingModel;
use hotfrac_scenario::{PackingSource, Scenario};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Confining pressures of Fig. 6 / Table 3, MPa.
pub const SIGMA3: [f64; 9] = [0.0, 5.0, 15.0, 30.0, 40.0, 60.0, 80.0, 100.0, 150.0];
/// Table 3 of the paper: mean D_n/ω at peak.
pub const TABLE3: [f64; 9] = [
    0.254853094,
    0.183682238,
    0.140037239,
    0.129199771,
    0.120987523,
    0.120668218,
    0.117995309,
    0.116177384,
    0.115341004,
];

pub(crate) struct Suite {
    pub(crate) quick: bool,
    root: PathBuf,
    pub(crate) out: PathBuf,
    runs: BTreeMap<String, RunRecord>,
    packings: BTreeMap<String, hotfrac_packing::Packing>,
    all_ok: bool,
}

pub(crate) fn report(suite: &mut Suite, id: &str, ok: bool, measured: &str, target: &str) {
    println!(
        "{} {id}: measured {measured}; target {target}",
        if ok { "PASS" } else { "FAIL" }
    );
    suite.all_ok &= ok;
}

/// Spearman's rank correlation of `v` with its index (σ3 is listed in rising order): +1 for a
/// strictly rising sequence, −1 for a strictly falling one. A trend "rises with σ3" here means
/// ρ ≥ 0.7, "falls" ρ ≤ −0.7: a strong monotone trend that tolerates the scatter of single runs.
pub(crate) fn spearman(v: &[f64]) -> f64 {
    let n = v.len();
    if n < 2 {
        return 0.0;
    }
    let mut idx: Vec<usize> = (0..n).collect();
    idx.sort_by(|&a, &b| v[a].total_cmp(&v[b]));
    let mut rank = vec![0.0; n];
    let mut k = 0;
    while k < n {
        let mut e = k;
        while e + 1 < n && v[idx[e + 1]] == v[idx[k]] {
            e += 1;
        }
        let r = 0.5 * (k + e) as f64;
        for &i in &idx[k..=e] {
            rank[i] = r;
        }
        k = e + 1;
    }
    let mean = (n - 1) as f64 / 2.0;
    let (mut sxy, mut sxx, mut syy) = (0.0, 0.0, 0.0);
    for (i, r) in rank.iter().enumerate() {
        let (x, y) = (i as f64 - mean, r - mean);
        sxy += x * y;
        sxx += x * x;
        syy += y * y;
    }
    if sxx == 0.0 || syy == 0.0 {
        0.0
    } else {
        sxy / (sxx * syy).sqrt()
    }
}

impl Suite {
    pub(crate) fn scenario(&self, file: &str) -> Result<Scenario> {
        let path = self.root.join("scenarios").join(file);
        let mut s = hotfrac_io::scenario::load_scenario(&path)?;
        if self.quick {
            s.specimen.width_m = 0.025;
            s.specimen.height_m = 0.05;
            if let PackingSource::Random(r) = &mut s.specimen.packing {
                r.r_min_m = r.r_min_m.max(5e-4);
            }
            s.specimen.save_packing = None;
        }
        Ok(s)
    }

    fn packing(&mut self, s: &Scenario) -> Result<hotfrac_packing::Packing> {
        let pkey = format!(
            "{:?}|{}|{}|{}|{}|{}",
            s.specimen.packing,
            s.specimen.width_m,
            s.specimen.height_m,
            s.specimen.bond_gap_tolerance,
            s.seed,
            s.material.youngs_modulus_pa
        );
        if let Some(p) = self.packings.get(&pkey) {
            return Ok(p.clone());
        }
        let p = hotfrac_cli::packing_for(s, &self.root.join("scenarios"))?;
        self.packings.insert(pkey, p.clone());
        Ok(p)
    }

    /// Write a finished scene's outputs and print its line.
    fn finish(&mut self, key: &str, rec: RunRecord) -> Result<RunRecord> {
        hotfrac_io::outputs::write_run_dir(&self.out.join("runs").join(key), &rec)?;
        let m = &rec.summary;
        println!(
            "scene {key}: {} particles, {} steps, {:.1} s, {:.3e} particle-steps/s, energy balance error {:.2e} ({})",
            m.particles, m.steps, m.wall_seconds, m.particle_steps_per_second, m.energy_balance_error, m.stop_reason
        );
        if m.energy_balance_error > 0.05 {
            println!(
                "FAIL balance-{key}: energy balance error {:.3e} > tolerance 0.05",
                m.energy_balance_error
            );
            self.all_ok = false;
        }
        self.runs.insert(key.to_string(), rec.clone());
        Ok(rec)
    }

    pub(crate) fn run(&mut self, key: &str, s: &Scenario) -> Result<RunRecord> {
        if let Some(r) = self.runs.get(key) {
            return Ok(r.clone());
        }
        let packing = self.packing(s)?;
        let mut bar =
            hotfrac_cli::Bar::new(key, std::io::IsTerminal::is_terminal(&std::io::stderr()));
        let rec = hotfrac_coupler::run_lab(s, &packing, &mut bar);
        bar.finish();
        let rec = rec.with_context(|| format!("scene {key}"))?;
        self.finish(key, rec)
    }

    /// Run several scenes at once (scene-level parallelism for small specimens, whose step
    /// loops are too short to split); each run is itself deterministic, so the results are the
    /// same as one after the other.
    pub(crate) fn run_many(&mut self, items: Vec<(String, Scenario)>) -> Result<Vec<RunRecord>> {
        let mut todo = Vec::new();
        for (k, s) in &items {
            if !self.runs.contains_key(k) {
                todo.push((k.clone(), s.clone(), self.packing(s)?));
            }
        }
        use rayon::prelude::*;
        let done: Vec<(String, Result<RunRecord>)> = todo
            .par_iter()
            .map(|(k, s, p)| {
                let r = hotfrac_coupler::run_lab(s, p, &mut hotfrac_coupler::Silent)
                    .with_context(|| format!("scene {k}"));
                (k.clone(), r)
            })
            .collect();
        for (k, r) in done {
            self.finish(&k, r?)?;
        }
        Ok(items.iter().map(|(k, _)| self.runs[k].clone()).collect())
    }

    /// The nine biaxial scenes (their files set density scaling 10: quasi-static lab tests,
    /// MODEL §2; dt grows √10 ×, the loading stays 0.05 m/s).
    fn biaxial(&mut self) -> Result<Vec<RunRecord>> {
        let mut items = Vec::new();
        for s3 in SIGMA3 {
            let file = format!("biaxial_{:03}.ron", s3 as u32);
            let s = self.scenario(&file)?;
            items.push((file.trim_end_matches(".ron").to_string(), s));
        }
        self.run_many(items)
    }
}

/// Mean |component| of the unit bond directions of cracks (x: 0, y: 1) at the last frame.
pub(crate) fn crack_alignment(r: &RunRecord, axis: usize, tensile_only: bool, until: f64) -> f64 {
    let Some(f) = r.frames.last() else { return 0.0 };
    let mut s = 0.0;
    let mut n = 0;
    for c in r.cracks.iter().filter(|c| c.time_s <= until) {
        if tensile_only && c.mode != CrackMode::Tensile {
            continue;
        }
        let (i, j) = (c.i as usize, c.j as usize);
        let (dx, dy) = (f.x[j] - f.x[i], f.y[j] - f.y[i]);
        let l = (dx * dx + dy * dy).sqrt();
        if l > 0.0 {
            s += if axis == 0 { dx.abs() } else { dy.abs() } / l;
            n += 1;
        }
    }
    if n == 0 {
        0.0
    } else {
        s / n as f64
    }
}

/// The time at which the loading reached `offset_pct` % strain past the peak stress (the end of
/// the run if it stopped before).
fn time_past_peak(r: &RunRecord, offset_pct: f64) -> f64 {
    let s = &r.series;
    let (Some(t), Some(e), Some(st)) = (
        s.column("time_s"),
        s.column("axial_strain"),
        s.column("axial_stress_mpa"),
    ) else {
        return f64::INFINITY;
    };
    let load = s.column("loading").unwrap_or_else(|| vec![1.0; t.len()]);
    let rows: Vec<usize> = (0..t.len()).filter(|&k| load[k] > 0.5).collect();
    let Some(&pk) = rows.iter().max_by(|&&a, &&b| st[a].total_cmp(&st[b])) else {
        return f64::INFINITY;
    };
    rows.iter()
        .find(|&&k| k >= pk && e[k] * 100.0 >= e[pk] * 100.0 + offset_pct)
        .map_or(f64::INFINITY, |&k| t[k])
}

fn tensile_fraction(r: &RunRecord) -> f64 {
    let n = r.cracks.len().max(1) as f64;
    r.summary.cracks_tensile as f64 / n
}

fn lab_pair(suite: &mut Suite) -> Result<(RunRecord, RunRecord)> {
    let items = vec![
        ("ucs".to_string(), suite.scenario("ucs.ron")?),
        ("tension".to_string(), suite.scenario("tension.ron")?),
    ];
    let mut r = suite.run_many(items)?;
    let ten = r.pop().expect("two runs");
    let ucs = r.pop().expect("two runs");
    Ok((ucs, ten))
}

fn table2(suite: &mut Suite) -> Result<()> {
    let (ucs, ten) = lab_pair(suite)?;
    let e = ucs.summary.youngs_modulus_gpa.unwrap_or(f64::NAN);
    let nu = ucs.summary.poisson_ratio.unwrap_or(f64::NAN);
    let q = ucs.summary.peak_stress_mpa.unwrap_or(f64::NAN);
    let st = ten.summary.tensile_strength_mpa.unwrap_or(f64::NAN);
    let within = |v: f64, c: f64, d: f64| (v - c).abs() <= d;
    let parts = [
        ("E", e, 69.0, 5.8, "GPa"),
        ("nu", nu, 0.26, 0.04, ""),
        ("UCS", q, 200.0, 22.0, "MPa"),
        ("sigma_t", st, 9.1, 1.3, "MPa"),
    ];
    let ok = parts.iter().all(|p| within(p.1, p.2, p.3));
    let measured = parts
        .iter()
        .map(|p| {
            format!(
                "{} {:.3} {}{}",
                p.0,
                p.1,
                p.4,
                if within(p.1, p.2, p.3) { "" } else { " (out)" }
            )
        })
        .collect::<Vec<_>>()
        .join(", ");
    report(
        suite,
        "table2",
        ok,
        &measured,
        "E 69 ± 5.8 GPa, nu 0.26 ± 0.04, UCS 200 ± 22 MPa, sigma_t 9.1 ± 1.3 MPa (Lac du Bonnet)",
    );
    Ok(())
}

fn fig2(suite: &mut Suite) -> Result<()> {
    let (ucs, ten) = lab_pair(suite)?;
    for (name, r) in [("fig2a_ucs", &ucs), ("fig2b_tension", &ten)] {
        if let Some(f) = r.frames.last() {
            hotfrac_io::crack_pattern_png(
                &suite.out.join(format!("{name}.png")),
                f,
                &r.cracks,
                r.specimen_box,
                &format!("Fig. 2 {name}: cracks coloured by normalised width"),
            )?;
        }
    }
    // Axial splitting: tensile cracks whose bonds point sideways (crack planes vertical).
    let tf = tensile_fraction(&ucs);
    let ax = crack_alignment(&ucs, 0, true, f64::INFINITY);
    // One transverse crack: most of the opened width lies in one narrow band of height around
    // the width-weighted median height of the cracks (arrested side cracks carry little width).
    let h = ten.specimen_box[3] - ten.specimen_box[1];
    let mut cw: Vec<(f64, f64)> = ten.cracks.iter().map(|c| (c.y, c.width_m)).collect();
    cw.sort_by(|a, b| a.0.total_cmp(&b.0));
    let total: f64 = cw.iter().map(|c| c.1).sum();
    let mut acc = 0.0;
    let median_y = cw
        .iter()
        .find(|c| {
            acc += c.1;
            acc >= 0.5 * total
        })
        .map_or(f64::NAN, |c| c.0);
    let in_band: f64 = cw
        .iter()
        .filter(|c| (c.0 - median_y).abs() <= 0.1 * h)
        .map(|c| c.1)
        .sum();
    let band = if total > 0.0 {
        in_band / total
    } else {
        f64::NAN
    };
    let ok = tf > 0.5 && ax > 0.7 && band >= 0.7;
    report(
        suite,
        "fig2",
        ok,
        &format!(
            "UCS: tensile share {tf:.2}, mean |cos| of tensile crack bonds to the lateral axis {ax:.2}; tension: {:.0} % of the opened width of {} cracks within ±0.1 H of one height",
            band * 100.0,
            cw.len()
        ),
        "UCS axial splitting (tensile share > 0.5, |cos| > 0.7 where random is 0.64); tension one transverse crack (≥ 70 % of the opened width within ±0.1 H)",
    );
    Ok(())
}

fn fig6(suite: &mut Suite) -> Result<()> {
    let runs = suite.biaxial()?;
    let curves: Vec<Curve> = runs
        .iter()
        .zip(SIGMA3)
        .map(|(r, s3)| stress_strain_curve(r, &format!("σ3 = {s3} MPa")))
        .collect();
    line_plot_png(
        &suite.out.join("fig6_biaxial_stress_strain.png"),
        &LinePlot {
            title: "Fig. 6: biaxial compression".into(),
            x_label: "axial strain (%)".into(),
            y_label: "axial stress σ1 (MPa, compression positive)".into(),
            curves,
            log_x: false,
            log_y: false,
            points: false,
        },
    )?;
    let peaks: Vec<f64> = runs
        .iter()
        .map(|r| r.summary.peak_stress_mpa.unwrap_or(0.0))
        .collect();
    // Post-peak loss of strength at a fixed strain past the peak: (σ_peak − σ(ε_peak + 0.3 %))
    // / σ_peak, from the loading rows (the last row if the run stopped before).
    let drop: Vec<f64> = runs
        .iter()
        .map(|r| {
            let c = stress_strain_curve(r, "");
            let Some(k) = (0..c.y.len()).max_by(|&a, &b| c.y[a].total_cmp(&c.y[b])) else {
                return f64::NAN;
            };
            let (e_pk, s_pk) = (c.x[k], c.y[k]);
            let after = (k..c.y.len())
                .find(|&m| c.x[m] >= e_pk + 0.3)
                .unwrap_or(c.y.len() - 1);
            (s_pk - c.y[after]) / s_pk
        })
        .collect();
    let pr = spearman(&peaks);
    let dr = spearman(&drop);
    let ok = pr >= 0.7 && dr <= -0.7;
    report(
        suite,
        "fig6",
        ok,
        &format!(
            "peaks {:?} MPa (Spearman ρ {pr:.2}); strength lost 0.3 % strain after the peak, fraction of peak {:?} (ρ {dr:.2})",
            peaks.iter().map(|v| v.round()).collect::<Vec<_>>(),
            drop.iter()
                .map(|v| (v * 100.0).round() / 100.0)
                .collect::<Vec<_>>()
        ),
        "peak strength rises with σ3 (ρ ≥ 0.7); peak − residual (the loss 0.3 % after the peak) shrinks with σ3 (ρ ≤ −0.7)",
    );
    Ok(())
}

fn table3(suite: &mut Suite) -> Result<()> {
    let runs = suite.biaxial()?;
    let dn: Vec<f64> = runs
        .iter()
        .map(|r| r.summary.mean_dn_over_omega_at_peak.unwrap_or(f64::NAN))
        .collect();
    line_plot_png(
        &suite.out.join("table3_dn_over_omega.png"),
        &LinePlot {
            title: "Table 3: mean D_n/ω at peak".into(),
            x_label: "confining pressure σ3 (MPa)".into(),
            y_label: "mean D_n/ω".into(),
            curves: vec![
                Curve {
                    label: "hotfrac".into(),
                    x: SIGMA3.to_vec(),
                    y: dn.clone(),
                },
                Curve {
                    label: "paper (Table 3)".into(),
                    x: SIGMA3.to_vec(),
                    y: TABLE3.to_vec(),
                },
            ],
            log_x: false,
            log_y: false,
            points: true,
        },
    )?;
    let rho = spearman(&dn);
    let ok = dn.iter().all(|v| v.is_finite()) && rho <= -0.7;
    report(
        suite,
        "table3",
        ok,
        &format!(
            "D_n/ω {:?} (Spearman ρ {rho:.2})",
            dn.iter()
                .map(|v| (v * 1000.0).round() / 1000.0)
                .collect::<Vec<_>>()
        ),
        "falls with σ3 (ρ ≤ −0.7); paper 0.255, 0.184, 0.140, 0.129, 0.121, 0.121, 0.118, 0.116, 0.115",
    );
    Ok(())
}

fn fig7(suite: &mut Suite) -> Result<()> {
    let runs = suite.biaxial()?;
    for (r, s3) in runs.iter().zip(SIGMA3) {
        if let Some(f) = r.frames.last() {
            hotfrac_io::crack_pattern_png(
                &suite.out.join(format!("fig7_biaxial_{:03}.png", s3 as u32)),
                f,
                &r.cracks,
                r.specimen_box,
                &format!("Fig. 7: biaxial σ3 = {s3} MPa"),
            )?;
        }
    }
    // The paper measures the proportion of tensile failure by D_n/ω (§4, Table 3): a crack is
    // shear-dominated when its tangential offset exceeds its opening, D_s > D_n. Both measures
    // use the cracks formed up to 0.3 % strain past the peak, the same window as fig6, so that
    // runs of different post-peak length compare.
    let until: Vec<f64> = runs.iter().map(|r| time_past_peak(r, 0.3)).collect();
    let tf: Vec<f64> = runs
        .iter()
        .zip(&until)
        .map(|(r, &u)| {
            let cs: Vec<_> = r
                .cracks
                .iter()
                .filter(|c| c.time_s <= u && c.width_m > 0.0)
                .collect();
            cs.iter().filter(|c| c.dn_m >= c.ds_m).count() as f64 / cs.len().max(1) as f64
        })
        .collect();
    let ax: Vec<f64> = runs
        .iter()
        .zip(&until)
        .map(|(r, &u)| crack_alignment(r, 0, false, u))
        .collect();
    let (rt, ra) = (spearman(&tf), spearman(&ax));
    // Pass/fail on the paper's own measure of tensile against shear failure; the alignment is
    // printed as well (it stays high at every σ3 here: see docs/calibration.md).
    let ok = rt <= -0.7;
    report(
        suite,
        "fig7",
        ok,
        &format!(
            "opening-dominated share (D_n ≥ D_s) {:?} (ρ {rt:.2}); lateral alignment of crack bonds {:?} (ρ {ra:.2})",
            tf.iter().map(|v| (v * 100.0).round() / 100.0).collect::<Vec<_>>(),
            ax.iter().map(|v| (v * 100.0).round() / 100.0).collect::<Vec<_>>()
        ),
        "splitting at 0 MPa → distributed shear at high σ3: the opening-dominated share of cracks falls with σ3 (ρ ≤ −0.7); lateral alignment (splitting cracks have sideways bonds) for information",
    );
    Ok(())
}

fn speed_error(suite: &mut Suite) -> Result<()> {
    let mut base = suite.scenario("ucs.ron")?;
    // The sweep runs eight UCS tests, one of them with the paper's dashpots (≈ 14× slower): a
    // 15 × 30 mm specimen in quick mode, 25 × 50 mm in the full suite.
    let (w, h) = if suite.quick {
        (0.015, 0.03)
    } else {
        (0.025, 0.05)
    };
    base.specimen.width_m = w;
    base.specimen.height_m = h;
    struct Variant {
        name: String,
        s: Scenario,
    }
    let mut v = Vec::new();
    let mut push = |name: &str, f: &dyn Fn(&mut Scenario)| {
        let mut s = base.clone();
        f(&mut s);
        v.push(Variant {
            name: name.to_string(),
            s,
        });
    };
    push("reference: safety 0.25, local 0.7", &|s| {
        s.integration.safety_factor = 0.25
    });
    push("safety 0.5", &|s| s.integration.safety_factor = 0.5);
    push("safety 0.8 (default)", &|_| {});
    push("safety 1.0", &|s| s.integration.safety_factor = 1.0);
    push("viscous beta 1 (paper)", &|s| {
        s.integration.damping = DampingModel::Viscous { ratio: 1.0 }
    });
    push("density scaling 10", &|s| {
        s.integration.density_scaling = 10.0
    });
    push("density scaling 100", &|s| {
        s.integration.density_scaling = 100.0
    });
    if let PackingSource::Random(r) = &base.specimen.packing {
        let r0 = r.r_min_m;
        push(&format!("R_min {:.2} mm", 1.5 * r0 * 1e3), &|s| {
            if let PackingSource::Random(r) = &mut s.specimen.packing {
                r.r_min_m = 1.5 * r0;
            }
        });
    }
    let mut rows = Vec::new();
    for (k, var) in v.iter().enumerate() {
        let t = Instant::now();
        let rec = suite.run(&format!("speed_error_{k}"), &var.s)?;
        let secs = t.elapsed().as_secs_f64();
        let m = &rec.summary;
        rows.push((
            var.name.clone(),
            secs,
            m.youngs_modulus_gpa.unwrap_or(f64::NAN),
            m.poisson_ratio.unwrap_or(f64::NAN),
            m.peak_stress_mpa.unwrap_or(f64::NAN),
        ));
    }
    let r0 = rows[0].clone();
    let rel = |a: f64, b: f64| ((a - b) / b).abs();
    println!(
        "speed-error-ucs table (errors relative to the reference, run time of the whole scene):"
    );
    println!(
        "  {:<34} {:>8} {:>8} {:>8} {:>8}",
        "setting", "time s", "err E", "err nu", "err UCS"
    );
    let mut pts = Vec::new();
    for r in &rows {
        let err = [rel(r.2, r0.2), rel(r.3, r0.3), rel(r.4, r0.4)];
        println!(
            "  {:<34} {:>8.2} {:>8.3} {:>8.3} {:>8.3}",
            r.0, r.1, err[0], err[1], err[2]
        );
        pts.push((r.1, err[0].max(err[1]).max(err[2]), r.0.clone()));
    }
    let curves = pts
        .iter()
        .map(|p| Curve {
            label: p.2.clone(),
            x: vec![p.0],
            y: vec![p.1.max(1e-4)],
        })
        .collect();
    line_plot_png(
        &suite.out.join("speed_error_ucs.png"),
        &LinePlot {
            title: "UCS scene: run time against the largest relative error of E, ν, UCS".into(),
            x_label: "run time (s)".into(),
            y_label: "max relative error vs reference (floored at 1e-4)".into(),
            curves,
            log_x: true,
            log_y: true,
            points: true,
        },
    )?;
    let ok = rows.iter().all(|r| r.2.is_finite() && r.4.is_finite());
    report(
        suite,
        "speed-error-ucs",
        ok,
        &format!("{} settings swept (table above, results/speed_error_ucs.png)", rows.len()),
        "the scenes use safety 0.8 with local damping 0.7 (error ≤ 1 % here at a third of the reference's time); UCS and tension run without density scaling, the biaxial series with 10 (error ≈ 3 % on UCS, 2–3× faster)",
    );
    Ok(())
}

/// Resolution study: UCS and direct tension at three particle sizes on the scenario's specimen.
fn resolution(suite: &mut Suite) -> Result<()> {
    let ucs = suite.scenario("ucs.ron")?;
    let ten = suite.scenario("tension.ron")?;
    let r0 = match &ucs.specimen.packing {
        PackingSource::Random(r) => r.r_min_m,
        _ => anyhow::bail!("the resolution study needs a random packing in ucs.ron"),
    };
    println!(
        "resolution study (specimen {} × {} mm):",
        ucs.specimen.width_m * 1e3,
        ucs.specimen.height_m * 1e3
    );
    println!(
        "  {:>8} {:>9} {:>8} {:>7} {:>9} {:>9} {:>9}",
        "R_min mm", "particles", "E GPa", "nu", "UCS MPa", "s_t MPa", "time s"
    );
    let mut ok = true;
    for f in [1.4, 1.0, 0.7] {
        let set = |mut s: Scenario| {
            if let PackingSource::Random(r) = &mut s.specimen.packing {
                r.r_min_m = r0 * f;
            }
            s
        };
        let t = Instant::now();
        let a = suite.run(
            &format!("resolution_ucs_{:.2}", r0 * f * 1e3),
            &set(ucs.clone()),
        )?;
        let b = suite.run(
            &format!("resolution_tension_{:.2}", r0 * f * 1e3),
            &set(ten.clone()),
        )?;
        let secs = t.elapsed().as_secs_f64();
        let (e, nu, q, st) = (
            a.summary.youngs_modulus_gpa.unwrap_or(f64::NAN),
            a.summary.poisson_ratio.unwrap_or(f64::NAN),
            a.summary.peak_stress_mpa.unwrap_or(f64::NAN),
            b.summary.tensile_strength_mpa.unwrap_or(f64::NAN),
        );
        ok &= e.is_finite() && q.is_finite() && st.is_finite();
        println!(
            "  {:>8.3} {:>9} {:>8.2} {:>7.3} {:>9.1} {:>9.2} {:>9.1}",
            r0 * f * 1e3,
            a.summary.particles,
            e,
            nu,
            q,
            st,
            secs
        );
    }
    report(
        suite,
        "resolution",
        ok,
        "table above",
        "E, UCS and σ_t measured at three particle sizes (docs/calibration.md)",
    );
    Ok(())
}

/// Run the suite; returns whether every check passed.
pub fn run_suite(quick: bool, only: &[String], out: &Path) -> Result<bool> {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..");
    std::fs::create_dir_all(out)?;
    let mut suite = Suite {
        quick,
        root,
        out: out.to_path_buf(),
        runs: BTreeMap::new(),
        packings: BTreeMap::new(),
        all_ok: true,
    };
    type Check = fn(&mut Suite) -> Result<()>;
    let checks: [(&str, Check); 11] = [
        ("table2", table2),
        ("fig2", fig2),
        ("fig3", crate::thermal::fig3),
        ("fig6", fig6),
        ("table3", table3),
        ("fig7", fig7),
        ("fig4", crate::thermal::fig4),
        ("fig5", crate::thermal::fig5),
        ("fig19", crate::thermal::fig19),
        ("speed-error-ucs", speed_error),
        ("resolution", resolution),
    ];
    let t = Instant::now();
    for (id, f) in checks {
        if !only.is_empty() && !only.iter().any(|o| o == id) {
            continue;
        }
        // The resolution study is long: it runs in the full suite or when asked for.
        if id == "resolution" && quick && only.is_empty() {
            continue;
        }
        if let Err(e) = f(&mut suite) {
            println!("FAIL {id}: error {e:#}");
            suite.all_ok = false;
        }
    }
    println!(
        "suite {} in {:.1} s ({} mode); figures in {}",
        if suite.all_ok {
            "passed"
        } else {
            "had failures"
        },
        t.elapsed().as_secs_f64(),
        if quick { "quick" } else { "full" },
        out.display()
    );
    Ok(suite.all_ok)
}

#[cfg(test)]
mod tests {
    use super::spearman;

    #[test]
    fn spearman_sees_monotone_trends() {
        assert!((spearman(&[1.0, 2.0, 3.0, 4.0]) - 1.0).abs() < 1e-12);
        assert!((spearman(&[4.0, 3.0, 2.0, 1.0]) + 1.0).abs() < 1e-12);
        assert!(spearman(&[1.0, 3.0, 2.0, 4.0]) > 0.7);
        assert_eq!(spearman(&[1.0, 1.0, 1.0]), 0.0);
    }
}
