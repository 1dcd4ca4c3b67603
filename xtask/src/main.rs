//! `cargo xtask reproduce-figures [--quick] [--only ID]`: runs the scenes of `scenarios/`,
//! writes figures under `results/` and prints one `PASS ID` / `FAIL ID` line per check of
//! `shared/TARGETS.md` with the measured and the target values.

mod checks;
mod thermal;

use anyhow::Result;
use clap::{Parser, Subcommand};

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
            let ok = checks::run_suite(quick, &only, &out)?;
            if !ok {
                std::process::exit(1);
            }
        }
    }
    Ok(())
}
