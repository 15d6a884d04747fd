"""The paper's step case (RSMC-NQ-ARBFNN-O, q_d = 0.1 rad, m = 1 kg) written out in plain
Python, independently of rsmc, with the same conventions (docs/model.md §1-4, §7):

* eq. (38) law on the observer state, v = -(D1 + D2) sign(y~), tanh(s/alpha) reaching law;
* eqs. (8)-(10) observer with the g_min projection;
* `rk4(dt)`: fixed-step RK4 holding u and sign(y~) over each step (zero-order hold);
* `lsoda(dt, eps)`: scipy's LSODA on the same loop made smooth, sign(y~) -> tanh(y~/eps) and
  u evaluated continuously (what rsmc's adaptive oracle solves).

Metrics follow rsmc's definitions (interpolated 10-90 % rise, last entry into the 2 % band,
trapezoidal IAE/ISE over every sample).
"""
import math

# plant (textbook) and controller (paper + the defaults of docs/model.md §5)
J, M, L, G = 0.5, 1.0, 1.0, 9.8
LAM, ETA, ALPHA, MU = 28.0, 0.1, 0.1, 5.0
K1, K2, DSUM = 400.0, 800.0, 1.6
F1, F2, KAP1, KAP2, GMIN = 500.0, 50.0, 0.01, 0.01, 0.05
N = 7
C = [(j - 3) / 3 for j in range(N)]
INV2B2 = 1.0 / (2 * 5.0 * 5.0)
R = 0.1  # step height
DURATION = 10.0


def h_of(x1, x2):
    return [math.exp(-((x1 - c) ** 2 + (x2 - c) ** 2) * INV2B2) for c in C]


def initial_state():
    h = h_of(0.0, 0.0)
    w2 = 2.0 / sum(h)  # g_hat(0) = 1/J_nominal, uniform W2(0)
    return [0.0, 0.0, 0.0, 0.0] + [0.0] * N + [w2] * N


def estimates(x):
    """h(x_hat), f_hat = W1'h, g_hat = W2'h (eq. 7)."""
    h = h_of(x[2], x[3])
    f_hat = sum(a * b for a, b in zip(x[4:4 + N], h))
    g_hat = sum(a * b for a, b in zip(x[4 + N:4 + 2 * N], h))
    return h, f_hat, g_hat


def law(x, sigma_of):
    q, xh1, xh2 = x[0], x[2], x[3]
    _, f_hat, g_hat = estimates(x)
    yt = q - xh1
    sig = sigma_of(yt)
    v = -DSUM * sig
    s = LAM * (xh1 - R) + xh2
    g_eff = g_hat if g_hat >= GMIN else GMIN
    num = (-LAM * (xh2 + K1 * yt) - f_hat + v - K2 * yt
           - ETA * math.tanh(s / ALPHA) - MU * s)
    return num / g_eff, sig


def deriv(x, u, sig):
    q, qd, xh1, xh2 = x[0], x[1], x[2], x[3]
    w1, w2 = x[4:4 + N], x[4 + N:4 + 2 * N]
    h, f_hat, g_hat = estimates(x)
    yt = q - xh1
    ay = abs(yt)
    w1d = [F1 * (hi * yt - KAP1 * ay * wi) for hi, wi in zip(h, w1)]
    w2d = [F2 * (hi * yt * u - KAP2 * ay * wi) for hi, wi in zip(h, w2)]
    if g_hat <= GMIN:
        rate = sum(a * b for a, b in zip(w2d, h))
        if rate < 0:
            hfh = sum(F2 * hi * hi for hi in h)
            w2d = [wd - rate / hfh * F2 * hi for wd, hi in zip(w2d, h)]
    return ([qd, -M * G * L * math.sin(q) / (2 * J) + u / J,
             xh2 + K1 * yt, f_hat + g_hat * u + DSUM * sig + K2 * yt] + w1d + w2d)


def sign(v):
    return (v > 0) - (v < 0)


class Metrics:
    """rsmc's streaming step metrics (rsmc_sim::metrics), re-written."""

    def __init__(self):
        self.prev = None
        self.iae = self.ise = 0.0
        self.prev_rel = None
        self.t10 = self.t90 = self.entry = None
        self.max_rel = -math.inf

    def push(self, t, q):
        e = R - q
        if self.prev is not None:
            tp, ep = self.prev
            hh = t - tp
            self.iae += 0.5 * hh * (abs(ep) + abs(e))
            self.ise += 0.5 * hh * (ep * ep + e * e)
        self.prev = (t, e)
        rel = q / R
        self.max_rel = max(self.max_rel, rel)
        if self.prev_rel is not None:
            tp, rp = self.prev_rel

            def cross(level):
                return tp + (t - tp) * (level - rp) / (rel - rp)

            if self.t10 is None and rel >= 0.1:
                self.t10 = cross(0.1) if rp < 0.1 else tp
            if self.t90 is None and rel >= 0.9:
                self.t90 = cross(0.9) if rp < 0.9 else tp
            inside, was = abs(rel - 1) <= 0.02, abs(rp - 1) <= 0.02
            if was and not inside:
                self.entry = None
            if inside and not was:
                self.entry = cross(0.98 if rel > rp else 1.02)
        elif abs(rel - 1) <= 0.02:
            self.entry = t
        self.prev_rel = (t, rel)

    def result(self):
        return {
            "rise_time_s": self.t90 - self.t10,
            "settling_time_s": self.entry,
            "overshoot_pct": max(0.0, (self.max_rel - 1) * 100),
            "iae": self.iae,
            "ise": self.ise,
        }


def rk4(dt=1e-4):
    x = initial_state()
    n = round(DURATION / dt)
    m = Metrics()
    u = 0.0
    for k in range(n):
        t = k * dt
        u, sig = law(x, sign)
        m.push(t, x[0])
        k1 = deriv(x, u, sig)
        k2 = deriv([a + 0.5 * dt * b for a, b in zip(x, k1)], u, sig)
        k3 = deriv([a + 0.5 * dt * b for a, b in zip(x, k2)], u, sig)
        k4 = deriv([a + dt * b for a, b in zip(x, k3)], u, sig)
        x = [a + dt / 6 * (b1 + 2 * (b2 + b3) + b4)
             for a, b1, b2, b3, b4 in zip(x, k1, k2, k3, k4)]
    m.push(n * dt, x[0])
    return m.result()


def lsoda(dt=1e-4, eps=1e-6, rtol=1e-8, atol=1e-10):
    import numpy as np
    from scipy.integrate import solve_ivp

    smooth = lambda yt: math.tanh(yt / eps)

    def rhs(_t, xv):
        x = list(xv)
        u, sig = law(x, smooth)
        return deriv(x, u, sig)

    n = round(DURATION / dt)
    t_eval = np.arange(n + 1) * dt
    sol = solve_ivp(rhs, (0.0, DURATION), initial_state(), method="LSODA",
                    t_eval=t_eval, rtol=rtol, atol=atol)
    if not sol.success:
        raise RuntimeError(sol.message)
    m = Metrics()
    for t, q in zip(sol.t, sol.y[0]):
        m.push(float(t), float(q))
    return m.result()
