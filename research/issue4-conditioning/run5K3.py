"""n = 5, Fourier K=3 polish of the verified K=2 effort optimum, objective sup|E H^-1| with a
sigma_min barrier, adaptive points (worst points refined and kept)."""
import numpy as np, time, sys
from common import *
from fourier import Fourier
from fourier2 import optimise2
n = 5; K = int(sys.argv[1]); rounds = int(sys.argv[2]); src = sys.argv[3]; out = sys.argv[4]
F = Fourier(n, K); F2 = Fourier(n, 2)
f0, _ = normalise(F2.vj_from(np.load(src)) if np.load(src).size == n * F2.B else F.vj_from(np.load(src)), n, 3)
C0 = F.fit(f0, p=16)
t = time.time()
C = optimise2(F, C0, [("effu", 1.0), ("smin", 0.2)], p=16, rounds=rounds, iters=250)
np.save(out, C)
f, _ = normalise(F.vj_from(C), n, 3)
metrics(f, 3, 44, refine=10, label=f"fourier5 K{K} effu+smin"); print(time.time() - t)
