"""Write the ``"exponential"`` entries of src/transverse/data/chain_mu.json (n = 5..8).

Usage: python scripts/exponential_coefficients.py [N ...]   (default: 5 6 7 8)

The construction is the product of exact group exponentials
E_l = exp(mu_l sin(a_l) X_1 + nu_l cos(a_l) e_{l-1}) (``ChainTransverseFunction``,
``construction="exponential"``). The starting amplitudes are:

- n = 5, 6: free (mu, nu) tuned by Nelder-Mead to minimise the control gain
  sup |E H^+| (n = 5) or to maximise sigma_min (n = 6) over a torus grid
  (``research/issue4-conditioning/struct2.py``; a search run takes tens of minutes;
  ``transverse.search_coefficients(n, construction="exponential")`` runs the same kind of
  search for the gain from the package);
- n = 7, 8: the stored product coefficients, nu_l = mu_l^(l-2) (a free search at n = 7
  found only non-transverse candidates).

Each is rescaled to unit size (max |f| = 1), certified (not written unless it holds, and
then with the record of its certificate in chain_mu_certified.json, see
``transverse.functions.search.certificate_record``), and its control gain measured on a grid
with refinement.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
from scipy.optimize import brentq

import transverse as tv
from transverse.functions.chain import ChainTransverseFunction, stored_coefficients
from transverse.functions.search import certificate_record, write_certificate_records

DATA = Path(__file__).resolve().parents[1] / "src" / "transverse" / "data" / "chain_mu.json"
TUNED = {
    5: ((0.112566, 0.283362, 0.58049), (0.341446, 0.20807, 0.22219), "control gain"),
    6: ((0.04952, 0.11763, 0.214232, 0.423385), (0.348896, 0.24466, 0.109345, 0.18627),
        "sigma_min"),
}
POINTS = {5: 30, 6: 14, 7: 8, 8: 6}


def unit_size(mu, nu) -> ChainTransverseFunction:
    """Dilate (mu, nu) to max |f| = 1 (``with_scale``: mu_l * lam, nu_l * lam^(l-2))."""
    f = ChainTransverseFunction(mu, 1.0, "exponential", nu=nu)
    log_lam = brentq(lambda s: np.log(f.with_scale(np.exp(s)).size), -3.0, 3.0, xtol=1e-12)
    return f.with_scale(np.exp(log_lam))


def main(argv: list[str]) -> int:
    dims = [int(a) for a in argv] or [5, 6, 7, 8]
    table = json.loads(DATA.read_text())
    section = table.setdefault("exponential", {})
    records = {}
    for n in dims:
        if n in TUNED:
            mu, nu, origin = TUNED[n]
            origin = f"free amplitudes tuned for {origin}"
        else:
            mu = np.asarray(stored_coefficients("product")[n]["mu"])
            nu, origin = mu ** np.arange(1, n - 1), "stored product mu, nu_l = mu_l^(l-2)"
        f = unit_size(mu, nu)
        system = tv.ChainSystem(n)
        cert = tv.certify(system, f)
        gain = tv.control_gain(system, f, points_per_axis=POINTS[n])
        product = tv.chain_transverse_function(n, construction="product")
        product_gain = tv.control_gain(system, product, points_per_axis=POINTS[n])
        print(f"n={n}: {origin}; sigma_min {cert.min_singular_value:.3e} (equilibrated "
              f"{cert.scaled_min_singular_value:.3e}), control gain {gain:.4g} against "
              f"{product_gain:.4g} for the product, holds {cert.holds}", flush=True)
        if cert.holds:
            section[str(n)] = {"mu": list(f.mu), "nu": list(f.nu), "construction": "exponential",
                               "score": origin, "min_singular_value": cert.min_singular_value,
                               "size": f.size, "effort": gain, "product_effort": product_gain}
            records[n] = certificate_record(f, cert)
    table["exponential"] = dict(sorted(section.items(), key=lambda kv: int(kv[0])))
    DATA.write_text(json.dumps(table, indent=2) + "\n")
    write_certificate_records(DATA.with_name("chain_mu_certified.json"), "exponential", records)
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
