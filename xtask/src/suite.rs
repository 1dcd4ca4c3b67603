//! What every check of the suite shares: the [`Suite`] (scenes, their runs and packings, the
//! pass/fail account), [`report`], the rank correlation [`spearman`] and the crack measures
//! used by both the mechanical checks (`checks.rs`) and the heat checks (`thermal.rs`), which
//! import this module and not each other.

use anyhow::{Context, Result};
use hotfrac_core::record::{CrackMode, CrackRow, RunRecord};
use hotfrac_scenario::{PackingSource, Scenario};
use std::collections::BTreeMap;
use std::path::PathBuf;

/// Relative energy-balance error above which a run fails (every run, TARGETS "Always").
pub const ENERGY_TOLERANCE: f64 = 0.05;
/// Relative heat-balance error above which a run with a heat stage fails (TARGETS "Always").
pub const HEAT_TOLERANCE: f64 = 1e-6;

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

/// Whether `err` is a number no larger than `tol` (false for NaN).
pub(crate) fn within(err: f64, tol: f64) -> bool {
    err.partial_cmp(&tol)
        .is_some_and(|o| o != std::cmp::Ordering::Greater)
}

/// The suite's state: mode, paths, the runs and packings made so far, and whether every check
/// passed.
pub(crate) struct Suite {
    /// Reduced specimens (`--quick`).
    pub(crate) quick: bool,
    /// Workspace root (scenarios live in `root/scenarios`).
    pub(crate) root: PathBuf,
    /// Output directory.
    pub(crate) out: PathBuf,
    runs: BTreeMap<String, RunRecord>,
    packings: BTreeMap<String, hotfrac_packing::Packing>,
    /// False once any check or run failed.
    pub(crate) all_ok: bool,
    /// Scenes run at a time by [`Suite::run_many`] (`--jobs`; each scene's step loop shares the
    /// same pool). Results do not depend on it.
    pub(crate) jobs: usize,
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
///
/// A NaN anywhere gives NaN, which fails every trend test (`ρ ≥ x` and `ρ ≤ x` are both false):
/// a run that measured nothing cannot pass as an extreme value.
pub(crate) fn spearman(v: &[f64]) -> f64 {
    let n = v.len();
    if v.iter().any(|x| x.is_nan()) {
        return f64::NAN;
    }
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
    /// A suite with no runs yet.
    pub(crate) fn new(quick: bool, root: PathBuf, out: PathBuf) -> Self {
        Self {
            quick,
            root,
            out,
            runs: BTreeMap::new(),
            packings: BTreeMap::new(),
            all_ok: true,
            jobs: std::thread::available_parallelism().map_or(1, |n| n.get()),
        }
    }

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
        print_stage_shares(key, m);
        // A NaN error fails (`e > tol` would let it through).
        if !within(m.energy_balance_error, ENERGY_TOLERANCE) {
            println!(
                "FAIL balance-{key}: energy balance error {:.3e}, tolerance {ENERGY_TOLERANCE}",
                m.energy_balance_error
            );
            self.all_ok = false;
        }
        // Every furnace run: its heat balance, and every relaxation increment converged.
        if let Some(th) = rec.thermal() {
            let hb = m.heat_balance_error.unwrap_or(f64::NAN);
            let unconverged: u64 = th.stages.iter().map(|s| s.unconverged_increments).sum();
            let increments: u64 = th.stages.iter().map(|s| s.increments).sum();
            println!(
                "scene {key}: heat balance error {hb:.2e}, {unconverged} of {increments} relaxation increments unconverged"
            );
            if !within(hb, HEAT_TOLERANCE) {
                println!(
                    "FAIL heat-balance-{key}: heat balance error {hb:.3e}, tolerance {HEAT_TOLERANCE}"
                );
                self.all_ok = false;
            }
            if unconverged > 0 {
                println!(
                    "FAIL relaxation-{key}: {unconverged} of {increments} furnace increments ended unconverged"
                );
                self.all_ok = false;
            }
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
    /// same as one after the other. The records come back in the order of `items`.
    pub(crate) fn run_many(&mut self, items: Vec<(String, Scenario)>) -> Result<Vec<RunRecord>> {
        let order: Vec<usize> = (0..items.len()).collect();
        self.run_many_in(items, &order)
    }

    /// [`run_many`](Self::run_many), starting the scenes in the order `start` (a permutation
    /// of the items' indices): each of the `jobs` workers takes the next scene of that order
    /// when it is free (a shared queue, not a split of the list in halves), so a caller that
    /// starts the longest scenes first leaves no core idle behind one long scene at the end.
    /// The order changes when each scene runs, never its result.
    pub(crate) fn run_many_in(
        &mut self,
        items: Vec<(String, Scenario)>,
        start: &[usize],
    ) -> Result<Vec<RunRecord>> {
        anyhow::ensure!(
            start.len() == items.len() && {
                let mut seen = vec![false; items.len()];
                start
                    .iter()
                    .all(|&i| i < seen.len() && !std::mem::replace(&mut seen[i], true))
            },
            "run_many_in: the start order is not a permutation of the {} scenes",
            items.len()
        );
        let mut todo = Vec::new();
        for &i in start {
            let (k, s) = &items[i];
            if !self.runs.contains_key(k) && !todo.iter().any(|(t, _, _)| t == k) {
                todo.push((k.clone(), s.clone(), self.packing(s)?));
            }
        }
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(self.jobs.max(1))
            .build()
            .context("the suite's thread pool")?;
        let next = std::sync::atomic::AtomicUsize::new(0);
        let done: Vec<std::sync::Mutex<Option<Result<RunRecord>>>> =
            todo.iter().map(|_| std::sync::Mutex::new(None)).collect();
        pool.scope(|sc| {
            for _ in 0..self.jobs.max(1) {
                sc.spawn(|_| loop {
                    let i = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                    let Some((k, s, p)) = todo.get(i) else { break };
                    let r = hotfrac_coupler::run_lab(s, p, &mut hotfrac_coupler::Silent)
                        .with_context(|| format!("scene {k}"));
                    *done[i].lock().unwrap_or_else(|e| e.into_inner()) = Some(r);
                });
            }
        });
        for ((k, _, _), r) in todo.iter().zip(done) {
            let r = r
                .into_inner()
                .unwrap_or_else(|e| e.into_inner())
                .with_context(|| format!("scene {k}: not run"))?;
            self.finish(k, r?)?;
        }
        Ok(items.iter().map(|(k, _)| self.runs[k].clone()).collect())
    }

    /// The nine biaxial scenes (their files set density scaling 10: quasi-static lab tests,
    /// MODEL §2; dt grows √10 ×, the loading stays 0.05 m/s).
    pub(crate) fn biaxial(&mut self) -> Result<Vec<RunRecord>> {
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

/// Cells of a `nx` × `ny` grid over the specimen box `bx` ([x0, y0, x1, y1], m) that hold the
/// midpoint of at least one of `cracks`.
pub(crate) fn grid_cells_hit<'a>(
    cracks: impl IntoIterator<Item = &'a CrackRow>,
    bx: [f64; 4],
    nx: usize,
    ny: usize,
) -> usize {
    let mut hit = vec![false; nx * ny];
    let (w, h) = (bx[2] - bx[0], bx[3] - bx[1]);
    for c in cracks {
        let fx = ((c.x - bx[0]) / w * nx as f64).floor();
        let fy = ((c.y - bx[1]) / h * ny as f64).floor();
        if fx.is_finite() && fy.is_finite() {
            let ix = (fx.max(0.0) as usize).min(nx - 1);
            let iy = (fy.max(0.0) as usize).min(ny - 1);
            hit[iy * nx + ix] = true;
        }
    }
    hit.iter().filter(|&&b| b).count()
}

/// Fewest cracks a share may be computed over (TARGETS fig7: "shares over ≥ 50 cracks").
pub(crate) const MIN_CRACKS_FOR_SHARE: usize = 50;

/// The share of `cracks` for which `p` holds, or NaN over fewer than [`MIN_CRACKS_FOR_SHARE`].
pub(crate) fn share<'a>(
    cracks: impl IntoIterator<Item = &'a CrackRow>,
    p: impl Fn(&CrackRow) -> bool,
) -> (f64, usize) {
    let (mut n, mut k) = (0usize, 0usize);
    for c in cracks {
        n += 1;
        k += p(c) as usize;
    }
    let v = if n >= MIN_CRACKS_FOR_SHARE {
        k as f64 / n as f64
    } else {
        f64::NAN
    };
    (v, n)
}

/// The `scene KEY: time per stage:` line of a finished run (each stage's share of the summed
/// stage time), printed by the suite and by the hf checks for a run read back from disk.
pub fn print_stage_shares(key: &str, m: &hotfrac_core::record::Summary) {
    let total: f64 = m.stages.iter().map(|s| s.seconds).sum();
    if total > 0.0 {
        let shares: Vec<String> = m
            .stages
            .iter()
            .filter(|s| s.runs > 0)
            .map(|s| format!("{} {:.1} %", s.stage, 100.0 * s.seconds / total))
            .collect();
        println!("scene {key}: time per stage: {}", shares.join(", "));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Two small injection scenes run by `run_many` with one job and with two give the same
    /// records (everything but the wall-clock times).
    #[test]
    fn run_many_gives_the_same_results_at_any_job_count() {
        let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..");
        let out = std::env::temp_dir().join(format!("hotfrac-jobs-{}", std::process::id()));
        let mut items = Vec::new();
        for (k, sigma) in [(0, 2.0), (1, 4.0)] {
            let mut s =
                hotfrac_io::scenario::load_scenario(&root.join("scenarios/injection.ron")).unwrap();
            s.specimen.width_m = 0.015;
            s.specimen.height_m = 0.015;
            if let hotfrac_scenario::LabTest::Injection(i) = &mut s.test {
                i.borehole_radius_m = 2e-3;
                i.max_time_s = 5e-5;
                i.stable_window_s = 2e-5;
                i.sigma_x_mpa = sigma;
                i.sigma_y_mpa = sigma;
                i.consolidation_steps = 2000;
            }
            items.push((format!("jobs_{k}"), s));
        }
        let mut runs = Vec::new();
        // One job in the items' order, two jobs starting the second scene first
        // (`run_many_in`): the same records, in the items' order.
        for jobs in [1, 2] {
            let mut suite = Suite::new(true, root.clone(), out.join(format!("j{jobs}")));
            suite.jobs = jobs;
            let start = if jobs == 1 { [0, 1] } else { [1, 0] };
            let mut r = suite.run_many_in(items.clone(), &start).unwrap();
            for rec in &mut r {
                rec.summary.wall_seconds = 0.0;
                rec.summary.particle_steps_per_second = 0.0;
                rec.summary.threads = 0;
                for st in &mut rec.summary.stages {
                    st.seconds = 0.0;
                }
            }
            runs.push(r);
        }
        assert!(runs[0][0].summary.steps > 0);
        assert_ne!(
            runs[0][0].series, runs[0][1].series,
            "the two scenes differ"
        );
        assert_eq!(runs[0], runs[1]);
        // A start order that is not a permutation is refused before anything runs.
        let mut suite = Suite::new(true, root.clone(), out.join("bad"));
        for bad in [&[0, 0][..], &[0][..], &[0, 2][..]] {
            let e = suite.run_many_in(items.clone(), bad).unwrap_err();
            assert!(e.to_string().contains("not a permutation"), "{e}");
        }
        let _ = std::fs::remove_dir_all(&out);
    }
}
