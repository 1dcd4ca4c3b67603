//! `hotfrac`: run, check, sweep and inspect scenes.

use anyhow::Result;
use clap::{Parser, Subcommand};
use hotfrac_coupler::Schedule;
use std::io::IsTerminal;
use std::path::PathBuf;

#[derive(Parser)]
#[command(
    name = "hotfrac",
    version,
    about = "2D bonded-particle DEM of hot granite (Zhou et al.)"
)]
struct Cli {
    /// Worker threads of the step loop (results are identical at any count). Default: all cores.
    #[arg(long, global = true)]
    threads: Option<usize>,
    #[command(subcommand)]
    cmd: Cmd,
}

#[derive(Subcommand)]
enum Cmd {
    /// Run a scenario and write summary.json, series.csv, PNG figures and run.mcap into --out.
    Run {
        /// The scenario file (RON).
        scenario: PathBuf,
        /// Output directory (refused if it holds the outputs of an earlier run).
        #[arg(long)]
        out: PathBuf,
        /// Remove the outputs of an earlier run in --out first (other files stay).
        #[arg(long)]
        overwrite: bool,
        /// Write a checkpoint into --out this often (wall-clock: `30s`, `5min`, `1h`); Ctrl-C
        /// always writes one and stops.
        #[arg(long, value_name = "DURATION", value_parser = hotfrac_cli::checkpoint::parse_duration)]
        checkpoint_every: Option<std::time::Duration>,
    },
    /// Continue an interrupted run from the checkpoint in its directory, and write the
    /// outputs of the whole run there.
    Resume {
        /// The run directory (holding `checkpoint.bin`).
        dir: PathBuf,
        /// Write a checkpoint this often (wall-clock: `30s`, `5min`, `1h`).
        #[arg(long, value_name = "DURATION", value_parser = hotfrac_cli::checkpoint::parse_duration)]
        checkpoint_every: Option<std::time::Duration>,
    },
    /// Validate a scenario without running it (every limit `run` applies); prints the schedule,
    /// the stable step, the disc count, the loading steps and a memory estimate.
    Check {
        /// The scenario file(s) (RON).
        #[arg(required = true)]
        scenario: Vec<PathBuf>,
    },
    /// Run a sweep file (a base scenario and the fields to vary): one run directory per point
    /// under --out, each with its `scenario.ron`; points already complete are skipped. With
    /// --collect, gather every point's summary.json into `<out>/sweep.csv` instead.
    Sweep {
        /// The sweep file (RON).
        file: PathBuf,
        /// Output directory (one sub-directory per point).
        #[arg(long)]
        out: PathBuf,
        /// Points run at a time (in one pool of this many threads; results do not depend on it).
        #[arg(long, default_value_t = 1)]
        jobs: usize,
        /// Run only every N-th point starting at K (1-based), e.g. `--shard 2/8`.
        #[arg(long, value_name = "K/N")]
        shard: Option<hotfrac_cli::sweep::Shard>,
        /// Gather the summaries of every point into <out>/sweep.csv (runs nothing).
        #[arg(long, conflicts_with_all = ["shard", "jobs"])]
        collect: bool,
    },
    /// Describe a recording written by `run`.
    Inspect {
        /// The run.mcap file.
        recording: PathBuf,
    },
}

fn main() {
    if let Err(e) = real_main() {
        eprintln!("error: {}", error_chain(&e));
        std::process::exit(1);
    }
}

/// The error and its causes joined by `: `, each cause left out when the text so far already
/// ends with it (the file errors of hotfrac-io print their OS error in their own message).
fn error_chain(e: &anyhow::Error) -> String {
    let mut text = String::new();
    for cause in e.chain() {
        let c = cause.to_string();
        if text.is_empty() {
            text = c;
        } else if !text.ends_with(&c) {
            text.push_str(": ");
            text.push_str(&c);
        }
    }
    text
}

/// A run's result; an interruption (Ctrl-C) prints how to resume and exits with status 130.
/// The time per stage (the schedule's counters, set-up, packing and outputs, as in
/// summary.json's `stages`), printed when the run ends.
fn print_stages(s: &hotfrac_core::record::Summary) {
    let stages: Vec<String> = s
        .stages
        .iter()
        .map(|c| format!("{} {:.2} s", c.stage, c.seconds))
        .collect();
    if !stages.is_empty() {
        println!("  time per stage: {}", stages.join(", "));
    }
}

fn interrupted<T>(r: Result<T>, ctl: &hotfrac_cli::checkpoint::DirCheckpoints) -> Result<T> {
    r.inspect_err(|e| {
        if let Some(hint) = hotfrac_cli::checkpoint::resume_hint(e, ctl) {
            eprintln!("{hint}");
            std::process::exit(130);
        }
    })
}

fn real_main() -> Result<()> {
    let cli = Cli::parse();
    if let Some(n) = cli.threads {
        rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build_global()?;
    }
    match cli.cmd {
        Cmd::Run {
            scenario,
            out,
            overwrite,
            checkpoint_every,
        } => {
            let t = std::time::Instant::now();
            let options = hotfrac_cli::RunOptions {
                progress: std::io::stderr().is_terminal(),
                overwrite,
            };
            let interrupt = hotfrac_cli::checkpoint::install_interrupt();
            let mut ctl =
                hotfrac_cli::checkpoint::DirCheckpoints::new(&out, checkpoint_every, interrupt);
            let rec = hotfrac_io::scenario::load_scenario(&scenario)
                .map_err(anyhow::Error::from)
                .and_then(|s| {
                    let base = hotfrac_cli::base_dir(&scenario);
                    hotfrac_cli::run_scenario_with(&s, &base, &out, &options, &mut ctl)
                });
            let rec = interrupted(rec, &ctl)?;
            let whole = t.elapsed().as_secs_f64();
            let s = &rec.summary;
            println!(
                "{}: {} particles, {} bonds, {} steps in {:.1} s ({:.3e} particle-steps/s)",
                s.scenario,
                s.particles,
                s.bonds,
                s.steps,
                s.wall_seconds,
                s.particle_steps_per_second
            );
            if let Some(v) = s.peak_stress_mpa {
                println!("  peak stress {v:.2} MPa (compression positive)");
            }
            if let Some(v) = s.tensile_strength_mpa {
                println!("  tensile strength {v:.2} MPa");
            }
            if let (Some(e), Some(n)) = (s.youngs_modulus_gpa, s.poisson_ratio) {
                println!("  E {e:.2} GPa, ν {n:.3}");
            }
            println!(
                "  cracks: {} tensile, {} shear; energy balance error {:.2e}",
                s.cracks_tensile, s.cracks_shear, s.energy_balance_error
            );
            if s.hydraulic_cracks + s.cooling_cracks > 0 || s.fluid_balance_error.is_some() {
                println!(
                    "  cracks by cause: {} heating (treatment), {} cooling (injected fluid), {} fluid pressure, {} load",
                    s.thermal_cracks, s.cooling_cracks, s.hydraulic_cracks, s.load_cracks
                );
            }
            if let Some(e) = s.heat_balance_error {
                println!("  heat balance error {e:.2e}");
            }
            // The furnace stages (MODEL §6): Fourier number κ t / L² and the mechanical steps
            // spent per minute of furnace time and per °C of furnace change at the rate.
            if let (Some(th), Some(rate)) = (rec.thermal(), s.treatment_rate_c_per_min) {
                for st in &th.stages {
                    let minutes = st.duration_s / 60.0;
                    let per_min = st.mechanical_steps as f64 / minutes.max(f64::MIN_POSITIVE);
                    println!(
                        "  furnace stage {}: {:.1} min, Fourier number {:.1}, {} increments, {} mechanical steps ({:.2} per minute, {:.2} per °C at {rate} °C/min), {} cracks",
                        st.name,
                        minutes,
                        st.fourier_number,
                        st.increments,
                        st.mechanical_steps,
                        per_min,
                        per_min / rate,
                        st.cracks
                    );
                }
            }
            if let Some(e) = s.fluid_balance_error {
                println!("  fluid balance error {e:.2e}");
            }
            if let (Some(q), Some(w)) = (s.fluid_heat_to_rock_j, s.borehole_wall_mean_c) {
                println!(
                    "  fluid heat: rock received {q:.4e} J/m; borehole wall mean {:.1} → {:.1} °C (lowest {:.1} °C)",
                    w[0],
                    w[1],
                    s.borehole_wall_min_c.unwrap_or(f64::NAN)
                );
            }
            if let Some(p) = s.breakdown_pressure_mpa {
                println!("  breakdown pressure {p:.2} MPa");
            } else if let Some(p) = s.peak_borehole_pressure_mpa {
                println!("  no breakdown; peak borehole pressure {p:.2} MPa");
            }
            if let Some(v) = s.injected_volume_m3 {
                println!("  injected {v:.4e} m³ per metre");
            }
            if let Some(k) = s.hydraulic_conductivity_m_s {
                println!("  hydraulic conductivity {k:.3e} m/s (Eq. 29)");
            }
            print_stages(s);
            println!(
                "  whole run {whole:.1} s ({:.3e} particle-steps/s, {:.0} % of the loop's)",
                (s.particles as f64) * (s.steps as f64) / whole.max(1e-9),
                100.0 * s.wall_seconds / whole.max(1e-9)
            );
            println!("  stopped: {}", s.stop_reason);
            println!("  outputs in {}", out.display());
        }
        Cmd::Resume {
            dir,
            checkpoint_every,
        } => {
            let interrupt = hotfrac_cli::checkpoint::install_interrupt();
            let mut ctl =
                hotfrac_cli::checkpoint::DirCheckpoints::new(&dir, checkpoint_every, interrupt);
            let tty = std::io::stderr().is_terminal();
            let rec = hotfrac_cli::checkpoint::resume_dir(&dir, tty, &mut ctl);
            let rec = interrupted(rec, &ctl)?;
            let s = &rec.summary;
            println!(
                "{}: resumed and finished: {} steps, {:.1} s over all sessions; stopped: {}",
                s.scenario, s.steps, s.wall_seconds, s.stop_reason
            );
            print_stages(s);
            if let Some(h) = ctl.state_hash {
                println!("  final state hash {h:016x}");
            }
            println!("  outputs in {}", dir.display());
        }
        Cmd::Check { scenario } => {
            let mut bad = 0;
            for path in &scenario {
                match hotfrac_io::scenario::load_scenario(path) {
                    Ok(s) => {
                        let base = hotfrac_cli::base_dir(path);
                        match hotfrac_cli::check::derive(&s, &base) {
                            Ok(d) => {
                                println!("{}: ok ({}, {})", path.display(), s.name, s.test.kind());
                                for l in Schedule::for_scenario(&s).lines() {
                                    println!("  {l}");
                                }
                                for l in d.lines(&s) {
                                    println!("  {l}");
                                }
                            }
                            Err(e) => {
                                eprintln!("{}: {e:#}", path.display());
                                bad += 1;
                            }
                        }
                    }
                    Err(e) => {
                        eprintln!("{e}");
                        bad += 1;
                    }
                }
            }
            if bad > 0 {
                anyhow::bail!("{bad} of {} scenario file(s) are not valid", scenario.len());
            }
        }
        Cmd::Sweep {
            file,
            out,
            jobs,
            shard,
            collect,
        } => {
            if collect {
                hotfrac_cli::sweep::collect_file(&file, &out)?;
            } else {
                let shard = shard.unwrap_or(hotfrac_cli::sweep::Shard::ALL);
                hotfrac_cli::sweep::sweep_file(&file, &out, jobs, shard)?;
            }
        }
        Cmd::Inspect { recording } => {
            print!("{}", hotfrac_io::describe_mcap(&recording)?);
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::error_chain;

    #[test]
    fn a_cause_already_in_its_message_is_printed_once() {
        let os = std::io::Error::new(std::io::ErrorKind::NotFound, "no such file");
        let io = hotfrac_io::IoError::os(std::path::Path::new("a.txt"), "read", os);
        let e = anyhow::Error::new(io).context("packing of `ucs`");
        assert_eq!(
            error_chain(&e),
            "packing of `ucs`: could not read a.txt: no such file"
        );
        let plain = anyhow::anyhow!("inner").context("outer");
        assert_eq!(error_chain(&plain), "outer: inner");
    }
}
