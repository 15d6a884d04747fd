"""rsmc: robust sliding-mode control of robot joints with an adaptive RBF-neural-network observer.

The RSMC-NQ-ARBFNN-O controller of Tan, Tien & Tung (eq. 38 on the observer of eqs. 8-10, for
the single-link robot of eqs. 1-3), simulated at Rust speed, with numpy arrays in and out::

    import rsmc
    sc = rsmc.Scenario.builtin("paper-step")
    sc["plant.m"] = 2.0                    # any parameter by its dotted path
    r = sc.run()                           # the GIL is released while it runs
    r.signals["q"], r.metrics["iae"]

    rsmc.metrics(t, y, reference=0.1)      # step metrics, IAE/ISE/ITAE for any (t, y) data

Bad input raises :class:`ScenarioError`, a :class:`ValueError`, with the message the ``rsmc``
command prints: the parameter path, the value and the allowed range. The model, its equations
and every default with its source are in the repository's ``docs/model.md``.
"""

from __future__ import annotations

import json as _json
import os as _os
from typing import Any, Mapping, Sequence

from . import _rsmc
from ._rsmc import Arm, ArmController, Result, Scenario, ScenarioError, run_arm

__all__ = [
    "Arm",
    "ArmController",
    "run_arm",
    "Scenario",
    "Result",
    "ScenarioError",
    "load",
    "run",
    "compare",
    "metrics",
    "reproduce",
    "montecarlo",
    "merge",
    "sweep",
    "tune",
    "stl",
    "SUPPORTED_NODES",
]

SUPPORTED_NODES: list[int] = _rsmc.supported_nodes()
"""The RBF node counts the network supports (``controller.rbf.nodes``)."""


def load(source: str | Mapping[str, Any] | Scenario, **overrides: Any) -> Scenario:
    """A scenario from an existing file path (or one ending in ``.toml``), TOML text, a built-in
    name (``"paper-step"``) or a dict laid out as the TOML file, with ``overrides`` set by path (``controller__lambda=30`` for
    ``controller.lambda``; or pass a dict as ``overrides={"controller.lambda": 30}``)."""
    if isinstance(source, Scenario):
        sc = Scenario.from_toml(source.to_toml(), source.name)
    elif isinstance(source, Mapping):
        sc = Scenario.from_json(_json.dumps(dict(source)))
    elif _os.path.exists(source) or source.endswith(".toml"):
        sc = Scenario.from_file(source)
    elif "\n" in source or "=" in source:
        sc = Scenario.from_toml(source)
    else:
        sc = Scenario.builtin(source)
    extra = overrides.pop("overrides", None) or {}
    for key, value in {**extra, **{k.replace("__", "."): v for k, v in overrides.items()}}.items():
        sc.set(key, value)
    return sc


def run(source: str | Mapping[str, Any] | Scenario, trace: bool = True, **overrides: Any) -> Result:
    """Loads (see :func:`load`) and runs one scenario; the GIL is released during the run.
    With ``trace=False`` no row is kept (metrics, counters and notes only, in memory that does
    not grow with the run)."""
    return load(source, **overrides).run(trace=trace)


def compare(scenarios: Sequence[str | Mapping[str, Any] | Scenario]) -> list[Result]:
    """Runs several scenarios on every core (the GIL released), results in order."""
    return _rsmc.run_many([load(s) for s in scenarios])


def metrics(t, y, reference, u=None, step_time: float = 0.0, tail: float | None = None) -> dict:
    """Step metrics, IAE/ISE/ITAE, RMSE and a chattering index of any sampled response.

    ``t`` (s, strictly increasing) and ``y`` (rad) are float64 arrays of one length;
    ``reference`` is a number (a step from 0 to it at ``step_time``: rise, settling and overshoot
    are computed) or an array of the reference at each sample; ``u`` (N·m) gives max|u|, the
    control energy and the total variation of u per second. The conventions are the CLI's
    (docs/model.md, "Metrics"): the 10-90 % rise time and the 2 % settling time are interpolated
    between samples, the integrals are trapezoidal, ``rmse_tail`` covers the last ``tail`` seconds
    (default: a fifth of the record).

    Every sample of ``t``, ``y``, ``reference`` and ``u`` must be finite: a NaN or an infinity
    raises :class:`ScenarioError` (a ``ValueError``) naming the argument and the first bad index,
    as does an array that is not 1-D (``y: expected a 1-D array, got shape (2, 5001)``).
    """
    import numpy as _np

    t = _one_d("t", t)
    y = _one_d("y", y)
    if _np.ndim(reference) == 0:
        reference = float(reference)
    else:
        reference = _one_d("reference", reference)
    if u is not None:
        u = _one_d("u", u)
    return _rsmc.metrics(t, y, reference, u=u, step_time=step_time, tail=tail)


def _one_d(name: str, a):
    """``a`` as a contiguous float64 vector, or a :class:`ScenarioError` naming ``name``."""
    import numpy as _np

    try:
        arr = _np.ascontiguousarray(a, dtype=_np.float64)
    except (TypeError, ValueError) as e:
        raise ScenarioError(f"{name}: expected a 1-D array of numbers ({e})") from None
    if arr.ndim != 1:
        raise ScenarioError(f"{name}: expected a 1-D array, got shape {arr.shape}")
    return arr


def reproduce() -> dict:
    """The paper's experiments: Table 1 (rows as dicts) and the acceptance checks."""
    return _rsmc.reproduce()


def montecarlo(
    path: str,
    samples: int | None = None,
    seed: int | None = None,
    out: str | None = None,
    shard: str | None = None,
    force: bool = False,
) -> dict:
    """A Monte Carlo study file (see docs/studies.md) on every core: per-sample arrays
    (``index``, ``seed``, ``passed``, ``values[path]``, ``metrics[name]``) and the ``summary``.

    With ``out=DIR`` the study runs into that directory as ``rsmc montecarlo --out DIR`` does
    (``study.toml``, ``base.toml``, ``samples.csv``, ``summary.json``, no figures): finished
    chunks are kept there, so the same call after a Ctrl-C resumes where it stopped.
    ``shard="K/N"`` (with ``out``) runs shard K of N; :func:`merge` joins the shards."""
    return _rsmc.montecarlo(path, samples=samples, seed=seed, out=out, shard=shard, force=force)


def merge(dirs: Sequence[str], out: str, force: bool = False) -> dict:
    """The shard directories of one Monte Carlo study (``montecarlo(..., out=D, shard="K/N")``
    or ``rsmc montecarlo --shard``) joined into ``out``: the files and the arrays of one
    unsharded run. Shards of another study, of another split, missing or repeated are refused."""
    return _rsmc.merge([str(d) for d in dirs], str(out), force=force)


def sweep(path: str) -> dict:
    """A sweep file on every core: ``metrics[name]`` arrays of ``shape`` (cases, axis values…)."""
    import numpy as _np

    out = _rsmc.sweep(path)
    out["metrics"] = {k: _np.asarray(v).reshape(out["shape"]) for k, v in out["metrics"].items()}
    return out


def tune(path: str) -> dict:
    """A tuning file: the ``best`` and ``initial`` parameters by path, their costs, the history
    as arrays (``cost``, ``generation``, ``x[path]``), ``best_toml`` (the tuned scenario file's
    text, single link or arm), ``best_scenario`` (a single link's as a ``Scenario``; ``None``
    for an arm: run ``best_toml`` with ``run_arm``), and ``comparison``:
    the tuned against the initial parameters on the tuning plants, on each scenario of the
    file's ``compare`` list and on the held-out plants — rows of ``plants``,
    ``initial_cost``, ``tuned_cost``, ``initial_metrics``, ``tuned_metrics`` (the numbers of
    ``rsmc tune``'s report)."""
    return _rsmc.tune(path)


def stl(spec: str, t: Sequence[float], signals: Mapping[str, Sequence[float]]):
    """The robustness of a requirement in Signal Temporal Logic at every sample of a trace
    (docs/requirements.md): ``spec`` such as ``"always[2,5](abs(e) <= 2e-3)"``, ``t`` the
    sample times (a fixed period, s), ``signals`` the columns by name. Returns a numpy array;
    element 0 is the requirement's robustness (>= 0 satisfied). Discrete-time semantics, those
    of rtamt's offline monitor."""
    import numpy as _np

    cols = {k: [float(x) for x in _np.asarray(v, dtype=float).ravel()] for k, v in signals.items()}
    return _rsmc.stl(spec, [float(x) for x in t], cols)

