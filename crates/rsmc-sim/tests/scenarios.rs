//! Every shipped scenario parses and runs; malformed scenarios are rejected with a message
//! that names the file, the line, the field and the allowed range.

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

fn err_of(src: &str) -> String {
    match Scenario::from_toml(src, "bad.toml") {
        Ok(_) => panic!("accepted:\n{src}"),
        Err(e) => e.to_string(),
    }
}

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

#[test]
fn errors_name_file_line_field_and_range() {
    let cases: &[(&str, &str)] = &[
        // unknown field, with its line
        (
            "name = \"t\"\nduration = 1.0\nlambda = 3\n[reference]\nkind = \"step\"\n[controller]\n",
            "bad.toml:3: unknown field `lambda`",
        ),
        // range, with the line of the field
        (
            "name = \"t\"\nduration = 1.0\n[reference]\nkind = \"step\"\n[controller]\nkind = \"rsmc_nq\"\nlambda = -1.0\n",
            "bad.toml:7: controller.lambda: = -1: must be > 0",
        ),
        (
            "name = \"t\"\nduration = 1.0\n[plant]\nJ = 0.0\n[reference]\nkind = \"step\"\n[controller]\n",
            "bad.toml:4: plant.J: = 0: must be > 0",
        ),
        (
            "name = \"t\"\nduration = 1.0\n[reference]\nkind = \"step\"\n[controller]\n[controller.observer]\nk2 = -800.0\n",
            "bad.toml:7: controller.observer.k2: = -800: must be > 0 (A − K Cᵀ is Hurwitz iff K1 > 0 and K2 > 0)",
        ),
        (
            "name = \"t\"\nduration = 1.0\n[reference]\nkind = \"step\"\n[controller]\n[simulation]\ndt = 2.0\n",
            "bad.toml:7: simulation.dt: = 2: must be in (0, duration = 1) s",
        ),
        (
            "name = \"t\"\nduration = 1.0\n[reference]\nkind = \"step\"\nomega = 2.0\n[controller]\n",
            "bad.toml:5: reference.omega: does not apply to kind = \"step\"; remove it",
        ),
        (
            "name = \"t\"\nduration = 1.0\n[reference]\nkind = \"step\"\n[controller]\n[controller.rbf]\nnodes = 4\n",
            "bad.toml:7: controller.rbf.nodes: = 4: must be one of [3, 5, 7, 9, 11, 13, 15, 21]",
        ),
        (
            "name = \"t\"\nduration = nan\n[reference]\nkind = \"step\"\n[controller]\n",
            "bad.toml:2: duration: = NaN: must be a finite number, in (0, 1e7] s",
        ),
        ("", "bad.toml: the file is empty"),
        (
            "name = \"t\"\nduration = \"long\"\n[reference]\nkind = \"step\"\n[controller]\n",
            "bad.toml:2: invalid type: string \"long\", expected f64",
        ),
        (
            "name = \"t\"\nduration = 1.0\n[reference]\nkind = \"ramp\"\n[controller]\n",
            "bad.toml:4: unknown variant `ramp`, expected one of `step`, `sine`, `quintic_step`",
        ),
    ];
    for (src, want) in cases {
        let got = err_of(src);
        assert!(got.starts_with(want), "\n got: {got}\nwant: {want}…");
    }
}
