"""Long run (issue 5, item 5): the Leonardi et al. (2015) rotating drum run to steady state
over 10^6 time steps keeps the volume of both phases to 1e-10 relative and shows no drift.

The drum is the scene of ``experiments/leonardi_2015_drum.py`` (both wall speeds, ω = 0.01
and 0.1 rad/s) at a coarse resolution (default 150 cells, Δx = 8.3 cm), so that 10^6 steps
take about a minute each. The end time is calibrated from a short run's steps per simulated
second (steady state is reached after about 300 s; the rate then hardly changes), with a
10 % margin; a run that still falls short of the target is repeated with a longer end time.
Grain volume Σ(φ^g h^g + φ^s h^m)Δx and fluid volume Σ(h^pf + (1 − φ^s) h^m)Δx are
recorded at ``--outputs`` output times; the JSON has their largest relative deviation
max|V(t) − V(0)|/V(0), a least-squares linear drift rate of V(t)/V(0) − 1, the change of
the profile over the last 100 s, the centroid and the largest thickness averaged over each
quarter of the run (the slow drum settles to a steady profile; the fast one keeps surging
about a statistically steady state), step counts and wall time.

    python workflows/long_run_drum.py [--cells 150] [--steps 1000000] [--speeds slow fast]

Writes ``workflows/results/long_run_drum.json`` (atomically) and prints a summary.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import time
from pathlib import Path

import numba
import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "tests"))

from graflow.experiments.leonardi_2015_drum import SPEEDS, LeonardiDrum  # noqa: E402
from graflow._version import __version__  # noqa: E402
from graflow.solver import run  # noqa: E402
from verification.test_two_phase import _volumes  # noqa: E402  (the tests' volume integrals)

BOUND = 1e-10
CALIBRATION_TIME = 400.0  # s: past the ~300 s transient


def drum_scene(speed: str, cells: int, end_time: float, outputs: int, max_steps: int):
    """The experiment's drum scene with this end time, evenly spaced outputs and max_steps."""
    scene = LeonardiDrum(cells=cells, end_time=end_time).runs()[speed]
    data = scene.model_dump(mode="json", exclude_none=True)
    data["numerics"].update(end_time=end_time, output_interval=end_time / outputs,
                            max_steps=max_steps)
    return type(scene).model_validate(data)


def steady_rate(speed: str, cells: int) -> float:
    """Steps per simulated second after the transient, from one calibration run."""
    marks = []
    scene = drum_scene(speed, cells, CALIBRATION_TIME, 80, 10**8)
    run(scene, progress=lambda t, end, steps: marks.append((t, steps)), progress_interval=0.0)
    t, n = np.array(marks).T
    late = t >= CALIBRATION_TIME / 2
    return float((n[late][-1] - n[late][0]) / (t[late][-1] - t[late][0]))


def drift(times, v):
    rel = v / v[0] - 1.0
    slope, intercept = np.polyfit(times, rel, 1)
    return rel, float(slope), float(intercept)


def long_run(speed: str, cells: int, target: int, outputs: int) -> dict:
    rate = steady_rate(speed, cells)
    end_time = 1.1 * target / rate
    while True:
        scene = drum_scene(speed, cells, end_time, outputs, 3 * target)
        t0 = time.perf_counter()
        r = run(scene)
        wall = time.perf_counter() - t0
        if r.status != "completed" or r.steps >= target:
            break
        end_time *= 1.1 * target / r.steps  # fell short: longer, and again
    out = {"omega_rad_s": SPEEDS[speed], "cells": cells, "dx_m": float(r.x[1] - r.x[0]),
           "calibrated_steps_per_simulated_s": rate, "end_time_s": end_time,
           "status": r.status, "steps": r.steps, "wall_time_s": wall,
           "steps_per_wall_s": r.steps / wall, "outputs": len(r.times)}
    if r.failure:
        out["failure"] = r.failure.message
        return out
    grains, fluid = _volumes(r, scene.grains.volume_fraction)
    t = r.times
    mean_steps_per_s = r.steps / t[-1]
    for name, v in (("grains", grains), ("fluid", fluid)):
        rel, slope, intercept = drift(t, v)
        out[name] = {
            "volume_m2": float(v[0]),
            "max_relative_drift": float(np.abs(rel).max()),
            "final_relative_change": float(rel[-1]),
            "linear_drift_per_s": slope,
            "linear_drift_per_1e6_steps": slope * 1e6 / mean_steps_per_s,
            "fit_intercept": intercept,
            "within_1e-10": bool(np.abs(rel).max() < BOUND),
        }
        keep = np.unique(np.linspace(0, len(t) - 1, 201).astype(int))
        out[name]["series"] = {"time_s": t[keep].tolist(), "relative_change": rel[keep].tolist()}
    h = sum(r.fields[k] for k in ("grain_layer_thickness", "fluid_layer_thickness",
                                  "mixture_layer_thickness"))
    k100 = int(np.searchsorted(t, t[-1] - 100.0))
    out["steady_state_max_thickness_change_last_100s_m"] = float(np.abs(h[-1] - h[k100]).max())
    out["max_thickness_m"] = float(h[-1].max())
    # the flow state must not drift either: the centroid of the material (m along the wall
    # from the drum's lowest point) and the largest thickness, averaged over each quarter of
    # the run after the first 300 s (the fast drum keeps surging: a statistically steady
    # state); a short smoke run uses its second half
    centroid = (h * r.x).sum(axis=1) / h.sum(axis=1)
    settled = t >= min(300.0, 0.5 * t[-1])
    quarters = np.array_split(np.flatnonzero(settled), 4)
    out["settled_from_s"] = float(t[settled][0])
    out["centroid_m_by_quarter"] = {
        "mean": [float(centroid[q].mean()) for q in quarters],
        "std": [float(centroid[q].std()) for q in quarters]}
    out["max_thickness_m_by_quarter"] = {
        "mean": [float(h[q].max(axis=1).mean()) for q in quarters],
        "std": [float(h[q].max(axis=1).std()) for q in quarters]}
    return out


def _commit() -> str | None:
    try:
        return subprocess.run(["git", "rev-parse", "HEAD"], cwd=ROOT, capture_output=True,
                              text=True, check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return None


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cells", type=int, default=150)
    parser.add_argument("--steps", type=int, default=1_000_000, help="target step count")
    parser.add_argument("--outputs", type=int, default=2000)
    parser.add_argument("--speeds", nargs="+", default=list(SPEEDS), choices=list(SPEEDS))
    parser.add_argument("--out", type=Path, default=ROOT / "workflows" / "results"
                        / "long_run_drum.json")
    args = parser.parse_args()
    result = {"case": "leonardi-2015-drum", "target_steps": args.steps, "bound": BOUND,
              "graflow": __version__, "commit": _commit(), "numba": numba.__version__,
              "numpy": np.__version__, "python": platform.python_version(),
              "machine": platform.machine(), "cpu_count": os.cpu_count(), "runs": {}}
    for speed in args.speeds:
        row = long_run(speed, args.cells, args.steps, args.outputs)
        result["runs"][speed] = row
        if "grains" in row:
            print(f"{speed} (ω = {row['omega_rad_s']} rad/s): {row['steps']} steps over "
                  f"{row['end_time_s']:.0f} s in {row['wall_time_s']:.1f} s wall; max relative "
                  f"drift grains {row['grains']['max_relative_drift']:.2e}, fluid "
                  f"{row['fluid']['max_relative_drift']:.2e}; linear drift per 1e6 steps "
                  f"{row['grains']['linear_drift_per_1e6_steps']:.2e} / "
                  f"{row['fluid']['linear_drift_per_1e6_steps']:.2e}; profile change over the "
                  f"last 100 s {row['steady_state_max_thickness_change_last_100s_m']:.2e} m; "
                  "centroid by quarter "
                  f"{[round(c, 3) for c in row['centroid_m_by_quarter']['mean']]} m")
        else:
            print(f"{speed}: {row['status']} {row.get('failure', '')}")
    args.out.parent.mkdir(parents=True, exist_ok=True)
    tmp = args.out.with_name(args.out.name + ".tmp")
    tmp.write_text(json.dumps(result, indent=1))
    os.replace(tmp, args.out)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
