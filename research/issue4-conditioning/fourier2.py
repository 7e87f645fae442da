"""Free trigonometric-polynomial f on T^{n-2}, optimised against one of three worst-case
objectives over the torus (soft-max over a jittered grid, analytic gradient):

  'smin'  : maximise min sigma_min(H)                 (the package's criterion)
  'effu'  : minimise sup |E H^-1|      E = [I_2 0]   (gain rhs -> (u1, u2))
  'lineu' : minimise sup |E H^-1 e1|  (+ gamma * effu) (steady straight-line effort)

Size: penalty on max |f|^2 > 1 on the grid; final function dilated to max |f| = 1.
For each point the derivative of the quantity q is written dq = left^T dH right.
"""
import numpy as np
from scipy.optimize import minimize
from common import grid, build_H
from fourier import Fourier  # noqa: F401  (basis)


def point_terms(H, kind):
    P, n, nb = H.shape
    if kind == "smin":
        U, S, Vt = np.linalg.svd(H)
        return S[:, -1], U[:, :, n - 1], Vt[:, n - 1, :], -1.0   # maximise -> sign -1
    Hinv = np.linalg.inv(H)
    if kind == "lineu":
        y = Hinv[:, :, 0]
        u = y[:, :2]
        q = np.linalg.norm(u, axis=1)
        left = -np.einsum("pij,pi->pj", Hinv[:, :2, :], u / q[:, None])
        return q, left, y, 1.0
    if kind == "effu":
        M = Hinv[:, :2, :]
        Uu, S, Vt = np.linalg.svd(M)
        p = Uu[:, :, 0]
        qv = Vt[:, 0, :]
        left = -np.einsum("pij,pi->pj", M, p)
        right = np.einsum("pij,pj->pi", Hinv, qv)
        return S[:, 0], left, right, 1.0
    raise ValueError(kind)


def grad_C(F, left, right, coef, Phi, dPhi):
    n = F.n
    G = np.zeros((n, F.B))
    a1 = (coef * right[:, 0])[:, None] * left[:, 2:]
    G[1:n - 1] += a1.T @ Phi
    M = coef[:, None] * right[:, 2:]                       # (P, d)
    T = np.matmul(M[:, None, :], dPhi)[:, 0, :]            # (P, B)
    G -= left.T @ T
    return G


def objective(C, F, Phi, dPhi, kinds, beta, rho, box=None):
    n, B = F.n, F.B
    Cm = C.reshape(n, B)
    v = Phi @ Cm.T
    j = np.swapaxes(np.matmul(dPhi, Cm.T), 1, 2)
    H = build_H(v, j)
    total, grad, info = 0.0, np.zeros((n, B)), {}
    for kind, gam in kinds:
        q, left, right, sgn = point_terms(H, kind)
        lq = np.log(np.maximum(q, 1e-300))
        z = -sgn * beta * lq       # smin: +beta*(-log)?? see below
        # minimise softmax of (sgn * log q): smin -> -log s ; effu/lineu -> log q
        z = beta * sgn * lq
        zm = z.max()
        w = np.exp(z - zm)
        L = (np.log(w.sum()) + zm) / beta
        w /= w.sum()
        coef = sgn * w / q
        total += gam * L
        grad += gam * grad_C(F, left, right, coef, Phi, dPhi)
        info[kind] = float(q.min() if sgn < 0 else q.max())
    if box is None:
        r2 = (v ** 2).sum(1) - 1.0
        pos = np.maximum(r2, 0)
        total += rho * (pos ** 2).sum()
        grad += rho * 4 * (pos[:, None] * v).T @ Phi
        info["size"] = float(np.sqrt(r2.max() + 1))
    else:
        r2 = (v / box) ** 2 - 1.0                     # (P, n)
        pos = np.maximum(r2, 0)
        total += rho * (pos ** 2).sum()
        grad += rho * 4 * (pos * v / box ** 2).T @ Phi
        info["box"] = float(np.sqrt(r2.max() + 1))
    return total, grad.ravel(), info


def optimise(F, C0, kinds, p=14, beta=30.0, rho=1e3, iters=400, rounds=4, seed=0,
             verbose=True, box=None):
    rng = np.random.default_rng(seed)
    C = C0.copy()
    for r in range(rounds):
        a = grid(F.d, p, offset=rng.uniform(0, 2 * np.pi / p))
        a = a + rng.uniform(-0.5, 0.5, a.shape) * (2 * np.pi / p)
        Phi, dPhi = F.basis(a)
        fun = lambda c: objective(c, F, Phi, dPhi, kinds, beta, rho, box)[:2]
        res = minimize(fun, C, jac=True, method="L-BFGS-B", options={"maxiter": iters})
        C = res.x
        info = objective(C, F, Phi, dPhi, kinds, beta, rho, box)[2]
        if verbose:
            print(f"  round {r}: {info} (L={res.fun:.4f}, {res.nit} it)", flush=True)
    return C


def worst_points(F, C, kind, a, m=8):
    """Locally refine the m worst grid points of quantity `kind` (Nelder-Mead)."""
    from common import refine_min
    vj = F.vj_from(C)

    def q(al):
        v, j = vj(np.atleast_2d(al))
        H = build_H(v, j)
        try:
            val, *_ , sgn = point_terms(H, kind)
        except np.linalg.LinAlgError:
            return -1e300 if kind != "smin" else 0.0
        return val[0]
    v, j = vj(a)
    vals, *_ , sgn = point_terms(build_H(v, j), kind)
    order = np.argsort(-sgn * np.log(np.maximum(vals, 1e-300)))[:m] if sgn > 0 else np.argsort(vals)[:m]
    out = []
    for i in order:
        from scipy.optimize import minimize as mz
        r = mz(lambda x: (-q(x) if sgn > 0 else q(x)), a[i], method="Nelder-Mead",
               options={"xatol": 1e-6, "fatol": 1e-12, "maxiter": 300})
        out.append(r.x % (2 * np.pi))
    return np.array(out)


def optimise2(F, C0, kinds, p=14, beta=30.0, rho=1e3, iters=300, rounds=6, seed=0,
              verbose=True, box=None, keep=400):
    """As optimise, plus adaptive points: after each round the worst points (locally refined)
    are added to the point set, so that the optimiser cannot hide near-singular points
    between grid nodes."""
    rng = np.random.default_rng(seed)
    C = C0.copy()
    extra = np.zeros((0, F.d))
    for r in range(rounds):
        a = grid(F.d, p, offset=rng.uniform(0, 2 * np.pi / p))
        a = a + rng.uniform(-0.5, 0.5, a.shape) * (2 * np.pi / p)
        pts = np.concatenate([a, extra]) if extra.size else a
        Phi, dPhi = F.basis(pts)
        fun = lambda c: objective(c, F, Phi, dPhi, kinds, beta, rho, box)[:2]
        res = minimize(fun, C, jac=True, method="L-BFGS-B", options={"maxiter": iters})
        C = res.x
        info = objective(C, F, Phi, dPhi, kinds, beta, rho, box)[2]
        new = np.concatenate([worst_points(F, C, kd, a) for kd, _ in kinds])
        extra = np.concatenate([extra, new])[-keep:]
        if verbose:
            print(f"  round {r}: {info} (L={res.fun:.4f}, {res.nit} it, {len(extra)} extra)",
                  flush=True)
    return C
