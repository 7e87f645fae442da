import numpy as np, time, sys
from common import *
from fourier import Fourier
from fourier2 import optimise
n = 4; K = int(sys.argv[1]); tag = sys.argv[2]; seed = int(sys.argv[3]) if len(sys.argv) > 3 else -1
kinds = {"effu": [("effu", 1)], "smin": [("smin", 1)]}[tag]
F = Fourier(n, K); F2 = Fourier(n, 2)
if seed < 0:
    f2, _ = normalise(F2.vj_from(np.load(f"fourier4_{'K2' if tag == 'smin' else 'effu'}.npy")), n, 2)
    C0 = F.fit(f2, p=4 * K + 4)
else:   # random start: random small trig poly plus a baseline-like circle
    rng = np.random.default_rng(seed)
    C0 = F.fit(baseline_vj(n), p=4 * K + 4) + 0.05 * rng.standard_normal(n * F.B)
t = time.time()
C = optimise(F, C0, kinds, p=8 * K, rounds=5, iters=400, seed=max(seed, 0))
np.save(f"fourier4_K{K}_{tag}_{seed}.npy", C)
f, _ = normalise(F.vj_from(C), n, 2)
metrics(f, 2, 300, label=f"fourier4 K={K} {tag} seed {seed}"); print(time.time() - t)
