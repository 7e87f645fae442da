"""Lie brackets of vector fields and the Lie Algebra Rank Condition (LARC).

Theorem 1 of the seed assumes that the control fields g_1..g_m satisfy the LARC at the
point to stabilise: the fields and their iterated Lie brackets span R^n there. This module
computes the brackets symbolically (sympy) and the rank numerically (numpy SVD).

Sign convention
---------------
Throughout, with Df the Jacobian matrix of f in the state coordinates,

    [f, g] = Dg . f - Df . g,

which is the Lie derivative L_f g, i.e. the commutator of vector fields acting on functions
as [f, g](phi) = f(g(phi)) - g(f(phi)). For the unicycle g1 = (cos th, sin th, 0),
g2 = (0, 0, 1) it gives [g1, g2] = (sin th, -cos th, 0). Some texts (and part of the
robotics literature) use the opposite sign; the rank condition does not depend on it.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np
import sympy as sp

from ._symbolic import as_sympy_vector, lambdify_vector
from .errors import DimensionError, NonFiniteError, ParameterError, ShapeError, TransverseError
from .systems import ControlAffineSystem

__all__ = ["LarcResult", "larc", "lie_bracket"]

# Generic points for the fingerprints. Fixed so that a run is reproducible; a handful is
# enough because a fingerprint match is only ever a hint, confirmed symbolically.
_FINGERPRINT_POINTS = 3
_FINGERPRINT_SEED = 0x5A3C
_FINGERPRINT_CANDIDATES = 64
# Two fingerprints are "parallel" when the cosine of their angle is this close to +-1.
_PARALLEL_TOL = 1e-8
# A fingerprint is "zero" when its norm is this small relative to the generators' scale.
_ZERO_TOL = 1e-10


@dataclass(frozen=True, eq=False)
class LarcResult:
    """Outcome of :func:`larc` at one point.

    Attributes
    ----------
    rank : int
        Numerical rank at the point of all the brackets computed.
    n : int
        State dimension.
    satisfied : bool
        ``rank == n``: the LARC holds at the point.
    spanning : list of (str, numpy.ndarray)
        Brackets chosen greedily, in the order they were found, that are linearly
        independent at the point, with their values there.
    depth : int
        Length of the longest brackets computed (1 for the fields themselves).
    singular_values : numpy.ndarray
        Singular values, in decreasing order, of the n x k matrix of all the kept brackets
        evaluated at the point.
    brackets : dict of str to sympy.Matrix
        Every kept bracket (non-zero, not a constant multiple of another), by name.
    message : str
        Why the computation stopped, in one sentence.
    """

    rank: int
    n: int
    satisfied: bool
    spanning: list[tuple[str, np.ndarray]]
    depth: int
    singular_values: np.ndarray
    brackets: dict[str, sp.Matrix] = field(repr=False)
    message: str

    def summary(self) -> str:
        """A short human-readable report of the result."""
        names = ", ".join(name for name, _ in self.spanning) or "(none)"
        sv = ", ".join(f"{s:.3g}" for s in self.singular_values) or "(none)"
        return "\n".join([
            self.message,
            f"  rank {self.rank} of n = {self.n}; brackets up to length {self.depth}; "
            f"{len(self.brackets)} kept",
            f"  spanning: {names}",
            f"  singular values: {sv}",
        ])

    def __str__(self) -> str:
        return self.summary()


def lie_bracket(f, g, state: Sequence[sp.Symbol]) -> sp.Matrix:
    """Lie bracket [f, g] = Dg . f - Df . g of two vector fields.

    Parameters
    ----------
    f, g : sympy Matrix or sequence of n expressions
        Vector fields written in ``state``.
    state : sequence of n sympy symbols
        The coordinates the Jacobians are taken with respect to.

    Returns
    -------
    sympy.Matrix
        The bracket as an (n, 1) column, unsimplified.

    Raises
    ------
    ShapeError
        If ``f`` or ``g`` does not have ``len(state)`` components.

    Notes
    -----
    With this convention [f, g] is the Lie derivative of g along f (the module docstring
    gives the unicycle example). ``lie_bracket(g, f, state) == -lie_bracket(f, g, state)``.
    """
    state = _as_state(state)
    f = _as_field(f, "f", len(state))
    g = _as_field(g, "g", len(state))
    return g.jacobian(state) * f - f.jacobian(state) * g


def larc(
    fields,
    state: Sequence[sp.Symbol] | None = None,
    at=None,
    *,
    max_depth: int | None = None,
    tol: float = 1e-9,
) -> LarcResult:
    """Check the Lie Algebra Rank Condition of control fields at a point.

    Parameters
    ----------
    fields : ControlAffineSystem or sequence of sympy vectors or sympy Matrix
        The control fields g_1..g_m. A :class:`ControlAffineSystem` must have been built from
        sympy fields; its ``state`` is used. A sympy Matrix of shape (n, m) is read as its
        columns. Floats in the expressions are turned into exact rationals (0.6 -> 3/5) so
        that the symbolic comparisons are exact.
    state : sequence of sympy symbols, optional
        The coordinates; required unless ``fields`` is a system.
    at : sequence of numbers or dict {symbol: number}, optional
        The point, aligned with ``state`` (a dict may be keyed by symbols or their names and
        must give every coordinate). Default: the origin.
    max_depth : int, optional
        Longest bracket to compute. Default ``n``: a chain (Goursat) system of dimension n
        needs brackets of length n - 1, so ``n`` leaves one length of margin.
    tol : float
        Relative tolerance of the rank: singular values at most ``tol`` times the largest
        one count as zero.

    Returns
    -------
    LarcResult
        Rank at the point, greedy spanning set, all kept brackets and a message.

    Raises
    ------
    TransverseError
        (Subclasses) for a system without symbolic fields, fields of the wrong length,
        free symbols that are not state coordinates, a point of the wrong length or with
        NaN/infinity, fields not defined at the point, or a bad ``max_depth``/``tol``.

    Notes
    -----
    Brackets are left-normed: depth 1 is the fields, depth k the brackets [g_i, B] for each
    field g_i and each kept bracket B of depth k - 1. A bracket is dropped when it is zero or
    a constant multiple of a kept one; both are detected from its values at a few fixed
    random points and then confirmed symbolically, so a false match can only keep a
    redundant bracket, never lose one. (A bracket that vanishes at every sample point but
    that sympy cannot prove zero is kept in ``brackets`` but not bracketed further.) The
    search stops when the rank reaches n, when a whole depth brings no new bracket (every
    left-normed bracket is then a constant multiple of a kept one: the generated Lie
    algebra is closed and the rank can never grow), or at ``max_depth``. A depth that adds
    no rank *at the point* does not stop it: at a singular point a longer bracket may still
    raise the rank.
    """
    generators, state = _generators_and_state(fields, state)
    n = len(state)
    if max_depth is None:
        max_depth = n
    if isinstance(max_depth, bool) or not isinstance(max_depth, int | np.integer) \
            or max_depth < 1:
        raise ParameterError(f"max_depth must be an integer >= 1, got {max_depth!r}")
    max_depth = int(max_depth)
    tol = _relative_tol(tol)
    point = _as_point(at, state)

    search = _BracketSearch(generators, state, point, tol)
    satisfied = search.rank == n
    depth = 1
    closed = False
    frontier = list(range(len(search.exprs)))
    while not satisfied and depth < max_depth:
        depth += 1
        next_frontier: list[int] = []
        # Generator-major order, so that depth 2 finds [g1,g2] before its negative [g2,g1].
        for i in search.active:
            for b in frontier:
                kept = search.offer(i, b)
                if kept is None:
                    continue
                next_frontier.append(kept)
                if search.rank == n:
                    satisfied = True
                    break
            if satisfied:
                break
        if not next_frontier and not satisfied:
            closed = True
            break
        frontier = next_frontier

    rank = search.rank
    if satisfied:
        message = f"LARC satisfied: rank {n} = n with brackets up to length {depth}"
    elif closed:
        message = (f"LARC not satisfied: the Lie algebra closes at bracket length {depth} "
                   f"(no new bracket), rank {rank} < n = {n} at the point")
    else:
        message = (f"LARC not established: rank {rank} < n = {n} with brackets up to "
                   f"length {depth} (max_depth); a larger max_depth may raise it")
    return LarcResult(
        rank=rank,
        n=n,
        satisfied=satisfied,
        spanning=[(search.names[k], search.values[k].copy()) for k in search.spanning],
        depth=depth,
        singular_values=search.singular_values(),
        brackets=dict(zip(search.names, search.exprs, strict=True)),
        message=message,
    )


class _BracketSearch:
    """The kept brackets with their values at the point and at the fingerprint points."""

    def __init__(self, generators: list[sp.Matrix], state: tuple[sp.Symbol, ...],
                 point: np.ndarray, tol: float) -> None:
        self.state = state
        self.point = point
        self.tol = tol
        self.n = len(state)
        self.gens = generators
        self.gen_names = [f"g{i + 1}" for i in range(len(generators))]
        self.gen_jacobians = [g.jacobian(state) for g in generators]
        self.names: list[str] = []
        self.exprs: list[sp.Matrix] = []
        self.values: list[np.ndarray] = []
        self.prints: list[np.ndarray] = []
        self.spanning: list[int] = []
        self.rank = 0
        self._jacobians: dict[int, sp.Matrix] = {}
        # Generators that survived screening; a dropped one (zero, or a constant multiple of
        # another) only produces brackets that are multiples of the others' brackets.
        self.active: list[int] = []

        gen_fns = [lambdify_vector(g, state) for g in generators]
        for name, g, fn in zip(self.gen_names, generators, gen_fns, strict=True):
            with np.errstate(all="ignore"):
                value = fn(*point)
            if not np.all(np.isfinite(value)):
                raise NonFiniteError(
                    f"{name} = {list(g)} is not finite at the point {point.tolist()}")
        self.samples = self._fingerprint_points(gen_fns)
        gen_values = [self._evaluate(g) for g in generators]
        # One scale for "numerically zero" fingerprints: the generators' size, at least 1.
        self.scale = max([1.0] + [float(np.linalg.norm(fp)) for _, fp in gen_values])
        for i, g in enumerate(generators):
            # Generators get the same screening as brackets: g2 = 3 g1 carries nothing new.
            at_point, fp = gen_values[i]
            verdict = self._screen(g, fp)
            if verdict in ("new", "null"):
                self._keep(self.gen_names[i], g, at_point, fp, self.gen_jacobians[i])
            if verdict == "new":
                self.active.append(i)

    def jacobian(self, k: int) -> sp.Matrix:
        """Jacobian of kept bracket k, computed once and reused for every generator."""
        if k not in self._jacobians:
            self._jacobians[k] = self.exprs[k].jacobian(self.state)
        return self._jacobians[k]

    def offer(self, i: int, b: int) -> int | None:
        """Form [g_i, B_b] and keep it unless it is zero or a duplicate.

        Returns its index when it is new (to be bracketed further), else None.
        """
        expr = self.jacobian(b) * self.gens[i] - self.gen_jacobians[i] * self.exprs[b]
        if expr.is_zero_matrix:
            return None
        at_point, fp = self._evaluate(expr)
        if not np.all(np.isfinite(at_point)):
            raise NonFiniteError(
                f"bracket [{self.gen_names[i]},{self.names[b]}] is not finite at the point "
                f"{self.point.tolist()}: the fields are not smooth there")
        verdict = self._screen(expr, fp)
        if verdict in ("zero", "duplicate"):
            return None
        k = self._keep(f"[{self.gen_names[i]},{self.names[b]}]", expr, at_point, fp)
        # A "null" bracket is kept for the record (soundly: it is not proved zero) but gets
        # no children: they would vanish at the samples too, and growing expressions that
        # defeat simplify would make the search explode. Generically it is exactly zero.
        return k if verdict == "new" else None

    def singular_values(self) -> np.ndarray:
        if not self.values:
            return np.zeros(0)
        return np.linalg.svd(np.column_stack(self.values), compute_uv=False)

    # -- internals -------------------------------------------------------------------------

    def _fingerprint_points(self, gen_fns) -> np.ndarray:
        rng = np.random.default_rng(_FINGERPRINT_SEED)
        shape = (_FINGERPRINT_CANDIDATES, self.n)
        # The unit cube first; then shrinking neighbourhoods of the point, where the fields
        # are known to be finite, for fields defined only far from the origin (log(x - 5)).
        radius = 1.0 + float(np.max(np.abs(self.point)))
        candidates = np.vstack([rng.uniform(-1.0, 1.0, size=shape)] + [
            self.point + r * radius * rng.uniform(-1.0, 1.0, size=shape)
            for r in (0.1, 1e-3)
        ])
        # Points where a field blows up (tan, 1/x, sqrt of a negative) would poison the
        # fingerprints of every bracket built on it, so discard them up front.
        finite = np.ones(len(candidates), dtype=bool)
        for fn in gen_fns:
            with np.errstate(all="ignore"):
                vals = fn(*candidates.T)
            finite &= np.all(np.isfinite(vals), axis=-1)
        good = candidates[finite][:_FINGERPRINT_POINTS]
        if len(good) == 0:
            raise NonFiniteError(
                f"the fields are not finite anywhere near the point {self.point.tolist()}")
        return good

    def _evaluate(self, expr: sp.Matrix) -> tuple[np.ndarray, np.ndarray]:
        """Values at the point, and the fingerprint (values at the samples, flattened)."""
        pts = np.vstack([self.point, self.samples])
        with np.errstate(all="ignore"):
            vals = lambdify_vector(expr, self.state)(*pts.T)
        fp = vals[1:].ravel()
        fp = np.where(np.isfinite(fp), fp, 0.0)
        return vals[0], fp

    def _screen(self, expr: sp.Matrix, fp: np.ndarray) -> str:
        """Classify a bracket: "zero", "duplicate", "new", or "null" (vanishes at every
        sample but sympy cannot prove it zero)."""
        norm = float(np.linalg.norm(fp))
        if norm <= _ZERO_TOL * self.scale:
            return "zero" if _is_zero_vector(expr) else "null"
        unit = fp / norm
        for k, other in enumerate(self.prints):
            other_norm = float(np.linalg.norm(other))
            if other_norm == 0.0:
                continue
            cos = float(unit @ other) / other_norm
            if abs(cos) >= 1.0 - _PARALLEL_TOL:
                ratio = float(fp @ other) / other_norm**2
                if _is_constant_multiple(expr, self.exprs[k], ratio, self.state):
                    return "duplicate"
        return "new"

    def _keep(self, name: str, expr: sp.Matrix, at_point: np.ndarray, fp: np.ndarray,
              jac: sp.Matrix | None = None) -> int:
        k = len(self.exprs)
        self.names.append(name)
        self.exprs.append(expr)
        self.values.append(at_point)
        self.prints.append(fp)
        if jac is not None:
            self._jacobians[k] = jac
        sv = self.singular_values()
        threshold = self.tol * sv[0] if sv.size else 0.0
        self.rank = int(np.count_nonzero(sv > threshold))
        # Same absolute threshold as the rank, so the greedy choice agrees with it.
        trial = np.column_stack([self.values[j] for j in self.spanning] + [at_point])
        if trial.shape[1] <= self.n:
            smallest = np.linalg.svd(trial, compute_uv=False)[-1]
            if smallest > threshold:
                self.spanning.append(k)
        return k


def _is_zero_vector(expr: sp.Matrix) -> bool:
    """Symbolic proof that every component vanishes; False when sympy cannot tell."""
    return all(_is_zero(c) for c in expr)


def _is_zero(e: sp.Expr) -> bool:
    if e == 0:
        return True
    # expand settles polynomial fields at a fraction of simplify's cost.
    e = sp.expand(e)
    if e == 0:
        return True
    return sp.simplify(e) == 0


def _is_constant_multiple(b: sp.Matrix, a: sp.Matrix, ratio: float,
                          state: tuple[sp.Symbol, ...]) -> bool:
    """Symbolic proof that b = c a for a constant c, guided by the numerical ratio."""
    guess = sp.nsimplify(ratio, tolerance=1e-9 * max(1.0, abs(ratio)), rational=False)
    if _is_zero_vector(b - guess * a):
        return True
    # The numerical ratio may be an awkward constant nsimplify misses: take it exactly from
    # the component where a is largest, provided it is free of the state.
    for ai, bi in zip(a, b, strict=True):
        if ai == 0:
            continue
        c = sp.simplify(bi / ai)
        if c.free_symbols & set(state):
            return False
        return _is_zero_vector(b - c * a)
    return False


def _as_state(state) -> tuple[sp.Symbol, ...]:
    if state is None:
        raise DimensionError("sympy fields need the state symbols: pass state=(x1, x2, ...)")
    if isinstance(state, sp.Symbol) or not isinstance(state, Sequence | sp.MatrixBase):
        raise ShapeError(f"state must be a sequence of sympy symbols, got {state!r}")
    out = tuple(state)
    if not out:
        raise DimensionError("state must have at least one coordinate")
    for s in out:
        if not isinstance(s, sp.Symbol):
            raise ShapeError(f"state must hold sympy symbols, got {s!r} in {out}")
    if len(set(out)) != len(out):
        raise ShapeError(f"state has repeated symbols: {out}")
    return out


def _as_field(g, name: str, n: int) -> sp.Matrix:
    try:
        vec = as_sympy_vector(g, name)
    except (TypeError, sp.SympifyError) as exc:
        raise ShapeError(f"{name} must be a sympy vector of {n} expressions, got {g!r}") \
            from exc
    if vec.shape[0] != n:
        raise ShapeError(f"{name} has {vec.shape[0]} components, expected {n}: {list(vec)}")
    return vec


def _generators_and_state(fields, state) -> tuple[list[sp.Matrix], tuple[sp.Symbol, ...]]:
    if isinstance(fields, ControlAffineSystem):
        if fields.symbolic_fields is None:
            raise TransverseError(
                "larc needs symbolic control fields, but this ControlAffineSystem was built "
                "from numpy callables; rebuild it with sympy fields and state=...")
        sys_state = tuple(fields.state)
        if state is not None and tuple(state) != sys_state:
            raise ShapeError(f"state {tuple(state)} differs from the system's {sys_state}")
        state = sys_state
        fields = fields.symbolic_fields
    elif isinstance(fields, sp.MatrixBase):
        fields = [fields[:, j] for j in range(fields.shape[1])]
    state = _as_state(state)
    if isinstance(fields, str) or not isinstance(fields, Sequence) or len(fields) == 0:
        raise DimensionError(f"larc needs a non-empty sequence of fields, got {fields!r}")
    generators = []
    for i, g in enumerate(fields):
        vec = _as_field(g, f"g{i + 1}", len(state))
        extra = vec.free_symbols - set(state)
        if extra:
            names = ", ".join(sorted(str(s) for s in extra))
            raise ParameterError(
                f"g{i + 1} contains symbols that are not state coordinates: {names}; "
                "substitute numeric values for parameters (field.subs(...)) first")
        if vec.has(sp.Float):
            vec = vec.applyfunc(lambda e: sp.nsimplify(e, rational=True))
        generators.append(vec)
    return generators, state


def _as_point(at, state: tuple[sp.Symbol, ...]) -> np.ndarray:
    n = len(state)
    if at is None:
        return np.zeros(n)
    if isinstance(at, Mapping):
        by_name = {str(k) if not isinstance(k, sp.Symbol) else k.name: v for k, v in at.items()}
        names = [s.name for s in state]
        unknown = sorted(set(by_name) - set(names))
        missing = [s for s in names if s not in by_name]
        if unknown or missing:
            raise ShapeError(f"point at={at!r} must give exactly the coordinates {names}: "
                             f"missing {missing}, unknown {unknown}")
        values = [by_name[s] for s in names]
    else:
        if isinstance(at, str) or not isinstance(at, Sequence | np.ndarray | sp.MatrixBase):
            raise ShapeError(f"point at={at!r} must be a sequence of {n} numbers or a dict")
        values = list(np.ravel(np.asarray(at, dtype=object))) \
            if not isinstance(at, sp.MatrixBase) else list(at)
        if len(values) != n or (isinstance(at, np.ndarray) and at.ndim != 1):
            raise ShapeError(f"point at={at!r} has {len(values)} entries, expected {n} "
                             f"(one per state coordinate {state})")
    point = np.empty(n)
    for j, v in enumerate(values):
        try:
            point[j] = float(v)
        except (TypeError, ValueError):
            raise ParameterError(
                f"point at={at!r}: {state[j]} = {v!r} is not a real number") from None
        if not math.isfinite(point[j]):
            raise NonFiniteError(f"point at={at!r}: {state[j]} = {v!r} is not finite")
    return point


def _relative_tol(tol) -> float:
    try:
        t = float(tol)
    except (TypeError, ValueError):
        raise ParameterError(f"tol must be a number in (0, 1), got {tol!r}") from None
    if not (0.0 < t < 1.0):
        raise ParameterError(f"tol must be a number in (0, 1), got {tol!r}")
    return t
