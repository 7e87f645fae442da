"""Sweeps: a controller over hundreds of conditions, on Dask (issue 19).

A design (:class:`Grid`, the cartesian product of factors' levels, or :class:`MonteCarlo`,
samples of their distributions) unfolds into cases; :func:`sweep` runs them (kinematic
cases that differ only in their start batched into one vectorised run, each MuJoCo case a
task of its own) on a local Dask cluster, an existing one, or in-process, and gathers one
tidy table (:class:`SweepResult`; ``sweep.parquet`` and ``sweep.csv``)::

    import transverse as tv
    from transverse.sweep import Grid

    result = tv.sweep(Grid(vehicle=["unicycle", "car"], precision=[0.2, 0.5],
                           seed=range(4)), out="sweep/")
    result.table, result.plot("sweep/sweep.png")

Dask and pandas are imported when a sweep runs, not with ``transverse``.
"""

from .design import (
    FACTORS,
    Cases,
    DesignError,
    Grid,
    LogUniform,
    MonteCarlo,
    Uniform,
    case_id,
    load_design,
)
from .run import sweep, tasks_of
from .table import COLUMNS, SweepResult, read_table

__all__ = ["COLUMNS", "FACTORS", "Cases", "DesignError", "Grid", "LogUniform", "MonteCarlo",
           "SweepResult", "Uniform", "case_id", "load_design", "read_table", "sweep",
           "tasks_of"]
