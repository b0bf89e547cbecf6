"""Study: how much the validation cases depend on the dry threshold ``numerics.h_min``.

Layers thinner than h_min are dry for the scheme (docs/numerics.md, "The dry threshold"), so
a result depends on h_min as it does on the grid. For every run of the named cases (default:
all of them) this runs the case's scene at h_min = 1e-4 m (the default), 1e-5 and 1e-6 m,
and at twice the resolution at the default, and reports the distances the Δt study uses
(``graflow.tradeoff.convergence.distance``: relative L1 of each phase's equivalent-thickness
profile over all output times, front positions, regime fractions) of 1e-4 and 1e-5 against
1e-6, beside N against 2N. The regime fractions are not comparable across h_min: the regime
map counts a layer where it is thicker than h_min.

    python workflows/h_min_sensitivity.py [--cases NAME ...] [--out FILE]

Writes ``workflows/results/h_min_sensitivity.json``.
"""

from __future__ import annotations

import argparse
import copy
import time
from pathlib import Path

from dt_convergence import completed_run, with_numerics

from graflow.campaign.files import write_json
from graflow.tradeoff.convergence import distance

ROOT = Path(__file__).resolve().parents[1]
H_MINS = (1e-4, 1e-5, 1e-6)
SHOWN = ("grains_l1", "fluid_l1", "grains_front", "fluid_front")


def case_scenes(names: list[str]) -> dict[str, dict]:
    """``case/run`` → scene mapping of every run of the named cases (both paths)."""
    from graflow.experiments import REGISTRY

    out = {}
    for name in names:
        for run_name, scene in REGISTRY[name]().runs().items():
            out[f"{name}/{run_name}"] = scene.model_dump(mode="json")
    return out


def study(data: dict) -> dict:
    t0 = time.perf_counter()
    runs = {}
    for h_min in H_MINS:
        d = copy.deepcopy(data)
        d["numerics"]["h_min"] = h_min
        runs[h_min] = completed_run(d)
    cells = int(data["domain"]["cells"])
    fine = completed_run(with_numerics(copy.deepcopy(data), None, 2 * cells))
    return {"cells": cells,
            "h_min_1e-4_vs_1e-6": distance(runs[1e-4], runs[1e-6]),
            "h_min_1e-5_vs_1e-6": distance(runs[1e-5], runs[1e-6]),
            "grid_n_vs_2n": distance(runs[1e-4], fine),
            "wall_s": time.perf_counter() - t0}


def main() -> None:
    from graflow.experiments import REGISTRY

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cases", nargs="*", default=sorted(REGISTRY))
    ap.add_argument("--out", default=str(ROOT / "workflows" / "results"
                                         / "h_min_sensitivity.json"))
    args = ap.parse_args()
    out = {}
    for key, data in case_scenes(args.cases).items():
        out[key] = row = study(data)
        print(f"{key} ({row['wall_s']:.0f} s)")
        for label in ("h_min_1e-4_vs_1e-6", "h_min_1e-5_vs_1e-6", "grid_n_vs_2n"):
            print(f"  {label}: " + ", ".join(f"{m} {row[label][m]:.3g}" for m in SHOWN
                                             if m in row[label]))
    write_json(Path(args.out), {"description": __doc__.splitlines()[0], "runs": out})
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
