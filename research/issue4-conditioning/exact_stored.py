"""Exact exponentials with the package's stored mu (no re-search), n = 5, 6, 7."""
import numpy as np, time
from common import *
from struct_cands import unit, SPECS
for n, name, pm in ((5, "exact5", 40), (6, None, 16), (7, "exact7", 9)):
    spec = SPECS[name][1] if name else SPECS["exact6"][1]
    mu = stored_coefficients()[n]["mu"]
    by_l = {l: mu[l - 3] for l in range(3, n + 1)}
    x = np.log([by_l[l] for _, l in spec])
    f, k = unit(spec, x, n, True, 12)
    f, _ = normalise(f, n, k, p=12)
    t = time.time()
    try:
        metrics(f, k, pm, refine=6, label=f"exact exp, stored mu, n={n}")
    except np.linalg.LinAlgError as e:
        print(n, "singular", e)
    print("  ", round(time.time() - t), "s", flush=True)
