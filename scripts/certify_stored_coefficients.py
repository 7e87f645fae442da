"""Write the certificate records of the stored coefficients (src/transverse/data/).

Usage: python scripts/certify_stored_coefficients.py [N ...]   (default: every stored n)

Certifies each stored entry of chain_mu.json, both constructions, and writes its record
(``transverse.functions.search.certificate_record``: the SHA-256 of its exact coefficients
with the certificate's figures) to chain_mu_certified.json. The scripts that write
coefficients write their records as they do; this one is for a change of ``certify``
itself, after which every record is stale. An entry that does not certify loses its
record, so that the test suite fails on it until its coefficients are replaced.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import transverse as tv
from transverse.functions.chain import stored_coefficients
from transverse.functions.search import certificate_record, write_certificate_records

DATA = Path(__file__).resolve().parents[1] / "src" / "transverse" / "data"


def main(argv: list[str]) -> int:
    dims = {int(a) for a in argv}
    failed = []
    for construction in ("product", "exponential"):
        records = {}
        for n in sorted(stored_coefficients(construction)):
            if dims and n not in dims:
                continue
            t0 = time.perf_counter()
            record = certificate_record(tv.chain_transverse_function(n,
                                                                     construction=construction))
            status = "certified" if record["holds"] else "NOT certified, record removed"
            print(f"n={n} {construction}: sigma_min {record['min_singular_value']:.4e}, "
                  f"equilibrated {record['scaled_min_singular_value']:.4e} "
                  f"({time.perf_counter() - t0:.1f} s, {status})", flush=True)
            records[n] = record if record["holds"] else None
            if not record["holds"]:
                failed.append((n, construction))
        write_certificate_records(DATA / "chain_mu_certified.json", construction, records)
    return 1 if failed else 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
