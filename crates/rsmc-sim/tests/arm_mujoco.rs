//! rsmc's closed loops on the shipped arms against MuJoCo's simulation of the same loops,
//! committed in `docs/arms/mujoco.json` by `crates/rsmc-py/tests/test_mujoco.py` (which closes
//! rsmc's controllers around MuJoCo step by step in the Python stage of CI). Here without
//! Python: [`ArmLoop`] with the same arm, move, laws and periods must reproduce MuJoCo's
//! per-joint IAE and max |e| of the smooth laws (computed torque, PID, SMC) to 1e-8 relative
//! (measured agreement ≤ 1e-10; the conventions made equal are listed in that test).

use rsmc_core::arm::Friction;
use rsmc_sim::scenario::urdf::load_urdf;
use rsmc_sim::sim::arm::{ArmLaw, ArmLoop, JointReference};
use rsmc_sim::sim::cancel::Cancel;

fn root() -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

#[test]
fn the_smooth_laws_reproduce_mujocos_closed_loops() {
    let text = std::fs::read_to_string(root().join("docs/arms/mujoco.json")).unwrap();
    let res: serde_json::Value = serde_json::from_str(&text).unwrap();
    let setup = &res["setup"];
    let (dt, substeps, duration) = (
        setup["dt"].as_f64().unwrap(),
        setup["substeps"].as_u64().unwrap() as usize,
        setup["duration"].as_f64().unwrap(),
    );
    let mut checked = 0;
    for robot in ["planar-2link", "ur5"] {
        let mut u = load_urdf(&root().join(format!("robots/{robot}.urdf"))).unwrap();
        let n = u.arm.n();
        // URDF friction off on both sides (test_mujoco.py says why); damping kept
        for i in 0..n {
            let f = *u.arm.friction(i).unwrap();
            u.arm.set_friction(
                i,
                Friction {
                    viscous: f.viscous,
                    coulomb: 0.0,
                },
            );
        }
        let q0: Vec<f64> = (0..n).map(|i| if i == 1 { -0.5 } else { 0.2 }).collect();
        let q1: Vec<f64> = (0..n)
            .map(|i| q0[i] + if i % 2 == 0 { 0.8 } else { -0.6 })
            .collect();
        let refs: Vec<JointReference> = (0..n)
            .map(|i| JointReference::quintic(q0[i], q1[i], 0.5, 2.0))
            .collect();
        for (key, law) in [
            (
                "computed_torque",
                ArmLaw::ComputedTorque {
                    model: Box::new(u.arm),
                    omega: 20.0,
                    zeta: 1.0,
                },
            ),
            ("pid", ArmLaw::pid(&u.arm, &q0, dt)),
            ("smc", ArmLaw::smc(&u.arm, &q0, dt)),
        ] {
            let lp = ArmLoop {
                plant: u.arm,
                q0: q0.clone(),
                references: refs.clone(),
                law,
                dt,
                substeps,
                duration,
                effort: u.joints.iter().map(|j| j.effort).collect(),
                payload_change: None,
                disturbance: None,
            };
            let run = lp.run(1.0, &Cancel::never()).unwrap();
            assert!(!run.diverged);
            let want = &res[robot][key];
            for i in 0..n {
                for (what, got) in [("iae", run.metrics[i].iae), ("max_e", run.metrics[i].max_e)] {
                    let w = want[what][i].as_f64().unwrap();
                    let rel = (got - w).abs() / w.abs();
                    assert!(
                        rel <= 1e-8,
                        "{robot} {key} joint {i} {what}: rsmc {got:e}, MuJoCo {w:e} ({rel:e})"
                    );
                }
            }
            checked += 1;
        }
    }
    assert_eq!(checked, 6);
}
