"""Regenerate src/transverse/data/chain_mu.json: searched Prop. 2 coefficients for n = 3..8.

Usage: python scripts/search_chain_coefficients.py [N ...]   (default: 3 4 5 6 7 8)

Entries for dimensions not searched in this run are kept. Each result is certified before it
is written, with the record of its certificate (chain_mu_certified.json, see
``transverse.functions.search.certificate_record``); a search whose best candidate is not
certified is reported and not written.
For n >= 8 the score is the equilibrated sigma_min (what certify decides on), which is how
the shipped n = 8 entry was found (raw sigma_min ~3e-17 there); n = 8 took 53 minutes on a
core shared with other jobs.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import transverse as tv
from transverse.functions.chain import ChainTransverseFunction
from transverse.functions.search import certificate_record, write_certificate_records

DATA = Path(__file__).resolve().parents[1] / "src" / "transverse" / "data" / "chain_mu.json"
CRITERION = ("maximise min over the torus of sigma_min(H), for f scaled to max |f| = 1 "
             "(grid + compass refinement), untruncated group product of Prop. 2's factors; "
             "see transverse.functions.search.search_coefficients")


def main(argv: list[str]) -> int:
    dims = [int(a) for a in argv] or list(range(3, 9))
    table = json.loads(DATA.read_text()) if DATA.exists() else {"coefficients": {}}
    table["criterion"] = CRITERION
    records = {}
    for n in dims:
        score = "equilibrated" if n >= 8 else "raw"
        result = tv.search_coefficients(n, score=score)
        status = "certified" if result.holds else "NOT certified, not written"
        print(f"n={n}: mu={result.mu} sigma_min={result.min_singular_value:.3e} "
              f"size={result.size:.9f} ({result.seconds:.1f} s, {status})", flush=True)
        if result.holds:
            table["coefficients"][str(n)] = {
                "mu": list(result.mu),
                "construction": result.construction,
                "score": score,
                "min_singular_value": result.min_singular_value,
                "size": result.size,
            }
            records[n] = certificate_record(ChainTransverseFunction(result.mu, 1.0,
                                                                    result.construction))
    table["coefficients"] = dict(sorted(table["coefficients"].items(), key=lambda kv: int(kv[0])))
    DATA.write_text(json.dumps(table, indent=2) + "\n")
    write_certificate_records(DATA.with_name("chain_mu_certified.json"), "product", records)
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
