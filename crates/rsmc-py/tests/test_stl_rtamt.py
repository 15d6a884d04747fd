"""rsmc's STL robustness against rtamt's (PyPI; its discrete-time offline monitor, written by
others): seeded random requirements — every boolean and temporal operator, bounded and
unbounded windows, windows cut by the trace's end, abs and arithmetic in the predicates — on
seeded random traces, compared at every sample to 1e-12 (the operators pick, negate and add
the same floating-point numbers, so they agree to rounding; infinities must be equal).

Time stamps are 0, 1, 2, … (rtamt's default period of 1 s), so the interval bounds are whole
numbers of samples on both sides. Run by tools/python/test.sh (which installs rtamt)."""

import math
import random

import rtamt

import rsmc


def atom(rng):
    c = f"{rng.uniform(-1, 1):.3f}"
    op = rng.choice(["<=", ">=", "<", ">"])
    kind = rng.randrange(4)
    if kind == 0:
        lhs = rng.choice(["x", "y"])
    elif kind == 1:
        lhs = "abs(x - y)"
    elif kind == 2:
        lhs = "x + 2 * y"
    else:
        lhs = "abs(x) - y / 4"
    return f"{lhs} {op} {c}"


def interval(rng):
    if rng.random() < 0.25:
        return ""
    a = rng.randrange(0, 5)
    b = a + rng.randrange(0, 8)
    return f"[{a}, {b}]"


def formula(rng, depth):
    if depth == 0 or rng.random() < 0.2:
        return atom(rng)
    k = rng.randrange(7)
    sub = lambda: formula(rng, depth - 1)  # noqa: E731
    if k == 0:
        return f"not ({sub()})"
    if k == 1:
        return f"({sub()}) and ({sub()})"
    if k == 2:
        return f"({sub()}) or ({sub()})"
    if k == 3:
        return f"({sub()}) implies ({sub()})"
    if k == 4:
        return f"always{interval(rng)} ({sub()})"
    if k == 5:
        return f"eventually{interval(rng)} ({sub()})"
    return f"({sub()}) until{interval(rng)} ({sub()})"


def rtamt_robustness(spec, t, x, y):
    s = rtamt.StlDiscreteTimeOfflineSpecification()
    s.declare_var("x", "float")
    s.declare_var("y", "float")
    s.spec = spec
    s.parse()
    return [v for _, v in s.evaluate({"time": t, "x": x, "y": y})]


def same(a, b):
    if math.isinf(a) or math.isinf(b):
        return a == b
    return abs(a - b) <= 1e-12 * max(1.0, abs(b))


def test_robustness_equals_rtamt_on_random_requirements_and_traces():
    rng = random.Random(2026)
    worst = 0.0
    for case in range(300):
        n = rng.randrange(2, 30)  # rtamt cannot evaluate a one-sample trace
        t = list(range(n))
        x = [rng.uniform(-1, 1) for _ in t]
        y = [rng.uniform(-1, 1) for _ in t]
        spec = formula(rng, 3)
        ours = rsmc.stl(spec, t, {"x": x, "y": y})
        theirs = rtamt_robustness(spec, t, x, y)
        assert len(ours) == len(theirs) == n
        for k in range(n):
            assert same(ours[k], theirs[k]), f"case {case}: {spec} at {k}: {ours[k]} vs {theirs[k]}"
            if not (math.isinf(ours[k]) or math.isinf(theirs[k])):
                worst = max(worst, abs(ours[k] - theirs[k]))
    assert worst <= 1e-12


def test_bad_input_is_named():
    import pytest

    with pytest.raises(rsmc.ScenarioError, match=r"spec: column 6: `\)`: expected a signal"):
        rsmc.stl("x <= )", [0, 1], {"x": [0.0, 1.0]})
    with pytest.raises(rsmc.ScenarioError, match="unknown signal `z`"):
        rsmc.stl("z <= 1", [0, 1], {"x": [0.0, 1.0]})
    with pytest.raises(rsmc.ScenarioError, match="t: .*sampled every"):
        rsmc.stl("x <= 1", [0, 1, 3], {"x": [0.0, 1.0, 2.0]})
