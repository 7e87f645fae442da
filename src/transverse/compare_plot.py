"""The comparison grid's figure (:meth:`~transverse.compare.Comparison.plot`): every
controller's path and position error, one block per scenario. Drawn as
:mod:`transverse.plotting` draws, without pyplot."""

from __future__ import annotations

import os

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from .plotting import DPI, LIMIT, _count

__all__ = ["plot_comparison"]


def plot_comparison(comparison, path: str | os.PathLike | None = None, *,
                    columns: int = 3) -> Figure:
    """One block per scenario: the paths of every controller, and their position errors.

    Each block has the reference path (dashed) and every controller's path above, and the
    position errors against time (log scale, with the precision and the start of the
    after-transient window) below. A run that stopped is named in the legend as failed.

    Parameters
    ----------
    comparison : Comparison
        The result of :func:`~transverse.compare.compare`.
    path : str or path-like, optional
        Where to save the figure as a PNG.
    columns : int
        Scenarios per row of blocks.

    Returns
    -------
    matplotlib.figure.Figure
    """
    columns = _count(columns, "columns", minimum=1)
    scenarios, controllers = comparison.scenarios, comparison.controllers
    rows = -(-len(scenarios) // columns)
    cols = min(columns, len(scenarios))
    fig = Figure(figsize=(5.2 * cols, 6.4 * rows), layout="constrained")
    FigureCanvasAgg(fig)
    outer = fig.add_gridspec(rows, cols)
    colours = {c: f"C{i % 10}" for i, c in enumerate(controllers)}
    styles = {c: "-" if i < 10 else "--" for i, c in enumerate(controllers)}
    for k, scenario in enumerate(scenarios):
        inner = outer[k // cols, k % cols].subgridspec(2, 1, height_ratios=(1.6, 1.0))
        plane, err = fig.add_subplot(inner[0]), fig.add_subplot(inner[1])
        t0 = None
        for c in controllers:
            res = comparison.results.get((c, scenario))
            if res is None:
                plane.plot([], [], color=colours[c], ls=":", label=f"{c} (failed)")
                continue
            if t0 is None:
                pose = res.reference.pose
                plane.plot(pose[:, 0], pose[:, 1], "k--", lw=1.2, label="reference")
                plane.plot(*pose[0, :2], "k+", ms=9)
                t0 = res.t[0]
            plane.plot(res.tracked[:, 0], res.tracked[:, 1], color=colours[c],
                       ls=styles[c], lw=1.0, label=c)
            err.semilogy(res.t, np.maximum(res.errors.position, 1e-6), color=colours[c],
                         ls=styles[c], lw=1.0)
        err.axhline(comparison.precision, color=LIMIT, ls="--", lw=1.0, label="precision")
        if t0 is not None:
            err.axvline(t0 + comparison.transient, color="0.5", ls=":", lw=1.0,
                        label="transient ends")
        plane.set_title(scenario)
        plane.set_aspect("equal", adjustable="datalim")
        plane.grid(alpha=0.3)
        err.set_xlabel("t [s]")
        err.set_ylabel("position error [m]")
        err.set_ylim(1e-6, None)
        err.grid(alpha=0.3, which="both")
        if k == 0:
            plane.legend(fontsize="x-small", loc="best")
            err.legend(fontsize="x-small", loc="lower left")
    fig.suptitle(f"Controllers compared: precision {comparison.precision:g} m, "
                 f"{comparison.rate:g} Hz" + (f", commit {comparison.commit}"
                                                if comparison.commit else ""))
    if path is not None:
        fig.savefig(path, dpi=DPI, format="png")
    return fig
