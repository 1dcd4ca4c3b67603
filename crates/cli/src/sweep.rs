//! `hotfrac sweep FILE --out DIR [--jobs N] [--shard K/N] [--collect]`: expand a sweep file
//! (`hotfrac_io::sweep`) into one run directory per point and run the points, or gather their
//! summaries into `DIR/sweep.csv`.
//!
//! Point `i` (0-based, in the sweep's order) runs in `DIR/<i>_<label>/`, with its scenario
//! written there first as `scenario.ron` (paths made absolute, so the file runs on its own
//! with `hotfrac run`). A point whose directory already holds `summary.json` (written last by
//! every run: it marks a complete run) is skipped, so a sweep killed half way, or a Slurm
//! array task that is re-queued, resumes where it stopped.
//!
//! `--shard K/N` runs the points with `i % N == K − 1` (K is 1-based, like
//! `$SLURM_ARRAY_TASK_ID` of `sbatch --array=1-N`); the N shards together run every point once.
//! `--jobs J` runs J points at a time in one rayon pool of J threads, the step loops of the
//! points sharing that pool; every run's results are identical at any thread count, so the
//! table does not depend on J, on N or on how the shards were spread over machines.

use anyhow::{bail, Context, Result};
use hotfrac_io::sweep::{load_sweep, point_scenario, scenario_to_ron, Collected, Sweep};
use rayon::prelude::*;
use std::path::Path;
use std::str::FromStr;
use std::time::Instant;

/// A share of a sweep: the points with index `i % count == index − 1`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Shard {
    /// 1-based shard number K (1 ≤ K ≤ N).
    pub index: usize,
    /// Number of shards N (≥ 1).
    pub count: usize,
}

impl Shard {
    /// The whole sweep (shard 1 of 1).
    pub const ALL: Shard = Shard { index: 1, count: 1 };

    /// Whether the 0-based item `i` belongs to this shard.
    pub fn holds(&self, i: usize) -> bool {
        i % self.count == self.index - 1
    }
}

impl FromStr for Shard {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let bad = || format!("`{s}` is not a shard: write K/N with 1 ≤ K ≤ N, e.g. 2/8");
        let (k, n) = s.split_once('/').ok_or_else(bad)?;
        let index: usize = k.trim().parse().map_err(|_| bad())?;
        let count: usize = n.trim().parse().map_err(|_| bad())?;
        if index == 0 || count == 0 || index > count {
            return Err(bad());
        }
        Ok(Shard { index, count })
    }
}

impl std::fmt::Display for Shard {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

/// What happened to one point of a sweep run.
#[derive(Clone, Debug, PartialEq)]
pub enum PointOutcome {
    /// The point ran and its outputs are complete.
    Ran {
        /// Wall-clock seconds of the point (packing, run and outputs).
        seconds: f64,
    },
    /// Its directory already held a complete run.
    Skipped,
    /// The run failed (the error, with its context).
    Failed(String),
}

/// The points of one `hotfrac sweep` run: `(index, directory name, outcome)` in order.
#[derive(Clone, Debug, PartialEq)]
pub struct SweepRun {
    /// Every point of the shard, in order.
    pub points: Vec<(usize, String, PointOutcome)>,
    /// Number of points of the whole sweep.
    pub total: usize,
}

/// Run the points of `sweep` that belong to `shard` into `out`, `jobs` at a time.
pub fn run_points(sweep: &Sweep, out: &Path, jobs: usize, shard: Shard) -> Result<SweepRun> {
    if jobs == 0 {
        bail!("--jobs must be at least 1");
    }
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    let base_dir = crate::base_dir(&sweep.scenario_path);
    let names = sweep.dir_names();
    let mine: Vec<(usize, &String)> = names
        .iter()
        .enumerate()
        .filter(|(i, _)| shard.holds(*i))
        .collect();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(jobs)
        .build()
        .context("building the thread pool of --jobs")?;
    let points = pool.install(|| {
        mine.par_iter()
            .with_max_len(1)
            .map(|&(i, name)| {
                let dir = out.join(name);
                let outcome = if dir.join("summary.json").exists() {
                    PointOutcome::Skipped
                } else {
                    let t = Instant::now();
                    match run_point(sweep, i, &base_dir, &dir) {
                        Ok(()) => PointOutcome::Ran {
                            seconds: t.elapsed().as_secs_f64(),
                        },
                        Err(e) => PointOutcome::Failed(format!("{e:#}")),
                    }
                };
                match &outcome {
                    PointOutcome::Ran { seconds } => {
                        println!("point {name}: done in {seconds:.1} s")
                    }
                    PointOutcome::Skipped => {
                        println!("point {name}: already complete (summary.json), skipped")
                    }
                    PointOutcome::Failed(e) => eprintln!("point {name}: FAILED: {e}"),
                }
                (i, name.clone(), outcome)
            })
            .collect::<Vec<_>>()
    });
    Ok(SweepRun {
        points,
        total: names.len(),
    })
}

/// Write one point's `scenario.ron` into `dir`, then run it there.
fn run_point(sweep: &Sweep, i: usize, base_dir: &Path, dir: &Path) -> Result<()> {
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    let s = point_scenario(&sweep.points[i].scenario, base_dir, dir);
    let text = scenario_to_ron(&s).context("writing the point's scenario as RON")?;
    hotfrac_io::write_atomic(&dir.join("scenario.ron"), text.as_bytes())?;
    // The point has no summary.json: whatever an earlier, interrupted attempt left is
    // replaced (its scenario.ron is not an output and was just rewritten).
    let options = crate::RunOptions {
        progress: false,
        overwrite: true,
    };
    crate::run_scenario_with(
        &s,
        base_dir,
        dir,
        &options,
        &mut hotfrac_coupler::NoCheckpoints,
    )?;
    Ok(())
}

/// `hotfrac sweep FILE --out DIR [--jobs N] [--shard K/N]`: run the shard's points; fails if
/// any point failed (the others still ran).
pub fn sweep_file(file: &Path, out: &Path, jobs: usize, shard: Shard) -> Result<SweepRun> {
    let sweep = load_sweep(file)?;
    let run = run_points(&sweep, out, jobs, shard)?;
    let failed = run
        .points
        .iter()
        .filter(|p| matches!(p.2, PointOutcome::Failed(_)))
        .count();
    let ran = run
        .points
        .iter()
        .filter(|p| matches!(p.2, PointOutcome::Ran { .. }))
        .count();
    println!(
        "sweep {}: shard {shard} holds {} of {} points: {ran} ran, {} already complete, {failed} failed; runs in {}",
        file.display(),
        run.points.len(),
        run.total,
        run.points.len() - ran - failed,
        out.display()
    );
    if failed > 0 {
        bail!("{failed} point(s) of shard {shard} failed");
    }
    Ok(run)
}

/// `hotfrac sweep FILE --out DIR --collect`: write `DIR/sweep.csv` from every complete point;
/// fails (after writing the table of the complete ones) if any point is missing.
pub fn collect_file(file: &Path, out: &Path) -> Result<Collected> {
    let sweep = load_sweep(file)?;
    let c = hotfrac_io::sweep::collect_sweep(&sweep, out)?;
    println!(
        "sweep {}: {} of {} points complete; table in {}",
        file.display(),
        c.table.rows.len(),
        sweep.points.len(),
        out.join("sweep.csv").display()
    );
    if !c.missing.is_empty() {
        for m in &c.missing {
            println!("  missing: {m}");
        }
        bail!(
            "{} of {} point(s) have no summary.json under {}",
            c.missing.len(),
            sweep.points.len(),
            out.display()
        );
    }
    Ok(c)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shards_parse_and_split_the_points_once() {
        assert_eq!("2/3".parse::<Shard>(), Ok(Shard { index: 2, count: 3 }));
        for bad in ["0/3", "4/3", "3", "a/b", "1/0"] {
            assert!(bad.parse::<Shard>().is_err(), "{bad}");
        }
        for i in 0..10 {
            let owners = (1..=3)
                .filter(|&k| Shard { index: k, count: 3 }.holds(i))
                .count();
            assert_eq!(owners, 1, "point {i}");
        }
        assert!(Shard { index: 1, count: 3 }.holds(3));
        assert!(Shard { index: 2, count: 3 }.holds(4));
    }
}
