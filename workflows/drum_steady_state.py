"""Does the fast drum (leonardi-2015-drum, ω = 0.1 rad/s) reach a steady state, and on what
does its long-time state depend?

Runs the fast drum to ``--end`` s at each (cells, Courant) pair and records, at the end: the
volumes per metre of drum of the pure-grain layer, the free water and the mixture [m²], and
the largest change of the mixture thickness and of the total thickness over the last 10 s
[m] (the case's steadiness signature asks < 5 mm). Writes
``workflows/results/drum_steady_state.json``.

    python workflows/drum_steady_state.py [--end 600] [--runs 200:0.4 200:0.2 400:0.4 ...]
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from graflow.experiments import REGISTRY
from graflow.campaign.files import write_json
from graflow.solver import run

DEFAULT_RUNS = ("200:0.4", "200:0.2", "200:0.1", "200:0.05", "400:0.4", "800:0.4")


def layer_state(r) -> dict:
    """The volumes per metre of drum of the pure-grain layer, the free water and the mixture
    [m²] at the last output of a run, and the largest (and mean) change over its last 10 s of
    the mixture and the total thickness [m]."""
    f, dx = r.fields, r.x[1] - r.x[0]
    hm, hf, hg = (f[f"{k}_layer_thickness"] for k in ("mixture", "fluid", "grain"))
    total = hm + hf + hg
    k10 = int(np.searchsorted(r.times, r.times[-1] - 10.0 - 1e-9))
    return {"grain_layer_volume_m2": float(hg[-1].sum() * dx),
            "free_water_volume_m2": float(hf[-1].sum() * dx),
            "mixture_volume_m2": float(hm[-1].sum() * dx),
            "max_change_mixture_10s_m": float(np.abs(hm[-1] - hm[k10]).max()),
            "max_change_total_10s_m": float(np.abs(total[-1] - total[k10]).max()),
            "mean_change_total_10s_m": float(np.abs(total[-1] - total[k10]).mean())}


def study(cells: int, courant: float, end: float) -> dict:
    scene = REGISTRY["leonardi-2015-drum"](cells=cells, end_time=end).runs()["fast"]
    data = scene.model_dump(mode="json")
    data["numerics"].update(courant=courant, output_interval=1.0)
    t0 = time.perf_counter()
    r = run(type(scene).model_validate(data))
    row = {"cells": cells, "courant": courant, "end_time_s": float(r.times[-1]),
           "status": r.status, "steps": r.steps, "wall_time_s": time.perf_counter() - t0,
           **layer_state(r)}
    # the grain-layer volume over the last 200 s: its spread says whether it still drifts
    late = r.times >= r.times[-1] - 200.0
    series = r.fields["grain_layer_thickness"][late].sum(axis=1) * (r.x[1] - r.x[0])
    row["grain_layer_volume_last_200s_min_max_m2"] = [float(series.min()), float(series.max())]
    return row


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--end", type=float, default=600.0)
    parser.add_argument("--runs", nargs="+", default=list(DEFAULT_RUNS))
    parser.add_argument("--out", type=Path,
                        default=Path(__file__).parent / "results" / "drum_steady_state.json")
    args = parser.parse_args()
    rows = []
    for spec in args.runs:
        cells, courant = spec.split(":")
        row = study(int(cells), float(courant), args.end)
        rows.append(row)
        print(f"N = {row['cells']:4d}, Cr = {row['courant']:.2f}: grain layer "
              f"{row['grain_layer_volume_m2']:.3f} m², free water "
              f"{row['free_water_volume_m2']:.3f} m², mixture {row['mixture_volume_m2']:.3f} m²;"
              f" change over 10 s: mixture {row['max_change_mixture_10s_m'] * 1e3:.1f} mm, "
              f"total {row['max_change_total_10s_m'] * 1e3:.1f} mm "
              f"({row['steps']} steps, {row['wall_time_s']:.0f} s)")
    write_json(args.out, {"case": "leonardi-2015-drum", "run": "fast", "end_time_s": args.end,
                          "runs": rows})
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
