//! Arm scenarios: the shipped files load and run, every path is settable from the file and
//! from code with the same check, the resolved TOML reruns the scenario exactly, and bad
//! values name the path, the value and what is allowed.

use std::path::Path;

use rsmc_sim::scenario::arm::{ArmControllerKind, ArmScenario};
use rsmc_sim::sim::cancel::Cancel;

fn root() -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn planar() -> ArmScenario {
    ArmScenario::from_file(&root().join("scenarios/arms/planar-quintic.toml")).unwrap()
}

fn v(s: &str) -> toml::Value {
    toml::from_str::<toml::Table>(&format!("v = {s}")).unwrap()["v"].clone()
}

#[test]
fn the_shipped_arm_scenarios_load_and_run() {
    let mut files: Vec<_> = std::fs::read_dir(root().join("scenarios/arms"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    files.sort();
    assert!(files.len() >= 5, "{files:?}");
    for path in files {
        let f = path.file_stem().unwrap().to_string_lossy().into_owned();
        let sc = ArmScenario::from_file(&path).unwrap();
        assert_eq!(sc.name, f, "a file's name is its scenario's");
        let r = rsmc_sim::run::run_arm(&sc, &Cancel::never()).unwrap();
        assert_eq!(r.t.len(), 4000);
        assert_eq!(r.metrics.len(), sc.n());
    }
    // the planar case is the one where the adaptive law holds the payload (docs/arms.md §7)
    let r = rsmc_sim::run::run_arm(&planar(), &Cancel::never()).unwrap();
    assert!(!r.diverged);
    assert!(
        r.metrics.iter().all(|m| m.max_e_tail < 5e-3),
        "{:?}",
        r.metrics
    );
}

#[test]
fn the_resolved_toml_reruns_the_same_loop() {
    let mut sc = planar();
    sc.set("joints[1].controller.lambda", &v("10")).unwrap();
    sc.set("disturbance.torque", &v("[1.0, -0.5]")).unwrap();
    sc.set("disturbance.t", &v("2.0")).unwrap();
    let text = sc.to_toml();
    let back = ArmScenario::from_toml(&text, "resolved.toml", &root()).unwrap();
    assert_eq!(back.to_toml(), text);
    let (a, b) = (
        rsmc_sim::run::run_arm(&sc, &Cancel::never()).unwrap(),
        rsmc_sim::run::run_arm(&back, &Cancel::never()).unwrap(),
    );
    assert_eq!(a.q, b.q);
    assert_eq!(a.u, b.u);
    // and the override reached the law: it changes the run
    let plain = rsmc_sim::run::run_arm(&planar(), &Cancel::never()).unwrap();
    assert_ne!(plain.u, a.u);
}

#[test]
fn per_joint_gains_are_checked_against_the_controller_kind() {
    let mut sc = planar();
    sc.set("joints[0].controller.f1", &v("5000")).unwrap();
    assert_eq!(sc.joint_gains[0]["f1"], 5000.0);
    // the robust preset's switching-σ bound and ĝ bounds, per joint, reach the law
    for (g, x) in [("m0", "50"), ("g_min_ratio", "0.05"), ("g_max_ratio", "5")] {
        sc.set(&format!("joints[1].controller.{g}"), &v(x)).unwrap();
        let rows = sc.params();
        let got = &rows
            .iter()
            .find(|r| r.0 == format!("joints[1].controller.{g}"))
            .unwrap()
            .1;
        let got: f64 = got.parse().unwrap();
        let want: f64 = x.parse().unwrap();
        assert!((got - want).abs() < 1e-12 * want, "{g}: {got}");
    }
    let e = sc
        .set("joints[0].controller.kp", &v("5"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("joints[0].controller.kp: \"kp\" is not a per-joint gain of controller.kind = Rsmc; allowed: lambda, eta, mu, alpha, k1, k2, f1, f2, m0, g_min_ratio, g_max_ratio"), "{e}");
    let e = sc
        .set("joints[2].controller.lambda", &v("5"))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("joints[2].controller.lambda: joint 2; allowed: 0..2"),
        "{e}"
    );
    let e = sc
        .set("joints[0].controller.lambda", &v("-1"))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("joints[0].controller.lambda: -1; allowed: > 0"),
        "{e}"
    );
    sc.set("joints[0].controller.g_max_ratio", &v("0.55"))
        .unwrap();
    let e = sc.check().unwrap_err().to_string();
    assert!(
        e.contains("joints[0].controller.g_max_ratio: ĝ's ceiling"),
        "{e}"
    );
    sc.set("joints[0].controller.g_max_ratio", &v("2")).unwrap();
    sc.check().unwrap();
    sc.set("controller.kind", &v("\"pid\"")).unwrap();
    assert_eq!(sc.controller, ArmControllerKind::Pid);
    assert!(
        sc.joint_gains[0].is_empty(),
        "another law's gains do not carry over"
    );
    sc.set("joints[1].controller.kp", &v("300")).unwrap();
    let rows = sc.params();
    assert!(rows
        .iter()
        .any(|(p, val, _)| p == "joints[1].controller.kp" && val == "300"));
}

#[test]
fn bad_arm_scenarios_name_the_path_the_value_and_the_range() {
    let mut sc = planar();
    for (path, value, want) in [
        ("arm.q0", "[0.1]", "arm.q0: 1 values; allowed: exactly n = 2 (one per moving joint)"),
        ("reference.q1", "[0.1, nan]", "reference.q1[1]: NaN; allowed: finite"),
        ("duration", "0", "duration: 0; allowed: in (0, 1e7] s"),
        ("simulation.substeps", "2.5", "simulation.substeps: 2.5; allowed: in 1..=1000"),
        ("plant.payload.mass", "-2", "plant.payload.mass: -2; allowed: >= 0 kg"),
        ("controller.kind", "\"lqr\"", "controller.kind: \"lqr\"; allowed: \"rsmc\", \"smc\", \"pid\" or \"computed_torque\""),
        ("reference.omega", "[1, 1]", "reference.omega: applies to reference.kind = \"sine\"; set that first"),
        ("plant.mass", "1", "plant.mass: unknown parameter path of an arm scenario; the paths: name, description, arm.urdf"),
        ("arm.urdf", "\"x.urdf\"", "arm.urdf: is read with the file"),
    ] {
        let before = sc.to_toml();
        let e = sc.set(path, &v(value)).unwrap_err().to_string();
        assert!(e.contains(want), "{path} = {value}:\n got {e}\nwant {want}");
        assert_eq!(sc.to_toml(), before, "{path}: a refused value changes nothing");
    }
    // in a file: located at its line
    let text = std::fs::read_to_string(root().join("scenarios/arms/planar-quintic.toml"))
        .unwrap()
        .replace("t0 = 0.5", "t0 = -1");
    let dir = root().join("scenarios/arms");
    let e = ArmScenario::from_toml(&text, "bad.toml", &dir)
        .unwrap_err()
        .to_string();
    assert!(
        e.starts_with("bad.toml:15: reference.t0: -1; allowed: >= 0 s"),
        "{e}"
    );
    let e = ArmScenario::from_toml("name = \"x\"\n[arm]\nq0 = [0]\n", "nourdf.toml", &dir)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("arm.urdf: missing: an arm scenario names its URDF file"),
        "{e}"
    );
    let e = ArmScenario::from_toml("[arm]\nurdf = \"nope.urdf\"\n", "x.toml", &dir)
        .unwrap_err()
        .to_string();
    assert!(e.contains("nope.urdf"), "{e}");
    assert!(ArmScenario::is_arm("[arm]\nurdf = \"a\"\n"));
    assert!(!ArmScenario::is_arm("[plant]\nm = 1\n"));
}

/// Every leaf of every shipped arm scenario, mutated to each of a set of bad or extreme values
/// in the file: the scenario either loads (and then runs for 50 ms without a panic, its every
/// output finite or the run marked diverged) or is refused with a message naming the path.
#[test]
fn every_path_of_every_arm_file_survives_mutation_or_names_itself() {
    fn leaves(prefix: &str, v: &toml::Value, out: &mut Vec<String>) {
        match v {
            toml::Value::Table(t) => {
                for (k, x) in t {
                    let p = if prefix.is_empty() {
                        k.clone()
                    } else {
                        format!("{prefix}.{k}")
                    };
                    leaves(&p, x, out);
                }
            }
            toml::Value::Array(a) if a.iter().all(|x| x.is_table()) => {
                for (i, x) in a.iter().enumerate() {
                    leaves(&format!("{prefix}#{i}"), x, out);
                }
            }
            _ => out.push(prefix.to_string()),
        }
    }
    fn slot<'a>(t: &'a mut toml::Value, path: &str) -> &'a mut toml::Value {
        let mut cur = t;
        for part in path.split('.') {
            let (key, idx) = match part.split_once('#') {
                Some((k, i)) => (k, Some(i.parse::<usize>().unwrap())),
                None => (part, None),
            };
            cur = cur.get_mut(key).unwrap();
            if let Some(i) = idx {
                cur = cur.get_mut(i).unwrap();
            }
        }
        cur
    }
    let dir = root().join("scenarios/arms");
    let mut cases = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_none_or(|x| x != "toml") {
            continue;
        }
        let text = std::fs::read_to_string(&path).unwrap();
        let base: toml::Value = toml::from_str(&text).unwrap();
        let mut ls = Vec::new();
        leaves("", &base, &mut ls);
        for leaf in ls {
            if leaf == "arm.urdf" || leaf == "name" || leaf == "description" {
                continue;
            }
            // the path as an error names it: [[joints]] #i is joints[i]
            let named = {
                let mut s = leaf.clone();
                if let Some((head, rest)) = s.clone().split_once('#') {
                    let (i, tail) = rest.split_once('.').unwrap();
                    s = format!("{head}[{i}].{tail}");
                }
                s
            };
            let bad: Vec<toml::Value> = vec![
                toml::Value::Float(-1.0),
                toml::Value::Float(0.0),
                toml::Value::Float(1e300),
                toml::Value::Float(f64::NAN),
                toml::Value::String("x".into()),
                toml::Value::Array(vec![]),
                toml::Value::Array(vec![toml::Value::Float(f64::INFINITY); 6]),
            ];
            for v in bad {
                let mut t = base.clone();
                *slot(&mut t, &leaf) = v.clone();
                // short runs: 50 ms, the metrics' tail inside them (unless that is the leaf)
                if leaf != "duration" {
                    *t.get_mut("duration").unwrap() = toml::Value::Float(0.05);
                }
                if leaf != "simulation.metrics_tail" {
                    let sim = t
                        .as_table_mut()
                        .unwrap()
                        .entry("simulation")
                        .or_insert(toml::Value::Table(Default::default()));
                    sim.as_table_mut()
                        .unwrap()
                        .insert("metrics_tail".into(), toml::Value::Float(0.01));
                }
                let src = toml::to_string(&t).unwrap();
                cases += 1;
                match ArmScenario::from_toml(&src, "m.toml", &dir) {
                    Err(e) => {
                        let e = e.to_string();
                        assert!(
                            e.contains(&named),
                            "{}: {leaf} = {v}: the message does not name {named}: {e}",
                            path.display()
                        );
                    }
                    Ok(mut sc) => {
                        sc.duration = sc.duration.min(0.05);
                        if sc.check().is_err() {
                            continue;
                        }
                        let r = rsmc_sim::run::run_arm(&sc, &Cancel::never()).unwrap();
                        let finite =
                            r.u.iter()
                                .flatten()
                                .chain(r.q.iter().flatten())
                                .all(|x| x.is_finite());
                        assert!(
                            finite || r.diverged,
                            "{}: {leaf} = {v}: non-finite samples not marked diverged",
                            path.display()
                        );
                    }
                }
            }
        }
    }
    assert!(cases > 300, "{cases}");
}
