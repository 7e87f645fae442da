"""Sweep designs: a grid (the cartesian product of named factors), a Monte-Carlo design
(n samples of factor distributions) or a list of cases, each unfolded into cases, one dict
of factors each.

A case names everything its run depends on (:data:`FACTORS`, defaults filled in), and its
id is a hash of the factors that differ from their defaults: adding a factor to this module
later leaves the ids of existing cases (and so a sweep's resume) unchanged.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, fields
from os import PathLike
from pathlib import Path

import numpy as np

from .._validate import MAX_RATE, check_precision, check_steps
from ..errors import InputFileError, ParameterError
from ..vehicles import VEHICLES, Limits

__all__ = ["FACTORS", "LIMIT_FACTORS", "PHYSICS_FACTORS", "Cases", "DesignError", "Factor", "Grid",
           "LogUniform", "MonteCarlo", "Uniform", "case_id", "load_design"]


class DesignError(ParameterError):
    """A design's factor is unknown, empty or has a value outside its domain.

    ``factor`` names it, so that the command line can name its flag instead.
    """

    def __init__(self, factor: str, message: str) -> None:
        super().__init__(f"{factor}: {message}")
        self.factor, self.detail = factor, message


@dataclass(frozen=True)
class Factor:
    """A factor's default, its type (``str``, ``float``, ``int`` or ``bool``) and meaning."""

    default: object
    kind: type
    help: str


_LIMITS = {f.name: Factor(None, float, f"vehicle limit {f.name} (default: the vehicle's; "
                                        f"with physics the model's, which it may only "
                                        f"tighten)")
           for f in fields(Limits) if f.name != "wheel_track"}

FACTORS: dict[str, Factor] = {
    "vehicle": Factor("unicycle", str, "unicycle, car, unicycle-trailers, car-trailers"),
    "reference": Factor("circle", str, "a built-in reference's name"),
    "precision": Factor(0.3, float, "the tracker's position-error bound, m"),
    "gain": Factor(1.0, float, "the error's decay rate, 1/s"),
    "rate": Factor(100.0, float, "control rate of the sampled-data loop, Hz"),
    "duration": Factor(10.0, float, "seconds simulated"),
    "transient": Factor(5.0, float, "seconds after which the error is judged"),
    "offset": Factor(0.3, float, "largest initial offset from the reference, m along and "
                                 "aside (drawn from the seed)"),
    "heading_offset": Factor(0.3, float, "largest initial heading offset, rad"),
    "physics": Factor(False, bool, "drive the MuJoCo robot instead of the kinematic model"),
    "noise": Factor(0.0, float, "physics: position noise of the measured pose, m"),
    "delay": Factor(0.0, float, "physics: measurement delay, s"),
    "control_delay": Factor(0.0, float, "physics: control delay, s"),
    "friction": Factor(1.0, float, "physics: scale of the model's friction"),
    "seed": Factor(0, int, "seed of the initial offset and of the noise"),
    **_LIMITS,
}
"""Every factor a case has, in the table's column order."""

LIMIT_FACTORS = tuple(_LIMITS)
"""Factors that replace one of the vehicle's limits (None: the vehicle's own)."""

PHYSICS_FACTORS = ("noise", "delay", "control_delay", "friction")
"""Factors that only a physics run has (a kinematic case keeps their defaults)."""

_PHYSICS_VEHICLES = ("unicycle", "car")


def _builtin_references() -> tuple[str, ...]:
    from ..references import BUILTIN_REFERENCES

    return BUILTIN_REFERENCES


def _coerce(name: str, value):
    """``value`` as factor ``name``'s type, checked against its domain (DesignError)."""
    kind = FACTORS[name].kind
    if name in _LIMITS and value is None:
        return None
    if kind is str:
        if not isinstance(value, str):
            raise DesignError(name, f"must be a name, got {value!r}")
        choices = tuple(VEHICLES) if name == "vehicle" else _builtin_references()
        if value not in choices:
            raise DesignError(name, f"unknown {name} {value!r}; {name}s are "
                                    f"{', '.join(choices)}")
        return value
    if kind is bool:
        if not isinstance(value, bool | np.bool_):
            raise DesignError(name, f"must be true or false, got {value!r}")
        return bool(value)
    if kind is int:
        try:
            whole = not isinstance(value, bool) and float(value).is_integer() and value >= 0
        except (TypeError, ValueError):
            whole = False
        if not whole:
            raise DesignError(name, f"must be a whole number >= 0, got {value!r}")
        return int(value)
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise DesignError(name, f"must be a number, got {value!r}") from None
    zero_ok = name in ("transient", "offset", "heading_offset", "noise", "delay",
                       "control_delay")
    if not math.isfinite(v) or v < 0 or (v == 0 and not zero_ok):
        need = "a finite number >= 0" if zero_ok else "a positive finite number"
        raise DesignError(name, f"must be {need}, got {value!r}")
    if name in _LIMITS:
        try:
            Limits(**{name: v})
        except ParameterError as err:
            raise DesignError(name, str(err).removeprefix(f"{name} ")) from None
    if name == "precision":  # the command line's ranges (docs/formats.md, input ranges)
        try:
            check_precision(v, "precision")
        except ParameterError as err:
            raise DesignError(name, str(err).removeprefix("precision ")) from None
    if name == "rate" and v > MAX_RATE:
        raise DesignError(name, f"{v:g} Hz is beyond the ceiling {MAX_RATE:g} Hz")
    return v


def _check_case(case: dict) -> dict:
    """Checks that involve several factors of one case."""
    kind = case["vehicle"]
    try:
        check_steps(case["duration"], case["rate"])
    except ParameterError as err:
        raise DesignError("duration", str(err)) from None
    if case["transient"] >= case["duration"]:
        raise DesignError("transient", f"{case['transient']:g} s must be shorter than the "
                                       f"duration {case['duration']:g} s")
    if case["physics"]:
        if kind not in _PHYSICS_VEHICLES:
            raise DesignError("vehicle", f"physics has models of the unicycle and the car, "
                                         f"not of a {kind}")
    else:
        for name in PHYSICS_FACTORS:
            if case[name] != FACTORS[name].default:
                raise DesignError(name, f"{case[name]:g} applies only to physics runs")
    for name in _LIMITS:
        if case[name] is not None and name not in VEHICLES[kind].limit_names:
            own = [n for n in VEHICLES[kind].limit_names if n in _LIMITS]
            raise DesignError(name, f"does not apply to a {kind}; its limits are "
                                    f"{', '.join(own)}")
    return case


def _case(given: Mapping) -> dict:
    case = {name: f.default for name, f in FACTORS.items()}
    case.update(given)
    return _check_case(case)


def _known(names: Iterable[str]) -> None:
    for name in names:
        if name not in FACTORS:
            raise DesignError(name, f"unknown factor; factors are {', '.join(FACTORS)}")


def case_id(case: Mapping) -> str:
    """A stable id of a case: 16 hex digits of the SHA-256 of its non-default factors (as
    canonical JSON: sorted names, numbers as their type's exact value)."""
    given = {k: v for k, v in case.items() if k in FACTORS and v != FACTORS[k].default}
    text = json.dumps(given, sort_keys=True, separators=(",", ":"), allow_nan=False)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


class Grid:
    """The cartesian product of factors' levels.

    Parameters
    ----------
    **factors
        Factor name (see :data:`FACTORS`) to its levels: a sequence, or one value. Factors
        not given keep their default.

    Examples
    --------
    >>> Grid(vehicle=["unicycle", "car"], precision=[0.2, 0.5], seed=range(3)).size
    12
    """

    def __init__(self, **factors) -> None:
        _known(factors)
        self.factors: dict[str, tuple] = {}
        for name, levels in factors.items():
            if isinstance(levels, str) or not isinstance(levels, Iterable):
                levels = (levels,)
            levels = tuple(dict.fromkeys(_coerce(name, v) for v in levels))
            if not levels:
                raise DesignError(name, "has no levels: the grid is empty")
            self.factors[name] = levels

    @property
    def size(self) -> int:
        """Number of cases."""
        return math.prod(len(v) for v in self.factors.values())

    def cases(self) -> list[dict]:
        """Every case, the last factor varying fastest, each checked."""
        names = list(self.factors)
        return [_case(dict(zip(names, values, strict=True)))
                for values in itertools.product(*self.factors.values())]

    def __repr__(self) -> str:
        return f"Grid({', '.join(f'{k}={list(v)!r}' for k, v in self.factors.items())})"


class Cases:
    """An explicit list of cases, each a mapping of factors (the others keep their
    defaults): a design no product or distribution gives.

    Parameters
    ----------
    cases : sequence of mappings
    """

    def __init__(self, cases: Iterable[Mapping]) -> None:
        self._cases = []
        for given in cases:
            if not isinstance(given, Mapping):
                raise DesignError("cases", f"each case is a mapping of factors, got "
                                           f"{given!r}")
            _known(given)
            self._cases.append(_case({k: _coerce(k, v) for k, v in given.items()}))
        if not self._cases:
            raise DesignError("cases", "no cases: the design is empty")

    @property
    def size(self) -> int:
        return len(self._cases)

    def cases(self) -> list[dict]:
        return [dict(c) for c in self._cases]


@dataclass(frozen=True)
class Uniform:
    """A number drawn uniformly from [low, high]."""

    low: float
    high: float

    def draw(self, rng: np.random.Generator, n: int) -> np.ndarray:
        return rng.uniform(self.low, self.high, n)


@dataclass(frozen=True)
class LogUniform:
    """A positive number whose logarithm is uniform on [log low, log high]."""

    low: float
    high: float

    def draw(self, rng: np.random.Generator, n: int) -> np.ndarray:
        return np.exp(rng.uniform(math.log(self.low), math.log(self.high), n))


class MonteCarlo:
    """n cases drawn at random: each factor fixed, a uniform choice among levels, or a
    :class:`Uniform` or :class:`LogUniform` number.

    Parameters
    ----------
    samples : int
        Number of cases.
    seed : int
        Seed of the draws; the same seed gives the same cases. Unless ``seed`` is a factor
        given, each case's own seed (its initial offset and noise) is drawn too.
    **factors
        Factor name to a value, a sequence of levels, or a distribution.
    """

    def __init__(self, samples: int, seed: int = 0, **factors) -> None:
        if isinstance(samples, bool) or not float(samples).is_integer() or samples < 1:
            raise DesignError("samples", f"must be a whole number >= 1, got {samples!r}")
        self.samples, self.seed = int(samples), _coerce("seed", seed)
        _known(factors)
        self.factors: dict[str, object] = {}
        for name, spec in factors.items():
            if isinstance(spec, Uniform | LogUniform):
                if FACTORS[name].kind is not float:
                    raise DesignError(name, "is not a number: give levels to choose from")
                low, high = _coerce(name, spec.low), _coerce(name, spec.high)
                if not low < high or (isinstance(spec, LogUniform) and low <= 0):
                    lowest = "0 < " if isinstance(spec, LogUniform) else ""
                    raise DesignError(name, f"needs {lowest}low < high, got {spec.low!r}, "
                                            f"{spec.high!r}")
                self.factors[name] = type(spec)(low, high)
            elif isinstance(spec, str) or not isinstance(spec, Iterable):
                self.factors[name] = (_coerce(name, spec),)
            else:
                levels = tuple(_coerce(name, v) for v in spec)
                if not levels:
                    raise DesignError(name, "has no levels: the design is empty")
                self.factors[name] = levels

    @property
    def size(self) -> int:
        return self.samples

    def cases(self) -> list[dict]:
        """The samples, drawn factor by factor in :data:`FACTORS` order (vectorised)."""
        rng = np.random.default_rng(self.seed)
        n = self.samples
        columns = {}
        for name in FACTORS:
            spec = self.factors.get(name)
            if spec is None:
                if name == "seed":
                    columns[name] = rng.integers(0, 2**31, n).tolist()
                continue
            if isinstance(spec, tuple):
                columns[name] = [spec[i] for i in rng.integers(0, len(spec), n)]
            else:
                columns[name] = [_coerce(name, v) for v in spec.draw(rng, n)]
        return [_case({k: v[i] for k, v in columns.items()}) for i in range(n)]

    def __repr__(self) -> str:
        return f"MonteCarlo(samples={self.samples}, seed={self.seed}, {self.factors!r})"


def load_design(path: str | PathLike) -> Grid | MonteCarlo:
    """A design from YAML: ``factors:`` (name: value or list; with ``samples:``, also
    ``{uniform: [low, high]}`` or ``{loguniform: [low, high]}``), optional ``samples:`` (a
    Monte-Carlo design of that many cases) and ``seed:`` (its draws' seed)."""
    import yaml

    path = Path(path)
    try:
        data = yaml.safe_load(path.read_text())
    except OSError as err:
        raise InputFileError(f"design file {path}: {err.strerror or err}") from None
    except yaml.YAMLError as err:
        raise InputFileError(f"design file {path} is not valid YAML: "
                             f"{str(err).splitlines()[0]}") from None
    if not isinstance(data, dict) or not isinstance(data.get("factors", {}), dict):
        raise InputFileError(f"design file {path} must be a mapping with 'factors:'")
    extra = sorted(set(data) - {"factors", "samples", "seed"})
    if extra:
        raise InputFileError(f"design file {path}: unknown key {extra[0]!r}; keys are "
                             f"factors, samples, seed")
    factors = dict(data.get("factors") or {})
    if "samples" not in data:
        if "seed" in data:
            raise InputFileError(f"design file {path}: 'seed' is the seed of a Monte-Carlo "
                                 f"design's draws; it needs 'samples'")
        return Grid(**factors)
    for name, spec in factors.items():
        if isinstance(spec, dict):
            laws = {"uniform": Uniform, "loguniform": LogUniform}
            law, bounds = next(iter(spec.items())) if len(spec) == 1 else (None, None)
            if law not in laws or not isinstance(bounds, list) or len(bounds) != 2:
                raise DesignError(name, f"a distribution is {{uniform: [low, high]}} or "
                                        f"{{loguniform: [low, high]}}, got {spec!r}")
            factors[name] = laws[law](*bounds)
    return MonteCarlo(data["samples"], data.get("seed", 0), **factors)
