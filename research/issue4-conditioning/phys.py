"""Physical effort of candidates for the unicycle + 2 trailers (hitches 0.6 m), straight line
at 0.5 m/s, precision 0.5 m (tube 0.45 m), heading and last-hitch bounds pi/4 (the package
tracker's defaults). For each candidate unit function:
  1. (eps, eta) chosen as the package does (_chain_dilation logic, on the candidate's grid),
  2. over a torus grid: chain state x = f(alpha) (x~ = 0), vehicle configuration from the
     inverse chart (Newton), g0 and the input map N from the chart, U = H^-1 (-g0) (law 17
     with x~ = 0), tractor controls w = N^-1 (u1, u2) = (v0, omega0);
  3. reports sup |v0|, sup |omega0| over the torus, and at the stable equilibrium.
Usage: python phys.py   (candidates listed at the bottom)
"""
import sys, time
import numpy as np
from scipy.optimize import brentq
sys.path.insert(0, "/work/main/src")
import transverse as tv
from transverse.tracking import _chain_exponents
from common import grid, build_H, baseline_vj, weights


def dilation(vj, k, chart, limits, radius, p):
    values, _ = vj(grid(k, p))
    n = values.shape[1]
    peak = np.abs(values).max(0)
    pe, qe = _chain_exponents(n)
    i, j = chart.position
    caps = [(h, np.log(c / peak[h])) for h, c in limits]

    def log_radius(A, B):
        sc = np.exp(pe * A + qe * B)
        return np.log(np.max(np.hypot(sc[i] * values[:, i], sc[j] * values[:, j])))
    target = np.log(radius)
    for h, cap in caps:
        point = (lambda s, h=h, cap=cap: (s, (cap - pe[h] * s) / qe[h])) if qe[h] else \
            (lambda s, h=h, cap=cap: (cap / pe[h], s))
        g = lambda s, point=point: log_radius(*point(s)) - target
        if g(-40.0) * g(40.0) > 0:
            continue
        A, B = point(brentq(g, -40.0, 40.0))
        if all(pe[m] * A + qe[m] * B <= c + 1e-9 for m, c in caps):
            return np.exp(A), np.exp(B), np.exp(pe * A + qe * B)
    raise RuntimeError("no dilation")


def inverse_chart(chart, x, dim, iters=40):
    q = np.zeros((x.shape[0], dim))
    for _ in range(iters):
        r = chart.phi(q) - x
        J = chart.jacobian(q)
        q = q - np.linalg.solve(J, r[..., None])[..., 0]
    return q, np.abs(chart.phi(q) - x).max()


def physical(vj, k, veh, chart, limits, p_grid, speed=0.5, radius=0.45):
    a, b, scale = dilation(vj, k, chart, limits, radius, 24 if k <= 3 else 10)
    al = grid(k, p_grid)
    v, j = vj(al)
    x = v * scale
    J = j * scale[:, None]
    q, err = inverse_chart(chart, x, veh.dim)
    ok = np.all(np.isfinite(q), axis=1) & chart.in_domain(q)
    xs, N, g0 = chart.terms(list(q.T), [speed, 0.0, 0.0])
    g0 = np.stack(np.broadcast_arrays(*g0), -1)
    H = build_H(x, J)
    U = np.linalg.solve(H, -g0[..., None])[..., 0]
    n11, n12, n21, n22 = (np.broadcast_to(c, U.shape[:1]) for c in N)
    det = n11 * n22 - n12 * n21
    v0 = (n22 * U[:, 0] - n12 * U[:, 1]) / det
    w0 = (n11 * U[:, 1] - n21 * U[:, 0]) / det
    return dict(eps=a, eta=b / a, inv_err=float(err), in_domain=float(ok.mean()),
                v0=float(np.abs(v0[ok]).max()), w0=float(np.abs(w0[ok]).max()),
                ad=float(np.abs(U[ok, 2:]).max()),
                peaks=(np.abs(x).max(0)).round(4).tolist())


if __name__ == "__main__":
    t = time.time()
    veh = tv.make_vehicle("unicycle-trailers", hitches=[0.6, 0.6])
    chart = veh.chart("flat")
    limits = tuple(chart.limit_component(nm, np.pi / 4) for nm in ["heading", *chart.limits])
    if "--z2" in sys.argv:   # first hitch: |z2| <= tan(pi/4) / (d1 d2), z2 ~ tan(beta1)/(d1 d2)
        limits = limits + ((1, 1.0 / (0.6 * 0.6)),)
    print("limits", limits, "chart", round(time.time() - t, 1), "s", flush=True)
    from cands import CANDIDATES5, EXTRA5
    for name, vj in list(CANDIDATES5()) + list(EXTRA5()):
        r = physical(vj, 3, veh, chart, limits, 24)
        print(f"{name:28s} eps {r['eps']:.3f} eta {r['eta']:.2f}  sup|v0| {r['v0']:.3g} m/s  "
              f"sup|w0| {r['w0']:.3g} rad/s  sup|alpha'| {r['ad']:.3g}  (in domain "
              f"{r['in_domain']:.2f}, inv err {r['inv_err']:.1e}) peaks {r['peaks']}", flush=True)
