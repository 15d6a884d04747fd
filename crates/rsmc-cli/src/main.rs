//! `rsmc`: robust sliding-mode control with an adaptive RBFNN observer — run, compare and
//! reproduce. Exit codes: 0 success, 2 bad input, 3 numerical failure (a run diverged),
//! 4 I/O failure.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};
use rsmc_cli::{commands, paper, table};

#[derive(Parser)]
#[command(
    name = "rsmc",
    version,
    about = "Robust sliding-mode control of robot joints with an adaptive RBF-neural-network observer"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run one scenario: trace.csv, metrics.json, scenario.toml and plots (PNG + SVG).
    Run {
        /// The scenario file (TOML).
        scenario: PathBuf,
        /// Output directory.
        #[arg(long, default_value = "results/run")]
        out: PathBuf,
        /// Overwrite a non-empty output directory.
        #[arg(long)]
        force: bool,
        /// Skip the plots.
        #[arg(long)]
        no_plots: bool,
    },
    /// Run several scenarios, overlay their responses and tabulate their metrics.
    Compare {
        /// Scenario files (TOML).
        #[arg(required = true)]
        scenarios: Vec<PathBuf>,
        /// Output directory.
        #[arg(long, default_value = "results/compare")]
        out: PathBuf,
        /// Overwrite a non-empty output directory.
        #[arg(long)]
        force: bool,
    },
    /// Re-run the paper's experiments: Table 1, Figures 1-7 and an honest report.
    Reproduce {
        /// Output directory.
        #[arg(long, default_value = "results/paper")]
        out: PathBuf,
        /// Overwrite a non-empty output directory.
        #[arg(long)]
        force: bool,
    },
}

fn fail(e: &rsmc_sim::Error) -> ExitCode {
    eprintln!("rsmc: {e}");
    ExitCode::from(e.exit_code() as u8)
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match cli.command {
        Command::Run {
            scenario,
            out,
            force,
            no_plots,
        } => match commands::run(&scenario, &out, force, !no_plots) {
            Ok(r) => {
                print!("{}", table::metrics_table(&[&r]).plain());
                for n in &r.notes {
                    println!("note: {n}");
                }
                println!("wrote {}", out.display());
                if r.completed() {
                    ExitCode::SUCCESS
                } else {
                    eprintln!(
                        "rsmc: the run failed; the trace up to the failure is in {}",
                        out.display()
                    );
                    ExitCode::from(3)
                }
            }
            Err(e) => fail(&e),
        },
        Command::Compare {
            scenarios,
            out,
            force,
        } => match commands::compare(&scenarios, &out, force) {
            Ok(runs) => {
                let refs: Vec<_> = runs.iter().collect();
                print!("{}", table::metrics_table(&refs).plain());
                let failed = runs.iter().filter(|r| !r.completed()).count();
                println!(
                    "{} runs, {} failed; wrote {}",
                    runs.len(),
                    failed,
                    out.display()
                );
                for r in runs.iter().filter(|r| !r.completed()) {
                    println!("failed: {}: {}", r.scenario.name, r.notes.join("; "));
                }
                if failed > 0 {
                    ExitCode::from(3)
                } else {
                    ExitCode::SUCCESS
                }
            }
            Err(e) => fail(&e),
        },
        Command::Reproduce { out, force } => match paper::reproduce(&out, force) {
            Ok(rep) => {
                println!("Table 1 (paper beside rsmc; RMSE over the whole run):\n");
                print!("{}", rep.table1.plain());
                println!("\nAcceptance checks:");
                for (text, ok) in &rep.checks {
                    println!("  [{}] {}", if *ok { "pass" } else { "FAIL" }, text);
                }
                let failed: Vec<_> = rep.runs.values().filter(|r| !r.completed()).collect();
                println!(
                    "\n{} runs, {} failed. Report: {}",
                    rep.runs.len(),
                    failed.len(),
                    out.join("report.html").display()
                );
                if failed.is_empty() {
                    ExitCode::SUCCESS
                } else {
                    ExitCode::from(3)
                }
            }
            Err(e) => fail(&e),
        },
    }
}
