"""A corpus of malformed inputs over every entry point, each checked against the contract.

The contract (issue 18): on the command line, bad input gets one line on stderr naming the
problem, exit status 2, no traceback, no warning, and nothing left in the output folder
(not even the folder); in Python, a :class:`~transverse.errors.TransverseError` subclass
whose message names the argument. Every case here is refused by the checks made before any
work (milliseconds), so the whole corpus runs in seconds.

The entry points: reference CSV files, map files (JSON and ROS YAML + image), every flag of
``track``, ``plan``, ``compare`` and ``demo``, and the Python API (``simulate``, the tracker
factory, ``Reference``, ``Map``, the vehicles).
"""

from __future__ import annotations

import json
import warnings
from pathlib import Path

import numpy as np
import pytest
from test_cli import output_files, run
from test_maps import Raw, block_image, write_pgm, write_ros

import transverse as tv
from transverse.planning import Map
from transverse.vehicles import make_vehicle

# --- the contract -----------------------------------------------------------------------


def check_cli_refuses(args: list, words: list[str], out_dir: Path) -> None:
    """``transverse ARGS --out OUT_DIR`` is refused by the contract: exit 2, one line
    containing each of ``words``, no traceback or warning, no file and no new folder."""
    existed = out_dir.exists()
    out = run(*args, "--out", out_dir)
    assert out.returncode == 2, (out.stdout, out.stderr)
    lines = out.stderr.splitlines()
    assert len(lines) == 1, out.stderr
    assert lines[0].startswith("transverse") and ": error: " in lines[0], lines[0]
    for word in words:
        assert word in lines[0], (word, lines[0])
    assert "Traceback" not in out.stderr
    assert out.warnings == [], out.warnings
    assert output_files(out_dir) == []
    assert out_dir.exists() == existed, "the output folder was left behind"


def check_python_refuses(call, words: list[str]) -> None:
    """``call()`` raises a TransverseError of one line naming each of ``words``, and warns
    nothing."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(tv.TransverseError) as info:
            call()
    text = str(info.value)
    assert "\n" not in text, text
    for word in words:
        assert word in text, (word, text)


# --- text that is not a finite decimal number -------------------------------------------

#: what a user may type where a number is expected, each refused
NOT_NUMBERS = ["1_0", "nan", "inf", "-inf", "1e400", "abc", "", "0x10", "1,5", "--"]


# --- reference CSV files ----------------------------------------------------------------

HEADER = "t,x,y,theta"
ROWS = [f"{k * 0.1:.1f},{0.05 * k:g},0,0" for k in range(10)]


def csv_text(rows=ROWS, header=HEADER) -> str:
    return "\n".join([header, *rows]) + "\n"


def with_row(index: int, row: str) -> str:
    rows = list(ROWS)
    rows[index] = row
    return csv_text(rows)


def with_velocity(index: int, values: str) -> str:
    rows = [f"{r},0.5,0,0" for r in ROWS]
    rows[index] = f"{ROWS[index]},{values}"
    return csv_text(rows, HEADER + ",vx,vy,omega")


def with_value(index: int, column: int, text: str) -> str:
    """The good file with row ``index``'s value in ``column`` (0 = t) replaced by ``text``."""
    fields = ROWS[index].split(",")
    fields[column] = text
    return with_row(index, ",".join(fields))


BAD_CSV = {
    # a value that is no finite decimal number, in each column
    **{f"{name} {text!r}": (with_value(3, column, text), ["line 5", f"'{name}'"])
       for column, name in enumerate(("x", "y", "theta"), start=1)
       for text in ["1_0", "nan", "inf", "abc", "0x10", "1e400"]},
    "t '1_0'": (with_row(3, "1_0,0.15,0,0"), ["line 5", "'t'"]),
    # values beyond the ceilings (scipy's spline fit fails on 1e308)
    "x 1e308": (with_row(4, "0.4,1e308,0,0"), ["line 6", "'x'", "ceiling"]),
    "x -1e308": (with_row(4, "0.4,-1e308,0,0"), ["line 6", "'x'", "ceiling"]),
    "y 2e6": (with_row(4, "0.4,0.2,2e6,0"), ["line 6", "'y'", "1e+06"]),
    "theta 1e7": (with_row(4, "0.4,0.2,0,1e7"), ["line 6", "'theta'", "ceiling"]),
    "t 1e300": (csv_text([f"{k}e300,0,0,0" for k in range(6)]), ["'t'", "ceiling"]),
    "t -1e11": (with_row(0, "-1e11,0,0,0"), ["line 2", "'t'", "1e+10"]),
    # time spacing
    "t 1e-300 apart": (csv_text([f"{k}e-300,0,0,0" for k in range(6)]),
                       ["line 3", "apart"]),
    "t 1e-7 apart": (csv_text(["0,0,0,0", "1e-7,0,0,0", "1,0,0,0", "2,0,0,0", "3,0,0,0"]),
                     ["line 3", "1e-07 s after"]),
    "t repeated": (with_row(4, "0.3,0.2,0,0"), ["line 6", "strictly increasing"]),
    "t decreasing": (with_row(4, "0.1,0.2,0,0"), ["line 6", "strictly increasing"]),
    # motion between rows beyond the ceilings
    "heading spike 1e6 rad": (with_row(5, "0.5,0.25,0,1e6"), ["line 7", "theta jumps"]),
    "heading jump 10 rad": (with_row(5, "0.5,0.25,0,10"), ["line 7", "theta jumps"]),
    "speed 2e6 m/s": (csv_text([f"{k * 0.1:.1f},{2e5 * k:g},0,0" for k in range(6)]),
                      ["line 3", "moves at", "1000 m/s"]),
    "position jump": (with_row(5, "0.5,500,0,0"), ["line 7", "moves at"]),
    "acceleration spike": (with_row(5, "0.5,80,0,0"), ["line 7", "accelerates at"]),
    "turn rate": (csv_text([f"{k * 1e-3:g},0,0,{3 * (k % 2)}" for k in range(6)]),
                  ["turns at", "rad/s"]),
    "vx 1e308": (with_velocity(2, "1e308,0,0"), ["line 4", "'vx'", "ceiling"]),
    "vy 5e3": (with_velocity(2, "0.5,5e3,0"), ["line 4", "'vy'", "m/s"]),
    "omega 1e4": (with_velocity(2, "0.5,0,1e4"), ["line 4", "'omega'", "rad/s"]),
    "omega nan": (with_velocity(2, "0.5,0,nan"), ["line 4", "'omega'", "not finite"]),
    # structure
    "empty": ("", ["empty"]),
    "comments only": ("# nothing\n", ["only comments"]),
    "no theta": (csv_text([r.rsplit(",", 1)[0] for r in ROWS], "t,x,y"), ["theta"]),
    "unknown column": (csv_text([f"{r},1" for r in ROWS], HEADER + ",speed"), ["'speed'"]),
    "repeated column": (csv_text([f"{r},1" for r in ROWS], HEADER + ",x"), ["more than once"]),
    "partial velocity": (csv_text([f"{r},1,1" for r in ROWS], HEADER + ",vx,vy"), ["omega"]),
    "short row": (with_row(2, "0.2,0.1,0"), ["line 4", "expected 4 values"]),
    "long row": (with_row(2, "0.2,0.1,0,0,0"), ["line 4", "expected 4 values"]),
    "empty field": (with_row(2, "0.2,,0,0"), ["line 4", "'x'"]),
    "too few rows": (csv_text(ROWS[:4]), ["4 data rows"]),
}


@pytest.fixture
def csv_folder(tmp_path, monkeypatch):
    """A folder holding each bad reference file as NAME.csv; the tests work in it."""
    for i, (text, _) in enumerate(BAD_CSV.values()):
        (tmp_path / f"bad{i}.csv").write_text(text)
    (tmp_path / "binary.csv").write_bytes(b"\xff\xfe\x00t,x")
    (tmp_path / "folder.csv").mkdir()
    monkeypatch.chdir(tmp_path)
    return tmp_path


CSV_CASES = list(BAD_CSV)


@pytest.mark.parametrize("case", CSV_CASES)
def test_bad_reference_file_in_python(csv_folder, case):
    path = csv_folder / f"bad{CSV_CASES.index(case)}.csv"
    check_python_refuses(lambda: tv.Reference.from_csv(path), [str(path), *BAD_CSV[case][1]])


@pytest.mark.parametrize("case", CSV_CASES)
def test_bad_reference_file_on_the_command_line(csv_folder, case):
    name = f"bad{CSV_CASES.index(case)}.csv"
    check_cli_refuses(["track", "--vehicle", "unicycle", "--reference-file", name],
                      [name, *BAD_CSV[case][1]], csv_folder / "out")


@pytest.mark.parametrize(("name", "words"), [("absent.csv", ["not found"]),
                                             ("folder.csv", ["is a folder"]),
                                             ("binary.csv", ["cannot read"])])
def test_reference_file_that_cannot_be_read(csv_folder, name, words):
    check_python_refuses(lambda: tv.Reference.from_csv(name), [name, *words])
    check_cli_refuses(["track", "--vehicle", "car", "--reference-file", name], [name, *words],
                      csv_folder / "out")


@pytest.mark.parametrize("path", [None, 42, 1.5, ["a.csv"]])
def test_reference_path_that_is_not_a_path(path):
    check_python_refuses(lambda: tv.Reference.from_csv(path), ["path", repr(path)])


# --- maps: JSON -------------------------------------------------------------------------


def json_map(**keys) -> str:
    data = {"bounds": [0, 0, 10, 10], "obstacles": [{"circle": [5, 5, 1]}],
            "start": [1, 1, 0], "goal": [9, 9, 0], **keys}
    return json.dumps({k: v for k, v in data.items() if v is not None})


BAD_JSON = {
    "bounds 1e308": (json_map(bounds=[0, 0, 1e308, 10]), ["bounds", "ceiling"]),
    "bounds -1e7": (json_map(bounds=[-1e7, 0, 10, 10]), ["bounds", "1e+06"]),
    "bounds side 1e-300": (json_map(bounds=[0, 0, 1e-300, 10]), ["bounds", "smallest side"]),
    "bounds side 1e-6": (json_map(bounds=[0, 0, 10, 1e-6]), ["bounds", "smallest side"]),
    "bounds NaN": ('{"bounds": [0, 0, NaN, 1], "obstacles": []}', ["bounds", "non-finite"]),
    "bounds Infinity": ('{"bounds": [0, 0, Infinity, 1], "obstacles": []}',
                        ["bounds", "non-finite"]),
    "bounds string": (json_map(bounds=[0, 0, "10", 10]), ["bounds", "expected a number"]),
    "bounds boolean": (json_map(bounds=[0, 0, True, 10]), ["bounds", "expected a number"]),
    "bounds 3 numbers": (json_map(bounds=[0, 0, 10]), ["bounds must be 4 numbers"]),
    "bounds reversed": (json_map(bounds=[10, 0, 0, 10]), ["xmin (10) must be < xmax (0)"]),
    "no bounds": (json_map(bounds=None), ["missing key 'bounds'"]),
    "no obstacles": (json_map(obstacles=None), ["missing key 'obstacles'"]),
    "obstacles object": (json_map(obstacles={}), ["'obstacles' must be a list"]),
    "circle radius 0": (json_map(obstacles=[{"circle": [1, 1, 0]}]), ["radius must be > 0"]),
    "circle 2 numbers": (json_map(obstacles=[{"circle": [1, 1]}]), ["3 numbers [x, y, r]"]),
    "polygon 2 points": (json_map(obstacles=[{"polygon": [[0, 0], [1, 1]]}]),
                         ["at least 3 distinct points"]),
    "polygon bow-tie": (json_map(obstacles=[{"polygon": [[0, 0], [1, 1], [1, 0], [0, 1]]}]),
                        ["self-intersecting"]),
    "unknown obstacle": (json_map(obstacles=[{"rect": [0, 0, 1, 1]}]), ["'rect'"]),
    "start 2 numbers": (json_map(start=[1, 1]), ["start must be 3 numbers"]),
    "start x 1e300": (json_map(start=[1e300, 1, 0]), ["start", "x = 1e+300", "ceiling"]),
    "goal theta 1e7": (json_map(goal=[9, 9, 1e7]), ["goal", "theta", "ceiling"]),
    "goal string": (json_map(goal=[9, 9, "north"]), ["goal", "expected a number"]),
    "not JSON": ('{"bounds": [0, 0, 1, 1],\n "obstacles": [,]}', ["line 2", "invalid JSON"]),
    "a list": ("[1, 2]", ["top level must be a JSON object"]),
}
JSON_CASES = list(BAD_JSON)


@pytest.fixture
def map_folder(tmp_path, monkeypatch):
    """A folder with each bad JSON map as badN.json, a good one, ROS maps made by the
    tests, a folder named like a map; the tests work in it."""
    for i, (text, _) in enumerate(BAD_JSON.values()):
        (tmp_path / f"bad{i}.json").write_text(text)
    (tmp_path / "good.json").write_text(json_map())
    (tmp_path / "folder.json").mkdir()
    monkeypatch.chdir(tmp_path)
    return tmp_path


@pytest.mark.parametrize("case", JSON_CASES)
def test_bad_json_map_in_python(map_folder, case):
    path = map_folder / f"bad{JSON_CASES.index(case)}.json"
    check_python_refuses(lambda: Map.load(path), [str(path), *BAD_JSON[case][1]])


@pytest.mark.parametrize("case", JSON_CASES)
def test_bad_json_map_on_the_command_line(map_folder, case):
    name = f"bad{JSON_CASES.index(case)}.json"
    check_cli_refuses(["plan", "--map", name], [name, *BAD_JSON[case][1]],
                      map_folder / "out")


@pytest.mark.parametrize(("name", "words"), [("absent.json", ["file not found"]),
                                             ("folder.json", ["is a folder"])])
def test_map_file_that_cannot_be_read(map_folder, name, words):
    check_python_refuses(lambda: Map.load(name), [name, *words])
    check_cli_refuses(["plan", "--map", name], [name, *words], map_folder / "out")


# --- maps: ROS YAML + image -------------------------------------------------------------

BAD_ROS = {
    "resolution 1e-300": ({"resolution": 1e-300}, ["resolution 1e-300", "outside"]),
    "resolution 1e-5": ({"resolution": 1e-5}, ["resolution", "[0.0001, 1000]"]),
    "resolution 1e4": ({"resolution": 1e4}, ["resolution 10000", "outside"]),
    "resolution 0": ({"resolution": 0}, ["resolution must be > 0"]),
    "resolution -1": ({"resolution": -1}, ["resolution must be > 0"]),
    "resolution text": ({"resolution": "fine"}, ["resolution: expected a number"]),
    "resolution 1_0 as text": ({"resolution": "1_0"}, ["resolution: expected a number"]),
    "resolution nan as text": ({"resolution": "nan"}, ["resolution: expected a number"]),
    "resolution 1_0": ({"resolution": Raw("1_0")}, ["resolution: expected a number, got '1_0'"]),
    "resolution 0x1": ({"resolution": Raw("0x1")}, ["resolution: expected a number, got '0x1'"]),
    "negate 0x1": ({"negate": Raw("0x1")}, ["negate must be 0 or 1, got '0x1'"]),
    "occupied_thresh 6_5e-1": ({"occupied_thresh": Raw("6_5e-1")}, ["occupied_thresh"]),
    "resolution .inf": ({"resolution": Raw(".inf")}, ["resolution: non-finite"]),
    "origin x 1e300": ({"origin": [1e300, 0, 0]}, ["origin", "x = 1e+300"]),
    "origin y -2e6": ({"origin": [0, -2e6, 0]}, ["origin", "y = -2e+06"]),
    "origin yaw 1e7": ({"origin": [0, 0, 1e7]}, ["origin", "yaw"]),
    "origin .nan": ({"origin": Raw("[0, .nan, 0]")}, ["origin: non-finite"]),
    "origin 2 numbers": ({"origin": [0, 0]}, ["origin must be [x, y, yaw]"]),
    "grid beyond the ceiling": ({"resolution": 999, "origin": [9.99e5, 0, 0]},
                                ["reaches", "beyond the ceiling"]),
    "image is a folder": ({"image": "pictures"}, ["pictures is a folder"]),
    "image missing": ({"image": "absent.pgm"}, ["absent.pgm not found"]),
    "image not a picture": ({"image": "junk.pgm"}, ["cannot read image file"]),
    "image a number": ({"image": 3}, ["'image' must be a file name"]),
    "negate 2": ({"negate": 2}, ["negate must be 0 or 1"]),
    "occupied_thresh 1.5": ({"occupied_thresh": 1.5}, ["occupied_thresh must be in [0, 1]"]),
    "free_thresh above occupied": ({"free_thresh": 0.7}, ["must be below occupied_thresh"]),
    "mode unknown": ({"mode": "fancy"}, ["mode must be one of"]),
    "missing resolution": ({"resolution": None}, ["missing key resolution"]),
    "start 1e300": ({"start": [1e300, 0, 0]}, ["start", "ceiling"]),
    "goal nan": ({"goal": Raw("[1, .nan, 0]")}, ["goal", "non-finite"]),
}
ROS_CASES = list(BAD_ROS)


def ros_map(folder: Path, case: str) -> Path:
    write_pgm(folder / "grid.pgm", block_image())
    (folder / "junk.pgm").write_bytes(b"P5\nthis is not a picture")
    (folder / "pictures").mkdir(exist_ok=True)
    return write_ros(folder, **BAD_ROS[case][0])


@pytest.mark.parametrize("case", ROS_CASES)
def test_bad_ros_map_in_python(tmp_path, case):
    path = ros_map(tmp_path, case)
    check_python_refuses(lambda: Map.load(path), [str(path), *BAD_ROS[case][1]])


@pytest.mark.parametrize("case", ROS_CASES[:8])
def test_bad_ros_map_on_the_command_line(tmp_path, case):
    path = ros_map(tmp_path, case)
    check_cli_refuses(["plan", "--map", path], [path.name, *BAD_ROS[case][1]],
                      tmp_path / "out")


# --- every numeric flag: text that is no number -----------------------------------------

#: the numeric flags of each command, with the arguments that make the rest of it valid
#: (the parse fails first, so those need only parse)
NUMERIC_FLAGS = {
    "track": (["--vehicle", "car", "--reference", "circle"],
              ["--precision", "--duration", "--rate", "--gain", "--heading-bound",
               "--steer-bound", "--funnel-rate", "--first-tube", "--noise", "--delay",
               "--friction", "--transient", "--wheelbase", "--max-speed", "--max-accel",
               "--max-turn-rate", "--max-turn-accel", "--max-steer", "--max-steer-rate",
               "--max-hitch"]),
    "plan": (["--map", "m.json"],
             ["--precision", "--margin", "--time-limit", "--speed", "--rate", "--wheelbase",
              "--max-speed", "--max-accel", "--max-steer"]),
    "compare": ([], ["--precision", "--rate", "--duration", "--transient", "--max-speed",
                     "--max-turn-rate"]),
    "demo": ([], ["--precision", "--rate", "--max-speed", "--max-steer"]),
}
TEXT_CASES = [(command, flag, text) for command, (_, flags) in NUMERIC_FLAGS.items()
              for flag in flags for text in NOT_NUMBERS[:6]]


@pytest.mark.parametrize(("command", "flag", "text"), TEXT_CASES)
def test_a_numeric_flag_refuses_text_that_is_no_finite_number(tmp_path, command, flag, text):
    base, _ = NUMERIC_FLAGS[command]
    check_cli_refuses([command, *base, f"{flag}={text}"], [flag, text], tmp_path / "out")


@pytest.mark.parametrize(("command", "flag", "text"),
                         [(c, f, t) for c, f in [("track", "--trailers"), ("plan", "--seed"),
                                                 ("plan", "--trailers")]
                          for t in ["1_0", "1.5", "nan", "", "1e3", "9" * 30]])
def test_an_integer_flag_refuses_what_is_no_whole_number(tmp_path, command, flag, text):
    base = (["--vehicle", "unicycle-trailers", "--reference", "line"] if command == "track"
            else ["--map", "m.json", "--vehicle", "unicycle-trailers"])
    check_cli_refuses([command, *base, f"{flag}={text}"], [flag, "whole number"],
                      tmp_path / "out")


# --- track: values out of range, and combinations ---------------------------------------

UNI = ["--vehicle", "unicycle", "--reference", "circle", "--duration", "2"]
CAR = ["--vehicle", "car", "--reference", "circle", "--duration", "2"]
UTRAIN = ["--vehicle", "unicycle-trailers", "--reference", "line", "--duration", "2"]
CTRAIN = ["--vehicle", "car-trailers", "--reference", "line", "--duration", "2"]

BAD_TRACK = {
    # precision: the stated range, machine resolution
    "precision 1e-300": ([*UNI, "--precision", "1e-300"], ["--precision 1e-300", "1e-06"]),
    "precision 1e-7": ([*UNI, "--precision", "1e-7"], ["--precision", "outside"]),
    "precision 1e308": ([*UNI, "--precision", "1e308"], ["--precision 1e+308", "1000"]),
    "precision 2e3": ([*UNI, "--precision", "2e3"], ["--precision", "outside"]),
    "precision 0": ([*UNI, "--precision", "0"], ["--precision"]),
    "precision -0.2": ([*UNI, "--precision=-0.2"], ["--precision"]),
    "precision auto2": ([*UNI, "--precision", "auto2"], ["--precision", "'auto2'"]),
    # rate and duration: at least one step, at most the ceiling
    "rate 0.001": ([*UNI, "--rate", "0.001"], ["0.001 Hz", "at least one"]),
    "rate 0": ([*UNI, "--rate", "0"], ["--rate"]),
    "rate -100": ([*UNI, "--rate=-100"], ["--rate"]),
    "rate 1e6": ([*UNI, "--rate", "1e6"], ["--rate 1e+06", "ceiling"]),
    "rate 1e308": ([*UNI, "--rate", "1e308"], ["--rate", "ceiling"]),
    "duration 1e-9": (["--vehicle", "unicycle", "--reference", "circle", "--duration", "1e-9",
                       "--rate", "100"], ["1e-09 s", "at least one"]),
    "duration 1e308": (["--vehicle", "unicycle", "--reference", "circle", "--duration",
                        "1e308"], ["1e+308 s", "ceiling 1e+07"]),
    "duration 1e6 at 100 Hz": (["--vehicle", "unicycle", "--reference", "circle",
                                "--duration", "1e6"], ["1e+08 control steps", "ceiling"]),
    "duration 0": (["--vehicle", "unicycle", "--reference", "circle", "--duration", "0"],
                   ["--duration"]),
    "duration -5": (["--vehicle", "unicycle", "--reference", "circle", "--duration=-5"],
                    ["--duration"]),
    "continuous 1e5 s": (["--vehicle", "unicycle", "--reference", "circle", "--duration",
                          "1e5", "--continuous"], ["--continuous", "ceiling"]),
    "continuous 1e-4 s": (["--vehicle", "unicycle", "--reference", "circle", "--duration",
                           "1e-4", "--continuous"], ["--continuous", "at least one"]),
    "duration past the reference": (["--vehicle", "unicycle", "--reference", "tour",
                                     "--duration", "50"], ["50"]),
    # gain and the tube
    "gain 0": ([*UNI, "--gain", "0"], ["--gain"]),
    "gain -1": ([*UNI, "--gain=-1"], ["--gain"]),
    "gain 1e300": ([*UNI, "--gain", "1e300"], ["--gain 1e+300", "1000"]),
    "funnel rate -1": ([*CAR, "--funnel-rate=-1"], ["--funnel-rate"]),
    "funnel rate 1e300": ([*CAR, "--funnel-rate", "1e300"], ["--funnel-rate", "outside"]),
    "first tube 1e300": ([*CAR, "--first-tube", "1e300"], ["--first-tube 1e+300", "ceiling"]),
    "heading bound 2": ([*UNI, "--heading-bound", "2"], ["heading_bound"]),
    "heading bound 0": ([*UNI, "--heading-bound", "0"], ["heading_bound"]),
    "heading bound -1": ([*UNI, "--heading-bound=-1"], ["heading_bound"]),
    "steer bound for a unicycle": ([*UNI, "--chart", "local", "--steer-bound", "0.3"],
                                   ["steer_bound"]),
    # charts
    "chart polar": ([*UNI, "--chart", "polar"], ["'polar'", "se2, local, global"]),
    "chart se2 for a car": ([*CAR, "--chart", "se2"], ["se2", "unicycle, not a car"]),
    "chart polar for a car": ([*CAR, "--chart", "polar"], ["'polar'", "local"]),
    "chart empty": ([*UNI, "--chart", ""], ["''", "se2, local, global"]),
    # the vehicle's shape
    "wheelbase 1e-300": ([*CAR, "--wheelbase", "1e-300"], ["--wheelbase 1e-300", "[0.01"]),
    "wheelbase 1e300": ([*CAR, "--wheelbase", "1e300"], ["--wheelbase", "100] m"]),
    "wheelbase 0": ([*CAR, "--wheelbase", "0"], ["--wheelbase"]),
    "wheelbase for a train of a unicycle": ([*UTRAIN, "--wheelbase", "0.5"], ["--wheelbase"]),
    "trailers 6": ([*UTRAIN, "--trailers", "6"], ["--trailers 6", "at most 3"]),
    "trailers 20": ([*UTRAIN, "--trailers", "20"], ["--trailers 20", "at most 3"]),
    # 4 unicycle trailers (n = 7) build in ~5 minutes: refused up front, like a hang
    "trailers 4": ([*UTRAIN, "--trailers", "4"], ["--trailers 4", "at most 3", "minutes"]),
    "car trailers 5": ([*CTRAIN, "--trailers", "5"], ["--trailers 5", "at most 2"]),
    "car trailers 3": ([*CTRAIN, "--trailers", "3"], ["--trailers 3", "at most 2"]),
    "trailers 0": ([*UTRAIN, "--trailers", "0"], ["--trailers"]),
    "trailers -1": ([*UTRAIN, "--trailers=-1"], ["--trailers"]),
    "trailers for a car": ([*CAR, "--trailers", "1"], ["--trailers"]),
    "six hitches": ([*UTRAIN, "--hitches", "0.6,0.6,0.6,0.6,0.6,0.6"], ["--hitches", "at most 3"]),
    "hitch 0": ([*UTRAIN, "--hitches", "0.6,0"], ["--hitches", "d2"]),
    "hitch -0.6": ([*UTRAIN, "--hitches=-0.6"], ["--hitches", "d1"]),
    "hitch 1e-300": ([*UTRAIN, "--hitches", "1e-300"], ["--hitches", "outside"]),
    "hitch 1e300": ([*UTRAIN, "--hitches", "1e300"], ["--hitches", "outside"]),
    **{f"hitch {t!r}": ([*UTRAIN, f"--hitches={t}"], ["--hitches"])
       for t in ["1_0", "nan", "inf", "0.6,,0.6", "0.6,", "a"]},
    "hitches disagree with trailers": ([*UTRAIN, "--trailers", "2", "--hitches", "0.6"],
                                       ["--trailers 2", "1 lengths"]),
    # the initial configuration
    "initial 1e300": ([*UNI, "--initial", "1e300,0,0"], ["--initial", "x = 1e+300", "1e+06"]),
    "initial y -2e6": ([*UNI, "--initial=0,-2e6,0"], ["--initial", "y = -2e+06"]),
    "initial theta 1e300": ([*UNI, "--initial", "0,0,1e300"], ["--initial", "theta"]),
    "initial car steer 1e7": ([*CAR, "--initial", "0,0,0,1e7"], ["--initial", "steer"]),
    "initial train angle 1e7": ([*UTRAIN, "--initial", "0,0,0,1e7"], ["--initial", "theta_1"]),
    **{f"initial {t!r}": ([*UNI, f"--initial={t}"], ["--initial"])
       for t in ["1_0,0,0", "nan,0,0", "0,inf,0", "0,0", "0,0,0,0", "a,b,c", "", "0,,0",
                 "0;0;0", "1e400,0,0"]},
    "initial 3 values for a car": ([*CAR, "--initial", "0,0,0"], ["4 values"]),
    "initial steer at pi/2": ([*CAR, "--initial", "0,0,0,1.6"], ["steer"]),
    # the loop's flags together
    "midpoint and no-midpoint": ([*UNI, "--midpoint", "--no-midpoint"], ["contradict"]),
    "midpoint with continuous": ([*UNI, "--continuous", "--midpoint"], ["--continuous"]),
    "physics with continuous": ([*UNI, "--physics", "--continuous"], ["--continuous"]),
    "noise without physics": ([*UNI, "--noise", "0.01"], ["--noise", "--physics"]),
    "delay without physics": ([*UNI, "--delay", "0.01"], ["--delay", "--physics"]),
    "friction without physics": ([*UNI, "--friction", "0.5"], ["--friction", "--physics"]),
    "noise -1": ([*UNI, "--physics", "--noise=-1"], ["--noise", "outside"]),
    "noise 1e300": ([*UNI, "--physics", "--noise", "1e300"], ["--noise", "outside"]),
    "delay -1": ([*UNI, "--physics", "--delay=-1"], ["--delay", "outside"]),
    "delay longer than the run": ([*UNI, "--physics", "--delay", "5"], ["--delay 5", "2 s"]),
    "friction 0": ([*UNI, "--physics", "--friction", "0"], ["--friction", "outside"]),
    "friction 1e300": ([*UNI, "--physics", "--friction", "1e300"], ["--friction"]),
    "physics for a train": ([*UTRAIN, "--physics"], ["--physics"]),
    # the judgement's window
    "transient 0": ([*UNI, "--transient", "0"], ["--transient"]),
    "transient -1": ([*UNI, "--transient=-1"], ["--transient"]),
    "transient past the end": ([*UNI, "--transient", "5"], ["--transient 5",
                                                             "longer than the run"]),
    "transient 1e308": ([*UNI, "--transient", "1e308"], ["--transient", "longer than"]),
    # names
    "vehicle boat": (["--vehicle", "boat", "--reference", "circle"], ["boat"]),
    "reference nowhere": (["--vehicle", "unicycle", "--reference", "nowhere"], ["nowhere"]),
    "no reference": (["--vehicle", "unicycle"], ["required"]),
    "two references": ([*UNI, "--reference-file", "r.csv"], ["not allowed"]),
    "unknown flag": ([*UNI, "--wheels", "4"], ["--wheels"]),
    # a reference within the files' ceilings but faster than this vehicle
    "reference faster than the vehicle": (["--vehicle", "unicycle", "--reference-file",
                                           "fast.csv"], ["5 m/s", "max_speed 1.95"]),
}


def limit_cases(base: list, applies: dict[str, str]) -> dict[str, tuple]:
    """For each --max-* flag of a vehicle: zero, negative, beyond its ceiling or pi/2."""
    cases = {}
    for flag, big in applies.items():
        cases[f"{flag} 0"] = ([*base, flag, "0"], [flag])
        cases[f"{flag} -1"] = ([*base, f"{flag}=-1"], [flag])
        cases[f"{flag} {big}"] = ([*base, flag, big], [flag])
    return cases


BAD_TRACK.update(limit_cases(UNI, {"--max-speed": "1e300", "--max-accel": "1e300",
                                   "--max-turn-rate": "1e300", "--max-turn-accel": "1e300"}))
BAD_TRACK.update(limit_cases(CAR, {"--max-steer": "1.6", "--max-steer-rate": "1e300"}))
BAD_TRACK.update(limit_cases(UTRAIN, {"--max-hitch": "2"}))
BAD_TRACK["max steer for a unicycle"] = ([*UNI, "--max-steer", "0.5"], ["--max-steer",
                                                                         "does not apply"])
BAD_TRACK["max turn rate for a car"] = ([*CAR, "--max-turn-rate", "1"], ["--max-turn-rate"])


@pytest.mark.parametrize("case", BAD_TRACK)
def test_track_refuses(tmp_path, monkeypatch, case):
    (tmp_path / "r.csv").write_text(csv_text())
    (tmp_path / "fast.csv").write_text(csv_text([f"{k * 0.1:.1f},{0.5 * k:g},0,0"
                                                 for k in range(10)]))
    monkeypatch.chdir(tmp_path)
    args, words = BAD_TRACK[case]
    check_cli_refuses(["track", *args], words, tmp_path / "out")


# --- the output folder, for every command ----------------------------------------------

COMMANDS = {"track": ["track", *UNI], "plan": ["plan", "--map", "good.json"],
            "compare": ["compare", "--quick"], "demo": ["demo", "--no-animation"]}


def out_cases(tmp: Path) -> dict[str, Path]:
    (tmp / "a-file").write_text("taken\n")
    return {"proc": Path("/proc/transverse-out"), "under proc": Path("/proc/x/y"),
            "a file": tmp / "a-file", "under a file": tmp / "a-file" / "sub"}


@pytest.mark.parametrize("where", ["proc", "under proc", "a file", "under a file"])
@pytest.mark.parametrize("command", COMMANDS)
def test_an_output_folder_that_cannot_be_made_is_refused_before_any_work(
        tmp_path, monkeypatch, command, where):
    (tmp_path / "good.json").write_text(json_map())
    monkeypatch.chdir(tmp_path)
    folder = out_cases(tmp_path)[where]
    check_cli_refuses(COMMANDS[command], ["output folder"], folder)
    assert (tmp_path / "a-file").read_text() == "taken\n"


# --- plan: values out of range ----------------------------------------------------------

PLAN = ["plan", "--map", "good.json"]
BAD_PLAN = {
    "precision 1e-300": ([*PLAN, "--precision", "1e-300"], ["--precision", "outside"]),
    "precision 1e308": ([*PLAN, "--precision", "1e308"], ["--precision", "outside"]),
    "precision beyond the map": ([*PLAN, "--precision", "6"],
                                 ["--precision 6", "half the map's smaller side, 10 m"]),
    "precision 0": ([*PLAN, "--precision", "0"], ["--precision"]),
    "margin -1": ([*PLAN, "--margin=-1"], ["--margin"]),
    "margin beyond the map": ([*PLAN, "--margin", "6"], ["--margin 6"]),
    "margin 1e300": ([*PLAN, "--margin", "1e300"], ["--margin"]),
    "speed 0": ([*PLAN, "--speed", "0"], ["--speed"]),
    "speed 1e300": ([*PLAN, "--speed", "1e300"], ["--speed"]),
    "time limit 0": ([*PLAN, "--time-limit", "0"], ["--time-limit"]),
    "time limit 1e300": ([*PLAN, "--time-limit", "1e300"], ["--time-limit", "3600"]),
    "rate 0": ([*PLAN, "--rate", "0"], ["--rate"]),
    "rate 1e9": ([*PLAN, "--rate", "1e9"], ["--rate", "ceiling"]),
    "seed -1": ([*PLAN, "--seed=-1"], ["--seed"]),
    "seed 2**40": ([*PLAN, "--seed", str(2**40)], ["--seed"]),
    "heading north": ([*PLAN, "--heading", "north"], ["--heading", "'north'"]),
    "heading 1_0": ([*PLAN, "--heading", "1_0"], ["--heading", "'1_0'"]),
    "heading nan": ([*PLAN, "--heading", "nan"], ["--heading"]),
    "heading 1e300": ([*PLAN, "--heading", "1e300"], ["--heading", "ceiling"]),
    **{f"{flag} {t!r}": ([*PLAN, f"{flag}={t}"], [flag])
       for flag in ("--start", "--goal")
       for t in ["1e300,0,0", "0,0", "0,0,0,0", "nan,0,0", "1_0,1,0", "a,b,c", "", "0,0,1e7"]},
    "trailers 6": ([*PLAN, "--vehicle", "unicycle-trailers", "--trailers", "6"],
                   ["--trailers 6", "at most 3"]),
    "hitch 0": ([*PLAN, "--vehicle", "car-trailers", "--hitches", "0"], ["--hitches"]),
    "wheelbase 1e300": ([*PLAN, "--vehicle", "car", "--wheelbase", "1e300"], ["--wheelbase"]),
    "wheelbase for a unicycle": ([*PLAN, "--wheelbase", "0.5"], ["--wheelbase"]),
    "max speed 1e300": ([*PLAN, "--max-speed", "1e300"], ["--max-speed"]),
    "max steer for a unicycle": ([*PLAN, "--max-steer", "0.5"], ["--max-steer"]),
    "vehicle boat": ([*PLAN, "--vehicle", "boat"], ["boat"]),
    "planner unknown": ([*PLAN, "--planner", "nope"], ["'nope'", "rrtstar"]),
    "no map": (["plan"], ["--map"]),
}


@pytest.mark.parametrize("case", BAD_PLAN)
def test_plan_refuses(tmp_path, monkeypatch, case):
    (tmp_path / "good.json").write_text(json_map())
    monkeypatch.chdir(tmp_path)
    args, words = BAD_PLAN[case]
    check_cli_refuses(args, words, tmp_path / "out")


def test_plan_without_a_start_on_a_map_that_suggests_none(tmp_path, monkeypatch):
    (tmp_path / "bare.json").write_text(json_map(start=None))
    monkeypatch.chdir(tmp_path)
    check_cli_refuses(["plan", "--map", "bare.json"], ["--start is needed"], tmp_path / "out")


# --- compare and demo -------------------------------------------------------------------

BAD_COMPARE = {
    "precision 1e-300": (["--precision", "1e-300"], ["--precision", "outside"]),
    "precision 1e308": (["--precision", "1e308"], ["--precision", "outside"]),
    "rate 0.001": (["--rate", "0.001"], ["0.001 Hz", "at least one"]),
    "rate 1e6": (["--rate", "1e6"], ["--rate", "ceiling"]),
    "duration 1e308": (["--duration", "1e308"], ["--duration 1e+308", "ceiling"]),
    "duration 1e-9": (["--duration", "1e-9"], ["at least one"]),
    "duration 0": (["--duration", "0"], ["--duration"]),
    "transient 0": (["--transient", "0"], ["--transient"]),
    "transient beyond the duration": (["--duration", "4", "--transient", "5"],
                                      ["transient 5", "shorter than the duration 4"]),
    "unknown controller": (["--controllers", "pid"], ["'pid'"]),
    "unknown scenario": (["--scenarios", "moon"], ["'moon'"]),
    "empty controller name": (["--controllers", "kanayama,,dixon"], ["--controllers"]),
    "max steer": (["--max-steer", "0.5"], ["--max-steer", "does not apply"]),
    "max speed 1e300": (["--max-speed", "1e300"], ["--max-speed", "ceiling"]),
    "max speed 0": (["--max-speed", "0"], ["--max-speed"]),
}


@pytest.mark.parametrize("case", BAD_COMPARE)
def test_compare_refuses(tmp_path, case):
    args, words = BAD_COMPARE[case]
    check_cli_refuses(["compare", "--quick", *args], words, tmp_path / "out")


BAD_DEMO = {
    "precision 1e-300": (["--precision", "1e-300"], ["--precision", "outside"]),
    "precision 1e308": (["--precision", "1e308"], ["--precision", "outside"]),
    "precision auto2": (["--precision", "auto2"], ["--precision"]),
    "rate 0.01": (["--rate", "0.01"], ["--rate 0.01", "at least one"]),
    "rate 1e6": (["--rate", "1e6"], ["--rate", "ceiling"]),
    "rate 0": (["--rate", "0"], ["--rate"]),
    "max hitch": (["--max-hitch", "0.5"], ["--max-hitch", "does not apply"]),
    "max steer 2": (["--max-steer", "2"], ["--max-steer"]),
    "max turn rate 1e300": (["--max-turn-rate", "1e300"], ["--max-turn-rate", "ceiling"]),
}


@pytest.mark.parametrize("case", BAD_DEMO)
def test_demo_refuses(tmp_path, case):
    args, words = BAD_DEMO[case]
    check_cli_refuses(["demo", "--no-animation", *args], words, tmp_path / "out")


# --- the Python API ---------------------------------------------------------------------


@pytest.fixture(scope="module")
def tracker():
    return tv.Tracker.for_vehicle("unicycle", 0.2)


CIRCLE = tv.Reference.builtin("circle")
Q0 = [0.1, -0.1, 0.1]

BAD_SIMULATE = {
    "tracker None": (dict(tracker=None), ["tracker", "None"]),
    "tracker a name": (dict(tracker="unicycle"), ["tracker", "'unicycle'"]),
    "reference 42": (dict(reference=42), ["reference", "42"]),
    "reference None": (dict(reference=None), ["reference", "None"]),
    "reference unknown name": (dict(reference="nowhere"), ["nowhere"]),
    "max_substep 0": (dict(max_substep=0), ["max_substep", "0"]),
    "max_substep -1": (dict(max_substep=-1), ["max_substep", "-1"]),
    "max_substep nan": (dict(max_substep=float("nan")), ["max_substep"]),
    "max_substep text": (dict(max_substep="fine"), ["max_substep", "'fine'"]),
    "rtol 0": (dict(rtol=0), ["rtol"]),
    "atol -1": (dict(atol=-1), ["atol"]),
    "q0 shape (0, 3)": (dict(q0=np.zeros((0, 3))), ["q0", "(0, 3)"]),
    "q0 text": (dict(q0="abc"), ["q0", "'abc'"]),
    "q0 ragged": (dict(q0=[[0, 0, 0], [0]]), ["q0"]),
    "q0 of 2 values": (dict(q0=[0, 0]), ["q0", "(2,)"]),
    "q0 nan": (dict(q0=[np.nan, 0, 0]), ["q0", "nan"]),
    "q0 inf": (dict(q0=[[0, 0, 0], [0, np.inf, 0]]), ["q0", "inf"]),
    "q0 3-D": (dict(q0=np.zeros((2, 2, 3))), ["q0", "(2, 2, 3)"]),
    "q0 None": (dict(q0=None), ["q0"]),
    "t0 text": (dict(t0="x"), ["t0", "'x'"]),
    "t0 nan": (dict(t0=float("nan")), ["t0"]),
    "t0 before the reference": (dict(reference=tv.Reference.builtin("tour"), t0=-1.0),
                                ["t = -1", "before the start"]),
    "duration 0": (dict(duration=0), ["duration", "0"]),
    "duration -1": (dict(duration=-1), ["duration"]),
    "duration nan": (dict(duration=float("nan")), ["duration"]),
    "duration text": (dict(duration="long"), ["duration", "'long'"]),
    "duration past the reference": (dict(reference=tv.Reference.builtin("tour"),
                                         duration=100.0), ["duration 100", "end"]),
    "rate 0": (dict(rate=0), ["rate", "0"]),
    "rate -1": (dict(rate=-1), ["rate"]),
    "rate inf": (dict(rate=float("inf")), ["rate"]),
    "rate 1e-9": (dict(rate=1e-9), ["rate 1e-09", "at least one"]),
    "rate 1e12": (dict(rate=1e12), ["rate", "control steps"]),
    "alpha0 of 3 angles": (dict(alpha0=[0, 0, 0]), ["alpha0"]),
    "alpha0 nan": (dict(alpha0=[np.nan]), ["alpha0"]),
}


@pytest.mark.parametrize("case", BAD_SIMULATE)
def test_simulate_refuses(tracker, case):
    change, words = BAD_SIMULATE[case]
    kwargs = {"tracker": tracker, "reference": CIRCLE, "q0": Q0, "duration": 1.0,
              "rate": 100.0, **change}
    check_python_refuses(lambda: tv.simulate(**kwargs), words)


BAD_FACTORY = {
    "car wheels=4": (lambda: tv.Tracker.for_vehicle("car", wheels=4), ["wheels", "wheelbase"]),
    "unicycle unknown option": (lambda: tv.Tracker.for_vehicle("unicycle", speed=1),
                                ["speed", "chart"]),
    "make_vehicle wheels=4": (lambda: make_vehicle("car", wheels=4), ["wheels", "wheelbase"]),
    "make_vehicle boat": (lambda: make_vehicle("boat"), ["boat"]),
    "vehicle 42": (lambda: tv.Tracker.for_vehicle(42), ["vehicle", "42"]),
    "vehicle object with parameters": (lambda: tv.Tracker.for_vehicle(tv.Car(), wheelbase=1),
                                       ["wheelbase", "vehicle object"]),
    "chart polar": (lambda: tv.Tracker.for_vehicle("unicycle", chart="polar"),
                    ["'polar'", "se2, local, global"]),
    "chart se2 for a car": (lambda: tv.Tracker.for_vehicle("car", chart="se2"), ["se2", "car"]),
    "precision 1e-300": (lambda: tv.Tracker.for_vehicle("unicycle", 1e-300),
                         ["precision 1e-300", "1e-06"]),
    "precision 1e308": (lambda: tv.Tracker.for_vehicle("unicycle", 1e308),
                        ["precision 1e+308", "1000"]),
    "precision 0": (lambda: tv.Tracker.for_vehicle("unicycle", 0), ["precision"]),
    "precision nan": (lambda: tv.Tracker.for_vehicle("unicycle", float("nan")),
                      ["precision"]),
    "precision text": (lambda: tv.Tracker.for_vehicle("unicycle", "fine"),
                       ["precision", "'fine'"]),
    "gain 0": (lambda: tv.Tracker.for_vehicle("unicycle", gain=0), ["gain"]),
    "heading_bound 2": (lambda: tv.Tracker.for_vehicle("unicycle", heading_bound=2),
                        ["heading_bound"]),
    "auto misspelt": (lambda: tv.tracker_for_reference("unicycle", CIRCLE, "automatic"),
                      ["precision", "'automatic'"]),
    "reference precision 1e-300": (lambda: tv.tracker_for_reference("unicycle", CIRCLE,
                                                                    1e-300),
                                   ["precision"]),
    "car wheelbase 0": (lambda: tv.Car(wheelbase=0), ["wheelbase"]),
    "car wheelbase text": (lambda: tv.Car(wheelbase="long"), ["wheelbase", "'long'"]),
    "train no hitches": (lambda: tv.UnicycleTrailers(hitches=[]), ["hitches"]),
    "train hitch text": (lambda: tv.UnicycleTrailers(hitches=["a"]), ["hitches"]),
    "train hitch -1": (lambda: tv.UnicycleTrailers(hitches=[-1]), ["d_1"]),
    "chain n = 9": (lambda: tv.chain_transverse_function(9), ["n = 9"]),
    "builtin unknown": (lambda: tv.Reference.builtin("moon"), ["'moon'"]),
    "builtin parameter": (lambda: tv.Reference.builtin("circle", size=2), ["size"]),
    "csv with parameters": (lambda: tv.reference("a.csv", speed=1), ["speed"]),
    "map bounds 1e308": (lambda: Map((0, 0, 1e308, 1)), ["bounds", "ceiling"]),
    "map bounds nan": (lambda: Map((0, 0, float("nan"), 1)), ["bounds"]),
    "map side 1e-300": (lambda: Map((0, 0, 1e-300, 1)), ["bounds", "smallest side"]),
    "map path None": (lambda: Map.load(None), ["path", "None"]),
    "reference at text": (lambda: CIRCLE.at("soon"), ["time t", "'soon'"]),
    "reference at nan": (lambda: CIRCLE.at(float("nan")), ["time t"]),
    "to_csv times text": (lambda: CIRCLE.to_csv("unwritten.csv", ["a"]), ["t", "['a']"]),
    "body twist text": (lambda: tv.Reference.from_body_twist([["a", 1, 0, 0]]), ["segments"]),
    "compare precision 1e-300": (lambda: tv.compare.compare(precision=1e-300),
                                 ["precision 1e-300"]),
    "compare zero steps": (lambda: tv.compare.compare(rate=0.01, duration=10),
                           ["at least one"]),
    "plan precision 1e-300": (lambda: tv.planning.plan(Map((0, 0, 10, 10)), (1, 1, 0),
                                                       (9, 9, 0), precision=1e-300),
                              ["precision 1e-300"]),
}


@pytest.mark.parametrize("case", BAD_FACTORY)
def test_the_python_api_refuses(case):
    call, words = BAD_FACTORY[case]
    check_python_refuses(call, words)


@pytest.mark.parametrize("t", [float("nan"), float("inf"), -float("inf"), "soon"])
def test_a_step_at_a_time_that_is_not_finite_is_refused(tracker, t):
    tracker.start(0.0, np.array(Q0), np.zeros(3))
    check_python_refuses(lambda: tracker.step(t, np.array(Q0), CIRCLE), ["t"])


# --- the corpus itself ------------------------------------------------------------------


def test_the_corpus_holds_at_least_250_malformed_inputs():
    cli = (len(BAD_CSV) + 3 + len(BAD_JSON) + 2 + 8 + len(TEXT_CASES) + 18 + len(BAD_TRACK)
           + 16 + len(BAD_PLAN) + 1 + len(BAD_COMPARE) + len(BAD_DEMO))
    python = (len(BAD_CSV) + 3 + 4 + len(BAD_JSON) + 2 + len(BAD_ROS) + len(BAD_SIMULATE)
              + len(BAD_FACTORY) + 4)
    assert cli >= 250 and python >= 100, (cli, python)
