"""Shared tools for issue 4 research: chain H, metrics over the torus, baseline function.

A candidate is a batched function vj(alpha (P,k)) -> (value (P,n), jac (P,n,k)).
H(alpha) = [g1(f), e2, -df/dalpha], g1(x) = (1, 0, x2, ..., x_{n-1}).
"""
import sys
import numpy as np
from scipy.optimize import minimize

sys.path.insert(0, "/work/main/src")
from transverse.functions.chain import _product_form, stored_coefficients  # noqa: E402
from transverse.functions.certify import matrix_scales  # noqa: E402

TWO_PI = 2 * np.pi


def weights(n):
    return np.array([1, *range(1, n)], dtype=float)


def grid(k, p, offset=0.0):
    ax = np.arange(p) * TWO_PI / p + offset
    m = np.meshgrid(*([ax] * k), indexing="ij")
    return np.stack([x.ravel() for x in m], -1)


def build_H(value, jac):
    P, n = value.shape
    g1 = np.zeros((P, n))
    g1[:, 0] = 1.0
    g1[:, 2:] = value[:, 1:n - 1]
    g2 = np.zeros((P, n))
    g2[:, 1] = 1.0
    return np.concatenate([g1[:, :, None], g2[:, :, None], -jac], axis=2)


def sig_min(H, scales=None):
    """sigma_min of H (accurate via equilibration when square)."""
    if scales is None or H.shape[-1] != H.shape[-2]:
        return np.linalg.svd(H, compute_uv=False)[..., -1]
    row, col = scales
    Hs = H / row[:, None] / col
    inv = np.linalg.inv(Hs) / col[:, None] / row
    return 1.0 / np.linalg.svd(inv, compute_uv=False)[..., 0]


def pinv(H):
    """H^+ = H^T (H H^T)^-1, batched, via QR of H^T (no squaring of the condition)."""
    Ht = np.swapaxes(H, -1, -2)
    Q, R = np.linalg.qr(Ht)
    # H^+ = Q R^{-T}
    Rinv = np.linalg.inv(R)
    return Q @ np.swapaxes(Rinv, -1, -2)


def effort_u(H):
    """|E H^+|_2: gain from rhs to (u1, u2) (reparametrisation-invariant for square H)."""
    Hp = pinv(H)
    return np.linalg.svd(Hp[:, :2, :], compute_uv=False)[..., 0]


def line_effort(H):
    """(|u| , |alpha_dot|) for rhs = e1 (straight-line reference at unit speed, x~ = 0)."""
    Hp = pinv(H)
    x = Hp[:, :, 0]
    return np.linalg.norm(x[:, :2], axis=1), np.linalg.norm(x[:, 2:], axis=1)


def refine_min(obj, starts, k):
    """Local minimisation (Nelder-Mead then Powell) of a scalar obj(alpha (k,))."""
    best = (np.inf, None)
    for a0 in starts:
        r = minimize(lambda a: obj(a), a0, method="Nelder-Mead",
                     options={"xatol": 1e-9, "fatol": 1e-16, "maxiter": 4000})
        r2 = minimize(lambda a: obj(a), r.x, method="Powell",
                      options={"xtol": 1e-9, "ftol": 1e-14, "maxiter": 4000})
        for rr in (r, r2):
            if rr.fun < best[0]:
                best = (float(rr.fun), rr.x % TWO_PI)
    return best


def size(vj, k, p, refine=4, w=None):
    """max |f| (Euclidean) over grid + refinement."""
    a = grid(k, p)
    v, _ = vj(a)
    nrm = np.linalg.norm(v, axis=1)
    idx = np.argsort(-nrm)[:refine]
    m, _ = refine_min(lambda x: -np.linalg.norm(vj(x[None])[0][0]), a[idx], k)
    return max(nrm.max(), -m)


def metrics(vj, k, p, refine=6, label="", verbose=True):
    """Worst cases over a grid of p^k points + local refinement.

    Returns dict: smin (raw sigma_min H), smin_eq (equilibrated), eff_u (sup |E H^+|),
    line_u, line_ad (sup over torus for rhs = e1), size.
    """
    a = grid(k, p)
    out = {}
    # chunked evaluation
    chunks = np.array_split(np.arange(a.shape[0]), max(1, a.shape[0] // 20000))
    v0, j0 = vj(grid(k, min(p, 8)))
    scales = matrix_scales(build_H(v0, j0))
    s_all, se_all, eu_all, lu_all, la_all = [], [], [], [], []
    for c in chunks:
        v, j = vj(a[c])
        H = build_H(v, j)
        if np.any(np.linalg.svd(H, compute_uv=False)[:, -1] == 0):
            raise np.linalg.LinAlgError("singular on grid")
        s_all.append(sig_min(H, scales))
        Hs = H / scales[0][:, None] / scales[1]
        se_all.append(np.linalg.svd(Hs, compute_uv=False)[:, -1])
        eu_all.append(effort_u(H))
        lu, la = line_effort(H)
        lu_all.append(lu)
        la_all.append(la)
    s = np.concatenate(s_all)
    se = np.concatenate(se_all)
    eu = np.concatenate(eu_all)
    lu = np.concatenate(lu_all)
    la = np.concatenate(la_all)

    def one(alpha):
        v, j = vj(np.atleast_2d(alpha))
        return build_H(v, j)

    def safe(fn, H, sign):
        try:
            val = fn(H)[0]
        except np.linalg.LinAlgError:
            val = 0.0 if sign > 0 else np.inf
        if not np.isfinite(val):
            val = 0.0 if sign > 0 else np.inf
        return sign * val

    def ref(vals, fn, sign):
        idx = np.argsort(sign * vals)[:refine]
        m, x = refine_min(lambda al: safe(fn, one(al), sign), a[idx], k)
        return min(np.min(sign * vals), m) * sign

    out["smin_grid"] = float(s.min())
    out["smin"] = float(ref(s, lambda H: sig_min(H, scales), 1))
    out["smin_eq"] = float(ref(se, lambda H: np.linalg.svd(H / scales[0][:, None] / scales[1],
                                                              compute_uv=False)[:, -1], 1))
    out["eff_u"] = float(ref(eu, effort_u, -1))
    out["line_u"] = float(ref(lu, lambda H: line_effort(H)[0], -1))
    out["line_ad"] = float(ref(la, lambda H: line_effort(H)[1], -1))
    out["size"] = float(size(vj, k, p))
    if verbose:
        print(f"{label:30s} size {out['size']:.4f}  smin {out['smin']:.3e} (grid "
              f"{out['smin_grid']:.3e})  smin_eq {out['smin_eq']:.3e}  sup|E H+| "
              f"{out['eff_u']:.3e}  line |u| {out['line_u']:.3e} |ad| {out['line_ad']:.3e}",
              flush=True)
    return out


def baseline_vj(n, mu=None):
    mu = tuple(stored_coefficients()[n]["mu"]) if mu is None else tuple(mu)

    def vj(alpha):
        return _product_form(np.asarray(alpha, float), mu)
    return vj


def dilate(vj, n, lam):
    """Homogeneous dilation of a candidate: x_k scaled by lam^w_k."""
    d = lam ** weights(n)

    def out(alpha):
        v, j = vj(alpha)
        return v * d, j * d[:, None]
    return out


def normalise(vj, n, k, p=24):
    """Dilate homogeneously so that max |f| = 1 (Euclidean, grid + refinement)."""
    from scipy.optimize import brentq
    g = grid(k, p)
    v, _ = vj(g)
    w = weights(n)
    lam = np.exp(brentq(lambda s: np.log(np.max(np.linalg.norm(v * np.exp(s * w), axis=1))),
                        -20, 20))
    lam = lam * np.exp(brentq(lambda s: np.log(size(dilate(vj, n, lam * np.exp(s)), k, p)),
                              -0.3, 0.3, xtol=1e-8))
    return dilate(vj, n, lam), lam


def orbit_line(vj, k, T=200.0, starts=3, seed=0):
    """Steady straight-line tracking (x~ = 0, unit speed, unit size): integrate
    alpha' = (H^-1 e1)_alpha and record |u| = |(H^-1 e1)_{1,2}| along the orbit.
    Returns (max |u|, mean |u|, max |alpha'|) over the orbits."""
    from scipy.integrate import solve_ivp
    rng = np.random.default_rng(seed)

    def rhs(t, a):
        v, j = vj(a[None])
        y = np.linalg.solve(build_H(v, j)[0], np.eye(v.shape[1])[:, 0])
        return y[2:]
    mx, mean, amx = 0.0, [], 0.0
    for s in range(starts):
        a0 = rng.uniform(0, TWO_PI, k)
        sol = solve_ivp(rhs, (0, T), a0, rtol=1e-8, atol=1e-10, max_step=0.05, dense_output=False)
        v, j = vj(sol.y.T)
        H = build_H(v, j)
        y = np.linalg.solve(H, np.broadcast_to(np.eye(v.shape[1])[:, :1], H.shape[:2] + (1,)))[..., 0]
        un = np.linalg.norm(y[:, :2], axis=1)
        mx = max(mx, un.max()); mean.append(un.mean()); amx = max(amx, np.abs(y[:, 2:]).max())
    return mx, float(np.mean(mean)), amx


def peaks(vj, k, p):
    v, _ = vj(grid(k, p))
    return np.abs(v).max(0)


def line_components(vj, k, p):
    """sup over the grid of |u1| and |u2| for rhs e1."""
    a = grid(k, p)
    out = np.zeros(2)
    for c in np.array_split(np.arange(a.shape[0]), max(1, a.shape[0] // 20000)):
        v, j = vj(a[c])
        y = pinv(build_H(v, j))[:, :, 0]
        out = np.maximum(out, np.abs(y[:, :2]).max(0))
    return out


def box_normalise(vj, n, k, box, p=24):
    """Isotropic dilation so that max_k peak_k / box_k = 1 (grid + refinement)."""
    from scipy.optimize import brentq
    w = weights(n)

    def excess(s):
        f = dilate(vj, n, np.exp(s))
        a = grid(k, p)
        v, _ = f(a)
        r = np.abs(v) / box
        idx = np.argsort(-r.max(1))[:4]
        best = r.max()
        for kk in range(n):
            m, _ = refine_min(lambda x: -abs(f(x[None])[0][0, kk]) / box[kk], a[idx], k)
            best = max(best, -m)
        return np.log(best)
    s = brentq(excess, -3, 3, xtol=1e-8)
    return dilate(vj, n, np.exp(s))
