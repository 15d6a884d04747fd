//! Drives the real `rsmc` binary: run, compare, reproduce, bad input, output safety.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn rsmc(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_rsmc"))
        .args(args)
        .output()
        .expect("the rsmc binary runs")
}

fn scenario(name: &str) -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../scenarios")
        .join(name)
        .display()
        .to_string()
}

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// A test's output directory under the system's temp directory: empty at the start, removed
/// when the test ends — kept (and named on stderr) when it ends in a failure, for a look.
struct Tmp(PathBuf);

impl std::ops::Deref for Tmp {
    type Target = Path;
    fn deref(&self) -> &Path {
        &self.0
    }
}

impl AsRef<Path> for Tmp {
    fn as_ref(&self) -> &Path {
        &self.0
    }
}

impl Drop for Tmp {
    fn drop(&mut self) {
        if std::thread::panicking() {
            eprintln!("kept for inspection: {}", self.0.display());
        } else {
            let _ = std::fs::remove_dir_all(&self.0);
        }
    }
}

fn tmp(tag: &str) -> Tmp {
    let d = std::env::temp_dir().join(format!("rsmc-cli-test-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    Tmp(d)
}

fn text(o: &Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

#[test]
fn run_writes_trace_metrics_and_plots() {
    let out = tmp("run");
    let o = rsmc(&[
        "run",
        &scenario("paper-step.toml"),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o));
    for f in [
        "trace.csv",
        "metrics.json",
        "scenario.toml",
        "response.png",
        "response.svg",
        "control.png",
        "control.svg",
        "estimates.png",
    ] {
        assert!(out.join(f).is_file(), "missing {f}");
    }
    let m: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("metrics.json")).unwrap()).unwrap();
    for key in [
        "rise_time_s",
        "settling_time_s",
        "overshoot_pct",
        "steady_state_error",
        "iae",
        "ise",
        "itae",
        "rmse",
        "max_abs_u",
        "u_total_variation_per_s",
    ] {
        assert!(m[key].is_number(), "metrics.json lacks {key}");
    }
    let rise = m["rise_time_s"].as_f64().unwrap();
    assert!((rise - 0.4656).abs() / 0.4656 < 0.10, "rise {rise}");
    let trace = std::fs::read_to_string(out.join("trace.csv")).unwrap();
    assert!(
        trace.starts_with("t,q,q_d,e,q_dot,q_dot_d,y,x_hat1,x_hat2,f,f_hat,g,g_hat,u,s,y_tilde\n")
    );
    assert_eq!(
        trace.lines().count(),
        1 + 10_001,
        "1 kHz rows over 10 s plus the header"
    );
    // a second run into the same directory is refused without --force ...
    let again = rsmc(&[
        "run",
        &scenario("paper-step.toml"),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(again.status.code(), Some(4), "{}", text(&again));
    assert!(text(&again).contains("--force"));
    // ... and allowed with it
    let forced = rsmc(&[
        "run",
        &scenario("paper-step-smc.toml"),
        "--out",
        out.to_str().unwrap(),
        "--force",
        "--no-plots",
    ]);
    assert!(forced.status.success(), "{}", text(&forced));
}

#[test]
fn compare_overlays_and_tabulates() {
    let out = tmp("compare");
    let o = Command::new(env!("CARGO_BIN_EXE_rsmc"))
        .args([
            "compare",
            &scenario("paper-step.toml"),
            &scenario("paper-step-smc.toml"),
            &scenario("pid-step.toml"),
            "--out",
            out.to_str().unwrap(),
        ])
        .env("RSMC_PROGRESS_SECONDS", "0")
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", text(&o));
    // each run's progress in the log, its trace streamed into runs/NN-NAME/
    assert!(
        text(&o).contains("compare paper-step-smc: t = "),
        "{}",
        text(&o)
    );
    assert_eq!(
        std::fs::read_to_string(out.join("runs/01-paper-step/trace.csv"))
            .unwrap()
            .lines()
            .count(),
        1 + 10_001
    );
    let csv = std::fs::read_to_string(out.join("metrics.csv")).unwrap();
    assert_eq!(csv.lines().count(), 4, "{csv}");
    for c in ["RSMC-NQ-ARBFNN-O", "SMC", "PID"] {
        assert!(csv.contains(c), "{c} missing in\n{csv}");
        assert!(text(&o).contains(c));
    }
    assert!(out.join("compare.png").is_file() && out.join("compare.svg").is_file());
    assert!(out.join("metrics.md").is_file());
}

#[test]
fn reproduce_writes_table_figures_and_report() {
    let out = tmp("reproduce");
    let o = rsmc(&["reproduce", "--out", out.to_str().unwrap()]);
    let t = text(&o);
    assert!(o.status.success(), "{t}");
    assert!(t.contains("Table 1") && t.contains("RSMC-NQ-ARBFNN-O") && t.contains("SMC"));
    assert!(!t.contains("[FAIL]"), "an acceptance check failed:\n{t}");
    let csv = std::fs::read_to_string(out.join("table1.csv")).unwrap();
    let mut lines = csv.lines();
    assert_eq!(
        lines.next(),
        Some(
            "source,controller,rise_s,settling_s,steady_state_error_rad,overshoot_pct,rmse,iae,ise"
        )
    );
    let rows: Vec<&str> = lines.collect();
    assert_eq!(rows.len(), 4);
    assert!(rows[0].starts_with("paper,RSMC-NQ-ARBFNN-O,4.656e-1,7.69e-1,"));
    assert!(rows[2].starts_with("rsmc,RSMC-NQ-ARBFNN-O,"));
    assert!(rows[3].starts_with("rsmc,SMC,"));
    for i in 1..=7 {
        assert!(out.join(format!("fig{i}.png")).is_file(), "fig{i}.png");
        assert!(out.join(format!("fig{i}.svg")).is_file(), "fig{i}.svg");
    }
    let html = std::fs::read_to_string(out.join("report.html")).unwrap();
    assert!(
        html.contains("<svg") && !html.contains("<img"),
        "figures are inline SVG"
    );
    for phrase in [
        "RMSE fits no single definition",
        "ISE ≤ max|e|·IAE",
        "m = 2 kg",
    ] {
        assert!(html.contains(phrase), "report lacks: {phrase}");
    }
    assert!(out.join("report.md").is_file() && out.join("table1.md").is_file());
    // one data model, two formats: Markdown's backticks never reach the HTML
    let md = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(md.contains("`rmse_tail`"));
    assert!(html.contains("<code>rmse_tail</code>"));
    let prose: String = html
        .split("<svg")
        .map(|part| part.split("</svg>").last().unwrap_or(""))
        .collect();
    assert!(!prose.contains('`'), "a backtick in report.html");
}

#[test]
fn bad_scenario_is_rejected_with_exit_code_2() {
    let dir = tmp("bad");
    std::fs::create_dir_all(&dir).unwrap();
    let bad = dir.join("bad.toml");
    std::fs::write(
        &bad,
        "name = \"x\"\nduration = 1.0\n[reference]\nkind = \"step\"\n[controller]\nlambda = -3\n",
    )
    .unwrap();
    let o = rsmc(&[
        "run",
        bad.to_str().unwrap(),
        "--out",
        dir.join("o").to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    let msg = String::from_utf8_lossy(&o.stderr);
    assert!(
        msg.contains("bad.toml:6: controller.lambda: = -3: must be > 0"),
        "{msg}"
    );
    assert!(!dir.join("o").exists(), "nothing is written for bad input");
    // a directory in place of a file
    let o = rsmc(&["run", dir.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("is a directory"));
    // compare checks every file before running any
    let o = rsmc(&[
        "compare",
        &scenario("paper-step.toml"),
        bad.to_str().unwrap(),
        "--out",
        dir.join("c").to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(!dir.join("c").exists());
}

#[test]
fn params_lists_every_path_and_set_changes_a_run() {
    // the table and the JSON list the same paths; JSON carries type, value, default, range
    let o = rsmc(&["params"]);
    assert!(o.status.success(), "{}", text(&o));
    let table = String::from_utf8_lossy(&o.stdout).to_string();
    let o = rsmc(&["params", "--json"]);
    let list: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let list = list.as_array().unwrap();
    assert!(list.len() >= 50, "{} paths", list.len());
    for p in list {
        let path = p["path"].as_str().unwrap();
        assert!(table.contains(path), "table lacks {path}");
        for key in ["type", "value", "range", "unit", "source", "doc"] {
            assert!(p.get(key).is_some(), "{path} lacks {key}");
        }
    }
    let k1 = list
        .iter()
        .find(|p| p["path"] == "controller.observer.k1")
        .unwrap();
    assert_eq!(
        (k1["value"].as_f64(), k1["default"].as_f64()),
        (Some(400.0), Some(400.0))
    );
    // the PID's listing has the PID's paths and not the observer's
    let o = rsmc(&["params", &scenario("pid-step.toml")]);
    let pid = String::from_utf8_lossy(&o.stdout).to_string();
    assert!(pid.contains("controller.kp") && !pid.contains("controller.observer.k1"));

    // --set changes the run, and the written scenario says so
    let out = tmp("set");
    let o = rsmc(&[
        "run",
        &scenario("paper-step.toml"),
        "--set",
        "duration=2",
        "--set",
        "simulation.metrics_tail=0.5",
        "--set",
        "plant.m=2",
        "--no-plots",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o));
    let written = std::fs::read_to_string(out.join("scenario.toml")).unwrap();
    assert!(
        written.contains("m = 2.0") && written.contains("duration = 2.0"),
        "{written}"
    );
    // a bad --set names the file, the path, the value and the range; nothing is written
    let bad = tmp("set-bad");
    let o = rsmc(&[
        "run",
        &scenario("paper-step.toml"),
        "--set",
        "controller.observer.g_min=-1",
        "--out",
        bad.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        String::from_utf8_lossy(&o.stderr)
            .contains("paper-step.toml (--set): controller.observer.g_min: = -1: must be > 0"),
        "{}",
        text(&o)
    );
    assert!(!bad.exists());
}

#[test]
fn csv_files_quote_names_with_commas() {
    let dir = tmp("csvq");
    std::fs::create_dir_all(&dir).unwrap();
    let sc = dir.join("comma.toml");
    std::fs::write(
        &sc,
        "name = \"a,b \\\"quoted\\\"\"\nduration = 0.5\n[reference]\nkind = \"step\"\n[controller]\nkind = \"smc\"\n",
    )
    .unwrap();
    let out = dir.join("o");
    let o = rsmc(&[
        "compare",
        sc.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o));
    let csv = std::fs::read_to_string(out.join("metrics.csv")).unwrap();
    let row = csv.lines().nth(1).unwrap();
    assert!(
        row.starts_with("\"a,b \"\"quoted\"\"\",SMC,completed,"),
        "{row}"
    );
    assert_eq!(csv.lines().next().unwrap().split(',').count(), 15);
}

/// `rsmc run` streams its trace: the files equal, byte for byte, those of the same run kept in
/// memory by the library; the format comes from the scenario or the command line; progress
/// lines say the simulated time, the speed and the time left.
#[test]
fn run_streams_the_trace_in_the_chosen_format_with_progress() {
    let out = tmp("stream");
    std::fs::create_dir_all(&out).unwrap();
    let file = out.join("sine.toml");
    std::fs::write(
        &file,
        "name = \"sine\"\nduration = 3.0\n[reference]\nkind = \"sine\"\n[controller]\n\
         [simulation]\ntrace_format = \"npy\"\n",
    )
    .unwrap();
    let sc = rsmc_sim::Scenario::from_file(&file).unwrap();
    let mem = rsmc_sim::run(&sc).output.trace;
    assert_eq!(mem.rows.len(), 3001);

    let run = |dir: &str, extra: &[&str]| {
        let d = out.join(dir);
        let mut args = vec!["run", file.to_str().unwrap(), "--out", d.to_str().unwrap()];
        args.extend_from_slice(extra);
        let o = Command::new(env!("CARGO_BIN_EXE_rsmc"))
            .args(&args)
            .env("RSMC_PROGRESS_SECONDS", "0")
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", text(&o));
        (d, String::from_utf8_lossy(&o.stderr).to_string())
    };
    // the scenario's format, with plots (from the envelope) and progress
    let (d, err) = run("npy", &[]);
    assert_eq!(std::fs::read(d.join("trace.npy")).unwrap(), mem.to_npy());
    assert!(!d.join("trace.csv").exists());
    assert!(d.join("response.svg").is_file() && d.join("estimates.png").is_file());
    let line = err
        .lines()
        .find(|l| l.starts_with("rsmc run: t = "))
        .unwrap_or_else(|| panic!("no progress line in {err}"));
    assert!(
        line.contains("/ 3.0 s (") && line.contains("× real time, ") && line.ends_with(" left"),
        "{line}"
    );
    // the command line overrides it; the resolved scenario says what was written
    let (d, _) = run("both", &["--trace-format", "both", "--no-plots"]);
    assert_eq!(
        std::fs::read_to_string(d.join("trace.csv")).unwrap(),
        mem.to_csv()
    );
    assert_eq!(std::fs::read(d.join("trace.npy")).unwrap(), mem.to_npy());
    assert!(std::fs::read_to_string(d.join("scenario.toml"))
        .unwrap()
        .contains("trace_format = \"both\""));
    let (d, _) = run("none", &["--trace-format", "none", "--no-plots"]);
    assert!(!d.join("trace.csv").exists() && !d.join("trace.npy").exists());
    assert!(d.join("metrics.json").is_file());
    // a bad format is refused, naming the allowed values
    let o = rsmc(&["run", file.to_str().unwrap(), "--trace-format", "parquet"]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("csv, npy, both, none"), "{}", text(&o));
    let o = rsmc(&[
        "run",
        file.to_str().unwrap(),
        "--set",
        "simulation.trace_format=parquet",
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(
        text(&o).contains("simulation.trace_format") && text(&o).contains("parquet"),
        "{}",
        text(&o)
    );
    // f32 lanes are the batched engine's: `run` refuses them before it writes anything
    let d = out.join("f32");
    let o = rsmc(&[
        "run",
        file.to_str().unwrap(),
        "--set",
        "simulation.precision=f32",
        "--out",
        d.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(
        text(&o).contains("simulation.precision") && text(&o).contains("batched engine"),
        "{}",
        text(&o)
    );
    assert!(!d.exists(), "nothing written");
}

/// A trace that cannot be put in place is an I/O error naming the file (exit 4), and no
/// temporary is left behind.
#[test]
fn a_trace_that_cannot_be_written_is_named_and_leaves_nothing() {
    let out = tmp("stream-fail");
    std::fs::create_dir_all(out.join("trace.csv")).unwrap(); // a directory where the file goes
    std::fs::write(out.join("trace.csv/keep"), "x").unwrap();
    let o = rsmc(&[
        "run",
        &scenario("paper-step.toml"),
        "--out",
        out.to_str().unwrap(),
        "--force",
        "--no-plots",
    ]);
    assert_eq!(o.status.code(), Some(4), "{}", text(&o));
    assert!(text(&o).contains("trace.csv"), "{}", text(&o));
    for e in std::fs::read_dir(&out).unwrap() {
        let name = e.unwrap().file_name().to_string_lossy().to_string();
        assert!(!name.contains(".tmp-"), "temporary left: {name}");
    }
}

#[test]
fn run_on_an_arm_scenario_writes_its_files_and_refuses_bad_sets() {
    let out = tmp("arm");
    let file = scenario("arms/planar-quintic.toml");
    let o = rsmc(&[
        "run",
        &file,
        "--out",
        out.to_str().unwrap(),
        "--set",
        "joints[1].controller.f1=5e4",
    ]);
    assert!(o.status.success(), "{}", text(&o));
    let t = text(&o);
    assert!(
        t.contains("planar-quintic (2 joints, planar-2link)") && t.contains("joint2"),
        "{t}"
    );
    for f in [
        "trace.csv",
        "metrics.json",
        "scenario.toml",
        "arm.png",
        "arm.svg",
        "manifest.json",
    ] {
        assert!(out.join(f).exists(), "{f}");
    }
    let m: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("metrics.json")).unwrap()).unwrap();
    assert_eq!(m["status"], "completed");
    assert_eq!(m["joints"].as_array().unwrap().len(), 2);
    let header = std::fs::read_to_string(out.join("trace.csv")).unwrap();
    assert!(header.starts_with(
        "t,q_joint1,q_joint2,q_d_joint1,q_d_joint2,u_joint1,u_joint2,g_hat_joint1,g_hat_joint2\n"
    ));
    // streamed: every control sample of the 4 s at 1 kHz, in order, and no temporary left
    let rows: Vec<&str> = header.lines().skip(1).collect();
    assert_eq!(rows.len(), 4000);
    let t_of = |r: &str| r.split(',').next().unwrap().parse::<f64>().unwrap();
    assert_eq!(t_of(rows[0]), 0.0);
    assert!((t_of(rows[3999]) - 3.999).abs() < 1e-9);
    assert!(std::fs::read_dir(&out).unwrap().all(|e| !e
        .unwrap()
        .file_name()
        .to_string_lossy()
        .contains(".tmp-")));
    assert!(std::fs::read_to_string(out.join("scenario.toml"))
        .unwrap()
        .contains("f1 = 50000.0"));
    // the resolved scenario reruns to the same numbers
    let again = tmp("arm-again");
    let o = rsmc(&[
        "run",
        out.join("scenario.toml").to_str().unwrap(),
        "--out",
        again.to_str().unwrap(),
        "--no-plots",
    ]);
    assert!(o.status.success(), "{}", text(&o));
    assert_eq!(
        std::fs::read_to_string(out.join("trace.csv")).unwrap(),
        std::fs::read_to_string(again.join("trace.csv")).unwrap()
    );
    // a bad --set: exit 2, the file, the path, the value, the range; nothing written
    let bad = tmp("arm-bad");
    let o = rsmc(&[
        "run",
        &file,
        "--out",
        bad.to_str().unwrap(),
        "--set",
        "plant.payload.mass=-1",
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(
        text(&o).contains("planar-quintic.toml (--set): plant.payload.mass: -1; allowed: >= 0 kg"),
        "{}",
        text(&o)
    );
    assert!(!bad.exists());
    // its parameters
    let o = rsmc(&["params", &file]);
    assert!(o.status.success());
    assert!(
        text(&o).contains("joints[1].controller.lambda"),
        "{}",
        text(&o)
    );
}

#[test]
fn compare_on_arm_scenarios_tabulates_them_and_refuses_a_mix() {
    let out = tmp("arm-compare");
    let (a, b) = (
        scenario("arms/planar-quintic.toml"),
        scenario("arms/ur5-quintic-computed-torque.toml"),
    );
    let o = rsmc(&["compare", &a, &b, "--out", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", text(&o));
    let csv = std::fs::read_to_string(out.join("metrics.csv")).unwrap();
    assert_eq!(csv.lines().count(), 3, "{csv}");
    assert!(
        csv.contains("planar-quintic,rsmc,completed") && csv.contains(",computed_torque,completed"),
        "{csv}"
    );
    for f in [
        "metrics.md",
        "compare.png",
        "compare.svg",
        "runs/01-planar-quintic/trace.csv",
        "runs/02-ur5-quintic-computed-torque/metrics.json",
    ] {
        assert!(out.join(f).exists(), "{f}");
    }
    let o = rsmc(&[
        "compare",
        &a,
        &scenario("paper-step.toml"),
        "--out",
        tmp("arm-mix").to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(
        text(&o).contains("mixes arm scenarios and single-link scenarios"),
        "{}",
        text(&o)
    );
}

/// `rsmc check`: a requirement against the trace a run wrote — satisfied (exit 0) and violated
/// (exit 1) with the robustness a hand computation from the trace gives, a requirement in a
/// file, and bad requirements and traces named (exit 2).
#[test]
fn check_judges_a_requirement_on_a_trace() {
    let out = tmp("check");
    let o = rsmc(&[
        "run",
        &scenario("paper-step.toml"),
        "--out",
        out.to_str().unwrap(),
        "--no-plots",
    ]);
    assert!(o.status.success(), "{}", text(&o));
    let trace = out.join("trace.csv");
    let csv = std::fs::read_to_string(&trace).unwrap();
    let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    let ku = header.iter().position(|h| *h == "u").unwrap();
    let max_u = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').nth(ku).unwrap().parse::<f64>().unwrap().abs())
        .fold(0.0, f64::max);
    // always(abs(u) <= 50): the margin is 50 − max |u|
    let o = rsmc(&["check", "always(abs(u) <= 50)", trace.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    let t = text(&o);
    assert!(t.starts_with("satisfied: robustness "), "{t}");
    let rho: f64 = t["satisfied: robustness ".len()..]
        .split_whitespace()
        .next()
        .unwrap()
        .parse()
        .unwrap();
    assert!(
        (rho - (50.0 - max_u)).abs() <= 1e-6 * max_u,
        "{rho} vs {}",
        50.0 - max_u
    );
    // violated: exit 1
    let o = rsmc(&["check", "always(abs(u) <= 0.1)", trace.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    assert!(
        text(&o).starts_with("violated: robustness -"),
        "{}",
        text(&o)
    );
    // the requirement in a file, with a comment and a line break
    let spec = out.join("req.stl");
    std::fs::write(
        &spec,
        "# the paper's step\neventually[0,1.5](abs(e) <= 1e-3)\n and always(abs(u) <= 50)\n",
    )
    .unwrap();
    let o = rsmc(&["check", spec.to_str().unwrap(), trace.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    // bad requirements and traces: exit 2, named
    let o = rsmc(&["check", "always(abs(u) <= )", trace.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        text(&o).contains("column 18: `)`: expected a signal"),
        "{}",
        text(&o)
    );
    let o = rsmc(&[
        "check",
        "always[0,0.00015](u <= 1)",
        trace.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        text(&o).contains("not a whole number of sampling periods"),
        "{}",
        text(&o)
    );
    let bad = out.join("bad.csv");
    std::fs::write(&bad, "t,u\n0,1\n1,x\n").unwrap();
    let o = rsmc(&["check", "u <= 1", bad.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        text(&o).contains("bad.csv:3: column 2 (u): `x` is not a number"),
        "{}",
        text(&o)
    );
    std::fs::write(&bad, "time,u\n0,1\n").unwrap();
    let o = rsmc(&["check", "u <= 1", bad.to_str().unwrap()]);
    assert!(text(&o).contains("no `t` column"), "{}", text(&o));
}

#[test]
fn falsify_writes_a_counterexample_that_rsmc_run_reproduces() {
    let out = tmp("falsify");
    let file = root().join("studies/falsify/falsify-rsmc.toml");
    let o = rsmc(&[
        "falsify",
        file.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o));
    assert!(text(&o).contains("falsified after"), "{}", text(&o));
    for f in [
        "falsify.toml",
        "history.csv",
        "summary.md",
        "summary.json",
        "convergence.svg",
        "convergence.png",
        "counterexample.toml",
        "counterexample/trace.csv",
        "counterexample/response.png",
    ] {
        assert!(out.join(f).exists(), "{f}");
    }
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let lowest = summary["lowest_rho"].as_f64().unwrap();
    assert!(lowest < 0.0);
    // found on the batched kernel, reproduced on the scalar engine: equal to the kernel's
    // rounding (1e-9 rad, rsmc-sim's tests/batch.rs)
    let reproduced = summary["reproduced_rho"].as_f64().unwrap();
    assert!(
        (reproduced - lowest).abs() <= 1e-9,
        "{reproduced} vs {lowest}"
    );
    let evals = summary["evaluations"].as_u64().unwrap() as usize;
    assert_eq!(
        std::fs::read_to_string(out.join("history.csv"))
            .unwrap()
            .lines()
            .count(),
        evals + 1
    );
    // the counterexample, run by `rsmc run` and judged by `rsmc check`: violated
    let rerun = tmp("falsify-rerun");
    let o = rsmc(&[
        "run",
        out.join("counterexample.toml").to_str().unwrap(),
        "--out",
        rerun.to_str().unwrap(),
        "--no-plots",
    ]);
    assert!(o.status.success(), "{}", text(&o));
    let req = summary["requirement"].as_str().unwrap();
    let o = rsmc(&["check", req, rerun.join("trace.csv").to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    let t = text(&o);
    let rho: f64 = t["violated: robustness ".len()..]
        .split_whitespace()
        .next()
        .unwrap()
        .parse()
        .unwrap();
    // `rsmc check` prints 7 significant digits
    assert!(
        (rho - lowest).abs() <= 1e-6 * lowest.abs(),
        "{rho} vs {lowest}"
    );
    // a bad file: the field named, nothing written
    let bad = tmp("falsify-bad");
    std::fs::create_dir_all(&bad).unwrap();
    let f = bad.join("f.toml");
    let text_in = std::fs::read_to_string(&file)
        .unwrap()
        .replace("budget = 2000", "budget = 0")
        .replace(
            "../../scenarios",
            root().join("scenarios").to_str().unwrap(),
        );
    std::fs::write(&f, text_in).unwrap();
    let o = rsmc(&[
        "falsify",
        f.to_str().unwrap(),
        "--out",
        bad.join("out").to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("budget"), "{}", text(&o));
    assert!(!bad.join("out").exists());
}

#[test]
fn check_reads_an_npy_trace_as_its_csv() {
    let out = tmp("check-npy");
    let o = rsmc(&[
        "run",
        &scenario("paper-step.toml"),
        "--out",
        out.to_str().unwrap(),
        "--no-plots",
        "--set",
        "simulation.trace_format=both",
    ]);
    assert!(o.status.success(), "{}", text(&o));
    let spec = "always[2,10](abs(e) <= 2e-3) and always(abs(u) <= 20)";
    let csv = rsmc(&["check", spec, out.join("trace.csv").to_str().unwrap()]);
    let npy = rsmc(&["check", spec, out.join("trace.npy").to_str().unwrap()]);
    assert_eq!(csv.status.code(), Some(0), "{}", text(&csv));
    assert_eq!(npy.status.code(), Some(0), "{}", text(&npy));
    // the same verdict and robustness, the file named
    let (c, n) = (text(&csv), text(&npy));
    assert_eq!(c.replace("trace.csv", "trace.npy"), n);
    // a file that is not numpy: exit 2, named
    let bad = out.join("bad.npy");
    std::fs::write(&bad, b"t,e\n0,1\n").unwrap();
    let o = rsmc(&["check", spec, bad.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("not a .npy file"), "{}", text(&o));
}
