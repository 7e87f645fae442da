"""Controls within a vehicle's limits by design: the feedback's share is scaled, never clipped.

Every transverse law solves M u_bar = K z - c for u_bar = (w, alpha_dot), so it splits into
u_ff = -M^-1 c, which carries the reference's motion and the tube's, and u_fb = M^-1 K z
(docs/mathematics.md sections 10 and 19). Then u_bar = u_ff + s u_fb gives exactly
z' = s K z for any s >= 0: :func:`largest_step` finds the largest s <= 1 that keeps every
limit, with the limits written as rows lo <= C u_bar <= hi (:class:`Rows`) that hold at 0.

Where u_ff alone breaks a limit (a far start on a fast reference) no s can help: the whole
law is shrunk towards 0, u_bar = sigma (u_ff + u_fb), which for a still reference is a pure
slowing of time and otherwise lets the reference gain on the vehicle until u_ff fits again.
The acceleration limits of a sampled loop bind the change from the previous command:
:func:`toward` moves from a command known to keep them towards the designed one as far as
they allow. All functions broadcast over leading batch axes.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = [
    "MAX_SCALE",
    "Rows",
    "bounded_controls",
    "largest_step",
    "largest_step_floats",
    "sample_controls",
    "sample_controls_floats",
    "scale_interval",
    "scale_interval_floats",
    "sparse",
    "toward",
]


@dataclass(frozen=True)
class Rows:
    """Linear limits lo <= C u <= hi on a vector u of length k.

    ``C`` (..., r, k), ``lo`` and ``hi`` (..., r); ``names`` (r,) say which limit each row
    is, for messages and counts.
    """

    C: np.ndarray
    lo: np.ndarray
    hi: np.ndarray
    names: tuple[str, ...]

    def __add__(self, other: Rows) -> Rows:
        batch = np.broadcast_shapes(self.C.shape[:-2], other.C.shape[:-2],
                                    self.lo.shape[:-1], other.lo.shape[:-1])
        k = self.C.shape[-1]

        def spread(R):
            r = R.C.shape[-2]
            return (np.broadcast_to(R.C, (*batch, r, k)), np.broadcast_to(R.lo, (*batch, r)),
                    np.broadcast_to(R.hi, (*batch, r)))

        (C1, lo1, hi1), (C2, lo2, hi2) = spread(self), spread(other)
        return Rows(np.concatenate([C1, C2], axis=-2), np.concatenate([lo1, lo2], axis=-1),
                    np.concatenate([hi1, hi2], axis=-1), (*self.names, *other.names))

    def load(self, u: np.ndarray) -> np.ndarray:
        """How far u is outside each row, relative to the row's bound: (..., r), <= 0 inside."""
        Cu = np.einsum("...rk,...k->...r", self.C, u)
        over = np.where(Cu > self.hi, Cu - self.hi, np.where(Cu < self.lo, self.lo - Cu, 0.0))
        scale = np.maximum(np.maximum(np.abs(self.lo), np.abs(self.hi)), 1e-300)
        return over / scale

    def holds(self, u: np.ndarray, rtol: float = 1e-9) -> np.ndarray:
        """Whether u keeps every row (to a relative ``rtol``), (...)."""
        return np.all(self.load(u) <= rtol, axis=-1)


def largest_step(base: np.ndarray, direction: np.ndarray, rows: Rows) -> np.ndarray:
    """The largest t in [0, 1] with lo <= C (base + t direction) <= hi, shape (...).

    ``base`` must keep the rows; where it does not, the result is -1 (no t can help the
    rows it breaks unless ``direction`` brings it back, which this does not look for).
    """
    cb = np.einsum("...rk,...k->...r", rows.C, base)
    cd = np.einsum("...rk,...k->...r", rows.C, direction)
    with np.errstate(divide="ignore", invalid="ignore"):
        up = np.where(cd > 0, (rows.hi - cb) / cd, np.where(cd < 0, (rows.lo - cb) / cd,
                                                              np.inf))
    t = np.clip(np.min(up, axis=-1, initial=np.inf), 0.0, 1.0)
    # a base on a row's bound (where the accelerations' safe command lies) is inside
    tol = 1e-12 * (np.abs(rows.lo) + np.abs(rows.hi)) + 1e-300
    inside = np.all((cb <= rows.hi + tol) & (cb >= rows.lo - tol), axis=-1)
    return np.where(inside, t, -1.0)


def scale_interval(base: np.ndarray, direction: np.ndarray, rows: Rows
                   ) -> tuple[np.ndarray, np.ndarray]:
    """The interval [lo, hi] of t with lo <= C (base + t direction) <= hi (lo > hi where
    there is none), each of shape (...)."""
    cb = np.einsum("...rk,...k->...r", rows.C, base)
    cd = np.einsum("...rk,...k->...r", rows.C, direction)
    tol = 1e-12 * (np.abs(rows.lo) + np.abs(rows.hi)) + 1e-300
    with np.errstate(divide="ignore", invalid="ignore"):
        a, b = (rows.lo - cb) / cd, (rows.hi - cb) / cd
    flat = cd == 0
    inside = (cb >= rows.lo - tol) & (cb <= rows.hi + tol)
    low = np.where(flat, np.where(inside, -np.inf, np.inf), np.minimum(a, b))
    high = np.where(flat, np.where(inside, np.inf, -np.inf), np.maximum(a, b))
    return np.max(low, axis=-1, initial=-np.inf), np.min(high, axis=-1, initial=np.inf)


def toward(safe: np.ndarray, design: np.ndarray, rows: Rows) -> np.ndarray:
    """``safe`` moved towards ``design`` as far as the rows allow (``safe`` keeps them)."""
    t = np.maximum(largest_step(safe, design - safe, rows), 0.0)
    return safe + t[..., None] * (design - safe)


#: the prefix of the names of rows that bound an angle of the configuration
ANGLE_ROW = "angle "


def _stop_at_angles(u: np.ndarray, rows: Rows) -> np.ndarray:
    """u with each control that a single-term angle row bounds clipped into that row."""
    for r, name in enumerate(rows.names):
        if not name.startswith(ANGLE_ROW):
            continue
        C = rows.C[..., r, :]
        nonzero = np.flatnonzero(np.any(C != 0, axis=tuple(range(C.ndim - 1))))
        if len(nonzero) != 1:
            continue
        j = int(nonzero[0])
        c = C[..., j]
        with np.errstate(divide="ignore", invalid="ignore"):
            a, b = rows.lo[..., r] / c, rows.hi[..., r] / c
        low, high = np.where(c != 0, np.minimum(a, b), -np.inf), \
            np.where(c != 0, np.maximum(a, b), np.inf)
        u = u.copy()
        u[..., j] = np.clip(u[..., j], low, high)
    return u


def bounded_controls(ff: np.ndarray, fb: np.ndarray, rows: Rows
                     ) -> tuple[np.ndarray, np.ndarray]:
    """u_bar = u_ff + s u_fb with the largest s in [0, 1] that keeps the rows, or, where
    u_ff alone breaks them, sigma (u_ff + u_fb) with the largest such sigma in [0, 1].

    ``rows`` must hold at u = 0. Returns (u_bar, s) with s the feedback's scale, and
    -sigma where the whole law was shrunk (s <= 0 then says z' = s K z does not hold).
    Before the shrink, a control that a bounded angle's row alone limits (a steering
    rate at its angle's bound) is stopped at the row: shrinking the whole law because it
    steers into the bound would stop the vehicle there for good.
    """
    s = largest_step(ff, fb, rows)
    full = _stop_at_angles(ff + fb, rows)
    sigma = largest_step(np.zeros_like(full), full, rows)
    kept = s >= 0
    u = np.where(kept[..., None], ff + np.maximum(s, 0.0)[..., None] * fb,
                 sigma[..., None] * full)
    return u, np.where(kept, s, -sigma)


def acceleration_rows(Ca: np.ndarray, ba: np.ndarray, prev: np.ndarray, period: float,
                      extra: int = 0) -> tuple[Rows, np.ndarray]:
    """The accelerations' rows |Ca (w - prev)| <= ba period on u = (w, ``extra`` more
    entries), and a command that keeps them and every other limit holding at 0: ``prev``
    slowed as much as the accelerations allow in one period, with 0 for a control that has
    no rate limit (it can stop at once) and for the extra entries."""
    change = prev @ Ca.T
    step = ba * period
    C = np.concatenate([Ca, np.zeros((len(ba), extra))], axis=-1)
    with np.errstate(divide="ignore"):
        slow = np.minimum(1.0, np.min(step / np.abs(change), axis=-1, initial=np.inf))
    limited = np.any(Ca != 0, axis=0)
    start = np.concatenate([np.where(limited, (1.0 - slow)[..., None] * prev, 0.0),
                            np.zeros((*prev.shape[:-1], extra))], axis=-1)
    return Rows(C, change - step, change + step, ()), start


#: largest feedback scale a sampled step may use to keep the accelerations' limits (more
#: feedback than the gain asks, for a sample, rather than a command the limits forbid)
MAX_SCALE = 2.0


def sample_controls(ff: np.ndarray, fb: np.ndarray, rows: Rows, accel: Rows | None = None,
                    start: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """One sample's command within every limit, per robot (docs/mathematics.md section 19).

    Without ``accel``: :func:`bounded_controls`. With the accelerations' rows ``accel``
    (measured from the held command) and ``start`` (the held command slowed as much as
    they allow: inside every row): the scale s is the one closest to 1 (at most
    MAX_SCALE) in the interval the rows allow, so z' = s K z holds across samples; where
    there is none (the reference's motion alone asks for a faster change), u moves from
    ``start`` towards :func:`bounded_controls`' design as far as the rows allow, and s is
    reported as NaN. Returns (u, s).
    """
    if accel is None:
        return bounded_controls(ff, fb, rows)
    both = rows + accel
    lo, hi = scale_interval(ff, fb, both)
    ok = (lo <= hi) & (hi >= 0) & (lo <= MAX_SCALE)
    s = np.clip(1.0, np.maximum(lo, 0.0), np.minimum(hi, MAX_SCALE))
    if np.all(ok):
        return ff + s[..., None] * fb, s
    design, _ = bounded_controls(ff, fb, rows)
    u = np.where(ok[..., None], ff + s[..., None] * fb, toward(start, design, both))
    return u, np.where(ok, s, np.nan)


# --- one robot on Python floats: the functions above on lists (tests/test_bounded.py checks
# them against the array versions); rows are (terms, lo, hi, angle) with the row's nonzero
# coefficients as terms ((j, c_j), ...), a limit's row has one or two, and angle whether it
# bounds an angle of the configuration -----------------------------------------------------

def sparse(coefficients) -> tuple:
    """A row's nonzero coefficients as ((j, c_j), ...)."""
    return tuple((j, float(c)) for j, c in enumerate(coefficients) if c != 0)


def sparse_dot(terms, u) -> float:
    """sum of c_j u_j over a sparse row's terms."""
    total = 0.0
    for j, c in terms:
        total += c * u[j]
    return total


def scale_interval_floats(base, direction, rows) -> tuple[float, float]:
    """:func:`scale_interval` for one robot."""
    low, high = -math.inf, math.inf
    for c, lo, hi, _ in rows:
        cb, cd = sparse_dot(c, base), sparse_dot(c, direction)
        tol = 1e-12 * (abs(lo) + abs(hi)) + 1e-300
        if cd == 0:
            if not lo - tol <= cb <= hi + tol:
                return math.inf, -math.inf
            continue
        a, b = (lo - cb) / cd, (hi - cb) / cd
        low, high = max(low, min(a, b)), min(high, max(a, b))
    return low, high


def largest_step_floats(base, direction, rows) -> float:
    """:func:`largest_step` for one robot."""
    t = 1.0
    for c, lo, hi, _ in rows:
        cb, cd = sparse_dot(c, base), sparse_dot(c, direction)
        tol = 1e-12 * (abs(lo) + abs(hi)) + 1e-300
        if not lo - tol <= cb <= hi + tol:
            return -1.0
        if cd > 0:
            t = min(t, (hi - cb) / cd)
        elif cd < 0:
            t = min(t, (lo - cb) / cd)
    return max(t, 0.0)


def sample_controls_floats(ff, fb, rows, accel=None, start=None) -> tuple[list, float]:
    """:func:`sample_controls` for one robot: lists of floats, rows as 4-tuples."""
    if accel is not None:
        both = rows + accel
        lo, hi = scale_interval_floats(ff, fb, both)
        if lo <= hi and hi >= 0 and lo <= MAX_SCALE:
            s = min(max(1.0, max(lo, 0.0)), min(hi, MAX_SCALE))
            return [a + s * b for a, b in zip(ff, fb, strict=True)], s
    s = largest_step_floats(ff, fb, rows)
    if s >= 0:
        design = [a + s * b for a, b in zip(ff, fb, strict=True)]
    else:
        full = [a + b for a, b in zip(ff, fb, strict=True)]
        for terms, lo, hi, angle in rows:
            if angle and len(terms) == 1:  # see bounded_controls
                (j, c), = terms
                low, high = sorted((lo / c, hi / c))
                full[j] = min(max(full[j], low), high)
        s = -largest_step_floats([0.0] * len(full), full, rows)
        design = [-s * v for v in full]
    if accel is None:
        return design, s
    step = [d - a for d, a in zip(design, start, strict=True)]
    t = largest_step_floats(start, step, rows + accel)
    return [a + max(t, 0.0) * d for a, d in zip(start, step, strict=True)], math.nan
