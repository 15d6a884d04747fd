//! rsmc's arm dynamics against Pinocchio's answers, committed in
//! `tests/fixtures/arms/pinocchio-ROBOT.csv` by `crates/rsmc-py/tests/test_arms.py` (which
//! checks them against Pinocchio itself, and 1 000 states live, in the Python stage of CI).
//! Here without Python: a change that breaks the agreement fails `cargo test`.
//!
//! Tolerance 1e-10 normwise (‖rsmc − pin‖∞ / ‖pin‖∞ per sample), as the issue states; the
//! measured worst is ~1e-14 (docs/arms/pinocchio.json), so rounding alone is far below it.

use std::path::Path;

use rsmc_core::arm::{JointVector, MAX_JOINTS};
use rsmc_sim::scenario::urdf::load_urdf;

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .unwrap()
        .parent()
        .unwrap()
}

fn rel(got: &[f64], want: &[f64]) -> f64 {
    let d = got
        .iter()
        .zip(want)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    let s = want.iter().map(|b| b.abs()).fold(0.0, f64::max);
    d / s.max(f64::MIN_POSITIVE)
}

fn jv(x: &[f64]) -> JointVector<f64> {
    let mut v = [0.0; MAX_JOINTS];
    v[..x.len()].copy_from_slice(x);
    v
}

#[test]
fn every_shipped_urdf_agrees_with_pinocchio() {
    let mut robots = 0;
    for entry in std::fs::read_dir(root().join("robots")).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_none_or(|e| e != "urdf") {
            continue;
        }
        let stem = path.file_stem().unwrap().to_string_lossy().into_owned();
        let fixture = root().join(format!(
            "crates/rsmc-sim/tests/fixtures/arms/pinocchio-{stem}.csv"
        ));
        let text = std::fs::read_to_string(&fixture).unwrap_or_else(|e| {
            panic!(
                "{}: {e} (RSMC_BLESS=1 in the Python tests writes it)",
                fixture.display()
            )
        });
        let arm = load_urdf(&path).unwrap().arm;
        let n = arm.n();
        let mut rows = 0;
        for line in text.lines().skip(2) {
            let x: Vec<f64> = line.split(',').map(|c| c.parse().unwrap()).collect();
            assert_eq!(x.len(), 7 * n + n * n, "{stem}: columns");
            let col = |k: usize| &x[k * n..(k + 1) * n];
            let (q, v, a, tau) = (jv(col(0)), jv(col(1)), jv(col(2)), jv(col(3)));
            let checks = [
                ("rnea", arm.rnea(&q, &v, &a)[..n].to_vec(), col(4).to_vec()),
                ("aba", arm.aba(&q, &v, &tau)[..n].to_vec(), col(5).to_vec()),
                (
                    "gravity",
                    arm.gravity_torques(&q)[..n].to_vec(),
                    col(6).to_vec(),
                ),
                (
                    "crba",
                    arm.crba(&q)[..n]
                        .iter()
                        .flat_map(|r| r[..n].to_vec())
                        .collect(),
                    x[7 * n..].to_vec(),
                ),
            ];
            for (what, got, want) in checks {
                let r = rel(&got, &want);
                assert!(r <= 1e-10, "{stem} row {rows}: {what} differs by {r:e}");
            }
            rows += 1;
        }
        assert_eq!(rows, 25, "{stem}");
        robots += 1;
    }
    assert!(robots >= 2, "the planar arm and the UR5 at least");
}
