//! `rsmc`: robust sliding-mode control with an adaptive RBFNN observer — run, compare and
//! reproduce. Exit codes: 0 success, 2 bad input, 3 numerical failure (a run diverged),
//! 4 I/O failure, 130 interrupted (Ctrl-C).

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

/// Ctrl-C (or SIGTERM) asks the running command to stop at its next clean point: between
/// runs, or within a few thousand steps of a long run. A second Ctrl-C exits at once (files
/// are still complete or absent: every file is written by rename).
fn install_interrupt_handler() {
    let _ = ctrlc::set_handler(|| {
        if rsmc_sim::output::stop_requested() {
            std::process::exit(130);
        }
        eprintln!(
            "\nrsmc: interrupted; stopping at the next clean point (Ctrl-C again to quit now)"
        );
        rsmc_sim::output::request_stop();
    });
}

fn report_outcome(o: &commands::Outcome, out: &std::path::Path) -> ExitCode {
    let refs: Vec<_> = o.runs.iter().collect();
    if !refs.is_empty() {
        print!("{}", table::metrics_table(&refs).plain());
    }
    for r in &o.runs {
        for n in &r.notes {
            println!("note ({}): {n}", r.scenario.name);
        }
    }
    if o.interrupted {
        eprintln!(
            "rsmc: interrupted; what finished is in {} (see manifest.json)",
            out.display()
        );
    } else {
        println!(
            "{} run(s), {} failed; wrote {}",
            o.runs.len(),
            o.failed(),
            out.display()
        );
    }
    ExitCode::from(o.exit_code())
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    install_interrupt_handler();
    match cli.command {
        Command::Run {
            scenario,
            out,
            force,
            no_plots,
        } => match commands::run(&scenario, &out, force, !no_plots) {
            Ok(o) => report_outcome(&o, &out),
            Err(e) => fail(&e),
        },
        Command::Compare {
            scenarios,
            out,
            force,
        } => match commands::compare(&scenarios, &out, force) {
            Ok(o) => report_outcome(&o, &out),
            Err(e) => fail(&e),
        },
        Command::Reproduce { out, force } => match paper::reproduce(&out, force) {
            Ok(Some(rep)) => {
                println!("Table 1 (paper beside rsmc; RMSE over the whole run):\n");
                print!("{}", rep.table1.plain());
                println!("\nAcceptance checks:");
                for (text, ok) in &rep.checks {
                    println!("  [{}] {}", if *ok { "pass" } else { "FAIL" }, text);
                }
                let failed: Vec<_> = rep.runs.values().filter(|r| !r.completed()).collect();
                for r in &failed {
                    println!("failed: {}: {}", r.scenario.name, r.notes.join("; "));
                }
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
            Ok(None) => {
                eprintln!(
                    "rsmc: interrupted; the finished runs are in {} (see manifest.json)",
                    out.display()
                );
                ExitCode::from(130)
            }
            Err(e) => fail(&e),
        },
    }
}
