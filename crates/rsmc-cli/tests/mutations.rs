//! Every numeric field of every shipped scenario, mutated to each of −1, 0, NaN, ∞, ±1e308, a
//! string and an array, through the real binary: each run ends within 10 s with exit 0
//! (completed), 2 (refused: the message names the field's dotted path) or 3 (a numerical
//! failure: `metrics.json` says `"status": "failed"`), and never with a panic (issue 19).
//!
//! The scenarios are read from `scenarios/`, so a newly shipped one is covered without
//! editing this file. Every field but `duration` is mutated on a copy cut to 2.5 s: the
//! property under test does not depend on the length (the only timed event in a shipped
//! scenario is the reference's step at `t0 = 0`, and every `metrics_tail` is 2 s), and a run
//! that completes — the simulation, its trace and six plots, in the debug build — costs a
//! quarter as much. (Ten hours of `soak-10h.toml` per mutation would take days; ten seconds
//! of every scenario made this test 80 s of the suite's 200.)

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;
use std::time::{Duration, Instant};

use toml::{Table, Value};

const LIMIT: Duration = Duration::from_secs(10);
/// Longer base scenarios are cut to this many seconds (see the module's doc).
const LONGEST: f64 = 2.5;

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// Dotted paths of the numeric leaves (numbers and arrays of numbers) of `t`.
fn numeric_paths(t: &Table, prefix: &str, out: &mut Vec<String>) {
    for (k, v) in t {
        let path = if prefix.is_empty() {
            k.clone()
        } else {
            format!("{prefix}.{k}")
        };
        match v {
            Value::Integer(_) | Value::Float(_) => out.push(path),
            Value::Array(a) if a.iter().all(|x| x.is_integer() || x.is_float()) => out.push(path),
            Value::Table(sub) => numeric_paths(sub, &path, out),
            _ => {}
        }
    }
}

fn set(t: &mut Table, path: &str, v: Value) {
    let mut keys: Vec<&str> = path.split('.').collect();
    let last = keys.pop().unwrap();
    let mut cur = t;
    for k in keys {
        cur = cur.get_mut(k).unwrap().as_table_mut().unwrap();
    }
    cur.insert(last.to_string(), v);
}

fn mutations(original: &Value) -> Vec<(&'static str, Value)> {
    let int = original.is_integer();
    vec![
        (
            "-1",
            if int {
                Value::Integer(-1)
            } else {
                Value::Float(-1.0)
            },
        ),
        (
            "0",
            if int {
                Value::Integer(0)
            } else {
                Value::Float(0.0)
            },
        ),
        ("nan", Value::Float(f64::NAN)),
        ("inf", Value::Float(f64::INFINITY)),
        ("1e308", Value::Float(1e308)),
        ("-1e308", Value::Float(-1e308)),
        ("a string", Value::String("x".into())),
        (
            "an array",
            Value::Array(vec![Value::Float(1.0), Value::Float(2.0)]),
        ),
    ]
}

fn get<'a>(t: &'a Table, path: &str) -> &'a Value {
    let mut keys = path.split('.').peekable();
    let mut cur = t;
    loop {
        let k = keys.next().unwrap();
        let v = &cur[k];
        if keys.peek().is_none() {
            return v;
        }
        cur = v.as_table().unwrap();
    }
}

struct Case {
    file: String,
    path: String,
    what: &'static str,
    text: String,
}

fn cases() -> Vec<Case> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(repo().join("scenarios"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    files.sort();
    assert!(files.len() >= 10, "the shipped scenarios: {files:?}");
    let mut out = Vec::new();
    for f in files {
        let base: Table = toml::from_str(&std::fs::read_to_string(&f).unwrap()).unwrap();
        let mut paths = Vec::new();
        numeric_paths(&base, "", &mut paths);
        assert!(!paths.is_empty());
        let name = f.file_name().unwrap().to_string_lossy().to_string();
        for path in paths {
            let mut start = base.clone();
            if path != "duration" && base["duration"].as_float().unwrap_or(0.0) > LONGEST {
                set(&mut start, "duration", Value::Float(LONGEST));
            }
            for (what, v) in mutations(get(&base, &path)) {
                let mut t = start.clone();
                set(&mut t, &path, v);
                out.push(Case {
                    file: name.clone(),
                    path: path.clone(),
                    what,
                    text: toml::to_string(&t).unwrap(),
                });
            }
        }
    }
    out
}

/// Runs one case; `Err` says what went wrong.
fn check(c: &Case, dir: &Path) -> Result<(), String> {
    let _ = std::fs::remove_dir_all(dir);
    std::fs::create_dir_all(dir).unwrap();
    let file = dir.join("mutated.toml");
    std::fs::write(&file, &c.text).unwrap();
    let out = dir.join("out");
    let started = Instant::now();
    let mut child = Command::new(env!("CARGO_BIN_EXE_rsmc"))
        .args([
            "run",
            file.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ])
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        if started.elapsed() > LIMIT {
            let _ = child.kill();
            let _ = child.wait();
            return Err(format!("still running after {LIMIT:?}"));
        }
        std::thread::sleep(Duration::from_millis(5));
    };
    let stderr = {
        use std::io::Read;
        let mut s = String::new();
        child.stderr.take().unwrap().read_to_string(&mut s).unwrap();
        s
    };
    if stderr.contains("panicked") {
        return Err(format!("panicked: {stderr}"));
    }
    match status.code() {
        Some(0) => Ok(()),
        Some(2) => {
            if stderr.contains(&c.path) {
                Ok(())
            } else {
                Err(format!("refused without naming {}: {stderr}", c.path))
            }
        }
        Some(3) => {
            let m = std::fs::read_to_string(out.join("metrics.json"))
                .map_err(|e| format!("exit 3 without metrics.json: {e}"))?;
            if m.contains("\"status\": \"failed\"") {
                Ok(())
            } else {
                Err(format!("exit 3, metrics.json not failed: {m}"))
            }
        }
        other => Err(format!("exit {other:?}: {stderr}")),
    }
}

#[test]
fn every_numeric_field_of_every_shipped_scenario_survives_mutation() {
    let cases = cases();
    let next = AtomicUsize::new(0);
    let failures = Mutex::new(Vec::new());
    let counts = Mutex::new([0usize; 1]);
    let root = std::env::temp_dir().join(format!("rsmc-mutations-{}", std::process::id()));
    std::thread::scope(|s| {
        for w in 0..2 {
            let (cases, next, failures, counts, root) = (&cases, &next, &failures, &counts, &root);
            s.spawn(move || loop {
                let i = next.fetch_add(1, Ordering::Relaxed);
                let Some(c) = cases.get(i) else { break };
                if let Err(e) = check(c, &root.join(format!("w{w}"))) {
                    failures
                        .lock()
                        .unwrap()
                        .push(format!("{} {} = {}: {e}", c.file, c.path, c.what));
                }
                counts.lock().unwrap()[0] += 1;
            });
        }
    });
    let _ = std::fs::remove_dir_all(&root);
    let failures = failures.into_inner().unwrap();
    assert_eq!(counts.into_inner().unwrap()[0], cases.len());
    assert!(
        failures.is_empty(),
        "{} of {} mutated runs misbehaved:\n{}",
        failures.len(),
        cases.len(),
        failures.join("\n")
    );
}
