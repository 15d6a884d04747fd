//! `rsmc sweep` and `rsmc tune` through the binary: the files they promise, a runnable
//! best.toml, Ctrl-C keeping the best so far, bad files named.

use std::path::PathBuf;
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

fn bin() -> &'static str {
    env!("CARGO_BIN_EXE_rsmc")
}

fn tmp(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("rsmc-studies-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn rsmc(args: &[&str]) -> Output {
    Command::new(bin()).args(args).output().unwrap()
}

/// The binary with `args`, its output discarded, running in the background.
fn spawn_quiet(args: &[&str]) -> Child {
    Command::new(bin())
        .args(args)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap()
}

/// SIGINT to `child`: it must exit 130 within a second.
fn ctrl_c_stops_within_a_second(child: &mut Child) {
    let sent = Instant::now();
    // kill(2) itself, so that the second is the command's, not a `kill` process's start
    // SAFETY: kill(2) on our own child's pid; no memory is shared with the callee
    let rc = unsafe { libc::kill(child.id() as libc::pid_t, libc::SIGINT) };
    assert_eq!(rc, 0, "kill({}, SIGINT)", child.id());
    let code = child.wait().unwrap().code();
    assert!(
        sent.elapsed() < Duration::from_secs(1),
        "{:?}",
        sent.elapsed()
    );
    assert_eq!(code, Some(130));
}

fn text(o: &Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

const SHORT: &str =
    "[set]\nduration = 1.0\n\"simulation.dt\" = 1e-3\n\"simulation.metrics_tail\" = 0.5\n";

#[test]
fn sweeps_write_points_tables_and_figures() {
    let d = tmp("sweep");
    let two = d.join("two.toml");
    std::fs::write(
        &two,
        format!(
            "name = \"two\"\nscenario = \"builtin:paper-step\"\n[[axis]]\npath = \"controller.lambda\"\n\
             from = 5.0\nto = 50.0\nsteps = 4\nscale = \"log\"\n[[axis]]\npath = \"controller.mu\"\n\
             values = [1.0, 5.0, 20.0]\n{SHORT}"
        ),
    )
    .unwrap();
    let out = d.join("out2");
    let o = rsmc(&[
        "sweep",
        two.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o));
    let csv = std::fs::read_to_string(out.join("points.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1 + 12, "{csv}");
    assert!(csv.starts_with("case,controller.lambda,controller.mu,status,iae,"));
    for f in [
        "summary.md",
        "sweep.toml",
        "heat-iae.svg",
        "heat-iae.png",
        "heat-overshoot_pct.svg",
    ] {
        assert!(out.join(f).exists(), "{f}");
    }
    let one = d.join("one.toml");
    std::fs::write(
        &one,
        format!(
            "name = \"one\"\nscenario = \"builtin:paper-step\"\nmetrics = [\"iae\", \"g_floor_fraction\"]\n\
             [[case]]\nname = \"a\"\n[[case]]\nname = \"m2\"\nset = {{ \"plant.m\" = 2.0 }}\n\
             [[axis]]\npath = \"controller.rbf.nodes\"\nvalues = [3, 7]\n{SHORT}"
        ),
    )
    .unwrap();
    let out = d.join("out1");
    let o = rsmc(&[
        "sweep",
        one.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o));
    assert!(out.join("sweep.svg").exists() && out.join("sweep.png").exists());
    let md = std::fs::read_to_string(out.join("summary.md")).unwrap();
    assert!(md.contains("| `controller.rbf.nodes` | a | m2 |"), "{md}");
    // a bad axis value is named, nothing is written
    let bad = d.join("bad.toml");
    std::fs::write(
        &bad,
        "name = \"b\"\nscenario = \"builtin:paper-step\"\n[[axis]]\npath = \"controller.rbf.nodes\"\nvalues = [4]\n",
    )
    .unwrap();
    let out = d.join("outbad");
    let o = rsmc(&[
        "sweep",
        bad.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(
        text(&o).contains("axis[0].values[0]: controller.rbf.nodes"),
        "{}",
        text(&o)
    );
    assert!(!out.exists());
    let _ = std::fs::remove_dir_all(&d);
}

fn tune_file(d: &std::path::Path, method: &str, generations: usize) -> PathBuf {
    let p = d.join(format!("tune-{method}.toml"));
    std::fs::write(
        &p,
        format!(
            "name = \"t\"\nscenario = \"builtin:paper-step\"\nmethod = \"{method}\"\npopulation = 8\n\
             generations = {generations}\ncompare = [\"builtin:paper-sine\"]\n\
             [[param]]\npath = \"controller.lambda\"\nlow = 2.0\nhigh = 200.0\nscale = \"log\"\n\
             [objective]\niae = 1.0\n[constraints]\novershoot_pct = {{ max = 2.0 }}\n\
             [holdout]\nsamples = 4\nseed = 9\n[holdout.vary.\"plant.m\"]\ndist = \"uniform\"\nlow = 0.8\nhigh = 2.0\n{SHORT}"
        ),
    )
    .unwrap();
    p
}

#[test]
fn tuning_writes_a_runnable_best_scenario_and_its_history() {
    let d = tmp("tune");
    let f = tune_file(&d, "nelder_mead", 8);
    let out = d.join("out");
    let o = rsmc(&["tune", f.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", text(&o));
    for f in [
        "tune.toml",
        "history.csv",
        "best.toml",
        "convergence.svg",
        "convergence.png",
        "summary.md",
    ] {
        assert!(out.join(f).exists(), "{f}");
    }
    let md = std::fs::read_to_string(out.join("summary.md")).unwrap();
    assert!(
        md.contains("held out (4 plants)") && md.contains("paper-sine"),
        "{md}"
    );
    // best.toml is a scenario `rsmc run` takes, with the best λ of the history
    let run = d.join("run");
    let o = rsmc(&[
        "run",
        out.join("best.toml").to_str().unwrap(),
        "--out",
        run.to_str().unwrap(),
        "--no-plots",
    ]);
    assert!(o.status.success(), "{}", text(&o));
    let best = rsmc_sim::Scenario::from_file(&out.join("best.toml")).unwrap();
    let hist = std::fs::read_to_string(out.join("history.csv")).unwrap();
    let lowest = hist
        .lines()
        .skip(1)
        .map(|l| {
            let c: Vec<&str> = l.split(',').collect();
            (c[3].parse::<f64>().unwrap(), c[2].parse::<f64>().unwrap())
        })
        .min_by(|a, b| a.0.total_cmp(&b.0))
        .unwrap();
    assert_eq!(
        best.get("controller.lambda").unwrap(),
        rsmc_sim::Value::Float(lowest.1)
    );
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn ctrl_c_keeps_the_best_so_far() {
    let d = tmp("tune-int");
    // particle swarm runs its whole budget (CMA-ES stops itself once it has converged)
    let f = tune_file(&d, "particle_swarm", 100_000);
    let out = d.join("out");
    let mut child = spawn_quiet(&["tune", f.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    std::thread::sleep(Duration::from_millis(1500));
    ctrl_c_stops_within_a_second(&mut child);
    assert!(out.join("best.toml").exists() && out.join("history.csv").exists());
    let hist = std::fs::read_to_string(out.join("history.csv")).unwrap();
    assert!(hist.lines().count() > 10, "{hist}");
    let _ = std::fs::remove_dir_all(&d);
}

/// Ctrl-C in a sweep keeps the finished points (exit 130 within a second, no summary, no
/// temporaries), and the same command resumes: the finished chunks are read back, the rest
/// run, and points.csv equals that of an uninterrupted sweep byte for byte.
#[test]
fn ctrl_c_keeps_a_sweep_s_points_and_the_same_command_resumes() {
    let d = tmp("sweep-int");
    // 3 600 one-second points, in chunks of 256
    let f = d.join("big.toml");
    std::fs::write(
        &f,
        format!(
            "name = \"big\"\nscenario = \"builtin:paper-step\"\n[[axis]]\npath = \"controller.lambda\"\n\
             from = 5.0\nto = 50.0\nsteps = 60\n[[axis]]\npath = \"controller.mu\"\n\
             from = 1.0\nto = 20.0\nsteps = 60\n{SHORT}"
        ),
    )
    .unwrap();
    let reference = d.join("reference");
    let o = rsmc(&[
        "sweep",
        f.to_str().unwrap(),
        "--out",
        reference.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o));

    let out = d.join("out");
    let mut child = spawn_quiet(&["sweep", f.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    // the signal once the first chunk is on record
    let waited = Instant::now();
    while !std::fs::read_to_string(out.join("manifest.json"))
        .unwrap_or_default()
        .contains("\"completed\"")
    {
        assert!(
            waited.elapsed() < Duration::from_secs(60),
            "no chunk finished"
        );
        std::thread::sleep(Duration::from_millis(5));
    }
    ctrl_c_stops_within_a_second(&mut child);
    let csv = std::fs::read_to_string(out.join("points.csv")).unwrap();
    let rows = csv.lines().count() - 1;
    assert!(rows > 0 && rows < 3600, "{rows} points kept");
    assert!(
        csv.lines().skip(1).all(|l| !l.contains(",interrupted,")),
        "only finished points are kept"
    );
    let manifest = std::fs::read_to_string(out.join("manifest.json")).unwrap();
    assert!(manifest.contains("\"interrupted\": true"), "{manifest}");
    assert!(
        !out.join("summary.md").exists(),
        "no summary of a partial sweep"
    );
    for e in std::fs::read_dir(&out).unwrap() {
        let name = e.unwrap().file_name().to_string_lossy().to_string();
        assert!(!name.contains(".tmp-"), "temporary left: {name}");
    }
    // the same command goes on from there
    let o = rsmc(&["sweep", f.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", text(&o));
    assert!(text(&o).contains("kept from before"), "{}", text(&o));
    assert_eq!(
        std::fs::read_to_string(out.join("points.csv")).unwrap(),
        std::fs::read_to_string(reference.join("points.csv")).unwrap()
    );
    assert!(out.join("summary.md").exists());
    // another sweep is not mixed in: a changed file needs --force
    std::fs::write(
        &f,
        std::fs::read_to_string(&f)
            .unwrap()
            .replace("steps = 60", "steps = 2"),
    )
    .unwrap();
    let o = rsmc(&["sweep", f.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(4), "{}", text(&o));
    assert!(text(&o).contains("--force"), "{}", text(&o));
    let _ = std::fs::remove_dir_all(&d);
}

/// Studies on an arm scenario through the binary: a Monte Carlo study's files with the arm's
/// metrics (a per-joint one as a file name without brackets or dots), and a sweep's heat-map.
#[test]
fn arm_studies_write_their_files() {
    let d = tmp("arm");
    let base = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../scenarios/arms/planar-quintic.toml")
        .canonicalize()
        .unwrap();
    let set = "[set]\nduration = 1.0\n\"simulation.substeps\" = 2\n\"simulation.metrics_tail\" = 0.5\n\"reference.t0\" = 0.1\n\"reference.duration\" = 0.6\n";
    let mc = d.join("mc.toml");
    std::fs::write(
        &mc,
        format!(
            "name = \"amc\"\nscenario = \"{}\"\nsamples = 8\nseed = 1\n{set}[vary.\"disturbance.torque[1]\"]\ndist = \"uniform\"\nlow = -2.0\nhigh = 2.0\n[pass]\n\"joints[1].max_e_tail\" = {{ max = 5e-3 }}\n",
            base.display()
        ),
    )
    .unwrap();
    let out = d.join("mc-out");
    let o = rsmc(&[
        "montecarlo",
        mc.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o));
    let samples = std::fs::read_to_string(out.join("samples.csv")).unwrap();
    let header = samples.lines().next().unwrap();
    assert!(header.contains("disturbance.torque[1]") && header.contains("joints[1].max_e_tail"));
    assert_eq!(samples.lines().count(), 1 + 8);
    assert!(out.join("hist-joints1-max_e_tail.png").exists());
    assert!(out.join("hist-iae_sum.svg").exists() && out.join("report.html").exists());
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["samples"], 8);
    assert_eq!(summary["completed"], 8);
    // base.toml beside the results is the arm scenario as run: the directory reads back
    assert!(std::fs::read_to_string(out.join("base.toml"))
        .unwrap()
        .contains("[arm]"));
    let sw = d.join("sw.toml");
    std::fs::write(
        &sw,
        format!(
            "name = \"asw\"\nscenario = \"{}\"\nmetrics = [\"joints[0].iae\"]\n{set}[[axis]]\npath = \"joints[1].controller.m0\"\nvalues = [3.0, 50.0]\n[[axis]]\npath = \"plant.payload.mass\"\nvalues = [0.0, 2.0]\n",
            base.display()
        ),
    )
    .unwrap();
    let out = d.join("sw-out");
    let o = rsmc(&[
        "sweep",
        sw.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o));
    assert!(out.join("heat-joints0-iae.png").exists());
    assert!(
        !out.join("parts").exists(),
        "parts/ is removed once points.csv holds them all"
    );
    let _ = std::fs::remove_dir_all(&d);
}
