"""The leonardi-2015-drum tables of docs/cases.md: the Manning n of both drums and the wall
section of the fast drum, at the case's own resolution (3.1 cm cells) and end time (400 s).

For every run: the front and the rear (the −x and +x ends of the material thicker than
1 mm, as angles from the drum's lowest point), the wet length, the peak thickness and where
it is, the total thickness in the last cell (against the +x end wall) and the share of the
outputs after 200 s in which it exceeds 1 mm, the volumes per metre of drum of the
pure-grain layer, the free water and the mixture [m²], and the largest change of the total
thickness over the last 10 s. Writes ``workflows/results/drum_case_tables.json``.

    python workflows/drum_case_tables.py [--end 400] [--out FILE]
"""

from __future__ import annotations

import argparse
import math
import time
from pathlib import Path

import numpy as np

from graflow.campaign.files import write_json
from graflow.experiments import REGISTRY
from graflow.experiments.leonardi_2015_drum import RADIUS
from graflow.solver import run

from drum_steady_state import layer_state

#: (run, Manning n, half section [degree], cells: 3.1 cm each)
RUNS = (("slow", 0.01, 75.0, 400), ("slow", 0.027, 75.0, 400),
        ("fast", 0.01, 75.0, 400), ("fast", 0.027, 75.0, 400),
        ("fast", 0.027, 60.0, 320), ("fast", 0.027, 88.0, 469))
WET = 1e-3  # m: the threshold of the case's own extent (experiments/leonardi_2015_drum.py)


def measure(name: str, manning_n: float, span_deg: float, cells: int, end: float) -> dict:
    case = REGISTRY["leonardi-2015-drum"](cells=cells, span_deg=span_deg, manning_n=manning_n,
                                          end_time=end)
    scene = case.runs()[name]
    t0 = time.perf_counter()
    r = run(scene)
    f, x = r.fields, r.x
    total = sum(f[f"{k}_layer_thickness"] for k in ("mixture", "fluid", "grain"))
    wet = np.where(total[-1] > WET)[0]
    front, rear = x[wet[0]], x[wet[-1]]
    k_peak = int(np.argmax(total[-1]))
    late = r.times > 200.0
    deg = 180.0 / math.pi / RADIUS
    return {"run": name, "manning_n": manning_n, "span_deg": span_deg, "cells": cells,
            "cell_m": float(x[1] - x[0]), "status": r.status, "end_time_s": float(r.times[-1]),
            "front_deg": float(front * deg), "rear_deg": float(rear * deg),
            "wet_length_m": float(rear - front),
            "peak_thickness_m": float(total[-1, k_peak]), "peak_at_deg": float(x[k_peak] * deg),
            "last_cell_thickness_m": float(total[-1, -1]),
            "end_wall_contact_share_after_200s": float((total[late, -1] > WET).mean()),
            **{k: v for k, v in layer_state(r).items()
               if k in ("grain_layer_volume_m2", "free_water_volume_m2", "mixture_volume_m2",
                        "max_change_total_10s_m")},
            "steps": r.steps, "wall_time_s": time.perf_counter() - t0}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--end", type=float, default=400.0)
    parser.add_argument("--out", type=Path,
                        default=Path(__file__).parent / "results" / "drum_case_tables.json")
    args = parser.parse_args()
    rows = []
    for spec in RUNS:
        row = measure(*spec, end=args.end)
        rows.append(row)
        print(f"{row['run']:4s} n = {row['manning_n']:.3f} ±{row['span_deg']:.0f}° "
              f"({row['cells']} cells): front {row['front_deg']:.1f}°, rear "
              f"{row['rear_deg']:.1f}°, wet {row['wet_length_m']:.2f} m, peak "
              f"{row['peak_thickness_m']:.3f} m at {row['peak_at_deg']:.1f}°, last cell "
              f"{row['last_cell_thickness_m'] * 1e3:.1f} mm "
              f"({row['end_wall_contact_share_after_200s']:.0%}), grain layer / water / "
              f"mixture {row['grain_layer_volume_m2']:.3f} / {row['free_water_volume_m2']:.3f}"
              f" / {row['mixture_volume_m2']:.3f} m², change over 10 s "
              f"{row['max_change_total_10s_m'] * 1e3:.2f} mm ({row['wall_time_s']:.0f} s)",
              flush=True)
    write_json(args.out, {"case": "leonardi-2015-drum", "end_time_s": args.end,
                          "runs": rows})
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
