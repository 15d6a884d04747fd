//! Numerical failures and interruption, through the real binary: a diverging run is stopped,
//! named and written; a multi-run command records it and goes on; Ctrl-C leaves complete files
//! (or none) and a manifest of what finished.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

fn bin() -> &'static str {
    env!("CARGO_BIN_EXE_rsmc")
}

fn tmp(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("rsmc-rel-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

const UNSTABLE: &str = r#"
name = "unstable-pid"
description = "a PID far too aggressive for a 10 ms controller period: diverges"
duration = 5.0
[reference]
kind = "step"
[controller]
kind = "pid"
kp = 5000.0
ki = 0.0
kd = 0.0
[simulation]
mode = "sampled"
dt = 0.01
state_bound = 100.0
output_every = 1
"#;

fn scenario(dir: &Path, name: &str, text: &str) -> String {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p.display().to_string()
}

fn json(p: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(p).unwrap())
        .unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

/// No temporary file anywhere below `dir`, and every JSON file parses.
fn all_files_complete(dir: &Path) {
    for entry in std::fs::read_dir(dir).unwrap() {
        let p = entry.unwrap().path();
        let name = p.file_name().unwrap().to_string_lossy().to_string();
        assert!(
            !name.contains(".tmp-"),
            "temporary file left: {}",
            p.display()
        );
        if p.is_dir() {
            all_files_complete(&p);
        } else if name.ends_with(".json") {
            json(&p);
        }
    }
}

#[test]
fn diverging_run_is_stopped_named_and_written() {
    let d = tmp("diverge");
    let sc = scenario(&d, "unstable.toml", UNSTABLE);
    let out = d.join("out");
    let o = Command::new(bin())
        .args(["run", &sc, "--out", out.to_str().unwrap(), "--no-plots"])
        .output()
        .unwrap();
    assert_eq!(
        o.status.code(),
        Some(3),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let m = json(&out.join("metrics.json"));
    assert_eq!(m["status"], "failed");
    let failure = m["failure"].as_str().unwrap();
    assert!(
        failure.starts_with("at t = ")
            && (failure.contains("|q| = ") || failure.contains("|q_dot| = "))
            && failure.contains("exceeded state_bound = 1.000e2"),
        "{failure}"
    );
    // the trace is written up to the failure
    let trace = std::fs::read_to_string(out.join("trace.csv")).unwrap();
    let rows = trace.lines().count() - 1;
    assert!(rows > 1 && rows < 500, "{rows} rows: the run stopped early");
    let manifest = json(&out.join("manifest.json"));
    assert_eq!(manifest["units"][0]["status"], "failed");
    all_files_complete(&out);
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn compare_records_a_failure_and_finishes_the_rest() {
    let d = tmp("cmp-fail");
    let bad = scenario(&d, "unstable.toml", UNSTABLE);
    let good = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../scenarios/paper-step-smc.toml")
        .display()
        .to_string();
    let out = d.join("out");
    let o = Command::new(bin())
        .args(["compare", &bad, &good, "--out", out.to_str().unwrap()])
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&o.stdout);
    assert_eq!(o.status.code(), Some(3), "{text}");
    assert!(text.contains("2 run(s), 1 failed"), "{text}");
    let csv = std::fs::read_to_string(out.join("metrics.csv")).unwrap();
    assert!(csv.contains("unstable-pid,PID,failed"), "{csv}");
    assert!(csv.contains("paper-step-smc,SMC,completed"), "{csv}");
    assert!(out.join("compare.png").is_file());
    let m = json(&out.join("manifest.json"));
    assert_eq!(m["complete"], true);
    assert_eq!(m["units"].as_array().unwrap().len(), 2);
    let _ = std::fs::remove_dir_all(&d);
}

fn interrupt(child: &std::process::Child) {
    signal(child, libc::SIGINT);
}

fn wait(child: &mut std::process::Child, limit: Duration) -> i32 {
    let start = Instant::now();
    loop {
        if let Some(s) = child.try_wait().unwrap() {
            return s.code().unwrap_or(-1);
        }
        assert!(
            start.elapsed() < limit,
            "the command did not stop after Ctrl-C"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
}

#[test]
fn ctrl_c_stops_a_long_run_and_keeps_its_trace() {
    let d = tmp("int-run");
    let long = scenario(
        &d,
        "long.toml",
        "name = \"long\"\nduration = 3600.0\n[reference]\nkind = \"sine\"\n[controller]\n[simulation]\noutput_every = 1000\n",
    );
    let out = d.join("out");
    let mut child = Command::new(bin())
        .args(["run", &long, "--out", out.to_str().unwrap(), "--no-plots"])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    std::thread::sleep(Duration::from_millis(700));
    interrupt(&child);
    assert_eq!(wait(&mut child, Duration::from_secs(60)), 130);
    let m = json(&out.join("metrics.json"));
    assert_eq!(m["status"], "interrupted");
    let trace = std::fs::read_to_string(out.join("trace.csv")).unwrap();
    assert!(trace.ends_with('\n') && trace.lines().count() > 2);
    assert_eq!(json(&out.join("manifest.json"))["interrupted"], true);
    all_files_complete(&out);
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn ctrl_c_between_runs_leaves_complete_files_and_a_manifest() {
    let d = tmp("int-cmp");
    let text = "name = \"NAME\"\nduration = 60.0\n[reference]\nkind = \"step\"\n[controller]\nkind = \"smc\"\n[simulation]\noutput_every = 100\n";
    let files: Vec<String> = (0..8)
        .map(|i| {
            scenario(
                &d,
                &format!("s{i}.toml"),
                &text.replace("NAME", &format!("s{i}")),
            )
        })
        .collect();
    let out = d.join("out");
    let mut args = vec!["compare".to_string()];
    args.extend(files);
    args.extend(["--out".to_string(), out.display().to_string()]);
    let mut child = Command::new(bin())
        .args(&args)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    // wait until the first run is on disk, then interrupt
    let first = out.join("runs/01-s0/metrics.json");
    let start = Instant::now();
    while !first.exists() {
        assert!(
            start.elapsed() < Duration::from_secs(120),
            "first run never finished"
        );
        std::thread::sleep(Duration::from_millis(10));
    }
    interrupt(&child);
    let code = wait(&mut child, Duration::from_secs(60));
    let m = json(&out.join("manifest.json"));
    if code == 130 {
        assert_eq!(m["interrupted"], true);
        assert_eq!(m["complete"], false);
        let units = m["units"].as_array().unwrap();
        assert!(!units.is_empty() && units.len() <= 8);
        // every recorded unit has its files
        for u in units {
            let dir = out.join("runs").join(u["name"].as_str().unwrap());
            assert!(dir.join("trace.csv").is_file() && dir.join("metrics.json").is_file());
        }
        assert!(
            !out.join("metrics.csv").exists(),
            "no summary for an interrupted comparison"
        );
    } else {
        // the machine was fast enough to finish first: then everything is there
        assert_eq!(code, 0);
        assert_eq!(m["complete"], true);
    }
    all_files_complete(&out);
    let _ = std::fs::remove_dir_all(&d);
}

/// A scenario that starts absurdly far out (q0 = 1e308, or a reference of 1e308) fails at
/// once, rightly; drawing its plots used to hang for more than ten minutes inside the axis
/// tick search. Now non-drawable values are left out of the axes (and the caption says so),
/// and the command finishes at once with exit code 3.
#[test]
fn absurd_values_do_not_hang_the_plots() {
    let d = tmp("absurd");
    for (tag, extra) in [
        ("q0", "[plant]\nq0 = 1e308\n[reference]\nkind = \"step\"\n"),
        ("amp", "[reference]\nkind = \"step\"\namplitude = 1e308\n"),
        ("offset", "[reference]\nkind = \"sine\"\noffset = 1e308\n"),
    ] {
        let sc = scenario(
            &d,
            &format!("{tag}.toml"),
            &format!("name = \"{tag}\"\nduration = 1.0\n{extra}[controller]\n"),
        );
        let out = d.join(tag);
        let mut child = Command::new(bin())
            .args(["run", &sc, "--out", out.to_str().unwrap()])
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap();
        let start = Instant::now();
        let code = loop {
            if let Some(s) = child.try_wait().unwrap() {
                break s.code().unwrap_or(-1);
            }
            if start.elapsed() > Duration::from_secs(60) {
                let _ = child.kill();
                panic!("{tag}: rsmc run did not finish in 60 s");
            }
            std::thread::sleep(Duration::from_millis(20));
        };
        assert_eq!(code, 3, "{tag}: a numerical failure");
        for f in ["response.svg", "control.svg", "metrics.json", "trace.csv"] {
            assert!(out.join(f).is_file(), "{tag}: {f}");
        }
        all_files_complete(&out);
    }
    let _ = std::fs::remove_dir_all(&d);
}

/// Sends `sig` with kill(2): the stop is timed from the signal itself, not from the start of a
/// `kill` process.
fn signal(child: &std::process::Child, sig: libc::c_int) {
    // SAFETY: kill(2) on our own child's pid; no memory is shared with the callee
    let rc = unsafe { libc::kill(child.id() as libc::pid_t, sig) };
    assert_eq!(rc, 0, "kill({}, {sig})", child.id());
}

/// Every phase of every long command honours SIGTERM and SIGINT within a second: the signal
/// is sent at a spread of moments (during the runs, the figures, the report) and each time the
/// process is gone within a second, with exit code 130 (or 0 when it had already finished),
/// complete files and no temporaries.
#[test]
fn sigterm_and_sigint_stop_every_phase_within_a_second() {
    let d = tmp("phases");
    // a run whose plots are heavy (a 200 000-point trace), so that the plotting phase lasts
    let heavy = scenario(
        &d,
        "heavy.toml",
        "name = \"heavy\"\nduration = 20.0\n[reference]\nkind = \"sine\"\n[controller]\n[simulation]\noutput_every = 1\n",
    );
    let study = d.join("study.toml");
    std::fs::write(
        &study,
        format!(
            "name = \"sig\"\nscenario = \"{}\"\nsamples = 40000\n[set]\nduration = 1.0\n\"simulation.dt\" = 1e-3\n\"simulation.metrics_tail\" = 0.2\n[vary.\"plant.m\"]\ndist = \"uniform\"\nlow = 0.8\nhigh = 2.0\n",
            Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("../../scenarios/paper-step.toml")
                .display()
        ),
    )
    .unwrap();
    // a soak of two variants for half an hour each (minutes of work in the debug build)
    let soak = d.join("soak.toml");
    std::fs::write(
        &soak,
        "name = \"sig\"\nhours = 0.5\n[set]\n\"simulation.dt\" = 1e-3\n[[variant]]\nname = \"a\"\nscenario = \"builtin:paper-step\"\n[[variant]]\nname = \"b\"\nscenario = \"builtin:robust-step\"\n",
    )
    .unwrap();
    let commands: Vec<Vec<String>> = vec![
        vec!["soak".into(), soak.display().to_string()],
        vec!["reproduce".into()],
        vec!["run".into(), heavy.clone()],
        vec!["compare".into(), heavy.clone(), heavy.clone()],
        vec!["montecarlo".into(), study.display().to_string()],
        // the adaptive (DOP853) reference solver: 200 s of the paper's step, ~3 s of solving
        vec![
            "run".into(),
            Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("../../scenarios/paper-step-adaptive.toml")
                .display()
                .to_string(),
            "--set".into(),
            "duration=200".into(),
        ],
    ];
    // the arm loop (the UR5, 30 s) and a Monte Carlo study of the planar arm (200 samples)
    let repo = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let commands: Vec<Vec<String>> = commands
        .into_iter()
        .chain([
            vec![
                "run".into(),
                repo.join("scenarios/arms/ur5-quintic.toml")
                    .display()
                    .to_string(),
                "--set".into(),
                "duration=30".into(),
            ],
            vec![
                "montecarlo".into(),
                repo.join("studies/arms/mc-planar-rsmc.toml")
                    .display()
                    .to_string(),
            ],
        ])
        .collect();
    // a falsification that spends a large budget (uniform random on the robust preset)
    let falsify = d.join("falsify.toml");
    std::fs::write(
        &falsify,
        std::fs::read_to_string(repo.join("studies/falsify/falsify-robust.toml"))
            .unwrap()
            .replace(
                "../../scenarios",
                &repo.join("scenarios").display().to_string(),
            )
            .replace(
                "method = \"cmaes\"",
                "method = \"random\"\nstop_at_falsified = false",
            )
            .replace("budget = 2000", "budget = 100000"),
    )
    .unwrap();
    let mut commands = commands;
    commands.push(vec!["falsify".into(), falsify.display().to_string()]);
    let mut worst = Duration::ZERO;
    let mut interrupted = 0;
    for (ci, args) in commands.iter().enumerate() {
        for (k, delay_ms) in [30u64, 120, 300, 600, 1000, 1600, 2500].iter().enumerate() {
            let (sig, name) = if k % 2 == 0 {
                (libc::SIGTERM, "SIGTERM")
            } else {
                (libc::SIGINT, "SIGINT")
            };
            let out = d.join(format!("out-{ci}-{k}"));
            let mut full = args.clone();
            full.extend(["--out".into(), out.display().to_string()]);
            // the command's stderr is kept beside its output, and shown when a stop is slow
            let err = d.join(format!("stderr-{ci}-{k}"));
            let mut child = Command::new(bin())
                .args(&full)
                .stdout(Stdio::null())
                .stderr(std::fs::File::create(&err).unwrap())
                .spawn()
                .unwrap();
            std::thread::sleep(Duration::from_millis(*delay_ms));
            let sent = Instant::now();
            let already = child.try_wait().unwrap();
            if already.is_none() {
                signal(&child, sig);
            }
            let code = loop {
                if let Some(s) = child.try_wait().unwrap() {
                    break s.code().unwrap_or(-1);
                }
                assert!(
                    sent.elapsed() < Duration::from_secs(5),
                    "{full:?}: still running 5 s after {name}"
                );
                std::thread::sleep(Duration::from_millis(1));
            };
            if already.is_none() {
                let took = sent.elapsed();
                worst = worst.max(took);
                assert!(
                    took < Duration::from_millis(1000),
                    "{full:?}: {name} after {delay_ms} ms took {took:?} to stop (exit {code}); \
                     its stderr:\n{}",
                    std::fs::read_to_string(&err).unwrap_or_default()
                );
                assert!(
                    code == 130 || code == 0,
                    "{full:?}: {name} after {delay_ms} ms: exit {code}"
                );
                interrupted += (code == 130) as usize;
            }
            if out.exists() {
                all_files_complete(&out);
            }
        }
    }
    eprintln!("{interrupted} commands interrupted; slowest stop {worst:?}");
    assert!(interrupted >= 10, "the signals reached running commands");
    let _ = std::fs::remove_dir_all(&d);
}

/// The adaptive (DOP853) reference solver ends a run it cannot resolve with a numerical
/// failure — exit 3, `metrics.json` failed with the time and the reason — in well under a
/// second, for each of its three guards (issue 19: `plant.m = 1e308` used to run for ever).
#[test]
fn the_adaptive_solver_ends_what_it_cannot_resolve() {
    let d = tmp("adaptive-guards");
    let file =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/paper-step-adaptive.toml");
    let cases = [
        ("plant.m=1e308", "q̈ is not finite at the initial state"),
        ("plant.l=1e308", "q̈ is not finite at the initial state"),
        ("simulation.smooth_eps=1e-12", "step budget exhausted"),
        ("controller.observer.k1=1e12", "fell below its floor"),
    ];
    for (i, (set, reason)) in cases.iter().enumerate() {
        let out = d.join(format!("out{i}"));
        let started = Instant::now();
        let status = Command::new(bin())
            .args([
                "run",
                file.to_str().unwrap(),
                "--set",
                set,
                "--no-plots",
                "--out",
            ])
            .arg(&out)
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .status()
            .unwrap();
        assert!(
            started.elapsed() < Duration::from_secs(10),
            "{set}: too slow"
        );
        assert_eq!(status.code(), Some(3), "{set}");
        let m = json(&out.join("metrics.json"));
        assert_eq!(m["status"], "failed", "{set}");
        let failure = m["failure"].as_str().unwrap();
        assert!(failure.starts_with("at t = "), "{set}: {failure}");
        assert!(!failure.contains("NaN"), "{set}: {failure}");
        assert!(failure.contains(reason), "{set}: {failure}");
    }
    let _ = std::fs::remove_dir_all(&d);
}

/// A reader that stops reading (`rsmc params | head -1`, a harness that closed its pipe) gets
/// no panic: the output is dropped and the command ends normally. The pipe's reading end is
/// closed before the command starts, so every write meets a broken pipe.
#[test]
fn a_closed_stdout_is_no_panic() {
    for args in [&["params"][..], &["params", "--json"], &["run", "--help"]] {
        let (reader, writer) = std::io::pipe().unwrap();
        drop(reader);
        let out = Command::new(bin())
            .args(args)
            .stdout(writer)
            .stderr(Stdio::piped())
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(!stderr.contains("panicked"), "{args:?}: {stderr}");
        assert_ne!(out.status.code(), Some(101), "{args:?}: {stderr}");
    }
}
