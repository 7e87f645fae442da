"""The curves a plan follows: polylines with rounded corners and Dubins paths, whose
curvature is continuous (docs for their timing: :mod:`.timing`).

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

__all__ = ["TRANSITION", "RoundedPath", "dubins_path", "round_corners"]

#: share of each turn's length over which the curvature ramps up (and down again)
TRANSITION = 0.15

#: Gauss-Legendre nodes and weights on [-1, 1] for a clothoid's points
_GL_X, _GL_W = np.polynomial.legendre.leggauss(12)

#: a Dubins turn that leaves the free space has its transition halved at most this often
TRANSITION_HALVINGS = 2

#: a turn larger than this is split into equal turns (a corner turns by less than pi)
_LARGEST_TURN = math.pi / 2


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
