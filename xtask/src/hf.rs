//! The hydraulic fracturing checks of `shared/TARGETS.md` (paper §5): `fig8` … `fig18` on the
//! 40 runs of `scenarios/sweeps/hydraulic_fracturing.ron` (`--quick`: the subset of
//! [`in_quick`]). Every check prints the values it compares, pair by pair; a claim the paper
//! rests on one pair of runs is said to be so; docs/hydraulic-fracturing.md discusses the
//! failures.

use crate::suite::{report, Suite};
use anyhow::Result;
use std::sync::atomic::{AtomicBool, Ordering};

/// Whether the run table was printed (once per suite).
static TABLE_PRINTED: AtomicBool = AtomicBool::new(false);
use hotfrac_core::record::{CrackCause, RunRecord};
use hotfrac_io::{Curve, InjectionPanel, LinePlot};
use hotfrac_scenario::{InjectionSource, LabTest, Scenario};

/// What one run of the sweep is.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Point {
    /// Index in the sweep file.
    pub index: usize,
    /// σ_x (horizontal), σ_y (vertical), MPa.
    pub sx: f64,
    /// σ_y, MPa.
    pub sy: f64,
    /// Treatment temperature, °C.
    pub t: f64,
    /// Injection rate, m³/s per metre.
    pub q: f64,
    /// Viscosity, Pa·s.
    pub mu: f64,
}

impl Point {
    fn of(index: usize, s: &Scenario) -> Result<Self> {
        let LabTest::Injection(i) = &s.test else {
            anyhow::bail!("sweep point {index} is not an injection scene");
        };
        let InjectionSource::Rate(q) = i.source else {
            anyhow::bail!("sweep point {index} is not injected at a rate");
        };
        Ok(Self {
            index,
            sx: i.sigma_x_mpa,
            sy: i.sigma_y_mpa,
            t: s.treatment.as_ref().map_or(25.0, |t| t.target_c),
            q,
            mu: s.fluid.map_or(f64::NAN, |f| f.viscosity_pa_s),
        })
    }
    fn isotropic(&self) -> bool {
        self.sx == self.sy
    }
    fn basel(&self) -> bool {
        self.sy >= 50.0
    }
    fn key(&self) -> String {
        format!(
            "hf_{:02}_sx{}_sy{}_{}c_q{}_mu{}",
            self.index, self.sx, self.sy, self.t, self.q, self.mu
        )
    }
    fn label(&self) -> String {
        let s = if self.isotropic() {
            format!("{} MPa", self.sx)
        } else {
            format!("σx {} σy {} MPa", self.sx, self.sy)
        };
        format!(
            "{} °C, {s}, Q {}, μ {} mPa·s",
            self.t,
            self.q,
            self.mu * 1e3
        )
    }
}

/// The quick subset: 25 and 600 °C (and Basel's 157.4 °C); isotropic every rate and
/// viscosity; anisotropic and Basel at the high rate only.
fn in_quick(p: &Point) -> bool {
    let t_ok = p.t == 25.0 || p.t == 600.0 || p.basel();
    t_ok && (p.isotropic() || p.q >= 0.01)
}

/// What the checks read from one run.
#[derive(Clone, Debug)]
pub(crate) struct Measured {
    /// The point.
    pub p: Point,
    /// Breakdown pressure, MPa (NaN: no breakdown).
    pub pb: f64,
    /// Time of the peak borehole pressure since injection started, s.
    pub tb: f64,
    /// Borehole pressure at the end, MPa.
    pub p_end: f64,
    /// Cracks made during injection (not by the furnace).
    pub cracks: usize,
    /// Of these, hydraulic (a pressurised domain beside the bond when it broke).
    pub hydraulic: usize,
    /// Thermal cracks of the furnace.
    pub thermal: usize,
    /// Mean width of the injection cracks at the end, m.
    pub width: f64,
    /// Domains partly filled at the end (0 < V_f/V_cap < 1).
    pub partial: usize,
    /// Domains saturated at the end.
    pub saturated: usize,
    /// Main direction of the injection cracks, degrees from horizontal in (−90, 90].
    pub direction: f64,
    /// Directions of the injection cracks, radians.
    pub dirs: Vec<f64>,
    /// Stop reason.
    pub stop: String,
}

fn measure(p: Point, r: &RunRecord) -> Measured {
    let fluid = r.physics("fluid");
    let (t, bp) = (
        r.series.column("time_s").unwrap_or_default(),
        r.series.column("borehole_pressure_mpa").unwrap_or_default(),
    );
    let tb = bp
        .iter()
        .zip(&t)
        .max_by(|a, b| a.0.total_cmp(b.0))
        .map_or(f64::NAN, |(_, &ti)| ti - t.first().copied().unwrap_or(0.0));
    let injection: Vec<_> = r
        .cracks
        .iter()
        .filter(|c| c.cause != CrackCause::Thermal)
        .collect();
    let width = if injection.is_empty() {
        0.0
    } else {
        injection.iter().map(|c| c.width_m).sum::<f64>() / injection.len() as f64
    };
    let mut dirs = Vec::new();
    if let Some(f) = r.frames.last() {
        for c in &injection {
            let (i, j) = (c.i as usize, c.j as usize);
            if i < f.x.len() && j < f.x.len() {
                // A crack runs across its bond: perpendicular to the centre line.
                let a = (f.y[j] - f.y[i]).atan2(f.x[j] - f.x[i]) + std::f64::consts::FRAC_PI_2;
                dirs.push(a);
            }
        }
    }
    let (s2, c2) = dirs.iter().fold((0.0, 0.0), |(s, c), a| {
        (s + (2.0 * a).sin(), c + (2.0 * a).cos())
    });
    let direction = if dirs.is_empty() {
        f64::NAN
    } else {
        0.5 * s2.atan2(c2).to_degrees()
    };
    let (mut partial, mut saturated) = (0, 0);
    if let Some(cells) = fluid.and_then(|f| f.cells.last()) {
        if let Some((_, sat)) = cells.fields.iter().find(|(n, _)| n == "saturation") {
            partial = sat.iter().filter(|&&s| s > 0.0 && s < 1.0).count();
            saturated = sat.iter().filter(|&&s| s >= 1.0).count();
        }
    }
    Measured {
        p,
        pb: r.summary.breakdown_pressure_mpa.unwrap_or(f64::NAN),
        tb,
        // The stop rule's stabilised pressure (the mean over its window); the last pressure
        // of a run that ended on its time limit.
        p_end: r
            .summary
            .stabilised_pressure_mpa
            .or(bp.last().copied())
            .unwrap_or(f64::NAN),
        cracks: injection.len(),
        hydraulic: r.summary.hydraulic_cracks,
        thermal: r.cracks.len() - injection.len(),
        width,
        partial,
        saturated,
        direction,
        dirs,
        stop: r.summary.stop_reason.clone(),
    }
}

/// The sweep's runs (the quick subset in quick mode), run once and shared by every check.
pub(crate) fn runs(suite: &mut Suite) -> Result<Vec<(Measured, RunRecord)>> {
    let path = suite.root.join("scenarios/sweeps/hydraulic_fracturing.ron");
    let sweep = hotfrac_io::sweep::load_sweep(&path)?;
    let mut items = Vec::new();
    let mut points = Vec::new();
    for sp in &sweep.points {
        let p = Point::of(sp.index, &sp.scenario)?;
        if suite.quick && !in_quick(&p) {
            continue;
        }
        let mut s = sp.scenario.clone();
        s.name = p.key();
        s.specimen.save_packing = None;
        items.push((p.key(), s));
        points.push(p);
    }
    let recs = suite.run_many(items)?;
    let mut out = Vec::new();
    for (p, r) in points.into_iter().zip(recs) {
        let e = r.summary.fluid_balance_error.unwrap_or(f64::NAN);
        let ok = crate::suite::within(e, crate::fluid::FLUID_TOLERANCE);
        println!(
            "scene {}: fluid balance error {e:.2e}{}",
            p.key(),
            if ok { "" } else { " FAIL" }
        );
        suite.all_ok &= ok;
        out.push((measure(p, &r), r));
    }
    if !TABLE_PRINTED.swap(true, Ordering::Relaxed) {
        table(&out);
    }
    Ok(out)
}

/// The table of every run: breakdown pressure, end pressure, cracks, widths.
fn table(runs: &[(Measured, RunRecord)]) {
    println!(
        "  hf table: σx σy (MPa) | T (°C) | Q (m³/s) | μ (mPa·s) | P_b (MPa) | t_b (ms) | P_end (MPa) | cracks (hydraulic) | thermal | mean width (µm) | partly filled / saturated domains | direction (°) | stop"
    );
    for (m, _) in runs {
        let p = &m.p;
        println!(
            "  hf table: {} {} | {} | {} | {} | {:.2} | {:.3} | {:.2} | {} ({}) | {} | {:.2} | {} / {} | {:.0} | {}",
            p.sx,
            p.sy,
            p.t,
            p.q,
            p.mu * 1e3,
            m.pb,
            m.tb * 1e3,
            m.p_end,
            m.cracks,
            m.hydraulic,
            m.thermal,
            m.width * 1e6,
            m.partial,
            m.saturated,
            m.direction,
            m.stop
        );
    }
}

fn find(runs: &[(Measured, RunRecord)], f: impl Fn(&Point) -> bool) -> Vec<&(Measured, RunRecord)> {
    runs.iter().filter(|(m, _)| f(&m.p)).collect()
}

/// One comparison of two runs: its text and whether it holds.
struct Pair {
    text: String,
    ok: bool,
}

/// Compare `value` of run `a` against run `b` (`a` expected larger), for every pair matched by
/// `partner`.
fn pairs(
    runs: &[&(Measured, RunRecord)],
    all: &[(Measured, RunRecord)],
    partner: impl Fn(&Point, &Point) -> bool,
    value: impl Fn(&Measured) -> f64,
    what: &str,
    fmt: impl Fn(f64) -> String,
) -> Vec<Pair> {
    let mut out = Vec::new();
    for (a, _) in runs {
        for (b, _) in all {
            if partner(&a.p, &b.p) {
                let (va, vb) = (value(a), value(b));
                out.push(Pair {
                    text: format!(
                        "{what} {} > {} ({} against {})",
                        fmt(va),
                        fmt(vb),
                        a.p.label(),
                        b.p.label()
                    ),
                    ok: va > vb,
                });
            }
        }
    }
    out
}

/// Whether a criterion over `n` pairs passes with `held` holding: every pair holds, and there
/// is at least one pair, except in quick mode where a criterion whose runs are not in the quick
/// set (no pair) is left out (its text says so).
fn all_hold(quick: bool, held: usize, n: usize) -> bool {
    held == n && (n > 0 || quick)
}

/// Print the pairs and return (held, total, text).
fn tally(name: &str, ps: &[Pair]) -> (usize, usize, String) {
    for p in ps {
        println!(
            "  {name}: {} {}",
            if p.ok { "holds" } else { "fails" },
            p.text
        );
    }
    let held = ps.iter().filter(|p| p.ok).count();
    if ps.is_empty() {
        return (0, 0, "no pair (runs not in this set)".into());
    }
    (held, ps.len(), format!("{held} of {} pairs", ps.len()))
}

fn same_but(a: &Point, b: &Point, sx: bool, t: bool, q: bool, mu: bool) -> bool {
    a.index != b.index
        && (sx || (a.sx == b.sx && a.sy == b.sy))
        && (t || a.t == b.t)
        && (q || a.q == b.q)
        && (mu || a.mu == b.mu)
}

/// Temperature of every particle at the end (the heat record's last frame), if the record has
/// one matching the last particle frame.
fn temperatures(r: &RunRecord) -> Option<Vec<f64>> {
    let n = r.frames.last()?.x.len();
    let th = r.thermal()?;
    let f = th.frames.last()?;
    let (_, t) = f.fields.iter().find(|(n, _)| n == "temperature_c")?;
    (t.len() == n).then(|| t.clone())
}

/// A grid of maps of `runs` (`cols` per row) to `results/<name>.png`.
fn grid(suite: &Suite, name: &str, title: &str, runs: &[&(Measured, RunRecord)], cols: usize) {
    let temps: Vec<Option<Vec<f64>>> = runs.iter().map(|(_, r)| temperatures(r)).collect();
    let labels: Vec<String> = runs.iter().map(|(m, _)| m.p.label()).collect();
    let mut panels = Vec::new();
    let (mut pmax, mut wmax, mut tmax) = (0.0f64, 0.0f64, 25.0f64);
    for (k, (_, r)) in runs.iter().enumerate() {
        let (Some(frame), Some(cells)) = (
            r.frames.last(),
            r.physics("fluid").and_then(|f| f.cells.last()),
        ) else {
            continue;
        };
        if let Some((_, p)) = cells.fields.iter().find(|(n, _)| n == "pressure_mpa") {
            pmax = p
                .iter()
                .copied()
                .filter(|v| v.is_finite())
                .fold(pmax, f64::max);
        }
        for c in &r.cracks {
            wmax = wmax.max(c.width_m);
        }
        if let Some(t) = &temps[k] {
            tmax = t.iter().copied().fold(tmax, f64::max);
        }
        panels.push(InjectionPanel {
            label: &labels[k],
            frame,
            temperature_c: temps[k].as_deref(),
            cells,
            cracks: &r.cracks,
            specimen_box: r.specimen_box,
        });
    }
    if panels.is_empty() {
        return;
    }
    let path = suite.out.join(format!("{name}.png"));
    if let Err(e) = hotfrac_io::injection_grid_png(
        &path,
        title,
        &panels,
        cols,
        (25.0, tmax.max(26.0)),
        (0.0, pmax.max(1e-3)),
        wmax.max(1e-9),
    ) {
        println!("  {name}: figure not written: {e}");
    }
}

/// Borehole pressure against time of `runs` to `results/<name>.png`.
fn curves(suite: &Suite, name: &str, title: &str, runs: &[&(Measured, RunRecord)]) {
    let curves = runs
        .iter()
        .map(|(m, r)| {
            let t = r.series.column("time_s").unwrap_or_default();
            let t0 = t.first().copied().unwrap_or(0.0);
            Curve {
                label: m.p.label(),
                x: t.iter().map(|v| (v - t0) * 1e3).collect(),
                y: r.series.column("borehole_pressure_mpa").unwrap_or_default(),
            }
        })
        .collect();
    let _ = hotfrac_io::line_plot_png(
        &suite.out.join(format!("{name}.png")),
        &LinePlot {
            title: title.into(),
            x_label: "injection time (ms)".into(),
            y_label: "borehole pressure (MPa)".into(),
            curves,
            ..Default::default()
        },
    );
}

fn um(v: f64) -> String {
    format!("{:.2} µm", v * 1e6)
}
fn mpa(v: f64) -> String {
    format!("{v:.2} MPa")
}
fn count(v: f64) -> String {
    format!("{v:.0}")
}

/// Shared part of the map checks (Figs 8, 9, 11, 12): in the group of rate `q` and viscosity
/// `mu`, hydraulic cracks fewer and narrower at 30 MPa; more cracks at 600 °C than at 25 °C.
fn map_pairs(all: &[(Measured, RunRecord)], q: f64, mu: f64) -> (Vec<Pair>, Vec<Pair>) {
    let g = find(all, |p| p.isotropic() && p.q == q && p.mu == mu);
    let low: Vec<_> = g.iter().copied().filter(|(m, _)| m.p.sx == 5.0).collect();
    let mut confinement = pairs(
        &low,
        all,
        |a, b| same_but(a, b, true, false, false, false) && b.isotropic() && b.sx == 30.0,
        |m| m.hydraulic as f64,
        "hydraulic cracks",
        count,
    );
    confinement.extend(pairs(
        &low,
        all,
        |a, b| same_but(a, b, true, false, false, false) && b.isotropic() && b.sx == 30.0,
        |m| m.width,
        "mean width",
        um,
    ));
    let hot: Vec<_> = g.iter().copied().filter(|(m, _)| m.p.t == 600.0).collect();
    let temperature = pairs(
        &hot,
        all,
        |a, b| same_but(a, b, false, true, false, false) && b.t == 25.0,
        |m| m.cracks as f64,
        "cracks",
        count,
    );
    (confinement, temperature)
}

fn map_check(
    suite: &mut Suite,
    id: &str,
    fig: &str,
    q: f64,
    mu: f64,
    extra: Vec<Pair>,
) -> Result<()> {
    let all = runs(suite)?;
    let g = find(&all, |p| p.isotropic() && p.q == q && p.mu == mu);
    let mut sorted = g.clone();
    sorted.sort_by(|a, b| {
        (a.0.p.sx, a.0.p.t)
            .partial_cmp(&(b.0.p.sx, b.0.p.t))
            .unwrap()
    });
    grid(
        suite,
        id,
        &format!(
            "{fig}: Q = {q} m³/s, μ = {} mPa·s (rows σ = 5, 30 MPa; columns T)",
            mu * 1e3
        ),
        &sorted,
        sorted.iter().filter(|(m, _)| m.p.sx == 5.0).count().max(1),
    );
    let (conf, temp) = map_pairs(&all, q, mu);
    let (hc, nc, tc) = tally(id, &conf);
    let (ht, nt, tt) = tally(id, &temp);
    let (he, ne, te) = tally(id, &extra);
    let q = suite.quick;
    let ok = nc > 0 && all_hold(q, hc, nc) && all_hold(q, ht, nt) && all_hold(q, he, ne);
    report(
        suite,
        id,
        ok,
        &format!(
            "{} runs; 5 MPa more hydraulic cracks and wider than 30 MPa: {tc}; more cracks at 600 than 25 °C: {tt}{}",
            g.len(),
            if extra.is_empty() { String::new() } else { format!("; {te}") }
        ),
        "hydraulic cracks fewer and narrower at 30 MPa; more cracks at 600 °C than at 25 °C (each pair of runs; every claim rests on one run per condition)",
    );
    Ok(())
}

/// `fig8`: Q 0.001 m³/s, μ 0.1 mPa·s.
pub(crate) fn fig8(suite: &mut Suite) -> Result<()> {
    map_check(suite, "fig8", "Fig. 8", 0.001, 1e-4, Vec::new())
}

/// Viscous fluid leaves the fracture unsaturated: fewer saturated domains at the end than with
/// the thin fluid (same σ, T, Q). (A count of partly filled domains does not tell: seepage
/// partly fills 150–200 rock domains in every run, docs/hydraulic-fracturing.md.)
fn unsaturated(all: &[(Measured, RunRecord)], q: f64) -> Vec<Pair> {
    let v = find(all, |p| p.isotropic() && p.q == q && p.mu == 1e-4);
    pairs(
        &v,
        all,
        |a, b| same_but(a, b, false, false, false, true) && b.mu == 0.1,
        |m| m.saturated as f64,
        "saturated domains (0.1 against 100 mPa·s)",
        count,
    )
}

/// `fig9`: Q 0.001 m³/s, μ 100 mPa·s; also "high viscosity leaves cracks unsaturated".
pub(crate) fn fig9(suite: &mut Suite) -> Result<()> {
    let all = runs(suite)?;
    let mut extra = unsaturated(&all, 0.001);
    let v = find(&all, |p| p.isotropic() && p.q == 0.001 && p.mu == 0.1);
    extra.extend(pairs(
        &v,
        &all,
        |a, b| same_but(a, b, false, false, false, true) && b.mu == 1e-4,
        |m| m.cracks as f64,
        "more branches: cracks (100 against 0.1 mPa·s)",
        count,
    ));
    map_check(suite, "fig9", "Fig. 9", 0.001, 0.1, extra)
}

/// `fig11`: Q 0.01 m³/s, μ 0.1 mPa·s; also more and wider cracks than at Q 0.001.
pub(crate) fn fig11(suite: &mut Suite) -> Result<()> {
    let all = runs(suite)?;
    let fast = find(&all, |p| p.isotropic() && p.q == 0.01 && p.mu == 1e-4);
    let mut extra = pairs(
        &fast,
        &all,
        |a, b| same_but(a, b, false, false, true, false) && b.q == 0.001,
        |m| m.cracks as f64,
        "cracks (Q 0.01 against 0.001)",
        count,
    );
    extra.extend(pairs(
        &fast,
        &all,
        |a, b| same_but(a, b, false, false, true, false) && b.q == 0.001,
        |m| m.width,
        "mean width (Q 0.01 against 0.001)",
        um,
    ));
    map_check(suite, "fig11", "Fig. 11", 0.01, 1e-4, extra)
}

/// `fig12`: Q 0.01 m³/s, μ 100 mPa·s; also unsaturated branches.
pub(crate) fn fig12(suite: &mut Suite) -> Result<()> {
    let all = runs(suite)?;
    let extra = unsaturated(&all, 0.01);
    map_check(suite, "fig12", "Fig. 12", 0.01, 0.1, extra)
}

/// The pressure-curve checks: higher breakdown with viscosity, lower at 600 than 25 °C, 400 °C
/// within 15 % of 25 °C; `earlier` adds the high rate's earlier breakdown.
fn curve_check(
    suite: &mut Suite,
    id: &str,
    fig: &str,
    sel: impl Fn(&Point) -> bool,
    earlier: bool,
) -> Result<()> {
    let all = runs(suite)?;
    let g = find(&all, &sel);
    curves(suite, id, &format!("{fig}: borehole pressure"), &g);
    let visc: Vec<_> = g.iter().copied().filter(|(m, _)| m.p.mu == 0.1).collect();
    let (hv, nv, tv) = tally(
        id,
        &pairs(
            &visc,
            &all,
            |a, b| same_but(a, b, false, false, false, true) && b.mu == 1e-4,
            |m| m.pb,
            "breakdown (100 against 0.1 mPa·s)",
            mpa,
        ),
    );
    let cold: Vec<_> = g.iter().copied().filter(|(m, _)| m.p.t == 25.0).collect();
    let (hh, nh, th) = tally(
        id,
        &pairs(
            &cold,
            &all,
            |a, b| same_but(a, b, false, true, false, false) && b.t == 600.0,
            |m| m.pb,
            "breakdown (25 against 600 °C)",
            mpa,
        ),
    );
    let mut close = Vec::new();
    for (m, _) in g.iter().copied().filter(|(m, _)| m.p.t == 400.0) {
        if let Some((c, _)) = all
            .iter()
            .find(|(c, _)| same_but(&m.p, &c.p, false, true, false, false) && c.p.t == 25.0)
        {
            let d = (m.pb - c.pb).abs() / c.pb;
            close.push(Pair {
                text: format!(
                    "400 °C breakdown {:.2} MPa within 15 % of 25 °C {:.2} MPa ({:.1} %, {})",
                    m.pb,
                    c.pb,
                    100.0 * d,
                    m.p.label()
                ),
                ok: d <= 0.15,
            });
        }
    }
    let (hc, nc, tc) = tally(id, &close);
    let qk = suite.quick;
    let mut ok = nv > 0 && all_hold(qk, hv, nv) && all_hold(qk, hh, nh) && all_hold(qk, hc, nc);
    let mut text = format!(
        "{} runs; higher breakdown with 100 mPa·s: {tv}; lower at 600 than 25 °C: {th}; 400 °C close to 25 °C: {tc}",
        g.len()
    );
    if earlier {
        let fast: Vec<_> = g.iter().copied().filter(|(m, _)| m.p.q == 0.01).collect();
        let (he, ne, te) = tally(
            id,
            &pairs(
                &fast,
                &all,
                |a, b| same_but(a, b, false, false, true, false) && b.q == 0.001,
                |m| -m.tb,
                "−(time to breakdown) (Q 0.01 against 0.001, ms)",
                |v| format!("{:.3}", v * 1e3),
            ),
        );
        ok &= all_hold(qk, he, ne);
        text.push_str(&format!("; earlier breakdown at Q 0.01: {te}"));
    }
    report(
        suite,
        id,
        ok,
        &text,
        "breakdown higher with high viscosity, lower at 600 °C than 25 °C, 400 °C within 15 % of 25 °C (and earlier at the high rate); one run per condition",
    );
    Ok(())
}

/// `fig10`: isotropic, Q 0.001.
pub(crate) fn fig10(suite: &mut Suite) -> Result<()> {
    curve_check(
        suite,
        "fig10",
        "Fig. 10 (Q 0.001 m³/s)",
        |p| p.isotropic() && p.q == 0.001,
        false,
    )
}

/// `fig13`: isotropic, Q 0.01 (and the earlier breakdown against Q 0.001).
pub(crate) fn fig13(suite: &mut Suite) -> Result<()> {
    curve_check(
        suite,
        "fig13",
        "Fig. 13 (Q 0.01 m³/s)",
        |p| p.isotropic() && p.q == 0.01,
        true,
    )
}

/// `fig17`: anisotropic, both rates.
pub(crate) fn fig17(suite: &mut Suite) -> Result<()> {
    curve_check(
        suite,
        "fig17",
        "Fig. 17 (σx 10, σy 5 MPa)",
        |p| !p.isotropic() && !p.basel(),
        true,
    )
}

/// `fig14`: mean width at stabilised pressure against σ per group: falls with σ; rises with
/// rate and viscosity; largest at 600 °C.
pub(crate) fn fig14(suite: &mut Suite) -> Result<()> {
    let all = runs(suite)?;
    let iso = find(&all, |p| p.isotropic());
    let mut curves_v = Vec::new();
    let mut seen: Vec<(f64, f64, f64)> = Vec::new();
    for (m, _) in &iso {
        let g = (m.p.q, m.p.mu, m.p.t);
        if seen.contains(&g) {
            continue;
        }
        seen.push(g);
        let mut pts: Vec<(f64, f64)> = iso
            .iter()
            .filter(|(n, _)| (n.p.q, n.p.mu, n.p.t) == g)
            .map(|(n, _)| (n.p.sx, n.width * 1e6))
            .collect();
        pts.sort_by(|a, b| a.0.total_cmp(&b.0));
        curves_v.push(Curve {
            label: format!("Q {}, μ {} mPa·s, {} °C", g.0, g.1 * 1e3, g.2),
            x: pts.iter().map(|p| p.0).collect(),
            y: pts.iter().map(|p| p.1).collect(),
        });
    }
    let _ = hotfrac_io::line_plot_png(
        &suite.out.join("fig14.png"),
        &LinePlot {
            title: "Fig. 14: mean crack width at stabilised pressure".into(),
            x_label: "confining pressure (MPa)".into(),
            y_label: "mean crack width (µm)".into(),
            curves: curves_v,
            points: true,
            ..Default::default()
        },
    );
    let low: Vec<_> = iso.iter().copied().filter(|(m, _)| m.p.sx == 5.0).collect();
    let (hs, ns, ts) = tally(
        "fig14",
        &pairs(
            &low,
            &all,
            |a, b| same_but(a, b, true, false, false, false) && b.isotropic() && b.sx == 30.0,
            |m| m.width,
            "mean width (5 against 30 MPa)",
            um,
        ),
    );
    let fast: Vec<_> = iso.iter().copied().filter(|(m, _)| m.p.q == 0.01).collect();
    let (hq, nq, tq) = tally(
        "fig14",
        &pairs(
            &fast,
            &all,
            |a, b| same_but(a, b, false, false, true, false) && b.q == 0.001,
            |m| m.width,
            "mean width (Q 0.01 against 0.001)",
            um,
        ),
    );
    let visc: Vec<_> = iso.iter().copied().filter(|(m, _)| m.p.mu == 0.1).collect();
    let (hv, nv, tv) = tally(
        "fig14",
        &pairs(
            &visc,
            &all,
            |a, b| same_but(a, b, false, false, false, true) && b.mu == 1e-4,
            |m| m.width,
            "mean width (100 against 0.1 mPa·s)",
            um,
        ),
    );
    let hot: Vec<_> = iso
        .iter()
        .copied()
        .filter(|(m, _)| m.p.t == 600.0)
        .collect();
    let (ht, nt, tt) = tally(
        "fig14",
        &pairs(
            &hot,
            &all,
            |a, b| same_but(a, b, false, true, false, false) && b.t != 600.0,
            |m| m.width,
            "mean width (600 °C against a cooler run)",
            um,
        ),
    );
    let ok = ns > 0
        && [(hs, ns), (hq, nq), (hv, nv), (ht, nt)]
            .iter()
            .all(|&(h, n)| all_hold(suite.quick, h, n));
    report(
        suite,
        "fig14",
        ok,
        &format!(
            "{} runs; falls with σ: {ts}; rises with rate: {tq}; rises with viscosity: {tv}; largest at 600 °C: {tt}",
            iso.len()
        ),
        "mean width falls with σ in every group, rises with rate and with viscosity, largest at 600 °C (one run per condition)",
    );
    Ok(())
}

/// The direction checks (Figs 15, 16): the main direction of the injection cracks within 30°
/// of horizontal (σ_x, the larger stress) in every run of the group; maps and a rose.
fn direction_check(suite: &mut Suite, id: &str, fig: &str, q: f64) -> Result<()> {
    let all = runs(suite)?;
    let mut g = find(&all, |p| !p.isotropic() && !p.basel() && p.q == q);
    g.sort_by(|a, b| {
        (a.0.p.mu, a.0.p.t)
            .partial_cmp(&(b.0.p.mu, b.0.p.t))
            .unwrap()
    });
    let cols = g.iter().filter(|(m, _)| m.p.mu == 1e-4).count().max(1);
    grid(
        suite,
        id,
        &format!("{fig}: σx 10, σy 5 MPa, Q = {q} m³/s (rows μ 0.1, 100 mPa·s; columns T)"),
        &g,
        cols,
    );
    let roses: Vec<(String, Vec<f64>)> = g
        .iter()
        .map(|(m, _)| (format!("{} °C, μ {}", m.p.t, m.p.mu * 1e3), m.dirs.clone()))
        .collect();
    if !roses.is_empty() {
        let _ = hotfrac_io::crack_rose_png(
            &suite.out.join(format!("{id}_rose.png")),
            &format!("{fig}: crack directions (0° = horizontal, σx 10 MPa)"),
            &roses,
        );
    }
    let mut ps = Vec::new();
    for (m, _) in &g {
        ps.push(Pair {
            text: format!(
                "main direction {:.0}° from horizontal over {} cracks ({})",
                m.direction,
                m.dirs.len(),
                m.p.label()
            ),
            ok: m.direction.abs() <= 30.0,
        });
    }
    let (h, n, t) = tally(id, &ps);
    report(
        suite,
        id,
        n > 0 && h == n,
        &format!("{} runs; within 30° of horizontal: {t}", g.len()),
        "main crack direction within 30° of horizontal (the maximum stress) in every run",
    );
    Ok(())
}

/// `fig15`: anisotropic, Q 0.001.
pub(crate) fn fig15(suite: &mut Suite) -> Result<()> {
    direction_check(suite, "fig15", "Fig. 15", 0.001)
}

/// `fig16`: anisotropic, Q 0.01.
pub(crate) fn fig16(suite: &mut Suite) -> Result<()> {
    direction_check(suite, "fig16", "Fig. 16", 0.01)
}

/// `fig18`: Basel (Sh 70, SH 110 MPa, 157.4 °C): cracks suppressed against the 5/10 MPa case
/// (same Q and μ, 25 °C); more and wider cracks with rate and viscosity.
pub(crate) fn fig18(suite: &mut Suite) -> Result<()> {
    let all = runs(suite)?;
    let mut g = find(&all, |p| p.basel());
    g.sort_by(|a, b| {
        (a.0.p.q, a.0.p.mu)
            .partial_cmp(&(b.0.p.q, b.0.p.mu))
            .unwrap()
    });
    grid(
        suite,
        "fig18",
        "Fig. 18: Basel at 4 km (SH 110 MPa along x, Sh 70 MPa along y, 157.4 °C)",
        &g,
        2,
    );
    let roses: Vec<(String, Vec<f64>)> = g
        .iter()
        .map(|(m, _)| (format!("Q {}, μ {}", m.p.q, m.p.mu * 1e3), m.dirs.clone()))
        .collect();
    if !roses.is_empty() {
        let _ = hotfrac_io::crack_rose_png(
            &suite.out.join("fig18_rose.png"),
            "Fig. 18: crack directions (0° = horizontal, SH)",
            &roses,
        );
    }
    let mut sup = Vec::new();
    for (m, _) in &g {
        if let Some((a, _)) = all.iter().find(|(a, _)| {
            !a.p.isotropic() && !a.p.basel() && a.p.t == 25.0 && a.p.q == m.p.q && a.p.mu == m.p.mu
        }) {
            sup.push(Pair {
                text: format!(
                    "cracks {} (5/10 MPa, 25 °C) > {} (Basel), {}",
                    a.cracks,
                    m.cracks,
                    m.p.label()
                ),
                ok: a.cracks > m.cracks,
            });
        }
    }
    let (hs, ns, ts) = tally("fig18", &sup);
    let fast: Vec<_> = g.iter().copied().filter(|(m, _)| m.p.q == 0.01).collect();
    let mut more = pairs(
        &fast,
        &all,
        |a, b| same_but(a, b, false, false, true, false) && b.basel(),
        |m| m.cracks as f64,
        "cracks (Q 0.01 against 0.001)",
        count,
    );
    let visc: Vec<_> = g.iter().copied().filter(|(m, _)| m.p.mu == 0.1).collect();
    more.extend(pairs(
        &visc,
        &all,
        |a, b| same_but(a, b, false, false, false, true) && b.basel(),
        |m| m.cracks as f64,
        "cracks (100 against 0.1 mPa·s)",
        count,
    ));
    more.extend(pairs(
        &visc,
        &all,
        |a, b| same_but(a, b, false, false, false, true) && b.basel(),
        |m| m.width,
        "mean width (100 against 0.1 mPa·s)",
        um,
    ));
    let (hm, nm, tm) = tally("fig18", &more);
    report(
        suite,
        "fig18",
        ns > 0 && hs == ns && all_hold(suite.quick, hm, nm),
        &format!(
            "{} Basel runs; fewer cracks than at 5/10 MPa: {ts}; more and wider with rate and viscosity: {tm}",
            g.len()
        ),
        "cracks suppressed against the 5/10 MPa case; more and wider with rate and viscosity (one run per condition)",
    );
    Ok(())
}
