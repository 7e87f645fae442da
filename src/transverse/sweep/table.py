"""The sweep's tidy table (one row per case: its id, factors, outcome and figures), its
files (``sweep.parquet``, ``sweep.csv``) and the summary figure.

pandas is imported on first use: ``import transverse`` does not pay for it.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

from ..errors import InputFileError
from .design import FACTORS
from .metrics import METRICS

__all__ = ["COLUMNS", "CSV", "FIGURE", "PARQUET", "RUN_COLUMNS", "SweepResult", "frame",
           "read_table", "write_table"]

PARQUET, CSV, FIGURE = "sweep.parquet", "sweep.csv", "sweep.png"
"""The files a sweep writes in its output folder."""

RUN_COLUMNS = ("wall_time", "cpu_time", "worker")
"""Columns that say how a case ran, not what it gave: they differ from run to run."""

COLUMNS = ("case_id", *FACTORS, "status", "error", "holds", *METRICS, "wall_time", "cpu_time",
           "batch", "worker")
"""The table's columns, in order (docs/formats.md)."""

_STRINGS = {"case_id", "vehicle", "reference", "status", "error", "binding_limit", "worker"}
_BOOLS = {"physics", "holds"}
_INTS = {"seed", "batch"}


def _dtype(column: str) -> str:
    if column in _STRINGS:
        return "str"
    if column in _BOOLS:
        return "bool"
    return "int64" if column in _INTS else "float64"


def frame(rows: list[dict]):
    """The rows as a DataFrame of :data:`COLUMNS`, each of its fixed dtype (None -> NaN)."""
    import pandas as pd

    data = {c: pd.Series([row.get(c) for row in rows], dtype=_dtype(c)) for c in COLUMNS}
    return pd.DataFrame(data, columns=list(COLUMNS))


def _typed(df):
    """A table read back, with the columns of :data:`COLUMNS` in their dtypes."""
    missing = [c for c in COLUMNS if c not in df.columns]
    for c in missing:  # a table of an older version: a factor added since had its default
        df[c] = FACTORS[c].default if c in FACTORS else None
    return df[list(COLUMNS)].astype({c: _dtype(c) for c in COLUMNS})


def read_table(path: str | os.PathLike):
    """A sweep table from its Parquet or CSV file, in the table's dtypes."""
    import pandas as pd

    path = Path(path)
    try:
        if path.suffix == ".csv":
            df = pd.read_csv(path, keep_default_na=False, na_values=[""],
                             dtype={c: _dtype(c) for c in _STRINGS})
        else:
            df = pd.read_parquet(path)
        return _typed(df)
    except (OSError, ValueError, KeyError) as err:
        raise InputFileError(f"sweep table {path} cannot be read: {err}") from None


def write_table(df, directory: str | os.PathLike) -> list[Path]:
    """Write ``sweep.parquet`` and ``sweep.csv``, each replacing the old at once (a file
    beside it, renamed): an interrupted sweep leaves a whole table to resume from."""
    directory = Path(directory)
    written = []
    for name, write in ((PARQUET, lambda p: df.to_parquet(p, index=False)),
                        (CSV, lambda p: df.to_csv(p, index=False))):
        target = directory / name
        partial = directory / f".{name}.partial"
        write(partial)
        os.replace(partial, target)
        written.append(target)
    return written


@dataclass
class SweepResult:
    """A sweep's outcome.

    Attributes
    ----------
    table : pandas.DataFrame
        One row per case of the design, in the design's order (:data:`COLUMNS`).
    out : Path or None
        The folder of ``sweep.parquet`` and ``sweep.csv`` (they also keep the rows of cases
        of earlier designs run into the same folder).
    tasks : int
        Tasks run this time (a kinematic batch or a physics case each).
    ran, skipped : int
        Cases run this time, and cases found in the folder's table (resumed).
    scheduler : str
        Where the tasks ran ("serial" or the scheduler's address).
    wall_time : float
        Seconds, the engine's start included.
    """

    table: object
    out: Path | None
    tasks: int
    ran: int
    skipped: int
    scheduler: str
    wall_time: float

    @property
    def errors(self):
        """The rows of the cases that failed, with their ``error``."""
        return self.table[self.table["status"] == "error"]

    def comparable(self):
        """The table without :data:`RUN_COLUMNS` and ``batch``: what two runs of the same
        design must agree on, wherever they ran."""
        return self.table.drop(columns=[*RUN_COLUMNS, "batch"])

    def summary(self):
        """Per vehicle and precision: cases, held, errors, median of the largest error
        after the transient and of the effort."""
        df = self.table
        ok = df[df["status"] != "error"]
        g = df.groupby(["vehicle", "precision"], sort=True)
        out = g.size().to_frame("cases")
        out["held"] = g["holds"].sum()
        out["errors"] = g["status"].apply(lambda s: int((s == "error").sum()))
        okg = ok.groupby(["vehicle", "precision"], sort=True)
        out["median_max_error"] = okg["max_position_error"].median()
        out["median_effort"] = okg["control_effort"].median()
        return out

    def plot(self, path: str | os.PathLike | None = None):
        """The largest position error after the transient and the control effort against
        the precision, per vehicle: median line, min-max band; the bound as a dashed line.
        Failed cases (``status == "error"``) are left out and counted in the title.

        Returns the matplotlib Figure (written to ``path`` if given).
        """
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure

        df = self.table
        ok = df[df["status"] != "error"]
        fig = Figure(figsize=(10, 4), layout="constrained")
        FigureCanvasAgg(fig)
        axes = fig.subplots(1, 2)
        panels = (("max_position_error", "largest error after the transient (m)"),
                  ("control_effort", "control effort (integral of |w|^2)"))
        for ax, (column, label) in zip(axes, panels, strict=True):
            for vehicle, rows in ok.groupby("vehicle", sort=True):
                g = rows.groupby("precision")[column]
                x = g.median().index.to_numpy(dtype=float)
                line, = ax.plot(x, g.median().to_numpy(), "o-", label=vehicle)
                ax.fill_between(x, g.min().to_numpy(), g.max().to_numpy(), alpha=0.2,
                                color=line.get_color())
            ax.set_xlabel("precision (m)")
            ax.set_ylabel(label)
            ax.grid(alpha=0.3)
        if len(ok):
            p = ok["precision"].to_numpy(dtype=float)
            axes[0].plot([p.min(), p.max()], [p.min(), p.max()], "k--", lw=1,
                         label="bound = precision")
            axes[0].legend()
        failed = len(df) - len(ok)
        fig.suptitle(f"{len(df)} cases, {int(ok['holds'].sum())} held"
                     + (f", {failed} failed (left out)" if failed else ""))
        if path is not None:
            fig.savefig(path, dpi=110)
        return fig

    def __repr__(self) -> str:
        counts = self.table["status"].value_counts().to_dict()
        return (f"SweepResult({len(self.table)} cases: {counts}; ran {self.ran} in "
                f"{self.tasks} tasks, resumed {self.skipped}; {self.scheduler}; "
                f"{self.wall_time:.1f} s)")
