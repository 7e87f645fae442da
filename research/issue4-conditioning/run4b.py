import numpy as np, time
from common import *
from fourier import Fourier
from fourier2 import optimise
n = 4; F = Fourier(n, 2)
C0 = F.fit(baseline_vj(n))
print("baseline orbit", orbit_line(baseline_vj(n), 2))
Cs = np.load("fourier4_K2.npy")
f, _ = normalise(F.vj_from(Cs), n, 2); print("smin-opt orbit", orbit_line(f, 2))
for kinds, tag in (([("effu", 1)], "effu"), ([("lineu", 1), ("effu", 0.3)], "lineu")):
    t = time.time()
    C = optimise(F, C0, kinds, p=24, rounds=6)
    np.save(f"fourier4_{tag}.npy", C)
    f, _ = normalise(F.vj_from(C), n, 2)
    metrics(f, 2, 300, label=f"fourier4 {tag}"); print(" orbit", orbit_line(f, 2), time.time() - t)
