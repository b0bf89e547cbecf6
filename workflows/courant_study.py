"""Does the Courant number matter through the stiff source terms?

The paper runs at Cr = 0.01 "to satisfy the constraints of the source terms"; graflow
integrates drag exactly and friction implicitly (L-stable), so the step is limited by the
waves alone. For each case this runs the default resolution N at Cr = 0.01, 0.4, 0.8 and 0.9, and
N/2 at Cr = 0.4 (the discretisation-error yardstick), and reports the final front position,
the L1 difference of the final thickness profile against Cr = 0.01, and the step counts.
Writes ``workflows/results/courant_study.json``.

    python workflows/courant_study.py [--cases taylor-noonan-2022-saturated he-2022-immersed-fine]
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from graflow.experiments import REGISTRY
from graflow.campaign.files import write_json
from graflow.solver import run

THICK = ("grain_layer_thickness", "fluid_layer_thickness", "mixture_layer_thickness")


def _final(result):
    h = sum(result.fields[k][-1] for k in THICK if k in result.fields)
    wet = h > 1e-3
    return h, (float(result.x[wet].max()) if wet.any() else float("nan"))


def _scene(case, run_name, courant):
    scene = case.runs()[run_name]
    data = scene.model_dump(mode="json")
    data["numerics"]["courant"] = courant
    return type(scene).model_validate(data)


def study(name: str, run_name: str) -> dict:
    base = REGISTRY[name]()
    out = {"case": name, "run": run_name, "cells": base.cells, "runs": {}}
    ref = None
    for label, cells, cr in (("cr0.01", base.cells, 0.01), ("cr0.4", base.cells, 0.4),
                             ("cr0.8", base.cells, 0.8), ("cr0.9", base.cells, 0.9),
                             ("half_cr0.4", base.cells // 2, 0.4)):
        case = REGISTRY[name](cells=cells)
        t0 = time.perf_counter()
        r = run(_scene(case, run_name, cr))
        h, front = _final(r)
        row = {"courant": cr, "cells": cells, "steps": r.steps, "status": r.status,
               "wall_time_s": time.perf_counter() - t0, "front_m": front}
        if ref is None:
            ref = (r.x, h, front)
        xr_, hr_, fr_ = ref
        h_on = h if len(h) == len(hr_) else np.interp(xr_, r.x, h)
        row["l1_vs_cr0.01_m"] = float(np.mean(np.abs(h_on - hr_)))
        row["front_vs_cr0.01_m"] = abs(front - fr_)
        out["runs"][label] = row
        print(f"{name}/{run_name} {label}: {r.steps} steps, front {front:.4f} m, "
              f"L1 vs Cr 0.01 {row['l1_vs_cr0.01_m']:.3g} m, {row['wall_time_s']:.1f} s")
    rr = out["runs"]
    out["discretisation_yardstick_m"] = rr["half_cr0.4"]["l1_vs_cr0.01_m"]
    out["cr0.4_within_discretisation_error"] = (rr["cr0.4"]["l1_vs_cr0.01_m"]
                                                < out["discretisation_yardstick_m"])
    out["step_ratio_cr0.01_over_cr0.4"] = rr["cr0.01"]["steps"] / rr["cr0.4"]["steps"]
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cases", nargs="+", default=["taylor-noonan-2022-saturated:saturated",
                                                       "he-2022-immersed-fine:immersed"])
    parser.add_argument("--out", type=Path,
                        default=Path(__file__).parent / "results" / "courant_study.json")
    args = parser.parse_args()
    results = [study(*spec.split(":")) for spec in args.cases]
    write_json(args.out, results)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
