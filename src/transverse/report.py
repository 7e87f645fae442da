"""What a run leaves behind: trajectory.csv, metrics.json, figures, and a summary table.

Files are written to a temporary folder beside the destination and moved in only when all
of them exist, so a failed run leaves no partial output.
"""

from __future__ import annotations

import json
import math
import os
import shutil
import tempfile
from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np

from .errors import InputFileError
from .simulate import Result

__all__ = ["check_output_folder", "default_initial", "json_ready", "prepare_output_folder",
           "remove_empty", "strict_json", "summary_table", "write_files", "write_run"]


def check_output_folder(directory) -> Path:
    """Check that ``directory`` is, or can be created as, a writable folder; return it.

    Nothing is created, so a run that fails later leaves nothing behind.

    Raises
    ------
    InputFileError
        If the path, or its nearest existing parent, is not a folder or is not writable.
    """
    directory = Path(directory)
    existing = directory
    while not existing.exists() and existing != existing.parent:
        existing = existing.parent
    if not existing.is_dir():
        where = "" if existing == directory else f": {existing}"
        raise InputFileError(f"output folder {directory}{where} exists and is not a folder")
    if not os.access(existing, os.W_OK | os.X_OK):
        raise InputFileError(f"output folder {directory}: {existing} is not writable")
    return directory


def prepare_output_folder(directory) -> list[Path]:
    """Prove that ``directory`` can take a run's files, before the run: create it (and its
    missing parents) and a probe file in it, then remove the probe.

    ``os.access`` is not proof: as root it passes on read-only file systems and on /proc.
    Returns the folders created, innermost first, for :func:`remove_empty` to take back if
    the command then fails.

    Raises
    ------
    InputFileError
        Naming the folder and the reason, if it cannot be created or written to.
    """
    directory = check_output_folder(directory)
    created = [p for p in (directory, *directory.parents) if not p.exists()]
    try:
        directory.mkdir(parents=True, exist_ok=True)
        fd, probe = tempfile.mkstemp(prefix=".transverse-probe-", dir=directory)
        os.close(fd)
        os.unlink(probe)
    except OSError as exc:
        remove_empty(created)
        raise InputFileError(f"output folder {directory} cannot be written to: "
                             f"{exc.strerror or exc}") from None
    return created


def remove_empty(folders) -> None:
    """Remove each of ``folders`` (innermost first) while it is empty: what
    :func:`prepare_output_folder` created, once a command has failed."""
    for folder in folders:
        try:
            Path(folder).rmdir()
        except OSError:
            break


def default_initial(vehicle, ref_pose, offset=(-0.4, 0.3, 0.4)):
    """A start off the reference: ``offset`` (dx, dy, dtheta) in the reference's frame.

    Steering and trailer angles start aligned (zero relative angles).
    """
    x, y, th = (float(v) for v in ref_pose)
    dx, dy, dth = offset
    q = np.zeros(vehicle.dim)
    q[0] = x + np.cos(th) * dx - np.sin(th) * dy
    q[1] = y + np.sin(th) * dx + np.cos(th) * dy
    for i in vehicle.heading_indices:
        q[i] = th + dth
    # a train: put its tracked (last) axle, not the tractor, at the offset point
    q[:2] += q[:2] - vehicle.tracked_pose(q)[:2]
    return q


def json_ready(value):
    """``value`` with every NaN or infinity replaced by None (JSON's null) and numpy scalars
    and arrays turned into Python numbers and lists, recursively through dicts, lists and
    tuples: what strict JSON can hold."""
    if isinstance(value, dict):
        return {str(k): json_ready(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [json_ready(v) for v in value]
    if isinstance(value, np.ndarray):
        return json_ready(value.tolist())
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def strict_json(value) -> str:
    """``value`` as strict JSON text (RFC 8259: no NaN or Infinity, which many readers
    refuse), two-space indented, with a final newline; non-finite numbers become null."""
    return json.dumps(json_ready(value), indent=2, allow_nan=False) + "\n"


def write_files(directory, writers: dict[str, Callable[[Path], object]]) -> list[Path]:
    """Write several files into ``directory`` all together or not at all.

    ``writers`` maps a file name to a function that writes that file at the path it is
    given. They write into a temporary folder beside the destination; the files are moved
    in only when every writer has succeeded. Existing files of the same names are replaced.
    Returns the paths written.

    Raises
    ------
    InputFileError
        If the folder cannot be created or written to.
    """
    directory = check_output_folder(directory)
    created = [p for p in (directory, *directory.parents) if not p.exists()]
    try:
        directory.mkdir(parents=True, exist_ok=True)
        tmp = Path(tempfile.mkdtemp(prefix=".transverse-", dir=directory))
    except OSError as exc:
        raise InputFileError(f"cannot write to output folder {directory}: "
                             f"{exc.strerror or exc}") from None
    try:
        try:
            for name, write in writers.items():
                write(tmp / name)
        except BaseException as exc:
            shutil.rmtree(tmp, ignore_errors=True)
            for folder in created:  # innermost first: leave no empty folder behind
                try:
                    folder.rmdir()
                except OSError:
                    break
            if isinstance(exc, OSError):
                raise InputFileError(f"cannot write {directory}: {exc.strerror or exc}") \
                    from None
            raise
        written = []
        for name in writers:
            target = directory / name
            os.replace(tmp / name, target)
            written.append(target)
        return written
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def write_run(result: Result, directory, *, animate: bool = False, name: str = "tracking",
              metrics: dict | None = None, mcap: bool = False) -> list[Path]:
    """Write ``trajectory.csv``, ``metrics.json``, ``NAME.png`` (and ``NAME.gif``, and
    ``run.mcap`` with ``mcap``: :meth:`Result.to_mcap`).

    Returns the paths written; see :func:`write_files`.
    """
    metrics = result.metrics() if metrics is None else metrics
    writers = {
        "trajectory.csv": result.to_csv,
        "metrics.json": lambda p: p.write_text(strict_json(metrics)),
        f"{name}.png": result.plot,
    }
    if animate:
        writers[f"{name}.gif"] = result.animate
    if mcap:
        writers["run.mcap"] = result.to_mcap
    return write_files(directory, writers)


def summary_table(rows: Sequence[tuple[str, Result]], transient: float | None = None) -> str:
    """One line per run: precision, eps, settling, errors after the transient, controls
    against the limits, and whether the bound held.

    ``transient`` (s) is the time from which each run is judged (default its settling
    time); the last line says which it was.
    """
    width = max([22, *(len(label) for label, _ in rows)])
    head = (f"{'run':<{width}} {'prec':>5} {'eps':>7} {'settle':>7} {'max err':>8} {'rms err':>8} "
            f"{'max head':>8} {'max|u1|':>8} {'max|u2|':>8} {'holds':>5} {'wall':>6}")
    lines = [head, "-" * len(head)]
    notes = []
    for label, res in rows:
        m = res.metrics(transient)
        c1, c2 = res.vehicle.control_names
        settle = "never" if m["settling_time"] is None else f"{m['settling_time']:.2f}"
        lines.append(
            f"{label:<{width}} {m['precision']:5.2f} {m['eps']:7.4f} {settle:>7} "
            f"{m['max_position_error']:8.4f} {m['rms_position_error']:8.4f} "
            f"{m['max_heading_error']:8.3f} {m[f'max_abs_{c1}']:8.2f} {m[f'max_abs_{c2}']:8.2f} "
            f"{'yes' if m['holds'] else 'NO':>5} {m['wall_time']:6.2f}")
        notes.append(f"{label}: limits {res.vehicle.limits.describe()}"
                     + ("" if m["status"] == "held"
                        else f"; {m['status'].upper()}: {m['status_reason']}"))
    judged = ("from the settling time" if transient is None
              else f"from t0 + {transient:g} s (--transient)")
    lines.append(f"errors in m (heading in rad) after the transient, judged against the bound "
                 f"{judged}; u1, u2 = (v, omega) or (v, steer_rate); wall = integration "
                 f"seconds")
    lines += notes
    return "\n".join(lines)
