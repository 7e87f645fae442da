import numpy as np, time
from common import *
from fourier import Fourier
from fourier2 import optimise
n = 4; F = Fourier(n, 2)
box = peaks(baseline_vj(n), 2, 200)
print("box", box, "baseline line u1,u2", line_components(baseline_vj(n), 2, 200))
C0 = F.fit(baseline_vj(n))
for kinds, tag in (([("effu", 1)], "effu"), ([("lineu", 1), ("effu", 0.3)], "lineu")):
    t = time.time()
    C = optimise(F, C0, kinds, p=24, rounds=5, box=box)
    np.save(f"fourier4box_{tag}.npy", C)
    f = box_normalise(F.vj_from(C), n, 2, box)
    print(" peaks/box", (peaks(f, 2, 200) / box).round(3), "line u1,u2", line_components(f, 2, 200))
    metrics(f, 2, 300, label=f"fourier4 box {tag}"); print(" orbit", orbit_line(f, 2), time.time() - t)
