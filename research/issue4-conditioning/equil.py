"""Gain at the forward-stable straight-line equilibrium alpha* vs sup over the torus."""
import numpy as np
from common import *
from zeros import find_zeros
for n in (4, 5, 6):
    vj = baseline_vj(n); k = n - 2
    zs = [z for z, ev, _ in find_zeros(vj, n, k, p=12) if np.all(ev.real < 0)]
    z = zs[0]
    v, j = vj(z[None]); H = build_H(v, j)
    print(f"n={n} alpha*={z.round(3)}  |E H^-1|(alpha*) = {effort_u(H)[0]:.3g}", end="  ")
    # within a ball of radius r around alpha*
    for r in (0.3, 1.0):
        pts = z + r * (2 * np.random.default_rng(0).uniform(size=(20000, k)) - 1)
        v, j = vj(pts); print(f"sup within {r} rad: {effort_u(build_H(v, j)).max():.3g}", end="  ")
    print()
