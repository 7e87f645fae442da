"""The offline search for the coefficients of chain functions, and their certificates.

The coefficients shipped in ``transverse/data/chain_mu.json`` (see
:func:`~transverse.functions.chain.stored_coefficients`) come from here:
:func:`search_coefficients` for the product's (``scripts/search_chain_coefficients.py``,
minutes to an hour per n) and for the exponential construction's control gain
(``scripts/exponential_coefficients.py`` writes the tuned ones). The scripts write, beside
each entry, a record of its certificate in ``transverse/data/chain_mu_certified.json``
(:func:`certificate_record`): the SHA-256 of the exact coefficients with the figures of
:func:`~transverse.functions.certify.certify` (``scripts/certify_stored_coefficients.py``
rewrites them all, after a change of ``certify``). The test suite checks that every shipped
entry still hashes to its record, so that coefficients edited without re-certification
fail it, and re-certifies the cheap dimensions; ``benchmarks/bench_certify.py``
re-certifies all of them against the records.
"""

from __future__ import annotations

import hashlib
import json
import time
from dataclasses import dataclass
from functools import cache
from importlib import resources
from pathlib import Path

import numpy as np
from scipy.optimize import brentq, minimize

from ..errors import DimensionError, ParameterError, ShapeError
from ..systems import ChainSystem
from .certify import (
    Certificate,
    certify,
    control_gain,
    matrix_scales,
    scaled_singular_value,
    smallest_singular_value,
    transversality_matrix,
)
from .chain import (
    CONSTRUCTIONS,
    ChainTransverseFunction,
    _check_n,
    _coefficient_array,
    chain_weights,
    stored_coefficients,
)
from .torus import default_points_per_axis, torus_grid, torus_minimum

__all__ = [
    "CoefficientSearch",
    "certificate_record",
    "certified_records",
    "coefficient_digest",
    "search_coefficients",
    "write_certificate_records",
]

CERTIFIED_FILE = "data/chain_mu_certified.json"
RECORDS_ABOUT = ("certificate of each entry of chain_mu.json, keyed by construction and n: "
                 "sha256 of its exact coefficients (transverse.functions.search."
                 "coefficient_digest) and the figures of certify(ChainSystem(n), f) with its "
                 "defaults; written by the scripts that write the coefficients, checked by "
                 "tests/test_functions.py, re-certified by benchmarks/bench_certify.py")


def _unit_scale(coefficients: np.ndarray, grid: np.ndarray, construction: str) -> float:
    """The dilation lambda giving max over ``grid`` of |f| = 1, from one grid evaluation.

    Dilating f by lambda is mu_l -> lambda mu_l (and nu_l -> lambda^(l-2) nu_l);
    ``coefficients`` holds every coefficient of the construction.
    """
    n = coefficients.size // (2 if construction == "exponential" else 1) + 2
    values, _ = CONSTRUCTIONS[construction](grid, tuple(coefficients))
    r = chain_weights(n)
    sq = values**2

    def excess(log_lam):
        return np.log(np.max(sq @ np.exp(2 * r * log_lam))) / 2

    return float(np.exp(brentq(excess, -30.0, 30.0)))


@dataclass(frozen=True)
class CoefficientSearch:
    """Result of :func:`search_coefficients`.

    Attributes
    ----------
    n : int
        Chain dimension.
    mu : tuple of float
        Coefficients mu_3..mu_n, scaled so that max |f| = 1 over the torus.
    construction : str
        ``"product"``, ``"paper"`` or ``"exponential"``.
    min_singular_value : float
        Smallest singular value of H over the torus (from :func:`certify`).
    holds : bool
        Whether :func:`certify` certifies the result.
    size : float
        max |f| over the torus after refinement (1 up to the grid's resolution).
    seconds : float
        Wall time of the search.
    evaluations : int
        Objective evaluations of the optimiser.
    nu : tuple of float or None
        ``"exponential"``: the cos amplitudes nu_3..nu_n (unit size).
    control_gain : float or None
        ``"exponential"``: the searched score, :func:`control_gain` of the result.
    """

    n: int
    mu: tuple[float, ...]
    construction: str
    min_singular_value: float
    holds: bool
    size: float
    seconds: float
    evaluations: int
    nu: tuple[float, ...] | None = None
    control_gain: float | None = None


def search_coefficients(
    n: int, *, construction: str = "product", score: str | None = None,
    grid_budget: int = 4_000, refine: int = 8, scan: int = 21, start=None,
    maxiter: int | None = None,
) -> CoefficientSearch:
    """Search coefficients: for the product and the paper's recursion mu_3..mu_n
    maximising the worst-case smallest singular value of H; for the exponential
    construction (mu, nu) minimising :func:`control_gain`.

    The score of a candidate is sigma_min(H) over the torus (coarse grid, then batched local
    refinement) for the function scaled to unit size; the scale is fixed by that
    normalisation, so the search runs over the n-3 ratios log(mu_l / mu_{l-1}). Most of that
    space is not transverse (the score is 0 there), so the search follows the recursion of
    Prop. 2: for l = 4..n it scans the new ratio with the earlier ones kept, then polishes
    all ratios with Nelder-Mead on log(score). The result is certified on a fine grid.

    Parameters
    ----------
    n : int
        Chain dimension, 3 <= n.
    construction : {"product", "paper", "exponential"}
        See :class:`ChainTransverseFunction`. ``"exponential"`` is searched differently:
        Nelder-Mead over log(mu, nu) from ``start``, minimising the :func:`control_gain`
        of the unit-size function (score ``"gain"``, its only score).
    score : {"raw", "equilibrated", "gain"}, optional
        ``"raw"`` (default for product and paper): sigma_min of H itself (the criterion
        above). ``"equilibrated"``: sigma_min of H with fixed row and column scales (what
        :func:`certify` decides ``holds`` on), for dimensions where the raw value is too
        small to certify (n = 8). ``"gain"``: see ``construction``.
    grid_budget : int
        Grid points of each score evaluation.
    refine : int
        Local refinements of each score evaluation (see :func:`torus_minimum`).
    scan : int
        Values of each new ratio tried, over log ratios in [0, 5].
    start : (mu, nu), optional
        ``"exponential"``: the starting amplitudes (default the stored product mu, with
        nu_l = mu_l^(l-2)).
    maxiter : int, optional
        ``"exponential"``: Nelder-Mead iterations (default 400 per parameter).
    """
    n = _check_n(n)
    if construction == "exponential":
        if score not in (None, "gain"):
            raise ParameterError(f"the exponential construction is searched for the "
                                 f"control gain (score='gain'), not {score!r}")
        return _search_exponential(n, start, grid_budget, refine, maxiter)
    score = score or "raw"
    if score not in ("raw", "equilibrated"):
        raise ParameterError(f"score must be 'raw' or 'equilibrated', got {score!r}")
    t0 = time.perf_counter()
    evaluations = 0
    system_by_n = {}

    def normalised(log_ratios: np.ndarray) -> np.ndarray:
        mu = np.exp(np.concatenate([[0.0], np.cumsum(log_ratios)]))
        k = mu.size
        grid = torus_grid(k, default_points_per_axis(k, 4 * grid_budget))
        return mu * _unit_scale(mu, grid, construction)

    def log_score(log_ratios: np.ndarray) -> float:
        nonlocal evaluations
        evaluations += 1
        f = ChainTransverseFunction(normalised(log_ratios), 1.0, construction)
        system = system_by_n.setdefault(f.n, ChainSystem(f.n))
        scales = matrix_scales(transversality_matrix(system, f, torus_grid(f.n_angles, 6)))

        def sigma_min(alpha):
            H = transversality_matrix(system, f, alpha)
            if score == "equilibrated":
                return scaled_singular_value(H, scales)
            return smallest_singular_value(H, scales)

        # Refinement matters: on a coarse grid alone the optimiser learns to hide the
        # near-singular points between grid nodes.
        points = max(4, int(grid_budget ** (1 / f.n_angles)))
        value = torus_minimum(sigma_min, f.n_angles, points_per_axis=points,
                              refine=refine).value
        return float(np.log(max(value, 1e-300)))

    ratios = np.zeros(0)
    for _ in range(4, n + 1):
        trials = [np.append(ratios, r) for r in np.linspace(0.0, 5.0, scan)]
        ratios = max(trials, key=log_score)
        ratios = minimize(lambda r: -log_score(r), ratios, method="Nelder-Mead",
                          options={"xatol": 1e-3, "fatol": 1e-4, "maxiter": 200 * ratios.size}).x
    mu = normalised(ratios)
    # The coarse grid can miss the peak of |f|: fix the scale on the refined size, so that
    # eps <= 1 really bounds |f_eps| by eps.
    log_lam = brentq(lambda s: np.log(ChainTransverseFunction(mu * np.exp(s), 1.0,
                                                              construction).size),
                     -0.5, 0.5, xtol=1e-10)
    mu = mu * np.exp(log_lam)
    cert = certify(ChainSystem(n), ChainTransverseFunction(mu, 1.0, construction))
    return CoefficientSearch(n, tuple(float(m) for m in mu), construction,
                             cert.min_singular_value, cert.holds,
                             ChainTransverseFunction(mu, 1.0, construction).size,
                             time.perf_counter() - t0,
                             evaluations)


def _search_exponential(n, start, grid_budget, refine, maxiter) -> CoefficientSearch:
    """:func:`search_coefficients` for ``"exponential"``: Nelder-Mead on log(mu, nu).

    The overall scale is one redundant direction (``unit`` removes it); it costs the
    simplex one dimension, which is simpler than a chart of the ratios. Signs of the start
    are dropped: flipping mu_l or nu_l is a_l -> -a_l or pi - a_l, a reparametrisation of
    the torus, which does not change the gain.
    """
    t0 = time.perf_counter()
    if start is None:
        product = stored_coefficients("product")
        if n not in product:
            raise DimensionError(f"no stored product coefficients to start from at n = {n}; "
                                 "pass start=(mu, nu)")
        mu0 = np.asarray(product[n]["mu"])
        start = (mu0, mu0 ** np.arange(1, n - 1))
    mu0, nu0 = (_coefficient_array(v, name) for v, name in zip(start, ("mu", "nu"),
                                                                  strict=True))
    if mu0.size != n - 2 or nu0.size != n - 2:
        raise ShapeError(f"start must be (mu, nu) with n-2 = {n - 2} entries each")
    if not (np.all(mu0 != 0) and np.all(nu0 != 0)):
        raise ParameterError("start amplitudes must be non-zero (a zero one is not "
                             "transverse)")
    system = ChainSystem(n)
    k = n - 2
    grid = torus_grid(k, default_points_per_axis(k, 4 * grid_budget))
    points = max(4, int(grid_budget ** (1 / k)))
    powers = np.arange(1, n - 1)
    evaluations = 0

    def unit(log_coefficients):
        coefficients = np.exp(log_coefficients)
        lam = _unit_scale(coefficients, grid, "exponential")
        return ChainTransverseFunction(coefficients[:k] * lam, 1.0, "exponential",
                                       nu=coefficients[k:] * lam**powers)

    def log_gain(log_coefficients):
        nonlocal evaluations
        evaluations += 1
        with np.errstate(all="ignore"):
            try:
                value = control_gain(system, unit(log_coefficients), points_per_axis=points,
                                     refine=refine)
            except (np.linalg.LinAlgError, ValueError):
                return 1e3
        return float(np.log(value)) if np.isfinite(value) else 1e3

    x0 = np.log(np.concatenate([np.abs(mu0), np.abs(nu0)]))
    result = minimize(log_gain, x0, method="Nelder-Mead",
                      options={"maxiter": maxiter or 400 * x0.size, "xatol": 1e-4,
                               "fatol": 1e-6, "adaptive": True})
    f = unit(result.x)
    # The grid can miss the peak of |f|: fix the scale on the refined size.
    log_lam = brentq(lambda s: np.log(f.with_scale(np.exp(s)).size), -0.5, 0.5, xtol=1e-10)
    f = f.with_scale(np.exp(log_lam))
    cert = certify(system, f)
    return CoefficientSearch(n, f.mu, "exponential", cert.min_singular_value, cert.holds,
                             f.size, time.perf_counter() - t0, evaluations, nu=f.nu,
                             control_gain=control_gain(system, f))


def coefficient_digest(f: ChainTransverseFunction) -> str:
    """SHA-256 of f's construction and coefficients (mu, then nu), exactly.

    Each coefficient is serialised as its ``float.hex`` form, which is its exact binary
    value, in a compact JSON list: any change of a coefficient, even in its last bit,
    changes the digest. The dilations eps and eta are not part of it: records are of the
    unit-size function, eps = eta = 1.
    """
    text = json.dumps([f.construction, [c.hex() for c in f.coefficients]],
                      separators=(",", ":"))
    return hashlib.sha256(text.encode("ascii")).hexdigest()


def certificate_record(f: ChainTransverseFunction, cert: Certificate | None = None) -> dict:
    """The record of f's certificate written beside a stored entry.

    Parameters
    ----------
    f : ChainTransverseFunction
        The stored function, undilated (eps = eta = 1).
    cert : Certificate, optional
        f's certificate for the chain system, with :func:`certify`'s defaults; certified
        here when not given.

    Returns
    -------
    dict
        ``sha256`` (:func:`coefficient_digest`), ``holds``, ``min_singular_value``,
        ``scaled_min_singular_value``, ``verified_min_singular_value`` and ``size``.
    """
    if f.eps != 1 or f.eta != 1:
        raise ParameterError(f"records are of the undilated function, got eps = {f.eps:g}, "
                             f"eta = {f.eta:g}")
    if cert is None:
        cert = certify(ChainSystem(f.n), f)
    return {"sha256": coefficient_digest(f), "holds": cert.holds,
            "min_singular_value": cert.min_singular_value,
            "scaled_min_singular_value": cert.scaled_min_singular_value,
            "verified_min_singular_value": cert.verified_min_singular_value,
            "size": f.size}


def write_certificate_records(path, construction: str, records: dict[int, dict | None]) -> None:
    """Set the records of ``construction`` in the file at ``path`` (None removes one).

    For the scripts that write ``chain_mu.json``: ``path`` is the source tree's
    ``src/transverse/data/chain_mu_certified.json``, created if missing; the other records
    are kept.
    """
    path = Path(path)
    tables = json.loads(path.read_text())["records"] if path.exists() else {}
    table = tables.setdefault(construction, {})
    for n, record in records.items():
        if record is None:
            table.pop(str(n), None)
        else:
            table[str(n)] = record
    tables[construction] = dict(sorted(table.items(), key=lambda kv: int(kv[0])))
    text = json.dumps({"about": RECORDS_ABOUT, "records": tables}, indent=2)
    path.write_text(text + "\n")


@cache
def _records() -> dict[str, dict[int, dict]]:
    text = resources.files("transverse").joinpath(CERTIFIED_FILE).read_text()
    return {construction: {int(n): record for n, record in table.items()}
            for construction, table in json.loads(text)["records"].items()}


def certified_records() -> dict[str, dict[int, dict]]:
    """The shipped certificate records, ``{construction: {n: record}}`` (see
    :func:`certificate_record`)."""
    return {construction: dict(table) for construction, table in _records().items()}
