//! `cargo xtask reproduce-figures [--quick] [--only ID]`: runs the scenes of `scenarios/`,
//! writes figures under `results/` and prints one `PASS ID` / `FAIL ID` line per check of
//! `shared/TARGETS.md` with the measured and the target values.

mod checks;
mod fluid;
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
        /// Run only these checks (table2, fig2, fig3, fig6, table3, fig7, fig4, fig5, fig19, speed-error-ucs, resolution).
        #[arg(long)]
        only: Vec<String>,
        /// Output directory of figures and runs.
        #[arg(long, default_value = "results")]
        out: std::path::PathBuf,
    },
}

fn main() -> Result<()> {
    let cli = Cli::parse();
    match cli.cmd {
        Cmd::ReproduceFigures { quick, only, out } => {
            let ok = run_suite(quick, &only, &out)?;
            if !ok {
                std::process::exit(1);
            }
        }
    }
    Ok(())
}

/// Run the suite; returns whether every check passed.
fn run_suite(quick: bool, only: &[String], out: &Path) -> Result<bool> {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..");
    std::fs::create_dir_all(out)?;
    let mut suite = Suite::new(quick, root, out.to_path_buf());
    type Check = fn(&mut Suite) -> Result<()>;
    let checks: [(&str, Check); 15] = [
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
        ("resolution", checks::resolution),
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
