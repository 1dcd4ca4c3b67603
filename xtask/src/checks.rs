//! The checks of `shared/TARGETS.md`: the mechanical ones here, the heat ones in `thermal.rs`.

use crate::suite::{
    crack_alignment, grid_cells_hit, report, share, spearman, Suite, MIN_CRACKS_FOR_SHARE, SIGMA3,
    TABLE3,
};
use anyhow::Result;
use hotfrac_core::record::{CrackMode, CrackRow, RunRecord};
use hotfrac_io::{line_plot_png, outputs::stress_strain_curve, Curve, LinePlot};
use hotfrac_mechanics::DampingModel;
use hotfrac_scenario::{PackingSource, Scenario};
use std::time::Instant;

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

pub(crate) fn table2(suite: &mut Suite) -> Result<()> {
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

pub(crate) fn fig2(suite: &mut Suite) -> Result<()> {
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

pub(crate) fn fig6(suite: &mut Suite) -> Result<()> {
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
    // A run without a peak measures nothing: NaN, which fails the trend (not 0).
    let peaks: Vec<f64> = runs
        .iter()
        .map(|r| r.summary.peak_stress_mpa.unwrap_or(f64::NAN))
        .collect();
    // Peak − residual (TARGETS): the loss of strength at a fixed strain past the peak,
    // (σ_peak − σ(ε_peak + 0.3 %)) / σ_peak, from the loading rows. A run that stopped before
    // 0.3 % past its peak (still hardening at the strain limit) gave no residual: NaN, and the
    // check fails naming it.
    let drop: Vec<f64> = runs
        .iter()
        .map(|r| {
            let c = stress_strain_curve(r, "");
            let Some(k) = (0..c.y.len()).max_by(|&a, &b| c.y[a].total_cmp(&c.y[b])) else {
                return f64::NAN;
            };
            let (e_pk, s_pk) = (c.x[k], c.y[k]);
            (k..c.y.len())
                .find(|&m| c.x[m] >= e_pk + 0.3)
                .map_or(f64::NAN, |after| (s_pk - c.y[after]) / s_pk)
        })
        .collect();
    let missing: Vec<String> = SIGMA3
        .iter()
        .zip(peaks.iter().zip(&drop))
        .filter(|(_, (p, d))| !p.is_finite() || !d.is_finite())
        .map(|(s3, _)| format!("{s3}"))
        .collect();
    if !missing.is_empty() {
        println!(
            "fig6: no peak or no residual 0.3 % past the peak at σ3 = {} MPa (the run stopped first)",
            missing.join(", ")
        );
    }
    let pr = spearman(&peaks);
    let dr = spearman(&drop);
    let ok = missing.is_empty() && pr >= 0.7 && dr <= -0.7;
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
        "peak strength rises with σ3 (ρ ≥ 0.7); peak − residual (the loss 0.3 % after the peak, every run loaded that far) shrinks with σ3 (ρ ≤ −0.7)",
    );
    Ok(())
}

pub(crate) fn table3(suite: &mut Suite) -> Result<()> {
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
    let (first, last) = (dn[0], dn[dn.len() - 1]);
    let ratio = last / first;
    // `ratio <= 0.7` is false for NaN.
    let ok = dn.iter().all(|v| v.is_finite()) && rho <= -0.7 && ratio <= 0.7;
    report(
        suite,
        "table3",
        ok,
        &format!(
            "D_n/ω {:?} (Spearman ρ {rho:.2}); 150 MPa {last:.3} / 0 MPa {first:.3} = {ratio:.2}",
            dn.iter()
                .map(|v| (v * 1000.0).round() / 1000.0)
                .collect::<Vec<_>>()
        ),
        "falls with σ3 (ρ ≤ −0.7) and the 150 MPa value ≤ 0.7 × the 0 MPa value (paper 0.115 / 0.255 = 0.45); paper 0.255, 0.184, 0.140, 0.129, 0.121, 0.121, 0.118, 0.116, 0.115",
    );
    Ok(())
}

pub(crate) fn fig7(suite: &mut Suite) -> Result<()> {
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
    // The trend (§4: "as confining pressure increases, the number of axial splitting cracks
    // decreases, and the shear cracks gradually dominate") is about the type of the cracks: a
    // crack is a tensile (splitting) or a shear crack by the strains that made up its damage
    // when it broke (MODEL §3.6, `CrackMode`). The check reads the share of tensile-mode cracks
    // among those formed up to 0.3 % strain past the peak (the window of fig6, so that runs of
    // different post-peak length compare). Until this round it read the openings of the same
    // cracks instead (D_n ≥ D_s, Eq. 28, `Summary::opening_share_past_peak`, still printed):
    // 0.3 % past the peak the uniaxial specimen has lost 98 % of its strength and its columns
    // slide, so that reading counted 46 % of the 0 MPa splitting cracks (96 % of them broken in
    // tension, the crack bonds lateral) as slip-dominated and did not tell splitting from
    // shear (docs/calibration.md). The slip of the cracks, D_s > D_n of Eq. 28, is checked at
    // high σ3 below, and Table 3's D_n/ω at the peak by the table3 check.
    let until: Vec<f64> = runs.iter().map(|r| time_past_peak(r, 0.3)).collect();
    let window: Vec<(f64, usize)> = runs
        .iter()
        .zip(&until)
        .map(|(r, &u)| {
            // A run that stopped before 0.3 % past its peak gives no share: NaN fails the
            // trend (as the opening share's `None` did).
            if !u.is_finite() {
                return (f64::NAN, 0);
            }
            share(r.cracks.iter().filter(|c| c.time_s <= u), |c| {
                c.mode == CrackMode::Tensile
            })
        })
        .collect();
    let tf: Vec<f64> = window.iter().map(|w| w.0).collect();
    // For information: the openings of the same cracks read 0.3 % past the peak (the trend's
    // measure until this round).
    let opening: Vec<f64> = runs
        .iter()
        .map(|r| match r.summary.opening_share_past_peak {
            Some((v, n)) if n >= MIN_CRACKS_FOR_SHARE => v,
            _ => f64::NAN,
        })
        .collect();
    let ax: Vec<f64> = runs
        .iter()
        .zip(&until)
        .map(|(r, &u)| crack_alignment(r, 0, false, u))
        .collect();
    let (rt, ra, ro) = (spearman(&tf), spearman(&ax), spearman(&opening));
    // Distributed shear at high σ3 (TARGETS fig7), from the cracks at stop: at σ3 ≥ 80 MPa
    // they fill at least half of a 4 × 8 grid of cells over the specimen, number at least half
    // of those at 0 MPa, and most slipped more than they opened (D_s > D_n, Eq. 28), the share
    // over at least 50 cracks.
    let n0 = runs[0].cracks.len();
    let mut high_ok = true;
    let mut high = Vec::new();
    for (r, s3) in runs.iter().zip(SIGMA3) {
        if s3 < 80.0 {
            continue;
        }
        let cells = grid_cells_hit(&r.cracks, r.specimen_box, 4, 8);
        let n = r.cracks.len();
        let (slip, counted) = share(
            r.cracks.iter().filter(|c| c.width_m > 0.0),
            CrackRow::slipped,
        );
        // `slip > 0.5` is false for NaN (fewer than 50 cracks).
        let this = cells >= 16 && 2 * n >= n0 && slip > 0.5;
        high_ok &= this;
        high.push(format!(
            "{s3} MPa: {n} cracks ({:.2} of 0 MPa), {cells}/32 cells, D_s > D_n share {slip:.2} of {counted}{}",
            n as f64 / n0.max(1) as f64,
            if this { "" } else { " (out)" }
        ));
    }
    let ok = rt <= -0.7 && high_ok;
    report(
        suite,
        "fig7",
        ok,
        &format!(
            "tensile-mode share (MODEL §3.6) of the cracks formed to 0.3 % past the peak {:?} over {:?} cracks (ρ {rt:.2}); at stop, 0 MPa {n0} cracks; {}; for information: opening-dominated share (D_n ≥ D_s) of the window cracks read 0.3 % past the peak {:?} (ρ {ro:.2}), lateral alignment of crack bonds {:?} (ρ {ra:.2})",
            tf.iter().map(|v| (v * 100.0).round() / 100.0).collect::<Vec<_>>(),
            window.iter().map(|w| w.1).collect::<Vec<_>>(),
            high.join("; "),
            opening.iter().map(|v| (v * 100.0).round() / 100.0).collect::<Vec<_>>(),
            ax.iter().map(|v| (v * 100.0).round() / 100.0).collect::<Vec<_>>()
        ),
        &format!("splitting at 0 MPa → distributed shear at high σ3: the share of tensile-mode cracks (MODEL §3.6) formed to 0.3 % past the peak falls with σ3 (ρ ≤ −0.7); at σ3 ≥ 80 MPa cracks at stop in ≥ 16 of 32 cells, ≥ half the 0 MPa count, D_s > D_n share > 0.5 (Eq. 28); every share over ≥ {MIN_CRACKS_FOR_SHARE} cracks; opening share and alignment for information"),
    );
    Ok(())
}

pub(crate) fn speed_error(suite: &mut Suite) -> Result<()> {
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
    // The scenes' setting (row 2, safety 0.8 with local damping): its largest relative error
    // against the reference must be ≤ 1 %, as the target line says, and it must be faster.
    let chosen = &rows[2];
    let chosen_err = pts[2].1;
    let ok = rows.iter().all(|r| r.2.is_finite() && r.4.is_finite())
        && chosen_err <= 0.01
        && chosen.1 < r0.1;
    report(
        suite,
        "speed-error-ucs",
        ok,
        &format!(
            "{} settings swept (table above, results/speed_error_ucs.png); the scenes' setting ({}): largest error {:.2} %, {:.1} s against the reference's {:.1} s",
            rows.len(),
            chosen.0,
            chosen_err * 100.0,
            chosen.1,
            r0.1
        ),
        "the scenes use safety 0.8 with local damping 0.7: largest error of E, ν, UCS ≤ 1 % and faster than the reference; UCS and tension run without density scaling, the biaxial series with 10 (error ≈ 3 % on UCS, 2–3× faster)",
    );
    Ok(())
}

/// Resolution study: UCS and direct tension at three particle sizes on the scenario's specimen.
pub(crate) fn resolution(suite: &mut Suite) -> Result<()> {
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

#[cfg(test)]
mod tests {
    use crate::suite::{grid_cells_hit, share, spearman, within};
    use hotfrac_core::record::{CrackMode, CrackRow};

    #[test]
    fn spearman_sees_monotone_trends() {
        assert!((spearman(&[1.0, 2.0, 3.0, 4.0]) - 1.0).abs() < 1e-12);
        assert!((spearman(&[4.0, 3.0, 2.0, 1.0]) + 1.0).abs() < 1e-12);
        assert!(spearman(&[1.0, 3.0, 2.0, 4.0]) > 0.7);
        assert_eq!(spearman(&[1.0, 1.0, 1.0]), 0.0);
    }

    #[test]
    fn a_nan_fails_every_trend() {
        for v in [[1.0, 2.0, f64::NAN], [f64::NAN, 2.0, 1.0]] {
            let r = spearman(&v);
            assert!(r.is_nan(), "{v:?} gave {r}");
            // Every trend test is a comparison, false for NaN.
            assert!(r.partial_cmp(&0.7).is_none() && r.partial_cmp(&-0.7).is_none());
        }
        assert!(within(0.01, 0.05) && within(0.05, 0.05));
        assert!(!within(f64::NAN, 0.05) && !within(0.06, 0.05));
    }

    fn crack(x: f64, y: f64, dn: f64, ds: f64) -> CrackRow {
        CrackRow {
            time_s: 0.0,
            x,
            y,
            mode: CrackMode::Shear,
            i: 0,
            j: 1,
            dn_m: dn,
            ds_m: ds,
            width_m: (dn * dn + ds * ds).sqrt(),
            cause: hotfrac_core::record::CrackCause::Mechanical,
        }
    }

    #[test]
    fn grid_cells_and_shares_count_what_they_say() {
        let bx = [0.0, 0.0, 4.0, 8.0];
        // One crack in each of the 32 unit cells, plus one on the far corner (last cell).
        let mut cs: Vec<CrackRow> = (0..32)
            .map(|k| crack((k % 4) as f64 + 0.5, (k / 4) as f64 + 0.5, 1.0, 0.0))
            .collect();
        cs.push(crack(4.0, 8.0, 0.0, 1.0));
        assert_eq!(grid_cells_hit(&cs, bx, 4, 8), 32);
        assert_eq!(grid_cells_hit(&cs[..5], bx, 4, 8), 5);
        assert_eq!(grid_cells_hit(&cs[..0], bx, 4, 8), 0);
        // 66 cracks, two of them slipped more than they opened.
        let twice: Vec<CrackRow> = cs.iter().chain(&cs).cloned().collect();
        let (s, n) = share(&twice, CrackRow::slipped);
        assert_eq!(n, 66);
        assert!((s - 2.0 / 66.0).abs() < 1e-15);
        // Fewer than 50 cracks: no share.
        let few = &cs[..10];
        assert!(share(few, |_| true).0.is_nan());
    }
}
