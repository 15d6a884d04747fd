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
    let ok = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap()
        .success();
    assert!(ok, "kill -INT");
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
