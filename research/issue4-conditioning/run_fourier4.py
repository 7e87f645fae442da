import numpy as np, time
from common import *
from fourier import *
n = 4
F = Fourier(n, 2)
C0 = F.fit(baseline_vj(n))
# fit check
a = grid(2, 30); v1, _ = baseline_vj(n)(a); v2, _ = F.vj_from(C0)(a); print("fit err", abs(v1 - v2).max())
# gradient check
a = grid(2, 10); Phi, dPhi = F.basis(a)
rng = np.random.default_rng(1); C = C0 + 0.01 * rng.standard_normal(C0.size)
L, g, *_ = objective(C, F, Phi, dPhi, 30, 1e3)
e = rng.standard_normal(C.size) * 1e-7
L2, *_ = objective(C + e, F, Phi, dPhi, 30, 1e3)
print("grad check", (L2 - L), g @ e)
metrics(F.vj_from(C0), 2, 200, label="fit of baseline")
t = time.time()
C = optimise(F, C0, p=24, rounds=6)
f, lam = normalise(F.vj_from(C), n, 2)
metrics(f, 2, 300, label="fourier K=2 from baseline"); print(time.time() - t)
np.save("fourier4_K2.npy", C)
