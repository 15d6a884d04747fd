//! `rsmc montecarlo` and `rsmc merge` through the binary: reproducible to the bit for 1 and 2
//! threads and for any sharding (the merge writes exactly the unsharded files), Ctrl-C keeps
//! the finished chunks and the same command resumes, bad studies are named.

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

fn bin() -> &'static str {
    env!("CARGO_BIN_EXE_rsmc")
}

fn tmp(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("rsmc-mc-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn scenarios() -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../scenarios/paper-step.toml")
        .display()
        .to_string()
}

/// A small study: 1-s runs at dt = 1e-3 of the paper's step case, four varied paths.
fn study(dir: &Path, samples: u64) -> PathBuf {
    let p = dir.join("study.toml");
    std::fs::write(
        &p,
        format!(
            r#"name = "mc-test"
scenario = "{}"
samples = {samples}
seed = 7
[set]
duration = 1.0
"simulation.dt" = 1e-3
"simulation.metrics_tail" = 0.2
[vary."plant.m"]
dist = "uniform"
low = 0.8
high = 2.0
[vary."plant.J"]
dist = "normal"
mean = 0.5
std = 0.05
low = 0.35
high = 0.65
[vary."sensor.noise_std"]
dist = "log_normal"
median = 1e-4
sigma = 0.5
high = 1e-3
[vary."controller.observer.k1"]
dist = "log_uniform"
low = 200.0
high = 800.0
[pass]
settling_time_s = {{ max = 0.9 }}
overshoot_pct = {{ max = 2.0 }}
"#,
            scenarios()
        ),
    )
    .unwrap();
    p
}

fn rsmc(args: &[&str], threads: &str) -> Output {
    Command::new(bin())
        .args(args)
        .env("RAYON_NUM_THREADS", threads)
        .output()
        .unwrap()
}

fn text(o: &Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

/// Every file of `a` (but the manifest) has the same bytes in `b`, and no other file is there.
fn same_files(a: &Path, b: &Path) {
    let list = |d: &Path| {
        let mut v: Vec<String> = std::fs::read_dir(d)
            .unwrap()
            .map(|e| e.unwrap().file_name().into_string().unwrap())
            .filter(|n| n != "manifest.json")
            .collect();
        v.sort();
        v
    };
    assert_eq!(list(a), list(b), "{} vs {}", a.display(), b.display());
    for f in list(a) {
        let (x, y) = (
            std::fs::read(a.join(&f)).unwrap(),
            std::fs::read(b.join(&f)).unwrap(),
        );
        assert!(
            x == y,
            "{f} differs between {} and {}",
            a.display(),
            b.display()
        );
    }
}

#[test]
fn reproducible_for_threads_and_shards_and_merge_is_byte_identical() {
    let d = tmp("repro");
    let st = study(&d, 300);
    let one = d.join("one");
    let two = d.join("two");
    let o = rsmc(
        &[
            "montecarlo",
            st.to_str().unwrap(),
            "--out",
            one.to_str().unwrap(),
        ],
        "1",
    );
    assert!(o.status.success(), "{}", text(&o));
    assert!(text(&o).contains("300 samples"), "{}", text(&o));
    let o = rsmc(
        &[
            "montecarlo",
            st.to_str().unwrap(),
            "--out",
            two.to_str().unwrap(),
        ],
        "2",
    );
    assert!(o.status.success(), "{}", text(&o));
    same_files(&one, &two);
    // three uneven shards, merged
    let mut parts = vec![];
    for k in 1..=3 {
        let p = d.join(format!("shard-{k}"));
        let o = rsmc(
            &[
                "montecarlo",
                st.to_str().unwrap(),
                "--shard",
                &format!("{k}/3"),
                "--out",
                p.to_str().unwrap(),
            ],
            "2",
        );
        assert!(o.status.success(), "{}", text(&o));
        parts.push(p.display().to_string());
    }
    let merged = d.join("merged");
    let mut args = vec!["merge".to_string()];
    args.extend(parts.iter().rev().cloned()); // any order
    args.extend(["--out".into(), merged.display().to_string()]);
    let refs: Vec<&str> = args.iter().map(|s| s.as_str()).collect();
    let o = rsmc(&refs, "2");
    assert!(o.status.success(), "{}", text(&o));
    same_files(&one, &merged);
    // the CSV has one row per sample, with index, seed and every drawn value
    let csv = std::fs::read_to_string(one.join("samples.csv")).unwrap();
    assert_eq!(csv.lines().count(), 301);
    assert!(csv.starts_with(
        "index,seed,controller.observer.k1,plant.J,plant.m,sensor.noise_std,status,passed,"
    ));
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(one.join("summary.json")).unwrap()).unwrap();
    let rate = summary["pass_rate"].as_f64().unwrap();
    let ci = summary["pass_rate_ci95"].as_array().unwrap();
    assert!(ci[0].as_f64().unwrap() <= rate && rate <= ci[1].as_f64().unwrap());
    // finished studies side by side
    let cmp = d.join("cmp");
    let o = rsmc(
        &[
            "compare-studies",
            one.to_str().unwrap(),
            merged.to_str().unwrap(),
            "--out",
            cmp.to_str().unwrap(),
        ],
        "1",
    );
    assert!(o.status.success(), "{}", text(&o));
    assert!(cmp.join("compare.png").is_file() && cmp.join("compare.svg").is_file());
    let md = std::fs::read_to_string(cmp.join("compare.md")).unwrap();
    assert_eq!(md.matches("| mc-test |").count(), 2, "{md}");
    // a missing shard is named
    let o = rsmc(
        &[
            "merge",
            &parts[0],
            &parts[2],
            "--out",
            d.join("bad").to_str().unwrap(),
        ],
        "1",
    );
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(
        text(&o).contains("a shard is missing or given twice"),
        "{}",
        text(&o)
    );
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn ctrl_c_keeps_finished_chunks_and_the_same_command_resumes() {
    let d = tmp("resume");
    let st = study(&d, 9000); // five chunks of 2048
    let out = d.join("out");
    let args = [
        "montecarlo",
        st.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ];
    let mut child = Command::new(bin())
        .args(args)
        .env("RAYON_NUM_THREADS", "2")
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let first = out.join("parts/0000000000.csv");
    let start = Instant::now();
    while !first.exists() && start.elapsed() < Duration::from_secs(120) {
        if child.try_wait().unwrap().is_some() {
            break;
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    let _ = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status();
    let code = child.wait().unwrap().code();
    if code == Some(130) {
        let m: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out.join("manifest.json")).unwrap())
                .unwrap();
        assert_eq!(m["interrupted"], true);
        let kept = m["units"].as_array().unwrap().len();
        assert!((1..5).contains(&kept), "{kept} chunks kept");
        assert!(!out.join("samples.csv").exists());
    }
    // the same command finishes the rest ...
    let o = rsmc(&args, "2");
    assert!(o.status.success(), "{}", text(&o));
    // ... and gives what one uninterrupted run gives
    let fresh = d.join("fresh");
    let o = rsmc(
        &[
            "montecarlo",
            st.to_str().unwrap(),
            "--out",
            fresh.to_str().unwrap(),
        ],
        "1",
    );
    assert!(o.status.success(), "{}", text(&o));
    same_files(&fresh, &out);
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn bad_studies_are_named() {
    let d = tmp("bad");
    let base = std::fs::read_to_string(study(&d, 10)).unwrap();
    for (what, edit, want) in [
        (
            "unknown path",
            ("[vary.\"plant.m\"]", "[vary.\"plant.mass\"]"),
            "vary.plant.mass: unknown parameter path",
        ),
        (
            "unbounded normal on a positive parameter",
            ("low = 0.35\nhigh = 0.65\n", ""),
            "vary.plant.J: draws values in [-inf, inf], but plant.J must be > 0",
        ),
        (
            "unknown metric",
            ("overshoot_pct =", "overshoot ="),
            "pass.overshoot: unknown metric",
        ),
        (
            "a choice cannot be varied",
            ("[vary.\"plant.m\"]", "[vary.\"controller.kind\"]"),
            "vary.controller.kind: is a choice parameter",
        ),
    ] {
        let p = d.join("bad.toml");
        std::fs::write(&p, base.replace(edit.0, edit.1)).unwrap();
        let o = rsmc(
            &[
                "montecarlo",
                p.to_str().unwrap(),
                "--out",
                d.join("o").to_str().unwrap(),
            ],
            "1",
        );
        assert_eq!(o.status.code(), Some(2), "{what}: {}", text(&o));
        assert!(text(&o).contains(want), "{what}: {}", text(&o));
        assert!(!d.join("o").exists(), "{what}: nothing written");
    }
    let _ = std::fs::remove_dir_all(&d);
}
