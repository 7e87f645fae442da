"""Candidate 'free Fourier': f = trigonometric polynomial on T^{n-2}, coefficients optimised
for max min_alpha log sigma_min(H) (soft-min over a grid, analytic gradient), with the size
constraint max |f| <= 1 as a penalty; the result is then dilated to max |f| = 1 exactly and
verified by common.metrics (dense grid + local refinement).
"""
import itertools
import numpy as np
from scipy.optimize import minimize
from common import grid, build_H, weights


def modes(d, K, total=None):
    """Half-space representatives of multi-indices m in [-K, K]^d (m = 0 included)."""
    out = [np.zeros(d, int)]
    for m in itertools.product(range(-K, K + 1), repeat=d):
        m = np.array(m)
        if total is not None and np.abs(m).sum() > total:
            continue
        nz = np.nonzero(m)[0]
        if nz.size and m[nz[0]] > 0:
            out.append(m)
    return np.array(out)


class Fourier:
    def __init__(self, n, K, total=None):
        self.n, self.d = n, n - 2
        self.M = modes(self.d, K, total)       # (Q, d)
        self.B = 2 * len(self.M) - 1           # const + cos/sin pairs

    def basis(self, alpha):
        ph = alpha @ self.M[1:].T              # (P, Q-1)
        c, s = np.cos(ph), np.sin(ph)
        P = alpha.shape[0]
        Phi = np.concatenate([np.ones((P, 1)), c, s], 1)        # (P, B)
        Mf = self.M[1:].T.astype(float)                          # (d, Q-1)
        dPhi = np.concatenate([np.zeros((P, self.d, 1)), -s[:, None, :] * Mf[None],
                               c[:, None, :] * Mf[None]], 2)     # (P, d, B)
        return Phi, dPhi

    def vj_from(self, C):
        C = C.reshape(self.n, self.B)

        def vj(alpha):
            Phi, dPhi = self.basis(np.atleast_2d(alpha))
            return Phi @ C.T, np.swapaxes(np.matmul(dPhi, C.T), 1, 2)
        return vj

    def fit(self, vj, p=16):
        a = grid(self.d, p)
        v, _ = vj(a)
        Phi, _ = self.basis(a)
        C, *_ = np.linalg.lstsq(Phi, v, rcond=None)
        return C.T.ravel()


def objective(C, F, Phi, dPhi, beta, rho):
    n, B = F.n, F.B
    C = C.reshape(n, B)
    v = Phi @ C.T
    j = np.einsum("pjb,kb->pkj", dPhi, C)
    H = build_H(v, j)
    U, S, Vt = np.linalg.svd(H)
    s = S[:, -1]
    u = U[:, :, n - 1]                  # left vector for sigma_min (P, n)
    vv = Vt[:, n - 1, :] if H.shape[2] == n else Vt[:, n - 1, :]
    ls = np.log(np.maximum(s, 1e-300))
    z = -beta * ls
    zm = z.max()
    w = np.exp(z - zm)
    L = (np.log(w.sum()) + zm) / beta
    w = w / w.sum()
    # d log s / dC
    coef = w / s                          # (P,)
    G = np.zeros((n, B))
    # g1 column: H[r, 0] = f_{r-1} for r >= 2  -> dC[r-1]
    a1 = (coef * vv[:, 0])[:, None] * u[:, 2:]          # (P, n-2): rows r=2..n-1 -> comp r-1
    G[1:n - 1] += a1.T @ Phi
    # -jac columns: H[r, 2+j] = -d_j f_r
    t = np.einsum("p,pr,pj,pjb->rb", coef, u, vv[:, 2:], dPhi)
    G -= t
    dL = -G / beta * beta  # dL/dC = -sum w dlogs
    dL = -G
    # penalty on size
    r2 = (v ** 2).sum(1) - 1.0
    pos = np.maximum(r2, 0)
    pen = rho * (pos ** 2).sum()
    dpen = rho * 4 * (pos[:, None] * v).T @ Phi
    return L + pen, (dL + dpen).ravel(), float(np.exp(-ls.max() * 0 + ls.min())), float(
        np.sqrt(r2.max() + 1))


def optimise(F, C0, p=14, beta=30.0, rho=1e3, iters=400, rounds=4, seed=0, verbose=True):
    rng = np.random.default_rng(seed)
    C = C0.copy()
    for r in range(rounds):
        a = grid(F.d, p, offset=rng.uniform(0, 2 * np.pi / p))
        a = a + rng.uniform(-0.5, 0.5, a.shape) * (2 * np.pi / p)  # jittered grid
        Phi, dPhi = F.basis(a)
        fun = lambda c: objective(c, F, Phi, dPhi, beta, rho)[:2]
        res = minimize(fun, C, jac=True, method="L-BFGS-B", options={"maxiter": iters})
        C = res.x
        _, _, smin, sz = objective(C, F, Phi, dPhi, beta, rho)
        if verbose:
            print(f"  round {r}: grid smin {smin:.3e} size {sz:.4f} (L={res.fun:.4f}, "
                  f"{res.nit} it)", flush=True)
    return C
