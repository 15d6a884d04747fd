#!/usr/bin/env python3
"""Side by side: rsmc against straightforward Python, scipy and Octave implementations of
the same closed loop (the paper's step case, 10 s). First checks that each agrees with its
rsmc counterpart on the step metrics (relative 1e-3), then times each in this one run and
prints the ratios. Called by run.sh, which builds rsmc and installs what is needed."""
import json
import shutil
import subprocess
import sys
import time

import closed_loop as cl

RSMC = sys.argv[1]  # path to the time_scenario binary
SCEN = sys.argv[2]  # directory with the scenario variants
KEYS = ["rise_time_s", "settling_time_s", "overshoot_pct", "iae", "ise"]


def rsmc(name, repeats):
    out = subprocess.run([RSMC, f"{SCEN}/{name}.toml", str(repeats)], check=True,
                         capture_output=True, text=True).stdout
    return json.loads(out.strip().splitlines()[-1])


def agree(name, ours, ref, tol=1e-3):
    worst = 0.0
    for k in KEYS:
        a, b = ours[k], ref[k]
        d = abs(a - b) if b == 0 else abs(a - b) / abs(b)
        worst = max(worst, d if not (a == 0 and b == 0) else 0.0)
    ok = worst <= tol
    print(f"  {name:<28} worst relative difference {worst:.2e}  {'ok' if ok else 'DISAGREES'}")
    return ok


def timed(f, repeats):
    times, res = [], None
    for _ in range(repeats):
        t = time.perf_counter()
        res = f()
        times.append(time.perf_counter() - t)
    times.sort()
    return res, times[len(times) // 2]


print("== agreement on the step metrics (rise, settling, overshoot, IAE, ISE)")
r_rk4 = rsmc("rk4", 21)
r_ad = rsmc("adaptive", 5)
py_rk4, t_py = timed(lambda: cl.rk4(1e-4), 1)
lsoda_res, t_lsoda = timed(lambda: cl.lsoda(1e-4, 1e-6), 3)
ok = agree("pure-Python RK4 vs rsmc RK4", py_rk4, r_rk4)
ok &= agree("scipy LSODA vs rsmc DOP853", lsoda_res, r_ad)
print(f"  (scipy LSODA vs rsmc RK4: the hold of u and the tanh switch: "
      f"{max(abs(lsoda_res[k] - r_rk4[k]) / abs(r_rk4[k]) for k in ['rise_time_s', 'iae', 'ise']):.2e})")

t_oct = None
if shutil.which("octave"):
    out = subprocess.run(["octave", "--no-gui", "-q", "closed_loop.m"], check=True,
                         capture_output=True, text=True).stdout
    oct_res = json.loads(out.strip().splitlines()[-1])
    t_oct = oct_res["seconds"]
    ok &= agree("Octave RK4 vs rsmc RK4", oct_res, r_rk4)
else:
    print("  Octave: not installed, skipped")

print("\n== time for the 10-s step case (median; rsmc in-process, 21 runs)")
rows = [("rsmc RK4, dt = 1e-4 (f64)", r_rk4["median_s"]),
        ("rsmc adaptive DOP853 (rtol 1e-8)", r_ad["median_s"]),
        ("pure Python RK4, dt = 1e-4", t_py),
        ("scipy solve_ivp LSODA (rtol 1e-8)", t_lsoda)]
if t_oct is not None:
    rows.append(("Octave RK4 loop, dt = 1e-4", t_oct))
for name, t in rows:
    print(f"  {name:<36} {t * 1e3:10.2f} ms   {t / r_rk4['median_s']:9.1f}x rsmc RK4")
print(f"\n  pure Python RK4 / rsmc RK4     = {t_py / r_rk4['median_s']:.0f}x")
print(f"  scipy LSODA / rsmc RK4         = {t_lsoda / r_rk4['median_s']:.1f}x")
print(f"  scipy LSODA / rsmc DOP853      = {t_lsoda / r_ad['median_s']:.1f}x")
if t_oct is not None:
    print(f"  Octave RK4 / rsmc RK4          = {t_oct / r_rk4['median_s']:.0f}x")
sys.exit(0 if ok else 1)
