"""Core benchmark: coefficient search and certificate time per n (both stored
constructions), batched ChainLaw cost (the default construction).

Prints a table; not a test. Usage: python benchmarks/bench_core.py [--search]
(--search also times the coefficient search, which takes minutes for n >= 6).
"""

from __future__ import annotations

import sys
import time

import numpy as np

import transverse as tv
from transverse.functions.chain import stored_coefficients


def best_of(fn, repeat=5):
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times)


def main(argv):
    search = "--search" in argv
    print(f"transverse {tv.__version__}, numpy {np.__version__}")
    print(f"{'n':>2} {'construction':>12} {'search s':>9} {'certify s':>10} "
          f"{'min sigma(H)':>13} {'equilibrated':>13} {'50 digits':>10} {'holds':>6}")
    for construction in ("product", "exponential"):
        for n in sorted(stored_coefficients(construction)):
            t_search = (f"{tv.search_coefficients(n).seconds:9.2f}"
                        if search and construction == "product" else f"{'-':>9}")
            f = tv.chain_transverse_function(n, construction=construction)
            t0 = time.perf_counter()
            cert = tv.certify(tv.ChainSystem(n), f)
            t_cert = time.perf_counter() - t0
            print(f"{n:2d} {construction:>12} {t_search} {t_cert:10.2f} "
                  f"{cert.min_singular_value:13.3e} {cert.scaled_min_singular_value:13.3e} "
                  f"{cert.verified_min_singular_value:10.3e} {cert.holds!s:>6}", flush=True)
    print()
    print(f"{'n':>2} {'construction':>12} {'states':>7} {'ChainLaw ms':>12} {'us/state':>9}")
    rng = np.random.default_rng(0)
    for n in sorted(stored_coefficients()):
        N = 100_000
        f = tv.chain_transverse_function(n, eps=0.5)
        law = tv.ChainLaw(f, -1.0, lambda t, x: np.sin(t) * x)
        x = rng.normal(size=(N, n))
        alpha = rng.uniform(0, 2 * np.pi, (N, n - 2))
        dt = best_of(lambda law=law, x=x, alpha=alpha: law(0.3, x, alpha))
        print(f"{n:2d} {f.construction:>12} {N:7d} {dt * 1e3:12.1f} {dt / N * 1e6:9.3f}")


if __name__ == "__main__":
    main(sys.argv[1:])
