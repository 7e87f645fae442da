import numpy as np
from common import *
from fourier import Fourier
from fourier2 import objective
n = 4; F = Fourier(n, 2); C0 = F.fit(baseline_vj(n))
a = grid(2, 10); Phi, dPhi = F.basis(a)
rng = np.random.default_rng(1); C = C0 + 0.01 * rng.standard_normal(C0.size)
for kinds in ([("smin", 1)], [("lineu", 1)], [("effu", 1)]):
    L, g, _ = objective(C, F, Phi, dPhi, kinds, 30, 1e3)
    e = rng.standard_normal(C.size) * 1e-7
    L2, _, _ = objective(C + e, F, Phi, dPhi, kinds, 30, 1e3)
    print(kinds, L2 - L, g @ e)
