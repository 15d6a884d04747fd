"""The arms simulated by MuJoCo (PyPI `mujoco`, loading the same URDF), against rsmc's own
simulation of them, open loop and with rsmc's controllers closing the loop step by step
through this package.

Conventions made equal on MuJoCo's side, each stated: RK4 integrator (MuJoCo's default is
semi-implicit Euler) at the same step h = 1e-4 s; torques as generalized forces
(`qfrc_applied`, no actuator models); joint limits off (`jnt_limited = 0`; the moves stay
inside them, and MuJoCo's limits are soft constraints rsmc does not model); URDF `friction`
off on both sides (MuJoCo makes it a `frictionloss` constraint, rsmc a tanh-smoothed Coulomb
term: not the same model); URDF `damping` kept (MuJoCo's joint damping is the same viscous
term); armature 0 (URDF has none); no contacts (the URDFs have no collision geometry).

Tolerances. Open loop: both integrate the same ODE with the same classical RK4 and differ only
in the rounding of the dynamics (~1e-15 relative per evaluation), amplified by the arm's own
sensitivity over 2 s: measured 1.9e-14 (planar) and 1.3e-10 rad (UR5, whose wrists spin up
to tens of rad); 1e-8 rad is required. Closed loop with the smooth laws (computed torque, PID,
SMC with its sign switch that these runs do not chatter across): measured <= 1e-10 relative
on every joint's IAE and max |e|; 1e-8 required. RSMC-NQ switches on sign(y~): a difference
of one rounding flips a switch and the trajectories part at the 1e-2 rad level, which rsmc
shows against itself when q(0) moves by 1e-15 rad. So its agreement is statistical: MuJoCo's
IAE must lie inside the spread of rsmc's own runs under 8 such perturbations (widened by that
spread), and the trajectories may part by no more than twice rsmc's own parting.

MuJoCo's per-joint metrics of the smooth laws are committed in docs/arms/mujoco.json and read
by the Rust test tests/arm_mujoco.rs (RSMC_BLESS=1 rewrites them)."""

import json
import os
from pathlib import Path

import mujoco
import numpy as np
import pytest

import rsmc

ROOT = Path(os.environ.get("RSMC_ROOT", Path(__file__).resolve().parents[3]))
ROBOTS = sorted((ROOT / "robots").glob("*.urdf"))
RESULTS = ROOT / "docs/arms/mujoco.json"
BLESS = os.environ.get("RSMC_BLESS") == "1"
H = 1e-4
DT, SUB, DURATION = 1e-3, 10, 3.0


def models(urdf):
    m = mujoco.MjModel.from_xml_path(str(urdf))
    arm = rsmc.Arm.from_urdf(str(urdf))
    m.opt.integrator = mujoco.mjtIntegrator.mjINT_RK4
    m.opt.timestep = H
    m.jnt_limited[:] = 0
    m.dof_frictionloss[:] = 0
    assert m.nv == arm.n and np.all(m.dof_armature == 0)
    for i in range(arm.n):
        arm.set_friction(i, float(m.dof_damping[i]), 0.0)
    return m, mujoco.MjData(m), arm


def start(n):
    q0 = np.array([0.2 if i != 1 else -0.5 for i in range(n)])
    q1 = q0 + np.array([0.8 if i % 2 == 0 else -0.6 for i in range(n)])
    return q0, q1


def quintic(q0, q1, t0, T, t):
    """rsmc-core's Reference::QuinticStep from q0 to q1 (same operations, same order)."""
    tau = min(max((t - t0) / T, 0.0), 1.0)
    inside = t0 < t < t0 + T
    a = q1 - q0
    r = a * (tau * tau * tau) * (10.0 - 15.0 * tau + 6.0 * (tau * tau)) + q0
    if not inside:
        return r, 0.0 * a, 0.0 * a
    rd = a * 30.0 * (tau * tau) * (1.0 - tau) * (1.0 - tau) / T
    rdd = a * 60.0 * tau * (1.0 - tau) * (1.0 - 2.0 * tau) / (T * T)
    return r, rd, rdd


def closed_loop(arm, ctl, plant, q0, q1, dq0=0.0):
    """ArmLoop of rsmc-sim, written out: tick at t_k on (q, v), clamp to the effort limits,
    hold tau over SUB plant steps."""
    n = arm.n
    q, v = q0 + dq0, np.zeros(n)
    eff = arm.effort
    iae, maxe, qs = np.zeros(n), np.zeros(n), []
    for k in range(int(round(DURATION / DT))):
        t = k * DT
        r, rd, rdd = quintic(q0, q1, 0.5, 2.0, t)
        u = np.clip(ctl.tick(q, v, r, rd, rdd), -eff, eff)
        e = r - q
        iae += np.abs(e) * DT
        maxe = np.maximum(maxe, np.abs(e))
        qs.append(q.copy())
        q, v = plant(q, v, u)
    return iae, maxe, np.array(qs)


def plants(m, d, arm):
    def mj(q, v, u):
        d.qpos[:] = q
        d.qvel[:] = v
        d.qfrc_applied[:] = u
        for _ in range(SUB):
            mujoco.mj_step(m, d)
        return d.qpos.copy(), d.qvel.copy()

    def ours(q, v, u):
        return arm.step(q, v, u, DT / SUB, SUB)

    return mj, ours


def update_results(robot, key, value):
    if not BLESS:
        return
    res = json.loads(RESULTS.read_text()) if RESULTS.exists() else {}
    res.setdefault(robot, {})[key] = value
    res["mujoco"] = mujoco.__version__
    res["setup"] = {"h": H, "dt": DT, "substeps": SUB, "duration": DURATION,
                    "move": "quintic q0 -> q1 over [0.5, 2.5] s, q0 = 0.2 (joint 1: -0.5), q1 = q0 + 0.8 (even joints) / -0.6 (odd)"}
    RESULTS.parent.mkdir(parents=True, exist_ok=True)
    RESULTS.write_text(json.dumps(res, indent=2, sort_keys=True) + "\n")


@pytest.mark.parametrize("urdf", ROBOTS, ids=[p.stem for p in ROBOTS])
def test_open_loop_torque_response_matches_mujoco(urdf):
    m, d, arm = models(urdf)
    n = arm.n
    q0 = np.linspace(0.1, 0.4, n)
    d.qpos[:] = q0
    d.qvel[:] = 0
    q, v = q0.copy(), np.zeros(n)
    g0 = arm.gravity(q0)
    worst = 0.0
    for k in range(20000):
        t = k * H
        tau = g0 + 0.3 * np.sin(2 * np.pi * (0.5 + 0.3 * np.arange(n)) * t) * (np.abs(g0) + 0.1)
        d.qfrc_applied[:] = tau
        mujoco.mj_step(m, d)
        q, v = arm.step(q, v, tau, H)
        worst = max(worst, float(np.max(np.abs(d.qpos - q))))
    update_results(urdf.stem, "open_loop_max_abs_dq", worst)
    assert worst <= 1e-8, worst


@pytest.mark.parametrize("urdf", ROBOTS, ids=[p.stem for p in ROBOTS])
@pytest.mark.parametrize("law", ["computed_torque", "pid", "smc"])
def test_closed_loop_with_smooth_laws_matches_mujoco(urdf, law):
    m, d, arm = models(urdf)
    mj, ours = plants(m, d, arm)
    q0, q1 = start(arm.n)
    make = {
        "computed_torque": lambda: rsmc.ArmController.computed_torque(arm),
        "pid": lambda: rsmc.ArmController.pid(arm, q0, DT),
        "smc": lambda: rsmc.ArmController.smc(arm, q0, DT),
    }[law]
    a = closed_loop(arm, make(), ours, q0, q1)
    b = closed_loop(arm, make(), mj, q0, q1)
    update_results(urdf.stem, law, {"iae": b[0].tolist(), "max_e": b[1].tolist(),
                                    "max_abs_dq_vs_rsmc": float(np.max(np.abs(a[2] - b[2])))})
    for got, want, what in [(a[0], b[0], "IAE"), (a[1], b[1], "max |e|")]:
        rel = np.abs(got - want) / np.abs(want)
        assert np.all(rel <= 1e-8), (what, rel)


@pytest.mark.parametrize("urdf", ROBOTS, ids=[p.stem for p in ROBOTS])
def test_closed_loop_with_rsmc_agrees_within_its_own_spread(urdf):
    m, d, arm = models(urdf)
    mj, ours = plants(m, d, arm)
    q0, q1 = start(arm.n)
    make = lambda: rsmc.ArmController.rsmc(arm, q0, DT, "paper")  # noqa: E731
    base = closed_loop(arm, make(), ours, q0, q1)
    runs = [closed_loop(arm, make(), ours, q0, q1, dq0=k * 1e-15) for k in (-4, -3, -2, -1, 1, 2, 3, 4)]
    iaes = np.array([r[0].sum() for r in runs] + [base[0].sum()])
    parting = max(float(np.max(np.abs(r[2] - base[2]))) for r in runs)
    b = closed_loop(arm, make(), mj, q0, q1)
    spread = iaes.max() - iaes.min()
    update_results(urdf.stem, "rsmc_paper", {
        "iae_sum_mujoco": float(b[0].sum()),
        "iae_sum_rsmc_runs": iaes.tolist(),
        "max_abs_dq_vs_rsmc": float(np.max(np.abs(b[2] - base[2]))),
        "rsmc_own_parting": parting,
    })
    assert iaes.min() - spread <= b[0].sum() <= iaes.max() + spread, (b[0].sum(), iaes)
    assert np.max(np.abs(b[2] - base[2])) <= 2 * parting
