//! `cargo xtask reproduce-figures [--quick] [--only ID]`: runs the scenes of `scenarios/`,
//! writes figures under `results/` and prints one `PASS ID` / `FAIL ID` line per check of
//! `shared/TARGETS.md` with the measured and the target values.
//!
//! `--shard K/N` runs only every N-th check of the plan starting at K and writes its lines to
//! `OUT/shard-K-of-N.json`; `--report` merges the shard files of `OUT` into the PASS/FAIL
//! lines (see `shard.rs` and docs/cluster.md).

mod checks;
mod fluid;
mod hf;
mod shard;
mod suite;
mod thermal;

use anyhow::Result;
use clap::{Parser, Subcommand};
use std::path::{Path, PathBuf};
use std::time::Instant;
use suite::Suite;

#[derive(Parser)]
#[command(name = "xtask")]
struct Cli {
    #[command(subcommand)]
    cmd: Cmd,
}

#[derive(Subcommand)]
enum Cmd {
    /// Run the figure-reproduction suite.
    ReproduceFigures {
        /// Reduced specimens (25 × 50 mm, the heat treatments 35 × 70 mm; R_min 0.5 mm) fit for
        /// CI: under 5 minutes on 2 cores.
        #[arg(long)]
        quick: bool,
        /// Run only these checks (table2, fig2, fig3, fig6, table3, fig7, fig4, fig5, fig19, speed-error-ucs, perm, pressurise, bd, speed-error-hf, fig8 … fig18, resolution).
        #[arg(long)]
        only: Vec<String>,
        /// Output directory of figures and runs.
        #[arg(long, default_value = "results")]
        out: std::path::PathBuf,
        /// Run only shard K of N (the checks at plan index i with i % N == K − 1, K 1-based) and
        /// write their lines to <out>/shard-K-of-N.json.
        #[arg(long, value_name = "K/N", conflicts_with = "report")]
        shard: Option<hotfrac_cli::sweep::Shard>,
        /// Merge every <out>/shard-K-of-N.json into the PASS/FAIL lines (runs nothing).
        #[arg(long)]
        report: bool,
        /// Scenes run at a time (default: the available cores). Results do not depend on it.
        #[arg(long)]
        jobs: Option<usize>,
        /// Print a `::check ID` line before each check and `::end` after the last (used by
        /// --shard to split a child's output).
        #[arg(long, hide = true)]
        mark_checks: bool,
    },
}

fn main() -> Result<()> {
    let cli = Cli::parse();
    match cli.cmd {
        Cmd::ReproduceFigures {
            quick,
            only,
            out,
            shard,
            report,
            mark_checks,
            jobs,
        } => {
            let ok = if report {
                report_shards(&out)?
            } else if let Some(sh) = shard {
                std::fs::create_dir_all(&out)?;
                let plan: Vec<String> = plan(quick, &only).iter().map(|s| s.to_string()).collect();
                shard::run_shard(&plan, sh.index, sh.count, quick, &out)?
            } else {
                run_suite(quick, &only, &out, mark_checks, jobs)?
            };
            if !ok {
                std::process::exit(1);
            }
        }
    }
    Ok(())
}

type Check = fn(&mut Suite) -> Result<()>;

/// Every check of the suite, in suite order.
fn all_checks() -> [(&'static str, Check); 26] {
    [
        ("table2", checks::table2),
        ("fig2", checks::fig2),
        ("fig3", thermal::fig3),
        ("fig6", checks::fig6),
        ("table3", checks::table3),
        ("fig7", checks::fig7),
        ("fig4", thermal::fig4),
        ("fig5", thermal::fig5),
        ("fig19", thermal::fig19),
        ("speed-error-ucs", checks::speed_error),
        ("perm", fluid::perm),
        ("pressurise", fluid::pressurise),
        ("bd", fluid::bd),
        ("speed-error-hf", fluid::speed_error_hf),
        ("fig8", hf::fig8),
        ("fig9", hf::fig9),
        ("fig10", hf::fig10),
        ("fig11", hf::fig11),
        ("fig12", hf::fig12),
        ("fig13", hf::fig13),
        ("fig14", hf::fig14),
        ("fig15", hf::fig15),
        ("fig16", hf::fig16),
        ("fig17", hf::fig17),
        ("fig18", hf::fig18),
        ("resolution", checks::resolution),
    ]
}

/// Whether check `id` runs with these flags.
fn selected(id: &str, quick: bool, only: &[String]) -> bool {
    if !only.is_empty() && !only.iter().any(|o| o == id) {
        return false;
    }
    // The resolution study is long: it runs in the full suite or when asked for. The quick
    // set of injection runs holds no anisotropic run at the low rate (fig15).
    !(quick && (id == "fig15" || (id == "resolution" && only.is_empty())))
}

/// The ids the suite runs with these flags, in suite order (what `--shard` splits).
fn plan(quick: bool, only: &[String]) -> Vec<&'static str> {
    all_checks()
        .iter()
        .map(|c| c.0)
        .filter(|id| selected(id, quick, only))
        .collect()
}

/// Merge the shard files of `out` and print their lines; returns whether the suite passed.
fn report_shards(out: &Path) -> Result<bool> {
    let (lines, ok, count, quick) = shard::report(out)?;
    for l in &lines {
        println!("{l}");
    }
    println!(
        "suite {} (merged from {count} shards, {} mode); figures in {}",
        if ok { "passed" } else { "had failures" },
        if quick { "quick" } else { "full" },
        out.display()
    );
    Ok(ok)
}

/// Run the suite; returns whether every check passed. With `mark`, each check's output is
/// preceded by a `::check ID` line and the last one followed by `::end`.
fn run_suite(
    quick: bool,
    only: &[String],
    out: &Path,
    mark: bool,
    jobs: Option<usize>,
) -> Result<bool> {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..");
    std::fs::create_dir_all(out)?;
    let mut suite = Suite::new(quick, root, out.to_path_buf());
    if let Some(j) = jobs {
        suite.jobs = j.max(1);
    }
    let t = Instant::now();
    for (id, f) in all_checks() {
        if !selected(id, quick, only) {
            continue;
        }
        if mark {
            println!("{}{id}", shard::CHECK_MARKER);
        }
        if let Err(e) = f(&mut suite) {
            println!("FAIL {id}: error {e:#}");
            suite.all_ok = false;
        }
    }
    if mark {
        println!("{}", shard::END_MARKER);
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
