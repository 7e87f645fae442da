"""Lower bound on sup_alpha |E H^+(alpha) e_n| for ANY transverse function with |f| <= 1.

Argument: let U(alpha) = H^+(alpha) e_n (any right inverse) and follow alpha' = -U_alpha.
Then x(t) = f(alpha(t)) satisfies x' = g1(x) u1 + g2 u2 - e_n: (x1..x_{n-1}) is a horizontal
trajectory of the (2, n-1) chain and x_n' = x_{n-1} u1 - 1. x stays in the unit ball for all
t, so the long-time average <x_{n-1} u1> = 1. With |u| <= G and time rescaled to unit speed,
<x_{n-1} u1> <= G R_n, where R_n = sup over unit-speed horizontal trajectories of the
(2, n-1) chain staying in the unit ball of the average rate of  int x_{n-1} dx1.
Hence  G >= 1 / R_n.

R_n is estimated here over closed curves (x1, x2) = trig polynomials of degree M (an average
over a long trajectory is approached by periodic ones), x_k = c_k + int x_{k-1} dx1 closed
(k = 3..n-1), reward |oint x_{n-1} dx1| / length, constraint max |(x1..x_{n-1})| <= 1.
A numerical optimum is a lower estimate of R_n, so 1/R_n printed is an estimate of the bound
(not rigorous). n = 3: R = 1/2 exactly (circle), the check.
"""
import sys
import numpy as np
from scipy.optimize import minimize

N = 600
s = np.linspace(0, 2 * np.pi, N, endpoint=False)
ds = 2 * np.pi / N


def curve(z, n, M):
    c1 = z[:2 * M].reshape(2, M)
    c2 = z[2 * M:4 * M].reshape(2, M)
    cs = z[4 * M:]                         # constants c_2 .. c_{n-1}  (x2 offset too)
    kk = np.arange(1, M + 1)
    C, S = np.cos(np.outer(s, kk)), np.sin(np.outer(s, kk))
    x1 = C @ c1[0] + S @ c1[1]
    dx1 = (-S * kk) @ c1[0] + (C * kk) @ c1[1]
    x2 = C @ c2[0] + S @ c2[1] + cs[0]
    dx2 = (-S * kk) @ c2[0] + (C * kk) @ c2[1]
    xs = [x1, x2]
    for k in range(3, n):                  # x_k = c_k + int x_{k-1} dx1  (trapezoid-free cumsum)
        inc = xs[-1] * dx1 * ds
        xk = cs[k - 2] + np.concatenate([[0], np.cumsum(inc)[:-1]])
        xs.append(xk)
    return np.array(xs), dx1, dx2


def pieces(z, n, M):
    X, dx1, dx2 = curve(z, n, M)
    L = np.sum(np.hypot(dx1, dx2)) * ds
    closure = [np.sum(X[k - 2] * dx1) * ds for k in range(3, n)]   # oint x_{k-1} dx1, k=3..n-1
    reward = np.sum(X[n - 2] * dx1) * ds
    return X, L, closure, reward


def estimate(n, M=8, starts=12, seed=0):
    rng = np.random.default_rng(seed)
    best = 0.0
    nz = 4 * M + (n - 2)
    for st in range(starts):
        z0 = np.concatenate([rng.standard_normal(4 * M) * 0.3 / np.tile(np.arange(1, M + 1), 4) ** 2,
                             rng.standard_normal(n - 2) * 0.1])
        cons = [{"type": "ineq", "fun": lambda z: 1.0 - np.sum(pieces(z, n, M)[0] ** 2, axis=0)}]
        if n > 3:
            cons.append({"type": "eq", "fun": lambda z: np.array(pieces(z, n, M)[2])})
        obj = lambda z: -abs(pieces(z, n, M)[3]) / pieces(z, n, M)[1]
        r = minimize(obj, z0, method="SLSQP", constraints=cons,
                     options={"maxiter": 800, "ftol": 1e-10})
        X, L, clo, rew = pieces(r.x, n, M)
        feas = np.sum(X ** 2, axis=0).max() <= 1 + 1e-6 and (n == 3 or max(abs(c) for c in clo) < 1e-6)
        if feas and abs(rew) / L > best:
            best = abs(rew) / L
    return best


if __name__ == "__main__":
    for n in map(int, sys.argv[1:]):
        R = estimate(n)
        print(f"n={n}: R_n ~ {R:.4g}  ->  sup |E H^+ e_n| >~ {1 / R:.4g}", flush=True)
