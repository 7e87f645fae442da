"""Global search (differential evolution) over the exact-exponential A,B family (struct2)."""
import sys, time
import numpy as np
from scipy.optimize import differential_evolution
import struct2
from common import *
n, kind = int(sys.argv[1]), sys.argv[2]
p = {4: 30, 5: 10, 6: 7}[n]
bounds = [(-5, 1)] * (n - 2) + [(-8, 1)] * (n - 2)
t = time.time()
r = differential_evolution(lambda x: struct2.score(n, x, p, kind), bounds, popsize=12, maxiter=150,
                           tol=1e-7, seed=1, polish=False, workers=1, updating="deferred")
print("DE", r.fun, r.nfev, round(time.time() - t), "s", flush=True)
from scipy.optimize import minimize
r2 = minimize(lambda x: struct2.score(n, x, p + 2, kind), r.x, method="Nelder-Mead",
              options={"maxiter": 3000, "xatol": 1e-5, "fatol": 1e-7, "adaptive": True})
print("NM", r2.fun, flush=True)
np.save(f"de_n{n}_{kind}.npy", r2.x)
AB = np.exp(r2.x)
f, lam = normalise(struct2.unit_scaled(n, r2.x, 2 * p), n, n - 2, p=2 * p)
print("unit-size A", (AB[: n - 2] * lam).round(5), "B", (AB[n - 2:] * lam ** np.arange(1, n - 1)).round(6))
metrics(f, n - 2, {4: 300, 5: 40, 6: 18}[n], refine=4, label=f"DE struct2 n={n} {kind}")
