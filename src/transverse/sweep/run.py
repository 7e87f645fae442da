"""``tv.sweep``: run a design's cases on Dask and gather them into one table.

The order of work: unfold and check the design, the output folder and the scheduler's
address (bad input fails here, before anything is written); read the folder's table and
skip the cases it has (resume); group the rest into tasks (kinematic cases sharing all but
their seed batched, up to ``max_batch`` robots; a physics case alone); open the engine
(the scheduler must answer before a file is made); run, showing progress as tasks finish
and rewriting the table as rows come in, so that an interrupted sweep resumes where it was.
"""

from __future__ import annotations

import contextlib
import os
import time
from collections.abc import Mapping
from pathlib import Path

from ..errors import InputFileError, ParameterError
from ..report import prepare_output_folder, remove_empty
from .design import Cases, Grid, MonteCarlo, case_id, load_design
from .engine import Engine, check_scheduler
from .execute import error_row, group_key, run_task
from .table import PARQUET, SweepResult, frame, read_table, write_table

__all__ = ["sweep", "tasks_of"]

#: seconds between rewrites of the table while a sweep runs (and once at its end)
SAVE_EVERY = 5.0


def _design(design) -> Grid | MonteCarlo | Cases:
    if isinstance(design, Grid | MonteCarlo | Cases):
        return design
    if isinstance(design, Mapping):
        return Grid(**design)
    if isinstance(design, str | os.PathLike):
        return load_design(design)
    if isinstance(design, list | tuple):
        return Cases(design)
    raise ParameterError(f"design must be a Grid, a MonteCarlo, Cases, a mapping of factors "
                         f"(a grid), a list of them (cases) or a YAML file, got {design!r}")


def tasks_of(cases: list[dict], *, batch: bool = True, max_batch: int = 64
             ) -> list[list[dict]]:
    """The cases as tasks: kinematic cases that differ only in their seed together, in
    chunks of at most ``max_batch`` (the chunks do not depend on where they run, so the
    results do not either); each physics case, and with ``batch=False`` every case, alone.
    """
    if not batch:
        return [[c] for c in cases]
    groups: dict[tuple, list[dict]] = {}
    for case in cases:
        groups.setdefault(group_key(case), []).append(case)
    return [members[i:i + max_batch] for members in groups.values()
            for i in range(0, len(members), max_batch)]


def sweep(design, *, out: str | os.PathLike | None = None, scheduler: str | None = None,
          workers: int = 2, batch: bool = True, max_batch: int = 64,
          retry_errors: bool = False, progress: bool = True,
          connect_timeout: float = 10.0) -> SweepResult:
    """Run every case of a design and gather the outcomes in one tidy table.

    Parameters
    ----------
    design : Grid, MonteCarlo, Cases, mapping, list of mappings or path
        The cases (:mod:`transverse.sweep.design`); a mapping is a grid's factors, a list
        of mappings the cases themselves, a path a YAML design file
        (:func:`~transverse.sweep.design.load_design`).
    out : path, optional
        Folder of ``sweep.parquet`` and ``sweep.csv``. If it holds a table already, the
        cases found there are not run again (resume); their rows are kept.
    scheduler : str, optional
        ``None`` or ``"local"``: a :class:`distributed.LocalCluster` of ``workers``
        processes, started and closed here; ``"tcp://host:port"``: an existing cluster's
        scheduler; ``"serial"``: in this process, one task after the other.
    workers : int
        Processes of the local cluster.
    batch : bool
        Batch the kinematic cases that differ only in their seed into one vectorised run.
    max_batch : int
        Most robots in one batch.
    retry_errors : bool
        On resume, run again the cases whose row is an error.
    progress : bool
        A progress bar of the cases, advanced as tasks finish.
    connect_timeout : float
        Seconds to wait for the scheduler at an address.

    Returns
    -------
    SweepResult

    Raises
    ------
    DesignError
        An unknown or empty factor, or a value outside its domain (names the factor).
    InputFileError
        ``out`` is not a writable folder, or holds a table that cannot be read.
    SchedulerError
        The scheduler's address is malformed or does not answer.
    """
    from tqdm import tqdm

    tic = time.perf_counter()
    cases = _design(design).cases()
    if not cases:
        raise ParameterError("design: the design has no cases")
    if not isinstance(batch, bool):
        raise ParameterError(f"batch must be True or False, got {batch!r}")
    for name, value in (("max_batch", max_batch), ("workers", workers)):
        if isinstance(value, bool) or not isinstance(value, int) or value < 1:
            raise ParameterError(f"{name} must be a whole number >= 1, got {value!r}")
    scheduler = check_scheduler(scheduler)
    folder = None if out is None else _folder(out)
    old = (read_table(folder / PARQUET) if folder is not None and (folder / PARQUET).exists()
           else frame([]))
    # a retried error's row is replaced by its new one (_merged keeps the last)
    done = set(old[old["status"] != "error"]["case_id"] if retry_errors else old["case_id"])
    # a case given twice (a Monte-Carlo choice drawn twice, a list) runs once
    unique = {case_id(c): c for c in cases}
    cases, ids = list(unique.values()), list(unique)
    todo = [c for c, i in zip(cases, ids, strict=True) if i not in done]
    tasks = tasks_of(todo, batch=batch, max_batch=max_batch)
    rows: list[dict] = []
    # the folder is made and proved writable before the engine starts, and taken back if
    # the scheduler then does not answer
    created = [] if folder is None else prepare_output_folder(folder)
    with contextlib.ExitStack() as stack:
        try:
            engine = stack.enter_context(Engine(scheduler, workers, connect_timeout))
        except BaseException:
            remove_empty(created)
            raise
        address = engine.address
        saved = time.perf_counter()
        try:
            with tqdm(total=len(todo), unit="case", disable=not progress or not todo,
                      desc="sweep") as bar:
                for i, outcome in engine.run(run_task, tasks):
                    if isinstance(outcome, BaseException):  # the task itself was lost
                        outcome = [error_row(c, outcome) for c in tasks[i]]
                    rows.extend(outcome)
                    bar.update(len(outcome))
                    if folder is not None and time.perf_counter() - saved > SAVE_EVERY:
                        write_table(_merged(old, rows, ids), folder)
                        saved = time.perf_counter()
        except BaseException:
            if folder is not None and rows:  # interrupted (Ctrl-C): keep what is done
                write_table(_merged(old, rows, ids), folder)
            raise
    table = _merged(old, rows, ids)
    if folder is not None and (rows or not (folder / PARQUET).exists()):
        write_table(table, folder)
    mine = table[table["case_id"].isin(set(ids))].reset_index(drop=True)
    return SweepResult(table=mine, out=folder, tasks=len(tasks), ran=len(todo),
                       skipped=len(cases) - len(todo), scheduler=address,
                       wall_time=time.perf_counter() - tic)


def _merged(old, rows: list[dict], ids: list[str]):
    """The folder's rows and the new ones: the design's cases first, in its order, then
    the rows of other designs run into the folder, in their order."""
    import pandas as pd

    new = frame(rows)
    table = pd.concat([df for df in (old, new) if len(df)], ignore_index=True) \
        if len(old) or len(new) else new
    table = table.drop_duplicates("case_id", keep="last")
    order = {cid: k for k, cid in enumerate(ids)}
    rank = table["case_id"].map(order).fillna(len(ids) + table.index.to_series())
    return table.iloc[rank.argsort(kind="stable")].reset_index(drop=True)


def _folder(out) -> Path:
    from ..report import check_output_folder

    folder = check_output_folder(out)
    parquet = folder / PARQUET
    if parquet.exists() and not os.access(parquet, os.R_OK | os.W_OK):
        raise InputFileError(f"output folder {folder}: {parquet} is not readable and "
                             f"writable")
    return folder
