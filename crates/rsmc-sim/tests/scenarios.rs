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
            assert_eq!(again, sc, "{}", p.display());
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
    // (field-by-field equality with the core constructors: spec_model.rs)
    let sc = Scenario::from_toml(MINIMAL, "min.toml").unwrap();
    let get = |p: &str| sc.get(p).unwrap().as_f64().unwrap();
    assert_eq!(
        [
            get("controller.lambda"),
            get("controller.eta"),
            get("controller.mu"),
            get("controller.width")
        ],
        [28.0, 0.1, 5.0, 0.1]
    );
    assert_eq!(
        [
            get("controller.observer.k1"),
            get("controller.observer.k2"),
            get("controller.observer.d1"),
            get("controller.observer.d2")
        ],
        [400.0, 800.0, 0.8, 0.8]
    );
    assert_eq!(get("controller.rbf.nodes"), 7.0);
}
