//! Bad scenarios, table-driven: each must be rejected with exactly the message given — the
//! file, the line, the dotted field, the value and the allowed range — and never a panic.
//! `rsmc` maps all of them to exit code 2 (I/O problems to 4).

use std::path::Path;

use rsmc_sim::{Error, Scenario};

const BASE: &str =
    "name = \"t\"\nduration = 1.0\n[reference]\nkind = \"step\"\n[controller]\nkind = \"rsmc_nq\"\n";

/// (what, scenario text, the message it must give). `{B}` stands for BASE.
const CASES: &[(&str, &str, &str)] = &[
    (
        "unknown top-level field",
        "name = \"t\"\nduration = 1.0\ngain = 3\n[reference]\nkind = \"step\"\n[controller]\n",
        "bad.toml:3: gain: unknown field `gain`, expected one of `name`, `description`, `duration`, `plant`, `reference`, `controller`, `sensor`, `disturbance`, `actuator`, `simulation`",
    ),
    (
        "unknown plant field",
        "{B}[plant]\nmass = 2.0\n",
        "bad.toml:8: plant.mass: unknown field `mass`, expected one of `J`, `m`, `l`, `g`, `q0`, `qdot0`",
    ),
    (
        "unknown observer field",
        "{B}[controller.observer]\nk3 = 1.0\n",
        "bad.toml:8: controller.observer.k3: unknown field `k3`, expected one of `k1`, `k2`, `d1`, `d2`, `f1`, `f2`, `kappa1`, `kappa2`, `g_min`, `leakage1`, `leakage2`, `sigma1`, `sigma2`, `m0_1`, `m0_2`, `dead_zone1`, `dead_zone2`, `composite`, `projection`, `g_max`, `projection_band`, `robust_switch`, `robust_eps`, `regressor_filter`, `adapt`, `filter_a`, `x_hat0`, `g_hat0`, `w1_0`",
    ),
    (
        "unknown section",
        "{B}[solver]\ndt = 1e-4\n",
        "bad.toml:7: solver: unknown field `solver`, expected one of `name`, `description`, `duration`, `plant`, `reference`, `controller`, `sensor`, `disturbance`, `actuator`, `simulation`",
    ),
    (
        "duration is a string",
        "name = \"t\"\nduration = \"long\"\n[reference]\nkind = \"step\"\n[controller]\n",
        "bad.toml:2: duration: invalid type: string \"long\", expected f64",
    ),
    (
        "node count is fractional",
        "{B}[controller.rbf]\nnodes = 7.5\n",
        "bad.toml:8: controller.rbf.nodes: invalid type: floating point `7.5`, expected usize",
    ),
    (
        "flag is a string",
        "{B}[controller.observer]\nregressor_filter = \"yes\"\n",
        "bad.toml:8: controller.observer.regressor_filter: invalid type: string \"yes\", expected a boolean",
    ),
    (
        "reference is a number",
        "name = \"t\"\nduration = 1.0\nreference = 3\n[controller]\n",
        "bad.toml:3: reference: invalid type: integer `3`, expected struct ReferenceCfg",
    ),
    (
        "empty file",
        "",
        "bad.toml: the file is empty; write at least one field (every field has a default: `name = \"x\"` alone is the paper's step case)",
    ),
    (
        "only whitespace",
        "\n   \n\t\n",
        "bad.toml: the file is empty; write at least one field (every field has a default: `name = \"x\"` alone is the paper's step case)",
    ),
    (
        "empty name",
        "name = \" \"\nduration = 1.0\n[reference]\nkind = \"step\"\n[controller]\n",
        "bad.toml:1: name: must not be empty",
    ),
    (
        "NaN duration",
        "name = \"t\"\nduration = nan\n[reference]\nkind = \"step\"\n[controller]\n",
        "bad.toml:2: duration: = NaN: must be a finite number, in (0, 1e7] s",
    ),
    (
        "infinite duration",
        "name = \"t\"\nduration = inf\n[reference]\nkind = \"step\"\n[controller]\n",
        "bad.toml:2: duration: = inf: must be a finite number, in (0, 1e7] s",
    ),
    (
        "negative duration",
        "name = \"t\"\nduration = -1.0\n[reference]\nkind = \"step\"\n[controller]\n",
        "bad.toml:2: duration: = -1: must be in (0, 1e7] s",
    ),
    (
        "zero duration",
        "name = \"t\"\nduration = 0.0\n[reference]\nkind = \"step\"\n[controller]\n",
        "bad.toml:2: duration: = 0: must be in (0, 1e7] s",
    ),
    (
        "huge duration",
        "name = \"t\"\nduration = 1e9\n[reference]\nkind = \"step\"\n[controller]\n",
        "bad.toml:2: duration: = 1000000000: must be in (0, 1e7] s",
    ),
    (
        "zero inertia",
        "{B}[plant]\nJ = 0.0\n",
        "bad.toml:8: plant.J: = 0: must be > 0",
    ),
    (
        "negative mass",
        "{B}[plant]\nm = -1.0\n",
        "bad.toml:8: plant.m: = -1: must be > 0",
    ),
    (
        "NaN length",
        "{B}[plant]\nl = nan\n",
        "bad.toml:8: plant.l: = NaN: must be a finite number, > 0",
    ),
    (
        "negative gravity",
        "{B}[plant]\ng = -9.8\n",
        "bad.toml:8: plant.g: = -9.8: must be >= 0",
    ),
    (
        "infinite initial angle",
        "{B}[plant]\nq0 = inf\n",
        "bad.toml:8: plant.q0: = inf: must be a finite number",
    ),
    (
        "zero lambda",
        "{B}lambda = 0.0\n",
        "bad.toml:7: controller.lambda: = 0: must be > 0",
    ),
    (
        "negative eta",
        "{B}eta = -0.1\n",
        "bad.toml:7: controller.eta: = -0.1: must be >= 0",
    ),
    (
        "negative mu",
        "{B}mu = -5.0\n",
        "bad.toml:7: controller.mu: = -5: must be >= 0",
    ),
    (
        "zero tanh width",
        "{B}width = 0.0\n",
        "bad.toml:7: controller.width: = 0: must be > 0",
    ),
    (
        "width with sign switching",
        "{B}switching = \"sign\"\nwidth = 0.1\n",
        "bad.toml:8: controller.width: does not apply with switching = \"sign\"; remove it",
    ),
    (
        "power exponent out of range",
        "{B}reaching = \"power\"\np = 1.5\n",
        "bad.toml:8: controller.p: = 1.5: must be in (0, 1)",
    ),
    (
        "mu with the constant law",
        "{B}reaching = \"constant\"\nmu = 1.0\n",
        "bad.toml:8: controller.mu: does not apply with reaching = \"constant\"; remove it",
    ),
    (
        "observer not Hurwitz (K1 = 0)",
        "{B}[controller.observer]\nk1 = 0.0\n",
        "bad.toml:8: controller.observer.k1: = 0: must be > 0 (A − K Cᵀ is Hurwitz iff K1 > 0 and K2 > 0)",
    ),
    (
        "observer not Hurwitz (K2 < 0)",
        "{B}[controller.observer]\nk2 = -800.0\n",
        "bad.toml:8: controller.observer.k2: = -800: must be > 0 (A − K Cᵀ is Hurwitz iff K1 > 0 and K2 > 0)",
    ),
    (
        "zero adaptation gain",
        "{B}[controller.observer]\nf1 = 0.0\n",
        "bad.toml:8: controller.observer.f1: = 0: must be > 0",
    ),
    (
        "zero g floor",
        "{B}[controller.observer]\ng_min = 0.0\n",
        "bad.toml:8: controller.observer.g_min: = 0: must be > 0",
    ),
    (
        "initial g-hat below the floor",
        "{B}[controller.observer]\ng_hat0 = 0.01\n",
        "bad.toml:8: controller.observer.g_hat0: = 0.01: must be >= controller.observer.g_min = 0.05",
    ),
    (
        "saturation as robust switch",
        "{B}[controller.observer]\nrobust_switch = \"saturation\"\n",
        "bad.toml:8: controller.observer.robust_switch: = \"saturation\": must be \"sign\" or \"tanh\"",
    ),
    (
        "unsupported node count",
        "{B}[controller.rbf]\nnodes = 4\n",
        "bad.toml:8: controller.rbf.nodes: = 4: must be one of [3, 5, 7, 9, 11, 13, 15, 21]",
    ),
    (
        "negative node count",
        "{B}[controller.rbf]\nnodes = -7\n",
        "bad.toml:8: controller.rbf.nodes: invalid value: integer `-7`, expected usize",
    ),
    (
        "inverted centre range",
        "{B}[controller.rbf]\ncentre_min = 1.0\ncentre_max = -1.0\n",
        "bad.toml:9: controller.rbf.centre_max: = -1: must be > controller.rbf.centre_min = 1",
    ),
    (
        "zero RBF width",
        "{B}[controller.rbf]\nb = 0.0\n",
        "bad.toml:8: controller.rbf.b: = 0: must be > 0",
    ),
    (
        "negative noise",
        "{B}[sensor]\nnoise_std = -1e-3\n",
        "bad.toml:8: sensor.noise_std: = -0.001: must be >= 0",
    ),
    (
        "huge delay",
        "{B}[sensor]\ndelay_samples = 1000000\n",
        "bad.toml:8: sensor.delay_samples: = 1000000: must be in 0..=100000",
    ),
    (
        "zero dt",
        "{B}[simulation]\ndt = 0.0\n",
        "bad.toml:8: simulation.dt: = 0: must be in (0, duration = 1) s",
    ),
    (
        "dt not below the duration",
        "{B}[simulation]\ndt = 1.0\n",
        "bad.toml:8: simulation.dt: = 1: must be in (0, duration = 1) s",
    ),
    (
        "too many steps",
        "name = \"t\"\nduration = 1e6\n[reference]\nkind = \"step\"\n[controller]\n[simulation]\ndt = 1e-6\n",
        "bad.toml:7: simulation.dt: = 0.000001: gives 1.000e12 steps for duration 1000000; at most 2e9 are allowed",
    ),
    (
        "zero output_every",
        "{B}[simulation]\noutput_every = 0\n",
        "bad.toml:8: simulation.output_every: = 0: must be >= 1 (keep every n-th step)",
    ),
    (
        "zero plant substeps",
        "{B}[simulation]\nplant_substeps = 0\n",
        "bad.toml:8: simulation.plant_substeps: = 0: must be in 1..=10000",
    ),
    (
        "metrics tail longer than the run",
        "{B}[simulation]\nmetrics_tail = 5.0\n",
        "bad.toml:8: simulation.metrics_tail: = 5: must be in (0, duration = 1] s",
    ),
    (
        "adaptive solver in sampled mode",
        "{B}[simulation]\nmode = \"sampled\"\nsolver = \"adaptive\"\n",
        "bad.toml:9: simulation.solver: = \"adaptive\": needs mode = \"continuous\"",
    ),
    (
        "adaptive solver with sensor noise",
        "{B}[sensor]\nnoise_std = 1e-4\n[simulation]\nsolver = \"adaptive\"\n",
        "bad.toml:10: simulation.solver: = \"adaptive\": needs a noise-free, unquantised, undelayed sensor, but sensor.noise_std = 1e-4 (set it to 0, or use solver = \"rk4\")",
    ),
    (
        "unknown reference kind",
        "name = \"t\"\nduration = 1.0\n[reference]\nkind = \"ramp\"\n[controller]\n",
        "bad.toml:4: reference.kind: unknown variant `ramp`, expected one of `step`, `sine`, `quintic_step`",
    ),
    (
        "unknown noise stream",
        "{B}[sensor]\nnoise_std = 1e-4\nnoise_stream = \"mt19937\"\n",
        "bad.toml:9: sensor.noise_stream: unknown variant `mt19937`, expected `pcg` or `philox`",
    ),
    (
        "unknown controller kind",
        "name = \"t\"\nduration = 1.0\n[reference]\nkind = \"step\"\n[controller]\nkind = \"lqr\"\n",
        "bad.toml:6: controller.kind: unknown variant `lqr`, expected one of `rsmc_nq`, `smc`, `pid`",
    ),
    (
        "omega for a step",
        "name = \"t\"\nduration = 1.0\n[reference]\nkind = \"step\"\nomega = 2.0\n[controller]\n",
        "bad.toml:5: reference.omega: does not apply with kind = \"step\"; remove it",
    ),
    (
        "PID gain on the RSMC",
        "{B}kp = 10.0\n",
        "bad.toml:7: controller.kp: does not apply with kind = \"rsmc_nq\"; remove it",
    ),
    (
        "observer on the PID",
        "name = \"t\"\nduration = 1.0\n[reference]\nkind = \"step\"\n[controller]\nkind = \"pid\"\n[controller.observer]\nk1 = 1.0\n",
        "bad.toml:7: controller.observer: does not apply with kind = \"pid\"; remove it",
    ),
    (
        "negative white-noise std",
        "{B}[disturbance]\nkind = \"white_noise\"\nvalue = -1.0\n",
        "bad.toml:9: disturbance.value: = -1: must be >= 0",
    ),
    (
        "t0 for a constant disturbance",
        "{B}[disturbance]\nkind = \"constant\"\nvalue = 1.0\nt0 = 2.0\n",
        "bad.toml:10: disturbance.t0: does not apply with kind = \"constant\"; remove it",
    ),
    (
        "zero actuator limit",
        "{B}[actuator]\nu_max = 0.0\n",
        "bad.toml:8: actuator.u_max: = 0: must be > 0 (inf: no limit)",
    ),
    (
        "duplicate key",
        "name = \"t\"\nname = \"u\"\nduration = 1.0\n[reference]\nkind = \"step\"\n[controller]\n",
        "bad.toml:2: name: duplicate key",
    ),
    (
        "garbage text",
        "\u{1}\u{2} zz ~~~",
        "bad.toml:1: key with no value, expected `=`",
    ),
    (
        "unterminated string",
        "name = \"t\nduration = 1.0\n",
        "bad.toml:1: name: invalid basic string, expected `\"`",
    ),
];

fn expand(src: &str) -> String {
    src.replace("{B}", BASE)
}

#[test]
fn base_is_valid() {
    Scenario::from_toml(BASE, "base.toml").unwrap();
}

#[test]
fn every_bad_input_gives_its_message() {
    assert!(CASES.len() >= 30);
    let mut failures = Vec::new();
    for (what, src, want) in CASES {
        match Scenario::from_toml(&expand(src), "bad.toml") {
            Ok(_) => failures.push(format!("{what}: accepted")),
            Err(e) => {
                let got = e.to_string();
                if got != *want {
                    failures.push(format!("{what}:\n   got: {got}\n  want: {want}"));
                }
                assert_eq!(Error::from(e).exit_code(), 2);
            }
        }
    }
    assert!(failures.is_empty(), "\n{}", failures.join("\n"));
}

fn tmp(tag: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("rsmc-bad-{tag}-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn files_that_are_not_scenarios() {
    let d = tmp("files");
    // binary garbage: not UTF-8
    let bin = d.join("garbage.toml");
    std::fs::write(
        &bin,
        [0x89, 0x50, 0x4e, 0x47, 0x0d, 0x0a, 0x1a, 0x0a, 0xff, 0xfe],
    )
    .unwrap();
    let e = Scenario::from_file(&bin).unwrap_err();
    assert_eq!(e.exit_code(), 2);
    assert!(
        e.to_string().ends_with(
            "garbage.toml: is not UTF-8 text (invalid byte at offset 0); a scenario is a TOML file"
        ),
        "{e}"
    );
    // a directory
    let e = Scenario::from_file(&d).unwrap_err();
    assert_eq!(e.exit_code(), 2);
    assert!(
        e.to_string()
            .ends_with(": is a directory, not a scenario file"),
        "{e}"
    );
    // a file that does not exist: an I/O error, exit code 4
    let e = Scenario::from_file(Path::new("/nonexistent/rsmc/none.toml")).unwrap_err();
    assert_eq!(e.exit_code(), 4);
    assert!(
        e.to_string().starts_with("/nonexistent/rsmc/none.toml: "),
        "{e}"
    );
    let _ = std::fs::remove_dir_all(&d);
}

/// What a file leaves out takes its default, the top-level fields too: a scenario without
/// `name`, `duration`, `[reference]` or `[controller]` is the paper's step case under the name
/// "scenario" (issue 19: `rsmc.load({"plant": {"m": 2}})` used to fail on `name`).
#[test]
fn top_level_fields_default() {
    let paper = Scenario::from_toml(
        "name = \"scenario\"\nduration = 10.0\n[reference]\nkind = \"step\"\n[controller]\nkind = \"rsmc_nq\"\n",
        "full.toml",
    )
    .unwrap();
    for (what, src) in [
        ("only a plant field", "[plant]\nm = 1.0\n"),
        ("no name", "duration = 10.0\n[reference]\nkind = \"step\"\n"),
        ("no duration", "name = \"scenario\"\n[controller]\n"),
        ("no reference kind", "[reference]\namplitude = 0.1\n"),
    ] {
        let sc = Scenario::from_toml(src, "part.toml").unwrap_or_else(|e| panic!("{what}: {e}"));
        assert_eq!(sc.name, "scenario", "{what}");
        assert_eq!(
            sc, paper,
            "{what}: every left-out field at the paper's default"
        );
    }
    let m2 = Scenario::from_toml("[plant]\nm = 2.0\n", "m2.toml").unwrap();
    assert_eq!(m2.plant.model.m, 2.0);
    assert_eq!(m2.duration, 10.0);
}
