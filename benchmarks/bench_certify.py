"""Re-certify every shipped chain function against the record of its certificate, and
compare the exponential construction's control gain with the product's.

What the test suite does not redo on every run (tests/test_functions.py): it re-certifies
the shipped functions of n <= 5 and checks, for every n, that the coefficients hash to
their records (src/transverse/data/chain_mu_certified.json); this re-certifies n = 3..8,
both constructions, with the suite's checks, then redoes the control-gain comparison of
n = 5..7 with fresh certificates. About a minute; prints a table and exits 1 if a check
fails. Usage: python benchmarks/bench_certify.py
"""

from __future__ import annotations

import time

import numpy as np

import transverse as tv
from transverse.functions.chain import stored_coefficients
from transverse.functions.search import certified_records, coefficient_digest
from transverse.functions.torus import torus_grid, torus_minimum

# The tolerances of tests/test_functions.py: the 50-digit recheck agrees to 1 %, the
# figures of a certificate to 5 % (grid and refinement are deterministic, BLAS may not be).
AGREEMENT, FIGURES = 1e-2, 0.05
GAIN_POINTS = {5: 24, 6: 10, 7: 6}


def close(a: float, b: float, rel: float) -> bool:
    return abs(a - b) <= rel * abs(b)


def certify_shipped() -> list[str]:
    """Certify each shipped entry; the failed checks, as messages."""
    failures = []
    records = certified_records()
    print(f"{'n':>2} {'construction':>12} {'certify s':>10} {'min sigma(H)':>13} "
          f"{'recorded':>10} {'equilibrated':>13} {'50 digits':>10} {'checks':>7}")
    for construction in ("product", "exponential"):
        for n, entry in sorted(stored_coefficients(construction).items()):
            f = tv.chain_transverse_function(n, construction=construction)
            record = records[construction].get(n)
            t0 = time.perf_counter()
            cert = tv.certify(tv.ChainSystem(n), f)
            seconds = time.perf_counter() - t0
            checks = {
                "a record": record is not None,
                "the recorded digest": record is not None
                and coefficient_digest(f) == record["sha256"],
                "holds": cert.holds,
                "50 digits": close(cert.verified_min_singular_value,
                                   cert.scaled_min_singular_value, AGREEMENT),
                "chain_mu.json's sigma_min": close(cert.min_singular_value,
                                                   entry["min_singular_value"], FIGURES),
                "the recorded sigma_min": record is not None
                and close(cert.min_singular_value, record["min_singular_value"], FIGURES)
                and close(cert.scaled_min_singular_value, record["scaled_min_singular_value"],
                          FIGURES),
                "unit size": close(f.size, 1.0, 1e-6),
            }
            failed = [name for name, ok in checks.items() if not ok]
            failures += [f"n = {n} {construction}: not {name}" for name in failed]
            recorded = f"{record['min_singular_value']:10.3e}" if record else f"{'-':>10}"
            print(f"{n:2d} {construction:>12} {seconds:10.2f} {cert.min_singular_value:13.3e} "
                  f"{recorded} {cert.scaled_min_singular_value:13.3e} "
                  f"{cert.verified_min_singular_value:10.3e} "
                  f"{'ok' if not failed else 'FAIL':>7}", flush=True)
    return failures


def compare_gains() -> list[str]:
    """tests/test_functions.py's comparison of the two constructions, certified afresh."""
    failures = []
    print(f"\n{'n':>2} {'sigma_min exp':>14} {'product':>10} {'sup |E H+| exp':>15} "
          f"{'product':>10} {'stored':>10} {'checks':>7}")
    for n, points in GAIN_POINTS.items():
        system = tv.ChainSystem(n)
        exp_f = tv.chain_transverse_function(n)
        prod_f = tv.chain_transverse_function(n, construction="product")
        cert_e, cert_p = tv.certify(system, exp_f), tv.certify(system, prod_f)

        def gain(f, alpha, system=system):
            pinv = np.linalg.pinv(tv.transversality_matrix(system, f, alpha))
            return np.linalg.svd(pinv[..., :2, :], compute_uv=False)[..., 0]

        def sup_gain(f, n=n, points=points, gain=gain):  # the grid misses peaks at n = 7
            return -torus_minimum(lambda a: -gain(f, a), n - 2, points_per_axis=points,
                                  refine=6).value

        exp_gain, prod_gain = sup_gain(exp_f), sup_gain(prod_f)
        effort = stored_coefficients("exponential")[n]["effort"]
        checks = {
            "exponential is the default": exp_f.construction == "exponential",
            "exponential holds": cert_e.holds,
            "sigma_min > 2 x product's": cert_e.min_singular_value
            > 2 * cert_p.min_singular_value,
            "gain < product's / 2": exp_gain < prod_gain / 2,
            "stored effort >= grid max": effort
            >= gain(exp_f, torus_grid(n - 2, points)).max() * (1 - 1e-9),
            "stored effort = sup gain to 20 %": close(effort, exp_gain, 0.2),
        }
        failed = [name for name, ok in checks.items() if not ok]
        failures += [f"n = {n} gains: not {name}" for name in failed]
        print(f"{n:2d} {cert_e.min_singular_value:14.3e} {cert_p.min_singular_value:10.3e} "
              f"{exp_gain:15.4g} {prod_gain:10.4g} {effort:10.4g} "
              f"{'ok' if not failed else 'FAIL':>7}", flush=True)
    return failures


def main() -> int:
    print(f"transverse {tv.__version__}, numpy {np.__version__}")
    t0 = time.perf_counter()
    failures = certify_shipped() + compare_gains()
    print(f"\n{time.perf_counter() - t0:.1f} s")
    for failure in failures:
        print(f"FAILED: {failure}")
    return 1 if failures else 0


if __name__ == "__main__":
    raise SystemExit(main())
