"""Sweeps (issue 19): the same table on a 2-worker LocalCluster as in-process, failures as
rows, resume, the table's files, batches against single runs, designs and bad input.

Runs are short (3 s of simulated time) so that the module takes well under a minute; the
cluster is started once (on 127.0.0.1, no dashboard: no network needed).
"""

from __future__ import annotations

import contextlib
import io
import subprocess
import sys

import numpy as np
import pandas as pd
import pandas.testing as pdt
import pytest

import transverse as tv
from transverse import cli
from transverse.errors import InputFileError, ParameterError, SchedulerError, TransverseError
from transverse.sweep import (
    COLUMNS,
    Cases,
    DesignError,
    Grid,
    LogUniform,
    MonteCarlo,
    Uniform,
    case_id,
    load_design,
    read_table,
)
from transverse.sweep import run as sweep_run
from transverse.sweep.execute import initial_configuration
from transverse.trackers.factory import tracker_for_vehicle

SHORT = {"duration": 3.0, "transient": 1.5}
#: a small design: batches of unicycles, a car batch, and a case that fails at run time
#: (tour ends at 40 s: a 41 s run of it is refused by simulate). The cars start inside
#: their tube: from outside, a batch's first tube is interpolated between sizes solved a
#: factor 1.5 apart (Tube.start), one robot's is solved at its own initial error, so a
#: batched car's figures differ from its own run's by about 1 %.
CASES = [
    *({"reference": r, "precision": p, "seed": s, **SHORT}
      for r in ("still", "circle") for p in (0.3, 0.5) for s in range(2)),
    *({"vehicle": "car", "reference": "still", "seed": s, "offset": 0.1,
       "heading_offset": 0.1, **SHORT} for s in range(2)),
    {"reference": "tour", "duration": 41.0, "transient": 1.0},
]


@pytest.fixture(scope="module")
def serial():
    return tv.sweep(CASES, scheduler="serial", progress=False)


@pytest.fixture(scope="module")
def clustered(tmp_path_factory):
    out = tmp_path_factory.mktemp("cluster")
    return tv.sweep(CASES, out=out, workers=2, progress=False)


def test_cluster_table_equals_serial(serial, clustered):
    assert clustered.scheduler.startswith("tcp://127.0.0.1:")
    assert serial.scheduler == "serial"
    assert list(clustered.table.columns) == list(COLUMNS)
    assert len(clustered.table) == len(CASES)
    pdt.assert_frame_equal(clustered.comparable(), serial.comparable())
    workers = set(clustered.table["worker"])
    assert all(w.startswith("tcp://") for w in workers) and len(workers) <= 2
    assert set(serial.table["worker"]) == {"serial"}
    # the design's order, whatever the order the tasks finished in
    assert list(clustered.table["case_id"]) == [case_id(c) for c in Cases(CASES).cases()]


def test_existing_cluster_by_address(serial):
    import logging

    from distributed import LocalCluster

    with LocalCluster(n_workers=1, threads_per_worker=1, processes=True, host="127.0.0.1",
                      dashboard_address=None, silence_logs=logging.ERROR) as cluster:
        result = tv.sweep(CASES[:4], scheduler=cluster.scheduler_address, progress=False)
    assert result.scheduler == cluster.scheduler_address
    pdt.assert_frame_equal(result.comparable(), serial.comparable().iloc[:4])


def test_failing_case_is_a_row(serial, clustered):
    for result in (serial, clustered):
        errors = result.errors
        assert len(errors) == 1
        row = errors.iloc[0]
        assert row["reference"] == "tour" and row["status"] == "error"
        assert row["error"].startswith("ParameterError: ") and "runs past" in row["error"]
        assert np.isnan(row["max_position_error"]) and not row["holds"]
        ok = result.table[result.table["status"] != "error"]
        assert ok["status"].isin(["held", "not held"]).all()
        assert ok["error"].isna().all() and np.isfinite(ok["max_position_error"]).all()


def test_batches_are_tasks(clustered):
    # 4 unicycle groups of 2 seeds, a car group of 2, the failing case alone
    assert clustered.tasks == 6 and clustered.ran == len(CASES) and clustered.skipped == 0
    batches = clustered.table.set_index("reference")["batch"]
    assert (batches.drop("tour") == 2).all() and batches["tour"] == 1


def test_files_read_back_equal(clustered):
    parquet = read_table(clustered.out / "sweep.parquet")
    csv = read_table(clustered.out / "sweep.csv")
    pdt.assert_frame_equal(parquet, csv)
    pdt.assert_frame_equal(parquet, clustered.table)
    assert sorted(p.name for p in clustered.out.iterdir()) == ["sweep.csv", "sweep.parquet"]


def test_resume_skips_done_cases(tmp_path, monkeypatch):
    calls, real = [], sweep_run.run_task

    def counting(cases):
        calls.append(len(cases))
        return real(cases)

    monkeypatch.setattr(sweep_run, "run_task", counting)
    small = Grid(reference=["still"], precision=[0.3, 0.5], seed=range(2), **SHORT)
    first = tv.sweep(small, out=tmp_path, scheduler="serial", progress=False)
    assert (first.ran, first.skipped, first.tasks, calls) == (4, 0, 2, [2, 2])
    calls.clear()
    again = tv.sweep(small, out=tmp_path, scheduler="serial", progress=False)
    assert (again.ran, again.skipped, again.tasks, calls) == (0, 4, 0, [])
    pdt.assert_frame_equal(again.table, first.table)
    calls.clear()
    more = Grid(reference=["still"], precision=[0.3, 0.5], seed=range(3), **SHORT)
    grown = tv.sweep(more, out=tmp_path, scheduler="serial", progress=False)
    assert (grown.ran, grown.skipped, grown.tasks, calls) == (2, 4, 2, [1, 1])
    assert len(read_table(tmp_path / "sweep.parquet")) == 6
    # the rows resumed are the rows run before, untouched
    old = grown.table[grown.table["case_id"].isin(first.table["case_id"])]
    pdt.assert_frame_equal(old.reset_index(drop=True), first.table)


def test_batch_equals_cases_one_by_one(serial):
    single = tv.sweep(CASES, scheduler="serial", batch=False, progress=False)
    assert (single.table["batch"] == 1).all()
    pdt.assert_frame_equal(single.comparable(), serial.comparable(), check_exact=False,
                           rtol=1e-9, atol=1e-12)
    # and each robot's figures are Result.metrics of its own run
    rows = serial.table[(serial.table["vehicle"] == "unicycle")
                        & (serial.table["status"] != "error")]
    ref = tv.Reference.builtin("circle")
    for _, row in rows[rows["reference"] == "circle"].iterrows():
        tracker = tracker_for_vehicle("unicycle", row["precision"], rate=row["rate"])
        q0 = initial_configuration(tracker.vehicle, ref, row.to_dict())
        m = tv.simulate(tracker, ref, q0, row["duration"], rate=row["rate"],
                        midpoint=True).metrics(row["transient"])
        for name in ("max_position_error", "rms_position_error", "max_heading_error",
                     "control_effort", "max_abs_v", "max_abs_omega"):
            assert row[name] == pytest.approx(m[name], rel=1e-9, abs=1e-12), name
        assert row["holds"] == m["holds"] and row["status"] == m["status"]


def test_physics_case_is_one_task():
    design = Grid(physics=True, reference="still", seed=[0, 1], noise=[0.0, 0.01],
                  duration=2.0, transient=1.0)
    result = tv.sweep(design, scheduler="serial", progress=False)
    assert result.tasks == 4 and (result.table["batch"] == 1).all()
    t = result.table
    assert (t["status"] != "error").all(), t["error"].tolist()
    assert np.isfinite(t["saturated_fraction"]).all() and np.isfinite(t["max_slip"]).all()


def test_designs():
    grid = Grid(vehicle=["unicycle", "car"], precision=[0.2, 0.5], seed=range(3))
    assert grid.size == len(grid.cases()) == 12
    # an id hashes the factors that differ from their defaults: stable as factors are added
    assert case_id(Grid(gain=1.0).cases()[0]) == case_id(Grid().cases()[0])
    assert case_id(Grid(gain=2).cases()[0]) == case_id(Grid(gain=2.0).cases()[0])
    assert case_id(Grid(gain=2.0).cases()[0]) != case_id(Grid().cases()[0])
    mc = MonteCarlo(20, seed=4, vehicle=["unicycle", "car"], precision=Uniform(0.2, 0.5),
                    noise=LogUniform(1e-3, 1e-1), physics=True)
    cases = mc.cases()
    assert cases == MonteCarlo(20, seed=4, vehicle=["unicycle", "car"],
                               precision=Uniform(0.2, 0.5), noise=LogUniform(1e-3, 1e-1),
                               physics=True).cases()
    p = np.array([c["precision"] for c in cases])
    assert ((p >= 0.2) & (p <= 0.5)).all() and len({c["seed"] for c in cases}) == 20
    assert {c["vehicle"] for c in cases} == {"unicycle", "car"}


def test_duplicate_cases_run_once():
    cases = [{"reference": "still", **SHORT}] * 3
    result = tv.sweep(cases, scheduler="serial", progress=False)
    assert (len(result.table), result.ran, result.tasks) == (1, 1, 1)


def test_design_file(tmp_path):
    path = tmp_path / "design.yaml"
    path.write_text("samples: 3\nseed: 1\nfactors:\n  precision: {uniform: [0.2, 0.4]}\n"
                    "  reference: [still, circle]\n")
    design = load_design(path)
    assert isinstance(design, MonteCarlo) and len(design.cases()) == 3
    path.write_text("factors:\n  precision: [0.2, 0.4]\n")
    assert isinstance(load_design(path), Grid)


@pytest.mark.parametrize(("design", "error", "names"), [
    ({"vehicle": ["bike"]}, DesignError, "vehicle 'bike'"),
    ({"reference": ["nowhere"]}, DesignError, "reference 'nowhere'"),
    ({"precision": []}, DesignError, "precision: has no levels"),
    ({"speed": [1.0]}, DesignError, "speed: unknown factor"),
    ({"precision": [-0.1]}, DesignError, "precision: must be a positive"),
    ({"noise": [0.01]}, DesignError, "noise: 0.01 applies only to physics"),
    ({"max_steer": [0.5]}, DesignError, "max_steer: does not apply to a unicycle"),
    ([], DesignError, "no cases"),
])
def test_bad_design(tmp_path, design, error, names):
    out = tmp_path / "out"
    with pytest.raises(error, match=names) as info:
        tv.sweep(design, out=out, scheduler="serial", progress=False)
    assert isinstance(info.value, TransverseError)
    assert not out.exists()


def test_bad_scheduler_and_out(tmp_path):
    out = tmp_path / "out"
    for bad in ("foo", "tcp://host", "http://127.0.0.1:8786", 5):
        with pytest.raises(SchedulerError, match="scheduler"):
            tv.sweep(Grid(**SHORT), out=out, scheduler=bad, progress=False)
    with pytest.raises(SchedulerError, match="does not answer"):
        tv.sweep(Grid(**SHORT), out=out, scheduler="tcp://127.0.0.1:1", connect_timeout=1,
                 progress=False)
    assert not out.exists()
    afile = tmp_path / "file"
    afile.write_text("")
    with pytest.raises(InputFileError, match="output folder"):
        tv.sweep(Grid(**SHORT), out=afile / "sub", scheduler="serial", progress=False)
    with pytest.raises(ParameterError, match="workers"):
        tv.sweep(Grid(**SHORT), workers=0, progress=False)
    with pytest.raises(ParameterError, match="max_batch"):
        tv.sweep(Grid(**SHORT), scheduler="serial", max_batch="many", progress=False)


def _cli(*args):
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            code = cli.main(list(args))
        except SystemExit as exc:
            code = exc.code
    return code, out.getvalue(), err.getvalue()


@pytest.mark.parametrize(("args", "names"), [
    (["--vehicle", "unicycle,bike"], "--vehicle: unknown vehicle 'bike'"),
    (["--reference", "nowhere"], "--reference: unknown reference 'nowhere'"),
    (["--precision", "0.2,x"], "--precision must be a finite decimal number, got 'x'"),
    (["--gain", "1_0"], "--gain must be a finite decimal number"),
    (["--precision", "1e-9"], "--precision: 1e-09 m is outside [1e-06, 1000] m"),
    (["--rate", "1e6"], "--rate: 1e+06 Hz is beyond the ceiling"),
    (["--vehicle", ","], "--vehicle: empty name"),
    (["--seeds", "0"], "--seeds must be at least 1"),
    (["--samples", "0"], "--samples: must be a whole number"),
    (["--noise", "0.01"], "--noise: 0.01 applies only to physics"),
    (["--scheduler", "nowhere"], "--scheduler 'nowhere' is not"),
    (["--design", "missing.yaml"], "design file missing.yaml"),
])
def test_cli_bad_input(tmp_path, args, names):
    out = tmp_path / "out"
    code, stdout, stderr = _cli("sweep", *args, "--out", str(out))
    assert code == 2 and stdout == ""
    lines = stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("transverse sweep: error: ")
    assert names in lines[0] and "Traceback" not in stderr
    assert not out.exists()


def test_cli_unwritable_out(tmp_path):
    afile = tmp_path / "file"
    afile.write_text("")
    code, _, stderr = _cli("sweep", "--scheduler", "serial", "--out", str(afile))
    assert code == 2 and "output folder" in stderr and len(stderr.strip().splitlines()) == 1


def test_cli_runs(tmp_path):
    out = tmp_path / "out"
    code, stdout, _ = _cli("sweep", "--reference", "still", "--precision", "0.3,0.5",
                           "--seeds", "2", "--duration", "2", "--transient", "1",
                           "--scheduler", "serial", "--out", str(out))
    assert code == 0, stdout
    assert {p.name for p in out.iterdir()} == {"sweep.parquet", "sweep.csv", "sweep.png"}
    table = pd.read_parquet(out / "sweep.parquet")
    assert len(table) == 4 and set(table["precision"]) == {0.3, 0.5}
    assert "4 cases: ran 4 in 2 tasks on serial" in stdout


def test_import_stays_light():
    code = ("import sys, transverse; "
            "print(sorted(m for m in ('dask', 'distributed', 'pandas', 'pyarrow') "
            "if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True)
    assert out.stdout.strip() == "[]"


def test_retry_errors(tmp_path):
    cases = [{"reference": "still", **SHORT}, {"reference": "tour", "duration": 41.0}]
    first = tv.sweep(cases, out=tmp_path, scheduler="serial", progress=False)
    assert list(first.table["status"] == "error") == [False, True]
    again = tv.sweep(cases, out=tmp_path, scheduler="serial", progress=False)
    assert (again.ran, again.tasks) == (0, 0)
    retried = tv.sweep(cases, out=tmp_path, scheduler="serial", retry_errors=True,
                       progress=False)
    assert (retried.ran, retried.tasks, retried.skipped) == (1, 1, 1)
    assert len(read_table(tmp_path / "sweep.parquet")) == 2
