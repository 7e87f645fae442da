"""Runs judged honestly, failures that leave evidence, long runs in bounded memory, and
following at a distance (issue 18, part B).

- the window a run is judged over is fixed before it (the transient predicted from the
  gain, the tube's schedule and the initial error), and a run that does not meet its
  guarantee makes the command exit 1 with its files written;
- a run that leaves its domain part way stops there, and its trajectory, metrics (status
  "failed") and figure are written; the write of a run's files is all or nothing;
- ``simulate(..., record=k)`` keeps every k-th sample and judges every sample online, with
  the figures of a run kept whole; ``record=PATH`` streams every sample to a CSV;
- ``Reference.offset`` is the frame carried at a point of the reference's own frame.
"""

from __future__ import annotations

import json
import math
import os

import numpy as np
import pytest
from test_cli import position_errors, read_trajectory, run

import transverse as tv
from transverse import report
from transverse.baselines import KanayamaTracker
from transverse.errors import DomainError, InputFileError, ParameterError
from transverse.judge import LIMITED_SCALE, predicted_transient
from transverse.report import default_initial
from transverse.simulate import simulate

#: figures that depend on the machine or on how the run was kept, not on its motion
UNJUDGED = {"wall_time", "control_time_per_step", "record_every"}


def unicycle_run(duration=12.0, gain=1.0, **options):
    tracker = tv.Tracker.for_vehicle("unicycle", 0.2, gain=gain)
    ref = tv.Reference.builtin("circle")
    q0 = default_initial(tracker.vehicle, ref.at(0.0).pose)
    return simulate(tracker, ref, q0, duration, rate=100.0, midpoint=True, **options)


# --- the window, fixed before the run ---------------------------------------------------


def test_the_window_is_the_transient_predicted_from_the_gain_and_the_initial_error():
    res = unicycle_run()
    # SE(2) tracker: no funnel; 0.5 m off, plus what a start from rest loses to a reference
    # at 0.5 m/s within the wheels' 4 m/s^2; the tube leaves 0.1 x 0.2 m to the error
    lag = 0.5**2 / (2 * 4.0)
    expected = 0.5 / 4.0 + math.log((0.5 + lag) / (0.2 - 0.9 * 0.2)) / LIMITED_SCALE
    assert res.predicted_transient == pytest.approx(expected)
    m = res.metrics()
    assert m["transient_source"] == "predicted"
    assert m["transient_time"] == pytest.approx(expected)
    # the same whatever the run's length: it does not depend on the result
    assert unicycle_run(duration=15.0).metrics()["transient_time"] == m["transient_time"]
    # holds recomputed from the arrays over that window
    after = res.t >= res.t[0] + expected
    assert m["holds"] == bool(np.all(res.errors.position[after] <= res.bound()[after]))
    assert m["holds"] and m["status"] == "held"


def test_the_funnel_adds_its_closing_time():
    tracker = tv.Tracker.for_vehicle("car", 0.2)
    tube = tracker.tube
    e0 = 0.5
    t_tube = math.log(math.log(e0 / tube.radius) / math.log(0.2 / tube.radius)) \
        / tube.funnel_rate
    t_error = math.log(e0 / (0.2 - tube.radius)) / (LIMITED_SCALE * tracker.gain)
    assert predicted_transient(tracker, e0) == pytest.approx(t_tube + t_error)
    # on the reference but from rest, on a line at 1.9 m/s: the lag within 2 m/s^2
    assert predicted_transient(tracker, 0.0, 1.9) == pytest.approx(
        1.9 / 2.0 + math.log(math.log(0.9025 / tube.radius) / math.log(0.2 / tube.radius))
        / tube.funnel_rate + math.log(0.9025 / (0.2 - tube.radius)) / LIMITED_SCALE)
    # a classical law has no gain and tube to predict from
    assert predicted_transient(KanayamaTracker(tv.Unicycle()), e0) is None


def test_a_slow_gain_that_settles_late_is_not_judged_held():
    """gain 0.1 on the circle settles at about 27 s of 30: judged from its settling time
    it 'held'; the window predicted for that gain starts after the run's end."""
    res = unicycle_run(duration=30.0, gain=0.1)
    m = res.metrics()
    assert m["settling_time"] is not None and m["settling_time"] < 30
    assert m["transient_time"] > 30
    assert not m["holds"] and m["status"] == "not held"
    assert "nothing to judge" in m["status_reason"]
    assert m["max_position_error"] is None
    json.dumps(m, allow_nan=False)  # strict JSON with nothing judged


def test_a_given_transient_is_the_window():
    res = unicycle_run(transient=5.0)
    m = res.metrics()
    assert m["transient_source"] == "given" and m["transient_time"] == 5.0
    with pytest.raises(ParameterError, match="transient"):
        unicycle_run(duration=4.0, transient=4.0)


def test_track_exits_1_when_the_guarantee_is_not_met(tmp_path):
    # judged from 1 s, when the unicycle is still converging from 0.5 m off
    out = run("track", "--vehicle", "unicycle", "--reference", "circle", "--duration", 4,
              "--transient", 1, "--out", tmp_path)
    assert out.returncode == 1
    # one message, on a line of its own (after a progress bar's, if one was shown)
    lines = [line for line in out.stderr.splitlines() if line.strip()]
    assert lines[-1].startswith("transverse track: the guarantee was not met (not held): "
                                "position error")
    assert out.stderr.count("transverse track:") == 1
    metrics = json.loads((tmp_path / "metrics.json").read_text())
    assert metrics["status"] == "not held" and not metrics["holds"]
    assert (tmp_path / "trajectory.csv").exists() and (tmp_path / "tracking.png").exists()
    assert "1.0-4.0" in out.stdout  # the window judged, in the table
    # the default window of so short a run begins after its end: nothing is judged
    short = run("track", "--vehicle", "unicycle", "--reference", "circle", "--duration", 4,
                "--out", tmp_path / "short")
    assert short.returncode == 1 and "nothing to judge" in short.stderr
    assert "from 10.0" in short.stdout


# --- failures leave evidence -------------------------------------------------------------


def car_on_circle():
    ref = tv.Reference.builtin("circle")
    tracker = tv.Tracker.for_vehicle("car", 0.2, rate=100.0)
    return tracker, ref, default_initial(tracker.vehicle, ref.at(0.0).pose)


def test_a_run_that_leaves_its_chart_stops_there_and_carries_the_run():
    tracker, ref, q0 = car_on_circle()
    with pytest.raises(DomainError, match=r"chart's domain at t = 6\.76") as info:
        simulate(tracker, ref, q0, 10.0, rate=100.0, midpoint=True)
    res = info.value.result
    assert res.failure_time == pytest.approx(6.76) and res.t[-1] == pytest.approx(6.76)
    assert np.allclose(np.diff(res.t), 0.01)
    assert not tracker.in_domain(res.q[-1], res.reference.pose[-1])  # the evidence
    assert np.all(tracker.in_domain(res.q[:-1], res.reference.pose[:-1]))
    m = res.metrics()
    assert m["status"] == "failed" and "chart's domain" in m["status_reason"]
    assert not m["holds"] and m["failure_time"] == pytest.approx(6.76)


def test_track_writes_a_failed_runs_evidence_and_exits_1(tmp_path):
    out = run("track", "--vehicle", "car", "--reference", "circle", "--duration", 7,
              "--out", tmp_path)
    assert out.returncode == 1
    lines = [line for line in out.stderr.splitlines() if line.strip()]
    assert lines[-1].startswith("transverse track: error: the car left")
    assert out.stderr.count("transverse track:") == 1
    # hints name flags track has
    flags = {w.strip(",()") for w in lines[-1].split() if w.startswith(("--", "(--"))}
    assert flags and flags <= {"--rate", "--gain", "--precision", "--initial"}
    traj = read_trajectory(tmp_path / "trajectory.csv")
    assert traj["t"][-1] == pytest.approx(6.76)
    metrics = json.loads((tmp_path / "metrics.json").read_text())
    assert metrics["status"] == "failed" and metrics["failure_time"] == pytest.approx(6.76)
    assert (tmp_path / "tracking.png").stat().st_size > 0


def test_a_failed_write_leaves_the_folder_as_it_was(tmp_path):
    (tmp_path / "metrics.json").mkdir()  # a destination that cannot be replaced
    (tmp_path / "trajectory.csv").write_text("old\n")
    with pytest.raises(InputFileError, match=r"metrics\.json: it is a folder"):
        report.write_files(tmp_path, {"trajectory.csv": lambda p: p.write_text("new\n"),
                                      "metrics.json": lambda p: p.write_text("{}\n")})
    assert sorted(p.name for p in tmp_path.iterdir()) == ["metrics.json", "trajectory.csv"]
    assert (tmp_path / "trajectory.csv").read_text() == "old\n"

    def broken(path):
        raise RuntimeError("the figure failed")

    fresh = tmp_path / "new" / "deeper"
    with pytest.raises(RuntimeError):
        report.write_files(fresh, {"a.csv": lambda p: p.write_text("a"), "b.png": broken})
    assert not (tmp_path / "new").exists()  # the folders it created are gone too


def test_a_move_that_fails_part_way_is_undone(tmp_path, monkeypatch):
    for name in ("a.txt", "b.txt"):
        (tmp_path / name).write_text("old")
    real = os.replace
    calls = []

    def flaky(src, dst):
        calls.append(dst)
        # the old files set aside (2 moves), then the first new file in, then a failure
        if len(calls) == 4:
            raise OSError(28, "No space left on device")
        return real(src, dst)

    monkeypatch.setattr(report.os, "replace", flaky)
    with pytest.raises(InputFileError, match="No space left"):
        report.write_files(tmp_path, {n: (lambda p: p.write_text("new"))
                                      for n in ("a.txt", "b.txt")})
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.txt", "b.txt"]
    assert all((tmp_path / n).read_text() == "old" for n in ("a.txt", "b.txt"))


def test_track_out_with_a_folder_in_the_way_writes_nothing(tmp_path):
    (tmp_path / "metrics.json").mkdir()
    out = run("track", "--vehicle", "unicycle", "--reference", "circle", "--duration", 2,
              "--transient", 1, "--out", tmp_path)
    assert out.returncode == 2 and "it is a folder" in out.stderr
    assert [p.name for p in tmp_path.iterdir()] == ["metrics.json"]


# --- long runs in bounded memory ------------------------------------------------------


def test_record_keeps_every_kth_sample_and_judges_every_sample():
    whole = unicycle_run()
    kept = unicycle_run(record=7)
    assert np.array_equal(kept.t, whole.t[::7])
    assert np.array_equal(kept.q, whole.q[::7])
    assert np.array_equal(kept.controls, whole.controls[::7])
    full, online = whole.metrics(), kept.metrics()
    assert online["record_every"] == 7
    for key, value in full.items():
        if key in UNJUDGED:
            continue
        if isinstance(value, float):
            # sums (RMS, effort) taken chunk by chunk: the same terms in another order
            assert online[key] == pytest.approx(value, rel=1e-12), key
        else:
            assert online[key] == value, key
    with pytest.raises(ParameterError, match="judged as it ran"):
        kept.metrics(transient=1.0)


def test_record_to_a_csv_streams_every_sample(tmp_path):
    whole = unicycle_run(duration=3.0)
    whole.to_csv(tmp_path / "whole.csv")
    streamed = unicycle_run(duration=3.0, record=tmp_path / "stream.csv")
    assert (tmp_path / "stream.csv").read_text() == (tmp_path / "whole.csv").read_text()
    assert len(streamed.t) == 1 and streamed.t[0] == whole.t[-1]
    m = streamed.metrics()
    assert m["max_position_error"] == pytest.approx(whole.metrics()["max_position_error"])
    with pytest.raises(ParameterError, match="streamed"):
        streamed.plot()


def test_a_recorded_run_that_fails_keeps_the_failures_sample(tmp_path):
    tracker, ref, q0 = car_on_circle()
    with pytest.raises(DomainError) as info:
        simulate(tracker, ref, q0, 10.0, rate=100.0, midpoint=True, record=50,
                 transient=2.0)
    res = info.value.result
    assert res.t[-1] == pytest.approx(6.76) and res.t[-2] == pytest.approx(6.5)
    assert res.metrics()["status"] == "failed"


def test_record_is_refused_where_it_does_not_apply(tmp_path):
    tracker = tv.Tracker.for_vehicle("unicycle", 0.2)
    for record, match in [(0, "whole number"), (2.5, "whole number"),
                          (tmp_path / "x.txt", ".csv")]:
        with pytest.raises(ParameterError, match=match):
            simulate(tracker, "circle", [0.0, 0.0, 0.0], 1.0, rate=100.0, record=record)
    with pytest.raises(ParameterError, match="sampled-data"):
        simulate(tracker, "circle", [0.0, 0.0, 0.0], 1.0, record=2)


def test_track_record_rate_keeps_one_row_per_period(tmp_path):
    out = run("track", "--vehicle", "unicycle", "--reference", "circle", "--duration", 12,
              "--record-rate", 10, "--out", tmp_path)
    assert out.returncode == 0, out.stderr
    traj = read_trajectory(tmp_path / "trajectory.csv")
    assert np.allclose(np.diff(traj["t"]), 0.1) and len(traj["t"]) == 121
    metrics = json.loads((tmp_path / "metrics.json").read_text())
    assert metrics["record_every"] == 10 and metrics["status"] == "held"
    bad = run("track", "--vehicle", "unicycle", "--reference", "circle", "--duration", 2,
              "--record-rate", 30, "--out", tmp_path / "bad")
    assert bad.returncode == 2 and "--record-rate" in bad.stderr


# --- following at a distance ------------------------------------------------------------


@pytest.mark.parametrize("name", ["circle", "figure8", "spin", "tour"])
def test_offset_is_a_point_of_the_references_frame(name):
    ref = tv.Reference.builtin(name)
    dx, dy = -0.8, 0.3
    off = ref.offset(dx, dy)
    assert off.t0 == ref.t0 and off.t_end == ref.t_end
    t = np.linspace(1.0, 9.0, 41)
    base, moved = ref.at(t), off.at(t)
    c, s = np.cos(base.theta), np.sin(base.theta)
    assert np.allclose(moved.x, base.x + c * dx - s * dy, atol=1e-12)
    assert np.allclose(moved.y, base.y + s * dx + c * dy, atol=1e-12)
    assert np.array_equal(moved.theta, base.theta)
    # its velocity is the derivative of its pose: central differences, O(h^2) ~ 1e-8
    h = 1e-4
    diff = (off.at(t + h).pose - off.at(t - h).pose) / (2 * h)
    assert np.allclose(moved.velocity, diff, atol=1e-6)


def test_track_follow_distance_tracks_the_point_behind(tmp_path):
    out = run("track", "--vehicle", "unicycle", "--reference", "circle", "--duration", 12,
              "--follow-distance", 1.0, "--out", tmp_path)
    assert out.returncode == 0, out.stderr
    traj = read_trajectory(tmp_path / "trajectory.csv")
    circle = tv.Reference.builtin("circle").at(traj["t"])
    behind = np.hypot(traj["ref_x"] - circle.x, traj["ref_y"] - circle.y)
    assert np.allclose(behind, 1.0)
    # ... and the vehicle is about a metre from the person once it has converged
    late = traj["t"] > 10
    person = np.hypot(traj["track_x"] - circle.x, traj["track_y"] - circle.y)[late]
    assert np.all(np.abs(person - 1.0) <= 0.2)
    assert np.all(position_errors(traj)[late] <= traj["bound"][late])
    bad = run("track", "--vehicle", "unicycle", "--reference", "circle",
              "--follow-distance", -1, "--out", tmp_path / "bad")
    assert bad.returncode == 2 and "--follow-distance" in bad.stderr


def test_a_recorded_batch_is_judged_as_the_whole_batch():
    tracker = tv.Tracker.for_vehicle("unicycle", 0.2)
    q0 = np.array([[-0.4, 0.3, 0.4], [0.3, -0.2, -0.3], [0.1, 0.4, 1.0]])
    whole = simulate(tracker, "circle", q0, 4.0, rate=100.0, transient=2.0)
    kept = simulate(tracker, "circle", q0, 4.0, rate=100.0, transient=2.0, record=4)
    assert np.array_equal(kept.q, whole.q[::4])
    full, online = whole.metrics(), kept.metrics()
    for key, value in full.items():
        if key not in UNJUDGED:
            assert online[key] == (pytest.approx(value, rel=1e-12)
                                   if isinstance(value, float) else value), key
