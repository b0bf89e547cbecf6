"""Throughput of graflow sweep: a 16-member sweep of a ~1 s scene on 2 dask workers, on 1
worker, and as a serial loop of graflow.simulate; the engine's overhead per member.

    python workflows/benchmark_sweep.py [--cells 400] [--end-time 20] [--repeat 1]

Writes workflows/results/benchmark_sweep.json. Every sweep starts from an empty store (no
member is reused); the numba cache is warmed first. The per-member overhead is the sweep's
wall time less the members' own solver time spread over the workers, divided by the members
per worker: "cold" on a cluster just started (its workers import graflow and load the numba
kernels from their cache), "warm" on the same cluster again (a fresh store: every member
runs); the cluster's start-up is timed apart. The machine's load (load average, the CPU
line of ``top``: steal included) is recorded before and after, since a shared machine makes
the timings noisy.
"""

from __future__ import annotations

import argparse
import json
import logging
import os
import platform
import subprocess
import tempfile
import time
from pathlib import Path

RESULTS = Path(__file__).resolve().parent / "results"


def scene(cells: int, end_time: float) -> dict:
    return {
        "title": "benchmark dam break",
        "domain": {"origin": -1.0, "length": 2.0, "cells": cells,
                   "left": "wall", "right": "wall"},
        "fluid": {"manning_n": 0.0},
        "initial": {"fluid_layer": {
            "thickness": {"background": 0.1, "shapes": [
                {"kind": "box", "start": -1.0, "end": 0.0, "value": 0.9}]},
            "velocity": {"background": 0.0}}},
        "numerics": {"end_time": end_time, "output_interval": end_time / 4},
        "gauges": {"interval": end_time / 20, "stations": [{"name": "downstream", "x": 0.5}]},
    }


def spec(base: Path) -> dict:
    return {"title": "benchmark sweep", "base": str(base), "design": "grid",
            "axes": {"fluid.manning_n": [0.0, 0.005, 0.01, 0.015],
                     "initial.fluid_layer.thickness.shapes.0.value": [0.6, 0.7, 0.8, 0.9]}}


def _cpu_times() -> list[int] | None:
    try:
        with open("/proc/stat") as fh:
            return [int(v) for v in fh.readline().split()[1:]]
    except OSError:
        return None


def conditions(since: list[int] | None = None) -> dict:
    """Load average, the CPU line of ``top`` (its second sample) and, with ``since``
    (from :func:`_cpu_times`), the machine's busy and steal fractions since then."""
    try:
        top = subprocess.run(["top", "-bn2", "-d0.5"], capture_output=True, text=True,
                             timeout=10)
        cpu = [line for line in top.stdout.splitlines() if line.startswith("%Cpu")][-1:]
    except (OSError, subprocess.SubprocessError):
        cpu = []
    out = {"loadavg": list(os.getloadavg()), "top_cpu": cpu,
           "utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())}
    now = _cpu_times()
    if since is not None and now is not None:
        delta = [b - a for a, b in zip(since, now)]
        total = sum(delta[:8]) or 1  # user nice system idle iowait irq softirq steal
        out["busy_fraction"] = 1 - (delta[3] + delta[4]) / total
        out["steal_fraction"] = delta[7] / total if len(delta) > 7 else None
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cells", type=int, default=400)
    parser.add_argument("--end-time", type=float, default=20.0)
    parser.add_argument("--out", type=Path, default=RESULTS / "benchmark_sweep.json")
    args = parser.parse_args()

    import distributed  # noqa: F401 - imported once here (xarray's writer imports it when
    #                      dask is installed, ~1 s): not counted as a per-member cost

    import graflow
    from graflow.campaign.provenance import environment

    work = Path(tempfile.mkdtemp(prefix="graflow-bench-sweep-"))
    base = work / "base.json"
    base.write_text(json.dumps(scene(args.cells, args.end_time)))
    spec_path = work / "spec.json"
    spec_path.write_text(json.dumps(spec(base)))
    plan = graflow.sweep.plan_sweep(spec_path)
    members = len(plan.members)
    graflow.simulate(plan.members[0].scene)  # the numba cache, warm

    before = conditions()
    rows: dict[str, dict] = {}

    # the old way: a serial loop of graflow.simulate in one process
    ticks = _cpu_times()
    start = time.perf_counter()
    walls = []
    for m in plan.members:
        ds = graflow.simulate(m.scene)
        walls.append(float(ds.attrs["graflow_wall_time_s"]))
    serial = time.perf_counter() - start
    rows["serial_simulate_loop"] = {"wall_s": serial, "member_solver_s": walls,
                                    "member_mean_s": sum(walls) / members,
                                    "machine": conditions(ticks)}

    # the engine in this process (no dask): its own cost per member
    ticks = _cpu_times()
    start = time.perf_counter()
    out = graflow.sweep.run_sweep(spec_path, work / "inprocess.nc", workers=0)
    wall = time.perf_counter() - start
    solver = float(out.dataset["member_wall_time"].sum())
    rows["engine_in_process"] = {"wall_s": wall, "members_solver_s": solver,
                                 "overhead_per_member_s": (wall - solver) / members,
                                 "machine": conditions(ticks)}

    for workers in (1, 2):
        from distributed import LocalCluster

        ticks = _cpu_times()
        start = time.perf_counter()
        cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                               dashboard_address=":0", silence_logs=logging.CRITICAL)
        startup = time.perf_counter() - start
        try:
            timed = {}
            for label in ("cold", "warm"):  # cold: the workers import graflow and load
                start = time.perf_counter()  # the kernels; warm: the same workers again
                out = graflow.sweep.run_sweep(
                    spec_path, work / f"w{workers}-{label}.nc",
                    scheduler=cluster.scheduler_address)
                timed[label] = (time.perf_counter() - start, out)
                assert out.summary.ran == members
        finally:
            cluster.close()
        row = {"cluster_startup_s": startup}
        for label, (wall, out) in timed.items():
            solver = float(out.dataset["member_wall_time"].sum())
            overhead = (wall - solver / workers) / (members / workers)
            row |= {f"{label}_wall_s": wall, f"{label}_members_solver_s": solver,
                    f"{label}_overhead_per_member_s": overhead,
                    f"{label}_overhead_fraction_of_member": overhead / (solver / members)}
        row["wall_s"] = startup + row["cold_wall_s"]  # what graflow sweep takes
        row["machine"] = conditions(ticks)
        rows[f"dask_{workers}_workers"] = row

    after = conditions()
    w1, w2 = rows["dask_1_workers"], rows["dask_2_workers"]
    summary = {
        "speedup_2_over_1_worker_including_startup": w1["wall_s"] / w2["wall_s"],
        "speedup_2_over_1_worker_warm": w1["warm_wall_s"] / w2["warm_wall_s"],
        "speedup_2_workers_over_serial_loop_including_startup": serial / w2["wall_s"],
        "speedup_2_workers_over_serial_loop_warm": serial / w2["warm_wall_s"],
        "engine_overhead_per_member_in_process_s":
            rows["engine_in_process"]["overhead_per_member_s"],
        "engine_overhead_per_member_1_worker_warm_s": w1["warm_overhead_per_member_s"],
        "engine_overhead_fraction_1_worker_warm": w1["warm_overhead_fraction_of_member"],
        "engine_overhead_per_member_1_worker_cold_s": w1["cold_overhead_per_member_s"],
        "mean_member_solver_s_serial_loop": rows["serial_simulate_loop"]["member_mean_s"],
    }
    env = environment()
    record = {
        "what": "16-member grid sweep (4 Manning n x 4 reservoir depths) of a pure-fluid "
                f"dam break, {args.cells} cells, end time {args.end_time} s",
        "members": members, "rows": rows, "summary": summary,
        "conditions": {"before": before, "after": after, "cpu_count": os.cpu_count(),
                       "platform": platform.platform(),
                       "note": "a 2-core machine shared with other sessions: noisy"},
        "graflow_version": env["graflow_version"], "git_commit": env["git_commit"],
        "git_dirty": env["git_dirty"], "versions": env["versions"],
    }
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(record, indent=2) + "\n")
    print(json.dumps(summary, indent=2))
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
