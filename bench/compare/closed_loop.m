% The paper's step case in Octave: fixed-step RK4 with u and sign(y~) held per step, the same
% loop as bench/compare/closed_loop.py and rsmc's continuous mode. Prints the step metrics as
% JSON on the last line. Usage: octave --no-gui -q closed_loop.m
1;
function h = h_of(x1, x2)
  c = ((0:6) - 3) / 3;
  h = exp(-((x1 - c).^2 + (x2 - c).^2) / 50);
end
function [u, sig] = law(x)
  h = h_of(x(3), x(4));
  f_hat = x(5:11) * h'; g_hat = x(12:18) * h';
  yt = x(1) - x(3); sig = sign(yt); v = -1.6 * sig;
  s = 28 * (x(3) - 0.1) + x(4);
  g_eff = max(g_hat, 0.05);
  u = (-28 * (x(4) + 400 * yt) - f_hat + v - 800 * yt - 0.1 * tanh(s / 0.1) - 5 * s) / g_eff;
end
function d = deriv(x, u, sig)
  h = h_of(x(3), x(4));
  w1 = x(5:11); w2 = x(12:18);
  f_hat = w1 * h'; g_hat = w2 * h';
  yt = x(1) - x(3); ay = abs(yt);
  w1d = 500 * (h * yt - 0.01 * ay * w1);
  w2d = 50 * (h * yt * u - 0.01 * ay * w2);
  if g_hat <= 0.05
    rate = w2d * h';
    if rate < 0
      w2d = w2d - rate / (50 * (h * h')) * 50 * h;
    end
  end
  d = [x(2), -9.8 * sin(x(1)) + u / 0.5, x(4) + 400 * yt, f_hat + g_hat * u + 1.6 * sig + 800 * yt, w1d, w2d];
end

dt = 1e-4; n = round(10 / dt);
h0 = h_of(0, 0);
x = [0, 0, 0, 0, zeros(1, 7), (2 / sum(h0)) * ones(1, 7)];
q = zeros(1, n + 1);
tic;
for k = 1:n
  [u, sig] = law(x);
  q(k) = x(1);
  k1 = deriv(x, u, sig);
  k2 = deriv(x + 0.5 * dt * k1, u, sig);
  k3 = deriv(x + 0.5 * dt * k2, u, sig);
  k4 = deriv(x + dt * k3, u, sig);
  x = x + dt / 6 * (k1 + 2 * (k2 + k3) + k4);
end
q(n + 1) = x(1);
elapsed = toc;
% metrics as rsmc defines them
t = (0:n) * dt; rel = q / 0.1; e = 0.1 - q;
i10 = find(rel >= 0.1, 1); i90 = find(rel >= 0.9, 1);
t10 = t(i10 - 1) + dt * (0.1 - rel(i10 - 1)) / (rel(i10) - rel(i10 - 1));
t90 = t(i90 - 1) + dt * (0.9 - rel(i90 - 1)) / (rel(i90) - rel(i90 - 1));
out = find(abs(rel - 1) > 0.02); j = out(end);
if rel(j + 1) > rel(j), lev = 0.98; else, lev = 1.02; end
ts = t(j) + dt * (lev - rel(j)) / (rel(j + 1) - rel(j));
iae = trapz(t, abs(e)); ise = trapz(t, e.^2);
printf('{"seconds": %.6f, "rise_time_s": %.12g, "settling_time_s": %.12g, "overshoot_pct": %.12g, "iae": %.12g, "ise": %.12g}\n', elapsed, t90 - t10, ts, max(0, (max(rel) - 1) * 100), iae, ise);
