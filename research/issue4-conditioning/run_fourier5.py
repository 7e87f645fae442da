import numpy as np, time, sys
from common import *
from fourier import *
n = 5
F = Fourier(n, 2)
C0 = F.fit(baseline_vj(n))
a = grid(3, 20); v1, _ = baseline_vj(n)(a); v2, _ = F.vj_from(C0)(a); print("fit err", abs(v1 - v2).max(), F.B)
t = time.time()
C = optimise(F, C0, p=14, rounds=int(sys.argv[1]), iters=500)
np.save("fourier5_K2.npy", C)
f, lam = normalise(F.vj_from(C), n, 3)
metrics(f, 3, 48, label="fourier5 K=2 from baseline"); print(time.time() - t)
