"""Benchmark: cell-updates per second of graflow's solver paths (single-medium and two-phase).

cell-updates/s = cells × RK stages × steps / wall time (stages: 2 for SSP-RK2, 3 for SSP-RK3,
the two-phase default of ``numerics.time_integrator: auto``), compile time excluded (each
configuration is run once to compile and warm up, then timed as the best of ``--repeat``
runs). Writes a JSON file (default ``workflows/results/benchmark_paths.json``).

    python workflows/benchmark_paths.py [--sizes 1000 10000 100000] [--cases CASE ...]
        [--no-forced] [--out FILE]

Paths: ``pure_fluid`` (shallow water, Stoker dam break, frictionless and with Manning
n = 0.01) and ``pure_grains``
(Savage–Hutter, Coulomb and μ(I) dam breaks on a 30° bed); ``two_phase`` (the 8-variable
stacked kernel) on a mixture dam break on 20°: saturated (φ^s = φ^c), under-saturated (a
grain layer over a dense mixture) and over-saturated (water over a loose mixture). Each row
also gives the ratio to the Manning pure-fluid path. The one-medium scenes are also run
through the full two-phase model (``two_phase (forced)`` rows, with the speed-up of the
reduced path at equal steps: issue 5 asks for at least 3). The step count per run is fixed
(``--steps``) by choosing the end time from a short calibration run, so every size does the
same work per cell.

Each repetition records the CPU time other processes used meanwhile (/proc/stat,
``cpu_monitor.py``); the best *clean* repetition counts (``clean_runs`` says how many there
were; with none, the best disturbed one, flagged). ``--reference DIR`` also times the
reference kernels of ``DIR`` (``../shared/bench``: ``swe1d.run_serial`` and
``swe1d_fast.run_fast``, Kurganov–Petrova central-upwind, θ 1.3, SSP-RK2, Cr 0.5,
frictionless flat bed) on Stoker's dam break at the same sizes and step count, in the same
run, and gives each graflow row's ratio to the serial reference (issue 17: the pure-fluid
stage at least as fast per cell-update as the serial reference).
"""

from __future__ import annotations

import argparse
import os
import platform
import sys
import time
from pathlib import Path

import numba
import numpy as np

from cpu_monitor import busy_s, clean
from graflow.campaign.files import write_json
from graflow._version import __version__
from graflow.schemas import parse_scene
from graflow.numerics.stepper import STAGES
from graflow.solver import integrator, run
from graflow.two_phase import run_two_phase

CASES = {
    "pure_fluid_frictionless": {
        "fluid": {"manning_n": 0.0},
        "initial": {"fluid_layer": {"thickness": {"background": 0.1, "shapes": [
            {"kind": "box", "start": -1.0, "end": 0.0, "value": 0.9}]}}},
        "bed": {"kind": "constant", "inclination": 0.0},
    },
    "pure_fluid": {
        "fluid": {"manning_n": 0.01},
        "initial": {"fluid_layer": {"thickness": {"background": 0.1, "shapes": [
            {"kind": "box", "start": -1.0, "end": 0.0, "value": 0.9}]}}},
        "bed": {"kind": "constant", "inclination": 0.0},
    },
    "pure_grains_coulomb": {
        "grains": {"diameter": 1e-3, "rheology": {"kind": "coulomb", "friction_angle": 20.0}},
        "initial": {"grain_layer": {"thickness": {"shapes": [
            {"kind": "box", "start": -1.0, "end": 0.0, "value": 0.2}]}}},
        "bed": {"kind": "constant", "inclination": 30.0},
    },
    "two_phase_saturated": {
        "fluid": {"manning_n": 0.01}, "grains": {"diameter": 1e-3, "rheology": {
            "kind": "mu_i", "mu1": 0.38, "mu2": 0.64}},
        "initial": {"mixture_layer": {"thickness": {"shapes": [
            {"kind": "box", "start": -1.0, "end": 0.0, "value": 0.2}]},
            "solid_volume_fraction": {"background": 0.585}}},
        "bed": {"kind": "constant", "inclination": 20.0},
    },
    "two_phase_under_saturated": {
        "fluid": {"manning_n": 0.01}, "grains": {"diameter": 1e-3, "rheology": {
            "kind": "mu_i", "mu1": 0.38, "mu2": 0.64}},
        "initial": {"mixture_layer": {"thickness": {"shapes": [
            {"kind": "box", "start": -1.0, "end": 0.0, "value": 0.2}]},
            "solid_volume_fraction": {"background": 0.62}},
            "grain_layer": {"thickness": {"shapes": [
                {"kind": "box", "start": -1.0, "end": 0.0, "value": 0.05}]}}},
        "bed": {"kind": "constant", "inclination": 20.0},
    },
    "two_phase_over_saturated": {
        "fluid": {"manning_n": 0.01}, "grains": {"diameter": 1e-3, "rheology": {
            "kind": "mu_i", "mu1": 0.38, "mu2": 0.64}},
        "initial": {"mixture_layer": {"thickness": {"shapes": [
            {"kind": "box", "start": -1.0, "end": 0.0, "value": 0.2}]},
            "solid_volume_fraction": {"background": 0.55}},
            "fluid_layer": {"thickness": {"shapes": [
                {"kind": "box", "start": -1.0, "end": 0.0, "value": 0.05}]}}},
        "bed": {"kind": "constant", "inclination": 20.0},
    },
    "pure_grains_mu_i": {
        "grains": {"diameter": 1e-3, "rheology": {"kind": "mu_i", "mu1": 0.38, "mu2": 0.64}},
        "initial": {"grain_layer": {"thickness": {"shapes": [
            {"kind": "box", "start": -1.0, "end": 0.0, "value": 0.2}]}}},
        "bed": {"kind": "constant", "inclination": 30.0},
    },
}


def scene_for(case: str, cells: int, end_time: float):
    data = {"title": f"benchmark {case}",
            "domain": {"origin": -1.0, "length": 2.0, "cells": cells, "left": "outflow",
                       "right": "outflow"},
            "numerics": {"end_time": end_time, "courant": 0.4, "limiter_theta": 1.3},
            **CASES[case]}
    return parse_scene(data)


def measure(case: str, cells: int, steps: int, repeat: int, solver=run) -> dict:
    # calibrate the end time so that the run takes about `steps` steps
    probe = solver(scene_for(case, cells, 1e-3))
    end = 1e-3 * steps / max(probe.steps, 1)
    scene = scene_for(case, cells, end)
    holder = {}

    def job():
        holder["result"] = solver(scene)
    best, n_clean = best_clean(job, repeat)
    result = holder["result"]
    updates = cells * STAGES[integrator(scene)] * result.steps
    return {"path": result.paths[0], "case": case, "cells": cells, "steps": result.steps,
            "time_integrator": integrator(scene), "wall_time_s": best,
            "clean_runs": n_clean, "cell_updates_per_s": updates / best}


def best_clean(job, repeat: int, extra: int = 3) -> tuple[float, int]:
    """The best wall time of ``repeat`` runs of ``job()`` that no other process disturbed
    (up to ``extra`` more runs replace disturbed ones), and how many clean runs there were;
    with none, the best disturbed run."""
    walls, dirty = [], []
    for _ in range(repeat + extra):
        b0, c0, t0 = busy_s(), time.process_time(), time.perf_counter()
        job()
        wall = time.perf_counter() - t0
        foreign = max(0.0, busy_s() - b0 - (time.process_time() - c0))
        (walls if clean(foreign, wall) else dirty).append(wall)
        if len(walls) >= repeat:
            break
    return (min(walls), len(walls)) if walls else (min(dirty), 0)


def measure_reference(bench_dir: Path, cells: int, steps: int, repeat: int) -> list[dict]:
    """The reference kernels of ``bench_dir`` on Stoker's dam break (h = 1 | 0.1 m on
    [−1, 1]) for ``steps`` steps of SSP-RK2, best clean run (see :func:`best_clean`)."""
    sys.path.insert(0, str(bench_dir))
    import swe1d
    import swe1d_fast
    rows = []
    for name, kernel in (("reference swe1d.run_serial", swe1d.run_serial),
                         ("reference swe1d_fast.run_fast", swe1d_fast.run_fast)):
        dx, _, h, hu = swe1d.initial(cells, 1.0, 0.1)
        kernel(h.copy(), hu.copy(), dx, swe1d.TF, 2)  # compile (or load the cache)
        holder = {}

        def job():
            holder["out"] = kernel(h.copy(), hu.copy(), dx, swe1d.TF, steps)
        best, n_clean = best_clean(job, repeat)
        done = int(holder["out"][0])
        rows.append({"path": name, "case": "reference_stoker_frictionless", "cells": cells,
                     "steps": done, "time_integrator": "ssp_rk2", "wall_time_s": best,
                     "clean_runs": n_clean, "cell_updates_per_s": cells * 2 * done / best})
    return rows


# one-medium scenes forced through the full two-phase model: what the reduced paths save
# (the results agree to 1e-12: tests/verification/test_two_phase.py, degeneracy tests)
FORCED = ("pure_fluid", "pure_fluid_frictionless", "pure_grains_coulomb", "pure_grains_mu_i")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[1000, 10000, 100000])
    parser.add_argument("--steps", type=int, default=400)
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--cases", nargs="+", choices=list(CASES), default=list(CASES),
                        help="the scenes to time (default all; pure_fluid is always timed: "
                             "the ratios are to it)")
    parser.add_argument("--no-forced", action="store_true",
                        help="skip the one-medium scenes forced through the two-phase model")
    parser.add_argument("--reference", type=Path, metavar="DIR",
                        help="also time the reference kernels of DIR (../shared/bench) in "
                             "the same run")
    parser.add_argument("--out", type=Path,
                        default=Path(__file__).parent / "results" / "benchmark_paths.json")
    args = parser.parse_args()
    run(scene_for("pure_fluid", 100, 1e-3))  # compile (or load the numba cache)
    run(scene_for("pure_grains_coulomb", 100, 1e-3))
    run(scene_for("two_phase_saturated", 100, 1e-3))
    rows = []
    for case in dict.fromkeys(["pure_fluid", *args.cases]):
        for n in args.sizes:
            row = measure(case, n, args.steps, args.repeat)
            rows.append(row)
            print(f"{case:22s} N = {n:>7d}: {row['cell_updates_per_s'] / 1e6:7.1f} M "
                  f"cell-updates/s ({row['steps']} steps, {row['wall_time_s']:.3f} s)")
    reduced = {(r["case"], r["cells"]): r for r in rows}
    for case in () if args.no_forced else [c for c in FORCED if c in args.cases]:
        for n in args.sizes:
            row = measure(case, n, args.steps, args.repeat, solver=run_two_phase)
            row["path"] = "two_phase (forced)"
            own = reduced[(case, n)]
            row["reduced_path_speedup"] = row["wall_time_s"] / own["wall_time_s"] * (
                own["steps"] / row["steps"])
            rows.append(row)
            print(f"{case:22s} N = {n:>7d} through the full model: "
                  f"{row['cell_updates_per_s'] / 1e6:7.1f} M cell-updates/s, the reduced path "
                  f"is {row['reduced_path_speedup']:.2f}x faster")
    if args.reference is not None:
        for n in args.sizes:
            for row in measure_reference(args.reference, n, args.steps, args.repeat):
                rows.append(row)
                print(f"{row['path']:30s} N = {n:>7d}: "
                      f"{row['cell_updates_per_s'] / 1e6:7.1f} M cell-updates/s")
    ref = {r["cells"]: r["cell_updates_per_s"] for r in rows if r["case"] == "pure_fluid"
           and r["path"] == "pure_fluid"}
    serial = {r["cells"]: r["cell_updates_per_s"] for r in rows
              if r["path"] == "reference swe1d.run_serial"}
    for r in rows:
        if r["cells"] in ref:
            r["ratio_to_pure_fluid"] = r["cell_updates_per_s"] / ref[r["cells"]]
        if r["cells"] in serial:
            r["ratio_to_serial_reference"] = r["cell_updates_per_s"] / serial[r["cells"]]
    for r in rows:
        if "ratio_to_serial_reference" in r and not r["path"].startswith("reference"):
            print(f"{r['case']:22s} N = {r['cells']:>7d}: "
                  f"{r['ratio_to_serial_reference']:.2f}x the serial reference")
    out = {"graflow_version": __version__, "numba_version": numba.__version__,
           "numpy_version": np.__version__, "platform": platform.platform(),
           "processor": platform.processor(), "cpu_count": os.cpu_count(),
           "numba_num_threads": numba.config.NUMBA_NUM_THREADS,
           "definition": "cells * RK stages (2 for SSP-RK2, 3 for SSP-RK3) * steps / wall "
                         "time, compile excluded, best of "
                         f"{args.repeat} runs no other process disturbed (clean_runs)",
           "reference": str(args.reference) if args.reference else None, "results": rows}
    write_json(args.out, out)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
