"""Structured candidates (few parameters): products of circle factors in the chain group.

spec: list of factors, left to right, each (angle_index, l) meaning
      exp(mu sin(a) X1 + mu^{l-2} cos(a) e_{l-1})  (exact exponential, or truncated).
Parameters: log mu per factor. Score: min over a grid (+ light refinement) of
sigma_min(H) (raw, Euclidean unit size) or -sup |E H^+|.

Usage: python struct_cands.py NAME
"""
import sys, time
import numpy as np
from scipy.optimize import minimize
from common import *
from group import product, circle_factor


def make_vj(spec, mu, n, exact=True):
    k = max(i for i, _ in spec) + 1

    def vj(alpha):
        alpha = np.atleast_2d(alpha)
        facs = [circle_factor(alpha, i, n, m, m ** (l - 2), l - 1, exact=exact)
                for (i, l), m in zip(spec, mu)]
        return product(facs)
    return vj, k


def unit(spec, logmu, n, exact, p):
    vj, k = make_vj(spec, np.exp(logmu), n, exact)
    g = grid(k, p)
    v, _ = vj(g)
    w = weights(n)
    from scipy.optimize import brentq
    s = brentq(lambda s: np.log(np.max(np.linalg.norm(v * np.exp(s * w), axis=1))), -20, 20)
    return dilate(vj, n, np.exp(s)), k


def score(spec, logmu, n, exact, p, kind):
    f, k = unit(spec, logmu, n, exact, p)
    g = grid(k, p, offset=0.1234)
    v, j = f(g)
    H = build_H(v, j)
    if kind == "smin":
        s = np.linalg.svd(H, compute_uv=False)[:, -1]
        return -np.log(max(s.min(), 1e-300))
    e = effort_u(H)
    return np.log(e.max()) if np.all(np.isfinite(e)) else 1e3


def search(spec, logmu0, n, exact=True, p=10, kind="smin", iters=600):
    r = minimize(lambda x: score(spec, x, n, exact, p, kind), logmu0, method="Nelder-Mead",
                 options={"maxiter": iters, "xatol": 1e-4, "fatol": 1e-5})
    return r.x, r.fun


SPECS = {
    # name: (n, spec, initial mu)
    "exact5": (5, [(2, 5), (1, 4), (0, 3)], None),
    "rev5": (5, [(0, 3), (1, 4), (2, 5)], None),
    "exact6": (6, [(3, 6), (2, 5), (1, 4), (0, 3)], None),
    "exact7": (7, [(4, 7), (3, 6), (2, 5), (1, 4), (0, 3)], None),
    "rev6": (6, [(0, 3), (1, 4), (2, 5), (3, 6)], None),
    # n_bar > n: one extra factor (4 angles for n = 5)
    "x5_e3": (5, [(2, 5), (1, 4), (0, 3), (3, 3)], None),
    "x5_e5": (5, [(3, 5), (2, 5), (1, 4), (0, 3)], None),
    "x5_e4": (5, [(2, 5), (3, 4), (1, 4), (0, 3)], None),
    # two factors per direction (6 angles)
    "xx5": (5, [(5, 5), (2, 5), (4, 4), (1, 4), (3, 3), (0, 3)], None),
}

if __name__ == "__main__":
    name = sys.argv[1]
    kind = sys.argv[2] if len(sys.argv) > 2 else "smin"
    n, spec, mu0 = SPECS[name]
    base = stored_coefficients()[n]["mu"]
    if mu0 is None:
        by_l = {l: base[l - 3] for l in range(3, n + 1)}
        mu0 = [by_l[l] * (0.8 if sum(1 for _, ll in spec if ll == l) > 1 else 1.0)
               for _, l in spec]
    t = time.time()
    k = max(i for i, _ in spec) + 1
    p = {2: 40, 3: 12, 4: 8, 5: 7, 6: 5}[k]
    x, fun = search(spec, np.log(mu0), n, True, p, kind)
    print(name, kind, "mu", np.exp(x).round(5), "score", fun, round(time.time() - t), "s")
    f, k = unit(spec, x, n, True, 2 * p)
    f, lam = normalise(f, n, k, p=2 * p)
    pm = {2: 300, 3: 40, 4: 16, 5: 9, 6: 7}[k]
    metrics(f, k, pm, refine=4, label=f"{name} {kind}")
    np.save(f"struct_{name}_{kind}.npy", x)
