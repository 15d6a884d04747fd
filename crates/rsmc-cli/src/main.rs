//! `rsmc`: robust sliding-mode control with an adaptive RBFNN observer — run, compare,
//! reproduce, and list parameters. Exit codes: 0 success, 2 bad input, 3 numerical failure
//! (a run diverged), 4 I/O failure, 130 interrupted (Ctrl-C, SIGTERM).

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};
use rsmc_cli::render::plain_table;
use rsmc_cli::{commands, interrupt, reproduce};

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
        /// Override a parameter by its path, e.g. --set controller.observer.k1=300 (repeatable;
        /// `rsmc params` lists the paths).
        #[arg(long = "set", value_name = "PATH=VALUE")]
        sets: Vec<String>,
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
    /// List every parameter path of a scenario (default: the paper's step case) with its type,
    /// value, default, range, unit and source.
    Params {
        /// The scenario file (TOML).
        scenario: Option<PathBuf>,
        /// Print JSON instead of a table.
        #[arg(long)]
        json: bool,
    },
}

fn fail(e: &rsmc_sim::Error) -> ExitCode {
    eprintln!("rsmc: {e}");
    ExitCode::from(e.exit_code() as u8)
}

fn report_outcome(o: &commands::Outcome, out: &std::path::Path) -> ExitCode {
    let refs: Vec<_> = o.runs.iter().collect();
    if !refs.is_empty() {
        print!("{}", plain_table(&rsmc_sim::report::metrics_table(&refs)));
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
    interrupt::install();
    match cli.command {
        Command::Run {
            scenario,
            sets,
            out,
            force,
            no_plots,
        } => match commands::run(&scenario, &sets, &out, force, !no_plots) {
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
        Command::Params { scenario, json } => match commands::params(scenario.as_deref(), json) {
            Ok(text) => {
                print!("{text}");
                ExitCode::SUCCESS
            }
            Err(e) => fail(&e),
        },
        Command::Reproduce { out, force } => match reproduce::reproduce(&out, force) {
            Ok(Some(rep)) => {
                println!("Table 1 (paper beside rsmc; RMSE over the whole run):\n");
                print!("{}", plain_table(&rep.report.table1));
                println!("\nAcceptance checks:");
                for c in &rep.report.checks {
                    println!("  [{}] {}", if c.passed { "pass" } else { "FAIL" }, c.text);
                }
                for f in &rep.report.failures {
                    println!("failed: {f}");
                }
                println!(
                    "\n{} runs, {} failed. Report: {}",
                    rep.study.runs.len(),
                    rep.report.failures.len(),
                    out.join("report.html").display()
                );
                if rep.report.failures.is_empty() {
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
