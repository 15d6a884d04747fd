//! `rsmc`: robust sliding-mode control with an adaptive RBFNN observer — run, compare,
//! reproduce, and list parameters. Exit codes: 0 success, 2 bad input, 3 numerical failure
//! (a run diverged), 4 I/O failure, 70 internal error, 130 interrupted (Ctrl-C, SIGTERM).

use std::path::PathBuf;
use std::process::ExitCode;

use clap::builder::TypedValueParser as _;
use clap::{Parser, Subcommand};
use rsmc_cli::render::plain_table;
use rsmc_cli::{commands, interrupt, reproduce};
use rsmc_sim::scenario::kinds::TraceFormatKind;

/// `--out DIR` and `--force`: the same on every command that writes a result directory.
#[derive(clap::Args)]
struct OutDir {
    /// Output directory [default: results/COMMAND; for `reproduce`, results/paper]
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
    /// Overwrite a non-empty output directory (a resumable study: start afresh)
    #[arg(long)]
    force: bool,
}

impl OutDir {
    /// The directory (`default` when not given) and whether to overwrite it.
    fn or(self, default: &str) -> (PathBuf, bool) {
        (
            self.out.unwrap_or_else(|| PathBuf::from(default)),
            self.force,
        )
    }
}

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
        #[command(flatten)]
        out: OutDir,
        /// Skip the plots.
        #[arg(long)]
        no_plots: bool,
        /// The trace files: csv (ten significant digits), npy (a NumPy structured array, every
        /// bit; `np.load("trace.npy")["q"]`), both or none; overrides the scenario's
        /// `simulation.trace_format` (csv by default).
        #[arg(long, value_name = "FORMAT",
              value_parser = clap::builder::PossibleValuesParser::new(TraceFormatKind::NAMES)
                  .map(|s| TraceFormatKind::from_name(&s).unwrap_or(TraceFormatKind::Csv)))]
        trace_format: Option<TraceFormatKind>,
    },
    /// Run several scenarios, overlay their responses and tabulate their metrics.
    Compare {
        /// Scenario files (TOML).
        #[arg(required = true)]
        scenarios: Vec<PathBuf>,
        #[command(flatten)]
        out: OutDir,
    },
    /// Re-run the paper's experiments: Table 1, Figures 1-7 and an honest report.
    Reproduce {
        #[command(flatten)]
        out: OutDir,
    },
    /// A Monte Carlo study: distributions on parameter paths, a specification to pass;
    /// samples.csv, summary (percentiles, pass rate with a 95 % interval, what failures go
    /// with), histograms, box plots and a report. Ctrl-C keeps the finished chunks; the same
    /// command resumes.
    Montecarlo {
        /// The study file (TOML).
        study: PathBuf,
        /// Override the number of samples.
        #[arg(long)]
        samples: Option<u64>,
        /// Override the study's seed.
        #[arg(long)]
        seed: Option<u64>,
        /// Run shard K of N (1-based), e.g. --shard 2/4; join the shards with `rsmc merge`.
        #[arg(long, value_name = "K/N")]
        shard: Option<rsmc_cli::montecarlo::Shard>,
        #[command(flatten)]
        out: OutDir,
    },
    /// Join the shard directories of one Monte Carlo study into the files of one unsharded run.
    Merge {
        /// The shards' output directories.
        #[arg(required = true)]
        parts: Vec<PathBuf>,
        #[command(flatten)]
        out: OutDir,
    },
    /// Finished Monte Carlo studies side by side: pass rates and box plots, one box per study.
    CompareStudies {
        /// The studies' output directories.
        #[arg(required = true)]
        dirs: Vec<PathBuf>,
        #[command(flatten)]
        out: OutDir,
    },
    /// Sweep one or two parameter paths over a grid, across named cases: points.csv, a table
    /// per metric, line plots or heat-maps. Ctrl-C keeps the finished points; the same command
    /// resumes.
    Sweep {
        /// The sweep file (TOML; see docs/studies.md).
        file: PathBuf,
        #[command(flatten)]
        out: OutDir,
    },
    /// Hold variants for hours (a soak): per window, time with ĝ under its floor, ‖Ŵ − W⁰‖,
    /// TV(u), max|u| — soak.csv, a table with the targets' verdict and a figure, in bounded memory
    Soak {
        /// The soak file (TOML; see docs/studies.md).
        file: PathBuf,
        #[command(flatten)]
        out: OutDir,
    },
    /// Tune parameter paths by CMA-ES, Nelder–Mead or particle swarm: best.toml, history.csv, a
    /// convergence plot, and the tuned against the initial parameters (also on held-out plants).
    Tune {
        /// The tuning file (TOML; see docs/studies.md).
        file: PathBuf,
        #[command(flatten)]
        out: OutDir,
    },
    /// Search the box of parameter paths for the plant, disturbance or reference that breaks an
    /// STL requirement (CMA-ES with restarts, or uniform random): counterexample.toml with its
    /// trace, history.csv, a convergence plot (docs/requirements.md).
    Falsify {
        /// The falsification file (TOML; see docs/requirements.md).
        file: PathBuf,
        #[command(flatten)]
        out: OutDir,
    },
    /// Serve the tuning page (the simulation runs in the browser, in WebAssembly) on
    /// 127.0.0.1; prints the address. Ctrl-C stops it.
    Serve {
        /// A scenario for the page to start from (default: the paper's step case).
        scenario: Option<PathBuf>,
        /// Port (0: any free one).
        #[arg(long, default_value_t = 8080)]
        port: u16,
    },
    /// Check a requirement in Signal Temporal Logic against a trace (docs/requirements.md):
    /// prints the robustness at t = 0; exit 0 when satisfied, 1 when violated.
    Check {
        /// The requirement, e.g. "always\[2,5\](abs(e) <= 2e-3) and always(abs(u) <= 20)", or a
        /// file holding it.
        spec: String,
        /// The trace: CSV with a `t` column at a fixed period and one column per signal, or
        /// `.npy` (a structured array of f64 fields, as `rsmc run` writes).
        trace: PathBuf,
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
    rsmc_cli::warn!("rsmc: {e}");
    ExitCode::from(e.exit_code() as u8)
}

fn report_outcome(o: &commands::Outcome, out: &std::path::Path) -> ExitCode {
    let refs: Vec<_> = o.runs.iter().collect();
    if !refs.is_empty() {
        rsmc_cli::say_raw!(
            "{}",
            plain_table(&rsmc_sim::io::report::metrics_table(&refs))
        );
    }
    for r in &o.runs {
        for n in &r.notes {
            rsmc_cli::say!("note ({}): {n}", r.scenario.name);
        }
    }
    if o.interrupted {
        rsmc_cli::warn!(
            "rsmc: interrupted; what finished is in {} (see manifest.json)",
            out.display()
        );
    } else {
        rsmc_cli::say!(
            "{} run(s), {} failed; wrote {}",
            o.count(),
            o.failed(),
            out.display()
        );
    }
    ExitCode::from(o.exit_code())
}

fn report_study(
    r: Result<rsmc_cli::montecarlo::McOutcome, rsmc_sim::Error>,
    out: &std::path::Path,
) -> ExitCode {
    match r {
        Ok(o) if o.interrupted => {
            rsmc_cli::warn!(
                "rsmc: interrupted; the finished chunks are in {} — run the same command again \
                 to resume",
                out.display()
            );
            ExitCode::from(130)
        }
        Ok(o) => {
            match &o.summary {
                Some(s) => rsmc_cli::say!(
                    "{}: {} samples, {} passed ({:.2} %, 95 % interval [{:.2} %, {:.2} %]), \
                     {} failed numerically, {} invalid; wrote {}",
                    s.study,
                    s.samples,
                    s.passed,
                    100.0 * s.pass_rate,
                    100.0 * s.pass_rate_ci95[0],
                    100.0 * s.pass_rate_ci95[1],
                    s.failed,
                    s.invalid,
                    out.display()
                ),
                None => rsmc_cli::say!("shard: {} samples; wrote {}", o.samples, out.display()),
            }
            ExitCode::SUCCESS
        }
        Err(e) => fail(&e),
    }
}

fn report_study_outcome(
    r: Result<rsmc_cli::studies::StudyOutcome, rsmc_sim::Error>,
    out: &std::path::Path,
) -> ExitCode {
    match r {
        Ok(o) if o.interrupted => {
            rsmc_cli::warn!(
                "rsmc: interrupted; {} — kept in {}",
                o.summary,
                out.display()
            );
            ExitCode::from(130)
        }
        Ok(o) => {
            rsmc_cli::say!("{}", o.summary);
            ExitCode::SUCCESS
        }
        Err(e) => fail(&e),
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    interrupt::install();
    match cli.command {
        Command::Run {
            scenario,
            sets,
            out,
            no_plots,
            trace_format,
        } => {
            let (out, force) = out.or("results/run");
            match commands::run(&scenario, &sets, &out, force, !no_plots, trace_format) {
                Ok(o) => report_outcome(&o, &out),
                Err(e) => fail(&e),
            }
        }
        Command::Compare { scenarios, out } => {
            let (out, force) = out.or("results/compare");
            match commands::compare(&scenarios, &out, force) {
                Ok(o) => report_outcome(&o, &out),
                Err(e) => fail(&e),
            }
        }
        Command::Montecarlo {
            study,
            samples,
            seed,
            shard,
            out,
        } => {
            let (out, force) = out.or("results/montecarlo");
            report_study(
                rsmc_cli::montecarlo::montecarlo(&study, samples, seed, shard, &out, force),
                &out,
            )
        }
        Command::Merge { parts, out } => {
            let (out, force) = out.or("results/merge");
            report_study(rsmc_cli::montecarlo::merge(&parts, &out, force), &out)
        }
        Command::CompareStudies { dirs, out } => {
            let (out, force) = out.or("results/compare-studies");
            match rsmc_cli::montecarlo::compare_studies(&dirs, &out, force) {
                Ok(n) => {
                    rsmc_cli::say!("{n} studies; wrote {}", out.display());
                    ExitCode::SUCCESS
                }
                Err(e) => fail(&e),
            }
        }
        Command::Sweep { file, out } => {
            let (out, force) = out.or("results/sweep");
            report_study_outcome(rsmc_cli::studies::sweep(&file, &out, force), &out)
        }
        Command::Soak { file, out } => {
            let (out, force) = out.or("results/soak");
            report_study_outcome(rsmc_cli::studies::soak(&file, &out, force), &out)
        }
        Command::Tune { file, out } => {
            let (out, force) = out.or("results/tune");
            report_study_outcome(rsmc_cli::studies::tune(&file, &out, force), &out)
        }
        Command::Falsify { file, out } => {
            let (out, force) = out.or("results/falsify");
            report_study_outcome(rsmc_cli::falsify::falsify(&file, &out, force), &out)
        }
        Command::Serve { scenario, port } => {
            match rsmc_cli::serve::serve(scenario.as_deref(), port, |addr| {
                rsmc_cli::say!("rsmc: the page is on {addr} (Ctrl-C stops)");
            }) {
                Err(rsmc_sim::Error::Interrupted) => {
                    rsmc_cli::say!("rsmc: stopped");
                    ExitCode::SUCCESS
                }
                Err(e) => fail(&e),
                Ok(()) => ExitCode::SUCCESS,
            }
        }
        Command::Check { spec, trace } => match rsmc_cli::check::check(&spec, &trace) {
            Ok(c) => {
                rsmc_cli::say_raw!("{}\n", c.line);
                if c.robustness >= 0.0 {
                    ExitCode::SUCCESS
                } else {
                    ExitCode::from(1)
                }
            }
            Err(e) => fail(&e),
        },
        Command::Params { scenario, json } => match commands::params(scenario.as_deref(), json) {
            Ok(text) => {
                rsmc_cli::say_raw!("{text}");
                ExitCode::SUCCESS
            }
            Err(e) => fail(&e),
        },
        Command::Reproduce { out } => {
            let (out, force) = out.or("results/paper");
            match reproduce::reproduce(&out, force) {
                Ok(Some(rep)) => {
                    rsmc_cli::say!("Table 1 (paper beside rsmc; RMSE over the whole run):\n");
                    rsmc_cli::say_raw!("{}", plain_table(&rep.report.table1));
                    rsmc_cli::say!("\nAcceptance checks:");
                    for c in &rep.report.checks {
                        rsmc_cli::say!("  [{}] {}", if c.passed { "pass" } else { "FAIL" }, c.text);
                    }
                    for f in &rep.report.failures {
                        rsmc_cli::say!("failed: {f}");
                    }
                    rsmc_cli::say!(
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
                    rsmc_cli::warn!(
                        "rsmc: interrupted; the finished runs are in {} (see manifest.json)",
                        out.display()
                    );
                    ExitCode::from(130)
                }
                Err(e) => fail(&e),
            }
        }
    }
}
