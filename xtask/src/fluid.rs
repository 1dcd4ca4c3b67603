//! The fluid checks of `shared/TARGETS.md`: `perm` (Eq. 29), `pressurise` (a borehole in
//! intact rock) and `bd` (breakdown pressure against confinement, beside Hubbert–Willis).

use crate::suite::{report, spearman, within, Suite};
use anyhow::{Context, Result};
use hotfrac_core::record::RunRecord;
use hotfrac_io::{line_plot_png, Curve, LinePlot};
use hotfrac_scenario::{LabTest, Scenario};

/// Relative fluid-balance error above which a fluid run fails (TARGETS "Always").
pub const FLUID_TOLERANCE: f64 = 1e-9;
/// The paper's hydraulic conductivity of the calibrated rock, m/s (§3).
pub const PAPER_CONDUCTIVITY: f64 = 1.9e-12;

/// A fluid scene from `scenarios/`: 40 × 40 mm in quick mode, 60 × 60 mm in the full suite.
fn scene(suite: &Suite, file: &str) -> Result<Scenario> {
    let path = suite.root.join("scenarios").join(file);
    let mut s = hotfrac_io::scenario::load_scenario(&path)?;
    let side = if suite.quick { 0.04 } else { 0.06 };
    s.specimen.width_m = side;
    s.specimen.height_m = side;
    s.specimen.save_packing = None;
    Ok(s)
}

/// The fluid balance of a run: printed, and a failure when above [`FLUID_TOLERANCE`].
fn balance(suite: &mut Suite, key: &str, r: &RunRecord) -> f64 {
    let e = r.summary.fluid_balance_error.unwrap_or(f64::NAN);
    let ok = within(e, FLUID_TOLERANCE);
    println!(
        "scene {key}: fluid balance error {e:.2e} (tolerance {FLUID_TOLERANCE:e}){}",
        if ok { "" } else { " FAIL" }
    );
    suite.all_ok &= ok;
    e
}

fn column(r: &RunRecord, name: &str) -> Vec<f64> {
    r.series.column(name).unwrap_or_default()
}

/// Least-squares slope of `y` against `x` (NaN with fewer than two points).
fn slope(x: &[f64], y: &[f64]) -> f64 {
    hotfrac_coupler::measure::slope(x, y).unwrap_or(f64::NAN)
}

/// `perm`: constant-head permeability (Eq. 29) on the calibrated rock; conductivity within a
/// factor 3 of the paper's 1.9e-12 m/s, flow in = flow out at steady state within 1 %.
pub(crate) fn perm(suite: &mut Suite) -> Result<()> {
    let s = scene(suite, "permeability.ron")?;
    let r = suite.run("permeability", &s)?;
    balance(suite, "permeability", &r);
    let k = r.summary.hydraulic_conductivity_m_s.unwrap_or(f64::NAN);
    let [qin, qout] = r.summary.steady_flow_in_out_m3_s.unwrap_or([f64::NAN; 2]);
    let mismatch = (qin - qout).abs() / qin;
    let ratio = k / PAPER_CONDUCTIVITY;
    let steady = r.summary.stop_reason.starts_with("steady");
    let ok = within((ratio.ln()).abs(), 3f64.ln()) && within(mismatch, 0.01) && steady;
    report(
        suite,
        "perm",
        ok,
        &format!(
            "k = {k:.3e} m/s ({ratio:.2} × the paper's), inflow {qin:.3e}, outflow {qout:.3e} m³/s per m (differ by {:.2} %), {}",
            100.0 * mismatch,
            r.summary.stop_reason
        ),
        "k within a factor 3 of 1.9e-12 m/s, flow in = flow out within 1 % at steady state",
    );
    Ok(())
}

/// `pressurise`: injection into the borehole of intact rock (bonds that cannot break). With
/// the rock frozen, P(t) = K_f Q t / V_b to 1e-9; with elastic rock the rate is lower.
pub(crate) fn pressurise(suite: &mut Suite) -> Result<()> {
    let elastic = scene(suite, "pressurise.ron")?;
    let mut rigid = elastic.clone();
    let LabTest::Injection(inj) = &mut rigid.test else {
        anyhow::bail!("pressurise.ron is not an injection scene");
    };
    inj.rigid = true;
    // A sealed borehole: with the rock frozen, fluid still seeps from the borehole into the
    // dry pores around it through the w0 apertures; a viscous fluid (1000 Pa·s) keeps that
    // seepage below 1e-10 of the injected volume, so the check sees the borehole alone.
    let mut fluid = rigid.fluid.context("pressurise.ron has no fluid")?;
    fluid.viscosity_pa_s = 1e3;
    rigid.fluid = Some(fluid);
    let kf = fluid.bulk_modulus_pa;
    let q = match inj.source {
        hotfrac_scenario::InjectionSource::Rate(q) => q,
        hotfrac_scenario::InjectionSource::Pressure(_) => {
            anyhow::bail!("pressurise.ron must inject at a rate")
        }
    };
    let runs = suite.run_many(vec![
        ("pressurise_rigid".into(), rigid),
        ("pressurise_elastic".into(), elastic),
    ])?;
    let (rr, re) = (&runs[0], &runs[1]);
    balance(suite, "pressurise_rigid", rr);
    balance(suite, "pressurise_elastic", re);
    let vb = rr.summary.borehole_volume_m3.unwrap_or(f64::NAN);
    let (t, p) = (column(rr, "time_s"), column(rr, "borehole_pressure_mpa"));
    // The largest relative departure from K_f Q t / V_b over the rows with pressure.
    let mut worst: f64 = 0.0;
    for (ti, pi) in t.iter().zip(&p) {
        let exact = kf * q * ti / vb * 1e-6;
        if exact > 0.0 {
            worst = worst.max((pi - exact).abs() / exact);
        }
    }
    if t.is_empty() {
        worst = f64::NAN;
    }
    let rate_rigid = slope(&t, &p);
    let (te, pe) = (column(re, "time_s"), column(re, "borehole_pressure_mpa"));
    let rate_elastic = slope(&te, &pe);
    let ratio = rate_elastic / rate_rigid;
    let cracks = re.cracks.len() + rr.cracks.len();
    let ok = within(worst, 1e-9) && ratio < 1.0 && ratio > 0.0 && cracks == 0;
    let _ = line_plot_png(
        &suite.out.join("pressurise.png"),
        &LinePlot {
            title: "pressurise: borehole pressure of intact rock".into(),
            x_label: "time (ms)".into(),
            y_label: "borehole pressure (MPa)".into(),
            curves: vec![
                Curve {
                    label: "rigid rock".into(),
                    x: t.iter().map(|v| v * 1e3).collect(),
                    y: p.clone(),
                },
                Curve {
                    label: "elastic rock".into(),
                    x: te.iter().map(|v| v * 1e3).collect(),
                    y: pe.clone(),
                },
                Curve {
                    label: "K_f Q t / V_b".into(),
                    x: t.iter().map(|v| v * 1e3).collect(),
                    y: t.iter().map(|ti| kf * q * ti / vb * 1e-6).collect(),
                },
            ],
            ..Default::default()
        },
    );
    report(
        suite,
        "pressurise",
        ok,
        &format!(
            "rigid: dP/dt {:.4e} MPa/s against K_f Q / V_b = {:.4e} (V_b {vb:.4e} m³/m), largest relative departure {worst:.1e}; elastic: {:.4e} MPa/s, ratio elastic/rigid {ratio:.4}; {cracks} cracks",
            rate_rigid,
            kf * q / vb * 1e-6,
            rate_elastic
        ),
        "rigid P(t) = K_f Q t / V_b to 1e-9; elastic rate lower (ratio < 1); no crack",
    );
    Ok(())
}

/// `bd`: breakdown pressure at isotropic 5 and 30 MPa, 25 °C: rises with σ; beside
/// Hubbert–Willis P_b = 3σ_h − σ_H + T (isotropic: 2σ + T), T the suite's own tensile strength.
pub(crate) fn bd(suite: &mut Suite) -> Result<()> {
    let base = scene(suite, "injection.ron")?;
    let sigmas = [5.0, 30.0];
    let mut items = Vec::new();
    for s in sigmas {
        let mut sc = base.clone();
        if let LabTest::Injection(inj) = &mut sc.test {
            inj.sigma_x_mpa = s;
            inj.sigma_y_mpa = s;
            // Breakdown needs about σ × 2 + T; at 0.001 m³/s the 30 MPa case takes longer.
            inj.max_time_s = inj.max_time_s.max(0.01);
        }
        sc.name = format!("injection_{s:02.0}mpa");
        items.push((sc.name.clone(), sc));
    }
    let tension = suite.scenario("tension.ron")?;
    items.push(("tension".into(), tension));
    let runs = suite.run_many(items)?;
    let t_mpa = runs[2].summary.tensile_strength_mpa.unwrap_or(f64::NAN);
    let mut bd = Vec::new();
    let mut lines = Vec::new();
    let mut curves = Vec::new();
    for (k, s) in sigmas.iter().enumerate() {
        let r = &runs[k];
        balance(suite, &r.scenario, r);
        let b = r.summary.breakdown_pressure_mpa.unwrap_or(f64::NAN);
        let hw = 2.0 * s + t_mpa;
        bd.push(b);
        lines.push(format!(
            "σ = {s} MPa: P_b {b:.2} MPa, Hubbert–Willis {hw:.2} MPa, ratio {:.2} ({} cracks, {})",
            b / hw,
            r.cracks.len(),
            r.summary.stop_reason
        ));
        curves.push(Curve {
            label: format!("σ = {s} MPa"),
            x: column(r, "time_s").iter().map(|v| v * 1e3).collect(),
            y: column(r, "borehole_pressure_mpa"),
        });
    }
    let _ = line_plot_png(
        &suite.out.join("bd.png"),
        &LinePlot {
            title: "bd: borehole pressure, isotropic confinement, 25 °C".into(),
            x_label: "time (ms)".into(),
            y_label: "borehole pressure (MPa)".into(),
            curves,
            ..Default::default()
        },
    );
    let rises = spearman(&bd) > 0.99 && bd.iter().all(|b| b.is_finite());
    report(
        suite,
        "bd",
        rises,
        &format!(
            "{}; T = {t_mpa:.2} MPa (suite's direct tension)",
            lines.join("; ")
        ),
        "breakdown pressure rises with σ (printed beside 3σh − σH + T)",
    );
    Ok(())
}

/// `speed-error-hf`: one injection scene (isotropic 5 MPa, 25 °C) with the choices that trade
/// accuracy for time: the fluid integrator and the fluid cadence. Error of the breakdown
/// pressure and of the injected volume at the end against the most accurate setting (implicit,
/// fluid every step); the scenes' setting must be within 2 % of it.
pub(crate) fn speed_error_hf(suite: &mut Suite) -> Result<()> {
    let mut base = scene(suite, "injection.ron")?;
    if suite.quick {
        // 25 × 25 mm in quick mode: five runs of a few hundred discs.
        base.specimen.width_m = 0.025;
        base.specimen.height_m = 0.025;
    }
    let default_every = match &base.test {
        LabTest::Injection(i) => i.fluid_every_steps,
        _ => anyhow::bail!("injection.ron is not an injection scene"),
    };
    let variant = |every: u64, explicit: bool| -> Scenario {
        let mut s = base.clone();
        if let LabTest::Injection(i) = &mut s.test {
            i.fluid_every_steps = every;
        }
        if let Some(f) = s.fluid.as_mut() {
            f.integrator = if explicit {
                hotfrac_hydraulics::Integrator::Explicit
            } else {
                hotfrac_hydraulics::Integrator::Implicit
            };
        }
        s.name = format!(
            "hf_{}_every_{every}",
            if explicit { "explicit" } else { "implicit" }
        );
        s
    };
    let mut names = vec![(1, false), (5, false), (20, false), (1, true)];
    if !names.contains(&(default_every, false)) {
        names.insert(1, (default_every, false));
    }
    let mut lines = Vec::new();
    let mut reference: Option<(f64, f64)> = None;
    let mut default_err = f64::NAN;
    for (every, explicit) in names {
        let s = variant(every, explicit);
        let label = s.name.clone();
        let packing = hotfrac_cli::packing_for(&s, &suite.root.join("scenarios"))?;
        let t0 = std::time::Instant::now();
        let r = hotfrac_coupler::run_lab(&s, &packing, &mut hotfrac_coupler::Silent);
        let secs = t0.elapsed().as_secs_f64();
        match r {
            Ok(r) => {
                let bd = r.summary.peak_borehole_pressure_mpa.unwrap_or(f64::NAN);
                // The time of the peak (the breakdown time when the rock broke down).
                let (t, p) = (column(&r, "time_s"), column(&r, "borehole_pressure_mpa"));
                let vol = p
                    .iter()
                    .zip(&t)
                    .max_by(|a, b| a.0.total_cmp(b.0))
                    .map_or(f64::NAN, |(_, &ti)| ti);
                let bal = r.summary.fluid_balance_error.unwrap_or(f64::NAN);
                let (rb, rv) = *reference.get_or_insert((bd, vol));
                let err = ((bd - rb) / rb).abs().max(((vol - rv) / rv).abs());
                if every == default_every && !explicit {
                    default_err = err;
                }
                lines.push(format!(
                    "{label}: {secs:.1} s, peak borehole pressure {bd:.3} MPa at {:.4} ms, error {:.2} %, fluid balance {bal:.1e}",
                    vol * 1e3,
                    100.0 * err
                ));
            }
            Err(e) => lines.push(format!("{label}: {secs:.1} s, refused: {e}")),
        }
    }
    for l in &lines {
        println!("  speed-error-hf {l}");
    }
    let ok = within(default_err, 0.02);
    report(
        suite,
        "speed-error-hf",
        ok,
        &format!(
            "the scenes' setting (implicit, fluid every {default_every} steps) within {:.2} % of implicit every step; {} settings measured",
            100.0 * default_err,
            lines.len()
        ),
        "the scenes' fluid setting within 2 % of the most accurate one (peak borehole pressure and its time)",
    );
    Ok(())
}
