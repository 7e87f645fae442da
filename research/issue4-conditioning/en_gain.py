"""sup over the torus of |E H^-1 e_n| (to compare with bound.py) for the n = 5 candidates."""
import numpy as np
from common import *
from cands import CANDIDATES5
n = 5
for name, vj in CANDIDATES5():
    f, _ = normalise(vj, n, 3)
    a = grid(3, 36)
    v, j = f(a)
    Hp = pinv(build_H(v, j))
    g = np.linalg.norm(Hp[:, :2, n - 1], axis=1)
    print(f"{name:28s} sup|E H^-1 e_n| = {g.max():.3g}   sup|E H^-1| = {effort_u(build_H(v, j)).max():.3g}")
