"""Figures and GIFs of a Result: their panels, the lines that carry numbers, the files."""

import matplotlib.pyplot as plt
import numpy as np
import pytest
from matplotlib.collections import LineCollection
from matplotlib.figure import Figure
from matplotlib.patches import Circle, Polygon
from PIL import Image

from transverse import plotting
from transverse.errors import ParameterError
from transverse.simulate import simulate
from transverse.trackers import Tracker


@pytest.fixture(scope="module")
def unicycle():
    tr = Tracker.for_vehicle("unicycle", precision=0.2, max_speed=0.8)
    return simulate(tr, "tour", [0.3, -0.3, 0.2], 3.0, rate=50.0)


@pytest.fixture(scope="module")
def car():
    tr = Tracker.for_vehicle("car", precision=0.2)
    return simulate(tr, "tour", [0.3, -0.2, 0.1, 0.0], 3.0, rate=50.0)


@pytest.fixture(scope="module")
def batch():
    # The se2 tracker's initial_alpha does not broadcast a batch yet; the chart ones do.
    tr = Tracker.for_vehicle("unicycle", precision=0.2, chart="global")
    q0 = [[0.3, -0.3, 0.2], [-0.2, 0.2, -0.1], [0.1, 0.4, 0.3]]
    return simulate(tr, "tour", q0, 3.0, rate=50.0)


@pytest.fixture(params=["unicycle", "car", "batch"])
def result(request):
    return request.getfixturevalue(request.param)


def labelled(ax, label):
    return [line for line in ax.get_lines() if line.get_label() == label]


def test_one_panel_per_quantity_with_names_and_units(result):
    fig = plotting.plot_result(result)
    names = result.vehicle.control_names
    steer = "steer" in result.vehicle.config_names  # a car gets a steering-angle panel
    assert isinstance(fig, Figure)
    assert len(fig.axes) == 3 + len(names) + steer
    units = {"v": "m/s", "omega": "rad/s", "steer_rate": "rad/s", "steer": "rad"}
    for ax, name in zip(fig.axes[3:], [*names, *(["steer"] if steer else [])], strict=True):
        assert ax.get_ylabel() == f"{name} [{units[name]}]"
    assert fig.axes[0].get_aspect() == 1.0


def test_saved_png_is_the_figure_at_120_dpi(unicycle, tmp_path):
    path = tmp_path / "run.png"
    fig = unicycle.plot(path)
    assert isinstance(fig, Figure)
    with Image.open(path) as im:
        im.verify()
    with Image.open(path) as im:
        assert im.format == "PNG"
        assert im.size == tuple(round(v * 120) for v in fig.get_size_inches())


def test_bound_and_tube_radius_lines(result):
    ax = plotting.plot_result(result).axes[1]
    tr = result.tracker
    (bound,) = labelled(ax, "bound")
    np.testing.assert_allclose(bound.get_xdata(), result.t)
    np.testing.assert_allclose(bound.get_ydata(), tr.bound(result.t))
    (tube,) = labelled(ax, "tube radius")
    np.testing.assert_allclose(tube.get_ydata(), tr.tube.position_radius)
    assert tube.get_linestyle() == ":"


def test_a_bound_that_varies_in_time_is_drawn_as_it_varies(unicycle, monkeypatch, tmp_path):
    # A tube that grows where the reference demands it: the line follows the bound, and so
    # do trajectory.csv's bound column and the judgement of the error.
    wide = lambda t: np.where(np.asarray(t) < 1.5, 0.2, 0.5)  # noqa: E731
    monkeypatch.setattr(unicycle.tracker, "bound", wide)
    monkeypatch.setattr(unicycle, "_metrics", {})
    (line,) = labelled(plotting.plot_result(unicycle).axes[1], "bound")
    np.testing.assert_array_equal(line.get_ydata(), wide(unicycle.t))
    assert set(np.unique(line.get_ydata())) == {0.2, 0.5}
    unicycle.to_csv(tmp_path / "trajectory.csv")
    data = np.genfromtxt(tmp_path / "trajectory.csv", delimiter=",", names=True)
    np.testing.assert_array_equal(data["bound"], wide(unicycle.t))
    m = unicycle.metrics(transient=0.0)
    assert m["holds"] == bool(np.all(unicycle.errors.position <= wide(unicycle.t)))
    assert m["max_bound_after_transient"] == 0.5


@pytest.mark.parametrize("outlines", [0, 1, 7])
def test_outlines_at_evenly_spaced_times(car, outlines):
    ax = plotting.plot_result(car, outlines=outlines).axes[0]
    polygons = [p for p in ax.patches if isinstance(p, Polygon)]
    circles = [p for p in ax.patches if isinstance(p, Circle)]
    per_time = len(car.vehicle.outlines(car.q[0]))
    assert len(polygons) == outlines * per_time
    assert len(circles) == outlines
    for c in circles:
        assert c.get_radius() == car.tracker.precision
    if outlines:
        # The last outline is the vehicle at the end of the run, drawn solid.
        np.testing.assert_allclose(polygons[-per_time].get_xy()[:4],
                                   car.vehicle.outlines(car.q[-1])[0])
        assert polygons[-1].get_alpha() is None and polygons[-1].get_edgecolor()[3] == 1.0


def test_batch_draws_every_robot_and_bands_the_errors(batch):
    fig = plotting.plot_result(batch)
    plane, pos_ax, head_ax = fig.axes[:3]
    (robots,) = [c for c in plane.collections if isinstance(c, LineCollection)]
    assert len(robots.get_segments()) == 2  # robot 1 is drawn on its own, with its outlines
    (largest,) = labelled(pos_ax, "max")
    np.testing.assert_allclose(largest.get_ydata(), batch.errors.position.max(axis=1))
    (band,) = [c for c in pos_ax.collections if c.get_label().startswith("min..max")]
    assert "3 robots" in band.get_label()
    (heading,) = labelled(head_ax, "max")
    np.testing.assert_allclose(heading.get_ydata(),
                               np.degrees(np.abs(batch.errors.heading)).max(axis=1))


def test_batch_draws_at_most_max_robots(batch, monkeypatch):
    monkeypatch.setattr(plotting, "MAX_ROBOTS", 2)
    plane = plotting.plot_result(batch).axes[0]
    labels = plane.get_legend_handles_labels()[1]
    assert "robots (2 of 3)" in labels


def dashed(ax) -> list[float]:
    return sorted(float(line.get_ydata()[0]) for line in ax.get_lines()
                  if line.get_linestyle() == "--")


def test_the_vehicles_limits_are_drawn_on_every_controls_panel(unicycle, car):
    # the unicycle was built with max_speed=0.8; its turn rate is the robot's default
    v_ax, omega_ax = plotting.plot_result(unicycle).axes[3:5]
    assert dashed(v_ax) == [-0.8, 0.8]
    turn = unicycle.vehicle.limits.max_turn_rate
    assert dashed(omega_ax) == [-turn, turn]
    assert labelled(omega_ax, "max_turn_rate")
    # the car's defaults (a small car's): v, steering rate, and the steering-angle panel
    lim = car.vehicle.limits
    v_ax, rate_ax, steer_ax = plotting.plot_result(car).axes[3:6]
    assert dashed(v_ax) == [-lim.max_speed, lim.max_speed] == [-2.0, 2.0]
    assert dashed(rate_ax) == [-lim.max_steer_rate, lim.max_steer_rate] == [-4.0, 4.0]
    assert dashed(steer_ax) == [-lim.max_steer, lim.max_steer] == [-0.6, 0.6]
    (steer,) = labelled(steer_ax, "steer")
    np.testing.assert_array_equal(steer.get_ydata(), car.q[:, 3])


def test_no_pyplot_figure_is_left_behind(car, tmp_path):
    plt.close("all")
    plotting.plot_result(car, tmp_path / "car.png")
    plotting.animate_result(car, tmp_path / "car.gif", max_frames=3)
    assert plt.get_fignums() == []


@pytest.mark.parametrize("which", ["car", "batch"])
def test_gif_frames(which, request, tmp_path):
    result = request.getfixturevalue(which)
    out = plotting.animate_result(result, tmp_path / "run.gif", fps=10, max_frames=12)
    assert out == tmp_path / "run.gif"
    with Image.open(out) as im:
        assert im.format == "GIF"
        assert im.n_frames == 12
        assert im.info["duration"] == 100
        first = np.asarray(im.convert("RGB"))
        im.seek(im.n_frames - 1)
        last = np.asarray(im.convert("RGB"))
    assert not np.array_equal(first, last)  # the vehicle moved
    # The background stays white through the palette.
    assert np.all(first[0, 0] == 255) and np.all(last[0, 0] == 255)


def test_gif_of_a_short_run_has_one_frame_per_sample(unicycle, tmp_path):
    short = len(unicycle.t)
    with Image.open(plotting.animate_result(unicycle, tmp_path / "u.gif", trail=False,
                                            max_frames=10 * short)) as im:
        assert im.n_frames == short


@pytest.mark.parametrize(("call", "kwargs"), [
    ("plot_result", {"outlines": -1}),
    ("plot_result", {"outlines": 2.5}),
    ("animate_result", {"max_frames": 0}),
    ("animate_result", {"fps": True}),
])
def test_bad_counts_are_refused(unicycle, tmp_path, call, kwargs):
    args = (unicycle,) if call == "plot_result" else (unicycle, tmp_path / "x.gif")
    with pytest.raises(ParameterError, match=next(iter(kwargs))):
        getattr(plotting, call)(*args, **kwargs)
