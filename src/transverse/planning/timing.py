"""From a collision-free path to a timed reference motion (the plan of section 6), within a
vehicle's limits.

**The curve.** A polyline's corners are rounded by turns tangent to both neighbouring
segments, as large as ``corner_radius`` allows without leaving the free space (each turn is
checked against the inflated obstacles and shrunk until it is clear). A turn is a
clothoid-arc-clothoid: the curvature ramps linearly from 0 to its peak over the first
``transition`` share of the turn's length, holds, and ramps back to 0, so the curvature is
continuous along the whole curve (a circular arc's jump of curvature would ask for a jump of
the turn rate, i.e. an infinite wheel acceleration or steering rate). A turn is sized by its
tangent length t, that of the circular arc of radius r it replaces, t = r tan(|phi| / 2):
the same tangent points, so a path of lines and arcs (a Dubins path, :func:`dubins_path`)
keeps its geometry up to the transitions (a few millimetres), and the peak curvature is
about 1 / ((1 - transition) r). Lines and arcs are exact; a clothoid's points are a
12-point Gauss-Legendre integral of its tangent (exact to rounding for the turns used).

**The timing.** The usual forward-backward pass over arc length: the speed is at most
``speed``, it starts and ends at rest, and each grid cell has its own speed cap and
acceleration bound, from ``lateral_accel`` and, given a vehicle, from ``share`` of each of
its limits (:class:`PlanLimits`): its speed and acceleration; a unicycle's turn rate
|kappa| v and turn acceleration |kappa' v^2 + kappa a|; a differential drive's wheels
v (1 + |kappa| track / 2) and their accelerations; a car's steering rate
L |kappa'| v / (1 + (L kappa)^2). The rest of each limit is the tracker's: its tube moves
the vehicle about the reference, and its feedback needs room. Between grid points v^2 is
linear in s (constant acceleration), so s(t) is piecewise quadratic and the velocity is the
exact derivative of the pose.

The heading is the tangent (``heading="tangent"``) or any fixed angle: a reference need not
be admissible for the vehicle, and the transverse tracker follows it anyway (within its
limits, only where the tube can carry it: :meth:`TransverseTracker.feasibility`). The
reference first turns on the spot from the start heading to its travelling heading and, at
the goal, to the goal heading (quintic smoothsteps within the turn-rate and turn-acceleration
shares), then holds still so the tracker can settle.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
import shapely

from .._validate import positive
from ..errors import ParameterError
from ..references import Reference

__all__ = ["LIMIT_SHARE", "TRANSITION", "PlanLimits", "RoundedPath", "dubins_path",
           "round_corners", "time_path", "timed_reference"]

_GRID = 0.01  # m: arc-length step of the speed profile

#: share of each turn's length over which the curvature ramps up (and down again)
TRANSITION = 0.15

#: share of each of the vehicle's limits the timed plan itself may use; the tracker's tube
#: and feedback have the rest
LIMIT_SHARE = 0.5

#: a car's plan steers at most this share of ``share`` of its steering rate: on a turn's
#: entry and exit the tube's angles swing to a new rest, and the faster the curvature
#: changes the further the car strays (measured on the maze's Dubins plan at 1 m/s and
#: 100 Hz, the car's largest error after 5 s: 0.194 m at 0.5 rad/s, 0.199 m at 1 rad/s, off
#: its chart at 2 rad/s)
STEER_RATE_SHARE = 0.5

#: Gauss-Legendre nodes and weights on [-1, 1] for a clothoid's points
_GL_X, _GL_W = np.polynomial.legendre.leggauss(12)

#: a Dubins turn that leaves the free space has its transition halved at most this often
TRANSITION_HALVINGS = 2

#: a turn larger than this is split into equal turns (a corner turns by less than pi)
_LARGEST_TURN = math.pi / 2

#: quintic smoothstep: peak rate and peak second derivative over the mean rate
_SMOOTHSTEP_RATE, _SMOOTHSTEP_ACCEL = 1.875, 10 / math.sqrt(3)


@dataclass(frozen=True)
class RoundedPath:
    """Lines, clothoids and arcs: piece i runs over s in [starts[i], starts[i] + lengths[i]],
    with curvature kappa(u) = curvatures[i] + curvature_rates[i] u, u = s - starts[i].

    Attributes
    ----------
    starts, lengths : (k,) arrays
        Arc length at the start of each piece and its length.
    points : (k, 2) array
        Each piece's start point.
    headings : (k,) array
        The tangent's angle at the start of each piece (unwrapped along the path).
    curvatures : (k,) array
        The curvature at the start of each piece (positive: turning left).
    curvature_rates : (k,) array
        d kappa / ds along each piece: 0 for a line or an arc.
    radii : (m,) array
        Per turn, the radius of the circular arc with the same tangent points (0: a corner
        kept sharp, which only happens for a corner too tight to round inside the free
        space, or a U-turn).
    """

    starts: np.ndarray
    lengths: np.ndarray
    points: np.ndarray
    headings: np.ndarray
    curvatures: np.ndarray
    curvature_rates: np.ndarray
    radii: np.ndarray

    @property
    def length(self) -> float:
        return float(self.starts[-1] + self.lengths[-1])

    def piece(self, s) -> np.ndarray:
        """Index of the piece holding arc length(s) s."""
        s = np.clip(np.asarray(s, dtype=float), 0.0, self.length)
        return np.clip(np.searchsorted(self.starts, s, side="right") - 1, 0,
                       len(self.starts) - 1)

    def evaluate(self, s):
        """Point (..., 2), tangent angle (...) and curvature (...) at arc length(s) s."""
        s = np.clip(np.asarray(s, dtype=float), 0.0, self.length)
        i = self.piece(s)
        u = s - self.starts[i]
        k0, k1 = self.curvatures[i], self.curvature_rates[i]
        point, h = _advance(self.points[i], self.headings[i], k0, k1, u)
        return point, h, k0 + k1 * u

    def curvature_rate(self, s) -> np.ndarray:
        """d kappa / ds at arc length(s) s (that of the piece holding s)."""
        return self.curvature_rates[self.piece(s)]

    def polyline(self, spacing: float = 0.02) -> np.ndarray:
        """Points every ``spacing`` metres (and the end), (k, 2)."""
        s = np.append(np.arange(0.0, self.length, spacing), self.length)
        return self.evaluate(s)[0]

    @property
    def peak_curvature(self) -> float:
        """The largest |kappa| along the path (1/m)."""
        ends = np.abs(np.concatenate([self.curvatures,
                                      self.curvatures + self.curvature_rates * self.lengths]))
        return float(ends.max(initial=0.0))


def _advance(p0, h0, k0, k1, u):
    """Point (..., 2) and heading (...) at distance u along a piece from point p0 (..., 2),
    heading h0, curvature k0 + k1 u: closed forms for a line and an arc, Gauss-Legendre for
    a clothoid. All arguments broadcast."""
    p0 = np.asarray(p0, dtype=float)
    shape = np.broadcast_shapes(p0.shape[:-1], *(np.shape(a) for a in (h0, k0, k1, u)))
    p0 = np.broadcast_to(p0, (*shape, 2)).reshape(-1, 2)
    h0, k0, k1, u = (np.broadcast_to(np.asarray(a, dtype=float), shape).reshape(-1)
                     for a in (h0, k0, k1, u))
    h = h0 + k0 * u + 0.5 * k1 * u**2
    straight = (k0 == 0) & (k1 == 0)
    arc = (k0 != 0) & (k1 == 0)
    out = np.empty_like(p0)
    line_dir = np.stack([np.cos(h0), np.sin(h0)], axis=-1)
    out[straight] = p0[straight] + u[straight, None] * line_dir[straight]
    if arc.any():
        ka = k0[arc]
        out[arc] = p0[arc] + np.stack([np.sin(h[arc]) - np.sin(h0[arc]),
                                       np.cos(h0[arc]) - np.cos(h[arc])], axis=-1) / ka[:, None]
    spiral = k1 != 0
    if spiral.any():
        us, hs, ks0, ks1 = u[spiral], h0[spiral], k0[spiral], k1[spiral]
        w = 0.5 * us[:, None] * (_GL_X + 1.0)  # (n, 12) nodes on [0, u]
        phase = hs[:, None] + ks0[:, None] * w + 0.5 * ks1[:, None] * w**2
        weight = 0.5 * us[:, None] * _GL_W
        out[spiral] = p0[spiral] + np.stack([np.sum(weight * np.cos(phase), axis=-1),
                                             np.sum(weight * np.sin(phase), axis=-1)], axis=-1)
    return out.reshape(*shape, 2), h.reshape(shape)


@lru_cache(maxsize=1024)
def _unit_tangent(phi: float, transition: float) -> float:
    """Tangent length of the turn by phi in (0, pi) of unit length (see :func:`_turn`)."""
    _, end = _unit_pieces(phi, transition)
    return float(end[1] / math.sin(phi))


@lru_cache(maxsize=1024)
def _unit_pieces(phi: float, transition: float):
    """The turn by phi > 0 of unit length from (0, 0) heading 0: (pieces, end point), each
    piece (length, k0, k1)."""
    peak = phi / (1.0 - transition)
    lc = transition
    pieces = []
    if lc > 0:
        pieces.append((lc, 0.0, peak / lc))
    if 1 - 2 * lc > 0:
        pieces.append((1.0 - 2 * lc, peak, 0.0))
    if lc > 0:
        pieces.append((lc, peak, -peak / lc))
    p, h = np.zeros(2), 0.0
    for length, k0, k1 in pieces:
        p, h = _advance(p, h, k0, k1, length)
        h = float(h)
    return tuple(pieces), p


def _curvature_rate(phi: float, tangent: float, transition: float) -> float:
    """|kappa'| on the transitions of a turn by phi with this tangent length."""
    D = _unit_tangent(abs(phi), transition)
    return abs(phi) * D * D / (transition * (1.0 - transition) * tangent * tangent)


def _turn(p_in, heading: float, turn: float, tangent: float, transition: float):
    """The pieces (length, point, heading, k0, k1) of the turn by ``turn`` (signed, |turn|
    in (0, pi)) tangent to the incoming line at ``p_in`` with tangent length ``tangent``."""
    phi, side = abs(turn), math.copysign(1.0, turn)
    scale = tangent / _unit_tangent(phi, transition)  # the turn's length
    unit, _ = _unit_pieces(phi, transition)
    out = []
    p, h = np.asarray(p_in, dtype=float), float(heading)
    for length, k0, k1 in unit:
        piece = (length * scale, p, h, side * k0 / scale, side * k1 / scale**2)
        out.append(piece)
        p, h = _advance(p, h, piece[3], piece[4], piece[0])
        h = float(h)
    return out


def _turn_points(p_in, heading, turn, tangent, transition, n: int = 64) -> np.ndarray:
    """n points along a turn (for the free-space check)."""
    pts = []
    for length, p, h, k0, k1 in _turn(p_in, heading, turn, tangent, transition):
        u = np.linspace(0.0, length, n // 3 + 2)
        pts.append(_advance(p, h, k0, k1, u)[0])
    return np.concatenate(pts)


def _check_transition(transition) -> float:
    try:
        c = float(transition)
    except (TypeError, ValueError):
        raise ParameterError(f"transition must be a number in [0, 0.5], got {transition!r}"
                             ) from None
    if not 0.0 <= c <= 0.5:
        raise ParameterError(f"transition must be in [0, 0.5], got {transition!r}")
    return c


def round_corners(waypoints, corner_radius: float, free=None,
                  transition: float = TRANSITION) -> RoundedPath:
    """Round the corners of a polyline with turns of arc radius up to ``corner_radius``.

    Parameters
    ----------
    waypoints : (k, 2) array
        At least two distinct points; repeated points are dropped.
    corner_radius : float
        The largest radius of the arc a turn replaces, metres. A turn also never uses more
        than half of either neighbouring segment.
    free : shapely geometry, optional
        The free space the curve must stay in (the inflated map's). A turn that leaves it is
        shrunk by halves; after 12 halvings the corner is kept sharp.
    transition : float
        Share of a turn's length over which its curvature ramps (0: circular arcs).
    """
    pts = np.asarray(waypoints, dtype=float)
    if pts.ndim != 2 or pts.shape[1] != 2:
        raise ParameterError(f"waypoints must be (k, 2), got shape {pts.shape}")
    keep = np.append(True, np.linalg.norm(np.diff(pts, axis=0), axis=1) > 1e-12)
    pts = pts[keep]
    if len(pts) < 2:
        raise ParameterError("a path needs two distinct waypoints")
    if not np.all(np.isfinite(pts)):
        raise ParameterError("waypoints must be finite")
    corner_radius = positive(corner_radius, "corner_radius")
    transition = _check_transition(transition)
    # a vertex where the path does not turn is no corner (planners leave such vertices)
    d = np.diff(pts, axis=0)
    cross = d[:-1, 0] * d[1:, 1] - d[:-1, 1] * d[1:, 0]
    bend = np.abs(cross) > 1e-9 * np.linalg.norm(d[:-1], axis=1) * np.linalg.norm(d[1:], axis=1)
    backwards = np.einsum("ij,ij->i", d[:-1], d[1:]) < 0
    pts = pts[np.r_[True, bend | backwards, True]]
    seg = np.diff(pts, axis=0)
    seg_len = np.linalg.norm(seg, axis=1)
    direction = np.arctan2(seg[:, 1], seg[:, 0])
    turn = (direction[1:] - direction[:-1] + np.pi) % (2 * np.pi) - np.pi
    # tangent length of an arc of radius r at a corner turning by phi: r tan(|phi| / 2)
    half = np.tan(np.abs(turn) / 2)
    room = 0.5 * np.minimum(seg_len[:-1], seg_len[1:])
    radii = np.where(half > 1e-12, np.minimum(corner_radius, room / np.maximum(half, 1e-300)),
                     0.0)
    radii = np.where(np.abs(turn) > np.pi - 1e-6, 0.0, radii)  # a U-turn cannot be rounded
    if free is not None:
        shapely.prepare(free)
        for j in range(len(radii)):  # per corner: a handful of corners, not a state loop
            for _ in range(12):
                if radii[j] == 0:
                    break
                t = radii[j] * half[j]
                p_in = pts[j + 1] - t * np.array([math.cos(direction[j]),
                                                  math.sin(direction[j])])
                line = shapely.LineString(np.vstack([
                    pts[j], _turn_points(p_in, direction[j], turn[j], t, transition),
                    pts[j + 2]]))
                if free.covers(line):
                    break
                radii[j] /= 2
            else:
                radii[j] = 0.0
    return _pieces(pts, radii * half, transition, radii)


def _pieces(pts, tangents, transition, radii) -> RoundedPath:
    """The path along the polyline ``pts`` with a turn of tangent length ``tangents[j]`` at
    each interior vertex j + 1 (0: kept sharp); ``transition`` one share, or one per turn."""
    transition = np.broadcast_to(np.asarray(transition, dtype=float), np.shape(tangents))
    seg = np.diff(pts, axis=0)
    seg_len = np.linalg.norm(seg, axis=1)
    direction = np.arctan2(seg[:, 1], seg[:, 0])
    turn = (direction[1:] - direction[:-1] + np.pi) % (2 * np.pi) - np.pi
    # unwrapped headings of the segments, so the tangent angle is continuous along the path
    heading = direction[0] + np.concatenate([[0.0], np.cumsum(turn)])
    cut = np.zeros((len(seg_len), 2))  # length of each segment taken by the turns at its ends
    cut[:-1, 1] = tangents
    cut[1:, 0] = tangents
    rows = []  # (length, point, heading, k0, k1)
    for i in range(len(seg_len)):
        length = seg_len[i] - cut[i, 0] - cut[i, 1]
        u = np.array([math.cos(direction[i]), math.sin(direction[i])])
        if length > 1e-12:
            rows.append((length, pts[i] + cut[i, 0] * u, heading[i], 0.0, 0.0))
        if i < len(tangents) and tangents[i] > 0:
            p_in = pts[i + 1] - tangents[i] * u
            rows.extend(_turn(p_in, heading[i], turn[i], tangents[i], float(transition[i])))
    if not rows:  # a polyline shorter than rounding: one line
        rows.append((float(seg_len.sum()), pts[0], heading[0], 0.0, 0.0))
    lengths = np.array([r[0] for r in rows])
    return RoundedPath(np.concatenate([[0.0], np.cumsum(lengths)[:-1]]), lengths,
                       np.array([r[1] for r in rows]), np.array([r[2] for r in rows]),
                       np.array([r[3] for r in rows]), np.array([r[4] for r in rows]),
                       np.asarray(radii, dtype=float))


# --- Dubins paths ---------------------------------------------------------------------------


def _mod2pi(a: float) -> float:
    return a % (2 * math.pi)


#: words whose squared middle length or arc cosine is this far past its domain are kept
#: (a straight of length 0 between two turns is a rounding unit from either side)
_TIE = 1e-9


def _dubins_words(alpha: float, beta: float, d: float):
    """The six Dubins words from heading alpha to beta over distance d (unit radius, the
    line between the two points along +x): (word, (t, p, q)) where each exists."""
    sa, sb, ca, cb = math.sin(alpha), math.sin(beta), math.cos(alpha), math.cos(beta)
    cab = math.cos(alpha - beta)
    out = []
    p2 = 2 + d * d - 2 * cab + 2 * d * (sa - sb)
    if p2 >= -_TIE:
        tmp = math.atan2(cb - ca, d + sa - sb)
        out.append(("LSL", (_mod2pi(-alpha + tmp), math.sqrt(max(p2, 0.0)), _mod2pi(beta - tmp))))
    p2 = 2 + d * d - 2 * cab + 2 * d * (sb - sa)
    if p2 >= -_TIE:
        tmp = math.atan2(ca - cb, d - sa + sb)
        out.append(("RSR", (_mod2pi(alpha - tmp), math.sqrt(max(p2, 0.0)), _mod2pi(-beta + tmp))))
    p2 = -2 + d * d + 2 * cab + 2 * d * (sa + sb)
    if p2 >= -_TIE:
        p = math.sqrt(max(p2, 0.0))
        tmp = math.atan2(-ca - cb, d + sa + sb) - math.atan2(-2.0, p)
        out.append(("LSR", (_mod2pi(-alpha + tmp), p, _mod2pi(-beta + tmp))))
    p2 = -2 + d * d + 2 * cab - 2 * d * (sa + sb)
    if p2 >= -_TIE:
        p = math.sqrt(max(p2, 0.0))
        tmp = math.atan2(ca + cb, d - sa - sb) - math.atan2(2.0, p)
        out.append(("RSL", (_mod2pi(alpha - tmp), p, _mod2pi(beta - tmp))))
    tmp = (6 - d * d + 2 * cab + 2 * d * (sa - sb)) / 8
    if abs(tmp) <= 1 + _TIE:
        p = _mod2pi(2 * math.pi - math.acos(min(1.0, max(-1.0, tmp))))
        t = _mod2pi(alpha - math.atan2(ca - cb, d - sa + sb) + p / 2)
        out.append(("RLR", (t, p, _mod2pi(alpha - beta - t + p))))
    tmp = (6 - d * d + 2 * cab + 2 * d * (sb - sa)) / 8
    if abs(tmp) <= 1 + _TIE:
        p = _mod2pi(2 * math.pi - math.acos(min(1.0, max(-1.0, tmp))))
        t = _mod2pi(-alpha - math.atan2(ca - cb, d + sa - sb) + p / 2)
        out.append(("LRL", (t, p, _mod2pi(beta - alpha - t + p))))
    return out


def _walk(q, segments, radius):
    """The pose after ``segments`` [(kind, value)] from q: a line 'S' of that length, a turn
    'T' by that signed angle on a circle of ``radius``."""
    x, y, h = q
    for kind, value in segments:
        if kind == "S":
            x, y = x + value * math.cos(h), y + value * math.sin(h)
        else:
            r = math.copysign(radius, value)
            x += r * (math.sin(h + value) - math.sin(h))
            y += r * (math.cos(h) - math.cos(h + value))
            h += value
    return x, y, h


def _dubins(q0, q1, radius: float):
    """The shortest Dubins path from pose q0 to q1 (circles of ``radius``): a list of
    ('S', length) and ('T', signed angle), each word checked by walking it to q1."""
    dx, dy = q1[0] - q0[0], q1[1] - q0[1]
    theta = math.atan2(dy, dx)
    d = math.hypot(dx, dy) / radius
    alpha, beta = _mod2pi(q0[2] - theta), _mod2pi(q1[2] - theta)
    best, best_len = None, math.inf
    for word, lengths in _dubins_words(alpha, beta, d):
        segs = []
        for letter, value in zip(word, lengths, strict=True):
            segs.append(("S", value * radius) if letter == "S"
                        else ("T", value if letter == "L" else -value))
        x, y, h = _walk(q0, segs, radius)
        miss = math.hypot(x - q1[0], y - q1[1]) + abs(
            (h - q1[2] + math.pi) % (2 * math.pi) - math.pi) * radius
        total = sum(abs(v) * (1 if k == "S" else radius) for k, v in segs)
        if miss <= 1e-6 * max(1.0, radius, d * radius) and total < best_len:
            best, best_len = segs, total
    if best is None:
        raise ParameterError(f"no Dubins path from {tuple(q0)} to {tuple(q1)} (radius "
                             f"{radius:g})")
    return best


def dubins_path(states, radius: float, transition: float = TRANSITION, free=None
                ) -> RoundedPath:
    """The curvature-continuous path along the shortest Dubins curves joining ``states``.

    Each Dubins arc (turns of up to pi/2; a longer one is split in equal turns) becomes a
    turn of :func:`round_corners` with the same tangent points, so the path keeps the
    planner's geometry up to the transitions; its peak curvature is about
    1 / ((1 - transition) radius). A transition bends the turn off the arc towards its
    corner (by ~4.7 % of the radius for a quarter turn at 0.15): where ``free`` is given
    and a turn leaves it, that turn's transition is halved, at most TRANSITION_HALVINGS
    times (~1.2 % at 0.15 / 4).

    Parameters
    ----------
    states : (k, 3) array
        Poses (x, y, theta), e.g. :attr:`NonholonomicPlan.waypoints`.
    radius : float
        The Dubins curves' turning radius, metres.
    transition : float
        As in :func:`round_corners`.
    free : shapely geometry, optional
        The free space the turns must stay in.
    """
    states = np.asarray(states, dtype=float)
    if states.ndim != 2 or states.shape[1] != 3 or len(states) < 2:
        raise ParameterError(f"states must be (k >= 2, 3) poses, got shape {states.shape}")
    radius = positive(radius, "radius")
    transition = _check_transition(transition)
    segs = []
    for a, b in itertools.pairwise(states):
        segs.extend(_dubins(tuple(a), tuple(b), radius))
    merged = []  # consecutive lines joined, consecutive turns the same way joined
    for kind, value in segs:
        if abs(value) <= 1e-12 * (1.0 if kind == "T" else radius):
            continue
        if merged and merged[-1][0] == kind and (kind == "S" or merged[-1][1] * value > 0):
            merged[-1] = (kind, merged[-1][1] + value)
        else:
            merged.append((kind, value))
    pts = [states[0, :2].copy()]
    vertices, tangents, turns, headings = [], [], [], []
    room = []  # per turn: what the straight before it and the one after it may give (m)
    last = None  # the length of the straight just walked (None after a turn)
    x, y, h = states[0]
    for kind, value in merged:
        if kind == "S":
            x, y = x + value * math.cos(h), y + value * math.sin(h)
            last = value
            continue
        parts = max(1, math.ceil(abs(value) / _LARGEST_TURN - 1e-9))
        for _ in range(parts):
            if room and last is not None:
                room[-1][1] = last / 2  # a straight between two turns: half to each
            before = 0.0 if last is None else (last / 2 if room else last)
            phi = value / parts
            t = radius * math.tan(abs(phi) / 2)
            vx, vy = x + t * math.cos(h), y + t * math.sin(h)
            vertices.append(np.array([vx, vy]))
            headings.append(h)
            tangents.append(t)
            turns.append(phi)
            room.append([before, 0.0])
            last = None
            h += phi
            x, y = vx + t * math.cos(h), vy + t * math.sin(h)
    if room and last is not None:
        room[-1][1] = last  # the path's last straight has no turn after it
    end = np.array([x, y])
    if np.hypot(*(end - states[-1, :2])) > 1e-6 * max(1.0, radius):
        raise ParameterError("the Dubins curves do not reach the last state")  # a bug guard
    pts.extend(vertices)
    pts.append(states[-1, :2].copy())
    tangents = np.array(tangents)
    shares = np.full(len(tangents), transition)
    # A small turn keeps its vertex but takes more of its straights, up to the tangent
    # length at which its curvature changes no faster than a quarter turn's: the curvature
    # rate of a turn by phi of tangent length t is phi D^2 / (c (1 - c) t^2).
    if transition > 0 and len(tangents):
        quarter = _curvature_rate(math.pi / 2, radius * math.tan(math.pi / 4), transition)
        for j, phi in enumerate(turns):
            D = _unit_tangent(abs(phi), transition)
            want = D * math.sqrt(abs(phi) / (transition * (1 - transition) * quarter))
            tangents[j] += max(0.0, min(want - tangents[j], *room[j]))
    if free is not None:
        shapely.prepare(free)
        base = np.array([radius * math.tan(abs(phi) / 2) for phi in turns])
        for j, (vertex, heading, phi) in enumerate(zip(vertices, headings, turns,
                                                       strict=True)):
            u = np.array([math.cos(heading), math.sin(heading)])
            for _ in range(TRANSITION_HALVINGS + 2):
                line = shapely.LineString(_turn_points(vertex - tangents[j] * u, heading, phi,
                                                       tangents[j], shares[j]))
                if free.covers(line):
                    break
                if tangents[j] > base[j]:
                    tangents[j] = base[j]  # the Dubins arc's own tangent points first
                elif shares[j] > transition / 2**TRANSITION_HALVINGS:
                    shares[j] /= 2
                else:
                    break
    return _pieces(np.array(pts), tangents, shares,
                   tangents / np.tan(np.abs(np.array(turns)) / 2) if len(turns) else
                   np.zeros(0))


# --- the timing -----------------------------------------------------------------------------


@dataclass(frozen=True)
class PlanLimits:
    """What the timed plan may ask of a vehicle (None: no such limit): each a ``share`` of
    the vehicle's limit (:meth:`from_vehicle`).

    Attributes
    ----------
    speed, accel : float
        |v| (m/s) and |v'| (m/s^2).
    turn_rate, turn_accel : float
        |omega| (rad/s), |omega'| (rad/s^2) of a unicycle.
    wheel_speed, wheel_accel, half_track : float
        A differential drive's |v +- omega half_track| (m/s) and its rate (m/s^2).
    steer_rate, wheelbase : float
        A car's |steer'| (rad/s; STEER_RATE_SHARE of the share) and wheelbase L (m).
    turns_on_the_spot : bool
        Whether the vehicle can carry a turn on the spot (a unicycle; a car cannot).
    """

    speed: float | None = None
    accel: float | None = None
    turn_rate: float | None = None
    turn_accel: float | None = None
    wheel_speed: float | None = None
    wheel_accel: float | None = None
    half_track: float | None = None
    steer_rate: float | None = None
    wheelbase: float | None = None
    turns_on_the_spot: bool = True

    @classmethod
    def from_vehicle(cls, vehicle, share: float = LIMIT_SHARE) -> PlanLimits:
        """``share`` of the vehicle's limits (its tractor's: a train's tracked body moves
        slower than its tractor on a turn)."""
        share = positive(share, "share")
        lim = vehicle.limits

        def part(value):
            return None if value is None else share * value

        steers = "steer" in vehicle.config_names
        return cls(speed=part(lim.max_speed), accel=part(lim.max_accel),
                   turn_rate=part(lim.max_turn_rate), turn_accel=part(lim.max_turn_accel),
                   wheel_speed=part(lim.max_wheel_speed),
                   wheel_accel=part(lim.max_wheel_accel),
                   half_track=None if lim.wheel_track is None else lim.wheel_track / 2,
                   steer_rate=(STEER_RATE_SHARE * part(lim.max_steer_rate)
                               if steers and lim.max_steer_rate is not None else None),
                   wheelbase=getattr(vehicle, "wheelbase", None) if steers else None,
                   turns_on_the_spot=not steers)


def _cell_caps(kmax, krate, speed, accel, lateral_accel, limits: PlanLimits | None):
    """Per grid cell: the largest speed and acceleration within the limits, given the
    cell's largest |kappa| and its |kappa'|. A limit on a rate that involves both v^2 kappa'
    and a kappa (turn and wheel accelerations) gives half of itself to each."""
    vcap = np.full(kmax.shape, float(speed))
    acap = np.full(kmax.shape, float(accel))
    with np.errstate(divide="ignore"):
        vcap = np.minimum(vcap, np.sqrt(lateral_accel / kmax))
        if limits is None:
            return vcap, acap
        if limits.speed is not None:
            vcap = np.minimum(vcap, limits.speed)
        if limits.accel is not None:
            acap = np.minimum(acap, limits.accel)
        if limits.turn_rate is not None:
            vcap = np.minimum(vcap, limits.turn_rate / kmax)
        if limits.turn_accel is not None:
            vcap = np.minimum(vcap, np.sqrt(0.5 * limits.turn_accel / krate))
            acap = np.minimum(acap, 0.5 * limits.turn_accel / kmax)
        if limits.wheel_speed is not None:
            vcap = np.minimum(vcap, limits.wheel_speed / (1 + kmax * limits.half_track))
        if limits.wheel_accel is not None:
            d = limits.half_track
            vcap = np.minimum(vcap, np.sqrt(0.5 * limits.wheel_accel / (krate * d)))
            acap = np.minimum(acap, 0.5 * limits.wheel_accel / (1 + kmax * d))
        if limits.steer_rate is not None and limits.wheelbase is not None:
            # steer = atan(L kappa): steer' = L kappa' v / (1 + (L kappa)^2) <= L kappa' v
            vcap = np.minimum(vcap, limits.steer_rate / (limits.wheelbase * krate))
    return vcap, acap


def _speed_profile(path: RoundedPath, speed, accel, lateral_accel, limits=None):
    """Grid s_i and speeds v_i: the largest profile within the limits, at rest at both ends.

    The grid includes every piece's ends, so each cell lies in one piece and gets that
    piece's caps, taken at the cell's largest |kappa|; v^2 is linear over a cell, so capping
    both its ends caps the whole cell.
    """
    n = max(3, math.ceil(path.length / _GRID) + 1)
    ends = np.clip(np.concatenate([path.starts, path.starts + path.lengths]), 0, path.length)
    s = np.unique(np.concatenate([np.linspace(0.0, path.length, n), ends]))
    mid = (s[1:] + s[:-1]) / 2
    i = path.piece(mid)
    k0, k1 = path.curvatures[i], path.curvature_rates[i]
    ka = np.abs(k0 + k1 * (s[:-1] - path.starts[i]))
    kb = np.abs(k0 + k1 * (s[1:] - path.starts[i]))
    vcap, acap = _cell_caps(np.maximum(ka, kb), np.abs(k1), speed, accel, lateral_accel,
                            limits)
    cap2 = np.minimum(np.r_[np.inf, vcap], np.r_[vcap, np.inf]) ** 2
    cap2[0] = cap2[-1] = 0.0
    # a corner left sharp is passed at rest (the tangent turns there at once)
    sharp = _sharp_corners(path)
    cap2[np.clip(np.searchsorted(s, sharp), 0, len(s) - 1)] = 0.0
    # With R_i = sum_{j<i} 2 a_j ds_j, the forward pass v2_i = min(cap2_i, v2_{i-1} +
    # R_i - R_{i-1}) is R_i + min_{j<=i} (cap2_j - R_j), a running minimum; the backward
    # pass likewise.
    ramp = np.concatenate([[0.0], np.cumsum(2 * acap * np.diff(s))])
    forward = ramp + np.minimum.accumulate(cap2 - ramp)
    v2 = -ramp + np.minimum.accumulate((forward + ramp)[::-1])[::-1]
    return s, np.sqrt(np.maximum(v2, 0.0))


def _sharp_corners(path: RoundedPath) -> np.ndarray:
    """Arc lengths where the tangent jumps (a corner kept sharp)."""
    if len(path.starts) < 2:
        return np.zeros(0)
    end_heading = (path.headings[:-1] + path.curvatures[:-1] * path.lengths[:-1]
                   + 0.5 * path.curvature_rates[:-1] * path.lengths[:-1] ** 2)
    jump = np.abs(path.headings[1:] - end_heading) > 1e-9
    return path.starts[1:][jump]


def _smoothstep(u):
    """Quintic 0 -> 1 on [0, 1] with zero first and second derivatives at the ends."""
    u = np.clip(u, 0.0, 1.0)
    return u**3 * (10 - 15 * u + 6 * u**2), 30 * u**2 * (1 - u) ** 2


def _turn_time(angle: float, turn_rate: float, limits: PlanLimits | None) -> float:
    """Seconds a quintic smoothstep turn on the spot by ``angle`` takes within the limits."""
    angle = abs(angle)
    if angle <= 1e-12:
        return 0.0
    rate, accel = turn_rate, math.inf
    if limits is not None:
        if limits.turn_rate is not None:
            rate = min(rate, limits.turn_rate)
        if limits.wheel_speed is not None:
            rate = min(rate, limits.wheel_speed / limits.half_track)
        if limits.turn_accel is not None:
            accel = min(accel, limits.turn_accel)
        if limits.wheel_accel is not None:
            accel = min(accel, limits.wheel_accel / limits.half_track)
    return max(_SMOOTHSTEP_RATE * angle / rate, math.sqrt(_SMOOTHSTEP_ACCEL * angle / accel))


def time_path(path: RoundedPath, *, speed: float = 0.5, accel: float = 0.5,
              lateral_accel: float = 0.5, turn_rate: float = 0.8,
              start_heading: float | None = None, goal_heading: float | None = None,
              heading="tangent", hold: float = 3.0, limits: PlanLimits | None = None,
              name: str = "plan") -> Reference:
    """A finite reference along ``path``: turn, travel, turn, hold (see the module's notes).

    Parameters are those of :func:`timed_reference`; ``limits`` (a :class:`PlanLimits`)
    adds the vehicle's.
    """
    speed = positive(speed, "speed")
    accel = positive(accel, "accel")
    lateral_accel = positive(lateral_accel, "lateral_accel")
    turn_rate = positive(turn_rate, "turn_rate")
    if not (hold >= 0 and math.isfinite(hold)):
        raise ParameterError(f"hold must be a non-negative number of seconds, got {hold!r}")
    if isinstance(heading, str):
        if heading != "tangent":
            raise ParameterError(f"heading must be 'tangent' or an angle, got {heading!r}")
        fixed = None
    else:
        fixed = float(heading)
        if not math.isfinite(fixed):
            raise ParameterError(f"heading must be finite, got {heading!r}")
        fixed = (fixed + math.pi) % (2 * math.pi) - math.pi
    for label, value in (("start_heading", start_heading), ("goal_heading", goal_heading)):
        if value is not None and not math.isfinite(float(value)):
            raise ParameterError(f"{label} must be finite, got {value!r}")
    s_grid, v_grid = _speed_profile(path, speed, accel, lateral_accel, limits)
    # time at each grid point: v^2 linear in s on each cell, so dt = 2 ds / (v_i + v_{i+1})
    dt = 2 * np.diff(s_grid) / np.maximum(v_grid[:-1] + v_grid[1:], 1e-300)
    t_grid = np.concatenate([[0.0], np.cumsum(dt)])
    a_grid = np.diff(v_grid) / np.maximum(dt, 1e-300)

    _, h_end, _ = path.evaluate(np.array([0.0, path.length]))
    travel_start = float(h_end[0]) if fixed is None else fixed
    travel_end = float(h_end[1]) if fixed is None else fixed
    th0 = travel_start if start_heading is None else _near(float(start_heading), travel_start)
    th1 = travel_end if goal_heading is None else _near(float(goal_heading), travel_end)
    turn_in = _turn_time(travel_start - th0, turn_rate, limits)
    turn_out = _turn_time(th1 - travel_end, turn_rate, limits)
    t_travel = float(t_grid[-1])
    T1, T2 = turn_in, turn_in + t_travel
    T3 = T2 + turn_out
    start_point, _, _ = path.evaluate(0.0)
    goal_point, _, _ = path.evaluate(path.length)

    def evaluate(t):
        t = np.asarray(t, dtype=float)
        pose = np.empty((*t.shape, 3))
        vel = np.zeros((*t.shape, 3))
        # travelling: locate the grid cell and integrate its constant acceleration exactly
        tau_all = np.clip(t - T1, 0.0, t_travel)
        i = np.clip(np.searchsorted(t_grid, tau_all, side="right") - 1, 0, len(dt) - 1)
        tau = tau_all - t_grid[i]
        s = np.minimum(s_grid[i] + v_grid[i] * tau + 0.5 * a_grid[i] * tau**2, path.length)
        v = np.maximum(v_grid[i] + a_grid[i] * tau, 0.0)
        p, h, k = path.evaluate(s)
        moving = (t > T1) & (t < T2)
        pose[..., :2] = p
        vel[..., 0] = np.where(moving, v * np.cos(h), 0.0)
        vel[..., 1] = np.where(moving, v * np.sin(h), 0.0)
        if fixed is None:
            theta = h  # the path's headings are unwrapped along it
            vel[..., 2] = np.where(moving, k * v, 0.0)
        else:
            theta = np.full(t.shape, fixed)
        # the turns on the spot
        g_in, dg_in = _smoothstep(t / turn_in) if turn_in > 0 else (np.ones(t.shape), 0 * t)
        g_out, dg_out = (_smoothstep((t - T2) / turn_out) if turn_out > 0
                         else (np.zeros(t.shape), 0 * t))
        before, after = t <= T1, t >= T2
        theta = np.where(before, th0 + (travel_start - th0) * g_in, theta)
        theta = np.where(after, travel_end + (th1 - travel_end) * g_out, theta)
        if turn_in > 0:
            vel[..., 2] = np.where(before, (travel_start - th0) * dg_in / turn_in, vel[..., 2])
        if turn_out > 0:
            vel[..., 2] = np.where(after, (th1 - travel_end) * dg_out / turn_out, vel[..., 2])
        pose[..., :2] = np.where(before[..., None], start_point, pose[..., :2])
        pose[..., :2] = np.where(after[..., None], goal_point, pose[..., :2])
        pose[..., 2] = theta
        return pose, vel

    return Reference(evaluate, name=name, t0=0.0, t_end=T3 + hold)


def timed_reference(waypoints, *, speed: float = 0.5, accel: float = 0.5,
                    lateral_accel: float = 0.5, corner_radius: float = 0.5,
                    turn_rate: float = 0.8, start_heading: float | None = None,
                    goal_heading: float | None = None, heading="tangent", hold: float = 3.0,
                    free=None, transition: float = TRANSITION, vehicle=None,
                    share: float = LIMIT_SHARE, name: str = "plan"
                    ) -> tuple[Reference, RoundedPath]:
    """A finite reference along a polyline: turn, travel, turn, hold.

    Parameters
    ----------
    waypoints : (k, 2) array
        The collision-free polyline, start to goal.
    speed, accel, lateral_accel : float
        Limits of the travelling part: m/s, m/s^2, m/s^2.
    corner_radius : float
        Largest radius of the arcs the turns at the corners replace, metres.
    turn_rate : float
        Peak rate of the turns on the spot at the start and the goal, rad/s.
    start_heading, goal_heading : float, optional
        The headings at the ends (default: the travelling heading there, so no turn).
    heading : "tangent" or float
        The travelling heading: the path's tangent, or a fixed angle in radians.
    hold : float
        Seconds the reference stays still at the goal at the end.
    free : shapely geometry, optional
        Free space for the turns (see :func:`round_corners`).
    transition : float
        Share of each turn over which its curvature ramps (see :func:`round_corners`).
    vehicle : Vehicle, optional
        Also keep ``share`` of its limits (:class:`PlanLimits`).
    share : float
        See :data:`LIMIT_SHARE`.

    Returns
    -------
    reference : Reference
        Defined on [0, T].
    path : RoundedPath
        The rounded curve.
    """
    path = round_corners(waypoints, corner_radius, free, transition)
    limits = None if vehicle is None else PlanLimits.from_vehicle(vehicle, share)
    reference = time_path(path, speed=speed, accel=accel, lateral_accel=lateral_accel,
                          turn_rate=turn_rate, start_heading=start_heading,
                          goal_heading=goal_heading, heading=heading, hold=hold,
                          limits=limits, name=name)
    return reference, path


def _near(angle: float, target: float) -> float:
    """``angle`` plus a multiple of 2 pi, within pi of ``target`` (the shorter turn)."""
    return target + (angle - target + math.pi) % (2 * math.pi) - math.pi
