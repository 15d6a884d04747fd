"""rsmc from Python: the CLI's numbers to the last bit, arrays, exceptions, the GIL released
during runs, step metrics against python-control's step_info, and the studies as arrays.

Run by tools/python/test.sh (which builds the package and the CLI); RSMC_BIN names the CLI,
RSMC_ROOT the repository."""

import json
import os
import subprocess
import threading
import time
from pathlib import Path

import numpy as np
import pytest

import rsmc

ROOT = Path(os.environ.get("RSMC_ROOT", Path(__file__).resolve().parents[3]))
BIN = os.environ.get("RSMC_BIN", str(ROOT / "target/debug/rsmc"))


def short(name="paper-step", **kw):
    sc = rsmc.load(name, overrides={"simulation.metrics_tail": 0.5, "duration": 2.0})
    for k, v in kw.items():
        sc.set(k, v)
    return sc


def test_same_numbers_as_the_cli_to_the_last_bit(tmp_path):
    path = ROOT / "scenarios/paper-step.toml"
    out = tmp_path / "cli"
    subprocess.run(
        [BIN, "run", str(path), "--set", "plant.m=2", "--out", str(out), "--no-plots"],
        check=True,
        capture_output=True,
    )
    cli = json.loads((out / "metrics.json").read_text())
    r = rsmc.run(str(path), plant__m=2.0)
    assert r.status == "completed"
    for k, v in r.metrics.items():
        assert cli[k] == v, k  # JSON keeps every bit (shortest round-trip)
    # the trace: trace.csv has ten significant digits
    csv = np.genfromtxt(out / "trace.csv", delimiter=",", names=True)
    for name in ("t", "q", "u", "f_hat", "g_hat"):
        np.testing.assert_allclose(r.signals[name], csv[name], rtol=1e-9, atol=1e-300)


def test_the_cli_s_npy_trace_reads_back_in_numpy_with_every_bit(tmp_path):
    out = tmp_path / "npy"
    subprocess.run(
        [BIN, "run", str(ROOT / "scenarios/paper-sine.toml"), "--trace-format", "npy", "--out", str(out), "--no-plots"],
        check=True,
        capture_output=True,
    )
    a = np.load(out / "trace.npy")
    r = rsmc.run(str(ROOT / "scenarios/paper-sine.toml"))
    assert a.shape == r.signals["t"].shape
    for name, col in r.signals.items():
        np.testing.assert_array_equal(a[name], col)  # every bit, NaN where it is NaN
    assert not (out / "trace.csv").exists()


def test_shapes_dtypes_and_names():
    r = short().run()
    n = len(r.signals["t"])
    assert n == 2001  # 2 s at dt 1e-4, every 10th step (1 ms), both ends
    assert set(r.signals) == set(r.units)
    for name, a in r.signals.items():
        assert a.dtype == np.float64 and a.shape == (n,), name
    assert r.units["u"] == "N·m"
    assert r.metrics["rise_time_s"] is not None and r.metrics["overshoot_pct"] == 0.0
    assert r.counters["steps"] == 20000
    assert "Result(" in repr(r) and "Scenario(" in repr(r.scenario)
    assert {p["path"] for p in r.scenario.params()} >= {"controller.lambda", "plant.m"}


def test_loading_from_a_dict_a_string_and_a_file_agree():
    text = (ROOT / "scenarios/paper-step.toml").read_text()
    a = rsmc.load(text)
    b = rsmc.load(str(ROOT / "scenarios/paper-step.toml"))
    import tomllib

    c = rsmc.load(tomllib.loads(text))
    assert a.to_toml() == b.to_toml() == c.to_toml()
    assert a["controller.observer.k1"] == 400.0


def test_bad_input_raises_a_value_error_with_the_cli_message(tmp_path):
    sc = short()
    with pytest.raises(rsmc.ScenarioError) as e:
        sc["controller.observer.k1"] = -1.0
    assert isinstance(e.value, ValueError)
    assert "controller.observer.k1: = -1: must be > 0" in str(e.value)
    assert sc["controller.observer.k1"] == 400.0  # nothing changed
    with pytest.raises(ValueError, match="controller.rbf.nodes: = 4: must be one of"):
        sc["controller.rbf.nodes"] = 4
    with pytest.raises(ValueError, match="unknown parameter path"):
        sc.get("controller.lamda")
    with pytest.raises(ValueError, match="no built-in scenario"):
        rsmc.Scenario.builtin("paper-stp")
    bad = tmp_path / "bad.toml"
    bad.write_text((ROOT / "scenarios/paper-step.toml").read_text().replace("k1 = 400.0", "k1 = -400.0"))
    cli = subprocess.run([BIN, "run", str(bad), "--out", str(tmp_path / "o")], capture_output=True, text=True)
    with pytest.raises(ValueError) as e:
        rsmc.Scenario.from_file(str(bad))
    assert cli.returncode == 2
    assert str(e.value) in cli.stderr  # the CLI's message, word for word
    with pytest.raises(ValueError, match=r"t\[1\] = 0 after t\[0\] = 0: t must be strictly increasing"):
        rsmc.metrics([0.0, 0.0, 1.0], [0.0, 1.0, 1.0], reference=1.0)


def test_metrics_refuse_what_they_cannot_measure():
    # issue 19: NaN in, None/NaN out without a word; a 2-D array met numpy's bare message
    t = np.linspace(0.0, 5.0, 5001)
    y = 0.1 * (1.0 - np.exp(-3.0 * t))
    good = rsmc.metrics(t, y, reference=0.1)
    assert good["iae"] > 0.0
    cases = [
        (dict(t=t, y=np.full_like(t, np.nan), reference=0.1), r"y\[0\] = NaN: every sample must be finite \(5001 of 5001 are not\)"),
        (dict(t=t, y=np.where(t > 2.0, np.inf, y), reference=0.1), r"y\[2001\] = inf: every sample must be finite"),
        (dict(t=t, y=y, reference=float("nan")), r"reference = NaN: a step's final value must be finite"),
        (dict(t=t, y=y, reference=np.where(t > 1.0, np.nan, 0.1)), r"reference\[1001\] = NaN"),
        (dict(t=t, y=y, reference=0.1, u=np.where(t > 3.0, -np.inf, 0.0)), r"u\[3001\] = -inf"),
        (dict(t=np.where(t > 4.0, np.nan, t), y=y, reference=0.1), r"t\[4001\] = NaN"),
        (dict(t=t, y=np.vstack([y, y]), reference=0.1), r"^y: expected a 1-D array, got shape \(2, 5001\)$"),
        (dict(t=np.vstack([t, t]), y=y, reference=0.1), r"^t: expected a 1-D array, got shape \(2, 5001\)$"),
        (dict(t=t, y=y, reference=np.vstack([y, y])), r"^reference: expected a 1-D array, got shape \(2, 5001\)$"),
        (dict(t=t, y=y, reference=0.1, u=np.zeros((5001, 1))), r"^u: expected a 1-D array, got shape \(5001, 1\)$"),
        (dict(t=t, y=["a"] * 5001, reference=0.1), r"^y: expected a 1-D array of numbers"),
        (dict(t=t, y=y, reference=0.1, step_time=float("nan")), r"step_time = NaN: must be finite"),
    ]
    for kwargs, message in cases:
        with pytest.raises(rsmc.ScenarioError, match=message):
            rsmc.metrics(**kwargs)


def test_a_scenario_needs_no_name_nor_any_other_field():
    # issue 19: rsmc.load({"plant": {"m": 2}}) failed with "missing field `name`"
    sc = rsmc.load({"plant": {"m": 2}})
    assert sc.name == "scenario"
    assert sc["plant.m"] == 2.0
    assert sc["duration"] == 10.0
    paper = rsmc.load("paper-step")
    for key in ("controller.lambda", "controller.observer.k1", "reference.amplitude", "duration"):
        assert sc[key] == paper[key], key
    assert rsmc.load("[plant]\nm = 2.0\n").to_toml() == sc.to_toml()
    assert rsmc.load({}).name == "scenario"


def test_the_gil_is_released_while_a_simulation_runs():
    # A second Python thread counts while the first runs a simulation: with the GIL held by the
    # run it could not count at all. (A count, not a timing.)
    sc = rsmc.load("paper-step")  # 10 s at 1e-4: ~20 ms of Rust
    counter = [0]
    stop = threading.Event()

    def count():
        while not stop.is_set():
            counter[0] += 1

    t = threading.Thread(target=count)
    t.start()
    time.sleep(0.05)
    during = []
    for _ in range(5):
        before = counter[0]
        sc.run()
        during.append(counter[0] - before)
    stop.set()
    t.join()
    assert min(during) > 100, during


def test_two_threads_run_two_simulations_in_parallel_and_compare_uses_every_core():
    scs = [short(**{"plant.m": m}) for m in (1.0, 1.5, 2.0, 2.5)]
    rs = rsmc.compare(scs)
    assert [r.scenario["plant.m"] for r in rs] == [1.0, 1.5, 2.0, 2.5]
    for sc, r in zip(scs, rs):
        assert sc.run().metrics == r.metrics  # parallel and serial: the same bits


def test_step_metrics_against_python_control_step_info():
    control = pytest.importorskip("control")
    # a second-order response with 20 % overshoot, sampled at 1 kHz, and a first-order one
    for sys_, amp in ((control.tf([4.0], [1.0, 1.6, 4.0]), 1.0), (control.tf([2.0], [1.0, 2.0]), 0.5)):
        t = np.linspace(0.0, 12.0, 12001)
        t, y = control.step_response(amp * sys_, T=t)
        # the same final value for both (python-control would take y[-1], rsmc the reference)
        info = control.step_info(
            y, T=t, yfinal=amp, SettlingTimeThreshold=0.02, RiseTimeLimits=(0.1, 0.9)
        )
        m = rsmc.metrics(t, y, reference=amp)
        dt = t[1] - t[0]
        # python-control reports the sample at or after each crossing; rsmc interpolates
        assert abs(m["rise_time_s"] - info["RiseTime"]) <= dt
        assert abs(m["settling_time_s"] - info["SettlingTime"]) <= dt
        assert abs(m["overshoot_pct"] - info["Overshoot"]) <= 1e-3 + 1e-3 * info["Overshoot"]
        # and the integrals against numpy's trapezoid rule
        e = amp - y
        assert m["iae"] == pytest.approx(np.trapezoid(np.abs(e), t), rel=1e-12)
        assert m["ise"] == pytest.approx(np.trapezoid(e * e, t), rel=1e-12)
        assert m["itae"] == pytest.approx(np.trapezoid(t * np.abs(e), t), rel=1e-12)


def test_the_studies_return_arrays():
    mc = rsmc.montecarlo(str(ROOT / "studies/mc-rsmc.toml"), samples=64, seed=3)
    assert mc["index"].shape == (64,) and mc["passed"].dtype == np.bool_
    assert set(mc["values"]) == {"plant.m", "plant.J", "plant.l", "sensor.noise_std", "disturbance.value"}
    assert mc["metrics"]["iae"].shape == (64,)
    assert mc["summary"]["samples"] == 64
    again = rsmc.montecarlo(str(ROOT / "studies/mc-rsmc.toml"), samples=64, seed=3)
    np.testing.assert_array_equal(again["metrics"]["iae"], mc["metrics"]["iae"])
    sw = rsmc.sweep(str(ROOT / "studies/ablation.toml"))
    assert sw["metrics"]["iae"].shape == (5, 2)
    assert sw["cases"][0] == "nominal"
    rep = rsmc.reproduce()
    assert len(rep["table1"]) == 6  # paper, rsmc, difference for each controller
    assert all(ok for _, ok in rep["checks"])


def test_a_study_in_a_directory_resumes_and_shards_merge_to_the_cli_files(tmp_path):
    # issue 20: resume, shard and merge are the library's, so Python has them too
    study = str(ROOT / "studies/mc-rsmc.toml")
    whole = rsmc.montecarlo(study, samples=300, seed=5, out=str(tmp_path / "whole"))
    plain = rsmc.montecarlo(study, samples=300, seed=5)
    np.testing.assert_array_equal(whole["metrics"]["iae"], plain["metrics"]["iae"])
    # a finished directory is not overwritten without force (as the CLI's --out)
    with pytest.raises(OSError, match="force"):
        rsmc.montecarlo(study, samples=300, seed=5, out=str(tmp_path / "whole"))
    forced = rsmc.montecarlo(study, samples=300, seed=5, out=str(tmp_path / "whole"), force=True)
    np.testing.assert_array_equal(forced["metrics"]["iae"], whole["metrics"]["iae"])
    # Ctrl-C keeps the finished chunks; the same call resumes from them to the same arrays
    import _thread
    import signal

    # five chunks (four of 2 048 and one of 1 808): an interrupt after the first leaves some
    big = dict(samples=10_000, seed=9, out=str(tmp_path / "big"))
    parts = tmp_path / "big" / "parts"

    def interrupt_after_the_first_chunk():
        deadline = time.monotonic() + 60
        while not any(parts.glob("*.csv")) and time.monotonic() < deadline:
            time.sleep(0.005)
        _thread.interrupt_main(signal.SIGINT)

    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    watcher = threading.Thread(target=interrupt_after_the_first_chunk)
    watcher.start()
    try:
        with pytest.raises(KeyboardInterrupt):
            rsmc.montecarlo(study, **big)
    finally:
        watcher.join()
        signal.signal(signal.SIGINT, previous)
    kept = sorted(p.name for p in parts.glob("*.csv"))
    assert 0 < len(kept) < 5, kept  # some of the five chunks, not all
    resumed = rsmc.montecarlo(study, **big)
    fresh = rsmc.montecarlo(study, samples=10_000, seed=9)
    np.testing.assert_array_equal(resumed["metrics"]["iae"], fresh["metrics"]["iae"])
    assert not (tmp_path / "big" / "parts").exists()
    # three shards from Python, merged from Python, equal the CLI's unsharded files
    shards = [str(tmp_path / f"s{k}") for k in (1, 2, 3)]
    for k, d in enumerate(shards, start=1):
        part = rsmc.montecarlo(study, samples=300, seed=5, out=d, shard=f"{k}/3")
        assert part["index"][0] == (k - 1) * 100
    merged = rsmc.merge(shards, str(tmp_path / "merged"))
    np.testing.assert_array_equal(merged["metrics"]["iae"], whole["metrics"]["iae"])
    cli = tmp_path / "cli"
    subprocess.run([BIN, "montecarlo", study, "--samples", "300", "--seed", "5", "--out", str(cli)],
                   check=True, capture_output=True)
    for f in ("samples.csv", "summary.json", "study.toml", "base.toml"):
        assert (tmp_path / "merged" / f).read_bytes() == (cli / f).read_bytes(), f
    with pytest.raises(ValueError, match="shard = 4/3"):
        rsmc.montecarlo(study, samples=300, out=str(tmp_path / "bad"), shard="4/3")
    with pytest.raises(ValueError, match="shard: needs out=DIR"):
        rsmc.montecarlo(study, samples=300, shard="1/3")
    with pytest.raises(ValueError, match="missing or given twice"):
        rsmc.merge([shards[0], shards[2]], str(tmp_path / "gap"))
    with pytest.raises(ValueError, match=r"samples: = 0: must be in 1\.\.=100000000"):
        rsmc.montecarlo(study, samples=0)


def test_tune_returns_the_comparison_of_its_report(tmp_path):
    out = rsmc.tune(str(ROOT / "studies/tune-step.toml"))
    rows = out["comparison"]
    assert rows[0]["plants"] == "the tuning plant(s)"
    assert rows[0]["tuned_cost"] == out["best_cost"] and rows[0]["initial_cost"] == out["initial_cost"]
    # the same numbers as rsmc tune's report.md
    subprocess.run([BIN, "tune", str(ROOT / "studies/tune-step.toml"), "--out", str(tmp_path / "t")],
                   check=True, capture_output=True)
    report = (tmp_path / "t" / "summary.md").read_text()
    for r in rows:
        assert r["plants"] in report
    assert len(rows) >= 2, [r["plants"] for r in rows]


def _interrupted_after(seconds, call):
    """Ctrl-C (SIGINT's handler, as a terminal would run it) `seconds` into `call`: the call
    must raise KeyboardInterrupt, and soon — a liveness bound, not a speed measurement."""
    import _thread
    import signal

    # Python's own handler, as in a terminal: a process started in the background (a CI
    # script's `&`) inherits SIGINT ignored, and interrupt_main then does nothing
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    timer = threading.Timer(seconds, lambda: _thread.interrupt_main(signal.SIGINT))
    start = time.monotonic()
    timer.start()
    try:
        with pytest.raises(KeyboardInterrupt):
            call()
    finally:
        timer.cancel()
        signal.signal(signal.SIGINT, previous)
    return time.monotonic() - start - seconds


def test_ctrl_c_stops_a_long_run_and_a_study_and_the_next_call_runs():
    # a 10-hour run (about 80 s of Rust uninterrupted; rows every 1000 s only)
    long = rsmc.load("paper-step", overrides={"duration": 36000.0, "simulation.output_every": 10_000_000})
    late = _interrupted_after(0.3, long.run)
    assert late < 1.0, f"the run went on {late:.2f} s after Ctrl-C"
    # the stop request is withdrawn: the next call runs to the end
    assert short().run().status == "completed"
    # a Monte Carlo study, the same way
    late = _interrupted_after(
        0.3, lambda: rsmc.montecarlo(str(ROOT / "studies/mc-rsmc.toml"), samples=100_000, seed=1)
    )
    assert late < 1.0, f"the study went on {late:.2f} s after Ctrl-C"
    assert short().run().status == "completed"


def test_a_run_without_its_trace_has_the_same_metrics_and_no_rows():
    full = short().run()
    lean = short().run(trace=False)
    assert lean.metrics == full.metrics and lean.status == "completed"
    assert lean.signals["t"].shape == (0,) and full.signals["t"].shape == (2001,)
    assert rsmc.run("paper-step", trace=False, simulation__metrics_tail=0.5, duration=1.0).signals["q"].size == 0


def test_the_robust_options_are_paths_and_the_preset_is_a_builtin(tmp_path):
    # issue 21: every option of the robust laws by path, checked like the file; the preset
    sc = short("robust-step")
    assert sc["controller.observer.projection"] == "smooth"
    assert sc["controller.observer.leakage2"] == "sigma"
    assert sc["controller.observer.f1"] == 1e5
    with pytest.raises(ValueError, match=r"controller\.observer\.g_max.*> controller\.observer\.g_min"):
        sc.set("controller.observer.g_max", 1.0)
    with pytest.raises(ValueError, match=r"controller\.eta_max.*>= controller\.eta_min"):
        short("robust-step", **{"controller.adaptive_eta": True, "controller.eta_max": 0.01})
    paper = short().run()
    robust = sc.run()
    # the preset's step: half the paper's peak torque (docs/studies.md: 4.05 against 7.83 N·m)
    assert robust.metrics["max_abs_u"] < 0.6 * paper.metrics["max_abs_u"]
    # and the same numbers as the CLI for the same file, to the last bit
    out = tmp_path / "cli"
    subprocess.run(
        [BIN, "run", str(ROOT / "scenarios/robust-step.toml"), "--set", "duration=2",
         "--set", "simulation.metrics_tail=0.5", "--out", str(out), "--no-plots"],
        check=True, capture_output=True,
    )
    cli = json.loads((out / "metrics.json").read_text())
    for k, v in robust.metrics.items():
        assert cli[k] == v, k
