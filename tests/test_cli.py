"""The command line: demo, track, help, version and bad input.

Most runs call ``transverse.cli.main`` in this process (a subprocess costs a second of
imports each); two run the installed command as a subprocess, so that its entry point, its
exit status and its stderr stay covered as a user sees them. Runs are short (a few seconds
of simulated time); the full demo runs once per module.
"""

from __future__ import annotations

import contextlib
import io
import json
import math
import subprocess
import sys
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

import transverse as tv
from transverse import cli

CMD = [sys.executable, "-m", "transverse.cli"]
OUTPUTS = {"trajectory.csv", "metrics.json", "tracking.png"}
# Header of trajectory.csv before the alpha_* columns (docs/formats.md).
HEADERS = {
    "unicycle": ["t", "x", "y", "theta", "v", "omega"],
    "car": ["t", "x", "y", "theta", "steer", "v", "steer_rate"],
}
POSE_COLUMNS = ["track_x", "track_y", "track_theta", "ref_x", "ref_y", "ref_theta"]


@dataclass
class Outcome:
    """What a run of the command left: exit status, its output and the warnings it raised."""

    returncode: int
    stdout: str
    stderr: str
    warnings: list[str] = field(default_factory=list)


def run(*args) -> Outcome:
    """``transverse ARGS`` in this process.

    ``main`` returns the status of a run and of a TransverseError (2); argparse's errors,
    --help and --version leave by SystemExit instead, so both are turned into the status
    the command would exit with. Output is captured with redirect_stdout rather than capsys
    so that a module fixture (the demo) can run it too. Warnings are recorded, not left to
    pytest: in a subprocess they would be lines on stderr.
    """
    out, err = io.StringIO(), io.StringIO()
    with (warnings.catch_warnings(record=True) as caught, contextlib.redirect_stdout(out),
          contextlib.redirect_stderr(err)):
        warnings.simplefilter("always")
        try:
            status = cli.main([str(a) for a in args])
        except SystemExit as stop:
            status = 0 if stop.code is None else stop.code
    return Outcome(status, out.getvalue(), err.getvalue(),
                   [f"{w.category.__name__}: {w.message}" for w in caught])


def run_installed(*args, cwd=None) -> Outcome:
    """``python -m transverse.cli ARGS`` as a subprocess (warnings would be on its stderr)."""
    done = subprocess.run([*CMD, *map(str, args)], capture_output=True, text=True,
                          timeout=300, cwd=cwd)
    return Outcome(done.returncode, done.stdout, done.stderr)


def read_trajectory(path: Path) -> dict[str, np.ndarray]:
    """trajectory.csv as {column: values}, checking it is a finite numeric table."""
    header = path.read_text().splitlines()[0].split(",")
    data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    assert data.shape[1] == len(header)
    assert np.all(np.isfinite(data))
    return dict(zip(header, data.T, strict=True))


def check_header(columns, vehicle: str) -> None:
    names = list(columns)
    fixed = HEADERS[vehicle] + POSE_COLUMNS
    assert names[:len(fixed)] == fixed
    alphas, last = names[len(fixed):-1], names[-1]
    assert alphas and alphas == [f"alpha_{i + 1}" for i in range(len(alphas))]
    assert last == "bound"


def position_errors(traj) -> np.ndarray:
    return np.hypot(traj["track_x"] - traj["ref_x"], traj["track_y"] - traj["ref_y"])


def wrap(angle):
    return (np.asarray(angle) + np.pi) % (2 * np.pi) - np.pi


def check_metrics_match_csv(metrics: dict, traj: dict) -> None:
    """The after-transient figures of metrics.json are those of the rows in the CSV, over
    the window fixed before the run (the predicted transient, unless one was given)."""
    t = traj["t"]
    if metrics["transient_source"] == "predicted":
        assert metrics["transient_time"] == metrics["predicted_transient"]
    after = t >= t[0] + metrics["transient_time"] - 1e-12
    err = position_errors(traj)
    head = wrap(traj["track_theta"] - traj["ref_theta"])
    assert metrics["max_position_error"] == pytest.approx(err[after].max(), rel=1e-9)
    assert metrics["rms_position_error"] == pytest.approx(
        np.sqrt(np.mean(err[after] ** 2)), rel=1e-9)
    assert metrics["max_heading_error"] == pytest.approx(np.abs(head[after]).max(), rel=1e-9)
    assert metrics["duration"] == pytest.approx(t[-1] - t[0])
    # holds is judged against the bound in force at each row (the csv's bound column)
    assert metrics["holds"] == bool(np.all(err[after] <= traj["bound"][after]))
    assert metrics["status"] in ("held", "not held", "failed")
    assert (metrics["status"] == "held") == (metrics["holds"]
                                              and not any(metrics["limit_violations"].values()))
    assert (metrics["status_reason"] is None) == (metrics["status"] == "held")
    if metrics["settling_time"] is not None and metrics["settling_time"] > 0:
        # Settling time (reported, not judged by): the error is above the bound on the row
        # just before it.
        before = t < t[0] + metrics["settling_time"] - 1e-12
        assert err[before][-1] > traj["bound"][before][-1]


def output_files(folder: Path) -> list[Path]:
    return sorted(p for p in folder.rglob("*") if p.is_file()) if folder.exists() else []


# --- help and version -------------------------------------------------------------------


@pytest.mark.parametrize("command", [[], ["demo"], ["track"]])
def test_help(command):
    out = run(*command, "--help")
    assert out.returncode == 0, out.stderr
    assert out.stdout.startswith("usage: transverse")
    if not command:
        assert "demo" in out.stdout and "track" in out.stdout
    else:
        assert "--out" in out.stdout


def test_version_of_the_installed_command():
    # A subprocess: the module's entry point (``raise SystemExit(main())``) as it is run.
    out = run_installed("--version")
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == f"transverse {tv.__version__}"
    assert out.stderr == ""


# --- demo -------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def demo(tmp_path_factory):
    """`transverse demo --no-animation`, otherwise its defaults, run once in an empty folder.

    Without the GIFs (a third of the run's time); test_track_animate_writes_a_gif checks
    that the command writes one, and test_plotting the GIFs of both vehicles.
    """
    cwd = tmp_path_factory.mktemp("demo")
    with pytest.MonkeyPatch.context() as mp:
        mp.chdir(cwd)  # the default --out is relative: ./transverse-demo
        out = run("demo", "--no-animation")
    return out, cwd / "transverse-demo"


def test_demo_exits_0_and_prints_a_summary_of_both_vehicles(demo):
    out, folder = demo
    assert out.returncode == 0, out.stderr
    # the table's rows (the lines after it that name a vehicle's limits have a colon)
    rows = {line.split()[0]: line.split() for line in out.stdout.splitlines()
            if line.split() and line.split()[0] in {"unicycle", "car"} and ":" not in line}
    assert set(rows) == {"unicycle", "car"}
    for row in rows.values():
        assert row[-2] == "yes"  # the precision holds after the transient
    assert f"files in {folder.resolve()}/" in out.stdout


@pytest.mark.parametrize("vehicle", ["unicycle", "car"])
def test_demo_writes_files_that_meet_the_precision(demo, vehicle):
    out, folder = demo
    assert out.returncode == 0, out.stderr
    folder = folder / vehicle
    assert {p.name for p in folder.iterdir()} == OUTPUTS  # --no-animation: no GIF

    traj = read_trajectory(folder / "trajectory.csv")
    check_header(traj, vehicle)
    t = traj["t"]
    assert np.all(np.diff(t) > 0)
    assert np.allclose(np.diff(t), 1e-2)  # the default 100 Hz sampled-data loop

    metrics = json.loads((folder / "metrics.json").read_text())
    # precision auto: what feasibility stated, rounded up (at least 0.2 m)
    need = metrics["feasibility"]["required_precision"]
    assert metrics["precision"] >= max(need, 0.2) and metrics["eps"] > 0
    assert metrics["holds"] is True and metrics["status"] == "held"
    assert metrics["max_position_error"] <= metrics["precision"]
    assert metrics["rate"] == 100
    # the vehicle's default limits, recorded and kept by the tracker's commands
    defaults = {"unicycle": tv.Unicycle, "car": tv.Car}[vehicle].default_limits()
    assert metrics["limits"] == defaults.as_dict()
    assert set(metrics["limit_violations"]) == set(defaults.as_dict()) - {"wheel_track"}
    assert not any(metrics["limit_violations"].values())
    from transverse.demo import DEMO_REFERENCES

    ref = tv.Reference.builtin(DEMO_REFERENCES[vehicle])  # the car's is unending: 20 s
    assert metrics["duration"] == pytest.approx(ref.duration or 20.0)
    assert metrics["vehicle"]["type"] == vehicle
    if vehicle == "car":
        assert metrics["vehicle"]["wheelbase"] > 0
    check_metrics_match_csv(metrics, traj)

    with Image.open(folder / "tracking.png") as png:
        png.verify()


# --- track ------------------------------------------------------------------------------


def test_track_unicycle_sideways(tmp_path):
    # judged from 3 s: a window given before the run (the predicted one, 8.9 s for the
    # precision auto gives here, is past this short run's end)
    out = run("track", "--vehicle", "unicycle", "--reference", "sideways", "--duration", 6,
              "--rate", 200, "--transient", 3, "--out", tmp_path)
    assert out.returncode == 0, out.stderr
    assert "unicycle" in out.stdout
    assert {p.name for p in tmp_path.iterdir()} == OUTPUTS
    traj = read_trajectory(tmp_path / "trajectory.csv")
    check_header(traj, "unicycle")
    metrics = json.loads((tmp_path / "metrics.json").read_text())
    check_metrics_match_csv(metrics, traj)
    assert metrics["holds"] and metrics["vehicle"]["type"] == "unicycle"
    assert "wheelbase" not in metrics["vehicle"]

    t, x, y, th = traj["t"], traj["x"], traj["y"], traj["theta"]
    assert np.allclose(np.diff(t), 1 / 200) and t[-1] == pytest.approx(6.0)
    # Default start: off the reference pose (0, 0, 0) by (-0.4, 0.3) m and 0.4 rad.
    assert [x[0], y[0], th[0]] == pytest.approx([-0.4, 0.3, 0.4])
    # The reference slides along +y at 0.3 m/s with heading 0.
    assert np.allclose(traj["ref_y"], 0.3 * t) and np.allclose(traj["ref_x"], 0.0)
    # A unicycle tracks its own pose.
    assert np.array_equal(traj["track_x"], x) and np.array_equal(traj["track_theta"], th)
    # Each row's controls are held until the next row: the unicycle drives an exact arc.
    v, w, dt = traj["v"][:-1], traj["omega"][:-1], np.diff(t)
    assert np.allclose(np.diff(th), w * dt, atol=1e-9)
    chord = v * dt * np.sinc(w * dt / (2 * np.pi))  # = 2 v sin(w dt / 2) / w
    mid = th[:-1] + w * dt / 2
    assert np.allclose(np.diff(x), chord * np.cos(mid), atol=1e-8)
    assert np.allclose(np.diff(y), chord * np.sin(mid), atol=1e-8)


@pytest.mark.parametrize("rate", [None, 1000])
def test_track_car_stop_and_go(tmp_path, rate):
    """Within a small car's limits, from the default start (not yet a circle or a line at
    wheelbase 0.4: the car leaves its chart or falls behind, issue 15's note); default rate
    100 Hz. 18 s: judged after the predicted transient, 14.2 s (it settles by 11.4 s)."""
    extra = [] if rate is None else ["--rate", rate]
    out = run("track", "--vehicle", "car", "--reference", "stop-and-go", "--duration", 18,
              "--wheelbase", 0.4, *extra, "--out", tmp_path)
    assert out.returncode == 0, out.stderr
    assert {p.name for p in tmp_path.iterdir()} == OUTPUTS
    traj = read_trajectory(tmp_path / "trajectory.csv")
    check_header(traj, "car")
    assert np.all(np.diff(traj["t"]) > 0) and traj["t"][-1] == pytest.approx(18.0)
    metrics = json.loads((tmp_path / "metrics.json").read_text())
    check_metrics_match_csv(metrics, traj)
    assert metrics["holds"] and metrics["max_position_error"] <= metrics["precision"]
    assert metrics["vehicle"]["type"] == "car" and metrics["vehicle"]["wheelbase"] == 0.4
    assert metrics["rate"] == (100.0 if rate is None else rate)
    assert metrics["max_abs_v"] == pytest.approx(np.abs(traj["v"]).max())
    assert metrics["max_abs_v"] <= metrics["limits"]["max_speed"]
    assert np.all(np.abs(traj["steer"]) <= metrics["limits"]["max_steer"] + 1e-12)
    # the reference moves along x only, forward, a metre per 6 s cycle
    assert np.allclose(traj["ref_y"], 0.0) and np.all(np.diff(traj["ref_x"]) >= -1e-12)
    assert traj["ref_x"][-1] == pytest.approx(3.0)


def test_track_reference_file_follows_the_file(tmp_path):
    circle = tv.Reference.builtin("circle")
    times = np.linspace(0.0, 5.0, 51)
    ref_csv = tmp_path / "circle.csv"
    circle.to_csv(ref_csv, times)
    out_dir = tmp_path / "out"
    # judged from 4 s, given (the predicted transient, 9.7 s, is past the file's end)
    out = run("track", "--vehicle", "unicycle", "--reference-file", ref_csv, "--rate", 200,
              "--transient", 4, "--out", out_dir)
    assert out.returncode == 0, out.stderr
    traj = read_trajectory(out_dir / "trajectory.csv")
    # Without --duration the run covers the file's time span.
    assert traj["t"][0] == 0.0 and traj["t"][-1] == pytest.approx(5.0)
    expected = circle.pose(traj["t"])
    assert np.allclose(traj["ref_x"], expected[:, 0], atol=1e-6)
    assert np.allclose(traj["ref_y"], expected[:, 1], atol=1e-6)
    assert np.allclose(traj["ref_theta"], expected[:, 2], atol=1e-6)
    check_metrics_match_csv(json.loads((out_dir / "metrics.json").read_text()), traj)


@pytest.mark.parametrize(("vehicle", "initial"),
                         [("unicycle", [0.5, -0.3, 0.2]), ("car", [-0.2, 0.1, 0.3, 0.25])])
def test_track_initial_is_the_first_row(tmp_path, vehicle, initial):
    # The car's value starts with a minus: still a value of --initial, not an option.
    out = run("track", "--vehicle", vehicle, "--reference", "line", "--duration", 1,
              "--rate", 1000, "--initial", ",".join(map(str, initial)), "--out", tmp_path)
    # 1 s ends before the transient predicted for this start: nothing is judged, so the
    # guarantee is not shown (exit 1), and the files are written
    assert out.returncode == 1, out.stderr
    assert json.loads((tmp_path / "metrics.json").read_text())["status"] == "not held"
    traj = read_trajectory(tmp_path / "trajectory.csv")
    config = HEADERS[vehicle][1:1 + len(initial)]
    assert [traj[c][0] for c in config] == initial


def test_track_transient_is_when_the_bound_is_judged_from(tmp_path):
    out = run("track", *UNICYCLE, "--reference", "circle", "--transient", 1.5, "--out",
              tmp_path)
    metrics = json.loads((tmp_path / "metrics.json").read_text())
    # 2 s from 0.5 m off: still converging at 1.5 s; exit 1 says the bound was not held
    assert out.returncode == (0 if metrics["status"] == "held" else 1), out.stderr
    assert metrics["transient_time"] == pytest.approx(1.5)
    assert metrics["transient_source"] == "given"
    check_metrics_match_csv(metrics, read_trajectory(tmp_path / "trajectory.csv"))
    assert "1.5-2.0" in out.stdout and "the transient given (--transient)" in out.stdout


def test_track_animate_writes_a_gif(tmp_path):
    out = run("track", "--vehicle", "unicycle", "--reference", "spin", "--duration", 2,
              "--rate", 200, "--transient", 1.5, "--animate", "--out", tmp_path)
    assert out.returncode == 0, out.stderr
    assert {p.name for p in tmp_path.iterdir()} == OUTPUTS | {"tracking.gif"}
    with Image.open(tmp_path / "tracking.gif") as gif:
        assert gif.format == "GIF" and gif.n_frames > 1


# --- bad input: exit 2, one line on stderr, no output -----------------------------------

GOOD_ROWS = [f"{t:g},{0.5 * t:g},0,0" for t in range(6)]


def reference_csv(header="t,x,y,theta", rows=GOOD_ROWS) -> str:
    return "\n".join([header, *rows]) + "\n"


BAD_FILES = {
    "unsorted": (reference_csv(rows=[GOOD_ROWS[i] for i in (0, 2, 1, 3, 4, 5)]),
                 "increasing"),
    "repeated": (reference_csv(rows=[*GOOD_ROWS[:3], GOOD_ROWS[2], *GOOD_ROWS[3:]]),
                 "increasing"),
    "missing-column": (reference_csv("t,x,y", [r.rsplit(",", 1)[0] for r in GOOD_ROWS]),
                       "theta"),
    "nan": (reference_csv(rows=[*GOOD_ROWS[:2], "2,nan,0,0", *GOOD_ROWS[3:]]), "finite"),
    "text": (reference_csv(rows=[*GOOD_ROWS[:2], "2,two,0,0", *GOOD_ROWS[3:]]),
             "not a number"),
}

UNICYCLE = ["--vehicle", "unicycle", "--duration", 2, "--rate", 200]
CAR = ["--vehicle", "car", "--duration", 2, "--rate", 1000]
TRAIN = ["--vehicle", "unicycle-trailers", "--duration", 2, "--rate", 1000]
BAD_TRACK = {
    "unknown vehicle": (["--vehicle", "boat", "--reference", "circle"], "boat"),
    "unknown reference": ([*UNICYCLE, "--reference", "nowhere"], "nowhere"),
    "two references": ([*UNICYCLE, "--reference", "circle", "--reference-file", "r.csv"],
                       "not allowed"),
    "no reference": (UNICYCLE, "required"),
    "zero precision": ([*UNICYCLE, "--reference", "circle", "--precision", 0], "--precision"),
    "negative precision": ([*UNICYCLE, "--reference", "circle", "--precision", -1],
                           "--precision"),
    "negative duration": (["--vehicle", "unicycle", "--reference", "circle",
                           "--duration", -5], "--duration"),
    "zero rate": (["--vehicle", "unicycle", "--reference", "circle", "--duration", 2,
                   "--rate", 0], "--rate"),
    "first tube below 1": (["--vehicle", "car", "--reference", "circle", "--duration", 2,
                            "--first-tube", 0.5], "first_tube must be >= 1"),
    "midpoint in the continuous loop": (["--vehicle", "unicycle", "--reference", "circle",
                                         "--duration", 2, "--continuous", "--midpoint"],
                                        "--midpoint and --no-midpoint apply to the sampled"),
    "missing file": ([*UNICYCLE, "--reference-file", "absent.csv"], "not found"),
    "3 values for a car": ([*CAR, "--reference", "circle", "--initial", "0,0,0"],
                           "4 values"),
    "initial not numbers": ([*UNICYCLE, "--reference", "circle", "--initial", "a,b,c"],
                            "--initial"),
    "steer at the limit": ([*CAR, "--reference", "circle", "--initial", "0,0,0,1.6"],
                           "steer"),
    "wheelbase for a unicycle": ([*UNICYCLE, "--reference", "circle", "--wheelbase", 0.5],
                                 "--wheelbase"),
    "zero wheelbase": ([*CAR, "--reference", "circle", "--wheelbase", 0], "--wheelbase"),
    "se2 chart for a car": ([*CAR, "--reference", "circle", "--chart", "se2"], "se2"),
    "heading bound too large": ([*UNICYCLE, "--reference", "circle", "--heading-bound", 2],
                                "heading_bound"),
    "hitch length 0": ([*TRAIN, "--reference", "line", "--hitches", "0.6,0"], "d2"),
    "hitch not a number": ([*TRAIN, "--reference", "line", "--hitches", "a"], "--hitches"),
    "no trailers": ([*TRAIN, "--reference", "line", "--trailers", 0], "--trailers"),
    "trailer count not an integer": ([*TRAIN, "--reference", "line", "--trailers", 1.5],
                                     "--trailers"),
    "trailers and hitches disagree": ([*TRAIN, "--reference", "line", "--trailers", 2,
                                       "--hitches", "0.6"], "--trailers"),
    "wrong number of angles": ([*TRAIN, "--reference", "line", "--initial", "0,0,0,0,0"],
                               "4 values"),
    "jack-knifed start": ([*TRAIN, "--reference", "line", "--initial", "0,0,0,1.8"],
                          "jack-knifed"),
    "hitches for a unicycle": ([*UNICYCLE, "--reference", "line", "--hitches", "0.6"],
                               "--hitches"),
    "negative funnel rate": ([*CAR, "--reference", "circle", "--funnel-rate", -1],
                             "--funnel-rate"),
    "negative transient": ([*UNICYCLE, "--reference", "circle", "--transient", -1],
                           "--transient"),
    "transient past the end": ([*UNICYCLE, "--reference", "circle", "--transient", 5],
                               "longer than the run"),
    "limit that does not apply": ([*UNICYCLE, "--reference", "circle", "--max-steer", 0.5],
                                  "--max-steer 0.5 does not apply"),
    "steer bound for a unicycle": ([*UNICYCLE, "--chart", "local", "--reference", "circle",
                                    "--steer-bound", 0.3], "steer_bound"),
    **{f"reference file {name}": ([*UNICYCLE, "--reference-file", f"{name}.csv"], word)
       for name, (_, word) in BAD_FILES.items()},
}


def check_refused(out: Outcome, word: str, out_dir: Path) -> None:
    assert out.returncode == 2, (out.stdout, out.stderr)
    lines = out.stderr.splitlines()
    assert len(lines) == 1, out.stderr
    assert lines[0].startswith("transverse ") and ": error: " in lines[0]
    assert word in lines[0]
    assert "Traceback" not in out.stderr
    assert out.warnings == []
    assert output_files(out_dir) == []


def in_a_folder_of_reference_files(folder: Path, monkeypatch) -> None:
    """Write the good and the bad reference files into ``folder`` and work there."""
    for name, (text, _) in BAD_FILES.items():
        (folder / f"{name}.csv").write_text(text)
    (folder / "r.csv").write_text(reference_csv())
    monkeypatch.chdir(folder)


@pytest.mark.parametrize("case", BAD_TRACK)
def test_track_refuses_bad_input(tmp_path, monkeypatch, case):
    in_a_folder_of_reference_files(tmp_path, monkeypatch)
    out = run("track", *BAD_TRACK[case][0], "--out", tmp_path / "out")
    check_refused(out, BAD_TRACK[case][1], tmp_path / "out")


def test_the_installed_command_refuses_bad_input_with_one_line_and_exit_status_2(tmp_path):
    # A subprocess: the status of main's TransverseError reaches the shell through the
    # module's entry point, with nothing else on stderr (no traceback, no warning).
    args, word = BAD_TRACK["reference file unsorted"]
    (tmp_path / "unsorted.csv").write_text(BAD_FILES["unsorted"][0])
    out = run_installed("track", *args, "--out", "out", cwd=tmp_path)
    check_refused(out, word, tmp_path / "out")


def test_the_good_reference_file_of_the_bad_input_tests_is_accepted(tmp_path, monkeypatch):
    # So each bad file above is refused for its one defect.
    in_a_folder_of_reference_files(tmp_path, monkeypatch)
    out = run("track", *UNICYCLE, "--reference-file", "r.csv", "--out", "out")
    # accepted, run and written (not refused: exit 2); 2 s end before the predicted
    # transient, so nothing is judged and the exit is 1
    assert out.returncode == 1, out.stderr
    assert "nothing to judge" in out.stderr
    assert {p.name for p in (tmp_path / "out").iterdir()} == OUTPUTS


@pytest.mark.parametrize("command", [["track", *UNICYCLE, "--reference", "circle"],
                                     ["demo", "--no-animation"]])
def test_an_output_folder_that_is_a_file_is_refused_before_running(tmp_path, command):
    blocker = tmp_path / "taken"
    blocker.write_text("not a folder\n")
    out = run(*command, "--out", blocker)
    check_refused(out, "not a folder", tmp_path / "nothing")
    assert blocker.read_text() == "not a folder\n"
    assert output_files(tmp_path) == [blocker]


@pytest.mark.parametrize(("args", "word"), [(["--precision", 0], "--precision"),
                                            (["--rate", -1], "--rate"),
                                            (["--precision", math.nan], "--precision")])
def test_demo_refuses_bad_input(tmp_path, args, word):
    out_dir = tmp_path / "out"
    out = run("demo", *args, "--out", out_dir)
    check_refused(out, word, out_dir)


def test_track_a_unicycle_with_a_trailer(tmp_path):
    """The train's files and its limits, the hitch's too (its barrier looks as far ahead as
    the tractor needs to brake). Not yet so (issue 15's note): that it holds."""
    out = run("track", "--vehicle", "unicycle-trailers", "--trailers", "1", "--hitches", "0.6",
              "--reference", "line", "--duration", "6", "--out", str(tmp_path))
    metrics = json.loads((tmp_path / "metrics.json").read_text())
    assert out.returncode == (0 if metrics["status"] == "held" else 1), out.stderr
    header = (tmp_path / "trajectory.csv").read_text().splitlines()[0].split(",")
    assert header[:5] == ["t", "x", "y", "theta", "theta_1"]
    assert {"track_x", "track_y", "track_theta"} <= set(header)
    metrics = json.loads((tmp_path / "metrics.json").read_text())
    assert metrics["vehicle"]["type"] == "unicycle-trailers"
    assert metrics["vehicle"]["hitches"] == [0.6]
    assert metrics["status"] in {"held", "not held"}
    assert "max_hitch" in metrics["limit_violations"]
    assert not any(metrics["limit_violations"].values())
