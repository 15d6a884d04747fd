//! The scenario model: defaults come from the core's named constructors, every parameter is
//! addressable by its path with the file's checks and messages, everything survives the
//! round trip through `scenario.toml`, and the module graph has no cycles and a runtime that
//! knows nothing of files.

use std::collections::BTreeSet;

use rsmc_core::{ClassicSmc, Pid, RsmcNq, SingleLink};
use rsmc_sim::scenario::params::{list, ParamType, PARAMS};
use rsmc_sim::scenario::spec::ControllerSpec;
use rsmc_sim::{scenario::setup, Scenario, Value};

fn minimal(kind: &str, extra: &str) -> Scenario {
    let src = format!(
        "name = \"t\"\nduration = 1.0\n[reference]\nkind = \"step\"\n[controller]\nkind = \"{kind}\"\n{extra}"
    );
    Scenario::from_toml(&src, "min.toml").unwrap()
}

#[test]
fn defaults_are_the_core_constructors() {
    // the RSMC built from a minimal scenario is RsmcNq::paper, field by field (PartialEq over
    // the whole struct: network, gains, switching, reaching law, limit, initial state)
    let sc = minimal("rsmc_nq", "");
    let ControllerSpec::RsmcNq(c) = &sc.controller else {
        panic!("rsmc_nq")
    };
    let textbook = SingleLink::<f64>::textbook();
    assert_eq!(setup::rsmc::<7, 0>(c), RsmcNq::<f64, 7>::paper(textbook.j));
    assert_eq!(setup::plant(&sc), textbook);

    let sc = minimal("smc", "");
    let ControllerSpec::Smc(c) = &sc.controller else {
        panic!("smc")
    };
    assert_eq!(
        setup::smc(c, sc.plant.model.gravity),
        ClassicSmc::<f64>::baseline()
    );

    let sc = minimal("pid", "");
    assert_eq!(sc.controller, ControllerSpec::Pid(Pid::<f64>::baseline()));
}

#[test]
fn set_all_judges_the_values_together_and_changes_nothing_when_it_refuses() {
    let mut sc = minimal("rsmc_nq", "");
    sc.set("duration", 5.0).unwrap();
    sc.set("simulation.metrics_tail", 1.0).unwrap();
    let before = sc.clone();
    // one at a time, the shorter run is refused against the old tail window …
    let e = sc.clone().set("duration", 0.5).unwrap_err();
    assert!(
        e.to_string().starts_with("simulation.metrics_tail: "),
        "{e}"
    );
    // … together with a tail that fits, it is accepted
    sc.set_all(&[
        ("duration", Value::Float(0.5)),
        ("simulation.metrics_tail", Value::Float(0.2)),
    ])
    .unwrap();
    assert_eq!((sc.duration, sc.simulation.metrics_tail), (0.5, 0.2));
    // a refusal names the path with the file's message, and changes nothing
    let mut sc = before.clone();
    let e = sc
        .set_all(&[
            ("plant.m", Value::Float(2.0)),
            ("controller.observer.k1", Value::Float(0.0)),
        ])
        .unwrap_err();
    assert_eq!(
        e.to_string(),
        "controller.observer.k1: = 0: must be > 0 (A − K Cᵀ is Hurwitz iff K1 > 0 and K2 > 0)"
    );
    let e = sc
        .set_all(&[
            ("plant.m", Value::Float(2.0)),
            ("controller.kp", Value::Float(1.0)),
        ])
        .unwrap_err();
    assert_eq!(
        e.to_string(),
        "controller.kp: does not apply with controller.kind = \"rsmc_nq\""
    );
    assert_eq!(sc, before, "a refused set_all changes nothing");
}

#[test]
fn a_path_set_gives_the_files_message_and_leaves_the_scenario_unchanged() {
    let mut sc = minimal("rsmc_nq", "");
    let before = sc.clone();
    let e = sc.set("controller.observer.k1", 0.0).unwrap_err();
    let file = Scenario::from_toml(
        "name = \"t\"\nduration = 1.0\n[reference]\nkind = \"step\"\n[controller]\n[controller.observer]\nk1 = 0.0\n",
        "f.toml",
    )
    .unwrap_err();
    assert_eq!(e.to_string(), format!("{}: {}", file.field, file.message));
    assert_eq!(
        e.to_string(),
        "controller.observer.k1: = 0: must be > 0 (A − K Cᵀ is Hurwitz iff K1 > 0 and K2 > 0)"
    );
    assert_eq!(sc, before, "a rejected set changes nothing");

    // a rule that involves another field names the field it protects
    let e = sc.set("duration", 1e-5).unwrap_err();
    assert_eq!(
        e.to_string(),
        "simulation.dt: = 0.0001: must be in (0, duration = 0.00001) s"
    );
    // not applicable, unknown, wrong type
    assert_eq!(
        sc.set("controller.kp", 3.0).unwrap_err().to_string(),
        "controller.kp: does not apply with controller.kind = \"rsmc_nq\""
    );
    assert!(sc
        .set("controller.observer.k3", 1.0)
        .unwrap_err()
        .to_string()
        .starts_with("controller.observer.k3: unknown parameter path"));
    assert_eq!(
        sc.set("controller.observer.regressor_filter", 1.0)
            .unwrap_err()
            .to_string(),
        "controller.observer.regressor_filter: = 1: must be true or false"
    );
    assert_eq!(
        sc.set("controller.observer.robust_switch", "saturation")
            .unwrap_err()
            .to_string(),
        "controller.observer.robust_switch: = \"saturation\": must be \"sign\" or \"tanh\""
    );
    assert_eq!(
        sc.set("controller.rbf.nodes", 4usize)
            .unwrap_err()
            .to_string(),
        "controller.rbf.nodes: = 4: must be one of [3, 5, 7, 9, 11, 13, 15, 21]"
    );
    assert_eq!(sc, before);

    // accepted sets, as values and as text
    sc.set("controller.observer.k1", 300.0).unwrap();
    sc.set_text("plant.m", "2").unwrap();
    sc.set_text("actuator.u_max", "inf").unwrap();
    sc.set_text("controller.switching", "\"saturation\"")
        .unwrap();
    assert_eq!(
        sc.get("controller.observer.k1").unwrap(),
        Value::Float(300.0)
    );
    assert_eq!(sc.get("plant.m").unwrap(), Value::Float(2.0));
    assert_eq!(
        sc.get("actuator.u_max").unwrap(),
        Value::Float(f64::INFINITY)
    );
    assert_eq!(sc.get("controller.width").unwrap(), Value::Float(0.1));
    // switching the controller kind brings that kind's defaults
    sc.set("controller.kind", "smc").unwrap();
    assert_eq!(sc.get("controller.eta").unwrap(), Value::Float(2.6));
    assert!(sc.get("controller.observer.k1").is_err());
}

/// Scenarios that between them use every variant, so that every path applies somewhere.
fn variety() -> Vec<Scenario> {
    let mut out = vec![];
    for kind in ["rsmc_nq", "smc", "pid"] {
        out.push(minimal(kind, ""));
    }
    let mut power = minimal("rsmc_nq", "reaching = \"power\"\n");
    power.set("disturbance.kind", "sine").unwrap();
    out.push(power);
    let mut quintic = minimal("smc", "");
    quintic.set("reference.kind", "quintic_step").unwrap();
    quintic.set("disturbance.kind", "step").unwrap();
    out.push(quintic);
    let mut sine = minimal("rsmc_nq", "");
    sine.set("reference.kind", "sine").unwrap();
    sine.set("disturbance.kind", "white_noise").unwrap();
    out.push(sine);
    out
}

#[test]
fn the_listing_covers_every_path_with_range_unit_and_source() {
    let mut seen = BTreeSet::new();
    for sc in variety() {
        for p in list(&sc) {
            assert!(!p.range.is_empty() && !p.source.is_empty(), "{}", p.path);
            assert_eq!(sc.get(p.path).unwrap(), p.value);
            seen.insert(p.path);
        }
    }
    let all: BTreeSet<_> = PARAMS.iter().map(|p| p.path).collect();
    assert_eq!(seen, all, "every path appears in some listing");
    // defaults in the listing are those of a minimal scenario of the same kinds
    let mut sc = minimal("rsmc_nq", "");
    sc.set("controller.observer.k2", 900.0).unwrap();
    let k2 = list(&sc)
        .into_iter()
        .find(|p| p.path == "controller.observer.k2")
        .unwrap();
    assert_eq!(
        (k2.value, k2.default),
        (Value::Float(900.0), Some(Value::Float(800.0)))
    );
}

/// A legal value of `path` different from the current one, found by trying candidates.
fn another_value(sc: &Scenario, path: &str) -> Option<Value> {
    let p = PARAMS.iter().find(|p| p.path == path)?;
    let now = sc.get(path).ok()?;
    let candidates: Vec<Value> = match (p.ty(), &now) {
        (ParamType::Float, Value::Float(x)) => [x * 1.25 + 0.01, x * 0.8, 0.5, 2.0, 1e-3, 3e3]
            .into_iter()
            .map(Value::Float)
            .collect(),
        (ParamType::Integer, Value::Int(n)) => [n + 1, n + 2, n.saturating_sub(1), 3, 9, 100]
            .into_iter()
            .map(Value::Int)
            .collect(),
        (ParamType::Bool, Value::Bool(b)) => vec![Value::Bool(!b)],
        (ParamType::Choice, _) => p.range(sc).names.iter().map(|&n| Value::from(n)).collect(),
        _ => vec![],
    };
    candidates.into_iter().find(|v| {
        let mut t = sc.clone();
        *v != now && t.set(path, v.clone()).is_ok()
    })
}

#[test]
fn every_path_survives_the_round_trip_through_toml() {
    let mut changed = 0;
    for base in variety() {
        for p in list(&base) {
            let Some(v) = another_value(&base, p.path) else {
                continue;
            };
            let mut sc = base.clone();
            sc.set(p.path, v.clone()).unwrap();
            let again = Scenario::from_toml(&sc.to_toml(), "round-trip.toml")
                .unwrap_or_else(|e| panic!("{}: {e}", p.path));
            assert_eq!(again, sc, "{} = {v}", p.path);
            changed += 1;
        }
    }
    assert!(changed >= PARAMS.len(), "{changed} paths changed");
}

#[test]
fn inline_tables_keep_their_line_numbers() {
    let src = "name = \"t\"\nduration = 1.0\n[reference]\nkind = \"step\"\n[controller]\nobserver = { k1 = -1.0 }\n";
    let e = Scenario::from_toml(src, "inline.toml").unwrap_err();
    assert_eq!(
        e.to_string(),
        "inline.toml:6: controller.observer.k1: = -1: must be > 0 (A − K Cᵀ is Hurwitz iff K1 > 0 and K2 > 0)"
    );
    let src = "name = \"t\"\nduration = 1.0\nreference = { kind = \"step\", omega = 2.0 }\n[controller]\n";
    let e = Scenario::from_toml(src, "inline.toml").unwrap_err();
    assert_eq!(
        e.to_string(),
        "inline.toml:3: reference.omega: does not apply with kind = \"step\"; remove it"
    );
}
