"""Zeros of F = (f2..f_{n-1}) on the torus (steady straight-line equilibria: u = e1, alpha'=0)
and the stability of alpha' = s (H^-1 e1)_alpha there (s = +1 forward, -1 backward)."""
import numpy as np, sys
from scipy.optimize import root
from common import *

def alpha_field(vj, n):
    def fld(a):
        v, j = vj(np.atleast_2d(a))
        return np.linalg.solve(build_H(v, j)[0], np.eye(n)[:, 0])[2:]
    return fld

def find_zeros(vj, n, k, p=24):
    a = grid(k, p)
    v, _ = vj(a)
    F = v[:, 1:n - 1]
    idx = np.argsort(np.linalg.norm(F, axis=1))[:60]
    zs = []
    for i in idx:
        r = root(lambda x: vj(x[None])[0][0, 1:n - 1], a[i], tol=1e-13)
        if r.success and np.linalg.norm(r.fun) < 1e-10:
            z = r.x % TWO_PI
            if all(np.linalg.norm((z - q + np.pi) % TWO_PI - np.pi) > 1e-5 for q in zs):
                zs.append(z)
    fld = alpha_field(vj, n)
    out = []
    for z in zs:
        J = np.stack([(fld(z + 1e-6 * e) - fld(z - 1e-6 * e)) / 2e-6 for e in np.eye(k)], 1)
        ev = np.linalg.eigvals(J)
        out.append((z, ev, vj(z[None])[0][0]))
    return out

def report(vj, n, k, label):
    zs = find_zeros(vj, n, k)
    print(label, len(zs), "zeros of F")
    for z, ev, val in zs:
        fw = "fwd-stable" if np.all(ev.real < 0) else ("bwd-stable" if np.all(ev.real > 0) else "saddle")
        print("   alpha", z.round(3), "eig", np.round(ev, 4), fw, "f1,fn", val[0].round(3), val[-1].round(3))

if __name__ == "__main__":
    for n in (3, 4, 5, 6):
        report(baseline_vj(n), n, n - 2, f"baseline n={n}")
