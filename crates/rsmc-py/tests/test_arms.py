"""Arms against references no one here wrote: rsmc's RNEA, ABA, CRBA and gravity of every
shipped URDF (robots/*.urdf) against Pinocchio's at 1 000 random states and torques each.

Agreement is measured normwise per sample, ||rsmc - pin||_inf / ||pin||_inf (an entry-wise
ratio is meaningless for entries that are structurally zero), and must be <= 1e-10 in f64; the
worst value per quantity is written to docs/arms/pinocchio.json. The committed fixture
crates/rsmc-sim/tests/fixtures/arms/pinocchio-ROBOT.csv (25 of the states with Pinocchio's
answers) is checked here against Pinocchio itself, and read by the Rust test
tests/arm_pinocchio.rs, so a change to the dynamics that breaks agreement fails without Python.
RSMC_BLESS=1 rewrites the fixtures and the summary.

Run by tools/python/test.sh (which installs `pin` from PyPI)."""

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

import rsmc

ROOT = Path(os.environ.get("RSMC_ROOT", Path(__file__).resolve().parents[3]))
ROBOTS = sorted((ROOT / "robots").glob("*.urdf"))
FIXTURES = ROOT / "crates/rsmc-sim/tests/fixtures/arms"
SUMMARY = ROOT / "docs/arms/pinocchio.json"
BLESS = os.environ.get("RSMC_BLESS") == "1"
SAMPLES = 1000
FIXTURE_ROWS = 25
TOL = 1e-10


def states(n, seed):
    """Seeded random states: q within +-pi (the shipped joints' range), q-dot within +-2,
    q-ddot within +-5, tau within +-20."""
    rng = np.random.default_rng(seed)
    for _ in range(SAMPLES):
        yield (
            rng.uniform(-np.pi, np.pi, n),
            rng.uniform(-2, 2, n),
            rng.uniform(-5, 5, n),
            rng.uniform(-20, 20, n),
        )


def pinocchio(model, data, q, v, a, tau):
    m = pin.crba(model, data, q).copy()
    m = np.triu(m) + np.triu(m, 1).T  # Pinocchio fills the upper triangle only
    return {
        "rnea": pin.rnea(model, data, q, v, a).copy(),
        "aba": pin.aba(model, data, q, v, tau).copy(),
        "gravity": pin.computeGeneralizedGravity(model, data, q).copy(),
        "crba": m,
    }


def ours(arm, q, v, a, tau):
    return {
        "rnea": arm.rnea(q, v, a),
        "aba": arm.aba(q, v, tau),
        "gravity": arm.gravity(q),
        "crba": arm.crba(q),
    }


def rel(x, ref):
    return float(np.max(np.abs(x - ref)) / max(np.max(np.abs(ref)), 1e-300))


def header(n):
    cols = []
    for name in ["q", "v", "a", "tau", "rnea", "aba", "gravity"]:
        cols += [f"{name}{i}" for i in range(n)]
    cols += [f"M{i}{j}" for i in range(n) for j in range(n)]
    return cols


@pytest.mark.parametrize("urdf", ROBOTS, ids=[p.stem for p in ROBOTS])
def test_dynamics_agree_with_pinocchio(urdf):
    model = pin.buildModelFromUrdf(str(urdf))
    data = model.createData()
    arm = rsmc.Arm.from_urdf(str(urdf))
    assert (model.nq, model.nv) == (arm.n, arm.n), "only revolute/prismatic joints are shipped"
    assert list(model.names)[1:] == arm.joint_names
    worst = {k: 0.0 for k in ["rnea", "aba", "crba", "gravity"]}
    rows = []
    for k, (q, v, a, tau) in enumerate(states(arm.n, seed=22)):
        ref = pinocchio(model, data, q, v, a, tau)
        got = ours(arm, q, v, a, tau)
        for key in worst:
            worst[key] = max(worst[key], rel(got[key], ref[key]))
        if k < FIXTURE_ROWS:
            rows.append(np.concatenate([q, v, a, tau, ref["rnea"], ref["aba"], ref["gravity"], ref["crba"].ravel()]))
    assert max(worst.values()) <= TOL, worst

    fixture = FIXTURES / f"pinocchio-{urdf.stem}.csv"
    table = np.array(rows)
    if BLESS:
        FIXTURES.mkdir(parents=True, exist_ok=True)
        with fixture.open("w") as f:
            f.write(f"# Pinocchio {pin.__version__}, {urdf.name}, written by crates/rsmc-py/tests/test_arms.py\n")
            f.write(",".join(header(arm.n)) + "\n")
            for r in table:
                f.write(",".join(repr(float(x)) for x in r) + "\n")
        summary = json.loads(SUMMARY.read_text()) if SUMMARY.exists() else {}
        summary[urdf.stem] = {
            "pinocchio": pin.__version__,
            "samples": SAMPLES,
            "max_normwise_relative_difference": worst,
        }
        SUMMARY.write_text(json.dumps(summary, indent=2, sort_keys=True) + "\n")
    # the committed fixture is what Pinocchio says (inputs exact; outputs to its rounding,
    # which may change by a few ulps between Pinocchio builds)
    committed = np.loadtxt(fixture, delimiter=",", comments="#", skiprows=2)
    assert committed.shape == table.shape
    n = arm.n
    np.testing.assert_array_equal(committed[:, : 4 * n], table[:, : 4 * n])
    for c in range(4 * n, table.shape[1]):
        assert rel(committed[:, c], table[:, c]) <= 1e-12, header(n)[c]


def test_the_shipped_urdfs_are_what_their_generator_writes(tmp_path):
    # the generator writes into ROOT/robots; run it on a copy of the script's tree
    (tmp_path / "tools/arms").mkdir(parents=True)
    (tmp_path / "robots").mkdir()
    script = tmp_path / "tools/arms/make-urdfs.py"
    script.write_text((ROOT / "tools/arms/make-urdfs.py").read_text())
    subprocess.run([sys.executable, str(script)], check=True, capture_output=True)
    for p in ROBOTS:
        assert (tmp_path / "robots" / p.name).read_text() == p.read_text(), p.name


def test_bad_arguments_name_the_argument_and_the_allowed_range():
    arm = rsmc.Arm.from_urdf(str(ROOT / "robots/planar-2link.urdf"))
    with pytest.raises(rsmc.ScenarioError, match=r"q: 3 values; allowed: exactly n = 2"):
        arm.rnea(np.zeros(3), np.zeros(2), np.zeros(2))
    with pytest.raises(rsmc.ScenarioError, match=r"tau\[1\]: NaN; allowed: a finite number"):
        arm.aba(np.zeros(2), np.zeros(2), np.array([0.0, np.nan]))
    with pytest.raises(rsmc.ScenarioError, match=r"payload.mass: -1"):
        arm.set_payload(-1.0)
    with pytest.raises(rsmc.ScenarioError, match=r"axis.xyz: \(0, 0, 0\) is zero"):
        rsmc.Arm.from_urdf_text(
            '<robot name="r"><link name="a"/><link name="b"/>'
            '<joint name="j" type="revolute"><parent link="a"/><child link="b"/>'
            '<axis xyz="0 0 0"/></joint></robot>'
        )
    # a payload changes the gravity torques of both joints, and only by its weight
    g0 = arm.gravity(np.zeros(2))
    arm.set_payload(2.0, com=[0.0, 0.0, 0.0])
    g1 = arm.gravity(np.zeros(2))
    np.testing.assert_allclose(g1 - g0, [2.0 * 9.81 * 1.0, 0.0], atol=1e-12)


def test_an_arm_scenario_runs_from_python_as_from_the_cli(tmp_path):
    path = ROOT / "scenarios/arms/planar-quintic.toml"
    bin_ = os.environ.get("RSMC_BIN", str(ROOT / "target/debug/rsmc"))
    out = tmp_path / "cli"
    subprocess.run(
        [bin_, "run", str(path), "--out", str(out), "--no-plots", "--set", "joints[1].controller.f1=5e4"],
        check=True,
        capture_output=True,
    )
    cli = json.loads((out / "metrics.json").read_text())
    r = rsmc.run_arm(str(path), {"joints[1].controller.f1": 5e4})
    assert r["status"] == "completed" and r["joints"] == ["joint1", "joint2"]
    assert r["q"].shape == (4000, 2) and r["u"].dtype == np.float64
    for ours, theirs in zip(r["metrics"], cli["joints"]):
        for k in ["iae", "max_e", "max_e_tail", "max_u", "tv_u"]:
            assert ours[k] == theirs[k], k  # metrics.json keeps every bit
    with pytest.raises(rsmc.ScenarioError, match=r"plant.payload.mass: -1; allowed: >= 0 kg"):
        rsmc.run_arm(str(path), {"plant.payload.mass": -1})
