"""`transverse compare`: the grid of controllers x scenarios, its files and its claims.

The figures in the tables are checked against the recorded world-frame motion, not against
the metrics code that produced them.
"""

from __future__ import annotations

import csv
import math

import numpy as np
import pytest
from PIL import Image

from transverse import cli
from transverse.compare import CONTROLLERS, SCENARIOS, Scenario, compare
from transverse.errors import ParameterError
from transverse.vehicles import Limits, Unicycle

TRANSVERSE = [c for c, (_, kind, _) in CONTROLLERS.items() if kind == "transverse"]


def errors_after(result, transient):
    """Position errors of the tracked point after ``transient``, from the raw arrays."""
    after = result.t >= result.t[0] + transient
    d = result.tracked[after, :2] - result.reference.pose[after, :2]
    return np.hypot(d[:, 0], d[:, 1])


@pytest.fixture(scope="module")
def ours():
    return compare(TRANSVERSE, precision=0.2, rate=100.0, duration=20.0, transient=10.0)


def test_transverse_trackers_hold_the_precision_on_every_scenario(ours):
    assert {r["scenario"] for r in ours.rows} == {s.name for s in SCENARIOS}
    for row in ours.rows:
        if row["controller"] == "transverse-local" and row["scenario"] == "turn-around":
            # a start 2.8 rad off is outside the seed's local chart, and refused as such
            assert "outside the local chart's domain" in row["status"]
            assert not row["held"]
            continue
        assert row["status"] == "ok", row
        result = ours.results[row["controller"], row["scenario"]]
        err = errors_after(result, 10.0)
        assert err.max() <= 0.2, (row["controller"], row["scenario"], err.max())
        assert row["held"] and math.isclose(row["max_position_error"], err.max())
        # the vehicle really is a unicycle: no lateral slip on the recorded motion
        assert np.abs(result.vehicle.constraint_residual(result.t, result.q)).max() < 1e-6
    for s in ours.summary():
        refused = ["turn-around"] if s["controller"] == "transverse-local" else []
        assert s["not_held"] == refused
        assert 0 < s["control_time_per_step"] < 1e-2


def test_a_classical_law_loses_its_feedback_on_a_still_reference():
    # Kanayama's law with v_r = omega_r = 0 and a pure lateral offset: e_x = e_theta = 0,
    # so v = omega = 0 and the robot stays 0.5 m away for ever (the seed's section 7).
    cmp = compare(["transverse-se2", "kanayama"], ["still-lateral", "circle"], precision=0.2,
                  duration=12.0, transient=8.0)
    lateral = cmp.results["kanayama", "still-lateral"]
    assert np.allclose(errors_after(lateral, 0.0), 0.5, atol=1e-9)
    assert not cmp.row("kanayama", "still-lateral")["held"]
    assert errors_after(cmp.results["kanayama", "circle"], 8.0).max() < 1e-6
    assert cmp.row("transverse-se2", "still-lateral")["held"]
    summary = {s["controller"]: s for s in cmp.summary()}
    assert summary["kanayama"]["not_held"] == ["still-lateral"]
    assert summary["kanayama"]["needs_switch"]
    assert not summary["transverse-se2"]["needs_switch"]


def test_a_run_that_stops_is_a_row_of_the_table_not_an_exception(tmp_path):
    # The local chart at 2 Hz: the held controls throw the robot out of the chart.
    cmp = compare(["transverse-local", "transverse-se2"], ["sideways"], precision=0.05,
                  rate=2.0, duration=6.0, transient=3.0)
    row = cmp.row("transverse-local", "sideways")
    assert row["status"] != "ok" and not row["held"]
    assert math.isnan(row["max_position_error"])
    assert ("transverse-local", "sideways") not in cmp.results
    assert "`fail`" in cmp.to_markdown()
    cmp.write(tmp_path)
    assert (tmp_path / "comparison.png").stat().st_size > 0


def test_files(tmp_path):
    cmp = compare(["transverse-se2", "kanayama"], ["still", "sideways"], duration=4.0,
                  transient=2.0, commit="abc1234")
    assert cmp.commit == "abc1234"
    written = cmp.write(tmp_path / "out")
    assert sorted(p.name for p in written) == ["comparison.csv", "comparison.md",
                                                "comparison.png"]
    with open(tmp_path / "out" / "comparison.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert [(r["controller"], r["scenario"]) for r in rows] == [
        ("transverse-se2", "still"), ("kanayama", "still"),
        ("transverse-se2", "sideways"), ("kanayama", "sideways")]
    for r in rows:
        res = cmp.results[r["controller"], r["scenario"]]
        assert float(r["max_position_error"]) == pytest.approx(
            errors_after(res, 2.0).max(), rel=1e-5)
        assert float(r["max_abs_v"]) == pytest.approx(np.abs(res.controls[:, 0]).max(),
                                                       rel=1e-5)
    md = (tmp_path / "out" / "comparison.md").read_text()
    assert "| controller | still | sideways |" in md and "Precision 0.2 m" in md
    assert "; commit abc1234." in md.splitlines()[0]
    with Image.open(tmp_path / "out" / "comparison.png") as img:
        assert img.size[0] > 500


def test_every_controller_drives_a_vehicle_with_the_same_limits():
    limits = Limits(max_speed=0.5, max_turn_rate=1.2, max_accel=1.0)
    cmp = compare(["transverse-se2", "kanayama", "mpc"], ["circle"], duration=3.0,
                  transient=1.0, limits=limits)
    assert cmp.limits == limits.as_dict()
    assert "limits: max_speed 0.5 m/s, max_accel 1 m/s^2, max_turn_rate 1.2 rad/s" in \
        cmp.to_markdown()
    for c in ("transverse-se2", "kanayama", "mpc"):
        res = cmp.results[c, "circle"]
        assert res.vehicle.limits == limits
        assert np.all(np.abs(res.controls) <= [0.5 + 1e-12, 1.2 + 1e-12])
    # the MPC has them as constraints: its own commands are within, speed and acceleration
    mpc = cmp.results["mpc", "circle"]
    assert np.all(np.abs(mpc.commanded) <= [0.5 + 1e-12, 1.2 + 1e-12])
    assert np.all(np.abs(np.diff(mpc.commanded[:, 0])) * cmp.rate <= 1.0 * (1 + 1e-9))
    assert mpc.metrics()["limit_violations"] == {"max_speed": 0, "max_turn_rate": 0,
                                                 "max_accel": 0}
    # the default: the shipped robot's
    assert compare(["kanayama"], ["still"], duration=1.0).limits == \
        Unicycle.default_limits().as_dict()
    with pytest.raises(ParameterError, match="limits must be a Limits object"):
        compare(["kanayama"], ["still"], duration=1.0, limits={"max_speed": 1.0})


def test_own_scenario_and_bad_input():
    own = Scenario("parked", "still", (0.0, -0.3, 0.2), "my start")
    cmp = compare(["transverse-se2"], [own], duration=3.0, transient=1.0)
    assert cmp.scenarios == ["parked"]
    assert cmp.commit is None  # only a caller that knows its checkout records one
    start = cmp.results["transverse-se2", "parked"].q[0]
    assert np.allclose(start, [0.0, -0.3, 0.2])
    with pytest.raises(ParameterError, match="unknown controller 'pid'"):
        compare(["pid"])
    with pytest.raises(ParameterError, match="unknown scenario 'moon'"):
        compare(scenarios=["moon"])
    with pytest.raises(ParameterError, match="transient 5 s must be shorter"):
        compare(duration=5.0, transient=5.0)
    with pytest.raises(ParameterError, match="no run of 'kanayama'"):
        cmp.row("kanayama", "parked")


def compare_cli(*args) -> int:
    """``transverse compare ARGS`` in this process: its exit status."""
    try:
        return cli.main(["compare", *map(str, args)])
    except SystemExit as exc:  # argparse's own errors exit rather than return
        return exc.code


def test_cli_quick_runs_every_controller(tmp_path, capsys):
    status = compare_cli("--quick", "--out", tmp_path)
    captured = capsys.readouterr()
    assert status == 0, captured.err
    assert {p.name for p in tmp_path.iterdir()} == {"comparison.csv", "comparison.md",
                                                    "comparison.png"}
    with open(tmp_path / "comparison.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == len(CONTROLLERS) * 3
    for r in rows:
        assert r["status"] == "ok", r
        if r["controller"] in TRANSVERSE:
            assert r["held"] == "True"
    for c in CONTROLLERS:
        assert f"| {c} |" in captured.out


@pytest.mark.parametrize("args, message", [
    (["--controllers", "kanayama,pid"], "unknown controller 'pid'"),
    (["--scenarios", "circle,,line"], "--scenarios: empty name"),
    (["--precision", "-1"], "--precision must be a positive number"),
    (["--quick", "--transient", "9"], "transient 9 s must be shorter"),
])
def test_cli_bad_input(tmp_path, capsys, args, message):
    out = tmp_path / "out"
    status = compare_cli(*args, "--out", out)
    stderr = capsys.readouterr().err
    assert status == 2
    assert stderr.strip().count("\n") == 0 and message in stderr
    assert "Traceback" not in stderr
    assert not out.exists()
