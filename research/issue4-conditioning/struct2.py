"""Exact-exponential products with free amplitudes (candidate 3 generalised):
f = prod_{l = n..3} exp(A_l sin(a_l) X1 + B_l cos(a_l) e_{l-1})     (exact group exponential)
Parameters log A_l, log B_l (A_l = B_l^{1/(l-2)} = mu_l is the MS/Prop. 2 case).
Score: worst grid value of sigma_min(H) ('smin') or sup |E H^-1| ('effu'), Euclidean unit size.
Usage: python struct2.py n kind [start.npy]
"""
import sys, time
import numpy as np
from scipy.optimize import minimize, brentq
from common import *
from group import product, exp_alg


def factor(alpha, i, n, A, B, l):
    P, k = alpha.shape
    s, c = np.sin(alpha[:, i]), np.cos(alpha[:, i])
    da = np.zeros((P, k)); da[:, i] = A * c
    b = np.zeros((P, n)); db = np.zeros((P, n, k))
    b[:, l - 2] = B * c; db[:, l - 2, i] = -B * s
    return exp_alg(A * s, da, b, db)


def make(n, AB, order=None):
    A, B = AB[: n - 2], AB[n - 2:]
    ls = list(range(n, 2, -1)) if order is None else order

    def vj(alpha):
        alpha = np.atleast_2d(alpha)
        return product([factor(alpha, l - 3, n, A[l - 3], B[l - 3], l) for l in ls])
    return vj


def unit_scaled(n, logAB, p):
    vj = make(n, np.exp(logAB))
    v, _ = vj(grid(n - 2, p))
    w = weights(n)
    s = brentq(lambda s: np.log(np.max(np.linalg.norm(v * np.exp(s * w), axis=1))), -30, 30)
    return dilate(vj, n, np.exp(s))


def score(n, logAB, p, kind):
    f = unit_scaled(n, logAB, p)
    v, j = f(grid(n - 2, p, offset=0.1234))
    H = build_H(v, j)
    if kind == "smin":
        return -np.log(max(np.linalg.svd(H, compute_uv=False)[:, -1].min(), 1e-300))
    try:
        e = effort_u(H)
    except np.linalg.LinAlgError:
        return 1e3
    return float(np.log(e.max())) if np.all(np.isfinite(e)) else 1e3


if __name__ == "__main__":
    n, kind = int(sys.argv[1]), sys.argv[2]
    p = {4: 40, 5: 12, 6: 8, 7: 6}[n]
    if len(sys.argv) > 3:
        x0 = np.load(sys.argv[3])
    else:
        mu = np.array(stored_coefficients()[n]["mu"])
        x0 = np.concatenate([np.log(mu), np.log(mu) * np.arange(1, n - 1)])
    t = time.time()
    best = (np.inf, x0)
    for it in range(3):
        r = minimize(lambda x: score(n, x, p, kind), best[1], method="Nelder-Mead",
                     options={"maxiter": 400 * len(x0), "xatol": 1e-4, "fatol": 1e-6,
                              "adaptive": True})
        best = min(best, (r.fun, r.x), key=lambda t: t[0])
        print(f" pass {it}: score {r.fun:.4f} ({r.nfev} evals, {time.time() - t:.0f} s)", flush=True)
    x = best[1]
    np.save(f"struct2_n{n}_{kind}.npy", x)
    AB = np.exp(x)
    print("A", AB[: n - 2].round(5), "B", AB[n - 2:].round(6))
    f, lam = normalise(unit_scaled(n, x, 2 * p), n, n - 2, p=2 * p)
    print("unit-size A", (AB[: n - 2] * lam).round(5), "B", (AB[n - 2:] * lam ** np.arange(1, n - 1)).round(6),
          "lam", lam)
    pm = {4: 300, 5: 40, 6: 18, 7: 10}[n]
    metrics(f, n - 2, pm, refine=4, label=f"struct2 n={n} {kind}")
