"""The batch of the Monte Carlo target, written for the strongest Python peers and timed side by
side with rsmc's batched engine:

* numba: one @njit(parallel=True) function, `prange` over the trajectories (both cores), the
  time loop inside;
* JAX: `jax.vmap` over the trajectories of a `jax.lax.scan` over the time steps, float64, CPU,
  compiled once (the compile time is reported apart and not counted).

The loop is the paper's step case (docs/model.md §1-4): q_d = 0.1 rad, 5 s at dt = 1e-3, RK4 with
u and sign(y~) held over each step, eq. (38) on the eqs. (8)-(10) observer with both halves of the
g_min floor; B trajectories with masses m_i = 0.8 + 1.2 i/B. Each peer is first checked against
rsmc's IAE of every trajectory (`cargo run --release -p rsmc-sim --example batch_peers B`),
then timed (best of 3).

Usage: batch_peers.py RSMC_BATCH_PEERS_BINARY [B]
"""
import json
import math
import os
import subprocess
import sys
import time

import numpy as np

J, L, G = 0.5, 1.0, 9.8
LAM, ETA, ALPHA, MU = 28.0, 0.1, 0.1, 5.0
K1, K2, DSUM = 400.0, 800.0, 1.6
F1, F2, KAP1, KAP2, GMIN = 500.0, 50.0, 0.01, 0.01, 0.05
N = 7
C = np.array([(j - 3) / 3 for j in range(N)])
INV2B2 = 1.0 / (2 * 5.0 * 5.0)
R = 0.1
DT = 1e-3
STEPS = 5000


def masses(b):
    return 0.8 + 1.2 * np.arange(b) / b


def w2_initial():
    h = np.exp(-(2 * C * C) * INV2B2)
    return 2.0 / h.sum()


# ------------------------------------------------------------------------------------ numba

def numba_runner():
    import numba

    @numba.njit(inline="always")
    def deriv(x, u, sig, m, out):
        q, qd, xh1, xh2 = x[0], x[1], x[2], x[3]
        h = np.empty(N)
        f_hat = 0.0
        g_hat = 0.0
        for j in range(N):
            h[j] = math.exp(-((xh1 - C[j]) ** 2 + (xh2 - C[j]) ** 2) * INV2B2)
            f_hat += x[4 + j] * h[j]
            g_hat += x[4 + N + j] * h[j]
        yt = q - xh1
        ay = abs(yt)
        out[0] = qd
        out[1] = -m * G * L * math.sin(q) / (2 * J) + u / J
        out[2] = xh2 + K1 * yt
        out[3] = f_hat + g_hat * u + DSUM * sig + K2 * yt
        rate = 0.0
        for j in range(N):
            out[4 + j] = F1 * (h[j] * yt - KAP1 * ay * x[4 + j])
            out[4 + N + j] = F2 * (h[j] * yt * u - KAP2 * ay * x[4 + N + j])
            rate += out[4 + N + j] * h[j]
        if g_hat <= GMIN and rate < 0.0:
            hfh = 0.0
            for j in range(N):
                hfh += h[j] * F2 * h[j]
            if hfh > 0.0:
                for j in range(N):
                    out[4 + N + j] -= rate / hfh * F2 * h[j]

    @numba.njit(parallel=True)
    def run(ms, w20):
        b = ms.shape[0]
        iae = np.zeros(b)
        for i in numba.prange(b):
            m = ms[i]
            x = np.zeros(4 + 2 * N)
            for j in range(N):
                x[4 + N + j] = w20
            k1 = np.empty(4 + 2 * N)
            k2 = np.empty(4 + 2 * N)
            k3 = np.empty(4 + 2 * N)
            k4 = np.empty(4 + 2 * N)
            tmp = np.empty(4 + 2 * N)
            h = np.empty(N)
            acc = 0.0
            e_prev = R - x[0]
            for k in range(STEPS):
                # the law at the sample, with the discrete half of the floor
                g_hat = 0.0
                f_hat = 0.0
                hfh = 0.0
                for j in range(N):
                    h[j] = math.exp(-((x[2] - C[j]) ** 2 + (x[3] - C[j]) ** 2) * INV2B2)
                    f_hat += x[4 + j] * h[j]
                    g_hat += x[4 + N + j] * h[j]
                    hfh += h[j] * F2 * h[j]
                if g_hat < GMIN and hfh > 0.0:
                    c = (GMIN - g_hat) / hfh
                    for j in range(N):
                        x[4 + N + j] += c * F2 * h[j]
                    g_hat = GMIN
                yt = x[0] - x[2]
                sig = 1.0 if yt > 0 else (-1.0 if yt < 0 else 0.0)
                s = LAM * (x[2] - R) + x[3]
                g_eff = g_hat if g_hat >= GMIN else GMIN
                num = (-LAM * (x[3] + K1 * yt) - f_hat - DSUM * sig - K2 * yt
                       - ETA * math.tanh(s / ALPHA) - MU * s)
                u = num / g_eff
                deriv(x, u, sig, m, k1)
                for n in range(4 + 2 * N):
                    tmp[n] = x[n] + 0.5 * DT * k1[n]
                deriv(tmp, u, sig, m, k2)
                for n in range(4 + 2 * N):
                    tmp[n] = x[n] + 0.5 * DT * k2[n]
                deriv(tmp, u, sig, m, k3)
                for n in range(4 + 2 * N):
                    tmp[n] = x[n] + DT * k3[n]
                deriv(tmp, u, sig, m, k4)
                for n in range(4 + 2 * N):
                    x[n] += DT / 6.0 * (k1[n] + 2.0 * (k2[n] + k3[n]) + k4[n])
                e = R - x[0]
                acc += 0.5 * DT * (abs(e_prev) + abs(e))
                e_prev = e
            iae[i] = acc
        return iae

    return lambda ms: run(ms, w2_initial())


# ------------------------------------------------------------------------------------ JAX

def jax_runner():
    os.environ.setdefault("JAX_PLATFORMS", "cpu")
    import jax
    import jax.numpy as jnp

    jax.config.update("jax_enable_x64", True)
    c = jnp.asarray(C)

    def estimates(x):
        h = jnp.exp(-((x[2] - c) ** 2 + (x[3] - c) ** 2) * INV2B2)
        return h, jnp.dot(x[4:4 + N], h), jnp.dot(x[4 + N:], h)

    def deriv(x, u, sig, m):
        h, f_hat, g_hat = estimates(x)
        yt = x[0] - x[2]
        ay = jnp.abs(yt)
        w1d = F1 * (h * yt - KAP1 * ay * x[4:4 + N])
        w2d = F2 * (h * yt * u - KAP2 * ay * x[4 + N:])
        rate = jnp.dot(w2d, h)
        hfh = jnp.dot(h * F2, h)
        active = (g_hat <= GMIN) & (rate < 0.0) & (hfh > 0.0)
        w2d = jnp.where(active, w2d - rate / jnp.where(hfh > 0, hfh, 1.0) * F2 * h, w2d)
        head = jnp.stack([
            x[1],
            -m * G * L * jnp.sin(x[0]) / (2 * J) + u / J,
            x[3] + K1 * yt,
            f_hat + g_hat * u + DSUM * sig + K2 * yt,
        ])
        return jnp.concatenate([head, w1d, w2d])

    def step(carry, _):
        x, e_prev, acc, m = carry
        h, f_hat, g_hat = estimates(x)
        hfh = jnp.dot(h * F2, h)
        proj = (g_hat < GMIN) & (hfh > 0.0)
        cc = jnp.where(proj, (GMIN - g_hat) / jnp.where(hfh > 0, hfh, 1.0), 0.0)
        x = x.at[4 + N:].add(cc * F2 * h)
        g_hat = jnp.where(proj, GMIN, g_hat)
        yt = x[0] - x[2]
        sig = jnp.sign(yt)
        s = LAM * (x[2] - R) + x[3]
        g_eff = jnp.where(g_hat >= GMIN, g_hat, GMIN)
        num = (-LAM * (x[3] + K1 * yt) - f_hat - DSUM * sig - K2 * yt
               - ETA * jnp.tanh(s / ALPHA) - MU * s)
        u = num / g_eff
        k1 = deriv(x, u, sig, m)
        k2 = deriv(x + 0.5 * DT * k1, u, sig, m)
        k3 = deriv(x + 0.5 * DT * k2, u, sig, m)
        k4 = deriv(x + DT * k3, u, sig, m)
        x = x + DT / 6.0 * (k1 + 2.0 * (k2 + k3) + k4)
        e = R - x[0]
        acc = acc + 0.5 * DT * (jnp.abs(e_prev) + jnp.abs(e))
        return (x, e, acc, m), None

    def one(m):
        x0 = jnp.concatenate([jnp.zeros(4 + N), jnp.full(N, w2_initial())])
        (_, _, acc, _), _ = jax.lax.scan(step, (x0, R - x0[0], 0.0, m), None, length=STEPS)
        return acc

    run = jax.jit(jax.vmap(one))
    return lambda ms: np.asarray(run(jnp.asarray(ms)).block_until_ready())


def best_of(f, ms, repeats=3):
    best = math.inf
    out = None
    for _ in range(repeats):
        t = time.perf_counter()
        out = f(ms)
        best = min(best, time.perf_counter() - t)
    return best, out


def main():
    binary = sys.argv[1]
    b = int(sys.argv[2]) if len(sys.argv) > 2 else 4096
    ref = json.loads(subprocess.run([binary, str(b), "3"], check=True, capture_output=True,
                                    text=True).stdout)
    ref_iae = np.array(ref["iae"])
    ms = masses(b)
    steps = b * STEPS
    rows = [("rsmc batched (%s, %d threads)" % (ref["isa"], ref["threads"]), ref["wall_s"], 0.0,
             0.0)]
    for name, make in [("numba prange (both cores)", numba_runner), ("JAX vmap + lax.scan (CPU, f64)",
                                                                     jax_runner)]:
        t0 = time.perf_counter()
        f = make()
        f(ms[:8])  # compile (JAX: for this shape again below)
        f(ms)
        compile_s = time.perf_counter() - t0
        wall, iae = best_of(f, ms)
        rel = float(np.max(np.abs(iae - ref_iae) / np.abs(ref_iae)))
        rows.append((name, wall, rel, compile_s))
    print("batch: %d trajectories x %d steps (paper step case, dt = 1e-3, 5 s)" % (b, STEPS))
    print("%-40s %12s %14s %12s %18s" % ("", "wall (s)", "ns/traj-step", "vs rsmc",
                                          "max rel IAE diff"))
    base = rows[0][1]
    for name, wall, rel, _ in rows:
        print("%-40s %12.4f %14.1f %11.1fx %18.2e" % (name, wall, wall / steps * 1e9, wall / base,
                                                      rel))
    print("(compile/warm-up not counted: " + ", ".join(
        "%s %.1f s" % (n.split(" ")[0], c) for n, _, _, c in rows[1:]) + ")")
    bad = [n for n, _, rel, _ in rows[1:] if not rel < 1e-6]
    if bad:
        print("NOT CHECKED: %s disagree with rsmc beyond 1e-6 relative" % ", ".join(bad))
        sys.exit(1)


if __name__ == "__main__":
    main()
