"""Python against the CLI's engine, side by side in one run (not a test): the 10-s paper run
from Python (`Scenario.run`) against the same run in-process in Rust (`time_scenario`), and a
1 000-sample Monte Carlo returned as arrays. Prints medians of repeated runs and the ratio.
Usage: python bench/python/bench.py [path/to/time_scenario]"""
import json
import statistics
import subprocess
import sys
import time
from pathlib import Path

import rsmc

root = Path(__file__).resolve().parents[2]
step = root / "scenarios/paper-step.toml"
timer = sys.argv[1] if len(sys.argv) > 1 else str(root / "target/release/examples/time_scenario")

sc = rsmc.Scenario.from_file(str(step))
sc.run()  # warm-up
py = []
for _ in range(21):
    t = time.perf_counter()
    sc.run()
    py.append(time.perf_counter() - t)
rust = json.loads(subprocess.run([timer, str(step), "21"], capture_output=True, text=True, check=True).stdout)
print(f"10-s paper run: Python {statistics.median(py) * 1e3:.2f} ms, Rust in-process {rust['median_s'] * 1e3:.2f} ms "
      f"(medians of 21): Python/Rust = {statistics.median(py) / rust['median_s']:.3f}")

mc = []
for _ in range(5):
    t = time.perf_counter()
    out = rsmc.montecarlo(str(root / "studies/mc-rsmc.toml"), samples=1000)
    mc.append(time.perf_counter() - t)
assert out["metrics"]["iae"].shape == (1000,)
print(f"1 000-sample Monte Carlo as arrays: median {statistics.median(mc):.3f} s, best {min(mc):.3f} s (of 5)")

# two Python threads, two simulations: about the time of one when the GIL is released
import threading

def one():
    sc.run()

one_t, two_t = [], []
for _ in range(11):
    t = time.perf_counter(); one(); one_t.append(time.perf_counter() - t)
    th = [threading.Thread(target=one) for _ in range(2)]
    t = time.perf_counter()
    for x in th:
        x.start()
    for x in th:
        x.join()
    two_t.append(time.perf_counter() - t)
print(f"two runs on two threads: {statistics.median(two_t) * 1e3:.2f} ms against one run {statistics.median(one_t) * 1e3:.2f} ms "
      f"(ratio {statistics.median(two_t) / statistics.median(one_t):.2f}; 2.0 would mean the GIL serialises them)")
