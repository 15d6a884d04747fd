"""Studies on arm scenarios from Python (docs/arms.md section 9): rsmc.montecarlo, rsmc.sweep
and rsmc.tune take an arm study file as the CLI does, with the arm's metrics; a sample's
metrics are those of rsmc.run_arm on the sample's scenario, and a tuning's best is an arm
scenario file's text."""

import os
from pathlib import Path

import numpy as np

import rsmc

ROOT = Path(os.environ.get("RSMC_ROOT", Path(__file__).resolve().parents[3]))
BASE = ROOT / "scenarios/arms/planar-quintic.toml"
SET = """[set]
duration = 1.0
"simulation.substeps" = 2
"simulation.metrics_tail" = 0.5
"reference.t0" = 0.1
"reference.duration" = 0.6
"plant.payload.t" = 0.3
"""


def test_an_arm_monte_carlo_sample_is_run_arm_of_its_values(tmp_path):
    study = tmp_path / "mc.toml"
    study.write_text(
        f'name = "amc"\nscenario = "{BASE}"\nsamples = 4\nseed = 1\n{SET}'
        '[vary."plant.payload.mass"]\ndist = "uniform"\nlow = 0.0\nhigh = 4.0\n'
        '[pass]\nmax_e_tail = { max = 5e-3 }\n'
    )
    out = rsmc.montecarlo(str(study))
    assert out["summary"]["samples"] == 4
    assert "joints[1].max_e_tail" in out["metrics"]
    masses = out["values"]["plant.payload.mass"]
    assert len(set(masses.tolist())) == 4
    # sample 0 again, through run_arm with the drawn mass and the study's set
    over = {
        "duration": 1.0,
        "simulation.substeps": 2.0,
        "simulation.metrics_tail": 0.5,
        "reference.t0": 0.1,
        "reference.duration": 0.6,
        "plant.payload.t": 0.3,
        "plant.payload.mass": float(masses[0]),
    }
    run = rsmc.run_arm(str(BASE), over)
    tails = [j["max_e_tail"] for j in run["metrics"]]
    assert out["metrics"]["max_e_tail"][0] == max(tails)
    assert out["metrics"]["joints[0].iae"][0] == run["metrics"][0]["iae"]
    assert bool(out["passed"][0]) == (max(tails) <= 5e-3)


def test_an_arm_sweep_and_tuning(tmp_path):
    sweep = tmp_path / "sw.toml"
    sweep.write_text(
        f'name = "asw"\nscenario = "{BASE}"\nmetrics = ["max_e_tail", "joints[1].max_u"]\n{SET}'
        '[[axis]]\npath = "plant.payload.mass"\nvalues = [0.0, 2.0, 4.0]\n'
    )
    sw = rsmc.sweep(str(sweep))
    assert sw["metrics"]["joints[1].max_u"].shape == (1, 3)
    assert np.all(np.isfinite(sw["metrics"]["max_e_tail"]))
    tune = tmp_path / "tu.toml"
    tune.write_text(
        f'name = "atu"\nscenario = "{BASE}"\nmethod = "cmaes"\npopulation = 4\n'
        f'generations = 2\nseed = 3\n{SET}'
        '[[param]]\npath = "joints[1].controller.m0"\nlow = 2.0\nhigh = 200.0\nscale = "log"\n'
        "[objective]\niae_sum = 1.0\n"
    )
    t = rsmc.tune(str(tune))
    assert t["best_scenario"] is None
    assert "[arm]" in t["best_toml"] and "m0 = " in t["best_toml"]
    assert t["best_cost"] <= t["initial_cost"]
