"""Dense verification of the exact-exponential A,B candidates (grid + refinement)."""
import numpy as np, time
import struct2
from common import *
for n, fn, p in ((5, "struct2_n5_effu.npy", 64), (5, "struct2_n5_smin.npy", 64), (6, "struct2_n6_smin.npy", 26)):
    t = time.time()
    x = np.load(fn)
    f, lam = normalise(struct2.unit_scaled(n, x, 20), n, n - 2, p=20)
    AB = np.exp(x)
    print(fn, "A", (AB[:n-2] * lam).round(6).tolist(), "B", (AB[n-2:] * lam ** np.arange(1, n - 1)).round(6).tolist())
    metrics(f, n - 2, p, refine=12, label=f"verify {fn} p={p}")
    print("  ", round(time.time() - t), "s", flush=True)
