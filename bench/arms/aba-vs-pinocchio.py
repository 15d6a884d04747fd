#!/usr/bin/env python3
"""ABA of the shipped 6-joint arm (robots/ur5.urdf), rsmc against Pinocchio, side by side in
one run: each through its Python binding per call (numpy arrays in and out), and each
binding's per-call overhead measured with a call that converts arrays the same way but does
no dynamics (rsmc: `Arm.friction(v)`, one array in and out; Pinocchio: `pin.integrate(model,
q, v)`, two in and one out, a few additions for revolute joints), so that the ratio of the dynamics themselves can be read off. The
native rsmc figure comes from `cargo run --release -p rsmc-sim --example arm_bench` (printed
beside when the binary exists). Median of 7 repeats of 20 000 calls; prints ratios.

Usage: python bench/arms/aba-vs-pinocchio.py  (in a venv with `pin` and the rsmc package)"""
import os
import statistics
import subprocess
import time
from pathlib import Path

import numpy as np
import pinocchio as pin

import rsmc

ROOT = Path(__file__).resolve().parents[2]
URDF = str(ROOT / "robots/ur5.urdf")
CALLS, REPEATS = 20000, 7


def per_call(f):
    times = []
    for _ in range(REPEATS):
        t0 = time.perf_counter()
        for _ in range(CALLS):
            f()
        times.append((time.perf_counter() - t0) / CALLS)
    return statistics.median(times) * 1e6


model = pin.buildModelFromUrdf(URDF)
data = model.createData()
arm = rsmc.Arm.from_urdf(URDF)
rng = np.random.default_rng(1)
q, v, tau = rng.uniform(-1, 1, 6), rng.uniform(-1, 1, 6), rng.uniform(-5, 5, 6)
assert np.allclose(pin.aba(model, data, q, v, tau), arm.aba(q, v, tau), rtol=1e-12, atol=1e-12)

rows = [
    ("pinocchio aba (Python, per call)", per_call(lambda: pin.aba(model, data, q, v, tau))),
    ("rsmc aba (Python, per call)", per_call(lambda: arm.aba(q, v, tau))),
    ("pinocchio binding overhead (pin.integrate)", per_call(lambda: pin.integrate(model, q, v))),
    ("rsmc binding overhead (Arm.friction)", per_call(lambda: arm.friction(v))),
]
for name, us in rows:
    print(f"{name:45s} {us:7.3f} us")
pin_net = rows[0][1] - rows[2][1]
ours_net = rows[1][1] - rows[3][1]
print(f"ratio rsmc / pinocchio, per call through Python:      {rows[1][1] / rows[0][1]:.2f}")
print(f"ratio rsmc / pinocchio, overheads subtracted:         {ours_net / pin_net:.2f}")
exe = ROOT / "target/release/examples/arm_bench"
if exe.exists():
    out = subprocess.run([str(exe)], cwd=ROOT, capture_output=True, text=True).stdout
    print("rsmc native (Rust, no binding):", out.strip())
