"""Sweeps on Dask (issue 19): a 200-case MuJoCo robustness sweep on 2 workers against the
same cases run serially.

The shipped differential-drive robot on 5 references x position noise (0, 2 cm) x
measurement delay (0, 30 ms) x friction (x1, x0.5) x 5 seeds (each its own start within
0.3 m and 0.3 rad of the reference, and its own noise), 10 s each at 100 Hz over 1 kHz
physics, judged after 5 s. Runs it three ways and prints the wall times:

1. serially, in this process (``scheduler="serial"``);
2. on the default LocalCluster of 2 worker processes, its start and stop included;
3. on a LocalCluster already running, through its address (``scheduler="tcp://..."``);

then the speed-ups over the serial run (goal >= 1.8x on 2 cores), checks that the three
tables' rows are equal (every column but the run's wall and CPU time, worker and batch),
and prints the table's summary per reference and condition. Each run's line also gives the
machine's load and the cases' summed wall and CPU times: on a machine shared with other
work the wall times say as much about the others as about the sweep.

Usage: python benchmarks/bench_sweep.py
"""

from __future__ import annotations

import logging
import os
import time

import pandas.testing as pdt

import transverse as tv
from transverse.sweep import Grid

DESIGN = Grid(physics=True, vehicle="unicycle",
              reference=["still", "circle", "sideways", "stop-and-go", "figure8"],
              precision=0.3, rate=100.0, noise=[0.0, 0.02], delay=[0.0, 0.03],
              friction=[1.0, 0.5], seed=range(5), duration=10.0, transient=5.0)


def _timed(label: str, **kwargs):
    """Run the design; print its wall time, the machine's load, and the cases' summed wall
    and CPU times (their ratio shows time spent waiting for a core)."""
    load = os.getloadavg()[0]
    tic = time.perf_counter()
    result = tv.sweep(DESIGN, progress=False, **kwargs)
    wall = time.perf_counter() - tic
    t = result.table
    print(f"{label:<28} {wall:7.1f} s   load {load:4.1f} -> {os.getloadavg()[0]:4.1f}   "
          f"cases' wall {t['wall_time'].sum():6.1f} s, CPU {t['cpu_time'].sum():6.1f} s")
    return result, wall


def main() -> None:
    from distributed import LocalCluster

    print(f"{DESIGN.size} MuJoCo cases, {os.cpu_count()} cores (load: runnable processes, "
          f"1-minute average)")
    # imports and first-use costs of this process, not part of either timing
    tv.sweep(Grid(physics=True, duration=1.0, transient=0.5), scheduler="serial",
             progress=False)
    serial, t_serial = _timed("serial", scheduler="serial")
    local, t_local = _timed("LocalCluster, 2 workers", workers=2)
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                      dashboard_address=None, silence_logs=logging.ERROR) as cluster:
        remote, t_remote = _timed("existing cluster, 2 workers",
                                  scheduler=cluster.scheduler_address)
    print(f"speed-up over serial: LocalCluster {t_serial / t_local:.2f}x (its start and "
          f"stop included), existing cluster {t_serial / t_remote:.2f}x; goal >= 1.8x: "
          f"{'met' if t_serial / t_local >= 1.8 else 'NOT met'}")
    cpu = serial.table["cpu_time"].sum()
    for name, result in (("LocalCluster", local), ("existing cluster", remote)):
        pdt.assert_frame_equal(result.comparable(), serial.comparable())
        per_worker = result.table.groupby("worker")["cpu_time"].agg(["size", "sum"])
        print(f"{name}: rows equal to the serial run's ({len(result.table)} rows); per "
              f"worker: " + ", ".join(f"{int(n)} cases, {c:.1f} s CPU"
                                      for n, c in per_worker.to_numpy()))
        # what the speed-up would be if each process had a core of its own (the cluster's
        # start excluded): the serial CPU time over the busiest worker's
        print(f"  in CPU time: serial {cpu:.1f} s / busiest worker "
              f"{per_worker['sum'].max():.1f} s = {cpu / per_worker['sum'].max():.2f}x "
              f"(an estimate for free cores, not a measured wall time)")

    t = serial.table
    t = t.assign(condition=[f"noise {n:g}, delay {d:g}, friction {f:g}"
                            for n, d, f in zip(t["noise"], t["delay"], t["friction"],
                                               strict=True)])
    ok = t[t["status"] != "error"]
    print(f"\n{len(t)} cases: {t['status'].value_counts().to_dict()}")
    print("largest error after 5 s over the precision, worst of 5 seeds:")
    ratio = (ok.assign(ratio=ok["max_position_error"] / ok["precision"])
             .pivot_table(index="condition", columns="reference", values="ratio",
                          aggfunc="max"))
    print(ratio.to_string(float_format=lambda v: f"{v:.2f}"))


if __name__ == "__main__":
    main()
