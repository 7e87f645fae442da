"""Finding, loading and adjusting the MJCF models the physics loop drives.

The shipped models live in ``physics/models`` next to this file (``diffdrive.xml``,
``car.xml``). A model is named by one of those names, by a path to an MJCF file, or by
``"auto"`` (the shipped model for the tracker's vehicle). Loading failures become
:class:`~transverse.errors.InputFileError` with the file's name and MuJoCo's own message.
"""

from __future__ import annotations

import os
from pathlib import Path

import mujoco
import numpy as np

from .._validate import positive
from ..errors import InputFileError, ParameterError

__all__ = ["MODELS", "MODEL_DIR", "load_model", "model_path"]

MODEL_DIR = Path(__file__).resolve().parent / "models"
"""Directory of the shipped MJCF models."""

_ROUND = {int(mujoco.mjtGeom.mjGEOM_SPHERE), int(mujoco.mjtGeom.mjGEOM_CYLINDER),
          int(mujoco.mjtGeom.mjGEOM_ELLIPSOID)}

MODELS = {"unicycle": "diffdrive", "car": "car"}
"""The shipped model for each vehicle kind."""


def model_path(model: str | os.PathLike, kind: str) -> Path:
    """The MJCF file for ``model``: ``"auto"``, a shipped model's name, or a path.

    Parameters
    ----------
    model : str or path-like
        ``"auto"`` picks the shipped model for ``kind``; ``"diffdrive"`` or ``"car"`` name a
        shipped model; anything else is a path to an MJCF file.
    kind : str
        The tracker's vehicle kind ("unicycle" or "car").
    """
    if isinstance(model, str) and model == "auto":
        if kind not in MODELS:
            raise ParameterError(f"no physics model for a {kind}; the physics loop drives "
                                 f"{', '.join(MODELS)}")
        model = MODELS[kind]
    if isinstance(model, str) and model in MODELS.values():
        return MODEL_DIR / f"{model}.xml"
    return Path(model)


def load_model(path: Path, *, timestep: float | None, friction: float = 1.0
               ) -> mujoco.MjModel:
    """Compile ``path`` with the given physics step and friction scale.

    Parameters
    ----------
    path : Path
        MJCF file.
    timestep : float or None
        Physics step, seconds; replaces the file's ``<option timestep>`` (None keeps it).
    friction : float
        Scale of every geom's sliding friction (1 = the file's; MuJoCo takes the larger of
        two geoms' coefficients, so scaling all of them scales every contact's).

    Raises
    ------
    InputFileError
        The file is missing or MuJoCo cannot compile it (its message is kept).
    """
    friction = positive(friction, "friction")
    if not path.is_file():
        raise InputFileError(f"{path}: model file not found")
    try:
        model = mujoco.MjModel.from_xml_path(str(path))
    except (ValueError, mujoco.FatalError) as exc:
        message = " ".join(str(exc).split())
        raise InputFileError(f"{path}: MuJoCo cannot load the model: {message}") from None
    if timestep is not None:
        model.opt.timestep = positive(timestep, "physics step")
    model.geom_friction[:, 0] *= friction
    return model


def element_id(model: mujoco.MjModel, path: Path, kind: mujoco.mjtObj, name: str,
               what: str) -> int:
    """Id of the named element, or InputFileError naming the missing one."""
    index = mujoco.mj_name2id(model, kind, name)
    if index < 0:
        raise InputFileError(f"{path}: the model has no {what} named {name!r} (the physics "
                             f"loop needs it; see transverse/physics/models/*.xml)")
    return int(index)


def wheel_radius(model: mujoco.MjModel, path: Path, body: int) -> float:
    """Radius of the first sphere, cylinder or ellipsoid geom of ``body``."""
    for g in range(model.ngeom):
        if model.geom_bodyid[g] == body and int(model.geom_type[g]) in _ROUND:
            return float(model.geom_size[g, 0])
    raise InputFileError(f"{path}: wheel body {model.body(body).name!r} has no round geom "
                         f"(sphere, cylinder or ellipsoid) to give its radius")


def symmetric_range(model: mujoco.MjModel, path: Path, actuator: int, field: str) -> float:
    """The bound b of an actuator's range [-b, b] (its ctrlrange or forcerange)."""
    lo, hi = (float(v) for v in getattr(model, f"actuator_{field}")[actuator])
    limited = getattr(model, f"actuator_{field.replace('range', 'limited')}")[actuator]
    name = model.actuator(actuator).name
    if not limited or not np.isfinite(hi) or hi <= 0 or abs(lo + hi) > 1e-9 * hi:
        raise InputFileError(f"{path}: actuator {name!r} needs a finite symmetric {field} "
                             f"(-b b); it has [{lo:g}, {hi:g}]{'' if limited else ' unlimited'}")
    return hi
