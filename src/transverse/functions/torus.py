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
    "compass_search",
    "default_points_per_axis",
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


def _wrap(a: np.ndarray) -> np.ndarray:
    return (a + np.pi) % TWO_PI - np.pi
