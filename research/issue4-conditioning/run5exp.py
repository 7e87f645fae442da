"""Fourier (K=3) polish of the exact-exponential product (candidate 3) for n = 5."""
import numpy as np, time, sys
from common import *
from fourier import Fourier
from fourier2 import optimise2
from struct_cands import make_vj, unit, SPECS
n = 5; K = 3; F = Fourier(n, K)
tag = sys.argv[1]; rounds = int(sys.argv[2])
kinds = {"effu": [("effu", 1)], "smin": [("smin", 1)], "mix": [("smin", 1), ("effu", 1)]}[tag]
x = np.load("struct_exact5_smin.npy")
f0, _ = unit(SPECS["exact5"][1], x, n, True, 24)
f0, _ = normalise(f0, n, 3)
C0 = F.fit(f0, p=16)
a = grid(3, 20); print("fit err", abs(f0(a)[0] - F.vj_from(C0)(a)[0]).max(), flush=True)
t = time.time()
C = optimise2(F, C0, kinds, p=14, rounds=rounds, iters=300)
np.save(f"fourier5exp_{tag}.npy", C)
f, _ = normalise(F.vj_from(C), n, 3)
metrics(f, 3, 40, label=f"fourier5 exp-start K3 {tag}"); print(time.time() - t)
