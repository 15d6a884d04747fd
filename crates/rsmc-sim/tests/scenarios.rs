//! Every shipped scenario parses and round-trips; a minimal one takes the paper's defaults.
//! Malformed scenarios: `bad_inputs.rs`.

use std::path::{Path, PathBuf};

use rsmc_sim::Scenario;

fn scenario_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios")
}

#[test]
fn every_shipped_scenario_parses() {
    let mut n = 0;
    for entry in std::fs::read_dir(scenario_dir()).unwrap() {
        let p = entry.unwrap().path();
        if p.extension().is_some_and(|e| e == "toml") {
            let sc = Scenario::from_file(&p).unwrap_or_else(|e| panic!("{e}"));
            // the resolved form round-trips through TOML
            let again = Scenario::from_toml(&sc.to_toml(), "resolved").unwrap();
            assert_eq!(again.resolved(), sc.resolved(), "{}", p.display());
            n += 1;
        }
    }
    assert!(n >= 9, "expected the paper's scenarios, found {n}");
}

const MINIMAL: &str = r#"
name = "t"
duration = 1.0
[reference]
kind = "step"
[controller]
kind = "rsmc_nq"
"#;

#[test]
fn minimal_scenario_takes_the_paper_defaults() {
    let sc = Scenario::from_toml(MINIMAL, "min.toml").unwrap().resolved();
    let c = &sc.controller;
    assert_eq!(
        (c.lambda, c.eta, c.mu, c.width),
        (Some(28.0), Some(0.1), Some(5.0), Some(0.1))
    );
    let o = c.observer.as_ref().unwrap();
    assert_eq!((o.k1, o.k2, o.d1, o.d2), (400.0, 800.0, 0.8, 0.8));
    assert_eq!(c.rbf.as_ref().unwrap().nodes, 7);
}
