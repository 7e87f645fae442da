"""Figures and animations of a closed-loop :class:`~transverse.simulate.Result`.

Figures are made with :class:`matplotlib.figure.Figure` and an Agg canvas directly, not with
pyplot: nothing here touches pyplot's global state or the interactive backend, so the
functions run headless (CI, servers) and leave a user's own figures alone. The figures are
therefore not managed by pyplot; save them, or display them in a notebook.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.collections import LineCollection, PolyCollection
from matplotlib.colors import to_rgba
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Circle, Polygon
from PIL import Image

from .errors import ParameterError
from .trackers import TransverseTracker

__all__ = ["animate_result", "plot_plan", "plot_result"]

MAX_ROBOTS = 50  # robots of a batch drawn; more only hide each other and slow the drawing
TRAIL_POINTS = 2000  # per robot in an animation's trail: smooth at any size, cheap to draw
UNITS = {"v": "m/s", "omega": "rad/s", "steer_rate": "rad/s", "steer": "rad"}
#: the :class:`~transverse.vehicles.Limits` field that bounds each plotted quantity
LIMIT_OF = {"v": "max_speed", "omega": "max_turn_rate", "steer_rate": "max_steer_rate",
            "steer": "max_steer"}
DPI = 120

VEHICLE = "C0"
WHEEL = "0.15"
REFERENCE = "k"
TUBE = "C2"
LIMIT = "C3"


def plot_result(result, path: str | os.PathLike | None = None, *, outlines: int = 10,
                title: str | None = None) -> Figure:
    """Paths with vehicle outlines, errors against time, and the controls, in one figure.

    The left panel shows the plane: the reference path (dashed), the vehicle's path (that of
    its tracked body), the vehicle's outlines at ``outlines`` evenly spaced times, fading in
    with time, the reference pose there as arrows inside a translucent circle of the
    bound's radius there, and start and end markers. The right column shows the position error with
    the bound in force at each time (:meth:`~transverse.trackers.Tracker.bound`: the
    precision, or wider where the tube grows) and the tube radius, the heading error, one
    panel per control with the vehicle's limits on it as dashed lines (``max_speed`` on v,
    ``max_turn_rate`` on omega, ``max_steer_rate`` on the steering rate), and for a car or
    a car with trailers the steering angle with +-``max_steer``.

    A batch result draws every robot's path (at most 50) and the first robot's outlines; its
    error panels show the largest error over the robots and the band from smallest to
    largest, its control panels the first robot and the band.

    Parameters
    ----------
    result : Result
        A run of :func:`~transverse.simulate.simulate`.
    path : str or path-like, optional
        Where to save the figure as a PNG (120 dpi).
    outlines : int
        Number of times at which the vehicle is drawn; 0 draws none.
    title : str, optional
        Figure title; default the tracker, its precision and the loop.

    Returns
    -------
    matplotlib.figure.Figure
        Axes in order: the plane, position error, heading error, one per control, then
        the steering angle (vehicles with a ``steer`` configuration component).
    """
    outlines = _count(outlines, "outlines", minimum=0)
    veh, tr = result.vehicle, result.tracker
    names = veh.control_names
    steer = "steer" in veh.config_names
    rows = 2 + len(names) + steer
    fig = Figure(figsize=(14.0, max(7.0, 1.9 * rows)), layout="constrained")
    FigureCanvasAgg(fig)
    grid = fig.add_gridspec(rows, 2, width_ratios=(1.5, 1.0))
    plane = fig.add_subplot(grid[:, 0])
    pos_ax = fig.add_subplot(grid[0, 1])
    side = [pos_ax, *(fig.add_subplot(grid[i, 1], sharex=pos_ax) for i in range(1, rows))]

    _draw_plane(plane, result, outlines)
    _draw_errors(side[0], side[1], result)
    for i, (ax, name) in enumerate(zip(side[2:2 + len(names)], names, strict=True)):
        _draw_control(ax, result, i, name)
    if steer:
        _draw_steer(side[-1], result)
    _mark_window_and_failure(plane, side, result)
    for ax in side[:-1]:
        ax.tick_params(labelbottom=False)
    side[-1].set_xlabel("t [s]")
    if title is None:
        title = f"{tr.name}, precision {tr.precision:g} m, {result.message}"
        if getattr(result, "failure", None):
            title += f": FAILED at t = {result.failure_time:.4g} s"
    fig.suptitle(title)
    if path is not None:
        fig.savefig(path, dpi=DPI, format="png")
    return fig


def animate_result(result, path: str | os.PathLike, *, fps: int = 20, max_frames: int = 200,
                   trail: bool = True) -> Path:
    """Write an animated GIF of the vehicle following the reference.

    Each frame shows the vehicle's outlines (every robot of a batch, at most 50), the
    reference pose as an arrow inside its circle of the bound's radius, the path travelled
    so far, the time and the position error (the largest over a batch). The axis limits are
    fixed and cover the whole run.

    Parameters
    ----------
    result : Result
        A run of :func:`~transverse.simulate.simulate`.
    path : str or path-like
        The GIF to write.
    fps : int
        Frames per second of the GIF.
    max_frames : int
        At most this many frames, at times evenly spaced over the run.
    trail : bool
        Draw the path travelled so far.

    Returns
    -------
    pathlib.Path
        ``path``.

    Notes
    -----
    The still parts (axes, ticks, reference path) are drawn once and the moving artists are
    blitted onto them, and every frame is mapped onto one palette: a frame then costs about
    10 ms, where redrawing the figure and quantizing each frame on its own (what
    matplotlib's ``PillowWriter`` does) costs some 60 ms.
    """
    fps = _count(fps, "fps", minimum=1)
    max_frames = _count(max_frames, "max_frames", minimum=1)
    path = Path(path)
    veh = result.vehicle
    t, pose = result.t, result.reference.pose
    q, tracked = _robots(result.q, result.batch), _robots(result.tracked, result.batch)
    n = q.shape[1]
    frames = _even_indices(len(t), max_frames)
    along = _even_indices(len(t), TRAIL_POINTS)
    # All frames' polygons at once: (frames, robots, corners, 2) per body or wheel.
    polys = veh.outlines(q[frames])
    wheel = _is_wheel(polys)
    error = result.errors.position.reshape(len(t), -1).max(axis=1)

    lo = np.min([p.min(axis=(0, 1, 2)) for p in polys], axis=0)
    hi = np.max([p.max(axis=(0, 1, 2)) for p in polys], axis=0)
    bound = result.bound()
    lo = np.minimum(lo, pose[:, :2].min(axis=0) - bound.max())
    hi = np.maximum(hi, pose[:, :2].max(axis=0) + bound.max())
    pad = 0.05 * (hi - lo).max()
    lo, hi = lo - pad, hi + pad
    width = 6.4
    # A figure of the data's shape leaves little blank; a very thin run still needs room.
    height = float(np.clip(width * (hi[1] - lo[1]) / (hi[0] - lo[0]), 2.5, 9.0))
    fig = Figure(figsize=(width, height + 0.6), dpi=100)
    canvas = FigureCanvasAgg(fig)
    fig.subplots_adjust(left=0.1, right=0.97, bottom=0.08, top=0.93)
    ax = fig.add_subplot()
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
    ax.set_aspect("equal", adjustable="box")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.plot(pose[:, 0], pose[:, 1], ls="--", lw=1.0, color=REFERENCE, alpha=0.5)

    # Above the bodies: a batch that has converged piles up into an opaque block.
    tube = ax.add_patch(Circle(pose[0, :2], bound[0], facecolor=to_rgba(TUBE, 0.2),
                               edgecolor=TUBE, lw=1.0, zorder=3.5))
    length = 0.6 * _size(polys)
    arrow = ax.quiver(pose[0, 0], pose[0, 1], 1.0, 0.0, angles="xy", scale_units="xy",
                      scale=1.0 / length, color=REFERENCE, width=0.006, zorder=4)
    moving = [tube, arrow]
    paths = None
    if trail:
        paths = ax.add_collection(LineCollection([], colors=VEHICLE, alpha=_opacity(n),
                                                 linewidths=1.2 if n == 1 else 0.6))
        moving.append(paths)
    bodies = [ax.add_collection(PolyCollection(p[0], closed=True, **_style(w, _opacity(n))))
              for p, w in zip(polys, wheel, strict=True)]
    # In the top margin: inside a narrow axes the text would run over its edge.
    label = fig.text(0.02, 0.99, "", va="top", family="monospace")
    moving += [*bodies, label]
    moving.sort(key=lambda a: a.get_zorder())
    for artist in moving:
        artist.set_animated(True)
    canvas.draw()
    background = canvas.copy_from_bbox(fig.bbox)

    def render(f: int) -> Image.Image:
        k = frames[f]
        for coll, p in zip(bodies, polys, strict=True):
            coll.set_verts(p[f])
        tube.set_center(pose[k, :2])
        tube.set_radius(bound[k])
        arrow.set_offsets(pose[k, :2])
        arrow.set_UVC(np.cos(pose[k, 2]), np.sin(pose[k, 2]))
        if paths is not None:
            so_far = tracked[[*along[along < k], k], :, :2]
            paths.set_segments(list(np.moveaxis(so_far, 1, 0)))
        label.set_text(f"t = {t[k]:6.2f} s   |e| = {error[k]:.3f} m")
        canvas.restore_region(background)
        for artist in moving:
            fig.draw_artist(artist)
        return Image.fromarray(np.asarray(canvas.buffer_rgba())[..., :3])

    sample = [np.asarray(render(f)) for f in sorted({0, len(frames) // 2, len(frames) - 1})]
    palette = _palette(np.concatenate(sample))
    images = [render(f).quantize(palette=palette, dither=Image.Dither.NONE)
              for f in range(len(frames))]
    images[0].save(path, format="GIF", save_all=True, append_images=images[1:],
                   duration=round(1000 / fps), loop=0)
    return path


def plot_plan(plan, path: str | os.PathLike | None = None, *, outlines: int = 16) -> Figure:
    """The map, the plan, its tube and the vehicle's motion; and the errors against time.

    Left: the raw obstacles, the margin the plan kept from them (shaded), the planner's
    polyline (thin) and the rounded, timed plan (dashed), the tube of radius ``precision``
    around it, the tracked point's path and the vehicle's outlines at ``outlines`` times.
    Right: the position error against the precision, and the footprint's clearance.

    Parameters
    ----------
    plan : PlanResult
        The result of :func:`~transverse.planning.plan`.
    path : str or path-like, optional
        Where to save the figure as a PNG.
    outlines : int
        Number of times at which the vehicle is drawn.
    """
    import shapely

    from .planning.verify import footprint_clearance

    outlines = _count(outlines, "outlines", minimum=0)
    run, world = plan.run, plan.map
    veh, tr = run.vehicle, run.tracker
    fig = Figure(figsize=(15.0, 7.5), layout="constrained")
    FigureCanvasAgg(fig)
    grid = fig.add_gridspec(2, 2, width_ratios=(1.8, 1.0))
    ax = fig.add_subplot(grid[:, 0])
    err_ax = fig.add_subplot(grid[0, 1])
    clear_ax = fig.add_subplot(grid[1, 1], sharex=err_ax)
    world.plot(ax, radius=plan.inflation, suggested=False)
    curve = plan.path.polyline()
    tube = shapely.LineString(curve).buffer(tr.precision)
    for ring in [tube.exterior, *tube.interiors]:
        ax.fill(*np.asarray(ring.coords).T, color=TUBE, alpha=0.18, lw=0)
    ax.plot([], [], color=TUBE, alpha=0.4, lw=6, label=f"tube (precision {tr.precision:g} m)")
    ax.plot(*plan.geometric.path.T, "-", color="0.5", lw=0.8, marker=".", ms=4,
            label=f"planner's path ({plan.geometric.planner})")
    ax.plot(*curve.T, "--", color=REFERENCE, lw=1.0, label="timed plan")
    ax.plot(run.tracked[:, 0], run.tracked[:, 1], color=VEHICLE, lw=1.2,
            label=f"{veh.kind} (tracked point)")
    if outlines:
        idx = _even_indices(len(run.t), outlines)
        polys = veh.outlines(run.q[idx])
        wheel = _is_wheel(polys)
        fade = np.linspace(1.0, 0.25, len(idx))[::-1]
        for j in range(len(idx)):
            for p, w in zip(polys, wheel, strict=True):
                ax.add_patch(Polygon(p[j], closed=True, **_style(w, fade[j])))
    for pose, marker, name in ((plan.start, "o", "start"), (plan.goal, "*", "goal")):
        ax.plot(*pose[:2], marker, color="k", ms=10, mfc="white" if marker == "o" else "k",
                ls="none", label=name)
        ax.annotate("", xy=pose[:2] + 0.6 * np.array([np.cos(pose[2]), np.sin(pose[2])]),
                    xytext=pose[:2], arrowprops={"arrowstyle": "->", "color": "k"})
    ax.legend(loc="best", fontsize="small")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    err_ax.plot(run.t, run.errors.position, color=VEHICLE, lw=1.0, label="position error")
    err_ax.plot(run.t, run.bound(), color=LIMIT, ls="--", lw=1.0, label="bound")
    err_ax.set_ylabel("error to the plan [m]")
    err_ax.set_ylim(bottom=0.0)
    err_ax.legend(loc="upper right", fontsize="small")
    idx = _even_indices(len(run.t), min(len(run.t), 600))
    clearance = footprint_clearance(veh, run.q[idx], world.union, world.bounds)
    clear_ax.plot(run.t[idx], clearance, color=VEHICLE, lw=1.0, label="footprint clearance")
    clear_ax.axhline(0.0, color=LIMIT, lw=1.0)
    clear_ax.set_ylabel("clearance [m]")
    clear_ax.set_xlabel("t [s]")
    clear_ax.legend(loc="upper right", fontsize="small")
    for a in (err_ax, clear_ax):
        a.grid(alpha=0.3)
    m = plan.verification
    fig.suptitle(f"{veh.kind} on {world.name}: precision {tr.precision:g} m, min clearance "
                 f"{m.min_clearance:.3f} m, "
                 f"{'collision-free' if m.collision_free else 'NOT collision-free'}")
    if path is not None:
        fig.savefig(path, dpi=DPI, format="png")
    return fig


# --- the figure's panels -------------------------------------------------------------------
def _draw_plane(ax, result, outlines: int) -> None:
    veh, tr = result.vehicle, result.tracker
    pose = result.reference.pose
    q = _robots(result.q, result.batch)
    tracked = _robots(result.tracked, result.batch)
    n = tracked.shape[1]
    bound = result.bound()
    ax.plot(pose[:, 0], pose[:, 1], ls="--", lw=1.2, color=REFERENCE, label="reference")
    if n > 1:
        total = result.q.shape[1]
        drawn = f"{n} of {total}" if n < total else f"{n}"
        ax.add_collection(LineCollection(np.moveaxis(tracked[:, 1:, :2], 1, 0), colors=VEHICLE,
                                         linewidths=0.6, alpha=0.4,
                                         label=f"robots ({drawn})"))
    ax.plot(tracked[:, 0, 0], tracked[:, 0, 1], color=VEHICLE, lw=1.4,
            label=f"{veh.kind} 1" if result.batch else veh.kind)

    handles = []
    if outlines:
        idx = _even_indices(len(result.t), outlines)
        polys = veh.outlines(q[idx, 0])
        wheel = _is_wheel(polys)
        body = wheel.index(False)
        # Faded at the start to solid at the end, so the direction of time reads at a glance.
        fade = np.linspace(1.0, 0.2, len(idx))[::-1]
        for j, k in enumerate(idx):
            ax.add_patch(Circle(pose[k, :2], bound[k], color=TUBE, alpha=0.12, lw=0,
                                label=f"precision {tr.precision:g} m" if j == 0 else None))
            for b, (p, w) in enumerate(zip(polys, wheel, strict=True)):
                last = j == len(idx) - 1 and b == body
                ax.add_patch(Polygon(p[j], closed=True, **_style(w, fade[j]),
                                     label=f"{veh.kind} outline" if last else None))
        length = 0.6 * _size(polys)
        at = pose[idx]
        uv = length * np.stack([np.cos(at[:, 2]), np.sin(at[:, 2])], axis=-1)
        ax.quiver(at[:, 0], at[:, 1], uv[:, 0], uv[:, 1], angles="xy", scale_units="xy",
                  scale=1.0, color=REFERENCE, width=0.004, zorder=4)
        # quiver neither autoscales to its tips nor has a legend handler.
        ax.update_datalim(at[:, :2] + uv)
        handles.append(Line2D([], [], color=REFERENCE, marker=r"$\rightarrow$", ls="none",
                              markersize=12, label="reference pose"))
    ax.plot(*tracked[0, :, :2].T, "o", color=VEHICLE, mfc="white", ls="none", label="start")
    ax.plot(*tracked[-1, :, :2].T, "s", color=VEHICLE, ls="none", label="end")
    ax.autoscale_view()
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    own, _ = ax.get_legend_handles_labels()
    ax.legend(handles=own + handles, loc="best", fontsize="small")


def _mark_window_and_failure(plane, side, result) -> None:
    """The judged window's start on the position error (the transient fixed before the
    run), and a failed run's failure: a red line on every time axis and a cross where the
    tracked body was (the run's arrays end there)."""
    window = getattr(result, "window_start", None)
    if window is not None:
        start, source = window()
        if start <= result.t[-1]:
            side[0].axvline(start, color="0.4", ls="-.", lw=1.0,
                            label=f"judged from ({source})")
            side[0].legend(loc="upper right", fontsize="small")
    when = getattr(result, "failure_time", None)
    if getattr(result, "failure", None) is None or when is None:
        return
    for ax in side:
        ax.axvline(when, color="red", ls=":", lw=1.5,
                   label="failure" if ax is side[0] else None)
    side[0].legend(loc="upper right", fontsize="small")
    end = result.tracked.reshape(len(result.t), -1, 3)[-1]
    plane.plot(end[:, 0], end[:, 1], "x", color="red", ms=12, mew=2.5, zorder=10,
               label=f"failure, t = {when:.4g} s")
    plane.legend(loc="best", fontsize="small")


def _draw_errors(pos_ax, head_ax, result) -> None:
    tr, t = result.tracker, result.t
    pos = result.errors.position.reshape(len(t), -1)
    head = np.degrees(result.errors.heading.reshape(len(t), -1))
    if result.batch:
        # Signed headings of many robots cancel in a band; their sizes are what matters.
        head = np.abs(head)
        for ax, e in ((pos_ax, pos), (head_ax, head)):
            ax.fill_between(t, e.min(axis=1), e.max(axis=1), color=VEHICLE, alpha=0.25, lw=0,
                            label=f"min..max over {e.shape[1]} robots")
            ax.plot(t, e.max(axis=1), color=VEHICLE, lw=1.2, label="max")
        head_ax.set_ylabel("|heading error| [deg]")
    else:
        pos_ax.plot(t, pos[:, 0], color=VEHICLE, lw=1.2, label="position error")
        head_ax.plot(t, head[:, 0], color=VEHICLE, lw=1.2, label="heading error")
        head_ax.set_ylabel("heading error [deg]")
    # The bound in force may vary in time (a tube that grows where the reference demands
    # it), so it is a line over t, not a constant.
    pos_ax.plot(t, result.bound(), color=LIMIT, ls="--", lw=1.0, label="bound")
    pos_ax.set_ylabel("position error [m]")
    pos_ax.set_ylim(bottom=0.0)
    radius = getattr(getattr(tr, "tube", None), "position_radius", None)
    if tr.adaptive:  # the tube's size is a state: its radius in force at each time
        size = tr.tube_radius(result.alpha).reshape(len(t), -1)
        pos_ax.plot(t, size.max(axis=1), color=TUBE, ls=":", lw=1.5, label="tube radius")
        pos_ax.set_yscale("symlog", linthresh=1e-4)  # millimetres and the transient both
    elif isinstance(tr, TransverseTracker) and radius is not None:  # classical: no tube
        pos_ax.axhline(radius, color=TUBE, ls=":", lw=1.5, label="tube radius")
    if isinstance(tr, TransverseTracker) and radius is not None:
        bound = np.degrees(tr.tube.heading_bound)
        for sign in (1,) if result.batch else (1, -1):
            head_ax.axhline(sign * bound, color=TUBE, ls=":", lw=1.5,
                            label="tube heading bound" if sign == 1 else None)
    for ax in (pos_ax, head_ax):
        ax.grid(alpha=0.3)
        ax.legend(loc="upper right", fontsize="small")


def _draw_control(ax, result, i: int, name: str) -> None:
    veh, t = result.vehicle, result.t
    # Sampled-data controls are held between samples: draw them as the plant received them.
    step = None if result.rate is None else "post"
    drawstyle = "default" if step is None else "steps-post"
    w = result.controls[..., i].reshape(len(t), -1)
    if result.batch:
        ax.fill_between(t, w.min(axis=1), w.max(axis=1), color=VEHICLE, alpha=0.25, lw=0,
                        step=step, label=f"min..max over {w.shape[1]} robots")
        ax.plot(t, w[:, 0], color=VEHICLE, lw=1.0, drawstyle=drawstyle, label="robot 1")
    else:
        commanded = result.commanded[..., i]
        if np.any(commanded != w[:, 0]):
            ax.plot(t, commanded, color=VEHICLE, lw=0.8, ls=":", drawstyle=drawstyle,
                    label="commanded")
        ax.plot(t, w[:, 0], color=VEHICLE, lw=1.2, drawstyle=drawstyle, label=name)
    _draw_limit(ax, veh, name)
    unit = UNITS.get(name)
    ax.set_ylabel(name if unit is None else f"{name} [{unit}]")
    ax.grid(alpha=0.3)
    ax.legend(loc="upper right", fontsize="small")


def _draw_steer(ax, result) -> None:
    """The steering angle (a configuration component, not a control) and +-max_steer."""
    veh, t = result.vehicle, result.t
    steer = result.q[..., veh.config_names.index("steer")].reshape(len(t), -1)
    if result.batch:
        ax.fill_between(t, steer.min(axis=1), steer.max(axis=1), color=VEHICLE, alpha=0.25,
                        lw=0, label=f"min..max over {steer.shape[1]} robots")
        ax.plot(t, steer[:, 0], color=VEHICLE, lw=1.0, label="robot 1")
    else:
        ax.plot(t, steer[:, 0], color=VEHICLE, lw=1.2, label="steer")
    _draw_limit(ax, veh, "steer")
    ax.set_ylabel(f"steer [{UNITS['steer']}]")
    ax.grid(alpha=0.3)
    ax.legend(loc="upper right", fontsize="small")


def _draw_limit(ax, vehicle, name: str) -> None:
    """+-the vehicle's limit on ``name`` as dashed lines, if it has one."""
    bound = getattr(vehicle.limits, LIMIT_OF.get(name, ""), None)
    if bound is not None:
        ax.axhline(bound, color=LIMIT, ls="--", lw=1.0, label=LIMIT_OF[name])
        ax.axhline(-bound, color=LIMIT, ls="--", lw=1.0)


# --- helpers -------------------------------------------------------------------------------
def _count(value, name: str, minimum: int) -> int:
    """``value`` as an int, raising ParameterError unless it is a whole number >= minimum."""
    if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < minimum:
        raise ParameterError(f"{name} must be a whole number >= {minimum}, got {value!r}")
    return int(value)


def _robots(a: np.ndarray, batch: bool) -> np.ndarray:
    """(T, N, ...) with N at most MAX_ROBOTS: one robot gets its own robot axis."""
    return a[:, :MAX_ROBOTS] if batch else a[:, None]


def _even_indices(n: int, count: int) -> np.ndarray:
    """At most ``count`` >= 1 indices into n samples, evenly spaced from the last back.

    The last is always in (one outline shows where the run ended), the first too from two on.
    """
    return np.unique(np.linspace(n - 1, 0, min(count, n)).round().astype(int))


def _is_wheel(polys: list[np.ndarray]) -> list[bool]:
    """Which polygons are wheels: those much smaller than the largest (a body).

    Vehicles list bodies and wheels without saying which is which (a trailer adds a body
    after the tractor's wheels); size tells them apart for every vehicle here.
    """
    corners = [p.reshape(-1, *p.shape[-2:])[0] for p in polys]
    x, y = np.moveaxis(np.stack(corners), -1, 0)
    area = 0.5 * np.abs(np.sum(x * np.roll(y, -1, axis=-1) - y * np.roll(x, -1, axis=-1), -1))
    return list(area < 0.25 * area.max())


def _size(polys: list[np.ndarray]) -> float:
    """The vehicle's largest extent along an axis, to scale the arrows to it."""
    first = np.stack([p.reshape(-1, *p.shape[-2:])[0] for p in polys])
    return float(np.ptp(first.reshape(-1, 2), axis=0).max())


def _palette(rgb: np.ndarray) -> Image.Image:
    """A GIF palette for frames like ``rgb`` (..., 3): their commonest distinct colours.

    Flat graphics are a few colours plus antialiased edges, so the commonest colours are the
    fills, the background and the text. Pillow maps a pixel to the entry nearest the centre
    of its colour box (8 levels a side), so entries closer than that capture each other's
    pixels (the white background turns grey); each entry is kept that far from the commoner
    ones.
    """
    rgb = rgb.reshape(-1, 3).astype(np.int32)
    packed, counts = np.unique(rgb[:, 0] << 16 | rgb[:, 1] << 8 | rgb[:, 2],
                               return_counts=True)
    packed = packed[np.argsort(counts)[::-1][:4096]]
    candidates = np.stack([packed >> 16, packed >> 8 & 255, packed & 255], -1)
    chosen = candidates[:1]
    for colour in candidates[1:]:
        if np.abs(chosen - colour).max(axis=1).min() >= 8:
            chosen = np.vstack([chosen, colour])
            if len(chosen) == 256:
                break
    out = Image.new("P", (1, 1))
    out.putpalette(chosen.astype(np.uint8).tobytes())
    return out


def _opacity(n: int) -> float:
    """Opacity of each of n robots: faint alone where they spread, dense where they gather."""
    return 1.0 if n == 1 else max(0.15, 1.0 / np.sqrt(n))


def _style(wheel: bool, alpha: float) -> dict:
    """Colours of a wheel (solid, dark) or a body (edged, light fill) at opacity ``alpha``."""
    if wheel:
        return {"facecolor": to_rgba(WHEEL, alpha), "edgecolor": to_rgba(WHEEL, alpha),
                "linewidth": 0.5, "zorder": 3}
    return {"facecolor": to_rgba(VEHICLE, 0.25 * alpha), "edgecolor": to_rgba(VEHICLE, alpha),
            "linewidth": 1.2, "zorder": 3}
