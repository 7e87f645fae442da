import numpy as np, time, sys
from common import *
from fourier import Fourier
from fourier2 import optimise
n = 5; F = Fourier(n, 2)
tag = sys.argv[1]; rounds = int(sys.argv[2]); start = sys.argv[3] if len(sys.argv) > 3 else None
kinds = {"effu": [("effu", 1)], "lineu": [("lineu", 1), ("effu", 0.3)], "smin": [("smin", 1)]}[tag]
box = peaks(baseline_vj(n), 3, 48)
C0 = F.fit(baseline_vj(n)) if start is None else np.load(start)
t = time.time()
C = optimise(F, C0, kinds, p=14, rounds=rounds, iters=300, box=box)
np.save(f"fourier5box_{tag}.npy", C)
f = box_normalise(F.vj_from(C), n, 3, box)
print(" peaks/box", (peaks(f, 3, 40) / box).round(3), "line u1,u2", line_components(f, 3, 40))
metrics(f, 3, 40, label=f"fourier5 box {tag}"); print(" orbit", orbit_line(f, 3, T=100), time.time() - t)
