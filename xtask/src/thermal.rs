//! The heat checks of `shared/TARGETS.md`: fig3 (conductivity), fig4 and fig5 (heat-treated
//! uniaxial tests), fig19 (heating rate).

use crate::suite::{crack_alignment, grid_cells_hit, report, share, spearman, Suite};
use anyhow::Result;
use hotfrac_core::record::{CrackMode, CrackRow, RunRecord};
use hotfrac_io::{
    curve_measures::{closure_index, dead_travel},
    line_plot_png,
    outputs::stress_strain_curve,
    Curve, LinePlot,
};
use hotfrac_scenario::Scenario;

/// Treatment temperatures of Fig. 4 and Fig. 5, °C.
pub const TEMPERATURES: [f64; 8] = [25.0, 200.0, 300.0, 400.0, 500.0, 600.0, 700.0, 800.0];
/// Heating rates of Fig. 19, °C/min.
pub const RATES: [f64; 3] = [0.45, 0.9, 1.35];

/// Furnace increment of the quick suite, °C (the scenario's is used in the full suite).
const QUICK_INCREMENT_C: f64 = 40.0;

/// Width and height of the treated specimens in the quick suite, m (R_min 0.5 mm as every quick
/// scene: 1 417 discs; the full suite uses the scenario's 50 × 100 mm, 2 916 discs). Larger than
/// the 25 × 50 mm of the other quick scenes because fig5 compares shares of loading cracks at
/// two temperatures: on 720 discs the 25 °C share alone scatters by more than the thermal effect
/// (docs/calibration.md, "Heat and thermal treatments").
const QUICK_SPECIMEN_M: (f64, f64) = (0.035, 0.07);

/// Extra seeds (added to the scenario's) that measure the seed-to-seed scatter of fig4 and
/// fig19.
const SCATTER_SEEDS: [u64; 2] = [1, 2];

/// [`treated`] with the scenario's seed plus `extra` (a new packing; key suffix `_seedN`).
fn treated_seed(suite: &Suite, target_c: f64, rate: f64, extra: u64) -> Result<(String, Scenario)> {
    let (key, mut s) = treated(suite, target_c, rate)?;
    if extra == 0 {
        return Ok((key, s));
    }
    s.seed += extra;
    let key = format!("{key}_seed{extra}");
    s.name = key.clone();
    Ok((key, s))
}

/// Largest minus smallest of `v` (NaN if any is NaN).
fn spread(v: &[f64]) -> f64 {
    if v.iter().any(|x| x.is_nan()) {
        return f64::NAN;
    }
    let hi = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let lo = v.iter().copied().fold(f64::INFINITY, f64::min);
    hi - lo
}

fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len() as f64
}

/// The runs at `target_c` and `rate` with the scenario's seed and each of [`SCATTER_SEEDS`].
fn seeds(suite: &mut Suite, target_c: f64, rate: f64) -> Result<Vec<RunRecord>> {
    let items = std::iter::once(0)
        .chain(SCATTER_SEEDS)
        .map(|k| treated_seed(suite, target_c, rate, k))
        .collect::<Result<Vec<_>>>()?;
    suite.run_many(items)
}

fn treated(suite: &Suite, target_c: f64, rate: f64) -> Result<(String, Scenario)> {
    let mut s = suite.scenario("heat_treated_ucs.ron")?;
    let t = s
        .treatment
        .as_mut()
        .ok_or_else(|| anyhow::anyhow!("heat_treated_ucs.ron has no treatment"))?;
    t.target_c = target_c;
    t.rate_c_per_min = rate;
    if suite.quick {
        t.increment_c = QUICK_INCREMENT_C;
        (s.specimen.width_m, s.specimen.height_m) = QUICK_SPECIMEN_M;
    }
    let key = format!(
        "heat_treated_{:03}c_{:03}",
        target_c as u32,
        (rate * 100.0).round() as u32
    );
    s.name = key.clone();
    Ok((key, s))
}

/// The eight treated UCS runs of Fig. 4 (0.45 °C/min).
fn family(suite: &mut Suite) -> Result<Vec<RunRecord>> {
    let items = TEMPERATURES
        .iter()
        .map(|&t| treated(suite, t, 0.45))
        .collect::<Result<Vec<_>>>()?;
    suite.run_many(items)
}

/// Dead travel that a stricter check refuses, strain in %: a specimen that travels this far
/// before it carries 1 % of its peak came out of the furnace split or with loose ends (with
/// the cycled 30-step budget: 0.26 % for two quick 800 °C specimens, 0.14–0.16 % for the quick
/// 600 °C ones at 0.9 and 1.35 °C/min; every quasi-static one: none, it carries load from the
/// first recorded row; docs/calibration.md).
const MAX_DEAD_TRAVEL_PCT: f64 = 0.05;

/// The dead travel (%) and the closure index of one loading curve ([`dead_travel`],
/// [`closure_index`]: how non-linear the start is, the closure of thermal cracks the paper
/// reads in Fig. 4, §4).
fn start_of(c: &Curve) -> (f64, f64) {
    (dead_travel(c), closure_index(c))
}

/// Peak strain from the seated start, %: the run's peak strain less the dead travel `travel`
/// (%) of its loading curve. A specimen that came out of the furnace split first travels
/// without load, and that travel is not the ductility of Fig. 19.
fn seated_peak(r: &RunRecord, travel: f64) -> f64 {
    r.summary.peak_strain.map_or(f64::NAN, |v| v * 100.0) - travel
}

/// [`start_of`] of each run's loading curve: (dead travels, closure indices).
fn starts(runs: &[RunRecord]) -> (Vec<f64>, Vec<f64>) {
    runs.iter()
        .map(|r| start_of(&stress_strain_curve(r, "")))
        .unzip()
}

/// A family of uniaxial stress–strain curves in one PNG.
fn stress_strain_png(path: &std::path::Path, title: String, curves: Vec<Curve>) -> Result<()> {
    line_plot_png(
        path,
        &LinePlot {
            title,
            x_label: "axial strain (%)".into(),
            y_label: "axial stress (MPa, compression positive)".into(),
            curves,
            log_x: false,
            log_y: false,
            points: false,
        },
    )?;
    Ok(())
}

fn fmt_list(v: &[f64], digits: usize) -> String {
    let s: Vec<String> = v.iter().map(|x| format!("{x:.digits$}")).collect();
    format!("[{}]", s.join(", "))
}

/// The share of `cracks` that slipped more than they opened by the time of their record (the
/// stop, for a finished run): D_s > D_n (Eq. 28), as fig7 reads splitting against shear. NaN
/// over fewer than [`crate::suite::MIN_CRACKS_FOR_SHARE`] cracks.
fn slip_share<'a>(cracks: impl IntoIterator<Item = &'a CrackRow>) -> f64 {
    share(cracks, CrackRow::slipped).0
}

/// The crack rows of each run of `runs`.
fn crack_sets(runs: &[RunRecord]) -> Vec<&[CrackRow]> {
    runs.iter().map(|r| r.cracks.as_slice()).collect()
}

/// fig5's slip criterion over seeds: the share of [`slip_share`] of every crack at the stop
/// (thermal and loading: the paper's "shear failure along tensile cracks … because of thermal
/// damage before the compression", §4, read as shear on the thermal cracks) of each `cold` and
/// each `hot` run. Returns the shares and whether every hot share is above every cold one (the
/// smallest hot above the largest cold: beyond the seed scatter); a NaN share (under 50 cracks)
/// or an empty side fails.
fn slip_beyond_seeds(cold: &[&[CrackRow]], hot: &[&[CrackRow]]) -> (Vec<f64>, Vec<f64>, bool) {
    let c: Vec<f64> = cold.iter().map(|v| slip_share(*v)).collect();
    let h: Vec<f64> = hot.iter().map(|v| slip_share(*v)).collect();
    // `>` is false with a NaN on either side.
    let ok = !c.is_empty() && !h.is_empty() && h.iter().all(|a| c.iter().all(|b| a > b));
    (c, h, ok)
}

/// fig3: conductivity by Eq. 30.
pub fn fig3(suite: &mut Suite) -> Result<()> {
    let s = suite.scenario("conductivity.ron")?;
    let r = suite.run("conductivity", &s)?;
    if let Some(th) = r.thermal() {
        let range = hotfrac_io::outputs::temperature_range(&th.frames).unwrap_or((25.0, 100.0));
        for (role, f) in hotfrac_io::outputs::temperature_snapshots(th) {
            hotfrac_io::temperature_map_png(
                &suite.out.join(format!("fig3_temperature_{role}.png")),
                f,
                range,
                &format!("Fig. 3: temperature (°C), {role}, t = {:.0} s", f.time_s),
            )?;
        }
    }
    let k = r.summary.conductivity_w_mk.unwrap_or(f64::NAN);
    let hb = r.summary.heat_balance_error.unwrap_or(f64::NAN);
    let input = s.heat.as_ref().map_or(f64::NAN, |h| h.conductivity_w_mk);
    let ok = (1.7..=4.0).contains(&k) && hb < 1e-9;
    report(
        suite,
        "fig3",
        ok,
        &format!(
            "k_t,model {k:.2} W/mK by Eq. 30 (input k_t {input} W/mK, {} particles, {:.0} s of conduction); heat balance error {hb:.1e}",
            r.summary.particles, r.summary.simulated_time_s
        ),
        "k_t,model within 1.7–4.0 W/mK (paper 3.57 from 3.0); heat balance error < 1e-9",
    );
    Ok(())
}

/// fig4: the treated stress–strain family and its trends.
pub fn fig4(suite: &mut Suite) -> Result<()> {
    let runs = family(suite)?;
    let curves: Vec<Curve> = runs
        .iter()
        .zip(TEMPERATURES)
        .map(|(r, t)| stress_strain_curve(r, &format!("{t} °C")))
        .collect();
    let (travel, nl): (Vec<f64>, Vec<f64>) = curves.iter().map(start_of).unzip();
    stress_strain_png(
        &suite.out.join("fig4_stress_strain.png"),
        "Fig. 4: uniaxial compression after heating to T at 0.45 °C/min and cooling".into(),
        curves,
    )?;
    let ucs: Vec<f64> = runs
        .iter()
        .map(|r| r.summary.peak_stress_mpa.unwrap_or(f64::NAN))
        .collect();
    let e: Vec<f64> = runs
        .iter()
        .map(|r| r.summary.youngs_modulus_gpa.unwrap_or(f64::NAN))
        .collect();
    let eps: Vec<f64> = runs
        .iter()
        .map(|r| r.summary.peak_strain.unwrap_or(f64::NAN) * 100.0)
        .collect();
    let rise = spearman(&ucs[..3]);
    let fall = spearman(&ucs[2..]);
    let e_fall = spearman(&e[2..]);
    let eps_rise = spearman(&eps);
    let nl_rise = spearman(&nl);
    // Magnitude of the non-linearity (a trend alone passed on noise): the 800 °C index, mean
    // over three seeds, positive (a concave-up start), at least twice the 25 °C one where
    // that is positive, and above it by more than the index's seed-to-seed spread at either
    // temperature.
    let s25 = seeds(suite, 25.0, 0.45)?;
    let s800 = seeds(suite, 800.0, 0.45)?;
    let (travel25, nl25) = starts(&s25);
    let (travel800, nl800) = starts(&s800);
    let (m25, m800) = (mean(&nl25), mean(&nl800));
    let scatter = spread(&nl25).max(spread(&nl800));
    // Written so that a NaN fails.
    let nl_big = m800 >= 2.0 * m25.max(0.0) && m800 > 0.0 && m800 - m25 > scatter;
    // A specimen that came out of the furnace split travels before it carries load: that is
    // not the rock of Fig. 4 (every curve of the paper carries load from the start).
    let travel_all: Vec<f64> = travel
        .iter()
        .copied()
        .chain(travel25)
        .chain(travel800)
        .collect();
    let seated_ok = travel_all.iter().all(|&t| t <= MAX_DEAD_TRAVEL_PCT);
    let ok = seated_ok
        && ucs[2] > ucs[0]
        && rise >= 0.5
        && fall <= -0.7
        && e_fall <= -0.7
        && eps_rise >= 0.7
        && nl_rise >= 0.7
        && nl_big;
    report(
        suite,
        "fig4",
        ok,
        &format!(
            "T {} °C: UCS {} MPa (25→300 ρ {rise:.2}, 300→800 ρ {fall:.2}); E {} GPa (300→800 ρ {e_fall:.2}); peak strain {} % (ρ {eps_rise:.2}); initial non-linearity {} (ρ {nl_rise:.2}); over seeds: 25 °C {} (mean {m25:.3}), 800 °C {} (mean {m800:.3}), spread {scatter:.3}; dead travel before the curve carries load {} %, seeds {} % (≤ {MAX_DEAD_TRAVEL_PCT}: {seated_ok})",
            fmt_list(&TEMPERATURES, 0),
            fmt_list(&ucs, 1),
            fmt_list(&e, 1),
            fmt_list(&eps, 3),
            fmt_list(&nl, 2),
            fmt_list(&nl25, 3),
            fmt_list(&nl800, 3),
            fmt_list(&travel, 3),
            fmt_list(&travel_all[travel.len()..], 3),
        ),
        "every specimen carries load from the start (dead travel ≤ 0.05 % strain: none came out of the furnace split); UCS rises 25→300 °C (UCS(300) > UCS(25), ρ ≥ 0.5 over 25, 200, 300) and falls 300→800 (ρ ≤ −0.7); E falls above 300 (ρ ≤ −0.7); peak strain rises with T (ρ ≥ 0.7); the initial non-linear part grows with T (closure index, ρ ≥ 0.7), its 800 °C index (mean of 3 seeds) positive, ≥ 2 × the 25 °C one where that is positive and above it by more than the seed spread",
    );
    Ok(())
}

/// fig5: crack patterns after treatment and failure.
pub fn fig5(suite: &mut Suite) -> Result<()> {
    let runs = family(suite)?;
    for (r, t) in runs.iter().zip(TEMPERATURES) {
        if let Some(f) = r.frames.last() {
            hotfrac_io::crack_pattern_png(
                &suite.out.join(format!("fig5_cracks_{:03}c.png", t as u32)),
                f,
                &r.cracks,
                r.specimen_box,
                &format!(
                    "Fig. 5: {t} °C, thermal cracks (yellow–red) and loading cracks (viridis)"
                ),
            )?;
        }
    }
    let thermal: Vec<f64> = runs
        .iter()
        .map(|r| r.summary.thermal_cracks as f64)
        .collect();
    // Shear among the loading cracks, two ways (information): the damage mode at breakage
    // (shear part of Eq. 6 dominated), and the displacement at the end, D_s > D_n (Eq. 28).
    fn loading(r: &RunRecord) -> impl Iterator<Item = &CrackRow> {
        r.cracks.iter().filter(|c| !c.is_thermal())
    }
    let mode_shear: Vec<f64> = runs
        .iter()
        .map(|r| share(loading(r), |c| c.mode == CrackMode::Shear).0)
        .collect();
    let slip_loading: Vec<f64> = runs.iter().map(|r| slip_share(loading(r))).collect();
    // The criterion's share: every crack at the stop, thermal and loading (the shear at high T
    // is on the thermal cracks, which slide under the load; docs/calibration.md, "fig5: the
    // slip criterion counts the shear along the thermal cracks"), over three seeds a side.
    let slip_all: Vec<f64> = runs.iter().map(|r| slip_share(&r.cracks)).collect();
    let cold = seeds(suite, TEMPERATURES[0], 0.45)?;
    let hot = seeds(suite, TEMPERATURES[TEMPERATURES.len() - 1], 0.45)?;
    let (slip25, slip800, slip_ok) = slip_beyond_seeds(&crack_sets(&cold), &crack_sets(&hot));
    for (r, t) in [
        (&cold[0], TEMPERATURES[0]),
        (&hot[0], TEMPERATURES[TEMPERATURES.len() - 1]),
    ] {
        hotfrac_io::crack_slip_png(
            &suite.out.join(format!("fig5_slip_{:03}c.png", t as u32)),
            r,
            &format!(
                "Fig. 5, {t} °C: D_s > D_n at the stop, {:.3} of all cracks",
                slip_share(&r.cracks)
            ),
        )?;
    }
    let r25 = &runs[0];
    let tf = r25.summary.cracks_tensile as f64 / r25.cracks.len().max(1) as f64;
    let ax = crack_alignment(r25, 0, true, f64::INFINITY);
    let last = thermal.len() - 1;
    // Rising with T: never fewer at a higher temperature (most treatments below the onset
    // have none, so a rank correlation would be dominated by ties).
    let th_rise = thermal.windows(2).all(|w| w[1] >= w[0]);
    // A thermal crack network at 800 °C: at least 2 % of the bonds broken by heat before
    // loading, in at least half of a 4 × 8 grid of cells; and more thermal cracks at 800 than
    // at 500 °C (TARGETS fig5).
    let r800 = &runs[last];
    let bonds800 = r800.summary.bonds as f64;
    let th_share = thermal[last] / bonds800;
    let th_cells = grid_cells_hit(
        r800.cracks.iter().filter(|c| c.is_thermal()),
        r800.specimen_box,
        4,
        8,
    );
    let k500 = TEMPERATURES.iter().position(|&t| t == 500.0).unwrap_or(0);
    let network = th_share >= 0.02 && th_cells >= 16 && thermal[last] > thermal[k500];
    let ok = tf > 0.5
        && ax > 0.7
        && thermal[0] == 0.0
        && thermal[last] > 0.0
        && th_rise
        && network
        && slip_ok;
    report(
        suite,
        "fig5",
        ok,
        &format!(
            "25 °C: tensile share {tf:.2}, |cos| of tensile crack bonds to the lateral axis {ax:.2}; thermal cracks before loading {} (non-decreasing: {th_rise}); 800 °C: {:.2} % of {bonds800} bonds, in {th_cells}/32 cells; cracks (thermal and loading) that slipped more than they opened by the stop (D_s > D_n) {}, over seeds 25 °C {}, 800 °C {} (beyond: {slip_ok}); loading cracks only {}; shear-mode share of the loading cracks at breakage {}",
            fmt_list(&thermal, 0),
            th_share * 100.0,
            fmt_list(&slip_all, 3),
            fmt_list(&slip25, 3),
            fmt_list(&slip800, 3),
            fmt_list(&slip_loading, 3),
            fmt_list(&mode_shear, 3)
        ),
        "axial splitting at 25 °C (tensile share > 0.5, |cos| > 0.7); no thermal cracks at 25 °C, never fewer at a higher T; at 800 °C ≥ 2 % of bonds broken by heat, in ≥ 16 of 32 cells, more than at 500 °C; more shear along the cracks at 800 °C than at 25 °C: the D_s > D_n share of all cracks at the stop (thermal and loading, each share over ≥ 50 cracks), smallest of 3 seeds at 800 °C above the largest of 3 at 25 °C",
    );
    Ok(())
}

/// fig19: heating rate at 600 °C (and 400 °C in the full suite).
pub fn fig19(suite: &mut Suite) -> Result<()> {
    let mut lines = Vec::new();
    let mut ok = true;
    // The quick suite runs the 600 °C set only (two treatments fewer).
    let targets: &[f64] = if suite.quick {
        &[600.0]
    } else {
        &[600.0, 400.0]
    };
    for &target in targets {
        let items = RATES
            .iter()
            .map(|&rate| treated(suite, target, rate))
            .collect::<Result<Vec<_>>>()?;
        let runs = suite.run_many(items)?;
        let curves: Vec<Curve> = runs
            .iter()
            .zip(RATES)
            .map(|(r, rate)| stress_strain_curve(r, &format!("{rate} °C/min")))
            .collect();
        let travel: Vec<f64> = curves.iter().map(dead_travel).collect();
        stress_strain_png(
            &suite
                .out
                .join(format!("fig19_rates_{:03}c.png", target as u32)),
            format!("Fig. 19: heated to {target} °C at three rates, cooled, UCS"),
            curves,
        )?;
        let get = |f: &dyn Fn(&RunRecord) -> Option<f64>| -> Vec<f64> {
            runs.iter().map(|r| f(r).unwrap_or(f64::NAN)).collect()
        };
        let ucs = get(&|r| r.summary.peak_stress_mpa);
        let e = get(&|r| r.summary.youngs_modulus_gpa);
        let eps: Vec<f64> = runs
            .iter()
            .zip(&travel)
            .map(|(r, &t)| seated_peak(r, t))
            .collect();
        let intact = travel.iter().all(|&t| t <= MAX_DEAD_TRAVEL_PCT);
        let fo: Vec<String> = runs
            .iter()
            .map(|r| {
                r.thermal()
                    .and_then(|t| t.stages.first())
                    .map_or("-".into(), |s| format!("{:.0}", s.fourier_number))
            })
            .collect();
        // Mechanical steps per °C of the heating stage (MODEL §6: a cycled treatment spends a
        // fixed budget per furnace minute, so a faster rate gives fewer per °C).
        let per_c: Vec<String> = runs
            .iter()
            .zip(RATES)
            .map(|(r, rate)| {
                r.thermal()
                    .and_then(|t| t.stages.first())
                    .map_or("-".into(), |s| {
                        format!(
                            "{:.1}",
                            s.mechanical_steps as f64 / (rate * s.duration_s / 60.0)
                        )
                    })
            })
            .collect();
        let (a, b, c) = (spearman(&ucs), spearman(&e), spearman(&eps));
        // The change from the slowest to the fastest rate must exceed the seed-to-seed spread
        // at the slowest rate (three seeds), else the trend is noise.
        let sd = seeds(suite, target, RATES[0])?;
        let sget = |f: &dyn Fn(&RunRecord) -> Option<f64>| -> Vec<f64> {
            sd.iter().map(|r| f(r).unwrap_or(f64::NAN)).collect()
        };
        let sc = [
            spread(&sget(&|r| r.summary.peak_stress_mpa)),
            spread(&sget(&|r| r.summary.youngs_modulus_gpa)),
            spread(
                &sd.iter()
                    .zip(&starts(&sd).0)
                    .map(|(r, &t)| seated_peak(r, t))
                    .collect::<Vec<_>>(),
            ),
        ];
        let n = RATES.len() - 1;
        let change = [ucs[0] - ucs[n], e[0] - e[n], eps[n] - eps[0]];
        let beyond = change.iter().zip(&sc).all(|(d, s)| d > s);
        ok &= intact && a <= -0.7 && b <= -0.7 && c >= 0.7 && beyond;
        lines.push(format!(
            "{target} °C: dead travel {} % (≤ {MAX_DEAD_TRAVEL_PCT}: {intact}); UCS {} MPa (ρ {a:.2}), E {} GPa (ρ {b:.2}), peak strain from the seated start {} % (ρ {c:.2}); change slowest→fastest (UCS fall, E fall, strain rise) {} against the seed spread {} (beyond: {beyond}); heating-stage Fourier numbers [{}], mechanical steps per °C [{}]",
            fmt_list(&travel, 3),
            fmt_list(&ucs, 1),
            fmt_list(&e, 1),
            fmt_list(&eps, 3),
            fmt_list(&change, 3),
            fmt_list(&sc, 3),
            fo.join(", "),
            per_c.join(", ")
        ));
    }
    report(
        suite,
        "fig19",
        ok,
        &format!("rates {} °C/min; {}", fmt_list(&RATES, 2), lines.join("; ")),
        "no specimen comes out of the furnace split (dead travel ≤ 0.05 % strain); UCS and E fall as the heating rate rises (ρ ≤ −0.7), peak strain from the seated start rises (ρ ≥ 0.7), each change 0.45→1.35 °C/min beyond the spread of three seeds at 0.45, at each temperature (600 °C; and 400 °C in the full suite)",
    );
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `n` cracks of which `slipped` have D_s > D_n (a thermal crack every third).
    fn cracks(n: usize, slipped: usize) -> Vec<CrackRow> {
        (0..n)
            .map(|k| CrackRow {
                time_s: k as f64,
                x: 0.0,
                y: 0.0,
                mode: CrackMode::Tensile,
                i: 0,
                j: 1,
                dn_m: 1e-6,
                ds_m: if k < slipped { 2e-6 } else { 0.5e-6 },
                width_m: 1e-6,
                cause: if k % 3 == 0 {
                    hotfrac_core::record::CrackCause::Thermal
                } else {
                    hotfrac_core::record::CrackCause::Mechanical
                },
            })
            .collect()
    }

    fn shares(cold: &[Vec<CrackRow>], hot: &[Vec<CrackRow>]) -> (Vec<f64>, Vec<f64>, bool) {
        let c: Vec<&[CrackRow]> = cold.iter().map(Vec::as_slice).collect();
        let h: Vec<&[CrackRow]> = hot.iter().map(Vec::as_slice).collect();
        slip_beyond_seeds(&c, &h)
    }

    #[test]
    fn the_slip_criterion_passes_when_every_hot_seed_is_above_every_cold_one() {
        // All cracks count, thermal ones included; equal D_s = D_n is not slip.
        let mut tie = cracks(100, 36);
        tie[0].ds_m = tie[0].dn_m;
        let cold = [tie, cracks(100, 38), cracks(200, 72)];
        let hot = [cracks(100, 43), cracks(100, 46), cracks(1000, 440)];
        let (c, h, ok) = shares(&cold, &hot);
        assert_eq!(c, vec![0.35, 0.38, 0.36]);
        assert_eq!(h, vec![0.43, 0.46, 0.44]);
        assert!(ok);
    }

    #[test]
    fn the_slip_criterion_fails_when_the_seeds_overlap() {
        // The hot mean (0.43) is above the cold mean (0.37), but one hot seed is below the
        // largest cold seed: not beyond the scatter.
        let cold = [cracks(100, 36), cracks(100, 40), cracks(100, 35)];
        let hot = [cracks(100, 45), cracks(100, 39), cracks(100, 45)];
        let (_, _, ok) = shares(&cold, &hot);
        assert!(!ok);
        // Equal shares do not pass either.
        let (_, _, ok) = shares(&[cracks(100, 40)], &[cracks(100, 40)]);
        assert!(!ok);
    }

    #[test]
    fn the_slip_criterion_fails_on_too_few_cracks_or_nothing() {
        // 49 cracks, all slipped: no share (NaN), and the criterion fails.
        let (_, h, ok) = shares(&[cracks(100, 30)], &[cracks(100, 60), cracks(49, 49)]);
        assert!(h[1].is_nan() && !ok);
        let (c, _, ok) = shares(&[cracks(100, 30), cracks(10, 0)], &[cracks(100, 60)]);
        assert!(c[1].is_nan() && !ok);
        // 50 cracks are enough.
        let (_, h, ok) = shares(&[cracks(100, 30)], &[cracks(50, 50)]);
        assert_eq!(h, vec![1.0]);
        assert!(ok);
        // An empty side fails.
        assert!(!shares(&[], &[cracks(100, 60)]).2);
        assert!(!shares(&[cracks(100, 30)], &[]).2);
    }
}
