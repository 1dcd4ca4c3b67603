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
/// Records read back under `HOTFRAC_HF_RUNS` (read once per suite).
static RECORDED: std::sync::Mutex<std::collections::BTreeMap<String, RunRecord>> =
    std::sync::Mutex::new(std::collections::BTreeMap::new());
use hotfrac_core::record::{CellFrame, CrackCause, RunRecord};
use hotfrac_io::{BoreholeMark, Curve, InjectionPanel, LinePlot, PressureRow};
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
    /// Cracks of the hydraulic fracture at the end ([`fracture`]).
    pub frac_cracks: usize,
    /// Mean width of the hydraulic fracture's cracks at the end (the stabilised moment), m.
    pub frac_width: f64,
    /// Domains along the hydraulic fracture at the end (both particles of one of its cracks
    /// on the domain's cycle), and of these the ones not saturated.
    pub frac_domains: usize,
    /// Of [`Self::frac_domains`], those with V_f / V_cap < 1.
    pub frac_unsaturated: usize,
    /// Main direction of the hydraulic fracture's cracks, degrees from horizontal.
    pub frac_direction: f64,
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
    let direction = main_direction(&dirs);
    let fr = fracture(r);
    let frac_dirs: Vec<f64> = fr
        .cracks
        .iter()
        .filter_map(|&k| crack_angle(r, k))
        .collect();
    let frac_width = if fr.cracks.is_empty() {
        0.0
    } else {
        fr.cracks.iter().map(|&k| r.cracks[k].width_m).sum::<f64>() / fr.cracks.len() as f64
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
        frac_cracks: fr.cracks.len(),
        frac_width,
        frac_domains: fr.domains,
        frac_unsaturated: fr.unsaturated,
        frac_direction: main_direction(&frac_dirs),
        direction,
        dirs,
        stop: r.summary.stop_reason.clone(),
    }
}

/// The main direction of cracks at angles `dirs` (radians): the doubled-angle mean, degrees
/// from horizontal in (−90, 90]; NaN without cracks.
fn main_direction(dirs: &[f64]) -> f64 {
    let (s2, c2) = dirs.iter().fold((0.0, 0.0), |(s, c), a| {
        (s + (2.0 * a).sin(), c + (2.0 * a).cos())
    });
    if dirs.is_empty() {
        f64::NAN
    } else {
        0.5 * s2.atan2(c2).to_degrees()
    }
}

/// The direction of crack `k` of `r` in the last frame (across its bond: perpendicular to the
/// centre line), radians.
fn crack_angle(r: &RunRecord, k: usize) -> Option<f64> {
    let f = r.frames.last()?;
    let c = &r.cracks[k];
    let (i, j) = (c.i as usize, c.j as usize);
    (i < f.x.len() && j < f.x.len())
        .then(|| (f.y[j] - f.y[i]).atan2(f.x[j] - f.x[i]) + std::f64::consts::FRAC_PI_2)
}

/// The hydraulic fracture of a run at its end (the stabilised moment of the stop rule).
#[derive(Debug, Default)]
pub(crate) struct Fracture {
    /// Indices into `cracks` of its cracks.
    pub cracks: Vec<usize>,
    /// Domains along it.
    pub domains: usize,
    /// Of these, the ones not saturated (V_f / V_cap < 1).
    pub unsaturated: usize,
}

/// Width of the boundary band, in mean particle diameters, whose cracks are not part of the
/// hydraulic fracture: the cracks the rim pressure opens along the walls when the jacket lifts
/// (docs/hydraulic-fracturing.md, "History": the pressure that fell to 0).
const WALL_BAND_DIAMETERS: f64 = 2.0;

/// The hydraulic fracture: the injection cracks (not the furnace's) connected to the borehole
/// through a chain of linked cracks (sharing a disc, or midpoints within 1.5 mean diameters),
/// starting from the cracks at the borehole (midpoint within 1.5
/// mean diameters of the hole's edge), not passing through the band of
/// [`WALL_BAND_DIAMETERS`] along the specimen edge. Its domains: the fluid domains (the last
/// cell frame, matched to the particle frame of the same step) whose cycle holds both particles
/// of one of its cracks, the outer face (area above a quarter of the specimen's) left out.
pub(crate) fn fracture(r: &RunRecord) -> Fracture {
    let mut out = Fracture::default();
    let Some(f) = r.frames.last() else {
        return out;
    };
    let n = f.x.len();
    if n == 0 {
        return out;
    }
    let b = r.specimen_box;
    let (cx, cy) = (0.5 * (b[0] + b[2]), 0.5 * (b[1] + b[3]));
    let rb = borehole_radius(f, cx, cy);
    let mean_d = 2.0 * f.radius.iter().sum::<f64>() / n as f64;
    let band = WALL_BAND_DIAMETERS * mean_d;
    let in_band =
        |x: f64, y: f64| x - b[0] < band || b[2] - x < band || y - b[1] < band || b[3] - y < band;
    // A crack at the borehole: its midpoint within 1.5 mean diameters of the hole's edge (the
    // first bonds to break lie between the lining discs and the next ring, 4–5 mm from the
    // centre of a 3 mm hole).
    let at_hole = |k: usize| {
        let c = &r.cracks[k];
        let (i, j) = (c.i as usize, c.j as usize);
        (0.5 * (f.x[i] + f.x[j]) - cx).hypot(0.5 * (f.y[i] + f.y[j]) - cy) < rb + 1.5 * mean_d
    };
    // The injection cracks inside the band-free interior, by particle.
    let cand: Vec<usize> = (0..r.cracks.len())
        .filter(|&k| {
            let c = &r.cracks[k];
            let (i, j) = (c.i as usize, c.j as usize);
            c.cause != CrackCause::Thermal
                && i < n
                && j < n
                && !in_band(0.5 * (f.x[i] + f.x[j]), 0.5 * (f.y[i] + f.y[j]))
        })
        .collect();
    let mid = |k: usize| {
        let c = &r.cracks[k];
        let (i, j) = (c.i as usize, c.j as usize);
        (0.5 * (f.x[i] + f.x[j]), 0.5 * (f.y[i] + f.y[j]))
    };
    // Two cracks are linked when they share a disc or their midpoints lie within 1.5 mean
    // diameters (a crack path crossing a pore of more than three discs breaks bonds that share
    // none).
    let linked = |k: usize, m: usize| {
        let (a, b) = (&r.cracks[k], &r.cracks[m]);
        let ((xa, ya), (xb, yb)) = (mid(k), mid(m));
        a.i == b.i
            || a.i == b.j
            || a.j == b.i
            || a.j == b.j
            || (xa - xb).hypot(ya - yb) < 1.5 * mean_d
    };
    let mut seen = std::collections::BTreeSet::new();
    let mut stack: Vec<usize> = cand.iter().copied().filter(|&k| at_hole(k)).collect();
    while let Some(k) = stack.pop() {
        if !seen.insert(k) {
            continue;
        }
        for &m in &cand {
            if !seen.contains(&m) && linked(k, m) {
                stack.push(m);
            }
        }
    }
    out.cracks = seen.into_iter().collect();
    // Its domains.
    let Some(cells) = r.physics("fluid").and_then(|p| p.cells.last()) else {
        return out;
    };
    let Some(pf) = r.frames.iter().rev().find(|g| g.step == cells.step) else {
        return out;
    };
    let index: std::collections::HashMap<(u64, u64), u32> = (0..pf.x.len())
        .map(|i| ((pf.x[i].to_bits(), pf.y[i].to_bits()), i as u32))
        .collect();
    let sat = cells
        .fields
        .iter()
        .find(|(n, _)| n == "saturation")
        .map(|(_, v)| v.as_slice())
        .unwrap_or(&[]);
    let box_area = (b[2] - b[0]) * (b[3] - b[1]);
    for d in 0..cells.len() {
        let (a, e) = (cells.offsets[d] as usize, cells.offsets[d + 1] as usize);
        let (xs, ys) = (&cells.x[a..e], &cells.y[a..e]);
        let area = 0.5
            * (0..xs.len())
                .map(|v| {
                    let w = (v + 1) % xs.len();
                    xs[v] * ys[w] - xs[w] * ys[v]
                })
                .sum::<f64>()
                .abs();
        if area > 0.25 * box_area {
            continue;
        }
        let verts: std::collections::BTreeSet<u32> = xs
            .iter()
            .zip(ys)
            .filter_map(|(x, y)| index.get(&(x.to_bits(), y.to_bits())).copied())
            .collect();
        if out
            .cracks
            .iter()
            .any(|&k| verts.contains(&r.cracks[k].i) && verts.contains(&r.cracks[k].j))
        {
            out.domains += 1;
            if sat.get(d).is_some_and(|&s| s < 1.0) {
                out.unsaturated += 1;
            }
        }
    }
    out
}

/// The borehole radius: the distance from the centre to the nearest particle centre (the cut
/// keeps the discs whose centres lie at or beyond it).
fn borehole_radius(f: &hotfrac_core::record::ParticleFrame, cx: f64, cy: f64) -> f64 {
    (0..f.x.len())
        .map(|i| (f.x[i] - cx).hypot(f.y[i] - cy))
        .fold(f64::INFINITY, f64::min)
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
    // `HOTFRAC_HF_RUNS=DIR`: read the records of an earlier run instead of running the scenes
    // again (to re-evaluate the checks and redraw the figures of a full run): the suite's
    // `DIR/runs/<key>/run.mcap` (written by `Suite::finish`) or the point directories of
    // `hotfrac sweep scenarios/sweeps/hydraulic_fracturing.ron --out DIR` (`DIR/<NNN>_…/run.mcap`,
    // NNN the point's index). The MCAP round-trips the record exactly. A point without a
    // finished record is left out with a FAIL line.
    let (points, recs) = match std::env::var_os("HOTFRAC_HF_RUNS") {
        Some(dir) => {
            let dir = std::path::PathBuf::from(dir);
            let mut cache = RECORDED.lock().unwrap_or_else(|e| e.into_inner());
            let (mut kept, mut recs) = (Vec::new(), Vec::new());
            for ((k, _), p) in items.iter().zip(points) {
                if let Some(r) = cache.get(k) {
                    kept.push(p);
                    recs.push(r.clone());
                    continue;
                }
                let Some(f) = recorded_file(&dir, k, p.index) else {
                    if !TABLE_PRINTED.load(Ordering::Relaxed) {
                        println!(
                            "FAIL hf-missing-{k}: no finished record under {}",
                            dir.display()
                        );
                    }
                    suite.all_ok = false;
                    continue;
                };
                let r = hotfrac_io::read_run_mcap(&f)
                    .map_err(|e| anyhow::anyhow!("{}: {e}", f.display()))?;
                suite.all_ok &= recorded_lines(k, &r, &f);
                cache.insert(k.clone(), r.clone());
                kept.push(p);
                recs.push(r);
            }
            (kept, recs)
        }
        None => {
            // The slowest scenes first (`Suite::run_many_in`): the low rate before the high
            // one (breakdown 0.65–5.5 ms against 0.09–0.71 ms of injection), then the viscous
            // fluid, then the hotter rock (the furnace treatment). In the quick set on a quiet
            // 2-core machine the Q 0.001 runs took 27–92 s and the Q 0.01 ones 9–50 s;
            // started in the sweep's order, one core idled behind the last long run.
            let mut start: Vec<usize> = (0..points.len()).collect();
            start.sort_by(|&a, &b| {
                let (pa, pb) = (&points[a], &points[b]);
                pa.q.total_cmp(&pb.q)
                    .then(pb.mu.total_cmp(&pa.mu))
                    .then(pb.t.total_cmp(&pa.t))
                    .then(a.cmp(&b))
            });
            (points, suite.run_many_in(items, &start)?)
        }
    };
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

/// The finished record of point `index` (suite key `key`) under `dir`: the suite's layout or a
/// `hotfrac sweep` output (a point is finished once its `summary.json` exists).
fn recorded_file(dir: &std::path::Path, key: &str, index: usize) -> Option<std::path::PathBuf> {
    let suite = dir.join("runs").join(key).join("run.mcap");
    if suite.exists() {
        return Some(suite);
    }
    let prefix = format!("{index:03}_");
    std::fs::read_dir(dir)
        .ok()?
        .filter_map(|e| e.ok())
        .map(|e| e.path())
        .find(|p| {
            p.file_name()
                .and_then(|n| n.to_str())
                .is_some_and(|n| n.starts_with(&prefix))
                && p.join("summary.json").exists()
        })
        .map(|p| p.join("run.mcap"))
}

/// The lines the suite prints for a finished scene (`Suite::finish`), for a record read back
/// from `file` (its numbers are the recorded run's).
/// Returns whether its balances hold.
fn recorded_lines(key: &str, r: &RunRecord, file: &std::path::Path) -> bool {
    let m = &r.summary;
    println!(
        "scene {key}: read from {}: {} particles, {} steps, {:.1} s, {:.3e} particle-steps/s, energy balance error {:.2e} ({})",
        file.display(),
        m.particles,
        m.steps,
        m.wall_seconds,
        m.particle_steps_per_second,
        m.energy_balance_error,
        m.stop_reason
    );
    crate::suite::print_stage_shares(key, m);
    let mut ok = true;
    if !crate::suite::within(m.energy_balance_error, crate::suite::ENERGY_TOLERANCE) {
        println!(
            "FAIL balance-{key}: energy balance error {:.3e}, tolerance {}",
            m.energy_balance_error,
            crate::suite::ENERGY_TOLERANCE
        );
        ok = false;
    }
    if r.thermal().is_some() {
        let hb = m.heat_balance_error.unwrap_or(f64::NAN);
        println!("scene {key}: heat balance error {hb:.2e}");
        if !crate::suite::within(hb, crate::suite::HEAT_TOLERANCE) {
            println!(
                "FAIL heat-balance-{key}: heat balance error {hb:.3e}, tolerance {}",
                crate::suite::HEAT_TOLERANCE
            );
            ok = false;
        }
    }
    ok
}

/// The table of every run: breakdown pressure, end pressure, cracks, widths.
fn table(runs: &[(Measured, RunRecord)]) {
    println!(
        "  hf table: σx σy (MPa) | T (°C) | Q (m³/s) | μ (mPa·s) | P_b (MPa) | t_b (ms) | P_end (MPa) | cracks (hydraulic) | thermal | mean width (µm) | fracture cracks, mean width (µm) | fracture domains unsaturated / all | partly filled / saturated domains | direction (°), of the fracture | stop"
    );
    for (m, _) in runs {
        let p = &m.p;
        println!(
            "  hf table: {} {} | {} | {} | {} | {:.2} | {:.3} | {:.2} | {} ({}) | {} | {:.2} | {}, {:.2} | {} / {} | {} / {} | {:.0}, {:.0} | {}",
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
            m.frac_cracks,
            m.frac_width * 1e6,
            m.frac_unsaturated,
            m.frac_domains,
            m.partial,
            m.saturated,
            m.direction,
            m.frac_direction,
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

/// The borehole of the last frame of `r` for its map: at the specimen's centre, out to the
/// nearest particle centre and one mean particle radius on (into the gaps of the lining: the
/// domains drawn over the disc cover what lies beyond the hole's face, and a hole opened to the
/// rim shares its pressure with the gaps), at the recorded borehole pressure nearest the time of
/// `cells`.
fn borehole_mark(r: &RunRecord, cells: &CellFrame) -> Option<BoreholeMark> {
    let f = r.frames.last()?;
    let b = r.specimen_box;
    let (cx, cy) = (0.5 * (b[0] + b[2]), 0.5 * (b[1] + b[3]));
    let mean_r = f.radius.iter().sum::<f64>() / f.radius.len().max(1) as f64;
    let radius_m = borehole_radius(f, cx, cy) + mean_r;
    let t = r.series.column("time_s")?;
    let p = r.series.column("borehole_pressure_mpa")?;
    let k = (0..t.len().min(p.len())).min_by(|&a, &b| {
        (t[a] - cells.time_s)
            .abs()
            .total_cmp(&(t[b] - cells.time_s).abs())
    })?;
    (radius_m.is_finite() && p[k].is_finite()).then_some(BoreholeMark {
        centre_m: (cx, cy),
        radius_m,
        pressure_mpa: p[k],
    })
}

/// The label and pressure colour range (MPa) of each row of a grid of `cols` panels per row,
/// the panels being `(point, highest pressure)` in drawing order: `row_label` of the row's first
/// point, and 0 to the row's highest pressure (at least 1 kPa, so that the range is no point).
fn row_ranges(
    panels: &[(Point, f64)],
    cols: usize,
    row_label: fn(&Point) -> String,
) -> Vec<(String, (f64, f64))> {
    panels
        .chunks(cols.max(1))
        .map(|c| {
            let hi = c.iter().map(|d| d.1).fold(1e-3, f64::max);
            (row_label(&c[0].0), (0.0, hi))
        })
        .collect()
}

/// A grid of maps of `runs` (`cols` per row) to `results/<name>.png`, each row with its own
/// pressure colour range (0 to the row's highest domain or borehole pressure) and bar, titled
/// with `row_label` of the row's first run (what the row's runs share, e.g. "σ 5 MPa").
fn grid(
    suite: &Suite,
    name: &str,
    title: &str,
    runs: &[&(Measured, RunRecord)],
    cols: usize,
    row_label: fn(&Point) -> String,
) {
    let temps: Vec<Option<Vec<f64>>> = runs.iter().map(|(_, r)| temperatures(r)).collect();
    let labels: Vec<String> = runs.iter().map(|(m, _)| m.p.label()).collect();
    let mut panels = Vec::new();
    // Per drawn panel: its point and highest pressure (MPa).
    let mut drawn: Vec<(Point, f64)> = Vec::new();
    let (mut wmax, mut tmax) = (0.0f64, 25.0f64);
    for (k, (m, r)) in runs.iter().enumerate() {
        let (Some(frame), Some(cells)) = (
            r.frames.last(),
            r.physics("fluid").and_then(|f| f.cells.last()),
        ) else {
            continue;
        };
        let borehole = borehole_mark(r, cells);
        let mut pmax = borehole.map_or(0.0, |b| b.pressure_mpa.max(0.0));
        if let Some((_, p)) = cells.fields.iter().find(|(n, _)| n == "pressure_mpa") {
            pmax = p
                .iter()
                .copied()
                .filter(|v| v.is_finite())
                .fold(pmax, f64::max);
        }
        drawn.push((m.p, pmax));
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
            borehole,
        });
    }
    if panels.is_empty() {
        return;
    }
    let cols = cols.clamp(1, panels.len());
    let ranges = row_ranges(&drawn, cols, row_label);
    let rows: Vec<PressureRow> = ranges
        .iter()
        .map(|(label, range_mpa)| PressureRow {
            label,
            range_mpa: *range_mpa,
        })
        .collect();
    let path = suite.out.join(format!("{name}.png"));
    if let Err(e) = hotfrac_io::injection_grid_png(
        &path,
        title,
        &panels,
        cols,
        (25.0, tmax.max(26.0)),
        &rows,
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
/// `mu`, cracks fewer and narrower at 30 MPa; more cracks at 600 °C than at 25 °C.
///
/// The count is of every crack made during the injection (not the furnace's): the paper's
/// "hydraulic cracks" are the cracks its maps show after injection ("hydraulic cracks and
/// crack width decrease with increasing confining pressure"); it has no rule that tells a
/// crack broken by the pressure beside it from one broken ahead of the fluid by the loaded
/// borehole, which our cause count does (printed beside it). The width is the mean over the
/// hydraulic fracture's cracks at the stabilised moment ([`fracture`]), the Fig. 14 measure.
fn map_pairs(all: &[(Measured, RunRecord)], q: f64, mu: f64) -> (Vec<Pair>, Vec<Pair>) {
    let g = find(all, |p| p.isotropic() && p.q == q && p.mu == mu);
    let low: Vec<_> = g.iter().copied().filter(|(m, _)| m.p.sx == 5.0).collect();
    let to30 = |a: &Point, b: &Point| {
        same_but(a, b, true, false, false, false) && b.isotropic() && b.sx == 30.0
    };
    let mut confinement = pairs(
        &low,
        all,
        to30,
        |m| m.cracks as f64,
        "injection cracks (5 against 30 MPa)",
        count,
    );
    confinement.extend(pairs(
        &low,
        all,
        to30,
        |m| m.frac_width,
        "fracture mean width (5 against 30 MPa)",
        um,
    ));
    for (a, _) in &low {
        if let Some((b, _)) = all.iter().find(|(b, _)| to30(&a.p, &b.p)) {
            println!(
                "  info: cracks by cause, 5 → 30 MPa, {}: hydraulic {} → {}, all injection {} → {}, of the fracture {} → {}; mean width of all injection cracks {} → {}",
                a.p.label(),
                a.hydraulic,
                b.hydraulic,
                a.cracks,
                b.cracks,
                a.frac_cracks,
                b.frac_cracks,
                um(a.width),
                um(b.width)
            );
        }
    }
    let hot: Vec<_> = g.iter().copied().filter(|(m, _)| m.p.t == 600.0).collect();
    let temperature = pairs(
        &hot,
        all,
        |a, b| same_but(a, b, false, true, false, false) && b.t == 25.0,
        |m| m.cracks as f64,
        "injection cracks (600 against 25 °C)",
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
        |p| format!("σ {} MPa", p.sx),
    );
    let (conf, temp) = map_pairs(&all, q, mu);
    let (hc, nc, tc) = tally(id, &conf);
    let (ht, nt, tt) = tally(id, &temp);
    let had_extra = !extra.is_empty() || id != "fig8";
    let (he, ne, te) = tally(id, &extra);
    let q = suite.quick;
    // fig8 has no extra criterion (an empty list is not a missing pair there).
    let extra_ok = !had_extra || all_hold(q, he, ne);
    let ok = nc > 0 && all_hold(q, hc, nc) && all_hold(q, ht, nt) && extra_ok;
    report(
        suite,
        id,
        ok,
        &format!(
            "{} runs; more injection cracks and a wider fracture at 5 than 30 MPa: {tc}; more cracks at 600 than 25 °C: {tt}{}",
            g.len(),
            if extra.is_empty() { String::new() } else { format!("; {te}") }
        ),
        "hydraulic cracks fewer and narrower at 30 MPa; more cracks at 600 °C than at 25 °C (each pair of runs; every claim rests on one pair of runs, one run per condition)",
    );
    Ok(())
}

/// `fig8`: Q 0.001 m³/s, μ 0.1 mPa·s.
pub(crate) fn fig8(suite: &mut Suite) -> Result<()> {
    map_check(suite, "fig8", "Fig. 8", 0.001, 1e-4, Vec::new())
}

/// Viscous fluid leaves the fracture unsaturated (paper: "some of the domains connected to the
/// central borehole are not saturated", Fig. 9; "many branches of hydraulic cracks are not
/// saturated", Fig. 12): a larger share of the hydraulic fracture's domains not saturated at
/// the end with 100 than with 0.1 mPa·s (same σ, T, Q). (A count of all partly filled domains
/// does not tell: seepage partly fills 150–200 rock domains in every run.)
fn unsaturated(all: &[(Measured, RunRecord)], q: f64) -> Vec<Pair> {
    let v = find(all, |p| p.isotropic() && p.q == q && p.mu == 0.1);
    let share = |m: &Measured| {
        if m.frac_domains == 0 {
            f64::NAN
        } else {
            m.frac_unsaturated as f64 / m.frac_domains as f64
        }
    };
    let mut out = Vec::new();
    for (a, _) in &v {
        for (b, _) in all {
            if same_but(&a.p, &b.p, false, false, false, true) && b.p.mu == 1e-4 {
                let (sa, sb) = (share(a), share(b));
                out.push(Pair {
                    text: format!(
                        "unsaturated share of the fracture's domains {}/{} = {:.2} > {}/{} = {:.2} ({} against {})",
                        a.frac_unsaturated,
                        a.frac_domains,
                        sa,
                        b.frac_unsaturated,
                        b.frac_domains,
                        sb,
                        a.p.label(),
                        b.p.label()
                    ),
                    ok: sa > sb,
                });
            }
        }
    }
    out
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
        |m| m.frac_width,
        "fracture mean width (Q 0.01 against 0.001)",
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
    let (hc, nc, mut tc) = tally(id, &close);
    if nc == 0 && suite.quick {
        tc = "no 400 °C run in the quick set (checked in the full suite, tolerance 15 %)".into();
    }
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
            .map(|(n, _)| (n.p.sx, n.frac_width * 1e6))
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
            title: "Fig. 14: mean width of the hydraulic fracture's cracks at stabilised pressure"
                .into(),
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
            |m| m.frac_width,
            "fracture mean width (5 against 30 MPa)",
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
            |m| m.frac_width,
            "fracture mean width (Q 0.01 against 0.001)",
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
            |m| m.frac_width,
            "fracture mean width (100 against 0.1 mPa·s)",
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
            |m| m.frac_width,
            "fracture mean width (600 °C against a cooler run)",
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
        |p| format!("μ {} mPa·s", p.mu * 1e3),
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
                "main direction of the hydraulic fracture {:.0}° from horizontal over its {} cracks (all {} injection cracks: {:.0}°) ({})",
                m.frac_direction,
                m.frac_cracks,
                m.dirs.len(),
                m.direction,
                m.p.label()
            ),
            ok: m.frac_direction.abs() <= 30.0,
        });
    }
    let (h, n, t) = tally(id, &ps);
    report(
        suite,
        id,
        n > 0 && h == n,
        &format!("{} runs; hydraulic fracture within 30° of horizontal: {t}", g.len()),
        "main crack direction within 30° of horizontal (the maximum stress) in every run (one run per condition)",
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
        |p| format!("Q {} m³/s", p.q),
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
    // The paper's suppression claim is Fig. 18a, the Basel run of the base fluid (the lowest
    // rate, 0.1 mPa·s) against the 5/10 MPa run; Fig. 18b–d then raise the rate and the
    // viscosity to overcome it ("more and wider cracks can still be generated"), so a viscous
    // or fast Basel run with more cracks than its 5/10 MPa twin contradicts no claim. The
    // pair is the Basel run of 0.1 mPa·s at the lowest rate of the set (Q 0.001 in the full
    // suite; the quick set has Basel at Q 0.01 only).
    let q_base = g
        .iter()
        .filter(|(m, _)| m.p.mu < 1e-3)
        .map(|(m, _)| m.p.q)
        .fold(f64::INFINITY, f64::min);
    let mut sup = Vec::new();
    for (m, _) in g.iter().filter(|(m, _)| m.p.mu < 1e-3 && m.p.q == q_base) {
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
    for (m, _) in &g {
        println!(
            "  info: fig18 direction of the hydraulic fracture {:.0}° from horizontal (SH) over {} cracks, all injection cracks {:.0}° ({})",
            m.frac_direction,
            m.frac_cracks,
            m.direction,
            m.p.label()
        );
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
    more.extend(pairs(
        &fast,
        &all,
        |a, b| same_but(a, b, false, false, true, false) && b.basel(),
        |m| m.frac_width,
        "fracture mean width (Q 0.01 against 0.001)",
        um,
    ));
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
        |m| m.frac_width,
        "fracture mean width (100 against 0.1 mPa·s)",
        um,
    ));
    let (hm, nm, tm) = tally("fig18", &more);
    report(
        suite,
        "fig18",
        ns > 0 && hs == ns && all_hold(suite.quick, hm, nm),
        &format!(
            "{} Basel runs; fewer cracks than at 5/10 MPa (0.1 mPa·s, Q {q_base}: Fig. 18a's pair): {ts}; more and wider with rate and viscosity: {tm}",
            g.len()
        ),
        "cracks suppressed against the 5/10 MPa case (the paper shows one pair: Fig. 18a, the base fluid at the low rate, against the 5/10 MPa run); more and wider with rate and viscosity (Fig. 18b–d: one run per condition, each claim on one or two pairs)",
    );
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use hotfrac_core::record::{CrackMode, CrackRow, ParticleFrame};

    fn crack(i: u32, j: u32, w: f64, cause: CrackCause) -> CrackRow {
        CrackRow {
            time_s: 0.0,
            x: 0.0,
            y: 0.0,
            mode: CrackMode::Tensile,
            i,
            j,
            dn_m: w,
            ds_m: 0.0,
            width_m: w,
            cause,
        }
    }

    fn point(sx: f64, t: f64) -> Point {
        Point {
            index: 0,
            sx,
            sy: sx,
            t,
            q: 0.001,
            mu: 1e-4,
        }
    }

    /// Rows of two panels: each row's range runs from 0 to its own highest pressure, labelled
    /// by its first point; a short last row gets its own range.
    #[test]
    fn each_row_of_a_map_grid_gets_its_own_pressure_range() {
        let panels = [
            (point(5.0, 25.0), 5.0),
            (point(5.0, 600.0), 12.4),
            (point(30.0, 25.0), 39.1),
            (point(30.0, 600.0), 59.3),
            (point(60.0, 25.0), 0.0),
        ];
        let rows = row_ranges(&panels, 2, |p| format!("σ {} MPa", p.sx));
        assert_eq!(
            rows,
            [
                ("σ 5 MPa".to_string(), (0.0, 12.4)),
                ("σ 30 MPa".to_string(), (0.0, 59.3)),
                ("σ 60 MPa".to_string(), (0.0, 1e-3)),
            ]
        );
        assert_eq!(row_ranges(&panels[..2], 2, |_| String::new()).len(), 1);
    }

    /// The borehole's mark: at the box centre, out to the nearest centre plus a mean radius, at
    /// the series' borehole pressure nearest the time of the domain snapshot.
    #[test]
    fn the_borehole_mark_is_the_hole_at_its_pressure_of_the_snapshot() {
        let frame = ParticleFrame {
            x: vec![23.0, 20.0, 10.0],
            y: vec![20.0, 16.0, 10.0],
            radius: vec![0.5, 1.0, 1.5],
            ..Default::default()
        };
        let mut series = hotfrac_core::record::ScalarSeries::new(&[
            ("time_s", "s"),
            ("borehole_pressure_mpa", "MPa"),
        ]);
        for (t, p) in [(0.0, 0.0), (1.0, 30.0), (2.0, 5.0)] {
            series.push(vec![t, p]);
        }
        let r = RunRecord {
            frames: vec![frame],
            series,
            specimen_box: [0.0, 0.0, 40.0, 40.0],
            ..Default::default()
        };
        let cells = |time_s| CellFrame {
            time_s,
            ..Default::default()
        };
        let m = borehole_mark(&r, &cells(1.9)).unwrap();
        assert_eq!(m.centre_m, (20.0, 20.0));
        assert_eq!(m.radius_m, 3.0 + 1.0);
        assert_eq!(m.pressure_mpa, 5.0);
        assert_eq!(borehole_mark(&r, &cells(1.2)).unwrap().pressure_mpa, 30.0);
        let no_series = RunRecord {
            series: Default::default(),
            ..r
        };
        assert!(borehole_mark(&no_series, &cells(1.0)).is_none());
    }

    /// Two rows of discs (radius 0.5) along x from a borehole at the centre of a 40 × 40 box
    /// to its right edge, broken between the rows: a fracture from the borehole to the wall
    /// band. A wall crack in the band, a crack away from the chain and a furnace crack on it
    /// are not the fracture's.
    #[test]
    fn the_fracture_is_the_chain_of_cracks_from_the_borehole_short_of_the_wall_band() {
        let (mut x, mut y) = (Vec::new(), Vec::new());
        for k in 0..17 {
            // row a at y = 20.5, row b at y = 19.5, from x = 23 (3 from the centre) on.
            x.push(23.0 + k as f64);
            y.push(20.5);
            x.push(23.0 + k as f64 + 0.5);
            y.push(19.5);
        }
        // A disc on the far side of the borehole, and one at the left wall.
        x.extend([17.0, 0.5, 1.5]);
        y.extend([20.0, 5.0, 5.0]);
        let n = x.len();
        let frame = ParticleFrame {
            x,
            y,
            radius: vec![0.5; n],
            ..Default::default()
        };
        let mut cracks = Vec::new();
        // The chain: a_k–b_k and b_k–a_{k+1}, widths 2.
        for k in 0..16u32 {
            cracks.push(crack(2 * k, 2 * k + 1, 2.0, CrackCause::Mechanical));
            cracks.push(crack(2 * k + 1, 2 * k + 2, 2.0, CrackCause::Hydraulic));
        }
        let chain = cracks.len();
        // A furnace crack on the chain, a crack at the left wall (in the band), wide.
        cracks.push(crack(0, 1, 50.0, CrackCause::Thermal));
        cracks.push(crack(
            n as u32 - 2,
            n as u32 - 1,
            90.0,
            CrackCause::Hydraulic,
        ));
        let r = RunRecord {
            frames: vec![frame],
            cracks,
            specimen_box: [0.0, 0.0, 40.0, 40.0],
            ..Default::default()
        };
        let f = fracture(&r);
        // Band: 2 diameters = 2 units; the chain's cracks with a midpoint beyond x = 38 are out.
        let inside: Vec<usize> = (0..chain)
            .filter(|&k| {
                let c = &r.cracks[k];
                0.5 * (r.frames[0].x[c.i as usize] + r.frames[0].x[c.j as usize]) <= 38.0
            })
            .collect();
        assert!(inside.len() < chain && !inside.is_empty());
        assert_eq!(f.cracks, inside);
        // Its mean width is the chain's, not pulled up by the wall crack.
        let w: f64 =
            f.cracks.iter().map(|&k| r.cracks[k].width_m).sum::<f64>() / f.cracks.len() as f64;
        assert_eq!(w, 2.0);
        // Without a crack at the borehole (midpoints within 3 + 1.5 of the centre: the chain's
        // first three) there is no fracture.
        let mut cut = r.clone();
        cut.cracks.retain(|c| c.i >= 3);
        assert!(fracture(&cut).cracks.is_empty());
    }
}
