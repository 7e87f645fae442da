"""Extrema of batched functions over the torus T^k: a regular grid, then local refinement.

Used for the transversality certificate (the smallest singular value of H over the torus)
and for the size max |f| of a transverse function. The grid is evaluated in one batched
call; only the refinement, from a handful of the worst grid points, runs point by point.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

__all__ = [
    "TorusMinimum",
    "batched_argmin",
    "compass_search",
    "default_points_per_axis",
    "grid_minima",
    "torus_grid",
    "torus_minimum",
]

TWO_PI = 2.0 * np.pi


def default_points_per_axis(k: int, budget: int = 200_000) -> int:
    """Points per axis of a grid on T^k with about ``budget`` points (at least 6 per axis)."""
    return max(6, min(720, int(np.floor(budget ** (1.0 / k)))))


def torus_grid(k: int, points_per_axis: int) -> np.ndarray:
    """Regular grid on T^k, shape (points_per_axis**k, k), angles in [0, 2 pi)."""
    axis = np.arange(points_per_axis) * (TWO_PI / points_per_axis)
    mesh = np.meshgrid(*([axis] * k), indexing="ij")
    return np.stack([m.ravel() for m in mesh], axis=-1)


@dataclass(frozen=True)
class TorusMinimum:
    """Result of :func:`torus_minimum`.

    Attributes
    ----------
    value : float
        Smallest value found (grid and refinement).
    alpha : ndarray
        Where it is attained, angles in [0, 2 pi).
    grid_value : float
        Smallest value on the grid alone.
    points_per_axis : int
        Grid resolution.
    evaluations : int
        Number of points at which the objective was evaluated.
    """

    value: float
    alpha: np.ndarray
    grid_value: float
    points_per_axis: int
    evaluations: int


def torus_minimum(
    objective: Callable[[np.ndarray], np.ndarray],
    k: int,
    *,
    points_per_axis: int | None = None,
    refine: int = 4,
    chunk: int = 65_536,
) -> TorusMinimum:
    """Minimise a batched ``objective(alpha: (..., k)) -> (...)`` over T^k.

    Parameters
    ----------
    objective : callable
        Batched scalar function of the angles.
    k : int
        Torus dimension.
    points_per_axis : int, optional
        Grid resolution; default :func:`default_points_per_axis`.
    refine : int
        Number of local refinements (:func:`compass_search`, batched), started from the best
        distinct grid points.
    chunk : int
        Grid points per batched call, to bound memory.
    """
    p = points_per_axis or default_points_per_axis(k)
    grid = torus_grid(k, p)
    values = np.concatenate([objective(grid[i : i + chunk]) for i in range(0, len(grid), chunk)])
    order = np.argsort(values)
    best_alpha, best = grid[order[0]], float(values[order[0]])
    grid_best = best
    evaluations = len(grid)
    starts = _distinct_best(grid, order, refine, 1.5 * TWO_PI / p)
    alpha, vals, n_evals = compass_search(objective, grid[starts], values[starts],
                                          step=TWO_PI / p)
    evaluations += n_evals
    i = int(np.argmin(vals))
    if vals[i] < best:
        best, best_alpha = float(vals[i]), alpha[i]
    return TorusMinimum(best, np.mod(best_alpha, TWO_PI), grid_best, p, evaluations)


def _distinct_best(grid: np.ndarray, order: np.ndarray, count: int, gap: float) -> np.ndarray:
    """Indices of the ``count`` best grid points at least ``gap`` apart (neighbours of one
    grid minimum would all refine to the same local minimum)."""
    chosen: list[int] = []
    for idx in order[: max(50 * count, 1000)]:
        if len(chosen) >= count:
            break
        if all(np.max(np.abs(_wrap(grid[idx] - grid[c]))) > gap for c in chosen):
            chosen.append(int(idx))
    return np.array(chosen)


def compass_search(
    objective: Callable[[np.ndarray], np.ndarray],
    starts: np.ndarray,
    start_values: np.ndarray,
    *,
    step: float,
    min_step: float = 1e-9,
) -> tuple[np.ndarray, np.ndarray, int]:
    """Batched compass (pattern) search from several starts at once.

    Each iteration evaluates the 2k axis neighbours of every start in one batched call and
    moves each start to its best neighbour if it improves, else halves that start's step.
    Derivative-free, so the kinks of a smallest singular value do no harm.

    Returns the final points, their values and the number of evaluations.
    """
    x = starts.astype(float).copy()
    fx = np.asarray(start_values, dtype=float).copy()
    n_starts, k = x.shape
    h = np.full(n_starts, step / 2)
    directions = np.concatenate([np.eye(k), -np.eye(k)])
    evaluations = 0
    while np.any(h > min_step):
        trial = x[:, None, :] + h[:, None, None] * directions[None, :, :]
        ft = objective(trial.reshape(-1, k)).reshape(n_starts, 2 * k)
        evaluations += ft.size
        j = np.argmin(ft, axis=1)
        fbest = ft[np.arange(n_starts), j]
        better = fbest < fx
        x[better] = trial[better, j[better]]
        fx[better] = fbest[better]
        h[~better] /= 2
    return x, fx, evaluations


def grid_minima(values: np.ndarray, k: int, points_per_axis: int) -> np.ndarray:
    """Boolean mask (..., G): the points of a :func:`torus_grid` that are local minima of
    ``values`` (..., G) over their 2k cyclic neighbours (ties count as minima)."""
    table = values.reshape(*values.shape[:-1], *(points_per_axis,) * k)
    minimum = np.ones(table.shape, dtype=bool)
    for axis in range(table.ndim - k, table.ndim):
        minimum &= (table <= np.roll(table, 1, axis)) & (table <= np.roll(table, -1, axis))
    return minimum.reshape(values.shape)


def batched_argmin(
    cost: Callable[[np.ndarray, np.ndarray], np.ndarray],
    count: int,
    k: int,
    *,
    points_per_axis: int,
    starts: int = 2,
    levels: int = 6,
    budget: int = 2_000_000,
) -> np.ndarray:
    """For each of ``count`` problems, the angles minimising its smooth cost over T^k.

    ``cost(index, alpha)`` gives the cost of the problems ``index`` (R,) at the angles
    ``alpha`` (R, G, k) (or (1, G, k), shared), shape (R, G). A coarse grid finds each
    problem's ``starts`` best grid minima (two basins of nearly equal depth are both
    refined); each is then polished by ``levels`` safeguarded Newton steps on the quadratic
    through it and its neighbours at spacing h, h / 2, h / 4, ... (h the grid's; central
    differences, axes and diagonals): the best point evaluated is kept, so the result is
    never worse than the grid's, and the fine grid a plain search would need is never
    evaluated. Problems are taken ``budget`` grid values at a time (memory); no loop runs
    over problems one by one.

    Returns
    -------
    (count, k) array of angles in [0, 2 pi)
    """
    grid = torus_grid(k, points_per_axis)
    size = len(grid)
    best = np.empty((count, k))
    chunk = max(1, budget // size)
    stencil = _newton_stencil(k)
    for lo in range(0, count, chunk):  # bounds memory; not a loop over problems
        index = np.arange(lo, min(lo + chunk, count))
        values = cost(index, grid[None])
        masked = np.where(grid_minima(values, k, points_per_axis), values, np.inf)
        order = np.argsort(masked, axis=1, kind="stable")[:, :starts]
        # fewer minima than starts (a flat cost): refine the best one again
        order = np.where(np.isfinite(np.take_along_axis(masked, order, 1)), order,
                         order[:, :1])
        rows = np.repeat(index, order.shape[1])
        x = grid[order.reshape(-1)]
        v = np.take_along_axis(values, order, 1).reshape(-1)
        h = TWO_PI / points_per_axis
        for _ in range(levels):
            trial = x[:, None, :] + h * stencil[None]
            ft = cost(rows, trial)
            vertex = x + h * _newton_step(v, ft, k)
            fv = cost(rows, vertex[:, None, :])[:, 0]
            candidates = np.concatenate([x[:, None], trial, vertex[:, None]], axis=1)
            cvalues = np.concatenate([v[:, None], ft, fv[:, None]], axis=1)
            pick = np.argmin(np.where(np.isnan(cvalues), np.inf, cvalues), axis=1)
            x = candidates[np.arange(len(x)), pick]
            v = cvalues[np.arange(len(x)), pick]
            h /= 2
        pick = np.argmin(v.reshape(len(index), -1), axis=1)
        best[index] = x.reshape(len(index), -1, k)[np.arange(len(index)), pick]
    return np.mod(best, TWO_PI)


def _newton_stencil(k: int) -> np.ndarray:
    """Offsets (in units of h) of the central differences of a gradient and Hessian on
    T^k: +-e_i, then +-e_i +-e_j for i < j."""
    eye = np.eye(k)
    points = [eye, -eye]
    for i in range(k):
        for j in range(i + 1, k):
            points.append(np.array([eye[i] + eye[j], eye[i] - eye[j], -eye[i] + eye[j],
                                    -eye[i] - eye[j]]))
    return np.concatenate(points)


def _newton_step(v: np.ndarray, ft: np.ndarray, k: int) -> np.ndarray:
    """The Newton step (in units of h) of the quadratic fitted to the centre values ``v``
    (S,) and the :func:`_newton_stencil` values ``ft`` (S, P); where the fit is not convex,
    a unit step against the gradient on each axis. Clipped to the stencil's reach."""
    up, down = ft[:, :k], ft[:, k:2 * k]
    gradient = (up - down) / 2
    hessian = np.zeros((len(v), k, k))
    hessian[:, range(k), range(k)] = up + down - 2 * v[:, None]
    col = 2 * k
    for i in range(k):
        for j in range(i + 1, k):
            pp, pm, mp, mm = (ft[:, col + c] for c in range(4))
            hessian[:, i, j] = hessian[:, j, i] = (pp - pm - mp + mm) / 4
            col += 4
    with np.errstate(invalid="ignore"):
        convex = np.all(np.isfinite(hessian), axis=(1, 2)) & np.all(np.isfinite(gradient), 1)
        convex[convex] = np.linalg.eigvalsh(hessian[convex])[:, 0] > 0
        step = -np.sign(np.nan_to_num(gradient))
        if convex.any():
            step[convex] = -np.linalg.solve(hessian[convex], gradient[convex][..., None])[..., 0]
    return np.clip(step, -1.0, 1.0)


def _wrap(a: np.ndarray) -> np.ndarray:
    return (a + np.pi) % TWO_PI - np.pi
