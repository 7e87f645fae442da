"""Baseline: the package's product form with stored mu, n = 3..7."""
import time
from common import *
P = {3: 400, 4: 200, 5: 48, 6: 20, 7: 11}
for n in [7]:
    t = time.time()
    metrics(baseline_vj(n), n - 2, P[n], label=f"baseline n={n}")
    print("  ", round(time.time() - t, 1), "s")
