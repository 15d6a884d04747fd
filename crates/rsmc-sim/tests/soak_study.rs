//! The soak study's bookkeeping on a short run: windows, rows, floor time, TV against the
//! run's own metrics, and the file's errors.

use rsmc_sim::studies::soak::{self, Soak};
use rsmc_sim::Cancel;

fn soak_file(body: &str) -> std::path::PathBuf {
    static NEXT: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
    // under the target directory Cargo gives integration tests for their files, not /tmp
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join(format!("rsmc-soak-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let k = NEXT.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let p = dir.join(format!("s{k}.toml"));
    std::fs::write(&p, body).unwrap();
    p
}

const SHORT: &str = r#"
name = "short"
hours = 0.005
window_s = 2.0
[set]
"simulation.dt" = 1e-3
"simulation.output_every" = 1
[[variant]]
name = "paper"
scenario = "builtin:paper-step"
[[variant]]
name = "floored"
scenario = "builtin:paper-step"
set = { "controller.observer.g_min" = 1.99, "controller.observer.g_hat0" = 2.0 }
[[variant]]
name = "robust"
scenario = "builtin:robust-step"
"#;

#[test]
fn windows_cover_the_run_and_agree_with_its_metrics() {
    let s = Soak::from_file(&soak_file(SHORT)).unwrap();
    let results = soak::run(&s, &Cancel::never());
    assert_eq!(results.len(), 3);
    for r in &results {
        // 18 s in windows of 2 s: 9 windows, every step's row and the end row
        assert_eq!(r.windows.len(), 9, "{}", r.name);
        let rows: u64 = r.windows.iter().map(|w| w.rows).sum();
        assert_eq!(rows, 18_001, "{}", r.name);
        // TV over the windows against the engine's own TV(u) (every step, the held u): the
        // windows see the end row's next command too, one increment of at most 2·max|u|
        let (_, sc) = s.variants.iter().find(|(n, _)| *n == r.name).unwrap();
        let m = rsmc_sim::run(sc).output.metrics;
        let tv: f64 = r
            .windows
            .iter()
            .map(|w| w.tv_per_s * w.rows as f64 * 1e-3)
            .sum();
        let want = m.u_total_variation_per_s * sc.duration;
        assert!(
            (tv - want).abs() <= 2.0 * m.max_abs_u + 1e-9 * want,
            "{}: TV {tv} against {want}",
            r.name
        );
        let max_u = r.windows.iter().map(|w| w.max_abs_u).fold(0.0, f64::max);
        assert!(max_u >= m.max_abs_u * (1.0 - 1e-12), "{}", r.name);
        assert!(
            r.windows.iter().all(|w| w.drift_end.is_finite()),
            "{}",
            r.name
        );
    }
    // the paper's law stays off a floor of 0.05 in 18 s; a floor at 1.99 under ĝ(0) = 2 is
    // reached and held
    assert_eq!(results[0].floor_after_settle_s, 0.0);
    assert!(results[1].floor_after_settle_s > 1.0);
    let floor: f64 = results[1].windows.iter().map(|w| w.floor_s).sum();
    assert!(floor >= results[1].floor_after_settle_s);
    let v = soak::verdict(&results[2]).unwrap();
    assert_eq!(v.floor_after_10s, 0.0);
}

#[test]
fn a_bad_soak_file_names_its_field() {
    for (body, field) in [
        (SHORT.replace("hours = 0.005", "hours = 0"), "hours"),
        (
            SHORT.replace("window_s = 2.0", "window_s = 100.0"),
            "window_s",
        ),
        (
            SHORT.replace("name = \"floored\"", "name = \"paper\""),
            "variant[1].name",
        ),
        (
            SHORT.replace("builtin:robust-step", "builtin:robust-stp"),
            "variant[2].scenario",
        ),
        (
            SHORT.replace(
                "\"controller.observer.g_min\" = 1.99",
                "\"controller.observer.g_min\" = -1.0",
            ),
            "variant[1].set.controller.observer.g_min",
        ),
    ] {
        let e = Soak::from_file(&soak_file(&body)).unwrap_err().to_string();
        assert!(e.contains(field), "{field}: {e}");
    }
}

/// The robust preset exists twice — `scenarios/robust-step.toml` and `RsmcNq::robust` (for the
/// C interface and the firmware) — and they must be the same controller.
#[test]
fn the_robust_preset_file_is_the_core_constructor() {
    let sc = rsmc_sim::scenario::builtin::scenario("robust-step").unwrap();
    let rsmc_sim::scenario::spec::ControllerSpec::RsmcNq(c) = &sc.controller else {
        panic!("robust-step is rsmc_nq");
    };
    let from_file = rsmc_sim::scenario::setup::rsmc::<7, 0>(c);
    assert_eq!(from_file, rsmc_core::RsmcNq::<f64, 7>::robust(0.5));
}
