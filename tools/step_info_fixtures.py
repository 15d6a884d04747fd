#!/usr/bin/env python3
"""Cross-check fixtures for rsmc's step metrics, computed with python-control's step_info.

Inputs: recorded step responses, one CSV per response with columns t,y, in
crates/rsmc-sim/tests/fixtures/step_info/ (make-step-info-fixtures.sh writes them from
`rsmc run` traces) plus one analytic second-order response generated here with
python-control itself. Output: step_info.json beside them, with python-control's RiseTime,
SettlingTime and Overshoot for each, computed with yfinal = the step's final value.

python-control's conventions (version pinned in make-step-info-fixtures.sh): levels relative
to yfinal (the responses start at 0), crossing times at the first sample at or past the level
(no interpolation), settling time at the sample after the last one outside the 2 % band.
"""
import json
import pathlib
import sys

import control
import numpy as np

here = pathlib.Path(sys.argv[1] if len(sys.argv) > 1 else ".")

# An underdamped reference response: wn = 5 rad/s, zeta = 0.4, 3 s at 1 kHz (overshoot ~25 %).
t = np.linspace(0.0, 3.0, 3001)
resp = control.step_response(control.tf([25.0], [1.0, 4.0, 25.0]), T=t)
y = 0.1 * np.squeeze(resp.outputs)
with open(here / "underdamped.csv", "w") as f:
    f.write("t,y\n")
    for ti, yi in zip(t, y):
        f.write(f"{float(ti)!r},{float(yi)!r}\n")

out = {"python_control_version": control.__version__, "responses": {}}
for csv in sorted(here.glob("*.csv")):
    data = np.loadtxt(csv, delimiter=",", skiprows=1)
    t, y = data[:, 0], data[:, 1]
    info = control.step_info(y, T=t, yfinal=0.1)
    out["responses"][csv.stem] = {
        "final_value": 0.1,
        "dt": float(t[1] - t[0]),
        "RiseTime": float(info["RiseTime"]),
        "SettlingTime": float(info["SettlingTime"]),
        "Overshoot": float(info["Overshoot"]),
    }
(here / "step_info.json").write_text(json.dumps(out, indent=2) + "\n")
print(json.dumps(out, indent=2))
